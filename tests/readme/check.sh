#!/usr/bin/env bash
# The README's quickstarts run as written: extracts the code blocks marked
# `<!-- quickstart: c|cpp|cmake|python -->` from README.md, installs varmotion from an existing
# CMake build directory into a temporary prefix, builds the C and C++ snippets in a fresh
# build directory with the README's CMakeLists.txt (find_package) and the C snippet once more
# with pkg-config, runs them, then runs the Python snippet in a fresh venv with
# `pip install ./bindings/python`, from outside the source tree with VARMOTION_LIBRARY unset.
# Any snippet that does not build, fails or exits non-zero fails the test.
#
#   tests/readme/check.sh BUILD_DIR CMAKE [PYTHON]      (PYTHON default python3)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
BUILD="$1"
CMAKE="$2"
PYTHON="${3:-python3}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
APP="$WORK/app"
PREFIX="$WORK/prefix"

"$PYTHON" "$ROOT/tests/readme/extract.py" "$ROOT/README.md" "$APP" \
  c=app.c cpp=app.cpp cmake=CMakeLists.txt python=quickstart.py

"$CMAKE" --install "$BUILD" --prefix "$PREFIX" >/dev/null

echo "== C and C++ with the README's CMakeLists.txt (find_package)"
"$CMAKE" -S "$APP" -B "$APP/build" -DCMAKE_PREFIX_PATH="$PREFIX" \
  -DCMAKE_C_FLAGS="-Wall -Wextra -Werror" -DCMAKE_CXX_FLAGS="-Wall -Wextra -Werror" >/dev/null
"$CMAKE" --build "$APP/build"
"$APP/build/app"
"$APP/build/app_cpp"

echo "== C with pkg-config"
PKG_CONFIG="${PKG_CONFIG:-$(command -v pkg-config || command -v pkgconf || true)}"
if [[ -z "$PKG_CONFIG" ]]; then
  echo "error: pkg-config not found" >&2
  exit 1
fi
export PKG_CONFIG_PATH="$PREFIX/lib/pkgconfig"
libdir="$("$PKG_CONFIG" --variable=libdir varmotion)"
# shellcheck disable=SC2046
(cd "$APP" && cc -std=c99 -Wall -Wextra -Werror app.c -o app_pc \
  $("$PKG_CONFIG" --cflags --libs varmotion) -Wl,-rpath,"$libdir")
"$APP/app_pc"

echo "== Python in a fresh venv (pip install ./bindings/python)"
"$PYTHON" -m venv "$WORK/venv"
(cd "$ROOT" && "$WORK/venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  ./bindings/python)
(cd "$APP" && env -u VARMOTION_LIBRARY -u CARGO_TARGET_DIR -u PYTHONPATH \
  "$WORK/venv/bin/python" quickstart.py)
echo "README quickstarts passed"
