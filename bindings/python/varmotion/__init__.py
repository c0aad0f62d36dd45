"""varmotion: variational motion design of rigid bodies (M. Hofer, 2004).

A ctypes binding of the ``libvarmotion`` C library. It designs smooth, energy-minimising
motions of a rigid body through given key poses::

    import numpy as np
    import varmotion as vm

    body = vm.Body.from_mesh(vertices, triangles)      # or vm.Body.from_points(points)
    body = vm.Body.from_file("part.stl")               # OBJ, STL or PLY
    motion = vm.solve(body, quaternions, translations, method="vmd")
    smooth = vm.smooth_motion(body, noisy_q, noisy_t, fixed=mask)   # Remark 4.7
    motion.quaternions, motion.translations, motion.times   # the output poses
    q, t = motion.sample(0.5)                               # the C² interpolant
    print(motion.report.summary())
    motion.write_gltf("motion.glb", scene=scene, ghost_keys=True)   # glTF 2.0 animation

Among obstacles (a :class:`Scene` of closed meshes), ``solve(..., scene=scene,
clearance=0.05)`` returns the unconstrained motion when it keeps the clearance and otherwise
runs the enclosing-ball method (``method="enclosing_ball"`` asks for it); ``plan_path(points,
scene=scene, clearance=0.05)`` designs a certified point path around the obstacles.
``load_scene("examples/scenes/pillars.json")`` reads a JSON scene file (body, obstacles, keys,
settings; ``docs/scene-format.md``) and its ``solve()`` solves it as the ``solve`` example does.

Poses map body coordinates to world coordinates, ``x_world = R(q) x_body + t``; quaternions
are unit and w-first (w, x, y, z). Energies are per unit mass. Failures raise
:class:`VarmotionError` subclasses carrying the library's status and message.

The shared library is found through ``VARMOTION_LIBRARY`` (a path), then the copy that
``pip install ./bindings/python`` bundles into the package (``varmotion/_native/``), then the
Cargo build tree above this package (``target/release``, ``target/debug``), then the system
loader; :func:`library_path` tells which one was loaded.
"""

from __future__ import annotations

from . import _lib
from ._body import Body, MassProperties
from ._errors import (
    BufferTooSmallError,
    CancelledError,
    InfeasibleError,
    InternalError,
    NearMedialAxisError,
    InvalidArgumentError,
    InvalidMeshError,
    KeyCollisionError,
    LimitError,
    NullPointerError,
    UnsupportedError,
    VarmotionError,
)
from ._geometry import quaternion_to_matrix, transform_points
from ._motion import Motion, Report
from ._path import Path, PathReport, plan_path
from ._scene import BodyDistance, PointDistance, Scene
from ._scenefile import BoxShape, MeshShape, SceneFile, load_scene, parse_scene
from ._surface import (
    INITIAL_CURVES,
    ON_SURFACE_TOLERANCE,
    Surface,
    SurfaceCurve,
    SurfaceReport,
    curve_on_surface,
    smooth_curve_on_surface,
)
from ._solve import (
    CURVE_SCHEMES,
    DEFAULT_MAX_ITERATIONS,
    DEFAULT_TOLERANCE,
    ENERGIES,
    KNOT_KINDS,
    METHODS,
    STEP_RULES,
    Progress,
    ProgressCallback,
    smooth_motion,
    solve,
)

#: The ABI version (``VM_ABI_VERSION``) this binding was written for; the import fails when
#: the loaded library implements another one.
ABI_VERSION: int = _lib.ABI_VERSION

#: The loaded library's version string (``vm_version()``), e.g. ``"0.1.0"``.
__version__: str = _lib.LIB.vm_version().decode("ascii")


def abi_version() -> int:
    """The C ABI version the loaded library implements (``vm_abi_version()``)."""
    return int(_lib.LIB.vm_abi_version())


def library_path() -> str:
    """The path (or, when found by the system loader, the name) the library was loaded from."""
    return _lib.LIBRARY_PATH


def status_name(status: int) -> str:
    """The library's name of a status value, e.g. ``status_name(2) == "VM_ERR_INVALID_ARGUMENT"``
    (``"VM_ERR_UNKNOWN"`` for values it does not define)."""
    return _lib.status_name(status)


__all__ = [
    "ABI_VERSION",
    "Body",
    "BodyDistance",
    "BoxShape",
    "BufferTooSmallError",
    "CURVE_SCHEMES",
    "CancelledError",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_TOLERANCE",
    "ENERGIES",
    "INITIAL_CURVES",
    "InfeasibleError",
    "InternalError",
    "NearMedialAxisError",
    "InvalidArgumentError",
    "InvalidMeshError",
    "KNOT_KINDS",
    "KeyCollisionError",
    "LimitError",
    "METHODS",
    "MeshShape",
    "MassProperties",
    "Motion",
    "NullPointerError",
    "ON_SURFACE_TOLERANCE",
    "Path",
    "PathReport",
    "PointDistance",
    "Progress",
    "ProgressCallback",
    "Report",
    "STEP_RULES",
    "Scene",
    "SceneFile",
    "Surface",
    "SurfaceCurve",
    "SurfaceReport",
    "UnsupportedError",
    "VarmotionError",
    "__version__",
    "abi_version",
    "curve_on_surface",
    "library_path",
    "load_scene",
    "parse_scene",
    "plan_path",
    "quaternion_to_matrix",
    "smooth_curve_on_surface",
    "smooth_motion",
    "solve",
    "status_name",
    "transform_points",
]
