//! API Boundary (files): Wavefront OBJ import and export of triangle meshes.
//!
//! Written in-house rather than with tobj because users' files must fail with the line that
//! is wrong (NaN, a bad index, a polygon), which tobj does not report, and because stable ids
//! travel in `#sf-v` / `#sf-f` comment lines that other tools ignore and that we read back.

use std::fmt::Write as _;

use glam::DVec3;

use crate::mesh::{Mesh, MeshError, StableId};
use crate::topology::Surface;

/// What is wrong with an OBJ file; names the line (1-based) or the element.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ObjError {
    /// A line could not be parsed.
    #[error("line {line}: {what}")]
    Syntax {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
    /// No faces in the file.
    #[error("the file has no faces")]
    Empty,
    /// A triangle has (almost) zero area.
    #[error("face {face} (line {line}) has zero area")]
    ZeroArea {
        /// 0-based face index.
        face: usize,
        /// Its line.
        line: usize,
    },
    /// The faces do not form a manifold, consistently oriented mesh.
    #[error("{0} (faces and vertices are numbered from 0 in file order)")]
    Mesh(#[from] MeshError),
    /// Stable-id comments do not match the element counts.
    #[error("line {line}: {what}")]
    Ids {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        what: String,
    },
}

/// Writes a surface as OBJ, with its stable ids in `#sf-v` and `#sf-f` comment lines.
/// Coordinates use the shortest representation that reads back to the same f64.
pub fn write_obj(s: &Surface) -> String {
    let mut out = String::with_capacity(s.positions.len() * 48 + s.mesh.face_count() * 24);
    let _ = writeln!(
        out,
        "# spaceframe {}: {} vertices, {} faces",
        env!("CARGO_PKG_VERSION"),
        s.positions.len(),
        s.mesh.face_count()
    );
    for p in &s.positions {
        let _ = writeln!(out, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in s.mesh.triangles() {
        let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    for u in s.mesh.vertex_uids() {
        let _ = writeln!(out, "#sf-v {}", u.0);
    }
    for u in s.mesh.face_uids() {
        let _ = writeln!(out, "#sf-f {}", u.0);
    }
    out
}

/// A `v` line's three finite coordinates (`index`: the vertices before it).
fn vertex<'a>(
    mut it: impl Iterator<Item = &'a str>,
    index: usize,
    syntax: &dyn Fn(String) -> ObjError,
) -> Result<DVec3, ObjError> {
    let mut c = [0.0; 3];
    for (i, slot) in c.iter_mut().enumerate() {
        let tok =
            it.next().ok_or_else(|| syntax(format!("vertex needs 3 coordinates, found {i}")))?;
        let x: f64 = tok.parse().map_err(|_| syntax(format!("{tok:?} is not a number")))?;
        if !x.is_finite() {
            return Err(syntax(format!("vertex {index} has a non-finite coordinate {tok}")));
        }
        *slot = x;
    }
    Ok(DVec3::from(c))
}

/// An `f` line's triangle, 0-based (`n`: the vertices defined so far; negative indices
/// count back from there, as OBJ allows).
fn face<'a>(
    it: impl Iterator<Item = &'a str>,
    n: usize,
    syntax: &dyn Fn(String) -> ObjError,
) -> Result<[u32; 3], ObjError> {
    let corners: Vec<&str> = it.collect();
    if corners.len() != 3 {
        return Err(syntax(format!(
            "face has {} corners; only triangles are supported",
            corners.len()
        )));
    }
    let mut t = [0u32; 3];
    for (slot, tok) in t.iter_mut().zip(&corners) {
        let idx = tok.split('/').next().unwrap_or("");
        let i: i64 = idx.parse().map_err(|_| syntax(format!("{tok:?} is not a vertex index")))?;
        let n = n as i64;
        let z = if i > 0 { i - 1 } else { n + i };
        if i == 0 || z < 0 || z >= n {
            return Err(syntax(format!(
                "vertex index {i} is out of range (1..={n} defined so far)"
            )));
        }
        *slot = z as u32;
    }
    Ok(t)
}

/// No triangle of three distinct vertices has zero area.
fn check_areas(positions: &[DVec3], tris: &[[u32; 3]], lines: &[usize]) -> Result<(), ObjError> {
    for (f, t) in tris.iter().enumerate() {
        let [a, b, c] = t.map(|i| positions[i as usize]);
        let area2 = (b - a).cross(c - a).length();
        let scale =
            (b - a).length_squared().max((c - a).length_squared()).max((c - b).length_squared());
        if area2 <= 1e-12 * scale && t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            return Err(ObjError::ZeroArea { face: f, line: lines[f] });
        }
    }
    Ok(())
}

/// Reads an OBJ triangle mesh (`v` and `f` lines; texture and normal indices are ignored;
/// negative indices count from the end). Stable ids are restored when present.
pub fn read_obj(text: &str) -> Result<Surface, ObjError> {
    let mut positions = Vec::new();
    let mut tris = Vec::new();
    let mut face_lines = Vec::new();
    let (mut vids, mut fids) = (Vec::new(), Vec::new());
    let mut id_line = 0;
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let syntax = |what: String| ObjError::Syntax { line, what };
        let mut it = raw.split_whitespace();
        match it.next() {
            Some("v") => positions.push(vertex(it, positions.len(), &syntax)?),
            Some("f") => {
                tris.push(face(it, positions.len(), &syntax)?);
                face_lines.push(line);
            }
            Some("#sf-v") | Some("#sf-f") => {
                let is_v = raw.starts_with("#sf-v");
                let tok = it.next().unwrap_or("");
                let u: u64 = tok.parse().map_err(|_| ObjError::Ids {
                    line,
                    what: format!("{tok:?} is not a stable id"),
                })?;
                if is_v { &mut vids } else { &mut fids }.push(StableId(u));
                id_line = line;
            }
            _ => {}
        }
    }
    if tris.is_empty() {
        return Err(ObjError::Empty);
    }
    check_areas(&positions, &tris, &face_lines)?;
    let mesh = if vids.is_empty() && fids.is_empty() {
        Mesh::from_triangles(positions.len(), &tris)?
    } else {
        if vids.len() != positions.len() || fids.len() != tris.len() {
            return Err(ObjError::Ids {
                line: id_line,
                what: format!(
                    "{} vertex ids and {} face ids for {} vertices and {} faces",
                    vids.len(),
                    fids.len(),
                    positions.len(),
                    tris.len()
                ),
            });
        }
        Mesh::from_triangles_with_ids(positions.len(), &tris, vids, fids)?
    };
    Ok(Surface { mesh, positions })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_geometry_and_ids_exactly() {
        let plan = crate::topology::ptq::ptq(
            &crate::topology::outline::Outline::disc(20.0),
            &crate::topology::ptq::PlanSettings {
                coarse_edge: 8.0,
                levels: 2,
                ..Default::default()
            },
        )
        .unwrap();
        let s = plan.surface();
        let back = read_obj(&write_obj(s)).unwrap();
        assert_eq!(&back, s);
    }

    #[test]
    fn bad_files_name_the_line() {
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n").unwrap_err();
        assert_eq!(e.to_string(), "line 3: vertex 2 has a non-finite coordinate nan");
        let e = read_obj("v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap_err();
        assert!(e.to_string().starts_with("line 3: vertex index 3 is out of range"), "{e}");
        assert_eq!(read_obj("").unwrap_err(), ObjError::Empty);
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap_err();
        assert_eq!(e, ObjError::ZeroArea { face: 0, line: 4 });
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n").unwrap_err();
        assert!(e.to_string().contains("only triangles"), "{e}");
        // Two faces with the same winding across their shared edge.
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nf 1 2 3\nf 1 2 4\n").unwrap_err();
        assert!(e.to_string().contains("inconsistent orientation"), "{e}");
        // A bow tie: non-manifold vertex.
        let e = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n")
            .unwrap_err();
        assert!(e.to_string().contains("vertex 0 is non-manifold"), "{e}");
        // Slash forms and negative indices are accepted.
        let s = read_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 -1//1\n").unwrap();
        assert_eq!(s.mesh.face_count(), 1);
    }
}
