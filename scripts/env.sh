# Sourced by the scripts: puts the project's tools first on PATH (wasm-opt from the npm
# package binaryen, cargo-installed tools) and names the browser for the tests.
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="$ROOT/node_modules/.bin:$HOME/.cargo/bin:$PATH"
export CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
export CHROMEDRIVER="${CHROMEDRIVER:-/usr/bin/chromedriver}"
# Set by setup-wasm-std-debian.sh when the Debian route was needed.
if [ -f "$ROOT/target/.rustup-toolchain.sh" ]; then source "$ROOT/target/.rustup-toolchain.sh"; fi
