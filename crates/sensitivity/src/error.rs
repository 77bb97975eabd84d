//! The sensitivity crate's one error type.

use alignlab_model::ModelError;

/// What can be wrong with a sensitivity analysis request.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensitivityError {
    /// A real-valued input is not finite or outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidValue {
        /// The input's name, as in analysis files (`nominal.phi_y`, `sample_interval_s`).
        key: String,
        /// What would have been accepted.
        expected: &'static str,
        /// The offending value (SI).
        found: f64,
    },
    /// A count (substeps) is outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidCount {
        /// The input's name.
        key: &'static str,
        /// What would have been accepted.
        expected: &'static str,
        /// The offending count.
        found: usize,
    },
    /// A per-state vector does not have one entry per state of the model.
    #[error("{key}: {found} values, expected one per state of the model ({expected})")]
    InvalidLength {
        /// The vector's name.
        key: String,
        /// The number of states of the model.
        expected: usize,
        /// The number of values given.
        found: usize,
    },
    /// The output window is empty or inverted.
    #[error(
        "output window [{start_s}, {end_s}] s: expected a window with end > start ≥ 0 s \
         (the nominal point is the state at t = 0)"
    )]
    EmptyWindow {
        /// Window start, s.
        start_s: f64,
        /// Window end, s (resolved from the revolution count if given that way).
        end_s: f64,
    },
    /// The request would take an unreasonable number of samples or integration steps.
    #[error("{key} = {found}: expected at most {expected}")]
    TooLarge {
        /// What is counted (`output samples`, `integration steps`).
        key: &'static str,
        /// The limit.
        expected: u64,
        /// The requested count.
        found: u64,
    },
    /// The integration left the finite numbers (a nominal point far outside the
    /// small-angle model's domain).
    #[error("the {key} became non-finite at t = {time_s} s")]
    NonFinite {
        /// Which quantity (`misalignment state`, `output sensitivity`).
        key: &'static str,
        /// Where it happened, s.
        time_s: f64,
    },
    /// The model rejected an input (e.g. a profile that never completes its revolution).
    #[error(transparent)]
    Model(#[from] ModelError),
}
