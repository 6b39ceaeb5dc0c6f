//! Bad inputs as a new user or a hostile file would give them, in one table: every case is
//! refused with a message that names the field, element or line at fault, within a second,
//! and never with a panic or a silent acceptance. (The share-link cases are in the studio's
//! end-to-end test: the decoder is the page's.)

use std::time::{Duration, Instant};

use spaceframe::scenario::{small, Scenario};

/// What a case feeds in.
enum Input {
    /// A scenario edited from the small one.
    Scenario(fn(&mut serde_json::Value)),
    /// NETWORK.json text.
    Network(&'static str),
    /// OBJ text.
    Obj(&'static str),
    /// glTF or GLB bytes.
    Gltf(Vec<u8>),
    /// OUTLINE.json text for the plan command.
    Outline(&'static str),
}

fn refuse(input: &Input) -> Result<String, String> {
    let fail = |what: &str| Err(format!("accepted: {what}"));
    match input {
        Input::Scenario(edit) => {
            let mut v = serde_json::to_value(small()).unwrap();
            edit(&mut v);
            match Scenario::parse(&v.to_string()) {
                Err(e) => Ok(e.to_string()),
                Ok(sc) => match spaceframe::pipeline::run(
                    &sc,
                    spaceframe::pipeline::Level::Levels(0),
                    &mut |_| {},
                ) {
                    Err(e) => Ok(e.to_string()),
                    Ok(_) => fail("scenario"),
                },
            }
        }
        Input::Network(text) => {
            let file = match spaceframe::relax::NetworkFile::parse(text) {
                Err(e) => return Ok(e),
                Ok(f) => f,
            };
            let net = match file.to_network() {
                Err(e) => return Ok(e.to_string()),
                Ok(n) => n,
            };
            let settings = spaceframe::relax::Settings { max_iterations: 10, ..Default::default() };
            match spaceframe::relax::relax(&net, &settings) {
                Err(e) => Ok(e.to_string()),
                Ok(_) => fail("network"),
            }
        }
        Input::Obj(text) => match spaceframe::obj::read_obj(text) {
            Err(e) => Ok(e.to_string()),
            Ok(_) => fail("obj"),
        },
        Input::Gltf(bytes) => match spaceframe::export::read_gltf(bytes, 1 << 20) {
            Err(e) => Ok(e.to_string()),
            Ok(_) => fail("gltf"),
        },
        Input::Outline(text) => match spaceframe::topology::plan_from_json(text, 1, 10.0, false) {
            Err(e) => Ok(e),
            Ok(_) => fail("outline"),
        },
    }
}

fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut out = Vec::new();
    let total = 12 + 8 + j.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
    }
    out
}

const TRIANGLE: &str = r#"{"asset":{"version":"2.0"},"buffers":[{"byteLength":36}],
 "bufferViews":[{"buffer":0,"byteLength":36}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3",
   "min":[0,0,0],"max":[1,1,0]}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
 "nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0}"#;

fn triangle_bin() -> Vec<u8> {
    [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0].iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// The small scenario with the mirror axis x = 60 it is symmetric about once its one
/// unmirrored ridge is gone: the base of the symmetry cases, each then breaking one thing.
fn mirrored_about_x_60(v: &mut serde_json::Value) {
    v["symmetry"] = serde_json::json!({"point": [60.0, 0.0], "direction": [0.0, 1.0]});
    v["ridges"] = serde_json::json!([]);
}

fn cases() -> Vec<(&'static str, Input, &'static str)> {
    use serde_json::json;
    use Input::*;
    vec![
        ("funnel outside", Scenario(|v| v["funnels"][0]["centre"] = json!([500.0, 60.0])), "funnels[0].centre"),
        ("funnel radii swapped", Scenario(|v| v["funnels"][0]["ground_radius"] = json!(50.0)), "funnels[0]"),
        ("NaN height", Scenario(|v| v["funnels"][0]["height"] = json!("NaN")), "funnels[0].height"),
        ("newer version", Scenario(|v| v["version"] = json!(99)), "version"),
        ("unknown key", Scenario(|v| v["loads"]["wind"] = json!(3.0)), "loads.wind"),
        ("gate off the perimeter", Scenario(|v| v["gates"][1] = json!([80.0, 5.0])), "gates[1]"),
        ("open outline", Scenario(|v| v["outline"]["points"] = json!([[0.0, 0.0], [1.0, 0.0]])), "outline"),
        ("coarse edge 1 cm", Scenario(|v| v["topology"]["coarse_edge"] = json!(0.01)), "topology.coarse_edge"),
        ("coarse edge 1 cm, no blend", Scenario(|v| {
            v["topology"]["coarse_edge"] = json!(0.01);
            v["perimeter"]["blend_width"] = json!(0.0);
        }), "budget"),
        ("smoothing 10^12", Scenario(|v| v["smooth"]["iterations"] = json!(1_000_000_000_000u64)), "smooth.iterations"),
        ("negative patch radius", Scenario(|v| v["loads"]["patches"] = json!([{"centre": [60.0, 60.0], "radius": -5.0, "pressure": 100.0}])), "loads.patches[0]"),
        ("frame depth inverted", Scenario(|v| v["frame"] = json!({"min": 3.0, "max": 1.0, "span_ratio": 25.0})), "frame"),
        ("bridge opening above the interface", Scenario(|v| v["bridge"]["height"] = json!(8.0)), "bridge.height"),
        ("bridge deck below the ground", Scenario(|v| {
            v["bridge"]["floor"] = json!(1.5);
            v["perimeter"]["floor_plates"] = json!([1.5, 12.3]);
        }), "bridge.floor"),
        ("bridge floor between plates", Scenario(|v| v["bridge"]["floor"] = json!(7.0)), "bridge.floor"),
        ("gates too close", Scenario(|v| v["gates"][1] = json!([45.0, 0.0])), "gates[1]"),
        // Drainage controls (the small funnel: height 20, radii 14 and 3).
        ("foot offset past the rim", Scenario(|v| v["funnels"][0]["foot_offset"] = json!([9.0, 0.0])), "funnels[0].foot_offset"),
        ("foot offset NaN", Scenario(|v| v["funnels"][0]["foot_offset"] = json!(["NaN", 0.0])), "funnels[0].foot_offset"),
        ("foot hoops above the rim", Scenario(|v| v["funnels"][0]["foot_hoops"] = json!({"below": 25.0, "rest_factor": 1.0})), "funnels[0].foot_hoops.below"),
        ("foot hoops stretched", Scenario(|v| v["funnels"][0]["foot_hoops"] = json!({"below": 10.0, "rest_factor": 3.0})), "funnels[0].foot_hoops.rest_factor"),
        // Mirror symmetry (the small plan is symmetric about x = 60 but for one ridge).
        ("mirror axis without a direction", Scenario(|v| v["symmetry"] = json!({"point": [60.0, 0.0], "direction": [0.0, 0.0]})), "symmetry.direction"),
        ("outline not symmetric about the axis", Scenario(|v| v["symmetry"] = json!({"point": [60.0, 0.0], "direction": [1.0, 2.0]})), "outline"),
        ("ridge without a mirror partner", Scenario(|v| v["symmetry"] = json!({"point": [60.0, 0.0], "direction": [0.0, 1.0]})), "ridges[0]"),
        ("funnel off the axis", Scenario(|v| {
            mirrored_about_x_60(v);
            v["funnels"][0]["centre"] = json!([61.0, 60.0]);
        }), "funnels[0]"),
        ("gate without a mirror partner", Scenario(|v| {
            mirrored_about_x_60(v);
            v["gates"][1] = json!([85.0, 0.0]);
        }), "gates[0]"),
        ("arch without a mirror partner", Scenario(|v| {
            mirrored_about_x_60(v);
            v["arches"][0]["centre"] = json!([62.0, 120.0]);
        }), "arches[0]"),
        ("pressure patch without a mirror partner", Scenario(|v| {
            mirrored_about_x_60(v);
            v["loads"]["patches"] = json!([{"centre": [30.0, 30.0], "radius": 10.0, "pressure": 500.0}]);
        }), "loads.patches[0]"),
        ("arch too wide", Scenario(|v| v["arches"][0]["span"] = json!(110.0)), "arches[0]"),
        ("arch over a gate", Scenario(|v| v["arches"][0]["centre"] = json!([60.0, 0.0])), "arches[0]"),
        ("blend wider than a cell", Scenario(|v| v["perimeter"]["blend_width"] = json!(40.0)), "perimeter.blend_width"),
        ("zero section", Scenario(|v| v["sections"] = json!({"diagonal": 0.0})), "sections.diagonal"),
        ("shape points out of order", Scenario(|v| v["shape"]["z_p"]["p"] = json!([16.0, 30.0, 10.0, 28.0])), "shape.z_p.p"),
        ("canopy inside the terminal", Scenario(|v| v["canopies"] = json!([{"outline": {"points": [[50.0, 50.0], [70.0, 50.0], [70.0, 70.0]]}, "height": 9.0}])), "canopies[0].outline"),
        ("network bar to a missing node", Network(r#"{"nodes": [[0,0,0],[1,0,0]], "bars": [[0,5]], "fixed": [0], "stiffness": 1}"#), "bars"),
        ("network NaN node", Network(r#"{"nodes": [[0,0,0],[1,0,"x"]], "bars": [[0,1]]}"#), "nodes[1][2]"),
        ("network self bar", Network(r#"{"nodes": [[0,0,0],[1,0,0]], "bars": [[1,1]], "fixed": [0], "stiffness": 1}"#), "bars[0]"),
        ("network negative stiffness", Network(r#"{"nodes": [[0,0,0],[1,0,0]], "bars": [[0,1]], "fixed": [0], "stiffness": [-2]}"#), "stiffness"),
        ("network unknown key", Network(r#"{"nodes": [], "bars": [], "colour": 1}"#), "unknown field `colour`"),
        ("network per-bar list too short", Network(r#"{"nodes": [[0,0,0],[1,0,0],[0,1,0]], "bars": [[0,1],[1,2]], "fixed": [0], "stiffness": [1]}"#), "stiffness"),
        ("network empty", Network(r#"{"nodes": [], "bars": []}"#), "no nodes"),
        ("obj face index out of range", Obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"), "line 4"),
        ("obj bad number", Obj("v 0 0 zero\n"), "line 1"),
        ("obj no faces", Obj("v 0 0 0\nv 1 0 0\n"), "face"),
        ("obj non-manifold edge", Obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 1 1 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"), "edge"),
        ("gltf not json", Gltf(b"this is not a glTF file".to_vec()), "not a valid glTF"),
        ("gltf truncated glb", Gltf(glb(TRIANGLE, &triangle_bin())[..40].to_vec()), "not a valid glTF"),
        ("gltf external buffer", Gltf(br#"{"asset": {"version": "2.0"}, "buffers": [{"byteLength": 12, "uri": "x.bin"}]}"#.to_vec()), "buffer 0"),
        ("gltf buffer shorter than declared", Gltf(glb(TRIANGLE, &triangle_bin()[..24])), "buffer 0"),
        ("gltf too big", Gltf(vec![0u8; (1 << 20) + 1]), "bytes or more, over the"),
        // Found by fuzzing (the gltf crate panicked on both).
        (
            "gltf stride shorter than an element",
            Gltf(include_bytes!("golden/fuzz/gltf-short-stride.glb").to_vec()),
            "stride 4 is shorter",
        ),
        (
            "glb header shorter than a header",
            Gltf(include_bytes!("golden/fuzz/gltf-short-header.glb").to_vec()),
            "GLB: header says 0 bytes",
        ),
        (
            "gltf positions of the wrong type",
            Gltf(include_bytes!("golden/fuzz/gltf-wrong-type.glb").to_vec()),
            "is not VEC3 float",
        ),
        (
            "gltf POSITION accessor missing",
            Gltf(include_bytes!("golden/fuzz/gltf-missing-position-accessor.glb").to_vec()),
            "POSITION is accessor",
        ),
        (
            "gltf node that is its own child",
            Gltf(include_bytes!("golden/fuzz/gltf-node-cycle.glb").to_vec()),
            "appears twice in the scene graph",
        ),
        (
            "gltf number out of range in an unknown field",
            Gltf(include_bytes!("golden/fuzz/gltf-number-out-of-range.glb").to_vec()),
            "JSON: number out of range",
        ),
        ("gltf nothing to draw", Gltf(br#"{"asset": {"version": "2.0"}}"#.to_vec()), "no triangle or line"),
        ("outline with one point", Outline(r#"{"points": [[0, 0]]}"#), "outline"),
        ("outline not json", Outline("points: 3"), "outline"),
    ]
}

#[test]
fn every_bad_input_is_refused_by_name_within_a_second() {
    let cases = cases();
    assert!(cases.len() >= 30, "{} cases", cases.len());
    let mut failures = Vec::new();
    for (name, input, want) in &cases {
        let t0 = Instant::now();
        let got = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| refuse(input)));
        let took = t0.elapsed();
        match got {
            Err(_) => failures.push(format!("{name}: panicked")),
            Ok(Err(e)) => failures.push(format!("{name}: {e}")),
            Ok(Ok(message)) if !message.contains(want) => {
                failures.push(format!("{name}: {message:?} does not name {want:?}"))
            }
            Ok(Ok(_)) if took > Duration::from_secs(1) => {
                failures.push(format!("{name}: took {took:?}"))
            }
            Ok(Ok(message)) => println!("{name}: {message}"),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
