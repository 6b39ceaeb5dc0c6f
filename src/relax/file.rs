//! API Boundary (files): NETWORK.json and RESULT.json of `spaceframe relax`, with a JSON
//! Schema from schemars (`spaceframe schema network`).

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::network::{Anchor, AreaLoads, Constraint, Network, NetworkError, Support};

/// A per-bar value: one number for every bar, or one per bar.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum PerBar {
    /// The same value for every bar.
    All(f64),
    /// One value per bar.
    Each(Vec<f64>),
}

impl PerBar {
    fn expand(&self, field: &'static str, m: usize) -> Result<Vec<f64>, NetworkError> {
        match self {
            PerBar::All(x) => Ok(vec![*x; m]),
            PerBar::Each(v) if v.len() == m => Ok(v.clone()),
            PerBar::Each(v) => Err(NetworkError::Length { field, got: v.len(), expected: m }),
        }
    }
}

/// An anchor as written in a file: the target defaults to the node's start position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FileAnchor {
    /// The node.
    pub node: u32,
    /// Target point (m); the node's start position if absent.
    #[serde(default)]
    pub target: Option<[f64; 3]>,
    /// Spring stiffness (N/m).
    pub stiffness: f64,
}

/// A sliding constraint as written in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FileSliding {
    /// The nodes that slide.
    pub nodes: Vec<u32>,
    /// The geometry they slide on.
    pub on: Constraint,
}

/// NETWORK.json: every key but `nodes` and `bars` is optional. Defaults: rest length 0,
/// stiffness 0, force density 0, prestress 0, anchor target = the node's start position.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NetworkFile {
    /// Node start positions [x, y, z] (m).
    pub nodes: Vec<[f64; 3]>,
    /// Bars as [a, b] node indices.
    pub bars: Vec<[u32; 2]>,
    /// Rest length L0 (m).
    #[serde(default)]
    pub rest_length: Option<PerBar>,
    /// Axial stiffness k (N/m): force = k (L - L0).
    #[serde(default)]
    pub stiffness: Option<PerBar>,
    /// Force density q (N/m): force = q L.
    #[serde(default)]
    pub force_density: Option<PerBar>,
    /// Prestress (N), added to the bar force.
    #[serde(default)]
    pub prestress: Option<PerBar>,
    /// Nodes fixed in all axes.
    #[serde(default)]
    pub fixed: Vec<u32>,
    /// Nodes fixed in some axes.
    #[serde(default)]
    pub supports: Vec<Support>,
    /// Soft anchors.
    #[serde(default)]
    pub anchors: Vec<FileAnchor>,
    /// Nodal loads [fx, fy, fz] (N), one per node.
    #[serde(default)]
    pub loads: Vec<[f64; 3]>,
    /// Loads per area over triangles (gravity, pressure, patches).
    #[serde(default)]
    pub area_loads: Option<AreaLoads>,
    /// Nodes sliding on geometry.
    #[serde(default)]
    pub sliding: Vec<FileSliding>,
}

impl NetworkFile {
    /// Parses NETWORK.json; a syntax or type error names the field by its path
    /// (`nodes[1][2]: invalid type ...`).
    pub fn parse(text: &str) -> Result<Self, String> {
        let de = &mut serde_json::Deserializer::from_str(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            if path == "." {
                e.into_inner().to_string()
            } else {
                format!("{path}: {}", e.into_inner())
            }
        })
    }

    /// Converts to the solver's model, checking lengths (full validation is `Network::validate`).
    pub fn to_network(&self) -> Result<Network, NetworkError> {
        let m = self.bars.len();
        let nodes: Vec<DVec3> = self.nodes.iter().map(|&p| DVec3::from(p)).collect();
        let per =
            |v: &Option<PerBar>, field| v.as_ref().map_or(Ok(vec![0.0; m]), |p| p.expand(field, m));
        let mut net = Network::new(nodes.clone(), self.bars.clone());
        net.rest_length = per(&self.rest_length, "rest_length")?;
        net.stiffness = per(&self.stiffness, "stiffness")?;
        net.force_density = per(&self.force_density, "force_density")?;
        net.prestress = per(&self.prestress, "prestress")?;
        for (i, &f) in self.fixed.iter().enumerate() {
            if f as usize >= nodes.len() {
                return Err(NetworkError::IndexOutOfRange {
                    field: "fixed",
                    element: i,
                    index: f,
                    count: nodes.len(),
                });
            }
            net.fix(f);
        }
        net.supports.extend(self.supports.iter().copied());
        for (i, a) in self.anchors.iter().enumerate() {
            let start = nodes.get(a.node as usize).ok_or(NetworkError::IndexOutOfRange {
                field: "anchors",
                element: i,
                index: a.node,
                count: nodes.len(),
            })?;
            net.anchors.push(Anchor {
                node: a.node,
                target: a.target.unwrap_or(start.to_array()),
                stiffness: a.stiffness,
            });
        }
        net.loads = self.loads.iter().map(|&l| DVec3::from(l)).collect();
        net.area_loads = self.area_loads.clone();
        for s in &self.sliding {
            let g = net.constraint_geometry.len() as u32;
            net.constraint_geometry.push(s.on.clone());
            net.sliding.extend(s.nodes.iter().map(|&n| (n, g)));
        }
        Ok(net)
    }
}

/// RESULT.json of `spaceframe relax`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct NetworkResult {
    /// Equilibrium positions (m).
    pub nodes: Vec<[f64; 3]>,
    /// Bar forces (N, tension positive).
    pub bar_forces: Vec<f64>,
    /// Iterations used.
    pub iterations: usize,
    /// Largest nodal residual (N).
    pub residual: f64,
    /// Whether the tolerance was met.
    pub converged: bool,
}
