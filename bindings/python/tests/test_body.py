"""Bodies: mass properties against independent formulas, and mesh/point validation."""

from __future__ import annotations

import gc

import numpy as np
import pytest
import varmotion as vm
from helpers import (
    box_mesh,
    l_point_cloud,
    l_prism_mass_properties,
    l_prism_mesh,
    rotation_matrix,
    signed_volume,
)


def _check_consistency(props: vm.MassProperties, j_expected: np.ndarray) -> None:
    """Checks the relations every MassProperties must satisfy against the tensor J."""
    eig = np.linalg.eigvalsh(j_expected)
    np.testing.assert_allclose(props.second_moments, eig, rtol=1e-9, atol=1e-12)
    assert np.all(np.diff(props.second_moments) >= 0)
    np.testing.assert_allclose(
        props.principal_inertia, np.trace(j_expected) - eig, rtol=1e-9, atol=1e-12
    )
    assert abs(np.linalg.norm(props.principal_frame) - 1.0) < 1e-12
    # The frame's columns are the principal axes in the order of second_moments.
    r = rotation_matrix(props.principal_frame)
    np.testing.assert_allclose(
        r @ np.diag(props.second_moments) @ r.T, j_expected, rtol=1e-9, atol=1e-9
    )
    floor = 1e-4 * props.second_moments.max()
    np.testing.assert_allclose(
        props.metric_weights,
        np.maximum(props.second_moments, floor) / props.mass,
        rtol=1e-12,
    )


@pytest.mark.parametrize("half", [(1.0, 2.0, 3.0), (0.5, 0.5, 0.5), (3.0, 0.25, 1.5)])
def test_box_mass_properties(half: tuple) -> None:
    a, b, c = half
    center = np.array([0.3, -1.0, 2.0])
    vertices, triangles = box_mesh(a, b, c, center)
    assert signed_volume(vertices, triangles) == pytest.approx(8 * a * b * c)
    with vm.Body.from_mesh(vertices, triangles) as body:
        props = body.mass_properties()
    mass = 8 * a * b * c
    assert props.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(props.barycenter, center, atol=1e-12)
    # ∫ x² dm over [-a, a] with density 1 and the other extents: m a² / 3.
    j = np.diag(mass * np.array([a, b, c]) ** 2 / 3.0)
    np.testing.assert_allclose(
        props.second_moments, np.sort(np.diag(j)), rtol=1e-12, atol=1e-12
    )
    assert props.bounding_radius == pytest.approx(np.sqrt(a * a + b * b + c * c), rel=1e-12)
    _check_consistency(props, j)


def test_inward_oriented_mesh_is_the_same_body() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    outward = vm.Body.from_mesh(vertices, triangles).mass_properties()
    inward = vm.Body.from_mesh(vertices, triangles[:, ::-1]).mass_properties()
    assert inward.mass == pytest.approx(outward.mass, rel=1e-12)
    np.testing.assert_allclose(inward.second_moments, outward.second_moments, rtol=1e-12)


def test_l_prism_mass_properties() -> None:
    vertices, triangles = l_prism_mesh(0.5)
    mass, barycenter, j = l_prism_mass_properties(0.5)
    with vm.Body.from_mesh(vertices, triangles) as body:
        props = body.mass_properties()
    assert props.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(props.barycenter, barycenter, atol=1e-12)
    _check_consistency(props, j)
    radius = np.linalg.norm(vertices - barycenter, axis=1).max()
    assert props.bounding_radius == pytest.approx(radius, rel=1e-12)


@pytest.mark.parametrize("weighted", [False, True])
def test_point_cloud_mass_properties(weighted: bool) -> None:
    points = l_point_cloud()
    rng = np.random.default_rng(7)
    weights = rng.uniform(0.5, 2.0, len(points)) if weighted else np.ones(len(points))
    with vm.Body.from_points(points, weights if weighted else None) as body:
        props = body.mass_properties()
    mass = weights.sum()
    s = (weights[:, None] * points).sum(axis=0) / mass
    d = points - s
    j = (weights[:, None, None] * np.einsum("ni,nj->nij", d, d)).sum(axis=0)
    assert props.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(props.barycenter, s, atol=1e-12)
    _check_consistency(props, j)
    assert props.bounding_radius == pytest.approx(np.linalg.norm(d, axis=1).max(), rel=1e-12)


def test_thin_rod_moments_are_floored() -> None:
    # A long thin box: its smallest moment is far below 1e-4 of the largest.
    vertices, triangles = box_mesh(10.0, 1e-3, 1e-3)
    props = vm.Body.from_mesh(vertices, triangles).mass_properties()
    floor = 1e-4 * props.second_moments.max() / props.mass
    assert props.second_moments[0] / props.mass < floor
    np.testing.assert_allclose(props.metric_weights[:2], floor, rtol=1e-12)


def test_mass_properties_are_read_only_and_frozen(box_body: vm.Body) -> None:
    props = box_body.mass_properties()
    with pytest.raises(ValueError):
        props.barycenter[0] = 1.0
    with pytest.raises(AttributeError):
        props.mass = 2.0  # type: ignore[misc]
    for field in ("barycenter", "second_moments", "principal_inertia", "metric_weights"):
        value = getattr(props, field)
        assert value.shape == (3,) and value.dtype == np.float64
    assert props.principal_frame.shape == (4,)


def test_array_likes_are_converted() -> None:
    vertices, triangles = box_mesh(1.0, 1.0, 1.0)
    # Nested lists, int vertices, a non-contiguous view and small unsigned indices.
    as_lists = vm.Body.from_mesh(vertices.astype(int).tolist(), triangles.tolist())
    strided = np.asfortranarray(vertices)[:, :]
    as_views = vm.Body.from_mesh(strided, triangles.astype(np.uint8))
    assert as_lists.mass_properties().mass == pytest.approx(8.0)
    assert as_views.mass_properties().mass == pytest.approx(8.0)


# ----------------------------------------------------------------------------------------------
# Validation
# ----------------------------------------------------------------------------------------------


def test_open_mesh_is_invalid_mesh() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    with pytest.raises(vm.InvalidMeshError) as info:
        vm.Body.from_mesh(vertices, triangles[:-1])
    assert info.value.status == 3
    assert info.value.status_name == "VM_ERR_INVALID_MESH"
    assert "open" in info.value.message


def test_inconsistent_orientation_is_invalid_mesh() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    triangles = triangles.copy()
    triangles[0] = triangles[0][::-1]
    with pytest.raises(vm.InvalidMeshError, match="orient"):
        vm.Body.from_mesh(vertices, triangles)


def test_index_out_of_range_is_invalid_mesh() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    triangles = triangles.copy()
    triangles[4, 1] = 8
    with pytest.raises(vm.InvalidMeshError) as info:
        vm.Body.from_mesh(vertices, triangles)
    assert "8" in info.value.message


@pytest.mark.parametrize("bad", [-1, -(2**31), 2**32, 2**40])
def test_indices_that_do_not_fit_uint32_are_rejected_before_the_cast(bad: int) -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    triangles = triangles.astype(np.int64)
    triangles[2, 2] = bad
    with pytest.raises(vm.InvalidMeshError) as info:
        vm.Body.from_mesh(vertices, triangles)
    assert str(bad) in info.value.message
    assert "triangles[2, 2]" in info.value.message


def test_float_indices_are_a_type_error() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    with pytest.raises(TypeError, match="integers"):
        vm.Body.from_mesh(vertices, triangles.astype(float))


def test_non_finite_vertex_is_invalid_mesh() -> None:
    vertices, triangles = box_mesh(1.0, 2.0, 3.0)
    vertices = vertices.copy()
    vertices[3, 1] = np.nan
    with pytest.raises(vm.InvalidMeshError):
        vm.Body.from_mesh(vertices, triangles)


def test_empty_mesh_is_invalid_mesh() -> None:
    with pytest.raises(vm.InvalidMeshError):
        vm.Body.from_mesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.uint32))
    with pytest.raises(vm.InvalidMeshError):
        vm.Body.from_mesh([], [])


@pytest.mark.parametrize(
    "vertices, triangles",
    [
        (np.zeros((8, 2)), np.zeros((12, 3), dtype=int)),
        (np.zeros(24), np.zeros((12, 3), dtype=int)),
        (np.zeros((8, 3)), np.zeros((12, 4), dtype=int)),
    ],
)
def test_wrong_shapes_are_invalid_argument(vertices: np.ndarray, triangles: np.ndarray) -> None:
    with pytest.raises(vm.InvalidArgumentError, match="shape"):
        vm.Body.from_mesh(vertices, triangles)


def test_too_few_points() -> None:
    with pytest.raises(vm.InvalidArgumentError, match="4"):
        vm.Body.from_points([[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def test_coplanar_points() -> None:
    points = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [2, 3, 0]]
    with pytest.raises(vm.InvalidArgumentError, match="coplanar"):
        vm.Body.from_points(points)


def test_negative_weight() -> None:
    points = l_point_cloud()
    weights = np.ones(len(points))
    weights[5] = -1.0
    with pytest.raises(vm.InvalidArgumentError, match=r"weights\[5\]"):
        vm.Body.from_points(points, weights)


def test_weights_of_the_wrong_length() -> None:
    points = l_point_cloud()
    with pytest.raises(vm.InvalidArgumentError, match="weights"):
        vm.Body.from_points(points, np.ones(len(points) - 1))


def test_body_cannot_be_constructed_directly() -> None:
    with pytest.raises(TypeError, match="from_mesh"):
        vm.Body()


# ----------------------------------------------------------------------------------------------
# Ownership
# ----------------------------------------------------------------------------------------------


class _FreeSpy:
    """Wraps a handle's free function and counts the calls."""

    def __init__(self, obj: object) -> None:
        self.calls = 0
        self.real = obj._free  # type: ignore[attr-defined]
        obj._free = self  # type: ignore[attr-defined]

    def __call__(self, handle: object) -> None:
        self.calls += 1
        self.real(handle)


def test_context_manager_frees_once() -> None:
    with vm.Body.from_mesh(*box_mesh(1.0, 1.0, 1.0)) as body:
        spy = _FreeSpy(body)
        assert not body.closed
        assert body.mass_properties().mass == pytest.approx(8.0)
    assert body.closed
    assert spy.calls == 1
    body.close()
    assert spy.calls == 1
    with pytest.raises(ValueError, match="closed"):
        body.mass_properties()
    assert "closed" in repr(body)
    with pytest.raises(ValueError, match="closed"):
        with body:
            pass


def test_garbage_collection_frees() -> None:
    body = vm.Body.from_points(l_point_cloud())
    spy = _FreeSpy(body)
    del body
    gc.collect()
    assert spy.calls == 1


def test_repr() -> None:
    body = vm.Body.from_mesh(*box_mesh(1.0, 1.0, 1.0))
    assert "8 vertices" in repr(body) and "12 triangles" in repr(body)


def test_project_recovers_rigid_poses_and_flags_the_medial_axis() -> None:
    rng = np.random.default_rng(5)
    body = vm.Body.from_points(rng.normal(size=(50, 3)) * [1.0, 0.5, 0.2])
    angle = 0.8
    r = np.array([[np.cos(angle), -np.sin(angle), 0.0], [np.sin(angle), np.cos(angle), 0.0], [0, 0, 1]])
    q, t, margin = body.project(r, [1.0, 2.0, 3.0])
    assert margin == pytest.approx(1.0, abs=1e-9)
    assert np.allclose(vm.quaternion_to_matrix(q), r, atol=1e-12)
    assert np.allclose(t, [1.0, 2.0, 3.0], atol=1e-12)
    # A slightly deformed map projects close to the rigid one.
    q2, _, m2 = body.project(r @ np.diag([1.05, 0.97, 1.0]), [1.0, 2.0, 3.0])
    assert 0.05 < m2 <= 1.1
    assert abs(abs(float(np.dot(q, q2))) - 1.0) < 1e-2
    # A rank-one map is on the medial axis.
    with pytest.raises(vm.NearMedialAxisError):
        body.project(np.diag([1.0, 0.0, 0.0]), [0.0, 0.0, 0.0])
    with pytest.raises(vm.InvalidArgumentError):
        body.project(np.eye(2), [0.0, 0.0, 0.0])
