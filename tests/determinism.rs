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

#[path = "cases.rs"]
mod cases;

#[test]
fn smoothed_pier_checksum_is_the_golden_one() {
    let (s, x) = cases::smoothed_pier();
    assert_eq!(cases::checksum(&s, &x), include_str!("golden/smoothed_pier.checksum").trim());
}

fn scenario_checksum(sc: &spaceframe::scenario::Scenario) -> String {
    let m =
        spaceframe::pipeline::run(sc, spaceframe::pipeline::Level::Review, &mut |_| {}).unwrap();
    format!("{:016x}", spaceframe::buffers::FlatFrame::new(&m.frame, &m.smoothed).model.checksum)
}

/// The whole pipeline (PTQ, shape functions, relaxation, stitching, ODT, double layer) on
/// both scenarios at review level: the worker test and the studio's end-to-end test assert
/// the same checksums in the browser.
#[test]
fn scenario_frames_match_their_golden_checksums() {
    assert_eq!(
        scenario_checksum(&spaceframe::scenario::small()),
        include_str!("golden/small_review.checksum").trim()
    );
    assert_eq!(
        scenario_checksum(&spaceframe::scenario::airport()),
        include_str!("golden/airport_review.checksum").trim()
    );
}
