/// What is wrong with an analysis file. Every variant prints as one line that names the key.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The file is not valid TOML.
    #[error("TOML syntax error: {message}")]
    Syntax {
        /// The parser's message, flattened to one line.
        message: String,
    },
    /// A key that this kind of analysis does not know, or a value of the wrong type.
    #[error("{key}: {message}")]
    Schema {
        /// Dotted path of the key.
        key: String,
        /// What serde found wrong (unknown field, wrong type, missing field).
        message: String,
    },
    /// A value outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    Invalid {
        /// Dotted path of the key.
        key: String,
        /// What would have been accepted.
        expected: String,
        /// The value given.
        found: String,
    },
    /// A `--set KEY=VALUE` override that cannot be applied.
    #[error("--set {spec}: {reason}")]
    Override {
        /// The override as given.
        spec: String,
        /// Why it cannot be applied.
        reason: String,
    },
    /// A file the analysis refers to (e.g. a tabulated profile's CSV) cannot be used.
    #[error("{key} = {path:?}: {reason}")]
    File {
        /// Dotted path of the key that names the file.
        key: String,
        /// The path as written.
        path: String,
        /// What went wrong.
        reason: String,
    },
}

impl ScenarioError {
    /// The dotted key the error names, if it names one (syntax and override errors do not).
    #[must_use]
    pub fn key(&self) -> Option<&str> {
        match self {
            Self::Schema { key, .. } | Self::Invalid { key, .. } | Self::File { key, .. } => {
                Some(key)
            }
            Self::Syntax { .. } | Self::Override { .. } => None,
        }
    }

    pub(crate) fn invalid(
        key: impl Into<String>,
        expected: impl Into<String>,
        found: impl std::fmt::Display,
    ) -> Self {
        Self::Invalid {
            key: key.into(),
            expected: expected.into(),
            found: short_number(found.to_string()),
        }
    }
}

/// A number that prints long (`1e300` as 301 digits, `1e-9` as `0.000000001`) in exponent
/// form; anything else unchanged.
pub(crate) fn short_number(s: String) -> String {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && s.len() > 12 => format!("{v:e}"),
        _ => s,
    }
}

/// Flatten a multi-line message into one line.
pub(crate) fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
