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

impl FlatModel {
    /// Flattens a model read from glTF (bars and cladding as they came).
    pub fn from_imported(m: &crate::export::Imported) -> Self {
        let bar_lengths = m
            .bars
            .iter()
            .map(|[a, b]| m.positions[*a as usize].distance(m.positions[*b as usize]) as f32)
            .collect();
        Self {
            positions: m.positions.iter().flat_map(|p| p.as_vec3().to_array()).collect(),
            bars: m.bars.iter().flatten().copied().collect(),
            triangles: m.triangles.iter().flatten().copied().collect(),
            bar_lengths,
            checksum: geometry_checksum(&m.positions, &m.triangles),
        }
    }
}

/// The per-bar properties of an opened file (from its bar property table, by each bar's
/// feature id), flattened for the page: [`BarProps::COLUMNS`] floats per bar.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BarProps {
    /// Values, bar-major; NaN where the file has no value.
    pub values: Vec<f32>,
    /// Enum names per enum column (value -> name).
    pub enums: std::collections::BTreeMap<String, std::collections::BTreeMap<i64, String>>,
}

impl BarProps {
    /// The columns, in order (the names `export::metadata` writes).
    pub const COLUMNS: [&'static str; 8] = {
        use crate::export::metadata::bar_column as c;
        [c::ID, c::KIND, c::PART, c::NODE_A, c::NODE_B, c::LENGTH, c::FORCE, c::SECTION]
    };

    /// The properties of an imported model's bars (empty without a bar table).
    pub fn from_imported(m: &crate::export::Imported) -> Self {
        let Some(t) = &m.bar_table else { return Self::default() };
        let mut values = Vec::with_capacity(m.bars.len() * Self::COLUMNS.len());
        for f in &m.bar_feature {
            for c in Self::COLUMNS {
                let v = f.zip(t.columns.get(c)).and_then(|(row, col)| col.get(row as usize));
                values.push(v.map_or(f32::NAN, |v| *v as f32));
            }
        }
        Self { values, enums: t.enum_names.clone() }
    }

    /// `{"columns": [...], "enums": {"kind": {"0": "top_chord", ...}, ...}}`.
    pub fn legend_json(&self) -> String {
        serde_json::json!({ "columns": Self::COLUMNS, "enums": self.enums }).to_string()
    }
}

/// A double-layer frame flattened for the studio: nodes of both layers, typed bars, the
/// cladding (its triangles index the top nodes, which come first).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlatFrame {
    /// The drawable part (positions, bars, cladding triangles, bar lengths, checksum over the
    /// f64 nodes of both layers and the cladding triangles).
    pub model: FlatModel,
    /// Bar kind per bar: 0 top chord, 1 diagonal, 2 bottom chord.
    pub kinds: Vec<u8>,
    /// Known axial force per bar (N), NaN where unknown.
    pub forces: Vec<f32>,
    /// Stable uid per node (as f64, exact below 2^53).
    pub node_uids: Vec<f64>,
    /// Per bar: for top chords the largest |corner angle - 60 degrees| of the cladding
    /// triangles beside it (degrees), NaN for other bars.
    pub angle_dev: Vec<f32>,
    /// Per bar: the larger valence of its two end nodes in the frame.
    pub valence: Vec<f32>,
    /// Per bar: for top chords the dihedral angle of the cladding across it (degrees,
    /// `envelope::dihedral_deg`; NaN on the boundary), NaN for other bars.
    pub dihedral: Vec<f32>,
}

impl FlatFrame {
    /// Flattens a frame and its cladding. Every pass over the nodes, bars, faces or edges
    /// of the full model runs in chunks (see `crate::tier`).
    pub fn new(frame: &crate::frame::Frame, cladding: &Surface) -> Self {
        let triangles = cladding.mesh.triangles();
        let mut positions = Vec::with_capacity(3 * frame.nodes.len());
        crate::tier::in_chunks(frame.nodes.len(), |r| {
            positions.extend(frame.nodes[r].iter().flat_map(|p| p.as_vec3().to_array()))
        });
        let bars = per_bar(frame);
        let model = FlatModel {
            positions,
            bars: bars.ends,
            triangles: triangles.iter().flatten().copied().collect(),
            bar_lengths: bars.lengths,
            checksum: frame_checksum(frame, cladding),
        };
        let node_uids = frame.node_uid.iter().map(|u| u.0 as f64).collect();
        let mut dihedral = vec![f32::NAN; frame.bars.len()];
        for (slot, d) in dihedral.iter_mut().zip(crate::envelope::dihedral_deg(cladding)) {
            *slot = d as f32;
        }
        Self {
            model,
            kinds: bars.kinds,
            forces: bars.forces,
            node_uids,
            angle_dev: angle_deviations(cladding, frame.bars.len()),
            valence: bars.valence,
            dihedral,
        }
    }
}

/// The per-bar columns of a [`FlatFrame`] from the frame's own: ends, lengths, kinds,
/// forces and the larger valence of the two ends.
struct PerBar {
    ends: Vec<u32>,
    lengths: Vec<f32>,
    kinds: Vec<u8>,
    forces: Vec<f32>,
    valence: Vec<f32>,
}

fn per_bar(frame: &crate::frame::Frame) -> PerBar {
    use crate::frame::BarKind;
    let n = frame.bars.len();
    let mut node_valence = vec![0u32; frame.nodes.len()];
    crate::tier::in_chunks(n, |r| {
        for [a, b] in &frame.bars[r] {
            node_valence[a.index()] += 1;
            node_valence[b.index()] += 1;
        }
    });
    let mut out = PerBar {
        ends: Vec::with_capacity(2 * n),
        lengths: Vec::with_capacity(n),
        kinds: Vec::with_capacity(n),
        forces: Vec::with_capacity(n),
        valence: Vec::with_capacity(n),
    };
    crate::tier::in_chunks(n, |r| {
        for b in r {
            let [p, q] = frame.bars[b];
            out.ends.extend([p.0, q.0]);
            out.lengths.push(frame.length(b) as f32);
            out.kinds.push(match frame.kind[b] {
                BarKind::TopChord => 0,
                BarKind::Diagonal => 1,
                BarKind::BottomChord => 2,
            });
            out.forces.push(frame.force[b].map_or(f32::NAN, |v| v as f32));
            out.valence.push(node_valence[p.index()].max(node_valence[q.index()]) as f32);
        }
    });
    out
}

/// Per bar: for top chords (top chord e is cladding edge e, a frame invariant) the largest
/// |corner angle - 60 degrees| of the cladding triangles beside it, NaN for other bars.
fn angle_deviations(cladding: &Surface, bars: usize) -> Vec<f32> {
    let (mesh, x) = (&cladding.mesh, &cladding.positions);
    let corner_dev = |f: crate::mesh::FaceId| {
        let [a, b, c] = mesh.face_vertices(f).map(|v| x[v.index()]);
        [(a, b, c), (b, c, a), (c, a, b)]
            .iter()
            .map(|(p, q, r)| {
                (crate::geom::det::angle_between(*q - *p, *r - *p).to_degrees() - 60.0).abs()
            })
            .fold(0.0, f64::max)
    };
    let mut face_dev = vec![0.0; mesh.face_count()];
    crate::tier::in_chunks(mesh.face_count(), |r| {
        for f in r {
            face_dev[f] = corner_dev(crate::mesh::FaceId::new(f));
        }
    });
    let mut angle_dev = vec![f32::NAN; bars];
    crate::tier::in_chunks(mesh.edge_count(), |r| {
        for e in r.map(crate::mesh::EdgeId::new) {
            let h = e.halfedge();
            let d = [mesh.face(h), mesh.face(h.twin())]
                .into_iter()
                .flatten()
                .map(|f| face_dev[f.index()])
                .fold(0.0, f64::max);
            angle_dev[e.index()] = d as f32;
        }
    });
    angle_dev
}

/// The checksum of a frame and its cladding, as [`FlatFrame::new`] gives it (the command
/// line's and the GLB's summaries take it alone, without flattening the rest).
pub fn frame_checksum(frame: &crate::frame::Frame, cladding: &Surface) -> u64 {
    let mesh = &cladding.mesh;
    fnv1a(&frame.nodes, mesh.faces().map(|f| mesh.face_vertices(f).map(|v| v.0)))
}

/// FNV-1a (64 bit) over the exact bits of every coordinate and every triangle index: equal
/// checksums mean bit-for-bit equal geometry (the determinism check between native and wasm).
pub fn geometry_checksum(positions: &[glam::DVec3], triangles: &[[u32; 3]]) -> u64 {
    fnv1a(positions, triangles.iter().copied())
}

/// [`geometry_checksum`] over triangles as they come (a mesh's, without collecting them).
fn fnv1a(positions: &[glam::DVec3], triangles: impl Iterator<Item = [u32; 3]>) -> u64 {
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

/// Per bar, how far its midpoint moved between two states of the same frame (m): the
/// studio's colour-by-displacement comparison of two variants. `None` when the node counts
/// differ (the variants do not share a topology).
pub fn bar_displacement(before: &[f32], after: &[f32], bars: &[u32]) -> Option<Vec<f32>> {
    if before.len() != after.len() || bars.iter().any(|i| 3 * *i as usize + 2 >= after.len()) {
        return None;
    }
    let p = |x: &[f32], i: u32| glam::Vec3::from_slice(&x[3 * i as usize..3 * i as usize + 3]);
    Some(
        bars.chunks_exact(2)
            .map(|b| {
                ((p(after, b[0]) + p(after, b[1])) - (p(before, b[0]) + p(before, b[1]))).length()
                    * 0.5
            })
            .collect(),
    )
}
