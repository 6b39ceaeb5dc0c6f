//! Full-approximation-scheme (FAS) multigrid over networks that are not wholly nested
//! (Brandt 1977; Trottenberg, Oosterlee and Schueller 2001, ch. 5): the form-finding
//! networks of one plan at successive PTQ levels. Their roof nodes are nested (a level's
//! plan is the one below quadrisected and evened out), their funnel nodes are not (each
//! level's hoops are its own), so the levels exchange data through [`Transfer`]s: by the
//! topology where it holds ([`Row`]), barycentric weights on the nearest triangle of the
//! other level's M_3D elsewhere.
//!
//! Dynamic relaxation (Barnes 1999) alone needs iterations in proportion to the nodes
//! across the net: kinetic damping removes the rough error at once and the smooth error
//! slowly. A V-cycle relaxes the fine level a few steps, hands the residual to the coarser
//! level (R = P^T, force conserving), which solves for the smooth correction in fewer,
//! cheaper iterations, and adds the correction back (P). On the airport at full level
//! (63,884 nodes) form finding needs 763 single-level iterations; with three levels, about a
//! hundred fine iterations and a few hundred on the coarser levels.

use glam::DVec3;

use crate::geom::cells::PartnerCells;

use super::{MultigridSettings, Progress, RelaxError, Relaxation};
use crate::mesh::Mesh;
use crate::smooth::ReferenceSurface;
use crate::topology::mirror::Mirror;
use crate::topology::ptq::LevelRecord;

/// Per-node values of one network interpolated from another's: a sparse matrix with a row
/// of (source node, weight) per target node, the weights summing to 1.
///
/// [`Transfer::nearest`] takes the barycentric weights on the nearest triangle; for a
/// target on a mirror axis, half those and half those of its image carried back by the
/// sources' mirror partners. That makes the transfer commute with the mirror: a node on
/// the axis above a valley has two nearest triangles, one either side, and taking one
/// would move it off the axis. (Elsewhere a node and its image find mirror-image
/// triangles, or a shared edge when they tie.) [`Transfer::prolongation`] and
/// [`Transfer::injection`] are the two directions between nested PTQ levels.
#[derive(Clone, Debug, Default)]
pub struct Transfer {
    /// Where each target's row starts in `entries` (one more than the targets).
    starts: Vec<u32>,
    entries: Vec<(u32, f64)>,
    sources: usize,
}

/// A row of a [`Transfer`] known without a search: a source node taken as it is, or the
/// mean of two (an edge's midpoint one PTQ level up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Row {
    /// The source node's value.
    Node(u32),
    /// The mean of the two source nodes' values.
    Midpoint(u32, u32),
}

impl Row {
    fn entries(self) -> impl Iterator<Item = (u32, f64)> {
        let (first, second) = match self {
            Row::Node(i) => ((i, 1.0), None),
            Row::Midpoint(a, b) => ((a, 0.5), Some((b, 0.5))),
        };
        std::iter::once(first).chain(second)
    }
}

/// The source surface of a [`Transfer`]: its triangles and vertices, searchable.
struct Source<'a> {
    mesh: &'a Mesh,
    x: &'a [DVec3],
    surface: ReferenceSurface,
    /// The vertices by position, for mirror partners (hashed at the first partner asked).
    vertices: std::cell::OnceCell<PartnerCells>,
}

impl<'a> Source<'a> {
    fn new(mesh: &'a Mesh, x: &'a [DVec3]) -> Self {
        let surface = ReferenceSurface::new(mesh, x);
        Self { mesh, x, surface, vertices: std::cell::OnceCell::new() }
    }

    /// Barycentric weights of `p`'s closest point on the nearest triangle (the lowest-
    /// numbered on a tie), found by the surface's own search: the grid's balls of doubling
    /// radius from one cell, which for points on or near the surface is the first ball.
    /// `hint` is the triangle the last point's search found (see
    /// [`ReferenceSurface::nearest_point_near`]: the same answer, found sooner).
    fn stencil(&self, p: DVec3, hint: &std::cell::Cell<u32>) -> [(u32, f64); 3] {
        let Some((t, q)) = self.surface.nearest_point_near(p, hint) else {
            return [(0, 0.0); 3];
        };
        let vs = self.mesh.face_vertices(crate::mesh::FaceId::new(t as usize));
        let corners = vs.map(|v| self.x[v.index()]);
        let w = crate::geom::barycentric(q, corners);
        [0, 1, 2].map(|k| (vs[k].index() as u32, w[k]))
    }

    /// Vertex `v`'s mirror partner, if one lies within `PARTNER_TOLERANCE_M` of its image.
    fn partner(&self, v: u32, axis: &Mirror) -> Option<u32> {
        let tol = crate::topology::mirror::PARTNER_TOLERANCE_M;
        let cells = self.vertices.get_or_init(|| PartnerCells::new(self.x));
        let (w, d) = cells.partner(self.x, axis.reflect3(self.x[v as usize]))?;
        (d < tol).then_some(w)
    }
}

impl Transfer {
    fn from_rows<R: IntoIterator<Item = (u32, f64)>>(
        rows: impl IntoIterator<Item = R>,
        sources: usize,
    ) -> Self {
        let (mut starts, mut entries) = (vec![0], Vec::new());
        for row in rows {
            entries.extend(row);
            starts.push(entries.len() as u32);
        }
        Self { starts, entries, sources }
    }

    /// Each of `points` on the nearest triangle of the surface (`mesh`, `x`), the lowest-
    /// numbered on a tie, by the barycentric coordinates of its closest point there; with
    /// `axis`, averaged with its mirror image's (see [`Transfer`]).
    pub fn nearest(points: &[DVec3], mesh: &Mesh, x: &[DVec3], axis: Option<&Mirror>) -> Self {
        let source = Source::new(mesh, x);
        let tol = crate::topology::mirror::PARTNER_TOLERANCE_M;
        let half = |w: [(u32, f64); 3]| w.map(|(i, w)| (i, 0.5 * w));
        let no_hint = || std::cell::Cell::new(crate::smooth::NO_HINT);
        let (own_hint, image_hint) = (no_hint(), no_hint());
        let rows = points.iter().map(|p| {
            let own = source.stencil(*p, &own_hint);
            let image = axis.filter(|m| m.side(p.truncate()).abs() < tol).and_then(|m| {
                let image = source.stencil(m.reflect3(*p), &image_hint);
                let carried = image.map(|(i, w)| source.partner(i, m).map(|j| (j, w)));
                match carried {
                    [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                    _ => None,
                }
            });
            match image {
                Some(image) => [half(own), half(image)].concat(),
                None => own.to_vec(),
            }
        });
        Self::from_rows(rows, x.len())
    }

    /// [`Transfer::nearest`] for the points `known` has no row for; the rows it gives
    /// (a node that the two levels' shared topology places, see [`Transfer::prolongation`])
    /// are taken as they are. The sources are searchable only if some point needs a search.
    pub fn known_or_nearest(
        points: &[DVec3],
        mesh: &Mesh,
        x: &[DVec3],
        axis: Option<&Mirror>,
        known: &dyn Fn(usize) -> Option<Row>,
    ) -> Self {
        let rows: Vec<Option<Row>> = (0..points.len()).map(known).collect();
        let searched: Vec<DVec3> =
            points.iter().zip(&rows).filter(|(_, r)| r.is_none()).map(|(p, _)| *p).collect();
        let found = (!searched.is_empty()).then(|| Self::nearest(&searched, mesh, x, axis));
        let mut next = found.iter().flat_map(|t| t.rows());
        let rows = rows.into_iter().map(|row| {
            let searched: &[(u32, f64)] =
                if row.is_none() { next.next().unwrap_or(&[]) } else { &[] };
            row.into_iter().flat_map(Row::entries).chain(searched.iter().copied())
        });
        Self::from_rows(rows, x.len())
    }

    /// Coarse to fine between nested PTQ levels (`rec` maps the coarse level to the fine):
    /// coarse nodes keep their values, edge-midpoint nodes take the mean of their edge's.
    pub fn prolongation(rec: &LevelRecord) -> Self {
        let nc = rec.coarse_vertices;
        let own = (0..nc as u32).map(Row::Node);
        let mid = rec
            .edge_parents
            .iter()
            .map(|&[a, b]| Row::Midpoint(a.index() as u32, b.index() as u32));
        Self::from_rows(own.chain(mid).map(Row::entries), nc)
    }

    /// Fine to coarse between nested PTQ levels: each coarse node is the fine node of its
    /// number (the coarse nodes come first on the fine level).
    pub fn injection(rec: &LevelRecord) -> Self {
        let n = rec.coarse_vertices + rec.edge_parents.len();
        Self::from_rows((0..rec.coarse_vertices as u32).map(|i| [(i, 1.0)]), n)
    }

    fn rows(&self) -> impl Iterator<Item = &[(u32, f64)]> {
        self.starts.windows(2).map(|w| &self.entries[w[0] as usize..w[1] as usize])
    }

    /// The source values `v` interpolated at the targets.
    pub fn apply(&self, v: &[DVec3]) -> Vec<DVec3> {
        self.rows().map(|row| row.iter().map(|&(i, a)| v[i as usize] * a).sum()).collect()
    }

    /// The transpose: target values `v` spread onto the sources with the same weights (sums
    /// are kept: a force restricted this way keeps its resultant).
    pub fn spread(&self, v: &[DVec3]) -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; self.sources];
        for (row, x) in self.rows().zip(v) {
            for &(i, a) in row {
                out[i as usize] += *x * a;
            }
        }
        out
    }
}

/// One coarse level: its solver and the transfers to and from the next finer level.
pub struct CoarseLevel {
    /// Dynamic relaxation of the coarse network (its tolerances unused: it runs the steps
    /// it is given).
    pub solver: Relaxation,
    /// Finer level's nodes on this level's M_3D (prolongation P; its transpose restricts).
    pub up: Transfer,
    /// This level's nodes on the finer level's M_3D (the finer form carried down).
    pub down: Transfer,
}

/// FAS multigrid: the finest solver and its coarse levels (next coarser first).
pub struct Fas {
    /// The finest level: its settings judge convergence and cap the iterations.
    pub fine: Relaxation,
    coarse: Vec<CoarseLevel>,
    settings: MultigridSettings,
    cycles: usize,
}

impl Fas {
    /// Multigrid of `fine` over `coarse` (next coarser first).
    pub fn new(fine: Relaxation, coarse: Vec<CoarseLevel>, settings: MultigridSettings) -> Self {
        Self { fine, coarse, settings, cycles: 0 }
    }

    /// V-cycles done.
    pub fn cycles(&self) -> usize {
        self.cycles
    }

    /// Iterations done on the coarse levels, next coarser first.
    pub fn coarse_iterations(&self) -> Vec<usize> {
        self.coarse.iter().map(|c| c.solver.iterations()).collect()
    }

    /// One V-cycle; stops early (and reports it) once the finest level converges.
    pub fn cycle(&mut self) -> Result<Progress, RelaxError> {
        let (pre, post) = (self.settings.pre_smooth, self.settings.post_smooth);
        let p = self.fine.step(pre)?;
        if self.fine.is_converged() || p.status != super::Status::Running {
            return Ok(p);
        }
        if let Some((first, rest)) = self.coarse.split_first_mut() {
            correct(&mut self.fine, first, rest, &self.settings)?;
        }
        self.cycles += 1;
        self.fine.step(post)
    }
}

/// The coarse correction of `fine` from `level` (and the levels below it, `rest`): carries
/// the form down, solves there with the load tau = R r_fine - r_coarse(form carried down),
/// adds the prolonged change to `fine`.
fn correct(
    fine: &mut Relaxation,
    level: &mut CoarseLevel,
    rest: &mut [CoarseLevel],
    settings: &MultigridSettings,
) -> Result<(), RelaxError> {
    let x_fine = fine.positions().to_vec();
    let restricted = level.up.spread(fine.residual());
    let c = &mut level.solver;
    c.set_extra_loads(&[])?;
    c.set_positions(&level.down.apply(&x_fine))?;
    let x0 = c.positions().to_vec();
    let tau: Vec<DVec3> = restricted.iter().zip(c.residual()).map(|(a, b)| *a - *b).collect();
    c.set_extra_loads(&tau)?;
    match rest.split_first_mut() {
        None => run(c, settings.coarsest_iterations)?,
        Some((next, below)) => {
            run(c, settings.pre_smooth)?;
            correct(c, next, below, settings)?;
            run(c, settings.post_smooth)?;
        }
    }
    let delta: Vec<DVec3> = c.positions().iter().zip(&x0).map(|(a, b)| *a - *b).collect();
    let mut change = level.up.apply(&delta);
    fine.mask_supported(&mut change);
    let moved: Vec<DVec3> = x_fine.iter().zip(&change).map(|(a, b)| *a + *b).collect();
    fine.set_positions(&moved)
}

/// `n` more steps of a coarse level, or fewer should it reach its own tolerance (a coarse
/// solver's iteration cap counts per cycle, not in all).
fn run(c: &mut Relaxation, n: usize) -> Result<(), RelaxError> {
    c.set_max_iterations(c.iterations().saturating_add(n));
    c.step(n).map(|_| ())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    /// A curved hexagonal patch (z = a quadratic bowl), symmetric about the x axis.
    fn bowl(rings: u32, edge: f64) -> crate::topology::Surface {
        let mut s = crate::topology::hex_patch(rings, edge).unwrap();
        for p in &mut s.positions {
            p.z = 0.02 * (p.x * p.x + p.y * p.y);
        }
        s
    }

    #[test]
    fn a_transfer_reproduces_linear_fields_and_keeps_sums() {
        let (coarse, fine) = (bowl(4, 2.0), bowl(8, 1.0));
        let t = Transfer::nearest(&fine.positions, &coarse.mesh, &coarse.positions, None);
        let field = |p: DVec3| DVec3::new(1.0 + 2.0 * p.x - p.y, 3.0 * p.y, -0.5 * p.x);
        let values: Vec<DVec3> = coarse.positions.iter().map(|p| field(*p)).collect();
        // The fine nodes inside the coarse patch sit near its facets: interpolating the
        // field of the plan coordinates gives it at their closest points, within the bowl's
        // sag over a facet.
        for (p, v) in fine.positions.iter().zip(t.apply(&values)) {
            if p.truncate().length() < 6.0 {
                assert!(v.distance(field(*p)) < 0.2, "at {p}: {v} against {}", field(*p));
            }
        }
        let loads: Vec<DVec3> = (0..fine.positions.len()).map(|i| DVec3::splat(i as f64)).collect();
        let total: DVec3 = loads.iter().sum();
        let spread: DVec3 = t.spread(&loads).iter().sum();
        assert!((total - spread).length() < 1e-9 * total.length());
    }

    /// Known rows are taken as they are, in place; the other points get the rows a search
    /// gives them, as if searched alone; with every row known, nothing is searched.
    #[test]
    fn known_rows_are_kept_and_the_others_searched() {
        let (coarse, fine) = (bowl(4, 2.0), bowl(8, 1.0));
        let (mesh, x) = (&coarse.mesh, &coarse.positions);
        let known = |i: usize| match i % 3 {
            0 => Some(Row::Node(i as u32 % 7)),
            1 => Some(Row::Midpoint(1, 2)),
            _ => None,
        };
        let t = Transfer::known_or_nearest(&fine.positions, mesh, x, None, &known);
        let searched: Vec<DVec3> = fine.positions.iter().skip(2).step_by(3).copied().collect();
        let alone = Transfer::nearest(&searched, mesh, x, None);
        let mut alone_rows = alone.rows();
        for (i, row) in t.rows().enumerate() {
            let want = known(i).map_or_else(
                || alone_rows.next().unwrap().to_vec(),
                |r| r.entries().collect::<Vec<_>>(),
            );
            assert_eq!(row, want.as_slice(), "row {i}");
        }
        let all = Transfer::known_or_nearest(&fine.positions, mesh, x, None, &|i| {
            Some(Row::Node(i as u32 % 5))
        });
        assert_eq!(all.entries.len(), fine.positions.len());
        assert_eq!(all.sources, x.len());
    }

    /// A saddle across the x axis (a valley across it, a ridge along it): a fine node on
    /// the axis lies above the coarse valley, equally near the facets either side of it.
    fn saddle(rings: u32, edge: f64) -> crate::topology::Surface {
        let mut s = crate::topology::hex_patch(rings, edge).unwrap();
        for p in &mut s.positions {
            p.z = 0.05 * (p.y * p.y - p.x * p.x);
        }
        s
    }

    #[test]
    fn a_transfer_with_a_mirror_commutes_with_it() {
        let (coarse, fine) = (saddle(4, 2.0), saddle(8, 1.0));
        let axis = Mirror::new(DVec2::ZERO, DVec2::X).unwrap();
        let t = Transfer::nearest(&fine.positions, &coarse.mesh, &coarse.positions, Some(&axis));
        // A mirror-symmetric field (reflected vectors at reflected nodes).
        let field = |p: DVec3| DVec3::new(p.x * p.x, p.y * (1.0 + p.x), p.y * p.y + p.x);
        let values: Vec<DVec3> = coarse.positions.iter().map(|p| field(*p)).collect();
        let out = t.apply(&values);
        for (i, p) in fine.positions.iter().enumerate() {
            let j = fine.positions.iter().position(|q| q.distance(axis.reflect3(*p)) < 1e-9);
            let j = j.expect("the patch is symmetric");
            let image = DVec3::new(out[j].x, -out[j].y, out[j].z);
            assert!(out[i].distance(image) < 1e-12, "node {i}: {} against {image}", out[i]);
        }
    }
}
