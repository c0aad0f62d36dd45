"""Scene files: varmotion.load_scene against the Rust reader behind the `solve` example.

The command-line example (`cargo run --release --example solve`) is the reference: for the
shipped scenes and for a scene using every option, the Python reader's solve gives the same
poses as the CLI's JSON output; for malformed documents, the same error message.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
from pathlib import Path
from typing import Any, Dict, List, Tuple

import numpy as np
import pytest

import varmotion as vm
from conftest import REPO_ROOT

SCENES = REPO_ROOT / "examples" / "scenes"
SHIPPED = sorted(SCENES.glob("*.json"))


def target_dir() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", REPO_ROOT / "target"))
    return target if target.is_absolute() else REPO_ROOT / target


@pytest.fixture(scope="module")
def cli() -> Path:
    """The release `solve` example (built with cargo when it is not there yet)."""
    binary = target_dir() / "release" / "examples" / "solve"
    if not binary.exists():
        cargo = shutil.which("cargo")
        assert cargo is not None, f"{binary} is missing and cargo is not on PATH to build it"
        subprocess.run(
            [cargo, "build", "--release", "--example", "solve"], cwd=REPO_ROOT, check=True
        )
    return binary


def run_cli(cli: Path, scene: Path, out: Path) -> Tuple[int, str]:
    result = subprocess.run(
        [str(cli), str(scene), "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return result.returncode, result.stderr


def cli_error(cli: Path, scene: Path) -> str:
    """The message of the CLI's `error (kind): message` line for a failing scene."""
    code, stderr = run_cli(cli, scene, scene.with_suffix(".out.json"))
    assert code == 1, f"{scene}: the CLI exited with {code}: {stderr}"
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("error (invalid argument): "), line
    return line[len("error (invalid argument): ") :]


def assert_same_motion(motion: vm.Motion, reference: Dict[str, Any], what: str) -> None:
    q = np.array(reference["quaternions"])
    t = np.array(reference["translations"])
    assert motion.quaternions.shape == q.shape, what
    np.testing.assert_allclose(motion.quaternions, q, rtol=0, atol=1e-12, err_msg=what)
    np.testing.assert_allclose(motion.translations, t, rtol=0, atol=1e-12, err_msg=what)
    np.testing.assert_allclose(motion.times, reference["times"], rtol=0, atol=1e-12)
    assert motion.key_indices.tolist() == reference["key_indices"], what
    assert motion.cyclic == reference["cyclic"], what
    report = reference["report"]
    assert motion.report.method == report["method"].replace("-", "_"), what
    assert motion.report.iterations == report["iterations"], what
    assert motion.report.certified == report["certified"], what
    assert math.isclose(motion.report.energy_final, report["energy_final"], rel_tol=1e-12)


# --- the shipped scenes ---------------------------------------------------------------------


def test_the_four_scenes_are_shipped() -> None:
    assert [p.stem for p in SHIPPED] == ["cyclic", "free_keys", "pillars", "window"]


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scene_parses(path: Path) -> None:
    doc = json.loads(path.read_text())
    s = vm.load_scene(path)
    assert isinstance(s, vm.SceneFile)
    assert s.path == str(path)
    assert s.description == doc["description"]
    assert len(s.scene) == len(doc.get("obstacles", []))
    assert s.quaternions.shape == (len(doc["keys"]), 4)
    assert s.translations.shape == (len(doc["keys"]), 3)
    np.testing.assert_allclose(np.linalg.norm(s.quaternions, axis=1), 1.0, atol=1e-15)
    for key, t in zip(doc["keys"], s.translations):
        assert t.tolist() == key.get("translation", [0, 0, 0])
    assert s.cyclic == doc.get("cyclic", False)
    assert s.clearance == doc.get("clearance", 0.0)
    assert s.samples == doc.get("samples")
    assert s.method == doc.get("method", "auto").replace("-", "_")
    if "time" in doc["keys"][0]:
        expected = [k["time"] for k in doc["keys"]] + (
            [doc["period_end"]] if doc.get("cyclic") else []
        )
        assert s.times is not None and s.times.tolist() == expected
    else:
        assert s.times is None
    # The body is the box the file names: mass = volume, centred at the origin.
    size = doc["body"]["box"]["size"]
    props = s.body.mass_properties()
    assert math.isclose(props.mass, size[0] * size[1] * size[2], rel_tol=1e-12)
    np.testing.assert_allclose(props.barycenter, 0.0, atol=1e-12)


def test_cyclic_scene_values() -> None:
    s = vm.load_scene(SCENES / "cyclic.json")
    assert s.cyclic and s.method == "vmd" and s.energy == "e2"
    assert s.times is not None and s.times.tolist() == [0, 2, 4, 6, 8]
    c, h = math.cos(math.radians(45)), math.sin(math.radians(45))
    np.testing.assert_allclose(s.quaternions[0], [c, 0, 0, h], atol=1e-16)
    np.testing.assert_allclose(s.quaternions[1], [0, 0, 0, 1], atol=1e-16)
    np.testing.assert_allclose(s.quaternions[3], [math.cos(math.pi / 6), 0.5, 0, 0], atol=1e-16)
    assert s.clearance == 0.1 and s.samples == 160
    # The pillar is the box of the file: its centre is 2.5 from the key at x = 3 minus the
    # plank's half width 0.2 along x (the key turns the plank by 90° about z).
    assert math.isclose(s.scene.distance(s.body, s.quaternions[0], s.translations[0]), 2.3)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_scene_solves_like_the_cli(path: Path, cli: Path, tmp_path: Path) -> None:
    """Python's reader and solve against the CLI (Rust reader + solve): the same motion, or
    the same error."""
    out = tmp_path / "motion.json"
    code, stderr = run_cli(cli, path, out)
    s = vm.load_scene(path)
    if code != 0:
        with pytest.raises(vm.VarmotionError) as raised:
            s.solve()
        assert raised.value.message in stderr
        return
    assert_same_motion(s.solve(), json.loads(out.read_text()), path.name)


def test_free_keys_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    out = tmp_path / "free_keys.json"
    code, stderr = run_cli(cli, SCENES / "free_keys.json", out)
    assert code == 0, stderr
    reference = json.loads(out.read_text())
    motion = vm.load_scene(SCENES / "free_keys.json").solve()
    assert len(motion) == 121 and motion.report.method == "vmd"
    assert_same_motion(motion, reference, "free_keys")


def test_pillars_solve_is_certified_and_refines_the_enclosing_ball() -> None:
    s = vm.load_scene(SCENES / "pillars.json")
    motion = s.solve()
    assert motion.report.method == "full_shape" and motion.report.certified
    ball = s.solve(method="enclosing_ball")
    assert motion.report.energy_final < ball.report.energy_final
    assert motion.report.min_clearance >= s.clearance
    free = s.solve(method="vmd", scene=None)
    closest = min(s.scene.distance(s.body, q, t) for q, t in zip(free.quaternions, free.translations))
    assert closest < 0  # the unconstrained motion runs into a pillar


def test_solve_arguments_are_the_solve() -> None:
    s = vm.load_scene(SCENES / "cyclic.json")
    args = s.solve_arguments()
    assert args["body"] is s.body and args["scene"] is s.scene
    assert (args["energy"], args["method"], args["cyclic"]) == ("e2", "vmd", True)
    a, b = vm.solve(**args), s.solve()
    np.testing.assert_array_equal(a.quaternions, b.quaternions)
    with pytest.raises(vm.InvalidArgumentError):
        s.solve(samples=1)  # overrides reach vm.solve


# --- every option, mesh files ---------------------------------------------------------------

OBJ_BOX = """# a 1 x 0.6 x 0.8 box centred at (0, 5, 0)
v -0.5 4.7 -0.4
v 0.5 4.7 -0.4
v 0.5 5.3 -0.4
v -0.5 5.3 -0.4
v -0.5 4.7 0.4
v 0.5 4.7 0.4
v 0.5 5.3 0.4
v -0.5 5.3 0.4
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 2 3 7
f 2 7 6
f 3 4 8
f 3 8 7
f 4 1 5
f 4 5 8
"""


def write(path: Path, doc: Any) -> Path:
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc, indent=1))
    return path


def full_scene(mesh_path: str) -> Dict[str, Any]:
    return {
        "version": 1,
        "description": "every option",
        "body": {
            "box": {
                "size": [1.5, 0.4, 0.3],
                "center": [0.1, -0.2, 0.05],
                "rotation": [2.0, 0.0, 0.0, 0.0],  # normalised for a box
            }
        },
        "obstacles": [
            {
                "box": {
                    "size": [0.5, 0.7, 2],
                    "center": [3, -4, 0],
                    "rotation": {"axis": [1, 2, 3], "radians": 0.7},
                }
            },
            {"mesh": mesh_path},
        ],
        "keys": [
            {"translation": [-2, 0, 0], "rotation": [1, 0, 0, 0], "time": 0},
            {"translation": [0, 1, 0.5], "rotation": {"axis": [0, 1, 1], "degrees": 75}, "time": 1.5},
            {"rotation": {"axis": [1, 0, 0], "radians": -1.1}, "time": 2.5},
            {"translation": [2.5, 0.5, -0.5], "time": 4},
        ],
        "cyclic": False,
        "energy": "Tension",
        "tension_weight": 0.3,
        "method": "VMD",
        "clearance": 0.01,
        "samples": 61,
    }


def test_every_option_equals_the_cli(cli: Path, tmp_path: Path) -> None:
    (tmp_path / "meshes").mkdir()
    write(tmp_path / "meshes" / "block.obj", OBJ_BOX)
    scene_path = write(tmp_path / "scene.json", full_scene("meshes/block.obj"))
    out = tmp_path / "motion.json"
    code, stderr = run_cli(cli, scene_path, out)
    assert code == 0, stderr
    s = vm.load_scene(scene_path)
    assert s.energy == "tension" and s.tension_weight == 0.3 and s.method == "vmd"
    assert s.obstacle_shapes[1] == vm.MeshShape(str(tmp_path / "meshes" / "block.obj"))
    assert s.body_shape == vm.BoxShape((1.5, 0.4, 0.3), (0.1, -0.2, 0.05), (2.0, 0, 0, 0))
    assert s.translations[2].tolist() == [0, 0, 0]
    assert s.times is not None and s.times.tolist() == [0, 1.5, 2.5, 4]
    assert_same_motion(s.solve(), json.loads(out.read_text()), "every option")
    # The mesh obstacle is the OBJ box, read relative to the scene file.
    nearest = s.scene.point_distance([0, 7, 0])
    assert nearest.obstacle == 1 and math.isclose(nearest.signed_distance, 7 - 5.3)


def test_mesh_body_relative_to_the_scene_file(tmp_path: Path) -> None:
    write(tmp_path / "block.obj", OBJ_BOX)
    doc = {"body": {"mesh": "block.obj"}, "keys": [{}, {"translation": [1, 0, 0]}]}
    sub = tmp_path / "sub"
    sub.mkdir()
    shutil.copy(tmp_path / "block.obj", sub / "block.obj")
    for where in (tmp_path, sub):
        s = vm.load_scene(write(where / "scene.json", doc))
        props = s.body.mass_properties()
        assert math.isclose(props.mass, 1 * 0.6 * 0.8, rel_tol=1e-12)
        np.testing.assert_allclose(props.barycenter, [0, 5, 0], atol=1e-12)
    # Relative to the working directory when the scene path is relative.
    cwd = os.getcwd()
    try:
        os.chdir(sub)
        assert vm.load_scene("scene.json").body_shape == vm.MeshShape("block.obj")
    finally:
        os.chdir(cwd)


def test_mesh_errors_name_the_scene_and_the_shape(tmp_path: Path) -> None:
    open_mesh = "\n".join(OBJ_BOX.splitlines()[:-2]) + "\n"  # two triangles missing
    write(tmp_path / "open.obj", open_mesh)
    body_doc = {"body": {"mesh": "open.obj"}, "keys": [{}, {"translation": [1, 0, 0]}]}
    with pytest.raises(vm.InvalidMeshError) as raised:
        vm.load_scene(write(tmp_path / "a.json", body_doc))
    assert raised.value.message.startswith(f"{tmp_path / 'a.json'}: body: ")
    assert "open.obj" in raised.value.message
    obstacle_doc = dict(body_doc, body={"box": {"size": [1, 1, 1]}})
    obstacle_doc["obstacles"] = [{"box": {"size": [1, 1, 1], "center": [5, 0, 0]}}, {"mesh": "open.obj"}]
    with pytest.raises(vm.InvalidMeshError) as raised:
        vm.load_scene(write(tmp_path / "b.json", obstacle_doc))
    assert raised.value.message.startswith(f"{tmp_path / 'b.json'}: obstacles[1]: ")
    obstacle_doc["obstacles"][1] = {"mesh": "missing.stl"}
    with pytest.raises(vm.InvalidArgumentError) as raised:
        vm.load_scene(write(tmp_path / "c.json", obstacle_doc))
    assert "obstacles[1]" in raised.value.message and "missing.stl" in raised.value.message


# --- errors: the same messages as the Rust reader -------------------------------------------

TWO_KEYS = [{"translation": [0, 0, 0]}, {"translation": [3, 0, 0]}]
TIMED = [{"time": 0}, {"translation": [3, 0, 0], "time": 1}]
GOOD: Dict[str, Any] = {"body": {"box": {"size": [2, 0.5, 0.25]}}, "keys": TWO_KEYS}


def bad(**changes: Any) -> Dict[str, Any]:
    doc = json.loads(json.dumps(GOOD))
    for key, value in changes.items():
        if value is None:
            doc.pop(key, None)
        else:
            doc[key] = value
    return doc


# (name, document, expected message after "FILE: "): compared with the CLI as well.
ERRORS: List[Tuple[str, Any, str]] = [
    ("unknown top key", bad(energi="e2"), '(top level): unknown key "energi"'),
    ("unknown keys sorted", bad(zeta=1, alpha=2), '(top level): unknown key "alpha"'),
    ("not an object", [1, 2], "(top level): expected an object"),
    ("version", bad(version=2), "version: 2 is not supported"),
    ("version float", bad(version=1.0), "version: 1.0 is not supported"),
    ("description", bad(description=3), "description: expected a string"),
    ("no body", bad(body=None), '(top level): "body" is missing'),
    ("body both", bad(body={"box": {"size": [1, 1, 1]}, "mesh": "a.stl"}), 'body: give exactly one of "mesh" and "box"'),
    ("body mesh type", bad(body={"mesh": 3}), "body.mesh: expected a file path"),
    ("box key", bad(body={"box": {"size": [1, 1, 1], "centre": [0, 0, 0]}}), 'body.box: unknown key "centre" (allowed: size, center, rotation)'),
    ("box size missing", bad(body={"box": {}}), 'body.box: a box needs "size"'),
    ("box size", bad(body={"box": {"size": [1, 0, 1]}}), "body.box.size[1]: must be positive"),
    ("box size short", bad(body={"box": {"size": [1.5, 2e-7]}}), "body.box.size: expected an array of 3 numbers, got [1.5,2e-7]"),
    ("box size value", bad(body={"box": {"size": [1, "2", 1]}}), 'body.box.size[1]: expected a number, got "2"'),
    ("box size bool", bad(body={"box": {"size": [1, True, 1]}}), "body.box.size[1]: expected a number, got true"),
    ("obstacles type", bad(obstacles={"box": {}}), "obstacles: expected an array"),
    ("obstacle", bad(obstacles=[{"box": {"size": [1, 1, 1]}}, {"sphere": 1}]), 'obstacles[1]: unknown key "sphere" (allowed: mesh, box)'),
    ("cyclic", bad(cyclic="yes"), "cyclic: expected true or false"),
    ("keys missing", bad(keys=None), "keys: expected an array of key poses"),
    ("one key", bad(keys=[{}]), "keys: 1 given, a motion needs at least 2"),
    ("key key", bad(keys=[{}, {"position": [1, 0, 0]}]), 'keys[1]: unknown key "position" (allowed: translation, rotation, time)'),
    ("translation", bad(keys=[{}, {"translation": [1, 2]}]), "keys[1].translation: expected an array of 3 numbers, got [1,2]"),
    ("rotation type", bad(keys=[{}, {"rotation": 90}]), "keys[1].rotation: expected an object"),
    ("quaternion", bad(keys=[{}, {"rotation": [1, 0, 0]}]), "keys[1].rotation: expected an array of 4 numbers, got [1,0,0]"),
    ("quaternion norm", bad(keys=[{}, {"rotation": [2, 0, 0, 0]}]), "keys[1].rotation: expected a unit quaternion (norm 1 within 1e-6), got [2,0,0,0]"),
    ("quaternion norm float", bad(keys=[{}, {"rotation": [0.5, 0.5, 0.5, 0.4]}]), "keys[1].rotation: expected a unit quaternion (norm 1 within 1e-6), got [0.5,0.5,0.5,0.4]"),
    ("axis missing", bad(keys=[{}, {"rotation": {"degrees": 90}}]), 'keys[1].rotation: an axis-angle rotation needs "axis"'),
    ("angle both", bad(keys=[{}, {"rotation": {"axis": [0, 0, 1], "degrees": 90, "radians": 1}}]), 'keys[1].rotation: give exactly one of "degrees" and "radians"'),
    ("angle none", bad(keys=[{}, {"rotation": {"axis": [0, 0, 1]}}]), 'keys[1].rotation: give exactly one of "degrees" and "radians"'),
    ("axis zero", bad(keys=[{}, {"rotation": {"axis": [0, 0, 0], "degrees": 90}}]), "keys[1].rotation.axis: the axis is zero"),
    ("angle key", bad(keys=[{}, {"rotation": {"axis": [0, 0, 1], "deg": 90}}]), 'keys[1].rotation: unknown key "deg" (allowed: axis, degrees, radians)'),
    ("time", bad(keys=[{"time": "0"}, {"time": 1}]), 'keys[0].time: expected a number, got "0"'),
    ("some times", bad(keys=[{"time": 0}, {"translation": [1, 0, 0]}, {"translation": [2, 0, 0]}]), 'keys: 1 of 3 keys have a "time": give all or none'),
    ("period_end without times", bad(period_end=2), "period_end: only used when the keys have times"),
    ("period_end open", bad(keys=TIMED, period_end=2), 'period_end: only used with "cyclic": true'),
    ("period_end missing", bad(keys=TIMED, cyclic=True), 'period_end: a cyclic motion with key times needs "period_end" (when it is back at key 0)'),
    ("period_end type", bad(keys=TIMED, cyclic=True, period_end=[2]), "period_end: expected a number, got [2]"),
    ("energy", bad(energy="e4"), 'energy: "e4" is not one of "e1", "e2", "e3", "tension"'),
    ("energy type", bad(energy=2), "energy: expected a string"),
    ("tension weight missing", bad(energy="tension"), 'energy: "tension" needs "tension_weight"'),
    ("weight without tension", bad(energy="e2", tension_weight=1), 'tension_weight: only used with "energy": "tension"'),
    ("weight alone", bad(tension_weight=1), 'tension_weight: only used with "energy": "tension"'),
    ("weight type", bad(energy="tension", tension_weight="1"), 'tension_weight: expected a number, got "1"'),
    ("weight negative", bad(energy="tension", tension_weight=-2.5), "tension_weight: must be non-negative"),
    ("method", bad(method="rrt"), 'method: method "rrt" is not one of "auto", "cmd", "vmd", "enclosing-ball", "full-shape"'),
    ("method type", bad(method=["vmd"]), "method: expected a string"),
    ("clearance", bad(clearance=-0.5), "clearance: must be non-negative"),
    ("clearance type", bad(clearance={"m": 1e-5, "a": 1.5e16}), 'clearance: expected a number, got {"a":1.5e+16,"m":0.00001}'),
    ("number forms", bad(clearance=[5e20, 1.25e-7, 5e-300, -3e16, 1e-5, 2.5e-5, 1e15, -0.0, 10**18]), "clearance: expected a number, got [5e+20,1.25e-7,5e-300,-3e+16,0.00001,0.000025,1000000000000000.0,-0.0,1000000000000000000]"),
    ("samples", bad(samples=1), "samples: expected an integer ≥ 2, got 1"),
    ("samples float", bad(samples=50.0), "samples: expected an integer ≥ 2, got 50.0"),
    ("samples negative", bad(samples=-3), "samples: expected an integer ≥ 2, got -3"),
    # Keys repeated within an object (serde_json and json.loads keep the last one): the first
    # repeat in document order, by its JSON path.
    ("duplicate top key", '{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {"translation": [1, 0, 0]}], "energy": "e3", "energy": "e2"}', 'energy: duplicate key "energy": a key may appear only once in an object'),
    ("duplicate key time", '{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {"time": 1, "time": 2}]}', 'keys[1].time: duplicate key "time": a key may appear only once in an object'),
    ("duplicate escaped", '{"body": {"box": {"size": [1, 1, 1], "s\\u0069ze": [2, 2, 2]}}, "keys": []}', 'body.box.size: duplicate key "size": a key may appear only once in an object'),
    ("duplicate first in order", '{"body": {"box": {"size": [1, 1, 1]}}, "obstacles": [{"box": {"size": [1, 1, 1], "center": [3, 0, 0], "center": [4, 0, 0]}}], "samples": 9, "samples": 11}', 'obstacles[0].box.center: duplicate key "center": a key may appear only once in an object'),
]


@pytest.mark.parametrize("name, doc, expected", ERRORS, ids=[e[0] for e in ERRORS])
def test_error_messages(name: str, doc: Any, expected: str, tmp_path: Path) -> None:
    path = write(tmp_path / "bad.json", doc)
    with pytest.raises(vm.InvalidArgumentError) as raised:
        vm.load_scene(path)
    message = raised.value.message
    assert message.startswith(f"{path}: {expected}"), message
    assert raised.value.status_name == "VM_ERR_INVALID_ARGUMENT"


def test_error_messages_equal_the_rust_reader(cli: Path, tmp_path: Path) -> None:
    """The Python messages are the Rust reader's, word for word (as the CLI prints them)."""
    for i, (name, doc, _) in enumerate(ERRORS):
        path = write(tmp_path / f"bad{i}.json", doc)
        with pytest.raises(vm.InvalidArgumentError) as raised:
            vm.load_scene(path)
        assert raised.value.message == cli_error(cli, path), name


def test_axes_whose_squares_overflow_or_underflow_give_unit_quaternions(tmp_path: Path) -> None:
    c45 = math.cos(math.pi / 4)
    for axis, want in [
        ([1e300, 0, 0], [c45, c45, 0, 0]),
        ([0, 0, 1e-170], [c45, 0, 0, c45]),
        ([0, 5e-324, 0], [c45, 0, c45, 0]),
    ]:
        doc = bad(keys=[{}, {"translation": [1, 0, 0], "rotation": {"axis": axis, "degrees": 90}}])
        q = vm.load_scene(write(tmp_path / "axis.json", doc)).quaternions[1]
        assert np.allclose(q, want, rtol=0, atol=1e-15), (axis, q)


@pytest.mark.parametrize(
    "text",
    [
        '{"body": {"box": {"size": [1, 1, 1]}}, "keys": [{}, {}],}',
        '{"body": {"box": {"size": [1, NaN, 1]}}, "keys": [{}, {}]}',
        '{"body": {"box": {"size": [1, 1e999, 1]}}, "keys": [{}, {}]}',
        "",
    ],
    ids=["trailing comma", "NaN", "overflow", "empty"],
)
def test_invalid_json(text: str, cli: Path, tmp_path: Path) -> None:
    path = write(tmp_path / "broken.json", text)
    with pytest.raises(vm.InvalidArgumentError) as raised:
        vm.load_scene(path)
    assert raised.value.message.startswith(f"{path}: ")
    assert "invalid JSON" in raised.value.message
    assert "invalid JSON" in cli_error(cli, path)  # the Rust reader refuses it too


def test_unreadable_file(tmp_path: Path) -> None:
    with pytest.raises(vm.InvalidArgumentError, match="cannot read the file"):
        vm.load_scene(tmp_path / "nothing.json")


def test_parse_scene_from_a_string() -> None:
    s = vm.parse_scene(json.dumps(GOOD), "inline.json")
    assert s.path == "inline.json" and s.times is None and s.samples is None
    assert (s.energy, s.method, s.clearance, s.cyclic) == ("e2", "auto", 0.0, False)
    with pytest.raises(vm.InvalidArgumentError, match=r"inline.json: keys\[1\]: "):
        vm.parse_scene(json.dumps(bad(keys=[{}, {"pose": 1}])), "inline.json")


def test_endless_and_oversized_scene_files_raise_limit_errors(tmp_path: Path) -> None:
    """A scene file linked to /dev/zero was read without end; files over the 64 MiB of
    VM_MAX_SCENE_FILE_BYTES are refused, with the Rust reader's message."""
    from varmotion._scenefile import MAX_SCENE_FILE_BYTES

    assert MAX_SCENE_FILE_BYTES == 64 << 20
    big = tmp_path / "big.json"
    with open(big, "wb") as f:
        f.truncate(MAX_SCENE_FILE_BYTES + 1)  # sparse: nothing is written or read
    paths = [big]
    if os.path.exists("/dev/zero"):
        (tmp_path / "zero.json").symlink_to("/dev/zero")
        paths.append(tmp_path / "zero.json")
    for path in paths:
        with pytest.raises(vm.LimitError) as raised:
            vm.load_scene(path)
        assert raised.value.message == (
            f"{path}: the file is larger than the limit of {MAX_SCENE_FILE_BYTES} bytes "
            "(VM_MAX_SCENE_FILE_BYTES)"
        )
    # A mesh file the scene names is read by the library, with its own limit (1 GiB).
    if os.path.exists("/dev/zero"):
        (tmp_path / "zero.obj").symlink_to("/dev/zero")
        doc = {"body": {"mesh": "zero.obj"}, "keys": TWO_KEYS}
        with pytest.raises(vm.LimitError) as raised:
            vm.load_scene(write(tmp_path / "scene.json", doc))
        assert raised.value.message.startswith(f"{tmp_path / 'scene.json'}: body: ")
        assert "1073741824" in raised.value.message


SOLVE_BODY = {"box": {"size": [1, 0.5, 0.25]}}
# (name, document, error class, expected message after "FILE: "): solve-stage errors name the
# scene file and the JSON path they concern, as the Rust reader (the CLI) does.
SOLVE_ERRORS: List[Tuple[str, Dict[str, Any], Any, str]] = [
    (
        "key collision",
        {
            "body": SOLVE_BODY,
            "obstacles": [{"box": {"size": [1, 1, 1], "center": [5, 0, 0]}}, {"box": {"size": [1, 1, 1]}}],
            "keys": [{"translation": [-3, 0, 0]}, {}, {"translation": [3, 0, 0]}],
        },
        vm.KeyCollisionError,
        "keys[1]: key 1 penetrates obstacle 1",
    ),
    (
        "times",
        {"body": SOLVE_BODY, "keys": [{"time": 0}, {"translation": [1, 0, 0], "time": 1}, {"translation": [2, 0, 0], "time": 1}]},
        vm.InvalidArgumentError,
        "keys[2].time: key_times must increase strictly",
    ),
    (
        "period end",
        {"body": SOLVE_BODY, "cyclic": True, "period_end": 1, "keys": [{"time": 0}, {"translation": [1, 0, 0], "time": 1}, {"translation": [2, 0, 0], "time": 2}]},
        vm.InvalidArgumentError,
        "period_end: key_times must increase strictly",
    ),
    (
        "same pose",
        {"body": SOLVE_BODY, "keys": [{}, {"translation": [1, 0, 0]}, {"translation": [1, 0, 0]}]},
        vm.InvalidArgumentError,
        "keys[2]: keys 1 and 2 are the same pose",
    ),
    (
        "samples",
        {"body": SOLVE_BODY, "samples": 3, "keys": [{}, {"translation": [1, 0, 0]}, {"translation": [2, 0, 0]}, {"translation": [3, 0, 0]}]},
        vm.InvalidArgumentError,
        "samples: sample_count = 3 is too small",
    ),
    (
        "cmd through a wall",
        {"body": SOLVE_BODY, "method": "cmd", "obstacles": [{"box": {"size": [0.5, 3, 3]}}], "keys": [{"translation": [-3, 0, 0]}, {"translation": [3, 0, 0]}]},
        vm.InfeasibleError,
        "obstacles[0]: the unconstrained CMD motion comes to signed distance",
    ),
    (
        "e3 with two keys",
        {"body": SOLVE_BODY, "energy": "e3", "keys": [{}, {"translation": [1, 0, 0]}]},
        vm.InvalidArgumentError,
        "2 keys are too few for this energy",
    ),
]


@pytest.mark.parametrize("name, doc, error, expected", SOLVE_ERRORS, ids=[e[0] for e in SOLVE_ERRORS])
def test_solve_errors_name_the_scene_and_the_json_path(
    name: str, doc: Dict[str, Any], error: Any, expected: str, cli: Path, tmp_path: Path
) -> None:
    path = write(tmp_path / "fails.json", doc)
    with pytest.raises(error) as raised:
        vm.load_scene(path).solve()
    message = raised.value.message
    assert message.startswith(f"{path}: {expected}"), message
    # Word for word the CLI's (the Rust reader's) message.
    code, stderr = run_cli(cli, path, tmp_path / "fails.out.json")
    assert code == 1, stderr
    line = stderr.strip().splitlines()[-1]
    assert line.split("): ", 1)[1] == message


def test_confine_meshes_refuses_paths_leaving_the_scene_directory(cli: Path, tmp_path: Path) -> None:
    """Scene files may name any mesh file; ``confine_meshes=True`` (the C library's
    VM_SCENE_FILE_CONFINE_MESHES, the CLI's --confine-meshes) refuses absolute paths, ``..``
    and links leading out of the scene's directory, with the Rust reader's messages."""
    root = tmp_path / "upload"
    (root / "sub").mkdir(parents=True)
    write(root / "sub" / "part.obj", OBJ_BOX)
    write(tmp_path / "outside.obj", OBJ_BOX)
    (root / "escape.obj").symlink_to("../outside.obj")
    (root / "inside.obj").symlink_to("sub/part.obj")
    part = str((root / "sub" / "part.obj").resolve())
    refused = [
        (part, "is absolute"),
        ("../outside.obj", 'has a ".." component'),
        ("sub/../sub/part.obj", 'has a ".." component'),
        ("escape.obj", "outside the scene file's directory"),
    ]
    for mesh, why in refused:
        for at, doc in [
            ("body.mesh", {"body": {"mesh": mesh}, "keys": TWO_KEYS}),
            ("obstacles[0].mesh", {"body": {"box": {"size": [1, 1, 1]}}, "obstacles": [{"mesh": mesh}], "keys": [{"translation": [0, -9, 0]}, {"translation": [3, -9, 0]}]}),
        ]:
            path = write(root / "scene.json", doc)
            with pytest.raises(vm.InvalidArgumentError) as raised:
                vm.load_scene(path, confine_meshes=True)
            message = raised.value.message
            assert message.startswith(f"{path}: {at}: ") and why in message, message
            assert mesh in message, message
            # The Rust reader's message, word for word.
            code, stderr = run_cli_with(cli, path, tmp_path / "out.json", "--confine-meshes")
            assert code == 1 and stderr.strip().splitlines()[-1] == f"error (invalid argument): {message}"
            with pytest.raises(vm.InvalidArgumentError):
                vm.parse_scene(path.read_text(), path, confine_meshes=True)
            # Not confined: read as before.
            assert len(vm.load_scene(path).scene) == len(doc.get("obstacles", []))
    escape = vm.MeshShape(str(root / "escape.obj"))
    with pytest.raises(vm.InvalidArgumentError, match=str((tmp_path / "outside.obj").resolve())):
        vm.load_scene(write(root / "scene.json", {"body": {"mesh": "escape.obj"}, "keys": TWO_KEYS}), confine_meshes=True)
    assert vm.load_scene(root / "scene.json").body_shape == escape
    # Allowed: relative paths into a subdirectory, a link that stays inside.
    for mesh in ["sub/part.obj", "./sub/part.obj", "inside.obj"]:
        path = write(root / "scene.json", {"body": {"mesh": mesh}, "keys": TWO_KEYS})
        s = vm.load_scene(path, confine_meshes=True)
        assert math.isclose(s.body.mass_properties().mass, 1 * 0.6 * 0.8, rel_tol=1e-12)
        assert run_cli_with(cli, path, tmp_path / "out.json", "--confine-meshes")[0] == 0


def run_cli_with(cli: Path, scene: Path, out: Path, *options: str) -> Tuple[int, str]:
    result = subprocess.run(
        [str(cli), str(scene), "--out", str(out), "--quiet", *options],
        capture_output=True,
        text=True,
        timeout=300,
    )
    return result.returncode, result.stderr
