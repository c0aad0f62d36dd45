"""Geometry built in code for the tests: meshes, point clouds, quaternions, key poses.

Everything here is computed independently of the library (plain numpy), so that tests can
compare the library's answers against it.
"""

from __future__ import annotations

from typing import Tuple

import numpy as np

REPO_ROOT_MARKERS = ("Cargo.toml", "include")


def box_mesh(a: float, b: float, c: float, center=(0.0, 0.0, 0.0)) -> Tuple[np.ndarray, np.ndarray]:
    """A closed, outward-oriented box with half-extents (a, b, c): 8 vertices, 12 triangles."""
    v = np.array(
        [
            [-a, -b, -c],
            [a, -b, -c],
            [a, b, -c],
            [-a, b, -c],
            [-a, -b, c],
            [a, -b, c],
            [a, b, c],
            [-a, b, c],
        ]
    ) + np.asarray(center, dtype=float)
    f = np.array(
        [
            [0, 2, 1], [0, 3, 2],  # z = -c
            [4, 5, 6], [4, 6, 7],  # z = +c
            [0, 1, 5], [0, 5, 4],  # y = -b
            [1, 2, 6], [1, 6, 5],  # x = +a
            [2, 3, 7], [2, 7, 6],  # y = +b
            [3, 0, 4], [3, 4, 7],  # x = -a
        ]
    )
    return v, f


#: The L-shaped polygon (counter-clockwise) used for the prism: the union of the rectangles
#: [0, 2] x [0, 1] and [0, 1] x [1, 3].
L_POLYGON = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [1.0, 1.0], [1.0, 3.0], [0.0, 3.0]])
#: A triangulation of L_POLYGON (a fan from its reflex corner 3), counter-clockwise.
L_CAP = np.array([[3, 4, 5], [3, 5, 0], [3, 0, 1], [3, 1, 2]])


def l_prism_mesh(height: float = 0.5) -> Tuple[np.ndarray, np.ndarray]:
    """The L-shaped polygon extruded over z in [0, height]: a closed, outward-oriented mesh."""
    n = len(L_POLYGON)
    bottom = np.column_stack([L_POLYGON, np.zeros(n)])
    top = np.column_stack([L_POLYGON, np.full(n, height)])
    vertices = np.vstack([bottom, top])
    triangles = [tri[::-1] for tri in L_CAP]  # bottom cap faces -z
    triangles += [tri + n for tri in L_CAP]  # top cap faces +z
    for i in range(n):
        j = (i + 1) % n
        triangles.append(np.array([i, j, j + n]))
        triangles.append(np.array([i, j + n, i + n]))
    return vertices, np.array(triangles)


def l_prism_mass_properties(height: float = 0.5) -> Tuple[float, np.ndarray, np.ndarray]:
    """(mass, barycenter, central second-moment tensor J) of :func:`l_prism_mesh`, composed
    from its two boxes with the parallel-axis theorem."""
    boxes = [((0.0, 2.0), (0.0, 1.0)), ((0.0, 1.0), (1.0, 3.0))]
    parts = []
    for (x0, x1), (y0, y1) in boxes:
        widths = np.array([x1 - x0, y1 - y0, height])
        mass = float(np.prod(widths))
        center = np.array([(x0 + x1) / 2, (y0 + y1) / 2, height / 2])
        parts.append((mass, center, np.diag(mass * widths**2 / 12.0)))
    mass = sum(m for m, _, _ in parts)
    barycenter = sum(m * c for m, c, _ in parts) / mass
    j = sum(jj + m * np.outer(c - barycenter, c - barycenter) for m, c, jj in parts)
    return mass, barycenter, j


def l_point_cloud(spacing: float = 0.25) -> np.ndarray:
    """Grid points filling the L-shaped prism of height 0.5 (a body for the point model)."""
    xs = np.arange(0.0, 2.0 + 1e-9, spacing)
    ys = np.arange(0.0, 3.0 + 1e-9, spacing)
    zs = np.array([0.0, 0.25, 0.5])
    points = [
        (x, y, z)
        for x in xs
        for y in ys
        for z in zs
        if (y <= 1.0 + 1e-9) or (x <= 1.0 + 1e-9)
    ]
    return np.array(points)


def signed_volume(vertices: np.ndarray, triangles: np.ndarray) -> float:
    """Volume enclosed by a closed triangle mesh (divergence theorem), positive if outward."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def axis_angle(axis, angle: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` about ``axis``."""
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def qmul(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Hamilton product of quaternions (w, x, y, z)."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return np.array(
        [
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ]
    )


def rotation_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z), written out independently."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z],
        ]
    )


def big_rotation_keys() -> Tuple[np.ndarray, np.ndarray]:
    """Five key poses with large rotations (90–120 degrees between neighbours, about changing
    axes) and translations: the standard example of the tests and the quickstart."""
    steps = [
        axis_angle([1, 0, 0], np.radians(100)),
        axis_angle([0, 1, 0], np.radians(110)),
        axis_angle([0, 0, 1], np.radians(120)),
        axis_angle([1, 1, 0], np.radians(100)),
    ]
    quats = [np.array([1.0, 0.0, 0.0, 0.0])]
    for s in steps:
        quats.append(qmul(quats[-1], s))
    translations = np.array(
        [[0.0, 0.0, 0.0], [3.0, 1.0, 0.0], [5.0, -2.0, 1.0], [8.0, 0.0, 3.0], [10.0, 2.0, 0.0]]
    )
    return np.array(quats), translations


def same_rotation_error(q: np.ndarray, r: np.ndarray) -> float:
    """Distance between quaternions up to sign: min(|q − r|, |q + r|) (row-wise max)."""
    q = np.atleast_2d(q)
    r = np.atleast_2d(r)
    plus = np.linalg.norm(q - r, axis=1)
    minus = np.linalg.norm(q + r, axis=1)
    return float(np.minimum(plus, minus).max())
