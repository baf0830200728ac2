//! What the packager (`gyroflex build`) and the FMU runtime (`gyroflex-fmu`)
//! must agree on without depending on each other: the GUID of the model
//! JSON in `resources/model.json`, and the FMU's log categories.
//!
//! The packager writes both into `modelDescription.xml`; `fmi2Instantiate`
//! hashes the JSON again and compares, and `fmi2SetDebugLogging` accepts
//! the categories.

use sha2::{Digest, Sha256};

/// The GUID of model JSON text: a SHA-256 of the engine version and the
/// text, written as `{8-4-4-4-12}` hexadecimal digits.
pub fn guid_of_json(json: &str) -> String {
    let mut h = Sha256::new();
    h.update(b"gyroflex ");
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(b"\n");
    h.update(json.as_bytes());
    let d = h.finalize();
    let hex: String = d[..16].iter().map(|b| format!("{b:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// Log categories of the FMU (`fmi2SetDebugLogging`): name and description.
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logStatusError",
        "Errors: misuse of the API, bad values, failed steps",
    ),
    ("logStatusWarning", "Warnings"),
    ("logStatusDiscard", "Steps the solver could not complete"),
    ("logAll", "Every call (debug)"),
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_has_the_braced_8_4_4_4_12_form_and_follows_the_text() {
        let g = guid_of_json("{}");
        assert_eq!(g.len(), 38);
        let parts: Vec<usize> = g
            .trim_matches(|c| c == '{' || c == '}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(parts, [8, 4, 4, 4, 12]);
        assert_ne!(guid_of_json("{ }"), g);
        assert_eq!(guid_of_json("{}"), g);
    }
}
