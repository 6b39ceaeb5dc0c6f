// The studio's small charts, each drawn on its own 2D canvas from plain data: the
// form-finding residual per iteration, the node valences of both layers, the bar lengths.

// Residual (log scale) against iteration; pts: [[iteration, residual N], ...].
export function drawResiduals(c, pts) {
  const g = c.getContext('2d');
  g.clearRect(0, 0, c.width, c.height);
  if (pts.length < 2) return;
  const logs = pts.map(([, r]) => Math.log10(Math.max(r, 1e-12)));
  const [lo, hi] = [Math.min(...logs), Math.max(...logs)];
  const last = pts[pts.length - 1][0];
  g.strokeStyle = '#c05a00';
  g.beginPath();
  pts.forEach(([it], k) => {
    const x = (it / last) * (c.width - 2) + 1;
    const y = 2 + (1 - (logs[k] - lo) / (hi - lo || 1)) * (c.height - 16);
    if (k) g.lineTo(x, y); else g.moveTo(x, y);
  });
  g.stroke();
  g.fillStyle = '#1d2733';
  g.font = '10px system-ui';
  const label = `residual 1e${hi.toFixed(1)} → 1e${lo.toFixed(1)} N over ${last} iterations`;
  g.fillText(label, 2, c.height - 2);
}

// Node valence counts, top layer under bottom layer stacked: {valence: count}.
export function drawValence(c, top, bottom) {
  const g = c.getContext('2d');
  const keys = [...new Set([...Object.keys(top), ...Object.keys(bottom)].map(Number))]
    .sort((a, b) => a - b);
  const max = Math.max(...keys.map((k) => (top[k] || 0) + (bottom[k] || 0)));
  g.clearRect(0, 0, c.width, c.height);
  const w = c.width / keys.length;
  keys.forEach((k, i) => {
    const ht = ((top[k] || 0) / max) * (c.height - 14);
    const hb = ((bottom[k] || 0) / max) * (c.height - 14);
    g.fillStyle = '#9aa6b2'; g.fillRect(i * w + 1, c.height - 14 - ht, w - 2, ht);
    g.fillStyle = '#3c82dc'; g.fillRect(i * w + 1, c.height - 14 - ht - hb, w - 2, hb);
    g.fillStyle = '#1d2733'; g.font = '10px system-ui';
    g.fillText(String(k), i * w + w / 2 - 4, c.height - 2);
  });
}

// A 40-bin histogram of bar lengths (m).
export function drawHistogram(c, lengths) {
  const g = c.getContext('2d');
  const bins = 40;
  // Indexed loops: iterating a typed array of 10^5 lengths with for-of costs several ms.
  let lo = Infinity, hi = -Infinity;
  for (let k = 0; k < lengths.length; k++) {
    const l = lengths[k];
    if (l < lo) lo = l;
    if (l > hi) hi = l;
  }
  const counts = new Array(bins).fill(0);
  const scale = bins / (hi - lo + 1e-9);
  for (let k = 0; k < lengths.length; k++) {
    counts[Math.min(bins - 1, Math.floor((lengths[k] - lo) * scale))]++;
  }
  const top = Math.max(...counts);
  g.clearRect(0, 0, c.width, c.height);
  g.fillStyle = '#3b528b';
  counts.forEach((n, i) => {
    const h = (n / top) * (c.height - 14);
    g.fillRect((i * c.width) / bins, c.height - 14 - h, c.width / bins - 1, h);
  });
  g.fillStyle = '#1d2733';
  g.font = '10px system-ui';
  g.fillText(`${lo.toFixed(2)} m`, 0, c.height - 2);
  const t = `${hi.toFixed(2)} m`;
  g.fillText(t, c.width - g.measureText(t).width, c.height - 2);
}
