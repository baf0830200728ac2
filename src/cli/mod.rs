//! The `gyroflex` command line: one module per subcommand.

pub mod build;
pub mod check;
pub mod invariants;
pub mod linearize;
pub mod matrices;
pub mod modes;
pub mod plot;
pub mod progress;
pub mod simulate;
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
