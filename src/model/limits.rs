//! Limits on every size that a model file, its data files or an input CSV
//! control (docs/model-format.md "Limits"), and the bounded reader of those
//! files. Building a model (the command line's and the FMU's, which build
//! from the same code) and checking it at its initial state stay within
//! about two seconds and a few hundred MB for the largest models these
//! allow (the measured figures are in docs/reliability.md).

use super::error::{err, ModelError};
use super::schema::ModelFile;
use std::io::Read as _;
use std::path::Path;

/// Bytes of a model file (`.toml`, `.json`).
pub const MAX_MODEL_FILE_BYTES: u64 = 4 << 20;
/// Bytes of one data file (`nodal_file`, `sid_file`).
pub const MAX_DATA_FILE_BYTES: u64 = 64 << 20;
/// Bytes of all the data files a model reads, a file counted once per
/// reference.
pub const MAX_DATA_BYTES_TOTAL: u64 = 64 << 20;
/// Bodies (`[[body]]` tables).
pub const MAX_BODIES: usize = 1024;
/// Devices (`[[vscmg]]` tables).
pub const MAX_DEVICES: usize = 256;
/// Characters of a body, device or node name.
pub const MAX_NAME_CHARS: usize = 128;
/// Elements of one beam (`beam.elements`).
pub const MAX_BEAM_ELEMENTS: usize = 64;
/// Elements of all the beams of a model.
pub const MAX_BEAM_ELEMENTS_TOTAL: usize = 512;
/// Modes of one flexible body (`beam.modes`, the `modes` of nodal data,
/// the entries of a SID body's `shape_integral`).
pub const MAX_MODES: usize = 64;
/// Modal coordinates of all the flexible bodies of a model.
pub const MAX_MODES_TOTAL: usize = 512;
/// Nodes of one flexible body given by nodal or SID data.
pub const MAX_NODES: usize = 10_000;
/// Nodes of all the nodal and SID bodies of a model.
pub const MAX_NODES_TOTAL: usize = 10_000;
/// Speeds `u` of the whole system: the hinges' and the modal ones.
pub const MAX_SPEEDS: usize = 800;
/// Bytes of an input CSV (`gyroflex simulate --input`).
pub const MAX_INPUT_CSV_BYTES: u64 = 64 << 20;
/// Data rows of an input CSV.
pub const MAX_INPUT_CSV_ROWS: usize = 1_000_000;

/// `count` items of `what` at `path`, at most `max`.
pub(crate) fn at_most(path: &str, what: &str, count: usize, max: usize) -> Result<(), ModelError> {
    if count > max {
        return Err(err(
            path,
            format!("expected at most {max} {what}, found {count}"),
        ));
    }
    Ok(())
}

/// Number of speeds of a hinge kind (without reading anything else).
fn hinge_speeds(kind: super::JointKind) -> usize {
    super::Joint::dims(kind).1
}

/// The modes a flexible body declares, from its specification alone (a
/// data file not yet inlined counts 0: the loader checks it).
fn declared_modes(f: &super::schema::FlexSpec) -> usize {
    if let Some(b) = &f.beam {
        b.modes
    } else if let Some(n) = &f.nodal {
        n.modes.len()
    } else if let Some(s) = &f.sid {
        s.shape_integral.len()
    } else {
        0
    }
}

/// The nodes a nodal or SID body declares.
fn declared_nodes(f: &super::schema::FlexSpec) -> usize {
    f.nodal.as_ref().map_or(0, |n| n.nodes.len()) + f.sid.as_ref().map_or(0, |s| s.nodes.len())
}

/// The sizes of a whole specification, checked before anything is built:
/// bodies, devices, names, the modes and nodes of each flexible body and
/// of all of them, beam elements, speeds. Cheap: it reads counts only.
pub(crate) fn check_model_sizes(spec: &ModelFile) -> Result<(), ModelError> {
    at_most("body", "bodies", spec.bodies.len(), MAX_BODIES)?;
    at_most("vscmg", "devices", spec.vscmgs.len(), MAX_DEVICES)?;
    let names = spec.bodies.iter().map(|b| &b.name).enumerate();
    for (i, name) in names {
        name_length(&format!("body[{i}].name"), name)?;
    }
    for (i, d) in spec.vscmgs.iter().enumerate() {
        name_length(&format!("vscmg[{i}].name"), &d.name)?;
    }
    let (mut modes, mut nodes, mut elements) = (0, 0, 0);
    let mut speeds = 0;
    for (i, b) in spec.bodies.iter().enumerate() {
        speeds += hinge_speeds(b.joint.kind);
        let Some(f) = &b.flex else { continue };
        let fp = format!("body[{i}].flex");
        if let Some(beam) = &f.beam {
            beam_sizes(&format!("{fp}.beam"), beam.elements, beam.modes)?;
            elements += beam.elements;
            at_most(
                &format!("{fp}.beam.elements"),
                "beam elements in all the beams of the model",
                elements,
                MAX_BEAM_ELEMENTS_TOTAL,
            )?;
        }
        if let Some(n) = &f.nodal {
            flex_sizes(
                &format!("{fp}.nodal"),
                "modes",
                n.modes.len(),
                n.nodes.len(),
            )?;
        }
        if let Some(s) = &f.sid {
            flex_sizes(
                &format!("{fp}.sid"),
                "shape_integral",
                s.shape_integral.len(),
                s.nodes.len(),
            )?;
        }
        modes += declared_modes(f);
        nodes += declared_nodes(f);
        at_most(
            &fp,
            "modes in all the flexible bodies of the model",
            modes,
            MAX_MODES_TOTAL,
        )?;
        at_most(
            &fp,
            "nodes in all the nodal and SID bodies of the model",
            nodes,
            MAX_NODES_TOTAL,
        )?;
        speeds += declared_modes(f);
    }
    at_most(
        "body",
        "speeds u in the model (hinge and modal)",
        speeds,
        MAX_SPEEDS,
    )
}

/// A name of at most [`MAX_NAME_CHARS`] characters.
pub(crate) fn name_length(path: &str, name: &str) -> Result<(), ModelError> {
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(err(
            path,
            format!("expected a name of at most {MAX_NAME_CHARS} characters, found {n}"),
        ));
    }
    Ok(())
}

/// The element and mode counts of a beam at `bp`.
pub(crate) fn beam_sizes(bp: &str, elements: usize, modes: usize) -> Result<(), ModelError> {
    at_most(
        &format!("{bp}.elements"),
        "elements",
        elements,
        MAX_BEAM_ELEMENTS,
    )?;
    at_most(&format!("{bp}.modes"), "modes", modes, MAX_MODES)
}

/// The mode and node counts of nodal or SID data at `path`; `modes_field`
/// names the field whose length is the number of modes (`modes` of nodal
/// data, `shape_integral` of SID data). `path` may be empty (the root of a
/// data file).
pub(crate) fn flex_sizes(
    path: &str,
    modes_field: &str,
    modes: usize,
    nodes: usize,
) -> Result<(), ModelError> {
    let at = |f: &str| {
        if path.is_empty() {
            f.to_string()
        } else {
            format!("{path}.{f}")
        }
    };
    at_most(&at(modes_field), "modes", modes, MAX_MODES)?;
    at_most(&at("nodes"), "nodes", nodes, MAX_NODES)
}

/// Why [`read_regular_file`] refused a file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ReadError {
    NotFound,
    /// Not a regular file: what it is ("a directory", "a FIFO (named pipe)", …).
    NotRegular(&'static str),
    /// Larger than the limit: its length, or `None` when it grew past the
    /// limit while read.
    TooLarge {
        len: Option<u64>,
        max: u64,
    },
    NotUtf8(String),
    Io(String),
}

impl ReadError {
    /// "expected …, found …" for a file that should be `what` ("model
    /// file", "JSON data file", "CSV file").
    pub fn describe(&self, what: &str) -> String {
        match self {
            ReadError::NotFound => {
                format!("expected an existing {what}, found no file at this path")
            }
            ReadError::NotRegular(kind) => {
                format!("expected a {what} (a regular file), found {kind}")
            }
            ReadError::TooLarge { len: Some(n), max } => {
                format!("expected a {what} of at most {max} bytes, found {n} bytes")
            }
            ReadError::TooLarge { len: None, max } => format!(
                "expected a {what} of at most {max} bytes, found more (it grew while it was read)"
            ),
            ReadError::NotUtf8(e) => format!("expected UTF-8 text, found other bytes ({e})"),
            ReadError::Io(e) => {
                format!("expected a readable {what}, found an error reading it ({e})")
            }
        }
    }
}

/// The text of a file of at most `max` bytes. It must be a regular file
/// (not a directory, a device or a FIFO: its metadata are read before it
/// is opened, so that nothing blocks) and is read through a hard cap, so
/// that a file that grows while it is read is still bounded.
pub fn read_regular_file(path: &Path, max: u64) -> Result<String, ReadError> {
    let meta = std::fs::metadata(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ReadError::NotFound,
        _ => ReadError::Io(e.to_string()),
    })?;
    if !meta.is_file() {
        return Err(ReadError::NotRegular(file_kind(&meta)));
    }
    if meta.len() > max {
        return Err(ReadError::TooLarge {
            len: Some(meta.len()),
            max,
        });
    }
    let file = std::fs::File::open(path).map_err(|e| match e.kind() {
        std::io::ErrorKind::NotFound => ReadError::NotFound,
        _ => ReadError::Io(e.to_string()),
    })?;
    read_capped(file, max)
}

/// At most `max` bytes of UTF-8 text from `r`: more is an error.
pub fn read_capped(r: impl std::io::Read, max: u64) -> Result<String, ReadError> {
    let mut bytes = Vec::new();
    r.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| ReadError::Io(e.to_string()))?;
    if bytes.len() as u64 > max {
        return Err(ReadError::TooLarge { len: None, max });
    }
    String::from_utf8(bytes).map_err(|e| ReadError::NotUtf8(e.to_string()))
}

/// What a file that is not a regular file is, in words.
#[cfg(unix)]
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    use std::os::unix::fs::FileTypeExt as _;
    let t = meta.file_type();
    if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO (named pipe)"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else {
        "something other than a regular file"
    }
}

#[cfg(not(unix))]
fn file_kind(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        "a directory"
    } else {
        "something other than a regular file"
    }
}
