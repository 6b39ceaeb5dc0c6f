//! Welding coincident vertices of a triangle soup (meshes from other tools often repeat a
//! vertex per face, and stitched parts meet at duplicated seam vertices).

use rustc_hash::FxHashMap;

use glam::DVec3;

/// The result of [`weld`]: the merged soup and what changed.
#[derive(Clone, Debug, PartialEq)]
pub struct Welded {
    /// Representative positions (the first of each cluster, in input order).
    pub positions: Vec<DVec3>,
    /// Triangles on the representatives; triangles that collapsed are dropped.
    pub triangles: Vec<[u32; 3]>,
    /// For each input vertex, its representative.
    pub map: Vec<u32>,
    /// How many input vertices were merged into an earlier one.
    pub merged: usize,
    /// Indices of input triangles dropped because two corners merged.
    pub dropped_faces: Vec<usize>,
}

/// Merges vertices closer than `tol` (m) to an earlier vertex, using a uniform grid of cell
/// size `tol` (each query looks at the 27 cells around the point). Deterministic: the first
/// vertex of a cluster is its representative.
///
/// ```
/// use glam::DVec3;
/// let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1e-7, 0.0), DVec3::ONE];
/// let w = spaceframe::mesh::weld::weld(&p, &[[0, 1, 2], [3, 4, 2]], 1e-6);
/// assert_eq!(w.positions.len(), 4);
/// assert_eq!(w.triangles, vec![[0, 1, 2], [1, 3, 2]]);
/// ```
pub fn weld(positions: &[DVec3], triangles: &[[u32; 3]], tol: f64) -> Welded {
    let tol = if tol.is_finite() && tol > 0.0 { tol } else { 0.0 };
    let cell = |p: DVec3| {
        if tol > 0.0 {
            let [x, y, z] = (p / tol).to_array().map(crate::geom::floor_i64);
            (x, y, z)
        } else {
            (p.x.to_bits() as i64, p.y.to_bits() as i64, p.z.to_bits() as i64)
        }
    };
    // Per occupied cell its first and last representative; `next` threads each cell's
    // representatives in the order they came (no list allocated per cell).
    let mut grid: FxHashMap<(i64, i64, i64), (u32, u32)> = FxHashMap::default();
    grid.reserve(positions.len());
    let mut next: Vec<u32> = Vec::with_capacity(positions.len());
    let mut reps: Vec<DVec3> = Vec::new();
    let mut map = Vec::with_capacity(positions.len());
    let mut merged = 0;
    let range = if tol > 0.0 { -1..=1 } else { 0..=0 };
    // In chunks (see `crate::tier`): one pass over every node of the full model.
    crate::tier::in_chunks(positions.len(), |chunk| {
        for &p in &positions[chunk] {
            let c = cell(p);
            let mut found = None;
            'search: for dx in range.clone() {
                for dy in range.clone() {
                    for dz in range.clone() {
                        let Some(&(first, _)) = grid.get(&(c.0 + dx, c.1 + dy, c.2 + dz)) else {
                            continue;
                        };
                        let mut r = first;
                        while r != u32::MAX {
                            let d = reps[r as usize] - p;
                            if d.length() <= tol && (tol > 0.0 || d == DVec3::ZERO) {
                                found = Some(r);
                                break 'search;
                            }
                            r = next[r as usize];
                        }
                    }
                }
            }
            let r = found.unwrap_or_else(|| {
                let r = reps.len() as u32;
                reps.push(p);
                next.push(u32::MAX);
                grid.entry(c)
                    .and_modify(|ends| {
                        next[ends.1 as usize] = r;
                        ends.1 = r;
                    })
                    .or_insert((r, r));
                r
            });
            if found.is_some() {
                merged += 1;
            }
            map.push(r);
        }
    });
    let mut tris = Vec::with_capacity(triangles.len());
    let mut dropped_faces = Vec::new();
    for (f, t) in triangles.iter().enumerate() {
        let m = t.map(|i| map.get(i as usize).copied().unwrap_or(u32::MAX));
        if m[0] == m[1] || m[1] == m[2] || m[0] == m[2] {
            dropped_faces.push(f);
        } else {
            tris.push(m);
        }
    }
    Welded { positions: reps, triangles: tris, map, merged, dropped_faces }
}
