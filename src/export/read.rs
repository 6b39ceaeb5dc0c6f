//! Reading glTF 2.0 (GLB, or .gltf with embedded base64 buffers) from any tool, for the
//! studio's "open a model": every triangle primitive becomes cladding, every line primitive
//! bars, with node transforms applied and glTF's y-up turned back into our z-up
//! (x, y, z) = (X, -Z, Y).

use base64::Engine;
use glam::{DMat4, DVec3};
use thiserror::Error;

/// Why a file cannot be opened.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ReadError {
    /// Larger than the limit (`bytes` is what was seen: the whole size, or a download's
    /// length so far when it was stopped).
    #[error(
        "the file has {bytes} bytes or more, over the {limit} bytes ({} MiB) the studio opens",
        limit >> 20
    )]
    TooLarge {
        /// Its size.
        bytes: usize,
        /// The limit.
        limit: usize,
    },
    /// Not parseable or invalid glTF.
    #[error("not a valid glTF 2.0 file: {0}")]
    Invalid(String),
    /// A buffer lives in another file.
    #[error(
        "buffer {index} refers to the external file {uri:?}; \
         open a .glb or a .gltf with embedded buffers"
    )]
    External {
        /// The buffer.
        index: usize,
        /// Its URI.
        uri: String,
    },
    /// Nothing drawable.
    #[error("the file has no triangle or line primitives to show")]
    Empty,
}

/// A model read from glTF: positions (z-up, m), bars (line segments) and triangles, both as
/// indices into the positions.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Imported {
    /// Node positions.
    pub positions: Vec<DVec3>,
    /// Bars (two position indices each).
    pub bars: Vec<[u32; 2]>,
    /// Triangles (three position indices each).
    pub triangles: Vec<[u32; 3]>,
    /// Meshes and primitives seen.
    pub primitives: usize,
    /// Per bar, its feature id (`_FEATURE_ID_0` of its first vertex or its instance) when
    /// the file has them: the row of the bar's property table.
    pub bar_feature: Vec<Option<u32>>,
    /// The property table the bars' feature ids point into (`EXT_structural_metadata`).
    pub bar_table: Option<PropertyTable>,
}

/// A property table read from `EXT_structural_metadata`: numeric and enum columns as f64
/// (enum columns hold the stored value; `enum_names` maps it to its name).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PropertyTable {
    /// Table name.
    pub name: String,
    /// Rows.
    pub count: usize,
    /// Columns by property name (`NaN` where a value equals the property's `noData`).
    pub columns: std::collections::BTreeMap<String, Vec<f64>>,
    /// For enum columns: value -> name.
    pub enum_names: std::collections::BTreeMap<String, std::collections::BTreeMap<i64, String>>,
}

/// Reads glTF bytes (at most `limit` bytes).
pub fn read_gltf(bytes: &[u8], limit: usize) -> Result<Imported, ReadError> {
    if bytes.len() > limit {
        return Err(ReadError::TooLarge { bytes: bytes.len(), limit });
    }
    super::read_ext::check_glb(bytes)?;
    super::read_ext::check_json(bytes)?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| ReadError::Invalid(e.to_string()))?;
    let buffers = gltf
        .document
        .buffers()
        .map(|b| buffer_data(&b, gltf.blob.as_deref()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Imported::default();
    walk_scene(&gltf.document, &buffers, &mut out)?;
    if out.bars.is_empty() && out.triangles.is_empty() {
        return Err(ReadError::Empty);
    }
    out.bar_feature.resize(out.bars.len(), None);
    if out.bar_feature.iter().any(Option::is_some) {
        out.bar_table = super::read_ext::bar_table(&gltf.document, &buffers)?;
    } else {
        out.bar_feature.clear();
    }
    Ok(out)
}

/// A buffer's bytes: the BIN chunk or a base64 data URI (external files are refused).
fn buffer_data(b: &gltf::Buffer, blob: Option<&[u8]>) -> Result<Vec<u8>, ReadError> {
    let data = match b.source() {
        gltf::buffer::Source::Bin => blob.map(<[u8]>::to_vec).ok_or_else(|| {
            ReadError::Invalid("a buffer points at the BIN chunk, which is missing".into())
        })?,
        gltf::buffer::Source::Uri(uri) => {
            match uri.strip_prefix("data:").and_then(|r| r.split_once(";base64,")) {
                Some((_, data)) => base64::engine::general_purpose::STANDARD
                    .decode(data)
                    .map_err(|e| ReadError::Invalid(format!("buffer {}: {e}", b.index())))?,
                None => {
                    return Err(ReadError::External {
                        index: b.index(),
                        uri: uri.chars().take(80).collect(),
                    })
                }
            }
        }
    };
    if data.len() < b.length() {
        return Err(ReadError::Invalid(format!(
            "buffer {} holds {} bytes, fewer than its byteLength {}",
            b.index(),
            data.len(),
            b.length()
        )));
    }
    Ok(data)
}

/// Reads every mesh of the default scene (or the first, or with no scene every node that
/// is nobody's child) into `out`, depth first in document order, with the nodes'
/// transforms applied.
fn walk_scene(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
    out: &mut Imported,
) -> Result<(), ReadError> {
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => {
            let mut child = vec![false; doc.nodes().len()];
            doc.nodes().flat_map(|n| n.children()).for_each(|c| child[c.index()] = true);
            doc.nodes().filter(|n| !child[n.index()]).collect()
        }
    };
    // Children pushed reversed onto the stack.
    let mut stack: Vec<(gltf::Node, DMat4)> =
        roots.into_iter().rev().map(|n| (n, DMat4::IDENTITY)).collect();
    // glTF nodes form a forest; a file whose nodes repeat (a cycle, or a node under two
    // parents) is refused instead of walked forever (found by fuzzing).
    let mut seen = vec![false; doc.nodes().len()];
    while let Some((node, parent)) = stack.pop() {
        if std::mem::replace(&mut seen[node.index()], true) {
            return Err(ReadError::Invalid(format!(
                "node {} appears twice in the scene graph (a cycle or two parents)",
                node.index()
            )));
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            match super::read_ext::instances(doc, &node, buffers)? {
                Some(inst) => super::read_ext::read_instanced(&mesh, &inst, buffers, world, out)?,
                None => {
                    for prim in mesh.primitives() {
                        read_primitive(&prim, buffers, world, out)?;
                    }
                }
            }
        }
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    Ok(())
}

pub(super) fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    world: DMat4,
    out: &mut Imported,
) -> Result<(), ReadError> {
    use gltf::mesh::Mode;
    if prim.mode() == gltf::mesh::Mode::Points {
        return Ok(());
    }
    super::read_ext::check_primitive_types(prim)?;
    for a in prim.attributes().map(|(_, a)| a).chain(prim.indices()) {
        super::read_ext::check_accessor(&a, buffers)?;
    }
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let Some(positions) = reader.read_positions() else { return Ok(()) };
    let base = out.positions.len() as u32;
    let n0 = out.positions.len();
    out.positions.extend(positions.map(|p| {
        let q = world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
        DVec3::new(q.x, -q.z, q.y)
    }));
    let count = (out.positions.len() - n0) as u32;
    let indices: Vec<u32> = match reader.read_indices() {
        Some(i) => i.into_u32().collect(),
        None => (0..count).collect(),
    };
    if let Some(bad) = indices.iter().find(|i| **i >= count) {
        return Err(ReadError::Invalid(format!(
            "mesh {} has index {bad} but {count} vertices",
            prim.index()
        )));
    }
    out.primitives += 1;
    match prim.mode() {
        Mode::Triangles => out
            .triangles
            .extend(indices.chunks_exact(3).map(|t| [base + t[0], base + t[1], base + t[2]])),
        Mode::TriangleStrip => {
            out.triangles.extend(indices.windows(3).enumerate().map(|(k, t)| {
                if k % 2 == 0 {
                    [base + t[0], base + t[1], base + t[2]]
                } else {
                    [base + t[1], base + t[0], base + t[2]]
                }
            }))
        }
        Mode::TriangleFan => out.triangles.extend(
            indices.windows(2).skip(1).map(|t| [base + indices[0], base + t[0], base + t[1]]),
        ),
        Mode::Lines => {
            let ids = super::read_ext::feature_ids(prim, buffers)?;
            out.bar_feature.resize(out.bars.len(), None);
            for l in indices.chunks_exact(2) {
                out.bars.push([base + l[0], base + l[1]]);
                out.bar_feature.push(ids.as_ref().and_then(|v| v.get(l[0] as usize).copied()));
            }
        }
        Mode::LineStrip => out.bars.extend(indices.windows(2).map(|l| [base + l[0], base + l[1]])),
        Mode::LineLoop => {
            out.bars.extend(indices.windows(2).map(|l| [base + l[0], base + l[1]]));
            if let (Some(a), Some(b)) = (indices.last(), indices.first()) {
                out.bars.push([base + a, base + b]);
            }
        }
        Mode::Points => {} // skipped above
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_frame_glb_reads_back_in_model_coordinates() {
        let s = crate::demo::test_surface(4, 2.0).unwrap();
        let frame = crate::frame::double_layer(&s, &vec![1.0; s.positions.len()]).unwrap();
        let m = crate::frame::frame_metrics(&frame, &s, 0.005);
        let glb = crate::export::frame_glb(
            &frame,
            &s,
            &m,
            crate::export::ColorBy::Type,
            serde_json::Value::Null,
        )
        .unwrap();
        let back = read_gltf(&glb, 1 << 30).unwrap();
        assert_eq!(back.bars.len(), frame.bars.len());
        assert_eq!(back.triangles.len(), s.mesh.face_count());
        // The first cladding vertex comes back where it was (f32 precision).
        assert!(
            back.positions[0].distance(s.positions[0]) < 1e-4,
            "{} vs {}",
            back.positions[0],
            s.positions[0]
        );
        assert!(matches!(read_gltf(&glb, 100), Err(ReadError::TooLarge { .. })));
        assert!(matches!(read_gltf(br#"{"asset": 3}"#, 1000), Err(ReadError::Invalid(_))));
        let external =
            br#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 12, "uri": "x.bin"}]}"#;
        assert!(matches!(read_gltf(external, 1000), Err(ReadError::External { index: 0, .. })));
    }

    #[test]
    fn tubes_and_lines_read_back_with_their_property_table() {
        use crate::export::{write_glb, GlbModel, GlbOptions, Members};
        let s = crate::demo::test_surface(4, 2.0).unwrap();
        let frame = crate::frame::double_layer(&s, &vec![1.0; s.positions.len()]).unwrap();
        let m = crate::frame::frame_metrics(&frame, &s, 0.005);
        for members in [Members::Lines, Members::Tubes] {
            let model = GlbModel {
                frame: &frame,
                cladding: &s,
                metrics: &m,
                sections: Default::default(),
                face_part: None,
                summary: serde_json::Value::Null,
            };
            let glb = write_glb(&model, GlbOptions { members, ..Default::default() }).unwrap();
            let back = read_gltf(&glb, 1 << 30).unwrap();
            assert_eq!(back.bars.len(), frame.bars.len(), "{members:?}");
            let table = back.bar_table.as_ref().expect("a bar table");
            assert_eq!((table.name.as_str(), table.count), ("bars", frame.bars.len()));
            for (k, [a, b]) in back.bars.iter().enumerate() {
                let row = back.bar_feature[k].expect("every bar has a feature id") as usize;
                let [i, j] = frame.bars[row].map(|n| frame.nodes[n.index()]);
                let (p, q) = (back.positions[*a as usize], back.positions[*b as usize]);
                assert!(p.distance(i) < 1e-3 && q.distance(j) < 1e-3, "{members:?} bar {row}");
                let length = table.columns["length"][row];
                assert!((length - frame.length(row)).abs() < 1e-5);
                let kind = table.columns["kind"][row] as i64;
                assert_eq!(table.enum_names["kind"][&kind], frame.kind[row].name());
                assert_eq!(table.columns["id"][row], row as f64);
                let a_uid = table.columns[crate::export::metadata::bar_column::NODE_A][row];
                assert_eq!(a_uid, frame.node_uid[frame.bars[row][0].index()].0 as f64);
                assert!(table.columns["force"][row].is_nan(), "no forces on a bare frame");
            }
        }
    }
}
