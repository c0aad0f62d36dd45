"""Solving: properties of the designed motions (interpolation, rigidity, energies, sampling)."""

from __future__ import annotations

import ctypes
import dataclasses
import gc
import threading

import numpy as np
import pytest
import varmotion as vm
from helpers import (
    axis_angle,
    box_mesh,
    l_prism_mesh,
    qmul,
    rotation_matrix,
    same_rotation_error,
)

#: A tolerance comfortably above the optimiser's rounding floor on every example here.
TOL = 1e-8


def _check_poses(motion: vm.Motion) -> None:
    """Unit, sign-continuous quaternions; finite translations; increasing times."""
    q = motion.quaternions
    assert q.shape == (len(motion), 4) and motion.translations.shape == (len(motion), 3)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    dots = np.einsum("ij,ij->i", q[1:], q[:-1])
    assert np.all(dots >= 0.0), f"sign flip at {np.argmin(dots)}"
    assert np.all(np.isfinite(motion.translations))
    assert np.all(np.diff(motion.times) > 0)


def _check_keys(motion: vm.Motion, quaternions: np.ndarray, translations: np.ndarray) -> None:
    """The output poses at key_indices are the inputs (quaternions up to sign) to 1e-9."""
    idx = motion.key_indices
    assert len(idx) == len(quaternions)
    q_in = quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True)
    assert same_rotation_error(motion.quaternions[idx], q_in) <= 1e-9
    np.testing.assert_allclose(motion.translations[idx], translations, atol=1e-9, rtol=0)


def _slerp(q0: np.ndarray, q1: np.ndarray, tau: np.ndarray) -> np.ndarray:
    if np.dot(q0, q1) < 0:
        q1 = -q1
    omega = np.arccos(np.clip(np.dot(q0, q1), -1.0, 1.0))
    tau = np.asarray(tau)[:, None]
    return (np.sin((1 - tau) * omega) * q0 + np.sin(tau * omega) * q1) / np.sin(omega)


# ----------------------------------------------------------------------------------------------
# Open motions
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("method", ["cmd", "vmd"])
@pytest.mark.parametrize("energy", ["e1", "e2", "tension"])
def test_keys_interpolated_unit_and_sign_continuous(
    l_body: vm.Body, keys: tuple, method: str, energy: str
) -> None:
    quaternions, translations = keys
    motion = vm.solve(
        l_body, quaternions, translations, method=method, energy=energy, tension_weight=0.3
    )
    _check_poses(motion)
    _check_keys(motion, quaternions, translations)
    assert motion.report.keys_interpolated
    assert motion.report.method == method
    assert motion.report.energy == energy
    assert motion.report.curve_scheme == "cubic"


def test_default_sample_count_and_explicit_samples(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    default = vm.solve(box_body, quaternions, translations, method="cmd")
    assert len(default) == 50 * (len(quaternions) - 1) + 1
    assert len(vm.solve(box_body, *keys, method="cmd", samples=0)) == len(default)
    for samples in (9, 10, 77, 300):
        motion = vm.solve(box_body, quaternions, translations, method="vmd", samples=samples)
        assert len(motion) == samples
        assert motion.times.shape == (samples,)
        _check_keys(motion, quaternions, translations)


def test_given_times_are_the_key_times(l_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    times = np.array([0.5, 1.0, 2.5, 3.0, 4.25])
    motion = vm.solve(l_body, quaternions, translations, times=times, method="vmd")
    np.testing.assert_allclose(motion.key_times, times, rtol=0, atol=1e-12)
    assert motion.key_indices[0] == 0 and motion.key_indices[-1] == len(motion) - 1
    assert motion.time_range == (pytest.approx(0.5), pytest.approx(4.25))
    _check_keys(motion, quaternions, translations)


def test_chord_length_times_start_at_zero(l_body: vm.Body, keys: tuple) -> None:
    motion = vm.solve(l_body, *keys, method="cmd")
    assert motion.key_times[0] == 0.0
    assert np.all(np.diff(motion.key_times) > 0)
    assert motion.time_range == (0.0, pytest.approx(motion.times[-1]))


def test_vmd_lowers_the_cmd_energy(l_body: vm.Body, keys: tuple) -> None:
    cmd = vm.solve(l_body, *keys, method="cmd")
    vmd = vm.solve(l_body, *keys, method="vmd")
    assert vmd.report.energy_final < cmd.report.energy_final
    # VMD starts from CMD and never goes below the affine lower bound.
    assert vmd.report.energy_initial == pytest.approx(cmd.report.energy_final, rel=1e-12)
    assert vmd.report.energy_affine <= vmd.report.energy_final
    assert cmd.report.energy_affine <= cmd.report.energy_final
    assert cmd.report.energy_affine == pytest.approx(vmd.report.energy_affine, rel=1e-12)


def test_report_growing_struct_fields() -> None:
    from varmotion import _lib

    r = _lib.vm_report()
    r.struct_size = _lib.field_end(_lib.vm_report, "keys_interpolated")  # an older library
    r.residual_floor = 0.5
    assert vm.Report._from_c(r).residual_floor is None
    r.struct_size = ctypes.sizeof(r)
    assert vm.Report._from_c(r).residual_floor == 0.5
    r.struct_size = 40  # fewer bytes than every ABI-1 library writes
    with pytest.raises(vm.UnsupportedError, match="vm_report"):
        _lib.check_written(r, "vm_report")


def test_cmd_report(box_body: vm.Body, keys: tuple) -> None:
    report = vm.solve(box_body, *keys, method="cmd").report
    assert report.method == "cmd"
    assert report.iterations == 0
    assert report.converged
    assert report.residual == 0.0
    assert report.energy_initial == report.energy_final
    assert report.min_clearance == np.inf
    assert report.certified
    assert report.seconds >= 0.0
    assert report.residual_floor is not None and report.residual_floor >= 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.iterations = 3  # type: ignore[misc]


@pytest.mark.parametrize("tolerance", [None, TOL], ids=["default-tolerance", "tolerance-1e-8"])
@pytest.mark.parametrize("step_rule", ["footpoint_cone", "armijo"])
@pytest.mark.parametrize("body_name", ["box_body", "l_body", "l_cloud_body"])
@pytest.mark.parametrize("cyclic", [False, True], ids=["open", "cyclic"])
def test_vmd_converges(
    request: pytest.FixtureRequest,
    keys: tuple,
    step_rule: str,
    body_name: str,
    cyclic: bool,
    tolerance: object,
) -> None:
    body = request.getfixturevalue(body_name)
    motion = vm.solve(
        body, *keys, method="vmd", step_rule=step_rule, tolerance=tolerance, cyclic=cyclic
    )
    report = motion.report
    assert report.method == "vmd"
    assert report.converged, report
    assert 1 <= report.iterations < vm.DEFAULT_MAX_ITERATIONS
    limit = vm.DEFAULT_TOLERANCE if tolerance is None else tolerance
    assert report.residual <= limit or report.residual <= 4 * report.residual_floor
    assert report.energy_final <= report.energy_initial
    assert report.energy_affine <= report.energy_final


def test_step_rules_agree(l_body: vm.Body, keys: tuple) -> None:
    a = vm.solve(l_body, *keys, method="vmd", step_rule="footpoint_cone", tolerance=TOL)
    b = vm.solve(l_body, *keys, method="vmd", step_rule="armijo", tolerance=TOL)
    assert a.report.energy_final == pytest.approx(b.report.energy_final, rel=1e-7)


def test_auto_is_vmd_without_obstacles(box_body: vm.Body, keys: tuple) -> None:
    assert vm.solve(box_body, *keys).report.method == "vmd"


def test_zero_iterations_keeps_the_cmd_rotations(l_body: vm.Body, keys: tuple) -> None:
    # With max_iterations = 0 the rotations are CMD's; the barycenter path is still replaced by
    # its decoupled optimum (Thm. 6), so the energy is at most CMD's (the header says "the CMD
    # start unoptimised", which holds for the rotations only).
    cmd = vm.solve(l_body, *keys, method="cmd")
    start = vm.solve(l_body, *keys, method="vmd", max_iterations=0)
    assert start.report.method == "vmd"
    assert start.report.iterations == 0
    assert start.report.energy_initial == pytest.approx(cmd.report.energy_final, rel=1e-12)
    assert start.report.energy_final <= cmd.report.energy_final * (1 + 1e-12)
    assert same_rotation_error(start.quaternions, cmd.quaternions) <= 1e-12


def test_tension_with_zero_weight_is_e2(l_body: vm.Body, keys: tuple) -> None:
    e2 = vm.solve(l_body, *keys, energy="e2", method="vmd", tolerance=TOL)
    t0 = vm.solve(l_body, *keys, energy="tension", tension_weight=0.0, method="vmd", tolerance=TOL)
    assert t0.report.energy == "tension"
    assert t0.report.energy_final == pytest.approx(e2.report.energy_final, rel=1e-9)


def test_negated_key_quaternion_is_the_same_key(l_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    flipped = quaternions.copy()
    flipped[2] *= -1.0
    a = vm.solve(l_body, quaternions, translations, method="vmd")
    b = vm.solve(l_body, flipped, translations, method="vmd")
    assert b.report.energy_final == pytest.approx(a.report.energy_final, rel=1e-12)
    assert same_rotation_error(a.quaternions, b.quaternions) <= 1e-12


def test_slightly_unnormalised_quaternions_are_normalised(l_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    scaled = quaternions * (1.0 + 5e-7)
    motion = vm.solve(l_body, scaled, translations, method="cmd")
    _check_poses(motion)
    _check_keys(motion, quaternions, translations)


def test_held_pose_with_explicit_times(box_body: vm.Body) -> None:
    q = np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0], axis_angle([0, 0, 1], 2.0)])
    t = np.array([[0.0, 0, 0], [0.0, 0, 0], [3.0, 0, 0]])
    motion = vm.solve(box_body, q, t, times=[0.0, 1.0, 2.0], method="vmd")
    _check_keys(motion, q, t)


# ----------------------------------------------------------------------------------------------
# E1: geodesics between the keys
# ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("key_count", [2, 3])
def test_e1_barycenter_moves_on_straight_lines_at_constant_speed(key_count: int) -> None:
    vertices, triangles = l_prism_mesh()
    body = vm.Body.from_mesh(vertices, triangles)
    s = body.mass_properties().barycenter
    assert np.linalg.norm(s) > 1.0  # the barycenter path differs from the translation path
    q = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            axis_angle([1, 2, 3], np.radians(130)),
            qmul(axis_angle([1, 2, 3], np.radians(130)), axis_angle([0, 1, -1], 1.5)),
        ]
    )[:key_count]
    t = np.array([[0.0, 0.0, 0.0], [4.0, 1.0, -2.0], [5.0, 4.0, 1.0]])[:key_count]
    times = np.array([0.0, 2.0, 3.5])[:key_count]
    motion = vm.solve(
        body, q, t, times=times, energy="e1", method="vmd", samples=30 * key_count, tolerance=1e-10
    )
    assert motion.report.energy == "e1"
    _check_keys(motion, q, t)
    rotations = np.array([rotation_matrix(qq) for qq in motion.quaternions])
    path = rotations @ s + motion.translations
    key_path = np.array([rotation_matrix(qq) @ s for qq in q]) + t
    scale = np.linalg.norm(np.diff(key_path, axis=0), axis=1).max()
    for i in range(key_count - 1):
        inside = (motion.times >= times[i]) & (motion.times <= times[i + 1])
        tau = (motion.times[inside] - times[i]) / (times[i + 1] - times[i])
        expected = key_path[i] + tau[:, None] * (key_path[i + 1] - key_path[i])
        np.testing.assert_allclose(path[inside], expected, atol=1e-6 * scale, rtol=0)


def test_e1_rotation_of_a_cube_is_the_slerp() -> None:
    # A cube's metric weighs all rotation axes alike, so its E1 geodesic turns at constant
    # angular velocity about a fixed axis: the spherical linear interpolation.
    body = vm.Body.from_mesh(*box_mesh(1.0, 1.0, 1.0, center=(0.5, -0.2, 0.1)))
    q0 = axis_angle([0, 0, 1], 0.3)
    q1 = qmul(q0, axis_angle([1, -1, 2], np.radians(140)))
    q = np.array([q0, q1])
    t = np.array([[0.0, 0.0, 0.0], [2.0, -1.0, 0.5]])
    motion = vm.solve(body, q, t, times=[0.0, 1.0], energy="e1", method="vmd", tolerance=1e-10)
    expected = _slerp(q0, q1, motion.times)
    assert same_rotation_error(motion.quaternions, expected) <= 1e-6


# ----------------------------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------------------------


def test_sample_hits_the_output_poses(l_body: vm.Body, keys: tuple) -> None:
    motion = vm.solve(l_body, *keys, method="vmd", samples=60)
    for i, t in enumerate(motion.times):
        q, x = motion.sample(t)
        assert q.shape == (4,) and x.shape == (3,)
        assert same_rotation_error(q, motion.quaternions[i]) <= 1e-9
        np.testing.assert_allclose(x, motion.translations[i], atol=1e-9, rtol=0)
    q_end, x_end = motion.sample(motion.time_range[1])
    assert same_rotation_error(q_end, motion.quaternions[-1]) <= 1e-9
    np.testing.assert_allclose(x_end, motion.translations[-1], atol=1e-9)


def test_sample_between_poses_is_a_smooth_rigid_motion(l_body: vm.Body, keys: tuple) -> None:
    motion = vm.solve(l_body, *keys, method="vmd", samples=60)
    start, end = motion.time_range
    ts = np.linspace(start, end, 997)
    qs, xs = motion.sample_many(ts)
    np.testing.assert_allclose(np.linalg.norm(qs, axis=1), 1.0, atol=1e-12)
    # Continuity: neighbouring samples are close (no jumps between poses).
    step_q = np.minimum(
        np.linalg.norm(qs[1:] - qs[:-1], axis=1), np.linalg.norm(qs[1:] + qs[:-1], axis=1)
    )
    assert step_q.max() < 0.05
    assert np.linalg.norm(np.diff(xs, axis=0), axis=1).max() < 0.1
    q_one, x_one = motion.sample(ts[500])
    np.testing.assert_allclose(q_one, qs[500])
    np.testing.assert_allclose(x_one, xs[500])


@pytest.mark.parametrize("offset", [-1e-6, 1e-6])
def test_open_sample_rejects_out_of_range(l_body: vm.Body, keys: tuple, offset: float) -> None:
    motion = vm.solve(l_body, *keys, method="cmd")
    start, end = motion.time_range
    t = start + offset if offset < 0 else end + offset
    with pytest.raises(vm.InvalidArgumentError) as info:
        motion.sample(t)
    assert "range" in info.value.message
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("t", [np.nan, np.inf, -np.inf])
def test_sample_rejects_non_finite(box_body: vm.Body, keys: tuple, t: float) -> None:
    motion = vm.solve(box_body, *keys, method="cmd")
    with pytest.raises(vm.InvalidArgumentError):
        motion.sample(t)


# ----------------------------------------------------------------------------------------------
# Cyclic motions
# ----------------------------------------------------------------------------------------------


def test_cyclic_motion(l_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    times = np.array([0.0, 1.0, 2.5, 3.0, 4.2, 5.0])  # one more than the keys
    motion = vm.solve(
        l_body, quaternions, translations, times=times, cyclic=True, method="vmd", samples=200,
        tolerance=TOL,
    )
    assert motion.cyclic
    assert len(motion) == 200
    _check_poses(motion)
    _check_keys(motion, quaternions, translations)
    np.testing.assert_allclose(motion.key_times, times[:-1], atol=1e-12)
    assert motion.time_range == (pytest.approx(0.0), pytest.approx(5.0))
    assert motion.times[0] == 0.0 and motion.times[-1] < 5.0  # the closing pose is excluded
    assert motion.report.converged

    # Back at key 0 at the end of the period, and sample() wraps modulo the period.
    q_end, x_end = motion.sample(5.0)
    assert same_rotation_error(q_end, quaternions[0]) <= 1e-9
    np.testing.assert_allclose(x_end, translations[0], atol=1e-9)
    for t in (0.0, 0.37, 1.0, 2.9, 4.99):
        q, x = motion.sample(t)
        for shift in (-10.0, -5.0, 5.0, 15.0):
            q2, x2 = motion.sample(t + shift)
            assert same_rotation_error(q, q2) <= 1e-9
            np.testing.assert_allclose(x, x2, atol=1e-9)
    # Continuity across the wrap.
    q_before, x_before = motion.sample(5.0 - 1e-7)
    assert same_rotation_error(q_before, quaternions[0]) <= 1e-5
    np.testing.assert_allclose(x_before, translations[0], atol=1e-5)


def test_cyclic_default_samples_and_chord_times(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    motion = vm.solve(box_body, quaternions, translations, cyclic=True, method="cmd")
    assert len(motion) == 50 * len(quaternions)
    start, end = motion.time_range
    assert start == 0.0 and end > motion.times[-1]
    _check_keys(motion, quaternions, translations)


def test_cyclic_needs_one_more_time(box_body: vm.Body, keys: tuple) -> None:
    with pytest.raises(vm.InvalidArgumentError, match="one more time"):
        vm.solve(box_body, *keys, times=[0.0, 1.0, 2.0, 3.0, 4.0], cyclic=True)
    with pytest.raises(vm.InvalidArgumentError, match="one time per key"):
        vm.solve(box_body, *keys, times=[0.0, 1.0, 2.0, 3.0, 4.0, 5.0])


# ----------------------------------------------------------------------------------------------
# The Motion object
# ----------------------------------------------------------------------------------------------


def test_motion_arrays_are_read_only_copies(box_body: vm.Body, keys: tuple) -> None:
    motion = vm.solve(box_body, *keys, method="cmd")
    for name in ("times", "quaternions", "translations", "key_indices", "key_times"):
        array = getattr(motion, name)
        assert not array.flags.writeable, name
        with pytest.raises(ValueError):
            array[0] = 0
    assert motion.times.dtype == np.float64
    assert np.issubdtype(motion.key_indices.dtype, np.integer)
    assert isinstance(motion.time_range, tuple) and len(motion.time_range) == 2


def test_motion_context_manager_and_close(box_body: vm.Body, keys: tuple) -> None:
    with vm.solve(box_body, *keys, method="cmd") as motion:
        real_free = motion._free
        calls = []
        motion._free = lambda h: (calls.append(h), real_free(h))
        motion.sample(motion.times[3])
    assert motion.closed and len(calls) == 1
    motion.close()
    assert len(calls) == 1
    # The copied data stays available; sampling needs the C object.
    assert len(motion) == len(motion.times) == 201
    assert motion.report.method == "cmd"
    with pytest.raises(ValueError, match="closed"):
        motion.sample(0.0)
    assert "closed" in repr(motion)


def test_motion_freed_by_garbage_collection(box_body: vm.Body, keys: tuple) -> None:
    motion = vm.solve(box_body, *keys, method="cmd")
    real_free = motion._free
    calls = []
    motion._free = lambda h: (calls.append(h), real_free(h))
    del motion
    gc.collect()
    assert len(calls) == 1


def test_motion_outlives_its_body(keys: tuple) -> None:
    body = vm.Body.from_mesh(*l_prism_mesh())
    motion = vm.solve(body, *keys, method="vmd")
    expected = motion.sample(1.0)
    body.close()
    gc.collect()
    q, x = motion.sample(1.0)
    np.testing.assert_array_equal(q, expected[0])
    np.testing.assert_array_equal(x, expected[1])
    with pytest.raises(ValueError, match="closed"):
        vm.solve(body, *keys)


def test_motion_cannot_be_constructed_directly() -> None:
    with pytest.raises(TypeError):
        vm.Motion()


def test_repr(box_body: vm.Body, keys: tuple) -> None:
    text = repr(vm.solve(box_body, *keys, method="cmd"))
    assert "201 poses" in text and "5 keys" in text and "open" in text


# ----------------------------------------------------------------------------------------------
# Threads
# ----------------------------------------------------------------------------------------------


def test_concurrent_solves_share_a_body(l_body: vm.Body, keys: tuple) -> None:
    serial = vm.solve(l_body, *keys, method="vmd")
    results: list = [None] * 4
    errors: list = []

    def work(i: int) -> None:
        try:
            results[i] = vm.solve(l_body, *keys, method="vmd")
        except BaseException as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    for motion in results:
        np.testing.assert_array_equal(motion.quaternions, serial.quaternions)
        np.testing.assert_array_equal(motion.translations, serial.translations)


def test_error_messages_belong_to_the_failing_thread(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    bad_norm = quaternions.copy()
    bad_norm[3] *= 3.0
    failures = {
        "norm": (lambda: vm.solve(box_body, bad_norm, translations), "key 3"),
        "times": (
            lambda: vm.solve(box_body, quaternions, translations, times=[0, 1, 2, 2, 3]),
            "increase",
        ),
        "range": (lambda: motion.sample(-1.0), "range"),
    }
    motion = vm.solve(box_body, quaternions, translations, method="cmd")
    mismatches: list = []

    def work(name: str) -> None:
        call, expected = failures[name]
        for _ in range(50):
            try:
                call()
            except vm.InvalidArgumentError as exc:
                if expected not in exc.message:
                    mismatches.append((name, exc.message))
            else:  # pragma: no cover
                mismatches.append((name, "no error"))

    threads = [threading.Thread(target=work, args=(name,)) for name in failures for _ in (0, 1)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not mismatches


# ----------------------------------------------------------------------------------------------
# Helpers exported by the package
# ----------------------------------------------------------------------------------------------


def test_quaternion_to_matrix_and_transform_points(keys: tuple) -> None:
    quaternions, translations = keys
    matrices = vm.quaternion_to_matrix(quaternions)
    for q, m in zip(quaternions, matrices):
        np.testing.assert_allclose(m, rotation_matrix(q), atol=1e-14)
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-14)
    points = np.array([[1.0, 2.0, 3.0], [0.0, -1.0, 0.5]])
    world = vm.transform_points(quaternions, translations, points)
    assert world.shape == (5, 2, 3)
    expected = rotation_matrix(quaternions[2]) @ points[1] + translations[2]
    np.testing.assert_allclose(world[2, 1], expected)
    single = vm.transform_points(quaternions, translations, points[0])
    np.testing.assert_allclose(single, world[:, 0])


def test_cmd_through_opposite_adjacent_keys_has_no_jump(box_body: vm.Body) -> None:
    q = np.array(
        [
            [1.0, 0.0, 0.0, 0.0],
            [np.cos(1.0), np.sin(1.0), 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [np.cos(0.7), 0.0, 0.0, np.sin(0.7)],  # 180 degrees from the previous key
            [0.5, 0.5, 0.5, 0.5],
        ]
    )
    t = np.array([[0, 0, 0], [3, 1, 0], [5, -2, 1], [8, 0, 3], [10, 2, 0]], dtype=float)
    motion = vm.solve(box_body, q, t, method="cmd")
    dots = np.clip(np.einsum("ij,ij->i", motion.quaternions[1:], motion.quaternions[:-1]), -1, 1)
    largest_step = np.degrees(2 * np.arccos(dots)).max()
    assert largest_step < 30.0 or motion.report.medial_axis_fallbacks >= 1
