#!/usr/bin/env bash
# Installs varmotion from an existing CMake build directory into a temporary prefix and builds
# tiny consumers against the installed package two ways: CMake's find_package (shared, static
# and C++ targets) and pkg-config. Usage: tests/install/check.sh BUILD_DIR CMAKE
set -euo pipefail
BUILD="$1"
CMAKE="$2"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
PREFIX="$WORK/prefix"

"$CMAKE" --install "$BUILD" --prefix "$PREFIX" >/dev/null
echo "installed into $PREFIX:"
(cd "$PREFIX" && find . -type f | sort | sed 's/^/  /')

# CMake consumer.
"$CMAKE" -S "$HERE/consumer" -B "$WORK/consumer" -DCMAKE_PREFIX_PATH="$PREFIX" >/dev/null
"$CMAKE" --build "$WORK/consumer" >/dev/null
"$WORK/consumer/consumer_shared"
"$WORK/consumer/consumer_static"
"$WORK/consumer/consumer_cpp"
if ldd "$WORK/consumer/consumer_static" | grep -q libvarmotion; then
  echo "error: consumer_static depends on the shared library" >&2
  exit 1
fi

# pkg-config consumer (shared library; RPATH to the prefix).
PKG_CONFIG="${PKG_CONFIG:-$(command -v pkg-config || command -v pkgconf || true)}"
if [[ -z "$PKG_CONFIG" ]]; then
  echo "error: pkg-config not found" >&2
  exit 1
fi
export PKG_CONFIG_PATH="$(dirname "$(find "$PREFIX" -name varmotion.pc)")"
echo "pkg-config: $("$PKG_CONFIG" --modversion varmotion), $("$PKG_CONFIG" --cflags --libs varmotion)"
libdir="$("$PKG_CONFIG" --variable=libdir varmotion)"
# shellcheck disable=SC2046
cc -std=c99 -Wall -Wextra -Werror "$HERE/consumer/main.c" -o "$WORK/pc_consumer" \
  $("$PKG_CONFIG" --cflags --libs varmotion) -Wl,-rpath,"$libdir"
"$WORK/pc_consumer"
echo "install check passed"
