#!/usr/bin/env bash
# Benchmarks (not tests). Prints one JSON object: native and wasm (Node) figures measured
# in the same run, their ratio, and for `relax` COMPAS's dr_numpy and fd_numpy on the same
# net (a venv with compas_dr and compas_fd is made in target/bench-venv on first use).
# `studio` times the page in Chromium (load to first frame, edit to frame, orbit) at review
# and full level, and `pipeline` the native pipeline on the default scenario at both levels.
# `studio BASELINE` (a commit) also builds that commit in a worktree (target/bench-baseline)
# and times the what-if edits on both pages in the same run, with ratios. `first-run` runs
# the default scenario three times in a fresh Node process (the first run in V8's baseline
# tier, see scripts/bench-first-run.mjs), three processes, beside the native run.
# `cold BASELINE [LEVEL]` builds that commit's command line in the same worktree and runs
# each binary's own default scenario cold (a fresh process) ROUNDS times (default 7),
# alternating, and prints every wall time, the medians and their ratio.
# Usage: scripts/bench.sh [topology|relax|smooth|pipeline|first-run|studio [BASELINE]|
#   cold BASELINE [LEVEL]]
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
what="${1:-topology}"
cargo build --release --quiet
if [ "$what" = pipeline ]; then
  review=$(./target/release/spaceframe run --level review --quiet)
  full=$(./target/release/spaceframe run --level full --quiet)
  printf '{"review": %s, "full": %s}\n' "$review" "$full"
  exit 0
fi
baseline_worktree() {
  dir="$PWD/target/bench-baseline"
  rev=$(git rev-parse "$1")
  if [ "$(git -C "$dir" rev-parse HEAD 2>/dev/null)" != "$rev" ]; then
    git worktree remove --force "$dir" 2>/dev/null || rm -rf "$dir"
    git worktree add --detach "$dir" "$rev" >&2
  fi
}
if [ "$what" = cold ]; then
  baseline_worktree "${2:?cold needs a baseline commit}"
  (cd "$dir" && cargo build --release --quiet --bin spaceframe)
  level=${3:-full}
  wall() { # milliseconds of one cold run of binary $1
    local t0 t1
    t0=$(date +%s%N)
    "$1" run --level "$level" --quiet > /dev/null
    t1=$(date +%s%N)
    echo $(((t1 - t0) / 1000000))
  }
  ours=() theirs=()
  for _ in $(seq "${ROUNDS:-7}"); do
    theirs+=("$(wall "$dir/target/release/spaceframe")")
    ours+=("$(wall ./target/release/spaceframe)")
  done
  node -e '
    const [rev, level, a, b] = process.argv.slice(1);
    const ms = (s) => s.split(" ").map(Number);
    const median = (v) => [...v].sort((x, y) => x - y)[v.length >> 1];
    const [ours, base] = [ms(a), ms(b)];
    console.log(JSON.stringify({ level, baseline: rev, ours_ms: ours, baseline_ms: base,
      ours_median_ms: median(ours), baseline_median_ms: median(base),
      ratio: +(median(ours) / median(base)).toFixed(3) }));
  ' "$rev" "$level" "${ours[*]}" "${theirs[*]}"
  exit 0
fi
if [ "$what" = first-run ]; then
  if [ ! -f pkg/spaceframe_bg.wasm ] || [ -n "$(find src Cargo.toml -newer pkg/spaceframe_bg.wasm -print -quit)" ]; then
    bash scripts/build-wasm.sh >&2
  fi
  native=$(./target/release/spaceframe run --level "${LEVEL:-full}" --quiet)
  rounds=$(for k in 1 2 3; do node scripts/bench-first-run.mjs; done | paste -sd, -)
  printf '{"native": %s, "wasm": [%s]}\n' "$native" "$rounds"
  exit 0
fi
if [ "$what" = studio ]; then
  if [ ! -f pkg/spaceframe_bg.wasm ] || [ -n "$(find src Cargo.toml -newer pkg/spaceframe_bg.wasm -print -quit)" ]; then
    bash scripts/build-wasm.sh >&2
  fi
  if [ -n "${2:-}" ]; then
    baseline_worktree "$2"
    ln -sfn "$PWD/node_modules" "$dir/node_modules"
    (cd "$dir" && bash scripts/build-wasm.sh >&2)
    BASELINE_DIR="$dir" BASELINE_REV="$rev" node scripts/bench-studio.mjs
    exit 0
  fi
  node scripts/bench-studio.mjs
  exit 0
fi
native=$(./target/release/spaceframe bench "$what")
if [ ! -f pkg/spaceframe_bg.wasm ] || [ -n "$(find src Cargo.toml -newer pkg/spaceframe_bg.wasm -print -quit)" ]; then
  bash scripts/build-wasm.sh >&2
fi
compas=""
if [ "$what" = relax ]; then
  venv=target/bench-venv
  if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv" >&2
    "$venv/bin/pip" install -q compas_fd==0.5.4 compas_dr==0.3.1 >&2
  fi
  compas=$("$venv/bin/python" scripts/bench_compas.py 288)
fi
node scripts/bench-wasm.mjs "$what" "$native" ${compas:+"$compas"}
