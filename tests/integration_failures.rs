//! Issue #11 items 4–8: an integration that fails or drifts says so —
//! naming the file, the time of the failing step and the likely cause (the
//! step against the fastest mode) — and `simulate` streams its rows, keeps
//! them on failure and marks the file incomplete.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_gyroflex");

/// `models/bus_4vscmg_panels.toml` (two panels on revolute hinges with
/// torsional springs of 60 N m/rad, RK4 at 1 ms) with text replacements.
fn panels(dir: &Path, name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(root.join("models/bus_4vscmg_panels.toml")).unwrap();
    for (a, b) in edits {
        assert!(text.contains(a), "{a} not in the model");
        text = text.replace(a, b);
    }
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// (exit code, stderr lines, CSV text) of `gyroflex simulate MODEL --quiet
/// -o CSV` (`--quiet`: no summary line; warnings and errors still appear).
fn simulate(model: &Path, extra: &[&str]) -> (i32, Vec<String>, String) {
    let csv = model.with_extension("csv");
    let out = Command::new(BIN)
        .arg("simulate")
        .arg(model)
        .arg("--quiet")
        .args(extra)
        .arg("-o")
        .arg(&csv)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    (
        out.status.code().unwrap_or(-1),
        stderr.lines().map(str::to_string).collect(),
        std::fs::read_to_string(&csv).unwrap_or_default(),
    )
}

/// A hinge spring of 1e9 N m/rad at the 1 ms RK4 step: the panel mode has
/// |λ| ≈ 9e3 1/s, h|λ| ≈ 9 (RK4 is stable to 2.8), so the run blows up. The
/// message names the file and the step that failed, the likely cause and a
/// step that would be stable; the rows before the failure stay in the file,
/// followed by the `# incomplete` line; the exit status is 1.
#[test]
fn an_unstable_step_fails_with_the_file_the_time_and_the_cause() {
    let dir = tempfile::tempdir().unwrap();
    let m = panels(
        dir.path(),
        "stiff.toml",
        &[("stiffness = [60.0]", "stiffness = [1.0e9]")],
    );
    let (code, err, csv) = simulate(&m, &[]);
    assert_eq!(code, 1, "{err:?}");
    assert_eq!(err.len(), 1, "{err:?}");
    let e = &err[0];
    assert!(e.starts_with("error: ") && e.contains("stiff.toml"), "{e}");
    assert!(e.contains("in the step from t = "), "{e}");
    assert!(
        e.contains("likely cause: the RK4 step 0.001 s is too long"),
        "{e}"
    );
    assert!(e.contains("solver.step ≤") && e.contains("dopri5"), "{e}");
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("time,"), "header kept");
    assert!(lines.len() >= 2, "the row at t = 0 stays");
    assert!(lines
        .last()
        .unwrap()
        .starts_with("# incomplete: in the step from t = "));
}

/// A spring of 8e5 N m/rad at a 10 ms RK4 step is stable (h|λ| ≈ 2.6 <
/// 2.8) but inaccurate: |H| drifts by ~4 % (the finding). The run
/// completes (exit 0) with one warning per drifting quantity, naming the
/// file and the cause. Nothing warns at the model's own 1 ms step with the
/// soft spring.
#[test]
fn an_inaccurate_step_warns_about_the_drift() {
    let dir = tempfile::tempdir().unwrap();
    let m = panels(
        dir.path(),
        "drift.toml",
        &[
            ("stiffness = [60.0]", "stiffness = [8.0e5]"),
            ("step = 0.001", "step = 0.01"),
        ],
    );
    let (code, err, csv) = simulate(&m, &[]);
    assert_eq!(code, 0, "{err:?}");
    assert!(!csv.contains("# incomplete"));
    let warnings: Vec<_> = err.iter().filter(|l| l.starts_with("warning: ")).collect();
    assert!(
        warnings
            .iter()
            .any(|w| w.contains("drift.toml") && w.contains("|ΔH|/|H|")),
        "{err:?}"
    );
    assert!(
        warnings.iter().all(|w| w.contains("likely cause")),
        "{err:?}"
    );
    assert!(warnings.len() <= 2, "each quantity warns once: {err:?}");
    let ok = panels(dir.path(), "ok.toml", &[]);
    let (code, err, _) = simulate(&ok, &[]);
    assert_eq!((code, err.len()), (0, 0), "{err:?}");
}

/// Every example model at its own settings: no drift warning, no error.
#[test]
fn the_example_models_run_without_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    for e in std::fs::read_dir(&root).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        let csv = dir.path().join("out.csv");
        let out = Command::new(BIN)
            .args(["simulate"])
            .arg(&p)
            .args(["--quiet", "--t-end", "5", "-o"])
            .arg(&csv)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && err.is_empty(),
            "{}: {err}",
            p.display()
        );
    }
}

/// `solver.step = 1e-15` would need 2e16 steps: refused at once (it never
/// finished before) with the field and the limit.
#[test]
fn a_step_too_short_for_the_span_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let m = panels(dir.path(), "tiny.toml", &[("step = 0.001", "step = 1e-15")]);
    let (code, err, _) = simulate(&m, &[]);
    assert_eq!(code, 1);
    assert_eq!(err.len(), 1, "{err:?}");
    assert!(
        err[0].contains("tiny.toml: solver.step: expected a step ≥"),
        "{err:?}"
    );
}

/// Absurd but finite values (a wheel at 1e300 rad/s) overflow: an error
/// naming the file, not inf outputs with exit 0.
#[test]
fn an_overflow_is_an_error_not_inf_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let m = panels(
        dir.path(),
        "absurd.toml",
        &[("Omega0 = 600.0", "Omega0 = 1.0e300")],
    );
    let (code, err, csv) = simulate(&m, &[]);
    assert_eq!(code, 1, "{err:?}");
    assert!(
        err[0].contains("absurd.toml") && err[0].contains("overflowed"),
        "{err:?}"
    );
    assert!(!csv.contains("inf"), "no inf row written");
}

/// `simulate` streams: 1e5 rows (a 170 MB file) in a bounded address space
/// of 200 MB, where holding the CSV in memory (as before) needs more than
/// the file's size. Measured: 5.6 MB maximum RSS for 1e5 rows
/// (docs/reliability.md).
#[test]
fn simulate_streams_its_rows() {
    let dir = tempfile::tempdir().unwrap();
    let m = panels(dir.path(), "long.toml", &[]);
    let csv = dir.path().join("long.csv");
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v 200000 && exec {BIN} simulate {} --t-end 2 --dt-out 2e-5 -o {}",
            m.display(),
            csv.display()
        ))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let n = std::io::BufRead::lines(std::io::BufReader::new(std::fs::File::open(&csv).unwrap()))
        .count();
    assert_eq!(n, 100_002, "header and 100 001 rows");
    assert!(std::fs::metadata(&csv).unwrap().len() > 200_000_000 / 2);
}
