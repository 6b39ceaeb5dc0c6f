//! The pipeline's steps as one type: their labels, their order, and exactly what each
//! reads (scenario fields and upstream steps), from which [`Keys`] derives the cache key
//! of every step's output. The CLI, the wasm layer and (through `wasm::step_labels`) the
//! page all take the labels from here.

use serde::Serialize;

use crate::scenario::Scenario;

/// A step of the paper's pipeline, in the order the pipeline runs them (4-5 before 2: the
/// sides need the interface loop's heights).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
pub enum Step {
    /// 1 M_2D: the plan topology by PTQ with funnel openings.
    Plan,
    /// 4-5 M_3D + M_F: torso heights (Eqs. 1-5) and funnels.
    Torso,
    /// 2 M_s: the standardised sides.
    Sides,
    /// 3 M_FLB: the fixed link bridges at the gates.
    Bridges,
    /// 6 M_DR: form finding by dynamic relaxation.
    Relax,
    /// 7 M = M_s + M_DR: stitching, and the canopies appended.
    Stitch,
    /// 8 ODT smoothing.
    Smooth,
    /// 9 the bridges welded into M and blended.
    Blend,
    /// 10 the tetrahedral double layer.
    Frame,
}

impl std::fmt::Display for Step {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

/// A top-level field of the scenario, by its serde name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// `outline`.
    Outline,
    /// `funnels`.
    Funnels,
    /// `ridges`.
    Ridges,
    /// `gates`.
    Gates,
    /// `arches`.
    Arches,
    /// `perimeter`.
    Perimeter,
    /// `bridge`.
    Bridge,
    /// `canopies`.
    Canopies,
    /// `shape`.
    Shape,
    /// `loads`.
    Loads,
    /// `topology`.
    Topology,
    /// `relax`.
    Relax,
    /// `smooth`.
    Smooth,
    /// `frame`.
    Frame,
    /// `symmetry`.
    Symmetry,
}

impl Field {
    /// The field's name in the scenario file.
    pub fn name(self) -> &'static str {
        match self {
            Field::Outline => "outline",
            Field::Funnels => "funnels",
            Field::Ridges => "ridges",
            Field::Gates => "gates",
            Field::Arches => "arches",
            Field::Perimeter => "perimeter",
            Field::Bridge => "bridge",
            Field::Canopies => "canopies",
            Field::Shape => "shape",
            Field::Loads => "loads",
            Field::Topology => "topology",
            Field::Relax => "relax",
            Field::Smooth => "smooth",
            Field::Frame => "frame",
            Field::Symmetry => "symmetry",
        }
    }
}

/// Scenario fields no step reads: only the report (recomputed on every run) and the
/// exports use them.
pub const REPORT_FIELDS: [&str; 4] = ["version", "name", "clearances", "sections"];

impl Step {
    /// Every step, in the order they run.
    pub const ALL: [Step; 9] = [
        Step::Plan,
        Step::Torso,
        Step::Sides,
        Step::Bridges,
        Step::Relax,
        Step::Stitch,
        Step::Smooth,
        Step::Blend,
        Step::Frame,
    ];

    /// The step's number and name as the paper writes it (e.g. "6 M_DR").
    pub fn label(self) -> &'static str {
        match self {
            Step::Plan => "1 M_2D",
            Step::Torso => "4-5 M_3D + M_F",
            Step::Sides => "2 M_s",
            Step::Bridges => "3 M_FLB",
            Step::Relax => "6 M_DR",
            Step::Stitch => "7 M = M_s + M_DR",
            Step::Smooth => "8 ODT",
            Step::Blend => "9 blend M_FLB",
            Step::Frame => "10 frame",
        }
    }

    /// Its place in [`Step::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The scenario fields the step reads (the PTQ level is read by the plan and the
    /// canopies, see [`Keys`]).
    pub fn reads(self) -> &'static [Field] {
        use Field as F;
        match self {
            Step::Plan => &[F::Outline, F::Funnels, F::Topology, F::Symmetry],
            Step::Torso => &[F::Funnels, F::Ridges, F::Shape, F::Symmetry],
            Step::Sides => &[F::Arches, F::Perimeter, F::Shape],
            Step::Bridges => &[F::Bridge, F::Gates, F::Perimeter],
            Step::Relax => &[F::Loads, F::Relax, F::Funnels],
            Step::Stitch => {
                &[F::Perimeter, F::Canopies, F::Topology, F::Loads, F::Relax, F::Symmetry]
            }
            Step::Smooth => &[F::Smooth, F::Symmetry],
            Step::Blend => &[F::Bridge, F::Smooth, F::Symmetry, F::Canopies, F::Funnels],
            Step::Frame => &[F::Frame, F::Bridge],
        }
    }

    /// For a step whose output can be re-posed (its connectivity kept, the positions that
    /// flow from upstream taken anew, see [`super::steps::repose_blend`]): the scenario
    /// fields and earlier steps its connectivity reads, a subset of [`Step::reads`] and
    /// [`Step::upstream`]. A load edit changes form finding and everything after it, but
    /// not where the bridges are welded into the sides.
    pub fn layout(self) -> Option<(&'static [Field], &'static [Step])> {
        use Field as F;
        match self {
            Step::Blend => Some((
                &[F::Bridge, F::Smooth, F::Symmetry, F::Canopies, F::Funnels],
                &[Step::Plan, Step::Torso, Step::Sides, Step::Bridges],
            )),
            _ => None,
        }
    }

    /// The earlier steps whose outputs it reads.
    pub fn upstream(self) -> &'static [Step] {
        match self {
            Step::Plan => &[],
            Step::Torso => &[Step::Plan],
            Step::Sides => &[Step::Plan, Step::Torso],
            Step::Bridges => &[Step::Plan, Step::Sides],
            Step::Relax => &[Step::Plan, Step::Torso],
            Step::Stitch => &[Step::Plan, Step::Torso, Step::Sides, Step::Relax],
            Step::Smooth => &[Step::Torso, Step::Stitch],
            Step::Blend => {
                &[Step::Plan, Step::Torso, Step::Sides, Step::Bridges, Step::Stitch, Step::Smooth]
            }
            Step::Frame => &[Step::Torso, Step::Relax, Step::Blend],
        }
    }
}

/// The cache key of every step's output: a hash (64-bit FNV-1a) of the PTQ level, the
/// JSON of the scenario fields it reads and its upstream steps' keys. Two runs whose keys
/// agree at a step compute the same output there, bit for bit, so it can be reused. Steps
/// with a [`Step::layout`] also get a layout key, the same hash over that subset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Keys {
    outputs: [u64; Step::ALL.len()],
    layouts: [Option<u64>; Step::ALL.len()],
}

impl Keys {
    /// The keys of a run of `sc` at resolution `res`.
    pub fn new(sc: &Scenario, res: super::Resolution) -> Keys {
        let json = serde_json::to_value(sc).unwrap_or_default();
        let mut keys = Keys::default();
        let hash = |keys: &Keys, tag: &[&str], fields: &[Field], upstream: &[Step]| {
            let mut h = Fnv::default();
            h.write(&res.levels.to_le_bytes());
            h.write(&res.coarse_edge.to_bits().to_le_bytes());
            tag.iter().for_each(|t| h.write(t.as_bytes()));
            for f in fields {
                h.write(f.name().as_bytes());
                h.write(json.get(f.name()).map(|v| v.to_string()).unwrap_or_default().as_bytes());
            }
            for u in upstream {
                h.write(&keys.outputs[u.index()].to_le_bytes());
            }
            h.0
        };
        for step in Step::ALL {
            keys.outputs[step.index()] =
                hash(&keys, &[step.label()], step.reads(), step.upstream());
            keys.layouts[step.index()] = step
                .layout()
                .map(|(fields, upstream)| hash(&keys, &[step.label(), "layout"], fields, upstream));
        }
        keys
    }

    /// The key of one step.
    pub fn of(&self, step: Step) -> u64 {
        self.outputs[step.index()]
    }

    /// The layout key of one step, if it has a [`Step::layout`].
    pub fn layout(&self, step: Step) -> Option<u64> {
        self.layouts[step.index()]
    }
}

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scenario_field_is_read_by_a_step_or_only_by_the_report() {
        let json = serde_json::to_value(crate::scenario::airport()).unwrap();
        let read: Vec<&str> = Step::ALL.iter().flat_map(|s| s.reads()).map(|f| f.name()).collect();
        for (name, _) in json.as_object().unwrap() {
            assert!(
                read.contains(&name.as_str()) || REPORT_FIELDS.contains(&name.as_str()),
                "scenario field {name} is read by no step"
            );
        }
        for name in &read {
            assert!(json.get(*name).is_some(), "{name} is not a scenario field");
        }
    }

    #[test]
    fn upstream_steps_run_earlier() {
        for s in Step::ALL {
            assert_eq!(Step::ALL[s.index()], s);
            assert!(s.upstream().iter().all(|u| u.index() < s.index()), "{s:?}");
        }
    }

    #[test]
    fn a_depth_edit_changes_only_the_frame_key() {
        let sc = crate::scenario::small();
        let mut deeper = sc.clone();
        deeper.frame.min *= 1.5;
        let res = |coarse_edge, levels| super::super::Resolution { coarse_edge, levels };
        let (a, b) = (Keys::new(&sc, res(16.0, 1)), Keys::new(&deeper, res(16.0, 1)));
        for s in Step::ALL {
            assert_eq!(a.of(s) == b.of(s), s != Step::Frame, "{s:?}");
        }
        let plan = |r| Keys::new(&sc, r).of(Step::Plan);
        assert_ne!(plan(res(16.0, 1)), plan(res(16.0, 2)));
        // The same levels on another coarse edge (a review model on its own edge) are
        // another plan.
        assert_ne!(plan(res(16.0, 1)), plan(res(20.0, 1)));
    }

    #[test]
    fn a_load_edit_keeps_the_blends_layout_and_a_gate_edit_does_not() {
        let sc = crate::scenario::airport();
        let mut heavier = sc.clone();
        heavier.loads.gravity *= 1.2;
        let mut moved = sc.clone();
        moved.gates[0][0] += 1.0;
        let k = |s: &Scenario| Keys::new(s, crate::pipeline::Level::Review.resolution(s));
        assert_ne!(k(&sc).of(Step::Blend), k(&heavier).of(Step::Blend));
        assert_eq!(k(&sc).layout(Step::Blend), k(&heavier).layout(Step::Blend));
        assert!(k(&sc).layout(Step::Blend).is_some());
        assert_ne!(k(&sc).layout(Step::Blend), k(&moved).layout(Step::Blend));
        assert_eq!(k(&sc).layout(Step::Frame), None);
        for s in Step::ALL {
            if let Some((fields, upstream)) = s.layout() {
                assert!(fields.iter().all(|f| s.reads().contains(f)), "{s:?}");
                assert!(upstream.iter().all(|u| s.upstream().contains(u)), "{s:?}");
            }
        }
    }
}
