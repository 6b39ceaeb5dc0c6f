//! API Boundary: the JavaScript-facing layer (browser only). Thin by design: it converts
//! between typed arrays and the library's types and turns every error into a `JsError`;
//! it holds no geometry logic. Nothing here may panic: inputs are checked by the library
//! functions it calls, and a panic hook reports any bug as readable text.

use wasm_bindgen::prelude::*;

use crate::buffers::FlatModel;
use crate::render::gpu::{BackendChoice, Renderer};

/// Installs the panic hook so that a bug shows as a message, not a bare `unreachable`.
#[wasm_bindgen(start)]
pub fn start() {
    console_error_panic_hook::set_once();
}

/// Fault injection for the studio's fault tests (`tests/e2e/faults.test.mjs`): "panic"
/// panics, "oom" allocates until the linear memory cannot grow (an abort); anything else is
/// an error. No other code calls it.
#[wasm_bindgen]
pub fn fault(kind: &str) -> Result<(), JsError> {
    match kind {
        "panic" => panic!("fault injected: panic"),
        "oom" => {
            let mut hog: Vec<Vec<u8>> = Vec::new();
            loop {
                hog.push(vec![0u8; 256 << 20]);
            }
        }
        other => Err(JsError::new(&format!("no fault {other:?} (panic or oom)"))),
    }
}

/// The pipeline's step labels in the order they run (`pipeline::Step::ALL`): the page's
/// progress list.
#[wasm_bindgen]
pub fn step_labels() -> Vec<String> {
    crate::pipeline::Step::ALL.iter().map(|s| s.label().to_string()).collect()
}

/// The crate version, to tell the page which solver it talks to.
#[wasm_bindgen]
pub fn version() -> String {
    env!("CARGO_PKG_VERSION").to_string()
}

/// A model's flat buffers. Each `take_*` moves its array out once (into a fresh JS typed
/// array, which the worker then transfers to the page without a copy).
#[wasm_bindgen]
pub struct ModelBuffers(FlatModel, crate::buffers::BarProps);

#[wasm_bindgen]
impl ModelBuffers {
    /// Node positions, 3 floats per node.
    pub fn take_positions(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.0.positions)
    }
    /// Bars as node index pairs.
    pub fn take_bars(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.0.bars)
    }
    /// Cladding triangles as node index triples.
    pub fn take_triangles(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.0.triangles)
    }
    /// Bar lengths (m).
    pub fn take_bar_lengths(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.0.bar_lengths)
    }
    /// The geometry checksum as 16 hex digits.
    pub fn checksum(&self) -> String {
        format!("{:016x}", self.0.checksum)
    }
    /// An opened file's per-bar properties (`BarProps::COLUMNS` floats per bar, NaN where
    /// unknown; empty when the file has no bar table).
    pub fn take_bar_props(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.1.values)
    }
    /// The property columns and enum names of `take_bar_props`, as JSON.
    pub fn bar_props_json(&self) -> String {
        self.1.legend_json()
    }
}

/// Builds the vertical slice's test surface (a dome of `rings` rings of triangles).
#[wasm_bindgen]
pub fn build_test_surface(rings: u32, rise: f64) -> Result<ModelBuffers, JsError> {
    let surface =
        crate::demo::test_surface(rings, rise).map_err(|e| JsError::new(&e.to_string()))?;
    Ok(ModelBuffers(FlatModel::from_surface(&surface), Default::default()))
}

/// Builds a plan mesh from an outline (JSON, as for `spaceframe topology`) by PTQ with
/// `levels` levels at coarse edge `coarse_edge` (m), or by Voronoi seeds around the
/// outline's columns when `voronoi` is true.
#[wasm_bindgen]
pub fn build_plan(
    outline_json: &str,
    levels: u32,
    coarse_edge: f64,
    voronoi: bool,
) -> Result<ModelBuffers, JsError> {
    let surface = crate::topology::plan_from_json(outline_json, levels, coarse_edge, voronoi)
        .map_err(|e| JsError::new(&e))?;
    Ok(ModelBuffers(FlatModel::from_surface(&surface), Default::default()))
}

/// Benchmark: builds a PTQ plan and computes its metrics; returns
/// `[build ms, metrics ms, bars, vertices]` (Date.now resolution, so use large plans).
#[wasm_bindgen]
pub fn bench_plan(outline_json: &str, levels: u32, coarse_edge: f64) -> Result<Vec<f64>, JsError> {
    let now = || js_sys::Date::now();
    let t0 = now();
    let surface = crate::topology::plan_from_json(outline_json, levels, coarse_edge, false)
        .map_err(|e| JsError::new(&e))?;
    let t1 = now();
    let m = crate::metrics::metrics(
        &surface.mesh,
        &surface.positions,
        crate::metrics::DEFAULT_BIN_TOLERANCE,
    );
    let t2 = now();
    Ok(vec![t1 - t0, t2 - t1, m.bars as f64, m.vertices as f64])
}

/// Runs a native benchmark workload inside wasm (`bench::smooth` for "smooth"): the same
/// code and clock (`web_time`) as `spaceframe bench`, so the two are comparable.
#[wasm_bindgen]
pub fn run_bench(name: &str) -> Result<String, JsError> {
    match name {
        "smooth" => Ok(crate::bench::smooth(5).to_string()),
        "topology" => Ok(crate::bench::topology(5).to_string()),
        other => Err(JsError::new(&format!("unknown benchmark {other:?}"))),
    }
}

/// A relaxation the worker steps between messages: build it from NETWORK.json text (and
/// optional settings JSON), call `step(n)` until `is_converged()`, read `positions()`.
#[wasm_bindgen]
pub struct Relaxer(crate::relax::Relaxation);

#[wasm_bindgen]
impl Relaxer {
    /// Parses and validates the network; errors name the field and element.
    #[wasm_bindgen(constructor)]
    pub fn new(network_json: &str, settings_json: Option<String>) -> Result<Relaxer, JsError> {
        let file: crate::relax::NetworkFile = serde_json::from_str(network_json)
            .map_err(|e| JsError::new(&format!("network: {e}")))?;
        let net = file.to_network().map_err(|e| JsError::new(&format!("network: {e}")))?;
        let settings: crate::relax::Settings = match settings_json {
            Some(s) => {
                serde_json::from_str(&s).map_err(|e| JsError::new(&format!("settings: {e}")))?
            }
            None => Default::default(),
        };
        crate::relax::Relaxation::new(&net, &settings)
            .map(Relaxer)
            .map_err(|e| JsError::new(&e.to_string()))
    }
    /// Runs up to `n` iterations; returns the progress record (iteration, residual,
    /// relative_residual, kinetic_energy, resets, elapsed_ms, status).
    pub fn step(&mut self, n: u32) -> Result<JsValue, JsError> {
        let p = self.0.step(n as usize).map_err(|e| JsError::new(&e.to_string()))?;
        serde_wasm_bindgen::to_value(&p).map_err(|e| JsError::new(&e.to_string()))
    }
    /// Positions as x, y, z per node (f64).
    pub fn positions(&self) -> Vec<f64> {
        self.0.positions().iter().flat_map(|p| p.to_array()).collect()
    }
    /// Bar forces (N).
    pub fn bar_forces(&self) -> Vec<f64> {
        self.0.bar_forces().to_vec()
    }
    /// Whether the tolerance was met.
    pub fn is_converged(&self) -> bool {
        self.0.is_converged()
    }
}

/// Benchmark handle for the relaxation benchmark's nets (see `bench::square_levels`),
/// stepped from JavaScript so the clock is the engine's own `performance.now()`.
#[wasm_bindgen]
pub struct BenchRelax {
    nets: Vec<crate::relax::Network>,
    records: Vec<crate::topology::ptq::LevelRecord>,
    reference: Vec<glam::DVec3>,
    single: crate::relax::Relaxation,
    multigrid: Option<crate::relax::Multigrid>,
}

fn unbounded() -> crate::relax::Settings {
    crate::relax::Settings {
        max_iterations: usize::MAX,
        tolerance: 0.0,
        relative_tolerance: 0.0,
        ..Default::default()
    }
}

#[wasm_bindgen]
impl BenchRelax {
    /// Builds the nets: 9 coarse cells and `levels` PTQ levels (5 gives 289 x 289).
    #[wasm_bindgen(constructor)]
    pub fn new(levels: u32) -> Result<BenchRelax, JsError> {
        let (nets, records) = crate::bench::square_levels(9, levels.min(7));
        let fine = nets.last().ok_or_else(|| JsError::new("no levels"))?;
        let reference = crate::bench::force_density_solution(fine);
        let single = crate::relax::Relaxation::new(fine, &unbounded())
            .map_err(|e| JsError::new(&e.to_string()))?;
        Ok(BenchRelax { nets, records, reference, single, multigrid: None })
    }
    /// Number of bars of the finest net.
    pub fn bars(&self) -> u32 {
        self.nets.last().map_or(0, |n| n.bars.len()) as u32
    }
    /// The span (m).
    pub fn span(&self) -> f64 {
        self.nets.last().map_or(0.0, |n| n.nodes.iter().map(|p| p.x).fold(0.0, f64::max))
    }
    /// Restarts the single-level solver.
    pub fn single_reset(&mut self) -> Result<(), JsError> {
        let fine = self.nets.last().ok_or_else(|| JsError::new("no levels"))?;
        self.single = crate::relax::Relaxation::new(fine, &unbounded())
            .map_err(|e| JsError::new(&e.to_string()))?;
        Ok(())
    }
    /// Runs `n` single-level iterations.
    pub fn single_step(&mut self, n: u32) -> Result<(), JsError> {
        self.single.step(n as usize).map(|_| ()).map_err(|e| JsError::new(&e.to_string()))
    }
    /// Single-level iterations so far.
    pub fn single_iterations(&self) -> u32 {
        self.single.iterations() as u32
    }
    /// Single-level deviation from the force-density solution (m).
    pub fn single_deviation(&self) -> f64 {
        crate::bench::max_deviation(self.single.positions(), &self.reference)
    }
    /// Starts multigrid (runs nested iteration).
    pub fn multigrid_start(&mut self) -> Result<(), JsError> {
        let mg = crate::relax::Multigrid::new(
            &self.nets,
            &self.records,
            &crate::bench::coarse_settings(),
            &unbounded(),
            &Default::default(),
        )
        .map_err(|e| JsError::new(&e.to_string()))?;
        self.multigrid = Some(mg);
        Ok(())
    }
    /// One V-cycle.
    pub fn multigrid_cycle(&mut self) -> Result<(), JsError> {
        let mg =
            self.multigrid.as_mut().ok_or_else(|| JsError::new("call multigrid_start first"))?;
        mg.cycle().map(|_| ()).map_err(|e| JsError::new(&e.to_string()))
    }
    /// Multigrid deviation from the force-density solution (m), infinite before the start.
    pub fn multigrid_deviation(&self) -> f64 {
        self.multigrid.as_ref().map_or(f64::INFINITY, |mg| {
            crate::bench::max_deviation(mg.finest().positions(), &self.reference)
        })
    }
    /// [cycles, fine iterations] of multigrid.
    pub fn multigrid_counts(&self) -> Vec<u32> {
        self.multigrid
            .as_ref()
            .map_or(vec![0, 0], |mg| vec![mg.cycles() as u32, mg.finest().iterations() as u32])
    }
}

/// A named scenario (`scenario::NAMED`: the default airport, the airport at the paper's
/// bar count, the small test one) as JSON text.
#[wasm_bindgen]
pub fn default_scenario(which: &str) -> Result<String, JsError> {
    let names = crate::scenario::NAMED.join(", ");
    let sc = crate::scenario::named(which)
        .ok_or_else(|| JsError::new(&format!("no scenario called {which:?} ({names})")))?;
    serde_json::to_string_pretty(&sc).map_err(|e| JsError::new(&e.to_string()))
}

/// The scenario (JSON text) with funnel `k` moved by (dx, dy) m, its mirror partner too
/// when the scenario declares a mirror axis (see `Scenario::move_funnel`).
#[wasm_bindgen]
pub fn move_funnel(scenario: &str, k: usize, dx: f64, dy: f64) -> Result<String, JsError> {
    let mut sc: crate::scenario::Scenario =
        serde_json::from_str(scenario).map_err(|e| JsError::new(&e.to_string()))?;
    sc.move_funnel(k, glam::DVec2::new(dx, dy));
    serde_json::to_string_pretty(&sc).map_err(|e| JsError::new(&e.to_string()))
}

/// A finished pipeline run, kept in the worker for exports.
#[wasm_bindgen]
pub struct ScenarioRun {
    model: crate::pipeline::Model,
    flat: crate::buffers::FlatFrame,
}

/// Runs the whole pipeline on scenario JSON at `level` ("review", "full" or a number of
/// PTQ levels), calling `progress(step)` as each step starts. Errors name the field or step.
#[wasm_bindgen]
pub fn run_scenario(
    scenario_json: &str,
    level: &str,
    progress: &js_sys::Function,
) -> Result<ScenarioRun, JsError> {
    run_scenario_from(scenario_json, level, progress, None)
}

fn run_scenario_from(
    scenario_json: &str,
    level: &str,
    progress: &js_sys::Function,
    prev: Option<crate::pipeline::Previous<'_>>,
) -> Result<ScenarioRun, JsError> {
    let sc = crate::scenario::Scenario::parse(scenario_json)
        .map_err(|e| JsError::new(&format!("scenario: {e}")))?;
    let level: crate::pipeline::Level = level.parse().map_err(|e: String| JsError::new(&e))?;
    // progress(step) as a step starts; progress(iteration, residual, relative) while relaxing.
    let mut report = |e: crate::pipeline::Event| {
        let _ = match e {
            crate::pipeline::Event::Step(step) => {
                progress.call1(&JsValue::NULL, &JsValue::from_str(step.label()))
            }
            crate::pipeline::Event::Relax { iteration, residual, relative } => progress.call3(
                &JsValue::NULL,
                &JsValue::from_f64(iteration as f64),
                &JsValue::from_f64(residual),
                &JsValue::from_f64(relative),
            ),
        };
    };
    let model = crate::pipeline::run_from(&sc, level, prev, &mut report)
        .map_err(|e| JsError::new(&e.to_string()))?;
    let flat = crate::buffers::FlatFrame::new(&model.frame, model.cladding());
    Ok(ScenarioRun { model, flat })
}

#[wasm_bindgen]
impl ScenarioRun {
    /// Runs an edited scenario on this run: the steps whose inputs are unchanged are
    /// taken from it, and with `warm` form finding starts from its form when the plan
    /// allows it (see `pipeline::run_from`).
    pub fn rerun(
        &self,
        scenario_json: &str,
        level: &str,
        warm: bool,
        progress: &js_sys::Function,
    ) -> Result<ScenarioRun, JsError> {
        let prev = crate::pipeline::Previous { model: &self.model, warm_start: warm };
        run_scenario_from(scenario_json, level, progress, Some(prev))
    }
    /// The labels of the steps that ran (the others were taken from the previous run).
    pub fn steps_ran(&self) -> Vec<String> {
        self.model.report.steps.iter().filter(|s| s.ran).map(|s| s.step.clone()).collect()
    }
    /// One stage of the run as drawable buffers: "plan" (M_2D), "torso" (M_3D + M_F),
    /// "relaxed" (M_DR), "sides" (M_s), "stitched" (M), "smoothed" or "bridges" (M_FLB).
    pub fn stage(&self, name: &str) -> Result<ModelBuffers, JsError> {
        let m = &self.model;
        let s = match name {
            "plan" => m.plan.surface().clone(),
            "torso" => m.torso.surface.clone(),
            "relaxed" => m.relaxed.clone(),
            "sides" => m.sides.surface.clone(),
            "stitched" => m.stitched.clone(),
            "smoothed" => m.smoothed.clone(),
            "bridges" => {
                crate::shape::bridge::union(&m.bridges).map_err(|e| JsError::new(&e.to_string()))?
            }
            other => return Err(JsError::new(&format!("no stage called {other:?}"))),
        };
        Ok(ModelBuffers(FlatModel::from_surface(&s), Default::default()))
    }
    /// Whether this run's form finding was warm-started.
    pub fn warm_started(&self) -> bool {
        self.model.details.relax.warm_start
    }
    /// Whether this run's form finding converged.
    pub fn relax_converged(&self) -> bool {
        self.model.details.relax.converged
    }
    /// Relaxation iterations this run took.
    pub fn relax_iterations(&self) -> u32 {
        self.model.details.relax.iterations as u32
    }
    /// Node positions of both layers, 3 floats per node.
    pub fn take_positions(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.model.positions)
    }
    /// Bars as node index pairs.
    pub fn take_bars(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.flat.model.bars)
    }
    /// Cladding triangles (indices of top nodes).
    pub fn take_triangles(&mut self) -> Vec<u32> {
        std::mem::take(&mut self.flat.model.triangles)
    }
    /// Bar lengths (m).
    pub fn take_lengths(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.model.bar_lengths)
    }
    /// Bar kinds (0 top chord, 1 diagonal, 2 bottom chord).
    pub fn take_kinds(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.flat.kinds)
    }
    /// Relaxed forces (N), NaN where unknown.
    pub fn take_forces(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.forces)
    }
    /// Node uids.
    pub fn take_node_uids(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.flat.node_uids)
    }
    /// Per bar: deviation from 60 degrees of the cladding angles beside top chords (NaN
    /// for other bars).
    pub fn take_angle_dev(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.angle_dev)
    }
    /// Per bar: the larger end-node valence.
    pub fn take_valence(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.valence)
    }
    /// Per bar: the cladding's dihedral angle across top chords (degrees; NaN for other
    /// bars and on the boundary).
    pub fn take_dihedral(&mut self) -> Vec<f32> {
        std::mem::take(&mut self.flat.dihedral)
    }
    /// Checksum of the exact frame geometry, 16 hex digits.
    pub fn checksum(&self) -> String {
        format!("{:016x}", self.flat.model.checksum)
    }
    /// The run's report as JSON.
    pub fn report_json(&self) -> String {
        serde_json::to_string(&self.model.report).unwrap_or_default()
    }
    /// The frame as GLB bytes, bars coloured by "type", "length" or "force", written as
    /// `members` "lines" or "tubes".
    pub fn glb(&self, color_by: &str, members: &str) -> Result<Vec<u8>, JsError> {
        let c = match color_by {
            "type" => crate::export::ColorBy::Type,
            "length" => crate::export::ColorBy::Length,
            "force" => crate::export::ColorBy::Force,
            other => {
                return Err(JsError::new(&format!(
                    "colour by type, length or force, not {other:?}"
                )))
            }
        };
        let members = crate::export::Members::parse(members)
            .ok_or_else(|| JsError::new(&format!("members lines or tubes, not {members:?}")))?;
        let options = crate::export::GlbOptions { color_by: c, members, meshopt: false };
        crate::export::model_glb(&self.model, options).map_err(|e| JsError::new(&e.to_string()))
    }
    /// nodes.csv text.
    pub fn nodes_csv(&self) -> Result<String, JsError> {
        let mut out = Vec::new();
        let (parts, _) = crate::export::model_parts(&self.model);
        crate::export::write_nodes_csv(&self.model.frame, Some(&parts), &mut out)
            .map_err(|e| JsError::new(&e.to_string()))?;
        String::from_utf8(out).map_err(|e| JsError::new(&e.to_string()))
    }
    /// bars.csv text.
    pub fn bars_csv(&self) -> Result<String, JsError> {
        let mut out = Vec::new();
        let (_, parts) = crate::export::model_parts(&self.model);
        crate::export::write_bars_csv(&self.model.frame, Some(&parts), &mut out)
            .map_err(|e| JsError::new(&e.to_string()))?;
        String::from_utf8(out).map_err(|e| JsError::new(&e.to_string()))
    }
}

/// The largest model file the studio opens, bytes (`budget::BROWSER.model_bytes`): the
/// page refuses a larger file or download before reading it.
#[wasm_bindgen]
pub fn model_limit_bytes() -> usize {
    crate::budget::BROWSER.model_bytes
}

/// Refuses a model file of `bytes` (its length, or a download's length so far) over
/// [`model_limit_bytes`], with the reader's message.
#[wasm_bindgen]
pub fn check_model_size(bytes: f64) -> Result<(), JsError> {
    let limit = crate::budget::BROWSER.model_bytes;
    if bytes > limit as f64 {
        let e = crate::export::ReadError::TooLarge { bytes: bytes as usize, limit };
        return Err(JsError::new(&e.to_string()));
    }
    Ok(())
}

/// Opens a glTF 2.0 file from any tool (GLB, or .gltf with embedded buffers; at most
/// [`model_limit_bytes`]): triangles as cladding, lines as bars, in model (z-up)
/// coordinates.
#[wasm_bindgen]
pub fn open_gltf(bytes: &[u8]) -> Result<ModelBuffers, JsError> {
    let m = crate::export::read_gltf(bytes, crate::budget::BROWSER.model_bytes)
        .map_err(|e| JsError::new(&e.to_string()))?;
    Ok(ModelBuffers(FlatModel::from_imported(&m), crate::buffers::BarProps::from_imported(&m)))
}

/// Bar colours for "colour by": `mode` "type" (by `kinds`), "bin" (5 mm bins of
/// `values`) or "values" (viridis over `values`); the last two entries of the result are
/// the legend range as f32 bits.
#[wasm_bindgen]
pub fn bar_colours(mode: &str, values: &[f32], kinds: &[u8]) -> Result<Vec<u32>, JsError> {
    use crate::colormap::BarColouring;
    let m = match mode {
        "type" => BarColouring::Kind,
        "values" => BarColouring::Values,
        "bin" => BarColouring::LengthBin,
        other => {
            return Err(JsError::new(&format!("colour by type, values or bin, not {other:?}")))
        }
    };
    let (mut c, (lo, hi)) = crate::colormap::bar_colours(m, values, kinds);
    c.push(lo.to_bits());
    c.push(hi.to_bits());
    Ok(c)
}

/// Per-bar midpoint displacement between two variants with the same nodes (m); an error
/// when they do not share a topology.
#[wasm_bindgen]
pub fn bar_displacement(before: &[f32], after: &[f32], bars: &[u32]) -> Result<Vec<f32>, JsError> {
    crate::buffers::bar_displacement(before, after, bars).ok_or_else(|| {
        JsError::new(
            "the previous variant has different nodes, so there is no displacement to show",
        )
    })
}

/// The page's renderer handle.
#[wasm_bindgen]
pub struct Viewer(Renderer);

/// Creates a viewer on `canvas` (`backend`: "auto", "webgpu" or "webgl"), sized
/// `width x height` physical pixels.
#[wasm_bindgen]
pub async fn create_viewer(
    canvas: web_sys::HtmlCanvasElement,
    backend: String,
    width: u32,
    height: u32,
) -> Result<Viewer, JsError> {
    let choice = match backend.as_str() {
        "auto" => BackendChoice::Auto,
        "webgpu" => BackendChoice::WebGpu,
        "webgl" => BackendChoice::WebGl,
        other => {
            return Err(JsError::new(&format!(
                "backend must be auto, webgpu or webgl, not {other:?}"
            )))
        }
    };
    Renderer::new(canvas, choice, width, height).await.map(Viewer).map_err(|e| JsError::new(&e))
}

#[wasm_bindgen]
impl Viewer {
    /// "WebGPU" or "WebGL2".
    pub fn backend(&self) -> String {
        self.0.backend().to_string()
    }
    /// The adapter name.
    pub fn adapter(&self) -> String {
        self.0.adapter_name().to_string()
    }
    /// Follows a canvas resize (physical pixels).
    pub fn resize(&mut self, width: u32, height: u32) {
        self.0.resize(width, height)
    }
    /// Replaces the model; bars are coloured by `bar_values` (viridis over their range).
    /// Returns the legend range `[min, max]`.
    pub fn set_model(
        &mut self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        bar_values: &[f32],
    ) -> Result<Vec<f32>, JsError> {
        let (colors, (lo, hi)) = crate::colormap::colour_values(bar_values, None);
        self.0.set_model(positions, bars, triangles, &colors).map_err(|e| JsError::new(&e))?;
        Ok(vec![lo, hi])
    }
    /// Replaces the model with explicit RGBA8 bar colours.
    pub fn set_model_rgba(
        &mut self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        colors: &[u32],
    ) -> Result<(), JsError> {
        self.0.set_model(positions, bars, triangles, colors).map_err(|e| JsError::new(&e))
    }
    /// Shows another model (explicit RGBA8 bar colours) in the left half of the view, with
    /// the same camera: the side-by-side comparison.
    pub fn set_compare_rgba(
        &mut self,
        positions: &[f32],
        bars: &[u32],
        triangles: &[u32],
        colors: &[u32],
    ) -> Result<(), JsError> {
        self.0.set_compare(positions, bars, triangles, colors).map_err(|e| JsError::new(&e))
    }
    /// One model filling the view again.
    pub fn clear_compare(&mut self) {
        self.0.clear_compare()
    }
    /// The bar under physical pixel (x, y), or -1.
    pub fn pick(&self, x: f32, y: f32) -> i32 {
        self.0.pick(x, y).map_or(-1, |b| b as i32)
    }
    /// Section plane along "x", "y" or "z" at `fraction` of the bounds ("none" removes it).
    pub fn set_section(&mut self, axis: &str, fraction: f32) {
        self.0.set_section(axis, fraction)
    }
    /// Orbits by pixels dragged.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        let h = self.0.height();
        self.0.camera.orbit(dx, dy, h)
    }
    /// Pans by pixels dragged.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let h = self.0.height();
        self.0.camera.pan(dx, dy, h)
    }
    /// Zooms by a factor (> 1 closer).
    pub fn zoom(&mut self, factor: f32) {
        self.0.camera.zoom(factor)
    }
    /// Frames the whole model.
    pub fn fit(&mut self) {
        self.0.fit()
    }
    /// A standard view: "top", "front", "side", "iso" or "overview"; false if unknown.
    pub fn standard_view(&mut self, name: &str) -> bool {
        self.0.camera.standard_view(name)
    }
    /// How strongly bars that are short on screen fade into the surface tone (0..1).
    pub fn set_bar_fade(&mut self, strength: f32) {
        self.0.bar_fade = strength.clamp(0.0, 1.0);
    }
    /// Puts the camera at `distance` from the target (x, y, z), at `yaw` about +z and
    /// `pitch` above the horizontal (radians).
    pub fn set_camera(&mut self, x: f32, y: f32, z: f32, distance: f32, yaw: f32, pitch: f32) {
        let c = &mut self.0.camera;
        c.target = glam::Vec3::new(x, y, z);
        c.distance = distance.clamp(1e-2, 1e7);
        c.yaw = yaw;
        c.pitch = pitch.clamp(-1.55, 1.55);
    }
    /// Bar width in physical pixels.
    pub fn set_bar_width(&mut self, px: f32) {
        if px.is_finite() {
            self.0.bar_width = px.clamp(0.5, 32.0);
        }
    }
    /// Shows or hides the layers.
    pub fn set_layers(&mut self, bars: bool, cladding: bool) {
        self.0.show_bars = bars;
        self.0.show_cladding = cladding;
    }
    /// While the view moves, a frame of more than 100,000 bars draws an evenly thinned
    /// 100,000 of them (the full frame again once `false`).
    pub fn set_interactive(&mut self, moving: bool) {
        self.0.interactive = moving;
    }
    /// Bars drawn per frame while the view moves.
    pub fn interactive_bars(&self) -> u32 {
        self.0.interactive_bar_count()
    }
    /// Bars the last frame drew: those it could show (in view, longer than the fade length).
    pub fn drawn_bars(&self) -> u32 {
        self.0.drawn_bar_count()
    }
    /// Draws one frame.
    pub fn render(&mut self) -> Result<(), JsError> {
        self.0.render().map_err(|e| JsError::new(&e))
    }
}
