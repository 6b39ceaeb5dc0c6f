//! The command line as a user runs it (in-process through `cli::run`).

use spaceframe::cli::run;

fn run_ok(args: &[&str]) -> String {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    let mut out = Vec::new();
    run(&args, &mut out).unwrap_or_else(|e| panic!("{args:?}: {e}"));
    String::from_utf8(out).unwrap()
}

fn run_err(args: &[&str]) -> String {
    let args: Vec<String> = args.iter().map(|s| s.to_string()).collect();
    run(&args, &mut Vec::new()).unwrap_err().to_string()
}

#[test]
fn topology_then_mesh_metrics_round_trip() {
    let dir = std::env::temp_dir().join(format!("sf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let outline = dir.join("outline.json");
    std::fs::write(
        &outline,
        r#"{"points": [[0,0],[60,0],[60,40],[0,40]], "bulges": [0, 0.3, 0, 0]}"#,
    )
    .unwrap();
    let plan = dir.join("plan.obj");
    let printed = run_ok(&[
        "topology",
        "--outline",
        outline.to_str().unwrap(),
        "--levels",
        "2",
        "--coarse-edge",
        "8",
        "--out",
        plan.to_str().unwrap(),
    ]);
    let from_topology: serde_json::Value = serde_json::from_str(&printed).unwrap();
    let from_file: serde_json::Value =
        serde_json::from_str(&run_ok(&["mesh-metrics", plan.to_str().unwrap()])).unwrap();
    assert_eq!(from_topology, from_file, "metrics of the written OBJ equal those printed");
    assert!(from_file["bars"].as_u64().unwrap() > 1000);

    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"points": [[0,0],[1,1],[1,0],[0,1]]}"#).unwrap();
    let e =
        run_err(&["topology", "--outline", bad.to_str().unwrap(), "--out", plan.to_str().unwrap()]);
    assert!(e.contains("bad.json") && e.contains("intersect"), "{e}");
    std::fs::write(&bad, r#"{"points": [[0,0],[1,0],[0,1]], "colour": 3}"#).unwrap();
    let e =
        run_err(&["topology", "--outline", bad.to_str().unwrap(), "--out", plan.to_str().unwrap()]);
    assert!(e.contains("unknown field `colour`"), "{e}");
    let empty = dir.join("empty.obj");
    std::fs::write(&empty, "").unwrap();
    assert!(run_err(&["mesh-metrics", empty.to_str().unwrap()]).contains("no faces"));
    assert!(run_err(&["mesh-metrics", "/nonexistent.obj"]).contains("/nonexistent.obj"));
    assert!(run_err(&["frobnicate"]).contains("unknown command"));
    assert!(run_err(&["mesh-metrics", "x.obj", "--tolerance", "abc"])
        .contains("--tolerance must be a number"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn welding_repairs_a_face_soup() {
    // Two triangles with their own copies of the shared edge's vertices.
    let dir = std::env::temp_dir().join(format!("sf-weld-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let soup = dir.join("soup.obj");
    std::fs::write(
        &soup,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0.0000001\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 4 5 6\n",
    )
    .unwrap();
    let m: serde_json::Value =
        serde_json::from_str(&run_ok(&["mesh-metrics", soup.to_str().unwrap(), "--weld", "1e-6"]))
            .unwrap();
    assert_eq!((m["vertices"].as_u64(), m["bars"].as_u64()), (Some(4), Some(5)));
    let m: serde_json::Value =
        serde_json::from_str(&run_ok(&["mesh-metrics", soup.to_str().unwrap()])).unwrap();
    assert_eq!(m["vertices"].as_u64(), Some(6));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn relax_writes_the_result_file_and_the_schema_lists_every_key() {
    let dir = std::env::temp_dir().join(format!("sf-relax-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("result.json");
    let printed = run_ok(&[
        "relax",
        concat!(env!("CARGO_MANIFEST_DIR"), "/examples/chain.json"),
        "--out",
        out.to_str().unwrap(),
        "--tolerance",
        "1e-12",
    ]);
    assert!(printed.contains("\"converged\":true"), "{printed}");
    let result: spaceframe::relax::NetworkResult =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    // The chain's closed form: z_i = (P / 2q) i (i - n), P = 1, q = 2, n = 4.
    for (i, p) in result.nodes.iter().enumerate() {
        let z = 0.25 * i as f64 * (i as f64 - 4.0);
        assert!((p[2] - z).abs() < 1e-9, "node {i}");
    }
    assert_eq!(result.bar_forces.len(), 4);
    let schema: serde_json::Value = serde_json::from_str(&run_ok(&["schema", "network"])).unwrap();
    for key in
        ["nodes", "bars", "rest_length", "stiffness", "force_density", "fixed", "anchors", "loads"]
    {
        assert!(schema["properties"].get(key).is_some(), "schema lacks {key}");
    }
    let bad = dir.join("bad.json");
    std::fs::write(&bad, r#"{"nodes": [[0,0,0],[1,0,0]], "bars": [[0,1]], "stiffness": [1, 2]}"#)
        .unwrap();
    assert!(
        run_err(&["relax", bad.to_str().unwrap()]).contains("stiffness has 2 entries, expected 1")
    );
    std::fs::write(&bad, r#"{"nodes": [[0,0,0],[1,0,0]], "bars": [[0,1]], "stiffness": 1}"#)
        .unwrap();
    assert!(run_err(&["relax", bad.to_str().unwrap()]).contains("no support"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn smooth_prints_metrics_before_and_after_and_keeps_ids() {
    let dir = std::env::temp_dir().join(format!("sf-smooth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plan = dir.join("plan.obj");
    let outline = dir.join("outline.json");
    std::fs::write(&outline, r#"{"points": [[0,0],[50,0],[50,30],[0,30]]}"#).unwrap();
    run_ok(&[
        "topology",
        "--outline",
        outline.to_str().unwrap(),
        "--levels",
        "1",
        "--coarse-edge",
        "6",
        "--out",
        plan.to_str().unwrap(),
    ]);
    let out = dir.join("smooth.obj");
    let r: serde_json::Value = serde_json::from_str(&run_ok(&[
        "smooth",
        plan.to_str().unwrap(),
        "--method",
        "odt",
        "--iterations",
        "20",
        "--fix-boundary",
        "--out",
        out.to_str().unwrap(),
    ]))
    .unwrap();
    let (cv0, cv1) = (
        r["before"]["edge_length_cv"].as_f64().unwrap(),
        r["after"]["edge_length_cv"].as_f64().unwrap(),
    );
    assert!(cv1 < cv0, "ODT lowers the edge-length CV: {cv0} -> {cv1}");
    assert_eq!(r["progress"]["iteration"], 20);
    let a = spaceframe::obj::read_obj(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    let b = spaceframe::obj::read_obj(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(a.mesh, b.mesh, "same topology and stable ids");
    assert!(run_err(&["smooth", plan.to_str().unwrap(), "--method", "taubin", "--out", "x.obj"])
        .contains("odt or laplacian"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn frame_writes_glb_and_csv_and_deepens_with_span() {
    let dir = std::env::temp_dir().join(format!("sf-cli-frame-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("dome.obj");
    run_ok(&["demo", "6", "4", "--obj", obj.to_str().unwrap()]);
    let glb = dir.join("frame.glb");
    let prefix = format!("{}/f-", dir.display());
    let m: serde_json::Value = serde_json::from_str(&run_ok(&[
        "frame",
        obj.to_str().unwrap(),
        "--depth",
        "1.5",
        "--depth-max",
        "3",
        "--span-ratio",
        "10",
        "--supports",
        "0,0",
        "--out",
        glb.to_str().unwrap(),
        "--csv",
        &prefix,
    ]))
    .unwrap();
    let faces = 216;
    assert_eq!(m["bars"], 6 * faces);
    // Depth 2 d / 10 clamped to 1.5..3: the far rim of the 30 m dome is at the maximum.
    assert!(m["depth"]["min"].as_f64().unwrap() >= 1.5 - 1e-9);
    assert!(m["depth"]["max"].as_f64().unwrap() > 2.9, "{}", m["depth"]);
    assert!(m["offset"]["min_ratio"].as_f64().unwrap() >= 1.0 - 1e-9);
    let bytes = std::fs::read(&glb).unwrap();
    assert_eq!(&bytes[..4], b"glTF");
    let bars = std::fs::read_to_string(format!("{prefix}bars.csv")).unwrap();
    assert_eq!(bars.lines().count(), 1 + 6 * faces);
    assert!(std::fs::read_to_string(format!("{prefix}nodes.csv"))
        .unwrap()
        .starts_with("uid,layer,source_uid,x,y,z,part\n0,top,0,"));

    assert!(run_err(&["frame", obj.to_str().unwrap(), "--depth", "-1"]).contains("positive"));
    assert!(run_err(&["frame", obj.to_str().unwrap(), "--supports", "1;2"]).contains("not x,y"));
    assert!(run_err(&["frame", obj.to_str().unwrap(), "--color", "pink"]).contains("--color"));
}

/// A form finding stopped at its cap is a warning in the report; `--strict` turns it into
/// a failure (exit 1 from the binary), and a converged run passes `--strict`.
#[test]
fn strict_runs_fail_on_unconverged_form_finding() {
    let dir = std::env::temp_dir().join(format!("sf-strict-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut sc = spaceframe::scenario::small();
    sc.relax.max_iterations = 10;
    let file = dir.join("capped.json");
    std::fs::write(&file, serde_json::to_string(&sc).unwrap()).unwrap();
    let f = file.to_str().unwrap();
    let report = dir.join("report.json");
    let r = report.to_str().unwrap();
    run_ok(&["run", f, "--quiet", "--report", r]);
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&report).unwrap()).unwrap();
    assert!(
        rep["warnings"][0].as_str().unwrap().contains("did not converge"),
        "{}",
        rep["warnings"]
    );
    let e = run_err(&["run", f, "--quiet", "--strict"]);
    assert!(e.contains("--strict"), "{e}");
    let ok = dir.join("ok.json");
    std::fs::write(&ok, serde_json::to_string(&spaceframe::scenario::small()).unwrap()).unwrap();
    run_ok(&["run", ok.to_str().unwrap(), "--quiet", "--strict"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn drain_prints_its_rounds_and_writes_the_best_scenario() {
    let dir = std::env::temp_dir().join(format!("sf-drain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("small.json");
    std::fs::write(&file, serde_json::to_string(&spaceframe::scenario::small()).unwrap()).unwrap();
    let out = dir.join("drained.json");
    let (f, o) = (file.to_str().unwrap(), out.to_str().unwrap());
    let text =
        run_ok(&["drain", f, "--level", "1", "--rounds", "3", "--target", "0.5", "--out", o]);
    let rounds: Vec<serde_json::Value> =
        text.lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    assert!(!rounds.is_empty() && rounds.len() <= 3, "{text}");
    assert!(rounds.iter().all(|r| r["max_lean_deg"].is_number()), "{text}");
    assert!(text.contains("target 0.5 deg"), "{text}");
    let sc = spaceframe::scenario::Scenario::parse(&std::fs::read_to_string(&out).unwrap());
    sc.expect("the written scenario reads back");
    assert!(run_err(&["drain", f, "--rounds", "0"]).contains("--rounds"));
    std::fs::remove_dir_all(&dir).ok();
}

/// `init` writes each named scenario (`scenario::NAMED`): the default airport, the small
/// test one, and the airport at the paper's bar count with its review model's own plan and
/// controls; each parses back to the preset.
#[test]
fn init_writes_every_named_scenario() {
    use spaceframe::scenario::{named, Scenario, NAMED};
    for (flag, name) in [(None, "airport"), (Some("--small"), "small"), (Some("--paper"), "paper")]
    {
        let args: Vec<&str> = std::iter::once("init").chain(flag).collect();
        let sc = Scenario::parse(&run_ok(&args)).unwrap();
        assert_eq!(Some(sc), named(name), "{name}");
    }
    assert_eq!(NAMED[0], "airport", "the default first");
    let paper = named("paper").unwrap();
    assert_eq!((paper.topology.coarse_edge, paper.topology.review_edge()), (22.0, 33.0));
    assert!(paper.funnels.iter().all(|f| f.review.is_some()));
    assert!(run_err(&["init", "--large"]).contains("--large"));
}
