//! The half-edge triangle mesh every pipeline stage works on.
//!
//! Connectivity only: positions are a separate `Vec<DVec3>` indexed by [`VertexId`], so a
//! solver can own and mutate them while the connectivity is shared read-only
//! (geometry-central's split of `SurfaceMesh` and `VertexPositionGeometry`).
//!
//! Storage is flat arrays, no pointers. Half-edges come in pairs: the twin of `h` is `h ^ 1`
//! and its edge is `h >> 1`. Boundary half-edges have no face and are linked by `next`
//! around each boundary loop, so rotating around any manifold vertex is
//! `h -> twin(h).next`, with no special case at the boundary.

pub mod adjacency;
pub(crate) mod flips;
mod ids;
pub mod weld;

pub use ids::{BarId, EdgeId, FaceId, HalfedgeId, NodeId, StableId, VertexId};

/// Why a face list does not describe an oriented 2-manifold triangle mesh.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no faces.
    #[error("the mesh has no faces")]
    Empty,
    /// A face refers to a vertex that does not exist.
    #[error(
        "face {face} corner {corner} refers to vertex {index}, but there are only {count} vertices"
    )]
    IndexOutOfRange {
        /// The face.
        face: usize,
        /// Corner 0, 1 or 2.
        corner: usize,
        /// The bad vertex index.
        index: u32,
        /// How many vertices there are.
        count: usize,
    },
    /// A face uses the same vertex twice.
    #[error("face {face} uses vertex {vertex} twice (degenerate face)")]
    DegenerateFace {
        /// The face.
        face: usize,
        /// The repeated vertex.
        vertex: u32,
    },
    /// Two faces traverse the edge in the same direction: the mesh is inconsistently
    /// oriented there, or more than two faces meet at the edge.
    #[error(
        "faces {first} and {second} both use edge {a} -> {b} in the same direction \
        (inconsistent orientation or non-manifold edge)"
    )]
    InconsistentOrientation {
        /// The earlier face using the directed edge.
        first: usize,
        /// The later face using the directed edge.
        second: usize,
        /// Tail of the directed edge.
        a: u32,
        /// Head of the directed edge.
        b: u32,
    },
    /// More than one fan of faces meets at a vertex (a "bow tie").
    #[error("vertex {vertex} is non-manifold: several separate fans of faces meet there")]
    NonManifoldVertex {
        /// The vertex.
        vertex: u32,
    },
    /// A vertex belongs to no face.
    #[error("vertex {vertex} belongs to no face")]
    IsolatedVertex {
        /// The vertex.
        vertex: u32,
    },
    /// An internal link is broken (reported by [`Mesh::validate`]; a bug if it happens).
    #[error("half-edge {halfedge} is inconsistent: {what}")]
    Corrupt {
        /// The half-edge.
        halfedge: u32,
        /// Which invariant failed.
        what: &'static str,
    },
}

/// A manifold, consistently oriented triangle mesh (possibly with boundary).
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    he_next: Vec<HalfedgeId>,
    he_tail: Vec<VertexId>,
    he_face: Vec<FaceId>,
    v_out: Vec<HalfedgeId>,
    f_he: Vec<HalfedgeId>,
    v_uid: Vec<StableId>,
    f_uid: Vec<StableId>,
}

impl Mesh {
    /// Builds the half-edge structure from counter-clockwise triangles.
    ///
    /// Stable ids are the input indices (vertex `i` gets `StableId(i)`, likewise faces).
    pub fn from_triangles(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<Self, MeshError> {
        let v_uid = (0..vertex_count as u64).map(StableId).collect();
        let f_uid = (0..triangles.len() as u64).map(StableId).collect();
        Self::from_triangles_with_ids(vertex_count, triangles, v_uid, f_uid)
    }

    /// Like [`Mesh::from_triangles`], with given stable ids (one per vertex and per face).
    pub fn from_triangles_with_ids(
        vertex_count: usize,
        triangles: &[[u32; 3]],
        v_uid: Vec<StableId>,
        f_uid: Vec<StableId>,
    ) -> Result<Self, MeshError> {
        assert_eq!(v_uid.len(), vertex_count, "one stable id per vertex");
        assert_eq!(f_uid.len(), triangles.len(), "one stable id per face");
        check_triangles(vertex_count, triangles)?;
        let (mut he, f_he) = face_halfedges(triangles, vertex_count)?;
        let boundary_out = link_boundary(&mut he, vertex_count)?;
        let (v_out, out_count) = vertex_out(&he, &boundary_out)?;
        let Halfedges { next: he_next, tail: he_tail, face: he_face } = he;
        let mesh = Mesh { he_next, he_tail, he_face, v_out, f_he, v_uid, f_uid };
        // A vertex whose rotation does not reach all its outgoing half-edges has several fans.
        crate::tier::try_in_chunks(out_count.len(), |chunk| {
            for v in chunk {
                if mesh.outgoing(VertexId::new(v)).count() as u32 != out_count[v] {
                    return Err(MeshError::NonManifoldVertex { vertex: v as u32 });
                }
            }
            Ok(())
        })?;
        debug_assert_eq!(mesh.validate(), Ok(()));
        Ok(mesh)
    }

    /// Number of vertices.
    #[inline]
    pub fn vertex_count(&self) -> usize {
        self.v_out.len()
    }
    /// Number of faces.
    #[inline]
    pub fn face_count(&self) -> usize {
        self.f_he.len()
    }
    /// Number of undirected edges.
    #[inline]
    pub fn edge_count(&self) -> usize {
        self.he_next.len() / 2
    }
    /// Number of half-edges (twice the edge count).
    #[inline]
    pub fn halfedge_count(&self) -> usize {
        self.he_next.len()
    }
    /// All vertex handles.
    pub fn vertices(&self) -> impl ExactSizeIterator<Item = VertexId> + Clone {
        (0..self.vertex_count()).map(VertexId::new)
    }
    /// All face handles.
    pub fn faces(&self) -> impl ExactSizeIterator<Item = FaceId> + Clone {
        (0..self.face_count()).map(FaceId::new)
    }
    /// All edge handles.
    pub fn edges(&self) -> impl ExactSizeIterator<Item = EdgeId> + Clone {
        (0..self.edge_count()).map(EdgeId::new)
    }

    /// The next half-edge around the same face (or boundary loop).
    #[inline]
    pub fn next(&self, h: HalfedgeId) -> HalfedgeId {
        self.he_next[h.index()]
    }
    /// The vertex a half-edge starts at.
    #[inline]
    pub fn tail(&self, h: HalfedgeId) -> VertexId {
        self.he_tail[h.index()]
    }
    /// The vertex a half-edge points to.
    #[inline]
    pub fn head(&self, h: HalfedgeId) -> VertexId {
        self.he_tail[h.twin().index()]
    }
    /// The face left of a half-edge, `None` on the boundary.
    #[inline]
    pub fn face(&self, h: HalfedgeId) -> Option<FaceId> {
        let f = self.he_face[h.index()];
        f.is_valid().then_some(f)
    }
    /// Whether a half-edge has no face (lies on a boundary loop).
    #[inline]
    pub fn is_boundary_halfedge(&self, h: HalfedgeId) -> bool {
        !self.he_face[h.index()].is_valid()
    }
    /// Whether an edge lies on the boundary.
    #[inline]
    pub fn is_boundary_edge(&self, e: EdgeId) -> bool {
        let h = e.halfedge();
        self.is_boundary_halfedge(h) || self.is_boundary_halfedge(h.twin())
    }
    /// Whether a vertex lies on the boundary.
    #[inline]
    pub fn is_boundary_vertex(&self, v: VertexId) -> bool {
        self.is_boundary_halfedge(self.v_out[v.index()])
    }
    /// The two end vertices of an edge.
    #[inline]
    pub fn edge_vertices(&self, e: EdgeId) -> [VertexId; 2] {
        let h = e.halfedge();
        [self.tail(h), self.head(h)]
    }
    /// The three corners of a face, counter-clockwise.
    #[inline]
    pub fn face_vertices(&self, f: FaceId) -> [VertexId; 3] {
        let h0 = self.f_he[f.index()];
        let h1 = self.next(h0);
        let h2 = self.next(h1);
        [self.tail(h0), self.tail(h1), self.tail(h2)]
    }
    /// The three half-edges of a face, counter-clockwise.
    #[inline]
    pub fn face_halfedges(&self, f: FaceId) -> [HalfedgeId; 3] {
        let h0 = self.f_he[f.index()];
        let h1 = self.next(h0);
        [h0, h1, self.next(h1)]
    }
    /// The half-edges leaving `v` (its star), starting at the boundary one if `v` is on the
    /// boundary.
    #[inline]
    pub fn outgoing(&self, v: VertexId) -> Outgoing<'_> {
        let start = self.v_out[v.index()];
        Outgoing { mesh: self, start, current: start }
    }
    /// The one-ring: the vertices joined to `v` by an edge.
    pub fn neighbors(&self, v: VertexId) -> impl Iterator<Item = VertexId> + '_ {
        self.outgoing(v).map(move |h| self.head(h))
    }
    /// The faces around `v`.
    pub fn vertex_faces(&self, v: VertexId) -> impl Iterator<Item = FaceId> + '_ {
        self.outgoing(v).filter_map(move |h| self.face(h))
    }
    /// The number of edges at `v` (its valence).
    pub fn valence(&self, v: VertexId) -> usize {
        self.outgoing(v).count()
    }
    /// The persistent id of a vertex.
    #[inline]
    pub fn vertex_uid(&self, v: VertexId) -> StableId {
        self.v_uid[v.index()]
    }
    /// The persistent id of a face.
    #[inline]
    pub fn face_uid(&self, f: FaceId) -> StableId {
        self.f_uid[f.index()]
    }
    /// All vertex stable ids, indexed by vertex.
    pub fn vertex_uids(&self) -> &[StableId] {
        &self.v_uid
    }
    /// All face stable ids, indexed by face.
    pub fn face_uids(&self) -> &[StableId] {
        &self.f_uid
    }

    /// Every face as three vertex indices (the inverse of [`Mesh::from_triangles`]).
    pub fn triangles(&self) -> Vec<[u32; 3]> {
        self.faces().map(|f| self.face_vertices(f).map(|v| v.0)).collect()
    }
    /// Every edge as two vertex indices (the bars of a single-layer frame).
    pub fn edge_list(&self) -> Vec<[u32; 2]> {
        self.edges().map(|e| self.edge_vertices(e).map(|v| v.0)).collect()
    }

    /// The boundary loops, each as its vertices in order (boundary on the right when
    /// walking, since faces are counter-clockwise).
    pub fn boundary_loops(&self) -> Vec<Vec<VertexId>> {
        let mut seen = vec![false; self.halfedge_count()];
        let mut loops = Vec::new();
        for h in 0..self.halfedge_count() {
            let h = HalfedgeId::new(h);
            if seen[h.index()] || !self.is_boundary_halfedge(h) {
                continue;
            }
            let mut lp = Vec::new();
            let mut g = h;
            loop {
                seen[g.index()] = true;
                lp.push(self.tail(g));
                g = self.next(g);
                if g == h {
                    break;
                }
            }
            loops.push(lp);
        }
        loops
    }

    /// Euler characteristic V - E + F.
    pub fn euler_characteristic(&self) -> i64 {
        self.vertex_count() as i64 - self.edge_count() as i64 + self.face_count() as i64
    }

    /// Checks every connectivity invariant; every topology test calls this.
    pub fn validate(&self) -> Result<(), MeshError> {
        let n = self.halfedge_count();
        let bad = |h: usize, what| Err(MeshError::Corrupt { halfedge: h as u32, what });
        for h in 0..n {
            let hid = HalfedgeId::new(h);
            let nx = self.he_next[h];
            if !nx.is_valid() || nx.index() >= n {
                return bad(h, "next out of range");
            }
            if self.tail(nx) != self.head(hid) {
                return bad(h, "next does not start where this ends");
            }
            if self.tail(hid) == self.head(hid) {
                return bad(h, "loop edge");
            }
            if self.face(hid).is_none() && self.face(hid.twin()).is_none() {
                return bad(h, "edge with no face on either side");
            }
            if let Some(f) = self.face(hid) {
                if self.he_face[nx.index()] != f || self.next(self.next(nx)) != hid {
                    return bad(h, "face is not a triangle");
                }
            }
        }
        for f in self.faces() {
            if self.face(self.f_he[f.index()]) != Some(f) {
                return bad(self.f_he[f.index()].index(), "face half-edge points elsewhere");
            }
        }
        for v in self.vertices() {
            let h = self.v_out[v.index()];
            if self.tail(h) != v {
                return bad(h.index(), "vertex half-edge does not leave the vertex");
            }
            let boundary_count = self.outgoing(v).filter(|&h| self.is_boundary_halfedge(h)).count();
            if boundary_count > 1 {
                return Err(MeshError::NonManifoldVertex { vertex: v.0 });
            }
            if boundary_count == 1 && !self.is_boundary_halfedge(h) {
                return bad(h.index(), "boundary vertex does not start at its boundary half-edge");
            }
        }
        Ok(())
    }
}

/// Half-edge arrays under construction (twins are `h ^ 1`).
struct Halfedges {
    next: Vec<HalfedgeId>,
    tail: Vec<VertexId>,
    face: Vec<FaceId>,
}

/// Every corner names a vertex; no face repeats one.
fn check_triangles(vertex_count: usize, triangles: &[[u32; 3]]) -> Result<(), MeshError> {
    if triangles.is_empty() {
        return Err(MeshError::Empty);
    }
    for (f, t) in triangles.iter().enumerate() {
        for (corner, &i) in t.iter().enumerate() {
            if i as usize >= vertex_count {
                return Err(MeshError::IndexOutOfRange {
                    face: f,
                    corner,
                    index: i,
                    count: vertex_count,
                });
            }
        }
        if t[0] == t[1] || t[0] == t[2] {
            return Err(MeshError::DegenerateFace { face: f, vertex: t[0] });
        }
        if t[1] == t[2] {
            return Err(MeshError::DegenerateFace { face: f, vertex: t[1] });
        }
    }
    Ok(())
}

/// The directed edges (corner k of face f is edge 3f + k, from that corner to the next)
/// by their tail, in compressed rows, each with its head: a vertex's few edges sit together,
/// so an edge's twin is found by scanning its head's row, with no hashing.
struct DirectedEdges {
    start: Vec<u32>,
    /// (edge, head) per row entry, edges ascending within a row.
    entries: Vec<(u32, u32)>,
}

impl DirectedEdges {
    fn new(triangles: &[[u32; 3]], vertex_count: usize) -> Self {
        let mut start = vec![0u32; vertex_count + 1];
        for t in triangles {
            for &a in t {
                start[a as usize + 1] += 1;
            }
        }
        for v in 1..start.len() {
            start[v] += start[v - 1];
        }
        let mut at = start[..vertex_count].to_vec();
        let mut entries = vec![(0, 0); 3 * triangles.len()];
        for (f, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let a = t[k] as usize;
                entries[at[a] as usize] = ((3 * f + k) as u32, t[(k + 1) % 3]);
                at[a] += 1;
            }
        }
        Self { start, entries }
    }

    /// The first edge from `a` to `b`.
    fn find(&self, a: u32, b: u32) -> Option<usize> {
        let row =
            &self.entries[self.start[a as usize] as usize..self.start[a as usize + 1] as usize];
        row.iter().find(|e| e.1 == b).map(|e| e.0 as usize)
    }
}

/// The faces' half-edges, each edge a twin pair, with each face's first half-edge;
/// refuses an edge used twice in the same direction. Half-edges are numbered in the order
/// their edges first appear (face by face, corner by corner), the first use of an edge
/// getting the even half-edge of its pair.
fn face_halfedges(
    triangles: &[[u32; 3]],
    vertex_count: usize,
) -> Result<(Halfedges, Vec<HalfedgeId>), MeshError> {
    let n_he_max = triangles.len() * 3 + 6;
    let mut he = Halfedges {
        next: Vec::with_capacity(n_he_max),
        tail: Vec::with_capacity(n_he_max),
        face: Vec::with_capacity(n_he_max),
    };
    let directed = DirectedEdges::new(triangles, vertex_count);
    // Per directed edge, its half-edge (set once the edge is reached).
    let mut half = vec![HalfedgeId::INVALID; 3 * triangles.len()];
    let mut f_he = Vec::with_capacity(triangles.len());
    // In chunks (see `crate::tier`): one pass over every face of the full model.
    crate::tier::try_in_chunks(triangles.len(), |chunk| {
        for (f, t) in chunk.clone().zip(&triangles[chunk]) {
            let mut hs = [HalfedgeId::INVALID; 3];
            for k in 0..3 {
                let (e, a, b) = (3 * f + k, t[k], t[(k + 1) % 3]);
                if let Some(first) = directed.find(a, b).filter(|&d| d < e) {
                    return Err(MeshError::InconsistentOrientation {
                        first: first / 3,
                        second: f,
                        a,
                        b,
                    });
                }
                let h = match directed.find(b, a).filter(|&d| d < e) {
                    // The opposite direction came first: we are its twin (still a boundary slot).
                    Some(d) => half[d].twin(),
                    None => {
                        let h = HalfedgeId::new(he.next.len());
                        he.next.extend([HalfedgeId::INVALID; 2]);
                        he.tail.extend([VertexId(a), VertexId(b)]);
                        he.face.extend([FaceId::INVALID; 2]);
                        h
                    }
                };
                he.face[h.index()] = FaceId::new(f);
                half[e] = h;
                hs[k] = h;
            }
            for k in 0..3 {
                he.next[hs[k].index()] = hs[(k + 1) % 3];
            }
            f_he.push(hs[0]);
        }
        Ok(())
    })?;
    Ok((he, f_he))
}

/// Links the boundary half-edges into loops and returns each vertex's outgoing boundary
/// half-edge; a vertex with two is a bow tie.
fn link_boundary(he: &mut Halfedges, vertex_count: usize) -> Result<Vec<HalfedgeId>, MeshError> {
    let mut boundary_out = vec![HalfedgeId::INVALID; vertex_count];
    for h in 0..he.face.len() {
        if !he.face[h].is_valid() {
            let v = he.tail[h].index();
            if boundary_out[v].is_valid() {
                return Err(MeshError::NonManifoldVertex { vertex: v as u32 });
            }
            boundary_out[v] = HalfedgeId::new(h);
        }
    }
    for h in 0..he.face.len() {
        if !he.face[h].is_valid() {
            let head = he.tail[h ^ 1];
            he.next[h] = boundary_out[head.index()];
        }
    }
    Ok(boundary_out)
}

/// One outgoing half-edge per vertex (the boundary one where there is one) and how many
/// each has; refuses an isolated vertex.
fn vertex_out(
    he: &Halfedges,
    boundary_out: &[HalfedgeId],
) -> Result<(Vec<HalfedgeId>, Vec<u32>), MeshError> {
    let vertex_count = boundary_out.len();
    let mut v_out = vec![HalfedgeId::INVALID; vertex_count];
    let mut out_count = vec![0u32; vertex_count];
    for (h, tail) in he.tail.iter().enumerate() {
        let v = tail.index();
        out_count[v] += 1;
        if !v_out[v].is_valid() {
            v_out[v] = HalfedgeId::new(h);
        }
    }
    for v in 0..vertex_count {
        if boundary_out[v].is_valid() {
            v_out[v] = boundary_out[v];
        }
        if !v_out[v].is_valid() {
            return Err(MeshError::IsolatedVertex { vertex: v as u32 });
        }
    }
    Ok((v_out, out_count))
}

/// Iterator over the half-edges leaving a vertex; see [`Mesh::outgoing`].
#[derive(Clone)]
pub struct Outgoing<'m> {
    mesh: &'m Mesh,
    start: HalfedgeId,
    current: HalfedgeId,
}

impl Iterator for Outgoing<'_> {
    type Item = HalfedgeId;
    #[inline]
    fn next(&mut self) -> Option<HalfedgeId> {
        if !self.current.is_valid() {
            return None;
        }
        let h = self.current;
        let n = self.mesh.next(h.twin());
        self.current = if n == self.start { HalfedgeId::INVALID } else { n };
        Some(h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles sharing an edge: a quad split along its diagonal.
    fn quad() -> Mesh {
        Mesh::from_triangles(4, &[[0, 1, 2], [0, 2, 3]]).unwrap()
    }

    #[test]
    fn quad_counts_and_navigation() {
        let m = quad();
        m.validate().unwrap();
        assert_eq!((m.vertex_count(), m.edge_count(), m.face_count()), (4, 5, 2));
        assert_eq!(m.euler_characteristic(), 1);
        assert_eq!(m.valence(VertexId(0)), 3);
        assert_eq!(m.valence(VertexId(1)), 2);
        let mut ring: Vec<u32> = m.neighbors(VertexId(0)).map(|v| v.0).collect();
        ring.sort();
        assert_eq!(ring, vec![1, 2, 3]);
        assert_eq!(m.vertex_faces(VertexId(0)).count(), 2);
        let loops = m.boundary_loops();
        assert_eq!(loops.len(), 1);
        assert_eq!(loops[0].len(), 4);
        assert!(m.vertices().all(|v| m.is_boundary_vertex(v)));
    }

    #[test]
    fn closed_tetrahedron_has_no_boundary() {
        let m = Mesh::from_triangles(4, &[[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]).unwrap();
        m.validate().unwrap();
        assert_eq!(m.euler_characteristic(), 2);
        assert!(m.boundary_loops().is_empty());
        assert!(m.vertices().all(|v| m.valence(v) == 3 && !m.is_boundary_vertex(v)));
    }

    #[test]
    fn bad_inputs_name_the_element() {
        assert_eq!(Mesh::from_triangles(3, &[]), Err(MeshError::Empty));
        assert_eq!(
            Mesh::from_triangles(3, &[[0, 1, 5]]),
            Err(MeshError::IndexOutOfRange { face: 0, corner: 2, index: 5, count: 3 })
        );
        assert_eq!(
            Mesh::from_triangles(3, &[[0, 1, 1]]),
            Err(MeshError::DegenerateFace { face: 0, vertex: 1 })
        );
        // Second face runs 0 -> 1 like the first: flipped.
        assert_eq!(
            Mesh::from_triangles(4, &[[0, 1, 2], [0, 1, 3]]),
            Err(MeshError::InconsistentOrientation { first: 0, second: 1, a: 0, b: 1 })
        );
        // Bow tie: two triangles sharing only vertex 0.
        assert_eq!(
            Mesh::from_triangles(5, &[[0, 1, 2], [0, 3, 4]]),
            Err(MeshError::NonManifoldVertex { vertex: 0 })
        );
        assert_eq!(
            Mesh::from_triangles(4, &[[0, 1, 2]]),
            Err(MeshError::IsolatedVertex { vertex: 3 })
        );
    }
}
