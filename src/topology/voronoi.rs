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
