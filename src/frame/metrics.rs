//! The checks engineers run on a double-layer frame: counts per bar type, node valence per
//! layer, the angles between members at every node (small angles make big, heavy nodes),
//! strut-length bins per type, and the depth actually achieved between the layers.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::{BarKind, Frame, OffsetReport};
use crate::mesh::adjacency::Adjacency;
use crate::mesh::{FaceId, StableId};
use crate::metrics::{bin_sizes, sorted_bin_sizes, stats, Stats};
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
    let lengths: Vec<f64> = (0..frame.bars.len()).map(|b| frame.length(b)).collect();
    let (by_kind, sorted) = by_kind(frame, &lengths, bin_tol);
    let length_bins = sorted_bin_sizes(&merge_sorted(&sorted), bin_tol).len();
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

/// The ascending lists merged into one ascending list.
fn merge_sorted(lists: &[Vec<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(lists.iter().map(Vec::len).sum());
    let mut at = vec![0; lists.len()];
    loop {
        let next = (0..lists.len())
            .filter(|k| at[*k] < lists[*k].len())
            .min_by(|a, b| lists[*a][at[*a]].total_cmp(&lists[*b][at[*b]]));
        let Some(k) = next else { return out };
        out.push(lists[k][at[k]]);
        at[k] += 1;
    }
}

/// Length statistics and bins per bar kind, and each kind's lengths sorted ascending.
fn by_kind(
    frame: &Frame,
    lengths: &[f64],
    bin_tol: f64,
) -> (BTreeMap<BarKind, KindMetrics>, Vec<Vec<f64>>) {
    let mut by_kind = BTreeMap::new();
    let mut sorted = Vec::new();
    for kind in BarKind::ALL {
        let mut l: Vec<f64> =
            lengths.iter().zip(&frame.kind).filter(|(_, k)| **k == kind).map(|(l, _)| *l).collect();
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
        let mut out = Self {
            valence_top: BTreeMap::new(),
            valence_bottom: BTreeMap::new(),
            node_min: Vec::with_capacity(n),
            histogram: BTreeMap::new(),
            min_deg: f64::INFINITY,
            min_node: StableId(0),
        };
        let mut d: Vec<DVec3> = Vec::new();
        for i in 0..n {
            // Incident unit directions.
            d.clear();
            let x = &frame.nodes;
            d.extend(csr.neighbours(i).iter().map(|&j| (x[j as usize] - x[i]).normalize_or_zero()));
            let hist =
                if i < frame.top_count { &mut out.valence_top } else { &mut out.valence_bottom };
            *hist.entry(d.len()).or_insert(0) += 1;
            if d.len() < 2 {
                continue;
            }
            // The smallest angle is the largest cosine.
            let mut cmax = -1.0_f64;
            for j in 0..d.len() {
                for k in j + 1..d.len() {
                    cmax = crate::geom::fmax(cmax, d[j].dot(d[k]));
                }
            }
            let a = crate::geom::det::acos(cmax.clamp(-1.0, 1.0)).to_degrees();
            if a < out.min_deg {
                (out.min_deg, out.min_node) = (a, frame.node_uid[i]);
            }
            out.node_min.push(a);
            *out.histogram.entry((a / 5.0).floor() as u32 * 5).or_insert(0) += 1;
        }
        out
    }
}
