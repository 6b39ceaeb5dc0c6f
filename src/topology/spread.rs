//! The coarse plan's free points spread by bar forces before PTQ (Persson and Strang 2004,
//! "A simple mesh generator in MATLAB", DistMesh): every bar of the constrained Delaunay
//! triangulation pushes its ends apart while it is shorter than [`FORCE_SCALE`] times the
//! bars' root-mean-square length, and the points are retriangulated whenever one has moved
//! [`RETRIANGULATE`] coarse edges since the last triangulation.
//!
//! PTQ copies every coarse triangle's shape into its 4^k children, so this is where the
//! fine grid's angles are set. The lattice seeds and the refinement's Steiner points, only
//! smoothed with their connectivity kept ([`super::even`]), leave the airport's coarse plan
//! 11.2 degrees from equilateral on average; spread and retriangulated first, 7.9.
//!
//! Points on the constraints (outline, rims) stay; points on a mirror axis slide along it;
//! a free point never comes nearer than [`CLEARANCE`] coarse edges to a constraint it does
//! not lie on, so the triangulation keeps every point inside the plan.

use glam::DVec2;
use spade::Triangulation;

use super::ptq::{insert, refine, Cdt, TopologyError};
use crate::geom::closest_on_segment;

/// Sweeps of the bar forces (fewer leave the plan's angles worse: 50 give 8.4 degrees on
/// the airport, 100 give 7.9, 200 give 7.8).
pub const SWEEPS: usize = 100;

/// A bar pushes while shorter than this multiple of the bars' rms length (DistMesh's
/// `Fscale`; 1.1 and 1.3 were worse on the airport).
pub const FORCE_SCALE: f64 = 1.2;

/// The step: the force times this (DistMesh's `deltat`).
pub const STEP: f64 = 0.2;

/// Retriangulate once a point has moved this many coarse edges since the last time (0.1
/// gives the same angles on the airport with twice the triangulations).
pub const RETRIANGULATE: f64 = 0.2;

/// The longest step of a point in one sweep, in coarse edges.
pub const MAX_STEP: f64 = 0.1;

/// How far around a point the constraints it might come near are looked for, in coarse
/// edges (looked for again once a point has moved NEAR - CLEARANCE - MAX_STEP).
const NEAR: f64 = 2.0;

/// The least distance of a moving point from a constraint it does not lie on, in coarse
/// edges.
pub const CLEARANCE: f64 = 0.2;

/// How a point may move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Move {
    /// Not at all (outline and rim samples, and points no triangle uses).
    Fixed,
    /// In the plane.
    Free,
    /// Along this unit direction only (a mirror axis).
    Along(DVec2),
}

/// Spreads `points` (plan, coarse edge `h`) inside the region the closed `constraints`
/// bound, each as its [`Move`] allows; returns the final constrained Delaunay triangles
/// (counter-clockwise, indices into `points`, inner faces only).
pub fn spread(
    points: &mut [DVec2],
    constraints: &[[usize; 2]],
    moves: &[Move],
    h: f64,
) -> Result<Vec<[usize; 3]>, TopologyError> {
    let mut tris = delaunay(points, constraints)?;
    let mut bars = bars_of(&tris);
    let mut near = nearby_constraints(points, constraints, h);
    let (mut at_triangulation, mut at_near) = (points.to_vec(), points.to_vec());
    let mut force = vec![DVec2::ZERO; points.len()];
    for _ in 0..SWEEPS {
        bar_forces(points, &bars, &mut force);
        for (v, f) in force.iter().enumerate() {
            let step = match moves[v] {
                Move::Fixed => continue,
                Move::Free => STEP * *f,
                Move::Along(d) => STEP * f.dot(d) * d,
            };
            let step = step.clamp_length_max(MAX_STEP * h);
            let q = points[v] + step;
            let clear = near[v].iter().all(|&c| {
                let [a, b] = constraints[c];
                a == v || b == v || segment_distance(q, points[a], points[b]) >= CLEARANCE * h
            });
            if clear {
                points[v] = q;
            }
        }
        if largest_move(points, &at_triangulation) > RETRIANGULATE * h {
            tris = delaunay(points, constraints)?;
            bars = bars_of(&tris);
            at_triangulation.copy_from_slice(points);
        }
        // `near` holds what lies within NEAR of each point; while no point has moved
        // NEAR - CLEARANCE since, it holds every constraint a point could come too close to.
        if largest_move(points, &at_near) > (NEAR - CLEARANCE - MAX_STEP) * h {
            near = nearby_constraints(points, constraints, h);
            at_near.copy_from_slice(points);
        }
    }
    delaunay(points, constraints)
}

/// [`spread`] on a plan surface (z = 0): its boundary edges are the constraints and stay,
/// its inner vertices are free; the surface keeps its vertices (and their order) and gets
/// the new triangles.
pub fn spread_surface(s: &mut super::Surface, h: f64) -> Result<(), TopologyError> {
    let m = &s.mesh;
    let constraints: Vec<[usize; 2]> = m
        .edges()
        .filter(|e| m.is_boundary_edge(*e))
        .map(|e| m.edge_vertices(e).map(|v| v.index()))
        .collect();
    let moves: Vec<Move> = m
        .vertices()
        .map(|v| if m.is_boundary_vertex(v) { Move::Fixed } else { Move::Free })
        .collect();
    let mut points: Vec<DVec2> = s.positions.iter().map(|p| p.truncate()).collect();
    let tris = spread(&mut points, &constraints, &moves, h)?;
    let tris: Vec<[u32; 3]> = tris.iter().map(|t| t.map(|v| v as u32)).collect();
    let positions = points.iter().map(|p| p.extend(0.0)).collect();
    *s = super::Surface::new(positions, &tris)
        .map_err(|e| TopologyError::Triangulation(format!("the spread plan: {e}")))?;
    Ok(())
}

/// The largest distance between a point and its position in `then`.
fn largest_move(points: &[DVec2], then: &[DVec2]) -> f64 {
    points.iter().zip(then).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max)
}

/// Each bar pushes its ends apart by (FORCE_SCALE rms - length) while positive.
fn bar_forces(points: &[DVec2], bars: &[[usize; 2]], force: &mut [DVec2]) {
    let squares: f64 = bars.iter().map(|[a, b]| points[*a].distance_squared(points[*b])).sum();
    let rest = FORCE_SCALE * (squares / bars.len().max(1) as f64).sqrt();
    force.iter_mut().for_each(|f| *f = DVec2::ZERO);
    for [a, b] in bars {
        let d = points[*a] - points[*b];
        let l = d.length();
        if l > 0.0 && l < rest {
            let f = (rest - l) / l * d;
            force[*a] += f;
            force[*b] -= f;
        }
    }
}

/// The triangles' edges, each once, sorted.
fn bars_of(tris: &[[usize; 3]]) -> Vec<[usize; 2]> {
    let mut bars: Vec<[usize; 2]> = tris
        .iter()
        .flat_map(|t| (0..3).map(move |i| [t[i].min(t[(i + 1) % 3]), t[i].max(t[(i + 1) % 3])]))
        .collect();
    bars.sort_unstable();
    bars.dedup();
    bars
}

/// For every point, the constraints within [`NEAR`] coarse edges of it.
fn nearby_constraints(points: &[DVec2], constraints: &[[usize; 2]], h: f64) -> Vec<Vec<usize>> {
    points
        .iter()
        .map(|p| {
            let close = |c: &usize| {
                let [a, b] = constraints[*c];
                segment_distance(*p, points[a], points[b]) < NEAR * h
            };
            (0..constraints.len()).filter(close).collect()
        })
        .collect()
}

/// The distance from `p` to the segment `a`-`b` ([`closest_on_segment`] in the plane).
fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let p = p.extend(0.0);
    closest_on_segment(p, a.extend(0.0), b.extend(0.0)).distance(p)
}

/// The constrained Delaunay triangulation of `points` with `constraints`, the faces the
/// closed constraint loops enclose (spade counts constraint crossings, so holes bounded by
/// constraint loops are left out like the outside).
pub fn delaunay(
    points: &[DVec2],
    constraints: &[[usize; 2]],
) -> Result<Vec<[usize; 3]>, TopologyError> {
    let mut cdt = Cdt::new();
    let handles: Vec<_> = points.iter().map(|p| insert(&mut cdt, *p)).collect::<Result<_, _>>()?;
    let mut ours = vec![usize::MAX; cdt.num_vertices()];
    for (i, hd) in handles.iter().enumerate() {
        if ours[hd.index()] != usize::MAX {
            return Err(TopologyError::Triangulation(format!("plan point {i} is a duplicate")));
        }
        ours[hd.index()] = i;
    }
    for [a, b] in constraints {
        let (ha, hb) = (handles[*a], handles[*b]);
        if !cdt.can_add_constraint(ha, hb) {
            return Err(TopologyError::Triangulation(format!(
                "the plan's constraint {a}-{b} crosses another"
            )));
        }
        cdt.add_constraint(ha, hb);
    }
    // No refinement, only the outside and the holes found.
    let outer = refine(&mut cdt, 0.0, None);
    Ok(cdt
        .inner_faces()
        .filter(|f| !outer.contains(&f.fix().index()))
        .map(|f| f.vertices().map(|v| ours[v.fix().index()]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square of side 10 with its boundary sampled every 1 (fixed) and a jittered grid of
    /// free points inside.
    fn square() -> (Vec<DVec2>, Vec<[usize; 2]>, Vec<Move>) {
        let mut points = Vec::new();
        for i in 0..40 {
            let t = (i % 10) as f64;
            let p = match i / 10 {
                0 => DVec2::new(t, 0.0),
                1 => DVec2::new(10.0, t),
                2 => DVec2::new(10.0 - t, 10.0),
                _ => DVec2::new(0.0, 10.0 - t),
            };
            points.push(p);
        }
        let constraints = (0..40).map(|i| [i, (i + 1) % 40]).collect();
        let mut moves = vec![Move::Fixed; 40];
        for k in 0..81 {
            let (i, j) = ((k / 9) as f64, (k % 9) as f64);
            let jitter =
                DVec2::new(((k * 7919) % 13) as f64 / 13.0, ((k * 104_729) % 11) as f64 / 11.0);
            points.push(DVec2::new(1.0 + i, 1.0 + j) + 0.4 * (jitter - 0.5));
            moves.push(Move::Free);
        }
        (points, constraints, moves)
    }

    fn deviation(points: &[DVec2], tris: &[[usize; 3]]) -> f64 {
        let mut sum = 0.0;
        for t in tris {
            let q = t.map(|v| points[v]);
            for i in 0..3 {
                let (o, u, w) = (q[i], q[(i + 1) % 3], q[(i + 2) % 3]);
                sum += ((u - o).angle_to(w - o).abs().to_degrees() - 60.0).abs();
            }
        }
        sum / (3 * tris.len()) as f64
    }

    #[test]
    fn spreading_brings_a_jittered_grid_nearer_equilateral_and_keeps_the_boundary() {
        let (mut points, constraints, moves) = square();
        let before = points.clone();
        let dev0 = deviation(&points, &delaunay(&points, &constraints).unwrap());
        let tris = spread(&mut points, &constraints, &moves, 1.0).unwrap();
        let dev1 = deviation(&points, &tris);
        assert!(dev1 < dev0 - 3.0, "deviation {dev0} -> {dev1}");
        for (v, (p, q)) in points.iter().zip(&before).enumerate() {
            if moves[v] == Move::Fixed {
                assert_eq!(p, q, "fixed point {v} moved");
            } else {
                assert!(p.min_element() >= CLEARANCE && p.max_element() <= 10.0 - CLEARANCE);
            }
        }
        // Every point is used and the triangles tile the square.
        let area: f64 = tris
            .iter()
            .map(|t| 0.5 * (points[t[1]] - points[t[0]]).perp_dot(points[t[2]] - points[t[0]]))
            .sum();
        assert!((area - 100.0).abs() < 1e-9, "area {area}");
        let mut used = vec![false; points.len()];
        tris.iter().flatten().for_each(|&v| used[v] = true);
        assert!(used.iter().all(|u| *u));
    }

    #[test]
    fn a_point_on_an_axis_slides_along_it_only() {
        let (mut points, constraints, mut moves) = square();
        let k = 40 + 4 * 9 + 4; // the grid's middle point
        points[k] = DVec2::new(4.3, 5.0);
        moves[k] = Move::Along(DVec2::X);
        spread(&mut points, &constraints, &moves, 1.0).unwrap();
        assert_eq!(points[k].y, 5.0);
        assert_ne!(points[k].x, 4.3);
    }

    #[test]
    fn crossing_constraints_are_refused() {
        let points = [DVec2::ZERO, DVec2::new(1.0, 1.0), DVec2::new(1.0, 0.0), DVec2::Y];
        let err = delaunay(&points, &[[0, 1], [2, 3]]).unwrap_err();
        assert!(format!("{err}").contains("crosses"), "{err}");
    }
}
