//! The outputs of a simulation at its current state: every output and input
//! variable of the variable table (docs/fmu.md), read from the evaluated
//! motion, quantities and state.

use super::Simulation;
use crate::flex::body::FlexBody;
use crate::model::Model;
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
            Var::SysQuatNormDrift => out.quat_norm_drift(),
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
            _ => read_input(out.inputs(), var).expect("an input variable"),
        }
    }
}

impl Outputs<'_> {
    /// Device `d`'s spin and transverse axes now, eq. (5.1), in the frame of
    /// the body carrying it (for a device on a node of a flexible body they
    /// include the node's elastic rotation).
    fn device_axes_in_body(&self, d: usize) -> (Vector3<f64>, Vector3<f64>) {
        let dm = &self.motion().devices[d];
        let c_b_n = self.body_from_inertial(d);
        (c_b_n * dm.s_N, c_b_n * dm.t_N)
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
