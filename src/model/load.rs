//! Reading model files: TOML or JSON by extension, one serde schema.
//!
//! Every error becomes one [`ModelError`]: the field path as written in the
//! file (`body[2].joint.axis`, via `serde_path_to_error`) and a one-line
//! message "expected …, found …". The parsers' own messages (serde's
//! "invalid type: string \"x\", expected f64", toml's multi-line syntax
//! errors, serde_json's "… at line 3 column 5") are rewritten to that form.

use super::error::ModelError;
use super::schema::ModelFile;
use std::path::Path;

/// Text format of a model file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    Toml,
    Json,
}

impl Format {
    pub fn from_path(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "toml" => Some(Format::Toml),
            "json" => Some(Format::Json),
            _ => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Format::Toml => "TOML",
            Format::Json => "JSON",
        }
    }
}

/// A parser's error before rewriting.
struct RawError {
    /// `serde_path_to_error`'s path (`.` for the root, `?` for unknown parts).
    path: String,
    /// The parser's message, possibly multi-line.
    message: String,
    /// 1-based line and column, where the parser knows them.
    position: Option<(usize, usize)>,
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text.as_bytes()[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before
        .iter()
        .rposition(|&b| b == b'\n')
        .map_or(0, |p| p + 1);
    let column = String::from_utf8_lossy(&before[line_start..])
        .chars()
        .count()
        + 1;
    (line, column)
}

/// Parses model text. Errors carry the field path (via
/// `serde_path_to_error`) and an "expected …, found …" message.
pub fn parse_str(text: &str, format: Format, file: &str) -> Result<ModelFile, ModelError> {
    parse_as(text, format, required)
        .map_err(|(path, message)| ModelError::new(path, message).in_file(file))
}

/// Parses a JSON data file referenced by a model (`sid_file`) as `T`, with
/// errors rewritten as for model files: (field path, "expected …, found …").
pub fn parse_json_data<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, (String, String)> {
    parse_as(text, Format::Json, required_data)
}

/// What a required field holds, for "expected …, found none".
type Required = fn(&str, &str) -> String;

/// `required` for data files: the field's name (the format docs describe it).
fn required_data(path: &str, field: &str) -> String {
    match field {
        "name" if path.starts_with("nodes") => "the node's name".into(),
        f => format!("a value for the required field `{f}`"),
    }
}

fn parse_as<T: serde::de::DeserializeOwned>(
    text: &str,
    format: Format,
    required: Required,
) -> Result<T, (String, String)> {
    let result = match format {
        Format::Toml => {
            let de = toml::Deserializer::new(text);
            serde_path_to_error::deserialize(de).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner();
                RawError {
                    path,
                    message: inner.message().to_string(),
                    position: inner.span().map(|s| line_col(text, s.start)),
                }
            })
        }
        Format::Json => {
            let mut de = serde_json::Deserializer::from_str(text);
            serde_path_to_error::deserialize(&mut de).map_err(|e| {
                let path = e.path().to_string();
                let inner = e.into_inner();
                let (line, column) = (inner.line(), inner.column());
                let full = inner.to_string();
                // serde_json appends the position; keep it apart.
                let suffix = format!(" at line {line} column {column}");
                let message = full.strip_suffix(&suffix).unwrap_or(&full).to_string();
                RawError {
                    path,
                    message,
                    position: (line > 0).then_some((line, column)),
                }
            })
        }
    };
    result.map_err(|raw| {
        let (path, message) = rewrite(&raw, format, text, required);
        let message = match raw.position {
            Some((l, c)) => format!("{message} (line {l}, column {c})"),
            None => message,
        };
        (path, message)
    })
}

/// `serde_path_to_error` writes `.` for the root and `?` for a part it could
/// not name (e.g. inside a truncated JSON object): drop those.
fn clean_path(p: &str) -> String {
    let mut parts: Vec<&str> = p.split('.').collect();
    while parts.last().is_some_and(|s| s.is_empty() || *s == "?") {
        parts.pop();
    }
    parts.join(".")
}

fn join(path: &str, field: &str) -> String {
    if path.is_empty() {
        field.to_string()
    } else {
        format!("{path}.{field}")
    }
}

/// The text between the first pair of backticks after `prefix`.
fn ticked<'a>(msg: &'a str, prefix: &str) -> Option<(&'a str, &'a str)> {
    let rest = msg.strip_prefix(prefix)?;
    let rest = rest.strip_prefix('`')?;
    let end = rest.find('`')?;
    Some((&rest[..end], &rest[end + 1..]))
}

/// What a required field holds, for "expected …, found none".
fn required(path: &str, field: &str) -> String {
    let in_vscmg = path.starts_with("vscmg");
    match field {
        "name" if path.is_empty() => "the model name (a string)".into(),
        "name" if in_vscmg => "the device's name".into(),
        "name" => "the body's name".into(),
        "parent" => "a parent body name (another body's name or \"ground\")".into(),
        "mass" => "the body's mass [kg]".into(),
        "inertia" => "the inertia diagonal [Ixx, Iyy, Izz] [kg m^2]".into(),
        "joint" => "the body's hinge (a [body.joint] table)".into(),
        "type" => "the hinge type (fixed, revolute, prismatic, cylindrical, universal, planar, spherical or free)".into(),
        "body" => "the name of the body the device is mounted on".into(),
        "gimbal_axis" => "the unit gimbal axis [x, y, z] in the body frame".into(),
        "spin_axis" => "the unit spin axis [x, y, z] at zero gimbal angle, body frame".into(),
        "I_Ws" => "the rotor spin inertia I_Ws [kg m^2]".into(),
        f => format!("a value for the required field `{f}`"),
    }
}

/// serde's name of an expected type, in the words of the file.
fn expected_words(e: &str) -> String {
    match e.trim() {
        "f64" | "f32" => "a number".into(),
        "u64" | "u32" | "usize" | "i64" | "i32" => "an integer".into(),
        "bool" => "a boolean".into(),
        "a sequence" => "an array".into(),
        "a map" => "a table".into(),
        s if s.starts_with("struct ") => "a table".into(),
        s if s.starts_with("enum ") => "a string naming a variant".into(),
        s => s.to_string(),
    }
}

/// serde's description of a found value, in the words of the file.
fn found_words(f: &str) -> String {
    match f.trim() {
        "map" => "a table".into(),
        "sequence" => "an array".into(),
        "null" | "unit value" => "null".into(),
        s => format!("the {s}"),
    }
}

/// Dotted path of a TOML `duplicate key` error: `table` is toml's table
/// name (`body`, `body.joint`, `document root`); the index of an array of
/// tables is the number of its headers before the error.
fn toml_table_path(table: &str, text: &str, line: Option<usize>) -> String {
    if table == "document root" {
        return String::new();
    }
    let mut parts: Vec<String> = table.split('.').map(str::to_string).collect();
    if let (Some(first), Some(line)) = (parts.first_mut(), line) {
        let header = format!("[[{first}]]");
        let count = text
            .lines()
            .take(line)
            .filter(|l| l.trim_start().starts_with(&header))
            .count();
        if count > 0 {
            *first = format!("{first}[{}]", count - 1);
        }
    }
    parts.join(".")
}

/// Rewrites a parser error as (field path, "expected …, found …").
fn rewrite(raw: &RawError, format: Format, text: &str, required: Required) -> (String, String) {
    let path = clean_path(&raw.path);
    // One line: toml's syntax errors span several.
    let msg = raw
        .message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ");

    if let Some((field, _)) = ticked(&msg, "missing field ") {
        let p = join(&path, field);
        let what = required(&path, field);
        return (p, format!("expected {what}, found none"));
    }
    if let Some((field, rest)) = ticked(&msg, "unknown field ") {
        let p = if path.ends_with(field) {
            path.clone()
        } else {
            join(&path, field)
        };
        let known = rest
            .trim_start_matches(',')
            .trim()
            .strip_prefix("expected ")
            .map(|k| k.strip_prefix("one of ").unwrap_or(k));
        let m = match known {
            Some(k) => format!("expected one of the fields {k}, found the unknown field `{field}`"),
            None => format!("expected no fields here, found the unknown field `{field}`"),
        };
        return (p, m);
    }
    if let Some((field, _)) = ticked(&msg, "duplicate field ") {
        let p = if path.ends_with(field) {
            path.clone()
        } else {
            join(&path, field)
        };
        return (p, format!("expected `{field}` once, found it twice"));
    }
    if let Some((key, rest)) = ticked(&msg, "duplicate key ") {
        let table = rest
            .trim()
            .strip_prefix("in table ")
            .map(|t| t.trim_matches('`'))
            .or_else(|| rest.trim().strip_prefix("in "))
            .unwrap_or("");
        let base = toml_table_path(table, text, raw.position.map(|p| p.0));
        return (
            join(&base, key),
            format!("expected each key once in a table, found `{key}` twice"),
        );
    }
    if let Some((variant, rest)) = ticked(&msg, "unknown variant ") {
        let allowed = rest
            .trim_start_matches(',')
            .trim()
            .strip_prefix("expected ")
            .unwrap_or("another value");
        return (path, format!("expected {allowed}, found `{variant}`"));
    }
    for prefix in ["invalid type: ", "invalid value: "] {
        if let Some(rest) = msg.strip_prefix(prefix) {
            if let Some((found, expected)) = rest.rsplit_once(", expected ") {
                return (
                    path,
                    format!(
                        "expected {}, found {}",
                        expected_words(expected),
                        found_words(found)
                    ),
                );
            }
        }
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        if let Some((n, expected)) = rest.split_once(", expected ") {
            let n = n.trim();
            let values = if n == "1" { "value" } else { "values" };
            return (path, format!("expected {expected}, found {n} {values}"));
        }
    }
    // A syntax error (or a message of the schema's own).
    (
        path,
        format!(
            "expected valid {}, found a syntax error: {msg}",
            format.name()
        ),
    )
}

/// Reads and parses a model file, with the data files it references
/// (`flex.nodal_file`, `flex.sid_file`, relative to it) read and inlined,
/// so that the specification is self-contained.
pub fn read_file(path: &Path) -> Result<ModelFile, ModelError> {
    let file = path.display().to_string();
    let mut spec = read_file_only(path)?;
    // The counts the model file itself gives (bodies, …) bound the data
    // files read; the data's own counts are checked as they are read.
    super::limits::check_model_sizes(&spec).map_err(|e| e.in_file(&file))?;
    super::inline_data_files(&mut spec, path).map_err(|e| e.in_file(&file))?;
    Ok(spec)
}

/// Reads and parses a model file alone (references to data files kept).
fn read_file_only(path: &Path) -> Result<ModelFile, ModelError> {
    let file = path.display().to_string();
    let format = Format::from_path(path).ok_or_else(|| {
        let found = match path.extension() {
            Some(ext) => format!("\".{}\"", ext.to_string_lossy()),
            None => "no extension".to_string(),
        };
        ModelError::new(
            "",
            format!("expected a file name ending in .toml or .json, found {found}"),
        )
        .in_file(&file)
    })?;
    let text = super::limits::read_regular_file(path, super::limits::MAX_MODEL_FILE_BYTES)
        .map_err(|e| ModelError::new("", e.describe("model file")).in_file(&file))?;
    parse_str(&text, format, &file)
}
