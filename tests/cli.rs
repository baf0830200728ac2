//! The command line: `check` and `simulate` on the built-in example and on
//! files, the CSV header, and inputs from a CSV held between rows.

mod common;

use gyroflex::model::schema::{DeviceKind, DriveMode, Formulation, JointKind, Method, ModelFile};
use std::process::Command;

fn gyroflex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyroflex"))
}

#[test]
fn check_without_model_summarises_the_builtin_example() {
    let out = gyroflex().arg("check").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("model: bus_4vscmg"));
    assert!(text.contains("└── bus [free, 6 dof]"));
    assert!(text.contains("cmg4"));
}

#[test]
fn check_draws_the_tree_of_the_eight_body_model() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tree8_all_hinges.toml");
    let out = gyroflex().args(["check", path]).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("topology c = [0, 1, 2, 2, 4, 1, 6, 6]"),
        "{text}"
    );
    for kind in [
        "free",
        "revolute",
        "prismatic",
        "spherical",
        "universal",
        "cylindrical",
        "planar",
        "fixed",
    ] {
        assert!(text.contains(kind), "{kind} missing from\n{text}");
    }
}

/// `check` of `path`, and the model file it read.
fn check_text(path: &std::path::Path) -> (String, ModelFile) {
    let out = gyroflex().arg("check").arg(path).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let spec = gyroflex::model::load::read_file(path).unwrap();
    (String::from_utf8(out.stdout).unwrap(), spec)
}

/// `check` spells every hinge kind, device kind, drive mode, method and
/// formulation as the model file does, and prints no `Debug` text of them.
fn assert_file_words(text: &str, spec: &ModelFile) {
    for b in &spec.bodies {
        let word = format!("{} [{}", b.name, b.joint.kind);
        assert!(text.contains(&word), "{word} missing from\n{text}");
    }
    for d in &spec.vscmgs {
        let word = format!(" {}, gimbal ", d.kind);
        assert!(text.contains(&word), "{word} missing from\n{text}");
    }
    let word = format!(
        "solver: {}, formulation {}",
        spec.solver.method, spec.solver.formulation
    );
    assert!(text.contains(&word), "{word} missing from\n{text}");
    let debug = JointKind::ALL
        .iter()
        .map(|k| format!("[{k:?}"))
        .chain(DeviceKind::ALL.iter().map(|k| format!(" {k:?},")))
        .chain(Method::ALL.iter().map(|m| format!("solver: {m:?}")))
        .chain(
            Formulation::ALL
                .iter()
                .map(|f| format!("formulation {f:?}")),
        );
    for d in debug {
        assert!(!text.contains(&d), "Debug text {d} in\n{text}");
    }
}

#[test]
fn check_prints_the_model_files_words() {
    for path in gyroflex::examples::example_model_files() {
        let (text, spec) = check_text(&path);
        assert_file_words(&text, &spec);
    }
    // Every device kind and drive mode, DOPRI5 and the global formulation,
    // which no example model has.
    let models = concat!(env!("CARGO_MANIFEST_DIR"), "/models");
    let mut spec = gyroflex::model::load::read_file(
        std::path::Path::new(models)
            .join("bus_4vscmg.toml")
            .as_path(),
    )
    .unwrap();
    for (d, kind) in spec.vscmgs.iter_mut().zip(DeviceKind::ALL) {
        d.kind = *kind;
        d.drive = DriveMode::Servo;
        // JSON has no infinity (the default limits).
        d.servo.gimbal_torque_limit = 1.0;
        d.servo.wheel_torque_limit = 1.0;
    }
    spec.solver.method = Method::Dopri5;
    spec.solver.formulation = Formulation::Global;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("kinds.json");
    std::fs::write(&path, serde_json::to_string(&spec).unwrap()).unwrap();
    let (text, spec) = check_text(&path);
    assert_file_words(&text, &spec);
    for word in [
        "reaction_wheel, gimbal locked, wheel servo",
        "momentum_wheel, gimbal locked, wheel locked",
        "sgcmg, gimbal servo, wheel locked",
        "vscmg, gimbal servo, wheel servo",
        "solver: dopri5, formulation global,",
    ] {
        assert!(text.contains(word), "{word} missing from\n{text}");
    }
}

fn csv(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// The CSV has `time` and every output, rows at the requested interval up
/// to and including `--t-end`.
#[test]
fn simulate_writes_time_and_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out_path = dir.path().join("r.csv");
    let st = gyroflex()
        .args(["simulate", "--t-end", "0.5", "--dt-out", "0.1", "-o"])
        .arg(&out_path)
        .status()
        .unwrap();
    assert!(st.success());
    let (header, rows) = csv(&std::fs::read_to_string(&out_path).unwrap());
    assert_eq!(header[0], "time");
    for name in [
        "bus.r[1]",
        "bus.quat[4]",
        "bus.omega[3]",
        "bus.joint.q[7]",
        "cmg1.gamma",
        "cmg4.Omega",
        "cmg2.u_s",
        "system.H[3]",
        "system.E",
        "system.W_motor",
    ] {
        assert!(header.iter().any(|h| h == name), "{name} missing");
    }
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 6);
    assert_eq!(*times.last().unwrap(), 0.5);
    assert!((times[3] - 0.3).abs() < 1e-15);
}

/// Inputs hold between rows: a wheel torque applied from t = 0.2 s spins the
/// wheel up by u_s·Δt/I_Ws to first order (the bus's reaction is small), and
/// not before.
#[test]
fn simulate_holds_csv_inputs_between_rows() {
    let dir = tempfile::tempdir().unwrap();
    let inp = dir.path().join("in.csv");
    std::fs::write(&inp, "time,cmg1.u_s_cmd\n0.0,0.0\n0.2,0.5\n").unwrap();
    let out_path = dir.path().join("r.csv");
    let st = gyroflex()
        .args(["simulate", "--t-end", "1.0", "--dt-out", "0.1", "--input"])
        .arg(&inp)
        .arg("-o")
        .arg(&out_path)
        .status()
        .unwrap();
    assert!(st.success());
    let (header, rows) = csv(&std::fs::read_to_string(&out_path).unwrap());
    // The same run without inputs: the wheel speed also drifts through the
    // free gimbals' coupling; the torque's effect is the difference.
    let base_path = dir.path().join("base.csv");
    let st = gyroflex()
        .args(["simulate", "--t-end", "1.0", "--dt-out", "0.1", "-o"])
        .arg(&base_path)
        .status()
        .unwrap();
    assert!(st.success());
    let (_, base) = csv(&std::fs::read_to_string(&base_path).unwrap());
    let om = header.iter().position(|h| h == "cmg1.Omega").unwrap();
    let us = header.iter().position(|h| h == "cmg1.u_s").unwrap();
    // Before the torque the runs differ only by the adaptive steps that
    // end at the input's breakpoint (t = 0.2 s): round-off, against the
    // torque's 1 rad/s per 0.1 s after it.
    let before = (rows[2][om] - base[2][om]).abs();
    assert!(
        before < 1e-12 * base[2][om].abs(),
        "Omega changed before the torque: {before:e}"
    );
    assert_eq!(rows[1][us], 0.0);
    assert_eq!(rows[3][us], 0.5);
    // 0.8 s of 0.5 N m on I_Ws = 0.05 kg m²: +8 rad/s (within 1 % for the
    // bus's reaction, which slows the relative spin slightly).
    let gain = rows[10][om] - base[10][om];
    assert!((gain - 8.0).abs() < 0.08, "gain {gain}");
}

#[test]
fn simulate_rejects_an_unknown_input_column() {
    let dir = tempfile::tempdir().unwrap();
    let inp = dir.path().join("in.csv");
    std::fs::write(&inp, "time,cmg9.u_s_cmd\n0.0,0.0\n").unwrap();
    let out = gyroflex()
        .arg("simulate")
        .arg("--input")
        .arg(&inp)
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.starts_with(&format!(
            "error: {}: {}: line 1, column 2 (\"cmg9.u_s_cmd\"): expected the name of one of the model's inputs",
            gyroflex::examples::BUILTIN_NAME,
            inp.display()
        )),
        "{err}"
    );
}

/// The README's first command writes into `out/`, which a fresh clone does
/// not have: `simulate -o DIR/FILE` makes the folder.
#[test]
fn simulate_makes_the_output_folder() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("out/nested/bus.csv");
    let out = gyroflex()
        .args(["simulate", "--t-end", "0.2", "--quiet", "-o"])
        .arg(&csv)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(std::fs::read_to_string(&csv).unwrap().starts_with("time,"));
    // `build -o DIR/FILE` too.
    let fmu = dir.path().join("out/fmus/bus.fmu");
    let out = gyroflex().args(["build", "-o"]).arg(&fmu).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(fmu.is_file());
}

/// `simulate --rows steps` writes the rows an FMU stepping at `dt_out`
/// reproduces (`run_stepped`), also for an adaptive method, whose default
/// rows are dense output and differ in the last digits.
#[test]
fn simulate_rows_steps_are_the_fmu_rows() {
    use gyroflex::cli::simulate::{run, run_stepped, RunOptions};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/spin_up.toml");
    let out = gyroflex()
        .args(["simulate", "--t-end", "1.0", "--quiet", "--rows", "steps"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let model = gyroflex::model::Model::from_file(&path).unwrap();
    let opts = RunOptions {
        t_end: Some(1.0),
        ..RunOptions::default()
    };
    let stepped = run_stepped(model.clone(), &opts).unwrap();
    assert_eq!(String::from_utf8(out.stdout).unwrap(), stepped);
    assert_ne!(run(model, &opts).unwrap(), stepped);
}
