// Members as solids in any viewer. The full-level airport written with instanced tubes
// (EXT_mesh_gpu_instancing; with and without EXT_meshopt_compression) passes the Khronos
// validator, loads in a plain three.js page (GLTFLoader, headless Chromium) with one
// instance per bar and per node, and opens in the studio by ?model= where picking a bar
// shows the id and values of its row in the file's property table (EXT_structural_metadata),
// the same as bars.csv. Records the sizes of lines and tubes, with and without meshopt, at
// review and full level (target/e2e/sizes.json).
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync, statSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import validator from 'gltf-validator';
import { launch, root, artifacts, pixelStats } from './harness.mjs';

let env;
before(async () => { env = await launch(); });
after(async () => { await env?.close(); });

const exe = join(root, 'target', 'release', 'spaceframe');
const files = {};

function write(level, members, meshopt) {
  const name = `airport-${level}-${members}${meshopt ? '-meshopt' : ''}`;
  const out = join(artifacts, `${name}.glb`);
  const args = ['run', '--level', level, '--members', members, '--out', out, '--quiet'];
  if (meshopt) args.push('--meshopt');
  if (level === 'full' && members === 'tubes' && meshopt) {
    args.push('--report', join(artifacts, 'airport-full-report.json'), '--csv', join(artifacts, 'airport-full-'));
  }
  execFileSync(exe, args, { cwd: root, encoding: 'utf8' });
  files[name] = out;
  return { name, bytes: statSync(out).size };
}

test('tubes: validator, three.js GLTFLoader, and the studio with picking', { timeout: 900_000 }, async () => {
  execFileSync('cargo', ['build', '--quiet', '--release', '--bin', 'spaceframe'], { cwd: root, stdio: 'inherit' });
  const sizes = {};
  for (const level of ['review', 'full']) {
    for (const members of ['lines', 'tubes']) {
      for (const meshopt of [false, true]) {
        const { name, bytes } = write(level, members, meshopt);
        sizes[name] = bytes;
      }
    }
  }
  writeFileSync(join(artifacts, 'sizes.json'), JSON.stringify(sizes, null, 1));
  console.log('sizes (MB):', Object.entries(sizes).map(([k, v]) => `${k} ${(v / 1e6).toFixed(1)}`).join(', '));
  // 1,289,544 bars with the 46 bridges' 7.5-degree sections: 34.0 MB (26.4 bytes a bar).
  const report = JSON.parse(readFileSync(join(artifacts, 'airport-full-report.json'), 'utf8'));
  const perBar = sizes['airport-full-tubes-meshopt'] / report.bars;
  assert.ok(perBar < 28, `full-level tubes with meshopt under 28 bytes a bar (${perBar.toFixed(1)})`);
  assert.ok(sizes['airport-full-tubes-meshopt'] < 0.5 * sizes['airport-full-tubes'], 'meshopt halves the tubes at least');

  for (const name of ['airport-full-tubes', 'airport-full-tubes-meshopt', 'airport-review-lines-meshopt']) {
    const report = await validator.validateBytes(new Uint8Array(readFileSync(files[name])), { maxIssues: 200, writeTimestamp: false });
    const { numErrors, numWarnings, messages } = report.issues;
    assert.equal(numErrors, 0, `${name}: ${JSON.stringify(messages.slice(0, 5))}`);
    assert.equal(numWarnings, 0, `${name}: ${JSON.stringify(messages.filter((m) => m.severity <= 1).slice(0, 5))}`);
    // What the validator does not know it says so (infos), and nothing else is wrong.
    const unknown = messages.filter((m) => m.code === 'UNSUPPORTED_EXTENSION').map((m) => m.message.match(/'(.*)'/)[1]);
    console.log(`${name}: validator 0 errors, 0 warnings; extensions it cannot check: ${unknown.join(', ')}`);
  }

  const byKind = report.frame.by_kind;
  const want = { top_chords: byKind.top_chord.count, diagonals: byKind.diagonal.count, bottom_chords: byKind.bottom_chord.count };

  // A plain three.js page.
  const page = await env.browser.newPage({ viewport: { width: 1280, height: 720 } });
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.route('**/three-test/**', (route) => {
    const path = new URL(route.request().url()).pathname.replace(/^\/three-test\//, '');
    const file = path === 'index.html' ? join(root, 'tests/e2e/pages/three.html')
      : path === 'model.glb' ? files['airport-full-tubes-meshopt']
      : path.startsWith('three/') ? join(root, 'node_modules', path)
      : path.startsWith('meshopt/') ? join(root, 'node_modules/meshoptimizer', path.slice(8)) : null;
    return file ? route.fulfill({ path: file }) : route.fulfill({ status: 404, body: 'not found' });
  });
  const t0 = Date.now();
  await page.goto(`${env.url}three-test/index.html?model=model.glb&view=-200,10,-150,380`);
  await page.waitForFunction(() => window.result, null, { timeout: 600_000 });
  const result = await page.evaluate(() => window.result);
  assert.equal(result.error, undefined, result.error);
  console.log(`three.js: loaded and drawn in ${Date.now() - t0} ms: ${JSON.stringify(result.instances)}`);
  for (const [k, n] of Object.entries(want)) assert.equal(result.instances[k], n, `${k} instances`);
  assert.equal(result.instances.top_nodes + result.instances.bottom_nodes, report.nodes);
  // SwiftShader draws the 1.3 M instanced tubes on the CPU: a frame can take tens of seconds.
  const shot = await page.screenshot({ timeout: 180_000 });
  writeFileSync(join(artifacts, 'three-tubes-full.png'), shot);
  assert.ok(pixelStats(shot).variance > 50, 'the three.js page drew something');
  // Close to a hall funnel (model (97, 91)): the members are solids.
  await page.evaluate(() => window.view(97, 14, -91, 38));
  const close = await page.screenshot({ timeout: 180_000 });
  writeFileSync(join(artifacts, 'three-tubes-funnel.png'), close);
  assert.ok(pixelStats(close).variance > 50, 'the close-up drew something');
  assert.deepEqual(errors, []);
  await page.close();

  // The studio opens the same file by ?model= and picks a bar with its file properties.
  const studio = await env.browser.newPage({ viewport: { width: 1280, height: 720 } });
  studio.on('pageerror', (e) => errors.push(String(e)));
  await studio.route('**/models/airport-tubes.glb', (route) => route.fulfill({ path: files['airport-full-tubes-meshopt'] }));
  await studio.goto(`${env.url}?model=${encodeURIComponent(`${env.url}models/airport-tubes.glb`)}`);
  await studio.waitForFunction(() => ['ready', 'error'].includes(window.studio?.state) && window.studio.runs > 0, null, { timeout: 300_000 });
  const s = await studio.evaluate(() => ({ state: window.studio.state, error: window.studio.error, model: window.studio.model }));
  assert.equal(s.state, 'ready', s.error);
  assert.equal(s.model.counts.bars, report.bars);
  await studio.keyboard.press('2');
  await studio.waitForTimeout(500);
  const box = await studio.locator('#canvas').boundingBox();
  let picked = null;
  for (const [fx, fy] of [[0.5, 0.5], [0.52, 0.5], [0.5, 0.53], [0.45, 0.48], [0.6, 0.4], [0.4, 0.6], [0.55, 0.55]]) {
    await studio.mouse.click(box.x + fx * box.width, box.y + fy * box.height);
    picked = await studio.evaluate(() => window.studio.picked);
    if (picked) break;
  }
  assert.ok(picked && picked.id !== undefined, `no bar with properties picked: ${JSON.stringify(picked)}`);
  const text = await studio.textContent('#pick');
  assert.match(text, new RegExp(`^bar ${picked.id} \\((top_chord|diagonal|bottom_chord), (roof|funnel|side|canopy|seam|bridge)\\)`));
  // The same id and length as bars.csv.
  const row = readFileSync(join(artifacts, 'airport-full-bars.csv'), 'utf8').split('\n')
    .find((l) => l.startsWith(`${picked.id},`)).split(',');
  assert.equal(Number(row[1]), picked.nodes[0]);
  assert.ok(Math.abs(Number(row[4]) - picked.length) < 1e-3, `${row[4]} vs ${picked.length}`);
  assert.equal(row[6], picked.part, 'the same part in bars.csv and the GLB');
  console.log(`studio pick on the opened file: ${text}`);
  writeFileSync(join(artifacts, 'studio-opened-tubes.png'), await studio.screenshot());
  assert.deepEqual(errors, []);
  await studio.close();
});
