//! The dedicated derivative of the commonest system: one rigid body with
//! VSCMGs on a hinge to the ground (docs/derivation.md §15). The augmented
//! mass matrix of such a system is an arrowhead — the body's hinge-speed
//! block bordered by every device's gimbal and wheel channel, the device
//! block diagonal (eq. (6.2), (15.4)) — so the driven channels are
//! eliminated by the Schur complement on the body block in closed form
//! (a rank-one update of a 3 × 3 inertia per device, eq. (15.4)), and one
//! Cholesky factorisation of at most 6 × 6 remains. Everything is in the
//! body frame B, where the body's inertia and the devices' axes are
//! constant or cheap (eq. (15.1)–(15.3)).
//!
//! The same equations as the general path ((6.2)–(7.2)): `Workspace::new`
//! takes this path for every model it accepts ([`RigidCluster::try_new`]),
//! `tests/rigid_cluster.rs` checks the agreement to round-off.

use super::workspace::Workspace;
use crate::hinge::{hinge_deflection, hinge_motion, HingeMotion, MAX_HINGE_SPEEDS};
use crate::math::rotation::{quat_conj, quat_mul, quat_to_matrix, Quat};
use crate::model::{Channel, JointKind, LoadFrame, LoadSite, Model};
use crate::system::drive::{hinge_drive_force, servo};
use crate::system::{check_finite, DeviceMotion, DynamicsError, Inputs, Motion, Solved};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
const NH: usize = MAX_HINGE_SPEEDS;

/// Constants of one device (body-frame axes, inertias, drive modes).
#[derive(Debug, Clone)]
struct Unit {
    g: V3,
    s0: V3,
    t0: V3,
    j_s: f64,
    j_t: f64,
    j_g: f64,
    i_ws: f64,
    /// `κ = J_s − J_t − [wheel driven] I_Ws`, eq. (15.4).
    kappa: f64,
    gimbal: Channel,
    wheel: Channel,
    g_bw: f64,
    g_lim: f64,
    w_bw: f64,
    w_lim: f64,
}

/// Per device, between the forward pass and the back substitution.
#[derive(Debug, Clone, Copy, Default)]
struct UnitScratch {
    s: V3,
    /// `𝒬_γ`, `𝒬_Ω` of (6.3) without the motor torque.
    q_g: f64,
    q_s: f64,
}

/// The rigid cluster's constants and scratch (allocated once).
#[derive(Debug, Clone)]
pub struct RigidCluster {
    units: Vec<Unit>,
    scratch: Vec<UnitScratch>,
    /// `I_0 = I_C + Σ_i [J_t,i 1 + ([γ_i kinematic] J_g,i − J_t,i) ĝĝᵀ]`,
    /// B components, eq. (15.4).
    i0: Matrix3<f64>,
    /// `e = −r_FB_B` (hinge point to body origin) and `r = e + c` (to the
    /// centre of mass), B components, eq. (15.1).
    e: V3,
    r: V3,
    /// Partial angular velocities `C_B_F H_ω,k` when constant (every hinge
    /// kind but the universal), eq. (15.1).
    w_const: Option<[V3; NH]>,
    /// `C_N_Fm H_v,k` (constant for every kind), and whether it is zero.
    hv_n: [V3; NH],
    translates: [bool; NH],
    /// Some hinge spring is stiff (its deflection is needed).
    springs: bool,
    /// A free hinge without springs, dampers, actuators or drives: the
    /// reduced system decouples about the centre of mass, eq. (15.8).
    free_body: bool,
    /// `C_P_Fm`, `C_B_F` (and `q_P_Fm`, `q_B_F`) are the identity.
    fm_identity: bool,
    f_identity: bool,
    hm: HingeMotion,
}

/// The body frame's pose and velocities, and the body's partial
/// velocities, B components (eq. (15.1)–(15.2)).
struct BodyState {
    q_n_b: Quat,
    c_nb: Matrix3<f64>,
    omega: V3,
    vel: V3,
    w: [V3; NH],
    v: [V3; NH],
}

impl RigidCluster {
    /// The cluster of `model` when it is one: a single rigid body on a
    /// hinge to the ground with no prescribed hinge coordinate, every device
    /// on the body (rigid point) and without an imbalance table. `None`
    /// sends the model to the general path.
    pub fn try_new(model: &Model) -> Option<RigidCluster> {
        let [body] = model.bodies.as_slice() else {
            return None;
        };
        let jt = &body.joint;
        let accepted = body.parent.is_none()
            && body.flex.is_none()
            && jt.parent_node.is_none()
            && jt.drives.iter().all(|d| !d.is_prescribed())
            && body
                .loads
                .iter()
                .all(|l| matches!(l.site, LoadSite::Point(_)))
            && model
                .devices
                .iter()
                .all(|d| d.body == 0 && d.node.is_none() && d.imbalance.is_none());
        if !accepted || model.nu != jt.nu {
            return None;
        }
        let mut i0 = body.I_C_B;
        let units: Vec<Unit> = model
            .devices
            .iter()
            .map(|d| {
                let gg = d.g_B * d.g_B.transpose();
                let jg_k = if d.gimbal.is_kinematic() { d.j_g } else { 0.0 };
                i0 += Matrix3::identity() * d.j_t + gg * (jg_k - d.j_t);
                let iw_free = if d.wheel.is_kinematic() { 0.0 } else { d.i_ws };
                Unit {
                    g: d.g_B,
                    s0: d.s0_B,
                    t0: d.t0_B,
                    j_s: d.j_s,
                    j_t: d.j_t,
                    j_g: d.j_g,
                    i_ws: d.i_ws,
                    kappa: d.j_s - d.j_t - iw_free,
                    gimbal: d.gimbal,
                    wheel: d.wheel,
                    g_bw: d.servo.gimbal_bandwidth,
                    g_lim: d.servo.gimbal_torque_limit,
                    w_bw: d.servo.wheel_bandwidth,
                    w_lim: d.servo.wheel_torque_limit,
                }
            })
            .collect();
        let mut hm = HingeMotion::default();
        hinge_motion(jt, &jt.q0, &jt.u0, &mut hm);
        let mut hv_n = [V3::zeros(); NH];
        let mut translates = [false; NH];
        let mut w0 = [V3::zeros(); NH];
        for k in 0..jt.nu {
            hv_n[k] = jt.C_P_Fm * hm.h_v_Fm[k];
            translates[k] = hv_n[k] != V3::zeros();
            w0[k] = jt.C_B_F * hm.h_omega_F[k];
        }
        let e = -jt.r_FB_B;
        Some(RigidCluster {
            scratch: vec![UnitScratch::default(); units.len()],
            units,
            i0,
            e,
            r: e + body.r_CB_B,
            w_const: (jt.kind != JointKind::Universal).then_some(w0),
            hv_n,
            translates,
            springs: jt.stiffness.iter().any(|k| *k != 0.0),
            free_body: jt.kind == JointKind::Free
                && !jt.actuated
                && jt.stiffness.iter().chain(&jt.damping).all(|k| *k == 0.0)
                && jt
                    .drives
                    .iter()
                    .all(|d| *d == crate::model::HingeDrive::Free),
            fm_identity: jt.q_P_Fm == [1.0, 0.0, 0.0, 0.0] && jt.C_P_Fm == Matrix3::identity(),
            f_identity: jt.q_B_F == [1.0, 0.0, 0.0, 0.0] && jt.C_B_F == Matrix3::identity(),
            hm,
        })
    }

    /// Pose, velocities and partial velocities of the body, eq. (15.1)–(15.2),
    /// from the hinge motion `hm` at `u`.
    fn body_state(&self, model: &Model, hm: &HingeMotion, u: &[f64]) -> BodyState {
        let jt = &model.bodies[0].joint;
        let q_n_b = quat_mul(&quat_mul(&jt.q_P_Fm, &hm.q_Fm_F), &quat_conj(&jt.q_B_F));
        let c_nb = quat_to_matrix(&q_n_b);
        let c_bn = c_nb.transpose();
        let mut w = [V3::zeros(); NH];
        let mut v = [V3::zeros(); NH];
        let mut omega = V3::zeros();
        let mut vel = V3::zeros();
        for k in 0..jt.nu {
            let wk = match &self.w_const {
                Some(wc) => wc[k],
                None => jt.C_B_F * hm.h_omega_F[k],
            };
            let mut vk = wk.cross(&self.e);
            if self.translates[k] {
                vk += c_bn * self.hv_n[k];
            }
            omega += wk * u[k];
            vel += vk * u[k];
            w[k] = wk;
            v[k] = vk;
        }
        BodyState {
            q_n_b,
            c_nb,
            omega,
            vel,
            w,
            v,
        }
    }
}

impl RigidCluster {
    /// [`RigidCluster::body_state`] of a free hinge, `u = [v_O (F_{j-}) | ω
    /// (F_j)]`, without the partial velocities (eq. (15.8) needs none).
    fn free_state(&self, model: &Model, q: &[f64], u: &[f64]) -> BodyState {
        let jt = &model.bodies[0].joint;
        let q_fm_f = [q[3], q[4], q[5], q[6]];
        let q_n_f = if self.fm_identity {
            q_fm_f
        } else {
            quat_mul(&jt.q_P_Fm, &q_fm_f)
        };
        let q_n_b = if self.f_identity {
            q_n_f
        } else {
            quat_mul(&q_n_f, &quat_conj(&jt.q_B_F))
        };
        let c_nb = quat_to_matrix(&q_n_b);
        let (ut, ur) = (V3::new(u[0], u[1], u[2]), V3::new(u[3], u[4], u[5]));
        let omega = if self.f_identity { ur } else { jt.C_B_F * ur };
        let v_o = if self.fm_identity { ut } else { jt.C_P_Fm * ut };
        let vel = c_nb.transpose() * v_o + omega.cross(&self.e);
        BodyState {
            q_n_b,
            c_nb,
            omega,
            vel,
            w: [V3::zeros(); NH],
            v: [V3::zeros(); NH],
        }
    }
}

/// In-place Cholesky `A = L Lᵀ` of the leading `n × n` of `a` (lower
/// triangle, row-major), then the solve of `L Lᵀ y = b` in `b`.
fn cholesky_solve(a: &mut [[f64; NH]; NH], b: &mut [f64; NH], n: usize) -> Solved {
    for j in 0..n {
        let mut d = a[j][j];
        for k in 0..j {
            d -= a[j][k] * a[j][k];
        }
        if d.is_nan() || d <= 0.0 {
            return Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: j });
        }
        let d = d.sqrt();
        a[j][j] = d;
        let inv = 1.0 / d;
        for i in j + 1..n {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * a[j][k];
            }
            a[i][j] = s * inv;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i][k] * b[k];
        }
        b[i] = s / a[i][i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k][i] * b[k];
        }
        b[i] = s / a[i][i];
    }
    Ok(())
}

/// The accelerations of the cluster at `x` (eq. (15.1)–(15.7)): writes
/// `ws.zdot`, the devices' motor torques, the hinge drives' forces and the
/// external power, as `forward::accelerations` does.
pub fn accelerations(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) -> Solved {
    check_finite(x)?;
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let Some(cl) = ws.cluster.as_deref_mut() else {
        return Err(DynamicsError::NonFinite);
    };
    let body = &model.bodies[0];
    let jt = &body.joint;
    let q = &x[body.q_offset..body.q_offset + jt.nq];
    let u = &x[l.nq..l.nq + nu];
    let mut hm = cl.hm;
    let bs = if cl.free_body {
        cl.free_state(model, q, u)
    } else {
        hinge_motion(jt, q, u, &mut hm);
        cl.hm = hm;
        cl.body_state(model, &hm, u)
    };
    let om = bs.omega;
    // Bias accelerations, eq. (15.2): the hinge's `Ḣ_ω u` (universal only).
    let al = if jt.kind == JointKind::Universal {
        jt.C_B_F * hm.omega_bias_F
    } else {
        V3::zeros()
    };
    let a_c = al.cross(&cl.r) + om.cross(&om.cross(&cl.r));

    // Devices, eq. (15.3); the reduced inertia and torque, eq. (15.4)–(15.5).
    let channels = (&x[l.gamma()], &x[l.gamma_dot()], &x[l.omega()]);
    let (i_red, hdot_sum, t_elim) = device_terms(cl, &mut ws.devices, channels, (&al, &om), inputs);

    // Loads at the origin and at points, B components, and their power,
    // eq. (15.5), (15.7).
    let c_bn = bs.c_nb.transpose();
    let (f_o, t_o, power) = body_loads(body, inputs, &c_bn, &bs.vel, &om);
    ws.ext_power = power;
    let ic = body.I_C_B;
    let t_red = t_o - (ic * al + om.cross(&(ic * om)) + hdot_sum) - t_elim;
    let f_c = (c_bn * model.gravity - a_c) * body.mass;

    let rho_c = body.r_CB_B;
    let alpha = if cl.free_body {
        let (ut, ur, alpha) = free_body_solve(cl, body, &bs, i_red, t_red, (f_o, f_c))?;
        ws.zdot[..3].copy_from_slice(ut.as_slice());
        ws.zdot[3..6].copy_from_slice(ur.as_slice());
        ws.tau_drive.fill(0.0);
        alpha
    } else {
        // The reduced hinge-speed system, eq. (15.5), and its solve.
        let mut mr = [[0.0; NH]; NH];
        let mut rhs = [0.0; NH];
        let mut vc = [V3::zeros(); NH];
        let mut iw = [V3::zeros(); NH];
        let mut defl = [0.0; NH];
        if cl.springs {
            hinge_deflection(jt, q, &mut defl);
        }
        for a in 0..nu {
            let (wa, va) = (bs.w[a], bs.v[a]);
            vc[a] = va + wa.cross(&rho_c);
            iw[a] = i_red * wa;
            for b in 0..=a {
                mr[a][b] = body.mass * vc[a].dot(&vc[b]) + wa.dot(&iw[b]);
            }
            let drive = hinge_drive_force(jt, a, a, q, u, inputs);
            ws.tau_drive[a] = drive;
            rhs[a] = vc[a].dot(&f_c) + va.dot(&f_o) + wa.dot(&t_red)
                - jt.stiffness[a] * defl[a]
                - jt.damping[a] * u[a]
                + drive;
        }
        cholesky_solve(&mut mr, &mut rhs, nu)?;
        let mut alpha = V3::zeros();
        for a in 0..nu {
            ws.zdot[a] = rhs[a];
            alpha += bs.w[a] * rhs[a];
        }
        alpha
    };
    // Back substitution and required torques, eq. (15.6).
    let units = (&cl.units[..], &cl.scratch[..]);
    back_substitute(
        units,
        &mut ws.devices,
        &mut ws.zdot,
        &alpha,
        inputs,
        (nu, nd),
    );
    Ok(())
}

/// Every device's momentum rate and, for its driven channels, the motor
/// torque (set in `devices`) and the eliminated channel's torque on the
/// body, eq. (15.3); the reduced inertia `I_red = I₀ + Σ κ ŝŝᵀ` and the
/// sums of (15.4)–(15.5): `(I_red, Σ ḣ, T_elim)`. The channels' states are
/// `(γ, γ̇, Ω)`, the body's bias angular acceleration and rate `(α₀, ω)`.
fn device_terms(
    cl: &mut RigidCluster,
    devices: &mut [super::workspace::DeviceKinematics],
    (gam, gdot, omg): (&[f64], &[f64], &[f64]),
    (al, om): (&V3, &V3),
    inputs: &Inputs,
) -> (Matrix3<f64>, V3, V3) {
    let (al, om) = (*al, *om);
    let mut i_red = cl.i0;
    let mut hdot_sum = V3::zeros();
    let mut t_elim = V3::zeros();
    for (i, (d, sc)) in cl.units.iter().zip(cl.scratch.iter_mut()).enumerate() {
        let (sg, cg) = gam[i].sin_cos();
        let g = d.g;
        let s = d.s0 * cg + d.t0 * sg;
        let t = d.t0 * cg - d.s0 * sg;
        let gd = gdot[i];
        let h = s * (d.j_s * s.dot(&om) + d.i_ws * omg[i])
            + t * (d.j_t * t.dot(&om))
            + g * (d.j_g * (g.dot(&om) + gd));
        let acc = al + om.cross(&g) * gd;
        let s_acc = s.dot(&acc);
        let hdot = s * (d.j_s * s_acc)
            + t * (d.j_t * t.dot(&acc))
            + g * (d.j_g * g.dot(&acc))
            + (om + g * gd).cross(&h);
        hdot_sum += hdot;
        let q_g = -g.dot(&hdot);
        let q_s = -d.i_ws * s_acc;
        let ws_ = &mut devices[i];
        match d.gimbal {
            Channel::Torque => {
                ws_.u_g = inputs.u_g_cmd[i];
                t_elim += g * (q_g + ws_.u_g);
            }
            Channel::Servo => {
                ws_.u_g = servo(d.j_g, d.g_bw, d.g_lim, inputs.gamma_dot_cmd[i], gd);
                t_elim += g * (q_g + ws_.u_g);
            }
            Channel::Prescribed | Channel::Locked => {}
        }
        match d.wheel {
            Channel::Torque => {
                ws_.u_s = inputs.u_s_cmd[i];
                t_elim += s * (q_s + ws_.u_s);
            }
            Channel::Servo => {
                ws_.u_s = servo(d.i_ws, d.w_bw, d.w_lim, inputs.omega_cmd[i], omg[i]);
                t_elim += s * (q_s + ws_.u_s);
            }
            Channel::Prescribed => t_elim += s * (d.i_ws * inputs.omega_dot_cmd[i]),
            Channel::Locked => {}
        }
        // I_red += κ ŝŝᵀ, eq. (15.4).
        let ks = s * d.kappa;
        i_red += ks * s.transpose();
        *sc = UnitScratch { s, q_g, q_s };
    }
    (i_red, hdot_sum, t_elim)
}

/// A free hinge without springs, dampers or drives, decoupled about the
/// centre of mass, eq. (15.8): the body's angular acceleration `α` from the
/// reduced inertia `i_red` and torque `t_red` (about the origin, moved to
/// the centre of mass by `ρ_c × F_o`), and the hinge's translational and
/// rotational speed rates `(u̇_t, u̇_r, α)` in its frames; `F_o` the
/// applied force at the origin, `F_c` the weight and inertial force of the
/// body (B components).
fn free_body_solve(
    cl: &RigidCluster,
    body: &crate::model::Body,
    bs: &BodyState,
    i_red: Matrix3<f64>,
    t_red: V3,
    (f_o, f_c): (V3, V3),
) -> Result<(V3, V3, V3), DynamicsError> {
    let jt = &body.joint;
    if body.mass.is_nan() || body.mass <= 0.0 {
        return Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: 0 });
    }
    let Some(ch) = i_red.cholesky() else {
        return Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: 3 });
    };
    let alpha = ch.solve(&(t_red - body.r_CB_B.cross(&f_o)));
    let lin = bs.c_nb * ((f_c + f_o) / body.mass - alpha.cross(&cl.r));
    let ut = if cl.fm_identity {
        lin
    } else {
        jt.C_P_Fm.transpose() * lin
    };
    let ur = if cl.f_identity {
        alpha
    } else {
        jt.C_B_F.transpose() * alpha
    };
    Ok((ut, ur, alpha))
}

/// The loads on the body at its origin, B components (the origin load and
/// every point load moved to the origin), and their power, eq. (15.5),
/// (15.7): `(F_o, T_o, P)`.
fn body_loads(
    body: &crate::model::Body,
    inputs: &Inputs,
    c_bn: &Matrix3<f64>,
    vel: &V3,
    om: &V3,
) -> (V3, V3, f64) {
    let mut f_o = V3::zeros();
    let mut t_o = V3::zeros();
    let mut power = 0.0;
    if body.external_load {
        f_o = inputs.f_ext[0];
        t_o = inputs.t_ext[0];
        power += f_o.dot(vel) + t_o.dot(om);
    }
    for load in &body.loads {
        let LoadSite::Point(p) = load.site else {
            continue;
        };
        let (mut f, mut t) = (inputs.load_f[load.index], inputs.load_t[load.index]);
        if load.frame == LoadFrame::Inertial {
            f = c_bn * f;
            t = c_bn * t;
        }
        f_o += f;
        t_o += p.cross(&f) + t;
        power += f.dot(&(vel + om.cross(&p))) + t.dot(om);
    }
    (f_o, t_o, power)
}

/// The channels' accelerations and the kinematic channels' required motor
/// torques from the body's angular acceleration `alpha`, eq. (15.6).
fn back_substitute(
    (units, scratch): (&[Unit], &[UnitScratch]),
    devices: &mut [super::workspace::DeviceKinematics],
    zdot: &mut [f64],
    alpha: &V3,
    inputs: &Inputs,
    (nu, nd): (usize, usize),
) {
    for (i, (d, sc)) in units.iter().zip(scratch).enumerate() {
        let ws_ = &mut devices[i];
        let g_alpha = d.j_g * d.g.dot(alpha);
        let s_alpha = d.i_ws * sc.s.dot(alpha);
        if d.gimbal.is_kinematic() {
            zdot[nu + i] = 0.0;
            ws_.u_g = g_alpha - sc.q_g;
        } else {
            zdot[nu + i] = (sc.q_g + ws_.u_g - g_alpha) / d.j_g;
        }
        match d.wheel {
            Channel::Prescribed | Channel::Locked => {
                let od = if d.wheel == Channel::Prescribed {
                    inputs.omega_dot_cmd[i]
                } else {
                    0.0
                };
                zdot[nu + nd + i] = od;
                ws_.u_s = s_alpha + d.i_ws * od - sc.q_s;
            }
            _ => zdot[nu + nd + i] = (sc.q_s + ws_.u_s - s_alpha) / d.i_ws,
        }
    }
}

/// The motion of the body and the devices' frames at `x` (N components),
/// as `Formulation::motion` reports it, with the motor torques of the last
/// evaluation.
pub fn motion(model: &Model, ws: &Workspace, x: &[f64], out: &mut Motion) {
    let Some(cl) = ws.cluster.as_deref() else {
        return;
    };
    let l = ws.layout;
    let body = &model.bodies[0];
    let jt = &body.joint;
    let q = &x[body.q_offset..body.q_offset + jt.nq];
    let u = &x[l.nq..l.nq + l.nu];
    let mut hm = cl.hm;
    hinge_motion(jt, q, u, &mut hm);
    let bs = cl.body_state(model, &hm, u);
    let c = bs.c_nb;
    let r_o = jt.r_FmP_P + jt.C_P_Fm * hm.r_FFm_Fm;
    let r_b = r_o - c * jt.r_FB_B;
    let (v_b, w_b) = (c * bs.vel, c * bs.omega);
    let o = &mut out.bodies[0];
    o.q_N_B = bs.q_n_b;
    o.C_N_B = c;
    o.r_BN_N = r_b;
    o.v_BN_N = v_b;
    o.omega_BN_N = w_b;
    let gam = &x[l.gamma()];
    for (i, d) in model.devices.iter().enumerate() {
        let (g, s, t) = crate::system::motion::device_axes(d, &c, gam[i]);
        let rho = c * d.r_NB_B;
        out.devices[i] = DeviceMotion {
            omega_nN_N: w_b,
            g_N: g,
            s_N: s,
            t_N: t,
            r_N: r_b + rho,
            v_N: v_b + w_b.cross(&rho),
        };
        let dk = &ws.devices[i];
        out.torques[i] = crate::system::MotorTorques {
            u_g: dk.u_g,
            u_s: dk.u_s,
        };
    }
}
