"""Loading ``libvarmotion`` and declaring its C API (``include/varmotion.h``) for ctypes.

The library is searched in this order (the first that exists and loads wins):

1. the path in the environment variable ``VARMOTION_LIBRARY`` (when set, nothing else is
   tried: a bad path is an error, not a silent fallback);
2. the copy bundled into the package, ``varmotion/_native/libvarmotion.so`` (``.dylib``,
   ``.dll``): ``pip install ./bindings/python`` builds the library with cargo and puts it
   there (see ``bindings/python/setup.py``);
3. the Cargo build tree: from this package's directory upwards, every ancestor's
   ``target/release/`` and then ``target/debug/`` (and ``$CARGO_TARGET_DIR/release`` and
   ``/debug`` when that variable is set), so that the package works straight from the source
   tree (``PYTHONPATH=bindings/python``), from an editable install or from a virtualenv
   inside it;
4. the system: ``ctypes.util.find_library("varmotion")`` and then the bare file name
   (``libvarmotion.so``, ``libvarmotion.dylib`` or ``varmotion.dll``) through the dynamic
   loader's own search path.

After loading, ``vm_abi_version()`` must equal :data:`ABI_VERSION`, the ABI this binding was
written for; otherwise the import fails with an :class:`ImportError` that says so.

Every function of the header is declared here with its exact argument and result types; the
ones returning ``vm_status`` get an ``errcheck`` that raises the matching
:class:`~varmotion.VarmotionError` subclass with ``vm_last_error_message()`` read right after
the failing call, on the same thread.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
from ctypes import (
    CFUNCTYPE,
    POINTER,
    Structure,
    c_char_p,
    c_double,
    c_int32,
    c_size_t,
    c_uint8,
    c_uint32,
    c_uint64,
    c_void_p,
)
from pathlib import Path
from typing import Any, Iterator, List, Optional, Sequence, Tuple, Type

from ._errors import STATUS_NAMES, VM_ERR_UNSUPPORTED, VarmotionError, error_for_status

#: The ABI version (``VM_ABI_VERSION``) this binding was written for.
ABI_VERSION = 1

#: Environment variable holding an explicit path to the shared library.
LIBRARY_ENV_VAR = "VARMOTION_LIBRARY"

# Enum constants of the header (int32_t on the C side).
VM_ENERGY_E1 = 1
VM_ENERGY_E2 = 2
VM_ENERGY_TENSION = 3
VM_ENERGY_E3 = 4
VM_ENERGY_SMOOTHING = 5

VM_START_SCHEME = 0
VM_START_GEODESIC = 1
VM_START_ENCLOSING_BALL = 2
VM_START_SAMPLING = 3

VM_METHOD_AUTO = 0
VM_METHOD_CMD = 1
VM_METHOD_VMD = 2
VM_METHOD_ENCLOSING_BALL = 3
VM_METHOD_FULL_SHAPE = 4

VM_SCHEME_CUBIC = 0
VM_SCHEME_BSPLINE = 1
VM_SCHEME_TENSION = 2
VM_SCHEME_NU_SPLINE = 3
VM_SCHEME_SUBDIVISION = 4

VM_KNOTS_UNIFORM = 0
VM_KNOTS_CHORD_LENGTH = 1

VM_DEFAULT_BSPLINE_DEGREE = 3
VM_DEFAULT_SUBDIVISION_ROUNDS = 5

VM_STEP_FOOTPOINT_CONE = 0
VM_STEP_ARMIJO = 1

#: ``obstacle`` of a distance result that names no obstacle (``UINT32_MAX``).
VM_NO_OBSTACLE = 0xFFFFFFFF

#: ``vm_motion_write_gltf`` flag: ghost copies of the body at the key poses.
VM_GLTF_GHOST_KEYS = 1


# --------------------------------------------------------------------------------------------
# Types
# --------------------------------------------------------------------------------------------

vm_status = c_int32


class vm_body(Structure):
    """Opaque ``vm_body`` (only ever used through a pointer)."""


class vm_scene(Structure):
    """Opaque ``vm_scene`` (only ever used through a pointer)."""


class vm_config(Structure):
    """Opaque ``vm_config`` (only ever used through a pointer)."""


class vm_motion(Structure):
    """Opaque ``vm_motion`` (only ever used through a pointer)."""


class vm_path(Structure):
    """Opaque ``vm_path`` (only ever used through a pointer)."""


class vm_pose(Structure):
    """``vm_pose``: ``x_world = R(rotation) x_body + translation``; rotation (w, x, y, z)."""

    _fields_ = [
        ("rotation", c_double * 4),
        ("translation", c_double * 3),
    ]


class vm_mass_properties(Structure):
    """``vm_mass_properties`` (a growing struct starting with ``struct_size``)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("reserved", c_uint32),
        ("mass", c_double),
        ("barycenter", c_double * 3),
        ("second_moments", c_double * 3),
        ("principal_inertia", c_double * 3),
        ("principal_frame", c_double * 4),
        ("bounding_radius", c_double),
        ("metric_weights", c_double * 3),
    ]


class vm_progress(Structure):
    """``vm_progress``: filled by the library for the progress callback (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("iteration", c_uint32),
        ("max_iterations", c_uint32),
        ("reserved", c_uint32),
        ("energy", c_double),
        ("residual", c_double),
        ("blend_radius", c_double),
    ]

    #: The last field every ABI-1 library writes (``blend_radius`` came later).
    BASELINE_LAST_FIELD = "residual"


class vm_report(Structure):
    """``vm_report``: what a solve did (a growing struct starting with ``struct_size``)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("method", c_int32),
        ("energy", c_int32),
        ("curve_scheme", c_int32),
        ("iterations", c_uint32),
        ("converged", c_int32),
        ("energy_initial", c_double),
        ("energy_final", c_double),
        ("energy_affine", c_double),
        ("residual", c_double),
        ("min_clearance", c_double),
        ("certified", c_int32),
        ("medial_axis_fallbacks", c_uint32),
        ("seconds", c_double),
        ("backtracks", c_uint32),
        ("keys_interpolated", c_int32),
        ("residual_floor", c_double),
        ("medial_axis_refinements", c_uint32),
        ("reserved", c_uint32),
        ("energy_unconstrained", c_double),
        ("certified_clearance", c_double),
        ("distance_seconds", c_double),
        ("blend_radius", c_double),
        ("enclosing_radius", c_double),
        ("geodesic_intervals", c_uint32),
        ("reserved2", c_uint32),
        ("start", c_int32),
        ("planner_samples", c_uint32),
        ("optimised_nodes", c_uint32),
        ("reserved3", c_uint32),
    ]

    #: The last field every ABI-1 library writes; later fields may be missing from older
    #: libraries (they are appended) and are read only when ``struct_size`` covers them.
    BASELINE_LAST_FIELD = "keys_interpolated"


class vm_plan_report(Structure):
    """``vm_plan_report``: what ``vm_plan_path`` did (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("energy", c_int32),
        ("iterations", c_uint32),
        ("rounds", c_uint32),
        ("converged", c_int32),
        ("certified", c_int32),
        ("geodesic_intervals", c_uint32),
        ("reserved", c_uint32),
        ("energy_unconstrained", c_double),
        ("energy_final", c_double),
        ("min_distance", c_double),
        ("certified_clearance", c_double),
        ("blend_radius", c_double),
        ("padding", c_double),
        ("seconds", c_double),
        ("distance_seconds", c_double),
    ]


class vm_distance_result(Structure):
    """``vm_distance_result``: a body–scene distance (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("obstacle", c_uint32),
        ("signed_distance", c_double),
        ("point_on_body", c_double * 3),
        ("point_on_obstacle", c_double * 3),
        ("normal", c_double * 3),
        ("exact", c_int32),
        ("reserved", c_uint32),
    ]


class vm_point_distance(Structure):
    """``vm_point_distance``: a point–scene distance (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("obstacle", c_uint32),
        ("signed_distance", c_double),
        ("closest_point", c_double * 3),
        ("gradient", c_double * 3),
        ("exact", c_int32),
        ("reserved", c_uint32),
    ]


class vm_scene_file(Structure):
    """Opaque ``vm_scene_file`` (only ever used through a pointer; Python reads scene files
    with its own reader, :func:`varmotion.load_scene`)."""


class vm_solve_settings(Structure):
    """``vm_solve_settings``: the solve settings of a scene file (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("method", c_int32),
        ("energy", c_int32),
        ("cyclic", c_int32),
        ("tension_weight", c_double),
        ("clearance", c_double),
        ("sample_count", c_uint64),
        ("obstacle_count", c_uint32),
        ("has_times", c_int32),
    ]


class vm_surface(Structure):
    """Opaque ``vm_surface`` (only ever used through a pointer)."""


class vm_curve(Structure):
    """Opaque ``vm_curve`` (only ever used through a pointer)."""


class vm_surface_report(Structure):
    """``vm_surface_report``: what a curve computation on a surface did (a growing struct)."""

    _fields_ = [
        ("struct_size", c_uint32),
        ("energy", c_int32),
        ("initial_curve", c_int32),
        ("iterations", c_uint32),
        ("straightening_iterations", c_uint32),
        ("converged", c_int32),
        ("stalled", c_int32),
        ("backtracks", c_uint32),
        ("energy_initial", c_double),
        ("energy_final", c_double),
        ("energy_unconstrained", c_double),
        ("residual", c_double),
        ("residual_floor", c_double),
        ("seconds", c_double),
    ]


VM_INITIAL_AUTO = 0
VM_INITIAL_PROJECTED = 1
VM_INITIAL_GEODESIC = 2

#: ``int32_t (*vm_implicit_fn)(void *user_data, const double *point, double *out_value,
#: double *out_gradient)``
vm_implicit_fn = CFUNCTYPE(
    c_int32, c_void_p, POINTER(c_double), POINTER(c_double), POINTER(c_double)
)

#: ``int32_t (*vm_progress_fn)(void *user_data, const vm_progress *progress)``
vm_progress_fn = CFUNCTYPE(c_int32, c_void_p, POINTER(vm_progress))

# The layouts the header implies on every platform varmotion supports (LP64 and LLP64 alike:
# only fixed-width integers and doubles). A mismatch means a broken ctypes, not a bad library.
assert ctypes.sizeof(vm_pose) == 56
assert ctypes.sizeof(vm_mass_properties) == 152
assert ctypes.sizeof(vm_progress) == 40
assert ctypes.sizeof(vm_report) == 168
assert ctypes.sizeof(vm_plan_report) == 96
assert ctypes.sizeof(vm_distance_result) == 96
assert ctypes.sizeof(vm_point_distance) == 72
assert ctypes.sizeof(vm_surface_report) == 80


def field_end(struct: Type[Structure], name: str) -> int:
    """End offset (bytes) of the field ``name`` of ``struct``."""
    descriptor = getattr(struct, name)
    return int(descriptor.offset + descriptor.size)


def baseline_end(struct: Type[Structure]) -> int:
    """End offset of the fields every library of this ABI writes: up to the struct's
    ``BASELINE_LAST_FIELD`` when it has one, else all its fields."""
    name = getattr(struct, "BASELINE_LAST_FIELD", struct._fields_[-1][0])
    return field_end(struct, name)


def field_written(struct: Structure, name: str) -> bool:
    """Whether the library wrote the field ``name`` (its ``struct_size`` covers the field)."""
    return int(struct.struct_size) >= field_end(type(struct), name)


def check_written(struct: Structure, what: str) -> None:
    """Raises when the library filled fewer bytes of a growing struct than every library of
    this ABI writes (see :func:`baseline_end`): such a library is broken or older than
    the ABI this binding was written for.
    """
    needed = baseline_end(type(struct))
    written = int(struct.struct_size)
    if written < needed:
        raise error_for_status(
            VM_ERR_UNSUPPORTED,
            f"the library filled only {written} of the {needed} bytes of {what} that every "
            f"library of ABI version {ABI_VERSION} writes",
        )


# --------------------------------------------------------------------------------------------
# Loading
# --------------------------------------------------------------------------------------------


def library_file_names() -> Tuple[str, ...]:
    """File names of the shared library on this platform, most likely first."""
    if sys.platform == "darwin":
        return ("libvarmotion.dylib",)
    if sys.platform in ("win32", "cygwin"):
        return ("varmotion.dll", "libvarmotion.dll")
    return ("libvarmotion.so",)


#: Directory of the package holding the bundled library (filled by ``setup.py``'s build step).
NATIVE_DIR = "_native"


def _bundled_candidates(package_dir: Path) -> Iterator[Path]:
    for name in library_file_names():
        yield package_dir / NATIVE_DIR / name


def _build_tree_candidates(start: Path) -> Iterator[Path]:
    names = library_file_names()
    for directory in (start, *start.parents):
        for profile in ("release", "debug"):
            for name in names:
                yield directory / "target" / profile / name
    target_dir = os.environ.get("CARGO_TARGET_DIR")
    if target_dir:
        for profile in ("release", "debug"):
            for name in names:
                yield Path(target_dir) / profile / name


def find_and_load() -> Tuple[ctypes.CDLL, str]:
    """Finds and loads the shared library (see the module docstring for the order).

    Returns the loaded library and the path (or name) it was loaded from. Raises
    :class:`ImportError` listing every candidate tried when none loads.
    """
    explicit = os.environ.get(LIBRARY_ENV_VAR)
    if explicit:
        try:
            return ctypes.CDLL(explicit), explicit
        except OSError as exc:
            raise ImportError(
                f"varmotion: {LIBRARY_ENV_VAR}={explicit!r} could not be loaded: {exc}. "
                f"Unset {LIBRARY_ENV_VAR} to search the build tree and the system instead."
            ) from exc

    tried: List[str] = []
    package_dir = Path(__file__).resolve().parent
    for candidate in (*_bundled_candidates(package_dir), *_build_tree_candidates(package_dir)):
        if not candidate.is_file():
            tried.append(f"{candidate} (not found)")
            continue
        try:
            return ctypes.CDLL(str(candidate)), str(candidate)
        except OSError as exc:
            tried.append(f"{candidate} ({exc})")

    system_names: List[str] = []
    found = ctypes.util.find_library("varmotion")
    if found:
        system_names.append(found)
    else:
        tried.append('ctypes.util.find_library("varmotion") (not found)')
    system_names.extend(n for n in library_file_names() if n not in system_names)
    for name in system_names:
        try:
            return ctypes.CDLL(name), name
        except OSError as exc:
            tried.append(f"{name} via the system loader ({exc})")

    listing = "\n  ".join(tried)
    raise ImportError(
        "varmotion: could not find the shared library libvarmotion. Install the package "
        "with `pip install ./bindings/python` from the varmotion repository (it bundles the "
        "library), build it with `cargo build --release` there, install it where the dynamic "
        f"loader finds it, or set {LIBRARY_ENV_VAR} to its path. Tried:\n  {listing}"
    )


def _make_status_errcheck(lib: ctypes.CDLL) -> Any:
    """The ctypes ``errcheck`` for ``vm_status`` functions: raise on a non-zero status.

    It runs right after the foreign call on the calling thread, so the thread-local
    ``vm_last_error_message()`` still belongs to the failed call.
    """

    def errcheck(result: int, func: Any, arguments: Tuple[Any, ...]) -> int:
        if result != 0:
            raw = lib.vm_last_error_message()
            message = raw.decode("utf-8", "replace") if raw else ""
            name_raw = lib.vm_status_name(result)
            status_name = name_raw.decode("ascii", "replace") if name_raw else None
            raise error_for_status(int(result), message, status_name)
        return result

    return errcheck


def _declare(
    lib: ctypes.CDLL,
    name: str,
    restype: Any,
    argtypes: Sequence[Any],
    errcheck: Optional[Any] = None,
) -> None:
    func = getattr(lib, name)
    func.restype = restype
    func.argtypes = list(argtypes)
    if errcheck is not None:
        func.errcheck = errcheck


def _declare_all(lib: ctypes.CDLL) -> None:
    """Declares every function of ``include/varmotion.h``."""
    body_p = POINTER(vm_body)
    scene_p = POINTER(vm_scene)
    config_p = POINTER(vm_config)
    motion_p = POINTER(vm_motion)
    path_p = POINTER(vm_path)
    d_p = POINTER(c_double)
    u32_p = POINTER(c_uint32)
    size_p = POINTER(c_size_t)
    status = _make_status_errcheck(lib)

    # Versions, errors.
    _declare(lib, "vm_abi_version", c_uint32, [])
    _declare(lib, "vm_version", c_char_p, [])
    _declare(lib, "vm_last_error_message", c_char_p, [])
    _declare(lib, "vm_status_name", c_char_p, [vm_status])

    # Bodies.
    _declare(
        lib,
        "vm_body_from_mesh",
        vm_status,
        [d_p, c_size_t, u32_p, c_size_t, POINTER(body_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_body_from_points",
        vm_status,
        [d_p, c_size_t, d_p, POINTER(body_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_body_mass_properties",
        vm_status,
        [body_p, POINTER(vm_mass_properties)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_body_project",
        vm_status,
        [body_p, d_p, POINTER(vm_pose), d_p],
        errcheck=status,
    )
    _declare(lib, "vm_body_free", None, [body_p])
    _declare(lib, "vm_body_from_file", vm_status, [c_char_p, POINTER(body_p)], errcheck=status)

    # Configurations.
    _declare(lib, "vm_config_new", vm_status, [POINTER(config_p)], errcheck=status)
    _declare(lib, "vm_config_free", None, [config_p])
    _declare(lib, "vm_config_set_energy", vm_status, [config_p, c_int32, c_double], errcheck=status)
    _declare(lib, "vm_config_set_cyclic", vm_status, [config_p, c_int32], errcheck=status)
    _declare(lib, "vm_config_set_method", vm_status, [config_p, c_int32], errcheck=status)
    _declare(lib, "vm_config_set_curve_scheme", vm_status, [config_p, c_int32], errcheck=status)
    _declare(lib, "vm_config_set_sample_count", vm_status, [config_p, c_size_t], errcheck=status)
    _declare(lib, "vm_config_set_clearance", vm_status, [config_p, c_double], errcheck=status)
    _declare(
        lib, "vm_config_set_iterations", vm_status, [config_p, c_uint32, c_double], errcheck=status
    )
    _declare(lib, "vm_config_set_step_rule", vm_status, [config_p, c_int32], errcheck=status)
    _declare(
        lib, "vm_config_set_bspline", vm_status, [config_p, c_int32, c_int32], errcheck=status
    )
    _declare(lib, "vm_config_set_spline_tension", vm_status, [config_p, c_double], errcheck=status)
    _declare(lib, "vm_config_set_nu", vm_status, [config_p, d_p, c_size_t], errcheck=status)
    _declare(
        lib, "vm_config_set_subdivision_rounds", vm_status, [config_p, c_uint32], errcheck=status
    )
    _declare(
        lib,
        "vm_config_set_progress",
        vm_status,
        [config_p, vm_progress_fn, c_void_p],
        errcheck=status,
    )

    # Solving and motions.
    _declare(
        lib,
        "vm_solve",
        vm_status,
        [body_p, scene_p, POINTER(vm_pose), d_p, c_size_t, config_p, POINTER(motion_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_smooth_motion",
        vm_status,
        [
            body_p,
            POINTER(vm_pose),
            d_p,
            c_size_t,
            POINTER(c_uint8),
            c_size_t,
            config_p,
            POINTER(motion_p),
        ],
        errcheck=status,
    )
    _declare(lib, "vm_motion_pose_count", vm_status, [motion_p, size_p], errcheck=status)
    _declare(
        lib, "vm_motion_poses", vm_status, [motion_p, POINTER(vm_pose), c_size_t], errcheck=status
    )
    _declare(lib, "vm_motion_times", vm_status, [motion_p, d_p, c_size_t], errcheck=status)
    _declare(lib, "vm_motion_key_count", vm_status, [motion_p, size_p], errcheck=status)
    _declare(lib, "vm_motion_key_indices", vm_status, [motion_p, size_p, c_size_t], errcheck=status)
    _declare(lib, "vm_motion_time_range", vm_status, [motion_p, d_p, d_p], errcheck=status)
    _declare(
        lib, "vm_motion_sample", vm_status, [motion_p, c_double, POINTER(vm_pose)], errcheck=status
    )
    _declare(lib, "vm_motion_report", vm_status, [motion_p, POINTER(vm_report)], errcheck=status)
    _declare(lib, "vm_motion_free", None, [motion_p])
    _declare(
        lib, "vm_motion_write_gltf", vm_status, [motion_p, scene_p, c_char_p, c_uint32],
        errcheck=status,
    )

    # Point paths among obstacles.
    _declare(
        lib,
        "vm_plan_path",
        vm_status,
        [scene_p, d_p, c_size_t, d_p, config_p, POINTER(path_p)],
        errcheck=status,
    )
    _declare(lib, "vm_path_point_count", vm_status, [path_p, size_p], errcheck=status)
    _declare(lib, "vm_path_points", vm_status, [path_p, d_p, c_size_t], errcheck=status)
    _declare(lib, "vm_path_times", vm_status, [path_p, d_p, c_size_t], errcheck=status)
    _declare(
        lib, "vm_path_key_indices", vm_status, [path_p, size_p, c_size_t], errcheck=status
    )
    _declare(lib, "vm_path_time_range", vm_status, [path_p, d_p, d_p], errcheck=status)
    _declare(lib, "vm_path_sample", vm_status, [path_p, c_double, d_p], errcheck=status)
    _declare(
        lib, "vm_path_report", vm_status, [path_p, POINTER(vm_plan_report)], errcheck=status
    )
    _declare(lib, "vm_path_free", None, [path_p])

    # Scenes.
    _declare(lib, "vm_scene_new", vm_status, [POINTER(scene_p)], errcheck=status)
    _declare(
        lib,
        "vm_scene_add_obstacle",
        vm_status,
        [scene_p, d_p, c_size_t, u32_p, c_size_t, u32_p],
        errcheck=status,
    )
    _declare(lib, "vm_scene_obstacle_count", vm_status, [scene_p, size_p], errcheck=status)
    _declare(
        lib,
        "vm_scene_distance",
        vm_status,
        [scene_p, body_p, POINTER(vm_pose), d_p],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_scene_distance_ex",
        vm_status,
        [scene_p, body_p, POINTER(vm_pose), c_double, POINTER(vm_distance_result)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_scene_point_distance",
        vm_status,
        [scene_p, d_p, c_double, POINTER(vm_point_distance)],
        errcheck=status,
    )
    _declare(lib, "vm_scene_free", None, [scene_p])
    _declare(
        lib, "vm_scene_add_obstacle_file", vm_status, [scene_p, c_char_p, u32_p], errcheck=status
    )

    # Scene files (declared for completeness: the package reads them in Python).
    file_p = POINTER(vm_scene_file)
    _declare(lib, "vm_scene_file_load", vm_status, [c_char_p, POINTER(file_p)], errcheck=status)
    _declare(
        lib,
        "vm_scene_file_load_ex",
        vm_status,
        [c_char_p, c_uint32, POINTER(file_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_scene_file_parse_ex",
        vm_status,
        [c_char_p, c_char_p, c_uint32, POINTER(file_p)],
        errcheck=status,
    )
    _declare(
        lib, "vm_scene_file_parse", vm_status, [c_char_p, c_char_p, POINTER(file_p)],
        errcheck=status,
    )
    _declare(lib, "vm_scene_file_free", None, [file_p])
    _declare(
        lib, "vm_scene_file_settings", vm_status, [file_p, POINTER(vm_solve_settings)],
        errcheck=status,
    )
    _declare(lib, "vm_scene_file_key_count", vm_status, [file_p, size_p], errcheck=status)
    _declare(
        lib, "vm_scene_file_keys", vm_status, [file_p, POINTER(vm_pose), c_size_t],
        errcheck=status,
    )
    _declare(lib, "vm_scene_file_time_count", vm_status, [file_p, size_p], errcheck=status)
    _declare(lib, "vm_scene_file_key_times", vm_status, [file_p, d_p, c_size_t], errcheck=status)
    _declare(lib, "vm_scene_file_body", vm_status, [file_p, POINTER(body_p)], errcheck=status)
    _declare(lib, "vm_scene_file_scene", vm_status, [file_p, POINTER(scene_p)], errcheck=status)
    _declare(
        lib, "vm_scene_file_config", vm_status, [file_p, POINTER(config_p)], errcheck=status
    )
    _declare(
        lib, "vm_scene_file_solve", vm_status, [file_p, config_p, POINTER(motion_p)],
        errcheck=status,
    )

    # Curves on surfaces.
    surface_p = POINTER(vm_surface)
    curve_p = POINTER(vm_curve)
    _declare(
        lib, "vm_surface_new_sphere", vm_status, [d_p, c_double, POINTER(surface_p)], errcheck=status
    )
    _declare(
        lib,
        "vm_surface_new_mesh",
        vm_status,
        [d_p, c_size_t, u32_p, c_size_t, POINTER(surface_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_surface_new_implicit",
        vm_status,
        [vm_implicit_fn, c_void_p, c_double, POINTER(surface_p)],
        errcheck=status,
    )
    _declare(lib, "vm_surface_project", vm_status, [surface_p, d_p, d_p], errcheck=status)
    _declare(lib, "vm_surface_free", None, [surface_p])
    _declare(
        lib,
        "vm_surface_curve",
        vm_status,
        [surface_p, d_p, c_size_t, d_p, c_int32, config_p, POINTER(curve_p)],
        errcheck=status,
    )
    _declare(
        lib,
        "vm_surface_smooth_curve",
        vm_status,
        [surface_p, d_p, c_size_t, d_p, POINTER(c_uint8), c_size_t, config_p, POINTER(curve_p)],
        errcheck=status,
    )
    _declare(lib, "vm_curve_point_count", vm_status, [curve_p, size_p], errcheck=status)
    _declare(lib, "vm_curve_points", vm_status, [curve_p, d_p, c_size_t], errcheck=status)
    _declare(lib, "vm_curve_params", vm_status, [curve_p, d_p, c_size_t], errcheck=status)
    _declare(lib, "vm_curve_param_range", vm_status, [curve_p, d_p, d_p], errcheck=status)
    _declare(lib, "vm_curve_key_count", vm_status, [curve_p, size_p], errcheck=status)
    _declare(lib, "vm_curve_key_indices", vm_status, [curve_p, size_p, c_size_t], errcheck=status)
    _declare(
        lib, "vm_curve_report", vm_status, [curve_p, POINTER(vm_surface_report)], errcheck=status
    )
    _declare(lib, "vm_curve_free", None, [curve_p])


def _open() -> Tuple[ctypes.CDLL, str]:
    lib, path = find_and_load()
    try:
        _declare(lib, "vm_abi_version", c_uint32, [])
    except AttributeError as exc:
        raise ImportError(
            f"varmotion: {path} has no vm_abi_version(); it is not libvarmotion"
        ) from exc
    abi = int(lib.vm_abi_version())
    if abi != ABI_VERSION:
        raise ImportError(
            f"varmotion: {path} implements C ABI version {abi}, but this Python binding was "
            f"written for ABI version {ABI_VERSION}; use the binding shipped with that library "
            f"(or point {LIBRARY_ENV_VAR} at a matching libvarmotion)"
        )
    try:
        _declare_all(lib)
    except AttributeError as exc:
        raise ImportError(
            f"varmotion: {path} lacks a function of the C API this binding needs ({exc}); "
            f"it is not a compatible libvarmotion"
        ) from exc
    return lib, path


LIB: ctypes.CDLL
LIBRARY_PATH: str
LIB, LIBRARY_PATH = _open()


def status_name(status: int) -> str:
    """The library's name for a status value (``vm_status_name``)."""
    raw = LIB.vm_status_name(int(status))
    return raw.decode("ascii", "replace") if raw else STATUS_NAMES.get(status, "VM_ERR_UNKNOWN")


def make_error(status: int, message: str) -> VarmotionError:
    """An exception for an argument the binding rejects itself, named like the library would."""
    return error_for_status(status, message, status_name(status))


def as_double_p(array: Any) -> "ctypes._Pointer[c_double]":
    """A ``double *`` into a C-contiguous float64 numpy array (which must outlive the call)."""
    pointer: "ctypes._Pointer[c_double]" = array.ctypes.data_as(POINTER(c_double))
    return pointer


def as_uint32_p(array: Any) -> "ctypes._Pointer[c_uint32]":
    """A ``uint32_t *`` into a C-contiguous uint32 numpy array (which must outlive the call)."""
    pointer: "ctypes._Pointer[c_uint32]" = array.ctypes.data_as(POINTER(c_uint32))
    return pointer


def as_pose_p(array: Any) -> "ctypes._Pointer[vm_pose]":
    """A ``vm_pose *`` into a C-contiguous ``(n, 7)`` float64 array (rotation, translation)."""
    pointer: "ctypes._Pointer[vm_pose]" = array.ctypes.data_as(POINTER(vm_pose))
    return pointer


def as_uint8_p(array: Any) -> "ctypes._Pointer[c_uint8]":
    """A ``uint8_t *`` into a C-contiguous uint8 numpy array (which must outlive the call)."""
    pointer: "ctypes._Pointer[c_uint8]" = array.ctypes.data_as(POINTER(c_uint8))
    return pointer


def optional_double_p(array: Optional[Any]) -> Optional["ctypes._Pointer[c_double]"]:
    """Like :func:`as_double_p`, with ``None`` for NULL."""
    return None if array is None else as_double_p(array)
