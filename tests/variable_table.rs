//! The variable table of every example model, against a snapshot taken
//! before `VariableTable::new` became declarative: names, order (= value
//! references), what each variable reads, causality, unit and description.
//!
//! Regenerate the fixtures (only for an intended change of the table) with
//! `GYROFLEX_BLESS=1 cargo test --release --test variable_table`.

use gyroflex::model::schema::{DeviceKind, DriveMode};
use gyroflex::model::{load, Model};
use gyroflex::variables::VariableTable;
use std::path::PathBuf;

/// One line per variable: value reference, name, what it reads, causality,
/// unit, description (tab separated).
fn dump(table: &VariableTable) -> String {
    let mut s = String::new();
    for (vr, v) in table.variables.iter().enumerate() {
        s.push_str(&format!(
            "{vr}\t{}\t{:?}\t{:?}\t{}\t{}\n",
            v.name, v.var, v.causality, v.unit, v.description
        ));
    }
    s
}

/// Compares `table` with the fixture `name`, or writes it when blessing.
fn compare(name: &str, table: &VariableTable) {
    let got = dump(table);
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/variable_tables")
        .join(format!("{name}.txt"));
    if std::env::var_os("GYROFLEX_BLESS").is_some() {
        std::fs::write(&file, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    for (n, (g, w)) in got.lines().zip(want.lines()).enumerate() {
        assert_eq!(g, w, "{name}: line {}", n + 1);
    }
    assert_eq!(
        got.lines().count(),
        want.lines().count(),
        "{name}: number of variables"
    );
}

/// The four devices of `bus_4vscmg` as every kind, and every drive mode,
/// so that each input channel (prescribed wheel included, which no example
/// model has) is in a snapshot.
#[test]
fn every_device_kind_and_drive_mode_matches_its_snapshot() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/bus_4vscmg.toml");
    let kinds = [
        DeviceKind::Vscmg,
        DeviceKind::ReactionWheel,
        DeviceKind::Sgcmg,
        DeviceKind::MomentumWheel,
    ];
    for drive in [DriveMode::Torque, DriveMode::Servo, DriveMode::Prescribed] {
        let mut spec = load::read_file(&path).unwrap();
        for (d, kind) in spec.vscmgs.iter_mut().zip(kinds) {
            d.kind = kind;
            d.drive = drive;
        }
        let model = Model::from_spec(&spec).unwrap();
        let name = format!("bus_4vscmg_kinds_{drive}");
        compare(&name, &VariableTable::new(&model));
    }
}

#[test]
fn every_example_models_table_matches_its_snapshot() {
    let models = gyroflex::examples::example_model_files();
    assert!(models.len() >= 9, "{models:?}");
    for path in models {
        let model = Model::from_file(&path).unwrap();
        let stem = path.file_stem().unwrap().to_str().unwrap();
        compare(stem, &VariableTable::new(&model));
    }
}
