//! Every size a model file, a data file or an input CSV controls is
//! bounded (docs/model-format.md "Limits"), data files must be regular
//! files, `check` refuses what `simulate` refuses at the initial state, and
//! input CSVs are read strictly; each refusal is the one line `error:
//! FILE: FIELD: expected …, found …` (issue #11).

mod common;

use gyroflex::model::limits::*;
use gyroflex::model::{Model, ModelError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A bus on a free hinge with one VSCMG; `{body}` is replaced by more
/// bodies, `{vscmg}` by more devices.
const BASE: &str = r#"
name = "limits"

[[body]]
name = "bus"
parent = "ground"
mass = 500.0
inertia = [100.0, 110.0, 120.0]
[body.joint]
type = "free"
u0 = [0.0, 0.0, 0.0, 0.01, 0.02, 0.03]
{body}
[[vscmg]]
name = "cmg"
body = "bus"
gimbal_axis = [0.0, 0.0, 1.0]
spin_axis = [1.0, 0.0, 0.0]
mass = 2.0
I_Gg = 0.01
I_Ws = 0.05
I_Wt = 0.03
Omega0 = 100.0
{vscmg}"#;

fn model(bodies: &str, vscmgs: &str) -> String {
    BASE.replace("{body}", bodies).replace("{vscmg}", vscmgs)
}

/// A beam body `name` on the bus with `elements` and `modes`.
fn beam(name: &str, elements: usize, modes: usize) -> String {
    format!(
        r#"
[[body]]
name = "{name}"
parent = "bus"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "revolute"
axis = [0.0, 1.0, 0.0]
[body.flex]
beam = {{ length = 5.0, EI_y = 2000.0, EI_z = 8000.0, EA = 1.0e7, GJ = 1500.0, mass_per_length = 4.0, polar_inertia_per_length = 0.3, elements = {elements}, modes = {modes} }}
damping_ratio = [0.01]
"#
    )
}

/// A body on the bus with its modes in the nodal file `file`.
fn nodal_body(file: &str) -> String {
    format!(
        r#"
[[body]]
name = "panel"
parent = "bus"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "revolute"
axis = [0.0, 1.0, 0.0]
[body.flex]
nodal_file = "{file}"
"#
    )
}

/// Nodal data: `nodes` nodes on a line (the first at the hinge, massless)
/// and `modes` modes.
fn nodal_json(nodes: usize, modes: usize) -> String {
    let ns: Vec<String> = (0..nodes)
        .map(|k| {
            format!(
                r#"{{"name":"p{k}","position":[{}.0,0.0,0.0],"mass":{}}}"#,
                k,
                if k == 0 { 0.0 } else { 1.0 }
            )
        })
        .collect();
    let ms: Vec<String> = (0..modes)
        .map(|m| {
            let phi: Vec<String> = (0..nodes)
                .map(|k| {
                    let v = if k == 0 { 0.0 } else { (k * (m + 1)) as f64 };
                    if m % 2 == 0 {
                        format!("[0.0,0.0,{v}]")
                    } else {
                        format!("[0.0,{v},0.0]")
                    }
                })
                .collect();
            format!(r#"{{"frequency":{}.0,"phi":[{}]}}"#, m + 1, phi.join(","))
        })
        .collect();
    format!(
        r#"{{"nodes":[{}],"modes":[{}]}}"#,
        ns.join(","),
        ms.join(",")
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The library's error for the model file `text`, checked to name it.
fn error_of(text: &str) -> (tempfile::TempDir, PathBuf, ModelError) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "m.toml", text);
    let e = Model::from_file(&p).expect_err("the model must be rejected");
    assert_eq!(e.file, p.display().to_string());
    (dir, p, e)
}

/// The field path and the parts of the message, in order; one line.
fn assert_error(e: &ModelError, path: &str, parts: &[&str]) {
    assert_eq!(e.path, path, "field path of: {e}");
    assert!(
        e.message.starts_with("expected ") || e.message.starts_with("in \""),
        "{e}"
    );
    let mut rest = e.message.as_str();
    for part in parts {
        match rest.find(part) {
            Some(k) => rest = &rest[k + part.len()..],
            None => panic!("{part:?} missing (or out of order) in: {e}"),
        }
    }
    assert!(!e.to_string().contains('\n'), "not one line: {e}");
}

fn gyroflex() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gyroflex"))
}

/// `gyroflex <args>` fails with exactly one stderr line starting
/// `error: <prefix>`; returns that line.
fn assert_cli_fails(args: &[&std::ffi::OsStr], prefix: &str) -> String {
    let out = gyroflex().args(args).output().unwrap();
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line on stderr: {stderr:?}");
    let want = format!("error: {prefix}");
    assert!(
        lines[0].starts_with(&want),
        "{:?} does not start with {want:?}",
        lines[0]
    );
    assert!(out.stdout.is_empty(), "nothing on stdout");
    lines[0].to_string()
}

/// `gyroflex check FILE` (and `simulate`) refuse with `error: FILE: FIELD: `.
fn assert_check_rejects(file: &Path, field: &str) -> String {
    let prefix = format!("{}: {field}: ", file.display());
    let line = assert_cli_fails(&["check".as_ref(), file.as_os_str()], &prefix);
    assert_cli_fails(
        &[
            "simulate".as_ref(),
            "--t-end".as_ref(),
            "0.01".as_ref(),
            file.as_os_str(),
        ],
        &prefix,
    );
    line
}

#[test]
fn the_base_model_and_the_largest_beam_are_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "m.toml", &model("", ""));
    Model::from_file(&p).unwrap();
    let p = write(
        dir.path(),
        "big.toml",
        &model(&beam("arr", MAX_BEAM_ELEMENTS, MAX_MODES), ""),
    );
    let start = Instant::now();
    let out = gyroflex().arg("check").arg(&p).output().unwrap();
    let took = start.elapsed();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // The measured figure is ~0.2 s in release (docs/reliability.md); the
    // bound leaves room for a slow, shared machine.
    assert!(took < Duration::from_secs(20), "check took {took:?}");
}

/// 1e5 elements aborted on an allocation failure, 1e9 panicked, 200 took
/// 17 s in `check` (issue #11, item 1).
#[test]
fn beam_elements_and_modes_are_bounded() {
    for n in [MAX_BEAM_ELEMENTS + 1, 100_000, 1_000_000_000] {
        let (_d, p, e) = error_of(&model(&beam("arr", n, 4), ""));
        assert_error(
            &e,
            "body[1].flex.beam.elements",
            &[
                &format!("expected at most {MAX_BEAM_ELEMENTS} elements"),
                &format!("found {n}"),
            ],
        );
        if n == 100_000 {
            assert_check_rejects(&p, "body[1].flex.beam.elements");
        }
    }
    let (_d, _p, e) = error_of(&model(&beam("arr", 20, MAX_MODES + 1), ""));
    assert_error(
        &e,
        "body[1].flex.beam.modes",
        &[
            &format!("expected at most {MAX_MODES} modes"),
            &format!("found {}", MAX_MODES + 1),
        ],
    );
}

#[test]
fn the_beam_elements_and_modes_of_a_whole_model_are_bounded() {
    // MAX_BEAM_ELEMENTS_TOTAL / MAX_BEAM_ELEMENTS beams at the limit, and one more.
    let n = MAX_BEAM_ELEMENTS_TOTAL / MAX_BEAM_ELEMENTS;
    let beams: String = (0..=n)
        .map(|i| beam(&format!("a{i}"), MAX_BEAM_ELEMENTS, 1))
        .collect();
    let (_d, p, e) = error_of(&model(&beams, ""));
    let field = format!("body[{}].flex.beam.elements", n + 1);
    assert_error(
        &e,
        &field,
        &[
            &format!("expected at most {MAX_BEAM_ELEMENTS_TOTAL} beam elements in all the beams"),
            &format!("found {}", (n + 1) * MAX_BEAM_ELEMENTS),
        ],
    );
    assert_check_rejects(&p, &field);
    let n = MAX_MODES_TOTAL / MAX_MODES;
    let beams: String = (0..=n)
        .map(|i| beam(&format!("a{i}"), 20, MAX_MODES))
        .collect();
    let (_d, _p, e) = error_of(&model(&beams, ""));
    assert_error(
        &e,
        &format!("body[{}].flex", n + 1),
        &[&format!(
            "expected at most {MAX_MODES_TOTAL} modes in all the flexible bodies"
        )],
    );
}

#[test]
fn bodies_devices_speeds_and_names_are_bounded() {
    let rigid = |i: usize, kind: &str| {
        format!(
            "[[body]]\nname = \"b{i}\"\nparent = \"bus\"\nmass = 1.0\ninertia = [1.0, 1.0, 1.0]\n[body.joint]\ntype = \"{kind}\"\n"
        )
    };
    let bodies: String = (0..MAX_BODIES).map(|i| rigid(i, "fixed")).collect();
    let (_d, p, e) = error_of(&model(&bodies, ""));
    assert_error(
        &e,
        "body",
        &[
            &format!("expected at most {MAX_BODIES} bodies"),
            &format!("found {}", MAX_BODIES + 1),
        ],
    );
    assert_check_rejects(&p, "body");
    let devices: String = (0..MAX_DEVICES)
        .map(|i| {
            format!("[[vscmg]]\nname = \"d{i}\"\nbody = \"bus\"\ngimbal_axis = [0.0, 0.0, 1.0]\nspin_axis = [1.0, 0.0, 0.0]\nI_Ws = 0.05\n")
        })
        .collect();
    let (_d, _p, e) = error_of(&model("", &devices));
    assert_error(
        &e,
        "vscmg",
        &[
            &format!("expected at most {MAX_DEVICES} devices"),
            &format!("found {}", MAX_DEVICES + 1),
        ],
    );
    // Free bodies: 6 speeds each.
    let n = MAX_SPEEDS / 6;
    let bodies: String = (0..n).map(|i| rigid(i, "free")).collect();
    let (_d, _p, e) = error_of(&model(&bodies, ""));
    assert_error(
        &e,
        "body",
        &[
            &format!("expected at most {MAX_SPEEDS} speeds u"),
            &format!("found {}", 6 * (n + 1)),
        ],
    );
    let long = "b".repeat(MAX_NAME_CHARS + 1);
    let (_d, _p, e) = error_of(&model(&rigid(0, "fixed").replace("b0", &long), ""));
    assert_error(
        &e,
        "body[1].name",
        &[
            &format!("expected a name of at most {MAX_NAME_CHARS} characters"),
            &format!("found {}", MAX_NAME_CHARS + 1),
        ],
    );
}

#[test]
fn nodal_and_sid_data_are_bounded() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "few.json", &nodal_json(3, 2));
    let p = write(dir.path(), "ok.toml", &model(&nodal_body("few.json"), ""));
    Model::from_file(&p).unwrap();
    write(dir.path(), "modes.json", &nodal_json(3, MAX_MODES + 1));
    let p = write(dir.path(), "m.toml", &model(&nodal_body("modes.json"), ""));
    let e = Model::from_file(&p).unwrap_err();
    assert_error(
        &e,
        "body[1].flex.nodal_file",
        &[
            "modes.json\" at modes: expected at most 64 modes",
            &format!("found {}", MAX_MODES + 1),
        ],
    );
    assert_check_rejects(&p, "body[1].flex.nodal_file");
    write(dir.path(), "nodes.json", &nodal_json(MAX_NODES + 1, 1));
    let p = write(dir.path(), "n.toml", &model(&nodal_body("nodes.json"), ""));
    let e = Model::from_file(&p).unwrap_err();
    assert_error(
        &e,
        "body[1].flex.nodal_file",
        &[&format!("at nodes: expected at most {MAX_NODES} nodes")],
    );
    // Inline nodal data: the same limit at the field of the model file.
    let mut spec = gyroflex::model::load::read_file(&dir.path().join("ok.toml")).unwrap();
    let flex = spec.bodies[1].flex.as_mut().unwrap();
    let nodal = flex.nodal.as_mut().unwrap();
    let mode = nodal.modes[0].clone();
    nodal.modes = vec![mode; MAX_MODES + 1];
    let e = Model::from_spec(&spec).unwrap_err();
    assert_error(
        &e,
        "body[1].flex.nodal.modes",
        &["expected at most 64 modes"],
    );
    // SID data: the modes are the entries of shape_integral.
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let text = std::fs::read_to_string(models.join("data/solar_array_left_sid.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let first = v["shape_integral"][0].clone();
    v["shape_integral"] = serde_json::Value::Array(vec![first; MAX_MODES + 1]);
    let sid: gyroflex::model::schema::SidSpec = serde_json::from_value(v).unwrap();
    let e = gyroflex::model::sid::sid_body("body[1].flex.sid", &sid).unwrap_err();
    assert_error(
        &e,
        "body[1].flex.sid.shape_integral",
        &["expected at most 64 modes", "found 65"],
    );
}

/// A nodal model that reads its data from `target` (a link, a FIFO, …):
/// refused at `body[1].flex.nodal_file`, naming the data file, quickly.
fn assert_data_file_refused(dir: &Path, data: &str, parts: &[&str]) {
    let p = write(dir, "m.toml", &model(&nodal_body(data), ""));
    let start = Instant::now();
    let e = Model::from_file(&p).unwrap_err();
    assert!(
        start.elapsed() < Duration::from_secs(5),
        "{:?}",
        start.elapsed()
    );
    let mut all = vec![data];
    all.extend_from_slice(parts);
    assert_error(&e, "body[1].flex.nodal_file", &all);
    assert_check_rejects(&p, "body[1].flex.nodal_file");
}

/// `/dev/zero` grew to gigabytes, `/dev/urandom` and a FIFO hung (issue
/// #11, item 2).
#[test]
fn data_files_must_be_regular_files_of_bounded_size() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.json")).unwrap();
    assert_data_file_refused(
        d,
        "zero.json",
        &["expected a JSON data file (a regular file), found a character device"],
    );
    std::os::unix::fs::symlink("/dev/urandom", d.join("random.json")).unwrap();
    assert_data_file_refused(d, "random.json", &["found a character device"]);
    let st = Command::new("mkfifo")
        .arg(d.join("fifo.json"))
        .status()
        .unwrap();
    assert!(st.success());
    assert_data_file_refused(d, "fifo.json", &["found a FIFO (named pipe)"]);
    std::fs::create_dir(d.join("dir.json")).unwrap();
    assert_data_file_refused(d, "dir.json", &["found a directory"]);
    // Larger than the limit (a sparse file: nothing is written).
    let big = std::fs::File::create(d.join("big.json")).unwrap();
    big.set_len(MAX_DATA_FILE_BYTES + 1).unwrap();
    assert_data_file_refused(
        d,
        "big.json",
        &[
            &format!("expected a JSON data file of at most {MAX_DATA_FILE_BYTES} bytes"),
            &format!("found {} bytes", MAX_DATA_FILE_BYTES + 1),
        ],
    );
    // Missing: the wording of the other data-file errors.
    assert_data_file_refused(
        d,
        "absent.json",
        &["expected a readable JSON file, found no file"],
    );
}

#[test]
fn a_data_file_read_many_times_counts_each_time() {
    // Each read of this file is under the per-file limit; all of them are not.
    let dir = tempfile::tempdir().unwrap();
    let nodes = 4000;
    let text = nodal_json(nodes, 2);
    write(dir.path(), "d.json", &text);
    let reads = (MAX_DATA_BYTES_TOTAL as usize / text.len()) + 1;
    assert!(reads < 400, "{reads} reads of {} bytes", text.len());
    let bodies: String = (0..reads)
        .map(|i| nodal_body("d.json").replace("\"panel\"", &format!("\"p{i}\"")))
        .collect();
    let p = write(dir.path(), "m.toml", &model(&bodies, ""));
    let e = Model::from_file(&p).unwrap_err();
    assert!(e.path.ends_with(".flex.nodal_file"), "{e}");
    assert!(
        e.message.contains(&format!(
            "expected data files of at most {MAX_DATA_BYTES_TOTAL} bytes in all"
        )),
        "{e}"
    );
}

#[test]
fn model_files_must_be_regular_files_of_bounded_size() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let big = d.join("big.toml");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(MAX_MODEL_FILE_BYTES + 1)
        .unwrap();
    let e = Model::from_file(&big).unwrap_err();
    assert_error(
        &e,
        "",
        &[&format!(
            "expected a model file of at most {MAX_MODEL_FILE_BYTES} bytes"
        )],
    );
    assert_check_rejects(&big, "(root)");
    std::fs::create_dir(d.join("dir.toml")).unwrap();
    let e = Model::from_file(&d.join("dir.toml")).unwrap_err();
    assert_error(
        &e,
        "",
        &["expected a model file (a regular file), found a directory"],
    );
    let st = Command::new("mkfifo")
        .arg(d.join("fifo.toml"))
        .status()
        .unwrap();
    assert!(st.success());
    assert_check_rejects(&d.join("fifo.toml"), "(root)");
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.json")).unwrap();
    assert_check_rejects(&d.join("zero.json"), "(root)");
}

#[test]
fn a_sensor_is_named_once() {
    let text = model(&beam("arr", 4, 2), "").replace(
        "damping_ratio = [0.01]",
        "damping_ratio = [0.01]\nsensors = [\"tip\", \"n2\", \"tip\"]",
    );
    let (_d, p, e) = error_of(&text);
    assert_error(
        &e,
        "body[1].flex.sensors[2]",
        &[
            "expected each sensor node once",
            "found \"tip\" again (first at sensors[0])",
        ],
    );
    assert_check_rejects(&p, "body[1].flex.sensors[2]");
}

/// `Omega0 = 1e300` and `I_Ws = 1e308` gave infinite outputs with exit 0
/// (issue #11, item 8): `check` and `simulate` refuse them, naming the
/// output.
#[test]
fn absurd_finite_values_are_refused_at_the_initial_state() {
    for (from, to, output) in [
        ("Omega0 = 100.0", "Omega0 = 1e300", "system."),
        ("I_Ws = 0.05", "I_Ws = 1e308", "system."),
    ] {
        let text = model("", "").replace(from, to);
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), "m.toml", &text);
        // It builds: the values are finite.
        let m = Model::from_file(&p).unwrap();
        let e = gyroflex::model::validate_runnable(&m, &p.display().to_string()).unwrap_err();
        assert_eq!(e.file, p.display().to_string());
        assert_error(
            &e,
            "",
            &[
                "expected a model that can be evaluated at its initial state",
                "found",
            ],
        );
        let line = assert_check_rejects(&p, "(root)");
        assert!(
            line.contains(output) || line.contains("not finite"),
            "{line}"
        );
    }
}

/// A model whose mass matrix is not positive definite at t = 0 (a body
/// of 1e308 kg on a prismatic hinge: its entries overflow): `simulate`
/// refused it at t = 0, naming no file, while `check` accepted it (issue
/// #11, item 9).
#[test]
fn check_refuses_what_simulate_refuses_at_the_start() {
    let heavy = "[[body]]\nname = \"slider\"\nparent = \"bus\"\nmass = 1e308\ninertia = [1e308, 1e308, 1e308]\n[body.joint]\ntype = \"prismatic\"\naxis = [1.0, 0.0, 0.0]\n";
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "m.toml", &model(heavy, ""));
    Model::from_file(&p).expect("it builds: every value is finite");
    let line = assert_check_rejects(&p, "(root)");
    assert!(
        line.contains("expected a model that can be evaluated at its initial state, found an evaluation error at t = 0: the mass matrix is not positive definite"),
        "{line}"
    );
}

// Input CSVs (`gyroflex simulate --input`, issue #11 item 10).

fn csv_error(text: &str) -> String {
    gyroflex::csv::parse_inputs_of(text, "in.csv").unwrap_err()
}

#[test]
fn a_duplicate_csv_column_is_refused() {
    let e = csv_error("time,cmg.u_s_cmd,cmg.u_g_cmd,cmg.u_s_cmd\n0,1,2,3\n");
    assert_eq!(
        e,
        "in.csv: line 1, column 4 (\"cmg.u_s_cmd\"): expected each column once, found \"cmg.u_s_cmd\" again (first in column 2)"
    );
}

#[test]
fn a_utf8_bom_is_skipped() {
    let t = gyroflex::csv::parse_inputs_of("\u{feff}time,cmg.u_s_cmd\n0,1\n", "in.csv").unwrap();
    assert_eq!(t.names, ["cmg.u_s_cmd"]);
    assert_eq!(t.rows, [(0.0, vec![1.0])]);
}

#[test]
fn csv_errors_name_the_file_line_and_column() {
    let cases = [
        ("", "in.csv: line 1: expected a header"),
        ("# only a comment\n", "in.csv: line 1: expected a header"),
        (
            "# c\nt,a\n",
            "in.csv: line 2, column 1 (\"t\"): expected the first column to be \"time\"",
        ),
        (
            "time,a,\n",
            "in.csv: line 1, column 3 (\"\"): expected an input name, found an empty one",
        ),
        (
            "time,a\n0,1\n1,x\n",
            "in.csv: line 3, column 2 (\"a\"): expected a number, found \"x\"",
        ),
        (
            "time,a\n0,1\n1,inf\n",
            "in.csv: line 3, column 2 (\"a\"): expected a finite number, found inf",
        ),
        (
            "time,a\n0,1\n1,1e400\n",
            "in.csv: line 3, column 2 (\"a\"): expected a finite number",
        ),
        (
            "time,a\n0,1\n\n1,2,3\n",
            "in.csv: line 4: expected 2 values (time and 1 inputs), found 3",
        ),
        (
            "time,a\n1,1\n0.5,2\n",
            "in.csv: line 3, column 1 (\"time\"): expected non-decreasing times, found 0.5 after 1",
        ),
    ];
    for (text, want) in cases {
        let e = csv_error(text);
        assert!(e.starts_with(want), "{text:?}: {e}");
        assert!(!e.contains('\n'));
    }
}

#[test]
fn csv_columns_map_to_the_models_inputs() {
    let m = gyroflex::examples::builtin().unwrap();
    let table = gyroflex::variables::VariableTable::new(&m);
    let t =
        gyroflex::csv::parse_inputs_of("# x\ntime,cmg2.u_s_cmd,cmg1.u_g_cmd\n0,1,2\n", "in.csv")
            .unwrap();
    let vars = t.input_vars(&table).unwrap();
    let name = |v| {
        table
            .variables
            .iter()
            .find(|x| x.var == v)
            .unwrap()
            .name
            .clone()
    };
    assert_eq!(
        vars.iter().map(|&v| name(v)).collect::<Vec<_>>(),
        ["cmg2.u_s_cmd", "cmg1.u_g_cmd"]
    );
    let t =
        gyroflex::csv::parse_inputs_of("# x\ntime,cmg1.u_g_cmd,cmg9.u_s_cmd\n0,1,2\n", "in.csv")
            .unwrap();
    let e = t.input_vars(&table).unwrap_err();
    assert!(
        e.starts_with("in.csv: line 2, column 3 (\"cmg9.u_s_cmd\"): expected the name of one of the model's inputs (cmg1.u_g_cmd, "),
        "{e}"
    );
    assert!(e.ends_with("found \"cmg9.u_s_cmd\""), "{e}");
}

#[test]
fn csv_rows_and_bytes_are_bounded() {
    let mut text = String::from("time,a\n");
    for k in 0..=MAX_INPUT_CSV_ROWS {
        let _ = writeln!(text, "{k},0");
    }
    let e = csv_error(&text);
    assert_eq!(
        e,
        format!(
            "in.csv: line {}: expected at most {MAX_INPUT_CSV_ROWS} rows, found more",
            MAX_INPUT_CSV_ROWS + 2
        )
    );
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.csv");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(MAX_INPUT_CSV_BYTES + 1)
        .unwrap();
    let e = gyroflex::csv::read_inputs(&big).unwrap_err();
    assert!(
        e.starts_with(&format!(
            "{}: expected a CSV file of at most",
            big.display()
        )),
        "{e}"
    );
    // A device is read through the cap.
    let e = gyroflex::csv::read_inputs(Path::new("/dev/zero")).unwrap_err();
    assert!(
        e.starts_with("/dev/zero: expected a CSV file of at most"),
        "{e}"
    );
}

#[test]
fn simulate_refuses_a_duplicate_column_and_reads_a_bom() {
    let dir = tempfile::tempdir().unwrap();
    let inp = write(
        dir.path(),
        "in.csv",
        "time,cmg1.u_s_cmd,cmg1.u_s_cmd\n0.0,0.0,1.0\n",
    );
    let prefix = format!("{}: line 1, column 3", inp.display());
    assert_cli_fails(
        &["simulate".as_ref(), "--input".as_ref(), inp.as_os_str()],
        &prefix,
    );
    let inp = write(
        dir.path(),
        "bom.csv",
        "\u{feff}time,cmg1.u_s_cmd\n0.0,0.5\n",
    );
    let out = gyroflex()
        .args(["simulate", "--t-end", "0.05", "--input"])
        .arg(&inp)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}
