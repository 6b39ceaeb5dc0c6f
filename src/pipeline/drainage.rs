//! Drainage: a search of the funnels' drainage controls so that they stand upright and
//! nothing overhangs after form finding (paper, "The Funnels": the difference in span
//! around a funnel leans it, and "the leaning was causing problems with drainage").
//!
//! A funnel leans by the plan vector from its ground ring's centroid to its rim's. Moving
//! the foot by that vector puts it under the rim; the rim follows the foot by a fraction
//! (the roof holds it), so the update `foot_offset += lean vector` is a fixed-point
//! iteration that converges as that fraction's powers (about 0.15 on the airport: two
//! rounds). A funnel with overhanging faces (its foot drawn in to a waist by the hoops)
//! gets its foot hoops' rest factor raised by [`HOOP_STEP`] (a compression ring). Each
//! round runs steps 1, 4-5 and 6 (plan, torso, form finding); mirrored funnels get
//! mirrored controls, so a symmetric scenario stays exactly symmetric. On the review
//! model's own plan (`topology.review_coarse_edge`) the search starts from the funnels'
//! review controls and writes them (`scenario::Funnel::review`): a run there reads those.

use glam::DVec2;
use serde::{Deserialize, Serialize};

use super::{checks, steps, PipelineError, Step};
use crate::scenario::{FootHoops, Scenario, FOOT_HOOP_REST_FACTOR, MAX_FOOT_OFFSET};

/// The rise of a foot-hoop rest factor per round.
pub const HOOP_STEP: f64 = 0.02;

/// The foot band a search gives a funnel that has none, as a share of its height.
pub const HOOP_BAND: f64 = 0.7;

/// One round of the search.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Round {
    /// The largest funnel lean after form finding, degrees.
    pub max_lean_deg: f64,
    /// Which funnel it is.
    pub worst_funnel: usize,
    /// The funnels' negative-slope area, m^2.
    pub negative_slope_area: f64,
    /// Form-finding iterations.
    pub iterations: usize,
}

/// What the search found.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// The scenario with the best round's foot offsets.
    pub scenario: Scenario,
    /// Every round, the first with the scenario's own offsets.
    pub rounds: Vec<Round>,
    /// The round kept (the smallest largest lean).
    pub best: usize,
    /// Whether the best round's largest lean is within the target.
    pub reached: bool,
}

/// Searches the drainage controls of every funnel for at most `rounds` form findings at
/// resolution `res`, until the largest lean is at most `target_deg` and no funnel face
/// overhangs; keeps the best round's controls (least overhang, then least lean) when the
/// target is not reached.
pub fn search(
    sc: &Scenario,
    res: super::Resolution,
    target_deg: f64,
    rounds: usize,
) -> Result<Search, PipelineError> {
    let refuse = |step: &'static str| move |message: String| PipelineError { step, message };
    sc.validate().map_err(|e| refuse("scenario")(e.to_string()))?;
    let (plan, _) = steps::plan(sc, res).map_err(refuse(Step::Plan.label()))?;
    let mut trial = sc.on_plan(res.coarse_edge).into_owned();
    let mut found: Vec<(Round, Scenario)> = Vec::new();
    for _ in 0..rounds.max(1) {
        let (torso, _) = steps::torso(&trial, &plan).map_err(refuse(Step::Torso.label()))?;
        let (relaxed, d) = steps::relax(&trial, &plan, &torso, None, &mut |_| {})
            .map_err(refuse(Step::Relax.label()))?;
        let report = checks::funnel_report(&trial, &torso, &relaxed.surface);
        let worst =
            (0..report.len()).max_by(|a, b| report[*a].lean_deg.total_cmp(&report[*b].lean_deg));
        let round = Round {
            max_lean_deg: worst.map_or(0.0, |k| report[k].lean_deg),
            worst_funnel: worst.unwrap_or(0),
            negative_slope_area: report.iter().map(|f| f.negative_slope_area).sum(),
            iterations: d.iterations,
        };
        let done = round.max_lean_deg <= target_deg && round.negative_slope_area == 0.0;
        found.push((round, trial.clone()));
        if done {
            break;
        }
        let lean: Vec<DVec2> = report.iter().map(|f| DVec2::from(f.lean_m)).collect();
        let overhang: Vec<bool> = report.iter().map(|f| f.negative_slope_area > 0.0).collect();
        trial = with_controls(&trial, &lean, &overhang);
    }
    let key = |r: &Round| (r.negative_slope_area, r.max_lean_deg);
    let best = (0..found.len())
        .min_by(|a, b| {
            let (ka, kb) = (key(&found[*a].0), key(&found[*b].0));
            ka.0.total_cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
        })
        .unwrap_or(0);
    let reached =
        found[best].0.max_lean_deg <= target_deg && found[best].0.negative_slope_area == 0.0;
    let scenario = stored(sc, res, &found[best].1);
    Ok(Search { scenario, rounds: found.into_iter().map(|(r, _)| r).collect(), best, reached })
}

/// `sc` with the controls `found` on the plan of `res` where a run there reads them: its
/// funnels' own, or on the review model's own plan their review controls.
fn stored(sc: &Scenario, res: super::Resolution, found: &Scenario) -> Scenario {
    if !sc.topology.is_review_plan(res.coarse_edge) {
        return found.clone();
    }
    let mut out = sc.clone();
    for (f, g) in out.funnels.iter_mut().zip(&found.funnels) {
        f.review = Some(g.drainage());
    }
    out
}

/// `sc` with each funnel's foot moved by its lean vector (clamped to the allowed range)
/// and, where it overhangs, its foot hoops' rest factor raised; a mirrored funnel takes
/// its partner's image and a funnel on the axis keeps the offset's component along it.
fn with_controls(sc: &Scenario, lean: &[DVec2], overhang: &[bool]) -> Scenario {
    let mut out = sc.clone();
    let mirror = sc.symmetry.and_then(|a| a.mirror());
    for (k, f) in sc.funnels.iter().enumerate() {
        let partner = sc.funnel_partner(k);
        if partner.is_some_and(|j| j < k) {
            continue;
        }
        let most = (MAX_FOOT_OFFSET * f.height).min(f.roof_radius - f.ground_radius - 1.0);
        let mut o = DVec2::from(f.foot_offset) + lean[k];
        if let (Some(m), Some(j)) = (mirror, partner) {
            if j == k {
                o = o.dot(m.direction) * m.direction;
            }
        }
        let o = o.clamp_length_max(most);
        let hoops = match f.foot_hoops {
            _ if !overhang[k] => f.foot_hoops,
            Some(h) => Some(FootHoops {
                rest_factor: (h.rest_factor + HOOP_STEP).min(*FOOT_HOOP_REST_FACTOR.end()),
                ..h
            }),
            None => Some(FootHoops { below: HOOP_BAND * f.height, rest_factor: 1.0 }),
        };
        out.funnels[k].foot_offset = o.to_array();
        out.funnels[k].foot_hoops = hoops;
        if let (Some(m), Some(j)) = (mirror, partner) {
            let c = DVec2::from(f.centre);
            out.funnels[j].foot_offset = (m.reflect(c + o) - m.reflect(c)).to_array();
            out.funnels[j].foot_hoops = hoops;
        }
    }
    out
}
