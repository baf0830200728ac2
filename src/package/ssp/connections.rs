//! The connections of the closed loop: plant outputs to controller inputs
//! and controller outputs to plant inputs, matched by name (`auto`) or
//! listed in a file, each checked against both FMUs' interfaces.

use super::interface::Port;

/// One SSP component: its element name, the FMU it is (named in errors)
/// and that FMU's variables.
#[derive(Debug, Clone)]
pub struct Component {
    pub name: String,
    pub label: String,
    pub ports: Vec<Port>,
}

impl Component {
    fn port(&self, name: &str) -> Option<&Port> {
        self.ports.iter().find(|p| p.name == name)
    }
}

/// `startElement.startConnector → endElement.endConnector` (an output to an
/// input).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    pub start_element: String,
    pub start_connector: String,
    pub end_element: String,
    pub end_connector: String,
}

/// Every input of `controller` from the `plant` output of the same name,
/// and every output of `controller` to the `plant` input of the same name.
/// A controller variable without its plant counterpart is an error naming
/// both.
pub fn auto(plant: &Component, controller: &Component) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    for p in controller.ports.iter() {
        let (from, to, verb, want) = match p.causality.as_str() {
            "input" => (plant, controller, "reads the input", "output"),
            "output" => (controller, plant, "writes the output", "input"),
            _ => continue,
        };
        if plant.port(&p.name).is_none_or(|q| q.causality != want) {
            return Err(format!(
                "the {} FMU ({}) {verb} \"{}\", but the {} FMU ({}) has no {want} of that name",
                controller.name, controller.label, p.name, plant.name, plant.label
            ));
        }
        out.push(Connection {
            start_element: from.name.clone(),
            start_connector: p.name.clone(),
            end_element: to.name.clone(),
            end_connector: p.name.clone(),
        });
    }
    check(&out, &[plant, controller])?;
    Ok(out)
}

/// Parses a connections file: one `element.variable -> element.variable`
/// per line (the element is the text before the first `.`), `#` comments
/// and blank lines ignored; each connection checked by [`check`]. Errors
/// start with `file:line:`.
pub fn parse(text: &str, file: &str, components: &[&Component]) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let at = |m: String| format!("{file}:{}: {m}", i + 1);
        let (a, b) = line.split_once("->").ok_or_else(|| {
            at(format!(
                "expected `element.variable -> element.variable`, got \"{line}\""
            ))
        })?;
        let end = |s: &str| -> Result<(String, String), String> {
            let s = s.trim();
            s.split_once('.')
                .map(|(e, v)| (e.to_string(), v.to_string()))
                .ok_or_else(|| at(format!("\"{s}\": expected element.variable")))
        };
        let (start_element, start_connector) = end(a)?;
        let (end_element, end_connector) = end(b)?;
        let c = Connection {
            start_element,
            start_connector,
            end_element,
            end_connector,
        };
        check_one(&c, components).map_err(at)?;
        out.push(c);
    }
    check(&out, components).map_err(|e| format!("{file}: {e}"))?;
    Ok(out)
}

/// Every connection valid ([`check_one`]) and no input fed twice.
pub fn check(connections: &[Connection], components: &[&Component]) -> Result<(), String> {
    for (k, c) in connections.iter().enumerate() {
        check_one(c, components)?;
        if let Some(d) = connections[..k]
            .iter()
            .find(|d| d.end_element == c.end_element && d.end_connector == c.end_connector)
        {
            return Err(format!(
                "the input {}.{} is connected twice (from {}.{} and {}.{})",
                c.end_element,
                c.end_connector,
                d.start_element,
                d.start_connector,
                c.start_element,
                c.start_connector
            ));
        }
    }
    Ok(())
}

/// The start is an output and the end an input of two different known
/// components, of the same type: the error names the variable and the FMU.
pub fn check_one(c: &Connection, components: &[&Component]) -> Result<(), String> {
    let find = |element: &str, name: &str, want: &str| -> Result<Port, String> {
        let comp = components
            .iter()
            .find(|k| k.name == element)
            .ok_or_else(|| {
                let known: Vec<&str> = components.iter().map(|k| k.name.as_str()).collect();
                format!(
                    "unknown element \"{element}\" (the elements are {})",
                    known.join(", ")
                )
            })?;
        let p = comp.port(name).ok_or_else(|| {
            format!(
                "the {element} FMU ({}) has no variable \"{name}\"",
                comp.label
            )
        })?;
        if p.causality != want {
            return Err(format!(
                "\"{name}\" of the {element} FMU ({}) is {}, not an {want}",
                comp.label, p.causality
            ));
        }
        Ok(p.clone())
    };
    let s = find(&c.start_element, &c.start_connector, "output")?;
    let e = find(&c.end_element, &c.end_connector, "input")?;
    if c.start_element == c.end_element {
        return Err(format!(
            "{}.{} -> {}.{} connects an FMU to itself",
            c.start_element, c.start_connector, c.end_element, c.end_connector
        ));
    }
    if s.kind == "Enumeration" {
        return Err(format!(
            "{}.{} -> {}.{}: Enumeration connections are not supported (the .ssd would need the enumeration's items)",
            c.start_element, c.start_connector, c.end_element, c.end_connector
        ));
    }
    if s.kind != e.kind {
        return Err(format!(
            "{}.{} ({}) -> {}.{} ({}): the types differ",
            c.start_element, c.start_connector, s.kind, c.end_element, c.end_connector, e.kind
        ));
    }
    Ok(())
}
