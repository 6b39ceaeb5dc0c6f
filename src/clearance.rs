//! The clearance check (paper: the constraints model's "clearances for circulation and
//! services"): every node of the frame inside a clearance's plan region is checked against
//! its heights, the bottom layer against `min_height`, the top layer (the cladding)
//! against `max_height`.

use serde::{Deserialize, Serialize};

use crate::frame::Frame;
use crate::scenario::Clearance;

/// One clearance, checked.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ClearanceReport {
    /// Its name.
    pub name: String,
    /// Frame nodes inside its plan region (of the layer it limits).
    pub nodes_inside: usize,
    /// Of those, how many break it.
    pub violations: usize,
    /// The deepest intrusion, m (0 when none).
    pub max_intrusion_m: f64,
    /// Where the deepest intrusion is, m.
    pub at: [f64; 3],
    /// The smallest margin over the nodes inside (their distance from the limit, the
    /// right side positive), m; none when no node is inside.
    pub margin_m: Option<f64>,
}

/// Checks `frame` against each clearance.
///
/// ```
/// use spaceframe::scenario::{Clearance, PlanRegion};
/// let c = Clearance { name: "hall".into(), region: PlanRegion::Circle { centre: [0.0, 0.0],
/// radius: 5.0 },
///     min_height: Some(3.0), max_height: None };
/// let s = spaceframe::topology::hex_patch(2, 1.0).unwrap();
/// let x: Vec<_> = s.positions.iter().map(|p| *p + glam::DVec3::Z * 4.0).collect();
/// let s = spaceframe::topology::Surface { mesh: s.mesh, positions: x };
/// let f = spaceframe::frame::double_layer(&s, &vec![2.0; s.positions.len()]).unwrap();
/// let r = spaceframe::clearance::check(&[c], &f);
/// // Every bottom node lies about 2 m below z = 4, so 1 m into the clearance.
/// assert_eq!(r[0].violations, r[0].nodes_inside);
/// assert!((r[0].max_intrusion_m - 1.0).abs() < 0.05);
/// ```
pub fn check(clearances: &[Clearance], frame: &Frame) -> Vec<ClearanceReport> {
    clearances.iter().map(|c| check_one(c, frame)).collect()
}

fn check_one(c: &Clearance, frame: &Frame) -> ClearanceReport {
    let mut r = ClearanceReport { name: c.name.clone(), ..Default::default() };
    let layers =
        [(c.min_height, frame.top_count..frame.nodes.len()), (c.max_height, 0..frame.top_count)];
    for (k, (limit, range)) in layers.into_iter().enumerate() {
        let Some(h) = limit else { continue };
        for p in &frame.nodes[range] {
            if !c.region.contains(p.truncate()) {
                continue;
            }
            r.nodes_inside += 1;
            let intrusion = if k == 0 { h - p.z } else { p.z - h };
            r.margin_m = Some(r.margin_m.map_or(-intrusion, |m| m.min(-intrusion)));
            if intrusion > 0.0 {
                r.violations += 1;
                if intrusion > r.max_intrusion_m {
                    r.max_intrusion_m = intrusion;
                    r.at = p.to_array();
                }
            }
        }
    }
    r
}
