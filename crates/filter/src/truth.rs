//! Truth simulation: the model's nonlinear equations (for the printed model Eqs. 9-16) with
//! the true values, and noisy gyro outputs.
//!
//! The dynamic states are integrated with the model crate's RK4 step
//! ([`alignlab_model::rk4_step`] on f64) with [`FilterSetup::truth_substeps`] steps per
//! sample interval. The outputs are $y_k = h(X(t_k), t_k) + v_k$, $v_k \sim N(0, \sigma^2 I)$
//! (one entry per output of the model), with σ = [`FilterSetup::noise_sigma`].
//!
//! Process noise ([`FilterSetup::process_noise_over`]: the gyro noise's bias instability
//! and rate random walk, and any white `process_noise_psd`) enters the truth as it enters
//! the filter and the bound: at the end of each sample interval every state i receives
//! $w_{k,i} \sim N(0, Q_{ii})$ with the same discrete $Q$ the filter adds (for a
//! Gauss-Markov bias that is its exact discretisation, Eq. N3 of the model crate's `noise`
//! module; the O(qΔt²) correlation the noise would build with φy inside one interval is left
//! out of both). [`simulate_truth`] is the nominal truth without it (the linearisation point
//! of the bound and the consider analysis); [`simulate_noisy_truth`] draws one realisation.
//!
//! Random numbers: every run `r` of a Monte Carlo with seed `s` draws from its own ChaCha8
//! stream, `ChaCha8Rng::seed_from_u64(s)` with `set_stream(r)`, in the fixed order
//! (k = 1..N, then the outputs in the model's order: ΔIx then ΔIz). A run's numbers therefore
//! depend on (s, r) only, never on the thread that computes it or on the machine.

use crate::error::FilterError;
use crate::fixed;
use crate::frame::{FrameStates, VirtualFrame};
use crate::scenario::{FilterSetup, TransportFrame};
use alignlab_model::{AlignmentModel, rk4_step, with_model};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;
use serde::ser::{SerializeStruct, Serializer};

/// The true state and the noise-free outputs of one run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TruthTrajectory {
    /// Times $t_0 = 0, t_1, \dots, t_N$, s.
    pub times: Vec<f64>,
    /// The physical state X(t) (frame p, model order) at each of [`Self::times`].
    pub states: Vec<Vec<f64>>,
    /// Noise-free outputs $h(X(t_k), t_k)$ at $t_1 \dots t_N$ (model order, rad/s).
    pub outputs: Vec<Vec<f64>>,
}

impl TruthTrajectory {
    /// The true state at the last sample.
    #[must_use]
    pub fn final_state(&self) -> &[f64] {
        self.states.last().expect("a trajectory has at least t0")
    }
}

/// Simulate the truth of `scenario` (validated first).
///
/// # Errors
/// Any [`FilterSetup::validate`] error; [`FilterError::MissingState`] for the gyro-axes
/// transport frame on a model without the frame's states; [`FilterError::NonFinite`] if the
/// integration produces a NaN (it cannot for finite inputs of moderate size, but it is
/// checked).
pub fn simulate_truth(scenario: &FilterSetup) -> Result<TruthTrajectory, FilterError> {
    scenario.validate()?;
    let frame = match scenario.transport_frame {
        TransportFrame::Platform => None,
        TransportFrame::GyroAxes => {
            let at = FrameStates::of(scenario.model.states())?;
            Some((at, VirtualFrame::gyro_axes(&at, &scenario.truth)))
        }
    };
    with_model!(&scenario.model, |m| simulate(
        &m,
        scenario,
        frame.as_ref(),
        None
    ))
}

/// One realisation of the truth of `scenario` with its process noise drawn from `rng`, per
/// sample k = 1..N, the states in the model's order (only states with a non-zero variance
/// draw). Without process noise it is [`simulate_truth`] and draws nothing.
///
/// # Errors
/// As [`simulate_truth`].
pub fn simulate_noisy_truth(
    scenario: &FilterSetup,
    rng: &mut ChaCha8Rng,
) -> Result<TruthTrajectory, FilterError> {
    let frame = match scenario.transport_frame {
        TransportFrame::Platform => None,
        TransportFrame::GyroAxes => {
            let at = FrameStates::of(scenario.model.states())?;
            Some((at, VirtualFrame::gyro_axes(&at, &scenario.truth)))
        }
    };
    let q = scenario.process_noise_over(scenario.sample_interval);
    with_model!(&scenario.model, |m| simulate(
        &m,
        scenario,
        frame.as_ref(),
        Some((q.as_slice(), &mut *rng))
    ))
}

fn simulate<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    scenario: &FilterSetup,
    frame: Option<&(FrameStates, VirtualFrame)>,
    mut process: Option<(&[f64], &mut ChaCha8Rng)>,
) -> Result<TruthTrajectory, FilterError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    // The platform frame is the identity frame: turning by θ = 0 (kept as arithmetic so
    // the numbers are those of the identity transformation).
    let identity = FrameStates::of(scenario.model.states())
        .ok()
        .map(|at| (at, VirtualFrame::identity()));
    let frame = frame.or(identity.as_ref());
    let n = scenario.sample_count();
    let dt = scenario.sample_interval;
    let m = scenario.truth_substeps;
    let h = dt / m as f64;
    // Integrate in the frame in which the model's equations hold; report the physical (p)
    // state.
    let mut x: [f64; NX] = fixed("truth", &scenario.truth)?;
    if let Some((at, f)) = frame {
        f.to_virtual_in_place(at, &mut x);
    }
    let mut times = Vec::with_capacity(n + 1);
    let mut states = Vec::with_capacity(n + 1);
    let mut outputs = Vec::with_capacity(n);
    times.push(0.0);
    states.push(scenario.truth.clone());
    for k in 1..=n {
        let t0 = (k - 1) as f64 * dt;
        for j in 0..m {
            rk4_step(model, &mut x, t0 + j as f64 * h, h);
        }
        if let Some((q, rng)) = process.as_mut() {
            for (xi, &qi) in x.iter_mut().zip(q.iter()) {
                if qi > 0.0 {
                    let a: f64 = StandardNormal.sample(*rng);
                    *xi += qi.sqrt() * a;
                }
            }
        }
        let t = k as f64 * dt;
        let mut xp = x;
        if let Some((at, f)) = frame {
            f.to_platform_in_place(at, &mut xp);
        }
        let y = model.outputs(&xp, &model.kinematics(t));
        if !(xp.iter().all(|v| v.is_finite()) && y.iter().all(|v| v.is_finite())) {
            return Err(FilterError::NonFinite {
                what: "truth state",
                time_s: t,
            });
        }
        times.push(t);
        states.push(xp.to_vec());
        outputs.push(y.to_vec());
    }
    Ok(TruthTrajectory {
        times,
        states,
        outputs,
    })
}

/// Sampled gyro outputs $y_k$ at $t_1 \dots t_N$: one row of the model's outputs per sample
/// (stored flat; serialised as `{"times": [...], "values": [[ΔIx, ΔIz], ...]}`).
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    /// Sample times, s.
    pub times: Vec<f64>,
    /// Outputs per sample.
    outputs: usize,
    /// The rows, flat, rad/s.
    values: Vec<f64>,
}

impl Measurements {
    /// Measurements at `times` with one row of `outputs` values per sample in `rows`.
    ///
    /// # Errors
    /// [`FilterError::MeasurementCount`] when there is not one row per time;
    /// [`FilterError::WrongLength`] for a row that does not have `outputs` (≥ 1) values.
    pub fn new(times: Vec<f64>, outputs: usize, rows: &[Vec<f64>]) -> Result<Self, FilterError> {
        if rows.len() != times.len() {
            return Err(FilterError::MeasurementCount {
                expected: times.len(),
                found: rows.len(),
            });
        }
        let mut values = Vec::with_capacity(rows.len() * outputs);
        for r in rows {
            if outputs == 0 || r.len() != outputs {
                return Err(FilterError::WrongLength {
                    key: "measurement value".into(),
                    expected: outputs.max(1),
                    found: r.len(),
                });
            }
            values.extend_from_slice(r);
        }
        Ok(Self {
            times,
            outputs,
            values,
        })
    }

    /// Number of outputs per sample.
    #[must_use]
    pub fn output_count(&self) -> usize {
        self.outputs
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The outputs of sample `k` (model order), rad/s.
    ///
    /// # Panics
    /// If `k` is not below [`Self::len`].
    #[must_use]
    pub fn value(&self, k: usize) -> &[f64] {
        &self.values[k * self.outputs..(k + 1) * self.outputs]
    }

    /// The samples' outputs in time order.
    pub fn values(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.values.chunks_exact(self.outputs.max(1))
    }
}

impl Serialize for Measurements {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let rows: Vec<&[f64]> = self.values().collect();
        let mut st = s.serialize_struct("Measurements", 2)?;
        st.serialize_field("times", &self.times)?;
        st.serialize_field("values", &rows)?;
        st.end()
    }
}

/// The random stream of run `run` of a Monte Carlo seeded with `seed`.
#[must_use]
pub fn run_rng(seed: u64, run: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(run);
    rng
}

/// The number of outputs of a truth (that of its model; 0 for a truth without samples).
fn output_count(truth: &TruthTrajectory) -> usize {
    truth.outputs.first().map_or(0, Vec::len)
}

/// The truth's outputs plus white noise of 1σ `noise_sigma` drawn from `rng` (per sample,
/// the outputs in order).
#[must_use]
pub fn measure(truth: &TruthTrajectory, noise_sigma: f64, rng: &mut ChaCha8Rng) -> Measurements {
    let outputs = output_count(truth);
    let mut values = Vec::with_capacity(truth.outputs.len() * outputs);
    for y in &truth.outputs {
        for v in y {
            let a: f64 = StandardNormal.sample(rng);
            values.push(v + noise_sigma * a);
        }
    }
    Measurements {
        times: truth.times[1..].to_vec(),
        outputs,
        values,
    }
}

/// The noise-free measurements (the truth's outputs), for consider and bias checks.
#[must_use]
pub fn noise_free(truth: &TruthTrajectory) -> Measurements {
    Measurements {
        times: truth.times[1..].to_vec(),
        outputs: output_count(truth),
        values: truth.outputs.concat(),
    }
}
