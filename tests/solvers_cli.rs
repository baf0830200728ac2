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

/// `--method`, `--rtol`, `--atol` override the model file: the same run
/// with `--method dop853` writes other values than the file's RK4, and
/// equal ones to a model file that says dop853.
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
    let rk4 = out(&[]);
    let dop = out(&["--method", "dop853", "--rtol", "1e-9", "--atol", "1e-12"]);
    assert_ne!(rk4, dop);
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(models_dir().join("bus_4vscmg.toml")).unwrap();
    let file_solver = "[solver]\nmethod = \"rk4\"\nstep = 0.001\n";
    assert!(text.contains(file_solver));
    let dop853 = "[solver]\nmethod = \"dop853\"\nstep = 0.001\nrtol = 1e-9\natol = 1e-12\n";
    let path = dir.path().join("m.toml");
    std::fs::write(&path, text.replace(file_solver, dop853)).unwrap();
    let from_file = out(&[path.to_str().unwrap()]);
    assert_eq!(dop, from_file);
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
