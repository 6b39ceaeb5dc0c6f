//! Benchmarks (not tests): the CLI's `bench` command prints their JSON, and
//! `scripts/bench.sh` sets the same workloads against the wasm build in the same run.

use web_time::Instant;

/// The topology benchmark's outline: a 1,000 m x 500 m plan, about 250,000 bars at
/// coarse edge 25 m and 3 PTQ levels.
pub const TOPOLOGY_OUTLINE: &str =
    r#"{"points": [[0, 0], [1000, 0], [1000, 500], [0, 500]], "bulges": [0, 0.2, 0, 0.2]}"#;
/// PTQ levels of the topology benchmark.
pub const TOPOLOGY_LEVELS: u32 = 3;
/// Coarse edge of the topology benchmark (m).
pub const TOPOLOGY_COARSE_EDGE: f64 = 25.0;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

/// Builds the benchmark plan `runs` times; median build and metrics times in ms.
pub fn topology(runs: usize) -> serde_json::Value {
    let (mut build, mut metrics) = (Vec::new(), Vec::new());
    let mut counts = (0, 0);
    for _ in 0..runs.max(1) {
        let t0 = Instant::now();
        let s = crate::topology::plan_from_json(
            TOPOLOGY_OUTLINE,
            TOPOLOGY_LEVELS,
            TOPOLOGY_COARSE_EDGE,
            false,
        )
        .expect("the benchmark outline is valid");
        let t1 = Instant::now();
        let m =
            crate::metrics::metrics(&s.mesh, &s.positions, crate::metrics::DEFAULT_BIN_TOLERANCE);
        let t2 = Instant::now();
        build.push((t1 - t0).as_secs_f64() * 1e3);
        metrics.push((t2 - t1).as_secs_f64() * 1e3);
        counts = (m.bars, m.vertices);
    }
    serde_json::json!({
        "bars": counts.0, "vertices": counts.1,
        "build_ms": median(build), "metrics_ms": median(metrics), "runs": runs,
        "workload": {"outline": TOPOLOGY_OUTLINE, "levels": TOPOLOGY_LEVELS,
            "coarse_edge": TOPOLOGY_COARSE_EDGE},
    })
}

/// The relaxation benchmark's nets, coarsest first, and the PTQ records between them: a
/// square of `coarse_cells` cells of side `2^levels` m, each split along one diagonal, then
/// `levels` PTQ levels, so the finest net has unit cells. 9 cells and 5 levels give the
/// 289 x 289 net: 83,521 nodes and 249,408 bars. Boundary fixed; at every level stiffness
/// k = 1 N/m with zero rest length (force density 1) and a load of 1 N/m^2 as nodal loads
/// (the cell area at that level) pointing down, so every level models the same membrane.
pub fn square_levels(
    coarse_cells: usize,
    levels: u32,
) -> (Vec<crate::relax::Network>, Vec<crate::topology::ptq::LevelRecord>) {
    use glam::DVec3;
    let spacing = (1u64 << levels) as f64;
    let n = coarse_cells + 1;
    let id = |i: usize, j: usize| (i * n + j) as u32;
    let positions: Vec<DVec3> = (0..n)
        .flat_map(|i| (0..n).map(move |j| DVec3::new(i as f64 * spacing, j as f64 * spacing, 0.0)))
        .collect();
    let mut tris = Vec::new();
    for i in 0..coarse_cells {
        for j in 0..coarse_cells {
            tris.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            tris.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    let side = coarse_cells as f64 * spacing;
    let boundary = crate::topology::outline::Outline::rectangle(side, side)
        .validate()
        .expect("a square is a valid outline");
    let mut surface = crate::topology::Surface::new(positions, &tris)
        .expect("a triangulated grid is a valid mesh");
    let mut params = vec![None; surface.positions.len()];
    let mut surfaces = vec![surface.clone()];
    let mut records = Vec::new();
    for _ in 0..levels {
        let (fine, fine_params, rec) =
            crate::topology::ptq::subdivide(&surface, &params, &boundary)
                .expect("PTQ of a valid mesh");
        surfaces.push(fine.clone());
        records.push(rec);
        surface = fine;
        params = fine_params;
    }
    let nets = surfaces
        .iter()
        .enumerate()
        .map(|(level, s)| {
            let h = spacing / (1u64 << level) as f64;
            let mut net = crate::relax::Network::new(s.positions.clone(), s.mesh.edge_list());
            net.stiffness = vec![1.0; net.bars.len()];
            net.loads = s
                .mesh
                .vertices()
                .map(|v| {
                    if s.mesh.is_boundary_vertex(v) {
                        DVec3::ZERO
                    } else {
                        DVec3::new(0.0, 0.0, -h * h)
                    }
                })
                .collect();
            for v in s.mesh.vertices() {
                if s.mesh.is_boundary_vertex(v) {
                    net.fix(v.index() as u32);
                }
            }
            net
        })
        .collect();
    (nets, records)
}

/// The force-density solution of a network with zero rest lengths and prestress (bar force
/// (k + q) L), by conjugate gradients on each coordinate's linear system
/// sum_j q_ij (x_j - x_i) + p_i = 0 at free nodes (Schek 1974), to 1e-13 relative residual.
/// Fully fixed nodes stay put; partial supports are not supported here.
pub fn force_density_solution(net: &crate::relax::Network) -> Vec<glam::DVec3> {
    let n = net.nodes.len();
    let mut fixed = vec![false; n];
    for s in &net.supports {
        fixed[s.node as usize] = true;
    }
    let q: Vec<f64> = net.stiffness.iter().zip(&net.force_density).map(|(k, q)| k + q).collect();
    let mut out = net.nodes.clone();
    for axis in 0..3 {
        // A x = b on free nodes: A = weighted Laplacian, b = load + fixed neighbours' pull.
        let mut b = vec![0.0; n];
        for i in 0..n {
            if !fixed[i] {
                b[i] = net.loads.get(i).map_or(0.0, |l| l[axis]);
            }
        }
        for (e, &[i, j]) in net.bars.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            if !fixed[i] && fixed[j] {
                b[i] += q[e] * net.nodes[j][axis];
            }
            if !fixed[j] && fixed[i] {
                b[j] += q[e] * net.nodes[i][axis];
            }
        }
        let apply = |x: &[f64], out: &mut [f64]| {
            out.iter_mut().for_each(|o| *o = 0.0);
            for (e, &[i, j]) in net.bars.iter().enumerate() {
                let (i, j) = (i as usize, j as usize);
                if !fixed[i] {
                    out[i] += q[e] * (x[i] - if fixed[j] { 0.0 } else { x[j] });
                }
                if !fixed[j] {
                    out[j] += q[e] * (x[j] - if fixed[i] { 0.0 } else { x[i] });
                }
            }
        };
        let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(x, y)| x * y).sum::<f64>();
        let mut x: Vec<f64> =
            (0..n).map(|i| if fixed[i] { 0.0 } else { net.nodes[i][axis] }).collect();
        let mut ax = vec![0.0; n];
        apply(&x, &mut ax);
        let mut r: Vec<f64> = (0..n).map(|i| b[i] - ax[i]).collect();
        let mut p = r.clone();
        let b2 = dot(&b, &b).max(1e-300);
        let mut rr = dot(&r, &r);
        for _ in 0..10 * n + 100 {
            if rr <= 1e-26 * b2 {
                break;
            }
            apply(&p, &mut ax);
            let alpha = rr / dot(&p, &ax);
            for i in 0..n {
                x[i] += alpha * p[i];
                r[i] -= alpha * ax[i];
            }
            let rr_new = dot(&r, &r);
            let beta = rr_new / rr;
            for i in 0..n {
                p[i] = r[i] + beta * p[i];
            }
            rr = rr_new;
        }
        for i in 0..n {
            if !fixed[i] {
                out[i][axis] = x[i];
            }
        }
    }
    out
}

/// Largest distance between two sets of positions, m.
pub fn max_deviation(x: &[glam::DVec3], reference: &[glam::DVec3]) -> f64 {
    x.iter().zip(reference).map(|(p, r)| p.distance(*r)).fold(0.0, f64::max)
}

/// Settings of the benchmark's coarse levels: relaxed to 1e-8 of the load norm.
pub fn coarse_settings() -> crate::relax::Settings {
    crate::relax::Settings {
        max_iterations: 20_000,
        tolerance: 0.0,
        relative_tolerance: 1e-8,
        ..Default::default()
    }
}

/// Native relaxation benchmark on the 289 x 289 net (9 coarse cells, 5 levels):
/// - ns per bar-iteration: the median and the best of 9 runs of `iters / 9` fine
///   iterations, after 50 warm-up iterations (the machine is shared, so single runs are
///   noisy; the best run is the hardware's figure, the median the typical one);
/// - single level: iterations and time until the deviation from the force-density solution
///   is below 1e-5 of the span (checked every 50 iterations, up to `cap`);
/// - coarse to fine: the same, after relaxing the coarse levels (their time included).
pub fn relax(coarse_cells: usize, levels: u32, iters: usize, cap: usize) -> serde_json::Value {
    let (nets, records) = square_levels(coarse_cells, levels);
    let fine = nets.last().expect("at least one level");
    let reference = force_density_solution(fine);
    let span = fine.nodes.iter().map(|p| p.x).fold(0.0, f64::max);
    let unbounded = crate::relax::Settings {
        max_iterations: usize::MAX,
        tolerance: 0.0,
        relative_tolerance: 0.0,
        ..Default::default()
    };
    let (per_iter, best) = time_iterations(fine, &unbounded, iters);
    let bars = fine.bars.len();
    let until = |r: &mut crate::relax::Relaxation| {
        let mut dev = max_deviation(r.positions(), &reference);
        while dev >= 1e-5 * span && r.iterations() < cap {
            r.step(50).expect("no divergence");
            dev = max_deviation(r.positions(), &reference);
        }
        dev
    };
    let t0 = Instant::now();
    let mut single =
        crate::relax::Relaxation::new(fine, &unbounded).expect("the benchmark net is valid");
    let dev_single = until(&mut single);
    let ms_single = t0.elapsed().as_secs_f64() * 1e3;

    let t0 = Instant::now();
    let fine_start = crate::relax::Settings { max_iterations: 0, ..unbounded.clone() };
    let mut lv = crate::relax::relax_levels(&nets, &records, &coarse_settings(), &fine_start)
        .expect("the benchmark nets are valid");
    let coarse_ms = t0.elapsed().as_secs_f64() * 1e3;
    let coarse_iterations: Vec<usize> =
        lv.per_level[..lv.per_level.len() - 1].iter().map(|p| p.iteration).collect();
    lv.relaxation.set_max_iterations(usize::MAX);
    let dev_c2f = until(&mut lv.relaxation);
    let ms_c2f = t0.elapsed().as_secs_f64() * 1e3;
    let multigrid = multigrid_figures(&nets, &records, &unbounded, &reference, span);
    let reached = |dev: f64| dev < 1e-5 * span;
    serde_json::json!({
        "multigrid": multigrid,
        "nodes": fine.nodes.len(), "bars": bars, "coarse_cells": coarse_cells, "levels": levels,
        "ns_per_bar_iteration": per_iter * 1e9 / bars as f64,
        "ns_per_bar_iteration_best": best * 1e9 / bars as f64,
        "ms_per_iteration": per_iter * 1e3,
        "single_level": {"iterations": single.iterations(), "ms": ms_single,
            "max_deviation_over_span": dev_single / span, "reached": reached(dev_single)},
        "coarse_to_fine": {"coarse_iterations": coarse_iterations, "coarse_ms": coarse_ms,
            "fine_iterations": lv.relaxation.iterations(), "ms": ms_c2f,
            "max_deviation_over_span": dev_c2f / span, "reached": reached(dev_c2f)},
    })
}

/// Seconds per fine iteration: the median and the best of 9 runs of `iters / 9`
/// iterations, after 50 warm-up iterations (as for the JIT in wasm).
fn time_iterations(
    fine: &crate::relax::Network,
    settings: &crate::relax::Settings,
    iters: usize,
) -> (f64, f64) {
    let mut r = crate::relax::Relaxation::new(fine, settings).expect("the benchmark net is valid");
    r.step(50).expect("no divergence");
    let chunk = (iters / 9).max(1);
    let runs: Vec<f64> = (0..9)
        .map(|_| {
            let t0 = Instant::now();
            r.step(chunk).expect("no divergence");
            t0.elapsed().as_secs_f64() / chunk as f64
        })
        .collect();
    let best = runs.iter().copied().fold(f64::INFINITY, f64::min);
    (median(runs), best)
}

/// Multigrid to equilibrium (deviation below 1e-5 of the span, at most 200 cycles), 3 times:
/// the median time (the wasm side does the same) with the last run's cycles.
fn multigrid_figures(
    nets: &[crate::relax::Network],
    records: &[crate::topology::ptq::LevelRecord],
    unbounded: &crate::relax::Settings,
    reference: &[glam::DVec3],
    span: f64,
) -> serde_json::Value {
    let mg_settings = crate::relax::MultigridSettings::default();
    let mut mg_runs = Vec::new();
    let (mut mg, mut dev_mg);
    loop {
        let t0 = Instant::now();
        mg = crate::relax::Multigrid::new(
            nets,
            records,
            &coarse_settings(),
            unbounded,
            &mg_settings,
        )
        .expect("the benchmark nets are valid");
        dev_mg = max_deviation(mg.finest().positions(), reference);
        while dev_mg >= 1e-5 * span && mg.cycles() < 200 {
            mg.cycle().expect("no divergence");
            dev_mg = max_deviation(mg.finest().positions(), reference);
        }
        mg_runs.push(t0.elapsed().as_secs_f64() * 1e3);
        if mg_runs.len() == 3 {
            break;
        }
    }
    serde_json::json!({"cycles": mg.cycles(), "fine_iterations": mg.finest().iterations(),
        "ms": median(mg_runs), "settings": mg_settings,
        "max_deviation_over_span": dev_mg / span, "reached": dev_mg < 1e-5 * span})
}

/// ODT benchmark: the topology benchmark's plan (about 268,000 bars), lifted into a dome so
/// the reference-form projection does real work, and `sweeps` ODT sweeps with the boundary
/// sliding on its curve; milliseconds per sweep and the edge-length CV before and after.
pub fn smooth(sweeps: usize) -> serde_json::Value {
    let mut s = crate::topology::plan_from_json(
        TOPOLOGY_OUTLINE,
        TOPOLOGY_LEVELS,
        TOPOLOGY_COARSE_EDGE,
        false,
    )
    .expect("the benchmark outline is valid");
    for p in &mut s.positions {
        let (u, v) = (p.x / 1000.0 - 0.5, p.y / 500.0 - 0.5);
        p.z = 40.0 * (1.0 - 4.0 * u * u) * (1.0 - 4.0 * v * v);
    }
    let before =
        crate::metrics::metrics(&s.mesh, &s.positions, crate::metrics::DEFAULT_BIN_TOLERANCE);
    let t0 = Instant::now();
    let constraints = crate::smooth::Constraints::boundary(&s.mesh, &s.positions, false, 30.0);
    let settings = crate::smooth::SmoothSettings {
        tolerance: 0.0,
        max_iterations: sweeps,
        ..Default::default()
    };
    let mut smoother = crate::smooth::Smoother::new(&s.mesh, &s.positions, constraints, &settings)
        .expect("valid input");
    let setup_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t0 = Instant::now();
    let p = smoother.step(sweeps);
    let per_sweep = t0.elapsed().as_secs_f64() * 1e3 / sweeps.max(1) as f64;
    let after = crate::metrics::metrics(
        &s.mesh,
        smoother.positions(),
        crate::metrics::DEFAULT_BIN_TOLERANCE,
    );
    serde_json::json!({
        "bars": before.bars, "vertices": before.vertices, "sweeps": sweeps,
        "setup_ms": setup_ms, "ms_per_sweep": per_sweep,
        "cv_before": before.edge_length_cv, "cv_after": after.edge_length_cv,
            "last_max_move": p.max_move,
        "checksum": format!("{:016x}", crate::buffers::geometry_checksum(smoother.positions(),
            &[])),
    })
}
