// Studio benchmark (not a test): page load to first frame, and an edit (side pressure +10 %)
// to the updated frame, at review and full level, in the system Chromium; and, in the same
// run, the native pipeline on the same scenario as the baseline (worker solve / native).
// The live drag: funnel 3 dragged on the plan for a few seconds, the previews drawn per
// second (the page's own count, window.studio.preview), on any version that has it.
// With BASELINE_DIR (a worktree of an earlier commit with its pkg/ built, see bench.sh),
// the what-if edits (load, depth, a small funnel move) are timed on both, in the page
// (click to the first frame drawn with the result; with SwiftShader, the software GPU here,
// a frame of the review model costs most of a second either way) and in the worker (the
// run alone), and given as ratios; so is a second cold run in the same page (`recold`,
// without the fresh page's start-up).
// Prints JSON.
// usage: node scripts/bench-studio.mjs [level ...]   (default: review full)
import { execFileSync } from 'node:child_process';
import { launch, openStudio, root } from '../tests/e2e/harness.mjs';

// One edit, timed inside the page from the click on Run to the first frame drawn with the
// new result (the same measure on any version of the page: it reads only window.studio).
async function timedEdit(page, edit) {
  await edit(page);
  return page.evaluate(() => new Promise((done) => {
    const s = window.studio;
    const [c0, t0] = [s.model.checksum, performance.now()];
    document.getElementById('run').click();
    // Once the new model is set, the frame it requested is drawn before (or in) the next
    // animation frame, whose callbacks run after the page's.
    const tick = () => {
      if (s.state === 'ready' && s.model.checksum !== c0) {
        return requestAnimationFrame(() => done([performance.now() - t0, s.model.ms]));
      }
      setTimeout(tick, 1);
    };
    tick();
  }));
}

const bump = (id, f) => async (page) => {
  const v = Number(await page.inputValue(id));
  await page.fill(id, String(f(v)));
};
const EDITS = {
  load: bump('#side-pressure', (v) => +(v * 1.1).toFixed(3)),
  depth: bump('#depth-min', (v) => +(v + 0.1).toFixed(2)),
  funnel_move: async (page) => {
    await page.fill('#funnel', '3');
    await bump('#funnel-dx', (v) => v + 2)(page);
  },
};

// A second cold run in the same page: a run at another level, then `level` again, so every
// step runs again without the fresh page's start-up (the wasm compiled, its memory grown),
// which the first run carries. Timed like an edit (page, worker).
async function recold(page, level) {
  await page.selectOption('#level', level === 'review' ? '2' : 'review');
  await timedEdit(page, async () => {});
  await page.selectOption('#level', level);
  return timedEdit(page, async () => {});
}

// The live drag on the page: funnel 3 held and moved to and fro within 3 px for `seconds`
// (a move every 50 ms), the previews the page drew and their rate, then let go and the
// committed run awaited. `null` on a page without live drag.
async function drag(page, seconds = 4) {
  const ok = await page.evaluate(() => !!(window.studio.preview && window.studio.plan?.clientPoint));
  if (!ok) return null;
  const [x, y] = await page.evaluate(() => window.studio.plan.clientPoint(3));
  const before = await page.evaluate(() => window.studio.model.checksum);
  await page.mouse.move(x, y);
  await page.mouse.down();
  const t0 = Date.now();
  for (let i = 0; Date.now() - t0 < seconds * 1000; i++) {
    await page.mouse.move(x + 1 + (i % 3), y);
    await page.waitForTimeout(50);
  }
  await page.waitForFunction(() => !window.studio.preview.busy, null, { timeout: 60_000 });
  const pv = await page.evaluate(() => ({ ...window.studio.preview }));
  await page.mouse.up();
  await page.waitForFunction((c) => window.studio.state === 'ready' && !window.studio.model.preview && window.studio.model.checksum !== c, before, { timeout: 300_000 });
  return { previews: pv.drawn, per_second: +pv.perSecond.toFixed(2) };
}

// The what-if edits on the studio at `url`, three of each (the median), after a cold load.
async function edits(browser, url, level, which) {
  const { page } = await openStudio(browser, `${url}?level=${level}`);
  const t0 = Date.now();
  await page.waitForFunction(() => window.studio?.runs > 0 && window.studio.frames > 0, null, { timeout: 900_000 });
  const out = { cold_ms: Date.now() - t0, worker_cold_ms: Math.round(await page.evaluate(() => window.studio.model.ms)) };
  const again = await recold(page, level);
  [out.recold_ms, out.worker_recold_ms] = again.map(Math.round);
  // Each edit to the updated frame (page), and the worker's part of it (the run alone).
  const median = (xs) => Math.round(xs.sort((a, b) => a - b)[1]);
  for (const name of which) {
    const times = [];
    for (let i = 0; i < 3; i++) times.push(await timedEdit(page, EDITS[name]));
    out[`${name}_ms`] = median(times.map((t) => t[0]));
    out[`${name}_worker_ms`] = median(times.map((t) => t[1]));
  }
  const live = level === 'review' ? await drag(page) : null;
  await page.close();
  return { times: out, live };
}

async function compare(level, which) {
  const base = await import(`${process.env.BASELINE_DIR}/scripts/serve.mjs`);
  const server = await base.startServer(0);
  const baseUrl = `http://127.0.0.1:${server.address().port}/`;
  const env = await launch();
  try {
    const { times: now, live } = await edits(env.browser, env.url, level, which);
    const { times: then, live: liveThen } = await edits(env.browser, baseUrl, level, which);
    const ratios = Object.fromEntries(Object.keys(now).map((k) => [k.replace(/_ms$/, '_ratio'), +(now[k] / then[k]).toFixed(2)]));
    return { now, baseline: then, ratios, ...(live ? { live_drag: { now: live, baseline: liveThen } } : {}) };
  } finally {
    await env.close();
    server.close();
  }
}

if (process.env.BASELINE_DIR) {
  const out = { baseline: process.env.BASELINE_REV || process.env.BASELINE_DIR, levels: {} };
  out.levels.review = await compare('review', ['load', 'depth', 'funnel_move']);
  if (!process.env.BENCH_REVIEW_ONLY) out.levels.full = await compare('full', ['load']);
  console.log(JSON.stringify(out, null, 2));
  process.exit(0);
}

const native = (level) => JSON.parse(execFileSync(`${root}/target/release/spaceframe`, ['run', '--level', level, '--quiet'], { encoding: 'utf8' }));

const levels = process.argv.slice(2).length ? process.argv.slice(2) : ['review', 'full'];
const env = await launch();
const out = { backend: null, levels: {} };
try {
  for (const level of levels) {
    const t0 = Date.now();
    const { page } = await openStudio(env.browser, `${env.url}?level=${level}`);
    await page.waitForFunction(() => window.studio?.runs > 0 && window.studio.frames > 0, null, { timeout: 900_000 });
    const first = Date.now() - t0;
    const s = await page.evaluate(() => ({ backend: window.studio.backend, bars: window.studio.model.counts.bars, solve: window.studio.model.ms, checksum: window.studio.model.checksum,
      wasmBytes: window.studio.model.wasmBytes,
      heap: performance.memory ? performance.memory.usedJSHeapSize : null }));
    out.backend = s.backend;
    const frames = await page.evaluate(() => window.studio.frames);
    const p = Number(await page.inputValue('#side-pressure'));
    await page.fill('#side-pressure', String((p * 1.1).toFixed(3)));
    const t1 = Date.now();
    await page.click('#run');
    await page.waitForFunction((c) => window.studio.state === 'ready' && window.studio.model.checksum !== c, s.checksum, { timeout: 900_000 });
    await page.waitForFunction((f) => window.studio.frames > f, frames);
    const edit = Date.now() - t1;
    // Interaction: time 20 orbit frames.
    const box = await page.locator('#canvas').boundingBox();
    const f0 = await page.evaluate(() => window.studio.frames);
    const t2 = Date.now();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    for (let i = 0; i < 20; i++) {
      await page.mouse.move(box.x + box.width / 2 + 10 * (i + 1), box.y + box.height / 2);
      await page.waitForFunction((f) => window.studio.frames > f, f0 + i);
    }
    const orbitMs = (Date.now() - t2) / 20;
    const thinned = await page.evaluate(() => window.studio.lastFrame); // before the release redraws in full
    await page.mouse.up();
    // The same orbit drawing every bar (level of detail off), 5 frames.
    await page.evaluate(() => { window.studio.lod.mode = 'off'; });
    await page.waitForTimeout(300);
    const g0 = await page.evaluate(() => window.studio.frames);
    const t3 = Date.now();
    await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
    await page.mouse.down();
    for (let i = 0; i < 5; i++) {
      await page.mouse.move(box.x + box.width / 2 - 10 * (i + 1), box.y + box.height / 2);
      await page.waitForFunction((f) => window.studio.frames > f, g0 + i, { timeout: 600_000 });
    }
    await page.mouse.up();
    const orbitFullMs = (Date.now() - t3) / 5;
    const fullFrameMs = await page.evaluate(() => window.studio.lod.fullFrameMs);
    const base = native(level);
    out.levels[level] = {
      bars: s.bars, load_to_first_frame_ms: first, worker_solve_ms: Math.round(s.solve), edit_to_frame_ms: edit, orbit_frame_ms: Math.round(orbitMs),
      orbit_thinned: thinned.thinned, orbit_bars_drawn: thinned.thinned ? thinned.interactiveBars : s.bars,
      orbit_frame_all_bars_ms: Math.round(orbitFullMs), full_frame_ms: Math.round(fullFrameMs),
      worker_wasm_peak_mib: Math.round(s.wasmBytes / 2 ** 20),
      native_solve_ms: Math.round(base.total_ms), worker_over_native: +(s.solve / base.total_ms).toFixed(2), same_checksum: base.checksum === s.checksum,
    };
    await page.close();
  }
} finally {
  await env.close();
}
console.log(JSON.stringify(out, null, 2));
