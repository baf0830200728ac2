//! The CSV files of table profiles (`drive = { profile = "table", file =
//! "…csv" }`, docs/model-format.md "Hinge drives"), read into the
//! specification's inline `table` rows when the model file is read, so
//! that the specification is self-contained (as the flexible data files).

use super::super::error::{err, ModelError};
use super::super::limits;
use super::super::schema::{DriveSpecs, ModelFile};
use std::path::Path;

/// Reads every table profile's `file` (relative to `dir`) into its
/// `table`, within the data budget (bytes left of
/// [`limits::MAX_DATA_BYTES_TOTAL`]).
pub(crate) fn inline_drive_tables(
    spec: &mut ModelFile,
    dir: &Path,
    budget: &mut u64,
) -> Result<(), ModelError> {
    for (i, b) in spec.bodies.iter_mut().enumerate() {
        let one = matches!(b.joint.drive, Some(DriveSpecs::One(_)));
        let drives = match b.joint.drive.as_mut() {
            None => continue,
            Some(DriveSpecs::One(d)) => std::slice::from_mut(d),
            Some(DriveSpecs::PerSpeed(v)) => v.as_mut_slice(),
        };
        for (k, d) in drives.iter_mut().enumerate() {
            let Some(rel) = d.file.take() else { continue };
            let fp = if one {
                format!("body[{i}].joint.drive.file")
            } else {
                format!("body[{i}].joint.drive[{k}].file")
            };
            if d.table.is_some() {
                return Err(err(fp, "expected either table or file, found both"));
            }
            let full = dir.join(&rel);
            let max = limits::MAX_DATA_FILE_BYTES.min(*budget);
            let text = limits::read_regular_file(&full, max).map_err(|e| {
                err(
                    &fp,
                    format!(
                        "in \"{}\": {}",
                        full.display(),
                        e.describe("CSV table file")
                    ),
                )
            })?;
            *budget -= text.len() as u64;
            let rows = parse_rows(&text)
                .map_err(|m| err(&fp, format!("in \"{}\": {m}", full.display())))?;
            d.table = Some(rows);
        }
    }
    Ok(())
}

/// Rows `t,q` of a CSV text: `#` comments and one header line of names
/// are skipped, every other line is two numbers.
fn parse_rows(text: &str) -> Result<Vec<[f64; 2]>, String> {
    let mut rows = Vec::new();
    let mut header_seen = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let nums: Result<Vec<f64>, _> = cells.iter().map(|c| c.parse::<f64>()).collect();
        match nums {
            Ok(v) if v.len() == 2 => rows.push([v[0], v[1]]),
            Err(_) if !header_seen && rows.is_empty() => header_seen = true,
            _ => {
                return Err(format!(
                    "line {}: expected two numbers t,q, found \"{line}\"",
                    n + 1
                ))
            }
        }
    }
    Ok(rows)
}
