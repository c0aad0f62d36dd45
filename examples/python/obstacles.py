#!/usr/bin/env python3
"""varmotion among obstacles: a box moving past a row of pillars, and a point path around them.

Run from the repository root after `cargo build --release`:

    PYTHONPATH=bindings/python python examples/python/obstacles.py

(without PYTHONPATH the script falls back to the repository's bindings/python). The
unconstrained VMD motion through the keys runs into the pillars; the enclosing-ball method
(VMDPO I, thesis Alg. 7) keeps the body's bounding ball about its barycenter `clearance` away
from them, certified along the whole motion, at a price in energy E2. The script prints both
energies, the clearance measured and certified, and how the time was spent; then it plans a
point path around the same pillars (VCDPO, Alg. 6).
"""

from __future__ import annotations

import sys
from pathlib import Path

try:
    import varmotion as vm
except ImportError:
    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bindings" / "python"))
    import varmotion as vm

import numpy as np


def box(center, half):
    """A closed, outward-oriented box with half-extents ``half``: (vertices, triangles)."""
    bits = np.array([[i & 1, i >> 1 & 1, i >> 2 & 1] for i in range(8)])
    signs = 2 * bits - 1
    vertices = np.asarray(center, dtype=float) + signs * np.asarray(half, dtype=float)
    triangles = np.array(
        [
            [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
            [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
        ]
    )
    return vertices, triangles


def rotation(axis, angle):
    """Unit quaternion (w, x, y, z) of a rotation by ``angle`` radians about ``axis``."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def main() -> int:
    clearance = 0.05
    scene = vm.Scene()
    for k in range(4):  # four pillars in a row along x, staggered in y
        scene.add_obstacle(*box([-1.5 + k, 0.1 * (k % 2), 0.0], [0.2, 0.2, 1.5]))
    body = vm.Body.from_mesh(*box([0, 0, 0], [0.35, 0.15, 0.1]))
    quaternions = [
        rotation([0, 0, 1], 0.0),
        rotation([0.3, 1.0, 0.2], 1.2),
        rotation([1, 0, 0], 2.0),
        rotation([0, 0, 1], -0.5),
    ]
    translations = [[-3.0, -1.2, 0.0], [-0.5, 1.4, 0.3], [1.0, -1.3, -0.2], [3.0, 1.0, 0.0]]

    free = vm.solve(body, quaternions, translations, method="vmd")
    deepest = min(scene.distance(body, q, t) for q, t in zip(free.quaternions, free.translations))
    print(f"unconstrained VMD: E2 {free.report.energy_final:.6g}, "
          f"signed distance down to {deepest:.3f} (it runs into the pillars)")
    try:
        vm.solve(body, quaternions, translations, scene=scene, method="vmd", clearance=clearance)
    except vm.InfeasibleError as error:
        print(f"method='vmd' in the scene: {error.status_name}")

    motion = vm.solve(
        body, quaternions, translations, scene=scene, method="enclosing_ball", clearance=clearance
    )
    r = motion.report
    print(f"{r.method}: E2 {r.energy_final:.6g} (unconstrained {r.energy_unconstrained:.6g}, "
          f"+{r.energy_final / r.energy_unconstrained - 1:.0%})")
    print(f"  clearance {clearance}: measured {r.min_clearance:.4f} at the poses and 9 points "
          f"between each, certified >= {r.certified_clearance:.4f} everywhere "
          f"({'certified' if r.certified else 'not certified'}: the ball of radius "
          f"{r.enclosing_radius:.3f} about the barycenter)")
    print(f"  {r.iterations} iterations, {r.seconds:.3f} s of which {r.distance_seconds:.3f} s "
          f"distance work; {r.geodesic_intervals} key intervals started from a geodesic, "
          f"last blend radius {r.blend_radius:.2g}")
    auto = vm.solve(body, quaternions, translations, scene=scene, clearance=clearance)
    print(f"method='auto' chose {auto.report.method}")

    points = [[-3.0, -0.1, 0.0], [0.0, 0.0, 0.2], [3.0, 0.1, 0.0]]
    try:
        path = vm.plan_path(points, scene=scene, clearance=clearance)
    except vm.InfeasibleError as error:
        # Too few points to certify the spline between them: more points may resolve it.
        print(f"point path with the default 101 points: {error.status_name}; with 201:")
        path = vm.plan_path(points, scene=scene, clearance=clearance, sample_count=201)
    p = path.report
    print(f"point path: {len(path)} points, E2 {p.energy_final:.6g} (unconstrained "
          f"{p.energy_unconstrained:.6g}), closest point {p.min_distance:.4f}, spline certified "
          f">= {p.certified_clearance:.4f}; keys at points {path.key_indices.tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
