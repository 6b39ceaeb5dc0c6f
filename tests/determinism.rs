//! The golden checksum that the wasm tests (page and worker) compare against: if this
//! fails, the native geometry changed and the golden file must be regenerated on purpose.

#[test]
fn test_surface_checksum_is_the_golden_one() {
    let s = spaceframe::demo::test_surface(10, 8.0).unwrap();
    let flat = spaceframe::buffers::FlatModel::from_surface(&s);
    assert_eq!(
        format!("{:016x}", flat.checksum),
        include_str!("golden/test_surface_10_8.checksum").trim()
    );
}

/// The pier outline of `examples/outline-pier.json` at 2 PTQ levels (spade CDT, lattice
/// seeds, refinement, arcs): its checksum is also asserted in the wasm worker test.
#[test]
fn pier_plan_checksum_is_the_golden_one() {
    let s = spaceframe::topology::plan_from_json(
        include_str!("../examples/outline-pier.json"),
        2,
        12.0,
        false,
    )
    .unwrap();
    let flat = spaceframe::buffers::FlatModel::from_surface(&s);
    assert_eq!(
        format!("{:016x}", flat.checksum),
        include_str!("golden/plan_pier_k2.checksum").trim()
    );
}

#[allow(dead_code)] // each test binary uses part of the shared cases
#[path = "cases.rs"]
pub mod cases;

#[test]
fn smoothed_pier_checksum_is_the_golden_one() {
    let (s, x) = cases::smoothed_pier();
    assert_eq!(cases::checksum(&s, &x), include_str!("golden/smoothed_pier.checksum").trim());
}

/// The geometry checksum and the GLB's SHA-256 of a review-level run.
fn scenario_checksum(sc: &spaceframe::scenario::Scenario) -> (String, String) {
    let m =
        spaceframe::pipeline::run(sc, spaceframe::pipeline::Level::Review, &mut |_| {}).unwrap();
    let c = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding()).model.checksum;
    (format!("{c:016x}"), cases::glb_sha256(&m))
}

/// The whole pipeline (PTQ, shape functions, relaxation, stitching, ODT, double layer) on
/// both scenarios at review level: the worker test and the studio's end-to-end test assert
/// the same checksums in the browser.
#[test]
fn scenario_frames_match_their_golden_checksums() {
    let small = scenario_checksum(&spaceframe::scenario::small());
    let airport = scenario_checksum(&spaceframe::scenario::airport());
    assert_eq!(small.0, include_str!("golden/small_review.checksum").trim());
    assert_eq!(airport.0, include_str!("golden/airport_review.checksum").trim());
    // The file bytes too (the worker test asserts the same digests).
    assert_eq!(small.1, include_str!("golden/small_review.glb.sha256").trim());
    assert_eq!(airport.1, include_str!("golden/airport_review.glb.sha256").trim());
}

/// Two runs of one scenario write byte-identical GLB and CSV files.
#[test]
fn glb_and_csv_written_twice_are_identical() {
    let files = || {
        let m = spaceframe::pipeline::run(
            &spaceframe::scenario::small(),
            spaceframe::pipeline::Level::Review,
            &mut |_| {},
        )
        .unwrap();
        let (mut nodes, mut bars) = (Vec::new(), Vec::new());
        let (np, bp) = spaceframe::export::model_parts(&m);
        spaceframe::export::write_nodes_csv(&m.frame, Some(&np), &mut nodes).unwrap();
        spaceframe::export::write_bars_csv(&m.frame, Some(&bp), &mut bars).unwrap();
        (
            spaceframe::export::model_glb(
                &m,
                spaceframe::export::GlbOptions {
                    color_by: spaceframe::export::ColorBy::Force,
                    ..Default::default()
                },
            )
            .unwrap(),
            nodes,
            bars,
        )
    };
    let (a, b) = (files(), files());
    assert!(!a.0.is_empty() && !a.1.is_empty() && !a.2.is_empty());
    assert!(a == b, "the files differ between two runs");
}
