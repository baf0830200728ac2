//! The flexible-body terms of the mass matrix and generalized forces
//! (docs/derivation.md §10): the particles that carry the body's mass, the
//! rotary inertia through its invariants, modal stiffness and damping; or,
//! for a body given by precomputed modal invariants (SID form), the same
//! sums from the invariants (§11).

use super::field_stiffening::{add_field_terms, BodySums};
use super::workspace::Workspace;
use crate::flex::body::FlexBody;
use crate::model::Model;
use nalgebra::{Matrix3, Vector3};

/// Adds body `j`'s flexible terms to the upper triangle of `ws.mz` and to
/// `ws.qz`: particles by Kane's method (eq. (10.7)), rotary inertia by the
/// body-frame form (eq. (10.4)), `−K η − D η̇` (eq. (10.8)).
pub fn add_flexible_terms(model: &Model, ws: &mut Workspace, x: &[f64], j: usize) {
    let l = ws.layout;
    let nu = l.nu;
    let nz = ws.mz.nrows();
    let body = &model.bodies[j];
    let Some(f) = body.flex.as_ref() else { return };
    if f.invariants.is_some() {
        add_invariant_terms(model, ws, x, j, f);
        add_modal_springs(f, ws, x);
        return;
    }
    // A beam or nodal body: the same sums from its invariant form (the
    // invariants of its particles, eq. (11.1)–(11.2), and their
    // foreshortening as field points, eq. (10.17)–(10.18), exact for
    // them), O(n_m²) instead of O(particles · n_m²) (docs/derivation.md §11).
    if let Some(form) = ws.invariant_form[j].take() {
        add_invariant_terms(model, ws, x, j, &form);
        ws.invariant_form[j] = Some(form);
        add_modal_springs(f, ws, x);
        return;
    }
    let nm = f.n_modes;
    let fu = f.u_offset;
    let (eta, eta_d) = f.modal_state(x, l.nq);
    let bk = ws.bodies[j];
    let c = bk.C_N_B;
    let w = bk.omega_BN_N;
    let base = j * nu;
    let g = model.gravity;
    // Particle sums (eq. (10.7)), reorganised so that the cost is
    // O(particles · n_m²) + O(|S|²) instead of O(particles · |S|²): with
    // V_k[a] = V_B[a] + W_B[a] × ρ_k and Φ̂_k,m = C ∂ρ_k/∂η_m,
    //   Σ m V_k[a]·V_k[b] = m V_a·V_b + V_a·(W_b × s) + V_b·(W_a × s) + W_aᵀ J W_b,
    //   Σ m V_k[a]·Φ̂_k,m = V_a·A_m + W_a·B_m,   Σ m Φ̂_m·Φ̂_n,
    //   Σ V_k[a]·f_k = V_a·F + W_a·T,
    // with s = Σ mρ, J = Σ m(|ρ|²1 − ρρᵀ), A_m = Σ mΦ̂_m, B_m = Σ mρ × Φ̂_m,
    // F = Σ f, T = Σ ρ × f, f_k = m_k (g − a_k^b).
    let mut msum = 0.0;
    let mut s1 = Vector3::zeros();
    let mut jm = Matrix3::zeros();
    let mut fsum = Vector3::zeros();
    let mut tsum = Vector3::zeros();
    for m in 0..nm {
        ws.modal_a[m] = Vector3::zeros();
        ws.modal_b[m] = Vector3::zeros();
        ws.modal_q[m] = 0.0;
        for n in 0..nm {
            ws.modal_mm[m * nm + n] = 0.0;
        }
    }
    for p in &f.particles {
        // ρ = C (p + Φη), ρ̇_el = C Φη̇ (eq. (10.1)); the foreshortening
        // δρ = C (−s x̂) enters only through the second-order cross terms of
        // the consistent stiffening, eq. (10.10)–(10.11): with P = C p,
        //   s += m δρ,   J += m (2 (P·δρ) 1 − δρ Pᵀ − P δρᵀ),
        //   F += −m a_D,  T += P × (−m a_D) + δρ × m (g − a_R),
        //   A_m += m V_D,m,  B_m += m P × V_D,m,  Q_m += V_D,m·m (g − a_R),
        // a_R the undeformed point's, a_D the foreshortening's acceleration.
        let (rho, vel) = FlexBody::linear_motion(&p.r_PB_B, &p.phi, eta, eta_d);
        let (rho, vel) = (c * rho, c * vel);
        let fsh = f.particle_foreshortening(p, eta, eta_d);
        let (p_n, d_n) = (c * p.r_PB_B, c * fsh.disp);
        let pm = p.mass;
        let frame_acc =
            |r: &Vector3<f64>| bk.a_bias_B_N + bk.alpha_bias_B_N.cross(r) + w.cross(&w.cross(r));
        let acc = frame_acc(&rho) + 2.0 * w.cross(&vel);
        let force = (g - acc) * pm;
        let force_r = (g - frame_acc(&p_n)) * pm;
        let acc_d = bk.alpha_bias_B_N.cross(&d_n)
            + w.cross(&w.cross(&d_n))
            + 2.0 * w.cross(&(c * fsh.rate))
            + c * fsh.bias;
        let force_d = -acc_d * pm;
        msum += pm;
        s1 += (rho + d_n) * pm;
        jm += (Matrix3::identity() * rho.norm_squared() - rho * rho.transpose()) * pm;
        jm += (Matrix3::identity() * (2.0 * p_n.dot(&d_n))
            - d_n * p_n.transpose()
            - p_n * d_n.transpose())
            * pm;
        fsum += force + force_d;
        tsum += rho.cross(&force) + p_n.cross(&force_d) + d_n.cross(&force_r);
        for m in 0..nm {
            ws.modal_shape[m] = c * p.phi[m];
        }
        for m in 0..nm {
            let sh = ws.modal_shape[m];
            let vd = c * f.particle_foreshortening_column(p, eta, m);
            ws.modal_a[m] += (sh + vd) * pm;
            ws.modal_b[m] += (rho.cross(&sh) + p_n.cross(&vd)) * pm;
            ws.modal_q[m] += sh.dot(&force) + vd.dot(&force_r);
            for n in 0..=m {
                ws.modal_mm[m * nm + n] += pm * sh.dot(&ws.modal_shape[n]);
            }
        }
    }
    // Field stiffening of a nodal body from its load cases, eq. (10.17).
    let sums = BodySums {
        s: &mut s1,
        j: &mut jm,
        f: &mut fsum,
        t: &mut tsum,
    };
    add_field_terms(f, ws, &bk, &g, eta, eta_d, sums);
    scatter_body_sums(ws, &body.support, base, fu, nm, msum, s1, jm, fsum, tsum);
    let modal_mm = std::mem::take(&mut ws.modal_mm);
    add_modal_block(ws, fu, nm, |m, n| modal_mm[m * nm + n]);
    ws.modal_mm = modal_mm;
    let mz = ws.mz.as_mut_slice();
    // Rotary inertia, body components: h = I ω + Σ (I Ψ)_m η̇_m.
    let ri = &f.rot_inertia;
    if ri.amax() > 0.0 || f.rot_psi.iter().any(|v| v.amax() > 0.0) {
        let ct = c.transpose();
        let w_b = ct * w;
        let al_b = ct * bk.alpha_bias_B_N;
        let mut h = ri * w_b;
        for m in 0..nm {
            h += f.rot_psi[m] * eta_d[m];
        }
        let tau = -(ri * al_b + w_b.cross(&h));
        for &a in &body.support {
            ws.col2[a] = ct * ws.w[base + a];
        }
        for (ia, &a) in body.support.iter().enumerate() {
            let iwa = ri * ws.col2[a];
            let col_a = &mut mz[a * nz..a * nz + nz];
            for &b in &body.support[..=ia] {
                col_a[b] += iwa.dot(&ws.col2[b]);
            }
            ws.qz[a] += ws.col2[a].dot(&tau);
        }
        for m in 0..nm {
            let col = &mut mz[(fu + m) * nz..(fu + m) * nz + nz];
            for &a in &body.support {
                col[a] += ws.col2[a].dot(&f.rot_psi[m]);
            }
            for n in 0..=m {
                col[fu + n] += f.rot_psi_psi[(n, m)];
            }
            ws.qz[fu + m] -= f.rot_psi[m].dot(&al_b);
        }
    }
    add_modal_springs(f, ws, x);
}

/// `−K η − D η̇` on the modal rows (eq. (10.8)), and a pre-stressed body's
/// `−k_σ0` (eq. (10.36)).
fn add_modal_springs(f: &FlexBody, ws: &mut Workspace, x: &[f64]) {
    let (nm, fu) = (f.n_modes, f.u_offset);
    let (eta, eta_d) = f.modal_state(x, ws.layout.nq);
    for m in 0..nm {
        let mut s = 0.0;
        for n in 0..nm {
            s += f.stiffness[(m, n)] * eta[n] + f.damping[(m, n)] * eta_d[n];
        }
        ws.qz[fu + m] -= s;
    }
    crate::flex::prestress::subtract_force(f, &mut ws.qz[fu..fu + nm]);
}

/// Adds body `j`'s inertia terms from its modal invariants (SID form) to the
/// upper triangle of `ws.mz` and to `ws.qz`: the sums of eq. (10.7) and
/// (10.4) written with the invariants, eq. (11.3)–(11.7), so that they equal
/// the particle sums to round-off. Cost O(n_m²) per body plus O(|S|²).
/// `f` is body `j`'s flexible data in invariant form: its own (a SID body)
/// or the workspace's (`Workspace::invariant_form`).
fn add_invariant_terms(model: &Model, ws: &mut Workspace, x: &[f64], j: usize, f: &FlexBody) {
    let l = ws.layout;
    let nu = l.nu;
    let body = &model.bodies[j];
    let inv = f.invariants.as_ref().expect("a body in invariant form");
    let nm = f.n_modes;
    let fu = f.u_offset;
    let (eta, eta_d) = f.modal_state(x, l.nq);
    let bk = ws.bodies[j];
    let c = bk.C_N_B;
    let ct = c.transpose();
    let base = j * nu;
    // Body-axis rates and bias accelerations of the frame, and gravity.
    let w_b = ct * bk.omega_BN_N;
    let al_b = ct * bk.alpha_bias_B_N;
    let g_a_b = ct * (model.gravity - bk.a_bias_B_N);
    // s, ṡ, J, N = Σ mρρ̇ᵀ, h_el (eq. (11.3), (11.6)).
    let d = inv.deformed(eta, eta_d);
    // F = Σ f_k, T = Σ ρ_k × f_k with f_k = m_k (g − a_k^b) (eq. (11.9)):
    //   F = m(g − a) − α × s − ω × (ω × s) − 2 ω × ṡ,
    //   T = s × (g − a) − J α − ω × (J ω) − 2 (tr N 1 − Nᵀ) ω − ω × Σ IΨ η̇
    // (the rotary inertia's −I α − ω × I ω is inside J).
    let f_b = g_a_b * inv.mass
        - al_b.cross(&d.s)
        - w_b.cross(&w_b.cross(&d.s))
        - w_b.cross(&d.s_dot) * 2.0;
    let mut rot_h = Vector3::zeros();
    for m in 0..nm {
        rot_h += inv.rotary_shape[m] * eta_d[m];
    }
    let t_b = d.s.cross(&g_a_b)
        - d.j * al_b
        - w_b.cross(&(d.j * w_b))
        - (Matrix3::identity() * d.n.trace() - d.n.transpose()) * w_b * 2.0
        - w_b.cross(&rot_h);
    let (mut fsum, mut tsum) = (c * f_b, c * t_b);
    let mut s1 = c * d.s;
    let mut jm = c * d.j * ct;
    let w2 = w_b.norm_squared();
    for m in 0..nm {
        // A_m, B_m(η) in N (eq. (11.4)); modal force (eq. (11.10)):
        //   A_m·(g − a) − α·B_m − (ωᵀ R_m ω − |ω|² tr R_m) − 2 ω·Σ_n η̇_n X_nm.
        let b_m = inv.moment(eta, m);
        let r_m = inv.shape_position(eta, m);
        let mut cor = Vector3::zeros();
        for n in 0..nm {
            cor += inv.cross[n * nm + m] * eta_d[n];
        }
        ws.modal_a[m] = c * inv.shape[m];
        ws.modal_b[m] = c * b_m;
        ws.modal_q[m] = inv.shape[m].dot(&g_a_b)
            - al_b.dot(&b_m)
            - (w_b.dot(&(r_m * w_b)) - w2 * r_m.trace())
            - 2.0 * w_b.dot(&cor);
    }
    // Field stiffening of a SID body from its load cases, eq. (10.17).
    let sums = BodySums {
        s: &mut s1,
        j: &mut jm,
        f: &mut fsum,
        t: &mut tsum,
    };
    add_field_terms(f, ws, &bk, &model.gravity, eta, eta_d, sums);
    scatter_body_sums(
        ws,
        &body.support,
        base,
        fu,
        nm,
        inv.mass,
        s1,
        jm,
        fsum,
        tsum,
    );
    // Modal mass tr Q_mn + (ΨᵀIΨ)_mn (eq. (11.5)), constant.
    add_modal_block(ws, fu, nm, |m, n| f.modal_mass[(n, m)]);
}

/// Scatters a flexible body's sums into the upper triangle of `ws.mz` and
/// into `ws.qz` (eq. (10.7) reorganised, §10): with `V_a`, `W_a` the body
/// origin's partial velocities,
/// `M_ab += m V_a·V_b + V_a·(W_b × s) + V_b·(W_a × s) + W_aᵀ J W_b`,
/// `Q_a += V_a·F + W_a·T`, and for mode `m` `M_am += V_a·A_m + W_a·B_m`,
/// `Q_m += ws.modal_q` (`A_m`, `B_m` in `ws.modal_a`, `ws.modal_b`); the
/// modal–modal block is the caller's ([`add_modal_block`]). `s`, `J`, `F`,
/// `T` in N axes.
#[allow(clippy::too_many_arguments)]
fn scatter_body_sums(
    ws: &mut Workspace,
    support: &[usize],
    base: usize,
    fu: usize,
    nm: usize,
    msum: f64,
    s1: Vector3<f64>,
    jm: Matrix3<f64>,
    fsum: Vector3<f64>,
    tsum: Vector3<f64>,
) {
    let nz = ws.mz.nrows();
    let mz = ws.mz.as_mut_slice();
    for &b in support {
        ws.col[b] = jm * ws.w[base + b];
        ws.col2[b] = ws.w[base + b].cross(&s1);
    }
    for (ia, &a) in support.iter().enumerate() {
        let (va, wa) = (ws.v[base + a], ws.w[base + a]);
        let wxs_a = ws.col2[a];
        let col_a = &mut mz[a * nz..a * nz + nz];
        for &b in &support[..=ia] {
            let vb = ws.v[base + b];
            col_a[b] +=
                msum * va.dot(&vb) + va.dot(&ws.col2[b]) + vb.dot(&wxs_a) + wa.dot(&ws.col[b]);
        }
        ws.qz[a] += va.dot(&fsum) + wa.dot(&tsum);
    }
    for m in 0..nm {
        let col = &mut mz[(fu + m) * nz..(fu + m) * nz + nz];
        for &a in support {
            col[a] += ws.v[base + a].dot(&ws.modal_a[m]) + ws.w[base + a].dot(&ws.modal_b[m]);
        }
        ws.qz[fu + m] += ws.modal_q[m];
    }
}

/// Adds the modal–modal block `M_mn` (`n ≤ m`, upper triangle) of a flexible
/// body whose modal rates start at `fu`.
fn add_modal_block(ws: &mut Workspace, fu: usize, nm: usize, mass: impl Fn(usize, usize) -> f64) {
    let nz = ws.mz.nrows();
    let mz = ws.mz.as_mut_slice();
    for m in 0..nm {
        for n in 0..=m {
            mz[(fu + m) * nz + fu + n] += mass(m, n);
        }
    }
}
