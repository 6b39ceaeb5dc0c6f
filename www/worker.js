// The solver worker: loads the wasm package and answers one message at a time, so the page
// never blocks on geometry. The messages are protocol.js's (written once, for the page,
// this worker and the tests). Cancelling is terminating this worker (the page starts a
// fresh one): a run is one call.
import init, {
  version, default_scenario, run_scenario, open_gltf, fault,
} from './pkg/spaceframe.js';
import { REPLY, MODEL_ARRAYS, IMPORTED_ARRAYS, transferables } from './protocol.js';

let wasm = null; // the module's exports: its linear memory only grows, so its size is the peak
const ready = init().then((exports) => {
  wasm = exports;
  postMessage({ type: 'ready', version: version() });
});
let last = null; // the last successful ScenarioRun, for exports

// A run of the scenario; progress is posted as each step ends and while form finding runs.
function run(msg) {
  const t0 = performance.now();
  const ms = () => performance.now() - t0;
  // The pipeline calls back with a step name, or (iteration, residual, relative) while
  // relaxing.
  const onStep = (step, residual, relative) => postMessage(typeof step === 'string'
    ? { type: 'progress', id: msg.id, step, ms: ms() }
    : { type: 'progress', id: msg.id, iteration: step, residual, relative, ms: ms() });
  // What-if edits build on the last result: unchanged steps are kept (exactly), and form
  // finding warm-starts from its form on request (same plan only).
  const r = last ? last.rerun(msg.scenario, String(msg.level), !!msg.warm, onStep)
    : run_scenario(msg.scenario, String(msg.level), onStep);
  const out = {
    type: REPLY.model, id: msg.id, checksum: r.checksum(), report: r.report_json(),
    warm: r.warm_started(), relaxIterations: r.relax_iterations(),
    relaxConverged: r.relax_converged(), ran: r.steps_ran(),
    positions: r.take_positions(), bars: r.take_bars(), triangles: r.take_triangles(),
    lengths: r.take_lengths(), kinds: r.take_kinds(), forces: r.take_forces(),
    nodeUids: r.take_node_uids(), angleDev: r.take_angle_dev(), valence: r.take_valence(),
    dihedral: r.take_dihedral(),
  };
  out.ms = ms();
  out.wasmBytes = wasm.memory.buffer.byteLength;
  last?.free();
  last = r;
  postMessage(out, transferables(out, MODEL_ARRAYS));
}

// A mesh (an opened file or a stage of the last run) as the page draws it.
function meshReply(msg, m) {
  return {
    type: REPLY.imported, id: msg.id, name: msg.name, checksum: m.checksum(),
    positions: m.take_positions(), bars: m.take_bars(), triangles: m.take_triangles(),
    lengths: m.take_bar_lengths(),
  };
}

function open(msg) {
  const t0 = performance.now();
  const m = open_gltf(new Uint8Array(msg.bytes));
  const out = meshReply(msg, m);
  out.barProps = { ...JSON.parse(m.bar_props_json()), values: m.take_bar_props() };
  m.free();
  out.ms = performance.now() - t0;
  postMessage(out, transferables(out, IMPORTED_ARRAYS, [out.barProps.values]));
}

function stage(msg) {
  if (!last) throw new Error('run a scenario first');
  const m = last.stage(msg.name);
  const out = meshReply(msg, m);
  m.free();
  postMessage(out, transferables(out, IMPORTED_ARRAYS));
}

// The bytes and MIME type of an export of the last run.
function exportBytes(msg) {
  const text = (t) => new TextEncoder().encode(t);
  if (msg.format === 'glb') {
    return [last.glb(msg.colorBy || 'type', msg.members || 'lines'), 'model/gltf-binary'];
  }
  if (msg.format === 'nodes.csv') return [text(last.nodes_csv()), 'text/csv'];
  if (msg.format === 'bars.csv') return [text(last.bars_csv()), 'text/csv'];
  throw new Error(`unknown export format ${JSON.stringify(msg.format)}`);
}

function exportFile(msg) {
  if (!last) throw new Error('nothing to export yet: run a scenario first');
  const [bytes, mime] = exportBytes(msg);
  const name = `spaceframe-${msg.format === 'glb' ? 'frame.glb' : msg.format}`;
  postMessage({ type: REPLY.file, id: msg.id, name, mime, bytes }, [bytes.buffer]);
}

function dispatch(msg) {
  if (msg.type === 'defaults') {
    postMessage({ type: REPLY.scenario, id: msg.id, text: default_scenario(msg.which) });
  } else if (msg.type === 'run') {
    run(msg);
  } else if (msg.type === 'open') {
    open(msg);
  } else if (msg.type === 'fault') {
    fault(msg.kind); // fault injection for the fault tests
    postMessage({ type: REPLY.done, id: msg.id });
  } else if (msg.type === 'stage') {
    stage(msg);
  } else if (msg.type === 'export') {
    exportFile(msg);
  } else {
    throw new Error(`unknown message type ${JSON.stringify(msg.type)}`);
  }
}

self.onmessage = async (event) => {
  const msg = event.data;
  try {
    await ready;
    dispatch(msg);
  } catch (err) {
    // A trap (a Rust panic or an abort, e.g. out of memory) leaves the module unusable:
    // the page restarts this worker.
    const fatal = err instanceof WebAssembly.RuntimeError;
    const message = fatal ? `the solver crashed (${err.message}); it was restarted`
      : String(err && err.message || err);
    postMessage({ type: 'error', id: msg.id, message, fatal });
  }
};
