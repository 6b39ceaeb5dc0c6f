#!/usr/bin/env bash
# The README's "test" command: set up if needed, then rustfmt and clippy, native tests, wasm
# tests in headless Chromium (page and dedicated worker), and end-to-end tests of the page.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
source scripts/env.sh
step() { printf '\n=== %s ===\n' "$*"; }

# A clean clone's whole run writes about 5 GB (release, wasm and fuzz builds, the e2e's
# GLBs); short of that it fails late, in whichever build runs out. Say so first.
free_kb=$(df -Pk . | awk 'NR == 2 { print $4 }')
echo "[disk] $((free_kb / 1024 / 1024)) GiB free here (a run writes about 5)"
if [ "$free_kb" -lt $((6 * 1024 * 1024)) ]; then
  echo "[disk] warning: under 6 GiB free, a build may fail for lack of space" >&2
fi

step "rustfmt and clippy (warnings denied, native and wasm32)"
# (Skipped where the toolchain lacks the component, e.g. Debian's rustc-web fallback.)
if cargo fmt --version >/dev/null 2>&1; then
  cargo fmt --check
else
  echo "rustfmt is not part of the active toolchain: skipped"
fi
if cargo clippy --version >/dev/null 2>&1; then
  cargo clippy --locked --release --all-targets -- -D warnings
  cargo clippy --locked --release --target wasm32-unknown-unknown --all-targets -- -D warnings
else
  echo "clippy is not part of the active toolchain: skipped"
fi

step "code shape (no line over 100 characters in src/ and www/, no function in src/ over 80 lines)"
python3 scripts/shape.py

step "cargo test (native)"
cargo test --locked

step "wasm-pack test --headless --chrome"
wasm-pack test --headless --chrome --release

step "wasm package"
bash scripts/build-wasm.sh

step "end-to-end (Playwright, system Chromium)"
node --test --test-concurrency=1 tests/e2e/

step "fuzz smoke (cargo-fuzz on nightly, ${FUZZ_SECONDS:=5} s per target)"
# The long runs are made by hand (scripts/fuzz.sh TARGET SECONDS) and recorded in the issues.
if rustup toolchain list 2>/dev/null | grep -q '^nightly' \
  || rustup toolchain install nightly --profile minimal; then
  for t in scenario network obj gltf pipeline; do
    FUZZ_BUILD=--dev bash scripts/fuzz.sh "$t" "$FUZZ_SECONDS"
  done
else
  echo "no nightly toolchain can be installed here: fuzz smoke skipped"
fi
