//! What drives the recursion's passes: the forces of the inputs, or the
//! impulse of a jump of the prescribed gimbal rates (docs/recursive.md §9).

use crate::model::{Channel, Device, HingeDrive, Model};
use crate::system::drive::prescribed_acceleration;
use crate::system::Inputs;

/// What drives the accelerations.
#[derive(Debug, Clone, Copy)]
pub(super) enum Load<'a> {
    /// The inputs, gravity, springs, dampers and motor torques act; a
    /// prescribed or locked gimbal has `γ̈ = 0` between input updates, a
    /// prescribed wheel `Ω̇ = Ω̇_cmd`, a locked one `Ω̇ = 0`.
    Forces(&'a Inputs),
    /// The impulse of a jump of the prescribed gimbal rates (eq. (7.4)) and
    /// hinge rates (eq. (7.8)): no force acts, the state's speeds are zero,
    /// and the known accelerations of the prescribed gimbals are the jumps
    /// (per device), of the prescribed hinge coordinates the hinge jumps
    /// (per speed index; empty: none).
    Impulse(&'a [f64], &'a [f64]),
}

impl Load<'_> {
    pub(super) fn inputs(&self) -> Option<&Inputs> {
        match self {
            Load::Forces(i) => Some(i),
            Load::Impulse(..) => None,
        }
    }

    /// The known acceleration of the prescribed coordinate `k` of body
    /// `j` (speed index `idx`) at time `t`: its profile's (eq. (7.9)–(7.11),
    /// 0 for an input profile) or its jump.
    pub(super) fn hinge_known(&self, model: &Model, j: usize, k: usize, idx: usize, t: f64) -> f64 {
        match (self, &model.bodies[j].joint.drives[k]) {
            (Load::Forces(_), HingeDrive::Prescribed(p)) => prescribed_acceleration(model, p, t),
            (Load::Impulse(_, hinge), _) if !hinge.is_empty() => hinge[idx],
            _ => 0.0,
        }
    }

    /// The known acceleration of device `i`'s gimbal, `None` when free.
    pub(super) fn gimbal_known(&self, d: &Device, i: usize) -> Option<f64> {
        if !d.gimbal.is_kinematic() {
            return None;
        }
        Some(match self {
            Load::Impulse(jump, _) if d.gimbal == Channel::Prescribed => jump[i],
            _ => 0.0,
        })
    }

    /// The known acceleration of device `i`'s wheel, `None` when free.
    pub(super) fn wheel_known(&self, d: &Device, i: usize) -> Option<f64> {
        if !d.wheel.is_kinematic() {
            return None;
        }
        Some(match (self, d.wheel) {
            (Load::Forces(inputs), Channel::Prescribed) => inputs.omega_dot_cmd[i],
            _ => 0.0,
        })
    }
}
