//! `gyroflex invariants`: the precomputed modal invariants (SID form,
//! docs/derivation.md §11) of a beam or nodal body, as a JSON file that a
//! model references with `flex.sid_file`.

use crate::model::schema::StiffnessLayout;
use crate::model::{load, sid};
use std::path::Path;

/// Writes the SID file of body `body` of the model at `model_path` to
/// `output`; returns a one-line report. The body's own data are used, without
/// the VSCMG masses mounted on its nodes (the model that uses the file adds
/// them again); with `include_mounted` its modes are those of the beam
/// loaded by them (docs/beam.md (B.19)). The geometric stiffness is
/// written in gyroflex's layout.
pub fn run(model_path: &Path, body: &str, output: &Path) -> Result<String, String> {
    run_in(model_path, body, output, StiffnessLayout::Gyroflex)
}

/// [`run`] with the geometric stiffness in `layout` (SID's: `Ct1`, `Cr1`,
/// `Oe1`, docs/derivation.md (10.31)–(10.32)).
pub fn run_in(
    model_path: &Path,
    body: &str,
    output: &Path,
    layout: StiffnessLayout,
) -> Result<String, String> {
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
    if b.flex.is_none() {
        return Err(format!(
            "{file}: body[{i}].flex: expected a flexible body, found the rigid body \"{body}\""
        ));
    }
    // As the model builds it (with `include_mounted`, the loaded modes).
    let fb = crate::model::build::flexible_parts(&spec)
        .map_err(|e| e.in_file(&file).to_string())?
        .swap_remove(i)
        .expect("a flexible body has flexible data");
    let data = sid::sid_spec_in(&fb, layout);
    let value = serde_json::to_value(&data).expect("finite numbers serialise");
    let text = pretty(&value, 0);
    std::fs::write(output, text + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", output.display()))?;
    let mut msg = format!(
        "wrote {}: invariants of \"{body}\" ({} modes, {} nodes, mass {} kg)",
        output.display(),
        fb.n_modes,
        fb.nodes.len(),
        data.mass
    );
    if data.geometric_stiffness.is_some() {
        msg.push_str(match layout {
            StiffnessLayout::Gyroflex => "; with its geometric stiffness per unit load (12 load cases), so a body that uses them is stiffened as this one",
            StiffnessLayout::Sid => "; with its geometric stiffness per unit load in SID's layout (Ct1, Cr1, Oe1), so a body that uses them is stiffened as this one",
        });
    }
    if data.ksigma.is_some() {
        msg.push_str("; with its pre-stress (ksigma)");
    }
    Ok(msg)
}

/// Depth of nested arrays of numbers (`None` if anything else is inside).
fn numeric_depth(v: &serde_json::Value) -> Option<usize> {
    match v {
        serde_json::Value::Number(_) => Some(0),
        serde_json::Value::Array(a) => a
            .iter()
            .map(numeric_depth)
            .try_fold(0, |d, x| x.map(|x| d.max(x)))
            .map(|d| d + 1),
        _ => None,
    }
}

/// Field order of `SidSpec` and `SidNodeSpec` in the written file.
const ORDER: [&str; 28] = [
    "mass",
    "first_moment",
    "inertia",
    "rotary_inertia",
    "shape_integral",
    "position_shape_integral",
    "shape_product_integral",
    "rotary_shape_integral",
    "rotary_shape_product_integral",
    "modal_stiffness",
    "frequencies",
    "geometric_stiffness",
    "layout",
    "translation",
    "linear",
    "Ct1",
    "Cr1",
    "Oe1",
    "ksigma",
    "m0",
    "m1",
    "foreshortening_axis",
    "nodes",
    "name",
    "position",
    "phi",
    "psi",
    "foreshortening",
];

/// Pretty JSON with vectors and 3×3 matrices on one line each, so that a
/// SID file reads like its tables (the numbers are serde_json's, exact).
fn pretty(v: &serde_json::Value, indent: usize) -> String {
    let pad = "  ".repeat(indent + 1);
    let end = "  ".repeat(indent);
    match v {
        serde_json::Value::Object(m) => {
            // The schema's order (serde_json's map is sorted by name).
            let rank = |k: &str| ORDER.iter().position(|o| *o == k).unwrap_or(ORDER.len());
            let mut keys: Vec<(&String, &serde_json::Value)> = m.iter().collect();
            keys.sort_by_key(|(k, _)| rank(k));
            let items: Vec<String> = keys
                .into_iter()
                .map(|(k, x)| {
                    format!(
                        "{pad}{}: {}",
                        serde_json::Value::from(k.as_str()),
                        pretty(x, indent + 1)
                    )
                })
                .collect();
            format!("{{\n{}\n{end}}}", items.join(",\n"))
        }
        serde_json::Value::Array(a) if a.is_empty() || numeric_depth(v).is_some_and(|d| d <= 2) => {
            let items: Vec<String> = a.iter().map(|x| pretty(x, indent + 1)).collect();
            format!("[{}]", items.join(", "))
        }
        serde_json::Value::Array(a) => {
            let items: Vec<String> = a
                .iter()
                .map(|x| format!("{pad}{}", pretty(x, indent + 1)))
                .collect();
            format!("[\n{}\n{end}]", items.join(",\n"))
        }
        x => x.to_string(),
    }
}
