#!/usr/bin/env python3
"""Still pictures of varmotion motions, rendered headlessly (matplotlib, Agg) to PNG.

Each picture shows a motion of a body mesh: the body at a subset of the output poses (the
sweep, light), at the key poses (solid), the obstacles (grey) and the path of the body's
barycenter (the dark line; dots at the keys). Sweep poses closer to an obstacle than the
clearance are drawn red.

Pictures (``--only`` picks some):

- ``cmd_vs_vmd.png``: the built-in five-key example of ``examples/python/quickstart.py``
  (an L-shaped block, energy E2) designed with CMD next to VMD.
- ``pillars.png``: the shipped scene ``examples/scenes/pillars.json`` (a plank through a row
  of pillars) seen from above (the motions are planar): the unconstrained VMD motion, which
  hits the middle pillar, next to the scene's own solve (method ``auto``: the enclosing-ball
  motion refined by the full-shape method, certified), each titled with its energy E2 and
  closest distance.
- ``cyclic.png``: the shipped scene ``examples/scenes/cyclic.json`` (a closed motion with
  key times around a pillar), in perspective and from above, with the body's distance to
  the pillar over the period.

The scenes are read with :func:`varmotion.load_scene` and solved as the ``solve`` example
solves them (the same motion). ``examples/scenes/window.json`` is not drawn.

Usage (from anywhere; needs numpy, matplotlib and the varmotion package: installed,
``PYTHONPATH=bindings/python`` or found next to this script)::

    python scripts/render.py                      # writes docs/images/*.png
    python scripts/render.py --out /tmp/pictures --only pillars --only cyclic
"""

from __future__ import annotations

import argparse
import importlib.util
import io
import sys
from pathlib import Path
from typing import Any, List, Optional, Sequence, Tuple

import matplotlib
import numpy as np

matplotlib.use("Agg")  # headless; must precede pyplot
import matplotlib.pyplot as plt  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "examples" / "scenes"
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
# Seen from above (2D), footprints overlap less than sweeps in 3D: stronger colours.
PLAN_SWEEP_RGBA = (0.30, 0.50, 0.80, 0.22)
PLAN_COLLIDING_RGBA = (0.90, 0.20, 0.15, 0.8)


def load_quickstart() -> Any:
    """The module ``examples/python/quickstart.py`` (its body and keys are the example)."""
    path = ROOT / "examples" / "python" / "quickstart.py"
    spec = importlib.util.spec_from_file_location("varmotion_quickstart", path)
    if spec is None or spec.loader is None:
        raise SystemExit(f"render.py: cannot load {path}")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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


def scene_meshes(scene_file: Any) -> Tuple[Mesh, List[Mesh]]:
    """The body mesh (body coordinates) and the obstacle meshes of a scene file; the shipped
    scenes use inline boxes (a mesh file would need a mesh reader here)."""

    def mesh(shape: Any, what: str) -> Mesh:
        if not isinstance(shape, vm.BoxShape):
            raise SystemExit(f"render.py: {scene_file.path}: {what}: only boxes are drawn")
        return shape.mesh()

    obstacles = [mesh(o, f"obstacles[{i}]") for i, o in enumerate(scene_file.obstacle_shapes)]
    return mesh(scene_file.body_shape, "body"), obstacles


def closest_distance(scene_file: Any, motion: Any) -> float:
    """The smallest signed distance between the body and the obstacles at the output poses."""
    return min(
        scene_file.scene.distance(scene_file.body, q, t)
        for q, t in zip(motion.quaternions, motion.translations)
    )


def energy_text(energy: float) -> str:
    """An energy for a title; round-off of a motion that is exactly zero prints as 0."""
    return "0" if abs(energy) < 1e-12 else f"{energy:.3g}"


def obstacle_title(motion: Any, clearance: float) -> str:
    r = motion.report
    certified = (
        f"certified >= {r.certified_clearance:.3f}"
        if r.certified and r.certified_clearance is not None
        else ("certified" if r.certified else "not certified")
    )
    return (
        f"{r.method}, E2 {energy_text(r.energy_final)}, clearance {clearance:g}:\n"
        f"min. distance {r.min_clearance:.3f}, {certified}"
    )


def hull(points: np.ndarray) -> np.ndarray:
    """The convex hull (counter-clockwise) of 2D points (Andrew's monotone chain)."""
    pts = sorted(set(map(tuple, np.round(points, 12))))
    if len(pts) < 3:
        return np.array(pts)

    def half(sequence: Sequence[Tuple[float, float]]) -> List[Tuple[float, float]]:
        chain: List[Tuple[float, float]] = []
        for p in sequence:
            while len(chain) >= 2:
                (ax, ay), (bx, by) = chain[-2], chain[-1]
                if (bx - ax) * (p[1] - ay) - (by - ay) * (p[0] - ax) > 0:
                    break
                chain.pop()
            chain.append(p)
        return chain

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def draw_plan(
    ax: Any,
    mesh: Mesh,
    barycenter: np.ndarray,
    motion: Any,
    obstacles: Sequence[Mesh],
    scene: Any,
    body: Any,
    clearance: float,
    sweep: int,
) -> None:
    """Draws one motion seen from above (its footprints in the xy plane) into 2D axes."""
    from matplotlib.patches import Polygon

    vertices = mesh[0]
    quaternions, translations = motion.quaternions, motion.translations

    def footprint(i: int) -> np.ndarray:
        world = vm.transform_points(quaternions[i : i + 1], translations[i : i + 1], vertices)[0]
        return hull(world[:, :2])

    for obstacle_vertices, _ in obstacles:
        # Above the body's footprints: a pillar inside a red footprint stays visible.
        ax.add_patch(
            Polygon(hull(obstacle_vertices[:, :2]), facecolor=OBSTACLE_RGBA[:3], zorder=3.5)
        )
    for i in sweep_indices(motion, sweep):
        near = scene.distance(body, quaternions[i], translations[i]) < clearance
        ax.add_patch(
            Polygon(
                footprint(i),
                facecolor=PLAN_COLLIDING_RGBA if near else PLAN_SWEEP_RGBA,
                edgecolor=(0.2, 0.35, 0.6, 0.35) if not near else (0.6, 0.1, 0.1, 0.6),
                linewidth=0.6,
                zorder=3 if near else 2,
            )
        )
    for i in motion.key_indices:
        ax.add_patch(Polygon(footprint(int(i)), facecolor=KEY_RGB, edgecolor="0.25", zorder=4))
    path = vm.transform_points(quaternions, translations, barycenter)
    ax.plot(path[:, 0], path[:, 1], color=PATH_RGB, linewidth=1.4, zorder=5)


def render_pillars(out: Path, dpi: int, sweep: int) -> str:
    """``examples/scenes/pillars.json`` seen from above: the unconstrained VMD motion next to
    the solve of the file (method auto: the enclosing-ball motion refined by the full-shape
    method, certified)."""
    from matplotlib.patches import Patch

    path = SCENES / "pillars.json"
    s = vm.load_scene(path)
    mesh, obstacles = scene_meshes(s)
    barycenter = s.body.mass_properties().barycenter
    free = s.solve(method="vmd", scene=None)
    closest = closest_distance(s, free)
    avoiding = s.solve()
    verdict = "hits the middle pillar" if closest < 0 else "keeps off the pillars"
    panels = [
        (
            f"unconstrained VMD, E2 {energy_text(free.report.energy_final)} (straight, even "
            f"speed):\n"
            f"{verdict} (min. distance {closest:.2f})",
            free,
        ),
        (obstacle_title(avoiding, s.clearance), avoiding),
    ]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharey=True)
    for ax, (title, motion) in zip(axes, panels):
        draw_plan(ax, mesh, barycenter, motion, obstacles, s.scene, s.body, s.clearance, sweep)
        ax.set_title(title, fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlim(-5.4, 5.4)
        ax.set_ylim(-3.7, 3.7)
        ax.set_xlabel("x", fontsize=9)
        ax.tick_params(labelsize=8)
    axes[0].set_ylabel("y", fontsize=9)
    legend = [
        Patch(facecolor=KEY_RGB, edgecolor="0.25", label="key poses"),
        Patch(facecolor=PLAN_SWEEP_RGBA, edgecolor=(0.2, 0.35, 0.6, 0.35), label="output poses"),
        Patch(facecolor=PLAN_COLLIDING_RGBA, label=f"closer than {s.clearance:g}"),
        Patch(facecolor=OBSTACLE_RGBA[:3], label="pillars"),
        plt.Line2D([], [], color=PATH_RGB, linewidth=1.4, label="barycenter path"),
    ]
    fig.legend(handles=legend, loc="lower center", ncol=5, fontsize=9, frameon=False)
    fig.suptitle(
        "examples/scenes/pillars.json from above: a 2 x 0.5 x 0.25 plank past a row of pillars "
        "3 m apart (the outer two, at y = ±6, are off the picture)",
        fontsize=10.5,
    )
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.2, top=0.83, wspace=0.06)
    size = save(fig, out / "pillars.png", dpi)
    r = avoiding.report
    return (
        f"{out / 'pillars.png'} ({size} bytes): unconstrained VMD E2 "
        f"{free.report.energy_final:.4g}, min. distance {closest:.3f}; {r.method} E2 "
        f"{r.energy_final:.4g}, min. distance {r.min_clearance:.4f}, certified {r.certified}"
    )


def render_cyclic(out: Path, dpi: int, sweep: int) -> str:
    """``examples/scenes/cyclic.json``: the closed motion around the pillar, in perspective and
    from above, with the body's distance to the pillar over the period."""
    path = SCENES / "cyclic.json"
    s = vm.load_scene(path)
    (vertices, triangles), obstacles = scene_meshes(s)
    barycenter = s.body.mass_properties().barycenter
    motion = s.solve()
    r = motion.report
    fig = plt.figure(figsize=(11, 5.0))
    grid = fig.add_gridspec(2, 2, height_ratios=[2.6, 1], hspace=0.05, wspace=0)
    views = (("perspective", 28, -60, 1.3), ("from above", 90, -90, 0.95))
    for column, (name, elev, azim, zoom) in enumerate(views):
        ax = fig.add_subplot(grid[0, column], projection="3d")
        points = draw_motion(
            ax,
            (vertices, triangles),
            barycenter,
            motion,
            obstacles,
            scene=s.scene,
            body=s.body,
            clearance=s.clearance,
            sweep=sweep,
        )
        frame([ax], points, elev=elev, azim=azim, zoom=zoom)
        if elev == 90:
            # Label the keys with their times, outside the circle of the path.
            centres = vm.transform_points(
                motion.quaternions[motion.key_indices],
                motion.translations[motion.key_indices],
                barycenter,
            )
            end = motion.time_range[1]
            for k, (centre, time) in enumerate(zip(centres, motion.key_times)):
                label = f"key {k}\nt = {time:g}" + (f", {end:g}" if k == 0 else "")
                if abs(centre[0]) >= abs(centre[1]):  # left or right: outside the circle
                    position = centre[:2] * (1 + 1.25 / max(float(np.linalg.norm(centre[:2])), 1e-9))
                    align = "center"
                else:  # top or bottom: beside the plank
                    position, align = centre[:2] + [0.9, 0.0], "left"
                ax.text(
                    position[0],
                    position[1],
                    0.0,
                    label,
                    fontsize=8,
                    ha=align,
                    va="center",
                    zorder=12,
                )
        ax.text2D(0.5, 0.02, name, transform=ax.transAxes, ha="center", fontsize=10)
    distances = [s.scene.distance(s.body, q, t) for q, t in zip(motion.quaternions, motion.translations)]
    ax = fig.add_subplot(grid[1, :])
    ax.plot(motion.times, distances, color=PATH_RGB, linewidth=1.3, label="distance to the pillar")
    ax.axhline(s.clearance, color="tab:red", linewidth=1.0, label=f"clearance {s.clearance:g}")
    for key_time in motion.key_times:
        ax.axvline(key_time, color="0.8", linewidth=0.8, zorder=0)
    ax.axvline(motion.time_range[1], color="0.8", linewidth=0.8, zorder=0)
    ax.set_xlabel("time (grey lines: keys 0 to 3, and key 0 again at the period's end)", fontsize=9)
    ax.set_ylabel("distance", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.set_xlim(*motion.time_range)
    ax.tick_params(labelsize=8)
    ax.legend(fontsize=8, loc="lower right", frameon=False)
    fig.suptitle(
        f"examples/scenes/cyclic.json: a closed {r.method.upper()} motion through four keys "
        f"(orange) around a pillar, E2 {r.energy_final:.3g}, min. distance "
        f"{min(distances):.2f}",
        fontsize=11,
    )
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.09, top=0.93)
    size = save(fig, out / "cyclic.png", dpi)
    return (
        f"{out / 'cyclic.png'} ({size} bytes): {r.method} E2 {r.energy_final:.4g}, "
        f"{len(motion)} poses, min. distance {min(distances):.4f} (report "
        f"{r.min_clearance:.4f}), clearance {s.clearance:g}"
    )


#: The pictures, by name (``--only``); each is written as NAME.png.
PICTURES = ("cmd_vs_vmd", "pillars", "cyclic")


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
        choices=PICTURES,
        help="render only this picture (repeatable)",
    )
    parser.add_argument("--dpi", type=int, default=110)
    parser.add_argument("--sweep", type=int, default=18, help="sweep poses per motion")
    args = parser.parse_args(argv)
    wanted = args.only or list(PICTURES)
    print(f"varmotion {vm.__version__} from {vm.library_path()}")
    if "cmd_vs_vmd" in wanted:
        print(render_cmd_vs_vmd(args.out, args.dpi, args.sweep))
    if "pillars" in wanted:
        print(render_pillars(args.out, args.dpi, args.sweep))
    if "cyclic" in wanted:
        print(render_cyclic(args.out, args.dpi, args.sweep))
    return 0


if __name__ == "__main__":
    sys.exit(main())
