//! ODT against Laplacian smoothing: the paper's valence claim, quality on a jittered
//! Delaunay mesh, and staying on a curved reference form.

use glam::{DVec2, DVec3};
use spaceframe::mesh::{Mesh, VertexId};
use spaceframe::metrics::{metrics, DEFAULT_BIN_TOLERANCE};
use spaceframe::smooth::{smooth, Constraints, Kind, Method, ReferenceSurface, SmoothSettings};
use spaceframe::topology::Surface;

/// A deterministic pseudo-random sequence in [-1, 1) (64-bit LCG), for jitter.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn settings(method: Method, iterations: usize) -> SmoothSettings {
    SmoothSettings { method, gamma: 0.5, tolerance: 0.0, max_iterations: iterations }
}

/// The size of the triangles around `v`: the mean length of their edges (spokes and rim,
/// each once). Equal-area triangles give about the same value at valences 5, 6 and 7
/// (the spokes alone would not: a valence-5 fan of equal areas has shorter spokes).
fn star_length(s: &Surface, x: &[DVec3], v: VertexId) -> f64 {
    let ring: Vec<VertexId> = s.mesh.neighbors(v).collect();
    let spokes: f64 = ring.iter().map(|u| x[u.index()].distance(x[v.index()])).sum();
    let rim: f64 = s
        .mesh
        .outgoing(v)
        .filter(|&h| s.mesh.face(h).is_some())
        .map(|h| {
            let (a, b) = (s.mesh.head(h), s.mesh.head(s.mesh.next(h)));
            x[a.index()].distance(x[b.index()])
        })
        .sum();
    let faces = s.mesh.vertex_faces(v).count() as f64;
    (spokes + rim) / (ring.len() as f64 + faces)
}

/// Flips the edge shared by two triangles of a list: (a, b, c) + (b, a, d) -> (c, a, d) + (d, b, c).
/// On a regular patch this turns a, b into valence 5 and c, d into valence 7.
fn flip(tris: &mut [[u32; 3]], a: u32, b: u32) {
    let has = |t: &[u32; 3], x: u32, y: u32| (0..3).any(|k| t[k] == x && t[(k + 1) % 3] == y);
    let i = tris.iter().position(|t| has(t, a, b)).expect("edge a -> b");
    let j = tris.iter().position(|t| has(t, b, a)).expect("edge b -> a");
    let c = *tris[i].iter().find(|&&v| v != a && v != b).unwrap();
    let d = *tris[j].iter().find(|&&v| v != a && v != b).unwrap();
    tris[i] = [c, a, d];
    tris[j] = [d, b, c];
}

#[test]
fn odt_is_not_valence_sensitive_but_laplacian_is() {
    // A regular patch with three flipped edges, each making two valence-5 and two
    // valence-7 vertices, far from the (fixed) boundary.
    let patch = spaceframe::topology::hex_patch(14, 1.0).unwrap();
    let mut tris = patch.mesh.triangles();
    let at = |x: f64, y: f64| {
        patch
            .positions
            .iter()
            .position(|p| (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9)
            .unwrap() as u32
    };
    for (x, y) in [(-5.0, 0.0), (3.0, 0.0), (-1.0, 5.0 * 0.75f64.sqrt() * 2.0)] {
        flip(&mut tris, at(x, y), at(x + 1.0, y));
    }
    let s = Surface::new(patch.positions.clone(), &tris).unwrap();
    let m = &s.mesh;
    let (low, high): (Vec<VertexId>, Vec<VertexId>) = (
        m.vertices().filter(|&v| !m.is_boundary_vertex(v) && m.valence(v) == 5).collect(),
        m.vertices().filter(|&v| !m.is_boundary_vertex(v) && m.valence(v) == 7).collect(),
    );
    assert_eq!((low.len(), high.len()), (6, 6));
    let ratio = |x: &[DVec3]| {
        let mean = |vs: &[VertexId]| {
            vs.iter().map(|&v| star_length(&s, x, v)).sum::<f64>() / vs.len() as f64
        };
        mean(&low) / mean(&high)
    };
    let fixed = Constraints::boundary(m, &s.positions, true, 0.0);
    let (lap, _) =
        smooth(m, &s.positions, fixed.clone(), &settings(Method::Laplacian, 100)).unwrap();
    let (odt, _) = smooth(m, &s.positions, fixed, &settings(Method::Odt, 100)).unwrap();
    let (r_lap, r_odt) = (ratio(&lap), ratio(&odt));
    println!(
        "mean edge length around valence 5 over valence 7: Laplacian {r_lap:.3}, ODT {r_odt:.3}"
    );
    assert!(
        r_lap < 0.97,
        "Laplacian shrinks the stars of valence-5 vertices and grows valence-7 ones: {r_lap}"
    );
    assert!((r_odt - 1.0).abs() < 0.25 * (r_lap - 1.0).abs(), "ODT {r_odt} vs Laplacian {r_lap}");
}

fn jittered_delaunay(n: usize) -> Surface {
    use spade::{DelaunayTriangulation, Point2, Triangulation};
    let mut rng = Lcg(7);
    let mut t = DelaunayTriangulation::<Point2<f64>>::new();
    let h = 1.0 / n as f64;
    for i in 0..=n {
        for j in 0..=n {
            let boundary = i == 0 || j == 0 || i == n || j == n;
            let (dx, dy) =
                if boundary { (0.0, 0.0) } else { (0.35 * h * rng.next(), 0.35 * h * rng.next()) };
            t.insert(Point2::new(i as f64 * h + dx, j as f64 * h + dy)).unwrap();
        }
    }
    let positions: Vec<DVec3> =
        t.vertices().map(|v| DVec3::new(v.position().x, v.position().y, 0.0)).collect();
    let tris: Vec<[u32; 3]> =
        t.inner_faces().map(|f| f.vertices().map(|v| v.fix().index() as u32)).collect();
    Surface::new(positions, &tris).unwrap()
}

#[test]
fn odt_beats_laplacian_on_a_jittered_delaunay_mesh() {
    let s = jittered_delaunay(16);
    let m = &s.mesh;
    let fixed = Constraints::boundary(m, &s.positions, true, 0.0);
    let before = metrics(m, &s.positions, DEFAULT_BIN_TOLERANCE);
    let (lap, _) =
        smooth(m, &s.positions, fixed.clone(), &settings(Method::Laplacian, 50)).unwrap();
    let (odt, p) = smooth(m, &s.positions, fixed, &settings(Method::Odt, 50)).unwrap();
    let (ml, mo) =
        (metrics(m, &lap, DEFAULT_BIN_TOLERANCE), metrics(m, &odt, DEFAULT_BIN_TOLERANCE));
    println!(
        "CV: input {:.4} Laplacian {:.4} ODT {:.4}; min angle {:.1} {:.1} {:.1}; guarded {}",
        before.edge_length_cv,
        ml.edge_length_cv,
        mo.edge_length_cv,
        before.angle_deg.min,
        ml.angle_deg.min,
        mo.angle_deg.min,
        p.guarded
    );
    assert!(mo.edge_length_cv < ml.edge_length_cv, "ODT evens edge lengths more than Laplacian");
    assert!(mo.angle_deg.min > before.angle_deg.min, "ODT raises the minimum angle");
    for f in m.faces() {
        let [a, b, c] = m.face_vertices(f).map(|v| odt[v.index()]);
        assert!((b - a).cross(c - a).z > 0.0, "face {f} inverted");
    }
    for v in m.vertices().filter(|&v| m.is_boundary_vertex(v)) {
        assert_eq!(odt[v.index()], s.positions[v.index()], "boundary vertex {v} moved");
    }
}

#[test]
fn on_a_sphere_cap_vertices_stay_on_the_reference_and_boundary_on_its_curve() {
    let radius = 30.0;
    let mut s = spaceframe::topology::hex_patch(8, 2.0).unwrap();
    let mut rng = Lcg(11);
    let boundary: Vec<bool> = s.mesh.vertices().map(|v| s.mesh.is_boundary_vertex(v)).collect();
    for (i, p) in s.positions.iter_mut().enumerate() {
        let j = if boundary[i] { DVec2::ZERO } else { DVec2::new(rng.next(), rng.next()) * 0.5 };
        let (x, y) = (p.x + j.x, p.y + j.y);
        *p = DVec3::new(x, y, (radius * radius - x * x - y * y).sqrt());
    }
    let m = &s.mesh;
    let c = Constraints::boundary(m, &s.positions, false, 45.0);
    assert!(c.kind.iter().any(|k| matches!(k, Kind::Curve(_))));
    let (x, p) = smooth(m, &s.positions, c.clone(), &settings(Method::Odt, 40)).unwrap();
    assert!(p.max_move < 0.05, "converging: {p:?}");
    let reference = ReferenceSurface::new(m, &s.positions);
    // A point on a reference triangle lies within chord^2 / (8 R) of the sphere.
    let longest = m
        .edges()
        .map(|e| {
            let [a, b] = m.edge_vertices(e);
            s.positions[a.index()].distance(s.positions[b.index()])
        })
        .fold(0.0, f64::max);
    let sag = longest * longest / (8.0 * radius) + 1e-9;
    for (i, q) in x.iter().enumerate() {
        assert!(reference.distance(*q) < 1e-9, "vertex {i} left the reference form");
        assert!(
            (q.length() - radius).abs() < sag,
            "vertex {i} is {} off the sphere",
            (q.length() - radius).abs()
        );
        if let Kind::Curve(k) = c.kind[i] {
            let curve = &c.curves[k as usize];
            let d = curve
                .windows(2)
                .map(|w| spaceframe::geom::closest_on_segment(*q, w[0], w[1]).distance(*q))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9, "boundary vertex {i} left its curve by {d}");
        }
    }
    let moved = x.iter().zip(&s.positions).filter(|(a, b)| a.distance(**b) > 1e-6).count();
    assert!(moved > x.len() / 2, "smoothing did something");
    let _ = Mesh::validate(m);
}

#[test]
fn constraints_by_proximity_slide_vertices_on_a_constraint_mesh() {
    // A jittered cap on a sphere; the constraint mesh is a much finer triangulation of the
    // same sphere. Vertices near it (all interior ones) slide on it, so they end closer to
    // the sphere than the cap's own coarse triangles would allow.
    let radius = 30.0;
    let lift = |x: f64, y: f64| DVec3::new(x, y, (radius * radius - x * x - y * y).sqrt());
    let mut cap = spaceframe::topology::hex_patch(8, 2.0).unwrap();
    let mut rng = Lcg(5);
    let boundary: Vec<bool> = cap.mesh.vertices().map(|v| cap.mesh.is_boundary_vertex(v)).collect();
    for (i, p) in cap.positions.iter_mut().enumerate() {
        let j = if boundary[i] { DVec2::ZERO } else { DVec2::new(rng.next(), rng.next()) * 0.5 };
        *p = lift(p.x + j.x, p.y + j.y);
    }
    let fine = spaceframe::topology::hex_patch(50, 0.4).unwrap();
    let soup: Vec<[DVec3; 3]> = fine
        .mesh
        .faces()
        .map(|f| {
            fine.mesh.face_vertices(f).map(|v| {
                let p = fine.positions[v.index()];
                lift(p.x, p.y)
            })
        })
        .collect();
    let m = &cap.mesh;
    let loop0: Vec<DVec3> = m.boundary_loops()[0]
        .iter()
        .chain(m.boundary_loops()[0].first())
        .map(|v| cap.positions[v.index()])
        .collect();
    let corners: Vec<DVec3> = m
        .vertices()
        .filter(|&v| m.is_boundary_vertex(v) && m.valence(v) == 3)
        .map(|v| cap.positions[v.index()])
        .collect();
    let c =
        Constraints::by_proximity(&cap.positions, &corners, vec![loop0], vec![soup.clone()], 0.01);
    assert_eq!(c.kind.iter().filter(|k| matches!(k, Kind::Fixed)).count(), 6, "the six corners");
    assert!(c.kind.iter().filter(|k| matches!(k, Kind::Mesh(0))).count() >= m.vertex_count() - 48);
    let (x, _) = smooth(m, &cap.positions, c.clone(), &settings(Method::Odt, 30)).unwrap();
    let on_mesh = ReferenceSurface::from_triangles(soup);
    // A point on a triangle of circumradius rc lies within rc^2 / (2 R) of the sphere; the
    // lifted fine edges are under 0.5 m, so rc < 0.5 / sqrt 3 (the cap's own: about 2.5 m).
    let fine_sag = 0.5 * 0.5 / 3.0 / (2.0 * radius);
    for (i, q) in x.iter().enumerate() {
        if let Kind::Mesh(_) = c.kind[i] {
            assert!(on_mesh.distance(*q) < 1e-9, "vertex {i} left the constraint mesh");
            assert!(
                (q.length() - radius).abs() < fine_sag,
                "vertex {i}: {} off the sphere",
                (q.length() - radius).abs()
            );
        }
    }
}

/// Many ODT sweeps do not wear triangles thin: a move may not take a face's shape quality
/// below the smaller of `MIN_SHAPE_QUALITY` and what it had. On the airport's review model,
/// 30 sweeps of step 8 left a smallest angle of 10.2 degrees without that guard (a vertex
/// beside a thin triangle pulled into it by the circumcentres, sweep after sweep; at full
/// level 10 sweeps folded two faces on the mirror axis by 32 degrees); with it 17.6, as
/// after 15 sweeps.
#[test]
fn many_odt_sweeps_keep_the_triangles_shape() {
    use spaceframe::pipeline::{run, Level, Step};
    let mut sc = spaceframe::scenario::airport();
    sc.smooth.iterations = 30;
    let m = run(&sc, Level::Review, &mut |_| {}).unwrap();
    let step = m.report.steps.iter().find(|s| s.step == Step::Smooth.label()).unwrap();
    let smallest = step.metrics.as_ref().unwrap().angle_deg.min;
    assert!(smallest > 15.0, "smallest angle after 30 sweeps: {smallest:.2} degrees");
}
