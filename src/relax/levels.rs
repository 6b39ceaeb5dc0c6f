//! Coarse-to-fine relaxation through the PTQ hierarchy: relax the coarsest network, carry
//! its form to the next level with `LevelRecord::prolong` (coarse nodes keep their place,
//! edge-midpoint nodes start at the midpoint of their coarse edge), relax again, and so on.
//! Long-wavelength error, which dynamic relaxation removes slowly (its iteration count grows
//! with the number of nodes across the net), is removed on the cheap coarse levels, so the
//! fine level only irons out the short wavelengths.

use glam::DVec3;

use super::{CoarseLevel, Fas, Progress, RelaxError, Relaxation, Settings, Transfer};
use crate::relax::Network;
use crate::topology::ptq::LevelRecord;

/// The result of [`relax_levels`]: the fine solver (to keep stepping or read) and the
/// progress at the end of each level, coarsest first.
pub struct LevelsResult {
    /// The finest level's relaxation.
    pub relaxation: Relaxation,
    /// One progress record per level.
    pub per_level: Vec<Progress>,
}

/// Relaxes `levels` (coarsest first, `records[i]` mapping level i to i + 1) coarse to
/// fine. Coarse levels stop at `coarse.relative_tolerance` / `coarse.tolerance`; the finest
/// level uses `fine`. Supported axes keep the fine network's own start coordinates.
pub fn relax_levels(
    levels: &[Network],
    records: &[LevelRecord],
    coarse: &Settings,
    fine: &Settings,
) -> Result<LevelsResult, RelaxError> {
    if levels.is_empty() || records.len() + 1 != levels.len() {
        return Err(RelaxError::Setting("levels", "one more network than hierarchy records"));
    }
    for (i, rec) in records.iter().enumerate() {
        let want = rec.coarse_vertices + rec.edge_parents.len();
        if levels[i].nodes.len() != rec.coarse_vertices || levels[i + 1].nodes.len() != want {
            return Err(RelaxError::Setting(
                "levels",
                "node counts do not match the hierarchy records",
            ));
        }
    }
    let last = levels.len() - 1;
    let mut per_level = Vec::with_capacity(levels.len());
    let mut carried: Option<Vec<DVec3>> = None;
    for (i, net) in levels.iter().enumerate() {
        let settings = if i == last { fine } else { coarse };
        let mut r = Relaxation::new(net, settings)?;
        if let Some(start) = carried.take() {
            // Keep the fine network's own coordinates on supported axes.
            let mut start = start;
            for s in &net.supports {
                for (axis, held) in s.axes.iter().enumerate() {
                    if *held {
                        start[s.node as usize][axis] = net.nodes[s.node as usize][axis];
                    }
                }
            }
            r.set_positions(&start)?;
        }
        let p = r.step(settings.max_iterations)?;
        per_level.push(p);
        if i == last {
            return Ok(LevelsResult { relaxation: r, per_level });
        }
        carried = Some(records[i].prolong(r.positions()));
    }
    unreachable!("the loop returns at the last level")
}

/// Settings of [`Multigrid`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct MultigridSettings {
    /// Relaxation iterations before the coarse correction, on every level but the coarsest.
    pub pre_smooth: usize,
    /// Relaxation iterations after it.
    pub post_smooth: usize,
    /// Iteration cap on the coarsest level per cycle (it stops earlier at its tolerance).
    pub coarsest_iterations: usize,
    /// Relative residual to which nested iteration relaxes each coarse level for the start.
    pub nested_relative_tolerance: f64,
}

impl Default for MultigridSettings {
    fn default() -> Self {
        Self {
            pre_smooth: 8,
            post_smooth: 8,
            coarsest_iterations: 2_000,
            nested_relative_tolerance: 1e-2,
        }
    }
}

/// A full-approximation-scheme (FAS) multigrid solver over the PTQ hierarchy, with dynamic
/// relaxation as the smoother (Brandt 1977): nested iteration gives the start (each level
/// from the prolonged coarser solution), then [`Fas`] V-cycles with the transfers of nested
/// levels (injection down, since coarse nodes are the first nodes of the fine level; linear
/// prolongation up, its transpose restricting the residual). Dynamic relaxation alone
/// needs O(nodes across) iterations; the cycles remove smooth error on the coarse levels.
pub struct Multigrid {
    fas: Fas,
}

impl Multigrid {
    /// Builds one solver per level (coarse levels with `coarse`, the finest with `fine`) and
    /// runs nested iteration up to the finest level.
    pub fn new(
        levels: &[Network],
        records: &[LevelRecord],
        coarse: &Settings,
        fine: &Settings,
        settings: &MultigridSettings,
    ) -> Result<Self, RelaxError> {
        // Nested iteration only needs a rough start on each level: the cycles do the rest.
        let fine_start = Settings { max_iterations: 0, ..fine.clone() };
        let rough = Settings {
            relative_tolerance: coarse.relative_tolerance.max(settings.nested_relative_tolerance),
            ..coarse.clone()
        };
        let nested = relax_levels(levels, records, &rough, &fine_start)?;
        let mut below = Vec::with_capacity(records.len());
        for (net, rec) in levels.iter().zip(records).rev() {
            let solver = Relaxation::new(net, coarse)?;
            let (up, down) = (Transfer::prolongation(rec), Transfer::injection(rec));
            below.push(CoarseLevel { solver, up, down });
        }
        let mut top = nested.relaxation;
        top.set_max_iterations(fine.max_iterations);
        Ok(Self { fas: Fas::new(top, below, settings.clone()) })
    }

    /// The finest level's solver.
    pub fn finest(&self) -> &Relaxation {
        &self.fas.fine
    }

    /// V-cycles done.
    pub fn cycles(&self) -> usize {
        self.fas.cycles()
    }

    /// Runs one V-cycle; returns the finest level's progress after it.
    pub fn cycle(&mut self) -> Result<Progress, RelaxError> {
        self.fas.cycle()
    }
}
