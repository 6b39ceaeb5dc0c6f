//! The whole pipeline on tiny scenarios made from fuzz bytes: the small scenario at PTQ
//! level 0 with its funnel moved, loads, depth and a shape point varied within their
//! ranges (and, from one byte, pushed outside them). Each run ends in a clear error or in a
//! frame that keeps the invariants: finite positions, bars = 6F, a verified offset.
#![no_main]
use libfuzzer_sys::fuzz_target;
use spaceframe::pipeline::{run, Level};

fn unit(data: &[u8], i: usize) -> f64 {
    data.get(i).map_or(0.5, |b| f64::from(*b) / 255.0)
}

fuzz_target!(|data: &[u8]| {
    let mut sc = spaceframe::scenario::small();
    let wild = data.first().is_some_and(|b| *b == 0xff);
    let span = if wild { 400.0 } else { 40.0 };
    sc.funnels[0].centre[0] += (unit(data, 1) - 0.5) * span;
    sc.funnels[0].centre[1] += (unit(data, 2) - 0.5) * span;
    sc.loads.gravity *= 0.2 + 2.0 * unit(data, 3);
    sc.loads.side_pressure *= 2.0 * unit(data, 4);
    sc.frame.min = 0.5 + 3.0 * unit(data, 5);
    sc.frame.max = sc.frame.min + 3.0 * unit(data, 6);
    sc.shape.z_p.p[1] *= 0.5 + unit(data, 7);
    sc.relax.max_iterations = 3_000; // the time cap
    let Ok(text) = serde_json::to_string(&sc) else { return };
    let Ok(sc) = spaceframe::scenario::Scenario::parse(&text) else { return };
    if let Ok(m) = run(&sc, Level::Levels(0), &mut |_| {}) {
        assert!(m.frame.nodes.iter().all(|p| p.is_finite()));
        assert_eq!(m.frame.bars.len(), 6 * m.cladding().mesh.face_count());
        assert!(m.frame.offset.min_ratio >= 1.0 - 1e-9, "{:?}", m.frame.offset);
    }
});
