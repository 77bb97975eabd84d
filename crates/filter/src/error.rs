//! The filter crate's one error type.

use alignlab_model::ModelError;

/// What can be wrong with a filter scenario, scheme or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FilterError {
    /// A configured value is not finite or is outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidValue {
        /// The configuration key, as in analysis files (`noise_sigma`, `prior_sigma.phi_y`, ...).
        key: String,
        /// What would have been accepted.
        expected: &'static str,
        /// The offending value (SI).
        found: f64,
    },
    /// A count (sub-steps, runs, samples) is out of range.
    #[error("{key} = {found}: expected {expected}")]
    InvalidCount {
        /// The configuration key.
        key: &'static str,
        /// What would have been accepted.
        expected: &'static str,
        /// The offending count.
        found: usize,
    },
    /// A scheme compensates states with the estimates of a scheme that has not run before it.
    #[error(
        "scheme `{scheme}` needs the estimates of scheme `{needs}`, which does not run before it"
    )]
    MissingEarlierRun {
        /// The scheme that needs the earlier run.
        scheme: String,
        /// The scheme it references.
        needs: String,
    },
    /// A scheme is malformed (a held value for an estimated state, a repeated name, ...).
    #[error("scheme `{scheme}`: {reason}")]
    InvalidScheme {
        /// The scheme's name.
        scheme: String,
        /// What is wrong.
        reason: String,
    },
    /// A covariance (prior, propagated or updated) is not symmetric positive definite.
    #[error("{what} is not positive definite at t = {time_s} s")]
    NotPositiveDefinite {
        /// Which matrix (`prior covariance`, `EKF covariance`, `Fisher information`).
        what: &'static str,
        /// When it was found, s.
        time_s: f64,
    },
    /// A NaN or infinity appeared during a run (diverged filter).
    #[error("{what} became non-finite at t = {time_s} s")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
        /// When, s.
        time_s: f64,
    },
    /// Measurements do not match the scenario's sample times.
    #[error("measurements: expected {expected} samples, found {found}")]
    MeasurementCount {
        /// Samples the scenario defines.
        expected: usize,
        /// Samples given.
        found: usize,
    },
    /// A per-state (or per-output) list does not have one value per state (output) of the model.
    #[error(
        "{key}: expected {expected} values (one per state or output of the model, in its order), found {found}"
    )]
    WrongLength {
        /// The configuration key (`truth`, `prior_sigma`, `measurement value`, ...).
        key: String,
        /// The model's number of states (or outputs).
        expected: usize,
        /// The number given.
        found: usize,
    },
    /// A state set or value list belongs to a model with other states.
    #[error("{key} is for another model: expected the states {expected}, found {found}")]
    WrongModel {
        /// What was given (`estimated`, `bound`, ...).
        key: &'static str,
        /// The model's states, space-separated.
        expected: String,
        /// The states of the given set, space-separated.
        found: String,
    },
    /// A computation needs a named state the model does not carry.
    #[error(
        "{key} needs the state `{expected}`, which the model does not carry (its states: {found})"
    )]
    MissingState {
        /// What needs it (`the gyro-axes frame`, `consider analysis`, ...).
        key: &'static str,
        /// The state needed.
        expected: &'static str,
        /// The model's states, space-separated.
        found: String,
    },
    /// An error from the model crate (profile, site, state names).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The estimability test of a target (the observability crate's time-varying analysis).
    #[error("target estimability: {0}")]
    Observability(#[from] alignlab_observability::ObservabilityError),
}
