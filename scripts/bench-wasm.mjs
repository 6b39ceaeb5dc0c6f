// The wasm half of scripts/bench.sh: runs the same workload in Node on the --target web
// package (loaded from bytes) and prints native, wasm and their ratio as JSON.
import { readFileSync } from 'node:fs';
import { initSync, bench_plan, BenchRelax } from '../pkg/spaceframe.js';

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
} else if (what === 'relax') {
  const cells = Math.round(Math.sqrt(native.nodes)) - 1;
  let b = new BenchRelax(cells);
  const iters = 200;
  let t0 = performance.now();
  b.step(iters);
  const msPerIter = (performance.now() - t0) / iters;
  b.free();
  b = new BenchRelax(cells);
  t0 = performance.now();
  let done = 0, dev = Infinity;
  while (done < 20000) {
    b.step(50);
    done += 50;
    dev = b.deviation();
    if (dev < 1e-5 * cells) break;
  }
  const wasm = {
    bars: b.bars(), ns_per_bar_iteration: msPerIter * 1e6 / b.bars(), ms_per_iteration: msPerIter,
    to_equilibrium: { iterations: done, ms: performance.now() - t0, max_deviation_over_span: dev / cells, reached: dev < 1e-5 * cells },
    engine: `node ${process.version}`,
  };
  const report = {
    benchmark: 'relax', native, wasm,
    wasm_over_native: { per_iteration: wasm.ms_per_iteration / native.ms_per_iteration, to_equilibrium: wasm.to_equilibrium.ms / native.to_equilibrium.ms },
  };
  if (process.argv[4]) {
    const compas = JSON.parse(process.argv[4]);
    report.compas = compas;
    report.ratios_against_compas = {
      dr_numpy_ms_per_iteration_over_wasm: compas.dr_numpy_ms_per_iteration / wasm.ms_per_iteration,
      fd_numpy_solve_ms_over_wasm_to_equilibrium: compas.fd_numpy_ms / wasm.to_equilibrium.ms,
    };
  }
  console.log(JSON.stringify(report, null, 2));
} else {
  throw new Error(`unknown benchmark ${what}`);
}
