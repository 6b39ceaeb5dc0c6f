//! How smooth the envelope is, as an engineer looks at it (paper: lines that "flow
//! effortlessly throughout the roof without visible kinks ... Visible seams were
//! unacceptable"): the dihedral angle across every edge of the cladding, its distribution
//! per part, and for every seam between parts the kink across it against the rows on
//! either side ("kink excess": a seam whose kink equals its neighbours' faceting does not
//! show; one that kinks more does).

use serde::{Deserialize, Serialize};

use crate::geom::det;
use crate::mesh::{EdgeId, FaceId, VertexId};
use crate::topology::Surface;

/// The part of the envelope an element belongs to: a face of M lies in one of the parts
/// but `Seam`; a vertex, node or bar shared by two parts is on a seam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Part {
    /// The form-found roof (the plan's faces).
    Roof,
    /// A funnel column.
    Funnel,
    /// The standardised sides.
    Side,
    /// A free-standing canopy.
    Canopy,
    /// Between two parts.
    Seam,
    /// A fixed link bridge (with its fillet into the sides).
    Bridge,
}

impl Part {
    /// Every part, in file order (the index is the value files store; bridges came last).
    pub const ALL: [Part; 6] =
        [Part::Roof, Part::Funnel, Part::Side, Part::Canopy, Part::Seam, Part::Bridge];

    /// The name files use (`roof`, `funnel`, `side`, `canopy`, `seam`, `bridge`).
    pub fn name(self) -> &'static str {
        match self {
            Part::Roof => "roof",
            Part::Funnel => "funnel",
            Part::Side => "side",
            Part::Canopy => "canopy",
            Part::Seam => "seam",
            Part::Bridge => "bridge",
        }
    }

    /// The part shared by `a` and `b`: either, when they agree, else a seam.
    pub fn join(a: Part, b: Part) -> Part {
        if a == b {
            a
        } else {
            Part::Seam
        }
    }
}

/// The part of each vertex of `s` from the parts of its faces (`face_part`, by `FaceId`).
pub fn vertex_parts(s: &Surface, face_part: &[Part]) -> Vec<Part> {
    let mut out: Vec<Option<Part>> = vec![None; s.positions.len()];
    for f in s.mesh.faces() {
        for v in s.mesh.face_vertices(f) {
            let p = face_part[f.index()];
            let slot = &mut out[v.index()];
            *slot = Some(slot.map_or(p, |q| Part::join(q, p)));
        }
    }
    out.into_iter().map(|p| p.unwrap_or(Part::Seam)).collect()
}

/// The dihedral angle across every edge, degrees (0 = the two faces are coplanar),
/// indexed by `EdgeId`; NaN on boundary edges.
///
/// ```
/// use spaceframe::topology::Surface;
/// use glam::DVec3;
/// // Two triangles folded by 90 degrees along the x axis.
/// let x = vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z];
/// let s = Surface::new(x, &[[0, 1, 2], [1, 0, 3]]).unwrap();
/// let d = spaceframe::envelope::dihedral_deg(&s);
/// let folded: Vec<f64> = d.into_iter().filter(|a| !a.is_nan()).collect();
/// assert_eq!(folded.len(), 1);
/// assert!((folded[0] - 90.0).abs() < 1e-9);
/// ```
pub fn dihedral_deg(s: &Surface) -> Vec<f64> {
    let n = crate::geom::face_normals(&s.mesh, &s.positions);
    let mut out = vec![f64::NAN; s.mesh.edge_count()];
    // In chunks (see `crate::tier`): one pass over every edge of the full model.
    crate::tier::in_chunks(out.len(), |r| {
        for e in r.map(crate::mesh::EdgeId::new) {
            let h = e.halfedge();
            if let (Some(f), Some(g)) = (s.mesh.face(h), s.mesh.face(h.twin())) {
                out[e.index()] = det::angle_between(n[f.index()], n[g.index()]).to_degrees();
            }
        }
    });
    out
}

/// Distribution of dihedral angles over a set of edges, degrees.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DihedralStats {
    /// Interior edges measured.
    pub edges: usize,
    /// Largest.
    pub max_deg: f64,
    /// 99th percentile.
    pub p99_deg: f64,
    /// 95th percentile.
    pub p95_deg: f64,
    /// Mean.
    pub mean_deg: f64,
    /// Midpoint of the edge with the largest angle, m.
    pub worst_at: [f64; 3],
}

/// The nearest-rank percentile `q` in [0, 1] of `sorted` (ascending, not empty).
fn percentile(sorted: &[f64], q: f64) -> f64 {
    let k = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

/// Statistics of `dihedral` (per edge, as from [`dihedral_deg`]) over `edges`; boundary
/// edges (NaN) are skipped.
pub fn dihedral_stats(
    s: &Surface,
    dihedral: &[f64],
    edges: impl Iterator<Item = EdgeId>,
) -> DihedralStats {
    let vals: Vec<(f64, EdgeId)> =
        edges.map(|e| (dihedral[e.index()], e)).filter(|(a, _)| !a.is_nan()).collect();
    if vals.is_empty() {
        return DihedralStats::default();
    }
    // The values in ascending order, as a stable sort of the pairs by value would leave
    // them; the worst edge is the one that sort puts last: the last of the largest.
    let mut sorted: Vec<f64> = vals.iter().map(|v| v.0).collect();
    crate::metrics::sort_floats(&mut sorted);
    let max = sorted[sorted.len() - 1];
    let worst = vals.iter().rev().find(|v| v.0.total_cmp(&max).is_eq()).map_or(vals[0].1, |v| v.1);
    let [a, b] = s.mesh.edge_vertices(worst).map(|v| s.positions[v.index()]);
    DihedralStats {
        edges: sorted.len(),
        max_deg: max,
        p99_deg: percentile(&sorted, 0.99),
        p95_deg: percentile(&sorted, 0.95),
        mean_deg: sorted.iter().sum::<f64>() / sorted.len() as f64,
        worst_at: (0.5 * (a + b)).to_array(),
    }
}

/// A seam between two parts of the envelope, measured.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SeamReport {
    /// Which parts it joins (e.g. "sides/roof").
    pub name: String,
    /// Seam edges measured (both sides closed).
    pub edges: usize,
    /// Seam edges with a face missing on one side (an open seam).
    pub open_edges: usize,
    /// The dihedral across the seam itself.
    pub seam: DihedralStats,
    /// The dihedral across the rows on either side (edges joining two nodes next to the
    /// seam, one row in on each part).
    pub rows: DihedralStats,
    /// Mean over seam edges of the local kink excess: the edge's dihedral minus the mean
    /// dihedral of the row edges at its two opposite corners, degrees.
    pub excess_mean_deg: f64,
    /// The largest local kink excess, degrees.
    pub excess_max_deg: f64,
    /// Midpoint of the seam edge with the largest excess, m.
    pub excess_worst_at: [f64; 3],
}

/// The edge from `a` to `b`, if there is one.
fn edge_between(s: &Surface, a: VertexId, b: VertexId) -> Option<EdgeId> {
    s.mesh.outgoing(a).find(|h| s.mesh.head(*h) == b).map(|h| h.edge())
}

/// Measures the seam made of the edges between consecutive vertices of `seam` (pairs).
pub fn seam_report(
    name: &str,
    s: &Surface,
    dihedral: &[f64],
    seam: &[[VertexId; 2]],
) -> SeamReport {
    let n = s.positions.len();
    let mut on = vec![false; n];
    for v in seam.iter().flatten() {
        on[v.index()] = true;
    }
    // Nodes one row in: neighbours of seam nodes that are not on the seam.
    let mut next = vec![false; n];
    for v in seam.iter().flatten() {
        for w in s.mesh.neighbors(*v) {
            next[w.index()] = !on[w.index()];
        }
    }
    let is_row = |e: EdgeId| {
        let [a, b] = s.mesh.edge_vertices(e);
        next[a.index()] && next[b.index()]
    };
    let mut seam_edges = Vec::new();
    let mut open = 0;
    let mut excess = Vec::new();
    let (mut worst, mut excess_max) = ([0.0; 3], 0.0);
    for &[a, b] in seam {
        let Some(e) = edge_between(s, a, b) else {
            open += 1;
            continue;
        };
        let d = dihedral[e.index()];
        if d.is_nan() {
            open += 1;
            continue;
        }
        seam_edges.push(e);
        let rows: Vec<f64> = apexes(s, e)
            .into_iter()
            .filter(|c| next[c.index()])
            .flat_map(|c| s.mesh.outgoing(c).map(|h| h.edge()).collect::<Vec<_>>())
            .filter(|r| is_row(*r) && !dihedral[r.index()].is_nan())
            .map(|r| dihedral[r.index()])
            .collect();
        if !rows.is_empty() {
            let x = d - rows.iter().sum::<f64>() / rows.len() as f64;
            if x > excess_max {
                excess_max = x;
                worst = (0.5 * (s.positions[a.index()] + s.positions[b.index()])).to_array();
            }
            excess.push(x);
        }
    }
    let rows: Vec<EdgeId> = s.mesh.edges().filter(|e| is_row(*e)).collect();
    SeamReport {
        name: name.into(),
        edges: seam_edges.len(),
        open_edges: open,
        seam: dihedral_stats(s, dihedral, seam_edges.into_iter()),
        rows: dihedral_stats(s, dihedral, rows.into_iter()),
        excess_mean_deg: excess.iter().sum::<f64>() / excess.len().max(1) as f64,
        excess_max_deg: excess_max,
        excess_worst_at: worst,
    }
}

/// The corners opposite edge `e` in its faces.
fn apexes(s: &Surface, e: EdgeId) -> Vec<VertexId> {
    let h = e.halfedge();
    [h, h.twin()]
        .into_iter()
        .filter(|h| s.mesh.face(*h).is_some())
        .map(|h| s.mesh.head(s.mesh.next(h)))
        .collect()
}

/// Consecutive pairs of a closed loop of vertices.
pub fn loop_pairs(l: &[VertexId]) -> Vec<[VertexId; 2]> {
    (0..l.len()).map(|i| [l[i], l[(i + 1) % l.len()]]).collect()
}

/// Edges whose faces both lie in `faces` (a part of the envelope given by face ranges).
pub fn part_edges<'a>(
    s: &'a Surface,
    in_part: &'a dyn Fn(FaceId) -> bool,
) -> impl Iterator<Item = EdgeId> + 'a {
    s.mesh.edges().filter(move |e| {
        let h = e.halfedge();
        [h, h.twin()].iter().all(|h| s.mesh.face(*h).is_some_and(in_part))
    })
}

/// Dihedral statistics of one named part.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PartReport {
    /// The part ("roof", "funnels", "sides", "canopies").
    pub name: String,
    /// Its faces.
    pub faces: usize,
    /// Its area, m^2 (the weight of its angle deviation in the envelope's).
    pub area_m2: f64,
    /// Dihedral across the edges inside it.
    pub dihedral: DihedralStats,
    /// Area-weighted mean deviation of its triangles' corner angles from 60 degrees (the
    /// paper's grid criterion), degrees.
    pub angle_dev_deg: f64,
}

/// The area of `faces`, m^2.
pub fn area(s: &Surface, faces: impl Iterator<Item = FaceId>) -> f64 {
    faces
        .map(|f| {
            let p = s.mesh.face_vertices(f).map(|v| s.positions[v.index()]);
            0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()
        })
        .sum()
}

/// The area-weighted mean deviation of the corner angles of `faces` from 60 degrees
/// (each face weighs its area; its deviation is the mean over its three corners), degrees.
pub fn angle_deviation(s: &Surface, faces: impl Iterator<Item = FaceId>) -> f64 {
    weighted_deviation(faces.map(|f| face_deviation(s, f)))
}

/// A face's area and the mean deviation of its corner angles from 60 degrees, the terms of
/// [`angle_deviation`]; [`face_deviations`] of every face, for a report that sums them over
/// several sets of faces. Not inlined, as `frame::metrics::smallest_angle_deg`.
#[inline(never)]
pub fn face_deviation(s: &Surface, f: FaceId) -> [f64; 2] {
    let p = s.mesh.face_vertices(f).map(|v| s.positions[v.index()]);
    let a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length();
    let dev: f64 = (0..3)
        .map(|i| {
            let (o, u, w) = (p[i], p[(i + 1) % 3], p[(i + 2) % 3]);
            (det::angle_between(u - o, w - o).to_degrees() - 60.0).abs()
        })
        .sum::<f64>()
        / 3.0;
    [a, dev]
}

/// [`face_deviation`] of every face, in face order.
pub fn face_deviations(s: &Surface) -> Vec<[f64; 2]> {
    s.mesh.faces().map(|f| face_deviation(s, f)).collect()
}

/// The area-weighted mean of the faces' deviations ([`face_deviation`]'s terms), degrees:
/// [`angle_deviation`] of those faces, the same sums in the same order.
pub fn weighted_deviation(terms: impl Iterator<Item = [f64; 2]>) -> f64 {
    let (mut sum, mut area) = (0.0, 0.0);
    for [a, dev] in terms {
        sum += a * dev;
        area += a;
    }
    if area > 0.0 {
        sum / area
    } else {
        0.0
    }
}

/// The envelope's smoothness: every edge, per part and per seam.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EnvelopeReport {
    /// Connected components of the cladding.
    pub components: usize,
    /// Dihedral across every interior edge of the cladding.
    pub dihedral: DihedralStats,
    /// Area-weighted mean deviation of the cladding's corner angles from 60 degrees (the
    /// frame's top layer), degrees ([`angle_deviation`]).
    pub angle_dev_deg: f64,
    /// Per part.
    pub parts: Vec<PartReport>,
    /// Per seam.
    pub seams: Vec<SeamReport>,
}

/// Where water would pond on the roof: interior vertices lower than every neighbour.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Ponding {
    /// Local minima of z among the vertices checked.
    pub minima: usize,
    /// The deepest: how far its lowest neighbour rises above it, m.
    pub deepest_m: f64,
    /// Where they are (the first 100), m.
    pub at: Vec<[f64; 3]>,
}

/// Interior vertices `v` (with `check(v)`) strictly lower than all their neighbours: the
/// roof's ponding points (boundary vertices drain over the edge or into a funnel).
pub fn ponding(s: &Surface, check: impl Fn(VertexId) -> bool) -> Ponding {
    let mut p = Ponding::default();
    for v in s.mesh.vertices().filter(|v| !s.mesh.is_boundary_vertex(*v) && check(*v)) {
        let z = s.positions[v.index()].z;
        let rise =
            s.mesh.neighbors(v).map(|w| s.positions[w.index()].z - z).fold(f64::INFINITY, f64::min);
        if rise > 0.0 && rise.is_finite() {
            p.minima += 1;
            p.deepest_m = p.deepest_m.max(rise);
            if p.at.len() < 100 {
                p.at.push(s.positions[v.index()].to_array());
            }
        }
    }
    p
}

/// Connected components of a surface (by shared vertices of faces).
pub fn components(s: &Surface) -> usize {
    let n = s.positions.len();
    let mut seen = vec![false; n];
    let mut count = 0;
    for start in 0..n {
        if seen[start] || s.mesh.valence(VertexId::new(start)) == 0 {
            continue;
        }
        count += 1;
        let mut stack = vec![VertexId::new(start)];
        seen[start] = true;
        while let Some(v) = stack.pop() {
            for w in s.mesh.neighbors(v) {
                if !seen[w.index()] {
                    seen[w.index()] = true;
                    stack.push(w);
                }
            }
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::hex_patch;
    use glam::DVec3;

    /// A cylinder of `k` facets around, `rows` rows high: every vertical edge has the
    /// exterior angle 360 / k, every ring edge 0.
    fn prism(k: usize, rows: usize) -> Surface {
        let mut x = Vec::new();
        for r in 0..=rows {
            for j in 0..k {
                let a = std::f64::consts::TAU * j as f64 / k as f64;
                x.push(DVec3::new(det::cos(a), det::sin(a), r as f64));
            }
        }
        let id = |r: usize, j: usize| (r * k + j % k) as u32;
        let mut t = Vec::new();
        for r in 0..rows {
            for j in 0..k {
                t.push([id(r, j), id(r, j + 1), id(r + 1, j + 1)]);
                t.push([id(r, j), id(r + 1, j + 1), id(r + 1, j)]);
            }
        }
        Surface::new(x, &t).unwrap()
    }

    #[test]
    fn a_dimple_ponds_and_a_dome_does_not() {
        let mut s = hex_patch(3, 1.0).unwrap();
        for p in &mut s.positions {
            p.z = -(p.x * p.x + p.y * p.y); // a dome: no minimum inside
        }
        assert_eq!(ponding(&s, |_| true).minima, 0);
        // The node nearest the centre dips below its ring.
        let c = (0..s.positions.len())
            .min_by(|a, b| {
                s.positions[*a].truncate().length().total_cmp(&s.positions[*b].truncate().length())
            })
            .unwrap();
        s.positions[c].z -= 1.5;
        let p = ponding(&s, |_| true);
        assert_eq!(p.minima, 1, "{p:?}");
        assert!((p.deepest_m - 0.5).abs() < 1e-9 && p.at[0][2] < -1.4, "{p:?}");
    }

    #[test]
    fn a_flat_patch_has_no_dihedral() {
        let s = hex_patch(4, 1.0).unwrap();
        let d = dihedral_deg(&s);
        let st = dihedral_stats(&s, &d, s.mesh.edges());
        assert!(st.edges > 0 && st.max_deg < 1e-6, "{st:?}");
    }

    #[test]
    fn a_prism_folds_by_its_exterior_angle() {
        let s = prism(12, 3);
        let d = dihedral_deg(&s);
        let st = dihedral_stats(&s, &d, s.mesh.edges());
        // Vertical edges fold by 30 degrees; the diagonals fold by less, ring edges by 0.
        assert!((st.max_deg - 30.0).abs() < 1e-9, "{st:?}");
        assert_eq!(components(&s), 1);
    }

    #[test]
    fn a_seam_as_smooth_as_its_rows_has_no_excess_and_a_crease_has_all_of_it() {
        // A flat strip folded along its middle ring by 20 degrees: the seam there kinks
        // 20 degrees, its neighbouring rows 0.
        let mut s = prism(12, 4);
        let ring = |r: usize| (0..12).map(|j| VertexId::new(r * 12 + j)).collect::<Vec<_>>();
        let d = dihedral_deg(&s);
        let smooth = seam_report("ring", &s, &d, &loop_pairs(&ring(2)));
        assert_eq!(smooth.edges, 12);
        assert!(smooth.excess_mean_deg.abs() < 1e-9 && smooth.seam.max_deg < 1e-9);
        // Flare the rings above the seam outwards: a crease along ring 2.
        for r in 3..=4 {
            for j in 0..12 {
                let p = &mut s.positions[r * 12 + j];
                let out = DVec3::new(p.x, p.y, 0.0);
                *p += out * det::tan(20f64.to_radians()) * (r - 2) as f64;
            }
        }
        let d = dihedral_deg(&s);
        let crease = seam_report("ring", &s, &d, &loop_pairs(&ring(2)));
        assert!(crease.seam.mean_deg > 15.0, "{crease:?}");
        assert!(crease.excess_mean_deg > 10.0, "{crease:?}");
        assert!(crease.rows.mean_deg < crease.seam.mean_deg - 10.0, "{crease:?}");
    }

    #[test]
    fn angle_deviation_is_zero_on_equilateral_triangles_and_weighs_by_area() {
        let s = hex_patch(3, 1.0).unwrap();
        assert!(angle_deviation(&s, s.mesh.faces()) < 1e-9);
        // A right isosceles triangle (90, 45, 45: 20 on average) of area 2 beside an
        // equilateral one of area sqrt(3) / 4 * 4: 20 * 2 / (2 + sqrt(3)).
        let x = vec![
            DVec3::ZERO,
            DVec3::new(2.0, 0.0, 0.0),
            DVec3::new(0.0, 2.0, 0.0),
            DVec3::new(10.0, 0.0, 0.0),
            DVec3::new(12.0, 0.0, 0.0),
            DVec3::new(11.0, 3f64.sqrt(), 0.0),
        ];
        let mesh = crate::mesh::Mesh::from_triangles(6, &[[0, 1, 2], [3, 4, 5]]).unwrap();
        let s = Surface { mesh, positions: x };
        let expected = 20.0 * 2.0 / (2.0 + 3f64.sqrt());
        assert!((angle_deviation(&s, s.mesh.faces()) - expected).abs() < 1e-9);
    }
}
