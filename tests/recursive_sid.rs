//! Flexible bodies given by modal invariants (SID form, docs/derivation.md
//! §11) in the recursive formulation (docs/recursive.md §5, eq.
//! (R36)–(R38)): against the global formulation at random states and
//! inputs, against the recursion's own particle path for the same bodies,
//! and the conservation of momentum and energy of a torque-free
//! free-floating tree of SID bodies integrated by the recursion.
//!
//! The SID bodies are the flexible bodies of `models/tree8_flexible.toml`
//! (two stiffened beams and lumped nodal data) exported by
//! `model::sid::sid_spec`, as `gyroflex invariants` writes them: hinges of
//! children at SID nodes, VSCMGs on SID nodes (their masses join the
//! invariants), point loads at SID nodes in both frames, gravity. The
//! stiffened beams' exports carry their 12 load cases (eq. (10.18)) and
//! their nodes' foreshortening, so the recursion runs them through the
//! field points of eq. (10.17).

mod common;

use common::{agreement_state as state, build, spec_named, torque_free, with_dopri, Rng};
use gyroflex::dynamics;
use gyroflex::model::flex_build::build_flex;
use gyroflex::model::schema::{DriveMode, LoadFrame, LoadSpec, ModelFile};
use gyroflex::model::sid::sid_spec;
use gyroflex::model::Model;
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::Inputs;
use nalgebra::Vector3;

const DRIVES: [DriveMode; 3] = [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed];

/// Agreement bound, as tests/recursive_agreement.rs (`ACC_BOUND`): the two
/// formulations solve the same equations by different eliminations (a
/// dense Cholesky of the global mass matrix, the articulated-body
/// recursion with its modal condensations), so they differ by round-off,
/// O(κ ε) with the condition numbers κ ~ 1e3–1e5 of these trees; 1e-11 is
/// ~100× the measured differences and ≥ 1e6× smaller than any missing
/// term (a missing Coriolis or centrifugal invariant term changes the
/// accelerations by ≥ 1e-5 relative at these states).
const BOUND: f64 = 1e-11;

fn load_spec(
    name: &str,
    node: Option<&str>,
    position: Option<[f64; 3]>,
    frame: LoadFrame,
) -> LoadSpec {
    LoadSpec {
        name: name.into(),
        node: node.map(Into::into),
        position,
        frame,
    }
}

/// `tree8_flexible` with gravity, hinge dampers, modal damping, one body
/// without load inputs (as tests/recursive_agreement.rs) and point loads at
/// flexible nodes (body and inertial frames) and rigid points (as
/// tests/point_loads.rs); `drive` for every VSCMG.
fn tree(drive: DriveMode) -> ModelFile {
    let mut s = spec_named("tree8_flexible");
    s.gravity = [0.4, -9.81, 1.3];
    for d in &mut s.vscmgs {
        d.drive = drive;
    }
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
        match b.name.as_str() {
            "base" => {
                b.loads = vec![load_spec(
                    "thruster",
                    None,
                    Some([0.3, -0.4, 0.2]),
                    LoadFrame::Inertial,
                )]
            }
            "b2" => {
                b.loads = vec![
                    load_spec("tip", Some("tip"), None, LoadFrame::Body),
                    load_spec("mid", Some("n1"), None, LoadFrame::Inertial),
                ]
            }
            "b4" => b.loads = vec![load_spec("top", Some("top"), None, LoadFrame::Body)],
            "b6" => b.loads = vec![load_spec("tip", Some("tip"), None, LoadFrame::Inertial)],
            _ => {}
        }
    }
    s.bodies[2].external_load = false;
    s
}

/// `s` with every flexible body replaced by its invariants (SID inline, as
/// `gyroflex invariants` writes them: load cases and node foreshortening of
/// a stiffened beam included), `geometric_stiffening` set to `stiffened`
/// (`None`: the default, on when the data have load cases).
fn as_sid(s: &ModelFile, stiffened: Option<bool>) -> ModelFile {
    let mut out = s.clone();
    for (i, b) in out.bodies.iter_mut().enumerate() {
        let Some(f) = b.flex.as_mut() else { continue };
        let hinge = Vector3::from(b.joint.child_frame.position);
        let fb = build_flex(&format!("body[{i}]"), f, &hinge).unwrap();
        f.sid = Some(sid_spec(&fb));
        f.beam = None;
        f.nodal = None;
        f.geometric_stiffening = stiffened;
    }
    out
}

/// Every flexible body of `m` is a SID body, and `stiffened` of them carry
/// field points (load cases) and are stiffened.
fn assert_sid(m: &Model, stiffened: usize) {
    let mut n = 0;
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            assert!(
                f.invariants.is_some() && f.particles.is_empty(),
                "{}",
                b.name
            );
            if f.geometric_stiffening && f.field.is_some() {
                n += 1;
            }
        }
    }
    assert_eq!(n, stiffened, "{}: stiffened SID bodies", m.name);
}

fn random_vector(rng: &mut Rng, scale: f64) -> Vector3<f64> {
    Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * scale
}

/// Random device commands, hinge torques, body and point loads.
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
        inp.f_ext[j] = random_vector(rng, 10.0);
        inp.t_ext[j] = random_vector(rng, 3.0);
    }
    for l in 0..m.n_loads() {
        inp.load_f[l] = random_vector(rng, 10.0);
        inp.load_t[l] = random_vector(rng, 3.0);
    }
    inp
}

fn inf(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// Largest relative differences over `n` random states and inputs between
/// the global formulation on `a` and the recursion on `b` (the same state
/// layout): `‖Δż‖∞ / ‖ż‖∞`, `‖Δu̇‖∞ / ‖u̇‖∞` (hinge and modal accelerations
/// alone), the motor torques relative to their largest, and the external
/// loads' power relative to its largest.
fn compare(a: &Model, b: &Model, n: usize, seed: u64, global: bool) -> [f64; 4] {
    let mut rng = Rng::new(seed);
    let mut gws = dynamics::Workspace::new(a);
    let mut ga = recursive::Workspace::new(a);
    let mut rws = recursive::Workspace::new(b);
    let mut e = [0.0f64; 4];
    for _ in 0..n {
        let x = state(a, &mut rng);
        let inp = random_inputs(a, &mut rng);
        recursive::accelerations(b, &mut rws, &x, &inp).unwrap();
        let (zref, tref): (Vec<f64>, Vec<f64>) = if global {
            dynamics::accelerations(a, &mut gws, &x, &inp).unwrap();
            let t = gws.devices.iter().flat_map(|d| [d.u_g, d.u_s]).collect();
            (gws.zdot.clone(), t)
        } else {
            recursive::accelerations(a, &mut ga, &x, &inp).unwrap();
            let t = ga.devices.iter().flat_map(|d| [d.u_g, d.u_s]).collect();
            (ga.zdot.clone(), t)
        };
        let d = |r: &[f64], o: &[f64]| {
            inf(r.iter().zip(o).map(|(p, q)| p - q)) / inf(r.iter().copied())
        };
        e[0] = e[0].max(d(&zref, &rws.zdot));
        e[1] = e[1].max(d(&zref[..a.nu], &rws.zdot[..a.nu]));
        let tr: Vec<f64> = rws.devices.iter().flat_map(|d| [d.u_g, d.u_s]).collect();
        if inf(tref.iter().copied()) > 0.0 {
            e[2] = e[2].max(d(&tref, &tr));
        }
    }
    e
}

fn assert_below(label: &str, e: [f64; 4]) {
    println!(
        "{label}: max rel Δż {:.2e}, Δu̇ {:.2e}, Δu_motor {:.2e}",
        e[0], e[1], e[2]
    );
    assert!(e[0] < BOUND, "{label}: ż differs by {:e}", e[0]);
    assert!(e[1] < BOUND, "{label}: u̇ differs by {:e}", e[1]);
    assert!(e[2] < BOUND, "{label}: motor torques differ by {:e}", e[2]);
}

/// The tree of SID bodies (two stiffened beams with their load cases and node
/// foreshortening, nodal data unstiffened; children hinged at
/// SID nodes, VSCMGs and point loads on SID nodes), stiffened and with
/// the stiffening off, in every drive mode: the recursion's accelerations
/// and motor torques equal the global formulation's to [`BOUND`] at 40
/// random states and inputs each.
#[test]
fn sid_tree_formulations_agree_in_every_drive_mode() {
    for (k, drive) in DRIVES.into_iter().enumerate() {
        let s = tree(drive);
        for (label, stiffened, n) in [("stiffened", None, 2), ("unstiffened", Some(false), 0)] {
            let m = build(&as_sid(&s, stiffened));
            assert_sid(&m, n);
            assert!(m.n_loads() >= 4);
            let e = compare(&m, &m, 40, 41 + k as u64, true);
            assert_below(
                &format!("SID tree {label} {drive:?}, recursive vs global"),
                e,
            );
        }
    }
}

/// The recursion on the SID tree equals the recursion on the particle
/// (beam and nodal) tree it was exported from, at 40 random states: the
/// invariants are the particle sums of (R17)–(R18) exactly (§11), and the
/// stiffened beam's field points carry exactly its particles'
/// second-order terms (eq. (10.17)–(10.18)), so the two differ by the
/// round-off of differently ordered sums through the same recursion
/// (bound [`BOUND`]). Without stiffening the beam's SID export is another
/// model: it differs by more than 1e-6 (the stiffening is exercised).
#[test]
fn sid_tree_in_the_recursion_equals_its_particle_tree() {
    let s = tree(DriveMode::Torque);
    let particles = build(&s);
    let sid = build(&as_sid(&s, None));
    let e = compare(&particles, &sid, 40, 51, false);
    assert_below("SID tree vs particle tree, both recursive", e);
    let linear = build(&as_sid(&s, Some(false)));
    let e = compare(&particles, &linear, 10, 52, false);
    println!(
        "unstiffened SID tree vs stiffened particle tree: {:.2e}",
        e[1]
    );
    assert!(e[1] > 1e-6, "the stiffening is exercised: {:e}", e[1]);
}

/// Largest relative drifts of |H|, p and E (as
/// tests/physics_conservation.rs), sampled every 0.25 s to `t_end`.
fn drifts(mut sim: Simulation, t_end: f64) -> (f64, f64, f64) {
    let q0 = sim.quantities().unwrap();
    let h_scale = q0.h_N.norm();
    let p_scale = q0.p_N.norm().max(1e-3 * h_scale);
    let e_scale = q0.kinetic.abs() + q0.potential.abs();
    let (mut dh, mut dp, mut de) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..=(t_end / 0.25).round() as usize {
        sim.advance_to(k as f64 * 0.25).unwrap();
        let q = sim.quantities().unwrap();
        dh = dh.max((q.h_N - q0.h_N).norm() / h_scale);
        dp = dp.max((q.p_N - q0.p_N).norm() / p_scale);
        de = de.max((q.energy() - q0.energy()).abs() / e_scale);
    }
    (dh, dp, de)
}

/// Torque-free, undamped, without gravity: the free-floating tree of SID
/// bodies (its base on a free hinge; hinge springs, VSCMGs on SID nodes,
/// children on SID nodes), stiffened and not, integrated by the recursion
/// (DOPRI5, rtol = atol = 1e-12) for 4 s, conserves angular and linear
/// momentum and energy to 1e-10 (the bound and argument of
/// tests/physics_conservation.rs: the integrator's error per unit time at
/// rtol 1e-12 over a few hundred steps, with margin). The momenta and
/// energy come from the recursion's motion (docs/recursive.md §9) and the
/// invariants (eq. (11.11), (10.19)), not from its mass matrix.
#[test]
fn torque_free_sid_tree_conserves_momentum_and_energy_in_the_recursion() {
    let mut s = torque_free(spec_named("tree8_flexible"));
    s.gravity = [0.0; 3];
    // Lively elastic motion, so that the elastic terms carry a good share
    // of the momenta and energy (the example's 300 rad/s wheels and slow
    // base hide them): slower wheels, a tumbling base and every mode
    // started at 0.5/s. Dropping the Coriolis term `2 (tr N 1 − Nᵀ) ω` of
    // (R38) makes dH and dE ~5e-3 here.
    for d in &mut s.vscmgs {
        d.omega0 = 20.0;
    }
    s.bodies[0].joint.u0 = Some(vec![0.3, -0.4, 0.5, 0.1, -0.05, 0.02]);
    let built = build(&s);
    for (b, mb) in s.bodies.iter_mut().zip(&built.bodies) {
        if let (Some(f), Some(fb)) = (b.flex.as_mut(), mb.flex.as_ref()) {
            f.eta_dot0 = Some(vec![0.5; fb.n_modes]);
        }
    }
    let s = with_dopri(s, 1e-12, 1e-12);
    for (label, stiffened, n) in [("stiffened", None, 2), ("unstiffened", Some(false), 0)] {
        let m = build(&as_sid(&s, stiffened));
        assert_sid(&m, n);
        let sim = Simulation::with_engine(m.clone(), Engine::recursive(&m).unwrap());
        assert_eq!(sim.formulation_in_use(), "recursive");
        let (dh, dp, de) = drifts(sim, 4.0);
        println!("SID tree {label}, recursive: dH {dh:.2e} dp {dp:.2e} dE {de:.2e}");
        assert!(dh < 1e-10, "{label}: angular momentum drift {dh:e}");
        assert!(dp < 1e-10, "{label}: linear momentum drift {dp:e}");
        assert!(de < 1e-10, "{label}: energy drift {de:e}");
    }
}

/// `formulation = "auto"` runs a model with SID bodies in the recursion
/// (docs/recursive.md §8: any model with a flexible body that the
/// recursion accepts), and `"recursive"` is accepted for it.
#[test]
fn auto_runs_sid_models_in_the_recursion() {
    let m = build(&as_sid(&tree(DriveMode::Servo), None));
    assert_eq!(Simulation::new(m.clone()).formulation_in_use(), "recursive");
    assert_eq!(
        gyroflex::simulation::formulation_for(&m).unwrap(),
        "recursive"
    );
}
