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

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::envelope::{self, EnvelopeReport, Part, PartReport};
use crate::frame::{double_layer, frame_metrics, Frame, FrameMetrics};
use crate::geom::det;
use crate::mesh::{StableId, VertexId};
use crate::metrics::{metrics, Metrics, DEFAULT_BIN_TOLERANCE};
use crate::relax::{AreaLoads, Network, PressurePatch, Support};
use crate::scenario::Scenario;
use crate::shape::bridge::{place, template, PlacedBridge};
use crate::shape::sides::{sides, Sides};
use crate::shape::torso::{mean_edge, torso, Torso};
use crate::smooth::{Constraints, Kind};
use crate::topology::ptq::{ptq_with_holes, Plan, PlanSettings};
use crate::topology::Surface;

/// What a run reports as it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Event<'a> {
    /// A step starts (its number and name, e.g. "6 M_DR").
    Step(&'a str),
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

/// Which PTQ level to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// The scenario's review level.
    Review,
    /// The scenario's full level.
    Full,
    /// An explicit number of PTQ levels.
    Levels(u32),
}

impl Level {
    /// PTQ levels for a scenario.
    pub fn levels(self, sc: &Scenario) -> u32 {
        match self {
            Level::Review => sc.topology.review_level,
            Level::Full => sc.topology.full_level,
            Level::Levels(k) => k,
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

fn fail(step: &'static str) -> impl Fn(String) -> PipelineError {
    move |message| PipelineError { step, message }
}

/// One step's record.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepReport {
    /// Step number and name (e.g. "1 M_2D").
    pub step: String,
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
    /// Area of its faces that drained before form finding and overhang after it (upward
    /// cladding normal pointing down by more than 0.01): water there would not drain into
    /// the funnel, m^2.
    pub negative_slope_area: f64,
}

/// The whole run's report (JSON for `--report`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// Scenario name.
    pub scenario: String,
    /// PTQ levels used.
    pub levels: u32,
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
    /// Negative-slope area created by form finding over the whole torso, m^2.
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
    /// Step 7: sides and torso welded.
    pub stitched: Surface,
    /// How many vertices of `stitched` come from the torso (the rest are sides).
    pub torso_vertices: usize,
    /// Step 8: smoothed.
    pub smoothed: Surface,
    /// Step 10: the frame.
    pub frame: Frame,
    /// The part of every face of M (by `FaceId` of `smoothed`).
    pub face_part: Vec<Part>,
    /// Member sections, from the scenario.
    pub sections: crate::frame::Sections,
    /// The report.
    pub report: Report,
}

struct Clock {
    start: web_time::Instant,
    step: web_time::Instant,
}

impl Clock {
    fn lap(&mut self) -> f64 {
        let now = web_time::Instant::now();
        let ms = (now - self.step).as_secs_f64() * 1e3;
        self.step = now;
        ms
    }
}

/// Runs the pipeline; `progress` hears each step's name as it starts.
pub fn run(
    sc: &Scenario,
    level: Level,
    progress: &mut dyn FnMut(Event<'_>),
) -> Result<Model, PipelineError> {
    run_from(sc, level, None, progress)
}

/// A previous run's torso before and after form finding, to warm-start from.
#[derive(Clone, Copy, Debug)]
pub struct Warm<'a> {
    /// M_3D + M_F of the previous run.
    pub torso: &'a [DVec3],
    /// M_DR of the previous run.
    pub relaxed: &'a [DVec3],
}

/// Like [`run`], but form finding is warm-started from a previous run when the plan is
/// unchanged (same nodes at the same plan positions, as after an edit of the loads, the
/// depth or the shape functions): it starts from the new M_3D plus the previous run's
/// form-finding displacement (relaxed - M_3D), so an edit of the loads alone starts from
/// the previous form. Otherwise it starts from M_3D.
pub fn run_from(
    sc: &Scenario,
    level: Level,
    warm: Option<Warm<'_>>,
    progress: &mut dyn FnMut(Event<'_>),
) -> Result<Model, PipelineError> {
    sc.validate().map_err(|e| PipelineError { step: "scenario", message: e.to_string() })?;
    let t0 = web_time::Instant::now();
    let mut clock = Clock { start: t0, step: t0 };
    let mut steps = Vec::new();
    let levels = level.levels(sc);
    let estimate = crate::budget::estimate(sc, levels);
    crate::budget::DEFAULT
        .check(&estimate, levels)
        .map_err(|e| PipelineError { step: "scenario", message: e.to_string() })?;
    let mesh_metrics = |s: &Surface| Some(metrics(&s.mesh, &s.positions, DEFAULT_BIN_TOLERANCE));

    // 1. M_2D.
    progress(Event::Step("1 M_2D"));
    let holes: Vec<(DVec2, f64)> =
        sc.funnels.iter().map(|f| (DVec2::from(f.centre), f.roof_radius)).collect();
    let plan_settings =
        PlanSettings { coarse_edge: sc.topology.coarse_edge, levels, ..Default::default() };
    let plan = ptq_with_holes(&sc.outline, &holes, &plan_settings)
        .map_err(|e| fail("1 M_2D")(e.to_string()))?;
    let edge = mean_edge(&plan.surface().mesh, &plan.surface().positions);
    steps.push(StepReport {
        step: "1 M_2D".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(plan.surface()),
        details: serde_json::json!({ "ptq_levels": levels, "mean_edge_m": edge }),
    });

    // 4-5. M_3D + M_F (needed before the sides: the interface loop and its heights).
    progress(Event::Step("4-5 M_3D + M_F"));
    let torso = torso(sc, &plan).map_err(|e| fail("4-5 M_3D + M_F")(e.to_string()))?;
    let rim_slope = funnel_rim_check(sc, &plan, &torso);
    steps.push(StepReport {
        step: "4-5 M_3D + M_F".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(&torso.surface),
        details: serde_json::json!({ "funnels": torso.funnels.len(), "hoop_rings": torso.funnels.iter().map(|f| f.rings).collect::<Vec<_>>(), "funnel_rim": rim_slope }),
    });

    // 2. M_s.
    progress(Event::Step("2 M_s"));
    let s = sides(
        sc,
        &plan.boundary,
        &torso.surface.positions,
        &torso.interface,
        &plan.boundary_param,
        edge,
    )
    .map_err(|e| fail("2 M_s")(e.to_string()))?;
    let plate_error = plate_alignment(sc, &s);
    let openings = openings(&s);
    steps.push(StepReport {
        step: "2 M_s".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(&s.surface),
        details: serde_json::json!({ "rows": s.rows_z.len(), "columns": s.columns, "panels": s.panels, "distinct_panel_shapes": s.distinct_panels, "floor_plate_error_m": plate_error, "cap_columns": s.cap_columns.iter().filter(|c| **c).count(), "openings": openings }),
    });

    // 3. M_FLB.
    progress(Event::Step("3 M_FLB"));
    let tpl = template(&sc.bridge, edge.min(2.0 * sc.bridge.width / 3.0));
    let side_tris: Vec<[DVec3; 3]> = s
        .surface
        .mesh
        .faces()
        .map(|f| s.surface.mesh.face_vertices(f).map(|v| s.surface.positions[v.index()]))
        .collect();
    let mut bridges = Vec::new();
    for (i, g) in sc.gates.iter().enumerate() {
        let (_, param) = plan.boundary.closest(DVec2::from(*g));
        let at = plan.boundary.point_at(param);
        let t = (plan.boundary.point_at(param + 1e-4) - plan.boundary.point_at(param - 1e-4))
            .normalize();
        let axis = DVec2::new(t.y, -t.x);
        let reach = sc.bridge.length + sc.bridge.width + sc.perimeter.width + 10.0;
        let near: Vec<[DVec3; 3]> = side_tris
            .iter()
            .filter(|tri| tri[0].truncate().distance(at) < reach)
            .copied()
            .collect();
        bridges.push(
            place(&tpl, &sc.bridge, at, axis, &near)
                .map_err(|e| fail("3 M_FLB")(format!("gates[{i}]: {e}")))?,
        );
    }
    steps.push(StepReport {
        step: "3 M_FLB".into(),
        time_ms: clock.lap(),
        metrics: None,
        details: serde_json::json!({
            "bridges": bridges.len(),
            "template_nodes": tpl.local.len(),
            "template_faces": tpl.triangles.len(),
            "max_mirror_error_m": bridges.iter().map(|b| b.mirror_error).fold(0.0, f64::max),
            "max_gap_to_sides_m": bridges.iter().map(|b| b.gap).fold(0.0, f64::max),
            "min_cladding_offset_m": bridges.iter().map(|b| b.offset.min_distance).fold(f64::INFINITY, f64::min),
            "required_cladding_offset_m": sc.bridge.cladding_offset,
        }),
    });

    // 6. M_DR.
    progress(Event::Step("6 M_DR"));
    let net = network(sc, &plan, &torso);
    let settings = crate::relax::Settings {
        max_iterations: sc.relax.max_iterations,
        tolerance: 0.0,
        relative_tolerance: sc.relax.relative_tolerance,
        ..Default::default()
    };
    let mut r = crate::relax::Relaxation::new(&net, &settings)
        .map_err(|e| fail("6 M_DR")(e.to_string()))?;
    let same_plan = |w: &Warm<'_>| {
        w.torso.len() == net.nodes.len()
            && w.relaxed.len() == net.nodes.len()
            && w.torso.iter().zip(&net.nodes).all(|(a, b)| a.x == b.x && a.y == b.y)
    };
    let warm_started = match warm {
        Some(w) if same_plan(&w) => {
            let mut start: Vec<DVec3> = net
                .nodes
                .iter()
                .zip(w.torso.iter().zip(w.relaxed))
                .map(|(new, (old, relaxed))| *new + (*relaxed - *old))
                .collect();
            for sup in &net.supports {
                start[sup.node as usize] = net.nodes[sup.node as usize];
            }
            r.set_positions(&start).map_err(|e| fail("6 M_DR")(e.to_string()))?;
            true
        }
        _ => false,
    };
    // Stepped in chunks (the same iterations as one call) so the page can draw the residual.
    let mut p = r.step(0).map_err(|e| fail("6 M_DR")(e.to_string()))?;
    while !r.is_converged() && r.iterations() < settings.max_iterations {
        p = r.step(RELAX_REPORT_EVERY).map_err(|e| fail("6 M_DR")(e.to_string()))?;
        progress(Event::Relax {
            iteration: p.iteration,
            residual: p.residual,
            relative: p.relative_residual,
        });
    }
    let relaxed = Surface { mesh: torso.surface.mesh.clone(), positions: r.positions().to_vec() };
    let moved = relaxed
        .positions
        .iter()
        .zip(&torso.surface.positions)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max);
    steps.push(StepReport {
        step: "6 M_DR".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(&relaxed),
        details: serde_json::json!({ "iterations": p.iteration, "residual": p.residual, "converged": r.is_converged(), "bars": net.bars.len(), "largest_move_m": moved, "warm_start": warm_started }),
    });

    // 7. Stitching.
    progress(Event::Step("7 M"));
    // The interface band of M_DR blended into the sides' tangent plane (see `blend`).
    let mut blended = relaxed.clone();
    let band = crate::blend::blend_roof_into_sides(
        &mut blended.positions,
        torso.roof_vertices,
        &torso.interface,
        &s,
        &plan.boundary,
        sc.perimeter.blend_width,
    );
    let (stitched, torso_vertices, mut seam) = stitch(&blended, &s, &torso).map_err(fail("7 M"))?;
    seam["interface_blend"] = serde_json::to_value(&band).unwrap_or_default();
    steps.push(StepReport {
        step: "7 M = M_s + M_DR".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(&stitched),
        details: seam,
    });

    // Canopies: each its own PTQ plan at its edge height, form found with its edge fixed,
    // appended to M as separate components (framed and exported with the rest).
    let (stitched, canopy_ranges, canopy_details) =
        add_canopies(sc, levels, stitched).map_err(fail("7 M"))?;
    if let Some(step) = steps.last_mut() {
        step.details["canopies"] = canopy_details;
        step.metrics = mesh_metrics(&stitched);
    }

    // 8. ODT smoothing: sides, interface and funnel feet fixed; the rest slides on M.
    progress(Event::Step("8 ODT"));
    let mut constraints = Constraints::free(stitched.positions.len());
    for v in torso_vertices..stitched.positions.len() {
        constraints.kind[v] = Kind::Fixed;
    }
    for v in torso.interface.iter().chain(torso.funnels.iter().flat_map(|f| f.ground.iter())) {
        constraints.kind[v.index()] = Kind::Fixed;
    }
    // Canopies: their edges stay; their vertices are free like the roof's.
    for r in &canopy_ranges {
        for v in r.clone() {
            constraints.kind[v] = Kind::Free;
        }
        for lp in stitched.mesh.boundary_loops() {
            for v in lp.iter().filter(|v| r.contains(&v.index())) {
                constraints.kind[v.index()] = Kind::Fixed;
            }
        }
    }
    let (x, sp) = crate::smooth::smooth(
        &stitched.mesh,
        &stitched.positions,
        constraints,
        &sc.smooth_settings(),
    )
    .map_err(|e| fail("8 ODT")(e.to_string()))?;
    let smoothed = Surface { mesh: stitched.mesh.clone(), positions: x };
    steps.push(StepReport {
        step: "8 ODT".into(),
        time_ms: clock.lap(),
        metrics: mesh_metrics(&smoothed),
        details: serde_json::to_value(sp).unwrap_or_default(),
    });

    // 9. Blending the bridges into M: their inner ends against the final sides.
    progress(Event::Step("9 blend"));
    let reference = crate::smooth::ReferenceSurface::new(&smoothed.mesh, &smoothed.positions);
    let m = tpl.arch + 1;
    let gap = bridges
        .iter()
        .map(|b| (0..m).map(|j| reference.distance(b.surface.positions[j])).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    steps.push(StepReport { step: "9 blend M_FLB".into(), time_ms: clock.lap(), metrics: None, details: serde_json::json!({ "bridges": bridges.len(), "max_gap_to_envelope_m": gap, "note": "bridges are separate parts whose inner ends lie on M_s; M_s is not cut open" }) });

    // 10. The double layer.
    progress(Event::Step("10 frame"));
    let canopy_bounds: Vec<_> =
        sc.canopies.iter().filter_map(|c| c.outline.validate().ok()).collect();
    let depth: Vec<f64> = smoothed
        .positions
        .iter()
        .enumerate()
        .map(|(i, q)| {
            // Canopy nodes: the distance to their own edge.
            let d = match canopy_bounds.iter().zip(&canopy_ranges).find(|(_, r)| r.contains(&i)) {
                Some((b, _)) => b.closest(q.truncate()).0,
                None => support_distance(sc, &plan, q.truncate()),
            };
            sc.frame.depth_at(d)
        })
        .collect();
    let mut frame = double_layer(&smoothed, &depth).map_err(|e| fail("10 frame")(e.to_string()))?;
    // Relaxed forces on the top chords that come from the torso (matched by end nodes; the
    // torso keeps its vertex indices in M).
    let forces = r.bar_forces();
    let by_ends: std::collections::HashMap<[u32; 2], f64> =
        net.bars.iter().zip(&forces).map(|([a, b], f)| ([*a.min(b), *a.max(b)], *f)).collect();
    for (slot, ([i, j], kind)) in frame.force.iter_mut().zip(frame.bars.iter().zip(&frame.kind)) {
        if *kind == crate::frame::BarKind::TopChord {
            let key = [i.0.min(j.0), i.0.max(j.0)];
            *slot = by_ends.get(&key).copied();
        }
    }
    let fm = frame_metrics(&frame, &smoothed, DEFAULT_BIN_TOLERANCE);
    let face_part = face_parts(&torso, &smoothed, &canopy_ranges);
    steps.push(StepReport {
        step: "10 frame".into(),
        time_ms: clock.lap(),
        metrics: None,
        details: serde_json::json!({ "bars": frame.bars.len(), "nodes": frame.nodes.len() }),
    });

    let funnel_report = funnel_report(sc, &torso, &relaxed);
    let negative_slope_area = negative_area(&torso.surface, &relaxed, 0..relaxed.mesh.face_count());
    let span = largest_support_distance(sc, &plan);
    let clearances = crate::clearance::check(&sc.clearances, &frame);
    let warnings = warnings(&steps, &clearances, sc.relax.max_iterations);
    let roof_vertices = torso.roof_vertices;
    let ponding = envelope::ponding(&smoothed, |v| v.index() < roof_vertices);
    let odd_valence = odd_valence_report(sc, &plan, &torso, &smoothed);
    let report = Report {
        odd_valence,
        ponding,
        warnings,
        scenario: sc.name.clone(),
        levels,
        steps,
        funnels: torso.funnels.len(),
        bridges: bridges.len(),
        canopies: canopy_ranges.len(),
        nodes: frame.nodes.len(),
        bars: frame.bars.len(),
        funnel_report,
        negative_slope_area,
        frame: fm,
        max_clear_span_m: 2.0 * span.0,
        max_clear_span_at: span.1,
        max_roof_height_m: relaxed.positions.iter().map(|q| q.z).fold(0.0, f64::max),
        clearances,
        envelope: envelope_report(&torso, &smoothed, &face_part),
        total_ms: (web_time::Instant::now() - clock.start).as_secs_f64() * 1e3,
    };
    Ok(Model {
        plan,
        sides: s,
        bridges,
        torso,
        relaxed,
        stitched,
        torso_vertices,
        smoothed,
        frame,
        face_part,
        sections: sc.sections,
        report,
    })
}

/// The part of every face of M (faces: roof, funnels, sides, then the canopies, whose
/// vertices start at the first canopy range).
pub fn face_parts(torso: &Torso, m: &Surface, canopies: &[std::ops::Range<usize>]) -> Vec<Part> {
    let torso_faces = torso.surface.mesh.face_count();
    let canopy_start = canopies.first().map_or(m.positions.len(), |r| r.start);
    m.mesh
        .faces()
        .map(|f| match f.index() {
            i if i < torso.roof_faces => Part::Roof,
            i if i < torso_faces => Part::Funnel,
            _ if m.mesh.face_vertices(f)[0].index() < canopy_start => Part::Side,
            _ => Part::Canopy,
        })
        .collect()
}

/// The envelope's smoothness on M (faces: roof, funnels, sides, then the canopies): the
/// dihedral across every edge, per part (the funnel feet, below a quarter of the funnel's
/// height, on their own) and across the seams between sides and roof and at the funnel rims.
fn envelope_report(torso: &Torso, m: &Surface, face_part: &[Part]) -> EnvelopeReport {
    let d = envelope::dihedral_deg(m);
    let is_foot = |f: crate::mesh::FaceId| {
        torso.funnels.iter().filter(|fp| fp.faces.contains(&f.index())).any(|fp| {
            let rim = m.positions[fp.rim[0].index()].z;
            m.mesh.face_vertices(f).iter().all(|v| m.positions[v.index()].z < 0.25 * rim)
        })
    };
    let mut parts = Vec::new();
    let names = [(Part::Roof, "roof"), (Part::Funnel, "funnels"), (Part::Side, "sides")];
    for (kind, name) in names.into_iter().chain([(Part::Canopy, "canopies")]) {
        let in_part = move |f: crate::mesh::FaceId| face_part[f.index()] == kind;
        let faces = m.mesh.faces().filter(|f| in_part(*f)).count();
        let dihedral = envelope::dihedral_stats(m, &d, envelope::part_edges(m, &in_part));
        parts.push(PartReport { name: name.into(), faces, dihedral });
    }
    let faces = m.mesh.faces().filter(|f| is_foot(*f)).count();
    let dihedral = envelope::dihedral_stats(m, &d, envelope::part_edges(m, &is_foot));
    parts.push(PartReport { name: "funnel feet".into(), faces, dihedral });
    let rims: Vec<[VertexId; 2]> =
        torso.funnels.iter().flat_map(|f| envelope::loop_pairs(&f.rim)).collect();
    let seams = vec![
        envelope::seam_report("sides/roof", m, &d, &envelope::loop_pairs(&torso.interface)),
        envelope::seam_report("roof/funnel rims", m, &d, &rims),
    ];
    EnvelopeReport {
        components: envelope::components(m),
        dihedral: envelope::dihedral_stats(m, &d, m.mesh.edges()),
        parts,
        seams,
    }
}

/// Builds, relaxes and appends the scenario's canopies to `m`; returns the grown surface,
/// each canopy's vertex range and a report.
fn add_canopies(
    sc: &Scenario,
    levels: u32,
    m: Surface,
) -> Result<(Surface, Vec<std::ops::Range<usize>>, serde_json::Value), String> {
    if sc.canopies.is_empty() {
        return Ok((m, vec![], serde_json::json!([])));
    }
    let mut positions = m.positions.clone();
    let mut tris = m.mesh.triangles();
    let mut v_uid = m.mesh.vertex_uids().to_vec();
    let mut f_uid = m.mesh.face_uids().to_vec();
    let mut ranges = Vec::new();
    let mut details = Vec::new();
    for (i, c) in sc.canopies.iter().enumerate() {
        let settings =
            PlanSettings { coarse_edge: sc.topology.coarse_edge, levels, ..Default::default() };
        let plan = crate::topology::ptq::ptq(&c.outline, &settings)
            .map_err(|e| format!("canopies[{i}]: {e}"))?;
        let s = plan.surface();
        let x: Vec<DVec3> = s.positions.iter().map(|p| DVec3::new(p.x, p.y, c.height)).collect();
        let bars = s.mesh.edge_list();
        let faces = s.mesh.triangles();
        // The span is the short side of the canopy's plan box.
        let (lo, hi) =
            s.positions.iter().fold(
                (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
                |(a, b), p| (a.min(p.truncate()), b.max(p.truncate())),
            );
        let span = (hi - lo).min_element();
        let supports = s
            .mesh
            .boundary_loops()
            .into_iter()
            .flatten()
            .map(|v| Support { node: v.0, axes: [true; 3] })
            .collect();
        // A flat start has no rest-length memory to keep: force density chosen so the
        // membrane tension (about q sqrt 3 on a triangulated net) lifts the canopy by about
        // span / 10 under the load: T = p span^2 / (8 f).
        let q = sc.loads.gravity * span * span / (8.0 * (span / 10.0) * 3f64.sqrt());
        let rest = vec![0.0; bars.len()];
        let net = surface_network(
            x.clone(),
            bars,
            rest,
            0.0,
            q,
            supports,
            faces,
            sc.loads.gravity,
            vec![],
        );
        let settings = crate::relax::Settings {
            max_iterations: sc.relax.max_iterations,
            tolerance: 0.0,
            relative_tolerance: sc.relax.relative_tolerance,
            ..Default::default()
        };
        let (r, p) =
            crate::relax::relax(&net, &settings).map_err(|e| format!("canopies[{i}]: {e}"))?;
        let base = positions.len() as u32;
        positions.extend_from_slice(r.positions());
        tris.extend(s.mesh.triangles().iter().map(|t| t.map(|k| k + base)));
        let next_v = v_uid.iter().map(|u| u.0).max().map_or(0, |m| m + 1);
        v_uid.extend((0..x.len() as u64).map(|k| StableId(next_v + k)));
        let next_f = f_uid.iter().map(|u| u.0).max().map_or(0, |m| m + 1);
        f_uid.extend((0..s.mesh.face_count() as u64).map(|k| StableId(next_f + k)));
        ranges.push(base as usize..positions.len());
        let rise = r.positions().iter().map(|q| q.z - c.height).fold(0.0, f64::max);
        details.push(serde_json::json!({ "nodes": x.len(), "faces": s.mesh.face_count(), "rise_m": rise, "iterations": p.iteration, "converged": r.is_converged() }));
    }
    let mesh = crate::mesh::Mesh::from_triangles_with_ids(positions.len(), &tris, v_uid, f_uid)
        .map_err(|e| e.to_string())?;
    Ok((Surface { mesh, positions }, ranges, serde_json::Value::Array(details)))
}

/// Form finding (the torso's and each canopy's) that stopped at its cap before reaching
/// its tolerance, and clearances the frame breaks.
fn warnings(
    steps: &[StepReport],
    clearances: &[crate::clearance::ClearanceReport],
    cap: usize,
) -> Vec<String> {
    let mut out = Vec::new();
    let unconverged = |d: &serde_json::Value| d["converged"] == false;
    if let Some(d) = steps.iter().find(|s| s.step.starts_with('6')).map(|s| &s.details) {
        if unconverged(d) {
            out.push(format!(
                "form finding did not converge: residual {} N after {} iterations (the cap, \
                 relax.max_iterations = {cap})",
                d["residual"], d["iterations"]
            ));
        }
    }
    let canopies = steps.iter().find(|s| s.step.starts_with('7')).map(|s| &s.details["canopies"]);
    for (i, c) in canopies.and_then(|c| c.as_array()).into_iter().flatten().enumerate() {
        if unconverged(c) {
            out.push(format!(
                "canopies[{i}]: form finding did not converge in {} iterations",
                c["iterations"]
            ));
        }
    }
    for c in clearances.iter().filter(|c| c.violations > 0) {
        out.push(format!(
            "clearance {:?}: {} of {} nodes inside, the deepest {:.3} m at ({:.1}, {:.1}, {:.1})",
            c.name, c.violations, c.nodes_inside, c.max_intrusion_m, c.at[0], c.at[1], c.at[2]
        ));
    }
    out
}

/// Odd valence on M by cause: funnel vertices and rims are hoop transitions, interface
/// nodes part boundaries, roof nodes that were coarse-mesh vertices coarse irregulars.
fn odd_valence_report(
    sc: &Scenario,
    plan: &Plan,
    torso: &Torso,
    m: &Surface,
) -> crate::quality::OddValence {
    use crate::quality::Part;
    let coarse = plan.levels.first().map_or(0, |l| l.positions.len());
    let mut seam = vec![false; m.positions.len()];
    for v in &torso.interface {
        seam[v.index()] = true;
    }
    let part = |v: VertexId| {
        let i = v.index();
        if torso.funnels.iter().any(|f| f.vertices.contains(&i))
            || plan.hole_of.get(i).is_some_and(|h| h.is_some())
        {
            Part::Funnel
        } else if seam[i] {
            Part::Seam
        } else if i < coarse {
            Part::CoarseRoof
        } else if i < torso.roof_vertices {
            Part::Roof
        } else {
            Part::Other
        }
    };
    let funnels: Vec<(DVec2, f64)> =
        sc.funnels.iter().map(|f| (DVec2::from(f.centre), f.roof_radius)).collect();
    crate::quality::odd_valence(m, part, &funnels)
}

/// The largest [`support_distance`] over the plan's nodes, and where.
fn largest_support_distance(sc: &Scenario, plan: &Plan) -> (f64, [f64; 2]) {
    plan.surface().positions.iter().fold((0.0, [0.0; 2]), |best, p| {
        let d = support_distance(sc, plan, p.truncate());
        if d > best.0 {
            (d, p.truncate().to_array())
        } else {
            best
        }
    })
}

/// The plan distance from q to the nearest support: the edge or a funnel rim.
fn support_distance(sc: &Scenario, plan: &Plan, q: DVec2) -> f64 {
    let edge = plan.boundary.closest(q).0;
    sc.funnels
        .iter()
        .map(|f| (q.distance(DVec2::from(f.centre)) - f.roof_radius).max(0.0))
        .fold(edge, f64::min)
}

/// A bar network over a surface's edges with one stiffness model for all bars, supports,
/// and area loads (reversed gravity plus pressure patches) on `faces`.
#[allow(clippy::too_many_arguments)]
fn surface_network(
    nodes: Vec<DVec3>,
    bars: Vec<[u32; 2]>,
    rest_length: Vec<f64>,
    stiffness: f64,
    force_density: f64,
    supports: Vec<Support>,
    faces: Vec<[u32; 3]>,
    gravity: f64,
    patches: Vec<PressurePatch>,
) -> Network {
    let (m, n) = (bars.len(), nodes.len());
    Network {
        nodes,
        rest_length,
        stiffness: vec![stiffness; m],
        force_density: vec![force_density; m],
        prestress: vec![0.0; m],
        bars,
        supports,
        anchors: vec![],
        sliding: vec![],
        constraint_geometry: vec![],
        loads: vec![DVec3::ZERO; n],
        area_loads: Some(AreaLoads { faces, gravity: [0.0, 0.0, gravity], pressure: 0.0, patches }),
    }
}

/// The relaxation model of M_3D + M_F: springs with rest length rest_factor * L_3D,
/// interface and funnel feet fixed, reversed gravity, side pressure on the band next to the
/// edge and the scenario's pressure patches (roof faces by centroid).
pub fn network(sc: &Scenario, plan: &Plan, torso: &Torso) -> Network {
    let s = &torso.surface;
    let bars: Vec<[u32; 2]> = s.mesh.edge_list();
    let rest_length = bars
        .iter()
        .map(|[a, b]| {
            sc.relax.rest_factor * s.positions[*a as usize].distance(s.positions[*b as usize])
        })
        .collect();
    let mut supports: Vec<Support> =
        torso.interface.iter().map(|v| Support { node: v.0, axes: [true; 3] }).collect();
    for f in &torso.funnels {
        supports.extend(f.ground.iter().map(|v| Support { node: v.0, axes: [true; 3] }));
    }
    let faces = s.mesh.triangles();
    let centroid =
        |t: &[u32; 3]| t.iter().map(|i| s.positions[*i as usize].truncate()).sum::<DVec2>() / 3.0;
    let band: Vec<u32> = (0..torso.roof_faces as u32)
        .filter(|f| plan.boundary.closest(centroid(&faces[*f as usize])).0 < sc.loads.side_band)
        .collect();
    let mut patches = vec![PressurePatch { faces: band, pressure: sc.loads.side_pressure }];
    for p in &sc.loads.patches {
        let c = DVec2::from(p.centre);
        patches.push(PressurePatch {
            faces: (0..torso.roof_faces as u32)
                .filter(|f| centroid(&faces[*f as usize]).distance(c) < p.radius)
                .collect(),
            pressure: p.pressure,
        });
    }
    surface_network(
        s.positions.clone(),
        bars,
        rest_length,
        sc.relax.stiffness,
        0.0,
        supports,
        faces,
        sc.loads.gravity,
        patches,
    )
}

/// Welds M_s onto M_DR and checks the seams: every interface edge must have a face on each
/// side, and the largest dihedral kink across them is measured.
/// Welds the sides onto a torso surface (torso vertices keep their indices and ids).
fn weld_parts(dr: &Surface, s: &Sides) -> Result<Surface, String> {
    let n = dr.positions.len();
    let mut positions = dr.positions.clone();
    positions.extend_from_slice(&s.surface.positions);
    let mut tris = dr.mesh.triangles();
    tris.extend(s.surface.mesh.triangles().iter().map(|t| t.map(|i| i + n as u32)));
    let welded = crate::mesh::weld::weld(&positions, &tris, 1e-6);
    if welded.map[..n].iter().enumerate().any(|(i, m)| *m as usize != i) {
        return Err("two torso nodes coincide".into());
    }
    let mut v_uid: Vec<StableId> = dr.mesh.vertex_uids().to_vec();
    let next = v_uid.iter().map(|u| u.0).max().map_or(0, |m| m + 1);
    v_uid.extend((0..(welded.positions.len() - n) as u64).map(|k| StableId(next + k)));
    let mut f_uid: Vec<StableId> = dr.mesh.face_uids().to_vec();
    let next_f = f_uid.iter().map(|u| u.0).max().map_or(0, |m| m + 1);
    f_uid.extend((0..s.surface.mesh.face_count() as u64).map(|k| StableId(next_f + k)));
    let mesh = crate::mesh::Mesh::from_triangles_with_ids(
        welded.positions.len(),
        &welded.triangles,
        v_uid,
        f_uid,
    )
    .map_err(|e| e.to_string())?;
    let m = Surface { mesh, positions: welded.positions };
    Ok(m)
}

/// Seam edges (consecutive interface nodes): how many are open, and the dihedral angle
/// across each closed one, degrees.
fn seam_kinks(m: &Surface, torso: &Torso) -> (usize, Vec<f64>) {
    let mut open = 0;
    let mut kinks = Vec::new();
    let k = torso.interface.len();
    for i in 0..k {
        let (a, b) = (torso.interface[i], torso.interface[(i + 1) % k]);
        let Some(h) = m.mesh.outgoing(a).find(|h| m.mesh.head(*h) == b) else {
            open += 1;
            continue;
        };
        match (m.mesh.face(h), m.mesh.face(h.twin())) {
            (Some(f), Some(g)) => {
                kinks.push(det::angle_between(face_normal(m, f), face_normal(m, g)).to_degrees())
            }
            _ => open += 1,
        }
    }
    (open, kinks)
}

fn stitch(
    dr: &Surface,
    s: &Sides,
    torso: &Torso,
) -> Result<(Surface, usize, serde_json::Value), String> {
    let n = dr.positions.len();
    let m = weld_parts(dr, s)?;
    let merged = dr.positions.len() + s.surface.positions.len() - m.positions.len();

    let (open, kinks) = seam_kinks(&m, torso);
    if open > 0 {
        return Err(format!("{open} seam edges left open"));
    }
    // For scale: the same dihedral across M_s's own row edges (the faceting of the smooth
    // profile between rows); a seam kink near it means the seam is as smooth as the parts
    // it joins. And the seam before form finding, where z_p's P1 makes it tangent.
    let before = weld_parts(&torso.surface, s)?;
    let (_, before_kinks) = seam_kinks(&before, torso);
    let before_mean = before_kinks.iter().sum::<f64>() / before_kinks.len().max(1) as f64;
    let before_max = before_kinks.iter().copied().fold(0.0, f64::max);
    let sm = &s.surface;
    let side_kinks: Vec<f64> = sm
        .mesh
        .edges()
        .filter(|e| {
            let [a, b] = sm.mesh.edge_vertices(*e);
            !sm.mesh.is_boundary_edge(*e)
                && (sm.positions[a.index()].z - sm.positions[b.index()].z).abs() < 1e-9
        })
        .map(|e| {
            let h = e.halfedge();
            let (f, g) =
                (sm.mesh.face(h).expect("interior"), sm.mesh.face(h.twin()).expect("interior"));
            det::angle_between(face_normal(sm, f), face_normal(sm, g)).to_degrees()
        })
        .collect();
    let side_mean = side_kinks.iter().sum::<f64>() / side_kinks.len().max(1) as f64;
    let side_max = side_kinks.iter().copied().fold(0.0, f64::max);
    let loops = m.mesh.boundary_loops().len();
    let max = kinks.iter().copied().fold(0.0, f64::max);
    let mean = kinks.iter().sum::<f64>() / kinks.len().max(1) as f64;
    Ok((
        m,
        n,
        serde_json::json!({ "welded_nodes": merged, "seam_edges": kinks.len(), "open_seam_edges": open, "boundary_loops": loops, "max_seam_kink_deg": max, "mean_seam_kink_deg": mean, "sides_row_max_kink_deg": side_max, "sides_row_mean_kink_deg": side_mean, "mean_seam_kink_before_relaxation_deg": before_mean, "max_seam_kink_before_relaxation_deg": before_max }),
    ))
}

fn face_normal(s: &Surface, f: crate::mesh::FaceId) -> DVec3 {
    let [a, b, c] = s.mesh.face_vertices(f).map(|v| s.positions[v.index()]);
    (b - a).cross(c - a).normalize_or_zero()
}

/// The openings of the ground line as built: each run of ground nodes off the ground,
/// with the plan distance between the grounded nodes either side (the clear span), the
/// highest point (the crown) and where it is.
fn openings(s: &Sides) -> serde_json::Value {
    let x = &s.surface.positions;
    let g: Vec<DVec3> = s.ground.iter().map(|v| x[v.index()]).collect();
    let n = g.len();
    let Some(start) = (0..n).find(|i| g[*i].z <= 1e-9) else { return serde_json::json!([]) };
    let mut out = Vec::new();
    let mut k = 0;
    while k < n {
        let i = (start + k) % n;
        if g[i].z <= 1e-9 {
            k += 1;
            continue;
        }
        let from = (i + n - 1) % n;
        let mut crown = g[i];
        while g[(start + k) % n].z > 1e-9 {
            crown = if g[(start + k) % n].z > crown.z { g[(start + k) % n] } else { crown };
            k += 1;
        }
        let to = (start + k) % n;
        out.push(serde_json::json!({
            "span_m": g[from].truncate().distance(g[to].truncate()),
            "crown_m": crown.z,
            "at": [crown.x, crown.y],
        }));
    }
    serde_json::Value::Array(out)
}

/// Largest |z - plate| over nodes meant to lie on a floor plate.
fn plate_alignment(sc: &Scenario, s: &Sides) -> f64 {
    let mut worst: f64 = 0.0;
    for plate in &sc.perimeter.floor_plates {
        let Some(r) = s.rows_z.iter().position(|z| (z - plate).abs() < 1e-9) else {
            return f64::INFINITY;
        };
        for j in (0..s.columns).filter(|j| !s.lifted[r * s.columns + j]) {
            worst = worst.max((s.surface.positions[r * s.columns + j].z - plate).abs());
        }
    }
    worst
}

/// Before relaxation, per the paper's funnel conditions: the wall's angle to the ground at
/// the foot (90 = perpendicular) and to the horizontal at the rim (0 = tangent to a level
/// roof), each from a quadratic through the three end rings (exact for the profile to
/// second order), and the radial slope of the roof (Eq. 1) just outside the rim.
pub fn funnel_rim_check(sc: &Scenario, plan: &Plan, t: &Torso) -> serde_json::Value {
    let x = &t.surface.positions;
    let (mut foot_min, mut wall_max, mut roof_max): (f64, f64, f64) = (90.0, 0.0, 0.0);
    for (k, f) in t.funnels.iter().enumerate() {
        let c = DVec2::from(sc.funnels[k].centre);
        // (radius, height) of each ring: rim, then the funnel's rings in order.
        let mut rings = vec![(x[f.rim[0].index()].truncate().distance(c), x[f.rim[0].index()].z)];
        let mut start = f.vertices.start;
        for &n in &f.ring_sizes[1..] {
            let p = x[start];
            rings.push((p.truncate().distance(c), p.z));
            start += n;
        }
        let m = rings.len();
        // d rho / dz at the foot from rings m-1, m-2, m-3 (rho as a quadratic in z).
        let slope_at = |pts: [(f64, f64); 3], at: f64| {
            let [(x0, y0), (x1, y1), (x2, y2)] = pts;
            // Derivative of the Lagrange interpolant at `at`.
            y0 * ((at - x1) + (at - x2)) / ((x0 - x1) * (x0 - x2))
                + y1 * ((at - x0) + (at - x2)) / ((x1 - x0) * (x1 - x2))
                + y2 * ((at - x0) + (at - x1)) / ((x2 - x0) * (x2 - x1))
        };
        let foot = [rings[m - 1], rings[m - 2], rings[m - 3]].map(|(r, z)| (z, r));
        let drho_dz = slope_at(foot, rings[m - 1].1);
        foot_min = foot_min.min(libm::atan2(1.0, drho_dz.abs()).to_degrees());
        let top = [rings[0], rings[1], rings[2]];
        let dz_drho = slope_at(top, rings[0].0);
        wall_max = wall_max.max(libm::atan(dz_drho.abs()).to_degrees());
        // Roof: Eq. 1 along radial lines from the rim, 0.25 m out.
        let r_t = sc.funnels[k].roof_radius;
        for i in 0..16 {
            let d = det::from_angle(std::f64::consts::TAU * i as f64 / 16.0);
            let q0 = c + d * (r_t + 0.25);
            let q1 = c + d * (r_t + 0.5);
            let z0 = crate::shape::torso::eq1(
                sc,
                &crate::shape::torso::terms(sc, &plan.boundary, q0),
                &t.drop,
            );
            let z1 = crate::shape::torso::eq1(
                sc,
                &crate::shape::torso::terms(sc, &plan.boundary, q1),
                &t.drop,
            );
            roof_max = roof_max.max(libm::atan(((z1 - z0) / 0.25).abs()).to_degrees());
        }
    }
    serde_json::json!({ "foot_angle_to_ground_min_deg": foot_min, "wall_slope_at_rim_max_deg": wall_max, "roof_slope_at_rim_max_deg": roof_max })
}

fn funnel_report(sc: &Scenario, t: &Torso, relaxed: &Surface) -> Vec<FunnelReport> {
    let x = &relaxed.positions;
    t.funnels
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let mean =
                |vs: &[VertexId]| vs.iter().map(|v| x[v.index()]).sum::<DVec3>() / vs.len() as f64;
            let axis = mean(&f.rim) - mean(&f.ground);
            let lean = libm::atan2(axis.truncate().length(), axis.z).to_degrees();
            let dir = det::to_angle(axis.truncate()).to_degrees();
            FunnelReport {
                centre: sc.funnels[k].centre,
                lean_deg: lean,
                lean_direction_deg: dir,
                negative_slope_area: negative_area(&t.surface, relaxed, f.faces.clone()),
            }
        })
        .collect()
}

/// Area of the faces in `faces` that drained before form finding (upward normal) and
/// overhang after it (normal pointing down by more than 0.01): the negative slope the
/// funnels' lean creates.
fn negative_area(before: &Surface, after: &Surface, faces: std::ops::Range<usize>) -> f64 {
    let normal = |s: &Surface, f: usize| {
        let [a, b, c] =
            s.mesh.face_vertices(crate::mesh::FaceId::new(f)).map(|v| s.positions[v.index()]);
        (b - a).cross(c - a)
    };
    faces
        .map(|f| {
            let (n0, n1) = (normal(before, f), normal(after, f));
            if n0.z >= 0.0 && n1.z < -0.01 * n1.length() {
                0.5 * n1.length()
            } else {
                0.0
            }
        })
        .sum()
}
