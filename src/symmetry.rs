//! How symmetric the frame came out (issue: the constraints model's "symmetry"): every
//! node's mirror image against the nearest node, and what the symmetry saves in
//! fabrication (mirrored nodes and struts are one design, built twice).

use glam::DVec3;
use rstar::primitives::GeomWithData;
use rstar::RTree;
use serde::{Deserialize, Serialize};

use crate::geom::cells::PartnerCells;
use crate::mesh::NodeId;
use crate::topology::mirror::Mirror;

/// A node and its mirror partner closer than this (m) are one design.
pub use crate::topology::mirror::PARTNER_TOLERANCE_M;

/// The frame's symmetry about the scenario's mirror axis.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SymmetryReport {
    /// Largest distance between a node's mirror image and the nearest node, m.
    pub symmetry_error_m: f64,
    /// Where that node is.
    pub worst_at: [f64; 3],
    /// Nodes whose mirror image has no node within [`PARTNER_TOLERANCE_M`].
    pub unpartnered_nodes: usize,
    /// Distinct nodes to design and fabricate: every node without symmetry ...
    pub distinct_nodes: usize,
    /// ... and with it (a node and its partner are one; a node on the axis is its own).
    pub distinct_nodes_with_symmetry: usize,
    /// Distinct struts without symmetry (every bar) ...
    pub distinct_struts: usize,
    /// ... and with it (a bar and its mirror image are one).
    pub distinct_struts_with_symmetry: usize,
}

/// Measures a frame (its nodes `x` and `bars`) against the mirror `axis`. Partners are
/// found in a hash of millimetre cells; only nodes without one are measured against every
/// node (an R*-tree), for the largest error.
pub fn report(x: &[DVec3], bars: &[[NodeId; 2]], axis: &Mirror) -> SymmetryReport {
    let mut r = SymmetryReport {
        distinct_nodes: x.len(),
        distinct_struts: bars.len(),
        ..Default::default()
    };
    let mut partner = vec![u32::MAX; x.len()];
    let mut lonely = Vec::new();
    let images: Vec<DVec3> = x.iter().map(|p| axis.reflect3(*p)).collect();
    for (i, found) in PartnerCells::partners(x, &images).into_iter().enumerate() {
        let Some((j, d)) = found else {
            lonely.push(i);
            continue;
        };
        partner[i] = j;
        if d > r.symmetry_error_m {
            r.symmetry_error_m = d;
            r.worst_at = x[i].to_array();
        }
    }
    r.unpartnered_nodes = lonely.len();
    if !lonely.is_empty() {
        let tree: RTree<GeomWithData<[f64; 3], u32>> = RTree::bulk_load(
            x.iter().enumerate().map(|(i, p)| GeomWithData::new(p.to_array(), i as u32)).collect(),
        );
        for i in lonely {
            let q = axis.reflect3(x[i]);
            let Some(near) = tree.nearest_neighbor(&q.to_array()) else { continue };
            let d = DVec3::from(*near.geom()).distance(q);
            if d > r.symmetry_error_m {
                r.symmetry_error_m = d;
                r.worst_at = x[i].to_array();
            }
        }
    }
    // Orbits: an element and its image count once; an element that is its own image once.
    let own_nodes = (0..x.len()).filter(|i| partner[*i] as usize == *i).count();
    let paired = x.len() - r.unpartnered_nodes;
    r.distinct_nodes_with_symmetry = r.unpartnered_nodes + (paired + own_nodes) / 2;
    let mut own_bars = 0;
    let mut unpaired_bars = 0;
    for b in bars {
        let [a, c] = b.map(|n| partner[n.index()]);
        if a == u32::MAX || c == u32::MAX {
            unpaired_bars += 1;
        } else if [a, c] == [b[1].0, b[0].0] || [a, c] == [b[0].0, b[1].0] {
            own_bars += 1;
        }
    }
    let paired_bars = bars.len() - unpaired_bars;
    r.distinct_struts_with_symmetry = unpaired_bars + (paired_bars + own_bars) / 2;
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    fn bars(b: &[[u32; 2]]) -> Vec<[NodeId; 2]> {
        b.iter().map(|b| b.map(NodeId)).collect()
    }

    #[test]
    fn a_symmetric_frame_halves_its_designs_and_an_asymmetric_one_does_not() {
        let axis = Mirror::new(DVec2::ZERO, DVec2::Y).unwrap();
        // Two nodes mirrored, one on the axis: a V of two bars (one design) plus the bar
        // across the axis (its own image).
        let x = vec![DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::Y];
        let r = report(&x, &bars(&[[0, 2], [1, 2], [0, 1]]), &axis);
        assert!(r.symmetry_error_m < 1e-12);
        assert_eq!((r.distinct_nodes, r.distinct_nodes_with_symmetry), (3, 2));
        assert_eq!((r.distinct_struts, r.distinct_struts_with_symmetry), (3, 2));
        let mut y = x.clone();
        y[1].x = 1.25;
        let r = report(&y, &bars(&[[0, 2], [1, 2], [0, 1]]), &axis);
        assert!((r.symmetry_error_m - 0.25).abs() < 1e-12, "{}", r.symmetry_error_m);
        assert_eq!(r.unpartnered_nodes, 2);
        assert_eq!((r.distinct_nodes_with_symmetry, r.distinct_struts_with_symmetry), (3, 3));
    }
}
