"""Mesh files (Body.from_file, Scene.add_obstacle_file) and glTF export (Motion.write_gltf)."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
import varmotion as vm
from helpers import big_rotation_keys, box_mesh, l_prism_mesh, same_rotation_error


def write_obj(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    lines = ["# L prism"] + [f"v {x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in f.tolist()]
    path.write_text("\n".join(lines) + "\n")


def write_ply(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    header = (
        f"ply\nformat ascii 1.0\nelement vertex {len(v)}\nproperty double x\n"
        f"property double y\nproperty double z\nelement face {len(f)}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    body = [f"{x!r} {y!r} {z!r}" for x, y, z in v.tolist()]
    body += [f"3 {a} {b} {c}" for a, b, c in f.tolist()]
    path.write_text(header + "\n".join(body) + "\n")


def write_stl_binary(path: Path, v: np.ndarray, f: np.ndarray) -> None:
    out = bytearray(b"L prism".ljust(80, b" "))
    out += struct.pack("<I", len(f))
    for tri in f:
        out += struct.pack("<3f", 0.0, 0.0, 0.0)
        for i in tri:
            out += struct.pack("<3f", *v[i])
        out += b"\0\0"
    path.write_bytes(bytes(out))


def props_close(a: vm.MassProperties, b: vm.MassProperties, tol: float) -> None:
    assert abs(a.mass - b.mass) <= tol * a.mass
    size = a.bounding_radius
    assert np.max(np.abs(a.barycenter - b.barycenter)) <= tol * size
    assert np.max(np.abs(a.second_moments - b.second_moments)) <= tol * a.second_moments[2]
    assert abs(a.bounding_radius - b.bounding_radius) <= tol * size


# The L prism shifted and scaled so that its coordinates are not exact in float32.
V, F = l_prism_mesh(0.5)
V = V * 1.37 + np.array([0.31, -2.17, 0.73])


@pytest.mark.parametrize(
    "name, writer, tol",
    [
        ("l.obj", write_obj, 1e-9),
        ("l.ply", write_ply, 1e-9),
        ("l.stl", write_stl_binary, 1e-6),
    ],
)
def test_formats_give_the_same_body(tmp_path: Path, name, writer, tol) -> None:
    reference = vm.Body.from_mesh(V, F).mass_properties()
    path = tmp_path / name
    writer(path, V, F)
    for arg in (path, str(path)):
        body = vm.Body.from_file(arg)
        props_close(reference, body.mass_properties(), tol)
    scene = vm.Scene()
    assert scene.add_obstacle_file(path) == 0
    assert len(scene) == 1


def test_file_errors_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(vm.InvalidArgumentError, match="missing.obj"):
        vm.Body.from_file(tmp_path / "missing.obj")
    with pytest.raises(vm.InvalidArgumentError, match=r"\.off"):
        vm.Body.from_file(tmp_path / "mesh.off")
    v, f = box_mesh(1.0, 1.0, 1.0)
    open_box = tmp_path / "open_box.obj"
    write_obj(open_box, v, f[:-1])
    with pytest.raises(vm.InvalidMeshError, match="open_box.obj"):
        vm.Body.from_file(open_box)
    scene = vm.Scene()
    with pytest.raises(vm.InvalidMeshError, match="obstacle 0"):
        scene.add_obstacle_file(open_box)
    assert len(scene) == 0
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 x 0\n")
    with pytest.raises(vm.InvalidMeshError, match="line 3"):
        vm.Body.from_file(bad)
    with pytest.raises(TypeError):
        vm.Body.from_file(b"bytes.obj")  # type: ignore[arg-type]
    with pytest.raises(vm.InvalidArgumentError, match="NUL"):
        vm.Body.from_file("a\0b.obj")


def read_glb(path: Path):
    """A minimal .glb reader written from the glTF 2.0 specification (container, accessors)."""
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len, json_type = struct.unpack_from("<I4s", data, 12)
    assert json_type == b"JSON"
    doc = json.loads(data[20 : 20 + json_len])
    bin_len, bin_type = struct.unpack_from("<I4s", data, 20 + json_len)
    assert bin_type == b"BIN\0"
    blob = data[28 + json_len : 28 + json_len + bin_len]
    sizes = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}

    def accessor(i: int) -> np.ndarray:
        a = doc["accessors"][i]
        view = doc["bufferViews"][a["bufferView"]]
        assert a["componentType"] == 5126
        n = sizes[a["type"]]
        start = view.get("byteOffset", 0) + a.get("byteOffset", 0)
        arr = np.frombuffer(blob, dtype="<f4", count=a["count"] * n, offset=start)
        return arr.reshape(a["count"], n).astype(np.float64)

    return doc, accessor


@pytest.mark.parametrize("cyclic", [False, True])
def test_write_gltf_reproduces_the_motion(tmp_path: Path, cyclic: bool) -> None:
    mesh_path = tmp_path / "l.obj"
    write_obj(mesh_path, V, F)
    body = vm.Body.from_file(mesh_path)
    q, t = big_rotation_keys()
    scene = vm.Scene()
    v, f = box_mesh(1.0, 1.0, 1.0, center=(5.0, 12.0, 0.0))
    scene.add_obstacle(v, f)
    motion = vm.solve(body, q, t, scene=scene, cyclic=cyclic, method="cmd")
    out = tmp_path / "motion.glb"
    motion.write_gltf(out, scene=scene, ghost_keys=True)
    doc, accessor = read_glb(out)
    anim = doc["animations"][0]
    channels = {c["target"]["path"]: anim["samplers"][c["sampler"]] for c in anim["channels"]}
    times = accessor(channels["translation"]["input"])[:, 0]
    trans = accessor(channels["translation"]["output"])
    rot = accessor(channels["rotation"]["output"])
    n = len(motion)
    assert len(times) == n + (1 if cyclic else 0)
    size = np.ptp(motion.translations, axis=0).max() + 2 * body.mass_properties().bounding_radius
    assert np.max(np.abs(times[:n] - motion.times)) <= 1e-6 * max(1.0, motion.times[-1])
    assert np.max(np.abs(trans[:n] - motion.translations)) <= 1e-6 * size
    wxyz = rot[:, [3, 0, 1, 2]]
    assert same_rotation_error(wxyz[:n], motion.quaternions) <= 1e-6
    assert np.all(np.sum(rot[1:] * rot[:-1], axis=1) >= 0.0)  # sign-continuous
    assert np.allclose(np.linalg.norm(rot, axis=1), 1.0, atol=1e-6)
    if cyclic:
        assert same_rotation_error(wxyz[n], motion.quaternions[0]) <= 1e-6
    names = [node.get("name") for node in doc["nodes"]]
    assert names[0] == "body"
    assert names.count("obstacle 0") == 1
    assert [nm for nm in names if nm.startswith("key ")] == [
        f"key {k}" for k in range(len(motion.key_indices))
    ]
    # Without scene and ghosts: a single node.
    motion.write_gltf(out)
    doc, _ = read_glb(out)
    assert [node["name"] for node in doc["nodes"]] == ["body"]


def test_write_gltf_errors(tmp_path: Path) -> None:
    v, f = box_mesh(1.0, 0.5, 0.25)
    body = vm.Body.from_mesh(v, f)
    q, t = big_rotation_keys()
    motion = vm.solve(body, q, t, method="cmd")
    with pytest.raises(vm.InvalidArgumentError, match="no-such-dir"):
        motion.write_gltf(tmp_path / "no-such-dir" / "m.glb")
    with pytest.raises(TypeError):
        motion.write_gltf(tmp_path / "m.glb", scene=body)
