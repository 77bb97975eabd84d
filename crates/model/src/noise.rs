//! Gyro noise as a data sheet states it, and what it becomes per sample.
//!
//! A gyro data sheet (IEEE Std 952 Allan-variance terms) gives three numbers this module
//! takes, each converted once to SI here:
//!
//! **Angle random walk** N (°/√h; SI rad/√s): white rate noise of two-sided density N². A
//! rate averaged over a sample interval Δt then has the 1σ
//!
//! $$ \sigma_{\Delta t} = \frac{N}{\sqrt{\Delta t}}, \qquad (N1) $$
//!
//! so a per-sample 1σ "σ at Δt" (the paper's "0.01 °/h" form) is the density
//! $N = \sigma\sqrt{\Delta t}$. Only $\sigma^2\Delta t = N^2$ enters a covariance
//! bound of a long run, which is why a σ without its Δt does not state the noise.
//!
//! **Bias instability** σ_b (°/h) with correlation time τ (s): a first-order Gauss-Markov
//! bias per gyro (the states $b_x, b_y, b_z$ of [`crate::gauss_markov`], over any base model),
//!
//! $$ \dot b = -\frac{b}{\tau} + w, \qquad E[w(t)w(s)] = \frac{2\sigma_b^2}{\tau}\,
//!    \delta(t - s), \qquad (N2) $$
//!
//! whose stationary 1σ is σ_b. Over one interval its exact discretisation is
//!
//! $$ b_{k+1} = e^{-\Delta t/\tau} b_k + w_k, \qquad
//!    E[w_k^2] = \sigma_b^2\big(1 - e^{-2\Delta t/\tau}\big). \qquad (N3) $$
//!
//! The decay $e^{-\Delta t/\tau}$ is the model's own dynamics (integrated with the state);
//! (N3)'s variance is the driving noise added at the end of each interval.
//!
//! **Rate random walk** K (°/h/√h; SI rad/s/√s), optional: the repeatable bias $k_{g0}$
//! of each gyro random-walks, $\dot k_{g0} = w$, $E[w^2] = K^2\delta$, so over one interval
//!
//! $$ E[\Delta k_{g0}^2] = K^2\,\Delta t. \qquad (N4) $$
//!
//! Which states receive (N3) and (N4) is decided by their names
//! ([`GyroNoise::discrete_process_noise`]), so the same noise model serves every base model
//! that carries the states.

use crate::ModelError;
use crate::model::GAUSS_MARKOV_TAU_RANGE_S;
use crate::state::State;
use crate::units::{DEG, DEG_PER_H};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// 1 °/√h in SI, rad/√s.
pub const DEG_PER_RT_H: f64 = DEG / 60.0;
/// 1 °/h/√h in SI, rad/s/√s.
pub const DEG_PER_H_PER_RT_H: f64 = DEG_PER_H / 60.0;

/// The angle random walk densities accepted, °/√h (a tactical gyro has ~0.1, a
/// navigation-grade one 0.001-0.003; the bounds keep N² and 1/N² finite in every weight).
pub const ARW_RANGE_DEG_RT_H: (f64, f64) = (1e-12, 1e6);
/// The bias-instability 1σ accepted, °/h.
pub const BIAS_INSTABILITY_RANGE_DEG_H: (f64, f64) = (1e-12, 1e6);
/// The rate random walk densities accepted, °/h/√h.
pub const RRW_RANGE_DEG_H_RT_H: (f64, f64) = (1e-12, 1e6);

/// A first-order Gauss-Markov bias (Eq. N2): stationary 1σ and correlation time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct BiasInstability {
    /// Stationary 1σ σ_b, rad/s.
    sigma: f64,
    /// Correlation time τ, s.
    correlation_time: f64,
}

impl BiasInstability {
    /// Stationary 1σ σ_b, rad/s.
    #[must_use]
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Correlation time τ, s.
    #[must_use]
    pub fn correlation_time(&self) -> f64 {
        self.correlation_time
    }

    /// The driving noise's density 2σ_b²/τ, rad²/s³ (Eq. N2).
    #[must_use]
    pub fn psd(&self) -> f64 {
        2.0 * self.sigma * self.sigma / self.correlation_time
    }

    /// The variance added over an interval `dt` (Eq. N3), rad²/s².
    #[must_use]
    pub fn step_variance(&self, dt: f64) -> f64 {
        // −expm1 keeps the digits when Δt ≪ τ (1 − e^{−x} ≈ x).
        self.sigma * self.sigma * -(-2.0 * dt / self.correlation_time).exp_m1()
    }
}

/// The noise of each gyro, as a data sheet states it (module docs). All values SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct GyroNoise {
    /// Angle random walk N, rad/√s.
    angle_random_walk: f64,
    /// Bias instability, when modelled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bias_instability: Option<BiasInstability>,
    /// Rate random walk K, rad/s/√s, when modelled.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate_random_walk: Option<f64>,
    /// (σ, Δt) when the noise was stated as a 1σ at an interval: at that interval the σ is
    /// the stated one itself, not σ√Δt/√Δt (which may differ in the last digit).
    #[serde(skip)]
    stated_at: Option<(f64, f64)>,
}

fn in_range(
    name: &'static str,
    value: f64,
    unit: f64,
    (lo, hi): (f64, f64),
    expected: &'static str,
) -> Result<f64, ModelError> {
    let display = value / unit;
    // The range in SI, converted as the caller converts its input (v · unit): a limit written
    // in the file's unit (1e6 °/√h) is then inside, which v · unit / unit (1.0000000000000001e6)
    // would not be.
    if value.is_finite() && (lo * unit..=hi * unit).contains(&value) {
        Ok(value)
    } else {
        Err(ModelError::InvalidParameter {
            name,
            value: display,
            expected,
        })
    }
}

impl GyroNoise {
    /// White rate noise of angle random walk `arw` (rad/√s).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] (named `arw_deg_rt_h`, value in °/√h) outside
    /// [`ARW_RANGE_DEG_RT_H`] or not finite.
    pub fn white(arw: f64) -> Result<Self, ModelError> {
        Ok(Self {
            angle_random_walk: in_range(
                "arw_deg_rt_h",
                arw,
                DEG_PER_RT_H,
                ARW_RANGE_DEG_RT_H,
                "an angle random walk from 1e-12 to 1e6 °/√h",
            )?,
            bias_instability: None,
            rate_random_walk: None,
            stated_at: None,
        })
    }

    /// White rate noise stated as the 1σ `sigma` (rad/s) of a rate averaged over
    /// `interval` (s): $N = \sigma\sqrt{\Delta t}$ (Eq. N1).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for a σ (`noise_sigma_deg_h`) or interval
    /// (`sample_interval_s`) that is not finite and > 0, or a density out of range.
    pub fn from_sigma_at_interval(sigma: f64, interval: f64) -> Result<Self, ModelError> {
        if !(sigma.is_finite() && sigma > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "noise_sigma_deg_h",
                value: sigma / DEG_PER_H,
                expected: "a finite 1σ > 0 °/h",
            });
        }
        if !(interval.is_finite() && interval > 0.0) {
            return Err(ModelError::InvalidParameter {
                name: "sample_interval_s",
                value: interval,
                expected: "a finite interval > 0 s",
            });
        }
        let mut n = Self::white(sigma * interval.sqrt())?;
        n.stated_at = Some((sigma, interval));
        Ok(n)
    }

    /// The same noise plus a Gauss-Markov bias of stationary 1σ `sigma` (rad/s) and
    /// correlation time `tau` (s).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] for σ (`bias_instability_deg_h`, °/h) outside
    /// [`BIAS_INSTABILITY_RANGE_DEG_H`] or τ (`bias_correlation_time_s`) outside
    /// [`GAUSS_MARKOV_TAU_RANGE_S`].
    pub fn with_bias_instability(mut self, sigma: f64, tau: f64) -> Result<Self, ModelError> {
        let sigma = in_range(
            "bias_instability_deg_h",
            sigma,
            DEG_PER_H,
            BIAS_INSTABILITY_RANGE_DEG_H,
            "a bias instability from 1e-12 to 1e6 °/h",
        )?;
        let correlation_time = in_range(
            "bias_correlation_time_s",
            tau,
            1.0,
            GAUSS_MARKOV_TAU_RANGE_S,
            "a correlation time from 1 s to 1e16 s",
        )?;
        self.bias_instability = Some(BiasInstability {
            sigma,
            correlation_time,
        });
        Ok(self)
    }

    /// The same noise plus a rate random walk of density `k` (rad/s/√s).
    ///
    /// # Errors
    /// [`ModelError::InvalidParameter`] (`rrw_deg_h_rt_h`, °/h/√h) outside
    /// [`RRW_RANGE_DEG_H_RT_H`] or not finite.
    pub fn with_rate_random_walk(mut self, k: f64) -> Result<Self, ModelError> {
        self.rate_random_walk = Some(in_range(
            "rrw_deg_h_rt_h",
            k,
            DEG_PER_H_PER_RT_H,
            RRW_RANGE_DEG_H_RT_H,
            "a rate random walk from 1e-12 to 1e6 °/h/√h",
        )?);
        Ok(self)
    }

    /// Angle random walk N, rad/√s.
    #[must_use]
    pub fn angle_random_walk(&self) -> f64 {
        self.angle_random_walk
    }

    /// The bias instability, when modelled.
    #[must_use]
    pub fn bias_instability(&self) -> Option<BiasInstability> {
        self.bias_instability
    }

    /// Rate random walk K, rad/s/√s, when modelled.
    #[must_use]
    pub fn rate_random_walk(&self) -> Option<f64> {
        self.rate_random_walk
    }

    /// Whether any noise drives the states (bias instability or rate random walk).
    #[must_use]
    pub fn drives_states(&self) -> bool {
        self.bias_instability.is_some() || self.rate_random_walk.is_some()
    }

    /// The 1σ of a rate averaged over `dt` s (Eq. N1), rad/s.
    #[must_use]
    pub fn sample_sigma(&self, dt: f64) -> f64 {
        match self.stated_at {
            Some((sigma, interval)) if interval == dt => sigma,
            _ => self.angle_random_walk / dt.sqrt(),
        }
    }

    /// The variance this noise adds to each of `states` over an interval `dt` (Eqs. N3, N4;
    /// zero for the states it does not drive), in the order of `states`.
    #[must_use]
    pub fn discrete_process_noise(&self, states: &[State], dt: f64) -> Vec<f64> {
        states
            .iter()
            .map(|s| match s {
                State::BX | State::BY | State::BZ => {
                    self.bias_instability.map_or(0.0, |b| b.step_variance(dt))
                }
                State::Kg0X | State::Kg0Y | State::Kg0Z => {
                    self.rate_random_walk.map_or(0.0, |k| k * k * dt)
                }
                State::PhiX
                | State::PhiY
                | State::PhiZ
                | State::KX
                | State::KY
                | State::KZ
                | State::DSx
                | State::DSy
                | State::DSz
                | State::DOx
                | State::DOy
                | State::DOz
                // The level loop's error is driven by the accelerometers, not the gyros.
                | State::DPhiX
                | State::DPhiZ => 0.0,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// The range's ends, written in the file's units and converted as the scenario converts
    /// them, are inside; just beyond them is not.
    #[test]
    fn range_ends_in_file_units_are_accepted() {
        let (lo, hi) = ARW_RANGE_DEG_RT_H;
        assert!(GyroNoise::white(hi * DEG_PER_RT_H).is_ok());
        assert!(GyroNoise::white(lo * DEG_PER_RT_H).is_ok());
        assert!(GyroNoise::white(hi * 1.000_001 * DEG_PER_RT_H).is_err());
        assert!(GyroNoise::white(lo * 0.999_999 * DEG_PER_RT_H).is_err());
    }

    #[test]
    fn sigma_at_interval_is_a_density() {
        // 0.01 °/h at 1 s is 0.01/60 °/√h; at 0.05 s it is √0.05 as much.
        let n = GyroNoise::from_sigma_at_interval(0.01 * DEG_PER_H, 1.0).unwrap();
        assert!((n.angle_random_walk() / DEG_PER_RT_H - 0.01 / 60.0).abs() < 1e-18);
        assert!((n.sample_sigma(1.0) - 0.01 * DEG_PER_H).abs() < 1e-20);
        let m = GyroNoise::from_sigma_at_interval(0.01 * DEG_PER_H, 0.05).unwrap();
        assert!((m.angle_random_walk() / n.angle_random_walk() - 0.05f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn constructors_refuse_bad_values_naming_the_key() {
        let name = |e: ModelError| match e {
            ModelError::InvalidParameter { name, .. } => name,
            other => panic!("unexpected {other}"),
        };
        assert_eq!(
            name(GyroNoise::white(f64::NAN).unwrap_err()),
            "arw_deg_rt_h"
        );
        assert_eq!(name(GyroNoise::white(-1.0).unwrap_err()), "arw_deg_rt_h");
        assert_eq!(name(GyroNoise::white(0.0).unwrap_err()), "arw_deg_rt_h");
        let w = GyroNoise::white(1e-6).unwrap();
        assert_eq!(
            name(w.with_bias_instability(0.0, 600.0).unwrap_err()),
            "bias_instability_deg_h"
        );
        assert_eq!(
            name(w.with_bias_instability(1e-8, 0.5).unwrap_err()),
            "bias_correlation_time_s"
        );
        assert_eq!(
            name(w.with_rate_random_walk(f64::INFINITY).unwrap_err()),
            "rrw_deg_h_rt_h"
        );
        assert_eq!(
            name(GyroNoise::from_sigma_at_interval(1e-8, 0.0).unwrap_err()),
            "sample_interval_s"
        );
    }

    #[test]
    fn process_noise_goes_to_the_named_states() {
        let n = GyroNoise::white(1e-6)
            .unwrap()
            .with_bias_instability(0.01 * DEG_PER_H, 600.0)
            .unwrap()
            .with_rate_random_walk(1e-3 * DEG_PER_H_PER_RT_H)
            .unwrap();
        let states = crate::gauss_markov::on_printed::STATES;
        let q = n.discrete_process_noise(&states, 1.0);
        for (s, v) in states.iter().zip(&q) {
            let expected = match s {
                State::BX | State::BY | State::BZ => {
                    (0.01 * DEG_PER_H).powi(2) * (1.0 - (-2.0f64 / 600.0).exp())
                }
                State::Kg0X | State::Kg0Y | State::Kg0Z => (1e-3 * DEG_PER_H_PER_RT_H).powi(2),
                _ => 0.0,
            };
            assert!(
                (v - expected).abs() <= 1e-12 * expected,
                "{s:?}: {v} vs {expected}"
            );
        }
        assert!(!GyroNoise::white(1e-6).unwrap().drives_states());
    }

    proptest! {
        /// (N3) composes: two half-intervals of the discrete Gauss-Markov process give the
        /// variance of one whole interval, and the stationary variance is kept.
        #[test]
        fn gauss_markov_steps_compose(tau in 1.0..1e6f64, dt in 1e-3..1e3f64) {
            let b = GyroNoise::white(1e-6).unwrap()
                .with_bias_instability(1e-7, tau).unwrap()
                .bias_instability().unwrap();
            let a = (-dt / (2.0 * tau)).exp();
            let two = a * a * b.step_variance(dt / 2.0) + b.step_variance(dt / 2.0);
            prop_assert!((two - b.step_variance(dt)).abs() <= 1e-12 * b.step_variance(dt));
            let s2 = b.sigma() * b.sigma();
            let kept = (-2.0 * dt / tau).exp() * s2 + b.step_variance(dt);
            prop_assert!((kept - s2).abs() <= 1e-12 * s2);
        }
    }
}
