//! Hinge kinematics for every kind of docs/conventions.md §3: the relative rotation and
//! translation of `F_j` in `F_{j-}`, the motion maps from hinge speeds to
//! relative angular velocity (in `F_j`) and relative translational velocity
//! (in `F_{j-}`), and the coordinate rates (docs/derivation.md §3).

use crate::math::rotation::{
    quat_derivative, quat_from_axis_angle, quat_mul, quat_to_matrix, quat_to_rotation_vector, Quat,
};
use crate::model::{Joint, JointKind};
use nalgebra::{Matrix3, Vector3};

/// Largest number of speeds of one hinge (`free`).
pub const MAX_HINGE_SPEEDS: usize = 6;

/// Relative pose and motion maps of one hinge at one state.
#[derive(Debug, Clone, Copy)]
pub struct HingeMotion {
    /// Rotation `F_j` → `F_{j-}`.
    pub q_Fm_F: Quat,
    pub C_Fm_F: Matrix3<f64>,
    /// Origin of `F_j` relative to `F_{j-}`, in `F_{j-}`: `ρ(q)`, eq. (3.1).
    pub r_FFm_Fm: Vector3<f64>,
    /// Columns of `H_ω(q)`: relative angular velocity in `F_j` per speed, eq. (3.2).
    pub h_omega_F: [Vector3<f64>; MAX_HINGE_SPEEDS],
    /// Columns of `H_v`: relative translational velocity `ρ̇` in `F_{j-}` per
    /// speed (constant for every kind), eq. (3.2).
    pub h_v_Fm: [Vector3<f64>; MAX_HINGE_SPEEDS],
    /// `Ḣ_ω u` in `F_j` (non-zero for the universal hinge only), eq. (3.3).
    pub omega_bias_F: Vector3<f64>,
}

impl Default for HingeMotion {
    fn default() -> Self {
        Self {
            q_Fm_F: [1.0, 0.0, 0.0, 0.0],
            C_Fm_F: Matrix3::identity(),
            r_FFm_Fm: Vector3::zeros(),
            h_omega_F: [Vector3::zeros(); MAX_HINGE_SPEEDS],
            h_v_Fm: [Vector3::zeros(); MAX_HINGE_SPEEDS],
            omega_bias_F: Vector3::zeros(),
        }
    }
}

fn quat_at(q: &[f64], off: usize) -> Quat {
    [q[off], q[off + 1], q[off + 2], q[off + 3]]
}

/// Fills `m` for hinge `j` at coordinates `q` and speeds `u` (the hinge's own
/// slices).
pub fn hinge_motion(j: &Joint, q: &[f64], u: &[f64], m: &mut HingeMotion) {
    let z = Vector3::zeros();
    m.omega_bias_F = z;
    match j.kind {
        JointKind::Fixed => {
            m.q_Fm_F = [1.0, 0.0, 0.0, 0.0];
            m.r_FFm_Fm = z;
        }
        JointKind::Revolute => {
            m.q_Fm_F = quat_from_axis_angle(&j.axis, q[0]);
            m.r_FFm_Fm = z;
            m.h_omega_F[0] = j.axis;
            m.h_v_Fm[0] = z;
        }
        JointKind::Prismatic => {
            m.q_Fm_F = [1.0, 0.0, 0.0, 0.0];
            m.r_FFm_Fm = j.axis * q[0];
            m.h_omega_F[0] = z;
            m.h_v_Fm[0] = j.axis;
        }
        JointKind::Cylindrical => {
            m.q_Fm_F = quat_from_axis_angle(&j.axis, q[0]);
            m.r_FFm_Fm = j.axis * q[1];
            m.h_omega_F[0] = j.axis;
            m.h_v_Fm[0] = z;
            m.h_omega_F[1] = z;
            m.h_v_Fm[1] = j.axis;
        }
        JointKind::Universal => {
            // C = R(a1, θ1) R(a2, θ2); ω_rel^F = R2ᵀ a1 θ̇1 + a2 θ̇2.
            let q1 = quat_from_axis_angle(&j.axis, q[0]);
            let q2 = quat_from_axis_angle(&j.axis2, q[1]);
            m.q_Fm_F = quat_mul(&q1, &q2);
            m.r_FFm_Fm = z;
            let r2t_a1 = quat_to_matrix(&q2).transpose() * j.axis;
            m.h_omega_F[0] = r2t_a1;
            m.h_omega_F[1] = j.axis2;
            m.h_v_Fm[0] = z;
            m.h_v_Fm[1] = z;
            // d/dt(R2ᵀ a1) θ̇1 = −θ̇2 θ̇1 a2 × (R2ᵀ a1), eq. (3.3).
            m.omega_bias_F = -(u[1] * u[0]) * j.axis2.cross(&r2t_a1);
        }
        JointKind::Planar => {
            m.q_Fm_F = quat_from_axis_angle(&j.axis, q[2]);
            m.r_FFm_Fm = j.axis2 * q[0] + j.axis3 * q[1];
            m.h_v_Fm[0] = j.axis2;
            m.h_v_Fm[1] = j.axis3;
            m.h_v_Fm[2] = z;
            m.h_omega_F[0] = z;
            m.h_omega_F[1] = z;
            m.h_omega_F[2] = j.axis;
        }
        JointKind::Spherical => {
            m.q_Fm_F = quat_at(q, 0);
            m.r_FFm_Fm = z;
            for k in 0..3 {
                m.h_omega_F[k] = Vector3::ith(k, 1.0);
                m.h_v_Fm[k] = z;
            }
        }
        JointKind::Free => {
            m.q_Fm_F = quat_at(q, 3);
            m.r_FFm_Fm = Vector3::new(q[0], q[1], q[2]);
            for k in 0..3 {
                m.h_v_Fm[k] = Vector3::ith(k, 1.0);
                m.h_omega_F[k] = z;
                m.h_v_Fm[k + 3] = z;
                m.h_omega_F[k + 3] = Vector3::ith(k, 1.0);
            }
        }
    }
    m.C_Fm_F = quat_to_matrix(&m.q_Fm_F);
}

/// Hinge spring deflection per speed index, eq. (3.4)–(3.5): `q − q_rest`
/// for scalar coordinates, the rotation vector `θ` (in `F_j`) for the
/// rotation of a quaternion hinge.
pub fn hinge_deflection(j: &Joint, q: &[f64], out: &mut [f64]) {
    match j.quat_offset() {
        None => {
            for k in 0..j.nu {
                out[k] = q[k] - j.rest[k];
            }
        }
        Some(qo) => {
            let ro = j.rot_speed_offset().unwrap_or(0);
            for k in 0..ro {
                out[k] = q[k] - j.rest[k];
            }
            let th = quat_to_rotation_vector(&[q[qo], q[qo + 1], q[qo + 2], q[qo + 3]]);
            out[ro..ro + 3].copy_from_slice(th.as_slice());
        }
    }
}

/// Coordinate rates `q̇ = f(q, u)`: `q̇ = u` for scalar coordinates and
/// `q̇ = ½ q ⊗ [0, ω]` for quaternions, eq. (2.2).
pub fn coordinate_rates(j: &Joint, q: &[f64], u: &[f64], qd: &mut [f64]) {
    match j.kind {
        JointKind::Fixed => {}
        JointKind::Revolute
        | JointKind::Prismatic
        | JointKind::Cylindrical
        | JointKind::Universal
        | JointKind::Planar => qd.copy_from_slice(u),
        JointKind::Spherical => {
            let d = quat_derivative(&quat_at(q, 0), &Vector3::new(u[0], u[1], u[2]));
            qd[..4].copy_from_slice(&d);
        }
        JointKind::Free => {
            qd[..3].copy_from_slice(&u[..3]);
            let d = quat_derivative(&quat_at(q, 3), &Vector3::new(u[3], u[4], u[5]));
            qd[3..7].copy_from_slice(&d);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::schema::{JointSpec, ModelFile};

    fn joint(kind: &str, extra: &str) -> Joint {
        let text = format!(
            "name = \"t\"\n[[body]]\nname = \"b\"\nparent = \"ground\"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[body.joint]\ntype = \"{kind}\"\n{extra}\n"
        );
        let spec: ModelFile = toml::from_str(&text).unwrap();
        let _ = std::marker::PhantomData::<JointSpec>;
        crate::model::Model::from_spec(&spec).unwrap().bodies[0]
            .joint
            .clone()
    }

    /// The relative angular velocity from `H_ω u` equals the one from
    /// differentiating the rotation numerically: `ω̃ = Cᵀ Ċ`. Central
    /// differences with h = 1e-6 are accurate to ~1e-10 for O(1) rates.
    #[test]
    fn motion_maps_match_finite_differences() {
        let cases = [
            ("revolute", "axis = [0.0, 0.6, 0.8]"),
            ("prismatic", "axis = [1.0, 0.0, 0.0]"),
            ("cylindrical", "axis = [0.0, 0.0, 1.0]"),
            (
                "universal",
                "axis = [1.0, 0.0, 0.0]\naxis2 = [0.0, 1.0, 0.0]",
            ),
            ("planar", "axis = [0.0, 0.0, 1.0]\naxis2 = [1.0, 0.0, 0.0]"),
        ];
        for (kind, extra) in cases {
            let j = joint(kind, extra);
            let q: Vec<f64> = (0..j.nq).map(|k| 0.3 + 0.4 * k as f64).collect();
            let u: Vec<f64> = (0..j.nu).map(|k| 0.7 - 0.5 * k as f64).collect();
            let mut m = HingeMotion::default();
            hinge_motion(&j, &q, &u, &mut m);
            let mut w = Vector3::zeros();
            let mut v = Vector3::zeros();
            for k in 0..j.nu {
                w += m.h_omega_F[k] * u[k];
                v += m.h_v_Fm[k] * u[k];
            }
            let h = 1e-6;
            let step = |s: f64| -> HingeMotion {
                let qs: Vec<f64> = q.iter().zip(&u).map(|(a, b)| a + s * b).collect();
                let mut mm = HingeMotion::default();
                hinge_motion(&j, &qs, &u, &mut mm);
                mm
            };
            let (p, n) = (step(h), step(-h));
            let cdot = (p.C_Fm_F - n.C_Fm_F) / (2.0 * h);
            let wt = m.C_Fm_F.transpose() * cdot;
            let w_fd = Vector3::new(wt[(2, 1)], wt[(0, 2)], wt[(1, 0)]);
            let v_fd = (p.r_FFm_Fm - n.r_FFm_Fm) / (2.0 * h);
            assert!((w - w_fd).norm() < 1e-9, "{kind}: ω {w} vs {w_fd}");
            assert!((v - v_fd).norm() < 1e-9, "{kind}: v {v} vs {v_fd}");
            // Bias Ḣ_ω u: derivative of H_ω(q(t)) u at fixed u.
            let mut wp = Vector3::zeros();
            let mut wn = Vector3::zeros();
            for k in 0..j.nu {
                wp += p.h_omega_F[k] * u[k];
                wn += n.h_omega_F[k] * u[k];
            }
            let bias_fd = (wp - wn) / (2.0 * h);
            assert!((m.omega_bias_F - bias_fd).norm() < 1e-9, "{kind}: bias");
        }
    }
}
