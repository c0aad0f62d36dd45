"""Obstacle scenes: :class:`Scene`."""

from __future__ import annotations

import ctypes

import numpy.typing as npt

from . import _lib
from ._arrays import float_array, triangle_array
from ._handle import OwnedHandle

__all__ = ["Scene"]


class Scene(OwnedHandle):
    """A set of fixed obstacles: closed triangle meshes in world coordinates (``vm_scene``).

    ``len(scene)`` is the number of obstacles. Obstacle avoidance is not built into the library
    yet: :func:`varmotion.solve` with a scene holding obstacles raises
    :class:`~varmotion.UnsupportedError`; an empty scene is the same as ``scene=None``.

    :meth:`add_obstacle` must not run while another thread solves with this scene. The scene
    owns a C object released by :meth:`close`, at the end of a ``with`` block, or when the
    scene is garbage-collected.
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
                triangle mesh (same rules as :meth:`varmotion.Body.from_mesh`).

        The arrays are copied by the library.

        Raises:
            InvalidMeshError: the mesh is invalid (the message names the obstacle id).
            InvalidArgumentError: arrays of the wrong shape.
            LimitError: too many obstacles or too large a mesh.
        """
        handle = self._live()
        v = float_array(vertices, (3,), "vertices")
        f = triangle_array(triangles, "triangles")
        out_id = ctypes.c_uint32()
        _lib.LIB.vm_scene_add_obstacle(
            handle,
            _lib.as_double_p(v),
            v.shape[0],
            _lib.as_uint32_p(f),
            f.shape[0],
            ctypes.byref(out_id),
        )
        return int(out_id.value)

    def __len__(self) -> int:
        count = ctypes.c_size_t()
        _lib.LIB.vm_scene_obstacle_count(self._live(), ctypes.byref(count))
        return int(count.value)

    def __bool__(self) -> bool:
        # A scene is an object, not a container to be tested for emptiness by accident
        # (``if scene:`` must not mean ``if len(scene):``).
        return True

    def __repr__(self) -> str:
        if self.closed:
            return "<varmotion.Scene (closed)>"
        return f"<varmotion.Scene with {len(self)} obstacle(s)>"
