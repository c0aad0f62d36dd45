#!/usr/bin/env bash
# The one test command: formatting, lints, Rust tests, the release library, the C/C++ tests
# (plain with valgrind memcheck twins, then with AddressSanitizer + UBSan), the Python
# binding's tests and the pip-installed package in a fresh venv. Runs from any directory;
# needs the Rust toolchain (with rustfmt and clippy), python3 (>= 3.8, with venv and pip),
# gcc/g++, valgrind and node + npm. CMake, numpy, pytest and matplotlib are installed into
# .venv on first use, the Khronos glTF-Validator into .tools.
#
#   bash scripts/test.sh
#
# Environment: JOBS (parallel build/test jobs, default: number of CPUs).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

JOBS="${JOBS:-$(getconf _NPROCESSORS_ONLN 2>/dev/null || echo 2)}"
VENV="$ROOT/.venv"
# cargo honours CARGO_TARGET_DIR; the C build must look for the library in the same place.
TARGET_DIR="${CARGO_TARGET_DIR:-$ROOT/target}"
case "$TARGET_DIR" in /*) ;; *) TARGET_DIR="$ROOT/$TARGET_DIR" ;; esac
LIB_DIR="$TARGET_DIR/release"

# Minimum versions of the Python tools (anything newer is fine).
PIP_REQUIREMENTS=("cmake>=3.16" "numpy>=1.24" "pytest>=7.0" "matplotlib>=3.5")

STAGE_NAMES=()
STAGE_TIMES=()
CURRENT_STAGE=""
STAGE_START=0
SCRIPT_START=$(date +%s)

stage() {
  finish_stage
  CURRENT_STAGE="$1"
  STAGE_START=$(date +%s)
  printf '\n==> [%s] %s\n' "$(date +%H:%M:%S)" "$CURRENT_STAGE"
}

finish_stage() {
  if [[ -n "$CURRENT_STAGE" ]]; then
    STAGE_NAMES+=("$CURRENT_STAGE")
    STAGE_TIMES+=("$(($(date +%s) - STAGE_START))")
    CURRENT_STAGE=""
  fi
}

summary() {
  local status=$1 i
  local failed_stage="$CURRENT_STAGE"
  finish_stage
  printf '\n==> summary\n'
  for i in "${!STAGE_NAMES[@]}"; do
    printf '  %5ss  %s\n' "${STAGE_TIMES[$i]}" "${STAGE_NAMES[$i]}"
  done
  if [[ "$status" -eq 0 ]]; then
    printf 'ALL PASSED (%ss)\n' "$(($(date +%s) - SCRIPT_START))"
  else
    printf 'FAILED in stage "%s" (exit status %s, %ss)\n' "${failed_stage:-?}" "$status" \
      "$(($(date +%s) - SCRIPT_START))"
  fi
}
trap 'summary $?' EXIT

need() {
  if ! command -v "$1" >/dev/null 2>&1; then
    echo "error: '$1' not found on PATH: $2" >&2
    exit 1
  fi
}

stage "prerequisites"
need cargo "install the Rust toolchain (https://rustup.rs)"
need python3 "install Python 3 with the venv module"
need cc "install gcc"
need c++ "install g++"
need valgrind "install valgrind (the C tests' memcheck entries need it)"
cargo --version
python3 --version
cc --version | sed -n 1p
valgrind --version

stage "cargo fmt --all -- --check"
cargo fmt --all -- --check

stage "cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets -- -D warnings

stage "cargo doc (no warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --quiet

stage "gltf-validator (.tools/node_modules, for tests/gltf_export.rs)"
# The Khronos glTF-Validator from npm, installed once into the git-ignored .tools/; the glTF
# tests then must find it (they only skip when VARMOTION_REQUIRE_GLTF_VALIDATOR is unset).
need node "install Node.js >= 18 with npm (the glTF export tests run the Khronos validator)"
GLTF_VALIDATOR_VERSION="2.0.0-dev.3.10"
if [[ "$(node -p "require('$ROOT/.tools/node_modules/gltf-validator/package.json').version" 2>/dev/null)" != "$GLTF_VALIDATOR_VERSION" ]]; then
  need npm "install npm (it comes with Node.js)"
  npm install --prefix "$ROOT/.tools" --no-audit --no-fund --no-save \
    "gltf-validator@$GLTF_VALIDATOR_VERSION"
fi
export VARMOTION_GLTF_VALIDATOR="$ROOT/.tools/node_modules/gltf-validator"
export VARMOTION_REQUIRE_GLTF_VALIDATOR=1
echo "gltf-validator $GLTF_VALIDATOR_VERSION at $VARMOTION_GLTF_VALIDATOR"

stage "cargo test"
cargo test

stage "cargo test --features panic-test-hook --test panic_guard / offsets"
# A forced panic inside vm_solve must come back as VM_ERR_INTERNAL (issue 7).
cargo test --features panic-test-hook --test panic_guard
# A forced breakdown of the full-shape refinement: auto returns the certified enclosing-ball
# motion (issue 17).
cargo test --features panic-test-hook --test offsets auto_falls_back

stage "cargo build --release"
cargo build --release
ls -l "$LIB_DIR"/libvarmotion.so "$LIB_DIR"/libvarmotion.a

stage "python venv (.venv): ${PIP_REQUIREMENTS[*]}"
# Recreate the venv when it is missing or broken (e.g. its Python was removed).
if ! "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
  rm -rf "$VENV"
  python3 -m venv "$VENV"
fi
# Skip pip (and the network) when every requirement is already satisfied.
if "$VENV/bin/python" - "${PIP_REQUIREMENTS[@]}" <<'EOF'
import sys
from importlib import metadata

def version_tuple(text):
    parts = []
    for piece in text.split("."):
        digits = "".join(c for c in piece if c.isdigit())
        if not digits:
            break
        parts.append(int(digits))
    return tuple(parts)

for requirement in sys.argv[1:]:
    name, minimum = requirement.split(">=")
    try:
        installed = metadata.version(name)
    except metadata.PackageNotFoundError:
        sys.exit(1)
    if version_tuple(installed) < version_tuple(minimum):
        sys.exit(1)
EOF
then
  echo "reusing $VENV (requirements already satisfied)"
else
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "${PIP_REQUIREMENTS[@]}"
fi
"$VENV/bin/python" - <<'EOF'
from importlib import metadata
print(", ".join(f"{n} {metadata.version(n)}" for n in ("cmake", "numpy", "pytest", "matplotlib")))
EOF
CMAKE="$VENV/bin/cmake"
CTEST="$VENV/bin/ctest"

stage "C/C++ tests in build/ (with valgrind memcheck)"
"$CMAKE" -S "$ROOT" -B "$ROOT/build" -DVARMOTION_LIB_DIR="$LIB_DIR" -DVARMOTION_SANITIZE=OFF \
  -DVARMOTION_MEMCHECK=ON
"$CMAKE" --build "$ROOT/build" --parallel "$JOBS"
memchecks=$(cd "$ROOT/build" && "$CTEST" -N -L memcheck | grep -c 'memcheck_' || true)
if [[ "$memchecks" -eq 0 ]]; then
  echo "error: no memcheck_ tests were registered (valgrind not found by CMake?)" >&2
  exit 1
fi
(cd "$ROOT/build" && "$CTEST" --output-on-failure --parallel "$JOBS")

stage "install + consumers (find_package and pkg-config)"
bash "$ROOT/tests/install/check.sh" "$ROOT/build" "$CMAKE"

stage "README quickstarts as written (C, C++, CMake, pkg-config, Python in a fresh venv)"
bash "$ROOT/tests/readme/check.sh" "$ROOT/build" "$CMAKE" python3

stage "C/C++ tests in build-asan/ (AddressSanitizer + UBSan)"
# The library was built above; ASan and valgrind do not mix, so no memcheck entries here.
"$CMAKE" -S "$ROOT" -B "$ROOT/build-asan" -DVARMOTION_LIB_DIR="$LIB_DIR" \
  -DVARMOTION_CARGO_BUILD=OFF -DVARMOTION_SANITIZE=ON -DVARMOTION_MEMCHECK=OFF
"$CMAKE" --build "$ROOT/build-asan" --parallel "$JOBS"
(cd "$ROOT/build-asan" && "$CTEST" --output-on-failure --parallel "$JOBS" -LE memcheck)

stage "python tests (bindings/python/tests)"
if [[ -d "$ROOT/bindings/python/tests" ]]; then
  # Exit status 5 (no tests collected) is a failure too: the directory is there.
  "$VENV/bin/python" -m pytest "$ROOT/bindings/python/tests" -q
else
  echo "skipped: no Python tests (bindings/python/tests does not exist)"
fi

stage "pictures: scripts/render.py (matplotlib, headless) into a temporary directory"
# Renders docs/images' pictures elsewhere and checks they are drawn (docs/images is only
# written by running scripts/render.py by hand).
"$VENV/bin/python" "$ROOT/tests/render/check.py"

stage "python package: pip install ./bindings/python in a fresh venv"
# Builds the wheel (bundling the library), installs it into a temporary venv and runs the
# quickstart from outside the source tree with VARMOTION_LIBRARY unset.
bash "$ROOT/tests/python_package/check.sh" python3

finish_stage
