//! `gyroflex matrices`: the labelled global matrices of eq. (6.4) at the
//! initial state or at a state read from JSON, written as `.json`, `.npz`
//! or `.mat` (docs/analysis.md §1).

use crate::analysis::{export, labelled_matrices, state_from_json};
use crate::model::Model;
use crate::system::State;
use std::path::Path;

/// The state to analyse: `state` (a JSON file, see
/// [`crate::analysis::state_from_json`]) or the model's initial state.
pub fn load_state(model: &Model, state: Option<&Path>) -> Result<State, String> {
    match state {
        None => Ok(State::initial(model)),
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
            state_from_json(model, &text, &p.display().to_string())
        }
    }
}

/// Writes the matrices to `output`; returns a one-line summary.
pub fn run(model: &Model, state: Option<&Path>, output: &Path) -> Result<String, String> {
    let s = load_state(model, state)?;
    let mats = labelled_matrices(model, &s.x)?;
    export::write_file(output, &model.name, s.t, &mats)?;
    Ok(format!(
        "{}: {} matrices of {} speeds and {} devices at t = {} written",
        output.display(),
        mats.len(),
        model.nu,
        model.devices.len(),
        s.t
    ))
}
