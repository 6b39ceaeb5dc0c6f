//! The glTF extensions the reader understands beyond the core: instanced meshes
//! (`EXT_mesh_gpu_instancing`: unit bars become bars, unit nodes are skipped like points,
//! anything else is expanded), feature ids (`_FEATURE_ID_0` of `EXT_mesh_features` and
//! `EXT_instance_features`) and the bars' property table (`EXT_structural_metadata`).

use std::collections::BTreeMap;

use glam::{DMat4, DQuat, DVec3};
use serde_json::Value;

use super::read::{read_primitive, Imported, PropertyTable, ReadError};

fn invalid(m: impl Into<String>) -> ReadError {
    ReadError::Invalid(m.into())
}

/// The bytes of a buffer view, and its stride.
fn view_bytes<'a>(
    v: &gltf::buffer::View,
    buffers: &'a [Vec<u8>],
) -> Result<(&'a [u8], Option<usize>), ReadError> {
    let view = v.index();
    let data = &buffers[v.buffer().index()];
    let (start, len) = (v.offset(), v.length());
    let bytes = data
        .get(start..start.saturating_add(len))
        .ok_or_else(|| invalid(format!("bufferView {view} runs past its buffer")))?;
    Ok((bytes, v.stride()))
}

/// Checks what the `gltf` crate's reader takes on trust (it panics, or wraps around, on a
/// stride shorter than an element, an empty or sparse accessor, or one that runs past its
/// view): found by fuzzing.
pub fn check_accessor(a: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<(), ReadError> {
    let i = a.index();
    if a.sparse().is_some() {
        return Err(invalid(format!("accessor {i} is sparse, which the studio does not read")));
    }
    let view = a.view().ok_or_else(|| invalid(format!("accessor {i} has no bufferView")))?;
    let (size, count) = (a.size(), a.count());
    let stride = view.stride().unwrap_or(size);
    if count == 0 || size == 0 {
        return Err(invalid(format!("accessor {i} has no elements")));
    }
    if stride < size {
        return Err(invalid(format!(
            "accessor {i}: stride {stride} is shorter than its {size}-byte elements"
        )));
    }
    let end = stride.checked_mul(count - 1).and_then(|n| n.checked_add(a.offset() + size));
    if end.is_none_or(|e| e > view.length()) {
        return Err(invalid(format!("accessor {i} runs past bufferView {}", view.index())));
    }
    view_bytes(&view, buffers).map(|_| ())
}

/// The types the reader asks the `gltf` crate for: POSITION as VEC3 floats, indices as
/// unsigned scalars (it asserts rather than checks that a file's types match: found by
/// fuzzing).
pub fn check_primitive_types(prim: &gltf::Primitive) -> Result<(), ReadError> {
    use gltf::accessor::{DataType as D, Dimensions};
    let m = prim.index();
    if let Some(p) = prim.get(&gltf::Semantic::Positions) {
        if p.dimensions() != Dimensions::Vec3 || p.data_type() != D::F32 || p.normalized() {
            return Err(invalid(format!(
                "primitive {m}: POSITION (accessor {}) is not VEC3 float",
                p.index()
            )));
        }
    }
    if let Some(i) = prim.indices() {
        let unsigned = matches!(i.data_type(), D::U8 | D::U16 | D::U32);
        if i.dimensions() != Dimensions::Scalar || !unsigned {
            return Err(invalid(format!(
                "primitive {m}: indices (accessor {}) are not unsigned scalars",
                i.index()
            )));
        }
    }
    Ok(())
}

/// Checks what `gltf-json`'s validation indexes without checking: every primitive's
/// POSITION accessor exists (it panics otherwise, in every build: found by fuzzing).
pub fn check_json(bytes: &[u8]) -> Result<(), ReadError> {
    let text = if bytes.starts_with(b"glTF") {
        let json = u32::from_le_bytes(bytes[12..16].try_into().expect("checked by check_glb"));
        &bytes[20..20 + json as usize]
    } else {
        bytes
    };
    // Refused when serde_json cannot hold it as a value (a number out of f64's range, say):
    // gltf-json skips unknown fields without reading their numbers, so such a file would
    // pass to its validation unchecked (found by fuzzing).
    let root = serde_json::from_slice::<Value>(text).map_err(|e| invalid(format!("JSON: {e}")))?;
    let accessors = root.get("accessors").and_then(Value::as_array).map_or(0, Vec::len);
    let meshes = root.get("meshes").and_then(Value::as_array).into_iter().flatten();
    for (m, mesh) in meshes.enumerate() {
        let prims = mesh.get("primitives").and_then(Value::as_array).into_iter().flatten();
        for (k, prim) in prims.enumerate() {
            let pos = prim.get("attributes").and_then(|a| a.get("POSITION"));
            if let Some(i) = pos.and_then(Value::as_u64).filter(|i| *i as usize >= accessors) {
                return Err(invalid(format!(
                    "meshes[{m}].primitives[{k}]: POSITION is accessor {i}, of {accessors}"
                )));
            }
        }
    }
    Ok(())
}

/// Checks a GLB container before the `gltf` crate splits it (it subtracts without checking
/// when the header's length is shorter than the header: found by fuzzing).
pub fn check_glb(bytes: &[u8]) -> Result<(), ReadError> {
    if !bytes.starts_with(b"glTF") {
        return Ok(());
    }
    let word = |at: usize| {
        bytes.get(at..at + 4).map(|b| u32::from_le_bytes(b.try_into().expect("4")) as usize)
    };
    let (Some(length), Some(json)) = (word(8), word(12)) else {
        return Err(invalid("GLB: shorter than its 20-byte header"));
    };
    if length < 20 || length > bytes.len() {
        return Err(invalid(format!(
            "GLB: header says {length} bytes, the file has {}",
            bytes.len()
        )));
    }
    if json.checked_add(20).is_none_or(|end| end > length) {
        return Err(invalid(format!("GLB: a JSON chunk of {json} bytes runs past the file")));
    }
    let bin_at = 20 + json.div_ceil(4) * 4;
    if bin_at + 8 <= length {
        let bin = word(bin_at).unwrap_or(usize::MAX);
        if bin.checked_add(bin_at + 8).is_none_or(|end| end > length) {
            return Err(invalid(format!("GLB: a BIN chunk of {bin} bytes runs past the file")));
        }
    }
    Ok(())
}

/// Any accessor's values as f32, components flattened (normalised integers scaled as
/// glTF says); sparse accessors are refused.
pub fn accessor_f32(
    a: &gltf::Accessor,
    buffers: &[Vec<u8>],
) -> Result<(Vec<f32>, usize), ReadError> {
    use gltf::accessor::DataType as D;
    check_accessor(a, buffers)?; // bounds the count by the data, before allocating
    let index = a.index();
    let view = a.view().ok_or_else(|| invalid(format!("accessor {index} has no bufferView")))?;
    let (bytes, stride) = view_bytes(&view, buffers)?;
    let (n, size) = (a.dimensions().multiplicity(), a.data_type().size());
    let stride = stride.unwrap_or(n * size);
    let mut out = Vec::with_capacity(a.count() * n);
    for i in 0..a.count() {
        for k in 0..n {
            let at = a.offset() + i * stride + k * size;
            let b = bytes
                .get(at..at + size)
                .ok_or_else(|| invalid(format!("accessor {index} runs past its bufferView")))?;
            let norm = a.normalized();
            let v = match a.data_type() {
                D::F32 => f32::from_le_bytes(b.try_into().expect("4 bytes")),
                D::U32 => u32::from_le_bytes(b.try_into().expect("4 bytes")) as f32,
                D::U16 => {
                    let v = u16::from_le_bytes([b[0], b[1]]) as f32;
                    if norm {
                        v / 65535.0
                    } else {
                        v
                    }
                }
                D::I16 => {
                    let v = i16::from_le_bytes([b[0], b[1]]) as f32;
                    if norm {
                        (v / 32767.0).max(-1.0)
                    } else {
                        v
                    }
                }
                D::U8 => {
                    if norm {
                        b[0] as f32 / 255.0
                    } else {
                        b[0] as f32
                    }
                }
                D::I8 => {
                    let v = b[0] as i8 as f32;
                    if norm {
                        (v / 127.0).max(-1.0)
                    } else {
                        v
                    }
                }
            };
            out.push(v);
        }
    }
    Ok((out, n))
}

/// The `_FEATURE_ID_0` values of a primitive's vertices, if it has them.
pub fn feature_ids(
    prim: &gltf::Primitive,
    buffers: &[Vec<u8>],
) -> Result<Option<Vec<u32>>, ReadError> {
    let Some((_, acc)) = prim
        .attributes()
        .find(|(s, _)| matches!(s, gltf::Semantic::Extras(n) if n == "FEATURE_ID_0"))
    else {
        return Ok(None);
    };
    let (v, _) = accessor_f32(&acc, buffers)?;
    Ok(Some(v.into_iter().map(|x| x as u32).collect()))
}

/// One node's instances: transforms (glTF frame) and feature ids when present.
pub struct Instances {
    /// Instance transforms (translation, rotation, scale).
    pub transforms: Vec<DMat4>,
    /// `_FEATURE_ID_0` per instance.
    pub features: Option<Vec<u32>>,
}

/// A node's `EXT_mesh_gpu_instancing`, if any.
pub fn instances(
    doc: &gltf::Document,
    node: &gltf::Node,
    buffers: &[Vec<u8>],
) -> Result<Option<Instances>, ReadError> {
    let Some(ext) = node.extension_value("EXT_mesh_gpu_instancing") else { return Ok(None) };
    let attrs = ext.get("attributes").and_then(Value::as_object).ok_or_else(|| {
        invalid(format!("node {}: EXT_mesh_gpu_instancing without attributes", node.index()))
    })?;
    let read = |name: &str| -> Result<Option<(Vec<f32>, usize)>, ReadError> {
        attrs
            .get(name)
            .and_then(Value::as_u64)
            .map(|i| {
                let a = doc.accessors().nth(i as usize);
                let a = a.ok_or_else(|| invalid(format!("no accessor {i}")))?;
                accessor_f32(&a, buffers)
            })
            .transpose()
    };
    let t = read("TRANSLATION")?;
    let r = read("ROTATION")?;
    let s = read("SCALE")?;
    let count = [&t, &r, &s].iter().find_map(|a| a.as_ref().map(|(v, n)| v.len() / n));
    let count = count.ok_or_else(|| invalid(format!("node {}: no instances", node.index())))?;
    let get = |a: &Option<(Vec<f32>, usize)>, i: usize, n: usize| -> Option<Vec<f64>> {
        a.as_ref()
            .filter(|(_, k)| *k == n)
            .map(|(v, _)| v[i * n..(i + 1) * n].iter().map(|x| f64::from(*x)).collect())
    };
    let mut transforms = Vec::with_capacity(count);
    for i in 0..count {
        let tr = get(&t, i, 3).map_or(DVec3::ZERO, |v| DVec3::new(v[0], v[1], v[2]));
        let rot = get(&r, i, 4)
            .map_or(DQuat::IDENTITY, |v| DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize());
        let sc = get(&s, i, 3).map_or(DVec3::ONE, |v| DVec3::new(v[0], v[1], v[2]));
        transforms.push(DMat4::from_scale_rotation_translation(sc, rot, tr));
    }
    let features = read("_FEATURE_ID_0")?.map(|(v, _)| v.into_iter().map(|x| x as u32).collect());
    if features.as_ref().is_some_and(|f: &Vec<u32>| f.len() != count) {
        return Err(invalid(format!("node {}: feature ids do not match instances", node.index())));
    }
    Ok(Some(Instances { transforms, features }))
}

fn extra_flag(mesh: &gltf::Mesh, key: &str) -> bool {
    mesh.extras()
        .as_ref()
        .and_then(|r| serde_json::from_str::<Value>(r.get()).ok())
        .and_then(|v| v.get(key).and_then(Value::as_bool))
        .unwrap_or(false)
}

fn z_up(world: DMat4, p: DVec3) -> DVec3 {
    let q = world.transform_point3(p);
    DVec3::new(q.x, -q.z, q.y)
}

/// Instances of a mesh: a unit bar (`extras.unit_bar`: +Y from 0 to 1) becomes one bar per
/// instance, a unit node is skipped, anything else is drawn once per instance.
pub fn read_instanced(
    mesh: &gltf::Mesh,
    inst: &Instances,
    buffers: &[Vec<u8>],
    world: DMat4,
    out: &mut Imported,
) -> Result<(), ReadError> {
    if extra_flag(mesh, "unit_node") {
        return Ok(());
    }
    if extra_flag(mesh, "unit_bar") {
        out.primitives += 1;
        out.bar_feature.resize(out.bars.len(), None);
        for (i, m) in inst.transforms.iter().enumerate() {
            let base = out.positions.len() as u32;
            out.positions.push(z_up(world * *m, DVec3::ZERO));
            out.positions.push(z_up(world * *m, DVec3::Y));
            out.bars.push([base, base + 1]);
            out.bar_feature.push(inst.features.as_ref().map(|f| f[i]));
        }
        return Ok(());
    }
    for m in &inst.transforms {
        for prim in mesh.primitives() {
            read_primitive(&prim, buffers, world * *m, out)?;
        }
    }
    Ok(())
}

/// The property table the bars point into: the `EXT_structural_metadata` table of class
/// `bar` (the first table when none has that class).
pub fn bar_table(
    doc: &gltf::Document,
    buffers: &[Vec<u8>],
) -> Result<Option<PropertyTable>, ReadError> {
    let Some(meta) = doc.extension_value("EXT_structural_metadata") else { return Ok(None) };
    let tables = meta.get("propertyTables").and_then(Value::as_array);
    let Some(tables) = tables else { return Ok(None) };
    let table = tables
        .iter()
        .find(|t| t.get("class").and_then(Value::as_str) == Some("bar"))
        .or_else(|| tables.first());
    let Some(table) = table else { return Ok(None) };
    let class_name = table.get("class").and_then(Value::as_str).unwrap_or_default();
    let schema = meta.get("schema").cloned().unwrap_or(Value::Null);
    let class = &schema["classes"][class_name]["properties"];
    let count = table.get("count").and_then(Value::as_u64).unwrap_or(0) as usize;
    let mut out = PropertyTable {
        name: table.get("name").and_then(Value::as_str).unwrap_or(class_name).into(),
        count,
        ..Default::default()
    };
    let props = table.get("properties").and_then(Value::as_object).cloned().unwrap_or_default();
    for (name, p) in props {
        let def = &class[&name];
        let Some(view) = p.get("values").and_then(Value::as_u64) else { continue };
        let (component, names) = if def["type"] == "ENUM" {
            let e = &schema["enums"][def["enumType"].as_str().unwrap_or_default()];
            let names: BTreeMap<i64, String> = e["values"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|v| Some((v["value"].as_i64()?, v["name"].as_str()?.to_string())))
                .collect();
            (e["valueType"].as_str().unwrap_or("UINT16").to_string(), Some(names))
        } else if def["type"] == "SCALAR" {
            (def["componentType"].as_str().unwrap_or_default().to_string(), None)
        } else {
            continue;
        };
        let v = doc.views().nth(view as usize);
        let v = v.ok_or_else(|| invalid(format!("property {name}: no bufferView {view}")))?;
        let (bytes, _) = view_bytes(&v, buffers)?;
        let mut values = decode_column(bytes, &component, count)
            .ok_or_else(|| invalid(format!("property {name}: {count} {component} values")))?;
        if let Some(no_data) = def.get("noData").and_then(Value::as_f64) {
            let no_data = no_data as f32 as f64;
            values.iter_mut().filter(|v| **v == no_data).for_each(|v| *v = f64::NAN);
        }
        out.columns.insert(name.clone(), values);
        if let Some(names) = names {
            out.enum_names.insert(name, names);
        }
    }
    Ok(Some(out))
}

/// `count` little-endian values of a metadata component type, as f64.
fn decode_column(bytes: &[u8], component: &str, count: usize) -> Option<Vec<f64>> {
    let size = match component {
        "INT8" | "UINT8" => 1,
        "INT16" | "UINT16" => 2,
        "INT32" | "UINT32" | "FLOAT32" => 4,
        "INT64" | "UINT64" | "FLOAT64" => 8,
        _ => return None,
    };
    let bytes = bytes.get(..count.checked_mul(size)?)?;
    Some(
        bytes
            .chunks_exact(size)
            .map(|c| match component {
                "INT8" => c[0] as i8 as f64,
                "UINT8" => c[0] as f64,
                "INT16" => i16::from_le_bytes([c[0], c[1]]) as f64,
                "UINT16" => u16::from_le_bytes([c[0], c[1]]) as f64,
                "INT32" => i32::from_le_bytes(c.try_into().expect("4")) as f64,
                "UINT32" => u32::from_le_bytes(c.try_into().expect("4")) as f64,
                "FLOAT32" => f32::from_le_bytes(c.try_into().expect("4")) as f64,
                "INT64" => i64::from_le_bytes(c.try_into().expect("8")) as f64,
                "UINT64" => u64::from_le_bytes(c.try_into().expect("8")) as f64,
                _ => f64::from_le_bytes(c.try_into().expect("8")),
            })
            .collect(),
    )
}
