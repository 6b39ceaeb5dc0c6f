//! Step 5 (M_3D: heights of the plan nodes by Eq. 1) and step 4 (M_F: the funnels, joined
//! to the roof at their rims).

use std::ops::Range;

use glam::{DVec2, DVec3};

use super::functions::{closest_on_polyline, ridge_term};
use super::{halving_strip, outside_order, pair_strip};
use crate::geom::det;
use crate::mesh::{Mesh, MeshError, StableId, VertexId};
use crate::scenario::{Funnel, Ridge, RidgeGroup, Scenario, Shape};
use crate::topology::mirror::Mirror;
use crate::topology::ptq::Plan;
use crate::topology::Surface;

/// What the shape functions (Eqs. 1-5) and the funnels read of a scenario: the shape
/// settings, the funnels, the ridges and the mirror axis, and nothing else.
#[derive(Clone, Copy, Debug)]
pub struct RoofForm<'a> {
    /// z_p, z_f and the ridge terms.
    pub shape: &'a Shape,
    /// The funnels (their rims carry z_f, their profiles the funnel walls).
    pub funnels: &'a [Funnel],
    /// The ridge polylines of z_r.
    pub ridges: &'a [Ridge],
    /// The scenario's mirror (mirrored funnels start their hoops mirrored).
    pub mirror: Option<Mirror>,
}

impl<'a> RoofForm<'a> {
    /// The parts of `sc` the roof's form reads.
    pub fn of(sc: &'a Scenario) -> Self {
        Self {
            shape: &sc.shape,
            funnels: &sc.funnels,
            ridges: &sc.ridges,
            mirror: sc.symmetry.and_then(|a| a.mirror()),
        }
    }
}

/// The distances Eq. 1 uses at a plan point, and the three terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Terms {
    /// Distance to the edge d_e, m.
    pub d_edge: f64,
    /// Distance beyond the nearest funnel's rim, m, and that funnel.
    pub d_funnel: f64,
    /// Index of the nearest funnel (by rim distance), if any.
    pub funnel: Option<usize>,
    /// z_p(d_e).
    pub z_p: f64,
    /// z_r(d_r, p).
    pub z_r: f64,
}

/// z_p and z_r at a plan point, with the distances (z_f needs the funnel's amplitude,
/// which depends on z_p + z_r around its rim, see [`heights`]).
pub fn terms(form: RoofForm, boundary: &crate::topology::outline::Boundary, q: DVec2) -> Terms {
    let d_edge = boundary.closest(q).0;
    let (mut d_funnel, mut funnel) = (f64::INFINITY, None);
    for (k, f) in form.funnels.iter().enumerate() {
        let d = q.distance(DVec2::from(f.centre)) - f.roof_radius;
        if d < d_funnel {
            (d_funnel, funnel) = (d, Some(k));
        }
    }
    let mut z_r = 0.0;
    let mut best = f64::INFINITY;
    for r in form.ridges {
        let (d, p) = closest_on_polyline(&r.points, q);
        if d < best {
            best = d;
            let z_max = match r.group {
                RidgeGroup::X => form.shape.ridge_z_max_x,
                RidgeGroup::Y => form.shape.ridge_z_max_y,
            };
            z_r = ridge_term(d, p, form.shape.ridge_d_min, form.shape.ridge_d_max, z_max);
        }
    }
    Terms { d_edge, d_funnel, funnel, z_p: form.shape.z_p.eval(d_edge), z_r }
}

/// Eq. 1 for every plan vertex: z = z_p(d_e) + z_f(d_f) + z_r(d_r, p). z_f is the scenario's
/// normalised Bezier (1 at the rim, 0 at d_max) times each funnel's drop A_k = height_k -
/// mean(z_p + z_r) over its rim, and rim vertices are set to the funnel height exactly (the
/// parametric part of the funnel modelling). Returns heights and the terms.
pub fn heights(form: RoofForm, plan: &Plan) -> (Vec<f64>, Vec<Terms>, Vec<f64>) {
    let s = plan.surface();
    let terms: Vec<Terms> =
        s.positions.iter().map(|p| terms(form, &plan.boundary, p.truncate())).collect();
    let mut drop = vec![0.0; form.funnels.len()];
    let mut count = vec![0usize; form.funnels.len()];
    for (i, h) in plan.hole_of.iter().enumerate() {
        if let Some(k) = h {
            drop[*k as usize] += terms[i].z_p + terms[i].z_r;
            count[*k as usize] += 1;
        }
    }
    for k in 0..drop.len() {
        drop[k] = form.funnels[k].height - drop[k] / count[k].max(1) as f64;
    }
    let z = terms
        .iter()
        .enumerate()
        .map(|(i, t)| match plan.hole_of[i] {
            Some(k) => form.funnels[k as usize].height,
            None => eq1(form, t, &drop),
        })
        .collect();
    (z, terms, drop)
}

/// Eq. 1 from the terms at a point and the funnels' drops A_k.
pub fn eq1(form: RoofForm, t: &Terms, drop: &[f64]) -> f64 {
    t.z_p + t.z_r + t.funnel.map_or(0.0, |k| drop[k] * form.shape.z_f.eval(t.d_funnel))
}

/// One funnel in the joined mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct FunnelPart {
    /// Rim vertices (shared with the roof), in outside order.
    pub rim: Vec<VertexId>,
    /// Ground ring vertices.
    pub ground: Vec<VertexId>,
    /// The funnel's own vertices (below the rim).
    pub vertices: Range<usize>,
    /// Its faces.
    pub faces: Range<usize>,
    /// Hoop rings including the rim.
    pub rings: usize,
    /// Nodes per ring, rim first (halved towards the foot where hoops get short).
    pub ring_sizes: Vec<usize>,
}

/// M_3D + M_F: the lifted roof (plan vertex i is vertex i) with the funnels attached.
#[derive(Clone, Debug, PartialEq)]
pub struct Torso {
    /// The joined surface.
    pub surface: Surface,
    /// Number of roof (plan) vertices.
    pub roof_vertices: usize,
    /// Number of roof faces (funnel faces follow).
    pub roof_faces: usize,
    /// The outer boundary (the interface with the sides), in outside order.
    pub interface: Vec<VertexId>,
    /// Each funnel.
    pub funnels: Vec<FunnelPart>,
    /// Eq. 1 terms of the roof vertices.
    pub terms: Vec<Terms>,
    /// Each funnel's drop A_k (z_f amplitude), m.
    pub drop: Vec<f64>,
}

/// The fewest nodes a funnel hoop keeps towards the foot: 32 makes every hoop facet turn
/// by at most 11.25 degrees, so the foot reads as a circle, not a polygon; and a rim of 48
/// (`topology::ptq::MIN_RIM_NODES` at three PTQ levels) keeps its 48 to the foot, so the
/// funnel has no hoop transition (a halving costs at least half its nodes' parity, see
/// ARCHITECTURE.md). Measured as one A/B on the airport's full level: at 24 the rims halved
/// to 24, the funnels' dihedral 99th percentile was 11.3 degrees (6.2 at 32) and 1,086 odd
/// nodes were hoop transitions (78 rim nodes at 32), for 1.23 M bars against 1.41 M.
pub const FUNNEL_FOOT_NODES: usize = 32;

/// The funnel profile: radius and height at phi in [0, pi/2] (0 at the ground), a quarter
/// ellipse r = r_g + (r_t - r_g)(1 - cos phi), z = h sin phi: vertical at the ground
/// (perpendicular to it) and horizontal at the rim (tangent to the roof).
pub fn funnel_profile(f: &Funnel, phi: f64) -> (f64, f64) {
    use crate::geom::det::{cos, sin};
    (f.ground_radius + (f.roof_radius - f.ground_radius) * (1.0 - cos(phi)), f.height * sin(phi))
}

/// Builds M_3D from the plan (heights by Eq. 1) and attaches the funnels (step 4): hoop
/// rings with as many nodes as the rim, staggered so interior nodes have valence 6, ring
/// spacing close to the roof's mean edge.
pub fn torso(form: RoofForm, plan: &Plan) -> Result<Torso, MeshError> {
    let s = plan.surface();
    let (z, terms, drop) = heights(form, plan);
    let mut x: Vec<DVec3> =
        s.positions.iter().zip(&z).map(|(p, z)| DVec3::new(p.x, p.y, *z)).collect();
    let mut tris = s.mesh.triangles();
    let roof_faces = tris.len();
    let mut v_uid: Vec<_> = s.mesh.vertex_uids().to_vec();
    let mut f_uid: Vec<_> = s.mesh.face_uids().to_vec();
    let edge = mean_edge(&s.mesh, &s.positions);
    let (interface, rims) = boundary_loops(s, plan, form.funnels.len());
    let mut funnels = Vec::new();
    for (f, rim) in form.funnels.iter().zip(rims) {
        let rim = match &form.mirror {
            Some(m) => mirror_start(&rim, &s.positions, DVec2::from(f.centre), m),
            None => rim,
        };
        let (v0, f0) = (x.len(), tris.len());
        let rows = funnel_rings(f, &rim, &s.positions, edge, &mut x, &mut tris);
        StableId::append_fresh(&mut v_uid, x.len() - v0);
        StableId::append_fresh(&mut f_uid, tris.len() - f0);
        let ground =
            rows.last().expect("rings >= 2").iter().map(|i| VertexId::new(*i as usize)).collect();
        funnels.push(FunnelPart {
            rim,
            ground,
            vertices: v0..x.len(),
            faces: f0..tris.len(),
            rings: rows.len(),
            ring_sizes: rows.iter().map(Vec::len).collect(),
        });
    }
    let mesh = Mesh::from_triangles_with_ids(x.len(), &tris, v_uid, f_uid)?;
    Ok(Torso {
        surface: Surface { mesh, positions: x },
        roof_vertices: s.positions.len(),
        roof_faces,
        interface,
        funnels,
        terms,
        drop,
    })
}

/// The plan's outer boundary (the interface with the sides) and each funnel's rim, in
/// outside order.
fn boundary_loops(s: &Surface, plan: &Plan, funnels: usize) -> (Vec<VertexId>, Vec<Vec<VertexId>>) {
    let mut interface = Vec::new();
    let mut rims = vec![Vec::new(); funnels];
    for lp in s.mesh.boundary_loops() {
        match plan.hole_of[lp[0].index()] {
            Some(k) => rims[k as usize] = outside_order(&s.mesh, lp),
            None => interface = outside_order(&s.mesh, lp),
        }
    }
    (interface, rims)
}

/// A hoop ring's step down the profile per hoop edge: an equilateral triangle's height (the
/// rings are staggered by half a node). At 1.3, before session 34, the funnels' triangles
/// were 8.9 degrees from equilateral on average (area-weighted, full level) and are 4.9 at
/// this (funnel dihedral 99th percentile 6.2 -> 5.7 degrees), for 5 % more bars (1.49 M).
const RING_HEIGHT: f64 = 0.866_025_403_784_438_6;

/// How far apart the hoop rings of funnel `f` are marched down its profile (a quarter
/// ellipse) from the rim: at most 0.6 of the roof's edge and at most [`RING_HEIGHT`] hoop
/// edges, but at
/// least 0.2 of the roof's edge (so the ring count follows the PTQ level; at 0.3 the
/// 48-node foot's triangles were twice as tall as wide, 21.9 degrees from equilateral on
/// average against 14.1), and at least four
/// rings (a quarter of the profile's length, Ramanujan's perimeter of the quarter ellipse,
/// is the longest step): the foot is graded, not stretched.
struct RingMarch {
    a: f64,
    b: f64,
    quarter: f64,
    edge: f64,
}

impl RingMarch {
    fn new(f: &Funnel, edge: f64) -> Self {
        let (a, b) = (f.roof_radius - f.ground_radius, f.height);
        let quarter =
            std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt()) / 4.0;
        Self { a, b, quarter, edge }
    }

    /// The next ring's profile angle below `phi_at` for a hoop of `hoop` length per edge.
    /// The last ring is the foot (phi = 0); a remainder under half a step joins it.
    fn next_phi(&self, phi_at: f64, hoop: f64) -> f64 {
        let speed = ((self.a * det::sin(phi_at)).powi(2) + (self.b * det::cos(phi_at)).powi(2))
            .sqrt()
            .max(1e-9);
        let ds =
            (RING_HEIGHT * hoop).clamp(0.2 * self.edge, 0.6 * self.edge).min(self.quarter / 4.0);
        let step = ds / speed;
        if phi_at - step < 0.5 * step {
            0.0
        } else {
            phi_at - step
        }
    }
}

/// Funnel `f`'s hoop rings from its `rim` (plan positions `plan_x`) down to the foot: their
/// nodes appended to `x`, their faces to `tris`; returns the rings' node indices, rim
/// first. Each ring is either unshifted (nodes at the row's base angles) or shifted half a
/// step; where the hoop spacing falls below 0.6 of the roof edge the next ring halves its
/// node count (after an unshifted ring), but never below [`FUNNEL_FOOT_NODES`], so the foot
/// stays round (hoop facets at most 15 degrees).
fn funnel_rings(
    f: &Funnel,
    rim: &[VertexId],
    plan_x: &[DVec3],
    edge: f64,
    x: &mut Vec<DVec3>,
    tris: &mut Vec<[u32; 3]>,
) -> Vec<Vec<u32>> {
    use std::f64::consts::{FRAC_PI_2, TAU};
    let c = DVec2::from(f.centre);
    let mut base: Vec<f64> =
        rim.iter().map(|v| det::to_angle(plan_x[v.index()].truncate() - c)).collect();
    let march = RingMarch::new(f, edge);
    let mut rows = vec![rim.iter().map(|v| v.0).collect::<Vec<u32>>()];
    let mut shifted = vec![false];
    let mut faces = Vec::new();
    let mut phi_at = FRAC_PI_2;
    while phi_at > 0.0 {
        let hoop = TAU * funnel_profile(f, phi_at).0 / base.len() as f64;
        phi_at = march.next_phi(phi_at, hoop);
        let (rad, zz) = funnel_profile(f, phi_at);
        let prev_shifted = *shifted.last().expect("the rim");
        let m = base.len();
        let halve = !prev_shifted
            && m % 2 == 0
            && m / 2 >= FUNNEL_FOOT_NODES
            && TAU * rad / m as f64 <= 0.6 * edge;
        if halve {
            base = base.iter().step_by(2).copied().collect();
        }
        let shift = !halve && !prev_shifted;
        let row = ring(f, &base, shift, rad, zz, x);
        let u = rows.last().expect("the rim");
        if halve {
            faces.extend(halving_strip(u, &row));
        } else {
            faces.extend(pair_strip(u, &row, prev_shifted));
        }
        rows.push(row);
        shifted.push(shift);
    }
    tris.extend(faces);
    rows
}

/// One hoop ring of radius `rad` at height `zz` around the funnel's axis there, its nodes at
/// the `base` angles (or half-way between them when `shift`), appended to `x`.
fn ring(f: &Funnel, base: &[f64], shift: bool, rad: f64, zz: f64, x: &mut Vec<DVec3>) -> Vec<u32> {
    use std::f64::consts::{PI, TAU};
    let n = base.len();
    (0..n)
        .map(|j| {
            let t = if shift {
                let d = (base[(j + 1) % n] - base[j] + PI).rem_euclid(TAU) - PI;
                base[j] + 0.5 * d
            } else {
                base[j]
            };
            let p = f.axis_at(zz) + rad * det::from_angle(t);
            x.push(p.extend(zz));
            (x.len() - 1) as u32
        })
        .collect()
}

/// The rim loop rotated to start where its mirror partner's starts (mirrored): at the
/// node first reached turning from the axis direction, counter-clockwise on the axis's
/// positive side and clockwise on the other. The hoops halve by keeping every other node
/// from the start, so mirrored funnels keep mirrored nodes, and a funnel on the axis (whose
/// rim has nodes on it) keeps a symmetric set.
fn mirror_start(
    rim: &[VertexId],
    x: &[DVec3],
    c: DVec2,
    m: &crate::topology::mirror::Mirror,
) -> Vec<VertexId> {
    let sense = if m.side(c) < -crate::topology::mirror::SAME_POINT_M { -1.0 } else { 1.0 };
    let turn = |v: &VertexId| {
        let d = x[v.index()].truncate() - c;
        let local = DVec2::new(d.dot(m.direction), sense * d.dot(m.normal()));
        let a = crate::geom::det::to_angle(local);
        // Angles a hair below zero (a node on the axis, rounded) count as zero.
        if a < -1e-9 {
            a + std::f64::consts::TAU
        } else {
            a.max(0.0)
        }
    };
    let start =
        (0..rim.len()).min_by(|a, b| turn(&rim[*a]).total_cmp(&turn(&rim[*b]))).unwrap_or(0);
    rim[start..].iter().chain(&rim[..start]).copied().collect()
}

/// Mean edge length.
pub fn mean_edge(mesh: &Mesh, x: &[DVec3]) -> f64 {
    let sum: f64 = mesh
        .edges()
        .map(|e| {
            let [a, b] = mesh.edge_vertices(e);
            x[a.index()].distance(x[b.index()])
        })
        .sum();
    sum / mesh.edge_count().max(1) as f64
}
