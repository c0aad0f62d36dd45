"""Computed motions: :class:`Motion` and its solve :class:`Report`."""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any, Dict, Optional, Tuple

import numpy as np
import numpy.typing as npt

from . import _lib
from ._arrays import readonly
from ._handle import OwnedHandle, _Handle, borrowed
from ._paths import PathLike, path_bytes

__all__ = ["Motion", "Report"]

METHOD_NAMES: Dict[int, str] = {
    _lib.VM_METHOD_AUTO: "auto",
    _lib.VM_METHOD_CMD: "cmd",
    _lib.VM_METHOD_VMD: "vmd",
    _lib.VM_METHOD_ENCLOSING_BALL: "enclosing_ball",
    _lib.VM_METHOD_FULL_SHAPE: "full_shape",
}
START_NAMES: Dict[int, str] = {
    _lib.VM_START_SCHEME: "scheme",
    _lib.VM_START_GEODESIC: "geodesic",
    _lib.VM_START_ENCLOSING_BALL: "enclosing_ball",
    _lib.VM_START_SAMPLING: "sampling",
}
ENERGY_NAMES: Dict[int, str] = {
    _lib.VM_ENERGY_E1: "e1",
    _lib.VM_ENERGY_E2: "e2",
    _lib.VM_ENERGY_TENSION: "tension",
    _lib.VM_ENERGY_E3: "e3",
    _lib.VM_ENERGY_SMOOTHING: "smoothing",
}
SCHEME_NAMES: Dict[int, str] = {
    -1: "none",
    _lib.VM_SCHEME_CUBIC: "cubic",
    _lib.VM_SCHEME_BSPLINE: "bspline",
    _lib.VM_SCHEME_TENSION: "tension",
    _lib.VM_SCHEME_NU_SPLINE: "nu_spline",
    _lib.VM_SCHEME_SUBDIVISION: "subdivision",
}


def _name(table: Dict[int, str], value: int) -> str:
    return table.get(value, f"unknown({value})")


def _optional_float(struct: Any, name: str) -> Optional[float]:
    """The field ``name`` as a float, or ``None`` when the library did not write it."""
    return float(getattr(struct, name)) if _lib.field_written(struct, name) else None


@dataclass(frozen=True)
class Report:
    """What a solve did (``vm_report``). Energies are discrete and per unit mass. The
    fields from ``residual_floor`` on are ``None`` with a library too old to report them.

    Attributes:
        method: the method that ran: ``"cmd"``, ``"vmd"`` or ``"enclosing_ball"`` (never
            ``"auto"``: with ``method="auto"`` this says what auto chose).
        energy: the energy minimised and measured: ``"e1"``, ``"e2"``, ``"tension"``,
            ``"e3"`` or ``"smoothing"``.
        curve_scheme: the CMD curve scheme of the start (``"cubic"``, ``"bspline"``,
            ``"tension"``, ``"nu_spline"``, ``"subdivision"``); ``"none"`` for
            :func:`varmotion.smooth_motion`, whose start is the input motion.
        iterations: optimiser iterations performed (0 for CMD).
        converged: whether the optimiser met its tolerance (always ``True`` for CMD).
        energy_initial: energy of the CMD start.
        energy_final: energy of the returned motion.
        energy_affine: energy of the unconstrained affine minimiser through the keys, a lower
            bound for every rigid motion with the same discretisation.
        residual: final relative tangential residual ``‖T v‖_Q / ‖X‖_Q`` (0 for CMD).
        min_clearance: smallest signed distance to the obstacles at the checked poses (every
            output pose and 9 evenly spaced points of :meth:`Motion.sample` between
            consecutive ones; ``inf`` without obstacles), exact at the smallest of them.
            Nothing is measured between the checked poses: see ``certified``.
        certified: whether the motion is proven to keep ``clearance`` everywhere along
            :meth:`Motion.sample`, between the checked poses too. Vacuously ``True`` without
            obstacles. ``"enclosing_ball"``: whether its certificate holds; the certificate
            is for the ball (radius ``enclosing_radius``) about the barycenter along the C²
            interpolant of the output barycenters, which encloses the body at every time
            whatever its rotation.
            ``"cmd"``/``"vmd"`` among obstacles: ``False`` (checked at the poses of
            ``min_clearance`` only, not certified yet).
        medial_axis_fallbacks: control intervals whose CMD samples were replaced by the
            geodesic of the principal-frame rotations (near-ambiguous closest rotations that
            refinement did not clear).
        seconds: wall-clock seconds spent in the solve.
        backtracks: step halvings done by the Armijo guard.
        keys_interpolated: whether every key pose is reproduced exactly (``False`` for CMD
            with B-splines and for the smoothing energy, whose keys are soft).
        residual_floor: estimated rounding floor of the relative residual (0 when not
            estimated); the optimiser also reports convergence when the residual reaches it.
            ``None`` with a library too old to report it.
        medial_axis_refinements: rotation keys CMD inserted where its affine curve came near
            the medial axis (``None`` with a library too old to report it).
        energy_unconstrained: energy of the unconstrained motion (VMD, or CMD when CMD was
            asked for) through the same keys with the same settings: equal to
            ``energy_final`` when the unconstrained motion was returned, otherwise the
            price of avoiding the obstacles is ``energy_final - energy_unconstrained``.
        certified_clearance: certified lower bound of the body–scene distance along the
            whole of :meth:`Motion.sample` (``inf`` without obstacles, ``-inf`` when not
            ``certified``). For ``"enclosing_ball"`` it is the ball's bound, below the
            body's true distance (``min_clearance`` is at least this).
        distance_seconds: seconds of ``seconds`` spent in distance work (key and clearance
            checks, the obstacle method's queries, grid and geodesic initial curve).
        blend_radius: the last blend radius of the barrier surface the barycenter path was
            optimised on (world units; 0 when no barrier iteration ran).
        enclosing_radius: radius of the enclosing ball about the barycenter (the body's
            bounding radius; ``"enclosing_ball"`` only, 0 otherwise).
        geodesic_intervals: key intervals whose barycenter path started from a geodesic in
            free space (Alg. 6 step 2) because the unconstrained path came too close there.
        start: where the last optimisation started: ``"scheme"`` (the curve scheme's motion,
            CMD), ``"geodesic"`` (the enclosing ball's path from geodesics),
            ``"enclosing_ball"`` (the full-shape method from the enclosing-ball motion) or
            ``"sampling"`` (the full-shape method from the narrow-passage planner, when the
            enclosing ball cannot pass).
        planner_samples: samples the narrow-passage planner drew (0 when it did not run).
        optimised_nodes: nodes of the optimised polygon: the pose count, or fewer when the
            sample count asks for more steps per key interval than the energy's discrete
            system resolves (E2, tension, smoothing: 2048; E3: 192); the poses are then
            samples of :meth:`Motion.sample`'s interpolant through the optimised polygon.
    """

    method: str
    energy: str
    curve_scheme: str
    iterations: int
    converged: bool
    energy_initial: float
    energy_final: float
    energy_affine: float
    residual: float
    min_clearance: float
    certified: bool
    medial_axis_fallbacks: int
    seconds: float
    backtracks: int
    keys_interpolated: bool
    residual_floor: Optional[float] = None
    medial_axis_refinements: Optional[int] = None
    energy_unconstrained: Optional[float] = None
    certified_clearance: Optional[float] = None
    distance_seconds: Optional[float] = None
    blend_radius: Optional[float] = None
    enclosing_radius: Optional[float] = None
    geodesic_intervals: Optional[int] = None
    start: Optional[str] = None
    planner_samples: Optional[int] = None
    optimised_nodes: Optional[int] = None

    @classmethod
    def _from_c(cls, r: _lib.vm_report) -> "Report":
        return cls(
            method=_name(METHOD_NAMES, int(r.method)),
            energy=_name(ENERGY_NAMES, int(r.energy)),
            curve_scheme=_name(SCHEME_NAMES, int(r.curve_scheme)),
            iterations=int(r.iterations),
            converged=bool(r.converged),
            energy_initial=float(r.energy_initial),
            energy_final=float(r.energy_final),
            energy_affine=float(r.energy_affine),
            residual=float(r.residual),
            min_clearance=float(r.min_clearance),
            certified=bool(r.certified),
            medial_axis_fallbacks=int(r.medial_axis_fallbacks),
            seconds=float(r.seconds),
            backtracks=int(r.backtracks),
            keys_interpolated=bool(r.keys_interpolated),
            residual_floor=(
                float(r.residual_floor) if _lib.field_written(r, "residual_floor") else None
            ),
            medial_axis_refinements=(
                int(r.medial_axis_refinements)
                if _lib.field_written(r, "medial_axis_refinements")
                else None
            ),
            energy_unconstrained=_optional_float(r, "energy_unconstrained"),
            certified_clearance=_optional_float(r, "certified_clearance"),
            distance_seconds=_optional_float(r, "distance_seconds"),
            blend_radius=_optional_float(r, "blend_radius"),
            enclosing_radius=_optional_float(r, "enclosing_radius"),
            geodesic_intervals=(
                int(r.geodesic_intervals) if _lib.field_written(r, "geodesic_intervals") else None
            ),
            start=(_name(START_NAMES, int(r.start)) if _lib.field_written(r, "start") else None),
            planner_samples=(
                int(r.planner_samples) if _lib.field_written(r, "planner_samples") else None
            ),
            optimised_nodes=(
                int(r.optimised_nodes) if _lib.field_written(r, "optimised_nodes") else None
            ),
        )

    def summary(self) -> str:
        """A one-line human-readable summary."""
        state = "converged" if self.converged else "not converged"
        return (
            f"{self.method.upper()} ({self.energy}): energy {self.energy_initial:.6g} -> "
            f"{self.energy_final:.6g} (affine bound {self.energy_affine:.6g}), "
            f"{self.iterations} iterations, {state}, residual {self.residual:.3g}, "
            f"{self.seconds * 1e3:.2f} ms{self._obstacle_summary()}"
        )

    def _obstacle_summary(self) -> str:
        if self.min_clearance == float("inf"):
            return ""
        text = f"; min. clearance {self.min_clearance:.6g}"
        if self.certified and self.certified_clearance is not None:
            text += f", certified >= {self.certified_clearance:.6g}"
        elif not self.certified:
            text += ", not certified"
        if self.energy_unconstrained is not None and self.energy_unconstrained != self.energy_final:
            text += f", unconstrained energy {self.energy_unconstrained:.6g}"
        return text


class Motion(OwnedHandle):
    """A computed motion (``vm_motion``), returned by :func:`varmotion.solve`.

    The output poses, their times, the key indices, the time range and the report are copied
    out once at construction into read-only numpy arrays; they stay available after
    :meth:`close`. Only :meth:`sample` needs the C object, which is released by :meth:`close`,
    at the end of a ``with`` block, or when the motion is garbage-collected.

    ``len(motion)`` is the number of output poses.
    """

    _kind = "Motion"
    _state: _Handle  # adopted by _wrap, the only way to make one
    _quaternions: np.ndarray
    _translations: np.ndarray
    _times: np.ndarray
    _key_indices: np.ndarray
    _time_range: Tuple[float, float]
    _report: Report
    _cyclic: bool

    def __init__(self) -> None:
        raise TypeError(
            "motions are created by varmotion.solve(...) or varmotion.smooth_motion(...)"
        )

    @classmethod
    def _wrap(cls, handle: Any, cyclic: bool) -> "Motion":
        self = cls.__new__(cls)
        self._adopt(handle, _lib.LIB.vm_motion_free)
        lib = _lib.LIB

        count = ctypes.c_size_t()
        lib.vm_motion_pose_count(handle, ctypes.byref(count))
        n = int(count.value)

        poses = np.zeros((n, 7), dtype=np.float64)  # n vm_pose structs, back to back
        lib.vm_motion_poses(handle, _lib.as_pose_p(poses), n)
        times = np.zeros(n, dtype=np.float64)
        lib.vm_motion_times(handle, _lib.as_double_p(times), n)
        lib.vm_motion_key_count(handle, ctypes.byref(count))
        key_count = int(count.value)
        keys = np.zeros(key_count, dtype=np.uintp)
        lib.vm_motion_key_indices(
            handle, keys.ctypes.data_as(ctypes.POINTER(ctypes.c_size_t)), key_count
        )
        start, end = ctypes.c_double(), ctypes.c_double()
        lib.vm_motion_time_range(handle, ctypes.byref(start), ctypes.byref(end))
        report = _lib.vm_report()
        report.struct_size = ctypes.sizeof(report)
        lib.vm_motion_report(handle, ctypes.byref(report))
        _lib.check_written(report, "vm_report")

        self._quaternions = readonly(np.ascontiguousarray(poses[:, :4]))
        self._translations = readonly(np.ascontiguousarray(poses[:, 4:]))
        self._times = readonly(times)
        self._key_indices = readonly(keys.astype(np.intp))
        self._time_range = (float(start.value), float(end.value))
        self._report = Report._from_c(report)
        self._cyclic = bool(cyclic)
        return self

    @property
    def times(self) -> np.ndarray:
        """``(n,)`` times of the output poses, increasing. A cyclic motion excludes the
        closing time (the end of :attr:`time_range`)."""
        return self._times

    @property
    def quaternions(self) -> np.ndarray:
        """``(n, 4)`` unit quaternions (w, x, y, z) of the output poses, sign-continuous
        (consecutive dot products ≥ 0)."""
        return self._quaternions

    @property
    def translations(self) -> np.ndarray:
        """``(n, 3)`` translations of the output poses."""
        return self._translations

    @property
    def key_indices(self) -> np.ndarray:
        """``(k,)`` index of every key pose among the output poses, in key order."""
        return self._key_indices

    @property
    def key_times(self) -> np.ndarray:
        """``(k,)`` times at which the motion passes through the keys."""
        return readonly(self._times[self._key_indices])

    @property
    def time_range(self) -> Tuple[float, float]:
        """``(start, end)``: the first output time and, for open motions, the last one; for
        cyclic motions the time at which the motion is back at its first pose."""
        return self._time_range

    @property
    def cyclic(self) -> bool:
        """Whether the motion is closed (periodic)."""
        return self._cyclic

    @property
    def report(self) -> Report:
        """The solve's :class:`Report`."""
        return self._report

    def sample(self, t: float) -> Tuple[np.ndarray, np.ndarray]:
        """The pose at time ``t`` on the C² interpolant through the output poses.

        The interpolant hits every output pose exactly. For open motions ``t`` must lie in
        :attr:`time_range`; cyclic motions wrap ``t`` modulo the period. The quaternion's sign
        follows the output pose at the start of the interval containing ``t``.

        Returns:
            ``(quaternion, translation)``: arrays of shape ``(4,)`` (w, x, y, z) and ``(3,)``.

        Raises:
            InvalidArgumentError: ``t`` not finite, or out of range for an open motion.
            ValueError: the motion is closed.
        """
        pose = _lib.vm_pose()
        # One use of the handle for the call (`with self._borrow()`, inlined: the hot path).
        self._state.call(_lib.LIB.vm_motion_sample, float(t), ctypes.byref(pose))
        return (
            np.array(pose.rotation[:], dtype=np.float64),
            np.array(pose.translation[:], dtype=np.float64),
        )

    def sample_many(self, times: npt.ArrayLike) -> Tuple[np.ndarray, np.ndarray]:
        """:meth:`sample` at every entry of ``times``.

        Returns:
            ``(quaternions, translations)`` of shapes ``(m, 4)`` and ``(m, 3)``.
        """
        ts = np.asarray(times, dtype=np.float64).reshape(-1)
        out = np.zeros((ts.shape[0], 7), dtype=np.float64)
        pose = _lib.vm_pose()
        sample = _lib.LIB.vm_motion_sample
        with self._borrow() as handle:
            for i, t in enumerate(ts):
                sample(handle, float(t), ctypes.byref(pose))
                out[i, :4] = pose.rotation[:]
                out[i, 4:] = pose.translation[:]
        return np.ascontiguousarray(out[:, :4]), np.ascontiguousarray(out[:, 4:])

    def write_gltf(
        self, path: PathLike, scene: Optional[Any] = None, ghost_keys: bool = False
    ) -> None:
        """Writes the motion as a glTF 2.0 binary file (``.glb``; ``vm_motion_write_gltf``).

        Node 0 (``"body"``) draws the body's mesh (a point body as small octahedra) and is
        animated by the animation ``"motion"``: translation and rotation keyframes at the
        output times, ``LINEAR`` interpolation, rotations as normalised sign-continuous
        (x, y, z, w) quaternions; a cyclic motion gets a last keyframe at the period's end
        back at the first pose. Times are shifted to start at 0 only when the first one is
        negative. glTF stores float32.

        Args:
            path: the file to create or replace.
            scene: a :class:`~varmotion.Scene` whose obstacles are added as static meshes.
            ghost_keys: add a semi-transparent static copy of the body at every key pose.

        Raises:
            InvalidArgumentError: the file cannot be written, values beyond float32 range.
            LimitError: the file would exceed 4 GiB.
        """
        from ._scene import Scene

        if self.closed:
            raise ValueError(f"operation on a closed {self._kind}")
        if scene is not None and not isinstance(scene, Scene):
            raise TypeError(f"scene must be a varmotion.Scene or None, got {type(scene).__name__}")
        flags = _lib.VM_GLTF_GHOST_KEYS if ghost_keys else 0
        with borrowed(self, scene) as (handle, scene_handle):
            _lib.LIB.vm_motion_write_gltf(handle, scene_handle, path_bytes(path), flags)

    def __len__(self) -> int:
        return int(self._times.shape[0])

    def __repr__(self) -> str:
        kind = "cyclic" if self._cyclic else "open"
        start, end = self._time_range
        state = ", closed" if self.closed else ""
        return (
            f"<varmotion.Motion {kind}, {len(self)} poses, {len(self._key_indices)} keys, "
            f"t in [{start:.6g}, {end:.6g}], {self._report.method}{state}>"
        )
