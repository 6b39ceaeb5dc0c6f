//! The command line, as a function from arguments to output so it is tested in-process.

use std::io::Write;

/// What went wrong on the command line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    File {
        /// The file.
        path: String,
        /// The I/O error.
        source: std::io::Error,
    },
    /// An input file is malformed.
    #[error("{path}: {message}")]
    Input {
        /// The file.
        path: String,
        /// What is wrong (with line or element).
        message: String,
    },
    /// Unknown command or bad arguments.
    #[error("{0}\n\n{USAGE}")]
    Usage(String),
    /// `--strict` and the run had warnings (printed above).
    #[error("{0} warning(s) and --strict")]
    Strict(usize),
    /// Writing the output failed.
    #[error("cannot write output: {0}")]
    Io(#[from] std::io::Error),
}

const USAGE: &str = "\
usage: spaceframe <command> [args]
commands:
  mesh-metrics MESH.obj [--tolerance M] [--weld M]
                  quality metrics of a triangle mesh as JSON (bins at M metres, default 0.005)
  topology --outline OUTLINE.json --levels K [--coarse-edge H] [--voronoi] --out PLAN.obj
                  plan mesh by PTQ (or Voronoi seeds around the outline's columns); prints its
                  metrics
  relax NETWORK.json [--out RESULT.json] [--tolerance N] [--max-iterations N]
                  form finding by dynamic relaxation (format: README, schema: `schema network`)
  smooth MESH.obj --method odt|laplacian --iterations N [--gamma G] [--fix-boundary]
        --out OUT.obj
                  ODT or Laplacian smoothing on the mesh's own form; prints metrics before and
                  after
  init [FILE] [--small|--paper]
                  write the default (airport) scenario, the small test one, or the airport at
                  the paper's bar count (about 750,000 at full level), to FILE or stdout
  run [SCENARIO.json] [--level review|full|preview:L|K] [--out envelope.glb]
        [--report report.json] [--csv PREFIX] [--stages DIR] [--strict]
        [--members lines|tubes] [--meshopt]
                  the whole pipeline (steps 1-10) on the scenario (default: the airport);
                  prints counts and times; the GLB has line bars or instanced tubes
                  (EXT_mesh_gpu_instancing), meshopt-compressed on request; warns of
                  unconverged form finding and violated clearances (--strict: exit 1 on any)
  compare-topology [SCENARIO.json] [--level review|full|preview:L|K] [--markdown]
                  the plan by PTQ against the Voronoi alternative at a matched node count
                  (JSON or a table)
  drain [SCENARIO.json] [--level review|full|preview:L|K] [--target DEG] [--rounds N]
        [--out OUT.json]
                  searches the funnels' drainage controls (foot offsets, foot hoops) until
                  after form finding the largest lean is at most DEG (default 1) and nothing
                  overhangs; prints each round as JSON, writes the best round's scenario
  schema scenario|network|result
                  JSON Schema of SCENARIO.json, NETWORK.json or RESULT.json
  bench topology|relax [LEVELS]|smooth
                  benchmark JSON (see scripts/bench.sh)
  frame MESH.obj [--depth D] [--depth-max M --span-ratio R --supports X,Y;X,Y...]
        [--color type|length|force] [--out FRAME.glb] [--csv PREFIX] [--tolerance M]
                  tetrahedral double layer under the mesh at least D deep (deeper with span);
                  prints frame metrics; writes GLB and PREFIXnodes.csv, PREFIXbars.csv
  demo [RINGS [RISE]] [--obj OUT.obj]
                  the studio's test surface (default 10 rings, 8 m): counts and checksum as JSON
  version         print the version";

/// `--level review|full|preview:L|K` (default review; [`crate::pipeline::Level`]'s grammar).
fn level_arg(a: &mut Args) -> Result<crate::pipeline::Level, CliError> {
    match a.value("--level")?.as_deref() {
        None => Ok(crate::pipeline::Level::Review),
        Some(k) => k.parse().map_err(|e| CliError::Usage(format!("--{e}"))),
    }
}

/// Runs one command line (without the program name), writing results to `out`.
pub fn run(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    match args.first().map(String::as_str) {
        Some("version") => writeln!(out, "spaceframe {}", env!("CARGO_PKG_VERSION"))?,
        Some("compare-topology") => cmd_compare_topology(args, out)?,
        Some("demo") => cmd_demo(args, out)?,
        Some("drain") => cmd_drain(args, out)?,
        Some("frame") => cmd_frame(args, out)?,
        Some("mesh-metrics") => cmd_mesh_metrics(args, out)?,
        Some("topology") => cmd_topology(args, out)?,
        Some("relax") => cmd_relax(args, out)?,
        Some("smooth") => cmd_smooth(args, out)?,
        Some("init") => cmd_init(args, out)?,
        Some("run") => cmd_run(args, out)?,
        Some("schema") => cmd_schema(args, out)?,
        Some("bench") => cmd_bench(args, out)?,
        Some("help") | Some("--help") | Some("-h") => writeln!(out, "{USAGE}")?,
        Some(other) => return Err(CliError::Usage(format!("unknown command {other:?}"))),
        None => return Err(CliError::Usage("no command given".into())),
    }
    Ok(())
}

/// `spaceframe compare-topology`.
fn cmd_compare_topology(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let level = level_arg(&mut a)?;
    let markdown = a.flag("--markdown");
    let file = a.optional_positional();
    a.finish()?;
    let sc = match &file {
        Some(f) => crate::scenario::Scenario::parse(&read(f)?).map_err(|e| input(f, e))?,
        None => crate::scenario::airport(),
    };
    let c = crate::compare::ptq_vs_voronoi(&sc, level.resolution(&sc)).map_err(|e| {
        CliError::Input { path: file.clone().unwrap_or("(default scenario)".into()), message: e }
    })?;
    if markdown {
        write!(out, "{}", c.table())?;
    } else {
        writeln!(out, "{}", serde_json::to_string_pretty(&c).expect("figures serialise"))?;
    }
    Ok(())
}

/// `spaceframe drain`: the foot-offset search ([`crate::pipeline::drainage`]).
fn cmd_drain(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let level = level_arg(&mut a)?;
    let target = a.number("--target")?.unwrap_or(1.0);
    let rounds = a.number("--rounds")?.unwrap_or(12.0);
    let file_out = a.value("--out")?;
    let file = a.optional_positional();
    a.finish()?;
    if !((1.0..=100.0).contains(&rounds) && rounds.fract() == 0.0) {
        return Err(CliError::Usage(format!("--rounds {rounds}: a whole number 1 to 100")));
    }
    let sc = match &file {
        Some(f) => crate::scenario::Scenario::parse(&read(f)?).map_err(|e| input(f, e))?,
        None => crate::scenario::airport(),
    };
    let res = level.resolution(&sc);
    let s = crate::pipeline::drainage::search(&sc, res, target, rounds as usize).map_err(|e| {
        CliError::Input {
            path: file.clone().unwrap_or("(default scenario)".into()),
            message: e.to_string(),
        }
    })?;
    for (i, r) in s.rounds.iter().enumerate() {
        let mut line = serde_json::to_value(r).expect("a round serialises");
        line["round"] = i.into();
        writeln!(out, "{line}")?;
    }
    let verdict = if s.reached { "reached" } else { "NOT reached; kept the best round" };
    let best = &s.rounds[s.best];
    writeln!(
        out,
        "target {target} deg {verdict}: round {}, largest lean {:.2} deg",
        s.best, best.max_lean_deg
    )?;
    if let Some(f) = file_out {
        let json = serde_json::to_string_pretty(&s.scenario).expect("scenarios serialise");
        std::fs::write(&f, json + "\n")
            .map_err(|source| CliError::File { path: f.clone(), source })?;
    }
    Ok(())
}

/// `spaceframe demo`.
fn cmd_demo(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let obj = a.value("--obj")?;
    let rings = match a.optional_positional() {
        None => 10,
        Some(s) => s
            .parse()
            .map_err(|_| CliError::Usage(format!("RINGS must be a whole number, not {s:?}")))?,
    };
    let rise = match a.optional_positional() {
        None => 8.0,
        Some(s) => s
            .parse()
            .map_err(|_| CliError::Usage(format!("RISE must be a number of metres, not {s:?}")))?,
    };
    a.finish()?;
    let s = crate::demo::test_surface(rings, rise).map_err(|e| CliError::Usage(e.to_string()))?;
    let flat = crate::buffers::FlatModel::from_surface(&s);
    if let Some(o) = obj {
        std::fs::write(&o, crate::obj::write_obj(&s))
            .map_err(|source| CliError::File { path: o.clone(), source })?;
    }
    let summary = serde_json::json!({
        "nodes": s.mesh.vertex_count(),
        "bars": s.mesh.edge_count(),
        "faces": s.mesh.face_count(),
        "checksum": format!("{:016x}", flat.checksum),
    });
    writeln!(out, "{summary:#}")?;
    Ok(())
}

/// `spaceframe frame`.
fn cmd_frame(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let depth = a.number("--depth")?.unwrap_or(crate::frame::DepthRule::default().min);
    let depth_max = a.number("--depth-max")?;
    let span_ratio = a.number("--span-ratio")?;
    let supports = a.value("--supports")?.map(|s| parse_points(&s)).transpose()?;
    let tol = a.number("--tolerance")?.unwrap_or(crate::metrics::DEFAULT_BIN_TOLERANCE);
    let color_by = match a.value("--color")?.as_deref() {
        None | Some("type") => crate::export::ColorBy::Type,
        Some("length") => crate::export::ColorBy::Length,
        Some("force") => crate::export::ColorBy::Force,
        Some(other) => {
            return Err(CliError::Usage(format!(
                "--color must be type, length or force, not {other:?}"
            )))
        }
    };
    let glb = a.value("--out")?;
    let csv = a.value("--csv")?;
    let path = a.positional("MESH.obj")?;
    a.finish()?;
    let s = crate::obj::read_obj(&read(&path)?).map_err(|e| input(&path, e))?;
    let mut rule = crate::frame::DepthRule::uniform(depth);
    if let Some(m) = depth_max {
        rule.max = m;
    }
    if let Some(r) = span_ratio {
        rule.span_ratio = r;
    }
    let depths = rule.depths(&s.positions, supports.as_deref().unwrap_or(&[]));
    let frame = crate::frame::double_layer(&s, &depths).map_err(|e| input(&path, e))?;
    let m = crate::frame::frame_metrics(&frame, &s, tol);
    if let Some(o) = &glb {
        let summary = serde_json::json!({ "source": path, "depth_rule": rule });
        let bytes =
            crate::export::frame_glb(&frame, &s, &m, color_by, summary).map_err(|e| input(o, e))?;
        std::fs::write(o, bytes).map_err(|source| CliError::File { path: o.clone(), source })?;
    }
    if let Some(prefix) = &csv {
        write_csv(&frame, None, prefix)?;
    }
    writeln!(out, "{}", serde_json::to_string_pretty(&m).expect("metrics serialise"))?;
    Ok(())
}

/// `spaceframe mesh-metrics`.
fn cmd_mesh_metrics(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let tol = a.number("--tolerance")?.unwrap_or(crate::metrics::DEFAULT_BIN_TOLERANCE);
    let weld = a.number("--weld")?;
    let path = a.positional("MESH.obj")?;
    a.finish()?;
    let text = read(&path)?;
    let mut s = crate::obj::read_obj(&text).map_err(|e| input(&path, e))?;
    if let Some(w) = weld {
        let tris = s.mesh.triangles();
        let welded = crate::mesh::weld::weld(&s.positions, &tris, w);
        s = crate::topology::Surface::new(welded.positions, &welded.triangles)
            .map_err(|e| input(&path, e))?;
    }
    let m = crate::metrics::metrics(&s.mesh, &s.positions, tol);
    writeln!(out, "{}", serde_json::to_string_pretty(&m).expect("metrics serialise"))?;
    Ok(())
}

/// `spaceframe topology`.
fn cmd_topology(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let outline_path = a
        .value("--outline")?
        .ok_or_else(|| CliError::Usage("--outline OUTLINE.json is required".into()))?;
    let out_path =
        a.value("--out")?.ok_or_else(|| CliError::Usage("--out PLAN.obj is required".into()))?;
    let mut settings = crate::topology::ptq::PlanSettings::default();
    if let Some(k) = a.whole("--levels")? {
        settings.levels = k.min(u32::MAX as usize) as u32;
    }
    if let Some(h) = a.number("--coarse-edge")? {
        settings.coarse_edge = h;
    }
    let voronoi = a.flag("--voronoi");
    a.finish()?;
    let text = read(&outline_path)?;
    let outline: crate::topology::outline::Outline =
        serde_json::from_str(&text).map_err(|e| input(&outline_path, e))?;
    let plan = if voronoi {
        crate::topology::voronoi::voronoi(&outline, &outline.columns, &settings)
    } else {
        crate::topology::ptq::ptq(&outline, &settings)
    }
    .map_err(|e| input(&outline_path, e))?;
    let s = plan.surface();
    std::fs::write(&out_path, crate::obj::write_obj(s))
        .map_err(|source| CliError::File { path: out_path.clone(), source })?;
    let m = crate::metrics::metrics(&s.mesh, &s.positions, crate::metrics::DEFAULT_BIN_TOLERANCE);
    writeln!(out, "{}", serde_json::to_string_pretty(&m).expect("metrics serialise"))?;
    Ok(())
}

/// `spaceframe relax`.
fn cmd_relax(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let out_path = a.value("--out")?;
    let mut settings = crate::relax::Settings::default();
    if let Some(t) = a.number("--tolerance")? {
        settings.tolerance = t;
    }
    if let Some(n) = a.whole("--max-iterations")? {
        settings.max_iterations = n;
    }
    let path = a.positional("NETWORK.json")?;
    a.finish()?;
    let text = read(&path)?;
    let file = crate::relax::NetworkFile::parse(&text).map_err(|e| input(&path, e))?;
    let net = file.to_network().map_err(|e| input(&path, e))?;
    let (r, p) = crate::relax::relax(&net, &settings).map_err(|e| input(&path, e))?;
    let result = crate::relax::NetworkResult {
        nodes: r.positions().iter().map(|p| p.to_array()).collect(),
        bar_forces: r.bar_forces().to_vec(),
        iterations: p.iteration,
        residual: p.residual,
        converged: r.is_converged(),
    };
    let json = serde_json::to_string_pretty(&result).expect("results serialise");
    match out_path {
        Some(o) => {
            std::fs::write(&o, json)
                .map_err(|source| CliError::File { path: o.clone(), source })?;
            writeln!(
                out,
                "{}",
                serde_json::json!({"iterations": p.iteration, "residual": p.residual,
                        "converged": r.is_converged(), "out": o})
            )?;
        }
        None => writeln!(out, "{json}")?,
    }
    Ok(())
}

/// `spaceframe smooth`.
fn cmd_smooth(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let out_path =
        a.value("--out")?.ok_or_else(|| CliError::Usage("--out OUT.obj is required".into()))?;
    let mut settings = crate::smooth::SmoothSettings { tolerance: 0.0, ..Default::default() };
    settings.method = match a.value("--method")?.as_deref() {
        None | Some("odt") => crate::smooth::Method::Odt,
        Some("laplacian") => crate::smooth::Method::Laplacian,
        Some(other) => {
            return Err(CliError::Usage(format!(
                "--method must be odt or laplacian, not {other:?}"
            )))
        }
    };
    if let Some(n) = a.whole("--iterations")? {
        settings.max_iterations = n;
    }
    if let Some(g) = a.number("--gamma")? {
        settings.gamma = g;
    }
    if let Some(t) = a.number("--tolerance")? {
        settings.tolerance = t;
    }
    let fix_boundary = a.flag("--fix-boundary");
    let path = a.positional("MESH.obj")?;
    a.finish()?;
    let s = crate::obj::read_obj(&read(&path)?).map_err(|e| input(&path, e))?;
    let before =
        crate::metrics::metrics(&s.mesh, &s.positions, crate::metrics::DEFAULT_BIN_TOLERANCE);
    let constraints =
        crate::smooth::Constraints::boundary(&s.mesh, &s.positions, fix_boundary, 30.0);
    let (x, progress) = crate::smooth::smooth(&s.mesh, &s.positions, constraints, &settings)
        .map_err(|e| input(&path, e))?;
    let after = crate::metrics::metrics(&s.mesh, &x, crate::metrics::DEFAULT_BIN_TOLERANCE);
    let smoothed = crate::topology::Surface { mesh: s.mesh, positions: x };
    std::fs::write(&out_path, crate::obj::write_obj(&smoothed))
        .map_err(|source| CliError::File { path: out_path.clone(), source })?;
    let report = serde_json::json!({"before": before, "after": after,
            "progress": progress, "settings": settings});
    writeln!(out, "{}", serde_json::to_string_pretty(&report).expect("reports serialise"))?;
    Ok(())
}

/// `spaceframe init`.
fn cmd_init(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let which = if a.flag("--small") {
        "small"
    } else if a.flag("--paper") {
        "paper"
    } else {
        "airport"
    };
    let file = a.optional_positional();
    a.finish()?;
    let sc = crate::scenario::named(which).expect("the names are the presets'");
    let json = serde_json::to_string_pretty(&sc).expect("scenarios serialise");
    match file {
        Some(f) => std::fs::write(&f, json + "\n")
            .map_err(|source| CliError::File { path: f.clone(), source })?,
        None => writeln!(out, "{json}")?,
    }
    Ok(())
}

/// `spaceframe run`.
fn cmd_run(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let mut a = Args::new(&args[1..]);
    let level = level_arg(&mut a)?;
    let glb = a.value("--out")?;
    let members = match a.value("--members")?.as_deref() {
        None => crate::export::Members::Lines,
        Some(m) => crate::export::Members::parse(m).ok_or_else(|| {
            CliError::Usage(format!("--members must be lines or tubes, not {m:?}"))
        })?,
    };
    let meshopt = a.flag("--meshopt");
    let report_path = a.value("--report")?;
    let stages = a.value("--stages")?;
    let csv = a.value("--csv")?;
    let quiet = a.flag("--quiet");
    let strict = a.flag("--strict");
    let file = a.optional_positional();
    a.finish()?;
    let sc = match &file {
        Some(f) => crate::scenario::Scenario::parse(&read(f)?).map_err(|e| input(f, e))?,
        None => crate::scenario::airport(),
    };
    let mut log = |e: crate::pipeline::Event| {
        if let (false, crate::pipeline::Event::Step(step)) = (quiet, e) {
            eprintln!("spaceframe run: {step}");
        }
    };
    let model = crate::pipeline::run(&sc, level, &mut log)
        .map_err(|e| input(file.as_deref().unwrap_or("(default scenario)"), e))?;
    if let Some(dir) = &stages {
        write_stages(&model, dir)?;
    }
    let mut summary = run_summary(&sc.name, &model);
    if let Some(o) = &glb {
        let options = crate::export::GlbOptions { members, meshopt, ..Default::default() };
        let bytes = crate::export::model_glb(&model, options).map_err(|e| input(o, e))?;
        summary["glb_bytes"] = bytes.len().into();
        std::fs::write(o, bytes).map_err(|source| CliError::File { path: o.clone(), source })?;
    }
    if let Some(prefix) = &csv {
        let parts = crate::export::model_parts(&model);
        write_csv(&model.frame, Some((&parts.0, &parts.1)), prefix)?;
    }
    if let Some(r) = &report_path {
        std::fs::write(r, serde_json::to_string_pretty(&model.report).expect("reports serialise"))
            .map_err(|source| CliError::File { path: r.clone(), source })?;
    }
    writeln!(out, "{summary:#}")?;
    for w in &model.report.warnings {
        eprintln!("spaceframe run: warning: {w}");
    }
    if strict && !model.report.warnings.is_empty() {
        return Err(CliError::Strict(model.report.warnings.len()));
    }
    Ok(())
}

/// The stages of a run as OBJ files in `dir` (`--stages`).
fn write_stages(model: &crate::pipeline::Model, dir: &str) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|source| CliError::File { path: dir.to_string(), source })?;
    for (name, s) in [
        ("1-plan", model.plan.surface()),
        ("2-sides", &model.sides.surface),
        ("45-torso", &model.torso.surface),
        ("6-relaxed", &model.relaxed),
        ("7-stitched", &model.stitched),
        ("8-smoothed", &model.smoothed),
        ("9-cladding", model.cladding()),
    ] {
        let path = format!("{dir}/{name}.obj");
        std::fs::write(&path, crate::obj::write_obj(s))
            .map_err(|source| CliError::File { path, source })?;
    }
    let mut bridges = String::new();
    let mut offset = 0;
    for b in &model.bridges {
        for p in &b.surface.positions {
            bridges.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
        for t in b.surface.mesh.triangles() {
            bridges.push_str(&format!(
                "f {} {} {}\n",
                t[0] as usize + offset + 1,
                t[1] as usize + offset + 1,
                t[2] as usize + offset + 1
            ));
        }
        offset += b.surface.positions.len();
    }
    let path = format!("{dir}/3-bridges.obj");
    std::fs::write(&path, bridges).map_err(|source| CliError::File { path, source })?;
    Ok(())
}

/// The figures `spaceframe run` prints.
fn run_summary(name: &str, model: &crate::pipeline::Model) -> serde_json::Value {
    let checksum = crate::buffers::frame_checksum(&model.frame, model.cladding());
    let mut summary = serde_json::json!({ "scenario": name,
            "checksum": format!("{checksum:016x}"), "levels": model.report.levels,
            "funnels": model.report.funnels, "bridges": model.report.bridges,
            "nodes": model.report.nodes, "bars": model.report.bars });
    summary["max_clear_span_m"] = model.report.max_clear_span_m.into();
    summary["max_clear_span_at"] = model.report.max_clear_span_at.to_vec().into();
    summary["max_roof_height_m"] = model.report.max_roof_height_m.into();
    summary["ponding_points"] = model.report.ponding.minima.into();
    summary["odd_valence"] = serde_json::json!({
        "odd": model.report.odd_valence.odd,
        "interior": model.report.odd_valence.interior,
        "by_cause": model.report.odd_valence.by_cause,
        "away_from_funnels_fraction": model.report.odd_valence.away_from_funnels_fraction,
    });
    summary["clearance_violations"] = model
        .report
        .clearances
        .iter()
        .map(|c| (c.name.clone(), serde_json::Value::from(c.violations)))
        .collect::<serde_json::Map<_, _>>()
        .into();
    summary["envelope"] = envelope_summary(&model.report.envelope);
    summary["total_ms"] = model.report.total_ms.into();
    summary["steps_ms"] = model
        .report
        .steps
        .iter()
        .map(|s| (s.step.clone(), serde_json::Value::from(s.time_ms)))
        .collect::<serde_json::Map<_, _>>()
        .into();
    summary
}

/// `spaceframe schema`.
fn cmd_schema(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    let schema = match args.get(1).map(String::as_str) {
        Some("network") => schemars::schema_for!(crate::relax::NetworkFile),
        Some("result") => schemars::schema_for!(crate::relax::NetworkResult),
        Some("scenario") => schemars::schema_for!(crate::scenario::Scenario),
        other => {
            return Err(CliError::Usage(format!(
                "schema needs scenario, network or result, not {other:?}"
            )))
        }
    };
    writeln!(out, "{}", serde_json::to_string_pretty(&schema).expect("schemas serialise"))?;
    Ok(())
}

/// `spaceframe bench`.
fn cmd_bench(args: &[String], out: &mut dyn Write) -> Result<(), CliError> {
    match args.get(1).map(String::as_str) {
        Some("topology") => writeln!(out, "{}", crate::bench::topology(5))?,
        Some("smooth") => writeln!(out, "{}", crate::bench::smooth(5))?,
        Some("relax") => {
            let levels =
                match args.get(2) {
                    Some(c) => c.parse().ok().filter(|&l: &u32| l <= 8).ok_or_else(|| {
                        CliError::Usage(format!("LEVELS must be 0 to 8, not {c:?}"))
                    })?,
                    None => 5,
                };
            writeln!(out, "{}", crate::bench::relax(9, levels, 1000, 20_000))?
        }
        other => {
            return Err(CliError::Usage(format!(
                "bench needs a workload (topology, relax, smooth), not {other:?}"
            )))
        }
    }
    Ok(())
}

/// Writes PREFIXnodes.csv and PREFIXbars.csv (with the parts of nodes and bars, if known).
type Parts<'a> = Option<(&'a [crate::envelope::Part], &'a [crate::envelope::Part])>;
fn write_csv(frame: &crate::frame::Frame, parts: Parts<'_>, prefix: &str) -> Result<(), CliError> {
    for (suffix, nodes) in [("nodes", true), ("bars", false)] {
        let name = format!("{prefix}{suffix}.csv");
        let file = std::fs::File::create(&name)
            .map_err(|source| CliError::File { path: name.clone(), source })?;
        let w = std::io::BufWriter::new(file);
        if nodes {
            crate::export::write_nodes_csv(frame, parts.map(|p| p.0), w)
        } else {
            crate::export::write_bars_csv(frame, parts.map(|p| p.1), w)
        }
        .map_err(|e| input(&name, e))?;
    }
    Ok(())
}

/// Parses "x,y;x,y;..." into plan points (z = 0).
fn parse_points(s: &str) -> Result<Vec<glam::DVec3>, CliError> {
    s.split(';')
        .filter(|p| !p.trim().is_empty())
        .map(|p| {
            let c: Vec<f64> = p
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| CliError::Usage(format!("--supports: {p:?} is not x,y")))?;
            match c.as_slice() {
                [x, y] => Ok(glam::DVec3::new(*x, *y, 0.0)),
                _ => Err(CliError::Usage(format!("--supports: {p:?} is not x,y"))),
            }
        })
        .collect()
}

fn read(path: &str) -> Result<String, CliError> {
    std::fs::read_to_string(path)
        .map_err(|source| CliError::File { path: path.to_string(), source })
}

fn input(path: &str, e: impl std::fmt::Display) -> CliError {
    CliError::Input { path: path.to_string(), message: e.to_string() }
}

/// A tiny argument scanner: options anywhere, one positional, unknown options refused.
struct Args<'a> {
    rest: Vec<&'a str>,
}

impl<'a> Args<'a> {
    fn new(args: &'a [String]) -> Self {
        Self { rest: args.iter().map(String::as_str).collect() }
    }
    fn flag(&mut self, name: &str) -> bool {
        let before = self.rest.len();
        self.rest.retain(|a| *a != name);
        self.rest.len() != before
    }
    fn value(&mut self, name: &str) -> Result<Option<String>, CliError> {
        match self.rest.iter().position(|a| *a == name) {
            None => Ok(None),
            Some(i) if i + 1 < self.rest.len() => {
                let v = self.rest.remove(i + 1).to_string();
                self.rest.remove(i);
                Ok(Some(v))
            }
            Some(_) => Err(CliError::Usage(format!("{name} needs a value"))),
        }
    }
    fn number(&mut self, name: &str) -> Result<Option<f64>, CliError> {
        self.value(name)?
            .map(|v| {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| CliError::Usage(format!("{name} must be a number, not {v:?}")))
            })
            .transpose()
    }
    fn whole(&mut self, name: &str) -> Result<Option<usize>, CliError> {
        self.value(name)?
            .map(|v| {
                v.parse::<usize>().map_err(|_| {
                    CliError::Usage(format!("{name} must be a whole number, not {v:?}"))
                })
            })
            .transpose()
    }
    fn positional(&mut self, what: &str) -> Result<String, CliError> {
        match self.rest.iter().position(|a| !a.starts_with("--")) {
            Some(i) => Ok(self.rest.remove(i).to_string()),
            None => Err(CliError::Usage(format!("{what} is required"))),
        }
    }
    fn optional_positional(&mut self) -> Option<String> {
        let i = self.rest.iter().position(|a| !a.starts_with("--"))?;
        Some(self.rest.remove(i).to_string())
    }
    fn finish(self) -> Result<(), CliError> {
        match self.rest.first() {
            None => Ok(()),
            Some(a) => Err(CliError::Usage(format!("unexpected argument {a:?}"))),
        }
    }
}

/// The envelope's smoothness in a few lines: dihedral over the cladding, per part and per
/// seam (largest, 99th percentile, mean; kink excess), degrees.
fn envelope_summary(e: &crate::envelope::EnvelopeReport) -> serde_json::Value {
    let r = |x: f64| (x * 100.0).round() / 100.0;
    let d = |s: &crate::envelope::DihedralStats| {
        format!("max {} p99 {} mean {}", r(s.max_deg), r(s.p99_deg), r(s.mean_deg))
    };
    let mut v = serde_json::json!({ "components": e.components, "dihedral_deg": d(&e.dihedral) });
    for p in &e.parts {
        v[format!("part {}", p.name)] = d(&p.dihedral).into();
    }
    for s in &e.seams {
        v[format!("seam {}", s.name)] = format!(
            "{}; rows {}; excess mean {} max {}",
            d(&s.seam),
            d(&s.rows),
            r(s.excess_mean_deg),
            r(s.excess_max_deg)
        )
        .into();
    }
    v
}
