"""Point paths among obstacles: :func:`plan_path`, its :class:`Path` and :class:`PathReport`
(thesis Alg. 6, VCDPO)."""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _lib
from ._arrays import float_array, readonly
from ._errors import VM_ERR_INVALID_ARGUMENT
from ._handle import OwnedHandle, _Handle, borrowed
from ._motion import ENERGY_NAMES, _name
from ._scene import Scene
from ._solve import _SIZE_MAX, ProgressCallback, _count, _Settings, _times

__all__ = ["Path", "PathReport", "plan_path"]


@dataclass(frozen=True)
class PathReport:
    """What :func:`plan_path` did (``vm_plan_report``, from ``vm_path_report``).

    Attributes:
        energy: the energy minimised: ``"e1"``, ``"e2"``, ``"tension"`` or ``"e3"``.
        iterations: optimiser iterations over all blend-radius rounds (0 when the
            unconstrained spline already kept the clearance).
        rounds: blend-radius rounds (0 when nothing was optimised).
        converged: whether the last round met the tolerance (``True`` when nothing was
            optimised).
        certified: whether the C² cubic spline through the points (natural for open paths,
            periodic for cyclic ones, at :attr:`Path.times`) is proven to keep the clearance
            everywhere, not only at the points. Always ``True`` for a returned path:
            :func:`plan_path` raises :class:`InfeasibleError` otherwise.
        geodesic_intervals: key intervals that started from a geodesic in free space because
            the unconstrained spline came too close there; 0 means the result is that spline.
        energy_unconstrained: energy of the unconstrained spline through the same key points
            (a lower bound of ``energy_final``).
        energy_final: energy of the returned path.
        min_distance: smallest exact point–obstacle distance over the returned points
            (``inf`` without obstacles).
        certified_clearance: certified lower bound of the distance along the spline through
            the points (``inf`` without obstacles); at least the clearance.
        blend_radius: the last blend radius of the barrier surface (0 when nothing was
            optimised).
        padding: extra clearance the last round used so that the spline between the points
            keeps the clearance (0 if none was needed).
        seconds: wall-clock seconds of the whole computation.
        distance_seconds: of which distance work (queries, grid, geodesics).
    """

    energy: str
    iterations: int
    rounds: int
    converged: bool
    certified: bool
    geodesic_intervals: int
    energy_unconstrained: float
    energy_final: float
    min_distance: float
    certified_clearance: float
    blend_radius: float
    padding: float
    seconds: float
    distance_seconds: float

    @classmethod
    def _from_c(cls, r: _lib.vm_plan_report) -> "PathReport":
        return cls(
            energy=_name(ENERGY_NAMES, int(r.energy)),
            iterations=int(r.iterations),
            rounds=int(r.rounds),
            converged=bool(r.converged),
            certified=bool(r.certified),
            geodesic_intervals=int(r.geodesic_intervals),
            energy_unconstrained=float(r.energy_unconstrained),
            energy_final=float(r.energy_final),
            min_distance=float(r.min_distance),
            certified_clearance=float(r.certified_clearance),
            blend_radius=float(r.blend_radius),
            padding=float(r.padding),
            seconds=float(r.seconds),
            distance_seconds=float(r.distance_seconds),
        )

    def summary(self) -> str:
        """A one-line human-readable summary."""
        state = "converged" if self.converged else "not converged"
        return (
            f"point path ({self.energy}): energy {self.energy_final:.6g} (unconstrained "
            f"{self.energy_unconstrained:.6g}), {self.iterations} iterations in {self.rounds} "
            f"rounds, {state}, min. distance {self.min_distance:.6g}, certified >= "
            f"{self.certified_clearance:.6g}, {self.seconds * 1e3:.2f} ms"
        )


class Path(OwnedHandle):
    """A point path designed by :func:`plan_path`.

    ``len(path)`` is the number of points. The points, times, keys and report are copied out
    of the library's ``vm_path``, which the path keeps for :meth:`sample` (the certified
    spline through the points); release it with :meth:`close` or a ``with`` block (else when
    the path is garbage-collected). The copied properties stay readable after that.
    """

    _kind = "Path"
    _state: _Handle  # adopted by _wrap, the only way to make one

    _points: np.ndarray
    _times: np.ndarray
    _key_indices: np.ndarray
    _time_range: Tuple[float, float]
    _report: PathReport
    _cyclic: bool

    def __init__(self) -> None:
        raise TypeError("paths are created by varmotion.plan_path(...)")

    @classmethod
    def _wrap(cls, handle: Any, key_count: int, cyclic: bool) -> "Path":
        lib = _lib.LIB
        self = cls.__new__(cls)
        self._adopt(handle, lib.vm_path_free)
        count = ctypes.c_size_t()
        lib.vm_path_point_count(handle, ctypes.byref(count))
        n = int(count.value)
        points = np.zeros((n, 3), dtype=np.float64)
        lib.vm_path_points(handle, _lib.as_double_p(points), 3 * n)
        times = np.zeros(n, dtype=np.float64)
        lib.vm_path_times(handle, _lib.as_double_p(times), n)
        keys = np.zeros(key_count, dtype=np.uintp)
        lib.vm_path_key_indices(
            handle, keys.ctypes.data_as(ctypes.POINTER(ctypes.c_size_t)), key_count
        )
        start, end = ctypes.c_double(), ctypes.c_double()
        lib.vm_path_time_range(handle, ctypes.byref(start), ctypes.byref(end))
        report = _lib.vm_plan_report()
        report.struct_size = ctypes.sizeof(report)
        lib.vm_path_report(handle, ctypes.byref(report))
        _lib.check_written(report, "vm_plan_report")

        self._points = readonly(points)
        self._times = readonly(times)
        self._key_indices = readonly(keys.astype(np.intp))
        self._time_range = (float(start.value), float(end.value))
        self._report = PathReport._from_c(report)
        self._cyclic = bool(cyclic)
        return self

    @property
    def points(self) -> np.ndarray:
        """``(n, 3)`` points of the path, the key points exactly as given among them."""
        return self._points

    @property
    def times(self) -> np.ndarray:
        """``(n,)`` times of the points, increasing. A cyclic path excludes the closing time
        (the end of :attr:`time_range`)."""
        return self._times

    @property
    def key_indices(self) -> np.ndarray:
        """``(k,)`` index of every key point among :attr:`points`, in key order."""
        return self._key_indices

    @property
    def key_times(self) -> np.ndarray:
        """``(k,)`` times at which the path passes through the key points."""
        return readonly(self._times[self._key_indices])

    @property
    def time_range(self) -> Tuple[float, float]:
        """``(start, end)``: the first time and, for open paths, the last one; for cyclic paths
        the time at which the path is back at its first point."""
        return self._time_range

    @property
    def cyclic(self) -> bool:
        """Whether the path is closed (periodic)."""
        return self._cyclic

    @property
    def report(self) -> PathReport:
        """The computation's :class:`PathReport`."""
        return self._report

    def sample(self, t: float) -> np.ndarray:
        """The point at time ``t`` on the C² cubic spline through the points at their times
        (natural; periodic for cyclic paths) — the curve whose clearance :func:`plan_path`
        certified. It hits every point at its time exactly. For open paths ``t`` must lie in
        :attr:`time_range`; cyclic paths wrap ``t`` modulo the period.

        Returns:
            An array of shape ``(3,)``.

        Raises:
            InvalidArgumentError: ``t`` not finite, or out of range for an open path.
            ValueError: the path is closed.
        """
        out = np.zeros(3, dtype=np.float64)
        self._state.call(_lib.LIB.vm_path_sample, float(t), _lib.as_double_p(out))
        return out

    def sample_many(self, times: npt.ArrayLike) -> np.ndarray:
        """:meth:`sample` at every entry of ``times``: an array of shape ``(m, 3)``."""
        ts = np.asarray(times, dtype=np.float64).reshape(-1)
        out = np.zeros((ts.shape[0], 3), dtype=np.float64)
        sample = _lib.LIB.vm_path_sample
        with self._borrow() as handle:
            for i, t in enumerate(ts):
                sample(handle, float(t), _lib.as_double_p(out[i]))
        return out

    def __len__(self) -> int:
        return int(self._times.shape[0])

    def __repr__(self) -> str:
        kind = "cyclic" if self._cyclic else "open"
        start, end = self._time_range
        return (
            f"<varmotion.Path {kind}, {len(self)} points, {len(self._key_indices)} keys, "
            f"t in [{start:.6g}, {end:.6g}]>"
        )


def plan_path(
    points: npt.ArrayLike,
    scene: Optional[Scene] = None,
    times: Optional[npt.ArrayLike] = None,
    energy: str = "e2",
    tension_weight: float = 0.0,
    cyclic: bool = False,
    sample_count: Optional[int] = None,
    clearance: float = 0.0,
    max_iterations: Optional[int] = None,
    tolerance: Optional[float] = None,
    step_rule: str = "footpoint_cone",
    progress: Optional[ProgressCallback] = None,
) -> Path:
    """Designs an energy-minimising path of a point through key points that keeps
    ``clearance`` from every obstacle of ``scene`` (``vm_plan_path``; thesis Alg. 6, VCDPO).

    The result is the unconstrained spline when that keeps the clearance; otherwise the
    library starts from geodesics in free space between the keys (which fixes the way around
    each obstacle: the shorter one) and optimises on a barrier surface whose blend radius
    shrinks towards 0 over rounds of iterations. The returned points' C² cubic spline (at
    :attr:`Path.times`; natural for open paths, periodic for cyclic ones) is certified to keep
    the clearance everywhere (``report.certified``, ``report.certified_clearance``).

    Args:
        points: ``(k, 3)`` key points, ``k ≥ 2`` (3 for ``energy="e3"``, open), each at least
            ``clearance`` away from every obstacle.
        scene: obstacles, or ``None`` (the result is then the unconstrained spline).
        times: ``None`` for chord-length times starting at 0 (consecutive points must then
            differ), or strictly increasing times: ``k`` of them for open paths, ``k + 1``
            for cyclic ones (the last is when the path is back at point 0).
        energy: ``"e1"``, ``"e2"`` (default), ``"tension"`` (E2 + w·E1) or ``"e3"``; not
            ``"smoothing"``.
        tension_weight: w ≥ 0 (1/time²) for ``energy="tension"``.
        cyclic: design a closed path.
        sample_count: the number of path points (keys included; cyclic: without the closing
            point). ``None`` (or 0): 50 per key interval, + 1 for open paths.
        clearance: distance δ ≥ 0 kept from every obstacle (world units).
        max_iterations: iteration limit of the last round (``None``:
            :data:`DEFAULT_MAX_ITERATIONS`).
        tolerance: relative residual of the last round (``None``: :data:`DEFAULT_TOLERANCE`).
        step_rule: ``"footpoint_cone"`` or ``"armijo"``.
        progress: as for :func:`varmotion.solve`; :attr:`Progress.blend_radius` shows the
            rounds.

    Returns:
        The :class:`Path`.

    Raises:
        InvalidArgumentError: too few points, shapes that do not match, non-finite or too
            large coordinates, bad times, the smoothing energy, too few samples, a negative
            clearance.
        KeyCollisionError: a key point closer than ``clearance`` to an obstacle (or inside
            one); the message names both.
        InfeasibleError: no path keeps the clearance between two key points, or none with
            ``sample_count`` points could be certified between them (more points may help).
        CancelledError: the progress callback asked to cancel.
        LimitError: too many points.
    """
    if scene is not None and not isinstance(scene, Scene):
        raise TypeError(f"scene must be a varmotion.Scene or None, got {type(scene).__name__}")
    settings = _Settings(
        energy=energy,
        tension_weight=tension_weight,
        smoothing_weight=1.0,
        cyclic=cyclic,
        max_iterations=max_iterations,
        tolerance=tolerance,
        step_rule=step_rule,
        progress=progress,
    )
    count = 0 if sample_count is None else _count(sample_count, "sample_count", _SIZE_MAX)
    keys = float_array(points, (3,), "points")
    key_count = keys.shape[0]
    if key_count == 0:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT, "points is empty: a path needs at least 2 points"
        )
    key_times = _times(times, key_count, cyclic, "points")
    lib = _lib.LIB

    def configure(config: Any) -> None:
        lib.vm_config_set_sample_count(config, count)
        lib.vm_config_set_clearance(config, float(clearance))

    # The scene stays in use (a close() from the progress callback waits) until the call ends.
    with borrowed(scene) as (scene_handle,):

        def call(config: Any, out: Any) -> None:
            lib.vm_plan_path(
                scene_handle,
                _lib.as_double_p(keys),
                key_count,
                _lib.optional_double_p(key_times),
                config,
                ctypes.byref(out),
            )

        path: Path = settings.run(
            configure,
            call,
            out_type=_lib.vm_path,
            free=lib.vm_path_free,
            wrap=lambda out: Path._wrap(out, key_count, settings.cyclic),
        )
    return path
