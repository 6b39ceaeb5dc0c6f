#!/usr/bin/env bash
# The README's "test" command: set up if needed, then native tests, wasm tests in headless
# Chromium (page and dedicated worker), and end-to-end tests of the studio page.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/env.sh
step() { printf '\n=== %s ===\n' "$*"; }

step "cargo test (native)"
cargo test --locked

step "wasm-pack test --headless --chrome"
wasm-pack test --headless --chrome --release

step "wasm package"
bash scripts/build-wasm.sh

step "end-to-end (Playwright, system Chromium)"
node --test --test-concurrency=1 tests/e2e/
