#!/usr/bin/env bash
# The README's "run" command: set up if needed, build the wasm package, serve the studio.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
source scripts/env.sh
exec node scripts/serve.mjs
