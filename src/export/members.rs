//! Members as solids: the unit shapes one member type shares (a smooth prism for a bar, a
//! subdivided icosahedron for a ball node) and each bar's instance transform, for glTF's
//! `EXT_mesh_gpu_instancing` (a viewer draws every bar of a type from one small mesh).

use glam::{DQuat, DVec3};

/// Sides of a bar's prism (smooth normals, so it shades as a tube).
pub const PRISM_SIDES: usize = 8;

/// A small indexed triangle mesh (glTF's y-up frame, metres).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Shape {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Unit vertex normals.
    pub normals: Vec<[f32; 3]>,
    /// Counter-clockwise triangles (outward normals).
    pub triangles: Vec<[u16; 3]>,
}

/// A tube of `radius` along +Y from y = 0 to y = 1 (open ends: the ball nodes close them).
/// An instance scaled by (1, L, 1) and rotated so +Y points along the bar spans it.
pub fn prism(radius: f64) -> Shape {
    let mut s = Shape::default();
    let dirs = polygon_directions();
    for y in [0.0_f32, 1.0] {
        for (cx, cz) in &dirs {
            s.positions.push([(radius * cx) as f32, y, (radius * cz) as f32]);
            s.normals.push([*cx as f32, 0.0, *cz as f32]);
        }
    }
    let k = PRISM_SIDES as u16;
    for j in 0..k {
        let (a, b) = (j, (j + 1) % k);
        s.triangles.push([a, b, k + b]);
        s.triangles.push([a, k + b, k + a]);
    }
    s
}

/// Unit directions (x, z) of the prism's corners: an octagon, as exact constants (no
/// trigonometry, so the bytes are the same everywhere).
fn polygon_directions() -> Vec<(f64, f64)> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    vec![(1.0, 0.0), (h, -h), (0.0, -1.0), (-h, -h), (-1.0, 0.0), (-h, h), (0.0, 1.0), (h, h)]
}

/// A ball of `radius`: the icosahedron subdivided once (42 vertices, 80 faces).
pub fn ball(radius: f64) -> Shape {
    let t = (1.0 + 5.0_f64.sqrt()) / 2.0;
    let mut v: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|p| DVec3::from_array(*p).normalize())
    .collect();
    let faces: [[u16; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut mid = std::collections::BTreeMap::new();
    let mut midpoint = |a: u16, b: u16, v: &mut Vec<DVec3>| -> u16 {
        *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
            v.push((v[a as usize] + v[b as usize]).normalize());
            (v.len() - 1) as u16
        })
    };
    let mut triangles = Vec::with_capacity(80);
    for [a, b, c] in faces {
        let (ab, bc, ca) = (midpoint(a, b, &mut v), midpoint(b, c, &mut v), midpoint(c, a, &mut v));
        triangles.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
    }
    Shape {
        positions: v.iter().map(|p| (*p * radius).as_vec3().to_array()).collect(),
        normals: v.iter().map(|p| p.as_vec3().to_array()).collect(),
        triangles,
    }
}

/// The rotation taking +Y onto the unit vector `d` (the shortest arc; a half turn about X
/// when `d` is -Y), written without trigonometry so it is the same bit for bit everywhere.
pub fn arc_from_y(d: DVec3) -> DQuat {
    let dot = d.y;
    if dot < -1.0 + 1e-12 {
        return DQuat::from_xyzw(1.0, 0.0, 0.0, 0.0);
    }
    // cross(Y, d) = (d.z, 0, -d.x).
    DQuat::from_xyzw(d.z, 0.0, -d.x, 1.0 + dot).normalize()
}

/// A bar from `a` to `b` as an instance of [`prism`]: translation, rotation, scale.
pub fn bar_instance(a: DVec3, b: DVec3) -> (DVec3, DQuat, DVec3) {
    let d = b - a;
    let l = d.length();
    let q = if l > 0.0 { arc_from_y(d / l) } else { DQuat::IDENTITY };
    (a, q, DVec3::new(1.0, l, 1.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_instance_spans_its_bar() {
        let (a, b) = (DVec3::new(1.0, 2.0, 3.0), DVec3::new(-2.0, 0.5, 7.0));
        let (t, q, s) = bar_instance(a, b);
        let end = t + q * (DVec3::Y * s);
        assert!(end.distance(b) < 1e-12, "{end} vs {b}");
        let (t, q, s) = bar_instance(b, b - DVec3::Y * 4.0);
        assert!((t + q * (DVec3::Y * s)).distance(b - DVec3::Y * 4.0) < 1e-12);
    }

    #[test]
    fn the_shapes_are_closed_where_they_should_be() {
        let p = prism(0.1);
        assert_eq!((p.positions.len(), p.triangles.len()), (16, 16));
        let b = ball(0.2);
        assert_eq!((b.positions.len(), b.triangles.len()), (42, 80));
        // Every ball vertex on the sphere, every face turned outwards.
        for q in &b.positions {
            assert!((glam::Vec3::from_array(*q).length() - 0.2).abs() < 1e-6);
        }
        for [i, j, k] in &b.triangles {
            let [a, bb, c] = [*i, *j, *k].map(|n| glam::Vec3::from_array(b.positions[n as usize]));
            assert!((bb - a).cross(c - a).dot(a + bb + c) > 0.0);
        }
        // Prism sides face outwards.
        for [i, j, k] in &p.triangles {
            let [a, bb, c] = [*i, *j, *k].map(|n| glam::Vec3::from_array(p.positions[n as usize]));
            let out = glam::Vec3::new(a.x + bb.x + c.x, 0.0, a.z + bb.z + c.z);
            assert!((bb - a).cross(c - a).dot(out) > 0.0);
        }
    }
}
