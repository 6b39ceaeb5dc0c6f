//! Step 9, blending the standardised parts with the form-found roof (paper: "the perimeter
//! geometry had to be locked in the form finding, and the shape function z_p(d) was tuned
//! to achieve a smooth blending between the standardised and the form-found geometry").
//!
//! z_p makes the roof leave the sides tangentially before form finding, but form finding
//! then changes the roof's slope at the locked interface, differently at every point of
//! the outline: steeper at concave corners and pier tips, flatter along some facades. No
//! single side pressure fixes both (measured on the default: +1500 N/m^2 leaves a mean
//! kink excess of 1.5 degrees, 0 gives 7.6, +3000 gives 0.4 but a largest kink of 33 and
//! rougher roof rows). So the blend is made where the kink arises, after form finding, in
//! a band of plan width b inside the interface:
//!
//! z'(v) = z_DR(v) + (1 - w(d / b)) (z_t(v) - z_DR(v)),  w(x) = 3x^2 - 2x^3,
//!
//! d being the plan distance to the outline and z_t = z_0 + s d + c d^2 / b the sides'
//! tangent plane continued inwards (z_0 and s the height and the downhill slope of the
//! sides at the interface, `Sides::top_slope`, interpolated along the interface segment
//! closest to v), rolled off by c = min(-k s / 2, sigma - s) <= 0: k = 0 where the sides
//! have the swept profile, up to 1 where they are much steeper (the end caps' spheres), and
//! sigma the form-found roof's mean rise per metre across the band at that column, so the
//! line ends the band no higher than the roof instead of overshooting it and leaving a lip
//! with a puddle behind (9 ponding minima at full level before this bound, 0 with it).
//! As w(0) = w'(0) = w'(1) = 0 and w(1) = 1, z' meets the sides
//! with their own slope (C1 at the seam) and the form-found roof with its own (C1 at d = b).
//! Only heights change; plan positions and connectivity stay, so later steps line up.

pub mod weld;

use glam::{DVec2, DVec3};
use rstar::primitives::GeomWithData;
use rstar::RTree;
use serde::{Deserialize, Serialize};

use crate::mesh::VertexId;
use crate::shape::sides::Sides;
use crate::topology::outline::Boundary;

/// What the blend did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BandBlend {
    /// The band width b, m.
    pub width_m: f64,
    /// Roof nodes inside the band (moved).
    pub nodes: usize,
    /// Largest height change, m.
    pub max_change_m: f64,
    /// Range of the sides' slope at the interface (dz per m outwards, downhill), min.
    pub side_slope_min: f64,
    /// The same, max.
    pub side_slope_max: f64,
}

/// The interface segment closest to `q` (one of the two at its nearest column, the
/// columns a closed loop): its columns and the parameter of the closest point on it.
fn closest_segment(
    tree: &RTree<GeomWithData<[f64; 2], usize>>,
    columns: &[DVec2],
    q: DVec2,
) -> (usize, usize, f64) {
    let n = columns.len();
    let j = tree.nearest_neighbor(&q.to_array()).map_or(0, |c| c.data);
    let on = |a: usize, b: usize| {
        let (p, e) = (columns[a], columns[b] - columns[a]);
        let u = ((q - p).dot(e) / e.length_squared().max(1e-18)).clamp(0.0, 1.0);
        (a, b, u, (p + u * e).distance_squared(q))
    };
    let (a, b) = (on((j + n - 1) % n, j), on(j, (j + 1) % n));
    let best = if b.3 < a.3 { b } else { a };
    (best.0, best.1, best.2)
}

/// Per interface column, the form-found roof's mean rise per metre from the column to the
/// inner quarter of the band (the roof nodes there, `dist` their distance to the outline,
/// by their closest interface segment; none where no node lies there).
fn roof_rise(
    x: &[DVec3],
    dist: &[f64],
    interface: &[VertexId],
    tree: &RTree<GeomWithData<[f64; 2], usize>>,
    columns: &[DVec2],
    width: f64,
) -> Vec<Option<f64>> {
    let mut sum = vec![(0.0, 0.0); columns.len()];
    for (p, &d) in x.iter().zip(dist) {
        if d < 0.75 * width || d >= width {
            continue;
        }
        let (j0, j1, u) = closest_segment(tree, columns, p.truncate());
        for (j, w) in [(j0, 1.0 - u), (j1, u)] {
            sum[j].0 += w * (p.z - x[interface[j].index()].z) / d;
            sum[j].1 += w;
        }
    }
    // Averaged along the interface over half the band's width each way, so a column's
    // estimate does not hang on the one or two roof nodes nearest to it.
    let n = columns.len();
    (0..n)
        .map(|j| {
            let (mut s, mut w) = sum[j];
            for dir in [1, n - 1] {
                let mut k = (j + dir) % n;
                while k != j && columns[k].distance(columns[j]) < 0.5 * width {
                    (s, w) = (s + sum[k].0, w + sum[k].1);
                    k = (k + dir) % n;
                }
            }
            (w > 1e-9).then(|| s / w)
        })
        .collect()
}

/// Blends the roof nodes (the first `roof_vertices` of `x`) within `width` of the outline
/// into the tangent plane of the sides, in place; `interface` are the roof's interface
/// nodes in the order of the sides' columns.
pub fn blend_roof_into_sides(
    x: &mut [DVec3],
    roof_vertices: usize,
    interface: &[VertexId],
    sides: &Sides,
    boundary: &Boundary,
    width: f64,
) -> BandBlend {
    let slopes = &sides.top_slope;
    let swept = sides.profile.top_slope(sides.rows_z[0]);
    let (lo, hi) =
        slopes.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(*s), b.max(*s)));
    let mut out =
        BandBlend { width_m: width, side_slope_min: lo, side_slope_max: hi, ..Default::default() };
    if width <= 0.0 || interface.is_empty() {
        return out;
    }
    let tree = RTree::bulk_load(
        interface
            .iter()
            .enumerate()
            .map(|(j, v)| GeomWithData::new(x[v.index()].truncate().to_array(), j))
            .collect(),
    );
    let columns: Vec<DVec2> = interface.iter().map(|v| x[v.index()].truncate()).collect();
    let mut on_interface = vec![false; x.len()];
    for v in interface {
        on_interface[v.index()] = true;
    }
    // Each roof node's plan distance to the outline, found once for both passes.
    let dist: Vec<f64> =
        x.iter().take(roof_vertices).map(|p| boundary.closest(p.truncate()).0).collect();
    let rise = roof_rise(x, &dist, interface, &tree, &columns, width);
    for (i, p) in x.iter_mut().enumerate().take(roof_vertices) {
        if on_interface[i] {
            continue;
        }
        let q = p.truncate();
        let d = dist[i];
        if d >= width {
            continue;
        }
        // The sides' tangent line at the closest point of the interface polyline, its
        // height and slope interpolated linearly between that segment's two columns, so
        // z_t varies continuously along the outline (weighting the two nearest columns
        // instead jumps where the pair changes: millimetre steps that leave puddles). It
        // rolls off over the band (slope s + 2 c d / b, c <= 0) so it does not overshoot
        // the form-found roof and leave a lip with a puddle behind it: c = -k s / 2 where a
        // side is steeper than the swept profile (the end caps' spheres, k growing with the
        // excess), and at most the roof's own mean rise minus s, so the line ends the band
        // no higher than the roof (`roof_rise`); elsewhere it is the plain tangent.
        let zt = |j: usize, d: f64| {
            let (z0, s) = (sides.surface.positions[j].z, slopes[j]);
            let k = (2.0 * (s - swept) / s).clamp(0.0, 1.0);
            let c = rise[j].map_or(-0.5 * k * s, |sigma| (-0.5 * k * s).min(sigma - s));
            z0 + s * d + c * d * d / width
        };
        let (j0, j1, u) = closest_segment(&tree, &columns, q);
        let zt = (1.0 - u) * zt(j0, d) + u * zt(j1, d);
        let t = d / width;
        let w = t * t * (3.0 - 2.0 * t);
        let z = p.z + (1.0 - w) * (zt - p.z);
        out.max_change_m = out.max_change_m.max((z - p.z).abs());
        out.nodes += 1;
        p.z = z;
    }
    out
}
