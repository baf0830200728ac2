//! Errors of model files: one line naming the file, the field path and what
//! was expected and found.

use std::fmt;

#[derive(Debug, Clone, PartialEq)]
pub struct ModelError {
    /// The file (or `<built-in>`/`<string>`) the model came from.
    pub file: String,
    /// Field path, e.g. `body[2].joint.axis`.
    pub path: String,
    /// What was expected and what was found.
    pub message: String,
}

impl ModelError {
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: String::new(),
            path: path.into(),
            message: message.into(),
        }
    }

    pub fn in_file(mut self, file: &str) -> Self {
        self.file = file.to_string();
        self
    }
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = if self.path.is_empty() {
            "(root)"
        } else {
            &self.path
        };
        // One line: newlines in a parser's message are folded.
        let msg = self.message.replace('\n', " ");
        write!(f, "{}: {}: {}", self.file, path, msg.trim())
    }
}

impl std::error::Error for ModelError {}

/// A [`ModelError`] at `path` (shorthand for the validators).
pub(crate) fn err(path: impl Into<String>, msg: impl Into<String>) -> ModelError {
    ModelError::new(path, msg)
}

/// Every value of `v` is finite, else "expected finite numbers, found …".
pub(crate) fn check_finite(path: &str, v: &[f64]) -> Result<(), ModelError> {
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(err(path, format!("expected finite numbers, found {x}")));
    }
    Ok(())
}
