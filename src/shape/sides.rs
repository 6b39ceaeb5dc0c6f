//! Step 2: the standardised sides M_s (paper, "Standardised Perimeter Geometry").
//!
//! The plan outline is the setting-out (straight segments and arcs). A circular profile arc
//! in the vertical plane normal to the outline, from the interface (height H = z_p's P0)
//! out and down to the ground line (plan distance `width`, meeting the ground at
//! `ground_angle_deg`), is swept along it: along an arc of the outline this gives a torus
//! patch, along a straight segment a cylinder. Panel rows lie exactly at the floor plates
//! (+6.30, +12.30) and the ground, with rows in between spaced evenly along the profile, so
//! panels repeat along each swept segment. End-cap segments (the pier tips) are spherical
//! instead (geodesic-dome caps): the sphere centred on the tip arc's axis through the
//! interface circle and the ground circle, which joins the two sides of a pier into one
//! strip. The top row is a copy of the roof's interface nodes (same positions, same
//! order), so stitching welds it exactly.

use std::collections::HashSet;

use glam::{DVec2, DVec3};

use super::staggered_strip;
use crate::geom::det;
use crate::mesh::{MeshError, VertexId};
use crate::scenario::{Arch, Perimeter};
use crate::topology::outline::Boundary;
use crate::topology::Surface;

/// An entry arch set out on a straight segment of the outline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ArchFrame {
    /// Its centre on the outline.
    pub centre: DVec2,
    /// Unit tangent of the segment.
    pub tangent: DVec2,
    /// Half the span, m.
    pub half_span: f64,
    /// Clear height at the crown, m.
    pub clear_height: f64,
    /// The outline segment it lies on.
    pub segment: usize,
}

impl ArchFrame {
    /// Sets out `a` on `boundary`: its centre moved onto the outline, which must be a
    /// straight segment holding the whole span at least `margin` from either end.
    pub fn new(a: &Arch, boundary: &Boundary, margin: f64) -> Result<Self, String> {
        let (d, g) = boundary.closest(DVec2::from(a.centre));
        if d > 0.5 {
            return Err(format!(
                "centre ({}, {}) is {d:.2} m off the perimeter (at most 0.5 m)",
                a.centre[0], a.centre[1]
            ));
        }
        let segment = (g.floor() as usize) % boundary.segment_count();
        if boundary.arc(segment).is_some() {
            return Err(format!(
                "centre lies on outline segment {segment}, an arc; arches need a straight one"
            ));
        }
        let (p, q) = (boundary.point(segment, 0.0), boundary.point(segment, 1.0));
        let tangent = (q - p).normalize();
        let centre = boundary.point_at(g);
        let half_span = 0.5 * a.span;
        let (s0, s1) =
            ((centre - p).dot(tangent) - half_span, (q - centre).dot(tangent) - half_span);
        if s0.min(s1) < margin {
            return Err(format!(
                "span {} m does not fit on its side: it must keep {margin} m from \
                the segment's ends",
                a.span
            ));
        }
        Ok(Self { centre, tangent, half_span, clear_height: a.clear_height, segment })
    }
    /// Position along the span (0 at the centre) of a plan point on the outline near the
    /// arch, if it lies within the span.
    pub fn along(&self, q: DVec2) -> Option<f64> {
        let r = q - self.centre;
        let w = r.dot(self.tangent);
        (r.perp_dot(self.tangent).abs() < 0.5 && w.abs() < self.half_span).then_some(w)
    }
    /// Height of the opening's edge at plan point `q` (0 outside the span): the parabola
    /// h (1 - (w / half)^2).
    pub fn ground(&self, q: DVec2) -> f64 {
        self.along(q).map_or(0.0, |w| {
            let t = w / self.half_span;
            self.clear_height * (1.0 - t * t)
        })
    }
}

/// The largest arch ground height at `q` over `arches`.
pub fn arch_ground(arches: &[ArchFrame], q: DVec2) -> f64 {
    arches.iter().map(|a| a.ground(q)).fold(0.0, f64::max)
}

/// How many of a cap run's arcs the blend from the swept profile into the cap's sphere
/// takes at each end of the run (the default's tips are two quarter arcs: 0.4 is 36 degrees).
pub const CAP_BLEND_SEGMENTS: f64 = 0.4;

/// The profile circle in (u, z), u the outward plan distance from the interface.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Profile {
    /// Centre u.
    pub cu: f64,
    /// Centre z.
    pub cz: f64,
    /// Radius.
    pub r: f64,
}

impl Profile {
    /// The arc from (0, top) to (width, 0) meeting the ground at `angle` (radians):
    /// centre G + R n with n = (-sin a, -cos a), R = |T - G|^2 / (2 n . (T - G)).
    pub fn new(width: f64, top: f64, angle: f64) -> Self {
        let (g, t) = (DVec2::new(width, 0.0), DVec2::new(0.0, top));
        let n = DVec2::new(-det::sin(angle), -det::cos(angle));
        let r = (t - g).length_squared() / (2.0 * n.dot(t - g));
        let c = g + n * r;
        Self { cu: c.x, cz: c.y, r }
    }
    /// The slope |dz/du| of the profile at the interface (u = 0, z = top): the slope the
    /// roof must start with for tangent continuity (z_p's P1 = P0 + slope (d_max - d_min) / 3).
    pub fn top_slope(&self, top: f64) -> f64 {
        -self.cu / (top - self.cz)
    }
    /// Outward distance at height z.
    pub fn u(&self, z: f64) -> f64 {
        self.cu + (self.r * self.r - (z - self.cz) * (z - self.cz)).max(0.0).sqrt()
    }
    /// Angle parameter at height z (for even spacing along the arc).
    pub fn psi(&self, z: f64) -> f64 {
        libm::asin(((z - self.cz) / self.r).clamp(-1.0, 1.0))
    }
    /// Height at angle psi.
    pub fn z(&self, psi: f64) -> f64 {
        self.cz + self.r * det::sin(psi)
    }
}

/// M_s with what the later steps need.
#[derive(Clone, Debug, PartialEq)]
pub struct Sides {
    /// The side strip.
    pub surface: Surface,
    /// Row heights from the interface (row 0) down to the ground.
    pub rows_z: Vec<f64>,
    /// Nodes per row.
    pub columns: usize,
    /// The profile of the swept sides.
    pub profile: Profile,
    /// Number of distinct panel (triangle) shapes at 5 mm.
    pub distinct_panels: usize,
    /// Panels in total.
    pub panels: usize,
    /// Side vertices of the ground row.
    pub ground: Vec<VertexId>,
    /// Which interface columns lie on end caps.
    pub cap_columns: Vec<bool>,
    /// Per column, the downhill slope |dz/du| of the sides at the interface (u the outward
    /// plan distance): the profile's on swept columns, the sphere's rho / (top - z0) on
    /// caps, and on blended columns the slope of the lerp (du/dz blends linearly).
    pub top_slope: Vec<f64>,
    /// Per node: whether an arch lifted it off its row height (its panel row then does not
    /// lie on a floor plate).
    pub lifted: Vec<bool>,
}

/// What step 2 reads of the scenario: the perimeter, the entry arches and the interface
/// height H (z_p's P0, the top of the sides).
#[derive(Clone, Copy, Debug)]
pub struct SidesSpec<'a> {
    /// The sides' profile, floor plates and end caps.
    pub perimeter: &'a Perimeter,
    /// The entry arches cut into the sides.
    pub arches: &'a [Arch],
    /// The interface height, m.
    pub top: f64,
}

/// Builds M_s along the roof's interface loop `interface` (positions `x`, in the roof's
/// outside order, see `shape::outside_order`), whose outline parameters are `params`.
pub fn sides(
    spec: SidesSpec,
    boundary: &Boundary,
    x: &[DVec3],
    interface: &[VertexId],
    params: &[Option<f64>],
    edge: f64,
) -> Result<Sides, MeshError> {
    let (p, top) = (spec.perimeter, spec.top);
    let profile = Profile::new(p.width, top, p.ground_angle_deg.to_radians());
    let rows_z = row_heights(&profile, p, top, edge);
    let pts: Vec<DVec2> = interface.iter().map(|v| x[v.index()].truncate()).collect();
    let (cap_columns, caps) = cap_sites(p, boundary, interface, params);
    let layout = Layout {
        profile,
        top,
        width: p.width,
        plate: p.floor_plates.iter().copied().fold(0.0, f64::max),
        normals: outward_normals(&pts),
        heights: interface.iter().map(|v| x[v.index()].z).collect(),
        arches: spec.arches.iter().filter_map(|a| ArchFrame::new(a, boundary, 0.0).ok()).collect(),
        pts,
        caps,
    };
    let (mut positions, lifted, rows) = layout.rows(&rows_z, x, interface);
    layout.place_springings(&rows, &mut positions);
    let tris = staggered_strip(&rows);
    let ground = rows
        .last()
        .expect("at least two rows")
        .iter()
        .map(|i| VertexId::new(*i as usize))
        .collect();
    let surface = Surface::new(positions, &tris)?;
    Ok(Sides {
        lifted,
        top_slope: layout.top_slopes(),
        distinct_panels: distinct_panels(&surface, &tris),
        panels: tris.len(),
        surface,
        rows_z,
        columns: interface.len(),
        profile,
        ground,
        cap_columns,
    })
}

/// Row heights: bands between the interface, the floor plates and the ground, each split
/// evenly along the profile arc into rows about 0.7 edge apart.
fn row_heights(profile: &Profile, p: &Perimeter, top: f64, edge: f64) -> Vec<f64> {
    let mut levels = vec![top];
    levels.extend(p.floor_plates.iter().rev());
    levels.push(0.0);
    let mut rows_z = vec![top];
    for w in levels.windows(2) {
        let (psi0, psi1) = (profile.psi(w[0]), profile.psi(w[1]));
        let len = profile.r * (psi0 - psi1).abs();
        let m = ((len / (0.7 * edge)).round() as usize).max(1);
        for k in 1..=m {
            rows_z.push(if k == m {
                w[1]
            } else {
                profile.z(psi0 + (psi1 - psi0) * k as f64 / m as f64)
            });
        }
    }
    rows_z
}

/// Outward normals of a closed plan loop: perpendicular to the neighbours' chord, pointing
/// away from the interior (the loop runs clockwise in outside order when the outline is
/// CCW).
fn outward_normals(pts: &[DVec2]) -> Vec<DVec2> {
    let n = pts.len();
    let cw = super::signed_area(pts) < 0.0;
    (0..n)
        .map(|i| {
            let t = (pts[(i + 1) % n] - pts[(i + n - 1) % n]).normalize();
            if cw {
                t.perp()
            } else {
                -t.perp()
            }
        })
        .collect()
}

/// Which interface columns lie on end caps, and for those the cap sphere's plan centre (on
/// the tip arc's axis) with the blend weight into it (see [`cap_weight`]).
#[allow(clippy::type_complexity)]
fn cap_sites(
    p: &Perimeter,
    boundary: &Boundary,
    interface: &[VertexId],
    params: &[Option<f64>],
) -> (Vec<bool>, Vec<Option<(DVec2, f64)>>) {
    let segments = boundary.segment_count();
    let seg_of = |g: f64| (g.floor() as usize) % segments;
    let on_cap = |g: f64| {
        p.end_caps.contains(&seg_of(g))
            || (g.fract() == 0.0 && p.end_caps.contains(&seg_of(g + segments as f64 - 1.0)))
    };
    let cap_columns: Vec<bool> =
        interface.iter().map(|v| params[v.index()].is_some_and(on_cap)).collect();
    // The cap sphere's centre: the plan centre of the tip arc.
    let cap_centre = |g: f64| {
        let s = seg_of(g) as f64;
        let (a, b, c) =
            (boundary.point_at(s), boundary.point_at(s + 0.5), boundary.point_at(s + 1.0));
        crate::geom::circumcentre(a.extend(0.0), b.extend(0.0), c.extend(0.0)).map(|o| o.truncate())
    };
    let caps = interface
        .iter()
        .zip(&cap_columns)
        .map(|(v, &cap)| {
            let g = params[v.index()].filter(|_| cap)?;
            // A column where a cap run ends lies at t = 1 of the run's last arc.
            let (seg, t) = if g.fract() == 0.0 && !p.end_caps.contains(&seg_of(g)) {
                (g - 1.0, 1.0)
            } else {
                (g.floor(), g.fract())
            };
            cap_centre(seg).map(|o| (o, cap_weight(&p.end_caps, segments, seg as isize, t)))
        })
        .collect();
    (cap_columns, caps)
}

/// The cap's sphere and the swept profile meet the interface and the ground at the same
/// lines but differ in between, so a cap starting abruptly folds the sides (37 degrees at
/// full level). The cap is blended in: position = lerp(swept, sphere, w) with w a smoothstep
/// of the arc distance from where the cap run starts or ends, over [`CAP_BLEND_SEGMENTS`] of
/// its arcs. `t` in [0, 1] along segment `s` of `segments`.
fn cap_weight(end_caps: &[usize], segments: usize, s: isize, t: f64) -> f64 {
    let is_cap = |s: isize| end_caps.contains(&(s.rem_euclid(segments as isize) as usize));
    let run = |step: isize| {
        let mut k = 1;
        while is_cap(s + step * k) && k < segments as isize {
            k += 1;
        }
        (k - 1) as f64
    };
    let (before, after) = (t + run(-1), 1.0 - t + run(1));
    let x = (before.min(after) / CAP_BLEND_SEGMENTS).clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// Panel repetition: the number of distinct triangles keyed by their sorted edge lengths
/// at 5 mm.
fn distinct_panels(surface: &Surface, tris: &[[u32; 3]]) -> usize {
    let mut shapes = HashSet::new();
    for t in tris {
        let [a, b, c] = t.map(|i| surface.positions[i as usize]);
        let mut l =
            [a.distance(b), b.distance(c), c.distance(a)].map(|v| (v / 0.005).round() as i64);
        l.sort_unstable();
        shapes.insert(l);
    }
    shapes.len()
}

/// Where the side nodes stand, per interface column: its plan point, outward normal, cap
/// (sphere centre and blend weight) and interface height.
struct Layout {
    profile: Profile,
    top: f64,
    width: f64,
    /// The highest floor plate.
    plate: f64,
    pts: Vec<DVec2>,
    normals: Vec<DVec2>,
    caps: Vec<Option<(DVec2, f64)>>,
    heights: Vec<f64>,
    arches: Vec<ArchFrame>,
}

impl Layout {
    /// Where row r's node j stands: its plan point, outward normal and cap (odd rows sit
    /// half-way between columns j and j + 1).
    fn site(&self, r: usize, j: usize) -> (DVec2, DVec2, Option<(DVec2, f64)>) {
        if r % 2 == 0 {
            return (self.pts[j], self.normals[j], self.caps[j]);
        }
        let j1 = (j + 1) % self.pts.len();
        let cap = match (self.caps[j], self.caps[j1]) {
            (Some((o, a)), Some((_, b))) => Some((o, 0.5 * (a + b))),
            _ => None,
        };
        (0.5 * (self.pts[j] + self.pts[j1]), (self.normals[j] + self.normals[j1]).normalize(), cap)
    }

    /// The interface's own height at a site (funnels' z_f can dip it below P0).
    fn top_at(&self, r: usize, j: usize) -> f64 {
        let h = |j: usize| self.heights[j % self.heights.len()];
        if r % 2 == 0 {
            h(j)
        } else {
            0.5 * (h(j) + h(j + 1))
        }
    }

    /// Over an arch the rows between the interface and the ground are spread between the
    /// interface and the opening's edge (same side surface, the ground row lifted).
    fn lift(&self, q: DVec2, z: f64, top_here: f64) -> f64 {
        let zg = arch_ground(&self.arches, q);
        if zg > 0.0 {
            zg + z * (top_here - zg) / self.top
        } else {
            z
        }
    }

    /// The profile is set out from P0 (`top`), but the interface's own height can sit lower
    /// (z_f dips it near a funnel): the outward offset is looked up at the height shifted by
    /// that dip, the shift fading to nothing at the highest floor plate, so the interface
    /// node lies on the profile and the rows below it keep their spacing (over an arch the
    /// rows are squeezed under it and the dip would kink the first one).
    fn lookup(&self, z: f64, top_here: f64) -> f64 {
        if top_here >= self.top || z <= self.plate || top_here <= self.plate {
            z
        } else {
            z + (self.top - top_here) * (z - self.plate) / (top_here - self.plate)
        }
    }

    /// The node at height `z` over plan point `q` (outward normal `nrm`): on the swept
    /// profile, lerped into the cap's sphere (centre on the tip arc's axis at height z0,
    /// through the interface circle of radius rho at `top` and the ground circle of radius
    /// rho + width) by the cap's weight.
    fn place(
        &self,
        q: DVec2,
        nrm: DVec2,
        cap: Option<(DVec2, f64)>,
        z: f64,
        top_here: f64,
    ) -> DVec3 {
        let swept = (q + nrm * self.profile.u(self.lookup(z, top_here))).extend(z);
        let Some((o, w)) = cap else { return swept };
        let (rho, width) = (q.distance(o), self.width);
        let z0 = self.cap_z0(rho);
        let rs2 = (rho + width) * (rho + width) + z0 * z0;
        let r = (rs2 - (z - z0) * (z - z0)).max(0.0).sqrt();
        swept.lerp((o + (q - o).normalize() * r).extend(z), w)
    }

    /// The height of a cap sphere's centre whose interface circle has radius `rho`.
    fn cap_z0(&self, rho: f64) -> f64 {
        let (top, width) = (self.top, self.width);
        (top * top - 2.0 * rho * width - width * width) / (2.0 * top)
    }

    /// Every row's nodes (row 0 the interface's own, the others placed): positions, whether
    /// an arch lifted each, and each row's node indices.
    #[allow(clippy::type_complexity)]
    fn rows(
        &self,
        rows_z: &[f64],
        x: &[DVec3],
        interface: &[VertexId],
    ) -> (Vec<DVec3>, Vec<bool>, Vec<Vec<u32>>) {
        let n = interface.len();
        let (mut positions, mut lifted, mut rows) = (Vec::new(), Vec::new(), Vec::new());
        for (r, &z) in rows_z.iter().enumerate() {
            let mut row = Vec::with_capacity(n);
            for j in 0..n {
                let (q, nrm, cap) = self.site(r, j);
                lifted.push(r > 0 && arch_ground(&self.arches, q) > 0.0);
                let pos = if r == 0 {
                    x[interface[j].index()]
                } else {
                    let top_here = self.top_at(r, j);
                    self.place(q, nrm, cap, self.lift(q, z, top_here), top_here)
                };
                row.push(positions.len() as u32);
                positions.push(pos);
            }
            rows.push(row);
        }
        (positions, lifted, rows)
    }

    /// The springings: the ground node nearest each end of a span moves onto it, so the
    /// opening is exactly the span wide.
    fn place_springings(&self, rows: &[Vec<u32>], positions: &mut [DVec3]) {
        let last = rows.len() - 1;
        for a in &self.arches {
            for end in [-a.half_span, a.half_span] {
                let at = a.centre + a.tangent * end;
                let near = (0..self.pts.len())
                    .map(|j| (self.site(last, j).0.distance(at), j))
                    .min_by(|p, q| p.0.total_cmp(&q.0));
                if let Some((_, j)) = near {
                    let nrm = self.site(last, j).1;
                    positions[rows[last][j] as usize] = self.place(at, nrm, None, 0.0, self.top);
                }
            }
        }
    }

    /// Per column, the sides' downhill slope at the interface (see [`Sides::top_slope`]).
    fn top_slopes(&self) -> Vec<f64> {
        let swept = self.profile.top_slope(self.top);
        (0..self.pts.len())
            .map(|j| match self.caps[j] {
                None => swept,
                Some((o, w)) => {
                    let rho = self.pts[j].distance(o);
                    1.0 / ((1.0 - w) / swept + w * (self.top - self.cap_z0(rho)) / rho)
                }
            })
            .collect()
    }
}
