//! Rotor imbalance (issue #18, docs/derivation.md §14): the model-file
//! fields and their errors, the wheel angle θ in the state, the simple
//! model's loads `U_s Ω² w2` and `U_d Ω² w2` (eq. (14.3)–(14.4)) with their
//! work in `W_ext` (eq. (14.5)) in both formulations, the outputs
//! `<dev>.theta`, `F_imb`, `T_imb`, the parameters, and balanced models
//! unchanged bit for bit.

mod common;

use common::{build, random_state, spec_from_str, spec_named, Rng};
use gyroflex::dynamics::{self, global_matrices};
use gyroflex::model::load::Format;
use gyroflex::model::schema::{ImbalanceModel, ImbalanceSpec, ModelFile};
use gyroflex::model::{Channel, Model};
use gyroflex::parameters::parameters;
use gyroflex::recursive;
use gyroflex::simulation::{Engine, Simulation};
use gyroflex::system::{derivative, Inputs, StateLayout};
use gyroflex::variables::{Var, VariableTable};
use nalgebra::Vector3;
use std::process::Command;

/// 3000 rpm [rad/s].
const OMEGA_3000_RPM: f64 = 3000.0 * std::f64::consts::PI / 30.0;

/// A free hub (53 kg with the device) with one VSCMG off its centre of mass
/// (gimbal axis z, spin axis x), wheel at 3000 rpm, a simple-model
/// imbalance `U_s = 1e-4 kg m` (a 50 µm offset of the 2 kg wheel) and
/// `U_d = 2e-5 kg m²`, θ(0) = 0.3 rad. `{kind}`, `{drive}` are replaced.
const HUB: &str = r#"
name = "imbalanced_hub"
[solver]
method = "dop853"
rtol = 1e-13
atol = 1e-15
[[body]]
name = "hub"
parent = "ground"
mass = 50.0
inertia = [4.0, 5.0, 6.0]
inertia_products = [0.1, -0.05, 0.08]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.02, -0.01, 0.03]
[[vscmg]]
name = "cmg"
body = "hub"
position = [0.3, 0.1, 0.2]
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 3.0
wheel_mass = 2.0
I_Gs = 0.005
I_Gt = 0.004
I_Gg = 0.006
I_Ws = 0.02
I_Wt = 0.012
gamma0 = 0.2
Omega0 = OMEGA
theta0 = 0.3
kind = "{kind}"
drive = "{drive}"
imbalance = { model = "simple", U_s = 1.0e-4, U_d = 2.0e-5 }
"#;

fn hub(kind: &str, drive: &str) -> ModelFile {
    spec_from_str(
        &HUB.replace("OMEGA", &format!("{OMEGA_3000_RPM:?}"))
            .replace("{kind}", kind)
            .replace("{drive}", drive),
    )
}

/// The value of the variable `name` at the simulation's current state.
fn read(sim: &mut Simulation, table: &VariableTable, name: &str) -> f64 {
    let k = table
        .find(name)
        .unwrap_or_else(|| panic!("no variable {name}"));
    let var = table.variables[k].var;
    sim.evaluate().unwrap().read(var)
}

fn read3(sim: &mut Simulation, table: &VariableTable, name: &str) -> Vector3<f64> {
    Vector3::from_fn(|i, _| read(sim, table, &format!("{name}[{}]", i + 1)))
}

/// A momentum wheel (gimbal locked at γ0, wheel at constant Ω): `θ = θ0 +
/// Ω t`, and the outputs are `F_imb = U_s Ω² w2`, `T_imb = U_d Ω² w2` with
/// `w2 = cos θ t̂ + sin θ ĝ` (eq. (14.2)), `t̂ = ĝ × ŝ` at γ0, body frame,
/// over 0.1 s (5 turns): `|F| = U_s Ω²` to 1e-12 relative (one rounding
/// of the products), the direction to 1e-9 (θ by dop853 at rtol 1e-13 over
/// θ ≈ 31 rad: about 1e-12 absolute), θ against θ0 + Ω t to 1e-9 rad.
/// Both formulations.
#[test]
fn the_simple_force_is_us_omega_squared_along_w2_turning_at_omega() {
    let m = build(&hub("momentum_wheel", "torque"));
    let table = VariableTable::new(&m);
    let (u_s, u_d, om, th0, g0) = (1e-4, 2e-5, OMEGA_3000_RPM, 0.3, 0.2f64);
    let g = Vector3::z();
    let s = Vector3::x() * g0.cos() + Vector3::y() * g0.sin();
    let t = g.cross(&s);
    for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        let mut worst = [0.0f64; 3];
        for k in 0..=100 {
            let time = 1e-3 * k as f64;
            sim.advance_to(time).unwrap();
            let theta = read(&mut sim, &table, "cmg.theta");
            let f = read3(&mut sim, &table, "cmg.F_imb");
            let tq = read3(&mut sim, &table, "cmg.T_imb");
            let w2 = t * (th0 + om * time).cos() + g * (th0 + om * time).sin();
            worst[0] = worst[0].max((f.norm() - u_s * om * om).abs() / (u_s * om * om));
            worst[1] = worst[1]
                .max((f / (u_s * om * om) - w2).norm())
                .max((tq / (u_d * om * om) - w2).norm());
            worst[2] = worst[2].max((theta - (th0 + om * time)).abs());
        }
        println!(
            "{}: | |F| - U_s Ω² |/U_s Ω² {:e}, direction {:e}, θ {:e} rad",
            sim.formulation_in_use(),
            worst[0],
            worst[1],
            worst[2]
        );
        assert!(worst[0] < 1e-12, "{worst:?}");
        assert!(worst[1] < 1e-9, "{worst:?}");
        assert!(worst[2] < 1e-9, "{worst:?}");
    }
}

/// Under the simple model the hub responds at the wheel speed: the
/// inertial velocity of its origin along t̂(0), sampled every 1e-4 s over
/// 0.5 s (25 periods), crosses zero at a frequency of Ω/2π to 1e-3 (the
/// crossing times interpolated linearly: error ~ (Ω dt)² / 8 of a period).
#[test]
fn the_hub_responds_at_the_wheel_frequency() {
    let mut s = hub("momentum_wheel", "torque");
    s.bodies[0].joint.u0 = Some(vec![0.0; 6]);
    let m = build(&s);
    let table = VariableTable::new(&m);
    let mut sim = Simulation::new(m);
    let t0 = Vector3::new(-(0.2f64.sin()), 0.2f64.cos(), 0.0);
    let mut crossings = Vec::new();
    let mut prev: Option<(f64, f64)> = None;
    let mut mean = 0.0;
    let mut samples = Vec::new();
    for k in 0..=5000 {
        let time = 1e-4 * k as f64;
        sim.advance_to(time).unwrap();
        samples.push((time, read3(&mut sim, &table, "hub.v").dot(&t0)));
    }
    // The velocity oscillates about its mean (the initial impulse-free
    // start leaves a drift of the mean).
    for (_, v) in &samples {
        mean += v / samples.len() as f64;
    }
    for &(t, v) in &samples {
        let v = v - mean;
        if let Some((tp, vp)) = prev {
            if vp < 0.0 && v >= 0.0 {
                crossings.push(tp + (t - tp) * (-vp) / (v - vp));
            }
        }
        prev = Some((t, v));
    }
    let n = crossings.len();
    assert!(n > 20, "{n} crossings");
    let f = (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
    let f_wheel = OMEGA_3000_RPM / (2.0 * std::f64::consts::PI);
    println!("response {f} Hz, wheel {f_wheel} Hz");
    assert!((f - f_wheel).abs() / f_wheel < 1e-3, "{f} vs {f_wheel}");
}

/// `E − W_motor − W_ext` is conserved under the simple model (torque-free
/// VSCMG with a free gimbal and wheel, a spinning hub): dop853 at rtol
/// 1e-13 over 1 s (50 turns). The balance moves by less than 1e-7 of the
/// largest change of `E` (that change is the loads' work, about 3e-4 J; the
/// integration error is ~1e-13 of E ≈ 1000 J, i.e. ~1e-10 J), and `W_ext`
/// follows `ΔE` rather than vanishing. The drift monitor watches the
/// balance, not `H` (the loads are external). Both formulations.
#[test]
fn the_energy_balance_closes_with_the_work_of_the_imbalance_loads() {
    let m = build(&hub("vscmg", "torque"));
    for engine in [Engine::global(&m), Engine::recursive(&m).unwrap()] {
        let mut sim = Simulation::with_engine(m.clone(), engine);
        let e0 = sim.evaluate().unwrap().quantities().energy();
        let (mut worst, mut de_max, mut w_max) = (0.0f64, 0.0f64, 0.0f64);
        for k in 1..=200 {
            sim.advance_to(5e-3 * k as f64).unwrap();
            sim.check_drift().unwrap();
            let e = sim.evaluate().unwrap().quantities().energy();
            let l = sim.layout();
            let w = l.work_done(&sim.state().x);
            worst = worst.max(((e - e0) - w).abs());
            de_max = de_max.max((e - e0).abs());
            w_max = w_max.max(w.abs());
        }
        println!(
            "{}: max |ΔE − W| {worst:e} J, max |ΔE| {de_max:e} J, max |W| {w_max:e} J, E0 {e0} J",
            sim.formulation_in_use()
        );
        assert!(de_max > 1e-5, "the loads must do work: {de_max:e}");
        assert!(worst < 1e-7 * de_max, "{worst:e} vs {de_max:e}");
        let [h, bal] = sim.largest_drift();
        assert!(h.is_none(), "H is not conserved under the simple model");
        assert!(bal.is_some_and(|b| b < 1e-8), "{bal:?}");
    }
}

/// `tree8_flexible` (VSCMGs on rigid points and on flexible nodes, reaction
/// wheel and SGCMG forms) with a simple imbalance on every device.
fn tree8_imbalanced(drive: gyroflex::model::DriveMode) -> Model {
    let mut s = spec_named("tree8_flexible");
    s.gravity = [0.4, -9.81, 1.3];
    for (i, d) in s.vscmgs.iter_mut().enumerate() {
        d.drive = drive;
        d.wheel_mass = 0.5 * d.mass;
        d.theta0 = 0.1 * i as f64;
        d.imbalance = Some(ImbalanceSpec {
            model: ImbalanceModel::Simple,
            u_s: 1e-3 * (1 + i) as f64,
            u_d: -2e-4 * (1 + i) as f64,
        });
    }
    build(&s)
}

/// Both formulations at random states (θ random too) of the tree with a
/// simple imbalance on every device, in every drive mode: accelerations
/// agree to 1e-11 relative (the bound of tests/recursive_agreement.rs, same
/// round-off argument), and the loads' power `Ẇ_ext` to 1e-11 of
/// `Σ |F| |v| + |T| |ω|` bounded with speeds ≲ 5 m/s, 1 rad/s.
#[test]
fn both_formulations_agree_with_the_simple_model() {
    use gyroflex::model::DriveMode::*;
    for drive in [Torque, Servo, Prescribed] {
        let m = tree8_imbalanced(drive);
        let l = StateLayout::of(&m);
        assert_eq!(l.ni, m.devices.len());
        let mut gws = dynamics::Workspace::new(&m);
        let mut rws = recursive::Workspace::new(&m);
        let mut rng = Rng::new(31);
        let (mut worst_z, mut worst_p) = (0.0f64, 0.0f64);
        for _ in 0..30 {
            let (x, inp) = random_point(&m, &mut rng);
            let (mut dg, mut dr) = (vec![0.0; l.len()], vec![0.0; l.len()]);
            derivative(&mut gws, &m, &inp, &x, &mut dg).unwrap();
            derivative(&mut rws, &m, &inp, &x, &mut dr).unwrap();
            let zs = gws.zdot.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let dz = gws
                .zdot
                .iter()
                .zip(&rws.zdot)
                .fold(0.0f64, |a, (g, r)| a.max((g - r).abs()));
            worst_z = worst_z.max(dz / zs);
            let loads: f64 = m
                .devices
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let im = d.imbalance.unwrap();
                    let om = x[l.omega().start + i];
                    om * om * (5.0 * im.u_s + im.u_d.abs())
                })
                .sum();
            worst_p = worst_p.max((dg[l.w_ext()] - dr[l.w_ext()]).abs() / loads);
            // θ̇ = Ω (eq. (14.1)), in both.
            for (i, d) in m.devices.iter().enumerate() {
                let k = l.theta().start + d.imbalance.unwrap().slot;
                assert_eq!(dg[k], x[l.omega().start + i]);
                assert_eq!(dr[k], x[l.omega().start + i]);
            }
        }
        println!("{drive:?}: max ‖Δż‖/‖ż‖ {worst_z:e}, max ΔẆ_ext/scale {worst_p:e}");
        assert!(
            worst_z < 1e-11,
            "{drive:?}: accelerations differ by {worst_z:e}"
        );
        assert!(worst_p < 1e-11, "{drive:?}: powers differ by {worst_p:e}");
    }
}

/// The global matrices rebuild the forward dynamics' accelerations under
/// the simple model (its loads are in `Q_ext`, eq. (14.4)):
/// `M u̇ = Q_nl + Q_ext − (G + D) u − K δ + B_1 γ̇ + B_2 γ̈ + B_3 Ω̇` to
/// 1e-10 of the largest term (round-off of sums of ~1e3-sized terms).
#[test]
fn the_matrices_rebuild_the_accelerations_under_the_simple_model() {
    let m = tree8_imbalanced(gyroflex::model::DriveMode::Torque);
    let l = StateLayout::of(&m);
    let mut rng = Rng::new(5);
    let mut ws = dynamics::Workspace::new(&m);
    for _ in 0..10 {
        let x = random_imbalanced_state(&m, &mut rng);
        let inp = Inputs::new(&m);
        let gm = global_matrices(&m, &mut ws, &x, &inp).unwrap();
        let u = nalgebra::DVector::from_column_slice(&x[l.u()]);
        let gd = nalgebra::DVector::from_column_slice(&x[l.gamma_dot()]);
        let rhs = &gm.q_nl + &gm.q_ext - (&gm.g + &gm.d) * &u - &gm.k * &gm.deflection
            + &gm.b1 * &gd
            + &gm.b2 * &gm.gamma_ddot
            + &gm.b3 * &gm.omega_dot;
        let lhs = &gm.m * &gm.u_dot;
        let scale = lhs.amax().max(gm.q_ext.amax()).max(gm.q_nl.amax());
        let err = (&lhs - &rhs).amax() / scale;
        assert!(err < 1e-10, "{err:e}");
    }
}

/// The variables: `<dev>.theta`, `F_imb[1..3]`, `T_imb[1..3]` outputs and
/// the parameters `wheel_mass`, `theta0`, `U_s`, `U_d` exist for an
/// imbalanced device, after all other variables; a balanced device has
/// none of them. Setting `U_s` by its parameter changes the force.
#[test]
fn imbalanced_devices_have_their_variables_and_parameters() {
    let m = build(&hub("momentum_wheel", "torque"));
    let table = VariableTable::new(&m);
    let names: Vec<&str> = table.variables.iter().map(|v| v.name.as_str()).collect();
    let n = names.len();
    assert_eq!(
        &names[n - 7..],
        &[
            "cmg.theta",
            "cmg.F_imb[1]",
            "cmg.F_imb[2]",
            "cmg.F_imb[3]",
            "cmg.T_imb[1]",
            "cmg.T_imb[2]",
            "cmg.T_imb[3]"
        ]
    );
    let p: Vec<String> = parameters(&m.spec).into_iter().map(|p| p.name).collect();
    for want in ["cmg.wheel_mass", "cmg.theta0", "cmg.U_s", "cmg.U_d"] {
        assert!(p.iter().any(|x| x == want), "no parameter {want}");
    }
    let balanced = build(&spec_named("bus_4vscmg"));
    let t = VariableTable::new(&balanced);
    assert!(t
        .variables
        .iter()
        .all(|v| !v.name.contains("theta") && !v.name.contains("_imb")));
    assert!(parameters(&balanced.spec)
        .iter()
        .all(|p| !p.name.ends_with(".U_s") && !p.name.ends_with(".theta0")));
    // The parameter writes the specification.
    let mut spec = m.spec.clone();
    let key = parameters(&spec)
        .into_iter()
        .find(|p| p.name == "cmg.U_s")
        .unwrap()
        .key;
    key.set(&mut spec, 3e-4);
    assert_eq!(key.get(&spec), 3e-4);
    let m2 = Model::from_spec(&spec).unwrap();
    let mut sim = Simulation::new(m2.clone());
    let f = read3(&mut sim, &VariableTable::new(&m2), "cmg.F_imb").norm();
    let want = 3e-4 * OMEGA_3000_RPM * OMEGA_3000_RPM;
    assert!((f - want).abs() < 1e-12 * want, "{f} vs {want}");
    let _ = Var::Time;
}

/// `GOOD` of the error tests: one imbalanced VSCMG; `extra` is appended to
/// the `[[vscmg]]` table.
fn with_vscmg(extra: &str) -> String {
    format!(
        r#"
name = "imb"
[[body]]
name = "base"
parent = "ground"
mass = 100.0
inertia = [10.0, 12.0, 14.0]
[body.joint]
type = "free"
[[vscmg]]
name = "cmg"
body = "base"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 2.0
I_Gg = 0.01
I_Ws = 0.05
I_Wt = 0.03
Omega0 = 100.0
{extra}
"#
    )
}

/// Bad imbalance fields are refused with one line naming the file, the
/// field and what was expected.
#[test]
fn bad_imbalance_fields_are_refused_with_the_field_and_the_expectation() {
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "wheel_mass = 3.0",
            "vscmg[0].wheel_mass",
            &["0 <= wheel_mass <= mass = 2 kg", "found 3"],
        ),
        (
            "wheel_mass = -1.0",
            "vscmg[0].wheel_mass",
            &["0 <= wheel_mass", "found -1"],
        ),
        ("theta0 = nan", "vscmg[0].theta0", &["finite", "found NaN"]),
        (
            "wheel_mass = 1.0\nimbalance = { model = \"simple\", U_s = -1e-4 }",
            "vscmg[0].imbalance.U_s",
            &[">= 0", "found -0.0001"],
        ),
        (
            "wheel_mass = 1.0\nimbalance = { model = \"simple\", U_d = inf }",
            "vscmg[0].imbalance.U_d",
            &["finite", "found inf"],
        ),
        (
            "imbalance = { model = \"simple\", U_s = 1e-4 }",
            "vscmg[0].wheel_mass",
            &["wheel mass > 0", "U_s = 0.0001", "\"cmg\"", "found 0"],
        ),
        (
            "wheel_mass = 1.0\nimbalance = { model = \"simple\", U_s = 1e-4, spin = 2 }",
            "vscmg[0].imbalance",
            &["spin"],
        ),
        (
            "wheel_mass = 1.0\nimbalance = { model = \"wobbly\" }",
            "vscmg[0].imbalance.model",
            &["wobbly"],
        ),
    ];
    for (extra, path, parts) in cases {
        let text = with_vscmg(extra);
        let e = Model::from_str(&text, Format::Toml, "imb.toml")
            .expect_err(&format!("accepted: {extra}"));
        println!("{e}");
        assert_eq!(e.file, "imb.toml", "{e}");
        assert!(
            e.path.starts_with(path) || e.to_string().contains(path),
            "{extra}: path of {e}"
        );
        let msg = e.to_string();
        let mut rest = msg.as_str();
        for part in parts {
            match rest.find(part) {
                Some(k) => rest = &rest[k + part.len()..],
                None => panic!("{part:?} missing (or out of order) in: {e}"),
            }
        }
        assert!(!msg.contains('\n'), "not one line: {e}");
    }
    // Valid: no imbalance table with a wheel mass, a simple one, U_d < 0.
    for extra in [
        "wheel_mass = 1.5\ntheta0 = 0.4",
        "wheel_mass = 1.0\nimbalance = { model = \"simple\", U_s = 1e-4, U_d = -3e-5 }",
        "imbalance = { model = \"simple\", U_d = 1e-5 }",
    ] {
        let m = Model::from_str(&with_vscmg(extra), Format::Toml, "imb.toml");
        assert!(m.is_ok(), "{extra}: {:?}", m.err());
    }
}

/// Balanced models give bit-identical results to the engine before the
/// imbalance work: `gyroflex simulate` over 0.5 s of `bus_4vscmg`,
/// `bus_4vscmg_flex_arrays` and `space_structure` (devices on flexible
/// nodes) writes exactly the bytes stored in tests/fixtures/balanced/:
/// written at e4403ac, before the imbalance work, and rewritten at 23ec376
/// (main just before the imbalance merge, checked to give the same bytes
/// as after it), because the load-case stiffening's observer terms, merged
/// first, moved the output `system.p` by round-off (≤ 1.1e-16 N s); every
/// state column was unchanged. `bus_4vscmg_flex_arrays.csv` rewritten on
/// branch spinfast: its stiffened beams now take their invariant form
/// (tests/stiffened_invariant_form.rs), the same sums in another order,
/// which moved 135 of its 167 columns by round-off (largest 4.4e-13
/// absolute, ≤ 6.7e-12 relative; `system.p[3]` by 2.0e-16 N s), and
/// `space_structure.csv` for its stiffened nodal bodies likewise (156 of
/// 200 columns, largest 2.2e-13 absolute; components that are zero up to
/// round-off, ~1e-19, by their own size).
#[test]
fn balanced_models_are_bit_identical_to_before() {
    let root = env!("CARGO_MANIFEST_DIR");
    for name in ["bus_4vscmg", "bus_4vscmg_flex_arrays", "space_structure"] {
        let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
            .args(["simulate", "-q", &format!("{root}/models/{name}.toml")])
            .args(["--t-end", "0.5", "--dt-out", "0.1"])
            // The fixtures' solver (the bus models' former default).
            .args(["--method", "rk4", "--step", "0.001"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{name}: {:?}", out.stderr);
        let want = std::fs::read(format!("{root}/tests/fixtures/balanced/{name}.csv")).unwrap();
        assert!(
            out.stdout == want,
            "{name}: the CSV differs from the fixture"
        );
    }
}

/// `gyroflex simulate` writes the columns `<dev>.theta`, `F_imb[i]`,
/// `T_imb[i]` of an imbalanced device.
#[test]
fn simulate_writes_the_imbalance_columns() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("hub.toml");
    let text = HUB
        .replace("OMEGA", "100.0")
        .replace("{kind}", "momentum_wheel")
        .replace("{drive}", "torque");
    std::fs::write(&p, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(["simulate", "-q"])
        .arg(&p)
        .args(["--t-end", "0.01", "--dt-out", "0.01"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{:?}",
        String::from_utf8_lossy(&out.stderr)
    );
    let csv = String::from_utf8(out.stdout).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    for col in ["cmg.theta", "cmg.F_imb[1]", "cmg.T_imb[3]"] {
        assert!(header.contains(&col), "no column {col}");
    }
    let k = header.iter().position(|c| *c == "cmg.theta").unwrap();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    // θ = θ0 + Ω t (dop853 on a constant rate: to round-off).
    assert!(
        (last[k] - (0.3 + 100.0 * 0.01)).abs() < 1e-12,
        "{}",
        last[k]
    );
}

/// `HUB` with the fully coupled model, in a torque-free space (no gravity,
/// no damper, zero motor torques): `hub_rates` are the hub's initial body
/// rates.
fn coupled_hub(kind: &str, hub_rates: [f64; 3]) -> ModelFile {
    let mut s = hub(kind, "torque");
    s.vscmgs[0].imbalance.as_mut().unwrap().model = ImbalanceModel::FullyCoupled;
    let [a, b, c] = hub_rates;
    s.bodies[0].joint.u0 = Some(vec![0.0, 0.0, 0.0, a, b, c]);
    s
}

/// A hub carrying a flexible beam (3 modes) on a fixed hinge, with the
/// fully coupled VSCMG on the beam's tip node.
const HUB_AND_BEAM: &str = r#"
name = "hub_and_beam"
[solver]
method = "dop853"
rtol = 1e-13
atol = 1e-15
[[body]]
name = "hub"
parent = "ground"
mass = 50.0
inertia = [4.0, 5.0, 6.0]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.01, -0.02, 0.015]
[[body]]
name = "beam"
parent = "hub"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
parent_frame = { position = [0.5, 0.0, 0.0] }
[body.flex]
beam = { length = 2.0, EI_y = 2.0e4, EI_z = 3.0e4, EA = 1.0e8, GJ = 1.0e4, mass_per_length = 2.0, polar_inertia_per_length = 0.01, elements = 4, modes = 3 }
[[vscmg]]
name = "cmg"
body = "beam"
node = "tip"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 3.0
wheel_mass = 2.0
I_Gs = 0.005
I_Gt = 0.004
I_Gg = 0.006
I_Ws = 0.02
I_Wt = 0.012
gamma0 = 0.2
Omega0 = OMEGA
theta0 = 0.3
imbalance = { model = "fully_coupled", U_s = 1.0e-4, U_d = 2.0e-5 }
"#;

/// Largest relative drift of `H` (about the system centre of mass), `p`
/// and `E` over `n` outputs `dt` apart, and of the system centre of mass
/// from its uniform motion `r_c(0) + t p/m` (absolute, m); the hub
/// origin's samples relative to that motion are returned for the
/// frequency test.
fn conservation(m: &Model, n: usize, dt: f64) -> ([f64; 4], Vec<(f64, Vector3<f64>)>) {
    conservation_with(m, Engine::global(m), n, dt)
}

/// [`conservation`] with the formulation `engine`.
fn conservation_with(
    m: &Model,
    engine: Engine,
    n: usize,
    dt: f64,
) -> ([f64; 4], Vec<(f64, Vector3<f64>)>) {
    let mut sim = Simulation::with_engine(m.clone(), engine);
    let table = VariableTable::new(m);
    let q0 = *sim.evaluate().unwrap().quantities();
    let mass: f64 = m.bodies.iter().map(|b| b.mass).sum::<f64>()
        + m.bodies
            .iter()
            .filter_map(|b| b.flex.as_ref())
            .map(|f| f.particles.iter().map(|p| p.mass).sum::<f64>())
            .sum::<f64>()
        + m.devices
            .iter()
            .map(|d| d.mass - d.lumped_mass())
            .sum::<f64>();
    let v_c = q0.p_N / mass;
    let (h_s, p_s, e_s) = (q0.h_N.norm(), q0.p_N.norm(), q0.kinetic);
    let mut worst = [0.0f64; 4];
    let mut hub = Vec::new();
    for k in 1..=n {
        let t = dt * k as f64;
        sim.advance_to(t).unwrap();
        let q = *sim.evaluate().unwrap().quantities();
        worst[0] = worst[0].max((q.h_N - q0.h_N).norm() / h_s);
        worst[1] = worst[1].max((q.p_N - q0.p_N).norm() / p_s);
        worst[2] = worst[2].max((q.energy() - q0.energy()).abs() / e_s);
        let drift = q.r_CN_N - q0.r_CN_N - v_c * t;
        worst[3] = worst[3].max(drift.norm());
        let r = read3(&mut sim, &table, "hub.r");
        hub.push((t, r - q0.r_CN_N - v_c * t));
    }
    (worst, hub)
}

/// The torque-free fully coupled hub (free hub, one VSCMG with a free
/// gimbal and wheel at 3000 rpm, `U_s = 1e-4 kg m`, `U_d = 2e-5 kg m²`),
/// dop853 at rtol 1e-13, atol 1e-15 over 0.2 s (10 turns): the angular
/// momentum about the system centre of mass, the linear momentum and the
/// energy are conserved to 1e-10 relative (the integrator's error, ~1e-13
/// per step over ~1e4 steps, stays well below), and the system centre of
/// mass moves uniformly to 1e-12 m (the offset `d = 50 µm` times 1e-7,
/// while the hub origin oscillates by ~2e-6 m: asserted > 1e-6 m).
#[test]
fn the_fully_coupled_hub_conserves_momentum_energy_and_its_centre_of_mass() {
    let m = build(&coupled_hub("vscmg", [0.02, -0.01, 0.03]));
    let (w, hub) = conservation(&m, 200, 1e-3);
    let swing = hub.iter().map(|(_, r)| r.norm()).fold(0.0f64, f64::max)
        - hub
            .iter()
            .map(|(_, r)| r.norm())
            .fold(f64::INFINITY, f64::min);
    println!(
        "rigid hub: ΔH {:e}, Δp {:e}, ΔE {:e}, centre of mass {:e} m, hub origin swing {swing:e} m",
        w[0], w[1], w[2], w[3]
    );
    assert!(w[0] < 1e-10 && w[1] < 1e-10 && w[2] < 1e-10, "{w:?}");
    assert!(w[3] < 1e-12, "{w:?}");
    assert!(swing > 1e-6, "{swing:e}");
}

/// The same on a flexible beam's tip node (3 modes, the VSCMG turning with
/// the node's elastic rotation), over 0.1 s, in both formulations (the
/// recursion's node wheel, docs/recursive.md (R39)–(R42)): `H`, `p`, `E`
/// to 1e-10 relative, the centre of mass uniform to 1e-12 m. A wheel
/// folded into the node without its modal rows, or observed at the
/// rigid-point formula, breaks these by orders of magnitude (the beam
/// swings the wheel's 2 kg by its modal rates).
#[test]
fn the_fully_coupled_wheel_on_a_flexible_node_conserves_momentum_and_energy() {
    let text = HUB_AND_BEAM.replace("OMEGA", &format!("{OMEGA_3000_RPM:?}"));
    let m = build(&spec_from_str(&text));
    for (name, engine) in [
        ("global", Engine::global(&m)),
        ("recursive", Engine::recursive(&m).unwrap()),
    ] {
        let (w, _) = conservation_with(&m, engine, 100, 1e-3);
        println!(
            "beam node, {name}: ΔH {:e}, Δp {:e}, ΔE {:e}, centre of mass {:e} m",
            w[0], w[1], w[2], w[3]
        );
        assert!(
            w[0] < 1e-10 && w[1] < 1e-10 && w[2] < 1e-10,
            "{name}: {w:?}"
        );
        assert!(w[3] < 1e-12, "{name}: {w:?}");
    }
}

/// `formulation = "auto"` picks the recursion for a model with a flexible
/// body and 3 bodies or more (docs/recursive.md §8), now with a fully
/// coupled wheel on its node too, as for the balanced wheel (the hub and
/// beam with a rigid third body); `"recursive"` is accepted.
#[test]
fn auto_runs_the_fully_coupled_node_wheel_in_the_recursion() {
    let text = HUB_AND_BEAM.replace("OMEGA", &format!("{OMEGA_3000_RPM:?}"));
    // A third body (rigid, on the hub) puts the model at auto's threshold.
    let arm = "[[body]]\nname = \"arm\"\nparent = \"hub\"\nmass = 2.0\ninertia = [0.1, 0.1, 0.1]\n[body.joint]\ntype = \"fixed\"\n[[vscmg]]\n";
    let text = text.replacen("[[vscmg]]\n", arm, 1);
    let mut s = spec_from_str(&text);
    let mut balanced = s.clone();
    balanced.vscmgs[0].imbalance = None;
    for spec in [&s, &balanced] {
        let m = build(spec);
        assert_eq!(
            gyroflex::simulation::formulation_for(&m).unwrap(),
            "recursive"
        );
        assert_eq!(Simulation::new(m).formulation_in_use(), "recursive");
    }
    s.solver.formulation = gyroflex::model::schema::Formulation::Recursive;
    assert!(recursive::check_supported(&build(&s)).is_ok());
}

/// `samples` less their least-squares quadratic in time.
fn detrended(samples: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = Vector3::zeros();
    for &(t, v) in samples {
        let p = Vector3::new(1.0, t, t * t);
        a += p * p.transpose();
        b += p * v;
    }
    let c = a.lu().solve(&b).unwrap();
    samples
        .iter()
        .map(|&(t, v)| (t, v - c.dot(&Vector3::new(1.0, t, t * t))))
        .collect()
}

/// The hub of the fully coupled model (at rest initially, wheel locked at
/// 3000 rpm, gimbal locked) oscillates about the system centre of mass at
/// the wheel frequency: zero crossings of the origin's offset along t̂(0)
/// over 0.5 s, sampled every 1e-4 s, give Ω/2π to 1e-3. The hub turns
/// slowly (~1e-3 rad/s, from the product of inertia), which moves its
/// origin by ~1e-5 m about the centre of mass, more than the ~2e-6 m of the
/// oscillation: a quadratic trend is removed first.
#[test]
fn the_fully_coupled_hub_oscillates_at_the_wheel_frequency() {
    let m = build(&coupled_hub("momentum_wheel", [0.0; 3]));
    let (_, hub) = conservation(&m, 5000, 1e-4);
    let t0 = Vector3::new(-(0.2f64.sin()), 0.2f64.cos(), 0.0);
    let samples: Vec<(f64, f64)> = hub.iter().map(|(t, r)| (*t, r.dot(&t0))).collect();
    let samples = detrended(&samples);
    let mean = 0.0;
    let mut crossings = Vec::new();
    for w in samples.windows(2) {
        let ((tp, vp), (t, v)) = ((w[0].0, w[0].1 - mean), (w[1].0, w[1].1 - mean));
        if vp < 0.0 && v >= 0.0 {
            crossings.push(tp + (t - tp) * (-vp) / (v - vp));
        }
    }
    let n = crossings.len();
    assert!(n > 20, "{n} crossings");
    let f = (n - 1) as f64 / (crossings[n - 1] - crossings[0]);
    let f_wheel = OMEGA_3000_RPM / (2.0 * std::f64::consts::PI);
    println!("fully coupled hub: {f} Hz, wheel {f_wheel} Hz");
    assert!((f - f_wheel).abs() / f_wheel < 1e-3, "{f} vs {f_wheel}");
}

/// A hub held at rest (a fixed hinge to the ground), gimbal locked, wheel
/// at constant Ω: the fully coupled model's `F_imb`, `T_imb` (eq. (14.12))
/// equal the simple model's `U_s Ω² w2`, `U_d Ω² w2` (14.3) to 1e-12
/// relative (round-off of the cross products), at several wheel angles.
#[test]
fn the_fully_coupled_reaction_equals_the_simple_loads_on_a_carrier_at_rest() {
    let mut worst = 0.0f64;
    for theta0 in [0.0, 0.7, 2.5, -1.9] {
        let mut out = Vec::new();
        for model in [ImbalanceModel::Simple, ImbalanceModel::FullyCoupled] {
            let mut s = hub("momentum_wheel", "torque");
            s.bodies[0].joint.kind = gyroflex::model::JointKind::Fixed;
            s.bodies[0].joint.u0 = None;
            s.vscmgs[0].theta0 = theta0;
            s.vscmgs[0].imbalance.as_mut().unwrap().model = model;
            let m = build(&s);
            let table = VariableTable::new(&m);
            let mut sim = Simulation::new(m);
            out.push((
                read3(&mut sim, &table, "cmg.F_imb"),
                read3(&mut sim, &table, "cmg.T_imb"),
            ));
        }
        let (fs, ts) = out[0];
        let (fc, tc) = out[1];
        assert!(fs.norm() > 1.0 && ts.norm() > 0.1);
        worst = worst
            .max((fs - fc).norm() / fs.norm())
            .max((ts - tc).norm() / ts.norm());
    }
    println!("fully coupled vs simple reaction: {worst:e}");
    assert!(worst < 1e-12, "{worst:e}");
}

/// The global matrices of fully coupled models (the tree with a fully
/// coupled wheel on every device, rigid points and flexible nodes, all
/// drive modes) at random states and wheel angles: `M` symmetric positive
/// definite (smallest eigenvalue > 0), `G` skew to 1e-14 of its size, and
/// the matrices rebuild the forward dynamics' accelerations (6.4) to 1e-10
/// of the largest term; the kinetic energy is `½ zᵀ 𝓜 z` to 1e-12
/// relative (the observer sums bodies and wheels independently, (14.13)).
#[test]
fn fully_coupled_matrices_are_consistent_at_random_states() {
    use gyroflex::model::DriveMode::*;
    for drive in [Torque, Servo, Prescribed] {
        let mut s = spec_named("tree8_flexible");
        s.gravity = [0.0; 3];
        for (i, d) in s.vscmgs.iter_mut().enumerate() {
            d.drive = drive;
            d.wheel_mass = 0.5 * d.mass;
            d.imbalance = Some(ImbalanceSpec {
                model: ImbalanceModel::FullyCoupled,
                u_s: 1e-3 * (1 + i) as f64,
                u_d: -2e-4 * (1 + i) as f64,
            });
        }
        let m = build(&s);
        let l = StateLayout::of(&m);
        let mut rng = Rng::new(77);
        let mut ws = dynamics::Workspace::new(&m);
        let (mut worst_rebuild, mut worst_t) = (0.0f64, 0.0f64);
        for _ in 0..10 {
            let x = random_imbalanced_state(&m, &mut rng);
            let inp = Inputs::new(&m);
            let gm = global_matrices(&m, &mut ws, &x, &inp).unwrap();
            let asym = (&gm.m - gm.m.transpose()).amax() / gm.m.amax();
            assert!(asym < 1e-14, "M not symmetric: {asym:e}");
            let eig = nalgebra::SymmetricEigen::new(gm.m.clone()).eigenvalues;
            assert!(eig.min() > 0.0, "M not positive definite: {}", eig.min());
            let skew = (&gm.g + gm.g.transpose()).amax() / gm.g.amax().max(1e-300);
            assert!(skew < 1e-14, "G not skew: {skew:e}");
            let u = nalgebra::DVector::from_column_slice(&x[l.u()]);
            let gd = nalgebra::DVector::from_column_slice(&x[l.gamma_dot()]);
            let rhs = &gm.q_nl + &gm.q_ext - (&gm.g + &gm.d) * &u - &gm.k * &gm.deflection
                + &gm.b1 * &gd
                + &gm.b2 * &gm.gamma_ddot
                + &gm.b3 * &gm.omega_dot;
            let lhs = &gm.m * &gm.u_dot;
            let scale = lhs.amax().max(gm.q_ext.amax()).max(gm.q_nl.amax());
            worst_rebuild = worst_rebuild.max((&lhs - &rhs).amax() / scale);
            // ½ zᵀ 𝓜 z against the observer's kinetic energy.
            let z = nalgebra::DVector::from_iterator(
                l.nz(),
                x[l.u()]
                    .iter()
                    .chain(&x[l.gamma_dot()])
                    .chain(&x[l.omega()])
                    .copied(),
            );
            let t_m = 0.5 * z.dot(&(&ws.mz * &z));
            let q = gyroflex::system::quantities_at(&ws, &m, &x);
            worst_t = worst_t.max((t_m - q.kinetic).abs() / q.kinetic);
        }
        println!("{drive:?}: rebuild {worst_rebuild:e}, ½zᵀ𝓜z vs T {worst_t:e}");
        assert!(worst_rebuild < 1e-10, "{worst_rebuild:e}");
        assert!(worst_t < 1e-12, "{worst_t:e}");
    }
}

/// `linearize` about a state of an imbalanced hub (both models) treats the
/// wheel angle as a state: `cmg.theta` is a tangent state with `∂θ̇/∂Ω = 1`
/// exactly (θ̇ = Ω, eq. (14.1)), the hub's accelerations depend on θ (the
/// column of θ in `A` is non-zero: the imbalance loads turn with θ), and
/// the derivative estimate agrees between orders to 1e-8 of the matrix.
#[test]
fn linearize_treats_the_wheel_angle_as_a_state() {
    for model in [ImbalanceModel::Simple, ImbalanceModel::FullyCoupled] {
        let mut s = hub("vscmg", "torque");
        s.vscmgs[0].imbalance.as_mut().unwrap().model = model;
        let m = build(&s);
        let ss =
            gyroflex::analysis::linearize::linearize(&m, &gyroflex::system::State::initial(&m))
                .unwrap();
        let k = ss
            .state_labels
            .iter()
            .position(|l| l == "cmg.theta")
            .unwrap();
        let o = ss
            .state_labels
            .iter()
            .position(|l| l == "cmg.Omega")
            .unwrap();
        assert!((ss.a[(k, o)] - 1.0).abs() < 1e-9, "{}", ss.a[(k, o)]);
        let col = ss.a.column(k).amax();
        println!(
            "{model:?}: max |A[:, θ]| {col:e}, error estimate {:e}",
            ss.error_estimate
        );
        assert!(col > 1e-3, "{col:e}");
        assert!(ss.error_estimate < 1e-8, "{:e}", ss.error_estimate);
    }
}

/// `tree8_flexible` under gravity with a fully coupled wheel on every
/// device: rigid points, a beam node (b6's `n3`) and a nodal-data node
/// (b4's `mid`), channels in `drive`.
fn tree8_fully_coupled(drive: gyroflex::model::DriveMode) -> Model {
    let mut s = spec_named("tree8_flexible");
    s.gravity = [0.4, -9.81, 1.3];
    for (i, d) in s.vscmgs.iter_mut().enumerate() {
        d.drive = drive;
        d.wheel_mass = 0.5 * d.mass;
        d.imbalance = Some(ImbalanceSpec {
            model: ImbalanceModel::FullyCoupled,
            u_s: 1e-3 * (1 + i) as f64,
            u_d: -2e-4 * (1 + i) as f64,
        });
    }
    let m = build(&s);
    assert!(m.devices.iter().all(|d| d.fully_coupled()));
    let mut node_bodies: Vec<usize> = m
        .devices
        .iter()
        .filter(|d| d.node.is_some())
        .map(|d| d.body)
        .collect();
    node_bodies.dedup();
    assert!(node_bodies.len() >= 2, "a beam node and a nodal-data node");
    m
}

/// Both formulations with a fully coupled wheel on every device of the
/// tree (rigid points, a beam node and a nodal-data node, eq. (R32)–(R41)),
/// at random states and wheel angles, in every drive mode (locked and
/// prescribed channels included): accelerations and motor torques agree to
/// 1e-11 relative (the bound and round-off argument of
/// tests/recursive_agreement.rs), and the kinetic energies, momenta and
/// centres of mass of the two formulations' motions (the wheels' centres of
/// mass from the device points' motion, eq. (R42)) to 1e-12. Were the node
/// wheel folded without its modal rows (eq. (R40)) or with the rigid-point
/// formula for its point, the accelerations or the energies would differ
/// at the size of the wheel's share of the modal inertia, ~1e-2.
#[test]
fn both_formulations_agree_with_fully_coupled_wheels() {
    use gyroflex::model::DriveMode::*;
    for drive in [Torque, Servo, Prescribed] {
        let m = tree8_fully_coupled(drive);
        let l = StateLayout::of(&m);
        let mut gws = dynamics::Workspace::new(&m);
        let mut rws = recursive::Workspace::new(&m);
        let mut rng = Rng::new(41);
        let (mut worst_z, mut worst_u, mut worst_t) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..30 {
            let (x, inp) = random_point(&m, &mut rng);
            let (mut dg, mut dr) = (vec![0.0; l.len()], vec![0.0; l.len()]);
            derivative(&mut gws, &m, &inp, &x, &mut dg).unwrap();
            derivative(&mut rws, &m, &inp, &x, &mut dr).unwrap();
            let inf = |v: &[f64]| v.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let dz: Vec<f64> = gws.zdot.iter().zip(&rws.zdot).map(|(a, b)| a - b).collect();
            worst_z = worst_z.max(inf(&dz) / inf(&gws.zdot));
            let tg: Vec<f64> = (0..m.devices.len())
                .flat_map(|i| {
                    let t = gyroflex::system::Formulation::motor_torques(&gws, i);
                    [t.u_g, t.u_s]
                })
                .collect();
            let tr: Vec<f64> = (0..m.devices.len())
                .flat_map(|i| {
                    let t = gyroflex::system::Formulation::motor_torques(&rws, i);
                    [t.u_g, t.u_s]
                })
                .collect();
            let du: Vec<f64> = tg.iter().zip(&tr).map(|(a, b)| a - b).collect();
            worst_u = worst_u.max(inf(&du) / inf(&tg));
            let qg = gyroflex::system::quantities_at(&gws, &m, &x);
            let qr = gyroflex::system::quantities_at(&rws, &m, &x);
            worst_t = worst_t
                .max((qg.kinetic - qr.kinetic).abs() / qg.kinetic)
                .max((qg.potential - qr.potential).abs() / qg.kinetic)
                .max((qg.p_N - qr.p_N).norm() / qg.p_N.norm())
                .max((qg.h_N - qr.h_N).norm() / qg.h_N.norm())
                .max((qg.r_CN_N - qr.r_CN_N).norm() / qg.r_CN_N.norm());
        }
        println!(
            "{drive:?}: ‖Δż‖/‖ż‖ {worst_z:e}, ‖Δu_motor‖/‖u_motor‖ {worst_u:e}, ΔT/T, Δp, ΔH, Δr_c {worst_t:e}"
        );
        assert!(
            worst_z < 1e-11,
            "{drive:?}: accelerations differ by {worst_z:e}"
        );
        assert!(
            worst_u < 1e-11,
            "{drive:?}: motor torques differ by {worst_u:e}"
        );
        assert!(
            worst_t < 1e-12,
            "{drive:?}: system quantities differ by {worst_t:e}"
        );
    }
}

/// The impulse of a prescribed gimbal-rate jump (docs/derivation.md (7.4))
/// with fully coupled wheels on every device, flexible nodes included
/// (their mass couples the gimbal to the body, its modes and, through
/// `𝓜_γΩ`, to the wheel): the speed jumps of both formulations agree to
/// 1e-11 relative at random configurations.
#[test]
fn both_formulations_agree_on_the_gimbal_impulse_with_fully_coupled_wheels() {
    let m = tree8_fully_coupled(gyroflex::model::DriveMode::Prescribed);
    let l = StateLayout::of(&m);
    let mut gws = dynamics::Workspace::new(&m);
    let mut rws = recursive::Workspace::new(&m);
    let mut rng = Rng::new(9);
    let mut worst = 0.0f64;
    for _ in 0..20 {
        let mut x = random_state(&m, &mut rng, 300.0);
        for b in &m.bodies {
            if let Some(f) = &b.flex {
                x[f.q_offset..f.q_offset + f.n_modes]
                    .iter_mut()
                    .for_each(|v| *v *= 0.05);
            }
        }
        for v in &mut x[l.theta()] {
            *v = 10.0 * rng.uniform();
        }
        let jump: Vec<f64> = m
            .devices
            .iter()
            .map(|d| {
                if d.gimbal == Channel::Prescribed {
                    rng.uniform()
                } else {
                    0.0
                }
            })
            .collect();
        let inp = Inputs::new(&m);
        gyroflex::system::Formulation::impulse(&mut gws, &m, &x, &inp, &jump).unwrap();
        gyroflex::system::Formulation::impulse(&mut rws, &m, &x, &inp, &jump).unwrap();
        // The jumps of the free speeds (hinge, modal, wheel), not the
        // prescribed gimbal rates themselves, which both take as given.
        let free: Vec<usize> = (0..l.nu).chain(l.nu + l.nd..l.nz()).collect();
        let inf = |v: &[f64]| free.iter().fold(0.0f64, |a, &k| a.max(v[k].abs()));
        let dz: Vec<f64> = gws.zdot.iter().zip(&rws.zdot).map(|(a, b)| a - b).collect();
        assert!(inf(&gws.zdot) > 1e-6, "{:e}", inf(&gws.zdot));
        worst = worst.max(inf(&dz) / inf(&gws.zdot));
    }
    println!("impulse: ‖ΔΔz‖/‖Δz‖ {worst:e}");
    assert!(worst < 1e-11, "{worst:e}");
}

/// A random state of an imbalanced model: modal amplitudes within the
/// stiffening's small-slope range, locked gimbals at rest, wheel angles in
/// [0, 10) rad.
fn random_imbalanced_state(m: &Model, rng: &mut Rng) -> Vec<f64> {
    let l = StateLayout::of(m);
    let mut x = random_state(m, rng, 300.0);
    for b in &m.bodies {
        if let Some(f) = &b.flex {
            x[f.q_offset..f.q_offset + f.n_modes]
                .iter_mut()
                .for_each(|v| *v *= 0.05);
        }
    }
    for (i, d) in m.devices.iter().enumerate() {
        if d.gimbal == Channel::Locked {
            x[l.gamma_dot().start + i] = 0.0;
        }
    }
    for v in &mut x[l.theta()] {
        *v = 10.0 * rng.uniform();
    }
    x
}

/// [`random_imbalanced_state`] and random device commands, for the
/// agreement tests.
fn random_point(m: &Model, rng: &mut Rng) -> (Vec<f64>, Inputs) {
    let x = random_imbalanced_state(m, rng);
    let mut inp = Inputs::new(m);
    for i in 0..m.devices.len() {
        inp.u_g_cmd[i] = 0.5 * rng.uniform();
        inp.u_s_cmd[i] = 0.5 * rng.uniform();
        inp.gamma_dot_cmd[i] = rng.uniform();
        inp.omega_cmd[i] = 300.0 * rng.uniform();
        inp.omega_dot_cmd[i] = 10.0 * rng.uniform();
    }
    (x, inp)
}

/// `G` and `S_θ` of the fully coupled wheels (docs/derivation.md
/// (14.14)–(14.16)) on the tree with a fully coupled wheel on every device
/// (rigid points and flexible nodes), at random states and wheel angles,
/// without gravity: the part of the assembled velocity terms bilinear in
/// `u` and `Ω`, `−C u`, is taken column by column by polarisation of the
/// forward dynamics' forces (`u = e_b`; exact for a quadratic form, so
/// round-off only), and
/// - `G` is skew to 1e-14 of its size and equals the skew part of `C` (the
///   balanced rotors' `−Σ Wᵀ h̃_s W` and the wheels' part) to 1e-12 of `|C|`;
/// - `S_θ` equals the symmetric part of `C` to 1e-12 of `|C|`, and
///   `Σ_i Ω_i ∂M/∂θ_i` (central differences in each θ_i at h = 1e-3 and
///   h/2, Richardson: truncation ~h⁴ ~ 1e-12, round-off ~1e-16/h; bound
///   1e-8 of `|S_θ|`);
/// - `G` depends on θ: it moves by more than 1e-6 of its size when every θ
///   turns by 1 rad (the wheels' `p_Ω`, `h_Ω` turn with them).
///
/// Were the wheels' skew part left out of `G` (as before issue #18's point
/// B), the second check would fail at the size of that part.
#[test]
fn fully_coupled_gyroscopic_matrix_is_the_skew_part_of_the_u_omega_terms() {
    let mut s = spec_named("tree8_flexible");
    s.gravity = [0.0; 3];
    for (i, d) in s.vscmgs.iter_mut().enumerate() {
        d.wheel_mass = 0.5 * d.mass;
        d.imbalance = Some(ImbalanceSpec {
            model: ImbalanceModel::FullyCoupled,
            u_s: 1e-3 * (1 + i) as f64,
            u_d: -2e-4 * (1 + i) as f64,
        });
    }
    let m = build(&s);
    let l = StateLayout::of(&m);
    let nu = l.nu;
    let inp = Inputs::new(&m);
    let mut ws = dynamics::Workspace::new(&m);
    let mut rng = Rng::new(123);
    let (mut w_skew, mut w_g, mut w_s, mut w_fd, mut moved) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, f64::INFINITY);
    for _ in 0..5 {
        let mut x = random_imbalanced_state(&m, &mut rng);
        x[l.gamma_dot()].iter_mut().for_each(|v| *v = 0.0);
        let gm = global_matrices(&m, &mut ws, &x, &inp).unwrap();
        // The u rows of the assembled forces at hinge speeds `u`, wheel
        // speeds on or off, gimbal rates zero.
        let mut f = |u: &[f64], om: bool| -> Vec<f64> {
            let mut y = x.clone();
            y[l.u()].copy_from_slice(u);
            if !om {
                y[l.omega()].iter_mut().for_each(|v| *v = 0.0);
            }
            dynamics::accelerations(&m, &mut ws, &y, &inp).unwrap();
            ws.qz[..nu].to_vec()
        };
        let zero = vec![0.0; nu];
        let (f0o, f00) = (f(&zero, true), f(&zero, false));
        let mut c = nalgebra::DMatrix::zeros(nu, nu);
        for b in 0..nu {
            let mut e = zero.clone();
            e[b] = 1.0;
            let (fo, fz) = (f(&e, true), f(&e, false));
            for a in 0..nu {
                c[(a, b)] = -(fo[a] - fz[a] - f0o[a] + f00[a]);
            }
        }
        let skew = (&c - c.transpose()) * 0.5;
        let sym = (&c + c.transpose()) * 0.5;
        let cs = c.amax();
        w_skew = w_skew.max((&gm.g + gm.g.transpose()).amax() / gm.g.amax());
        w_g = w_g.max((&gm.g - &skew).amax() / cs);
        w_s = w_s.max((&gm.s_theta - &sym).amax() / cs);
        // Σ Ω_i ∂M/∂θ_i by central differences, Richardson.
        let mut fd = nalgebra::DMatrix::zeros(nu, nu);
        for (i, d) in m.devices.iter().enumerate() {
            let k = l.theta().start + d.imbalance.unwrap().slot;
            let mut dm = |h: f64| {
                let mut y = x.clone();
                y[k] = x[k] + h;
                let p = global_matrices(&m, &mut ws, &y, &inp).unwrap().m;
                y[k] = x[k] - h;
                let q = global_matrices(&m, &mut ws, &y, &inp).unwrap().m;
                (p - q) / (2.0 * h)
            };
            let (d1, d2) = (dm(1e-3), dm(5e-4));
            fd += (d2 * 4.0 - d1) / 3.0 * x[l.omega().start + i];
        }
        w_fd = w_fd.max((&gm.s_theta - &fd).amax() / gm.s_theta.amax());
        let mut y = x.clone();
        y[l.theta()].iter_mut().for_each(|v| *v += 1.0);
        let g1 = global_matrices(&m, &mut ws, &y, &inp).unwrap().g;
        moved = moved.min((&g1 - &gm.g).amax() / gm.g.amax());
    }
    println!(
        "G skew {w_skew:e}; G vs skew(C) {w_g:e}; S_θ vs sym(C) {w_s:e}; S_θ vs Σ Ω ∂M/∂θ {w_fd:e}; G moved by {moved:e} over 1 rad"
    );
    assert!(w_skew < 1e-14, "{w_skew:e}");
    assert!(w_g < 1e-12, "{w_g:e}");
    assert!(w_s < 1e-12, "{w_s:e}");
    assert!(w_fd < 1e-8, "{w_fd:e}");
    assert!(moved > 1e-6, "{moved:e}");
}

/// A balanced model has no `S_θ` (exactly zero) and its `G` is the
/// rotors' spin-momentum matrix alone: the same matrix, bit for bit, as the
/// model with fully coupled wheels of zero imbalance and zero wheel mass
/// (whose wheel terms (14.14) then add exact zeros).
#[test]
fn balanced_models_keep_their_gyroscopic_matrix() {
    let s = spec_named("tree8_flexible");
    let m = build(&s);
    let mut z = s.clone();
    for d in z.vscmgs.iter_mut() {
        d.wheel_mass = 0.0;
        d.imbalance = Some(ImbalanceSpec {
            model: ImbalanceModel::FullyCoupled,
            u_s: 0.0,
            u_d: 0.0,
        });
    }
    let mz = build(&z);
    let mut rng = Rng::new(8);
    let (mut ws, mut wz) = (dynamics::Workspace::new(&m), dynamics::Workspace::new(&mz));
    for _ in 0..5 {
        let x = random_state(&m, &mut rng, 300.0);
        let mut y = vec![0.0; StateLayout::of(&mz).len()];
        let l = StateLayout::of(&m);
        y[..l.w_motor()].copy_from_slice(&x[..l.w_motor()]);
        let gm = global_matrices(&m, &mut ws, &x, &Inputs::new(&m)).unwrap();
        let gz = global_matrices(&mz, &mut wz, &y, &Inputs::new(&mz)).unwrap();
        assert!(gm.s_theta.iter().all(|v| *v == 0.0));
        assert!(gm.g.amax() > 0.0);
        assert!(gm.g.iter().zip(gz.g.iter()).all(|(a, b)| a == b));
    }
}
