//! Shared fixtures of the physics tests.
#![allow(dead_code)]

use gyroflex::model::schema::{DeviceKind, DriveMode, Method, ModelFile};
use gyroflex::model::{load, Model};
use gyroflex::system::{State, StateLayout};
use std::path::PathBuf;

pub fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

/// Every example model file, sorted.
pub fn example_models() -> Vec<PathBuf> {
    gyroflex::examples::example_model_files()
}

pub fn spec(path: &std::path::Path) -> ModelFile {
    load::read_file(path).unwrap()
}

pub fn spec_named(name: &str) -> ModelFile {
    spec(&models_dir().join(format!("{name}.toml")))
}

pub fn spec_from_str(text: &str) -> ModelFile {
    load::parse_str(text, load::Format::Toml, "<test>").unwrap()
}

/// Every device a free VSCMG in torque mode (so zero commands mean zero
/// motor torques) and every damper removed ([`undamped`]).
pub fn torque_free(mut s: ModelFile) -> ModelFile {
    for d in &mut s.vscmgs {
        d.kind = DeviceKind::Vscmg;
        d.drive = DriveMode::Torque;
        if d.i_gg + d.i_wt == 0.0 {
            d.i_gg = 1e-3;
        }
    }
    undamped(s)
}

/// Every hinge damper and all modal damping removed, and the drives of
/// hinges to the ground made free (the ground's reaction to them is an
/// external load).
pub fn undamped(mut s: ModelFile) -> ModelFile {
    for b in &mut s.bodies {
        b.joint.damping = None;
        if b.parent == "ground" {
            b.joint.drive = None;
        }
        if let Some(f) = &mut b.flex {
            f.damping_ratio = None;
        }
    }
    s
}

pub fn with_dopri(mut s: ModelFile, rtol: f64, atol: f64) -> ModelFile {
    s.solver.method = Method::Dopri5;
    s.solver.rtol = rtol;
    s.solver.atol = atol;
    s.solver.step = 1e-4;
    s.solver.max_step = 0.05;
    s
}

pub fn with_rk4(mut s: ModelFile, h: f64) -> ModelFile {
    s.solver.method = Method::Rk4;
    s.solver.step = h;
    s
}

pub fn build(s: &ModelFile) -> Model {
    Model::from_spec(s).unwrap()
}

/// xorshift64*: a small deterministic generator for random states.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545F4914F6CDD1D)
    }
    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

/// Random state ([`random_state`], wheel speeds up to ±500 rad/s) with
/// the gimbal rates of locked gimbals set to 0, as the model requires. Modal
/// coordinates are scaled to [−0.05, 0.05] (mass-normalised beam modes:
/// elastic displacements up to ~0.03 m and rotations up to ~0.05 rad, large
/// enough for the foreshortening and the Cayley rotation to matter at 1e-11,
/// and within the validity of the consistent stiffening, whose second-order
/// mass matrix (docs/derivation.md (10.13)) is positive definite only for
/// small slopes); modal rates stay in [−1, 1].
pub fn agreement_state(m: &Model, rng: &mut Rng) -> Vec<f64> {
    let mut x = random_state(m, rng, 500.0);
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            for v in &mut x[f.q_offset..f.q_offset + f.n_modes] {
                *v *= 0.05;
            }
        }
    }
    let l = StateLayout::of(m);
    for (i, d) in m.devices.iter().enumerate() {
        if d.gimbal == gyroflex::model::Channel::Locked {
            x[l.gamma_dot().start + i] = 0.0;
        }
    }
    x
}

/// A random state: coordinates in [-1, 1] (unit quaternions), speeds and
/// gimbal rates in [-1, 1], wheel speeds in [-scale_omega, scale_omega].
pub fn random_state(model: &Model, rng: &mut Rng, scale_omega: f64) -> Vec<f64> {
    let l = StateLayout::of(model);
    let mut x = State::initial(model).x;
    for v in x[..l.nq + l.nu + 2 * l.nd].iter_mut() {
        *v = rng.uniform();
    }
    for v in x[l.omega()].iter_mut() {
        *v = scale_omega * rng.uniform();
    }
    for b in &model.bodies {
        if let Some(o) = b.joint.quat_offset() {
            let q = &mut x[b.q_offset + o..b.q_offset + o + 4];
            let n = q.iter().map(|a| a * a).sum::<f64>().sqrt();
            q.iter_mut().for_each(|a| *a /= n);
        }
    }
    x
}

pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// A gyrostat: an axisymmetric body (I₁ = I₂ = 30, I₃ = 50 kg m²) with an
/// axial reaction wheel (I_Ws = 0.8 kg m², Ω₀ = 150 rad/s) on a `hinge`
/// (spherical or free) whose `[body.joint]` table ends with `joint_extra`
/// (e.g. `q0`, `u0`). Its nutation about a spin ω₃ is
/// `|(I₃ − I₁) ω₃ + I_Ws (ω₃ + Ω₀)| / I₁` (`GYROSTAT_NUTATION`).
#[allow(dead_code)]
pub fn gyrostat_toml(hinge: &str, joint_extra: &str) -> String {
    format!(
        r#"
name = "gyrostat"
[[body]]
name = "bus"
parent = "ground"
mass = 100.0
inertia = [30.0, 30.0, 50.0]
[body.joint]
type = "{hinge}"
{joint_extra}
[[vscmg]]
name = "rw"
body = "bus"
kind = "reaction_wheel"
gimbal_axis = [1.0, 0.0, 0.0]
spin_axis = [0.0, 0.0, 1.0]
I_Ws = 0.8
Omega0 = 150.0
"#
    )
}

/// The nutation rate of [`gyrostat_toml`] spinning at `w3` [rad/s].
#[allow(dead_code)]
pub fn gyrostat_nutation(w3: f64) -> f64 {
    ((50.0 - 30.0) * w3 + 0.8 * (w3 + 150.0)).abs() / 30.0
}

/// The rotating cantilever of tests/rotating_beam.rs and
/// tests/stiffening_sid.rs: a beam with L = EI = ρA = 1 (so `μ = ω`,
/// `λ = Ω`) fixed to a hub of 1e9 kg m² (its reaction shifts the chordwise
/// frequencies by ~1e-10) turning about z, both bending families, with
/// `n` elements and `n` modes.
pub fn spinning_beam_toml(n: usize) -> String {
    format!(
        r#"
name = "rotating_beam"
[[body]]
name = "hub"
parent = "ground"
mass = 1.0
inertia = [1.0e9, 1.0e9, 1.0e9]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
beam = {{ length = 1.0, EI_y = 1.0, EI_z = 1.0, EA = 1.0e6, GJ = 1.0, mass_per_length = 1.0, polar_inertia_per_length = 0.0, elements = {n}, modes = {n}, families = ["bending_xy", "bending_xz"] }}
"#
    )
}
