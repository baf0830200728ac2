//! `gyroflex simulate`'s solver flags and its dense-output rows
//! (docs/solvers.md §1–§2).

mod common;
use common::*;
use gyroflex::cli::simulate::{run, RunOptions};
use gyroflex::model::Method;
use gyroflex::simulation::Simulation;
use std::process::Command;

fn gyroflex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyroflex"))
}

fn parse(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// With DOP853 the command line's rows between steps come from the dense
/// output (its steps, ~20–50 ms here, do not end on the 10 ms rows), and
/// they agree with a simulation that ends a step on every row (the FMU's
/// way) to 1e-9 in every output: both are within ~1e-11 of the exact
/// solution at rtol 1e-12 over 1 s, and the dense output's own error at
/// this tolerance is of the same order (measured 4.4e-13; a dense output
/// of too low an order would leave ~h^4 ≈ 1e-7 between the steps).
#[test]
fn dense_output_rows_match_stepping_to_each_row() {
    let mut s = spec_named("bus_4vscmg");
    s.solver.method = Method::Dop853;
    s.solver.rtol = 1e-12;
    s.solver.atol = 1e-15;
    s.simulation.t_end = 1.0;
    s.simulation.dt_out = 0.01;
    s.bodies[0].joint.u0 = Some(vec![0.0, 0.0, 0.0, 0.05, -0.04, 0.03]);
    let model = build(&s);
    let (header, rows) = parse(&run(model.clone(), &RunOptions::default()).unwrap());
    assert_eq!(rows.len(), 101);
    let table = gyroflex::variables::VariableTable::new(&model);
    let outputs: Vec<_> = table.outputs().map(|(_, v)| v.var).collect();
    let mut sim = Simulation::new(model);
    let mut worst = 0.0f64;
    for row in &rows {
        sim.advance_to(row[0]).unwrap();
        let o = sim.evaluate().unwrap();
        for (k, &var) in outputs.iter().enumerate() {
            worst = worst.max((o.read(var) - row[k + 1]).abs() / (1.0 + row[k + 1].abs()));
        }
    }
    eprintln!("{} columns, largest difference {worst:.1e}", header.len());
    assert!(worst < 1e-9, "{worst:e}");
    assert!(worst > 0.0, "the two runs took the same steps");
}

/// `--method`, `--step`, `--rtol`, `--atol` override the model file: the
/// same run with `--method rk4 --step 0.001` writes other values than the
/// file's DOP853, and equal ones to a model file that says rk4; and
/// `--rtol` alone changes the file's DOP853 run like a file with that rtol.
#[test]
fn solver_flags_override_the_model_file() {
    let out = |args: &[&str]| {
        let o = gyroflex()
            .args(["simulate", "-q", "--t-end", "0.5"])
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let file = out(&[]);
    let rk4 = out(&["--method", "rk4", "--step", "0.001"]);
    assert_ne!(file, rk4);
    let loose = out(&["--rtol", "1e-6", "--atol", "1e-9"]);
    assert_ne!(file, loose);
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(models_dir().join("bus_4vscmg.toml")).unwrap();
    let file_solver = "method = \"dop853\"\nrtol = 1e-10\natol = 1e-13\n";
    assert!(text.contains(file_solver));
    let write = |name: &str, solver: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, text.replace(file_solver, solver)).unwrap();
        path
    };
    let rk4_file = write("rk4.toml", "method = \"rk4\"\nstep = 0.001\n");
    assert_eq!(rk4, out(&[rk4_file.to_str().unwrap()]));
    let loose_file = write(
        "loose.toml",
        "method = \"dop853\"\nrtol = 1e-6\natol = 1e-9\n",
    );
    assert_eq!(loose, out(&[loose_file.to_str().unwrap()]));
}

/// A bad flag is refused with what was expected.
#[test]
fn bad_solver_flags_are_refused() {
    for (args, want) in [
        (
            vec!["--method", "euler"],
            "expected one of rk4, dopri5, dop853",
        ),
        (vec!["--rtol=-1"], "--rtol: expected a finite value > 0"),
        (vec!["--step", "0"], "--step: expected a finite value > 0"),
    ] {
        let o = gyroflex()
            .args(["simulate", "-q", "--t-end", "0.1"])
            .args(&args)
            .output()
            .unwrap();
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(want), "{args:?}: {err}");
    }
}

/// RK4 keeps its step: 0.1 s in steps of 3 ms is 33 steps and one of 1 ms,
/// which the command line notes once; a span of whole steps gets no note.
#[test]
fn a_shortened_rk4_step_is_noted() {
    let note = |step: &str| {
        let o = gyroflex()
            .args(["simulate", "-q", "--t-end", "0.1", "--dt-out", "0.05"])
            .args(["--method", "rk4", "--step", step])
            .output()
            .unwrap();
        assert!(o.status.success());
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let short = note("0.003");
    assert!(
        short.contains("note:") && short.contains("the RK4 step was shortened"),
        "{short}"
    );
    assert_eq!(short.matches("note:").count(), 1, "{short}");
    assert!(!note("0.001").contains("note:"));
}

/// The run's cost (docs/solvers.md §8): `--stats FILE` writes the
/// derivative evaluations, accepted and rejected steps and CPU time as
/// JSON (with `-q` too), and the summary line on stderr carries the same
/// counts. The counts are checked against the methods' stage counts, so a
/// miscounted step or evaluation fails: RK4 (fixed step 1e-3 s over 0.5 s)
/// takes exactly 500 steps of 4 evaluations; DOPRI5 (first same as last)
/// evaluates 6 times per attempted step plus once at the start, whatever
/// its tolerance, and rejects some steps at rtol 1e-6 on the spinning bus
/// (measured 41 of 256) and takes more steps at rtol 1e-10; the
/// evaluations per simulated second are the count over the span.
#[test]
fn simulate_reports_its_derivative_evaluations_and_steps() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    let stats = dir.path().join("sub/stats.json");
    let run = |args: &[&str]| -> (serde_json::Value, String) {
        let out = gyroflex()
            .args(["simulate", "--dt-out", "0.1", "-o"])
            .arg(&csv)
            .arg("--stats")
            .arg(&stats)
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(out.status.success(), "{err}");
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
        (v, err)
    };
    let n = |v: &serde_json::Value, k: &str| v[k].as_u64().unwrap();
    // RK4 on the built-in example, summary line shown.
    let (v, err) = run(&["--t-end", "0.5", "--method", "rk4", "--step", "1e-3"]);
    assert_eq!(n(&v, "steps"), 500, "{v}");
    assert_eq!(n(&v, "rejected_steps"), 0, "{v}");
    assert_eq!(n(&v, "derivative_evaluations"), 2000, "{v}");
    assert_eq!(v["evaluations_per_simulated_s"].as_f64(), Some(4000.0));
    assert!(v["cpu_s"].as_f64().unwrap() > 0.0, "{v}");
    assert!(
        err.contains("2000 derivative evaluations, 500 steps (0 rejected)"),
        "{err}"
    );
    // DOPRI5 on the spinning bus, quiet: the file only.
    let model = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg.toml");
    let model = model.to_str().unwrap();
    let mut counts = Vec::new();
    for rtol in ["1e-6", "1e-10"] {
        let (v, err) = run(&[
            model, "--t-end", "2", "--method", "dopri5", "--rtol", rtol, "--atol", "1e-12", "-q",
        ]);
        assert!(err.is_empty(), "{err}");
        let (e, s, r) = (
            n(&v, "derivative_evaluations"),
            n(&v, "steps"),
            n(&v, "rejected_steps"),
        );
        println!("dopri5 rtol {rtol}: {e} evaluations, {s} steps, {r} rejected");
        assert_eq!(e, 6 * (s + r) + 1, "{v}");
        assert_eq!(
            v["evaluations_per_simulated_s"].as_f64(),
            Some(e as f64 / 2.0)
        );
        counts.push((s, r));
    }
    assert!(counts[0].1 > 0, "{counts:?}");
    assert!(counts[1].0 > 2 * counts[0].0, "{counts:?}");
}
