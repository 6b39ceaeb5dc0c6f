#!/usr/bin/env bash
# Fuzzes one target for SECONDS (cargo-fuzz, libFuzzer, nightly Rust):
#   bash scripts/fuzz.sh scenario|network|obj|gltf|pipeline SECONDS
# The corpus grows in target/fuzz-corpus/TARGET, seeded from fuzz/seeds/TARGET; a crash
# leaves its input in fuzz/artifacts/TARGET/ and the script fails. Prints the libFuzzer
# summary (executions, coverage); the whole log is target/fuzz-TARGET.log.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh
target=${1:?target: scenario, network, obj, gltf or pipeline}
seconds=${2:?seconds}
if ! rustup toolchain list | grep -q '^nightly'; then
  rustup toolchain install nightly --profile minimal
fi
if ! cargo fuzz --version >/dev/null 2>&1; then
  cargo install cargo-fuzz --locked
fi
corpus="target/fuzz-corpus/$target"
mkdir -p "$corpus"
cp fuzz/seeds/"$target"/* "$corpus"/
log="target/fuzz-$target.log"
# Inputs up to 64 KiB (the seeds include a GLB); the pipeline target caps each run itself.
status=0
# FUZZ_BUILD=--dev builds without optimisation (the test command's smoke: a faster build).
# shellcheck disable=SC2086
cargo +nightly fuzz run ${FUZZ_BUILD:-} --fuzz-dir fuzz "$target" "$corpus" -- \
  -max_total_time="$seconds" -max_len=65536 -rss_limit_mb=4096 -timeout=30 \
  -print_final_stats=1 > "$log" 2>&1 || status=$?
grep -E "^#[0-9]+ +DONE|^stat::(number_of_executed_units|average_exec_per_sec|peak_rss_mb)|cov: " \
  "$log" | tail -4 || true
if [ "$status" -ne 0 ]; then
  if ! grep -E "panicked|ERROR|SUMMARY|Test unit written" "$log" | head -20; then
    # Not a finding: the build or the run's start failed (a compile error, a download,
    # the disk). Its last lines say which, in CI's log too.
    tail -15 "$log"
    df -h . | tail -1
  fi
  echo "[fuzz] $target failed (exit $status); see $log" >&2
fi
exit "$status"
