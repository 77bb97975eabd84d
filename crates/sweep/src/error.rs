//! The sweep crate's one error type.

use alignlab_filter::FilterError;
use alignlab_model::ModelError;
use alignlab_observability::ObservabilityError;

/// What can be wrong with a sweep, a subset study or their inputs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// A real-valued input is not finite or outside its domain.
    #[error("{key} = {found}: expected {expected}")]
    InvalidValue {
        /// The input's name (`family.ramp.initial_rate`, `constraints.max_rate`, ...).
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
    /// A search range holds no value (min > max, zero grid steps, ...).
    #[error("range of `{key}` [{min}, {max}] with {steps} step(s) is empty: expected {expected}")]
    EmptyRange {
        /// The parameter.
        key: String,
        /// Lower end, SI.
        min: f64,
        /// Upper end, SI.
        max: f64,
        /// Grid steps requested.
        steps: usize,
        /// What would have been accepted.
        expected: &'static str,
    },
    /// The search names parameters that do not match the family's.
    #[error(
        "search ranges {found:?} do not match the parameters of family `{family}`: expected {expected:?}"
    )]
    ParameterMismatch {
        /// The family.
        family: String,
        /// The family's parameter names, in order.
        expected: Vec<String>,
        /// The names given, in order.
        found: Vec<String>,
    },
    /// A shard specification that is not `I/N` with 1 ≤ I ≤ N.
    #[error("shard `{spec}`: expected I/N with 1 ≤ I ≤ N ({reason})")]
    InvalidShard {
        /// The text given.
        spec: String,
        /// What is wrong with it.
        reason: String,
    },
    /// Shards that do not combine into one sweep.
    #[error("cannot merge shards: {reason} (expected {expected}, found {found})")]
    ShardMismatch {
        /// What does not fit.
        reason: &'static str,
        /// What the merge expected.
        expected: String,
        /// What it found.
        found: String,
    },
    /// A columnar (Arrow IPC) shard file that cannot be written or read as one.
    #[error("not a columnar sweep shard: {reason}")]
    ShardFile {
        /// What is wrong.
        reason: String,
    },
    /// An evaluation needs a state the chosen state set does not estimate.
    #[error("{key}: expected {expected}, found {found}")]
    InvalidStateSet {
        /// Which input.
        key: String,
        /// What would have been accepted.
        expected: String,
        /// What was given.
        found: String,
    },
    /// Too few values for a statistic.
    #[error("{what}: expected {expected}, found {found}")]
    NotEnoughData {
        /// Which statistic.
        what: &'static str,
        /// What it needs.
        expected: String,
        /// What it got.
        found: usize,
    },
    /// The integration or a factorisation left the finite numbers.
    #[error("{what} became non-finite")]
    NonFinite {
        /// Which quantity.
        what: &'static str,
    },
    /// The quantity an objective is about cannot be estimated from the outputs of the model
    /// along a reference profile: it overlaps an unobservable direction of the time-varying
    /// system, so a bound on it is a prior and optimising it would optimise the prior.
    #[error("{key}: {detail}")]
    NotEstimable {
        /// The key that asked for it (`target = "phi_y"`, `sweep.objective = "phi_y_bound"`).
        key: String,
        /// What is not estimable under which model along which profile, the unobservable
        /// direction (in named states) it overlaps and its component along the null space,
        /// and what to choose instead.
        detail: String,
    },
    /// From the model crate (profile construction, state names).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// From the filter crate (bounds, Monte Carlo).
    #[error(transparent)]
    Filter(#[from] FilterError),
    /// From the observability crate (SOM).
    #[error(transparent)]
    Observability(#[from] ObservabilityError),
}

pub(crate) fn check_finite(key: &str, v: f64) -> Result<f64, SweepError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SweepError::InvalidValue {
            key: key.to_owned(),
            expected: "a finite number".into(),
            found: v,
        })
    }
}

pub(crate) fn check_positive(key: &str, v: f64) -> Result<f64, SweepError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(SweepError::InvalidValue {
            key: key.to_owned(),
            expected: "a finite value > 0".into(),
            found: v,
        })
    }
}
