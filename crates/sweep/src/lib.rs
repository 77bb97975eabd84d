//! # alignlab-sweep
//!
//! Rotation-profile sweeps for the azimuth-rotation self-alignment of a platform INS, and
//! the comparison of estimated state subsets, for any of the model crate's error models (the
//! paper's printed model by default).
//!
//! - [`family`]: parameterised profile families (ramp, sinusoidal, piecewise, stop-and-go
//!   indexing, reversing, N revolutions) with named SI parameters and domains.
//! - [`constraints`]: rate, acceleration and time limits; infeasibility with the reason.
//! - [`objective`]: the objectives (φy Cramér-Rao bound at the end of the alignment by
//!   default), their one table (names, signs, units, CSV columns) and the allocation-free
//!   Fisher fast path, generic over the model.
//! - [`search`]: grid and Latin-hypercube sweeps, shards and their merge, Nelder-Mead
//!   refinement ([`neldermead`]), heat map, Pareto front and reference profiles; the
//!   evaluations stream ([`EvaluationStream`]) into a [`SweepAccumulator`] whose memory is
//!   that of the summaries, not of the number of candidates.
//!
//! - [`Evaluator::estimability`]: whether a functional of the state (a target) can be
//!   estimated from a run: the observability crate's test of the time-varying system
//!   ([`alignlab_observability::TimeVaryingObservability`]) on the evaluator's sensitivities.
//! - [`lens`]: Spearman correlation of each objective with the Monte Carlo EKF φy error.
//! - [`subsets`]: the state-subset table (SOM, bounds, consider biases, total RSS).
//!
//! # Typical use
//! ```no_run
//! use alignlab_model::units::DEG_PER_S;
//! use alignlab_sweep::{Family, ParamRange, Search, SweepDefinition, run_sweep};
//!
//! let def = SweepDefinition::new(
//!     Family::Revolutions,
//!     Search::Grid {
//!         ranges: vec![
//!             ParamRange::new("rate", 0.5 * DEG_PER_S, 1.5 * DEG_PER_S, 11),
//!             ParamRange::new("revolutions", 0.5, 2.5, 9),
//!         ],
//!     },
//! );
//! let result = run_sweep(&def, None)?; // or evaluate_shard + merge_shards
//! let best = result.best.expect("a feasible profile");
//! println!("{:?}", best.evaluation.objectives);
//! # Ok::<(), alignlab_sweep::SweepError>(())
//! ```
//!
//! # Dependency note
//! Refinement uses this crate's Nelder-Mead ([`neldermead`]): argmin 0.11's `NelderMead`
//! needs `argmin-math` with its `vec` feature for `Vec<f64>` parameters, which is not a
//! workspace dependency.
//!
//! Everything is SI inside; the library never prints and never touches files.

pub mod columnar;
pub mod constraints;
pub mod error;
pub mod family;
pub mod lens;
pub mod neldermead;
pub mod objective;
pub mod search;
pub mod subsets;

pub use alignlab_observability::Estimability;
pub use constraints::{Assessment, Constraints, Violation, assess, assess_profile};
pub use error::SweepError;
pub use family::{
    AlignmentEnd, Built, Domain, Family, ImpliedRange, ParamSpec, envelope, reference_indexing,
};
pub use lens::{
    LensConfig, LensCorrelation, LensProfile, LensReport, lens_study, lens_study_with, ranks,
    spearman,
};
pub use objective::{
    CurvePoint, EvalSettings, Evaluator, MAX_STATES, ObjectiveKind, ObjectiveSpec, Objectives,
    Quantity, Workspace,
};
pub use search::{
    CandidateSet, EVALUATIONS_KEPT_UP_TO, EdgeParameter, Evaluation, EvaluationStream, HeatMap,
    MAX_CANDIDATES, NamedValue, ObjectiveInfo, ParamRange, ProfileRecord, Progress, RefineConfig,
    Refinement, Retention, STREAM_BATCH, Search, ShardResult, ShardSpec, SweepAccumulator,
    SweepDefinition, SweepResult, evaluate_shard, merge_shards, on_edge, run_sweep,
};
pub use subsets::{
    Candidate, ConsiderTerm, SubsetRow, SubsetTable, TargetBudget, constant_coefficients,
    drop_up_to, subset_table, subset_table_for,
};
