"""JSON scene files (``docs/scene-format.md``): :func:`load_scene` and :class:`SceneFile`.

A scene file holds the moving body, the obstacles, the key poses and the solve settings of
one motion-design problem; ``cargo run --release --example solve -- SCENE.json`` solves it
from the command line, :func:`load_scene` reads it here::

    import varmotion as vm

    scene_file = vm.load_scene("examples/scenes/pillars.json")
    motion = scene_file.solve()               # vm.solve(**scene_file.solve_arguments())
    scene_file.body, scene_file.scene         # the Body and the Scene of obstacles
    scene_file.quaternions, scene_file.translations, scene_file.times   # the keys

The reader checks the document exactly like the library's Rust reader
(``varmotion::io::scene_file``): the same keys, defaults, checks and messages. Unknown keys
are errors (a misspelt option is never silently ignored) and every message names the file and
the JSON path of the value at fault, e.g. ``pillars.json: keys[1].translation: expected an
array of 3 numbers, got [1,2]``.
"""

from __future__ import annotations

import json
import math
import os
import stat
from dataclasses import dataclass
from typing import Any, Dict, List, Optional, Sequence, Tuple, Type, Union, cast

import numpy as np

from ._body import Body
from ._errors import VM_ERR_INVALID_ARGUMENT, VM_ERR_LIMIT, VarmotionError
from ._lib import make_error
from ._motion import Motion
from ._paths import PathLike
from ._scene import Scene

__all__ = ["BoxShape", "MeshShape", "SceneFile", "load_scene", "parse_scene"]

#: The scene format version this reader understands (``"version": 1``).
SCENE_FORMAT_VERSION = 1

#: Largest scene file :func:`load_scene` reads, in bytes (64 MiB, the C header's
#: ``VM_MAX_SCENE_FILE_BYTES``): larger ones, and endless ones such as a link to
#: ``/dev/zero``, raise :class:`~varmotion.LimitError`.
MAX_SCENE_FILE_BYTES = 64 << 20

_TOP_KEYS = (
    "version",
    "description",
    "body",
    "obstacles",
    "keys",
    "period_end",
    "cyclic",
    "energy",
    "tension_weight",
    "method",
    "clearance",
    "samples",
)
# Scene-file method names and the names :func:`varmotion.solve` takes for them.
_METHODS = {
    "auto": "auto",
    "cmd": "cmd",
    "vmd": "vmd",
    "enclosing-ball": "enclosing_ball",
    "full-shape": "full_shape",
}
_ENERGIES = ("e1", "e2", "e3", "tension")
# mypy types a class whose ``__init__`` is ``NoReturn`` as that function; its factories are
# what this module calls.
_BODY = cast(Type[Body], Body)
# The triangles of a box's eight corners (corner i has +x when bit 0 of i is set, +y for
# bit 1, +z for bit 2): closed and outward-oriented, in the Rust reader's order.
_BOX_TRIANGLES = np.array(
    [
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
    ],
    dtype=np.uint32,
)


@dataclass(frozen=True)
class BoxShape:
    """An inline box of a scene file (``{"box": {...}}``).

    Attributes:
        size: edge lengths along the box's own axes (positive).
        center: its centre (body coordinates for the body, world coordinates for obstacles).
        rotation: the rotation of its axes, a quaternion (w, x, y, z) as given (normalised
            when the mesh is built).
    """

    size: Tuple[float, float, float]
    center: Tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: Tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    def mesh(self) -> Tuple[np.ndarray, np.ndarray]:
        """The closed, outward-oriented triangle mesh: ``(vertices (8, 3), triangles (12, 3))``,
        computed in the same order of operations as the Rust reader (the same bits)."""
        w, x, y, z = self.rotation
        # nalgebra stores (x, y, z, w) and sums the squares in that order.
        norm = math.sqrt(x * x + y * y + z * z + w * w)
        w, x, y, z = w / norm, x / norm, y / norm, z / norm
        h = [s / 2.0 for s in self.size]
        vertices = []
        for i in range(8):
            p = (
                h[0] if i & 1 else -h[0],
                h[1] if i & 2 else -h[1],
                h[2] if i & 4 else -h[2],
            )
            # q * p as nalgebra computes it: t = 2 (v × p); q p = w t + v × t + p.
            t = _cross((x, y, z), p)
            t = (t[0] * 2.0, t[1] * 2.0, t[2] * 2.0)
            c = _cross((x, y, z), t)
            vertices.append(
                [t[k] * w + c[k] + p[k] + self.center[k] for k in range(3)]
            )
        return np.array(vertices, dtype=np.float64), _BOX_TRIANGLES.copy()


@dataclass(frozen=True)
class MeshShape:
    """A mesh file of a scene file (``{"mesh": "path"}``): OBJ, STL or PLY.

    Attributes:
        path: the file, resolved against the scene file's directory when it was relative.
    """

    path: str


Shape = Union[BoxShape, MeshShape]


def _cross(a: Sequence[float], b: Sequence[float]) -> Tuple[float, float, float]:
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


@dataclass(eq=False)
class SceneFile:
    """A scene file read by :func:`load_scene`: the body, the obstacles, the keys and the
    settings, ready for :func:`varmotion.solve`.

    Attributes:
        path: the file as given (it names the file in messages).
        description: the file's free text, or ``None``.
        body: the moving :class:`~varmotion.Body`.
        scene: the obstacles as a :class:`~varmotion.Scene` (ids 0, 1, ... in file order;
            empty when the file has none).
        body_shape: where the body came from (:class:`BoxShape` or :class:`MeshShape`).
        obstacle_shapes: the obstacles' shapes, in order.
        quaternions: ``(k, 4)`` key rotations (w, x, y, z), as the file gives them (norm 1
            within 1e-6, checked by the reader).
        translations: ``(k, 3)`` key translations.
        times: ``None`` (chord-length times) or the key times, with ``period_end`` appended
            for a cyclic motion (as :func:`varmotion.solve` takes them).
        cyclic: the motion is closed.
        energy: ``"e1"``, ``"e2"``, ``"e3"`` or ``"tension"``.
        tension_weight: the weight w of ``"tension"`` (``None`` for the other energies).
        method: the :func:`varmotion.solve` name of the file's method (``"auto"``,
            ``"cmd"``, ``"vmd"``, ``"enclosing_ball"``, ``"full_shape"``).
        clearance: the margin kept from the obstacles.
        samples: the number of output poses, or ``None`` for the library's default.
    """

    path: str
    description: Optional[str]
    body: Body
    scene: Scene
    body_shape: Shape
    obstacle_shapes: List[Shape]
    quaternions: np.ndarray
    translations: np.ndarray
    times: Optional[np.ndarray]
    cyclic: bool
    energy: str
    tension_weight: Optional[float]
    method: str
    clearance: float
    samples: Optional[int]

    def solve_arguments(self) -> Dict[str, Any]:
        """The keyword arguments of :func:`varmotion.solve` for this scene: ``body``,
        ``quaternions``, ``translations``, ``times``, ``scene``, ``energy``,
        ``tension_weight``, ``method``, ``cyclic``, ``samples``, ``clearance``."""
        return {
            "body": self.body,
            "quaternions": self.quaternions,
            "translations": self.translations,
            "times": self.times,
            "scene": self.scene,
            "energy": self.energy,
            "tension_weight": 0.0 if self.tension_weight is None else self.tension_weight,
            "method": self.method,
            "cyclic": self.cyclic,
            "samples": self.samples,
            "clearance": self.clearance,
        }

    def solve(self, **overrides: Any) -> Motion:
        """Solves the scene as the command line does: :func:`varmotion.solve` with
        :meth:`solve_arguments`, updated by ``overrides`` (e.g. ``method="vmd"``,
        ``progress=callback``). Raises what :func:`varmotion.solve` raises, with the scene
        file's path and, where the error concerns a key, the key times, the sample count or
        an obstacle, its JSON path in front (as the Rust reader):
        ``pillars.json: keys[2]: key 2 penetrates obstacle 1: ...``."""
        from ._solve import solve

        arguments = self.solve_arguments()
        arguments.update(overrides)
        try:
            return solve(**arguments)
        except VarmotionError as exc:
            at = self.solve_error_path(exc.message)
            prefix = self.path if at is None else f"{self.path}: {at}"
            raise _prefixed(exc, prefix) from None

    def solve_error_path(self, message: str) -> Optional[str]:
        """The JSON path an error message of the solve concerns (the Rust reader's
        ``SceneFile::solve_error_path``): ``keys[i]`` for a key (``keys i and j`` name the
        second), ``keys[i].time`` or ``period_end`` for key times, ``samples`` for the sample
        count, ``obstacles[i]`` for an obstacle when no key is named; ``None`` otherwise."""
        nk = len(self.quaternions)

        def time_of(i: int) -> Optional[str]:
            if self.times is None:
                return f"keys[{i}]" if i < nk else None
            if i == nk and self.cyclic:
                return "period_end"
            return f"keys[{i}].time" if i < nk else None

        if message.startswith("sample_count"):
            return "samples"
        i = _index_after(message, "but key_times[")
        if i is not None:
            return time_of(i)
        rest = _word_at(message, "keys ")
        if rest is not None:
            _, found, after = rest.partition(" and ")
            j = _leading_index(after) if found else None
            if j is not None:
                return f"keys[{j}]" if j < nk else None
        i = _index_after(message, "key interval ")
        if i is not None:
            return time_of(i + 1)
        i = _index_after(message, "key ")
        if i is not None:
            return f"keys[{i}]" if i < nk else None
        i = _index_after(message, "obstacle ")
        if i is not None:
            return f"obstacles[{i}]" if i < len(self.obstacle_shapes) else None
        return None


def _word_at(message: str, word: str) -> Optional[str]:
    """The text after the first occurrence of ``word`` that starts a word."""
    start = 0
    while True:
        at = message.find(word, start)
        if at < 0:
            return None
        if at == 0 or not (message[at - 1].isalnum() or message[at - 1] == "_"):
            return message[at + len(word) :]
        start = at + len(word)


def _leading_index(text: str) -> Optional[int]:
    digits = ""
    for c in text:
        if not "0" <= c <= "9":
            break
        digits += c
    return int(digits) if digits else None


def _index_after(message: str, word: str) -> Optional[int]:
    rest = _word_at(message, word)
    return None if rest is None else _leading_index(rest)


def _confinement_lexical(raw: str) -> Optional[str]:
    """Why a mesh path of a confined scene file is refused by its form alone (the Rust
    reader's rules), or ``None``."""
    if os.path.isabs(raw):
        return "is absolute"
    if ".." in raw.split("/"):
        return 'has a ".." component'
    return None


def _outside(directory: str, joined: str) -> Optional[str]:
    """The message when the existing file ``joined`` resolves (following links) outside the
    scene file's ``directory``; ``None`` when it lies inside or does not exist."""
    if not os.path.exists(joined):
        return None
    root = os.path.realpath(directory or ".")
    resolved = os.path.realpath(joined)
    if resolved == root or resolved.startswith(root.rstrip("/") + "/"):
        return None
    return (
        f"the mesh path {joined} resolves to {resolved}, outside the scene file's directory "
        f"{root} (mesh paths are confined to it)"
    )


class _Context:
    """Error messages naming the file and the JSON path (``keys[2].rotation``)."""

    def __init__(self, file: str, confine_meshes: bool = False) -> None:
        self.file = file
        self.confine_meshes = confine_meshes

    def err(self, at: str, message: str) -> VarmotionError:
        return make_error(VM_ERR_INVALID_ARGUMENT, f"{self.file}: {at}: {message}")

    def object(self, value: Any, at: str, allowed: Sequence[str]) -> Dict[str, Any]:
        if not isinstance(value, dict):
            raise self.err(at, "expected an object")
        # The Rust reader's objects are sorted maps: it names the first unknown key in
        # sorted order.
        for key in sorted(value):
            if key not in allowed:
                raise self.err(at, f'unknown key "{key}" (allowed: {", ".join(allowed)})')
        return value

    def number(self, value: Any, at: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.err(at, f"expected a number, got {_show(value)}")
        x = float(value)
        if not math.isfinite(x):
            raise self.err(at, "not finite")
        return x

    def vec(self, value: Any, n: int, at: str) -> List[float]:
        if not isinstance(value, list) or len(value) != n:
            raise self.err(at, f"expected an array of {n} numbers, got {_show(value)}")
        return [self.number(x, f"{at}[{i}]") for i, x in enumerate(value)]

    def rotation(self, value: Any, at: str) -> List[float]:
        """A key's rotation: a quaternion of norm 1 within 1e-6 (as written) or axis-angle."""
        q = self.any_rotation(value, at)
        w, x, y, z = q
        if not abs(math.sqrt(w * w + x * x + y * y + z * z) - 1.0) <= 1e-6:
            raise self.err(
                at, f"expected a unit quaternion (norm 1 within 1e-6), got {_show(value)}"
            )
        return q

    def any_rotation(self, value: Any, at: str) -> List[float]:
        """A rotation, but a quaternion of any norm (a box's is normalised for its mesh)."""
        if isinstance(value, list):
            return self.vec(value, 4, at)
        m = self.object(value, at, ("axis", "degrees", "radians"))
        if "axis" not in m:
            raise self.err(at, 'an axis-angle rotation needs "axis"')
        axis = self.vec(m["axis"], 3, f"{at}.axis")
        if "degrees" in m and "radians" not in m:
            angle = math.radians(self.number(m["degrees"], f"{at}.degrees"))
        elif "radians" in m and "degrees" not in m:
            angle = self.number(m["radians"], f"{at}.radians")
        else:
            raise self.err(at, 'give exactly one of "degrees" and "radians"')
        x, y, z = axis
        norm = math.sqrt(x * x + y * y + z * z)
        if not 1e-150 <= norm <= 1e150:
            # Squares that overflow or underflow: scale the axis first, as the Rust reader.
            m = max(abs(x), abs(y), abs(z))
            if not m > 0.0:
                raise self.err(f"{at}.axis", "the axis is zero")
            x, y, z = x / m, y / m, z / m
            norm = math.sqrt(x * x + y * y + z * z)
        s, c = math.sin(angle / 2.0), math.cos(angle / 2.0)
        return [c, x / norm * s, y / norm * s, z / norm * s]

    def shape(self, value: Any, at: str, directory: str) -> Shape:
        m = self.object(value, at, ("mesh", "box"))
        if "mesh" in m and "box" not in m:
            p = m["mesh"]
            if not isinstance(p, str):
                raise self.err(f"{at}.mesh", "expected a file path")
            joined = os.path.join(directory, p)
            if self.confine_meshes:
                why = _confinement_lexical(p)
                if why is not None:
                    raise self.err(
                        f"{at}.mesh",
                        f'the mesh path "{p}" {why}; mesh paths are confined to the scene '
                        "file's directory",
                    )
                outside = _outside(directory, joined)
                if outside is not None:
                    raise self.err(f"{at}.mesh", outside)
            return MeshShape(joined)
        if "box" in m and "mesh" not in m:
            at = f"{at}.box"
            b = self.object(m["box"], at, ("size", "center", "rotation"))
            if "size" not in b:
                raise self.err(at, 'a box needs "size"')
            size = self.vec(b["size"], 3, f"{at}.size")
            for i, s in enumerate(size):
                if not s > 0.0:
                    raise self.err(f"{at}.size[{i}]", "must be positive")
            center = self.vec(b["center"], 3, f"{at}.center") if "center" in b else [0.0] * 3
            rotation = (
                self.any_rotation(b["rotation"], f"{at}.rotation")
                if "rotation" in b
                else [1.0, 0.0, 0.0, 0.0]
            )
            return BoxShape(
                size=(size[0], size[1], size[2]),
                center=(center[0], center[1], center[2]),
                rotation=(rotation[0], rotation[1], rotation[2], rotation[3]),
            )
        raise self.err(at, 'give exactly one of "mesh" and "box"')


def _show(value: Any) -> str:
    """A JSON value as the Rust reader's messages print it (serde_json's compact form:
    object keys sorted, floats in the shortest round-trip form of serde_json's ``zmij``)."""
    if isinstance(value, dict):
        items = (f"{_show(k)}:{_show(value[k])}" for k in sorted(value))
        return "{" + ",".join(items) + "}"
    if isinstance(value, list):
        return "[" + ",".join(_show(v) for v in value) + "]"
    if isinstance(value, float):
        return _float_text(value)
    return json.dumps(value, ensure_ascii=False)


def _float_text(x: float) -> str:
    """``x`` as serde_json writes it: plain decimals for 1e-5 <= |x| < 1e16, otherwise
    ``1.5e-7``, ``1e+20`` (Python's ``repr`` has the same digits)."""
    text = repr(x)
    if "e" not in text:
        return text
    mantissa, exponent = text.split("e")
    sign = "-" if mantissa.startswith("-") else ""
    digits = mantissa.lstrip("-").replace(".", "")
    e = int(exponent)
    if -5 < e + 1 <= 0:
        return f"{sign}0.{'0' * -(e + 1)}{digits}"
    return f"{sign}{digits[0]}{'.' + digits[1:] if len(digits) > 1 else ''}e{e:+d}"


def _ascii_lower(text: str) -> str:
    return "".join(chr(ord(c) + 32) if "A" <= c <= "Z" else c for c in text)


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not JSON")


def _finite_float(text: str) -> float:
    x = float(text)
    if not math.isfinite(x):
        raise ValueError(f"number out of range: {text}")
    return x


def _integer(text: str) -> Union[int, float]:
    # Like serde_json: integers beyond 64 bits become doubles (an error when they overflow).
    n = int(text)
    return n if -(2**63) <= n < 2**64 else _finite_float(text)


class _Pairs(list):  # type: ignore[type-arg]
    """A JSON object as its (key, value) pairs in document order, repeated keys kept."""


def _objects(value: Any, path: str, ctx: "_Context") -> Any:
    """The decoded document with its objects as dicts, refusing the first key repeated
    within an object in document order (as the Rust reader finds it) with its JSON path."""
    if isinstance(value, _Pairs):
        out: Dict[str, Any] = {}
        for key, item in value:
            at = f"{path}.{key}" if path else key
            if key in out:
                raise ctx.err(
                    at, f'duplicate key "{key}": a key may appear only once in an object'
                )
            out[key] = _objects(item, at, ctx)
        return out
    if isinstance(value, list):
        return [_objects(item, f"{path}[{i}]", ctx) for i, item in enumerate(value)]
    return value


def _decode(text: str, file: str) -> Any:
    """Strict JSON: no ``NaN``/``Infinity``, no number that overflows a double and no key
    repeated within an object (the Rust reader rejects all three)."""
    try:
        pairs = json.loads(
            text,
            object_pairs_hook=_Pairs,
            parse_constant=_reject_constant,
            parse_float=_finite_float,
            parse_int=_integer,
        )
    except json.JSONDecodeError as exc:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{file}: line {exc.lineno}, column {exc.colno}: invalid JSON: {exc.msg}",
        ) from None
    except ValueError as exc:
        raise make_error(VM_ERR_INVALID_ARGUMENT, f"{file}: invalid JSON: {exc}") from None
    return _objects(pairs, "", _Context(file))


def _parse(text: str, path: PathLike, confine_meshes: bool = False) -> Dict[str, Any]:
    """Checks a scene document; returns the fields of a :class:`SceneFile` except the body
    and the scene (which need the meshes)."""
    file = os.fspath(path)
    ctx = _Context(file, confine_meshes)
    directory = os.path.dirname(file)
    top = ctx.object(_decode(text, file), "(top level)", _TOP_KEYS)
    if "version" in top:
        v = top["version"]
        if isinstance(v, bool) or not isinstance(v, int) or v != SCENE_FORMAT_VERSION:
            raise ctx.err(
                "version",
                f"{_show(v)} is not supported (this library reads version "
                f"{SCENE_FORMAT_VERSION})",
            )
    description = top.get("description")
    if "description" in top and not isinstance(description, str):
        raise ctx.err("description", "expected a string")
    if "body" not in top:
        raise ctx.err("(top level)", '"body" is missing')
    body_shape = ctx.shape(top["body"], "body", directory)
    obstacle_shapes: List[Shape] = []
    if "obstacles" in top:
        obstacles = top["obstacles"]
        if not isinstance(obstacles, list):
            raise ctx.err("obstacles", "expected an array")
        for i, o in enumerate(obstacles):
            obstacle_shapes.append(ctx.shape(o, f"obstacles[{i}]", directory))
    cyclic = top.get("cyclic", False)
    if not isinstance(cyclic, bool):
        raise ctx.err("cyclic", "expected true or false")
    keys = top.get("keys")
    if not isinstance(keys, list):
        raise ctx.err("keys", "expected an array of key poses")
    if len(keys) < 2:
        raise ctx.err("keys", f"{len(keys)} given, a motion needs at least 2")
    quaternions, translations, times = [], [], []
    for i, k in enumerate(keys):
        at = f"keys[{i}]"
        m = ctx.object(k, at, ("translation", "rotation", "time"))
        translations.append(
            ctx.vec(m["translation"], 3, f"{at}.translation") if "translation" in m else [0.0] * 3
        )
        quaternions.append(
            ctx.rotation(m["rotation"], f"{at}.rotation")
            if "rotation" in m
            else [1.0, 0.0, 0.0, 0.0]
        )
        if "time" in m:
            times.append(ctx.number(m["time"], f"{at}.time"))
    period_end = ctx.number(top["period_end"], "period_end") if "period_end" in top else None
    key_times: Optional[List[float]]
    if not times:
        if period_end is not None:
            raise ctx.err("period_end", "only used when the keys have times")
        key_times = None
    elif len(times) != len(keys):
        raise ctx.err(
            "keys", f'{len(times)} of {len(keys)} keys have a "time": give all or none'
        )
    else:
        if cyclic and period_end is not None:
            times.append(period_end)
        elif cyclic:
            raise ctx.err(
                "period_end",
                'a cyclic motion with key times needs "period_end" (when it is back at key 0)',
            )
        elif period_end is not None:
            raise ctx.err("period_end", 'only used with "cyclic": true')
        key_times = times
    weight = ctx.number(top["tension_weight"], "tension_weight") if "tension_weight" in top else None
    if weight is not None and weight < 0.0:
        raise ctx.err("tension_weight", "must be non-negative")
    if "energy" not in top:
        if weight is not None:
            raise ctx.err("tension_weight", 'only used with "energy": "tension"')
        energy = "e2"
    else:
        name = top["energy"]
        if not isinstance(name, str):
            raise ctx.err("energy", "expected a string")
        energy = _ascii_lower(name)
        if energy not in _ENERGIES:
            raise ctx.err(
                "energy", f'"{name}" is not one of "e1", "e2", "e3", "tension"'
            )
        if energy == "tension" and weight is None:
            raise ctx.err("energy", '"tension" needs "tension_weight"')
        if energy != "tension" and weight is not None:
            raise ctx.err("tension_weight", 'only used with "energy": "tension"')
    method = "auto"
    if "method" in top:
        name = top["method"]
        if not isinstance(name, str):
            raise ctx.err("method", "expected a string")
        key = _ascii_lower(name).replace("_", "-")
        if key not in _METHODS:
            raise ctx.err(
                "method",
                f'method "{name}" is not one of "auto", "cmd", "vmd", "enclosing-ball", '
                f'"full-shape"',
            )
        method = _METHODS[key]
    clearance = 0.0
    if "clearance" in top:
        clearance = ctx.number(top["clearance"], "clearance")
        if clearance < 0.0:
            raise ctx.err("clearance", "must be non-negative")
    samples: Optional[int] = None
    if "samples" in top:
        n = top["samples"]
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n < 2**64:
            raise ctx.err("samples", f"expected an integer ≥ 2, got {_show(n)}")
        samples = n
    return {
        "path": file,
        "confine_meshes": confine_meshes,
        "description": description,
        "body_shape": body_shape,
        "obstacle_shapes": obstacle_shapes,
        "quaternions": np.array(quaternions, dtype=np.float64),
        "translations": np.array(translations, dtype=np.float64),
        "times": None if key_times is None else np.array(key_times, dtype=np.float64),
        "cyclic": cyclic,
        "energy": energy,
        "tension_weight": weight,
        "method": method,
        "clearance": clearance,
        "samples": samples,
    }


def _prefixed(exc: VarmotionError, prefix: str) -> VarmotionError:
    return make_error(exc.status, f"{prefix}: {exc.message}")


def _mesh_file(shape: MeshShape, file: str, confine_meshes: bool) -> str:
    """The mesh file of a shape, checked again just before it is read in a confined scene
    file (the Rust reader checks where it leads then too)."""
    if confine_meshes:
        outside = _outside(os.path.dirname(file), shape.path)
        if outside is not None:
            raise make_error(VM_ERR_INVALID_ARGUMENT, outside)
    return shape.path


def _build(fields: Dict[str, Any]) -> SceneFile:
    file = fields["path"]
    confine_meshes = fields.pop("confine_meshes")
    shape = fields["body_shape"]
    try:
        if isinstance(shape, MeshShape):
            body = _BODY.from_file(_mesh_file(shape, file, confine_meshes))
        else:
            body = _BODY.from_mesh(*shape.mesh())
    except VarmotionError as exc:
        raise _prefixed(exc, f"{file}: body") from None
    scene = Scene()
    for i, obstacle in enumerate(fields["obstacle_shapes"]):
        try:
            if isinstance(obstacle, MeshShape):
                scene.add_obstacle_file(_mesh_file(obstacle, file, confine_meshes))
            else:
                scene.add_obstacle(*obstacle.mesh())
        except VarmotionError as exc:
            raise _prefixed(exc, f"{file}: obstacles[{i}]") from None
    return SceneFile(body=body, scene=scene, **fields)


def parse_scene(
    text: str, path: PathLike = "(scene)", *, confine_meshes: bool = False
) -> SceneFile:
    """:func:`load_scene` for a document in a string; ``path`` names it in messages and
    anchors relative mesh paths (its directory; with ``confine_meshes`` they must stay in
    it)."""
    return _build(_parse(text, path, confine_meshes))


def load_scene(path: PathLike, *, confine_meshes: bool = False) -> SceneFile:
    """Reads a JSON scene file (format: ``docs/scene-format.md``) and builds its body and
    obstacles (reading the mesh files it names, relative to the scene file's directory).

    A scene file may name any mesh file the process can read (absolute paths, ``..``,
    links). ``confine_meshes=True`` (for scene files from elsewhere, e.g. uploaded to a
    service) refuses a mesh path that is absolute, has a ``..`` component or resolves,
    following symbolic links, to a file outside the scene file's directory
    (:class:`~varmotion.InvalidArgumentError` naming its JSON path and the mesh path; the C
    library's ``VM_SCENE_FILE_CONFINE_MESHES``).

    Returns:
        A :class:`SceneFile`; ``load_scene(path).solve()`` solves it like
        ``cargo run --release --example solve -- path`` does (the same motion).

    Raises:
        InvalidArgumentError: an unreadable file, invalid JSON, an unknown key, a value of
            the wrong type or out of range, a missing required value (the message names the
            file and the JSON path, e.g. ``scene.json: keys[1].rotation.axis: the axis is
            zero``); a mesh file that cannot be read.
        InvalidMeshError: an invalid body or obstacle mesh (the message names the file and
            ``body`` or ``obstacles[i]``).
        LimitError: a scene file over :data:`MAX_SCENE_FILE_BYTES` or a mesh file over the
            library's ``VM_MAX_MESH_FILE_BYTES`` (1 GiB), also endless ones (a link to
            ``/dev/zero``).
    """
    file = os.fspath(path)
    return parse_scene(_read_scene_text(file), file, confine_meshes=confine_meshes)


def _read_scene_text(file: str) -> str:
    """The UTF-8 text of a scene file of at most :data:`MAX_SCENE_FILE_BYTES` bytes (read
    up to one byte more when the file has no size, so an endless one stops), with the Rust
    reader's messages."""
    too_large = make_error(
        VM_ERR_LIMIT,
        f"{file}: the file is larger than the limit of {MAX_SCENE_FILE_BYTES} bytes "
        "(VM_MAX_SCENE_FILE_BYTES)",
    )
    try:
        with open(file, "rb") as handle:
            info = os.fstat(handle.fileno())
            if stat.S_ISREG(info.st_mode) and info.st_size > MAX_SCENE_FILE_BYTES:
                raise too_large
            data = handle.read(MAX_SCENE_FILE_BYTES + 1)
    except OSError as exc:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT, f"{file}: cannot read the file: {exc}"
        ) from None
    if len(data) > MAX_SCENE_FILE_BYTES:
        raise too_large
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise make_error(
            VM_ERR_INVALID_ARGUMENT,
            f"{file}: cannot read the file: it is not valid UTF-8 ({exc})",
        ) from None
