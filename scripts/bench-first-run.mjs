// The first run's price (not a test): in a fresh Node process (V8, the engine of the studio's
// worker) the default scenario runs `RUNS` times at `LEVEL` (full) on the --target web
// package; the first run executes in V8's baseline tier (Liftoff) wherever a function's one
// call holds its loop, since wasm has no on-stack replacement, and later runs in optimised
// code. Prints JSON: each run's time and per-step times, and first / second.
// usage: node scripts/bench-first-run.mjs   (LEVEL, RUNS from the environment)
import { readFileSync } from 'node:fs';
import { initSync, default_scenario, run_scenario } from '../pkg/spaceframe.js';

initSync({ module: readFileSync(new URL('../pkg/spaceframe_bg.wasm', import.meta.url)) });
const level = process.env.LEVEL || 'full';
const scenario = default_scenario('airport');
const runs = [];
for (let k = 0; k < Math.max(2, Number(process.env.RUNS || 3)); k++) {
  const t = performance.now();
  const run = run_scenario(scenario, level, () => {});
  const ms = performance.now() - t;
  const report = JSON.parse(run.report_json());
  run.free();
  const steps = Object.fromEntries(report.steps.map((s) => [s.step, Math.round(s.time_ms)]));
  runs.push({ ms: Math.round(ms), steps });
}
console.log(JSON.stringify({
  benchmark: 'first-run', level, engine: `node ${process.version}`, runs,
  first_over_second: +(runs[0].ms / runs[1].ms).toFixed(3),
}));
