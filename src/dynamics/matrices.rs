//! The global matrices at any state (docs/derivation.md §6.4, eq. (6.4)):
//!
//! `M u̇ + (G + D) u + K δ = Q_nl + Q_ext + B_1 γ̇ + B_2 γ̈ + B_3 Ω̇`
//!
//! `M` is the hinge-speed block of the augmented mass matrix, `B_2 = −M_uγ`,
//! `B_3 = −M_uΩ`, `G = −Σ_i W_iᵀ [h_s,i×] W_i` with `h_s = I_Ws Ω ŝ`,
//! `B_1[:, i] = −W_iᵀ I_Ws Ω_i t̂_i`, and `Q_nl` the remaining velocity terms.
//! A fully coupled wheel adds the skew part of its velocity terms bilinear
//! in `u` and `Ω` to `G` (θ-dependent) and reports their symmetric part
//! `S_θ = Σ Ω ∂M/∂θ`, which stays in `Q_nl` (eq. (14.14)–(14.16)).

use super::forward::accelerations;
use super::workspace::Workspace;
use crate::hinge::hinge_deflection;
use crate::math::skew;
use crate::model::{Body, Model};
use crate::system::{DynamicsError, Inputs, StateLayout};
use nalgebra::{DMatrix, DVector, Vector3};

/// The matrices and force vectors of the equations of motion at one state.
#[derive(Debug, Clone)]
pub struct GlobalMatrices {
    pub m: DMatrix<f64>,
    pub g: DMatrix<f64>,
    pub d: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub b1: DMatrix<f64>,
    pub b2: DMatrix<f64>,
    pub b3: DMatrix<f64>,
    /// The symmetric part of the fully coupled wheels' velocity terms
    /// bilinear in `u` and `Ω`, `S_θ = Σ_i Ω_i ∂M/∂θ_i` (eq. (14.15)): a
    /// part of `Q_nl` (which contains `−S_θ u`), reported so that an
    /// analysis can see it; zero without a fully coupled wheel.
    pub s_theta: DMatrix<f64>,
    /// Velocity-dependent remainder (centrifugal, Coriolis, the gimbal-rate
    /// terms not in `B_1`).
    pub q_nl: DVector<f64>,
    /// Gravity, external loads and hinge actuators.
    pub q_ext: DVector<f64>,
    /// Spring deflection `δ` (per speed index).
    pub deflection: DVector<f64>,
    /// The accelerations at this state: `u̇`, `γ̈`, `Ω̇`.
    pub u_dot: DVector<f64>,
    pub gamma_ddot: DVector<f64>,
    pub omega_dot: DVector<f64>,
}

/// The stiffness, damping, deflection and external-force terms, summed
/// body by body (parents first).
struct ForceTerms {
    k: DMatrix<f64>,
    d: DMatrix<f64>,
    defl: DVector<f64>,
    q_ext: DVector<f64>,
}

/// Evaluates the global matrices at state `x` with `inputs`.
/// (Allocates its result; not for the stepping path.)
pub fn global_matrices(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
) -> Result<GlobalMatrices, DynamicsError> {
    accelerations(model, ws, x, inputs)?;
    let l: StateLayout = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let m = ws.mz.view((0, 0), (nu, nu)).into_owned();
    let b2 = -ws.mz.view((0, nu), (nu, nd)).into_owned();
    let b3 = -ws.mz.view((0, nu + nd), (nu, nd)).into_owned();
    let (mut g, b1) = gyroscopic_matrices(model, ws, x);
    // The fully coupled wheels' u–Ω terms, eq. (14.14)–(14.16): the skew
    // part joins G, the symmetric S_θ stays in Q_nl.
    let mut s_theta = DMatrix::zeros(nu, nu);
    super::imbalance::add_wheel_gyroscopic(model, ws, x, &mut g, &mut s_theta);
    let mut f = ForceTerms {
        k: DMatrix::zeros(nu, nu),
        d: DMatrix::zeros(nu, nu),
        defl: DVector::zeros(nu),
        q_ext: DVector::zeros(nu),
    };
    let mut springs = DVector::zeros(nu);
    for (j, b) in model.bodies.iter().enumerate() {
        hinge_terms(b, x, l.nq, inputs, &mut f);
        rigid_loads(model, ws, j, inputs, &mut f.q_ext);
        flexible_terms(model, ws, x, j, &mut f);
    }
    // Point loads belong to Q_ext (eq. (13.3)), and so do the simple
    // imbalance model's loads (eq. (14.4)); their power is not needed here.
    let _ = super::point_loads::add_point_loads(model, ws, x, inputs, f.q_ext.as_mut_slice());
    let ForceTerms { k, d, defl, q_ext } = f;
    let u = DVector::from_column_slice(&x[l.u()]);
    springs -= &k * &defl + &d * &u;
    let gd = DVector::from_column_slice(&x[l.gamma_dot()]);
    // ws.qz (u rows) = Q_nl − G u + B_1 γ̇ + Q_ext − K δ − D u.
    let qz_u = DVector::from_column_slice(&ws.qz[..nu]);
    let q_nl = qz_u + &g * &u - &b1 * &gd - &q_ext - springs;
    Ok(GlobalMatrices {
        m,
        g,
        d,
        k,
        b1,
        b2,
        b3,
        s_theta,
        q_nl,
        q_ext,
        deflection: defl,
        u_dot: DVector::from_column_slice(&ws.zdot[..nu]),
        gamma_ddot: DVector::from_column_slice(&ws.zdot[nu..nu + nd]),
        omega_dot: DVector::from_column_slice(&ws.zdot[nu + nd..]),
    })
}

/// `G = −Σ_i W_iᵀ [h_s,i×] W_i` with `h_s = I_Ws Ω ŝ`, and
/// `B_1[:, i] = −W_iᵀ I_Ws Ω_i t̂_i` (eq. (6.4)), `W_i` the partial angular
/// velocities of the body or node carrying device `i`.
fn gyroscopic_matrices(model: &Model, ws: &Workspace, x: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let mut g = DMatrix::zeros(nu, nu);
    let mut b1 = DMatrix::zeros(nu, nd);
    let om = &x[l.omega()];
    for (i, dev) in model.devices.iter().enumerate() {
        let dk = &ws.devices[i];
        let hs = skew(&(dk.s_N * (dev.i_ws * om[i])));
        let t = dk.t_N * (dev.i_ws * om[i]);
        let (pw, sup): (&[Vector3<f64>], &[usize]) = match dev.node {
            Some(k) => {
                let s = ws.body_node_slot[dev.body][k];
                (&ws.nw[s * nu..s * nu + nu], &ws.node_support[s])
            }
            None => (
                &ws.w[dev.body * nu..dev.body * nu + nu],
                &model.bodies[dev.body].support,
            ),
        };
        for &a in sup {
            let wa = pw[a];
            for &b in sup {
                g[(a, b)] -= wa.dot(&(hs * pw[b]));
            }
            b1[(a, i)] = -wa.dot(&t);
        }
    }
    (g, b1)
}

/// The hinge of body `b`: spring stiffness, damping and deflection `δ` and
/// the drives' forces (eq. (3.4)–(3.5), (7.12)).
fn hinge_terms(b: &Body, x: &[f64], nq: usize, inputs: &Inputs, f: &mut ForceTerms) {
    let jt = &b.joint;
    let mut dd = [0.0; crate::hinge::MAX_HINGE_SPEEDS];
    hinge_deflection(jt, &x[b.q_offset..b.q_offset + jt.nq], &mut dd);
    for kk in 0..jt.nu {
        let idx = b.u_offset + kk;
        f.k[(idx, idx)] = jt.stiffness[kk];
        f.d[(idx, idx)] = jt.damping[kk];
        f.defl[idx] = dd[kk];
        let (q, u) = (&x[b.q_offset..b.q_offset + jt.nq], &x[nq + b.u_offset..]);
        f.q_ext[idx] += crate::system::drive::hinge_drive_force(jt, kk, idx, q, u, inputs);
        // An unsaturated servo's gains are a stiffness and a damping of its
        // coordinate (eq. (7.15)); `Q_ext` keeps the rest, so that (6.4)
        // holds at the state.
        if let Some((k_s, c_s)) = crate::system::drive::servo_gains(jt, kk, idx, q, u, inputs) {
            f.k[(idx, idx)] += k_s;
            f.d[(idx, idx)] += c_s;
            f.q_ext[idx] += k_s * dd[kk] + c_s * u[kk];
        }
    }
}

/// Gravity on the rigid part of body `j` (at its centre of mass) and its
/// external force and torque, projected on its partial velocities
/// (eq. (6.4), `Q_ext`).
fn rigid_loads(model: &Model, ws: &Workspace, j: usize, inputs: &Inputs, q_ext: &mut DVector<f64>) {
    let b = &model.bodies[j];
    let bk = &ws.bodies[j];
    let base = j * ws.layout.nu;
    let fg = model.gravity * b.mass;
    let (fo, to) = if b.external_load {
        (bk.C_N_B * inputs.f_ext[j], bk.C_N_B * inputs.t_ext[j])
    } else {
        (Vector3::zeros(), Vector3::zeros())
    };
    for &a in &b.support {
        q_ext[a] += ws.vc[base + a].dot(&fg) + ws.v[base + a].dot(&fo) + ws.w[base + a].dot(&to);
    }
}

/// Modal stiffness and damping of flexible body `j`, eq. (10.8); gravity
/// on its particles or, for a SID body, through its invariants.
fn flexible_terms(model: &Model, ws: &Workspace, x: &[f64], j: usize, ft: &mut ForceTerms) {
    let b = &model.bodies[j];
    let Some(f) = &b.flex else { return };
    let bk = &ws.bodies[j];
    let base = j * ws.layout.nu;
    let q_ext = &mut ft.q_ext;
    let (qo, uo) = (f.q_offset, f.u_offset);
    for m in 0..f.n_modes {
        ft.defl[uo + m] = x[qo + m];
        for n in 0..f.n_modes {
            ft.k[(uo + m, uo + n)] = f.stiffness[(m, n)];
            ft.d[(uo + m, uo + n)] = f.damping[(m, n)];
        }
    }
    let eta = &x[qo..qo + f.n_modes];
    crate::flex::prestress::subtract_force(f, &mut q_ext.as_mut_slice()[uo..uo + f.n_modes]); // −k_σ0, eq. (10.36)
    if let Some(inv) = &f.invariants {
        // SID body (eq. (11.2)): Σ m_k (V_a + W_a × ρ_k)·g =
        // V_a·(m g) + W_a·(c(η) × g), c(η) = c + Σ A_m η_m; modal
        // rows Σ m_k (C Φ_k,m)·g = (C A_m)·g.
        let mut c = inv.first_moment;
        for m in 0..f.n_modes {
            c += inv.shape[m] * eta[m];
        }
        let c = bk.C_N_B * c;
        let fgi = model.gravity * inv.mass;
        for &a in &b.support {
            q_ext[a] += ws.v[base + a].dot(&fgi) + ws.w[base + a].dot(&c.cross(&model.gravity));
        }
        for m in 0..f.n_modes {
            q_ext[uo + m] += (bk.C_N_B * inv.shape[m]).dot(&model.gravity);
        }
    }
    for pt in &f.particles {
        let rho = f.point_position(&pt.r_PB_B, &pt.phi, pt.fs.as_ref(), eta);
        let rho = bk.C_N_B * rho;
        let fgp = model.gravity * pt.mass;
        for &a in &b.support {
            q_ext[a] += (ws.v[base + a] + ws.w[base + a].cross(&rho)).dot(&fgp);
        }
        for m in 0..f.n_modes {
            let shape = f.point_shape(&pt.phi, pt.fs.as_ref(), eta, m);
            q_ext[uo + m] += (bk.C_N_B * shape).dot(&fgp);
        }
    }
    // Gravity's share of the field stiffening, −g·D of the unit-weight
    // field points (eq. (10.10), (10.17)): V_D[a]·g = W_a·(D × g),
    // V_D[η_m]·g = (C (𝒢 η)_m)·g.
    let eta_d = &x[ws.layout.nq + uo..ws.layout.nq + uo + f.n_modes];
    for pt in f.field_points() {
        let fsh = crate::flex::stiffening::field_foreshortening(&pt.g, eta, eta_d);
        let dxg = (bk.C_N_B * fsh.disp).cross(&model.gravity);
        for &a in &b.support {
            q_ext[a] += ws.w[base + a].dot(&dxg);
        }
        for m in 0..f.n_modes {
            let col = crate::flex::stiffening::field_column(&pt.g, eta, m);
            q_ext[uo + m] += (bk.C_N_B * col).dot(&model.gravity);
        }
    }
}
