//! The variable table of every example model, against a snapshot taken
//! before `VariableTable::new` became declarative: names, order (= value
//! references), what each variable reads, causality, unit and description.
//!
//! Regenerate the fixtures (only for an intended change of the table) with
//! `GYROFLEX_BLESS=1 cargo test --release --test variable_table`.

use gyroflex::model::Model;
use gyroflex::variables::VariableTable;
use std::path::PathBuf;

fn fixture(model: &std::path::Path) -> PathBuf {
    let stem = model.file_stem().unwrap().to_str().unwrap();
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/variable_tables")
        .join(format!("{stem}.txt"))
}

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

#[test]
fn every_example_models_table_matches_its_snapshot() {
    let models = gyroflex::examples::example_model_files();
    assert!(models.len() >= 9, "{models:?}");
    let bless = std::env::var_os("GYROFLEX_BLESS").is_some();
    for path in models {
        let model = Model::from_file(&path).unwrap();
        let got = dump(&VariableTable::new(&model));
        let file = fixture(&path);
        if bless {
            std::fs::write(&file, &got).unwrap();
            continue;
        }
        let want = std::fs::read_to_string(&file)
            .unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for (n, (g, w)) in got.lines().zip(want.lines()).enumerate() {
            assert_eq!(g, w, "{}: line {}", path.display(), n + 1);
        }
        assert_eq!(
            got.lines().count(),
            want.lines().count(),
            "{}: number of variables",
            path.display()
        );
    }
}
