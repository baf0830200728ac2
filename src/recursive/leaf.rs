//! The VSCMG leaves of the recursion (docs/recursive.md §3): each device
//! is a massless gimbal body on its node (axis ĝ) carrying a massless rotor
//! body (axis ŝ), two 1-dof rotational joints folded into the node in the
//! outward pass (eq. (R10)–(R13), (R22) on a flexible node) and accelerated
//! in the last pass; a kinematic channel (prescribed, locked) is a driven
//! joint whose torque is an output.

use super::flex::node_motion;
use super::load::Load;
use super::spatial::ang;
use super::workspace::Workspace;
use crate::model::Model;
use crate::system::DynamicsError;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Pass 1 for device `i`: its axes and inertias at the gimbal angle, the
/// rotor (eq. (R11)) and gimbal (eq. (R12)) leaves, and their articulated
/// inertia and bias added to the carrying body, through the node's rotation
/// on a flexible node (eq. (R13), (R22)).
pub(super) fn device_leaves(
    model: &Model,
    ws: &mut Workspace,
    i: usize,
    x: &[f64],
    load: Load,
) -> Result<(), DynamicsError> {
    if model.devices[i].fully_coupled() {
        return super::wheel_leaf::coupled_leaves(model, ws, i, x, load);
    }
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let d = &model.devices[i];
    let gam = x[l.gamma().start + i];
    let gdot = x[l.gamma_dot().start + i];
    let om = x[l.omega().start + i];
    let b = &mut ws.bodies[d.body];
    let ds = &mut ws.dev[i];
    let torques = ws.devices[i];
    let (sg, cg) = gam.sin_cos();
    let g = d.g_B;
    let s = d.s0_B * cg + d.t0_B * sg;
    let t = d.t0_B * cg - d.s0_B * sg;
    let ss = s * s.transpose();
    ds.g = g;
    ds.s = s;
    ds.i_g = ss * d.i_gs + t * t.transpose() * d.i_gt + g * g.transpose() * d.i_gg;
    ds.i_w = ss * d.i_ws + (Matrix3::identity() - ss) * d.i_wt;
    // On a flexible node the device sees the node frame (its axes are
    // fixed there): angular velocity `Rᵀ(ω_B + ω_el)`, eq. (R22).
    let w_b = match (d.node, b.flex) {
        (Some(k), Some(fi)) => {
            let f = model.bodies[d.body].flex.as_ref().unwrap();
            let fs = &mut ws.flex[fi];
            let eta = &x[f.q_offset..f.q_offset + f.n_modes];
            let eta_d = &x[l.nq + f.u_offset..l.nq + f.u_offset + f.n_modes];
            let nm = node_motion(
                f,
                k,
                eta,
                eta_d,
                &b.omega,
                &mut fs.shape,
                &mut ws.dev_cols[i],
            );
            ds.r_el = nm.r_el;
            ds.zeta_n = nm.zeta_w;
            // The node point's position and elastic velocity, for the
            // device point's motion (eq. (R42)).
            ds.rho_n = nm.rho;
            ds.v_el = Vector3::zeros();
            for (c, v) in fs.shape.iter().zip(eta_d) {
                ds.v_el += c * *v;
            }
            nm.r_el.transpose() * (b.omega + nm.w_el)
        }
        _ => b.omega,
    };
    ds.w_n = w_b;
    let w_g = w_b + g * gdot;
    let w_w = w_g + s * om;
    ds.p_g = w_g.cross(&(ds.i_g * w_g));
    ds.p_w = w_w.cross(&(ds.i_w * w_w));
    ds.zeta_g = w_b.cross(&g) * gdot;
    ds.zeta_w = w_g.cross(&s) * om;
    // Rotor, eq. (R11).
    let (ia_w, pa_w) = rotational_leaf(
        ds.i_w,
        ds.p_w,
        &s,
        &ds.zeta_w,
        torques.u_s,
        load.wheel_known(d, i),
        (&mut ds.u_w_vec, &mut ds.d_w, &mut ds.uu_w),
    )
    .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + nd + i })?;
    // Gimbal, eq. (R12).
    let (ia_g, pa_g) = rotational_leaf(
        ds.i_g + ia_w,
        ds.p_g + pa_w,
        &g,
        &ds.zeta_g,
        torques.u_g,
        load.gimbal_known(d, i),
        (&mut ds.u_g_vec, &mut ds.d_g, &mut ds.uu_g),
    )
    .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + i })?;
    // Massless leaves at the node: pure torques, eq. (R13); on a
    // flexible node through the node's rotation, eq. (R22):
    // α_n = Rᵀ(α_B + Σ N_ω,m η̈_m + ζ_n).
    let (ia_g, pa_g) = match (d.node, b.flex) {
        (Some(_), Some(fi)) => {
            let r = ds.r_el;
            let ia = r * ia_g * r.transpose();
            let pa = r * pa_g + ia * ds.zeta_n;
            let fs = &mut ws.flex[fi];
            let cols = &ws.dev_cols[i];
            for m in 0..fs.nm {
                let icm = ia * cols[m];
                let mut top = fs.bm[m].fixed_rows_mut::<3>(0);
                top += icm;
                fs.pe[m] += cols[m].dot(&pa);
                for n in 0..=m {
                    fs.c[(n, m)] += cols[n].dot(&icm);
                }
            }
            (ia, pa)
        }
        _ => (ia_g, pa_g),
    };
    let mut blk = b.ia.fixed_view_mut::<3, 3>(0, 0);
    blk += ia_g;
    let mut top = b.pa.fixed_rows_mut::<3>(0);
    top += pa_g;
    Ok(())
}

/// Pass 3 for device `i`: the node's angular acceleration (eq. (R22)), the
/// gimbal and rotor accelerations (eq. (R12)–(R13)), and the torques that
/// the kinematic channels require.
pub(super) fn device_accelerations(model: &Model, ws: &mut Workspace, i: usize, load: Load) {
    if model.devices[i].fully_coupled() {
        return super::wheel_leaf::coupled_accelerations(model, ws, i, load);
    }
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let d = &model.devices[i];
    let ds = &ws.dev[i];
    let al_b = match (d.node, &model.bodies[d.body].flex) {
        // The node's angular acceleration in its own frame, eq. (R22).
        (Some(_), Some(f)) => {
            let mut al = ang(&ws.bodies[d.body].acc) + ds.zeta_n;
            for (m, c) in ws.dev_cols[i].iter().enumerate() {
                al += c * ws.zdot[f.u_offset + m];
            }
            ds.r_el.transpose() * al
        }
        _ => ang(&ws.bodies[d.body].acc),
    };
    let a1_g = al_b + ds.zeta_g;
    let gdd = leaf_acceleration(load.gimbal_known(d, i), ds.uu_g, &ds.u_g_vec, ds.d_g, &a1_g);
    let al_g = a1_g + ds.g * gdd;
    let a1_w = al_g + ds.zeta_w;
    let omd = leaf_acceleration(load.wheel_known(d, i), ds.uu_w, &ds.u_w_vec, ds.d_w, &a1_w);
    let al_w = a1_w + ds.s * omd;
    ws.zdot[nu + i] = gdd;
    ws.zdot[nu + nd + i] = omd;
    let f_w = ds.i_w * al_w + ds.p_w;
    let f_g = ds.i_g * al_g + ds.p_g + f_w;
    let t = &mut ws.devices[i];
    if d.gimbal.is_kinematic() {
        t.u_g = ds.g.dot(&f_g);
    }
    if d.wheel.is_kinematic() {
        t.u_s = ds.s.dot(&f_w);
    }
}

/// One rotational 1-dof leaf (a rotor on its gimbal, eq. (R11), or a gimbal
/// with its rotor on the node, eq. (R12)) of articulated inertia `ia` and
/// bias `pa` about `axis`, with velocity-product acceleration `zeta`: for a
/// free channel driven by `tau`, `U = I axis`, `D = axis·U`,
/// `u = tau − axis·p`, `Iᵃ = I − U Uᵀ/D`, `pᵃ = p + Iᵃ ζ + U u/D` (stored
/// in `(U, D, u)`); for a kinematic channel of known acceleration `a`,
/// `Iᵃ = I`, `pᵃ = p + I (ζ + axis a)`. `Err` when `D` is not positive.
/// `N = 3` for the balanced leaves (rotational inertias), `N = 6` for a
/// fully coupled wheel's spatial inertias (eq. (R32), `recursive::wheel_leaf`).
pub(super) fn rotational_leaf<const N: usize>(
    ia: SMatrix<f64, N, N>,
    pa: SVector<f64, N>,
    axis: &SVector<f64, N>,
    zeta: &SVector<f64, N>,
    tau: f64,
    known: Option<f64>,
    (u_vec, d, uu): (&mut SVector<f64, N>, &mut f64, &mut f64),
) -> Result<(SMatrix<f64, N, N>, SVector<f64, N>), ()> {
    if let Some(a) = known {
        return Ok((ia, pa + ia * (zeta + axis * a)));
    }
    *u_vec = ia * axis;
    *d = axis.dot(u_vec);
    if d.is_nan() || *d <= 0.0 {
        return Err(());
    }
    *uu = tau - axis.dot(&pa);
    let i_a = ia - *u_vec * u_vec.transpose() / *d;
    Ok((i_a, pa + i_a * zeta + *u_vec * (*uu / *d)))
}

/// The leaf's acceleration in the outward pass (eq. (R11)–(R12)): the known
/// one of a kinematic channel, else `(u − U·a₁)/D` with `a₁` the leaf's
/// acceleration at zero relative acceleration.
fn leaf_acceleration(
    known: Option<f64>,
    uu: f64,
    u_vec: &Vector3<f64>,
    d: f64,
    a1: &Vector3<f64>,
) -> f64 {
    known.unwrap_or_else(|| (uu - u_vec.dot(a1)) / d)
}
