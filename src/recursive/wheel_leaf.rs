//! A fully coupled wheel in the recursion (docs/recursive.md §12): the
//! rotor leaf carries the wheel's spatial inertia about the device point
//! `P` (mass `m_W` at `r`, inertia `I_W + ΔI`, docs/derivation.md (14.7)),
//! the gimbal leaf passes a 6×6 articulated inertia, and both are moved
//! from `P` to the body origin. Both joints turn about axes through `P`, so
//! their motion subspaces are `[axis; 0]` and their velocity-product
//! accelerations `[ζ; 0]`. `P` is a rigid point of the body (eq. (R34)) or
//! a flexible node, whose frame moves with the body's modal rates (eq.
//! (R39)–(R41)): the articulated inertia then also enters the body's modal
//! rows, as a child body's on a node does (eq. (R21)).

use super::flex::node_motion;
use super::leaf::rotational_leaf;
use super::load::Load;
use super::spatial::{join, motion_transform, spatial_inertia};
use super::workspace::Workspace;
use crate::model::Model;
use crate::system::imbalance::wheel_offset;
use crate::system::DynamicsError;
use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

/// Scratch of one fully coupled wheel's leaves: spatial inertias and bias
/// forces about `P` of the rotor and gimbal, joint axes, velocity-product
/// accelerations, the articulated `(U, D, 𝑢)` of each free joint, the
/// transform from the body origin to `P` (to the node frame at `P` on a
/// node) and `P`'s velocity-product acceleration (eq. (R32)–(R34), (R39)),
/// and on a flexible node the columns `N_m` of the body's modal rates in
/// `P`'s motion (eq. (R39), sized in `Workspace::try_new`).
#[derive(Debug, Clone, Default)]
pub(super) struct WheelLeaf {
    i_w: Matrix6<f64>,
    p_w: Vector6<f64>,
    i_g: Matrix6<f64>,
    p_g: Vector6<f64>,
    s_w: Vector6<f64>,
    s_g: Vector6<f64>,
    zeta_w: Vector6<f64>,
    zeta_g: Vector6<f64>,
    u_w: Vector6<f64>,
    d_w: f64,
    uu_w: f64,
    u_g: Vector6<f64>,
    d_g: f64,
    uu_g: f64,
    x_p: Matrix6<f64>,
    c_p: Vector6<f64>,
    pub(super) cols: Vec<Vector6<f64>>,
}

/// The carrier of device `i`'s point `P`: `(X, c_P, ω_n, g_n)`, the motion
/// transform from the body origin to `P` (eq. (R34)), `P`'s
/// velocity-product acceleration, the angular velocity of the frame the
/// device's axes are fixed in and gravity, in that frame's components. On
/// a flexible node, eq. (R39): `X = X_Bn`, `c_P = [Rᵀ ζ_nω; Rᵀ ζ_nv]`,
/// `ω_n = Rᵀ (ω + ω_el)`, with the columns `N_m` written into the leaf and
/// the node's rotation, position and elastic velocity into the device
/// scratch (eq. (R42)).
fn carrier(
    model: &Model,
    ws: &mut Workspace,
    i: usize,
    x: &[f64],
    g_b: Vector3<f64>,
) -> (Matrix6<f64>, Vector6<f64>, Vector3<f64>, Vector3<f64>) {
    let l = ws.layout;
    let d = &model.devices[i];
    let b = &ws.bodies[d.body];
    let w = b.omega;
    let (Some(k), Some(fi)) = (d.node, b.flex) else {
        // A rigid point, eq. (R34): a_P = X a_B + [0; ω × (ω × p)].
        let p = d.r_NB_B;
        return (
            motion_transform(&Matrix3::identity(), &p),
            join(&Vector3::zeros(), &w.cross(&w.cross(&p))),
            w,
            g_b,
        );
    };
    let f = model.bodies[d.body].flex.as_ref().unwrap();
    let fs = &mut ws.flex[fi];
    let eta = &x[f.q_offset..f.q_offset + f.n_modes];
    let eta_d = &x[l.nq + f.u_offset..l.nq + f.u_offset + f.n_modes];
    let nm = node_motion(f, k, eta, eta_d, &w, &mut fs.shape, &mut ws.dev_cols[i]);
    let rt = nm.r_el.transpose();
    let ds = &mut ws.dev[i];
    ds.r_el = nm.r_el;
    ds.zeta_n = nm.zeta_w;
    ds.rho_n = nm.rho;
    ds.v_el = Vector3::zeros();
    let cols = &mut ws.wheel[i].cols;
    for m in 0..f.n_modes {
        cols[m] = join(&(rt * ws.dev_cols[i][m]), &(rt * fs.shape[m]));
        ds.v_el += fs.shape[m] * eta_d[m];
    }
    (
        motion_transform(&rt, &(rt * nm.rho)),
        join(&(rt * nm.zeta_w), &(rt * nm.zeta_v)),
        rt * (w + nm.w_el),
        rt * g_b,
    )
}

/// Pass 1 for the fully coupled device `i`: the rotor (eq. (R32)) and
/// gimbal (eq. (R33)) leaves, in the components of the frame the device's
/// axes are fixed in (the body's, or the node's, eq. (R39)), and their
/// articulated inertia and bias moved to the carrying body's origin (eq.
/// (R34)) and, on a flexible node, into its modal rows (eq. (R40)).
pub(super) fn coupled_leaves(
    model: &Model,
    ws: &mut Workspace,
    i: usize,
    x: &[f64],
    load: Load,
) -> Result<(), DynamicsError> {
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let d = &model.devices[i];
    let Some(im) = d.imbalance else { return Ok(()) };
    let gam = x[l.gamma().start + i];
    let gdot = x[l.gamma_dot().start + i];
    let om = x[l.omega().start + i];
    let theta = x[l.theta().start + im.slot];
    let torques = ws.devices[i];
    // Gravity on the wheel as on the bodies (aba.rs): not in an impulse.
    let g_b = match load.inputs() {
        Some(_) => ws.bodies[d.body].C_N_B.transpose() * model.gravity,
        None => Vector3::zeros(),
    };
    let (x_p, c_p, w, g_b) = carrier(model, ws, i, x, g_b);
    let (sg, cg) = gam.sin_cos();
    let g = d.g_B;
    let s = d.s0_B * cg + d.t0_B * sg;
    let t = d.t0_B * cg - d.s0_B * sg;
    let ss = s * s.transpose();
    let i_g3 = ss * d.i_gs + t * t.transpose() * d.i_gt + g * g.transpose() * d.i_gg;
    let (r, di) = wheel_offset(d, theta, &s, &t, &g);
    let i_w3 = ss * d.i_ws + (Matrix3::identity() - ss) * d.i_wt + di;
    let ds = &mut ws.dev[i];
    ds.g = g;
    ds.s = s;
    ds.w_n = w;
    ds.i_g = i_g3;
    ds.i_w = i_w3;
    let w_g = w + g * gdot;
    let w_w = w_g + s * om;
    let mw = d.wheel_mass;
    let wl = &mut ws.wheel[i];
    // The wheel about P, eq. (R32): [ω_W × I ω_W + r × f; f], f = m_W
    // (ω_W × (ω_W × r) − g).
    let f_c = (w_w.cross(&w_w.cross(&r)) - g_b) * mw;
    wl.i_w = spatial_inertia(mw, &r, &i_w3);
    wl.p_w = join(&(w_w.cross(&(i_w3 * w_w)) + r.cross(&f_c)), &f_c);
    wl.i_g = Matrix6::zeros();
    wl.i_g.fixed_view_mut::<3, 3>(0, 0).copy_from(&i_g3);
    wl.p_g = join(&w_g.cross(&(i_g3 * w_g)), &Vector3::zeros());
    wl.s_w = join(&s, &Vector3::zeros());
    wl.s_g = join(&g, &Vector3::zeros());
    wl.zeta_w = join(&(w_g.cross(&s) * om), &Vector3::zeros());
    wl.zeta_g = join(&(w.cross(&g) * gdot), &Vector3::zeros());
    let (ia_w, pa_w) = rotational_leaf(
        wl.i_w,
        wl.p_w,
        &wl.s_w,
        &wl.zeta_w,
        torques.u_s,
        load.wheel_known(d, i),
        (&mut wl.u_w, &mut wl.d_w, &mut wl.uu_w),
    )
    .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + nd + i })?;
    let (ia_g, pa_g) = rotational_leaf(
        wl.i_g + ia_w,
        wl.p_g + pa_w,
        &wl.s_g,
        &wl.zeta_g,
        torques.u_g,
        load.gimbal_known(d, i),
        (&mut wl.u_g, &mut wl.d_g, &mut wl.uu_g),
    )
    .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + i })?;
    // From P to the body origin, eq. (R34), (R40): a_P = X a_B (+ Σ N_m
    // η̈_m on a node) + c_P.
    wl.x_p = x_p;
    wl.c_p = c_p;
    let xt = x_p.transpose();
    let pa = pa_g + ia_g * c_p;
    if let Some(fi) = ws.bodies[d.body].flex.filter(|_| d.node.is_some()) {
        // The body's modal rows, eq. (R40): M_rη,m += Xᵀ Iᵃ N_m,
        // M_ηη,mn += N_mᵀ Iᵃ N_n, p_η,m += N_m·p'.
        let fs = &mut ws.flex[fi];
        for m in 0..fs.nm {
            let icm = ia_g * wl.cols[m];
            fs.bm[m] += xt * icm;
            fs.pe[m] += wl.cols[m].dot(&pa);
            for n in 0..=m {
                fs.c[(n, m)] += wl.cols[n].dot(&icm);
            }
        }
    }
    let b = &mut ws.bodies[d.body];
    b.ia += xt * ia_g * x_p;
    b.pa += xt * pa;
    Ok(())
}

/// Pass 3 for the fully coupled device `i`: `P`'s acceleration (with the
/// body's modal accelerations on a node, eq. (R41)), the gimbal and rotor
/// accelerations and the torques of the kinematic channels (eq. (R35)).
pub(super) fn coupled_accelerations(model: &Model, ws: &mut Workspace, i: usize, load: Load) {
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let d = &model.devices[i];
    let wl = &ws.wheel[i];
    let mut a_p = wl.x_p * ws.bodies[d.body].acc + wl.c_p;
    if let (Some(_), Some(f)) = (d.node, &model.bodies[d.body].flex) {
        for (m, c) in wl.cols.iter().enumerate() {
            a_p += c * ws.zdot[f.u_offset + m];
        }
    }
    let a1_g = a_p + wl.zeta_g;
    let gdd = load
        .gimbal_known(d, i)
        .unwrap_or_else(|| (wl.uu_g - wl.u_g.dot(&a1_g)) / wl.d_g);
    let a_g = a1_g + wl.s_g * gdd;
    let a1_w = a_g + wl.zeta_w;
    let omd = load
        .wheel_known(d, i)
        .unwrap_or_else(|| (wl.uu_w - wl.u_w.dot(&a1_w)) / wl.d_w);
    let a_w = a1_w + wl.s_w * omd;
    ws.zdot[nu + i] = gdd;
    ws.zdot[nu + nd + i] = omd;
    let f_w = wl.i_w * a_w + wl.p_w;
    let f_g = wl.i_g * a_g + wl.p_g + f_w;
    let t = &mut ws.devices[i];
    if d.gimbal.is_kinematic() {
        t.u_g = wl.s_g.dot(&f_g);
    }
    if d.wheel.is_kinematic() {
        t.u_s = wl.s_w.dot(&f_w);
    }
}
