// Faults in the studio, each as a stakeholder would meet it: the solver panics, the solver
// runs out of memory, a ?model= link that is 404, not glTF or too big, a cancel during each step of
// a run, ten quick edits in a row. Each time there is a clear message, the last good model
// stays on screen, and the next run works.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { createServer } from 'node:http';
import { launch, openStudio } from './harness.mjs';

let env;
before(async () => { env = await launch(); });
after(async () => { await env?.close(); });

const golden = readFileSync(new URL('../golden/airport_review.checksum', import.meta.url), 'utf8').trim();
const state = (page) => page.evaluate(() => ({
  state: window.studio.state, error: window.studio.error, checksum: window.studio.model?.checksum,
  status: document.getElementById('status').textContent, restarts: window.studio.workerRestarts || 0,
}));
const ready = (page, checksum) => page.waitForFunction((c) => window.studio?.state === 'ready' && window.studio.model?.checksum === c,
  checksum, { timeout: 180_000 });

async function runsAgain(page) {
  await page.click('#run');
  await page.waitForFunction(() => window.studio.state === 'solving');
  await ready(page, golden);
}

test('panic, out of memory, bad links, cancel in every step, ten quick edits', { timeout: 600_000 }, async () => {
  const { page } = await openStudio(env.browser, env.url);
  await ready(page, golden);

  // The solver panics: a clear message, the model stays, the worker is restarted.
  await page.evaluate(() => window.studio.fault('panic').catch(() => {}));
  await page.waitForFunction(() => window.studio.state === 'error');
  let s = await state(page);
  assert.match(s.status, /the solver crashed/, s.status);
  assert.equal(s.checksum, golden, 'the last good model stays');
  assert.equal(s.restarts, 1);
  await runsAgain(page);

  // Out of memory: the same.
  await page.evaluate(() => window.studio.fault('oom').catch(() => {}));
  await page.waitForFunction(() => window.studio.state === 'error', null, { timeout: 120_000 });
  s = await state(page);
  assert.match(s.status, /the solver crashed/, s.status);
  assert.equal(s.checksum, golden);
  await runsAgain(page);
  console.log(`panic and out of memory: "${s.status}"; restarted, the next run solved`);

  // Cancel during each step: the model stays, the next run works.
  const steps = await page.evaluate(() => document.querySelectorAll('#steps li').length);
  for (let k = 0; k < steps; k++) {
    await page.click('#run');
    const reached = await page.waitForFunction((n) => window.studio.progress.length > n || window.studio.state === 'ready', k,
      { timeout: 60_000, polling: 5 }).then(() => page.evaluate(() => window.studio.progress.slice(-1)[0]));
    await page.click('#cancel');
    s = await state(page);
    assert.equal(s.checksum, golden, `cancel in ${reached}: the model stays`);
    assert.notEqual(s.state, 'solving');
  }
  await runsAgain(page);
  console.log(`cancelled in each of ${steps} steps; the model stayed and the next run solved`);

  // Ten quick edits: only the newest is drawn, and it is what a cold run of it gives (a
  // fresh page solves the tenth edit first, so the wait below knows what to wait for).
  const cold = await openStudio(env.browser, env.url);
  await ready(cold.page, golden);
  await cold.page.fill('#depth-min', '2.45');
  await cold.page.click('#run');
  await cold.page.waitForFunction((c) => window.studio.state === 'ready' && window.studio.model.checksum !== c, golden, { timeout: 120_000 });
  const coldChecksum = await cold.page.evaluate(() => window.studio.model.checksum);
  await cold.page.close();
  for (let i = 0; i < 10; i++) {
    await page.fill('#depth-min', String(2 + 0.05 * i));
    await page.click('#run');
  }
  await page.waitForFunction((c) => window.studio.state === 'ready' && window.studio.model.checksum === c,
    coldChecksum, { timeout: 180_000 });
  await page.waitForTimeout(1500); // older runs still finishing must not replace it
  const edited = await page.evaluate(() => ({ checksum: window.studio.model.checksum, superseded: window.studio.superseded || 0 }));
  s = await state(page);
  assert.equal(s.state, 'ready', s.status);
  assert.equal(edited.checksum, coldChecksum, 'the tenth edit equals a fresh run of it');
  console.log(`ten quick edits: ${edited.superseded} superseded results never drawn; the newest (${edited.checksum}) equals a fresh run of it`);

  // Bad ?model= links: a clear message each, and Run then solves the default.
  for (const [path, want, route] of [
    ['models/missing.glb', /HTTP 404/, (r) => r.fulfill({ status: 404, body: 'not found' })],
    ['models/junk.glb', /not a valid glTF/, (r) => r.fulfill({ body: 'this is not a glTF file', contentType: 'model/gltf-binary' })],
  ]) {
    const p = await env.browser.newPage({ viewport: { width: 1280, height: 720 } });
    await p.route(`**/${path}`, route);
    await p.goto(`${env.url}?model=${encodeURIComponent(env.url + path)}`);
    await p.waitForFunction(() => window.studio?.state === 'error', null, { timeout: 60_000 });
    const st = await state(p);
    assert.match(st.status, want, st.status);
    await runsAfterABadLink(p);
    await p.close();
  }
  await tooBig();
  await page.close();
});

// A model server elsewhere (CORS), for links too big to open: one states a length over the
// limit, one streams without a length and never ends. Counts what it sent.
async function bigServer() {
  const sent = { declared: 0, stream: 0 };
  const server = createServer((req, res) => {
    const which = req.url.includes('declared') ? 'declared' : 'stream';
    const head = { 'access-control-allow-origin': '*', 'content-type': 'model/gltf-binary' };
    if (which === 'declared') head['content-length'] = String(3 * 2 ** 30);
    res.writeHead(200, head);
    const chunk = Buffer.alloc(1 << 20);
    const pump = () => {
      while (!res.destroyed && res.write(chunk)) sent[which] += chunk.length;
      if (!res.destroyed) res.once('drain', () => { sent[which] += chunk.length; pump(); });
    };
    req.socket.on('close', () => res.destroy());
    pump();
  });
  await new Promise((r) => server.listen(0, '127.0.0.1', r));
  return { server, sent, url: `http://127.0.0.1:${server.address().port}/` };
}

async function tooBig() {
  const big = await bigServer();
  const limit = 256 << 20; // budget::BROWSER.model_bytes, read back from the page below
  for (const which of ['declared', 'stream']) {
    const p = await env.browser.newPage({ viewport: { width: 1280, height: 720 } });
    const t0 = Date.now();
    await p.goto(`${env.url}?model=${encodeURIComponent(`${big.url}${which}.glb`)}`);
    await p.waitForFunction(() => window.studio?.state === 'error', null, { timeout: 120_000 });
    const st = await state(p);
    assert.match(st.status, /bytes or more, over the 268435456 bytes \(256 MiB\) the studio opens/, st.status);
    const pageLimit = await p.evaluate(async () => (await import('./pkg/spaceframe.js')).model_limit_bytes());
    assert.equal(pageLimit, limit, 'the page reads the limit from the library');
    await new Promise((r) => setTimeout(r, 500));
    const mib = big.sent[which] / 1048576;
    // Refused from the length at once; or stopped within a few MiB past the limit.
    const most = which === 'declared' ? 64 : 256 + 64;
    assert.ok(mib < most, `${which}: the server sent ${mib} MiB before the studio stopped it`);
    console.log(`too big (${which}): refused after ${mib.toFixed(0)} MiB sent, ${Date.now() - t0} ms: ${st.status}`);
    await runsAfterABadLink(p);
    await p.close();
  }
  big.server.close();
}

async function runsAfterABadLink(p) {
  await p.waitForFunction(() => window.studio.scenarioReady === 'airport');
  await p.click('#run');
  await ready(p, golden);
}
