//! The quality numbers engineers check on a frame (paper, "Structural Considerations"):
//! valence and odd-valence nodes, angles near 60 degrees, strut-length bins, triangle shape.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::mesh::{Mesh, StableId};

/// Summary statistics of a set of numbers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Arithmetic mean.
    pub mean: f64,
}

/// Every metric of a triangle mesh, serialisable to JSON for the CLI and the studio.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Number of nodes.
    pub vertices: usize,
    /// Number of bars (edges).
    pub bars: usize,
    /// Number of triangles.
    pub faces: usize,
    /// Number of boundary nodes.
    pub boundary_vertices: usize,
    /// Valence -> number of interior nodes with that valence.
    pub valence_histogram: BTreeMap<usize, usize>,
    /// Valence -> number of boundary nodes with that valence.
    pub boundary_valence_histogram: BTreeMap<usize, usize>,
    /// Interior nodes with an odd valence.
    pub odd_valence_count: usize,
    /// Their stable ids (at most the first 1000).
    pub odd_valence_ids: Vec<StableId>,
    /// Triangle corner angles, degrees.
    pub angle_deg: Stats,
    /// Mean of |angle - 60| over all corners, degrees.
    pub angle_mean_abs_dev_from_60: f64,
    /// Bar lengths, m.
    pub edge_length: Stats,
    /// Coefficient of variation of bar lengths (standard deviation / mean).
    pub edge_length_cv: f64,
    /// The binning tolerance used, m.
    pub length_bin_tolerance: f64,
    /// Number of distinct strut lengths after binning at the tolerance.
    pub length_bins: usize,
    /// Triangle radius ratio 2 r_in / R_circ (1 for equilateral): minimum.
    pub radius_ratio_min: f64,
    /// Triangle radius ratio: mean.
    pub radius_ratio_mean: f64,
}

/// The default strut-length binning tolerance: 5 mm.
pub const DEFAULT_BIN_TOLERANCE: f64 = 0.005;

/// Counts the bins of sorted `lengths` when each bin spans at most `tol` from its shortest
/// member (greedy from the shortest, which gives the fewest bins of width `tol`).
///
/// ```
/// assert_eq!(spaceframe::metrics::count_bins(&mut vec![1.0, 1.004, 1.006, 2.0], 0.005), 3);
/// ```
pub fn count_bins(lengths: &mut [f64], tol: f64) -> usize {
    bin_sizes(lengths, tol).len()
}

/// The sizes of the bins [`count_bins`] forms (sorts `lengths`), shortest bin first.
///
/// ```
/// assert_eq!(spaceframe::metrics::bin_sizes(&mut vec![2.0, 1.0, 1.004, 1.006], 0.005), vec![2, 1,
/// 1]);
/// ```
pub fn bin_sizes(lengths: &mut [f64], tol: f64) -> Vec<usize> {
    sort_floats(lengths);
    sorted_bin_sizes(lengths, tol)
}

/// Sorts `v` ascending in [`f64::total_cmp`]'s order, as `sort_unstable_by(f64::total_cmp)`
/// does (floats equal in that order have equal bits, so the result is the same), by a
/// least-significant-digit radix sort of keys that order like the floats, on their top
/// [`RADIX_DIGITS`] digits of 11 bits only (sign, exponent and the first 21 bits of the
/// mantissa), counted in one pass over the keys; a digit every key shares (most of the
/// exponent, for lengths) costs no moves. Keys then lie in order of those bits, and each run
/// of keys sharing them (lengths a few parts in ten million apart) is sorted in place: a
/// pass over the keys for what three more digits would have moved three times.
pub fn sort_floats(v: &mut [f64]) {
    const TOP: u64 = 1 << 63;
    if v.len() < 512 || v.len() > u32::MAX as usize {
        v.sort_unstable_by(f64::total_cmp);
        return;
    }
    // Negative floats (sign bit set) flip entirely, the others get the sign bit set.
    let mut keys: Vec<u64> =
        v.iter().map(|x| x.to_bits()).map(|b| if b & TOP != 0 { !b } else { b | TOP }).collect();
    radix_top(&mut keys);
    let high = |k: u64| k >> RADIX_LOW_BITS;
    let mut run = 0;
    for i in 1..=keys.len() {
        if i == keys.len() || high(keys[i]) != high(keys[run]) {
            if i - run > 1 {
                keys[run..i].sort_unstable();
            }
            run = i;
        }
    }
    for (x, k) in v.iter_mut().zip(&keys) {
        *x = f64::from_bits(if k & TOP != 0 { k & !TOP } else { !k });
    }
}

/// The digits [`sort_floats`] sorts by: the top three of 11 bits ...
const RADIX_DIGITS: u32 = 3;
/// ... above these low bits.
const RADIX_LOW_BITS: u32 = 64 - 11 * RADIX_DIGITS;

/// Sorts `keys` stably by their bits above [`RADIX_LOW_BITS`], least significant digit
/// first (a digit every key shares is skipped).
fn radix_top(keys: &mut Vec<u64>) {
    const BITS: u32 = 11;
    const RADIX: usize = 1 << BITS;
    let digit = |k: u64, d: u32| (k >> (RADIX_LOW_BITS + d * BITS)) as usize & (RADIX - 1);
    let mut counts = vec![[0u32; RADIX]; RADIX_DIGITS as usize];
    for &k in keys.iter() {
        for (d, c) in counts.iter_mut().enumerate() {
            c[digit(k, d as u32)] += 1;
        }
    }
    let mut moved = vec![0u64; keys.len()];
    for (d, at) in counts.iter_mut().enumerate() {
        if at.contains(&(keys.len() as u32)) {
            continue;
        }
        let mut sum = 0;
        for slot in at.iter_mut() {
            (*slot, sum) = (sum, sum + *slot);
        }
        for &k in keys.iter() {
            let slot = &mut at[digit(k, d as u32)];
            moved[*slot as usize] = k;
            *slot += 1;
        }
        std::mem::swap(keys, &mut moved);
    }
}

/// [`bin_sizes`] of lengths already sorted ascending.
pub fn sorted_bin_sizes(lengths: &[f64], tol: f64) -> Vec<usize> {
    ascending_bin_sizes(lengths.iter().copied(), tol)
}

/// [`sorted_bin_sizes`] of lengths given in ascending order one by one.
pub fn ascending_bin_sizes(lengths: impl IntoIterator<Item = f64>, tol: f64) -> Vec<usize> {
    let mut sizes = Vec::new();
    let mut start = f64::NEG_INFINITY;
    for l in lengths {
        if l > start + tol {
            sizes.push(0);
            start = l;
        }
        *sizes.last_mut().expect("a bin was opened") += 1;
    }
    sizes
}

/// The bin of every length under the rule of [`bin_sizes`] (bins numbered from the
/// shortest), in the input order.
pub fn bin_index(lengths: &[f64], tol: f64) -> Vec<u32> {
    let mut order: Vec<usize> = (0..lengths.len()).collect();
    order.sort_unstable_by(|a, b| lengths[*a].total_cmp(&lengths[*b]).then(a.cmp(b)));
    let mut out = vec![0u32; lengths.len()];
    let (mut start, mut bin) = (f64::NEG_INFINITY, None::<u32>);
    for i in order {
        if lengths[i] > start + tol {
            bin = Some(bin.map_or(0, |b| b + 1));
            start = lengths[i];
        }
        out[i] = bin.expect("a bin was opened");
    }
    out
}

/// Summary statistics of a non-empty slice (zeros when empty).
pub fn stats(values: &[f64]) -> Stats {
    if values.is_empty() {
        return Stats { min: 0.0, max: 0.0, mean: 0.0 };
    }
    let (min, max, sum) =
        values.iter().fold((f64::INFINITY, f64::NEG_INFINITY, 0.0), |(a, b, s), v| {
            (a.min(*v), b.max(*v), s + v)
        });
    Stats { min, max, mean: sum / values.len() as f64 }
}

/// The valence figures of [`Metrics`]: each vertex's valence counted at the ends of the
/// edges in one pass (the same as walking its rotation), histograms counted in arrays.
struct Valences {
    boundary: usize,
    interior_histogram: BTreeMap<usize, usize>,
    boundary_histogram: BTreeMap<usize, usize>,
    odd: usize,
    /// The first 1000 odd interior vertices' ids, in vertex order.
    odd_ids: Vec<StableId>,
}

impl Valences {
    fn of(mesh: &Mesh) -> Self {
        let mut valence = vec![0u32; mesh.vertex_count()];
        for e in mesh.edges() {
            for v in mesh.edge_vertices(e) {
                valence[v.index()] += 1;
            }
        }
        let top = valence.iter().copied().max().unwrap_or(0) as usize;
        let (mut interior, mut boundary) = (vec![0usize; top + 1], vec![0usize; top + 1]);
        let mut odd_ids = Vec::new();
        for (v, &k) in mesh.vertices().zip(&valence) {
            if mesh.is_boundary_vertex(v) {
                boundary[k as usize] += 1;
            } else {
                interior[k as usize] += 1;
                if k % 2 == 1 && odd_ids.len() < 1000 {
                    odd_ids.push(mesh.vertex_uid(v));
                }
            }
        }
        let map = |h: &[usize]| -> BTreeMap<usize, usize> {
            h.iter().enumerate().filter(|(_, n)| **n > 0).map(|(k, n)| (k, *n)).collect()
        };
        Self {
            boundary: boundary.iter().sum(),
            odd: interior.iter().skip(1).step_by(2).sum(),
            interior_histogram: map(&interior),
            boundary_histogram: map(&boundary),
            odd_ids,
        }
    }
}

/// Computes the metrics of a mesh with its positions; `bin_tol` is the strut-length
/// binning tolerance in metres.
pub fn metrics(mesh: &Mesh, positions: &[DVec3], bin_tol: f64) -> Metrics {
    let valences = Valences::of(mesh);
    let mut lengths: Vec<f64> = mesh
        .edges()
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            positions[a.index()].distance(positions[b.index()])
        })
        .collect();
    let n = lengths.len().max(1) as f64;
    let mean = lengths.iter().sum::<f64>() / n;
    let var = lengths.iter().map(|l| (l - mean) * (l - mean)).sum::<f64>() / n;
    let edge_length = Stats {
        min: lengths.iter().copied().fold(f64::INFINITY, f64::min),
        max: lengths.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        mean,
    };
    let edge_length_cv = if mean > 0.0 { var.sqrt() / mean } else { 0.0 };
    let length_bins = count_bins(&mut lengths, bin_tol);

    let (mut amin, mut amax, mut asum, mut adev) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
    let (mut rmin, mut rsum) = (f64::INFINITY, 0.0);
    for f in mesh.faces() {
        let (angles, rr) = corner_angles(mesh.face_vertices(f).map(|v| positions[v.index()]));
        for ang in angles {
            amin = amin.min(ang);
            amax = amax.max(ang);
            asum += ang;
            adev += (ang - 60.0).abs();
        }
        rmin = rmin.min(rr);
        rsum += rr;
    }
    let nf = mesh.face_count().max(1) as f64;
    Metrics {
        vertices: mesh.vertex_count(),
        bars: mesh.edge_count(),
        faces: mesh.face_count(),
        boundary_vertices: valences.boundary,
        valence_histogram: valences.interior_histogram,
        boundary_valence_histogram: valences.boundary_histogram,
        odd_valence_count: valences.odd,
        odd_valence_ids: valences.odd_ids,
        angle_deg: Stats { min: amin, max: amax, mean: asum / (3.0 * nf) },
        angle_mean_abs_dev_from_60: adev / (3.0 * nf),
        edge_length,
        edge_length_cv,
        length_bin_tolerance: bin_tol,
        length_bins,
        radius_ratio_min: rmin,
        radius_ratio_mean: rsum / nf,
    }
}

/// A triangle's corner angles (degrees, at a, b and c) and its [`radius_ratio`], from its
/// three edge lengths (three square roots and two arc cosines: the third angle is 180 less
/// the other two, which the angles' statistics cannot tell from measuring it).
#[inline(always)]
fn corner_angles([a, b, c]: [DVec3; 3]) -> ([f64; 3], f64) {
    let (ab, bc, ca) = (b - a, c - b, a - c);
    let (la, lb, lc) = (bc.length(), ca.length(), ab.length());
    let cos = |u: DVec3, v: DVec3, lu: f64, lv: f64| (-u.dot(v) / (lu * lv)).clamp(-1.0, 1.0);
    let at_a = crate::geom::det::acos(cos(ab, ca, lc, lb)).to_degrees();
    let at_b = crate::geom::det::acos(cos(bc, ab, la, lc)).to_degrees();
    let twice_area2 = ab.cross(ca).length_squared();
    let denom = (la + lb + lc) * la * lb * lc;
    let rr = if denom > 0.0 { 4.0 * twice_area2 / denom } else { 0.0 };
    ([at_a, at_b, 180.0 - at_a - at_b], rr)
}

/// 2 r_in / R_circ of a triangle: 1 when equilateral, 0 when degenerate.
///
/// r_in = 2A / (a + b + c) and R = a b c / (4A), so the ratio is 16 A^2 / ((a + b + c) a b c).
pub fn radius_ratio(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let (la, lb, lc) = (b.distance(c), c.distance(a), a.distance(b));
    let area = 0.5 * (b - a).cross(c - a).length();
    let denom = (la + lb + lc) * la * lb * lc;
    if denom > 0.0 {
        16.0 * area * area / denom
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::hex_patch;

    #[test]
    fn the_radix_sort_orders_floats_as_total_cmp_does() {
        let mut s = 0x9e37_79b9_7f4a_7c15u64;
        let mut v: Vec<f64> = (0..5000)
            .map(|i| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                match i % 50 {
                    0 => -0.0,
                    1 => 0.0,
                    2 => f64::NAN,
                    3 => f64::NEG_INFINITY,
                    4 => f64::INFINITY,
                    5 => -f64::NAN,
                    _ => f64::from_bits(s) % 1e6,
                }
            })
            .chain((0..3000).map(|i| 2.0 + (i % 97) as f64 * 1e-3))
            // Runs sharing the radix digits, in no order within them.
            .chain((0..3000).map(|i| 1.0 + ((i * 7919) % 3000) as f64 * 1e-13))
            .collect();
        let mut want = v.clone();
        want.sort_unstable_by(f64::total_cmp);
        sort_floats(&mut v);
        let bits = |x: &[f64]| x.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&v), bits(&want));
    }

    #[test]
    fn a_regular_equilateral_patch_is_exact() {
        let s = hex_patch(6, 2.5).unwrap();
        let m = metrics(&s.mesh, &s.positions, DEFAULT_BIN_TOLERANCE);
        assert!((m.angle_deg.min - 60.0).abs() < 1e-9 && (m.angle_deg.max - 60.0).abs() < 1e-9);
        assert!(m.angle_mean_abs_dev_from_60 < 1e-9);
        assert!(m.edge_length_cv < 1e-12);
        assert_eq!(m.length_bins, 1);
        assert!((m.radius_ratio_min - 1.0).abs() < 1e-12);
        assert_eq!(m.odd_valence_count, 0);
        assert_eq!(m.valence_histogram, BTreeMap::from([(6, 91)]));
        // Boundary: 6 corners of valence 3, the rest of valence 4.
        assert_eq!(m.boundary_valence_histogram, BTreeMap::from([(3, 6), (4, 30)]));
        let json = serde_json::to_value(&m).unwrap();
        assert_eq!(json["bars"], 3 * 6 * 19);
    }

    #[test]
    fn radius_ratio_of_a_right_isosceles_triangle() {
        let r = radius_ratio(DVec3::ZERO, DVec3::X, DVec3::Y);
        // r_in = (2 - sqrt 2) / 2, R = sqrt 2 / 2: 2 r / R = 2 (sqrt 2 - 1).
        assert!((r - 2.0 * (2f64.sqrt() - 1.0)).abs() < 1e-12);
    }
}
