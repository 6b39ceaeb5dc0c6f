// The page's pure modules, without a browser: the undo/redo history of the state object,
// the review views' cameras and what a pick describes.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { createState, createHistory } from '../../www/state.js';
import { namedCamera } from '../../www/views.js';
import { describePick } from '../../www/pick.js';

test('undo and redo walk the scenarios back and forth, and a new edit forgets the redo', () => {
  const h = createHistory();
  assert.equal(h.undo('a'), null, 'nothing to undo yet');
  h.record(null); // the first scenario on screen replaces nothing
  assert.equal(h.canUndo, false);
  h.record('a'); // b replaces a
  h.record('b'); // c replaces b
  assert.equal(h.undo('c'), 'b');
  assert.equal(h.undo('b'), 'a');
  assert.equal(h.canUndo, false);
  assert.equal(h.redo('a'), 'b');
  assert.equal(h.canRedo, true);
  h.record('b'); // a new edit on b
  assert.equal(h.canRedo, false, 'a new edit forgets what was undone');
  assert.equal(h.undo('d'), 'b');
  const s = createState();
  assert.equal(s.current, null);
  assert.equal(s.history.canUndo, false);
});

test('review cameras follow the report and the scenario', () => {
  const sc = {
    funnels: [{ centre: [0, 0], height: 20, roof_radius: 10 },
      { centre: [300, 0], height: 20, roof_radius: 10 }],
    arches: [{ centre: [0, -200], span: 115, clear_height: 12 }],
  };
  const r = { max_clear_span_at: [100, 0], max_clear_span_m: 120, max_roof_height_m: 40, steps: [] };
  assert.deepEqual(namedCamera('overview', r, sc), { overview: true });
  assert.deepEqual(namedCamera('hall', null, sc), { overview: true }, 'no report: overview');
  const hall = namedCamera('hall', r, sc).camera;
  assert.deepEqual(hall.slice(0, 4), [100, 0, 18, 60]);
  assert.ok(hall[5] < 0, 'looking up from eye level');
  assert.deepEqual(namedCamera('pier', r, sc).camera.slice(0, 2), [300, 0], 'the farthest funnel');
  assert.deepEqual(namedCamera('funnel', r, sc).camera.slice(0, 2), [0, 0], 'nearest the span');
  assert.deepEqual(namedCamera('arches', r, sc).camera.slice(0, 2), [0, -200]);
  assert.equal(namedCamera('bridge', r, sc), null, 'no bridge placed');
  assert.equal(namedCamera('nowhere', r, sc), null);
});

test('a pick names the bar, or the node of a glyph, or nothing', () => {
  const model = {
    bars: new Uint32Array([0, 1, 1, 2]), kinds: new Uint8Array([0, 1]),
    lengths: new Float32Array([1.5, 2.25]), forces: new Float32Array([12000, NaN]),
    nodeUids: new Float64Array([10, 11, 12]), positions: new Float32Array(9), topCount: 2,
    shownBars: null,
  };
  assert.deepEqual(describePick(model, -1), { picked: null, text: 'nothing here' });
  const bar = describePick(model, 0);
  assert.deepEqual(bar.picked, { bar: 0, kind: 'top chord', length: 1.5, nodes: [10, 11], force: 12000 });
  assert.match(bar.text, /bar 0 \(top chord\) · nodes 10–11 · 1\.500 m · 12\.0 kN/);
  assert.equal(describePick(model, 1).picked.force, null);
  // Only diagonals shown, plus a glyph for node 2: drawn bar 0 is frame bar 1.
  const shown = { ...model, shownBars: new Uint32Array([1, 2, 2, 2]) };
  assert.equal(describePick(shown, 0).picked.bar, 1);
  assert.deepEqual(describePick(shown, 1).picked, { node: 12, position: [0, 0, 0] });
  assert.match(describePick(shown, 1).text, /node 12 \(bottom layer\)/);
});
