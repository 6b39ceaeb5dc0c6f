// The page <-> solver-worker protocol, written once: the worker, the page's rpc.js and
// the tests import these constructors and lists instead of spelling messages themselves.
// Every request carries an `id`; the worker answers it with one reply of the same id
// (after any number of `progress` messages), or with an `error`.

// page -> worker
export const request = {
  // A named scenario's JSON text: which = 'airport' | 'paper' | 'small' (scenario::NAMED).
  defaults: (which) => ({ type: 'defaults', which }),
  // Run a scenario (JSON text) at level 'review' | 'full' | K | 'preview:' + level (a drag
  // preview); steps whose inputs are unchanged are taken from the last result; warm: form
  // finding starts from its form.
  run: (scenario, level, warm) => ({ type: 'run', scenario, level: String(level), warm: !!warm }),
  // Export the last result: format 'glb' | 'nodes.csv' | 'bars.csv'; members 'lines' | 'tubes'.
  export: (format, colorBy, members) => ({ type: 'export', format, colorBy, members }),
  // Open a glTF/GLB from any tool (bytes: an ArrayBuffer or typed array).
  open: (bytes, name) => ({ type: 'open', bytes, name }),
  // One stage of the last run, as a mesh.
  stage: (name) => ({ type: 'stage', name }),
  // Fault injection for the fault tests: kind 'panic' | 'oom'.
  fault: (kind) => ({ type: 'fault', kind }),
};

// worker -> page: the reply types (besides 'ready' {version} once loaded, 'progress'
// {step, ms} when a step starts or {iteration, residual, relative, ms} while form finding,
// and 'error' {message, fatal}: fatal means the worker must be restarted).
export const REPLY = {
  scenario: 'scenario', // {text}
  model: 'model', // MODEL_ARRAYS and {checksum, report, warm, relaxIterations,
  //                 relaxConverged, ran (labels of the steps that ran), ms, wasmBytes}
  imported: 'imported', // IMPORTED_ARRAYS and {name, checksum, ms, barProps?}
  file: 'file', // {name, mime, bytes}
  done: 'done', // a fault request that returned
};

// The typed arrays of a 'model' reply (transferred, not copied).
export const MODEL_ARRAYS = ['positions', 'bars', 'triangles', 'lengths', 'kinds', 'forces',
  'nodeUids', 'angleDev', 'valence', 'dihedral'];

// The typed arrays of an 'imported' reply.
export const IMPORTED_ARRAYS = ['positions', 'bars', 'triangles', 'lengths'];

// The buffers to transfer with a reply: its arrays named in `names` (and nested ones given
// as extra arrays).
export function transferables(msg, names, extra = []) {
  return [...names.map((n) => msg[n].buffer), ...extra.map((a) => a.buffer)];
}
