"""Conversion of array-like arguments into the contiguous numpy arrays the C API reads."""

from __future__ import annotations

from typing import Any, Optional, Tuple

import numpy as np
import numpy.typing as npt

from ._errors import VM_ERR_INVALID_ARGUMENT, VM_ERR_INVALID_MESH
from ._lib import make_error

#: Largest value a ``uint32_t`` triangle index can hold.
UINT32_MAX = 0xFFFFFFFF


def float_array(value: npt.ArrayLike, shape_tail: Tuple[int, ...], name: str) -> np.ndarray:
    """``value`` as a C-contiguous float64 array of shape ``(n, *shape_tail)``.

    ``shape_tail == ()`` asks for a vector ``(n,)``. An empty input of any shape becomes an
    empty array of the right shape. Raises :class:`InvalidArgumentError` for anything else.
    """
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT, f"{name}: cannot be read as an array of float64 ({exc})"
        ) from exc
    if array.size == 0:
        array = array.reshape((0, *shape_tail))
    expected = "(n, " + ", ".join(str(d) for d in shape_tail) + ")" if shape_tail else "(n,)"
    if array.ndim != 1 + len(shape_tail) or tuple(array.shape[1:]) != tuple(shape_tail):
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{name}: expected an array of shape {expected}, got shape {array.shape}",
        )
    return np.ascontiguousarray(array)


def triangle_array(value: npt.ArrayLike, name: str) -> np.ndarray:
    """``value`` as a C-contiguous ``(m, 3)`` uint32 array of vertex indices.

    The input must hold integers (any integer dtype). Negative indices and indices beyond
    ``uint32_t`` are rejected with :class:`InvalidMeshError` *before* the cast, so they cannot
    wrap around into valid-looking indices; the library checks the rest (index < vertex count).
    """
    array = np.asarray(value)
    if array.size == 0:
        array = array.reshape((0, 3)).astype(np.uint32)
    if array.dtype.kind not in "iu":
        raise TypeError(
            f"{name}: vertex indices must be integers, got an array of dtype {array.dtype}"
        )
    if array.ndim != 2 or array.shape[1] != 3:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{name}: expected an array of shape (m, 3), got shape {array.shape}",
        )
    if array.size:
        bad = np.argwhere((array < 0) | (array > UINT32_MAX))
        if bad.size:
            row, col = (int(i) for i in bad[0])
            raise make_error(
                VM_ERR_INVALID_MESH,
                f"{name}[{row}, {col}] = {int(array[row, col])} is not a valid vertex index "
                f"(indices must lie in [0, vertex count) and fit in uint32); "
                f"{len(bad)} such index(es) in total",
            )
    return np.ascontiguousarray(array, dtype=np.uint32)


def optional_float_vector(value: Optional[npt.ArrayLike], length: int, name: str) -> Any:
    """``None``, or ``value`` as a contiguous float64 vector of exactly ``length`` entries."""
    if value is None:
        return None
    array = float_array(value, (), name)
    if array.shape[0] != length:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{name}: expected {length} entries, got {array.shape[0]}",
        )
    return array


def readonly(array: np.ndarray) -> np.ndarray:
    """Marks ``array`` read-only and returns it."""
    array.flags.writeable = False
    return array
