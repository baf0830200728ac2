//! `gyroflex invariants`: the precomputed modal invariants (SID form,
//! docs/derivation.md §11) of a beam or nodal body, as a JSON file that a
//! model references with `flex.sid_file`.

use crate::model::flex_build::build_flex;
use crate::model::{load, sid};
use std::path::Path;

/// Writes the SID file of body `body` of the model at `model_path` to
/// `output`; returns a one-line report. The body's own data are used, without
/// the VSCMG masses mounted on its nodes (the model that uses the file adds
/// them again).
pub fn run(model_path: &Path, body: &str, output: &Path) -> Result<String, String> {
    let file = model_path.display().to_string();
    // Data files referenced by the model are inlined by `read_file`.
    let spec = load::read_file(model_path).map_err(|e| e.to_string())?;
    let (i, b) = spec
        .bodies
        .iter()
        .enumerate()
        .find(|(_, b)| b.name == body)
        .ok_or_else(|| {
            let names: Vec<&str> = spec.bodies.iter().map(|b| b.name.as_str()).collect();
            format!(
                "{file}: --body: expected the name of a body ({}), found \"{body}\"",
                names.join(", ")
            )
        })?;
    let f = b.flex.as_ref().ok_or_else(|| {
        format!("{file}: body[{i}].flex: expected a flexible body, found the rigid body \"{body}\"")
    })?;
    let hinge = nalgebra::Vector3::from(b.joint.child_frame.position);
    let fb =
        build_flex(&format!("body[{i}]"), f, &hinge).map_err(|e| e.in_file(&file).to_string())?;
    let data = sid::sid_spec(&fb);
    let text = serde_json::to_string_pretty(&data).expect("finite numbers serialise");
    std::fs::write(output, text + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", output.display()))?;
    let mut msg = format!(
        "wrote {}: invariants of \"{body}\" ({} modes, {} nodes, mass {} kg)",
        output.display(),
        fb.n_modes,
        fb.nodes.len(),
        data.mass
    );
    if fb.geometric_stiffening {
        msg.push_str("; note: the invariants carry no foreshortening, so a body that uses them is linear (no geometric stiffening)");
    }
    Ok(msg)
}
