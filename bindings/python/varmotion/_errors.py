"""Exceptions raised by the varmotion binding, one class per ``vm_status`` value.

Every failing C call becomes a :class:`VarmotionError` subclass that carries the status code,
its name (``"VM_ERR_INVALID_ARGUMENT"``, ...) and the library's message for the failed call.
Arguments that the binding itself rejects before calling the library (wrong array shapes,
unknown option strings, ...) raise the same classes, so one ``except`` clause covers both.
"""

from __future__ import annotations

from typing import Any, Dict, Optional, Tuple, Type

__all__ = [
    "VarmotionError",
    "NullPointerError",
    "InvalidArgumentError",
    "InvalidMeshError",
    "KeyCollisionError",
    "InfeasibleError",
    "CancelledError",
    "BufferTooSmallError",
    "UnsupportedError",
    "LimitError",
    "InternalError",
]

VM_OK = 0
VM_ERR_NULL = 1
VM_ERR_INVALID_ARGUMENT = 2
VM_ERR_INVALID_MESH = 3
VM_ERR_KEY_COLLISION = 4
VM_ERR_INFEASIBLE = 5
VM_ERR_CANCELLED = 6
VM_ERR_BUFFER_TOO_SMALL = 7
VM_ERR_UNSUPPORTED = 8
VM_ERR_LIMIT = 9
VM_ERR_INTERNAL = 10
VM_ERR_NEAR_MEDIAL_AXIS = 11

#: Status names as defined by ``include/varmotion.h``; used when an exception is built without
#: the library's ``vm_status_name`` at hand (the library's name wins when it is available).
STATUS_NAMES: Dict[int, str] = {
    VM_OK: "VM_OK",
    VM_ERR_NULL: "VM_ERR_NULL",
    VM_ERR_INVALID_ARGUMENT: "VM_ERR_INVALID_ARGUMENT",
    VM_ERR_INVALID_MESH: "VM_ERR_INVALID_MESH",
    VM_ERR_KEY_COLLISION: "VM_ERR_KEY_COLLISION",
    VM_ERR_INFEASIBLE: "VM_ERR_INFEASIBLE",
    VM_ERR_CANCELLED: "VM_ERR_CANCELLED",
    VM_ERR_BUFFER_TOO_SMALL: "VM_ERR_BUFFER_TOO_SMALL",
    VM_ERR_UNSUPPORTED: "VM_ERR_UNSUPPORTED",
    VM_ERR_LIMIT: "VM_ERR_LIMIT",
    VM_ERR_INTERNAL: "VM_ERR_INTERNAL",
    VM_ERR_NEAR_MEDIAL_AXIS: "VM_ERR_NEAR_MEDIAL_AXIS",
}


class VarmotionError(Exception):
    """A varmotion call failed.

    Attributes:
        status: the ``vm_status`` code (an ``int``, e.g. 2 for ``VM_ERR_INVALID_ARGUMENT``).
        status_name: the status' name as given by ``vm_status_name``.
        message: the human-readable message of the failed call (``vm_last_error_message``,
            read right after the call on the calling thread), or the binding's own message
            when the binding rejected an argument before calling the library.

    Subclasses exist for every status the library defines; a status unknown to this binding
    (from a newer library) raises :class:`VarmotionError` itself.
    """

    #: The status this class stands for (``None`` for the base class).
    STATUS: Optional[int] = None

    status: int
    status_name: str
    message: str

    def __init__(
        self, message: str = "", status: Optional[int] = None, status_name: Optional[str] = None
    ) -> None:
        if status is None:
            status = type(self).STATUS
            if status is None:
                raise TypeError("VarmotionError needs a status code")
        if status_name is None:
            status_name = STATUS_NAMES.get(status, "VM_ERR_UNKNOWN")
        super().__init__(message, status, status_name)
        self.status = status
        self.status_name = status_name
        self.message = message

    def __str__(self) -> str:
        if self.message:
            return f"{self.status_name}: {self.message}"
        return self.status_name

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.message!r}, status={self.status})"

    def __reduce__(self) -> Tuple[Any, ...]:
        return (type(self), (self.message, self.status, self.status_name))


class NullPointerError(VarmotionError):
    """``VM_ERR_NULL``: a required pointer was NULL (a binding bug if it ever reaches you)."""

    STATUS = VM_ERR_NULL


class InvalidArgumentError(VarmotionError, ValueError):
    """``VM_ERR_INVALID_ARGUMENT``: an argument is outside its domain (NaN, bad quaternion norm,
    times not increasing, too few keys, unknown option, ...). Also a :class:`ValueError`."""

    STATUS = VM_ERR_INVALID_ARGUMENT


class InvalidMeshError(VarmotionError):
    """``VM_ERR_INVALID_MESH``: non-finite vertex, index out of range, open or inconsistently
    oriented surface, or zero volume."""

    STATUS = VM_ERR_INVALID_MESH


class KeyCollisionError(VarmotionError):
    """``VM_ERR_KEY_COLLISION``: a key pose penetrates an obstacle or violates the clearance."""

    STATUS = VM_ERR_KEY_COLLISION


class InfeasibleError(VarmotionError):
    """``VM_ERR_INFEASIBLE``: no motion satisfying the constraints was found."""

    STATUS = VM_ERR_INFEASIBLE


class CancelledError(VarmotionError):
    """``VM_ERR_CANCELLED``: the progress callback asked to cancel the solve."""

    STATUS = VM_ERR_CANCELLED


class BufferTooSmallError(VarmotionError):
    """``VM_ERR_BUFFER_TOO_SMALL``: an output buffer was too small (a binding bug if seen)."""

    STATUS = VM_ERR_BUFFER_TOO_SMALL


class UnsupportedError(VarmotionError):
    """``VM_ERR_UNSUPPORTED``: a method or option that the library does not implement yet
    (obstacle avoidance, E3, smoothing splines, ...)."""

    STATUS = VM_ERR_UNSUPPORTED


class LimitError(VarmotionError):
    """``VM_ERR_LIMIT``: a size the library refuses or cannot allocate."""

    STATUS = VM_ERR_LIMIT


class InternalError(VarmotionError):
    """``VM_ERR_INTERNAL``: a caught panic or broken invariant inside the library; please
    report it."""

    STATUS = VM_ERR_INTERNAL


class NearMedialAxisError(VarmotionError):
    """``VM_ERR_NEAR_MEDIAL_AXIS``: the closest rigid pose to an affine map is (nearly) not
    unique (``Body.project``)."""

    STATUS = VM_ERR_NEAR_MEDIAL_AXIS


ERROR_CLASSES: Dict[int, Type[VarmotionError]] = {
    VM_ERR_NULL: NullPointerError,
    VM_ERR_INVALID_ARGUMENT: InvalidArgumentError,
    VM_ERR_INVALID_MESH: InvalidMeshError,
    VM_ERR_KEY_COLLISION: KeyCollisionError,
    VM_ERR_INFEASIBLE: InfeasibleError,
    VM_ERR_CANCELLED: CancelledError,
    VM_ERR_BUFFER_TOO_SMALL: BufferTooSmallError,
    VM_ERR_UNSUPPORTED: UnsupportedError,
    VM_ERR_LIMIT: LimitError,
    VM_ERR_INTERNAL: InternalError,
    VM_ERR_NEAR_MEDIAL_AXIS: NearMedialAxisError,
}
assert all(cls.STATUS == status for status, cls in ERROR_CLASSES.items())


def error_for_status(
    status: int, message: str, status_name: Optional[str] = None
) -> VarmotionError:
    """Builds the exception for a non-zero ``status`` (the base class for unknown codes)."""
    cls = ERROR_CLASSES.get(status, VarmotionError)
    return cls(message, status, status_name)
