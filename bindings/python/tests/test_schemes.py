"""CMD curve schemes, the E3 and smoothing energies, and motion smoothing through the binding."""

from __future__ import annotations

import numpy as np
import pytest
import varmotion as vm
from helpers import axis_angle, same_rotation_error

SCHEMES = [
    ({"curve_scheme": "cubic"}, "cubic", True),
    ({"curve_scheme": "bspline", "bspline_degree": 2}, "bspline", False),
    ({"curve_scheme": "bspline", "bspline_degree": 4, "bspline_knots": "chord_length"}, "bspline", False),
    ({"curve_scheme": "tension", "spline_tension": 3.0}, "tension", True),
    ({"curve_scheme": "nu_spline", "nu": [0.0, 5.0, 10.0, 5.0, 0.0]}, "nu_spline", True),
    ({"curve_scheme": "subdivision", "subdivision_rounds": 4}, "subdivision", True),
]


def _barycenters(body: vm.Body, motion: vm.Motion) -> np.ndarray:
    return vm.transform_points(
        motion.quaternions, motion.translations, body.mass_properties().barycenter
    )


@pytest.mark.parametrize("options, name, interpolating", SCHEMES, ids=lambda v: str(v))
def test_every_scheme_runs_and_reports_itself(
    l_body: vm.Body, keys: tuple, options: dict, name: str, interpolating: bool
) -> None:
    q, t = keys
    cmd = vm.solve(l_body, q, t, method="cmd", **options)
    assert cmd.report.curve_scheme == name
    assert cmd.report.keys_interpolated is interpolating
    assert cmd.report.medial_axis_refinements is not None
    vmd = vm.solve(l_body, q, t, method="vmd", **options)
    assert vmd.report.curve_scheme == name
    assert vmd.report.keys_interpolated  # VMD always interpolates
    assert vmd.report.converged
    idx = vmd.key_indices
    assert same_rotation_error(vmd.quaternions[idx], q) <= 1e-9
    np.testing.assert_allclose(vmd.translations[idx], t, atol=1e-9, rtol=0)


def test_linear_bspline_with_chord_length_knots_is_the_key_polygon(l_body: vm.Body, keys: tuple) -> None:
    # Degree 1 with chord-length parameters: vertex i of the control polygon sits at the
    # chord-length time of key i, which is the key time when times=None.
    q, t = keys
    m = vm.solve(
        l_body, q, t, method="cmd", curve_scheme="bspline", bspline_degree=1, bspline_knots="chord_length"
    )
    assert m.report.keys_interpolated
    # Barycenters move on straight lines between the key barycenters.
    b = _barycenters(l_body, m)
    for k0, k1 in zip(m.key_indices[:-1], m.key_indices[1:]):
        seg = b[k0 : k1 + 1]
        d = seg[-1] - seg[0]
        off = np.cross(seg - seg[0], d) / np.linalg.norm(d)
        assert np.abs(off).max() <= 1e-9


def test_nu_zero_is_the_cubic_spline(l_body: vm.Body, keys: tuple) -> None:
    cubic = vm.solve(l_body, *keys, method="cmd")
    for nu in (None, 0.0, [0.0] * 5):
        m = vm.solve(l_body, *keys, method="cmd", curve_scheme="nu_spline", nu=nu)
        np.testing.assert_allclose(m.translations, cubic.translations, atol=1e-12, rtol=0)
        assert same_rotation_error(m.quaternions, cubic.quaternions) <= 1e-12


def test_subdivision_default_count_is_its_points(l_body: vm.Body, keys: tuple) -> None:
    m = vm.solve(l_body, *keys, method="cmd", curve_scheme="subdivision", subdivision_rounds=3)
    assert len(m) == 4 * 8 + 1
    np.testing.assert_array_equal(m.key_indices, np.arange(5) * 8)


def test_e3_and_smoothing_energies(l_body: vm.Body, keys: tuple) -> None:
    e3 = vm.solve(l_body, *keys, energy="e3")
    assert e3.report.energy == "e3" and e3.report.converged and e3.report.keys_interpolated
    e2 = vm.solve(l_body, *keys, energy="e2", tolerance=1e-10)
    previous = np.inf
    for mu in (1e1, 1e3, 1e5):
        s = vm.solve(l_body, *keys, energy="smoothing", smoothing_weight=mu, tolerance=1e-10)
        assert s.report.energy == "smoothing"
        assert s.report.converged
        assert not s.report.keys_interpolated
        gap = np.abs(s.translations - e2.translations).max()
        assert gap < previous
        previous = gap
    assert previous < 1e-3


def _noisy(n: int, seed: int) -> tuple:
    rng = np.random.default_rng(seed)
    u = np.linspace(0.0, 4.0, n)
    q = np.array([axis_angle([0.3, 1.0, 0.2], 0.5 * x + 0.02 * rng.normal()) for x in u])
    t = np.stack([2.0 * u, np.sin(1.5 * u), 0.3 * u * u], axis=1) + 0.01 * rng.normal(size=(n, 3))
    return q, t, u


def test_smooth_motion_lowers_e2_and_keeps_fixed_poses(l_body: vm.Body) -> None:
    q, t, u = _noisy(301, 3)
    fixed = np.zeros(301, dtype=bool)
    fixed[::50] = True
    fixed[-1] = True
    m = vm.smooth_motion(l_body, q, t, times=u, fixed=fixed, max_iterations=5)
    r = m.report
    assert r.energy_final * 10 <= r.energy_initial
    assert r.curve_scheme == "none" and r.method == "vmd"
    np.testing.assert_array_equal(m.key_indices, np.flatnonzero(fixed))
    np.testing.assert_array_equal(m.translations[fixed], t[fixed])
    assert same_rotation_error(m.quaternions[fixed], q[fixed]) <= 1e-15
    np.testing.assert_array_equal(m.times, u)
    # 0/1 integers work like booleans.
    m2 = vm.smooth_motion(l_body, q, t, times=u, fixed=fixed.astype(np.int64), max_iterations=5)
    np.testing.assert_array_equal(m2.translations, m.translations)


def test_smooth_motion_with_the_smoothing_energy_needs_no_fixed_pose(l_body: vm.Body) -> None:
    q, t, u = _noisy(120, 4)
    m = vm.smooth_motion(l_body, q, t, times=u, energy="smoothing", smoothing_weight=1e4)
    assert m.report.converged and m.report.energy_final < m.report.energy_initial
    assert len(m.key_indices) == 0


def test_smooth_motion_errors(l_body: vm.Body) -> None:
    q, t, u = _noisy(40, 5)
    fixed = np.zeros(40, dtype=bool)
    fixed[[0, 20, 39]] = True
    with pytest.raises(vm.InvalidArgumentError, match="mask_len"):
        vm.smooth_motion(l_body, q, t, times=u, fixed=fixed[:-1])
    with pytest.raises(vm.InvalidArgumentError, match=r"fixed\[3\]"):
        bad = fixed.astype(np.int32)
        bad[3] = 2
        vm.smooth_motion(l_body, q, t, times=u, fixed=bad)
    with pytest.raises(TypeError):
        vm.smooth_motion(l_body, q, t, times=u, fixed=fixed.astype(float))
    with pytest.raises(vm.InvalidArgumentError, match="fixed poses"):
        vm.smooth_motion(l_body, q, t, times=u, fixed=None)
    with pytest.raises(vm.InvalidArgumentError, match="count"):
        vm.smooth_motion(l_body, q[:2], t[:2], fixed=[True, True])
    with pytest.raises(vm.InvalidArgumentError, match="times"):
        vm.smooth_motion(l_body, q, t, times=u[:-1], fixed=fixed)
    with pytest.raises(vm.InvalidArgumentError, match="smoothing"):
        vm.smooth_motion(l_body, q, t, times=u, energy="smoothing", smoothing_weight=0.0)
    with pytest.raises(vm.CancelledError):
        vm.smooth_motion(l_body, q, t, times=u, fixed=fixed, progress=lambda p: True)
    with pytest.raises(TypeError):
        vm.smooth_motion("body", q, t, fixed=fixed)  # type: ignore[arg-type]
