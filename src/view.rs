//! The orbit camera of the studio: pure maths, so it is tested natively; the renderer only
//! asks it for a view-projection matrix. The model is z-up (engineering convention).

use glam::{Mat4, Vec3};

/// An orbit camera around a target point: yaw about +z, pitch above the xy plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at and orbited about (m).
    pub target: Vec3,
    /// Distance from the eye to the target (m).
    pub distance: f32,
    /// Rotation about +z, radians.
    pub yaw: f32,
    /// Elevation above the horizontal, radians, within (-pi/2, pi/2).
    pub pitch: f32,
    /// Vertical field of view, radians.
    pub fov_y: f32,
}

impl Default for OrbitCamera {
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            distance: 10.0,
            yaw: -0.9,
            pitch: 0.55,
            fov_y: 45f32.to_radians(),
        }
    }
}

impl OrbitCamera {
    const MAX_PITCH: f32 = 1.55;

    /// Where the eye is.
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(cp * cy, cp * sy, sp)
    }

    /// The view matrix (right-handed, z-up world).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Z)
    }

    /// The projection matrix for a viewport aspect ratio (width / height), depth in 0..1,
    /// with near and far planes scaled to the orbit distance.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let near = (self.distance * 0.01).max(1e-3);
        let far = self.distance * 100.0 + 1.0;
        glam::camera::rh::proj::directx::perspective(self.fov_y, aspect.max(1e-3), near, far)
    }

    /// Projection times view.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Rotates by screen pixels dragged (`dx` right, `dy` down) in a viewport `height` pixels high.
    pub fn orbit(&mut self, dx: f32, dy: f32, height: f32) {
        let k = std::f32::consts::PI / height.max(1.0);
        self.yaw -= dx * k;
        self.pitch = (self.pitch + dy * k).clamp(-Self::MAX_PITCH, Self::MAX_PITCH);
    }

    /// Moves the target in the view plane by screen pixels, so the point under the cursor
    /// stays under it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let view = self.view();
        let right = Vec3::new(view.x_axis.x, view.y_axis.x, view.z_axis.x);
        let up = Vec3::new(view.x_axis.y, view.y_axis.y, view.z_axis.y);
        let metres_per_px = 2.0 * self.distance * (0.5 * self.fov_y).tan() / height.max(1.0);
        self.target += (-dx * right + dy * up) * metres_per_px;
    }

    /// Zooms by a factor (> 1 moves closer).
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(1e-2, 1e7);
        }
    }

    /// Frames the axis-aligned box `[min, max]` so it fills the view.
    pub fn fit(&mut self, min: Vec3, max: Vec3) {
        if !(min.is_finite() && max.is_finite()) || min.cmpgt(max).any() {
            return;
        }
        self.target = 0.5 * (min + max);
        let radius = (0.5 * (max - min).length()).max(1e-3);
        self.distance = radius / (0.5 * self.fov_y).sin() * 1.05;
    }

    /// Looks along a standard direction: "top", "front", "side", "iso" or "overview".
    pub fn standard_view(&mut self, name: &str) -> bool {
        let (yaw, pitch) = match name {
            "top" => (-std::f32::consts::FRAC_PI_2, Self::MAX_PITCH),
            "front" => (-std::f32::consts::FRAC_PI_2, 0.0),
            "side" => (0.0, 0.0),
            "iso" => (-0.9, 0.55),
            // From the north-north-east, lower: the landside facade, its entry arches and
            // the canopy face the eye, the funnels and the hall dome read by their shading.
            "overview" => (1.2, 0.42),
            _ => return false,
        };
        self.yaw = yaw;
        self.pitch = pitch;
        true
    }
}

/// The bar nearest to pixel (`px`, `py`) (origin top left) within `tolerance` pixels on a
/// `width x height` viewport, preferring the nearer bar in depth among those within
/// tolerance; `positions` 3n floats, `bars` index pairs.
#[allow(clippy::too_many_arguments)]
pub fn pick_bar(
    view_proj: Mat4,
    width: f32,
    height: f32,
    positions: &[f32],
    bars: &[u32],
    px: f32,
    py: f32,
    tolerance: f32,
) -> Option<usize> {
    let screen = |i: u32| {
        let p = Vec3::from_slice(&positions[3 * i as usize..3 * i as usize + 3]);
        let c = view_proj * p.extend(1.0);
        if c.w <= 1e-6 {
            return None;
        }
        let n = c.truncate() / c.w;
        Some(Vec3::new((n.x + 1.0) * 0.5 * width, (1.0 - n.y) * 0.5 * height, n.z))
    };
    let q = glam::Vec2::new(px, py);
    let mut best: Option<(usize, f32, f32)> = None;
    for (k, bar) in bars.chunks_exact(2).enumerate() {
        let (Some(a), Some(b)) = (screen(bar[0]), screen(bar[1])) else { continue };
        let (a2, b2) = (a.truncate(), b.truncate());
        let ab = b2 - a2;
        let t = ((q - a2).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
        let d = (a2 + ab * t).distance(q);
        if d > tolerance {
            continue;
        }
        let z = a.z + (b.z - a.z) * t;
        // Within a pixel of the best, the nearer one wins; otherwise the closer on screen.
        let better = match best {
            None => true,
            Some((_, bd, bz)) => d + 1.0 < bd || (d <= bd + 1.0 && z < bz),
        };
        if better {
            best = Some((k, d, z));
        }
    }
    best.map(|(k, _, _)| k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picking_finds_the_bar_under_the_cursor() {
        let mut cam = OrbitCamera::default();
        cam.standard_view("top");
        cam.fit(Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0));
        let vp = cam.view_proj(1.0);
        // Two bars: one along x through the centre, one along y at x = 0.8.
        let pos = [-1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.8, -1.0, 0.0, 0.8, 1.0, 0.0];
        let bars = [0, 1, 2, 3];
        let centre = pick_bar(vp, 400.0, 400.0, &pos, &bars, 200.0, 200.0, 6.0);
        assert_eq!(centre, Some(0));
        let far = pick_bar(vp, 400.0, 400.0, &pos, &bars, 5.0, 5.0, 6.0);
        assert_eq!(far, None);
    }

    #[test]
    fn fit_puts_the_box_in_view() {
        let mut c = OrbitCamera::default();
        c.fit(Vec3::new(-10.0, -5.0, 0.0), Vec3::new(10.0, 5.0, 3.0));
        let vp = c.view_proj(16.0 / 9.0);
        for corner in
            [Vec3::new(-10.0, -5.0, 0.0), Vec3::new(10.0, 5.0, 3.0), Vec3::new(10.0, -5.0, 0.0)]
        {
            let p = vp.project_point3(corner);
            assert!(p.x.abs() <= 1.0 && p.y.abs() <= 1.0 && (0.0..=1.0).contains(&p.z), "{p}");
        }
    }

    #[test]
    fn pan_moves_target_in_view_plane_and_orbit_clamps_pitch() {
        let mut c = OrbitCamera::default();
        let before = c.target;
        let eye_dir = (c.eye() - c.target).normalize();
        c.pan(100.0, 0.0, 500.0);
        assert!((c.target - before).dot(eye_dir).abs() < 1e-5);
        assert!((c.target - before).length() > 0.0);
        c.orbit(0.0, 1e6, 500.0);
        assert!(c.pitch <= OrbitCamera::MAX_PITCH);
        let d = c.distance;
        c.zoom(2.0);
        assert!((c.distance - d / 2.0).abs() < 1e-6);
        c.zoom(f32::NAN);
        assert!((c.distance - d / 2.0).abs() < 1e-6);
    }
}
