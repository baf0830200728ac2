//! `gyroflex ssp`: an SSP 1.0 package (System Structure and
//! Parameterization) of a closed loop: the plant FMU of a model (as
//! `gyroflex build` packages it), a controller FMU given by the user, and
//! their connections, matched by name or read from a file.
//!
//! The `.ssp` is a zip: `SystemStructure.ssd` ([`ssd::system_structure`],
//! with the parameter values given, [`parameters`]), `resources/plant.fmu`,
//! `resources/controller.fmu`.

pub mod connections;
pub mod interface;
pub mod parameters;
pub mod ssd;

use super::{archive, library, Entry, PackageOptions};
use crate::model::Model;
use connections::{Component, Connection};

/// The element name of the plant in the System.
pub const PLANT: &str = "plant";
/// The element name of the controller in the System.
pub const CONTROLLER: &str = "controller";

/// How the connections are found.
#[derive(Debug, Clone)]
pub enum Connect {
    /// Controller inputs from the plant outputs of the same names, and
    /// controller outputs to the plant inputs of the same names.
    Auto,
    /// A connections file ([`connections::parse`]): its text and its name.
    File { text: String, file: String },
}

/// The two FMUs of the loop.
pub struct LoopFmus<'a> {
    /// The plant FMU's archive and the model it comes from (named in
    /// errors).
    pub plant: &'a [u8],
    pub plant_label: String,
    /// The controller FMU's archive and its path (named in errors).
    pub controller: &'a [u8],
    pub controller_label: String,
}

/// The components and the checked connections of the loop.
pub fn resolve(
    fmus: &LoopFmus,
    connect: &Connect,
) -> Result<(Vec<Component>, Vec<Connection>), String> {
    let plant = Component {
        name: PLANT.into(),
        label: fmus.plant_label.clone(),
        ports: interface::read_fmu(fmus.plant, &fmus.plant_label)?,
    };
    let controller = Component {
        name: CONTROLLER.into(),
        label: fmus.controller_label.clone(),
        ports: interface::read_fmu(fmus.controller, &fmus.controller_label)?,
    };
    let found = match connect {
        Connect::Auto => connections::auto(&plant, &controller)?,
        Connect::File { text, file } => connections::parse(text, file, &[&plant, &controller])?,
    };
    if found.is_empty() {
        return Err("no connections between the plant and the controller".into());
    }
    Ok((vec![plant, controller], found))
}

/// Every file of the `.ssp` of `model`'s closed loop with the controller;
/// `parameters` are `element.variable=value` ([`parameters::parse`]).
pub fn layout(
    model: &Model,
    fmus: &LoopFmus,
    connect: &Connect,
    parameters: &[String],
    stop_time: f64,
) -> Result<Vec<Entry>, String> {
    let (components, found) = resolve(fmus, connect)?;
    let refs: Vec<&Component> = components.iter().collect();
    let bindings = parameters::parse_all(parameters, &refs)?;
    let name = format!("{}_closed_loop", model.name);
    let description = format!(
        "{} with its controller in closed loop (gyroflex ssp)",
        model.name
    );
    let text = ssd::system_structure(&ssd::SystemSpec {
        name: &name,
        system: &model.name,
        description: &description,
        components: &refs,
        connections: &found,
        parameters: &bindings,
        stop_time,
    });
    Ok(vec![
        Entry {
            path: "SystemStructure.ssd".into(),
            bytes: text.into_bytes(),
        },
        Entry {
            path: ssd::source_of(PLANT),
            bytes: fmus.plant.to_vec(),
        },
        Entry {
            path: ssd::source_of(CONTROLLER),
            bytes: fmus.controller.to_vec(),
        },
    ])
}

/// The plant FMU of `model` in memory, as `gyroflex build` writes it;
/// returns it and the library it bundles.
pub fn plant_fmu(
    model: &Model,
    opts: &PackageOptions,
) -> Result<(Vec<u8>, std::path::PathBuf), String> {
    super::check_runnable(model)
        .map_err(|e| e.in_file(&format!("model {}", model.name)).to_string())?;
    let lib = match &opts.library {
        Some(p) => p.clone(),
        None => library::locate()?,
    };
    let bytes = std::fs::read(&lib).map_err(|e| format!("{}: cannot read: {e}", lib.display()))?;
    Ok((archive::zip_bytes(&super::layout(model, &bytes))?, lib))
}
