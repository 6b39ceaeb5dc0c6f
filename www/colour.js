// Colouring the bars: what each "colour by" mode shows, the colours of a model (and of the
// previous variant beside it, over the same range), which bars are shown, and the legend.
// Pure functions of models; the colour map itself is the crate's (bar_colours).
import { bar_colours, bar_displacement } from './pkg/spaceframe.js';

// Per mode: the legend's title, units, scale and decimals.
const LEGEND = {
  type: ['bar type', '', 1, 0],
  length: ['bar length', ' m', 1, 2],
  bin: ['strut-length bin (5 mm)', '', 1, 0],
  force: ['relaxed force', ' kN', 1e-3, 1],
  angle: ['deviation from 60° (top chords)', '°', 1, 1],
  valence: ['node valence (larger end)', '', 1, 0],
  dihedral: ['cladding dihedral angle (top chords)', '°', 1, 1],
  displacement: ['displacement from the previous variant', ' m', 1, 3],
};

/** The per-bar values `mode` shows on `model` (null when it has none; displacement needs
 *  the `previous` variant with the same nodes). */
export function barValues(model, mode, previous = null) {
  if (mode === 'force') return model.forces || null;
  if (mode === 'angle') return model.angleDev || null;
  if (mode === 'valence') return model.valence || null;
  if (mode === 'dihedral') return model.dihedral || null;
  if (mode === 'displacement') {
    if (!previous) return null;
    try {
      return bar_displacement(previous.positions, model.positions, model.bars);
    } catch {
      return null;
    }
  }
  return model.lengths;
}

/**
 * Colours (RGBA per bar) of `model` by `mode` from its `values`, and of `other` beside it:
 * over the same range when it has values for the mode (both arrays go through one colour
 * map), else by its own lengths. `range` is the colour map's [lo, hi].
 */
export function colourBars(model, values, other, mode) {
  const kind = mode === 'type' ? 'type' : mode === 'bin' ? 'bin' : 'values';
  const n = model.bars.length / 2;
  const otherValues = other && barValues(other, mode);
  let c;
  let otherColours = null;
  if (otherValues) {
    const all = new Float32Array(n + otherValues.length);
    all.set(values);
    all.set(otherValues, n);
    const kinds = new Uint8Array(all.length);
    kinds.set(model.kinds);
    kinds.set(other.kinds, n);
    c = bar_colours(kind, all, kinds);
    otherColours = c.subarray(n, c.length - 2);
  } else {
    c = bar_colours(kind, values, model.kinds);
    if (other) {
      const o = bar_colours('values', other.lengths, other.kinds);
      otherColours = o.subarray(0, other.bars.length / 2);
    }
  }
  const range = new Float32Array(new Uint32Array([c[c.length - 2], c[c.length - 1]]).buffer);
  return { colours: c.subarray(0, n), otherColours, range: [range[0], range[1]] };
}

/**
 * The bars and colours of `model` to draw: only the bar types `show.kinds` (top chord,
 * diagonal, bottom chord) allows, plus node glyphs when `show.nodes` (zero-length bars draw
 * as squares of the bar width).
 */
export function shownBars(model, c, show) {
  let bars = model.bars;
  let colours = c;
  if (!show.kinds.every(Boolean)) {
    const keep = [];
    for (let b = 0; b < model.bars.length / 2; b++) if (show.kinds[model.kinds[b]]) keep.push(b);
    bars = new Uint32Array(2 * keep.length);
    colours = new Uint32Array(keep.length);
    keep.forEach((b, k) => {
      bars[2 * k] = model.bars[2 * b];
      bars[2 * k + 1] = model.bars[2 * b + 1];
      colours[k] = c[b];
    });
  }
  if (!show.nodes) return [bars, colours];
  const nodes = model.positions.length / 3;
  const withNodes = new Uint32Array(bars.length + 2 * nodes);
  withNodes.set(bars);
  const nodeColours = new Uint32Array(colours.length + nodes);
  nodeColours.set(colours);
  for (let i = 0; i < nodes; i++) {
    withNodes[bars.length + 2 * i] = i;
    withNodes[bars.length + 2 * i + 1] = i;
    nodeColours[colours.length + i] = 0x1d2733ff;
  }
  return [withNodes, nodeColours];
}

/** The legend's title and end labels of `mode` over `range`. */
export function legendText(mode, [lo, hi]) {
  const [title, units, scale, digits] = LEGEND[mode];
  const label = (v) => (mode === 'type' ? '' : `${(v * scale).toFixed(digits)}${units}`);
  return { title, lo: label(lo), hi: label(hi) };
}

/** Colours of a pipeline stage's bars (`stage.lengths`): by length, one kind of bar. */
export function stageColours(stage) {
  const n = stage.lengths.length;
  return bar_colours('values', stage.lengths, new Uint8Array(n)).subarray(0, n);
}
