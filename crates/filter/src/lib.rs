//! # alignlab-filter
//!
//! Kalman-filter simulations of the paper's Section 4 (Table 3, Figs. 7-11): a truth
//! simulation of the nonlinear platform model, an extended Kalman filter on any subset of the
//! model's states (for the printed model the 15 of Eq. 18), the schemes II-V as data
//! ([`scheme`]), the virtual gyro-axes frame of
//! scheme III ([`frame`]), a Fisher-information (Cramér-Rao) and consider (Schmidt) covariance
//! analysis ([`information`]) and a seeded, thread-count-independent Monte Carlo with NEES
//! consistency ([`analysis`]).
//!
//! - [`scenario`]: the configuration, its stated defaults and the checked [`FilterSetup`];
//!   the gyro noise model ([`alignlab_model::GyroNoise`]) the truth, the filter and the
//!   bound share.
//! - [`truth`]: truth trajectory and noisy gyro outputs.
//! - [`ekf`]: the filter (Joseph-form update, structured covariance propagation).
//! - [`scheme`]: which states, which frame, what the others are held at.
//! - [`information`]: $J = P_0^{-1} + \sum_k S_k^TR^{-1}S_k$, the consider biases, and the
//!   Riccati posterior that bounds the final error under process noise.
//! - [`analysis`]: Monte Carlo and the serialisable report.
//! - [`noise_fit`]: the noise density printed errors imply (maximum likelihood, χ² interval).
//! - [`target`]: the numbers of the study's target $c^TX(t_N)$ (bound, Monte Carlo, NEES,
//!   consider budget) and whether it is estimable or its bound prior-limited.
//!
//! # A finding the user must know
//! The printed model (Eqs. 9-12) is not covariant under a change to another frame fixed to
//! the platform: the horizontal transport terms act on whichever frame they are written in,
//! so the virtual gyro-axes frame of scheme III obeys them only if the platform frame does
//! not (first-order difference $\omega_c\times\theta$, ~7.6e-6 rad/s ≈ 1.6 °/h for 1′ angles;
//! [`frame`] derives it). The truth must pick one: [`TransportFrame::Platform`] (default, the
//! equations as printed with the physical coefficients) makes II, IV, V the consistent filters
//! and III grossly biased; [`TransportFrame::GyroAxes`] makes III consistent and the
//! platform-frame schemes biased by about θ. Both are reported; neither is tuned.
//!
//! # Models
//! Every analysis is written once against [`alignlab_model::AlignmentModel`] and runs on the
//! fixed-size matrices of the model's sizes; the public entry points take the runtime
//! [`alignlab_model::PlatformModel`] (a field of [`FilterSetup`]) and dispatch with
//! [`alignlab_model::with_model`]. Per-state values are `Vec<f64>` in the model's state order
//! (checked against the model, the error naming the key); per-output values likewise.
//!
//! Everything is SI inside (rad, rad/s, s); the library never prints and never touches files.

pub mod analysis;
pub mod ekf;
pub mod error;
pub mod frame;
pub mod information;
mod innovations;
pub mod joint;
pub mod noise_fit;
pub mod nuisance;
pub mod scenario;
pub mod scheme;
pub mod series;
pub mod target;
pub mod truth;

pub use alignlab_model::state::default_prior_sigma;
pub use analysis::{
    CovarianceBudget, FilterAnalysis, FilterReport, FrameSummary, History, LinearPrediction,
    MonteCarloConfig, NamedMaps, NeesSummary, RunOutcome, SchemeReport, StateMap, analyze,
    analyze_for, analyze_parts, analyze_with_progress, bounds, chi_square_quantile,
    covariance_budgets, model_mismatch, monte_carlo, monte_carlo_shard, monte_carlo_with_progress,
    nees_interval,
};
pub use ekf::{Covariance, EkfConfig, EkfRun, EkfTrace, run_ekf};
pub use error::FilterError;
pub use frame::{FrameResiduals, FrameStates, VirtualFrame, exact_virtual_state};
pub use information::SourceShares;
pub use information::{Bound, InformationAnalysis, information_analysis};
pub use innovations::{InnovationStats, innovation_stats};
pub use noise_fit::{NoiseFit, fit_density};
pub use scenario::{
    FilterConfig, FilterSetup, TransportFrame, default_truth, discrete_process_noise,
};
pub use scheme::{HeldState, HeldValue, Scheme, SchemeFrame, SchemeRun, run_schemes};
pub use series::{MonteCarloPart, StateSeries, run_blocks, shard_blocks};
pub use target::{BudgetShare, BudgetSource, ErrorBudget, TargetReport};
pub use truth::{
    Measurements, TruthTrajectory, measure, noise_free, run_rng, simulate_noisy_truth,
    simulate_truth,
};

/// `x` as the fixed-size array of a model's size, or an error naming `key`.
pub(crate) fn fixed<const N: usize>(key: &str, x: &[f64]) -> Result<[f64; N], FilterError> {
    <[f64; N]>::try_from(x).map_err(|_| FilterError::WrongLength {
        key: key.to_owned(),
        expected: N,
        found: x.len(),
    })
}
