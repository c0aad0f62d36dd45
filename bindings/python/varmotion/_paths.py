"""File path arguments for the C API (NUL-terminated UTF-8)."""

from __future__ import annotations

import os
from typing import Union

from ._errors import VM_ERR_INVALID_ARGUMENT

#: What the file functions accept as a path.
PathLike = Union[str, "os.PathLike[str]"]


def path_bytes(path: PathLike, name: str = "path") -> bytes:
    """``path`` as the NUL-terminated UTF-8 bytes the library expects.

    Raises :class:`~varmotion.InvalidArgumentError` for a path that is not valid UTF-8 or
    contains a NUL character, and :class:`TypeError` for anything that is not a path.
    """
    from ._lib import make_error

    value = os.fspath(path)
    if isinstance(value, bytes):
        raise TypeError(f"{name}: pass a str or os.PathLike[str], not bytes")
    try:
        encoded = value.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise make_error(VM_ERR_INVALID_ARGUMENT, f"{name} {value!r} is not valid UTF-8: {exc}")
    if b"\0" in encoded:
        raise make_error(VM_ERR_INVALID_ARGUMENT, f"{name} {value!r} contains a NUL character")
    return encoded
