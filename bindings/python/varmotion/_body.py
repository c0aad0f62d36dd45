"""Rigid bodies: :class:`Body` and its :class:`MassProperties`."""

from __future__ import annotations

import ctypes
import os
from dataclasses import dataclass
from typing import Any, NoReturn, Optional

import numpy as np
import numpy.typing as npt

from . import _lib
from ._lib import make_error
from ._arrays import float_array, optional_float_vector, readonly, triangle_array
from ._errors import VM_ERR_INVALID_ARGUMENT
from ._handle import OwnedHandle
from ._paths import PathLike, path_bytes

__all__ = ["Body", "MassProperties"]


@dataclass(frozen=True, eq=False)
class MassProperties:
    """Mass properties of a :class:`Body` (``vm_mass_properties``), in body coordinates.

    All arrays are read-only float64.

    Attributes:
        mass: the enclosed volume for a mesh (uniform unit density), the sum of the weights
            for a point set.
        barycenter: ``(3,)`` the center of mass.
        second_moments: ``(3,)`` eigenvalues λ_j of the central second-moment tensor
            ``J = ∫ (x−s)(x−s)ᵀ dm``, ascending (the thesis' "inertia tensor", eq. 2.6).
        principal_inertia: ``(3,)`` eigenvalues of the angular inertia tensor
            ``I = tr(J)·1 − J`` in the axis order of ``second_moments`` (so descending).
        principal_frame: ``(4,)`` unit quaternion (w, x, y, z) rotating the principal frame
            into the body frame: the columns of its matrix are the principal axes, in the
            order of ``second_moments``.
        bounding_radius: the largest distance from the barycenter to a vertex or point.
        metric_weights: ``(3,)`` the metric's rotation weights ``max(λ_j, 1e-4·λ_max) / mass``
            (per unit mass; thin rods and plates get their smallest moments floored).
    """

    mass: float
    barycenter: np.ndarray
    second_moments: np.ndarray
    principal_inertia: np.ndarray
    principal_frame: np.ndarray
    bounding_radius: float
    metric_weights: np.ndarray

    @classmethod
    def _from_c(cls, props: _lib.vm_mass_properties) -> "MassProperties":
        def vec(field: Any) -> np.ndarray:
            return readonly(np.array(field[:], dtype=np.float64))

        return cls(
            mass=float(props.mass),
            barycenter=vec(props.barycenter),
            second_moments=vec(props.second_moments),
            principal_inertia=vec(props.principal_inertia),
            principal_frame=vec(props.principal_frame),
            bounding_radius=float(props.bounding_radius),
            metric_weights=vec(props.metric_weights),
        )


class Body(OwnedHandle):
    """A rigid body: its mass distribution and the metric it induces (``vm_body``).

    Create one with :meth:`from_mesh` or :meth:`from_points`. A body is immutable and may be
    shared by concurrent solves. It owns a C object that is released by :meth:`close`, at the
    end of a ``with`` block, or when the body is garbage-collected. Motions keep their own copy
    of the body, so closing a body does not affect motions solved with it.
    """

    _kind = "Body"
    _description: str
    _mass_properties: Optional[MassProperties]

    def __init__(self) -> NoReturn:
        raise TypeError("create a Body with Body.from_mesh(...) or Body.from_points(...)")

    @classmethod
    def _wrap(cls, handle: Any, description: str) -> "Body":
        self = cls.__new__(cls)
        self._adopt(handle, _lib.LIB.vm_body_free)
        self._description = description
        self._mass_properties = None
        return self

    @classmethod
    def from_mesh(cls, vertices: npt.ArrayLike, triangles: npt.ArrayLike) -> "Body":
        """A body bounded by a closed triangle mesh of uniform unit density (mass = volume).

        Args:
            vertices: ``(n, 3)`` vertex coordinates in body coordinates (converted to float64).
            triangles: ``(m, 3)`` zero-based vertex indices (any integer dtype; converted to
                uint32). The mesh must be closed and consistently oriented: every edge shared
                by exactly two triangles that use it in opposite directions. Outward and
                inward orientation are both accepted.

        Raises:
            InvalidMeshError: empty mesh, non-finite vertex, index out of range (including
                negative indices), repeated index in a triangle, open or inconsistently
                oriented surface, zero volume.
            InvalidArgumentError: arrays of the wrong shape.
            TypeError: non-integer ``triangles``.
        """
        v = float_array(vertices, (3,), "vertices")
        f = triangle_array(triangles, "triangles")
        out = ctypes.POINTER(_lib.vm_body)()
        _lib.LIB.vm_body_from_mesh(
            _lib.as_double_p(v), v.shape[0], _lib.as_uint32_p(f), f.shape[0], ctypes.byref(out)
        )
        return cls._wrap(out, f"mesh with {v.shape[0]} vertices and {f.shape[0]} triangles")

    @classmethod
    def from_file(cls, path: PathLike) -> "Body":
        """A body of uniform unit density (mass = volume) bounded by the closed triangle mesh
        in a mesh file (``vm_body_from_file``).

        The format is chosen by the extension (case-insensitive): ``.obj`` (Wavefront OBJ;
        groups merged, shared vertices welded), ``.stl`` (ASCII or binary; float32 corners
        welded by identical coordinates) or ``.ply`` (ASCII or binary; ``vertex`` x/y/z and
        ``face`` ``vertex_indices``). Polygons are split into triangle fans from their first
        corner. The mesh is then validated like :meth:`from_mesh`.

        Args:
            path: the file (``str`` or :class:`os.PathLike`).

        Raises:
            InvalidArgumentError: unknown extension, missing or unreadable file (the message
                names the file).
            InvalidMeshError: malformed content (the message names the file and the line,
                facet or byte offset), a face with fewer than 3 corners, an open or
                inconsistently oriented surface, zero volume.
        """
        out = ctypes.POINTER(_lib.vm_body)()
        _lib.LIB.vm_body_from_file(path_bytes(path), ctypes.byref(out))
        return cls._wrap(out, f"mesh file {os.fspath(path)!r}")

    @classmethod
    def from_points(
        cls, points: npt.ArrayLike, weights: Optional[npt.ArrayLike] = None
    ) -> "Body":
        """A body made of weighted sample points (the thesis' point model, sect. 2.2).

        Args:
            points: ``(n, 3)`` point coordinates; at least 4 points, not all coplanar.
            weights: ``(n,)`` non-negative masses, or ``None`` for unit weights.

        Raises:
            InvalidArgumentError: fewer than 4 points, non-finite coordinate, negative or
                non-finite weight, zero total weight, coplanar mass, wrong shapes.
        """
        p = float_array(points, (3,), "points")
        w = optional_float_vector(weights, p.shape[0], "weights")
        out = ctypes.POINTER(_lib.vm_body)()
        _lib.LIB.vm_body_from_points(
            _lib.as_double_p(p), p.shape[0], _lib.optional_double_p(w), ctypes.byref(out)
        )
        kind = "weighted points" if w is not None else "points"
        return cls._wrap(out, f"{p.shape[0]} {kind}")

    def mass_properties(self) -> MassProperties:
        """The body's :class:`MassProperties` (computed by the library once, then cached)."""
        with self._borrow() as handle:
            cached = self._mass_properties
            if cached is None:
                props = _lib.vm_mass_properties()
                props.struct_size = ctypes.sizeof(props)
                _lib.LIB.vm_body_mass_properties(handle, ctypes.byref(props))
                _lib.check_written(props, "vm_mass_properties")
                cached = MassProperties._from_c(props)
                self._mass_properties = cached
        return cached

    def project(
        self, matrix: npt.ArrayLike, translation: npt.ArrayLike
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """The rigid pose closest to the affine map ``x ↦ matrix @ x + translation`` (body to
        world) in this body's metric (thesis Alg. 1).

        Returns ``(quaternion (w, x, y, z), translation, margin)``; ``margin`` is 1 for a rigid
        input and 0 on the medial axis. Raises :class:`NearMedialAxisError` when the margin is
        below the library's ``VM_MEDIAL_AXIS_MARGIN`` (the answer would be nearly ambiguous).
        """
        with self._borrow() as handle:
            a = np.asarray(matrix, dtype=np.float64)
            t = np.asarray(translation, dtype=np.float64)
            if a.shape != (3, 3) or t.shape != (3,):
                raise make_error(
                    VM_ERR_INVALID_ARGUMENT,
                    f"matrix must have shape (3, 3) and translation (3,), got {a.shape} and "
                    f"{t.shape}",
                )
            affine = np.ascontiguousarray(np.concatenate([t, a.T.reshape(9)]), dtype=np.float64)
            pose = _lib.vm_pose()
            margin = ctypes.c_double()
            _lib.LIB.vm_body_project(
                handle, _lib.as_double_p(affine), ctypes.byref(pose), ctypes.byref(margin)
            )
        return (
            np.array(pose.rotation[:], dtype=np.float64),
            np.array(pose.translation[:], dtype=np.float64),
            float(margin.value),
        )

    def __repr__(self) -> str:
        state = "closed" if self.closed else self._description
        return f"<varmotion.Body ({state})>"
