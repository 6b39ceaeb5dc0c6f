// The frame's GLB passes the Khronos glTF-Validator (npm gltf-validator) with no errors
// and no warnings, for every colouring; a corrupted copy is caught (so the check can fail).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { readFileSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import validator from 'gltf-validator';
import { root, artifacts } from './harness.mjs';

const exe = join(root, 'target', 'debug', 'spaceframe');

function cli(...args) {
  return execFileSync(exe, args, { cwd: root, encoding: 'utf8' });
}

test('frame GLB validates with no errors or warnings', async () => {
  execFileSync('cargo', ['build', '--quiet', '--bin', 'spaceframe'], { cwd: root, stdio: 'inherit' });
  const obj = join(artifacts, 'dome.obj');
  cli('demo', '8', '6', '--obj', obj);
  for (const color of ['type', 'length', 'force']) {
    const glb = join(artifacts, `dome-${color}.glb`);
    const metrics = JSON.parse(cli('frame', obj, '--depth', '1.5', '--depth-max', '3', '--supports', '0,0', '--color', color, '--out', glb));
    const bytes = new Uint8Array(readFileSync(glb));
    const report = await validator.validateBytes(bytes, { maxIssues: 50, writeTimestamp: false });
    const { numErrors, numWarnings, numInfos, numHints, messages } = report.issues;
    assert.equal(numErrors, 0, JSON.stringify(messages));
    assert.equal(numWarnings, 0, JSON.stringify(messages));
    console.log(`${color}: ${bytes.length} bytes, ${metrics.bars} bars, infos ${numInfos}, hints ${numHints}, primitives ${report.info.totalVertexCount} vertices`);
    assert.equal(report.info.drawCallCount, 6, 'cladding, three bar types, two node layers');
  }
  // Corrupt the first POSITION accessor's declared max: the validator must object.
  const glb = readFileSync(join(artifacts, 'dome-type.glb'));
  const jsonLength = glb.readUInt32LE(12);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  json.accessors[0].max = [0, 0, 0];
  let text = JSON.stringify(json);
  text = text.padEnd(Math.ceil(text.length / 4) * 4, ' ');
  const bin = glb.subarray(20 + jsonLength);
  const out = Buffer.alloc(20 + text.length + bin.length);
  out.write('glTF', 0); out.writeUInt32LE(2, 4); out.writeUInt32LE(out.length, 8);
  out.writeUInt32LE(text.length, 12); out.write('JSON', 16); out.write(text, 20);
  bin.copy(out, 20 + text.length);
  writeFileSync(join(artifacts, 'dome-corrupt.glb'), out);
  const bad = await validator.validateBytes(new Uint8Array(out), { maxIssues: 50 });
  assert.ok(bad.issues.numErrors > 0, 'a wrong accessor max is an error');
});

// The default scenario declares the mirror axis x = 0; read back with a reader of our own
// (not the crate's), every node of the exported frame has a node at its mirror image.
test('the exported airport frame is mirror-symmetric about x = 0', () => {
  execFileSync('cargo', ['build', '--quiet', '--bin', 'spaceframe'], { cwd: root, stdio: 'inherit' });
  const out = join(artifacts, 'airport-review.glb');
  cli('run', '--level', 'review', '--out', out);
  const glb = readFileSync(out);
  const jsonLength = glb.readUInt32LE(12);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  const bin = glb.subarray(28 + jsonLength);
  const points = [];
  for (const node of json.nodes.filter((n) => n.name === 'top_nodes' || n.name === 'bottom_nodes')) {
    const acc = json.accessors[json.meshes[node.mesh].primitives[0].attributes.POSITION];
    const view = json.bufferViews[acc.bufferView];
    const f = new Float32Array(bin.buffer, bin.byteOffset + (view.byteOffset ?? 0) + (acc.byteOffset ?? 0), acc.count * 3);
    for (let i = 0; i < acc.count; i++) points.push([f[3 * i], f[3 * i + 1], f[3 * i + 2]]);
  }
  assert.ok(points.length > 10000, `${points.length} nodes`);
  // A hash grid of 5 cm cells; the nearest node to each mirror image among the 27 cells.
  const cell = 0.05;
  const key = (x, y, z) => `${Math.floor(x / cell)},${Math.floor(y / cell)},${Math.floor(z / cell)}`;
  const grid = new Map();
  for (const p of points) {
    const k = key(...p);
    if (!grid.has(k)) grid.set(k, []);
    grid.get(k).push(p);
  }
  let worst = 0;
  let missing = 0;
  for (const [x, y, z] of points) {
    const q = [-x, y, z];
    let best = Infinity;
    for (let i = -1; i <= 1; i++) for (let j = -1; j <= 1; j++) for (let k = -1; k <= 1; k++) {
      const near = grid.get(key(q[0] + i * cell, q[1] + j * cell, q[2] + k * cell)) ?? [];
      for (const p of near) best = Math.min(best, Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
    }
    if (best > 1e-3) missing += 1;
    else worst = Math.max(worst, best);
  }
  console.log(`${points.length} nodes, ${missing} without a mirror partner within 1 mm, worst ${worst.toExponential(2)} m (float32)`);
  assert.equal(missing, 0);
});
