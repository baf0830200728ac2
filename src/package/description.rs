//! `modelDescription.xml`, the canonical `model.json` and the GUID.
//!
//! Everything comes from the [`FmuTable`]: value reference = index in it,
//! `ScalarVariable` index (1-based, used by `ModelStructure`) = value
//! reference + 1.

use crate::fmi_meta::{guid_of_json, LOG_CATEGORIES};
use crate::model::{Model, ModelFile};
use crate::parameters::{
    FmuCausality, FmuKind, FmuTable, FmuVariable, ENUMERATIONS, NO_TORQUE_LIMIT,
};
use crate::system::Inputs;
use crate::variables::read_input;
use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

/// The model specification as the JSON the FMU reads from
/// `resources/model.json`. JSON has no infinity: `serde_json` writes `null`
/// for the default (infinite) servo torque limits; keys whose value is
/// `null` are dropped, so that reading the file back applies the schema's
/// default (`inf` for the limits, `None` for optional lists).
pub fn canonical_json(spec: &ModelFile) -> String {
    let mut v = serde_json::to_value(spec).expect("a model file serialises to JSON");
    drop_nulls(&mut v);
    serde_json::to_string_pretty(&v).expect("a JSON value serialises")
}

fn drop_nulls(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.retain(|_, x| !x.is_null());
            m.values_mut().for_each(drop_nulls);
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(drop_nulls),
        _ => {}
    }
}

/// The GUID: a SHA-256 of the canonical model JSON and the engine version,
/// written as `{8-4-4-4-12}` hexadecimal digits ([`guid_of_json`]). The FMU
/// computes it again from `resources/model.json` in `fmi2Instantiate`.
pub fn guid(spec: &ModelFile) -> String {
    guid_of_json(&canonical_json(spec))
}

/// SI base-unit exponents `(kg, m, s, rad)` of every unit the variables use.
pub fn base_unit(unit: &str) -> Option<[i32; 4]> {
    Some(match unit {
        "1" => [0, 0, 0, 0],
        "s" => [0, 0, 1, 0],
        "1/s" => [0, 0, -1, 0],
        "m" => [0, 1, 0, 0],
        "m/s" => [0, 1, -1, 0],
        "rad" => [0, 0, 0, 1],
        "rad/s" => [0, 0, -1, 1],
        "rad/s2" => [0, 0, -2, 1],
        "kg" => [1, 0, 0, 0],
        "kg.m2" => [1, 2, 0, 0],
        "N" => [1, 1, -2, 0],
        "N.m" => [1, 2, -2, 0],
        "N.s" => [1, 1, -1, 0],
        "N.m.s" => [1, 2, -1, 0],
        "J" => [1, 2, -2, 0],
        "N/m" => [1, 0, -2, 0],
        "N.s/m" => [1, 0, -1, 0],
        "N.m/rad" => [1, 2, -2, -1],
        "N.m.s/rad" => [1, 2, -1, -1],
        "N.m.s2/rad" => [1, 2, 0, -1],
        "N.m2" => [1, 3, -2, 0],
        "kg/m" => [1, -1, 0, 0],
        "kg.m" => [1, 1, 0, 0],
        _ => return None,
    })
}

/// An `xs:double` that reads back to the same `f64`.
pub fn xml_double(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "INF" } else { "-INF" }.into()
    } else if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e15) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// The `start` of a variable: what the FMU returns for it after
/// `fmi2Instantiate` (an input's value is that of [`Inputs::new`]: the
/// initial rate for a rate or speed command, else 0; an Enumeration's is
/// its item's value). `None` for time and the outputs.
fn start_value(spec: &ModelFile, inputs: &Inputs, v: &FmuVariable) -> Option<String> {
    match v.kind {
        FmuKind::Param(k) if k.enumeration().is_some() => Some(format!("{}", k.get(spec) as i32)),
        FmuKind::Param(k) => Some(xml_double(k.get(spec))),
        FmuKind::Str(k) => Some(k.value(spec)),
        FmuKind::Var(var) if v.causality == FmuCausality::Input => Some(xml_double(
            read_input(inputs, var).expect("an input variable"),
        )),
        FmuKind::Var(_) => None,
    }
}

/// `TypeDefinitions`: the Enumeration types of [`ENUMERATIONS`].
fn write_types(w: &mut W) -> XResult {
    w.create_element("TypeDefinitions")
        .write_inner_content(|w| {
            for e in ENUMERATIONS {
                w.create_element("SimpleType")
                    .with_attribute(("name", e.name))
                    .with_attribute(("description", e.description))
                    .write_inner_content(|w| {
                        w.create_element("Enumeration").write_inner_content(|w| {
                            for (name, value, description) in e.items {
                                w.create_element("Item")
                                    .with_attribute(("name", *name))
                                    .with_attribute(("value", value.to_string().as_str()))
                                    .with_attribute(("description", *description))
                                    .write_empty()?;
                            }
                            Ok::<(), quick_xml::Error>(())
                        })?;
                        Ok::<(), quick_xml::Error>(())
                    })?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

type W = Writer<Vec<u8>>;
type XResult = Result<(), quick_xml::Error>;

fn write_units(w: &mut W, table: &FmuTable) -> XResult {
    let mut units: Vec<&str> = Vec::new();
    for v in &table.variables {
        if !v.unit.is_empty() && !units.contains(&v.unit) {
            units.push(v.unit);
        }
    }
    w.create_element("UnitDefinitions")
        .write_inner_content(|w| {
            for u in &units {
                let e = base_unit(u).unwrap_or_else(|| panic!("unit \"{u}\" has no definition"));
                w.create_element("Unit")
                    .with_attribute(("name", *u))
                    .write_inner_content(|w| {
                        let mut el = w.create_element("BaseUnit");
                        for (name, x) in ["kg", "m", "s", "rad"].iter().zip(e) {
                            if x != 0 {
                                el = el.with_attribute((*name, x.to_string().as_str()));
                            }
                        }
                        el.write_empty()?;
                        Ok::<(), quick_xml::Error>(())
                    })?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

fn write_variables(w: &mut W, model: &Model, table: &FmuTable) -> XResult {
    let spec = &model.spec;
    let inputs = Inputs::new(model);
    w.create_element("ModelVariables")
        .write_inner_content(|w| {
            for (vr, v) in table.variables.iter().enumerate() {
                let vr_s = vr.to_string();
                let (causality, variability, initial) = match v.causality {
                    FmuCausality::Independent => ("independent", "continuous", None),
                    FmuCausality::Output => ("output", "continuous", Some("calculated")),
                    FmuCausality::Input => ("input", "continuous", None),
                    FmuCausality::Parameter => match v.kind {
                        FmuKind::Param(k) if k.tunable() => ("parameter", "tunable", Some("exact")),
                        _ => ("parameter", "fixed", Some("exact")),
                    },
                    FmuCausality::Local => ("local", "constant", Some("exact")),
                };
                let mut el = w
                    .create_element("ScalarVariable")
                    .with_attribute(("name", v.name.as_str()))
                    .with_attribute(("valueReference", vr_s.as_str()))
                    .with_attribute(("description", v.description.as_str()))
                    .with_attribute(("causality", causality))
                    .with_attribute(("variability", variability));
                if let Some(i) = initial {
                    el = el.with_attribute(("initial", i));
                }
                el.write_inner_content(|w| write_type_element(w, spec, &inputs, v))?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

/// The `Real`, `Enumeration` or `String` element of a variable.
fn write_type_element(w: &mut W, spec: &ModelFile, inputs: &Inputs, v: &FmuVariable) -> XResult {
    let start = start_value(spec, inputs, v);
    let element = match (v.enumeration(), v.is_real()) {
        (Some(_), _) => "Enumeration",
        (None, true) => "Real",
        (None, false) => "String",
    };
    let mut t = w.create_element(element);
    if let Some(e) = v.enumeration() {
        t = t.with_attribute(("declaredType", e.name));
    }
    if v.is_real() && !v.unit.is_empty() {
        t = t.with_attribute(("unit", v.unit));
    }
    if let Some(s) = &start {
        t = t.with_attribute(("start", s.as_str()));
    }
    // A nominal value (positive) for Real parameters of non-zero size; none
    // for a torque limit that reads as "no limit".
    if let (FmuKind::Param(k), true) = (v.kind, v.is_real()) {
        let x = k.get(spec).abs();
        if x > 0.0 && x.is_finite() && x != NO_TORQUE_LIMIT {
            t = t.with_attribute(("nominal", xml_double(x).as_str()));
        }
    }
    t.write_empty()?;
    Ok(())
}

/// `ModelStructure`. `Outputs`: each output with the inputs it depends on
/// directly (`dependencies`, probed by [`super::feedthrough`]; an empty list
/// for an output that is a function of the state only); without the
/// attribute (may depend on every input) when the probe cannot run.
/// `InitialUnknowns`: no `dependencies` (each may depend on every exact
/// parameter and input, true of a multibody system).
fn write_structure(w: &mut W, model: &Model, table: &FmuTable) -> XResult {
    let outputs: Vec<String> = table.outputs().map(|(i, _)| (i + 1).to_string()).collect();
    let deps = super::feedthrough::output_dependencies(model, table);
    // The indices (value reference + 1) and, one per dependency, its kind:
    // "dependent", the general case of FMI 2.0 (a derivative that may
    // change with the state).
    let list = |k: usize| -> Option<(String, String)> {
        let d = deps.as_ref()?.get(k)?;
        let indices: Vec<String> = d.iter().map(|vr| (vr + 1).to_string()).collect();
        Some((indices.join(" "), vec!["dependent"; d.len()].join(" ")))
    };
    w.create_element("ModelStructure")
        .write_inner_content(|w| {
            w.create_element("Outputs").write_inner_content(|w| {
                for (k, i) in outputs.iter().enumerate() {
                    let e = w
                        .create_element("Unknown")
                        .with_attribute(("index", i.as_str()));
                    match list(k) {
                        Some((d, kinds)) => e
                            .with_attribute(("dependencies", d.as_str()))
                            .with_attribute(("dependenciesKind", kinds.as_str()))
                            .write_empty()?,
                        None => e.write_empty()?,
                    };
                }
                Ok::<(), quick_xml::Error>(())
            })?;
            w.create_element("InitialUnknowns")
                .write_inner_content(|w| {
                    for i in &outputs {
                        w.create_element("Unknown")
                            .with_attribute(("index", i.as_str()))
                            .write_empty()?;
                    }
                    Ok::<(), quick_xml::Error>(())
                })?;
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

/// `modelDescription.xml` of a model.
pub fn model_description(model: &Model) -> String {
    let table = FmuTable::new(model);
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write_description(&mut w, model, &table).expect("writing XML into memory cannot fail");
    let mut s = String::from_utf8(w.into_inner()).expect("the XML is UTF-8");
    s.push('\n');
    s
}

fn write_description(w: &mut W, model: &Model, table: &FmuTable) -> XResult {
    let spec = &model.spec;
    let id = super::model_identifier(model);
    let guid = guid(spec);
    let tool = format!("gyroflex {}", env!("CARGO_PKG_VERSION"));
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let description = if model.description.is_empty() {
        model.name.clone()
    } else {
        model.description.clone()
    };
    w.create_element("fmiModelDescription")
        .with_attribute(("fmiVersion", "2.0"))
        .with_attribute(("modelName", model.name.as_str()))
        .with_attribute(("guid", guid.as_str()))
        .with_attribute(("description", description.as_str()))
        .with_attribute(("generationTool", tool.as_str()))
        .with_attribute(("variableNamingConvention", "structured"))
        .with_attribute(("numberOfEventIndicators", "0"))
        .write_inner_content(|w| {
            w.create_element("CoSimulation")
                .with_attribute(("modelIdentifier", id))
                .with_attribute(("needsExecutionTool", "false"))
                .with_attribute(("canHandleVariableCommunicationStepSize", "true"))
                .with_attribute(("canInterpolateInputs", "true"))
                .with_attribute(("maxOutputDerivativeOrder", "1"))
                .with_attribute(("canRunAsynchronuously", "false"))
                .with_attribute(("canBeInstantiatedOnlyOncePerProcess", "false"))
                .with_attribute(("canNotUseMemoryManagementFunctions", "true"))
                .with_attribute(("canGetAndSetFMUstate", "true"))
                .with_attribute(("canSerializeFMUstate", "true"))
                .with_attribute(("providesDirectionalDerivative", "true"))
                .write_empty()?;
            write_units(w, table)?;
            write_types(w)?;
            w.create_element("LogCategories").write_inner_content(|w| {
                for (name, d) in LOG_CATEGORIES {
                    w.create_element("Category")
                        .with_attribute(("name", name))
                        .with_attribute(("description", d))
                        .write_empty()?;
                }
                Ok::<(), quick_xml::Error>(())
            })?;
            // A tolerance only for the adaptive integrator: RK4 has none
            // (hosts warn that a declared tolerance is ignored).
            let rtol = xml_double(spec.solver.rtol);
            let mut de = w
                .create_element("DefaultExperiment")
                .with_attribute(("startTime", xml_double(spec.simulation.t_start).as_str()))
                .with_attribute(("stopTime", xml_double(spec.simulation.t_end).as_str()));
            if spec.solver.method.is_adaptive() {
                de = de.with_attribute(("tolerance", rtol.as_str()));
            }
            de.with_attribute(("stepSize", xml_double(spec.simulation.dt_out).as_str()))
                .write_empty()?;
            write_variables(w, model, table)?;
            write_structure(w, model, table)?;
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_json_reads_back_to_the_same_model_with_infinite_limits() {
        let m = crate::examples::builtin().unwrap();
        assert!(m.spec.vscmgs[0].servo.gimbal_torque_limit.is_infinite());
        let json = canonical_json(&m.spec);
        let spec =
            crate::model::load::parse_str(&json, crate::model::load::Format::Json, "x").unwrap();
        assert!(spec.vscmgs[0].servo.gimbal_torque_limit.is_infinite());
        assert_eq!(canonical_json(&spec), json);
        assert_eq!(guid(&spec), guid(&m.spec));
    }

    #[test]
    fn xml_doubles_read_back_exactly() {
        for x in [
            0.0,
            1e-10,
            -0.3,
            0.8165408118857462,
            1e300,
            123456.789,
            5e-5,
        ] {
            let s = xml_double(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
        }
        assert_eq!(xml_double(f64::INFINITY), "INF");
    }

    #[test]
    fn guid_changes_with_the_model() {
        let m = crate::examples::builtin().unwrap();
        let mut spec = m.spec.clone();
        spec.vscmgs[0].omega0 += 1.0;
        assert_ne!(guid(&spec), guid(&m.spec));
        let g = guid(&m.spec);
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
    }
}
