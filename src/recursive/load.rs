//! What drives the recursion's passes: the forces of the inputs, or the
//! impulse of a jump of the prescribed gimbal rates (docs/recursive.md §9).

use crate::model::{Channel, Device};
use crate::system::Inputs;

/// What drives the accelerations.
#[derive(Debug, Clone, Copy)]
pub(super) enum Load<'a> {
    /// The inputs, gravity, springs, dampers and motor torques act; a
    /// prescribed or locked gimbal has `γ̈ = 0` between input updates, a
    /// prescribed wheel `Ω̇ = Ω̇_cmd`, a locked one `Ω̇ = 0`.
    Forces(&'a Inputs),
    /// The impulse of a jump of the prescribed gimbal rates (eq. (7.4)): no
    /// force acts, the state's speeds are zero, and the known accelerations
    /// of the prescribed gimbals are the jumps (per device).
    Impulse(&'a [f64]),
}

impl Load<'_> {
    pub(super) fn inputs(&self) -> Option<&Inputs> {
        match self {
            Load::Forces(i) => Some(i),
            Load::Impulse(_) => None,
        }
    }

    /// The known acceleration of device `i`'s gimbal, `None` when free.
    pub(super) fn gimbal_known(&self, d: &Device, i: usize) -> Option<f64> {
        if !d.gimbal.is_kinematic() {
            return None;
        }
        Some(match self {
            Load::Impulse(jump) if d.gimbal == Channel::Prescribed => jump[i],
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
