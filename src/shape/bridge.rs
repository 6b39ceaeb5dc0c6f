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

/// The template in local coordinates (a along the axis, w lateral, z absolute height),
/// `sections` + 1 cross-sections of `arch` + 1 nodes (arch even).
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// Local (a, w, z) per node; node (i, j) is i * (arch + 1) + j.
    pub local: Vec<DVec3>,
    /// Triangles.
    pub triangles: Vec<[u32; 3]>,
    /// Cross-sections along the axis.
    pub sections: usize,
    /// Segments of the arch.
    pub arch: usize,
}

impl Template {
    /// The mirror partner of node k (j -> arch - j).
    pub fn mirror(&self, k: usize) -> usize {
        let m = self.arch + 1;
        (k / m) * m + (self.arch - k % m)
    }
}

/// Builds the template with segments about `edge` long.
pub fn template(b: &Bridge, edge: f64) -> Template {
    let half_perimeter =
        std::f64::consts::PI * (0.5 * (0.25 * b.width * b.width + b.height * b.height)).sqrt();
    let arch = ((half_perimeter / edge).round() as usize).max(2).div_ceil(2) * 2;
    let sections = ((b.length / edge).round() as usize).max(1);
    let mut local = Vec::new();
    for i in 0..=sections {
        let a = b.length * i as f64 / sections as f64;
        for j in 0..=arch {
            let phi = std::f64::consts::PI * j as f64 / arch as f64;
            local.push(DVec3::new(
                a,
                0.5 * b.width * det::cos(phi),
                b.floor + b.height * det::sin(phi),
            ));
        }
    }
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
    // Faces point out of the tube (the cladding's outside): check at the crown, flip if not.
    let crown = triangles[arch / 2];
    let [p, q, r] = crown.map(|i| local[i as usize]);
    let n = (q - p).cross(r - p);
    if n.z < 0.0 {
        for t in &mut triangles {
            t.swap(1, 2);
        }
    }
    Template { local, triangles, sections, arch }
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
    // Where each inner-section node meets the side: a ray from 2 m inside the interface.
    let mut start = vec![0.0; m];
    for (j, s) in start.iter_mut().enumerate() {
        let l = t.local[j];
        let o = (gate + lateral * l.y - axis * 2.0).extend(l.z);
        let dir = axis.extend(0.0);
        let hit =
            side.iter().filter_map(|tri| ray_triangle(o, dir, *tri)).fold(f64::INFINITY, f64::min);
        *s = if hit.is_finite() { hit - 2.0 } else { 0.0 };
    }
    // Keep the bridge mirror-symmetric: a node and its mirror partner move by the mean of
    // their two hits (the side's triangulation need not be symmetric about the gate); the
    // gap this leaves to M_s is measured below.
    let sym: Vec<f64> = (0..m).map(|j| 0.5 * (start[j] + start[t.arch - j])).collect();
    let start = sym;
    let x: Vec<DVec3> = t
        .local
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let a = start[k % m] + l.x;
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
