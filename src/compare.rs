//! The paper's step 1 claim put to a measurement: the plan topology by PTQ against the
//! Voronoi alternative (rings of seeds around each funnel, Williams 2001) on the same
//! scenario, at a matched node count, by the grid criteria engineers asked for: odd-valence
//! nodes, angle deviation from 60 degrees, edge-length spread and distinct strut lengths.
//!
//! Both are the plan of the pipeline's step 1 (`topology.kind` = ptq | voronoi: funnel
//! openings cut, rims on their circles, the mirror axis kept). Voronoi is refined one PTQ
//! level fewer from about half the coarse edge, so its rings fit between the funnels; its
//! coarse edge is scanned around the estimate from the node count's 1 / h^2 law, and the
//! closest count must lie within [`MATCH_TOLERANCE`] of PTQ's.

use serde::{Deserialize, Serialize};

use crate::metrics::{metrics, Metrics, DEFAULT_BIN_TOLERANCE};
use crate::pipeline::Resolution;
use crate::scenario::Scenario;
use crate::topology::ptq::PlanKind;

/// How close the two node counts must be (relative).
pub const MATCH_TOLERANCE: f64 = 0.05;

/// Coarse edges scanned around the first estimate.
const SCAN: usize = 31;

/// One topology's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopologyFigures {
    /// `ptq` or `voronoi`.
    pub kind: String,
    /// The coarse edge used, m.
    pub coarse_edge: f64,
    /// PTQ levels from the coarse mesh.
    pub levels: u32,
    /// Nodes.
    pub nodes: usize,
    /// Interior nodes of odd valence.
    pub odd_valence: usize,
    /// The same, as a share of the interior nodes.
    pub odd_valence_share: f64,
    /// Mean |angle - 60 degrees| over all triangle corners.
    pub angle_dev_deg: f64,
    /// Coefficient of variation of the edge lengths.
    pub edge_length_cv: f64,
    /// Distinct strut lengths (5 mm bins).
    pub strut_lengths: usize,
}

impl TopologyFigures {
    fn new(kind: &str, coarse_edge: f64, levels: u32, m: &Metrics) -> Self {
        let interior = m.vertices - m.boundary_vertices;
        Self {
            kind: kind.into(),
            coarse_edge,
            levels,
            nodes: m.vertices,
            odd_valence: m.odd_valence_count,
            odd_valence_share: m.odd_valence_count as f64 / interior.max(1) as f64,
            angle_dev_deg: m.angle_mean_abs_dev_from_60,
            edge_length_cv: m.edge_length_cv,
            strut_lengths: m.length_bins,
        }
    }
}

/// PTQ and Voronoi on one scenario at `levels` PTQ levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// PTQ's levels (both plans are refined by PTQ from their coarse mesh; Voronoi's own
    /// are in its figures).
    pub levels: u32,
    /// The pipeline's plan.
    pub ptq: TopologyFigures,
    /// The Voronoi alternative at a matched node count.
    pub voronoi: TopologyFigures,
}

impl Comparison {
    /// The comparison as a Markdown table (the README's).
    pub fn table(&self) -> String {
        let row = |f: &TopologyFigures| {
            format!(
                "| {} | {} | {:.2} m, {} levels | {} ({:.2} %) | {:.2} | {:.3} | {} |\n",
                f.kind,
                f.nodes,
                f.coarse_edge,
                f.levels,
                f.odd_valence,
                100.0 * f.odd_valence_share,
                f.angle_dev_deg,
                f.edge_length_cv,
                f.strut_lengths
            )
        };
        let head = "| topology | nodes | coarse edge | odd valence (interior) | mean angle \
                    deviation from 60, deg | edge-length CV | strut lengths (5 mm) |\n\
                    |---|---|---|---|---|---|---|\n";
        format!("{head}{}{}", row(&self.ptq), row(&self.voronoi))
    }
}

/// Builds both plans of `sc` as step 1 of the pipeline does (funnel openings cut, the
/// mirror axis kept) and measures them: PTQ at `levels` from the scenario's coarse edge;
/// Voronoi one level fewer (where `levels` > 0) from about half that edge, so its rings
/// fit between the funnels, the edge scanned to match PTQ's node count.
pub fn ptq_vs_voronoi(sc: &Scenario, res: Resolution) -> Result<Comparison, String> {
    let levels = res.levels;
    let plan_of = |kind: PlanKind, coarse_edge: f64, levels: u32| -> Result<Metrics, String> {
        let mut s = sc.clone();
        s.topology.kind = kind;
        let (p, _) = crate::pipeline::steps::plan(&s, Resolution { coarse_edge, levels })?;
        let ps = p.surface();
        Ok(metrics(&ps.mesh, &ps.positions, DEFAULT_BIN_TOLERANCE))
    };
    let h0 = res.coarse_edge;
    let pm = plan_of(PlanKind::Ptq, h0, levels)?;
    let target = pm.vertices as f64;
    let lv = levels.saturating_sub(1);
    let run = |h: f64| plan_of(PlanKind::Voronoi, h, lv);
    let off = |m: &Metrics| (m.vertices as f64 - target).abs() / target;
    // A first estimate from the node count's 1 / h^2 law, then a scan around it and a finer
    // one around the best: the count steps with h (a funnel's rings change one by one, each
    // at its own h), so the closest scanned value is kept.
    let start = if levels > 0 { 0.5 * h0 } else { h0 };
    let first = run(start)?;
    let h1 = start * (first.vertices as f64 / target).sqrt();
    let mut best = (start, first);
    let (mut lo, mut hi) = (0.85 * h1, 1.15 * h1);
    for _ in 0..3 {
        let step = (hi - lo) / (SCAN - 1) as f64;
        for k in 0..SCAN {
            let h = lo + step * k as f64;
            let m = run(h)?;
            if off(&m) < off(&best.1) {
                best = (h, m);
            }
        }
        (lo, hi) = (best.0 - step, best.0 + step);
    }
    let (hv, vm) = best;
    if off(&vm) > MATCH_TOLERANCE {
        return Err(format!(
            "no Voronoi plan within {:.0} % of PTQ's {} nodes \
             (closest: {} at coarse edge {hv:.2} m)",
            100.0 * MATCH_TOLERANCE,
            pm.vertices,
            vm.vertices
        ));
    }
    Ok(Comparison {
        levels,
        ptq: TopologyFigures::new("ptq", h0, levels, &pm),
        voronoi: TopologyFigures::new("voronoi", hv, lv, &vm),
    })
}
