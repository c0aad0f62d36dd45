"""Scenes: obstacles, distance queries, key validation and the clearance check of solves."""

from __future__ import annotations

import math

import numpy as np
import pytest
import varmotion as vm
from helpers import box_mesh

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def test_obstacle_ids_and_len() -> None:
    with vm.Scene() as scene:
        assert len(scene) == 0
        assert scene  # an empty scene is still a scene
        for expected in range(3):
            vertices, triangles = box_mesh(1.0, 1.0, 1.0, center=(10.0 * (expected + 1), 0, 0))
            assert scene.add_obstacle(vertices, triangles) == expected
            assert len(scene) == expected + 1
        assert "3 obstacle" in repr(scene)
    assert scene.closed
    with pytest.raises(ValueError, match="closed"):
        len(scene)


def test_invalid_obstacle_names_its_id() -> None:
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(5, 0, 0)))
    vertices, triangles = box_mesh(1.0, 1.0, 1.0)
    with pytest.raises(vm.InvalidMeshError) as info:
        scene.add_obstacle(vertices, triangles[1:])
    assert "obstacle 1" in info.value.message
    assert len(scene) == 1
    with pytest.raises(vm.InvalidMeshError):
        scene.add_obstacle(vertices, np.where(triangles == 0, -3, triangles))
    flat = vertices.copy()
    flat[:, 2] = 0.0
    with pytest.raises(vm.InvalidMeshError, match="volume"):
        scene.add_obstacle(flat, triangles)


def test_box_distances() -> None:
    """Boxes with distances known in closed form."""
    with vm.Body.from_mesh(*box_mesh(0.5, 1.0, 1.5)) as body, vm.Scene() as scene:
        assert scene.distance(body, IDENTITY, [0, 0, 0]) == math.inf
        scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(3.0, 0.0, 0.0)))
        assert scene.distance(body, IDENTITY, [0, 0, 0]) == pytest.approx(1.5, abs=1e-12)
        info = scene.distance_info(body, IDENTITY, [0, 0, 0])
        assert info.exact and info.obstacle == 0
        assert info.signed_distance == pytest.approx(1.5, abs=1e-12)
        np.testing.assert_allclose(info.normal, [-1.0, 0.0, 0.0], atol=1e-12)
        assert info.point_on_body[0] == pytest.approx(0.5, abs=1e-12)
        assert info.point_on_obstacle[0] == pytest.approx(2.0, abs=1e-12)
        assert not info.normal.flags.writeable
        # A quarter turn about z: the half-width along x becomes 1.
        q = [math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)]
        assert scene.distance(body, q, [0, 0, 0]) == pytest.approx(1.0, abs=1e-12)
        # Overlapping by 0.3 along x (the body's face 0.3 deep in the obstacle).
        assert scene.distance(body, IDENTITY, [1.8, 0.0, 0.0]) < 0.0
        bounded = scene.distance_info(body, IDENTITY, [0, 0, 0], max_distance=0.5)
        assert bounded.signed_distance >= 0.5
        # Either the exact value or just the bound, naming no obstacle.
        assert (not bounded.exact and bounded.obstacle is None) or (
            bounded.signed_distance == pytest.approx(1.5, abs=1e-12)
        )
        p = scene.point_distance([0.0, 0.0, 5.0])
        assert p.signed_distance == pytest.approx(math.sqrt(20.0), abs=1e-12)  # to (2, 0, 1)
        inside = scene.point_distance([3.0, 0.0, 0.5])
        assert inside.signed_distance == pytest.approx(-0.5, abs=1e-12)
        np.testing.assert_allclose(inside.gradient, [0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(inside.closest_point, [3.0, 0.0, 1.0], atol=1e-12)


def test_body_inside_and_obstacle_inside() -> None:
    with vm.Body.from_mesh(*box_mesh(0.5, 1.0, 1.5)) as body:
        with vm.Scene() as room:
            room.add_obstacle(*box_mesh(5.0, 5.0, 5.0))
            assert room.distance(body, IDENTITY, [0, 0, 0]) == pytest.approx(-5.0, abs=1e-12)
        with vm.Scene() as pebble:
            pebble.add_obstacle(*box_mesh(0.1, 0.1, 0.1, center=(0.1, 0.2, 0.3)))
            assert pebble.distance(body, IDENTITY, [0, 0, 0]) == pytest.approx(-0.5, abs=1e-12)


def test_distance_argument_errors(box_body: vm.Body) -> None:
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(10.0, 0.0, 0.0)))
    with pytest.raises(vm.InvalidArgumentError, match="norm"):
        scene.distance(box_body, [1.1, 0, 0, 0], [0, 0, 0])
    with pytest.raises(vm.InvalidArgumentError, match="non-finite"):
        scene.distance(box_body, IDENTITY, [0, np.nan, 0])
    with pytest.raises(vm.InvalidArgumentError, match="quaternion"):
        scene.distance(box_body, [1, 0, 0], [0, 0, 0])
    with pytest.raises(vm.InvalidArgumentError, match="translation"):
        scene.distance_info(box_body, IDENTITY, [[0, 0, 0]])
    with pytest.raises(vm.InvalidArgumentError, match="max_distance"):
        scene.distance_info(box_body, IDENTITY, [0, 0, 0], max_distance=math.nan)
    with pytest.raises(vm.InvalidArgumentError, match="point"):
        scene.point_distance([0.0, math.inf, 0.0])
    with pytest.raises(vm.InvalidArgumentError, match="point"):
        scene.point_distance([0.0, 0.0])
    with pytest.raises(TypeError, match="Body"):
        scene.distance("body", IDENTITY, [0, 0, 0])  # type: ignore[arg-type]
    scene.close()
    with pytest.raises(ValueError, match="closed"):
        scene.distance(box_body, IDENTITY, [0, 0, 0])


def straight_keys() -> tuple:
    """Two keys 8 apart along x, identity rotations: the motion is the straight segment."""
    return np.array([IDENTITY, IDENTITY]), np.array([[-4.0, 0.0, 0.0], [4.0, 0.0, 0.0]])


@pytest.fixture
def small_body() -> vm.Body:
    return vm.Body.from_mesh(*box_mesh(0.3, 0.3, 0.3))


def test_far_obstacles_leave_the_motion_unchanged(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(50.0, 50.0, 50.0)))
    for method in ("auto", "vmd", "cmd"):
        with_scene = vm.solve(box_body, quaternions, translations, scene=scene, method=method)
        without = vm.solve(box_body, quaternions, translations, method=method)
        np.testing.assert_array_equal(with_scene.quaternions, without.quaternions)
        np.testing.assert_array_equal(with_scene.translations, without.translations)
        assert 50.0 < with_scene.report.min_clearance < 100.0
        assert with_scene.report.certified
        assert 0.0 <= with_scene.report.certified_clearance <= with_scene.report.min_clearance
        assert with_scene.report.method == ("cmd" if method == "cmd" else "vmd")


def test_clearance_along_the_motion(small_body: vm.Body) -> None:
    """A box above the segment: 1.2 from the body at the middle, 3.42 from the keys."""
    quaternions, translations = straight_keys()
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(0.5, 0.5, 0.5, center=(0.0, 2.0, 0.0)))
    motion = vm.solve(small_body, quaternions, translations, scene=scene, clearance=1.0)
    assert motion.report.min_clearance == pytest.approx(1.2, abs=1e-9)
    # Certified between the poses, with a bound between the clearance and the measured minimum.
    assert motion.report.certified
    assert 1.0 <= motion.report.certified_clearance <= motion.report.min_clearance
    # Independently: every output pose keeps at least that.
    d = [scene.distance(small_body, q, t) for q, t in zip(motion.quaternions, motion.translations)]
    assert min(d) == pytest.approx(motion.report.min_clearance, abs=1e-12)
    # Closer than 1.3 in the middle: VMD asked for explicitly does not avoid obstacles ...
    with pytest.raises(vm.InfeasibleError, match="unconstrained VMD motion") as info:
        vm.solve(small_body, quaternions, translations, scene=scene, clearance=1.3, method="vmd")
    assert "obstacle 0" in info.value.message
    # ... auto then runs the enclosing-ball method (refined by the full-shape method), which
    # keeps 1.3 at every checked pose.
    avoiding = vm.solve(small_body, quaternions, translations, scene=scene, clearance=1.3)
    assert avoiding.report.method in ("enclosing_ball", "full_shape")
    assert avoiding.report.min_clearance >= 1.3
    assert avoiding.report.certified
    with pytest.raises(vm.KeyCollisionError, match="closer than the clearance") as info:
        vm.solve(small_body, quaternions, translations, scene=scene, clearance=3.5)
    assert "key 0" in info.value.message and "obstacle 0" in info.value.message
    assert info.value.status == 4


def test_obstacle_across_the_path_is_infeasible_for_unconstrained_methods(
    small_body: vm.Body,
) -> None:
    quaternions, translations = straight_keys()
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(0.5, 0.5, 0.5))
    for method in ("vmd", "cmd"):
        with pytest.raises(vm.InfeasibleError) as info:
            vm.solve(small_body, quaternions, translations, scene=scene, method=method)
        assert info.value.status == 5
        assert "signed distance -" in info.value.message
        assert method.upper() in info.value.message
    # auto goes around it.
    motion = vm.solve(small_body, quaternions, translations, scene=scene)
    assert motion.report.method in ("enclosing_ball", "full_shape")
    assert motion.report.min_clearance >= 0.0


def test_key_inside_an_obstacle(small_body: vm.Body) -> None:
    quaternions, translations = straight_keys()
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(4.0, 0.0, 0.0)))
    with pytest.raises(vm.KeyCollisionError) as info:
        vm.solve(small_body, quaternions, translations, scene=scene)
    assert "key 1 penetrates obstacle 0" in info.value.message


def test_obstacle_enclosing_everything(small_body: vm.Body) -> None:
    quaternions, translations = straight_keys()
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(100.0, 100.0, 100.0))
    with pytest.raises(vm.KeyCollisionError) as info:
        vm.solve(small_body, quaternions, translations, scene=scene)
    assert "key 0 penetrates obstacle 0" in info.value.message


def test_empty_scene_is_no_scene(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    with vm.Scene() as scene:
        with_scene = vm.solve(box_body, quaternions, translations, scene=scene, method="cmd")
    without = vm.solve(box_body, quaternions, translations, method="cmd")
    np.testing.assert_array_equal(with_scene.quaternions, without.quaternions)
    np.testing.assert_array_equal(with_scene.translations, without.translations)
    assert with_scene.report.min_clearance == np.inf
    assert with_scene.report.certified


def test_closed_scene_cannot_be_used(box_body: vm.Body, keys: tuple) -> None:
    scene = vm.Scene()
    scene.close()
    with pytest.raises(ValueError, match="closed"):
        vm.solve(box_body, *keys, scene=scene)
    with pytest.raises(ValueError, match="closed"):
        scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0))
