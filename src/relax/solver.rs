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

use glam::DVec3;
use serde::Serialize;

use super::network::{Constraint, Network, NetworkError};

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
    #[error("diverged at iteration {iteration}: node {node} has a non-finite residual or position")]
    Diverged {
        /// The iteration.
        iteration: usize,
        /// The first bad node.
        node: u32,
    },
}

/// A relaxation in progress: owns positions, velocities and scratch buffers; stepped by
/// the caller (CLI loop or Web Worker) so progress can be shown and the solve cancelled.
pub struct Relaxation {
    settings: Settings,
    x: Vec<DVec3>,
    v: Vec<DVec3>,
    r: Vec<DVec3>,
    /// The masked residual of the last iteration (for the kinetic-damping correction).
    r_last: Vec<DVec3>,
    inv_mass: Vec<f64>,
    free: Vec<DVec3>,
    bar_a: Vec<u32>,
    bar_b: Vec<u32>,
    /// Whether every bar has zero rest length and prestress (force density only), so the
    /// bar force is (k + q) times the bar vector and needs no square root.
    linear: bool,
    /// k + q per bar.
    kq: Vec<f64>,
    /// p - k L0 per bar.
    c: Vec<f64>,
    nodal: Vec<DVec3>,
    /// Applied loads at the current form, masked by the supports.
    external: Vec<DVec3>,
    /// Extra nodal loads set from outside (the coarse-level correction of multigrid).
    extra: Vec<DVec3>,
    network_area: Option<super::network::AreaLoads>,
    /// Normal pressure per area-load face: the uniform pressure plus its patches.
    face_pressure: Vec<f64>,
    anchors: Vec<(u32, DVec3, f64)>,
    sliding: Vec<(u32, u32)>,
    geometry: Vec<Constraint>,
    load_norm: f64,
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
        if !(settings.mass_factor >= 1.0 && settings.mass_factor.is_finite()) {
            return Err(RelaxError::Setting("mass_factor", "at least 1 (stability)"));
        }
        if !(settings.viscous_damping > 0.0 && settings.viscous_damping <= 1.0) {
            return Err(RelaxError::Setting("viscous_damping", "in (0, 1]"));
        }
        if !(settings.tolerance >= 0.0 && settings.relative_tolerance >= 0.0) {
            return Err(RelaxError::Setting("tolerance", "non-negative"));
        }
        let n = net.nodes.len();
        let mut free = vec![DVec3::ONE; n];
        for s in &net.supports {
            let f = &mut free[s.node as usize];
            for (axis, &fixed) in s.axes.iter().enumerate() {
                if fixed {
                    f[axis] = 0.0;
                }
            }
        }
        let nodal = if net.loads.is_empty() { vec![DVec3::ZERO; n] } else { net.loads.clone() };
        let mut r = Self {
            settings: settings.clone(),
            x: net.nodes.clone(),
            v: vec![DVec3::ZERO; n],
            r: vec![DVec3::ZERO; n],
            r_last: vec![DVec3::ZERO; n],
            inv_mass: vec![0.0; n],
            free,
            bar_a: net.bars.iter().map(|b| b[0]).collect(),
            bar_b: net.bars.iter().map(|b| b[1]).collect(),
            linear: (0..net.bars.len()).all(|e| net.prestress[e] - net.stiffness[e] * net.rest_length[e] == 0.0),
            kq: net.stiffness.iter().zip(&net.force_density).map(|(k, q)| k + q).collect(),
            c: (0..net.bars.len()).map(|e| net.prestress[e] - net.stiffness[e] * net.rest_length[e]).collect(),
            nodal,
            external: vec![DVec3::ZERO; n],
            extra: Vec::new(),
            network_area: net.area_loads.clone(),
            face_pressure: net.area_loads.as_ref().map_or(Vec::new(), |al| {
                let mut p = vec![al.pressure; al.faces.len()];
                for patch in &al.patches {
                    for &f in &patch.faces {
                        p[f as usize] += patch.pressure;
                    }
                }
                p
            }),
            anchors: net.anchors.iter().map(|a| (a.node, DVec3::from(a.target), a.stiffness)).collect(),
            sliding: net.sliding.clone(),
            geometry: net.constraint_geometry.clone(),
            load_norm: 0.0,
            iteration: 0,
            ke_prev: 0.0,
            restart: true,
            resets: 0,
            last: Progress { iteration: 0, residual: f64::INFINITY, relative_residual: f64::INFINITY, kinetic_energy: 0.0, resets: 0, elapsed_ms: 0.0, status: Status::Running },
            started: web_time::Instant::now(),
        };
        for &(node, g) in &r.sliding {
            r.x[node as usize] = r.geometry[g as usize].project(r.x[node as usize]);
        }
        r.update_external();
        r.forces();
        r.update_masses();
        Ok(r)
    }

    /// Starts from other positions (a previous solution: warm start for what-if edits).
    pub fn set_positions(&mut self, x: &[DVec3]) -> Result<(), RelaxError> {
        if x.len() != self.x.len() {
            return Err(NetworkError::Length { field: "positions", got: x.len(), expected: self.x.len() }.into());
        }
        if let Some(i) = x.iter().position(|p| !p.is_finite()) {
            return Err(NetworkError::NonFinite { field: "positions", element: i }.into());
        }
        self.x.copy_from_slice(x);
        for &(node, g) in &self.sliding {
            self.x[node as usize] = self.geometry[g as usize].project(self.x[node as usize]);
        }
        self.v.iter_mut().for_each(|v| *v = DVec3::ZERO);
        self.restart = true;
        self.ke_prev = 0.0;
        self.last.status = Status::Running;
        self.update_external();
        self.forces();
        self.update_masses();
        Ok(())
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
            return Err(NetworkError::Length { field: "extra loads", got: extra.len(), expected: self.x.len() }.into());
        }
        self.extra.clear();
        self.extra.extend_from_slice(extra);
        self.update_external();
        Ok(())
    }

    /// The residual (applied loads plus bar and anchor forces, zero on supported axes) at
    /// the current positions.
    pub fn residual(&mut self) -> &[DVec3] {
        if self.network_area.is_some() {
            self.update_external();
        }
        self.forces();
        &self.r
    }

    /// Zeroes the supported axes of a per-node vector (corrections must not move supports).
    pub fn mask_supported(&self, v: &mut [DVec3]) {
        for (x, f) in v.iter_mut().zip(&self.free) {
            *x *= *f;
        }
    }

    /// Iterations done so far.
    pub fn iterations(&self) -> usize {
        self.iteration
    }

    /// Current positions.
    pub fn positions(&self) -> &[DVec3] {
        &self.x
    }

    /// Bar tensions T = (k + q) L + p - k L0 (N) at the current positions.
    pub fn bar_forces(&self) -> Vec<f64> {
        self.bar_a
            .iter()
            .zip(&self.bar_b)
            .zip(self.kq.iter().zip(&self.c))
            .map(|((&a, &b), (&kq, &c))| kq * self.x[b as usize].distance(self.x[a as usize]) + c)
            .collect()
    }

    /// Whether the last step met the tolerance.
    pub fn is_converged(&self) -> bool {
        self.last.status == Status::Converged
    }

    /// The last progress record.
    pub fn progress(&self) -> Progress {
        self.last
    }

    /// The applied loads at the current form, masked by the supports: nodal loads plus area
    /// loads over tributary areas (a third of each face to each corner); and their norm.
    fn update_external(&mut self) {
        self.external.copy_from_slice(&self.nodal);
        for (e, x) in self.external.iter_mut().zip(&self.extra) {
            *e += *x;
        }
        if let Some(al) = &self.network_area {
            let g = DVec3::from(al.gravity);
            for (t, &pressure) in al.faces.iter().zip(&self.face_pressure) {
                let [a, b, c] = t.map(|i| self.x[i as usize]);
                let cross = (b - a).cross(c - a); // |cross| = 2 area, along the normal
                let force = (g * (0.5 * cross.length()) + cross * (0.5 * pressure)) / 3.0;
                for &i in t {
                    self.external[i as usize] += force;
                }
            }
        }
        let mut load2 = 0.0;
        for (e, f) in self.external.iter_mut().zip(&self.free) {
            *e *= *f;
            load2 += e.length_squared();
        }
        self.load_norm = load2.sqrt();
    }

    /// Residuals at the current positions (into `self.r`); returns (max norm, sum of squares).
    fn forces(&mut self) -> (f64, f64) {
        self.r.copy_from_slice(&self.external);
        self.add_internal();
        let mut max2: f64 = 0.0;
        let mut sum2 = 0.0;
        for (ri, fi) in self.r.iter_mut().zip(&self.free) {
            *ri *= *fi;
            let l2 = ri.length_squared();
            max2 = max2.max(l2);
            sum2 += l2;
        }
        (max2.sqrt(), sum2)
    }

    /// Adds bar and anchor forces at the current positions to `self.r`.
    fn add_internal(&mut self) {
        let (x, r) = (&self.x, &mut self.r);
        // T / L = (k + q) + (p - k L0) / L: one square root and one division per bar, none
        // for force-density networks; the bar arrays are zipped so the loop has no index
        // checks on them.
        let bars = self.bar_a.iter().zip(&self.bar_b).zip(self.kq.iter().zip(&self.c));
        if self.linear {
            for ((&a, &b), (&kq, _)) in bars {
                let f = (x[b as usize] - x[a as usize]) * kq;
                r[a as usize] += f;
                r[b as usize] -= f;
            }
        } else {
            for ((&a, &b), (&kq, &c)) in bars {
                let d = x[b as usize] - x[a as usize];
                let f = d * (kq + c / d.length());
                r[a as usize] += f;
                r[b as usize] -= f;
            }
        }
        for &(i, target, kappa) in &self.anchors {
            r[i as usize] += (target - x[i as usize]) * kappa;
        }
    }

    /// m_i = lambda S_i / 2 from the current tensions (S_i sums k + q + |T| / L).
    fn update_masses(&mut self) {
        let s = &mut self.inv_mass;
        s.iter_mut().for_each(|m| *m = 0.0);
        for (e, (&a, &b)) in self.bar_a.iter().zip(&self.bar_b).enumerate() {
            let len = self.x[b as usize].distance(self.x[a as usize]).max(1e-12);
            let stiff = self.kq[e] + (self.kq[e] + self.c[e] / len).abs();
            s[a as usize] += stiff;
            s[b as usize] += stiff;
        }
        for &(i, _, kappa) in &self.anchors {
            s[i as usize] += kappa;
        }
        let lambda = self.settings.mass_factor;
        for m in s.iter_mut() {
            // A node with no stiffness at all (held only by a plane, say) gets unit mass.
            let mass = 0.5 * lambda * *m;
            *m = if mass > 0.0 { 1.0 / mass } else { 1.0 };
        }
    }

    fn first_bad(&self) -> u32 {
        (0..self.x.len()).find(|&i| !(self.x[i].is_finite() && self.r[i].is_finite())).unwrap_or(0) as u32
    }

    /// Runs up to `n` iterations (fewer if it converges) and reports progress.
    pub fn step(&mut self, n: usize) -> Result<Progress, RelaxError> {
        let kinetic = self.settings.kinetic_damping;
        let damp = self.settings.viscous_damping;
        // Invariant inside the loop: r holds the applied loads when an iteration starts.
        self.r.copy_from_slice(&self.external);
        for _ in 0..n {
            if self.iteration >= self.settings.max_iterations {
                self.last.status = Status::MaxIterations;
                break;
            }
            if self.network_area.is_some() && self.iteration % self.settings.area_load_every.max(1) == 0 {
                self.update_external();
                self.r.copy_from_slice(&self.external);
            }
            // One pass over the bars, then one over the nodes that masks the residual, takes
            // its norms, resets r to the applied loads for the next iteration and moves the
            // node (leapfrog). Should the residual prove converged, the move is undone.
            self.add_internal();
            let first = self.restart;
            let (mut max2, mut sum2, mut ke) = (0.0f64, 0.0, 0.0);
            for i in 0..self.x.len() {
                let ri = self.r[i] * self.free[i];
                let l2 = ri.length_squared();
                max2 = max2.max(l2);
                sum2 += l2;
                self.r_last[i] = ri;
                self.r[i] = self.external[i];
                let a = ri * self.inv_mass[i];
                let v = if first { a * 0.5 } else { self.v[i] * damp + a };
                self.v[i] = v;
                self.x[i] += v;
                ke += v.length_squared() / self.inv_mass[i];
            }
            if !sum2.is_finite() {
                return Err(RelaxError::Diverged { iteration: self.iteration, node: self.first_bad() });
            }
            let max_r = max2.sqrt();
            let rel = if self.load_norm > 0.0 { sum2.sqrt() / self.load_norm } else { f64::INFINITY };
            self.last = Progress {
                iteration: self.iteration,
                residual: max_r,
                relative_residual: rel,
                kinetic_energy: self.ke_prev,
                resets: self.resets,
                elapsed_ms: self.started.elapsed().as_secs_f64() * 1e3,
                status: Status::Running,
            };
            if max_r <= self.settings.tolerance || rel <= self.settings.relative_tolerance {
                for (x, v) in self.x.iter_mut().zip(self.v.iter_mut()) {
                    *x -= *v;
                    *v = DVec3::ZERO;
                }
                self.restart = true;
                self.ke_prev = 0.0;
                self.last.status = Status::Converged;
                return Ok(self.last);
            }
            ke *= 0.5;
            self.restart = false;
            self.iteration += 1;
            if kinetic && ke < self.ke_prev {
                // Peak passed: back to the peak estimate, reset velocities.
                for i in 0..self.x.len() {
                    self.x[i] += -1.5 * self.v[i] + self.r_last[i] * (0.5 * self.inv_mass[i]);
                    self.v[i] = DVec3::ZERO;
                }
                self.ke_prev = 0.0;
                self.restart = true;
                self.resets += 1;
                // Tensions changed since the start: refresh the masses for stability.
                self.update_masses();
            } else {
                self.ke_prev = ke;
            }
            if !self.sliding.is_empty() {
                for &(node, g) in &self.sliding {
                    let i = node as usize;
                    let projected = self.geometry[g as usize].project(self.x[i]);
                    // Keep only the velocity along the geometry.
                    let normal = self.x[i] - projected;
                    if normal.length_squared() > 0.0 {
                        let nn = normal.normalize();
                        let vn = self.v[i].dot(nn);
                        self.v[i] -= nn * vn;
                    }
                    self.x[i] = projected;
                }
            }
        }
        if self.iteration >= self.settings.max_iterations && self.last.status == Status::Running {
            self.last.status = Status::MaxIterations;
        }
        self.last.resets = self.resets;
        self.last.elapsed_ms = self.started.elapsed().as_secs_f64() * 1e3;
        Ok(self.last)
    }
}
