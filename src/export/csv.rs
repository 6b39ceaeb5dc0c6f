//! CSV of a frame for structural tools: `nodes.csv` (uid, layer, source_uid, x, y, z,
//! part) and `bars.csv` (id, node_a, node_b, type, length, force, part). Coordinates are
//! metres in the model's own z-up frame; node columns of bars are node uids; force is
//! empty where unknown, part where the frame has no parts (a bare surface's).

use serde::{Deserialize, Serialize};

use super::ExportError;
use crate::envelope::Part;
use crate::frame::{BarKind, Frame, Layer};
use crate::mesh::{NodeId, StableId};

/// A row of `nodes.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct NodeRow {
    /// Frame node uid.
    pub uid: u64,
    /// Top or bottom layer.
    pub layer: Layer,
    /// The uid of the cladding vertex (top) or face (bottom) it comes from.
    pub source_uid: u64,
    /// x, m.
    pub x: f64,
    /// y, m.
    pub y: f64,
    /// z, m.
    pub z: f64,
    /// The part of the envelope it belongs to (roof, funnel, side, canopy, seam, bridge).
    pub part: Option<Part>,
}

/// A row of `bars.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BarRow {
    /// Bar index in the frame.
    pub id: usize,
    /// Uid of the first end node.
    pub node_a: u64,
    /// Uid of the second end node.
    pub node_b: u64,
    /// Bar type.
    #[serde(rename = "type")]
    pub kind: BarKind,
    /// Length, m.
    pub length: f64,
    /// Axial force, N (tension positive), when known.
    pub force: Option<f64>,
    /// The part of the envelope it belongs to.
    pub part: Option<Part>,
}

/// The part of every node and every bar of a run's frame (the GLB's property tables hold
/// the same).
pub fn model_parts(model: &crate::pipeline::Model) -> (Vec<Part>, Vec<Part>) {
    let (frame, cladding) = (&model.frame, model.cladding());
    let nodes = super::metadata::node_parts(frame, cladding, Some(&model.face_part));
    let bars = super::metadata::bar_parts(frame, cladding, &nodes);
    (nodes, bars)
}

fn csv_err(e: ::csv::Error) -> ExportError {
    let line = e.position().map_or(0, |p| p.line());
    ExportError::Csv { line, message: e.to_string() }
}

/// The node rows of a frame, with each node's part when `parts` has them.
pub fn node_rows<'a>(
    frame: &'a Frame,
    parts: Option<&'a [Part]>,
) -> impl Iterator<Item = NodeRow> + 'a {
    frame.nodes.iter().enumerate().map(move |(i, p)| {
        let uid = frame.node_uid[i].0;
        NodeRow {
            uid,
            layer: frame.layer(NodeId::new(i)),
            source_uid: uid / 2,
            x: p.x,
            y: p.y,
            z: p.z,
            part: parts.map(|q| q[i]),
        }
    })
}

/// Writes `nodes.csv` (`parts`: per node, from [`model_parts`], or none).
pub fn write_nodes_csv<W: std::io::Write>(
    frame: &Frame,
    parts: Option<&[Part]>,
    out: W,
) -> Result<(), ExportError> {
    let mut w = ::csv::Writer::from_writer(out);
    for row in node_rows(frame, parts) {
        w.serialize(row).map_err(csv_err)?;
    }
    w.flush().map_err(|e| ExportError::Csv { line: 0, message: e.to_string() })
}

/// Writes `bars.csv` (`parts`: per bar, from [`model_parts`], or none).
pub fn write_bars_csv<W: std::io::Write>(
    frame: &Frame,
    parts: Option<&[Part]>,
    out: W,
) -> Result<(), ExportError> {
    let mut w = ::csv::Writer::from_writer(out);
    for (id, [a, b]) in frame.bars.iter().enumerate() {
        let row = BarRow {
            id,
            node_a: frame.node_uid[a.index()].0,
            node_b: frame.node_uid[b.index()].0,
            kind: frame.kind[id],
            length: frame.length(id),
            force: frame.force[id],
            part: parts.map(|q| q[id]),
        };
        w.serialize(row).map_err(csv_err)?;
    }
    w.flush().map_err(|e| ExportError::Csv { line: 0, message: e.to_string() })
}

/// Reads `nodes.csv` back.
pub fn read_nodes_csv<R: std::io::Read>(input: R) -> Result<Vec<NodeRow>, ExportError> {
    ::csv::Reader::from_reader(input).deserialize().map(|r| r.map_err(csv_err)).collect()
}

/// Reads `bars.csv` back.
pub fn read_bars_csv<R: std::io::Read>(input: R) -> Result<Vec<BarRow>, ExportError> {
    ::csv::Reader::from_reader(input).deserialize().map(|r| r.map_err(csv_err)).collect()
}

/// The uid of a frame node (for callers holding a `NodeId`).
pub fn uid(frame: &Frame, n: NodeId) -> StableId {
    frame.node_uid[n.index()]
}
