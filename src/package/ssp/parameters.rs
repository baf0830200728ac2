//! Parameter values the package carries (`--parameter
//! element.variable=value`): written as each component's ParameterBinding
//! with an inline `ssv:ParameterSet` (SSP 1.0 parameter values), names
//! relative to the component, so that an importer applies them before
//! initialization (the near-singular start of the slew, a tuned gain).

use super::connections::Component;

/// One parameter value of one component.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    pub element: String,
    pub name: String,
    pub value: f64,
}

/// Parses `element.variable=value`; the variable must be a Real parameter
/// of that element's FMU: an error names the variable and the FMU.
pub fn parse(arg: &str, components: &[&Component]) -> Result<Binding, String> {
    let at = |m: String| format!("--parameter {arg}: {m}");
    let (lhs, value) = arg
        .split_once('=')
        .ok_or_else(|| at("expected element.variable=value".into()))?;
    let (element, name) = lhs
        .trim()
        .split_once('.')
        .ok_or_else(|| at("expected element.variable=value".into()))?;
    let value: f64 = value
        .trim()
        .parse()
        .map_err(|_| at(format!("\"{}\" is not a number", value.trim())))?;
    if !value.is_finite() {
        return Err(at("expected a finite value".into()));
    }
    let comp = components
        .iter()
        .find(|c| c.name == element)
        .ok_or_else(|| {
            let known: Vec<&str> = components.iter().map(|k| k.name.as_str()).collect();
            at(format!(
                "unknown element \"{element}\" (the elements are {})",
                known.join(", ")
            ))
        })?;
    let port = comp.ports.iter().find(|p| p.name == name).ok_or_else(|| {
        at(format!(
            "the {element} FMU ({}) has no variable \"{name}\"",
            comp.label
        ))
    })?;
    if port.causality != "parameter" || port.kind != "Real" {
        return Err(at(format!(
            "\"{name}\" of the {element} FMU ({}) is {} ({}), not a Real parameter",
            comp.label, port.causality, port.kind
        )));
    }
    Ok(Binding {
        element: element.to_string(),
        name: name.to_string(),
        value,
    })
}

/// Parses every `--parameter`; a variable given twice is an error.
pub fn parse_all(args: &[String], components: &[&Component]) -> Result<Vec<Binding>, String> {
    let mut out: Vec<Binding> = Vec::new();
    for a in args {
        let b = parse(a, components)?;
        if out
            .iter()
            .any(|x| x.element == b.element && x.name == b.name)
        {
            return Err(format!(
                "--parameter {a}: {}.{} is given twice",
                b.element, b.name
            ));
        }
        out.push(b);
    }
    Ok(out)
}
