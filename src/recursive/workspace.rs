//! The recursive formulation's preallocated scratch: per body, per flexible
//! body and per device, all in body frames (docs/recursive.md §1–5).

use super::spatial::spatial_inertia;
use super::support::{check_supported, Unsupported};
use crate::flex::body::FlexBody;
use crate::hinge::HingeMotion;
use crate::model::Model;
use crate::system::{MotorTorques, StateLayout};
use nalgebra::{DMatrix, Matrix3, Matrix6, Vector3, Vector6};

/// Per-body scratch, all in the body frame B at the body origin.
#[derive(Debug, Clone, Copy)]
pub(super) struct BodyScratch {
    pub(super) hinge: HingeMotion,
    /// Rigid-body spatial inertia about the origin (constant), eq. (R4).
    pub(super) inertia: Matrix6<f64>,
    pub(super) C_N_B: Matrix3<f64>,
    pub(super) omega: Vector3<f64>,
    /// Parent → body motion transform, eq. (R2).
    pub(super) x: Matrix6<f64>,
    /// Motion subspace, `nu` columns used, eq. (R3).
    pub(super) s: Matrix6<f64>,
    /// Velocity-product acceleration, eq. (R3).
    pub(super) zeta: Vector6<f64>,
    /// Articulated inertia and bias force, eq. (R6).
    pub(super) ia: Matrix6<f64>,
    pub(super) pa: Vector6<f64>,
    /// `U = I^A S`, `D⁻¹` (padded with the identity beyond `nu`), and
    /// `𝑢 = Q − Sᵀ p^A`, eq. (R7).
    pub(super) u_mat: Matrix6<f64>,
    pub(super) d_inv: Matrix6<f64>,
    pub(super) u_vec: Vector6<f64>,
    /// Classical spatial acceleration `[ω̇; a_B]`.
    pub(super) acc: Vector6<f64>,
    /// Spatial velocity `[ω; v_B]` (set where external loads are applied,
    /// `point_loads`).
    pub(super) vel: Vector6<f64>,
    /// Which hinge coordinates are prescribed (hybrid dynamics,
    /// docs/recursive.md §11), and whether any is.
    pub(super) prescribed: [bool; 6],
    pub(super) any_prescribed: bool,
    /// `S` with the prescribed columns zeroed, and the known accelerations
    /// `ü_p` (zero on the free coordinates).
    pub(super) s_free: Matrix6<f64>,
    pub(super) ud_known: Vector6<f64>,
    /// Index into `Workspace::flex` of this body's modal data, if flexible.
    pub(super) flex: Option<usize>,
    /// Index into `Workspace::flex` of the parent's modal data when this
    /// body hangs on a node of a flexible parent (columns in `node_cols`).
    pub(super) parent_flex: Option<usize>,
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
            vel: Vector6::zeros(),
            prescribed: [false; 6],
            any_prescribed: false,
            s_free: Matrix6::zeros(),
            ud_known: Vector6::zeros(),
            flex: None,
            parent_flex: None,
        }
    }
}

/// Modal scratch of one flexible body (eq. (R17)–(R21)), `n_m` modes.
#[derive(Debug, Clone)]
pub(super) struct FlexScratch {
    pub(super) nm: usize,
    /// Rigid–elastic coupling columns `M_rη,m` (6 each), modal inertia
    /// `M_ηη` (upper triangle, overwritten by its Cholesky factor,
    /// `math::cholesky`), modal bias `p_η` and modal forces
    /// `Q_η = −Kη − Dη̇`, eq. (R17)–(R19).
    pub(super) bm: Vec<Vector6<f64>>,
    pub(super) c: DMatrix<f64>,
    pub(super) pe: Vec<f64>,
    pub(super) qe: Vec<f64>,
    /// Rows of `M_ηη⁻¹ M_rηᵀ` and `M_ηη⁻¹ (Q_η − p_η)`, eq. (R20).
    pub(super) y: Vec<Vector6<f64>>,
    pub(super) y0: Vec<f64>,
    /// Per-point scratch: translational and rotational shape columns.
    pub(super) shape: Vec<Vector3<f64>>,
    pub(super) shape_w: Vec<Vector3<f64>>,
}

impl FlexScratch {
    pub(super) fn new(f: &FlexBody) -> FlexScratch {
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
#[derive(Debug, Clone, Copy)]
pub(super) struct DeviceScratch {
    pub(super) g: Vector3<f64>,
    pub(super) s: Vector3<f64>,
    pub(super) i_g: Matrix3<f64>,
    pub(super) i_w: Matrix3<f64>,
    pub(super) p_g: Vector3<f64>,
    pub(super) p_w: Vector3<f64>,
    pub(super) zeta_g: Vector3<f64>,
    pub(super) zeta_w: Vector3<f64>,
    /// Gimbal: `U_G`, `D_G`, `𝑢_G` of its articulated inertia (free channel).
    pub(super) u_g_vec: Vector3<f64>,
    pub(super) d_g: f64,
    pub(super) uu_g: f64,
    /// Rotor: the same for the wheel joint.
    pub(super) u_w_vec: Vector3<f64>,
    pub(super) d_w: f64,
    pub(super) uu_w: f64,
    /// On a flexible node: the node's elastic rotation (node → body) and
    /// the velocity-product part of its angular acceleration (body
    /// components), eq. (R16); the columns `N_ω` are in `Workspace::dev_cols`.
    pub(super) r_el: Matrix3<f64>,
    pub(super) zeta_n: Vector3<f64>,
    /// Angular velocity of the node frame, node components (the body's on
    /// a rigid point).
    pub(super) w_n: Vector3<f64>,
    /// On a flexible node: the node point's position `ρ_n` from the body
    /// origin and its elastic velocity `ρ̇_n` (body components), eq. (R15),
    /// for the device point's motion (eq. (R42)).
    pub(super) rho_n: Vector3<f64>,
    pub(super) v_el: Vector3<f64>,
}

impl Default for DeviceScratch {
    fn default() -> Self {
        let z = Vector3::zeros();
        let m = Matrix3::zeros();
        Self {
            g: z,
            s: z,
            i_g: m,
            i_w: m,
            p_g: z,
            p_w: z,
            zeta_g: z,
            zeta_w: z,
            u_g_vec: z,
            d_g: 0.0,
            uu_g: 0.0,
            u_w_vec: z,
            d_w: 0.0,
            uu_w: 0.0,
            r_el: Matrix3::identity(),
            zeta_n: z,
            w_n: z,
            rho_n: z,
            v_el: z,
        }
    }
}

/// Preallocated scratch space of the recursive formulation for one model.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub layout: StateLayout,
    /// Augmented accelerations `ż = [u̇ | γ̈ | Ω̇]` after [`accelerations`].
    pub zdot: Vec<f64>,
    /// Motor torques per device after [`accelerations`].
    pub devices: Vec<MotorTorques>,
    pub(super) bodies: Vec<BodyScratch>,
    pub(super) dev: Vec<DeviceScratch>,
    /// Fully coupled wheels' leaves (docs/recursive.md §12), per device.
    pub(super) wheel: Vec<super::wheel_leaf::WheelLeaf>,
    pub(super) flex: Vec<FlexScratch>,
    /// Per flexible body (indexed as `flex`): its mass data in invariant
    /// form ([`FlexBody::invariant_form`]: its particles' invariants, eq.
    /// (11.1)–(11.2), and their foreshortening as field points, eq.
    /// (10.17)–(10.18)), through which `modal::flexible_body` sums it
    /// (eq. (R36)–(R38)) instead of over its particles (eq. (R17)–(R18));
    /// `None` for a SID body and where the particle sums are asked for
    /// ([`Workspace::with_particle_sums`]).
    pub(super) mass_form: Vec<Option<FlexBody>>,
    /// Per body on a flexible parent's node: the columns `N_c,m` (child
    /// frame) of the parent's modal rates in its velocity, eq. (R21).
    pub(super) node_cols: Vec<Vec<Vector6<f64>>>,
    /// Per device on a flexible node: `N_ω,m` (body components), eq. (R16).
    pub(super) dev_cols: Vec<Vec<Vector3<f64>>>,
    /// The state with every speed zero, for the impulse solve (eq. (7.4)).
    pub(super) x_still: Vec<f64>,
    /// Power of the external loads at the last solve, eq. (R28).
    pub(super) ext_power: f64,
    /// Time of the next evaluation (profiles of prescribed drives).
    pub t: f64,
    /// The generalized force of each hinge drive, per speed index (eq. (7.7)).
    pub tau_drive: Vec<f64>,
}

impl Workspace {
    /// Scratch space for `model`; `Err` if the recursion cannot run it
    /// (see [`check_supported`]).
    pub fn try_new(model: &Model) -> Result<Workspace, Unsupported> {
        check_supported(model)?;
        let layout = StateLayout::of(model);
        let mut bodies = vec![BodyScratch::default(); model.bodies.len()];
        let mut flex = Vec::new();
        let mut mass_form = Vec::new();
        for (b, body) in bodies.iter_mut().zip(&model.bodies) {
            b.inertia = spatial_inertia(body.mass, &body.r_CB_B, &body.I_C_B);
            for (k, d) in body.joint.drives.iter().enumerate() {
                b.prescribed[k] = d.is_prescribed();
            }
            b.any_prescribed = b.prescribed.iter().any(|&p| p);
            if let Some(f) = &body.flex {
                b.flex = Some(flex.len());
                flex.push(FlexScratch::new(f));
                mass_form.push(f.invariant_form());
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
        // A fully coupled wheel on a node: its node's 6-D columns (eq. (R39)).
        let mut wheel = vec![super::wheel_leaf::WheelLeaf::default(); model.devices.len()];
        for (w, d) in wheel.iter_mut().zip(&model.devices) {
            if let (true, Some(_)) = (d.fully_coupled(), d.node) {
                w.cols = vec![Vector6::zeros(); flex[bodies[d.body].flex.unwrap()].nm];
            }
        }
        Ok(Workspace {
            layout,
            zdot: vec![0.0; layout.nz()],
            devices: vec![MotorTorques::default(); model.devices.len()],
            bodies,
            dev: vec![DeviceScratch::default(); model.devices.len()],
            wheel,
            flex,
            mass_form,
            node_cols,
            dev_cols,
            x_still: vec![0.0; layout.len()],
            ext_power: 0.0,
            t: model.simulation.t_start,
            tau_drive: vec![0.0; layout.nu],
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

    /// Scratch space for `model` that sums every beam and nodal body over
    /// its particles (eq. (R17)–(R18)): the reference of the tests that
    /// the invariant form agrees with the particle sums
    /// (tests/particle_invariants_path.rs).
    ///
    /// # Panics
    /// As [`Workspace::new`].
    pub fn with_particle_sums(model: &Model) -> Workspace {
        let mut ws = Self::new(model);
        ws.mass_form.iter_mut().for_each(|f| *f = None);
        ws
    }

    /// Whether flexible body `j`'s mass terms are summed from its
    /// invariant form rather than from its particles.
    pub fn uses_invariant_form(&self, j: usize) -> bool {
        self.bodies[j]
            .flex
            .is_some_and(|fi| self.mass_form[fi].is_some())
    }
}
