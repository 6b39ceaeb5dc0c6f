//! Steps 2-5 of the paper: the standardised sides M_s, the fixed link bridges M_FLB, the
//! funnels M_F and the torso heights of M_3D (Eqs. 1-5), each a function of the plan M_2D
//! and the scenario.

pub mod bridge;
pub mod functions;
pub mod sides;
pub mod torso;

use glam::DVec2;

use crate::mesh::{Mesh, VertexId};

/// Orders a boundary loop of `mesh` so that consecutive vertices follow the faceless
/// half-edges (the direction a part attached outside the boundary must use for its faces).
pub(crate) fn outside_order(mesh: &Mesh, mut lp: Vec<VertexId>) -> Vec<VertexId> {
    let (a, b) = (lp[0], lp[1]);
    let roof_uses_ab = mesh.outgoing(a).any(|h| mesh.head(h) == b && mesh.face(h).is_some());
    if roof_uses_ab {
        lp.reverse();
    }
    lp
}

/// Triangles between two closed rows of `n` nodes where one is shifted half a step (node j
/// of a shifted row lies between nodes j and j + 1 of its unshifted neighbour), so interior
/// nodes have valence 6. `upper_shifted` says which one. Faces use the upper row in its own
/// order (j -> j + 1), which matches the faceless half-edges when the upper row comes from
/// [`outside_order`].
pub(crate) fn pair_strip(u: &[u32], l: &[u32], upper_shifted: bool) -> Vec<[u32; 3]> {
    let n = u.len();
    let mut t = Vec::with_capacity(2 * n);
    for j in 0..n {
        let j1 = (j + 1) % n;
        if upper_shifted {
            t.push([u[j], u[j1], l[j1]]);
            t.push([u[j], l[j1], l[j]]);
        } else {
            t.push([u[j], u[j1], l[j]]);
            t.push([u[j1], l[j1], l[j]]);
        }
    }
    t
}

/// Triangles from an unshifted row of 2m nodes to an unshifted row of m nodes below (lower
/// node j under upper node 2j): three triangles per lower node.
pub(crate) fn halving_strip(u: &[u32], l: &[u32]) -> Vec<[u32; 3]> {
    let m = l.len();
    let mut t = Vec::with_capacity(3 * m);
    for j in 0..m {
        let (a, b, c) = (u[2 * j], u[2 * j + 1], u[(2 * j + 2) % u.len()]);
        let j1 = (j + 1) % m;
        t.push([a, b, l[j]]);
        t.push([b, l[j1], l[j]]);
        t.push([b, c, l[j1]]);
    }
    t
}

/// Triangles between rows of closed loops of equal size, odd rows shifted (see
/// [`pair_strip`]).
pub(crate) fn staggered_strip(rows: &[Vec<u32>]) -> Vec<[u32; 3]> {
    rows.windows(2).enumerate().flat_map(|(r, w)| pair_strip(&w[0], &w[1], r % 2 == 1)).collect()
}

/// The signed area of a plan polygon (positive counter-clockwise).
pub(crate) fn signed_area(p: &[DVec2]) -> f64 {
    0.5 * (0..p.len()).map(|i| p[i].perp_dot(p[(i + 1) % p.len()])).sum::<f64>()
}
