//! Points by position, for the mirror-partner lookups (a node's image against the nearest
//! node within [`PARTNER_TOLERANCE_M`]) that the symmetry report, the multigrid's
//! transfers and the bridge welds each make: one hash of cells, built in one pass.

use glam::DVec3;
use rustc_hash::FxHashMap;

use crate::topology::mirror::PARTNER_TOLERANCE_M;

/// Points hashed by cells twice [`PARTNER_TOLERANCE_M`] wide: the ball of that radius
/// around a point meets at most two cells along each axis, so a partner is found among at
/// most eight cells. Each cell is a list threaded through `next` from its first point in
/// `head` (no allocation per cell), keyed by [`PartnerCells::slot`]. The points themselves
/// are the caller's (passed again to each query).
pub(crate) struct PartnerCells {
    head: FxHashMap<u64, u32>,
    next: Vec<u32>,
}

impl PartnerCells {
    const SIZE: f64 = 2.0 * PARTNER_TOLERANCE_M;

    fn key(p: DVec3) -> [i64; 3] {
        (p / Self::SIZE).to_array().map(crate::geom::floor_i64)
    }

    /// A cell's hash key: its three indices' low 21 bits. Cells 2^21 apart (4 km) share
    /// a key and so a list, which costs a distance each and changes no answer (a point
    /// counts only within the tolerance).
    fn slot(c: [i64; 3]) -> u64 {
        const LOW: u64 = (1 << 21) - 1;
        (c[0] as u64 & LOW) | (c[1] as u64 & LOW) << 21 | (c[2] as u64 & LOW) << 42
    }

    /// Hashes the points `x` (their indices are the queries' answers).
    pub fn new(x: &[DVec3]) -> Self {
        let mut head: FxHashMap<u64, u32> = FxHashMap::default();
        head.reserve(x.len());
        let mut next = vec![u32::MAX; x.len()];
        // In chunks (see `crate::tier`): one pass over every node of the full model.
        crate::tier::in_chunks(x.len(), |r| {
            for i in r {
                if let Some(first) = head.insert(Self::slot(Self::key(x[i])), i as u32) {
                    next[i] = first;
                }
            }
        });
        PartnerCells { head, next }
    }

    /// The nearest of the points `x` (those hashed) to `q` within the tolerance (the lower
    /// index of equally near ones), and its distance. The cell of `q` is searched first: a
    /// point found there nearer than the cell's walls (with a nanometre to spare for
    /// rounding) is the answer, as every point of another cell lies farther; otherwise the
    /// up to eight cells the tolerance ball meets are searched. Not inlined: called once a
    /// node, it is optimised in the browser after its first calls, where the loop calling
    /// it runs unoptimised for all of its first run (see
    /// `frame::metrics::smallest_angle_deg`).
    #[inline(never)]
    pub fn partner(&self, x: &[DVec3], q: DVec3) -> Option<(u32, f64)> {
        let k = Self::key(q);
        let mut best: Option<(u32, f64)> = None;
        self.nearest_in(x, q, k, &mut best);
        if best.is_some_and(|(_, e)| Self::settled(q, e)) {
            return best;
        }
        let tol = DVec3::splat(PARTNER_TOLERANCE_M);
        let (lo, hi) = (Self::key(q - tol), Self::key(q + tol));
        for cx in lo[0]..=hi[0] {
            for cy in lo[1]..=hi[1] {
                for cz in lo[2]..=hi[2] {
                    self.nearest_in(x, q, [cx, cy, cz], &mut best);
                }
            }
        }
        best
    }

    /// Whether a point `e` from `q` in `q`'s own cell is the answer: nearer than the cell's
    /// walls (with a nanometre to spare for rounding), so every point of another cell lies
    /// farther.
    fn settled(q: DVec3, e: f64) -> bool {
        let k = Self::key(q);
        let lo = DVec3::new(k[0] as f64, k[1] as f64, k[2] as f64) * Self::SIZE;
        let margin = (q - lo).min(lo + DVec3::splat(Self::SIZE) - q).min_element();
        margin > e + 1e-9
    }

    /// [`Self::partner`] of every one of `queries` among the points `x`, as it gives each:
    /// the points and the queries sorted by their cells' keys and merged, so each query
    /// meets its cell's points in one sequential walk (a hashed lookup a query missed the
    /// cache at every step: about 200 ns a node for the full level's 382,076); a query its
    /// own cell cannot settle (near the cell's walls) asks [`Self::partner`], the hash built
    /// only then.
    pub fn partners(x: &[DVec3], queries: &[DVec3]) -> Vec<Option<(u32, f64)>> {
        let slot = |p: &DVec3| Self::slot(Self::key(*p));
        let points = sorted_by_slot(x.iter().map(slot));
        let asked = sorted_by_slot(queries.iter().map(slot));
        let cells = std::cell::OnceCell::new();
        let mut out = vec![None; queries.len()];
        let mut at = 0;
        for &(s, qi) in &asked {
            while at < points.len() && points[at].0 < s {
                at += 1;
            }
            let q = queries[qi as usize];
            let mut best: Option<(u32, f64)> = None;
            for &(_, i) in points[at..].iter().take_while(|p| p.0 == s) {
                Self::offer(x, q, i, &mut best);
            }
            out[qi as usize] = match best {
                Some((_, e)) if Self::settled(q, e) => best,
                _ => cells.get_or_init(|| Self::new(x)).partner(x, q),
            };
        }
        out
    }

    /// Lowers `best` to point `i` if it lies within the tolerance of `q` and nearer (the
    /// lower index of equally near ones).
    #[inline(always)]
    fn offer(x: &[DVec3], q: DVec3, i: u32, best: &mut Option<(u32, f64)>) {
        let e = x[i as usize].distance(q);
        let better = best.is_none_or(|(j, b)| e < b || (e == b && i < j));
        if e <= PARTNER_TOLERANCE_M && better {
            *best = Some((i, e));
        }
    }

    /// Lowers `best` to the nearest point of cell `c` within the tolerance of `q`.
    fn nearest_in(&self, x: &[DVec3], q: DVec3, c: [i64; 3], best: &mut Option<(u32, f64)>) {
        let mut at = self.head.get(&Self::slot(c)).copied().unwrap_or(u32::MAX);
        while at != u32::MAX {
            let i = at;
            at = self.next[i as usize];
            Self::offer(x, q, i, best);
        }
    }
}

/// Each slot with its position in `slots`, sorted by slot (least-significant-digit radix
/// sort, 11 bits a digit; a digit every slot shares costs no moves).
fn sorted_by_slot(slots: impl Iterator<Item = u64>) -> Vec<(u64, u32)> {
    const BITS: u32 = 11;
    const RADIX: usize = 1 << BITS;
    let mut v: Vec<(u64, u32)> = slots.enumerate().map(|(i, s)| (s, i as u32)).collect();
    let mut moved = vec![(0, 0); v.len()];
    for d in 0..64_u32.div_ceil(BITS) {
        let digit = |s: u64| (s >> (d * BITS)) as usize & (RADIX - 1);
        let mut at = vec![0u32; RADIX];
        v.iter().for_each(|&(s, _)| at[digit(s)] += 1);
        if at.iter().any(|&c| c as usize == v.len()) {
            continue;
        }
        let mut sum = 0;
        for slot in at.iter_mut() {
            (*slot, sum) = (sum, sum + *slot);
        }
        for &e in &v {
            let slot = &mut at[digit(e.0)];
            moved[*slot as usize] = e;
            *slot += 1;
        }
        std::mem::swap(&mut v, &mut moved);
    }
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_point_within_the_tolerance_or_none() {
        let x: Vec<DVec3> = (0..50)
            .map(|i| DVec3::new(i as f64 * 0.37, (i % 7) as f64 * 1e-4, -3.0 + i as f64 * 1e-3))
            .collect();
        let cells = PartnerCells::new(&x);
        for (i, p) in x.iter().enumerate() {
            let q = *p + DVec3::new(0.3, -0.2, 0.1) * PARTNER_TOLERANCE_M;
            let (j, d) = cells.partner(&x, q).unwrap();
            assert_eq!(j as usize, i);
            assert!((d - p.distance(q)).abs() < 1e-15);
            assert!(cells.partner(&x, *p + DVec3::X * 2.0 * PARTNER_TOLERANCE_M).is_none());
        }
        // Every query at once, as one by one: near the points, near the cells' walls, far.
        let queries: Vec<DVec3> = x
            .iter()
            .enumerate()
            .map(|(i, p)| match i % 3 {
                0 => *p + DVec3::new(0.3, -0.2, 0.1) * PARTNER_TOLERANCE_M,
                1 => (*p / PartnerCells::SIZE).round() * PartnerCells::SIZE,
                _ => *p + DVec3::X * 2.0 * PARTNER_TOLERANCE_M,
            })
            .collect();
        let one_by_one: Vec<_> = queries.iter().map(|q| cells.partner(&x, *q)).collect();
        assert_eq!(PartnerCells::partners(&x, &queries), one_by_one);
        // Two points equally near: the lower index.
        let twin = [DVec3::new(1.0, 0.0, 0.0), DVec3::new(1.0 + 4e-4, 0.0, 0.0)];
        let cells = PartnerCells::new(&twin);
        assert_eq!(cells.partner(&twin, DVec3::new(1.0 + 2e-4, 0.0, 0.0)).unwrap().0, 0);
    }
}
