//! Library tests inside a dedicated Web Worker, where the studio's solver runs.
#![cfg(target_arch = "wasm32")]

use wasm_bindgen_test::*;

wasm_bindgen_test_configure!(run_in_dedicated_worker);

#[wasm_bindgen_test]
fn worker_builds_the_same_geometry_as_native() {
    let s = spaceframe::demo::test_surface(10, 8.0).unwrap();
    let flat = spaceframe::buffers::FlatModel::from_surface(&s);
    assert_eq!(
        format!("{:016x}", flat.checksum),
        include_str!("golden/test_surface_10_8.checksum").trim()
    );
}

#[wasm_bindgen_test]
fn worker_builds_a_large_patch() {
    let s = spaceframe::topology::hex_patch(100, 1.0).unwrap();
    s.mesh.validate().unwrap();
    assert_eq!(s.mesh.edge_count(), 3 * 100 * 301);
}

#[wasm_bindgen_test]
fn worker_builds_the_pier_plan_bit_identical_to_native() {
    let s = spaceframe::topology::plan_from_json(
        include_str!("../examples/outline-pier.json"),
        2,
        12.0,
        false,
    )
    .unwrap();
    s.mesh.validate().unwrap();
    let flat = spaceframe::buffers::FlatModel::from_surface(&s);
    assert_eq!(
        format!("{:016x}", flat.checksum),
        include_str!("golden/plan_pier_k2.checksum").trim()
    );
}

#[wasm_bindgen_test]
fn worker_relaxes_the_chain_step_by_step() {
    let settings = Some(r#"{"tolerance": 1e-12}"#.to_string());
    let mut r = spaceframe::wasm::Relaxer::new(include_str!("../examples/chain.json"), settings)
        .map_err(|_| "network")
        .unwrap();
    let mut calls = 0;
    while !r.is_converged() {
        r.step(20).map_err(|_| "step").unwrap();
        calls += 1;
        assert!(calls < 1000, "no convergence");
    }
    let x = r.positions();
    for i in 0..5 {
        let z = 0.25 * i as f64 * (i as f64 - 4.0);
        assert!((x[3 * i + 2] - z).abs() < 1e-9, "node {i}: {}", x[3 * i + 2]);
    }
    assert!(
        spaceframe::wasm::Relaxer::new(r#"{"nodes": [[0,0,0]], "bars": [[0,0]]}"#, None).is_err()
    );
}

#[allow(dead_code)] // each test binary uses part of the shared cases
#[path = "cases.rs"]
mod cases;

#[wasm_bindgen_test]
fn worker_smooths_the_pier_bit_identical_to_native() {
    let (s, x) = cases::smoothed_pier();
    assert_eq!(cases::checksum(&s, &x), include_str!("golden/smoothed_pier.checksum").trim());
}

#[wasm_bindgen_test]
fn worker_runs_both_scenarios_bit_identical_to_native() {
    for (sc, golden) in [
        (spaceframe::scenario::small(), include_str!("golden/small_review.checksum")),
        (spaceframe::scenario::airport(), include_str!("golden/airport_review.checksum")),
    ] {
        let m = spaceframe::pipeline::run(&sc, spaceframe::pipeline::Level::Review, &mut |_| {})
            .unwrap();
        let flat = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding());
        assert_eq!(format!("{:016x}", flat.model.checksum), golden.trim(), "{}", sc.name);
        let digest = if sc.name.starts_with("small") {
            include_str!("golden/small_review.glb.sha256")
        } else {
            include_str!("golden/airport_review.glb.sha256")
        };
        assert_eq!(cases::glb_sha256(&m), digest.trim(), "GLB bytes of {}", sc.name);
    }
}

/// The airport at the paper's bar count shares the default's review model (its funnels'
/// review controls are the default's own controls on the same 33 m plan): the same
/// geometry, bit for bit, in the worker as natively.
#[wasm_bindgen_test]
fn worker_runs_the_paper_models_review_as_the_defaults() {
    let sc = spaceframe::scenario::airport_paper();
    let m =
        spaceframe::pipeline::run(&sc, spaceframe::pipeline::Level::Review, &mut |_| {}).unwrap();
    let flat = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding());
    let golden = include_str!("golden/airport_review.checksum");
    assert_eq!(format!("{:016x}", flat.model.checksum), golden.trim());
}

/// The first property cases (`tests/property.rs`) build the same frames as natively.
#[wasm_bindgen_test]
fn worker_runs_the_property_cases_bit_identical_to_native() {
    let want: Vec<&str> = include_str!("golden/property.checksums").lines().collect();
    for (i, golden) in want.iter().enumerate() {
        let (sc, level) = cases::variation(i as u64);
        let m = spaceframe::pipeline::run(&sc, level, &mut |_| {}).unwrap();
        let c = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding()).model.checksum;
        assert_eq!(format!("{c:016x}"), *golden, "property case {i}");
    }
}
