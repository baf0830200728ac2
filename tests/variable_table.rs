//! The variable table of every example model, against a snapshot taken
//! before `VariableTable::new` became declarative: names, order (= value
//! references), what each variable reads, causality, unit and description.
//!
//! Regenerate the fixtures (only for an intended change of the table) with
//! `GYROFLEX_BLESS=1 cargo test --release --test variable_table`.

use gyroflex::model::schema::{DeviceKind, DriveMode};
use gyroflex::model::{load, Model};
use gyroflex::variables::VariableTable;
use std::path::PathBuf;

/// One line per variable: value reference, name, what it reads, causality,
/// unit, description (tab separated).
fn dump(table: &VariableTable) -> String {
    let mut s = String::new();
    for (vr, v) in table.variables.iter().enumerate() {
        s.push_str(&format!(
            "{vr}\t{}\t{:?}\t{:?}\t{}\t{}\n",
            v.name, v.var, v.causality, v.unit, v.description
        ));
    }
    s
}

/// Compares `table` with the fixture `name`, or writes it when blessing.
fn compare(name: &str, table: &VariableTable) {
    let got = dump(table);
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/variable_tables")
        .join(format!("{name}.txt"));
    if std::env::var_os("GYROFLEX_BLESS").is_some() {
        std::fs::write(&file, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    for (n, (g, w)) in got.lines().zip(want.lines()).enumerate() {
        assert_eq!(g, w, "{name}: line {}", n + 1);
    }
    assert_eq!(
        got.lines().count(),
        want.lines().count(),
        "{name}: number of variables"
    );
}

/// The four devices of `bus_4vscmg` as every kind, and every drive mode,
/// so that each input channel (prescribed wheel included, which no example
/// model has) is in a snapshot.
#[test]
fn every_device_kind_and_drive_mode_matches_its_snapshot() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg.toml");
    let kinds = [
        DeviceKind::Vscmg,
        DeviceKind::ReactionWheel,
        DeviceKind::Sgcmg,
        DeviceKind::MomentumWheel,
    ];
    for drive in [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed] {
        let mut spec = load::read_file(&path).unwrap();
        for (d, kind) in spec.vscmgs.iter_mut().zip(kinds) {
            d.kind = kind;
            d.drive = drive;
        }
        let model = Model::from_spec(&spec).unwrap();
        let name = format!("bus_4vscmg_kinds_{drive}");
        compare(&name, &VariableTable::new(&model));
    }
}

#[test]
fn every_example_models_table_matches_its_snapshot() {
    let models = gyroflex::examples::example_model_files();
    assert!(models.len() >= 9, "{models:?}");
    for path in models {
        let model = Model::from_file(&path).unwrap();
        let stem = path.file_stem().unwrap().to_str().unwrap();
        compare(stem, &VariableTable::new(&model));
    }
}

/// The value of the output `name` at the simulation's current state.
fn output(sim: &mut gyroflex::simulation::Simulation, table: &VariableTable, name: &str) -> f64 {
    let var = table.variables[table.find(name).unwrap_or_else(|| panic!("{name}"))].var;
    sim.evaluate().unwrap().read(var)
}

/// The device geometry outputs (docs/derivation.md (5.1), (5.9)) of the
/// servo bus at a tumbling state with the gimbals turned: the axes now are
/// unit, perpendicular to the gimbal axis, `t̂ = ĝ × ŝ`; and the Jacobian
/// columns equal the central differences of the total angular momentum
/// `system.H` (inertial, a different code path: (8.1)) by `γ_i` and `Ω_i`,
/// rotated into the body frame. Bound: central differences with step 1e-5
/// on |H| ~ 100 N m s have truncation ~1e-10 and round-off ~1e-16·100/1e-5 =
/// 1e-9, so 1e-7 (relative to the column's size) fails for any wrong term
/// (the `(J_s − J_t)` term alone is ~1e-4 of the column here).
#[test]
fn device_axes_and_momentum_jacobians_match_the_model() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg_servo.toml");
    let model = Model::from_file(&path).unwrap();
    let table = VariableTable::new(&model);
    let mut sim = gyroflex::simulation::Simulation::new(model.clone());
    let l = sim.layout();
    {
        let x = &mut sim.state_mut().x;
        for (i, g) in [0.3, -1.1, 2.0, 0.7].iter().enumerate() {
            x[l.gamma().start + i] = *g;
            x[l.omega().start + i] = 500.0 + 30.0 * i as f64;
        }
        // A body rate large enough that the (J_s − J_t) term matters.
        let u = l.nq;
        x[u + 3..u + 6].copy_from_slice(&[0.4, -0.3, 0.5]);
    }
    let c_n_b = {
        let q: Vec<f64> = (1..=4)
            .map(|i| output(&mut sim, &table, &format!("bus.quat[{i}]")))
            .collect();
        gyroflex::math::rotation::quat_to_matrix(&[q[0], q[1], q[2], q[3]])
    };
    for (d, dev) in model.devices.iter().enumerate() {
        let n = &dev.name;
        let vec3 = |sim: &mut gyroflex::simulation::Simulation, what: &str| {
            nalgebra::Vector3::from_fn(|i, _| {
                output(sim, &table, &format!("{n}.{what}[{}]", i + 1))
            })
        };
        let s = vec3(&mut sim, "spin_axis_now");
        let t = vec3(&mut sim, "transverse_axis_now");
        assert!((s.norm() - 1.0).abs() < 1e-14 && (t.norm() - 1.0).abs() < 1e-14);
        assert!(
            s.dot(&dev.g_B).abs() < 1e-14,
            "{n}: spin axis ⟂ gimbal axis"
        );
        assert!((dev.g_B.cross(&s) - t).norm() < 1e-14, "{n}: t = g × s");
        for (what, coord) in [
            ("dh_dgamma", l.gamma().start + d),
            ("dh_dOmega", l.omega().start + d),
        ] {
            let col = vec3(&mut sim, what);
            let x0 = sim.state().x[coord];
            let h_at = |sim: &mut gyroflex::simulation::Simulation, x: f64| {
                sim.state_mut().x[coord] = x;
                nalgebra::Vector3::from_fn(|i, _| {
                    output(sim, &table, &format!("system.H[{}]", i + 1))
                })
            };
            let step = 1e-5;
            let dh_n = (h_at(&mut sim, x0 + step) - h_at(&mut sim, x0 - step)) / (2.0 * step);
            sim.state_mut().x[coord] = x0;
            let dh_b = c_n_b.transpose() * dh_n;
            assert!(
                (dh_b - col).norm() < 1e-7 * col.norm(),
                "{n}.{what}: {col:?} vs finite difference {dh_b:?}"
            );
        }
    }
}
