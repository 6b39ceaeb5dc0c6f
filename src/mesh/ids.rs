//! Typed element handles. Each is a `u32` newtype so a vertex index can never be used as a
//! face index by mistake; `Index` impls on the per-element containers keep call sites short.

use serde::{Deserialize, Serialize};

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
        #[serde(transparent)]
        pub struct $name(pub(crate) u32);

        impl $name {
            /// The sentinel "no element" value.
            pub const INVALID: Self = Self(u32::MAX);
            /// Builds a handle from a raw index (checked by the container that uses it).
            #[inline]
            pub fn new(index: usize) -> Self {
                debug_assert!(index < u32::MAX as usize);
                Self(index as u32)
            }
            /// The raw index into per-element arrays.
            #[inline]
            pub fn index(self) -> usize {
                self.0 as usize
            }
            /// Whether this is the sentinel.
            #[inline]
            pub fn is_valid(self) -> bool {
                self.0 != u32::MAX
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "{}", self.0)
            }
        }
    };
}

id_type!(
    /// A vertex (node) of a mesh.
    VertexId
);
id_type!(
    /// A directed half-edge. Its twin is `h ^ 1`, its edge is `h >> 1`.
    HalfedgeId
);
id_type!(
    /// An undirected edge (a bar of a single-layer frame).
    EdgeId
);
id_type!(
    /// A triangular face (a cladding panel).
    FaceId
);
id_type!(
    /// A bar of a frame (an edge of a bar network).
    BarId
);
id_type!(
    /// A node of a double-layer frame (top-layer nodes first, then bottom-layer nodes).
    NodeId
);

impl HalfedgeId {
    /// The oppositely directed half-edge of the same edge.
    #[inline]
    pub fn twin(self) -> Self {
        Self(self.0 ^ 1)
    }
    /// The undirected edge this half-edge belongs to.
    #[inline]
    pub fn edge(self) -> EdgeId {
        EdgeId(self.0 >> 1)
    }
}

impl EdgeId {
    /// The half-edge of this edge with the even index.
    #[inline]
    pub fn halfedge(self) -> HalfedgeId {
        HalfedgeId(self.0 << 1)
    }
}

/// A persistent identity of a vertex or face that survives subdivision, stitching, smoothing
/// and file round trips (the paper's "data retention"), unlike indices, which are renumbered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct StableId(pub u64);

impl StableId {
    /// The first id after every id in `ids` (0 for none).
    pub fn next_after(ids: &[StableId]) -> u64 {
        ids.iter().map(|u| u.0).max().map_or(0, |m| m + 1)
    }
    /// Appends `n` fresh ids to `ids`, each after every id already there: how a mesh
    /// appended to another (a funnel, the sides, a canopy, a bridge) gets its elements'
    /// stable ids without reusing any.
    pub fn append_fresh(ids: &mut Vec<StableId>, n: usize) {
        let next = Self::next_after(ids);
        ids.extend((0..n as u64).map(|k| StableId(next + k)));
    }
}
