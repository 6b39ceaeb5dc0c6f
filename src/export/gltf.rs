//! Binary glTF 2.0 (GLB) of a double-layer frame, written with gltf-json.
//!
//! Layout: one scene, a root node `spaceframe` whose translation is the model centre, and
//! one child node per part: `cladding` (TRIANGLES with POSITION, NORMAL, indices and a
//! translucent double-sided material), `top_chords`, `diagonals`, `bottom_chords` (LINES,
//! two vertices per bar, POSITION and COLOR_0) and `top_nodes`, `bottom_nodes` (POINTS).
//! Positions are relative to the centre (f32 keeps sub-millimetre precision on a 2 km
//! model), in metres, y-up as glTF requires: glTF (X, Y, Z) = (x, z, -y) of our z-up model.
//!
//! With [`Members::Tubes`] the bars are instanced tubes and the nodes instanced balls
//! (`EXT_mesh_gpu_instancing`) instead of lines and points.
//!
//! Ids and properties follow the glTF standard: `EXT_structural_metadata` holds a bar table
//! and a node table ([`metadata`]), and every line vertex or instance carries its row as
//! `_FEATURE_ID_0` (`EXT_mesh_features`, `EXT_instance_features`). `extras` keep the same
//! uids for older readers (a bar primitive lists `bar_node_uids`, a node primitive
//! `node_uids`, the cladding `vertex_uids` and `face_uids`), and the asset's extras hold
//! the frame metrics and the caller's summary. With `meshopt` every vertex, instance and
//! table view is encoded with `EXT_meshopt_compression` (required, with a fallback buffer).

use std::borrow::Cow;
use std::collections::BTreeMap;

use glam::DVec3;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::{Deserialize, Serialize};

use super::{members, metadata, ExportError};
use crate::colormap::viridis;
use crate::envelope::Part;
use crate::frame::{offset, BarKind, Frame, FrameMetrics, Sections};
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

/// Where a view's bytes go: as they are, or meshopt-encoded with a fallback layout.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Codec {
    /// Vertex attributes or table columns (ATTRIBUTES codec), elements of this many bytes.
    Attributes(usize),
    /// A triangle list of u32 indices into this many vertices (TRIANGLES codec).
    Triangles(usize),
    /// Unit quaternions as normalised i16 x 4, through meshopt's QUATERNION filter with
    /// this many bits.
    Quaternion(i32),
    /// f32 x 3 through meshopt's EXPONENTIAL filter: mantissa bits, and whether each
    /// component shares one exponent over all elements (else each value has its own).
    Exponential(i32, bool),
    /// Never compressed.
    Plain,
}

pub(super) struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    buffer: json::Index<json::Buffer>,
    /// With meshopt: the fallback buffer and its length so far.
    fallback: Option<(json::Index<json::Buffer>, usize)>,
}

fn pad(v: &mut Vec<u8>, to: usize) {
    while v.len() % to != 0 {
        v.push(0);
    }
}

impl Builder {
    fn new(meshopt: bool) -> Self {
        let mut root = json::Root::default();
        let buffer = |root: &mut json::Root| {
            root.push(json::Buffer {
                byte_length: USize64(0),
                extensions: None,
                extras: None,
                name: None,
                uri: None,
            })
        };
        let main = buffer(&mut root);
        let fallback = meshopt.then(|| (buffer(&mut root), 0));
        if meshopt {
            for list in [&mut root.extensions_used, &mut root.extensions_required] {
                list.push(MESHOPT.into());
            }
        }
        Self { root, bin: Vec::new(), buffer: main, fallback }
    }

    /// Adds a buffer view (8-byte aligned, as property tables need); with meshopt, a
    /// compressible one is encoded into the BIN chunk and laid out in the fallback buffer.
    fn view(
        &mut self,
        bytes: &[u8],
        target: Option<json::buffer::Target>,
        codec: Codec,
    ) -> Result<json::Index<json::buffer::View>, ExportError> {
        let stride = match codec {
            Codec::Attributes(s) if target == Some(ARRAY) => Some(s),
            Codec::Exponential(..) if target == Some(ARRAY) => Some(12),
            _ => None,
        };
        let mut view = json::buffer::View {
            buffer: self.buffer,
            byte_length: USize64::from(bytes.len()),
            byte_offset: None,
            byte_stride: stride.map(json::buffer::Stride),
            extensions: None,
            extras: None,
            name: None,
            target: target.map(Valid),
        };
        pad(&mut self.bin, 8);
        match (self.fallback, encode(bytes, codec)?) {
            (Some((fb, used)), Some((encoded, ext))) => {
                let mut ext = ext;
                ext["buffer"] = self.buffer.value().into();
                ext["byteOffset"] = self.bin.len().into();
                ext["byteLength"] = encoded.len().into();
                self.bin.extend_from_slice(&encoded);
                let at = used.div_ceil(8) * 8;
                self.fallback = Some((fb, at + bytes.len()));
                view.buffer = fb;
                view.byte_offset = Some(USize64::from(at));
                let mut others = serde_json::Map::new();
                others.insert(MESHOPT.into(), ext);
                view.extensions = Some(json::extensions::buffer::View { others });
            }
            _ => {
                view.byte_offset = Some(USize64::from(self.bin.len()));
                self.bin.extend_from_slice(bytes);
            }
        }
        Ok(self.root.push(view))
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
        target: Option<json::buffer::Target>,
        codec: Codec,
    ) -> Result<json::Index<json::Accessor>, ExportError> {
        let view = self.view(bytes, target, codec)?;
        Ok(self.root.push(json::Accessor {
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
        }))
    }

    fn vec3(
        &mut self,
        p: &[[f32; 3]],
        bounds: bool,
        codec: Codec,
    ) -> Result<json::Index<json::Accessor>, ExportError> {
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
            bounds.then_some((lo, hi)),
            Some(ARRAY).filter(|_| bounds || codec == Codec::Attributes(12)),
            codec,
        )
    }

    fn positions(&mut self, p: &[[f32; 3]]) -> Result<json::Index<json::Accessor>, ExportError> {
        self.vec3(p, true, Codec::Attributes(12))
    }

    /// A float scalar vertex or instance attribute (feature ids: exact below 2^24).
    fn scalars(
        &mut self,
        v: &[f32],
        target: Option<json::buffer::Target>,
    ) -> Result<json::Index<json::Accessor>, ExportError> {
        let bytes: Vec<u8> = v.iter().flat_map(|c| c.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            v.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Scalar,
            false,
            None,
            target,
            Codec::Attributes(4),
        )
    }

    fn mesh(
        &mut self,
        name: &str,
        primitive: json::mesh::Primitive,
        extras: serde_json::Value,
    ) -> Result<json::Index<json::Mesh>, ExportError> {
        Ok(self.root.push(json::Mesh {
            extensions: None,
            extras: raw(&extras)?,
            name: Some(name.into()),
            primitives: vec![primitive],
            weights: None,
        }))
    }

    fn node(
        &mut self,
        name: &str,
        mesh: json::Index<json::Mesh>,
        extensions: serde_json::Map<String, serde_json::Value>,
    ) -> json::Index<json::scene::Node> {
        self.root.push(json::Node {
            mesh: Some(mesh),
            name: Some(name.into()),
            extensions: (!extensions.is_empty())
                .then_some(json::extensions::scene::Node { others: extensions }),
            ..Default::default()
        })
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

    fn use_extension(&mut self, name: &str) {
        if !self.root.extensions_used.iter().any(|e| e == name) {
            self.root.extensions_used.push(name.into());
        }
    }
}

/// The meshopt extension's name.
const MESHOPT: &str = "EXT_meshopt_compression";

/// Vertex attribute views.
const ARRAY: json::buffer::Target = json::buffer::Target::ArrayBuffer;

/// Encodes a view's bytes for meshopt: the encoded bytes and the extension object (without
/// its buffer and offset), or `None` for what stays plain.
#[cfg(not(target_arch = "wasm32"))]
fn encode(bytes: &[u8], codec: Codec) -> Result<Option<(Vec<u8>, serde_json::Value)>, ExportError> {
    use serde_json::json;
    Ok(match codec {
        Codec::Attributes(stride) if stride % 4 == 0 && stride <= 256 && !bytes.is_empty() => {
            let count = bytes.len() / stride;
            let enc = super::meshopt::encode_attributes(bytes, stride)?;
            Some((enc, json!({ "byteStride": stride, "count": count, "mode": "ATTRIBUTES" })))
        }
        Codec::Quaternion(bits) if !bytes.is_empty() => {
            let q: Vec<[f32; 4]> = bytes
                .chunks_exact(8)
                .map(|c| {
                    let i = |k: usize| i16::from_le_bytes([c[2 * k], c[2 * k + 1]]) as f32;
                    [i(0), i(1), i(2), i(3)].map(|v| v / 32767.0)
                })
                .collect();
            let filtered = meshopt::encoding::encode_filter_quat(&q, bits);
            let raw: Vec<u8> = filtered.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
            let enc = super::meshopt::encode_attributes(&raw, 8)?;
            let count = q.len();
            let ext = json!({ "byteStride": 8, "count": count, "mode": "ATTRIBUTES",
                "filter": "QUATERNION" });
            Some((enc, ext))
        }
        Codec::Exponential(bits, shared) if !bytes.is_empty() => {
            let v: Vec<[f32; 3]> = bytes
                .chunks_exact(12)
                .map(|c| {
                    let f = |k: usize| f32::from_le_bytes(c[4 * k..4 * k + 4].try_into().unwrap());
                    [f(0), f(1), f(2)]
                })
                .collect();
            use meshopt::encoding::EncodeExpMode;
            let mode =
                if shared { EncodeExpMode::SharedComponent } else { EncodeExpMode::Separate };
            let filtered = meshopt::encoding::encode_filter_exp(&v, bits, mode);
            let raw: Vec<u8> = filtered.iter().flatten().flat_map(|c| c.to_le_bytes()).collect();
            let enc = super::meshopt::encode_attributes(&raw, 12)?;
            let count = v.len();
            let ext = json!({ "byteStride": 12, "count": count, "mode": "ATTRIBUTES",
                "filter": "EXPONENTIAL" });
            Some((enc, ext))
        }
        Codec::Triangles(vertices) if !bytes.is_empty() => {
            let idx: Vec<u32> = bytes
                .chunks_exact(4)
                .map(|c| u32::from_le_bytes(c.try_into().expect("4 bytes")))
                .collect();
            let enc = super::meshopt::encode_triangles(&idx, vertices)?;
            let count = idx.len();
            Some((enc, json!({ "byteStride": 4, "count": count, "mode": "TRIANGLES" })))
        }
        _ => None,
    })
}

/// The browser build has no meshopt encoder (it is C++): views stay plain there, and
/// [`write_glb`] refuses the option before getting here.
#[cfg(target_arch = "wasm32")]
fn encode(_: &[u8], _: Codec) -> Result<Option<(Vec<u8>, serde_json::Value)>, ExportError> {
    Ok(None)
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

/// How bars and nodes are written.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Members {
    /// LINES (two vertices per bar, coloured) and POINTS: small, for the studio.
    #[default]
    Lines,
    /// Solids any viewer shows at their size: one tube mesh per bar type and one ball mesh
    /// per layer, instanced with `EXT_mesh_gpu_instancing`.
    Tubes,
}

impl Members {
    /// Parses `lines` or `tubes`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "lines" => Some(Self::Lines),
            "tubes" => Some(Self::Tubes),
            _ => None,
        }
    }
}

/// What a GLB holds besides the geometry.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GlbOptions {
    /// Bar colours (line bars).
    pub color_by: ColorBy,
    /// Lines or instanced tubes.
    pub members: Members,
    /// `EXT_meshopt_compression` (native builds).
    pub meshopt: bool,
}

/// What goes into a GLB.
pub struct GlbModel<'a> {
    /// The frame.
    pub frame: &'a Frame,
    /// Its cladding (the top layer).
    pub cladding: &'a Surface,
    /// Its metrics (asset extras).
    pub metrics: &'a FrameMetrics,
    /// Member sections (tube and ball sizes, the `section` property).
    pub sections: Sections,
    /// The part of every cladding face, when known.
    pub face_part: Option<&'a [Part]>,
    /// The caller's summary (asset extras).
    pub summary: serde_json::Value,
}

/// A pipeline run as GLB bytes, the same everywhere (the command line, the studio's
/// download, the tests): the frame, its cladding and metrics, and the run's summary
/// (scenario, checksum, levels, counts) in the asset's extras. No timings go in, so the
/// bytes depend on the geometry alone.
pub fn model_glb(
    model: &crate::pipeline::Model,
    options: GlbOptions,
) -> Result<Vec<u8>, ExportError> {
    let r = &model.report;
    let checksum = crate::buffers::frame_checksum(&model.frame, model.cladding());
    let summary = serde_json::json!({
        "scenario": r.scenario, "checksum": format!("{checksum:016x}"), "levels": r.levels,
        "funnels": r.funnels, "bridges": r.bridges, "nodes": r.nodes, "bars": r.bars,
    });
    let m = GlbModel {
        frame: &model.frame,
        cladding: model.cladding(),
        metrics: &r.frame,
        sections: model.sections,
        face_part: Some(&model.face_part),
        summary,
    };
    write_glb(&m, options)
}

/// Writes the frame, its cladding and metrics as GLB bytes with line bars; `summary` goes
/// into the asset's extras next to the metrics (or `null`).
pub fn frame_glb(
    frame: &Frame,
    cladding: &Surface,
    metrics: &FrameMetrics,
    color_by: ColorBy,
    summary: serde_json::Value,
) -> Result<Vec<u8>, ExportError> {
    let m = GlbModel {
        frame,
        cladding,
        metrics,
        sections: Sections::default(),
        face_part: None,
        summary,
    };
    write_glb(&m, GlbOptions { color_by, ..Default::default() })
}

/// Positions relative to the model centre, glTF's y-up frame.
struct Local {
    centre: DVec3,
}

impl Local {
    fn of(&self, p: DVec3) -> [f32; 3] {
        (y_up(p) - self.centre).as_vec3().to_array()
    }
}

/// Writes a GLB: cladding, bars and nodes (lines or instanced tubes), the bar and node
/// property tables, the asset extras.
pub fn write_glb(m: &GlbModel, options: GlbOptions) -> Result<Vec<u8>, ExportError> {
    let frame = m.frame;
    if frame.nodes.is_empty() {
        return Err(ExportError::Empty);
    }
    if frame.node_uid.iter().any(|u| u.0 > u64::from(u32::MAX)) {
        return Err(ExportError::TooLarge { bytes: usize::MAX });
    }
    if options.meshopt && cfg!(target_arch = "wasm32") {
        return Err(ExportError::Unsupported(
            "meshopt compression is written by the command-line build".into(),
        ));
    }
    let (lo, hi) = frame.nodes.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(a, b), p| {
        (a.min(y_up(*p)), b.max(y_up(*p)))
    });
    let local = Local { centre: ((lo + hi) * 0.5).round() };
    let mut b = Builder::new(options.meshopt);
    let mut children = vec![cladding(&mut b, m.cladding, &local)?];
    let node_part = metadata::node_parts(frame, m.cladding, m.face_part);
    let bar_part = metadata::bar_parts(frame, m.cladding, &node_part);
    let tol = m.metrics.length_bin_tolerance;
    let tables = [
        metadata::bar_table(frame, &bar_part, &m.sections, tol, options.meshopt),
        metadata::node_table(frame, &node_part, options.meshopt),
    ];
    match options.members {
        Members::Lines => {
            children.extend(line_bars(&mut b, frame, options.color_by, &local)?);
            children.extend(point_nodes(&mut b, frame, &local)?);
        }
        Members::Tubes => {
            children.extend(tube_bars(&mut b, frame, &m.sections, &local)?);
            children.extend(ball_nodes(&mut b, frame, &m.sections, &local)?);
        }
    }
    property_tables(&mut b, &tables, options.meshopt)?;
    let extras = serde_json::json!({
        "units": "m", "up": "y (model z)",
        "centre_m": [local.centre.x, -local.centre.z, local.centre.y],
        "color_by": options.color_by, "members": options.members,
        "metrics": m.metrics, "summary": m.summary,
    });
    finish(b, children, local.centre, extras)
}

fn cladding(
    b: &mut Builder,
    cladding: &Surface,
    local: &Local,
) -> Result<json::Index<json::scene::Node>, ExportError> {
    let (mesh, x) = (&cladding.mesh, &cladding.positions);
    let fnorm = crate::geom::face_normals(mesh, x);
    let vnorm = offset::vertex_normals(mesh, &fnorm);
    let pos: Vec<[f32; 3]> = x.iter().map(|p| local.of(*p)).collect();
    let nrm: Vec<[f32; 3]> = vnorm
        .iter()
        .map(|n| {
            let m = if *n == DVec3::ZERO { DVec3::Z } else { *n };
            y_up(m).normalize().as_vec3().to_array()
        })
        .collect();
    let idx: Vec<u8> = mesh.triangles().iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
    let p_acc = b.positions(&pos)?;
    let n_acc = b.vec3(&nrm, false, Codec::Attributes(12))?;
    let i_acc = b.accessor(
        &idx,
        3 * mesh.face_count(),
        json::accessor::ComponentType::U32,
        json::accessor::Type::Scalar,
        false,
        None,
        Some(json::buffer::Target::ElementArrayBuffer),
        Codec::Triangles(pos.len()),
    )?;
    let glass = b.material("cladding", [0.78, 0.84, 0.9, 0.35], true);
    let prim = primitive(
        vec![(json::mesh::Semantic::Positions, p_acc), (json::mesh::Semantic::Normals, n_acc)],
        Some(i_acc),
        Some(glass),
        json::mesh::Mode::Triangles,
    );
    let extras =
        serde_json::json!({ "vertex_uids": mesh.vertex_uids(), "face_uids": mesh.face_uids() });
    let mesh = b.mesh("cladding", prim, extras)?;
    Ok(b.node("cladding", mesh, Default::default()))
}

/// The feature-id attribute name (`_FEATURE_ID_0`).
fn feature_id() -> json::mesh::Semantic {
    json::mesh::Semantic::Extras("FEATURE_ID_0".into())
}

/// An extension object that points feature ids (attribute 0) at a property table.
fn feature_ids(count: usize, table: usize) -> serde_json::Value {
    serde_json::json!({ "featureIds": [
        { "featureCount": count, "attribute": 0, "propertyTable": table }
    ] })
}

/// The bars of each kind, in frame order.
fn bars_of(frame: &Frame, kind: BarKind) -> Vec<usize> {
    (0..frame.bars.len()).filter(|i| frame.kind[*i] == kind).collect()
}

fn bar_colour(frame: &Frame, color_by: ColorBy) -> impl Fn(usize) -> [u8; 4] + '_ {
    let lengths: Vec<f64> = (0..frame.bars.len()).map(|i| frame.length(i)).collect();
    let range = |v: &mut dyn Iterator<Item = f64>| {
        v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)))
    };
    let (l0, l1) = range(&mut lengths.iter().copied());
    let (f0, f1) = range(&mut frame.force.iter().flatten().copied());
    let scale =
        move |v: f64, lo: f64, hi: f64| if hi > lo { ((v - lo) / (hi - lo)) as f32 } else { 0.5 };
    move |i| match color_by {
        ColorBy::Type => kind_color(frame.kind[i]),
        ColorBy::Length => viridis(scale(lengths[i], l0, l1)).to_be_bytes(),
        ColorBy::Force => {
            viridis(frame.force[i].map_or(f32::NAN, |f| scale(f, f0, f1))).to_be_bytes()
        }
    }
}

/// Bars as one LINES primitive per type, two vertices per bar so colours are per bar, with
/// the bar's feature id (its row in the bar table) on both.
fn line_bars(
    b: &mut Builder,
    frame: &Frame,
    color_by: ColorBy,
    local: &Local,
) -> Result<Vec<json::Index<json::scene::Node>>, ExportError> {
    let colour = bar_colour(frame, color_by);
    let line_material = b.material("bars", [1.0, 1.0, 1.0, 1.0], false);
    let mut nodes = Vec::new();
    for kind in BarKind::ALL {
        let bars = bars_of(frame, kind);
        if bars.is_empty() {
            continue;
        }
        let mut pos = Vec::with_capacity(2 * bars.len());
        let mut col = Vec::with_capacity(8 * bars.len());
        let mut uids = Vec::with_capacity(2 * bars.len());
        let mut ids = Vec::with_capacity(2 * bars.len());
        for &i in &bars {
            let rgba = colour(i);
            for n in frame.bars[i] {
                pos.push(local.of(frame.nodes[n.index()]));
                col.extend_from_slice(&rgba);
                uids.push(frame.node_uid[n.index()]);
                ids.push(i as f32);
            }
        }
        let p_acc = b.positions(&pos)?;
        let c_acc = b.accessor(
            &col,
            pos.len(),
            json::accessor::ComponentType::U8,
            json::accessor::Type::Vec4,
            true,
            None,
            Some(json::buffer::Target::ArrayBuffer),
            Codec::Attributes(4),
        )?;
        let f_acc = b.scalars(&ids, Some(json::buffer::Target::ArrayBuffer))?;
        let mut prim = primitive(
            vec![
                (json::mesh::Semantic::Positions, p_acc),
                (json::mesh::Semantic::Colors(0), c_acc),
                (feature_id(), f_acc),
            ],
            None,
            Some(line_material),
            json::mesh::Mode::Lines,
        );
        with_features(b, &mut prim, bars.len(), 0);
        let name = format!("{}s", kind.name());
        let extras = serde_json::json!({ "kind": kind, "bar_node_uids": uids });
        let mesh = b.mesh(&name, prim, extras)?;
        nodes.push(b.node(&name, mesh, Default::default()));
    }
    Ok(nodes)
}

fn with_features(b: &mut Builder, prim: &mut json::mesh::Primitive, count: usize, table: usize) {
    b.use_extension(MESH_FEATURES);
    let mut others = serde_json::Map::new();
    others.insert(MESH_FEATURES.into(), feature_ids(count, table));
    prim.extensions = Some(json::extensions::mesh::Primitive { others });
}

const MESH_FEATURES: &str = "EXT_mesh_features";
const INSTANCE_FEATURES: &str = "EXT_instance_features";
const INSTANCING: &str = "EXT_mesh_gpu_instancing";
const METADATA: &str = "EXT_structural_metadata";

/// The top and bottom layer ranges of the frame's nodes, named.
fn layers(frame: &Frame) -> [(&'static str, std::ops::Range<usize>); 2] {
    [("top_nodes", 0..frame.top_count), ("bottom_nodes", frame.top_count..frame.nodes.len())]
}

/// A layer's node positions (local frame) and their feature ids (rows of the node table).
fn layer_items(
    frame: &Frame,
    range: &std::ops::Range<usize>,
    local: &Local,
) -> (Vec<[f32; 3]>, Vec<f32>) {
    let pos = frame.nodes[range.clone()].iter().map(|p| local.of(*p)).collect();
    (pos, range.clone().map(|i| i as f32).collect())
}

/// Nodes as POINTS per layer, with feature ids into the node table.
fn point_nodes(
    b: &mut Builder,
    frame: &Frame,
    local: &Local,
) -> Result<Vec<json::Index<json::scene::Node>>, ExportError> {
    let material = b.material("nodes", [1.0, 1.0, 1.0, 1.0], false);
    let mut nodes = Vec::new();
    for (name, range) in layers(frame) {
        if range.is_empty() {
            continue;
        }
        let (pos, ids) = layer_items(frame, &range, local);
        let p_acc = b.positions(&pos)?;
        let f_acc = b.scalars(&ids, Some(json::buffer::Target::ArrayBuffer))?;
        let mut prim = primitive(
            vec![(json::mesh::Semantic::Positions, p_acc), (feature_id(), f_acc)],
            None,
            Some(material),
            json::mesh::Mode::Points,
        );
        with_features(b, &mut prim, range.len(), 1);
        let extras = serde_json::json!({ "node_uids": &frame.node_uid[range] });
        let mesh = b.mesh(name, prim, extras)?;
        nodes.push(b.node(name, mesh, Default::default()));
    }
    Ok(nodes)
}

/// A unit shape as a mesh with one material.
fn shape_mesh(
    b: &mut Builder,
    name: &str,
    shape: &members::Shape,
    rgba: [f32; 4],
    extras: serde_json::Value,
) -> Result<json::Index<json::Mesh>, ExportError> {
    let p_acc = b.positions(&shape.positions)?;
    let n_acc = b.vec3(&shape.normals, false, Codec::Attributes(12))?;
    let idx: Vec<u8> = shape.triangles.iter().flatten().flat_map(|i| i.to_le_bytes()).collect();
    let i_acc = b.accessor(
        &idx,
        3 * shape.triangles.len(),
        json::accessor::ComponentType::U16,
        json::accessor::Type::Scalar,
        false,
        None,
        Some(json::buffer::Target::ElementArrayBuffer),
        Codec::Plain,
    )?;
    let material = b.material(name, rgba, false);
    let prim = primitive(
        vec![(json::mesh::Semantic::Positions, p_acc), (json::mesh::Semantic::Normals, n_acc)],
        Some(i_acc),
        Some(material),
        json::mesh::Mode::Triangles,
    );
    b.mesh(name, prim, extras)
}

/// A node that draws `mesh` once per instance, with feature ids into `table`.
fn instanced(
    b: &mut Builder,
    name: &str,
    mesh: json::Index<json::Mesh>,
    attributes: Vec<(&str, json::Index<json::Accessor>)>,
    count: usize,
    table: usize,
) -> json::Index<json::scene::Node> {
    b.use_extension(INSTANCING);
    b.use_extension(INSTANCE_FEATURES);
    let attrs: serde_json::Map<String, serde_json::Value> =
        attributes.into_iter().map(|(k, a)| (k.to_string(), a.value().into())).collect();
    let mut ext = serde_json::Map::new();
    ext.insert(INSTANCING.into(), serde_json::json!({ "attributes": attrs }));
    ext.insert(INSTANCE_FEATURES.into(), feature_ids(count, table));
    b.node(name, mesh, ext)
}

/// Instance translations with meshopt: 22-bit mantissas under one exponent per axis
/// (0.5 mm on a 2 km model).
const TRANSLATION: Codec = Codec::Exponential(22, true);
/// Instance scales (1, length, 1) with meshopt: 16 bits relative (0.1 mm on a 5 m bar).
const SCALE: Codec = Codec::Exponential(16, false);
/// Instance rotations with meshopt: 14 bits per component (0.2 mm at the far end of a
/// 5 m bar).
const ROTATION_BITS: i32 = 14;

/// Bars as instanced tubes, one mesh per type: translation at the first end, rotation of
/// +Y onto the bar (normalised i16), scale (1, length, 1), the bar's feature id.
fn tube_bars(
    b: &mut Builder,
    frame: &Frame,
    sections: &Sections,
    local: &Local,
) -> Result<Vec<json::Index<json::scene::Node>>, ExportError> {
    let mut nodes = Vec::new();
    for kind in BarKind::ALL {
        let bars = bars_of(frame, kind);
        if bars.is_empty() {
            continue;
        }
        let shape = members::prism(0.5 * sections.diameter(kind));
        let rgba = kind_color(kind).map(|c| c as f32 / 255.0);
        let name = format!("{}s", kind.name());
        let extras = serde_json::json!({ "kind": kind, "unit_bar": true });
        let mesh = shape_mesh(b, &format!("{}_tube", kind.name()), &shape, rgba, extras)?;
        let (mut t, mut r, mut s) = (Vec::new(), Vec::new(), Vec::new());
        for &i in &bars {
            let [p, q] = frame.bars[i].map(|n| y_up(frame.nodes[n.index()]) - local.centre);
            let (tr, rot, sc) = members::bar_instance(p, q);
            t.push(tr.as_vec3().to_array());
            r.extend(rot.to_array().map(|c| (c * 32767.0).round() as i16).map(i16::to_le_bytes));
            s.push(sc.as_vec3().to_array());
        }
        let ids: Vec<f32> = bars.iter().map(|i| *i as f32).collect();
        let t_acc = b.vec3(&t, false, TRANSLATION)?;
        let r_acc = b.accessor(
            &r.concat(),
            bars.len(),
            json::accessor::ComponentType::I16,
            json::accessor::Type::Vec4,
            true,
            None,
            None,
            Codec::Quaternion(ROTATION_BITS),
        )?;
        let s_acc = b.vec3(&s, false, SCALE)?;
        let f_acc = b.scalars(&ids, None)?;
        let attrs = vec![
            ("TRANSLATION", t_acc),
            ("ROTATION", r_acc),
            ("SCALE", s_acc),
            ("_FEATURE_ID_0", f_acc),
        ];
        nodes.push(instanced(b, &name, mesh, attrs, bars.len(), 0));
    }
    Ok(nodes)
}

/// Nodes as instanced balls per layer (translation and feature id).
fn ball_nodes(
    b: &mut Builder,
    frame: &Frame,
    sections: &Sections,
    local: &Local,
) -> Result<Vec<json::Index<json::scene::Node>>, ExportError> {
    let shape = members::ball(0.5 * sections.node);
    let extras = serde_json::json!({ "unit_node": true });
    let mesh = shape_mesh(b, "node_ball", &shape, [0.55, 0.58, 0.62, 1.0], extras)?;
    let mut nodes = Vec::new();
    for (name, range) in layers(frame) {
        if range.is_empty() {
            continue;
        }
        let (t, ids) = layer_items(frame, &range, local);
        let t_acc = b.vec3(&t, false, TRANSLATION)?;
        let f_acc = b.scalars(&ids, None)?;
        let attrs = vec![("TRANSLATION", t_acc), ("_FEATURE_ID_0", f_acc)];
        nodes.push(instanced(b, name, mesh, attrs, range.len(), 1));
    }
    Ok(nodes)
}

/// The schema and the property tables (bars = table 0, nodes = table 1) in the root.
fn property_tables(
    b: &mut Builder,
    tables: &[metadata::Table],
    wide_enums: bool,
) -> Result<(), ExportError> {
    let mut out = Vec::new();
    for t in tables {
        let mut props = serde_json::Map::new();
        for c in &t.columns {
            let codec = if c.stride % 4 == 0 { Codec::Attributes(c.stride) } else { Codec::Plain };
            let view = b.view(&c.bytes, None, codec)?;
            props.insert(c.name.into(), serde_json::json!({ "values": view.value() }));
        }
        out.push(serde_json::json!({
            "name": t.name, "class": t.class, "count": t.count, "properties": props,
        }));
    }
    let schema = serde_json::json!({
        "id": "spaceframe", "name": "spaceframe members",
        "classes": metadata::classes(tables), "enums": metadata::enums(wide_enums),
    });
    b.use_extension(METADATA);
    let mut others = serde_json::Map::new();
    others.insert(METADATA.into(), serde_json::json!({ "schema": schema, "propertyTables": out }));
    b.root.extensions = Some(json::extensions::root::Root { others });
    Ok(())
}

fn finish(
    mut b: Builder,
    children: Vec<json::Index<json::scene::Node>>,
    centre: DVec3,
    extras: serde_json::Value,
) -> Result<Vec<u8>, ExportError> {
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
    pad(&mut b.bin, 4);
    b.root.buffers[0].byte_length = USize64::from(b.bin.len());
    if let Some((fb, len)) = b.fallback {
        let buffer = &mut b.root.buffers[fb.value()];
        buffer.byte_length = USize64::from(len);
        let mut others = serde_json::Map::new();
        others.insert(MESHOPT.into(), serde_json::json!({ "fallback": true }));
        buffer.extensions = Some(json::extensions::buffer::Buffer { others });
    }
    b.root.asset = json::Asset {
        generator: Some(format!("spaceframe {}", env!("CARGO_PKG_VERSION"))),
        version: "2.0".into(),
        extras: raw(&extras)?,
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
