//! Dynamic relaxation with kinetic damping (Barnes 1999), stepped from outside.
//!
//! Leapfrog with unit time step: v(t + 1/2) = d v(t - 1/2) + R(t) / m, x(t + 1) = x(t) +
//! v(t + 1/2), d = 1 for kinetic damping, d < 1 for viscous damping. Fictitious masses
//! m_i = (lambda / 2) S_i, S_i the sum over the node's bars of k + q + |T| / L plus its anchor
//! stiffness: by Gershgorin's theorem the largest eigenvalue of M^-1 K is at most 4 / lambda
//! (<= 4 when lambda >= 1), the leapfrog stability limit for dt = 1.
//!
//! Kinetic damping: when the kinetic energy drops, its peak has just passed; positions go
//! back to the peak estimate x* = x(t + 1) - 3/2 v(t + 1/2) + R(t) / (2 m) (Barnes 1999,
//! eq. 12), velocities are reset, and the next step restarts with v(1/2) = R / (2 m).
//!
//! The inner loop is the product (it runs on one thread in a browser tab), so its layout
//! is chosen for memory traffic:
//! - nodes are renumbered internally in Cuthill-McKee order ([`Network::locality_order`]),
//!   so the positions a node gathers are mostly in cache; every method takes and returns
//!   the network's order;
//! - one node-centric pass per iteration computes each node's residual from its own bars
//!   (compressed rows, see `Star`) and moves the node at once, writing into double
//!   buffers; the residual is never stored, and the kinetic-damping correction reads the
//!   previous state from the back buffers;
//! - force-density nets stream only the neighbour indices (one k + q for all bars when it
//!   is uniform); nets with rest lengths first compute T / L once per bar;
//! - supported and anchored nodes are handled between runs of plain nodes, so the fast
//!   path has no branches and, with every array sliced to the run, no bounds checks but
//!   the neighbour gather.
//!
//! Nothing is allocated per iteration.

use glam::DVec3;
use serde::Serialize;

use super::network::{Constraint, Network, NetworkError};
use crate::geom::fmax;
use crate::mesh::adjacency::Adjacency;

/// Solver settings; defaults suit form finding in metres and newtons.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Stop after this many iterations.
    pub max_iterations: usize,
    /// Converged when the largest nodal residual is below this (N).
    pub tolerance: f64,
    /// Or when the residual norm over the applied-load norm is below this.
    pub relative_tolerance: f64,
    /// Kinetic damping (Barnes); false uses viscous damping only.
    pub kinetic_damping: bool,
    /// Velocity kept per step: 1 for none (kinetic damping), e.g. 0.98 for viscous.
    pub viscous_damping: f64,
    /// lambda in m_i = lambda S_i / 2 (at least 1 for stability).
    pub mass_factor: f64,
    /// Recompute area loads every this many iterations (1 = every iteration).
    pub area_load_every: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            max_iterations: 10_000,
            tolerance: 1e-6,
            relative_tolerance: 1e-9,
            kinetic_damping: true,
            viscous_damping: 1.0,
            mass_factor: 1.2,
            area_load_every: 1,
        }
    }
}

/// Why the solver stopped (or that it has not).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Status {
    /// Still iterating.
    Running,
    /// Residual below tolerance.
    Converged,
    /// Iteration cap reached.
    MaxIterations,
}

/// What the solver reports after each call to [`Relaxation::step`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Progress {
    /// Iterations done so far.
    pub iteration: usize,
    /// Largest nodal residual (N).
    pub residual: f64,
    /// Residual norm / applied-load norm.
    pub relative_residual: f64,
    /// Kinetic energy after the last step.
    pub kinetic_energy: f64,
    /// Kinetic-energy peaks (resets) so far.
    pub resets: usize,
    /// Wall time since the relaxation was created (ms; `web_time`, so also in a browser).
    pub elapsed_ms: f64,
    /// Status.
    pub status: Status,
}

/// Why relaxation failed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RelaxError {
    /// The network is invalid.
    #[error("network: {0}")]
    Network(#[from] NetworkError),
    /// A setting is out of range.
    #[error("settings.{0} is out of range: {1}")]
    Setting(&'static str, &'static str),
    /// The iteration produced NaN or infinity.
    #[error(
        "diverged at iteration {iteration}: node {node} has a non-finite residual or position"
    )]
    Diverged {
        /// The iteration.
        iteration: usize,
        /// The first bad node.
        node: u32,
    },
}

impl Progress {
    /// Before the first step.
    const START: Self = Self {
        iteration: 0,
        residual: f64::INFINITY,
        relative_residual: f64::INFINITY,
        kinetic_energy: 0.0,
        resets: 0,
        elapsed_ms: 0.0,
        status: Status::Running,
    };
}

fn check_settings(settings: &Settings) -> Result<(), RelaxError> {
    if !(settings.mass_factor >= 1.0 && settings.mass_factor.is_finite()) {
        return Err(RelaxError::Setting("mass_factor", "at least 1 (stability)"));
    }
    if !(settings.viscous_damping > 0.0 && settings.viscous_damping <= 1.0) {
        return Err(RelaxError::Setting("viscous_damping", "in (0, 1]"));
    }
    if !(settings.tolerance >= 0.0 && settings.relative_tolerance >= 0.0) {
        return Err(RelaxError::Setting("tolerance", "non-negative"));
    }
    Ok(())
}

/// Bars by (lower end, upper end, index): a counting sort by the lower end, then the few
/// bars of each lower end by their upper end. Entry e is the network's bar index.
fn bar_order(net: &Network) -> Vec<u32> {
    let n = net.nodes.len();
    let mut start = vec![0u32; n + 1];
    for &[a, b] in &net.bars {
        start[a.min(b) as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut order = vec![0u32; net.bars.len()];
    let mut fill = start.clone();
    for (e, &[a, b]) in net.bars.iter().enumerate() {
        let lo = a.min(b) as usize;
        order[fill[lo] as usize] = e as u32;
        fill[lo] += 1;
    }
    // In chunks (see `crate::tier`): one pass over every node of the full model.
    crate::tier::in_chunks(n, |r| {
        for i in r {
            order[start[i] as usize..start[i + 1] as usize]
                .sort_by_key(|&e| net.bars[e as usize][0].max(net.bars[e as usize][1]));
        }
    });
    order
}

/// Normal pressure per area-load face: the uniform pressure plus its patches.
fn face_pressures(al: &super::network::AreaLoads) -> Vec<f64> {
    let mut p = vec![al.pressure; al.faces.len()];
    for patch in &al.patches {
        for &f in &patch.faces {
            p[f as usize] += patch.pressure;
        }
    }
    p
}

/// A relaxation in progress: owns positions, velocities and scratch buffers; stepped by
/// the caller (CLI loop or Web Worker) so progress can be shown and the solve cancelled.
pub struct Relaxation {
    settings: Settings,
    /// Positions in the internal (locality) order.
    x: Vec<DVec3>,
    /// Positions and the residual in the network's order, refreshed after each call.
    out: Vec<DVec3>,
    r_out: Vec<DVec3>,
    /// Internal node k is network node `order[k]`.
    order: Vec<u32>,
    v: Vec<DVec3>,
    /// The other half of the double buffers: a step reads x(t), v(t - 1/2) and writes
    /// x(t + 1), v(t + 1/2) here, then the two swap, so after a step these hold the
    /// previous state (what the kinetic-damping correction needs).
    x_back: Vec<DVec3>,
    v_back: Vec<DVec3>,
    /// The masked residual, filled by [`Relaxation::residual`] (the step does not store it).
    r: Vec<DVec3>,
    /// Nodes with a support or an anchor, ascending, with their axis mask and anchor (the
    /// summed stiffness and the stiffness-weighted target): the step's fast path skips them.
    special: Vec<Special>,
    /// (1 / m, m) per node, side by side so the node pass loads both at once and needs
    /// no division for the kinetic energy.
    inv_mass: Vec<[f64; 2]>,
    /// Bars in the internal order (by their lower end's internal index, for locality);
    /// internal bar e is the network's bar `bar_order[e]`.
    bar_a: Vec<u32>,
    bar_b: Vec<u32>,
    bar_order: Vec<u32>,
    /// T / L per internal bar at the current positions (springs with rest length or
    /// prestress only; force-density nets need none).
    t_over_l: Vec<f64>,
    /// The bars around each node, for the node-centric force pass.
    star: Star,
    /// Whether every bar has zero rest length and prestress (force density only), so the
    /// bar force is (k + q) times the bar vector and needs no square root.
    linear: bool,
    /// k + q per bar.
    kq: Vec<f64>,
    /// p - k L0 per bar.
    c: Vec<f64>,
    nodal: Vec<DVec3>,
    /// Applied loads at the current form (unmasked: the node pass masks supported axes).
    external: Vec<DVec3>,
    /// Extra nodal loads set from outside (the coarse-level correction of multigrid).
    extra: Vec<DVec3>,
    network_area: Option<super::network::AreaLoads>,
    /// Normal pressure per area-load face over 6: the uniform pressure plus its patches.
    face_pressure: Vec<f64>,
    sliding: Vec<(u32, u32)>,
    geometry: Vec<Constraint>,
    load_norm: f64,
    /// The positions moved since the loads were last assembled (area loads follow them).
    loads_stale: bool,
    /// The extra loads changed since: the loads must be assembled before they are used.
    loads_pending: bool,
    iteration: usize,
    ke_prev: f64,
    restart: bool,
    resets: usize,
    last: Progress,
    started: web_time::Instant,
}

impl Relaxation {
    /// Validates the network and prepares the solver at the network's start positions.
    pub fn new(net: &Network, settings: &Settings) -> Result<Self, RelaxError> {
        net.validate()?;
        check_settings(settings)?;
        // Internally the nodes are in a cache-friendly order; every method takes and gives
        // them in the network's order.
        let order = net.locality_order();
        let net = &net.renumbered(&order);
        let n = net.nodes.len();
        let nodal = if net.loads.is_empty() { vec![DVec3::ZERO; n] } else { net.loads.clone() };
        let bar_order = bar_order(net);
        let e = |e: &u32| *e as usize;
        // The passes over every bar in chunks (see `crate::tier`).
        let kq: Vec<f64> = crate::tier::collect(
            bar_order.iter().map(e).map(|e| net.stiffness[e] + net.force_density[e]),
        );
        let c: Vec<f64> = crate::tier::collect(
            bar_order
                .iter()
                .map(e)
                .map(|e| net.prestress[e] - net.stiffness[e] * net.rest_length[e]),
        );
        let ends = crate::tier::collect(bar_order.iter().map(|&e| net.bars[e as usize]));
        let linear = c.iter().all(|&c| c == 0.0);
        let mut r = Self {
            settings: settings.clone(),
            x: net.nodes.clone(),
            out: Vec::new(),
            r_out: Vec::new(),
            order,
            v: vec![DVec3::ZERO; n],
            x_back: net.nodes.clone(),
            v_back: vec![DVec3::ZERO; n],
            special: Special::collect(net),
            r: vec![DVec3::ZERO; n],
            inv_mass: vec![[0.0; 2]; n],
            bar_a: ends.iter().map(|b| b[0]).collect(),
            bar_b: ends.iter().map(|b| b[1]).collect(),
            star: Star::new(n, &ends, &kq),
            t_over_l: if linear { Vec::new() } else { vec![0.0; bar_order.len()] },
            bar_order,
            linear,
            kq,
            c,
            nodal,
            external: vec![DVec3::ZERO; n],
            extra: Vec::new(),
            network_area: net.area_loads.clone(),
            face_pressure: net.area_loads.as_ref().map_or(Vec::new(), face_pressures),
            sliding: net.sliding.clone(),
            geometry: net.constraint_geometry.clone(),
            load_norm: 0.0,
            loads_stale: true,
            loads_pending: true,
            iteration: 0,
            ke_prev: 0.0,
            restart: true,
            resets: 0,
            last: Progress::START,
            started: web_time::Instant::now(),
        };
        r.order_area_loads();
        for &(node, g) in &r.sliding {
            r.x[node as usize] = r.geometry[g as usize].project(r.x[node as usize]);
        }
        r.update_external();
        r.update_masses();
        r.sync_out();
        Ok(r)
    }

    /// Area-load faces by their lowest corner, so the load pass scatters into nearby nodes;
    /// the patches are already folded into `face_pressure`, which keeps 1/6 of the pressure
    /// (a third of half the cross product goes to each corner).
    fn order_area_loads(&mut self) {
        let Some(al) = &mut self.network_area else { return };
        // Each face's key (its sorted corners) computed once; with the face's index in the
        // key the unstable sort orders as a stable sort by corners would.
        let mut keyed: Vec<([u32; 3], usize)> = (al.faces.iter().enumerate())
            .map(|(f, t)| {
                let mut t = *t;
                t.sort_unstable();
                (t, f)
            })
            .collect();
        keyed.sort_unstable();
        let idx: Vec<usize> = keyed.into_iter().map(|(_, f)| f).collect();
        al.faces = idx.iter().map(|&f| al.faces[f]).collect();
        self.face_pressure = idx.iter().map(|&f| self.face_pressure[f] / 6.0).collect();
        al.patches.clear();
    }

    /// Starts from other positions (a previous solution: warm start for what-if edits).
    pub fn set_positions(&mut self, x: &[DVec3]) -> Result<(), RelaxError> {
        if x.len() != self.x.len() {
            return Err(NetworkError::Length {
                field: "positions",
                got: x.len(),
                expected: self.x.len(),
            }
            .into());
        }
        if let Some(i) = x.iter().position(|p| !p.is_finite()) {
            return Err(NetworkError::NonFinite { field: "positions", element: i }.into());
        }
        for (xk, &o) in self.x.iter_mut().zip(&self.order) {
            *xk = x[o as usize];
        }
        for &(node, g) in &self.sliding {
            self.x[node as usize] = self.geometry[g as usize].project(self.x[node as usize]);
        }
        self.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
        self.restart = true;
        self.ke_prev = 0.0;
        self.last.status = Status::Running;
        self.loads_stale = true;
        self.update_external();
        self.update_masses();
        self.sync_out();
        Ok(())
    }

    /// Copies the positions into the network's order for [`Relaxation::positions`].
    fn sync_out(&mut self) {
        self.out.resize(self.x.len(), DVec3::ZERO);
        for (&o, &x) in self.order.iter().zip(&self.x) {
            self.out[o as usize] = x;
        }
    }

    /// Changes the iteration cap (counted from the start of this relaxation), so a caller
    /// can keep stepping after a cap was reached.
    pub fn set_max_iterations(&mut self, n: usize) {
        self.settings.max_iterations = n;
        if self.last.status == Status::MaxIterations && self.iteration < n {
            self.last.status = Status::Running;
        }
    }

    /// Adds extra nodal loads (N) to the applied loads, replacing earlier extra loads; an
    /// empty slice removes them. Used by multigrid for the coarse-level correction.
    pub fn set_extra_loads(&mut self, extra: &[DVec3]) -> Result<(), RelaxError> {
        if !extra.is_empty() && extra.len() != self.x.len() {
            return Err(NetworkError::Length {
                field: "extra loads",
                got: extra.len(),
                expected: self.x.len(),
            }
            .into());
        }
        self.extra.clear();
        self.extra.extend(self.order.iter().take(extra.len()).map(|&o| extra[o as usize]));
        // Assembled when next used: a coarse level's loads are cleared, then its positions set.
        self.loads_pending = true;
        Ok(())
    }

    /// The residual (applied loads plus bar and anchor forces, zero on supported axes) at
    /// the current positions.
    pub fn residual(&mut self) -> &[DVec3] {
        self.update_external();
        self.forces();
        self.r_out.resize(self.r.len(), DVec3::ZERO);
        for (&o, &r) in self.order.iter().zip(&self.r) {
            self.r_out[o as usize] = r;
        }
        &self.r_out
    }

    /// Zeroes the supported axes of a per-node vector (corrections must not move supports).
    pub fn mask_supported(&self, v: &mut [DVec3]) {
        for s in &self.special {
            if let Some(x) = v.get_mut(self.order[s.node as usize] as usize) {
                *x *= s.free;
            }
        }
    }

    /// Iterations done so far.
    pub fn iterations(&self) -> usize {
        self.iteration
    }

    /// Current positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.out
    }

    /// Bar tensions T = (k + q) L + p - k L0 (N) at the current positions, per network bar.
    pub fn bar_forces(&self) -> Vec<f64> {
        let mut t = vec![0.0; self.bar_a.len()];
        for (e, &o) in self.bar_order.iter().enumerate() {
            let (a, b) = (self.bar_a[e] as usize, self.bar_b[e] as usize);
            t[o as usize] = self.kq[e] * self.x[b].distance(self.x[a]) + self.c[e];
        }
        t
    }

    /// Whether the last step met the tolerance.
    pub fn is_converged(&self) -> bool {
        self.last.status == Status::Converged
    }

    /// The last progress record.
    pub fn progress(&self) -> Progress {
        self.last
    }

    /// The applied loads at the current form: nodal loads plus area loads over tributary
    /// areas (a third of each face to each corner); and the norm of their free components.
    /// Nothing to do when neither the extra loads nor, with area loads, the positions
    /// changed since the last time (the same loads, bit for bit).
    fn update_external(&mut self) {
        let area = self.network_area.is_some();
        if !(self.loads_pending || (area && self.loads_stale)) {
            return;
        }
        (self.loads_pending, self.loads_stale) = (false, false);
        self.external.copy_from_slice(&self.nodal);
        for (e, x) in self.external.iter_mut().zip(&self.extra) {
            *e += *x;
        }
        if let Some(al) = &self.network_area {
            let g6 = DVec3::from(al.gravity) / 6.0;
            for (t, &p6) in al.faces.iter().zip(&self.face_pressure) {
                let [a, b, c] = t.map(|i| self.x[i as usize]);
                let cross = (b - a).cross(c - a); // |cross| = 2 area, along the normal
                let force = g6 * cross.length() + cross * p6; // a third of (g A + p A n)
                for &i in t {
                    self.external[i as usize] += force;
                }
            }
        }
        // Only supported nodes have masked axes (the node pass masks their residual).
        let (mut load2, mut lo) = (0.0, 0);
        for s in self.special.iter().map(Some).chain([None]) {
            let hi = s.map_or(self.external.len(), |s| s.node as usize);
            load2 += self.external[lo..hi].iter().map(|e| e.length_squared()).sum::<f64>();
            if let Some(s) = s {
                load2 += (self.external[hi] * s.free).length_squared();
                lo = hi + 1;
            }
        }
        self.load_norm = load2.sqrt();
    }

    /// Residuals at the current positions (into `self.r`); returns (max norm, sum of squares).
    fn forces(&mut self) -> (f64, f64) {
        let (max2, sum2) = self.gather();
        (max2.sqrt(), sum2)
    }

    /// The masked residual at the current positions into `self.r`; returns its (max squared
    /// norm, sum of squared norms).
    fn gather(&mut self) -> (f64, f64) {
        self.tensions();
        let mut out = Pass {
            x: &self.x,
            external: &self.external,
            inv_mass: &self.inv_mass,
            v: &self.v,
            r: &mut self.r,
            x_next: &mut [],
            v_next: &mut [],
            first: false,
            damp: 0.0,
        };
        let (max2, sum2, _) = self.star.run::<false>(&mut out, &self.special, &self.t_over_l);
        (max2, sum2)
    }

    /// T / L = (k + q) + (p - k L0) / L per bar, one square root and one division each
    /// (nothing to do for force-density nets, whose T / L is k + q). Two loops: the squared
    /// lengths (gathering the ends), then the roots and quotients over contiguous arrays,
    /// which compile to two-lane vector instructions (exact IEEE lanes, so the same bits).
    fn tensions(&mut self) {
        if self.linear {
            return;
        }
        let x = &self.x;
        for (t, (&a, &b)) in self.t_over_l.iter_mut().zip(self.bar_a.iter().zip(&self.bar_b)) {
            *t = (x[b as usize] - x[a as usize]).length_squared();
        }
        for (t, (&kq, &c)) in self.t_over_l.iter_mut().zip(self.kq.iter().zip(&self.c)) {
            *t = kq + c / t.sqrt();
        }
    }

    /// m_i = lambda S_i / 2 from the current tensions (S_i sums k + q + |T| / L).
    fn update_masses(&mut self) {
        let mut s = vec![0.0; self.x.len()];
        for (e, (&a, &b)) in self.bar_a.iter().zip(&self.bar_b).enumerate() {
            let len = fmax(self.x[b as usize].distance(self.x[a as usize]), 1e-12);
            let stiff = self.kq[e] + (self.kq[e] + self.c[e] / len).abs();
            s[a as usize] += stiff;
            s[b as usize] += stiff;
        }
        for sp in &self.special {
            s[sp.node as usize] += sp.kappa;
        }
        let lambda = self.settings.mass_factor;
        for (m, &stiff) in self.inv_mass.iter_mut().zip(&s) {
            // A node with no stiffness at all (held only by a plane, say) gets unit mass.
            let mass = 0.5 * lambda * stiff;
            *m = if mass > 0.0 { [1.0 / mass, mass] } else { [1.0; 2] };
        }
    }

    fn first_bad(&self) -> u32 {
        let k = (0..self.x.len())
            .find(|&i| !(self.x[i].is_finite() && self.x_back[i].is_finite()))
            .unwrap_or(0);
        self.order[k]
    }

    /// One node-centric pass: each node's residual, its norms and the leapfrog move, into
    /// the back buffers. Returns the largest squared residual, their sum and twice the
    /// kinetic energy of the move.
    fn node_pass(&mut self, damp: f64) -> (f64, f64, f64) {
        let first = self.restart;
        self.tensions();
        let mut pass = Pass {
            x: &self.x,
            external: &self.external,
            inv_mass: &self.inv_mass,
            v: &self.v,
            r: &mut [],
            x_next: &mut self.x_back,
            v_next: &mut self.v_back,
            first,
            damp,
        };
        self.star.run::<true>(&mut pass, &self.special, &self.t_over_l)
    }

    /// Kinetic damping: the peak has passed, so back to the peak estimate and reset the
    /// velocities. Barnes's x* = x(t+1) - 3/2 v(t+1/2) + R(t) / 2m, with x(t+1) = x(t) +
    /// v(t+1/2) and R(t) / m = v(t+1/2) - d v(t-1/2), is x(t) - d v(t-1/2) / 2: the back
    /// buffers. (Never on the first step after a restart, where ke_prev = 0.)
    fn back_to_peak(&mut self, damp: f64) {
        for ((x, v), (x0, v0)) in
            self.x.iter_mut().zip(self.v.iter_mut()).zip(self.x_back.iter().zip(&self.v_back))
        {
            *x = *x0 - *v0 * (0.5 * damp);
            *v = DVec3::ZERO;
        }
        self.ke_prev = 0.0;
        self.restart = true;
        self.resets += 1;
        // Tensions changed since the start: refresh the masses for stability.
        self.update_masses();
    }

    /// Sliding nodes back onto their geometry, keeping only the velocity along it.
    fn project_sliding(&mut self) {
        for &(node, g) in &self.sliding {
            let i = node as usize;
            let projected = self.geometry[g as usize].project(self.x[i]);
            let normal = self.x[i] - projected;
            if normal.length_squared() > 0.0 {
                let nn = normal.normalize();
                let vn = self.v[i].dot(nn);
                self.v[i] -= nn * vn;
            }
            self.x[i] = projected;
        }
    }

    /// One node-centric pass: each node's residual, its norms and the leapfrog move, into
    /// the back buffers (should the residual prove converged, they are not swapped in: the
    /// move is undone). Returns the largest residual, the relative residual and the kinetic
    /// energy of the move.
    fn measured_pass(&mut self, damp: f64) -> Result<(f64, f64, f64), RelaxError> {
        let (max2, sum2, ke) = self.node_pass(damp);
        if !sum2.is_finite() {
            self.sync_out();
            return Err(RelaxError::Diverged { iteration: self.iteration, node: self.first_bad() });
        }
        let rel = if self.load_norm > 0.0 { sum2.sqrt() / self.load_norm } else { f64::INFINITY };
        Ok((max2.sqrt(), rel, ke))
    }

    /// Whether residuals (largest, relative) meet either tolerance.
    fn converged(&self, max_r: f64, rel: f64) -> bool {
        max_r <= self.settings.tolerance || rel <= self.settings.relative_tolerance
    }

    /// Runs up to `n` iterations (fewer if it converges) and reports progress.
    pub fn step(&mut self, n: usize) -> Result<Progress, RelaxError> {
        let kinetic = self.settings.kinetic_damping;
        let damp = self.settings.viscous_damping;
        for _ in 0..n {
            if self.iteration >= self.settings.max_iterations {
                self.last.status = Status::MaxIterations;
                break;
            }
            let area = self.network_area.is_some();
            let fresh = area && self.iteration % self.settings.area_load_every.max(1) == 0;
            if fresh || self.loads_pending {
                self.update_external();
            }
            let (mut max_r, mut rel, mut ke) = self.measured_pass(damp)?;
            // Convergence is judged on loads of the current form: stale area loads are
            // assembled again and the pass repeated first.
            if area && !fresh && self.converged(max_r, rel) {
                self.update_external();
                (max_r, rel, ke) = self.measured_pass(damp)?;
            }
            self.last = Progress {
                iteration: self.iteration,
                residual: max_r,
                relative_residual: rel,
                kinetic_energy: self.ke_prev,
                resets: self.resets,
                elapsed_ms: self.started.elapsed().as_secs_f64() * 1e3,
                status: Status::Running,
            };
            if self.converged(max_r, rel) {
                self.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
                self.restart = true;
                self.ke_prev = 0.0;
                self.last.status = Status::Converged;
                self.sync_out();
                return Ok(self.last);
            }
            let ke = 0.5 * ke;
            std::mem::swap(&mut self.x, &mut self.x_back);
            std::mem::swap(&mut self.v, &mut self.v_back);
            self.loads_stale = true;
            self.restart = false;
            self.iteration += 1;
            if kinetic && ke < self.ke_prev {
                self.back_to_peak(damp);
            } else {
                self.ke_prev = ke;
            }
            self.project_sliding();
        }
        if self.iteration >= self.settings.max_iterations && self.last.status == Status::Running {
            self.last.status = Status::MaxIterations;
        }
        self.last.resets = self.resets;
        self.last.elapsed_ms = self.started.elapsed().as_secs_f64() * 1e3;
        self.sync_out();
        Ok(self.last)
    }
}

/// The bars around each node in compressed rows: node i's bar ends are
/// `offset[i]..offset[i + 1]`, by bar, each with the node at its other end, the bar and,
/// for force-density nets, its k + q.
struct Star {
    offset: Vec<u32>,
    other: Vec<u32>,
    bar: Vec<u32>,
    /// k + q per bar end; one entry when every bar has the same value, so the pass streams
    /// only `other` (the usual case: a uniform force density or stiffness).
    kq: Vec<f64>,
}

/// A node the fast path skips: its axis mask (1 free, 0 supported) and its anchor spring
/// (summed stiffness, stiffness-weighted target; zero stiffness for none).
#[derive(Clone, Copy, Debug)]
struct Special {
    node: u32,
    free: DVec3,
    kappa: f64,
    target: DVec3,
}

impl Special {
    fn collect(net: &Network) -> Vec<Special> {
        let mut m = std::collections::BTreeMap::new();
        for s in &net.supports {
            let e = m.entry(s.node).or_insert(Special {
                node: s.node,
                free: DVec3::ONE,
                kappa: 0.0,
                target: DVec3::ZERO,
            });
            for (axis, &fixed) in s.axes.iter().enumerate() {
                if fixed {
                    e.free[axis] = 0.0;
                }
            }
        }
        // Anchors on one node add up: sum k_a (t_a - x) = K (t - x), t = sum k_a t_a / K.
        for a in &net.anchors {
            let e = m.entry(a.node).or_insert(Special {
                node: a.node,
                free: DVec3::ONE,
                kappa: 0.0,
                target: DVec3::ZERO,
            });
            e.kappa += a.stiffness;
            e.target += DVec3::from(a.target) * a.stiffness;
        }
        for e in m.values_mut() {
            e.target = if e.kappa > 0.0 { e.target / e.kappa } else { DVec3::ZERO };
        }
        m.into_values().collect()
    }
}

/// The arrays one node-centric pass reads and writes. With `MOVE` it writes x(t + 1) and
/// v(t + 1/2) into `x_next` and `v_next`; without, the masked residual into `r`.
struct Pass<'a> {
    x: &'a [DVec3],
    external: &'a [DVec3],
    inv_mass: &'a [[f64; 2]],
    v: &'a [DVec3],
    r: &'a mut [DVec3],
    x_next: &'a mut [DVec3],
    v_next: &'a mut [DVec3],
    first: bool,
    damp: f64,
}

/// A per-bar-end coefficient: the same for all, or one each.
trait Coef: Copy {
    fn at(self, k: usize) -> f64;
}
#[derive(Clone, Copy)]
struct Same(f64);
impl Coef for Same {
    #[inline(always)]
    fn at(self, _: usize) -> f64 {
        self.0
    }
}
#[derive(Clone, Copy)]
struct Each<'a>(&'a [f64]);
impl Coef for Each<'_> {
    #[inline(always)]
    fn at(self, k: usize) -> f64 {
        self.0[k]
    }
}
/// T / L per bar, looked up through each end's bar.
#[derive(Clone, Copy)]
struct ByBar<'a>(&'a [f64], &'a [u32]);
impl Coef for ByBar<'_> {
    #[inline(always)]
    fn at(self, k: usize) -> f64 {
        self.0[self.1[k] as usize]
    }
}

impl Star {
    fn new(n: usize, bars: &[[u32; 2]], kq_bar: &[f64]) -> Self {
        let Adjacency { offset, other, bar } = Adjacency::new(n, bars.iter().copied());
        let mut kq: Vec<f64> = bar.iter().map(|&e| kq_bar[e as usize]).collect();
        if kq.windows(2).all(|w| w[0].to_bits() == w[1].to_bits()) {
            kq.truncate(1);
        }
        Self { offset, other, bar, kq }
    }

    /// One pass over the nodes (see [`Pass`]); returns (max squared residual, sum of
    /// squared residuals, sum of m |v|^2).
    ///
    /// Node-centric: each node sums the forces of its own bars, gathering its neighbours'
    /// positions, and moves at once, so the residual is never stored and each node's data
    /// is touched once per iteration; a bar-centric pass would scatter into both ends and
    /// need a second pass over the nodes. The loop is bound by memory traffic, not
    /// arithmetic, so every bar being evaluated from both of its ends costs little; both
    /// ends use the same bar vector with opposite sign, so the two forces are exact
    /// negatives (IEEE subtraction is antisymmetric). Supported and anchored nodes are
    /// handled between runs of ordinary nodes, keeping the fast path free of branches.
    fn run<const MOVE: bool>(
        &self,
        p: &mut Pass,
        special: &[Special],
        t_over_l: &[f64],
    ) -> (f64, f64, f64) {
        if !t_over_l.is_empty() {
            self.run_with::<MOVE, _>(p, special, ByBar(t_over_l, &self.bar))
        } else if self.kq.len() == 1 {
            self.run_with::<MOVE, _>(p, special, Same(self.kq[0]))
        } else {
            self.run_with::<MOVE, _>(p, special, Each(&self.kq))
        }
    }

    fn run_with<const MOVE: bool, K: Coef>(
        &self,
        p: &mut Pass,
        special: &[Special],
        t: K,
    ) -> (f64, f64, f64) {
        let mut acc = (0.0f64, 0.0f64, 0.0f64);
        let mut lo = 0;
        for s in special.iter().map(Some).chain([None]) {
            let hi = s.map_or(p.x.len(), |s| s.node as usize);
            self.run_plain::<MOVE, K>(p, lo, hi, t, &mut acc);
            if let Some(s) = s {
                let i = s.node as usize;
                let f = (self.force(p.x, p.x[i], &self.offset[i..i + 2], t)
                    + p.external[i]
                    + (s.target - p.x[i]) * s.kappa)
                    * s.free;
                let l2 = f.length_squared();
                acc.0 = fmax(acc.0, l2);
                acc.1 += l2;
                if MOVE {
                    let v = Self::leapfrog(f, p.v[i], p.inv_mass[i], p.first, p.damp, &mut acc.2);
                    p.v_next[i] = v;
                    p.x_next[i] = p.x[i] + v;
                } else {
                    p.r[i] = f;
                }
                lo = i + 1;
            }
        }
        acc
    }

    /// The fast path over free, unanchored nodes `lo..hi`: every per-node array is sliced
    /// to the run first, so the loop indexes them without bounds checks.
    #[inline(always)]
    fn run_plain<const MOVE: bool, K: Coef>(
        &self,
        p: &mut Pass,
        lo: usize,
        hi: usize,
        t: K,
        acc: &mut (f64, f64, f64),
    ) {
        let (x, offset, external) = (&p.x[lo..hi], &self.offset[lo..=hi], &p.external[lo..hi]);
        let (max2, sum2, ke) = (&mut acc.0, &mut acc.1, &mut acc.2);
        if MOVE {
            let (v, mass, x_next, v_next) =
                (&p.v[lo..hi], &p.inv_mass[lo..hi], &mut p.x_next[lo..hi], &mut p.v_next[lo..hi]);
            for k in 0..x.len() {
                let f = self.force(p.x, x[k], &offset[k..k + 2], t) + external[k];
                let l2 = f.length_squared();
                *max2 = fmax(*max2, l2);
                *sum2 += l2;
                let vk = Self::leapfrog(f, v[k], mass[k], p.first, p.damp, ke);
                v_next[k] = vk;
                x_next[k] = x[k] + vk;
            }
        } else {
            let r = &mut p.r[lo..hi];
            for k in 0..x.len() {
                let f = self.force(p.x, x[k], &offset[k..k + 2], t) + external[k];
                let l2 = f.length_squared();
                *max2 = fmax(*max2, l2);
                *sum2 += l2;
                r[k] = f;
            }
        }
    }

    /// v(t + 1/2) = d v(t - 1/2) + R / m (half of R / m on the first step after a restart);
    /// adds m |v|^2 to `ke`.
    #[inline(always)]
    fn leapfrog(
        f: DVec3,
        v: DVec3,
        [inv_m, m]: [f64; 2],
        first: bool,
        damp: f64,
        ke: &mut f64,
    ) -> DVec3 {
        let a = f * inv_m;
        let v = if first { a * 0.5 } else { v * damp + a };
        *ke += v.length_squared() * m;
        v
    }

    /// The bar forces on a node at `xi` whose ends are `row[0]..row[1]`: the sum of
    /// (T / L) (x_j - x_i) over its bars.
    #[inline(always)]
    fn force<K: Coef>(&self, x: &[DVec3], xi: DVec3, row: &[u32], t: K) -> DVec3 {
        let (lo, hi) = (row[0] as usize, row[1] as usize);
        let mut f = DVec3::ZERO;
        for (k, &j) in (lo..hi).zip(&self.other[lo..hi]) {
            f += (x[j as usize] - xi) * t.at(k);
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::relax::network::{Anchor, AreaLoads, Support};

    /// A 5 x 4 grid of triangles, springs with rest length, a support row, an anchor, area
    /// loads, plus a separate three-node chain: every kind of node the pass treats apart.
    fn net() -> Network {
        let (w, h) = (5u32, 4u32);
        let id = |i: u32, j: u32| j * (w + 1) + i;
        let mut nodes: Vec<DVec3> = (0..=h)
            .flat_map(|j| {
                (0..=w).map(move |i| DVec3::new(i as f64, j as f64, 0.1 * (i * j) as f64))
            })
            .collect();
        let (mut bars, mut faces) = (Vec::new(), Vec::new());
        for j in 0..=h {
            for i in 0..=w {
                if i < w {
                    bars.push([id(i, j), id(i + 1, j)]);
                }
                if j < h {
                    bars.push([id(i, j), id(i, j + 1)]);
                }
                if i < w && j < h {
                    bars.push([id(i, j), id(i + 1, j + 1)]);
                    faces.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                    faces.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
                }
            }
        }
        let c0 = nodes.len() as u32;
        nodes.extend([
            DVec3::new(0.0, -2.0, 0.0),
            DVec3::new(1.0, -2.0, 0.0),
            DVec3::new(2.0, -2.0, 0.0),
        ]);
        bars.extend([[c0, c0 + 1], [c0 + 1, c0 + 2]]);
        let mut net = Network::new(nodes, bars);
        let m = net.bars.len();
        net.stiffness = (0..m).map(|e| 100.0 + e as f64).collect();
        net.rest_length = vec![0.8; m];
        net.force_density = vec![2.0; m];
        net.supports = (0..=w)
            .map(|i| Support { node: id(i, 0), axes: [true; 3] })
            .chain([
                Support { node: c0, axes: [true; 3] },
                Support { node: c0 + 2, axes: [true, true, true] },
            ])
            .collect();
        net.anchors = vec![Anchor { node: id(3, h), target: [3.0, 4.5, 1.0], stiffness: 50.0 }];
        net.area_loads =
            Some(AreaLoads { faces, gravity: [0.0, 0.0, -3.0], pressure: 1.5, patches: vec![] });
        net
    }

    #[test]
    fn locality_order_is_a_permutation_covering_every_part() {
        let n = net();
        let mut order = n.locality_order();
        order.sort_unstable();
        assert_eq!(order, (0..n.nodes.len() as u32).collect::<Vec<_>>());
    }

    /// The internal renumbering is invisible: solving a renumbered copy of the network
    /// gives the same positions, residual and bar forces, renumbered.
    #[test]
    fn results_come_back_in_the_networks_order() {
        let a = net();
        let reversed: Vec<u32> = (0..a.nodes.len() as u32).rev().collect();
        let b = a.renumbered(&reversed);
        let settings = Settings {
            max_iterations: 400,
            tolerance: 0.0,
            relative_tolerance: 0.0,
            ..Default::default()
        };
        let (mut ra, mut rb) =
            (Relaxation::new(&a, &settings).unwrap(), Relaxation::new(&b, &settings).unwrap());
        ra.step(400).unwrap();
        rb.step(400).unwrap();
        let n = a.nodes.len();
        for i in 0..n {
            let j = n - 1 - i;
            assert!(ra.positions()[i].distance(rb.positions()[j]) < 1e-9, "node {i}");
        }
        let (res_a, res_b) = (ra.residual().to_vec(), rb.residual().to_vec());
        for i in 0..n {
            assert!(res_a[i].distance(res_b[n - 1 - i]) < 1e-6, "residual {i}");
        }
        for s in &a.supports {
            assert_eq!(
                ra.positions()[s.node as usize],
                a.nodes[s.node as usize],
                "support {} moved",
                s.node
            );
            assert_eq!(res_a[s.node as usize], DVec3::ZERO);
        }
        let (fa, fb) = (ra.bar_forces(), rb.bar_forces());
        for (e, (x, y)) in fa.iter().zip(&fb).enumerate() {
            assert!((x - y).abs() < 1e-6, "bar {e}");
            let [p, q] = a.bars[e].map(|i| ra.positions()[i as usize]);
            let expected = (a.stiffness[e] + a.force_density[e]) * p.distance(q)
                - a.stiffness[e] * a.rest_length[e];
            assert!(
                (x - expected).abs() < 1e-9 * expected.abs().max(1.0),
                "bar {e}: {x} vs {expected}"
            );
        }
    }

    /// Area loads assembled every few iterations: the stop is judged on loads assembled at
    /// the final form (its reported residual is the one a fresh solver finds there), and
    /// the form agrees with assembling them every iteration.
    #[test]
    fn sparse_area_loads_converge_on_fresh_loads() {
        let a = net();
        let settings = |every: usize| Settings {
            tolerance: 0.0,
            relative_tolerance: 1e-8,
            area_load_every: every,
            ..Default::default()
        };
        let solve = |every: usize| {
            let mut r = Relaxation::new(&a, &settings(every)).unwrap();
            while !r.is_converged() {
                r.step(50).unwrap();
            }
            (r.positions().to_vec(), r.progress())
        };
        let (every, _) = solve(1);
        for k in [3, 5, 7, 8] {
            let (sparse, last) = solve(k);
            let mut fresh = Relaxation::new(&a, &settings(1)).unwrap();
            fresh.set_positions(&sparse).unwrap();
            let p = fresh.step(1).unwrap();
            assert!(fresh.is_converged(), "every {k}: {p:?}");
            let (r0, r1) = (last.relative_residual, p.relative_residual);
            assert!((r0 - r1).abs() <= 1e-12 * r1, "every {k}: reported {r0}, fresh {r1}");
            let apart = every.iter().zip(&sparse).map(|(p, q)| p.distance(*q)).fold(0.0, f64::max);
            assert!(apart < 1e-5, "every {k}: {apart}");
        }
    }

    /// Both ends of a bar see exactly opposite forces, so with no loads and no supports
    /// touched the residual sums to zero over the nodes.
    #[test]
    fn bar_forces_balance_exactly() {
        let mut a = net();
        a.area_loads = None;
        a.anchors.clear();
        a.supports = vec![
            Support { node: 0, axes: [false, false, true] },
            Support { node: 31, axes: [false, false, true] },
        ];
        let mut r = Relaxation::new(&a, &Settings::default()).unwrap();
        let res = r.residual().to_vec();
        let sum: DVec3 = res.iter().copied().sum();
        let scale: f64 = res.iter().map(|f| f.length()).sum();
        assert!(scale > 1.0);
        // Only the z components at the two supports are masked.
        assert!(sum.x.abs() < 1e-9 * scale && sum.y.abs() < 1e-9 * scale, "{sum:?}");
    }
}
