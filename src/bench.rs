//! Benchmarks (not tests): the CLI's `bench` command prints their JSON, and
//! `scripts/bench.sh` sets the same workloads against the wasm build in the same run.

use std::time::Instant;

/// The topology benchmark's outline: a 1,000 m x 500 m plan, about 250,000 bars at
/// coarse edge 25 m and 3 PTQ levels.
pub const TOPOLOGY_OUTLINE: &str = r#"{"points": [[0, 0], [1000, 0], [1000, 500], [0, 500]], "bulges": [0, 0.2, 0, 0.2]}"#;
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
        let s = crate::topology::plan_from_json(TOPOLOGY_OUTLINE, TOPOLOGY_LEVELS, TOPOLOGY_COARSE_EDGE, false)
            .expect("the benchmark outline is valid");
        let t1 = Instant::now();
        let m = crate::metrics::metrics(&s.mesh, &s.positions, crate::metrics::DEFAULT_BIN_TOLERANCE);
        let t2 = Instant::now();
        build.push((t1 - t0).as_secs_f64() * 1e3);
        metrics.push((t2 - t1).as_secs_f64() * 1e3);
        counts = (m.bars, m.vertices);
    }
    serde_json::json!({
        "bars": counts.0, "vertices": counts.1,
        "build_ms": median(build), "metrics_ms": median(metrics), "runs": runs,
        "workload": {"outline": TOPOLOGY_OUTLINE, "levels": TOPOLOGY_LEVELS, "coarse_edge": TOPOLOGY_COARSE_EDGE},
    })
}

/// The relaxation benchmark's net: `cells x cells` squares of side 1 m, triangulated along
/// one diagonal, boundary fixed, 1 N down at every free node, force density 1 N/m expressed
/// as stiffness k = 1 with zero rest length. 288 cells give 83,521 nodes and 249,408 bars.
/// Returns the network and the force-density reference heights (conjugate gradients on
/// the Laplacian system, solved to 1e-13 relative residual).
pub fn square_net(cells: usize) -> (crate::relax::Network, Vec<f64>) {
    use glam::DVec3;
    let n = cells + 1;
    let id = |i: usize, j: usize| (i * n + j) as u32;
    let nodes: Vec<DVec3> = (0..n).flat_map(|i| (0..n).map(move |j| DVec3::new(i as f64, j as f64, 0.0))).collect();
    let mut bars = Vec::with_capacity(3 * cells * cells + 2 * cells);
    for i in 0..n {
        for j in 0..n {
            if i < cells {
                bars.push([id(i, j), id(i + 1, j)]);
            }
            if j < cells {
                bars.push([id(i, j), id(i, j + 1)]);
            }
            if i < cells && j < cells {
                bars.push([id(i, j), id(i + 1, j + 1)]);
            }
        }
    }
    let m = bars.len();
    let mut net = crate::relax::Network::new(nodes, bars);
    net.stiffness = vec![1.0; m];
    let boundary = |k: usize| {
        let (i, j) = (k / n, k % n);
        i == 0 || j == 0 || i == cells || j == cells
    };
    net.loads = (0..n * n).map(|k| if boundary(k) { DVec3::ZERO } else { DVec3::new(0.0, 0.0, -1.0) }).collect();
    for k in 0..n * n {
        if boundary(k) {
            net.fix(k as u32);
        }
    }
    // Reference: sum_j (z_j - z_i) = 1 at free nodes (q = 1), z = 0 on the boundary; the
    // planar x, y stay put by symmetry. Solve A z = b with A the graph Laplacian (SPD).
    let mut adj = vec![Vec::new(); n * n];
    for &[a, b] in &net.bars {
        adj[a as usize].push(b as usize);
        adj[b as usize].push(a as usize);
    }
    let free: Vec<bool> = (0..n * n).map(|k| !boundary(k)).collect();
    let apply = |z: &[f64], out: &mut [f64]| {
        for i in 0..z.len() {
            out[i] = if free[i] { adj[i].iter().map(|&j| z[i] - if free[j] { z[j] } else { 0.0 }).sum() } else { 0.0 };
        }
    };
    let b: Vec<f64> = (0..n * n).map(|k| if free[k] { -1.0 } else { 0.0 }).collect();
    let mut z = vec![0.0; n * n];
    let mut r = b.clone();
    let mut p = r.clone();
    let mut ap = vec![0.0; n * n];
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let b2 = dot(&b, &b);
    let mut rr = b2;
    for _ in 0..100_000 {
        if rr <= 1e-26 * b2 {
            break;
        }
        apply(&p, &mut ap);
        let alpha = rr / dot(&p, &ap);
        for i in 0..z.len() {
            z[i] += alpha * p[i];
            r[i] -= alpha * ap[i];
        }
        let rr_new = dot(&r, &r);
        for i in 0..p.len() {
            p[i] = r[i] + rr_new / rr * p[i];
        }
        rr = rr_new;
    }
    // A z = b with A = -Laplacian means sum_j (z_i - z_j) = -1, i.e. the net sags.
    (net, z)
}

/// Largest |z - reference| over the nodes (and |x, y| drift), m.
pub fn max_deviation(x: &[glam::DVec3], reference: &[f64], cells: usize) -> f64 {
    let n = cells + 1;
    x.iter()
        .enumerate()
        .map(|(k, p)| {
            let (i, j) = ((k / n) as f64, (k % n) as f64);
            (p.z - reference[k]).abs().max((p.x - i).abs()).max((p.y - j).abs())
        })
        .fold(0.0, f64::max)
}

/// Native relaxation benchmark: ns per bar-iteration over `iters` iterations, then the
/// time and iterations until the deviation from the force-density solution is below
/// 1e-5 of the span (checked every 50 iterations, up to `cap` iterations).
pub fn relax(cells: usize, iters: usize, cap: usize) -> serde_json::Value {
    let (net, reference) = square_net(cells);
    let settings = crate::relax::Settings { max_iterations: usize::MAX, tolerance: 0.0, relative_tolerance: 0.0, ..Default::default() };
    let mut r = crate::relax::Relaxation::new(&net, &settings).expect("the benchmark net is valid");
    let t0 = Instant::now();
    r.step(iters).expect("no divergence");
    let per_iter = t0.elapsed().as_secs_f64() / iters as f64;
    let bars = net.bars.len();
    let mut r = crate::relax::Relaxation::new(&net, &settings).expect("the benchmark net is valid");
    let span = cells as f64;
    let t0 = Instant::now();
    let mut done = 0;
    let mut dev = f64::INFINITY;
    while done < cap {
        r.step(50).expect("no divergence");
        done += 50;
        dev = max_deviation(r.positions(), &reference, cells);
        if dev < 1e-5 * span {
            break;
        }
    }
    serde_json::json!({
        "nodes": net.nodes.len(), "bars": bars,
        "ns_per_bar_iteration": per_iter * 1e9 / bars as f64,
        "ms_per_iteration": per_iter * 1e3,
        "to_equilibrium": {"iterations": done, "ms": t0.elapsed().as_secs_f64() * 1e3, "max_deviation_over_span": dev / span, "reached": dev < 1e-5 * span},
    })
}
