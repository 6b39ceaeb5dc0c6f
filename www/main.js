// The studio page: wires the DOM, the renderer (view.js) and the solver in the worker
// (rpc.js) around one state object (state.js). All geometry comes from the worker; the
// panels, colours, picking and review views are pure modules this file calls.
import init, { check_model_size, step_labels, move_funnel } from './pkg/spaceframe.js';
import { encodeLink, decodeLink } from './share.js';
import { createPlanEditor } from './plan.js';
import { decodeMeshopt } from './meshopt.js';
import { request } from './protocol.js';
import { createSolver } from './rpc.js';
import { drawResiduals, drawValence, drawHistogram } from './charts.js';
import { createState } from './state.js';
import { createView } from './view.js';
import { barValues, colourBars, shownBars, legendText, stageColours } from './colour.js';
import { describePick } from './pick.js';
import { namedCamera } from './views.js';
import {
  fillTable, runRows, openedRows, showSteps, EDIT_CONTROLS, controlsOf, applyControls,
} from './panels.js';
import { readCapped, download } from './files.js';

const $ = (id) => document.getElementById(id);
const statusEl = $('status');
const errorText = (err) => String(err && err.message || err);

// What end-to-end tests (and curious users, from the console) can read.
const studio = (window.studio = {
  state: 'starting', backend: null, adapter: null, model: null, error: null, frames: 0,
  progress: [], picked: null, runs: 0, share: null, linkCheck: null,
});

const S = createState(); // the one state object: the model on screen and its scenario
let view = null; // view.js: the viewer, its canvas and the frame loop (once created)
let solver = null; // rpc.js: the worker and its requests
const requestFrame = () => view && view.requestFrame();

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
window.addEventListener('unhandledrejection', (e) => fail(errorText(e.reason)));

// ---- the worker -------------------------------------------------------------------------

function startWorker() {
  solver = createSolver({
    onReady: (version) => { studio.solverVersion = version; },
    onFatal: (message) => { studio.workerRestarts = solver.restarts; fail(message); },
    onFailure: (message) => fail(message),
  });
}

const ask = (message, onProgress) => solver.ask(message, onProgress);

// Fault injection for the fault tests (never called by the page itself).
studio.fault = (kind) => ask(request.fault(kind));

function cancel() {
  // A run is one call inside the worker: cancelling terminates it and starts a fresh one
  // (requests still waiting are rejected).
  solver.restart('cancelled');
  studio.workerRestarts = solver.restarts;
  const kept = S.current !== null;
  setState(kept ? 'ready' : 'error', kept ? 'cancelled; the last model stays' : 'cancelled');
}

// ---- scenario editing -------------------------------------------------------------------

const controlValues = () => EDIT_CONTROLS.map((id) => $(id).value).join('|');

/** `text` with the edit controls applied. */
function edited(text) {
  const v = Object.fromEntries(EDIT_CONTROLS.map((id) => [id, Number($(id).value)]));
  return applyControls(text, v, move_funnel);
}

function fillControls(text) {
  const sc = JSON.parse(text);
  for (const [id, v] of Object.entries(controlsOf(sc))) $(id).value = v;
  $('funnel').max = sc.funnels.length - 1;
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
  if (S.baseText) run(edited(S.scenarioText ?? S.baseText), { warm: true });
}

// Live drag: while a funnel moves, a coarse preview (one PTQ level below the one on screen)
// re-solves and redraws as soon as the last one is drawn, always with the newest position;
// letting go runs the level on screen (a newer run: a preview still solving is not drawn).
const preview = (studio.preview = { busy: false, pending: false, drawn: 0, startedAt: 0 });
async function previewDrag() {
  if (!S.baseText) return;
  if (preview.busy) { preview.pending = true; return; }
  preview.busy = true;
  if (!preview.drawn) preview.startedAt = performance.now();
  try {
    do {
      preview.pending = false;
      await run(edited(S.scenarioText ?? S.baseText), { push: false, preview: true });
    } while (preview.pending);
  } finally {
    preview.busy = false;
  }
}

// The preview of the level on screen (the solver's rule, `Level::preview`: the same model
// one PTQ level down).
const previewLevel = () => `preview:${$('level').value}`;

// ---- running the pipeline ---------------------------------------------------------------

const showProgress = (done, active, ran = null) =>
  showSteps($('steps'), $('progress'), S.steps, done, active, ran);

// A progress event of the worker: a step finished, or form finding's residual.
function progressed(p) {
  if (p.step === undefined) {
    studio.residuals.push([p.iteration, p.residual]);
    drawResiduals($('residuals'), studio.residuals);
    const step = studio.progress.at(-1); // form finding's label
    statusEl.textContent = `${studio.backend}: ${step} iteration ${p.iteration}, ` +
      `residual ${p.residual.toExponential(2)} N`;
    return;
  }
  studio.progress.push(p.step);
  showProgress(studio.progress.length - 1, true);
  statusEl.textContent = `${studio.backend}: ${p.step} (${(p.ms / 1000).toFixed(1)} s)`;
}

/**
 * Solves `text` in the worker and shows the result, unless a newer run started meanwhile.
 * Options: `push` (the scenario on screen goes on the undo history), `warm` (warm-started
 * form finding), `preview` (a drag preview one level down: drawn, nothing else changes),
 * `expectChecksum` (a share link's, compared with the result's).
 */
async function run(text, options = {}) {
  const { push = true, expectChecksum = null, warm = false, preview = false } = options;
  const serial = ++S.runSerial;
  const level = preview ? previewLevel() : $('level').value;
  setState('solving', `${studio.backend}: solving at level ${level}…`);
  studio.progress = [];
  studio.residuals = [];
  showProgress(0, true);
  try {
    const t0 = performance.now();
    const sent = controlValues();
    const msg = await ask(request.run(text, level, warm), progressed);
    if (serial !== S.runSerial) { studio.superseded = (studio.superseded || 0) + 1; return; }
    showProgress(S.steps.length, false, msg.ran);
    if (preview) { showPreview(msg); return; }
    if (push) S.history.record(S.scenarioText);
    S.scenarioText = studio.scenarioText = text;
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
    if (expectChecksum) checkLink(expectChecksum, msg.checksum);
  } catch (err) {
    if (serial === S.runSerial) fail(errorText(err));
  }
}

function checkLink(expected, got) {
  studio.linkCheck = { expected, got, matches: expected === got };
  $('share-status').textContent = studio.linkCheck.matches
    ? `link checksum ${expected} matches`
    : `link checksum ${expected} differs from this result ${got}`;
}

// ---- the model on screen ----------------------------------------------------------------

const colourBy = () => $('colour-by').value;
const shownKinds = () => ({
  kinds: [$('show-top').checked, $('show-diagonal').checked, $('show-bottom').checked],
  nodes: $('show-nodes').checked,
});

function statusCounts() {
  const c = studio.model?.counts;
  if (c) statusEl.textContent = `${studio.backend} · ${c.nodes} nodes · ${c.bars} bars`;
}

// Another pipeline stage on screen instead of the frame (coloured by bar length).
async function showStage(name) {
  if (name === 'frame' || !S.current || S.current.imported) {
    S.stageView = null;
    studio.stage = 'frame';
    applyColours();
    statusCounts();
    return;
  }
  try {
    const msg = await ask(request.stage(name));
    S.stageView = msg;
    view.viewer.set_model_rgba(msg.positions, msg.bars, msg.triangles, stageColours(msg));
    studio.stage = name;
    statusEl.textContent = `${studio.backend} · stage ${name}: ${msg.positions.length / 3} ` +
      `nodes · ${msg.bars.length / 2} bars · ${msg.triangles.length / 3} triangles`;
    requestFrame();
  } catch (err) { fail(err.message); }
}

// A review view (views.js); false when the model has nothing to show for it.
function namedView(name) {
  if (!view) return false;
  const r = S.current && !S.current.imported && studio.model && studio.model.report;
  let sc = {};
  try { sc = JSON.parse(S.scenarioText) || {}; } catch { /* an opened file: no scenario */ }
  const chosen = namedCamera(name, r, sc);
  if (!chosen) return false;
  view.viewer.fit();
  if (chosen.overview) {
    view.viewer.standard_view('overview');
    view.viewer.zoom(1.6);
    studio.view = r ? name : 'overview';
  } else {
    view.viewer.set_camera(...chosen.camera);
    studio.view = name;
  }
  return true;
}

// The colour-by mode's values, or bar length (saying why) when the model has none.
function colouring() {
  const mode = colourBy();
  const values = barValues(S.current, mode, S.previous);
  if (values) return [mode, values];
  $('share-status').textContent = mode === 'displacement'
    ? 'no previous variant with the same nodes to compare with'
    : `${mode} is not available for this model`;
  $('colour-by').value = 'length';
  return ['length', S.current.lengths];
}

function applyColours() {
  const current = S.current;
  if (!current) return;
  if (S.stageView) { $('stage').value = 'frame'; S.stageView = null; studio.stage = 'frame'; }
  const [mode, values] = colouring();
  // Side by side: the previous variant on the left, coloured over the same range.
  const prev = S.previous;
  const other = $('compare').checked && prev && !prev.imported ? prev : null;
  const { colours, otherColours, range } = colourBars(current, values, other, mode);
  const [bars, shown] = shownBars(current, colours, shownKinds());
  current.shownBars = bars === current.bars ? null : bars;
  view.viewer.set_model_rgba(current.positions, bars, current.triangles, shown);
  // Far bars fade into the surface when their colour is only the type; data colours stay.
  view.viewer.set_bar_fade(mode === 'type' ? 1 : 0.35);
  if (other) {
    const [ob, oc] = shownBars(other, otherColours, shownKinds());
    view.viewer.set_compare_rgba(other.positions, ob, other.triangles, oc);
  } else {
    view.viewer.clear_compare();
  }
  studio.compare = Boolean(other);
  $('compare-labels').hidden = !other;
  if ($('compare').checked && !other) {
    $('share-status').textContent = 'no previous variant to show beside this one yet';
  }
  showLegend(mode, range);
  requestFrame();
}

function showLegend(mode, range) {
  const { title, lo, hi } = legendText(mode, range);
  studio.legend = { mode, min: range[0], max: range[1] };
  $('legend').dataset.mode = mode;
  $('legend-title').textContent = title;
  $('legend-lo').textContent = lo;
  $('legend-hi').textContent = hi;
}

// A drag preview: drawn like a model, but the scenario, the controls and undo stay.
function showPreview(msg) {
  showModel(msg);
  studio.model.preview = true;
  preview.drawn += 1;
  const s = (performance.now() - preview.startedAt) / 1000;
  preview.perSecond = preview.drawn / s;
  statusEl.textContent = `preview at PTQ level ${S.current.reportData.levels}` +
    ` (${preview.perSecond.toFixed(1)} a second); let go to solve the level on screen`;
}

// The model `msg` (a run's result) on screen, in the panels and in `studio.model`.
function showModel(msg) {
  const first = !S.current;
  if (S.current && !S.current.imported) S.previous = S.current;
  const current = (S.current = msg);
  const r = (current.reportData = JSON.parse(msg.report));
  // Top nodes come first and are the cladding's vertices.
  current.topCount = r.frame.top_nodes;
  applyColours();
  if (first) namedView('overview');
  studio.runs += 1;
  studio.model = {
    warm: msg.warm, relaxIterations: msg.relaxIterations, ran: msg.ran,
    counts: { nodes: r.nodes, bars: r.bars, faces: msg.triangles.length / 3 },
    checksum: msg.checksum, ms: msg.ms, report: r, legend: studio.legend,
    wasmBytes: msg.wasmBytes,
  };
  fillTable($('metrics').tBodies[0], runRows(r, msg));
  drawHistogram($('histogram'), current.lengths);
  drawValence($('valence-chart'), r.frame.valence_top, r.frame.valence_bottom);
  $('undo').disabled = !S.history.canUndo;
  $('redo').disabled = !S.history.canRedo;
  const warn = r.warnings.length ? ` · ⚠ ${r.warnings.length} warning(s): ${r.warnings[0]}` : '';
  const took = `${(msg.ms / 1000).toFixed(2)} s`;
  setState('ready', `${studio.backend} · ${r.nodes} nodes · ${r.bars} bars · ${took}${warn}`);
  requestFrame();
}

function pickAt(clientX, clientY) {
  if (!S.current) return;
  if (S.stageView) { $('pick').textContent = 'picking works on the frame (Show: frame)'; return; }
  const rect = view.canvas.getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  const b = view.viewer.pick((clientX - rect.left) * dpr, (clientY - rect.top) * dpr);
  const { picked, text } = describePick(S.current, b);
  studio.picked = picked;
  $('pick').textContent = text;
}

// ---- opening other models --------------------------------------------------------------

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
    const nodes = msg.positions.length / 3;
    S.current = {
      ...msg, imported: true, kinds: new Uint8Array(n), forces: new Float32Array(n).fill(NaN),
      nodeUids: Float64Array.from({ length: nodes }, (_, i) => i),
      barProps: msg.barProps && msg.barProps.values.length ? msg.barProps : null,
    };
    if (colourBy() === 'force') $('colour-by').value = 'length';
    applyColours();
    view.viewer.fit();
    studio.runs += 1;
    const counts = { nodes, bars: n, faces: msg.triangles.length / 3 };
    studio.model = { imported: name, counts, checksum: msg.checksum, ms: msg.ms,
      legend: studio.legend };
    fillTable($('metrics').tBodies[0], openedRows(name, msg));
    if (n) drawHistogram($('histogram'), S.current.lengths);
    setState('ready', `${studio.backend} · ${name}: ${nodes} nodes · ${n} bars · ` +
      `${counts.faces} triangles`);
    requestFrame();
  } catch (err) {
    fail(`${name}: ${err.message}`);
  }
}

// Named by the site build in a <meta> tag, so a server without one is never asked for it.
const PREBUILT_MODEL = document.querySelector('meta[name="spaceframe-prebuilt"]')?.content;

// A static site may ship the default airport prebuilt (scripts/build-site.sh PREBUILT=1):
// shown at once, while the worker solves the live model that replaces it.
async function showPrebuilt() {
  if (!PREBUILT_MODEL) return;
  try {
    const abort = new AbortController();
    const res = await fetch(PREBUILT_MODEL, { signal: abort.signal });
    if (!res.ok || !(res.headers.get('content-type') || '').includes('gltf')) return;
    const name = `${PREBUILT_MODEL} (prebuilt; solving the live model…)`;
    await openModel(await readCapped(res, abort), name);
    studio.prebuilt = true;
  } catch { /* no prebuilt model: solve as usual */ }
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

async function openDropped(file) {
  try { check_model_size(file.size); } catch (err) { fail(`${file.name}: ${err.message}`); return; }
  await openModel(await file.arrayBuffer(), file.name);
}

// ---- exports and sharing ----------------------------------------------------------------

async function exportFile(format, members = 'lines') {
  try {
    const colour = colourBy() === 'bin' ? 'length' : colourBy();
    const msg = await ask(request.export(format, colour, members));
    download(msg.name, new Blob([msg.bytes], { type: msg.mime }));
    statusEl.textContent = `${msg.name}: ${msg.bytes.length} bytes`;
  } catch (err) { fail(errorText(err)); }
}

function exportPng() {
  view.drawNow(); // render and read back in the same task (the drawing buffer is not kept)
  view.canvas.toBlob((blob) => (blob ? download('spaceframe.png', blob)
    : fail('the canvas could not be read back')));
}

async function makeShareLink() {
  if (!S.current || !S.scenarioText) return;
  const fragment = await encodeLink(S.scenarioText, S.current.checksum);
  const url = `${location.origin}${location.pathname}${location.search}#${fragment}`;
  studio.share = url;
  $('share-link').value = url;
  $('share-status').textContent = `link: ${url.length} characters, checksum ${S.current.checksum}`;
}

// Undo and redo: the scenario on screen goes to the other side of the history, and the
// one taken from it is solved.
function travel(direction) {
  const text = S.history[direction](S.scenarioText);
  if (text === null) return;
  fillControls(text);
  run(text, { push: false });
}

async function switchScenario(which) {
  const msg = await ask(request.defaults(which));
  S.scenarioText = null;
  fillControls(msg.text);
  S.baseText = msg.text;
  run(msg.text, { push: false });
}

// ---- controls ---------------------------------------------------------------------------

// Orbit (left button), pan (right button or shift), zoom (wheel); a click picks.
function bindCanvas(canvas) {
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    const pan = e.button === 2 || e.shiftKey;
    drag = { x: e.clientX, y: e.clientY, x0: e.clientX, y0: e.clientY, pan };
    canvas.setPointerCapture(e.pointerId);
    canvas.focus();
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dpr = window.devicePixelRatio || 1;
    const [dx, dy] = [(e.clientX - drag.x) * dpr, (e.clientY - drag.y) * dpr];
    [drag.x, drag.y] = [e.clientX, e.clientY];
    if (drag.pan) view.viewer.pan(dx, dy); else view.viewer.orbit(dx, dy);
    view.moving(true);
    requestFrame();
  });
  canvas.addEventListener('pointerup', (e) => {
    const click = drag && Math.hypot(e.clientX - drag.x0, e.clientY - drag.y0) < 3;
    if (click) pickAt(e.clientX, e.clientY);
    drag = null;
    view.stopped();
  });
  canvas.addEventListener('pointercancel', () => { drag = null; view.stopped(); });
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    view.viewer.zoom(Math.exp(-e.deltaY * 0.001));
    view.moving(false);
    requestFrame();
  }, { passive: false });
  new ResizeObserver(requestFrame).observe(canvas);
}

const STANDARD_KEYS = { 1: 'iso', 2: 'top', 3: 'front', 4: 'side' };
const NAMED_KEYS = { 5: 'overview', 6: 'hall', 7: 'pier', 8: 'funnel', 9: 'arches', 0: 'bridge' };

// The keyboard (the help overlay lists these).
function onKey(e) {
  if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
  if (e.key === '?' || e.key === 'h') { $('help').hidden = !$('help').hidden; return; }
  if (e.key === 'Escape') { $('help').hidden = true; return; }
  if (e.key === 'r') { runEdit(); return; }
  if (e.key === 'c') {
    const s = $('colour-by');
    s.selectedIndex = (s.selectedIndex + 1) % s.options.length;
    applyColours();
    return;
  }
  if (e.key === 'v') { $('compare').checked = !$('compare').checked; applyColours(); return; }
  if (e.key === 'f') view.viewer.fit();
  else if (STANDARD_KEYS[e.key]) view.viewer.standard_view(STANDARD_KEYS[e.key]);
  else if (NAMED_KEYS[e.key]) namedView(NAMED_KEYS[e.key]);
  else return;
  requestFrame();
}

const on = (id, event, f) => $(id).addEventListener(event, f);

// The view panel: standard and review views, layers, bar types, stage, section, colours.
function bindViewPanel() {
  document.querySelectorAll('[data-named-view]').forEach((b) =>
    b.addEventListener('click', () => { namedView(b.dataset.namedView); requestFrame(); }));
  document.querySelectorAll('[data-view]').forEach((b) =>
    b.addEventListener('click', () => {
      view.viewer.standard_view(b.dataset.view);
      requestFrame();
    }));
  on('fit', 'click', () => { view.viewer.fit(); requestFrame(); });
  const layers = () => {
    view.viewer.set_layers($('show-bars').checked, $('show-cladding').checked);
    requestFrame();
  };
  on('show-bars', 'change', layers);
  on('show-cladding', 'change', layers);
  for (const id of ['show-top', 'show-diagonal', 'show-bottom', 'show-nodes']) {
    on(id, 'change', applyColours);
  }
  on('stage', 'change', () => showStage($('stage').value));
  const section = () => {
    view.viewer.set_section($('section').value, Number($('section-at').value) / 100);
    studio.section = $('section').value;
    requestFrame();
  };
  on('section', 'change', section);
  on('section-at', 'input', section);
  on('colour-by', 'change', applyColours);
  on('compare', 'change', applyColours);
}

// The edit panel, exports, sharing, help, and files dropped on the view.
function bindEditPanel() {
  on('scenario', 'change', () => switchScenario($('scenario').value));
  on('run', 'click', runEdit);
  on('cancel', 'click', cancel);
  on('undo', 'click', () => travel('undo'));
  on('redo', 'click', () => travel('redo'));
  for (const id of ['funnel', 'funnel-dx', 'funnel-dy']) {
    on(id, 'input', () => plan.select(Number($('funnel').value), Number($('funnel-dx').value),
      Number($('funnel-dy').value)));
  }
  on('export-glb', 'click', () => exportFile('glb'));
  on('export-glb-tubes', 'click', () => exportFile('glb', 'tubes'));
  on('export-nodes', 'click', () => exportFile('nodes.csv'));
  on('export-bars', 'click', () => exportFile('bars.csv'));
  on('export-png', 'click', exportPng);
  on('share', 'click', () => makeShareLink().catch((e) => fail(e.message)));
  on('help-open', 'click', () => { $('help').hidden = false; });
  on('help-close', 'click', () => { $('help').hidden = true; });
  const drop = $('view');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('drop'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('drop'));
  drop.addEventListener('drop', async (e) => {
    e.preventDefault();
    drop.classList.remove('drop');
    if (e.dataTransfer.files[0]) await openDropped(e.dataTransfer.files[0]);
  });
}

// ---- start ------------------------------------------------------------------------------

async function main() {
  await init();
  S.steps = step_labels();
  view = await createView($('canvas'), studio, fail);
  studio.backend = view.viewer.backend();
  studio.adapter = view.viewer.adapter();
  setState('loading', `${studio.backend}: starting the solver…`);
  bindCanvas(view.canvas);
  window.addEventListener('keydown', onKey);
  bindViewPanel();
  bindEditPanel();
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
  if (location.hash.length > 1 && await openLink(location.hash)) return;
  if (which === 'airport' && !params.get('level')) await showPrebuilt();
  await run(await loadDefaults(which), { push: false });
}

// A share link's scenario, solved and checked against its checksum; false when the link
// cannot be read (its message stays on screen, and the studio opens the default instead).
async function openLink(hash) {
  try {
    const { scenario, checksum } = await decodeLink(hash);
    S.baseText = scenario;
    try { fillControls(scenario); } catch { /* the solver names what is wrong */ }
    await run(scenario, { push: false, expectChecksum: checksum });
    return true;
  } catch (err) {
    $('share-status').textContent = err.message;
    fail(err.message);
    return false;
  }
}

// The preset scenario `which` into the controls, as the base that Run edits.
async function loadDefaults(which) {
  $('scenario').value = which;
  const msg = await ask(request.defaults(which));
  S.baseText = msg.text;
  fillControls(msg.text);
  studio.scenarioReady = which;
  return msg.text;
}

main().catch((err) => fail(errorText(err)));
