"""Small quaternion helpers for working with motions in numpy."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

__all__ = ["quaternion_to_matrix", "transform_points"]


def quaternion_to_matrix(quaternions: npt.ArrayLike) -> np.ndarray:
    """Rotation matrices of unit quaternions (w, x, y, z).

    Args:
        quaternions: ``(..., 4)`` quaternions, w first; they are normalised first.

    Returns:
        ``(..., 3, 3)`` rotation matrices ``R`` with ``x_world = R @ x_body + translation``.
    """
    q = np.asarray(quaternions, dtype=np.float64)
    if q.shape[-1:] != (4,):
        raise ValueError(f"quaternions: expected shape (..., 4), got {q.shape}")
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    matrix = np.empty(q.shape[:-1] + (3, 3))
    matrix[..., 0, 0] = 1 - 2 * (y * y + z * z)
    matrix[..., 0, 1] = 2 * (x * y - w * z)
    matrix[..., 0, 2] = 2 * (x * z + w * y)
    matrix[..., 1, 0] = 2 * (x * y + w * z)
    matrix[..., 1, 1] = 1 - 2 * (x * x + z * z)
    matrix[..., 1, 2] = 2 * (y * z - w * x)
    matrix[..., 2, 0] = 2 * (x * z - w * y)
    matrix[..., 2, 1] = 2 * (y * z + w * x)
    matrix[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return matrix


def transform_points(
    quaternions: npt.ArrayLike, translations: npt.ArrayLike, points: npt.ArrayLike
) -> np.ndarray:
    """World coordinates of body points under poses: ``R(q) @ p + t``.

    Args:
        quaternions: ``(n, 4)`` unit quaternions (w, x, y, z), e.g. ``motion.quaternions``.
        translations: ``(n, 3)`` translations, e.g. ``motion.translations``.
        points: ``(p, 3)`` or ``(3,)`` points in body coordinates.

    Returns:
        ``(n, p, 3)`` world points, or ``(n, 3)`` for a single ``(3,)`` point.
    """
    rotations = quaternion_to_matrix(quaternions)
    t = np.asarray(translations, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 1:
        world: np.ndarray = np.einsum("nij,j->ni", rotations, p) + t
    else:
        world = np.einsum("nij,pj->npi", rotations, p) + t[:, None, :]
    return world
