//! Per-bar and per-node properties in the glTF standard for them: `EXT_structural_metadata`
//! property tables (one row per bar, one per node, in frame order) that `EXT_mesh_features`
//! (lines, points) and `EXT_instance_features` (instanced tubes and balls) index by feature
//! id. Any tool that reads the standard gets the same ids and values the studio shows.

use serde_json::{json, Value};

use crate::envelope::{vertex_parts, Part};
use crate::frame::{BarKind, Frame, Sections};
use crate::mesh::NodeId;
use crate::topology::Surface;

/// Written where a bar's force is unknown (the table's `noData`).
pub const NO_FORCE: f32 = f32::MAX;

/// One property column: its schema entry and its little-endian values.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Property name.
    pub name: &'static str,
    /// Its class property definition.
    pub schema: Value,
    /// Values, tightly packed.
    pub bytes: Vec<u8>,
    /// Bytes per value.
    pub stride: usize,
}

/// A property table of one class.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Table name (`bars`, `nodes`).
    pub name: &'static str,
    /// Class (`bar`, `node`).
    pub class: &'static str,
    /// Rows.
    pub count: usize,
    /// Columns.
    pub columns: Vec<Column>,
}

fn column<T: Copy, const N: usize>(
    name: &'static str,
    schema: Value,
    values: impl Iterator<Item = T>,
    to_bytes: fn(T) -> [u8; N],
) -> Column {
    Column { name, schema, bytes: values.flat_map(to_bytes).collect(), stride: N }
}

/// An enum column: one byte per value, or four when `wide` (meshopt's codec only takes
/// 4-byte strides, and a run of equal 4-byte values encodes to almost nothing).
fn enum_column(
    name: &'static str,
    schema: Value,
    values: impl Iterator<Item = u8>,
    wide: bool,
) -> Column {
    if wide {
        column(name, schema, values.map(u32::from), u32::to_le_bytes)
    } else {
        column(name, schema, values, u8::to_le_bytes)
    }
}

fn scalar(component: &str, description: &str) -> Value {
    json!({ "type": "SCALAR", "componentType": component, "description": description })
}

fn enumerated(enum_type: &str, description: &str) -> Value {
    json!({ "type": "ENUM", "enumType": enum_type, "description": description })
}

/// The schema's enums: bar kinds, parts and layers, with the values files store (as UINT8,
/// or UINT32 when `wide`).
pub fn enums(wide: bool) -> Value {
    let value_type = if wide { "UINT32" } else { "UINT8" };
    let values = |names: Vec<&str>| -> Value {
        let v: Vec<Value> =
            names.iter().enumerate().map(|(i, n)| json!({ "name": n, "value": i })).collect();
        json!({ "valueType": value_type, "values": v })
    };
    json!({
        "bar_kind": values(BarKind::ALL.iter().map(|k| k.name()).collect()),
        "part": values(Part::ALL.iter().map(|p| p.name()).collect()),
        "layer": values(vec!["top", "bottom"]),
    })
}

/// The file value of a bar kind (its index in [`BarKind::ALL`]).
pub fn kind_value(kind: BarKind) -> u8 {
    BarKind::ALL.iter().position(|k| *k == kind).expect("every kind is listed") as u8
}

/// The part of every frame node: a top node has its cladding vertex's part, a bottom node
/// its face's. Without face parts (a bare surface) everything is roof.
pub fn node_parts(frame: &Frame, cladding: &Surface, face_part: Option<&[Part]>) -> Vec<Part> {
    let Some(face_part) = face_part else { return vec![Part::Roof; frame.nodes.len()] };
    let mut parts = vertex_parts(cladding, face_part);
    parts.extend_from_slice(face_part);
    parts
}

/// The part of every bar: a top or bottom chord lies in the parts of the faces beside its
/// cladding edge (a seam when they differ), a diagonal in its face's part.
pub fn bar_parts(frame: &Frame, cladding: &Surface, node_part: &[Part]) -> Vec<Part> {
    let edges: Vec<_> = cladding.mesh.edges().collect();
    let part = |n: NodeId| node_part[n.index()];
    frame
        .bars
        .iter()
        .zip(&frame.kind)
        .enumerate()
        .map(|(b, ([i, j], kind))| match kind {
            BarKind::TopChord if b < edges.len() => {
                let h = edges[b].halfedge();
                let faces = [h, h.twin()].map(|h| cladding.mesh.face(h));
                match faces {
                    [Some(f), Some(g)] => {
                        Part::join(part(frame.bottom_node(f)), part(frame.bottom_node(g)))
                    }
                    [Some(f), None] | [None, Some(f)] => part(frame.bottom_node(f)),
                    [None, None] => Part::join(part(*i), part(*j)),
                }
            }
            BarKind::Diagonal => part(*i),
            _ => Part::join(part(*i), part(*j)),
        })
        .collect()
}

/// The bar table's column names: written here, read back by `read` and `buffers::BarProps`.
pub mod bar_column {
    /// Bar index (bars.csv id).
    pub const ID: &str = "id";
    /// Uid of the first node.
    pub const NODE_A: &str = "node_a";
    /// Uid of the second node.
    pub const NODE_B: &str = "node_b";
    /// Member type.
    pub const KIND: &str = "kind";
    /// Envelope part.
    pub const PART: &str = "part";
    /// Length, m.
    pub const LENGTH: &str = "length";
    /// Length bin within its kind.
    pub const LENGTH_BIN: &str = "length_bin";
    /// Relaxed axial force, N.
    pub const FORCE: &str = "force";
    /// Section diameter, m.
    pub const SECTION: &str = "section";
}

/// The bar table: id, end node uids, kind, part, length, length bin (5 mm bins within its
/// kind, as the metrics count them), relaxed force and section diameter; enums `wide` or
/// not (see [`enums`]).
pub fn bar_table(
    frame: &Frame,
    parts: &[Part],
    sections: &Sections,
    bin_tol: f64,
    wide: bool,
) -> Table {
    let n = frame.bars.len();
    let lengths: Vec<f64> = (0..n).map(|b| frame.length(b)).collect();
    let mut bins = vec![0u32; n];
    for kind in BarKind::ALL {
        let idx: Vec<usize> = (0..n).filter(|b| frame.kind[*b] == kind).collect();
        let l: Vec<f64> = idx.iter().map(|b| lengths[*b]).collect();
        for (b, bin) in idx.iter().zip(crate::metrics::bin_index(&l, bin_tol)) {
            bins[*b] = bin;
        }
    }
    let uid = |k: usize| move |b: &[NodeId; 2]| frame.node_uid[b[k].index()].0 as u32;
    let mut force = scalar("FLOAT32", "relaxed axial force, N, tension positive");
    force["noData"] = json!(NO_FORCE);
    let columns = vec![
        column(
            bar_column::ID,
            scalar("UINT32", "bar index (bars.csv id)"),
            0..n as u32,
            u32::to_le_bytes,
        ),
        column(
            bar_column::NODE_A,
            scalar("UINT32", "uid of the first node"),
            frame.bars.iter().map(uid(0)),
            u32::to_le_bytes,
        ),
        column(
            bar_column::NODE_B,
            scalar("UINT32", "uid of the second node"),
            frame.bars.iter().map(uid(1)),
            u32::to_le_bytes,
        ),
        enum_column(
            bar_column::KIND,
            enumerated("bar_kind", "member type"),
            frame.kind.iter().map(|k| kind_value(*k)),
            wide,
        ),
        enum_column(
            bar_column::PART,
            enumerated("part", "envelope part"),
            parts.iter().map(|p| *p as u8),
            wide,
        ),
        column(
            bar_column::LENGTH,
            scalar("FLOAT32", "length, m"),
            lengths.iter().map(|l| *l as f32),
            f32::to_le_bytes,
        ),
        column(
            bar_column::LENGTH_BIN,
            scalar("UINT32", "length bin within its kind"),
            bins.into_iter(),
            u32::to_le_bytes,
        ),
        column(
            bar_column::FORCE,
            force,
            frame.force.iter().map(|f| f.map_or(NO_FORCE, |f| f as f32)),
            f32::to_le_bytes,
        ),
        column(
            bar_column::SECTION,
            scalar("FLOAT32", "outer diameter, m"),
            frame.kind.iter().map(|k| sections.diameter(*k) as f32),
            f32::to_le_bytes,
        ),
    ];
    Table { name: "bars", class: "bar", count: n, columns }
}

/// The node table: uid (bars.csv / nodes.csv), layer and part.
pub fn node_table(frame: &Frame, parts: &[Part], wide: bool) -> Table {
    let n = frame.nodes.len();
    let layer = (0..n).map(|i| u8::from(i >= frame.top_count));
    let columns = vec![
        column(
            "uid",
            scalar("UINT32", "node uid (nodes.csv)"),
            frame.node_uid.iter().map(|u| u.0 as u32),
            u32::to_le_bytes,
        ),
        enum_column("layer", enumerated("layer", "top or bottom layer"), layer, wide),
        enum_column(
            "part",
            enumerated("part", "envelope part"),
            parts.iter().map(|p| *p as u8),
            wide,
        ),
    ];
    Table { name: "nodes", class: "node", count: n, columns }
}

/// The schema's classes for `tables`.
pub fn classes(tables: &[Table]) -> Value {
    let mut classes = serde_json::Map::new();
    for t in tables {
        let props: serde_json::Map<String, Value> =
            t.columns.iter().map(|c| (c.name.to_string(), c.schema.clone())).collect();
        classes.insert(t.class.into(), json!({ "name": t.name, "properties": props }));
    }
    Value::Object(classes)
}
