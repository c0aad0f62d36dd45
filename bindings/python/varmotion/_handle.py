"""Deterministic ownership of the library's opaque handles, safe against close during use.

Every library call that passes a handle holds a *use* of it for the duration of the call::

    with self._borrow() as handle:
        _lib.LIB.vm_body_mass_properties(handle, ...)

    with borrowed(body, scene) as (body_handle, scene_handle):   # several at once
        _lib.LIB.vm_solve(body_handle, scene_handle, ...)

:meth:`OwnedHandle.close` (also from ``__exit__`` and ``__del__``) marks the object closed at
once -- new uses raise :class:`ValueError`, like a closed file -- and releases the C object
when the last outstanding use ends, on whichever thread that is. No lock is held across a
library call, so ``close()`` from inside a callback of a call that uses the object (a
progress callback closing the body of the running solve) neither deadlocks nor frees the
object under the call: the release happens when the solve returns.

A call that needs the handle to itself (a non-const handle in the C API: ``Scene.add_obstacle``)
takes an exclusive use, ``with self._borrow_exclusive() as handle:``. It raises
:class:`RuntimeError` while another use is outstanding, and uses starting while it lasts
raise :class:`RuntimeError`: two overlapping calls are refused rather than left to race.

Counting uses is cheap enough for a tight ``motion.sample(t)`` loop: with the GIL a use is
one ``list.append`` and one ``list.pop`` on the handle's list of uses (each a single atomic
operation), and ``close()`` sets its flag before it looks at the list while a use appends
before it looks at the flag, so at least one of the two sees the other. A free-threaded
interpreter (no GIL) gets the same protocol under a lock (:class:`_LockedHandle`).
"""

from __future__ import annotations

import sys
import threading
from types import TracebackType
from typing import Any, Callable, List, Optional, Tuple, Type, TypeVar

_Self = TypeVar("_Self", bound="OwnedHandle")


class _Handle:
    """One C handle, its outstanding uses and its release; also the context manager of one
    use (``with state as handle:``), which any number of threads may enter at once.
    """

    __slots__ = ("handle", "free", "kind", "keep", "uses", "closed", "writing", "writer", "unfreed")

    def __init__(
        self, handle: Any, free: Callable[[Any], None], kind: str, keep: Any = None
    ) -> None:
        self.handle = handle
        self.free: Optional[Callable[[Any], None]] = free
        self.kind = kind
        # Objects that must stay alive as long as the C object (an implicit surface's callback).
        self.keep = keep
        self.uses: List[None] = []  # one entry per outstanding use
        self.closed = False  # set once by close(): no new use
        self.writing = False  # an exclusive use is outstanding: no other use
        self.writer = threading.Lock()  # held by the exclusive use
        self.unfreed = [handle]  # emptied by the one release (list.pop is atomic)

    def _refusal(self) -> Exception:
        if self.closed:
            return ValueError(f"operation on a closed {self.kind}")
        return RuntimeError(
            f"the {self.kind} is being modified by another call (on this or another thread); "
            f"it cannot be used until that call returns"
        )

    def acquire(self) -> Any:
        """Starts a use and returns the handle; :class:`ValueError` when closed."""
        uses = self.uses
        uses.append(None)
        if self.closed or self.writing:
            self.release()
            raise self._refusal()
        return self.handle

    def release(self) -> None:
        """Ends a use; the last use after :meth:`close` releases the C object."""
        uses = self.uses
        uses.pop()
        if self.closed and not uses:
            self._release_now()

    def call(self, function: Callable[[Any, Any, Any], Any], a: Any, b: Any) -> Any:
        """``function(handle, a, b)`` within one use: :meth:`acquire` and :meth:`release`
        inlined for hot paths (``Motion.sample``; a ``with`` block costs a few times more)."""
        uses = self.uses
        uses.append(None)
        try:
            if self.closed or self.writing:
                raise self._refusal()
            return function(self.handle, a, b)
        finally:
            uses.pop()
            if self.closed and not uses:
                self._release_now()

    def close(self) -> None:
        """Refuses new uses; releases the C object now, or when the last use ends."""
        self.closed = True
        if not self.uses:
            self._release_now()

    def _start_writing(self) -> bool:
        """Marks the exclusive use (already counted among :attr:`uses`); ``False`` when
        another use is outstanding."""
        self.writing = True
        if len(self.uses) == 1:
            return True
        self.writing = False
        return False

    def acquire_exclusive(self) -> Any:
        """Starts a use that no other use may overlap (a call taking a non-const handle);
        :class:`RuntimeError` when another use is outstanding, :class:`ValueError` when
        closed. Uses started while it lasts raise :class:`RuntimeError`."""
        if not self.writer.acquire(blocking=False):
            raise self._refusal()
        try:
            handle = self.acquire()
        except BaseException:
            self.writer.release()
            raise
        if not self._start_writing():
            self.writer.release()
            self.release()
            raise RuntimeError(
                f"the {self.kind} is in use by another call (on this or another thread); "
                f"it can only be modified while nothing else uses it"
            )
        return handle

    def release_exclusive(self) -> None:
        self.writing = False
        self.writer.release()
        self.release()

    def _release_now(self) -> None:
        try:
            handle = self.unfreed.pop()
        except IndexError:  # released already (by another thread)
            return
        free, self.free = self.free, None
        self.handle = None
        try:
            if free is not None:
                free(handle)
        finally:
            self.keep = None

    @property
    def released(self) -> bool:
        return not self.unfreed

    __enter__ = acquire

    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None:
        self.release()


class _LockedHandle(_Handle):
    """:class:`_Handle` with its counting under a lock, for interpreters without a GIL."""

    __slots__ = ("lock",)

    def __init__(
        self, handle: Any, free: Callable[[Any], None], kind: str, keep: Any = None
    ) -> None:
        super().__init__(handle, free, kind, keep)
        self.lock = threading.Lock()

    def acquire(self) -> Any:
        with self.lock:
            if self.closed or self.writing:
                raise self._refusal()
            self.uses.append(None)
            return self.handle

    def release(self) -> None:
        with self.lock:
            self.uses.pop()
            last = self.closed and not self.uses
        if last:
            self._release_now()

    def call(self, function: Callable[[Any, Any, Any], Any], a: Any, b: Any) -> Any:
        handle = self.acquire()
        try:
            return function(handle, a, b)
        finally:
            self.release()

    def close(self) -> None:
        with self.lock:
            self.closed = True
            last = not self.uses
        if last:
            self._release_now()

    def _start_writing(self) -> bool:
        with self.lock:
            return super()._start_writing()

    __enter__ = acquire


def _gil_disabled() -> bool:
    is_gil_enabled = getattr(sys, "_is_gil_enabled", None)
    return is_gil_enabled is not None and not is_gil_enabled()


#: The state class new handles get (tests may switch it to exercise the other one).
HANDLE_CLASS: Type[_Handle] = _LockedHandle if _gil_disabled() else _Handle


class _Exclusive:
    """The context manager of one exclusive use (see :meth:`_Handle.acquire_exclusive`)."""

    __slots__ = ("state",)

    def __init__(self, state: _Handle) -> None:
        self.state = state

    def __enter__(self) -> Any:
        return self.state.acquire_exclusive()

    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None:
        self.state.release_exclusive()


class OwnedHandle:
    """Owns one C handle and releases it exactly once.

    The handle is released by :meth:`close`, on leaving a ``with`` block, or, as a fallback,
    when the object is garbage-collected. Using the object after :meth:`close` raises
    :class:`ValueError` (like a closed file). ``close()`` is safe at any time, from any
    thread, also while calls using the object are running (on other threads, or a call
    whose callback closes it): those calls finish with the C object, which is released when
    the last of them returns.
    """

    _state: Optional[_Handle] = None
    _kind: str = "handle"

    def _adopt(self, handle: Any, free: Callable[[Any], None], keep: Any = None) -> None:
        self._state = HANDLE_CLASS(handle, free, self._kind, keep)

    def _borrow(self) -> _Handle:
        """The context manager of one use: ``with self._borrow() as handle: ...`` (the C
        object stays alive until the block ends; :class:`ValueError` when closed)."""
        state = self._state
        if state is None:
            raise ValueError(f"operation on a closed {self._kind}")
        return state

    def _borrow_exclusive(self) -> _Exclusive:
        """Like :meth:`_borrow` for a call that needs exclusive access to the handle (a
        non-const handle in the C API): :class:`RuntimeError` instead of a data race when
        another use is outstanding."""
        return _Exclusive(self._borrow())

    @property
    def closed(self) -> bool:
        """``True`` once :meth:`close` was called (the C object is then released, at once or
        when the last call using it returns)."""
        state = self._state
        return state is None or state.closed

    @property
    def _released(self) -> bool:
        """Whether the C object has been released (``closed`` and no use outstanding)."""
        state = self._state
        return state is None or state.released

    @property
    def _free(self) -> Optional[Callable[[Any], None]]:
        """The function releasing the C object (``None`` once called); tests replace it to
        watch the release."""
        state = self._state
        return None if state is None else state.free

    @_free.setter
    def _free(self, free: Callable[[Any], None]) -> None:
        state = self._borrow()
        state.free = free

    def close(self) -> None:
        """Releases the underlying C object: now, or when the last call using it returns.
        Idempotent; new uses raise :class:`ValueError` from now on."""
        state = self._state
        if state is not None:  # None: construction failed before a handle was adopted
            state.close()

    def __enter__(self: _Self) -> _Self:
        if self.closed:
            raise ValueError(f"operation on a closed {self._kind}")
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


class borrowed:
    """One use of each of several objects for one call::

        with borrowed(body, scene) as (body_handle, scene_handle):
            ...

    ``None`` entries give ``None`` (a NULL handle). Raises :class:`ValueError` (and holds
    nothing) when one of them is closed.
    """

    __slots__ = ("objects", "states")

    def __init__(self, *objects: Optional[OwnedHandle]) -> None:
        self.objects = objects
        self.states: List[_Handle] = []

    def __enter__(self) -> Tuple[Any, ...]:
        handles: List[Any] = []
        try:
            for obj in self.objects:
                if obj is None:
                    handles.append(None)
                    continue
                state = obj._borrow()
                handles.append(state.acquire())
                self.states.append(state)
        except BaseException:
            self._release()
            raise
        return tuple(handles)

    def _release(self) -> None:
        states = self.states
        while states:
            states.pop().release()

    def __exit__(
        self,
        exc_type: Optional[Type[BaseException]],
        exc: Optional[BaseException],
        tb: Optional[TracebackType],
    ) -> None:
        self._release()
