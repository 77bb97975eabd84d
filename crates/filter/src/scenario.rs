//! The simulation scenario: model, truth, measurements and filter settings, with the
//! defaults used where the paper is silent.
//!
//! The paper (Sec. 4) fixes the rotation profile (scheme II, $\omega(t) = (0.5 + t/360)$ °/s for
//! one revolution, 360 s) and the measurement noise, 0.01 °/h (1σ) on each gyro output
//! expressed as a rate. It does not state the sampling interval, the true coefficients, the
//! initial misalignments, the filter priors or the process noise; [`FilterSetup::default`]
//! chooses navigation-grade values and lists every one.
//!
//! Measurements are taken at $t_k = k\,\Delta t$, $k = 1 \dots N$, $N = \lfloor T/\Delta t
//! \rfloor$ (the first one a full interval after the start); the filter's prior refers to
//! $t_0 = 0$.

use crate::error::FilterError;
use alignlab_model::units::{ARCMIN, ARCSEC, DEG, DEG_PER_H};
use alignlab_model::{GyroNoise, PlatformModel, RotationProfile, Site, State};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Which frame obeys the printed horizontal transport equations (Eqs. 9, 10) in the *truth*.
///
/// The paper writes Eqs. 9-12 in the platform frame p of its Fig. 2, with the gyro
/// installation angles measured from p. A frame fixed to the platform but turned by a
/// constant θ (the virtual frame of scheme III, see [`crate::frame`]) does not obey the same
/// equations: its misalignment φ' = φ + θ gains a forcing $-\omega_c\times\theta$ (first order
/// in the installation angles). The truth can only obey Eqs. 9-12 in one of the two frames;
/// the paper does not say which, so this is a stated modelling choice.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TransportFrame {
    /// Eqs. 9-12 hold in the platform frame p with the physical coefficients (the model crate
    /// as printed). Scheme II is then the matched filter. Default.
    #[default]
    Platform,
    /// Eqs. 9-12 hold in the virtual gyro-axes frame p' with the transformed coefficients
    /// (the physical coefficients enter only through the gyro outputs). Scheme III is then the
    /// matched filter.
    GyroAxes,
}

/// Everything a filter simulation needs, as given (not yet checked). All values SI (rad,
/// rad/s, s, dimensionless). [`FilterConfig::build`] checks it and gives the
/// [`FilterSetup`] every analysis takes.
///
/// The per-state lists (`truth`, `prior_mean`, `prior_sigma`, `process_noise_psd`) hold one
/// value per state of [`Self::model`], in the model's order ([`PlatformModel::states`]);
/// [`Self::validate`] checks their lengths and names the key of a list that does not fit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilterConfig {
    /// Site, rotation profile and error model.
    pub model: PlatformModel,
    /// Length of the run, s (the last sample is at ⌊duration / interval⌋·interval).
    pub duration: f64,
    /// Sampling interval of the gyro outputs, s.
    pub sample_interval: f64,
    /// The gyro noise ([`GyroNoise`]): its angle random walk gives the 1σ of each output at
    /// the sampling interval ([`FilterSetup::noise_sigma`], Eq. N1); its bias instability
    /// and rate random walk drive the states (Eqs. N3, N4) in the truth, the filter and the
    /// bound alike.
    pub noise: GyroNoise,
    /// The true initial state X(0), in the physical platform frame p (model order).
    pub truth: Vec<f64>,
    /// Which frame obeys Eqs. 9-12 in the truth.
    pub transport_frame: TransportFrame,
    /// RK4 sub-steps per sample interval for the truth.
    pub truth_substeps: usize,
    /// The filter's prior mean of X(0) (the assumed value of every state it does not estimate,
    /// unless a scheme overrides it; model order).
    pub prior_mean: Vec<f64>,
    /// The filter's prior 1σ of X(0) (diagonal covariance; model order).
    pub prior_sigma: Vec<f64>,
    /// Further white process noise, as a power spectral density per state (units²/s; model
    /// order): it adds diag(q)·Δt per interval, beside the gyro noise's terms.
    pub process_noise_psd: Vec<f64>,
    /// RK4 sub-steps per sample interval in the filter's propagation.
    pub filter_substeps: usize,
}

/// A checked filter simulation set-up: a [`FilterConfig`] that passed
/// [`FilterConfig::validate`]. It can only be made by [`FilterSetup::new`] (or
/// [`FilterConfig::build`], or deserialised through the same check), so every analysis that
/// takes one may rely on its values; it reads as its configuration (`Deref`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "FilterConfig", into = "FilterConfig")]
pub struct FilterSetup {
    config: FilterConfig,
}

impl std::ops::Deref for FilterSetup {
    type Target = FilterConfig;
    fn deref(&self) -> &FilterConfig {
        &self.config
    }
}

impl TryFrom<FilterConfig> for FilterSetup {
    type Error = FilterError;
    fn try_from(config: FilterConfig) -> Result<Self, FilterError> {
        Self::new(config)
    }
}

impl From<FilterSetup> for FilterConfig {
    fn from(s: FilterSetup) -> Self {
        s.config
    }
}

impl FilterSetup {
    /// The set-up `config`, checked ([`FilterConfig::validate`]).
    ///
    /// # Errors
    /// As [`FilterConfig::validate`].
    pub fn new(config: FilterConfig) -> Result<Self, FilterError> {
        config.validate()?;
        Ok(Self { config })
    }

    /// The defaults of [`FilterSetup::default`] for `model` (site, profile and error
    /// model), with one value per state of the model.
    ///
    /// # Panics
    /// Never for a valid profile: the defaults are valid (tested). A profile that does not
    /// validate panics; take [`FilterConfig::for_model`] and [`FilterConfig::build`] for
    /// profiles that come from users.
    #[must_use]
    pub fn for_model(model: PlatformModel) -> Self {
        FilterConfig::for_model(model)
            .build()
            .expect("the default filter set-up is valid")
    }

    /// The configuration (to change and build again).
    #[must_use]
    pub fn config(&self) -> &FilterConfig {
        &self.config
    }

    /// The same set-up with `change` applied, checked again.
    ///
    /// # Errors
    /// As [`FilterConfig::validate`].
    pub fn with(&self, change: impl FnOnce(&mut FilterConfig)) -> Result<Self, FilterError> {
        let mut c = self.config.clone();
        change(&mut c);
        Self::new(c)
    }

    /// The 1σ white noise on each gyro output at the sampling interval, rad/s (Eq. N1).
    #[must_use]
    pub fn noise_sigma(&self) -> f64 {
        self.config.noise.sample_sigma(self.config.sample_interval)
    }

    /// Whether any process noise drives the states (the gyro noise's bias instability or
    /// rate random walk, or a non-zero `process_noise_psd`).
    #[must_use]
    pub fn has_process_noise(&self) -> bool {
        self.config.noise.drives_states() || self.config.process_noise_psd.iter().any(|q| *q > 0.0)
    }

    /// The variance the process noise adds to each state over an interval `dt` (model
    /// order): $q_i\,\Delta t$ plus the gyro noise's Eqs. N3, N4. The truth draws it, the
    /// filter adds it and the bound's Riccati recursion adds it: one formula for all three.
    #[must_use]
    pub fn process_noise_over(&self, dt: f64) -> Vec<f64> {
        discrete_process_noise(
            self.config.model.states(),
            &self.config.process_noise_psd,
            Some(&self.config.noise),
            dt,
        )
    }
}

/// The variance added to each of `states` over `dt` by white process noise of density
/// `psd` (per state) and by the state-driving terms of `noise` (Eqs. N3, N4).
#[must_use]
pub fn discrete_process_noise(
    states: &[State],
    psd: &[f64],
    noise: Option<&GyroNoise>,
    dt: f64,
) -> Vec<f64> {
    let driven = noise.map(|n| n.discrete_process_noise(states, dt));
    (0..states.len())
        .map(|i| {
            let white = psd.get(i).copied().unwrap_or(0.0) * dt;
            white + driven.as_ref().map_or(0.0, |d| d[i])
        })
        .collect()
}

/// The default true value of a state at t = 0 (see [`FilterSetup::default`]).
#[must_use]
pub fn default_truth(s: State) -> f64 {
    match s {
        State::PhiX => 2.0 * ARCMIN,
        State::PhiY => 5.0 * ARCMIN,
        State::PhiZ => -3.0 * ARCMIN,
        State::KX => 5e-5,
        State::KY => 8e-5,
        State::KZ => -6e-5,
        State::Kg0X => 0.02 * DEG_PER_H,
        State::Kg0Y => -0.03 * DEG_PER_H,
        State::Kg0Z => 0.04 * DEG_PER_H,
        State::DSx | State::DSy | State::DOx | State::DOy => ARCMIN,
        State::DSz | State::DOz => -ARCMIN,
        State::BX | State::BY | State::BZ => 0.0,
        // The level loop starts 30″ off its equilibrium about each axis (chosen).
        State::DPhiX => 30.0 * ARCSEC,
        State::DPhiZ => -30.0 * ARCSEC,
    }
}

impl Default for FilterSetup {
    fn default() -> Self {
        Self::for_model(FilterConfig::default().model)
    }
}

impl Default for FilterConfig {
    /// The defaults for the printed model (paper values where it states them, chosen values
    /// marked *chosen*):
    ///
    /// | quantity | value |
    /// |---|---|
    /// | latitude | 45° (paper) |
    /// | profile | scheme II, (0.5 + t/360) °/s (paper) |
    /// | duration | 360 s, one revolution (paper) |
    /// | sample interval | 1 s (*chosen*) |
    /// | noise | 0.01 °/h 1σ per output (paper) |
    /// | true φx, φy, φz | 2′, 5′, −3′ (*chosen*) |
    /// | true kx, ky, kz | 5e-5, 8e-5, −6e-5 (*chosen*) |
    /// | true kg0x, kg0y, kg0z | 0.02, −0.03, 0.04 °/h (*chosen*) |
    /// | true Δsx, Δsy, Δsz | 1′, 1′, −1′ (*chosen*; Δsy = 1′ as scheme V states) |
    /// | true Δox, Δoy, Δoz | 1′, 1′, −1′ (*chosen*; Δox = Δoy = 1′ as schemes IV, V state) |
    /// | true bx, by, bz (models that carry them) | 0 (*chosen*) |
    /// | truth transport frame | platform p (*chosen*, see [`TransportFrame`]) |
    /// | truth RK4 sub-steps | 10 per interval (*chosen*) |
    /// | prior mean | 0 for every state (*chosen*) |
    /// | prior σ φx, φz | 10′ (*chosen*) |
    /// | prior σ φy | 1° (*chosen*) |
    /// | prior σ kx, ky, kz | 2e-4 (*chosen*) |
    /// | prior σ kg0 | 0.1 °/h (*chosen*) |
    /// | prior σ Δs, Δo | 5′ (*chosen*) |
    /// | prior σ bx, by, bz (models that carry them) | 0.01 °/h (*chosen*) |
    /// | process noise | 0 (*chosen*: Eq. 17 makes the coefficients constant and Eqs. 9-12 carry no noise) |
    /// | filter RK4 sub-steps | 1 per interval (*chosen*; RK4 at ω·Δt ≤ 0.03 rad has a relative local error ~1e-10) |
    fn default() -> Self {
        Self::for_model(PlatformModel::new(
            Site::new(45.0 * DEG).expect("45° is a valid latitude"),
            RotationProfile::scheme_ii(),
        ))
    }
}

impl FilterConfig {
    /// The defaults of [`FilterSetup::default`] for `model` (site, profile and error
    /// model), with one value per state of the model.
    #[must_use]
    pub fn for_model(model: PlatformModel) -> Self {
        let states = model.states();
        let per_state = |f: fn(State) -> f64| states.iter().map(|&s| f(s)).collect::<Vec<_>>();
        Self {
            duration: 360.0,
            sample_interval: 1.0,
            noise: GyroNoise::from_sigma_at_interval(0.01 * DEG_PER_H, 1.0)
                .expect("0.01 °/h at 1 s is a valid noise"),
            truth: per_state(default_truth),
            transport_frame: TransportFrame::Platform,
            truth_substeps: 10,
            prior_mean: vec![0.0; states.len()],
            prior_sigma: per_state(alignlab_model::state::default_prior_sigma),
            process_noise_psd: vec![0.0; states.len()],
            filter_substeps: 1,
            model,
        }
    }

    /// This configuration, checked.
    ///
    /// # Errors
    /// As [`Self::validate`].
    pub fn build(self) -> Result<FilterSetup, FilterError> {
        FilterSetup::new(self)
    }

    /// The value of `state` in the per-state list `values` of this scenario (`None` when the
    /// model does not carry the state or the list does not fit the model).
    #[must_use]
    pub fn value_of(&self, values: &[f64], state: State) -> Option<f64> {
        let states = self.model.states();
        if values.len() != states.len() {
            return None;
        }
        alignlab_model::state::position(states, state).map(|i| values[i])
    }

    /// The position of `state` in the model's state vector.
    #[must_use]
    pub fn position(&self, state: State) -> Option<usize> {
        alignlab_model::state::position(self.model.states(), state)
    }
}

fn check_positive(key: &str, v: f64) -> Result<(), FilterError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(FilterError::InvalidValue {
            key: key.to_owned(),
            expected: "a finite value > 0",
            found: v,
        })
    }
}

/// Check that the per-state list `v` (key `key`) has one value per state of `states`.
pub(crate) fn check_length(key: &str, v: &[f64], states: &[State]) -> Result<(), FilterError> {
    if v.len() == states.len() {
        Ok(())
    } else {
        Err(FilterError::WrongLength {
            key: key.to_owned(),
            expected: states.len(),
            found: v.len(),
        })
    }
}

fn check_vector(
    key: &str,
    v: &[f64],
    states: &[State],
    positive: bool,
    non_negative: bool,
) -> Result<(), FilterError> {
    check_length(key, v, states)?;
    for (s, &x) in states.iter().zip(v) {
        let ok = x.is_finite() && (!positive || x > 0.0) && (!non_negative || x >= 0.0);
        if !ok {
            return Err(FilterError::InvalidValue {
                key: format!("{key}.{}", s.name()),
                expected: if positive {
                    "a finite value > 0 (the prior covariance must be positive definite)"
                } else if non_negative {
                    "a finite value ≥ 0"
                } else {
                    "a finite value"
                },
                found: x,
            });
        }
    }
    Ok(())
}

impl FilterConfig {
    /// Check that every per-state list has one value per state of the model (cheap; the
    /// entry points that take a scenario call it, or [`Self::validate`]).
    ///
    /// # Errors
    /// [`FilterError::WrongLength`] naming the list.
    pub fn check_sizes(&self) -> Result<(), FilterError> {
        let states = self.model.states();
        check_length("truth", &self.truth, states)?;
        check_length("prior_mean", &self.prior_mean, states)?;
        check_length("prior_sigma", &self.prior_sigma, states)?;
        check_length("process_noise_psd", &self.process_noise_psd, states)
    }

    /// Check every value before any heavy work.
    ///
    /// # Errors
    /// [`FilterError::WrongLength`] for a per-state list that does not fit the model;
    /// [`FilterError::InvalidValue`] for a non-finite value, a non-positive duration, interval,
    /// noise or prior σ (a prior that is not positive definite), a negative process noise;
    /// [`FilterError::InvalidCount`] for zero sub-steps or an interval longer than the run;
    /// [`FilterError::Model`] for an invalid profile or model parameter.
    pub fn validate(&self) -> Result<(), FilterError> {
        self.model.profile.clone().validated()?;
        self.model.kind.validated()?;
        check_positive("duration", self.duration)?;
        check_positive("sample_interval", self.sample_interval)?;
        self.check_noise()?;
        let states = self.model.states();
        check_vector("truth", &self.truth, states, false, false)?;
        check_vector("prior_mean", &self.prior_mean, states, false, false)?;
        check_vector("prior_sigma", &self.prior_sigma, states, true, false)?;
        check_vector(
            "process_noise_psd",
            &self.process_noise_psd,
            states,
            false,
            true,
        )?;
        for (key, n) in [
            ("truth_substeps", self.truth_substeps),
            ("filter_substeps", self.filter_substeps),
        ] {
            if n == 0 || n > 10_000 {
                return Err(FilterError::InvalidCount {
                    key,
                    expected: "1 to 10000 RK4 sub-steps per interval",
                    found: n,
                });
            }
        }
        let n = self.sample_count();
        if n == 0 || n > 10_000_000 {
            return Err(FilterError::InvalidCount {
                key: "samples",
                expected: "1 to 1e7 samples (duration / sample_interval)",
                found: n,
            });
        }
        Ok(())
    }

    /// The gyro noise against the model: a bias instability needs the model's bias states
    /// with the same correlation time, a rate random walk the repeatable biases kg0.
    fn check_noise(&self) -> Result<(), FilterError> {
        let states = self.model.states();
        if let Some(b) = self.noise.bias_instability() {
            for s in [State::BX, State::BY, State::BZ] {
                if !states.contains(&s) {
                    return Err(FilterError::MissingState {
                        key: "bias_instability_deg_h",
                        expected: s.name(),
                        found: alignlab_model::state::name_list(states),
                    });
                }
            }
            // Models without bias states were refused above.
            let model_tau = self
                .model
                .kind
                .bias_correlation_time_s()
                .unwrap_or(f64::NAN);
            if model_tau != b.correlation_time() {
                return Err(FilterError::InvalidValue {
                    key: "bias_correlation_time_s".into(),
                    expected: "the correlation time of the model's bias states",
                    found: b.correlation_time(),
                });
            }
        }
        if self.noise.rate_random_walk().is_some() {
            for s in [State::Kg0X, State::Kg0Y, State::Kg0Z] {
                if !states.contains(&s) {
                    return Err(FilterError::MissingState {
                        key: "rrw_deg_h_rt_h",
                        expected: s.name(),
                        found: alignlab_model::state::name_list(states),
                    });
                }
            }
        }
        Ok(())
    }

    /// Number of measurement samples N = ⌊duration / interval⌋ (with a tolerance of 1e-9
    /// intervals, so that 360 / 1 gives 360 despite rounding).
    #[must_use]
    pub fn sample_count(&self) -> usize {
        let r = self.duration / self.sample_interval;
        if r.is_finite() && r >= 0.0 {
            (r + 1e-9).floor() as usize
        } else {
            0
        }
    }

    /// The sample times $t_k = k\,\Delta t$, k = 1..N.
    #[must_use]
    pub fn sample_times(&self) -> Vec<f64> {
        (1..=self.sample_count())
            .map(|k| k as f64 * self.sample_interval)
            .collect()
    }
}
