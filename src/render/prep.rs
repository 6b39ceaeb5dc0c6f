//! CPU-side preparation of GPU buffers: plain functions, tested natively.

/// Bytes per cladding vertex: position (3 x f32) then normal (3 x f32).
pub const CLADDING_STRIDE: usize = 24;
/// u32 words per bar in the bar texture: two RGBA32Uint texels, end a (3 x f32 bits) with
/// the colour (0xRRGGBBAA), then end b (3 x f32 bits) and a zero. The bar shader pulls its
/// bar by `vertex_index / 4` from the texture instead of taking an instance per bar: a
/// software rasteriser (SwiftShader, where there is no GPU) pays per instance, and draws
/// the review model's bars about five times faster this way.
pub const BAR_WORDS: usize = 8;

/// The indices of bar `b`'s quad, two triangles over corners 4 b .. 4 b + 3 (see the bar
/// shader): four shaded corners per bar, not six, and a software rasteriser shades the
/// four together (its vertex batches are four consecutive indices).
pub fn bar_quad(b: u32) -> [u32; 6] {
    [0, 1, 2, 0, 2, 3].map(|c| 4 * b + c)
}

/// On-screen length (pixels) at or below which a bar fades to nothing when the fade is
/// full (the bar shader's `FADE_PX`; `tests/shader.rs` checks they agree).
pub const FADE_PX: f32 = 3.0;

/// What a frame's view is, for [`visible_quads`]: the camera's view-projection, the
/// viewport in pixels, the bar width in pixels and the fade (the shader's `viewport.w`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    /// Clip from world (wgpu's clip space: z from 0 at the near plane to w at the far).
    pub view_proj: glam::Mat4,
    /// Viewport width and height, pixels.
    pub viewport: [f32; 2],
    /// Bar width, pixels.
    pub bar_width: f32,
    /// How strongly short bars fade (1: to nothing at [`FADE_PX`]).
    pub fade: f32,
}

/// Appends to `out` the quads ([`bar_quad`]) of the bars in `texels`
/// (see [`BAR_WORDS`]) that a frame can show; the others would draw no pixel. A bar is left
/// out when it lies wholly behind the near plane or beyond the far plane, when both its
/// ends lie more than its width beyond the same side of the viewport, or, with the fade
/// full, when it is shorter on screen than [`FADE_PX`] (the shader thins it to nothing).
/// The shader's projection and near-plane clip are repeated here, with a margin far above
/// their rounding (5 % of the fade length, two pixels beyond the width).
pub fn visible_quads(texels: &[u32], f: &Frustum, out: &mut Vec<u32>) {
    let half = glam::Vec2::from(f.viewport) * 0.5;
    let reach = half + glam::Vec2::splat(f.bar_width + 2.0);
    let fade_px = if f.fade >= 1.0 { 0.95 * FADE_PX } else { 0.0 };
    let end = |w: &[u32]| {
        glam::Vec3::new(f32::from_bits(w[0]), f32::from_bits(w[1]), f32::from_bits(w[2]))
    };
    for (k, words) in texels.chunks_exact(BAR_WORDS).enumerate() {
        let mut ca = f.view_proj * end(&words[..3]).extend(1.0);
        let mut cb = f.view_proj * end(&words[4..7]).extend(1.0);
        if (ca.z < 0.0 && cb.z < 0.0) || (ca.z > ca.w && cb.z > cb.w) {
            continue;
        }
        if ca.z < 0.0 {
            ca = ca.lerp(cb, ca.z / (ca.z - cb.z));
        } else if cb.z < 0.0 {
            cb = cb.lerp(ca, cb.z / (cb.z - ca.z));
        }
        let (sa, sb) =
            (ca.truncate().truncate() / ca.w * half, cb.truncate().truncate() / cb.w * half);
        let (lo, hi) = (sa.min(sb), sa.max(sb));
        if lo.cmpgt(reach).any() || hi.cmplt(-reach).any() || sa.distance(sb) < fade_px {
            continue;
        }
        out.extend_from_slice(&bar_quad(k as u32));
    }
}

/// How many of the first vertices `triangles` use: one past its largest index (the
/// cladding's are the frame's top nodes, which come first).
pub fn used_vertices(triangles: &[u32]) -> usize {
    triangles.iter().max().map_or(0, |&i| i as usize + 1)
}

/// Interleaves positions with area-weighted vertex normals for the shaded cladding.
///
/// `positions` is `3n` floats, `triangles` is `3m` indices (already checked in range).
pub fn cladding_vertices(positions: &[f32], triangles: &[u32]) -> Vec<f32> {
    let n = positions.len() / 3;
    let p = |i: u32| glam::Vec3::from_slice(&positions[3 * i as usize..3 * i as usize + 3]);
    let mut normals = vec![glam::Vec3::ZERO; n];
    for t in triangles.chunks_exact(3) {
        // The cross product's length is twice the area: area weighting for free.
        let w = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
        for &i in t {
            normals[i as usize] += w;
        }
    }
    let mut out = Vec::with_capacity(6 * n);
    for (i, nrm) in normals.iter().enumerate() {
        out.extend_from_slice(&positions[3 * i..3 * i + 3]);
        out.extend_from_slice(&nrm.normalize_or(glam::Vec3::Z).to_array());
    }
    out
}

/// Packs the bar texture's words (see [`BAR_WORDS`]): both end positions and the colour.
pub fn bar_texels(positions: &[f32], bars: &[u32], colors: &[u32]) -> Vec<u32> {
    let mut out = Vec::with_capacity(bars.len() / 2 * BAR_WORDS);
    for (k, bar) in bars.chunks_exact(2).enumerate() {
        let rgba = colors.get(k).copied().unwrap_or(0x30_30_30_ff);
        for (end, &i) in bar.iter().enumerate() {
            out.extend(positions[3 * i as usize..3 * i as usize + 3].iter().map(|c| c.to_bits()));
            out.push(if end == 0 { rgba } else { 0 });
        }
    }
    out
}

/// The bar texture's size for `bars` bars: rows of `max_width` texels (two per bar; even),
/// as many rows as they need (at least one); `None` when that is more than `max_width` rows.
pub fn bar_texture_size(bars: usize, max_width: u32) -> Option<(u32, u32)> {
    let width = (max_width & !1).max(2);
    let rows = (2 * bars).div_ceil(width as usize).max(1);
    (rows <= max_width as usize).then_some((width, rows as u32))
}

/// Bars drawn while the view moves, for frames too big to redraw at interactive rates.
pub const INTERACTIVE_BARS: usize = 100_000;

/// Every k-th bar of packed bar words (k the smallest stride that brings the count to at
/// most `budget`), or `None` when it already fits: what the view draws while it is being
/// orbited, so a 750,000-bar frame follows the pointer on a slow GPU and is drawn in full
/// when the pointer stops. Bars come in model order (by type, then mesh order), so a stride
/// thins every layer evenly.
pub fn decimated_texels(texels: &[u32], budget: usize) -> Option<(Vec<u32>, u32)> {
    let m = texels.len() / BAR_WORDS;
    if m <= budget || budget == 0 {
        return None;
    }
    let k = m.div_ceil(budget);
    let out: Vec<u32> = texels.chunks_exact(BAR_WORDS).step_by(k).flatten().copied().collect();
    let count = (out.len() / BAR_WORDS) as u32;
    Some((out, count))
}

/// Checks that every index of `indices` is below `vertex_count`, naming the first bad one.
pub fn check_indices(
    what: &'static str,
    indices: &[u32],
    vertex_count: usize,
) -> Result<(), String> {
    match indices.iter().position(|&i| i as usize >= vertex_count) {
        Some(k) => {
            Err(format!("{what}[{k}] = {} but there are only {vertex_count} nodes", indices[k]))
        }
        None => Ok(()),
    }
}

/// The axis-aligned bounds of `3n` floats, `None` if empty.
pub fn bounds(positions: &[f32]) -> Option<(glam::Vec3, glam::Vec3)> {
    let mut it = positions.chunks_exact(3).map(glam::Vec3::from_slice);
    let first = it.next()?;
    Some(it.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p))))
}

/// The mean length of the bars (`positions` 3n floats, `bars` index pairs), or `None`
/// without bars.
pub fn mean_bar_length(positions: &[f32], bars: &[u32]) -> Option<f32> {
    let p = |i: u32| glam::Vec3::from_slice(&positions[3 * i as usize..3 * i as usize + 3]);
    let n = bars.len() / 2;
    let sum: f64 = bars.chunks_exact(2).map(|b| f64::from(p(b[0]).distance(p(b[1])))).sum();
    (n > 0).then(|| (sum / n as f64) as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_triangle_normals_point_up_and_bars_pack() {
        let pos = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let v = cladding_vertices(&pos, &[0, 1, 2]);
        assert_eq!(v.len(), 18);
        assert_eq!(&v[3..6], &[0.0, 0.0, 1.0]);
        let b = bar_texels(&pos, &[0, 1, 1, 2], &[0xff0000ff]);
        assert_eq!(b.len(), 2 * BAR_WORDS);
        assert_eq!(&b[..8], &[0, 0, 0, 0xff0000ff, 1f32.to_bits(), 0, 0, 0]);
        assert_eq!(b[11], 0x303030ff, "a missing colour is dark grey");
        assert_eq!(bar_texture_size(3, 4), Some((4, 2)));
        assert_eq!(bar_texture_size(0, 4), Some((4, 1)));
        assert_eq!(bar_texture_size(9, 4), None, "18 texels need 5 rows of 4");
        assert!(check_indices("bars", &[0, 3], 3).unwrap_err().contains("bars[1] = 3"));
        assert_eq!([bar_quad(0), bar_quad(1)].concat(), [0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7]);
        assert_eq!(bounds(&pos), Some((glam::Vec3::ZERO, glam::Vec3::new(1.0, 1.0, 0.0))));
    }

    /// Culling keeps what a frame shows: a bar in view, a short one unless the fade is full,
    /// and drops one behind the eye, one off to the side and one shorter than the fade.
    #[test]
    fn visible_quads_keep_what_the_frame_can_show() {
        let (from, z) = (glam::Vec3::new(0.0, -10.0, 0.0), glam::Vec3::Z);
        let eye = glam::camera::rh::view::look_at_mat4(from, glam::Vec3::ZERO, z);
        let proj = glam::camera::rh::proj::directx::perspective(1.0, 1.0, 0.1, 100.0);
        let pos = [
            [-1.0, 0.0, 0.0, 1.0, 0.0, 0.0],     // in view, about 36 px
            [0.0, 0.0, 0.0, 0.01, 0.0, 0.0],     // in view, under a pixel
            [-1.0, -20.0, 0.0, 1.0, -20.0, 0.0], // behind the eye
            [50.0, 0.0, 0.0, 51.0, 0.0, 0.0],    // far off to the right
            [-5.0, -20.0, 0.0, 5.0, 0.0, 2.0],   // from behind the eye into view
        ];
        let flat: Vec<f32> = pos.iter().flatten().copied().collect();
        let bars: Vec<u32> = (0..pos.len() as u32).flat_map(|k| [2 * k, 2 * k + 1]).collect();
        let texels = bar_texels(&flat, &bars, &[]);
        let mut f =
            Frustum { view_proj: proj * eye, viewport: [200.0, 200.0], bar_width: 2.0, fade: 1.0 };
        let mut out = Vec::new();
        visible_quads(&texels, &f, &mut out);
        let kept: Vec<u32> = out.chunks(6).map(|q| q[0] / 4).collect();
        assert_eq!(kept, [0, 4]);
        assert_eq!(out[..6], bar_quad(0));
        f.fade = 0.5;
        out.clear();
        visible_quads(&texels, &f, &mut out);
        assert_eq!(out.chunks(6).map(|q| q[0] / 4).collect::<Vec<_>>(), [0, 1, 4]);
    }

    #[test]
    fn decimation_keeps_every_kth_bar_within_the_budget() {
        let pos: Vec<f32> = (0..30).map(|i| i as f32).collect();
        let bars: Vec<u32> = (0..9).flat_map(|i| [i, i + 1]).collect();
        let full = bar_texels(&pos, &bars, &[]);
        assert!(decimated_texels(&full, 9).is_none());
        let (coarse, n) = decimated_texels(&full, 4).unwrap();
        assert_eq!(n, 3); // stride 3: bars 0, 3, 6
        assert_eq!(&coarse[BAR_WORDS..2 * BAR_WORDS], &full[3 * BAR_WORDS..4 * BAR_WORDS]);
        assert_eq!(decimated_texels(&full, 2).unwrap().1, 2); // stride 5: bars 0, 5
    }
}
