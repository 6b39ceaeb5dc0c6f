//! Step 9 for the fixed link bridges: M_s is cut open at every gate and the bridge welded
//! in, so M is one mesh (paper: the FLBs "are seamlessly integrated" and M_FLB is "locally
//! adjusted ... to interface smoothly with the standardised perimeter geometry").
//!
//! At each gate a patch of the sides (the rows from just above the arch down to one row
//! below the bridge's floor plate, the columns a margin beyond the bridge's width) is
//! removed. The hole's rim (existing side nodes) and the bridge's inner cross-section with
//! the floor line between its feet (the opening) bound a transition zone, triangulated in
//! the side's own chart (w along the facade, z up; exact for the swept sides on straight
//! segments) by a constrained Delaunay triangulation (spade) whose Steiner points are the
//! patch's own nodes outside the opening. Those nodes then slide on M in step 8 (ODT), while
//! the bridge and the rim stay locked, so the bridge's triangulation is the template's at
//! every gate and the sides keep their rows outside the transition.

use std::collections::{BTreeMap, HashMap};

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::geom::{point_in_polygon, polygon_boundary_distance};
use crate::mesh::{Mesh, StableId, VertexId};
use crate::shape::bridge::{PlacedBridge, Template};
use crate::shape::sides::Sides;
use crate::topology::Surface;

/// M with the bridges welded in.
#[derive(Clone, Debug)]
pub struct Welded {
    /// The joined surface: torso vertices first (unchanged), then the sides' (compacted:
    /// patch nodes inside the openings are gone), then each bridge's nodes.
    pub surface: Surface,
    /// Vertex range of each bridge (its template nodes, then its new floor-line nodes).
    pub bridges: Vec<std::ops::Range<usize>>,
    /// Vertices of the transition zones that are free to slide on M when smoothing.
    pub transition: Vec<VertexId>,
    /// The bridge/sides seams: each bridge's inner cross-section edges.
    pub seams: Vec<[VertexId; 2]>,
    /// Faces of the transition zones.
    pub transition_faces: Vec<usize>,
    /// Faces of the bridges.
    pub bridge_faces: Vec<usize>,
    /// Side nodes removed (inside the openings): every later vertex index moved down by
    /// this many.
    pub dropped: usize,
}

/// Why a bridge cannot be welded.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum WeldError {
    /// The bridge's floor is not a floor plate of the sides (no row to stand on).
    #[error("bridge.floor {0} is not one of perimeter.floor_plates")]
    FloorNotAPlate(f64),
    /// No side row lies above the arch below the interface.
    #[error("bridge.height: the arch reaches {0} m, too close to the interface for a patch")]
    TooTall(f64),
    /// The patch around a gate is not a disc (overlapping gates, or off the sides).
    #[error("gates[{0}]: the side patch around the gate is not a single loop ({1})")]
    Patch(usize, String),
    /// The joined mesh is invalid.
    #[error("gates[{0}]: {1}")]
    Mesh(usize, String),
}

/// The chart of the sides at a gate: lateral w and height z.
#[derive(Clone, Copy, Debug)]
struct Chart {
    gate: DVec2,
    lateral: DVec2,
}

impl Chart {
    fn of(&self, p: DVec3) -> DVec2 {
        DVec2::new((p.truncate() - self.gate).dot(self.lateral), p.z)
    }
}

/// The rows of the patch: from the first row above the arch (with `margin`) down to one
/// row below the floor plate `floor`.
fn patch_rows(
    sides: &Sides,
    floor: f64,
    top: f64,
    margin: f64,
) -> Result<(usize, usize), WeldError> {
    let r_floor = sides
        .rows_z
        .iter()
        .position(|z| (z - floor).abs() < 1e-9)
        .ok_or(WeldError::FloorNotAPlate(floor))?;
    // The nearest row at least `margin` above the crown, else at least a tenth of it.
    let above = |m: f64| (1..r_floor).rev().find(|r| sides.rows_z[*r] >= top + m);
    let r_top = above(margin).or_else(|| above(0.1 * margin)).ok_or(WeldError::TooTall(top))?;
    Ok((r_top, (r_floor + 1).min(sides.rows_z.len() - 1)))
}

/// Welds every bridge into `m` (torso + sides, `torso_vertices` first; the sides' row r,
/// column j node, r >= 1, at `torso_vertices + (r - 1) * columns + j`).
pub fn weld_bridges(
    m: &Surface,
    torso_vertices: usize,
    sides: &Sides,
    bridges: &[PlacedBridge],
    tpl: &Template,
    b: &crate::scenario::Bridge,
    edge: f64,
) -> Result<Welded, WeldError> {
    let cols = sides.columns;
    let side_index = |r: usize, j: usize| torso_vertices + (r - 1) * cols + j;
    let (r_top, r_bot) = patch_rows(sides, b.floor, b.floor + b.height, 0.5 * edge)?;
    let mut removed_face = vec![false; m.mesh.face_count()];
    let mut dropped = vec![false; m.positions.len()];
    let mut new_faces: Vec<[u32; 3]> = Vec::new();
    let mut extra: Vec<DVec3> = Vec::new();
    let mut out_bridges = Vec::new();
    let mut transition = Vec::new();
    let mut seams = Vec::new();
    let mut kinds = Vec::new(); // per new face: 0 transition, 1 bridge
    let base = m.positions.len();
    for (g, br) in bridges.iter().enumerate() {
        let chart = Chart { gate: br.gate, lateral: br.axis.normalize().perp() };
        let half = 0.5 * b.width + 1.5 * edge;
        let mut in_patch = vec![false; m.positions.len()];
        for r in r_top..=r_bot {
            for j in 0..cols {
                let k = side_index(r, j);
                in_patch[k] = chart.of(m.positions[k]).x.abs() <= half
                    && m.positions[k].truncate().distance(br.gate) < 4.0 * half;
            }
        }
        let faces: Vec<usize> = m
            .mesh
            .faces()
            .filter(|f| m.mesh.face_vertices(*f).iter().all(|v| in_patch[v.index()]))
            .map(|f| f.index())
            .collect();
        if faces.is_empty() || faces.iter().any(|f| removed_face[*f]) {
            return Err(WeldError::Patch(g, "no faces, or overlaps another gate's".into()));
        }
        let rim = rim_loop(&m.mesh, &faces).map_err(|e| WeldError::Patch(g, e))?;
        let sigma = chart_orientation(m, &chart, faces[0]);
        for f in &faces {
            removed_face[*f] = true;
        }
        // The bridge's nodes and the floor line between its feet (new nodes).
        let b0 = base + extra.len();
        extra.extend_from_slice(&br.surface.positions);
        let section: Vec<u32> = (0..=tpl.arch).map(|j| (b0 + j) as u32).collect();
        let (foot_a, foot_b) = (br.surface.positions[tpl.arch], br.surface.positions[0]);
        let gaps = ((b.width / edge).round() as usize).max(1);
        let mut lip = Vec::new();
        for k in 1..gaps {
            lip.push((base + extra.len()) as u32);
            extra.push(foot_a.lerp(foot_b, k as f64 / gaps as f64));
        }
        out_bridges.push(b0..base + extra.len());
        // The opening: the section from foot 0 over the arch to foot `arch`, then the lip.
        let mut hole: Vec<u32> = section.clone();
        hole.extend(&lip);
        let pos = |i: u32| -> DVec3 {
            let i = i as usize;
            if i < base {
                m.positions[i]
            } else {
                extra[i - base]
            }
        };
        let hole2: Vec<DVec2> = hole.iter().map(|i| chart.of(pos(*i))).collect();
        let interior: Vec<u32> = (0..m.positions.len())
            .filter(|k| in_patch[*k] && !rim.contains(&(*k as u32)))
            .map(|k| k as u32)
            .collect();
        let mut steiner = Vec::new();
        for k in interior {
            let q = chart.of(m.positions[k as usize]);
            if point_in_polygon(&hole2, q) || polygon_boundary_distance(&hole2, q) < 0.35 * edge {
                dropped[k as usize] = true;
            } else {
                steiner.push(k);
                transition.push(VertexId::new(k as usize));
            }
        }
        let tris = triangulate(&rim, &hole, &steiner, |i| chart.of(pos(i)))
            .map_err(|e| WeldError::Patch(g, e))?;
        for t in tris {
            let a = crate::shape::signed_area(&t.map(|i| chart.of(pos(i))));
            new_faces.push(if (a > 0.0) == (sigma > 0.0) { t } else { [t[0], t[2], t[1]] });
            kinds.push(0u8);
        }
        // The bridge's faces, oriented against the transition along the shared section.
        let mut bt: Vec<[u32; 3]> =
            br.surface.mesh.triangles().iter().map(|t| t.map(|i| i + b0 as u32)).collect();
        if same_direction(&new_faces, &bt, section[0], section[1]) {
            for t in &mut bt {
                t.swap(1, 2);
            }
        }
        kinds.extend(std::iter::repeat_n(1u8, bt.len()));
        new_faces.extend(bt);
        seams.extend(section.windows(2).map(|w| [w[0], w[1]]));
    }
    assemble(m, &removed_face, &dropped, new_faces, kinds, extra, out_bridges, transition, seams)
}

/// The boundary of a set of faces as one closed loop of vertex indices.
fn rim_loop(mesh: &Mesh, faces: &[usize]) -> Result<Vec<u32>, String> {
    let mut count: BTreeMap<[u32; 2], (usize, [u32; 2])> = BTreeMap::new();
    for f in faces {
        let v = mesh.face_vertices(crate::mesh::FaceId::new(*f)).map(|v| v.0);
        for k in 0..3 {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            count.entry([a.min(b), a.max(b)]).or_insert((0, [a, b])).0 += 1;
        }
    }
    let next: HashMap<u32, u32> =
        count.values().filter(|(c, _)| *c == 1).map(|(_, [a, b])| (*a, *b)).collect();
    let start = *next.keys().min().ok_or("an empty patch")?;
    let mut lp = vec![start];
    let mut at = start;
    loop {
        at = *next.get(&at).ok_or("an open rim")?;
        if at == start {
            break;
        }
        if lp.len() > next.len() {
            return Err("a rim that does not close".into());
        }
        lp.push(at);
    }
    if lp.len() != next.len() {
        return Err(format!("{} rim loops", 1 + (next.len() > lp.len()) as usize));
    }
    Ok(lp)
}

/// The sign of face `f`'s area in the chart (the sides' orientation there).
fn chart_orientation(m: &Surface, chart: &Chart, f: usize) -> f64 {
    let v = m.mesh.face_vertices(crate::mesh::FaceId::new(f));
    crate::shape::signed_area(&v.map(|v| chart.of(m.positions[v.index()])))
}

/// Whether any of `a`'s triangles uses the directed edge p -> q like one of `b`'s does.
fn same_direction(a: &[[u32; 3]], b: &[[u32; 3]], p: u32, q: u32) -> bool {
    let uses = |t: &[u32; 3]| (0..3).any(|k| t[k] == p && t[(k + 1) % 3] == q);
    a.iter().any(uses) && b.iter().any(uses)
}

/// Constrained Delaunay triangulation of the ring between `outer` and `hole` (closed
/// loops) with `steiner` points, in chart coordinates `at`; faces outside `outer` and
/// inside `hole` are excluded (spade counts constraint crossings).
fn triangulate(
    outer: &[u32],
    hole: &[u32],
    steiner: &[u32],
    at: impl Fn(u32) -> DVec2,
) -> Result<Vec<[u32; 3]>, String> {
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut id_of = HashMap::new();
    let mut add = |cdt: &mut ConstrainedDelaunayTriangulation<Point2<f64>>, i: u32| {
        let p = at(i);
        let h = cdt.insert(Point2::new(p.x, p.y)).map_err(|e| format!("{e:?}"))?;
        if id_of.insert(h.index(), i).is_some_and(|old| old != i) {
            return Err(format!("nodes {i} and another coincide in the chart"));
        }
        Ok(h)
    };
    for lp in [outer, hole] {
        let hs: Vec<_> = lp.iter().map(|i| add(&mut cdt, *i)).collect::<Result<_, _>>()?;
        for k in 0..hs.len() {
            cdt.add_constraint(hs[k], hs[(k + 1) % hs.len()]);
        }
    }
    for i in steiner {
        add(&mut cdt, *i)?;
    }
    let params = spade::RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_max_additional_vertices(0);
    let result = cdt.refine(params);
    if cdt.num_vertices() != id_of.len() {
        return Err("the triangulation added vertices".into());
    }
    let excluded: std::collections::HashSet<usize> =
        result.excluded_faces.iter().map(|f| f.index()).collect();
    let mut tris: Vec<[u32; 3]> = cdt
        .inner_faces()
        .filter(|f| !excluded.contains(&f.fix().index()))
        .map(|f| f.vertices().map(|v| id_of[&v.fix().index()]))
        .collect();
    tris.sort_unstable();
    Ok(tris)
}

/// The joined surface: kept faces of `m`, then the new ones; dropped vertices removed
/// (indices compacted in order, so torso vertices keep theirs), stable ids kept and new
/// ones numbered after the largest.
#[allow(clippy::too_many_arguments)]
fn assemble(
    m: &Surface,
    removed_face: &[bool],
    dropped: &[bool],
    new_faces: Vec<[u32; 3]>,
    kinds: Vec<u8>,
    extra: Vec<DVec3>,
    bridges: Vec<std::ops::Range<usize>>,
    transition: Vec<VertexId>,
    seams: Vec<[u32; 2]>,
) -> Result<Welded, WeldError> {
    let base = m.positions.len();
    let mut map = vec![u32::MAX; base + extra.len()];
    let mut positions = Vec::with_capacity(base + extra.len());
    let mut v_uid = Vec::new();
    let next_v = m.mesh.vertex_uids().iter().map(|u| u.0).max().map_or(0, |u| u + 1);
    for (i, p) in m.positions.iter().chain(&extra).enumerate() {
        if i < base && dropped[i] {
            continue;
        }
        map[i] = positions.len() as u32;
        positions.push(*p);
        v_uid.push(if i < base {
            m.mesh.vertex_uid(VertexId::new(i))
        } else {
            StableId(next_v + (i - base) as u64)
        });
    }
    let mut tris: Vec<[u32; 3]> = m
        .mesh
        .faces()
        .filter(|f| !removed_face[f.index()])
        .map(|f| m.mesh.face_vertices(f).map(|v| map[v.index()]))
        .collect();
    let mut f_uid: Vec<StableId> =
        m.mesh.faces().filter(|f| !removed_face[f.index()]).map(|f| m.mesh.face_uid(f)).collect();
    let next_f = m.mesh.face_uids().iter().map(|u| u.0).max().map_or(0, |u| u + 1);
    let (mut transition_faces, mut bridge_faces) = (Vec::new(), Vec::new());
    for (k, (t, kind)) in new_faces.iter().zip(&kinds).enumerate() {
        if *kind == 0 { &mut transition_faces } else { &mut bridge_faces }.push(tris.len());
        tris.push(t.map(|i| map[i as usize]));
        f_uid.push(StableId(next_f + k as u64));
    }
    let mesh = Mesh::from_triangles_with_ids(positions.len(), &tris, v_uid, f_uid)
        .map_err(|e| WeldError::Mesh(0, e.to_string()))?;
    let remap = |v: usize| VertexId::new(map[v] as usize);
    Ok(Welded {
        surface: Surface { mesh, positions },
        bridges: bridges
            .into_iter()
            .map(|r| map[r.start] as usize..map[r.end - 1] as usize + 1)
            .collect(),
        transition: transition.into_iter().map(|v| remap(v.index())).collect(),
        seams: seams.into_iter().map(|[a, b]| [remap(a as usize), remap(b as usize)]).collect(),
        transition_faces,
        bridge_faces,
        dropped: dropped.iter().filter(|d| **d).count(),
    })
}
