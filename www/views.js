// The named review views, from the scenario and the report: the whole building from above
// the landside, the hall from eye level under its largest span, the tip of the longest pier,
// a funnel's foot, the central entry arch from the road, and a bridge where it meets the
// sides. Pure: a view is a camera (target x, y, z, distance, azimuth, elevation).

const EYE = 1.7; // eye level, m
const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);

/**
 * The camera of view `name` for report `r` and scenario `sc`: `{overview: true}` for the
 * overview (also when there is no report or no funnel, e.g. an opened file), `{camera}`
 * for the others, null when the scenario has nothing to show for it.
 */
export function namedCamera(name, r, sc) {
  const funnels = sc.funnels || [];
  if (name === 'overview' || !r || !funnels.length) return { overview: true };
  const make = CAMERAS[name];
  const camera = make ? make(r, sc, funnels) : null;
  return camera ? { camera } : null;
}

const CAMERAS = {
  // Under the largest span, looking across it from eye level.
  hall(r) {
    const [sx, sy] = r.max_clear_span_at;
    const d = 0.5 * r.max_clear_span_m;
    const tz = 0.45 * r.max_roof_height_m;
    return [sx, sy, tz, d, -Math.PI / 2, Math.asin(Math.max(-0.9, (EYE - tz) / d))];
  },
  pier(r, sc, funnels) {
    const far = (a, f) => (Math.hypot(...f.centre) > Math.hypot(...a.centre) ? f : a);
    const [x, y] = funnels.reduce(far).centre;
    return [x, y, 0.25 * r.max_roof_height_m, 200, Math.atan2(y, x) + 0.6, 0.1];
  },
  // The funnel nearest the largest span, from beside its foot.
  funnel(r, sc, funnels) {
    const at = r.max_clear_span_at;
    const near = funnels.reduce((a, f) => (dist(f.centre, at) < dist(a.centre, at) ? f : a));
    const [x, y] = near.centre;
    const azimuth = Math.atan2(at[1] - y, at[0] - x);
    return [x, y, 0.5 * near.height, 3 * near.roof_radius, azimuth, 0.12];
  },
  // The first bridge where its fillet meets the sides, from outside and a little above.
  bridge(r, sc) {
    const placed = r.steps.map((s) => s.details && s.details.gates).find((g) => g && g.length);
    if (!placed) return null;
    const [x, y, ax, ay] = placed[0];
    const [b, out] = [sc.bridge, sc.perimeter.width];
    return [x + out * ax, y + out * ay, b.floor + 0.5 * b.height, 5 * b.width,
      Math.atan2(ay, ax) + 0.8, 0.3];
  },
  // The central entry arch from the road, at eye level.
  arches(r, sc) {
    const arches = sc.arches || [];
    if (!arches.length) return null;
    const a = arches[Math.floor(arches.length / 2)];
    const [x, y] = a.centre;
    const [tz, d] = [0.6 * a.clear_height, 1.3 * a.span];
    return [x, y, tz, d, Math.atan2(y, x), Math.asin((EYE - tz) / d)];
  },
};
