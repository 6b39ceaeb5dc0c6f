//! What each step reports, typed: the report's JSON is these structs serialised, and code
//! that needs a figure (the warnings, the wasm layer, the tests) reads the field.

use serde::{Deserialize, Serialize};

/// Step 1.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlanDetails {
    /// PTQ levels.
    pub ptq_levels: u32,
    /// Mean edge length of the plan, m.
    pub mean_edge_m: f64,
}

/// The funnel conditions before relaxation (see `checks::funnel_rim_check`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RimCheck {
    /// Smallest angle of a funnel wall to the ground at its foot (90 = perpendicular).
    pub foot_angle_to_ground_min_deg: f64,
    /// Largest angle of a wall to the horizontal at the rim (0 = tangent).
    pub wall_slope_at_rim_max_deg: f64,
    /// Largest radial roof slope (Eq. 1) just outside a rim.
    pub roof_slope_at_rim_max_deg: f64,
}

/// Steps 4-5.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TorsoDetails {
    /// Funnels built.
    pub funnels: usize,
    /// Hoop rings per funnel.
    pub hoop_rings: Vec<usize>,
    /// The funnel conditions.
    pub funnel_rim: RimCheck,
}

/// An opening of the ground line as built.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Opening {
    /// Plan distance between the grounded nodes either side, m.
    pub span_m: f64,
    /// Highest point, m.
    pub crown_m: f64,
    /// Where the crown is (plan), m.
    pub at: [f64; 2],
}

/// Step 2.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SidesDetails {
    /// Rows of the sides.
    pub rows: usize,
    /// Columns around the perimeter.
    pub columns: usize,
    /// Panels.
    pub panels: usize,
    /// Distinct panel shapes.
    pub distinct_panel_shapes: usize,
    /// Largest distance of a floor-plate row from its plate, m (null: a plate has no row).
    pub floor_plate_error_m: Option<f64>,
    /// Columns of the geodesic end caps.
    pub cap_columns: usize,
    /// The openings of the ground line.
    pub openings: Vec<Opening>,
}

/// Step 3.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BridgeDetails {
    /// Bridges placed.
    pub bridges: usize,
    /// Nodes of the template.
    pub template_nodes: usize,
    /// Faces of the template.
    pub template_faces: usize,
    /// Largest mirror error of a placed bridge, m.
    pub max_mirror_error_m: f64,
    /// Largest gap between a bridge's inner end and the sides, m.
    pub max_gap_to_sides_m: f64,
    /// Smallest cladding offset of any bridge, m (null: no bridge).
    pub min_cladding_offset_m: Option<f64>,
    /// The scenario's required offset, m.
    pub required_cladding_offset_m: f64,
    /// Each bridge's gate on the outline and outward plan axis: [x, y, axis x, axis y] (the
    /// studio's bridge view looks at the first).
    pub gates: Vec<[f64; 4]>,
}

/// Step 6.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RelaxDetails {
    /// Iterations done.
    pub iterations: usize,
    /// Largest out-of-balance force at the end, N.
    pub residual: f64,
    /// Whether the tolerance was reached.
    pub converged: bool,
    /// Bars of the network.
    pub bars: usize,
    /// Largest node move from M_3D, m.
    pub largest_move_m: f64,
    /// Whether it started from the previous run's form.
    pub warm_start: bool,
    /// V-cycles of multigrid (0: single-level relaxation).
    #[serde(default)]
    pub multigrid_cycles: usize,
    /// Iterations on each coarse level of the multigrid, next coarser first.
    #[serde(default)]
    pub coarse_iterations: Vec<usize>,
}

/// A canopy built in step 7.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CanopyDetails {
    /// Nodes.
    pub nodes: usize,
    /// Faces.
    pub faces: usize,
    /// Rise of its form-found surface above its edge, m.
    pub rise_m: f64,
    /// Form-finding iterations.
    pub iterations: usize,
    /// Whether its form finding converged.
    pub converged: bool,
}

/// Step 7.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StitchDetails {
    /// Side nodes merged onto torso nodes.
    pub welded_nodes: usize,
    /// Edges along the seam.
    pub seam_edges: usize,
    /// Seam edges with a face on one side only.
    pub open_seam_edges: usize,
    /// Boundary loops of M.
    pub boundary_loops: usize,
    /// Largest dihedral across the seam, degrees.
    pub max_seam_kink_deg: f64,
    /// Mean dihedral across the seam, degrees.
    pub mean_seam_kink_deg: f64,
    /// Largest dihedral across the sides' own row edges, degrees.
    pub sides_row_max_kink_deg: f64,
    /// Mean of those, degrees.
    pub sides_row_mean_kink_deg: f64,
    /// Mean seam dihedral before form finding, degrees.
    pub mean_seam_kink_before_relaxation_deg: f64,
    /// Largest seam dihedral before form finding, degrees.
    pub max_seam_kink_before_relaxation_deg: f64,
    /// The interface band's blend into the sides.
    pub interface_blend: crate::blend::BandBlend,
    /// The canopies appended.
    pub canopies: Vec<CanopyDetails>,
}

/// Step 9.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BlendDetails {
    /// Bridges welded into M.
    pub bridges: usize,
    /// Largest distance of a bridge's wall ring from the smoothed M before the weld, m.
    pub max_gap_to_envelope_m: f64,
    /// Side nodes left in the transition zones (they slide on M_s).
    pub transition_nodes: usize,
    /// Faces of the transition zones.
    pub transition_faces: usize,
    /// Side nodes removed (inside the openings).
    pub side_nodes_removed: usize,
    /// Largest move of a transition node in the last smoothing sweep, m.
    pub transition_largest_move_m: f64,
    /// Depth of the bridges' double layer beyond their fillets, m.
    pub bridge_depth_m: f64,
}

/// Step 10.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrameDetails {
    /// Bars of the frame.
    pub bars: usize,
    /// Nodes of the frame.
    pub nodes: usize,
}

/// Every step's details, typed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Details {
    /// Step 1.
    pub plan: PlanDetails,
    /// Steps 4-5.
    pub torso: TorsoDetails,
    /// Step 2.
    pub sides: SidesDetails,
    /// Step 3.
    pub bridges: BridgeDetails,
    /// Step 6.
    pub relax: RelaxDetails,
    /// Step 7.
    pub stitch: StitchDetails,
    /// Step 8.
    pub smooth: Option<crate::smooth::SmoothProgress>,
    /// Step 9.
    pub blend: BlendDetails,
    /// Step 10.
    pub frame: FrameDetails,
}
