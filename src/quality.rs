//! Grid quality as the paper's structural criteria put it: odd-valence nodes, each with its
//! cause, so an engineer can tell the ones the layout needs (the funnels' hoop transitions,
//! the coarse mesh's irregular vertices that PTQ keeps at every level) from accidents.

use std::collections::BTreeMap;

use glam::DVec2;
use serde::{Deserialize, Serialize};

use crate::mesh::{StableId, VertexId};
use crate::topology::Surface;

/// Why an interior node has an odd valence.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum OddCause {
    /// A funnel's hoops (ring halvings, the rim's join to the roof).
    HoopTransition,
    /// A vertex of the coarse plan mesh with an odd valence there (PTQ keeps it).
    CoarseIrregular,
    /// On the seam between two parts (the interface, a canopy's edge).
    PartBoundary,
    /// Anything else (should be none).
    Other,
}

/// Which part a vertex of M belongs to, for [`odd_valence`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// A roof (plan) vertex that was a vertex of the coarse plan mesh.
    CoarseRoof,
    /// Any other roof vertex.
    Roof,
    /// A funnel vertex or a funnel rim vertex.
    Funnel,
    /// On a seam between parts.
    Seam,
    /// The sides, canopies, or anything else.
    Other,
}

/// Odd-valence nodes with their causes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OddValence {
    /// Interior nodes.
    pub interior: usize,
    /// Interior nodes of odd valence.
    pub odd: usize,
    /// By cause.
    pub by_cause: BTreeMap<String, usize>,
    /// Odd nodes within two roof radii of each funnel (in scenario order).
    pub per_funnel: Vec<usize>,
    /// Odd nodes farther than two roof radii from every funnel, as a fraction of all
    /// interior nodes.
    pub away_from_funnels_fraction: f64,
    /// Every odd node (stable id and cause), at most the first 5000.
    pub nodes: Vec<(StableId, OddCause)>,
}

/// Lists the odd-valence interior nodes of `s` with their causes; `part` says which part
/// each vertex belongs to, `funnels` are (plan centre, roof radius).
pub fn odd_valence(
    s: &Surface,
    part: impl Fn(VertexId) -> Part,
    funnels: &[(DVec2, f64)],
) -> OddValence {
    let mut r = OddValence { per_funnel: vec![0; funnels.len()], ..Default::default() };
    let mut away = 0;
    for v in s.mesh.vertices().filter(|v| !s.mesh.is_boundary_vertex(*v)) {
        r.interior += 1;
        if s.mesh.valence(v) % 2 == 0 {
            continue;
        }
        r.odd += 1;
        let cause = match part(v) {
            Part::Funnel => OddCause::HoopTransition,
            Part::CoarseRoof => OddCause::CoarseIrregular,
            Part::Seam => OddCause::PartBoundary,
            Part::Roof | Part::Other => OddCause::Other,
        };
        *r.by_cause.entry(format!("{cause:?}")).or_default() += 1;
        let q = s.positions[v.index()].truncate();
        let near = funnels.iter().position(|(c, rr)| q.distance(*c) <= 2.0 * rr);
        match near {
            Some(k) => r.per_funnel[k] += 1,
            None => away += 1,
        }
        if r.nodes.len() < 5000 {
            r.nodes.push((s.mesh.vertex_uid(v), cause));
        }
    }
    r.away_from_funnels_fraction = away as f64 / r.interior.max(1) as f64;
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::hex_patch;

    #[test]
    fn a_regular_patch_has_no_odd_nodes_and_a_flipped_edge_makes_two_pairs() {
        let s = hex_patch(3, 1.0).unwrap();
        let r = odd_valence(&s, |_| Part::Roof, &[]);
        assert_eq!(r.odd, 0);
        assert!(r.interior > 0);
        // Flip one interior edge: two nodes lose a neighbour (5), two gain one (7).
        let mut t = s.mesh.triangles();
        let (i, j) = (0..t.len())
            .flat_map(|i| (0..t.len()).map(move |j| (i, j)))
            .find(|&(i, j)| {
                i < j
                    && t[i].iter().filter(|a| t[j].contains(a)).count() == 2
                    && t[i]
                        .iter()
                        .chain(&t[j])
                        .all(|v| !s.mesh.is_boundary_vertex(VertexId::new(*v as usize)))
            })
            .unwrap();
        let shared: Vec<u32> = t[i].iter().copied().filter(|a| t[j].contains(a)).collect();
        let a = *t[i].iter().find(|v| !shared.contains(v)).unwrap();
        let b = *t[j].iter().find(|v| !shared.contains(v)).unwrap();
        // Keep the orientation: the shared edge runs p -> q in face i.
        let k = (0..3).find(|k| t[i][*k] == a).unwrap();
        let (p, q) = (t[i][(k + 1) % 3], t[i][(k + 2) % 3]);
        t[i] = [a, p, b];
        t[j] = [b, q, a];
        let f = Surface::new(s.positions.clone(), &t).unwrap();
        let r = odd_valence(
            &f,
            |v| if v.index() == a as usize { Part::Funnel } else { Part::Roof },
            &[],
        );
        assert_eq!(r.odd, 4, "{r:?}");
        assert_eq!(r.by_cause["HoopTransition"], 1);
        assert_eq!(r.by_cause["Other"], 3);
        assert!((r.away_from_funnels_fraction - 4.0 / r.interior as f64).abs() < 1e-12);
    }
}
