//! `gyroflex build`: package a model as an FMI 2.0 co-simulation FMU.

use crate::model::Model;
use crate::package::{build_fmu, check_runnable, PackageOptions};
use std::path::{Path, PathBuf};

/// The output path: `-o` if given, else `<model name>.fmu` in the current
/// folder.
pub fn output_path(model: &Model, out: Option<&Path>) -> PathBuf {
    match out {
        Some(p) => p.to_path_buf(),
        None => PathBuf::from(format!("{}.fmu", model.name)),
    }
}

/// Packages `model`, read from `file` (named in errors); returns a
/// one-line summary. A model whose chosen formulation cannot run it is
/// refused: `FILE: solver.formulation: …`.
pub fn run(
    model: &Model,
    file: &str,
    out: Option<&Path>,
    library: Option<&Path>,
) -> Result<String, String> {
    check_runnable(model).map_err(|e| e.in_file(file).to_string())?;
    let path = output_path(model, out);
    if path.extension().is_none_or(|e| e != "fmu") {
        return Err(format!(
            "-o {}: expected a file name ending in .fmu",
            path.display()
        ));
    }
    super::make_parent_dir(&path).map_err(|e| format!("-o {e}"))?;
    let opts = PackageOptions {
        library: library.map(Path::to_path_buf),
    };
    let lib = build_fmu(model, &path, &opts)?;
    Ok(format!(
        "wrote {} (modelIdentifier {}, library {})",
        path.display(),
        model.name,
        lib.display()
    ))
}
