//! The double layer (step 10): regular tetrahedra on a flat equilateral patch, counts from
//! V, E, F, the guaranteed offset where a constant offset fails, and the GLB and CSV files
//! read back with the same counts and ids.

use glam::DVec3;
use spaceframe::export::{
    frame_glb, read_bars_csv, read_nodes_csv, write_bars_csv, write_nodes_csv, ColorBy,
};
use spaceframe::frame::offset::{constant_offset, triangle_tree, variable_offset, verify};
use spaceframe::frame::{double_layer, frame_metrics, BarKind, FrameError, Layer};
use spaceframe::geom::closest_on_triangle;
use spaceframe::mesh::{NodeId, VertexId};
use spaceframe::topology::{hex_patch, Surface};

fn boundary_edges(s: &Surface) -> usize {
    s.mesh.edges().filter(|e| s.mesh.is_boundary_edge(*e)).count()
}

#[test]
fn equilateral_patch_gives_regular_tetrahedra() {
    let a = 3.0;
    let h = a * (2.0f64 / 3.0).sqrt();
    let s = hex_patch(4, a).unwrap();
    let (v, e, f, eb) =
        (s.mesh.vertex_count(), s.mesh.edge_count(), s.mesh.face_count(), boundary_edges(&s));
    let frame = double_layer(&s, &vec![h; v]).unwrap();

    // Counts from V, E, F: nodes V + F, top chords E, diagonals 3F, bottom chords E - E_b,
    // and because 3F = 2E - E_b, bars = 6F.
    assert_eq!(3 * f, 2 * e - eb);
    assert_eq!(frame.nodes.len(), v + f);
    assert_eq!(frame.count(BarKind::TopChord), e);
    assert_eq!(frame.count(BarKind::Diagonal), 3 * f);
    assert_eq!(frame.count(BarKind::BottomChord), e - eb);
    assert_eq!(frame.bars.len(), 6 * f);

    for (i, k) in frame.kind.iter().enumerate() {
        let l = frame.length(i);
        match k {
            BarKind::TopChord | BarKind::Diagonal => {
                assert!((l - a).abs() < 1e-12 * a, "bar {i} {k:?} length {l}")
            }
            BarKind::BottomChord => {
                assert!((l - a / 3f64.sqrt()).abs() < 1e-12 * a, "bar {i} length {l}")
            }
        }
    }
    // The three diagonals at every bottom node are 60 degrees apart.
    for face in s.mesh.faces() {
        let b = frame.nodes[frame.bottom_node(face).index()];
        let d = s.mesh.face_vertices(face).map(|c| (s.positions[c.index()] - b).normalize());
        for (i, j) in [(0, 1), (1, 2), (0, 2)] {
            let angle = d[i].dot(d[j]).clamp(-1.0, 1.0).acos().to_degrees();
            assert!((angle - 60.0).abs() < 1e-9, "face {face}: {angle}");
        }
    }

    let m = frame_metrics(&frame, &s, 0.005);
    assert_eq!(
        m.valence_top.get(&12),
        Some(&(v - s.mesh.vertices().filter(|u| s.mesh.is_boundary_vertex(*u)).count()))
    );
    let interior_faces = s
        .mesh
        .faces()
        .filter(|f| {
            s.mesh.face_halfedges(*f).iter().all(|h| !s.mesh.is_boundary_halfedge(h.twin()))
        })
        .count();
    assert_eq!(m.valence_bottom.get(&6), Some(&interior_faces));
    assert_eq!(m.by_kind[&BarKind::Diagonal].length_bins, 1);
    assert_eq!(m.length_bins, 2, "a and a/sqrt 3");
    assert!((m.depth.min - h).abs() < 1e-12 && (m.depth.max - h).abs() < 1e-12, "{:?}", m.depth);
    // The smallest member angle is between the diagonals of two adjacent faces at a top
    // node: unit vectors with plan parts a/sqrt 3 at 60 degrees and vertical parts h give
    // cos = (a^2/3 cos 60 + 2a^2/3) / a^2 = 5/6. Every other pair is 60 degrees or more.
    assert!(
        (m.member_angle_min_deg - (5.0f64 / 6.0).acos().to_degrees()).abs() < 1e-9,
        "{}",
        m.member_angle_min_deg
    );
    assert!(
        m.node_min_angle_histogram.keys().all(|k| *k == 30 || *k == 60),
        "{:?}",
        m.node_min_angle_histogram
    );
    assert_eq!(frame.layer(NodeId::new(0)), Layer::Top);
    assert_eq!(frame.layer(frame.bottom_node(spaceframe::mesh::FaceId::new(0))), Layer::Bottom);
}

/// A roof ridge with a 90-degree crease along y = 0 (z = 2 - |y|), the crease on edges.
fn ridge(n: usize) -> Surface {
    let mut x = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let (px, py) = (4.0 * i as f64 / n as f64, -2.0 + 4.0 * j as f64 / n as f64);
            x.push(DVec3::new(px, py, 2.0 - py.abs()));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    Surface::new(x, &t).unwrap()
}

/// A coarse cylinder segment: radius 1, 12 sides over 180 degrees, faces pointing out.
fn cylinder() -> Surface {
    let (sides, rows) = (6, 4);
    let mut x = Vec::new();
    for j in 0..=rows {
        for i in 0..=sides {
            let t = std::f64::consts::PI * i as f64 / sides as f64;
            x.push(DVec3::new(t.cos(), j as f64 * 0.5, t.sin()));
        }
    }
    let id = |i: usize, j: usize| (j * (sides + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..rows {
        for i in 0..sides {
            t.push([id(i, j), id(i + 1, j + 1), id(i + 1, j)]);
            t.push([id(i, j), id(i, j + 1), id(i + 1, j + 1)]);
        }
    }
    Surface::new(x, &t).unwrap()
}

/// Brute force, independent of the library's triangle-triangle distance: sample each
/// offset face densely and take the closest point on every original face.
fn sampled_min_distance(s: &Surface, y: &[DVec3]) -> f64 {
    let originals: Vec<[DVec3; 3]> =
        s.mesh.faces().map(|f| s.mesh.face_vertices(f).map(|v| s.positions[v.index()])).collect();
    let mut best = f64::INFINITY;
    let k = 12;
    for f in s.mesh.faces() {
        let [a, b, c] = s.mesh.face_vertices(f).map(|v| y[v.index()]);
        for i in 0..=k {
            for j in 0..=k - i {
                let p = a + (b - a) * (i as f64 / k as f64) + (c - a) * (j as f64 / k as f64);
                for t in &originals {
                    best = best.min(closest_on_triangle(p, *t).distance(p));
                }
            }
        }
    }
    best
}

#[test]
fn variable_offset_keeps_the_distance_where_a_constant_offset_fails() {
    for (name, s, d) in [("ridge", ridge(8), 0.3), ("cylinder", cylinder(), 0.3)] {
        let want = vec![d; s.positions.len()];
        let face_req = vec![d; s.mesh.face_count()];
        let tree = triangle_tree(&s.mesh, &s.positions);

        let constant = constant_offset(&s.mesh, &s.positions, d, -1.0);
        let c = verify(&s.mesh, &tree, &constant, &face_req);
        let c_sampled = sampled_min_distance(&s, &constant);
        assert!(
            c.min_distance < 0.99 * d && c_sampled < 0.99 * d,
            "{name}: a constant offset should fall short: {} / {c_sampled}",
            c.min_distance
        );

        let (y, report) = variable_offset(&s.mesh, &s.positions, &want, -1.0).unwrap();
        let sampled = sampled_min_distance(&s, &y);
        assert!(report.min_ratio >= 1.0 - 1e-9, "{name}: {report:?}");
        assert!(report.min_distance >= d * (1.0 - 1e-9), "{name}: {report:?}");
        assert!(sampled >= d * (1.0 - 1e-9), "{name}: sampled {sampled}");
        // The sampled distance can only be larger than the exact one.
        assert!(
            sampled >= report.min_distance - 1e-12,
            "{name}: {sampled} < {}",
            report.min_distance
        );
        eprintln!("{name}: constant {:.4} (sampled {c_sampled:.4}), variable {:.6}, offsets {:.4}..{:.4}, corrections {}", c.min_distance, report.min_distance, report.min_offset, report.max_offset, report.corrections);
    }
    // On the ridge the crease vertices go down by d / cos 45 exactly.
    let s = ridge(8);
    let (y, _) =
        variable_offset(&s.mesh, &s.positions, &vec![0.3; s.positions.len()], -1.0).unwrap();
    let crease = 4 * 9 + 3; // j = 4 (y = 0), i = 3
    assert!((s.positions[crease].z - y[crease].z - 0.3 * 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn bad_depths_are_named() {
    let s = hex_patch(1, 1.0).unwrap();
    let mut depth = vec![0.5; 7];
    depth[3] = f64::NAN;
    assert!(
        matches!(double_layer(&s, &depth), Err(FrameError::BadDepth { vertex, value }) if vertex == VertexId::new(3) && value.is_nan())
    );
    assert!(matches!(
        double_layer(&s, &[0.5; 3]),
        Err(FrameError::DepthCount { expected: 7, found: 3 })
    ));
    assert!(double_layer(&s, &[-1.0; 7]).unwrap_err().to_string().contains("vertex 0"));
}

fn dome() -> Surface {
    spaceframe::demo::test_surface(5, 3.0).unwrap()
}

#[test]
fn glb_reads_back_with_the_same_counts_and_ids() {
    let s = dome();
    let mut frame = double_layer(&s, &vec![1.2; s.positions.len()]).unwrap();
    let forces: Vec<f64> = (0..s.mesh.edge_count()).map(|e| e as f64 - 10.0).collect();
    frame.set_top_chord_forces(&forces).unwrap();
    let m = frame_metrics(&frame, &s, 0.005);
    let bytes =
        frame_glb(&frame, &s, &m, ColorBy::Force, serde_json::json!({"scenario": "test"})).unwrap();

    let gltf = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = gltf.blob.as_deref().unwrap();
    let extras: serde_json::Value =
        serde_json::from_str(gltf.document.as_json().asset.extras.as_ref().unwrap().get()).unwrap();
    assert_eq!(extras["metrics"]["bars"], frame.bars.len());
    assert_eq!(extras["summary"]["scenario"], "test");
    let centre = gltf
        .document
        .nodes()
        .find(|n| n.name() == Some("spaceframe"))
        .unwrap()
        .transform()
        .decomposed()
        .0;

    let mut seen = 0;
    for mesh in gltf.document.meshes() {
        let prim = mesh.primitives().next().unwrap();
        let reader = prim.reader(|_| Some(blob));
        let pos: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
        let ex: serde_json::Value =
            serde_json::from_str(mesh.extras().as_ref().unwrap().get()).unwrap();
        let name = mesh.name().unwrap();
        // Back to z-up model coordinates: x = X, y = -Z, z = Y.
        let model = |p: [f32; 3]| {
            DVec3::new(
                (p[0] + centre[0]) as f64,
                -(p[2] + centre[2]) as f64,
                (p[1] + centre[1]) as f64,
            )
        };
        match name {
            "cladding" => {
                assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
                assert_eq!(pos.len(), s.positions.len());
                assert_eq!(
                    reader.read_indices().unwrap().into_u32().count(),
                    3 * s.mesh.face_count()
                );
                let uids: Vec<u64> = serde_json::from_value(ex["face_uids"].clone()).unwrap();
                assert_eq!(uids, s.mesh.face_uids().iter().map(|u| u.0).collect::<Vec<_>>());
                for n in reader.read_normals().unwrap() {
                    assert!(((n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt() - 1.0).abs() < 1e-6);
                }
            }
            "top_chords" | "diagonals" | "bottom_chords" => {
                assert_eq!(prim.mode(), gltf::mesh::Mode::Lines);
                let kind = match name {
                    "top_chords" => BarKind::TopChord,
                    "diagonals" => BarKind::Diagonal,
                    _ => BarKind::BottomChord,
                };
                let bars: Vec<usize> =
                    (0..frame.bars.len()).filter(|b| frame.kind[*b] == kind).collect();
                assert_eq!(pos.len(), 2 * bars.len(), "{name}");
                assert_eq!(reader.read_colors(0).unwrap().into_rgba_u8().count(), pos.len());
                let uids: Vec<u64> = serde_json::from_value(ex["bar_node_uids"].clone()).unwrap();
                for (k, b) in bars.iter().enumerate() {
                    for end in 0..2 {
                        let node = frame.bars[*b][end];
                        assert_eq!(uids[2 * k + end], frame.node_uid[node.index()].0);
                        assert!(
                            model(pos[2 * k + end]).distance(frame.nodes[node.index()]) < 1e-5,
                            "{name} bar {b}"
                        );
                    }
                }
                seen += bars.len();
            }
            "top_nodes" | "bottom_nodes" => {
                assert_eq!(prim.mode(), gltf::mesh::Mode::Points);
                let uids: Vec<u64> = serde_json::from_value(ex["node_uids"].clone()).unwrap();
                assert_eq!(uids.len(), pos.len());
                let offset = if name == "top_nodes" { 0 } else { frame.top_count };
                assert_eq!(uids[0], frame.node_uid[offset].0);
            }
            other => panic!("unexpected mesh {other}"),
        }
    }
    assert_eq!(seen, frame.bars.len());
}

#[test]
fn csv_reads_back() {
    let s = dome();
    let mut frame = double_layer(&s, &vec![1.2; s.positions.len()]).unwrap();
    frame.set_top_chord_forces(&vec![-1250.5; s.mesh.edge_count()]).unwrap();
    let (mut nodes, mut bars) = (Vec::new(), Vec::new());
    write_nodes_csv(&frame, None, &mut nodes).unwrap();
    write_bars_csv(&frame, None, &mut bars).unwrap();
    let header = String::from_utf8(bars.clone()).unwrap();
    assert!(header.starts_with("id,node_a,node_b,type,length,force,part\n0,"), "{}", &header[..60]);
    let n = read_nodes_csv(&nodes[..]).unwrap();
    let b = read_bars_csv(&bars[..]).unwrap();
    assert_eq!(n.len(), frame.nodes.len());
    assert_eq!(b.len(), frame.bars.len());
    for (i, row) in n.iter().enumerate() {
        assert_eq!(row.uid, frame.node_uid[i].0);
        assert_eq!(DVec3::new(row.x, row.y, row.z), frame.nodes[i], "exact round trip");
    }
    for (i, row) in b.iter().enumerate() {
        assert_eq!(row.kind, frame.kind[i]);
        assert_eq!(row.length, frame.length(i));
        assert_eq!(row.force, frame.force[i]);
        assert_eq!([row.node_a, row.node_b], frame.bars[i].map(|n| frame.node_uid[n.index()].0));
    }
    assert!(read_bars_csv(&b"id,node_a\n1,x\n"[..]).unwrap_err().to_string().contains("line"));
}

/// The bottom nodes' distances measured in the offset check's walk (step 10 reports them)
/// are the distances to the nearest cladding face, by brute force over every face, and the
/// metrics built from them are those built by searching again.
#[test]
fn bottom_depths_from_the_offset_walk_are_the_nearest_distances() {
    use spaceframe::frame::{double_layer_measured, frame_metrics_measured};
    for (name, s, d) in [("ridge", ridge(8), 0.3), ("cylinder", cylinder(), 0.3)] {
        let tree = triangle_tree(&s.mesh, &s.positions);
        let depth = vec![d; s.positions.len()];
        let (frame, measured) = double_layer_measured(&s, tree, &depth, &|_, _| false).unwrap();
        assert_eq!(measured.len(), s.mesh.face_count());
        for (k, got) in measured.iter().enumerate() {
            let p = frame.nodes[frame.top_count + k];
            let want = s
                .mesh
                .faces()
                .map(|f| {
                    let t = s.mesh.face_vertices(f).map(|v| s.positions[v.index()]);
                    closest_on_triangle(p, t).distance(p)
                })
                .fold(f64::INFINITY, f64::min);
            assert!((got - want).abs() <= 1e-12 * want.max(1.0), "{name} node {k}: {got} {want}");
        }
        assert_eq!(
            frame_metrics_measured(&frame, &measured, 0.01),
            frame_metrics(&frame, &s, 0.01)
        );
    }
}
