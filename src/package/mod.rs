//! `gyroflex build`: package a model as an FMI 2.0 co-simulation FMU.
//!
//! A pipeline of small stages (after `cargo-fmi`):
//! [`library::locate`] the `gyroflex_fmu` cdylib (building it if needed) →
//! [`layout`] the archive's files (`binaries/linux64/<id>.so`,
//! `resources/model.json`) → [`description::model_description`] writes
//! `modelDescription.xml` → [`documentation::index_html`] →
//! [`archive::write_zip`] with forward-slash paths.

pub mod archive;
pub mod description;
pub mod documentation;
pub mod feedthrough;
pub mod library;
pub mod ssp;
pub mod variable_list;

use crate::model::{Model, ModelError};
use std::path::{Path, PathBuf};

/// Platform folder of the binaries inside the FMU.
pub const PLATFORM: &str = "linux64";

/// Options of one packaging run.
#[derive(Debug, Clone, Default)]
pub struct PackageOptions {
    /// The `libgyroflex_fmu.so` to bundle; found or built when `None`.
    pub library: Option<PathBuf>,
}

/// One file of the archive: its path inside the FMU and its bytes.
#[derive(Debug, Clone)]
pub struct Entry {
    pub path: String,
    pub bytes: Vec<u8>,
}

/// The `modelIdentifier` of a model: its name (validated as an identifier
/// by the model builder).
pub fn model_identifier(model: &Model) -> &str {
    &model.name
}

/// Path of the shared library inside the FMU.
pub fn binary_path(model: &Model) -> String {
    format!("binaries/{PLATFORM}/{}.so", model_identifier(model))
}

/// Lays out every file of the FMU.
pub fn layout(model: &Model, library: &[u8]) -> Vec<Entry> {
    vec![
        Entry {
            path: "modelDescription.xml".into(),
            bytes: description::model_description(model).into_bytes(),
        },
        Entry {
            path: binary_path(model),
            bytes: library.to_vec(),
        },
        Entry {
            path: "resources/model.json".into(),
            bytes: description::canonical_json(&model.spec).into_bytes(),
        },
        Entry {
            path: "documentation/index.html".into(),
            bytes: documentation::index_html(model).into_bytes(),
        },
    ]
}

/// Refuses a model whose chosen formulation cannot run it
/// (`solver.formulation = "recursive"` on a model the recursion does not
/// support): its FMU would fail in `fmi2Instantiate`. The error names the
/// field; the caller adds the file.
pub fn check_runnable(model: &Model) -> Result<(), ModelError> {
    crate::simulation::formulation_for(model)
        .map(|_| ())
        .map_err(|e| ModelError::new("solver.formulation", e.to_string()))
}

/// Builds the FMU of `model` at `out`; returns the library it bundled.
/// Refuses a model [`check_runnable`] refuses (named by its `name`).
pub fn build_fmu(model: &Model, out: &Path, opts: &PackageOptions) -> Result<PathBuf, String> {
    check_runnable(model).map_err(|e| e.in_file(&format!("model {}", model.name)).to_string())?;
    let lib = match &opts.library {
        Some(p) => p.clone(),
        None => library::locate()?,
    };
    let bytes = std::fs::read(&lib).map_err(|e| format!("{}: cannot read: {e}", lib.display()))?;
    let entries = layout(model, &bytes);
    archive::write_zip(out, &entries)?;
    Ok(lib)
}
