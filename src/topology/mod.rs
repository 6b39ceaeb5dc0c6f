//! Plan topology M_2D (paper, "2D Topology"): meshes in the plane z = 0 that later stages
//! lift, relax and smooth.

mod even;
pub mod mirror;
pub mod outline;
pub mod ptq;
pub(crate) mod region;
pub mod spread;
pub mod voronoi;

use glam::DVec3;

use crate::mesh::{Mesh, MeshError};

/// A mesh together with its vertex positions (metres), the value passed between stages.
#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    /// Connectivity.
    pub mesh: Mesh,
    /// One position per vertex, indexed by `VertexId`.
    pub positions: Vec<DVec3>,
}

impl Surface {
    /// Builds a surface from positions and counter-clockwise triangles.
    pub fn new(positions: Vec<DVec3>, triangles: &[[u32; 3]]) -> Result<Self, MeshError> {
        let mesh = Mesh::from_triangles(positions.len(), triangles)?;
        Ok(Self { mesh, positions })
    }
}

/// Parses an outline (JSON) and builds its plan mesh by PTQ, or by Voronoi seeds around its
/// columns; the entry point shared by the CLI, the worker and the benchmark.
pub fn plan_from_json(
    outline_json: &str,
    levels: u32,
    coarse_edge: f64,
    voronoi: bool,
) -> Result<Surface, String> {
    let outline: outline::Outline =
        serde_json::from_str(outline_json).map_err(|e| format!("outline: {e}"))?;
    let settings = ptq::PlanSettings { coarse_edge, levels, ..Default::default() };
    let plan = if voronoi {
        voronoi::voronoi(&outline, &outline.columns, &settings)
    } else {
        ptq::ptq(&outline, &settings)
    }
    .map_err(|e| e.to_string())?;
    Ok(plan.levels.into_iter().next_back().expect("a plan has at least one level"))
}

/// A regular hexagonal patch of equilateral triangles with side `edge`, `rings` rings of
/// triangles around the centre vertex: 3r(r+1)+1 vertices, 6r^2 faces, 3r(3r+1) edges.
///
/// Every interior vertex has valence 6 and every angle is 60 degrees, which makes it the
/// reference patch for the metrics and the double layer.
///
/// ```
/// let s = spaceframe::topology::hex_patch(2, 1.0).unwrap();
/// assert_eq!(s.mesh.vertex_count(), 19);
/// assert_eq!(s.mesh.face_count(), 24);
/// assert_eq!(s.mesh.edge_count(), 42);
/// ```
pub fn hex_patch(rings: u32, edge: f64) -> Result<Surface, MeshError> {
    let r = rings as i32;
    // Axial coordinates (q, s) with |q|, |s|, |q + s| <= r.
    let mut index = std::collections::HashMap::new();
    let mut positions = Vec::new();
    let (ax, ay) =
        (glam::DVec2::new(edge, 0.0), glam::DVec2::new(0.5 * edge, 0.5 * 3f64.sqrt() * edge));
    for s in -r..=r {
        for q in -r..=r {
            if (q + s).abs() <= r {
                let p = ax * q as f64 + ay * s as f64;
                index.insert((q, s), positions.len() as u32);
                positions.push(DVec3::new(p.x, p.y, 0.0));
            }
        }
    }
    let mut tris = Vec::new();
    for s in -r..=r {
        for q in -r..=r {
            let (Some(&a), Some(&b)) = (index.get(&(q, s)), index.get(&(q + 1, s))) else {
                continue;
            };
            if let Some(&c) = index.get(&(q, s + 1)) {
                tris.push([a, b, c]);
            }
            if let Some(&d) = index.get(&(q + 1, s - 1)) {
                tris.push([a, d, b]);
            }
        }
    }
    Surface::new(positions, &tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_patch_counts_follow_closed_forms() {
        for r in 1..6u32 {
            let s = hex_patch(r, 2.0).unwrap();
            s.mesh.validate().unwrap();
            let r = r as usize;
            assert_eq!(s.mesh.vertex_count(), 3 * r * (r + 1) + 1);
            assert_eq!(s.mesh.face_count(), 6 * r * r);
            assert_eq!(s.mesh.edge_count(), 3 * r * (3 * r + 1));
            assert_eq!(s.mesh.euler_characteristic(), 1);
            let interior = s.mesh.vertices().filter(|&v| !s.mesh.is_boundary_vertex(v));
            assert!(interior.clone().all(|v| s.mesh.valence(v) == 6));
            assert_eq!(interior.count(), 3 * (r - 1) * r + 1);
        }
    }
}
