//! Verification in the filter: a profile flown in the EKF Monte Carlo.
//!
//! Each run draws the filter's prior mean from $N(X_{\text{true}}(0), P_0)$ and fresh white
//! noise (the filter crate's [`monte_carlo`] with `randomize_prior`), so the estimator is
//! consistent by construction and the error of the design's target at T, $c^T(\hat X - X)(T)$
//! (φy's unless the analysis names another target), should have the spread of its bound.
//! With n runs and errors $e_i \sim N(0, \sigma^2)$, $n\,\mathrm{RMS}^2/\sigma^2 \sim
//! \chi^2_n$: the 95 % interval of the RMS given the bound σ is
//!
//! $$ \sigma\sqrt{\chi^2_{n,0.025}/n} \le \mathrm{RMS} \le \sigma\sqrt{\chi^2_{n,0.975}/n}
//!    \quad (D6) $$
//!
//! (Wilson-Hilferty quantiles, [`chi_square_quantile`], from 100 degrees of freedom on;
//! below, where the approximation loses accuracy and at one degree of freedom turns
//! negative, the exact quantiles, [`chi_square_quantile_exact`]: any run count has its
//! interval). The NEES of the estimated states is reported with its own interval (the
//! filter's [`alignlab_filter::nees_interval`], with the same quantiles), and so is every state's own
//! normalised error $\overline{e_i^2/P_{ii}}$ (one degree of freedom per run: its 95 %
//! interval is $\chi^2_{n,0.025}/n$ to $\chi^2_{n,0.975}/n$), which tells *which* states
//! carry an excess of the NEES.

use crate::error::DesignError;
use alignlab_filter::noise_fit::chi_square_quantile_exact;
use alignlab_filter::{
    FilterSetup, MonteCarloConfig, Scheme, chi_square_quantile, monte_carlo, simulate_truth,
};
use alignlab_model::{PlatformModel, RotationProfile};
use alignlab_sweep::EvalSettings;
use serde::{Deserialize, Serialize};

/// The fewest runs a verification may have. Any count is flown; the intervals it returns
/// say how much so few runs can show (the caller states the caveat for small counts).
pub const MIN_RUNS: usize = 1;

/// Monte Carlo settings of the verification.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct VerifyConfig {
    /// Runs (≥ [`MIN_RUNS`]).
    pub runs: usize,
    /// ChaCha8 seed.
    pub seed: u64,
    /// RK4 steps per interval of the truth simulation.
    pub truth_substeps: usize,
}

/// The Monte Carlo result of one profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MonteCarloCheck {
    /// Runs.
    pub runs: usize,
    /// The target flown (its name: `phi_y`, `gyro_azimuth`).
    pub target: String,
    /// RMS of the target's error at T over the runs, rad.
    pub target_rms: f64,
    /// The bound it is compared with, rad.
    pub target_bound: f64,
    /// (D6): the 95 % interval of the RMS if the bound is the true spread, rad.
    pub rms_interval: (f64, f64),
    /// Whether the RMS lies in that interval.
    pub agrees: bool,
    /// Mean NEES over the runs (all estimated states).
    pub nees_mean: f64,
    /// The NEES 95 % interval.
    pub nees_interval: (f64, f64),
    /// Mean of the target's error at T over the runs, rad (a linearisation bias shows here).
    pub target_mean: f64,
    /// The filter's own σ of the target at T, RMS over the runs, rad, when the target is
    /// one state (the Monte Carlo keeps each state's final variance, not the covariance a
    /// combination needs: then None).
    pub target_filter_sigma: Option<f64>,
    /// Each estimated state's mean normalised error $e_i^2/P_{ii}$ at T (model order).
    pub state_nees: Vec<StateNees>,
    /// The 95 % interval of one state's mean normalised error over this many runs.
    pub state_nees_interval: (f64, f64),
}

/// One state's mean normalised error at T over the Monte Carlo runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StateNees {
    /// The state's name.
    pub state: String,
    /// Mean over the runs of $e_i^2/P_{ii}$ (1 for a consistent filter).
    pub mean: f64,
}

/// Fly `profile` for `duration_s` in the EKF Monte Carlo under `settings` (truth = the
/// nominal point, every state estimated), against the bound `target_bound` of the target
/// `target` (its weights over the model's states: [`crate::DesignObjective::target`]). With a
/// `driving` gyro noise (a bias instability) the truth draws its process and the filter
/// carries it in its process noise; its white part must be the settings' σ.
///
/// # Errors
/// Fewer than [`MIN_RUNS`] runs; filter errors.
pub fn fly(
    settings: &EvalSettings,
    profile: &RotationProfile,
    duration_s: f64,
    target: &alignlab_model::Target,
    target_bound: f64,
    config: &VerifyConfig,
    driving: Option<&alignlab_model::GyroNoise>,
) -> Result<MonteCarloCheck, DesignError> {
    if config.runs < MIN_RUNS {
        return Err(DesignError::InvalidCount {
            key: "design.monte_carlo.runs".into(),
            expected: format!("at least {MIN_RUNS} runs"),
            found: config.runs,
        });
    }
    let site = alignlab_model::Site::new(settings.latitude)?;
    let platform = PlatformModel::new(site, profile.clone()).with_kind(settings.model);
    let noise = match driving {
        Some(gyro) => *gyro,
        None => alignlab_model::GyroNoise::from_sigma_at_interval(
            settings.noise_sigma,
            settings.sample_interval_s,
        )?,
    };
    if noise.sample_sigma(settings.sample_interval_s) != settings.noise_sigma {
        return Err(DesignError::InvalidValue {
            key: "design driving noise".into(),
            expected: format!(
                "white noise of the settings' σ {} rad/s at the sampling interval",
                settings.noise_sigma
            ),
            found: noise.sample_sigma(settings.sample_interval_s),
        });
    }
    let setup = FilterSetup::for_model(platform).with(|c| {
        c.duration = duration_s;
        c.sample_interval = settings.sample_interval_s;
        c.noise = noise;
        c.truth.clone_from(&settings.nominal);
        c.prior_sigma.clone_from(&settings.prior_sigma);
        c.filter_substeps = settings.substeps;
        c.truth_substeps = config.truth_substeps;
    })?;
    let states = setup.model.states();
    let mut scheme = Scheme::ii(&settings.estimated);
    scheme.name = "design".into();
    let truth = simulate_truth(&setup)?;
    let mc = MonteCarloConfig {
        runs: config.runs,
        seed: config.seed,
        randomize_prior: true,
    };
    let out = monte_carlo(&setup, &[scheme], &truth, &mc)?;
    let c = target.weights(states)?;
    let err = |r: &alignlab_filter::RunOutcome| -> f64 {
        c.iter().zip(&r.error).map(|(c, e)| c * e).sum::<f64>()
    };
    let single = target
        .single_state()
        .and_then(|s| alignlab_model::state::position(states, s));
    let n = out.len() as f64;
    // φy's error itself when the target is φy (the arithmetic the φy check always did).
    let e_of = |r: &alignlab_filter::RunOutcome| single.map_or_else(|| err(r), |i| r.error[i]);
    let ms = out.iter().map(|r| e_of(&r[0]).powi(2)).sum::<f64>() / n;
    let rms = ms.sqrt();
    let (lo, hi) = interval(config.runs, 1);
    let (lo, hi) = (target_bound * lo.sqrt(), target_bound * hi.sqrt());
    let nees_mean = out.iter().map(|r| r[0].nees).sum::<f64>() / n;
    let state_nees = settings
        .estimated
        .iter()
        .filter_map(|&st| alignlab_model::state::position(states, st).map(|i| (st, i)))
        .map(|(st, i)| StateNees {
            state: st.name().to_owned(),
            mean: out
                .iter()
                .map(|r| r[0].error[i].powi(2) / r[0].variance[i])
                .sum::<f64>()
                / n,
        })
        .collect();
    Ok(MonteCarloCheck {
        runs: config.runs,
        target: target.name.clone(),
        target_rms: rms,
        target_bound,
        rms_interval: (lo, hi),
        agrees: (lo..=hi).contains(&rms),
        nees_mean,
        nees_interval: interval(config.runs, settings.estimated.len()),
        target_mean: out.iter().map(|r| e_of(&r[0])).sum::<f64>() / n,
        target_filter_sigma: single
            .map(|i| (out.iter().map(|r| r[0].variance[i]).sum::<f64>() / n).sqrt()),
        state_nees,
        state_nees_interval: interval(config.runs, 1),
    })
}

/// The 95 % interval of the mean of `runs` draws of χ² with `states` degrees of freedom
/// each (the NEES; φy's RMS² / σ² with one): χ²_{ν,0.025}/n to χ²_{ν,0.975}/n with
/// ν = runs × states, by Wilson-Hilferty from ν = 100 on (as the filter's
/// [`alignlab_filter::nees_interval`]) and exactly below.
#[must_use]
pub fn interval(runs: usize, states: usize) -> (f64, f64) {
    const Z975: f64 = 1.959_964;
    let nu = runs.saturating_mul(states);
    let n = runs as f64;
    if nu >= 100 {
        let nu = nu as f64;
        (
            chi_square_quantile(nu, -Z975) / n,
            chi_square_quantile(nu, Z975) / n,
        )
    } else {
        (
            chi_square_quantile_exact(nu, 0.025) / n,
            chi_square_quantile_exact(nu, 0.975) / n,
        )
    }
}

/// The study of the EKF's consistency on the optimum: the optimum flown again with one
/// thing changed at a time, each testing one explanation of a NEES outside its interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ConsistencyConfig {
    /// Every prior σ (and so every initial error) multiplied by this (< 1): if the NEES
    /// excess is the EKF's linearisation about its own estimate, it shrinks with the prior.
    pub prior_scale: f64,
    /// Runs of the repeated flight (more than the verification's): an excess that is Monte
    /// Carlo noise shrinks into the narrower interval.
    pub runs: usize,
}
