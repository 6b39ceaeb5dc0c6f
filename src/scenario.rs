//! The scenario: the paper's constraints model in one versioned JSON file (plan outline,
//! funnels, ridge curves, gates, perimeter profile, shape-function controls, loads and the
//! settings of every stage). `Scenario::parse` checks everything before any work and names
//! the field at fault by its serde path.

use glam::DVec2;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::frame::DepthRule;
use crate::geom::det;
use crate::shape::functions::BezierShape;
use crate::smooth::{Method, SmoothSettings};
use crate::topology::outline::Outline;

/// The most form-finding iterations a scenario may ask for.
pub const MAX_RELAX_ITERATIONS: usize = 1_000_000;
/// The most smoothing sweeps a scenario may ask for.
pub const MAX_SMOOTH_ITERATIONS: usize = 10_000;

/// The file format version this build reads and writes.
pub const VERSION: u32 = 1;

/// A funnel column (paper, "The Funnels").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Funnel {
    /// Plan centre, m.
    pub centre: [f64; 2],
    /// Radius where it meets the roof, m.
    pub roof_radius: f64,
    /// Radius at the ground, m.
    pub ground_radius: f64,
    /// Height of the rim where it meets the roof, m.
    pub height: f64,
    /// Drainage control: the foot's plan offset from `centre`, m. A funnel that leans
    /// after form finding (the paper: unequal spans around it) is set out with its foot
    /// under where its rim goes; the offset fades to nothing at the rim along the axis
    /// ([`Funnel::axis_at`]), so the rim stays on its circle and tangent to the roof and
    /// the foot perpendicular to the ground. At most [`MAX_FOOT_OFFSET`] of the height.
    #[serde(default, skip_serializing_if = "is_origin")]
    pub foot_offset: [f64; 2],
    /// Drainage control: the hoops of the foot, prestressed apart from the rest in form
    /// finding. Prestressed like the roof, they pull the foot in to a waist (a soap film
    /// between two rings) and the faces below it overhang; held as a compression ring
    /// they keep it upright.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_hoops: Option<FootHoops>,
    /// Drainage controls for the review model when it has a plan of its own
    /// (`topology.review_coarse_edge` unlike `coarse_edge`): they stand in for
    /// `foot_offset` and `foot_hoops` there ([`Scenario::on_plan`]). A funnel leans by how
    /// its plan's grid meets its rim, so controls searched on one plan do not carry over to
    /// another (on the airport the full model's moved the review model's feet by up to 4.9
    /// degrees); a plan nested in the full model's hierarchy shares its controls.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub review: Option<Drainage>,
}

/// A funnel's drainage controls on their own, as [`Funnel::review`] holds them (the
/// fields mean what [`Funnel::foot_offset`] and [`Funnel::foot_hoops`] mean).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Drainage {
    /// The foot's plan offset from the funnel's centre, m.
    #[serde(default, skip_serializing_if = "is_origin")]
    pub foot_offset: [f64; 2],
    /// The hoops of the foot in form finding.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foot_hoops: Option<FootHoops>,
}

/// The hoops of a funnel's foot in form finding (paper, "The Funnels": the hoops achieve
/// "a relative vertical shape ... without the need for locking the geometry").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FootHoops {
    /// The hoops below this height, m (at most the funnel's height).
    pub below: f64,
    /// Their rest length at the ground as a multiple of their length in M_F, in
    /// [`FOOT_HOOP_REST_FACTOR`] (the roof's bars: `relax.rest_factor`; above 1 a hoop
    /// pushes outwards), graded to `relax.rest_factor` at `below` by a smoothstep in
    /// z / below (a step there creased the wall).
    pub rest_factor: f64,
}

/// The range of [`FootHoops::rest_factor`].
pub const FOOT_HOOP_REST_FACTOR: std::ops::RangeInclusive<f64> = 0.5..=1.2;

/// The largest foot offset, as a share of the funnel's height (the axis then leans by
/// at most about 17 degrees at mid-height).
pub const MAX_FOOT_OFFSET: f64 = 0.2;

fn is_origin(p: &[f64; 2]) -> bool {
    *p == [0.0, 0.0]
}

impl Funnel {
    /// A funnel with no drainage controls.
    pub fn new(centre: [f64; 2], roof_radius: f64, ground_radius: f64, height: f64) -> Funnel {
        Funnel {
            centre,
            roof_radius,
            ground_radius,
            height,
            foot_offset: [0.0, 0.0],
            foot_hoops: None,
            review: None,
        }
    }

    /// Its own drainage controls (not the review model's).
    pub fn drainage(&self) -> Drainage {
        Drainage { foot_offset: self.foot_offset, foot_hoops: self.foot_hoops }
    }

    /// The funnel with `d` as its own drainage controls.
    pub fn with_drainage(&self, d: Drainage) -> Funnel {
        Funnel { foot_offset: d.foot_offset, foot_hoops: d.foot_hoops, ..self.clone() }
    }

    /// The drainage controls are in range (`path` names the funnel), its review model's too.
    fn validate_drainage(&self, path: &str) -> Result<(), ScenarioError> {
        self.validate_controls(path)?;
        match self.review {
            Some(d) => self.with_drainage(d).validate_controls(&format!("{path}.review")),
            None => Ok(()),
        }
    }

    /// `foot_offset` and `foot_hoops` are in range (`path` names where they are).
    fn validate_controls(&self, path: &str) -> Result<(), ScenarioError> {
        let o = DVec2::from(self.foot_offset);
        let most = (MAX_FOOT_OFFSET * self.height).min(self.roof_radius - self.ground_radius - 1.0);
        if !(o.is_finite() && o.length() <= most) {
            return Err(err(
                format!("{path}.foot_offset"),
                format!(
                    "({}, {}) is {:.2} m long; at most {most:.2} m ({MAX_FOOT_OFFSET} of the \
                height, and the foot 1 m inside the rim)",
                    o.x,
                    o.y,
                    o.length()
                ),
            ));
        }
        let Some(hoops) = self.foot_hoops else { return Ok(()) };
        if !(hoops.below > 0.0 && hoops.below <= self.height) {
            return Err(err(
                format!("{path}.foot_hoops.below"),
                format!("{} m must lie in (0, height = {} m]", hoops.below, self.height),
            ));
        }
        if !FOOT_HOOP_REST_FACTOR.contains(&hoops.rest_factor) {
            return Err(err(
                format!("{path}.foot_hoops.rest_factor"),
                format!("{} lies outside {FOOT_HOOP_REST_FACTOR:?}", hoops.rest_factor),
            ));
        }
        Ok(())
    }

    /// The plan centre of the hoop at height `z` (the funnel's axis, which carries its
    /// foot offset): the centre plus the foot offset weighted by the smoothstep
    /// 1 - 3t^2 + 2t^3 of t = z / height, which is 1 at the foot and 0 at the rim, both
    /// with zero slope: the foot stays perpendicular to the ground and the rim tangent to
    /// the roof (the paper's funnel conditions), the lean is taken between them.
    pub fn axis_at(&self, z: f64) -> DVec2 {
        let t = (z / self.height).clamp(0.0, 1.0);
        let w = 1.0 - t * t * (3.0 - 2.0 * t);
        DVec2::from(self.centre) + w * DVec2::from(self.foot_offset)
    }
}

/// Which family a ridge curve belongs to (the paper weights x and y differently).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum RidgeGroup {
    /// Along the piers.
    X,
    /// Across the piers.
    Y,
}

/// A reference curve for z_r (Eq. 4): a plan polyline.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Ridge {
    /// Plan points, m.
    pub points: Vec<[f64; 2]>,
    /// Its group.
    pub group: RidgeGroup,
}

/// The perimeter profile of the standardised sides (paper, "Standardised Perimeter").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Perimeter {
    /// Plan distance from the roof interface (the outline) out to the ground line, m.
    pub width: f64,
    /// Angle between the side and the ground, degrees (90 = vertical).
    pub ground_angle_deg: f64,
    /// Floor plate levels the panel rows align to, m (ascending, below the interface).
    pub floor_plates: Vec<f64>,
    /// Outline segments whose sides are geodesic-dome end caps (spherical) instead of
    /// swept-arc torus patches.
    #[serde(default)]
    pub end_caps: Vec<usize>,
    /// Width of the band inside the interface over which the form-found roof is blended
    /// into the tangent plane of the sides (step 9), m; 0 turns the blend off. At most the
    /// topology's coarse edge, so it never reaches a funnel rim. Files written before the
    /// field existed read as 0 (no blend), as they ran then.
    #[serde(default)]
    pub blend_width: f64,
}

/// A fixed link bridge template (one mirror-symmetric geometry for every gate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Bridge {
    /// Length out from where it meets the side, m.
    pub length: f64,
    /// Clear width, m.
    pub width: f64,
    /// Arch height above the floor, m.
    pub height: f64,
    /// Floor level, m.
    pub floor: f64,
    /// Minimum distance between cladding and structure layers, m.
    pub cladding_offset: f64,
}

impl Bridge {
    /// The radius of the fillet where a bridge meets the sides: half the bridge's width. The
    /// opening it cuts in the sides is [`Bridge::opening`].
    pub fn fillet_radius(&self) -> f64 {
        0.5 * self.width
    }

    /// The opening a bridge cuts in the sides (the fillet's wall ring): its half-width and the
    /// height of its crown, m.
    pub fn opening(&self) -> (f64, f64) {
        let r = self.fillet_radius();
        (0.5 * self.width + r, self.floor + self.height + r)
    }

    /// The depth of a bridge's floor structure under its deck (not clad), half its arch's
    /// height: the opening in the sides reaches this far below the floor, and no part of the
    /// bridge's double layer is deeper, so its bottom layer stays clear of the facade below
    /// the deck.
    pub fn deck_depth(&self) -> f64 {
        0.5 * self.height
    }

    /// The depth of a bridge's double layer beyond its fillet: half the smallest radius of
    /// curvature of its semi-elliptic section (at the crown, or at the feet of a flat arch), so
    /// the bottom layer cannot fold inside the tube.
    pub fn tube_depth(&self) -> f64 {
        let (a, h) = (0.5 * self.width, self.height);
        0.5 * (a * a / h).min(h * h / a)
    }
}

/// A free-standing canopy (the one over the road): its own plan outline, an edge beam at
/// `height` carried on its perimeter, form found under the same reversed gravity, framed
/// with the rest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Canopy {
    /// Plan outline, m (outside the terminal's outline).
    pub outline: Outline,
    /// Height of its edge, m.
    pub height: f64,
}

/// An entry arch: an opening in the sides. Over its span the sides' ground line rises
/// along a parabola (the funicular of a uniform load) to the clear height at the crown, so
/// the envelope leaves the ground there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Arch {
    /// Plan position of the arch's centre on the outline (a straight segment), m.
    pub centre: [f64; 2],
    /// Clear span along the outline, m.
    pub span: f64,
    /// Clear height at the crown, m (below the interface).
    pub clear_height: f64,
}

/// A plan region: a circle or a polygon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PlanRegion {
    /// A disc.
    Circle {
        /// Centre, m.
        centre: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// A simple polygon (either orientation).
    Polygon {
        /// Corners, m.
        points: Vec<[f64; 2]>,
    },
}

impl PlanRegion {
    /// Whether `q` lies inside.
    pub fn contains(&self, q: DVec2) -> bool {
        match self {
            PlanRegion::Circle { centre, radius } => q.distance(DVec2::from(*centre)) <= *radius,
            PlanRegion::Polygon { points } => crate::geom::point_in_polygon(points, q),
        }
    }
    /// Plan distance from `q` to the region (0 inside).
    pub fn distance(&self, q: DVec2) -> f64 {
        if self.contains(q) {
            return 0.0;
        }
        match self {
            PlanRegion::Circle { centre, radius } => q.distance(DVec2::from(*centre)) - radius,
            PlanRegion::Polygon { points } => crate::geom::polygon_boundary_distance(points, q),
        }
    }
}

/// A clearance volume (paper: "clearances for circulation and services"): over a plan
/// region the frame's bottom layer stays at or above `min_height`, or (a roof-light zone)
/// its top layer at or below `max_height`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Clearance {
    /// A name for reports.
    pub name: String,
    /// The plan region.
    pub region: PlanRegion,
    /// Lowest height the bottom layer may reach inside, m.
    #[serde(default)]
    pub min_height: Option<f64>,
    /// Highest height the top layer may reach inside, m.
    #[serde(default)]
    pub max_height: Option<f64>,
}

/// Shape functions (Eqs. 2-5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Shape {
    /// z_p over the distance to the edge (metres; P0 is the interface height, the top of
    /// the sides).
    pub z_p: BezierShape,
    /// z_f over the distance beyond a funnel's rim (fractions of the funnel's drop: 1 at the
    /// rim, 0 at d_max).
    pub z_f: BezierShape,
    /// z_r: distance range mapped to t.
    pub ridge_d_min: f64,
    /// z_r: distance where the ridge term vanishes, m.
    pub ridge_d_max: f64,
    /// Z_max of the x group, m (negative raises: z_r = -(1 - t) Z_max R(p)).
    pub ridge_z_max_x: f64,
    /// Z_max of the y group, m.
    pub ridge_z_max_y: f64,
}

/// A pressure patch: extra normal pressure on the faces whose centroid lies in a plan disc.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Patch {
    /// Plan centre, m.
    pub centre: [f64; 2],
    /// Radius, m.
    pub radius: f64,
    /// Pressure, N/m^2 (positive along the upward face normals).
    pub pressure: f64,
}

/// The form-finding load case (paper, "Form Finding").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Loads {
    /// Self-weight as a constant force per area, N/m^2, applied reversed (upwards) so the
    /// tension net finds a compression form.
    pub gravity: f64,
    /// Side pressure P_s on the band of faces next to the sides, N/m^2.
    pub side_pressure: f64,
    /// Width of that band from the edge, m.
    pub side_band: f64,
    /// Pressure patches.
    #[serde(default)]
    pub patches: Vec<Patch>,
}

/// Relaxation settings of the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RelaxSettings {
    /// Axial stiffness of every bar, N/m.
    pub stiffness: f64,
    /// Rest length as a fraction of the bar's length in M_3D (0 = force density).
    pub rest_factor: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Residual tolerance relative to the applied load.
    pub relative_tolerance: f64,
}

/// Plan topology levels.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TopologySettings {
    /// Coarse edge before PTQ, m.
    pub coarse_edge: f64,
    /// PTQ levels for review models.
    pub review_level: u32,
    /// Coarse edge of the review models' plan, m (default `coarse_edge`). A review model
    /// is a lighter one for what-if edits in the studio: its own coarse plan, PTQ'd
    /// `review_level` times, so that the full model's density (`coarse_edge` halved
    /// `full_level` times) need not be a power of two above it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub review_coarse_edge: Option<f64>,
    /// PTQ levels for the full model.
    pub full_level: u32,
    /// How the coarse plan mesh is seeded: `ptq` (a lattice, the default) or `voronoi`
    /// (rings around every funnel); PTQ refines either.
    #[serde(default, skip_serializing_if = "is_ptq")]
    pub kind: crate::topology::ptq::PlanKind,
    /// The outline's sample spacing before PTQ, a fraction of `coarse_edge` in [0.5, 1]
    /// (default 1). The lattice seeds and the refinement's Steiner points settle, once
    /// evened out, closer than `coarse_edge` (about 0.76 of it on the airport), so samples
    /// a whole coarse edge apart leave the triangles along the outline longer along it than
    /// across, and the sides' panels, which take the outline's spacing, isosceles.
    #[serde(default = "whole_edge", skip_serializing_if = "is_whole_edge")]
    pub outline_spacing: f64,
}

/// The plan topology's own default (a whole coarse edge).
fn whole_edge() -> f64 {
    crate::topology::ptq::PlanSettings::default().outline_spacing
}

fn is_whole_edge(s: &f64) -> bool {
    *s == whole_edge()
}

/// Whether controls `b` of funnel `g` are the mirror image by `m` of controls `a` of
/// funnel `f`: the same foot hoops and the feet mirrored.
fn drainage_mirrored(
    (f, a): (&Funnel, Drainage),
    (g, b): (&Funnel, Drainage),
    m: &crate::topology::mirror::Mirror,
) -> bool {
    use crate::topology::mirror::PARTNER_TOLERANCE_M;
    let foot = |h: &Funnel, d: Drainage| h.with_drainage(d).axis_at(0.0);
    a.foot_hoops == b.foot_hoops && m.reflect(foot(f, a)).distance(foot(g, b)) < PARTNER_TOLERANCE_M
}

/// Whether `g`'s controls, its own and its review model's, are the mirror image of `f`'s
/// by `m` (review controls on both or on neither).
fn controls_mirrored(f: &Funnel, g: &Funnel, m: &crate::topology::mirror::Mirror) -> bool {
    let review = match (f.review, g.review) {
        (None, None) => true,
        (Some(a), Some(b)) => drainage_mirrored((f, a), (g, b), m),
        _ => false,
    };
    review && drainage_mirrored((f, f.drainage()), (g, g.drainage()), m)
}

impl Scenario {
    /// The scenario as a run on a plan of coarse edge `coarse_edge` reads it: on the review
    /// model's own plan (a coarse edge other than `topology.coarse_edge`) each funnel's
    /// [`Funnel::review`] controls stand in for its own; on the full model's hierarchy the
    /// scenario itself. Taking it twice changes nothing.
    pub fn on_plan(&self, coarse_edge: f64) -> std::borrow::Cow<'_, Scenario> {
        let review = self.topology.is_review_plan(coarse_edge);
        if !review || self.funnels.iter().all(|f| f.review.is_none()) {
            return std::borrow::Cow::Borrowed(self);
        }
        let mut sc = self.clone();
        for f in &mut sc.funnels {
            if let Some(d) = f.review {
                *f = f.with_drainage(d);
            }
        }
        std::borrow::Cow::Owned(sc)
    }
}

impl TopologySettings {
    /// The review models' coarse edge, m.
    pub fn review_edge(&self) -> f64 {
        self.review_coarse_edge.unwrap_or(self.coarse_edge)
    }

    /// Whether a plan of coarse edge `coarse_edge` is the review model's own, outside the
    /// full model's PTQ hierarchy (where funnels' review controls apply).
    pub fn is_review_plan(&self, coarse_edge: f64) -> bool {
        coarse_edge != self.coarse_edge
    }

    /// The larger of the two coarse edges (what funnel gaps and outline clearances need).
    pub fn coarsest_edge(&self) -> f64 {
        self.coarse_edge.max(self.review_edge())
    }

    /// The smaller of the two coarse edges.
    pub fn finest_edge(&self) -> f64 {
        self.coarse_edge.min(self.review_edge())
    }
}

fn is_ptq(k: &crate::topology::ptq::PlanKind) -> bool {
    *k == crate::topology::ptq::PlanKind::Ptq
}

/// Smoothing settings of the scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SmoothStage {
    /// ODT or Laplacian.
    pub method: Method,
    /// Sweeps.
    pub iterations: usize,
    /// Move fraction gamma.
    pub gamma: f64,
}

/// A whole scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// File format version (must be 1).
    pub version: u32,
    /// A name for reports.
    pub name: String,
    /// Plan outline (the roof's interface with the sides).
    pub outline: Outline,
    /// Funnel columns.
    pub funnels: Vec<Funnel>,
    /// Ridge curves for z_r.
    #[serde(default)]
    pub ridges: Vec<Ridge>,
    /// Gate positions on the outline for the fixed link bridges, m.
    #[serde(default)]
    pub gates: Vec<[f64; 2]>,
    /// Entry arches: openings in the sides.
    #[serde(default)]
    pub arches: Vec<Arch>,
    /// Perimeter profile.
    pub perimeter: Perimeter,
    /// Bridge template.
    pub bridge: Bridge,
    /// Free-standing canopies.
    #[serde(default)]
    pub canopies: Vec<Canopy>,
    /// Clearance volumes the frame must respect.
    #[serde(default)]
    pub clearances: Vec<Clearance>,
    /// Shape functions.
    pub shape: Shape,
    /// Load case.
    pub loads: Loads,
    /// Topology.
    pub topology: TopologySettings,
    /// Relaxation.
    pub relax: RelaxSettings,
    /// Smoothing.
    pub smooth: SmoothStage,
    /// Double-layer depth.
    pub frame: DepthRule,
    /// Member sections (for solid exports).
    #[serde(default)]
    pub sections: crate::frame::Sections,
    /// A mirror axis the whole scenario is symmetric about: the plan is then built as one
    /// half and mirrored, so every step keeps the symmetry (see `topology::mirror`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub symmetry: Option<MirrorAxis>,
}

/// A mirror axis in plan.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MirrorAxis {
    /// A point on the axis, m.
    pub point: [f64; 2],
    /// The axis's direction (any length but zero).
    pub direction: [f64; 2],
}

impl MirrorAxis {
    /// The axis as a mirror (`None` for a zero direction).
    pub fn mirror(&self) -> Option<crate::topology::mirror::Mirror> {
        crate::topology::mirror::Mirror::new(self.point.into(), self.direction.into())
    }
}

/// What is wrong with a scenario, with the serde path of the field.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("{path}: {message}")]
pub struct ScenarioError {
    /// The field, as a serde path (e.g. `funnels[3].centre`).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

fn err(path: impl Into<String>, message: impl Into<String>) -> ScenarioError {
    ScenarioError { path: path.into(), message: message.into() }
}

impl Scenario {
    /// Moves funnel `k` by `d` (a what-if edit). With a mirror axis the design stays
    /// symmetric: the funnel's mirror partner moves by the mirror image of `d`, and a
    /// funnel on the axis moves along it only. Out-of-range `k`: nothing moves.
    pub fn move_funnel(&mut self, k: usize, d: DVec2) {
        let Some(c) = self.funnels.get(k).map(|f| DVec2::from(f.centre)) else { return };
        let mirror = self.symmetry.and_then(|a| a.mirror());
        let partner = self.funnel_partner(k);
        let d = match (mirror, partner) {
            (Some(m), Some(j)) if j == k => d.dot(m.direction) * m.direction,
            _ => d,
        };
        if let (Some(m), Some(j)) = (mirror, partner) {
            if j != k {
                let image = m.reflect(c + d) - m.reflect(c);
                let p = DVec2::from(self.funnels[j].centre) + image;
                self.funnels[j].centre = p.to_array();
            }
        }
        self.funnels[k].centre = (c + d).to_array();
    }

    /// The funnel whose centre is funnel `k`'s mirror image (`k` itself on the axis), when
    /// the scenario declares a mirror axis.
    pub fn funnel_partner(&self, k: usize) -> Option<usize> {
        let m = self.symmetry.and_then(|a| a.mirror())?;
        let centre = DVec2::from(self.funnels.get(k)?.centre);
        m.partner(centre, &self.funnels, |f| f.centre.into(), |_| true)
    }

    /// The arches fit: on a straight side with room at its ends, below the interface, clear
    /// of each other and of the gates' bridges.
    fn validate_arches(
        &self,
        boundary: &crate::topology::outline::Boundary,
    ) -> Result<(), ScenarioError> {
        use crate::shape::sides::ArchFrame;
        let top = self.shape.z_p.p[0];
        let mut frames: Vec<ArchFrame> = Vec::new();
        for (i, a) in self.arches.iter().enumerate() {
            if !(a.span > 0.0) {
                return Err(err(format!("arches[{i}].span"), "must be positive"));
            }
            if !(a.clear_height > 0.0 && a.clear_height <= top - 2.0) {
                return Err(err(
                    format!("arches[{i}].clear_height"),
                    format!(
                        "{} must be positive and at least 2 m below the interface height \
                    shape.z_p.p[0] = {top}",
                        a.clear_height
                    ),
                ));
            }
            let f = ArchFrame::new(a, boundary, self.perimeter.width)
                .map_err(|e| err(format!("arches[{i}]"), e))?;
            for (j, g) in frames.iter().enumerate() {
                let gap = (f.centre - g.centre).length() - f.half_span - g.half_span;
                if f.segment == g.segment && gap < self.perimeter.width {
                    return Err(err(
                        format!("arches[{i}]"),
                        format!(
                            "overlaps arches[{j}] (spans {gap:.1} m apart, need at least \
                        perimeter.width)"
                        ),
                    ));
                }
            }
            for (k, gate) in self.gates.iter().enumerate() {
                let q = DVec2::from(*gate);
                let reach = f.half_span + self.bridge.width + self.perimeter.width;
                if (q - f.centre).perp_dot(f.tangent).abs() < 0.5
                    && (q - f.centre).dot(f.tangent).abs() < reach
                {
                    return Err(err(
                        format!("arches[{i}]"),
                        format!("overlaps the bridge at gates[{k}]"),
                    ));
                }
            }
            frames.push(f);
        }
        Ok(())
    }

    /// Clearances are well formed and clear of the funnels (a funnel passes through any
    /// clearance that covers it).
    fn validate_clearances(&self) -> Result<(), ScenarioError> {
        for (i, c) in self.clearances.iter().enumerate() {
            let path = |f: &str| format!("clearances[{i}]{f}");
            match &c.region {
                PlanRegion::Circle { centre, radius } => {
                    if !(centre.iter().all(|v| v.is_finite())
                        && *radius > 0.0
                        && radius.is_finite())
                    {
                        return Err(err(
                            path(".region"),
                            "needs a finite centre and a positive radius",
                        ));
                    }
                }
                PlanRegion::Polygon { points } => {
                    if points.len() < 3 || !points.iter().flatten().all(|v| v.is_finite()) {
                        return Err(err(
                            path(".region.points"),
                            "needs at least three finite points",
                        ));
                    }
                }
            }
            let ok = |h: Option<f64>| h.is_none_or(|h| h.is_finite() && h >= 0.0);
            if c.min_height.is_none() && c.max_height.is_none() {
                return Err(err(path(""), "needs min_height, max_height or both"));
            }
            if !ok(c.min_height) || !ok(c.max_height) {
                return Err(err(path(""), "heights must be finite and not negative"));
            }
            if let (Some(lo), Some(hi)) = (c.min_height, c.max_height) {
                if lo >= hi {
                    return Err(err(
                        path(".max_height"),
                        format!("{hi} must exceed min_height {lo}"),
                    ));
                }
            }
            for (k, f) in self.funnels.iter().enumerate() {
                if c.region.distance(DVec2::from(f.centre)) < f.roof_radius {
                    return Err(err(path(".region"), format!("overlaps funnels[{k}]")));
                }
            }
        }
        Ok(())
    }

    /// Parses and validates JSON text.
    pub fn parse(text: &str) -> Result<Self, ScenarioError> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let s: Scenario = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            err(if path == "." { "(root)".to_string() } else { path }, e.inner().to_string())
        })?;
        s.validate()?;
        Ok(s)
    }

    /// Checks every field that JSON types cannot: the version, geometry relations
    /// (funnels inside and apart, gates on the perimeter) and monotone shape functions.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        if self.version != VERSION {
            let why = if self.version > VERSION {
                "written by a newer spaceframe"
            } else {
                "unknown version"
            };
            return Err(err(
                "version",
                format!(
                    "{} is not supported ({why}); this build reads version {VERSION}",
                    self.version
                ),
            ));
        }
        let boundary = self.outline.validate().map_err(|e| err("outline", e.to_string()))?;
        let region = crate::topology::region::Region::new(&boundary);

        self.validate_levels()?;
        self.validate_plan(&boundary, &region)?;
        self.validate_shape()?;
        self.validate_perimeter()?;
        self.validate_canopies(&boundary, &region)?;
        self.validate_symmetry(&boundary)?;
        self.validate_settings()
    }

    /// With a mirror axis: the outline and everything the steps read from plan positions
    /// (funnels, gates, arches, end caps, ridges, load patches, canopies) must be their own
    /// mirror image, the element without a partner named.
    fn validate_symmetry(
        &self,
        boundary: &crate::topology::outline::Boundary,
    ) -> Result<(), ScenarioError> {
        use crate::topology::mirror::{outline_is_symmetric, PARTNER_TOLERANCE_M};
        let Some(axis) = self.symmetry else { return Ok(()) };
        let m = axis.mirror().ok_or_else(|| err("symmetry.direction", "must not be zero"))?;
        if let Some(p) = outline_is_symmetric(boundary, &m) {
            return Err(err(
                "outline",
                format!(
                    "not symmetric about the mirror axis: ({:.3}, {:.3}) has no image",
                    p.x, p.y
                ),
            ));
        }
        let missing = |what: &str, i: usize, p: [f64; 2]| {
            err(
                format!("{what}[{i}]"),
                format!("({}, {}) has no mirror partner about the symmetry axis", p[0], p[1]),
            )
        };
        let pt = DVec2::from;
        for (i, f) in self.funnels.iter().enumerate() {
            let same = |g: &Funnel| {
                controls_mirrored(f, g, &m)
                    && (g.roof_radius, g.ground_radius, g.height)
                        == (f.roof_radius, f.ground_radius, f.height)
            };
            if m.partner(pt(f.centre), &self.funnels, |g| pt(g.centre), same).is_none() {
                return Err(missing("funnels", i, f.centre));
            }
        }
        for (i, g) in self.gates.iter().enumerate() {
            if m.partner(pt(*g), &self.gates, |h| pt(*h), |_| true).is_none() {
                return Err(missing("gates", i, *g));
            }
        }
        for (i, a) in self.arches.iter().enumerate() {
            let same = |b: &Arch| (b.span, b.clear_height) == (a.span, a.clear_height);
            if m.partner(pt(a.centre), &self.arches, |b| pt(b.centre), same).is_none() {
                return Err(missing("arches", i, a.centre));
            }
        }
        for (i, p) in self.loads.patches.iter().enumerate() {
            let same = |q: &Patch| (q.radius, q.pressure) == (p.radius, p.pressure);
            if m.partner(pt(p.centre), &self.loads.patches, |q| pt(q.centre), same).is_none() {
                return Err(missing("loads.patches", i, p.centre));
            }
        }
        self.validate_symmetric_curves(&m, PARTNER_TOLERANCE_M)
    }

    /// The end caps, ridges and canopies of a symmetric scenario: each has a mirror image.
    fn validate_symmetric_curves(
        &self,
        m: &crate::topology::mirror::Mirror,
        tol: f64,
    ) -> Result<(), ScenarioError> {
        let pts = &self.outline.points;
        let n = pts.len();
        let image_of = |s: usize| {
            let (a, b) = (m.reflect(DVec2::from(pts[s])), m.reflect(DVec2::from(pts[(s + 1) % n])));
            (0..n).find(|t| {
                DVec2::from(pts[*t]).distance(b) < tol
                    && DVec2::from(pts[(t + 1) % n]).distance(a) < tol
            })
        };
        for (i, s) in self.perimeter.end_caps.iter().enumerate() {
            if !image_of(*s).is_some_and(|t| self.perimeter.end_caps.contains(&t)) {
                return Err(err(
                    format!("perimeter.end_caps[{i}]"),
                    format!("segment {s}'s mirror image is not an end cap"),
                ));
            }
        }
        let curve_has_image = |p: &[[f64; 2]], q: &[[f64; 2]]| {
            p.len() == q.len()
                && p.iter().all(|a| {
                    q.iter().any(|b| DVec2::from(*b).distance(m.reflect(DVec2::from(*a))) < tol)
                })
        };
        for (i, r) in self.ridges.iter().enumerate() {
            if !self
                .ridges
                .iter()
                .any(|o| o.group == r.group && curve_has_image(&r.points, &o.points))
            {
                return Err(err(
                    format!("ridges[{i}]"),
                    "has no mirror partner about the symmetry axis",
                ));
            }
        }
        for (i, c) in self.canopies.iter().enumerate() {
            let same = |o: &Canopy| {
                o.height == c.height && curve_has_image(&c.outline.points, &o.outline.points)
            };
            if !self.canopies.iter().any(same) {
                return Err(err(
                    format!("canopies[{i}].outline"),
                    "has no mirror partner about the symmetry axis",
                ));
            }
        }
        Ok(())
    }

    /// Funnels inside the outline and apart, gates on the perimeter, ridges.
    fn validate_plan(
        &self,
        boundary: &crate::topology::outline::Boundary,
        region: &crate::topology::region::Region,
    ) -> Result<(), ScenarioError> {
        let region_ok = |p: DVec2, clearance: f64| {
            let (d, _) = boundary.closest(p);
            region.inside(p) && d >= clearance
        };
        for (i, f) in self.funnels.iter().enumerate() {
            let c = DVec2::from(f.centre);
            if !(f.roof_radius > f.ground_radius && f.ground_radius > 0.0 && f.height > 0.0) {
                return Err(err(
                    format!("funnels[{i}]"),
                    "needs roof_radius > ground_radius > 0 and height > 0",
                ));
            }
            f.validate_drainage(&format!("funnels[{i}]"))?;
            if !region_ok(c, f.roof_radius + self.topology.coarsest_edge()) {
                return Err(err(
                    format!("funnels[{i}].centre"),
                    format!(
                        "({}, {}) lies outside the outline or within roof_radius + coarse_edge \
                    of it",
                        c.x, c.y
                    ),
                ));
            }
            for (j, g) in self.funnels.iter().enumerate().take(i) {
                let gap = c.distance(DVec2::from(g.centre)) - f.roof_radius - g.roof_radius;
                if gap < self.topology.coarsest_edge() {
                    return Err(err(
                        format!("funnels[{i}]"),
                        format!(
                            "overlaps funnels[{j}] (rims {gap:.2} m apart, need at least \
                        coarse_edge)"
                        ),
                    ));
                }
            }
        }
        let apart = 2.0 * self.bridge.opening().0 + 2.0;
        for (i, g) in self.gates.iter().enumerate() {
            let (d, _) = boundary.closest(DVec2::from(*g));
            if d > 0.5 {
                return Err(err(
                    format!("gates[{i}]"),
                    format!("({}, {}) is {d:.2} m off the perimeter (at most 0.5 m)", g[0], g[1]),
                ));
            }
            let near = self.gates[..i]
                .iter()
                .position(|h| DVec2::from(*h).distance(DVec2::from(*g)) < apart);
            if let Some(k) = near {
                return Err(err(
                    format!("gates[{i}]"),
                    format!(
                        "its bridge's opening overlaps gates[{k}]'s (gates at least {apart} m \
                        apart)"
                    ),
                ));
            }
        }
        self.validate_arches(boundary)?;
        self.validate_clearances()?;
        for (i, r) in self.ridges.iter().enumerate() {
            if r.points.len() < 2 {
                return Err(err(format!("ridges[{i}].points"), "needs at least two points"));
            }
        }
        Ok(())
    }

    /// Monotone shape functions and the ridge range.
    fn validate_shape(&self) -> Result<(), ScenarioError> {
        for (name, z) in [("shape.z_p", &self.shape.z_p), ("shape.z_f", &self.shape.z_f)] {
            if !(z.d_max > z.d_min) {
                return Err(err(format!("{name}.d_max"), "must exceed d_min"));
            }
            if let Some(t) = z.turning_point() {
                return Err(err(
                    format!("{name}.p"),
                    format!(
                        "control points {:?} make a non-monotone shape function (it turns back \
                    near t = {t:.2})",
                        z.p
                    ),
                ));
            }
        }
        if !(self.shape.ridge_d_max > self.shape.ridge_d_min) {
            return Err(err("shape.ridge_d_max", "must exceed ridge_d_min"));
        }
        Ok(())
    }

    /// The perimeter profile: width, angles, blend band, floor plates, end caps.
    fn validate_perimeter(&self) -> Result<(), ScenarioError> {
        let p = &self.perimeter;
        let top = self.shape.z_p.p[0];
        if !(p.width > 0.0 && p.ground_angle_deg > 0.0 && p.ground_angle_deg <= 90.0) {
            return Err(err("perimeter", "width must be positive and ground_angle_deg in (0, 90]"));
        }
        let finest = self.topology.finest_edge();
        if !(p.blend_width >= 0.0 && p.blend_width <= finest) {
            return Err(err(
                "perimeter.blend_width",
                format!(
                    "{} must lie in [0, {finest}] (topology.coarse_edge and review_coarse_edge: \
                     funnel rims keep that far from the outline)",
                    p.blend_width
                ),
            ));
        }
        let mut last = 0.0;
        for (i, z) in p.floor_plates.iter().enumerate() {
            if !(*z > last && *z < top) {
                return Err(err(
                    format!("perimeter.floor_plates[{i}]"),
                    format!(
                        "{z} must be ascending, above the ground and below the interface \
                    height shape.z_p.p[0] = {top}"
                    ),
                ));
            }
            last = *z;
        }
        for (i, s) in p.end_caps.iter().enumerate() {
            if *s >= self.outline.points.len() {
                return Err(err(
                    format!("perimeter.end_caps[{i}]"),
                    format!(
                        "segment {s} does not exist (the outline has {})",
                        self.outline.points.len()
                    ),
                ));
            }
        }
        let a = p.ground_angle_deg.to_radians();
        if p.width * det::sin(a) - top * det::cos(a) <= 0.0 {
            return Err(err(
                "perimeter.ground_angle_deg",
                "too shallow for the side's width and height (no arc profile rises inwards)",
            ));
        }
        Ok(())
    }

    /// Canopies outside the terminal and clear of it.
    fn validate_canopies(
        &self,
        boundary: &crate::topology::outline::Boundary,
        region: &crate::topology::region::Region,
    ) -> Result<(), ScenarioError> {
        for (i, c) in self.canopies.iter().enumerate() {
            let cb = c
                .outline
                .validate()
                .map_err(|e| err(format!("canopies[{i}].outline"), e.to_string()))?;
            if !(c.height > 0.0) {
                return Err(err(format!("canopies[{i}].height"), "must be positive"));
            }
            let h = self.topology.coarsest_edge();
            let clear = self.perimeter.width + h * 0.5;
            for (q, _) in cb.sample(h.max(1.0)) {
                let (d, _) = boundary.closest(q);
                if region.inside(q) || d < clear {
                    return Err(err(
                        format!("canopies[{i}].outline"),
                        format!(
                            "({:.1}, {:.1}) is inside the terminal or within {clear:.1} m of it",
                            q.x, q.y
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The bridge: positive sizes, its opening in the sides (with the fillet) below the
    /// interface, its floor a floor plate with room for the deck below it.
    fn validate_bridge(&self) -> Result<(), ScenarioError> {
        let top = self.shape.z_p.p[0];
        let b = &self.bridge;
        if !(b.length > 0.0 && b.width > 0.0 && b.height > 0.0 && b.cladding_offset > 0.0) {
            return Err(err(
                "bridge",
                "length, width, height and cladding_offset must be positive",
            ));
        }
        let (_, crown) = b.opening();
        if !(crown < top && b.length > b.fillet_radius()) {
            return Err(err(
                "bridge.height",
                format!(
                    "the opening in the sides (floor + height + a fillet of half the width) \
                    reaches {crown} m, not below the interface at {top} m, or the bridge is \
                    no longer than its fillet"
                ),
            ));
        }
        if !self.perimeter.floor_plates.contains(&b.floor) {
            return Err(err(
                "bridge.floor",
                format!(
                    "{} m is not one of perimeter.floor_plates {:?} (the bridge's deck meets \
                    the sides at a floor plate)",
                    b.floor, self.perimeter.floor_plates
                ),
            ));
        }
        if !(b.floor - b.deck_depth() > 0.0) {
            return Err(err(
                "bridge.floor",
                format!(
                    "{} m leaves no room for the deck ({} m) above the ground",
                    b.floor,
                    b.deck_depth()
                ),
            ));
        }
        Ok(())
    }

    /// The coarse edges and PTQ levels (checked first: other checks read the edges).
    fn validate_levels(&self) -> Result<(), ScenarioError> {
        let t = &self.topology;
        if let Some(h) = t.review_coarse_edge {
            if !(h.is_finite() && h > 0.0) {
                return Err(err("topology.review_coarse_edge", format!("{h} must be positive")));
            }
        }
        if !(t.coarse_edge > 0.0)
            || t.full_level > crate::pipeline::MAX_LEVELS
            || t.review_level > t.full_level
        {
            return Err(err(
                "topology",
                format!(
                    "coarse_edge must be positive and review_level <= full_level <= {}",
                    crate::pipeline::MAX_LEVELS
                ),
            ));
        }
        Ok(())
    }

    /// The bridge, topology, relaxation, smoothing, load, depth and section settings, each
    /// within its range (every iterative step capped).
    fn validate_settings(&self) -> Result<(), ScenarioError> {
        self.validate_bridge()?;
        let spacing = self.topology.outline_spacing;
        if !crate::topology::ptq::OUTLINE_SPACING_RANGE.contains(&spacing) {
            let range = crate::topology::ptq::OUTLINE_SPACING_RANGE;
            return Err(err(
                "topology.outline_spacing",
                format!(
                    "{spacing} must lie in [{}, {}] (a fraction of coarse_edge)",
                    range.start(),
                    range.end()
                ),
            ));
        }
        if !(self.relax.stiffness > 0.0 && (0.0..=1.0).contains(&self.relax.rest_factor)) {
            return Err(err("relax", "stiffness must be positive and rest_factor in [0, 1]"));
        }
        // Every iterative step has a cap: nothing runs unbounded.
        if !(1..=MAX_RELAX_ITERATIONS).contains(&self.relax.max_iterations) {
            return Err(err(
                "relax.max_iterations",
                format!("{} must lie in [1, {MAX_RELAX_ITERATIONS}]", self.relax.max_iterations),
            ));
        }
        if !(self.relax.relative_tolerance > 0.0 && self.relax.relative_tolerance < 1.0) {
            return Err(err("relax.relative_tolerance", "must lie in (0, 1)"));
        }
        if self.smooth.iterations > MAX_SMOOTH_ITERATIONS {
            return Err(err(
                "smooth.iterations",
                format!("{} exceeds {MAX_SMOOTH_ITERATIONS}", self.smooth.iterations),
            ));
        }
        for (i, p) in self.loads.patches.iter().enumerate() {
            if !(p.radius > 0.0 && p.radius.is_finite() && p.pressure.is_finite()) {
                return Err(err(
                    format!("loads.patches[{i}]"),
                    "needs a positive radius and a finite pressure",
                ));
            }
        }
        if !(self.frame.min > 0.0
            && self.frame.max >= self.frame.min
            && self.frame.span_ratio > 0.0)
        {
            return Err(err("frame", "needs 0 < min <= max and span_ratio > 0"));
        }
        if let Some(name) = self.sections.invalid_field() {
            let max = crate::frame::Sections::MAX_DIAMETER;
            return Err(err(
                format!("sections.{name}"),
                format!("needs a diameter in (0, {max}] m"),
            ));
        }
        Ok(())
    }

    /// Smoothing settings for `smooth`.
    pub fn smooth_settings(&self) -> SmoothSettings {
        SmoothSettings {
            method: self.smooth.method,
            gamma: self.smooth.gamma,
            tolerance: 0.0,
            max_iterations: self.smooth.iterations,
        }
    }

    /// The JSON Schema of the file.
    pub fn schema() -> serde_json::Value {
        serde_json::to_value(schemars::schema_for!(Scenario)).expect("schemas serialise")
    }
}

pub use crate::presets::{airport, airport_paper, named, small, tangent_p1, NAMED};
