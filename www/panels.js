// The side panels: the metrics table of a run (or of an opened file), the step list with
// its progress, and the edit controls read into and filled from a scenario. Functions of
// data and the elements they write; no state of their own.

const td = (text) => Object.assign(document.createElement('td'), { textContent: String(text) });

/** The table body `tbody` shows `rows` ([label, value] pairs). */
export function fillTable(tbody, rows) {
  tbody.replaceChildren(...rows.map(([k, v]) => {
    const tr = document.createElement('tr');
    tr.append(td(k), td(v));
    return tr;
  }));
}

const deg = (x) => `${x.toFixed(1)}°`;
const cause = (k) => k.replace(/([a-z])([A-Z])/g, '$1 $2').toLowerCase();

/** The metrics table of a run: `r` its report, `msg` the worker's reply. */
export function runRows(r, msg) {
  const f = r.frame;
  const relax = `${msg.relaxIterations} it${msg.warm ? ' (warm)' : ''}, ` +
    `${msg.relaxConverged ? 'converged' : 'not converged'}`;
  const odd = Object.entries(r.odd_valence.by_cause).map(([k, n]) => `${n} ${cause(k)}`);
  const lean = Math.max(...r.funnel_report.map((x) => x.lean_deg));
  const ponding = r.ponding.minima
    ? `${r.ponding.minima} (deepest ${(r.ponding.deepest_m * 100).toFixed(0)} cm)` : 'none';
  return [
    ['scenario', r.scenario.split(':')[0]], ['PTQ levels', r.levels],
    ['nodes', r.nodes], ['bars', r.bars], ['funnels', r.funnels], ['bridges', r.bridges],
    ['strut lengths (5 mm)', f.length_bins], ['min member angle', deg(f.member_angle_min_deg)],
    ['depth', `${f.depth.min.toFixed(2)}–${f.depth.max.toFixed(2)} m`],
    ['relaxation', relax],
    ['max funnel lean', `${lean.toFixed(2)}°`],
    ['negative slope', `${r.negative_slope_area.toFixed(0)} m²`],
    ['odd valence', `${r.odd_valence.odd} of ${r.odd_valence.interior}: ${odd.join(', ')}`],
    ['ponding points', ponding],
    ['warnings', r.warnings.length ? r.warnings.join('; ') : 'none'],
    ['largest clear span', `${r.max_clear_span_m.toFixed(0)} m`],
    ...r.clearances.map(clearanceRow),
    ['cladding dihedral',
      `max ${deg(r.envelope.dihedral.max_deg)}, p99 ${deg(r.envelope.dihedral.p99_deg)}`],
    ...r.envelope.seams.map((s) => [`seam ${s.name}`,
      `max ${deg(s.seam.max_deg)}, excess ${deg(s.excess_mean_deg)}`]),
    ['solve time', `${(msg.ms / 1000).toFixed(2)} s`], ['checksum', msg.checksum],
    ['solver memory (peak)', `${(msg.wasmBytes / 2 ** 20).toFixed(0)} MiB`],
  ];
}

function clearanceRow(c) {
  if (c.violations) {
    return [`clearance: ${c.name}`,
      `${c.violations} nodes inside, ${c.max_intrusion_m.toFixed(2)} m deep`];
  }
  const margin = c.margin_m === null ? 'no node inside' : `${c.margin_m.toFixed(2)} m margin`;
  return [`clearance: ${c.name}`, `kept (${margin})`];
}

/** The metrics table of an opened file. */
export function openedRows(name, msg) {
  return [
    ['opened', name], ['nodes', msg.positions.length / 3], ['bars', msg.bars.length / 2],
    ['triangles', msg.triangles.length / 3], ['checksum', msg.checksum],
  ];
}

/**
 * The step list `list` and the bar `progress` over `steps` (labels): steps before `done`
 * are done, step `done` is active while `active`; with `ran` (the labels of the steps that
 * ran) the others are marked as kept from the previous run.
 */
export function showSteps(list, progress, steps, done, active, ran = null) {
  progress.value = done;
  progress.max = steps.length;
  const state = (s, i) => {
    if (i >= done) return i === done && active ? 'active' : '';
    return ran && !ran.includes(s) ? 'done kept' : 'done';
  };
  list.replaceChildren(...steps.map((s, i) => Object.assign(document.createElement('li'), {
    textContent: s, className: state(s, i),
    title: state(s, i).includes('kept') ? 'unchanged: kept from the previous run' : '',
  })));
}

// The edit controls (element ids) and the scenario fields they show; loads in kN.
export const EDIT_CONTROLS = ['gravity', 'side-pressure', 'depth-min', 'funnel', 'funnel-dx',
  'funnel-dy'];

/** The edit controls' values as a scenario shows them (no funnel moved yet). */
export function controlsOf(sc) {
  return {
    'gravity': sc.loads.gravity / 1000, 'side-pressure': sc.loads.side_pressure / 1000,
    'depth-min': sc.frame.min, 'funnel-dx': 0, 'funnel-dy': 0,
  };
}

/**
 * `text` (a scenario) with the controls' values `v` applied: loads, the frame's minimum
 * depth and the funnel move, which `moveFunnel` (the crate's: in a symmetric scenario its
 * mirror partner moves mirrored) makes.
 */
export function applyControls(text, v, moveFunnel) {
  const sc = JSON.parse(text);
  sc.loads.gravity = v['gravity'] * 1000;
  sc.loads.side_pressure = v['side-pressure'] * 1000;
  sc.frame.min = v['depth-min'];
  sc.frame.max = Math.max(sc.frame.max, sc.frame.min);
  const moved = moveFunnel(JSON.stringify(sc), v['funnel'], v['funnel-dx'], v['funnel-dy']);
  return JSON.stringify(JSON.parse(moved), null, 1);
}
