//! The system description: the file schema, its validation, and the
//! immutable [`Model`] that every algorithm reads.

pub mod build;
pub mod error;
pub mod flex_build;
pub mod geometric_stiffness;
pub mod limits;
pub mod load;
pub mod prestress;
mod runnable;
pub mod schema;
pub mod sid;
mod words;

pub use build::{
    Body, Channel, Device, HingeDrive, HingeServo, Imbalance, Joint, LoadPoint, LoadSite, Model,
    Profile, ProfilePoint,
};
pub use error::ModelError;
pub use runnable::validate_runnable;
pub use schema::{DeviceKind, DriveMode, ImbalanceModel, JointKind, LoadFrame, Method, ModelFile};

use std::path::Path;

impl Model {
    /// Reads, validates and builds a model file (`.toml` or `.json`).
    pub fn from_file(path: &Path) -> Result<Model, ModelError> {
        // The data files (`nodal_file`, `sid_file`) are inlined by `read_file`.
        let spec = load::read_file(path)?;
        let file = path.display().to_string();
        Model::from_spec(&spec).map_err(|e| e.in_file(&file))
    }

    /// Parses and builds model text; `file` names it in errors.
    pub fn from_str(text: &str, format: load::Format, file: &str) -> Result<Model, ModelError> {
        let spec = load::parse_str(text, format, file)?;
        Model::from_spec(&spec).map_err(|e| e.in_file(file))
    }
}

/// The path and text of a data file `rel` (relative to `dir`) named by the
/// model field `fp`: a regular file of at most
/// [`limits::MAX_DATA_FILE_BYTES`], and of at most `budget` bytes, the
/// bytes left of [`limits::MAX_DATA_BYTES_TOTAL`] (reduced by its length).
fn read_data_file(
    dir: &Path,
    rel: &str,
    fp: &str,
    budget: &mut u64,
) -> Result<(std::path::PathBuf, String), ModelError> {
    let full = dir.join(rel);
    let in_file = |msg: String| ModelError::new(fp, format!("in \"{}\": {msg}", full.display()));
    let max = limits::MAX_DATA_FILE_BYTES.min(*budget);
    let text = limits::read_regular_file(&full, max).map_err(|e| match e {
        limits::ReadError::NotFound => {
            in_file("expected a readable JSON file, found no file at this path".into())
        }
        limits::ReadError::TooLarge { len, .. }
            if max < limits::MAX_DATA_FILE_BYTES
                && len.is_none_or(|n| n <= limits::MAX_DATA_FILE_BYTES) =>
        {
            in_file(format!(
                "expected data files of at most {} bytes in all, found more",
                limits::MAX_DATA_BYTES_TOTAL
            ))
        }
        limits::ReadError::TooLarge { len, .. } => in_file(
            limits::ReadError::TooLarge {
                len,
                max: limits::MAX_DATA_FILE_BYTES,
            }
            .describe("JSON data file"),
        ),
        e => in_file(e.describe("JSON data file")),
    })?;
    *budget -= text.len() as u64;
    Ok((full, text))
}

/// Reads every `flex.nodal_file` and `flex.sid_file` (relative to the
/// model file) into `flex.nodal` and `flex.sid`, so that the specification
/// is self-contained (the FMU's resources hold one file). The files are
/// bounded in size ([`limits`]); SID data are validated here, so that an
/// error names the SID file and the field in it: `body[1].flex.sid_file:
/// in "data/array.json" at inertia: expected …`.
pub fn inline_data_files(spec: &mut ModelFile, model_path: &Path) -> Result<(), ModelError> {
    let mut budget = limits::MAX_DATA_BYTES_TOTAL;
    inline_flex_files(spec, model_path, &mut budget)?;
    let dir = model_path.parent().unwrap_or(Path::new("."));
    build::drive_tables::inline_drive_tables(spec, dir, &mut budget)
}

/// The data file of a field that has an inline form too (`nodal` and
/// `nodal_file`): `None` without a file, an error when both are given.
fn file_instead_of_inline(
    file: &mut Option<String>,
    inline: bool,
    fp: &str,
    what: &str,
) -> Result<Option<String>, ModelError> {
    let Some(rel) = file.take() else {
        return Ok(None);
    };
    if inline {
        let msg = format!("expected either {what} or {what}_file, found both");
        return Err(ModelError::new(fp, msg));
    }
    Ok(Some(rel))
}

/// Reads the data file `rel` of field `fp` and parses it as `T`; the
/// returned closure makes an error "in FILE at PATH: …" of that field.
fn read_data<T: serde::de::DeserializeOwned>(
    dir: &Path,
    rel: &str,
    fp: &str,
    budget: &mut u64,
) -> Result<(T, impl Fn(&str, &str) -> ModelError), ModelError> {
    let (full, text) = read_data_file(dir, rel, fp, budget)?;
    let fp = fp.to_string();
    let in_file = move |at: &str, msg: &str| {
        let at = if at.is_empty() { "(root)" } else { at };
        ModelError::new(&fp, format!("in \"{}\" at {at}: {msg}", full.display()))
    };
    let data = load::parse_json_data(&text).map_err(|(at, msg)| in_file(&at, &msg))?;
    Ok((data, in_file))
}

/// Reads every `flex.nodal_file` into `flex.nodal` and every
/// `flex.sid_file` into `flex.sid`, validating the SID data against the
/// body's hinge (see [`inline_data_files`]).
fn inline_flex_files(
    spec: &mut ModelFile,
    model_path: &Path,
    budget: &mut u64,
) -> Result<(), ModelError> {
    let dir = model_path.parent().unwrap_or(Path::new("."));
    for (i, b) in spec.bodies.iter_mut().enumerate() {
        let hinge = nalgebra::Vector3::from(b.joint.child_frame.position);
        let Some(f) = b.flex.as_mut() else { continue };
        let fp = format!("body[{i}].flex.nodal_file");
        if let Some(rel) =
            file_instead_of_inline(&mut f.nodal_file, f.nodal.is_some(), &fp, "nodal")?
        {
            let (nodal, in_file): (schema::NodalSpec, _) = read_data(dir, &rel, &fp, budget)?;
            // Validated here, as SID data are, so that an error names the
            // file and the field in it rather than the inlined copy.
            let body = flex_build::nodal_body("", &nodal)
                .map_err(|e| in_file(e.path.trim_start_matches('.'), &e.message))?;
            flex_build::constrained_modes(&body, &hinge, "nodes", "modes")
                .map_err(|e| in_file(&e.path, &e.message))?;
            f.nodal = Some(nodal);
        }
        let fp = format!("body[{i}].flex.sid_file");
        if let Some(rel) = file_instead_of_inline(&mut f.sid_file, f.sid.is_some(), &fp, "sid")? {
            let (sid, in_file): (schema::SidSpec, _) = read_data(dir, &rel, &fp, budget)?;
            let body = sid::sid_body("", &sid)
                .map_err(|e| in_file(e.path.trim_start_matches('.'), &e.message))?;
            flex_build::constrained_modes(&body, &hinge, "nodes", "nodes")
                .map_err(|e| in_file(&e.path, &e.message))?;
            f.sid = Some(sid);
        }
    }
    Ok(())
}
