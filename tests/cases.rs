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

/// SplitMix64: a tiny deterministic generator for the property cases (the same sequence
/// natively and in wasm).
pub struct Rng(pub u64);

impl Rng {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unit()
    }
}

/// Property case `i`: a random valid-looking variation of the small scenario (levels 0 to 2)
/// or, one case in four, of the airport (level 0): a funnel moved, loads, depths and a shape
/// point varied within their ranges.
pub fn variation(i: u64) -> (spaceframe::scenario::Scenario, spaceframe::pipeline::Level) {
    let mut r = Rng(0x5eed_0000 + i);
    let airport = i % 4 == 3;
    let mut sc =
        if airport { spaceframe::scenario::airport() } else { spaceframe::scenario::small() };
    let k = (r.next_u64() % sc.funnels.len() as u64) as usize;
    let reach = 0.4 * sc.funnels[k].roof_radius;
    // A symmetric scenario stays symmetric (the partner moves the mirrored way).
    let shift = glam::DVec2::new(r.range(-reach, reach), r.range(-reach, reach));
    sc.move_funnel(k, shift);
    sc.loads.gravity *= r.range(0.5, 1.5);
    sc.loads.side_pressure *= r.range(0.0, 2.0);
    sc.frame.min = r.range(1.0, 3.0);
    sc.frame.max = sc.frame.min + r.range(0.0, 2.0);
    let p = &mut sc.shape.z_p.p;
    p[1] = p[0] + r.range(0.1, 0.9) * (p[2] - p[0]);
    sc.shape.z_p.d_max *= r.range(0.8, 1.2);
    let level = if airport { 0 } else { (r.next_u64() % 3) as u32 };
    (sc, spaceframe::pipeline::Level::Levels(level))
}
