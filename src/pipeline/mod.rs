//! The paper's pipeline driven by one scenario: each step a function from the previous
//! stages to a named stage kept in [`Model`] for inspection, each timed and measured in the
//! [`Report`].
//!
//! 1 M_2D (PTQ with funnel openings) -> 2 M_s (standardised sides) -> 3 M_FLB (bridges at
//! the gates, inner ends on M_s) -> 4/5 M_3D + M_F (Eq. 1 heights, funnels) -> 6 M_DR (form
//! finding: reversed gravity, side pressure, pressure patches, interface and funnel feet
//! locked) -> 7 M = M_s + M_DR (welded seams, checked closed, dihedral kink measured) ->
//! 8 ODT smoothing (sides and feet fixed) -> 9 bridges re-checked against M -> 10 the
//! tetrahedral double layer at the span-dependent depth.

mod checks;
pub mod details;
pub mod drainage;
mod multigrid;
mod parts;
mod repose;
mod seams;
mod step;
pub mod steps;

use serde::{Deserialize, Serialize};
use thiserror::Error;

pub use self::checks::{face_parts, funnel_rim_check};
pub use self::details::Details;
pub use self::parts::network;
pub use self::step::{Field, Keys, Step, REPORT_FIELDS};
use self::steps::{Blended, Framed, Relaxed, Stitched};
use crate::envelope::{self, EnvelopeReport, Part};
use crate::frame::{Frame, FrameMetrics};
use crate::metrics::{metrics, Metrics, DEFAULT_BIN_TOLERANCE};
use crate::scenario::Scenario;
use crate::shape::bridge::PlacedBridge;
use crate::shape::sides::Sides;
use crate::shape::torso::Torso;
use crate::topology::ptq::Plan;
use crate::topology::Surface;

/// What a run reports as it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event {
    /// A step starts (or is taken from the previous run).
    Step(Step),
    /// Form finding has done `iteration` iterations; `residual` is the largest out-of-balance
    /// force (N) and `relative` that over the largest applied load.
    Relax {
        /// Iterations so far.
        iteration: usize,
        /// Residual, N.
        residual: f64,
        /// Residual relative to the applied load.
        relative: f64,
    },
}

/// Form-finding iterations between [`Event::Relax`] reports.
pub const RELAX_REPORT_EVERY: usize = 50;

/// Form finding assembles its area loads (gravity per area, pressures along the face
/// normals) every this many iterations, and again before it stops, so convergence is
/// judged on the loads of the final form. The loads follow a form that moves little per
/// iteration: on the airport at full level, 8 takes 768 iterations against 744 for every
/// iteration, in two thirds of the time, to the same tolerance, with the same envelope
/// figures, no ponding and no negative slope.
pub const AREA_LOAD_EVERY: usize = 8;

/// Which model to run: the review or the full one, an explicit number of PTQ levels on the
/// full model's coarse edge, or either model one PTQ level down (the studio's drag
/// previews, [`Level::preview`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// The scenario's review level, on the review coarse edge.
    Review,
    /// The scenario's full level.
    Full,
    /// An explicit number of PTQ levels.
    Levels(u32),
    /// One PTQ level below the review model (at least 0), on the review coarse edge.
    BelowReview,
    /// One PTQ level below the full model (at least 0).
    BelowFull,
}

/// A plan's resolution: the coarse edge before PTQ and the PTQ levels after it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Resolution {
    /// Coarse edge, m.
    pub coarse_edge: f64,
    /// PTQ levels.
    pub levels: u32,
}

/// The largest number of PTQ levels a run may ask for.
pub const MAX_LEVELS: u32 = 6;

impl Level {
    /// The resolution of this model of `sc`.
    pub fn resolution(self, sc: &Scenario) -> Resolution {
        let t = &sc.topology;
        let (coarse_edge, levels) = match self {
            Level::Review => (t.review_edge(), t.review_level),
            Level::Full => (t.coarse_edge, t.full_level),
            Level::Levels(k) => (t.coarse_edge, k),
            Level::BelowReview => (t.review_edge(), t.review_level.saturating_sub(1)),
            Level::BelowFull => (t.coarse_edge, t.full_level.saturating_sub(1)),
        };
        Resolution { coarse_edge, levels }
    }

    /// PTQ levels for a scenario.
    pub fn levels(self, sc: &Scenario) -> u32 {
        self.resolution(sc).levels
    }

    /// The studio's live preview of this model while a funnel is dragged: the same model
    /// one PTQ level down (a preview's preview is itself).
    pub fn preview(self) -> Level {
        match self {
            Level::Review | Level::BelowReview => Level::BelowReview,
            Level::Full | Level::BelowFull => Level::BelowFull,
            Level::Levels(k) => Level::Levels(k.saturating_sub(1)),
        }
    }
}

/// `review`, `full`, `preview:<level>` ([`Level::preview`] of `<level>`) or 0 to
/// [`MAX_LEVELS`], as the CLI's `--level` and the page's runs spell them.
impl std::str::FromStr for Level {
    type Err = String;

    fn from_str(s: &str) -> Result<Level, String> {
        let refused =
            || format!("level must be review, full, preview:LEVEL or 0 to {MAX_LEVELS}, not {s:?}");
        if let Some(of) = s.strip_prefix("preview:") {
            return of.parse::<Level>().map(Level::preview).map_err(|_| refused());
        }
        match s {
            "review" => Ok(Level::Review),
            "full" => Ok(Level::Full),
            k => k
                .parse()
                .ok()
                .filter(|k: &u32| *k <= MAX_LEVELS)
                .map(Level::Levels)
                .ok_or_else(refused),
        }
    }
}

/// A failed step, named.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("step {step}: {message}")]
pub struct PipelineError {
    /// The step that failed.
    pub step: &'static str,
    /// Why.
    pub message: String,
}

/// One step's record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Step number and name ([`Step::label`], e.g. "1 M_2D").
    pub step: String,
    /// Whether it ran (false: its inputs were unchanged and the previous run's output was
    /// kept).
    pub ran: bool,
    /// Wall time, ms.
    pub time_ms: f64,
    /// Mesh metrics of the stage's output, where it is a mesh.
    pub metrics: Option<Metrics>,
    /// Step-specific figures.
    pub details: serde_json::Value,
}

/// Per funnel after form finding.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FunnelReport {
    /// Plan centre, m.
    pub centre: [f64; 2],
    /// Angle between the funnel's axis (ground-ring centroid to rim centroid) and the
    /// vertical, degrees.
    pub lean_deg: f64,
    /// Plan direction of the lean, degrees from +x.
    pub lean_direction_deg: f64,
    /// The lean as a plan vector (rim centroid minus ground-ring centroid), m: what the
    /// drainage search moves the foot by.
    pub lean_m: [f64; 2],
    /// Area of its faces that overhang after form finding (upward normal pointing down by
    /// more than `checks::OVERHANG`): water there would not run down into the drain, m^2.
    pub negative_slope_area: f64,
}

/// The whole run's report (JSON for `--report`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// PTQ levels used.
    pub levels: u32,
    /// The coarse edge they refined, m.
    #[serde(default)]
    pub coarse_edge_m: f64,
    /// Every step in order.
    pub steps: Vec<StepReport>,
    /// Number of funnels.
    pub funnels: usize,
    /// Number of bridges.
    pub bridges: usize,
    /// Number of canopies.
    pub canopies: usize,
    /// Nodes of the double-layer frame.
    pub nodes: usize,
    /// Bars of the double-layer frame.
    pub bars: usize,
    /// Per funnel.
    pub funnel_report: Vec<FunnelReport>,
    /// Overhanging area of the form-found torso (roof and funnels), m^2.
    pub negative_slope_area: f64,
    /// The frame's metrics.
    pub frame: FrameMetrics,
    /// The largest clear span: twice the largest plan distance from a roof node to the
    /// nearest support (a funnel rim or the roof edge), m (the paper: about 130 m).
    pub max_clear_span_m: f64,
    /// Plan position of the roof node where it is largest, m.
    pub max_clear_span_at: [f64; 2],
    /// Highest point of the form-found roof, m.
    pub max_roof_height_m: f64,
    /// What an engineer must know before trusting the result: form finding that did not
    /// converge, violated clearances (the command line prints them; `--strict` fails).
    pub warnings: Vec<String>,
    /// Odd-valence interior nodes of M with their causes.
    pub odd_valence: crate::quality::OddValence,
    /// Ponding points of the smoothed roof (interior local minima of z; the funnels and
    /// the sides are not roof).
    pub ponding: crate::envelope::Ponding,
    /// Each clearance volume, checked against the frame.
    pub clearances: Vec<crate::clearance::ClearanceReport>,
    /// How smooth the cladding (the smoothed M) is: dihedral per part and per seam.
    pub envelope: EnvelopeReport,
    /// The frame's symmetry about the scenario's mirror axis (when it declares one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<crate::symmetry::SymmetryReport>,
    /// Total time, ms.
    pub total_ms: f64,
}

/// Every stage of a run.
#[derive(Clone, Debug)]
pub struct Model {
    /// Step 1: the plan topology.
    pub plan: Plan,
    /// Step 2: the standardised sides.
    pub sides: Sides,
    /// Step 3 and 9: the bridges.
    pub bridges: Vec<PlacedBridge>,
    /// Steps 4-5: roof with heights and funnels.
    pub torso: Torso,
    /// Step 6: the form-found torso.
    pub relaxed: Surface,
    /// Step 6: the relaxed network's bars and forces.
    pub relax_forces: (Vec<[u32; 2]>, Vec<f64>),
    /// Step 7: sides and torso welded.
    pub stitched: Surface,
    /// How many vertices of `stitched` come from the torso (the rest are sides).
    pub torso_vertices: usize,
    /// Each canopy's vertex range in `stitched` (and `smoothed`).
    pub canopy_ranges: Vec<std::ops::Range<usize>>,
    /// Step 8: smoothed.
    pub smoothed: Surface,
    /// Step 9: the bridges welded in; its surface is the cladding (see [`Model::cladding`]).
    pub blended: Blended,
    /// Step 10: the frame.
    pub frame: Frame,
    /// The part of every face of the cladding (by `FaceId`).
    pub face_part: Vec<Part>,
    /// Member sections, from the scenario.
    pub sections: crate::frame::Sections,
    /// The report.
    pub report: Report,
    /// Every step's details, typed (the report holds them as JSON).
    pub details: Details,
    /// Every step's cache key.
    pub keys: Keys,
}

impl Model {
    /// The cladding: M with the bridges welded in (step 9), the frame's top layer (top node
    /// i is its vertex i) and what the files and the studio show.
    pub fn cladding(&self) -> &Surface {
        &self.blended.surface
    }
}

/// Runs the pipeline; `progress` hears each step as it starts.
pub fn run(
    sc: &Scenario,
    level: Level,
    progress: &mut dyn FnMut(Event),
) -> Result<Model, PipelineError> {
    run_from(sc, level, None, progress)
}

/// A previous run to build on.
#[derive(Clone, Copy, Debug)]
pub struct Previous<'a> {
    /// Its stages: every step whose [`Keys`] entry is unchanged is taken from here.
    pub model: &'a Model,
    /// Start form finding from its form when the plan is unchanged (faster; the form then
    /// agrees with a cold run's within the tolerance, not bit for bit).
    pub warm_start: bool,
}

/// Like [`run`], building on a previous run: a step whose inputs (its [`Keys`] entry: the
/// scenario fields it reads and its upstream steps) are unchanged is not run again, its
/// output is taken from the previous run (so the result equals a cold run's, bit for bit,
/// unless form finding is warm-started). Form finding warm-starts (see [`Previous`]) when
/// the plan is unchanged (same nodes at the same plan positions, as after an edit of the
/// loads or the shape functions): it starts from the new M_3D plus the previous run's
/// form-finding displacement (relaxed - M_3D).
pub fn run_from(
    sc: &Scenario,
    level: Level,
    prev: Option<Previous<'_>>,
    progress: &mut dyn FnMut(Event),
) -> Result<Model, PipelineError> {
    let refuse = |e: String| PipelineError { step: "scenario", message: e };
    sc.validate().map_err(|e| refuse(e.to_string()))?;
    let res = level.resolution(sc);
    let sc = &*sc.on_plan(res.coarse_edge);
    let estimate = crate::budget::estimate(sc, res);
    crate::budget::DEFAULT.check(&estimate, res.levels).map_err(|e| refuse(e.to_string()))?;
    let keys = Keys::new(sc, res);
    let t0 = web_time::Instant::now();
    let mut c = Ctx { prev: prev.map(|p| p.model), keys, steps: vec![], progress };
    let warm = prev.filter(|p| p.warm_start).map(|p| p.model);
    let (plan, d_plan) =
        c.step(Step::Plan, |m| (m.plan.clone(), m.details.plan.clone()), |_| steps::plan(sc, res))?;
    let edge = d_plan.mean_edge_m;
    let (torso, d_torso) = c.step(
        Step::Torso,
        |m| (m.torso.clone(), m.details.torso.clone()),
        |_| steps::torso(sc, &plan),
    )?;
    let (sides, d_sides) = c.step(
        Step::Sides,
        |m| (m.sides.clone(), m.details.sides.clone()),
        |_| steps::sides(sc, &plan, &torso, edge),
    )?;
    let (bridges, d_bridges) = c.step(
        Step::Bridges,
        |m| (m.bridges.clone(), m.details.bridges.clone()),
        |_| steps::bridges(sc, &plan, &sides, edge),
    )?;
    let (relaxed, d_relax) = c.step(Step::Relax, reuse_relaxed, |progress| {
        steps::relax(sc, &plan, &torso, warm, progress)
    })?;
    let (stitched, d_stitch) = c.step(Step::Stitch, reuse_stitched, |_| {
        steps::stitch(sc, res, &plan, &torso, &sides, &relaxed)
    })?;
    let (smoothed, d_smooth) = c.step(
        Step::Smooth,
        |m| (m.smoothed.clone(), m.details.smooth),
        |_| steps::smooth(sc, &torso, &stitched),
    )?;
    // A previous run with the same layout (a load edit) re-poses its step 9 if it can.
    let layout = c.prev.filter(|m| m.keys.layout(Step::Blend) == keys.layout(Step::Blend));
    let (blended, d_blend) = c.step(
        Step::Blend,
        |m| (m.blended.clone(), m.details.blend.clone()),
        |_| match layout
            .and_then(|m| repose::repose_blend(sc, &plan, edge, m, &bridges, &stitched, &smoothed))
        {
            Some(out) => Ok(out),
            None => steps::blend(sc, &plan, edge, &torso, &sides, &bridges, &stitched, &smoothed),
        },
    )?;
    let (framed, d_frame) =
        c.step(Step::Frame, reuse_framed, |_| steps::frame(sc, &torso, &relaxed, edge, &blended))?;
    let details = Details {
        plan: d_plan,
        torso: d_torso,
        sides: d_sides,
        bridges: d_bridges,
        relax: d_relax,
        stitch: d_stitch,
        smooth: d_smooth,
        blend: d_blend,
        frame: d_frame,
    };
    let stages =
        Stages { plan, sides, bridges, torso, relaxed, stitched, smoothed, blended, framed };
    Ok(assemble(sc, res, stages, details, c, t0))
}

fn reuse_relaxed(m: &Model) -> (Relaxed, details::RelaxDetails) {
    let (bars, forces) = m.relax_forces.clone();
    (Relaxed { surface: m.relaxed.clone(), bars, forces }, m.details.relax.clone())
}

fn reuse_stitched(m: &Model) -> (Stitched, details::StitchDetails) {
    let st = Stitched {
        surface: m.stitched.clone(),
        torso_vertices: m.torso_vertices,
        canopies: m.canopy_ranges.clone(),
    };
    (st, m.details.stitch.clone())
}

fn reuse_framed(m: &Model) -> (Framed, details::FrameDetails) {
    let f = Framed {
        frame: m.frame.clone(),
        metrics: m.report.frame.clone(),
        face_part: m.face_part.clone(),
    };
    (f, m.details.frame.clone())
}

/// The driver's state: the previous run, the keys, the steps' records so far.
struct Ctx<'a, 'p> {
    prev: Option<&'a Model>,
    keys: Keys,
    steps: Vec<StepReport>,
    progress: &'p mut dyn FnMut(Event),
}

impl Ctx<'_, '_> {
    /// One step: announced, then taken from the previous run when its key is unchanged
    /// (`reuse`), else run (`run`, which may report form-finding progress); timed and
    /// recorded either way.
    fn step<T: Outcome, D: Serialize>(
        &mut self,
        step: Step,
        reuse: impl FnOnce(&Model) -> (T, D),
        run: impl FnOnce(&mut dyn FnMut(Event)) -> Result<(T, D), String>,
    ) -> Result<(T, D), PipelineError> {
        (self.progress)(Event::Step(step));
        let start = web_time::Instant::now();
        let kept = self.prev.filter(|m| m.keys.of(step) == self.keys.of(step));
        let (out, report) = match kept {
            Some(m) => {
                let out = reuse(m);
                (out, m.report.steps.get(step.index()).map(|r| (r.metrics.clone(), false)))
            }
            None => {
                let out = run(self.progress)
                    .map_err(|message| PipelineError { step: step.label(), message })?;
                (out, None)
            }
        };
        let (metrics, ran) = report.unwrap_or_else(|| (out.0.metrics(), true));
        self.steps.push(StepReport {
            step: step.label().into(),
            ran,
            time_ms: (web_time::Instant::now() - start).as_secs_f64() * 1e3,
            metrics,
            details: serde_json::to_value(&out.1).unwrap_or_default(),
        });
        Ok(out)
    }
}

/// A step's output: the mesh whose metrics the report gives, if it is one.
trait Outcome {
    fn mesh(&self) -> Option<&Surface> {
        None
    }
    fn metrics(&self) -> Option<Metrics> {
        self.mesh().map(|s| metrics(&s.mesh, &s.positions, DEFAULT_BIN_TOLERANCE))
    }
}

impl Outcome for Plan {
    fn mesh(&self) -> Option<&Surface> {
        Some(self.surface())
    }
}
impl Outcome for Torso {
    fn mesh(&self) -> Option<&Surface> {
        Some(&self.surface)
    }
}
impl Outcome for Sides {
    fn mesh(&self) -> Option<&Surface> {
        Some(&self.surface)
    }
}
impl Outcome for Relaxed {
    fn mesh(&self) -> Option<&Surface> {
        Some(&self.surface)
    }
}
impl Outcome for Stitched {
    fn mesh(&self) -> Option<&Surface> {
        Some(&self.surface)
    }
}
impl Outcome for Surface {
    fn mesh(&self) -> Option<&Surface> {
        Some(self)
    }
}
impl Outcome for Blended {
    fn mesh(&self) -> Option<&Surface> {
        Some(&self.surface)
    }
}
impl Outcome for Vec<PlacedBridge> {}
impl Outcome for Framed {}

/// Every step's output, for [`assemble`].
struct Stages {
    plan: Plan,
    sides: Sides,
    bridges: Vec<PlacedBridge>,
    torso: Torso,
    relaxed: Relaxed,
    stitched: Stitched,
    smoothed: Surface,
    blended: Blended,
    framed: Framed,
}

/// The model and its report (recomputed on every run: the checks read clearances and
/// other fields no step reads).
fn assemble(
    sc: &Scenario,
    res: Resolution,
    st: Stages,
    details: Details,
    c: Ctx<'_, '_>,
    t0: web_time::Instant,
) -> Model {
    let Ctx { prev, keys, steps, .. } = c;
    let frame = &st.framed.frame;
    let clearances = crate::clearance::check(&sc.clearances, frame);
    let warnings =
        checks::warnings(&details.relax, &details.stitch, &clearances, sc.relax.max_iterations);
    // The envelope's checks read steps 1 to 9 only: an unchanged step 9 (a depth edit)
    // keeps them.
    let kept = prev.filter(|m| m.keys.of(Step::Blend) == keys.of(Step::Blend));
    let e =
        kept.map_or_else(|| EnvelopeChecks::of(sc, &st), |m| EnvelopeChecks::of_report(&m.report));
    let report = Report {
        odd_valence: e.odd_valence,
        ponding: e.ponding,
        warnings,
        scenario: sc.name.clone(),
        levels: res.levels,
        coarse_edge_m: res.coarse_edge,
        steps,
        funnels: st.torso.funnels.len(),
        bridges: st.bridges.len(),
        canopies: st.stitched.canopies.len(),
        nodes: frame.nodes.len(),
        bars: frame.bars.len(),
        funnel_report: e.funnel_report,
        negative_slope_area: e.negative_slope_area,
        frame: st.framed.metrics.clone(),
        max_clear_span_m: e.max_clear_span_m,
        max_clear_span_at: e.max_clear_span_at,
        max_roof_height_m: e.max_roof_height_m,
        clearances,
        envelope: e.envelope,
        symmetry: sc
            .symmetry
            .and_then(|a| a.mirror())
            .map(|m| crate::symmetry::report(&frame.nodes, &frame.bars, &m)),
        total_ms: (web_time::Instant::now() - t0).as_secs_f64() * 1e3,
    };
    Model {
        plan: st.plan,
        sides: st.sides,
        bridges: st.bridges,
        torso: st.torso,
        relaxed: st.relaxed.surface,
        relax_forces: (st.relaxed.bars, st.relaxed.forces),
        stitched: st.stitched.surface,
        torso_vertices: st.stitched.torso_vertices,
        canopy_ranges: st.stitched.canopies,
        smoothed: st.smoothed,
        blended: st.blended,
        frame: st.framed.frame,
        face_part: st.framed.face_part,
        sections: sc.sections,
        report,
        details,
        keys,
    }
}

/// The report's checks of the envelope, steps 1 to 9 (the plan's spans, the cladding's odd
/// nodes, ponding and seams, the form's funnels and slopes): functions of step 9's inputs.
struct EnvelopeChecks {
    odd_valence: crate::quality::OddValence,
    ponding: crate::envelope::Ponding,
    funnel_report: Vec<FunnelReport>,
    negative_slope_area: f64,
    max_clear_span_m: f64,
    max_clear_span_at: [f64; 2],
    max_roof_height_m: f64,
    envelope: EnvelopeReport,
}

impl EnvelopeChecks {
    /// The checks measured on this run's stages.
    fn of(sc: &Scenario, st: &Stages) -> Self {
        let (torso, relaxed, cladding) = (&st.torso, &st.relaxed.surface, &st.blended);
        let span = checks::largest_support_distance(sc, &st.plan);
        let roof_vertices = torso.roof_vertices;
        let arches: Vec<crate::shape::sides::ArchFrame> = sc
            .arches
            .iter()
            .filter_map(|a| crate::shape::sides::ArchFrame::new(a, &st.plan.boundary, 0.0).ok())
            .collect();
        Self {
            odd_valence: checks::odd_valence_report(sc, &st.plan, torso, cladding),
            ponding: envelope::ponding(&cladding.surface, |v| v.index() < roof_vertices),
            funnel_report: checks::funnel_report(sc, torso, relaxed),
            negative_slope_area: checks::negative_area(relaxed, 0..relaxed.mesh.face_count()),
            max_clear_span_m: 2.0 * span.0,
            max_clear_span_at: span.1,
            max_roof_height_m: relaxed.positions.iter().map(|q| q.z).fold(0.0, f64::max),
            envelope: checks::envelope_report(torso, cladding, &st.framed.face_part, &arches),
        }
    }

    /// The same checks as a previous run with the same step 9 key reported them.
    fn of_report(r: &Report) -> Self {
        Self {
            odd_valence: r.odd_valence.clone(),
            ponding: r.ponding.clone(),
            funnel_report: r.funnel_report.clone(),
            negative_slope_area: r.negative_slope_area,
            max_clear_span_m: r.max_clear_span_m,
            max_clear_span_at: r.max_clear_span_at,
            max_roof_height_m: r.max_roof_height_m,
            envelope: r.envelope.clone(),
        }
    }
}
