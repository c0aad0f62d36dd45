"""Deterministic ownership of the library's opaque handles."""

from __future__ import annotations

import threading
from types import TracebackType
from typing import Any, Callable, Optional, Type, TypeVar

_Self = TypeVar("_Self", bound="OwnedHandle")


class OwnedHandle:
    """Owns one C handle and releases it exactly once.

    The handle is released by :meth:`close`, on leaving a ``with`` block, or, as a fallback,
    when the object is garbage-collected. Using the object after :meth:`close` raises
    :class:`ValueError` (like a closed file).
    """

    _handle: Any = None
    _free: Optional[Callable[[Any], None]] = None
    _kind: str = "handle"

    def _adopt(self, handle: Any, free: Callable[[Any], None]) -> None:
        self._lock = threading.Lock()
        self._handle = handle
        self._free = free

    def _live(self) -> Any:
        """The handle, or :class:`ValueError` when closed."""
        handle = self._handle
        if handle is None:
            raise ValueError(f"operation on a closed {self._kind}")
        return handle

    @property
    def closed(self) -> bool:
        """``True`` once the underlying C object has been released."""
        return self._handle is None

    def close(self) -> None:
        """Releases the underlying C object now. Idempotent.

        Must not be called while another thread is using this object.
        """
        lock = getattr(self, "_lock", None)
        if lock is None:  # construction failed before a handle was adopted
            return
        with lock:
            handle, self._handle = self._handle, None
            free, self._free = self._free, None
        if handle is not None and free is not None:
            free(handle)

    def __enter__(self: _Self) -> _Self:
        self._live()
        return self

    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # pragma: no cover - interpreter shutdown
            pass
