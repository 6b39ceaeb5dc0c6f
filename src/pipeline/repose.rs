//! Step 9 again after an edit that kept its layout ([`Step::layout`](super::Step::layout):
//! the same plan, torso, sides, bridges and weld settings, as after a load edit): the
//! previous cladding re-posed. The weld reads only the sides' nodes (the bridges open the
//! sides, never the roof; its mirror lookups find the images of side nodes, 1e-11 m away,
//! where the nearest roof node is an edge away) and smooths only the transition zones'
//! nodes, whose neighbours are side, bridge and interface nodes, none of which a load
//! moves. So the previous connectivity, sides, transition zones and bridges stand, and the
//! torso's and the canopies' vertices, which the weld copies from M, take their new
//! places. Each of those assumptions is checked on the data, and a failed check means a
//! full step 9 ([`super::steps::blend`]), so a re-posed cladding is the one a cold run
//! builds, bit for bit.

use std::ops::Range;

use glam::DVec3;

use super::details::BlendDetails;
use super::steps::{bridge_template, support_distances_of, wall_gap, Blended, Stitched};
use super::Model;
use crate::mesh::VertexId;
use crate::scenario::Scenario;
use crate::shape::bridge::PlacedBridge;
use crate::topology::ptq::Plan;
use crate::topology::Surface;

/// The previous run's step 9 with the new M (`st`, `smoothed`), if every check holds (see
/// the module docs); `None` means run step 9 in full.
pub fn repose_blend(
    sc: &Scenario,
    plan: &Plan,
    edge: f64,
    prev: &Model,
    bridges: &[PlacedBridge],
    st: &Stitched,
    smoothed: &Surface,
) -> Option<(Blended, BlendDetails)> {
    let old = &prev.smoothed.positions;
    let new = &smoothed.positions;
    let same =
        |a: DVec3, b: DVec3| a.to_array().map(f64::to_bits) == b.to_array().map(f64::to_bits);
    if old.len() != new.len()
        || prev.torso_vertices != st.torso_vertices
        || prev.canopy_ranges != st.canopies
    {
        return None;
    }
    // M's vertices in the cladding: the torso's keep their index, the sides' are compacted
    // (and must not have moved), the canopies' shift down by the dropped side nodes.
    let dropped = (old.len() + bridge_nodes(&prev.blended))
        .checked_sub(prev.blended.surface.positions.len())?;
    let sides = st.torso_vertices..st.canopies.first().map_or(old.len(), |r| r.start);
    if dropped > sides.len() || sides.clone().any(|v| !same(old[v], new[v])) {
        return None;
    }
    let moved: Vec<(usize, usize)> = (0..old.len())
        .filter(|v| !sides.contains(v) && !same(old[*v], new[*v]))
        .map(|v| (v, if v < sides.start { v } else { v - dropped }))
        .collect();
    if !transition_still(&prev.blended, &moved) {
        return None;
    }
    let mut blended = Blended { reposed: true, ..prev.blended.clone() };
    for &(v, c) in &moved {
        blended.surface.positions[c] = new[v];
    }
    let changed: Vec<usize> = moved.iter().map(|(_, c)| *c).collect();
    refresh_support(sc, plan, &mut blended, &changed);
    let mut details = prev.details.blend.clone();
    details.max_gap_to_envelope_m = wall_gap(&bridge_template(sc, edge), bridges, smoothed, edge);
    Some((blended, details))
}

/// Vertices the bridges add to M (their template nodes and lips).
fn bridge_nodes(b: &Blended) -> usize {
    b.bridges.iter().map(Range::len).sum()
}

/// Whether no transition node (the only nodes step 9 moves) is among the `moved` cladding
/// vertices or has a neighbour there: its smoothing reads only its one-ring, so it comes
/// out the same.
fn transition_still(b: &Blended, moved: &[(usize, usize)]) -> bool {
    let mesh = &b.surface.mesh;
    let mut hit = vec![false; b.surface.positions.len()];
    moved.iter().for_each(|(_, c)| hit[*c] = true);
    b.transition_nodes
        .iter()
        .all(|v| !hit[v.index()] && mesh.neighbors(*v).all(|w: VertexId| !hit[w.index()]))
}

/// The depth rule's support distances of the `changed` vertices, recomputed (a function
/// of each vertex's plan position alone).
fn refresh_support(sc: &Scenario, plan: &Plan, b: &mut Blended, changed: &[usize]) {
    let at = changed.iter().map(|&c| (c, b.surface.positions[c]));
    let d = support_distances_of(sc, plan, &b.canopies, at);
    for (&c, d) in changed.iter().zip(d) {
        b.support_m[c] = d;
    }
}
