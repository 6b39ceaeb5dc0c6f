// Picking: what the bar or node under the pointer is, as a record (for the tests and the
// console) and a line of text. Pure functions of the model on screen and the index the
// viewer's pick returned (an index among the bars drawn).

const KINDS = ['top chord', 'diagonal', 'bottom chord'];
const kn = (force) => `${(force / 1000).toFixed(1)} kN`;

/** What drawn bar `b` of `model` is: `{picked, text}` (picked null when nothing is there). */
export function describePick(model, b) {
  if (b < 0) return { picked: null, text: 'nothing here' };
  if (model.imported) {
    const picked = importedBar(model, b);
    return { picked, text: describeImported(picked) };
  }
  if (model.shownBars) {
    // The index among the shown bars back to the frame's bar (or a node glyph's node).
    const [i0, j0] = [model.shownBars[2 * b], model.shownBars[2 * b + 1]];
    if (i0 === j0) return describeNode(model, i0);
    for (let k = 0; k < model.bars.length / 2; k++) {
      if (model.bars[2 * k] === i0 && model.bars[2 * k + 1] === j0) { b = k; break; }
    }
  }
  const [i, j] = [model.bars[2 * b], model.bars[2 * b + 1]];
  const force = model.forces[b];
  const picked = {
    bar: b, kind: KINDS[model.kinds[b]], length: model.lengths[b],
    nodes: [model.nodeUids[i], model.nodeUids[j]], force: Number.isNaN(force) ? null : force,
  };
  const text = `bar ${b} (${picked.kind}) · nodes ${picked.nodes.join('–')} · ` +
    `${picked.length.toFixed(3)} m` + (picked.force === null ? '' : ` · ${kn(force)}`);
  return { picked, text };
}

function describeNode(model, i) {
  const p = model.positions.subarray(3 * i, 3 * i + 3);
  const layer = i < model.topCount ? 'top' : 'bottom';
  const at = `(${p[0].toFixed(2)}, ${p[1].toFixed(2)}, ${p[2].toFixed(2)}) m`;
  return {
    picked: { node: model.nodeUids[i], position: Array.from(p) },
    text: `node ${model.nodeUids[i]} (${layer} layer) · ${at}`,
  };
}

// An opened bar: its file properties (EXT_structural_metadata) when the file has them.
function importedBar(model, b) {
  const p = model.barProps;
  const bar = {
    bar: b, length: model.lengths[b], nodes: [model.bars[2 * b], model.bars[2 * b + 1]],
  };
  if (!p) return bar;
  const row = p.values.subarray(b * p.columns.length, (b + 1) * p.columns.length);
  const get = (name) => row[p.columns.indexOf(name)];
  const named = (name) => (p.enums[name] || {})[String(get(name))] ?? null;
  if (Number.isNaN(get('id'))) return bar;
  const force = get('force');
  return {
    ...bar, id: get('id'), kind: named('kind'), part: named('part'),
    nodes: [get('node_a'), get('node_b')], length: get('length'),
    force: Number.isNaN(force) ? null : force, section: get('section'),
  };
}

function describeImported(p) {
  const where = `nodes ${p.nodes.join('–')} · ${p.length.toFixed(3)} m`;
  if (p.id === undefined) return `bar ${p.bar} · ${where}`;
  return `bar ${p.id} (${p.kind}, ${p.part}) · ${where}` +
    ` · ⌀ ${(p.section * 1000).toFixed(0)} mm` + (p.force === null ? '' : ` · ${kn(p.force)}`);
}
