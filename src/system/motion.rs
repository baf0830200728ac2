//! The motion a formulation reports after an evaluation: the pose and
//! velocity of every body and the frame and axes of every VSCMG, all in the
//! inertial frame N. The outputs (body variables, momenta, energies) are
//! computed from it, so they come from the formulation that integrates.

use crate::math::rotation::Quat;
use crate::model::Model;
use nalgebra::{Matrix3, Vector3};

/// Pose and velocity of one body frame `B` (docs/conventions.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    /// Attitude quaternion, scalar first, `B → N`.
    pub q_N_B: Quat,
    pub C_N_B: Matrix3<f64>,
    /// Position and velocity of the body origin.
    pub r_BN_N: Vector3<f64>,
    pub v_BN_N: Vector3<f64>,
    /// Angular velocity of `B`, N components.
    pub omega_BN_N: Vector3<f64>,
}

impl BodyMotion {
    /// At rest at the origin of N, aligned with it.
    pub const REST: BodyMotion = BodyMotion {
        q_N_B: [1.0, 0.0, 0.0, 0.0],
        C_N_B: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        r_BN_N: Vector3::new(0.0, 0.0, 0.0),
        v_BN_N: Vector3::new(0.0, 0.0, 0.0),
        omega_BN_N: Vector3::new(0.0, 0.0, 0.0),
    };
}

impl Default for BodyMotion {
    fn default() -> Self {
        Self::REST
    }
}

/// The frame of one VSCMG: the angular velocity of the node frame it sits
/// on and its gimbal, spin and transverse axes at the current gimbal angle,
/// N components (docs/derivation.md (5.1)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceMotion {
    pub omega_nN_N: Vector3<f64>,
    pub g_N: Vector3<f64>,
    pub s_N: Vector3<f64>,
    pub t_N: Vector3<f64>,
    /// Position and velocity of the device point, N: what the observers
    /// need of a fully coupled wheel (docs/derivation.md (14.13)): the
    /// rigid point's, or the node's (docs/recursive.md (R42)).
    pub r_N: Vector3<f64>,
    pub v_N: Vector3<f64>,
}

impl Default for DeviceMotion {
    fn default() -> Self {
        let z = Vector3::zeros();
        Self {
            omega_nN_N: z,
            g_N: z,
            s_N: z,
            t_N: z,
            r_N: z,
            v_N: z,
        }
    }
}

/// Motor torques of one device: applied (torque, servo channels) or
/// required (prescribed, locked channels), eq. (7.2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorTorques {
    pub u_g: f64,
    pub u_s: f64,
}

/// The motion of the whole system at one state, preallocated per model.
#[derive(Debug, Clone, PartialEq)]
pub struct Motion {
    pub bodies: Vec<BodyMotion>,
    pub devices: Vec<DeviceMotion>,
    pub torques: Vec<MotorTorques>,
}

impl Motion {
    pub fn new(model: &Model) -> Motion {
        Motion {
            bodies: vec![BodyMotion::default(); model.bodies.len()],
            devices: vec![DeviceMotion::default(); model.devices.len()],
            torques: vec![MotorTorques::default(); model.devices.len()],
        }
    }
}

/// A device's axes in N from its node frame's orientation `C_N_n` and its
/// gimbal angle `γ`: `ŝ = cos γ ŝ0 + sin γ t̂0`, `t̂ = cos γ t̂0 − sin γ ŝ0`
/// (docs/derivation.md (5.1)).
pub fn device_axes(
    d: &crate::model::Device,
    c_n: &Matrix3<f64>,
    gamma: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (sg, cg) = gamma.sin_cos();
    (
        c_n * d.g_B,
        c_n * (d.s0_B * cg + d.t0_B * sg),
        c_n * (d.t0_B * cg - d.s0_B * sg),
    )
}
