//! Step 10 of the paper: the tetrahedral double-layer space frame at a variable offset from
//! the cladding layer.
//!
//! The top layer is the cladding mesh M itself (its nodes and edges: the top chords). The
//! second layer has one node per face of M, at the centroid of that face's variable offset
//! (see [`offset`]), so every bottom node keeps at least the required depth from the
//! cladding. Each bottom node is joined to its face's three corners (diagonals: a
//! tetrahedron per face) and to the bottom nodes of the faces across each interior edge
//! (bottom chords: the dual, hexagonal grid where M is regular).
//!
//! Counts follow from M's V vertices, E edges (E_b on the boundary) and F faces:
//! nodes V + F, top chords E, diagonals 3F, bottom chords E - E_b = 3F - E (because
//! 3F = 2E - E_b), so bars = 6F exactly. On a regular interior, top nodes have valence
//! 6 + 6 and bottom nodes 3 + 3.
//!
//! On a flat equilateral patch of side a at depth h = a sqrt(2/3) every tetrahedron is
//! regular: diagonals of length a, 60 degrees apart, and bottom chords of length a / sqrt 3.

pub mod metrics;
pub mod offset;

use glam::DVec3;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::mesh::{EdgeId, FaceId, NodeId, StableId, VertexId};
use crate::topology::Surface;

pub use metrics::{frame_metrics, frame_metrics_in, frame_metrics_measured, FrameMetrics};
pub use offset::OffsetReport;

/// What a bar is in the double layer.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum BarKind {
    /// An edge of the cladding layer.
    TopChord,
    /// A bar between the bottom nodes of two adjacent faces.
    BottomChord,
    /// A bar from a bottom node to a corner of its face.
    Diagonal,
}

impl BarKind {
    /// All kinds, in the order bars are stored.
    pub const ALL: [BarKind; 3] = [BarKind::TopChord, BarKind::Diagonal, BarKind::BottomChord];

    /// The name used in files (`top_chord`, `bottom_chord`, `diagonal`).
    pub fn name(self) -> &'static str {
        match self {
            BarKind::TopChord => "top_chord",
            BarKind::BottomChord => "bottom_chord",
            BarKind::Diagonal => "diagonal",
        }
    }
}

/// Which layer a node belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Layer {
    /// A node of the cladding mesh.
    Top,
    /// A second-layer node (one per cladding face).
    Bottom,
}

/// Errors of the frame stage, naming the element at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FrameError {
    /// The depth field does not have one value per vertex.
    #[error("depth: expected one value per vertex ({expected}), found {found}")]
    DepthCount {
        /// Vertices of the mesh.
        expected: usize,
        /// Values given.
        found: usize,
    },
    /// A depth that is not a positive finite number.
    #[error("depth at vertex {vertex} is {value}; it must be a positive number of metres")]
    BadDepth {
        /// The vertex.
        vertex: VertexId,
        /// Its value.
        value: f64,
    },
    /// A face with zero area has no normal.
    #[error("face {face} has zero area, so it has no normal to offset along")]
    DegenerateFace {
        /// The face.
        face: FaceId,
    },
    /// The faces around a vertex turn so far that no offset along the averaged normal works.
    #[error(
        "the mesh folds at vertex {vertex} (averaged normal at cos {cos:.3} to a face normal); \
        no offset along it keeps the distance"
    )]
    TooSharp {
        /// The vertex.
        vertex: VertexId,
        /// The smallest cosine between its averaged normal and an incident face normal.
        cos: f64,
    },
    /// Increasing the offset did not restore the minimum distance (an offset face passes
    /// too close to another part of the mesh, e.g. inside a tight concave fold).
    #[error(
        "offset face {face} stays {distance:.4} m from the mesh, less than the required \
        {required:.4} m"
    )]
    OffsetInfeasible {
        /// The offset face.
        face: FaceId,
        /// The distance achieved, m.
        distance: f64,
        /// The distance required, m.
        required: f64,
    },
    /// The part to offset is not a valid mesh.
    #[error("mesh: {0}")]
    Mesh(String),
    /// The relaxed forces do not match the cladding edges.
    #[error("forces: expected one value per top chord ({expected}), found {found}")]
    ForceCount {
        /// Edges of the cladding.
        expected: usize,
        /// Values given.
        found: usize,
    },
}

/// Member sections for solid exports: outer diameters per bar type, and the node size.
/// Defaults are circular hollow sections of a long-span double layer (top chords 168 mm,
/// diagonals 114 mm, bottom chords 140 mm) and 350 mm ball nodes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Sections {
    /// Outer diameter of the top chords, m.
    pub top_chord: f64,
    /// Outer diameter of the diagonals, m.
    pub diagonal: f64,
    /// Outer diameter of the bottom chords, m.
    pub bottom_chord: f64,
    /// Diameter of the ball nodes, m.
    pub node: f64,
}

impl Default for Sections {
    fn default() -> Self {
        Self { top_chord: 0.168, diagonal: 0.114, bottom_chord: 0.14, node: 0.35 }
    }
}

impl Sections {
    /// Largest diameter a section may have, m.
    pub const MAX_DIAMETER: f64 = 2.0;

    /// The outer diameter of a bar type, m.
    pub fn diameter(&self, kind: BarKind) -> f64 {
        match kind {
            BarKind::TopChord => self.top_chord,
            BarKind::Diagonal => self.diagonal,
            BarKind::BottomChord => self.bottom_chord,
        }
    }

    /// The first field (its name) outside (0, [`Self::MAX_DIAMETER`]].
    pub fn invalid_field(&self) -> Option<&'static str> {
        [
            ("top_chord", self.top_chord),
            ("diagonal", self.diagonal),
            ("bottom_chord", self.bottom_chord),
            ("node", self.node),
        ]
        .into_iter()
        .find(|(_, d)| !(*d > 0.0 && *d <= Self::MAX_DIAMETER))
        .map(|(name, _)| name)
    }
}

/// A depth rule: deeper where spans are long. The local span at a node is twice its plan
/// distance to the nearest support; depth = clamp(span / span_ratio, min, max).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct DepthRule {
    /// Smallest depth (the guaranteed minimum distance between the layers), m.
    pub min: f64,
    /// Largest depth, m.
    pub max: f64,
    /// Span-to-depth ratio (space frames are typically 15 to 30).
    pub span_ratio: f64,
}

impl Default for DepthRule {
    fn default() -> Self {
        Self { min: 2.0, max: 4.5, span_ratio: 25.0 }
    }
}

impl DepthRule {
    /// A constant depth.
    pub fn uniform(depth: f64) -> Self {
        Self { min: depth, max: depth, span_ratio: 25.0 }
    }

    /// The depth at plan distance `d` from the nearest support.
    pub fn depth_at(&self, d: f64) -> f64 {
        (2.0 * d / self.span_ratio).clamp(self.min, self.max.max(self.min))
    }

    /// The depth at each position given the supports (plan distance, x and y); with no
    /// supports, the minimum everywhere.
    pub fn depths(&self, positions: &[DVec3], supports: &[DVec3]) -> Vec<f64> {
        positions
            .iter()
            .map(|p| {
                let d = supports
                    .iter()
                    .map(|s| p.truncate().distance(s.truncate()))
                    .fold(f64::INFINITY, f64::min);
                if d.is_finite() {
                    (2.0 * d / self.span_ratio).clamp(self.min, self.max.max(self.min))
                } else {
                    self.min
                }
            })
            .collect()
    }
}

/// A double-layer frame: nodes (top layer first, indexed like the cladding's vertices, then
/// one bottom node per cladding face) and typed bars.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Node positions, m.
    pub nodes: Vec<DVec3>,
    /// Number of top-layer nodes (the cladding's vertices).
    pub top_count: usize,
    /// Persistent node ids: 2 u for the top node from cladding vertex u, 2 u + 1 for the
    /// bottom node from cladding face u (so both layers share one id space and the source
    /// element can be read back).
    pub node_uid: Vec<StableId>,
    /// Bar ends.
    pub bars: Vec<[NodeId; 2]>,
    /// Bar kinds (top chords first, in cladding edge order, then diagonals, three per face,
    /// then bottom chords in edge order).
    pub kind: Vec<BarKind>,
    /// Axial force where known (the relaxed force of top chords), N; tension positive.
    pub force: Vec<Option<f64>>,
    /// The depth asked for at each top node, m.
    pub depth: Vec<f64>,
    /// The offset that placed the bottom layer.
    pub offset: OffsetReport,
}

impl Frame {
    /// The top node of a cladding vertex.
    pub fn top_node(&self, v: VertexId) -> NodeId {
        NodeId::new(v.index())
    }
    /// The bottom node of a cladding face.
    pub fn bottom_node(&self, f: FaceId) -> NodeId {
        NodeId::new(self.top_count + f.index())
    }
    /// The layer of a node.
    pub fn layer(&self, n: NodeId) -> Layer {
        if n.index() < self.top_count {
            Layer::Top
        } else {
            Layer::Bottom
        }
    }
    /// The length of bar `b`, m.
    pub fn length(&self, b: usize) -> f64 {
        let [i, j] = self.bars[b];
        self.nodes[i.index()].distance(self.nodes[j.index()])
    }
    /// Number of bars of a kind.
    pub fn count(&self, kind: BarKind) -> usize {
        self.kind.iter().filter(|k| **k == kind).count()
    }
    /// Attaches relaxed forces to the top chords (one per cladding edge, in edge order).
    pub fn set_top_chord_forces(&mut self, per_edge: &[f64]) -> Result<(), FrameError> {
        let top = self.count(BarKind::TopChord);
        if per_edge.len() != top {
            return Err(FrameError::ForceCount { expected: top, found: per_edge.len() });
        }
        for (slot, f) in self.force.iter_mut().zip(per_edge) {
            *slot = Some(*f);
        }
        Ok(())
    }
}

/// Builds the tetrahedral double layer under `cladding` (on the side opposite its face
/// normals, i.e. below a roof whose faces are counter-clockwise seen from above), with
/// `depth[v]` the required distance between the layers around vertex v.
///
/// ```
/// let s = spaceframe::topology::hex_patch(2, 1.0).unwrap();
/// let f = spaceframe::frame::double_layer(&s, &vec![(2.0f64 / 3.0).sqrt(); 19]).unwrap();
/// assert_eq!(f.bars.len(), 6 * 24);
/// assert!((f.length(42) - 1.0).abs() < 1e-12); // the first diagonal
/// ```
pub fn double_layer(cladding: &Surface, depth: &[f64]) -> Result<Frame, FrameError> {
    let tree = offset::triangle_tree(&cladding.mesh, &cladding.positions);
    double_layer_apart(cladding, tree, depth, &|_, _| false)
}

/// [`double_layer`], the offset not checked between the pairs of faces `apart` names (see
/// [`offset::Apart`]); `tree` is the cladding's [`offset::triangle_tree`].
pub fn double_layer_apart(
    cladding: &Surface,
    tree: offset::Triangles,
    depth: &[f64],
    apart: offset::Apart<'_>,
) -> Result<Frame, FrameError> {
    double_layer_measured(cladding, tree, depth, apart).map(|(frame, _)| frame)
}

/// [`double_layer_apart`], with each bottom node's distance to the cladding (measured in the
/// offset check's walk, see [`offset::variable_offset_apart`]), as
/// [`frame_metrics_measured`] takes them. The grid `tree` is dropped once the offset is
/// checked, before the layers' arrays are taken (on the airport's full level it is a fifth
/// of the peak memory).
pub fn double_layer_measured(
    cladding: &Surface,
    tree: offset::Triangles,
    depth: &[f64],
    apart: offset::Apart<'_>,
) -> Result<(Frame, Vec<f64>), FrameError> {
    let (mesh, x) = (&cladding.mesh, &cladding.positions);
    let (offset_positions, offset, bottom_depth) =
        offset::variable_offset_apart(mesh, x, &tree, depth, -1.0, apart)?;
    drop(tree);
    Ok((layers(cladding, &offset_positions, depth, offset), bottom_depth))
}

/// The double layer's nodes and bars: the cladding's vertices, a bottom node at the centroid
/// of each face's offset corners (`offset_positions`), top chords, diagonals and bottom
/// chords (see [`Frame`]).
fn layers(
    cladding: &Surface,
    offset_positions: &[DVec3],
    depth: &[f64],
    offset: offset::OffsetReport,
) -> Frame {
    let (mesh, x) = (&cladding.mesh, &cladding.positions);
    let (v, f, e) = (mesh.vertex_count(), mesh.face_count(), mesh.edge_count());

    // Each pass over the faces or edges in chunks (see `crate::tier`).
    let mut nodes = Vec::with_capacity(v + f);
    nodes.extend_from_slice(x);
    crate::tier::in_chunks(f, |r| {
        nodes.extend(r.map(FaceId::new).map(|face| {
            let corners = mesh.face_vertices(face).map(|c| offset_positions[c.index()]);
            corners.iter().sum::<DVec3>() / 3.0
        }))
    });
    let mut node_uid = Vec::with_capacity(v + f);
    node_uid.extend(mesh.vertex_uids().iter().map(|u| StableId(2 * u.0)));
    node_uid.extend(mesh.face_uids().iter().map(|u| StableId(2 * u.0 + 1)));

    let n_bars = 6 * f;
    let mut bars = Vec::with_capacity(n_bars);
    let bottom = |face: FaceId| NodeId::new(v + face.index());
    crate::tier::in_chunks(e, |r| {
        bars.extend(r.map(|e| mesh.edge_vertices(EdgeId::new(e)).map(|a| NodeId::new(a.index()))))
    });
    crate::tier::in_chunks(f, |r| {
        for face in r.map(FaceId::new) {
            bars.extend(mesh.face_vertices(face).map(|c| [bottom(face), NodeId::new(c.index())]));
        }
    });
    crate::tier::in_chunks(e, |r| {
        for h in r.map(|e| EdgeId::new(e).halfedge()) {
            if let (Some(f0), Some(f1)) = (mesh.face(h), mesh.face(h.twin())) {
                bars.push([bottom(f0), bottom(f1)]);
            }
        }
    });
    let mut kind = Vec::with_capacity(n_bars);
    kind.resize(e, BarKind::TopChord);
    kind.resize(e + 3 * f, BarKind::Diagonal);
    kind.resize(bars.len(), BarKind::BottomChord);
    debug_assert_eq!(bars.len(), n_bars, "bars = 6F");
    debug_assert_eq!(kind.iter().filter(|k| **k == BarKind::TopChord).count(), e);
    Frame {
        nodes,
        top_count: v,
        node_uid,
        force: vec![None; bars.len()],
        bars,
        kind,
        depth: depth.to_vec(),
        offset,
    }
}
