//! Bad model input is rejected with one line naming the file, the field path
//! and what was expected and found; good models (TOML or JSON) are accepted.

use gyroflex::model::{Model, ModelError};
use std::path::{Path, PathBuf};
use std::process::Command;

/// A valid model: a free base, a revolute arm on it, one VSCMG on the base.
const GOOD: &str = r#"
name = "good"

[[body]]
name = "base"
parent = "ground"
mass = 100.0
inertia = [10.0, 12.0, 14.0]
[body.joint]
type = "free"
q0 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]

[[body]]
name = "arm"
parent = "base"
mass = 5.0
inertia = [0.1, 0.5, 0.5]
[body.joint]
type = "revolute"
axis = [0.0, 0.0, 1.0]
q0 = [0.1]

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
"#;

/// `GOOD` with `from` (which must occur exactly once) replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(GOOD.matches(from).count(), 1, "{from:?} must occur once");
    GOOD.replacen(from, to, 1)
}

fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The library's error for a file, checked to name that file.
fn lib_error(path: &Path) -> ModelError {
    let e = Model::from_file(path).expect_err("the model must be rejected");
    assert_eq!(e.file, path.display().to_string());
    e
}

/// Writes `text` as `name` in a fresh directory and returns the error.
fn error_of(name: &str, text: &str) -> (tempfile::TempDir, PathBuf, ModelError) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, name, text);
    let e = lib_error(&p);
    (dir, p, e)
}

/// Asserts the field path and that the message contains every part, in
/// order ("expected …" first, then what was found).
fn assert_error(e: &ModelError, path: &str, parts: &[&str]) {
    assert_eq!(e.path, path, "field path of: {e}");
    assert!(
        e.message.starts_with("expected "),
        "message does not start with what was expected: {e}"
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

/// Runs `gyroflex <sub> <file>` and asserts a failure with exactly one line
/// on stderr starting with `error: <file>: <field path>:`.
fn assert_cli_rejects(sub: &str, file: &Path, field_path: &str) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .arg(sub)
        .arg(file)
        .output()
        .unwrap();
    assert!(!out.status.success(), "{sub} accepted a bad model");
    assert_ne!(out.status.code(), Some(0));
    let stderr = String::from_utf8(out.stderr).unwrap();
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "expected one line on stderr, found {stderr:?}"
    );
    let prefix = format!("error: {}: {}: ", file.display(), field_path);
    assert!(
        lines[0].starts_with(&prefix),
        "{:?} does not start with {prefix:?}",
        lines[0]
    );
    assert!(out.stdout.is_empty(), "nothing on stdout for a bad model");
    lines[0].to_string()
}

#[test]
fn the_base_model_is_valid() {
    // Every test below breaks exactly one thing of this model.
    let dir = tempfile::tempdir().unwrap();
    let m = Model::from_file(&write(&dir, "good.toml", GOOD)).unwrap();
    assert_eq!((m.bodies.len(), m.nq, m.nu, m.devices.len()), (2, 8, 7, 1));
}

#[test]
fn missing_parent_field() {
    let text = edit("name = \"arm\"\nparent = \"base\"\n", "name = \"arm\"\n");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].parent",
        &["expected a parent body name", "found none"],
    );
    assert_cli_rejects("check", &p, "body[1].parent");
    assert_cli_rejects("simulate", &p, "body[1].parent");
}

#[test]
fn unknown_parent() {
    let text = edit("parent = \"base\"", "parent = \"nowhere\"");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].parent",
        &[
            "expected \"ground\" or one of the bodies [base, arm]",
            "found \"nowhere\"",
        ],
    );
    assert_cli_rejects("check", &p, "body[1].parent");
}

#[test]
fn cycle() {
    // base -> arm -> base: neither reaches the ground.
    let text = edit("parent = \"ground\"", "parent = \"arm\"");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[0].parent",
        &[
            "expected a tree rooted at \"ground\"",
            "found the cycle base -> arm -> base",
        ],
    );
    assert_cli_rejects("check", &p, "body[0].parent");
}

#[test]
fn duplicate_name() {
    let text = edit("name = \"arm\"", "name = \"base\"");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].name",
        &[
            "expected a unique name",
            "found \"base\" already used at body[0].name",
        ],
    );
    // Devices share the namespace of bodies.
    let text = edit("name = \"cmg\"", "name = \"arm\"");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(&e, "vscmg[0].name", &["expected a unique name", "\"arm\""]);
}

#[test]
fn non_unit_axis() {
    let text = edit("\naxis = [0.0, 0.0, 1.0]", "\naxis = [0.0, 0.0, 1.01]");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].joint.axis",
        &[
            "expected a unit vector",
            "found [0, 0, 1.01] with norm 1.01",
        ],
    );
    assert_cli_rejects("check", &p, "body[1].joint.axis");
}

#[test]
fn zero_axis() {
    let text = edit(
        "gimbal_axis = [0.0, 0.0, 1.0]",
        "gimbal_axis = [0.0, 0.0, 0.0]",
    );
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "vscmg[0].gimbal_axis",
        &["expected a unit vector", "found the zero vector"],
    );
}

#[test]
fn spin_axis_not_perpendicular_to_gimbal_axis() {
    let text = edit("spin_axis = [1.0, 0.0, 0.0]", "spin_axis = [0.6, 0.0, 0.8]");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "vscmg[0].spin_axis",
        &[
            "expected a spin axis perpendicular to gimbal_axis",
            "found a cosine of 0.8",
        ],
    );
    assert_cli_rejects("check", &p, "vscmg[0].spin_axis");
}

#[test]
fn negative_mass() {
    let text = edit("mass = 5.0", "mass = -5.0");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].mass",
        &["expected a finite mass > 0", "found -5"],
    );
    // A device's mass may be 0 but not negative.
    let text = edit("mass = 2.0", "mass = -2.0");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "vscmg[0].mass",
        &["expected a finite value >= 0", "found -2"],
    );
}

#[test]
fn inertia_not_positive_definite() {
    // Diagonal fine, but the product Ixy = 20 makes the tensor indefinite.
    let text = edit(
        "inertia = [10.0, 12.0, 14.0]",
        "inertia = [10.0, 12.0, 14.0]\ninertia_products = [20.0, 0.0, 0.0]",
    );
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[0].inertia",
        &[
            "expected a positive definite inertia tensor",
            "found principal moments",
        ],
    );
    assert!(e.message.contains('-'), "a negative moment is shown: {e}");
    assert_cli_rejects("check", &p, "body[0].inertia");
}

#[test]
fn inertia_violating_the_triangle_inequality() {
    let text = edit("inertia = [0.1, 0.5, 0.5]", "inertia = [0.1, 0.5, 0.7]");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].inertia",
        &[
            "expected principal moments satisfying the triangle inequality",
            "found",
        ],
    );
}

#[test]
fn unknown_field() {
    let text = edit("mass = 5.0", "mass = 5.0\ncolour = \"red\"");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].colour",
        &[
            "expected one of the fields",
            "`parent`",
            "found the unknown field `colour`",
        ],
    );
    assert_cli_rejects("check", &p, "body[1].colour");
    // In a nested table too.
    let text = edit("type = \"revolute\"", "type = \"revolute\"\naxes = [1.0]");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].joint.axes",
        &["expected one of the fields", "`axis2`", "`axes`"],
    );
}

#[test]
fn wrong_type() {
    let text = edit("mass = 5.0", "mass = \"heavy\"");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].mass",
        &["expected a number", "found the string \"heavy\""],
    );
    assert_cli_rejects("check", &p, "body[1].mass");
    // Inside an array: the element's index is part of the path.
    let text = edit("q0 = [0.1]", "q0 = [\"x\"]");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(&e, "body[1].joint.q0[0]", &["expected a number", "\"x\""]);
}

#[test]
fn wrong_length_q0_for_the_hinge_kind() {
    let text = edit("q0 = [0.1]", "q0 = [0.1, 0.2]");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].joint.q0",
        &["expected 1 value", "revolute", "found 2 values"],
    );
    let text = edit(
        "q0 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]",
        "q0 = [1.0, 0.0, 0.0, 0.0]",
    );
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[0].joint.q0",
        &[
            "expected 7 values [x, y, z, q0, q1, q2, q3] for a free hinge",
            "found 4 values",
        ],
    );
    assert_cli_rejects("check", &p, "body[0].joint.q0");
}

#[test]
fn non_unit_quaternion() {
    let text = edit(
        "q0 = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0]",
        "q0 = [0.0, 0.0, 0.0, 1.0, 0.1, 0.0, 0.0]",
    );
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[0].joint.q0",
        &[
            "expected a unit quaternion in entries 4..7",
            "found [1, 0.1, 0, 0] with norm",
        ],
    );
    assert_cli_rejects("check", &p, "body[0].joint.q0");
    // A frame's orientation.
    let text = edit(
        "\naxis = [0.0, 0.0, 1.0]",
        "\naxis = [0.0, 0.0, 1.0]\nchild_frame = { orientation = [0.0, 0.0, 0.0, 0.0] }",
    );
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].joint.child_frame.orientation",
        &["expected a unit quaternion", "with norm 0"],
    );
}

#[test]
fn missing_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("absent.toml");
    let e = lib_error(&p);
    assert_error(
        &e,
        "",
        &["expected an existing model file", "found no file"],
    );
    let line = assert_cli_rejects("check", &p, "(root)");
    assert!(line.contains("expected an existing model file"), "{line}");
}

#[test]
fn unknown_extension() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(&dir, "m.yaml", GOOD);
    let e = lib_error(&p);
    assert_error(
        &e,
        "",
        &[
            "expected a file name ending in .toml or .json",
            "found \".yaml\"",
        ],
    );
    assert_cli_rejects("check", &p, "(root)");
    let p = write(&dir, "model", GOOD);
    assert_error(
        &lib_error(&p),
        "",
        &["expected a file name", "found no extension"],
    );
}

#[test]
fn toml_syntax_error_is_one_line() {
    // toml's own message spans several lines with a source snippet.
    let text = edit("q0 = [0.1]", "q0 = [0.1,");
    let (_d, p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "",
        &["expected valid TOML", "found a syntax error", "(line "],
    );
    assert_cli_rejects("check", &p, "(root)");
}

#[test]
fn duplicate_toml_key_names_the_table() {
    let text = edit("mass = 5.0", "mass = 5.0\nmass = 6.0");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].mass",
        &["expected each key once", "found `mass` twice"],
    );
}

#[test]
fn unknown_variant() {
    let text = edit("type = \"revolute\"", "type = \"hinge\"");
    let (_d, _p, e) = error_of("m.toml", &text);
    assert_error(
        &e,
        "body[1].joint.type",
        &["expected one of `fixed`", "found `hinge`"],
    );
}

/// The JSON form of `GOOD` (the same schema: arrays of tables are arrays
/// of objects named `body` and `vscmg`).
fn good_json() -> serde_json::Value {
    let v: toml::Value = toml::from_str(GOOD).unwrap();
    serde_json::to_value(v).unwrap()
}

/// An edit of the JSON model.
type Change = Box<dyn Fn(&mut serde_json::Value)>;

#[test]
fn json_errors_have_the_same_paths_as_toml() {
    let dir = tempfile::tempdir().unwrap();
    let cases: Vec<(&str, Change, &str, &str)> = vec![
        (
            "missing parent",
            Box::new(|v| {
                v["body"][1].as_object_mut().unwrap().remove("parent");
            }),
            "body[1].parent",
            "expected a parent body name",
        ),
        (
            "unknown field",
            Box::new(|v| v["body"][1]["joint"]["colour"] = "red".into()),
            "body[1].joint.colour",
            "found the unknown field `colour`",
        ),
        (
            "wrong type",
            Box::new(|v| v["vscmg"][0]["I_Ws"] = "big".into()),
            "vscmg[0].I_Ws",
            "expected a number, found the string \"big\"",
        ),
        (
            "wrong length",
            Box::new(|v| v["body"][0]["inertia"] = serde_json::json!([1.0, 2.0])),
            "body[0].inertia",
            "expected an array of length 3, found 2 values",
        ),
        (
            "non-unit axis",
            Box::new(|v| v["body"][1]["joint"]["axis"] = serde_json::json!([0.0, 2.0, 0.0])),
            "body[1].joint.axis",
            "expected a unit vector",
        ),
        (
            "unknown parent",
            Box::new(|v| v["body"][1]["parent"] = "nowhere".into()),
            "body[1].parent",
            "found \"nowhere\"",
        ),
    ];
    for (what, change, path, part) in cases {
        let mut v = good_json();
        change(&mut v);
        let p = write(&dir, "m.json", &serde_json::to_string_pretty(&v).unwrap());
        let e = lib_error(&p);
        assert_eq!(e.path, path, "{what}: {e}");
        assert!(e.message.starts_with("expected "), "{what}: {e}");
        assert!(e.message.contains(part), "{what}: {e}");
        assert_cli_rejects("check", &p, path);
    }
    // A JSON syntax error.
    let p = write(&dir, "m.json", "{\"name\": \"t\", \"body\": [");
    let e = lib_error(&p);
    assert!(
        e.message
            .starts_with("expected valid JSON, found a syntax error"),
        "{e}"
    );
    assert_cli_rejects(
        "check",
        &p,
        e.path.as_str().chars().next().map_or("(root)", |_| &e.path),
    );
}

fn example_models() -> Vec<PathBuf> {
    gyroflex::examples::example_model_files()
}

#[test]
fn every_example_model_is_accepted() {
    let models = example_models();
    assert!(models.len() >= 3, "models/ holds {models:?}");
    for p in &models {
        let m = Model::from_file(p).unwrap_or_else(|e| panic!("{e}"));
        assert!(!m.bodies.is_empty(), "{}", p.display());
        // And the CLI agrees.
        let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
            .arg("check")
            .arg(p)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}: {:?}", p.display(), out);
        assert!(out.stderr.is_empty());
    }
}

#[test]
fn json_translation_of_each_toml_model_builds_the_same_model() {
    let dir = tempfile::tempdir().unwrap();
    let tomls: Vec<PathBuf> = example_models()
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    assert!(!tomls.is_empty());
    for p in tomls {
        let text = std::fs::read_to_string(&p).unwrap();
        let v: toml::Value = toml::from_str(&text).unwrap();
        let json = serde_json::to_string_pretty(&v).unwrap();
        let jp = write(&dir, "m.json", &json);
        // Data files the model references relative to itself go along.
        for b in v
            .get("body")
            .and_then(|b| b.as_array())
            .into_iter()
            .flatten()
        {
            for key in ["nodal_file", "sid_file"] {
                if let Some(rel) = b
                    .get("flex")
                    .and_then(|f| f.get(key))
                    .and_then(|r| r.as_str())
                {
                    let to = dir.path().join(rel);
                    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
                    std::fs::copy(p.parent().unwrap().join(rel), to).unwrap();
                }
            }
        }
        let a = Model::from_file(&p).unwrap();
        let b = Model::from_file(&jp).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        let shape = |m: &Model| (m.bodies.len(), m.nq, m.nu, m.devices.len());
        assert_eq!(shape(&a), shape(&b), "{}", p.display());
        for (x, y) in a.bodies.iter().zip(&b.bodies) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.parent, y.parent);
            assert_eq!(x.joint.kind, y.joint.kind);
            assert_eq!(x.mass, y.mass);
            assert_eq!(x.I_C_B, y.I_C_B);
            assert_eq!(x.joint.q0, y.joint.q0);
            assert_eq!(x.joint.u0, y.joint.u0);
        }
        for (x, y) in a.devices.iter().zip(&b.devices) {
            assert_eq!(x.name, y.name);
            assert_eq!(x.body, y.body);
            assert_eq!((x.kind, x.drive), (y.kind, y.drive));
            assert_eq!(x.omega0, y.omega0);
        }
    }
}

/// The first fenced block of `lang` after `heading` in the format document.
fn doc_block(doc: &str, heading: &str, lang: &str) -> String {
    let start = doc.find(heading).expect("heading in docs/model-format.md");
    let open = format!("```{lang}\n");
    let from = start + doc[start..].find(&open).expect("code block") + open.len();
    let len = doc[from..].find("```").expect("closing fence");
    doc[from..from + len].to_string()
}

#[test]
fn documented_example_is_valid_in_both_formats() {
    let doc_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/model-format.md");
    let doc = std::fs::read_to_string(doc_path).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let t = write(
        &dir,
        "ex.toml",
        &doc_block(&doc, "## A complete example", "toml"),
    );
    let j = write(
        &dir,
        "ex.json",
        &doc_block(&doc, "## A complete example", "json"),
    );
    let a = Model::from_file(&t).unwrap_or_else(|e| panic!("{e}"));
    let b = Model::from_file(&j).unwrap_or_else(|e| panic!("{e}"));
    // The numbers stated in the document.
    for m in [&a, &b] {
        assert_eq!((m.bodies.len(), m.nq, m.nu, m.devices.len()), (2, 8, 7, 1));
    }
    // The same specification, whichever format.
    assert_eq!(
        serde_json::to_value(&a.spec).unwrap(),
        serde_json::to_value(&b.spec).unwrap()
    );
    // The inputs the document lists.
    let inputs: Vec<String> = gyroflex::variables::VariableTable::new(&a)
        .inputs()
        .map(|(_, v)| v.name.clone())
        .collect();
    let mut expected = vec![
        "cmg1.gamma_dot_cmd".to_string(),
        "cmg1.Omega_cmd".into(),
        "panel.joint.tau[1]".into(),
    ];
    for k in 1..=3 {
        expected.push(format!("bus.F_ext[{k}]"));
        expected.push(format!("bus.T_ext[{k}]"));
    }
    let (mut got, mut want) = (inputs.clone(), expected);
    got.sort();
    want.sort();
    assert_eq!(got, want);
}

/// A free bus with a flexible panel whose modes come from `nd.json`.
const NODAL_FILE_MODEL: &str = r#"
name = "n"
[[body]]
name = "bus"
parent = "ground"
mass = 10.0
inertia = [1.0, 1.0, 1.0]
[body.joint]
type = "free"
[[body]]
name = "panel"
parent = "bus"
mass = 0.0
inertia = [0.0, 0.0, 0.0]
[body.joint]
type = "fixed"
[body.flex]
nodal_file = "nd.json"
"#;

/// A value of the right type that the nodal data's rules refuse (a
/// negative mass, a repeated node name, a mode that moves the hinge node)
/// is also reported in the data file, at the field in it, not at the
/// inlined copy `body[1].flex.nodal…` that the user never wrote.
#[test]
fn invalid_nodal_file_data_name_the_file_and_the_field_in_it() {
    let data = |mass_b: f64, name_b: &str, phi_root: f64| {
        format!(
            r#"{{"nodes": [{{"name": "a", "position": [0.0, 0.0, 0.0], "mass": 1.0}},
                          {{"name": "{name_b}", "position": [1.0, 0.0, 0.0], "mass": {mass_b:?}}}],
                "modes": [{{"frequency": 1.0, "phi": [[0.0, {phi_root:?}, 0.0], [0.0, 1.0, 0.0]]}}]}}"#
        )
    };
    let cases = [
        (data(-2.0, "b", 0.0), "at nodes[1].mass: expected"),
        (
            data(2.0, "a", 0.0),
            "at nodes[1].name: expected a unique node name",
        ),
        (data(2.0, "b", 0.5), "at modes"),
    ];
    for (json, want) in cases {
        let dir = tempfile::tempdir().unwrap();
        write(&dir, "nd.json", &json);
        let p = write(&dir, "m.toml", NODAL_FILE_MODEL);
        let e = lib_error(&p);
        assert_eq!(e.path, "body[1].flex.nodal_file", "{e}");
        assert!(e.message.contains("nd.json"), "{e}");
        assert!(e.message.contains(want), "{want:?} not in: {e}");
    }
}

/// A bad value inside a nodal data file names the model's field, the data
/// file and the field in it, in the same "expected …, found …" words as the
/// model file (the loader reads nodal and SID files alike).
#[test]
fn bad_value_in_a_nodal_file_names_the_file_and_the_field() {
    let dir = tempfile::tempdir().unwrap();
    write(
        &dir,
        "nd.json",
        r#"{"nodes": [{"name": "a", "position": [0.0, 0.0, 0.0], "mass": "x"}], "modes": []}"#,
    );
    let p = write(&dir, "m.toml", NODAL_FILE_MODEL);
    let e = lib_error(&p);
    assert_eq!(e.path, "body[1].flex.nodal_file", "{e}");
    assert!(e.message.contains("nd.json"), "{e}");
    assert!(
        e.message
            .contains("at nodes[0].mass: expected a number, found the string \"x\""),
        "{e}"
    );
}
