//! The design crate's one error type.

use alignlab_filter::FilterError;
use alignlab_model::ModelError;
use alignlab_observability::ObservabilityError;
use alignlab_sweep::SweepError;

/// What can be wrong with a design problem or its inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DesignError {
    /// A real-valued input is not finite or outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidValue {
        /// The input's name as the analysis file spells it.
        key: String,
        /// What would have been accepted.
        expected: String,
        /// The offending value (SI).
        found: f64,
    },
    /// A count is outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidCount {
        /// The input's name.
        key: String,
        /// What would have been accepted.
        expected: String,
        /// The offending count.
        found: usize,
    },
    /// An objective (or a setting of it) the design cannot differentiate here.
    #[error("{key}: {reason}")]
    Unsupported {
        /// The input's name and value as the analysis file spells them.
        key: String,
        /// Why, and what would be accepted.
        reason: String,
    },
    /// A computation produced a non-finite or non-positive-definite quantity.
    #[error("non-finite {what}")]
    NonFinite {
        /// What.
        what: &'static str,
    },
    /// The caller asked the design to stop (its cancellation check answered yes).
    #[error("cancelled")]
    Cancelled,
    /// From the model crate.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// From the sweep crate (settings, family members, objectives).
    #[error(transparent)]
    Sweep(#[from] SweepError),
    /// From the observability crate (the SOM objectives).
    #[error(transparent)]
    Observability(#[from] ObservabilityError),
    /// From the filter crate (Monte Carlo verification).
    #[error(transparent)]
    Filter(#[from] FilterError),
}
