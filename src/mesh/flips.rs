//! Edge flips towards valence 6 (the paper's grid criterion: few odd-valence nodes), on
//! a zone of triangles in a planar chart: a weld's transition zone (step 9) and the coarse
//! plan (step 1).

use std::collections::{BTreeMap, BTreeSet};

use glam::DVec2;

/// An odd-valence node's extra cost in [`improve_valence`], on top of its squared
/// deviation from the target: the paper's criterion is the odd valence itself (roof lights
/// patterned evenly), so two 5s and two 7s round an edge (cost 4 + 4 x 2 = 12) flip to
/// 6, 4, 6, 8 (cost 8), which squared deviations alone (4 against 8) refuse. At 2 the
/// airport's full level has 2,196 odd interior nodes against 2,442 with none (the coarse
/// plan's irregular vertices 192 -> 108, the interface's and the bridge welds' 954 -> 780);
/// more weight bought no more.
pub(crate) const ODD_VALENCE_COST: i64 = 2;

/// Edge flips inside a zone of triangles (a weld's transition, a coarse plan) that bring
/// the valences of the nodes around the flipped edge closer to their targets (`target`:
/// 6 inside the surface; `None` for a node not counted, e.g. on its boundary): the sum of
/// (valence - target)^2 over the four corners, plus [`ODD_VALENCE_COST`] for each corner
/// whose valence differs from its target by an odd number, must fall, the new edge must not
/// exist yet (in the zone or in `outside`, the faces around it), both new triangles keep the
/// orientation in the chart `at` (counter-clockwise) and their smallest angle at least
/// 0.6 of the old pair's. Edges on the zone's boundary (its rim and openings) are never
/// flipped. Deterministic: edges in index order, at most ten passes.
pub(crate) fn improve_valence(
    tris: &mut [[u32; 3]],
    outside: &[[u32; 3]],
    at: impl Fn(u32) -> DVec2,
    target: impl Fn(u32) -> Option<i64>,
) {
    let mut nb: BTreeMap<u32, BTreeSet<u32>> = BTreeMap::new();
    for t in tris.iter().chain(outside) {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            nb.entry(a).or_default().insert(b);
            nb.entry(b).or_default().insert(a);
        }
    }
    let cost = |v: u32, d: i64, nb: &BTreeMap<u32, BTreeSet<u32>>| {
        target(v).map_or(0, |t| {
            let e = nb[&v].len() as i64 + d - t;
            e.pow(2) + ODD_VALENCE_COST * (e & 1)
        })
    };
    let min_angle = |t: [u32; 3]| {
        let p = t.map(&at);
        (0..3)
            .map(|k| {
                let (u, w) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
                crate::geom::det::angle_between(u.extend(0.0), w.extend(0.0))
            })
            .fold(f64::INFINITY, f64::min)
    };
    for _ in 0..10 {
        let mut faces_of: BTreeMap<[u32; 2], Vec<usize>> = BTreeMap::new();
        for (i, t) in tris.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                faces_of.entry([a.min(b), a.max(b)]).or_default().push(i);
            }
        }
        let (mut touched, mut flipped) = (vec![false; tris.len()], false);
        for (&[a, b], fs) in &faces_of {
            let [i, j] = fs[..] else { continue };
            if touched[i] || touched[j] {
                continue;
            }
            let Some((t1, t2, c, d)) = flip(tris[i], tris[j], a, b, &at, &min_angle) else {
                continue;
            };
            let before = cost(a, 0, &nb) + cost(b, 0, &nb) + cost(c, 0, &nb) + cost(d, 0, &nb);
            let after = cost(a, -1, &nb) + cost(b, -1, &nb) + cost(c, 1, &nb) + cost(d, 1, &nb);
            if after >= before || nb[&c].contains(&d) {
                continue;
            }
            (tris[i], tris[j]) = (t1, t2);
            (touched[i], touched[j], flipped) = (true, true, true);
            nb.get_mut(&a).map(|s| s.remove(&b));
            nb.get_mut(&b).map(|s| s.remove(&a));
            nb.entry(c).or_default().insert(d);
            nb.entry(d).or_default().insert(c);
        }
        if !flipped {
            break;
        }
    }
}

/// The flip of edge a-b between triangles `ti` and `tj` (counter-clockwise in the chart
/// `at`): the two new triangles and the new edge's ends c, d, if both new triangles stay
/// counter-clockwise and keep at least 0.6 of the old pair's smallest angle.
#[allow(clippy::type_complexity)]
fn flip(
    ti: [u32; 3],
    tj: [u32; 3],
    a: u32,
    b: u32,
    at: &impl Fn(u32) -> DVec2,
    min_angle: &impl Fn([u32; 3]) -> f64,
) -> Option<([u32; 3], [u32; 3], u32, u32)> {
    let area = |t: [u32; 3]| crate::shape::signed_area(&t.map(at));
    let c = ti.iter().copied().find(|v| *v != a && *v != b)?;
    let d = tj.iter().copied().find(|v| *v != a && *v != b)?;
    if c == d {
        return None;
    }
    // (c, a, d) and (d, b, c) when (a, b, c) runs counter-clockwise, else mirrored.
    let (t1, t2) =
        if area([a, b, c]) > 0.0 { ([c, a, d], [d, b, c]) } else { ([c, b, d], [d, a, c]) };
    let old = min_angle(ti).min(min_angle(tj));
    let ok = |t: [u32; 3]| area(t) > 0.0 && min_angle(t) >= 0.6 * old;
    (ok(t1) && ok(t2)).then_some((t1, t2, c, d))
}
