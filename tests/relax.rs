//! Dynamic relaxation checked against outside references: the discrete chain, the square
//! membrane under pressure, COMPAS's force-density solver, and hand-solved springs.

use glam::DVec3;
use spaceframe::relax::{
    relax, Anchor, AreaLoads, Constraint, Network, NetworkError, NetworkFile, RelaxError, Settings,
    Status,
};

fn tight() -> Settings {
    Settings {
        max_iterations: 200_000,
        tolerance: 1e-10,
        relative_tolerance: 0.0,
        ..Default::default()
    }
}

#[test]
fn discrete_chain_matches_the_closed_form() {
    // n equal segments, force density q, nodal load -P, level supports:
    // z_i = (P / 2q) i (i - n).
    let (n, q, p, a) = (12usize, 3.0, 2.0, 1.5);
    let nodes = (0..=n).map(|i| DVec3::new(i as f64 * a, 0.0, 0.0)).collect();
    let bars = (0..n as u32).map(|i| [i, i + 1]).collect();
    let mut net = Network::new(nodes, bars);
    net.force_density = vec![q; n];
    net.loads = (0..=n)
        .map(|i| if i == 0 || i == n { DVec3::ZERO } else { DVec3::new(0.0, 0.0, -p) })
        .collect();
    net.fix(0);
    net.fix(n as u32);
    let (r, prog) = relax(&net, &tight()).unwrap();
    assert_eq!(prog.status, Status::Converged, "{prog:?}");
    for (i, x) in r.positions().iter().enumerate() {
        let z = p / (2.0 * q) * i as f64 * (i as f64 - n as f64);
        assert!((x.z - z).abs() < 1e-9, "node {i}: {} vs {z}", x.z);
        assert!((x.x - i as f64 * a).abs() < 1e-9);
    }
    assert!(prog.resets > 0, "kinetic damping found energy peaks");
}

/// A square grid of bars (no diagonals), side `a`, n x n cells, uniform force density T
/// (the 5-point Laplacian), loaded by pressure `p` as nodal loads p h^2.
fn membrane(n: usize, a: f64, t: f64, p: f64) -> f64 {
    let h = a / n as f64;
    let id = |i: usize, j: usize| (i * (n + 1) + j) as u32;
    let mut nodes = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            nodes.push(DVec3::new(i as f64 * h, j as f64 * h, 0.0));
        }
    }
    let mut bars = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            if i < n {
                bars.push([id(i, j), id(i + 1, j)]);
            }
            if j < n {
                bars.push([id(i, j), id(i, j + 1)]);
            }
        }
    }
    let m = bars.len();
    let mut net = Network::new(nodes, bars);
    net.force_density = vec![t; m];
    net.loads = vec![DVec3::new(0.0, 0.0, p * h * h); (n + 1) * (n + 1)];
    for i in 0..=n {
        for j in 0..=n {
            if i == 0 || j == 0 || i == n || j == n {
                net.fix(id(i, j));
            }
        }
    }
    let settings = Settings {
        max_iterations: 500_000,
        tolerance: 1e-9 * p * h * h,
        relative_tolerance: 0.0,
        ..Default::default()
    };
    let (r, prog) = relax(&net, &settings).unwrap();
    assert_eq!(prog.status, Status::Converged);
    r.positions()[id(n / 2, n / 2) as usize].z
}

#[test]
fn square_membrane_centre_deflection_approaches_the_series_solution() {
    // w_centre = 0.07367 p a^2 / T for a uniformly tensioned square membrane.
    let (a, t, p) = (10.0, 1000.0, 5.0);
    let exact = 0.07367 * p * a * a / t;
    let errs: Vec<f64> =
        [8, 16, 32].iter().map(|&n| (membrane(n, a, t, p) - exact).abs() / exact).collect();
    assert!(errs[0] > errs[1] && errs[1] > errs[2], "error falls with refinement: {errs:?}");
    assert!(errs[2] < 0.01, "within 1 % on the fine mesh: {errs:?}");
}

#[test]
fn anchor_and_spring_solved_by_hand() {
    // Node 0 fixed at the origin; node 1 joined by a spring k = 100, L0 = 1, and anchored
    // by a soft spring kappa = 50 to (3, 0, 0). Equilibrium on the x axis:
    // k (x - 1) = kappa (3 - x)  =>  x = (k + 3 kappa) / (k + kappa) = 250 / 150.
    let mut net = Network::new(vec![DVec3::ZERO, DVec3::new(2.0, 0.0, 0.0)], vec![[0, 1]]);
    net.stiffness = vec![100.0];
    net.rest_length = vec![1.0];
    net.fix(0);
    net.anchors.push(Anchor { node: 1, target: [3.0, 0.0, 0.0], stiffness: 50.0 });
    let (r, prog) = relax(&net, &tight()).unwrap();
    assert!(r.is_converged());
    assert!((r.positions()[1].x - 250.0 / 150.0).abs() < 1e-9, "{:?} {prog:?}", r.positions()[1]);
    assert!((r.bar_forces()[0] - 100.0 * (250.0 / 150.0 - 1.0)).abs() < 1e-7);
}

#[test]
fn sliding_on_a_plane_and_a_polyline() {
    // A node hanging from a fixed point by a spring, sliding on the plane z = -1: it ends
    // right below the support (the spring pulls it along the plane).
    let mut net = Network::new(vec![DVec3::ZERO, DVec3::new(0.7, 0.3, -1.0)], vec![[0, 1]]);
    net.stiffness = vec![10.0];
    net.fix(0);
    net.constraint_geometry
        .push(Constraint::Plane { point: [0.0, 0.0, -1.0], normal: [0.0, 0.0, 1.0] });
    net.sliding.push((1, 0));
    let (r, _) = relax(&net, &tight()).unwrap();
    assert!(r.positions()[1].distance(DVec3::new(0.0, 0.0, -1.0)) < 1e-6, "{:?}", r.positions()[1]);
    // On a polyline from (-2, 1, 0) to (2, 1, 0): the closest point to the support is (0, 1, 0).
    net.constraint_geometry[0] =
        Constraint::Polyline { points: vec![[-2.0, 1.0, 0.0], [2.0, 1.0, 0.0]] };
    let (r, _) = relax(&net, &tight()).unwrap();
    assert!(r.positions()[1].distance(DVec3::new(0.0, 1.0, 0.0)) < 1e-6, "{:?}", r.positions()[1]);
}

#[test]
fn gravity_per_area_on_a_flat_triangle_net() {
    // A triangulated square net under gravity per area: the vertical support reactions
    // balance gravity over the free nodes' tributary areas.
    let s = spaceframe::topology::ptq::ptq(
        &spaceframe::topology::outline::Outline::rectangle(20.0, 20.0),
        &Default::default(),
    )
    .unwrap();
    let surf = s.surface();
    let mut net = Network::new(surf.positions.clone(), surf.mesh.edge_list());
    net.force_density = vec![100.0; net.bars.len()];
    for v in surf.mesh.vertices() {
        if surf.mesh.is_boundary_vertex(v) {
            net.fix(v.index() as u32);
        }
    }
    net.area_loads = Some(AreaLoads {
        faces: surf.mesh.triangles(),
        gravity: [0.0, 0.0, -10.0],
        ..Default::default()
    });
    let (r, prog) = relax(&net, &Settings { tolerance: 1e-8, ..tight() }).unwrap();
    assert!(r.is_converged(), "{prog:?}");
    // The bars carry to the supports what lands on the free nodes: gravity times their
    // tributary areas (a third of each adjacent face, at the relaxed form).
    let mut free_area = 0.0;
    for f in surf.mesh.faces() {
        let vs = surf.mesh.face_vertices(f);
        let [a, b, c] = vs.map(|v| r.positions()[v.index()]);
        let third = (b - a).cross(c - a).length() / 6.0;
        free_area +=
            third * vs.iter().filter(|&&v| !surf.mesh.is_boundary_vertex(v)).count() as f64;
    }
    let area = free_area;
    let mut reaction = 0.0;
    for (e, &[a, b]) in net.bars.iter().enumerate() {
        let (fa, fb) = (
            surf.mesh.is_boundary_vertex(spaceframe::mesh::VertexId::new(a as usize)),
            surf.mesh.is_boundary_vertex(spaceframe::mesh::VertexId::new(b as usize)),
        );
        if fa == fb {
            continue;
        }
        let (sup, free) = if fa { (a, b) } else { (b, a) };
        let d = r.positions()[free as usize] - r.positions()[sup as usize];
        reaction += r.bar_forces()[e] * d.z / d.length();
    }
    assert!(
        (reaction + 10.0 * area).abs() < 1e-4 * 10.0 * area,
        "reaction {reaction} vs load {}",
        10.0 * area
    );
}

#[test]
fn force_density_equivalence_with_compas_fd() {
    // Reference produced by scripts/compas_reference.py with compas_fd 0.5.4's fd_numpy.
    let reference: serde_json::Value =
        serde_json::from_str(include_str!("golden/compas_fd_square.json")).unwrap();
    let file: NetworkFile = serde_json::from_value(reference["network"].clone()).unwrap();
    let mut net = file.to_network().unwrap();
    // Zero rest length and stiffness q: force k L = q L, the force-density solution.
    net.stiffness = net.force_density.clone();
    net.force_density = vec![0.0; net.bars.len()];
    let (r, prog) = relax(&net, &Settings { tolerance: 1e-11, ..tight() }).unwrap();
    assert!(r.is_converged(), "{prog:?}");
    let span = reference["span"].as_f64().unwrap();
    let expected: Vec<[f64; 3]> = serde_json::from_value(reference["xyz"].clone()).unwrap();
    let worst = r
        .positions()
        .iter()
        .zip(&expected)
        .map(|(p, e)| p.distance(DVec3::from(*e)))
        .fold(0.0, f64::max);
    assert!(worst < 1e-6 * span, "max deviation {worst} m on a span of {span} m");
}

#[test]
fn bad_networks_are_refused_before_solving() {
    let base = || {
        let mut n = Network::new(vec![DVec3::ZERO, DVec3::X, DVec3::Y], vec![[0, 1], [1, 2]]);
        n.stiffness = vec![1.0; 2];
        n.fix(0);
        n
    };
    let err = |n: Network| match relax(&n, &Settings::default()) {
        Err(RelaxError::Network(e)) => e,
        other => panic!("expected a network error, got {:?}", other.map(|(_, p)| p)),
    };
    let mut n = base();
    n.bars[1] = [1, 7];
    assert_eq!(
        err(n),
        NetworkError::IndexOutOfRange { field: "bars", element: 1, index: 7, count: 3 }
    );
    let mut n = base();
    n.nodes[2].y = f64::NAN;
    assert_eq!(err(n), NetworkError::NonFinite { field: "nodes", element: 2 });
    let mut n = base();
    n.bars[0] = [1, 1];
    assert_eq!(err(n), NetworkError::SelfBar { bar: 0, node: 1 });
    let mut n = base();
    n.supports.clear();
    assert_eq!(err(n), NetworkError::Mechanism(0));
    let mut n = base();
    n.stiffness[1] = -2.0;
    assert_eq!(err(n), NetworkError::Negative { field: "stiffness", element: 1, value: -2.0 });
    let mut n = base();
    n.nodes.push(DVec3::Z); // a loose node
    assert_eq!(err(n), NetworkError::Mechanism(3));
}

#[test]
fn coarse_to_fine_and_multigrid_reach_the_force_density_solution_faster() {
    use spaceframe::bench::{
        coarse_settings, force_density_solution, max_deviation, square_levels,
    };
    use spaceframe::relax::{relax_levels, Multigrid, MultigridSettings, Relaxation};
    // 6 coarse cells, 3 PTQ levels: a 49 x 49 net.
    let (nets, records) = square_levels(6, 3);
    let fine = nets.last().unwrap();
    let reference = force_density_solution(fine);
    let span = 48.0;
    let target = 1e-7 * span;
    let open = Settings {
        max_iterations: 1_000_000,
        tolerance: 0.0,
        relative_tolerance: 0.0,
        ..Default::default()
    };
    let until = |r: &mut Relaxation| {
        while max_deviation(r.positions(), &reference) >= target {
            r.step(10).unwrap();
            assert!(r.iterations() < 100_000, "no convergence");
        }
        r.iterations()
    };
    let single = until(&mut Relaxation::new(fine, &open).unwrap());
    let mut lv = relax_levels(
        &nets,
        &records,
        &coarse_settings(),
        &Settings { max_iterations: 0, ..open.clone() },
    )
    .unwrap();
    lv.relaxation.set_max_iterations(1_000_000);
    let nested = until(&mut lv.relaxation);
    let tight_coarse = Settings { relative_tolerance: 1e-10, ..coarse_settings() };
    let mut mg =
        Multigrid::new(&nets, &records, &tight_coarse, &open, &MultigridSettings::default())
            .unwrap();
    while max_deviation(mg.finest().positions(), &reference) >= target {
        mg.cycle().unwrap();
        assert!(mg.cycles() < 50, "multigrid does not converge");
    }
    let multigrid = mg.finest().iterations();
    assert!(nested < single, "nested iteration {nested} vs single level {single}");
    assert!(
        multigrid * 5 < single,
        "multigrid {multigrid} fine iterations vs single level {single}"
    );
    // Supports never move.
    for s in &fine.supports {
        assert_eq!(mg.finest().positions()[s.node as usize], fine.nodes[s.node as usize]);
    }
}
