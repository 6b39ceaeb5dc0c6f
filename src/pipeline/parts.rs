//! The relaxation networks: the torso's (step 6) and each canopy's, which step 7 builds,
//! form-finds and appends to M.

use std::ops::Range;

use glam::{DVec2, DVec3};

use super::details::CanopyDetails;
use super::Resolution;
use crate::mesh::StableId;
use crate::relax::{AreaLoads, Network, PressurePatch, Support};
use crate::scenario::Scenario;
use crate::shape::torso::Torso;
use crate::topology::ptq::{Plan, PlanSettings};
use crate::topology::Surface;

/// The canopies appended to M.
#[derive(Clone, Debug, Default)]
pub struct Canopies {
    /// Each canopy's vertex range.
    pub ranges: Vec<Range<usize>>,
    /// Each canopy's figures.
    pub details: Vec<CanopyDetails>,
}

/// Builds, relaxes and appends the scenario's canopies to `m`; returns the grown surface,
/// each canopy's vertex range and a report.
pub fn add_canopies(
    sc: &Scenario,
    res: Resolution,
    m: Surface,
) -> Result<(Surface, Canopies), String> {
    if sc.canopies.is_empty() {
        return Ok((m, Canopies::default()));
    }
    let mut positions = m.positions.clone();
    let mut tris = m.mesh.triangles();
    let mut v_uid = m.mesh.vertex_uids().to_vec();
    let mut f_uid = m.mesh.face_uids().to_vec();
    let mut ranges = Vec::new();
    let mut details = Vec::new();
    for (i, c) in sc.canopies.iter().enumerate() {
        let plan = canopy_plan(sc, c, res).map_err(|e| format!("canopies[{i}]: {e}"))?;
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
        StableId::append_fresh(&mut v_uid, x.len());
        StableId::append_fresh(&mut f_uid, s.mesh.face_count());
        ranges.push(base as usize..positions.len());
        let rise = r.positions().iter().map(|q| q.z - c.height).fold(0.0, f64::max);
        details.push(CanopyDetails {
            nodes: x.len(),
            faces: s.mesh.face_count(),
            rise_m: rise,
            iterations: p.iteration,
            converged: r.is_converged(),
        });
    }
    let mesh = crate::mesh::Mesh::from_triangles_with_ids(positions.len(), &tris, v_uid, f_uid)
        .map_err(|e| e.to_string())?;
    Ok((Surface { mesh, positions }, Canopies { ranges, details }))
}

/// A canopy's plan by PTQ; one that is its own mirror image is built as one half,
/// mirrored (a pair of canopies is built one by one: each may break the symmetry by
/// rounding ties).
fn canopy_plan(
    sc: &Scenario,
    c: &crate::scenario::Canopy,
    res: Resolution,
) -> Result<Plan, crate::topology::ptq::TopologyError> {
    let settings =
        PlanSettings { coarse_edge: res.coarse_edge, levels: res.levels, ..Default::default() };
    let own_image = sc.symmetry.and_then(|a| a.mirror()).filter(|m| {
        c.outline
            .validate()
            .is_ok_and(|b| crate::topology::mirror::outline_is_symmetric(&b, m).is_none())
    });
    crate::topology::ptq::ptq_mirrored(&c.outline, &[], &settings, own_image.as_ref())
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

/// Per vertex of a funnel's foot band (below its `foot_hoops.below`), the funnel and the
/// rest factor of its hoops at that height (graded from the foot's to the roof's by a
/// smoothstep): a bar between two such vertices of one funnel at one height is a foot hoop.
fn foot_hoops(sc: &Scenario, torso: &Torso) -> Vec<Option<(u32, f64)>> {
    let x = &torso.surface.positions;
    let mut of = vec![None; x.len()];
    for (k, f) in torso.funnels.iter().enumerate() {
        let Some(h) = sc.funnels[k].foot_hoops else { continue };
        for v in f.vertices.clone().filter(|v| x[*v].z < h.below) {
            let t = x[v].z / h.below;
            let w = t * t * (3.0 - 2.0 * t);
            of[v] = Some((k as u32, h.rest_factor + w * (sc.relax.rest_factor - h.rest_factor)));
        }
    }
    of
}

/// The relaxation model of M_3D + M_F: springs with rest length rest_factor * L_3D (the
/// funnels' foot hoops: their own factor),
/// interface and funnel feet fixed, reversed gravity, side pressure on the band next to the
/// edge and the scenario's pressure patches (roof faces by centroid).
pub fn network(sc: &Scenario, plan: &Plan, torso: &Torso) -> Network {
    let s = &torso.surface;
    let bars: Vec<[u32; 2]> = s.mesh.edge_list();
    let foot = foot_hoops(sc, torso);
    let rest_length = bars
        .iter()
        .map(|&[a, b]| {
            let (a, b) = (a as usize, b as usize);
            let length = s.positions[a].distance(s.positions[b]);
            let hoop = s.positions[a].z == s.positions[b].z;
            match (foot[a], foot[b]) {
                (Some((k, f)), Some((j, _))) if k == j && hoop => f * length,
                _ => sc.relax.rest_factor * length,
            }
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
