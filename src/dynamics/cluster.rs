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

use super::vec3::{self, add, cross, dot, mul, mul_t, scale, sub, A3};
use super::workspace::Workspace;
use crate::hinge::{hinge_deflection, hinge_motion, HingeMotion, MAX_HINGE_SPEEDS};
use crate::math::rotation::{quat_conj, quat_mul, quat_rows, quat_to_matrix, Quat};
use crate::model::{Channel, JointKind, LoadFrame, LoadSite, Model};
use crate::system::drive::{hinge_drive_force, servo};
use crate::system::{DeviceMotion, DynamicsError, Inputs, Motion, Solved};
use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
const NH: usize = MAX_HINGE_SPEEDS;

/// Constants of one device (body-frame axes, inertias, drive modes).
#[derive(Debug, Clone)]
struct Unit {
    g: A3,
    s0: A3,
    t0: A3,
    j_s: f64,
    j_t: f64,
    j_g: f64,
    i_ws: f64,
    /// `κ = J_s − J_t − [wheel driven] I_Ws`, eq. (15.4).
    kappa: f64,
    /// 1 for a driven gimbal (wheel), 0 for a kinematic one: the factor of
    /// its `𝒬` in `τ_red`, eq. (15.5) (the drive modes resolved at build
    /// time, no `match` per evaluation).
    g_drv: f64,
    w_drv: f64,
    g_bw: f64,
    g_lim: f64,
    w_bw: f64,
    w_lim: f64,
}

/// The devices by drive mode of each channel (resolved at build time).
#[derive(Debug, Clone, Default)]
struct Modes {
    g_torque: Vec<usize>,
    g_servo: Vec<usize>,
    /// Prescribed and locked gimbals (`γ̈ = 0`).
    g_kinematic: Vec<usize>,
    w_torque: Vec<usize>,
    w_servo: Vec<usize>,
    w_prescribed: Vec<usize>,
    w_locked: Vec<usize>,
}

impl Modes {
    fn of(model: &Model) -> Modes {
        let mut m = Modes::default();
        for (i, d) in model.devices.iter().enumerate() {
            match d.gimbal {
                Channel::Torque => m.g_torque.push(i),
                Channel::Servo => m.g_servo.push(i),
                Channel::Prescribed | Channel::Locked => m.g_kinematic.push(i),
            }
            match d.wheel {
                Channel::Torque => m.w_torque.push(i),
                Channel::Servo => m.w_servo.push(i),
                Channel::Prescribed => m.w_prescribed.push(i),
                Channel::Locked => m.w_locked.push(i),
            }
        }
        m
    }
}

/// Per device, between the forward pass and the back substitution.
#[derive(Debug, Clone, Copy, Default)]
struct UnitScratch {
    s: A3,
    /// `𝒬_γ`, `𝒬_Ω` of (6.3) without the motor torque.
    q_g: f64,
    q_s: f64,
    /// The applied motor torques of the driven channels (0 for a kinematic
    /// one; `I_Ws Ω̇_cmd` for a prescribed wheel), eq. (15.5).
    e_g: f64,
    e_s: f64,
}

/// The rigid cluster's constants and scratch (allocated once).
#[derive(Debug, Clone)]
pub struct RigidCluster {
    units: Vec<Unit>,
    modes: Modes,
    scratch: Vec<UnitScratch>,
    /// `I_C` (B components, rows), `c = r_CB_B` and `r` as arrays; the
    /// frames `C_B_F`, `C_P_Fm` (rows) for the free hinge, eq. (15.8).
    ic_a: [A3; 3],
    c_a: A3,
    r_a: A3,
    c_b_f: [A3; 3],
    c_p_fm: [A3; 3],
    /// Gravity is zero (its term of `f_C`, eq. (15.5), is skipped).
    no_gravity: bool,
    /// Evaluate with the AVX build of the derivative (the CPU has AVX).
    avx: bool,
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

/// Whether this CPU runs the AVX build of the derivative.
fn avx_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl RigidCluster {
    /// Chooses the AVX build of the derivative (when the CPU has AVX) or
    /// the baseline one; both give bit-identical results. Returns whether
    /// the AVX build is in use.
    pub fn use_avx(&mut self, on: bool) -> bool {
        self.avx = on && avx_available();
        self.avx
    }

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
                    g: vec3::of(&d.g_B),
                    s0: vec3::of(&d.s0_B),
                    t0: vec3::of(&d.t0_B),
                    j_s: d.j_s,
                    j_t: d.j_t,
                    j_g: d.j_g,
                    i_ws: d.i_ws,
                    kappa: d.j_s - d.j_t - iw_free,
                    g_drv: if d.gimbal.is_kinematic() { 0.0 } else { 1.0 },
                    w_drv: if d.wheel.is_kinematic() { 0.0 } else { 1.0 },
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
            modes: Modes::of(model),
            ic_a: vec3::rows(&body.I_C_B),
            c_a: vec3::of(&body.r_CB_B),
            r_a: vec3::of(&(e + body.r_CB_B)),
            c_b_f: vec3::rows(&jt.C_B_F),
            c_p_fm: vec3::rows(&jt.C_P_Fm),
            no_gravity: model.gravity == V3::zeros(),
            avx: avx_available(),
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

/// The accelerations of the cluster at `x` (eq. (15.1)–(15.8)): writes
/// `ws.zdot`, the devices' motor torques, the hinge drives' forces and the
/// external power, as `forward::accelerations` does.
pub fn accelerations(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) -> Solved {
    #[cfg(target_arch = "x86_64")]
    if ws.cluster.as_ref().is_some_and(|c| c.avx) {
        // SAFETY: `avx` is set only when the CPU has AVX (detected in
        // `try_new`, and by `use_avx`).
        return unsafe { accelerations_avx(model, ws, x, inputs) };
    }
    accelerations_any(model, ws, x, inputs)
}

/// The state derivative `ẋ` at `x` (eq. (7.3)) from the cluster's
/// accelerations, packed here (no per-entry dispatch through the
/// formulation): the same values as `system::derivative` packs.
pub fn derivative(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
    dx: &mut [f64],
) -> Solved {
    #[cfg(target_arch = "x86_64")]
    if ws.cluster.as_ref().is_some_and(|c| c.avx) {
        // SAFETY: as in `accelerations`.
        return unsafe { derivative_avx(model, ws, x, inputs, dx) };
    }
    derivative_any(model, ws, x, inputs, dx)
}

/// [`derivative`] compiled for AVX (as [`accelerations_avx`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn derivative_avx(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
    dx: &mut [f64],
) -> Solved {
    derivative_any(model, ws, x, inputs, dx)
}

#[inline(always)]
fn derivative_any(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
    dx: &mut [f64],
) -> Solved {
    accelerations_any(model, ws, x, inputs)?;
    pack(model, ws, x, dx);
    Ok(())
}

/// `ẋ = [q̇ | u̇ | γ̇ | γ̈ | Ω̇ | Ẇ_motor | Ẇ_ext]` (no wheel angles: the
/// cluster has no imbalance), eq. (7.3), with the motor power `Σ u_g γ̇ +
/// u_s Ω` (8.4) and the hinge drives' `Σ τ_k u_k` (7.14) (zero, and not
/// formed, for the free hinge without drives).
#[inline(always)]
fn pack(model: &Model, ws: &Workspace, x: &[f64], dx: &mut [f64]) {
    let l = ws.layout;
    let (nq, nu, nd) = (l.nq, l.nu, l.nd);
    let body = &model.bodies[0];
    let jt = &body.joint;
    let q = &x[body.q_offset..body.q_offset + jt.nq];
    let u = &x[nq..nq + nu];
    let free = ws.cluster.as_ref().is_some_and(|c| c.free_body);
    if jt.kind == JointKind::Free {
        let qd = &mut dx[body.q_offset..body.q_offset + 7];
        qd[..3].copy_from_slice(&u[..3]);
        // q̇ = ½ q ⊗ [0, ω] (quat_derivative without its zero products).
        let (a, w) = ([q[3], q[4], q[5], q[6]], [u[3], u[4], u[5]]);
        qd[3] = 0.5 * (-(a[1] * w[0]) - a[2] * w[1] - a[3] * w[2]);
        qd[4] = 0.5 * (a[0] * w[0] + a[2] * w[2] - a[3] * w[1]);
        qd[5] = 0.5 * (a[0] * w[1] - a[1] * w[2] + a[3] * w[0]);
        qd[6] = 0.5 * (a[0] * w[2] + a[1] * w[1] - a[2] * w[0]);
    } else {
        crate::hinge::coordinate_rates(jt, q, u, &mut dx[body.q_offset..body.q_offset + jt.nq]);
    }
    let z = &ws.zdot[..nu + 2 * nd];
    let (_, rest) = dx.split_at_mut(nq);
    let (du, rest) = rest.split_at_mut(nu);
    let (dg, rest) = rest.split_at_mut(nd);
    let (dgd, rest) = rest.split_at_mut(nd);
    let (dom, rest) = rest.split_at_mut(nd);
    if free {
        // Six speeds: a fixed-size copy (no call).
        du[..6].copy_from_slice(&z[..6]);
    } else {
        du.copy_from_slice(&z[..nu]);
    }
    let xz = &x[nq + nu..nq + nu + 3 * nd];
    let (xgd, xom) = (&xz[nd..2 * nd], &xz[2 * nd..]);
    let devices = &ws.devices[..nd];
    let mut power = 0.0;
    for i in 0..nd {
        dg[i] = xgd[i];
        dgd[i] = z[nu + i];
        dom[i] = z[nu + nd + i];
        power += devices[i].u_g * xgd[i] + devices[i].u_s * xom[i];
    }
    if !free {
        let hinge: f64 = ws.tau_drive.iter().zip(u).map(|(t, u)| t * u).sum();
        power += hinge;
    }
    rest[0] = power;
    rest[1] = ws.ext_power;
}

/// [`accelerations`] compiled for AVX: the same arithmetic in the same
/// order (AVX adds the three-operand encodings of the same SSE2 operations
/// — no fused multiply-add, which would round differently — so the
/// results are bit-identical to [`accelerations_any`]'s, checked by
/// `tests/rigid_cluster.rs`), about a third fewer instructions: no
/// register copies for the two-operand forms.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn accelerations_avx(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
) -> Solved {
    accelerations_any(model, ws, x, inputs)
}

#[inline(always)]
fn accelerations_any(model: &Model, ws: &mut Workspace, x: &[f64], inputs: &Inputs) -> Solved {
    if !vec3::all_finite(x) {
        return Err(DynamicsError::NonFinite);
    }
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    // Taken out of the workspace for the evaluation (a move of the box, no
    // allocation) and put back.
    let Some(mut cl) = ws.cluster.take() else {
        return Err(DynamicsError::NonFinite);
    };
    let body = &model.bodies[0];
    let jt = &body.joint;
    let q = &x[body.q_offset..body.q_offset + jt.nq];
    let u = &x[l.nq..l.nq + nu];
    let channels = (&x[l.gamma()], &x[l.gamma_dot()], &x[l.omega()]);
    let alpha = if cl.free_body {
        // No hinge drive force: `tau_drive` keeps the zeros of
        // `Workspace::new` (the general path, through an impulse, writes
        // the same zeros for a free hinge without drives or actuator).
        free_accelerations(&mut cl, model, (q, u), channels, ws, inputs)
    } else {
        hinge_accelerations(&mut cl, model, (q, u), channels, ws, inputs)
    };
    if let Ok(alpha) = &alpha {
        // Back substitution and required torques, eq. (15.6).
        back_substitute(&cl, &mut ws.devices, &mut ws.zdot, alpha, inputs, (nu, nd));
    }
    ws.cluster = Some(cl);
    alpha.map(|_| ())
}

type Channels<'a> = (&'a [f64], &'a [f64], &'a [f64]);

/// A free hinge without springs, dampers, actuators or drives: the body's
/// angular acceleration `α` by the decoupled solve about the centre of
/// mass, eq. (15.8), and the hinge's speed rates into `ws.zdot[..6]`;
/// `u = [v_O (F_{j-}) | ω (F_j)]`, `q = [ρ | q_Fm_F]`.
#[inline(always)]
fn free_accelerations(
    cl: &mut RigidCluster,
    model: &Model,
    (q, u): (&[f64], &[f64]),
    channels: Channels,
    ws: &mut Workspace,
    inputs: &Inputs,
) -> Result<A3, DynamicsError> {
    let body = &model.bodies[0];
    let jt = &body.joint;
    let q_fm_f = [q[3], q[4], q[5], q[6]];
    let q_n_f = if cl.fm_identity {
        q_fm_f
    } else {
        quat_mul(&jt.q_P_Fm, &q_fm_f)
    };
    let q_n_b = if cl.f_identity {
        q_n_f
    } else {
        quat_mul(&q_n_f, &quat_conj(&jt.q_B_F))
    };
    let c_nb = quat_rows(&q_n_b);
    let ur = [u[3], u[4], u[5]];
    let om = if cl.f_identity {
        ur
    } else {
        mul(&cl.c_b_f, &ur)
    };
    // Eq. (15.2) without a bias (α^b = 0 for a free hinge).
    let a_c = cross(&om, &cross(&om, &cl.r_a));
    let (i_red, hdot_sum, t_elim) = device_terms(cl, channels, &om, None, inputs);

    // Loads at the origin and at points, B components, and their power,
    // eq. (15.5), (15.7).
    // A zero origin load without point loads adds nothing (F_O = T_O = 0,
    // no power): its terms are skipped.
    let nonzero = |v: Option<&V3>| v.is_some_and(|v| *v != V3::zeros());
    let loaded = !body.loads.is_empty()
        || (body.external_load && (nonzero(inputs.f_ext.first()) || nonzero(inputs.t_ext.first())));
    let (f_o, t_o) = if loaded {
        let ut = V3::new(u[0], u[1], u[2]);
        let v_o = if cl.fm_identity { ut } else { jt.C_P_Fm * ut };
        let c_bn = vec3_matrix(&c_nb).transpose();
        let omv = vec3::to_v(&om);
        let vel = c_bn * v_o + omv.cross(&cl.e);
        let (f_o, t_o, power) = body_loads(body, inputs, &c_bn, &vel, &omv);
        ws.ext_power = power;
        (vec3::of(&f_o), vec3::of(&t_o))
    } else {
        ws.ext_power = 0.0;
        ([0.0; 3], [0.0; 3])
    };
    // τ_red and f_C of eq. (15.5) (α^b = 0).
    let ic_om = mul(&cl.ic_a, &om);
    let t_red = sub(&sub(&t_o, &add(&cross(&om, &ic_om), &hdot_sum)), &t_elim);
    let f_c = if cl.no_gravity {
        scale(&[-a_c[0], -a_c[1], -a_c[2]], body.mass)
    } else {
        let g = vec3::of(&model.gravity);
        scale(&sub(&mul_t(&c_nb, &g), &a_c), body.mass)
    };
    if body.mass.is_nan() || body.mass <= 0.0 {
        return Err(DynamicsError::MassMatrixNotPositiveDefinite { pivot: 0 });
    }
    // Eq. (15.8).
    let alpha = cholesky3_solve(&i_red, &sub(&t_red, &cross(&cl.c_a, &f_o)))
        .ok_or(DynamicsError::MassMatrixNotPositiveDefinite { pivot: 3 })?;
    let f = add(&f_c, &f_o);
    let m = body.mass;
    let a = sub(&[f[0] / m, f[1] / m, f[2] / m], &cross(&alpha, &cl.r_a));
    let lin = mul(&c_nb, &a);
    let ut = if cl.fm_identity {
        lin
    } else {
        mul_t(&cl.c_p_fm, &lin)
    };
    let ur = if cl.f_identity {
        alpha
    } else {
        mul_t(&cl.c_b_f, &alpha)
    };
    ws.zdot[..3].copy_from_slice(&ut);
    ws.zdot[3..6].copy_from_slice(&ur);
    Ok(alpha)
}

/// Any other hinge: the reduced hinge-speed system of eq. (15.5) solved by
/// a Cholesky factorisation of at most 6 × 6, the hinge drives' forces in
/// `ws.tau_drive`, the speed rates in `ws.zdot[..nu]`; returns `α`.
fn hinge_accelerations(
    cl: &mut RigidCluster,
    model: &Model,
    (q, u): (&[f64], &[f64]),
    channels: Channels,
    ws: &mut Workspace,
    inputs: &Inputs,
) -> Result<A3, DynamicsError> {
    let nu = u.len();
    let body = &model.bodies[0];
    let jt = &body.joint;
    let mut hm = cl.hm;
    hinge_motion(jt, q, u, &mut hm);
    cl.hm = hm;
    let bs = cl.body_state(model, &hm, u);
    let om = bs.omega;
    // Bias accelerations, eq. (15.2): the hinge's `Ḣ_ω u` (universal only).
    let al = if jt.kind == JointKind::Universal {
        Some(jt.C_B_F * hm.omega_bias_F)
    } else {
        None
    };
    let al_v = al.unwrap_or_else(V3::zeros);
    let a_c = al_v.cross(&cl.r) + om.cross(&om.cross(&cl.r));

    // Devices, eq. (15.3); the reduced inertia and torque, eq. (15.4)–(15.5).
    let al_a = al.map(|a| vec3::of(&a));
    let (i_red, hdot_sum, t_elim) =
        device_terms(cl, channels, &vec3::of(&om), al_a.as_ref(), inputs);
    let i_red = lower_matrix(&i_red);
    let (hdot_sum, t_elim) = (vec3::to_v(&hdot_sum), vec3::to_v(&t_elim));

    let c_bn = bs.c_nb.transpose();
    let (f_o, t_o, power) = body_loads(body, inputs, &c_bn, &bs.vel, &om);
    ws.ext_power = power;
    let ic = body.I_C_B;
    let t_red = t_o - (ic * al_v + om.cross(&(ic * om)) + hdot_sum) - t_elim;
    let f_c = (c_bn * model.gravity - a_c) * body.mass;
    let rho_c = body.r_CB_B;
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
    Ok(vec3::of(&alpha))
}

fn vec3_matrix(m: &[A3; 3]) -> Matrix3<f64> {
    Matrix3::new(
        m[0][0], m[0][1], m[0][2], m[1][0], m[1][1], m[1][2], m[2][0], m[2][1], m[2][2],
    )
}

/// The symmetric matrix of a lower triangle `[a00, a10, a11, a20, a21, a22]`.
fn lower_matrix(a: &[f64; 6]) -> Matrix3<f64> {
    Matrix3::new(a[0], a[1], a[3], a[1], a[2], a[4], a[3], a[4], a[5])
}

/// `A x = b` for the symmetric positive definite `A` of lower triangle
/// `[a00, a10, a11, a20, a21, a22]` by its Cholesky factor `A = L Lᵀ`;
/// `None` when a pivot is not positive.
#[inline(always)]
fn cholesky3_solve(a: &[f64; 6], b: &A3) -> Option<A3> {
    let pos = |d: f64| d > 0.0;
    if !pos(a[0]) {
        return None;
    }
    let l00 = a[0].sqrt();
    let l10 = a[1] / l00;
    let l20 = a[3] / l00;
    let d1 = a[2] - l10 * l10;
    if !pos(d1) {
        return None;
    }
    let l11 = d1.sqrt();
    let l21 = (a[4] - l20 * l10) / l11;
    let d2 = a[5] - l20 * l20 - l21 * l21;
    if !pos(d2) {
        return None;
    }
    let l22 = d2.sqrt();
    let y0 = b[0] / l00;
    let y1 = (b[1] - l10 * y0) / l11;
    let y2 = (b[2] - l20 * y0 - l21 * y1) / l22;
    let x2 = y2 / l22;
    let x1 = (y1 - l21 * x2) / l11;
    let x0 = (y0 - l10 * x1 - l20 * x2) / l00;
    Some([x0, x1, x2])
}

/// Every device's momentum rate and, for its driven channels, the motor
/// torque (in the scratch) and the eliminated channel's torque on the body,
/// eq. (15.3); the reduced inertia `I_red = I₀ + Σ κ ŝŝᵀ` (lower triangle
/// `[a00, a10, a11, a20, a21, a22]`) and the sums of (15.4)–(15.5):
/// `(I_red, Σ ḣ, T_elim)`. The channels' states are `(γ, γ̇, Ω)`, the
/// body's rate `ω` and bias angular acceleration `α₀` (`None`: zero).
#[inline(always)]
fn device_terms(
    cl: &mut RigidCluster,
    (gam, gdot, omg): Channels,
    om: &A3,
    al: Option<&A3>,
    inputs: &Inputs,
) -> ([f64; 6], A3, A3) {
    let om = *om;
    motor_torques(cl, gdot, omg, inputs);
    let i0 = &cl.i0;
    let mut i_red = [
        i0[(0, 0)],
        i0[(1, 0)],
        i0[(1, 1)],
        i0[(2, 0)],
        i0[(2, 1)],
        i0[(2, 2)],
    ];
    let mut hdot_sum = [0.0; 3];
    let mut t_elim = [0.0; 3];
    let n = cl.units.len();
    let (gam, gdot, omg) = (&gam[..n], &gdot[..n], &omg[..n]);
    for (i, (d, sc)) in cl.units.iter().zip(cl.scratch.iter_mut()).enumerate() {
        let (sg, cg) = super::sincos::sin_cos(gam[i]);
        let g = d.g;
        let s = add(&scale(&d.s0, cg), &scale(&d.t0, sg));
        let t = sub(&scale(&d.t0, cg), &scale(&d.s0, sg));
        let gd = gdot[i];
        let h = add(
            &add(
                &scale(&s, d.j_s * dot(&s, &om) + d.i_ws * omg[i]),
                &scale(&t, d.j_t * dot(&t, &om)),
            ),
            &scale(&g, d.j_g * (dot(&g, &om) + gd)),
        );
        // α^b + γ̇ ω × ĝ; its ĝ component is ĝ·α^b (ĝ·(ω × ĝ) = 0).
        let og = scale(&cross(&om, &g), gd);
        let acc = match al {
            Some(al) => add(al, &og),
            None => og,
        };
        let s_acc = dot(&s, &acc);
        let j_acc = add(&scale(&s, d.j_s * s_acc), &scale(&t, d.j_t * dot(&t, &acc)));
        // J acc: the ĝ term only with a bias (without, it is zero).
        let j_acc = match al {
            Some(al) => add(&j_acc, &scale(&g, d.j_g * dot(&g, al))),
            None => j_acc,
        };
        let hdot = add(&j_acc, &cross(&add(&om, &scale(&g, gd)), &h));
        hdot_sum = add(&hdot_sum, &hdot);
        let q_g = -dot(&g, &hdot);
        let q_s = -d.i_ws * s_acc;
        // T_elim of (15.5): the driven channels' 𝒬 + u, a prescribed
        // wheel's I_Ws Ω̇_cmd (in e_s).
        t_elim = add(&t_elim, &scale(&g, d.g_drv * q_g + sc.e_g));
        t_elim = add(&t_elim, &scale(&s, d.w_drv * q_s + sc.e_s));
        // I_red += κ ŝŝᵀ, eq. (15.4) (the lower triangle).
        let ks = scale(&s, d.kappa);
        i_red[0] += ks[0] * s[0];
        i_red[1] += ks[1] * s[0];
        i_red[2] += ks[1] * s[1];
        i_red[3] += ks[2] * s[0];
        i_red[4] += ks[2] * s[1];
        i_red[5] += ks[2] * s[2];
        sc.s = s;
        sc.q_g = q_g;
        sc.q_s = q_s;
    }
    (i_red, hdot_sum, t_elim)
}

/// The driven channels' motor torques (torque command or servo) and a
/// prescribed wheel's `I_Ws Ω̇_cmd` into the scratch, 0 for the others,
/// by the drive modes resolved at build time.
#[inline(always)]
fn motor_torques(cl: &mut RigidCluster, gdot: &[f64], omg: &[f64], inputs: &Inputs) {
    let (m, units, sc) = (&cl.modes, &cl.units, &mut cl.scratch);
    for &i in &m.g_torque {
        sc[i].e_g = inputs.u_g_cmd[i];
    }
    for &i in &m.g_servo {
        let d = &units[i];
        sc[i].e_g = servo(d.j_g, d.g_bw, d.g_lim, inputs.gamma_dot_cmd[i], gdot[i]);
    }
    for &i in &m.g_kinematic {
        sc[i].e_g = 0.0;
    }
    for &i in &m.w_torque {
        sc[i].e_s = inputs.u_s_cmd[i];
    }
    for &i in &m.w_servo {
        let d = &units[i];
        sc[i].e_s = servo(d.i_ws, d.w_bw, d.w_lim, inputs.omega_cmd[i], omg[i]);
    }
    for &i in &m.w_prescribed {
        sc[i].e_s = units[i].i_ws * inputs.omega_dot_cmd[i];
    }
    for &i in &m.w_locked {
        sc[i].e_s = 0.0;
    }
}

/// The channels' accelerations and the kinematic channels' required motor
/// torques from the body's angular acceleration `alpha`, eq. (15.6): every
/// channel as a driven one, then the kinematic ones (by the modes resolved
/// at build time) overwritten.
#[inline(always)]
fn back_substitute(
    cl: &RigidCluster,
    devices: &mut [super::workspace::DeviceKinematics],
    zdot: &mut [f64],
    alpha: &A3,
    inputs: &Inputs,
    (nu, nd): (usize, usize),
) {
    let (units, scratch) = (&cl.units[..], &cl.scratch[..]);
    let n = units.len();
    let devices = &mut devices[..n];
    let (zg, zw) = zdot[nu..nu + 2 * nd].split_at_mut(nd);
    let (zg, zw) = (&mut zg[..n], &mut zw[..n]);
    for (i, (d, sc)) in units.iter().zip(scratch).enumerate() {
        let g_alpha = d.j_g * dot(&d.g, alpha);
        let s_alpha = d.i_ws * dot(&sc.s, alpha);
        zg[i] = (sc.q_g + sc.e_g - g_alpha) / d.j_g;
        zw[i] = (sc.q_s + sc.e_s - s_alpha) / d.i_ws;
        devices[i].u_g = sc.e_g;
        devices[i].u_s = sc.e_s;
    }
    let m = &cl.modes;
    for &i in &m.g_kinematic {
        let (d, sc) = (&units[i], &scratch[i]);
        zg[i] = 0.0;
        devices[i].u_g = d.j_g * dot(&d.g, alpha) - sc.q_g;
    }
    for (list, prescribed) in [(&m.w_prescribed, true), (&m.w_locked, false)] {
        for &i in list {
            let (d, sc) = (&units[i], &scratch[i]);
            let od = if prescribed {
                inputs.omega_dot_cmd[i]
            } else {
                0.0
            };
            zw[i] = od;
            devices[i].u_s = d.i_ws * dot(&sc.s, alpha) + d.i_ws * od - sc.q_s;
        }
    }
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
