//! A flexible body given by modal invariants (SID form, docs/derivation.md
//! §11) in the recursion: its `(6+n_m)` inertia and bias on the body's dofs
//! `[a; η̈]` from the invariant polynomials in `η`, docs/recursive.md
//! (R36)–(R38). They are the particle sums of (R17)–(R18) written with the
//! invariants, exact for points that move as `ρ = p + Φη` (§11), so a body
//! exported from particles gives the particle path's terms to round-off.
//! Nothing allocates.

use super::spatial::join;
use super::workspace::FlexScratch;
use crate::flex::invariants::ModalInvariants;
use nalgebra::{Matrix3, Vector3};

/// The rigid-dof sums of a body (R17): `Σ m`, `s = Σ m ρ`, `J = Σ m (|ρ|²
/// 1 − ρρᵀ) (+ Σ I)`, and the bias `p_r = [p_n; p_f]`.
pub(super) struct RigidSums {
    pub(super) mass: f64,
    pub(super) s: Vector3<f64>,
    pub(super) j: Matrix3<f64>,
    pub(super) pn: Vector3<f64>,
    pub(super) pf: Vector3<f64>,
}

/// Adds the terms of the invariants `inv` at `η`, `η̇` on a body turning
/// at `w` (body axes) in gravity `g_B` to `sums` and to the modal blocks of
/// `fs` (`bm`, `pe` and the upper triangle of `c`):
///
/// - (R36) `M_rr += [J  s̃; s̃ᵀ  m 1]` with `s`, `J` of (11.3) (rotary
///   inertia inside `J_0`);
/// - (R37) `M_rη,m += [B_m(η); A_m]` (11.4), `M_ηη,mn += tr Q_mn +
///   (ΨᵀIΨ)_mn` (11.5);
/// - (R38) `p_r += [ω × J ω + 2 (tr N 1 − Nᵀ) ω + ω × Σ (IΨ)_m η̇_m − s × g;
///   ω × (ω × s) + 2 ω × ṡ − m g]`, `p_η,m += ωᵀ R_m ω − |ω|² tr R_m +
///   2 ω·Σ_n η̇_n X_nm − A_m·g` with `N`, `R_m` of (11.6)–(11.7).
pub(super) fn add_invariant_terms(
    inv: &ModalInvariants,
    w: &Vector3<f64>,
    g_B: &Vector3<f64>,
    eta: &[f64],
    eta_d: &[f64],
    fs: &mut FlexScratch,
    sums: &mut RigidSums,
) {
    let nm = fs.nm;
    // s, ṡ, J, N = Σ m ρ ρ̇ᵀ (eq. (11.3), (11.6)).
    let d = inv.deformed(eta, eta_d);
    let mut rot_h = Vector3::zeros();
    for m in 0..nm {
        rot_h += inv.rotary_shape[m] * eta_d[m];
    }
    // eq. (R36), (R38): the rigid rows.
    sums.mass += inv.mass;
    sums.s += d.s;
    sums.j += d.j;
    sums.pn += w.cross(&(d.j * w))
        + (Matrix3::identity() * d.n.trace() - d.n.transpose()) * w * 2.0
        + w.cross(&rot_h)
        - d.s.cross(g_B);
    sums.pf += w.cross(&w.cross(&d.s)) + w.cross(&d.s_dot) * 2.0 - g_B * inv.mass;
    // eq. (R37), (R38): the modal columns, bias and block.
    let w2 = w.norm_squared();
    for m in 0..nm {
        let b_m = inv.moment(eta, m);
        let r_m = inv.shape_position(eta, m);
        let mut cor = Vector3::zeros();
        for n in 0..nm {
            cor += inv.cross[n * nm + m] * eta_d[n];
        }
        fs.bm[m] += join(&b_m, &inv.shape[m]);
        fs.pe[m] +=
            w.dot(&(r_m * w)) - w2 * r_m.trace() + 2.0 * w.dot(&cor) - inv.shape[m].dot(g_B);
        for n in 0..=m {
            fs.c[(n, m)] += inv.shape_shape[n * nm + m].trace() + inv.rotary_shape_shape[(n, m)];
        }
    }
}
