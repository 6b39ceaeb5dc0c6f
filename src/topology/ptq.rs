//! Primal triangle quadrisection (PTQ): a coarse constrained Delaunay triangulation of the
//! plan outline (spade), then `k` levels of splitting every triangle into four at its edge
//! midpoints (paper, "2D Topology"). New boundary vertices go on the true outline (on the
//! arc, not the chord). Interior vertices created by PTQ have valence 6, so odd-valence
//! vertices exist only where the coarse mesh has them.
//!
//! Counts per level: V' = V + E, E' = 2E + 3F, F' = 4F, hence after k levels
//! F_k = 4^k F, E_k = 2^k E + 3F 2^(k-1) (2^k - 1), V_k = V + (2^k - 1) E + F (4^k - 3 2^k + 2) /
//! 2.

use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use super::outline::{Boundary, Outline, OutlineError};
use super::Surface;
use crate::mesh::{FaceId, Mesh, MeshError, StableId, VertexId};

/// How the coarse plan mesh is seeded before PTQ refines it (paper, step 1: PTQ, with a
/// Voronoi alternative).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum PlanKind {
    /// A hexagonal lattice inside the outline (valence 6 away from it).
    #[default]
    Ptq,
    /// Rings of seeds around every funnel opening (the Voronoi cells of a column's rings,
    /// Williams 2001), the lattice beyond them.
    Voronoi,
}

/// The fewest nodes of a funnel's rim in the coarse plan (else one per coarse edge round
/// the rim). Six, the count a rim of 18 m radius takes at the airport's 33 m lattice: at
/// eight (14 m apart in a lattice that settles at 25 m) every rim node had to fill 225
/// degrees with triangles reaching a lattice edge away, the plan swirled around each rim
/// and the roof within two rim radii deviated from 60 degrees by 13 on average; at six the
/// full level's rim has 48 nodes, which its hoops keep to the foot without a halving
/// (`shape::torso::FUNNEL_FOOT_NODES`), so a funnel has no hoop transition.
pub const MIN_RIM_NODES: usize = 6;

/// The coarse plan's node count round a funnel rim of radius `r` at coarse edge `h`: one
/// per edge length of circumference, at least [`MIN_RIM_NODES`].
pub fn rim_nodes(r: f64, h: f64) -> usize {
    ((std::f64::consts::TAU * r / h).round() as usize).max(MIN_RIM_NODES)
}

/// The outline's sample spacing allowed, as a fraction of the coarse edge.
pub const OUTLINE_SPACING_RANGE: std::ops::RangeInclusive<f64> = 0.5..=1.0;

/// Settings of the plan topology.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanSettings {
    /// Target edge length of the coarse mesh (m).
    pub coarse_edge: f64,
    /// Number of PTQ levels k.
    pub levels: u32,
    /// Minimum angle the coarse refinement aims for (degrees, at most 30).
    pub min_angle_deg: f64,
    /// How the coarse mesh is seeded.
    pub kind: PlanKind,
    /// The outline's sample spacing, a fraction of `coarse_edge` (see
    /// `scenario::TopologySettings::outline_spacing`).
    pub outline_spacing: f64,
}

impl Default for PlanSettings {
    fn default() -> Self {
        Self {
            coarse_edge: 10.0,
            levels: 2,
            min_angle_deg: 20.0,
            kind: PlanKind::Ptq,
            outline_spacing: 1.0,
        }
    }
}

/// Why a plan topology cannot be built; names the field or element.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TopologyError {
    /// The outline is invalid.
    #[error("outline: {0}")]
    Outline(#[from] OutlineError),
    /// The triangulation is not a valid mesh (a bug if it happens).
    #[error("mesh: {0}")]
    Mesh(#[from] MeshError),
    /// A setting is out of range.
    #[error("{field} = {value} is out of range: {why}")]
    Setting {
        /// The setting's name.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        why: &'static str,
    },
    /// A column centre lies outside the outline.
    #[error("column {0} at ({1}, {2}) lies outside the outline or within one seed spacing of it")]
    ColumnOutside(usize, f64, f64),
    /// The plan is not symmetric about the mirror axis it was built with.
    #[error("not mirror-symmetric: {0}")]
    Asymmetric(String),
    /// spade refused an input point.
    #[error("triangulation failed: {0}")]
    Triangulation(String),
}

/// How one PTQ level relates to the level below: fine vertex `i < coarse_vertices` is coarse
/// vertex `i`; fine vertex `coarse_vertices + e` is the midpoint of coarse edge `e`, whose
/// ends are `edge_parents[e]`; fine face `f` lies in coarse face `face_parents[f]`.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelRecord {
    /// Vertex count of the coarser level.
    pub coarse_vertices: usize,
    /// Coarse edge end vertices, indexed by coarse edge.
    pub edge_parents: Vec<[VertexId; 2]>,
    /// Coarse face of each fine face.
    pub face_parents: Vec<FaceId>,
}

impl LevelRecord {
    /// Carries per-vertex values from the coarse level to this one (linear interpolation
    /// along coarse edges): the prolongation used to solve coarse-to-fine.
    pub fn prolong<T>(&self, coarse: &[T]) -> Vec<T>
    where
        T: Copy + std::ops::Add<Output = T> + std::ops::Mul<f64, Output = T>,
    {
        let mut out = Vec::with_capacity(self.coarse_vertices + self.edge_parents.len());
        out.extend_from_slice(&coarse[..self.coarse_vertices]);
        out.extend(
            self.edge_parents.iter().map(|&[a, b]| (coarse[a.index()] + coarse[b.index()]) * 0.5),
        );
        out
    }
}

/// A level's `boundary_param` and `hole_of` (see [`Plan`]).
type LevelMarks = (Vec<Option<f64>>, Vec<Option<u32>>);

/// A plan mesh with its boundary parametrisation and subdivision hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// Every level, coarsest first; the last is the result.
    pub levels: Vec<Surface>,
    /// Records between consecutive levels (`records[i]` maps level i to level i + 1).
    pub records: Vec<LevelRecord>,
    /// For each vertex of the finest level: its global outline parameter if on the boundary.
    pub boundary_param: Vec<Option<f64>>,
    /// The validated outline.
    pub boundary: Boundary,
    /// Circular holes (plan centre, radius), e.g. funnel openings.
    pub holes: Vec<(DVec2, f64)>,
    /// For each vertex of the finest level: the hole whose rim it lies on.
    pub hole_of: Vec<Option<u32>>,
    /// `boundary_param` and `hole_of` of each level below the finest, for [`Plan::coarser`].
    below: Vec<LevelMarks>,
}

impl Plan {
    /// The finest level.
    pub fn surface(&self) -> &Surface {
        self.levels.last().expect("a plan has at least one level")
    }

    /// The same plan `k` PTQ levels coarser (at least the coarse mesh): what [`ptq_mirrored`]
    /// builds with `k` levels fewer, since every level is the one before quadrisected and
    /// evened out (`even::even_level`, which does not look at the levels to come), so
    /// this plan's first levels.
    pub fn coarser(&self, k: u32) -> Plan {
        let n = self.records.len().saturating_sub(k as usize);
        let (boundary_param, hole_of) = match self.below.get(n) {
            Some(level) => level.clone(),
            None => (self.boundary_param.clone(), self.hole_of.clone()),
        };
        Plan {
            levels: self.levels[..=n].to_vec(),
            records: self.records[..n].to_vec(),
            boundary_param,
            boundary: self.boundary.clone(),
            holes: self.holes.clone(),
            hole_of,
            below: self.below[..n].to_vec(),
        }
    }
}

/// Builds the plan topology by PTQ.
pub fn ptq(outline: &Outline, settings: &PlanSettings) -> Result<Plan, TopologyError> {
    ptq_with_holes(outline, &[], settings)
}

/// Builds the plan topology by PTQ with circular holes (centre, radius), each at least one
/// coarse edge inside the outline and apart. Hole rims are sampled with
/// max(8, round(2 pi r / h)) coarse vertices; PTQ midpoints on a rim go onto the circle,
/// so after k levels a rim has 2^k times as many vertices (the funnels' hoops).
pub fn ptq_with_holes(
    outline: &Outline,
    holes: &[(DVec2, f64)],
    settings: &PlanSettings,
) -> Result<Plan, TopologyError> {
    ptq_mirrored(outline, holes, settings, None)
}

/// [`ptq_with_holes`], mirror-symmetric about `mirror` when given: the coarse mesh is one
/// half's, mirrored (see [`super::mirror`]), so every level is symmetric up to rounding.
/// The outline and the holes must be symmetric.
pub fn ptq_mirrored(
    outline: &Outline,
    holes: &[(DVec2, f64)],
    settings: &PlanSettings,
    mirror: Option<&super::mirror::Mirror>,
) -> Result<Plan, TopologyError> {
    check_settings(settings)?;
    let boundary = outline.validate()?;
    // A regular coarse mesh: a hexagonal lattice of seeds inside (valence 6 away from the
    // outline), the sampled outline as constraints, then refinement where the two meet.
    let h = settings.coarse_edge;
    let region = super::region::Region::new(&boundary);
    for (i, (c, r)) in holes.iter().enumerate() {
        if !r.is_finite() || *r <= 0.0 || !region.clear(*c, r + 0.5 * h) {
            return Err(TopologyError::ColumnOutside(i, c.x, c.y));
        }
    }
    let (coarse, params, hole_of) = match mirror {
        Some(m) => super::mirror::coarse_mesh(&boundary, holes, m, settings)?,
        None => {
            let seeds = match settings.kind {
                PlanKind::Ptq => {
                    let clear = |p: DVec2| holes.iter().all(|(c, r)| p.distance(*c) > r + 0.6 * h);
                    region.hex_lattice(h, 0.6 * h, clear)
                }
                PlanKind::Voronoi => {
                    let rings = super::voronoi::FunnelRings::new(&region, holes, h);
                    let mut seeds = rings.points.clone();
                    seeds.extend(region.hex_lattice(h, 0.6 * h, |p| rings.clear(p)));
                    seeds
                }
            };
            let outline_h = settings.outline_spacing * h;
            let (mut s, params, hole_of) = coarse_mesh_with_holes(
                &boundary,
                holes,
                (h, outline_h),
                &seeds,
                Some(settings.min_angle_deg),
            )?;
            if settings.kind == PlanKind::Ptq {
                super::spread::spread_surface(&mut s, h)?;
            }
            let pinned = |v: usize| params[v].is_some() || hole_of[v].is_some();
            super::even::even_out(&s.mesh, &mut s.positions, pinned, None, h)?;
            (s, params, hole_of)
        }
    };
    let mut plan =
        subdivide_levels_with_holes(coarse, params, hole_of, boundary, holes, settings.levels)?;
    plan.holes = holes.to_vec();
    Ok(plan)
}

pub(crate) fn check_settings(s: &PlanSettings) -> Result<(), TopologyError> {
    if !(s.coarse_edge.is_finite() && s.coarse_edge > 0.0) {
        return Err(TopologyError::Setting {
            field: "coarse_edge",
            value: s.coarse_edge,
            why: "a positive length",
        });
    }
    if s.levels > 8 {
        return Err(TopologyError::Setting {
            field: "levels",
            value: s.levels as f64,
            why: "0 to 8",
        });
    }
    if !(OUTLINE_SPACING_RANGE.contains(&s.outline_spacing)) {
        return Err(TopologyError::Setting {
            field: "outline_spacing",
            value: s.outline_spacing,
            why: "0.5 to 1 (a fraction of coarse_edge)",
        });
    }
    if !(s.min_angle_deg >= 0.0 && s.min_angle_deg <= 30.0) {
        return Err(TopologyError::Setting {
            field: "min_angle_deg",
            value: s.min_angle_deg,
            why: "0 to 30 degrees",
        });
    }
    Ok(())
}

pub(crate) fn subdivide_levels(
    coarse: Surface,
    params: Vec<Option<f64>>,
    boundary: Boundary,
    levels: u32,
) -> Result<Plan, TopologyError> {
    let n = coarse.positions.len();
    subdivide_levels_with_holes(coarse, params, vec![None; n], boundary, &[], levels)
}

fn subdivide_levels_with_holes(
    coarse: Surface,
    mut params: Vec<Option<f64>>,
    mut hole_of: Vec<Option<u32>>,
    boundary: Boundary,
    holes: &[(DVec2, f64)],
    levels: u32,
) -> Result<Plan, TopologyError> {
    let mut below = Vec::new();
    let mut plan_levels = vec![coarse];
    let mut records = Vec::new();
    for _ in 0..levels {
        let (mut fine, fine_params, fine_holes, record) =
            subdivide_with_holes(plan_levels.last().unwrap(), &params, &boundary, holes, &hole_of)?;
        let pinned = |v: usize| fine_params[v].is_some() || fine_holes[v].is_some();
        super::even::even_level(&fine.mesh, &mut fine.positions, pinned);
        plan_levels.push(fine);
        records.push(record);
        below.push((
            std::mem::replace(&mut params, fine_params),
            std::mem::replace(&mut hole_of, fine_holes),
        ));
    }
    Ok(Plan {
        levels: plan_levels,
        records,
        boundary_param: params,
        boundary,
        holes: holes.to_vec(),
        hole_of,
        below,
    })
}

/// A constrained Delaunay triangulation of the outline sampled at spacing `h`, plus
/// `seeds` inside, optionally refined to `min_angle` degrees and triangles of about
/// edge `h`. Returns the surface and each vertex's outline parameter.
pub(crate) fn coarse_mesh(
    boundary: &Boundary,
    h: f64,
    seeds: &[DVec2],
    min_angle: Option<f64>,
) -> Result<(Surface, Vec<Option<f64>>), TopologyError> {
    coarse_mesh_with_holes(boundary, &[], (h, h), seeds, min_angle).map(|(s, p, _)| (s, p))
}

pub(super) type Cdt = ConstrainedDelaunayTriangulation<Point2<f64>>;
type Handle = spade::handles::FixedVertexHandle;

pub(super) fn insert(cdt: &mut Cdt, p: DVec2) -> Result<Handle, TopologyError> {
    cdt.insert(Point2::new(p.x, p.y)).map_err(|e| TopologyError::Triangulation(format!("{e:?}")))
}

/// A closed constraint loop through `points`; returns their handles.
fn constraint_loop(cdt: &mut Cdt, points: &[DVec2]) -> Result<Vec<Handle>, TopologyError> {
    let handles = points.iter().map(|p| insert(cdt, *p)).collect::<Result<Vec<_>, _>>()?;
    for i in 0..handles.len() {
        let (a, b) = (handles[i], handles[(i + 1) % handles.len()]);
        if a != b {
            cdt.add_constraint(a, b);
        }
    }
    Ok(handles)
}

#[allow(clippy::type_complexity)]
fn coarse_mesh_with_holes(
    boundary: &Boundary,
    holes: &[(DVec2, f64)],
    (h, outline_h): (f64, f64),
    seeds: &[DVec2],
    min_angle: Option<f64>,
) -> Result<(Surface, Vec<Option<f64>>, Vec<Option<u32>>), TopologyError> {
    let mut cdt = Cdt::new();
    let samples = boundary.sample(outline_h);
    let outline: Vec<DVec2> = samples.iter().map(|(p, _)| *p).collect();
    let handles = constraint_loop(&mut cdt, &outline)?;
    // Hole rims: constraint loops; spade's outer-face exclusion counts constraint
    // crossings, so the discs inside them are excluded like the outside.
    let mut rim_handles = Vec::new();
    for (k, (c, r)) in holes.iter().enumerate() {
        let n = rim_nodes(*r, h);
        let rim: Vec<DVec2> = (0..n)
            .map(|i| {
                *c + crate::geom::det::from_angle(std::f64::consts::TAU * i as f64 / n as f64) * *r
            })
            .collect();
        let loop_handles = constraint_loop(&mut cdt, &rim)?;
        rim_handles.extend(loop_handles.into_iter().map(|hd| (hd, k as u32)));
    }
    for p in seeds {
        insert(&mut cdt, *p)?;
    }
    let outer = refine(&mut cdt, h, min_angle);
    let (positions, tris, new_index) = inner_mesh(&cdt, &outer);
    let mut param_of = vec![None; positions.len()];
    for (handle, (_, g)) in handles.iter().zip(&samples) {
        let k = new_index[handle.index()];
        if k != u32::MAX {
            param_of[k as usize] = Some(*g);
        }
    }
    let mut hole_of = vec![None; positions.len()];
    for (handle, k) in &rim_handles {
        let i = new_index[handle.index()];
        if i != u32::MAX {
            hole_of[i as usize] = Some(*k);
        }
    }
    Ok((Surface::new(positions, &tris)?, param_of, hole_of))
}

/// Refines the triangulation (Ruppert-style, spade) to `min_angle` and faces of about edge
/// `h`, or not at all without a minimum angle; returns the faces outside the outline.
pub(super) fn refine(
    cdt: &mut Cdt,
    h: f64,
    min_angle: Option<f64>,
) -> std::collections::HashSet<usize> {
    let params = spade::RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_angle_limit(spade::AngleLimit::from_deg(min_angle.unwrap_or(0.0)));
    let params = if min_angle.is_some() {
        params
            .with_max_allowed_area(0.5 * 3f64.sqrt() / 4.0 * h * h * 2.0)
            .with_max_additional_vertices(5_000_000)
    } else {
        params.with_max_additional_vertices(0)
    };
    cdt.refine(params).excluded_faces.iter().map(|f| f.index()).collect()
}

/// The inner faces (not in `outer`) with their vertices numbered in spade's deterministic
/// order: positions, triangles and each spade vertex's new index (u32::MAX if unused).
fn inner_mesh(
    cdt: &Cdt,
    outer: &std::collections::HashSet<usize>,
) -> (Vec<DVec3>, Vec<[u32; 3]>, Vec<u32>) {
    let mut faces: Vec<[usize; 3]> = cdt
        .inner_faces()
        .filter(|f| !outer.contains(&f.fix().index()))
        .map(|f| f.vertices().map(|v| v.fix().index()))
        .collect();
    faces.sort_unstable();
    let mut used: Vec<usize> = faces.iter().flatten().copied().collect();
    used.sort_unstable();
    used.dedup();
    let mut new_index = vec![u32::MAX; cdt.num_vertices()];
    let mut positions = Vec::with_capacity(used.len());
    for (k, &v) in used.iter().enumerate() {
        new_index[v] = k as u32;
        let p = cdt.vertex(Handle::from_index(v)).position();
        positions.push(DVec3::new(p.x, p.y, 0.0));
    }
    let tris = faces.iter().map(|t| t.map(|v| new_index[v])).collect();
    (positions, tris, new_index)
}

/// One PTQ level. Old vertices keep their indices and stable ids; the midpoint of edge `e`
/// becomes vertex `V + e` with a new stable id; boundary midpoints are placed on the outline.
pub fn subdivide(
    s: &Surface,
    params: &[Option<f64>],
    boundary: &Boundary,
) -> Result<(Surface, Vec<Option<f64>>, LevelRecord), TopologyError> {
    let none = vec![None; s.positions.len()];
    subdivide_with_holes(s, params, boundary, &[], &none).map(|(a, b, _, d)| (a, b, d))
}

/// [`subdivide`] with circular holes: midpoints of rim edges go radially onto their circle.
#[allow(clippy::type_complexity)]
pub fn subdivide_with_holes(
    s: &Surface,
    params: &[Option<f64>],
    boundary: &Boundary,
    holes: &[(DVec2, f64)],
    hole_of: &[Option<u32>],
) -> Result<(Surface, Vec<Option<f64>>, Vec<Option<u32>>, LevelRecord), TopologyError> {
    let m = &s.mesh;
    let mut fine_holes = hole_of.to_vec();
    let nv = m.vertex_count();
    let n_seg = boundary.segment_count() as f64;
    let mut positions = s.positions.clone();
    positions.reserve(m.edge_count());
    let mut fine_params = params.to_vec();
    let mut edge_parents = Vec::with_capacity(m.edge_count());
    for e in m.edges() {
        let [a, b] = m.edge_vertices(e);
        edge_parents.push([a, b]);
        let (pa, pb) = (s.positions[a.index()], s.positions[b.index()]);
        let mut p = 0.5 * (pa + pb);
        let mut param = None;
        let mut rim = None;
        if m.is_boundary_edge(e) {
            if let (Some(ka), Some(kb)) = (hole_of[a.index()], hole_of[b.index()]) {
                if ka == kb {
                    let (c, r) = holes[ka as usize];
                    let q = c + (p.truncate() - c).normalize() * r;
                    p = DVec3::new(q.x, q.y, p.z);
                    rim = Some(ka);
                }
            } else if let (Some(ga), Some(gb)) = (params[a.index()], params[b.index()]) {
                let d = (gb - ga).rem_euclid(n_seg);
                let mid = if d <= 0.5 * n_seg {
                    ga + 0.5 * d
                } else {
                    gb + 0.5 * (ga - gb).rem_euclid(n_seg)
                };
                let mid = mid.rem_euclid(n_seg);
                let q = boundary.point_at(mid);
                p = DVec3::new(q.x, q.y, p.z);
                param = Some(mid);
            }
        }
        positions.push(p);
        fine_params.push(param);
        fine_holes.push(rim);
    }
    let mid = |h: crate::mesh::HalfedgeId| (nv + h.edge().index()) as u32;
    let mut tris = Vec::with_capacity(4 * m.face_count());
    let mut face_parents = Vec::with_capacity(4 * m.face_count());
    for f in m.faces() {
        let [h0, h1, h2] = m.face_halfedges(f);
        let [a, b, c] = [m.tail(h0).0, m.tail(h1).0, m.tail(h2).0];
        let (mab, mbc, mca) = (mid(h0), mid(h1), mid(h2));
        tris.extend([[a, mab, mca], [mab, b, mbc], [mca, mbc, c], [mab, mbc, mca]]);
        face_parents.extend([f; 4]);
    }
    let mut v_uid = m.vertex_uids().to_vec();
    StableId::append_fresh(&mut v_uid, m.edge_count());
    let next_f = StableId::next_after(m.face_uids());
    let f_uid = (0..tris.len() as u64).map(|k| StableId(next_f + k)).collect();
    let mesh = Mesh::from_triangles_with_ids(positions.len(), &tris, v_uid, f_uid)?;
    Ok((
        Surface { mesh, positions },
        fine_params,
        fine_holes,
        LevelRecord { coarse_vertices: nv, edge_parents, face_parents },
    ))
}
