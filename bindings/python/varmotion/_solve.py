"""Motion design: :func:`solve` and the :class:`Progress` passed to its callback."""

from __future__ import annotations

import ctypes
import operator
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Union

import numpy as np
import numpy.typing as npt

from . import _lib
from ._arrays import float_array
from ._body import Body
from ._errors import VM_ERR_INVALID_ARGUMENT, VarmotionError
from ._handle import borrowed
from ._motion import Motion
from ._scene import Scene

__all__ = [
    "solve",
    "smooth_motion",
    "Progress",
    "ProgressCallback",
    "ENERGIES",
    "METHODS",
    "STEP_RULES",
    "CURVE_SCHEMES",
    "KNOT_KINDS",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_TOLERANCE",
]

#: Energy names accepted by :func:`solve` and their ``VM_ENERGY_*`` values.
ENERGIES: Dict[str, int] = {
    "e1": _lib.VM_ENERGY_E1,
    "e2": _lib.VM_ENERGY_E2,
    "tension": _lib.VM_ENERGY_TENSION,
    "e3": _lib.VM_ENERGY_E3,
    "smoothing": _lib.VM_ENERGY_SMOOTHING,
}
#: Method names accepted by :func:`solve` and their ``VM_METHOD_*`` values.
METHODS: Dict[str, int] = {
    "auto": _lib.VM_METHOD_AUTO,
    "cmd": _lib.VM_METHOD_CMD,
    "vmd": _lib.VM_METHOD_VMD,
    "enclosing_ball": _lib.VM_METHOD_ENCLOSING_BALL,
    "full_shape": _lib.VM_METHOD_FULL_SHAPE,
}
#: Optimiser step-size rules accepted by :func:`solve` and their ``VM_STEP_*`` values.
STEP_RULES: Dict[str, int] = {
    "footpoint_cone": _lib.VM_STEP_FOOTPOINT_CONE,
    "armijo": _lib.VM_STEP_ARMIJO,
}
#: CMD curve schemes accepted by :func:`solve` and their ``VM_SCHEME_*`` values.
CURVE_SCHEMES: Dict[str, int] = {
    "cubic": _lib.VM_SCHEME_CUBIC,
    "bspline": _lib.VM_SCHEME_BSPLINE,
    "tension": _lib.VM_SCHEME_TENSION,
    "nu_spline": _lib.VM_SCHEME_NU_SPLINE,
    "subdivision": _lib.VM_SCHEME_SUBDIVISION,
}
#: B-spline knot kinds accepted by :func:`solve` and their ``VM_KNOTS_*`` values.
KNOT_KINDS: Dict[str, int] = {
    "uniform": _lib.VM_KNOTS_UNIFORM,
    "chord_length": _lib.VM_KNOTS_CHORD_LENGTH,
}

#: The library's default iteration limit (``vm_config_new``).
DEFAULT_MAX_ITERATIONS = 200
#: The library's default relative residual tolerance (``vm_config_new``).
DEFAULT_TOLERANCE = 1e-9

_UINT32_MAX = 0xFFFFFFFF
_INT32_MIN = -(2**31)
_INT32_MAX = 2**31 - 1
_SIZE_MAX = 2 ** (8 * ctypes.sizeof(ctypes.c_size_t)) - 1


@dataclass(frozen=True)
class Progress:
    """One optimiser iterate, as passed to the ``progress`` callback of :func:`solve`.

    Attributes:
        iteration: iterations completed so far.
        max_iterations: the iteration limit.
        energy: energy of the current motion (per unit mass; of the current path for
            :func:`varmotion.plan_path`).
        residual: relative tangential residual of the current motion.
        blend_radius: blend radius (world units) of the barrier surface the iteration runs
            on. It shrinks towards 0 over the rounds of an obstacle method's path
            optimisation (the enclosing-ball method's barycenter path,
            :func:`varmotion.plan_path`); 0 for iterations without a barrier (VMD, the
            enclosing-ball method's rotations) and with a library too old to report it.
    """

    iteration: int
    max_iterations: int
    energy: float
    residual: float
    blend_radius: float = 0.0


#: ``progress(p)`` is called once per optimiser iterate; a truthy result cancels the solve.
ProgressCallback = Callable[[Progress], Any]


def _choice(table: Dict[str, int], value: str, name: str) -> int:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a string, one of {', '.join(map(repr, table))}")
    try:
        return table[value]
    except KeyError:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"unknown {name} {value!r}; valid choices: {', '.join(map(repr, table))}",
        ) from None


def _count(value: Any, name: str, maximum: int) -> int:
    try:
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}") from None
    if n < 0 or n > maximum:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT, f"{name} = {n} is out of range [0, {maximum}]"
        )
    return n


def _int32(value: Any, name: str) -> int:
    try:
        n = operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, got {type(value).__name__}") from None
    if n < _INT32_MIN or n > _INT32_MAX:
        raise _lib.make_error(VM_ERR_INVALID_ARGUMENT, f"{name} = {n} does not fit int32_t")
    return n


class _Trampoline:
    """Adapts a Python progress callable to ``vm_progress_fn``.

    No Python exception may unwind into the library: an exception raised by the callable (or
    while building its argument, or converting its result to ``bool``) is stored, the solve
    is cancelled, and :func:`solve` re-raises the stored exception once ``vm_solve`` returns.
    """

    def __init__(self, callback: ProgressCallback) -> None:
        self.callback = callback
        self.error: Optional[BaseException] = None
        # Must stay alive for the whole vm_solve call: the config holds only its address.
        self.c_function = _lib.vm_progress_fn(self._call)

    def _call(self, user_data: Any, progress: Any) -> int:
        try:
            if self.error is not None:
                return 1
            p = progress.contents
            _lib.check_written(p, "vm_progress")
            info = Progress(
                iteration=int(p.iteration),
                max_iterations=int(p.max_iterations),
                energy=float(p.energy),
                residual=float(p.residual),
                blend_radius=(
                    float(p.blend_radius) if _lib.field_written(p, "blend_radius") else 0.0
                ),
            )
            return 1 if self.callback(info) else 0
        except BaseException as exc:  # noqa: B036 - must not cross into C, re-raised later
            self.error = exc
            return 1


def solve(
    body: Body,
    quaternions: npt.ArrayLike,
    translations: npt.ArrayLike,
    times: Optional[npt.ArrayLike] = None,
    scene: Optional[Scene] = None,
    energy: str = "e2",
    tension_weight: float = 0.0,
    method: str = "auto",
    cyclic: bool = False,
    samples: Optional[int] = None,
    clearance: float = 0.0,
    max_iterations: Optional[int] = None,
    tolerance: Optional[float] = None,
    step_rule: str = "footpoint_cone",
    progress: Optional[ProgressCallback] = None,
    curve_scheme: str = "cubic",
    bspline_degree: int = _lib.VM_DEFAULT_BSPLINE_DEGREE,
    bspline_knots: str = "uniform",
    spline_tension: float = 0.0,
    nu: Optional[Union[float, npt.ArrayLike]] = None,
    subdivision_rounds: int = _lib.VM_DEFAULT_SUBDIVISION_ROUNDS,
    smoothing_weight: float = 1.0,
) -> Motion:
    """Designs a motion of ``body`` through key poses (``vm_solve``).

    Args:
        body: the moving :class:`Body`.
        quaternions: ``(k, 4)`` key rotations as unit quaternions (w, x, y, z), ``k ≥ 2``;
            each must have norm 1 within 1e-6 (they are normalised); q and −q are the same.
        translations: ``(k, 3)`` key translations. Key ``i`` maps body to world coordinates:
            ``x_world = R(quaternions[i]) @ x_body + translations[i]``.
        times: ``None`` for chord-length times in the body metric starting at 0 (consecutive
            keys must then differ), or strictly increasing key times: ``k`` of them for open
            motions, ``k + 1`` for cyclic ones (the last is when the motion is back at key 0).
        scene: obstacles, or ``None`` (an empty scene equals ``None``). With obstacles
            every key must keep ``clearance`` from them (else :class:`KeyCollisionError`).
            What happens then depends on ``method``; every returned motion keeps
            ``clearance`` at every output pose and at 9 evenly spaced points of
            :meth:`Motion.sample` between consecutive output poses (``report.min_clearance``
            is the smallest distance measured there), and ``report.certified`` says whether
            that is also proven between them.
        energy: ``"e1"`` (∫‖ẋ‖², geodesics between keys), ``"e2"`` (∫‖ẍ‖², default),
            ``"tension"`` (E2 + w·E1), ``"e3"`` (∫‖x⃛‖², quintic; open motions need 3 keys)
            or ``"smoothing"`` (∫‖ẍ‖² + μ Σ‖x(t_i) − key_i‖²: soft keys that VMD moves).
        tension_weight: w ≥ 0 (1/time²) for ``energy="tension"``; ignored otherwise.
        method: ``"auto"`` (default: the unconstrained VMD motion when there are no
            obstacles or it keeps ``clearance`` at the checked poses and is certified between
            them — then ``report.method == "vmd"`` — otherwise the enclosing-ball motion
            refined by the full-shape method, ``report.method == "full_shape"`` (or
            ``"enclosing_ball"`` when the refinement is not lower in energy or not
            certified); where the enclosing ball cannot pass, the full-shape method from a
            sampling planner), ``"cmd"`` (the curve scheme applied to the keys' affine maps,
            projected), ``"vmd"`` (CMD, then energy minimisation on rigid poses),
            ``"enclosing_ball"`` (VMDPO I, thesis Alg. 7: the barycenter path keeps the
            body's bounding radius plus ``clearance`` from the obstacles, certified along
            :meth:`Motion.sample`; the rotations are VMD's; it cannot pass openings
            narrower than the ball) or ``"full_shape"`` (VMDPO II, thesis Alg. 8: the
            enclosing-ball motion optimised with the body's exact distance on the barrier
            manifold, certified; lower energy, 2–5 times the enclosing ball's time with coarse
            meshes, about 10 times with 50k-triangle ones; the
            enclosing-ball motion is returned when it is not lower in energy or cannot be
            certified). ``"cmd"`` and ``"vmd"`` never avoid obstacles: a
            motion that comes closer than ``clearance`` raises :class:`InfeasibleError`.
            Without obstacles the obstacle methods are VMD (``report.method == "vmd"``).
        cyclic: design a closed (periodic) motion.
        samples: total number of output poses (keys included; cyclic: without the closing
            pose). ``None`` (or 0) is the library default, 50 per key interval (+1 for open
            motions), or for ``curve_scheme="subdivision"`` the subdivision points
            (``2**subdivision_rounds`` steps per key interval). Every key interval needs at
            least one interior pose.
        clearance: margin δ ≥ 0 kept from obstacles (world units, default 0: no overlap).
        max_iterations: optimiser iteration limit, ``None`` for the default
            (:data:`DEFAULT_MAX_ITERATIONS`). 0 returns the CMD start unoptimised.
        tolerance: stop when the relative tangential residual is at most this; ``None`` for
            the default (:data:`DEFAULT_TOLERANCE`).
        step_rule: ``"footpoint_cone"`` (footpoint-cone development with Armijo guard,
            default) or ``"armijo"`` (plain Armijo backtracking).
        progress: optional callable, called on this thread once per optimiser iterate with a
            :class:`Progress`. Return a truthy value to cancel the solve (which then raises
            :class:`CancelledError`); ``None``/``False`` continues. An exception raised by the
            callback cancels the solve and is re-raised unchanged by :func:`solve`. The
            callback must not start another solve with ``progress`` from inside itself on the
            same call (it may do anything else).
        curve_scheme: the CMD curve scheme (VMD's start): ``"cubic"`` (default),
            ``"bspline"`` (approximating, the keys are control points), ``"tension"``,
            ``"nu_spline"`` or ``"subdivision"``. VMD interpolates the keys from any start.
        bspline_degree: 1 to 4 for ``"bspline"``.
        bspline_knots: ``"uniform"`` or ``"chord_length"`` for ``"bspline"``.
        spline_tension: σ ≥ 0 (1/time) for ``curve_scheme="tension"``.
        nu: ν ≥ 0 (1/time) for ``"nu_spline"``: ``None`` (all 0), one number for every key,
            or one per key.
        subdivision_rounds: 1 to 20 for ``"subdivision"``.
        smoothing_weight: μ > 0 (1/time³) for ``energy="smoothing"``; ignored otherwise.

    Returns:
        The :class:`Motion`. Not converging within the iteration limit is not an error: see
        ``motion.report.converged``.

    Raises:
        ValueError: unknown ``energy``, ``method``, ``step_rule``, ``curve_scheme`` or
            ``bspline_knots`` (as an :class:`InvalidArgumentError`, which is a
            :class:`ValueError`).
        InvalidArgumentError: fewer than 2 keys, shapes that do not match, wrong number of
            times, non-finite values, quaternion norm off, times not increasing, equal
            consecutive keys with ``times=None``, too few samples, negative weights, a
            B-spline degree out of range or above the key count − 1, bad ν or rounds.
        KeyCollisionError: a key overlaps an obstacle or comes closer than ``clearance``
            (the message names the key, the obstacle and the signed distance).
        InfeasibleError: ``method="cmd"`` or ``"vmd"`` and the motion comes closer to an
            obstacle than ``clearance``; the enclosing-ball method found no path (a key whose
            enclosing ball comes closer than ``clearance``, no way between two keys, or no
            certified path with ``samples`` output poses: more may help).
        UnsupportedError: the smoothing energy with an obstacle method (its keys are
            soft).
        CancelledError: the progress callback asked to cancel.
        LimitError: too many samples.
    """
    if not isinstance(body, Body):
        raise TypeError(f"body must be a varmotion.Body, got {type(body).__name__}")
    if scene is not None and not isinstance(scene, Scene):
        raise TypeError(f"scene must be a varmotion.Scene or None, got {type(scene).__name__}")
    settings = _Settings(
        energy=energy,
        tension_weight=tension_weight,
        smoothing_weight=smoothing_weight,
        cyclic=cyclic,
        max_iterations=max_iterations,
        tolerance=tolerance,
        step_rule=step_rule,
        progress=progress,
    )
    method_id = _choice(METHODS, method, "method")
    scheme_id = _choice(CURVE_SCHEMES, curve_scheme, "curve_scheme")
    knots_id = _choice(KNOT_KINDS, bspline_knots, "bspline_knots")
    degree = _int32(bspline_degree, "bspline_degree")
    rounds = _count(subdivision_rounds, "subdivision_rounds", _UINT32_MAX)
    sample_count = 0 if samples is None else _count(samples, "samples", _SIZE_MAX)
    nu_values = (
        np.zeros(0, dtype=np.float64)
        if nu is None
        else float_array(np.atleast_1d(np.asarray(nu, dtype=np.float64)), (), "nu")
    )

    q = float_array(quaternions, (4,), "quaternions")
    t = float_array(translations, (3,), "translations")
    key_count = q.shape[0]
    if t.shape[0] != key_count:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"quaternions has {key_count} keys but translations has {t.shape[0]}",
        )
    keys = np.ascontiguousarray(np.concatenate([q, t], axis=1))  # k vm_pose structs
    key_times = _times(times, key_count, cyclic, "keys")

    lib = _lib.LIB

    def configure(config: Any) -> None:
        lib.vm_config_set_method(config, method_id)
        lib.vm_config_set_curve_scheme(config, scheme_id)
        lib.vm_config_set_bspline(config, degree, knots_id)
        lib.vm_config_set_spline_tension(config, float(spline_tension))
        lib.vm_config_set_nu(config, _lib.as_double_p(nu_values), nu_values.shape[0])
        lib.vm_config_set_subdivision_rounds(config, rounds)
        lib.vm_config_set_sample_count(config, sample_count)
        lib.vm_config_set_clearance(config, float(clearance))

    # The body and the scene stay in use until the solve returns: a close() meanwhile (from
    # another thread, or from the progress callback) is carried out then.
    with borrowed(body, scene) as (body_handle, scene_handle):

        def call(config: Any, out: Any) -> None:
            lib.vm_solve(
                body_handle,
                scene_handle,
                _lib.as_pose_p(keys),
                _lib.optional_double_p(key_times),
                key_count,
                config,
                ctypes.byref(out),
            )

        motion: Motion = settings.run(configure, call)
    return motion


def smooth_motion(
    body: Body,
    quaternions: npt.ArrayLike,
    translations: npt.ArrayLike,
    times: Optional[npt.ArrayLike] = None,
    fixed: Optional[npt.ArrayLike] = None,
    energy: str = "e2",
    tension_weight: float = 0.0,
    smoothing_weight: float = 1.0,
    cyclic: bool = False,
    max_iterations: Optional[int] = None,
    tolerance: Optional[float] = None,
    step_rule: str = "footpoint_cone",
    progress: Optional[ProgressCallback] = None,
) -> Motion:
    """Smooths a dense (e.g. noisy) motion (``vm_smooth_motion``; thesis Remark 4.7, Fig. 5.4).

    The poses marked in ``fixed`` stay exactly in place; the others move to lower the
    energy, for ``max_iterations`` iterations or until ``tolerance`` is met. The barycenter
    path is set to its exact optimum (it decouples, Thm. 6); the iterations move the
    rotations.

    Args:
        body: the moving :class:`Body`.
        quaternions: ``(n, 4)`` rotations (w, x, y, z) of the input motion, ``n ≥ 3`` (4 for
            E3), each of norm 1 within 1e-6.
        translations: ``(n, 3)`` translations.
        times: ``None`` for chord-length times in the body metric, or strictly increasing
            times: ``n`` for open motions, ``n + 1`` for cyclic ones.
        fixed: ``(n,)`` booleans (or 0/1), ``True`` to hold a pose; ``None`` for no fixed
            pose. Open motions need at least 2 fixed poses with E2 (3 with E3, 1 with E1 or
            tension w > 0), cyclic ones 1; ``energy="smoothing"`` needs none (every pose then
            pulls its node back with weight ``smoothing_weight``).
        energy: ``"e1"``, ``"e2"`` (default), ``"tension"``, ``"e3"`` or ``"smoothing"``.
        tension_weight: w ≥ 0 for ``energy="tension"``.
        smoothing_weight: μ > 0 for ``energy="smoothing"``.
        cyclic: the motion is closed.
        max_iterations: iteration limit (``None``: :data:`DEFAULT_MAX_ITERATIONS`; the thesis
            uses a few).
        tolerance: relative residual at which to stop (``None``: :data:`DEFAULT_TOLERANCE`).
        step_rule: ``"footpoint_cone"`` or ``"armijo"``.
        progress: as for :func:`solve`.

    Returns:
        The smoothed :class:`Motion` at the input times; its ``key_indices`` are the fixed
        poses, reproduced exactly; ``report.curve_scheme`` is ``"none"``.

    Raises:
        InvalidArgumentError: too few poses or fixed poses, ``fixed`` of the wrong length or
            with values other than 0/1, non-finite values, quaternion norm off, bad times,
            bad weights.
        CancelledError: the progress callback asked to cancel.
        LimitError: too many poses.
    """
    if not isinstance(body, Body):
        raise TypeError(f"body must be a varmotion.Body, got {type(body).__name__}")
    settings = _Settings(
        energy=energy,
        tension_weight=tension_weight,
        smoothing_weight=smoothing_weight,
        cyclic=cyclic,
        max_iterations=max_iterations,
        tolerance=tolerance,
        step_rule=step_rule,
        progress=progress,
    )
    q = float_array(quaternions, (4,), "quaternions")
    t = float_array(translations, (3,), "translations")
    count = q.shape[0]
    if t.shape[0] != count:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"quaternions has {count} poses but translations has {t.shape[0]}",
        )
    poses = np.ascontiguousarray(np.concatenate([q, t], axis=1))
    pose_times = _times(times, count, cyclic, "poses")
    mask: Optional[np.ndarray] = None
    if fixed is not None:
        raw = np.asarray(fixed)
        if raw.ndim != 1:
            raise _lib.make_error(
                VM_ERR_INVALID_ARGUMENT, f"fixed: expected shape (n,), got shape {raw.shape}"
            )
        if raw.dtype == np.bool_:
            mask = raw.astype(np.uint8)
        elif raw.dtype.kind in "iu":
            bad = np.flatnonzero((raw != 0) & (raw != 1))
            if bad.size:
                i = int(bad[0])
                raise _lib.make_error(
                    VM_ERR_INVALID_ARGUMENT,
                    f"fixed[{i}] = {raw[i]}: use booleans or 0 (free) / 1 (fixed)",
                )
            mask = raw.astype(np.uint8)
        else:
            raise TypeError(f"fixed must hold booleans or 0/1 integers, got dtype {raw.dtype}")
        mask = np.ascontiguousarray(mask)

    lib = _lib.LIB

    with body._borrow() as body_handle:

        def call(config: Any, out: Any) -> None:
            lib.vm_smooth_motion(
                body_handle,
                _lib.as_pose_p(poses),
                _lib.optional_double_p(pose_times),
                count,
                None if mask is None else _lib.as_uint8_p(mask),
                0 if mask is None else mask.shape[0],
                config,
                ctypes.byref(out),
            )

        motion: Motion = settings.run(lambda config: None, call)
    return motion


def _times(
    times: Optional[npt.ArrayLike], count: int, cyclic: bool, what: str
) -> Optional[np.ndarray]:
    if times is None:
        return None
    values = float_array(times, (), "times")
    expected = count + 1 if cyclic else count
    if values.shape[0] != expected:
        kind = f"a cyclic motion needs one more time than {what}" if cyclic else (
            f"an open motion needs one time per {what[:-1]}"
        )
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"times has {values.shape[0]} entries but {count} {what} were given "
            f"({kind}: expected {expected})",
        )
    return values


class _Settings:
    """The configuration shared by :func:`solve` and :func:`smooth_motion`, and the call
    sequence around the C function: create a ``vm_config``, set it, call, release it, and
    re-raise a progress callback's exception."""

    def __init__(
        self,
        energy: str,
        tension_weight: float,
        smoothing_weight: float,
        cyclic: bool,
        max_iterations: Optional[int],
        tolerance: Optional[float],
        step_rule: str,
        progress: Optional[ProgressCallback],
    ) -> None:
        if progress is not None and not callable(progress):
            raise TypeError("progress must be callable or None")
        self.energy_id = _choice(ENERGIES, energy, "energy")
        self.weight = float(
            smoothing_weight if self.energy_id == _lib.VM_ENERGY_SMOOTHING else tension_weight
        )
        self.cyclic = bool(cyclic)
        self.step_id = _choice(STEP_RULES, step_rule, "step_rule")
        self.iterations = (
            DEFAULT_MAX_ITERATIONS
            if max_iterations is None
            else _count(max_iterations, "max_iterations", _UINT32_MAX)
        )
        self.tolerance = DEFAULT_TOLERANCE if tolerance is None else float(tolerance)
        self.progress = progress

    def run(
        self,
        configure: Callable[[Any], None],
        call: Callable[[Any, Any], None],
        out_type: Any = None,
        free: Optional[Callable[[Any], None]] = None,
        wrap: Optional[Callable[[Any], Any]] = None,
    ) -> Any:
        """Runs ``call(config, out)`` with a configured ``vm_config``; ``out`` is a NULL
        ``POINTER(out_type)`` (default ``vm_motion``) that ``wrap`` turns into the result
        (default :meth:`Motion._wrap`) and ``free`` releases when the result is dropped."""
        lib = _lib.LIB
        trampoline = _Trampoline(self.progress) if self.progress is not None else None
        config = ctypes.POINTER(_lib.vm_config)()
        lib.vm_config_new(ctypes.byref(config))
        out = ctypes.POINTER(_lib.vm_motion if out_type is None else out_type)()
        failure: Optional[VarmotionError] = None
        try:
            lib.vm_config_set_energy(config, self.energy_id, self.weight)
            lib.vm_config_set_cyclic(config, 1 if self.cyclic else 0)
            lib.vm_config_set_iterations(config, self.iterations, self.tolerance)
            lib.vm_config_set_step_rule(config, self.step_id)
            configure(config)
            if trampoline is not None:
                # `trampoline` (and with it the C function pointer) lives until this function
                # returns, i.e. beyond the call and vm_config_free.
                lib.vm_config_set_progress(config, trampoline.c_function, None)
            try:
                call(config, out)
            except VarmotionError as exc:
                failure = exc
        finally:
            lib.vm_config_free(config)

        if trampoline is not None and trampoline.error is not None:
            # The callback raised: report its exception, not the cancellation it caused.
            # Should the library have finished all the same, the motion is dropped.
            (lib.vm_motion_free if free is None else free)(out)
            raise trampoline.error
        if failure is not None:
            raise failure
        if wrap is not None:
            return wrap(out)
        return Motion._wrap(out, self.cyclic)
