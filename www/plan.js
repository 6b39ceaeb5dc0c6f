// The plan editor: the scenario's outline, gates and funnels drawn in 2D (north up), and a
// funnel dragged to a new place. Pure page code: it edits numbers, the worker re-solves.
//
// Drag a funnel with the pointer, or select one (click, or the "Funnel #" field) and move
// it with the arrow keys (1 m, Shift 10 m); releasing the pointer or pressing Enter
// commits the move (the page re-solves), Escape puts the funnel back.

/** Points along one outline segment from p to q with bulge b (tan of a quarter of the
 *  signed sweep: positive turns counter-clockwise), p included, q not. */
function segmentPoints(p, q, b) {
  if (Math.abs(b) < 1e-9) return [p];
  const theta = 4 * Math.atan(b);
  const [dx, dy] = [q[0] - p[0], q[1] - p[1]];
  const c = Math.hypot(dx, dy);
  const r = c / (2 * Math.sin(theta / 2)); // signed: the centre is left of p->q when > 0
  const h = r * Math.cos(theta / 2);
  const centre = [(p[0] + q[0]) / 2 - (dy / c) * h, (p[1] + q[1]) / 2 + (dx / c) * h];
  const [ux, uy] = [p[0] - centre[0], p[1] - centre[1]];
  const n = Math.max(2, Math.ceil(Math.abs(theta) / 0.1));
  const out = [];
  for (let i = 0; i < n; i++) {
    const a = (theta * i) / n;
    const [c, s] = [Math.cos(a), Math.sin(a)];
    out.push([centre[0] + ux * c - uy * s, centre[1] + ux * s + uy * c]);
  }
  return out;
}

/** The outline as a closed polyline (arcs sampled every 0.1 rad). */
export function outlinePolyline(outline) {
  const pts = outline.points;
  const out = [];
  for (let i = 0; i < pts.length; i++) {
    out.push(...segmentPoints(pts[i], pts[(i + 1) % pts.length], outline.bulges?.[i] ?? 0));
  }
  return out;
}

export function createPlanEditor(canvas, { onMove, onCommit }) {
  const ctx = canvas.getContext('2d');
  let sc = null;
  let ring = [];
  let selected = 0;
  let offset = [0, 0]; // the pending move of the selected funnel (m)
  let drag = null;
  let fit = { s: 1, ox: 0, oy: 0 };

  function layout() {
    const dpr = window.devicePixelRatio || 1;
    const [w, h] = [Math.round(canvas.clientWidth * dpr), Math.round(canvas.clientHeight * dpr)];
    if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
    const xs = ring.map((p) => p[0]);
    const ys = ring.map((p) => p[1]);
    const [x0, x1, y0, y1] = [Math.min(...xs), Math.max(...xs), Math.min(...ys), Math.max(...ys)];
    const pad = 8 * dpr;
    const s = Math.min((w - 2 * pad) / Math.max(x1 - x0, 1), (h - 2 * pad) / Math.max(y1 - y0, 1));
    fit = { s, ox: (w - s * (x1 - x0)) / 2 - s * x0, oy: (h + s * (y1 - y0)) / 2 + s * y0, dpr };
  }

  const toPx = ([x, y]) => [fit.ox + fit.s * x, fit.oy - fit.s * y];
  const toWorld = (px, py) => [(px - fit.ox) / fit.s, (fit.oy - py) / fit.s];

  function draw() {
    if (!sc) return;
    layout();
    ctx.setTransform(1, 0, 0, 1, 0, 0);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    ctx.lineWidth = fit.dpr;
    ctx.beginPath();
    ring.forEach((p, i) => {
      const [x, y] = toPx(p);
      if (i) ctx.lineTo(x, y); else ctx.moveTo(x, y);
    });
    ctx.closePath();
    ctx.fillStyle = '#eef2f6';
    ctx.fill();
    ctx.strokeStyle = '#5b6978';
    ctx.stroke();
    ctx.fillStyle = '#8a96a3';
    for (const g of sc.gates ?? []) {
      const [x, y] = toPx(g);
      ctx.fillRect(x - fit.dpr, y - fit.dpr, 2 * fit.dpr, 2 * fit.dpr);
    }
    sc.funnels.forEach((f, k) => {
      const [x, y] = toPx(f.centre);
      const r = Math.max(2 * fit.dpr, f.roof_radius * fit.s);
      ctx.beginPath();
      ctx.arc(x, y, r, 0, 2 * Math.PI);
      ctx.fillStyle = k === selected ? 'rgba(214, 96, 31, .35)' : 'rgba(44, 110, 170, .25)';
      ctx.fill();
      ctx.strokeStyle = k === selected ? '#d6601f' : '#2c6eaa';
      ctx.stroke();
    });
    if (offset[0] || offset[1]) {
      const f = sc.funnels[selected];
      const [x, y] = toPx(f.centre);
      const [u, v] = toPx([f.centre[0] + offset[0], f.centre[1] + offset[1]]);
      ctx.setLineDash([3 * fit.dpr, 2 * fit.dpr]);
      ctx.beginPath();
      ctx.arc(u, v, Math.max(2 * fit.dpr, f.roof_radius * fit.s), 0, 2 * Math.PI);
      ctx.moveTo(x, y);
      ctx.lineTo(u, v);
      ctx.strokeStyle = '#d6601f';
      ctx.stroke();
      ctx.setLineDash([]);
    }
  }

  function funnelAt(px, py) {
    const [x, y] = toWorld(px, py);
    let best = -1;
    let bestD = Infinity;
    sc.funnels.forEach((f, k) => {
      const d = Math.hypot(x - f.centre[0], y - f.centre[1]);
      if (d < Math.max(f.roof_radius, 6 / fit.s) && d < bestD) { best = k; bestD = d; }
    });
    return best;
  }

  const pointer = (e) => {
    const r = canvas.getBoundingClientRect();
    return [(e.clientX - r.left) * fit.dpr, (e.clientY - r.top) * fit.dpr];
  };

  function setOffset(dx, dy, notify = true) {
    offset = [Math.round(dx * 2) / 2, Math.round(dy * 2) / 2];
    draw();
    if (notify) onMove(selected, offset[0], offset[1]);
  }

  canvas.addEventListener('pointerdown', (e) => {
    if (!sc) return;
    const [px, py] = pointer(e);
    const k = funnelAt(px, py);
    if (k < 0) return;
    if (k !== selected) { selected = k; offset = [0, 0]; }
    canvas.setPointerCapture(e.pointerId);
    drag = { px, py, start: [...offset], moved: false };
    canvas.focus();
    setOffset(offset[0], offset[1]);
  });
  canvas.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const [px, py] = pointer(e);
    const [dx, dy] = [(px - drag.px) / fit.s, -(py - drag.py) / fit.s];
    if (Math.hypot(px - drag.px, py - drag.py) >= 1) drag.moved = true;
    setOffset(drag.start[0] + dx, drag.start[1] + dy);
  });
  canvas.addEventListener('pointerup', () => {
    const moved = drag?.moved;
    drag = null;
    if (moved && (offset[0] || offset[1])) onCommit();
  });
  canvas.addEventListener('keydown', (e) => {
    if (!sc) return;
    const step = e.shiftKey ? 10 : 1;
    const arrows = {
      ArrowLeft: [-step, 0], ArrowRight: [step, 0], ArrowUp: [0, step], ArrowDown: [0, -step],
    };
    const move = arrows[e.key];
    if (move) {
      setOffset(offset[0] + move[0], offset[1] + move[1]);
      e.preventDefault();
      e.stopPropagation();
    }
    else if (e.key === 'Enter' && (offset[0] || offset[1])) { onCommit(); e.preventDefault(); }
    else if (e.key === 'Escape') { drag = null; setOffset(0, 0); e.stopPropagation(); }
  });
  new ResizeObserver(draw).observe(canvas);

  return {
    /** Shows a scenario (its funnels at their current places, no pending move). */
    setScenario(scenario) {
      sc = scenario;
      ring = outlinePolyline(sc.outline);
      selected = Math.min(selected, sc.funnels.length - 1);
      offset = [0, 0];
      draw();
    },
    /** Mirrors the numeric fields (funnel #, dx, dy) without notifying back. */
    select(k, dx, dy) {
      if (!sc || !sc.funnels[k]) return;
      selected = k;
      setOffset(dx, dy, false);
    },
    /** Where funnel k's centre is on the page (client pixels), for tests. */
    clientPoint(k) {
      const r = canvas.getBoundingClientRect();
      const [x, y] = toPx(sc.funnels[k].centre);
      return [r.left + x / fit.dpr, r.top + y / fit.dpr];
    },
    /** Metres per client pixel. */
    metresPerPixel() { return fit.dpr / fit.s; },
  };
}
