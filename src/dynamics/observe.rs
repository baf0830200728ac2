//! System-level quantities computed directly from the body and device
//! velocities (not from the mass matrix, so that they check it):
//! momentum about the system centre of mass, energy (docs/derivation.md §8).

use super::workspace::Workspace;
use crate::hinge::hinge_deflection;
use crate::model::Model;
use nalgebra::Vector3;

/// Momentum and energy of the whole system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SystemQuantities {
    /// Total angular momentum about the system centre of mass, N frame, eq. (8.1).
    pub h_N: Vector3<f64>,
    /// Linear momentum, N frame, eq. (8.2).
    pub p_N: Vector3<f64>,
    /// System centre of mass.
    pub r_CN_N: Vector3<f64>,
    /// Kinetic energy, eq. (8.3).
    pub kinetic: f64,
    /// Potential energy of hinge springs and gravity, eq. (8.3).
    pub potential: f64,
}

impl SystemQuantities {
    pub fn energy(&self) -> f64 {
        self.kinetic + self.potential
    }
}

/// Modal coordinates and rates of a flexible body in `x`.
fn modal<'a>(f: &crate::flex::body::FlexBody, x: &'a [f64], nq: usize) -> (&'a [f64], &'a [f64]) {
    let nm = f.n_modes;
    (
        &x[f.q_offset..f.q_offset + nm],
        &x[nq + f.u_offset..nq + f.u_offset + nm],
    )
}

/// The bodies given by modal invariants (SID form) with their kinematics,
/// flexible data, invariants and deformed sums at `x` (eq. (11.3), (11.6)).
fn sid_bodies<'a>(
    model: &'a Model,
    ws: &'a Workspace,
    x: &'a [f64],
) -> impl Iterator<
    Item = (
        &'a super::workspace::BodyKinematics,
        &'a crate::flex::body::FlexBody,
        &'a crate::flex::invariants::ModalInvariants,
        crate::flex::invariants::Deformed,
    ),
> + 'a {
    let nq = ws.layout.nq;
    model.bodies.iter().enumerate().filter_map(move |(j, b)| {
        let f = b.flex.as_ref()?;
        let inv = f.invariants.as_ref()?;
        let (eta, eta_d) = modal(f, x, nq);
        Some((&ws.bodies[j], f, inv, inv.deformed(eta, eta_d)))
    })
}

/// Requires `ws` to hold the kinematics of state `x`.
pub fn system_quantities(model: &Model, ws: &Workspace, x: &[f64]) -> SystemQuantities {
    let l = ws.layout;
    // Every mass point once: rigid parts (centre of mass, inertia) and the
    // particles of flexible bodies (eq. (10.1)); `visit(m, r, v)`.
    let mut mass = 0.0;
    let mut first = Vector3::zeros();
    let mut p = Vector3::zeros();
    let points = |f: &mut dyn FnMut(f64, Vector3<f64>, Vector3<f64>)| {
        for (j, b) in model.bodies.iter().enumerate() {
            let bk = &ws.bodies[j];
            if b.mass > 0.0 {
                f(b.mass, bk.r_CN_N, bk.v_CN_N);
            }
            if let Some(fb) = &b.flex {
                let nm = fb.n_modes;
                let eta = &x[fb.q_offset..fb.q_offset + nm];
                let eta_d = &x[l.nq + fb.u_offset..l.nq + fb.u_offset + nm];
                for pt in &fb.particles {
                    let (rho, vel, _) =
                        fb.point_motion(&pt.r_PB_B, &pt.phi, pt.fs.as_ref(), eta, eta_d);
                    let rho = bk.C_N_B * rho;
                    let v = bk.v_BN_N + bk.omega_BN_N.cross(&rho) + bk.C_N_B * vel;
                    f(pt.mass, bk.r_BN_N + rho, v);
                }
            }
        }
    };
    points(&mut |m, r, v| {
        mass += m;
        first += r * m;
        p += v * m;
    });
    // SID bodies from their invariants (eq. (11.11)): Σ m = m,
    // Σ m r = m r_B + C s, Σ m v = m v_B + ω × C s + C ṡ.
    for (bk, _, inv, d) in sid_bodies(model, ws, x) {
        let s_n = bk.C_N_B * d.s;
        mass += inv.mass;
        first += bk.r_BN_N * inv.mass + s_n;
        p += bk.v_BN_N * inv.mass + bk.omega_BN_N.cross(&s_n) + bk.C_N_B * d.s_dot;
    }
    let r_c = first / mass;
    let v_c = p / mass;
    let mut h = Vector3::zeros();
    let mut t = 0.0;
    let mut v = 0.0;
    let g = model.gravity;
    points(&mut |m, r, vel| {
        h += (r - r_c).cross(&(vel - v_c)) * m;
        t += 0.5 * m * vel.norm_squared();
        v -= m * g.dot(&r);
    });
    // SID bodies (eq. (11.11)), with d = r_B − r_c, e = v_B − v_c, body axes
    // for the invariants:
    //   H += m d × e + d × (ω × s + ṡ) + s × e + C (J ω + h_el),
    //   T += ½ (m |v_B|² + 2 v_B·(ω × s + ṡ) + ωᵀ J ω + 2 ω·h_el + η̇ᵀ M η̇),
    //   V −= g·(m r_B + s).
    for (bk, fb, inv, dd) in sid_bodies(model, ws, x) {
        let c = bk.C_N_B;
        let (s_n, sd_n) = (c * dd.s, c * dd.s_dot);
        let w_b = c.transpose() * bk.omega_BN_N;
        let rel_v = bk.omega_BN_N.cross(&s_n) + sd_n;
        let d = bk.r_BN_N - r_c;
        let e = bk.v_BN_N - v_c;
        h += d.cross(&e) * inv.mass + d.cross(&rel_v) + s_n.cross(&e) + c * (dd.j * w_b + dd.h_el);
        let (_, eta_d) = modal(fb, x, l.nq);
        let mut tm = 0.0;
        for m in 0..fb.n_modes {
            for n in 0..fb.n_modes {
                tm += eta_d[m] * fb.modal_mass[(m, n)] * eta_d[n];
            }
        }
        t += 0.5
            * (inv.mass * bk.v_BN_N.norm_squared()
                + 2.0 * bk.v_BN_N.dot(&rel_v)
                + w_b.dot(&(dd.j * w_b))
                + 2.0 * w_b.dot(&dd.h_el)
                + tm);
        v -= g.dot(&(bk.r_BN_N * inv.mass + s_n));
    }
    for (j, b) in model.bodies.iter().enumerate() {
        let bk = &ws.bodies[j];
        let iw = bk.I_C_N * bk.omega_BN_N;
        h += iw;
        t += 0.5 * bk.omega_BN_N.dot(&iw);
        let jt = &b.joint;
        if jt.nu > 0 {
            let mut d = [0.0; crate::hinge::MAX_HINGE_SPEEDS];
            hinge_deflection(jt, &x[b.q_offset..b.q_offset + jt.nq], &mut d);
            for k in 0..jt.nu {
                v += 0.5 * jt.stiffness[k] * d[k] * d[k];
            }
        }
        if let Some(fb) = &b.flex {
            let nm = fb.n_modes;
            let eta = &x[fb.q_offset..fb.q_offset + nm];
            let eta_d = &x[l.nq + fb.u_offset..l.nq + fb.u_offset + nm];
            // Rotary inertia, body frame: h = I ω + Σ (IΨ)_m η̇_m, eq. (10.4)
            // (zero for a SID body, whose invariants carry it).
            let w_b = bk.C_N_B.transpose() * bk.omega_BN_N;
            let mut hr = fb.rot_inertia * w_b;
            let mut t2 = w_b.dot(&(fb.rot_inertia * w_b));
            for m in 0..nm {
                hr += fb.rot_psi[m] * eta_d[m];
                t2 += 2.0 * w_b.dot(&fb.rot_psi[m]) * eta_d[m];
                for n in 0..nm {
                    t2 += eta_d[m] * fb.rot_psi_psi[(m, n)] * eta_d[n];
                    // Modal strain energy ½ ηᵀ K η, eq. (10.8).
                    v += 0.5 * eta[m] * fb.stiffness[(m, n)] * eta[n];
                }
            }
            h += bk.C_N_B * hr;
            t += 0.5 * t2;
        }
    }
    let gdot = &x[l.gamma_dot()];
    let om = &x[l.omega()];
    for (i, d) in model.devices.iter().enumerate() {
        let dk = &ws.devices[i];
        let w_n = match d.node {
            Some(k) => ws.nodes[ws.body_node_slot[d.body][k]].omega_nN_N,
            None => ws.bodies[d.body].omega_BN_N,
        };
        h += dk.h_N;
        // Gimbal and rotor: ½ ω_Gᵀ I_G ω_G + ½ ω_Wᵀ I_W ω_W written with the
        // device axes (eq. (8.3)); the translational part is in the body's.
        let w_g = w_n + dk.g_N * gdot[i];
        let (ws_, wt_, wg_) = (w_g.dot(&dk.s_N), w_g.dot(&dk.t_N), w_g.dot(&dk.g_N));
        t += 0.5 * (d.i_gs * ws_ * ws_ + d.i_gt * wt_ * wt_ + d.i_gg * wg_ * wg_);
        let wws = ws_ + om[i];
        t += 0.5 * (d.i_ws * wws * wws + d.i_wt * (wt_ * wt_ + wg_ * wg_));
    }
    SystemQuantities {
        h_N: h,
        p_N: p,
        r_CN_N: r_c,
        kinetic: t,
        potential: v,
    }
}
