//! The scenario pipeline (steps 1-10) on the small scenario, step by step, plus the
//! default airport's figures and every kind of bad input.

use glam::DVec2;
use spaceframe::pipeline::{run, Level};
use spaceframe::scenario::{airport, small, Scenario};
use spaceframe::shape::bridge::template;
use spaceframe::shape::torso::{terms, RoofForm};

fn small_model() -> spaceframe::pipeline::Model {
    run(&small(), Level::Review, &mut |_| {}).unwrap()
}

#[test]
fn shape_functions_at_known_distances_match_eqs_2_to_5_by_hand() {
    let sc = small();
    let boundary = sc.outline.validate().unwrap();
    // (20, 60): 20 m from the left edge, on the x ridge (0,60)-(26,60) at p = 20/26, 26 m
    // beyond the funnel's rim (centre (60,60), rim 14).
    let t = terms(RoofForm::of(&sc), &boundary, DVec2::new(20.0, 60.0));
    assert!((t.d_edge - 20.0).abs() < 1e-9 && (t.d_funnel - 26.0).abs() < 1e-9);
    // Eq. 2 by hand: t = (20 - 0) / 40 = 0.5, Z = sum of Bernstein terms.
    let [p0, p1, p2, p3] = sc.shape.z_p.p;
    let (u, s) = (0.5, 0.5);
    let z_p = s * s * s * p0 + 3.0 * s * s * u * p1 + 3.0 * s * u * u * p2 + u * u * u * p3;
    assert!((t.z_p - z_p).abs() < 1e-12, "{} vs {z_p}", t.z_p);
    // Eqs. 4 and 5 by hand: d_r = 0 so t = 0; p = 20/26; R = 4p - 4p^2; Z_max(x) = -2.
    let p = 20.0 / 26.0;
    let z_r = -(1.0 - 0.0) * sc.shape.ridge_z_max_x * (4.0 * p - 4.0 * p * p);
    assert!((t.z_r - z_r).abs() < 1e-12, "{} vs {z_r}", t.z_r);
    // Halfway across the ridge's range: 10 m off the y ridge (60,94)-(60,120) at its middle.
    let t = terms(RoofForm::of(&sc), &boundary, DVec2::new(70.0, 107.0));
    let z_r = -(1.0 - 10.0 / 20.0) * sc.shape.ridge_z_max_y * 1.0;
    assert!((t.z_r - z_r).abs() < 1e-12, "{} vs {z_r}", t.z_r);
    // Beyond d_max the edge function is flat at P3.
    assert_eq!(terms(RoofForm::of(&sc), &boundary, DVec2::new(45.0, 45.0)).z_p, p3);
}

#[test]
fn steps_on_the_small_scenario() {
    let sc = small();
    let m = small_model();
    let r = &m.report;
    let detail =
        |step: &str| r.steps.iter().find(|s| s.step.starts_with(step)).unwrap().details.clone();

    // 2: sides aligned to the floor plates within 1 mm (but where the arch lifts them);
    // repeated panels.
    for plate in &sc.perimeter.floor_plates {
        let row = m
            .sides
            .rows_z
            .iter()
            .position(|z| (z - plate).abs() < 1e-9)
            .expect("a row on every plate");
        let k = |j: usize| row * m.sides.columns + j;
        let lifted = (0..m.sides.columns).filter(|j| m.sides.lifted[k(*j)]).count();
        assert!(lifted > 0 && lifted < m.sides.columns / 4, "{lifted} lifted");
        for j in (0..m.sides.columns).filter(|j| !m.sides.lifted[k(*j)]) {
            let z = m.sides.surface.positions[k(j)].z;
            assert!((z - plate).abs() < 1e-3, "row {row} node {j} at {z}");
        }
    }
    // Away from the arch (panels with no lifted node) the sides repeat a few shapes.
    let s = &m.sides.surface;
    let mut shapes = std::collections::BTreeSet::new();
    let mut standard = 0;
    for f in s.mesh.faces() {
        let v = s.mesh.face_vertices(f);
        if v.iter().any(|v| m.sides.lifted[v.index()]) {
            continue;
        }
        standard += 1;
        let [a, b, c] = v.map(|v| s.positions[v.index()]);
        let mut l =
            [a.distance(b), b.distance(c), c.distance(a)].map(|x| (x / 0.005).round() as i64);
        l.sort_unstable();
        shapes.insert(l);
    }
    assert!(standard > m.sides.panels / 2);
    assert!(shapes.len() < standard / 20, "{} shapes for {standard} panels", shapes.len());

    // 3: every bridge mirror-symmetric, inner end on M_s, cladding offset kept.
    assert_eq!(m.bridges.len(), sc.gates.len());
    for b in &m.bridges {
        assert!(b.mirror_error < 1e-9, "{}", b.mirror_error);
        assert!(b.gap < 0.05, "{}", b.gap);
        assert!(b.offset.min_distance >= sc.bridge.cladding_offset * (1.0 - 1e-9));
    }
    // The template maps onto itself under the mirror, faces to faces.
    let t = template(&sc.bridge, 2.0);
    let mut faces: Vec<[u32; 3]> = t
        .triangles
        .iter()
        .map(|f| {
            let mut f = *f;
            f.sort();
            f
        })
        .collect();
    faces.sort();
    let mut mirrored: Vec<[u32; 3]> = t
        .triangles
        .iter()
        .map(|f| {
            let mut g = f.map(|i| t.mirror(i as usize) as u32);
            g.sort();
            g
        })
        .collect();
    mirrored.sort();
    assert_eq!(faces, mirrored);

    // 4: the funnel meets the ground at 90 degrees and the roof tangentially.
    let rim = detail("4-5")["funnel_rim"].clone();
    assert!(rim["foot_angle_to_ground_min_deg"].as_f64().unwrap() > 89.0, "{rim}");
    assert!(rim["wall_slope_at_rim_max_deg"].as_f64().unwrap() < 1.0, "{rim}");
    assert!(rim["roof_slope_at_rim_max_deg"].as_f64().unwrap() < 1.5, "{rim}");

    // 6: converged, interface and feet did not move.
    let dr = detail("6");
    assert_eq!(dr["converged"], true, "{dr}");
    for v in &m.torso.interface {
        assert_eq!(m.relaxed.positions[v.index()], m.torso.surface.positions[v.index()]);
    }

    // 7: no open seams; the only boundaries left are the ground line and the funnel feet.
    let seam = detail("7");
    assert_eq!(seam["open_seam_edges"], 0);
    assert_eq!(seam["seam_edges"], m.torso.interface.len());
    assert_eq!(m.stitched.mesh.boundary_loops().len(), 1 + sc.funnels.len());
    m.stitched.mesh.validate().unwrap();
    // Tangent continuity before form finding (z_p's P1 matches the sides' slope): the seam
    // is as smooth as the sides' own faceting between rows.
    let (seam_mean, side_mean) = (
        seam["mean_seam_kink_before_relaxation_deg"].as_f64().unwrap(),
        seam["sides_row_mean_kink_deg"].as_f64().unwrap(),
    );
    assert!(seam_mean < 1.5 * side_mean + 1.0, "seam {seam_mean} vs sides {side_mean}");

    // 10: the frame has 6F bars and keeps its minimum depth (the bridges beyond their
    // fillets their own, shallower one).
    assert_eq!(r.bars, 6 * m.cladding().mesh.face_count());
    let tube = sc.bridge.tube_depth();
    assert!(r.frame.depth.min >= sc.frame.min.min(tube) * (1.0 - 1e-9));
    assert!(r.frame.offset.min_ratio >= 1.0 - 1e-9);
    assert_eq!(r.funnels, 1);
    assert!(r.funnel_report[0].lean_deg < 10.0);
    // Top chords from the torso carry relaxed forces.
    assert!(
        m.frame.force.iter().filter(|f| f.is_some()).count()
            >= m.torso.surface.mesh.edge_count() - m.torso.interface.len()
    );
}

#[test]
fn the_small_scenario_is_deterministic() {
    let a = small_model();
    let b = small_model();
    assert_eq!(a.smoothed.positions, b.smoothed.positions);
    assert_eq!(a.frame.nodes, b.frame.nodes);
}

#[test]
fn the_default_scenario_measures_like_the_terminal() {
    let sc = airport();
    sc.validate().unwrap();
    assert_eq!(sc.funnels.len(), 21);
    assert_eq!(sc.gates.len(), 46);
    let b = sc.outline.validate().unwrap();
    let pts: Vec<DVec2> = b.sample(5.0).into_iter().map(|(p, _)| p).collect();
    let tip_to_tip =
        pts.iter().flat_map(|p| pts.iter().map(move |q| p.distance(*q))).fold(0.0, f64::max);
    assert!((1550.0..1650.0).contains(&tip_to_tip), "{tip_to_tip}");
    // No clear span over 130 m (paper: "maximum span between two funnels is approx.
    // 130 m"), checked here independently of the pipeline's node-sampled figure: twice
    // the largest distance from a point of a 4 m grid inside the outline to the nearest
    // funnel rim or the outline.
    let inside = |q: DVec2| {
        let mut odd = false;
        for k in 0..pts.len() {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                odd = !odd;
            }
        }
        odd
    };
    let mut span: f64 = 0.0;
    for i in -200..=200 {
        for j in -120..=120 {
            let q = DVec2::new(4.0 * i as f64, 4.0 * j as f64);
            if !inside(q) {
                continue;
            }
            let rim = sc.funnels.iter().map(|f| q.distance(DVec2::from(f.centre)) - f.roof_radius);
            span = span.max(2.0 * rim.fold(b.closest(q).0, f64::min));
        }
    }
    assert!((100.0..=130.0).contains(&span), "largest clear span {span} m");
    // Three entry arches of 115 m: openings where the ground line leaves the ground.
    assert_eq!(sc.arches.len(), 3);
    // The canopy over the road is the hall's landside bay: the arches lead into it and the
    // road under it keeps its clear height (a clearance; the frame's bottom layer is checked).
    assert!(sc.canopies.is_empty());
    let road = sc.clearances.iter().find(|c| c.name.starts_with("road")).expect("the road");
    let spaceframe::scenario::PlanRegion::Polygon { points } = &road.region else {
        panic!("the road is a polygon")
    };
    assert!(points.iter().all(|p| inside(DVec2::from(*p))), "the road lies under the roof");
    let m = run(&sc, Level::Levels(0), &mut |_| {}).unwrap();
    assert_eq!(m.report.canopies, 0);
    let under = m.report.clearances.iter().find(|c| c.name == road.name).unwrap();
    assert!(under.nodes_inside > 0 && under.violations == 0, "{under:?}");
    assert_eq!(m.report.funnels, 21);
    let sides = m.report.steps.iter().find(|s| s.step.starts_with('2')).unwrap();
    let openings = sides.details["openings"].as_array().unwrap();
    assert_eq!(openings.len(), 3, "{openings:?}");
    for o in openings {
        assert!((o["span_m"].as_f64().unwrap() - 115.0).abs() < 2.0, "{o}");
        assert!((o["crown_m"].as_f64().unwrap() - 12.0).abs() < 1.0, "{o}");
    }
    assert!(m.report.max_clear_span_m <= span + 1e-9, "{} > {span}", m.report.max_clear_span_m);
    // The interface over the arches is reported as its own seam.
    let seams = &m.report.envelope.seams;
    let arches = seams.iter().find(|s| s.name == "arches/roof").expect("an arches/roof seam");
    let all = seams.iter().find(|s| s.name == "sides/roof").unwrap();
    assert!(arches.edges > 0 && arches.edges < all.edges / 4, "{} of {}", arches.edges, all.edges);
    assert_eq!(m.smoothed.mesh.boundary_loops().len(), 1 + 21, "ground line, funnel feet");
    // The JSON round trip and the schema.
    let text = serde_json::to_string(&sc).unwrap();
    assert_eq!(Scenario::parse(&text).unwrap(), sc);
    assert!(Scenario::schema()["properties"]["funnels"].is_object());
}

fn bad(edit: impl Fn(&mut serde_json::Value)) -> String {
    let mut v = serde_json::to_value(small()).unwrap();
    edit(&mut v);
    Scenario::parse(&v.to_string()).unwrap_err().to_string()
}

#[test]
fn bad_scenarios_name_the_field() {
    let e = bad(|v| v["funnels"][0]["centre"] = serde_json::json!([500.0, 60.0]));
    assert!(e.starts_with("funnels[0].centre:") && e.contains("outside"), "{e}");
    let e = bad(|v| {
        let f = v["funnels"][0].clone();
        let mut g = f.clone();
        g["centre"] = serde_json::json!([75.0, 60.0]);
        v["funnels"] = serde_json::json!([f, g]);
    });
    assert!(e.starts_with("funnels[1]:") && e.contains("overlaps funnels[0]"), "{e}");
    let e = bad(|v| v["gates"][1] = serde_json::json!([80.0, 5.0]));
    assert!(e.starts_with("gates[1]:") && e.contains("off the perimeter"), "{e}");
    let e = bad(|v| v["shape"]["z_p"]["p"] = serde_json::json!([16.0, 30.0, 10.0, 28.0]));
    assert!(e.starts_with("shape.z_p.p:") && e.contains("non-monotone"), "{e}");
    let e = bad(|v| v["loads"]["wind"] = serde_json::json!(3.0));
    assert!(e.starts_with("loads.wind:") && e.contains("unknown field `wind`"), "{e}");
    let e = bad(|v| v["version"] = serde_json::json!(2));
    assert!(e.starts_with("version:") && e.contains("newer"), "{e}");
    let e = bad(|v| v["funnels"][0]["height"] = serde_json::json!("tall"));
    assert!(e.starts_with("funnels[0].height:"), "{e}");
    let e = bad(
        |v| v["canopies"] = serde_json::json!([{"outline": {"points": [[50.0, 50.0], [70.0, 50.0], [70.0, 70.0]]}, "height": 9.0}]),
    );
    assert!(e.starts_with("canopies[0].outline:") && e.contains("inside the terminal"), "{e}");
    let e = bad(|v| v["perimeter"]["floor_plates"] = serde_json::json!([12.3, 6.3]));
    assert!(e.starts_with("perimeter.floor_plates[1]:"), "{e}");
    let e = bad(|v| v["arches"][0]["centre"] = serde_json::json!([60.0, 110.0]));
    assert!(e.starts_with("arches[0]:") && e.contains("off the perimeter"), "{e}");
    let e = bad(|v| v["arches"][0]["span"] = serde_json::json!(110.0));
    assert!(e.starts_with("arches[0]:") && e.contains("does not fit"), "{e}");
    let e = bad(|v| v["arches"][0]["clear_height"] = serde_json::json!(15.0));
    assert!(e.starts_with("arches[0].clear_height:"), "{e}");
    let e = bad(|v| v["arches"][0]["centre"] = serde_json::json!([60.0, 0.0]));
    assert!(e.starts_with("arches[0]:") && e.contains("gates[0]"), "{e}");
    let e = bad(|v| {
        let a = v["arches"][0].clone();
        v["arches"] = serde_json::json!([a, a]);
    });
    assert!(e.starts_with("arches[1]:") && e.contains("overlaps arches[0]"), "{e}");
    let e = bad(|v| v["perimeter"]["blend_width"] = serde_json::json!(40.0));
    assert!(e.starts_with("perimeter.blend_width:") && e.contains("coarse_edge"), "{e}");
    let e = bad(|v| v["perimeter"]["blend_width"] = serde_json::json!(-1.0));
    assert!(e.starts_with("perimeter.blend_width:"), "{e}");
    let e = bad(|v| v["topology"]["outline_spacing"] = serde_json::json!(0.2));
    assert!(e.starts_with("topology.outline_spacing:") && e.contains("coarse_edge"), "{e}");
    let e = bad(|v| v["sections"] = serde_json::json!({ "diagonal": 0.0 }));
    assert!(e.starts_with("sections.diagonal:") && e.contains("diameter"), "{e}");
    let e = bad(|v| v["sections"] = serde_json::json!({ "node": 3.0 }));
    assert!(e.starts_with("sections.node:"), "{e}");
}

/// The seam between the sides and the form-found roof: without the blend the roof meets
/// the locked interface at its own slope and the seam kinks more than the rows beside it;
/// with it the seam is no rougher than its neighbours (kink excess at most 1 degree on
/// average, 3 at most, the issue's acceptance), and the seam edges stay closed.
#[test]
fn the_interface_blend_makes_the_sides_roof_seam_as_smooth_as_its_rows() {
    let seam = |sc: &Scenario| {
        let m = run(sc, Level::Review, &mut |_| {}).unwrap();
        m.report.envelope.seams.iter().find(|s| s.name == "sides/roof").unwrap().clone()
    };
    let mut off = small();
    off.perimeter.blend_width = 0.0;
    let (with, without) = (seam(&small()), seam(&off));
    assert_eq!(with.open_edges, 0);
    assert!(with.excess_mean_deg <= 1.0 && with.excess_max_deg <= 3.0, "{with:?}");
    assert!(without.excess_max_deg > with.excess_max_deg + 1.0, "{without:?} vs {with:?}");
    assert!(without.seam.max_deg > with.seam.max_deg, "{without:?} vs {with:?}");
}

/// The funnel feet stay round: every hoop keeps at least FUNNEL_FOOT_NODES nodes (or the
/// rim's count when the rim has fewer), and the rings march down to the ground.
#[test]
fn funnel_feet_are_graded_and_round() {
    use spaceframe::shape::torso::FUNNEL_FOOT_NODES;
    let m = small_model();
    for f in &m.torso.funnels {
        let foot = *f.ring_sizes.last().unwrap();
        assert!(foot >= FUNNEL_FOOT_NODES.min(f.ring_sizes[0]), "{:?}", f.ring_sizes);
        assert!(f.ring_sizes.len() >= 5, "{:?}", f.ring_sizes);
        for v in &f.ground {
            assert!(m.torso.surface.positions[v.index()].z.abs() < 1e-12);
        }
    }
    let feet = m.report.envelope.parts.iter().find(|p| p.name == "funnel feet").unwrap();
    assert!(feet.faces > 0 && feet.dihedral.max_deg < 20.0, "{feet:?}");
}

#[test]
fn a_load_edit_warm_starts_from_the_previous_form() {
    use spaceframe::pipeline::{run_from, Previous, Step};
    let sc = small();
    let cold = small_model();
    let mut edit = sc.clone();
    edit.loads.side_pressure *= 1.2;
    let fresh = run(&edit, Level::Review, &mut |_| {}).unwrap();
    let prev = Previous { model: &cold, warm_start: true };
    let warm = run_from(&edit, Level::Review, Some(prev), &mut |_| {}).unwrap();
    let (f, w) = (&fresh.details.relax, &warm.details.relax);
    assert!(w.warm_start && w.converged, "{w:?}");
    assert!(w.iterations < f.iterations, "warm {w:?} vs cold {f:?}");
    // A load edit re-runs form finding and what follows it, nothing before.
    let ran: Vec<&str> =
        warm.report.steps.iter().filter(|s| s.ran).map(|s| s.step.as_str()).collect();
    let after: Vec<&str> = Step::ALL[Step::Relax.index()..].iter().map(|s| s.label()).collect();
    assert_eq!(ran, after);
    // Same equilibrium within the tolerance's reach.
    let d = warm
        .relaxed
        .positions
        .iter()
        .zip(&fresh.relaxed.positions)
        .map(|(a, b)| a.distance(*b))
        .fold(0.0, f64::max);
    assert!(d < 0.05, "warm and cold forms differ by {d} m");
    eprintln!(
        "side pressure +20 %: cold {} iterations, warm {}; forms within {d:.4} m",
        f.iterations, w.iterations
    );
    // A plan change (the funnel moved) starts cold, and still converges.
    let mut moved = sc.clone();
    moved.funnels[0].centre[0] += 7.0;
    let m = run_from(&moved, Level::Review, Some(prev), &mut |_| {}).unwrap();
    assert!(!m.details.relax.warm_start && m.details.relax.converged);
    assert!(m.report.steps.iter().all(|s| s.ran));
}

/// Every kind of edit, run on the previous model without warm starts, equals a cold run
/// of the edited scenario bit for bit, and re-runs exactly the steps whose inputs it
/// changed (the keys are right: no step reads a field it does not declare).
#[test]
fn an_incremental_run_equals_a_cold_run_and_reruns_only_what_changed() {
    use spaceframe::pipeline::{run_from, Previous, Step};
    let sc = small();
    let base = run(&sc, Level::Levels(1), &mut |_| {}).unwrap();
    type Edit = fn(&mut spaceframe::scenario::Scenario);
    let edits: [(&str, Edit, Option<Step>); 12] = [
        ("frame depth", |s| s.frame.min *= 1.3, Some(Step::Frame)),
        ("smoothing", |s| s.smooth.iterations += 3, Some(Step::Smooth)),
        ("side pressure", |s| s.loads.side_pressure *= 1.2, Some(Step::Relax)),
        ("relax stiffness", |s| s.relax.stiffness *= 1.1, Some(Step::Relax)),
        ("bridge offset", |s| s.bridge.cladding_offset *= 0.9, Some(Step::Bridges)),
        ("blend width", |s| s.perimeter.blend_width *= 1.2, Some(Step::Sides)),
        ("shape", |s| s.shape.z_p.p[1] += 0.3, Some(Step::Torso)),
        ("funnel move", |s| s.funnels[0].centre[0] += 2.0, Some(Step::Plan)),
        ("coarse edge", |s| s.topology.coarse_edge *= 0.95, Some(Step::Plan)),
        ("clearances", |s| s.clearances.clear(), None),
        ("arch height", |s| s.arches[0].clear_height += 0.5, Some(Step::Sides)),
        ("name", |s| s.name.push('!'), None),
    ];
    for (what, edit, first) in edits {
        let mut e = sc.clone();
        edit(&mut e);
        let cold = run(&e, Level::Levels(1), &mut |_| {}).unwrap();
        let prev = Previous { model: &base, warm_start: false };
        let inc = run_from(&e, Level::Levels(1), Some(prev), &mut |_| {}).unwrap();
        assert_eq!(inc.frame.nodes, cold.frame.nodes, "{what}: nodes");
        assert_eq!(inc.frame.bars, cold.frame.bars, "{what}: bars");
        assert_eq!(inc.smoothed.positions, cold.smoothed.positions, "{what}: M");
        assert_eq!(inc.report.envelope, cold.report.envelope, "{what}: envelope");
        // The envelope's checks, kept from the previous run when step 9 is unchanged.
        let (r, c) = (&inc.report, &cold.report);
        assert_eq!(r.odd_valence, c.odd_valence, "{what}: odd valence");
        assert_eq!(r.ponding, c.ponding, "{what}: ponding");
        assert_eq!(r.funnel_report, c.funnel_report, "{what}: funnels");
        assert_eq!(r.negative_slope_area, c.negative_slope_area, "{what}: slope");
        assert_eq!(r.max_clear_span_at, c.max_clear_span_at, "{what}: span");
        assert_eq!(r.frame, c.frame, "{what}: frame metrics");
        let ran: Vec<bool> = inc.report.steps.iter().map(|s| s.ran).collect();
        let changed: Vec<bool> =
            Step::ALL.iter().map(|s| base.keys.of(*s) != inc.keys.of(*s)).collect();
        assert_eq!(ran, changed, "{what}");
        assert_eq!(inc.details, cold.details, "{what}: details");
        assert_eq!(inc.cladding().positions, cold.cladding().positions, "{what}: cladding");
        assert_eq!(inc.blended.support_m, cold.blended.support_m, "{what}: supports");
        // A load edit keeps step 9's weld (re-posed on the new M): the layout is the same.
        let loads = matches!(first, Some(Step::Relax));
        assert_eq!(inc.blended.reposed, loads, "{what}: step 9 re-posed");
        // The first step to re-run is the first that reads the field; none for a field only
        // the report reads.
        assert_eq!(ran.iter().position(|r| *r), first.map(|s| s.index()), "{what}: {ran:?}");
        eprintln!("{what}: re-ran {}", inc.report.steps.iter().filter(|s| s.ran).count());
    }
    // Free-standing canopies are built in step 7: one in front of the airport's arches.
    let mut sc = spaceframe::scenario::airport();
    sc.canopies.push(spaceframe::scenario::Canopy {
        outline: spaceframe::topology::outline::Outline {
            points: vec![[-150.0, 320.0], [150.0, 320.0], [150.0, 390.0], [-150.0, 390.0]],
            bulges: vec![0.0, 0.25, 0.0, 0.25],
            columns: vec![],
        },
        height: 9.0,
    });
    let base = run(&sc, Level::Levels(0), &mut |_| {}).unwrap();
    assert_eq!(base.report.canopies, 1);
    let loops = base.smoothed.mesh.boundary_loops().len();
    assert_eq!(loops, 1 + 21 + 1, "ground line, funnel feet, canopy edge");
    let step7 = base.report.steps.iter().find(|s| s.step.starts_with('7')).unwrap();
    let canopy = step7.details["canopies"][0].clone();
    assert!(canopy["rise_m"].as_f64().unwrap() > 1.0 && canopy["converged"] == true, "{canopy}");
    let mut e = sc.clone();
    e.canopies[0].height += 0.5;
    let cold = run(&e, Level::Levels(0), &mut |_| {}).unwrap();
    let prev = Previous { model: &base, warm_start: false };
    let inc = run_from(&e, Level::Levels(0), Some(prev), &mut |_| {}).unwrap();
    assert_eq!(inc.frame.nodes, cold.frame.nodes, "canopy height");
    let ran: Vec<bool> = inc.report.steps.iter().map(|s| s.ran).collect();
    assert_eq!(ran.iter().position(|r| *r), Some(Step::Stitch.index()), "{ran:?}");
}

/// Step 9: on the small scenario M_s is cut open at both gates and the bridges welded in,
/// giving one valid cladding in which every bridge keeps the template's triangulation and
/// its placed positions, its wall ring is shared with the sides (no open seam edge), the
/// only new boundary is each bridge's open floor and end, and the frame, its parts and the
/// bars' table include the bridges.
#[test]
fn bridges_weld_into_the_sides_as_one_mesh() {
    let sc = small();
    let m = small_model();
    let c = m.cladding();
    c.mesh.validate().unwrap();
    let b = &m.blended;
    assert_eq!(b.bridges.len(), sc.gates.len());
    let tpl_faces = m.bridges[0].surface.mesh.face_count();
    assert_eq!(b.bridge_faces.len(), sc.gates.len() * tpl_faces);
    assert_eq!(spaceframe::envelope::components(c), 1);
    // Torso vertices keep their indices and positions.
    let tv = m.torso_vertices;
    assert_eq!(&c.positions[..tv], &m.smoothed.positions[..tv]);
    // Every bridge node is the placed template's, in order, and its faces are the template's.
    for (r, pb) in b.bridges.iter().zip(&m.bridges) {
        let n = pb.surface.positions.len();
        assert_eq!(&c.positions[r.start..r.start + n], &pb.surface.positions[..]);
    }
    let d = spaceframe::envelope::dihedral_deg(c);
    let seam = spaceframe::envelope::seam_report("bridge/sides", c, &d, &b.seams);
    assert_eq!(seam.open_edges, 0);
    // Ground line, funnel feet, and one loop per bridge (its floor, outer end and the lip
    // of the opening).
    assert_eq!(c.mesh.boundary_loops().len(), 1 + sc.funnels.len() + sc.gates.len());
    assert!(!b.transition_faces.is_empty());
    // The frame is built on the cladding, bridges included: 6 bars per face, and the
    // bridges' faces are their own part.
    assert_eq!(m.frame.bars.len(), 6 * c.mesh.face_count());
    let bridge_part = m.face_part.iter().filter(|p| **p == spaceframe::envelope::Part::Bridge);
    assert_eq!(bridge_part.count(), b.bridge_faces.len());
    // bars.csv tags them: a bridge face's three diagonals and its bottom node are bridge.
    let (nodes, bars) = spaceframe::export::model_parts(&m);
    let is_bridge = |p: &&spaceframe::envelope::Part| **p == spaceframe::envelope::Part::Bridge;
    assert!(bars.iter().filter(is_bridge).count() >= 3 * b.bridge_faces.len());
    assert!(nodes.iter().filter(is_bridge).count() >= b.bridge_faces.len());
    // The bridges are smooth and meet the sides without a visible seam.
    let report = &m.report.envelope;
    let bridges = report.parts.iter().find(|p| p.name == "bridges").unwrap();
    assert!(bridges.faces == b.bridge_faces.len() && bridges.dihedral.max_deg < 46.0);
    let seam = report.seams.iter().find(|s| s.name == "bridges/sides").unwrap();
    assert_eq!(seam.open_edges, 0);
    assert!(seam.excess_mean_deg < 1.0, "{seam:?}");
}

/// Clearances: the default keeps its road and hall clearances; a services zone set higher
/// than the small scenario's roof is reported with exactly the bottom nodes below it
/// (counted here independently from the frame), and bad clearances are refused.
#[test]
fn clearances_are_checked_against_the_bottom_layer() {
    use spaceframe::scenario::{Clearance, PlanRegion};
    let mut sc = small();
    let region =
        PlanRegion::Polygon { points: vec![[5.0, 5.0], [40.0, 5.0], [40.0, 40.0], [5.0, 40.0]] };
    sc.clearances = vec![Clearance {
        name: "services".into(),
        region: region.clone(),
        min_height: Some(19.0),
        max_height: None,
    }];
    let m = run(&sc, Level::Review, &mut |_| {}).unwrap();
    let f = &m.frame;
    let inside: Vec<_> =
        f.nodes[f.top_count..].iter().filter(|p| region.contains(p.truncate())).collect();
    let below = inside.iter().filter(|p| p.z < 19.0).count();
    let r = &m.report.clearances[0];
    assert_eq!(r.nodes_inside, inside.len());
    assert!(below > 0 && below < inside.len(), "{below} of {}", inside.len());
    assert_eq!(r.violations, below);
    let lowest = inside.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    assert!((r.max_intrusion_m - (19.0 - lowest)).abs() < 1e-12);
    // The default: nothing in the way.
    let d = run(&airport(), Level::Levels(0), &mut |_| {}).unwrap();
    assert_eq!(d.report.clearances.len(), 2);
    assert!(
        d.report.clearances.iter().all(|c| c.violations == 0 && c.nodes_inside > 0),
        "{:?}",
        d.report.clearances
    );
    // Bad clearances name the field.
    let e = bad(
        |v| v["clearances"] = serde_json::json!([{"name": "x", "region": {"kind": "circle", "centre": [60.0, 60.0], "radius": 5.0}, "min_height": 3.0}]),
    );
    assert!(e.starts_with("clearances[0].region:") && e.contains("funnels[0]"), "{e}");
    let e = bad(
        |v| v["clearances"] = serde_json::json!([{"name": "x", "region": {"kind": "circle", "centre": [20.0, 20.0], "radius": 5.0}}]),
    );
    assert!(e.starts_with("clearances[0]:") && e.contains("min_height"), "{e}");
    let e = bad(
        |v| v["clearances"] = serde_json::json!([{"name": "x", "region": {"kind": "polygon", "points": [[0.0, 0.0], [1.0, 1.0]]}, "min_height": 3.0}]),
    );
    assert!(e.starts_with("clearances[0].region.points:"), "{e}");
    let e = bad(
        |v| v["clearances"] = serde_json::json!([{"name": "x", "region": {"kind": "circle", "centre": [20.0, 20.0], "radius": 5.0}, "min_height": 9.0, "max_height": 4.0}]),
    );
    assert!(e.starts_with("clearances[0].max_height:"), "{e}");
}

/// Resource guards: the estimate is within a factor 1.5 of what the runs build, a
/// scenario far over budget is refused before any work (in well under a second) with the
/// estimate in the message, and iteration counts are capped.
#[test]
fn runs_over_budget_are_refused_before_any_work() {
    use spaceframe::budget::estimate;
    for (sc, level) in [(small(), Level::Review), (airport(), Level::Review)] {
        let m = run(&sc, level, &mut |_| {}).unwrap();
        let e = estimate(&sc, level.resolution(&sc));
        let ratio = e.bars / m.report.bars as f64;
        eprintln!("{}: estimate {:.0} bars, built {} ({ratio:.2})", sc.name, e.bars, m.report.bars);
        assert!((0.67..1.5).contains(&ratio), "{}: {ratio}", sc.name);
    }
    let mut huge = airport();
    huge.topology.coarse_edge = 0.01;
    huge.topology.review_coarse_edge = None;
    huge.perimeter.blend_width = 0.0;
    let t = std::time::Instant::now();
    let e = run(&huge, Level::Review, &mut |_| {}).unwrap_err().to_string();
    assert!(t.elapsed().as_secs_f64() < 1.0, "{:?}", t.elapsed());
    assert!(e.contains("bars") && e.contains("budget") && e.contains("coarse_edge"), "{e}");
    let e = run(&small(), Level::Levels(12), &mut |_| {}).unwrap_err().to_string();
    assert!(e.contains("12 PTQ levels"), "{e}");
    let e = bad(|v| v["relax"]["max_iterations"] = serde_json::json!(0));
    assert!(e.starts_with("relax.max_iterations:"), "{e}");
    let e = bad(|v| v["smooth"]["iterations"] = serde_json::json!(1_000_000_000_000u64));
    assert!(e.starts_with("smooth.iterations:"), "{e}");
    let e = bad(|v| {
        v["loads"]["patches"] =
            serde_json::json!([{"centre": [60.0, 60.0], "radius": -5.0, "pressure": 100.0}])
    });
    assert!(e.starts_with("loads.patches[0]:"), "{e}");
}

/// A declared mirror axis is kept by every step (plan, funnels, form finding, ODT, the
/// bridges' welds, the double layer): the small plan made symmetric about x = 60 (its X
/// ridge mirrored) at review level, and the airport (x = 0) at PTQ level 1. Every frame
/// node's mirror image is a node within 1 mm (to rounding in fact), so the symmetry
/// halves the distinct nodes to fabricate; without the axis the same plan is not
/// symmetric.
#[test]
fn a_declared_mirror_axis_is_kept_by_every_step() {
    use spaceframe::scenario::{MirrorAxis, Ridge, RidgeGroup};
    let mut sc = small();
    sc.ridges.push(Ridge { points: vec![[120.0, 60.0], [94.0, 60.0]], group: RidgeGroup::X });
    let free = run(&sc, Level::Review, &mut |_| {}).unwrap();
    assert!(free.report.symmetry.is_none());
    sc.symmetry = Some(MirrorAxis { point: [60.0, 0.0], direction: [0.0, 1.0] });
    let sc = Scenario::parse(&serde_json::to_string(&sc).unwrap()).unwrap();
    for (sc, level) in [(sc, Level::Review), (airport(), Level::Levels(1))] {
        let m = run(&sc, level, &mut |_| {}).unwrap();
        let r = m.report.symmetry.clone().unwrap();
        eprintln!("{}: {r:?}", sc.name);
        assert!(r.symmetry_error_m < 1e-9, "{}: {r:?}", sc.name);
        assert_eq!(r.unpartnered_nodes, 0);
        let half = r.distinct_nodes as f64 / 2.0;
        assert!((half..half * 1.02).contains(&(r.distinct_nodes_with_symmetry as f64)), "{r:?}");
        assert!(r.distinct_struts_with_symmetry * 2 >= r.distinct_struts, "{r:?}");
        assert!(r.distinct_struts_with_symmetry < r.distinct_struts * 51 / 100, "{r:?}");
    }
    // A what-if move keeps a symmetric design symmetric: the partner moves mirrored, a
    // funnel on the axis along it.
    let mut e = airport();
    let on_axis = e.funnels.iter().position(|f| f.centre[0] == 0.0 && f.centre[1] > 0.0).unwrap();
    let off = e.funnels.iter().position(|f| f.centre[0] > 1.0).unwrap();
    let before = e.funnels.clone();
    e.move_funnel(off, DVec2::new(3.0, -2.0));
    e.move_funnel(on_axis, DVec2::new(4.0, 5.0));
    Scenario::parse(&serde_json::to_string(&e).unwrap()).unwrap();
    assert_eq!(e.funnels[on_axis].centre, [0.0, before[on_axis].centre[1] + 5.0]);
    let moved: Vec<usize> = (0..e.funnels.len()).filter(|k| e.funnels[*k] != before[*k]).collect();
    assert_eq!(moved.len(), 3, "{moved:?}");
    // The same plan built without the axis is not symmetric (what the axis buys).
    let mut asym = airport();
    asym.symmetry = None;
    let m = run(&asym, Level::Levels(1), &mut |_| {}).unwrap();
    let axis = spaceframe::topology::mirror::Mirror::new(DVec2::ZERO, DVec2::Y).unwrap();
    let r = spaceframe::symmetry::report(&m.frame.nodes, &m.frame.bars, &axis);
    assert!(r.symmetry_error_m > 0.1, "{r:?}");
}

/// Drainage (paper, "The Funnels": the lean "was causing problems with drainage"): the
/// default's searched controls stand every funnel upright with nothing overhanging; from
/// no controls the search finds such controls again within a few rounds, mirrored exactly;
/// a target it cannot reach is said so, and the best round is kept.
#[test]
fn the_drainage_search_stands_every_funnel_upright() {
    use spaceframe::pipeline::drainage::search;
    let sc = airport();
    let m = run(&sc, Level::Review, &mut |_| {}).unwrap();
    let lean = |r: &spaceframe::pipeline::Report| {
        r.funnel_report.iter().map(|f| f.lean_deg).fold(0.0, f64::max)
    };
    assert_eq!(m.report.negative_slope_area, 0.0);
    assert!(lean(&m.report) < 1.0, "{}", lean(&m.report));
    let mut bare = sc.clone();
    for f in &mut bare.funnels {
        f.foot_offset = [0.0, 0.0];
        f.foot_hoops = None;
    }
    let levels = spaceframe::pipeline::Level::Review.resolution(&sc);
    let s = search(&bare, levels, 1.0, 8).unwrap();
    let first = &s.rounds[0];
    // Without controls the funnels lean by degrees (6.1 at review level) and water stands.
    // The lean is gone in two rounds; the overhang takes a round per foot-hoop step (its
    // rest factor rises by HOOP_STEP a round, to 1.10 for the worst funnel).
    assert!(first.max_lean_deg > 3.0 && first.negative_slope_area > 10.0, "{first:?}");
    assert!(s.reached && s.rounds.len() <= 8, "{:?}", s.rounds);
    let best = &s.rounds[s.best];
    assert!(best.max_lean_deg <= 1.0 && best.negative_slope_area == 0.0, "{best:?}");
    s.scenario.validate().expect("the controls are in range and mirrored");
    for (k, f) in s.scenario.funnels.iter().enumerate() {
        let j = s.scenario.funnel_partner(k).expect("every funnel has a partner");
        let g = &s.scenario.funnels[j];
        assert_eq!(g.foot_offset, [-f.foot_offset[0], f.foot_offset[1]], "funnels[{k}]");
        assert_eq!(g.foot_hoops, f.foot_hoops, "funnels[{k}]");
    }
    let unreachable = search(&bare, levels, 0.0, 2).unwrap();
    assert!(!unreachable.reached);
    let kept = &unreachable.rounds[unreachable.best];
    assert!(unreachable.rounds.iter().all(|r| r.negative_slope_area >= kept.negative_slope_area));
}

/// The airport at the paper's bar count: its review model refines a plan of its own (33 m
/// against the full model's 22 m), and a funnel leans by how its plan's grid meets its rim,
/// so the review model reads its funnels' review controls, the full model their own. A run
/// at review level equals a run of the scenario with the review controls as its own; a
/// drainage search on the review plan writes the review controls and leaves the full
/// model's; review controls out of range, or not mirrored, are refused by their path.
#[test]
fn the_review_model_on_its_own_plan_reads_its_own_drainage_controls() {
    use spaceframe::scenario::airport_paper;
    let sc = airport_paper();
    let (review_edge, full_edge) = (sc.topology.review_edge(), sc.topology.coarse_edge);
    assert_ne!(review_edge, full_edge);
    let f = &sc.funnels[0];
    assert!(f.review.is_some_and(|d| d != f.drainage()), "{f:?}");
    assert_eq!(*sc.on_plan(full_edge), sc);
    let on_review = sc.on_plan(review_edge);
    assert_eq!(on_review.funnels[0].drainage(), f.review.unwrap());
    assert_eq!(*on_review.on_plan(review_edge), *on_review, "taking it twice changes nothing");
    let mut swapped = on_review.into_owned();
    swapped.funnels.iter_mut().for_each(|f| f.review = None);
    let a = run(&sc, Level::Review, &mut |_| {}).unwrap();
    let b = run(&swapped, Level::Review, &mut |_| {}).unwrap();
    assert_eq!(a.frame.nodes, b.frame.nodes);
    assert_eq!(a.report.coarse_edge_m, review_edge);
    // Its review controls are the default's own on the same plan: the default's review.
    let default = run(&spaceframe::scenario::airport(), Level::Review, &mut |_| {}).unwrap();
    assert_eq!(a.frame.nodes, default.frame.nodes);
    let lean = a.report.funnel_report.iter().map(|f| f.lean_deg).fold(0.0, f64::max);
    assert!(lean < 0.5 && a.report.negative_slope_area == 0.0, "{lean}");
    let s = spaceframe::pipeline::drainage::search(&sc, Level::Review.resolution(&sc), 0.05, 4)
        .unwrap();
    assert!(s.reached, "{:?}", s.rounds);
    for (k, (f, g)) in s.scenario.funnels.iter().zip(&sc.funnels).enumerate() {
        assert_eq!(f.drainage(), g.drainage(), "funnels[{k}]: the full model's kept");
        let j = s.scenario.funnel_partner(k).expect("every funnel has a partner");
        let (d, e) = (f.review.unwrap(), s.scenario.funnels[j].review.unwrap());
        let image = DVec2::new(-d.foot_offset[0], d.foot_offset[1]);
        assert!(DVec2::from(e.foot_offset).distance(image) < 1e-12, "funnels[{k}]: {e:?}");
        assert_eq!(e.foot_hoops, d.foot_hoops, "funnels[{k}]");
    }
    let e = bad(|v| v["funnels"][0]["review"]["foot_offset"] = serde_json::json!([40.0, 0.0]));
    assert!(e.starts_with("funnels[0].review.foot_offset:"), "{e}");
    let mut v = serde_json::to_value(airport_paper()).unwrap();
    let k = (0..sc.funnels.len()).find(|&k| sc.funnels[k].centre[0] > 1.0).unwrap();
    v["funnels"][k]["review"]["foot_offset"][1] = serde_json::json!(0.25);
    let e = Scenario::parse(&v.to_string()).unwrap_err().to_string();
    assert!(e.contains("no mirror partner"), "{e}");
}

/// `topology.kind = voronoi` runs the whole pipeline from rings of seeds around every
/// funnel opening (the paper's alternative to the lattice): a plan other than PTQ's at the
/// same coarse edge, as mirror-symmetric, and a sound frame; the JSON says `voronoi`.
#[test]
fn a_voronoi_plan_runs_through_every_step() {
    use spaceframe::topology::ptq::PlanKind;
    let mut sc = airport();
    sc.topology.coarse_edge = 16.5;
    sc.perimeter.blend_width = 16.5;
    let ptq = run(&sc, Level::Levels(0), &mut |_| {}).unwrap();
    sc.topology.kind = PlanKind::Voronoi;
    assert!(serde_json::to_string(&sc).unwrap().contains(r#""kind":"voronoi""#));
    let vor = run(&sc, Level::Levels(0), &mut |_| {}).unwrap();
    let (p, v) = (ptq.plan.surface(), vor.plan.surface());
    assert_ne!(p.positions, v.positions, "the seeds differ");
    let ringed = sc.funnels.iter().all(|f| {
        let c = DVec2::from(f.centre);
        let near = |s: &spaceframe::topology::Surface| {
            s.positions.iter().filter(|q| q.truncate().distance(c) < f.roof_radius + 20.0).count()
        };
        near(v) >= 6
    });
    assert!(ringed, "every funnel has nodes around its rim");
    let sym = vor.report.symmetry.as_ref().expect("the default declares an axis");
    assert!(sym.symmetry_error_m < 1e-9, "{sym:?}");
    assert!(vor.report.steps[4].details["converged"].as_bool().unwrap());
    assert!(vor.report.bars > 0 && vor.report.bars != ptq.report.bars);
}

/// The airport samples its outline at 0.75 coarse edge, about as close as the plan's
/// interior settles: the sides take the outline's spacing for their columns, so their
/// panels come nearer equilateral than with samples a whole coarse edge apart (measured at
/// PTQ level 1: 12.7 against 20.7 degrees of angle deviation).
#[test]
fn sampling_the_outline_as_close_as_the_interior_makes_the_sides_panels_rounder() {
    let sides = |spacing: f64| {
        let mut sc = airport();
        sc.topology.outline_spacing = spacing;
        let m = run(&sc, Level::Levels(1), &mut |_| {}).unwrap();
        let parts = &m.report.envelope.parts;
        parts.iter().find(|p| p.name == "sides").unwrap().angle_dev_deg
    };
    let (close, whole) = (sides(airport().topology.outline_spacing), sides(1.0));
    assert!(close < 0.7 * whole, "sides' angle deviation {close} against {whole}");
}

/// One level grammar for the CLI and the page: `preview:<level>` is the drag preview of a
/// model (the same model one PTQ level down), and anything else is refused with the
/// allowed forms.
#[test]
fn levels_parse_once_for_the_cli_and_the_page() {
    let parse = |s: &str| s.parse::<Level>();
    assert_eq!(parse("review"), Ok(Level::Review));
    assert_eq!(parse("full"), Ok(Level::Full));
    assert_eq!(parse("3"), Ok(Level::Levels(3)));
    assert_eq!(parse("preview:review"), Ok(Level::BelowReview));
    assert_eq!(parse("preview:full"), Ok(Level::BelowFull));
    assert_eq!(parse("preview:2"), Ok(Level::Levels(1)));
    assert_eq!(parse("preview:0"), Ok(Level::Levels(0)));
    for bad in ["7", "x", "preview:", "preview:7", "-1"] {
        let e = parse(bad).unwrap_err();
        assert!(e.contains("0 to 6") && e.contains(&format!("{bad:?}")[1..]), "{bad}: {e}");
    }
    let sc = small();
    let below = Level::BelowReview.resolution(&sc);
    assert_eq!((below.coarse_edge, below.levels), (16.0, sc.topology.review_level - 1));
    let below = Level::BelowFull.resolution(&sc);
    assert_eq!((below.coarse_edge, below.levels), (16.0, sc.topology.full_level - 1));
}

/// A review model on its own coarse edge: the review run (and its drag preview) refine
/// `review_coarse_edge`, the full run and explicit levels `coarse_edge`; the report says
/// which edge was refined, and a bad edge is refused by its path.
#[test]
fn a_review_model_can_have_its_own_coarse_edge() {
    let mut sc = small();
    sc.topology.review_coarse_edge = Some(24.0);
    let review = run(&sc, Level::Review, &mut |_| {}).unwrap();
    let same = run(&small(), Level::Review, &mut |_| {}).unwrap();
    assert_eq!((review.report.coarse_edge_m, same.report.coarse_edge_m), (24.0, 16.0));
    assert!(review.report.bars < same.report.bars, "{} bars", review.report.bars);
    let levels = Level::Levels(sc.topology.review_level);
    let explicit = run(&sc, levels, &mut |_| {}).unwrap();
    assert_eq!(explicit.frame.nodes, same.frame.nodes);
    let below = Level::BelowReview.resolution(&sc);
    assert_eq!((below.coarse_edge, below.levels), (24.0, sc.topology.review_level - 1));
    // Round trip through JSON, and absent when unset.
    let json = serde_json::to_string(&sc).unwrap();
    assert_eq!(Scenario::parse(&json).unwrap().topology.review_coarse_edge, Some(24.0));
    assert!(!serde_json::to_string(&small()).unwrap().contains("review_coarse_edge"));
    let e = bad(|v| v["topology"]["review_coarse_edge"] = serde_json::json!(-2.0));
    assert!(e.starts_with("topology.review_coarse_edge:"), "{e}");
}
