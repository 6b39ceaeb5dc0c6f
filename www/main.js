// The studio page: owns the DOM and the renderer; all geometry comes from the worker.
import init, {
  create_viewer, bar_colours, bar_displacement, model_limit_bytes, check_model_size, step_labels,
  move_funnel,
} from './pkg/spaceframe.js';
import { encodeLink, decodeLink } from './share.js';
import { createPlanEditor } from './plan.js';
import { decodeMeshopt } from './meshopt.js';
import { request } from './protocol.js';
import { createSolver } from './rpc.js';
import { drawResiduals, drawValence, drawHistogram } from './charts.js';

const $ = (id) => document.getElementById(id);
const statusEl = $('status');

// What end-to-end tests (and curious users, from the console) can read.
const studio = (window.studio = {
  state: 'starting', backend: null, adapter: null, model: null, error: null, frames: 0,
  progress: [], picked: null, runs: 0, share: null, linkCheck: null,
});

function setState(state, text) {
  studio.state = state;
  document.body.dataset.state = state;
  if (text !== undefined) statusEl.textContent = text;
}

function fail(message) {
  studio.error = message;
  // The last good model stays on screen; only the status changes.
  setState('error', `error: ${message}`);
}

window.addEventListener('error', (e) => fail(e.message));
window.addEventListener('unhandledrejection', (e) => fail(String(e.reason && e.reason.message || e.reason)));

let viewer = null;
let canvas = $('canvas');
let framePending = false;
let current = null; // the model on screen: typed arrays + report
let previous = null; // the variant before it, for the displacement comparison
let scenarioText = null; // the scenario the model on screen came from (with edits applied)
const undoStack = [];
const redoStack = [];

function physicalSize(el) {
  const dpr = window.devicePixelRatio || 1;
  return [Math.max(1, Math.round(el.clientWidth * dpr)), Math.max(1, Math.round(el.clientHeight * dpr))];
}

// Level of detail while the view moves: when a full frame took longer than 50 ms to show
// (a big frame on a slow GPU), orbiting, panning and zooming draw an evenly thinned
// 100,000 bars; the full frame comes back when the pointer is released (or 250 ms after
// the last wheel step). `?lod=off` always draws everything, `?lod=on` always thins.
const lod = (studio.lod = { mode: new URLSearchParams(location.search).get('lod') || 'auto', fullFrameMs: 0, thinned: false, timer: 0 });

function moving(held) {
  if (!viewer) return;
  clearTimeout(lod.timer);
  const thin = lod.mode === 'on' || (lod.mode === 'auto' && lod.fullFrameMs > 50);
  if (thin !== lod.thinned) { viewer.set_interactive(thin); lod.thinned = thin; }
  if (!held) lod.timer = setTimeout(stopped, 250);
}

function stopped() {
  clearTimeout(lod.timer);
  if (!lod.thinned || !viewer) return;
  viewer.set_interactive(false);
  lod.thinned = false;
  requestFrame();
}

function drawNow() {
  const [w, h] = physicalSize(canvas);
  if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
  viewer.resize(w, h);
  const t = performance.now();
  const full = !lod.thinned;
  viewer.render();
  studio.frames += 1;
  studio.lastFrame = { thinned: !full, interactiveBars: viewer.interactive_bars() };
  // The next animation frame comes once this one is shown: its cost, GPU included.
  if (full) requestAnimationFrame(() => { lod.fullFrameMs = performance.now() - t; });
}

function requestFrame() {
  if (framePending || !viewer) return;
  framePending = true;
  requestAnimationFrame(() => {
    framePending = false;
    try { drawNow(); } catch (err) { fail(String(err && err.message || err)); }
  });
}

async function createViewer() {
  const wanted = new URLSearchParams(location.search).get('backend') || 'auto';
  const [w, h] = physicalSize(canvas);
  try {
    return await create_viewer(canvas, wanted, w, h);
  } catch (err) {
    if (wanted !== 'auto') throw err;
    // A canvas that once gave out a WebGPU context cannot give a WebGL2 one: start afresh.
    console.warn(`WebGPU path failed (${err && err.message || err}); falling back to WebGL2`);
    const fresh = canvas.cloneNode(false);
    canvas.replaceWith(fresh);
    canvas = fresh;
    return await create_viewer(canvas, 'webgl', w, h);
  }
}

// ---- the worker -------------------------------------------------------------------------

let solver = null; // rpc.js: the worker and its requests

function startWorker() {
  solver = createSolver({
    onReady: (version) => { studio.solverVersion = version; },
    onFatal: (message) => { studio.workerRestarts = solver.restarts; fail(message); },
    onFailure: (message) => fail(message),
  });
}

// A fresh worker (after a cancel or a crash); requests still waiting are rejected.
function restartWorker(why) {
  solver.restart(why);
  studio.workerRestarts = solver.restarts;
}

// Fault injection for the fault tests (never called by the page itself).
studio.fault = (kind) => ask(request.fault(kind));

const ask = (message, onProgress) => solver.ask(message, onProgress);

function cancel() {
  // A run is one call inside the worker: cancelling terminates it and starts a fresh one.
  restartWorker('cancelled');
  setState(current ? 'ready' : 'error', current ? 'cancelled; the last model stays' : 'cancelled');
}

// ---- scenario editing -------------------------------------------------------------------

function edited(text) {
  const sc = JSON.parse(text);
  const num = (id) => Number($(id).value);
  sc.loads.gravity = num('gravity') * 1000;
  sc.loads.side_pressure = num('side-pressure') * 1000;
  sc.frame.min = num('depth-min');
  sc.frame.max = Math.max(sc.frame.max, sc.frame.min);
  // The move (its mirror partner's too, in a symmetric scenario) is the crate's.
  const moved = move_funnel(JSON.stringify(sc), num('funnel'), num('funnel-dx'), num('funnel-dy'));
  return JSON.stringify(JSON.parse(moved), null, 1);
}

// The edit controls' values, to tell whether the user changed them while a run solved.
const EDIT_CONTROLS = ['gravity', 'side-pressure', 'depth-min', 'funnel', 'funnel-dx', 'funnel-dy'];
const controlValues = () => EDIT_CONTROLS.map((id) => $(id).value).join('|');

function fillControls(text) {
  const sc = JSON.parse(text);
  $('gravity').value = sc.loads.gravity / 1000;
  $('side-pressure').value = sc.loads.side_pressure / 1000;
  $('depth-min').value = sc.frame.min;
  $('funnel').max = sc.funnels.length - 1;
  $('funnel-dx').value = 0;
  $('funnel-dy').value = 0;
  plan.setScenario(sc);
}

// Dragging a funnel on the plan fills the numeric fields; letting go re-solves.
const plan = (studio.plan = createPlanEditor($('plan'), {
  onMove: (k, dx, dy) => {
    $('funnel').value = k; $('funnel-dx').value = dx; $('funnel-dy').value = dy;
    previewDrag();
  },
  onCommit: () => {
    preview.lastDrag = { drawn: preview.drawn, perSecond: preview.perSecond };
    preview.drawn = 0;
    preview.pending = false; // no preview after the commit (it would supersede it)
    runEdit();
  },
}));

// Run the scenario as the controls edit it (form finding warm-started where it can).
function runEdit() {
  if (baseText) run(edited(scenarioText ?? baseText), { warm: true });
}

// Live drag: while a funnel moves, a coarse preview (one PTQ level below the one on screen)
// re-solves and redraws as soon as the last one is drawn, always with the newest position;
// letting go runs the level on screen (a newer run: a preview still solving is not drawn).
const preview = (studio.preview = { busy: false, pending: false, drawn: 0, startedAt: 0 });
async function previewDrag() {
  if (!baseText) return;
  if (preview.busy) { preview.pending = true; return; }
  preview.busy = true;
  if (!preview.drawn) preview.startedAt = performance.now();
  try {
    do {
      preview.pending = false;
      await run(edited(scenarioText ?? baseText), { push: false, preview: true });
    } while (preview.pending);
  } finally {
    preview.busy = false;
  }
}

// One PTQ level below the level on screen.
function previewLevel() {
  const level = $('level').value;
  const topo = JSON.parse(scenarioText ?? baseText).topology;
  const k = { review: topo.review_level, full: topo.full_level }[level] ?? Number(level);
  return String(Math.max(0, k - 1));
}
for (const id of ['funnel', 'funnel-dx', 'funnel-dy']) {
  $(id).addEventListener('input', () => plan.select(Number($('funnel').value), Number($('funnel-dx').value), Number($('funnel-dy').value)));
}

let STEPS = []; // the pipeline's step labels, from the library (pipeline::Step::ALL) once loaded

// Steps before `done` are done; with `ran` (the labels of the steps that ran) the others
// are marked as kept from the previous run.
function showProgress(done, active, ran = null) {
  $('progress').value = done;
  $('progress').max = STEPS.length;
  const state = (s, i) => {
    if (i >= done) return i === done && active ? 'active' : '';
    return ran && !ran.includes(s) ? 'done kept' : 'done';
  };
  $('steps').replaceChildren(...STEPS.map((s, i) => Object.assign(document.createElement('li'), {
    textContent: s, className: state(s, i), title: state(s, i).includes('kept') ? 'unchanged: kept from the previous run' : '',
  })));
}

let runSerial = 0; // the newest run: an older one that finishes later is never drawn

async function run(text, options = {}) {
  const { push = true, expectChecksum = null, warm = false, preview = false } = options;
  const serial = ++runSerial;
  const level = preview ? previewLevel() : $('level').value;
  setState('solving', `${studio.backend}: solving at level ${level}…`);
  studio.progress = [];
  showProgress(0, true);
  try {
    studio.residuals = [];
    const t0 = performance.now();
    const sent = controlValues();
    const msg = await ask(request.run(text, level, warm), (p) => {
      if (p.step === undefined) {
        studio.residuals.push([p.iteration, p.residual]);
        drawResiduals($('residuals'), studio.residuals || []);
        const step = studio.progress.at(-1); // form finding's label
        statusEl.textContent = `${studio.backend}: ${step} iteration ${p.iteration}, ` +
          `residual ${p.residual.toExponential(2)} N`;
        return;
      }
      studio.progress.push(p.step);
      showProgress(studio.progress.length - 1, true);
      statusEl.textContent = `${studio.backend}: ${p.step} (${(p.ms / 1000).toFixed(1)} s)`;
    });
    if (serial !== runSerial) { studio.superseded = (studio.superseded || 0) + 1; return; }
    showProgress(STEPS.length, false, msg.ran);
    if (preview) { showPreview(msg); return; }
    if (push && scenarioText !== null) { undoStack.push(scenarioText); redoStack.length = 0; }
    scenarioText = studio.scenarioText = text;
    // A result never overwrites what was typed while it solved (the next run takes that).
    if (controlValues() === sent) fillControls(text);
    else plan.setScenario(JSON.parse(text));
    const received = performance.now();
    showModel(msg);
    // Where an edit's time goes: the worker's run, the message to the page, showing it,
    // and the first frame drawn with it.
    const edit = (studio.lastEdit = {
      worker_ms: msg.ms, received_ms: received - t0, shown_ms: performance.now() - t0,
    });
    requestAnimationFrame(() => { edit.frame_ms = performance.now() - t0; });
    if (expectChecksum) {
      studio.linkCheck = { expected: expectChecksum, got: msg.checksum, matches: expectChecksum === msg.checksum };
      $('share-status').textContent = studio.linkCheck.matches
        ? `link checksum ${expectChecksum} matches`
        : `link checksum ${expectChecksum} differs from this result ${msg.checksum}`;
    }
  } catch (err) {
    if (serial === runSerial) fail(String(err && err.message || err));
  }
}

// ---- the model on screen ----------------------------------------------------------------

function colourBy() { return $('colour-by').value; }

const LEGEND = {
  type: ['bar type', '', 1, 0], length: ['bar length', ' m', 1, 2], bin: ['strut-length bin (5 mm)', '', 1, 0],
  force: ['relaxed force', ' kN', 1e-3, 1], angle: ['deviation from 60° (top chords)', '°', 1, 1],
  valence: ['node valence (larger end)', '', 1, 0],
  dihedral: ['cladding dihedral angle (top chords)', '°', 1, 1], displacement: ['displacement from the previous variant', ' m', 1, 3],
};

/** The per-bar values a colouring shows (null when it is not available). */
function valuesFor(mode) {
  if (mode === 'length' || mode === 'bin' || mode === 'type') return current.lengths;
  if (mode === 'force') return current.forces;
  if (mode === 'angle') return current.angleDev || null;
  if (mode === 'valence') return current.valence || null;
  if (mode === 'dihedral') return current.dihedral || null;
  if (mode === 'displacement') {
    if (!previous) return null;
    try { return bar_displacement(previous.positions, current.positions, current.bars); } catch { return null; }
  }
  return null;
}

let stageView = null; // another stage on screen instead of the frame (its buffers)

async function showStage(name) {
  if (name === 'frame' || !current || current.imported) {
    stageView = null;
    studio.stage = 'frame';
    applyColours();
    if (studio.model?.counts) statusEl.textContent = `${studio.backend} · ${studio.model.counts.nodes} nodes · ${studio.model.counts.bars} bars`;
    return;
  }
  try {
    const msg = await ask(request.stage(name));
    stageView = msg;
    const c = bar_colours('values', msg.lengths, new Uint8Array(msg.lengths.length));
    viewer.set_model_rgba(msg.positions, msg.bars, msg.triangles, c.subarray(0, c.length - 2));
    studio.stage = name;
    statusEl.textContent = `${studio.backend} · stage ${name}: ${msg.positions.length / 3} nodes · ${msg.bars.length / 2} bars · ${msg.triangles.length / 3} triangles`;
    requestFrame();
  } catch (err) { fail(err.message); }
}

/** The per-bar values of `mode` for another model on screen (null when it has none). */
function valuesOf(model, mode) {
  if (mode === 'force') return model.forces || null;
  if (mode === 'angle') return model.angleDev || null;
  if (mode === 'valence') return model.valence || null;
  if (mode === 'dihedral') return model.dihedral || null;
  if (mode === 'displacement') return null;
  return model.lengths;
}

/** The bars and colours of `model` to draw: only the shown bar types, plus node glyphs
 *  (zero-length bars draw as squares of the bar width). */
function shownBars(model, c) {
  const n = model.bars.length / 2;
  const show = [$('show-top').checked, $('show-diagonal').checked, $('show-bottom').checked];
  let bars = model.bars, colours = c;
  if (!show.every(Boolean)) {
    const keep = [];
    for (let b = 0; b < n; b++) if (show[model.kinds[b]]) keep.push(b);
    bars = new Uint32Array(2 * keep.length);
    colours = new Uint32Array(keep.length);
    keep.forEach((b, k) => { bars[2 * k] = model.bars[2 * b]; bars[2 * k + 1] = model.bars[2 * b + 1]; colours[k] = c[b]; });
  }
  if ($('show-nodes').checked) {
    const nodes = model.positions.length / 3;
    const withNodes = new Uint32Array(bars.length + 2 * nodes);
    withNodes.set(bars);
    const nodeColours = new Uint32Array(colours.length + nodes);
    nodeColours.set(colours);
    for (let i = 0; i < nodes; i++) {
      withNodes[bars.length + 2 * i] = i;
      withNodes[bars.length + 2 * i + 1] = i;
      nodeColours[colours.length + i] = 0x1d2733ff;
    }
    bars = withNodes;
    colours = nodeColours;
  }
  return [bars, colours];
}

// ---- review views ------------------------------------------------------------------------

// Views chosen for review, from the scenario and the report: the whole building from above
// the landside, the hall from eye level under its largest span, the tip of the longest pier,
// and a funnel's foot. Falls back to fitting the model when it has no report (a file).
function namedView(name) {
  if (!viewer) return false;
  const r = current && !current.imported && studio.model && studio.model.report;
  const sc = (() => { try { return JSON.parse(scenarioText) || {}; } catch { return {}; } })();
  const funnels = sc.funnels || [];
  viewer.fit();
  if (name === 'overview' || !r || !funnels.length) {
    viewer.standard_view('overview');
    viewer.zoom(1.6);
    studio.view = r ? name : 'overview';
    return true;
  }
  const [sx, sy] = r.max_clear_span_at;
  const roof = r.max_roof_height_m;
  const eye = 1.7;
  if (name === 'hall') {
    // Under the largest span, looking across it from eye level.
    const d = 0.5 * r.max_clear_span_m;
    const tz = 0.45 * roof;
    viewer.set_camera(sx, sy, tz, d, -Math.PI / 2, Math.asin(Math.max(-0.9, (eye - tz) / d)));
  } else if (name === 'pier') {
    const tip = funnels.reduce((a, f) => (Math.hypot(...f.centre) > Math.hypot(...a.centre) ? f : a));
    const [x, y] = tip.centre;
    viewer.set_camera(x, y, 0.25 * roof, 200, Math.atan2(y, x) + 0.6, 0.1);
  } else if (name === 'funnel') {
    const near = funnels.reduce((a, f) => (Math.hypot(f.centre[0] - sx, f.centre[1] - sy)
      < Math.hypot(a.centre[0] - sx, a.centre[1] - sy) ? f : a));
    const [x, y] = near.centre;
    viewer.set_camera(x, y, 0.5 * near.height, 3 * near.roof_radius, Math.atan2(sy - y, sx - x), 0.12);
  } else if (name === 'bridge') {
    // The first bridge where its fillet meets the sides, from outside and a little above.
    const placed = r.steps.map((s) => s.details && s.details.gates).find((g) => g && g.length);
    if (!placed) return false;
    const [x, y, ax, ay] = placed[0];
    const [b, out] = [sc.bridge, sc.perimeter.width];
    viewer.set_camera(x + out * ax, y + out * ay, b.floor + 0.5 * b.height, 5 * b.width,
      Math.atan2(ay, ax) + 0.8, 0.3);
  } else if (name === 'arches') {
    // The central entry arch from the road, at eye level.
    const arches = sc.arches || [];
    if (!arches.length) return false;
    const a = arches[Math.floor(arches.length / 2)];
    const [x, y] = a.centre;
    viewer.set_camera(x, y, 0.6 * a.clear_height, 1.3 * a.span, Math.atan2(y, x), Math.asin((eye - 0.6 * a.clear_height) / (1.3 * a.span)));
  } else return false;
  studio.view = name;
  return true;
}

function applyColours() {
  if (!current) return;
  if (stageView) { $('stage').value = 'frame'; stageView = null; studio.stage = 'frame'; }
  let mode = colourBy();
  let values = valuesFor(mode);
  if (!values) {
    $('share-status').textContent = mode === 'displacement' ? 'no previous variant with the same nodes to compare with' : `${mode} is not available for this model`;
    $('colour-by').value = mode = 'length';
    values = current.lengths;
  }
  const kind = mode === 'type' ? 'type' : mode === 'bin' ? 'bin' : 'values';
  // Side by side: the previous variant on the left, coloured over the same range (both
  // value arrays go through one colour map).
  const other = $('compare').checked && previous && !previous.imported ? previous : null;
  const otherValues = other && valuesOf(other, mode);
  const n = current.bars.length / 2;
  let c, otherColours = null;
  if (otherValues) {
    const all = new Float32Array(n + otherValues.length);
    all.set(values);
    all.set(otherValues, n);
    const kinds = new Uint8Array(all.length);
    kinds.set(current.kinds);
    kinds.set(other.kinds, n);
    c = bar_colours(kind, all, kinds);
    otherColours = c.subarray(n, c.length - 2);
  } else {
    c = bar_colours(kind, values, current.kinds);
    if (other) otherColours = bar_colours('values', other.lengths, other.kinds).subarray(0, other.bars.length / 2);
  }
  const f32 = new Float32Array(new Uint32Array([c[c.length - 2], c[c.length - 1]]).buffer);
  const [bars, colours] = shownBars(current, c.subarray(0, n));
  current.shownBars = bars === current.bars ? null : bars;
  viewer.set_model_rgba(current.positions, bars, current.triangles, colours);
  // Far bars fade into the surface when their colour is only the type; data colours stay.
  viewer.set_bar_fade(mode === 'type' ? 1 : 0.35);
  if (other) {
    const [ob, oc] = shownBars(other, otherColours);
    viewer.set_compare_rgba(other.positions, ob, other.triangles, oc);
  } else {
    viewer.clear_compare();
  }
  studio.compare = Boolean(other);
  $('compare-labels').hidden = !other;
  if ($('compare').checked && !other) $('share-status').textContent = 'no previous variant to show beside this one yet';
  const [title, units, scale, digits] = LEGEND[mode];
  studio.legend = { mode, min: f32[0], max: f32[1] };
  $('legend').dataset.mode = mode;
  $('legend-title').textContent = title;
  $('legend-lo').textContent = mode === 'type' ? '' : `${(f32[0] * scale).toFixed(digits)}${units}`;
  $('legend-hi').textContent = mode === 'type' ? '' : `${(f32[1] * scale).toFixed(digits)}${units}`;
  requestFrame();
}


// A drag preview: drawn like a model, but the scenario, the controls and undo stay.
function showPreview(msg) {
  showModel(msg);
  studio.model.preview = true;
  preview.drawn += 1;
  const s = (performance.now() - preview.startedAt) / 1000;
  preview.perSecond = preview.drawn / s;
  statusEl.textContent = `preview at PTQ level ${current.reportData.levels}` +
    ` (${preview.perSecond.toFixed(1)} a second); let go to solve the level on screen`;
}

function showModel(msg) {
  const first = !current;
  if (current && !current.imported) previous = current;
  current = msg;
  // Top nodes come first and are the cladding's vertices.
  current.topCount = msg.triangles.reduce((m, v) => Math.max(m, v + 1), 0);
  current.reportData = JSON.parse(msg.report);
  applyColours();
  if (first) namedView('overview');
  const r = current.reportData;
  const f = r.frame;
  const dr = { iterations: msg.relaxIterations, warm_start: msg.warm, converged: msg.relaxConverged };
  studio.runs += 1;
  studio.model = {
    warm: msg.warm, relaxIterations: msg.relaxIterations, ran: msg.ran,
    counts: { nodes: r.nodes, bars: r.bars, faces: msg.triangles.length / 3 },
    checksum: msg.checksum, ms: msg.ms, report: r, legend: studio.legend, wasmBytes: msg.wasmBytes,
  };
  const rows = [
    ['scenario', r.scenario.split(':')[0]], ['PTQ levels', r.levels],
    ['nodes', r.nodes], ['bars', r.bars], ['funnels', r.funnels], ['bridges', r.bridges],
    ['strut lengths (5 mm)', f.length_bins], ['min member angle', `${f.member_angle_min_deg.toFixed(1)}°`],
    ['depth', `${f.depth.min.toFixed(2)}–${f.depth.max.toFixed(2)} m`],
    ['relaxation', `${dr.iterations} it${dr.warm_start ? ' (warm)' : ''}, ${dr.converged ? 'converged' : 'not converged'}`],
    ['max funnel lean', `${Math.max(...r.funnel_report.map((x) => x.lean_deg)).toFixed(2)}°`],
    ['negative slope', `${r.negative_slope_area.toFixed(0)} m²`],
    ['odd valence', `${r.odd_valence.odd} of ${r.odd_valence.interior}: ` + Object.entries(r.odd_valence.by_cause)
      .map(([k, n]) => `${n} ${k.replace(/([a-z])([A-Z])/g, '$1 $2').toLowerCase()}`).join(', ')],
    ['ponding points', r.ponding.minima
      ? `${r.ponding.minima} (deepest ${(r.ponding.deepest_m * 100).toFixed(0)} cm)` : 'none'],
    ['warnings', r.warnings.length ? r.warnings.join('; ') : 'none'],
    ['largest clear span', `${r.max_clear_span_m.toFixed(0)} m`],
    ...r.clearances.map((c) => [`clearance: ${c.name}`, c.violations
      ? `${c.violations} nodes inside, ${c.max_intrusion_m.toFixed(2)} m deep`
      : `kept (${c.margin_m === null ? 'no node inside' : c.margin_m.toFixed(2) + ' m margin'})`]),
    ['cladding dihedral', `max ${r.envelope.dihedral.max_deg.toFixed(1)}°, p99 ${r.envelope.dihedral.p99_deg.toFixed(1)}°`],
    ...r.envelope.seams.map((s) => [`seam ${s.name}`,
      `max ${s.seam.max_deg.toFixed(1)}°, excess ${s.excess_mean_deg.toFixed(1)}°`]),
    ['solve time', `${(msg.ms / 1000).toFixed(2)} s`], ['checksum', msg.checksum],
    ['solver memory (peak)', `${(msg.wasmBytes / 2 ** 20).toFixed(0)} MiB`],
  ];
  $('metrics').tBodies[0].replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    tr.append(Object.assign(document.createElement('td'), { textContent: k }),
      Object.assign(document.createElement('td'), { textContent: String(v) }));
    return tr;
  }));
  drawHistogram($('histogram'), current.lengths);
  drawValence($('valence-chart'), f.valence_top, f.valence_bottom);
  $('undo').disabled = undoStack.length === 0;
  $('redo').disabled = redoStack.length === 0;
  const warn = r.warnings.length ? ` · ⚠ ${r.warnings.length} warning(s): ${r.warnings[0]}` : '';
  setState('ready', `${studio.backend} · ${r.nodes} nodes · ${r.bars} bars · ${(msg.ms / 1000).toFixed(2)} s${warn}`);
  requestFrame();
}



const KINDS = ['top chord', 'diagonal', 'bottom chord'];

function pickAt(clientX, clientY) {
  if (!current) return;
  const rect = canvas.getBoundingClientRect();
  if (stageView) { $('pick').textContent = 'picking works on the frame (Show: frame)'; return; }
  if (current.imported) {
    const dpr = window.devicePixelRatio || 1;
    const b = viewer.pick((clientX - rect.left) * dpr, (clientY - rect.top) * dpr);
    studio.picked = b < 0 ? null : importedBar(b);
    $('pick').textContent = b < 0 ? 'nothing here' : describeImported(studio.picked);
    return;
  }
  const dpr = window.devicePixelRatio || 1;
  let b = viewer.pick((clientX - rect.left) * dpr, (clientY - rect.top) * dpr);
  if (b < 0) { studio.picked = null; $('pick').textContent = 'nothing here'; return; }
  if (current.shownBars) {
    // Map the index among the shown bars back to the frame's bar.
    const [i0, j0] = [current.shownBars[2 * b], current.shownBars[2 * b + 1]];
    if (i0 === j0) {
      const p = current.positions.subarray(3 * i0, 3 * i0 + 3);
      studio.picked = { node: current.nodeUids[i0], position: Array.from(p) };
      $('pick').textContent = `node ${current.nodeUids[i0]} (${i0 < current.topCount ? 'top' : 'bottom'} layer) · ` +
        `(${p[0].toFixed(2)}, ${p[1].toFixed(2)}, ${p[2].toFixed(2)}) m`;
      return;
    }
    for (let k = 0; k < current.bars.length / 2; k++) if (current.bars[2 * k] === i0 && current.bars[2 * k + 1] === j0) { b = k; break; }
  }
  const [i, j] = [current.bars[2 * b], current.bars[2 * b + 1]];
  const force = current.forces[b];
  studio.picked = {
    bar: b, kind: KINDS[current.kinds[b]], length: current.lengths[b],
    nodes: [current.nodeUids[i], current.nodeUids[j]], force: Number.isNaN(force) ? null : force,
  };
  $('pick').textContent = `bar ${b} (${studio.picked.kind}) · nodes ${studio.picked.nodes.join('–')} · ` +
    `${studio.picked.length.toFixed(3)} m` + (studio.picked.force === null ? '' : ` · ${(force / 1000).toFixed(1)} kN`);
}

// ---- opening other models --------------------------------------------------------------

// An opened bar: its file properties (EXT_structural_metadata) when the file has them.
function importedBar(b) {
  const p = current.barProps;
  const bar = { bar: b, length: current.lengths[b], nodes: [current.bars[2 * b], current.bars[2 * b + 1]] };
  if (!p) return bar;
  const row = p.values.subarray(b * p.columns.length, (b + 1) * p.columns.length);
  const get = (name) => row[p.columns.indexOf(name)];
  const named = (name) => (p.enums[name] || {})[String(get(name))] ?? null;
  if (Number.isNaN(get('id'))) return bar;
  const force = get('force');
  return {
    ...bar, id: get('id'), kind: named('kind'), part: named('part'), nodes: [get('node_a'), get('node_b')],
    length: get('length'), force: Number.isNaN(force) ? null : force, section: get('section'),
  };
}

function describeImported(p) {
  if (p.id === undefined) return `bar ${p.bar} · nodes ${p.nodes.join('–')} · ${p.length.toFixed(3)} m`;
  return `bar ${p.id} (${p.kind}, ${p.part}) · nodes ${p.nodes.join('–')} · ${p.length.toFixed(3)} m` +
    ` · ⌀ ${(p.section * 1000).toFixed(0)} mm` + (p.force === null ? '' : ` · ${(p.force / 1000).toFixed(1)} kN`);
}

async function openModel(bytes, name) {
  try {
    check_model_size(bytes.byteLength);
  } catch (err) {
    fail(`${name}: ${err.message}`);
    return;
  }
  setState('solving', `opening ${name}…`);
  try {
    const msg = await ask(request.open(await decodeMeshopt(bytes), name));
    const n = msg.bars.length / 2;
    current = {
      ...msg, imported: true, kinds: new Uint8Array(n), forces: new Float32Array(n).fill(NaN),
      nodeUids: Float64Array.from({ length: msg.positions.length / 3 }, (_, i) => i),
      barProps: msg.barProps && msg.barProps.values.length ? msg.barProps : null,
    };
    if (colourBy() === 'force') $('colour-by').value = 'length';
    applyColours();
    viewer.fit();
    studio.runs += 1;
    studio.model = { imported: name, counts: { nodes: msg.positions.length / 3, bars: n, faces: msg.triangles.length / 3 }, checksum: msg.checksum, ms: msg.ms, legend: studio.legend };
    $('metrics').tBodies[0].replaceChildren(...[['opened', name], ['nodes', msg.positions.length / 3], ['bars', n], ['triangles', msg.triangles.length / 3], ['checksum', msg.checksum]].map(([k, v]) => {
      const tr = document.createElement('tr');
      tr.append(Object.assign(document.createElement('td'), { textContent: k }), Object.assign(document.createElement('td'), { textContent: String(v) }));
      return tr;
    }));
    if (n) drawHistogram($('histogram'), current.lengths);
    setState('ready', `${studio.backend} · ${name}: ${msg.positions.length / 3} nodes · ${n} bars · ${msg.triangles.length / 3} triangles`);
    requestFrame();
  } catch (err) {
    fail(`${name}: ${err.message}`);
  }
}

// A static site may ship the default airport prebuilt (scripts/build-site.sh PREBUILT=1):
// shown at once, while the worker solves the live model that replaces it.
async function showPrebuilt() {
  if (!PREBUILT_MODEL) return;
  try {
    const abort = new AbortController();
    const res = await fetch(PREBUILT_MODEL, { signal: abort.signal });
    if (!res.ok || !(res.headers.get('content-type') || '').includes('gltf')) return;
    await openModel(await readCapped(res, abort), `${PREBUILT_MODEL} (prebuilt; solving the live model…)`);
    studio.prebuilt = true;
  } catch { /* no prebuilt model: solve as usual */ }
}

// Named by the site build in a <meta> tag, so a server without one is never asked for it.
const PREBUILT_MODEL = document.querySelector('meta[name="spaceframe-prebuilt"]')?.content;

// A download's body, refused from its stated length, or stopped as soon as it streams past
// the studio's limit (a server may send no length, or a wrong one); either way the
// download is aborted, so nothing more is fetched.
async function readCapped(res, abort) {
  const limit = model_limit_bytes();
  const chunks = [];
  let total = Number(res.headers.get('content-length') || 0);
  try {
    check_model_size(total);
    const reader = res.body.getReader();
    for (total = 0; ;) {
      const { done, value } = await reader.read();
      if (done) break;
      total += value.byteLength;
      if (total > limit) check_model_size(total);
      chunks.push(value);
    }
  } catch (err) {
    abort.abort();
    throw err;
  }
  const out = new Uint8Array(total);
  let at = 0;
  for (const c of chunks) { out.set(c, at); at += c.byteLength; }
  return out.buffer;
}

async function openUrl(url) {
  try {
    const abort = new AbortController();
    const res = await fetch(url, { signal: abort.signal });
    if (!res.ok) throw new Error(`HTTP ${res.status}`);
    const name = url.startsWith('data:') ? 'model from a data URL' : url.split('/').pop();
    await openModel(await readCapped(res, abort), name);
  } catch (err) {
    fail(`could not open ${url.slice(0, 60)}: ${err.message}`);
  }
}

// ---- exports and sharing ----------------------------------------------------------------

function download(name, blob) {
  const a = Object.assign(document.createElement('a'), { href: URL.createObjectURL(blob), download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 10_000);
}

async function exportFile(format, members = 'lines') {
  try {
    const colour = colourBy() === 'bin' ? 'length' : colourBy();
    const msg = await ask(request.export(format, colour, members));
    download(msg.name, new Blob([msg.bytes], { type: msg.mime }));
    statusEl.textContent = `${msg.name}: ${msg.bytes.length} bytes`;
  } catch (err) { fail(String(err && err.message || err)); }
}

function exportPng() {
  drawNow(); // render and read back in the same task (the drawing buffer is not preserved)
  canvas.toBlob((blob) => blob ? download('spaceframe.png', blob) : fail('the canvas could not be read back'));
}

async function makeShareLink() {
  if (!current || !scenarioText) return;
  const fragment = await encodeLink(scenarioText, current.checksum);
  const url = `${location.origin}${location.pathname}${location.search}#${fragment}`;
  studio.share = url;
  $('share-link').value = url;
  $('share-status').textContent = `link: ${url.length} characters, checksum ${current.checksum}`;
}

// ---- controls ---------------------------------------------------------------------------

function bindControls() {
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, pan: e.button === 2 || e.shiftKey };
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag || !viewer) return;
    const dpr = window.devicePixelRatio || 1;
    const dx = (e.clientX - drag.x) * dpr;
    const dy = (e.clientY - drag.y) * dpr;
    drag.x = e.clientX;
    drag.y = e.clientY;
    if (drag.pan) viewer.pan(dx, dy); else viewer.orbit(dx, dy);
    moving(true);
    requestFrame();
  });
  canvas.addEventListener('pointerup', (e) => {
    if (drag && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 3) pickAt(e.clientX, e.clientY);
    drag = null;
    stopped();
  });
  canvas.addEventListener('pointercancel', () => { drag = null; stopped(); });
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    viewer?.zoom(Math.exp(-e.deltaY * 0.001));
    moving(false);
    requestFrame();
  }, { passive: false });
  const views = { 1: 'iso', 2: 'top', 3: 'front', 4: 'side' };
  const named = { 5: 'overview', 6: 'hall', 7: 'pier', 8: 'funnel', 9: 'arches', 0: 'bridge' };
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement || !viewer) return;
    if (e.key === '?' || e.key === 'h') { $('help').hidden = !$('help').hidden; return; }
    if (e.key === 'Escape') { $('help').hidden = true; return; }
    if (e.key === 'f') viewer.fit();
    else if (views[e.key]) viewer.standard_view(views[e.key]);
    else if (named[e.key]) namedView(named[e.key]);
    else if (e.key === 'r') { $('run').click(); return; }
    else if (e.key === 'c') { const s = $('colour-by'); s.selectedIndex = (s.selectedIndex + 1) % s.options.length; applyColours(); return; }
    else if (e.key === 'v') { $('compare').checked = !$('compare').checked; applyColours(); return; }
    else return;
    requestFrame();
  });
  document.querySelectorAll('[data-named-view]').forEach((b) =>
    b.addEventListener('click', () => { namedView(b.dataset.namedView); requestFrame(); }));
  document.querySelectorAll('[data-view]').forEach((b) =>
    b.addEventListener('click', () => { viewer?.standard_view(b.dataset.view); requestFrame(); }));
  $('fit').addEventListener('click', () => { viewer?.fit(); requestFrame(); });
  const layers = () => { viewer?.set_layers($('show-bars').checked, $('show-cladding').checked); requestFrame(); };
  $('show-bars').addEventListener('change', layers);
  $('show-cladding').addEventListener('change', layers);
  for (const id of ['show-top', 'show-diagonal', 'show-bottom', 'show-nodes']) $(id).addEventListener('change', applyColours);
  $('stage').addEventListener('change', () => showStage($('stage').value));
  const section = () => { viewer?.set_section($('section').value, Number($('section-at').value) / 100); studio.section = $('section').value; requestFrame(); };
  $('section').addEventListener('change', section);
  $('section-at').addEventListener('input', section);
  $('colour-by').addEventListener('change', applyColours);
  $('compare').addEventListener('change', applyColours);
  $('scenario').addEventListener('change', async () => {
    const msg = await ask(request.defaults($('scenario').value));
    scenarioText = null;
    fillControls(msg.text);
    baseText = msg.text;
    run(msg.text, { push: false });
  });
  $('run').addEventListener('click', runEdit);
  $('cancel').addEventListener('click', cancel);
  // Undo and redo move the scenario on screen from one stack to the other and re-solve.
  const travel = (from, to) => {
    if (!from.length) return;
    to.push(scenarioText);
    const text = from.pop();
    fillControls(text);
    run(text, { push: false });
  };
  $('undo').addEventListener('click', () => travel(undoStack, redoStack));
  $('redo').addEventListener('click', () => travel(redoStack, undoStack));
  $('export-glb').addEventListener('click', () => exportFile('glb'));
  $('export-glb-tubes').addEventListener('click', () => exportFile('glb', 'tubes'));
  $('export-nodes').addEventListener('click', () => exportFile('nodes.csv'));
  $('export-bars').addEventListener('click', () => exportFile('bars.csv'));
  $('export-png').addEventListener('click', exportPng);
  $('share').addEventListener('click', () => makeShareLink().catch((e) => fail(e.message)));
  $('help-close').addEventListener('click', () => { $('help').hidden = true; });
  new ResizeObserver(requestFrame).observe(canvas);
  const view = $('view');
  view.addEventListener('dragover', (e) => { e.preventDefault(); view.classList.add('drop'); });
  view.addEventListener('dragleave', () => view.classList.remove('drop'));
  view.addEventListener('drop', async (e) => {
    e.preventDefault();
    view.classList.remove('drop');
    const file = e.dataTransfer.files[0];
    if (!file) return;
    try { check_model_size(file.size); } catch (err) { fail(`${file.name}: ${err.message}`); return; }
    await openModel(await file.arrayBuffer(), file.name);
  });
}

let baseText = null;

async function main() {
  await init();
  STEPS = step_labels();
  viewer = await createViewer();
  studio.backend = viewer.backend();
  studio.adapter = viewer.adapter();
  setState('loading', `${studio.backend}: starting the solver…`);
  bindControls();
  startWorker();
  const params = new URLSearchParams(location.search);
  if (params.get('level')) $('level').value = params.get('level');
  const which = params.get('scenario') || 'airport';
  if (params.get('model')) {
    // The model is shown as it is; the scenario's controls are ready for a run (also when
    // the link failed: its message stays on screen, and Run solves the default).
    await openUrl(params.get('model'));
    await loadDefaults(which);
    return;
  }
  if (location.hash.length > 1) {
    try {
      const { scenario, checksum } = await decodeLink(location.hash);
      baseText = scenario;
      try { fillControls(scenario); } catch { /* the solver names what is wrong */ }
      await run(scenario, { push: false, expectChecksum: checksum });
      return;
    } catch (err) {
      $('share-status').textContent = err.message;
      fail(err.message);
      // Nothing lost: the studio opens the default scenario instead.
    }
  }
  if (which === 'airport' && !params.get('level')) await showPrebuilt();
  await run(await loadDefaults(which), { push: false });
}

// The preset scenario `which` into the controls, as the base that Run edits.
async function loadDefaults(which) {
  $('scenario').value = which;
  const msg = await ask(request.defaults(which));
  baseText = msg.text;
  fillControls(msg.text);
  studio.scenarioReady = which;
  return msg.text;
}

main().catch((err) => fail(String(err && err.message || err)));
