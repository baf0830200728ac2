//! The recursion as a [`Formulation`]: the articulated-body accelerations,
//! the impulse of a prescribed gimbal-rate jump by the same passes with no
//! force and zero speeds (docs/recursive.md §3, docs/derivation.md (7.4)),
//! and the motion from its own transforms.

use super::aba::{accelerations, solve};
use super::load::Load;
use super::observe::motion;
use super::workspace::Workspace;
use crate::model::Model;
use crate::system::{check_finite, Formulation, Inputs, Motion, MotorTorques, Solved, StateLayout};

impl Formulation for Workspace {
    fn zdot(&self) -> &[f64] {
        &self.zdot
    }

    fn accelerations(&mut self, model: &Model, x: &[f64], inputs: &Inputs) -> Solved {
        accelerations(model, self, x, inputs)
    }

    fn motor_torques(&self, i: usize) -> MotorTorques {
        self.devices[i]
    }

    fn layout(&self) -> StateLayout {
        self.layout
    }

    /// The jump is the acceleration response to the prescribed gimbals'
    /// and hinge coordinates' accelerations `Δγ̇`, `Δu_p` alone:
    /// `M_ff Δz_f = −M_fk Δz_k` is the forward dynamics with zero speeds
    /// (no velocity products) and no force (eq. (7.4), (7.8)).
    fn drive_impulse(
        &mut self,
        model: &Model,
        x: &[f64],
        _inputs: &Inputs,
        jump: &[f64],
        hinge_jump: &[f64],
    ) -> Solved {
        check_finite(x)?;
        let l = self.layout;
        let mut still = std::mem::take(&mut self.x_still);
        still.copy_from_slice(x);
        still[l.u()].fill(0.0);
        still[l.gamma_dot()].fill(0.0);
        still[l.omega()].fill(0.0);
        let result = solve(model, self, &still, Load::Impulse(jump, hinge_jump));
        self.x_still = still;
        result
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
        motion(model, self, x, out)
    }
}
