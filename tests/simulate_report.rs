//! What `gyroflex simulate` prints on stderr: with stderr a pipe (not a
//! terminal) no progress line, and one summary line naming the file, the
//! rows, the simulated span, the CPU time, the real-time factor and both
//! drifts; `--quiet` prints nothing, but warnings still.

use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_gyroflex");

fn stderr_of(args: &[&str]) -> (bool, String, Vec<u8>) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8(out.stderr).unwrap(),
        out.stdout,
    )
}

#[test]
fn a_piped_run_prints_one_summary_line_and_no_progress() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    let csv_s = csv.to_str().unwrap();
    let (ok, err, _) = stderr_of(&["simulate", "--t-end", "2", "--dt-out", "0.1", "-o", csv_s]);
    assert!(ok, "{err}");
    assert!(
        !err.contains('\r') && !err.contains("simulating"),
        "{err:?}"
    );
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err:?}");
    let l = lines[0];
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count() - 1;
    assert_eq!(rows, 21);
    assert!(
        l.starts_with(&format!("wrote {csv_s}: 21 rows, t = 0 .. 2 s")),
        "{l}"
    );
    for field in [
        "CPU ",
        " s, real-time factor ",
        "×",
        "drift |ΔH|/|H| ",
        "energy balance",
    ] {
        assert!(l.contains(field), "{field} missing from {l}");
    }
    // The built-in example is torque-free and undamped: both drifts are
    // numbers, tiny at its own tolerances.
    let drift = |after: &str| -> f64 {
        let rest = &l[l.find(after).unwrap() + after.len()..];
        let word = rest.split([',', ' ']).next().unwrap();
        word.parse().unwrap_or_else(|_| panic!("{word:?} in {l}"))
    };
    assert!(drift("|ΔH|/|H| ") < 1e-8, "{l}");
    assert!(drift("|Δ(E − W_motor − W_ext)|/E ") < 1e-8, "{l}");
}

#[test]
fn the_summary_names_standard_output_and_quiet_prints_nothing() {
    let (ok, err, stdout) = stderr_of(&["simulate", "--t-end", "0.5"]);
    assert!(ok);
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(err.starts_with("wrote standard output: 6 rows"), "{err}");
    assert!(String::from_utf8(stdout).unwrap().starts_with("time,"));
    let (ok, err, stdout) = stderr_of(&["simulate", "--t-end", "0.5", "--quiet"]);
    assert!(ok);
    assert_eq!(err, "");
    assert_eq!(String::from_utf8(stdout).unwrap().lines().count(), 7);
}

/// A damped model does not conserve the energy balance: the summary says
/// so instead of giving a number.
#[test]
fn a_quantity_not_conserved_is_reported_as_such() {
    let model = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/space_structure_control.toml"
    );
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("r.csv");
    let (ok, err, _) = stderr_of(&[
        "simulate",
        model,
        "--t-end",
        "0.2",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(
        err.contains("|Δ(E − W_motor − W_ext)|/E n/a (not conserved)"),
        "{err}"
    );
}
