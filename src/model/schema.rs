//! The model file format: one serde schema read from TOML or JSON.
//!
//! Every field is documented in `docs/model-format.md`. Unknown fields are
//! rejected (`deny_unknown_fields`) so that a misspelt key is an error, not a
//! silently ignored default.

use serde::{Deserialize, Serialize};

/// Declares an enum of the model file whose variants are spelt by one word
/// each: the word is the variant's serde name, what [`name`] returns and
/// what `Display` prints, so the file, `gyroflex check`, error messages and
/// the FMU's descriptions cannot spell a variant two ways. `ALL` lists the
/// variants (for tests and messages).
///
/// [`name`]: Method::name
macro_rules! file_words {
    (
        $(#[$meta:meta])*
        pub enum $enum:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $word:literal, )+
        }
    ) => {
        $(#[$meta])*
        pub enum $enum {
            $( $(#[$vmeta])* #[serde(rename = $word)] $variant, )+
        }

        impl $enum {
            /// Every variant, in declaration order.
            pub const ALL: &'static [$enum] = &[$($enum::$variant),+];

            /// The model file's word for this variant.
            pub fn name(self) -> &'static str {
                match self {
                    $($enum::$variant => $word,)+
                }
            }
        }

        impl std::fmt::Display for $enum {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

/// Root of a model file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Model name; also the FMU's `modelName`.
    pub name: String,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub simulation: SimulationSpec,
    #[serde(default)]
    pub solver: SolverSpec,
    /// Uniform gravitational acceleration, inertial frame [m/s^2].
    #[serde(default)]
    pub gravity: [f64; 3],
    #[serde(default, rename = "body")]
    pub bodies: Vec<BodySpec>,
    #[serde(default, rename = "vscmg")]
    pub vscmgs: Vec<VscmgSpec>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    #[serde(default)]
    pub t_start: f64,
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    #[serde(default = "default_dt_out")]
    pub dt_out: f64,
}

fn default_t_end() -> f64 {
    10.0
}
fn default_dt_out() -> f64 {
    0.01
}

impl Default for SimulationSpec {
    fn default() -> Self {
        Self {
            t_start: 0.0,
            t_end: default_t_end(),
            dt_out: default_dt_out(),
        }
    }
}

file_words! {
    /// Integration method.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum Method {
        /// Classical fixed-step Runge–Kutta of order 4.
        Rk4 = "rk4",
        /// Adaptive Dormand–Prince 5(4).
        Dopri5 = "dopri5",
        /// Adaptive Dormand–Prince 8(5,3).
        Dop853 = "dop853",
    }
}

impl Method {
    /// Whether the step adapts to `rtol`/`atol` (DOPRI5, DOP853) rather
    /// than being fixed (RK4).
    pub fn is_adaptive(self) -> bool {
        self != Method::Rk4
    }
}

file_words! {
    /// Which formulation of the dynamics the integrator calls.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
    pub enum Formulation {
        /// The global-matrix engine (`crate::dynamics`); handles every model.
        Global = "global",
        /// The recursive O(n) articulated-body algorithm (`crate::recursive`);
        /// rigid and flexible bodies given by particles (not SID invariants).
        Recursive = "recursive",
        /// Recursive when it supports the model and the model has at least 16
        /// bodies or a flexible body (the measured crossovers), else global.
        #[default]
        Auto = "auto",
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    #[serde(default = "default_method")]
    pub method: Method,
    /// RK4: the fixed step [s]. DOPRI5, DOP853: the first trial step [s].
    #[serde(default = "default_step")]
    pub step: f64,
    /// DOPRI5/DOP853 relative tolerance.
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// DOPRI5/DOP853 absolute tolerance.
    #[serde(default = "default_atol")]
    pub atol: f64,
    /// DOPRI5/DOP853 largest internal step [s].
    #[serde(default = "default_max_step")]
    pub max_step: f64,
    /// DOPRI5/DOP853: smallest step before the integrator gives up [s].
    #[serde(default = "default_min_step")]
    pub min_step: f64,
    /// Formulation of the dynamics the integrator uses.
    #[serde(default)]
    pub formulation: Formulation,
}

fn default_method() -> Method {
    Method::Rk4
}
fn default_step() -> f64 {
    1e-3
}
fn default_rtol() -> f64 {
    1e-8
}
fn default_atol() -> f64 {
    1e-10
}
fn default_max_step() -> f64 {
    0.1
}
fn default_min_step() -> f64 {
    1e-12
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            method: default_method(),
            step: default_step(),
            rtol: default_rtol(),
            atol: default_atol(),
            max_step: default_max_step(),
            min_step: default_min_step(),
            formulation: Formulation::default(),
        }
    }
}

/// A body and its inboard hinge.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    pub name: String,
    /// Name of the inboard body, or `"ground"` for the inertial frame.
    pub parent: String,
    /// Mass [kg] (without the VSCMGs mounted on it; they are added).
    pub mass: f64,
    /// Centre of mass in the body frame [m].
    #[serde(default)]
    pub com: [f64; 3],
    /// Principal-axis-aligned diagonal `[Ixx, Iyy, Izz]` of the inertia
    /// tensor about the centre of mass, body frame [kg m^2].
    pub inertia: [f64; 3],
    /// Off-diagonal tensor entries `[Ixy, Ixz, Iyz]` (the tensor's elements,
    /// i.e. `Ixy = -∫ x y dm`) [kg m^2].
    #[serde(default)]
    pub inertia_products: [f64; 3],
    /// Whether `<body>.F_ext[i]` and `<body>.T_ext[i]` inputs exist.
    #[serde(default = "default_true")]
    pub external_load: bool,
    pub joint: JointSpec,
    /// Modal data making the body flexible (docs/conventions.md §6); rigid without.
    #[serde(default)]
    pub flex: Option<FlexSpec>,
    /// Points where an input force and torque act (docs/model-format.md
    /// "Loads"): inputs `<body>.<name>.F[i]`, `<body>.<name>.T[i]`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub loads: Vec<LoadSpec>,
}

file_words! {
    /// The frame a point load's components are given in.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
    pub enum LoadFrame {
        /// Fixed in the body (a flexible body's node frame, deformed with it).
        #[default]
        Body = "body",
        /// Fixed in the inertial frame N.
        Inertial = "inertial",
    }
}

/// One load point of a body: a node of a flexible body, or a point of a
/// rigid body given by its position in the body frame.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// Name of the point in the variable names `<body>.<name>.F[i]`.
    pub name: String,
    /// Node of a flexible body the load acts at (its deformed position).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub node: Option<String>,
    /// Point of a rigid body, body frame [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub position: Option<[f64; 3]>,
    /// Frame of the input components: `"body"` (default) or `"inertial"`.
    #[serde(default)]
    pub frame: LoadFrame,
}

/// Flexible-body data: a generated beam or lumped nodal data.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FlexSpec {
    /// A uniform beam clamped at its root, turned into modal data by the
    /// built-in finite-element model.
    #[serde(default)]
    pub beam: Option<BeamFileSpec>,
    /// Lumped nodal data, inline.
    #[serde(default)]
    pub nodal: Option<NodalSpec>,
    /// Lumped nodal data in a JSON file, relative to the model file.
    #[serde(default)]
    pub nodal_file: Option<String>,
    /// Precomputed modal invariants (SID form), inline.
    #[serde(default)]
    pub sid: Option<SidSpec>,
    /// Precomputed modal invariants in a JSON file, relative to the model
    /// file.
    #[serde(default)]
    pub sid_file: Option<String>,
    /// Modal damping ratio: one value for every mode, or one per mode.
    #[serde(default)]
    pub damping_ratio: Option<Vec<f64>>,
    /// Geometric (centrifugal) stiffening; default on for beams.
    #[serde(default)]
    pub geometric_stiffening: Option<bool>,
    /// Nodes whose elastic displacement and rotation are outputs.
    #[serde(default)]
    pub sensors: Vec<String>,
    /// Initial modal coordinates and rates.
    #[serde(default)]
    pub eta0: Option<Vec<f64>>,
    #[serde(default)]
    pub eta_dot0: Option<Vec<f64>>,
}

/// A uniform beam (Euler–Bernoulli bending in two planes, axial, torsion).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BeamFileSpec {
    /// Length [m].
    pub length: f64,
    /// Bending stiffness about the beam's local y and z axes [N m^2].
    #[serde(rename = "EI_y")]
    pub ei_y: f64,
    #[serde(rename = "EI_z")]
    pub ei_z: f64,
    /// Axial stiffness [N].
    #[serde(rename = "EA")]
    pub ea: f64,
    /// Torsional stiffness [N m^2].
    #[serde(rename = "GJ")]
    pub gj: f64,
    /// Mass per length [kg/m].
    pub mass_per_length: f64,
    /// Torsional rotary inertia per length [kg m].
    #[serde(default)]
    pub polar_inertia_per_length: f64,
    /// Number of finite elements.
    #[serde(default = "default_elements")]
    pub elements: usize,
    /// Number of modes kept.
    #[serde(default = "default_modes")]
    pub modes: usize,
    /// Root (clamped) point in the body frame [m].
    #[serde(default)]
    pub origin: [f64; 3],
    /// Beam direction in the body frame (unit).
    #[serde(default = "default_beam_axis")]
    pub axis: [f64; 3],
    /// Local y direction in the body frame (unit, ⟂ axis).
    #[serde(default = "default_beam_y")]
    pub y_axis: [f64; 3],
    /// Point masses and rotary inertias on the beam axis, part of the beam
    /// (in its finite-element model before the modal reduction).
    #[serde(default)]
    pub point_masses: Vec<BeamPointMassSpec>,
    /// The mode families kept (default: all four); the others are rigid.
    #[serde(default)]
    pub families: Option<Vec<BeamFamily>>,
    /// Whether the masses of the devices and child bodies mounted on the
    /// beam's nodes are in its finite-element model for the modal
    /// reduction (default `false`: the modes are those of the beam with its
    /// own point masses).
    #[serde(default)]
    pub include_mounted: bool,
}

/// A mass on a beam's axis.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BeamPointMassSpec {
    /// Distance from the root along the axis [m], `0 < position ≤ length`.
    pub position: f64,
    /// Mass [kg].
    pub mass: f64,
    /// Rotary inertia about the point in the beam's local axes (x along
    /// the beam, y = `y_axis`, z = x × y) [kg m^2].
    #[serde(default)]
    pub inertia: [f64; 3],
}

file_words! {
    /// Families of a beam's clamped modes (docs/beam.md §4).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum BeamFamily {
        /// Stretching along the axis.
        Axial = "axial",
        /// Twist about the axis.
        Torsion = "torsion",
        /// Bending in the local x–y plane (deflection along y, `EI_z`).
        BendingXY = "bending_xy",
        /// Bending in the local x–z plane (deflection along z, `EI_y`).
        BendingXZ = "bending_xz",
    }
}

fn default_elements() -> usize {
    20
}
fn default_modes() -> usize {
    4
}
fn default_beam_axis() -> [f64; 3] {
    [1.0, 0.0, 0.0]
}
fn default_beam_y() -> [f64; 3] {
    [0.0, 1.0, 0.0]
}

/// Lumped nodal modal data (node masses and rotary inertias, mode shapes).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NodalSpec {
    pub nodes: Vec<NodeSpec>,
    pub modes: Vec<ModeSpec>,
    /// Geometric stiffness per unit load, for `geometric_stiffening`
    /// (docs/model-format.md, docs/derivation.md eq. (10.14)–(10.18)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometric_stiffness: Option<GeometricStiffnessSpec>,
    /// Pre-stress (SID `ksigma`, docs/derivation.md eq. (10.35)–(10.37)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ksigma: Option<PrestressSpec>,
}

file_words! {
    /// The layout of a body's geometric stiffness per unit load
    /// (docs/model-format.md "Geometric stiffness per unit load").
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum StiffnessLayout {
        /// The 12 load cases `translation`, `linear` (eq. (10.16)).
        Gyroflex = "gyroflex",
        /// SID's `Ct1`, `Cr1`, `Oe1` (eq. (10.30)), geometric parts only.
        Sid = "sid",
    }
}

/// The geometric stiffness (projected on the modes, n×n, symmetric) of the
/// stress state of 12 static load cases of the body clamped at its origin,
/// per unit load: body forces per unit mass `b = e_i` (`translation[i]`,
/// per m/s²) and `b = p_j e_i` (`linear[i][j]`, per 1/s²), body axes
/// (docs/derivation.md eq. (10.15)); or, with `layout = "sid"`, the same
/// in the layout of SID's modal rows, `Ct1`, `Cr1`, `Oe1` (eq. (10.30)).
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometricStiffnessSpec {
    /// `"gyroflex"` (the default: `translation`, `linear`) or `"sid"`
    /// (`Ct1`, `Cr1`, `Oe1`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub layout: Option<StiffnessLayout>,
    /// `[K_x, K_y, K_z]`, each n×n (rows).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub translation: Vec<Vec<Vec<f64>>>,
    /// `[[K_xx, K_xy, K_xz], [K_yx, …], [K_zx, …]]`: `linear[i][j]` for
    /// the field `b = p_j e_i`, each n×n (rows).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub linear: Vec<Vec<Vec<Vec<f64>>>>,
    /// SID `Ct.M1`, geometric part: per unit acceleration `a_x, a_y, a_z`
    /// of the body frame, each n×n (`Ct1[i][m][n]` = SID `Ct.M1(m, i, n)`).
    #[serde(rename = "Ct1", default, skip_serializing_if = "Vec::is_empty")]
    pub ct1: Vec<Vec<Vec<f64>>>,
    /// SID `Cr.M1`, geometric part: per unit angular acceleration
    /// `α_x, α_y, α_z`, each n×n.
    #[serde(rename = "Cr1", default, skip_serializing_if = "Vec::is_empty")]
    pub cr1: Vec<Vec<Vec<f64>>>,
    /// SID `Oe.M1`, geometric part: per unit centrifugal product
    /// `ω_x², ω_y², ω_z², ω_xω_y, ω_yω_z, ω_xω_z`, each n×n.
    #[serde(rename = "Oe1", default, skip_serializing_if = "Vec::is_empty")]
    pub oe1: Vec<Vec<Vec<f64>>>,
}

/// Pre-stress of a body in its reference state (SID `ksigma`): the modal
/// force `k_σ0` of the reference stresses and its geometric stiffness
/// `K_σ1` (docs/derivation.md eq. (10.35)–(10.37)); each default zero.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PrestressSpec {
    /// `k_σ0`, one value per mode (SID `ksigma.M0`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m0: Option<Vec<f64>>,
    /// `K_σ1`, n×n symmetric (SID `ksigma.M1`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m1: Option<Vec<Vec<f64>>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    pub name: String,
    /// Undeformed position in the body frame [m].
    pub position: [f64; 3],
    /// Lumped mass [kg].
    #[serde(default)]
    pub mass: f64,
    /// Rotary inertia diagonal about the node, body axes [kg m^2].
    #[serde(default)]
    pub inertia: [f64; 3],
    /// Rotary inertia products `[Ixy, Ixz, Iyz]` [kg m^2].
    #[serde(default)]
    pub inertia_products: [f64; 3],
    /// Second-order displacement `[𝒢_x, 𝒢_y, 𝒢_z]` of the node (each n×n,
    /// symmetric; docs/derivation.md eq. (10.20)): the node moves by
    /// `½ ηᵀ𝒢_iη` along `e_i` when the body is stiffened, so loads
    /// transmitted there stiffen it (docs/model-format.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_order: Option<Vec<Vec<Vec<f64>>>>,
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ModeSpec {
    /// Natural frequency [Hz] (modal stiffness = (2πf)² × modal mass)...
    #[serde(default)]
    pub frequency: Option<f64>,
    /// ... or the modal stiffness directly.
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// Translation shape at every node, body frame (one `[x, y, z]` per node).
    pub phi: Vec<[f64; 3]>,
    /// Small-rotation shape at every node (default zero).
    #[serde(default)]
    pub psi: Option<Vec<[f64; 3]>>,
}

/// Precomputed modal invariants of a flexible body (Standard Input Data
/// style, docs/model-format.md and docs/derivation.md §11): mass integrals
/// to second order in the modal coordinates, body axes, about the body
/// origin, and the attachment nodes.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SidSpec {
    /// `m = ∫ dm` [kg] (SID `m`).
    pub mass: f64,
    /// `∫ p dm` [kg m] (SID `mc0`).
    pub first_moment: [f64; 3],
    /// Inertia tensor about the body origin, rotary inertia included,
    /// `∫ (|p|² 1 − p pᵀ) dm + Σ I_k` (3×3, rows) [kg m^2] (SID `I0`).
    pub inertia: [[f64; 3]; 3],
    /// Per mode: `∫ Φ_m dm` (SID `Ct0`).
    pub shape_integral: Vec<[f64; 3]>,
    /// Per mode: `∫ p Φ_mᵀ dm` (3×3, rows) (SID `I1`, `Cr0`, `Gr0`).
    pub position_shape_integral: Vec<[[f64; 3]; 3]>,
    /// Per pair of modes `[m][n]`: `∫ Φ_m Φ_nᵀ dm` (3×3, rows) (SID `I2`,
    /// `Ct1`, `Cr1`, `Ge0`; its trace is the modal mass `Me0`).
    pub shape_product_integral: Vec<Vec<[[f64; 3]; 3]>>,
    /// `Σ I_k`, the part of `inertia` that is the particles' rotary inertia
    /// (3×3, rows; default zero). Only the validation uses it: without it
    /// the mass distribution's `∫ p pᵀ dm` is not known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotary_inertia: Option<[[f64; 3]; 3]>,
    /// Per mode: `Σ I_k Ψ_k,m` of the rotary inertias (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotary_shape_integral: Option<Vec<[f64; 3]>>,
    /// `[m][n]`: `Σ Ψ_k,mᵀ I_k Ψ_k,n` (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rotary_shape_product_integral: Option<Vec<Vec<f64>>>,
    /// Modal stiffness matrix (n×n, symmetric) (SID `Ke0`)...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal_stiffness: Option<Vec<Vec<f64>>>,
    /// ... or natural frequencies [Hz] (`K = diag((2πf)² M_mm)`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequencies: Option<Vec<f64>>,
    /// Geometric stiffness per unit load (SID `ksigma`-like: one stiffness
    /// per load case), for `geometric_stiffening` (docs/model-format.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub geometric_stiffness: Option<GeometricStiffnessSpec>,
    /// Pre-stress (SID `ksigma`, docs/derivation.md eq. (10.35)–(10.37)).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ksigma: Option<PrestressSpec>,
    /// The axis along which nodes with a `foreshortening` matrix shorten
    /// (a beam's axis, docs/derivation.md eq. (10.9)); body frame, unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foreshortening_axis: Option<[f64; 3]>,
    /// Attachment and sensor nodes (SID `frame`s).
    pub nodes: Vec<SidNodeSpec>,
}

/// A node of a SID body: position and the mode shapes there.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SidNodeSpec {
    pub name: String,
    /// Undeformed position in the body frame [m].
    pub position: [f64; 3],
    /// Translation shape per mode, body frame.
    pub phi: Vec<[f64; 3]>,
    /// Small-rotation shape per mode (default zero).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub psi: Option<Vec<[f64; 3]>>,
    /// Foreshortening matrix `G` of the node (n×n, symmetric, eq. (10.9)):
    /// the node moves by `−½ (ηᵀGη) x̂` along `foreshortening_axis` when
    /// the body is stiffened, so loads transmitted there stiffen it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub foreshortening: Option<Vec<Vec<f64>>>,
    /// Second-order displacement `[𝒢_x, 𝒢_y, 𝒢_z]` of the node (each n×n,
    /// symmetric; eq. (10.20), SID's `phi` Taylor term of order 1): the
    /// node moves by `½ ηᵀ𝒢_iη` along `e_i` when the body is stiffened.
    /// Not together with `foreshortening`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub second_order: Option<Vec<Vec<Vec<f64>>>>,
}

fn default_true() -> bool {
    true
}

file_words! {
    /// Hinge kinds (docs/conventions.md §3).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum JointKind {
        Fixed = "fixed",
        Revolute = "revolute",
        Prismatic = "prismatic",
        Cylindrical = "cylindrical",
        Universal = "universal",
        Planar = "planar",
        Spherical = "spherical",
        Free = "free",
    }
}

/// A frame fixed to a body: origin position and orientation.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FrameSpec {
    /// Origin in the body frame [m].
    #[serde(default)]
    pub position: [f64; 3],
    /// Unit quaternion, scalar first, rotating this frame's vectors into the
    /// body frame.
    #[serde(default = "identity_quat")]
    pub orientation: [f64; 4],
}

impl Default for FrameSpec {
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            orientation: identity_quat(),
        }
    }
}

fn identity_quat() -> [f64; 4] {
    [1.0, 0.0, 0.0, 0.0]
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct JointSpec {
    #[serde(rename = "type")]
    pub kind: JointKind,
    /// Hinge axis in `F_{j-}` (revolute, prismatic, cylindrical; the plane
    /// normal of planar; the first axis of universal).
    #[serde(default)]
    pub axis: Option<[f64; 3]>,
    /// Second axis: of universal (in the intermediate frame), or the first
    /// in-plane direction of planar.
    #[serde(default)]
    pub axis2: Option<[f64; 3]>,
    /// `F_{j-}` on the parent (ground: the inertial frame).
    #[serde(default)]
    pub parent_frame: FrameSpec,
    /// `F_j` on this body.
    #[serde(default)]
    pub child_frame: FrameSpec,
    /// Initial coordinates (length `nq` of the kind).
    #[serde(default)]
    pub q0: Option<Vec<f64>>,
    /// Initial speeds (length `nu` of the kind).
    #[serde(default)]
    pub u0: Option<Vec<f64>>,
    /// Spring stiffness per speed index [N/m or N m/rad].
    #[serde(default)]
    pub stiffness: Option<Vec<f64>>,
    /// Spring rest value per scalar coordinate (rotations of quaternion
    /// hinges rest at the identity).
    #[serde(default)]
    pub rest: Option<Vec<f64>>,
    /// Damper constant per speed index [N s/m or N m s/rad].
    #[serde(default)]
    pub damping: Option<Vec<f64>>,
    /// Whether each coordinate has an actuator input `<body>.joint.tau[k]`.
    /// Default: all coordinates of every hinge but `free`.
    #[serde(default)]
    pub actuated: Option<bool>,
    /// Node of a flexible parent that carries `F_{j-}` (its origin is the
    /// node; `parent_frame.position` must then be omitted).
    #[serde(default)]
    pub parent_node: Option<String>,
    /// How each coordinate is driven (docs/model-format.md "Hinge drives"):
    /// one table for a one-speed hinge, or one per speed; default `free`.
    #[serde(default)]
    pub drive: Option<DriveSpecs>,
}

/// One hinge drive, or one per speed of the hinge.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(untagged)]
pub enum DriveSpecs {
    One(HingeDriveSpec),
    PerSpeed(Vec<HingeDriveSpec>),
}

/// The drive of one hinge coordinate (docs/derivation.md §7.5).
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct HingeDriveSpec {
    /// `free` (default), `prescribed` or `servo`.
    #[serde(default)]
    pub mode: Option<String>,
    /// Prescribed: `input`, `constant_rate`, `spin_up` or `table`.
    #[serde(default)]
    pub profile: Option<String>,
    /// `constant_rate`, `spin_up`: the (final) rate Ωs [rad/s or m/s].
    #[serde(default)]
    pub rate: Option<f64>,
    /// `spin_up`: the spin-up time Ts [s].
    #[serde(default)]
    pub ramp_time: Option<f64>,
    /// `table`: rows `[t, q]`, inline ...
    #[serde(default)]
    pub table: Option<Vec<[f64; 2]>>,
    /// ... or a CSV file with columns `t,q`, relative to the model file.
    #[serde(default)]
    pub file: Option<String>,
    /// Servo: bandwidth ω_bw [rad/s].
    #[serde(default)]
    pub bandwidth: Option<f64>,
    /// Servo: damping ratio ζ (default 1).
    #[serde(default)]
    pub damping_ratio: Option<f64>,
    /// Servo: force or torque limit [N or N m] (default unlimited).
    #[serde(default)]
    pub limit: Option<f64>,
    /// Servo: the inertia (or mass) the gains are scaled by (default: the
    /// body's own inertia about the axis, or its mass).
    #[serde(default)]
    pub inertia: Option<f64>,
}

file_words! {
    /// What a device is: the general VSCMG or one of its degenerate forms.
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum DeviceKind {
        /// Gimbal and wheel both free.
        Vscmg = "vscmg",
        /// Gimbal locked at `gamma0`; wheel driven.
        ReactionWheel = "reaction_wheel",
        /// Single-gimbal CMG: wheel held at constant speed `Omega0`.
        Sgcmg = "sgcmg",
        /// Gimbal locked, wheel at constant speed.
        MomentumWheel = "momentum_wheel",
    }
}

file_words! {
    /// How the device's motors are commanded (docs/conventions.md §5).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum DriveMode {
        Torque = "torque",
        Servo = "servo",
        Prescribed = "prescribed",
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ServoSpec {
    /// Gimbal rate loop bandwidth [rad/s].
    #[serde(default = "default_bw")]
    pub gimbal_bandwidth: f64,
    /// Wheel speed loop bandwidth [rad/s].
    #[serde(default = "default_bw")]
    pub wheel_bandwidth: f64,
    /// Gimbal motor torque limit [N m].
    #[serde(default = "default_limit")]
    pub gimbal_torque_limit: f64,
    /// Wheel motor torque limit [N m].
    #[serde(default = "default_limit")]
    pub wheel_torque_limit: f64,
}

fn default_bw() -> f64 {
    50.0
}
fn default_limit() -> f64 {
    f64::INFINITY
}

impl Default for ServoSpec {
    fn default() -> Self {
        Self {
            gimbal_bandwidth: default_bw(),
            wheel_bandwidth: default_bw(),
            gimbal_torque_limit: default_limit(),
            wheel_torque_limit: default_limit(),
        }
    }
}

#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct VscmgSpec {
    pub name: String,
    /// Body it is mounted on.
    pub body: String,
    /// Mounting point in the body frame [m].
    #[serde(default)]
    pub position: [f64; 3],
    /// Node of a flexible body it is mounted on (then `position` is the
    /// node's and must be omitted).
    #[serde(default)]
    pub node: Option<String>,
    /// Gimbal axis ĝ in the body frame (unit).
    pub gimbal_axis: [f64; 3],
    /// Spin axis ŝ0 at zero gimbal angle, body frame (unit, ⟂ ĝ).
    pub spin_axis: [f64; 3],
    /// Mass of gimbal and rotor [kg], lumped at the mounting point.
    #[serde(default)]
    pub mass: f64,
    #[serde(rename = "I_Gs", default)]
    pub i_gs: f64,
    #[serde(rename = "I_Gt", default)]
    pub i_gt: f64,
    #[serde(rename = "I_Gg", default)]
    pub i_gg: f64,
    #[serde(rename = "I_Ws")]
    pub i_ws: f64,
    #[serde(rename = "I_Wt", default)]
    pub i_wt: f64,
    #[serde(default)]
    pub gamma0: f64,
    #[serde(default)]
    pub gamma_dot0: f64,
    #[serde(rename = "Omega0", default)]
    pub omega0: f64,
    #[serde(default = "default_kind")]
    pub kind: DeviceKind,
    #[serde(default = "default_drive")]
    pub drive: DriveMode,
    #[serde(default)]
    pub servo: ServoSpec,
    /// The wheel's (rotor's) share of `mass` [kg], `0 <= wheel_mass <= mass`
    /// (docs/model-format.md "Rotor imbalance").
    #[serde(default, skip_serializing_if = "is_zero")]
    pub wheel_mass: f64,
    /// Initial wheel angle θ(0) [rad] (read only with an `imbalance` table).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub theta0: f64,
    /// Rotor imbalance (absent: a balanced rotor, issue #18).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub imbalance: Option<ImbalanceSpec>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

file_words! {
    /// How a rotor imbalance is modelled (docs/derivation.md §14).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
    pub enum ImbalanceModel {
        /// The wheel a rigid body whose centre of mass and principal axes
        /// turn with the wheel angle: all loads internal.
        FullyCoupled = "fully_coupled",
        /// The balanced equations plus the imbalance force `U_s Ω² w2` at the
        /// device point and torque `U_d Ω² w2` on the carrying body.
        Simple = "simple",
    }
}

/// `imbalance = { model = …, U_s = …, U_d = … }` of a `[[vscmg]]` table.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ImbalanceSpec {
    pub model: ImbalanceModel,
    /// Static imbalance [kg m], `>= 0`.
    #[serde(rename = "U_s", default)]
    pub u_s: f64,
    /// Dynamic imbalance [kg m^2], any sign.
    #[serde(rename = "U_d", default)]
    pub u_d: f64,
}

fn default_kind() -> DeviceKind {
    DeviceKind::Vscmg
}
fn default_drive() -> DriveMode {
    DriveMode::Torque
}
