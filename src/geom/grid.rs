//! A uniform 3D grid over the bounding boxes of a triangle soup: the one spatial index of
//! triangles in the crate. The smoother's reference surface (`smooth::ReferenceSurface`)
//! and the offset check (`frame::offset::Triangles`) both ask small, local questions (the
//! triangles within a ball a fraction of an edge wide, or within a face's required
//! distance), which a grid of cells about two triangles wide answers by visiting a few
//! cells, where a tree descends from its root every time. Built in two counting passes (no
//! sorting), and exact: a box is listed in every cell it meets, and a query reports each
//! box that meets it once (in the first cell the two share), in a fixed order.

use glam::DVec3;

/// At most this many cells per box (plus a few): the cell size grows until it holds.
const CELLS_PER_TRIANGLE: usize = 8;

/// Boxes (of triangles) by the grid cells they meet (compressed rows).
#[derive(Clone, Debug, Default)]
pub(crate) struct BoxGrid {
    /// The corner of cell (0, 0, 0).
    origin: DVec3,
    /// The cell's edge and its inverse.
    size: f64,
    inv: f64,
    /// Cells along x, y and z.
    dims: [usize; 3],
    /// Cell c's boxes are `items[start[c]..start[c + 1]]`, ascending: a box's index in the
    /// low bits, and in the top three ([`FIRST`]) whether this cell is the first the box
    /// meets along x, y and z (so a query need not fetch the box to skip a repeat).
    start: Vec<u32>,
    items: Vec<u32>,
    /// The boxes' corners.
    boxes: Vec<[DVec3; 2]>,
}

/// The bits of an item that say along which axes its cell is the box's first.
const FIRST: u32 = 7 << 29;

/// The bounding box of a triangle.
pub(crate) fn triangle_box([a, b, c]: &[DVec3; 3]) -> [DVec3; 2] {
    [a.min(*b).min(*c), a.max(*b).max(*c)]
}

/// The axes (bits x, y, z) along which cell `c` is cell `first`.
#[inline(always)]
fn first_axes(c: [u32; 3], first: [u32; 3]) -> u32 {
    (c[0] == first[0]) as u32 | ((c[1] == first[1]) as u32) << 1 | ((c[2] == first[2]) as u32) << 2
}

/// Whether box `b` meets the closed box [lo, hi].
#[inline(always)]
pub(crate) fn meets(b: &[DVec3; 2], lo: DVec3, hi: DVec3) -> bool {
    b[0].cmple(hi).all() && b[1].cmpge(lo).all()
}

impl BoxGrid {
    /// Indexes the bounding boxes of `triangles` (their indices are the queries' answers).
    pub fn of_triangles(triangles: &[[DVec3; 3]]) -> Self {
        Self::new(triangles.iter().map(triangle_box).collect())
    }

    /// Indexes `boxes` (lower and upper corners; their indices are the queries' answers).
    pub fn new(boxes: Vec<[DVec3; 2]>) -> Self {
        assert!(boxes.len() < 1 << 29, "a box grid holds fewer than 2^29 boxes");
        let Some(lo) = boxes.iter().map(|b| b[0]).reduce(DVec3::min) else {
            return Self::default();
        };
        let hi = boxes.iter().map(|b| b[1]).fold(lo, DVec3::max);
        let extent: f64 = boxes.iter().map(|b| (b[1] - b[0]).max_element()).sum();
        let n = boxes.len();
        let span = (hi - lo).max_element().max(f64::MIN_POSITIVE);
        let mut size = (2.0 * extent / n as f64).max(span * 1e-6);
        let dims = loop {
            let d = ((hi - lo) / size).to_array().map(|x| x.floor() as usize + 1);
            if d.iter().product::<usize>() <= CELLS_PER_TRIANGLE * n + 64 {
                break d;
            }
            size *= 1.25;
        };
        let mut grid = Self {
            origin: lo,
            size,
            inv: 1.0 / size,
            dims,
            start: vec![0; dims.iter().product::<usize>() + 1],
            items: Vec::new(),
            boxes,
        };
        grid.fill();
        grid
    }

    /// The cell index along `axis` of coordinate `x` (clamped to the grid). The cast
    /// truncates, which is the floor for the coordinates at or past the origin and, like
    /// the floor clamped, 0 for those before it (and for NaN): the floor without its call
    /// (a library function on baseline x86-64, which lacks SSE4.1's rounding; wasm has an
    /// instruction for it).
    #[inline(always)]
    fn cell(&self, x: DVec3, axis: usize) -> u32 {
        let c = (x[axis] - self.origin[axis]) * self.inv;
        (c as u32).min(self.dims[axis] as u32 - 1)
    }

    /// The cells a box meets, along each axis.
    fn cells_of(&self, b: &[DVec3; 2]) -> [std::ops::RangeInclusive<u32>; 3] {
        [0, 1, 2].map(|k| self.cell(b[0], k)..=self.cell(b[1], k))
    }

    fn flat(&self, [i, j, k]: [u32; 3]) -> usize {
        (k as usize * self.dims[1] + j as usize) * self.dims[0] + i as usize
    }

    /// Two counting passes: how many boxes each cell holds, then the boxes.
    fn fill(&mut self) {
        for t in 0..self.boxes.len() {
            self.each_cell(t, |g, c, _| g.start[c + 1] += 1);
        }
        for c in 1..self.start.len() {
            self.start[c] += self.start[c - 1];
        }
        self.items = vec![0; *self.start.last().unwrap_or(&0) as usize];
        let mut at: Vec<u32> = self.start[..self.start.len() - 1].to_vec();
        for t in 0..self.boxes.len() {
            self.each_cell(t, |g, c, first| {
                g.items[at[c] as usize] = t as u32 | first << 29;
                at[c] += 1;
            });
        }
    }

    /// Calls `f` for each cell box `t` meets, with the axes along which it is the box's
    /// first (bits x, y, z).
    fn each_cell(&mut self, t: usize, mut f: impl FnMut(&mut Self, usize, u32)) {
        let [ri, rj, rk] = self.cells_of(&self.boxes[t]);
        let f0 = [*ri.start(), *rj.start(), *rk.start()];
        for k in rk {
            for j in rj.clone() {
                for i in ri.clone() {
                    let c = self.flat([i, j, k]);
                    f(self, c, first_axes([i, j, k], f0));
                }
            }
        }
    }

    /// Calls `f` once for every box that meets the closed box [lo, hi] (its index and
    /// corners): in each cell of the query, a box counts only in the first cell it shares
    /// with it. The order is fixed: cells by z, y, x, each cell's boxes ascending.
    #[inline]
    pub fn each_near(&self, lo: DVec3, hi: DVec3, mut f: impl FnMut(u32, &[DVec3; 2])) {
        if self.boxes.is_empty() {
            return;
        }
        let q = [lo, hi];
        let [ri, rj, rk] = self.cells_of(&q);
        let q0 = [*ri.start(), *rj.start(), *rk.start()];
        for k in rk {
            for j in rj.clone() {
                for i in ri.clone() {
                    // A box meeting this cell counts here when, along every axis, the cell
                    // is the box's first or the query's first (then it is the first they
                    // share).
                    let at_query = first_axes([i, j, k], q0) << 29;
                    let c = self.flat([i, j, k]);
                    for &item in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                        if (item | at_query) & FIRST != FIRST {
                            continue;
                        }
                        let t = item & !FIRST;
                        let b = &self.boxes[t as usize];
                        if meets(b, lo, hi) {
                            f(t, b);
                        }
                    }
                }
            }
        }
    }

    /// The grid's bounds, for a search that must cover every box.
    pub fn bounds(&self) -> Option<[DVec3; 2]> {
        let hi = self.origin + DVec3::from(self.dims.map(|d| d as f64)) * self.size;
        (!self.boxes.is_empty()).then_some([self.origin, hi])
    }

    /// The cell edge (the first radius of a nearest search).
    pub fn cell_size(&self) -> f64 {
        self.size
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fixed pseudo-random soup of small and a few large triangles over a flat box.
    fn soup() -> Vec<[DVec3; 3]> {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut r = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..600)
            .map(|i| {
                let c = DVec3::new(100.0 * r(), 60.0 * r(), 5.0 * r());
                let size = if i % 97 == 0 { 40.0 } else { 2.0 };
                [0, 1, 2].map(|_| c + size * DVec3::new(r() - 0.5, r() - 0.5, 0.2 * r()))
            })
            .collect()
    }

    #[test]
    fn a_query_box_meets_exactly_the_triangles_a_scan_finds_each_once() {
        let tris = soup();
        let grid = BoxGrid::of_triangles(&tris);
        for (k, t) in tris.iter().enumerate().step_by(7) {
            let r = [0.0, 0.5, 3.0, 30.0][k % 4];
            let (lo, hi) = (t[0] - DVec3::splat(r), t[0] + DVec3::splat(r));
            let mut got = Vec::new();
            grid.each_near(lo, hi, |i, _| got.push(i));
            got.sort_unstable();
            let want: Vec<u32> = (0..tris.len() as u32)
                .filter(|&i| meets(&grid.boxes[i as usize], lo, hi))
                .collect();
            assert_eq!(got, want, "query {k} of half-width {r}");
        }
    }

    #[test]
    fn a_nearest_search_agrees_with_brute_force_inside_and_outside_the_grid() {
        let tris = soup();
        let surface = crate::smooth::ReferenceSurface::from_triangles(tris.clone());
        for k in 0..200 {
            let f = k as f64;
            let p = DVec3::new(-50.0 + 1.3 * f, -20.0 + 0.7 * f, 2.0 * (f * 0.37).sin());
            let brute = tris
                .iter()
                .map(|t| crate::geom::closest_on_triangle(p, *t).distance(p))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(surface.distance(p), brute, "point {k} at {p}");
        }
    }
}
