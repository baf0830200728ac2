//! `gyroflex variables`: every variable of the model's FMU, with name,
//! causality, variability, unit, start value and description, as
//! `modelDescription.xml` states them ([`crate::package::variable_list`]).

use crate::model::Model;
use crate::package::variable_list::{described, text_table};

/// The text `gyroflex variables` prints: an aligned table, or with `json`
/// `{"model": NAME, "variables": [{name, value_reference, causality,
/// variability, type, unit, start, description}, …]}` (`unit` and `start`
/// are `null` where the XML has none; starts are the XML's text, so that
/// `INF` and string constants stay exact).
pub fn run(model: &Model, json: bool) -> String {
    let rows = described(model).variables;
    if json {
        let v = serde_json::json!({ "model": model.name, "variables": rows });
        let mut s = serde_json::to_string_pretty(&v).expect("a JSON value serialises");
        s.push('\n');
        s
    } else {
        text_table(&rows)
    }
}
