//! The FMU's variables and capabilities as `modelDescription.xml` states
//! them, for `gyroflex variables` and `documentation/index.html`.
//!
//! The list is read back from the XML that
//! [`description::model_description`] writes, so that its causalities,
//! variabilities, units and start values are those the FMU reports by
//! construction, with no second copy of the rules that choose them.

use super::description;
use crate::model::Model;
use quick_xml::events::{BytesStart, Event};
use serde::Serialize;

/// One `ScalarVariable` of `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct VariableRow {
    pub name: String,
    pub value_reference: u64,
    pub causality: String,
    pub variability: String,
    /// `Real`, `String` or `Enumeration`.
    #[serde(rename = "type")]
    pub kind: String,
    pub unit: Option<String>,
    pub start: Option<String>,
    pub description: String,
}

/// What `modelDescription.xml` says: the variables in value-reference
/// order, and the attributes of `CoSimulation` (the capabilities).
#[derive(Debug, Clone, PartialEq)]
pub struct DescribedFmu {
    pub variables: Vec<VariableRow>,
    pub capabilities: Vec<(String, String)>,
}

fn attributes(e: &BytesStart) -> Vec<(String, String)> {
    e.attributes()
        .map(|a| {
            let a = a.expect("the XML gyroflex writes is well formed");
            (
                String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                a.unescape_value()
                    .expect("the XML gyroflex writes is well formed")
                    .into_owned(),
            )
        })
        .collect()
}

fn get(a: &[(String, String)], key: &str) -> Option<String> {
    a.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
}

/// Reads the variables and capabilities from a `modelDescription.xml`.
pub fn parse(xml: &str) -> DescribedFmu {
    let mut r = quick_xml::Reader::from_str(xml);
    let mut d = DescribedFmu {
        variables: Vec::new(),
        capabilities: Vec::new(),
    };
    loop {
        let e = match r
            .read_event()
            .expect("the XML gyroflex writes is well formed")
        {
            Event::Start(e) | Event::Empty(e) => e,
            Event::Eof => break,
            _ => continue,
        };
        let a = attributes(&e);
        match e.name().as_ref() {
            b"CoSimulation" => d.capabilities = a,
            b"ScalarVariable" => d.variables.push(VariableRow {
                name: get(&a, "name").unwrap_or_default(),
                value_reference: get(&a, "valueReference")
                    .and_then(|v| v.parse().ok())
                    .unwrap_or_default(),
                causality: get(&a, "causality").unwrap_or_else(|| "local".into()),
                variability: get(&a, "variability").unwrap_or_else(|| "continuous".into()),
                kind: String::new(),
                unit: None,
                start: None,
                description: get(&a, "description").unwrap_or_default(),
            }),
            kind @ (b"Real" | b"String" | b"Integer" | b"Boolean" | b"Enumeration") => {
                if let Some(v) = d.variables.last_mut() {
                    v.kind = String::from_utf8_lossy(kind).into_owned();
                    v.unit = get(&a, "unit");
                    v.start = get(&a, "start");
                }
            }
            _ => {}
        }
    }
    d
}

/// The variables and capabilities of the FMU of `model`.
pub fn described(model: &Model) -> DescribedFmu {
    parse(&description::model_description(model))
}

/// The variables as an aligned text table (`gyroflex variables`).
pub fn text_table(rows: &[VariableRow]) -> String {
    let head = [
        "name",
        "causality",
        "variability",
        "unit",
        "start",
        "description",
    ];
    let cells: Vec<[String; 6]> = rows
        .iter()
        .map(|v| {
            [
                v.name.clone(),
                v.causality.clone(),
                v.variability.clone(),
                v.unit.clone().unwrap_or_else(|| "-".into()),
                v.start.clone().unwrap_or_else(|| "-".into()),
                v.description.clone(),
            ]
        })
        .collect();
    let mut width = head.map(|h| h.chars().count());
    for c in &cells {
        for (w, s) in width.iter_mut().zip(c) {
            *w = (*w).max(s.chars().count());
        }
    }
    let mut out = String::new();
    let mut line = |c: &[String]| {
        let mut l = String::new();
        for (k, s) in c.iter().enumerate() {
            l.push_str(s);
            if k + 1 < c.len() {
                let pad = width[k] - s.chars().count() + 2;
                l.extend(std::iter::repeat_n(' ', pad));
            }
        }
        out.push_str(l.trim_end());
        out.push('\n');
    };
    line(&head.map(String::from));
    for c in &cells {
        line(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_list_has_every_variable_of_the_fmu_table_in_order() {
        let m = crate::examples::builtin().unwrap();
        let d = described(&m);
        let t = crate::parameters::FmuTable::new(&m);
        assert_eq!(d.variables.len(), t.variables.len());
        for (k, (row, v)) in d.variables.iter().zip(&t.variables).enumerate() {
            assert_eq!(row.name, v.name);
            assert_eq!(row.value_reference, k as u64);
            assert_eq!(row.description, v.description);
        }
        let omega0 = d
            .variables
            .iter()
            .find(|v| v.name == "cmg1.Omega0")
            .unwrap();
        assert_eq!(
            omega0.start.as_deref().map(|s| s.parse::<f64>().unwrap()),
            Some(m.devices[0].omega0)
        );
        assert_eq!(omega0.causality, "parameter");
        assert_eq!(omega0.variability, "fixed");
        assert!(d
            .capabilities
            .contains(&("canGetAndSetFMUstate".into(), "true".into())));
    }

    #[test]
    fn the_text_table_aligns_its_columns() {
        let m = crate::examples::builtin().unwrap();
        let s = text_table(&described(&m).variables);
        let lines: Vec<&str> = s.lines().collect();
        assert!(lines[0].starts_with("name "));
        let col = lines[0].find("causality").unwrap();
        let time = lines.iter().find(|l| l.starts_with("time ")).unwrap();
        assert_eq!(time.find("independent"), Some(col), "{time}");
    }
}
