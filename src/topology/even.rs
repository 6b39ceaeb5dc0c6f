//! The coarse plan smoothed before quadrisection: ODT (Chen and Xu 2004, see
//! [`crate::smooth`]) of its inner vertices in the plane. PTQ copies every coarse
//! triangle's shape into its 4^k children, so the coarse mesh's angles are the fine
//! mesh's: the lattice seeds and the refinement's Steiner points, left where spade put
//! them, give triangles 15 degrees from equilateral on average on the airport; smoothed,
//! 11; spread and retriangulated first ([`super::spread`], PTQ), then flipped and smoothed,
//! 8.6. Vertices on the outline and on the rims stay (the sides' columns and the funnels'
//! hoops are welded to their fine descendants); vertices on a mirror axis slide along it.
//! Each finer level is then evened out too, once quadrisected ([`even_level`]).

use glam::DVec3;

use super::mirror::Mirror;
use super::ptq::TopologyError;
use crate::mesh::Mesh;
use crate::smooth::{Constraints, Kind, SmoothSettings};

/// The most ODT sweeps a coarse plan gets (about 300 bring the airport's to rest).
pub const PLAN_SWEEPS: usize = 500;

/// The sweeps stop once no vertex moves more than this fraction of the coarse edge.
pub const PLAN_TOLERANCE: f64 = 1e-5;

/// ODT of `positions` (z = 0) on `mesh`, a coarse plan of edge `h`, with the `pinned`
/// vertices fixed and those on `mirror`'s axis sliding along it: Jacobi sweeps at the
/// default relaxation until the largest move is below [`PLAN_TOLERANCE`] h, at most
/// [`PLAN_SWEEPS`].
pub(crate) fn even_out(
    mesh: &Mesh,
    positions: &mut [DVec3],
    pinned: impl Fn(usize) -> bool,
    mirror: Option<&Mirror>,
    h: f64,
) -> Result<(), TopologyError> {
    let mut c = Constraints::free(positions.len());
    for (v, k) in c.kind.iter_mut().enumerate() {
        *k = if pinned(v) { Kind::Fixed } else { Kind::Plane };
    }
    if let Some(m) = mirror {
        c.slide_on_axis(mesh, positions, m);
    }
    let settings = SmoothSettings {
        max_iterations: PLAN_SWEEPS,
        tolerance: PLAN_TOLERANCE * h,
        ..SmoothSettings::default()
    };
    let (moved, _) = crate::smooth::smooth(mesh, positions, c, &settings)
        .map_err(|e| TopologyError::Triangulation(format!("smoothing the plan: {e}")))?;
    positions.copy_from_slice(&moved);
    Ok(())
}

/// Jacobi sweeps of the umbrella operator each PTQ level gets ([`even_level`]), the
/// level below already swept. On the airport's full level (three levels) the cladding's
/// roof deviates from 60 degrees by 6.30 on average (area-weighted) with none, 4.76 with
/// 20, 4.73 with 32 and 40, 4.72 with 80 (the plan itself 7.57 -> 4.94); form finding
/// converges in as many iterations (79 to 87 against 84).
pub const LEVEL_SWEEPS: usize = 32;

/// A PTQ level evened out in the plane: [`LEVEL_SWEEPS`] Jacobi sweeps of the umbrella
/// operator (every free vertex to the mean of its neighbours; the `pinned` ones, on the
/// outline and the rims, stay). PTQ copies each coarse triangle's shape into its children,
/// so a coarse triangle 8 degrees from equilateral makes 4^k of them, and the grid kinks
/// where two coarse triangles meet; the umbrella's fixed point is the level's harmonic map
/// (Tutte 1963), in which a region of valence-6 vertices is locally an affine image of the
/// equilateral lattice, so the shapes blend across the coarse edges. Jacobi (all moves from
/// the same positions) keeps a mirror-symmetric level symmetric up to rounding; the level
/// below was swept, so its midpoints start near the fixed point and few sweeps remain.
pub(crate) fn even_level(mesh: &Mesh, positions: &mut [DVec3], pinned: impl Fn(usize) -> bool) {
    let n = positions.len();
    let adj = crate::mesh::adjacency::Adjacency::new(
        n,
        mesh.edges().map(|e| mesh.edge_vertices(e).map(|v| v.index() as u32)),
    );
    let free: Vec<u32> = (0..n)
        .filter(|&v| !pinned(v) && !mesh.is_boundary_vertex(crate::mesh::VertexId::new(v)))
        .map(|v| v as u32)
        .collect();
    let mut next = positions.to_vec();
    for _ in 0..LEVEL_SWEEPS {
        sweep(&adj, &free, positions, &mut next);
        positions.copy_from_slice(&next);
    }
}

/// One Jacobi sweep of [`even_level`]: each free vertex to the mean of its neighbours.
/// Its own function, called once a sweep: the browser's engine optimises it after the
/// first sweep (see [`crate::tier`]).
#[inline(never)]
fn sweep(
    adj: &crate::mesh::adjacency::Adjacency,
    free: &[u32],
    positions: &[DVec3],
    next: &mut [DVec3],
) {
    for &v in free {
        let nb = adj.neighbours(v as usize);
        let sum: DVec3 = nb.iter().map(|&j| positions[j as usize]).sum();
        next[v as usize] = sum / nb.len() as f64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::envelope::angle_deviation;
    use crate::mesh::VertexId;
    use crate::topology::{hex_patch, Surface};
    use glam::DVec2;

    /// A hexagonal patch of unit edge with its inner vertices pushed about by up to 0.25
    /// (a fixed pattern); those on the row y = 0 only along it.
    fn jittered(rings: u32) -> Surface {
        let mut s = hex_patch(rings, 1.0).unwrap();
        for (i, p) in s.positions.iter_mut().enumerate() {
            if s.mesh.is_boundary_vertex(VertexId::new(i)) {
                continue;
            }
            let (a, b) = ((i * 7919 % 13) as f64 / 12.0, (i * 104_729 % 11) as f64 / 10.0);
            p.x += 0.5 * (a - 0.5);
            if p.y != 0.0 {
                p.y += 0.5 * (b - 0.5);
            }
        }
        s
    }

    #[test]
    fn a_jittered_lattice_is_smoothed_back_with_its_boundary_and_axis_kept() {
        let mut s = jittered(5);
        let before = s.positions.clone();
        let dev = angle_deviation(&s, s.mesh.faces());
        assert!(dev > 5.0, "the jitter should distort the lattice, got {dev}");
        let axis = Mirror::new(DVec2::ZERO, DVec2::X).unwrap();
        let boundary = |v: usize| s.mesh.is_boundary_vertex(VertexId::new(v));
        let mut x = s.positions.clone();
        even_out(&s.mesh, &mut x, boundary, Some(&axis), 1.0).unwrap();
        s.positions = x;
        let dev = angle_deviation(&s, s.mesh.faces());
        assert!(dev < 0.5, "smoothed, the lattice should be nearly equilateral, got {dev}");
        for (v, (p, q)) in s.positions.iter().zip(&before).enumerate() {
            if boundary(v) {
                assert_eq!(p, q, "boundary vertex {v} moved");
            } else if q.y == 0.0 {
                assert_eq!(p.y, 0.0, "axis vertex {v} left the axis");
            }
        }
    }

    #[test]
    fn planar_moves_give_the_projected_smoothing_without_the_projection() {
        // The plan moves in its plane (`Kind::Plane`); projecting each move back onto the
        // mesh's own flat form (`Kind::Free`) lands on the same points up to rounding.
        let s = jittered(5);
        let boundary = |v: usize| s.mesh.is_boundary_vertex(VertexId::new(v));
        let mut planar = s.positions.clone();
        even_out(&s.mesh, &mut planar, boundary, None, 1.0).unwrap();
        let mut c = Constraints::free(s.positions.len());
        for (v, k) in c.kind.iter_mut().enumerate() {
            if boundary(v) {
                *k = Kind::Fixed;
            }
        }
        let settings = SmoothSettings {
            max_iterations: PLAN_SWEEPS,
            tolerance: PLAN_TOLERANCE,
            ..SmoothSettings::default()
        };
        let (projected, _) = crate::smooth::smooth(&s.mesh, &s.positions, c, &settings).unwrap();
        for (v, (p, q)) in planar.iter().zip(&projected).enumerate() {
            assert_eq!(p.z, 0.0, "vertex {v} left the plane");
            assert!(p.distance(*q) < 1e-9, "vertex {v}: {p} against {q}");
        }
    }
}
