//! The `gyroflex` command line: one module per subcommand.

pub mod build;
pub mod campbell;
pub mod check;
pub mod invariants;
pub mod linearize;
pub mod matrices;
pub mod modes;
pub mod modes_files;
pub mod plot;
pub mod progress;
pub mod simulate;
pub mod ssp;
pub mod variables;

use crate::model::{Model, ModelError};
use std::path::Path;

/// The model at `path`, or the built-in example without one.
pub fn load_model(path: Option<&Path>) -> Result<Model, ModelError> {
    match path {
        Some(p) => Model::from_file(p),
        None => crate::examples::builtin(),
    }
}

/// The model at `path` (or the built-in example), built and evaluated once
/// at its initial state ([`crate::model::validate_runnable`]): what
/// `check` and `simulate` load, so that `check` refuses what `simulate`
/// would refuse at the start. The error is the one line `FILE: FIELD: …`.
pub fn load_runnable_model(path: Option<&Path>) -> Result<Model, String> {
    let model = load_model(path).map_err(|e| e.to_string())?;
    let file = path.map_or_else(
        || crate::examples::BUILTIN_NAME.to_string(),
        |p| p.display().to_string(),
    );
    crate::model::validate_runnable(&model, &file).map_err(|e| e.to_string())?;
    Ok(model)
}

/// Makes the folder of an output file the user names (`-o out/x.fmu`), as
/// a fresh clone has no `out/`.
pub fn make_parent_dir(path: &Path) -> Result<(), String> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => std::fs::create_dir_all(dir)
            .map_err(|e| format!("{}: cannot make the folder: {e}", dir.display())),
        None => Ok(()),
    }
}
