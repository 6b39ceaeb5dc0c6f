//! The Voronoi alternative of the paper's "2D Topology": cells centred on the column
//! positions, with rings of seeds around each column (as in the British Museum Great Court
//! roof, Williams 2001), a hexagonal lattice of seeds elsewhere, triangulated by the
//! constrained Delaunay triangulation of the seeds (the Voronoi diagram's dual) inside the
//! outline. PTQ levels can follow, as for the PTQ topology.
//!
//! Around a column at c, ring j (j = 1, 2, ...) has 6j seeds at radius j h, so the pattern
//! starts hexagonal at the column and becomes polar; rings stop where the column's region
//! (half the distance to the next column, or the outline) ends.

use glam::DVec2;

use super::outline::Outline;
use super::ptq::{
    check_settings, coarse_mesh, subdivide_levels, Plan, PlanSettings, TopologyError,
};
use super::region::Region;

/// The spacing of the rings around an opening, in coarse edges: the height of an
/// equilateral triangle, so the rings' triangles are near equilateral.
pub const RING_SPACING: f64 = 0.866;

/// Rings of seeds around circular openings (the funnels' roof circles), filling each
/// hole's cell out to its reach (half the way to the nearest other hole's centre, h / 2
/// short of the outline): as many rings as fit at about [`RING_SPACING`] h (at least one
/// where the cell is 0.6 h deep), evenly spaced, each with about 2 pi rho / h seeds and
/// every other one turned half a step; the lattice beyond.
#[derive(Clone, Debug, PartialEq)]
pub struct FunnelRings {
    /// Every ring seed (clear of the outline and of every opening by 0.6 h).
    pub points: Vec<DVec2>,
    /// Per hole: its centre and the radius a lattice seed must stay beyond.
    pub outer: Vec<(DVec2, f64)>,
}

impl FunnelRings {
    /// The rings of `holes` inside `region` at coarse edge `h`.
    pub(crate) fn new(region: &Region, holes: &[(DVec2, f64)], h: f64) -> FunnelRings {
        let clear = |p: DVec2| {
            region.clear(p, 0.6 * h) && holes.iter().all(|(c, r)| p.distance(*c) > r + 0.6 * h)
        };
        let (mut points, mut outer) = (Vec::new(), Vec::new());
        for (i, &(c, r)) in holes.iter().enumerate() {
            let to_other = holes
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, (d, _))| 0.5 * c.distance(*d))
                .fold(f64::INFINITY, f64::min);
            let reach = to_other.min(region.distance_to_edge(c) - 0.5 * h);
            // Rings fill the hole's cell out to its reach: as many as fit at about
            // RING_SPACING h (at least one where the cell is 0.6 h deep), evenly spaced.
            let depth = reach - r;
            let rings = if depth < 0.6 * h {
                0
            } else {
                ((depth / (RING_SPACING * h) - 0.5).round() as usize).max(1)
            };
            let spacing = depth / (rings as f64 + 0.5);
            let mut last = r;
            for j in 1..=rings {
                let rho = r + j as f64 * spacing;
                let n = ((std::f64::consts::TAU * rho / h).round() as usize).max(6);
                let phase = if j % 2 == 1 { 0.5 } else { 0.0 };
                for k in 0..n {
                    let a = std::f64::consts::TAU * (k as f64 + phase) / n as f64;
                    let p = c + rho * crate::geom::det::from_angle(a);
                    if clear(p) {
                        points.push(p);
                    }
                }
                last = rho;
            }
            outer.push((c, last + 0.6 * h));
        }
        FunnelRings { points, outer }
    }

    /// Whether a lattice seed at `p` keeps clear of every hole's rings.
    pub fn clear(&self, p: DVec2) -> bool {
        self.outer.iter().all(|(c, r)| p.distance(*c) > *r)
    }
}

/// Builds the Voronoi-based plan topology around `columns` (plan positions, m).
pub fn voronoi(
    outline: &Outline,
    columns: &[[f64; 2]],
    settings: &PlanSettings,
) -> Result<Plan, TopologyError> {
    check_settings(settings)?;
    let boundary = outline.validate()?;
    let h = settings.coarse_edge;
    let cols: Vec<DVec2> = columns.iter().map(|&c| DVec2::from(c)).collect();
    let region = Region::new(&boundary);
    let inside = |p: DVec2| region.inside(p);
    for (i, &c) in cols.iter().enumerate() {
        if !c.is_finite() || !inside(c) || boundary.closest(c).0 < h {
            return Err(TopologyError::ColumnOutside(i, c.x, c.y));
        }
    }
    // Each column's region: half the distance to the nearest other column, and inside the outline.
    let reach: Vec<f64> = cols
        .iter()
        .enumerate()
        .map(|(i, &c)| {
            let to_col = cols
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &d)| 0.5 * c.distance(d))
                .fold(f64::INFINITY, f64::min);
            to_col.min(boundary.closest(c).0 - 0.5 * h)
        })
        .collect();
    let mut seeds = Vec::new();
    for (&c, &r) in cols.iter().zip(&reach) {
        seeds.push(c);
        let rings = (r / h).floor() as usize;
        for j in 1..=rings {
            let n = 6 * j;
            let phase = if j % 2 == 0 { 0.5 } else { 0.0 };
            for k in 0..n {
                let a = std::f64::consts::TAU * (k as f64 + phase) / n as f64;
                let p = c + j as f64 * h * crate::geom::det::from_angle(a);
                if region.clear(p, 0.5 * h) {
                    seeds.push(p);
                }
            }
        }
    }
    // Hexagonal lattice elsewhere, clear of every column region.
    seeds.extend(region.hex_lattice(h, 0.5 * h, |p| {
        cols.iter().zip(&reach).all(|(&c, &r)| p.distance(c) > r + 0.5 * h)
    }));
    let (coarse, params) = coarse_mesh(&boundary, h, &seeds, None)?;
    subdivide_levels(coarse, params, boundary, settings.levels)
}
