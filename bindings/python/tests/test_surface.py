"""Curves on surfaces through the binding: sphere (great circle, Thm. 4), box mesh, implicit
torus via a Python callback, smoothing with fixed points, and the error paths."""

from __future__ import annotations

import numpy as np
import pytest
import varmotion as vm
from helpers import box_mesh

R_BIG, R_SMALL = 2.0, 0.6


def torus_f(p: np.ndarray):
    s = p @ p + R_BIG**2 - R_SMALL**2
    value = s * s - 4.0 * R_BIG**2 * (p[0] ** 2 + p[1] ** 2)
    grad = [
        4.0 * s * p[0] - 8.0 * R_BIG**2 * p[0],
        4.0 * s * p[1] - 8.0 * R_BIG**2 * p[1],
        4.0 * s * p[2],
    ]
    return value, grad


def torus_point(theta: float, phi: float) -> list:
    w = R_BIG + R_SMALL * np.cos(phi)
    return [w * np.cos(theta), w * np.sin(theta), R_SMALL * np.sin(phi)]


def test_sphere_e1_is_the_great_circle_arc_at_constant_speed() -> None:
    c, r = np.array([0.3, -0.2, 0.1]), 1.5
    a = c + r * np.array([1.0, 0.0, 0.0])
    b = c + r * np.array([0.0, np.cos(0.4), np.sin(0.4)])
    with vm.Surface.sphere(c, r) as s:
        curve = vm.curve_on_surface(
            s, [a, b], energy="e1", samples=200, max_iterations=2000, tolerance=1e-10
        )
    assert curve.report.converged
    assert curve.report.energy == "e1"
    assert curve.points.shape == (200, 3)
    # Node i of the arc at constant speed: angle (pi/2) i/199 from a towards b.
    angle = np.linspace(0.0, np.pi / 2, 200)[:, None]
    expected = c + r * (
        np.cos(angle) * np.array([1.0, 0.0, 0.0])
        + np.sin(angle) * np.array([0.0, np.cos(0.4), np.sin(0.4)])
    )
    assert np.max(np.linalg.norm(curve.points - expected, axis=1)) <= 1e-4 * r
    np.testing.assert_allclose(np.linalg.norm(curve.points - c, axis=1), r, atol=1e-12 * r)
    assert list(curve.key_indices) == [0, 199]
    assert curve.params[0] == 0.0


def test_sphere_e2_tangential_fourth_differences_vanish() -> None:
    # Points with equal chords and parameters: every node step is the same, and the discrete
    # E2 gradient at a free node with a full stencil is 2 Δ⁴x / h³; at the optimiser's fixed
    # point it is normal to the sphere (Thm. 4: tangentially cubic).
    lat, step = 0.4, 0.8
    pts = [
        [np.cos(lat) * np.cos(k * step), np.cos(lat) * np.sin(k * step), np.sin(lat)]
        for k in range(4)
    ]
    with vm.Surface.sphere() as s:
        curve = vm.curve_on_surface(
            s, pts, [0.0, 1.0, 2.0, 3.0], samples=121, max_iterations=2000, tolerance=1e-10
        )
    assert curve.report.converged
    x = curve.points
    keys = set(int(k) for k in curve.key_indices)
    assert keys == {0, 40, 80, 120}
    d4 = x[:-4] - 4 * x[1:-3] + 6 * x[2:-2] - 4 * x[3:-1] + x[4:]
    nodes = np.arange(2, len(x) - 2)
    free = np.array([i not in keys for i in nodes])
    n = x[2:-2] / np.linalg.norm(x[2:-2], axis=1)[:, None]
    normal = np.sum(d4 * n, axis=1)
    tangential = np.linalg.norm(d4 - normal[:, None] * n, axis=1)
    assert np.max(np.abs(normal[free])) > 1e-12
    assert np.max(tangential[free]) <= 1e-6 * np.max(np.abs(normal[free]))


def test_closed_curve_through_equator_points_is_the_equator() -> None:
    pts = [[np.cos(a), np.sin(a), 0.0] for a in np.linspace(0, 2 * np.pi, 6)[:-1]]
    with vm.Surface.sphere() as s:
        curve = vm.curve_on_surface(s, pts, cyclic=True, samples=100, tolerance=1e-10)
    assert curve.points.shape == (100, 3)
    assert np.max(np.abs(curve.points[:, 2])) < 1e-9
    start, end = curve.param_range
    assert start == 0.0 and end > curve.params[-1]


def test_box_mesh_curve_stays_on_the_box() -> None:
    v, f = box_mesh(1.0, 2.0, 3.0)
    pts = [[1.0, -1.0, 0.5], [0.2, 2.0, 2.0], [-0.5, 1.0, 3.0]]
    with vm.Surface.mesh(v, f) as s:
        for energy in ("e1", "e2", "e3"):
            curve = vm.curve_on_surface(s, pts, energy=energy, samples=91)
            m = np.max(np.abs(curve.points) / np.array([1.0, 2.0, 3.0]), axis=1)
            np.testing.assert_allclose(m, 1.0, atol=1e-9)
            np.testing.assert_allclose(curve.points[curve.key_indices], pts, atol=1e-12)
            assert curve.report.energy_final <= curve.report.energy_initial
        # The box surface as a mesh: project a point above the +z face.
        np.testing.assert_allclose(s.project([0.1, 0.2, 5.0]), [0.1, 0.2, 3.0], atol=1e-12)


def test_implicit_torus_satisfies_the_equation() -> None:
    calls = []

    def f(p):
        calls.append(1)
        return torus_f(p)

    with vm.Surface.implicit(f, R_BIG + R_SMALL) as s:
        pts = [torus_point(0.0, 0.3), torus_point(0.8, 1.7), torus_point(1.6, 3.0)]
        for energy in ("e1", "e2", "tension"):
            curve = vm.curve_on_surface(
                s, pts, energy=energy, tension_weight=5.0, samples=101, tolerance=1e-10
            )
            assert curve.report.converged
            worst = max(abs(torus_f(p)[0]) for p in curve.points)
            assert worst <= 1e-10
    assert len(calls) > 100


def test_implicit_callback_exception_is_reraised() -> None:
    state = {"n": 0}

    def f(p):
        state["n"] += 1
        if state["n"] > 300:
            raise ValueError("boom from the callback")
        return torus_f(p)

    s = vm.Surface.implicit(f, 2.6)
    with pytest.raises(ValueError, match="boom"):
        vm.curve_on_surface(s, [torus_point(0.0, 0.3), torus_point(1.6, 3.0)], samples=101)
    # The surface stays usable afterwards.
    state["n"] = -(10**9)
    curve = vm.curve_on_surface(s, [torus_point(0.0, 0.3), torus_point(1.6, 3.0)], samples=51)
    assert curve.points.shape == (51, 3)
    s.close()
    with pytest.raises(ValueError, match="closed"):
        s.project([1.0, 0.0, 0.0])

    bad = vm.Surface.implicit(lambda p: (float("nan"), [0.0, 0.0, 1.0]), 1.0)
    with pytest.raises(vm.InvalidArgumentError, match="non-finite"):
        bad.project([1.0, 0.0, 0.0])


def test_smoothing_keeps_fixed_points_and_lowers_energy() -> None:
    n = 41
    a = np.linspace(0.0, 1.5, n)
    z = np.where(np.arange(n) % 2 == 0, 0.05, -0.05)
    fixed = (np.arange(n) % 10 == 0) | (np.arange(n) == n - 1)
    z[fixed] = 0.0
    pts = np.stack([np.cos(a), np.sin(a), z], axis=1)
    pts /= np.linalg.norm(pts, axis=1)[:, None]
    with vm.Surface.sphere() as s:
        out = vm.smooth_curve_on_surface(s, pts, fixed, max_iterations=3)
    assert out.report.initial_curve == "none"
    assert out.report.iterations <= 3
    assert out.report.energy_final < 0.5 * out.report.energy_initial
    np.testing.assert_allclose(out.points[fixed], pts[fixed], atol=1e-15)
    np.testing.assert_allclose(np.linalg.norm(out.points, axis=1), 1.0, atol=1e-12)
    assert list(out.key_indices) == list(np.flatnonzero(fixed))


def test_errors() -> None:
    s = vm.Surface.sphere()
    with pytest.raises(vm.InvalidArgumentError, match="from the surface"):
        vm.curve_on_surface(s, [[1, 0, 0], [0, 1.001, 0]])
    with pytest.raises(vm.InvalidArgumentError):
        vm.curve_on_surface(s, [[1, 0, 0], [np.nan, 0, 0]])
    with pytest.raises(vm.InvalidArgumentError):
        vm.curve_on_surface(s, [[1, 0, 0]])
    with pytest.raises(vm.InvalidArgumentError, match="initial"):
        vm.curve_on_surface(s, [[1, 0, 0], [0, 1, 0]], initial="straight")
    with pytest.raises(vm.InvalidArgumentError):
        vm.curve_on_surface(s, [[1, 0, 0], [0, 1, 0]], [0.0])
    with pytest.raises(vm.UnsupportedError):
        vm.curve_on_surface(s, [[1, 0, 0], [0, 1, 0]], energy="smoothing")
    with pytest.raises(vm.InfeasibleError):
        vm.curve_on_surface(s, [[1, 0, 0], [-1, 0, 0]], initial="projected")
    with pytest.raises(vm.CancelledError):
        vm.curve_on_surface(s, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], progress=lambda p: True)
    with pytest.raises(vm.InvalidArgumentError):
        vm.Surface.sphere(radius=-1.0)
    with pytest.raises(vm.InvalidArgumentError):
        s.project([0.0, 0.0, 0.0])
    v, f = box_mesh(1.0, 1.0, 1.0)
    with pytest.raises(vm.InvalidMeshError):
        vm.Surface.mesh(v, f[1:])
    with pytest.raises(vm.UnsupportedError):
        t = vm.Surface.implicit(torus_f, 2.6)
        vm.curve_on_surface(t, [torus_point(0, 0.3), torus_point(1, 1)], initial="geodesic")
    with pytest.raises(TypeError):
        vm.Surface()
