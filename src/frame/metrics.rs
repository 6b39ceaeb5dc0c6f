//! The checks engineers run on a double-layer frame: counts per bar type, node valence per
//! layer, the angles between members at every node (small angles make big, heavy nodes),
//! strut-length bins per type, and the depth actually achieved between the layers.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{BarKind, Frame, OffsetReport};
use crate::mesh::adjacency::Adjacency;
use crate::mesh::{FaceId, StableId};
use crate::metrics::{ascending_bin_sizes, bin_sizes, stats, Stats};
use crate::smooth::ReferenceSurface;
use crate::topology::Surface;

/// Per bar type: how many, how long, how many distinct lengths.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KindMetrics {
    /// Number of bars.
    pub count: usize,
    /// Lengths, m.
    pub length: Stats,
    /// Distinct lengths at the binning tolerance.
    pub length_bins: usize,
    /// Share of the bars in the largest bin (0 to 1).
    pub largest_bin_share: f64,
}

/// Every metric of a frame, serialisable to JSON for the report, the studio and glTF extras.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameMetrics {
    /// Top-layer nodes.
    pub top_nodes: usize,
    /// Bottom-layer nodes.
    pub bottom_nodes: usize,
    /// All bars.
    pub bars: usize,
    /// Per bar type.
    pub by_kind: BTreeMap<BarKind, KindMetrics>,
    /// Distinct lengths over all bars at the tolerance (one cutting list).
    pub length_bins: usize,
    /// The binning tolerance, m.
    pub length_bin_tolerance: f64,
    /// Valence (all members) -> number of top nodes.
    pub valence_top: BTreeMap<usize, usize>,
    /// Valence -> number of bottom nodes.
    pub valence_bottom: BTreeMap<usize, usize>,
    /// The smallest angle between two members meeting at a node, degrees.
    pub member_angle_min_deg: f64,
    /// The node where it occurs (frame node uid).
    pub member_angle_min_node: StableId,
    /// Per node smallest member angle: statistics, degrees.
    pub node_min_angle_deg: Stats,
    /// Per node smallest member angle: histogram in 5-degree bins (key: bin start, degrees).
    pub node_min_angle_histogram: BTreeMap<u32, usize>,
    /// Distance from each bottom node to the cladding, m.
    pub depth: Stats,
    /// The offset check (minimum distance between the cladding and the offset layer).
    pub offset: OffsetReport,
}

/// Computes the metrics of `frame` built under `cladding`; `bin_tol` is the strut-length
/// binning tolerance, m.
pub fn frame_metrics(frame: &Frame, cladding: &Surface, bin_tol: f64) -> FrameMetrics {
    let tree = crate::frame::offset::triangle_tree(&cladding.mesh, &cladding.positions);
    frame_metrics_in(frame, cladding, &tree, bin_tol)
}

/// [`frame_metrics`] with the cladding's [`crate::frame::offset::triangle_tree`] at hand.
pub fn frame_metrics_in(
    frame: &Frame,
    cladding: &Surface,
    tree: &crate::frame::offset::Triangles,
    bin_tol: f64,
) -> FrameMetrics {
    frame_metrics_measured(frame, &depths(frame, cladding, tree), bin_tol)
}

/// [`frame_metrics`] with each bottom node's distance to the cladding already measured
/// (`depths`, in bottom-node order; step 10 has them from the offset check, see
/// [`crate::frame::double_layer_measured`]).
pub fn frame_metrics_measured(frame: &Frame, depths: &[f64], bin_tol: f64) -> FrameMetrics {
    let n = frame.nodes.len();
    // The lengths' buffers are gone before the angles' are taken (the full level's peak).
    let (by_kind, length_bins) = {
        let (by_kind, sorted) = by_kind(frame, bin_tol);
        (by_kind, ascending_bin_sizes(merged(&sorted), bin_tol).len())
    };
    let angles = NodeAngles::of(frame);
    FrameMetrics {
        top_nodes: frame.top_count,
        bottom_nodes: n - frame.top_count,
        bars: frame.bars.len(),
        by_kind,
        length_bins,
        length_bin_tolerance: bin_tol,
        valence_top: angles.valence_top,
        valence_bottom: angles.valence_bottom,
        member_angle_min_deg: angles.min_deg,
        member_angle_min_node: angles.min_node,
        node_min_angle_deg: stats(&angles.node_min),
        node_min_angle_histogram: angles.histogram,
        depth: stats(depths),
        offset: frame.offset.clone(),
    }
}

/// Each bottom node's distance to the cladding; bottom node k hangs under cladding face k,
/// which bounds the search (in the offset check's grid of the cladding's triangles).
fn depths(frame: &Frame, cladding: &Surface, tris: &crate::frame::offset::Triangles) -> Vec<f64> {
    let bottom = &frame.nodes[frame.top_count..];
    let x = &cladding.positions;
    if bottom.len() != cladding.mesh.face_count() {
        let reference = ReferenceSurface::new(&cladding.mesh, x);
        return bottom.iter().map(|p| reference.distance(*p)).collect();
    }
    let face = |k: usize| cladding.mesh.face_vertices(FaceId::new(k)).map(|v| x[v.index()]);
    bottom.iter().enumerate().map(|(k, p)| tris.distance_near(*p, face(k))).collect()
}

/// The ascending lists' values in one ascending sequence (in [`f64::total_cmp`]'s order, as
/// they are sorted), merged as they are read rather than into a list of every bar's length.
fn merged(lists: &[Vec<f64>]) -> impl Iterator<Item = f64> + '_ {
    let mut at = vec![0; lists.len()];
    std::iter::from_fn(move || {
        let k = (0..lists.len())
            .filter(|&k| at[k] < lists[k].len())
            .min_by(|&a, &b| lists[a][at[a]].total_cmp(&lists[b][at[b]]))?;
        at[k] += 1;
        Some(lists[k][at[k] - 1])
    })
}

/// Length statistics and bins per bar kind, and each kind's lengths sorted ascending.
fn by_kind(frame: &Frame, bin_tol: f64) -> (BTreeMap<BarKind, KindMetrics>, Vec<Vec<f64>>) {
    let mut by_kind = BTreeMap::new();
    let mut sorted = Vec::new();
    // Each kind's lengths in bar order, from one pass over the bars.
    let slot = |k: &BarKind| BarKind::ALL.iter().position(|a| a == k).unwrap_or(0);
    let mut counts = [0; 3];
    frame.kind.iter().for_each(|k| counts[slot(k)] += 1);
    let mut of_kind: [Vec<f64>; 3] = counts.map(Vec::with_capacity);
    for (b, k) in frame.kind.iter().enumerate() {
        of_kind[slot(k)].push(frame.length(b));
    }
    for (kind, mut l) in BarKind::ALL.into_iter().zip(of_kind) {
        if l.is_empty() {
            continue;
        }
        let length = stats(&l);
        let sizes = bin_sizes(&mut l, bin_tol);
        let largest = sizes.iter().copied().max().unwrap_or(0);
        by_kind.insert(
            kind,
            KindMetrics {
                count: l.len(),
                length,
                length_bins: sizes.len(),
                largest_bin_share: largest as f64 / l.len() as f64,
            },
        );
        sorted.push(l);
    }
    (by_kind, sorted)
}

/// Valence per layer and the smallest angle between two bars at each node.
struct NodeAngles {
    valence_top: BTreeMap<usize, usize>,
    valence_bottom: BTreeMap<usize, usize>,
    /// Per node with at least two bars, its smallest angle, degrees.
    node_min: Vec<f64>,
    /// Those angles in 5-degree bins.
    histogram: BTreeMap<u32, usize>,
    min_deg: f64,
    min_node: StableId,
}

impl NodeAngles {
    fn of(frame: &Frame) -> Self {
        let n = frame.nodes.len();
        let csr = Adjacency::new(n, frame.bars.iter().map(|[a, b]| [a.0, b.0]));
        // Valences per layer and 5-degree bins counted in arrays, kept as maps at the end.
        let mut valence: [Vec<usize>; 2] = Default::default();
        let mut bins = [0usize; 37];
        let (mut min_deg, mut min_node) = (f64::INFINITY, StableId(0));
        let mut node_min = Vec::with_capacity(n);
        let mut d: Vec<DVec3> = Vec::new();
        for i in 0..n {
            let counts = &mut valence[usize::from(i >= frame.top_count)];
            let k = csr.neighbours(i).len();
            if counts.len() <= k {
                counts.resize(k + 1, 0);
            }
            counts[k] += 1;
            let Some(a) = smallest_angle_deg(&frame.nodes, i, csr.neighbours(i), &mut d) else {
                continue;
            };
            if a < min_deg {
                (min_deg, min_node) = (a, frame.node_uid[i]);
            }
            node_min.push(a);
            bins[((a / 5.0) as usize).min(bins.len() - 1)] += 1;
        }
        let map = |c: &[usize], key: &dyn Fn(usize) -> usize| -> BTreeMap<usize, usize> {
            c.iter().enumerate().filter(|(_, m)| **m > 0).map(|(k, m)| (key(k), *m)).collect()
        };
        let [top, bottom] = valence;
        Self {
            valence_top: map(&top, &|k| k),
            valence_bottom: map(&bottom, &|k| k),
            node_min,
            histogram: map(&bins, &|b| b * 5).into_iter().map(|(k, m)| (k as u32, m)).collect(),
            min_deg,
            min_node,
        }
    }
}

/// The smallest angle between two of the bars from node `i` to its `neighbours`, degrees
/// (`None` with fewer than two); `d` is scratch space for their directions. Its own
/// function, called once a node: in the browser's engine a loop inside a function called
/// once runs unoptimised for all of its first call, a function called this often is
/// optimised after its first calls.
#[inline(never)]
fn smallest_angle_deg(
    x: &[DVec3],
    i: usize,
    neighbours: &[u32],
    d: &mut Vec<DVec3>,
) -> Option<f64> {
    d.clear();
    d.extend(neighbours.iter().map(|&j| (x[j as usize] - x[i]).normalize_or_zero()));
    if d.len() < 2 {
        return None;
    }
    // The smallest angle is the largest cosine.
    let mut cmax = -1.0_f64;
    for j in 0..d.len() {
        for k in j + 1..d.len() {
            cmax = crate::geom::fmax(cmax, d[j].dot(d[k]));
        }
    }
    Some(crate::geom::det::acos(cmax.clamp(-1.0, 1.0)).to_degrees())
}
