#!/usr/bin/env bash
# Writes dist/: the studio as a static site that works from any static web server (every
# path is relative). PREBUILT=1 also writes dist/default.glb, the default airport at review
# level, which the page shows while the worker solves. Publish by copying dist/ to the
# server (see README, "Publishing the studio").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build-wasm.sh
source scripts/env.sh
rm -rf dist
mkdir -p dist/pkg dist/vendor
cp www/*.html www/*.js www/*.css dist/
cp pkg/spaceframe.js pkg/spaceframe_bg.wasm dist/pkg/
cp node_modules/meshoptimizer/meshopt_decoder.mjs dist/vendor/
# GitHub Pages: serve files as they are.
touch dist/.nojekyll
if [ "${PREBUILT:-0}" = 1 ]; then
  cargo build --release --locked --bin spaceframe
  ./target/release/spaceframe run --level review --out dist/default.glb --quiet >/dev/null
  # The page asks for the prebuilt model only when its <meta> names it.
  sed -i 's#</head>#  <meta name="spaceframe-prebuilt" content="default.glb">\n</head>#' dist/index.html
  grep -q spaceframe-prebuilt dist/index.html
fi
echo "[site] dist/: $(find dist -type f | wc -l) files, $(du -sh dist | cut -f1)"
