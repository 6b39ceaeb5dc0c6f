//! Step 6 by multigrid (`relax::Fas`): the same scenario's plan and torso one and two PTQ
//! levels down are the coarse levels of the form-finding network. Used for a cold run of a
//! large network (a warm start is already near its form, and a small net converges in few
//! iterations anyway); the finest level's own settings judge convergence, so the form is
//! converged to the same tolerance as by single-level relaxation.

use super::Event;
use crate::relax::{
    CoarseLevel, Fas, MultigridSettings, Network, Progress, Relaxation, Row, Settings, Transfer,
};
use crate::scenario::Scenario;
use crate::shape::torso::Torso;
use crate::topology::ptq::Plan;

/// Form finding goes multigrid from this many network nodes up (a cold run; the airport's
/// full level has 74,436, its review level 4,842).
pub const MULTIGRID_MIN_NODES: usize = 40_000;

/// Coarse levels below the network's own, as far as the plan's PTQ levels reach.
pub const MULTIGRID_COARSE_LEVELS: u32 = 2;

/// V-cycles before the finest level carries on alone (should the cycles stall).
pub const MAX_CYCLES: usize = 200;

/// Step 6's V-cycle: eight steps of smoothing before and after the coarse correction on
/// each level (each pair of transfers between levels that are not nested costs about as
/// much as a few fine steps) and 40 steps on the coarsest. (No nested iteration: the torso
/// is the start.) On the airport's full level 8 and 8 converge in 5 cycles and 84 fine
/// iterations, step 6 in about 0.70 s against 0.80 at 4 and 4 (10 cycles, 79 fine
/// iterations; four alternated rounds); 6 and 6 take 7 cycles, 2 and 2 take 33.
pub const CYCLE: MultigridSettings = MultigridSettings {
    pre_smooth: 8,
    post_smooth: 8,
    coarsest_iterations: 40,
    nested_relative_tolerance: 0.0,
};

/// How the multigrid solve went, for step 6's details.
pub struct Solved {
    /// The finest level's solver at the end.
    pub fine: Relaxation,
    /// Its last progress.
    pub progress: Progress,
    /// V-cycles run.
    pub cycles: usize,
    /// Iterations on each coarse level, next coarser first.
    pub coarse_iterations: Vec<usize>,
}

/// The coarse levels of the network of `plan` and `torso` (next coarser first): each
/// level's plan one PTQ level fewer ([`Plan::coarser`], what step 1 builds at that level),
/// its torso and network built as steps 4-5 and 6 build them, with transfers both ways by
/// the plans' shared topology for the roof and by nearest triangle of M_3D for the funnels.
pub fn coarse_levels(
    sc: &Scenario,
    plan: &Plan,
    torso: &Torso,
    settings: &Settings,
) -> Result<Vec<CoarseLevel>, String> {
    let coarse_settings = Settings {
        max_iterations: usize::MAX,
        tolerance: 0.0,
        relative_tolerance: 0.0,
        ..settings.clone()
    };
    let axis = sc.symmetry.and_then(|a| a.mirror());
    let outer = plan;
    let mut levels = Vec::new();
    let form = crate::shape::torso::RoofForm::of(sc);
    let mut finer = (torso.surface.clone(), torso.roof_vertices);
    let below = plan.records.len() as u32;
    for k in 1..=MULTIGRID_COARSE_LEVELS.min(below) {
        let plan = plan.coarser(k);
        // Step 4-5's torso, without the rim check its report adds.
        let coarse = crate::shape::torso::torso(form, &plan).map_err(|e| e.to_string())?;
        let net: Network = super::parts::network(sc, &plan, &coarse);
        let solver = Relaxation::new(&net, &coarse_settings).map_err(|e| e.to_string())?;
        let s = &coarse.surface;
        let (mesh, x) = (&s.mesh, &s.positions);
        // Nested plans share their records: this level's to the finer one is the plan's.
        let record = &outer.records[(below - k) as usize];
        let (fine, fine_roof) = &finer;
        let (up_rows, down_rows) = level_rows(*fine_roof, coarse.roof_vertices, record);
        let a = axis.as_ref();
        let up = Transfer::known_or_nearest(&fine.positions, mesh, x, a, &up_rows);
        let down = Transfer::known_or_nearest(x, &fine.mesh, &fine.positions, a, &down_rows);
        levels.push(CoarseLevel { solver, up, down });
        finer = (coarse.surface, coarse.roof_vertices);
    }
    Ok(levels)
}

/// The transfers' rows the plan's topology gives (see [`Transfer::known_or_nearest`]), up
/// (a finer node from the coarser level) and down: roof vertex i of a level is its plan's
/// vertex i, and one PTQ level up a coarse plan's vertices keep their index while an
/// edge's midpoint takes the mean of its ends (`record`, coarse to finer,
/// [`Transfer::prolongation`] and [`Transfer::injection`]); the funnel nodes, each level's
/// own hoops, are searched for.
fn level_rows(
    fine_roof: usize,
    coarse_roof: usize,
    rec: &crate::topology::ptq::LevelRecord,
) -> (impl Fn(usize) -> Option<Row> + '_, impl Fn(usize) -> Option<Row>) {
    let roof = move |v: u32| ((v as usize) < coarse_roof).then_some(v);
    let up = move |i: usize| {
        if i >= fine_roof {
            return None;
        }
        let nc = rec.coarse_vertices;
        if i < nc {
            return roof(i as u32).map(Row::Node);
        }
        let [a, b] = rec.edge_parents.get(i - nc)?;
        Some(Row::Midpoint(roof(a.index() as u32)?, roof(b.index() as u32)?))
    };
    let down = move |i: usize| (i < coarse_roof).then_some(Row::Node(i as u32));
    (up, down)
}

/// V-cycles of `fine` over `coarse` until the finest level converges or reaches its
/// iteration cap (single-level steps after [`MAX_CYCLES`]), reporting each cycle.
pub fn solve(
    fine: Relaxation,
    coarse: Vec<CoarseLevel>,
    max_iterations: usize,
    progress: &mut dyn FnMut(Event),
) -> Result<Solved, crate::relax::RelaxError> {
    let mut fas = Fas::new(fine, coarse, CYCLE);
    let mut p = fas.fine.step(0)?;
    while !fas.fine.is_converged() && fas.fine.iterations() < max_iterations {
        p = if fas.cycles() < MAX_CYCLES {
            fas.cycle()?
        } else {
            fas.fine.step(super::RELAX_REPORT_EVERY)?
        };
        let (iteration, residual, relative) = (p.iteration, p.residual, p.relative_residual);
        progress(Event::Relax { iteration, residual, relative });
    }
    let (cycles, coarse_iterations) = (fas.cycles(), fas.coarse_iterations());
    Ok(Solved { fine: fas.fine, progress: p, cycles, coarse_iterations })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pipeline::{steps, Level, Resolution};

    /// On the small scenario's full level, multigrid converges to the tolerance of the
    /// single-level relaxation, to the same form within a few millimetres, in a fraction of
    /// its fine iterations.
    #[test]
    fn multigrid_finds_the_single_level_form_in_fewer_fine_iterations() {
        let sc = crate::scenario::small();
        let res = Level::Full.resolution(&sc);
        let (plan, _) = steps::plan(&sc, res).unwrap();
        let (torso, _) = steps::torso(&sc, &plan).unwrap();
        let net = super::super::parts::network(&sc, &plan, &torso);
        let settings = steps::relax_settings(&sc);
        let mut single = Relaxation::new(&net, &settings).unwrap();
        single.step(settings.max_iterations).unwrap();
        assert!(single.is_converged());
        let coarse = coarse_levels(&sc, &plan, &torso, &settings).unwrap();
        assert_eq!(coarse.len() as u32, MULTIGRID_COARSE_LEVELS.min(res.levels));
        // Each coarse plan is the one step 1 builds at its level.
        let below = Resolution { levels: res.levels - 1, ..res };
        assert_eq!(plan.coarser(1), steps::plan(&sc, below).unwrap().0);
        let fine = Relaxation::new(&net, &settings).unwrap();
        let mut events = 0;
        let s = solve(fine, coarse, settings.max_iterations, &mut |_| events += 1).unwrap();
        assert!(s.fine.is_converged() && s.cycles > 0 && events > 0);
        assert!(s.progress.relative_residual <= sc.relax.relative_tolerance);
        let apart = single
            .positions()
            .iter()
            .zip(s.fine.positions())
            .map(|(a, b)| a.distance(*b))
            .fold(0.0, f64::max);
        assert!(apart < 0.01, "multigrid form {apart} m from the single-level one");
        let (fine_its, single_its) = (s.fine.iterations(), single.iterations());
        assert!(2 * fine_its < single_its, "{fine_its} fine iterations against {single_its}");
    }
}
