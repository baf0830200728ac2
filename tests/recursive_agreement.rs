//! The recursive O(n) formulation (`gyroflex::recursive`, articulated-body
//! algorithm) against the global-matrix one (`gyroflex::dynamics`, Kane's
//! method and a Cholesky solve): accelerations and motor torques at random
//! states, and trajectories over 20 s (docs/recursive.md §6).

mod common;

use common::{agreement_state as state, build, spec_named, Rng};
use gyroflex::dynamics::{self, global_matrices};
use gyroflex::integrate::rk4::Rk4;
use gyroflex::integrate::OdeSystem;
use gyroflex::math::rotation::quat_normalize;
use gyroflex::model::schema::{DriveMode, ModelFile};
use gyroflex::model::{Channel, Model};
use gyroflex::recursive;
use gyroflex::simulation::Engine;
use gyroflex::system::{
    derivative, system_quantities, DynamicsError, Formulation, Inputs, Motion, StateLayout,
};
use nalgebra::{SymmetricEigen, Vector3};

const DRIVES: [DriveMode; 3] = [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed];

fn with_drive(mut s: ModelFile, drive: DriveMode) -> ModelFile {
    for d in &mut s.vscmgs {
        d.drive = drive;
    }
    s
}

/// The tree with gravity, a damper on every hinge speed and one body without
/// external-load inputs, so that every force term of both formulations is
/// exercised.
fn tree8(drive: DriveMode) -> Model {
    let mut s = with_drive(spec_named("tree8_all_hinges"), drive);
    s.gravity = [0.4, -9.81, 1.3];
    for (i, b) in s.bodies.iter_mut().enumerate() {
        let nu = gyroflex::model::Joint::dims(b.joint.kind).1;
        if nu > 0 {
            b.joint.damping = Some((0..nu).map(|k| 0.5 + 0.1 * (i + k) as f64).collect());
        }
    }
    s.bodies[2].external_load = false;
    build(&s)
}

/// Random inputs of O(1) (torques, rates) to O(10) (loads, wheel commands).
fn random_inputs(m: &Model, rng: &mut Rng) -> Inputs {
    let mut inp = Inputs::new(m);
    for i in 0..m.devices.len() {
        inp.u_g_cmd[i] = 0.5 * rng.uniform();
        inp.u_s_cmd[i] = 0.5 * rng.uniform();
        inp.gamma_dot_cmd[i] = rng.uniform();
        inp.omega_cmd[i] = 400.0 * rng.uniform();
        inp.omega_dot_cmd[i] = 10.0 * rng.uniform();
    }
    for v in inp.tau.iter_mut() {
        *v = 5.0 * rng.uniform();
    }
    for j in 0..m.bodies.len() {
        inp.f_ext[j] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 10.0;
        inp.t_ext[j] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 3.0;
    }
    inp
}

fn inf_norm(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// Condition number of the hinge-speed mass matrix `M` at `x` (its extreme
/// eigenvalues), for the round-off argument of the bounds.
fn condition(m: &Model, x: &[f64]) -> f64 {
    let gm = global_matrices(m, &mut dynamics::Workspace::new(m), x, &Inputs::new(m)).unwrap();
    let e = SymmetricEigen::new(gm.m.clone()).eigenvalues;
    e.max() / e.min()
}

/// Largest relative differences over `n` random states: `‖Δż‖∞ / ‖ż‖∞`
/// (all accelerations: hinge and modal `u̇`, `γ̈`, `Ω̇`) and
/// `‖Δu_motor‖∞ / ‖u_motor‖∞` (all motor torques of all devices), and the
/// largest condition number of `M` seen. Since the wheel accelerations can
/// dominate `‖ż‖`, the hinge and modal accelerations are also checked on
/// their own: `‖Δu̇‖∞ / ‖u̇‖∞ < ACC_BOUND` is asserted here for every state.
fn compare(m: &Model, n: usize, seed: u64) -> (f64, f64, f64, f64) {
    let mut rng = Rng::new(seed);
    let mut gws = dynamics::Workspace::new(m);
    let mut rws = recursive::Workspace::new(m);
    let (mut ez, mut et, mut kappa, mut eu) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for k in 0..n {
        let x = state(m, &mut rng);
        let inp = random_inputs(m, &mut rng);
        dynamics::accelerations(m, &mut gws, &x, &inp).unwrap();
        recursive::accelerations(m, &mut rws, &x, &inp).unwrap();
        let scale = inf_norm(gws.zdot.iter().copied());
        let diff = inf_norm(gws.zdot.iter().zip(&rws.zdot).map(|(a, b)| a - b));
        ez = ez.max(diff / scale);
        let (ug, ur) = (&gws.zdot[..m.nu], &rws.zdot[..m.nu]);
        let du = inf_norm(ug.iter().zip(ur).map(|(a, b)| a - b)) / inf_norm(ug.iter().copied());
        assert!(du < ACC_BOUND, "{}: ‖Δu̇‖/‖u̇‖ = {du:e}", m.name);
        eu = eu.max(du);
        let tg = gws.devices.iter().flat_map(|d| [d.u_g, d.u_s]);
        let tr = rws.devices.iter().flat_map(|d| [d.u_g, d.u_s]);
        let tscale = inf_norm(tg.clone());
        let tdiff = inf_norm(tg.zip(tr).map(|(a, b)| a - b));
        if tscale > 0.0 {
            et = et.max(tdiff / tscale);
        }
        if k % 10 == 0 {
            kappa = kappa.max(condition(m, &x));
        }
    }
    (ez, et, kappa, eu)
}

/// Round-off bound. Both formulations solve `𝓜 ż = 𝒬` (the global one by a
/// Cholesky factorisation, the recursive one by the articulated-body
/// factorisation of the same matrix), so each carries a backward-stable
/// error of `O(κ ε)` relative to `‖ż‖`, `ε = 2.2e-16` and `κ` the
/// condition number of the mass matrix (~1e3–1e4 for these models: bodies of
/// 4–200 kg, device inertias 1e-3–4e-2 kg m², arms to 2 m). `𝒬` itself is a
/// sum of terms up to `I_Ws Ω² ~ 0.04 · 500² = 1e4` N m that cancel in part,
/// adding a few ε of that size. `1e-11` relative is then ~10–100 × the
/// measured round-off (printed by the tests) and 1e-7 times smaller than any
/// modelling error (a missing gyroscopic term is of relative size ≥ 1e-4).
const ACC_BOUND: f64 = 1e-11;

/// [`compare`] at 100 random states, printed, with the accelerations and the
/// motor torques within [`ACC_BOUND`] (the hinge and modal accelerations
/// alone are asserted inside `compare`).
fn assert_agreement(label: &str, m: &Model, seed: u64) {
    let (ez, et, kappa, eu) = compare(m, 100, seed);
    println!(
        "{label}: max rel Δż = {ez:.2e}, max rel Δu̇ = {eu:.2e}, max rel Δu_motor = {et:.2e}, κ(M) ≤ {kappa:.1e}"
    );
    assert!(ez < ACC_BOUND, "{label}: accelerations differ by {ez:e}");
    assert!(et < ACC_BOUND, "{label}: motor torques differ by {et:e}");
}

#[test]
fn tree8_accelerations_agree_in_every_drive_mode() {
    for (k, drive) in DRIVES.into_iter().enumerate() {
        let m = tree8(drive);
        assert_agreement(&format!("tree8 {drive:?}"), &m, 11 + k as u64);
    }
}

/// The flexible tree (`models/tree8_flexible.toml`: beams with geometric
/// stiffening, lumped nodal data with rotary inertia, hinges and VSCMGs on
/// flexible nodes) with gravity, hinge dampers, modal damping (a different
/// ratio per mode) and one body without load inputs, as [`tree8`].
fn tree8_flexible(drive: DriveMode) -> Model {
    let mut s = with_drive(spec_named("tree8_flexible"), drive);
    s.gravity = [0.4, -9.81, 1.3];
    for (i, b) in s.bodies.iter_mut().enumerate() {
        let nu = gyroflex::model::Joint::dims(b.joint.kind).1;
        if nu > 0 {
            b.joint.damping = Some((0..nu).map(|k| 0.5 + 0.1 * (i + k) as f64).collect());
        }
        if let Some(f) = b.flex.as_mut() {
            f.damping_ratio = Some(match b.name.as_str() {
                "b2" => vec![0.005],
                "b4" => vec![0.01, 0.02],
                _ => vec![0.02],
            });
        }
    }
    s.bodies[2].external_load = false;
    build(&s)
}

/// Every modal coordinate and rate of a random state is non-zero, so the
/// comparisons exercise the elastic terms (checked, not assumed).
fn assert_modal_state_nonzero(m: &Model, seed: u64) {
    let mut rng = Rng::new(seed);
    let x = state(m, &mut rng);
    let l = StateLayout::of(m);
    let mut n = 0;
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            for k in 0..f.n_modes {
                assert!(x[f.q_offset + k] != 0.0 && x[l.nq + f.u_offset + k] != 0.0);
                n += 1;
            }
        }
    }
    assert!(n > 0, "{}: no modal coordinates", m.name);
}

/// Same bound as the rigid tree (see [`ACC_BOUND`]); the flexible models add
/// modal masses of O(1) against hinge inertias of 1e-2–1e2 and modal
/// stiffnesses up to (2π·97 Hz)² ≈ 4e5, which the condition number printed
/// by the test accounts for.
#[test]
fn tree8_flexible_accelerations_agree_in_every_drive_mode() {
    for (k, drive) in DRIVES.into_iter().enumerate() {
        let m = tree8_flexible(drive);
        assert_modal_state_nonzero(&m, 21 + k as u64);
        assert_agreement(&format!("tree8_flexible {drive:?}"), &m, 21 + k as u64);
    }
}

/// `tree8_flexible` with its nodal body `b4` (a universal hinge and a VSCMG
/// on its nodes) stiffened by 12 load cases: random symmetric matrices of
/// O(1) (docs/derivation.md (10.14)–(10.19); against modal stiffnesses of
/// O(10²–10⁵) and loads `g − a_R` of O(10), a geometric stiffness of a few
/// per cent). Both formulations carry the four field points of (10.17) and
/// agree to the same bound; the load cases are exercised: the global
/// accelerations differ from the unstiffened model's by more than 1e-6
/// relative at every one of 10 states.
#[test]
fn nodal_load_case_stiffening_agrees_in_both_formulations() {
    use gyroflex::model::schema::GeometricStiffnessSpec;
    let mut s = with_drive(spec_named("tree8_flexible"), DriveMode::Torque);
    s.gravity = [0.4, -9.81, 1.3];
    let plain = build(&s);
    let b4 = s.bodies.iter_mut().find(|b| b.name == "b4").unwrap();
    let nodal = b4.flex.as_mut().unwrap().nodal.as_mut().unwrap();
    let nm = nodal.modes.len();
    assert!(nm >= 2, "b4 has {nm} modes");
    let mut rng = Rng::new(99);
    let mut sym = || {
        let mut a = vec![vec![0.0; nm]; nm];
        for i in 0..nm {
            for j in 0..=i {
                let v = rng.uniform();
                a[i][j] = v;
                a[j][i] = v;
            }
        }
        a
    };
    nodal.geometric_stiffness = Some(GeometricStiffnessSpec {
        translation: (0..3).map(|_| sym()).collect(),
        linear: (0..3).map(|_| (0..3).map(|_| sym()).collect()).collect(),
        ..Default::default()
    });
    let m = build(&s);
    assert!(m
        .bodies
        .iter()
        .any(|b| b.flex.as_ref().is_some_and(|f| f.field.is_some())));
    assert_agreement("tree8_flexible, b4 stiffened by load cases", &m, 31);
    let mut rng = Rng::new(32);
    let (mut ws, mut wp) = (
        dynamics::Workspace::new(&m),
        dynamics::Workspace::new(&plain),
    );
    for _ in 0..10 {
        let x = state(&m, &mut rng);
        let inp = random_inputs(&m, &mut rng);
        dynamics::accelerations(&m, &mut ws, &x, &inp).unwrap();
        dynamics::accelerations(&plain, &mut wp, &x, &inp).unwrap();
        let d = inf_norm(ws.zdot.iter().zip(&wp.zdot).map(|(a, b)| a - b));
        let rel = d / inf_norm(ws.zdot.iter().copied());
        assert!(rel > 1e-6, "the load cases change nothing: {rel:e}");
    }
}

/// The flexible space robot (`models/space_robot.toml`: three beam links,
/// a spherical elbow and a revolute wrist on tip nodes, VSCMGs on nodes), in
/// every drive mode, with gravity so that every force term is exercised.
#[test]
fn space_robot_accelerations_agree_in_every_drive_mode() {
    for (k, drive) in DRIVES.into_iter().enumerate() {
        let mut s = with_drive(spec_named("space_robot"), drive);
        s.gravity = [0.0, 0.0, -3.0];
        let m = build(&s);
        assert_modal_state_nonzero(&m, 31 + k as u64);
        assert_agreement(&format!("space_robot {drive:?}"), &m, 31 + k as u64);
    }
}

/// The other flexible example models (beam arrays on a bus; a structure of
/// beams with nodal devices), in every drive mode, with gravity.
#[test]
fn flexible_example_models_accelerations_agree_in_every_drive_mode() {
    for name in ["bus_4vscmg_flex_arrays", "space_structure"] {
        for (k, drive) in DRIVES.into_iter().enumerate() {
            let mut s = with_drive(spec_named(name), drive);
            s.gravity = [0.0, 0.0, -3.0];
            let m = build(&s);
            assert_modal_state_nonzero(&m, 41 + k as u64);
            assert_agreement(&format!("{name} {drive:?}"), &m, 41 + k as u64);
        }
    }
}

/// The space robot and the flexible tree with `include_mounted = true` on
/// every beam (docs/beam.md (B.19)): their modes are those of the beams
/// loaded by the devices and child bodies on their nodes, so each beam's
/// own modal mass is no longer the identity; the formulations still agree.
#[test]
fn beams_with_mounted_masses_in_their_modes_agree() {
    for (k, name) in ["space_robot", "tree8_flexible"].into_iter().enumerate() {
        let mut s = with_drive(spec_named(name), DriveMode::Torque);
        s.gravity = [0.0, 0.0, -3.0];
        let mut n = 0;
        for b in s.bodies.iter_mut() {
            if let Some(beam) = b.flex.as_mut().and_then(|f| f.beam.as_mut()) {
                beam.include_mounted = true;
                n += 1;
            }
        }
        assert!(n > 0, "{name}: no beam");
        let m = build(&s);
        let plain = build(&with_drive(spec_named(name), DriveMode::Torque));
        let changed = m
            .bodies
            .iter()
            .zip(&plain.bodies)
            .any(|(a, b)| match (&a.flex, &b.flex) {
                (Some(fa), Some(fb)) => fa.omega != fb.omega,
                _ => false,
            });
        assert!(changed, "{name}: no beam's modes changed");
        assert_modal_state_nonzero(&m, 51 + k as u64);
        assert_agreement(&format!("{name} include_mounted"), &m, 51 + k as u64);
    }
}

#[test]
fn bus_models_accelerations_agree_in_every_drive_mode() {
    for name in ["bus_4vscmg", "bus_4vscmg_panels"] {
        for (k, drive) in DRIVES.into_iter().enumerate() {
            let mut s = with_drive(spec_named(name), drive);
            s.gravity = [0.0, 0.0, -3.0];
            let m = build(&s);
            assert_agreement(&format!("{name} {drive:?}"), &m, 101 + k as u64);
        }
    }
}

/// The comparison can fail: a recursive result with one physical term
/// removed (here: the wheel motor torque of a torque-mode device changed by
/// 1e-6 of its size) is detected far above the bound.
#[test]
fn a_perturbed_input_is_detected() {
    let m = tree8(DriveMode::Torque);
    let mut rng = Rng::new(5);
    let x = state(&m, &mut rng);
    let inp = random_inputs(&m, &mut rng);
    let mut inp2 = inp.clone();
    inp2.u_s_cmd[0] *= 1.0 + 1e-6;
    let mut gws = dynamics::Workspace::new(&m);
    let mut rws = recursive::Workspace::new(&m);
    dynamics::accelerations(&m, &mut gws, &x, &inp).unwrap();
    recursive::accelerations(&m, &mut rws, &x, &inp2).unwrap();
    let scale = inf_norm(gws.zdot.iter().copied());
    let diff = inf_norm(gws.zdot.iter().zip(&rws.zdot).map(|(a, b)| a - b));
    assert!(diff / scale > 100.0 * ACC_BOUND, "{:e}", diff / scale);
}

/// A model with coordinates the recursion does not know (as a flexible
/// body's modal coordinates would add) is refused, not run.
#[test]
fn unknown_coordinates_are_refused() {
    let mut m = tree8(DriveMode::Torque);
    m.nu += 2;
    m.nq += 2;
    let e = recursive::Workspace::try_new(&m).unwrap_err();
    assert!(e.reason.contains("coordinates"), "{e}");
    assert!(recursive::Workspace::try_new(&tree8(DriveMode::Servo)).is_ok());
}

/// Every example model, flexible ones included (beams, nodal data and SID
/// invariants), is accepted; a flexible body whose particles are missing
/// (and that has no invariants) is refused rather than run as if massless,
/// and so is one with both particles and invariants (the global engine
/// would read the invariants alone).
#[test]
fn flexible_models_are_accepted_and_bodies_without_particles_refused() {
    // Every example model, SID bodies included (docs/recursive.md (R36)–(R38)).
    let mut sid = 0;
    for path in common::example_models() {
        let m = build(&common::spec(&path));
        sid += m
            .bodies
            .iter()
            .filter(|b| b.flex.as_ref().is_some_and(|f| f.invariants.is_some()))
            .count();
        if let Err(e) = recursive::Workspace::try_new(&m) {
            panic!("{}: {e}", path.display());
        }
    }
    assert!(sid > 0, "an example model has SID bodies");
    let mut m = build(&spec_named("space_robot"));
    let j = m.body_index("upper_a").unwrap();
    m.bodies[j].flex.as_mut().unwrap().particles.clear();
    let e = recursive::Workspace::try_new(&m).unwrap_err();
    println!("space_robot without particles: {e}");
    assert!(
        e.reason.contains("upper_a") && e.reason.contains("particles"),
        "{e}"
    );
    // Mass data given both ways (particles and invariants) are refused.
    let mut m = build(&spec_named("space_robot"));
    let f = m.bodies[j].flex.as_mut().unwrap();
    f.invariants = Some(gyroflex::flex::invariants::ModalInvariants::from_particles(
        f,
    ));
    let e = recursive::Workspace::try_new(&m).unwrap_err();
    assert!(
        e.reason.contains("both particles and modal invariants"),
        "{e}"
    );
}

/// The agreement is sensitive to every flexible term: the recursion run on a
/// copy of the model with one elastic effect removed (foreshortening, rotary
/// inertia of the particles, the elastic rotation of nodes, modal
/// stiffness, modal damping) differs from the global engine on the full model by far more
/// than the bound, at the same random states.
#[test]
fn removing_a_flexible_term_is_detected() {
    let m = tree8_flexible(DriveMode::Torque);
    type Edit = fn(&mut gyroflex::flex::body::FlexBody);
    let edits: [(&str, Edit); 5] = [
        ("no foreshortening", |f| f.geometric_stiffening = false),
        ("no rotary inertia", |f| {
            for p in &mut f.particles {
                p.I_B = nalgebra::Matrix3::zeros();
            }
            f.finish();
        }),
        ("no node rotation", |f| {
            for n in &mut f.nodes {
                n.psi.iter_mut().for_each(|v| *v = Vector3::zeros());
            }
        }),
        ("no modal stiffness", |f| f.stiffness.fill(0.0)),
        ("no modal damping", |f| f.damping.fill(0.0)),
    ];
    for (what, edit) in edits {
        let mut m2 = m.clone();
        for b in &mut m2.bodies {
            if let Some(f) = b.flex.as_mut() {
                edit(f);
            }
        }
        let mut rng = Rng::new(3);
        let mut gws = dynamics::Workspace::new(&m);
        let mut rws = recursive::Workspace::new(&m2);
        let mut worst = f64::INFINITY;
        for _ in 0..10 {
            let x = state(&m, &mut rng);
            let inp = random_inputs(&m, &mut rng);
            dynamics::accelerations(&m, &mut gws, &x, &inp).unwrap();
            recursive::accelerations(&m2, &mut rws, &x, &inp).unwrap();
            let scale = inf_norm(gws.zdot.iter().copied());
            let diff = inf_norm(gws.zdot.iter().zip(&rws.zdot).map(|(a, b)| a - b));
            worst = worst.min(diff / scale);
        }
        println!("{what}: smallest rel Δż over 10 states = {worst:.2e}");
        assert!(worst > 1e3 * ACC_BOUND, "{what}: {worst:e}");
    }
}

/// Either formulation as an ODE for RK4, with quaternion renormalisation
/// after each step (as the simulation does).
struct Sys<'a> {
    m: &'a Model,
    inputs: Inputs,
    engine: Engine,
}

impl OdeSystem for Sys<'_> {
    type Error = DynamicsError;
    fn derivative(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Self::Error> {
        derivative(&mut self.engine, self.m, &self.inputs, x, dx)
    }
    fn project(&mut self, x: &mut [f64]) -> bool {
        for b in &self.m.bodies {
            if let Some(o) = b.joint.quat_offset() {
                quat_normalize(&mut x[b.q_offset + o..b.q_offset + o + 4]);
            }
        }
        true
    }
}

/// 20 s of tree8 by RK4 at 1 ms with both formulations, with constant
/// non-zero inputs. The two trajectories are the same map applied to
/// derivatives that differ by round-off (~1e-13 relative), so they agree to
/// round-off amplified by the flow's sensitivity; RK4's own error at 1 ms
/// (the integrator tolerance: the difference to a 0.5 ms run, measured here
/// too) is the bound. Measured: see the printed values.
/// Simulated span: 20 s in an optimised build (`cargo test --release`, ~5 s
/// for the 9 runs); an unoptimised build (`cargo test`, where one tree8
/// derivative is ~50× slower) runs the first 0.5 s of the same trajectories (~25 s).
const SPAN: f64 = if cfg!(debug_assertions) { 0.5 } else { 20.0 };

/// Round-off accumulated over 20 000 RK4 steps (4 derivatives each, both
/// formulations differing by ~1e-13 relative per derivative, as measured
/// above): a random walk of ~√(8e4)·1e-13 ≈ 3e-11, times the flow's growth.
const TRAJ_ROUNDOFF: f64 = 1e-10;

#[test]
fn tree8_trajectories_agree_over_20_s() {
    for drive in DRIVES {
        trajectories_agree(&tree8(drive), drive);
    }
}

/// The same for the flexible tree and the flexible space robot: the modes
/// (up to 97 Hz, `ω h ≤ 0.61` at 1 ms, inside RK4's stability region) are
/// integrated by both formulations alike.
#[test]
fn flexible_trajectories_agree_over_20_s() {
    for drive in DRIVES {
        trajectories_agree(&tree8_flexible(drive), drive);
        let m = build(&with_drive(spec_named("space_robot"), drive));
        trajectories_agree(&m, drive);
    }
}

fn trajectories_agree(m: &Model, drive: DriveMode) {
    {
        let m = m.clone();
        // The model's own inputs (zero motor torques; servo and prescribed
        // commands hold the initial rates) plus small constant loads and
        // actuator torques, so that the 20 s motion stays bounded.
        let mut rng = Rng::new(77);
        let mut inputs = Inputs::new(&m);
        for v in inputs.tau.iter_mut() {
            *v = 0.2 * rng.uniform();
        }
        for j in 0..m.bodies.len() {
            inputs.f_ext[j] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.5;
            inputs.t_ext[j] = Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * 0.1;
        }
        for i in 0..m.devices.len() {
            inputs.u_g_cmd[i] = 1e-3 * rng.uniform();
            inputs.u_s_cmd[i] = 1e-2 * rng.uniform();
            inputs.omega_dot_cmd[i] = 0.5 * rng.uniform();
        }
        let x0 = gyroflex::system::State::initial(&m).x;
        let run = |global: bool, h: f64| -> Vec<f64> {
            let mut sys = Sys {
                m: &m,
                inputs: inputs.clone(),
                engine: if global {
                    Engine::global(&m)
                } else {
                    Engine::recursive(&m).unwrap()
                },
            };
            let mut x = x0.clone();
            let mut rk = Rk4::new(x.len());
            let n = (SPAN / h).round() as usize;
            for k in 0..n {
                rk.step(&mut sys, k as f64 * h, &mut x, h).unwrap();
            }
            x
        };
        let xg = run(true, 1e-3);
        let xr = run(false, 1e-3);
        let xg2 = run(true, 5e-4);
        // Componentwise error relative to max(1, |x_i|) over the whole
        // state (q, u, γ, γ̇, Ω and the motor work W_motor).
        let err = |a: &[f64], b: &[f64]| {
            inf_norm(a.iter().zip(b).map(|(p, q)| (p - q) / p.abs().max(1.0)))
        };
        let d_rec = err(&xg, &xr);
        let d_int = err(&xg, &xg2);
        println!(
            "{} {drive:?} {SPAN} s: |x_rec − x_glob| = {d_rec:.2e}, RK4 error (1 ms vs 0.5 ms) = {d_int:.2e}",
            m.name
        );
        // The bound means something only for a trajectory RK4 resolves (a
        // chaotic or under-resolved run would let any difference pass).
        assert!(
            d_int < 1e-3,
            "{drive:?}: RK4 error {d_int:e} (not resolved)"
        );
        assert!(
            d_rec <= d_int.max(TRAJ_ROUNDOFF),
            "{drive:?}: {d_rec:e} vs {d_int:e}"
        );
    }
}

/// Largest relative difference of two sets of vectors, against the largest
/// norm in the first.
fn rel_diff<'a>(
    a: impl Iterator<Item = &'a Vector3<f64>>,
    b: impl Iterator<Item = &'a Vector3<f64>>,
) -> f64 {
    let (mut scale, mut diff) = (0.0f64, 0.0f64);
    for (p, q) in a.zip(b) {
        scale = scale.max(p.norm());
        diff = diff.max((p - q).norm());
    }
    if scale > 0.0 {
        diff / scale
    } else {
        diff
    }
}

/// Issue #10 item 2: the outputs come from the formulation that integrates,
/// so the recursion's own motion (body poses and velocities, device frames),
/// the momenta and energies computed from it, and its impulse of a
/// prescribed gimbal-rate jump (eq. (7.4)) must equal the global engine's.
/// Motion and quantities are kinematics and sums (no solve): round-off of a
/// few ε per body along the tree, far below `ACC_BOUND`; the impulse solves
/// the same mass matrix as the accelerations, so it carries the same
/// `O(κ ε)` error and gets the same bound. 20 random states per model and
/// drive mode.
#[test]
fn motion_quantities_and_impulses_agree() {
    let mut models = vec![];
    for drive in DRIVES {
        models.push(tree8(drive));
        models.push(tree8_flexible(drive));
        models.push(build(&with_drive(spec_named("space_robot"), drive)));
        models.push(build(&with_drive(
            spec_named("bus_4vscmg_flex_arrays"),
            drive,
        )));
    }
    for m in &models {
        let mut rng = Rng::new(11);
        let mut g = Engine::global(m);
        let mut r = Engine::recursive(m).unwrap();
        let (mut mg, mut mr) = (Motion::new(m), Motion::new(m));
        let mut worst = [0.0f64; 4];
        for _ in 0..20 {
            let x = state(m, &mut rng);
            let inp = random_inputs(m, &mut rng);
            g.accelerations(m, &x, &inp).unwrap();
            r.accelerations(m, &x, &inp).unwrap();
            g.motion(m, &x, &mut mg);
            r.motion(m, &x, &mut mr);
            let quat = |mo: &Motion| -> Vec<Vector3<f64>> {
                mo.bodies
                    .iter()
                    .flat_map(|b| {
                        [
                            Vector3::new(b.q_N_B[0], 0.0, 0.0),
                            Vector3::new(b.q_N_B[1], b.q_N_B[2], b.q_N_B[3]),
                        ]
                    })
                    .collect()
            };
            let e_pose = rel_diff(quat(&mg).iter(), quat(&mr).iter()).max(rel_diff(
                mg.bodies.iter().map(|b| &b.r_BN_N),
                mr.bodies.iter().map(|b| &b.r_BN_N),
            ));
            let e_vel = rel_diff(
                mg.bodies.iter().map(|b| &b.v_BN_N),
                mr.bodies.iter().map(|b| &b.v_BN_N),
            )
            .max(rel_diff(
                mg.bodies.iter().map(|b| &b.omega_BN_N),
                mr.bodies.iter().map(|b| &b.omega_BN_N),
            ));
            let dev = |mo: &Motion| -> Vec<Vector3<f64>> {
                mo.devices
                    .iter()
                    .flat_map(|d| [d.omega_nN_N, d.g_N, d.s_N, d.t_N])
                    .collect()
            };
            let e_dev = rel_diff(dev(&mg).iter(), dev(&mr).iter());
            let (qg, qr) = (system_quantities(m, &mg, &x), system_quantities(m, &mr, &x));
            let e_q = rel_diff([qg.h_N, qg.p_N].iter(), [qr.h_N, qr.p_N].iter())
                .max((qg.kinetic - qr.kinetic).abs() / qg.kinetic.abs().max(1.0))
                .max((qg.potential - qr.potential).abs() / qg.potential.abs().max(1.0));
            for (w, e) in worst.iter_mut().zip([e_pose, e_vel, e_dev, e_q]) {
                *w = w.max(e);
            }
            // The impulse of a random jump of every prescribed gimbal rate.
            let jump: Vec<f64> = (0..m.devices.len()).map(|_| rng.uniform()).collect();
            g.impulse(m, &x, &inp, &jump).unwrap();
            r.impulse(m, &x, &inp, &jump).unwrap();
            let scale = inf_norm(g.zdot().iter().copied());
            let diff = inf_norm(g.zdot().iter().zip(r.zdot()).map(|(a, b)| a - b));
            if m.devices.iter().any(|d| d.gimbal == Channel::Prescribed) {
                assert!(scale > 0.0, "{}: no impulse", m.name);
            }
            assert!(
                diff <= ACC_BOUND * scale,
                "{}: impulses differ by {:e}",
                m.name,
                diff / scale
            );
        }
        println!(
            "{}: rel. Δ pose {:.1e}, velocity {:.1e}, device frames {:.1e}, quantities {:.1e}",
            m.name, worst[0], worst[1], worst[2], worst[3]
        );
        for (what, e) in ["pose", "velocity", "device frames", "quantities"]
            .iter()
            .zip(worst)
        {
            assert!(e < ACC_BOUND, "{}: {what} differ by {e:e}", m.name);
        }
    }
}
