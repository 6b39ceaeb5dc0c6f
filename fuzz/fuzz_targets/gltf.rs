//! glTF / GLB from any tool: the studio's reader on any bytes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = spaceframe::export::read_gltf(data, 1 << 20) {
        let n = m.positions.len() as u32;
        assert!(m.bars.iter().flatten().all(|i| *i < n));
        assert!(m.triangles.iter().flatten().all(|i| *i < n));
        let _ = spaceframe::buffers::BarProps::from_imported(&m);
    }
});
