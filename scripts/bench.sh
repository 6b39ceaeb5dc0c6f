#!/usr/bin/env bash
# Benchmarks (not tests). Prints one JSON object: native and wasm figures measured in the
# same run, and their ratio. Usage: scripts/bench.sh [topology]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
what="${1:-topology}"
cargo build --release --quiet
native=$(./target/release/spaceframe bench "$what")
if [ ! -f pkg/spaceframe_bg.wasm ] || [ -n "$(find src Cargo.toml -newer pkg/spaceframe_bg.wasm -print -quit)" ]; then
  bash scripts/build-wasm.sh >&2
fi
node scripts/bench-wasm.mjs "$what" "$native"
