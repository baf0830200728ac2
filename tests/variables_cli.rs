//! `gyroflex variables [MODEL] [--json]` lists the FMU's variables in
//! value-reference order with the causality, variability, unit and start
//! the FMU reports; `documentation/index.html` shows the start values, the
//! capabilities, the drive modes and the tree.

use gyroflex::model::Model;
use gyroflex::parameters::{FmuCausality, FmuKind, FmuTable};
use gyroflex::system::Inputs;
use std::path::PathBuf;
use std::process::Command;

fn models() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

fn variables_json(model: &std::path::Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .arg("variables")
        .arg(model)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// Every example model: the JSON list is the FMU table, in order, with the
/// FMI attributes of each causality and the start values of the
/// specification (parameters), the values the FMU holds (inputs) or none
/// (outputs, time).
#[test]
fn the_json_list_is_the_fmu_table_with_its_starts() {
    for p in models() {
        let m = Model::from_file(&p).unwrap();
        let table = FmuTable::new(&m);
        let v = variables_json(&p);
        assert_eq!(v["model"], m.name.as_str());
        let rows = v["variables"].as_array().unwrap();
        assert_eq!(rows.len(), table.variables.len(), "{}", p.display());
        for (k, (row, var)) in rows.iter().zip(&table.variables).enumerate() {
            let what = format!("{}: {}", p.display(), var.name);
            assert_eq!(row["name"], var.name.as_str(), "{what}");
            assert_eq!(row["value_reference"], k as u64, "{what}");
            assert_eq!(row["description"], var.description.as_str(), "{what}");
            let unit = (!var.unit.is_empty()).then_some(var.unit);
            assert_eq!(row["unit"].as_str(), unit, "{what}");
            let start = row["start"].as_str();
            let (causality, variability) = match var.causality {
                FmuCausality::Independent => ("independent", "continuous"),
                FmuCausality::Output => ("output", "continuous"),
                FmuCausality::Input => ("input", "continuous"),
                FmuCausality::Parameter => match var.kind {
                    FmuKind::Param(key) if key.tunable() => ("parameter", "tunable"),
                    _ => ("parameter", "fixed"),
                },
                FmuCausality::Local => ("local", "constant"),
            };
            assert_eq!(row["causality"], causality, "{what}");
            assert_eq!(row["variability"], variability, "{what}");
            match var.kind {
                FmuKind::Param(key) => {
                    let x = key.get(&m.spec);
                    let s = start.unwrap_or_else(|| panic!("{what}: no start"));
                    // An Enumeration's start is its item's value; "no
                    // limit" is declared as the largest double.
                    let kind = if key.enumeration().is_some() {
                        "Enumeration"
                    } else {
                        "Real"
                    };
                    assert_eq!(row["type"], kind, "{what}");
                    let read = s.parse::<f64>().unwrap();
                    let x = if x == f64::INFINITY { f64::MAX } else { x };
                    assert_eq!(read, x, "{what}");
                }
                FmuKind::Str(key) => assert_eq!(start, Some(key.value(&m.spec).as_str())),
                FmuKind::Var(v) if var.causality == FmuCausality::Input => {
                    // What the FMU holds after instantiation.
                    let held = gyroflex::variables::read_input(&Inputs::new(&m), v).unwrap();
                    let s = start.unwrap_or_else(|| panic!("{what}: no start"));
                    assert_eq!(s.parse::<f64>().unwrap(), held, "{what}")
                }
                FmuKind::Var(_) => assert_eq!(start, None, "{what}"),
            }
        }
    }
}

#[test]
fn the_text_table_has_a_header_and_one_line_per_variable() {
    let out = Command::new(env!("CARGO_BIN_EXE_gyroflex"))
        .arg("variables")
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let m = gyroflex::examples::builtin().unwrap();
    let n = FmuTable::new(&m).variables.len();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), n + 1);
    for word in [
        "name",
        "causality",
        "variability",
        "unit",
        "start",
        "description",
    ] {
        assert!(lines[0].contains(word), "{}", lines[0]);
    }
    let omega0 = lines
        .iter()
        .find(|l| l.starts_with("cmg1.Omega0 "))
        .unwrap();
    assert!(
        omega0.contains("parameter") && omega0.contains("rad/s"),
        "{omega0}"
    );
    assert!(
        omega0.contains(&format!(" {} ", m.devices[0].omega0)),
        "{omega0}"
    );
}

#[test]
fn the_documentation_has_starts_capabilities_drive_modes_and_the_tree() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/space_structure_control.toml");
    let m = Model::from_file(&p).unwrap();
    let h = gyroflex::package::documentation::index_html(&m);
    assert!(h.contains("<th>start</th>"), "start column");
    assert!(h.contains("<h2>Capabilities</h2>"));
    assert!(h.contains("<td><code>canGetAndSetFMUstate</code></td><td>true</td>"));
    assert!(h.contains("<td><code>providesDirectionalDerivative</code></td><td>true</td>"));
    assert!(h.contains("<h2>Drive modes</h2>"));
    let d = &m.devices[0];
    assert!(
        h.contains(&format!(
            "<tr><td><code>{}</code></td><td>{}</td>",
            d.name, d.kind
        )),
        "device row"
    );
    assert!(
        h.contains("servo</td><td>gamma_dot_cmd (rate loop)"),
        "servo inputs"
    );
    // The tree as `gyroflex check` draws it.
    let check = gyroflex::cli::check::summary(&m);
    let tree_line = check.lines().find(|l| l.contains("└── ")).unwrap();
    assert!(h.contains(&gyroflex::package::documentation::escape(tree_line)));
    // A parameter's start value in its row.
    let omega0 = format!("{}.Omega0", d.name);
    let row = h
        .lines()
        .find(|l| l.contains(&format!("<code>{omega0}</code>")))
        .unwrap();
    let start = gyroflex::package::description::xml_double(d.omega0);
    assert!(row.contains(&format!("<td>{start}</td>")), "{row}");
}
