//! The state vector and the inputs of a simulation (a small copyable value,
//! apart from the immutable model and the scratch workspace).
//!
//! Layout of `x` (docs/derivation.md §2):
//! `[q (nq) | u (nu) | γ (nd) | γ̇ (nd) | Ω (nd) | θ (ni) | W_motor (1) | W_ext (1)]`,
//! with a wheel angle θ only for the `ni` devices with an imbalance table
//! (docs/derivation.md §14).

use crate::hinge::coordinate_rates;
use crate::model::Model;
use nalgebra::Vector3;

/// Offsets into the state vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout {
    pub nq: usize,
    pub nu: usize,
    pub nd: usize,
    /// Number of wheel angles θ (devices with an imbalance table).
    pub ni: usize,
}

impl StateLayout {
    pub fn of(model: &Model) -> Self {
        Self {
            nq: model.nq,
            nu: model.nu,
            nd: model.devices.len(),
            ni: model.n_imbalanced(),
        }
    }
    pub fn q(&self) -> std::ops::Range<usize> {
        0..self.nq
    }
    pub fn u(&self) -> std::ops::Range<usize> {
        self.nq..self.nq + self.nu
    }
    pub fn gamma(&self) -> std::ops::Range<usize> {
        let s = self.nq + self.nu;
        s..s + self.nd
    }
    pub fn gamma_dot(&self) -> std::ops::Range<usize> {
        let s = self.nq + self.nu + self.nd;
        s..s + self.nd
    }
    pub fn omega(&self) -> std::ops::Range<usize> {
        let s = self.nq + self.nu + 2 * self.nd;
        s..s + self.nd
    }
    /// Wheel angles θ of the imbalanced devices, by `Imbalance::slot`.
    pub fn theta(&self) -> std::ops::Range<usize> {
        let s = self.nq + self.nu + 3 * self.nd;
        s..s + self.ni
    }
    pub fn w_motor(&self) -> usize {
        self.nq + self.nu + 3 * self.nd + self.ni
    }
    /// Work of the external loads (origin and point loads), eq. (13.5).
    pub fn w_ext(&self) -> usize {
        self.w_motor() + 1
    }
    /// `W_motor + W_ext` of state `x`: what `E` gains by work, so that
    /// `E − W_motor − W_ext` is conserved (eq. (13.5)).
    pub fn work_done(&self, x: &[f64]) -> f64 {
        x[self.w_motor()] + x[self.w_ext()]
    }
    pub fn len(&self) -> usize {
        self.nq + self.nu + 3 * self.nd + self.ni + 2
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    /// Number of augmented speeds `z = [u | γ̇ | Ω]`, eq. (6.1).
    pub fn nz(&self) -> usize {
        self.nu + 2 * self.nd
    }
}

/// Time and state vector.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    pub t: f64,
    pub x: Vec<f64>,
}

impl State {
    /// The initial state of the model file.
    pub fn initial(model: &Model) -> State {
        let l = StateLayout::of(model);
        let mut x = vec![0.0; l.len()];
        for b in &model.bodies {
            let j = &b.joint;
            x[b.q_offset..b.q_offset + j.nq].copy_from_slice(&j.q0);
            let u0 = l.nq + b.u_offset;
            x[u0..u0 + j.nu].copy_from_slice(&j.u0);
        }
        for b in &model.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes].copy_from_slice(&f.eta0);
                let uo = l.nq + f.u_offset;
                x[uo..uo + f.n_modes].copy_from_slice(&f.eta_dot0);
            }
        }
        for (i, d) in model.devices.iter().enumerate() {
            x[l.gamma().start + i] = d.gamma0;
            x[l.gamma_dot().start + i] = d.gamma_dot0;
            x[l.omega().start + i] = d.omega0;
            if let Some(im) = &d.imbalance {
                x[l.theta().start + im.slot] = d.theta0;
            }
        }
        State {
            t: model.simulation.t_start,
            x,
        }
    }
}

/// Values of every input (docs/conventions.md §8), held between updates.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    /// Gimbal motor torque command (torque mode) [N m].
    pub u_g_cmd: Vec<f64>,
    /// Wheel motor torque command (torque mode) [N m].
    pub u_s_cmd: Vec<f64>,
    /// Gimbal rate command (servo, prescribed) [rad/s].
    pub gamma_dot_cmd: Vec<f64>,
    /// Wheel speed command (servo) [rad/s].
    pub omega_cmd: Vec<f64>,
    /// Wheel acceleration command (prescribed) [rad/s^2].
    pub omega_dot_cmd: Vec<f64>,
    /// Hinge actuator force/torque per speed index.
    pub tau: Vec<f64>,
    /// Hinge rate command per speed index: the rate of a prescribed `input`
    /// coordinate, the rate a servo tracks [rad/s or m/s].
    pub u_cmd: Vec<f64>,
    /// Hinge coordinate command per speed index (servo) [rad or m].
    pub q_cmd: Vec<f64>,
    /// External force at each body's origin, body frame [N].
    pub f_ext: Vec<Vector3<f64>>,
    /// External torque on each body, body frame [N m].
    pub t_ext: Vec<Vector3<f64>>,
    /// Force at each load point (`LoadPoint::index`), in the load's frame [N].
    pub load_f: Vec<Vector3<f64>>,
    /// Torque at each load point, in the load's frame [N m].
    pub load_t: Vec<Vector3<f64>>,
}

impl Inputs {
    /// Zero torques and loads; commands equal to the initial rates, so that a
    /// servo or prescribed device holds its initial motion.
    pub fn new(model: &Model) -> Inputs {
        let nd = model.devices.len();
        Inputs {
            u_g_cmd: vec![0.0; nd],
            u_s_cmd: vec![0.0; nd],
            gamma_dot_cmd: model.devices.iter().map(|d| d.gamma_dot0).collect(),
            omega_cmd: model.devices.iter().map(|d| d.omega0).collect(),
            omega_dot_cmd: vec![0.0; nd],
            tau: vec![0.0; model.nu],
            u_cmd: initial_speeds(model),
            q_cmd: initial_scalar_coordinates(model),
            f_ext: vec![Vector3::zeros(); model.bodies.len()],
            t_ext: vec![Vector3::zeros(); model.bodies.len()],
            load_f: vec![Vector3::zeros(); model.n_loads()],
            load_t: vec![Vector3::zeros(); model.n_loads()],
        }
    }

    /// Copies all values from `other` (same model) without allocating.
    pub fn copy_from(&mut self, other: &Inputs) {
        self.u_g_cmd.copy_from_slice(&other.u_g_cmd);
        self.u_s_cmd.copy_from_slice(&other.u_s_cmd);
        self.gamma_dot_cmd.copy_from_slice(&other.gamma_dot_cmd);
        self.omega_cmd.copy_from_slice(&other.omega_cmd);
        self.omega_dot_cmd.copy_from_slice(&other.omega_dot_cmd);
        self.tau.copy_from_slice(&other.tau);
        self.u_cmd.copy_from_slice(&other.u_cmd);
        self.q_cmd.copy_from_slice(&other.q_cmd);
        self.f_ext.copy_from_slice(&other.f_ext);
        self.t_ext.copy_from_slice(&other.t_ext);
        self.load_f.copy_from_slice(&other.load_f);
        self.load_t.copy_from_slice(&other.load_t);
    }

    /// Whether an external load acts (origin or point load non-zero).
    pub fn any_external_load(&self) -> bool {
        let z = Vector3::zeros();
        self.f_ext
            .iter()
            .chain(&self.t_ext)
            .chain(&self.load_f)
            .chain(&self.load_t)
            .any(|v| v != &z)
    }
}

/// The initial speeds `u0` by speed index (modal rates included): the
/// commands that hold a prescribed or servo coordinate's initial motion.
fn initial_speeds(model: &Model) -> Vec<f64> {
    let mut u = vec![0.0; model.nu];
    for b in &model.bodies {
        u[b.u_offset..b.u_offset + b.joint.nu].copy_from_slice(&b.joint.u0);
    }
    u
}

/// The initial scalar coordinates `q0` by speed index (0 for the speeds of
/// quaternion hinges and modes, which no drive reads).
fn initial_scalar_coordinates(model: &Model) -> Vec<f64> {
    let mut q = vec![0.0; model.nu];
    for b in &model.bodies {
        if b.joint.quat_offset().is_none() {
            q[b.u_offset..b.u_offset + b.joint.nu].copy_from_slice(&b.joint.q0);
        }
    }
    q
}

/// Packs the state derivative (eq. (7.3)) from the augmented accelerations
/// `zdot = [u̇ | γ̈ | Ω̇]` and the motor torques `(u_g, u_s)` of each device:
/// coordinate rates, accelerations, gimbal and wheel rates, and the motor
/// power `Σ u_g γ̇ + u_s Ω` (eq. (8.4): `u_g` acts on the gimbal's rotation
/// relative to its body, `u_s` on the rotor's relative to the gimbal).
/// Shared by every formulation; allocation-free.
pub fn state_derivative(
    model: &Model,
    l: StateLayout,
    x: &[f64],
    zdot: &[f64],
    torques: impl Fn(usize) -> (f64, f64),
    dx: &mut [f64],
) {
    let (nq, nu, nd) = (l.nq, l.nu, l.nd);
    for b in &model.bodies {
        let j = &b.joint;
        let q = &x[b.q_offset..b.q_offset + j.nq];
        let u = &x[nq + b.u_offset..nq + b.u_offset + j.nu];
        coordinate_rates(j, q, u, &mut dx[b.q_offset..b.q_offset + j.nq]);
        if let Some(f) = &b.flex {
            // η̇ = modal rates.
            let (qo, uo) = (f.q_offset, nq + f.u_offset);
            dx[qo..qo + f.n_modes].copy_from_slice(&x[uo..uo + f.n_modes]);
        }
    }
    // ẋ = [q̇ | u̇ | γ̇ | γ̈ | Ω̇ | θ̇ | Ẇ]: the slices once, then plain loops
    // over them (no per-entry range arithmetic).
    let (_, dz) = dx.split_at_mut(nq);
    let (du, dz) = dz.split_at_mut(nu);
    let (dg, dz) = dz.split_at_mut(nd);
    let (dgd, dz) = dz.split_at_mut(nd);
    let (dom, dz) = dz.split_at_mut(nd);
    let xz = &x[nq + nu..];
    let (xgd, xom) = (&xz[nd..2 * nd], &xz[2 * nd..3 * nd]);
    let (zu, zz) = zdot[..nu + 2 * nd].split_at(nu);
    let (zg, zw) = zz.split_at(nd);
    for (d, z) in du.iter_mut().zip(zu) {
        *d = *z;
    }
    let mut power = 0.0;
    for i in 0..nd {
        dg[i] = xgd[i];
        dgd[i] = zg[i];
        dom[i] = zw[i];
        let (ug, us) = torques(i);
        power += ug * xgd[i] + us * xom[i];
    }
    if l.ni > 0 {
        for (d, om) in model.devices.iter().zip(xom) {
            if let Some(im) = &d.imbalance {
                // θ̇ = Ω, eq. (14.1).
                dz[im.slot] = *om;
            }
        }
    }
    dx[l.w_motor()] = power;
}
