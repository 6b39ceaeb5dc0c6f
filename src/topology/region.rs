//! A plan region sampled once, for fast inside and clearance queries while seeding the
//! PTQ and Voronoi coarse meshes.

use glam::DVec2;

/// A plan region sampled once for fast inside and distance queries while seeding.
pub(crate) struct Region {
    poly: Vec<DVec2>,
    lo: DVec2,
    hi: DVec2,
    /// The polygon's segments (segment i from vertex i to i + 1) by the cells of a grid
    /// their boxes meet, so a query reads only the segments near it.
    cells: Buckets,
    /// And by the grid's rows their y-ranges meet: the segments a horizontal line through
    /// a point of the row can cross.
    strips: Buckets,
    /// The grid's cell size, and its columns and rows.
    cell: f64,
    dims: (usize, usize),
}

/// Segment indices in buckets, compressed: bucket k is `items[starts[k]..starts[k + 1]]`.
struct Buckets {
    starts: Vec<u32>,
    items: Vec<u32>,
}

impl Buckets {
    /// `n` buckets of the segments: segment i in each bucket `spans` lists for it.
    fn new(n: usize, spans: impl Iterator<Item = Vec<usize>> + Clone) -> Self {
        let mut starts = vec![0u32; n + 1];
        for ks in spans.clone() {
            ks.iter().for_each(|k| starts[k + 1] += 1);
        }
        for k in 0..n {
            starts[k + 1] += starts[k];
        }
        let mut fill = starts.clone();
        let mut items = vec![0u32; starts[n] as usize];
        for (i, ks) in spans.enumerate() {
            for k in ks {
                items[fill[k] as usize] = i as u32;
                fill[k] += 1;
            }
        }
        Self { starts, items }
    }

    fn get(&self, k: usize) -> &[u32] {
        &self.items[self.starts[k] as usize..self.starts[k + 1] as usize]
    }
}

/// Grid cells along the longer side of the region's bounding box.
const GRID_CELLS: f64 = 128.0;

type Span = std::ops::RangeInclusive<usize>;

impl Region {
    pub(crate) fn new(b: &super::outline::Boundary) -> Self {
        let poly: Vec<DVec2> =
            b.sample(b.signed_area().abs().sqrt() / 400.0).into_iter().map(|(p, _)| p).collect();
        let (lo, hi) = poly
            .iter()
            .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let cell = ((hi - lo).max_element() / GRID_CELLS).max(1e-9);
        let dims = (((hi.x - lo.x) / cell) as usize + 1, ((hi.y - lo.y) / cell) as usize + 1);
        let mut r = Self {
            poly,
            lo,
            hi,
            cells: Buckets { starts: vec![0], items: vec![] },
            strips: Buckets { starts: vec![0], items: vec![] },
            cell,
            dims,
        };
        let n = r.poly.len();
        let spans: Vec<(Span, Span)> = (0..n)
            .map(|i| {
                let (a, b) = (r.poly[i], r.poly[(i + 1) % n]);
                r.cell_range(a.min(b), a.max(b))
            })
            .collect();
        let in_cells = spans.iter().map(|(cols, rows)| {
            rows.clone().flat_map(|y| cols.clone().map(move |x| y * dims.0 + x)).collect()
        });
        r.cells = Buckets::new(dims.0 * dims.1, in_cells);
        r.strips = Buckets::new(dims.1, spans.iter().map(|(_, rows)| rows.clone().collect()));
        r
    }

    /// The grid's columns and rows the box `lo`..`hi` meets, clamped to the grid.
    fn cell_range(&self, lo: DVec2, hi: DVec2) -> (Span, Span) {
        let index = |q: f64, from: f64, len: usize| {
            (((q - from) / self.cell).max(0.0) as usize).min(len - 1)
        };
        let (nx, ny) = self.dims;
        (
            index(lo.x, self.lo.x, nx)..=index(hi.x, self.lo.x, nx),
            index(lo.y, self.lo.y, ny)..=index(hi.y, self.lo.y, ny),
        )
    }

    /// The bounding box (low, high corners).
    pub(crate) fn bounds(&self) -> (DVec2, DVec2) {
        (self.lo, self.hi)
    }

    /// Winding-number inside test, over the segments of `p`'s row of the grid (no other
    /// crosses the horizontal line through `p`).
    pub(crate) fn inside(&self, p: DVec2) -> bool {
        if !(self.lo.y..=self.hi.y).contains(&p.y) {
            return false;
        }
        let (_, rows) = self.cell_range(p, p);
        let mut wn = 0i32;
        let n = self.poly.len();
        for &i in self.strips.get(*rows.start()) {
            let i = i as usize;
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

    /// Inside and at least `clearance` from the outline, over the segments in the cells
    /// that the square of half-side `clearance` around `p` meets (no other comes nearer).
    pub(crate) fn clear(&self, p: DVec2, clearance: f64) -> bool {
        if !self.inside(p) {
            return false;
        }
        let n = self.poly.len();
        let reach = DVec2::splat(clearance);
        let (cols, rows) = self.cell_range(p - reach, p + reach);
        let far = |i: &u32| {
            let (a, b) = (self.poly[*i as usize], self.poly[(*i as usize + 1) % n]);
            let t = ((p - a).dot(b - a) / (b - a).length_squared().max(1e-300)).clamp(0.0, 1.0);
            a.lerp(b, t).distance_squared(p) >= clearance * clearance
        };
        rows.into_iter()
            .all(|y| cols.clone().all(|x| self.cells.get(y * self.dims.0 + x).iter().all(far)))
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Every query through the grid agrees with the same test over every segment, on the
    /// airport's outline, at points inside, outside, on the grid's edges and beyond it.
    #[test]
    fn the_grid_finds_what_every_segment_would() {
        let boundary = crate::presets::airport().outline.validate().unwrap();
        let r = Region::new(&boundary);
        let n = r.poly.len();
        let seg = |i: usize| (r.poly[i], r.poly[(i + 1) % n]);
        let inside = |p: DVec2| {
            let crossings = (0..n).map(seg).map(|(a, c)| {
                let side = (c.x - a.x) * (p.y - a.y) - (p.x - a.x) * (c.y - a.y);
                match (a.y <= p.y, c.y > p.y, c.y <= p.y) {
                    (true, true, _) if side > 0.0 => 1,
                    (false, _, true) if side < 0.0 => -1,
                    _ => 0,
                }
            });
            crossings.sum::<i32>() != 0
        };
        let clear = |p: DVec2, c: f64| {
            inside(p)
                && (0..n).map(seg).all(|(a, b)| {
                    let t =
                        ((p - a).dot(b - a) / (b - a).length_squared().max(1e-300)).clamp(0.0, 1.0);
                    a.lerp(b, t).distance_squared(p) >= c * c
                })
        };
        let (lo, hi) = r.bounds();
        let (mut ins, mut clears) = (0, 0);
        for i in -5..=105 {
            for j in -5..=105 {
                let p = lo + (hi - lo) * DVec2::new(i as f64, j as f64) / 100.0;
                assert_eq!(r.inside(p), inside(p), "inside at {p}");
                ins += inside(p) as usize;
                for c in [0.0, 3.0, 40.0, 400.0] {
                    assert_eq!(r.clear(p, c), clear(p, c), "clear by {c} at {p}");
                    clears += clear(p, c) as usize;
                }
            }
        }
        // The test saw both answers.
        assert!(ins > 1000 && ins < 12_000 && clears > 1000, "{ins} inside, {clears} clear");
    }
}
