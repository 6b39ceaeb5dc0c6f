//! Property tests: random variations of both scenarios (`cases::variation`: funnel moves,
//! loads, depths, PTQ levels 0 to 2, a shape-function point within its range). Every run
//! ends in a clear error (a step named) or in a frame that passes every invariant: a valid
//! mesh, finite positions, the verified offset, bars = 6F, a GLB that reads back with as
//! many bars. `PROPERTY_CASES` sets the number (the default keeps CI short; `bash
//! scripts/property.sh N` runs N); the first cases' checksums are goldens that the worker
//! test asserts too (`tests/golden/property.checksums`).

use crate::determinism::cases;

/// Cases in CI.
const DEFAULT_CASES: u64 = 12;

/// Cases whose checksums are golden (native and in the worker).
pub const GOLDEN_CASES: u64 = 4;

fn check(i: u64) -> Result<String, String> {
    let (sc, level) = cases::variation(i);
    let m = match spaceframe::pipeline::run(&sc, level, &mut |_| {}) {
        Ok(m) => m,
        Err(e) => return Ok(format!("refused: {e}")),
    };
    m.smoothed.mesh.validate().map_err(|e| format!("mesh: {e}"))?;
    if !m.frame.nodes.iter().chain(&m.cladding().positions).all(|p| p.is_finite()) {
        return Err("a non-finite position".into());
    }
    if m.frame.offset.min_ratio < 1.0 - 1e-9 {
        return Err(format!("offset not kept: {:?}", m.frame.offset));
    }
    if m.frame.bars.len() != 6 * m.cladding().mesh.face_count() {
        return Err(format!(
            "{} bars for {} faces",
            m.frame.bars.len(),
            m.cladding().mesh.face_count()
        ));
    }
    let glb = spaceframe::export::model_glb(&m, Default::default()).map_err(|e| e.to_string())?;
    let back = spaceframe::export::read_gltf(&glb, usize::MAX).map_err(|e| e.to_string())?;
    if back.bars.len() != m.frame.bars.len() {
        return Err(format!("GLB has {} bars of {}", back.bars.len(), m.frame.bars.len()));
    }
    let c = spaceframe::buffers::FlatFrame::new(&m.frame, m.cladding()).model.checksum;
    Ok(format!("{c:016x}"))
}

#[test]
fn random_variations_end_in_a_clear_error_or_a_sound_frame() {
    let n = std::env::var("PROPERTY_CASES").ok().and_then(|v| v.parse().ok());
    let n = n.unwrap_or(DEFAULT_CASES).max(GOLDEN_CASES);
    let (mut failures, mut refused, mut golden) = (Vec::new(), 0, Vec::new());
    for i in 0..n {
        match check(i) {
            Err(e) => failures.push(format!("case {i} ({:?}): {e}", cases::variation(i).1)),
            Ok(s) if s.starts_with("refused") => {
                refused += 1;
                println!("case {i}: {s}");
                if i < GOLDEN_CASES {
                    golden.push(s);
                }
            }
            Ok(s) => {
                if i < GOLDEN_CASES {
                    golden.push(s);
                }
            }
        }
    }
    println!(
        "{n} cases: {} sound frames, {refused} refused, {} failures",
        n - refused - failures.len() as u64,
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let want: Vec<&str> = include_str!("golden/property.checksums").lines().collect();
    assert_eq!(golden, want, "the first cases' checksums (regenerate on purpose)");
}
