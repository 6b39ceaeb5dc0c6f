//! The bar-network model and its validation.

use glam::DVec3;

use crate::geom::{closest_on_segment, closest_on_triangle};
use serde::{Deserialize, Serialize};

/// A support: fixes a node in some axes (x, y, z).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Support {
    /// The node.
    pub node: u32,
    /// Which axes are fixed.
    pub axes: [bool; 3],
}

/// A soft anchor: a spring of stiffness `stiffness` (N/m) from the node to `target`
/// (Kangaroo's Anchor goal with a finite strength).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Anchor {
    /// The node.
    pub node: u32,
    /// Target point (m); defaults to the node's start position in files.
    pub target: [f64; 3],
    /// Spring stiffness (N/m).
    pub stiffness: f64,
}

/// A sliding constraint: the node moves freely on the geometry (closest-point projection
/// after every step; the velocity keeps only its tangential part).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Constraint {
    /// The plane through `point` with normal `normal`.
    Plane {
        /// A point on the plane.
        point: [f64; 3],
        /// Its normal (any length but zero).
        normal: [f64; 3],
    },
    /// An open polyline.
    Polyline {
        /// Its points, at least two.
        points: Vec<[f64; 3]>,
    },
    /// A triangle mesh (triangle soup).
    Mesh {
        /// Vertex positions.
        vertices: Vec<[f64; 3]>,
        /// Triangles as vertex index triples.
        triangles: Vec<[u32; 3]>,
    },
}

impl Constraint {
    /// The closest point of the geometry to `p`.
    pub fn project(&self, p: DVec3) -> DVec3 {
        match self {
            Constraint::Plane { point, normal } => {
                let n = DVec3::from(*normal).normalize();
                p - n * (p - DVec3::from(*point)).dot(n)
            }
            Constraint::Polyline { points } => points
                .windows(2)
                .map(|w| closest_on_segment(p, DVec3::from(w[0]), DVec3::from(w[1])))
                .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
                .unwrap_or(p),
            Constraint::Mesh { vertices, triangles } => triangles
                .iter()
                .map(|t| closest_on_triangle(p, t.map(|i| DVec3::from(vertices[i as usize]))))
                .min_by(|a, b| a.distance_squared(p).total_cmp(&b.distance_squared(p)))
                .unwrap_or(p),
        }
    }
}

/// Loads per unit area over triangles, recomputed as the form changes.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AreaLoads {
    /// Triangles carrying the loads (node index triples, counter-clockwise seen from the
    /// side pressure pushes towards).
    pub faces: Vec<[u32; 3]>,
    /// A constant force per area (N/m^2) as a vector, e.g. [0, 0, -1000] for gravity; each
    /// node receives it over its tributary area (a third of its faces' areas).
    #[serde(default)]
    pub gravity: [f64; 3],
    /// Pressure normal to the surface (N/m^2, positive along the faces' normals): the
    /// paper's side pressure P_s when applied on the interface faces.
    #[serde(default)]
    pub pressure: f64,
    /// Pressure patches: extra normal pressure (N/m^2) on sets of faces.
    #[serde(default)]
    pub patches: Vec<PressurePatch>,
}

/// Extra normal pressure on a set of faces (the paper's pressure patches).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct PressurePatch {
    /// Indices into [`AreaLoads::faces`].
    pub faces: Vec<u32>,
    /// Pressure (N/m^2).
    pub pressure: f64,
}

/// A bar network ready to relax; every per-bar array has one entry per bar.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Network {
    /// Start positions (m).
    pub nodes: Vec<DVec3>,
    /// Bars as node index pairs.
    pub bars: Vec<[u32; 2]>,
    /// Rest length L0 per bar (m).
    pub rest_length: Vec<f64>,
    /// Axial stiffness k per bar (N/m).
    pub stiffness: Vec<f64>,
    /// Force density q per bar (N/m).
    pub force_density: Vec<f64>,
    /// Prestress p per bar (N).
    pub prestress: Vec<f64>,
    /// Supports.
    pub supports: Vec<Support>,
    /// Soft anchors.
    pub anchors: Vec<Anchor>,
    /// Sliding constraints: (node, geometry index into `constraint_geometry`).
    pub sliding: Vec<(u32, u32)>,
    /// The geometries nodes slide on.
    pub constraint_geometry: Vec<Constraint>,
    /// Nodal forces (N), one per node or none.
    pub loads: Vec<DVec3>,
    /// Area loads (gravity, pressure, patches).
    pub area_loads: Option<AreaLoads>,
}

/// What is wrong with a network; names the field and element.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum NetworkError {
    /// The network has no nodes.
    #[error("the network has no nodes")]
    Empty,
    /// An index is out of range.
    #[error("{field}[{element}] refers to node {index}, but there are only {count} nodes")]
    IndexOutOfRange {
        /// Field name.
        field: &'static str,
        /// Element index within the field.
        element: usize,
        /// The bad node index.
        index: u32,
        /// Node count.
        count: usize,
    },
    /// A value is NaN or infinite.
    #[error("{field}[{element}] is not finite")]
    NonFinite {
        /// Field name.
        field: &'static str,
        /// Element index.
        element: usize,
    },
    /// A bar joins a node to itself.
    #[error("bars[{bar}] joins node {node} to itself")]
    SelfBar {
        /// The bar.
        bar: usize,
        /// The node.
        node: u32,
    },
    /// A stiffness-like value is negative.
    #[error("{field}[{element}] = {value} is negative")]
    Negative {
        /// Field name.
        field: &'static str,
        /// Element index.
        element: usize,
        /// The value.
        value: f64,
    },
    /// A per-element array has the wrong length.
    #[error("{field} has {got} entries, expected {expected}")]
    Length {
        /// Field name.
        field: &'static str,
        /// Entries given.
        got: usize,
        /// Entries expected.
        expected: usize,
    },
    /// Nothing holds part of the network in place.
    #[error("node {0} is in a part of the network with no support or anchor (a mechanism)")]
    Mechanism(u32),
    /// A constraint geometry is degenerate.
    #[error("constraint_geometry[{0}] is degenerate: {1}")]
    BadConstraint(usize, &'static str),
}

impl Network {
    /// A network of bars with all properties zero; set what you need.
    pub fn new(nodes: Vec<DVec3>, bars: Vec<[u32; 2]>) -> Self {
        let m = bars.len();
        Self {
            nodes,
            bars,
            rest_length: vec![0.0; m],
            stiffness: vec![0.0; m],
            force_density: vec![0.0; m],
            prestress: vec![0.0; m],
            ..Default::default()
        }
    }

    /// Fixes `node` in all three axes.
    pub fn fix(&mut self, node: u32) {
        self.supports.push(Support { node, axes: [true; 3] });
    }

    /// The same network with node `order[k]` renumbered to k (`order` a permutation);
    /// bars keep their order.
    pub(crate) fn renumbered(&self, order: &[u32]) -> Network {
        let mut rank = vec![0u32; order.len()];
        for (k, &o) in order.iter().enumerate() {
            rank[o as usize] = k as u32;
        }
        let re = |i: u32| rank[i as usize];
        let mut m = self.clone();
        m.nodes = order.iter().map(|&o| self.nodes[o as usize]).collect();
        m.bars = self.bars.iter().map(|b| b.map(re)).collect();
        m.supports.iter_mut().for_each(|s| s.node = re(s.node));
        m.anchors.iter_mut().for_each(|a| a.node = re(a.node));
        m.sliding.iter_mut().for_each(|s| s.0 = re(s.0));
        if !self.loads.is_empty() {
            m.loads = order.iter().map(|&o| self.loads[o as usize]).collect();
        }
        if let Some(al) = &mut m.area_loads {
            al.faces.iter_mut().for_each(|t| *t = t.map(re));
        }
        m
    }

    /// A node order with good locality for the solver's gathers (Cuthill and McKee 1969):
    /// breadth-first from a pseudo-peripheral node (the last node reached from the
    /// lowest-degree one), neighbours by ascending degree, each connected part in turn.
    /// Neighbours end up within one BFS front of each other, so the positions a node
    /// gathers are mostly in cache. Purely topological, so deterministic everywhere.
    pub(crate) fn locality_order(&self) -> Vec<u32> {
        let n = self.nodes.len();
        let csr = crate::mesh::adjacency::Adjacency::new(n, self.bars.iter().copied());
        let offset: Vec<usize> = csr.offset.iter().map(|&o| o as usize).collect();
        let mut adj = csr.other.clone();
        let degree = |i: u32| csr.degree(i as usize);
        // In chunks (see `crate::tier`): one pass over every node of the full model.
        crate::tier::in_chunks(n, |r| {
            for i in r {
                adj[offset[i]..offset[i + 1]].sort_unstable_by_key(|&j| (degree(j), j));
            }
        });
        let mut mark = vec![u32::MAX; n];
        let bfs = |start: u32, tag: u32, mark: &mut [u32], out: &mut Vec<u32>| {
            let first = out.len();
            mark[start as usize] = tag;
            out.push(start);
            let mut head = first;
            while head < out.len() {
                let i = out[head] as usize;
                head += 1;
                for &j in &adj[offset[i]..offset[i + 1]] {
                    if mark[j as usize] != tag {
                        mark[j as usize] = tag;
                        out.push(j);
                    }
                }
            }
        };
        let mut order = Vec::with_capacity(n);
        let mut scratch = Vec::new();
        let mut by_degree: Vec<u32> = (0..n as u32).collect();
        by_degree.sort_by_key(|&i| (degree(i), i));
        let mut tag = 0;
        for &seed in &by_degree {
            if mark[seed as usize] != u32::MAX {
                continue; // its part is placed
            }
            // A trial sweep finds the far end of this part; the real sweep starts there.
            scratch.clear();
            bfs(seed, tag, &mut mark, &mut scratch);
            let far = *scratch.last().expect("the seed itself");
            bfs(far, tag + 1, &mut mark, &mut order);
            tag += 2;
        }
        order
    }

    /// Checks everything a solve relies on, before any work.
    pub fn validate(&self) -> Result<(), NetworkError> {
        let n = self.nodes.len();
        if n == 0 {
            return Err(NetworkError::Empty);
        }
        if let Some(i) = self.nodes.iter().position(|p| !p.is_finite()) {
            return Err(NetworkError::NonFinite { field: "nodes", element: i });
        }
        self.validate_bars()?;
        self.validate_supports()?;
        self.validate_constraints()?;
        self.validate_loads()?;
        self.check_supported()
    }

    /// `index` (of `field`'s `element`) names a node.
    fn index_ok(
        &self,
        field: &'static str,
        element: usize,
        index: u32,
    ) -> Result<(), NetworkError> {
        let n = self.nodes.len();
        if index as usize >= n {
            return Err(NetworkError::IndexOutOfRange { field, element, index, count: n });
        }
        Ok(())
    }

    /// Bars between two distinct nodes; one finite, non-negative value per bar.
    fn validate_bars(&self) -> Result<(), NetworkError> {
        for (b, &[i, j]) in self.bars.iter().enumerate() {
            self.index_ok("bars", b, i)?;
            self.index_ok("bars", b, j)?;
            if i == j {
                return Err(NetworkError::SelfBar { bar: b, node: i });
            }
        }
        let m = self.bars.len();
        for (field, v, may_be_negative) in [
            ("rest_length", &self.rest_length, false),
            ("stiffness", &self.stiffness, false),
            ("force_density", &self.force_density, false),
            ("prestress", &self.prestress, true),
        ] {
            if v.len() != m {
                return Err(NetworkError::Length { field, got: v.len(), expected: m });
            }
            if let Some(e) = v.iter().position(|x| !x.is_finite()) {
                return Err(NetworkError::NonFinite { field, element: e });
            }
            if !may_be_negative {
                if let Some(e) = v.iter().position(|&x| x < 0.0) {
                    return Err(NetworkError::Negative { field, element: e, value: v[e] });
                }
            }
        }
        Ok(())
    }

    /// Supports and anchors on nodes, anchors finite and not negative.
    fn validate_supports(&self) -> Result<(), NetworkError> {
        for (s, sup) in self.supports.iter().enumerate() {
            self.index_ok("supports", s, sup.node)?;
        }
        for (a, anc) in self.anchors.iter().enumerate() {
            self.index_ok("anchors", a, anc.node)?;
            if !(anc.stiffness.is_finite() && DVec3::from(anc.target).is_finite()) {
                return Err(NetworkError::NonFinite { field: "anchors", element: a });
            }
            if anc.stiffness < 0.0 {
                return Err(NetworkError::Negative {
                    field: "anchors.stiffness",
                    element: a,
                    value: anc.stiffness,
                });
            }
        }
        Ok(())
    }

    /// Constraint geometry well formed; sliding nodes on one that exists.
    fn validate_constraints(&self) -> Result<(), NetworkError> {
        for (g, geom) in self.constraint_geometry.iter().enumerate() {
            let ok = match geom {
                Constraint::Plane { normal, point } => {
                    DVec3::from(*normal).length() > 0.0 && DVec3::from(*point).is_finite()
                }
                Constraint::Polyline { points } => points.len() >= 2,
                Constraint::Mesh { vertices, triangles } => {
                    !triangles.is_empty()
                        && triangles.iter().flatten().all(|&i| (i as usize) < vertices.len())
                }
            };
            if !ok {
                return Err(NetworkError::BadConstraint(
                    g,
                    "zero normal, fewer than two points, or bad triangles",
                ));
            }
        }
        for (s, &(node, g)) in self.sliding.iter().enumerate() {
            self.index_ok("sliding", s, node)?;
            if g as usize >= self.constraint_geometry.len() {
                return Err(NetworkError::Length {
                    field: "constraint_geometry",
                    got: self.constraint_geometry.len(),
                    expected: g as usize + 1,
                });
            }
        }
        Ok(())
    }

    /// Point loads per node, area-load faces on nodes and patches on faces, all finite.
    fn validate_loads(&self) -> Result<(), NetworkError> {
        let n = self.nodes.len();
        if !self.loads.is_empty() && self.loads.len() != n {
            return Err(NetworkError::Length {
                field: "loads",
                got: self.loads.len(),
                expected: n,
            });
        }
        if let Some(e) = self.loads.iter().position(|l| !l.is_finite()) {
            return Err(NetworkError::NonFinite { field: "loads", element: e });
        }
        if let Some(al) = &self.area_loads {
            for (f, t) in al.faces.iter().enumerate() {
                for &i in t {
                    self.index_ok("area_loads.faces", f, i)?;
                }
            }
            if !(DVec3::from(al.gravity).is_finite() && al.pressure.is_finite()) {
                return Err(NetworkError::NonFinite { field: "area_loads", element: 0 });
            }
            for (p, patch) in al.patches.iter().enumerate() {
                if let Some(&f) = patch.faces.iter().find(|&&f| f as usize >= al.faces.len()) {
                    return Err(NetworkError::IndexOutOfRange {
                        field: "area_loads.patches",
                        element: p,
                        index: f,
                        count: al.faces.len(),
                    });
                }
            }
        }
        Ok(())
    }

    /// Every connected part must contain a support axis or an anchor, or it would drift.
    fn check_supported(&self) -> Result<(), NetworkError> {
        let n = self.nodes.len();
        let mut held = vec![false; n];
        for s in &self.supports {
            held[s.node as usize] |= s.axes.iter().any(|&a| a);
        }
        for a in &self.anchors {
            held[a.node as usize] |= a.stiffness > 0.0;
        }
        for &(node, _) in &self.sliding {
            held[node as usize] = true;
        }
        // Union-find over bars.
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn find(p: &mut [u32], mut i: u32) -> u32 {
            while p[i as usize] != i {
                p[i as usize] = p[p[i as usize] as usize];
                i = p[i as usize];
            }
            i
        }
        for &[a, b] in &self.bars {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra as usize] = rb;
            }
        }
        let mut root_held = vec![false; n];
        for i in 0..n as u32 {
            let r = find(&mut parent, i);
            root_held[r as usize] |= held[i as usize];
        }
        for i in 0..n as u32 {
            let r = find(&mut parent, i);
            if !root_held[r as usize] {
                return Err(NetworkError::Mechanism(i));
            }
        }
        Ok(())
    }
}
