//! The fully coupled wheel in the global-matrix formulation
//! (docs/derivation.md §14.2): the wheel a rigid body of mass `m_W` at
//! `c = p + d w2` with the product of inertia `ΔI = U_d (w1w3ᵀ + w3w1ᵀ)`
//! about `c`, turning at `ω_W = ω_n + γ̇ ĝ + Ω ŝ`; its partial velocities
//! over `z = [u | γ̇ | Ω]` give its terms of `𝓜` and `𝒬` by Kane's method.
//! The axisymmetric part of the rotor stays in the device's `J` (5.2).

use super::workspace::Workspace;
use crate::model::{Device, Model};
use crate::system::imbalance::wheel_offset;
use nalgebra::Vector3;

/// Device `i`'s wheel kinematics at state `x` (its axes in
/// `ws.devices[i]` already): `r = d w2`, `ΔI`, `ω_W`, and at zero `ż` the
/// wheel's angular acceleration `α_W⁰ = α_n⁰ + γ̇ ω_n × ĝ + Ω ω_G × ŝ` and
/// its centre of mass's acceleration `a_c⁰ = a_p⁰ + α_W⁰ × r + ω_W × (ω_W
/// × r)`, eq. (14.8)–(14.9).
pub(super) fn wheel_kinematics(d: &Device, ws: &mut Workspace, i: usize, x: &[f64]) {
    let l = ws.layout;
    let Some(im) = d.imbalance else { return };
    let gdot = x[l.gamma_dot().start + i];
    let om = x[l.omega().start + i];
    let theta = x[l.theta().start + im.slot];
    let (w_n, al_n, a_p, rho) = match d.node {
        Some(k) => {
            let n = &ws.nodes[ws.body_node_slot[d.body][k]];
            (
                n.omega_nN_N,
                n.alpha_bias_n_N,
                n.a_bias_n_N,
                Vector3::zeros(),
            )
        }
        None => {
            let b = &ws.bodies[d.body];
            let rho = b.C_N_B * d.r_NB_B;
            let w = b.omega_BN_N;
            let a = b.a_bias_B_N + b.alpha_bias_B_N.cross(&rho) + w.cross(&w.cross(&rho));
            (w, b.alpha_bias_B_N, a, rho)
        }
    };
    let dk = &mut ws.devices[i];
    let (g, s, t) = (dk.g_N, dk.s_N, dk.t_N);
    let (r, di) = wheel_offset(d, theta, &s, &t, &g);
    let w_g = w_n + g * gdot;
    let w_w = w_g + s * om;
    let al_w = al_n + w_n.cross(&g) * gdot + w_g.cross(&s) * om;
    dk.rho_N = rho;
    dk.wheel_r_N = r;
    dk.wheel_omega_N = w_w;
    dk.wheel_di_N = di;
    dk.wheel_alpha_bias_N = al_w;
    dk.wheel_a_bias_N = a_p + al_w.cross(&r) + w_w.cross(&w_w.cross(&r));
}

/// The speeds moving device `d`'s wheel: the support of its body or node.
fn support<'a>(model: &'a Model, ws: &'a Workspace, d: &Device) -> &'a [usize] {
    match d.node {
        Some(k) => &ws.node_support[ws.body_node_slot[d.body][k]],
        None => &model.bodies[d.body].support,
    }
}

/// Entry `k` of the wheel's partials of device `i`: `(z index, V_c, W_W)`
/// over the support `sup` (`k < sup.len()`), then `γ̇` and `Ω`, eq. (14.8):
/// `V_c[a] = V_p[a] + W_n[a] × r`, `W_W[a] = W_n[a]`; `V_c[γ̇] = ĝ × r`,
/// `W_W[γ̇] = ĝ`; `V_c[Ω] = ŝ × r`, `W_W[Ω] = ŝ`.
fn partial(
    ws: &Workspace,
    d: &Device,
    i: usize,
    sup: &[usize],
    k: usize,
) -> (usize, Vector3<f64>, Vector3<f64>) {
    let l = ws.layout;
    let nu = l.nu;
    let dk = &ws.devices[i];
    let r = dk.wheel_r_N;
    if k == sup.len() {
        return (nu + i, dk.g_N.cross(&r), dk.g_N);
    }
    if k == sup.len() + 1 {
        return (nu + l.nd + i, dk.s_N.cross(&r), dk.s_N);
    }
    let a = sup[k];
    let (v_p, w) = match d.node {
        Some(n) => {
            let s = ws.body_node_slot[d.body][n];
            (ws.nv[s * nu + a], ws.nw[s * nu + a])
        }
        None => {
            let base = d.body * nu;
            let w = ws.w[base + a];
            (ws.v[base + a] + w.cross(&dk.rho_N), w)
        }
    };
    (a, v_p + w.cross(&r), w)
}

/// Adds every fully coupled wheel's `m_W V_c[a]·V_c[b] + W_W[a]·ΔI W_W[b]`
/// to the upper triangle of `mz` (column-major, `nz` rows), eq. (14.10).
pub(super) fn add_wheel_mass(model: &Model, ws: &Workspace, mz: &mut [f64], nz: usize) {
    for (i, d) in model.devices.iter().enumerate() {
        if !d.fully_coupled() {
            continue;
        }
        let sup = support(model, ws, d);
        let di = ws.devices[i].wheel_di_N;
        let mw = d.wheel_mass;
        for p in 0..sup.len() + 2 {
            let (ip, vp, wp) = partial(ws, d, i, sup, p);
            let dwp = di * wp;
            for q in 0..=p {
                let (iq, vq, wq) = partial(ws, d, i, sup, q);
                let (row, col) = (ip.min(iq), ip.max(iq));
                mz[col * nz + row] += mw * vp.dot(&vq) + wq.dot(&dwp);
            }
        }
    }
}

/// Adds every fully coupled wheel's generalized inertia and gravity forces
/// at zero accelerations, `V_c[a]·m_W (g − a_c⁰) − W_W[a]·(ΔI α_W⁰ + ω_W ×
/// ΔI ω_W)`, to `qz`, eq. (14.11).
pub(super) fn add_wheel_forces(model: &Model, ws: &Workspace, qz: &mut [f64]) {
    for (i, d) in model.devices.iter().enumerate() {
        if !d.fully_coupled() {
            continue;
        }
        let dk = &ws.devices[i];
        let sup = support(model, ws, d);
        let f = (model.gravity - dk.wheel_a_bias_N) * d.wheel_mass;
        let (di, w) = (dk.wheel_di_N, dk.wheel_omega_N);
        let t: Vector3<f64> = -(di * dk.wheel_alpha_bias_N + w.cross(&(di * w)));
        for p in 0..sup.len() + 2 {
            let (ip, vp, wp) = partial(ws, d, i, sup, p);
            qz[ip] += vp.dot(&f) + wp.dot(&t);
        }
    }
}

/// Adds every fully coupled wheel's part of the velocity terms (14.11)
/// bilinear in the hinge speeds and its wheel speed, `−C u`, split into its
/// skew-symmetric part (gyroscopic, into `g`) and its symmetric part `S =
/// Ω ∂𝓜_uu/∂θ` (into `s`), eq. (14.14)–(14.16): with `p_Ω = m_W Ω ŝ × r`
/// and `h_Ω = Ω ΔI ŝ`, over the support speeds `a, b` of the device,
/// `G_ab += V_c[a]·(W_b × p_Ω) − V_c[b]·(W_a × p_Ω) + W_a·(W_b × h_Ω)`,
/// `S_ab += V_c[a]·(W_b × p_Ω) + V_c[b]·(W_a × p_Ω) + Ω W_a·(∂ΔI/∂θ) W_b`,
/// `∂ΔI/∂θ = ŝ̃ ΔI − ΔI ŝ̃`. (Allocates nothing; `global_matrices` only.)
pub(super) fn add_wheel_gyroscopic(
    model: &Model,
    ws: &Workspace,
    x: &[f64],
    g: &mut nalgebra::DMatrix<f64>,
    s: &mut nalgebra::DMatrix<f64>,
) {
    let l = ws.layout;
    for (i, d) in model.devices.iter().enumerate() {
        if !d.fully_coupled() {
            continue;
        }
        let om = x[l.omega().start + i];
        let dk = &ws.devices[i];
        let sup = support(model, ws, d);
        let (r, di, sh) = (dk.wheel_r_N, dk.wheel_di_N, dk.s_N);
        let p_om = sh.cross(&r) * (d.wheel_mass * om);
        let h_om = di * sh * om;
        let sx = crate::math::skew(&sh);
        let di_th = (sx * di - di * sx) * om;
        for p in 0..sup.len() {
            let (ia, va, wa) = partial(ws, d, i, sup, p);
            for q in 0..sup.len() {
                let (ib, vb, wb) = partial(ws, d, i, sup, q);
                let (ab, ba) = (va.dot(&wb.cross(&p_om)), vb.dot(&wa.cross(&p_om)));
                g[(ia, ib)] += ab - ba + wa.dot(&wb.cross(&h_om));
                s[(ia, ib)] += ab + ba + wa.dot(&(di_th * wb));
            }
        }
    }
}
