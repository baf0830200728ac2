//! The motion of bodies and device frames from the recursion's own results
//! (docs/recursive.md §9): one outward pass over the transforms, motion
//! subspaces and node columns that the last `accelerations` left in the
//! workspace, so the outputs of a recursive simulation cost O(n).

use super::spatial::{ang, join};
use super::workspace::Workspace;
use crate::math::rotation::{quat_conj, quat_mul, Quat};
use crate::model::Model;
use crate::system::motion::device_axes;
use crate::system::{BodyMotion, DeviceMotion, Motion};
use nalgebra::{Matrix3, Vector3, Vector6};

/// Quaternion of the Cayley rotation of the elastic rotation vector
/// `θ = Σ Ψ_m η_m` of node `k` (Gibbs vector `θ/2`, eq. (R16)):
/// `[1, θ/2] / √(1 + |θ|²/4)`.
fn node_quaternion(f: &crate::flex::body::FlexBody, k: usize, eta: &[f64]) -> Quat {
    let mut th = Vector3::zeros();
    for (m, psi) in f.nodes[k].psi.iter().enumerate() {
        th += psi * eta[m];
    }
    let s = 1.0 / (1.0 + 0.25 * th.norm_squared()).sqrt();
    [s, 0.5 * th.x * s, 0.5 * th.y * s, 0.5 * th.z * s]
}

/// The position of `B`'s origin from its carrier's origin, in `B`
/// components, read off the motion transform `X = [E 0; −r̃ E  E]`
/// (eq. (R2)): `r̃ = −X₂₁ Eᵀ`. For a body on a flexible node, `X` is the
/// composite `X_nc X_Bn` (eq. (R21)), and `r` the whole offset.
fn offset(x: &nalgebra::Matrix6<f64>) -> Vector3<f64> {
    let e = x.fixed_view::<3, 3>(0, 0);
    let rx: Matrix3<f64> = -x.fixed_view::<3, 3>(3, 0) * e.transpose();
    Vector3::new(rx[(2, 1)], rx[(0, 2)], rx[(1, 0)])
}

/// Fills `out` at state `x`, which the last `accelerations` call used.
/// Spatial velocity `[ω; v_B]` of body `j` in its own frame from its
/// carrier's `v_c` (the parent's, in the parent's components):
/// `V_B = X V_c + S u + Σ N_c,m η̇_m` (eq. (R3), (R21), (R26)).
pub(super) fn spatial_velocity(
    model: &Model,
    ws: &Workspace,
    j: usize,
    x: &[f64],
    v_c: &Vector6<f64>,
) -> Vector6<f64> {
    let l = ws.layout;
    let body = &model.bodies[j];
    let b = &ws.bodies[j];
    let u = &x[l.nq + body.u_offset..l.nq + body.u_offset + body.joint.nu];
    let mut v = b.x * v_c;
    for (k, uk) in u.iter().enumerate() {
        v += b.s.column(k) * *uk;
    }
    if let (Some(p), Some(_)) = (body.parent, b.parent_flex) {
        let f = model.bodies[p].flex.as_ref().unwrap();
        for (m, c) in ws.node_cols[j].iter().enumerate() {
            v += c * x[l.nq + f.u_offset + m];
        }
    }
    v
}

pub(super) fn motion(model: &Model, ws: &Workspace, x: &[f64], out: &mut Motion) {
    let l = ws.layout;
    for (j, body) in model.bodies.iter().enumerate() {
        let jt = &body.joint;
        let b = &ws.bodies[j];
        // The carrier: its quaternion, origin, and spatial velocity in its
        // own components; on a flexible node, the node frame's rotation.
        let (q_c, r_c, v_c) = match body.parent {
            None => ([1.0, 0.0, 0.0, 0.0], Vector3::zeros(), Vector6::zeros()),
            Some(p) => {
                let pm = &out.bodies[p];
                let ct = pm.C_N_B.transpose();
                let v_p = join(&(ct * pm.omega_BN_N), &(ct * pm.v_BN_N));
                let q = match (&model.bodies[p].flex, jt.parent_node) {
                    (Some(f), Some(k)) => {
                        let eta = &x[f.q_offset..f.q_offset + f.n_modes];
                        quat_mul(&pm.q_N_B, &node_quaternion(f, k, eta))
                    }
                    _ => pm.q_N_B,
                };
                (q, pm.r_BN_N, v_p)
            }
        };
        let v = spatial_velocity(model, ws, j, x, &v_c);
        // Frames along the hinge, as (R1): q_N_B = q_c q_P_Fm q_Fm_F q_B_Fᵀ.
        let q_N_B = quat_mul(
            &quat_mul(&quat_mul(&q_c, &jt.q_P_Fm), &b.hinge.q_Fm_F),
            &quat_conj(&jt.q_B_F),
        );
        out.bodies[j] = BodyMotion {
            q_N_B,
            C_N_B: b.C_N_B,
            r_BN_N: r_c + b.C_N_B * offset(&b.x),
            v_BN_N: b.C_N_B * Vector3::new(v[3], v[4], v[5]),
            omega_BN_N: b.C_N_B * ang(&v),
        };
    }
    for (i, d) in model.devices.iter().enumerate() {
        let ds = &ws.dev[i];
        let c_n = ws.bodies[d.body].C_N_B * ds.r_el;
        let (g_N, s_N, t_N) = device_axes(d, &c_n, x[l.gamma().start + i]);
        // The device point, eq. (R42): a rigid point `p`, or the node at
        // `ρ_n` moving elastically at `ρ̇_n` (both left by the last pass).
        let bm = &out.bodies[d.body];
        let (rho, v_el) = match (d.node, &model.bodies[d.body].flex) {
            (Some(_), Some(_)) => (bm.C_N_B * ds.rho_n, bm.C_N_B * ds.v_el),
            _ => (bm.C_N_B * d.r_NB_B, Vector3::zeros()),
        };
        out.devices[i] = DeviceMotion {
            omega_nN_N: c_n * ds.w_n,
            g_N,
            s_N,
            t_N,
            r_N: bm.r_BN_N + rho,
            v_N: bm.v_BN_N + bm.omega_BN_N.cross(&rho) + v_el,
        };
        out.torques[i] = ws.devices[i];
    }
}
