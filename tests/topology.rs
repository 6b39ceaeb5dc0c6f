//! Plan topology: PTQ closed forms, valences, Euler characteristic, boundary on the true
//! outline, stable ids, and the Voronoi alternative.

use spaceframe::mesh::VertexId;
use spaceframe::metrics::{metrics, DEFAULT_BIN_TOLERANCE};
use spaceframe::topology::outline::Outline;
use spaceframe::topology::ptq::{ptq, subdivide, PlanSettings, TopologyError};
use spaceframe::topology::voronoi::voronoi;

fn closed_forms(v: i64, e: i64, f: i64, k: u32) -> (i64, i64, i64) {
    let (p2, p4) = (1i64 << k, 1i64 << (2 * k));
    let fk = p4 * f;
    let ek = p2 * e + 3 * f * (p2 / 2) * (p2 - 1);
    let vk = v + (p2 - 1) * e + f * (p4 - 3 * p2 + 2) / 2;
    (vk, ek, fk)
}

fn check_levels(outline: &Outline, coarse_edge: f64) {
    let plan =
        ptq(outline, &PlanSettings { coarse_edge, levels: 3, ..Default::default() }).unwrap();
    let c = &plan.levels[0].mesh;
    let (v0, e0, f0) = (c.vertex_count() as i64, c.edge_count() as i64, c.face_count() as i64);
    let coarse_odd: Vec<_> = c
        .vertices()
        .filter(|&v| !c.is_boundary_vertex(v) && c.valence(v) % 2 == 1)
        .map(|v| c.vertex_uid(v))
        .collect();
    for (k, level) in plan.levels.iter().enumerate() {
        let m = &level.mesh;
        m.validate().unwrap();
        let got = (m.vertex_count() as i64, m.edge_count() as i64, m.face_count() as i64);
        let want = if k == 0 { (v0, e0, f0) } else { closed_forms(v0, e0, f0, k as u32) };
        assert_eq!(got, want, "level {k}");
        assert_eq!(m.euler_characteristic(), 1, "a disc-like plan keeps chi = 1 at level {k}");
    }
    // Every vertex PTQ created in the interior has valence 6, and odd valence exists only
    // where the coarse mesh had it.
    let fine = plan.surface();
    let m = &fine.mesh;
    for v in m.vertices().skip(c.vertex_count()) {
        if !m.is_boundary_vertex(v) {
            assert_eq!(m.valence(v), 6, "new interior vertex {v}");
        }
    }
    let mut fine_odd = metrics(m, &fine.positions, DEFAULT_BIN_TOLERANCE).odd_valence_ids;
    fine_odd.sort();
    let mut coarse_odd = coarse_odd;
    coarse_odd.sort();
    assert_eq!(fine_odd, coarse_odd);
    // Boundary vertices lie on the true outline (arcs, not chords).
    for (i, g) in plan.boundary_param.iter().enumerate() {
        if let Some(g) = g {
            let p = fine.positions[i].truncate();
            assert!(plan.boundary.point_at(*g).distance(p) < 1e-9);
            assert!(
                plan.boundary.closest(p).0 < 1e-6,
                "vertex {i} is {} off the outline",
                plan.boundary.closest(p).0
            );
        }
    }
    assert_eq!(
        plan.boundary_param.iter().filter(|p| p.is_some()).count(),
        m.boundary_loops()[0].len()
    );
}

#[test]
fn ptq_counts_follow_the_closed_forms_on_a_square() {
    check_levels(&Outline::rectangle(60.0, 60.0), 12.0);
}

#[test]
fn ptq_counts_follow_the_closed_forms_on_a_disc() {
    check_levels(&Outline::disc(40.0), 10.0);
}

#[test]
fn stable_ids_survive_two_levels_and_prolongation_reproduces_midpoints() {
    let plan = ptq(
        &Outline::rectangle(40.0, 30.0),
        &PlanSettings { coarse_edge: 10.0, levels: 2, ..Default::default() },
    )
    .unwrap();
    let (c, f) = (&plan.levels[0], &plan.levels[2]);
    for v in c.mesh.vertices() {
        assert_eq!(f.mesh.vertex_uid(v), c.mesh.vertex_uid(v));
        if c.mesh.is_boundary_vertex(v) {
            assert_eq!(f.positions[v.index()], c.positions[v.index()], "outline node {v:?}");
        }
    }
    let mut uids: Vec<_> = f.mesh.vertex_uids().to_vec();
    uids.sort();
    uids.dedup();
    assert_eq!(uids.len(), f.mesh.vertex_count(), "stable ids are unique");
    // Quadrisection alone (before a level is evened out) puts each interior new vertex at
    // the prolongation of the coarse positions: its edge's midpoint.
    let coarse = plan.coarser(2);
    let (raw, _, record) = subdivide(c, &coarse.boundary_param, &plan.boundary).unwrap();
    let prolonged = record.prolong(&c.positions);
    for (i, p) in prolonged.iter().enumerate() {
        if raw.mesh.is_boundary_vertex(VertexId::new(i)) {
            continue;
        }
        assert!((raw.positions[i] - *p).length() < 1e-12);
    }
}

#[test]
fn evened_levels_are_nearer_equilateral_than_quadrisection_leaves_them() {
    // Each level after the coarse one is evened out in the plane (umbrella sweeps, the
    // outline's nodes kept): its corners deviate less from 60 degrees than the same
    // level's raw quadrisection, whose triangles copy the coarse ones' shapes.
    let plan = ptq(
        &Outline::disc(40.0),
        &PlanSettings { coarse_edge: 10.0, levels: 2, ..Default::default() },
    )
    .unwrap();
    for k in 1..plan.levels.len() {
        let below = plan.coarser((plan.levels.len() - k) as u32);
        let (raw, _, _) =
            subdivide(below.surface(), &below.boundary_param, &plan.boundary).unwrap();
        let evened = &plan.levels[k];
        assert_eq!(raw.mesh, evened.mesh, "level {k}: evening out keeps the connectivity");
        let dev = |s: &spaceframe::topology::Surface| {
            metrics(&s.mesh, &s.positions, DEFAULT_BIN_TOLERANCE).angle_mean_abs_dev_from_60
        };
        let (before, after) = (dev(&raw), dev(evened));
        assert!(after < 0.9 * before, "level {k}: {before} -> {after}");
        for v in raw.mesh.vertices().filter(|v| raw.mesh.is_boundary_vertex(*v)) {
            assert_eq!(raw.positions[v.index()], evened.positions[v.index()]);
        }
    }
}

#[test]
fn voronoi_topology_rings_columns_and_is_valid() {
    let outline = Outline::rectangle(120.0, 80.0);
    let cols = [[40.0, 40.0], [80.0, 40.0]];
    let plan = voronoi(
        &outline,
        &cols,
        &PlanSettings { coarse_edge: 5.0, levels: 1, ..Default::default() },
    )
    .unwrap();
    for level in &plan.levels {
        level.mesh.validate().unwrap();
        assert_eq!(level.mesh.euler_characteristic(), 1);
    }
    // The column centre is a vertex with its first ring of 6 seeds around it.
    let c = &plan.levels[0];
    let centre = c
        .positions
        .iter()
        .position(|p| (p.truncate() - glam::DVec2::new(40.0, 40.0)).length() < 1e-9)
        .unwrap();
    assert_eq!(c.mesh.valence(VertexId::new(centre)), 6);
    for n in c.mesh.neighbors(VertexId::new(centre)) {
        assert!(
            (c.positions[n.index()].truncate().distance(glam::DVec2::new(40.0, 40.0)) - 5.0).abs()
                < 1e-9
        );
    }
    let err = voronoi(&outline, &[[500.0, 0.0]], &PlanSettings::default()).unwrap_err();
    assert!(matches!(err, TopologyError::ColumnOutside(0, _, _)), "{err}");
}

#[test]
fn bad_settings_and_outlines_are_named() {
    let e = ptq(
        &Outline::rectangle(1.0, 1.0),
        &PlanSettings { coarse_edge: -1.0, ..Default::default() },
    )
    .unwrap_err();
    assert!(e.to_string().contains("coarse_edge"), "{e}");
    let e = ptq(&Outline::rectangle(1.0, 1.0), &PlanSettings { levels: 20, ..Default::default() })
        .unwrap_err();
    assert!(e.to_string().contains("levels"), "{e}");
    let bow = Outline {
        points: vec![[0.0, 0.0], [10.0, 10.0], [10.0, 0.0], [0.0, 10.0]],
        bulges: vec![],
        columns: vec![],
    };
    let e = ptq(&bow, &PlanSettings::default()).unwrap_err();
    assert!(e.to_string().contains("intersect"), "{e}");
}

#[test]
fn ptq_with_a_hole_keeps_the_rim_on_its_circle() {
    use glam::DVec2;
    use spaceframe::topology::outline::Outline;
    use spaceframe::topology::ptq::{ptq_with_holes, PlanSettings};
    let outline = Outline::rectangle(100.0, 80.0);
    let (c, r) = (DVec2::new(50.0, 40.0), 12.0);
    let settings = PlanSettings { coarse_edge: 8.0, levels: 2, ..Default::default() };
    let plan = ptq_with_holes(&outline, &[(c, r)], &settings).unwrap();
    let s = plan.surface();
    s.mesh.validate().unwrap();
    assert_eq!(s.mesh.euler_characteristic(), 0, "an annulus");
    let loops = s.mesh.boundary_loops();
    assert_eq!(loops.len(), 2);
    let rim: Vec<usize> = (0..s.positions.len()).filter(|i| plan.hole_of[*i] == Some(0)).collect();
    let n0 = ((std::f64::consts::TAU * r / 8.0).round() as usize).max(8);
    assert_eq!(rim.len(), 4 * n0, "2^k times the coarse rim");
    for &i in &rim {
        assert!((s.positions[i].truncate().distance(c) - r).abs() < 1e-9);
    }
    assert!(loops
        .iter()
        .any(|l| l.len() == rim.len() && l.iter().all(|v| plan.hole_of[v.index()] == Some(0))));
    // A hole that reaches the outline is refused, naming it.
    assert!(ptq_with_holes(&outline, &[(DVec2::new(5.0, 40.0), 12.0)], &settings)
        .unwrap_err()
        .to_string()
        .contains("column 0"));
}

/// PTQ against Voronoi on the airport (the README's table comes from this command): both
/// plans at a node count within 5 %, every figure measured, and the table has both rows.
#[test]
fn ptq_and_voronoi_compare_at_a_matched_node_count() {
    let sc = spaceframe::scenario::airport();
    let c = spaceframe::compare::ptq_vs_voronoi(
        &sc,
        spaceframe::pipeline::Level::Levels(0).resolution(&sc),
    )
    .unwrap();
    let (p, v) = (&c.ptq, &c.voronoi);
    let off = (v.nodes as f64 - p.nodes as f64).abs() / p.nodes as f64;
    assert!(off <= spaceframe::compare::MATCH_TOLERANCE, "{} vs {} nodes", p.nodes, v.nodes);
    for f in [p, v] {
        assert!(f.odd_valence > 0 && f.odd_valence_share < 1.0, "{f:?}");
        assert!(f.angle_dev_deg > 0.0 && f.angle_dev_deg < 30.0, "{f:?}");
        assert!(f.edge_length_cv > 0.0 && f.strut_lengths > 10, "{f:?}");
    }
    let table = c.table();
    assert_eq!(table.lines().count(), 4, "{table}");
    assert!(table.contains("| ptq | ") && table.contains("| voronoi | "), "{table}");
    // The command prints the same table.
    let mut out = Vec::new();
    let args: Vec<String> =
        ["compare-topology", "--level", "0", "--markdown"].iter().map(|s| s.to_string()).collect();
    spaceframe::cli::run(&args, &mut out).unwrap();
    assert_eq!(String::from_utf8(out).unwrap(), table);
}
