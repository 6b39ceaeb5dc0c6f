//! Step 3: the fixed link bridges M_FLB. One mirror-symmetric template (an arched tube on
//! the floor level: a semi-elliptic cross-section swept along the bridge axis, with the
//! diagonals of the right half mirroring those of the left), oriented along the outward
//! normal at every gate and locally adjusted so its inner end lies on M_s: each node of the
//! inner cross-section moves along the axis to where a ray from inside the interface meets
//! the side surface, and every cross-section behind it keeps its distance from that one.
//! The cladding offset uses the frame's variable offset, so the structure layer keeps the
//! required minimum distance even where the arch curves sharply.

use glam::{DVec2, DVec3};

use crate::frame::offset::{variable_offset, OffsetReport};
use crate::geom::det;
use crate::scenario::Bridge;
use crate::topology::Surface;

/// The template in local coordinates (a along the axis from the wall, w lateral, z absolute
/// height), `sections` + 1 cross-sections of `arch` + 1 nodes (arch even): the first
/// `rings` + 1 are the fillet, the rest the tube. At placement every node's a is measured
/// from the side surface at its own (w, z) (see [`place`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// Local (a, w, z) per node; node (i, j) is i * (arch + 1) + j.
    pub local: Vec<DVec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Cross-sections along the axis after the first.
    pub sections: usize,
    /// Segments of the arch.
    pub arch: usize,
    /// Cross-sections of the fillet after the first (section `rings` is the tube's first).
    pub rings: usize,
}

impl Template {
    /// The mirror partner of node k (j -> arch - j).
    pub fn mirror(&self, k: usize) -> usize {
        let m = self.arch + 1;
        (k / m) * m + (self.arch - k % m)
    }

    /// How far node k lies along the fillet: 0 on the wall, 1 on the tube and beyond.
    pub fn fillet_fraction(&self, k: usize) -> f64 {
        ((k / (self.arch + 1)) as f64 / self.rings as f64).min(1.0)
    }
}

/// The largest angle, degrees, between neighbouring segments of the template (across its
/// sections and its fillet rings) at plan edge `edge`: proportional to the edge, within
/// [8, 45]. 8 at the default's full level (mean plan edge 3.17 m), so no edge of the bridge
/// kinks more than the 99th percentile the cladding allows (issue 13: 8 degrees); the roof
/// around it is smoother still (its 99th percentile about 4.1). The factor follows that
/// edge (it was 2.38 for 3.36 m): at 2.38 the review level's 12.59 m edge asked for 29.97
/// degrees, just under 30, and the arch took 8 segments instead of 6 (16 % more bars).
fn max_turn_deg(edge: f64) -> f64 {
    (2.53 * edge).clamp(8.0, 45.0)
}

/// The section's point and unit outward normal at parameter s in [0, 1] (foot at w = +a,
/// crown, foot at w = -a). The normal turns by equal steps (its angle is pi s), so the
/// largest turn between neighbouring segments is the mean and the fewest segments reach a
/// given largest dihedral; the segments are shortest where the ellipse curves most (at the
/// crown of a tall arch).
fn section(a: f64, h: f64, s: f64) -> (DVec2, DVec2) {
    let n = det::from_angle(std::f64::consts::PI * s);
    // The ellipse point whose normal is n: (a^2 n_w, h^2 n_z) / |(a n_w, h n_z)|.
    let p = DVec2::new(a * a * n.x, h * h * n.y) / DVec2::new(a * n.x, h * n.y).length();
    (p, n)
}

/// Builds the template for plan edge `edge`: the semi-elliptic arch (half-width a, height
/// h above the floor) swept along the axis, flared into the sides by a quarter-circle
/// fillet of radius r (at fillet angle theta the section is offset outwards by
/// r (1 - sin theta) and lies r (1 - cos theta) from the wall), so the tube meets the wall
/// tangentially instead of square.
pub fn template(b: &Bridge, edge: f64) -> Template {
    use std::f64::consts::FRAC_PI_2;
    let turn = max_turn_deg(edge).to_radians();
    let (a, h, r) = (0.5 * b.width, b.height, b.fillet_radius());
    let arch = ((std::f64::consts::PI / turn).ceil() as usize).max(2).div_ceil(2) * 2;
    let rings = ((FRAC_PI_2 / turn).ceil() as usize).max(1);
    // The tube's sections twice the mean segment apart: the tube is straight along its
    // axis, so closer sections would add faces without smoothing anything.
    let half_perimeter = std::f64::consts::PI * (0.5 * (a * a + h * h)).sqrt();
    let spacing = 2.0 * half_perimeter / arch as f64;
    let tube = (((b.length - r) / spacing).round() as usize).max(1);
    let sections = rings + tube;
    let mut local = Vec::with_capacity((sections + 1) * (arch + 1));
    for i in 0..=sections {
        let (offset, along) = if i <= rings {
            let theta = FRAC_PI_2 * i as f64 / rings as f64;
            (r * (1.0 - det::sin(theta)), r * (1.0 - det::cos(theta)))
        } else {
            (0.0, r + (b.length - r) * (i - rings) as f64 / tube as f64)
        };
        for j in 0..=arch {
            let (p, n) = section(a, h, j as f64 / arch as f64);
            let q = p + n * offset;
            local.push(DVec3::new(along, q.x, b.floor + q.y));
        }
    }
    let triangles = grid_triangles(sections, arch, &local);
    Template { local, triangles, sections, arch, rings }
}

/// The template's triangles: each quad split along the diagonal that mirrors the other
/// half's, faces pointing out of the tube (checked at the crown).
fn grid_triangles(sections: usize, arch: usize, local: &[DVec3]) -> Vec<[u32; 3]> {
    let m = (arch + 1) as u32;
    let id = |i: usize, j: usize| i as u32 * m + j as u32;
    let mut triangles = Vec::new();
    for i in 0..sections {
        for j in 0..arch {
            let (p, q, r, s) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            if j < arch / 2 {
                triangles.extend([[p, q, r], [p, r, s]]);
            } else {
                triangles.extend([[p, q, s], [q, r, s]]);
            }
        }
    }
    let crown = triangles[(sections - 1) * 2 * arch + arch];
    let [p, q, r] = crown.map(|i| local[i as usize]);
    if (q - p).cross(r - p).z < 0.0 {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    triangles
}

/// A placed bridge.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacedBridge {
    /// Its cladding surface.
    pub surface: Surface,
    /// Its structure layer at the variable offset.
    pub structure: Vec<DVec3>,
    /// The offset check.
    pub offset: OffsetReport,
    /// Largest distance between a node's mirror image (about the bridge's vertical axis
    /// plane) and its mirror partner, m.
    pub mirror_error: f64,
    /// Largest distance from an inner-section node to M_s, m.
    pub gap: f64,
    /// Gate position and axis.
    pub gate: DVec2,
    /// Outward axis.
    pub axis: DVec2,
}

/// Per template node, its axial distance from the gate to the side triangles `side`
/// behind its (w, z) (0 where none is hit), for a bridge at `gate` along unit `axis`.
fn wall_hits(t: &Template, gate: DVec2, axis: DVec2, side: &[[DVec3; 3]]) -> Vec<f64> {
    let lateral = axis.perp();
    // Each side triangle's range in lateral offset and height: a ray at (w, z) can only
    // meet those spanning both (with a margin far above the hit test's tolerance).
    const MARGIN: f64 = 1e-6;
    let ranges: Vec<[f64; 4]> = side
        .iter()
        .map(|tri| {
            let w = tri.map(|p| (p.truncate() - gate).dot(lateral));
            let z = tri.map(|p| p.z);
            let (lo, hi) =
                (|v: [f64; 3]| v[0].min(v[1]).min(v[2]), |v: [f64; 3]| v[0].max(v[1]).max(v[2]));
            [lo(w) - MARGIN, hi(w) + MARGIN, lo(z) - MARGIN, hi(z) + MARGIN]
        })
        .collect();
    let columns = Columns::new(&ranges);
    // Where the side lies behind each node's (w, z): a ray along the axis from 2 m inside
    // the interface; the fillet's wall ring is then on M_s and the fillet tangent to it.
    t.local
        .iter()
        .map(|l| {
            let o = (gate + lateral * l.y - axis * 2.0).extend(l.z);
            let dir = axis.extend(0.0);
            let spans = |r: &[f64; 4]| r[0] <= l.y && l.y <= r[1] && r[2] <= l.z && l.z <= r[3];
            // The nearest hit of all spanning triangles (a minimum: any order gives it).
            let hit = columns
                .at(l.y)
                .iter()
                .filter(|&&k| spans(&ranges[k as usize]))
                .filter_map(|&k| ray_triangle(o, dir, side[k as usize]))
                .fold(f64::INFINITY, f64::min);
            if hit.is_finite() {
                hit - 2.0
            } else {
                0.0
            }
        })
        .collect()
}

/// The side triangles by lateral offset: columns as wide as the widest triangle's range,
/// each listing every triangle whose range meets it, so the triangles spanning an offset
/// are among its column's (a node's ray is tested against a column of the side, not the
/// whole side near the gate: 600 nodes against about 4,000 triangles at each of 46 gates).
struct Columns {
    lo: f64,
    width: f64,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Columns {
    fn new(ranges: &[[f64; 4]]) -> Self {
        let lo = ranges.iter().map(|r| r[0]).fold(f64::INFINITY, f64::min);
        let hi = ranges.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
        let width = ranges.iter().map(|r| r[1] - r[0]).fold(1e-3, f64::max);
        let count = if hi >= lo { ((hi - lo) / width) as usize + 1 } else { 0 };
        let mut c = Columns { lo, width, start: vec![0; count + 1], items: Vec::new() };
        for r in ranges {
            for k in c.span(r) {
                c.start[k + 1] += 1;
            }
        }
        for k in 0..count {
            c.start[k + 1] += c.start[k];
        }
        c.items = vec![0; c.start[count] as usize];
        let mut at = c.start.clone();
        for (t, r) in ranges.iter().enumerate() {
            for k in c.span(r) {
                c.items[at[k] as usize] = t as u32;
                at[k] += 1;
            }
        }
        c
    }

    /// The column of offset `w` (clamped to the columns).
    fn column(&self, w: f64) -> usize {
        let k = ((w - self.lo) / self.width).max(0.0) as usize;
        k.min(self.start.len().saturating_sub(2))
    }

    /// The columns a range meets.
    fn span(&self, r: &[f64; 4]) -> std::ops::RangeInclusive<usize> {
        self.column(r[0])..=self.column(r[1])
    }

    /// The triangles listed in the column of `w` (every one whose range holds `w`, when `w`
    /// lies within the columns; none can hold it otherwise).
    fn at(&self, w: f64) -> &[u32] {
        if self.start.len() < 2
            || !(self.lo..=self.lo + self.width * (self.start.len() - 1) as f64).contains(&w)
        {
            return &[];
        }
        let k = self.column(w);
        &self.items[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

/// Places the template at `gate` with outward plan axis `axis`, its inner end on the side
/// triangles `side` (a soup near the gate).
pub fn place(
    t: &Template,
    b: &Bridge,
    gate: DVec2,
    axis: DVec2,
    side: &[[DVec3; 3]],
) -> Result<PlacedBridge, crate::frame::FrameError> {
    let axis = axis.normalize();
    let lateral = axis.perp();
    let m = t.arch + 1;
    let wall = wall_hits(t, gate, axis, side);
    // Keep the bridge mirror-symmetric: a node and its mirror partner use the mean of their
    // two hits (the side's triangulation need not be symmetric about the gate); the gap
    // this leaves to M_s is measured below.
    let x: Vec<DVec3> = t
        .local
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let a = 0.5 * (wall[k] + wall[t.mirror(k)]) + l.x;
            (gate + axis * a + lateral * l.y).extend(l.z)
        })
        .collect();
    let surface = Surface::new(x.clone(), &t.triangles)
        .map_err(|e| crate::frame::FrameError::Mesh(e.to_string()))?;
    // Mirror about the vertical plane through the gate along the axis.
    let mirror = |p: DVec3| {
        let q = p.truncate() - gate;
        (gate + axis * q.dot(axis) - lateral * q.dot(lateral)).extend(p.z)
    };
    let mirror_error =
        (0..x.len()).map(|k| mirror(x[k]).distance(x[t.mirror(k)])).fold(0.0, f64::max);
    let reference = crate::smooth::ReferenceSurface::from_triangles(side.to_vec());
    let gap = (0..m).map(|j| reference.distance(x[j])).fold(0.0, f64::max);
    let (structure, offset) = variable_offset(
        &surface.mesh,
        &surface.positions,
        &vec![b.cladding_offset; x.len()],
        -1.0,
    )?;
    Ok(PlacedBridge { surface, structure, offset, mirror_error, gap, gate, axis })
}

/// Ray o + t d against a triangle: the parameter t of the hit, if any (Moller-Trumbore).
pub fn ray_triangle(o: DVec3, d: DVec3, [a, b, c]: [DVec3; 3]) -> Option<f64> {
    let (e1, e2) = (b - a, c - a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-14 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    let u = inv * s.dot(h);
    if !(-1e-12..=1.0 + 1e-12).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = inv * d.dot(q);
    if v < -1e-12 || u + v > 1.0 + 1e-12 {
        return None;
    }
    let t = inv * e2.dot(q);
    (t > 0.0).then_some(t)
}

/// All placed bridges as one surface (for drawing and export).
pub fn union(bridges: &[PlacedBridge]) -> Result<Surface, crate::mesh::MeshError> {
    let mut positions = Vec::new();
    let mut tris = Vec::new();
    for b in bridges {
        let base = positions.len() as u32;
        positions.extend_from_slice(&b.surface.positions);
        tris.extend(b.surface.mesh.triangles().iter().map(|t| t.map(|i| i + base)));
    }
    Surface::new(positions, &tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The default's bridge at the default's full-level edge: no two neighbouring template
    /// faces meet at more than the largest turn (the cladding's 99th percentile may not
    /// pass 8 degrees, and the bridges are a sixth of its edges).
    #[test]
    fn template_turns_no_more_than_its_largest_turn() {
        let b = crate::presets::airport().bridge;
        let edge = 3.167; // the default's mean plan edge at its full level
        let t = template(&b, edge);
        assert_eq!((t.arch, t.rings), (24, 12));
        let s = Surface::new(t.local.clone(), &t.triangles).unwrap();
        let largest = crate::envelope::dihedral_deg(&s)
            .into_iter()
            .filter(|a| !a.is_nan())
            .fold(0.0, f64::max);
        println!("template: largest dihedral {largest:.3} degrees");
        assert!(largest <= max_turn_deg(edge), "largest dihedral {largest}");
    }
}
