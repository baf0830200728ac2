//! Parameters of a model (initial conditions and physical constants) and the
//! FMU's one table of variables: the [`VariableTable`] (outputs, inputs,
//! time) followed by the parameters and the string constants. The FMU's value
//! references (index in [`FmuTable::variables`]), its lookup and its
//! `modelDescription.xml` all come from this table.
//!
//! Parameters are read from and written to the [`ModelFile`] (the
//! specification); a model edited this way is rebuilt with
//! [`Model::from_spec`], which validates it again.

use crate::model::schema::{BeamFileSpec, BodySpec, FlexSpec};
use crate::model::schema::{Formulation, Method};
use crate::model::{Channel, JointKind, Model, ModelFile};
use crate::variables::{Causality, Var, VariableTable};

/// The five inertias of a VSCMG, in the order of the model file.
pub const DEVICE_INERTIAS: [&str; 5] = ["I_Gs", "I_Gt", "I_Gg", "I_Ws", "I_Wt"];

/// The properties of a beam-generated flexible body that are parameters
/// (name in the model file, unit, meaning); changing one regenerates the
/// modes when the model is rebuilt.
pub const BEAM_PROPERTIES: [(&str, &str, &str); 7] = [
    ("length", "m", "Length"),
    ("EI_y", "N.m2", "Bending stiffness about the local y axis"),
    ("EI_z", "N.m2", "Bending stiffness about the local z axis"),
    ("EA", "N", "Axial stiffness"),
    ("GJ", "N.m2", "Torsional stiffness"),
    ("mass_per_length", "kg/m", "Mass per length"),
    (
        "polar_inertia_per_length",
        "kg.m",
        "Torsional rotary inertia per length",
    ),
];

/// Number of modes of a flexible body's specification, when it says so
/// itself (a beam, inline nodal or SID data; files are inlined when
/// packaged).
fn spec_modes(f: &FlexSpec) -> Option<usize> {
    if let Some(b) = &f.beam {
        return Some(b.modes);
    }
    if let Some(sid) = &f.sid {
        return Some(sid.shape_integral.len());
    }
    f.nodal.as_ref().map(|n| n.modes.len())
}

fn beam_property(b: &mut BeamFileSpec, k: usize) -> &mut f64 {
    [
        &mut b.length,
        &mut b.ei_y,
        &mut b.ei_z,
        &mut b.ea,
        &mut b.gj,
        &mut b.mass_per_length,
        &mut b.polar_inertia_per_length,
    ]
    .into_iter()
    .nth(k)
    .expect("index into BEAM_PROPERTIES")
}

/// A parameter. Bodies are numbered as in the model file (`file_index`),
/// devices as in the file, hinge coordinates and speeds from 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKey {
    BodyMass(usize),
    BodyInertia(usize, usize),
    BodyInertiaProduct(usize, usize),
    BodyCom(usize, usize),
    JointQ0(usize, usize),
    JointU0(usize, usize),
    JointStiffness(usize, usize),
    JointDamping(usize, usize),
    /// Initial modal coordinate / rate `k` of a flexible body.
    FlexEta0(usize, usize),
    FlexEtaDot0(usize, usize),
    /// Damping ratio of mode `k` of a flexible body.
    FlexDampingRatio(usize, usize),
    /// Index into [`BEAM_PROPERTIES`] of a beam-generated body.
    BeamProperty(usize, usize),
    Gamma0(usize),
    GammaDot0(usize),
    Omega0(usize),
    DeviceMass(usize),
    /// Component `k` of a device's gimbal axis ĝ, spin axis ŝ0 (at γ = 0)
    /// and mounting point, in the carrying body's frame (docs/derivation.md
    /// §5). Set, they re-define the device: the rebuilt model checks that the
    /// axes are unit and perpendicular to 1e-6 and removes that round-off.
    GimbalAxis(usize, usize),
    SpinAxis(usize, usize),
    DevicePosition(usize, usize),
    /// Index into [`DEVICE_INERTIAS`].
    DeviceInertia(usize, usize),
    /// The wheel's mass, initial wheel angle and static and dynamic
    /// imbalance of a device with an imbalance table (docs/derivation.md §14).
    WheelMass(usize),
    Theta0(usize),
    ImbalanceStatic(usize),
    ImbalanceDynamic(usize),
    GimbalBandwidth(usize),
    WheelBandwidth(usize),
    GimbalTorqueLimit(usize),
    WheelTorqueLimit(usize),
    SolverRtol,
    SolverAtol,
    SolverStep,
    SolverMaxStep,
    /// `solver.method`, an Enumeration ([`METHOD_TYPE`]).
    SolverMethod,
    /// `solver.formulation`, an Enumeration ([`FORMULATION_TYPE`]).
    SolverFormulation,
}

/// An FMI Enumeration type of the FMU (a `SimpleType` of
/// `TypeDefinitions`): a parameter whose value is one of a few named
/// choices. FMI 2.0 reads and writes Enumerations with
/// `fmi2GetInteger`/`fmi2SetInteger`; inside the table (and in a
/// serialized FMU state) the value is held as an `f64` equal to the item's
/// value.
#[derive(Debug, PartialEq, Eq)]
pub struct Enumeration {
    /// The `SimpleType` name (the variable's `declaredType`).
    pub name: &'static str,
    pub description: &'static str,
    /// The items: name (the model file's word), value, description.
    pub items: &'static [(&'static str, i32, &'static str)],
}

/// `solver.method`: the words of [`Method`].
pub const METHOD_TYPE: Enumeration = Enumeration {
    name: "SolverMethod",
    description: "Integration method",
    items: &[
        (
            "rk4",
            0,
            "Classical fixed-step Runge-Kutta of order 4 (step solver.step)",
        ),
        (
            "dopri5",
            1,
            "Adaptive Dormand-Prince 5(4) (tolerances solver.rtol and solver.atol)",
        ),
        (
            "dop853",
            2,
            "Adaptive Dormand-Prince 8(5,3) (tolerances solver.rtol and solver.atol)",
        ),
    ],
};

/// `solver.formulation`: the words of [`Formulation`].
pub const FORMULATION_TYPE: Enumeration = Enumeration {
    name: "SolverFormulation",
    description: "Formulation of the dynamics",
    items: &[
        ("global", 0, "Global matrices"),
        (
            "recursive",
            1,
            "Recursive O(n) (refused for a body given by SID invariants)",
        ),
        (
            "auto",
            2,
            "Recursive from 16 rigid bodies, or with a flexible body, when it supports the model; else global",
        ),
    ],
};

/// Every Enumeration type of the FMU, in `TypeDefinitions` order.
pub const ENUMERATIONS: [&Enumeration; 2] = [&METHOD_TYPE, &FORMULATION_TYPE];

impl Enumeration {
    /// The value of the item named `word`.
    pub fn value_of(&self, word: &str) -> Option<i32> {
        self.items
            .iter()
            .find(|(w, ..)| *w == word)
            .map(|&(_, v, _)| v)
    }

    /// The name of the item whose value is exactly `value`.
    pub fn word_of(&self, value: f64) -> Option<&'static str> {
        self.items
            .iter()
            .find(|&&(_, v, _)| f64::from(v) == value)
            .map(|&(w, ..)| w)
    }

    /// The items for a message: `0 (rk4), 1 (dopri5) or 2 (dop853)`.
    pub fn expected(&self) -> String {
        let words: Vec<String> = self
            .items
            .iter()
            .map(|(w, v, _)| format!("{v} ({w})"))
            .collect();
        match words.split_last() {
            Some((last, [])) => last.clone(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
            None => String::new(),
        }
    }

    fn code(&self, word: &str) -> f64 {
        f64::from(
            self.value_of(word)
                .expect("every word of the model file's enum is an item"),
        )
    }
}

/// What a torque limit reads as when the model has none (`inf` in the
/// model file): the largest finite `f64`. A servo torque clamped to
/// `±f64::MAX` is the unclamped torque, so setting this value (a host that
/// applies the declared start) changes nothing, and no variable declares an
/// infinite start (docs/fmu.md).
pub const NO_TORQUE_LIMIT: f64 = f64::MAX;

/// Default of an absent hinge coordinate: 0, but 1 for the scalar part of
/// a hinge quaternion (as the model builder does).
fn default_q0(kind: JointKind, k: usize) -> f64 {
    match (kind, k) {
        (JointKind::Spherical, 0) | (JointKind::Free, 3) => 1.0,
        _ => 0.0,
    }
}

fn opt_get(v: &Option<Vec<f64>>, k: usize, default: f64) -> f64 {
    v.as_ref()
        .and_then(|v| v.get(k).copied())
        .unwrap_or(default)
}

/// Sets entry `k` of an optional list of `n` values, filling an absent list
/// with the defaults first.
fn opt_set(
    v: &mut Option<Vec<f64>>,
    n: usize,
    k: usize,
    value: f64,
    default: impl Fn(usize) -> f64,
) {
    let list = v.get_or_insert_with(|| (0..n).map(&default).collect());
    if list.len() < n {
        let have = list.len();
        list.extend((have..n).map(&default));
    }
    list[k] = value;
}

impl ParamKey {
    /// The value in a specification.
    pub fn get(self, spec: &ModelFile) -> f64 {
        use ParamKey::*;
        match self {
            BodyMass(b) => spec.bodies[b].mass,
            BodyInertia(b, k) => spec.bodies[b].inertia[k],
            BodyInertiaProduct(b, k) => spec.bodies[b].inertia_products[k],
            BodyCom(b, k) => spec.bodies[b].com[k],
            JointQ0(b, k) => {
                let j = &spec.bodies[b].joint;
                opt_get(&j.q0, k, default_q0(j.kind, k))
            }
            JointU0(b, k) => opt_get(&spec.bodies[b].joint.u0, k, 0.0),
            JointStiffness(b, k) => opt_get(&spec.bodies[b].joint.stiffness, k, 0.0),
            JointDamping(b, k) => opt_get(&spec.bodies[b].joint.damping, k, 0.0),
            FlexEta0(b, k) => opt_get(&flex(spec, b).eta0, k, 0.0),
            FlexEtaDot0(b, k) => opt_get(&flex(spec, b).eta_dot0, k, 0.0),
            FlexDampingRatio(b, k) => match flex(spec, b).damping_ratio.as_deref() {
                // One value for every mode.
                Some([z]) => *z,
                Some(list) => list.get(k).copied().unwrap_or(0.0),
                None => 0.0,
            },
            BeamProperty(b, k) => {
                let mut beam = flex(spec, b).beam.clone().expect("a beam body");
                *beam_property(&mut beam, k)
            }
            Gamma0(d) => spec.vscmgs[d].gamma0,
            GammaDot0(d) => spec.vscmgs[d].gamma_dot0,
            Omega0(d) => spec.vscmgs[d].omega0,
            DeviceMass(d) => spec.vscmgs[d].mass,
            GimbalAxis(d, k) => spec.vscmgs[d].gimbal_axis[k],
            SpinAxis(d, k) => spec.vscmgs[d].spin_axis[k],
            DevicePosition(d, k) => spec.vscmgs[d].position[k],
            DeviceInertia(d, k) => {
                let v = &spec.vscmgs[d];
                [v.i_gs, v.i_gt, v.i_gg, v.i_ws, v.i_wt][k]
            }
            WheelMass(d) => spec.vscmgs[d].wheel_mass,
            Theta0(d) => spec.vscmgs[d].theta0,
            ImbalanceStatic(d) => spec.vscmgs[d].imbalance.as_ref().map_or(0.0, |i| i.u_s),
            ImbalanceDynamic(d) => spec.vscmgs[d].imbalance.as_ref().map_or(0.0, |i| i.u_d),
            GimbalBandwidth(d) => spec.vscmgs[d].servo.gimbal_bandwidth,
            WheelBandwidth(d) => spec.vscmgs[d].servo.wheel_bandwidth,
            GimbalTorqueLimit(d) => spec.vscmgs[d]
                .servo
                .gimbal_torque_limit
                .min(NO_TORQUE_LIMIT),
            WheelTorqueLimit(d) => spec.vscmgs[d].servo.wheel_torque_limit.min(NO_TORQUE_LIMIT),
            SolverRtol => spec.solver.rtol,
            SolverAtol => spec.solver.atol,
            SolverStep => spec.solver.step,
            SolverMaxStep => spec.solver.max_step,
            SolverMethod => METHOD_TYPE.code(spec.solver.method.name()),
            SolverFormulation => FORMULATION_TYPE.code(spec.solver.formulation.name()),
        }
    }

    /// The Enumeration type of the parameter, if it is one (else it is a
    /// Real).
    pub fn enumeration(self) -> Option<&'static Enumeration> {
        match self {
            ParamKey::SolverMethod => Some(&METHOD_TYPE),
            ParamKey::SolverFormulation => Some(&FORMULATION_TYPE),
            _ => None,
        }
    }

    /// The name of the parameter in messages about its value.
    fn enumeration_name(self) -> &'static str {
        match self {
            ParamKey::SolverMethod => "solver.method",
            _ => "solver.formulation",
        }
    }

    /// Whether `value` can be written by [`ParamKey::set`] at all: an
    /// Enumeration takes only its items' values, a torque limit any value
    /// but NaN (`inf`: none), every other parameter a finite value. (Whether
    /// the value makes a valid model is for [`Model::from_spec`] to say.)
    pub fn check_value(self, value: f64) -> Result<(), String> {
        if let Some(e) = self.enumeration() {
            return match e.word_of(value) {
                Some(_) => Ok(()),
                None => Err(format!(
                    "{}: expected {}, found {value}",
                    self.enumeration_name(),
                    e.expected()
                )),
            };
        }
        if value.is_finite() || (value == f64::INFINITY && self.accepts_infinity()) {
            Ok(())
        } else {
            Err(format!("expected a finite value, found {value}"))
        }
    }

    /// Whether the model uses the parameter: a device's servo settings
    /// matter only for a motor its drive mode puts under servo control, and
    /// its position only when it is not on a node of a flexible body (it
    /// sits at the node); they are not FMU variables otherwise.
    pub fn used_by(self, model: &Model) -> bool {
        use ParamKey::*;
        match self {
            GimbalBandwidth(d) | GimbalTorqueLimit(d) => model
                .devices
                .get(d)
                .is_some_and(|x| x.gimbal == Channel::Servo),
            WheelBandwidth(d) | WheelTorqueLimit(d) => model
                .devices
                .get(d)
                .is_some_and(|x| x.wheel == Channel::Servo),
            DevicePosition(d, _) => model.devices.get(d).is_some_and(|x| x.node.is_none()),
            _ => true,
        }
    }

    /// Writes the value into a specification (no validation: rebuild the
    /// model with [`Model::from_spec`] to check it). Panics on an
    /// Enumeration value [`ParamKey::check_value`] refuses (not one of its
    /// items), which the specification cannot hold.
    pub fn set(self, spec: &mut ModelFile, value: f64) {
        use ParamKey::*;
        let dims = |spec: &ModelFile, b: usize| {
            let kind = spec.bodies[b].joint.kind;
            (kind, crate::model::Joint::dims(kind))
        };
        match self {
            BodyMass(b) => spec.bodies[b].mass = value,
            BodyInertia(b, k) => spec.bodies[b].inertia[k] = value,
            BodyInertiaProduct(b, k) => spec.bodies[b].inertia_products[k] = value,
            BodyCom(b, k) => spec.bodies[b].com[k] = value,
            JointQ0(b, k) => {
                let (kind, (nq, _)) = dims(spec, b);
                opt_set(&mut spec.bodies[b].joint.q0, nq, k, value, |i| {
                    default_q0(kind, i)
                })
            }
            JointU0(b, k) => {
                let (_, (_, nu)) = dims(spec, b);
                opt_set(&mut spec.bodies[b].joint.u0, nu, k, value, |_| 0.0)
            }
            JointStiffness(b, k) => {
                let (_, (_, nu)) = dims(spec, b);
                opt_set(&mut spec.bodies[b].joint.stiffness, nu, k, value, |_| 0.0)
            }
            JointDamping(b, k) => {
                let (_, (_, nu)) = dims(spec, b);
                opt_set(&mut spec.bodies[b].joint.damping, nu, k, value, |_| 0.0)
            }
            FlexEta0(b, k) | FlexEtaDot0(b, k) | FlexDampingRatio(b, k) => {
                let f = spec.bodies[b].flex.as_mut().expect("a flexible body");
                let n = spec_modes(f).expect("a flexible body with a mode count");
                match self {
                    FlexEta0(..) => opt_set(&mut f.eta0, n, k, value, |_| 0.0),
                    FlexEtaDot0(..) => opt_set(&mut f.eta_dot0, n, k, value, |_| 0.0),
                    _ => {
                        // A single ratio stands for every mode: expand it first.
                        let z0 = match f.damping_ratio.as_deref() {
                            Some([z]) => *z,
                            _ => 0.0,
                        };
                        if f.damping_ratio.as_ref().is_some_and(|l| l.len() == 1) {
                            f.damping_ratio = Some(vec![z0; n]);
                        }
                        opt_set(&mut f.damping_ratio, n, k, value, |_| 0.0)
                    }
                }
            }
            BeamProperty(b, k) => {
                let f = spec.bodies[b].flex.as_mut().expect("a flexible body");
                *beam_property(f.beam.as_mut().expect("a beam body"), k) = value;
            }
            Gamma0(d) => spec.vscmgs[d].gamma0 = value,
            GammaDot0(d) => spec.vscmgs[d].gamma_dot0 = value,
            Omega0(d) => spec.vscmgs[d].omega0 = value,
            DeviceMass(d) => spec.vscmgs[d].mass = value,
            GimbalAxis(d, k) => spec.vscmgs[d].gimbal_axis[k] = value,
            SpinAxis(d, k) => spec.vscmgs[d].spin_axis[k] = value,
            DevicePosition(d, k) => spec.vscmgs[d].position[k] = value,
            DeviceInertia(d, k) => {
                let v = &mut spec.vscmgs[d];
                *[
                    &mut v.i_gs,
                    &mut v.i_gt,
                    &mut v.i_gg,
                    &mut v.i_ws,
                    &mut v.i_wt,
                ][k] = value
            }
            WheelMass(d) => spec.vscmgs[d].wheel_mass = value,
            Theta0(d) => spec.vscmgs[d].theta0 = value,
            ImbalanceStatic(d) => {
                if let Some(i) = spec.vscmgs[d].imbalance.as_mut() {
                    i.u_s = value
                }
            }
            ImbalanceDynamic(d) => {
                if let Some(i) = spec.vscmgs[d].imbalance.as_mut() {
                    i.u_d = value
                }
            }
            GimbalBandwidth(d) => spec.vscmgs[d].servo.gimbal_bandwidth = value,
            WheelBandwidth(d) => spec.vscmgs[d].servo.wheel_bandwidth = value,
            GimbalTorqueLimit(d) => spec.vscmgs[d].servo.gimbal_torque_limit = value,
            WheelTorqueLimit(d) => spec.vscmgs[d].servo.wheel_torque_limit = value,
            SolverRtol => spec.solver.rtol = value,
            SolverAtol => spec.solver.atol = value,
            SolverStep => spec.solver.step = value,
            SolverMaxStep => spec.solver.max_step = value,
            SolverMethod | SolverFormulation => {
                let e = self.enumeration().expect("an Enumeration");
                let Some(word) = e.word_of(value) else {
                    panic!(
                        "{}: expected {}, found {value}",
                        self.enumeration_name(),
                        e.expected()
                    );
                };
                if self == SolverMethod {
                    spec.solver.method = *Method::ALL
                        .iter()
                        .find(|m| m.name() == word)
                        .expect("an item of METHOD_TYPE");
                } else {
                    spec.solver.formulation = *Formulation::ALL
                        .iter()
                        .find(|f| f.name() == word)
                        .expect("an item of FORMULATION_TYPE");
                }
            }
        }
    }

    /// Whether the parameter is `tunable` (FMI 2.0): one the physics lets
    /// change between communication steps without redefining the state —
    /// a servo's bandwidths and torque limits, a mode's damping ratio, a
    /// hinge's spring and damper constants. The others (masses, inertias,
    /// geometry, initial values, the solver) are `fixed`.
    pub fn tunable(self) -> bool {
        use ParamKey::*;
        matches!(
            self,
            GimbalBandwidth(_)
                | WheelBandwidth(_)
                | GimbalTorqueLimit(_)
                | WheelTorqueLimit(_)
                | FlexDampingRatio(..)
                | JointStiffness(..)
                | JointDamping(..)
        )
    }

    /// Whether `+inf` is a meaningful value (a torque limit of `inf` means
    /// no limit); every other parameter must be finite.
    pub fn accepts_infinity(self) -> bool {
        matches!(
            self,
            ParamKey::GimbalTorqueLimit(_) | ParamKey::WheelTorqueLimit(_)
        )
    }
}

fn flex(spec: &ModelFile, b: usize) -> &FlexSpec {
    spec.bodies[b].flex.as_ref().expect("a flexible body")
}

/// One parameter with its name, unit and meaning.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    pub name: String,
    pub key: ParamKey,
    pub unit: &'static str,
    pub description: String,
}

fn coord_units(kind: JointKind) -> (&'static [&'static str], &'static [&'static str]) {
    // (coordinate units, speed units)
    match kind {
        JointKind::Fixed => (&[], &[]),
        JointKind::Revolute => (&["rad"], &["rad/s"]),
        JointKind::Prismatic => (&["m"], &["m/s"]),
        JointKind::Cylindrical => (&["rad", "m"], &["rad/s", "m/s"]),
        JointKind::Universal => (&["rad", "rad"], &["rad/s", "rad/s"]),
        JointKind::Planar => (&["m", "m", "rad"], &["m/s", "m/s", "rad/s"]),
        JointKind::Spherical => (&["1", "1", "1", "1"], &["rad/s", "rad/s", "rad/s"]),
        JointKind::Free => (
            &["m", "m", "m", "1", "1", "1", "1"],
            &["m/s", "m/s", "m/s", "rad/s", "rad/s", "rad/s"],
        ),
    }
}

/// Units of a spring constant and a damper constant acting on a speed of
/// the given unit.
fn spring_units(speed_unit: &str) -> (&'static str, &'static str) {
    if speed_unit == "m/s" {
        ("N/m", "N.s/m")
    } else {
        ("N.m/rad", "N.m.s/rad")
    }
}

/// A key of a per-body (or per-device) list entry: `(owner, entry)`.
type ListKey = fn(usize, usize) -> ParamKey;

/// The vectors of a body, one parameter per entry: field, key, unit, entry
/// labels and description (`{n}`: the body, `{ax}`: the label).
const BODY_VECTORS: [(&str, ListKey, &str, [&str; 3], &str); 3] = [
    (
        "inertia",
        ParamKey::BodyInertia,
        "kg.m2",
        ["xx", "yy", "zz"],
        "Inertia I{ax} of {n} about its centre of mass, body frame",
    ),
    (
        "inertia_products",
        ParamKey::BodyInertiaProduct,
        "kg.m2",
        ["xy", "xz", "yz"],
        "Inertia tensor element I{ax} of {n} (= -integral of {ax} dm)",
    ),
    (
        "com",
        ParamKey::BodyCom,
        "m",
        ["x", "y", "z"],
        "Centre of mass of {n}, body-frame {ax}",
    ),
];

/// A list of a hinge (see [`HINGE_LISTS`]).
type HingeList = (
    &'static str,
    ListKey,
    bool,
    fn(&'static str) -> &'static str,
    &'static str,
);

/// The lists of a hinge: field, key, whether per coordinate (else per
/// speed), the unit from the coordinate's or speed's, and description
/// (`{n}`: the body, `{k}`: the entry from 1, `{kind}`: the hinge kind).
const HINGE_LISTS: [HingeList; 4] = [
    (
        "q0",
        ParamKey::JointQ0,
        true,
        |u| u,
        "Initial coordinate {k} of the {kind} hinge of {n}",
    ),
    (
        "u0",
        ParamKey::JointU0,
        false,
        |u| u,
        "Initial speed {k} of the {kind} hinge of {n}",
    ),
    (
        "stiffness",
        ParamKey::JointStiffness,
        false,
        |u| spring_units(u).0,
        "Spring stiffness on speed {k} of the hinge of {n}",
    ),
    (
        "damping",
        ParamKey::JointDamping,
        false,
        |u| spring_units(u).1,
        "Damper constant on speed {k} of the hinge of {n}",
    ),
];

/// The per-mode lists of a flexible body: field, key, unit, description
/// (`{n}`: the body, `{k}`: the mode from 1).
const MODE_LISTS: [(&str, ListKey, &str, &str); 3] = [
    (
        "eta0",
        ParamKey::FlexEta0,
        "1",
        "Initial modal coordinate {k} of {n}",
    ),
    (
        "eta_dot0",
        ParamKey::FlexEtaDot0,
        "1/s",
        "Initial modal rate {k} of {n}",
    ),
    (
        "damping_ratio",
        ParamKey::FlexDampingRatio,
        "1",
        "Damping ratio of mode {k} of {n}",
    ),
];

/// A scalar of a device: field, key, unit, description (`{n}`: the device).
type DeviceScalar = (
    &'static str,
    fn(usize) -> ParamKey,
    &'static str,
    &'static str,
);

/// The initial state and mass of a device, before its inertias.
const DEVICE_STATE: [DeviceScalar; 4] = [
    (
        "gamma0",
        ParamKey::Gamma0,
        "rad",
        "Initial gimbal angle of {n}",
    ),
    (
        "gamma_dot0",
        ParamKey::GammaDot0,
        "rad/s",
        "Initial gimbal rate of {n} (0 for a locked gimbal)",
    ),
    (
        "Omega0",
        ParamKey::Omega0,
        "rad/s",
        "Initial wheel spin rate of {n} relative to its gimbal",
    ),
    (
        "mass",
        ParamKey::DeviceMass,
        "kg",
        "Mass of gimbal and rotor of {n}, lumped at its mounting point",
    ),
];

/// The geometry of a device, one parameter per component: field, key, unit,
/// description (`{n}`: the device, `{ax}`: the component).
const DEVICE_GEOMETRY: [(&str, ListKey, &str, &str); 3] = [
    (
        "gimbal_axis",
        ParamKey::GimbalAxis,
        "1",
        "Gimbal axis of {n} (unit), frame of its body, {ax}",
    ),
    (
        "spin_axis",
        ParamKey::SpinAxis,
        "1",
        "Spin axis of {n} at gimbal angle 0 (unit, perpendicular to the gimbal axis), frame of its body, {ax}",
    ),
    (
        "position",
        ParamKey::DevicePosition,
        "m",
        "Mounting point of {n}, frame of its body, {ax}",
    ),
];

/// What each of [`DEVICE_INERTIAS`] is.
const DEVICE_INERTIA_MEANINGS: [&str; 5] = [
    "Gimbal inertia about the spin axis",
    "Gimbal inertia about the transverse axis",
    "Gimbal inertia about the gimbal axis",
    "Rotor inertia about the spin axis",
    "Rotor inertia about a transverse axis",
];

/// The imbalance of a device with an imbalance table, after its servo
/// settings (docs/derivation.md §14; absent for a balanced device, so that
/// the value references of balanced models keep their places).
const DEVICE_IMBALANCE: [DeviceScalar; 4] = [
    (
        "wheel_mass",
        ParamKey::WheelMass,
        "kg",
        "Mass of the wheel of {n}, part of its mass",
    ),
    (
        "theta0",
        ParamKey::Theta0,
        "rad",
        "Initial wheel angle of {n} about its spin axis, relative to its gimbal",
    ),
    (
        "U_s",
        ParamKey::ImbalanceStatic,
        "kg.m",
        "Static imbalance of the wheel of {n}",
    ),
    (
        "U_d",
        ParamKey::ImbalanceDynamic,
        "kg.m2",
        "Dynamic imbalance of the wheel of {n}",
    ),
];

/// The servo settings of a device, after its inertias.
const DEVICE_SERVO: [DeviceScalar; 4] = [
    (
        "servo.gimbal_bandwidth",
        ParamKey::GimbalBandwidth,
        "rad/s",
        "Gimbal rate loop bandwidth of {n} (servo drive)",
    ),
    (
        "servo.wheel_bandwidth",
        ParamKey::WheelBandwidth,
        "rad/s",
        "Wheel speed loop bandwidth of {n} (servo drive)",
    ),
    (
        "servo.gimbal_torque_limit",
        ParamKey::GimbalTorqueLimit,
        "N.m",
        "Gimbal motor torque limit of {n} (servo drive; 1.7976931348623157e308, the largest double: none)",
    ),
    (
        "servo.wheel_torque_limit",
        ParamKey::WheelTorqueLimit,
        "N.m",
        "Wheel motor torque limit of {n} (servo drive; 1.7976931348623157e308, the largest double: none)",
    ),
];

/// The solver settings: name, key, unit, description.
const SOLVER_PARAMETERS: [(&str, ParamKey, &str, &str); 6] = [
    (
        "solver.method",
        ParamKey::SolverMethod,
        "",
        "Integration method (Enumeration SolverMethod): rk4 = fixed-step RK4, dopri5 = adaptive \
         DOPRI5",
    ),
    (
        "solver.rtol",
        ParamKey::SolverRtol,
        "1",
        "Relative tolerance of DOPRI5 (unused by RK4)",
    ),
    (
        "solver.atol",
        ParamKey::SolverAtol,
        "1",
        "Absolute tolerance of DOPRI5 (unused by RK4)",
    ),
    (
        "solver.step",
        ParamKey::SolverStep,
        "s",
        "RK4: the fixed internal step; DOPRI5: the first trial step",
    ),
    (
        "solver.max_step",
        ParamKey::SolverMaxStep,
        "s",
        "Largest internal step of DOPRI5 (unused by RK4)",
    ),
    (
        "solver.formulation",
        ParamKey::SolverFormulation,
        "",
        "Formulation of the dynamics (Enumeration SolverFormulation): global = global matrices, \
         recursive = recursive O(n) (refused for a body given by SID invariants), auto = \
         recursive from 16 rigid bodies, or with a flexible body, when it supports the model",
    ),
];

/// `template` with each `{name}` of `subs` replaced by its value.
fn fill(template: &str, subs: &[(&str, &str)]) -> String {
    let mut s = template.to_string();
    for (name, value) in subs {
        s = s.replace(&format!("{{{name}}}"), value);
    }
    s
}

/// The parameters of a specification, in a fixed order: bodies (file order),
/// devices (file order), solver.
pub fn parameters(spec: &ModelFile) -> Vec<Parameter> {
    let mut out = Vec::new();
    for (b, body) in spec.bodies.iter().enumerate() {
        body_parameters(&mut out, b, body);
    }
    for (d, dev) in spec.vscmgs.iter().enumerate() {
        device_parameters(&mut out, d, &dev.name);
        if dev.imbalance.is_some() {
            for row in DEVICE_IMBALANCE {
                out.push(Parameter {
                    name: format!("{}.{}", dev.name, row.0),
                    key: row.1(d),
                    unit: row.2,
                    description: fill(row.3, &[("n", &dev.name)]),
                });
            }
        }
    }
    for (name, key, unit, description) in SOLVER_PARAMETERS {
        out.push(Parameter {
            name: name.into(),
            key,
            unit,
            description: description.into(),
        });
    }
    out
}

/// Body `b`'s parameters: mass, inertia, centre of mass, hinge lists, and
/// for a flexible body its per-mode lists and beam properties.
fn body_parameters(out: &mut Vec<Parameter>, b: usize, body: &BodySpec) {
    let n = body.name.as_str();
    let mut push = |name: String, key, unit, description: String| {
        out.push(Parameter {
            name,
            key,
            unit,
            description,
        })
    };
    push(
        format!("{n}.mass"),
        ParamKey::BodyMass(b),
        "kg",
        format!("Mass of {n} without its VSCMGs"),
    );
    for (field, key, unit, labels, what) in BODY_VECTORS {
        for (k, ax) in labels.iter().enumerate() {
            push(
                format!("{n}.{field}[{}]", k + 1),
                key(b, k),
                unit,
                fill(what, &[("ax", ax), ("n", n)]),
            );
        }
    }
    let kind = body.joint.kind.name();
    let (qu, uu) = coord_units(body.joint.kind);
    for (field, key, per_coordinate, unit_of, what) in HINGE_LISTS {
        let units = if per_coordinate { qu } else { uu };
        for (k, unit) in units.iter().enumerate() {
            let k1 = (k + 1).to_string();
            push(
                format!("{n}.joint.{field}[{k1}]"),
                key(b, k),
                unit_of(unit),
                fill(what, &[("k", &k1), ("kind", kind), ("n", n)]),
            );
        }
    }
    let Some(f) = &body.flex else { return };
    let Some(nm) = spec_modes(f) else { return };
    for (field, key, unit, what) in MODE_LISTS {
        for k in 0..nm {
            let k1 = (k + 1).to_string();
            push(
                format!("{n}.flex.{field}[{k1}]"),
                key(b, k),
                unit,
                fill(what, &[("k", &k1), ("n", n)]),
            );
        }
    }
    if f.beam.is_some() {
        for (k, (name, unit, what)) in BEAM_PROPERTIES.iter().enumerate() {
            push(
                format!("{n}.flex.beam.{name}"),
                ParamKey::BeamProperty(b, k),
                unit,
                format!("{what} of the beam of {n} (the modes are regenerated)"),
            );
        }
    }
}

/// Device `d`'s (named `n`) parameters: initial state and mass, geometry,
/// inertias, servo settings.
fn device_parameters(out: &mut Vec<Parameter>, d: usize, n: &str) {
    let scalar = |out: &mut Vec<Parameter>, (field, key, unit, what): DeviceScalar| {
        out.push(Parameter {
            name: format!("{n}.{field}"),
            key: key(d),
            unit,
            description: fill(what, &[("n", n)]),
        })
    };
    for row in DEVICE_STATE {
        scalar(out, row);
    }
    for (field, key, unit, what) in DEVICE_GEOMETRY {
        for (k, ax) in ["x", "y", "z"].iter().enumerate() {
            out.push(Parameter {
                name: format!("{n}.{field}[{}]", k + 1),
                key: key(d, k),
                unit,
                description: fill(what, &[("ax", ax), ("n", n)]),
            });
        }
    }
    for (k, name) in DEVICE_INERTIAS.iter().enumerate() {
        out.push(Parameter {
            name: format!("{n}.{name}"),
            key: ParamKey::DeviceInertia(d, k),
            unit: "kg.m2",
            description: format!("{} of {n}", DEVICE_INERTIA_MEANINGS[k]),
        });
    }
    for row in DEVICE_SERVO {
        scalar(out, row);
    }
}

/// String constants of the FMU (`causality="local"`, `variability="constant"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StrKey {
    ModelName,
    EngineVersion,
}

impl StrKey {
    pub fn value(self, spec: &ModelFile) -> String {
        match self {
            StrKey::ModelName => spec.name.clone(),
            StrKey::EngineVersion => env!("CARGO_PKG_VERSION").to_string(),
        }
    }
}

/// FMI causality of an FMU variable: that of the [`VariableTable`], plus
/// `local` for the string constants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuCausality {
    Independent,
    Input,
    Output,
    Parameter,
    Local,
}

impl From<Causality> for FmuCausality {
    fn from(c: Causality) -> Self {
        match c {
            Causality::Independent => FmuCausality::Independent,
            Causality::Input => FmuCausality::Input,
            Causality::Output => FmuCausality::Output,
            Causality::Parameter => FmuCausality::Parameter,
        }
    }
}

/// What an FMU variable is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmuKind {
    /// A variable of the [`VariableTable`] (time, outputs, inputs).
    Var(Var),
    /// A real parameter.
    Param(ParamKey),
    /// A string constant.
    Str(StrKey),
}

/// One FMU variable.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuVariable {
    pub name: String,
    pub kind: FmuKind,
    pub causality: FmuCausality,
    pub unit: &'static str,
    pub description: String,
}

impl FmuVariable {
    /// A Real variable (not a String, not an Enumeration).
    pub fn is_real(&self) -> bool {
        !matches!(self.kind, FmuKind::Str(_)) && self.enumeration().is_none()
    }

    /// The Enumeration type of an Enumeration parameter.
    pub fn enumeration(&self) -> Option<&'static Enumeration> {
        match self.kind {
            FmuKind::Param(k) => k.enumeration(),
            _ => None,
        }
    }
}

/// All FMU variables; the value reference of a variable is its index.
#[derive(Debug, Clone)]
pub struct FmuTable {
    pub variables: Vec<FmuVariable>,
}

impl FmuTable {
    /// The [`VariableTable`] of the model, then the parameters it uses
    /// ([`ParamKey::used_by`]), then the string constants.
    pub fn new(model: &Model) -> FmuTable {
        let mut variables: Vec<FmuVariable> = VariableTable::new(model)
            .variables
            .into_iter()
            .map(|v| FmuVariable {
                name: v.name,
                kind: FmuKind::Var(v.var),
                causality: v.causality.into(),
                unit: v.unit,
                description: v.description,
            })
            .collect();
        for p in parameters(&model.spec)
            .into_iter()
            .filter(|p| p.key.used_by(model))
        {
            variables.push(FmuVariable {
                name: p.name,
                kind: FmuKind::Param(p.key),
                causality: FmuCausality::Parameter,
                unit: p.unit,
                description: p.description,
            });
        }
        for (key, name, desc) in [
            (StrKey::ModelName, "info.model_name", "Name of the model"),
            (
                StrKey::EngineVersion,
                "info.engine_version",
                "Version of the gyroflex engine inside the FMU",
            ),
        ] {
            variables.push(FmuVariable {
                name: name.into(),
                kind: FmuKind::Str(key),
                causality: FmuCausality::Local,
                unit: "",
                description: desc.into(),
            });
        }
        FmuTable { variables }
    }

    pub fn find(&self, name: &str) -> Option<usize> {
        self.variables.iter().position(|v| v.name == name)
    }

    /// Value references of the outputs, in order.
    pub fn outputs(&self) -> impl Iterator<Item = (usize, &FmuVariable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == FmuCausality::Output)
    }

    pub fn inputs(&self) -> impl Iterator<Item = (usize, &FmuVariable)> {
        self.variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == FmuCausality::Input)
    }

    pub fn params(&self) -> impl Iterator<Item = (usize, ParamKey, &FmuVariable)> {
        self.variables
            .iter()
            .enumerate()
            .filter_map(|(i, v)| match v.kind {
                FmuKind::Param(k) => Some((i, k, v)),
                _ => None,
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_set_then_get_round_trips_and_rebuilds() {
        let model = crate::examples::builtin().unwrap();
        let mut spec = model.spec.clone();
        let ps = parameters(&spec);
        assert!(ps.iter().any(|p| p.name == "cmg1.Omega0"));
        assert!(ps.iter().any(|p| p.name == "bus.joint.q0[4]"));
        for (i, p) in ps.iter().enumerate() {
            let v = p.key.get(&spec);
            let new = if p.key.enumeration().is_some() {
                1.0
            } else if v.is_finite() && v < NO_TORQUE_LIMIT {
                v * 1.25 + 0.5
            } else {
                3.0
            };
            p.key.set(&mut spec, new);
            assert_eq!(p.key.get(&spec), new, "parameter {i} {}", p.name);
            p.key.set(&mut spec, v);
        }
        let m2 = Model::from_spec(&spec).unwrap();
        assert_eq!(m2.devices[0].omega0, 600.0);
        ParamKey::Omega0(0).set(&mut spec, 123.0);
        let m3 = Model::from_spec(&spec).unwrap();
        assert_eq!(m3.devices[0].omega0, 123.0);
    }

    #[test]
    fn formulation_parameter_maps_the_three_codes_and_refuses_others() {
        let model = crate::examples::builtin().unwrap();
        let mut spec = model.spec.clone();
        let key = ParamKey::SolverFormulation;
        assert_eq!(key.get(&spec), 2.0, "the default is auto");
        let codes = [
            (0.0, Formulation::Global),
            (1.0, Formulation::Recursive),
            (2.0, Formulation::Auto),
        ];
        for (code, f) in codes {
            key.set(&mut spec, code);
            assert_eq!(spec.solver.formulation, f);
            assert_eq!(key.get(&spec), code);
            assert_eq!(
                Model::from_spec(&spec).unwrap().solver.formulation,
                f,
                "the rebuilt model carries the choice"
            );
        }
        for bad in [-1.0, 0.5, 3.0, f64::NAN] {
            let e = key.check_value(bad).unwrap_err();
            assert!(e.starts_with("solver.formulation: expected 0"), "{e}");
        }
        assert!(ParamKey::SolverStep.check_value(-1.0).is_ok());
        assert!(ParamKey::SolverStep.check_value(f64::NAN).is_err());
        assert!(ParamKey::SolverStep.check_value(f64::INFINITY).is_err());
        assert!(ParamKey::WheelTorqueLimit(0)
            .check_value(f64::INFINITY)
            .is_ok());
        assert!(ParamKey::WheelTorqueLimit(0).check_value(f64::NAN).is_err());
        let e = key.check_value(0.5).unwrap_err();
        assert_eq!(
            e,
            "solver.formulation: expected 0 (global), 1 (recursive) or 2 (auto), found 0.5"
        );
        let p = parameters(&spec);
        let p = p.iter().find(|p| p.name == "solver.formulation").unwrap();
        assert_eq!(p.key, key);
    }

    /// Flexible-body parameters: every one round-trips; a single damping
    /// ratio is expanded to one per mode when one mode's is set; a beam
    /// property regenerates the modes (bending frequency ∝ √EI); `eta0`
    /// becomes the initial state.
    #[test]
    fn flexible_body_parameters_round_trip_and_rebuild_the_modes() {
        let path = crate::examples::example_model_files()
            .into_iter()
            .find(|p| p.ends_with("bus_4vscmg_flex_arrays.toml"))
            .unwrap();
        let model = Model::from_file(&path).unwrap();
        let mut spec = model.spec.clone();
        let ps = parameters(&spec);
        let flex: Vec<_> = ps.iter().filter(|p| p.name.contains(".flex.")).collect();
        // Two arrays × (4 eta0 + 4 eta_dot0 + 4 damping ratios + 7 beam properties).
        assert_eq!(flex.len(), 2 * (3 * 4 + 7));
        for p in &flex {
            let v = p.key.get(&spec);
            p.key.set(&mut spec, v * 1.25 + 0.5);
            assert_eq!(p.key.get(&spec), v * 1.25 + 0.5, "{}", p.name);
            p.key.set(&mut spec, v);
        }
        let b = spec
            .bodies
            .iter()
            .position(|b| b.name == "array_left")
            .unwrap();
        spec.bodies[b].flex.as_mut().unwrap().damping_ratio = Some(vec![0.01]);
        ParamKey::FlexDampingRatio(b, 1).set(&mut spec, 0.02);
        assert_eq!(
            spec.bodies[b]
                .flex
                .as_ref()
                .unwrap()
                .damping_ratio
                .as_deref(),
            Some(&[0.01, 0.02, 0.01, 0.01][..])
        );
        let k_ei = BEAM_PROPERTIES
            .iter()
            .position(|(n, ..)| *n == "EI_y")
            .unwrap();
        let k_ez = BEAM_PROPERTIES
            .iter()
            .position(|(n, ..)| *n == "EI_z")
            .unwrap();
        for k in [k_ei, k_ez] {
            let ei = ParamKey::BeamProperty(b, k).get(&spec);
            ParamKey::BeamProperty(b, k).set(&mut spec, 4.0 * ei);
        }
        ParamKey::FlexEta0(b, 2).set(&mut spec, 0.03);
        let m2 = Model::from_spec(&spec).unwrap();
        let j = m2
            .bodies
            .iter()
            .position(|x| x.name == "array_left")
            .unwrap();
        let (f1, f2) = (
            model.bodies[j].flex.as_ref().unwrap(),
            m2.bodies[j].flex.as_ref().unwrap(),
        );
        // All bending stiffnesses ×4: the first (bending) frequency ×2, to
        // the eigensolver's round-off (bound 1e-9).
        assert!((f2.omega[0] / f1.omega[0] - 2.0).abs() < 1e-9);
        let x = crate::system::State::initial(&m2).x;
        assert_eq!(x[f2.q_offset + 2], 0.03);
    }

    #[test]
    fn absent_optional_lists_read_as_builder_defaults() {
        let model = crate::examples::builtin().unwrap();
        let mut spec = model.spec.clone();
        spec.bodies[0].joint.q0 = None;
        assert_eq!(ParamKey::JointQ0(0, 3).get(&spec), 1.0);
        assert_eq!(ParamKey::JointQ0(0, 0).get(&spec), 0.0);
        ParamKey::JointQ0(0, 0).set(&mut spec, 2.0);
        assert_eq!(
            spec.bodies[0].joint.q0.as_deref(),
            Some(&[2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0][..])
        );
    }

    #[test]
    fn fmu_table_names_are_unique() {
        for path in crate::examples::example_model_files() {
            let m = Model::from_file(&path).unwrap();
            let t = FmuTable::new(&m);
            let mut names: Vec<&str> = t.variables.iter().map(|v| v.name.as_str()).collect();
            names.sort();
            let n = names.len();
            names.dedup();
            assert_eq!(names.len(), n);
        }
    }

    #[test]
    fn method_parameter_maps_its_three_items_and_refuses_others() {
        let model = crate::examples::builtin().unwrap();
        let mut spec = model.spec.clone();
        let key = ParamKey::SolverMethod;
        assert_eq!(key.get(&spec), 2.0, "the example uses dop853");
        for (word, value, _) in METHOD_TYPE.items {
            key.set(&mut spec, f64::from(*value));
            assert_eq!(spec.solver.method.name(), *word);
            assert_eq!(key.get(&spec), f64::from(*value));
            assert_eq!(Model::from_spec(&spec).unwrap().solver.method.name(), *word);
        }
        for bad in [-1.0, 0.5, 3.0, f64::NAN, f64::INFINITY] {
            let e = key.check_value(bad).unwrap_err();
            assert!(
                e.starts_with("solver.method: expected 0 (rk4), 1 (dopri5) or 2 (dop853), found"),
                "{e}"
            );
        }
        // Every word of the file's enums is an item, and nothing else.
        let words = |e: &Enumeration| e.items.iter().map(|i| i.0).collect::<Vec<_>>();
        let methods: Vec<&str> = Method::ALL.iter().map(|m| m.name()).collect();
        let formulations: Vec<&str> = Formulation::ALL.iter().map(|f| f.name()).collect();
        assert_eq!(words(&METHOD_TYPE), methods);
        assert_eq!(words(&FORMULATION_TYPE), formulations);
    }

    /// A servo's settings are FMU parameters only for a motor under servo
    /// control: none on a torque-driven device (`bus_4vscmg`), the gimbal's
    /// and the wheel's on a servo VSCMG, only the wheel's on a servo
    /// reaction wheel (`space_structure_control`).
    #[test]
    fn servo_parameters_only_for_motors_under_servo_control() {
        for path in crate::examples::example_model_files() {
            let m = Model::from_file(&path).unwrap();
            let t = FmuTable::new(&m);
            for (d, dev) in m.devices.iter().enumerate() {
                let has = |field: &str| t.find(&format!("{}.servo.{field}", dev.name)).is_some();
                for field in ["gimbal_bandwidth", "gimbal_torque_limit"] {
                    assert_eq!(
                        has(field),
                        dev.gimbal == Channel::Servo,
                        "{}: {d}",
                        path.display()
                    );
                }
                for field in ["wheel_bandwidth", "wheel_torque_limit"] {
                    assert_eq!(
                        has(field),
                        dev.wheel == Channel::Servo,
                        "{}: {d}",
                        path.display()
                    );
                }
            }
        }
        let m = crate::examples::builtin().unwrap();
        assert!(m.devices.iter().all(|d| d.wheel == Channel::Torque));
        let t = FmuTable::new(&m);
        assert!(!t.variables.iter().any(|v| v.name.contains(".servo.")));
        assert!(parameters(&m.spec)
            .iter()
            .any(|p| p.name == "cmg1.servo.wheel_torque_limit"));
    }

    /// No parameter reads as infinite or NaN: a torque limit the model
    /// leaves at `inf` reads as [`NO_TORQUE_LIMIT`].
    #[test]
    fn no_parameter_reads_infinite() {
        for path in crate::examples::example_model_files() {
            let m = Model::from_file(&path).unwrap();
            for (_, k, v) in FmuTable::new(&m).params() {
                assert!(k.get(&m.spec).is_finite(), "{}: {}", path.display(), v.name);
            }
        }
        let m = crate::examples::builtin().unwrap();
        assert!(m.spec.vscmgs[0].servo.wheel_torque_limit.is_infinite());
        assert_eq!(ParamKey::WheelTorqueLimit(0).get(&m.spec), NO_TORQUE_LIMIT);
        // The limit clamps no finite torque: the servo law reads it as none.
        let servo = crate::system::drive::servo;
        for (j, bw, cmd) in [(2.0, 50.0, 300.0), (1e-3, 1e6, -1e290)] {
            assert_eq!(
                servo(j, bw, NO_TORQUE_LIMIT, cmd, 0.0),
                servo(j, bw, f64::INFINITY, cmd, 0.0)
            );
        }
    }
}
