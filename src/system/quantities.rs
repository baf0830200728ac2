//! System-level quantities computed directly from the body and device
//! velocities that a formulation reports (not from a mass matrix, so that
//! they check it): momentum about the system centre of mass, energy
//! (docs/derivation.md §8).

use super::imbalance::{wheel_angle, wheel_offset};
use super::motion::{BodyMotion, Motion};
use super::state::StateLayout;
use crate::flex::body::FlexBody;
use crate::flex::invariants::{Deformed, ModalInvariants};
use crate::hinge::{hinge_deflection, MAX_HINGE_SPEEDS};
use crate::model::Model;
use nalgebra::{Matrix3, Vector3};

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
fn modal<'a>(f: &FlexBody, x: &'a [f64], nq: usize) -> (&'a [f64], &'a [f64]) {
    let nm = f.n_modes;
    (
        &x[f.q_offset..f.q_offset + nm],
        &x[nq + f.u_offset..nq + f.u_offset + nm],
    )
}

/// The bodies given by modal invariants (SID form) with their motion,
/// flexible data, invariants and deformed sums at `x` (eq. (11.3), (11.6)).
fn sid_bodies<'a>(
    model: &'a Model,
    motion: &'a Motion,
    x: &'a [f64],
    nq: usize,
) -> impl Iterator<Item = (&'a BodyMotion, &'a FlexBody, &'a ModalInvariants, Deformed)> + 'a {
    model.bodies.iter().enumerate().filter_map(move |(j, b)| {
        let f = b.flex.as_ref()?;
        let inv = f.invariants.as_ref()?;
        let (eta, eta_d) = modal(f, x, nq);
        Some((&motion.bodies[j], f, inv, inv.deformed(eta, eta_d)))
    })
}

/// A mass point in N: position and velocity, and for a stiffened beam
/// particle its undeformed point `R`, `Ṙ` and foreshortening `D`, `Ḋ`
/// (docs/derivation.md eq. (10.10)), zero otherwise; `ms` weighs the
/// foreshortening terms (the mass, or 1 for a field point of eq. (10.17),
/// which has no mass of its own).
struct MassPoint {
    m: f64,
    ms: f64,
    r: Vector3<f64>,
    v: Vector3<f64>,
    r0: Vector3<f64>,
    v0: Vector3<f64>,
    d: Vector3<f64>,
    d_dot: Vector3<f64>,
}

/// Visits every mass point once: the rigid part of each body at its centre
/// of mass, and the particles of flexible bodies (eq. (10.1), (10.10)).
fn mass_points(
    model: &Model,
    motion: &Motion,
    x: &[f64],
    nq: usize,
    visit: &mut dyn FnMut(&MassPoint),
) {
    let zero = Vector3::zeros();
    for (j, b) in model.bodies.iter().enumerate() {
        let bk = &motion.bodies[j];
        if b.mass > 0.0 {
            let rho_c = bk.C_N_B * b.r_CB_B;
            visit(&MassPoint {
                m: b.mass,
                ms: 0.0,
                r: bk.r_BN_N + rho_c,
                v: bk.v_BN_N + bk.omega_BN_N.cross(&rho_c),
                r0: zero,
                v0: zero,
                d: zero,
                d_dot: zero,
            });
        }
        if let Some(fb) = &b.flex {
            let (eta, eta_d) = modal(fb, x, nq);
            let (c, w) = (bk.C_N_B, bk.omega_BN_N);
            for pt in &fb.particles {
                let (rho, vel) = FlexBody::linear_motion(&pt.r_PB_B, &pt.phi, eta, eta_d);
                let fsh = fb.particle_foreshortening(pt, eta, eta_d);
                let (rho, p0, d) = (c * rho, c * pt.r_PB_B, c * fsh.disp);
                visit(&MassPoint {
                    m: pt.mass,
                    ms: pt.mass,
                    r: bk.r_BN_N + rho,
                    v: bk.v_BN_N + w.cross(&rho) + c * vel,
                    r0: bk.r_BN_N + p0,
                    v0: bk.v_BN_N + w.cross(&p0),
                    d,
                    d_dot: w.cross(&d) + c * fsh.rate,
                });
            }
            // Field points of a stiffened SID or nodal body (eq. (10.17)):
            // only their second-order terms, with unit weight.
            for fp in fb.field_points() {
                let fsh = crate::flex::stiffening::field_foreshortening(&fp.g, eta, eta_d);
                let (p0, d) = (c * fp.p, c * fsh.disp);
                visit(&MassPoint {
                    m: 0.0,
                    ms: 1.0,
                    r: zero,
                    v: zero,
                    r0: bk.r_BN_N + p0,
                    v0: bk.v_BN_N + w.cross(&p0),
                    d,
                    d_dot: w.cross(&d) + c * fsh.rate,
                });
            }
        }
    }
    // Fully coupled wheels at their centres of mass, eq. (14.13).
    let l = StateLayout::of(model);
    for (i, d) in model.devices.iter().enumerate() {
        if d.fully_coupled() && d.wheel_mass > 0.0 {
            let (r, _, w_w) = wheel_frame(model, motion, x, l, i);
            let dm = &motion.devices[i];
            visit(&MassPoint {
                m: d.wheel_mass,
                ms: 0.0,
                r: dm.r_N + r,
                v: dm.v_N + w_w.cross(&r),
                r0: zero,
                v0: zero,
                d: zero,
                d_dot: zero,
            });
        }
    }
}

/// Device `i`'s fully coupled wheel: its centre of mass from the device
/// point `r`, product of inertia `ΔI` (eq. (14.7)) and angular velocity
/// `ω_W = ω_n + γ̇ ĝ + Ω ŝ`, N components.
fn wheel_frame(
    model: &Model,
    motion: &Motion,
    x: &[f64],
    l: StateLayout,
    i: usize,
) -> (Vector3<f64>, Matrix3<f64>, Vector3<f64>) {
    let d = &model.devices[i];
    let dm = &motion.devices[i];
    let theta = wheel_angle(d, &l, x);
    let (r, di) = wheel_offset(d, theta, &dm.s_N, &dm.t_N, &dm.g_N);
    let w_w = dm.omega_nN_N + dm.g_N * x[l.gamma_dot().start + i] + dm.s_N * x[l.omega().start + i];
    (r, di, w_w)
}

/// Momentum and energy at state `x` from the `motion` a formulation
/// reported for it.
pub fn system_quantities(model: &Model, motion: &Motion, x: &[f64]) -> SystemQuantities {
    let l = StateLayout::of(model);
    let mut mass = 0.0;
    let mut first = Vector3::zeros();
    let mut p = Vector3::zeros();
    // The consistent stiffening's second-order terms (eq. (10.10)):
    // Σ m r += m D, Σ m v += m Ḋ.
    mass_points(model, motion, x, l.nq, &mut |pt| {
        mass += pt.m;
        first += pt.r * pt.m + pt.d * pt.ms;
        p += pt.v * pt.m + pt.d_dot * pt.ms;
    });
    // SID bodies from their invariants (eq. (11.11)): Σ m = m,
    // Σ m r = m r_B + C s, Σ m v = m v_B + ω × C s + C ṡ.
    for (bk, _, inv, d) in sid_bodies(model, motion, x, l.nq) {
        let s_n = bk.C_N_B * d.s;
        mass += inv.mass;
        first += bk.r_BN_N * inv.mass + s_n;
        p += bk.v_BN_N * inv.mass + bk.omega_BN_N.cross(&s_n) + bk.C_N_B * d.s_dot;
    }
    let r_c = first / mass;
    let v_c = p / mass;
    let mut q = SystemQuantities {
        h_N: Vector3::zeros(),
        p_N: p,
        r_CN_N: r_c,
        kinetic: 0.0,
        potential: 0.0,
    };
    let g = model.gravity;
    // With the foreshortening D of a stiffened particle (eq. (10.10)):
    // H += m ((R − r_c) × Ḋ + D × (Ṙ − v_c)), T += m Ṙ·Ḋ, V −= m g·D.
    mass_points(model, motion, x, l.nq, &mut |pt| {
        let (m, ms) = (pt.m, pt.ms);
        q.h_N += (pt.r - r_c).cross(&(pt.v - v_c)) * m;
        q.h_N += ((pt.r0 - r_c).cross(&pt.d_dot) + pt.d.cross(&(pt.v0 - v_c))) * ms;
        q.kinetic += 0.5 * m * pt.v.norm_squared() + ms * pt.v0.dot(&pt.d_dot);
        q.potential -= g.dot(&(pt.r * m + pt.d * ms));
    });
    add_sid_bodies(model, motion, x, l, &mut q, v_c);
    add_rotary_and_elastic(model, motion, x, l, &mut q);
    add_devices(model, motion, x, l, &mut q);
    q
}

/// SID bodies (eq. (11.11)), with d = r_B − r_c, e = v_B − v_c, body axes
/// for the invariants:
///   H += m d × e + d × (ω × s + ṡ) + s × e + C (J ω + h_el),
///   T += ½ (m |v_B|² + 2 v_B·(ω × s + ṡ) + ωᵀ J ω + 2 ω·h_el + η̇ᵀ M η̇),
///   V −= g·(m r_B + s).
fn add_sid_bodies(
    model: &Model,
    motion: &Motion,
    x: &[f64],
    l: StateLayout,
    q: &mut SystemQuantities,
    v_c: Vector3<f64>,
) {
    let (r_c, g) = (q.r_CN_N, model.gravity);
    for (bk, fb, inv, dd) in sid_bodies(model, motion, x, l.nq) {
        let c = bk.C_N_B;
        let (s_n, sd_n) = (c * dd.s, c * dd.s_dot);
        let w_b = c.transpose() * bk.omega_BN_N;
        let rel_v = bk.omega_BN_N.cross(&s_n) + sd_n;
        let d = bk.r_BN_N - r_c;
        let e = bk.v_BN_N - v_c;
        q.h_N +=
            d.cross(&e) * inv.mass + d.cross(&rel_v) + s_n.cross(&e) + c * (dd.j * w_b + dd.h_el);
        let (_, eta_d) = modal(fb, x, l.nq);
        let mut tm = 0.0;
        for m in 0..fb.n_modes {
            for n in 0..fb.n_modes {
                tm += eta_d[m] * fb.modal_mass[(m, n)] * eta_d[n];
            }
        }
        q.kinetic += 0.5
            * (inv.mass * bk.v_BN_N.norm_squared()
                + 2.0 * bk.v_BN_N.dot(&rel_v)
                + w_b.dot(&(dd.j * w_b))
                + 2.0 * w_b.dot(&dd.h_el)
                + tm);
        q.potential -= g.dot(&(bk.r_BN_N * inv.mass + s_n));
    }
}

/// Each body's rotational inertia about its centre of mass, its hinge
/// springs (eq. (8.3)), and a flexible body's rotary inertia and modal
/// strain energy (eq. (10.4), (10.8)).
fn add_rotary_and_elastic(
    model: &Model,
    motion: &Motion,
    x: &[f64],
    l: StateLayout,
    q: &mut SystemQuantities,
) {
    for (j, b) in model.bodies.iter().enumerate() {
        let bk = &motion.bodies[j];
        let iw = bk.C_N_B * b.I_C_B * bk.C_N_B.transpose() * bk.omega_BN_N;
        q.h_N += iw;
        q.kinetic += 0.5 * bk.omega_BN_N.dot(&iw);
        let jt = &b.joint;
        if jt.nu > 0 {
            let mut d = [0.0; MAX_HINGE_SPEEDS];
            hinge_deflection(jt, &x[b.q_offset..b.q_offset + jt.nq], &mut d);
            for k in 0..jt.nu {
                q.potential += 0.5 * jt.stiffness[k] * d[k] * d[k];
            }
        }
        if let Some(fb) = &b.flex {
            let nm = fb.n_modes;
            let (eta, eta_d) = modal(fb, x, l.nq);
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
                    q.potential += 0.5 * eta[m] * fb.stiffness[(m, n)] * eta[n];
                }
            }
            q.potential += crate::flex::prestress::linear_potential(fb, eta); // k_σ0ᵀη, eq. (10.37)
            q.h_N += bk.C_N_B * hr;
            q.kinetic += 0.5 * t2;
        }
    }
}

/// Gimbal and rotor of every device: the momentum about the device's centre
/// of mass `h = J ω_n + J_g γ̇ ĝ + I_Ws Ω ŝ` (eq. (6.2)) and
/// `½ ω_Gᵀ I_G ω_G + ½ ω_Wᵀ I_W ω_W` written with the device axes
/// (eq. (8.3)); the translational part is in the carrying body's mass.
fn add_devices(
    model: &Model,
    motion: &Motion,
    x: &[f64],
    l: StateLayout,
    q: &mut SystemQuantities,
) {
    let gdot = &x[l.gamma_dot()];
    let om = &x[l.omega()];
    for (i, d) in model.devices.iter().enumerate() {
        let dm = &motion.devices[i];
        let (g, s, t, w_n) = (dm.g_N, dm.s_N, dm.t_N, dm.omega_nN_N);
        let jn = s * s.transpose() * d.j_s + t * t.transpose() * d.j_t + g * g.transpose() * d.j_g;
        q.h_N += jn * w_n + g * (d.j_g * gdot[i]) + s * (d.i_ws * om[i]);
        let w_g = w_n + g * gdot[i];
        let (ws_, wt_, wg_) = (w_g.dot(&s), w_g.dot(&t), w_g.dot(&g));
        q.kinetic += 0.5 * (d.i_gs * ws_ * ws_ + d.i_gt * wt_ * wt_ + d.i_gg * wg_ * wg_);
        let wws = ws_ + om[i];
        q.kinetic += 0.5 * (d.i_ws * wws * wws + d.i_wt * (wt_ * wt_ + wg_ * wg_));
        if d.fully_coupled() {
            // The wheel's product of inertia, eq. (14.13).
            let (_, di, w_w) = wheel_frame(model, motion, x, l, i);
            q.h_N += di * w_w;
            q.kinetic += 0.5 * w_w.dot(&(di * w_w));
        }
    }
}

/// Momentum and energy at `x` from formulation `f` after its
/// `accelerations` at `x` (allocates the motion: for analyses and tests,
/// not the stepping path).
pub fn quantities_at<F: super::Formulation + ?Sized>(
    f: &F,
    model: &Model,
    x: &[f64],
) -> SystemQuantities {
    let mut motion = Motion::new(model);
    f.motion(model, x, &mut motion);
    system_quantities(model, &motion, x)
}
