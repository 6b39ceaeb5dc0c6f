// The static site: scripts/build-site.sh writes dist/, a plain static server (Python's
// http.server, which knows nothing of the project) serves it, and the studio opens, shows
// the prebuilt model at once, solves the airport to the golden checksum, and a share link
// made there names that site and re-solves to the same checksum.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawn } from 'node:child_process';
import { readFileSync, existsSync } from 'node:fs';
import { join } from 'node:path';
import { launch, openStudio, root } from './harness.mjs';

let env, server, siteUrl;
before(async () => {
  execFileSync('bash', ['scripts/build-site.sh'], { cwd: root, stdio: 'inherit', env: { ...process.env, PREBUILT: '1' } });
  env = await launch();
  const port = 20000 + Math.floor(Math.random() * 20000);
  server = spawn('python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '--directory', join(root, 'dist')], { stdio: 'ignore' });
  siteUrl = `http://127.0.0.1:${port}/`;
  for (let i = 0; i < 100; i++) {
    try { if ((await fetch(siteUrl)).ok) break; } catch { /* not up yet */ }
    await new Promise((r) => setTimeout(r, 100));
  }
});
after(async () => { server?.kill(); await env?.close(); });

const solved = (page, checksum) => page.waitForFunction((c) => window.studio?.state === 'ready' && window.studio.model?.checksum === c,
  checksum, { timeout: 180_000 });

test('dist/ from a plain static server: prebuilt view, solve, share link', { timeout: 400_000 }, async () => {
  for (const f of ['index.html', 'main.js', 'worker.js', 'pkg/spaceframe.js', 'pkg/spaceframe_bg.wasm', 'vendor/meshopt_decoder.mjs', 'default.glb']) {
    assert.ok(existsSync(join(root, 'dist', f)), `dist/${f}`);
  }
  const golden = readFileSync(new URL('../golden/airport_review.checksum', import.meta.url), 'utf8').trim();
  const { page, errors } = await openStudio(env.browser, siteUrl);
  // The prebuilt model shows before the live one is solved.
  await page.waitForFunction(() => window.studio?.prebuilt === true, null, { timeout: 60_000 });
  await solved(page, golden);
  await page.click('#share');
  await page.waitForFunction(() => window.studio.share);
  const link = await page.evaluate(() => window.studio.share);
  assert.ok(link.startsWith(siteUrl), `the link names the site it was made on: ${link.slice(0, 80)}`);
  const fresh = await openStudio(env.browser, link);
  await solved(fresh.page, golden);
  const check = await fresh.page.evaluate(() => window.studio.linkCheck);
  assert.ok(check && check.matches, `link checksum: ${JSON.stringify(check)}`);
  assert.deepEqual([...errors, ...fresh.errors].filter((e) => !/WebGPU|GPU/.test(e)), [], 'console errors');
  await fresh.page.close();
  await page.close();
});
