//! Small geometric queries shared by the solvers: closest points on segments and triangles,
//! circumcentres, triangle-triangle distances.

use glam::{DVec2, DVec3};

pub(crate) mod cells;
pub(crate) mod grid;

/// Transcendental functions from the `libm` crate, the same code natively and in wasm.
///
/// `f64::sin` and friends call the platform's C library natively but a Rust port in wasm;
/// they may differ in the last bit, which breaks bit-for-bit determinism between the CLI and
/// the browser. Every transcendental function that reaches geometry goes through here.
pub mod det {
    use glam::{DVec2, DVec3};

    /// sin x.
    pub fn sin(x: f64) -> f64 {
        libm::sin(x)
    }
    /// cos x.
    pub fn cos(x: f64) -> f64 {
        libm::cos(x)
    }
    /// tan x.
    pub fn tan(x: f64) -> f64 {
        libm::tan(x)
    }
    /// atan x.
    pub fn atan(x: f64) -> f64 {
        libm::atan(x)
    }
    /// The angle of a 2D vector, atan2(y, x).
    pub fn to_angle(v: DVec2) -> f64 {
        libm::atan2(v.y, v.x)
    }
    /// The unit vector at angle `a`.
    pub fn from_angle(a: f64) -> DVec2 {
        DVec2::new(libm::cos(a), libm::sin(a))
    }
    /// The angle between two vectors, radians, in [0, pi].
    pub fn angle_between(a: DVec3, b: DVec3) -> f64 {
        acos((a.dot(b) / (a.length_squared() * b.length_squared()).sqrt()).clamp(-1.0, 1.0))
    }

    /// acos x, in [0, pi]: libm's `acos` (FreeBSD's e_acos.c, Sun Microsystems 1993:
    /// "Permission to use, copy, modify, and distribute this software is freely granted,
    /// provided that this notice is preserved"), the same operations in the same order, so
    /// the same result bit for bit, but with the square root as one instruction: on wasm32
    /// libm computes it in software (its intrinsics need a nightly feature), which made it
    /// the costliest part of every angle measured in the worker.
    pub fn acos(x: f64) -> f64 {
        // pi/2 split into a high and a low part (libm's bit patterns).
        const PIO2_HI: f64 = f64::from_bits(0x3FF921FB_54442D18);
        const PIO2_LO: f64 = f64::from_bits(0x3C91A626_33145C07);
        let tiny = f64::from_bits(0x3870000000000000); // 2^-120
        let hx = (x.to_bits() >> 32) as u32;
        let ix = hx & 0x7fffffff;
        if ix >= 0x3ff00000 {
            // |x| >= 1 or NaN: acos(1) = 0, acos(-1) = pi, else NaN.
            if ((ix - 0x3ff00000) | x.to_bits() as u32) == 0 {
                return if (hx >> 31) != 0 { 2. * PIO2_HI + tiny } else { 0. };
            }
            return f64::NAN;
        }
        if ix < 0x3fe00000 {
            // |x| < 0.5: pi/2 - (x + x^3 R(x^2)).
            if ix <= 0x3c600000 {
                return PIO2_HI + tiny;
            }
            return PIO2_HI - (x - (PIO2_LO - x * acos_r(x * x)));
        }
        if (hx >> 31) != 0 {
            // x < -0.5: pi - 2 asin(sqrt((1 + x) / 2)).
            let z = (1.0 + x) * 0.5;
            let s = z.sqrt();
            let w = acos_r(z) * s - PIO2_LO;
            return 2. * (PIO2_HI - (s + w));
        }
        // x > 0.5: 2 asin(sqrt((1 - x) / 2)), the root split into a high part and a
        // correction.
        let z = (1.0 - x) * 0.5;
        let s = z.sqrt();
        let df = f64::from_bits(s.to_bits() & 0xff_ff_ff_ff_00_00_00_00);
        let c = (z - df * df) / (s + df);
        let w = acos_r(z) * s + c;
        2. * (df + w)
    }

    /// The rational approximation R(z) of asin's odd part, as in libm's acos.
    fn acos_r(z: f64) -> f64 {
        const PS: [f64; 6] = [
            f64::from_bits(0x3FC55555_55555555),
            f64::from_bits(0xBFD4D612_03EB6F7D),
            f64::from_bits(0x3FC9C155_0E884455),
            f64::from_bits(0xBFA48228_B5688F3B),
            f64::from_bits(0x3F49EFE0_7501B288),
            f64::from_bits(0x3F023DE1_0DFDF709),
        ];
        const QS: [f64; 4] = [
            f64::from_bits(0xC0033A27_1C8A2D4B),
            f64::from_bits(0x40002AE5_9C598AC8),
            f64::from_bits(0xBFE6066C_1B8D0159),
            f64::from_bits(0x3FB3B8C5_B12E9282),
        ];
        let p = z * (PS[0] + z * (PS[1] + z * (PS[2] + z * (PS[3] + z * (PS[4] + z * PS[5])))));
        let q = 1.0 + z * (QS[0] + z * (QS[1] + z * (QS[2] + z * QS[3])));
        p / q
    }
}

/// Whether plan point `q` lies inside the closed polygon `poly` (even-odd rule, either
/// orientation).
///
/// ```
/// let square = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]];
/// assert!(spaceframe::geom::point_in_polygon(&square, glam::DVec2::new(1.0, 1.0)));
/// assert!(!spaceframe::geom::point_in_polygon(&square, glam::DVec2::new(3.0, 1.0)));
/// ```
pub fn point_in_polygon<P: Copy + Into<DVec2>>(poly: &[P], q: DVec2) -> bool {
    let mut odd = false;
    for k in 0..poly.len() {
        let (a, b): (DVec2, DVec2) = (poly[k].into(), poly[(k + 1) % poly.len()].into());
        if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            odd = !odd;
        }
    }
    odd
}

/// `f64::min` as libm's `fmin` computes it (the other operand when one is NaN, else the
/// smaller, `y` on a tie), written out so that it inlines. On wasm32 `f64::min` is a call to
/// `fmin`, because wasm's own `f64.min` treats NaN differently; in the inner loops (the
/// offset check, form finding) those calls cost more than the comparisons, about a tenth of
/// a depth edit in the worker. The result is the same number natively and in wasm.
#[inline(always)]
pub fn fmin(x: f64, y: f64) -> f64 {
    if y.is_nan() || x < y {
        x
    } else {
        y
    }
}

/// `f64::max` as libm's `fmax` computes it (see [`fmin`]).
#[inline(always)]
pub fn fmax(x: f64, y: f64) -> f64 {
    if x.is_nan() || x < y {
        y
    } else {
        x
    }
}

/// [`fmin`] for operands that are never NaN (distances and projections of finite points):
/// the same number, one comparison (`minsd` natively), without the NaN test the inner
/// loops of the offset check otherwise pay about a tenth of their instructions for.
#[inline(always)]
pub fn lesser(x: f64, y: f64) -> f64 {
    if x < y {
        x
    } else {
        y
    }
}

/// [`fmax`] for operands that are never NaN (see [`lesser`]).
#[inline(always)]
pub fn greater(x: f64, y: f64) -> f64 {
    if x < y {
        y
    } else {
        x
    }
}

/// `DVec3::min` with [`fmin`] per component.
#[inline(always)]
pub fn vmin(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z))
}

/// `DVec3::max` with [`fmax`] per component.
#[inline(always)]
pub fn vmax(a: DVec3, b: DVec3) -> DVec3 {
    DVec3::new(fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z))
}

/// Plan distance from `q` to the boundary of the closed polygon `poly`.
pub fn polygon_boundary_distance<P: Copy + Into<DVec2>>(poly: &[P], q: DVec2) -> f64 {
    (0..poly.len())
        .map(|k| {
            let (a, b): (DVec2, DVec2) = (poly[k].into(), poly[(k + 1) % poly.len()].into());
            let t = ((q - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
            q.distance(a + (b - a) * t)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Closest point on segment ab.
pub fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    a + ab * t
}

/// Closest point on a triangle (Ericson, Real-Time Collision Detection, 5.1.5).
pub fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The barycentric coordinates of `p` (a point in the triangle's plane) in [a, b, c], from
/// the areas of the sub-triangles; the centroid's for a degenerate triangle.
pub fn barycentric(p: DVec3, [a, b, c]: [DVec3; 3]) -> [f64; 3] {
    let n = (b - a).cross(c - a);
    let n2 = n.length_squared();
    if n2 == 0.0 {
        return [1.0 / 3.0; 3];
    }
    let wa = (b - p).cross(c - p).dot(n) / n2;
    let wb = (c - p).cross(a - p).dot(n) / n2;
    [wa, wb, 1.0 - wa - wb]
}

/// The unit normal of triangle [a, b, c] (counter-clockwise, right-hand rule), zero when
/// it is degenerate: the one definition of a face normal ([`face_normals`], the seams').
pub fn unit_normal([a, b, c]: [DVec3; 3]) -> DVec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// The [`unit_normal`] of every face of `mesh` at positions `x`, indexed by `FaceId` (the
/// offset's, the envelope's dihedrals, the GLB's shading normals).
pub fn face_normals(mesh: &crate::mesh::Mesh, x: &[DVec3]) -> Vec<DVec3> {
    mesh.faces().map(|f| unit_normal(mesh.face_vertices(f).map(|v| x[v.index()]))).collect()
}

/// The circumcentre of a triangle in 3D (in its plane); `None` when degenerate.
///
/// c = a + ((|ac|^2 (ab x ac) x ab + |ab|^2 ac x (ab x ac)) / (2 |ab x ac|^2)).
pub fn circumcentre(a: DVec3, b: DVec3, c: DVec3) -> Option<DVec3> {
    let (ab, ac) = (b - a, c - a);
    let n = ab.cross(ac);
    let n2 = n.length_squared();
    if n2 <= 1e-300 {
        return None;
    }
    Some(a + (n.cross(ab) * ac.length_squared() + ac.cross(n) * ab.length_squared()) / (2.0 * n2))
}

/// Closest points of segments p1q1 and p2q2 (Ericson, Real-Time Collision Detection, 5.1.9).
pub fn closest_segment_segment(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (DVec3, DVec3) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    const EPS: f64 = 1e-300;
    let (s, t);
    if a <= EPS && e <= EPS {
        return (p1, p2);
    }
    if a <= EPS {
        s = 0.0;
        t = (f / e).clamp(0.0, 1.0);
    } else {
        let c = d1.dot(r);
        if e <= EPS {
            t = 0.0;
            s = (-c / a).clamp(0.0, 1.0);
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s0 = if denom > EPS { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t0 = (b * s0 + f) / e;
            if t0 < 0.0 {
                t0 = 0.0;
                s0 = (-c / a).clamp(0.0, 1.0);
            } else if t0 > 1.0 {
                t0 = 1.0;
                s0 = ((b - c) / a).clamp(0.0, 1.0);
            }
            s = s0;
            t = t0;
        }
    }
    (p1 + d1 * s, p2 + d2 * t)
}

/// Whether segment pq crosses or touches triangle abc (Moller-Trumbore with the parameter
/// restricted to the segment).
pub fn segment_hits_triangle(p: DVec3, q: DVec3, [a, b, c]: [DVec3; 3]) -> bool {
    let d = q - p;
    let (e1, e2) = (b - a, c - a);
    let h = d.cross(e2);
    let det = e1.dot(h);
    let scale = e1.length() * e2.length() * d.length();
    if det.abs() <= 1e-14 * scale {
        return false; // parallel: the edge-edge and vertex-face distances cover coplanar cases
    }
    let inv = 1.0 / det;
    let s = p - a;
    let u = inv * s.dot(h);
    if !(0.0..=1.0).contains(&u) {
        return false;
    }
    let qv = s.cross(e1);
    let v = inv * d.dot(qv);
    if v < 0.0 || u + v > 1.0 {
        return false;
    }
    let t = inv * e2.dot(qv);
    (0.0..=1.0).contains(&t)
}

/// A triangle's plane: unit normal and offset (n . p = c on the plane).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Plane {
    pub(crate) n: DVec3,
    pub(crate) c: f64,
}

impl Plane {
    /// The plane of `t`, `None` when it is degenerate.
    pub(crate) fn of(t: [DVec3; 3]) -> Option<Self> {
        let n = (t[1] - t[0]).cross(t[2] - t[0]).try_normalize()?;
        Some(Self { n, c: n.dot(t[0]) })
    }

    /// How far `u` lies from this plane when wholly on one side (its nearest corner's
    /// distance), else 0: a lower bound of the distance from `u` to any triangle in it.
    pub(crate) fn separation(&self, u: [DVec3; 3]) -> f64 {
        let [a, b, c] = u.map(|p| self.n.dot(p) - self.c);
        // A NaN fails every comparison: no side, 0.
        if (a > 0.0 && b > 0.0 && c > 0.0) || (a < 0.0 && b < 0.0 && c < 0.0) {
            lesser(lesser(a.abs(), b.abs()), c.abs())
        } else {
            0.0
        }
    }
}

/// A lower bound of the squared distance from `p` to a triangle with box `b` and plane
/// `plane` (`None` when degenerate): the larger of the squared gaps to the box and to the
/// plane. Rounded like the distances it bounds, so a triangle whose bound exceeds
/// [`widened2`] of a distance measured is farther than that.
#[inline(always)]
pub(crate) fn point_bound2(b: &[DVec3; 2], plane: Option<Plane>, p: DVec3) -> f64 {
    let gap2 = vmax(vmax(b[0] - p, p - b[1]), DVec3::ZERO).length_squared();
    let off = plane.map_or(0.0, |q| q.n.dot(p) - q.c);
    fmax(gap2, off * off)
}

/// The floor of `v` as an integer, as `v.floor() as i64` gives it (saturating, 0 for
/// NaN), by truncation and a correction instead of the floor's call: a library function
/// on baseline x86-64, which lacks SSE4.1's rounding, and the costliest part of the hashed
/// cell lookups (the mirror partners of every node, the weld of every node).
///
/// ```
/// for v in [-2.5, -2.0, -0.5, -0.0, 0.0, 0.5, 2.0, 2.5, 1e300, -1e300, f64::NAN] {
///     assert_eq!(spaceframe::geom::floor_i64(v), v.floor() as i64, "{v}");
/// }
/// ```
#[inline(always)]
pub fn floor_i64(v: f64) -> i64 {
    let t = v as i64;
    t.saturating_sub(i64::from(v < t as f64))
}

/// A squared distance widened by far more than its rounding: nothing measured farther than
/// this can be nearer.
pub fn widened2(d2: f64) -> f64 {
    d2 * (1.0 + 1e-9) + 1e-12
}

/// The exact distance between two triangles: zero when they intersect, otherwise the
/// smallest of the six vertex-triangle and nine edge-edge distances (the closest pair of two
/// disjoint triangles is always realised by one of these feature pairs).
pub fn triangle_distance(t: [DVec3; 3], u: [DVec3; 3]) -> f64 {
    for i in 0..3 {
        let j = (i + 1) % 3;
        if segment_hits_triangle(t[i], t[j], u) || segment_hits_triangle(u[i], u[j], t) {
            return 0.0;
        }
    }
    separated_triangle_distance(t, u)
}

/// [`triangle_distance`] of two triangles known not to meet (for example, one lies wholly
/// on one side of the other's plane): the smallest of the vertex-face and edge-edge
/// distances, without the intersection tests.
pub fn separated_triangle_distance(t: [DVec3; 3], u: [DVec3; 3]) -> f64 {
    let mut d2 = f64::INFINITY;
    for i in 0..3 {
        d2 = lesser(d2, closest_on_triangle(t[i], u).distance_squared(t[i]));
        d2 = lesser(d2, closest_on_triangle(u[i], t).distance_squared(u[i]));
        for j in 0..3 {
            let (x, y) = closest_segment_segment(t[i], t[(i + 1) % 3], u[j], u[(j + 1) % 3]);
            d2 = lesser(d2, x.distance_squared(y));
        }
    }
    d2.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn acos_is_libms_bit_for_bit() {
        let mut x = -1.0f64;
        while x <= 1.0 {
            for v in [x, x.next_up(), x.next_down()].into_iter().filter(|v| v.abs() <= 1.0) {
                assert_eq!(det::acos(v).to_bits(), libm::acos(v).to_bits(), "acos({v})");
            }
            x += 1.0 / 4099.0;
        }
        for v in [-1.0, 1.0, 0.0, -0.0, 0.5, -0.5, 1e-300] {
            assert_eq!(det::acos(v).to_bits(), libm::acos(v).to_bits(), "acos({v})");
        }
        for v in [f64::NAN, 1.5, -2.0, 1.0f64.next_up()] {
            assert!(det::acos(v).is_nan(), "acos({v})");
        }
    }

    #[test]
    fn circumcentre_is_equidistant() {
        let (a, b, c) =
            (DVec3::new(0.0, 0.0, 1.0), DVec3::new(3.0, 0.5, 1.0), DVec3::new(1.0, 2.0, 2.0));
        let o = circumcentre(a, b, c).unwrap();
        assert!(
            (o.distance(a) - o.distance(b)).abs() < 1e-12
                && (o.distance(a) - o.distance(c)).abs() < 1e-12
        );
        assert!((o - a).dot((b - a).cross(c - a)).abs() < 1e-12, "in the plane");
        assert!(circumcentre(a, a, c).is_none());
        let q = closest_on_triangle(DVec3::new(0.2, 0.2, 5.0), [DVec3::ZERO, DVec3::X, DVec3::Y]);
        assert!(q.distance(DVec3::new(0.2, 0.2, 0.0)) < 1e-15, "{q}");
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), [DVec3::ZERO, DVec3::X, DVec3::Y]),
            DVec3::ZERO
        );
    }

    #[test]
    fn triangle_distances() {
        let t = [DVec3::ZERO, DVec3::X, DVec3::Y];
        // Parallel, one unit above: vertex-face distance.
        assert!((triangle_distance(t, t.map(|p| p + DVec3::Z)) - 1.0).abs() < 1e-15);
        // Crossing: zero.
        let u = [DVec3::new(0.2, 0.2, -1.0), DVec3::new(0.2, 0.2, 1.0), DVec3::new(0.3, 0.1, 1.0)];
        assert_eq!(triangle_distance(t, u), 0.0);
        // Edge-edge: skew edges 2 apart in z, crossing in plan.
        let v = [DVec3::new(0.5, -1.0, 2.0), DVec3::new(0.5, 1.0, 2.0), DVec3::new(0.5, 0.0, 5.0)];
        let w = [DVec3::new(-1.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 0.0, -3.0)];
        assert!((triangle_distance(v, w) - 2.0).abs() < 1e-15, "{}", triangle_distance(v, w));
        let (a, b) = closest_segment_segment(v[0], v[1], w[0], w[1]);
        assert!(
            a.distance(DVec3::new(0.5, 0.0, 2.0)) < 1e-15
                && b.distance(DVec3::new(0.5, 0.0, 0.0)) < 1e-15
        );
    }
}
