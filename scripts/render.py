#!/usr/bin/env python3
"""Still pictures of varmotion motions, rendered headlessly (matplotlib, Agg) to PNG.

Each picture shows a motion of a body mesh: the body at a subset of the output poses (the
sweep, light), at the key poses (solid), the obstacles (grey) and the path of the body's
barycenter (the dark line; dots at the keys). Sweep poses closer to an obstacle than the
clearance are drawn red.

Pictures (``--only`` picks some):

- ``cmd_vs_vmd.png``: the built-in five-key example of ``examples/python/quickstart.py``
  (an L-shaped block, energy E2) designed with CMD next to VMD.
- ``pillars.png``: a box moving past two pillars, the unconstrained VMD motion (which runs
  through them) next to an obstacle-avoiding one, each titled with its energy E2. The
  avoiding solve tries the methods of ``--avoid-methods`` in order (default
  ``enclosing_ball,full_shape,auto``) in a scene with ``--clearance``; when none succeeds
  (e.g. a library without obstacle methods answers ``VM_ERR_UNSUPPORTED``), the picture
  shows the unconstrained motion with the obstacles only, and the title and the script's
  output say so.

Usage (from anywhere; needs numpy, matplotlib and the varmotion package: installed,
``PYTHONPATH=bindings/python`` or found next to this script)::

    python scripts/render.py                      # writes docs/images/*.png
    python scripts/render.py --out /tmp/pictures --only pillars
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import sys
import textwrap
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import matplotlib
import numpy as np

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
try:
    import varmotion as vm
except ImportError:
    sys.path.insert(0, str(ROOT / "bindings" / "python"))
    import varmotion as vm

Mesh = Tuple[np.ndarray, np.ndarray]

LIGHT = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])
SWEEP_RGBA = (0.30, 0.50, 0.80, 0.16)
COLLIDING_RGBA = (0.90, 0.20, 0.15, 0.55)
KEY_RGB = (0.95, 0.55, 0.15)
OBSTACLE_RGBA = (0.55, 0.55, 0.55, 0.55)
PATH_RGB = (0.10, 0.10, 0.20)


def load_quickstart() -> Any:
    """The module ``examples/python/quickstart.py`` (its body and keys are the example)."""
    path = ROOT / "examples" / "python" / "quickstart.py"
    spec = importlib.util.spec_from_file_location("varmotion_quickstart", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"render.py: cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def box(center: Sequence[float], size: Sequence[float]) -> Mesh:
    """A closed, outward-oriented box mesh: (vertices (8, 3), triangles (12, 3))."""
    c = np.asarray(center, dtype=float)
    h = np.asarray(size, dtype=float) / 2
    vertices = np.array(
        [
            [
                c[0] + (h[0] if i & 1 else -h[0]),
                c[1] + (h[1] if i & 2 else -h[1]),
                c[2] + (h[2] if i & 4 else -h[2]),
            ]
            for i in range(8)
        ]
    )
    triangles = np.array(
        [
            [0, 2, 1],
            [1, 2, 3],
            [4, 5, 6],
            [5, 7, 6],
            [0, 1, 4],
            [1, 5, 4],
            [2, 6, 3],
            [3, 6, 7],
            [0, 4, 2],
            [2, 4, 6],
            [1, 3, 5],
            [3, 7, 5],
        ]
    )
    return vertices, triangles


def shaded(rgba: Sequence[float], triangles: np.ndarray) -> np.ndarray:
    """Per-triangle RGBA colours: ``rgba`` with Lambert shading (two-sided) from LIGHT."""
    normals = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    lengths[lengths == 0] = 1
    intensity = 0.45 + 0.55 * np.abs(normals @ LIGHT) / lengths
    colours = np.empty((len(triangles), 4))
    colours[:, :3] = np.clip(np.outer(intensity, rgba[:3]), 0, 1)
    colours[:, 3] = rgba[3] if len(rgba) > 3 else 1.0
    return colours


def sweep_indices(motion: Any, count: int) -> List[int]:
    """About ``count`` output-pose indices spread over the motion, keys excluded."""
    keys = {int(k) for k in motion.key_indices}
    picks = np.unique(np.linspace(0, len(motion) - 1, count).round().astype(int))
    return [int(i) for i in picks if int(i) not in keys]


def draw_motion(
    ax: Any,
    mesh: Mesh,
    barycenter: np.ndarray,
    motion: Any,
    obstacles: Sequence[Mesh] = (),
    scene: Optional[Any] = None,
    body: Optional[Any] = None,
    clearance: float = 0.0,
    sweep: int = 24,
) -> np.ndarray:
    """Draws one motion into a 3D axes; returns every drawn point (for common limits)."""
    vertices, faces = mesh
    quaternions, translations = motion.quaternions, motion.translations
    polygons: List[np.ndarray] = []
    colours: List[np.ndarray] = []

    def add(world_vertices: np.ndarray, rgba: Sequence[float]) -> None:
        triangles = world_vertices[faces]
        polygons.extend(triangles)
        colours.extend(shaded(rgba, triangles))

    for i in sweep_indices(motion, sweep):
        world = vm.transform_points(quaternions[i : i + 1], translations[i : i + 1], vertices)[0]
        rgba = SWEEP_RGBA
        if (
            scene is not None
            and body is not None
            and scene.distance(body, quaternions[i], translations[i]) < clearance
        ):
            rgba = COLLIDING_RGBA
        add(world, rgba)
    for i in motion.key_indices:
        world = vm.transform_points(quaternions[i : i + 1], translations[i : i + 1], vertices)[0]
        add(world, (*KEY_RGB, 1.0))
    for obstacle_vertices, obstacle_faces in obstacles:
        triangles = obstacle_vertices[obstacle_faces]
        polygons.extend(triangles)
        colours.extend(shaded(OBSTACLE_RGBA, triangles))

    # Not clipped to the axes: the zoomed 3D view may extend into the figure's margins.
    collection = Poly3DCollection(polygons, facecolors=colours, edgecolors="none", clip_on=False)
    ax.add_collection3d(collection)
    path = vm.transform_points(quaternions, translations, barycenter)
    ax.plot(
        path[:, 0], path[:, 1], path[:, 2], color=PATH_RGB, linewidth=1.4, zorder=10, clip_on=False
    )
    keys = path[motion.key_indices]
    ax.scatter(
        keys[:, 0],
        keys[:, 1],
        keys[:, 2],
        color=PATH_RGB,
        s=10,
        zorder=11,
        depthshade=False,
        clip_on=False,
    )
    return np.concatenate([np.concatenate(polygons).reshape(-1, 3), path])


def frame(
    axes: Sequence[Any], points: np.ndarray, elev: float, azim: float, zoom: float = 1.0
) -> None:
    """Gives the axes the same equal-aspect limits around ``points`` and the same view."""
    low, high = points.min(axis=0), points.max(axis=0)
    centre, half = (low + high) / 2, (high - low) / 2 * 1.02
    for ax in axes:
        ax.set_xlim(centre[0] - half[0], centre[0] + half[0])
        ax.set_ylim(centre[1] - half[1], centre[1] + half[1])
        ax.set_zlim(centre[2] - half[2], centre[2] + half[2])
        ax.set_box_aspect(tuple(2 * half), zoom=zoom)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()


def save(fig: Any, path: Path, dpi: int) -> int:
    """Writes the figure as PNG (palette-quantised when Pillow is there); returns bytes."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, facecolor="white")
    plt.close(fig)
    data = buffer.getvalue()
    try:
        from PIL import Image

        image = Image.open(io.BytesIO(data)).convert("RGB")
        out = io.BytesIO()
        median_cut = getattr(Image, "Quantize", Image).MEDIANCUT  # Image.MEDIANCUT: Pillow < 9.1
        image.quantize(colors=192, method=median_cut).save(out, format="PNG", optimize=True)
        data = out.getvalue()
    except ImportError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return len(data)


def angular_speed(motion: Any) -> Tuple[np.ndarray, np.ndarray]:
    """Midpoint times and the body's angular speed between consecutive output poses."""
    q, t = motion.quaternions, motion.times
    dots = np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=1)), 0.0, 1.0)
    return (t[1:] + t[:-1]) / 2, 2 * np.arccos(dots) / np.diff(t)


def caption(motion: Any) -> str:
    r = motion.report
    return f"E2 {r.energy_final:.3g}, {r.iterations} iterations"


def render_cmd_vs_vmd(out: Path, dpi: int, sweep: int) -> str:
    quickstart = load_quickstart()
    vertices, triangles = quickstart.l_block()
    body = vm.Body.from_mesh(vertices, triangles)
    barycenter = body.mass_properties().barycenter
    turns = [([1, 0, 0], 100), ([0, 1, 0], 110), ([0, 0, 1], 120), ([1, 1, 0], 100)]
    quaternions = [np.array([1.0, 0.0, 0.0, 0.0])]
    for axis, degrees in turns:
        quaternions.append(quickstart.compose(quaternions[-1], quickstart.rotation(axis, degrees)))
    translations = [[0, 0, 0], [3, 1, 0], [5, -2, 1], [8, 0, 3], [10, 2, 0]]

    fig = plt.figure(figsize=(11, 5.0))
    grid = fig.add_gridspec(2, 2, height_ratios=[2.4, 1], hspace=0.0, wspace=0)
    speed_ax = fig.add_subplot(grid[1, :])
    axes, points, parts = [], [], []
    for column, (method, colour) in enumerate((("cmd", "tab:red"), ("vmd", "tab:blue"))):
        motion = vm.solve(body, quaternions, translations, method=method, energy="e2")
        ax = fig.add_subplot(grid[0, column], projection="3d")
        points.append(draw_motion(ax, (vertices, triangles), barycenter, motion, sweep=sweep))
        ax.set_title(f"{method.upper()}: {caption(motion)}", fontsize=11, y=0.95)
        axes.append(ax)
        parts.append(f"{method.upper()} {caption(motion)}")
        times, speed = angular_speed(motion)
        speed_ax.plot(times, speed, color=colour, linewidth=1.3, label=method.upper())
        if column == 0:
            for key_time in motion.key_times:
                speed_ax.axvline(key_time, color="0.8", linewidth=0.8, zorder=0)
    speed_ax.set_xlabel("time (chord length in the body metric); grey lines: keys", fontsize=9)
    speed_ax.set_ylabel("angular speed", fontsize=9)
    speed_ax.tick_params(labelsize=8)
    speed_ax.legend(fontsize=9, loc="upper right", frameon=False)
    speed_ax.set_ylim(bottom=0)
    frame(axes, np.concatenate(points), elev=34, azim=-62, zoom=1.5)
    fig.suptitle(
        "L-shaped block through five keys (orange), energy E2: the same barycenter "
        "path, different rotations",
        fontsize=11,
    )
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.08, top=0.95)
    size = save(fig, out / "cmd_vs_vmd.png", dpi)
    return f"{out / 'cmd_vs_vmd.png'} ({size} bytes): " + "; ".join(parts)


def pillars_scene() -> Tuple[List[Mesh], Mesh, List[np.ndarray], List[List[float]]]:
    """Two pillars in the way of a box's unconstrained motion: obstacles, body, keys."""
    obstacles = [box([-2.0, 1.0, 0.0], [0.6, 0.6, 2.4]), box([2.0, 1.0, 0.0], [0.6, 0.6, 2.4])]
    body_mesh = box([0.0, 0.0, 0.0], [1.2, 0.4, 0.25])
    half_turn_z = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    quaternions = [np.array([1.0, 0.0, 0.0, 0.0]), half_turn_z, np.array([0.0, 0.0, 0.0, 1.0])]
    translations = [[-4.0, 0.0, 0.0], [0.0, 1.6, 0.0], [4.0, 0.0, 0.0]]
    return obstacles, body_mesh, quaternions, translations


def render_pillars(
    out: Path, dpi: int, sweep: int, clearance: float, methods: Sequence[str]
) -> str:
    obstacles, (vertices, triangles), quaternions, translations = pillars_scene()
    body = vm.Body.from_mesh(vertices, triangles)
    barycenter = body.mass_properties().barycenter
    scene = vm.Scene()
    for obstacle in obstacles:
        scene.add_obstacle(*obstacle)

    free = vm.solve(body, quaternions, translations, method="vmd", energy="e2")
    closest = min(scene.distance(body, q, t) for q, t in zip(free.quaternions, free.translations))

    avoiding = None
    failures: Dict[str, str] = {}
    for method in methods:
        try:
            avoiding = vm.solve(
                body,
                quaternions,
                translations,
                scene=scene,
                method=method,
                energy="e2",
                clearance=clearance,
            )
            break
        except vm.VarmotionError as error:
            failures[method] = error.status_name

    verdict = "runs through the pillars" if closest < 0 else "keeps off the pillars"
    panels = [
        (
            f"unconstrained VMD, E2 {free.report.energy_final:.3g}:\n{verdict} "
            f"(min. distance {closest:.2f})",
            free,
        )
    ]
    if avoiding is not None:
        r = avoiding.report
        if r.certified:
            certified = f"certified >= {r.certified_clearance:.2f}"
        else:
            certified = "not certified"
        title = (
            f"{r.method}, E2 {r.energy_final:.3g}, clearance {clearance:g}:\n"
            f"min. distance {r.min_clearance:.2f}, {certified}"
        )
        panels.append((title, avoiding))
    fig = plt.figure(figsize=(11 if avoiding is not None else 6.5, 4.6))
    axes, points = [], []
    for column, (title, motion) in enumerate(panels):
        ax = fig.add_subplot(1, len(panels), column + 1, projection="3d")
        points.append(
            draw_motion(
                ax,
                (vertices, triangles),
                barycenter,
                motion,
                obstacles,
                scene=scene,
                body=body,
                clearance=clearance,
                sweep=sweep,
            )
        )
        ax.set_title(title, fontsize=10)
        axes.append(ax)
    frame(axes, np.concatenate(points), elev=50, azim=-78, zoom=1.45)
    if avoiding is None:
        tried = ", ".join(f"{m}: {s}" for m, s in failures.items())
        note = f"no obstacle-avoiding method available ({tried})"
        fig.suptitle("Box past two pillars (grey); red: closer than the clearance", fontsize=11)
        fig.text(
            0.5, 0.02, "\n".join(textwrap.wrap(note, 90)), ha="center", fontsize=9, color="tab:red"
        )
    else:
        note = (
            f"avoiding motion by {avoiding.report.method} (E2 {avoiding.report.energy_final:.3g}"
            f" vs {free.report.energy_final:.3g} unconstrained)"
        )
        fig.suptitle("Box past two pillars (grey); red: closer than the clearance", fontsize=11)
    fig.subplots_adjust(left=0.02, right=0.98, bottom=0.1, top=0.84, wspace=0)
    size = save(fig, out / "pillars.png", dpi)
    return (
        f"{out / 'pillars.png'} ({size} bytes): unconstrained min. distance {closest:.3f}; {note}"
    )


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--out",
        type=Path,
        default=ROOT / "docs" / "images",
        help="output directory (default: docs/images of the repository)",
    )
    parser.add_argument(
        "--only",
        action="append",
        choices=("cmd_vs_vmd", "pillars"),
        help="render only this picture (repeatable)",
    )
    parser.add_argument("--dpi", type=int, default=110)
    parser.add_argument("--sweep", type=int, default=18, help="sweep poses per motion")
    parser.add_argument("--clearance", type=float, default=0.05)
    parser.add_argument(
        "--avoid-methods",
        default="enclosing_ball,full_shape,auto",
        help="methods tried in order for the obstacle-avoiding motion",
    )
    args = parser.parse_args(argv)
    wanted = args.only or ["cmd_vs_vmd", "pillars"]
    print(f"varmotion {vm.__version__} from {vm.library_path()}")
    if "cmd_vs_vmd" in wanted:
        print(render_cmd_vs_vmd(args.out, args.dpi, args.sweep))
    if "pillars" in wanted:
        methods = [m for m in args.avoid_methods.split(",") if m]
        print(render_pillars(args.out, args.dpi, args.sweep, args.clearance, methods))
    return 0


if __name__ == "__main__":
    sys.exit(main())
