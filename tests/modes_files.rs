//! `gyroflex modes -o FILE.json|csv|svg`: the files carry every eigenvalue
//! at full precision with its labelled shape, and the sweep's Campbell
//! diagram names its tracked modes (docs/analysis.md §2.2).

use gyroflex::analysis::modes::modal_analysis;
use gyroflex::model::Model;
use gyroflex::system::State;
use std::path::PathBuf;
use std::process::Command;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

fn gyroflex(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// The JSON and CSV of one analysis hold all 2n eigenvalues (each mode
/// twice as a conjugate pair, the aperiodic and the zero ones), bit for
/// bit those of the library's analysis (shortest round-trip decimals), and
/// each mode's shape with one real and imaginary part per labelled
/// coordinate.
#[test]
fn json_and_csv_hold_every_eigenvalue_at_full_precision() {
    let path = models().join("bus_4vscmg_flex_arrays.toml");
    let dir = tempfile::tempdir().unwrap();
    let (j, c) = (dir.path().join("m.json"), dir.path().join("m.csv"));
    gyroflex(&[
        "modes",
        path.to_str().unwrap(),
        "-o",
        j.to_str().unwrap(),
        "-o",
        c.to_str().unwrap(),
    ]);
    let model = Model::from_file(&path).unwrap();
    let a = modal_analysis(&model, &State::initial(&model).x).unwrap();
    let n = model.nu;
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let modes = v["modes"].as_array().unwrap();
    let zeros = v["zero_eigenvalues"].as_array().unwrap();
    let aperiodic = v["aperiodic"].as_array().unwrap();
    assert_eq!(2 * modes.len() + zeros.len() + aperiodic.len(), 2 * n);
    assert_eq!(v["coordinates"].as_array().unwrap().len(), n);
    assert_eq!(modes.len(), a.modes.len());
    for (m, want) in modes.iter().zip(&a.modes) {
        assert_eq!(m["frequency_hz"].as_f64().unwrap(), want.frequency_hz);
        assert_eq!(m["eigenvalue"]["re"].as_f64().unwrap(), want.eigenvalue.re);
        assert_eq!(m["eigenvalue"]["im"].as_f64().unwrap(), want.eigenvalue.im);
        assert_eq!(m["damping_ratio"].as_f64().unwrap(), want.damping_ratio);
        let re = m["shape"]["re"].as_array().unwrap();
        assert_eq!(re.len(), n);
        for (x, z) in re.iter().zip(want.shape.iter()) {
            assert_eq!(x.as_f64().unwrap(), z.re);
        }
    }
    let csv = std::fs::read_to_string(&c).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.len(), 8 + 2 * n);
    assert_eq!(header[header.len() - 1], "\"array_right.eta[4].im\"");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let osc: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == "oscillatory").collect();
    assert_eq!(osc.len(), a.modes.len());
    assert_eq!(
        rows.len(),
        a.modes.len() + a.zeros.len() + a.aperiodic.len()
    );
    for (r, want) in osc.iter().zip(&a.modes) {
        assert_eq!(r[4].parse::<f64>().unwrap(), want.frequency_hz);
    }
}

/// A sweep's JSON lists one frequency per step for every track, and the
/// Campbell diagram (log axis) is an SVG naming each drawn track by its
/// dominant coordinate; a plot without --sweep and an unknown extension are
/// errors naming the file.
#[test]
fn a_sweep_writes_tracks_and_a_campbell_diagram() {
    let path = models().join("bus_4vscmg_flex_arrays.toml");
    let dir = tempfile::tempdir().unwrap();
    let state = dir.path().join("s.json");
    std::fs::write(
        &state,
        // The bus and arrays at rest (the model's initial state tumbles:
        // its frozen-time rotational mode exists without the wheel, 1.28
        // mHz), the other wheels stopped.
        r#"{"cmg2.Omega": 0, "cmg3.Omega": 0, "cmg4.Omega": 0, "bus.joint.u[4]": 0, "bus.joint.u[5]": 0, "bus.joint.u[6]": 0, "array_left.eta[1]": 0, "array_right.eta_dot[2]": 0}"#,
    )
    .unwrap();
    let (j, svg) = (dir.path().join("s.json.out.json"), dir.path().join("c.svg"));
    gyroflex(&[
        "modes",
        path.to_str().unwrap(),
        "--state",
        state.to_str().unwrap(),
        "--sweep",
        "cmg1.Omega=0:6000rpm:4",
        "--count",
        "5",
        "--log",
        "-o",
        j.to_str().unwrap(),
        "-o",
        svg.to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let tracks = v["tracks"].as_array().unwrap();
    assert!(tracks.len() >= 5);
    for t in tracks {
        assert_eq!(t["frequency_hz"].as_array().unwrap().len(), 4);
    }
    // The nutation mode exists only with the wheel spinning: absent at
    // step 0, present after.
    let nutation = tracks
        .iter()
        .find(|t| t["frequency_hz"][0].is_null())
        .expect("a track that starts with the wheel spinning");
    assert!(nutation["frequency_hz"][3].as_f64().unwrap() > 0.0);
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.starts_with("<svg"));
    assert!(text.contains("array_left.eta[1]") && text.contains("frequency [Hz]"));
    assert!(text.contains("cmg1.Omega [rpm]"));

    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(["modes", path.to_str().unwrap(), "-o", svg.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("needs --sweep"));
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .args(["modes", path.to_str().unwrap(), "-o", "modes.txt"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("modes.txt: expected .json or .csv"));
}
