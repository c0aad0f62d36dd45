"""Obstacle scenes: :class:`Scene`, and the results of its distance queries."""

from __future__ import annotations

import ctypes
import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import numpy.typing as npt

from . import _lib
from ._arrays import float_array, readonly, triangle_array
from ._errors import VM_ERR_INVALID_ARGUMENT
from ._handle import OwnedHandle, borrowed
from ._lib import make_error
from ._paths import PathLike, path_bytes

__all__ = ["BodyDistance", "PointDistance", "Scene"]


def _vector(value: npt.ArrayLike, length: int, name: str) -> np.ndarray:
    array = float_array(value, (), name)
    if array.shape != (length,):
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{name}: expected {length} values, got an array of shape {array.shape}",
        )
    return array


def _vec(field: Any) -> np.ndarray:
    return readonly(np.array(field[:], dtype=np.float64))


def _obstacle(raw: int) -> Optional[int]:
    return None if raw == _lib.VM_NO_OBSTACLE else int(raw)


@dataclass(frozen=True, eq=False)
class BodyDistance:
    """Signed distance between a posed body and a scene (``vm_distance_result``).

    Attributes:
        signed_distance: positive apart (the exact distance between the solids), 0 touching,
            negative overlapping: minus the largest depth of a witness point (a vertex, an
            edge piece's midpoint, a contact triangle's centroid or a volume centroid of one
            solid) inside the other — a lower bound on the penetration depth (see
            :meth:`Scene.distance`). ``inf`` for an empty scene; a lower bound
            ``≥ max_distance`` when ``exact`` is ``False``.
        obstacle: id of the obstacle realising it (``None``: empty scene or inexact).
        point_on_body: ``(3,)`` world point of the body: the closest point apart, the deepest
            witness (or the body surface point nearest the obstacle's deepest witness)
            overlapping.
        point_on_obstacle: ``(3,)`` the paired obstacle point,
            ``|point_on_body − point_on_obstacle| = |signed_distance|``.
        normal: ``(3,)`` unit contact normal: the direction in which translating the body
            increases the signed distance fastest (out of the obstacle).
        exact: ``False`` when the query stopped early at ``max_distance``.
    """

    signed_distance: float
    obstacle: Optional[int]
    point_on_body: np.ndarray
    point_on_obstacle: np.ndarray
    normal: np.ndarray
    exact: bool


@dataclass(frozen=True, eq=False)
class PointDistance:
    """Signed distance from a point to a scene (``vm_point_distance``).

    Attributes:
        signed_distance: distance to the nearest obstacle surface, negative inside an
            obstacle (``inf`` for an empty scene; a lower bound ``≥ max_distance`` when
            ``exact`` is ``False``).
        obstacle: id of the nearest obstacle (``None``: empty scene or inexact).
        closest_point: ``(3,)`` the closest point on that obstacle's surface.
        gradient: ``(3,)`` unit gradient of the signed distance (away from the surface,
            outward from the obstacle).
        exact: ``False`` when the query stopped early at ``max_distance``.
    """

    signed_distance: float
    obstacle: Optional[int]
    closest_point: np.ndarray
    gradient: np.ndarray
    exact: bool


class Scene(OwnedHandle):
    """A set of fixed obstacles: closed triangle meshes in world coordinates (``vm_scene``).

    ``len(scene)`` is the number of obstacles. Each obstacle is the bounded solid its surface
    encloses. :func:`varmotion.solve` with obstacles validates the keys against them (with
    the clearance) and returns a motion that keeps the clearance (the unconstrained one when
    it does, else by the enclosing-ball method); :func:`varmotion.plan_path` designs point
    paths among them. An empty scene equals ``scene=None``.

    The distance queries and solves may use a scene concurrently. :meth:`add_obstacle` and
    :meth:`add_obstacle_file` need it to themselves: they raise :class:`RuntimeError` while
    another call uses the scene (a solve, also from inside its progress callback, or a query on
    another thread), and calls starting while they run raise :class:`RuntimeError` too. The
    scene owns a C object released by :meth:`close`, at the end of a ``with`` block, or when
    the scene is garbage-collected; closing it while a call uses it (from another thread or a
    progress callback) takes effect when that call returns.
    """

    _kind = "Scene"

    def __init__(self) -> None:
        out = ctypes.POINTER(_lib.vm_scene)()
        _lib.LIB.vm_scene_new(ctypes.byref(out))
        self._adopt(out, _lib.LIB.vm_scene_free)

    def add_obstacle(self, vertices: npt.ArrayLike, triangles: npt.ArrayLike) -> int:
        """Adds an obstacle and returns its id (0, 1, 2, ... in the order added).

        Args:
            vertices: ``(n, 3)`` vertex coordinates in world coordinates.
            triangles: ``(m, 3)`` zero-based vertex indices of a closed, consistently oriented
                triangle mesh with non-zero volume (same rules as
                :meth:`varmotion.Body.from_mesh`).

        The arrays are copied by the library, which prepares the mesh for distance queries.

        Raises:
            InvalidMeshError: the mesh is invalid (the message names the obstacle id).
            InvalidArgumentError: arrays of the wrong shape.
            LimitError: too many obstacles or too large a mesh.
            RuntimeError: another call is using the scene.
        """
        if self.closed:
            raise ValueError(f"operation on a closed {self._kind}")
        v = float_array(vertices, (3,), "vertices")
        f = triangle_array(triangles, "triangles")
        out_id = ctypes.c_uint32()
        with self._borrow_exclusive() as handle:
            _lib.LIB.vm_scene_add_obstacle(
                handle,
                _lib.as_double_p(v),
                v.shape[0],
                _lib.as_uint32_p(f),
                f.shape[0],
                ctypes.byref(out_id),
            )
        return int(out_id.value)

    def add_obstacle_file(self, path: PathLike) -> int:
        """Adds the closed triangle mesh in an OBJ, STL or PLY file (world coordinates) as an
        obstacle and returns its id (``vm_scene_add_obstacle_file``; the file is read as in
        :meth:`varmotion.Body.from_file`).

        Raises:
            InvalidArgumentError: unknown extension, missing or unreadable file.
            InvalidMeshError: malformed or invalid mesh (the message names the file and the
                obstacle id). The scene is unchanged on failure.
            RuntimeError: another call is using the scene.
        """
        out_id = ctypes.c_uint32()
        with self._borrow_exclusive() as handle:
            _lib.LIB.vm_scene_add_obstacle_file(handle, path_bytes(path), ctypes.byref(out_id))
        return int(out_id.value)

    def _pose(self, body: Any, quaternion: npt.ArrayLike, translation: npt.ArrayLike) -> Any:
        from ._body import Body

        if not isinstance(body, Body):
            raise TypeError(f"body must be a varmotion.Body, got {type(body).__name__}")
        q = _vector(quaternion, 4, "quaternion")
        t = _vector(translation, 3, "translation")
        return _lib.vm_pose((ctypes.c_double * 4)(*q), (ctypes.c_double * 3)(*t))

    def distance(
        self, body: Any, quaternion: npt.ArrayLike, translation: npt.ArrayLike
    ) -> float:
        """Signed distance between ``body`` at the pose ``(quaternion, translation)`` and the
        scene (``vm_scene_distance``).

        Positive: the exact distance between the solids. Zero: touching. Negative: they
        overlap (surfaces crossing, or one inside the other); the magnitude is the largest
        depth (distance to the other surface) among the witness points lying inside the other
        solid — the vertices of either mesh, the midpoints of edge pieces passing through the
        other solid, the centroids of triangles meeting the other surface, and the volume
        centroids — a lower bound on the penetration depth. The smallest value over the
        obstacles; ``inf`` for an empty scene. A body made of points is measured by its
        points (negative inside).

        Args:
            body: a :class:`~varmotion.Body`.
            quaternion: ``(4,)`` unit quaternion (w, x, y, z), body → world.
            translation: ``(3,)`` translation.

        Raises:
            InvalidArgumentError: non-finite values, quaternion norm off by more than 1e-6.
        """
        pose = self._pose(body, quaternion, translation)
        out = ctypes.c_double()
        with borrowed(self, body) as (handle, body_handle):
            _lib.LIB.vm_scene_distance(handle, body_handle, ctypes.byref(pose), ctypes.byref(out))
        return float(out.value)

    def distance_info(
        self,
        body: Any,
        quaternion: npt.ArrayLike,
        translation: npt.ArrayLike,
        max_distance: float = math.inf,
    ) -> BodyDistance:
        """:meth:`distance` with the closest points, the contact normal and the obstacle id
        (``vm_scene_distance_ex``). With a finite ``max_distance`` the query may stop early
        when the distance is at least that (``exact`` is then ``False``).
        """
        pose = self._pose(body, quaternion, translation)
        out = _lib.vm_distance_result()
        out.struct_size = ctypes.sizeof(out)
        with borrowed(self, body) as (handle, body_handle):
            _lib.LIB.vm_scene_distance_ex(
                handle, body_handle, ctypes.byref(pose), float(max_distance), ctypes.byref(out)
            )
        _lib.check_written(out, "vm_distance_result")
        return BodyDistance(
            signed_distance=float(out.signed_distance),
            obstacle=_obstacle(out.obstacle),
            point_on_body=_vec(out.point_on_body),
            point_on_obstacle=_vec(out.point_on_obstacle),
            normal=_vec(out.normal),
            exact=bool(out.exact),
        )

    def point_distance(
        self, point: npt.ArrayLike, max_distance: float = math.inf
    ) -> PointDistance:
        """Signed distance from a world point to the scene with the closest surface point and
        the gradient (``vm_scene_point_distance``): the query of the enclosing-ball method
        (the ball of radius r about ``point`` clears the obstacles by ``signed_distance − r``).

        Raises:
            InvalidArgumentError: a non-finite coordinate, a NaN ``max_distance``.
        """
        p = _vector(point, 3, "point")
        out = _lib.vm_point_distance()
        out.struct_size = ctypes.sizeof(out)
        with self._borrow() as handle:
            _lib.LIB.vm_scene_point_distance(
                handle, _lib.as_double_p(p), float(max_distance), ctypes.byref(out)
            )
        _lib.check_written(out, "vm_point_distance")
        return PointDistance(
            signed_distance=float(out.signed_distance),
            obstacle=_obstacle(out.obstacle),
            closest_point=_vec(out.closest_point),
            gradient=_vec(out.gradient),
            exact=bool(out.exact),
        )

    def __len__(self) -> int:
        count = ctypes.c_size_t()
        with self._borrow() as handle:
            _lib.LIB.vm_scene_obstacle_count(handle, ctypes.byref(count))
        return int(count.value)

    def __bool__(self) -> bool:
        # A scene is an object, not a container to be tested for emptiness by accident
        # (``if scene:`` must not mean ``if len(scene):``).
        return True

    def __repr__(self) -> str:
        try:
            count = len(self)
        except (ValueError, RuntimeError):  # closed, or being modified
            return "<varmotion.Scene (closed)>" if self.closed else "<varmotion.Scene>"
        return f"<varmotion.Scene with {count} obstacle(s)>"
