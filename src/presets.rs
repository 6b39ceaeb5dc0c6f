//! The preset scenarios: the default airport (the paper's Mexico City terminal, in
//! outline) and the small test scenario, built in code from the scenario's types.

use glam::DVec2;

use crate::frame::DepthRule;
use crate::geom::det;
use crate::scenario::*;
use crate::shape::functions::BezierShape;
use crate::smooth::Method;
use crate::topology::outline::Outline;

/// The arc through the sweep angle `phi` (signed, radians) has bulge tan(phi / 4).
fn bulge(phi: f64) -> f64 {
    det::tan(phi / 4.0)
}

/// z_p's P1 for a roof that leaves the sides tangentially: P0 + slope (d_max - d_min) / 3,
/// the slope being the side profile's at the interface.
pub fn tangent_p1(perimeter: &Perimeter, top: f64, d_min: f64, d_max: f64) -> f64 {
    let profile = crate::shape::sides::Profile::new(
        perimeter.width,
        top,
        perimeter.ground_angle_deg.to_radians(),
    );
    top + profile.top_slope(top) * (d_max - d_min) / 3.0
}

/// The small test scenario: a 120 m square plan with one funnel in the middle, one ridge
/// each way, two gates, two end caps.
pub fn small() -> Scenario {
    let perimeter = Perimeter {
        width: 10.0,
        ground_angle_deg: 80.0,
        floor_plates: vec![6.3, 12.3],
        end_caps: vec![],
        blend_width: 12.0,
    };
    let p1 = tangent_p1(&perimeter, 16.0, 0.0, 40.0);
    Scenario {
        version: VERSION,
        name: "small: one funnel on a square plan".into(),
        outline: Outline {
            points: vec![[0.0, 0.0], [120.0, 0.0], [120.0, 120.0], [0.0, 120.0]],
            bulges: vec![],
            columns: vec![],
        },
        funnels: vec![Funnel::new([60.0, 60.0], 14.0, 3.0, 20.0)],
        ridges: vec![
            Ridge { points: vec![[0.0, 60.0], [26.0, 60.0]], group: RidgeGroup::X },
            Ridge { points: vec![[60.0, 94.0], [60.0, 120.0]], group: RidgeGroup::Y },
        ],
        gates: vec![[40.0, 0.0], [80.0, 0.0]],
        arches: vec![Arch { centre: [60.0, 120.0], span: 40.0, clear_height: 8.0 }],
        perimeter,
        bridge: Bridge { length: 12.0, width: 6.0, height: 4.5, floor: 6.3, cladding_offset: 0.4 },
        canopies: vec![],
        clearances: vec![],
        shape: Shape {
            z_p: BezierShape { p: [16.0, p1, 28.0, 28.0], d_min: 0.0, d_max: 40.0 },
            z_f: BezierShape { p: [1.0, 1.0, 0.0, 0.0], d_min: 0.0, d_max: 30.0 },
            ridge_d_min: 0.0,
            ridge_d_max: 20.0,
            ridge_z_max_x: -2.0,
            ridge_z_max_y: -3.0,
        },
        loads: Loads { gravity: 1000.0, side_pressure: 1500.0, side_band: 12.0, patches: vec![] },
        topology: TopologySettings {
            coarse_edge: 16.0,
            review_coarse_edge: None,
            review_level: 2,
            full_level: 3,
            kind: crate::topology::ptq::PlanKind::Ptq,
            outline_spacing: 1.0,
        },
        relax: RelaxSettings {
            stiffness: 2.0e5,
            rest_factor: 0.9,
            max_iterations: 20_000,
            relative_tolerance: 1e-4,
        },
        smooth: SmoothStage { method: Method::Odt, iterations: 10, gamma: 0.5 },
        frame: DepthRule { min: 1.5, max: 3.0, span_ratio: 25.0 },
        sections: crate::frame::Sections::default(),
        symmetry: None,
    }
}

/// Whether pier `k` (of [`AirportPlan::angles`]) is a northern one, between which the
/// landside hall and its facade lie.
fn northern(k: usize) -> bool {
    k < 2
}

/// The default airport's plan geometry: four piers on the diagonals, crossing at the origin.
struct AirportPlan {
    /// Pier half-width, m.
    w: f64,
    /// Centre of the tip arc from the crossing, m (tips at 800 m).
    arm: f64,
    /// Where the facade meets the northern piers, m along them.
    facade_s: f64,
    /// Radius of the rounded concave corners, m.
    fillet: f64,
    /// The piers' directions.
    angles: [f64; 4],
}

impl AirportPlan {
    fn new() -> Self {
        let angles = [30.0f64, 150.0, 210.0, 330.0].map(f64::to_radians);
        AirportPlan { w: 60.0, arm: 740.0, facade_s: 456.0, fillet: 30.0, angles }
    }
    fn dir(&self, a: f64) -> DVec2 {
        det::from_angle(a)
    }
    fn left(&self, a: f64, s: f64) -> DVec2 {
        self.dir(a) * s + self.dir(a).perp() * self.w
    }
    fn right(&self, a: f64, s: f64) -> DVec2 {
        self.dir(a) * s - self.dir(a).perp() * self.w
    }
    /// Funnel stations along pier k (on a northern pier the first stands in the hall's
    /// corner, before the facade).
    fn stations(&self, k: usize) -> Vec<f64> {
        if northern(k) {
            vec![343.0, 520.0, 650.0]
        } else {
            vec![130.0, 300.0, 470.0, 640.0]
        }
    }

    /// The outline and the indices of its end-cap segments.
    fn outline(&self) -> (Outline, Vec<usize>) {
        let g = self;
        // Walk the outline counter-clockwise: each point with the bulge of the segment that
        // starts at it.
        let mut pts: Vec<(DVec2, f64)> = Vec::new();
        let mut end_caps = Vec::new();
        let quarter = bulge(std::f64::consts::FRAC_PI_2);
        for k in 0..4 {
            let (a, b) = (g.angles[k], g.angles[(k + 1) % 4]);
            // Out along the right side of arm a to the tip; the tip is two quarter arcs (the
            // sides there are geodesic-dome end caps); back along the left side.
            end_caps.push(pts.len());
            pts.push((g.right(a, g.arm), quarter));
            end_caps.push(pts.len());
            pts.push((g.dir(a) * (g.arm + g.w), quarter));
            pts.push((g.left(a, g.arm), 0.0));
            if k == 0 {
                // The landside facade between the northern piers; its two concave corners are
                // rounded like the others (a sharp one pinches the sides into slivers).
                let (p, q) = (g.left(a, g.facade_s), g.right(b, g.facade_s));
                let along = (q - p).normalize();
                for (corner, d1, d2) in [(p, -g.dir(a), along), (q, along, g.dir(b))] {
                    let phi = det::to_angle(DVec2::new(d1.dot(d2), d1.perp_dot(d2)));
                    let tau = g.fillet * det::tan(phi.abs() / 2.0);
                    pts.push((corner - d1 * tau, bulge(phi)));
                    pts.push((corner + d2 * tau, 0.0));
                }
            } else {
                // A concave corner between the left side of arm a (coming in, direction d1)
                // and the right side of arm b (going out, d2), rounded by an arc of radius
                // `g.fillet` tangent to both.
                let (d1, d2) = (-g.dir(a), g.dir(b));
                let (p1, p2) = (g.left(a, 0.0), g.right(b, 0.0));
                // Solve p1 - d1 s = p2 + d2 t for the corner.
                let st = glam::DMat2::from_cols(-d1, -d2).inverse() * (p2 - p1);
                let corner = p1 - d1 * st.x;
                let phi = det::to_angle(DVec2::new(d1.dot(d2), d1.perp_dot(d2)));
                let tau = g.fillet * det::tan(phi.abs() / 2.0);
                pts.push((corner - d1 * tau, bulge(phi)));
                pts.push((corner + d2 * tau, 0.0));
            }
        }
        let outline = Outline {
            points: pts.iter().map(|(p, _)| p.to_array()).collect(),
            bulges: pts.iter().map(|(_, b)| *b).collect(),
            columns: vec![],
        };

        (outline, end_caps)
    }

    fn funnels(&self) -> Vec<Funnel> {
        let g = self;
        // Funnels (paper, Fig. 19: no span over about 130 m between funnels): one at the
        // crossing, six in the landside hall between the northern piers, which reaches out to
        // the entry arches over the road (a grid found by minimising the largest clear span,
        // mirror-symmetric about x = 0), three along each northern pier (the first in the
        // hall's corner) and four along each southern pier. The piers are 120 m wide, so
        // their edges bound every span there.
        let funnel = |c: DVec2| Funnel::new(c.to_array(), 18.0, 3.5, 20.0);
        let mut funnels = vec![Funnel::new([0.0, 0.0], 22.0, 4.5, 22.0)];
        for (x, y) in [(155.0, 179.0), (97.0, 91.0)] {
            funnels.push(funnel(DVec2::new(x, y)));
            funnels.push(funnel(DVec2::new(-x, y)));
        }
        // (On the axis, 84 rather than the search's 81, where the drainage search cannot
        // bring the funnel's lean under 0.5 degrees; from 85 to 90, measured on a hall 10 m
        // deeper, the coarse mesh fans thin triangles along the axis against its rim and
        // the cladding kinks by 23 to 29 degrees there.)
        funnels.extend([84.0, 206.0].map(|y| funnel(DVec2::new(0.0, y))));
        for (k, &a) in g.angles.iter().enumerate() {
            funnels.extend(g.stations(k).into_iter().map(|s| funnel(g.dir(a) * s)));
        }
        for f in &mut funnels {
            let c = DVec2::from(f.centre);
            if let Some((_, own, _)) = drainage_row(c) {
                *f = f.with_drainage(own.of(f, c));
            }
        }
        funnels
    }

    fn ridges(&self) -> Vec<Ridge> {
        let g = self;
        // Ridges: along each pier between consecutive funnels (x; on the southern piers from
        // the crossing), across it at mid-span (y).
        let mut ridges = Vec::new();
        for (k, &a) in g.angles.iter().enumerate() {
            let mut st = g.stations(k);
            if !northern(k) {
                st.insert(0, 0.0);
            }
            for w in st.windows(2) {
                // Ending ridge_d_max short of the rims keeps the roof level where it meets them.
                let rim0 = if w[0] == 0.0 { 22.0 } else { 18.0 };
                let (s0, s1) = (w[0] + rim0 + 20.0, w[1] - 18.0 - 20.0);
                ridges.push(Ridge {
                    points: vec![(g.dir(a) * s0).to_array(), (g.dir(a) * s1).to_array()],
                    group: RidgeGroup::X,
                });
                // (Not near the crossing, nor inside the hall on the northern piers: a
                // ridge across the pier ends on its sides.)
                let s = 0.5 * (w[0] + w[1]);
                if s > 100.0 && (!northern(k) || s > g.facade_s) {
                    ridges.push(Ridge {
                        points: vec![g.right(a, s).to_array(), g.left(a, s).to_array()],
                        group: RidgeGroup::Y,
                    });
                }
            }
        }
        ridges
    }

    fn gates(&self) -> Vec<[f64; 2]> {
        let g = self;
        // Gates: six on each pier side, five on the two sides the facade shortens.
        let mut gates = Vec::new();
        for (k, &a) in g.angles.iter().enumerate() {
            // The facade meets the left side of pier 0 and the right side of pier 1.
            let (right_s, left_s) = (g.gate_stations(k == 1), g.gate_stations(k == 0));
            gates.extend(right_s.iter().map(|s| g.right(a, *s).to_array()));
            gates.extend(left_s.iter().map(|s| g.left(a, *s).to_array()));
        }
        gates
    }

    /// Gate stations along a pier side: on a side the facade shortens five, from 44 m
    /// beyond the facade to 720 m; else six, 90 m apart from 215 m.
    fn gate_stations(&self, shortened: bool) -> Vec<f64> {
        if shortened {
            let first = self.facade_s + 44.0;
            let step = (720.0 - first) / 4.0;
            (0..5).map(|i| first + step * i as f64).collect()
        } else {
            (0..6).map(|i| 215.0 + 90.0 * i as f64).collect()
        }
    }

    fn arches(&self) -> Vec<Arch> {
        let g = self;
        // The three entry arches: openings of 115 m in the landside facade, 12 m clear.
        let facade_a = g.left(g.angles[0], g.facade_s);
        let facade_b = g.right(g.angles[1], g.facade_s);
        (0..3)
            .map(|i| Arch {
                centre: facade_a.lerp(facade_b, (i as f64 + 0.5) / 3.0).to_array(),
                span: 115.0,
                clear_height: 12.0,
            })
            .collect()
    }
}

/// One funnel's drainage controls in [`AIRPORT_DRAINAGE`]: its foot offset (m, x >= 0)
/// and its foot-hoop rest factor (the foot band 0.7 of the height).
struct Controls {
    offset: [f64; 2],
    rest_factor: f64,
}

impl Controls {
    /// The controls of the funnel at `c` (the table's at |x|, mirrored where x < 0).
    fn of(&self, f: &Funnel, c: DVec2) -> Drainage {
        Drainage {
            foot_offset: [self.offset[0] * c.x.signum(), self.offset[1]],
            foot_hoops: Some(FootHoops { below: 0.7 * f.height, rest_factor: self.rest_factor }),
        }
    }
}

/// The row of [`AIRPORT_DRAINAGE`] of the funnel centred at `c` (the table's at |x|).
fn drainage_row(c: DVec2) -> Option<&'static ([f64; 2], Controls, Controls)> {
    AIRPORT_DRAINAGE.iter().find(|d| DVec2::from(d.0).distance(c.with_x(c.x.abs())) < 0.01)
}

const fn ctl(offset: [f64; 2], rest_factor: f64) -> Controls {
    Controls { offset, rest_factor }
}

/// The airport's drainage controls for the funnels at x >= 0 (centre; on the 33 m plan;
/// on the 22 m plan of [`airport_paper`]'s full model), rounded to the millimetre, as
/// `spaceframe drain --level full --target 0.005` finds them on each plan. On the 33 m plan
/// from none in six rounds (largest lean 5.91 -> 0.003 degrees, overhang 782 -> 0 m^2),
/// then again from the last after each change of the plan (the levels evened out, the hoop
/// rings an equilateral triangle's height apart, the outline at 0.70 of the coarse edge:
/// four, three and five rounds); the rest factors are the larger of that search's and of
/// `drain --level review` from its result, one step more at (407, -235). On the 22 m plan
/// from the 33 m plan's (largest lean 4.64 degrees and 320 m^2 overhanging; five rounds,
/// 0.001 and none): a funnel leans by how its plan's grid meets its rim, so the 22 m
/// plan's controls lean the 33 m review model's funnels by up to 4.9 degrees.
const AIRPORT_DRAINAGE: [([f64; 2], Controls, Controls); 12] = [
    ([0.000, 0.000], ctl([0.000, -1.733], 1.08), ctl([0.000, 0.209], 1.10)),
    ([155.000, 179.000], ctl([0.086, -0.082], 1.04), ctl([-1.352, 1.088], 1.14)),
    ([97.000, 91.000], ctl([-0.166, 0.747], 1.06), ctl([0.171, -0.338], 1.12)),
    ([0.000, 84.000], ctl([0.000, 0.208], 1.08), ctl([0.000, -0.625], 1.14)),
    ([0.000, 206.000], ctl([0.000, 0.976], 1.04), ctl([0.000, 0.828], 1.14)),
    ([297.047, 171.500], ctl([-0.417, 0.589], 1.06), ctl([0.818, 0.473], 1.12)),
    ([450.333, 260.000], ctl([-0.126, -0.332], 1.08), ctl([-0.298, -0.582], 1.10)),
    ([562.917, 325.000], ctl([-1.769, 0.101], 1.10), ctl([0.087, -0.220], 1.12)),
    ([112.583, -65.000], ctl([0.574, 0.575], 1.08), ctl([-0.952, -0.107], 1.12)),
    ([259.808, -150.000], ctl([0.387, 0.754], 1.06), ctl([0.439, -0.615], 1.10)),
    ([407.032, -235.000], ctl([0.333, -0.727], 1.10), ctl([-0.041, -0.252], 1.10)),
    ([554.256, -320.000], ctl([0.186, 0.338], 1.10), ctl([-0.511, 0.492], 1.12)),
];

/// The default scenario: an X-shaped terminal about 1.6 km tip to tip with four piers,
/// 21 funnels (one at the crossing, six in the landside hall, three or four along each
/// pier), a landside facade with three entry arches of 115 m between the northern piers,
/// 46 gates on the piers' sides and geodesic end caps at the four tips. As in the paper, the
/// arches lead into the canopy over the road, "a 100 m span canopy": here the hall's
/// landside bay, 74 to 101 m from the centres of the hall's last funnels to the arches and
/// one surface with the rest of the roof (the road's clear height is a clearance).
pub fn airport() -> Scenario {
    let g = AirportPlan::new();
    let (outline, end_caps) = g.outline();
    let (funnels, ridges, gates, arches) = (g.funnels(), g.ridges(), g.gates(), g.arches());
    let perimeter = Perimeter {
        width: 14.0,
        ground_angle_deg: 80.0,
        floor_plates: vec![6.3, 12.3],
        end_caps,
        // 20 m and wider leave a level shelf with puddles of 2 to 4 mm at the four tips
        // (the end caps' steep spheres against a flat roof); 16 to 19 m drain, and 19 m
        // kinks least there (19.1 degrees at the crease one row inside the cap's top).
        blend_width: 19.0,
    };
    let p1 = tangent_p1(&perimeter, 18.0, 0.0, 40.0);
    Scenario {
        version: VERSION,
        name: "airport: X-shaped terminal, 4 piers, 21 funnels, 46 gates".into(),
        outline,
        funnels,
        ridges,
        gates,
        arches,
        perimeter,
        bridge: Bridge { length: 14.0, width: 6.0, height: 4.5, floor: 6.3, cladding_offset: 0.4 },
        // The canopy over the road is the hall's landside bay (the arches lead into it).
        canopies: vec![],
        // The road's clear height under the canopy, and a services zone in the hall.
        clearances: vec![
            Clearance {
                name: "road under the canopy".into(),
                region: PlanRegion::Polygon {
                    points: vec![[-250.0, 240.0], [250.0, 240.0], [250.0, 270.0], [-250.0, 270.0]],
                },
                min_height: Some(5.5),
                max_height: None,
            },
            Clearance {
                name: "hall services zone".into(),
                region: PlanRegion::Circle { centre: [-50.0, 130.0], radius: 20.0 },
                min_height: Some(20.0),
                max_height: None,
            },
        ],
        shape: Shape {
            z_p: BezierShape { p: [18.0, p1, 30.0, 30.0], d_min: 0.0, d_max: 40.0 },
            z_f: BezierShape { p: [1.0, 1.0, 0.0, 0.0], d_min: 0.0, d_max: 45.0 },
            ridge_d_min: 0.0,
            ridge_d_max: 20.0,
            ridge_z_max_x: -2.5,
            ridge_z_max_y: -4.0,
        },
        loads: Loads { gravity: 1000.0, side_pressure: 1500.0, side_band: 20.0, patches: vec![] },
        topology: airport_topology(),
        relax: RelaxSettings {
            stiffness: 1.0e6,
            rest_factor: 0.9,
            max_iterations: 20_000,
            relative_tolerance: 1e-4,
        },
        smooth: SmoothStage { method: Method::Odt, iterations: 5, gamma: 0.5 },
        frame: DepthRule { min: 2.0, max: 4.5, span_ratio: 25.0 },
        sections: crate::frame::Sections::default(),
        // Mirror-symmetric about x = 0 (the landside axis).
        symmetry: Some(MirrorAxis { point: [0.0, 0.0], direction: [0.0, 1.0] }),
    }
}

/// The airport's plan resolutions and outline sampling.
fn airport_topology() -> TopologySettings {
    TopologySettings {
        coarse_edge: 33.0,
        review_coarse_edge: None,
        review_level: 1,
        full_level: 3,
        kind: crate::topology::ptq::PlanKind::Ptq,
        // Closer than the plan's interior settles (25.2 m): sides' panels near equilateral,
        // fewer odd nodes at the bridges (954 against 1,312 at 1.0). Cladding from 60
        // degrees (full level, levels evened out): 4.62 at 0.68, 4.41 at 0.70, 4.59 at
        // 0.72, 5.08 at 0.75, 4.92 at 0.80 (sides 3.1, 3.0, 4.4, 5.4, 6.7).
        outline_spacing: 0.70,
    }
}

/// The named scenarios the command line's `init` and the studio's scenario list offer:
/// the default first.
pub const NAMED: [&str; 3] = ["airport", "paper", "small"];

/// The scenario called `which` (one of [`NAMED`]).
pub fn named(which: &str) -> Option<Scenario> {
    match which {
        "airport" => Some(airport()),
        "paper" => Some(airport_paper()),
        "small" => Some(small()),
        _ => None,
    }
}

/// The airport at the paper's "around 3/4 million bars": its full model two PTQ levels of
/// a 22 m plan (736,932 bars), its review model the default's own (33 m refined once,
/// 97,860 bars), each with the drainage controls searched on its plan (the review model's
/// are [`Funnel::review`]). Its cladding's 99th-percentile dihedral is 10.2 degrees
/// against the default's 7.5: with the plan edge 5.5 m instead of 4.1 the funnels' hoops
/// and the bridges' sections turn by more a facet (README, "The paper's bar count").
pub fn airport_paper() -> Scenario {
    let mut sc = airport();
    sc.name = sc.name.replacen("airport", "airport at the paper's bar count", 1);
    sc.topology.coarse_edge = 22.0;
    sc.topology.full_level = 2;
    sc.topology.review_coarse_edge = Some(33.0);
    for f in &mut sc.funnels {
        let c = DVec2::from(f.centre);
        if let Some((_, review, full)) = drainage_row(c) {
            f.review = Some(review.of(f, c));
            *f = f.with_drainage(full.of(f, c));
        }
    }
    sc
}
