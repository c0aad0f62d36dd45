"""Obstacle avoidance through the binding: solve() with the enclosing-ball and the automatic
method, and plan_path() (VCDPO) among pillars.

The motions are checked independently of the library's own report: the body's clearance at
every output pose and at 9 points of Motion.sample between consecutive poses (10 substeps)
with Scene.distance, the enclosing ball's claim with a plain numpy point–box distance of the
barycenter, and point paths with the numpy point–box distance at their points and along an
independently computed natural cubic spline through them.
"""

from __future__ import annotations

import ctypes
import math
from typing import List, Tuple

import numpy as np
import pytest
import varmotion as vm
from helpers import axis_angle, box_mesh, rotation_matrix

SUBSTEPS = 10

#: (center, half-extents) of four pillars in a row along x, staggered in y, tall in z.
PILLARS: List[Tuple[Tuple[float, float, float], Tuple[float, float, float]]] = [
    ((-1.5 + k, 0.1 * (k % 2), 0.0), (0.2, 0.2, 1.5)) for k in range(4)
]


def scene_of(boxes) -> vm.Scene:
    scene = vm.Scene()
    for center, half in boxes:
        scene.add_obstacle(*box_mesh(*half, center=center))
    return scene


def box_distance(boxes, points: np.ndarray) -> np.ndarray:
    """Signed distance from each point to the union of axis-aligned boxes (negative inside),
    computed in numpy, independently of the library."""
    points = np.atleast_2d(points)
    best = np.full(points.shape[0], np.inf)
    for center, half in boxes:
        q = np.abs(points - np.asarray(center)) - np.asarray(half)
        outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
        inside = np.minimum(q.max(axis=1), 0.0)
        best = np.minimum(best, outside + inside)
    return best


def pillar_keys() -> Tuple[np.ndarray, np.ndarray]:
    """Four keys on alternating sides of the pillars: the unconstrained motion runs through
    them."""
    q = np.array(
        [
            axis_angle([0, 0, 1], 0.0),
            axis_angle([0.3, 1.0, 0.2], 1.2),
            axis_angle([1, 0, 0], 2.0),
            axis_angle([0, 0, 1], -0.5),
        ]
    )
    t = np.array([[-3.0, -1.2, 0.0], [-0.5, 1.4, 0.3], [1.0, -1.3, -0.2], [3.0, 1.0, 0.0]])
    return q, t


@pytest.fixture(scope="module")
def pillar_body() -> vm.Body:
    return vm.Body.from_mesh(*box_mesh(0.35, 0.15, 0.1))


@pytest.fixture(scope="module")
def pillars() -> vm.Scene:
    return scene_of(PILLARS)


def substep_times(motion: vm.Motion) -> np.ndarray:
    """The SUBSTEPS − 1 interior points between consecutive output poses (cyclic motions: also
    from the last pose to the end of the period)."""
    t = motion.times
    if motion.cyclic:
        t = np.append(t, motion.time_range[1])
    u = np.arange(1, SUBSTEPS) / SUBSTEPS
    return (t[:-1, None] + (t[1:] - t[:-1])[:, None] * u[None, :]).reshape(-1)


def poses_and_substeps(motion: vm.Motion) -> Tuple[np.ndarray, np.ndarray]:
    q, t = motion.sample_many(substep_times(motion))
    return (
        np.concatenate([motion.quaternions, q]),
        np.concatenate([motion.translations, t]),
    )


def world_barycenters(body: vm.Body, q: np.ndarray, t: np.ndarray) -> np.ndarray:
    s = np.asarray(body.mass_properties().barycenter)
    return np.array([rotation_matrix(qi) @ s + ti for qi, ti in zip(q, t)])


CLEARANCE = 0.05


@pytest.fixture(scope="module")
def ball_motion(pillar_body: vm.Body, pillars: vm.Scene):
    radii: List[float] = []

    def progress(p: vm.Progress) -> None:
        radii.append(p.blend_radius)

    q, t = pillar_keys()
    motion = vm.solve(
        pillar_body,
        q,
        t,
        scene=pillars,
        method="enclosing_ball",
        clearance=CLEARANCE,
        samples=200,
        progress=progress,
    )
    return motion, radii


def test_unconstrained_motion_runs_into_the_pillars(pillar_body, pillars) -> None:
    q, t = pillar_keys()
    free = vm.solve(pillar_body, q, t, method="vmd", samples=200)
    distances = [pillars.distance(pillar_body, a, b) for a, b in zip(*poses_and_substeps(free))]
    assert min(distances) < 0.0
    # Asked for explicitly, VMD and CMD do not avoid obstacles: infeasible, not unsupported.
    for method in ("vmd", "cmd"):
        with pytest.raises(vm.InfeasibleError) as info:
            vm.solve(pillar_body, q, t, scene=pillars, method=method, clearance=CLEARANCE)
        assert info.value.status == 5 and info.value.status_name == "VM_ERR_INFEASIBLE"
        assert "obstacle" in info.value.message


def test_enclosing_ball_keeps_the_clearance(ball_motion, pillar_body, pillars) -> None:
    motion, _ = ball_motion
    r = motion.report
    assert r.method == "enclosing_ball"
    assert len(motion) == 200
    q, t = poses_and_substeps(motion)
    assert q.shape[0] == 200 + 199 * (SUBSTEPS - 1)
    distances = np.array([pillars.distance(pillar_body, a, b) for a, b in zip(q, t)])
    assert distances.min() >= CLEARANCE - 1e-9
    # The report's smallest distance is over the same poses.
    assert r.min_clearance == pytest.approx(distances.min(), abs=1e-9)
    # The enclosing ball: the barycenter keeps radius + clearance from every pillar (numpy),
    # at the poses and between them.
    radius = pillar_body.mass_properties().bounding_radius
    assert r.enclosing_radius == pytest.approx(radius, rel=1e-12)
    centers = world_barycenters(pillar_body, q, t)
    assert box_distance(PILLARS, centers).min() >= radius + CLEARANCE - 1e-9
    # Certified, with a bound at most what was measured (the ball's bound is below the body's).
    assert r.certified
    assert r.certified_clearance >= CLEARANCE - 1e-12
    assert r.certified_clearance <= distances.min() + 1e-12


def test_enclosing_ball_interpolates_the_keys_and_costs_energy(
    ball_motion, pillar_body
) -> None:
    motion, _ = ball_motion
    r = motion.report
    q, t = pillar_keys()
    assert r.keys_interpolated
    np.testing.assert_allclose(motion.translations[motion.key_indices], t, atol=1e-12)
    for i, k in enumerate(motion.key_indices):
        dot = abs(float(np.dot(motion.quaternions[k], q[i])))
        assert dot == pytest.approx(1.0, abs=1e-12)
    free = vm.solve(pillar_body, q, t, method="vmd", samples=200)
    assert r.energy_unconstrained == pytest.approx(free.report.energy_final, rel=1e-9)
    assert r.energy_final >= r.energy_unconstrained
    assert r.energy_final > 1.5 * r.energy_unconstrained  # going around four pillars
    assert r.energy_affine <= r.energy_unconstrained
    assert r.geodesic_intervals >= 1
    assert r.start == "geodesic" and r.planner_samples == 0
    assert r.blend_radius > 0.0
    assert 0.0 < r.distance_seconds <= r.seconds


def test_enclosing_ball_progress_shows_the_blend_radius(ball_motion) -> None:
    motion, radii = ball_motion
    positive = [x for x in radii if x > 0.0]
    assert positive, "no barrier iteration reported"
    assert all(b <= a for a, b in zip(positive, positive[1:])), "the blend radius grew"
    assert positive[0] / positive[-1] > 1e4
    assert motion.report.blend_radius == pytest.approx(positive[-1], rel=1e-12)
    assert radii[-1] == 0.0  # the rotations come last, without a barrier


def test_auto_runs_the_obstacle_methods_only_when_needed(pillar_body, pillars, ball_motion) -> None:
    q, t = pillar_keys()
    auto = vm.solve(
        pillar_body, q, t, scene=pillars, method="auto", clearance=CLEARANCE, samples=200
    )
    # The enclosing-ball motion refined by the full-shape method: lower in energy, certified.
    assert auto.report.method == "full_shape"
    ball, _ = ball_motion
    assert auto.report.energy_final < ball.report.energy_final
    assert auto.report.enclosing_radius == ball.report.enclosing_radius
    assert auto.report.certified
    assert auto.report.certified_clearance >= CLEARANCE - 1e-12
    assert auto.report.energy_unconstrained == pytest.approx(
        ball.report.energy_unconstrained, rel=1e-12
    )
    # Pillars far below the motion: auto returns VMD (certified between poses), the explicit
    # method still runs and gives the same motion.
    far = scene_of([((-1.5 + k, 0.0, -10.0), (0.2, 0.2, 1.5)) for k in range(4)])
    free = vm.solve(pillar_body, q, t, method="vmd")
    auto = vm.solve(pillar_body, q, t, scene=far, clearance=0.1)
    assert auto.report.method == "vmd"
    assert auto.report.certified
    assert 0.1 <= auto.report.certified_clearance <= auto.report.min_clearance
    assert auto.report.energy_unconstrained == auto.report.energy_final
    assert auto.report.enclosing_radius == 0.0 and auto.report.blend_radius == 0.0
    np.testing.assert_array_equal(auto.translations, free.translations)
    ball = vm.solve(pillar_body, q, t, scene=far, clearance=0.1, method="enclosing_ball")
    assert ball.report.method == "enclosing_ball"
    assert ball.report.certified
    np.testing.assert_allclose(ball.translations, free.translations, atol=1e-9)
    assert ball.report.energy_final == pytest.approx(free.report.energy_final, abs=1e-9)
    # Without obstacles every method reports an infinite certified clearance.
    report = vm.solve(pillar_body, q, t, method="enclosing_ball").report
    assert report.method == "vmd" and report.certified
    assert report.certified_clearance == math.inf and report.min_clearance == math.inf


def test_enclosing_ball_cyclic(pillar_body, pillars) -> None:
    q, t = pillar_keys()
    motion = vm.solve(
        pillar_body, q, t, scene=pillars, method="enclosing_ball", clearance=CLEARANCE, cyclic=True
    )
    r = motion.report
    assert motion.cyclic and r.method == "enclosing_ball" and r.certified
    qs, ts = poses_and_substeps(motion)
    assert qs.shape[0] == len(motion) * SUBSTEPS  # the closing interval is sampled too
    distances = np.array([pillars.distance(pillar_body, a, b) for a, b in zip(qs, ts)])
    assert distances.min() >= CLEARANCE - 1e-9
    assert r.min_clearance == pytest.approx(distances.min(), abs=1e-9)
    radius = r.enclosing_radius
    assert box_distance(PILLARS, world_barycenters(pillar_body, qs, ts)).min() >= (
        radius + CLEARANCE - 1e-9
    )
    np.testing.assert_allclose(motion.translations[motion.key_indices], t, atol=1e-12)
    assert r.energy_final >= r.energy_unconstrained


def test_reports_from_older_libraries() -> None:
    """Fields appended to the growing structs read as None (0 for the blend radius) when the
    library did not write them."""
    from varmotion import _lib

    r = _lib.vm_report()
    r.struct_size = _lib.field_end(_lib.vm_report, "reserved")  # before the obstacle fields
    r.certified_clearance = 3.0
    old = vm.Report._from_c(r)
    assert old.energy_unconstrained is None and old.certified_clearance is None
    assert old.blend_radius is None and old.geodesic_intervals is None
    r.struct_size = ctypes.sizeof(r)
    assert vm.Report._from_c(r).certified_clearance == 3.0
    p = _lib.vm_progress()
    p.struct_size = _lib.field_end(_lib.vm_progress, "residual")
    p.blend_radius = 2.0
    assert not _lib.field_written(p, "blend_radius")
    _lib.check_written(p, "vm_progress")  # an ABI-1 library without blend_radius is fine
    p.struct_size = 16
    with pytest.raises(vm.UnsupportedError):
        _lib.check_written(p, "vm_progress")


def test_solve_error_types(pillar_body, pillars) -> None:
    q, t = pillar_keys()
    inside = t.copy()
    inside[1] = [-1.5, 0.0, 0.0]  # in pillar 0
    for method in ("auto", "enclosing_ball"):
        with pytest.raises(vm.KeyCollisionError) as info:
            vm.solve(pillar_body, q, inside, scene=pillars, method=method)
        assert "key 1" in info.value.message and info.value.status == 4
    # Clear for the body but not for its enclosing ball: the ball method cannot interpolate.
    y = 0.2
    while True:
        t_near = t.copy()
        t_near[1] = [-1.5, y, 0.0]
        if pillars.distance(pillar_body, q[1], t_near[1]) > 0.01:
            break
        y += 0.01
    assert y - 0.2 < pillar_body.mass_properties().bounding_radius
    with pytest.raises(vm.InfeasibleError) as info:
        vm.solve(pillar_body, q, t_near, scene=pillars, method="enclosing_ball")
    assert "key 1" in info.value.message
    with pytest.raises(vm.InvalidArgumentError):
        vm.solve(pillar_body, q, t, scene=pillars, clearance=-0.1)
    with pytest.raises(vm.UnsupportedError, match="smoothing"):
        vm.solve(pillar_body, q, t, scene=pillars, method="enclosing_ball", energy="smoothing")


# ----------------------------------------------------------------------------------------------
# Point paths
# ----------------------------------------------------------------------------------------------


def natural_spline_samples(times: np.ndarray, points: np.ndarray, per_interval: int) -> np.ndarray:
    """The natural cubic spline through ``points`` at ``times`` (second derivatives from a
    dense solve), sampled at ``per_interval − 1`` interior points of every interval."""
    m = len(times)
    h = np.diff(times)
    a = np.zeros((m, m))
    b = np.zeros((m, 3))
    a[0, 0] = a[-1, -1] = 1.0
    for i in range(1, m - 1):
        a[i, i - 1], a[i, i], a[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
        b[i] = 6 * ((points[i + 1] - points[i]) / h[i] - (points[i] - points[i - 1]) / h[i - 1])
    sec = np.linalg.solve(a, b)
    u = np.arange(1, per_interval) / per_interval
    out = []
    for i in range(m - 1):
        aa, bb = (1 - u)[:, None], u[:, None]
        out.append(
            aa * points[i]
            + bb * points[i + 1]
            + ((aa**3 - aa) * sec[i] + (bb**3 - bb) * sec[i + 1]) * h[i] ** 2 / 6
        )
    return np.concatenate(out)


PATH_KEYS = np.array([[-3.0, -0.1, 0.0], [0.0, 0.0, 0.2], [3.0, 0.1, 0.0]])


def test_plan_path_around_the_pillars(pillars) -> None:
    clearance = 0.08
    radii: List[float] = []
    times = np.array([0.0, 2.0, 5.0])
    path = vm.plan_path(
        PATH_KEYS,
        scene=pillars,
        times=times,
        clearance=clearance,
        progress=lambda p: radii.append(p.blend_radius),
    )
    r = path.report
    # The unconstrained spline would cross the pillars: the straight-ish line does.
    straight = vm.plan_path(PATH_KEYS, times=times)
    assert straight.report.iterations == 0 and straight.report.geodesic_intervals == 0
    assert box_distance(PILLARS, straight.points).min() < 0.0
    assert r.geodesic_intervals >= 1 and r.rounds >= 1 and r.iterations >= 1
    # Independent clearance at the points and along the spline through them.
    assert path.points.shape == (101, 3)  # 50 per key interval + 1
    d_points = box_distance(PILLARS, path.points)
    assert d_points.min() >= clearance - 1e-12
    assert r.min_distance == pytest.approx(d_points.min(), abs=1e-12)
    along = natural_spline_samples(path.times, path.points, 20)
    assert box_distance(PILLARS, along).min() >= clearance - 1e-9
    assert r.certified
    assert r.certified_clearance >= clearance - 1e-12
    assert r.certified_clearance <= min(d_points.min(), box_distance(PILLARS, along).min()) + 1e-12
    # Keys exactly, at their times.
    np.testing.assert_array_equal(path.points[path.key_indices], PATH_KEYS)
    np.testing.assert_array_equal(path.key_times, times)
    assert path.key_indices[0] == 0 and path.key_indices[-1] == len(path) - 1
    assert np.all(np.diff(path.times) > 0)
    assert path.time_range == (0.0, 5.0)
    # The obstacles cost energy; the unconstrained spline's energy is the one without scene.
    assert r.energy_final >= r.energy_unconstrained
    assert r.energy_unconstrained == pytest.approx(straight.report.energy_final, rel=1e-9)
    assert r.energy == "e2"
    assert r.blend_radius > 0.0 and r.blend_radius == pytest.approx(min(radii), rel=1e-12)
    assert 0.0 <= r.distance_seconds <= r.seconds
    assert not path.points.flags.writeable
    # The certified spline, evaluated by the library: the points at their times, the
    # independent natural spline between them, errors outside the time range.
    for i in range(len(path)):
        np.testing.assert_array_equal(path.sample(path.times[i]), path.points[i])
    between = [
        a + (b - a) * s / 20 for a, b in zip(path.times[:-1], path.times[1:]) for s in range(1, 20)
    ]
    np.testing.assert_allclose(path.sample_many(between), along, atol=1e-9)
    with pytest.raises(vm.InvalidArgumentError, match="outside"):
        path.sample(5.0 + 1e-9)
    with pytest.raises(vm.InvalidArgumentError):
        path.sample(math.nan)
    with path:
        pass
    assert path.closed and path.points.shape == (101, 3)  # copies outlive the handle
    with pytest.raises(ValueError, match="closed"):
        path.sample(0.0)


def test_plan_path_cyclic_and_chord_times(pillars) -> None:
    clearance = 0.05
    keys = np.array([[-3.0, -0.1, 0.0], [3.0, 0.1, 0.0], [0.0, 1.5, 0.0]])
    path = vm.plan_path(keys, scene=pillars, cyclic=True, clearance=clearance, sample_count=120)
    assert path.cyclic and len(path) == 120
    assert box_distance(PILLARS, path.points).min() >= clearance - 1e-12
    np.testing.assert_array_equal(path.points[path.key_indices], keys)
    # Chord-length times from 0: the key times are the cumulative key distances.
    chords = np.linalg.norm(np.diff(np.vstack([keys, keys[:1]]), axis=0), axis=1)
    np.testing.assert_allclose(path.key_times, np.concatenate([[0], np.cumsum(chords)[:-1]]))
    assert path.time_range[1] == pytest.approx(chords.sum(), rel=1e-12)
    assert path.report.certified
    # The periodic spline: back at the first point at the period's end, wrapping by periods,
    # keeping the clearance on the closing interval too.
    start, end = path.time_range
    np.testing.assert_allclose(path.sample(end), path.points[0], atol=1e-12)
    np.testing.assert_allclose(path.sample(start + 0.3 * (end - start)),
                               path.sample(start + 1.3 * (end - start)), atol=1e-9)
    closing = np.linspace(path.times[-1], end, 21)
    assert box_distance(PILLARS, path.sample_many(closing)).min() >= clearance - 1e-9


def test_plan_path_without_obstacles_is_the_unconstrained_spline() -> None:
    path = vm.plan_path(PATH_KEYS, energy="e3", sample_count=31)
    r = path.report
    assert len(path) == 31
    assert r.iterations == 0 and r.rounds == 0 and r.geodesic_intervals == 0
    assert r.energy == "e3"
    assert r.energy_final == pytest.approx(r.energy_unconstrained, rel=1e-12)
    assert r.min_distance == math.inf and r.certified_clearance == math.inf
    assert r.certified


def shell_around(center) -> Tuple[np.ndarray, np.ndarray]:
    """A closed box shell (outer box, inner box reversed): a cavity around ``center``."""
    v1, f1 = box_mesh(1.0, 1.0, 1.0, center=center)
    v2, f2 = box_mesh(0.85, 0.85, 0.85, center=center)
    return np.vstack([v1, v2]), np.vstack([f1, f2[:, ::-1] + len(v1)])


def test_plan_path_errors(pillars) -> None:
    inside = PATH_KEYS.copy()
    inside[1] = [-1.5, 0.0, 0.0]
    with pytest.raises(vm.KeyCollisionError) as info:
        vm.plan_path(inside, scene=pillars)
    assert "point 1" in info.value.message and "obstacle 0" in info.value.message
    near = PATH_KEYS.copy()
    near[1] = [-1.5, 0.25, 0.0]  # 0.05 from pillar 0
    with pytest.raises(vm.KeyCollisionError, match="closer than the clearance"):
        vm.plan_path(near, scene=pillars, clearance=0.1)
    vm.plan_path(near, scene=pillars, clearance=0.04)  # within the margin it is fine
    with vm.Scene() as shell:
        shell.add_obstacle(*shell_around(PATH_KEYS[0]))
        with pytest.raises(vm.InfeasibleError, match="no path"):
            vm.plan_path(PATH_KEYS, scene=shell)
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(PATH_KEYS[:1])
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(np.zeros((0, 3)))
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(PATH_KEYS[:2], energy="e3")
    with pytest.raises(vm.InvalidArgumentError, match="smoothing"):
        vm.plan_path(PATH_KEYS, energy="smoothing")
    with pytest.raises(vm.InvalidArgumentError, match="expected 3"):
        vm.plan_path(PATH_KEYS, times=[0.0, 1.0])
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(PATH_KEYS, times=[0.0, 1.0, 1.0])
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(PATH_KEYS, clearance=-1.0)
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path(PATH_KEYS[:, :2])
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])  # coincident with chord times
    with pytest.raises(vm.InvalidArgumentError):
        vm.plan_path([[0.0, 0.0, np.nan], [1.0, 0.0, 0.0]])
    with pytest.raises(vm.CancelledError):
        vm.plan_path(PATH_KEYS, scene=pillars, progress=lambda p: True)
    with pytest.raises(TypeError):
        vm.plan_path(PATH_KEYS, scene="pillars")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        vm.Path()


def test_plan_path_progress_exception_is_reraised(pillars) -> None:
    class Stop(Exception):
        pass

    def progress(p: vm.Progress) -> None:
        raise Stop

    with pytest.raises(Stop):
        vm.plan_path(PATH_KEYS, scene=pillars, progress=progress)
