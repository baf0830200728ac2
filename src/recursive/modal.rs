//! A flexible body in the recursion (docs/recursive.md §5): its particle
//! and rotary-inertia terms, or its modal invariants' (eq. (R36)–(R38)),
//! and modal blocks (eq. (R17)–(R19)), and the
//! condensation of its modal accelerations (eq. (R20)).

use super::invariant_body::{add_invariant_terms, RigidSums};
use super::spatial::{join, skew};
use super::workspace::{BodyScratch, FlexScratch};
use crate::flex::body::FlexBody;
use crate::flex::stiffening::{field_column, field_foreshortening};
use crate::math::cholesky::{factor, solve_in_place};
use nalgebra::{Matrix3, Vector3, Vector6};

/// Adds a flexible body's particle and rotary-inertia terms to its rigid
/// `M`, `p` (`b.ia`, `b.pa`) and fills its modal blocks, eq. (R17)–(R19):
/// with `J_k = [−ρ̃_k  1  ρ_k,η]` the map from `[a; η̈]` to the particle's
/// acceleration and `b_k` its velocity-product part less gravity, the
/// `(6+n_m)` inertia gains `Σ m_k J_kᵀ J_k` and the bias `Σ m_k J_kᵀ b_k`;
/// with `with_forces` false (an impulse) the modal forces are zero.
pub(super) fn flexible_body(
    f: &FlexBody,
    fs: &mut FlexScratch,
    b: &mut BodyScratch,
    g_B: &Vector3<f64>,
    eta: &[f64],
    eta_d: &[f64],
    with_forces: bool,
) {
    let nm = fs.nm;
    let w = b.omega;
    for m in 0..nm {
        fs.bm[m] = Vector6::zeros();
        fs.pe[m] = 0.0;
    }
    fs.c.fill(0.0);
    let mut msum = 0.0;
    let mut s1 = Vector3::zeros();
    let mut jm = Matrix3::zeros();
    let mut pn = Vector3::zeros();
    let mut pf = Vector3::zeros();
    for p in &f.particles {
        // Linear particle kinematics plus the consistent stiffening's
        // second-order cross terms, eq. (10.10)–(10.11): the undeformed
        // point `P` (map J_R = [−P̃ 1 0]) and the foreshortening `D`
        // (J_D = [−D̃ 0 V_D]) add J_RᵀJ_D + J_DᵀJ_R to the gains and
        // J_Rᵀb_D + J_Dᵀb_R to the bias.
        let (rho, vel) = FlexBody::linear_motion(&p.r_PB_B, &p.phi, eta, eta_d);
        let fsh = f.particle_foreshortening(p, eta, eta_d);
        let (p0, d) = (p.r_PB_B, fsh.disp);
        let pm = p.mass;
        // Velocity-product accelerations less gravity, eq. (R17).
        let bk = w.cross(&w.cross(&rho)) + w.cross(&vel) * 2.0 - g_B;
        let b_r = w.cross(&w.cross(&p0)) - g_B;
        let b_d = w.cross(&w.cross(&d)) + w.cross(&fsh.rate) * 2.0 + fsh.bias;
        msum += pm;
        s1 += (rho + d) * pm;
        jm += (Matrix3::identity() * rho.norm_squared() - rho * rho.transpose()) * pm;
        jm += (Matrix3::identity() * (2.0 * p0.dot(&d)) - d * p0.transpose() - p0 * d.transpose())
            * pm;
        pn += (rho.cross(&bk) + p0.cross(&b_d) + d.cross(&b_r)) * pm;
        pf += (bk + b_d) * pm;
        for m in 0..nm {
            fs.shape[m] = p.phi[m];
        }
        for m in 0..nm {
            let sh = fs.shape[m];
            let vd = f.particle_foreshortening_column(p, eta, m);
            fs.bm[m] += join(&(rho.cross(&sh) + p0.cross(&vd)), &(sh + vd)) * pm;
            fs.pe[m] += (sh.dot(&bk) + vd.dot(&b_r)) * pm;
            for n in 0..=m {
                fs.c[(n, m)] += sh.dot(&fs.shape[n]) * pm;
            }
        }
    }
    // A body given by modal invariants (SID form, docs/derivation.md §11):
    // the same sums from its invariant polynomials in η, eq. (R36)–(R38).
    if let Some(inv) = &f.invariants {
        let mut sums = RigidSums {
            mass: msum,
            s: s1,
            j: jm,
            pn,
            pf,
        };
        add_invariant_terms(inv, &w, g_B, eta, eta_d, fs, &mut sums);
        (msum, s1, jm, pn, pf) = (sums.mass, sums.s, sums.j, sums.pn, sums.pf);
    }
    // Field stiffening of a nodal or SID body from its load cases: the unit-weight
    // field points of eq. (10.17), each a stiffened particle's second-order
    // terms without its linear ones (J_R = [−p̃ 1 0], J_D = [−δ̃ 0 V_D]).
    for pt in f.field_points() {
        let fsh = field_foreshortening(&pt.g, eta, eta_d);
        let (p0, d) = (pt.p, fsh.disp);
        let b_r = w.cross(&w.cross(&p0)) - g_B;
        let b_d = w.cross(&w.cross(&d)) + w.cross(&fsh.rate) * 2.0 + fsh.bias;
        s1 += d;
        jm += Matrix3::identity() * (2.0 * p0.dot(&d)) - d * p0.transpose() - p0 * d.transpose();
        pn += p0.cross(&b_d) + d.cross(&b_r);
        pf += b_d;
        for m in 0..nm {
            let vd = field_column(&pt.g, eta, m);
            fs.bm[m] += join(&p0.cross(&vd), &vd);
            fs.pe[m] += vd.dot(&b_r);
        }
    }
    // Rotary inertia fixed in B, eq. (R18): h = I_r ω + Σ (IΨ)_m η̇_m.
    // The model's rotary invariants (`FlexBody::rot_*`), which
    // `support::check_supported` has checked against the particles (zero
    // for a SID body, whose invariants carry its rotary inertia, (R36)).
    let mut h = f.rot_inertia * w;
    for m in 0..nm {
        h += f.rot_psi[m] * eta_d[m];
        let mut top = fs.bm[m].fixed_rows_mut::<3>(0);
        top += f.rot_psi[m];
        for n in 0..=m {
            fs.c[(n, m)] += f.rot_psi_psi[(n, m)];
        }
    }
    pn += w.cross(&h);
    let sx = skew(&s1);
    let mut blk = b.ia.fixed_view_mut::<3, 3>(0, 0);
    blk += jm + f.rot_inertia;
    let mut blk = b.ia.fixed_view_mut::<3, 3>(0, 3);
    blk += sx;
    let mut blk = b.ia.fixed_view_mut::<3, 3>(3, 0);
    blk += sx.transpose();
    let mut blk = b.ia.fixed_view_mut::<3, 3>(3, 3);
    blk += Matrix3::identity() * msum;
    b.pa += join(&pn, &pf);
    // Modal stiffness and damping, eq. (R19) (none under an impulse).
    if !with_forces {
        fs.qe.fill(0.0);
        return;
    }
    for m in 0..nm {
        let mut qm = 0.0;
        for n in 0..nm {
            qm -= f.stiffness[(m, n)] * eta[n] + f.damping[(m, n)] * eta_d[n];
        }
        fs.qe[m] = qm;
    }
    crate::flex::prestress::subtract_force(f, &mut fs.qe[..nm]); // −k_σ0, eq. (10.36)
}

/// Eliminates a flexible body's modal accelerations from its articulated
/// equations, eq. (R20): `Y = M_ηη⁻¹ M_rηᵀ`, `y0 = M_ηη⁻¹ (Q_η − p_η)`,
/// `I^A ← I^A − M_rη Y`, `p^A ← p^A + M_rη y0`. `Err(m)`: the modal block
/// is not positive definite at pivot `m`.
pub(super) fn condense(fs: &mut FlexScratch, b: &mut BodyScratch) -> Result<(), usize> {
    let nm = fs.nm;
    factor(&mut fs.c, nm).map_err(|e| e.pivot)?;
    for m in 0..nm {
        fs.y0[m] = fs.qe[m] - fs.pe[m];
    }
    solve_in_place(&fs.c, nm, &mut fs.y0);
    // Y column by column (one per spatial component), with `pe` as the
    // right-hand side buffer (its values are consumed above).
    for r in 0..6 {
        for m in 0..nm {
            fs.pe[m] = fs.bm[m][r];
        }
        solve_in_place(&fs.c, nm, &mut fs.pe);
        for m in 0..nm {
            fs.y[m][r] = fs.pe[m];
        }
    }
    for m in 0..nm {
        b.ia -= fs.bm[m] * fs.y[m].transpose();
        b.pa += fs.bm[m] * fs.y0[m];
    }
    Ok(())
}
