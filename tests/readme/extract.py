#!/usr/bin/env python3
"""Writes the README's marked code blocks to files.

A block is marked by an HTML comment on the line before its opening fence:

    <!-- quickstart: NAME -->
    ```LANG
    ...
    ```

Usage: extract.py README.md OUTDIR NAME=FILE... (each NAME must be marked exactly once; its
block is written to OUTDIR/FILE). Exits non-zero when a marker is missing, repeated, not
followed by a fence, or its block is not closed.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Dict, List

MARKER = re.compile(r"^\s*<!--\s*quickstart:\s*([A-Za-z0-9_+-]+)\s*-->\s*$")
FENCE = re.compile(r"^(\s*)(```+|~~~+)\s*([A-Za-z0-9_+-]*)\s*$")


def extract(text: str) -> Dict[str, List[str]]:
    lines = text.splitlines()
    blocks: Dict[str, List[str]] = {}
    i = 0
    while i < len(lines):
        marker = MARKER.match(lines[i])
        i += 1
        if not marker:
            continue
        name = marker.group(1)
        if name in blocks:
            sys.exit(f"extract.py: quickstart {name!r} is marked twice")
        opening = FENCE.match(lines[i]) if i < len(lines) else None
        if not opening:
            sys.exit(f"extract.py: the marker of {name!r} (line {i}) is not followed by a fence")
        indent, fence = opening.group(1), opening.group(2)
        body: List[str] = []
        i += 1
        while i < len(lines) and lines[i].strip() != fence:
            body.append(lines[i][len(indent) :] if lines[i].startswith(indent) else lines[i])
            i += 1
        if i == len(lines):
            sys.exit(f"extract.py: the block of {name!r} is not closed")
        i += 1
        blocks[name] = body
    return blocks


def main() -> int:
    readme, outdir, *wanted = sys.argv[1:]
    blocks = extract(Path(readme).read_text(encoding="utf-8"))
    for item in wanted:
        name, _, filename = item.partition("=")
        if name not in blocks:
            sys.exit(f"extract.py: {readme} has no block marked <!-- quickstart: {name} -->")
        target = Path(outdir) / filename
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text("\n".join(blocks[name]) + "\n", encoding="utf-8")
        print(f"{name}: {len(blocks[name])} lines -> {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
