//! # alignlab-sensitivity
//!
//! Output-sensitivity analysis of the platform model (the paper's Eqs. 22-26): how much the
//! measured gyro currents move per unit change of each state of the model (the 15 of Eq. 18
//! for the printed model).
//!
//! With x = (φx, φy, φz) the misalignments, a the 12 constant coefficients (nominal a₀) and
//! $y = h(x, a, t)$ the two outputs [ΔIx, ΔIz], the paper's sensitivity equations are
//!
//! $$ \dot\Lambda = \frac{\partial f}{\partial x}\Big|_{a_0}\Lambda +
//!    \frac{\partial f}{\partial a}\Big|_{a_0}, \quad \Lambda(0) = 0, \qquad
//!    \Sigma = \frac{\partial h}{\partial x}\Big|_{a_0}\Lambda +
//!    \frac{\partial h}{\partial a}\Big|_{a_0} \quad (23, 25, 26) $$
//!
//! with $\Lambda = \partial x/\partial a$ (3 × 12) the trajectory sensitivity and Σ (2 × 12)
//! the output sensitivity. This crate carries the initial misalignments along as three more
//! parameters (their sensitivity is the transition matrix, starting at I), so
//! $S = \partial x/\partial X_0$ is 3 × 15 and Σ is 2 × 15, columns in Eq. 18 order.
//!
//! - [`integrate`]: the augmented RK4 integration, the output grid, the problem type, the
//!   allocation-free per-sample callback and the halved-step convergence check.
//! - [`characteristic`]: the Frobenius-norm characteristic, its ranking and scaled variant.
//! - [`result`]: the stored series and the serde result for JSON output.
//!
//! The integration itself is the model crate's one integrator
//! ([`alignlab_model::propagate`]); this crate adds the output grid, the per-sample driver,
//! the characteristic and the result.
//!
//! ```
//! use alignlab_model::{PlatformModel, RotationProfile, Site, State, units::DEG};
//! use alignlab_sensitivity::{SensitivityConfig, SensitivityProblem};
//!
//! let model = PlatformModel::new(Site::new(45.0 * DEG)?, RotationProfile::scheme_ii());
//! let config = SensitivityConfig::new(model.states());
//! let problem = SensitivityProblem::new(model, &config)?;
//! let result = problem.analyze()?;
//! assert_eq!(result.series.len(), 361); // 0, 1, …, 360 s
//! assert_eq!(result.ranking_raw[0], State::Kg0X);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod characteristic;
pub mod error;
pub mod integrate;
pub mod result;

pub use characteristic::{
    CharacteristicNorm, ColumnSquares, default_prior_sigma, ranking, scaled_characteristic,
};
pub use error::SensitivityError;
pub use integrate::{
    DEFAULT_SAMPLE_INTERVAL_S, DEFAULT_SUBSTEPS, OutputGrid, OutputSensitivity, OutputWindow,
    SensitivityConfig, SensitivityProblem, WindowEnd, check_nominal, for_each_output_sensitivity,
    for_each_output_sensitivity_of, state_vector_from_names,
};
pub use result::{
    ConvergenceCheck, IntegrationReport, ParameterCharacteristic, SensitivityResult,
    SensitivitySeries,
};
