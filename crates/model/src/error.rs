//! The model crate's one error type.

/// What can be wrong with a model input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// A parameter is outside its domain (or not finite).
    #[error("{name} = {value}: expected {expected}")]
    InvalidParameter {
        /// The parameter's name, as in analysis files.
        name: &'static str,
        /// The offending value (SI).
        value: f64,
        /// What would have been accepted.
        expected: &'static str,
    },
    /// A tabulated or piecewise profile is malformed.
    #[error("{name}: {reason}")]
    InvalidTable {
        /// Which table.
        name: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// The profile does not turn the platform through the requested angle in time.
    #[error(
        "the rotation profile does not complete {revolutions} revolution(s) within {limit_s} s \
         (it reaches {reached_deg:.3}°)"
    )]
    NeverCompletes {
        /// Requested number of revolutions.
        revolutions: f64,
        /// The time limit searched, s.
        limit_s: f64,
        /// The largest azimuth reached within the limit, degrees.
        reached_deg: f64,
    },
    /// A state name that is not one of the model's.
    #[error("unknown state `{name}`: expected one of {expected}")]
    UnknownState {
        /// The name given.
        name: String,
        /// The valid names (the model's states, space-separated).
        expected: String,
    },
    /// A model name that is not one of the models alignlab has.
    #[error("unknown model `{name}`: expected one of {expected}")]
    UnknownModel {
        /// The name given.
        name: String,
        /// The valid names.
        expected: String,
    },
    /// A target that is not a state, a named target or a linear combination of states.
    #[error("target `{target}`: {reason}")]
    InvalidTarget {
        /// The target as given.
        target: String,
        /// What is wrong.
        reason: String,
    },
    /// A state subset is empty or repeats a state.
    #[error("state subset: {reason}")]
    InvalidSubset {
        /// What is wrong.
        reason: String,
    },
}

/// Check that a value is finite, naming it if not.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, ModelError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name,
            value,
            expected: "a finite number",
        })
    }
}
