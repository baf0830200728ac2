//! The drive laws of the VSCMG channels and of the hinge coordinates,
//! shared by both formulations: the motor torque a driven channel applies
//! (docs/derivation.md §5) and the force a hinge drive applies (§7.5).

use super::motion::MotorTorques;
use super::state::{Inputs, StateLayout};
use crate::model::{Channel, HingeDrive, HingeServo, Joint, Model, Profile};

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

/// The hinge servo law, eq. (7.12): `τ = clamp(m_eff (ω_bw² (q_cmd − q) +
/// 2 ζ ω_bw (u_cmd − u)) + τ_ff, ±limit)`, with the feed-forward `τ_ff`
/// the actuator input `<body>.joint.tau[k]`.
pub fn hinge_servo(s: &HingeServo, q_cmd: f64, u_cmd: f64, q: f64, u: f64, ff: f64) -> f64 {
    let w = s.bandwidth;
    let m = s.inertia.unwrap_or(0.0);
    let tau = m * (w * w * (q_cmd - q) + 2.0 * s.damping_ratio * w * (u_cmd - u)) + ff;
    tau.clamp(-s.limit, s.limit)
}

/// The force the drive of coordinate `k` of hinge `j` (speed index `idx`)
/// applies at hinge coordinates `q` and speeds `u` (the hinge's own
/// slices): the actuator input when free (on an actuated hinge), the
/// servo's output (with the input as its feed-forward), 0 for a
/// prescribed coordinate, whose force is an unknown of the dynamics
/// (eq. (7.7)).
pub fn hinge_drive_force(
    j: &Joint,
    k: usize,
    idx: usize,
    q: &[f64],
    u: &[f64],
    inputs: &Inputs,
) -> f64 {
    let input = if j.actuated { inputs.tau[idx] } else { 0.0 };
    match &j.drives[k] {
        HingeDrive::Free => input,
        HingeDrive::Prescribed(_) => 0.0,
        HingeDrive::Servo(s) => {
            hinge_servo(s, inputs.q_cmd[idx], inputs.u_cmd[idx], q[k], u[k], input)
        }
    }
}

/// The stiffness `m_eff ω²` and damping `2 ζ ω m_eff` of an unsaturated
/// servo on coordinate `k` of hinge `j` at `q`, `u` (eq. (7.15): the
/// derivatives of (7.12) away from its limit); `None` for other drives
/// and for a servo at its limit, whose force does not depend on the state.
pub fn servo_gains(
    j: &Joint,
    k: usize,
    idx: usize,
    q: &[f64],
    u: &[f64],
    inputs: &Inputs,
) -> Option<(f64, f64)> {
    let HingeDrive::Servo(s) = &j.drives[k] else {
        return None;
    };
    let ff = if j.actuated { inputs.tau[idx] } else { 0.0 };
    let tau = hinge_servo(s, inputs.q_cmd[idx], inputs.u_cmd[idx], q[k], u[k], ff);
    if tau.abs() >= s.limit {
        return None;
    }
    let (w, m) = (s.bandwidth, s.inertia.unwrap_or(0.0));
    Some((m * w * w, 2.0 * s.damping_ratio * w * m))
}

/// The known acceleration of a prescribed coordinate at time `t`: the
/// profile's `u̇(t − t_start)` (eq. (7.9)–(7.11)), 0 for an `input`
/// profile (the rate is held between communication points, eq. (7.8)).
pub fn prescribed_acceleration(model: &Model, p: &Profile, t: f64) -> f64 {
    p.at(t, t - model.simulation.t_start).map_or(0.0, |pt| pt.a)
}

/// Hinge speed indices whose drive is prescribed, ascending.
pub fn prescribed_speeds(model: &Model) -> Vec<usize> {
    let mut out = Vec::new();
    for b in &model.bodies {
        for (k, d) in b.joint.drives.iter().enumerate() {
            if d.is_prescribed() {
                out.push(b.u_offset + k);
            }
        }
    }
    out.sort_unstable();
    out
}

/// Whether a prescribed or servo drive acts on a hinge to the ground: its
/// force is then external (the ground reacts), so the system's momentum
/// is not conserved (the drift monitor does not watch it).
pub fn drives_against_ground(model: &Model) -> bool {
    model
        .bodies
        .iter()
        .any(|b| b.parent.is_none() && b.joint.drives.iter().any(|d| *d != HingeDrive::Free))
}
