//! The global-matrix engine as a [`Formulation`]: accelerations by the
//! Cholesky solve of the assembled mass matrix (docs/derivation.md §7), the
//! impulse of a prescribed gimbal-rate jump (eq. (7.4)), and the motion of
//! bodies and devices from its forward kinematics (§4–5).

use super::forward::{accelerations, solve_free};
use super::workspace::Workspace;
use crate::model::{Channel, Model};
use crate::system::{DeviceMotion, Formulation, Inputs, Motion, MotorTorques, Solved, StateLayout};

impl Formulation for Workspace {
    fn layout(&self) -> StateLayout {
        self.layout
    }

    fn accelerations(&mut self, model: &Model, x: &[f64], inputs: &Inputs) -> Solved {
        if self.cluster.is_some() {
            return super::cluster::accelerations(model, self, x, inputs);
        }
        accelerations(model, self, x, inputs)
    }

    fn zdot(&self) -> &[f64] {
        &self.zdot
    }

    fn state_derivative_direct(
        &mut self,
        model: &Model,
        inputs: &Inputs,
        x: &[f64],
        dx: &mut [f64],
    ) -> Option<Solved> {
        self.cluster.as_ref()?;
        Some(super::cluster::derivative(model, self, x, inputs, dx))
    }

    fn motor_torques(&self, i: usize) -> MotorTorques {
        let d = &self.devices[i];
        MotorTorques {
            u_g: d.u_g,
            u_s: d.u_s,
        }
    }

    /// Assembles `M` at `x` (with the forces of `inputs`, unused), then
    /// solves `M_ff Δz_f = −M_fk Δz_k`, eq. (7.4), (7.8).
    fn drive_impulse(
        &mut self,
        model: &Model,
        x: &[f64],
        inputs: &Inputs,
        jump: &[f64],
        hinge_jump: &[f64],
    ) -> Solved {
        accelerations(model, self, x, inputs)?;
        let nu = self.layout.nu;
        for &k in &self.kinematic {
            self.zdot[k] = 0.0;
        }
        if !hinge_jump.is_empty() {
            for &(k, _, _) in &self.hinge_prescribed {
                self.zdot[k] = hinge_jump[k];
            }
        }
        for (i, d) in model.devices.iter().enumerate() {
            if d.gimbal == Channel::Prescribed {
                self.zdot[nu + i] = jump[i];
            }
        }
        solve_free(self, false)
    }

    fn external_power(&self) -> f64 {
        self.ext_power
    }

    fn set_time(&mut self, t: f64) {
        self.t = t;
    }

    fn hinge_drive_forces(&self) -> &[f64] {
        &self.tau_drive
    }

    fn motion(&self, model: &Model, x: &[f64], out: &mut Motion) {
        if self.cluster.is_some() {
            return super::cluster::motion(model, self, x, out);
        }
        for (o, b) in out.bodies.iter_mut().zip(&self.bodies) {
            o.q_N_B = b.q_N_B;
            o.C_N_B = b.C_N_B;
            o.r_BN_N = b.r_BN_N;
            o.v_BN_N = b.v_BN_N;
            o.omega_BN_N = b.omega_BN_N;
        }
        for (i, d) in model.devices.iter().enumerate() {
            let dk = &self.devices[i];
            let (omega_nN_N, r_N, v_N) = match d.node {
                Some(k) => {
                    let n = &self.nodes[self.body_node_slot[d.body][k]];
                    (n.omega_nN_N, n.r_nN_N, n.v_nN_N)
                }
                None => {
                    let b = &self.bodies[d.body];
                    let rho = b.C_N_B * d.r_NB_B;
                    (
                        b.omega_BN_N,
                        b.r_BN_N + rho,
                        b.v_BN_N + b.omega_BN_N.cross(&rho),
                    )
                }
            };
            out.devices[i] = DeviceMotion {
                omega_nN_N,
                g_N: dk.g_N,
                s_N: dk.s_N,
                t_N: dk.t_N,
                r_N,
                v_N,
            };
            out.torques[i] = self.motor_torques(i);
        }
    }
}
