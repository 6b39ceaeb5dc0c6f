//! Colour maps for "colour by" in the studio, as packed RGBA8 (0xRRGGBBAA).

/// Viridis, sampled at 9 stops and interpolated linearly (perceptually uniform, colour-blind safe).
const VIRIDIS: [[f32; 3]; 9] = [
    [0.267, 0.005, 0.329],
    [0.279, 0.175, 0.483],
    [0.230, 0.322, 0.546],
    [0.173, 0.449, 0.558],
    [0.128, 0.567, 0.551],
    [0.135, 0.659, 0.518],
    [0.360, 0.785, 0.388],
    [0.668, 0.862, 0.196],
    [0.993, 0.906, 0.144],
];

/// The viridis colour at `t` in 0..1 (clamped; NaN gives grey).
///
/// ```
/// assert_eq!(spaceframe::colormap::viridis(0.0), 0x440154ff);
/// assert_eq!(spaceframe::colormap::viridis(f32::NAN), 0x808080ff);
/// ```
pub fn viridis(t: f32) -> u32 {
    if t.is_nan() {
        return 0x808080ff;
    }
    let x = t.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f32;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f32;
    let c: Vec<u32> = (0..3)
        .map(|k| ((VIRIDIS[i][k] * (1.0 - f) + VIRIDIS[i + 1][k] * f) * 255.0).round() as u32)
        .collect();
    (c[0] << 24) | (c[1] << 16) | (c[2] << 8) | 0xff
}

/// Colours each value by viridis over `[lo, hi]` (the values' own range when `None`);
/// returns the colours and the range used, for the legend.
pub fn colour_values(values: &[f32], range: Option<(f32, f32)>) -> (Vec<u32>, (f32, f32)) {
    let (lo, hi) = range.unwrap_or_else(|| {
        values
            .iter()
            .filter(|v| v.is_finite())
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)))
    });
    let span = if hi > lo { hi - lo } else { 1.0 };
    (values.iter().map(|&v| viridis((v - lo) / span)).collect(), (lo, hi))
}

/// What "colour by" shows in the studio.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BarColouring {
    /// A fixed colour per bar kind (0 top chord, 1 diagonal, 2 bottom chord).
    Kind,
    /// Viridis over the values' finite range (length, force, angle deviation, valence,
    /// displacement; grey where NaN).
    Values,
    /// Bins of the values at 5 mm (strut lengths): each bin its own colour, so equal struts
    /// look equal.
    LengthBin,
}

/// Kind colours (RGBA8), the same as the GLB's.
pub const KIND_COLOURS: [u32; 3] = [0xd6dbe6ff, 0xf0963cff, 0x3c82dcff];

/// Colours the bars of a frame; returns colours and the legend range (min, max) of the
/// shown quantity (kinds: 0..2; bins: 0..number of bins - 1).
///
/// ```
/// use spaceframe::colormap::{bar_colours, BarColouring};
/// let (c, range) = bar_colours(BarColouring::LengthBin, &[1.0, 1.004, 2.0], &[0, 0, 1]);
/// assert_eq!((c[0] == c[1], c[0] == c[2], range), (true, false, (0.0, 1.0)));
/// ```
pub fn bar_colours(mode: BarColouring, values: &[f32], kinds: &[u8]) -> (Vec<u32>, (f32, f32)) {
    match mode {
        BarColouring::Kind => {
            (kinds.iter().map(|k| KIND_COLOURS[(*k as usize).min(2)]).collect(), (0.0, 2.0))
        }
        BarColouring::Values => colour_values(values, None),
        BarColouring::LengthBin => {
            let mut order: Vec<usize> = (0..values.len()).collect();
            order.sort_by(|a, b| values[*a].total_cmp(&values[*b]));
            let mut bin = vec![0u32; values.len()];
            let (mut count, mut start) = (0u32, f32::NEG_INFINITY);
            for i in order {
                if values[i] > start + 0.005 {
                    count += 1;
                    start = values[i];
                }
                bin[i] = count - 1;
            }
            // Golden-ratio steps through the map keep neighbouring bins apart.
            let colours = bin.iter().map(|b| viridis((*b as f32 * 0.618_034).fract())).collect();
            (colours, (0.0, count.saturating_sub(1) as f32))
        }
    }
}
