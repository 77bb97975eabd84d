//! State and trajectory-sensitivity integration (Eqs. 23, 26) and the output sensitivity
//! (Eq. 25) at the output times.
//!
//! # The augmented system
//! Only the three misalignments have dynamics; the twelve coefficients are constant. With
//! $X_0 = (x_0, a_0)$ the nominal point at t = 0, the full sensitivity
//! $S(t) = \partial x(t)/\partial X_0$ (3 × 15) holds the transition matrix
//! $\Phi(t) = \partial x(t)/\partial x_0$ in its first three columns and the trajectory
//! sensitivity $\Lambda(t) = \partial x(t)/\partial a$ (Eq. 23) in the other twelve:
//!
//! $$ \dot x = f(x, a_0, t), \qquad
//!    \dot S = \frac{\partial f}{\partial x} S + \Big[\,0_{3\times3}\ \Big|\
//!    \frac{\partial f}{\partial a}\Big], \qquad S(0) = [\,I_3 \mid 0_{3\times12}\,]
//!    \quad (23, 26) $$
//!
//! so the system is 3 × 16 (state and 15 sensitivity columns), not 15 × 15. It is smaller
//! still: ∂f/∂a has non-zero columns only for $k_y, k_{g0y}, \Delta_{sy}, \Delta_{oy}$
//! (Eq. 12), so the other eight columns of S stay exactly zero and the integrated system is
//! 3 × 8 (state, transition matrix, four forced columns; see [`crate::tangent`]).
//! The output sensitivity (Eq. 25, extended by the three initial-misalignment columns) is
//!
//! $$ \Sigma(t) = \frac{\partial h}{\partial x} S(t) + \Big[\,0 \ \Big|\
//!    \frac{\partial h}{\partial a}\Big] \in \mathbb{R}^{2\times15}, \quad (25) $$
//!
//! with the Jacobians evaluated on the nominal trajectory $(x(t), a_0)$.
//!
//! # Discretisation
//! Classic fixed-step RK4 on the augmented system, with step
//! $h = \Delta t_{\text{out}} / n_{\text{sub}}$ (the output interval divided by the number of
//! substeps). RK4 applied to the augmented system is exactly the derivative of RK4 applied to
//! x alone (each stage of the variational equation is the derivative of the state's stage),
//! so Σ is the exact derivative of the simulated output — what the finite-difference tests
//! check. Integration starts at t = 0 (where $X_0$ is defined); a window starting later is
//! reached by a lead-in of equal steps no longer than h, without outputs.
//!
//! [`SensitivityProblem::convergence_check`] repeats the run with the step halved and reports
//! the largest change of Σ relative to the size of its column,
//!
//! $$ \max_j \frac{\max_{k,i} |\Sigma^{h}_{ij}(t_k) - \Sigma^{h/2}_{ij}(t_k)|}
//!    {\max_{k,i} |\Sigma^{h/2}_{ij}(t_k)|}, $$
//!
//! column-wise because the columns carry different units and a single Σ entry passing
//! through zero would make an entry-wise ratio meaningless.

use crate::characteristic::{
    CharacteristicNorm, ColumnSquares, default_prior_sigma, ranking, scaled_characteristic,
};
use crate::error::SensitivityError;
use crate::result::{ConvergenceCheck, IntegrationReport, SensitivityResult, SensitivitySeries};
use alignlab_model::{AlignmentModel, Midpoint, PlatformModel, Propagator, State, with_model};
use nalgebra::{DMatrixView, Dyn};
use serde::{Deserialize, Serialize};

/// Output sensitivity at one time: outputs × states, columns in the model's order (a view
/// of the integrator's fixed-size matrix).
pub type OutputSensitivity<'a> = DMatrixView<'a, f64>;

/// Default RK4 substeps per output interval (0.5 s steps at 1 Hz). Scheme II's convergence
/// check then reports a relative change of Σ of 5e-10 (8.7e-9 with one substep).
pub const DEFAULT_SUBSTEPS: usize = 2;
/// Default output sampling interval, s (the paper's 1 Hz).
pub const DEFAULT_SAMPLE_INTERVAL_S: f64 = 1.0;
/// How far ahead the end of the revolutions is searched for, s (one day).
pub const REVOLUTION_SEARCH_LIMIT_S: f64 = 86_400.0;
/// The most output samples one analysis may request.
pub const MAX_SAMPLES: u64 = 10_000_000;
/// The most RK4 steps one analysis may request.
pub const MAX_STEPS: u64 = 200_000_000;

/// Where the output window ends.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindowEnd {
    /// At this time, s.
    AtTime(f64),
    /// When the platform has turned through this many revolutions (1.0 = the paper's run).
    AfterRevolutions(f64),
}

/// The time window of the outputs: samples at `start_s`, `start_s + Δt`, … up to the end.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct OutputWindow {
    /// First output time, s (≥ 0; outputs start here, integration always starts at 0).
    pub start_s: f64,
    /// Where the window ends.
    pub end: WindowEnd,
}

impl Default for OutputWindow {
    /// 0 s to the end of one revolution.
    fn default() -> Self {
        Self {
            start_s: 0.0,
            end: WindowEnd::AfterRevolutions(1.0),
        }
    }
}

/// Everything an output-sensitivity analysis needs besides the model. All SI; per-state
/// vectors in the model's order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensitivityConfig {
    /// The nominal point $X_0$ (initial misalignments and $a_0$). Default 0.
    pub nominal: Vec<f64>,
    /// Output sampling interval, s. Default 1 s.
    pub sample_interval_s: f64,
    /// Output window. Default 0 s to the end of one revolution.
    pub window: OutputWindow,
    /// RK4 steps per sampling interval. Default [`DEFAULT_SUBSTEPS`].
    pub substeps: usize,
    /// A-priori 1σ of each state, for the scaled characteristic. Default
    /// [`default_prior_sigma`].
    pub prior_sigma: Vec<f64>,
    /// Which norm the characteristic uses. Default [`CharacteristicNorm::SampleSum`].
    pub norm: CharacteristicNorm,
}

impl SensitivityConfig {
    /// The defaults for a model whose states are `states`: nominal point 0, 1 s sampling,
    /// 0 s to the end of one revolution, [`DEFAULT_SUBSTEPS`],
    /// [`default_prior_sigma`], [`CharacteristicNorm::SampleSum`].
    #[must_use]
    pub fn new(states: &[State]) -> Self {
        Self {
            nominal: vec![0.0; states.len()],
            sample_interval_s: DEFAULT_SAMPLE_INTERVAL_S,
            window: OutputWindow::default(),
            substeps: DEFAULT_SUBSTEPS,
            prior_sigma: default_prior_sigma(states),
            norm: CharacteristicNorm::default(),
        }
    }
}

/// The resolved output times and integration step (validated).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OutputGrid {
    start_s: f64,
    interval_s: f64,
    samples: usize,
    substeps: usize,
}

impl OutputGrid {
    /// `samples` outputs at `start_s + k·interval_s`, k = 0 … samples − 1, integrated with
    /// `substeps` RK4 steps per interval.
    ///
    /// # Errors
    /// A negative or non-finite start, a non-positive or non-finite interval, fewer than two
    /// samples (an empty window), zero substeps, or more than [`MAX_SAMPLES`] samples or
    /// [`MAX_STEPS`] steps.
    pub fn new(
        start_s: f64,
        interval_s: f64,
        samples: usize,
        substeps: usize,
    ) -> Result<Self, SensitivityError> {
        if !(interval_s.is_finite() && interval_s > 0.0) {
            return Err(SensitivityError::InvalidValue {
                key: "sample_interval_s".into(),
                expected: "a finite interval > 0 s",
                found: interval_s,
            });
        }
        if !(start_s.is_finite() && start_s >= 0.0) {
            return Err(SensitivityError::InvalidValue {
                key: "window.start_s".into(),
                expected: "a finite time ≥ 0 s",
                found: start_s,
            });
        }
        if substeps == 0 {
            return Err(SensitivityError::InvalidCount {
                key: "substeps",
                expected: "at least 1 RK4 step per sampling interval",
                found: 0,
            });
        }
        if samples < 2 {
            return Err(SensitivityError::EmptyWindow {
                start_s,
                end_s: start_s + interval_s * samples.saturating_sub(1) as f64,
            });
        }
        let grid = Self {
            start_s,
            interval_s,
            samples,
            substeps,
        };
        if samples as u64 > MAX_SAMPLES {
            return Err(SensitivityError::TooLarge {
                key: "output samples",
                expected: MAX_SAMPLES,
                found: samples as u64,
            });
        }
        let steps = grid.total_steps();
        if steps > MAX_STEPS as f64 {
            return Err(SensitivityError::TooLarge {
                key: "integration steps",
                expected: MAX_STEPS,
                // Saturating conversion: the count may not fit.
                found: steps.min(u64::MAX as f64) as u64,
            });
        }
        Ok(grid)
    }

    /// The grid of `window` on the profile of `model`: samples every `interval_s` from the
    /// window start up to the last sample not after its end (a sample within 1e-9 of an
    /// interval of the end counts, so 0 … 360 s at 1 s gives 361 samples despite the
    /// round-off of a computed revolution time).
    ///
    /// # Errors
    /// As [`OutputGrid::new`]; a window end before or at its start
    /// ([`SensitivityError::EmptyWindow`]); a non-finite end or revolution count; a profile
    /// that does not complete the revolutions within [`REVOLUTION_SEARCH_LIMIT_S`].
    pub fn from_window(
        model: &PlatformModel,
        window: &OutputWindow,
        interval_s: f64,
        substeps: usize,
    ) -> Result<Self, SensitivityError> {
        let end_s = match window.end {
            WindowEnd::AtTime(t) => {
                if !t.is_finite() {
                    return Err(SensitivityError::InvalidValue {
                        key: "window.end_s".into(),
                        expected: "a finite time > window.start_s",
                        found: t,
                    });
                }
                t
            }
            WindowEnd::AfterRevolutions(n) => model
                .profile
                .time_to_revolutions(n, REVOLUTION_SEARCH_LIMIT_S)?,
        };
        // Check the pieces first so that the error names the bad input, not the count.
        Self::new(window.start_s, interval_s, 2, substeps)?;
        if end_s <= window.start_s {
            return Err(SensitivityError::EmptyWindow {
                start_s: window.start_s,
                end_s,
            });
        }
        let intervals = ((end_s - window.start_s) / interval_s + 1e-9).floor();
        if intervals + 1.0 > MAX_SAMPLES as f64 {
            return Err(SensitivityError::TooLarge {
                key: "output samples",
                expected: MAX_SAMPLES,
                found: (intervals + 1.0).min(u64::MAX as f64) as u64,
            });
        }
        if intervals < 1.0 {
            return Err(SensitivityError::EmptyWindow {
                start_s: window.start_s,
                end_s,
            });
        }
        Self::new(window.start_s, interval_s, intervals as usize + 1, substeps)
    }

    /// First output time, s.
    #[must_use]
    pub fn start_s(&self) -> f64 {
        self.start_s
    }

    /// Last output time, s.
    #[must_use]
    pub fn end_s(&self) -> f64 {
        self.time(self.samples - 1)
    }

    /// Output sampling interval, s.
    #[must_use]
    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// Number of output times (including the first).
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// RK4 steps per sampling interval.
    #[must_use]
    pub fn substeps(&self) -> usize {
        self.substeps
    }

    /// The RK4 step, s.
    #[must_use]
    pub fn step_s(&self) -> f64 {
        self.interval_s / self.substeps as f64
    }

    /// The k-th output time, s.
    #[must_use]
    pub fn time(&self, k: usize) -> f64 {
        self.start_s + k as f64 * self.interval_s
    }

    /// The output times.
    pub fn times(&self) -> impl ExactSizeIterator<Item = f64> + '_ {
        (0..self.samples).map(|k| self.time(k))
    }

    /// The same grid with `substeps` RK4 steps per interval.
    ///
    /// # Errors
    /// As [`OutputGrid::new`].
    pub fn with_substeps(&self, substeps: usize) -> Result<Self, SensitivityError> {
        Self::new(self.start_s, self.interval_s, self.samples, substeps)
    }

    fn lead_in_steps(&self) -> usize {
        if self.start_s > 0.0 {
            (self.start_s / self.step_s()).ceil().max(1.0) as usize
        } else {
            0
        }
    }

    fn total_steps(&self) -> f64 {
        let lead = if self.start_s > 0.0 {
            (self.start_s / self.step_s()).ceil()
        } else {
            0.0
        };
        lead + (self.samples - 1) as f64 * self.substeps as f64
    }
}

/// Check that the nominal point has one finite entry per state of the model, naming the
/// first that is not finite.
///
/// # Errors
/// [`SensitivityError::InvalidValue`] with key `nominal.<state name>`;
/// [`SensitivityError::InvalidCount`] for a vector of the wrong length.
pub fn check_nominal(states: &[State], nominal: &[f64]) -> Result<(), SensitivityError> {
    check_finite_states("nominal", states, nominal, "a finite number (SI)")
}

/// A model-sized vector from `base` with the named entries replaced: how a nominal point or
/// a prior map given by state names (`phi_y = 0.01`, `d_ox = 2.9e-4`, SI) becomes
/// [`SensitivityConfig::nominal`] or [`SensitivityConfig::prior_sigma`]. `what` names the map
/// in errors (`nominal`, `prior_sigma`); `states` are the model's.
///
/// # Errors
/// An unknown state name ([`SensitivityError::Model`]), a name given twice or a
/// non-finite value ([`SensitivityError::InvalidValue`]), a `base` of the wrong length.
pub fn state_vector_from_names<'a>(
    what: &str,
    states: &[State],
    base: Vec<f64>,
    entries: impl IntoIterator<Item = (&'a str, f64)>,
) -> Result<Vec<f64>, SensitivityError> {
    check_length(what, states, &base)?;
    let mut out = base;
    let mut seen = vec![false; states.len()];
    for (name, value) in entries {
        let s = State::from_name_in(name, states)?;
        let j = alignlab_model::state::position(states, s).unwrap_or_default();
        if seen[j] {
            return Err(SensitivityError::InvalidValue {
                key: format!("{what}.{name}"),
                expected: "each state at most once",
                found: value,
            });
        }
        seen[j] = true;
        out[j] = value;
    }
    check_finite_states(what, states, &out, "a finite number (SI)")?;
    Ok(out)
}

fn check_length(what: &str, states: &[State], values: &[f64]) -> Result<(), SensitivityError> {
    if values.len() == states.len() {
        Ok(())
    } else {
        Err(SensitivityError::InvalidLength {
            key: what.to_owned(),
            expected: states.len(),
            found: values.len(),
        })
    }
}

pub(crate) fn check_finite_states(
    what: &str,
    states: &[State],
    values: &[f64],
    expected: &'static str,
) -> Result<(), SensitivityError> {
    check_length(what, states, values)?;
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(SensitivityError::InvalidValue {
            key: format!("{what}.{}", states[i].name()),
            expected,
            found: values[i],
        }),
    }
}

/// Integrate the state and its sensitivities over `grid` from the nominal point `nominal`
/// (at t = 0, the model's order) and call `visit(t, y, Σ)` at every output time, in order:
/// y = h(X(t), t) the nominal outputs (rad/s), Σ the outputs × states output sensitivity
/// (Eq. 25).
///
/// Allocation-free: the hot path for Fisher information ($\sum_k \Sigma_k^T R^{-1}\Sigma_k$),
/// characteristics and sweeps.
///
/// # Errors
/// A nominal of the wrong length or with a non-finite entry (checked before any work); a
/// state or Σ that overflows to a non-finite value ([`SensitivityError::NonFinite`]), after
/// which `visit` is not called again.
pub fn for_each_output_sensitivity<V>(
    model: &PlatformModel,
    nominal: &[f64],
    grid: &OutputGrid,
    visit: V,
) -> Result<(), SensitivityError>
where
    V: FnMut(f64, &[f64], &OutputSensitivity<'_>),
{
    check_nominal(model.states(), nominal)?;
    with_model!(model, |m| for_each_output_sensitivity_of(
        &m, nominal, grid, visit
    ))
}

/// [`for_each_output_sensitivity`] for a concrete model.
///
/// # Errors
/// As [`for_each_output_sensitivity`].
pub fn for_each_output_sensitivity_of<
    M,
    V,
    const NX: usize,
    const NY: usize,
    const ND: usize,
    const NA: usize,
>(
    model: &M,
    nominal: &[f64],
    grid: &OutputGrid,
    mut visit: V,
) -> Result<(), SensitivityError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
    V: FnMut(f64, &[f64], &OutputSensitivity<'_>),
{
    check_nominal(&M::STATES, nominal)?;
    let nominal: [f64; NX] = std::array::from_fn(|i| nominal[i]);
    let integ = Propagator::new(model, &nominal, Midpoint::Exact);
    let tt = model.turntable();
    let mut z = integ.initial();
    let mut kin = tt.at(0.0);
    // Lead-in from t = 0 to the window start, no outputs.
    let lead = grid.lead_in_steps();
    for m in 0..lead {
        let t0 = grid.start_s * m as f64 / lead as f64;
        let t1 = if m + 1 == lead {
            grid.start_s
        } else {
            grid.start_s * (m + 1) as f64 / lead as f64
        };
        kin = integ.step(&mut z, &kin, t0, t1);
    }
    let h = grid.step_s();
    let emit = |z: &alignlab_model::Augmented<ND, NA>,
                kin: &alignlab_model::Kinematics,
                t: f64,
                visit: &mut V| {
        let (y, sigma) = integ.output(z, kin);
        if !z.x.iter().all(|v| v.is_finite()) {
            return Err(SensitivityError::NonFinite {
                key: "dynamic state",
                time_s: t,
            });
        }
        if !(y.iter().all(|v| v.is_finite()) && sigma.iter().all(|v| v.is_finite())) {
            return Err(SensitivityError::NonFinite {
                key: "output sensitivity",
                time_s: t,
            });
        }
        let view = OutputSensitivity::from_slice_generic(sigma.as_slice(), Dyn(NY), Dyn(NX));
        visit(t, &y, &view);
        Ok(())
    };
    emit(&z, &kin, grid.start_s, &mut visit)?;
    for k in 1..grid.samples {
        let t_prev = grid.time(k - 1);
        let t_next = grid.time(k);
        for m in 0..grid.substeps {
            let t0 = t_prev + m as f64 * h;
            let t1 = if m + 1 == grid.substeps {
                t_next
            } else {
                t_prev + (m + 1) as f64 * h
            };
            kin = integ.step(&mut z, &kin, t0, t1);
        }
        emit(&z, &kin, t_next, &mut visit)?;
    }
    Ok(())
}

/// A validated output-sensitivity analysis: model, nominal point, output grid and the
/// characteristic's options. Build once, run as often as needed.
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivityProblem {
    model: PlatformModel,
    nominal: Vec<f64>,
    grid: OutputGrid,
    prior_sigma: Vec<f64>,
    norm: CharacteristicNorm,
}

impl SensitivityProblem {
    /// Validate `config` against `model` and resolve the output window.
    ///
    /// # Errors
    /// Nominal or prior vectors not of the model's size; non-finite nominal entries; a
    /// non-finite or negative prior 1σ; every error of [`OutputGrid::from_window`].
    pub fn new(model: PlatformModel, config: &SensitivityConfig) -> Result<Self, SensitivityError> {
        let states = model.states();
        check_nominal(states, &config.nominal)?;
        check_finite_states(
            "prior_sigma",
            states,
            &config.prior_sigma,
            "a finite 1σ ≥ 0 (SI)",
        )?;
        if let Some(i) = config.prior_sigma.iter().position(|v| *v < 0.0) {
            return Err(SensitivityError::InvalidValue {
                key: format!("prior_sigma.{}", states[i].name()),
                expected: "a finite 1σ ≥ 0 (SI)",
                found: config.prior_sigma[i],
            });
        }
        let grid = OutputGrid::from_window(
            &model,
            &config.window,
            config.sample_interval_s,
            config.substeps,
        )?;
        Ok(Self {
            model,
            nominal: config.nominal.clone(),
            grid,
            prior_sigma: config.prior_sigma.clone(),
            norm: config.norm,
        })
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &PlatformModel {
        &self.model
    }

    /// The nominal point X₀, the model's order.
    #[must_use]
    pub fn nominal(&self) -> &[f64] {
        &self.nominal
    }

    /// The resolved output grid.
    #[must_use]
    pub fn grid(&self) -> &OutputGrid {
        &self.grid
    }

    /// The a-priori 1σ used by the scaled characteristic.
    #[must_use]
    pub fn prior_sigma(&self) -> &[f64] {
        &self.prior_sigma
    }

    /// The characteristic's norm.
    #[must_use]
    pub fn norm(&self) -> CharacteristicNorm {
        self.norm
    }

    /// [`for_each_output_sensitivity`] on this problem's grid.
    ///
    /// # Errors
    /// [`SensitivityError::NonFinite`] if the integration overflows.
    pub fn for_each_output_sensitivity<V>(&self, visit: V) -> Result<(), SensitivityError>
    where
        V: FnMut(f64, &[f64], &OutputSensitivity<'_>),
    {
        for_each_output_sensitivity(&self.model, &self.nominal, &self.grid, visit)
    }

    /// The raw characteristic of each state (this problem's norm), without storing the
    /// series.
    ///
    /// # Errors
    /// [`SensitivityError::NonFinite`] if the integration overflows.
    pub fn characteristic(&self) -> Result<Vec<f64>, SensitivityError> {
        let mut acc = ColumnSquares::default();
        self.for_each_output_sensitivity(|_, _, sigma| acc.add(sigma))?;
        Ok(acc.characteristic(self.norm, self.grid.interval_s))
    }

    /// Run the analysis into `series`, reusing its allocations (the workspace for hot
    /// loops that need the whole time series).
    ///
    /// # Errors
    /// [`SensitivityError::NonFinite`] if the integration overflows (`series` then holds
    /// the samples before it).
    pub fn evaluate_into(&self, series: &mut SensitivitySeries) -> Result<(), SensitivityError> {
        series.clear(
            self.model.states(),
            self.model.outputs(),
            self.grid.interval_s,
            self.grid.step_s(),
            self.grid.samples,
        );
        self.for_each_output_sensitivity(|t, y, sigma| series.push(t, y, sigma))
    }

    /// Run the analysis and return the series.
    ///
    /// # Errors
    /// As [`SensitivityProblem::evaluate_into`].
    pub fn evaluate(&self) -> Result<SensitivitySeries, SensitivityError> {
        let mut series = SensitivitySeries::default();
        self.evaluate_into(&mut series)?;
        Ok(series)
    }

    /// Repeat the run with the step halved and compare with `series`, which must be this
    /// problem's own result (from [`SensitivityProblem::evaluate_into`]).
    ///
    /// # Errors
    /// [`SensitivityError::NonFinite`] if the integration overflows;
    /// [`SensitivityError::InvalidCount`] when `series` does not match this grid;
    /// [`SensitivityError::TooLarge`] when the halved step exceeds [`MAX_STEPS`].
    pub fn convergence_check(
        &self,
        series: &SensitivitySeries,
    ) -> Result<ConvergenceCheck, SensitivityError> {
        if series.len() != self.grid.samples {
            return Err(SensitivityError::InvalidCount {
                key: "series samples",
                expected: "the samples of this problem's grid",
                found: series.len(),
            });
        }
        let fine = self.grid.with_substeps(2 * self.grid.substeps)?;
        let (states, outputs) = (self.model.states(), self.model.outputs());
        let n = states.len();
        let mut max_diff = vec![0.0f64; n];
        let mut max_abs = vec![0.0f64; n];
        let mut worst_output = vec![0usize; n];
        let mut k = 0;
        for_each_output_sensitivity(&self.model, &self.nominal, &fine, |_, _, sigma| {
            let coarse = series.sigma(k);
            for j in 0..n {
                for i in 0..sigma.nrows() {
                    let d = (coarse[(i, j)] - sigma[(i, j)]).abs();
                    if d > max_diff[j] {
                        max_diff[j] = d;
                        worst_output[j] = i;
                    }
                    max_abs[j] = max_abs[j].max(sigma[(i, j)].abs());
                }
            }
            k += 1;
        })?;
        let mut check = ConvergenceCheck {
            step_s: self.grid.step_s(),
            halved_step_s: fine.step_s(),
            max_relative_change: 0.0,
            worst_state: states[0],
            worst_output: outputs[0],
        };
        for j in 0..n {
            // A column that is identically zero on both grids has not changed at all.
            let rel = if max_abs[j] > 0.0 {
                max_diff[j] / max_abs[j]
            } else if max_diff[j] > 0.0 {
                f64::INFINITY
            } else {
                0.0
            };
            if rel > check.max_relative_change {
                check.max_relative_change = rel;
                check.worst_state = states[j];
                check.worst_output = outputs[worst_output[j]];
            }
        }
        Ok(check)
    }

    /// The full analysis: series, characteristics (raw and scaled), rankings and the
    /// convergence check — what the CLI serialises.
    ///
    /// # Errors
    /// As [`SensitivityProblem::evaluate_into`] and
    /// [`SensitivityProblem::convergence_check`].
    pub fn analyze(&self) -> Result<SensitivityResult, SensitivityError> {
        let series = self.evaluate()?;
        let convergence = self.convergence_check(&series)?;
        let raw = series.characteristic(self.norm);
        let scaled = scaled_characteristic(&raw, &self.prior_sigma);
        Ok(SensitivityResult {
            integration: IntegrationReport {
                method: "rk4",
                sample_interval_s: self.grid.interval_s,
                substeps: self.grid.substeps,
                step_s: self.grid.step_s(),
                window_start_s: self.grid.start_s(),
                window_end_s: self.grid.end_s(),
                convergence,
            },
            ranking_raw: ranking(self.model.states(), &raw),
            ranking_scaled: ranking(self.model.states(), &scaled),
            raw,
            scaled,
            nominal: self.nominal.clone(),
            prior_sigma: self.prior_sigma.clone(),
            norm: self.norm,
            series,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_vectors_from_names() {
        let states = alignlab_model::ModelKind::Printed.states();
        let zero = || vec![0.0; states.len()];
        let v =
            state_vector_from_names("nominal", states, zero(), [("phi_y", 0.5), ("d_oz", -1.0)])
                .unwrap();
        assert_eq!((v[1], v[14], v[0]), (0.5, -1.0, 0.0));
        assert!(matches!(
            state_vector_from_names("nominal", states, zero(), [("phi_w", 0.5)]),
            Err(SensitivityError::Model(_))
        ));
        assert!(matches!(
            state_vector_from_names("nominal", states, zero(), [("b_x", 0.5)]),
            Err(SensitivityError::Model(_))
        ));
        assert!(matches!(
            state_vector_from_names("prior_sigma", states, zero(), [("k_x", 1.0), ("k_x", 2.0)]),
            Err(SensitivityError::InvalidValue { key, .. }) if key == "prior_sigma.k_x"
        ));
        assert!(matches!(
            state_vector_from_names("nominal", states, zero(), [("k_x", f64::NAN)]),
            Err(SensitivityError::InvalidValue { key, .. }) if key == "nominal.k_x"
        ));
        assert!(matches!(
            state_vector_from_names("nominal", states, vec![0.0; 3], []),
            Err(SensitivityError::InvalidLength { .. })
        ));
    }
}
