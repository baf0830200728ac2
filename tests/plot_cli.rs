//! `gyroflex plot`: a small result is drawn as a well-formed SVG whose
//! legend names the chosen columns and whose axes carry the units; PNG
//! too; a pattern that matches nothing is refused.

use quick_xml::events::Event;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_gyroflex");

fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every text element of a well-formed SVG (panics on malformed XML).
fn svg_texts(path: &Path) -> Vec<String> {
    let xml = std::fs::read_to_string(path).unwrap();
    let mut r = quick_xml::Reader::from_str(&xml);
    let (mut texts, mut depth, mut in_text, mut root) = (Vec::new(), 0i32, false, None);
    loop {
        match r.read_event().unwrap() {
            Event::Start(e) => {
                depth += 1;
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                root.get_or_insert(name.clone());
                in_text = name == "text";
            }
            Event::End(_) => {
                depth -= 1;
                in_text = false;
            }
            Event::Text(t) if in_text => texts.push(t.unescape().unwrap().trim().to_string()),
            Event::Eof => break,
            _ => {}
        }
    }
    assert_eq!(depth, 0, "unbalanced elements");
    assert_eq!(root.as_deref(), Some("svg"));
    texts
}

fn small_result(dir: &Path) -> std::path::PathBuf {
    let csv = dir.join("r.csv");
    let (ok, err) = run(&[
        "simulate",
        "--quiet",
        "--t-end",
        "1",
        "-o",
        csv.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    csv
}

#[test]
fn an_svg_plot_is_valid_and_names_its_series_and_units() {
    let dir = tempfile::tempdir().unwrap();
    let csv = small_result(dir.path());
    let svg = dir.path().join("p.svg");
    let (ok, err) = run(&[
        "plot",
        csv.to_str().unwrap(),
        "*.gamma",
        "bus.omega[*]",
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    assert!(err.contains("7 series in 2 panels"), "{err}");
    let texts = svg_texts(&svg);
    for name in ["cmg1.gamma", "cmg4.gamma", "bus.omega[1]", "bus.omega[3]"] {
        assert!(
            texts.iter().any(|t| t == name),
            "{name} not in the legend: {texts:?}"
        );
    }
    for label in ["gamma [rad]", "omega [rad/s]", "time [s]"] {
        assert!(
            texts.iter().any(|t| t == label),
            "{label} missing: {texts:?}"
        );
    }
    assert!(!texts.iter().any(|t| t == "cmg1.Omega"), "not chosen");
}

#[test]
fn the_default_plot_and_a_png() {
    let dir = tempfile::tempdir().unwrap();
    let csv = small_result(dir.path());
    let model = concat!(env!("CARGO_MANIFEST_DIR"), "/models/bus_4vscmg.toml");
    let svg = dir.path().join("d.svg");
    let (ok, err) = run(&[
        "plot",
        csv.to_str().unwrap(),
        "--model",
        model,
        "-o",
        svg.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let texts = svg_texts(&svg);
    for label in [
        "gamma [rad]",
        "Omega [rad/s]",
        "omega [rad/s]",
        "cmg2.Omega",
    ] {
        assert!(
            texts.iter().any(|t| t == label),
            "{label} missing: {texts:?}"
        );
    }
    let png = dir.path().join("d.png");
    let (ok, err) = run(&[
        "plot",
        csv.to_str().unwrap(),
        "*.Omega",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let width = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    assert_eq!(width, 1000);
}

#[test]
fn a_pattern_matching_nothing_and_a_bad_extension_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let csv = small_result(dir.path());
    let out = dir.path().join("x.svg");
    let (ok, err) = run(&[
        "plot",
        csv.to_str().unwrap(),
        "nope.*",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(
        err.contains("pattern \"nope.*\" matches no column"),
        "{err}"
    );
    assert!(!out.exists());
    let (ok, err) = run(&[
        "plot",
        csv.to_str().unwrap(),
        "-o",
        dir.path().join("x.pdf").to_str().unwrap(),
    ]);
    assert!(!ok);
    assert!(err.contains("expected a .svg or .png file"), "{err}");
}
