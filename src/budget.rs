//! Resource guards: before any work, the size of a run is estimated from the scenario and
//! the PTQ level (plan faces from the outline's area and the coarse edge, times 4 per level;
//! the sides, funnels and canopies from their lengths and areas) and refused when it
//! exceeds a budget, with the estimate in the message. The browser's budget is tighter
//! (one tab, one thread, wasm32 memory).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::scenario::Scenario;

/// What a run will build, roughly (within a factor of about 1.5, tested on both
/// scenarios).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Cladding faces.
    pub faces: f64,
    /// Frame nodes (both layers).
    pub nodes: f64,
    /// Frame bars.
    pub bars: f64,
    /// Peak memory, MiB.
    pub memory_mib: f64,
}

/// The most a run may build.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// Frame bars.
    pub bars: f64,
    /// Peak memory, MiB.
    pub memory_mib: f64,
    /// The largest glTF/GLB file opened, bytes (the page refuses a larger download before
    /// it is read, from its length or while it streams).
    pub model_bytes: usize,
}

/// Natively: about ten times the default's full level.
pub const NATIVE: Budget = Budget { bars: 10.0e6, memory_mib: 8192.0, model_bytes: 2 << 30 };
/// In the browser's worker (wasm32: 4 GiB address space, one tab).
/// A model file: three times the default's full-level GLB (82 MB of lines), so that the
/// file, its decoded arrays and the drawn buffers stay within the memory budget.
pub const BROWSER: Budget = Budget { bars: 2.5e6, memory_mib: 1024.0, model_bytes: 256 << 20 };
/// The budget of this build's target.
pub const DEFAULT: Budget = if cfg!(target_arch = "wasm32") { BROWSER } else { NATIVE };

/// Measured: the default at full level peaks at about 200 MiB natively for 857,000 bars.
const BYTES_PER_BAR: f64 = 300.0;

/// A run over budget.
#[derive(Clone, Debug, Error, PartialEq)]
#[error(
    "the scenario at {levels} PTQ levels would build about {bars:.0} bars and use about \
     {memory_mib:.0} MiB, over this build's budget of {budget_bars:.0} bars / \
     {budget_mib:.0} MiB (raise topology.coarse_edge or lower the level)"
)]
pub struct OverBudget {
    /// PTQ levels asked for.
    pub levels: u32,
    /// Estimated bars.
    pub bars: f64,
    /// Estimated memory, MiB.
    pub memory_mib: f64,
    /// The budget's bars.
    pub budget_bars: f64,
    /// The budget's memory, MiB.
    pub budget_mib: f64,
}

/// Estimates a run of `sc` at resolution `res` (cheap: no meshing).
pub fn estimate(sc: &Scenario, res: crate::pipeline::Resolution) -> Estimate {
    let h = res.coarse_edge.max(1e-9);
    let edge = h / 2f64.powi(res.levels as i32);
    let face_area = 3f64.sqrt() / 4.0 * edge * edge;
    let (area, perimeter) = sc.outline.validate().map_or((0.0, 0.0), |b| {
        let len: f64 = (0..b.segment_count()).map(|s| b.segment_length(s)).sum();
        (b.signed_area().abs(), len)
    });
    let holes: f64 = sc.funnels.iter().map(|f| std::f64::consts::PI * f.roof_radius.powi(2)).sum();
    let roof = (area - holes).max(0.0) / face_area;
    // Sides: two faces per column per row, rows 0.7 edge apart along the profile (at
    // least the floor plates' bands).
    let profile = 1.6 * sc.perimeter.width.hypot(sc.shape.z_p.p[0]);
    let rows = (profile / (0.7 * edge)).max(sc.perimeter.floor_plates.len() as f64 + 1.0);
    let sides = 2.0 * perimeter / (edge * sc.topology.outline_spacing) * rows;
    // Funnels: rim nodes times rings, two faces each.
    let funnels: f64 = sc
        .funnels
        .iter()
        .map(|f| {
            let rim = std::f64::consts::TAU * f.roof_radius / edge;
            let quarter = 1.3 * (f.roof_radius - f.ground_radius).hypot(f.height);
            2.0 * rim * (quarter / (0.3 * edge)).max(4.0)
        })
        .sum();
    let canopies: f64 = sc
        .canopies
        .iter()
        .filter_map(|c| c.outline.validate().ok())
        .map(|b| b.signed_area().abs() / face_area)
        .sum();
    // The bridges: the template's faces at every gate (a few hundred nodes to build).
    let bridges = if sc.gates.is_empty() {
        0.0
    } else {
        let tpl = crate::shape::bridge::template(&sc.bridge, edge);
        (sc.gates.len() * tpl.triangles.len()) as f64
    };
    // PTQ's refinement along the outline and the funnel rims adds about 30 % (measured on
    // both scenarios).
    let faces = 1.3 * (roof + sides + funnels + canopies) + bridges;
    let bars = 6.0 * faces;
    Estimate { faces, nodes: 1.5 * faces, bars, memory_mib: bars * BYTES_PER_BAR / 1048576.0 }
}

impl Budget {
    /// Refuses an estimate over this budget.
    pub fn check(&self, e: &Estimate, levels: u32) -> Result<(), OverBudget> {
        if e.bars.is_finite() && e.bars <= self.bars && e.memory_mib <= self.memory_mib {
            return Ok(());
        }
        Err(OverBudget {
            levels,
            bars: e.bars,
            memory_mib: e.memory_mib,
            budget_bars: self.bars,
            budget_mib: self.memory_mib,
        })
    }
}
