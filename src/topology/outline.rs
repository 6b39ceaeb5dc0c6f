//! Plan outlines: a closed polyline whose segments may be circular arcs, given by bulges
//! (DXF convention: bulge = tan(theta / 4), theta the arc's included angle, positive to the
//! left of the chord direction, 0 for a straight segment).

use glam::DVec2;

use crate::geom::{det, fmin};
use serde::{Deserialize, Serialize};

/// A closed plan outline, counter-clockwise (clockwise input is reversed on validation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Outline {
    /// Corner points (m), not repeating the first at the end.
    pub points: Vec<[f64; 2]>,
    /// One bulge per segment (segment i runs from point i to point i + 1, wrapping);
    /// missing or empty means all straight.
    #[serde(default)]
    pub bulges: Vec<f64>,
    /// Column (funnel) centres in plan (m); the Voronoi topology centres its cells on them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub columns: Vec<[f64; 2]>,
}

/// What is wrong with an outline; names the point or segment.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OutlineError {
    /// Fewer than three points.
    #[error("an outline needs at least 3 points, got {0}")]
    TooFewPoints(usize),
    /// A coordinate is NaN or infinite.
    #[error("outline point {0} has a non-finite coordinate")]
    NonFinite(usize),
    /// A bulge is not finite or makes an arc of 360 degrees or more.
    #[error(
        "outline bulge {0} must be finite with |bulge| < 1 (an arc under 180 degrees each \
        side), got {1}"
    )]
    BadBulge(usize, f64),
    /// The bulge list has the wrong length.
    #[error("outline has {points} points but {bulges} bulges (give one per segment or none)")]
    BulgeCount {
        /// Number of points.
        points: usize,
        /// Number of bulges.
        bulges: usize,
    },
    /// Two consecutive points coincide.
    #[error("outline segment {0} has zero length")]
    ZeroLength(usize),
    /// Two segments cross.
    #[error("outline segments {0} and {1} intersect (the outline must be a simple closed curve)")]
    SelfIntersection(usize, usize),
    /// Zero enclosed area.
    #[error("the outline encloses no area")]
    ZeroArea,
}

/// A validated outline with derived per-segment data, ready for sampling.
#[derive(Clone, Debug, PartialEq)]
pub struct Boundary {
    points: Vec<DVec2>,
    bulges: Vec<f64>,
    /// Per segment, its circle (see [`Boundary::arc`]), computed once: the queries
    /// (`closest`, `point`) run per node of the plan and need no trigonometry of their own.
    arcs: Vec<Option<(DVec2, f64, f64, f64)>>,
    /// Per segment, the disc of [`Boundary::lower_bound`]: an arc's circle, a straight
    /// segment's midpoint and half length.
    discs: Vec<(DVec2, f64)>,
    /// The segments that can be nearest, per cell of a grid around the outline, built once
    /// the outline has answered [`LAZY_QUERIES`] closest-point queries without it.
    grid: LazyGrid,
}

/// Closest-point queries a [`Boundary`] answers by [`Boundary::closest_by_bounds`] before
/// it builds its [`SegmentGrid`]: the grid measures every segment from each of its cells'
/// centres (about 35,000 measures on the airport, 13 ms in the worker), which a few
/// thousand queries repay, but a scenario's validation (a query per funnel and gate) or a
/// depth edit (a frame on an unchanged plan) never. Both ways give the same answer.
const LAZY_QUERIES: u32 = 2048;

/// A [`SegmentGrid`] built on first need (see [`LAZY_QUERIES`]); thread-safe, and equal to
/// any other (it is a function of the outline, which [`Boundary`]'s equality compares).
#[derive(Debug, Default)]
struct LazyGrid {
    grid: std::sync::OnceLock<SegmentGrid>,
    queries: std::sync::atomic::AtomicU32,
}

impl Clone for LazyGrid {
    fn clone(&self) -> Self {
        let queries = self.queries.load(std::sync::atomic::Ordering::Relaxed);
        Self { grid: self.grid.clone(), queries: queries.into() }
    }
}

impl PartialEq for LazyGrid {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Points per segment of [`Boundary::samples`].
const SAMPLES_PER_SEGMENT: usize = 16;

/// Cells along the longer side of a [`SegmentGrid`].
const GRID_CELLS: f64 = 48.0;

/// The grid extends this fraction of the outline's larger extent beyond its box each way.
const GRID_MARGIN: f64 = 0.1;

/// Per cell of a grid over the outline's box (widened by [`GRID_MARGIN`]), the segments
/// that can be nearest to a point in the cell: for p within the cell's half diagonal h of
/// its centre c, |d(p, s) - d(c, s)| <= h for every segment s, so only segments with
/// d(c, s) <= min over s' of d(c, s') + 2 h can be nearest; the lists keep those, with a
/// margin far above rounding. A query in the grid measures its cell's list alone (a few of
/// the airport's 22 segments), one outside it every segment.
#[derive(Clone, Debug, Default, PartialEq)]
struct SegmentGrid {
    origin: DVec2,
    size: f64,
    dims: [usize; 2],
    /// Cell c's segments are `items[start[c]..start[c + 1]]`, ascending.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl SegmentGrid {
    /// The cell holding `p`, if any (x fastest).
    #[inline]
    fn cell(&self, p: DVec2) -> Option<usize> {
        let q = (p - self.origin) / self.size;
        if !(q.x >= 0.0 && q.y >= 0.0) {
            return None;
        }
        let (i, j) = (q.x as usize, q.y as usize);
        (i < self.dims[0] && j < self.dims[1]).then_some(j * self.dims[0] + i)
    }

    fn segments(&self, c: usize) -> &[u32] {
        &self.items[self.start[c] as usize..self.start[c + 1] as usize]
    }
}

impl Outline {
    /// A rectangle `[0, w] x [0, h]`.
    pub fn rectangle(w: f64, h: f64) -> Self {
        Self {
            points: vec![[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]],
            bulges: vec![],
            columns: vec![],
        }
    }

    /// A disc of radius `r` centred at the origin, as four quarter arcs.
    pub fn disc(r: f64) -> Self {
        let b = det::tan(std::f64::consts::FRAC_PI_2 / 4.0);
        Self {
            points: vec![[r, 0.0], [0.0, r], [-r, 0.0], [0.0, -r]],
            bulges: vec![b; 4],
            columns: vec![],
        }
    }

    /// Checks the outline and orients it counter-clockwise.
    pub fn validate(&self) -> Result<Boundary, OutlineError> {
        let n = self.points.len();
        if n < 3 {
            return Err(OutlineError::TooFewPoints(n));
        }
        if let Some(i) = self.points.iter().position(|p| !(p[0].is_finite() && p[1].is_finite())) {
            return Err(OutlineError::NonFinite(i));
        }
        let bulges = match self.bulges.len() {
            0 => vec![0.0; n],
            m if m == n => self.bulges.clone(),
            m => return Err(OutlineError::BulgeCount { points: n, bulges: m }),
        };
        if let Some(i) = bulges.iter().position(|b| !(b.is_finite() && b.abs() < 1.0)) {
            return Err(OutlineError::BadBulge(i, bulges[i]));
        }
        let points: Vec<DVec2> = self.points.iter().map(|&p| DVec2::from(p)).collect();
        for i in 0..n {
            if points[i].distance(points[(i + 1) % n]) < 1e-9 {
                return Err(OutlineError::ZeroLength(i));
            }
        }
        let mut b = Boundary::new(points, bulges);
        // Self-intersection on a fine sampling (arcs included).
        let poly: Vec<(DVec2, usize)> = b.samples().map(|(s, t)| (b.point(s, t), s)).collect();
        if let Some((i, j)) = first_crossing(&poly.iter().map(|p| p.0).collect::<Vec<_>>()) {
            return Err(OutlineError::SelfIntersection(poly[i].1, poly[j].1));
        }
        let area = b.signed_area();
        if area.abs() < 1e-9 {
            return Err(OutlineError::ZeroArea);
        }
        if area < 0.0 {
            // Reverse: segment i (p_i -> p_i+1, bulge b_i) becomes p_i+1 -> p_i with -b_i.
            let mut points = b.points;
            points.reverse();
            let mut nb: Vec<f64> = b.bulges.iter().map(|x| -x).collect();
            nb.reverse();
            nb.rotate_left(1);
            b = Boundary::new(points, nb);
        }
        Ok(b)
    }
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The first pair (i, j), i < j, in lexicographic order, of non-adjacent segments of the
/// closed polygon `poly` (segment k from point k to point k + 1) that cross, if any. The
/// segments are swept in order of their smallest x, so only pairs whose x ranges overlap
/// are tested (a fraction of all pairs on an outline's fine sampling).
fn first_crossing(poly: &[DVec2]) -> Option<(usize, usize)> {
    let m = poly.len();
    let seg = |k: usize| (poly[k], poly[(k + 1) % m]);
    let spans: Vec<(f64, f64)> = (0..m)
        .map(|k| {
            let (a, b) = seg(k);
            (a.x.min(b.x), a.x.max(b.x))
        })
        .collect();
    let span = |k: usize| spans[k];
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|a, b| span(*a).0.total_cmp(&span(*b).0));
    let mut first: Option<(usize, usize)> = None;
    for (k, &a) in order.iter().enumerate() {
        let hi = span(a).1;
        for &b in order[k + 1..].iter().take_while(|b| span(**b).0 <= hi) {
            let (i, j) = (a.min(b), a.max(b));
            let tested = j >= i + 2 && (j + 1) % m != i;
            let (a0, a1) = seg(i);
            let (b0, b1) = seg(j);
            if tested && first.is_none_or(|f| (i, j) < f) && segments_cross(a0, a1, b0, b1) {
                first = Some((i, j));
            }
        }
    }
    first
}

/// Proper or touching intersection of two closed segments.
fn segments_cross(a0: DVec2, a1: DVec2, b0: DVec2, b1: DVec2) -> bool {
    let d1 = cross(a1 - a0, b0 - a0);
    let d2 = cross(a1 - a0, b1 - a0);
    let d3 = cross(b1 - b0, a0 - b0);
    let d4 = cross(b1 - b0, a1 - b0);
    (d1 * d2 < 0.0 && d3 * d4 < 0.0)
        || (d1 == 0.0 && on_segment(a0, a1, b0))
        || (d2 == 0.0 && on_segment(a0, a1, b1))
        || (d3 == 0.0 && on_segment(b0, b1, a0))
        || (d4 == 0.0 && on_segment(b0, b1, a1))
}

fn on_segment(a: DVec2, b: DVec2, p: DVec2) -> bool {
    p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
}

impl Boundary {
    /// Number of segments.
    pub fn segment_count(&self) -> usize {
        self.points.len()
    }

    /// The circle of arc segment `s`: (centre, radius, start angle, included angle theta),
    /// `None` for a straight segment. theta = 4 atan(bulge); the centre lies on the chord's
    /// perpendicular bisector, left of the chord for a counter-clockwise arc (theta > 0),
    /// so the arc itself bulges to the right.
    pub fn arc(&self, s: usize) -> Option<(DVec2, f64, f64, f64)> {
        self.arcs[s % self.points.len()]
    }

    fn new(points: Vec<DVec2>, bulges: Vec<f64>) -> Self {
        let n = points.len();
        let arcs = (0..n)
            .map(|s| {
                let bulge = bulges[s];
                if bulge == 0.0 {
                    return None;
                }
                let (a, b) = (points[s], points[(s + 1) % n]);
                let theta = 4.0 * det::atan(bulge);
                let chord = b - a;
                let half = 0.5 * chord.length();
                let left = DVec2::new(-chord.y, chord.x).normalize();
                let centre = 0.5 * (a + b) + left * (half / det::tan(0.5 * theta));
                let radius = (half / det::sin(0.5 * theta)).abs();
                Some((centre, radius, det::to_angle(a - centre), theta))
            })
            .collect::<Vec<_>>();
        let discs = (0..n)
            .map(|s| match arcs[s] {
                Some((centre, radius, _, _)) => (centre, radius),
                None => {
                    let (a, b) = (points[s], points[(s + 1) % n]);
                    (a.midpoint(b), 0.5 * a.distance(b))
                }
            })
            .collect();
        Self { points, bulges, arcs, discs, grid: LazyGrid::default() }
    }

    /// The [`SegmentGrid`], once [`LAZY_QUERIES`] queries have gone without it.
    fn grid(&self) -> Option<&SegmentGrid> {
        use std::sync::atomic::Ordering::Relaxed;
        let lazy = &self.grid;
        if let Some(g) = lazy.grid.get() {
            return Some(g);
        }
        if lazy.queries.fetch_add(1, Relaxed) < LAZY_QUERIES {
            return None;
        }
        Some(lazy.grid.get_or_init(|| self.segment_grid()))
    }

    /// (segment, parameter) of [`SAMPLES_PER_SEGMENT`] points per segment, in order: the
    /// fine sampling of the self-intersection check and of the grid's box.
    fn samples(&self) -> impl Iterator<Item = (usize, f64)> {
        let per = SAMPLES_PER_SEGMENT;
        (0..self.points.len()).flat_map(move |s| (0..per).map(move |k| (s, k as f64 / per as f64)))
    }

    /// The first of `segments` at the least distance from `p`, as (distance, global
    /// parameter).
    fn nearest_of(&self, segments: impl Iterator<Item = usize>, p: DVec2) -> (f64, f64) {
        let mut best = (f64::INFINITY, 0.0);
        for s in segments {
            let (d, t) = self.closest_on(s, p);
            if d < best.0 {
                best = (d, s as f64 + t);
            }
        }
        best
    }

    /// The [`SegmentGrid`] of this outline (its box from [`Boundary::samples`]).
    fn segment_grid(&self) -> SegmentGrid {
        let n = self.points.len();
        let (lo, hi) = self
            .samples()
            .map(|(s, t)| self.point(s, t))
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
        let span = (hi - lo).max_element();
        if !(span.is_finite() && span > 0.0) {
            return SegmentGrid::default();
        }
        let (lo, hi) =
            (lo - DVec2::splat(GRID_MARGIN * span), hi + DVec2::splat(GRID_MARGIN * span));
        let size = (hi - lo).max_element() / GRID_CELLS;
        let dims = ((hi - lo) / size).to_array().map(|x| x.ceil().max(1.0) as usize);
        let (mut start, mut items) = (vec![0u32], Vec::new());
        let mut d = vec![0.0; n];
        let half_diagonal = size * std::f64::consts::FRAC_1_SQRT_2;
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let c = lo + DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * size;
                d.iter_mut().enumerate().for_each(|(s, d)| *d = self.closest_on(s, c).0);
                let least = d.iter().copied().fold(f64::INFINITY, fmin);
                let reach = least + 2.0 * half_diagonal + 1e-7 * (1.0 + span + c.length());
                items.extend((0..n as u32).filter(|s| d[*s as usize] <= reach));
                start.push(items.len() as u32);
            }
        }
        SegmentGrid { origin: lo, size, dims, start, items }
    }

    /// The point at parameter `t` in 0..1 of segment `s`, uniform in arc length (on an arc,
    /// uniform in angle).
    pub fn point(&self, s: usize, t: f64) -> DVec2 {
        match self.arc(s) {
            None => {
                let n = self.points.len();
                self.points[s % n].lerp(self.points[(s + 1) % n], t)
            }
            Some((centre, radius, start, theta)) => {
                centre + radius * det::from_angle(start + theta * t)
            }
        }
    }

    /// The point at the global parameter `g` in 0..n (segment `floor(g)`, local `fract(g)`).
    pub fn point_at(&self, g: f64) -> DVec2 {
        let n = self.points.len() as f64;
        let g = g.rem_euclid(n);
        let s = g.floor();
        self.point(s as usize, g - s)
    }

    /// The length of segment `s` (arc length on arcs).
    pub fn segment_length(&self, s: usize) -> f64 {
        let n = self.points.len();
        let chord = self.points[s].distance(self.points[(s + 1) % n]);
        let bulge = self.bulges[s];
        if bulge == 0.0 {
            return chord;
        }
        let theta = 4.0 * det::atan(bulge);
        (0.5 * chord / det::sin(0.5 * theta) * theta).abs()
    }

    /// Signed area (positive when counter-clockwise), arcs included exactly.
    pub fn signed_area(&self) -> f64 {
        let n = self.points.len();
        let mut area = 0.0;
        for s in 0..n {
            let (a, b) = (self.points[s], self.points[(s + 1) % n]);
            area += 0.5 * cross(a, b);
            let bulge = self.bulges[s];
            if bulge != 0.0 {
                // Circular segment between chord and arc: r^2 (theta - sin theta) / 2, signed.
                let theta = 4.0 * det::atan(bulge);
                let r = 0.5 * a.distance(b) / det::sin(0.5 * theta);
                area += 0.5 * r * r * (theta - det::sin(theta));
            }
        }
        area
    }

    /// Samples the boundary with spacing at most `h`: returns points and their global
    /// parameters, every corner included, counter-clockwise.
    pub fn sample(&self, h: f64) -> Vec<(DVec2, f64)> {
        let mut out = Vec::new();
        for s in 0..self.points.len() {
            let k = (self.segment_length(s) / h).ceil().max(1.0) as usize;
            for j in 0..k {
                let t = j as f64 / k as f64;
                out.push((self.point(s, t), s as f64 + t));
            }
        }
        out
    }

    /// No nearer than this to `p` is any point of segment `s`, less rounding: the distance
    /// to its circle for an arc, to the disc around its midpoint for a straight segment.
    #[inline]
    fn lower_bound(&self, s: usize, p: DVec2) -> f64 {
        let (centre, radius) = self.discs[s];
        let d = p.distance(centre) - radius;
        if self.arcs[s].is_some() {
            d.abs()
        } else {
            d
        }
    }

    /// The closest point on the boundary to `p`, as (distance, global parameter): the first
    /// segment at the least distance. Once the outline has its [`SegmentGrid`] (after
    /// [`LAZY_QUERIES`] queries), only the segments of `p`'s cell are measured (every
    /// segment that can be nearest is among them, so the answer is that of measuring every
    /// one); before, or outside the grid, see [`Boundary::closest_by_bounds`]. Called per
    /// node of the plan, part and check.
    pub fn closest(&self, p: DVec2) -> (f64, f64) {
        match self.grid().and_then(|g| Some((g, g.cell(p)?))) {
            Some((g, c)) => self.nearest_of(g.segments(c).iter().map(|s| *s as usize), p),
            None => self.closest_by_bounds(p),
        }
    }

    /// [`Boundary::closest`] for a point outside the grid: every segment bounded, the
    /// segment of the least bound measured first; its distance then spares every segment
    /// whose lower bound exceeds it (with a margin for rounding), so the scan that follows
    /// finds the same segment and point as measuring every one.
    fn closest_by_bounds(&self, p: DVec2) -> (f64, f64) {
        let n = self.points.len();
        let bounds = (0..n).map(|s| (self.lower_bound(s, p), s));
        let Some((_, first)) = bounds.min_by(|a, b| a.0.total_cmp(&b.0)) else {
            return (f64::INFINITY, 0.0);
        };
        let reach = self.closest_on(first, p).0;
        let margin = 1e-9 * (1.0 + p.length() + reach);
        let mut best = (f64::INFINITY, 0.0);
        for s in 0..n {
            if self.lower_bound(s, p) > fmin(reach, best.0) + margin {
                continue;
            }
            let (d, t) = self.closest_on(s, p);
            if d < best.0 {
                best = (d, s as f64 + t);
            }
        }
        best
    }

    /// The closest point of segment `s` to `p` as (distance, local parameter).
    fn closest_on(&self, s: usize, p: DVec2) -> (f64, f64) {
        let n = self.points.len();
        let (a, b) = (self.points[s], self.points[(s + 1) % n]);
        let t = match self.arc(s) {
            None => ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0),
            // The circle's closest point is along the ray from the centre; outside the arc's
            // angular range the nearer end wins.
            Some((centre, _, start, theta)) => {
                let rel = (det::to_angle(p - centre) - start) * theta.signum();
                let u = rel.rem_euclid(std::f64::consts::TAU) / theta.abs();
                if u <= 1.0 {
                    u
                } else if self.point(s, 0.0).distance_squared(p)
                    <= self.point(s, 1.0).distance_squared(p)
                {
                    0.0
                } else {
                    1.0
                }
            }
        };
        (self.point(s, t).distance(p), t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pruned_closest_point_is_the_full_scans() {
        let outline = crate::presets::airport().outline;
        let b = outline.validate().unwrap();
        for k in 0..2000 {
            let f = k as f64;
            let p = DVec2::new(-900.0 + 0.9 * f, 700.0 * (0.013 * f).sin());
            let scan = b.nearest_of(0..b.segment_count(), p);
            assert_eq!(b.closest_by_bounds(p), scan, "point {k} at {p}");
            assert_eq!(b.closest(p), scan, "point {k} at {p}");
        }
    }

    /// Every point of a lattice finer than the grid's cells (and every cell's corners, where
    /// rounding decides the cell) gets the full scan's answer, bit for bit, in the grid and
    /// around it; and the grid does spare measurements.
    #[test]
    fn the_grids_closest_point_is_the_full_scans() {
        let b = crate::presets::airport().outline.validate().unwrap();
        let g = &b.segment_grid();
        b.grid.grid.set(g.clone()).unwrap();
        let scan = |p: DVec2| b.nearest_of(0..b.segment_count(), p);
        let extent = DVec2::new(g.dims[0] as f64, g.dims[1] as f64) * g.size;
        for j in -3..=3 * g.dims[1] as i32 + 3 {
            for i in -3..=3 * g.dims[0] as i32 + 3 {
                let p = g.origin + DVec2::new(i as f64, j as f64) * (g.size / 3.0);
                let p = p + DVec2::new(1e-3, -2e-3) * ((i * 7 + j * 3) % 5) as f64;
                assert_eq!(b.closest(p), scan(p), "point ({i}, {j}) at {p}");
            }
        }
        assert!(b.closest(g.origin + extent * 2.0).0.is_finite());
        let cells = g.dims[0] * g.dims[1];
        assert!(g.items.len() < 4 * cells, "{} segments in {cells} cells", g.items.len());
    }

    /// The grid is built after [`LAZY_QUERIES`] queries, not before, and the answers on
    /// either side of that are the full scan's.
    #[test]
    fn the_grid_comes_after_the_lazy_queries_with_the_same_answers() {
        let b = crate::presets::airport().outline.validate().unwrap();
        for k in 0..=LAZY_QUERIES + 8 {
            assert_eq!(b.grid.grid.get().is_some(), k > LAZY_QUERIES, "after {k} queries");
            let f = k as f64;
            let p = DVec2::new(-750.0 + 0.73 * f, -450.0 + 0.41 * f);
            assert_eq!(b.closest(p), b.nearest_of(0..b.segment_count(), p), "query {k} at {p}");
        }
    }

    #[test]
    fn disc_area_and_points_lie_on_the_circle() {
        let b = Outline::disc(10.0).validate().unwrap();
        assert!((b.signed_area() - std::f64::consts::PI * 100.0).abs() < 1e-9);
        for k in 0..40 {
            let p = b.point_at(k as f64 * 0.1);
            assert!((p.length() - 10.0).abs() < 1e-9, "{p}");
        }
        assert!((b.segment_length(0) - 5.0 * std::f64::consts::PI).abs() < 1e-9);
        let (d, _) = b.closest(DVec2::new(3.0, 4.0));
        assert!((d - 5.0).abs() < 1e-6);
    }

    #[test]
    fn clockwise_is_reversed_and_bad_outlines_are_named() {
        let cw = Outline {
            points: vec![[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [1.0, 0.0]],
            bulges: vec![],
            columns: vec![],
        };
        assert!(cw.validate().unwrap().signed_area() > 0.0);
        let bowtie = Outline {
            points: vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
            bulges: vec![],
            columns: vec![],
        };
        assert!(matches!(bowtie.validate(), Err(OutlineError::SelfIntersection(_, _))));
        let nan = Outline {
            points: vec![[0.0, 0.0], [f64::NAN, 1.0], [1.0, 0.0]],
            bulges: vec![],
            columns: vec![],
        };
        assert_eq!(nan.validate(), Err(OutlineError::NonFinite(1)));
        assert_eq!(
            Outline { points: vec![[0.0, 0.0], [1.0, 0.0]], bulges: vec![], columns: vec![] }
                .validate(),
            Err(OutlineError::TooFewPoints(2))
        );
        let mut r = Outline::rectangle(2.0, 1.0);
        r.bulges = vec![0.0, 0.0];
        assert!(matches!(r.validate(), Err(OutlineError::BulgeCount { .. })));
    }
}
