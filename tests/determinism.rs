//! The golden checksum that the wasm tests (page and worker) compare against: if this
//! fails, the native geometry changed and the golden file must be regenerated on purpose.

#[test]
fn test_surface_checksum_is_the_golden_one() {
    let s = spaceframe::demo::test_surface(10, 8.0).unwrap();
    let flat = spaceframe::buffers::FlatModel::from_surface(&s);
    assert_eq!(format!("{:016x}", flat.checksum), include_str!("golden/test_surface_10_8.checksum").trim());
}
