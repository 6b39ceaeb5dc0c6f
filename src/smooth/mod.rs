//! Step 8 of the paper: redistribute the nodes on the already fixed form so element sizes
//! are even and odd-valence nodes do not show, by modified Optimal Delaunay Triangulation
//! smoothing (Chen and Xu 2004, "Optimal Delaunay triangulations", J. Comput. Math. 22(2);
//! Chen 2007), with Laplacian smoothing for comparison.
//!
//! ODT moves each vertex towards the area-weighted mean of its incident triangles'
//! circumcentres, m = sum |t| c_t / sum |t|, by v* = v + gamma (m - v) (the paper's
//! pseudo-code). Laplacian uses the mean of the one-ring instead, which pulls nodes towards
//! low-valence vertices and away from high-valence ones (the valence sensitivity the paper
//! reports). Topology is never changed: the frame's valences are a design decision.
//!
//! On a curved surface the move is taken in the tangent plane and the vertex is then
//! projected onto the reference form (the surface before smoothing, its triangles in a
//! uniform grid), so the shape does not drift. Vertices on a constraint curve slide along it;
//! fixed vertices stay; axis locks zero components of the move.
//!
//! A sweep is a Jacobi sweep: every target is taken from the previous sweep's positions
//! (each face's cross product, area and circumcentre computed once per sweep), so the result
//! does not depend on the vertex order and a mirror-symmetric mesh stays symmetric. A move
//! that would flip or collapse one of the vertex's triangles is halved up to four times,
//! then refused; a move that, with its neighbours' moves, would invert a face is undone.

use std::cell::Cell;

use glam::DVec3;
use serde::{Deserialize, Serialize};

use crate::geom::grid::BoxGrid;
use crate::geom::{
    circumcentre, closest_on_segment, closest_on_triangle, fmax, fmin, point_bound2, widened2,
    Plane,
};
use crate::mesh::{FaceId, Mesh, VertexId};

/// The smoothing rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Optimal Delaunay triangulation: area-weighted mean of incident circumcentres.
    Odt,
    /// Uniform Laplacian: mean of the one-ring.
    Laplacian,
}

/// Smoothing settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SmoothSettings {
    /// The rule.
    pub method: Method,
    /// Fraction gamma of the move applied per sweep (0, 1].
    pub gamma: f64,
    /// Stop when the largest move of a sweep is below this (m).
    pub tolerance: f64,
    /// Sweep cap.
    pub max_iterations: usize,
}

impl Default for SmoothSettings {
    fn default() -> Self {
        Self { method: Method::Odt, gamma: 0.5, tolerance: 1e-6, max_iterations: 100 }
    }
}

/// How a vertex may move.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Along the reference surface.
    Free,
    /// Not at all.
    Fixed,
    /// Along constraint curve `curve` (index into [`Constraints::curves`]).
    Curve(u32),
    /// On constraint mesh `mesh` (index into [`Constraints::meshes`]), moving in its
    /// tangent plane and projected onto it.
    Mesh(u32),
    /// In its horizontal plane (z kept), nothing projected: a flat mesh is its own
    /// reference (step 1's coarse plan).
    Plane,
}

/// Per-vertex constraints (paper, steps 1-2 of its pseudo-code).
#[derive(Clone, Debug, PartialEq)]
pub struct Constraints {
    /// How each vertex moves.
    pub kind: Vec<Kind>,
    /// Per-vertex x, y, z movement locks.
    pub locks: Vec<[bool; 3]>,
    /// Constraint curves (open polylines; repeat the first point to close one).
    pub curves: Vec<Vec<DVec3>>,
    /// Constraint meshes (triangle soups), e.g. a standardised part's surface.
    pub meshes: Vec<Vec<[DVec3; 3]>>,
}

impl Constraints {
    /// Everything free.
    pub fn free(n: usize) -> Self {
        Self {
            kind: vec![Kind::Free; n],
            locks: vec![[false; 3]; n],
            curves: Vec::new(),
            meshes: Vec::new(),
        }
    }

    /// The default for a surface with boundary: boundary vertices slide along their own
    /// boundary loop (as a closed polyline), corners sharper than `corner_deg` (turning
    /// angle) are fixed; or, with `fix_boundary`, every boundary vertex is fixed.
    pub fn boundary(mesh: &Mesh, positions: &[DVec3], fix_boundary: bool, corner_deg: f64) -> Self {
        let mut c = Self::free(mesh.vertex_count());
        for lp in mesh.boundary_loops() {
            if fix_boundary {
                for v in lp {
                    c.kind[v.index()] = Kind::Fixed;
                }
                continue;
            }
            let curve = c.curves.len() as u32;
            let mut pts: Vec<DVec3> = lp.iter().map(|v| positions[v.index()]).collect();
            pts.push(pts[0]);
            c.curves.push(pts);
            let n = lp.len();
            for (k, v) in lp.iter().enumerate() {
                let (prev, here, next) = (
                    positions[lp[(k + n - 1) % n].index()],
                    positions[v.index()],
                    positions[lp[(k + 1) % n].index()],
                );
                let turn = crate::geom::det::angle_between(here - prev, next - here).to_degrees();
                c.kind[v.index()] =
                    if turn > corner_deg { Kind::Fixed } else { Kind::Curve(curve) };
            }
        }
        c
    }

    /// Vertices on the mirror axis that are free, in the plane or slide on a mesh slide along
    /// the axis instead, on the polylines of edges lying on it: a free vertex in a symmetric
    /// valley would otherwise project onto either side's face and leave the axis.
    pub fn slide_on_axis(
        &mut self,
        mesh: &Mesh,
        positions: &[DVec3],
        axis: &crate::topology::mirror::Mirror,
    ) {
        use crate::topology::mirror::SAME_POINT_M;
        let on = |v: VertexId| axis.side(positions[v.index()].truncate()).abs() <= SAME_POINT_M;
        let mut next: std::collections::HashMap<VertexId, Vec<VertexId>> = Default::default();
        for e in mesh.edges() {
            let [a, b] = mesh.edge_vertices(e);
            if on(a) && on(b) {
                next.entry(a).or_default().push(b);
                next.entry(b).or_default().push(a);
            }
        }
        let mut starts: Vec<VertexId> = next.keys().copied().collect();
        // Open chains from an end, then whatever is left (closed loops).
        starts.sort_by_key(|v| (next[v].len() != 1, v.index()));
        let mut seen = std::collections::HashSet::new();
        for s in starts {
            if seen.contains(&s) {
                continue;
            }
            let mut chain = vec![s];
            seen.insert(s);
            while let Some(&u) = next[chain.last().unwrap()].iter().find(|u| !seen.contains(*u)) {
                seen.insert(u);
                chain.push(u);
            }
            let curve = self.curves.len() as u32;
            self.curves.push(chain.iter().map(|v| positions[v.index()]).collect());
            for v in chain {
                if matches!(self.kind[v.index()], Kind::Free | Kind::Mesh(_) | Kind::Plane) {
                    self.kind[v.index()] = Kind::Curve(curve);
                }
            }
        }
    }

    /// Assigns constraints by proximity to constraint geometry (paper, step 1): vertices
    /// within `tol` of a point are fixed, else within `tol` of a curve slide on it, else
    /// within `tol` of a constraint mesh slide on that.
    pub fn by_proximity(
        positions: &[DVec3],
        points: &[DVec3],
        curves: Vec<Vec<DVec3>>,
        meshes: Vec<Vec<[DVec3; 3]>>,
        tol: f64,
    ) -> Self {
        let mut c = Self::free(positions.len());
        for (i, p) in positions.iter().enumerate() {
            if points.iter().any(|q| q.distance(*p) <= tol) {
                c.kind[i] = Kind::Fixed;
            } else if let Some(k) = curves.iter().position(|cv| {
                cv.windows(2).any(|w| closest_on_segment(*p, w[0], w[1]).distance(*p) <= tol)
            }) {
                c.kind[i] = Kind::Curve(k as u32);
            } else if let Some(k) = meshes
                .iter()
                .position(|m| m.iter().any(|t| closest_on_triangle(*p, *t).distance(*p) <= tol))
            {
                c.kind[i] = Kind::Mesh(k as u32);
            }
        }
        c.curves = curves;
        c.meshes = meshes;
        c
    }
}

/// Why smoothing cannot start.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SmoothError {
    /// Sizes disagree.
    #[error("{field} has {got} entries, expected {expected}")]
    Length {
        /// Field.
        field: &'static str,
        /// Given.
        got: usize,
        /// Expected.
        expected: usize,
    },
    /// A setting is out of range.
    #[error("{0} is out of range: {1}")]
    Setting(&'static str, &'static str),
    /// A mesh constraint refers to a missing or empty mesh.
    #[error("vertex {vertex} slides on constraint mesh {mesh}, which is missing or empty")]
    BadMesh {
        /// The vertex.
        vertex: usize,
        /// The mesh.
        mesh: u32,
    },
    /// A curve constraint refers to a missing or degenerate curve.
    #[error(
        "vertex {vertex} slides on curve {curve}, which is missing or has fewer than two points"
    )]
    BadCurve {
        /// The vertex.
        vertex: usize,
        /// The curve.
        curve: u32,
    },
    /// A position is NaN or infinite.
    #[error("vertex {0} has a non-finite position")]
    NonFinite(usize),
}

/// Progress of one sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct SmoothProgress {
    /// Sweeps done.
    pub iteration: usize,
    /// Largest move of the last sweep (m).
    pub max_move: f64,
    /// Mean move of the last sweep (m).
    pub mean_move: f64,
    /// Moves shortened or refused by the inversion guard in the last sweep.
    pub guarded: usize,
    /// Whether the largest move fell below the tolerance.
    pub converged: bool,
}

/// The reference form vertices are projected back onto: its triangles, in a uniform grid.
pub struct ReferenceSurface {
    grid: BoxGrid,
    triangles: Vec<[DVec3; 3]>,
    /// The triangles' planes, for the searches' lower bounds ([`crate::geom::point_bound2`]).
    planes: Vec<Option<Plane>>,
}

/// No hint yet (see [`ReferenceSurface::project_hinted`]).
pub(crate) const NO_HINT: u32 = u32::MAX;

/// A triangle found nearest to a point.
#[derive(Clone, Copy)]
struct Found {
    /// The squared distance.
    d2: f64,
    /// The triangle's index.
    t: u32,
    /// Its closest point.
    q: DVec3,
}

impl ReferenceSurface {
    /// Indexes the triangles of a mesh at the given positions.
    pub fn new(mesh: &Mesh, positions: &[DVec3]) -> Self {
        Self::from_triangles(
            mesh.faces().map(|f| mesh.face_vertices(f).map(|v| positions[v.index()])).collect(),
        )
    }

    /// Indexes a triangle soup.
    pub fn from_triangles(triangles: Vec<[DVec3; 3]>) -> Self {
        let planes = triangles.iter().map(|t| Plane::of(*t)).collect();
        Self { grid: BoxGrid::of_triangles(&triangles), triangles, planes }
    }

    /// The triangle nearest to `p` among those whose boxes meet the ball of squared radius
    /// `reach2` around it: its squared distance, index and closest point; on a tie the
    /// lowest-numbered. A triangle whose box or plane lies farther than the nearest so far
    /// (or than the reach), by more than rounding, can neither be nearer nor tie and is not
    /// measured. `seed`, a triangle already measured (its figures as this returns them), is
    /// not measured again: the walk would meet it (the ball holds its closest point) and
    /// find the same figures.
    fn nearest_within(&self, p: DVec3, reach2: f64, seed: Option<Found>) -> Option<Found> {
        let r = DVec3::splat(reach2.sqrt() * (1.0 + 1e-9) + 1e-12);
        let skip = seed.map_or(NO_HINT, |s| s.t);
        let mut best = seed.filter(|s| s.d2 <= reach2);
        self.grid.each_near(p - r, p + r, |t, bbox| {
            let below = best.map_or(reach2, |b| b.d2);
            if t == skip || point_bound2(bbox, self.planes[t as usize], p) > widened2(below) {
                return;
            }
            let q = closest_on_triangle(p, self.triangles[t as usize]);
            let d2 = q.distance_squared(p);
            if d2 <= reach2 && best.is_none_or(|b| (d2, t) < (b.d2, b.t)) {
                best = Some(Found { d2, t, q });
            }
        });
        best
    }

    /// Triangle `t` measured from `p`, as [`Self::nearest_within`] gives it (a seed).
    fn measured(&self, p: DVec3, t: u32) -> Option<Found> {
        let q = closest_on_triangle(p, *self.triangles.get(t as usize)?);
        Some(Found { d2: q.distance_squared(p), t, q })
    }

    /// The nearest triangle to `p` (the lowest-numbered on a tie): balls of doubling radius
    /// until one holds a triangle, or covers them all; the answer is the same whatever the
    /// first radius. The first is an eighth of a cell past the grid's box: the points asked
    /// lie on or near the surface (the multigrid's transfers, a lost hint), and a ball a
    /// cell wide measured about eight times as many triangles as they need (on the
    /// airport's full level the transfers' searches took 1.97 G instructions so, 0.26 G
    /// at an eighth, with an R*-tree's nearest vertex for a hint 0.45 G).
    fn nearest(&self, p: DVec3) -> Option<Found> {
        let [lo, hi] = self.grid.bounds()?;
        let outside = (lo - p).max(p - hi).max(DVec3::ZERO).length();
        let all = outside + (hi - lo).length();
        let mut r = outside + 0.125 * self.grid.cell_size();
        loop {
            if let Some(found) = self.nearest_within(p, r * r, None) {
                return Some(found);
            }
            if r > all {
                return None;
            }
            r *= 2.0;
        }
    }

    /// The nearest triangle to `p` through a `hint` (a triangle index): the triangles
    /// within the hint's distance, the hint measured once; else [`Self::nearest`].
    fn nearest_hinted(&self, p: DVec3, hint: u32) -> Option<Found> {
        let seed = self.measured(p, hint);
        seed.and_then(|s| self.nearest_within(p, widened2(s.d2), Some(s)))
            .or_else(|| self.nearest(p))
    }

    /// [`Self::nearest_point`] through `hint`, the triangle found for a point near `p`
    /// (`NO_HINT` for none; updated to the one found): the same answer, the nearest of all,
    /// searched within the hint's distance when that is under a cell (consecutive points
    /// of a ring lie an edge apart), else from scratch.
    pub(crate) fn nearest_point_near(&self, p: DVec3, hint: &Cell<u32>) -> Option<(u32, DVec3)> {
        let seed = self.measured(p, hint.get()).filter(|s| s.d2 < self.grid.cell_size().powi(2));
        let found = seed
            .and_then(|s| self.nearest_within(p, widened2(s.d2), Some(s)))
            .or_else(|| self.nearest(p))?;
        hint.set(found.t);
        Some((found.t, found.q))
    }

    /// The index (in the mesh's face order) of the triangle nearest to `p`, the lowest-
    /// numbered on a tie, and the closest point of `p` on it; `None` without triangles.
    pub fn nearest_point(&self, p: DVec3) -> Option<(u32, DVec3)> {
        self.nearest(p).map(|b| (b.t, b.q))
    }

    /// The closest point of the reference surface to `p`.
    pub fn project(&self, p: DVec3) -> DVec3 {
        self.nearest(p).map_or(p, |b| b.q)
    }

    /// [`Self::project`] through `hint`, the triangle the last projection of this vertex
    /// found (updated here): only the triangles within the hint's distance are measured,
    /// and the nearest of them (the lowest-numbered on a tie) is the nearest of all.
    fn project_hinted(&self, p: DVec3, hint: &Cell<u32>) -> DVec3 {
        let Some(b) = self.nearest_hinted(p, hint.get()) else { return p };
        hint.set(b.t);
        b.q
    }

    /// The distance from `p` to the reference surface.
    pub fn distance(&self, p: DVec3) -> f64 {
        self.project(p).distance(p)
    }
}

/// The faces with a vertex that is not fixed: the faces a sweep reads.
fn movable_faces(mesh: &Mesh, constraints: &Constraints) -> Vec<FaceId> {
    let movable = |v: &VertexId| constraints.kind[v.index()] != Kind::Fixed;
    mesh.faces().filter(|&f| mesh.face_vertices(f).iter().any(movable)).collect()
}

/// Each vertex's first hint: for a free vertex, one of its own faces, which the reference
/// (the mesh as given) holds under the same index and on which the vertex lies, so its
/// first projection searches only as far as its first move (a vertex on a constraint
/// mesh, or without a face, starts without one).
fn first_hints(mesh: &Mesh, constraints: &Constraints) -> Vec<Cell<u32>> {
    mesh.vertices()
        .map(|v| {
            let free = constraints.kind[v.index()] == Kind::Free;
            let face = mesh.vertex_faces(v).next().filter(|_| free);
            Cell::new(face.map_or(NO_HINT, |f| f.0))
        })
        .collect()
}

/// The mesh's incidences as flat arrays for the sweeps: each face's corners and each
/// vertex's faces, in the mesh's own orders (`face_vertices`, `vertex_faces`), so a sweep
/// reads them in a row instead of walking half-edges (three walks per vertex per sweep)
/// and sums in the same order, to the same bits.
struct Incidence {
    corners: Vec<[u32; 3]>,
    /// Vertex v's faces are `faces[start[v]..start[v + 1]]`.
    start: Vec<u32>,
    faces: Vec<u32>,
}

impl Incidence {
    fn of(mesh: &Mesh) -> Self {
        let corners = mesh.triangles();
        let mut start = Vec::with_capacity(mesh.vertex_count() + 1);
        let mut faces = Vec::with_capacity(3 * mesh.face_count());
        start.push(0);
        for v in mesh.vertices() {
            faces.extend(mesh.vertex_faces(v).map(|f| f.0));
            start.push(faces.len() as u32);
        }
        Self { corners, start, faces }
    }

    /// The faces around vertex `v`.
    #[inline]
    fn faces_of(&self, v: usize) -> &[u32] {
        &self.faces[self.start[v] as usize..self.start[v + 1] as usize]
    }
}

/// A smoothing run: owns the positions; stepped from outside like the relaxation.
pub struct Smoother<'m> {
    mesh: &'m Mesh,
    incidence: Incidence,
    x: Vec<DVec3>,
    /// The sweep's new positions (a Jacobi sweep: every target is taken from `x`).
    next: Vec<DVec3>,
    /// Per vertex: its move in this sweep was refused (a face would invert).
    refused: Vec<bool>,
    reference: ReferenceSurface,
    constraint_meshes: Vec<ReferenceSurface>,
    /// Per vertex, the triangle its last projection found (see
    /// [`ReferenceSurface::project_hinted`]).
    hints: Vec<Cell<u32>>,
    /// The faces with a vertex that may move, and per face what a sweep reads of it at `x`
    /// (filled for those faces at the start of each sweep).
    active: Vec<FaceId>,
    terms: Vec<FaceTerms>,
    constraints: Constraints,
    settings: SmoothSettings,
    iteration: usize,
    last: SmoothProgress,
}

/// What a sweep reads of one face at the sweep's positions, computed once per sweep rather
/// than once per corner: the cross product of its edges (ab x ac, twice its area along its
/// normal) and, for ODT, its area and its area-weighted circumcentre |t| c_t.
#[derive(Clone, Copy, Debug, Default)]
struct FaceTerms {
    cross: DVec3,
    area: f64,
    weighted_centre: DVec3,
    /// [`shape_quality`] at the sweep's start.
    quality: f64,
}

/// A move may not take a triangle's [`shape_quality`] below the smaller of this and what
/// it had: ODT's circumcentres pull a vertex beside a thin triangle further into it, sweep
/// after sweep (on the airport at full level, 10 sweeps folded a pair of faces on the mirror
/// axis by 32 degrees, both neighbours of an axis node creeping towards the axis).
pub const MIN_SHAPE_QUALITY: f64 = 0.5;

/// 4 sqrt(3) area / (sum of squared edges): 1 for an equilateral triangle, 0 for a
/// degenerate one (from the cross product of two edges).
fn shape_quality(a: DVec3, b: DVec3, c: DVec3, cross: DVec3) -> f64 {
    let sum = a.distance_squared(b) + b.distance_squared(c) + c.distance_squared(a);
    if sum > 0.0 {
        2.0 * 3f64.sqrt() * cross.length() / sum
    } else {
        0.0
    }
}

impl FaceTerms {
    /// The terms of triangle (a, b, c). Guard: a near-degenerate triangle's circumcentre
    /// runs off to infinity; beyond twice its longest edge, its centroid stands in.
    fn of(a: DVec3, b: DVec3, c: DVec3, odt: bool) -> Self {
        let cross = (b - a).cross(c - a);
        let quality = shape_quality(a, b, c, cross);
        if !odt {
            return Self { cross, quality, ..Self::default() };
        }
        let area = 0.5 * cross.length();
        let longest = fmax(fmax(a.distance(b), b.distance(c)), c.distance(a));
        let centroid = (a + b + c) / 3.0;
        let cc = circumcentre(a, b, c)
            .filter(|o| o.distance(centroid) <= 2.0 * longest)
            .unwrap_or(centroid);
        Self { cross, area, weighted_centre: cc * area, quality }
    }
}

impl<'m> Smoother<'m> {
    /// Prepares smoothing of `mesh` at `positions`; the reference form is the mesh as given.
    pub fn new(
        mesh: &'m Mesh,
        positions: &[DVec3],
        constraints: Constraints,
        settings: &SmoothSettings,
    ) -> Result<Self, SmoothError> {
        let n = mesh.vertex_count();
        if positions.len() != n {
            return Err(SmoothError::Length {
                field: "positions",
                got: positions.len(),
                expected: n,
            });
        }
        if constraints.kind.len() != n || constraints.locks.len() != n {
            return Err(SmoothError::Length {
                field: "constraints",
                got: constraints.kind.len().min(constraints.locks.len()),
                expected: n,
            });
        }
        if let Some(i) = positions.iter().position(|p| !p.is_finite()) {
            return Err(SmoothError::NonFinite(i));
        }
        if !(settings.gamma > 0.0 && settings.gamma <= 1.0) {
            return Err(SmoothError::Setting("gamma", "in (0, 1]"));
        }
        if !(settings.tolerance >= 0.0) {
            return Err(SmoothError::Setting("tolerance", "non-negative"));
        }
        for (v, k) in constraints.kind.iter().enumerate() {
            match *k {
                Kind::Curve(c)
                    if constraints.curves.get(c as usize).is_none_or(|cv| cv.len() < 2) =>
                {
                    return Err(SmoothError::BadCurve { vertex: v, curve: c });
                }
                Kind::Mesh(m)
                    if constraints.meshes.get(m as usize).is_none_or(|t| t.is_empty()) =>
                {
                    return Err(SmoothError::BadMesh { vertex: v, mesh: m });
                }
                _ => {}
            }
        }
        let constraint_meshes = constraints
            .meshes
            .iter()
            .map(|t| ReferenceSurface::from_triangles(t.clone()))
            .collect();
        // The mesh's own form is the reference only of free vertices: without any (step 9
        // smooths the transition zones on M_s alone) it is not indexed.
        let reference = if constraints.kind.contains(&Kind::Free) {
            ReferenceSurface::new(mesh, positions)
        } else {
            ReferenceSurface::from_triangles(Vec::new())
        };
        Ok(Self {
            mesh,
            incidence: Incidence::of(mesh),
            x: positions.to_vec(),
            next: positions.to_vec(),
            refused: vec![false; n],
            reference,
            hints: first_hints(mesh, &constraints),
            active: movable_faces(mesh, &constraints),
            terms: vec![FaceTerms::default(); mesh.face_count()],
            constraint_meshes,
            constraints,
            settings: settings.clone(),
            iteration: 0,
            last: SmoothProgress {
                iteration: 0,
                max_move: f64::INFINITY,
                mean_move: f64::INFINITY,
                guarded: 0,
                converged: false,
            },
        })
    }

    /// Current positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.x
    }

    /// The reference form (empty when no vertex is free).
    pub fn reference(&self) -> &ReferenceSurface {
        &self.reference
    }

    /// The target point of vertex `v` under the rule, and its unit normal.
    fn target(&self, v: VertexId) -> Option<(DVec3, DVec3)> {
        let m = self.mesh;
        let p = self.x[v.index()];
        let mut normal = DVec3::ZERO;
        let mut acc = DVec3::ZERO;
        let mut weight = 0.0;
        for &f in self.incidence.faces_of(v.index()) {
            let t = &self.terms[f as usize];
            normal += t.cross;
            if self.settings.method == Method::Odt {
                acc += t.weighted_centre;
                weight += t.area;
            }
        }
        if self.settings.method == Method::Laplacian {
            for u in m.neighbors(v) {
                acc += self.x[u.index()];
                weight += 1.0;
            }
        }
        (weight > 0.0)
            .then(|| (acc / weight, normal.normalize_or(DVec3::Z)))
            .filter(|(t, _)| t.is_finite() && p.is_finite())
    }

    /// Whether placing `v` at `q` keeps every incident triangle oriented along `normal`
    /// with at least a small fraction of its current area, and its shape quality at least
    /// the smaller of [`MIN_SHAPE_QUALITY`] and what it had.
    fn keeps_orientation(&self, v: VertexId, q: DVec3) -> bool {
        let inc = &self.incidence;
        inc.faces_of(v.index()).iter().all(|&f| {
            let vs = inc.corners[f as usize];
            let [a, b, c] = vs.map(|u| if u == v.0 { q } else { self.x[u as usize] });
            let terms = &self.terms[f as usize];
            let (before, after) = (terms.cross, (b - a).cross(c - a));
            after.dot(before) > 0.05 * before.length_squared()
                && shape_quality(a, b, c, after) >= fmin(terms.quality, MIN_SHAPE_QUALITY)
        })
    }

    /// Projects a candidate position according to the vertex's constraint.
    fn constrain(&self, i: usize, p: DVec3, q: DVec3) -> DVec3 {
        let locks = self.constraints.locks[i];
        let mut q = q;
        for axis in 0..3 {
            if locks[axis] {
                q[axis] = p[axis];
            }
        }
        match self.constraints.kind[i] {
            Kind::Fixed => p,
            Kind::Free | Kind::Mesh(_) => {
                let surface = match self.constraints.kind[i] {
                    Kind::Mesh(m) => &self.constraint_meshes[m as usize],
                    _ => &self.reference,
                };
                // Keep the locked axes after projection too.
                let mut r = surface.project_hinted(q, &self.hints[i]);
                for axis in 0..3 {
                    if locks[axis] {
                        r[axis] = p[axis];
                    }
                }
                r
            }
            Kind::Plane => DVec3::new(q.x, q.y, p.z),
            Kind::Curve(c) => {
                let curve = &self.constraints.curves[c as usize];
                curve
                    .windows(2)
                    .map(|w| closest_on_segment(q, w[0], w[1]))
                    .min_by(|a, b| a.distance_squared(q).total_cmp(&b.distance_squared(q)))
                    .unwrap_or(p)
            }
        }
    }

    /// Vertex `v`'s new position in a sweep, and whether the inversion guard shortened or
    /// refused its move (`None` for a fixed vertex or one without a target).
    fn propose(&self, v: VertexId) -> Option<(DVec3, bool)> {
        let i = v.index();
        if self.constraints.kind[i] == Kind::Fixed {
            return None;
        }
        let (target, normal) = self.target(v)?;
        let p = self.x[i];
        let mut d = (target - p) * self.settings.gamma;
        if matches!(self.constraints.kind[i], Kind::Free | Kind::Mesh(_)) {
            d -= normal * d.dot(normal); // tangent plane
        }
        // Shorten a move that would flip or collapse a triangle; refuse it after four
        // halvings.
        for halvings in 0..5 {
            let q = self.constrain(i, p, p + d);
            if self.keeps_orientation(v, q) {
                return Some((q, halvings > 0));
            }
            d *= 0.5;
        }
        Some((p, true))
    }

    /// Whether every face around `v` keeps its orientation from `x` at `next` (neighbours
    /// that moved in the same sweep included).
    fn sweep_keeps_orientation(&self, v: VertexId) -> bool {
        let inc = &self.incidence;
        inc.faces_of(v.index()).iter().all(|&f| {
            let [a, b, c] = inc.corners[f as usize].map(|u| self.next[u as usize]);
            let before = self.terms[f as usize].cross;
            (b - a).cross(c - a).dot(before) > 0.0
        })
    }

    /// The active faces' terms at the current positions.
    fn fill_terms(&mut self) {
        let odt = self.settings.method == Method::Odt;
        for &f in &self.active {
            let [a, b, c] = self.incidence.corners[f.index()].map(|u| self.x[u as usize]);
            self.terms[f.index()] = FaceTerms::of(a, b, c, odt);
        }
    }

    /// Runs up to `n` sweeps (fewer when converged); returns the last sweep's progress.
    /// A sweep is a Jacobi sweep (each target from the previous sweep's positions), so the
    /// result does not depend on the vertex order and a mirror-symmetric mesh stays
    /// symmetric; a vertex whose move, together with its neighbours', would invert a face
    /// stays where it was.
    pub fn step(&mut self, n: usize) -> SmoothProgress {
        for _ in 0..n {
            if self.iteration >= self.settings.max_iterations || self.last.converged {
                break;
            }
            let (mut guarded, mut moved) = (0, 0usize);
            self.fill_terms();
            for v in self.mesh.vertices() {
                let i = v.index();
                self.next[i] = self.x[i];
                if let Some((q, shortened)) = self.propose(v) {
                    self.next[i] = q;
                    guarded += usize::from(shortened);
                    moved += 1;
                }
            }
            for v in self.mesh.vertices() {
                let i = v.index();
                self.refused[i] = self.next[i] != self.x[i] && !self.sweep_keeps_orientation(v);
            }
            let (mut max_move, mut sum_move) = (0.0f64, 0.0);
            for i in 0..self.x.len() {
                if self.refused[i] {
                    guarded += 1;
                    continue;
                }
                let step = self.next[i].distance(self.x[i]);
                max_move = crate::geom::fmax(max_move, step);
                sum_move += step;
                self.x[i] = self.next[i];
            }
            self.iteration += 1;
            self.last = SmoothProgress {
                iteration: self.iteration,
                max_move,
                mean_move: if moved > 0 { sum_move / moved as f64 } else { 0.0 },
                guarded,
                converged: max_move < self.settings.tolerance,
            };
        }
        self.last
    }
}

/// Smooths in one call: the CLI's path.
pub fn smooth(
    mesh: &Mesh,
    positions: &[DVec3],
    constraints: Constraints,
    settings: &SmoothSettings,
) -> Result<(Vec<DVec3>, SmoothProgress), SmoothError> {
    let mut s = Smoother::new(mesh, positions, constraints, settings)?;
    let p = s.step(settings.max_iterations);
    Ok((s.x, p))
}
