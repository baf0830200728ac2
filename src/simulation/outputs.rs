//! The outputs of a simulation at its current state: every output and input
//! variable of the variable table (docs/fmu.md), read from the evaluated
//! motion, quantities and state.

use super::{SimError, Simulation};
use crate::flex::body::FlexBody;
use crate::model::Model;
use crate::system::imbalance::{imbalance_loads, wheel_angle, wheel_offset, wheel_reaction};
use crate::system::{Inputs, Motion, State, StateLayout, SystemQuantities};
use crate::variables::{read_input, Var};
use nalgebra::{Matrix3, Vector3};

/// The outputs of a simulation at its current state, valid while borrowed
/// (from [`Simulation::evaluate`]).
#[derive(Debug, Clone, Copy)]
pub struct Outputs<'a> {
    sim: &'a Simulation,
}

impl<'a> Outputs<'a> {
    pub(super) fn new(sim: &'a Simulation) -> Outputs<'a> {
        Outputs { sim }
    }

    pub fn model(&self) -> &'a Model {
        &self.sim.model
    }
    pub fn state(&self) -> &'a State {
        &self.sim.state
    }
    pub fn inputs(&self) -> &'a Inputs {
        &self.sim.inputs
    }
    /// Momenta and energies, docs/derivation.md §8.
    pub fn quantities(&self) -> &'a SystemQuantities {
        &self.sim.quantities
    }
    /// Body poses and velocities, device frames, motor torques.
    pub fn motion(&self) -> &'a Motion {
        &self.sim.motion
    }
    pub fn quat_norm_drift(&self) -> f64 {
        self.sim.quat_norm_drift
    }

    /// The value of an output or input variable.
    pub fn read(&self, var: Var) -> f64 {
        let out = self;
        let m = out.model();
        let l = StateLayout::of(m);
        let x = &out.state().x;
        let mo = out.motion();
        let q = out.quantities();
        match var {
            Var::Time => out.state().t,
            Var::BodyPosition(j, i) => mo.bodies[j].r_BN_N[i],
            Var::BodyVelocity(j, i) => mo.bodies[j].v_BN_N[i],
            Var::BodyQuat(j, i) => mo.bodies[j].q_N_B[i],
            Var::BodyOmega(j, i) => {
                let b = &mo.bodies[j];
                (b.C_N_B.transpose() * b.omega_BN_N)[i]
            }
            Var::JointQ(j, k) => x[m.bodies[j].q_offset + k],
            Var::JointU(j, k) => x[l.nq + m.bodies[j].u_offset + k],
            Var::Gamma(i) => x[l.gamma().start + i],
            Var::GammaDot(i) => x[l.gamma_dot().start + i],
            Var::Omega(i) => x[l.omega().start + i],
            Var::GimbalTorque(i) => mo.torques[i].u_g,
            Var::WheelTorque(i) => mo.torques[i].u_s,
            Var::SpinAxisNow(d, i) => out.device_axes_in_body(d).0[i],
            Var::TransverseAxisNow(d, i) => out.device_axes_in_body(d).1[i],
            Var::DhDgamma(d, i) => out.momentum_jacobians(d).0[i],
            Var::DhDOmega(d, i) => out.momentum_jacobians(d).1[i],
            Var::SysH(i) => q.h_N[i],
            Var::SysP(i) => q.p_N[i],
            Var::SysT => q.kinetic,
            Var::SysV => q.potential,
            Var::SysE => q.energy(),
            Var::SysWMotor => x[l.w_motor()],
            Var::SysWExt => x[l.w_ext()],
            Var::SysQuatNormDrift => out.quat_norm_drift(),
            Var::JointTauDrive(j, k) => out.sim.tau_drive[m.bodies[j].u_offset + k],
            Var::ModalEta(j, mo) => x[flex(m, j).q_offset + mo],
            Var::ModalEtaDot(j, mo) => x[l.nq + flex(m, j).u_offset + mo],
            Var::NodeDisp(j, k, i) => {
                let f = flex(m, j);
                let node = &f.nodes[k];
                let eta = &x[f.q_offset..f.q_offset + f.n_modes];
                // Elastic displacement Φη (− ½ηᵀGη x̂ with foreshortening), eq. (10.9).
                let rho = f.point_position(&node.r_NB_B, &node.phi, node.fs.as_ref(), eta);
                (rho - node.r_NB_B)[i]
            }
            Var::NodeRot(j, k, i) => {
                let f = flex(m, j);
                let node = &f.nodes[k];
                (0..f.n_modes)
                    .map(|mo| node.psi[mo][i] * x[f.q_offset + mo])
                    .sum()
            }
            Var::Theta(d) => wheel_angle(&m.devices[d], &l, x),
            Var::ImbalanceForce(d, i) => out.imbalance_loads_in_body(d).0[i],
            Var::ImbalanceTorque(d, i) => out.imbalance_loads_in_body(d).1[i],
            _ => read_input(out.inputs(), var).expect("an input variable"),
        }
    }
}

impl Outputs<'_> {
    /// [`Outputs::read`] of every variable of `vars` into `out` (a row):
    /// the same values, with each device's axes and momentum Jacobians
    /// computed once for their six components, not once per component.
    pub fn read_into(&self, vars: &[Var], out: &mut [f64]) {
        type Pair = (Vector3<f64>, Vector3<f64>);
        fn cached(c: &mut Option<(usize, Pair)>, d: usize, f: impl FnOnce() -> Pair) -> Pair {
            match c {
                Some((k, v)) if *k == d => *v,
                _ => {
                    let v = f();
                    *c = Some((d, v));
                    v
                }
            }
        }
        let (mut axes, mut jac) = (None, None);
        for (o, &var) in out.iter_mut().zip(vars) {
            *o = match var {
                Var::SpinAxisNow(d, i) => cached(&mut axes, d, || self.device_axes_in_body(d)).0[i],
                Var::TransverseAxisNow(d, i) => {
                    cached(&mut axes, d, || self.device_axes_in_body(d)).1[i]
                }
                Var::DhDgamma(d, i) => cached(&mut jac, d, || self.momentum_jacobians(d)).0[i],
                Var::DhDOmega(d, i) => cached(&mut jac, d, || self.momentum_jacobians(d)).1[i],
                _ => self.read(var),
            };
        }
    }

    /// Device `d`'s spin and transverse axes now, eq. (5.1), in the frame of
    /// the body carrying it (for a device on a node of a flexible body they
    /// include the node's elastic rotation).
    fn device_axes_in_body(&self, d: usize) -> (Vector3<f64>, Vector3<f64>) {
        let dm = &self.motion().devices[d];
        let c_b_n = self.body_from_inertial(d);
        (c_b_n * dm.s_N, c_b_n * dm.t_N)
    }

    /// Device `d`'s imbalance force and torque on its carrying body, in
    /// that body's frame: `U_s Ω² w2`, `U_d Ω² w2`, eq. (14.3), (14.6)
    /// (with the node's elastic rotation in `w2` on a flexible node).
    fn imbalance_loads_in_body(&self, d: usize) -> (Vector3<f64>, Vector3<f64>) {
        let m = self.model();
        let l = StateLayout::of(m);
        let x = &self.state().x;
        let dm = &self.motion().devices[d];
        let c_b_n = self.body_from_inertial(d);
        let (t, g) = (c_b_n * dm.t_N, c_b_n * dm.g_N);
        let dev = &m.devices[d];
        let om = x[l.omega().start + d];
        let theta = wheel_angle(dev, &l, x);
        if dev.fully_coupled() {
            // Eq. (14.12), from the N components of the wheel's motion.
            let (r, di) = wheel_offset(dev, theta, &dm.s_N, &dm.t_N, &dm.g_N);
            let w_w = dm.omega_nN_N + dm.g_N * x[l.gamma_dot().start + d] + dm.s_N * om;
            let (f, tq) = wheel_reaction(dev, &r, &w_w, &di);
            return (c_b_n * f, c_b_n * tq);
        }
        imbalance_loads(dev, theta, om, &t, &g)
    }

    /// `C_B_N` of the body carrying device `d`.
    fn body_from_inertial(&self, d: usize) -> Matrix3<f64> {
        let b = self.model().devices[d].body;
        self.motion().bodies[b].C_N_B.transpose()
    }

    /// Device `d`'s columns of the cluster's angular-momentum Jacobians,
    /// carrying body's frame. From `h = J ω_n + J_g γ̇ ĝ + I_Ws Ω ŝ` (5.2),
    /// with `∂ŝ/∂γ = t̂`, `∂t̂/∂γ = −ŝ` (5.1):
    ///
    /// `∂h/∂γ = I_Ws Ω t̂ + (J_s − J_t)(t̂ ŝᵀ + ŝ t̂ᵀ) ω_n`,  `∂h/∂Ω = I_Ws ŝ`  (5.9)
    fn momentum_jacobians(&self, d: usize) -> (Vector3<f64>, Vector3<f64>) {
        let dev = &self.model().devices[d];
        let dm = &self.motion().devices[d];
        let l = StateLayout::of(self.model());
        let omega = self.state().x[l.omega().start + d];
        let (s, t, w) = (dm.s_N, dm.t_N, dm.omega_nN_N);
        let dh_dgamma =
            t * (dev.i_ws * omega) + (t * s.dot(&w) + s * t.dot(&w)) * (dev.j_s - dev.j_t);
        let c_b_n = self.body_from_inertial(d);
        (c_b_n * dh_dgamma, c_b_n * (s * dev.i_ws))
    }
}

fn flex(m: &Model, j: usize) -> &FlexBody {
    m.bodies[j]
        .flex
        .as_ref()
        .expect("modal variable of a rigid body")
}

/// Relative size of the input perturbations of
/// [`Simulation::output_input_derivative`]: each input moves by at most this
/// fraction of `max(1, |value|)`. At a fixed state the outputs are at most
/// quadratic in the inputs (the motor torques are linear in the commands,
/// the impulse (7.4) makes the speeds affine in a prescribed rate, and the
/// energies and the required torques of (5.6)–(5.7) are quadratic in the
/// speeds), for which a central difference is exact whatever the step: a
/// large step only lowers the round-off, about `1e-16 · S / 1e-3` per unit
/// of the input (`S` the size of what the output is computed from: the
/// output itself, but the kinetic energy `system.T` for `system.W_motor`,
/// whose impulsive work is a difference of kinetic energies). Within this
/// fraction of a servo's torque limit the result is the mean of the two
/// one-sided slopes.
pub const DERIVATIVE_STEP: f64 = 1e-3;

/// Relative size of the state and input perturbations of
/// [`Simulation::output_time_derivative`] (along `ẋ`): the truncation
/// `STEP²/6` and the round-off `1e-16/STEP` of the central difference
/// balance near 1e-5, both about 1e-11 of the output's scale.
pub const TIME_DERIVATIVE_STEP: f64 = 1e-5;

/// Scratch of the output derivatives of a simulation (docs/fmu.md): made
/// once per model, so that neither derivative allocates.
#[derive(Debug, Clone)]
pub struct OutputDerivatives {
    x0: Vec<f64>,
    inputs0: Inputs,
    xdot: Vec<f64>,
    minus: Vec<f64>,
}

impl OutputDerivatives {
    /// Scratch for `sim`, for up to `max_outputs` outputs per evaluation
    /// (more are done in chunks).
    pub fn new(sim: &Simulation, max_outputs: usize) -> OutputDerivatives {
        let n = sim.state.x.len();
        OutputDerivatives {
            x0: vec![0.0; n],
            inputs0: sim.inputs.clone(),
            xdot: vec![0.0; n],
            minus: vec![0.0; max_outputs.max(1)],
        }
    }
}

/// The step `ε` along a direction `d` from `values`: the largest entry
/// moves by `relative` of `max(1, |value|)`. `None` for a zero direction.
fn step_along(relative: f64, values: impl Iterator<Item = (f64, f64)>) -> Option<f64> {
    let scale = values.fold(0.0_f64, |m, (v, d)| m.max(d.abs() / v.abs().max(1.0)));
    (scale > 0.0).then(|| relative / scale)
}

impl Simulation {
    /// `Δy = (∂y/∂w) Δw`: the derivative of the outputs `unknowns` along the
    /// direction `dw` of the inputs `knowns`, at the current state (after
    /// pending input changes), by a central difference of relative step
    /// [`DERIVATIVE_STEP`]. The simulation is left as it was (its outputs
    /// are evaluated again on the next read). Allocation-free.
    pub fn output_input_derivative(
        &mut self,
        unknowns: &[Var],
        knowns: &[Var],
        dw: &[f64],
        dy: &mut [f64],
        scratch: &mut OutputDerivatives,
    ) -> Result<(), SimError> {
        self.evaluate()?;
        let w = knowns
            .iter()
            .map(|&v| read_input(&self.inputs, v).unwrap_or(0.0));
        let Some(eps) = step_along(DERIVATIVE_STEP, w.zip(dw.iter().copied())) else {
            dy.fill(0.0);
            return Ok(());
        };
        self.central_difference(unknowns, knowns, dw, false, eps, dy, scratch)
    }

    /// `dy/dt` of the outputs `unknowns` at the current state, the inputs
    /// `knowns` changing at the rates `dw` (the others held): the central
    /// difference along `(ẋ, ẇ)` with the step [`TIME_DERIVATIVE_STEP`]
    /// relative to the state and the inputs (about 1e-11 of the output's
    /// scale). Allocation-free.
    pub fn output_time_derivative(
        &mut self,
        unknowns: &[Var],
        knowns: &[Var],
        dw: &[f64],
        dy: &mut [f64],
        scratch: &mut OutputDerivatives,
    ) -> Result<(), SimError> {
        self.evaluate()?;
        scratch.x0.copy_from_slice(&self.state.x);
        let t = self.state.t;
        self.derivative(&scratch.x0, &mut scratch.xdot)
            .map_err(|error| SimError::Evaluation { t, error })?;
        let w = knowns
            .iter()
            .map(|&v| read_input(&self.inputs, v).unwrap_or(0.0));
        let states = scratch.x0.iter().copied().zip(scratch.xdot.iter().copied());
        let pairs = w.zip(dw.iter().copied()).chain(states);
        let Some(eps) = step_along(TIME_DERIVATIVE_STEP, pairs) else {
            dy.fill(0.0);
            return Ok(());
        };
        self.central_difference(unknowns, knowns, dw, true, eps, dy, scratch)
    }

    /// `(y(+ε) − y(−ε)) / 2ε` of `unknowns`, moving the inputs `knowns` by
    /// `±ε dw` and, with `along_xdot`, the state by `±ε ẋ` (`scratch.xdot`),
    /// in chunks of the scratch's length; the state and inputs are restored
    /// after each evaluation.
    #[allow(clippy::too_many_arguments)]
    fn central_difference(
        &mut self,
        unknowns: &[Var],
        knowns: &[Var],
        dw: &[f64],
        along_xdot: bool,
        eps: f64,
        dy: &mut [f64],
        scratch: &mut OutputDerivatives,
    ) -> Result<(), SimError> {
        scratch.x0.copy_from_slice(&self.state.x);
        scratch.inputs0.copy_from(&self.inputs);
        let drift = self.quat_norm_drift;
        let chunk = scratch.minus.len();
        for (u, out) in unknowns.chunks(chunk).zip(dy.chunks_mut(chunk)) {
            for sign in [1.0, -1.0] {
                let s = sign * eps;
                for (&v, &d) in knowns.iter().zip(dw) {
                    let base = read_input(&scratch.inputs0, v).unwrap_or(0.0);
                    crate::variables::write_input(&mut self.inputs, v, base + s * d);
                }
                if along_xdot {
                    for ((x, x0), xd) in self.state.x.iter_mut().zip(&scratch.x0).zip(&scratch.xdot)
                    {
                        *x = x0 + s * xd;
                    }
                }
                self.inputs_pending = true;
                self.evaluated = false;
                let result = self.evaluate().map(|o| {
                    let target = if sign > 0.0 {
                        &mut *out
                    } else {
                        &mut scratch.minus[..u.len()]
                    };
                    for (y, &var) in target.iter_mut().zip(u) {
                        *y = o.read(var);
                    }
                });
                self.state.x.copy_from_slice(&scratch.x0);
                self.inputs.copy_from(&scratch.inputs0);
                self.inputs_pending = false;
                self.evaluated = false;
                self.quat_norm_drift = drift;
                result?;
            }
            for (y, m) in out.iter_mut().zip(&scratch.minus) {
                *y = (*y - m) / (2.0 * eps);
            }
        }
        Ok(())
    }
}
