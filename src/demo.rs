//! The small test surface of the vertical slice: a hexagonal patch lifted into a shallow
//! paraboloid dome, used by the studio before a scenario is loaded and by the wasm tests.

use crate::topology::{hex_patch, Surface};

/// Why the test surface cannot be built; names the offending parameter.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum DemoError {
    /// `rings` outside 1..=200.
    #[error("rings must be between 1 and {max}, not {0}", max = MAX_RINGS)]
    Rings(u32),
    /// `rise` is NaN or infinite.
    #[error("rise must be a finite number of metres, not {0}")]
    Rise(f64),
}

/// The most rings the test surface allows (120,601 nodes, 360,600 bars).
pub const MAX_RINGS: u32 = 200;

/// A dome of `rings` rings of equilateral triangles (side 5 m), rise `rise` metres at the
/// centre: z = rise (1 - r^2 / R^2), R the patch radius.
///
/// ```
/// let s = spaceframe::demo::test_surface(3, 6.0).unwrap();
/// assert!(s.positions[0].z.abs() < 1e-12); // a hexagon corner sits at r = R
/// assert_eq!(s.positions.iter().map(|p| p.z).fold(0.0, f64::max), 6.0); // the centre
/// assert!(spaceframe::demo::test_surface(0, 1.0).is_err());
/// ```
pub fn test_surface(rings: u32, rise: f64) -> Result<Surface, DemoError> {
    if !(1..=MAX_RINGS).contains(&rings) {
        return Err(DemoError::Rings(rings));
    }
    if !rise.is_finite() {
        return Err(DemoError::Rise(rise));
    }
    let edge = 5.0;
    let mut s = hex_patch(rings, edge).expect("a hex patch is always a valid mesh");
    let radius = rings as f64 * edge;
    for p in &mut s.positions {
        p.z = rise * (1.0 - (p.x * p.x + p.y * p.y) / (radius * radius));
    }
    Ok(s)
}
