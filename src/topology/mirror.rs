//! Mirror symmetry of the plan (the paper's constraints model: "symmetry"). A plan that is
//! mirror-symmetric as drawn is not symmetric once triangulated: Delaunay refinement
//! inserts its Steiner points in queue order and breaks cocircular ties either way. So the
//! coarse mesh is built for one half only, with the axis as a constraint, and mirrored;
//! PTQ then keeps the symmetry (midpoints of mirrored edges are mirrored), up to rounding.

use std::collections::HashMap;

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::outline::Boundary;
use super::ptq::TopologyError;
use super::region::Region;
use super::Surface;

/// Two plan points closer than this are the same point (m), e.g. a vertex and its mirror
/// image on the axis.
pub const SAME_POINT_M: f64 = 1e-6;

/// How near an element's plan point must lie to the image of its mirror partner's (m): the
/// scenario's elements are set out to the millimetre.
pub const PARTNER_TOLERANCE_M: f64 = 1e3 * SAME_POINT_M;

/// A mirror line in plan: through `origin`, along the unit `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// A point on the axis.
    pub origin: DVec2,
    /// Unit direction of the axis.
    pub direction: DVec2,
}

impl Mirror {
    /// The axis through `origin` along `direction` (normalised; `None` if it is zero).
    pub fn new(origin: DVec2, direction: DVec2) -> Option<Self> {
        let direction = direction.try_normalize()?;
        Some(Self { origin, direction })
    }

    /// Unit normal of the axis: the positive side is where the half is built.
    pub fn normal(&self) -> DVec2 {
        -self.direction.perp()
    }

    /// Signed distance of `p` from the axis (positive on the built half).
    pub fn side(&self, p: DVec2) -> f64 {
        (p - self.origin).dot(self.normal())
    }

    /// Position of `p` along the axis.
    pub fn along(&self, p: DVec2) -> f64 {
        (p - self.origin).dot(self.direction)
    }

    /// The mirror image of `p`.
    pub fn reflect(&self, p: DVec2) -> DVec2 {
        p - 2.0 * self.side(p) * self.normal()
    }

    /// The first of `items` that is the mirror partner of an element at plan point `p`: its
    /// own point (`at`) within [`PARTNER_TOLERANCE_M`] of the image of `p`, and `same` (what
    /// else must match, e.g. a funnel's size) true. One search for the funnels, the plan's
    /// holes and every element the symmetry check pairs.
    pub fn partner<T>(
        &self,
        p: DVec2,
        items: &[T],
        at: impl Fn(&T) -> DVec2,
        same: impl Fn(&T) -> bool,
    ) -> Option<usize> {
        let image = self.reflect(p);
        items.iter().position(|t| at(t).distance(image) < PARTNER_TOLERANCE_M && same(t))
    }

    /// The mirror image of `p` (z kept).
    pub fn reflect3(&self, p: DVec3) -> DVec3 {
        self.reflect(p.truncate()).extend(p.z)
    }

    /// `p` moved onto the axis.
    pub fn project(&self, p: DVec2) -> DVec2 {
        self.origin + self.along(p) * self.direction
    }
}

/// The first point of the outline whose mirror image is not on it (`None`: the outline is
/// its own mirror image). Each segment, a line or an arc, is fixed by its ends and
/// middle; the quarter points are checked too.
pub fn outline_is_symmetric(boundary: &Boundary, m: &Mirror) -> Option<DVec2> {
    (0..boundary.segment_count())
        .flat_map(|s| [0.0, 0.25, 0.5, 0.75].map(|t| boundary.point(s, t)))
        .find(|p| boundary.closest(m.reflect(*p)).0 > PARTNER_TOLERANCE_M)
}

/// The mirror partner of each hole (a hole on the axis is its own partner).
pub fn hole_partners(holes: &[(DVec2, f64)], m: &Mirror) -> Result<Vec<usize>, TopologyError> {
    holes
        .iter()
        .enumerate()
        .map(|(i, (c, r))| {
            m.partner(*c, holes, |(d, _)| *d, |(_, s)| (r - s).abs() < 1e-9)
                .filter(|&j| j != i || m.side(*c).abs() < SAME_POINT_M)
                .ok_or_else(|| {
                    TopologyError::Asymmetric(format!(
                        "hole {i} at ({:.3}, {:.3}) has no mirror partner",
                        c.x, c.y
                    ))
                })
        })
        .collect()
}

/// The half plan's input: points (with outline parameter or hole), and constraint edges.
#[derive(Default)]
struct HalfInput {
    points: Vec<DVec2>,
    param: Vec<Option<f64>>,
    hole: Vec<Option<u32>>,
    constraints: Vec<[usize; 2]>,
}

impl HalfInput {
    fn push(&mut self, p: DVec2, param: Option<f64>, hole: Option<u32>) -> usize {
        self.points.push(p);
        self.param.push(param);
        self.hole.push(hole);
        self.points.len() - 1
    }

    fn chain(&mut self, ids: &[usize], closed: bool) {
        for w in ids.windows(2) {
            self.constraints.push([w[0], w[1]]);
        }
        if closed && ids.len() > 2 {
            self.constraints.push([ids[ids.len() - 1], ids[0]]);
        }
    }
}

/// The outline sampled like [`Boundary::sample`] (about `h` apart, every vertex), but a
/// segment that crosses the axis gets an even number of pieces, so its middle, on the
/// axis, is a sample: the sides' columns (and their staggered rows) then meet the axis.
fn samples(b: &Boundary, m: &Mirror, h: f64) -> Vec<(DVec2, f64)> {
    let mut out = Vec::new();
    for s in 0..b.segment_count() {
        let (d0, d1) = (m.side(b.point(s, 0.0)), m.side(b.point(s, 1.0)));
        let mut k = (b.segment_length(s) / h).ceil().max(1.0) as usize;
        if d0.abs() > SAME_POINT_M && d1.abs() > SAME_POINT_M && (d0 > 0.0) != (d1 > 0.0) {
            k += k % 2;
        }
        out.extend(
            (0..k).map(|j| (b.point(s, j as f64 / k as f64), s as f64 + j as f64 / k as f64)),
        );
    }
    out
}

/// The outline's samples on the positive side and where it crosses the axis (samples on
/// it, see [`samples`]), chained along the outline where it runs on the positive side.
/// Returns the crossings (axis position, point id).
fn outline_half(b: &Boundary, m: &Mirror, h: f64, input: &mut HalfInput) -> Vec<(f64, usize)> {
    let samples = samples(b, m, h);
    let n = samples.len();
    let mut crossings: Vec<(DVec2, f64)> = Vec::new();
    for i in 0..n {
        let ((p, _), (q, _)) = (samples[i], samples[(i + 1) % n]);
        let (dp, dq) = (m.side(p), m.side(q));
        if dp.abs() <= SAME_POINT_M {
            crossings.push((m.project(p), samples[i].1));
        } else if dq.abs() > SAME_POINT_M && (dp > 0.0) != (dq > 0.0) {
            let c = p + (q - p) * (dp / (dp - dq));
            let g = b.closest(c).1;
            crossings.push((m.project(b.point_at(g)), g));
        }
    }
    let mut pts: Vec<(f64, DVec2)> =
        samples.iter().filter(|(p, _)| m.side(*p) > SAME_POINT_M).map(|(p, g)| (*g, *p)).collect();
    let first_crossing = pts.len();
    pts.extend(crossings.iter().map(|(c, g)| (*g, *c)));
    let mut order: Vec<usize> = (0..pts.len()).collect();
    order.sort_by(|a, c| pts[*a].0.total_cmp(&pts[*c].0));
    let ids: Vec<usize> =
        order.iter().map(|&k| input.push(pts[k].1, Some(pts[k].0), None)).collect();
    let segs = b.segment_count() as f64;
    for k in 0..ids.len() {
        let (a, c) = (order[k], order[(k + 1) % ids.len()]);
        let span = (pts[c].0 - pts[a].0).rem_euclid(segs);
        let mid = b.point_at((pts[a].0 + 0.5 * span).rem_euclid(segs));
        if m.side(mid) > 0.0 {
            input.constraints.push([ids[k], ids[(k + 1) % ids.len()]]);
        }
    }
    order
        .iter()
        .zip(&ids)
        .filter(|(k, _)| **k >= first_crossing)
        .map(|(k, id)| (m.along(pts[*k].1), *id))
        .collect()
}

/// The holes' rims on the positive side: whole rims of holes there, the positive halves
/// of rims on the axis (an even number of samples, two of them on the axis). Returns the
/// rims' axis crossings.
fn rims_half(
    holes: &[(DVec2, f64)],
    m: &Mirror,
    h: f64,
    input: &mut HalfInput,
) -> Vec<(f64, usize)> {
    let mut crossings = Vec::new();
    for (k, (c, r)) in holes.iter().enumerate() {
        let d = m.side(*c);
        if d < -SAME_POINT_M {
            continue;
        }
        let on_axis = d.abs() <= SAME_POINT_M;
        // Even, so the mirror maps the rim's nodes onto each other.
        let mut n = super::ptq::rim_nodes(*r, h);
        n += n % 2;
        let last = if on_axis { n / 2 } else { n - 1 };
        let ids: Vec<usize> = (0..=last)
            .map(|i| {
                let t = crate::geom::det::from_angle(std::f64::consts::TAU * i as f64 / n as f64);
                let p = if on_axis && (i == 0 || i == n / 2) {
                    m.project(*c) + m.direction * (r * t.x)
                } else {
                    *c + *r * (t.x * m.direction + t.y * m.normal())
                };
                input.push(p, None, Some(k as u32))
            })
            .collect();
        input.chain(&ids, !on_axis);
        if on_axis {
            crossings.push((m.along(input.points[ids[0]]), ids[0]));
            crossings.push((m.along(input.points[ids[last]]), ids[last]));
        }
    }
    crossings
}

/// The axis inside the plan: between consecutive crossings (outline or rims) whose middle
/// lies inside the outline and outside every hole, the lattice's axis row (spacing `h`)
/// chained from crossing to crossing.
fn axis_half(
    crossings: &mut [(f64, usize)],
    region: &Region,
    holes: &[(DVec2, f64)],
    m: &Mirror,
    h: f64,
    input: &mut HalfInput,
) {
    crossings.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in crossings.windows(2) {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        let mid = m.origin + 0.5 * (t0 + t1) * m.direction;
        if t1 - t0 < SAME_POINT_M
            || !region.inside(mid)
            || holes.iter().any(|(c, r)| c.distance(mid) < *r)
        {
            continue;
        }
        let mut ids = vec![a];
        let first = ((t0 + 0.5 * h) / h).ceil() as i64;
        let mut k = first;
        while (k as f64) * h <= t1 - 0.5 * h {
            ids.push(input.push(m.origin + (k as f64 * h) * m.direction, None, None));
            k += 1;
        }
        ids.push(b);
        input.chain(&ids, false);
    }
}

/// Seeds of the half: a hexagonal lattice of spacing `h` with rows along the axis (the
/// axis is its row 0, see [`axis_half`]), rows 1, 2, ... on the positive side, `clear`
/// from the outline and the holes.
fn lattice_half(
    region: &Region,
    holes: &[(DVec2, f64)],
    m: &Mirror,
    h: f64,
    lo_hi: (DVec2, DVec2),
) -> Vec<DVec2> {
    let dy = 0.5 * 3f64.sqrt() * h;
    let (lo, hi) = lo_hi;
    let corners = [lo, hi, DVec2::new(lo.x, hi.y), DVec2::new(hi.x, lo.y)];
    let (mut a0, mut a1, mut reach) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for c in corners {
        a0 = a0.min(m.along(c));
        a1 = a1.max(m.along(c));
        reach = reach.max(m.side(c));
    }
    let mut out = Vec::new();
    for row in 1..=((reach / dy).floor() as i64) {
        let shift = if row % 2 == 1 { 0.5 * h } else { 0.0 };
        let (k0, k1) = (((a0 - shift) / h).floor() as i64, ((a1 - shift) / h).ceil() as i64);
        for k in k0..=k1 {
            let p = m.origin + (k as f64 * h + shift) * m.direction + row as f64 * dy * m.normal();
            if region.clear(p, 0.6 * h) && holes.iter().all(|(c, r)| p.distance(*c) > r + 0.6 * h) {
                out.push(p);
            }
        }
    }
    out
}

/// The coarse plan mesh of a mirror-symmetric outline with holes: the positive half
/// triangulated (constrained Delaunay, refined to `min_angle` degrees and triangles of
/// about edge `h`), then mirrored across the axis. Returns the surface, each vertex's
/// outline parameter and hole.
#[allow(clippy::type_complexity)]
pub fn coarse_mesh(
    boundary: &Boundary,
    holes: &[(DVec2, f64)],
    m: &Mirror,
    settings: &super::ptq::PlanSettings,
) -> Result<(Surface, Vec<Option<f64>>, Vec<Option<u32>>), TopologyError> {
    let (h, min_angle, kind) = (settings.coarse_edge, settings.min_angle_deg, settings.kind);
    if let Some(p) = outline_is_symmetric(boundary, m) {
        return Err(TopologyError::Asymmetric(format!(
            "the outline at ({:.3}, {:.3}) has no mirror image on it",
            p.x, p.y
        )));
    }
    let partners = hole_partners(holes, m)?;
    let region = Region::new(boundary);
    let mut input = HalfInput::default();
    let mut crossings = outline_half(boundary, m, settings.outline_spacing * h, &mut input);
    crossings.extend(rims_half(holes, m, h, &mut input));
    axis_half(&mut crossings, &region, holes, m, h, &mut input);
    let seeds = match kind {
        super::ptq::PlanKind::Ptq => lattice_half(&region, holes, m, h, region.bounds()),
        super::ptq::PlanKind::Voronoi => {
            // Every hole's rings on this side (well clear of the axis chain), then the
            // lattice rows beyond them.
            let rings = super::voronoi::FunnelRings::new(&region, holes, h);
            let mut seeds: Vec<DVec2> =
                rings.points.iter().copied().filter(|p| m.side(*p) > 0.6 * h).collect();
            let lattice = lattice_half(&region, holes, m, h, region.bounds());
            seeds.extend(lattice.into_iter().filter(|p| rings.clear(*p)));
            seeds
        }
    };
    for p in seeds {
        input.push(p, None, None);
    }
    let (mut points, mut tris) = triangulate(&input, h, min_angle)?;
    if kind == super::ptq::PlanKind::Ptq {
        spread_half(&mut points, &mut tris, &input, m, h)?;
    }
    regularise(&mut tris, &points, &input, m);
    smooth_half(&mut points, &tris, &input, m, h)?;
    mirror_half(boundary, m, &input, &points, &tris, &partners)
}

/// Constrained Delaunay triangulation of the half, refined; the inner faces with the
/// positions of every vertex they use (input points keep their index; Steiner points
/// follow).
#[allow(clippy::type_complexity)]
fn triangulate(
    input: &HalfInput,
    h: f64,
    min_angle: f64,
) -> Result<(Vec<DVec2>, Vec<[usize; 3]>), TopologyError> {
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let fail = |e: spade::InsertionError| TopologyError::Triangulation(format!("{e:?}"));
    let handles: Vec<_> = input
        .points
        .iter()
        .map(|p| cdt.insert(Point2::new(p.x, p.y)).map_err(fail))
        .collect::<Result<_, _>>()?;
    for [a, b] in &input.constraints {
        let (ha, hb) = (handles[*a], handles[*b]);
        if ha != hb && cdt.can_add_constraint(ha, hb) {
            cdt.add_constraint(ha, hb);
        } else if ha != hb {
            return Err(TopologyError::Triangulation(
                "the half plan's constraints cross (holes too close to the axis?)".into(),
            ));
        }
    }
    let params = spade::RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_angle_limit(spade::AngleLimit::from_deg(min_angle))
        .with_max_allowed_area(0.5 * 3f64.sqrt() / 4.0 * h * h * 2.0)
        .with_max_additional_vertices(5_000_000);
    let result = cdt.refine(params);
    let outer: std::collections::HashSet<usize> =
        result.excluded_faces.iter().map(|f| f.index()).collect();
    // Input points keep their index; spade's own vertex index maps to ours.
    let mut ours: HashMap<usize, usize> =
        handles.iter().enumerate().map(|(i, hd)| (hd.index(), i)).collect();
    let mut points = input.points.clone();
    let mut tris = Vec::new();
    for f in cdt.inner_faces() {
        if outer.contains(&f.fix().index()) {
            continue;
        }
        let t = f.vertices().map(|v| {
            *ours.entry(v.fix().index()).or_insert_with(|| {
                let p = v.position();
                points.push(DVec2::new(p.x, p.y));
                points.len() - 1
            })
        });
        tris.push(t);
    }
    Ok((points, tris))
}

/// The half's free points spread by [`super::spread::spread`] and retriangulated: the
/// outline's and rims' samples stay (and any point no triangle uses), the axis row slides
/// along the axis.
fn spread_half(
    points: &mut [DVec2],
    tris: &mut Vec<[usize; 3]>,
    input: &HalfInput,
    m: &Mirror,
    h: f64,
) -> Result<(), TopologyError> {
    use super::spread::Move;
    let mut used = vec![false; points.len()];
    tris.iter().flatten().for_each(|&v| used[v] = true);
    let moves: Vec<Move> = (0..points.len())
        .map(|v| {
            let sample =
                v < input.points.len() && (input.param[v].is_some() || input.hole[v].is_some());
            if sample || !used[v] {
                Move::Fixed
            } else if m.side(points[v]).abs() <= SAME_POINT_M {
                Move::Along(m.direction)
            } else {
                Move::Free
            }
        })
        .collect();
    *tris = super::spread::spread(points, &input.constraints, &moves, h)?;
    Ok(())
}

/// Edge flips towards valence 6 inside the half (see [`crate::mesh::flips`]): the
/// refinement leaves valence-4 and valence-8 nodes where the lattice meets the outline,
/// and a valence-4 node stands proud after form finding (fewer bars pull it down). The
/// outline's and rims' nodes aim at valence 4, the axis's at what gives 6 (or 4) in the
/// whole mesh; edges on the half's boundary never flip.
fn regularise(tris: &mut [[usize; 3]], points: &[DVec2], input: &HalfInput, m: &Mirror) {
    let mut t32: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| v as u32)).collect();
    let target = |v: u32| {
        let v = v as usize;
        let on_axis = m.side(points[v]).abs() <= SAME_POINT_M;
        let on_rim =
            v < input.points.len() && (input.param[v].is_some() || input.hole[v].is_some());
        // A regular node: valence 6 inside, 4 on the outline or a rim; on the axis the
        // half has all but the two axis edges' images (6 -> 4, 4 -> 3).
        Some(match (on_axis, on_rim) {
            (false, false) => 6,
            (false, true) => 4,
            (true, false) => 4,
            (true, true) => 3,
        })
    };
    crate::mesh::flips::improve_valence(&mut t32, &[], |v| points[v as usize], target);
    for (t, u) in tris.iter_mut().zip(&t32) {
        *t = u.map(|v| v as usize);
    }
}

/// The half's free vertices (the lattice seeds and the refinement's Steiner points)
/// smoothed in the plane by [`super::even::even_out`]: the outline's and rims' samples
/// stay, the axis row slides along the axis.
fn smooth_half(
    points: &mut [DVec2],
    tris: &[[usize; 3]],
    input: &HalfInput,
    m: &Mirror,
    h: f64,
) -> Result<(), TopologyError> {
    // The mesh of the vertices the triangles use (refused input points are isolated).
    let mut local = vec![u32::MAX; points.len()];
    let mut used = Vec::new();
    for &v in tris.iter().flatten() {
        if local[v] == u32::MAX {
            local[v] = used.len() as u32;
            used.push(v);
        }
    }
    let t32: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| local[v])).collect();
    let mesh = crate::mesh::Mesh::from_triangles(used.len(), &t32)
        .map_err(|e| TopologyError::Triangulation(format!("the half plan: {e}")))?;
    let mut xyz: Vec<_> = used.iter().map(|&v| points[v].extend(0.0)).collect();
    let pinned = |k: usize| {
        let v = used[k];
        v < input.points.len() && (input.param[v].is_some() || input.hole[v].is_some())
    };
    super::even::even_out(&mesh, &mut xyz, pinned, Some(m), h)?;
    for (&v, q) in used.iter().zip(xyz) {
        points[v] = q.truncate();
    }
    Ok(())
}

/// The half's triangles and their mirror images as one surface: vertices on the axis are
/// shared, the others get a partner; unused input points are dropped.
#[allow(clippy::type_complexity)]
fn mirror_half(
    boundary: &Boundary,
    m: &Mirror,
    input: &HalfInput,
    points: &[DVec2],
    tris: &[[usize; 3]],
    partners: &[usize],
) -> Result<(Surface, Vec<Option<f64>>, Vec<Option<u32>>), TopologyError> {
    let mut used = vec![false; points.len()];
    tris.iter().flatten().for_each(|&v| used[v] = true);
    let mut index = vec![u32::MAX; points.len()];
    let (mut positions, mut params, mut hole_of) = (Vec::new(), Vec::new(), Vec::new());
    let info = |v: usize| {
        if v < input.points.len() {
            (input.param[v], input.hole[v])
        } else {
            (None, None)
        }
    };
    for v in (0..points.len()).filter(|&v| used[v]) {
        index[v] = positions.len() as u32;
        positions.push(points[v].extend(0.0));
        let (g, k) = info(v);
        params.push(g);
        hole_of.push(k);
    }
    let mut image = index.clone();
    for v in (0..points.len()).filter(|&v| used[v] && m.side(points[v]).abs() > SAME_POINT_M) {
        image[v] = positions.len() as u32;
        let q = m.reflect(points[v]);
        positions.push(q.extend(0.0));
        let (g, k) = info(v);
        params.push(g.map(|_| boundary.closest(q).1));
        hole_of.push(k.map(|k| partners[k as usize] as u32));
    }
    let mut all: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| index[v])).collect();
    all.extend(tris.iter().map(|t| [image[t[0]], image[t[2]], image[t[1]]]));
    Ok((Surface::new(positions, &all)?, params, hole_of))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topology::outline::Outline;
    use crate::topology::ptq::{ptq_mirrored, PlanSettings};

    /// A plan symmetric about a skewed axis (30 degrees): a rotated house shape with an
    /// arc, a hole on the axis and a mirrored pair of holes.
    fn skewed() -> (Outline, Vec<(DVec2, f64)>, Mirror) {
        let m = Mirror::new(DVec2::new(10.0, 5.0), DVec2::new(0.5, 3f64.sqrt() / 2.0)).unwrap();
        let local = |u: f64, v: f64| m.origin + u * m.direction + v * m.normal();
        let pts =
            [(0.0, 0.0), (0.0, 60.0), (80.0, 60.0), (110.0, 0.0), (80.0, -60.0), (0.0, -60.0)];
        let outline = Outline {
            points: pts.iter().map(|(u, v)| local(*u, *v).to_array()).collect(),
            bulges: vec![0.2, 0.0, 0.0, 0.0, 0.0, 0.2],
            columns: vec![],
        };
        let holes =
            vec![(local(50.0, 0.0), 8.0), (local(40.0, 30.0), 6.0), (local(40.0, -30.0), 6.0)];
        (outline, holes, m)
    }

    fn images_missing(s: &Surface, m: &Mirror) -> usize {
        let p: Vec<DVec2> = s.positions.iter().map(|q| q.truncate()).collect();
        p.iter().filter(|q| !p.iter().any(|r| r.distance(m.reflect(**q)) < 1e-9)).count()
    }

    #[test]
    fn a_plan_built_as_a_mirrored_half_is_symmetric_at_every_level() {
        let (outline, holes, m) = skewed();
        let settings = PlanSettings { coarse_edge: 12.0, levels: 2, ..Default::default() };
        let plan = ptq_mirrored(&outline, &holes, &settings, Some(&m)).unwrap();
        for (k, level) in plan.levels.iter().enumerate() {
            level.mesh.validate().unwrap();
            assert_eq!(images_missing(level, &m), 0, "level {k}");
            // Faces map to faces: every triangle's mirror image is a triangle.
            let mut tris: Vec<[u32; 3]> = level.mesh.triangles();
            tris.iter_mut().for_each(|t| t.sort_unstable());
            let find = |q: DVec2| {
                level.positions.iter().position(|r| r.truncate().distance(q) < 1e-9).unwrap() as u32
            };
            for t in level.mesh.triangles() {
                let mut u = t.map(|v| find(m.reflect(level.positions[v as usize].truncate())));
                u.sort_unstable();
                assert!(tris.contains(&u), "level {k}: {t:?} has no image");
            }
        }
        // The outline and three rims (the hole on the axis is one loop, not two halves).
        assert_eq!(plan.surface().mesh.boundary_loops().len(), 4);
        // Without the axis the same plan is not symmetric.
        let free = ptq_mirrored(&outline, &holes, &settings, None).unwrap();
        assert!(images_missing(free.surface(), &m) > 0);
    }

    #[test]
    fn an_asymmetric_outline_or_hole_is_refused_by_name() {
        let (mut outline, holes, m) = skewed();
        let settings = PlanSettings { coarse_edge: 12.0, levels: 1, ..Default::default() };
        let e = ptq_mirrored(&outline, &holes[..2], &settings, Some(&m)).unwrap_err();
        assert!(e.to_string().contains("hole 1"), "{e}");
        outline.points[2][0] += 3.0;
        let e = ptq_mirrored(&outline, &holes, &settings, Some(&m)).unwrap_err();
        assert!(e.to_string().contains("the outline at"), "{e}");
    }
}
