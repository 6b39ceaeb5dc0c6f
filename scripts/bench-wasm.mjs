// The wasm half of scripts/bench.sh: runs the same workload in Node on the --target web
// package (loaded from bytes) and prints native, wasm and their ratio as JSON.
import { readFileSync } from 'node:fs';
import { initSync, bench_plan, BenchRelax, run_bench } from '../pkg/spaceframe.js';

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
  const b = new BenchRelax(native.levels);
  const span = b.span();
  const target = 1e-5 * span;
  const iters = 1000;
  b.single_step(50); // warm-up: lets the engine tier up, as the native run warms its caches
  // Median and best of 9 runs, as natively (the machine is shared; single runs are noisy).
  const runs = [];
  for (let k = 0; k < 9; k++) {
    const t = performance.now();
    b.single_step(Math.floor(iters / 9));
    runs.push((performance.now() - t) / Math.floor(iters / 9));
  }
  const bestPerIter = Math.min(...runs);
  const msPerIter = median(runs);
  let t0;
  b.single_reset();
  t0 = performance.now();
  let dev = b.single_deviation();
  while (dev >= target && b.single_iterations() < 20000) {
    b.single_step(50);
    dev = b.single_deviation();
  }
  const single = { iterations: b.single_iterations(), ms: performance.now() - t0, max_deviation_over_span: dev / span, reached: dev < target };
  // Multigrid to equilibrium, 3 times: the first run also compiles the multigrid code
  // (the engine tiers up on first use), so the median is reported and the first as `cold_ms`.
  const mgRuns = [];
  let mdev;
  for (let k = 0; k < 3; k++) {
    t0 = performance.now();
    b.multigrid_start();
    mdev = b.multigrid_deviation();
    while (mdev >= target && b.multigrid_counts()[0] < 200) {
      b.multigrid_cycle();
      mdev = b.multigrid_deviation();
    }
    mgRuns.push(performance.now() - t0);
  }
  const [cycles, fineIterations] = b.multigrid_counts();
  const multigrid = { cycles, fine_iterations: fineIterations, ms: median([...mgRuns]), cold_ms: mgRuns[0], max_deviation_over_span: mdev / span, reached: mdev < target };
  const wasm = {
    bars: b.bars(), ns_per_bar_iteration: msPerIter * 1e6 / b.bars(), ns_per_bar_iteration_best: bestPerIter * 1e6 / b.bars(), ms_per_iteration: msPerIter,
    single_level: single, multigrid, engine: `node ${process.version}`,
  };
  const report = {
    benchmark: 'relax', native, wasm,
    wasm_over_native: {
      per_iteration: wasm.ms_per_iteration / native.ms_per_iteration,
      per_iteration_best: wasm.ns_per_bar_iteration_best / native.ns_per_bar_iteration_best,
      single_level: wasm.single_level.ms / native.single_level.ms,
      multigrid: wasm.multigrid.ms / native.multigrid.ms,
    },
    multigrid_speedup_over_single_level: { native: native.single_level.ms / native.multigrid.ms, wasm: wasm.single_level.ms / wasm.multigrid.ms },
  };
  if (process.argv[4]) {
    const compas = JSON.parse(process.argv[4]);
    report.compas = compas;
    report.ratios_against_compas = {
      dr_numpy_ms_per_iteration_over_wasm: compas.dr_numpy_ms_per_iteration / wasm.ms_per_iteration,
      fd_numpy_solve_ms_over_wasm_multigrid: compas.fd_numpy_ms / wasm.multigrid.ms,
      fd_numpy_solve_ms_over_native_multigrid: compas.fd_numpy_ms / native.multigrid.ms,
    };
  }
  console.log(JSON.stringify(report, null, 2));
} else if (what === 'smooth') {
  const wasm = { ...JSON.parse(run_bench('smooth')), engine: `node ${process.version}` };
  if (wasm.checksum !== native.checksum) throw new Error(`wasm smoothed to ${wasm.checksum}, native to ${native.checksum}`);
  console.log(JSON.stringify({ benchmark: 'smooth', native, wasm, wasm_over_native: { per_sweep: wasm.ms_per_sweep / native.ms_per_sweep } }, null, 2));
} else {
  throw new Error(`unknown benchmark ${what}`);
}
