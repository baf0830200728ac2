//! `SystemStructure.ssd` (SSP 1.0, System Structure Description): one
//! System holding the FMU components, the connectors the connections use
//! (with their kinds and types) and the connections; a DefaultExperiment
//! with the stop time.

use super::connections::{Component, Connection};
use super::interface::Port;
use super::parameters::Binding;
use crate::package::description::xml_double;
use quick_xml::events::{BytesDecl, Event};
use quick_xml::Writer;

/// The SSD namespace of SSP 1.0.
pub const SSD_NAMESPACE: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
/// The namespace of the common types (`ssc:Real`, ...).
pub const SSC_NAMESPACE: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
/// The namespace of parameter values (`ssv:ParameterSet`).
pub const SSV_NAMESPACE: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// The component type of an FMU (an FMI 2.0 FMU, in SSP 1.0).
pub const FMU_TYPE: &str = "application/x-fmu-sharedlibrary";

/// What the description says: the names, the components (each from
/// `resources/<name>.fmu`), the connections and the experiment.
pub struct SystemSpec<'a> {
    pub name: &'a str,
    pub system: &'a str,
    pub description: &'a str,
    pub components: &'a [&'a Component],
    pub connections: &'a [Connection],
    pub parameters: &'a [Binding],
    pub stop_time: f64,
}

/// The source of a component inside the `.ssp`.
pub fn source_of(component: &str) -> String {
    format!("resources/{component}.fmu")
}

type W = Writer<Vec<u8>>;
type XResult = Result<(), quick_xml::Error>;

/// The XML text of the description.
pub fn system_structure(spec: &SystemSpec) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write_document(&mut w, spec).expect("writing XML into memory cannot fail");
    String::from_utf8(w.into_inner()).expect("the writer writes UTF-8") + "\n"
}

fn write_document(w: &mut W, spec: &SystemSpec) -> XResult {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let tool = format!("gyroflex {}", env!("CARGO_PKG_VERSION"));
    w.create_element("ssd:SystemStructureDescription")
        .with_attribute(("xmlns:ssc", SSC_NAMESPACE))
        .with_attribute(("xmlns:ssd", SSD_NAMESPACE))
        .with_attribute(("xmlns:ssv", SSV_NAMESPACE))
        .with_attribute(("version", "1.0"))
        .with_attribute(("name", spec.name))
        .with_attribute(("generationTool", tool.as_str()))
        .write_inner_content(|w| {
            w.create_element("ssd:System")
                .with_attribute(("name", spec.system))
                .with_attribute(("description", spec.description))
                .write_inner_content(|w| write_system(w, spec))?;
            w.create_element("ssd:DefaultExperiment")
                .with_attribute(("startTime", "0"))
                .with_attribute(("stopTime", xml_double(spec.stop_time).as_str()))
                .write_empty()?;
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

fn write_system(w: &mut W, spec: &SystemSpec) -> XResult {
    w.create_element("ssd:Elements").write_inner_content(|w| {
        for c in spec.components {
            let source = source_of(&c.name);
            w.create_element("ssd:Component")
                .with_attribute(("name", c.name.as_str()))
                .with_attribute(("type", FMU_TYPE))
                .with_attribute(("source", source.as_str()))
                .write_inner_content(|w| {
                    write_connectors(w, c, spec.connections)?;
                    write_bindings(w, c, spec.parameters)
                })?;
        }
        Ok::<(), quick_xml::Error>(())
    })?;
    w.create_element("ssd:Connections")
        .write_inner_content(|w| {
            for c in spec.connections {
                w.create_element("ssd:Connection")
                    .with_attribute(("startElement", c.start_element.as_str()))
                    .with_attribute(("startConnector", c.start_connector.as_str()))
                    .with_attribute(("endElement", c.end_element.as_str()))
                    .with_attribute(("endConnector", c.end_connector.as_str()))
                    .write_empty()?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

/// The connectors of `c` that a connection uses, in the FMU's variable
/// order, each with its kind (the causality) and type.
fn write_connectors(w: &mut W, c: &Component, connections: &[Connection]) -> XResult {
    let used = |p: &Port| {
        connections.iter().any(|k| {
            (k.start_element == c.name && k.start_connector == p.name)
                || (k.end_element == c.name && k.end_connector == p.name)
        })
    };
    w.create_element("ssd:Connectors")
        .write_inner_content(|w| {
            for p in c.ports.iter().filter(|p| used(p)) {
                w.create_element("ssd:Connector")
                    .with_attribute(("name", p.name.as_str()))
                    .with_attribute(("kind", p.causality.as_str()))
                    .write_inner_content(|w| write_type(w, p))?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

/// `ssc:Real`, `ssc:Integer`, `ssc:Boolean` or `ssc:String` (an
/// Enumeration connection is refused by `connections::check_one`).
fn write_type(w: &mut W, p: &Port) -> XResult {
    let tag = format!("ssc:{}", p.kind);
    w.create_element(tag.as_str()).write_empty()?;
    Ok(())
}

/// The component's parameter values, if any: one ParameterBinding with an
/// inline ParameterSet (no `source`: the values are in the .ssd), names
/// relative to the component.
fn write_bindings(w: &mut W, c: &Component, parameters: &[Binding]) -> XResult {
    let mine: Vec<&Binding> = parameters.iter().filter(|b| b.element == c.name).collect();
    if mine.is_empty() {
        return Ok(());
    }
    w.create_element("ssd:ParameterBindings")
        .write_inner_content(|w| {
            w.create_element("ssd:ParameterBinding")
                .write_inner_content(|w| {
                    w.create_element("ssd:ParameterValues")
                        .write_inner_content(|w| {
                            w.create_element("ssv:ParameterSet")
                                .with_attribute(("version", "1.0"))
                                .with_attribute(("name", c.name.as_str()))
                                .write_inner_content(|w| write_parameter_set(w, &mine))?;
                            Ok::<(), quick_xml::Error>(())
                        })?;
                    Ok::<(), quick_xml::Error>(())
                })?;
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}

fn write_parameter_set(w: &mut W, bindings: &[&Binding]) -> XResult {
    w.create_element("ssv:Parameters")
        .write_inner_content(|w| {
            for b in bindings {
                w.create_element("ssv:Parameter")
                    .with_attribute(("name", b.name.as_str()))
                    .write_inner_content(|w| {
                        w.create_element("ssv:Real")
                            .with_attribute(("value", xml_double(b.value).as_str()))
                            .write_empty()?;
                        Ok::<(), quick_xml::Error>(())
                    })?;
            }
            Ok::<(), quick_xml::Error>(())
        })?;
    Ok(())
}
