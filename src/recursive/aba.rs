//! The articulated-body algorithm with VSCMG leaves and flexible bodies
//! (docs/recursive.md §2–5): an outward pass (kinematics, rigid-body,
//! particle and device inertias and biases, node motion), an inward pass
//! (modal condensation and articulated inertias), an outward pass
//! (accelerations, modal accelerations and the torques of the kinematically
//! driven channels). Every body-level operation has a size fixed by the body
//! (6×6, or `n_m`-sized for a body of `n_m` modes), so the cost is linear in
//! the number of bodies and devices.

use super::flex::{node_motion, point_kinematics};
use super::spatial::{ang, join, motion_transform, skew, spatial_inertia};
use super::support::{check_supported, Unsupported};
use crate::dynamics::state::state_derivative;
use crate::dynamics::{DynamicsError, Inputs, StateLayout};
use crate::flex::body::FlexBody;
use crate::hinge::hinge_deflection;
use crate::hinge::{hinge_motion, HingeMotion, MAX_HINGE_SPEEDS};
use crate::math::cholesky::{factor, solve_in_place};
use crate::model::{Channel, Model};
use nalgebra::{Cholesky, DMatrix, Matrix3, Matrix6, Vector3, Vector6};

/// Motor torques of one device: applied (torque, servo channels) or required
/// (prescribed, locked channels).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorTorques {
    pub u_g: f64,
    pub u_s: f64,
}

/// Per-body scratch, all in the body frame B at the body origin.
#[derive(Debug, Clone, Copy)]
struct BodyScratch {
    hinge: HingeMotion,
    /// Rigid-body spatial inertia about the origin (constant), eq. (R4).
    inertia: Matrix6<f64>,
    C_N_B: Matrix3<f64>,
    omega: Vector3<f64>,
    /// Parent → body motion transform, eq. (R2).
    x: Matrix6<f64>,
    /// Motion subspace, `nu` columns used, eq. (R3).
    s: Matrix6<f64>,
    /// Velocity-product acceleration, eq. (R3).
    zeta: Vector6<f64>,
    /// Articulated inertia and bias force, eq. (R6).
    ia: Matrix6<f64>,
    pa: Vector6<f64>,
    /// `U = I^A S`, `D⁻¹` (padded with the identity beyond `nu`), and
    /// `𝑢 = Q − Sᵀ p^A`, eq. (R7).
    u_mat: Matrix6<f64>,
    d_inv: Matrix6<f64>,
    u_vec: Vector6<f64>,
    /// Classical spatial acceleration `[ω̇; a_B]`.
    acc: Vector6<f64>,
    /// Index into `Workspace::flex` of this body's modal data, if flexible.
    flex: Option<usize>,
    /// Index into `Workspace::flex` of the parent's modal data when this
    /// body hangs on a node of a flexible parent (columns in `node_cols`).
    parent_flex: Option<usize>,
}

impl Default for BodyScratch {
    fn default() -> Self {
        Self {
            hinge: HingeMotion::default(),
            inertia: Matrix6::zeros(),
            C_N_B: Matrix3::identity(),
            omega: Vector3::zeros(),
            x: Matrix6::identity(),
            s: Matrix6::zeros(),
            zeta: Vector6::zeros(),
            ia: Matrix6::zeros(),
            pa: Vector6::zeros(),
            u_mat: Matrix6::zeros(),
            d_inv: Matrix6::identity(),
            u_vec: Vector6::zeros(),
            acc: Vector6::zeros(),
            flex: None,
            parent_flex: None,
        }
    }
}

/// Modal scratch of one flexible body (eq. (R17)–(R21)), `n_m` modes.
#[derive(Debug, Clone)]
struct FlexScratch {
    nm: usize,
    /// Rigid–elastic coupling columns `M_rη,m` (6 each), modal inertia
    /// `M_ηη` (upper triangle, overwritten by its Cholesky factor,
    /// `math::cholesky`), modal bias `p_η` and modal forces
    /// `Q_η = −Kη − Dη̇`, eq. (R17)–(R19).
    bm: Vec<Vector6<f64>>,
    c: DMatrix<f64>,
    pe: Vec<f64>,
    qe: Vec<f64>,
    /// Rows of `M_ηη⁻¹ M_rηᵀ` and `M_ηη⁻¹ (Q_η − p_η)`, eq. (R20).
    y: Vec<Vector6<f64>>,
    y0: Vec<f64>,
    /// Per-point scratch: translational and rotational shape columns.
    shape: Vec<Vector3<f64>>,
    shape_w: Vec<Vector3<f64>>,
}

impl FlexScratch {
    fn new(f: &FlexBody) -> FlexScratch {
        let nm = f.n_modes;
        FlexScratch {
            nm,
            bm: vec![Vector6::zeros(); nm],
            c: DMatrix::zeros(nm, nm),
            pe: vec![0.0; nm],
            qe: vec![0.0; nm],
            y: vec![Vector6::zeros(); nm],
            y0: vec![0.0; nm],
            shape: vec![Vector3::zeros(); nm],
            shape_w: vec![Vector3::zeros(); nm],
        }
    }
}

/// Per-device scratch (gimbal body G and rotor body W), in the node body's
/// frame, eq. (R10)–(R13).
#[derive(Debug, Clone, Copy, Default)]
struct DeviceScratch {
    g: Vector3<f64>,
    s: Vector3<f64>,
    i_g: Matrix3<f64>,
    i_w: Matrix3<f64>,
    p_g: Vector3<f64>,
    p_w: Vector3<f64>,
    zeta_g: Vector3<f64>,
    zeta_w: Vector3<f64>,
    /// Gimbal: `U_G`, `D_G`, `𝑢_G` of its articulated inertia (free channel).
    u_g_vec: Vector3<f64>,
    d_g: f64,
    uu_g: f64,
    /// Rotor: the same for the wheel joint.
    u_w_vec: Vector3<f64>,
    d_w: f64,
    uu_w: f64,
    /// On a flexible node: the node's elastic rotation (node → body) and
    /// the velocity-product part of its angular acceleration (body
    /// components), eq. (R16); the columns `N_ω` are in `Workspace::dev_cols`.
    r_el: Matrix3<f64>,
    zeta_n: Vector3<f64>,
}

/// Preallocated scratch space of the recursive formulation for one model.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub layout: StateLayout,
    /// Augmented accelerations `ż = [u̇ | γ̈ | Ω̇]` after [`accelerations`].
    pub zdot: Vec<f64>,
    /// Motor torques per device after [`accelerations`].
    pub devices: Vec<MotorTorques>,
    bodies: Vec<BodyScratch>,
    dev: Vec<DeviceScratch>,
    flex: Vec<FlexScratch>,
    /// Per body on a flexible parent's node: the columns `N_c,m` (child
    /// frame) of the parent's modal rates in its velocity, eq. (R21).
    node_cols: Vec<Vec<Vector6<f64>>>,
    /// Per device on a flexible node: `N_ω,m` (body components), eq. (R16).
    dev_cols: Vec<Vec<Vector3<f64>>>,
}

impl Workspace {
    /// Scratch space for `model`; `Err` if the recursion cannot run it
    /// (see [`check_supported`]).
    pub fn try_new(model: &Model) -> Result<Workspace, Unsupported> {
        check_supported(model)?;
        let layout = StateLayout::of(model);
        let mut bodies = vec![BodyScratch::default(); model.bodies.len()];
        let mut flex = Vec::new();
        for (b, body) in bodies.iter_mut().zip(&model.bodies) {
            b.inertia = spatial_inertia(body.mass, &body.r_CB_B, &body.I_C_B);
            if let Some(f) = &body.flex {
                b.flex = Some(flex.len());
                flex.push(FlexScratch::new(f));
            }
        }
        let mut node_cols = vec![Vec::new(); model.bodies.len()];
        for (j, body) in model.bodies.iter().enumerate() {
            if let (Some(p), Some(_)) = (body.parent, body.joint.parent_node) {
                let fi = bodies[p].flex.expect("checked by check_supported");
                bodies[j].parent_flex = Some(fi);
                node_cols[j] = vec![Vector6::zeros(); flex[fi].nm];
            }
        }
        let dev_cols = model
            .devices
            .iter()
            .map(|d| match d.node {
                Some(_) => vec![Vector3::zeros(); flex[bodies[d.body].flex.unwrap()].nm],
                None => Vec::new(),
            })
            .collect();
        Ok(Workspace {
            layout,
            zdot: vec![0.0; layout.nz()],
            devices: vec![MotorTorques::default(); model.devices.len()],
            bodies,
            dev: vec![DeviceScratch::default(); model.devices.len()],
            flex,
            node_cols,
            dev_cols,
        })
    }

    /// Scratch space for `model`.
    ///
    /// # Panics
    /// If the model is not supported ([`Workspace::try_new`] reports why);
    /// the recursion never returns an answer for a model it cannot handle.
    pub fn new(model: &Model) -> Workspace {
        match Self::try_new(model) {
            Ok(ws) => ws,
            Err(e) => panic!("{e}"),
        }
    }
}

/// Servo rate loop, eq. (R14) (= docs/derivation.md (5.8)).
fn servo(inertia: f64, bandwidth: f64, limit: f64, cmd: f64, rate: f64) -> f64 {
    (inertia * bandwidth * (cmd - rate)).clamp(-limit, limit)
}

/// Forward dynamics: afterwards `ws.zdot` holds `[u̇ | γ̈ | Ω̇]` and
/// `ws.devices[i]` the motor torques. Allocation-free.
pub fn accelerations(
    model: &Model,
    ws: &mut Workspace,
    x: &[f64],
    inputs: &Inputs,
) -> Result<(), DynamicsError> {
    if x.iter().any(|v| !v.is_finite()) {
        return Err(DynamicsError::NonFinite);
    }
    let l = ws.layout;
    let (nu, nd) = (l.nu, l.nd);
    let q = &x[l.q()];
    let u = &x[l.u()];
    let gam = &x[l.gamma()];
    let gdot = &x[l.gamma_dot()];
    let om = &x[l.omega()];

    // Motor torques of the driven channels, eq. (R14).
    for (i, d) in model.devices.iter().enumerate() {
        let t = &mut ws.devices[i];
        t.u_g = match d.gimbal {
            Channel::Torque => inputs.u_g_cmd[i],
            Channel::Servo => servo(
                d.j_g,
                d.servo.gimbal_bandwidth,
                d.servo.gimbal_torque_limit,
                inputs.gamma_dot_cmd[i],
                gdot[i],
            ),
            Channel::Prescribed | Channel::Locked => 0.0,
        };
        t.u_s = match d.wheel {
            Channel::Torque => inputs.u_s_cmd[i],
            Channel::Servo => servo(
                d.i_ws,
                d.servo.wheel_bandwidth,
                d.servo.wheel_torque_limit,
                inputs.omega_cmd[i],
                om[i],
            ),
            Channel::Prescribed | Channel::Locked => 0.0,
        };
    }

    // Pass 1, outward: kinematics, rigid-body, particle and rotary inertia
    // and bias, node motion of children on flexible nodes.
    for (j, body) in model.bodies.iter().enumerate() {
        let jt = &body.joint;
        let qj = &q[body.q_offset..body.q_offset + jt.nq];
        let uj = &u[body.u_offset..body.u_offset + jt.nu];
        // The carrier of F_{j-}: the parent body, or the node frame of a
        // flexible parent (eq. (R21)): its orientation, angular velocity (in
        // its own components) and the offset of F_{j-} from its origin.
        let mut on_node = None;
        let (C_N_P, w_P, r_FmP) = match body.parent {
            Some(p) => {
                let pb = &ws.bodies[p];
                match (pb.flex, jt.parent_node) {
                    (Some(fi), Some(k)) => {
                        let f = model.bodies[p].flex.as_ref().unwrap();
                        let fs = &mut ws.flex[fi];
                        let eta = &q[f.q_offset..f.q_offset + f.n_modes];
                        let eta_d = &u[f.u_offset..f.u_offset + f.n_modes];
                        let nm = node_motion(
                            f,
                            k,
                            eta,
                            eta_d,
                            &pb.omega,
                            &mut fs.shape,
                            &mut fs.shape_w,
                        );
                        let cols = &mut ws.node_cols[j];
                        for m in 0..f.n_modes {
                            cols[m] = join(&fs.shape_w[m], &fs.shape[m]);
                        }
                        on_node = Some(nm);
                        (
                            pb.C_N_B * nm.r_el,
                            nm.r_el.transpose() * (pb.omega + nm.w_el),
                            Vector3::zeros(),
                        )
                    }
                    _ => (pb.C_N_B, pb.omega, jt.r_FmP_P),
                }
            }
            None => (Matrix3::identity(), Vector3::zeros(), jt.r_FmP_P),
        };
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
        // Rigid-body Newton–Euler bias minus applied forces, eq. (R4)–(R5).
        let m = body.mass;
        let c = body.r_CB_B;
        let wwc = w.cross(&w.cross(&c));
        let g_B = b.C_N_B.transpose() * model.gravity;
        let mut n = w.cross(&(body.I_C_B * w)) + c.cross(&(wwc * m)) - c.cross(&(g_B * m));
        let mut f = wwc * m - g_B * m;
        if body.external_load {
            n -= inputs.t_ext[j];
            f -= inputs.f_ext[j];
        }
        b.ia = b.inertia;
        b.pa = join(&n, &f);
        // Hinge forces, eq. (R8).
        b.u_vec = Vector6::zeros();
        if jt.nu > 0 {
            let mut defl = [0.0; MAX_HINGE_SPEEDS];
            hinge_deflection(jt, qj, &mut defl);
            for k in 0..jt.nu {
                let mut qk = -jt.stiffness[k] * defl[k] - jt.damping[k] * uj[k];
                if jt.actuated {
                    qk += inputs.tau[body.u_offset + k];
                }
                b.u_vec[k] = qk;
            }
        }
        if let (Some(fi), Some(fb)) = (b.flex, body.flex.as_ref()) {
            let eta = &q[fb.q_offset..fb.q_offset + fb.n_modes];
            let eta_d = &u[fb.u_offset..fb.u_offset + fb.n_modes];
            flexible_body(fb, &mut ws.flex[fi], b, &g_B, eta, eta_d);
        }
    }
    // Devices: gimbal and rotor leaves folded into their node, eq. (R10)–(R12).
    for (i, d) in model.devices.iter().enumerate() {
        let b = &mut ws.bodies[d.body];
        let ds = &mut ws.dev[i];
        let torques = ws.devices[i];
        let (sg, cg) = gam[i].sin_cos();
        let g = d.g_B;
        let s = d.s0_B * cg + d.t0_B * sg;
        let t = d.t0_B * cg - d.s0_B * sg;
        let ss = s * s.transpose();
        ds.g = g;
        ds.s = s;
        ds.i_g = ss * d.i_gs + t * t.transpose() * d.i_gt + g * g.transpose() * d.i_gg;
        ds.i_w = ss * d.i_ws + (Matrix3::identity() - ss) * d.i_wt;
        // On a flexible node the device sees the node frame (its axes are
        // fixed there): angular velocity `Rᵀ(ω_B + ω_el)`, eq. (R22).
        let w_b = match (d.node, b.flex) {
            (Some(k), Some(fi)) => {
                let f = model.bodies[d.body].flex.as_ref().unwrap();
                let fs = &mut ws.flex[fi];
                let eta = &q[f.q_offset..f.q_offset + f.n_modes];
                let eta_d = &u[f.u_offset..f.u_offset + f.n_modes];
                let nm = node_motion(
                    f,
                    k,
                    eta,
                    eta_d,
                    &b.omega,
                    &mut fs.shape,
                    &mut ws.dev_cols[i],
                );
                ds.r_el = nm.r_el;
                ds.zeta_n = nm.zeta_w;
                nm.r_el.transpose() * (b.omega + nm.w_el)
            }
            _ => b.omega,
        };
        let w_g = w_b + g * gdot[i];
        let w_w = w_g + s * om[i];
        ds.p_g = w_g.cross(&(ds.i_g * w_g));
        ds.p_w = w_w.cross(&(ds.i_w * w_w));
        ds.zeta_g = w_b.cross(&g) * gdot[i];
        ds.zeta_w = w_g.cross(&s) * om[i];
        // Rotor, eq. (R11).
        let wheel_acc = d
            .wheel
            .is_kinematic()
            .then(|| wheel_known(d.wheel, inputs.omega_dot_cmd[i]));
        let (ia_w, pa_w) = rotational_leaf(
            ds.i_w,
            ds.p_w,
            &s,
            &ds.zeta_w,
            torques.u_s,
            wheel_acc,
            (&mut ds.u_w_vec, &mut ds.d_w, &mut ds.uu_w),
        )
        .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + nd + i })?;
        // Gimbal, eq. (R12): a prescribed or locked gimbal has γ̈ = 0
        // between input updates.
        let gimbal_acc = d.gimbal.is_kinematic().then_some(0.0);
        let (ia_g, pa_g) = rotational_leaf(
            ds.i_g + ia_w,
            ds.p_g + pa_w,
            &g,
            &ds.zeta_g,
            torques.u_g,
            gimbal_acc,
            (&mut ds.u_g_vec, &mut ds.d_g, &mut ds.uu_g),
        )
        .map_err(|_| DynamicsError::MassMatrixNotPositiveDefinite { pivot: nu + i })?;
        // Massless leaves at the node: pure torques, eq. (R13); on a
        // flexible node through the node's rotation, eq. (R22):
        // α_n = Rᵀ(α_B + Σ N_ω,m η̈_m + ζ_n).
        let (ia_g, pa_g) = match (d.node, b.flex) {
            (Some(_), Some(fi)) => {
                let r = ds.r_el;
                let ia = r * ia_g * r.transpose();
                let pa = r * pa_g + ia * ds.zeta_n;
                let fs = &mut ws.flex[fi];
                let cols = &ws.dev_cols[i];
                let nm = fs.nm;
                for m in 0..nm {
                    let icm = ia * cols[m];
                    let mut top = fs.bm[m].fixed_rows_mut::<3>(0);
                    top += icm;
                    fs.pe[m] += cols[m].dot(&pa);
                    for n in 0..=m {
                        fs.c[(n, m)] += cols[n].dot(&icm);
                    }
                }
                (ia, pa)
            }
            _ => (ia_g, pa_g),
        };
        let mut blk = b.ia.fixed_view_mut::<3, 3>(0, 0);
        blk += ia_g;
        let mut top = b.pa.fixed_rows_mut::<3>(0);
        top += pa_g;
    }

    // Pass 2, inward: modal condensation, articulated inertias, eq. (R6)–(R7),
    // (R20)–(R21).
    for j in (0..model.bodies.len()).rev() {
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
        b.u_mat = b.ia * b.s;
        let mut dm = b.s.transpose() * b.u_mat;
        for k in nuj..6 {
            dm[(k, k)] = 1.0;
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
        let pa = b.pa + ia * b.zeta + b.u_mat * (b.d_inv * b.u_vec);
        if let Some(p) = body.parent {
            let x = b.x;
            let xt = x.transpose();
            // On a flexible node, the parent's modal rows and columns too,
            // eq. (R21): M_rη,m += Xᵀ I^a N_m, M_ηη,mn += N_mᵀ I^a N_n,
            // p_η,m += N_m·p^a.
            if let Some(fi) = b.parent_flex {
                let cols = &ws.node_cols[j];
                let fs = &mut ws.flex[fi];
                let nm = fs.nm;
                for m in 0..nm {
                    let icm = ia * cols[m];
                    fs.bm[m] += xt * icm;
                    fs.pe[m] += cols[m].dot(&pa);
                    for n in 0..=m {
                        fs.c[(n, m)] += cols[n].dot(&icm);
                    }
                }
            }
            let ia_p = xt * ia * x;
            let pa_p = xt * pa;
            let pb = &mut ws.bodies[p];
            pb.ia += ia_p;
            pb.pa += pa_p;
        }
    }

    // Pass 3, outward: accelerations, eq. (R9), (R23).
    for (j, body) in model.bodies.iter().enumerate() {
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
        let ud = b.d_inv * (b.u_vec - b.u_mat.transpose() * a1);
        let nuj = body.joint.nu;
        let mut a = a1;
        for k in 0..nuj {
            a += b.s.column(k) * ud[k];
            ws.zdot[body.u_offset + k] = ud[k];
        }
        b.acc = a;
        if let (Some(fi), Some(fb)) = (b.flex, body.flex.as_ref()) {
            // η̈ = M_ηη⁻¹ (Q_η − p_η − M_rηᵀ a), eq. (R23).
            let fs = &ws.flex[fi];
            for m in 0..fs.nm {
                ws.zdot[fb.u_offset + m] = fs.y0[m] - fs.y[m].dot(&a);
            }
        }
    }
    // Devices, eq. (R12)–(R13); required torques of kinematic channels.
    for (i, d) in model.devices.iter().enumerate() {
        let ds = &ws.dev[i];
        let al_b = match (d.node, &model.bodies[d.body].flex) {
            // The node's angular acceleration in its own frame, eq. (R22).
            (Some(_), Some(f)) => {
                let mut al = ang(&ws.bodies[d.body].acc) + ds.zeta_n;
                for (m, c) in ws.dev_cols[i].iter().enumerate() {
                    al += c * ws.zdot[f.u_offset + m];
                }
                ds.r_el.transpose() * al
            }
            _ => ang(&ws.bodies[d.body].acc),
        };
        let a1_g = al_b + ds.zeta_g;
        let gimbal_acc = d.gimbal.is_kinematic().then_some(0.0);
        let gdd = leaf_acceleration(gimbal_acc, ds.uu_g, &ds.u_g_vec, ds.d_g, &a1_g);
        let al_g = a1_g + ds.g * gdd;
        let a1_w = al_g + ds.zeta_w;
        let wheel_acc = d
            .wheel
            .is_kinematic()
            .then(|| wheel_known(d.wheel, inputs.omega_dot_cmd[i]));
        let omd = leaf_acceleration(wheel_acc, ds.uu_w, &ds.u_w_vec, ds.d_w, &a1_w);
        let al_w = a1_w + ds.s * omd;
        ws.zdot[nu + i] = gdd;
        ws.zdot[nu + nd + i] = omd;
        let f_w = ds.i_w * al_w + ds.p_w;
        let f_g = ds.i_g * al_g + ds.p_g + f_w;
        let t = &mut ws.devices[i];
        if d.gimbal.is_kinematic() {
            t.u_g = ds.g.dot(&f_g);
        }
        if d.wheel.is_kinematic() {
            t.u_s = ds.s.dot(&f_w);
        }
    }
    Ok(())
}

/// Adds a flexible body's particle and rotary-inertia terms to its rigid
/// `M`, `p` (`b.ia`, `b.pa`) and fills its modal blocks, eq. (R17)–(R19):
/// with `J_k = [−ρ̃_k  1  ρ_k,η]` the map from `[a; η̈]` to the particle's
/// acceleration and `b_k` its velocity-product part less gravity, the
/// `(6+n_m)` inertia gains `Σ m_k J_kᵀ J_k` and the bias `Σ m_k J_kᵀ b_k`.
fn flexible_body(
    f: &FlexBody,
    fs: &mut FlexScratch,
    b: &mut BodyScratch,
    g_B: &Vector3<f64>,
    eta: &[f64],
    eta_d: &[f64],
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
        let (rho, vel, beta) = point_kinematics(
            f,
            &p.r_PB_B,
            &p.phi,
            p.fs.as_ref(),
            eta,
            eta_d,
            &mut fs.shape,
        );
        let pm = p.mass;
        // Velocity-product acceleration less gravity, eq. (R17).
        let bk = w.cross(&w.cross(&rho)) + w.cross(&vel) * 2.0 + beta - g_B;
        msum += pm;
        s1 += rho * pm;
        jm += (Matrix3::identity() * rho.norm_squared() - rho * rho.transpose()) * pm;
        pn += rho.cross(&bk) * pm;
        pf += bk * pm;
        for m in 0..nm {
            let sh = fs.shape[m];
            fs.bm[m] += join(&rho.cross(&sh), &sh) * pm;
            fs.pe[m] += sh.dot(&bk) * pm;
            for n in 0..=m {
                fs.c[(n, m)] += sh.dot(&fs.shape[n]) * pm;
            }
        }
    }
    // Rotary inertia fixed in B, eq. (R18): h = I_r ω + Σ (IΨ)_m η̇_m.
    // The model's rotary invariants (`FlexBody::rot_*`), which
    // `support::check_supported` has checked against the particles.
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
    // Modal stiffness and damping, eq. (R19).
    for m in 0..nm {
        let mut qm = 0.0;
        for n in 0..nm {
            qm -= f.stiffness[(m, n)] * eta[n] + f.damping[(m, n)] * eta_d[n];
        }
        fs.qe[m] = qm;
    }
}

/// Eliminates a flexible body's modal accelerations from its articulated
/// equations, eq. (R20): `Y = M_ηη⁻¹ M_rηᵀ`, `y0 = M_ηη⁻¹ (Q_η − p_η)`,
/// `I^A ← I^A − M_rη Y`, `p^A ← p^A + M_rη y0`. `Err(m)`: the modal block
/// is not positive definite at pivot `m`.
fn condense(fs: &mut FlexScratch, b: &mut BodyScratch) -> Result<(), usize> {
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

/// Known wheel acceleration of a kinematic wheel channel: `Ω̇_cmd`
/// (prescribed) or 0 (locked).
fn wheel_known(c: Channel, cmd: f64) -> f64 {
    if c == Channel::Prescribed {
        cmd
    } else {
        0.0
    }
}

/// One rotational 1-dof leaf (a rotor on its gimbal, eq. (R11), or a gimbal
/// with its rotor on the node, eq. (R12)) of articulated inertia `ia` and
/// bias `pa` about `axis`, with velocity-product acceleration `zeta`: for a
/// free channel driven by `tau`, `U = I axis`, `D = axis·U`,
/// `u = tau − axis·p`, `Iᵃ = I − U Uᵀ/D`, `pᵃ = p + Iᵃ ζ + U u/D` (stored
/// in `(U, D, u)`); for a kinematic channel of known acceleration `a`,
/// `Iᵃ = I`, `pᵃ = p + I (ζ + axis a)`. `Err` when `D` is not positive.
fn rotational_leaf(
    ia: Matrix3<f64>,
    pa: Vector3<f64>,
    axis: &Vector3<f64>,
    zeta: &Vector3<f64>,
    tau: f64,
    known: Option<f64>,
    (u_vec, d, uu): (&mut Vector3<f64>, &mut f64, &mut f64),
) -> Result<(Matrix3<f64>, Vector3<f64>), ()> {
    if let Some(a) = known {
        return Ok((ia, pa + ia * (zeta + axis * a)));
    }
    *u_vec = ia * axis;
    *d = axis.dot(u_vec);
    if d.is_nan() || *d <= 0.0 {
        return Err(());
    }
    *uu = tau - axis.dot(&pa);
    let i_a = ia - *u_vec * u_vec.transpose() / *d;
    Ok((i_a, pa + i_a * zeta + *u_vec * (*uu / *d)))
}

/// The leaf's acceleration in the outward pass (eq. (R11)–(R12)): the known
/// one of a kinematic channel, else `(u − U·a₁)/D` with `a₁` the leaf's
/// acceleration at zero relative acceleration.
fn leaf_acceleration(
    known: Option<f64>,
    uu: f64,
    u_vec: &Vector3<f64>,
    d: f64,
    a1: &Vector3<f64>,
) -> f64 {
    known.unwrap_or_else(|| (uu - u_vec.dot(a1)) / d)
}

/// State derivative `ẋ = f(x, inputs)` (same layout and signature as
/// `dynamics::derivative`). Allocation-free.
pub fn derivative(
    model: &Model,
    ws: &mut Workspace,
    inputs: &Inputs,
    x: &[f64],
    dx: &mut [f64],
) -> Result<(), DynamicsError> {
    accelerations(model, ws, x, inputs)?;
    let devices = &ws.devices;
    state_derivative(
        model,
        ws.layout,
        x,
        &ws.zdot,
        |i| (devices[i].u_g, devices[i].u_s),
        dx,
    );
    Ok(())
}
