#!/usr/bin/env bash
# `pip install ./bindings/python` into a fresh virtualenv (in a temporary directory), then,
# from outside the source tree with VARMOTION_LIBRARY and CARGO_TARGET_DIR unset, checks that
# the installed package loads the library bundled into it (varmotion/_native/), that the wheel
# is platform-specific, that help(varmotion) and the public API are documented, that
# VARMOTION_LIBRARY still overrides the bundled copy, and runs examples/python/quickstart.py.
# Needs python3 with venv and pip, cargo (the build step runs `cargo build --release --lib`)
# and the network or a pip cache for setuptools (build isolation) and numpy.
#
#   tests/python_package/check.sh [PYTHON]      (default python3)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
PYTHON="${1:-python3}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT

"$PYTHON" -m venv "$WORK/venv"
VPY="$WORK/venv/bin/python"
# As the README says, from the repository root (pip builds the wheel, which runs cargo).
(cd "$ROOT" && "$VPY" -m pip install --quiet --disable-pip-version-check ./bindings/python)

cp "$ROOT/examples/python/quickstart.py" "$WORK/quickstart.py"
cd "$WORK"
unset VARMOTION_LIBRARY CARGO_TARGET_DIR PYTHONPATH

"$VPY" - "$WORK/venv" <<'PY'
import inspect
import pydoc
import sys
from importlib import metadata
from pathlib import Path

import varmotion as vm

venv = Path(sys.argv[1]).resolve()
package_dir = Path(vm.__file__).resolve().parent
loaded = Path(vm.library_path()).resolve()
assert venv in package_dir.parents, f"varmotion imported from {package_dir}, not the venv"
assert loaded.parent == package_dir / "_native", f"loaded {loaded}, not the bundled copy"
print(f"varmotion {vm.__version__} from {package_dir}, library {loaded}")

wheel = metadata.distribution("varmotion").read_text("WHEEL") or ""
tags = [line.split(":", 1)[1].strip() for line in wheel.splitlines() if line.startswith("Tag:")]
assert "Root-Is-Purelib: false" in wheel, wheel
assert tags and all(not t.endswith("-any") for t in tags), f"wheel tags {tags} are not platform-specific"
print(f"wheel: {', '.join(tags)}, not pure")

assert (package_dir / "py.typed").is_file(), "py.typed is not installed"

# help(varmotion): renders, and every public class, function and method has a docstring.
text = pydoc.render_doc(vm, renderer=pydoc.plaintext)
for name in ("solve", "smooth_motion", "Body", "Scene", "Motion", "VarmotionError"):
    assert name in text, f"help(varmotion) does not mention {name}"
undocumented = []
for name in vm.__all__:
    obj = getattr(vm, name)
    if not (inspect.isclass(obj) or inspect.isfunction(obj)):
        continue
    if not inspect.getdoc(obj):
        undocumented.append(name)
    if inspect.isclass(obj):
        for attr, member in vars(obj).items():
            if attr.startswith("_"):
                continue
            function = getattr(member, "__func__", member)
            if isinstance(member, property) or inspect.isfunction(function):
                if not inspect.getdoc(member):
                    undocumented.append(f"{name}.{attr}")
assert not undocumented, f"no docstring: {undocumented}"
print(f"help(varmotion): {len(text.splitlines())} lines; {len(vm.__all__)} public names documented")
PY

# VARMOTION_LIBRARY still wins over the bundled copy (a copy of it at another path).
cp "$("$VPY" -c 'import varmotion; print(varmotion.library_path())')" "$WORK/libvarmotion-copy.so"
VARMOTION_LIBRARY="$WORK/libvarmotion-copy.so" "$VPY" -c '
import sys, varmotion
assert varmotion.library_path() == sys.argv[1], varmotion.library_path()
' "$WORK/libvarmotion-copy.so"
echo "VARMOTION_LIBRARY overrides the bundled copy"

"$VPY" "$WORK/quickstart.py"
echo "python package check passed"
