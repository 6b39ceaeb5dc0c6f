//! Flat, GPU- and transfer-ready buffers of a model: what the worker posts to the page
//! (as transferable typed arrays) and what the renderer draws.

use crate::topology::Surface;

/// One model flattened: f32 positions for drawing, u32 index pairs and triples, one value
/// per bar for "colour by", and a checksum of the exact f64 geometry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlatModel {
    /// x, y, z per node (m).
    pub positions: Vec<f32>,
    /// Two node indices per bar.
    pub bars: Vec<u32>,
    /// Three node indices per cladding triangle.
    pub triangles: Vec<u32>,
    /// Bar lengths (m), the default "colour by".
    pub bar_lengths: Vec<f32>,
    /// [`geometry_checksum`] of the f64 geometry.
    pub checksum: u64,
}

impl FlatModel {
    /// Flattens a surface: its edges are the bars, its faces the cladding.
    pub fn from_surface(s: &Surface) -> Self {
        let positions = s.positions.iter().flat_map(|p| p.as_vec3().to_array()).collect();
        let edges = s.mesh.edge_list();
        let bar_lengths = edges
            .iter()
            .map(|&[a, b]| s.positions[a as usize].distance(s.positions[b as usize]) as f32)
            .collect();
        let triangles = s.mesh.triangles();
        Self {
            positions,
            bars: edges.iter().flatten().copied().collect(),
            triangles: triangles.iter().flatten().copied().collect(),
            bar_lengths,
            checksum: geometry_checksum(&s.positions, &triangles),
        }
    }
}

/// FNV-1a (64 bit) over the exact bits of every coordinate and every triangle index: equal
/// checksums mean bit-for-bit equal geometry (the determinism check between native and wasm).
pub fn geometry_checksum(positions: &[glam::DVec3], triangles: &[[u32; 3]]) -> u64 {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u64;
            h = h.wrapping_mul(PRIME);
        }
    };
    for p in positions {
        for c in p.to_array() {
            eat(&c.to_bits().to_le_bytes());
        }
    }
    for t in triangles {
        for i in t {
            eat(&i.to_le_bytes());
        }
    }
    h
}
