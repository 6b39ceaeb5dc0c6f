//! Scenarios whose geometry checksums are asserted natively (tests/determinism.rs) and in
//! the wasm worker (tests/worker.rs): included by both with `#[path]`.

use glam::DVec3;

/// The pier plan at one PTQ level, lifted into a dome, then 5 ODT sweeps with the boundary
/// sliding on its arcs: spade, PTQ on arcs, the R*-tree projection and ODT in one checksum.
pub fn smoothed_pier() -> (spaceframe::topology::Surface, Vec<DVec3>) {
    let mut s = spaceframe::topology::plan_from_json(
        include_str!("../examples/outline-pier.json"),
        1,
        12.0,
        false,
    )
    .unwrap();
    for p in &mut s.positions {
        let (u, v) = (p.x / 180.0 - 0.5, p.y / 60.0 - 0.5);
        p.z = 12.0 * (1.0 - 4.0 * u * u) * (1.0 - 4.0 * v * v);
    }
    let c = spaceframe::smooth::Constraints::boundary(&s.mesh, &s.positions, false, 30.0);
    let settings = spaceframe::smooth::SmoothSettings {
        tolerance: 0.0,
        max_iterations: 5,
        ..Default::default()
    };
    let (x, _) = spaceframe::smooth::smooth(&s.mesh, &s.positions, c, &settings).unwrap();
    (s, x)
}

/// Checksum of a smoothed result.
pub fn checksum(s: &spaceframe::topology::Surface, x: &[DVec3]) -> String {
    format!("{:016x}", spaceframe::buffers::geometry_checksum(x, &s.mesh.triangles()))
}

/// SHA-256 of a run's GLB files (as the command line and the studio write them), hex, one
/// line per member style: `lines <digest>` and `tubes <digest>`.
pub fn glb_sha256(m: &spaceframe::pipeline::Model) -> String {
    use sha2::{Digest, Sha256};
    use spaceframe::export::{GlbOptions, Members};
    [("lines", Members::Lines), ("tubes", Members::Tubes)]
        .map(|(name, members)| {
            let options = GlbOptions { members, ..Default::default() };
            let bytes = spaceframe::export::model_glb(m, options).unwrap();
            format!("{name} {:x}", Sha256::digest(&bytes))
        })
        .join("\n")
}
