// The solver worker: loads the wasm package and answers one message at a time, so the page
// never blocks on geometry. The messages are protocol.js's (written once, for the page,
// this worker and the tests). Cancelling is terminating this worker (the page starts a
// fresh one): a run is one call.
import init, { version, default_scenario, run_scenario, open_gltf, fault } from './pkg/spaceframe.js';
import { REPLY, MODEL_ARRAYS, IMPORTED_ARRAYS, transferables } from './protocol.js';

let wasm = null; // the module's exports: its linear memory only grows, so its size is the peak
const ready = init().then((exports) => { wasm = exports; postMessage({ type: 'ready', version: version() }); });
let last = null; // the last successful ScenarioRun, for exports

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    await ready;
    if (msg.type === 'defaults') {
      postMessage({ type: REPLY.scenario, id: msg.id, text: default_scenario(msg.which) });
    } else if (msg.type === 'run') {
      const t0 = performance.now();
      // The pipeline calls back with a step name, or (iteration, residual, relative) while relaxing.
      const onStep = (step, residual, relative) => postMessage(typeof step === 'string'
        ? { type: 'progress', id: msg.id, step, ms: performance.now() - t0 }
        : { type: 'progress', id: msg.id, iteration: step, residual, relative, ms: performance.now() - t0 });
      // What-if edits build on the last result: unchanged steps are kept (exactly), and form
      // finding warm-starts from its form on request (same plan only).
      const run = last ? last.rerun(msg.scenario, String(msg.level), !!msg.warm, onStep)
        : run_scenario(msg.scenario, String(msg.level), onStep);
      const out = {
        type: REPLY.model, id: msg.id, checksum: run.checksum(), report: run.report_json(),
        warm: run.warm_started(), relaxIterations: run.relax_iterations(),
        relaxConverged: run.relax_converged(), ran: run.steps_ran(),
        positions: run.take_positions(), bars: run.take_bars(), triangles: run.take_triangles(),
        lengths: run.take_lengths(), kinds: run.take_kinds(), forces: run.take_forces(), nodeUids: run.take_node_uids(),
        angleDev: run.take_angle_dev(), valence: run.take_valence(), dihedral: run.take_dihedral(),
      };
      out.ms = performance.now() - t0;
      out.wasmBytes = wasm.memory.buffer.byteLength;
      last?.free();
      last = run;
      postMessage(out, transferables(out, MODEL_ARRAYS));
    } else if (msg.type === 'open') {
      const t0 = performance.now();
      const m = open_gltf(new Uint8Array(msg.bytes));
      const out = { type: REPLY.imported, id: msg.id, name: msg.name, checksum: m.checksum(),
        positions: m.take_positions(), bars: m.take_bars(), triangles: m.take_triangles(),
        lengths: m.take_bar_lengths(),
        barProps: { ...JSON.parse(m.bar_props_json()), values: m.take_bar_props() } };
      m.free();
      out.ms = performance.now() - t0;
      postMessage(out, transferables(out, IMPORTED_ARRAYS, [out.barProps.values]));
    } else if (msg.type === 'fault') {
      fault(msg.kind); // fault injection for the fault tests
      postMessage({ type: REPLY.done, id: msg.id });
    } else if (msg.type === 'stage') {
      if (!last) throw new Error('run a scenario first');
      const m = last.stage(msg.name);
      const out = { type: REPLY.imported, id: msg.id, name: msg.name, checksum: m.checksum(),
        positions: m.take_positions(), bars: m.take_bars(), triangles: m.take_triangles(),
        lengths: m.take_bar_lengths() };
      m.free();
      postMessage(out, transferables(out, IMPORTED_ARRAYS));
    } else if (msg.type === 'export') {
      if (!last) throw new Error('nothing to export yet: run a scenario first');
      let bytes, mime;
      if (msg.format === 'glb') { bytes = last.glb(msg.colorBy || 'type', msg.members || 'lines'); mime = 'model/gltf-binary'; }
      else if (msg.format === 'nodes.csv') { bytes = new TextEncoder().encode(last.nodes_csv()); mime = 'text/csv'; }
      else if (msg.format === 'bars.csv') { bytes = new TextEncoder().encode(last.bars_csv()); mime = 'text/csv'; }
      else throw new Error(`unknown export format ${JSON.stringify(msg.format)}`);
      const name = `spaceframe-${msg.format === 'glb' ? 'frame.glb' : msg.format}`;
      postMessage({ type: REPLY.file, id: msg.id, name, mime, bytes }, [bytes.buffer]);
    } else {
      throw new Error(`unknown message type ${JSON.stringify(msg.type)}`);
    }
  } catch (err) {
    // A trap (a Rust panic or an abort, e.g. out of memory) leaves the module unusable:
    // the page restarts this worker.
    const fatal = err instanceof WebAssembly.RuntimeError;
    const message = fatal ? `the solver crashed (${err.message}); it was restarted` : String(err && err.message || err);
    postMessage({ type: 'error', id: msg.id, message, fatal });
  }
};
