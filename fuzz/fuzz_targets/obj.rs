//! OBJ meshes: read any text; a mesh that reads has valid half-edge connectivity.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(s) = spaceframe::obj::read_obj(text) {
        assert_eq!(s.positions.len(), s.mesh.vertex_count());
        let _ = spaceframe::metrics::metrics(&s.mesh, &s.positions, 0.005);
    }
});
