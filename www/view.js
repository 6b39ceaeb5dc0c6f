// The renderer on the page: the canvas, one frame per animation frame at most, and the
// level of detail while the view moves. It draws what the caller gave the viewer; it knows
// nothing of models or scenarios.
import { create_viewer } from './pkg/spaceframe.js';

/** The element's size in device pixels (at least 1 x 1). */
export function physicalSize(el) {
  const dpr = window.devicePixelRatio || 1;
  return [
    Math.max(1, Math.round(el.clientWidth * dpr)),
    Math.max(1, Math.round(el.clientHeight * dpr)),
  ];
}

// The backend asked for (`?backend=webgpu|webgl|auto`); in auto a failed WebGPU path falls
// back to WebGL2 on a fresh canvas (one that gave out a WebGPU context cannot give another).
async function openViewer(canvas) {
  const wanted = new URLSearchParams(location.search).get('backend') || 'auto';
  const [w, h] = physicalSize(canvas);
  try {
    return [await create_viewer(canvas, wanted, w, h), canvas];
  } catch (err) {
    if (wanted !== 'auto') throw err;
    console.warn(`WebGPU path failed (${err && err.message || err}); falling back to WebGL2`);
    const fresh = canvas.cloneNode(false);
    canvas.replaceWith(fresh);
    return [await create_viewer(fresh, 'webgl', w, h), fresh];
  }
}

/**
 * The viewer on `canvas` and its frame loop. `studio` receives what the tests read
 * (`frames`, `lastFrame`, `lod`); `onError` is told when a frame fails.
 *
 * Level of detail: when a full frame took longer than 50 ms to show (a big frame on a slow
 * GPU), orbiting, panning and zooming draw an evenly thinned 100,000 bars; the full frame
 * comes back when the pointer is released (or 250 ms after the last wheel step).
 * `?lod=off` always draws everything, `?lod=on` always thins.
 */
export async function createView(canvasEl, studio, onError) {
  const [viewer, canvas] = await openViewer(canvasEl);
  const mode = new URLSearchParams(location.search).get('lod') || 'auto';
  const lod = (studio.lod = { mode, fullFrameMs: 0, thinned: false, timer: 0 });
  let pending = false;
  const view = { viewer, canvas };
  view.drawNow = () => {
    const [w, h] = physicalSize(canvas);
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    viewer.resize(w, h);
    const t = performance.now();
    const full = !lod.thinned;
    viewer.render();
    studio.frames += 1;
    studio.lastFrame = {
      thinned: !full, interactiveBars: viewer.interactive_bars(), drawnBars: viewer.drawn_bars(),
    };
    // The next animation frame comes once this one is shown: its cost, GPU included.
    if (full) requestAnimationFrame(() => { lod.fullFrameMs = performance.now() - t; });
  };
  // Benchmarks: `n` full frames back to back, each read back (a 1 x 1 copy into a 2D
  // canvas waits for the GPU), so the figure is the frame's whole cost; the median, ms.
  // `moving`: the camera zooms in and out by 0.1 % between frames (each frame a new view).
  const probe = document.createElement('canvas').getContext('2d');
  studio.timeFrames = (n = 7, moving = false) => {
    const ms = [];
    for (let k = 0; k < n; k++) {
      if (moving) viewer.zoom(k % 2 ? 1 / 1.001 : 1.001);
      const t = performance.now();
      view.drawNow();
      probe.drawImage(canvas, 0, 0, 1, 1);
      probe.getImageData(0, 0, 1, 1);
      ms.push(performance.now() - t);
    }
    return ms.sort((a, b) => a - b)[n >> 1];
  };
  view.requestFrame = () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      try { view.drawNow(); } catch (err) { onError(String(err && err.message || err)); }
    });
  };
  view.moving = (held) => {
    clearTimeout(lod.timer);
    const thin = lod.mode === 'on' || (lod.mode === 'auto' && lod.fullFrameMs > 50);
    if (thin !== lod.thinned) { viewer.set_interactive(thin); lod.thinned = thin; }
    if (!held) lod.timer = setTimeout(view.stopped, 250);
  };
  view.stopped = () => {
    clearTimeout(lod.timer);
    if (!lod.thinned) return;
    viewer.set_interactive(false);
    lod.thinned = false;
    view.requestFrame();
  };
  return view;
}
