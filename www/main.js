// The studio page: owns the DOM and the renderer; all geometry comes from the worker.
import init, { create_viewer } from '../pkg/spaceframe.js';

const $ = (id) => document.getElementById(id);
const statusEl = $('status');

// What end-to-end tests (and curious users, from the console) can read.
const studio = (window.studio = { state: 'starting', backend: null, adapter: null, model: null, error: null, frames: 0 });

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

function physicalSize(el) {
  const dpr = window.devicePixelRatio || 1;
  return [Math.max(1, Math.round(el.clientWidth * dpr)), Math.max(1, Math.round(el.clientHeight * dpr))];
}

function requestFrame() {
  if (framePending || !viewer) return;
  framePending = true;
  requestAnimationFrame(() => {
    framePending = false;
    try {
      const [w, h] = physicalSize(canvas);
      canvas.width = w;
      canvas.height = h;
      viewer.resize(w, h);
      viewer.render();
      studio.frames += 1;
    } catch (err) {
      fail(String(err && err.message || err));
    }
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

function bindControls() {
  let drag = null;
  canvas.addEventListener('pointerdown', (e) => {
    drag = { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey };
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
    requestFrame();
  });
  canvas.addEventListener('pointerup', () => { drag = null; });
  canvas.addEventListener('contextmenu', (e) => e.preventDefault());
  canvas.addEventListener('wheel', (e) => {
    e.preventDefault();
    viewer?.zoom(Math.exp(-e.deltaY * 0.001));
    requestFrame();
  }, { passive: false });
  const views = { 1: 'iso', 2: 'top', 3: 'front', 4: 'side' };
  window.addEventListener('keydown', (e) => {
    if (e.target instanceof HTMLInputElement || !viewer) return;
    if (e.key === 'f') viewer.fit();
    else if (views[e.key]) viewer.standard_view(views[e.key]);
    else return;
    requestFrame();
  });
  document.querySelectorAll('[data-view]').forEach((b) =>
    b.addEventListener('click', () => { viewer?.standard_view(b.dataset.view); requestFrame(); }));
  $('fit').addEventListener('click', () => { viewer?.fit(); requestFrame(); });
  const layers = () => { viewer?.set_layers($('show-bars').checked, $('show-cladding').checked); requestFrame(); };
  $('show-bars').addEventListener('change', layers);
  $('show-cladding').addEventListener('change', layers);
  new ResizeObserver(requestFrame).observe(canvas);
}

function showModel(msg) {
  const range = viewer.set_model(msg.positions, msg.bars, msg.triangles, msg.barValues);
  if (!studio.model) viewer.fit();
  studio.model = { counts: msg.counts, checksum: msg.checksum, ms: msg.ms, legend: Array.from(range) };
  $('legend-lo').textContent = `${range[0].toFixed(2)} m`;
  $('legend-hi').textContent = `${range[1].toFixed(2)} m`;
  const rows = [
    ['nodes', msg.counts.nodes], ['bars', msg.counts.bars], ['panels', msg.counts.faces],
    ['build time', `${msg.ms.toFixed(1)} ms`], ['checksum', msg.checksum],
  ];
  $('metrics').tBodies[0].replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    tr.append(Object.assign(document.createElement('td'), { textContent: k }),
      Object.assign(document.createElement('td'), { textContent: String(v) }));
    return tr;
  }));
  setState('ready', `${studio.backend} · ${msg.counts.nodes} nodes · ${msg.counts.bars} bars`);
  requestFrame();
}

async function main() {
  await init();
  viewer = await createViewer();
  studio.backend = viewer.backend();
  studio.adapter = viewer.adapter();
  setState('loading', `${studio.backend}: starting the solver…`);
  bindControls();

  const worker = new Worker(new URL('./worker.js', import.meta.url), { type: 'module' });
  let nextId = 1;
  worker.onerror = (e) => fail(`worker: ${e.message || 'failed to start'}`);
  worker.onmessage = ({ data: msg }) => {
    if (msg.type === 'ready') studio.solverVersion = msg.version;
    else if (msg.type === 'model') showModel(msg);
    else if (msg.type === 'error') fail(msg.message);
  };
  const build = () => {
    setState('solving', `${studio.backend}: building…`);
    worker.postMessage({ type: 'build', id: nextId++, rings: Number($('rings').value), rise: Number($('rise').value) });
  };
  $('build').addEventListener('click', build);
  build();
}

main().catch((err) => fail(String(err && err.message || err)));
