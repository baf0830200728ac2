//! `gyroflex linearize`: the labelled state-space model `A, B, C, D` (and
//! the impulse map `E`, the operating point `x0, w0, y0`) about the initial
//! state or a state read from JSON, written as `.json`, `.npz` or `.mat`
//! (docs/analysis.md §3).

use super::matrices::load_state;
use crate::analysis::{export, linearize::linearize_with_inputs};
use crate::model::Model;
use std::path::Path;

/// Operating inputs from a JSON object `{"<input name>": value, …}`.
pub fn load_inputs(path: &Path) -> Result<Vec<(String, f64)>, String> {
    let src = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{src}: cannot read: {e}"))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{src}: not JSON: {e}"))?;
    let obj = v
        .as_object()
        .ok_or_else(|| format!("{src}: expected a JSON object of input names and values"))?;
    obj.iter()
        .map(|(k, v)| {
            v.as_f64()
                .map(|x| (k.clone(), x))
                .ok_or_else(|| format!("{src}: \"{k}\" must be a number"))
        })
        .collect()
}

/// Writes the linear model to `output`; returns a one-line summary.
pub fn run(
    model: &Model,
    state: Option<&Path>,
    inputs: Option<&Path>,
    output: &Path,
) -> Result<String, String> {
    let s = load_state(model, state)?;
    let w = match inputs {
        Some(p) => load_inputs(p)?,
        None => Vec::new(),
    };
    let ss = linearize_with_inputs(model, &s, &w).map_err(|e| match inputs {
        Some(p) if e.contains("is not an input") => format!("{}: {e}", p.display()),
        _ => e,
    })?;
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
