//! Hinge drives (docs/derivation.md §7.5, docs/recursive.md §11): free,
//! prescribed (input, constant rate, spin-up, table) and servo
//! coordinates, in both formulations.

mod common;

use common::{build, random_state, spec_from_str, spec_named, Rng};
use gyroflex::dynamics;
use gyroflex::model::schema::{DriveMode, DriveSpecs, HingeDriveSpec, ModelFile};
use gyroflex::model::{Channel, Model, Profile};
use gyroflex::recursive;
use gyroflex::simulation::Simulation;
use gyroflex::system::{Formulation, Inputs, StateLayout};
use gyroflex::variables::VariableTable;

fn prescribed(profile: &str) -> HingeDriveSpec {
    HingeDriveSpec {
        mode: Some("prescribed".into()),
        profile: Some(profile.into()),
        ..HingeDriveSpec::default()
    }
}

fn spin_up(rate: f64, ramp_time: f64) -> HingeDriveSpec {
    HingeDriveSpec {
        rate: Some(rate),
        ramp_time: Some(ramp_time),
        ..prescribed("spin_up")
    }
}

fn servo(bandwidth: f64, zeta: f64, limit: Option<f64>, inertia: Option<f64>) -> HingeDriveSpec {
    HingeDriveSpec {
        mode: Some("servo".into()),
        bandwidth: Some(bandwidth),
        damping_ratio: Some(zeta),
        limit,
        inertia,
        ..HingeDriveSpec::default()
    }
}

fn free() -> HingeDriveSpec {
    HingeDriveSpec::default()
}

/// One rigid body (m = 3 kg, centre of mass 0.4 m off the axis, I_zz,C =
/// 0.7 kg m²) on a ground revolute about z, no gravity: `I = 0.7 + 3·0.16`
/// about the axis.
const ROTOR: &str = r#"
name = "rotor"
[solver]
method = "dopri5"
rtol = 1e-12
atol = 1e-12
[[body]]
name = "rotor"
parent = "ground"
mass = 3.0
com = [0.4, 0.0, 0.0]
inertia = [0.2, 0.5, 0.7]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
"#;
const ROTOR_INERTIA: f64 = 0.7 + 3.0 * 0.16;

fn rotor(drive: HingeDriveSpec) -> ModelFile {
    let mut s = spec_from_str(ROTOR);
    s.bodies[0].joint.drive = Some(DriveSpecs::One(drive));
    s
}

/// A free-floating base (200 kg) with an arm (20 kg, 1 m off its hinge)
/// on a revolute about the base's z axis: the arm's motion turns the base.
const ROBOT: &str = r#"
name = "robot"
[solver]
method = "dopri5"
rtol = 1e-12
atol = 1e-12
[[body]]
name = "base"
parent = "ground"
mass = 200.0
inertia = [30.0, 40.0, 50.0]
[body.joint]
type = "free"
[[body]]
name = "arm"
parent = "base"
mass = 20.0
com = [1.0, 0.0, 0.0]
inertia = [0.5, 2.0, 2.0]
[body.joint]
type = "revolute"
axis = [0.0, 0.3, 1.0]
parent_frame = { position = [1.0, 0.2, 0.0] }
"#;

fn robot(drive: HingeDriveSpec) -> ModelFile {
    let mut s = spec_from_str(ROBOT);
    s.bodies[1].joint.axis = Some([0.0, 0.28734788556634544, 0.9578262852211514]);
    s.bodies[1].joint.drive = Some(DriveSpecs::One(drive));
    s
}

/// Both formulations' `ż` and drive forces at `x`, `t`.
fn both(m: &Model, x: &[f64], inp: &Inputs, t: f64) -> [(Vec<f64>, Vec<f64>); 2] {
    let mut g = dynamics::Workspace::new(m);
    let mut r = recursive::Workspace::new(m);
    g.set_time(t);
    r.set_time(t);
    g.accelerations(m, x, inp).unwrap();
    r.accelerations(m, x, inp).unwrap();
    [
        (g.zdot().to_vec(), g.hinge_drive_forces().to_vec()),
        (r.zdot().to_vec(), r.hinge_drive_forces().to_vec()),
    ]
}

/// A prescribed revolute spinning a rigid body needs exactly `I θ̈`: the
/// spin-up's acceleration at several times, at non-zero rates (the
/// centripetal force has no moment about the axis). Round-off of a few
/// flops on O(1) numbers: 1e-13 relative.
#[test]
fn prescribed_revolute_needs_inertia_times_acceleration() {
    let m = build(&rotor(spin_up(6.0, 15.0)));
    let l = StateLayout::of(&m);
    for &t in &[0.5, 3.0, 7.5, 12.0] {
        let p = gyroflex::model::build::profile::spin_up(6.0, 15.0, t);
        let mut x = gyroflex::system::State::initial(&m).x;
        x[0] = p.q;
        x[l.nq] = p.u;
        for (zdot, tau) in both(&m, &x, &Inputs::new(&m), t) {
            assert!((zdot[0] - p.a).abs() < 1e-15, "u̇ = {} vs {}", zdot[0], p.a);
            let want = ROTOR_INERTIA * p.a;
            assert!(
                (tau[0] - want).abs() < 1e-13 * want.abs(),
                "τ = {} vs I α = {want}",
                tau[0]
            );
        }
    }
}

/// q, u of a spin-up coordinate equal the analytic profile at every output
/// (they are put back on it, and the integrated values before that differ
/// by less than the solver's tolerance: checked through the energy of the
/// rigid rotor, `½ I u²`, which is computed from the integrated speed's
/// effect on nothing else), and u̇ equals the profile's at every time.
#[test]
fn spin_up_profile_is_followed() {
    let mut sim = Simulation::new(build(&rotor(spin_up(6.0, 15.0))));
    let l = sim.layout();
    for n in 1..=40 {
        let t = 0.5 * n as f64;
        sim.advance_to(t).unwrap();
        let p = gyroflex::model::build::profile::spin_up(6.0, 15.0, t);
        let x = &sim.state().x;
        assert!((x[0] - p.q).abs() <= 1e-12 * p.q.abs().max(1.0), "q at {t}");
        assert!(
            (x[l.nq] - p.u).abs() <= 1e-12 * p.u.abs().max(1.0),
            "u at {t}"
        );
        let mut dx = vec![0.0; l.len()];
        let xs = x.clone();
        sim.derivative(&xs, &mut dx).unwrap();
        assert!((dx[l.nq] - p.a).abs() < 1e-15, "u̇ at {t}");
        // The required torque's work is the kinetic energy: W_motor = ½ I u²
        // to the integration tolerance (1e-12 relative per step, ~1e-10 here).
        let w = sim.state().x[l.w_motor()];
        let e = 0.5 * ROTOR_INERTIA * p.u * p.u;
        assert!(
            (w - e).abs() < 1e-9 * e.max(1.0),
            "W_motor {w} vs ½Iu² {e} at {t}"
        );
    }
}

/// A free-floating base with a prescribed joint: the linear and angular
/// momenta stay at zero to 1e-10 of the arm's own momentum scale
/// (`I_arm Ωs` ≈ 40 N m s), while the base turns (the reaction).
#[test]
fn free_floating_base_with_prescribed_joint_conserves_momentum() {
    let mut sim = Simulation::new(build(&robot(spin_up(2.0, 3.0))));
    let scale = 40.0;
    let (mut turned, mut worst) = (0.0f64, 0.0f64);
    for n in 1..=10 {
        sim.advance_to(0.5 * n as f64).unwrap();
        let q = sim.quantities().unwrap();
        worst = worst.max(q.h_N.norm().max(q.p_N.norm()) / scale);
        assert!(q.h_N.norm() < 1e-10 * scale, "|H| = {:e}", q.h_N.norm());
        assert!(q.p_N.norm() < 1e-10 * scale, "|p| = {:e}", q.p_N.norm());
        let l = sim.layout();
        turned = turned.max(sim.state().x[l.nq + 5].abs());
    }
    println!("prescribed joint on a free base: max(|H|, |p|)/40 = {worst:.2e}, base rate up to {turned:.3}");
    assert!(turned > 0.05, "the base's rate {turned} shows no reaction");
}

/// A jump of the rate command of an `input` coordinate is an impulse:
/// the system's momenta do not change (1e-12 of the arm's momentum,
/// round-off), the coordinate takes the commanded rate, the base reacts.
#[test]
fn input_rate_jump_is_a_momentum_conserving_impulse() {
    let m = build(&robot(prescribed("input")));
    let idx = m.bodies[m.body_index("arm").unwrap()].u_offset;
    let mut sim = Simulation::new(m);
    sim.advance_to(0.2).unwrap();
    let l = sim.layout();
    let q0 = sim.quantities().unwrap();
    let (h0, b0) = (q0.h_N, q0.energy() - sim.state().x[l.w_motor()]);
    sim.inputs_mut().u_cmd[idx] = 1.5;
    sim.inputs_changed().unwrap();
    let q = sim.quantities().unwrap();
    // The impulsive work is booked in W_motor: E − W_motor is unchanged
    // (round-off of the O(10 J) kinetic energy). This checks the booking is
    // applied; the physics of the jump is the momentum check below.
    let b1 = q.energy() - sim.state().x[l.w_motor()];
    assert!(
        q.kinetic > 1.0 && (b1 - b0).abs() < 1e-12 * q.kinetic,
        "Δ(E − W) = {:e}",
        b1 - b0
    );
    println!(
        "u_cmd impulse: |ΔH| = {:.2e} N m s, Δ(E − W) = {:.2e} J, T = {:.2} J",
        (q.h_N - h0).norm(),
        b1 - b0,
        q.kinetic
    );
    assert!(
        (q.h_N - h0).norm() < 1e-12 * 30.0,
        "ΔH = {:e}",
        (q.h_N - h0).norm()
    );
    assert!(q.p_N.norm() < 1e-12 * 30.0);
    assert_eq!(sim.state().x[l.nq + idx], 1.5);
    assert!(
        sim.state().x[l.nq + 5].abs() > 1e-3,
        "no reaction on the base"
    );
    // Held: the arm keeps the rate while the simulation runs.
    sim.advance_to(1.0).unwrap();
    assert!((sim.state().x[l.nq + idx] - 1.5).abs() < 1e-12);
    assert!((sim.quantities().unwrap().h_N - h0).norm() < 1e-9 * 30.0);
}

/// The servo with `inertia` equal to the rotor's closes the loop
/// `q̈ + 2ζω q̇ + ω² q = ω² q_cmd` (eq. (7.12)): its step response is the
/// analytic second-order one (ω = 2 rad/s, ζ = 0.6) to 1e-8 rad (dopri5 at
/// 1e-12).
#[test]
fn servo_step_response_has_the_documented_bandwidth() {
    let (w, z) = (2.0, 0.6);
    let m = build(&rotor(servo(w, z, None, Some(ROTOR_INERTIA))));
    let mut sim = Simulation::new(m);
    sim.inputs_mut().q_cmd[0] = 0.1;
    let wd = w * (1.0 - z * z).sqrt();
    let mut worst = 0.0f64;
    for n in 1..=30 {
        let t = 0.2 * n as f64;
        sim.advance_to(t).unwrap();
        let env = (-z * w * t).exp();
        let want = 0.1 * (1.0 - env * ((wd * t).cos() + z * w / wd * (wd * t).sin()));
        let q = sim.state().x[0];
        worst = worst.max((q - want).abs());
        assert!((q - want).abs() < 1e-8, "q({t}) = {q}, analytic {want}");
    }
    println!("servo step response: max |q − q_analytic| = {worst:.2e} rad");
}

/// The default servo inertia is the body's own about the axis.
#[test]
fn servo_inertia_defaults_to_the_body_about_its_axis() {
    let m = build(&rotor(servo(2.0, 0.6, None, None)));
    match &m.bodies[0].joint.drives[0] {
        gyroflex::model::HingeDrive::Servo(s) => {
            assert!((s.inertia.unwrap() - ROTOR_INERTIA).abs() < 1e-14)
        }
        d => panic!("{d:?}"),
    }
}

/// A large step saturates the servo: `tau_drive` is the limit and the
/// rotor accelerates at `limit / I`.
#[test]
fn servo_limit_saturates_the_drive_force() {
    let m = build(&rotor(servo(5.0, 1.0, Some(0.3), None)));
    let vars = VariableTable::new(&m);
    let tau_var = vars.variables[vars.find("rotor.joint.tau_drive[1]").unwrap()].var;
    let q_cmd = vars.variables[vars.find("rotor.joint.q_cmd[1]").unwrap()].var;
    let mut sim = Simulation::new(m);
    assert!(sim.set_input(q_cmd, 10.0));
    let out = sim.evaluate().unwrap();
    assert_eq!(out.read(tau_var), 0.3);
    let mut dx = vec![0.0; sim.layout().len()];
    let x = sim.state().x.clone();
    sim.derivative(&x, &mut dx).unwrap();
    let nq = sim.layout().nq;
    assert!((dx[nq] - 0.3 / ROTOR_INERTIA).abs() < 1e-14);
}

/// tau_drive of a free drive is the actuator input.
#[test]
fn free_drive_force_is_the_input() {
    let m = build(&spec_named("tree8_all_hinges"));
    let vars = VariableTable::new(&m);
    let mut sim = Simulation::new(m);
    let mut rng = Rng::new(3);
    let n = sim.inputs().tau.len();
    for k in 0..n {
        sim.inputs_mut().tau[k] = rng.uniform();
    }
    let tau = sim.inputs().tau.clone();
    let out = sim.evaluate().unwrap();
    let mut seen = 0;
    for b in &out.model().bodies {
        for k in 0..b.joint.nu {
            let name = format!("{}.joint.tau_drive[{}]", b.name, k + 1);
            let v = vars.variables[vars.find(&name).unwrap()].var;
            let want = if b.joint.actuated {
                tau[b.u_offset + k]
            } else {
                0.0
            };
            assert_eq!(out.read(v), want, "{name}");
            seen += 1;
        }
    }
    assert!(seen > 10);
}

/// `E − W_motor` is conserved with a prescribed (spin-up) and a servo
/// drive working: over 5 s to 1e-9 of the kinetic energy (dopri5 at 1e-12).
#[test]
fn energy_balance_holds_with_prescribed_and_servo_drives() {
    for drive in [spin_up(2.0, 3.0), servo(3.0, 0.4, Some(50.0), None)] {
        let label = format!("{:?}", drive.mode);
        let mut sim = Simulation::new(build(&robot(drive)));
        let idx = 6;
        if let Some(k) = sim.inputs().q_cmd.get(idx).copied() {
            sim.inputs_mut().q_cmd[idx] = k + 1.0;
        }
        let l = sim.layout();
        let b0 = sim.quantities().unwrap().energy() - sim.state().x[l.w_motor()];
        let (mut tmax, mut worst) = (0.0f64, 0.0f64);
        for n in 1..=10 {
            sim.advance_to(0.5 * n as f64).unwrap();
            let q = sim.quantities().unwrap();
            tmax = tmax.max(q.kinetic);
            let b = q.energy() - sim.state().x[l.w_motor()];
            worst = worst.max((b - b0).abs() / tmax.max(1.0));
            assert!(
                (b - b0).abs() < 1e-9 * tmax.max(1.0),
                "{label}: Δ(E − W) = {:e}",
                b - b0
            );
        }
        println!("{label}: max |Δ(E − W_motor)| / T_max = {worst:.2e} (T_max = {tmax:.1} J)");
        assert!(tmax > 1.0, "{label}: nothing moved ({tmax})");
    }
}

/// The tree with every hinge kind: prescribed, servo and free drives mixed
/// (the spherical and free hinges stay free), VSCMGs in every drive mode.
fn tree_with_drives(name: &str, drive: DriveMode) -> Model {
    let mut s = spec_named(name);
    for d in &mut s.vscmgs {
        d.drive = drive;
    }
    s.gravity = [0.4, -9.81, 1.3];
    let table = HingeDriveSpec {
        table: Some(vec![[0.0, 0.0], [1.0, 0.4], [2.0, -0.2], [3.5, 0.3]]),
        ..prescribed("table")
    };
    let constant = HingeDriveSpec {
        rate: Some(0.7),
        ..prescribed("constant_rate")
    };
    for b in &mut s.bodies {
        let d = match b.name.as_str() {
            "b2" => DriveSpecs::One(spin_up(3.0, 2.0)),
            "b3" => DriveSpecs::One(servo(4.0, 0.7, Some(20.0), None)),
            "b5" => {
                DriveSpecs::PerSpeed(vec![prescribed("input"), servo(3.0, 0.5, None, Some(0.8))])
            }
            "b6" => DriveSpecs::PerSpeed(vec![servo(2.0, 1.0, None, Some(2.0)), constant.clone()]),
            "b7" => DriveSpecs::PerSpeed(vec![
                free(),
                table.clone(),
                servo(1.0, 0.3, None, Some(1.5)),
            ]),
            _ => continue,
        };
        // Profile coordinates start on their profiles.
        let specs = match &d {
            DriveSpecs::One(x) => vec![x.clone()],
            DriveSpecs::PerSpeed(v) => v.clone(),
        };
        if let Some(u0) = b.joint.u0.as_mut() {
            for (k, x) in specs.iter().enumerate() {
                match x.profile.as_deref() {
                    Some("spin_up") => u0[k] = 0.0,
                    Some("constant_rate") => u0[k] = x.rate.unwrap(),
                    _ => {}
                }
            }
        }
        b.joint.drive = Some(d);
    }
    build(&s)
}

/// Both formulations agree on accelerations, device torques and drive
/// forces at random states, times and commands to 1e-11 relative (the
/// round-off bound of tests/recursive_agreement.rs: O(κ ε) with κ(M) ≤
/// 1e4), on the rigid and the flexible tree, every VSCMG drive mode.
#[test]
fn formulations_agree_with_mixed_drives() {
    for name in ["tree8_all_hinges", "tree8_flexible"] {
        for drive in [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed] {
            let m = tree_with_drives(name, drive);
            let n_prescribed = m
                .bodies
                .iter()
                .flat_map(|b| &b.joint.drives)
                .filter(|d| d.is_prescribed())
                .count();
            assert_eq!(n_prescribed, 4);
            let mut rng = Rng::new(17);
            let (mut ez, mut et) = (0.0f64, 0.0f64);
            for _ in 0..30 {
                let mut x = random_state(&m, &mut rng, 300.0);
                let l = StateLayout::of(&m);
                for (i, d) in m.devices.iter().enumerate() {
                    if d.gimbal == Channel::Locked {
                        x[l.gamma_dot().start + i] = 0.0;
                    }
                }
                let mut inp = Inputs::new(&m);
                for k in 0..m.nu {
                    inp.tau[k] = 3.0 * rng.uniform();
                    inp.u_cmd[k] = rng.uniform();
                    inp.q_cmd[k] = rng.uniform();
                }
                for i in 0..m.devices.len() {
                    inp.gamma_dot_cmd[i] = rng.uniform();
                    inp.omega_cmd[i] = 300.0 * rng.uniform();
                    inp.omega_dot_cmd[i] = 5.0 * rng.uniform();
                    inp.u_g_cmd[i] = 0.3 * rng.uniform();
                    inp.u_s_cmd[i] = 0.3 * rng.uniform();
                }
                let t = 4.0 * (rng.uniform() + 1.0) - 0.5;
                let [(zg, tg), (zr, tr)] = both(&m, &x, &inp, t);
                let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                let d = |a: &[f64], b: &[f64]| {
                    a.iter()
                        .zip(b)
                        .fold(0.0f64, |s, (x, y)| s.max((x - y).abs()))
                };
                ez = ez.max(d(&zg, &zr) / inf(&zg));
                et = et.max(d(&tg, &tr) / inf(&tg));
            }
            println!("{name} {drive:?}: rel Δż = {ez:.2e}, rel Δτ_drive = {et:.2e}");
            assert!(ez < 1e-11, "{name} {drive:?}: ż differ by {ez:e}");
            assert!(et < 1e-11, "{name} {drive:?}: τ_drive differ by {et:e}");
        }
    }
}

/// The impulse of a jump of an input coordinate's rate agrees between the
/// formulations (1e-11 relative) on the mixed tree.
#[test]
fn formulations_agree_on_the_hinge_impulse() {
    let m = tree_with_drives("tree8_flexible", DriveMode::Prescribed);
    let mut rng = Rng::new(5);
    let x = random_state(&m, &mut rng, 300.0);
    let inp = Inputs::new(&m);
    let gimbal: Vec<f64> = (0..m.devices.len()).map(|_| rng.uniform()).collect();
    let mut hinge = vec![0.0; m.nu];
    let b5 = &m.bodies[m.body_index("b5").unwrap()];
    hinge[b5.u_offset] = 0.8;
    let mut g = dynamics::Workspace::new(&m);
    let mut r = recursive::Workspace::new(&m);
    g.drive_impulse(&m, &x, &inp, &gimbal, &hinge).unwrap();
    r.drive_impulse(&m, &x, &inp, &gimbal, &hinge).unwrap();
    assert_eq!(g.zdot()[b5.u_offset], 0.8);
    let scale = g.zdot().iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let diff = g
        .zdot()
        .iter()
        .zip(r.zdot())
        .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
    assert!(
        diff < 1e-11 * scale,
        "impulses differ by {:e}",
        diff / scale
    );
}

/// Drives on quaternion hinges, and malformed drives, are refused with
/// the file's field named.
#[test]
fn bad_drives_are_model_errors() {
    let cases: [(&str, &str, &str); 5] = [
        ("[body.joint]\ntype = \"spherical\"\ndrive = [{ mode = \"servo\", bandwidth = 1.0 }, {}, {}]", "body[0].joint.drive[0].mode", "spherical"),
        ("[body.joint]\ntype = \"revolute\"\ndrive = { mode = \"prescribed\" }", "body[0].joint.drive.profile", "profile"),
        ("[body.joint]\ntype = \"revolute\"\ndrive = { mode = \"servo\" }", "body[0].joint.drive.bandwidth", "value"),
        ("[body.joint]\ntype = \"universal\"\naxis2 = [1.0, 0.0, 0.0]\ndrive = { mode = \"servo\", bandwidth = 1.0 }", "body[0].joint.drive", "2 drives"),
        ("[body.joint]\ntype = \"revolute\"\ndrive = { mode = \"prescribed\", profile = \"table\", table = [[0.0, 1.0], [0.0, 2.0]] }", "body[0].joint.drive.table", "increasing"),
    ];
    for (joint, path, word) in cases {
        let text = format!(
            "name = \"t\"\n[[body]]\nname = \"b\"\nparent = \"ground\"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n{joint}\n"
        );
        let spec: ModelFile = toml::from_str(&text).unwrap();
        let e = Model::from_spec(&spec).unwrap_err();
        assert_eq!(e.path, path, "{e}");
        assert!(e.message.contains(word), "{e}");
    }
}

/// Models without drives keep their variable table's first entries: the
/// drive variables come after all others.
#[test]
fn drive_variables_come_last() {
    let m = build(&spec_named("tree8_all_hinges"));
    let vars = VariableTable::new(&m);
    let first = vars
        .variables
        .iter()
        .position(|v| v.name.contains("tau_drive"))
        .unwrap();
    assert!(vars.variables[first..]
        .iter()
        .all(|v| v.name.contains(".joint.")));
    let n_speeds: usize = m.bodies.iter().map(|b| b.joint.nu).sum();
    assert_eq!(vars.variables.len() - first, n_speeds);
    let _ = Profile::Input;
}

/// A base on a prescribed (here: held, rate 0) ground revolute carrying an
/// arm on a sprung revolute: with the base constrained the arm swings at
/// `ω = √(k / I_arm)` (k = 8 N m/rad, I_arm = 0.1 + 2·0.5² = 0.6 kg m²);
/// a free base would couple in and raise it (asserted: by more than 10 %).
const HELD_BASE: &str = r#"
name = "held_base"
[[body]]
name = "base"
parent = "ground"
mass = 5.0
inertia = [1.0, 1.0, 2.0]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
drive = { mode = "prescribed", profile = "constant_rate", rate = 0.0 }
[[body]]
name = "arm"
parent = "base"
mass = 2.0
com = [0.5, 0.0, 0.0]
inertia = [0.1, 0.1, 0.1]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
parent_frame = { position = [1.0, 0.0, 0.0] }
stiffness = [8.0]
"#;

/// `modes`, `matrices` and `linearize` treat the prescribed base as
/// constrained: one speed in the matrices, two states fewer in the state
/// space, and the locked-base frequency (eigen-solve round-off, 1e-10
/// relative; the linearization's Richardson differences, 1e-7).
#[test]
fn analyses_treat_prescribed_coordinates_as_constrained() {
    use gyroflex::analysis::{labelled_matrices, linearize::linearize, modes::modal_analysis};
    let want = (8.0f64 / 0.6).sqrt();
    let m = build(&spec_from_str(HELD_BASE));
    let x = gyroflex::system::State::initial(&m);
    let modes = modal_analysis(&m, &x.x).unwrap().modes;
    assert_eq!(modes.len(), 1);
    let w = modes[0].frequency_hz * 2.0 * std::f64::consts::PI;
    assert!((w - want).abs() < 1e-10 * want, "ω = {w}, want {want}");
    let mats = labelled_matrices(&m, &x.x).unwrap();
    let mm = mats.iter().find(|l| l.name == "M").unwrap();
    assert_eq!(mm.rows, vec!["arm.joint.u[1]".to_string()]);
    assert!((mm.data[(0, 0)] - 0.6).abs() < 1e-14);
    let ss = linearize(&m, &x).unwrap();
    assert!(!ss.state_labels.iter().any(|l| l.starts_with("base.joint")));
    assert_eq!(ss.a.nrows(), ss.full_state_labels.len() - 2);
    let eig = ss.a.complex_eigenvalues();
    let top = eig.iter().map(|e| e.im.abs()).fold(0.0f64, f64::max);
    assert!(
        (top - want).abs() < 1e-7 * want,
        "linearized ω = {top}, want {want}"
    );
    // The same system with a free base has a higher frequency.
    let mut s = spec_from_str(HELD_BASE);
    s.bodies[0].joint.drive = None;
    let free_base = build(&s);
    let w_free = modal_analysis(&free_base, &x.x).unwrap().modes[0].frequency_hz
        * 2.0
        * std::f64::consts::PI;
    assert!(w_free > want * 1.1, "free base: {w_free}");
}

/// A table profile read from a CSV file next to the model file: the
/// coordinate starts on the table and passes through its knots (the
/// spline interpolates them: round-off, 1e-12), with the rate and
/// acceleration of the spline in the dynamics.
#[test]
fn table_profile_from_a_csv_file() {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("drives_table");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("profile.csv"),
        "# a swing\nt,q\n0.0,0.2\n1.0,0.5\n2.0,-0.1\n3.0,0.0\n",
    )
    .unwrap();
    let text = ROTOR.replace(
        "axis = [0.0, 0.0, 1.0]",
        "axis = [0.0, 0.0, 1.0]\ndrive = { mode = \"prescribed\", profile = \"table\", file = \"profile.csv\" }",
    );
    std::fs::write(dir.join("rotor.toml"), text).unwrap();
    let m = Model::from_file(&dir.join("rotor.toml")).unwrap();
    assert_eq!(m.bodies[0].joint.q0, vec![0.2]);
    let mut sim = Simulation::new(m);
    for (t, q) in [(1.0, 0.5), (2.0, -0.1), (3.0, 0.0)] {
        sim.advance_to(t).unwrap();
        assert!(
            (sim.state().x[0] - q).abs() < 1e-12,
            "q({t}) = {}",
            sim.state().x[0]
        );
    }
    std::fs::write(dir.join("profile.csv"), "t,q\n0.0,0.2\n1.0\n").unwrap();
    let e = Model::from_file(&dir.join("rotor.toml")).unwrap_err();
    assert_eq!(e.path, "body[0].joint.drive.file", "{e}");
    assert!(e.message.contains("line 3"), "{e}");
}

/// A rotor alone on a servo hinge whose `inertia` is its own: `matrices`
/// and `modes` carry the servo's gains (eq. (7.15)), so there is one mode,
/// at `ω_bw` with damping ratio `ζ` (1e-9), and (6.4) still holds at the
/// state (the tests of tests/matrices.rs check that on every example,
/// the space robot's servo joints included). Before, the servo was only a
/// force in `Q_ext` and `modes` saw a free rotor (no mode).
#[test]
fn modes_see_a_servo_as_its_stiffness_and_damping() {
    let (w, z) = (2.0, 0.3);
    let m = build(&rotor(servo(w, z, None, Some(ROTOR_INERTIA))));
    let x = gyroflex::system::State::initial(&m).x;
    let a = gyroflex::analysis::modes::modal_analysis(&m, &x).unwrap();
    assert_eq!(a.modes.len(), 1, "{:?}", a.modes.len());
    let mode = &a.modes[0];
    let wn = mode.natural_frequency_hz * 2.0 * std::f64::consts::PI;
    assert!((wn - w).abs() < 1e-9 * w, "{wn} vs {w}");
    assert!(
        (mode.damping_ratio - z).abs() < 1e-9,
        "{}",
        mode.damping_ratio
    );
    // Saturated (a command far away with a small limit): no stiffness.
    let m = build(&rotor(servo(w, z, Some(1e-6), Some(ROTOR_INERTIA))));
    let mut ws = gyroflex::dynamics::Workspace::new(&m);
    let mut inputs = gyroflex::system::Inputs::new(&m);
    inputs.q_cmd[0] = 10.0;
    let gm = gyroflex::dynamics::global_matrices(&m, &mut ws, &x, &inputs).unwrap();
    assert_eq!(gm.k[(0, 0)], 0.0);
    assert_eq!(gm.q_ext[0], 1e-6);
}
