#!/usr/bin/env bash
# Builds the wasm package into pkg/ (wasm-pack, --target web, release, wasm-opt from npm).
# wasm-opt (a JavaScript build here) takes minutes, so the build is skipped when pkg/ was
# built from exactly the same inputs: the sources, the manifests, the toolchain and the
# arguments, hashed into pkg/.inputs. FORCE=1 rebuilds anyway.
set -euo pipefail
source "$(dirname "$0")/env.sh"
cd "$ROOT"
inputs() {
  {
    find src build.rs Cargo.toml Cargo.lock -type f 2>/dev/null | LC_ALL=C sort | xargs sha256sum
    rustc -vV
    wasm-pack --version
    wasm-bindgen --version
    echo "args: $*"
  } | sha256sum | cut -d' ' -f1
}
want=$(inputs "$@")
if [ "${FORCE:-0}" != 1 ] && [ -f pkg/spaceframe_bg.wasm ] && [ -f pkg/spaceframe.js ] \
  && [ "$(cat pkg/.inputs 2>/dev/null)" = "$want" ]; then
  echo "[build] pkg/ is up to date (inputs $want): not rebuilt"
  exit 0
fi
rm -f pkg/.inputs
wasm-pack build --target web --release --out-dir pkg --no-pack "$@"
echo "$want" > pkg/.inputs
raw=$(stat -c %s pkg/spaceframe_bg.wasm)
gz=$(gzip -9 -c pkg/spaceframe_bg.wasm | wc -c)
echo "[build] pkg/spaceframe_bg.wasm: $raw bytes raw, $gz bytes gzip"
