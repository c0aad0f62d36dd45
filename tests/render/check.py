#!/usr/bin/env python3
"""Renders the pictures of scripts/render.py into a temporary directory and checks them.

Checks, for each PNG: it opens, is at least 600 x 400 pixels, and is not blank (over 5% of
the pixels are not white); the key poses' orange is drawn in both pictures, the obstacles'
grey and the red of colliding sweep poses in pillars.png; and the pillars scene does what its
picture claims: the unconstrained motion runs into a pillar (negative signed distance at some
output pose) while the key poses keep the clearance, and the enclosing-ball motion keeps it
at every output pose (certified).

    python tests/render/check.py          (needs numpy, matplotlib, Pillow and varmotion)
"""

from __future__ import annotations

import importlib.util
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("render", ROOT / "scripts" / "render.py")
assert spec is not None and spec.loader is not None
render = importlib.util.module_from_spec(spec)
spec.loader.exec_module(render)
vm = render.vm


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


def main() -> int:
    with tempfile.TemporaryDirectory() as directory:
        out = Path(directory)
        assert render.main(["--out", str(out)]) == 0
        for name in ("cmd_vs_vmd.png", "pillars.png"):
            image = Image.open(out / name)
            image.load()
            pixels = np.asarray(image.convert("RGB"))
            height, width = pixels.shape[:2]
            assert width >= 600 and height >= 400, f"{name}: only {width} x {height}"
            drawn = float(np.any(pixels < 245, axis=2).mean())
            assert drawn > 0.05, f"{name}: {drawn:.1%} of the pixels drawn"
            orange = fraction_near(pixels, render.KEY_RGB)
            assert orange > 0.002, f"{name}: key poses' orange on {orange:.2%} of the pixels"
            line = f"{name}: {width} x {height}, {drawn:.0%} drawn, key orange {orange:.1%}"
            if name == "pillars.png":
                spread = pixels.max(axis=2).astype(int) - pixels.min(axis=2)
                level = pixels.mean(axis=2)
                grey = float(((spread < 8) & (level > 60) & (level < 200)).mean())
                red = fraction_near(pixels, render.COLLIDING_RGBA[:3], tolerance=60)
                assert grey > 0.005, f"{name}: obstacle grey on {grey:.2%} of the pixels"
                assert red > 0.002, f"{name}: colliding red on {red:.2%} of the pixels"
                line += f", obstacle grey {grey:.1%}, colliding red {red:.2%}"
            print(line)

    obstacles, mesh, quaternions, translations = render.pillars_scene()
    body = vm.Body.from_mesh(*mesh)
    scene = vm.Scene()
    for obstacle in obstacles:
        scene.add_obstacle(*obstacle)
    keys = [scene.distance(body, q, t) for q, t in zip(quaternions, translations)]
    assert min(keys) > 0.05, f"pillars: a key pose is within the clearance ({keys})"
    free = vm.solve(body, quaternions, translations, method="vmd", energy="e2")
    closest = min(scene.distance(body, q, t) for q, t in zip(free.quaternions, free.translations))
    assert closest < 0, f"pillars: the unconstrained motion misses the pillars ({closest})"
    # The avoiding panel: the enclosing-ball motion keeps the clearance at its output poses.
    avoiding = vm.solve(
        body, quaternions, translations, scene=scene, method="enclosing_ball", clearance=0.05
    )
    kept = min(
        scene.distance(body, q, t) for q, t in zip(avoiding.quaternions, avoiding.translations)
    )
    assert kept >= 0.05 and avoiding.report.certified, f"pillars: avoiding motion at {kept}"
    print(
        f"pillars scene: keys {min(keys):.3f} from the pillars, unconstrained motion {closest:.3f}"
        f", enclosing ball {kept:.3f}"
    )
    print("render check passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
