"""Energy-minimizing curves on surfaces (thesis sect. 4.2.5, Figs. 4.10–4.13, Remark 4.7).

A :class:`Surface` is a sphere, a closed triangle mesh or an implicit surface ``F(x) = 0``
given by a Python function returning ``F`` and ``∇F``. :func:`curve_on_surface` computes the
polygon on the surface through given points that minimises E1 (geodesics at constant speed),
E2 (tangentially cubic splines, Thm. 4), splines in tension or E3; :func:`smooth_curve_on_surface`
fairs a given polygon on the surface with some of its points held::

    import numpy as np
    import varmotion as vm

    sphere = vm.Surface.sphere(center=(0, 0, 0), radius=1.0)
    curve = vm.curve_on_surface(sphere, [[1, 0, 0], [0, 1, 0], [0, 0, 1]], energy="e2",
                                samples=101)
    curve.points          # (101, 3), every row on the sphere
    curve.report.converged

Input points must lie on the surface within ``ON_SURFACE_TOLERANCE`` (1e-6) times its scale
(sphere: the radius; mesh: the bounding-box diagonal; implicit: the ``scale`` given); they
are snapped onto it.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any, Callable, Dict, Optional, Sequence, Tuple

import numpy as np
import numpy.typing as npt

from . import _lib
from ._arrays import float_array, readonly, triangle_array
from ._errors import VM_ERR_INVALID_ARGUMENT, VarmotionError
from ._handle import OwnedHandle
from ._solve import _count, _Settings, _Trampoline, ProgressCallback

__all__ = [
    "INITIAL_CURVES",
    "ON_SURFACE_TOLERANCE",
    "Surface",
    "SurfaceCurve",
    "SurfaceReport",
    "curve_on_surface",
    "smooth_curve_on_surface",
]

#: Start polygons accepted by :func:`curve_on_surface` and their ``VM_INITIAL_*`` values.
INITIAL_CURVES: Dict[str, int] = {
    "auto": _lib.VM_INITIAL_AUTO,
    "projected": _lib.VM_INITIAL_PROJECTED,
    "geodesic": _lib.VM_INITIAL_GEODESIC,
}
_INITIAL_NAMES = {v: k for k, v in INITIAL_CURVES.items()}
_INITIAL_NAMES[-1] = "none"

#: Input points may lie this far from the surface, relative to its scale
#: (``VM_ON_SURFACE_TOLERANCE``).
ON_SURFACE_TOLERANCE = 1e-6

_SIZE_MAX = 2**64 - 1

#: ``function(point) -> (F, gradient)`` of an implicit surface: ``point`` is a float64 array
#: of shape ``(3,)``; return a float and three floats.
ImplicitFunction = Callable[[np.ndarray], Tuple[float, Sequence[float]]]


class Surface(OwnedHandle):
    """A constraint surface in R³ (``vm_surface``): build one with :meth:`sphere`,
    :meth:`mesh` or :meth:`implicit`. Release it with :meth:`close` or a ``with`` block (or
    leave it to the garbage collector)."""

    _kind = "surface"

    def __init__(self) -> None:
        raise TypeError("use Surface.sphere, Surface.mesh or Surface.implicit")

    @classmethod
    def _wrap(cls, handle: Any, description: str, keep: Any = None) -> "Surface":
        self = cls.__new__(cls)
        # The implicit callback's C function pointer and its Python state must outlive the
        # handle (which may be released after this object, when a call still uses it).
        self._adopt(handle, _lib.LIB.vm_surface_free, keep=keep)
        self._description = description
        self._keep = keep
        return self

    def __repr__(self) -> str:
        state = "closed" if self.closed else self._description
        return f"<varmotion.Surface {state}>"

    @classmethod
    def sphere(cls, center: npt.ArrayLike = (0.0, 0.0, 0.0), radius: float = 1.0) -> "Surface":
        """The sphere ``‖x − center‖ = radius``.

        Raises:
            InvalidArgumentError: non-finite centre, radius not positive and finite.
        """
        c = float_array(np.atleast_2d(np.asarray(center, dtype=np.float64)), (3,), "center")
        out = ctypes.POINTER(_lib.vm_surface)()
        _lib.LIB.vm_surface_new_sphere(_lib.as_double_p(c), float(radius), ctypes.byref(out))
        return cls._wrap(out, f"sphere of radius {float(radius)}")

    @classmethod
    def mesh(cls, vertices: npt.ArrayLike, triangles: npt.ArrayLike) -> "Surface":
        """A closed, consistently oriented triangle mesh. Projection is the closest point on
        the mesh, tangent planes are face planes (so the optimiser's fixed points are exactly
        the critical polygons on the polyhedral surface; a node held on an edge may end the
        iteration on a stall, reported as ``converged = False, stalled = True``).

        Raises:
            InvalidMeshError: open or inconsistently oriented mesh, non-finite vertex, index
                out of range, repeated index, zero-area triangle.
            InvalidArgumentError: arrays of the wrong shape.
        """
        v = float_array(vertices, (3,), "vertices")
        f = triangle_array(triangles, "triangles")
        out = ctypes.POINTER(_lib.vm_surface)()
        _lib.LIB.vm_surface_new_mesh(
            _lib.as_double_p(v), v.shape[0], _lib.as_uint32_p(f), f.shape[0], ctypes.byref(out)
        )
        return cls._wrap(out, f"mesh with {v.shape[0]} vertices and {f.shape[0]} triangles")

    @classmethod
    def implicit(cls, function: ImplicitFunction, scale: float) -> "Surface":
        """The surface ``F(x) = 0`` of ``function(point) -> (F, gradient)`` (gradient not
        vanishing on the surface). ``scale`` > 0 is the surface's size: tolerances are
        relative to it. Projection: Newton steps along the gradient, ending with
        ``|F|/‖∇F‖ ≤ 1e-10 · scale``.

        The function is called from the library during computations on this surface. An
        exception it raises aborts the computation and is re-raised by the call that used the
        surface; a non-finite result is :class:`InvalidArgumentError`.
        """
        if not callable(function):
            raise TypeError("function must be callable")
        state = _ImplicitState(function)
        out = ctypes.POINTER(_lib.vm_surface)()
        _lib.LIB.vm_surface_new_implicit(state.c_function, None, float(scale), ctypes.byref(out))
        return cls._wrap(out, f"implicit surface of scale {float(scale)}", keep=state)

    def project(self, point: npt.ArrayLike) -> np.ndarray:
        """The point of the surface closest to ``point`` (shape ``(3,)``)."""
        p = float_array(np.atleast_2d(np.asarray(point, dtype=np.float64)), (3,), "point")
        out = np.zeros(3, dtype=np.float64)
        with self._borrow() as handle:
            self._call(
                lambda: _lib.LIB.vm_surface_project(
                    handle, _lib.as_double_p(p), _lib.as_double_p(out)
                )
            )
        return out

    def _call(self, run: Callable[[], Any]) -> Any:
        """Runs a library call that may call the implicit function, re-raising its exception."""
        state = self._keep
        if state is not None:
            state.error = None
        try:
            result = run()
        except VarmotionError:
            if state is not None and state.error is not None:
                error, state.error = state.error, None
                raise error from None
            raise
        if state is not None and state.error is not None:
            error, state.error = state.error, None
            raise error
        return result


class _ImplicitState:
    """The ``vm_implicit_fn`` adapter of a Python function. No exception may unwind into the
    library: one raised by the function is stored and the callback returns 1 (the library
    then aborts with ``VM_ERR_CANCELLED``), and :meth:`Surface._call` re-raises it."""

    def __init__(self, function: ImplicitFunction) -> None:
        self.function = function
        self.error: Optional[BaseException] = None
        self.c_function = _lib.vm_implicit_fn(self._call)

    def _call(self, user_data: Any, point: Any, out_value: Any, out_gradient: Any) -> int:
        try:
            if self.error is not None:
                return 1
            p = np.array([point[0], point[1], point[2]], dtype=np.float64)
            value, gradient = self.function(p)
            g = np.asarray(gradient, dtype=np.float64).reshape(3)
            out_value[0] = float(value)
            out_gradient[0] = float(g[0])
            out_gradient[1] = float(g[1])
            out_gradient[2] = float(g[2])
            return 0
        except BaseException as exc:  # noqa: B036 - must not cross into C, re-raised later
            self.error = exc
            return 1


@dataclass(frozen=True)
class SurfaceReport:
    """What a curve computation did (``vm_surface_report``).

    Attributes:
        energy: ``"e1"``, ``"e2"``, ``"tension"`` or ``"e3"``.
        initial_curve: the start used, ``"projected"`` or ``"geodesic"``; ``"none"`` for
            smoothing, which starts from its input.
        iterations: optimiser iterations minimising the energy.
        straightening_iterations: E1 iterations that straightened a geodesic start.
        converged: whether the optimiser met its tolerance or the rounding floor.
        stalled: whether the line search stopped lowering the energy first.
        backtracks: Armijo step halvings.
        energy_initial: discrete energy of the start polygon.
        energy_final: discrete energy of the result.
        energy_unconstrained: energy of the Euclidean (off-surface) minimiser, a lower bound.
        residual: final relative tangential residual.
        residual_floor: its estimated rounding floor (0 when not estimated).
        seconds: wall-clock seconds of the call.
    """

    energy: str
    initial_curve: str
    iterations: int
    straightening_iterations: int
    converged: bool
    stalled: bool
    backtracks: int
    energy_initial: float
    energy_final: float
    energy_unconstrained: float
    residual: float
    residual_floor: float
    seconds: float


_ENERGY_NAMES = {
    _lib.VM_ENERGY_E1: "e1",
    _lib.VM_ENERGY_E2: "e2",
    _lib.VM_ENERGY_TENSION: "tension",
    _lib.VM_ENERGY_E3: "e3",
}


@dataclass(frozen=True)
class SurfaceCurve:
    """A polygon on a surface.

    Attributes:
        points: ``(n, 3)`` nodes (read-only), every one on the surface.
        params: ``(n,)`` their parameters; closed curves exclude the period's end.
        param_range: ``(start, end)``: the first parameter and the last (closed curves: the
            period's end, where the curve is back at node 0).
        key_indices: node index of every input point (:func:`curve_on_surface`) or fixed point
            (:func:`smooth_curve_on_surface`).
        report: what the computation did.
    """

    points: np.ndarray
    params: np.ndarray
    param_range: Tuple[float, float]
    key_indices: np.ndarray
    report: SurfaceReport


def _read_curve(handle: Any) -> SurfaceCurve:
    lib = _lib.LIB
    count = ctypes.c_size_t()
    lib.vm_curve_point_count(handle, ctypes.byref(count))
    n = int(count.value)
    points = np.zeros((n, 3), dtype=np.float64)
    lib.vm_curve_points(handle, _lib.as_double_p(points), 3 * n)
    params = np.zeros(n, dtype=np.float64)
    lib.vm_curve_params(handle, _lib.as_double_p(params), n)
    start, end = ctypes.c_double(), ctypes.c_double()
    lib.vm_curve_param_range(handle, ctypes.byref(start), ctypes.byref(end))
    lib.vm_curve_key_count(handle, ctypes.byref(count))
    k = int(count.value)
    keys = np.zeros(k, dtype=np.uintp)
    lib.vm_curve_key_indices(
        handle, keys.ctypes.data_as(ctypes.POINTER(ctypes.c_size_t)), k
    )
    r = _lib.vm_surface_report()
    r.struct_size = ctypes.sizeof(r)
    lib.vm_curve_report(handle, ctypes.byref(r))
    _lib.check_written(r, "vm_surface_report")
    report = SurfaceReport(
        energy=_ENERGY_NAMES.get(int(r.energy), f"unknown({int(r.energy)})"),
        initial_curve=_INITIAL_NAMES.get(int(r.initial_curve), f"unknown({int(r.initial_curve)})"),
        iterations=int(r.iterations),
        straightening_iterations=int(r.straightening_iterations),
        converged=bool(r.converged),
        stalled=bool(r.stalled),
        backtracks=int(r.backtracks),
        energy_initial=float(r.energy_initial),
        energy_final=float(r.energy_final),
        energy_unconstrained=float(r.energy_unconstrained),
        residual=float(r.residual),
        residual_floor=float(r.residual_floor),
        seconds=float(r.seconds),
    )
    return SurfaceCurve(
        points=readonly(points),
        params=readonly(params),
        param_range=(float(start.value), float(end.value)),
        key_indices=readonly(keys.astype(np.int64)),
        report=report,
    )


def _run(
    surface: Surface,
    settings: _Settings,
    sample_count: int,
    call: Callable[[Any, Any], None],
) -> SurfaceCurve:
    lib = _lib.LIB
    trampoline = _Trampoline(settings.progress) if settings.progress is not None else None
    config = ctypes.POINTER(_lib.vm_config)()
    lib.vm_config_new(ctypes.byref(config))
    out = ctypes.POINTER(_lib.vm_curve)()
    failure: Optional[BaseException] = None
    try:
        lib.vm_config_set_energy(config, settings.energy_id, settings.weight)
        lib.vm_config_set_cyclic(config, 1 if settings.cyclic else 0)
        lib.vm_config_set_iterations(config, settings.iterations, settings.tolerance)
        lib.vm_config_set_step_rule(config, settings.step_id)
        lib.vm_config_set_sample_count(config, sample_count)
        if trampoline is not None:
            lib.vm_config_set_progress(config, trampoline.c_function, None)
        try:
            surface._call(lambda: call(config, out))
        except BaseException as exc:  # noqa: B036 - re-raised below, after cleanup
            failure = exc
    finally:
        lib.vm_config_free(config)
    if trampoline is not None and trampoline.error is not None:
        lib.vm_curve_free(out)
        raise trampoline.error
    if failure is not None:
        raise failure
    try:
        return _read_curve(out)
    finally:
        lib.vm_curve_free(out)


def _points(points: npt.ArrayLike) -> np.ndarray:
    return float_array(points, (3,), "points")


def _params(params: Optional[npt.ArrayLike], count: int, cyclic: bool) -> Optional[np.ndarray]:
    if params is None:
        return None
    values = float_array(params, (), "params")
    expected = count + 1 if cyclic else count
    if values.shape[0] != expected:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"params has {values.shape[0]} entries but {count} points were given (expected "
            f"{expected}: {'one per point plus the period end' if cyclic else 'one per point'})",
        )
    return values


def curve_on_surface(
    surface: Surface,
    points: npt.ArrayLike,
    params: Optional[npt.ArrayLike] = None,
    *,
    energy: str = "e2",
    tension_weight: float = 0.0,
    cyclic: bool = False,
    samples: Optional[int] = None,
    initial: str = "auto",
    max_iterations: Optional[int] = None,
    tolerance: Optional[float] = None,
    step_rule: str = "footpoint_cone",
    progress: Optional[ProgressCallback] = None,
) -> SurfaceCurve:
    """The energy-minimizing polygon on ``surface`` through ``points`` (``vm_surface_curve``).

    Args:
        surface: the surface.
        points: ``(k, 3)`` points on the surface (within :data:`ON_SURFACE_TOLERANCE` of its
            scale; snapped), ``k ≥ 2`` (open ``"e3"``: 3).
        params: ``None`` for chord lengths, or strictly increasing parameters: ``k`` for open
            curves, ``k + 1`` for closed ones (the last: back at point 0).
        energy: ``"e1"``, ``"e2"``, ``"tension"`` (with ``tension_weight`` w ≥ 0) or ``"e3"``.
        cyclic: closed curve.
        samples: number of polygon nodes (points included; closed: without the closing one);
            ``None`` for 50 per point interval (+1 open).
        initial: ``"auto"``, ``"projected"`` or ``"geodesic"`` (sphere and mesh only).
        max_iterations, tolerance, step_rule: optimiser settings (``"footpoint_cone"`` or
            ``"armijo"``).
        progress: optional callable, called once per optimiser iterate with a
            :class:`~varmotion.Progress`; a truthy result cancels.

    Raises:
        InvalidArgumentError: too few points, non-finite or off-surface point, bad params,
            too few samples, unknown option.
        UnsupportedError: ``"smoothing"`` energy; a geodesic start on an implicit surface.
        InfeasibleError: the start polygon cannot be projected or its projection jumps.
        CancelledError: cancelled by ``progress``.
    """
    settings = _Settings(
        energy, tension_weight, 1.0, cyclic, max_iterations, tolerance, step_rule, progress
    )
    p = _points(points)
    t = _params(params, p.shape[0], settings.cyclic)
    if initial not in INITIAL_CURVES:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"unknown initial {initial!r}; valid choices: {', '.join(map(repr, INITIAL_CURVES))}",
        )
    initial_id = INITIAL_CURVES[initial]
    sample_count = 0 if samples is None else _count(samples, "samples", _SIZE_MAX)

    # The surface stays in use until the call returns (a close() from a callback waits).
    with surface._borrow() as handle:

        def call(config: Any, out: Any) -> None:
            _lib.LIB.vm_surface_curve(
                handle,
                _lib.as_double_p(p),
                p.shape[0],
                _lib.optional_double_p(t),
                initial_id,
                config,
                ctypes.byref(out),
            )

        return _run(surface, settings, sample_count, call)


def smooth_curve_on_surface(
    surface: Surface,
    points: npt.ArrayLike,
    fixed: npt.ArrayLike,
    params: Optional[npt.ArrayLike] = None,
    *,
    energy: str = "e2",
    tension_weight: float = 0.0,
    cyclic: bool = False,
    max_iterations: Optional[int] = None,
    tolerance: Optional[float] = None,
    step_rule: str = "footpoint_cone",
    progress: Optional[ProgressCallback] = None,
) -> SurfaceCurve:
    """Smooths a polygon on ``surface`` (Remark 4.7, ``vm_surface_smooth_curve``): the points
    where ``fixed`` is true stay, the others move to lower the energy for ``max_iterations``
    iterations (or until ``tolerance``).

    Args:
        points: ``(n, 3)`` polygon on the surface, ``n ≥ 3`` (4 for ``"e3"``).
        fixed: ``(n,)`` booleans; open curves need 2 fixed points with ``"e2"`` (3 with
            ``"e3"``, 1 with ``"e1"``), closed ones 1.
        params: ``None`` for chord lengths, or ``n`` (open) / ``n + 1`` (closed) increasing
            parameters.
        Other arguments as for :func:`curve_on_surface`.
    """
    settings = _Settings(
        energy, tension_weight, 1.0, cyclic, max_iterations, tolerance, step_rule, progress
    )
    p = _points(points)
    t = _params(params, p.shape[0], settings.cyclic)
    mask = np.ascontiguousarray(np.asarray(fixed, dtype=bool).reshape(-1), dtype=np.uint8)
    if mask.shape[0] != p.shape[0]:
        raise _lib.make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"fixed has {mask.shape[0]} entries but {p.shape[0]} points were given",
        )
    with surface._borrow() as handle:

        def call(config: Any, out: Any) -> None:
            _lib.LIB.vm_surface_smooth_curve(
                handle,
                _lib.as_double_p(p),
                p.shape[0],
                _lib.optional_double_p(t),
                _lib.as_uint8_p(mask),
                mask.shape[0],
                config,
                ctypes.byref(out),
            )

        return _run(surface, settings, 0, call)
