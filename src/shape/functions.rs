//! The shape functions of the paper's torso geometry (step 5, Eqs. 1-5).
//!
//! - Eq. 2: a cubic Bezier written as a blend of two quadratic ones,
//!   Z(t) = (1 - t) B_{P0,P1,P2}(t) + t B_{P1,P2,P3}(t), with t = e(d) mapping the distance
//!   d in (d_min, d_max) linearly to (0, 1) (clamped outside). Used for z_p (distance to the
//!   edge) and z_f (distance to the nearest funnel centre).
//! - Eq. 4: Z_r(t, p) = -(1 - t) Z_max R(p), t = e(d) for the distance to the nearest ridge
//!   curve, Z_max per ridge group (x or y).
//! - Eq. 5: R(p) = 4p - 4p^2, p the parameter (0..1, by arc length) of the closest point on
//!   that ridge curve.
//! - Eq. 1: z = z_p(d_e) + z_f(d_f) + z_r(d_r, p).

use glam::DVec2;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A shape function of Eq. 2: four control values and the distance range mapped to t.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BezierShape {
    /// Control values P0..P3 (metres for z_p; fractions of the funnel's drop for z_f).
    pub p: [f64; 4],
    /// Distance mapped to t = 0, m.
    pub d_min: f64,
    /// Distance mapped to t = 1, m.
    pub d_max: f64,
}

/// Quadratic Bezier B_{a,b,c}(t).
fn quadratic(a: f64, b: f64, c: f64, t: f64) -> f64 {
    (1.0 - t) * (1.0 - t) * a + 2.0 * (1.0 - t) * t * b + t * t * c
}

impl BezierShape {
    /// t = e(d): linear from d_min to d_max, clamped to [0, 1].
    pub fn t(&self, d: f64) -> f64 {
        ((d - self.d_min) / (self.d_max - self.d_min)).clamp(0.0, 1.0)
    }

    /// Eq. 2 at parameter t.
    ///
    /// ```
    /// let z = spaceframe::shape::functions::BezierShape { p: [0.0, 1.0, 2.0, 3.0], d_min: 0.0,
    /// d_max: 1.0 };
    /// assert!((z.at(0.5) - 1.5).abs() < 1e-15); // evenly spaced controls give a straight line
    /// ```
    pub fn at(&self, t: f64) -> f64 {
        let [p0, p1, p2, p3] = self.p;
        (1.0 - t) * quadratic(p0, p1, p2, t) + t * quadratic(p1, p2, p3, t)
    }

    /// Eq. 2 at distance d.
    pub fn eval(&self, d: f64) -> f64 {
        self.at(self.t(d))
    }

    /// Whether Z(t) is monotone on [0, 1]: its derivative, the quadratic Bezier with
    /// controls 3(P1 - P0), 3(P2 - P1), 3(P3 - P2), does not take both signs. Returns the t
    /// where it turns back, if it does.
    pub fn turning_point(&self) -> Option<f64> {
        let [p0, p1, p2, p3] = self.p;
        let (a, b, c) = (p1 - p0, p2 - p1, p3 - p2);
        let scale = a.abs().max(b.abs()).max(c.abs()).max(1e-300);
        let mut samples = vec![(0.0, a), (1.0, c)];
        // Extremum of the derivative: d/dt of quadratic(a, b, c) = 2[(b - a)(1 - t) + (c - b)t] =
        // 0.
        let den = a - 2.0 * b + c;
        if den.abs() > 1e-15 * scale {
            let t = (a - b) / den;
            if t > 0.0 && t < 1.0 {
                samples.push((t, quadratic(a, b, c, t)));
            }
        }
        let extremum = samples.get(2).map(|(t, _)| *t);
        let pos = samples.iter().any(|(_, v)| *v > 1e-12 * scale);
        let neg = samples.iter().any(|(_, v)| *v < -1e-12 * scale);
        (pos && neg).then(|| extremum.unwrap_or(0.5))
    }
}

/// R(p) = 4p - 4p^2 (Eq. 5).
pub fn ridge_scale(p: f64) -> f64 {
    4.0 * p - 4.0 * p * p
}

/// Eq. 4: z_r = -(1 - t) Z_max R(p) with t = e(d) over (d_min, d_max).
pub fn ridge_term(d: f64, p: f64, d_min: f64, d_max: f64, z_max: f64) -> f64 {
    let t = ((d - d_min) / (d_max - d_min)).clamp(0.0, 1.0);
    -(1.0 - t) * z_max * ridge_scale(p)
}

/// The closest point of a plan polyline to `q`: (distance, arc-length parameter 0..1). The
/// points as the scenario holds them (`[f64; 2]`) or as vectors.
pub fn closest_on_polyline<P: Copy + Into<DVec2>>(points: &[P], q: DVec2) -> (f64, f64) {
    let at = |k: usize| -> DVec2 { points[k].into() };
    let total: f64 = (1..points.len()).map(|k| at(k - 1).distance(at(k))).sum();
    let (mut best, mut best_s, mut s) = (f64::INFINITY, 0.0, 0.0);
    for k in 1..points.len() {
        let (a, b) = (at(k - 1), at(k));
        let l = a.distance(b);
        let t = if l > 0.0 { ((q - a).dot(b - a) / (l * l)).clamp(0.0, 1.0) } else { 0.0 };
        let d = a.lerp(b, t).distance(q);
        if d < best {
            (best, best_s) = (d, s + t * l);
        }
        s += l;
    }
    (best, if total > 0.0 { best_s / total } else { 0.0 })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq2_matches_the_bernstein_form_and_the_endpoints() {
        let z = BezierShape { p: [16.0, 20.0, 24.0, 25.0], d_min: 0.0, d_max: 60.0 };
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let s = 1.0 - t;
            let bern = s * s * s * 16.0
                + 3.0 * s * s * t * 20.0
                + 3.0 * s * t * t * 24.0
                + t * t * t * 25.0;
            assert!((z.at(t) - bern).abs() < 1e-12, "t {t}");
        }
        assert_eq!(z.eval(-5.0), 16.0);
        assert_eq!(z.eval(100.0), 25.0);
        assert!(z.turning_point().is_none());
        let bad = BezierShape { p: [0.0, 5.0, -5.0, 1.0], d_min: 0.0, d_max: 1.0 };
        assert!(bad.turning_point().is_some());
        // Both ends rising but the derivative dips below zero between them: P = 0, 4, -1, 3
        // (derivative controls 12, -15, 12, value -1.5 at t = 0.5).
        assert!(BezierShape { p: [0.0, 4.0, -1.0, 3.0], d_min: 0.0, d_max: 1.0 }
            .turning_point()
            .is_some());
        // It only touches zero for P = 0, 3, 0, 3 (controls 9, -9, 9): still monotone.
        assert!(BezierShape { p: [0.0, 3.0, 0.0, 3.0], d_min: 0.0, d_max: 1.0 }
            .turning_point()
            .is_none());
        // Flat start and end (P1 = P0, P2 = P3) is monotone.
        assert!(BezierShape { p: [1.0, 1.0, 0.0, 0.0], d_min: 0.0, d_max: 1.0 }
            .turning_point()
            .is_none());
    }

    #[test]
    fn eq4_and_eq5_by_hand() {
        assert_eq!(ridge_scale(0.5), 1.0);
        assert_eq!(ridge_scale(0.0), 0.0);
        assert!((ridge_scale(0.25) - 0.75).abs() < 1e-15);
        // d = 5 in (0, 20): t = 0.25; p = 0.25: R = 0.75; Z_max = -4: z_r = -(0.75)(-4)(0.75) =
        // 2.25.
        assert!((ridge_term(5.0, 0.25, 0.0, 20.0, -4.0) - 2.25).abs() < 1e-12);
        assert_eq!(ridge_term(25.0, 0.5, 0.0, 20.0, -4.0), 0.0);
        let (d, p) = closest_on_polyline(
            &[DVec2::ZERO, DVec2::new(10.0, 0.0), DVec2::new(10.0, 10.0)],
            DVec2::new(12.0, 5.0),
        );
        assert!((d - 2.0).abs() < 1e-12 && (p - 0.75).abs() < 1e-12);
    }
}
