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
