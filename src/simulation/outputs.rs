//! The outputs of a simulation at its current state: every output and input
//! variable of the variable table (docs/fmu.md), read from the evaluated
//! motion, quantities and state.

use super::Simulation;
use crate::flex::body::FlexBody;
use crate::model::Model;
use crate::system::{Inputs, Motion, State, StateLayout, SystemQuantities};
use crate::variables::{read_input, Var};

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

fn flex(m: &Model, j: usize) -> &FlexBody {
    m.bodies[j]
        .flex
        .as_ref()
        .expect("modal variable of a rigid body")
}
