// The vertical slice as a user sees it: the page loads, the worker builds the test surface,
// the renderer draws it, the view reacts to orbit and zoom.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { launch, openStudio, pixelStats, artifacts } from './harness.mjs';

let env;
before(async () => { env = await launch(); });
after(async () => { await env?.close(); });

test('the studio shows the test surface and reports its backend', { timeout: 120_000 }, async () => {
  const { page, errors } = await openStudio(env.browser, env.url);
  await page.waitForFunction(() => window.studio && (window.studio.state === 'ready' || window.studio.state === 'error'),
    null, { timeout: 60_000 });
  const studio = await page.evaluate(() => window.studio);
  assert.equal(studio.state, 'ready', `studio failed: ${studio.error}`);
  assert.match(studio.backend, /^(WebGPU|WebGL2)$/);
  assert.equal(studio.model.counts.nodes, 331); // 10 rings: 3 r (r + 1) + 1
  assert.equal(studio.model.counts.bars, 930); // 3 r (3 r + 1)
  await page.waitForFunction(() => window.studio.frames > 0);
  await page.waitForTimeout(300);
  const status = await page.textContent('#status');
  assert.match(status, new RegExp(studio.backend));

  const shot = await page.locator('canvas').screenshot();
  writeFileSync(join(artifacts, 'studio.png'), await page.screenshot());
  const stats = pixelStats(shot);
  console.log(`backend ${studio.backend} (${studio.adapter}); canvas ${stats.width}x${stats.height}, ` +
    `luminance variance ${stats.variance.toFixed(1)}, coverage ${(100 * stats.coverage).toFixed(1)} %`);
  assert.ok(stats.variance > 50, `canvas looks blank (variance ${stats.variance})`);
  assert.ok(stats.coverage > 0.05, `the model covers only ${stats.coverage} of the canvas`);

  // Orbit and zoom change the picture.
  const framesBefore = await page.evaluate(() => window.studio.frames);
  const box = await page.locator('canvas').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 150, box.y + box.height / 2 + 40, { steps: 5 });
  await page.mouse.up();
  await page.mouse.wheel(0, -400);
  await page.waitForFunction((f) => window.studio.frames > f, framesBefore);
  await page.waitForTimeout(300);
  const moved = await page.locator('canvas').screenshot();
  assert.notDeepEqual(moved, shot, 'orbit and zoom did not change the view');
  assert.ok(pixelStats(moved).variance > 50);
  assert.deepEqual(errors.filter((e) => !/WebGPU|GPU/.test(e)), [], 'console errors');
});

test('a bad parameter shows an error and keeps the last good model', { timeout: 120_000 }, async () => {
  const { page } = await openStudio(env.browser, env.url);
  await page.waitForFunction(() => window.studio?.state === 'ready', null, { timeout: 60_000 });
  const before = await page.evaluate(() => window.studio.model.checksum);
  await page.fill('#rings', '5000'); // above the limit: the solver must refuse it
  await page.click('#build');
  await page.waitForFunction(() => window.studio.state === 'error');
  assert.match(await page.textContent('#status'), /rings must be between 1 and 200, not 5000/);
  assert.equal(await page.evaluate(() => window.studio.model.checksum), before);
  const stats = pixelStats(await page.locator('canvas').screenshot());
  assert.ok(stats.variance > 50, 'the last good model is still drawn');
});
