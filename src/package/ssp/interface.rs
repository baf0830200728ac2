//! The interface of an FMU as an SSP component sees it: every
//! `ScalarVariable`'s name, causality and type, read from the
//! `modelDescription.xml` inside a `.fmu` (any FMI 2.0 FMU, not only the
//! ones gyroflex writes, so malformed input is an error, never a panic).

use quick_xml::events::{BytesStart, Event};
use std::io::Read;

/// One variable of an FMU.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Port {
    pub name: String,
    /// FMI 2.0 causality (`input`, `output`, `parameter`, `local`, ...).
    pub causality: String,
    /// The type element: `Real`, `Integer`, `Boolean`, `String` or
    /// `Enumeration` (the SSP connector type `ssc:<kind>`).
    pub kind: String,
}

/// The variables of the FMU whose archive is `fmu` (named `label` in
/// errors).
pub fn read_fmu(fmu: &[u8], label: &str) -> Result<Vec<Port>, String> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(fmu))
        .map_err(|e| format!("{label}: not an FMU (zip archive): {e}"))?;
    let mut file = zip
        .by_name("modelDescription.xml")
        .map_err(|e| format!("{label}: no modelDescription.xml: {e}"))?;
    let mut xml = String::new();
    file.read_to_string(&mut xml)
        .map_err(|e| format!("{label}: modelDescription.xml: {e}"))?;
    from_model_description(&xml, label)
}

/// The variables of a `modelDescription.xml` (the `Real`/`Integer`/...
/// child of each `ScalarVariable` gives its type).
pub fn from_model_description(xml: &str, label: &str) -> Result<Vec<Port>, String> {
    let err = |e: &dyn std::fmt::Display| format!("{label}: modelDescription.xml: {e}");
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut ports: Vec<Port> = Vec::new();
    let mut in_variable = false;
    loop {
        match reader.read_event().map_err(|e| err(&e))? {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                b"ScalarVariable" => {
                    ports.push(Port {
                        name: attribute(&e, "name", label)?
                            .ok_or_else(|| err(&"a ScalarVariable without a name"))?,
                        causality: attribute(&e, "causality", label)?
                            .unwrap_or_else(|| "local".into()),
                        kind: String::new(),
                    });
                    in_variable = true;
                }
                kind @ (b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration")
                    if in_variable =>
                {
                    let p = ports.last_mut().expect("inside a ScalarVariable");
                    p.kind = String::from_utf8_lossy(kind).into_owned();
                }
                _ => {}
            },
            Event::End(e) if e.name().as_ref() == b"ScalarVariable" => in_variable = false,
            Event::Eof => break,
            _ => {}
        }
    }
    if let Some(p) = ports.iter().find(|p| p.kind.is_empty()) {
        return Err(err(&format!("variable \"{}\" has no type element", p.name)));
    }
    Ok(ports)
}

fn attribute(e: &BytesStart, key: &str, label: &str) -> Result<Option<String>, String> {
    let err = |x: &dyn std::fmt::Display| format!("{label}: modelDescription.xml: {x}");
    match e.try_get_attribute(key).map_err(|x| err(&x))? {
        Some(a) => Ok(Some(a.unescape_value().map_err(|x| err(&x))?.into_owned())),
        None => Ok(None),
    }
}
