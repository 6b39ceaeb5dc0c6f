//! Coarse-to-fine relaxation through the PTQ hierarchy: relax the coarsest network, carry
//! its form to the next level with `LevelRecord::prolong` (coarse nodes keep their place,
//! edge-midpoint nodes start at the midpoint of their coarse edge), relax again, and so on.
//! Long-wavelength error, which dynamic relaxation removes slowly (its iteration count grows
//! with the number of nodes across the net), is removed on the cheap coarse levels, so the
//! fine level only irons out the short wavelengths.

use glam::DVec3;

use super::{Progress, RelaxError, Relaxation, Settings};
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
/// relaxation as the smoother (Brandt 1977). Nested iteration gives the start (each level
/// from the prolonged coarser solution); each V-cycle then, on level l:
/// relaxes `pre_smooth` steps; injects the positions into level l - 1 (coarse nodes are the
/// first nodes of the fine level), adds there the load tau = R r_l - r_(l-1)(inject x_l)
/// (R = P^T, the transpose of linear prolongation, r the residuals), recurses, and corrects
/// x_l += P (x_(l-1) - inject x_l); relaxes `post_smooth` steps. Dynamic relaxation alone
/// needs O(nodes across) iterations; the cycles remove smooth error on the coarse levels.
pub struct Multigrid {
    levels: Vec<Relaxation>,
    records: Vec<LevelRecord>,
    settings: MultigridSettings,
    cycles: usize,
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
        let mut solvers = Vec::with_capacity(levels.len());
        for net in &levels[..levels.len() - 1] {
            solvers.push(Relaxation::new(net, coarse)?);
        }
        let mut top = nested.relaxation;
        top.set_max_iterations(fine.max_iterations);
        solvers.push(top);
        Ok(Self {
            levels: solvers,
            records: records.to_vec(),
            settings: settings.clone(),
            cycles: 0,
        })
    }

    /// The finest level's solver.
    pub fn finest(&self) -> &Relaxation {
        self.levels.last().expect("at least one level")
    }

    /// V-cycles done.
    pub fn cycles(&self) -> usize {
        self.cycles
    }

    /// Runs one V-cycle; returns the finest level's progress after it.
    pub fn cycle(&mut self) -> Result<Progress, RelaxError> {
        let top = self.levels.len() - 1;
        vcycle(&mut self.levels, &self.records, &self.settings, top)?;
        self.cycles += 1;
        let fine = &mut self.levels[top];
        let (max_r, _) = {
            let r = fine.residual();
            (r.iter().map(|v| v.length()).fold(0.0, f64::max), ())
        };
        let mut p = fine.progress();
        p.residual = max_r;
        Ok(p)
    }
}

fn vcycle(
    levels: &mut [Relaxation],
    records: &[LevelRecord],
    settings: &MultigridSettings,
    l: usize,
) -> Result<(), RelaxError> {
    if l == 0 {
        let n = settings.coarsest_iterations;
        let r = &mut levels[0];
        r.set_max_iterations(r.iterations() + n);
        r.step(n)?;
        return Ok(());
    }
    let pre = settings.pre_smooth;
    {
        let r = &mut levels[l];
        r.set_max_iterations(r.iterations() + pre);
        r.step(pre)?;
    }
    let rec = &records[l - 1];
    let nc = rec.coarse_vertices;
    let x_fine: Vec<DVec3> = levels[l].positions().to_vec();
    let r_fine: Vec<DVec3> = levels[l].residual().to_vec();
    // R r_l: each coarse node takes its own residual and half of each child midpoint's.
    let mut restricted = r_fine[..nc].to_vec();
    for (e, &[a, b]) in rec.edge_parents.iter().enumerate() {
        let half = r_fine[nc + e] * 0.5;
        restricted[a.index()] += half;
        restricted[b.index()] += half;
    }
    let x0: Vec<DVec3> = x_fine[..nc].to_vec();
    let coarse = &mut levels[l - 1];
    coarse.set_extra_loads(&[])?;
    coarse.set_positions(&x0)?;
    let r0: Vec<DVec3> = coarse.residual().to_vec();
    let tau: Vec<DVec3> = restricted.iter().zip(&r0).map(|(a, b)| *a - *b).collect();
    coarse.set_extra_loads(&tau)?;
    vcycle(levels, records, settings, l - 1)?;
    let delta: Vec<DVec3> =
        levels[l - 1].positions().iter().zip(&x0).map(|(x, y)| *x - *y).collect();
    let mut correction = rec.prolong(&delta);
    levels[l].mask_supported(&mut correction);
    let corrected: Vec<DVec3> = x_fine.iter().zip(&correction).map(|(x, d)| *x + *d).collect();
    let post = settings.post_smooth;
    let r = &mut levels[l];
    r.set_positions(&corrected)?;
    r.set_max_iterations(r.iterations() + post);
    r.step(post)?;
    Ok(())
}
