//! The rigid cluster's dedicated derivative (`dynamics::cluster`,
//! docs/derivation.md §15) against the general global path (assembly of
//! the augmented mass matrix, eq. (6.2)–(6.3), and the reduced Cholesky
//! solve, eq. (7.1)–(7.2)): the same equations, so the same results to
//! round-off, at random states, times and inputs, for every hinge kind and
//! every drive mode of every channel, and over the whole torqued-bus run.

mod common;

use common::{build, random_state, spec_from_str, Rng};
use gyroflex::dynamics::Workspace;
use gyroflex::model::{Channel, Model};
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{derivative, Formulation, Inputs, Motion, StateLayout};
use nalgebra::Vector3;

/// One rigid body with four VSCMGs (the bus's pyramid, offset centre of
/// mass, products of inertia), gravity, two point loads (body and inertial
/// frame) and the hinge `[body.joint]` table `joint`.
fn cluster_toml(joint: &str) -> String {
    let mut t = format!(
        r#"
name = "cluster"
gravity = [0.3, -9.81, 1.2]
[[body]]
name = "bus"
parent = "ground"
mass = 500.0
com = [0.05, -0.02, 0.11]
inertia = [86.0, 85.0, 113.0]
inertia_products = [0.5, -0.3, 0.2]
loads = [
  {{ name = "p_body", position = [0.4, -0.7, 0.25], frame = "body" }},
  {{ name = "p_inertial", position = [-0.3, 0.5, 0.6], frame = "inertial" }},
]
[body.joint]
{joint}
"#
    );
    let axes = [
        (
            [0.8165408118857462, 0.0, 0.5772877120855479],
            [0.0, 1.0, 0.0],
        ),
        (
            [0.0, 0.8165408118857462, 0.5772877120855479],
            [-1.0, 0.0, 0.0],
        ),
        (
            [-0.8165408118857462, 0.0, 0.5772877120855479],
            [0.0, -1.0, 0.0],
        ),
        (
            [0.0, -0.8165408118857462, 0.5772877120855479],
            [1.0, 0.0, 0.0],
        ),
    ];
    for (i, (g, s)) in axes.iter().enumerate() {
        t += &format!(
            r#"
[[vscmg]]
name = "cmg{i}"
body = "bus"
position = [{}, {}, 0.3]
gimbal_axis = {g:?}
spin_axis = {s:?}
mass = 8.0
I_Gs = 0.01
I_Gt = 0.012
I_Gg = 0.015
I_Ws = 0.05
I_Wt = 0.03
Omega0 = 600.0
servo = {{ gimbal_bandwidth = 20.0, wheel_bandwidth = 5.0, gimbal_torque_limit = 0.3 }}
"#,
            0.5 * (i as f64).cos(),
            0.5 * (i as f64).sin()
        );
    }
    t
}

/// Every hinge kind, with frame offsets and rotations, springs, dampers
/// and (on one) a servo drive.
const JOINTS: [(&str, &str); 9] = [
    (
        "free",
        r#"type = "free"
parent_frame = { position = [0.1, 0.2, -0.3], orientation = [0.5, 0.5, 0.5, 0.5] }
child_frame = { position = [0.3, -0.1, 0.2], orientation = [0.7071067811865476, 0.0, 0.7071067811865476, 0.0] }
damping = [1.0, 2.0, 3.0, 0.4, 0.5, 0.6]"#,
    ),
    (
        "free, undamped (decoupled solve (15.8))",
        r#"type = "free"
parent_frame = { position = [0.1, 0.2, -0.3], orientation = [0.5, 0.5, 0.5, 0.5] }
child_frame = { position = [0.3, -0.1, 0.2], orientation = [0.7071067811865476, 0.0, 0.7071067811865476, 0.0] }"#,
    ),
    ("free (bus frames, (15.8))", r#"type = "free""#),
    (
        "spherical",
        r#"type = "spherical"
child_frame = { position = [0.3, -0.1, 0.2] }
stiffness = [40.0, 40.0, 40.0]
damping = [0.4, 0.5, 0.6]"#,
    ),
    (
        "revolute (servo)",
        r#"type = "revolute"
axis = [0.48, 0.6, 0.64]
child_frame = { position = [0.5, 0.1, 0.0] }
drive = { mode = "servo", bandwidth = 3.0, limit = 500.0 }"#,
    ),
    (
        "universal",
        r#"type = "universal"
axis = [1.0, 0.0, 0.0]
axis2 = [0.0, 1.0, 0.0]
child_frame = { position = [0.2, 0.4, -0.1] }
stiffness = [10.0, 20.0]
damping = [0.3, 0.7]"#,
    ),
    (
        "planar",
        r#"type = "planar"
axis = [0.0, 0.0, 1.0]
child_frame = { position = [0.2, 0.0, 0.1] }
damping = [1.0, 1.0, 0.2]"#,
    ),
    (
        "cylindrical",
        r#"type = "cylindrical"
axis = [0.6, 0.0, 0.8]
stiffness = [5.0, 100.0]"#,
    ),
    (
        "prismatic",
        r#"type = "prismatic"
axis = [0.0, 1.0, 0.0]
child_frame = { position = [0.2, 0.0, 0.1] }
damping = [3.0]"#,
    ),
];

const CHANNELS: [Channel; 4] = [
    Channel::Torque,
    Channel::Servo,
    Channel::Prescribed,
    Channel::Locked,
];

/// Random inputs: motor torques O(0.5), rate and speed commands, hinge
/// actuators, origin and point loads O(10).
fn random_inputs(m: &Model, rng: &mut Rng) -> Inputs {
    let mut inp = Inputs::new(m);
    for i in 0..m.devices.len() {
        inp.u_g_cmd[i] = 0.5 * rng.uniform();
        inp.u_s_cmd[i] = 0.5 * rng.uniform();
        inp.gamma_dot_cmd[i] = rng.uniform();
        inp.omega_cmd[i] = 400.0 * rng.uniform();
        inp.omega_dot_cmd[i] = 10.0 * rng.uniform();
    }
    for v in inp
        .tau
        .iter_mut()
        .chain(inp.q_cmd.iter_mut())
        .chain(inp.u_cmd.iter_mut())
    {
        *v = 5.0 * rng.uniform();
    }
    let mut v3 = |s: f64| Vector3::new(rng.uniform(), rng.uniform(), rng.uniform()) * s;
    inp.f_ext[0] = v3(10.0);
    inp.t_ext[0] = v3(3.0);
    for k in 0..inp.load_f.len() {
        inp.load_f[k] = v3(10.0);
        inp.load_t[k] = v3(3.0);
    }
    inp
}

fn inf_norm<'a>(v: impl IntoIterator<Item = &'a f64>) -> f64 {
    v.into_iter().fold(0.0, |a, b| a.max(b.abs()))
}

/// `‖a − b‖∞ / ‖b‖∞` (0 when both vanish).
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    let s = inf_norm(b);
    if s == 0.0 {
        d
    } else {
        d / s
    }
}

/// Round-off bound, relative per group. Both paths evaluate the same
/// closed-form terms ((6.2)–(6.3) in N components, (15.1)–(15.5) in B) and
/// solve the same symmetric positive definite system, the general path by
/// a Cholesky factorisation of the assembled 𝓜 with the channels eliminated
/// numerically, the cluster by the same elimination in closed form
/// (eq. (15.4)); each is backward stable, so they differ by O(κ ε) relative
/// with `κ(M_red) ≲ 1e3` here (500 kg against 86 kg m² and 0.05 kg m² wheels,
/// ε = 2.2e-16): a few 1e-14. The forces contain terms up to
/// `I_Ws Ω² ≈ 0.05 · 500² ≈ 1.2e4` N m that cancel to the O(1) result, which
/// the groups' scales (O(1)–O(1e2)) absorb. 1e-13 is then a few times the
/// measured figure (printed) and ~1e9 below any modelling difference (a
/// dropped gyroscopic or coupling term is ≥ 1e-4 relative).
const BOUND: f64 = 1e-13;

/// The largest relative differences (accelerations u̇ | γ̈ | Ω̇, the rest
/// of ẋ, motor torques, hinge drive forces, motion) over `n` random
/// states, inputs and times of model `m`.
fn compare(m: &Model, n: usize, seed: u64) -> [f64; 7] {
    let mut rng = Rng::new(seed);
    let mut fast = Workspace::new(m);
    assert!(fast.uses_cluster(), "{} must take the cluster path", m.name);
    let mut gen = Workspace::general(m);
    let l = StateLayout::of(m);
    let (nq, nu, nd) = (l.nq, l.nu, l.nd);
    let mut worst = [0.0f64; 7];
    let (mut dx_f, mut dx_g) = (vec![0.0; l.len()], vec![0.0; l.len()]);
    let (mut mo_f, mut mo_g) = (Motion::new(m), Motion::new(m));
    for _ in 0..n {
        let mut x = random_state(m, &mut rng, 500.0);
        for (i, d) in m.devices.iter().enumerate() {
            if d.gimbal == Channel::Locked {
                x[l.gamma_dot().start + i] = 0.0;
            }
        }
        let inp = random_inputs(m, &mut rng);
        let t = 10.0 * rng.uniform();
        fast.set_time(t);
        gen.set_time(t);
        derivative(&mut fast, m, &inp, &x, &mut dx_f).unwrap();
        derivative(&mut gen, m, &inp, &x, &mut dx_g).unwrap();
        let groups = [
            nq..nq + nu,
            nq + nu + nd..nq + nu + 2 * nd,
            nq + nu + 2 * nd..nq + nu + 3 * nd,
        ];
        for (k, r) in groups.into_iter().enumerate() {
            worst[k] = worst[k].max(rel_diff(&dx_f[r.clone()], &dx_g[r]));
        }
        // q̇, γ̇ and the two power rows.
        let rest: Vec<usize> = (0..nq)
            .chain(nq + nu..nq + nu + nd)
            .chain(l.w_motor()..l.len())
            .collect();
        let (rf, rg): (Vec<f64>, Vec<f64>) = rest.iter().map(|&k| (dx_f[k], dx_g[k])).unzip();
        worst[3] = worst[3].max(rel_diff(&rf, &rg));
        let torques = |w: &Workspace| -> Vec<f64> {
            (0..nd)
                .flat_map(|i| {
                    let t = w.motor_torques(i);
                    [t.u_g, t.u_s]
                })
                .collect()
        };
        worst[4] = worst[4].max(rel_diff(&torques(&fast), &torques(&gen)));
        worst[5] = worst[5].max(rel_diff(
            fast.hinge_drive_forces(),
            gen.hinge_drive_forces(),
        ));
        fast.motion(m, &x, &mut mo_f);
        gen.motion(m, &x, &mut mo_g);
        let flat = |mo: &Motion| -> Vec<f64> {
            let mut v = Vec::new();
            for b in &mo.bodies {
                v.extend(b.q_N_B);
                v.extend(b.C_N_B.iter());
                v.extend(b.r_BN_N.iter().chain(&b.v_BN_N).chain(&b.omega_BN_N));
            }
            for d in &mo.devices {
                for w in [d.omega_nN_N, d.g_N, d.s_N, d.t_N, d.r_N, d.v_N] {
                    v.extend(w.iter());
                }
            }
            for t in &mo.torques {
                v.extend([t.u_g, t.u_s]);
            }
            v
        };
        worst[6] = worst[6].max(rel_diff(&flat(&mo_f), &flat(&mo_g)));
    }
    worst
}

/// Device `i` of the model gets the channel pair number `(k + i) mod 16`,
/// so that over `k = 0..4` every (gimbal, wheel) pair of modes appears on
/// every device.
fn with_channels(mut m: Model, k: usize) -> Model {
    for (i, d) in m.devices.iter_mut().enumerate() {
        let c = (4 * k + i) % 16;
        d.gimbal = CHANNELS[c / 4];
        d.wheel = CHANNELS[c % 4];
    }
    m
}

/// Agreement of every result of an evaluation — ẋ (accelerations, rates,
/// powers), motor torques (applied and required), hinge drive forces,
/// motion — for every hinge kind and every (gimbal, wheel) pair of drive
/// modes, at 50 random states, inputs and times each. Would fail: a
/// missing or wrong term of (15.1)–(15.7) (a dropped product of inertia,
/// a sign of the eliminated channels' torque, the prescribed wheel's
/// `ŝ I_Ws Ω̇_cmd`) gives relative differences ≥ 1e-4.
#[test]
fn cluster_agrees_with_the_general_path_for_every_hinge_and_drive_mode() {
    let labels = [
        "u̇",
        "γ̈",
        "Ω̇",
        "q̇, γ̇, powers",
        "motor torques",
        "hinge drives",
        "motion",
    ];
    for (name, joint) in JOINTS {
        let base = build(&spec_from_str(&cluster_toml(joint)));
        let mut worst = [0.0f64; 7];
        for k in 0..4 {
            let m = with_channels(base.clone(), k);
            let w = compare(&m, 50, 17 + k as u64);
            for (a, b) in worst.iter_mut().zip(w) {
                *a = a.max(b);
            }
        }
        let line: Vec<String> = labels
            .iter()
            .zip(&worst)
            .map(|(l, w)| format!("{l} {w:.1e}"))
            .collect();
        println!("{name}: {}", line.join(", "));
        for (l, w) in labels.iter().zip(worst) {
            assert!(
                w < BOUND,
                "{name}: {l}: relative difference {w:e} ≥ {BOUND:e}"
            );
        }
    }
}

/// The AVX build of the cluster's derivative (taken when the CPU has AVX)
/// gives the same bits as the baseline build — the same operations in the
/// same order, no fused multiply-add — for every hinge kind and pair of
/// drive modes at 20 random states each; and with the origin load zero
/// (its terms skipped, eq. (15.5), (15.7)) on every other state, the
/// cluster still agrees with the general path within [`BOUND`]. Would
/// fail: a contraction to FMA or a reordered sum in one build (differences
/// of ~1e-16 relative instead of none); a skipped term that is not zero
/// (≥ 1e-4 relative).
#[test]
fn avx_build_is_bit_identical_and_zero_loads_agree() {
    let mut checked_avx = false;
    for (name, joint) in JOINTS {
        let base = build(&spec_from_str(&cluster_toml(joint)));
        for k in 0..4u64 {
            let m = with_channels(base.clone(), k as usize);
            let l = StateLayout::of(&m);
            let mut avx = Workspace::new(&m);
            let mut plain = Workspace::new(&m);
            let has_avx = avx.cluster.as_mut().unwrap().use_avx(true);
            assert!(!plain.cluster.as_mut().unwrap().use_avx(false));
            checked_avx |= has_avx;
            let mut gen = Workspace::general(&m);
            let mut rng = Rng::new(99 + k);
            let mut dx = [vec![0.0; l.len()], vec![0.0; l.len()], vec![0.0; l.len()]];
            for n in 0..20 {
                let mut x = random_state(&m, &mut rng, 500.0);
                for (i, d) in m.devices.iter().enumerate() {
                    if d.gimbal == Channel::Locked {
                        x[l.gamma_dot().start + i] = 0.0;
                    }
                }
                let mut inp = random_inputs(&m, &mut rng);
                if n % 2 == 0 {
                    inp.f_ext[0] = Vector3::zeros();
                    inp.t_ext[0] = Vector3::zeros();
                }
                let t = 10.0 * rng.uniform();
                for (w, d) in [&mut avx, &mut plain, &mut gen].into_iter().zip(&mut dx) {
                    w.set_time(t);
                    derivative(w, &m, &inp, &x, d).unwrap();
                }
                let bits = |v: &[f64]| v.iter().map(|a| a.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&dx[0]), bits(&dx[1]), "{name}, modes {k}, state {n}");
                let r = rel_diff(&dx[1][l.nq..], &dx[2][l.nq..]);
                assert!(r < BOUND, "{name}, modes {k}, state {n}: {r:e}");
            }
        }
    }
    println!("AVX build checked: {checked_avx}");
}

/// The models the cluster must not take go to the general path: several
/// bodies, flexible bodies, devices on nodes, imbalanced wheels, a
/// prescribed hinge coordinate. And the bus takes it.
#[test]
fn dispatch_takes_the_cluster_only_for_one_rigid_body() {
    let bus = build(&common::spec_named("bus_4vscmg"));
    assert!(Workspace::new(&bus).uses_cluster());
    assert!(!Workspace::general(&bus).uses_cluster());
    for name in [
        "bus_4vscmg_panels",
        "bus_4vscmg_flex_arrays",
        "space_robot",
        "tree8_all_hinges",
        "sada",
    ] {
        let m = build(&common::spec_named(name));
        assert!(!Workspace::new(&m).uses_cluster(), "{name}");
    }
    let prescribed = cluster_toml(
        r#"type = "revolute"
axis = [0.0, 0.0, 1.0]
u0 = [0.1]
drive = { mode = "prescribed", profile = "constant_rate", rate = 0.1 }"#,
    );
    assert!(!Workspace::new(&build(&spec_from_str(&prescribed))).uses_cluster());
}

/// The torqued bus over 20 s (constant gimbal torques 0.01 N m and wheel
/// torques 0.002 N m, the goal's inputs), rows every 0.1 s, simulated with
/// the cluster and with the general path; the largest differences of the
/// attitude quaternion, gimbal angles and gimbal rates.
fn torqued_bus_difference(s: gyroflex::model::schema::ModelFile) -> (f64, f64, f64) {
    let m = build(&s);
    let run = |engine: Engine| {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        for i in 0..m.devices.len() {
            sim.inputs_mut().u_g_cmd[i] = 0.01;
            sim.inputs_mut().u_s_cmd[i] = 0.002;
        }
        let mut rows = Vec::new();
        for k in 1..=200 {
            sim.advance_to(0.1 * k as f64).unwrap();
            rows.push(sim.state().x.clone());
        }
        rows
    };
    let fast = run(Engine::Global(Box::new(Workspace::new(&m))));
    let gen = run(Engine::Global(Box::new(Workspace::general(&m))));
    let l = StateLayout::of(&m);
    let (mut dq, mut dg, mut travel) = (0.0f64, 0.0f64, 0.0f64);
    for (a, b) in fast.iter().zip(&gen) {
        for k in 3..7 {
            dq = dq.max((a[k] - b[k]).abs());
        }
        for k in l.gamma().chain(l.gamma_dot()) {
            dg = dg.max((a[k] - b[k]).abs());
        }
        travel = travel.max(inf_norm(&a[l.gamma()]));
    }
    (dq, dg, travel)
}

/// The whole torqued-bus run, fixed-step RK4 (h = 1 ms, the model's
/// former solver): every step is the same on both paths, so the trajectories
/// differ only by the derivative's round-off (≤ 1e-13 relative, above)
/// accumulated over 20,000 steps and amplified by the gimbal dynamics
/// (measured 2e-14 quaternion, 1.1e-11 rad); bound 1e-10 (quaternion and
/// radians, rad/s). Would fail: the cluster's wheel inertia off by 1e-8
/// relative gave 9.4e-6 quaternion and 5.3e-3 rad (checked once).
#[test]
fn whole_torqued_bus_run_matches_the_general_path_with_rk4() {
    let mut spec = common::spec_named("bus_4vscmg");
    spec.solver.method = gyroflex::model::schema::Method::Rk4;
    spec.solver.step = 1e-3;
    let (dq, dg, travel) = torqued_bus_difference(spec);
    println!("torqued bus, RK4 1 ms, cluster vs general: max |Δq| = {dq:.2e}, max |Δγ|, |Δγ̇| = {dg:.2e} (gimbals travel {travel:.2} rad)");
    assert!(travel > 0.5, "the gimbals must travel large angles");
    assert!(dq < 1e-10 && dg < 1e-10, "{dq:e} {dg:e}");
}

/// The goal's run, DOP853 at rtol 1e-10, atol 1e-13: the error control
/// takes its step decisions from differences at the tolerance, so a
/// round-off change of the derivative can change a step and the
/// trajectories then differ at the size of the integration error (the
/// goal's 9e-8 rad against the converged reference), not of the round-off.
/// Bound: half the goal's accuracy (5e-8 rad gimbal, 5e-10 attitude
/// quaternion), so that a path meeting the goal cannot make the other miss
/// it by more than half (measured: 1.3e-8 rad, 2.3e-11).
#[test]
fn goal_run_matches_the_general_path_to_the_integration_error() {
    let mut s = common::with_dopri(common::spec_named("bus_4vscmg"), 1e-10, 1e-13);
    s.solver.method = gyroflex::model::schema::Method::Dop853;
    let (dq, dg, travel) = torqued_bus_difference(s);
    println!("torqued bus, DOP853 1e-10, cluster vs general: max |Δq| = {dq:.2e}, max |Δγ|, |Δγ̇| = {dg:.2e} (gimbals travel {travel:.2} rad)");
    assert!(travel > 0.5);
    assert!(dq < 5e-10 && dg < 5e-8, "{dq:e} {dg:e}");
}

/// `gyroflex simulate` of the bus over 0.5 s (RK4, 1 ms) against the bytes
/// the general path wrote (`tests/fixtures/rigid_cluster/bus_4vscmg_general.csv`,
/// the balanced fixture of `tests/imbalance.rs` before the cluster path,
/// which that fixture now replaces): every one of the 113 columns agrees to
/// `1e-13 max(|value|, 1)` (the unit floor for the conserved momenta,
/// O(1e-14) noise, and the unit-size quaternions and axes; measured
/// largest difference 3.3e-15). Would fail: a cluster term wrong by 1e-10
/// relative moves the attitude or gimbal columns by more.
#[test]
fn simulate_output_matches_the_general_paths_fixture() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(["simulate", "-q", &format!("{root}/models/bus_4vscmg.toml")])
        .args(["--t-end", "0.5", "--dt-out", "0.1"])
        // The fixture's solver (the model's former default).
        .args(["--method", "rk4", "--step", "0.001"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let want = std::fs::read_to_string(format!(
        "{root}/tests/fixtures/rigid_cluster/bus_4vscmg_general.csv"
    ))
    .unwrap();
    let got = String::from_utf8(out.stdout).unwrap();
    let (mut lg, mut lw) = (got.lines(), want.lines());
    assert_eq!(lg.next(), lw.next(), "the same columns");
    let mut worst = 0.0f64;
    let mut rows = 0;
    for (a, b) in lg.zip(lw) {
        rows += 1;
        for (x, y) in a.split(',').zip(b.split(',')) {
            let (x, y): (f64, f64) = (x.parse().unwrap(), y.parse().unwrap());
            worst = worst.max((x - y).abs() / y.abs().max(1.0));
        }
    }
    println!("bus, simulate 0.5 s, cluster vs the general path's fixture: {worst:.1e}");
    assert_eq!(rows, 6);
    assert!(worst < 1e-13, "{worst:e}");
}
