#!/usr/bin/env python3
"""varmotion quickstart: design a motion of an L-shaped block through five key poses.

Run from the repository root after `cargo build --release`:

    PYTHONPATH=bindings/python python examples/python/quickstart.py

(without PYTHONPATH the script falls back to the repository's bindings/python), or anywhere
with the package installed by `pip install ./bindings/python`. It solves the
same keys with CMD (the projected cubic spline of the keys' affine maps) and VMD (CMD followed
by energy minimisation on the rigid poses) and prints both reports.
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


def l_block(length: float = 2.0, width: float = 1.0, height: float = 0.5):
    """A closed, outward-oriented L-shaped prism: (vertices (12, 3), triangles (20, 3))."""
    top = 1.5 * length
    outline = np.array(
        [[0, 0], [length, 0], [length, width], [width, width], [width, top], [0, top]],
        dtype=float,
    )
    cap = np.array([[3, 4, 5], [3, 5, 0], [3, 0, 1], [3, 1, 2]])  # fan from the inner corner
    n = len(outline)
    vertices = np.vstack(
        [np.column_stack([outline, np.zeros(n)]), np.column_stack([outline, np.full(n, height)])]
    )
    triangles = [tri[::-1] for tri in cap] + [tri + n for tri in cap]
    for i in range(n):
        j = (i + 1) % n
        triangles += [np.array([i, j, j + n]), np.array([i, j + n, i + n])]
    return vertices, np.array(triangles)


def rotation(axis, degrees: float) -> np.ndarray:
    """Unit quaternion (w, x, y, z) turning by `degrees` about `axis`."""
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    half = np.radians(degrees) / 2
    return np.concatenate([[np.cos(half)], np.sin(half) * axis])


def compose(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Quaternion product p q (first q, then p)."""
    pw, pv = p[0], p[1:]
    qw, qv = q[0], q[1:]
    return np.concatenate([[pw * qw - pv @ qv], pw * qv + qw * pv + np.cross(pv, qv)])


def main() -> int:
    print(f"varmotion {vm.__version__} (C ABI {vm.abi_version()}) from {vm.library_path()}")

    body = vm.Body.from_mesh(*l_block())
    props = body.mass_properties()
    print(
        f"body: L-shaped block, volume {props.mass:.4g}, barycenter "
        f"{np.array2string(props.barycenter, precision=3)}, second moments "
        f"{np.array2string(props.second_moments, precision=4)}"
    )

    # Five keys, each turned by 100-120 degrees from the previous one about a new axis.
    turns = [([1, 0, 0], 100), ([0, 1, 0], 110), ([0, 0, 1], 120), ([1, 1, 0], 100)]
    quaternions = [np.array([1.0, 0.0, 0.0, 0.0])]
    for axis, degrees in turns:
        quaternions.append(compose(quaternions[-1], rotation(axis, degrees)))
    translations = [[0, 0, 0], [3, 1, 0], [5, -2, 1], [8, 0, 3], [10, 2, 0]]

    reports = {}
    for method in ("cmd", "vmd"):
        with vm.solve(body, quaternions, translations, method=method, energy="e2") as motion:
            reports[method] = motion.report
            start, end = motion.time_range
            q_mid, t_mid = motion.sample((start + end) / 2)
            print(
                f"\n{method.upper()}: {len(motion)} poses over t in [{start:.3f}, {end:.3f}], "
                f"keys at poses {motion.key_indices.tolist()}"
            )
            print(
                f"  pose at t = {(start + end) / 2:.3f}: rotation "
                f"{np.array2string(q_mid, precision=4)}, translation "
                f"{np.array2string(t_mid, precision=4)}"
            )

    print(f"\n{'':24s}{'CMD':>14s}{'VMD':>14s}")
    rows = [
        ("energy E2 (initial)", "energy_initial", "{:14.6g}"),
        ("energy E2 (final)", "energy_final", "{:14.6g}"),
        ("affine lower bound", "energy_affine", "{:14.6g}"),
        ("iterations", "iterations", "{:14d}"),
        ("converged", "converged", "{!s:>14}"),
        ("residual", "residual", "{:14.3g}"),
        ("seconds", "seconds", "{:14.6f}"),
    ]
    for label, field, fmt in rows:
        values = "".join(fmt.format(getattr(reports[m], field)) for m in ("cmd", "vmd"))
        print(f"  {label:22s}{values}")
    saving = 1 - reports["vmd"].energy_final / reports["cmd"].energy_final
    print(f"\nVMD lowers the CMD energy by {100 * saving:.1f}%.")
    body.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
