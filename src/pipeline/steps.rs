//! One function per step: typed inputs (the scenario and the upstream stages it reads, as
//! declared in [`Step::reads`](super::Step::reads)), a typed output with its details, and
//! a message on failure (the driver names the step).

use std::ops::Range;

use glam::{DVec2, DVec3};

use super::details::*;
use super::{checks, parts, seams, Event, Model, Resolution, RELAX_REPORT_EVERY};
use crate::frame::{double_layer_measured, frame_metrics_measured, BarKind, Frame, FrameMetrics};
use crate::metrics::DEFAULT_BIN_TOLERANCE;
use crate::scenario::Scenario;
use crate::shape::bridge::{place, template, PlacedBridge, Template};
use crate::shape::sides::Sides;
use crate::shape::torso::{mean_edge, Torso};
use crate::smooth::{Constraints, Kind};
use crate::topology::ptq::{ptq_mirrored, Plan, PlanSettings};
use crate::topology::Surface;

/// Step 6's output: the form-found torso and the relaxed force of every network bar.
#[derive(Clone, Debug)]
pub struct Relaxed {
    /// M_DR.
    pub surface: Surface,
    /// The network's bars (the torso's edges).
    pub bars: Vec<[u32; 2]>,
    /// Their relaxed forces, N.
    pub forces: Vec<f64>,
}

/// Step 7's output.
#[derive(Clone, Debug)]
pub struct Stitched {
    /// M = M_s + M_DR, then the canopies.
    pub surface: Surface,
    /// How many vertices come from the torso (they keep their indices).
    pub torso_vertices: usize,
    /// Each canopy's vertex range.
    pub canopies: Vec<Range<usize>>,
}

/// Step 10's output.
#[derive(Clone, Debug)]
pub struct Framed {
    /// The double layer.
    pub frame: Frame,
    /// Its metrics.
    pub metrics: FrameMetrics,
    /// The part of every face of M.
    pub face_part: Vec<crate::envelope::Part>,
}

/// Step 1: M_2D by PTQ (from a lattice or, `topology.kind = voronoi`, rings around the
/// funnels) with the funnels' roof circles as openings.
pub fn plan(sc: &Scenario, res: Resolution) -> Result<(Plan, PlanDetails), String> {
    let holes: Vec<(DVec2, f64)> =
        sc.funnels.iter().map(|f| (DVec2::from(f.centre), f.roof_radius)).collect();
    let settings = PlanSettings {
        coarse_edge: res.coarse_edge,
        levels: res.levels,
        kind: sc.topology.kind,
        outline_spacing: sc.topology.outline_spacing,
        ..Default::default()
    };
    let mirror = sc.symmetry.and_then(|a| a.mirror());
    let plan =
        ptq_mirrored(&sc.outline, &holes, &settings, mirror.as_ref()).map_err(|e| e.to_string())?;
    let mean_edge_m = mean_edge(&plan.surface().mesh, &plan.surface().positions);
    Ok((plan, PlanDetails { ptq_levels: res.levels, mean_edge_m }))
}

/// Steps 4-5: heights by Eq. 1 and the funnels.
pub fn torso(sc: &Scenario, plan: &Plan) -> Result<(Torso, TorsoDetails), String> {
    let form = crate::shape::torso::RoofForm::of(sc);
    let torso = crate::shape::torso::torso(form, plan).map_err(|e| e.to_string())?;
    let details = TorsoDetails {
        funnels: torso.funnels.len(),
        hoop_rings: torso.funnels.iter().map(|f| f.rings).collect(),
        funnel_rim: checks::funnel_rim_check(sc, plan, &torso),
    };
    Ok((torso, details))
}

/// Step 2: the standardised sides on the interface loop.
pub fn sides(
    sc: &Scenario,
    plan: &Plan,
    torso: &Torso,
    edge: f64,
) -> Result<(Sides, SidesDetails), String> {
    let spec = crate::shape::sides::SidesSpec {
        perimeter: &sc.perimeter,
        arches: &sc.arches,
        top: sc.shape.z_p.p[0],
    };
    let s = crate::shape::sides::sides(
        spec,
        &plan.boundary,
        &torso.surface.positions,
        &torso.interface,
        &plan.boundary_param,
        edge,
    )
    .map_err(|e| e.to_string())?;
    let details = SidesDetails {
        rows: s.rows_z.len(),
        columns: s.columns,
        panels: s.panels,
        distinct_panel_shapes: s.distinct_panels,
        floor_plate_error_m: checks::plate_alignment(&sc.perimeter.floor_plates, &s),
        cap_columns: s.cap_columns.iter().filter(|c| **c).count(),
        openings: checks::openings(&s),
    };
    Ok((s, details))
}

/// The bridge template at the plan's edge length (steps 3, 9 and 10).
pub(super) fn bridge_template(sc: &Scenario, edge: f64) -> Template {
    template(&sc.bridge, edge)
}

/// Step 3: the template placed at every gate, its inner section on M_s.
pub fn bridges(
    sc: &Scenario,
    plan: &Plan,
    s: &Sides,
    edge: f64,
) -> Result<(Vec<PlacedBridge>, BridgeDetails), String> {
    let tpl = bridge_template(sc, edge);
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
            place(&tpl, &sc.bridge, at, axis, &near).map_err(|e| format!("gates[{i}]: {e}"))?,
        );
    }
    let offsets = bridges.iter().map(|b| b.offset.min_distance);
    let details = BridgeDetails {
        bridges: bridges.len(),
        template_nodes: tpl.local.len(),
        template_faces: tpl.triangles.len(),
        max_mirror_error_m: bridges.iter().map(|b| b.mirror_error).fold(0.0, f64::max),
        max_gap_to_sides_m: bridges.iter().map(|b| b.gap).fold(0.0, f64::max),
        min_cladding_offset_m: offsets.reduce(f64::min),
        required_cladding_offset_m: sc.bridge.cladding_offset,
        gates: bridges.iter().map(|b| [b.gate.x, b.gate.y, b.axis.x, b.axis.y]).collect(),
    };
    Ok((bridges, details))
}

/// The start of form finding from a previous run with the same plan (same nodes at the same
/// plan positions): the new M_3D plus the previous run's displacement (relaxed - M_3D),
/// supports where the new network puts them.
fn warm_start(net: &crate::relax::Network, prev: &Model) -> Option<Vec<DVec3>> {
    let (torso, relaxed) = (&prev.torso.surface.positions, &prev.relaxed.positions);
    let same_plan = torso.len() == net.nodes.len()
        && relaxed.len() == net.nodes.len()
        && torso.iter().zip(&net.nodes).all(|(a, b)| a.x == b.x && a.y == b.y);
    if !same_plan {
        return None;
    }
    let mut start: Vec<DVec3> = net
        .nodes
        .iter()
        .zip(torso.iter().zip(relaxed))
        .map(|(new, (old, relaxed))| *new + (*relaxed - *old))
        .collect();
    for sup in &net.supports {
        start[sup.node as usize] = net.nodes[sup.node as usize];
    }
    Some(start)
}

/// Step 6's solver settings: the scenario's iteration cap and relative tolerance, area
/// loads assembled every [`super::AREA_LOAD_EVERY`] iterations.
pub fn relax_settings(sc: &Scenario) -> crate::relax::Settings {
    crate::relax::Settings {
        max_iterations: sc.relax.max_iterations,
        tolerance: 0.0,
        relative_tolerance: sc.relax.relative_tolerance,
        area_load_every: super::AREA_LOAD_EVERY,
        ..Default::default()
    }
}

/// Step 6: M_DR by dynamic relaxation (Barnes 1999), stepped in chunks so the page can draw
/// the residual; warm-started from `warm` when its plan is this one, else by multigrid over
/// the plan's coarser levels when the network is large ([`super::multigrid`]).
pub fn relax(
    sc: &Scenario,
    plan: &Plan,
    torso: &Torso,
    warm: Option<&Model>,
    progress: &mut dyn FnMut(Event),
) -> Result<(Relaxed, RelaxDetails), String> {
    let net = parts::network(sc, plan, torso);
    let settings = relax_settings(sc);
    let err = |e: crate::relax::RelaxError| e.to_string();
    let mut r = crate::relax::Relaxation::new(&net, &settings).map_err(err)?;
    let start = warm.and_then(|m| warm_start(&net, m));
    if let Some(x) = &start {
        r.set_positions(x).map_err(err)?;
    }
    let coarse = if start.is_none() && net.nodes.len() >= super::multigrid::MULTIGRID_MIN_NODES {
        super::multigrid::coarse_levels(sc, plan, torso, &settings)?
    } else {
        vec![]
    };
    let (r, p, cycles, coarse_iterations) = if coarse.is_empty() {
        let mut p = r.step(0).map_err(err)?;
        while !r.is_converged() && r.iterations() < settings.max_iterations {
            p = r.step(RELAX_REPORT_EVERY).map_err(err)?;
            let (iteration, residual, relative) = (p.iteration, p.residual, p.relative_residual);
            progress(Event::Relax { iteration, residual, relative });
        }
        (r, p, 0, vec![])
    } else {
        let s =
            super::multigrid::solve(r, coarse, settings.max_iterations, progress).map_err(err)?;
        (s.fine, s.progress, s.cycles, s.coarse_iterations)
    };
    let surface = Surface { mesh: torso.surface.mesh.clone(), positions: r.positions().to_vec() };
    let moved = surface
        .positions
        .iter()
        .zip(&torso.surface.positions)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max);
    let details = RelaxDetails {
        iterations: p.iteration,
        residual: p.residual,
        converged: r.is_converged(),
        bars: net.bars.len(),
        largest_move_m: moved,
        warm_start: start.is_some(),
        multigrid_cycles: cycles,
        coarse_iterations,
    };
    Ok((Relaxed { surface, forces: r.bar_forces(), bars: net.bars }, details))
}

/// Step 7: the interface band blended into the sides, the sides welded on, the seams
/// checked, then the canopies (each its own PTQ plan, form-found with its edge fixed)
/// appended as separate components.
pub fn stitch(
    sc: &Scenario,
    res: Resolution,
    plan: &Plan,
    torso: &Torso,
    s: &Sides,
    relaxed: &Relaxed,
) -> Result<(Stitched, StitchDetails), String> {
    let mut blended = relaxed.surface.clone();
    let band = crate::blend::blend_roof_into_sides(
        &mut blended.positions,
        torso.roof_vertices,
        &torso.interface,
        s,
        &plan.boundary,
        sc.perimeter.blend_width,
    );
    let (m, torso_vertices, mut details) = seams::stitch(&blended, s, torso)?;
    details.interface_blend = band;
    let (surface, canopies) = parts::add_canopies(sc, res, m)?;
    details.canopies = canopies.details;
    Ok((Stitched { surface, torso_vertices, canopies: canopies.ranges }, details))
}

/// Step 8: ODT smoothing (Chen and Xu 2004) with the sides, the interface, the funnel feet
/// and the canopies' edges fixed; the rest slides on M.
pub fn smooth(
    sc: &Scenario,
    torso: &Torso,
    st: &Stitched,
) -> Result<(Surface, Option<crate::smooth::SmoothProgress>), String> {
    let m = &st.surface;
    let mut constraints = Constraints::free(m.positions.len());
    for v in st.torso_vertices..m.positions.len() {
        constraints.kind[v] = Kind::Fixed;
    }
    for v in torso.interface.iter().chain(torso.funnels.iter().flat_map(|f| f.ground.iter())) {
        constraints.kind[v.index()] = Kind::Fixed;
    }
    for r in &st.canopies {
        for v in r.clone() {
            constraints.kind[v] = Kind::Free;
        }
    }
    for v in m.mesh.boundary_loops().iter().flatten() {
        if st.canopies.iter().any(|r| r.contains(&v.index())) {
            constraints.kind[v.index()] = Kind::Fixed;
        }
    }
    if let Some(axis) = sc.symmetry.and_then(|a| a.mirror()) {
        constraints.slide_on_axis(&m.mesh, &m.positions, &axis);
    }
    let (x, p) = crate::smooth::smooth(&m.mesh, &m.positions, constraints, &sc.smooth_settings())
        .map_err(|e| e.to_string())?;
    Ok((Surface { mesh: m.mesh.clone(), positions: x }, Some(p)))
}

/// Step 9's output: M with the bridges welded in, the cladding the frame is built on.
#[derive(Clone, Debug)]
pub struct Blended {
    /// The cladding: torso, sides (cut open at the gates), canopies, then the bridges.
    pub surface: Surface,
    /// Each canopy's vertex range.
    pub canopies: Vec<Range<usize>>,
    /// Each bridge's vertex range (template nodes, then the opening's lip).
    pub bridges: Vec<Range<usize>>,
    /// Faces of the bridges.
    pub bridge_faces: Vec<usize>,
    /// The bridge/sides seams (each fillet's wall ring).
    pub seams: Vec<[crate::mesh::VertexId; 2]>,
    /// Faces of the transition zones (re-triangulated around the openings).
    pub transition_faces: Vec<usize>,
    /// The transition zones' nodes that step 9 smooths (sliding on M_s).
    pub transition_nodes: Vec<crate::mesh::VertexId>,
    /// Per vertex, the plan distance the frame's depth rule reads (see
    /// [`support_distances`]): computed here, so an edit of the depth rule re-runs step 10
    /// without it.
    pub support_m: Vec<f64>,
    /// Whether this is the previous run's step 9 re-posed on a new M (see
    /// [`super::repose`]) rather than welded afresh; the geometry is the same either way.
    pub reposed: bool,
}

/// Step 9: every bridge welded into M (`blend::weld`), then the transition zones between
/// a bridge's wall ring and the sides' rows smoothed by ODT (as in step 8), their nodes
/// sliding on M_s while the bridges and the rest of M stay locked.
#[allow(clippy::too_many_arguments)]
pub fn blend(
    sc: &Scenario,
    plan: &Plan,
    edge: f64,
    torso: &Torso,
    s: &Sides,
    bridges: &[PlacedBridge],
    st: &Stitched,
    smoothed: &Surface,
) -> Result<(Blended, BlendDetails), String> {
    let tpl = bridge_template(sc, edge);
    let gap = wall_gap(&tpl, bridges, smoothed, edge);
    let w = crate::blend::weld::weld_bridges(
        smoothed,
        st.torso_vertices,
        &torso.interface,
        s,
        bridges,
        &tpl,
        &sc.bridge,
        edge,
        sc.symmetry.and_then(|a| a.mirror()).as_ref(),
    )
    .map_err(|e| e.to_string())?;
    let n = w.surface.positions.len();
    let mut constraints = Constraints::free(n);
    constraints.kind.iter_mut().for_each(|k| *k = Kind::Fixed);
    constraints.meshes.push(
        s.surface
            .mesh
            .faces()
            .map(|f| s.surface.mesh.face_vertices(f).map(|v| s.surface.positions[v.index()]))
            .collect(),
    );
    for v in &w.transition {
        constraints.kind[v.index()] = Kind::Mesh(0);
    }
    let (x, p) = crate::smooth::smooth(
        &w.surface.mesh,
        &w.surface.positions,
        constraints,
        &sc.smooth_settings(),
    )
    .map_err(|e| e.to_string())?;
    let canopies: Vec<Range<usize>> =
        st.canopies.iter().map(|r| r.start - w.dropped..r.end - w.dropped).collect();
    let details = BlendDetails {
        bridges: bridges.len(),
        max_gap_to_envelope_m: gap,
        transition_nodes: w.transition.len(),
        transition_faces: w.transition_faces.len(),
        side_nodes_removed: w.dropped,
        transition_largest_move_m: p.max_move,
        bridge_depth_m: sc.bridge.tube_depth(),
    };
    let support_m = support_distances(sc, plan, &x, &canopies);
    let surface = Surface { mesh: w.surface.mesh, positions: x };
    let out = Blended {
        surface,
        canopies,
        bridges: w.bridges,
        bridge_faces: w.bridge_faces,
        seams: w.seams,
        transition_faces: w.transition_faces,
        transition_nodes: w.transition,
        support_m,
        reposed: false,
    };
    Ok((out, details))
}

/// The largest distance of a bridge's wall ring (its inner section) from the smoothed M,
/// before the weld.
pub(super) fn wall_gap(
    tpl: &Template,
    bridges: &[PlacedBridge],
    smoothed: &Surface,
    edge: f64,
) -> f64 {
    let faces = crate::frame::offset::triangle_tree(&smoothed.mesh, &smoothed.positions);
    bridges
        .iter()
        .flat_map(|b| &b.surface.positions[..tpl.arch + 1])
        .map(|p| faces.distance(*p, edge))
        .fold(0.0, f64::max)
}

/// Per cladding vertex at `x`, the plan distance the depth rule reads: to the nearest
/// support (a funnel rim or the roof edge), or for a canopy's nodes (`canopies`, vertex
/// ranges) to their own canopy's edge.
fn support_distances(
    sc: &Scenario,
    plan: &Plan,
    x: &[DVec3],
    canopies: &[Range<usize>],
) -> Vec<f64> {
    support_distances_of(sc, plan, canopies, x.iter().copied().enumerate())
}

/// [`support_distances`] of the vertices `at` (index, position) only.
pub(super) fn support_distances_of(
    sc: &Scenario,
    plan: &Plan,
    canopies: &[Range<usize>],
    at: impl Iterator<Item = (usize, DVec3)>,
) -> Vec<f64> {
    let canopy_bounds: Vec<_> =
        sc.canopies.iter().filter_map(|c| c.outline.validate().ok()).collect();
    at.map(|(i, q)| match canopy_bounds.iter().zip(canopies).find(|(_, r)| r.contains(&i)) {
        Some((c, _)) => c.closest(q.truncate()).0,
        None => checks::support_distance(sc, plan, q.truncate()),
    })
    .collect()
}

/// The double layer's depth at every vertex of the cladding: the span-dependent rule at
/// its support distance (step 9's [`Blended::support_m`]); on a bridge at most its deck's
/// depth ([`deck_depth`](crate::scenario::Bridge::deck_depth)), graded along the fillet
/// down to the tube's ([`tube_depth`](crate::scenario::Bridge::tube_depth)).
fn depths(sc: &Scenario, tpl: &Template, b: &Blended) -> Vec<f64> {
    let mut depth: Vec<f64> = b.support_m.iter().map(|d| sc.frame.depth_at(*d)).collect();
    let tube = sc.bridge.tube_depth();
    let deck = sc.bridge.deck_depth();
    for r in &b.bridges {
        for (k, d) in depth[r.clone()].iter_mut().enumerate() {
            *d = d.min(deck);
            if k < tpl.local.len() {
                let s = tpl.fillet_fraction(k);
                *d += s * s * (3.0 - 2.0 * s) * (tube.min(*d) - *d);
            }
        }
    }
    depth
}

/// The relaxed forces on the frame's top chords that come from the torso, matched by end
/// nodes (the torso keeps its vertex indices in M).
fn top_chord_forces(frame: &mut Frame, relaxed: &Relaxed) {
    let by_ends: rustc_hash::FxHashMap<[u32; 2], f64> = relaxed
        .bars
        .iter()
        .zip(&relaxed.forces)
        .map(|([a, b], f)| ([*a.min(b), *a.max(b)], *f))
        .collect();
    for (slot, ([i, j], kind)) in frame.force.iter_mut().zip(frame.bars.iter().zip(&frame.kind)) {
        if *kind == BarKind::TopChord {
            *slot = by_ends.get(&[i.0.min(j.0), i.0.max(j.0)]).copied();
        }
    }
}

/// Step 10: the double layer on the cladding (see [`depths`]), with the relaxed forces on
/// the top chords that come from the torso (matched by end nodes: the torso keeps its
/// vertex indices in M).
pub fn frame(
    sc: &Scenario,
    torso: &Torso,
    relaxed: &Relaxed,
    edge: f64,
    b: &Blended,
) -> Result<(Framed, FrameDetails), String> {
    let depth = depths(sc, &bridge_template(sc, edge), b);
    // A bridge stands on its floor deck (not clad): its layers are not checked against the
    // facade below the deck, which the deck separates them from.
    let mut on_bridge = vec![false; b.surface.mesh.face_count()];
    for f in &b.bridge_faces {
        on_bridge[*f] = true;
    }
    let m = &b.surface;
    let below_deck = |f: crate::mesh::FaceId| {
        m.mesh.face_vertices(f).iter().all(|v| m.positions[v.index()].z <= sc.bridge.floor + 1e-9)
    };
    let apart = |f: crate::mesh::FaceId, g: crate::mesh::FaceId| {
        let (a, b) = (on_bridge[f.index()], on_bridge[g.index()]);
        (a && !b && below_deck(g)) || (b && !a && below_deck(f))
    };
    // The cladding's triangle grid (a fifth of the full level's peak memory) is gone
    // before the layers' arrays are taken, the forces by end nodes before the metrics'.
    let tree = crate::frame::offset::triangle_tree(&m.mesh, &m.positions);
    let (mut frame, bottom_depth) =
        double_layer_measured(m, tree, &depth, &apart).map_err(|e| e.to_string())?;
    top_chord_forces(&mut frame, relaxed);
    let metrics = frame_metrics_measured(&frame, &bottom_depth, DEFAULT_BIN_TOLERANCE);
    let face_part = checks::face_parts(torso, b);
    let details = FrameDetails { bars: frame.bars.len(), nodes: frame.nodes.len() };
    Ok((Framed { frame, metrics, face_part }, details))
}
