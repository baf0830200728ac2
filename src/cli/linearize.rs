//! `gyroflex linearize`: the labelled state-space model `A, B, C, D` (and
//! the impulse map `E`, the operating point `x0, w0, y0`) about the initial
//! state or a state read from JSON, written as `.json`, `.npz` or `.mat`
//! (docs/analysis.md §3).

use super::matrices::load_state;
use crate::analysis::{export, linearize::linearize};
use crate::model::Model;
use std::path::Path;

/// Writes the linear model to `output`; returns a one-line summary.
pub fn run(model: &Model, state: Option<&Path>, output: &Path) -> Result<String, String> {
    let s = load_state(model, state)?;
    let ss = linearize(model, &s)?;
    export::write_file(output, &model.name, s.t, &ss.labelled())?;
    Ok(format!(
        "{}: A {}x{}, B {}x{}, C {}x{}, D {}x{} at t = {} written (derivative error estimate {:.1e})",
        output.display(),
        ss.a.nrows(),
        ss.a.ncols(),
        ss.b.nrows(),
        ss.b.ncols(),
        ss.c.nrows(),
        ss.c.ncols(),
        ss.d.nrows(),
        ss.d.ncols(),
        s.t,
        ss.error_estimate
    ))
}
