#!/usr/bin/env bash
# Regenerates include/varmotion.h from src/ffi with cbindgen (configured in cbindgen.toml).
set -euo pipefail
cd "$(dirname "$0")/.."
VARMOTION_BLESS=1 cargo test --quiet --test header header_is_fresh
echo "wrote include/varmotion.h"
