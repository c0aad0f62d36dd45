#!/usr/bin/env python3
"""Renders the pictures of scripts/render.py into a temporary directory and checks them.

Checks, for each PNG: it opens, is at least 600 x 400 pixels and at most 200 KB, is not
blank (over 5% of the pixels are not white), and shows the key poses' orange. pillars.png
shows the pillars' grey and the red of output poses closer than the clearance; cyclic.png
the pillar's grey and no such red in its 3D views.

And the shipped scenes do what their pictures claim (read with varmotion.load_scene, as
render.py reads them): in examples/scenes/pillars.json the key poses keep the clearance, the
unconstrained VMD motion runs into a pillar (negative signed distance at some output pose),
and the scene's own solve (method auto) is the certified enclosing-ball motion, which keeps
the clearance at every output pose; in examples/scenes/cyclic.json the closed VMD motion
keeps the clearance at every output pose and is back at key 0 at the period's end.

    python tests/render/check.py          (needs numpy, matplotlib, Pillow and varmotion)
"""

from __future__ import annotations

import importlib.util
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("render", ROOT / "scripts" / "render.py")
assert spec is not None and spec.loader is not None
render = importlib.util.module_from_spec(spec)
spec.loader.exec_module(render)
vm = render.vm

MAX_BYTES = 200_000


def fraction_near(pixels: np.ndarray, rgb: tuple, tolerance: float = 40.0) -> float:
    """Share of the pixels whose colour, scaled so that its brightest channel is 1, is within
    ``tolerance``/255 per channel of ``rgb`` scaled the same way (shading only scales)."""
    target = np.asarray(rgb[:3], dtype=float)
    target = target / target.max()
    p = pixels.astype(float)
    brightest = p.max(axis=2, keepdims=True)
    brightest[brightest == 0] = 1
    close = np.all(np.abs(p / brightest - target) * 255 < tolerance, axis=2)
    return float(close.mean())


def grey_fraction(pixels: np.ndarray) -> float:
    """Share of mid-grey pixels (the obstacles; text and lines are darker or thinner)."""
    spread = pixels.max(axis=2).astype(int) - pixels.min(axis=2)
    level = pixels.mean(axis=2)
    return float(((spread < 8) & (level > 100) & (level < 200)).mean())


def check_picture(path: Path) -> np.ndarray:
    size = path.stat().st_size
    assert size <= MAX_BYTES, f"{path.name}: {size} bytes"
    image = Image.open(path)
    image.load()
    pixels = np.asarray(image.convert("RGB"))
    height, width = pixels.shape[:2]
    assert width >= 600 and height >= 400, f"{path.name}: only {width} x {height}"
    drawn = float(np.any(pixels < 245, axis=2).mean())
    assert drawn > 0.05, f"{path.name}: {drawn:.1%} of the pixels drawn"
    orange = fraction_near(pixels, render.KEY_RGB)
    assert orange > 0.002, f"{path.name}: key poses' orange on {orange:.2%} of the pixels"
    print(
        f"{path.name}: {width} x {height}, {size} bytes, {drawn:.0%} drawn, "
        f"key orange {orange:.1%}",
        end="",
    )
    return pixels


def check_pictures(out: Path) -> None:
    assert render.main(["--out", str(out)]) == 0
    assert sorted(p.name for p in out.glob("*.png")) == sorted(
        f"{name}.png" for name in render.PICTURES
    )
    check_picture(out / "cmd_vs_vmd.png")
    print()

    pixels = check_picture(out / "pillars.png")
    grey = grey_fraction(pixels)
    red = fraction_near(pixels, render.PLAN_COLLIDING_RGBA[:3], tolerance=60)
    assert grey > 0.002, f"pillars.png: obstacle grey on {grey:.2%} of the pixels"
    assert red > 0.002, f"pillars.png: colliding red on {red:.2%} of the pixels"
    print(f", pillar grey {grey:.2%}, colliding red {red:.2%}")

    pixels = check_picture(out / "cyclic.png")
    views = pixels[: int(pixels.shape[0] * 0.6)]  # the 3D views (the plot is below)
    grey = grey_fraction(views)
    red = fraction_near(views, render.COLLIDING_RGBA[:3], tolerance=60)
    assert grey > 0.002, f"cyclic.png: obstacle grey on {grey:.2%} of the 3D views"
    assert red < 0.0002, f"cyclic.png: colliding red on {red:.2%} of the 3D views"
    print(f", pillar grey {grey:.2%} and colliding red {red:.3%} of the 3D views")


def distances(s: Any, motion: Any) -> np.ndarray:
    return np.array(
        [s.scene.distance(s.body, q, t) for q, t in zip(motion.quaternions, motion.translations)]
    )


def check_scenes() -> None:
    s = vm.load_scene(render.SCENES / "pillars.json")
    keys = [s.scene.distance(s.body, q, t) for q, t in zip(s.quaternions, s.translations)]
    assert min(keys) > s.clearance, f"pillars: a key pose is within the clearance ({keys})"
    free = s.solve(method="vmd", scene=None)
    closest = distances(s, free).min()
    assert closest < 0, f"pillars: the unconstrained motion misses the pillars ({closest})"
    avoiding = s.solve()
    r = avoiding.report
    kept = distances(s, avoiding).min()
    assert r.method == "full_shape" and r.certified, f"pillars: {r.method}, {r.certified}"
    assert kept >= s.clearance, f"pillars: the avoiding motion comes within {kept}"
    print(
        f"pillars.json: keys {min(keys):.3f} from the pillars, unconstrained motion "
        f"{closest:.3f}, {r.method} {kept:.4f} (certified >= {r.certified_clearance:.4f})"
    )

    s = vm.load_scene(render.SCENES / "cyclic.json")
    motion = s.solve()
    kept = distances(s, motion).min()
    assert motion.cyclic and motion.report.method == "vmd"
    assert kept >= s.clearance, f"cyclic: the motion comes within {kept} of the pillar"
    q, t = motion.sample(motion.time_range[1])
    assert abs(abs(float(np.dot(q, s.quaternions[0]))) - 1) < 1e-12, q
    assert np.allclose(t, s.translations[0], atol=1e-12), t
    print(f"cyclic.json: closed {motion.report.method} motion, {kept:.4f} from the pillar")


def main() -> int:
    with tempfile.TemporaryDirectory() as directory:
        check_pictures(Path(directory))
    check_scenes()
    print("render check passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
