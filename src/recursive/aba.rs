//! The articulated-body algorithm with VSCMG leaves and flexible bodies
//! (docs/recursive.md §2–5), as Pinocchio's `aba.hxx` organises it: one
//! short step per body in each pass, and one per device leaf:
//!
//! 1. outward ([`outward_body`], [`device_leaves`]): kinematics, rigid-body,
//!    particle and device inertias and biases, node motion;
//! 2. inward ([`inward_body`]): modal condensation and articulated inertias;
//! 3. outward ([`accelerate_body`], [`device_accelerations`]): hinge and
//!    modal accelerations, the devices' accelerations and the torques of the
//!    kinematically driven channels.
//!
//! Every body-level operation has a size fixed by the body (6×6, or
//! `n_m`-sized for a body of `n_m` modes), so the cost is linear in the
//! number of bodies and devices.

use super::flex::{node_motion, NodeMotion};
use super::leaf::{device_accelerations, device_leaves};
use super::load::Load;
use super::modal::{condense, flexible_body};
use super::spatial::{join, motion_transform};
use super::workspace::Workspace;
use crate::hinge::{hinge_deflection, hinge_motion, MAX_HINGE_SPEEDS};
use crate::model::Model;
use crate::system::drive::{applied_torques, hinge_drive_force};
use crate::system::{check_finite, DynamicsError, Inputs, MotorTorques, Solved};
use nalgebra::{Cholesky, Matrix3, Matrix6, Vector3, Vector6};

/// Forward dynamics: afterwards `ws.zdot` holds `[u̇ | γ̈ | Ω̇]` and
/// `ws.devices[i]` the motor torques. Allocation-free.
pub fn accelerations(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) -> Solved {
    check_finite(x)?;
    solve(model, ws, x, Load::Forces(inputs))
}

/// The three passes at state `x` under `load`.
pub(super) fn solve(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    load: Load,
) -> Result<(), DynamicsError> {
    // Motor torques of the driven channels, eq. (R14).
    for i in 0..model.devices.len() {
        ws.devices[i] = match load {
            Load::Forces(inputs) => applied_torques(model, x, inputs, i),
            Load::Impulse(..) => MotorTorques::default(),
        };
    }
    ws.ext_power = 0.0;
    for j in 0..model.bodies.len() {
        outward_body(model, ws, j, x, load);
    }
    for i in 0..model.devices.len() {
        device_leaves(model, ws, i, x, load)?;
    }
    for j in (0..model.bodies.len()).rev() {
        inward_body(model, ws, j)?;
    }
    for j in 0..model.bodies.len() {
        accelerate_body(model, ws, j);
    }
    for i in 0..model.devices.len() {
        device_accelerations(model, ws, i, load);
    }
    Ok(())
}

/// The carrier of body `j`'s `F_{j-}`: the parent body, or the node frame
/// of a flexible parent (eq. (R21)): its orientation, angular velocity (in
/// its own components), the offset of `F_{j-}` from its origin, and the
/// node's motion. On a node, writes the node's columns `[N_ω,m; ρ_,m]`
/// (parent components) into `ws.node_cols[j]`.
fn carrier(
    model: &Model,
    ws: &mut Workspace,
    j: usize,
    x: &[f64],
) -> (Matrix3<f64>, Vector3<f64>, Vector3<f64>, Option<NodeMotion>) {
    let jt = &model.bodies[j].joint;
    let Some(p) = model.bodies[j].parent else {
        return (Matrix3::identity(), Vector3::zeros(), jt.r_FmP_P, None);
    };
    let pb = &ws.bodies[p];
    let (Some(fi), Some(k)) = (pb.flex, jt.parent_node) else {
        return (pb.C_N_B, pb.omega, jt.r_FmP_P, None);
    };
    let l = ws.layout;
    let f = model.bodies[p].flex.as_ref().unwrap();
    let fs = &mut ws.flex[fi];
    let eta = &x[f.q_offset..f.q_offset + f.n_modes];
    let eta_d = &x[l.nq + f.u_offset..l.nq + f.u_offset + f.n_modes];
    let nm = node_motion(f, k, eta, eta_d, &pb.omega, &mut fs.shape, &mut fs.shape_w);
    let cols = &mut ws.node_cols[j];
    for m in 0..f.n_modes {
        cols[m] = join(&fs.shape_w[m], &fs.shape[m]);
    }
    (
        pb.C_N_B * nm.r_el,
        nm.r_el.transpose() * (pb.omega + nm.w_el),
        Vector3::zeros(),
        Some(nm),
    )
}

/// Pass 1 for body `j`: frames, transform, motion subspace, velocity and
/// velocity-product acceleration (eq. (R1)–(R3), (R21) on a node), then its
/// bias force and hinge forces ([`body_forces`]).
fn outward_body(model: &Model, ws: &mut Workspace, j: usize, x: &[f64], load: Load) {
    let l = ws.layout;
    let body = &model.bodies[j];
    let jt = &body.joint;
    let qj = &x[body.q_offset..body.q_offset + jt.nq];
    let uj = &x[l.nq + body.u_offset..l.nq + body.u_offset + jt.nu];
    let (C_N_P, w_P, r_FmP, on_node) = carrier(model, ws, j, x);
    let b = &mut ws.bodies[j];
    hinge_motion(jt, qj, uj, &mut b.hinge);
    let hm = &b.hinge;
    // Frames and offsets, eq. (R1).
    let C_B_Fm = jt.C_B_F * hm.C_Fm_F.transpose();
    let e = C_B_Fm * jt.C_P_Fm.transpose();
    let d_B = e * (r_FmP + jt.C_P_Fm * hm.r_FFm_Fm);
    let e_B = -jt.r_FB_B;
    b.C_N_B = C_N_P * e.transpose();
    b.x = motion_transform(&e, &(d_B + e_B));
    // Motion subspace and relative velocity, eq. (R3).
    let wp = e * w_P;
    let mut w_rel = Vector3::zeros();
    let mut v_rel = Vector3::zeros();
    b.s = Matrix6::zeros();
    for k in 0..jt.nu {
        let sw = jt.C_B_F * hm.h_omega_F[k];
        let sv_o = C_B_Fm * hm.h_v_Fm[k];
        w_rel += sw * uj[k];
        v_rel += sv_o * uj[k];
        b.s.fixed_view_mut::<6, 1>(0, k)
            .copy_from(&join(&sw, &(sv_o + sw.cross(&e_B))));
    }
    let w = wp + w_rel;
    b.omega = w;
    // Velocity-product acceleration, eq. (R3).
    let zeta_w = wp.cross(&w_rel) + jt.C_B_F * hm.omega_bias_F;
    let zeta_v = zeta_w.cross(&e_B)
        + wp.cross(&wp.cross(&d_B))
        + 2.0 * wp.cross(&v_rel)
        + w.cross(&w.cross(&e_B));
    b.zeta = join(&zeta_w, &zeta_v);
    // On a flexible node, eq. (R21): compose with the node's motion
    // relative to the parent's frame, X = X_nc X_Bn, N_c = X_nc N_n,
    // ζ = ζ_rigid + X_nc ζ_n.
    if let Some(nm) = on_node {
        let rt = nm.r_el.transpose();
        let x_nc = b.x;
        b.x = x_nc * motion_transform(&rt, &(rt * nm.rho));
        b.zeta += x_nc * join(&(rt * nm.zeta_w), &(rt * nm.zeta_v));
        for c in ws.node_cols[j].iter_mut() {
            let cw = Vector3::new(c[0], c[1], c[2]);
            let cv = Vector3::new(c[3], c[4], c[5]);
            *c = x_nc * join(&(rt * cw), &(rt * cv));
        }
    }
    body_forces(model, ws, j, x, load);
}

/// Pass 1, body `j`'s Newton–Euler bias less its applied forces (eq.
/// (R4)–(R5)), its hinge forces (eq. (R8)) and, for a flexible body, its
/// particle and modal terms (eq. (R17)–(R19)). Under an impulse load only
/// the inertia is kept (the speeds are zero, and no force acts).
fn body_forces(model: &Model, ws: &mut Workspace, j: usize, x: &[f64], load: Load) {
    let l = ws.layout;
    let body = &model.bodies[j];
    let jt = &body.joint;
    let inputs = load.inputs();
    let t = ws.t;
    let b = &mut ws.bodies[j];
    let w = b.omega;
    let m = body.mass;
    let c = body.r_CB_B;
    let wwc = w.cross(&w.cross(&c));
    let g_B = match inputs {
        Some(_) => b.C_N_B.transpose() * model.gravity,
        None => Vector3::zeros(),
    };
    let mut n = w.cross(&(body.I_C_B * w)) + c.cross(&(wwc * m)) - c.cross(&(g_B * m));
    let mut f = wwc * m - g_B * m;
    if let (true, Some(inp)) = (body.external_load, inputs) {
        n -= inp.t_ext[j];
        f -= inp.f_ext[j];
    }
    b.ia = b.inertia;
    b.pa = join(&n, &f);
    // Hinge forces, eq. (R8).
    b.u_vec = Vector6::zeros();
    if let (true, Some(inp)) = (jt.nu > 0, inputs) {
        let qj = &x[body.q_offset..body.q_offset + jt.nq];
        let uj = &x[l.nq + body.u_offset..l.nq + body.u_offset + jt.nu];
        let mut defl = [0.0; MAX_HINGE_SPEEDS];
        hinge_deflection(jt, qj, &mut defl);
        for k in 0..jt.nu {
            let idx = body.u_offset + k;
            // The drive: input, servo (eq. (7.12)) or 0 when prescribed.
            let drive = hinge_drive_force(jt, k, idx, qj, uj, inp);
            ws.tau_drive[idx] = drive;
            b.u_vec[k] = -jt.stiffness[k] * defl[k] - jt.damping[k] * uj[k] + drive;
        }
    }
    if b.any_prescribed {
        // Hybrid dynamics, eq. (R29): the prescribed columns leave `S`.
        b.s_free = b.s;
        for k in 0..jt.nu {
            if b.prescribed[k] {
                b.s_free.column_mut(k).fill(0.0);
                b.ud_known[k] = load.hinge_known(model, j, k, body.u_offset + k, t);
            }
        }
    }
    if let (Some(fi), Some(fb)) = (b.flex, body.flex.as_ref()) {
        let eta = &x[fb.q_offset..fb.q_offset + fb.n_modes];
        let eta_d = &x[l.nq + fb.u_offset..l.nq + fb.u_offset + fb.n_modes];
        // Its invariant form when it has one (built with the workspace),
        // eq. (R36)–(R38); its particles otherwise, eq. (R17)–(R18).
        let mass = ws.mass_form[fi].as_ref().unwrap_or(fb);
        flexible_body(
            mass,
            &mut ws.flex[fi],
            b,
            &g_B,
            eta,
            eta_d,
            inputs.is_some(),
        );
    }
    if let Some(inp) = inputs {
        // Point loads and the external loads' power, eq. (R27)–(R28).
        super::point_loads::add_point_loads(model, ws, j, x, inp);
    }
}

/// Pass 2 for body `j`: modal condensation (eq. (R20)), the hinge's
/// articulated inertia and bias (eq. (R6)–(R7)), and their transfer to the
/// parent, with the parent's modal rows on a flexible node (eq. (R21)).
fn inward_body(model: &Model, ws: &mut Workspace, j: usize) -> Result<(), DynamicsError> {
    let body = &model.bodies[j];
    let nuj = body.joint.nu;
    let b = &mut ws.bodies[j];
    if let (Some(fi), Some(fb)) = (b.flex, body.flex.as_ref()) {
        condense(&mut ws.flex[fi], b).map_err(|m| {
            DynamicsError::MassMatrixNotPositiveDefinite {
                pivot: fb.u_offset + m,
            }
        })?;
    }
    let s_reduced = if b.any_prescribed { b.s_free } else { b.s };
    b.u_mat = b.ia * s_reduced;
    let mut dm = s_reduced.transpose() * b.u_mat;
    for k in 0..6 {
        if k >= nuj || b.prescribed[k] {
            dm[(k, k)] = 1.0;
        }
    }
    // Symmetrise against round-off before the factorisation.
    let dm = (dm + dm.transpose()) * 0.5;
    let chol = Cholesky::new(dm).ok_or(DynamicsError::MassMatrixNotPositiveDefinite {
        pivot: body.u_offset,
    })?;
    b.d_inv = chol.inverse();
    for k in 0..nuj {
        let sk = b.s.column(k);
        b.u_vec[k] -= sk.dot(&b.pa);
    }
    let ia = b.ia - b.u_mat * b.d_inv * b.u_mat.transpose();
    let pa = if b.any_prescribed {
        // The known accelerations join the bias, eq. (R30).
        let zeta = b.zeta + b.s * b.ud_known;
        b.pa + ia * zeta + b.u_mat * (b.d_inv * free_part(b.u_vec, &b.prescribed))
    } else {
        b.pa + ia * b.zeta + b.u_mat * (b.d_inv * b.u_vec)
    };
    let Some(p) = body.parent else {
        return Ok(());
    };
    let x = b.x;
    let xt = x.transpose();
    // On a flexible node, the parent's modal rows and columns too,
    // eq. (R21): M_rη,m += Xᵀ I^a N_m, M_ηη,mn += N_mᵀ I^a N_n,
    // p_η,m += N_m·p^a.
    if let Some(fi) = b.parent_flex {
        let cols = &ws.node_cols[j];
        let fs = &mut ws.flex[fi];
        for m in 0..fs.nm {
            let icm = ia * cols[m];
            fs.bm[m] += xt * icm;
            fs.pe[m] += cols[m].dot(&pa);
            for n in 0..=m {
                fs.c[(n, m)] += cols[n].dot(&icm);
            }
        }
    }
    let pb = &mut ws.bodies[p];
    pb.ia += xt * ia * x;
    pb.pa += xt * pa;
    Ok(())
}

/// `u` with the entries of the prescribed coordinates zeroed.
fn free_part(u: Vector6<f64>, prescribed: &[bool; 6]) -> Vector6<f64> {
    let mut out = u;
    for (k, p) in prescribed.iter().enumerate() {
        if *p {
            out[k] = 0.0;
        }
    }
    out
}

/// Pass 3 for body `j`: its hinge accelerations and classical spatial
/// acceleration (eq. (R9)), with the parent's modal accelerations on a
/// node, and its own modal accelerations (eq. (R23)).
fn accelerate_body(model: &Model, ws: &mut Workspace, j: usize) {
    let body = &model.bodies[j];
    let a_p = match body.parent {
        Some(p) => ws.bodies[p].acc,
        None => Vector6::zeros(),
    };
    let b = &mut ws.bodies[j];
    let mut a1 = b.x * a_p + b.zeta;
    if let (Some(p), Some(_)) = (body.parent, b.parent_flex) {
        // The parent's modal accelerations move the node, eq. (R23).
        let f = model.bodies[p].flex.as_ref().unwrap();
        for (m, c) in ws.node_cols[j].iter().enumerate() {
            a1 += c * ws.zdot[f.u_offset + m];
        }
    }
    if b.any_prescribed {
        a1 += b.s * b.ud_known;
        let ud = b.d_inv * (free_part(b.u_vec, &b.prescribed) - b.u_mat.transpose() * a1);
        let mut a = a1;
        for k in 0..body.joint.nu {
            if !b.prescribed[k] {
                a += b.s.column(k) * ud[k];
                ws.zdot[body.u_offset + k] = ud[k];
            }
        }
        // The force a prescribed coordinate needs, eq. (R31):
        // τ_k = s_kᵀ (I^a a + p^a) − Q_k = s_kᵀ I^a a − u_k.
        let ia_a = b.ia * a;
        for k in 0..body.joint.nu {
            if b.prescribed[k] {
                ws.zdot[body.u_offset + k] = b.ud_known[k];
                ws.tau_drive[body.u_offset + k] = b.s.column(k).dot(&ia_a) - b.u_vec[k];
            }
        }
        b.acc = a;
    } else {
        let ud = b.d_inv * (b.u_vec - b.u_mat.transpose() * a1);
        let mut a = a1;
        for k in 0..body.joint.nu {
            a += b.s.column(k) * ud[k];
            ws.zdot[body.u_offset + k] = ud[k];
        }
        b.acc = a;
    }
    let a = b.acc;
    if let (Some(fi), Some(fb)) = (b.flex, body.flex.as_ref()) {
        // η̈ = M_ηη⁻¹ (Q_η − p_η − M_rηᵀ a), eq. (R23).
        let fs = &ws.flex[fi];
        for m in 0..fs.nm {
            ws.zdot[fb.u_offset + m] = fs.y0[m] - fs.y[m].dot(&a);
        }
    }
}
