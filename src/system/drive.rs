//! The drive laws of the VSCMG channels, shared by both formulations: the
//! motor torque a driven channel applies (docs/derivation.md §5).

use super::motion::MotorTorques;
use super::state::{Inputs, StateLayout};
use crate::model::{Channel, Model};

/// Servo rate loop, eq. (5.8): `u = clamp(J ω_bw (rate_cmd − rate), ±limit)`.
pub fn servo(inertia: f64, bandwidth: f64, limit: f64, cmd: f64, rate: f64) -> f64 {
    (inertia * bandwidth * (cmd - rate)).clamp(-limit, limit)
}

/// The torque a channel in `mode` applies: the command in torque mode, the
/// servo's output in servo mode, 0 for a kinematic (prescribed, locked)
/// channel, whose torque is an unknown of the dynamics (eq. (7.2)).
fn channel_torque(mode: Channel, cmd_torque: f64, servo_torque: impl FnOnce() -> f64) -> f64 {
    match mode {
        Channel::Torque => cmd_torque,
        Channel::Servo => servo_torque(),
        Channel::Prescribed | Channel::Locked => 0.0,
    }
}

/// Applied motor torques of device `i` at state `x` (eq. (5.8)).
pub fn applied_torques(model: &Model, x: &[f64], inputs: &Inputs, i: usize) -> MotorTorques {
    let l = StateLayout::of(model);
    let d = &model.devices[i];
    let s = &d.servo;
    MotorTorques {
        u_g: channel_torque(d.gimbal, inputs.u_g_cmd[i], || {
            servo(
                d.j_g,
                s.gimbal_bandwidth,
                s.gimbal_torque_limit,
                inputs.gamma_dot_cmd[i],
                x[l.gamma_dot().start + i],
            )
        }),
        u_s: channel_torque(d.wheel, inputs.u_s_cmd[i], || {
            servo(
                d.i_ws,
                s.wheel_bandwidth,
                s.wheel_torque_limit,
                inputs.omega_cmd[i],
                x[l.omega().start + i],
            )
        }),
    }
}
