#!/usr/bin/env bash
# Builds the wasm package into pkg/ (wasm-pack, --target web, release, wasm-opt from npm).
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$ROOT"
wasm-pack build --target web --release --out-dir pkg --no-pack "$@"
raw=$(stat -c %s pkg/spaceframe_bg.wasm)
gz=$(gzip -9 -c pkg/spaceframe_bg.wasm | wc -c)
echo "[build] pkg/spaceframe_bg.wasm: $raw bytes raw, $gz bytes gzip"
