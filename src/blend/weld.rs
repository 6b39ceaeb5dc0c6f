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

use std::collections::{BTreeMap, HashMap, HashSet};

use glam::{DVec2, DVec3};
use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};

use crate::geom::{point_in_polygon, polygon_boundary_distance};
use crate::mesh::{FaceId, Mesh, StableId, VertexId};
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

/// The rows of the patch: from the first row above the opening's crown `top` (with
/// `margin`; the interface row 0 if no other is high enough) down to the first row at
/// least `margin` below its lowest point `bottom` (else the ground row). `floor` must be a
/// floor plate (a row), for the bridge's feet.
fn patch_rows(
    sides: &Sides,
    floor: f64,
    (top, bottom): (f64, f64),
    margin: f64,
) -> Result<(usize, usize), WeldError> {
    let z = &sides.rows_z;
    let r_floor =
        z.iter().position(|z| (z - floor).abs() < 1e-9).ok_or(WeldError::FloorNotAPlate(floor))?;
    // The nearest row at least `margin` above the crown, else at least a tenth of it.
    let above = |m: f64| (0..r_floor).rev().find(|r| z[*r] >= top + m);
    let r_top = above(margin).or_else(|| above(0.1 * margin)).ok_or(WeldError::TooTall(top))?;
    let r_bot = (r_floor + 1..z.len()).find(|r| z[*r] <= bottom - margin).unwrap_or(z.len() - 1);
    Ok((r_top, r_bot))
}

/// The patch's columns: a contiguous run (modulo `cols`) from column `j0` (the nearest the
/// gate) outwards while the lateral chart coordinate |w(j)| grows and stays <= `half`, so
/// the patch is a rectangle of the sides' grid (a disc) on the gate's side of the outline.
fn patch_columns(cols: usize, j0: usize, w: impl Fn(usize) -> f64, half: f64) -> Vec<usize> {
    let mut out = vec![j0];
    for dir in [1, cols - 1] {
        let (mut j, mut last) = (j0, w(j0).abs());
        for _ in 0..cols / 2 {
            j = (j + dir) % cols;
            // Stop at the reach, and at a corner (where the side turns away, |w| stops
            // growing).
            if w(j).abs() > half || w(j).abs() <= last {
                break;
            }
            last = w(j).abs();
            out.push(j);
        }
    }
    out
}

/// Where the patches are cut: M, its sides' grid and the patch rows.
struct Site<'a> {
    m: &'a Surface,
    torso_vertices: usize,
    side_index: &'a dyn Fn(usize, usize) -> usize,
    cols: usize,
    rows: (usize, usize),
}

impl Site<'_> {
    /// The side patch around a gate: its faces. The columns reach `half` to
    /// either side, widened by an edge at a time (up to four) until the opening (chart
    /// polygon) lies inside the rim and the rim, at the opening's heights, at least 0.35 edge
    /// to the side of it (the staggered rows zigzag).
    fn patch(
        &self,
        chart: &Chart,
        gate: DVec2,
        half: f64,
        edge: f64,
        opening: &[DVec2],
    ) -> Result<Vec<usize>, String> {
        let (m, idx) = (self.m, self.side_index);
        let top = |j: usize| m.positions[idx(0, j)];
        let near = |j: usize| top(j).truncate().distance(gate);
        let j0 = (0..self.cols).min_by(|a, b| near(*a).total_cmp(&near(*b))).unwrap_or(0);
        let mut in_patch = vec![false; m.positions.len()];
        for grow in 0..5 {
            let reach = half + grow as f64 * edge;
            let pc = patch_columns(self.cols, j0, |j| chart.of(top(j)).x, reach);
            let nodes: Vec<usize> = pc
                .into_iter()
                .flat_map(|j| (self.rows.0..=self.rows.1).map(move |r| idx(r, j)))
                .collect();
            nodes.iter().for_each(|&v| in_patch[v] = true);
            let faces = self.faces_within(&nodes, &in_patch);
            nodes.iter().for_each(|&v| in_patch[v] = false);
            let Ok(rim) = rim_loop(&m.mesh, &faces) else { continue };
            let rim2: Vec<DVec2> = rim.iter().map(|i| chart.of(m.positions[*i as usize])).collect();
            // The rim beside the opening (at its heights) at least 0.35 edge beyond it (the
            // distance within which patch nodes are dropped).
            let (lo, hi) = opening
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), q| (l.min(q.y), h.max(q.y)));
            let wide = opening.iter().map(|q| q.x.abs()).fold(0.0, f64::max) + 0.35 * edge;
            let fits = opening.iter().all(|q| point_in_polygon(&rim2, *q))
                && rim2.iter().all(|q| !(lo..=hi).contains(&q.y) || q.x.abs() >= wide);
            if fits {
                return Ok(faces);
            }
        }
        Err("the opening does not fit in the sides there (a corner or the outline's end?)".into())
    }
}

impl Site<'_> {
    /// The side faces (ascending) whose corners are all `in_patch`, the patch of `nodes`
    /// (a roof face along the interface may have all three corners on it): the faces
    /// around the patch's nodes, not every face of M.
    fn faces_within(&self, nodes: &[usize], in_patch: &[bool]) -> Vec<usize> {
        let mesh = &self.m.mesh;
        let mut faces: Vec<usize> = nodes
            .iter()
            .flat_map(|&v| mesh.vertex_faces(VertexId::new(v)))
            .filter(|f| {
                let v = mesh.face_vertices(*f);
                v.iter().any(|v| v.index() >= self.torso_vertices)
                    && v.iter().all(|v| in_patch[v.index()])
            })
            .map(|f| f.index())
            .collect();
        faces.sort_unstable();
        faces.dedup();
        faces
    }

    /// The point of M_s at chart position `c` (lateral w, height z): a ray along `axis`
    /// from 2 m inside the gate's interface against the faces of its patch.
    fn on_sides(&self, chart: &Chart, patch: &[usize], c: DVec2, axis: DVec3) -> DVec3 {
        let o = (chart.gate + chart.lateral * c.x).extend(c.y) - axis * 2.0;
        let hit = patch
            .iter()
            .filter_map(|f| {
                let v = self.m.mesh.face_vertices(crate::mesh::FaceId::new(*f));
                crate::shape::bridge::ray_triangle(o, axis, v.map(|v| self.m.positions[v.index()]))
            })
            .fold(f64::INFINITY, f64::min);
        o + axis * if hit.is_finite() { hit } else { 2.0 }
    }
}

/// The index in M of the sides' row-r, column-j node: rows r >= 1 follow the torso's
/// vertices, row 0 was welded onto the interface (column j is interface vertex j).
fn side_indices<'a>(
    torso_vertices: usize,
    sides: &Sides,
    interface: &'a [VertexId],
) -> impl Fn(usize, usize) -> usize + 'a {
    let cols = sides.columns;
    move |r, j| if r == 0 { interface[j].index() } else { torso_vertices + (r - 1) * cols + j }
}

/// Welds every bridge into `m` (torso + sides, `torso_vertices` first; the sides' row r,
/// column j node, r >= 1, at `torso_vertices + (r - 1) * columns + j`, row 0 on the
/// `interface`). Gates whose patches overlap (close gates on a coarse level) share one
/// patch with an opening per bridge.
#[allow(clippy::too_many_arguments)]
pub fn weld_bridges(
    m: &Surface,
    torso_vertices: usize,
    interface: &[VertexId],
    sides: &Sides,
    bridges: &[PlacedBridge],
    tpl: &Template,
    b: &crate::scenario::Bridge,
    edge: f64,
    mirror: Option<&crate::topology::mirror::Mirror>,
) -> Result<Welded, WeldError> {
    let side_index = side_indices(torso_vertices, sides, interface);
    let (half_opening, crown) = b.opening();
    let bottom = b.floor - b.deck_depth();
    let rows = patch_rows(sides, b.floor, (crown, bottom), 0.35 * edge)?;
    let site = Site { m, torso_vertices, side_index: &side_index, cols: sides.columns, rows };
    let base = m.positions.len();
    let mut extra: Vec<DVec3> = Vec::new();
    let mut out_bridges = Vec::new();
    let mut gates = Vec::new();
    let nodes = NodeCells::new(&m.positions[..if mirror.is_some() { base } else { 0 }]);
    for (g, br) in bridges.iter().enumerate() {
        let chart = Chart { gate: br.gate, lateral: br.axis.normalize().perp() };
        let opening: Vec<DVec2> =
            (0..=tpl.arch).map(|j| chart.of(br.surface.positions[j])).collect();
        // A mirrored gate's patch is the image of its partner's (its own would lean the
        // other way with the staggered rows), so mirrored gates weld alike.
        let partner = mirror.and_then(|axis| {
            let q = axis.reflect(br.gate);
            let p = bridges.iter().position(|b| b.gate.distance(q) < 1e-3)?;
            let pg: &GatePatch = gates.iter().find(|x: &&GatePatch| x.index == p)?;
            image_faces(m, &pg.faces, &nodes, axis)
        });
        let faces = match partner {
            Some(f) => f,
            None => site
                .patch(&chart, br.gate, half_opening + 0.5 * edge, edge, &opening)
                .map_err(|e| WeldError::Patch(g, e))?,
        };
        // The bridge's nodes, then the floor line between its feet (new nodes).
        let b0 = base + extra.len();
        extra.extend_from_slice(&br.surface.positions);
        let section: Vec<u32> = (0..=tpl.arch).map(|j| (b0 + j) as u32).collect();
        // The opening: the section from foot 0 over the arch to foot `arch`, down by the
        // deck's depth, then the lip along the wall back under foot 0.
        let mut hole = section.clone();
        for p in lip(&site, &chart, &faces, br, tpl, b, edge) {
            hole.push((base + extra.len()) as u32);
            extra.push(p);
        }
        out_bridges.push(b0..base + extra.len());
        gates.push(GatePatch { index: g, faces, chart, section, hole });
    }
    let pos = |i: u32| {
        if (i as usize) < base {
            m.positions[i as usize]
        } else {
            extra[i as usize - base]
        }
    };
    let mirrored = mirror.map(|axis| (axis, &nodes));
    let acc = weld_groups(m, &gates, bridges, &pos, edge, mirrored)?;
    assemble(m, acc, extra, out_bridges)
}

/// Welds the gates' patches, group by group (gates sharing faces); with a mirror axis
/// (and M's nodes by position), a group whose partner was welded before is its image.
fn weld_groups(
    m: &Surface,
    gates: &[GatePatch],
    bridges: &[PlacedBridge],
    pos: &dyn Fn(u32) -> DVec3,
    edge: f64,
    mirror: Option<(&crate::topology::mirror::Mirror, &NodeCells)>,
) -> Result<Joined, WeldError> {
    let mut acc = Joined::new(m);
    let groups = overlapping(gates, m.mesh.face_count());
    let partners = group_partners(&groups, bridges, mirror.map(|(axis, _)| axis));
    let mut done: Vec<Option<GroupWeld>> = vec![None; groups.len()];
    for (k, group) in groups.iter().enumerate() {
        let group: Vec<&GatePatch> = group.iter().map(|g| &gates[*g]).collect();
        let image = match (partners[k], mirror) {
            (Some(j), Some((axis, nodes))) if j < k => {
                done[j].as_ref().and_then(|w| acc.mirror_of(m, w, &group, pos, nodes, axis))
            }
            _ => None,
        };
        let w = match image {
            Some(w) => w,
            None => acc
                .weld_group(m, &group, bridges, pos, edge)
                .map_err(|e| WeldError::Patch(group[0].index, e))?,
        };
        acc.apply(&w, &group, bridges);
        done[k] = Some(w);
    }
    Ok(acc)
}

/// The new nodes of an opening's lower edge, from under foot `arch` to under foot 0: down
/// the wall by the deck's depth (`Bridge::deck_depth`), then along it, about an
/// edge apart, each on M_s (the faces of the gate's patch, by a ray along the axis).
fn lip(
    site: &Site<'_>,
    chart: &Chart,
    patch: &[usize],
    br: &PlacedBridge,
    tpl: &Template,
    b: &crate::scenario::Bridge,
    edge: f64,
) -> Vec<DVec3> {
    let deck = b.deck_depth();
    let (a, z0) = (chart.of(br.surface.positions[tpl.arch]), b.floor - deck);
    let w0 = chart.of(br.surface.positions[0]).x;
    let down = ((deck / edge).round() as usize).max(1);
    let along = ((((w0 - a.x).abs()) / edge).round() as usize).max(1);
    let mut q: Vec<DVec2> =
        (1..=down).map(|k| DVec2::new(a.x, b.floor - deck * k as f64 / down as f64)).collect();
    q.extend((1..along).map(|k| DVec2::new(a.x + (w0 - a.x) * k as f64 / along as f64, z0)));
    q.extend((0..=down).rev().map(|k| DVec2::new(w0, b.floor - deck * k as f64 / down as f64)));
    q.pop(); // foot 0 itself
    let axis = br.axis.normalize().extend(0.0);
    q.into_iter().map(|c| site.on_sides(chart, patch, c, axis)).collect()
}

/// One gate's patch and opening.
struct GatePatch {
    /// The gate's index.
    index: usize,
    /// The side faces removed around it.
    faces: Vec<usize>,
    /// Its chart.
    chart: Chart,
    /// The bridge's wall ring (indices in the joined numbering).
    section: Vec<u32>,
    /// The opening: the wall ring, then the lip.
    hole: Vec<u32>,
}

/// Each group's mirror partner about `mirror` (the group whose gates are its gates' mirror
/// images), if any.
fn group_partners(
    groups: &[Vec<usize>],
    bridges: &[PlacedBridge],
    mirror: Option<&crate::topology::mirror::Mirror>,
) -> Vec<Option<usize>> {
    let Some(axis) = mirror else { return vec![None; groups.len()] };
    let image = |g: usize| {
        let q = axis.reflect(bridges[g].gate);
        bridges.iter().position(|b| b.gate.distance(q) < 1e-3)
    };
    let key = |gs: &[usize]| {
        let mut k: Vec<usize> = gs.to_vec();
        k.sort_unstable();
        k
    };
    groups
        .iter()
        .map(|gs| {
            let mirrored: Option<Vec<usize>> = gs.iter().map(|g| image(*g)).collect();
            let mirrored = key(&mirrored?);
            groups.iter().position(|h| key(h) == mirrored).filter(|j| key(&groups[*j]) != key(gs))
        })
        .collect()
}

/// Groups of gates whose patches share a face, in gate order.
fn overlapping(gates: &[GatePatch], faces: usize) -> Vec<Vec<usize>> {
    let mut owner = vec![usize::MAX; faces];
    let mut parent: Vec<usize> = (0..gates.len()).collect();
    fn root(p: &mut [usize], mut k: usize) -> usize {
        while p[k] != k {
            p[k] = p[p[k]];
            k = p[k];
        }
        k
    }
    for (k, g) in gates.iter().enumerate() {
        for f in &g.faces {
            if owner[*f] == usize::MAX {
                owner[*f] = k;
            } else {
                let (a, b) = (root(&mut parent, owner[*f]), root(&mut parent, k));
                parent[a.max(b)] = a.min(b);
            }
        }
    }
    let mut groups: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for k in 0..gates.len() {
        groups.entry(root(&mut parent, k)).or_default().push(k);
    }
    groups.into_values().collect()
}

/// The faces of M at the mirror images of `faces` (`nodes`: M's nodes by position), if
/// every one has an image.
fn image_faces(
    m: &Surface,
    faces: &[usize],
    nodes: &NodeCells,
    axis: &crate::topology::mirror::Mirror,
) -> Option<Vec<usize>> {
    let tol = crate::topology::mirror::PARTNER_TOLERANCE_M;
    let image = |v: VertexId| {
        let q = axis.reflect3(m.positions[v.index()]);
        let (near, d) = nodes.partner(&m.positions, q)?;
        (d < tol).then_some(near)
    };
    faces
        .iter()
        .map(|f| {
            let v = m.mesh.face_vertices(crate::mesh::FaceId::new(*f));
            let mut t = [image(v[0])?, image(v[1])?, image(v[2])?];
            t.sort_unstable();
            let g = m.mesh.vertex_faces(VertexId(t[0])).find(|g| {
                let mut u = m.mesh.face_vertices(*g).map(|v| v.0);
                u.sort_unstable();
                u == t
            })?;
            Some(g.index())
        })
        .collect()
}

/// M's nodes by position (for the mirror images of welds; none without a mirror).
type NodeCells = crate::geom::cells::PartnerCells;

/// One group's weld: the patch nodes dropped, the nodes left in the transition zone
/// (they slide on M_s), and the zone's triangles.
#[derive(Clone, Debug)]
struct GroupWeld {
    dropped: Vec<u32>,
    transition: Vec<u32>,
    tris: Vec<[u32; 3]>,
}

/// What the welds add up to: faces removed, nodes dropped, the new faces and their kinds.
struct Joined {
    removed_face: Vec<bool>,
    dropped: Vec<bool>,
    new_faces: Vec<[u32; 3]>,
    /// Per new face: 0 transition, 1 bridge.
    kinds: Vec<u8>,
    transition: Vec<VertexId>,
    seams: Vec<[u32; 2]>,
}

impl Joined {
    fn new(m: &Surface) -> Self {
        Joined {
            removed_face: vec![false; m.mesh.face_count()],
            dropped: vec![false; m.positions.len()],
            new_faces: Vec::new(),
            kinds: Vec::new(),
            transition: Vec::new(),
            seams: Vec::new(),
        }
    }

    /// Cuts one group's patch out (the union of its gates' faces, in the first gate's
    /// chart), drops the patch nodes in or near an opening, triangulates the transition
    /// (CDT, the other patch nodes as Steiner points) and appends the bridges' faces.
    fn weld_group(
        &mut self,
        m: &Surface,
        group: &[&GatePatch],
        bridges: &[PlacedBridge],
        pos: &dyn Fn(u32) -> DVec3,
        edge: f64,
    ) -> Result<GroupWeld, String> {
        let chart = group[0].chart;
        if group.iter().any(|g| g.chart.lateral.dot(chart.lateral) < 0.999) {
            return Err("too close to a gate on another side for separate openings".into());
        }
        let mut faces: Vec<usize> = group.iter().flat_map(|g| g.faces.iter().copied()).collect();
        faces.sort_unstable();
        faces.dedup();
        let rim = rim_loop(&m.mesh, &faces)?;
        let sigma = chart_orientation(m, &chart, faces[0]);
        for f in &faces {
            self.removed_face[*f] = true;
        }
        let holes: Vec<Vec<DVec2>> =
            group.iter().map(|g| g.hole.iter().map(|i| chart.of(pos(*i))).collect()).collect();
        // The patch's own nodes off its rim.
        let mut interior: Vec<u32> = faces
            .iter()
            .flat_map(|f| m.mesh.face_vertices(crate::mesh::FaceId::new(*f)).map(|v| v.0))
            .filter(|k| !rim.contains(k))
            .collect();
        interior.sort_unstable();
        interior.dedup();
        let (mut steiner, mut dropped) = (Vec::new(), Vec::new());
        for k in interior {
            let q = chart.of(m.positions[k as usize]);
            let near = |h: &Vec<DVec2>| {
                point_in_polygon(h, q) || polygon_boundary_distance(h, q) < 0.35 * edge
            };
            if holes.iter().any(near) {
                dropped.push(k);
            } else {
                steiner.push(k);
            }
        }
        let hole_loops: Vec<&[u32]> = group.iter().map(|g| g.hole.as_slice()).collect();
        let mut tris: Vec<[u32; 3]> =
            triangulate(&rim, &hole_loops, &steiner, |i| chart.of(pos(i)))?
                .into_iter()
                .map(|t| {
                    let a = crate::shape::signed_area(&t.map(|i| chart.of(pos(i))));
                    if (a > 0.0) == (sigma > 0.0) {
                        t
                    } else {
                        [t[0], t[2], t[1]]
                    }
                })
                .collect();
        let outside = self.around(m, &tris, group, bridges);
        // Interior nodes of the cladding aim at valence 6; the lip, the feet and the
        // ground row are on its boundary.
        let on_boundary = |v: u32| {
            (v as usize) < m.positions.len() && m.mesh.is_boundary_vertex(VertexId(v))
                || group.iter().any(|g| {
                    let k = g.hole.iter().position(|h| *h == v);
                    k.is_some_and(|k| k == 0 || k + 1 >= g.section.len())
                })
        };
        let sig = sigma.signum();
        crate::mesh::flips::improve_valence(
            &mut tris,
            &outside,
            |i| chart.of(pos(i)) * DVec2::new(1.0, sig),
            |v| (!on_boundary(v)).then_some(6),
        );
        Ok(GroupWeld { dropped, transition: steiner, tris })
    }

    /// Applies a group's weld: its nodes dropped, its transition and its bridges' faces.
    fn apply(&mut self, w: &GroupWeld, group: &[&GatePatch], bridges: &[PlacedBridge]) {
        for k in &w.dropped {
            self.dropped[*k as usize] = true;
        }
        self.transition.extend(w.transition.iter().map(|k| VertexId::new(*k as usize)));
        self.kinds.extend(std::iter::repeat_n(0u8, w.tris.len()));
        self.new_faces.extend_from_slice(&w.tris);
        for g in group {
            self.add_bridge(&bridges[g.index], &g.section);
        }
    }

    /// The weld of `group` as the mirror image of its partner's `w` (`group` mirrors the
    /// partner's gates): the patch is the image of the partner's (not this gate's own,
    /// whose staggered rows lean the other way), every node the partner's weld uses is
    /// matched to the node at its mirror image (`nodes`: M's; else this group's openings),
    /// and the triangles are mapped and turned over, so mirrored gates get mirrored
    /// transitions even where the triangulation or the edge flips would break a tie the
    /// other way. `None` if some node or face has no image.
    fn mirror_of(
        &mut self,
        m: &Surface,
        w: &GroupWeld,
        group: &[&GatePatch],
        pos: &dyn Fn(u32) -> DVec3,
        nodes: &NodeCells,
        axis: &crate::topology::mirror::Mirror,
    ) -> Option<GroupWeld> {
        let base = m.positions.len() as u32;
        let tol = crate::topology::mirror::PARTNER_TOLERANCE_M;
        let openings: Vec<u32> = group.iter().flat_map(|g| g.hole.iter().copied()).collect();
        let mut memo = HashMap::new();
        let mut image = |k: u32| -> Option<u32> {
            if let Some(i) = memo.get(&k) {
                return Some(*i);
            }
            let q = axis.reflect3(pos(k));
            let found = if k < base {
                let (near, d) = nodes.partner(&m.positions, q)?;
                (d < tol).then_some(near)
            } else {
                openings.iter().copied().find(|i| pos(*i).distance(q) < tol)
            }?;
            memo.insert(k, found);
            Some(found)
        };
        let mut faces: Vec<usize> = group.iter().flat_map(|g| g.faces.iter().copied()).collect();
        faces.sort_unstable();
        faces.dedup();
        let mut map_all = |v: &[u32]| v.iter().map(|k| image(*k)).collect::<Option<Vec<u32>>>();
        let dropped = map_all(&w.dropped)?;
        let transition = map_all(&w.transition)?;
        let tris = w
            .tris
            .iter()
            .map(|t| Some([image(t[0])?, image(t[2])?, image(t[1])?]))
            .collect::<Option<Vec<_>>>()?;
        for f in &faces {
            self.removed_face[*f] = true;
        }
        Some(GroupWeld { dropped, transition, tris })
    }

    /// The faces around a zone's triangles `tris`: the kept faces of M and the bridges' own
    /// faces that touch them (their edges count towards the zone nodes' valences).
    fn around(
        &self,
        m: &Surface,
        tris: &[[u32; 3]],
        group: &[&GatePatch],
        bridges: &[PlacedBridge],
    ) -> Vec<[u32; 3]> {
        let zone: HashSet<u32> = tris.iter().flatten().copied().collect();
        let touches = |t: &[u32; 3]| t.iter().any(|v| zone.contains(v));
        // M's faces at the zone's vertices, in face order (a bridge's vertices lie past M's).
        let n = m.mesh.vertex_count();
        let mut near: Vec<FaceId> = zone
            .iter()
            .filter(|&&v| (v as usize) < n)
            .flat_map(|&v| m.mesh.vertex_faces(VertexId(v)))
            .filter(|f| !self.removed_face[f.index()])
            .collect();
        near.sort_unstable();
        near.dedup();
        let mut outside: Vec<[u32; 3]> =
            near.into_iter().map(|f| m.mesh.face_vertices(f).map(|v| v.0)).collect();
        for g in group {
            let b0 = g.section[0];
            let tpl = bridges[g.index].surface.mesh.triangles();
            outside.extend(tpl.iter().map(|t| t.map(|i| i + b0)).filter(touches));
        }
        outside
    }

    /// A bridge's faces, oriented against the transition along its wall ring.
    fn add_bridge(&mut self, br: &PlacedBridge, section: &[u32]) {
        let b0 = section[0];
        let mut bt: Vec<[u32; 3]> =
            br.surface.mesh.triangles().iter().map(|t| t.map(|i| i + b0)).collect();
        if same_direction(&self.new_faces, &bt, section[0], section[1]) {
            for t in &mut bt {
                t.swap(1, 2);
            }
        }
        self.kinds.extend(std::iter::repeat_n(1u8, bt.len()));
        self.new_faces.extend(bt);
        self.seams.extend(section.windows(2).map(|w| [w[0], w[1]]));
    }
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
    holes: &[&[u32]],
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
    for lp in std::iter::once(outer).chain(holes.iter().copied()) {
        let hs: Vec<_> = lp.iter().map(|i| add(&mut cdt, *i)).collect::<Result<_, _>>()?;
        for k in 0..hs.len() {
            let (a, b) = (hs[k], hs[(k + 1) % hs.len()]);
            if !cdt.can_add_constraint(a, b) {
                return Err("the opening crosses the patch's rim".into());
            }
            cdt.add_constraint(a, b);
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
fn assemble(
    m: &Surface,
    j: Joined,
    extra: Vec<DVec3>,
    bridges: Vec<std::ops::Range<usize>>,
) -> Result<Welded, WeldError> {
    let Joined { removed_face, dropped, new_faces, kinds, transition, seams } = j;
    let base = m.positions.len();
    let mut map = vec![u32::MAX; base + extra.len()];
    let mut positions = Vec::with_capacity(base + extra.len());
    let mut v_uid = Vec::new();
    let next_v = StableId::next_after(m.mesh.vertex_uids());
    // The passes over every node and face of M in chunks (see `crate::tier`).
    crate::tier::in_chunks(base + extra.len(), |r| {
        for i in r {
            if i < base && dropped[i] {
                continue;
            }
            map[i] = positions.len() as u32;
            positions.push(if i < base { m.positions[i] } else { extra[i - base] });
            v_uid.push(if i < base {
                m.mesh.vertex_uid(VertexId::new(i))
            } else {
                StableId(next_v + (i - base) as u64)
            });
        }
    });
    let (mut tris, mut f_uid) = (Vec::new(), Vec::new());
    crate::tier::in_chunks(m.mesh.face_count(), |r| {
        for f in r.map(FaceId::new).filter(|f| !removed_face[f.index()]) {
            tris.push(m.mesh.face_vertices(f).map(|v| map[v.index()]));
            f_uid.push(m.mesh.face_uid(f));
        }
    });
    let next_f = StableId::next_after(m.mesh.face_uids());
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
