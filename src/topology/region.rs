//! A plan region sampled once, for fast inside and clearance queries while seeding the
//! PTQ and Voronoi coarse meshes.

use glam::DVec2;

/// A plan region sampled once for fast inside and distance queries while seeding.
pub(crate) struct Region {
    poly: Vec<DVec2>,
    lo: DVec2,
    hi: DVec2,
}

impl Region {
    pub(crate) fn new(b: &super::outline::Boundary) -> Self {
        let poly: Vec<DVec2> =
            b.sample(b.signed_area().abs().sqrt() / 400.0).into_iter().map(|(p, _)| p).collect();
        let (lo, hi) = poly
            .iter()
            .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        Self { poly, lo, hi }
    }

    /// The bounding box (low, high corners).
    pub(crate) fn bounds(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }

    /// Winding-number inside test.
    pub(crate) fn inside(&self, p: DVec2) -> bool {
        let mut wn = 0i32;
        let n = self.poly.len();
        for i in 0..n {
            let (a, c) = (self.poly[i], self.poly[(i + 1) % n]);
            let side = (c.x - a.x) * (p.y - a.y) - (p.x - a.x) * (c.y - a.y);
            if a.y <= p.y {
                if c.y > p.y && side > 0.0 {
                    wn += 1;
                }
            } else if c.y <= p.y && side < 0.0 {
                wn -= 1;
            }
        }
        wn != 0
    }

    /// Inside and at least `clearance` from the outline.
    pub(crate) fn clear(&self, p: DVec2, clearance: f64) -> bool {
        if !self.inside(p) {
            return false;
        }
        let n = self.poly.len();
        (0..n).all(|i| {
            let (a, b) = (self.poly[i], self.poly[(i + 1) % n]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared().max(1e-300)).clamp(0.0, 1.0);
            a.lerp(b, t).distance_squared(p) >= clearance * clearance
        })
    }

    /// The distance from `p` to the outline polygon.
    pub(crate) fn distance_to_edge(&self, p: DVec2) -> f64 {
        let n = self.poly.len();
        (0..n)
            .map(|i| {
                let (a, b) = (self.poly[i], self.poly[(i + 1) % n]);
                let e = b - a;
                let t = ((p - a).dot(e) / e.length_squared().max(1e-300)).clamp(0.0, 1.0);
                a.lerp(b, t).distance(p)
            })
            .fold(f64::INFINITY, f64::min)
    }

    /// Seeds on a hexagonal lattice of spacing `h` (rows along x), `clearance` from the
    /// outline and accepted by `keep`.
    pub(crate) fn hex_lattice(
        &self,
        h: f64,
        clearance: f64,
        keep: impl Fn(DVec2) -> bool,
    ) -> Vec<DVec2> {
        let mut out = Vec::new();
        let dy = 0.5 * 3f64.sqrt() * h;
        let rows = ((self.hi.y - self.lo.y) / dy).floor() as usize;
        // Centre the lattice in the bounding box so symmetric plans get symmetric seeds.
        let y0 = 0.5 * (self.lo.y + self.hi.y) - 0.5 * rows as f64 * dy;
        for row in 0..=rows {
            let y = y0 + row as f64 * dy;
            let cols = ((self.hi.x - self.lo.x) / h).floor() as usize;
            let x0 = 0.5 * (self.lo.x + self.hi.x) - 0.5 * cols as f64 * h
                + if row % 2 == 1 { 0.5 * h } else { 0.0 };
            for col in 0..=cols {
                let p = DVec2::new(x0 + col as f64 * h, y);
                if keep(p) && self.clear(p, clearance) {
                    out.push(p);
                }
            }
        }
        out
    }
}
