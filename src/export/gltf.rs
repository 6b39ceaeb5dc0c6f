//! Binary glTF 2.0 (GLB) of a double-layer frame, written with gltf-json.
//!
//! Layout: one scene, a root node `spaceframe` whose translation is the model centre, and
//! one child node per part: `cladding` (TRIANGLES with POSITION, NORMAL, indices and a
//! translucent double-sided material), `top_chords`, `diagonals`, `bottom_chords` (LINES,
//! two vertices per bar, POSITION and COLOR_0) and `top_nodes`, `bottom_nodes` (POINTS).
//! Positions are relative to the centre (f32 keeps sub-millimetre precision on a 2 km
//! model), in metres, y-up as glTF requires: glTF (X, Y, Z) = (x, z, -y) of our z-up model.
//!
//! Ids ride in `extras`: a bar primitive lists `bar_node_uids` (its bars' end-node uids,
//! two per bar, in vertex order), a node primitive `node_uids`, the cladding `vertex_uids`
//! and `face_uids`. The asset's extras hold the frame metrics and the caller's summary.

use std::borrow::Cow;
use std::collections::BTreeMap;

use glam::DVec3;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::{Deserialize, Serialize};

use super::ExportError;
use crate::colormap::viridis;
use crate::frame::{offset, BarKind, Frame, FrameMetrics};
use crate::topology::Surface;

/// What the bar colours show.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ColorBy {
    /// A fixed colour per bar type.
    #[default]
    Type,
    /// Viridis over the bar lengths of the whole frame.
    Length,
    /// Viridis over the known axial forces (grey where unknown).
    Force,
}

/// The colour of a bar type, RGBA8.
pub fn kind_color(kind: BarKind) -> [u8; 4] {
    match kind {
        BarKind::TopChord => [214, 219, 230, 255],
        BarKind::Diagonal => [240, 150, 60, 255],
        BarKind::BottomChord => [60, 130, 220, 255],
    }
}

/// glTF's y-up frame from our z-up one.
fn y_up(p: DVec3) -> DVec3 {
    DVec3::new(p.x, p.z, -p.y)
}

struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    buffer: json::Index<json::Buffer>,
}

impl Builder {
    fn view(
        &mut self,
        bytes: &[u8],
        target: json::buffer::Target,
    ) -> json::Index<json::buffer::View> {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: self.buffer,
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            extensions: None,
            extras: None,
            name: None,
            target: Some(Valid(target)),
        })
    }

    #[allow(clippy::too_many_arguments)]
    fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        normalized: bool,
        minmax: Option<([f32; 3], [f32; 3])>,
        target: json::buffer::Target,
    ) -> json::Index<json::Accessor> {
        let view = self.view(bytes, target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min: minmax.map(|(lo, _)| json::Value::from(lo.to_vec())),
            max: minmax.map(|(_, hi)| json::Value::from(hi.to_vec())),
            name: None,
            normalized,
            sparse: None,
        })
    }

    fn positions(&mut self, p: &[[f32; 3]]) -> json::Index<json::Accessor> {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for q in p {
            for k in 0..3 {
                lo[k] = lo[k].min(q[k]);
                hi[k] = hi[k].max(q[k]);
            }
        }
        let bytes: Vec<u8> = p.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            p.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            false,
            Some((lo, hi)),
            json::buffer::Target::ArrayBuffer,
        )
    }

    fn mesh(
        &mut self,
        name: &str,
        primitive: json::mesh::Primitive,
        extras: serde_json::Value,
    ) -> Result<json::Index<json::scene::Node>, ExportError> {
        let mesh = self.root.push(json::Mesh {
            extensions: None,
            extras: raw(&extras)?,
            name: Some(name.into()),
            primitives: vec![primitive],
            weights: None,
        });
        Ok(self.root.push(json::Node {
            mesh: Some(mesh),
            name: Some(name.into()),
            ..Default::default()
        }))
    }

    fn material(&mut self, name: &str, rgba: [f32; 4], blend: bool) -> json::Index<json::Material> {
        self.root.push(json::Material {
            name: Some(name.into()),
            alpha_mode: Valid(if blend {
                json::material::AlphaMode::Blend
            } else {
                json::material::AlphaMode::Opaque
            }),
            double_sided: true,
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(rgba),
                metallic_factor: json::material::StrengthFactor(0.0),
                roughness_factor: json::material::StrengthFactor(0.7),
                ..Default::default()
            },
            ..Default::default()
        })
    }
}

fn raw(v: &serde_json::Value) -> Result<json::Extras, ExportError> {
    Ok(Some(serde_json::value::to_raw_value(v).map_err(|e| ExportError::Json(e.to_string()))?))
}

fn primitive(
    attributes: Vec<(json::mesh::Semantic, json::Index<json::Accessor>)>,
    indices: Option<json::Index<json::Accessor>>,
    material: Option<json::Index<json::Material>>,
    mode: json::mesh::Mode,
) -> json::mesh::Primitive {
    json::mesh::Primitive {
        attributes: attributes.into_iter().map(|(s, a)| (Valid(s), a)).collect::<BTreeMap<_, _>>(),
        extensions: None,
        extras: None,
        indices,
        material,
        mode: Valid(mode),
        targets: None,
    }
}

/// A pipeline run as GLB bytes, the same everywhere (the command line, the studio's
/// download, the tests): the frame, its cladding and metrics, and the run's summary
/// (scenario, checksum, levels, counts) in the asset's extras. No timings go in, so the
/// bytes depend on the geometry alone.
pub fn model_glb(
    model: &crate::pipeline::Model,
    color_by: ColorBy,
) -> Result<Vec<u8>, ExportError> {
    let r = &model.report;
    let checksum = crate::buffers::FlatFrame::new(&model.frame, &model.smoothed).model.checksum;
    let summary = serde_json::json!({
        "scenario": r.scenario, "checksum": format!("{checksum:016x}"), "levels": r.levels,
        "funnels": r.funnels, "bridges": r.bridges, "nodes": r.nodes, "bars": r.bars,
    });
    frame_glb(&model.frame, &model.smoothed, &r.frame, color_by, summary)
}

/// Writes the frame, its cladding and metrics as GLB bytes; `summary` goes into the asset's
/// extras next to the metrics (the scenario summary of the pipeline, or `null`).
pub fn frame_glb(
    frame: &Frame,
    cladding: &Surface,
    metrics: &FrameMetrics,
    color_by: ColorBy,
    summary: serde_json::Value,
) -> Result<Vec<u8>, ExportError> {
    if frame.nodes.is_empty() {
        return Err(ExportError::Empty);
    }
    let (lo, hi) = frame.nodes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
        (a.min(y_up(*p)), b.max(y_up(*p)))
    });
    let centre = ((lo + hi) * 0.5).round();
    let local = |p: DVec3| (y_up(p) - centre).as_vec3().to_array();

    let mut root = json::Root::default();
    let buffer = root.push(json::Buffer {
        byte_length: USize64(0),
        extensions: None,
        extras: None,
        name: None,
        uri: None,
    });
    let mut b = Builder { root, bin: Vec::new(), buffer };
    let mut children = Vec::new();

    // Cladding: indexed triangles with unit vertex normals.
    let (mesh, x) = (&cladding.mesh, &cladding.positions);
    let fnorm = offset::face_normals(mesh, x);
    let vnorm = offset::vertex_normals(mesh, &fnorm);
    let pos: Vec<[f32; 3]> = x.iter().map(|p| local(*p)).collect();
    let nrm: Vec<u8> = vnorm
        .iter()
        .flat_map(|n| {
            let m = if *n == DVec3::ZERO { DVec3::Z } else { *n };
            y_up(m).normalize().as_vec3().to_array()
        })
        .flat_map(|c| c.to_le_bytes())
        .collect();
    let idx: Vec<u8> = mesh.triangles().iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
    let p_acc = b.positions(&pos);
    let n_acc = b.accessor(
        &nrm,
        pos.len(),
        json::accessor::ComponentType::F32,
        json::accessor::Type::Vec3,
        false,
        None,
        json::buffer::Target::ArrayBuffer,
    );
    let i_acc = b.accessor(
        &idx,
        3 * mesh.face_count(),
        json::accessor::ComponentType::U32,
        json::accessor::Type::Scalar,
        false,
        None,
        json::buffer::Target::ElementArrayBuffer,
    );
    let glass = b.material("cladding", [0.78, 0.84, 0.9, 0.35], true);
    let prim = primitive(
        vec![(json::mesh::Semantic::Positions, p_acc), (json::mesh::Semantic::Normals, n_acc)],
        Some(i_acc),
        Some(glass),
        json::mesh::Mode::Triangles,
    );
    let extras =
        serde_json::json!({ "vertex_uids": mesh.vertex_uids(), "face_uids": mesh.face_uids() });
    children.push(b.mesh("cladding", prim, extras)?);

    // Bars: one LINES primitive per type, two vertices per bar so colours are per bar.
    let lengths: Vec<f64> = (0..frame.bars.len()).map(|i| frame.length(i)).collect();
    let range = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
    };
    let (l0, l1) = range(&mut lengths.iter().copied());
    let (f0, f1) = range(&mut frame.force.iter().flatten().copied());
    let scale =
        |v: f64, lo: f64, hi: f64| if hi > lo { ((v - lo) / (hi - lo)) as f32 } else { 0.5 };
    let line_material = b.material("bars", [1.0, 1.0, 1.0, 1.0], false);
    for kind in BarKind::ALL {
        let bars: Vec<usize> = (0..frame.bars.len()).filter(|i| frame.kind[*i] == kind).collect();
        if bars.is_empty() {
            continue;
        }
        let mut pos = Vec::with_capacity(2 * bars.len());
        let mut col = Vec::with_capacity(8 * bars.len());
        let mut uids = Vec::with_capacity(2 * bars.len());
        for &i in &bars {
            let rgba = match color_by {
                ColorBy::Type => kind_color(kind),
                ColorBy::Length => viridis(scale(lengths[i], l0, l1)).to_be_bytes(),
                ColorBy::Force => {
                    viridis(frame.force[i].map_or(f32::NAN, |f| scale(f, f0, f1))).to_be_bytes()
                }
            };
            for n in frame.bars[i] {
                pos.push(local(frame.nodes[n.index()]));
                col.extend_from_slice(&rgba);
                uids.push(frame.node_uid[n.index()]);
            }
        }
        let p_acc = b.positions(&pos);
        let c_acc = b.accessor(
            &col,
            pos.len(),
            json::accessor::ComponentType::U8,
            json::accessor::Type::Vec4,
            true,
            None,
            json::buffer::Target::ArrayBuffer,
        );
        let prim = primitive(
            vec![
                (json::mesh::Semantic::Positions, p_acc),
                (json::mesh::Semantic::Colors(0), c_acc),
            ],
            None,
            Some(line_material),
            json::mesh::Mode::Lines,
        );
        let name = format!("{}s", kind.name());
        children.push(b.mesh(
            &name,
            prim,
            serde_json::json!({ "kind": kind, "bar_node_uids": uids }),
        )?);
    }

    // Nodes: POINTS per layer.
    for (name, range) in
        [("top_nodes", 0..frame.top_count), ("bottom_nodes", frame.top_count..frame.nodes.len())]
    {
        if range.is_empty() {
            continue;
        }
        let pos: Vec<[f32; 3]> = frame.nodes[range.clone()].iter().map(|p| local(*p)).collect();
        let p_acc = b.positions(&pos);
        let prim = primitive(
            vec![(json::mesh::Semantic::Positions, p_acc)],
            None,
            Some(line_material),
            json::mesh::Mode::Points,
        );
        children.push(b.mesh(
            name,
            prim,
            serde_json::json!({ "node_uids": &frame.node_uid[range] }),
        )?);
    }

    let top = b.root.push(json::Node {
        name: Some("spaceframe".into()),
        translation: Some(centre.as_vec3().to_array()),
        children: Some(children),
        ..Default::default()
    });
    let scene = b.root.push(json::Scene {
        extensions: None,
        extras: None,
        name: Some("spaceframe".into()),
        nodes: vec![top],
    });
    b.root.scene = Some(scene);
    while b.bin.len() % 4 != 0 {
        b.bin.push(0);
    }
    b.root.buffers[0].byte_length = USize64::from(b.bin.len());
    b.root.asset = json::Asset {
        generator: Some(format!("spaceframe {}", env!("CARGO_PKG_VERSION"))),
        version: "2.0".into(),
        extras: raw(
            &serde_json::json!({ "units": "m", "up": "y (model z)", "centre_m": [centre.x, -centre.z, centre.y], "color_by": color_by, "metrics": metrics, "summary": summary }),
        )?,
        ..Default::default()
    };
    let json_string =
        json::serialize::to_string(&b.root).map_err(|e| ExportError::Json(e.to_string()))?;
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header { magic: *b"glTF", version: 2, length: 0 },
        json: Cow::Owned(json_string.into_bytes()),
        bin: Some(Cow::Owned(b.bin)),
    };
    let bytes = glb.to_vec().map_err(|e| ExportError::Json(e.to_string()))?;
    if bytes.len() > u32::MAX as usize {
        return Err(ExportError::TooLarge { bytes: bytes.len() });
    }
    Ok(bytes)
}
