//! Truth simulation: the nonlinear model (Eqs. 9-16) with the true coefficients, and noisy
//! gyro outputs.
//!
//! The misalignments are integrated with the shared RK4 step
//! ([`alignlab_sensitivity::rk4_step`] on f64) with [`FilterScenario::truth_substeps`] steps per
//! sample interval. The outputs are $y_k = h(X(t_k), t_k) + v_k$, $v_k \sim N(0, \sigma^2 I_2)$,
//! with σ = [`FilterScenario::noise_sigma`].
//!
//! Random numbers: every run `r` of a Monte Carlo with seed `s` draws from its own ChaCha8
//! stream, `ChaCha8Rng::seed_from_u64(s)` with `set_stream(r)`, in the fixed order
//! (k = 1..N, ΔIx then ΔIz). A run's numbers therefore depend on (s, r) only, never on the
//! thread that computes it or on the machine.

use crate::error::FilterError;
use crate::frame::VirtualFrame;
use crate::scenario::{FilterScenario, TransportFrame};
use alignlab_model::{N_OUTPUTS, N_STATES};
use alignlab_sensitivity::rk4_step;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// The true state and the noise-free outputs of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthTrajectory {
    /// Times $t_0 = 0, t_1, \dots, t_N$, s.
    pub times: Vec<f64>,
    /// The physical state X(t) (frame p) at each of [`Self::times`].
    pub states: Vec<[f64; N_STATES]>,
    /// Noise-free outputs $h(X(t_k), t_k)$ at $t_1 \dots t_N$ (rad/s).
    pub outputs: Vec<[f64; N_OUTPUTS]>,
}

impl TruthTrajectory {
    /// The true state at the last sample.
    #[must_use]
    pub fn final_state(&self) -> [f64; N_STATES] {
        *self.states.last().expect("a trajectory has at least t0")
    }
}

/// Simulate the truth of `scenario` (validated first).
///
/// # Errors
/// Any [`FilterScenario::validate`] error; [`FilterError::NonFinite`] if the integration
/// produces a NaN (it cannot for finite inputs of moderate size, but it is checked).
pub fn simulate_truth(scenario: &FilterScenario) -> Result<TruthTrajectory, FilterError> {
    scenario.validate()?;
    let model = &scenario.model;
    let frame = match scenario.transport_frame {
        TransportFrame::Platform => VirtualFrame::identity(),
        TransportFrame::GyroAxes => VirtualFrame::gyro_axes(&scenario.truth),
    };
    let n = scenario.sample_count();
    let dt = scenario.sample_interval;
    let m = scenario.truth_substeps;
    let h = dt / m as f64;
    // Integrate in the frame in which Eqs. 9-12 hold; report the physical (p) state.
    let mut x = frame.to_virtual(&scenario.truth);
    let mut times = Vec::with_capacity(n + 1);
    let mut states = Vec::with_capacity(n + 1);
    let mut outputs = Vec::with_capacity(n);
    times.push(0.0);
    states.push(scenario.truth);
    for k in 1..=n {
        let t0 = (k - 1) as f64 * dt;
        for j in 0..m {
            rk4_step(model, &mut x, t0 + j as f64 * h, h);
        }
        let t = k as f64 * dt;
        let xp = frame.to_platform(&x);
        let y = model.current_error(&xp, t);
        if !(xp.iter().all(|v| v.is_finite()) && y.iter().all(|v| v.is_finite())) {
            return Err(FilterError::NonFinite {
                what: "truth state",
                time_s: t,
            });
        }
        times.push(t);
        states.push(xp);
        outputs.push(y);
    }
    Ok(TruthTrajectory {
        times,
        states,
        outputs,
    })
}

/// Sampled gyro outputs $y_k$ at $t_1 \dots t_N$.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measurements {
    /// Sample times, s.
    pub times: Vec<f64>,
    /// [ΔIx, ΔIz] at each time, rad/s.
    pub values: Vec<[f64; N_OUTPUTS]>,
}

/// The random stream of run `run` of a Monte Carlo seeded with `seed`.
#[must_use]
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// The truth's outputs plus white noise of 1σ `noise_sigma` drawn from `rng`.
#[must_use]
pub fn measure(truth: &TruthTrajectory, noise_sigma: f64, rng: &mut ChaCha8Rng) -> Measurements {
    let values = truth
        .outputs
        .iter()
        .map(|y| {
            let a: f64 = StandardNormal.sample(rng);
            let b: f64 = StandardNormal.sample(rng);
            [y[0] + noise_sigma * a, y[1] + noise_sigma * b]
        })
        .collect();
    Measurements {
        times: truth.times[1..].to_vec(),
        values,
    }
}

/// The noise-free measurements (the truth's outputs), for consider and bias checks.
#[must_use]
pub fn noise_free(truth: &TruthTrajectory) -> Measurements {
    Measurements {
        times: truth.times[1..].to_vec(),
        values: truth.outputs.clone(),
    }
}
