//! Validation of a [`ModelFile`] and numbering of its bodies so that
//! `c(j) < j` (docs/conventions.md §1), giving the immutable [`Model`].

use super::error::{check_finite, err, ModelError};
use super::flex_build::build_flex;
use super::schema::{
    DeviceKind, DriveMode, FrameSpec, JointKind, JointSpec, ModelFile, ServoSpec, SimulationSpec,
    SolverSpec,
};
use crate::flex::body::FlexBody;
use crate::math::rotation::{quat_norm, quat_to_matrix, Quat};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

/// Relative tolerance on unit vectors, unit quaternions and perpendicularity
/// in model files: loose enough for values typed to 7 digits, tight enough to
/// catch a wrong axis.
const UNIT_TOL: f64 = 1e-6;

/// A hinge, with its constant geometry resolved.
#[derive(Debug, Clone)]
pub struct Joint {
    pub kind: JointKind,
    /// Axis in `F_{j-}` (meaning per kind, see the schema).
    pub axis: Vector3<f64>,
    /// Second axis (universal: in the intermediate frame; planar: first
    /// in-plane direction).
    pub axis2: Vector3<f64>,
    /// Third direction `axis × axis2` (planar: second in-plane direction).
    pub axis3: Vector3<f64>,
    /// Origin of `F_{j-}` in the parent's frame.
    pub r_FmP_P: Vector3<f64>,
    /// Orientation of `F_{j-}` relative to the parent: `v_P = C v_Fm`.
    pub q_P_Fm: Quat,
    pub C_P_Fm: Matrix3<f64>,
    /// Origin of `F_j` in this body's frame.
    pub r_FB_B: Vector3<f64>,
    /// Orientation of `F_j` relative to this body: `v_B = C v_F`.
    pub q_B_F: Quat,
    pub C_B_F: Matrix3<f64>,
    pub nq: usize,
    pub nu: usize,
    pub q0: Vec<f64>,
    pub u0: Vec<f64>,
    /// Per speed index.
    pub stiffness: Vec<f64>,
    /// Per coordinate (quaternion entries unused).
    pub rest: Vec<f64>,
    pub damping: Vec<f64>,
    pub actuated: bool,
    /// Node of the flexible parent that carries `F_{j-}`, if any.
    pub parent_node: Option<usize>,
}

impl Joint {
    /// Number of coordinates and speeds of a hinge kind.
    pub fn dims(kind: JointKind) -> (usize, usize) {
        match kind {
            JointKind::Fixed => (0, 0),
            JointKind::Revolute | JointKind::Prismatic => (1, 1),
            JointKind::Cylindrical | JointKind::Universal => (2, 2),
            JointKind::Planar => (3, 3),
            JointKind::Spherical => (4, 3),
            JointKind::Free => (7, 6),
        }
    }

    /// Offset of the quaternion within the hinge's coordinates, if any.
    pub fn quat_offset(&self) -> Option<usize> {
        match self.kind {
            JointKind::Spherical => Some(0),
            JointKind::Free => Some(3),
            _ => None,
        }
    }

    /// Offset of the three rotational speeds of a quaternion hinge.
    pub fn rot_speed_offset(&self) -> Option<usize> {
        match self.kind {
            JointKind::Spherical => Some(0),
            JointKind::Free => Some(3),
            _ => None,
        }
    }
}

/// A body of the tree, numbered so that its parent comes first.
#[derive(Debug, Clone)]
pub struct Body {
    pub name: String,
    /// Index of the parent body, `None` for the ground.
    pub parent: Option<usize>,
    /// Mass including the devices mounted on it [kg].
    pub mass: f64,
    /// Centre of mass in the body frame, including the devices' masses.
    pub r_CB_B: Vector3<f64>,
    /// Inertia about the centre of mass (body frame), including the
    /// devices' point masses but not their rotational inertia (which depends
    /// on the gimbal angle and is added at run time).
    pub I_C_B: Matrix3<f64>,
    pub joint: Joint,
    /// Offsets of this hinge's coordinates in `q` and speeds in `u`.
    pub q_offset: usize,
    pub u_offset: usize,
    /// Speed indices that move this body (its and its ancestors' hinges),
    /// ascending.
    pub support: Vec<usize>,
    pub external_load: bool,
    /// Indices of the devices mounted on this body.
    pub devices: Vec<usize>,
    /// Position in the model file's list of bodies.
    pub file_index: usize,
    /// Modal data; `None` for a rigid body.
    pub flex: Option<FlexBody>,
}

/// How one motor channel of a device (gimbal or wheel) is driven.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channel {
    /// The motor torque is an input; the rate is a state.
    Torque,
    /// A rate loop turns a command into the motor torque.
    Servo,
    /// The rate (gimbal) or acceleration (wheel) is an input; the torque
    /// required is an output.
    Prescribed,
    /// The rate is held (gimbal at rest, wheel at constant speed); the torque
    /// required is an output.
    Locked,
}

impl Channel {
    /// Whether the channel's acceleration is known (kinematic) rather than
    /// solved for.
    pub fn is_kinematic(self) -> bool {
        matches!(self, Channel::Prescribed | Channel::Locked)
    }
}

/// A VSCMG (or a degenerate form of one).
#[derive(Debug, Clone)]
pub struct Device {
    pub name: String,
    pub body: usize,
    /// Mounting point in the body frame.
    pub r_NB_B: Vector3<f64>,
    /// Gimbal axis ĝ, spin axis ŝ0 and transverse axis t̂0 = ĝ × ŝ0, body frame.
    pub g_B: Vector3<f64>,
    pub s0_B: Vector3<f64>,
    pub t0_B: Vector3<f64>,
    pub mass: f64,
    pub i_gs: f64,
    pub i_gt: f64,
    pub i_gg: f64,
    pub i_ws: f64,
    pub i_wt: f64,
    /// `J_s = I_Gs + I_Ws`, `J_t = I_Gt + I_Wt`, `J_g = I_Gg + I_Wt` (docs/derivation.md §5, eq. (5.2)).
    pub j_s: f64,
    pub j_t: f64,
    pub j_g: f64,
    pub gamma0: f64,
    pub gamma_dot0: f64,
    pub omega0: f64,
    pub kind: DeviceKind,
    pub drive: DriveMode,
    pub gimbal: Channel,
    pub wheel: Channel,
    pub servo: ServoSpec,
    /// Node of a flexible body it sits on (`None`: a rigid point).
    pub node: Option<usize>,
}

/// The immutable system description.
#[derive(Debug, Clone)]
pub struct Model {
    pub name: String,
    pub description: String,
    pub bodies: Vec<Body>,
    pub devices: Vec<Device>,
    pub gravity: Vector3<f64>,
    pub nq: usize,
    pub nu: usize,
    pub simulation: SimulationSpec,
    pub solver: SolverSpec,
    /// The specification it was built from (parameters are edited there and
    /// the model rebuilt).
    pub spec: ModelFile,
}

impl Model {
    pub fn n_devices(&self) -> usize {
        self.devices.len()
    }

    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Builds a model from a parsed specification.
    pub fn from_spec(spec: &ModelFile) -> Result<Model, ModelError> {
        build(spec)
    }
}

/// `v` is finite and `> 0` (false for NaN).
fn positive_finite(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// The file's spelling of a hinge kind.
fn joint_name(k: JointKind) -> &'static str {
    match k {
        JointKind::Fixed => "fixed",
        JointKind::Revolute => "revolute",
        JointKind::Prismatic => "prismatic",
        JointKind::Cylindrical => "cylindrical",
        JointKind::Universal => "universal",
        JointKind::Planar => "planar",
        JointKind::Spherical => "spherical",
        JointKind::Free => "free",
    }
}

/// The file's spelling of a device kind.
fn kind_name(k: DeviceKind) -> &'static str {
    match k {
        DeviceKind::Vscmg => "vscmg",
        DeviceKind::ReactionWheel => "reaction_wheel",
        DeviceKind::Sgcmg => "sgcmg",
        DeviceKind::MomentumWheel => "momentum_wheel",
    }
}

/// The file's spelling of a drive mode.
fn drive_name(d: DriveMode) -> &'static str {
    match d {
        DriveMode::Torque => "torque",
        DriveMode::Servo => "servo",
        DriveMode::Prescribed => "prescribed",
    }
}

/// Layout of a hinge's coordinates (`q0`, `rest`) and speeds (`u0`,
/// `stiffness`, `damping`), for messages.
fn layout(kind: JointKind, coordinates: bool) -> &'static str {
    match (kind, coordinates) {
        (JointKind::Fixed, _) => "none",
        (JointKind::Revolute, _) => "[angle]",
        (JointKind::Prismatic, _) => "[displacement]",
        (JointKind::Cylindrical, _) => "[angle, displacement]",
        (JointKind::Universal, _) => "[angle about axis, angle about axis2]",
        (JointKind::Planar, _) => "[along axis2, along axis x axis2, angle about axis]",
        (JointKind::Spherical, true) => "[q0, q1, q2, q3]",
        (JointKind::Spherical, false) => "[wx, wy, wz]",
        (JointKind::Free, true) => "[x, y, z, q0, q1, q2, q3]",
        (JointKind::Free, false) => "[vx, vy, vz, wx, wy, wz]",
    }
}

fn fmt_vec(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("[{}]", parts.join(", "))
}

/// A unit vector: finite, non-zero, norm 1 within [`UNIT_TOL`].
fn unit_vector(path: &str, v: [f64; 3]) -> Result<Vector3<f64>, ModelError> {
    check_finite(path, &v)?;
    let n = Vector3::from(v).norm();
    if n == 0.0 {
        return Err(err(path, "expected a unit vector, found the zero vector"));
    }
    if (n - 1.0).abs() > UNIT_TOL {
        return Err(err(
            path,
            format!(
                "expected a unit vector, found {} with norm {n}",
                fmt_vec(&v)
            ),
        ));
    }
    Ok(Vector3::from(v) / n)
}

fn unit_quat(path: &str, q: [f64; 4]) -> Result<Quat, ModelError> {
    check_finite(path, &q)?;
    let n = quat_norm(&q);
    if (n - 1.0).abs() > UNIT_TOL {
        return Err(err(
            path,
            format!(
                "expected a unit quaternion (scalar first), found {} with norm {n}",
                fmt_vec(&q)
            ),
        ));
    }
    Ok([q[0] / n, q[1] / n, q[2] / n, q[3] / n])
}

/// Names become parts of FMI structured names: `[A-Za-z_][A-Za-z0-9_]*`.
fn check_name(path: &str, name: &str) -> Result<(), ModelError> {
    let mut chars = name.chars();
    let ok = match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {
            chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
        }
        _ => false,
    };
    if !ok {
        return Err(err(
            path,
            format!(
                "expected a name of letters, digits and '_' starting with a letter, found \"{name}\""
            ),
        ));
    }
    if name == "ground" || name == "system" {
        return Err(err(
            path,
            format!("expected a name other than the reserved \"{name}\""),
        ));
    }
    Ok(())
}

/// Inertia tensor from its diagonal and products; positive definite and
/// satisfying the triangle inequality of principal moments.
fn inertia_tensor(path: &str, diag: [f64; 3], prod: [f64; 3]) -> Result<Matrix3<f64>, ModelError> {
    check_finite(&format!("{path}.inertia"), &diag)?;
    check_finite(&format!("{path}.inertia_products"), &prod)?;
    let i = Matrix3::new(
        diag[0], prod[0], prod[1], prod[0], diag[1], prod[2], prod[1], prod[2], diag[2],
    );
    let eig = SymmetricEigen::new(i).eigenvalues;
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    let scale = a.abs() + b.abs() + c.abs();
    if a <= 0.0 || b <= 0.0 || c <= 0.0 {
        return Err(err(
            format!("{path}.inertia"),
            format!(
                "expected a positive definite inertia tensor, found principal moments {}",
                fmt_vec(&[a, b, c])
            ),
        ));
    }
    let tol = 1e-12 * scale;
    if a > b + c + tol || b > a + c + tol || c > a + b + tol {
        return Err(err(
            format!("{path}.inertia"),
            format!(
                "expected principal moments satisfying the triangle inequality (each at most the sum of the other two), found {}",
                fmt_vec(&[a, b, c])
            ),
        ));
    }
    Ok(i)
}

/// "1 value", "3 values".
fn values(n: usize) -> String {
    if n == 1 {
        "1 value".into()
    } else {
        format!("{n} values")
    }
}

/// A per-coordinate (`coordinates`) or per-speed list of a hinge of `kind`
/// with `n` entries.
fn vec_len(
    path: &str,
    v: &Option<Vec<f64>>,
    n: usize,
    kind: JointKind,
    coordinates: bool,
) -> Result<Vec<f64>, ModelError> {
    match v {
        None => Ok(vec![0.0; n]),
        Some(v) => {
            if v.len() != n {
                return Err(err(
                    path,
                    format!(
                        "expected {} {} for a {} hinge, found {}",
                        values(n),
                        layout(kind, coordinates),
                        joint_name(kind),
                        values(v.len())
                    ),
                ));
            }
            check_finite(path, v)?;
            Ok(v.clone())
        }
    }
}

fn frame(path: &str, f: &FrameSpec) -> Result<(Vector3<f64>, Quat), ModelError> {
    check_finite(&format!("{path}.position"), &f.position)?;
    let q = unit_quat(&format!("{path}.orientation"), f.orientation)?;
    Ok((Vector3::from(f.position), q))
}

/// A unit vector perpendicular to `a`.
fn any_perpendicular(a: &Vector3<f64>) -> Vector3<f64> {
    let trial = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    (trial - a * a.dot(&trial)).normalize()
}

fn build_joint(path: &str, j: &JointSpec) -> Result<Joint, ModelError> {
    let (nq, nu) = Joint::dims(j.kind);
    let axis = match j.axis {
        Some(a) => unit_vector(&format!("{path}.axis"), a)?,
        None => Vector3::z(),
    };
    let needs_axis2 = j.kind == JointKind::Universal;
    let axis2 = match (j.axis2, needs_axis2) {
        (Some(a), _) => {
            let a2 = unit_vector(&format!("{path}.axis2"), a)?;
            if a2.dot(&axis).abs() > UNIT_TOL {
                return Err(err(
                    format!("{path}.axis2"),
                    format!(
                        "expected a direction perpendicular to axis, found a cosine of {} between them",
                        a2.dot(&axis)
                    ),
                ));
            }
            a2
        }
        (None, true) => {
            return Err(err(
                format!("{path}.axis2"),
                "expected the second axis of a universal hinge, found none",
            ))
        }
        (None, false) => any_perpendicular(&axis),
    };
    let axis3 = axis.cross(&axis2);
    let (r_FmP_P, q_P_Fm) = frame(&format!("{path}.parent_frame"), &j.parent_frame)?;
    let (r_FB_B, q_B_F) = frame(&format!("{path}.child_frame"), &j.child_frame)?;

    let mut default_q0 = vec![0.0; nq];
    if let Some(off) = match j.kind {
        JointKind::Spherical => Some(0),
        JointKind::Free => Some(3),
        _ => None,
    } {
        default_q0[off] = 1.0;
    }
    let q0 = match &j.q0 {
        None => default_q0,
        Some(_) => vec_len(&format!("{path}.q0"), &j.q0, nq, j.kind, true)?,
    };
    let quat_off = match j.kind {
        JointKind::Spherical => Some(0),
        JointKind::Free => Some(3),
        _ => None,
    };
    let mut q0 = q0;
    if let Some(off) = quat_off {
        let q = unit_quat(
            &format!("{path}.q0"),
            [q0[off], q0[off + 1], q0[off + 2], q0[off + 3]],
        )
        .map_err(|e| {
            if off == 0 {
                e
            } else {
                ModelError {
                    message: e.message.replacen(
                        "a unit quaternion",
                        &format!("a unit quaternion in entries {}..{}", off + 1, off + 4),
                        1,
                    ),
                    ..e
                }
            }
        })?;
        q0[off..off + 4].copy_from_slice(&q);
    }
    let u0 = vec_len(&format!("{path}.u0"), &j.u0, nu, j.kind, false)?;
    let stiffness = vec_len(
        &format!("{path}.stiffness"),
        &j.stiffness,
        nu,
        j.kind,
        false,
    )?;
    let damping = vec_len(&format!("{path}.damping"), &j.damping, nu, j.kind, false)?;
    let rest = vec_len(&format!("{path}.rest"), &j.rest, nq, j.kind, true)?;
    for (name, v) in [("stiffness", &stiffness), ("damping", &damping)] {
        if let Some(x) = v.iter().find(|x| **x < 0.0) {
            return Err(err(
                format!("{path}.{name}"),
                format!("expected values >= 0, found {x}"),
            ));
        }
    }
    if let Some(off) = quat_off {
        // Rotational spring on a quaternion hinge: torque −k θ with θ the
        // rotation vector, conservative only when isotropic (eq. (3.5)).
        let rot_off = if j.kind == JointKind::Free { 3 } else { 0 };
        let k = &stiffness[rot_off..rot_off + 3];
        if k.iter().any(|x| (x - k[0]).abs() > 1e-12 * k[0].abs()) {
            return Err(err(
                format!("{path}.stiffness"),
                format!(
                    "expected equal stiffness on the three rotational speeds of a quaternion hinge (an isotropic spring), found {}",
                    fmt_vec(k)
                ),
            ));
        }
        if rest[off..off + 4].iter().any(|x| *x != 0.0) && j.rest.is_some() {
            return Err(err(
                format!("{path}.rest"),
                "expected 0 for the quaternion entries (rotational springs rest at the identity), found non-zero values",
            ));
        }
    }
    let actuated = j.actuated.unwrap_or(j.kind != JointKind::Free);
    Ok(Joint {
        kind: j.kind,
        axis,
        axis2,
        axis3,
        r_FmP_P,
        C_P_Fm: quat_to_matrix(&q_P_Fm),
        q_P_Fm,
        r_FB_B,
        C_B_F: quat_to_matrix(&q_B_F),
        q_B_F,
        nq,
        nu,
        q0,
        u0,
        stiffness,
        rest,
        damping,
        actuated,
        parent_node: None,
    })
}

/// Orders bodies so that every parent precedes its children, keeping file
/// order where the tree allows; reports unknown parents and cycles.
fn topological_order(spec: &ModelFile) -> Result<Vec<usize>, ModelError> {
    let n = spec.bodies.len();
    let index_of = |name: &str| spec.bodies.iter().position(|b| b.name == name);
    let mut parent = vec![None; n];
    for (i, b) in spec.bodies.iter().enumerate() {
        if b.parent == "ground" {
            continue;
        }
        match index_of(&b.parent) {
            Some(p) if p == i => {
                return Err(err(
                    format!("body[{i}].parent"),
                    format!(
                        "expected another body or \"ground\", found the body itself (\"{}\")",
                        b.parent
                    ),
                ))
            }
            Some(p) => parent[i] = Some(p),
            None => {
                let known: Vec<&str> = spec.bodies.iter().map(|b| b.name.as_str()).collect();
                return Err(err(
                    format!("body[{i}].parent"),
                    format!(
                        "expected \"ground\" or one of the bodies [{}], found \"{}\"",
                        known.join(", "),
                        b.parent
                    ),
                ));
            }
        }
    }
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let before = order.len();
        for i in 0..n {
            if !placed[i] && parent[i].is_none_or(|p| placed[p]) {
                placed[i] = true;
                order.push(i);
            }
        }
        if order.len() == before {
            // Every unplaced body lies on or below a cycle: walk up from one.
            let start = (0..n).find(|i| !placed[*i]).unwrap_or(0);
            let mut seen = vec![start];
            let mut cur = start;
            while let Some(p) = parent[cur] {
                if let Some(pos) = seen.iter().position(|&s| s == p) {
                    let cyc: Vec<&str> = seen[pos..]
                        .iter()
                        .chain(std::iter::once(&p))
                        .map(|&k| spec.bodies[k].name.as_str())
                        .collect();
                    return Err(err(
                        format!("body[{}].parent", seen[pos]),
                        format!(
                            "expected a tree rooted at \"ground\", found the cycle {}",
                            cyc.join(" -> ")
                        ),
                    ));
                }
                seen.push(p);
                cur = p;
            }
            return Err(err(
                "body",
                "expected a tree rooted at \"ground\", found a cycle",
            ));
        }
    }
    Ok(order)
}

fn build(spec: &ModelFile) -> Result<Model, ModelError> {
    // The model name is the FMU's modelIdentifier too: the same rule as
    // for the names of bodies and devices applies.
    check_name("name", &spec.name)?;
    check_finite("gravity", &spec.gravity)?;
    let sim = &spec.simulation;
    check_finite("simulation.t_start", &[sim.t_start])?;
    check_finite("simulation.t_end", &[sim.t_end])?;
    check_finite("simulation.dt_out", &[sim.dt_out])?;
    if sim.t_end <= sim.t_start {
        return Err(err(
            "simulation.t_end",
            format!(
                "expected a value > t_start = {}, found {}",
                sim.t_start, sim.t_end
            ),
        ));
    }
    if sim.dt_out <= 0.0 {
        return Err(err(
            "simulation.dt_out",
            format!("expected a value > 0, found {}", sim.dt_out),
        ));
    }
    let sol = &spec.solver;
    for (name, v) in [
        ("step", sol.step),
        ("rtol", sol.rtol),
        ("atol", sol.atol),
        ("max_step", sol.max_step),
        ("min_step", sol.min_step),
    ] {
        if !positive_finite(v) {
            return Err(err(
                format!("solver.{name}"),
                format!("expected a finite value > 0, found {v}"),
            ));
        }
    }
    if spec.bodies.is_empty() {
        return Err(err("body", "expected at least one body, found none"));
    }

    // Names: valid and unique across bodies and devices.
    let mut names: Vec<(&str, String)> = Vec::new();
    for (i, b) in spec.bodies.iter().enumerate() {
        let p = format!("body[{i}].name");
        check_name(&p, &b.name)?;
        if let Some((_, first)) = names.iter().find(|(n, _)| *n == b.name) {
            return Err(err(
                p,
                format!(
                    "expected a unique name, found \"{}\" already used at {first}",
                    b.name
                ),
            ));
        }
        names.push((&b.name, p));
    }
    for (i, d) in spec.vscmgs.iter().enumerate() {
        let p = format!("vscmg[{i}].name");
        check_name(&p, &d.name)?;
        if let Some((_, first)) = names.iter().find(|(n, _)| *n == d.name) {
            return Err(err(
                p,
                format!(
                    "expected a unique name, found \"{}\" already used at {first}",
                    d.name
                ),
            ));
        }
        names.push((&d.name, p));
    }

    let order = topological_order(spec)?;
    let mut new_index = vec![0usize; spec.bodies.len()];
    for (new, &old) in order.iter().enumerate() {
        new_index[old] = new;
    }

    // Flexible data per file body (devices and child hinges attach to nodes).
    let mut flex_of: Vec<Option<FlexBody>> = Vec::with_capacity(spec.bodies.len());
    for (i, b) in spec.bodies.iter().enumerate() {
        flex_of.push(match &b.flex {
            Some(f) => Some(build_flex(
                &format!("body[{i}]"),
                f,
                &Vector3::from(b.joint.child_frame.position),
            )?),
            None => None,
        });
    }

    // Devices first (their masses augment the bodies).
    let mut devices = Vec::with_capacity(spec.vscmgs.len());
    for (i, d) in spec.vscmgs.iter().enumerate() {
        let p = format!("vscmg[{i}]");
        let body_old = spec
            .bodies
            .iter()
            .position(|b| b.name == d.body)
            .ok_or_else(|| {
                let known: Vec<&str> = spec.bodies.iter().map(|b| b.name.as_str()).collect();
                err(
                    format!("{p}.body"),
                    format!(
                        "expected the name of one of the bodies [{}], found \"{}\"",
                        known.join(", "),
                        d.body
                    ),
                )
            })?;
        check_finite(&format!("{p}.position"), &d.position)?;
        // A device on a flexible body's node sits at the node.
        let (node, position) = match &d.node {
            None => (None, Vector3::from(d.position)),
            Some(name) => {
                let fb = flex_of[body_old].as_ref().ok_or_else(|| {
                    err(format!("{p}.node"), format!("expected no node on the rigid body \"{}\" (nodes belong to flexible bodies), found \"{name}\"", d.body))
                })?;
                let k = fb.node_index(name).ok_or_else(|| {
                    err(
                        format!("{p}.node"),
                        format!(
                            "expected the name of a node of \"{}\", found \"{name}\"",
                            d.body
                        ),
                    )
                })?;
                if d.position != [0.0; 3] {
                    return Err(err(format!("{p}.position"), "expected no position for a device on a node (it sits at the node), found one"));
                }
                (Some(k), fb.nodes[k].r_NB_B)
            }
        };
        let g = unit_vector(&format!("{p}.gimbal_axis"), d.gimbal_axis)?;
        let s0 = unit_vector(&format!("{p}.spin_axis"), d.spin_axis)?;
        if g.dot(&s0).abs() > UNIT_TOL {
            return Err(err(
                format!("{p}.spin_axis"),
                format!(
                    "expected a spin axis perpendicular to gimbal_axis, found a cosine of {} between them",
                    g.dot(&s0)
                ),
            ));
        }
        let s0 = (s0 - g * g.dot(&s0)).normalize();
        for (name, v) in [
            ("mass", d.mass),
            ("I_Gs", d.i_gs),
            ("I_Gt", d.i_gt),
            ("I_Gg", d.i_gg),
            ("I_Wt", d.i_wt),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(err(
                    format!("{p}.{name}"),
                    format!("expected a finite value >= 0, found {v}"),
                ));
            }
        }
        if !positive_finite(d.i_ws) {
            return Err(err(
                format!("{p}.I_Ws"),
                format!("expected a finite rotor spin inertia > 0, found {}", d.i_ws),
            ));
        }
        check_finite(&format!("{p}.gamma0"), &[d.gamma0])?;
        check_finite(&format!("{p}.gamma_dot0"), &[d.gamma_dot0])?;
        check_finite(&format!("{p}.Omega0"), &[d.omega0])?;
        let (gimbal_free, wheel_free) = match d.kind {
            DeviceKind::Vscmg => (true, true),
            DeviceKind::ReactionWheel => (false, true),
            DeviceKind::Sgcmg => (true, false),
            DeviceKind::MomentumWheel => (false, false),
        };
        let active = match d.drive {
            DriveMode::Torque => Channel::Torque,
            DriveMode::Servo => Channel::Servo,
            DriveMode::Prescribed => Channel::Prescribed,
        };
        let gimbal = if gimbal_free { active } else { Channel::Locked };
        let wheel = if wheel_free { active } else { Channel::Locked };
        let j_g = d.i_gg + d.i_wt;
        if gimbal_free && !gimbal.is_kinematic() && j_g <= 0.0 {
            return Err(err(
                format!("{p}.I_Gg"),
                format!(
                    "expected I_Gg + I_Wt > 0 for a gimbal driven by {} (its acceleration is solved for), found I_Gg + I_Wt = {j_g}",
                    drive_name(d.drive)
                ),
            ));
        }
        if !gimbal_free && d.gamma_dot0 != 0.0 {
            return Err(err(
                format!("{p}.gamma_dot0"),
                format!(
                    "expected 0 for a device whose gimbal is locked (kind = \"{}\"), found {}",
                    kind_name(d.kind),
                    d.gamma_dot0
                ),
            ));
        }
        let sv = &d.servo;
        for (name, v) in [
            ("gimbal_bandwidth", sv.gimbal_bandwidth),
            ("wheel_bandwidth", sv.wheel_bandwidth),
        ] {
            if !positive_finite(v) {
                return Err(err(
                    format!("{p}.servo.{name}"),
                    format!("expected a finite bandwidth > 0 [rad/s], found {v}"),
                ));
            }
        }
        for (name, v) in [
            ("gimbal_torque_limit", sv.gimbal_torque_limit),
            ("wheel_torque_limit", sv.wheel_torque_limit),
        ] {
            // +inf (the default) means no limit.
            if v.is_nan() || v <= 0.0 {
                return Err(err(
                    format!("{p}.servo.{name}"),
                    format!("expected a torque limit > 0 [N m] (inf: none), found {v}"),
                ));
            }
        }
        devices.push(Device {
            name: d.name.clone(),
            body: new_index[body_old],
            r_NB_B: position,
            g_B: g,
            s0_B: s0,
            t0_B: g.cross(&s0),
            mass: d.mass,
            i_gs: d.i_gs,
            i_gt: d.i_gt,
            i_gg: d.i_gg,
            i_ws: d.i_ws,
            i_wt: d.i_wt,
            j_s: d.i_gs + d.i_ws,
            j_t: d.i_gt + d.i_wt,
            j_g,
            gamma0: d.gamma0,
            gamma_dot0: if gimbal_free { d.gamma_dot0 } else { 0.0 },
            omega0: d.omega0,
            kind: d.kind,
            drive: d.drive,
            gimbal,
            wheel,
            servo: d.servo.clone(),
            node,
        });
    }

    let mut bodies: Vec<Body> = Vec::with_capacity(order.len());
    let (mut nq, mut nu) = (0, 0);
    for &old in &order {
        let b = &spec.bodies[old];
        let p = format!("body[{old}]");
        let mut flex = flex_of[old].take();
        // A flexible body's rigid part may be empty (its particles carry the mass).
        let rigid_empty = flex.is_some()
            && b.mass == 0.0
            && b.inertia == [0.0; 3]
            && b.inertia_products == [0.0; 3];
        if !rigid_empty && !positive_finite(b.mass) {
            return Err(err(
                format!("{p}.mass"),
                format!("expected a finite mass > 0 [kg], found {}", b.mass),
            ));
        }
        check_finite(&format!("{p}.com"), &b.com)?;
        let i_c = if rigid_empty {
            Matrix3::zeros()
        } else {
            inertia_tensor(&p, b.inertia, b.inertia_products)?
        };
        let mut joint = build_joint(&format!("{p}.joint"), &b.joint)?;
        let parent = if b.parent == "ground" {
            None
        } else {
            let pold = spec.bodies.iter().position(|x| x.name == b.parent).unwrap();
            Some(new_index[pold])
        };
        if let Some(name) = &b.joint.parent_node {
            let jp = format!("{p}.joint.parent_node");
            let pb: &Body = match parent {
                Some(pi) => &bodies[pi],
                None => {
                    return Err(err(
                        jp,
                        format!("expected no node on the ground, found \"{name}\""),
                    ))
                }
            };
            let fb = pb.flex.as_ref().ok_or_else(|| {
                err(
                    &jp,
                    format!(
                        "expected no node on the rigid parent \"{}\", found \"{name}\"",
                        pb.name
                    ),
                )
            })?;
            let k = fb.node_index(name).ok_or_else(|| {
                err(
                    &jp,
                    format!(
                        "expected the name of a node of \"{}\", found \"{name}\"",
                        pb.name
                    ),
                )
            })?;
            if b.joint.parent_frame.position != [0.0; 3] {
                return Err(err(format!("{p}.joint.parent_frame.position"), "expected no position when parent_node is given (F_{j-} sits at the node), found one"));
            }
            joint.r_FmP_P = fb.nodes[k].r_NB_B;
            joint.parent_node = Some(k);
        }
        let idx = bodies.len();
        // Augment with the devices' point masses (docs/derivation.md §5, eq. (5.3)): combined
        // centre of mass and parallel-axis inertia, eq. (5.3). A device on
        // a flexible node is a particle moving with the node instead.
        let my_devices: Vec<usize> = devices
            .iter()
            .enumerate()
            .filter(|(_, d)| d.body == idx)
            .map(|(k, _)| k)
            .collect();
        let rigid_devices: Vec<usize> = my_devices
            .iter()
            .copied()
            .filter(|&k| devices[k].node.is_none())
            .collect();
        if let Some(fb) = flex.as_mut() {
            for &k in &my_devices {
                if let Some(n) = devices[k].node {
                    fb.add_point_mass(n, devices[k].mass);
                }
            }
        }
        let mut m = b.mass;
        let mut first = b.mass * Vector3::from(b.com);
        for &k in &rigid_devices {
            m += devices[k].mass;
            first += devices[k].mass * devices[k].r_NB_B;
        }
        let c = if m > 0.0 { first / m } else { Vector3::zeros() };
        let shift = |mass: f64, r: Vector3<f64>| -> Matrix3<f64> {
            let d = r - c;
            mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose())
        };
        let mut i_tot = i_c + shift(b.mass, Vector3::from(b.com));
        for &k in &rigid_devices {
            i_tot += shift(devices[k].mass, devices[k].r_NB_B);
        }
        let body = Body {
            name: b.name.clone(),
            parent,
            mass: m,
            r_CB_B: c,
            I_C_B: i_tot,
            q_offset: nq,
            u_offset: nu,
            support: Vec::new(),
            external_load: b.external_load,
            devices: my_devices,
            file_index: old,
            joint,
            flex,
        };
        nq += body.joint.nq;
        nu += body.joint.nu;
        bodies.push(body);
    }
    // Modal coordinates follow all hinge coordinates (docs/conventions.md §7).
    for b in bodies.iter_mut() {
        if let Some(f) = b.flex.as_mut() {
            f.q_offset = nq;
            f.u_offset = nu;
            nq += f.n_modes;
            nu += f.n_modes;
        }
    }
    // Supports: the parent's, the parent's modal rates when attached at one
    // of its nodes, and the own hinge's speeds; ascending.
    for j in 0..bodies.len() {
        let mut support = match bodies[j].parent {
            Some(pi) => {
                let pb = &bodies[pi];
                let mut s = pb.support.clone();
                if let (Some(_), Some(f)) = (bodies[j].joint.parent_node, &pb.flex) {
                    s.extend(f.u_offset..f.u_offset + f.n_modes);
                }
                s
            }
            None => Vec::new(),
        };
        let b = &bodies[j];
        support.extend(b.u_offset..b.u_offset + b.joint.nu);
        support.sort_unstable();
        bodies[j].support = support;
    }

    Ok(Model {
        name: spec.name.clone(),
        description: spec.description.clone(),
        bodies,
        devices,
        gravity: Vector3::from(spec.gravity),
        nq,
        nu,
        simulation: spec.simulation.clone(),
        solver: spec.solver.clone(),
        spec: spec.clone(),
    })
}
