//! `EXT_meshopt_compression` for the GLB writer: buffer views encoded with meshoptimizer's
//! codecs (the `meshopt` crate, native builds only: it compiles C++). Vertex data use the
//! ATTRIBUTES codec at format version 0 (the one the extension specifies), triangle indices
//! the TRIANGLES codec.

use super::ExportError;

/// Encodes `bytes` (elements of `stride` bytes) with the ATTRIBUTES codec, version 0.
pub fn encode_attributes(bytes: &[u8], stride: usize) -> Result<Vec<u8>, ExportError> {
    match stride {
        4 => encode::<4>(bytes),
        8 => encode::<8>(bytes),
        12 => encode::<12>(bytes),
        16 => encode::<16>(bytes),
        _ => Err(ExportError::Json(format!("meshopt: no codec for a {stride}-byte stride"))),
    }
}

fn encode<const N: usize>(bytes: &[u8]) -> Result<Vec<u8>, ExportError> {
    let v: Vec<[u8; N]> =
        bytes.chunks_exact(N).map(|c| c.try_into().expect("chunks of N bytes")).collect();
    meshopt::encoding::encode_vertex_buffer_level(&v, 2, Some(0))
        .map_err(|e| ExportError::Json(format!("meshopt: {e}")))
}

/// Encodes a triangle list with the TRIANGLES codec.
pub fn encode_triangles(indices: &[u32], vertex_count: usize) -> Result<Vec<u8>, ExportError> {
    meshopt::encoding::encode_index_buffer(indices, vertex_count)
        .map_err(|e| ExportError::Json(format!("meshopt: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoded_attributes_decode_to_the_input() {
        let data: Vec<[f32; 3]> = (0..1000).map(|i| [i as f32 * 0.5, 1.0, -(i as f32)]).collect();
        let bytes: Vec<u8> = data.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        let enc = encode_attributes(&bytes, 12).unwrap();
        assert!(enc.len() < bytes.len() / 2, "{} of {}", enc.len(), bytes.len());
        assert_eq!(enc[0], 0xa0, "format version 0");
        let back: Vec<[u8; 12]> = meshopt::encoding::decode_vertex_buffer(&enc, 1000).unwrap();
        assert_eq!(back.concat(), bytes);
    }
}
