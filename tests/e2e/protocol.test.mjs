// The page <-> worker protocol is written once (www/protocol.js): every request the page
// can build is one the worker dispatches, every reply type the worker sends is one the
// protocol names, and nothing in the page or the worker spells a message type itself.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import { request, REPLY, MODEL_ARRAYS, IMPORTED_ARRAYS, transferables } from '../../www/protocol.js';
import { root } from './harness.mjs';

const read = (f) => readFileSync(join(root, 'www', f), 'utf8');

test('the worker dispatches every request and replies only with named types', () => {
  const worker = read('worker.js');
  const requests = Object.entries(request).map(([name, make]) => [name, make().type]);
  assert.ok(requests.length >= 6);
  for (const [name, type] of requests) {
    assert.equal(type, name, `request.${name} builds type ${type}`);
    assert.ok(worker.includes(`msg.type === '${type}'`), `the worker handles '${type}'`);
  }
  const handled = [...worker.matchAll(/msg\.type === '([a-z]+)'/g)].map((m) => m[1]);
  assert.deepEqual([...new Set(handled)].sort(), requests.map(([, t]) => t).sort());
  const literal = [...worker.matchAll(/type: '([a-z]+)'/g)].map((m) => m[1]);
  assert.deepEqual([...new Set(literal)].sort(), ['error', 'progress', 'ready'],
    'the worker writes only the protocol-level types literally');
  for (const t of Object.values(REPLY)) assert.ok(worker.includes(`REPLY.${t}`), `sends ${t}`);
});

test('the page builds its requests with the protocol, and replies transfer their arrays', () => {
  const page = read('main.js') + read('rpc.js');
  assert.equal(page.match(/ask\(\{\s*type:/g), null, 'no hand-written request');
  const msg = Object.fromEntries(MODEL_ARRAYS.map((n, i) => [n, new Float32Array(i + 1)]));
  const buffers = transferables(msg, MODEL_ARRAYS);
  assert.equal(buffers.length, MODEL_ARRAYS.length);
  assert.ok(buffers.every((b) => b instanceof ArrayBuffer));
  assert.ok(IMPORTED_ARRAYS.every((n) => MODEL_ARRAYS.includes(n)));
  assert.deepEqual(request.run('{}', 3, 1), { type: 'run', scenario: '{}', level: '3', warm: true });
});
