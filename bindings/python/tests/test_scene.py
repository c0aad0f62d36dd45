"""Scenes: obstacles are stored and validated; solving around them is not built yet."""

from __future__ import annotations

import numpy as np
import pytest
import varmotion as vm
from helpers import box_mesh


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


def test_solving_with_obstacles_is_unsupported(box_body: vm.Body, keys: tuple) -> None:
    quaternions, translations = keys
    scene = vm.Scene()
    scene.add_obstacle(*box_mesh(1.0, 1.0, 1.0, center=(50.0, 50.0, 50.0)))
    for method in ("auto", "vmd", "cmd"):
        with pytest.raises(vm.UnsupportedError) as info:
            vm.solve(box_body, quaternions, translations, scene=scene, method=method)
        assert info.value.status == 8
        assert "obstacle" in info.value.message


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
