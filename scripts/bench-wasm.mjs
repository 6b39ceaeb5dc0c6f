// The wasm half of scripts/bench.sh: runs the same workload in Node on the --target web
// package (loaded from bytes) and prints native, wasm and their ratio as JSON.
import { readFileSync } from 'node:fs';
import { initSync, bench_plan } from '../pkg/spaceframe.js';

const [what, nativeJson] = process.argv.slice(2);
const native = JSON.parse(nativeJson);
initSync({ module: readFileSync(new URL('../pkg/spaceframe_bg.wasm', import.meta.url)) });
const median = (xs) => xs.sort((a, b) => a - b)[xs.length >> 1];

if (what === 'topology') {
  const { outline, levels, coarse_edge } = native.workload;
  const runs = [];
  for (let i = 0; i < 5; i++) runs.push(bench_plan(outline, levels, coarse_edge));
  const wasm = { bars: runs[0][2], vertices: runs[0][3], build_ms: median(runs.map((r) => r[0])), metrics_ms: median(runs.map((r) => r[1])), runs: runs.length, engine: `node ${process.version}` };
  if (wasm.bars !== native.bars) throw new Error(`wasm built ${wasm.bars} bars, native ${native.bars}`);
  console.log(JSON.stringify({
    benchmark: 'topology', native, wasm,
    wasm_over_native: { build: wasm.build_ms / native.build_ms, metrics: wasm.metrics_ms / native.metrics_ms },
  }, null, 2));
} else {
  throw new Error(`unknown benchmark ${what}`);
}
