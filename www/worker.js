// The solver worker: loads the wasm package and answers one message at a time, so the page
// never blocks on geometry. Protocol (mirrored in main.js):
//   page -> worker  {type: 'defaults', id, which}                 'airport' | 'small'
//                   {type: 'run', id, scenario, level, warm}       scenario JSON text; the steps whose
//                                                                  inputs are unchanged are taken from the
//                                                                  last result; warm: form finding starts
//                                                                  from its form
//                   {type: 'export', id, format, colorBy, members} 'glb' | 'nodes.csv' | 'bars.csv';
//                                                                  members 'lines' | 'tubes'
//                   {type: 'open', id, bytes, name}                a glTF/GLB from any tool
//                   {type: 'stage', id, name}                      one stage of the last run
//                   {type: 'fault', id, kind}                      'panic' | 'oom' (fault tests)
//   worker -> page  {type: 'ready', version}
//                   {type: 'scenario', id, text}
//                   {type: 'progress', id, step, ms}                 a step starts
//                   {type: 'progress', id, iteration, residual, relative, ms}  form finding
//                   {type: 'model', id, positions, bars, triangles, lengths, kinds, forces,
//                    nodeUids, angleDev, valence, dihedral, checksum, report, warm, relaxIterations,
//                    relaxConverged, ran (labels of the steps that ran), ms,
//                    wasmBytes (the worker's wasm memory: its peak, memory never shrinks)}
//                    (arrays transferred)
//                   {type: 'file', id, name, mime, bytes}
//                   {type: 'imported', id, name, positions, bars, triangles, lengths, checksum, ms,
//                    barProps: {columns, enums, values}}  (the file's bar table, if any)
//                   {type: 'error', id, message, fatal}  fatal: the worker must be restarted
// Cancelling is terminating this worker (the page starts a fresh one): a run is one call.
import init, { version, default_scenario, run_scenario, open_gltf, fault } from './pkg/spaceframe.js';

let wasm = null; // the module's exports: its linear memory only grows, so its size is the peak
const ready = init().then((exports) => { wasm = exports; postMessage({ type: 'ready', version: version() }); });
let last = null; // the last successful ScenarioRun, for exports

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    await ready;
    if (msg.type === 'defaults') {
      postMessage({ type: 'scenario', id: msg.id, text: default_scenario(msg.which) });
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
        type: 'model', id: msg.id, checksum: run.checksum(), report: run.report_json(),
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
      postMessage(out, [out.positions.buffer, out.bars.buffer, out.triangles.buffer, out.lengths.buffer,
        out.kinds.buffer, out.forces.buffer, out.nodeUids.buffer, out.angleDev.buffer, out.valence.buffer,
        out.dihedral.buffer]);
    } else if (msg.type === 'open') {
      const t0 = performance.now();
      const m = open_gltf(new Uint8Array(msg.bytes));
      const out = { type: 'imported', id: msg.id, name: msg.name, checksum: m.checksum(),
        positions: m.take_positions(), bars: m.take_bars(), triangles: m.take_triangles(), lengths: m.take_bar_lengths(),
        barProps: { ...JSON.parse(m.bar_props_json()), values: m.take_bar_props() } };
      m.free();
      out.ms = performance.now() - t0;
      postMessage(out, [out.positions.buffer, out.bars.buffer, out.triangles.buffer, out.lengths.buffer,
        out.barProps.values.buffer]);
    } else if (msg.type === 'fault') {
      fault(msg.kind); // fault injection for the fault tests
      postMessage({ type: 'done', id: msg.id });
    } else if (msg.type === 'stage') {
      if (!last) throw new Error('run a scenario first');
      const m = last.stage(msg.name);
      const out = { type: 'imported', id: msg.id, name: msg.name, checksum: m.checksum(),
        positions: m.take_positions(), bars: m.take_bars(), triangles: m.take_triangles(), lengths: m.take_bar_lengths() };
      m.free();
      postMessage(out, [out.positions.buffer, out.bars.buffer, out.triangles.buffer, out.lengths.buffer]);
    } else if (msg.type === 'export') {
      if (!last) throw new Error('nothing to export yet: run a scenario first');
      let bytes, mime;
      if (msg.format === 'glb') { bytes = last.glb(msg.colorBy || 'type', msg.members || 'lines'); mime = 'model/gltf-binary'; }
      else if (msg.format === 'nodes.csv') { bytes = new TextEncoder().encode(last.nodes_csv()); mime = 'text/csv'; }
      else if (msg.format === 'bars.csv') { bytes = new TextEncoder().encode(last.bars_csv()); mime = 'text/csv'; }
      else throw new Error(`unknown export format ${JSON.stringify(msg.format)}`);
      postMessage({ type: 'file', id: msg.id, name: `spaceframe-${msg.format === 'glb' ? 'frame.glb' : msg.format}`, mime, bytes }, [bytes.buffer]);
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
