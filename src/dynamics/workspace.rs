//! Preallocated scratch space for one model: every algorithm writes here, so
//! that nothing is allocated once a simulation is set up.

use crate::flex::body::FlexBody;
use crate::hinge::HingeMotion;
use crate::math::rotation::Quat;
use crate::model::Model;
use crate::system::StateLayout;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Pose, velocity and velocity-product ("bias") acceleration of one body,
/// all in the inertial frame N (docs/derivation.md §4).
#[derive(Debug, Clone, Copy)]
pub struct BodyKinematics {
    pub q_N_B: Quat,
    pub C_N_B: Matrix3<f64>,
    /// Body origin.
    pub r_BN_N: Vector3<f64>,
    pub v_BN_N: Vector3<f64>,
    pub omega_BN_N: Vector3<f64>,
    /// Acceleration of the body origin and angular acceleration at `u̇ = 0`.
    pub a_bias_B_N: Vector3<f64>,
    pub alpha_bias_B_N: Vector3<f64>,
    /// Centre of mass.
    pub r_CN_N: Vector3<f64>,
    pub v_CN_N: Vector3<f64>,
    pub a_bias_C_N: Vector3<f64>,
    /// Inertia about the centre of mass in N.
    pub I_C_N: Matrix3<f64>,
    /// `I_C_N` plus the rotational inertia `J` of the devices on the body.
    pub I_rot_N: Matrix3<f64>,
    /// Sum of the devices' momentum rates at zero accelerations, eq. (5.4).
    pub hdot_devices_N: Vector3<f64>,
    pub hinge: HingeMotion,
}

impl Default for BodyKinematics {
    fn default() -> Self {
        let z = Vector3::zeros();
        Self {
            q_N_B: [1.0, 0.0, 0.0, 0.0],
            C_N_B: Matrix3::identity(),
            r_BN_N: z,
            v_BN_N: z,
            omega_BN_N: z,
            a_bias_B_N: z,
            alpha_bias_B_N: z,
            r_CN_N: z,
            v_CN_N: z,
            a_bias_C_N: z,
            I_C_N: Matrix3::zeros(),
            I_rot_N: Matrix3::zeros(),
            hdot_devices_N: z,
            hinge: HingeMotion::default(),
        }
    }
}

/// Axes, momentum and velocity-product terms of one VSCMG (eq. (5.1)–(5.5)).
#[derive(Debug, Clone, Copy)]
pub struct DeviceKinematics {
    pub g_N: Vector3<f64>,
    pub s_N: Vector3<f64>,
    pub t_N: Vector3<f64>,
    /// `J = J_s ŝŝᵀ + J_t t̂t̂ᵀ + J_g ĝĝᵀ` in N.
    pub J_N: Matrix3<f64>,
    /// Angular momentum about the device's centre of mass, eq. (6.2).
    pub h_N: Vector3<f64>,
    /// `ḣ` at zero accelerations, eq. (5.4).
    pub hdot_bias_N: Vector3<f64>,
    /// `ŝ·ḣ_W` at zero accelerations, eq. (5.5).
    pub wheel_bias: f64,
    /// Motor torques applied (torque, servo) or required (prescribed, locked).
    pub u_g: f64,
    pub u_s: f64,
    /// A fully coupled wheel (docs/derivation.md §14.2), zero otherwise:
    /// the device point's offset from its body's origin (rigid point), the
    /// wheel's centre of mass from the device point `r = d w2`, its angular
    /// velocity `ω_W`, its product of inertia `ΔI = U_d (w1w3ᵀ + w3w1ᵀ)`,
    /// and the accelerations at zero `ż` of its centre of mass and of its
    /// angular velocity (eq. (14.8)–(14.9)).
    pub rho_N: Vector3<f64>,
    pub wheel_r_N: Vector3<f64>,
    pub wheel_omega_N: Vector3<f64>,
    pub wheel_di_N: Matrix3<f64>,
    pub wheel_a_bias_N: Vector3<f64>,
    pub wheel_alpha_bias_N: Vector3<f64>,
}

impl Default for DeviceKinematics {
    fn default() -> Self {
        let z = Vector3::zeros();
        Self {
            g_N: z,
            s_N: z,
            t_N: z,
            J_N: Matrix3::zeros(),
            h_N: z,
            hdot_bias_N: z,
            wheel_bias: 0.0,
            u_g: 0.0,
            u_s: 0.0,
            rho_N: z,
            wheel_r_N: z,
            wheel_omega_N: z,
            wheel_di_N: Matrix3::zeros(),
            wheel_a_bias_N: z,
            wheel_alpha_bias_N: z,
        }
    }
}

/// Pose, velocity and bias accelerations of a node of a flexible body,
/// including its elastic displacement and rotation (eq. (10.2)).
#[derive(Debug, Clone, Copy)]
pub struct NodeKinematics {
    pub q_N_n: Quat,
    pub C_N_n: Matrix3<f64>,
    pub r_nN_N: Vector3<f64>,
    pub v_nN_N: Vector3<f64>,
    pub omega_nN_N: Vector3<f64>,
    pub a_bias_n_N: Vector3<f64>,
    pub alpha_bias_n_N: Vector3<f64>,
}

impl Default for NodeKinematics {
    fn default() -> Self {
        let z = Vector3::zeros();
        Self {
            q_N_n: [1.0, 0.0, 0.0, 0.0],
            C_N_n: Matrix3::identity(),
            r_nN_N: z,
            v_nN_N: z,
            omega_nN_N: z,
            a_bias_n_N: z,
            alpha_bias_n_N: z,
        }
    }
}

/// Scratch space of one model.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub layout: StateLayout,
    pub bodies: Vec<BodyKinematics>,
    pub devices: Vec<DeviceKinematics>,
    /// Partial angular velocities `∂ω_j/∂u_k` (N), body-major: `[j * nu + k]`.
    pub w: Vec<Vector3<f64>>,
    /// Partial velocities of the body origins.
    pub v: Vec<Vector3<f64>>,
    /// Partial velocities of the centres of mass.
    pub vc: Vec<Vector3<f64>>,
    /// Scratch columns of length `nu`.
    pub col: Vec<Vector3<f64>>,
    pub col2: Vec<Vector3<f64>>,
    /// Augmented mass matrix over `z = [u | γ̇ | Ω]`, eq. (6.2).
    pub mz: DMatrix<f64>,
    /// Generalized forces over `z` at zero accelerations: velocity terms,
    /// gravity, springs, dampers, actuators, loads and motor torques, eq. (6.3).
    pub qz: Vec<f64>,
    /// Augmented accelerations `ż`.
    pub zdot: Vec<f64>,
    /// Indices of `z` solved for (the free and servo hinge speeds, driven
    /// gimbals and wheels).
    pub free: Vec<usize>,
    /// Indices of `z` whose acceleration is known (prescribed hinge speeds,
    /// prescribed or locked channels).
    pub kinematic: Vec<usize>,
    /// The speeds of the dense solve, eq. (7.6): the hinge speeds solved
    /// for, ascending (`0..nu` without prescribed hinge drives), then the
    /// driven channels of fully coupled wheels (eq. (14.10)).
    pub hinge_free: Vec<usize>,
    /// The prescribed hinge speeds: `(speed index, body, coordinate)`.
    pub hinge_prescribed: Vec<(usize, usize, usize)>,
    /// Time of the next evaluation (profiles of prescribed drives).
    pub t: f64,
    /// The generalized force each hinge drive applies, per speed index:
    /// the input, the servo's output, or the force a prescribed coordinate
    /// requires (eq. (7.7)).
    pub tau_drive: Vec<f64>,
    /// Nodes whose kinematics are needed (children's hinges, VSCMGs):
    /// `(body, node)`, and per body the slot of each node (`usize::MAX`: none).
    pub node_slots: Vec<(usize, usize)>,
    pub body_node_slot: Vec<Vec<usize>>,
    pub nodes: Vec<NodeKinematics>,
    /// Speeds moving each node slot: its body's support and modal rates.
    pub node_support: Vec<Vec<usize>>,
    /// Partial angular and linear velocities of node slots, `[slot * nu + k]`.
    pub nw: Vec<Vector3<f64>>,
    pub nv: Vec<Vector3<f64>>,
    /// Per body: its support plus its own modal rates (flexible bodies).
    pub flex_support: Vec<Vec<usize>>,
    /// Per-mode scratch of the flexible sums (eq. (10.7)), sized by the
    /// largest number of modes of a body.
    pub modal_a: Vec<Vector3<f64>>,
    pub modal_b: Vec<Vector3<f64>>,
    pub modal_shape: Vec<Vector3<f64>>,
    pub modal_q: Vec<f64>,
    pub modal_mm: Vec<f64>,
    /// Cholesky factor of the reduced free-hinge-speed mass matrix
    /// (eq. (7.1), (7.6)).
    pub chol: DMatrix<f64>,
    /// Right-hand side, then solution, of the reduced system (length `nz`;
    /// the first `hinge_free.len()` entries are used).
    pub rhs: Vec<f64>,
    /// Scratch of `solve_free`: a device channel's column of `M` on the
    /// free hinge speeds (length `nu`).
    pub channel_column: Vec<f64>,
    /// Power of the external loads at the last assembly, eq. (13.5).
    pub ext_power: f64,
    /// Per body: a beam or nodal body in invariant form
    /// ([`FlexBody::invariant_form`]: the invariants of its particles, eq.
    /// (11.1)–(11.2), and, when it is stiffened, their foreshortening as
    /// field points, eq. (10.17)–(10.18)), through which its mass terms
    /// are assembled (`flexible::add_flexible_terms`), O(n_m²) instead of
    /// O(particles · n_m²); `None` for rigid and SID bodies (and where the
    /// particle sums are asked for, [`Workspace::with_particle_sums`]).
    pub invariant_form: Vec<Option<Box<FlexBody>>>,
    /// The dedicated derivative of one rigid body with VSCMGs
    /// (`cluster.rs`, docs/derivation.md §15) when the model is one.
    pub cluster: Option<Box<super::cluster::RigidCluster>>,
}

impl Workspace {
    pub fn new(model: &Model) -> Workspace {
        let layout = StateLayout::of(model);
        let nu = model.nu;
        let nb = model.bodies.len();
        let nd = model.devices.len();
        let nz = layout.nz();
        // Node slots: parents' nodes of children, device and load nodes.
        let mut node_slots: Vec<(usize, usize)> = Vec::new();
        let mut body_node_slot: Vec<Vec<usize>> = model
            .bodies
            .iter()
            .map(|b| vec![usize::MAX; b.flex.as_ref().map_or(0, |f| f.nodes.len())])
            .collect();
        let mut need = |bj: usize, k: usize, slots: &mut Vec<(usize, usize)>| {
            if body_node_slot[bj][k] == usize::MAX {
                body_node_slot[bj][k] = slots.len();
                slots.push((bj, k));
            }
        };
        for b in &model.bodies {
            if let (Some(p), Some(k)) = (b.parent, b.joint.parent_node) {
                need(p, k, &mut node_slots);
            }
        }
        for d in &model.devices {
            if let Some(k) = d.node {
                need(d.body, k, &mut node_slots);
            }
        }
        for (j, b) in model.bodies.iter().enumerate() {
            for l in &b.loads {
                if let crate::model::LoadSite::Node(k) = l.site {
                    need(j, k, &mut node_slots);
                }
            }
        }
        let flex_support: Vec<Vec<usize>> = model
            .bodies
            .iter()
            .map(|b| match &b.flex {
                Some(f) => {
                    let mut s = b.support.clone();
                    s.extend(f.u_offset..f.u_offset + f.n_modes);
                    s
                }
                None => Vec::new(),
            })
            .collect();
        let node_support: Vec<Vec<usize>> = node_slots
            .iter()
            .map(|&(bj, _)| flex_support[bj].clone())
            .collect();
        let ns = node_slots.len();
        let max_nm = model
            .bodies
            .iter()
            .map(|b| b.flex.as_ref().map_or(0, |f| f.n_modes))
            .max()
            .unwrap_or(0);
        let hinge_prescribed: Vec<(usize, usize, usize)> = model
            .bodies
            .iter()
            .enumerate()
            .flat_map(|(j, b)| {
                (0..b.joint.nu)
                    .filter(move |&k| b.joint.drives[k].is_prescribed())
                    .map(move |k| (b.u_offset + k, j, k))
            })
            .collect();
        let mut kinematic: Vec<usize> = hinge_prescribed.iter().map(|p| p.0).collect();
        let mut hinge_free: Vec<usize> = (0..nu).filter(|a| !kinematic.contains(a)).collect();
        // A fully coupled wheel couples its gimbal and wheel rows (𝓜_γΩ ≠ 0,
        // eq. (14.10)): its driven channels join the dense solve.
        for (i, d) in model.devices.iter().enumerate() {
            if d.fully_coupled() {
                if !d.gimbal.is_kinematic() {
                    hinge_free.push(nu + i);
                }
                if !d.wheel.is_kinematic() {
                    hinge_free.push(nu + nd + i);
                }
            }
        }
        let mut free = hinge_free.clone();
        for (i, d) in model.devices.iter().enumerate() {
            if d.gimbal.is_kinematic() {
                kinematic.push(nu + i);
            } else if !d.fully_coupled() {
                free.push(nu + i);
            }
        }
        for (i, d) in model.devices.iter().enumerate() {
            if d.wheel.is_kinematic() {
                kinematic.push(nu + nd + i);
            } else if !d.fully_coupled() {
                free.push(nu + nd + i);
            }
        }
        Workspace {
            layout,
            bodies: vec![BodyKinematics::default(); nb],
            devices: vec![DeviceKinematics::default(); nd],
            w: vec![Vector3::zeros(); nb * nu],
            v: vec![Vector3::zeros(); nb * nu],
            vc: vec![Vector3::zeros(); nb * nu],
            col: vec![Vector3::zeros(); nu],
            col2: vec![Vector3::zeros(); nu],
            mz: DMatrix::zeros(nz, nz),
            qz: vec![0.0; nz],
            zdot: vec![0.0; nz],
            free,
            kinematic,
            t: model.simulation.t_start,
            tau_drive: vec![0.0; nu],
            chol: DMatrix::zeros(hinge_free.len(), hinge_free.len()),
            hinge_free,
            hinge_prescribed,
            nodes: vec![NodeKinematics::default(); ns],
            modal_a: vec![Vector3::zeros(); max_nm],
            modal_b: vec![Vector3::zeros(); max_nm],
            modal_shape: vec![Vector3::zeros(); max_nm],
            modal_q: vec![0.0; max_nm],
            modal_mm: vec![0.0; max_nm * max_nm],
            nw: vec![Vector3::zeros(); ns * nu],
            nv: vec![Vector3::zeros(); ns * nu],
            node_slots,
            body_node_slot,
            node_support,
            flex_support,
            rhs: vec![0.0; nz],
            channel_column: vec![0.0; nz],
            ext_power: 0.0,
            invariant_form: model
                .bodies
                .iter()
                .map(|b| {
                    b.flex
                        .as_ref()
                        .and_then(FlexBody::invariant_form)
                        .map(Box::new)
                })
                .collect(),
            cluster: super::cluster::RigidCluster::try_new(model).map(Box::new),
        }
    }

    /// A workspace that always takes the general path (assembly of `𝓜`
    /// and the reduced Cholesky solve, §7), even for a rigid cluster: the
    /// reference of `tests/rigid_cluster.rs`.
    pub fn general(model: &Model) -> Workspace {
        let mut ws = Workspace::new(model);
        ws.cluster = None;
        ws
    }

    /// Whether evaluations take the rigid cluster's path (§15).
    pub fn uses_cluster(&self) -> bool {
        self.cluster.is_some()
    }

    /// A workspace that assembles every beam and nodal body from its
    /// particles (eq. (10.7), (10.10)–(10.11)): the reference of the tests
    /// that the invariants path agrees with the particle sums
    /// (tests/particle_invariants_path.rs).
    pub fn with_particle_sums(model: &Model) -> Workspace {
        let mut ws = Workspace::new(model);
        ws.invariant_form.iter_mut().for_each(|p| *p = None);
        ws
    }

    /// Whether body `j`'s mass terms are assembled from its invariant
    /// form rather than from its particles.
    pub fn uses_invariant_form(&self, j: usize) -> bool {
        self.invariant_form[j].is_some()
    }
}
