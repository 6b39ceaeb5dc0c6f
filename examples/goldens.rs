//! Regenerates the golden checksums of `tests/determinism.rs` (run on purpose, when a
//! step's result truly changed, and say why in the commit):
//! `cargo run --release --example goldens`.

#[allow(dead_code)]
#[path = "../tests/cases.rs"]
mod cases;

fn main() {
    let (s, x) = cases::smoothed_pier();
    std::fs::write("tests/golden/smoothed_pier.checksum", cases::checksum(&s, &x) + "\n").unwrap();
    for (name, sc) in
        [("small", spaceframe::scenario::small()), ("airport", spaceframe::scenario::airport())]
    {
        let m = spaceframe::pipeline::run(&sc, spaceframe::pipeline::Level::Review, &mut |_| {})
            .unwrap();
        let c = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding()).model.checksum;
        std::fs::write(format!("tests/golden/{name}_review.checksum"), format!("{c:016x}\n"))
            .unwrap();
        std::fs::write(
            format!("tests/golden/{name}_review.glb.sha256"),
            cases::glb_sha256(&m) + "\n",
        )
        .unwrap();
    }
}
