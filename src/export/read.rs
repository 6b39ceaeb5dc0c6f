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
    /// Larger than the limit.
    #[error("the file is {bytes} bytes, more than the {limit} the studio opens")]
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
    #[error("buffer {index} refers to the external file {uri:?}; open a .glb or a .gltf with embedded buffers")]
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
}

/// Reads glTF bytes (at most `limit` bytes).
pub fn read_gltf(bytes: &[u8], limit: usize) -> Result<Imported, ReadError> {
    if bytes.len() > limit {
        return Err(ReadError::TooLarge { bytes: bytes.len(), limit });
    }
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| ReadError::Invalid(e.to_string()))?;
    let mut buffers = Vec::new();
    for b in gltf.document.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| {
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
        buffers.push(data);
    }
    let mut out = Imported::default();
    let scene = gltf.document.default_scene().or_else(|| gltf.document.scenes().next());
    let roots: Vec<gltf::Node> = match scene {
        Some(s) => s.nodes().collect(),
        None => gltf.document.nodes().collect(),
    };
    // Depth first in document order (children pushed reversed onto the stack).
    let mut stack: Vec<(gltf::Node, DMat4)> =
        roots.into_iter().rev().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((node, parent)) = stack.pop() {
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                read_primitive(&prim, &buffers, world, &mut out)?;
            }
        }
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    if out.bars.is_empty() && out.triangles.is_empty() {
        return Err(ReadError::Empty);
    }
    Ok(out)
}

fn read_primitive(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
    world: DMat4,
    out: &mut Imported,
) -> Result<(), ReadError> {
    use gltf::mesh::Mode;
    if prim.mode() == gltf::mesh::Mode::Points {
        return Ok(());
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
        Mode::Lines => out.bars.extend(indices.chunks_exact(2).map(|l| [base + l[0], base + l[1]])),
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
}
