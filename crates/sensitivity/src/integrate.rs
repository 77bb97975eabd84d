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
use crate::tangent::{ACTIVE_COLUMNS, N_ACTIVE, dynamics_tangent, output_jacobian};
use alignlab_model::{
    ALL_STATES, Kinematics, N_DYNAMIC, N_OUTPUTS, N_STATES, PlatformModel, current_error,
    misalignment_rate,
};
use nalgebra::SMatrix;
use serde::{Deserialize, Serialize};

/// Output sensitivity at one time: 2 × 15, rows ΔIx, ΔIz, columns in Eq. 18 order.
pub type OutputSensitivity = SMatrix<f64, N_OUTPUTS, N_STATES>;

/// Default RK4 substeps per output interval (0.5 s steps at 1 Hz). Scheme II's convergence
/// check then reports a relative change of Σ of 5e-10 (8.7e-9 with one substep).
pub const DEFAULT_SUBSTEPS: usize = 2;
/// Default output sampling interval, s (the paper's 1 Hz).
pub const DEFAULT_SAMPLING_INTERVAL_S: f64 = 1.0;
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

/// Everything an output-sensitivity analysis needs besides the model. All SI.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensitivityConfig {
    /// The nominal point $X_0$ (initial misalignments and $a_0$), Eq. 18 order. Default 0.
    pub nominal: [f64; N_STATES],
    /// Output sampling interval, s. Default 1 s.
    pub sampling_interval_s: f64,
    /// Output window. Default 0 s to the end of one revolution.
    pub window: OutputWindow,
    /// RK4 steps per sampling interval. Default [`DEFAULT_SUBSTEPS`].
    pub substeps: usize,
    /// A-priori 1σ of each state, for the scaled characteristic. Default
    /// [`default_prior_sigma`].
    pub prior_sigma: [f64; N_STATES],
    /// Which norm the characteristic uses. Default [`CharacteristicNorm::SampleSum`].
    pub norm: CharacteristicNorm,
}

impl Default for SensitivityConfig {
    fn default() -> Self {
        Self {
            nominal: [0.0; N_STATES],
            sampling_interval_s: DEFAULT_SAMPLING_INTERVAL_S,
            window: OutputWindow::default(),
            substeps: DEFAULT_SUBSTEPS,
            prior_sigma: default_prior_sigma(),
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
                key: "sampling_interval_s".into(),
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

/// Check that every entry of the nominal point is finite, naming the first that is not.
///
/// # Errors
/// [`SensitivityError::InvalidValue`] with key `nominal.<state name>`.
pub fn check_nominal(nominal: &[f64; N_STATES]) -> Result<(), SensitivityError> {
    check_finite_states("nominal", nominal, "a finite number (SI)")
}

/// A 15-vector (Eq. 18 order) from `base` with the named entries replaced: how a nominal
/// point or a prior map given by state names (`phi_y = 0.01`, `d_ox = 2.9e-4`, SI) becomes
/// [`SensitivityConfig::nominal`] or [`SensitivityConfig::prior_sigma`]. `what` names the map
/// in errors (`nominal`, `prior_sigma`).
///
/// # Errors
/// An unknown state name ([`SensitivityError::Model`]), a name given twice or a
/// non-finite value ([`SensitivityError::InvalidValue`]).
pub fn state_vector_from_names<'a>(
    what: &str,
    base: [f64; N_STATES],
    entries: impl IntoIterator<Item = (&'a str, f64)>,
) -> Result<[f64; N_STATES], SensitivityError> {
    let mut out = base;
    let mut seen = [false; N_STATES];
    for (name, value) in entries {
        let j = alignlab_model::State::from_name(name)?.index();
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
    check_finite_states(what, &out, "a finite number (SI)")?;
    Ok(out)
}

pub(crate) fn check_finite_states(
    what: &str,
    values: &[f64; N_STATES],
    expected: &'static str,
) -> Result<(), SensitivityError> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(SensitivityError::InvalidValue {
            key: format!("{what}.{}", ALL_STATES[i].name()),
            expected,
            found: values[i],
        }),
    }
}

/// The misalignments and the active columns of their sensitivity S = ∂x/∂X₀: column 0 is
/// x, columns 1..8 are S's [`ACTIVE_COLUMNS`] (the other eight columns of S are exactly
/// zero, see [`crate::tangent`]). 3 × 8 numbers instead of 3 × 16.
pub(crate) type Augmented = SMatrix<f64, N_DYNAMIC, { 1 + N_ACTIVE }>;

/// x₀ with S(0) = [I | 0].
pub(crate) fn initial_augmented(x0: [f64; N_DYNAMIC]) -> Augmented {
    let mut z = Augmented::zeros();
    for i in 0..N_DYNAMIC {
        z[(i, 0)] = x0[i];
        z[(i, 1 + i)] = 1.0;
    }
    z
}

/// RK4 of the augmented system for one nominal coefficient vector.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Integrator<'a> {
    model: &'a PlatformModel,
    /// The full state; entries 0..3 are overwritten with the current misalignments.
    nominal: [f64; N_STATES],
    /// W = Ω cos L and Ω sin L, computed once (`Kinematics::at` recomputes both trig
    /// functions of the latitude at every call, two thirds of its cost).
    horizontal_earth_rate: f64,
    vertical_earth_rate: f64,
}

impl<'a> Integrator<'a> {
    pub(crate) fn new(model: &'a PlatformModel, nominal: &[f64; N_STATES]) -> Self {
        Self {
            model,
            nominal: *nominal,
            horizontal_earth_rate: model.site.horizontal_earth_rate(),
            vertical_earth_rate: model.site.vertical_earth_rate(),
        }
    }

    /// The same numbers as `model.kinematics(t)` (checked bit for bit in the tests).
    #[inline]
    pub(crate) fn kinematics(&self, t: f64) -> Kinematics {
        let (s, c) = self.model.profile.azimuth(t).sin_cos();
        Kinematics {
            sin_azimuth: s,
            cos_azimuth: c,
            horizontal_earth_rate: self.horizontal_earth_rate,
            vertical_rate: self.model.profile.rate(t) + self.vertical_earth_rate,
        }
    }

    #[inline]
    fn full(&self, z: &Augmented) -> [f64; N_STATES] {
        let mut full = self.nominal;
        for i in 0..N_DYNAMIC {
            full[i] = z[(i, 0)];
        }
        full
    }

    /// (f, ∂f/∂x·S + [0 | ∂f/∂a]) at z (Eqs. 23, 26), active columns only.
    #[inline]
    fn derivative(&self, z: &Augmented, k: &Kinematics) -> Augmented {
        let full = self.full(z);
        let f = misalignment_rate(&full, k);
        let (fx, fa) = dynamics_tangent(&full, k);
        let s = z.fixed_columns::<N_ACTIVE>(1);
        let mut d = Augmented::zeros();
        d.set_column(0, &nalgebra::Vector3::from(f));
        d.fixed_columns_mut::<N_ACTIVE>(1).copy_from(&(fx * s));
        // The coefficient columns get the direct forcing ∂f/∂a.
        d.fixed_columns_mut::<4>(1 + N_DYNAMIC)
            .zip_apply(&fa, |d, a| *d += a);
        d
    }

    /// One RK4 step from `t0` (kinematics `k0`) to `t1`; returns the kinematics at `t1`.
    #[inline]
    pub(crate) fn step(&self, z: &mut Augmented, k0: &Kinematics, t0: f64, t1: f64) -> Kinematics {
        let h = t1 - t0;
        let km = self.kinematics(t0 + 0.5 * h);
        let k1 = self.kinematics(t1);
        let d1 = self.derivative(z, k0);
        let d2 = self.derivative(&(*z + d1 * (0.5 * h)), &km);
        let d3 = self.derivative(&(*z + d2 * (0.5 * h)), &km);
        let d4 = self.derivative(&(*z + d3 * h), &k1);
        *z += (d1 + (d2 + d3) * 2.0 + d4) * (h / 6.0);
        k1
    }

    /// The misalignments and the full 3 × 15 S of z.
    pub(crate) fn state_and_sensitivity(
        z: &Augmented,
    ) -> ([f64; N_DYNAMIC], SMatrix<f64, N_DYNAMIC, N_STATES>) {
        let mut s = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
        for (c, state) in ACTIVE_COLUMNS.iter().enumerate() {
            s.set_column(state.index(), &z.column(1 + c));
        }
        ([z[(0, 0)], z[(1, 0)], z[(2, 0)]], s)
    }

    /// h and Σ (Eq. 25) at z.
    #[inline]
    fn output(&self, z: &Augmented, k: &Kinematics) -> ([f64; N_OUTPUTS], OutputSensitivity) {
        let full = self.full(z);
        let y = current_error(&full, k);
        let jac = output_jacobian(&full, k);
        let hx = jac.fixed_columns::<N_DYNAMIC>(0).into_owned();
        let through_state = hx * z.fixed_columns::<N_ACTIVE>(1);
        // [0 | ∂h/∂a] plus (∂h/∂x) S, S non-zero in the active columns only.
        let mut sigma = jac;
        sigma.fixed_columns_mut::<N_DYNAMIC>(0).fill(0.0);
        for (c, state) in ACTIVE_COLUMNS.iter().enumerate() {
            let mut col = sigma.column_mut(state.index());
            col += through_state.column(c);
        }
        (y, sigma)
    }
}

/// Integrate the state and its sensitivities over `grid` from the nominal point `nominal`
/// (at t = 0) and call `visit(t, y, Σ)` at every output time, in order: y = h(x(t), a₀, t)
/// the nominal outputs [ΔIx, ΔIz] (rad/s), Σ the 2 × 15 output sensitivity (Eq. 25).
///
/// Allocation-free: the hot path for Fisher information ($\sum_k \Sigma_k^T R^{-1}\Sigma_k$),
/// characteristics and sweeps.
///
/// # Errors
/// A non-finite nominal entry (checked before any work); a state or Σ that overflows to a
/// non-finite value ([`SensitivityError::NonFinite`]), after which `visit` is not called
/// again.
pub fn for_each_output_sensitivity<V>(
    model: &PlatformModel,
    nominal: &[f64; N_STATES],
    grid: &OutputGrid,
    mut visit: V,
) -> Result<(), SensitivityError>
where
    V: FnMut(f64, &[f64; N_OUTPUTS], &OutputSensitivity),
{
    check_nominal(nominal)?;
    let integ = Integrator::new(model, nominal);
    let mut z = initial_augmented([nominal[0], nominal[1], nominal[2]]);
    let mut kin = integ.kinematics(0.0);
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
    let emit = |z: &Augmented, kin: &Kinematics, t: f64, visit: &mut V| {
        let (y, sigma) = integ.output(z, kin);
        if !(0..N_DYNAMIC).all(|i| z[(i, 0)].is_finite()) {
            return Err(SensitivityError::NonFinite {
                key: "misalignment state",
                time_s: t,
            });
        }
        if !(y.iter().all(|v| v.is_finite()) && sigma.iter().all(|v| v.is_finite())) {
            return Err(SensitivityError::NonFinite {
                key: "output sensitivity",
                time_s: t,
            });
        }
        visit(t, &y, &sigma);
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
    nominal: [f64; N_STATES],
    grid: OutputGrid,
    prior_sigma: [f64; N_STATES],
    norm: CharacteristicNorm,
}

impl SensitivityProblem {
    /// Validate `config` against `model` and resolve the output window.
    ///
    /// # Errors
    /// Non-finite nominal entries; a non-finite or negative prior 1σ; every error of
    /// [`OutputGrid::from_window`].
    pub fn new(model: PlatformModel, config: &SensitivityConfig) -> Result<Self, SensitivityError> {
        check_nominal(&config.nominal)?;
        check_finite_states("prior_sigma", &config.prior_sigma, "a finite 1σ ≥ 0 (SI)")?;
        if let Some(i) = config.prior_sigma.iter().position(|v| *v < 0.0) {
            return Err(SensitivityError::InvalidValue {
                key: format!("prior_sigma.{}", ALL_STATES[i].name()),
                expected: "a finite 1σ ≥ 0 (SI)",
                found: config.prior_sigma[i],
            });
        }
        let grid = OutputGrid::from_window(
            &model,
            &config.window,
            config.sampling_interval_s,
            config.substeps,
        )?;
        Ok(Self {
            model,
            nominal: config.nominal,
            grid,
            prior_sigma: config.prior_sigma,
            norm: config.norm,
        })
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &PlatformModel {
        &self.model
    }

    /// The nominal point X₀, Eq. 18 order.
    #[must_use]
    pub fn nominal(&self) -> &[f64; N_STATES] {
        &self.nominal
    }

    /// The resolved output grid.
    #[must_use]
    pub fn grid(&self) -> &OutputGrid {
        &self.grid
    }

    /// The a-priori 1σ used by the scaled characteristic.
    #[must_use]
    pub fn prior_sigma(&self) -> &[f64; N_STATES] {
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
        V: FnMut(f64, &[f64; N_OUTPUTS], &OutputSensitivity),
    {
        for_each_output_sensitivity(&self.model, &self.nominal, &self.grid, visit)
    }

    /// The raw characteristic of each of the 15 states (this problem's norm), without
    /// storing the series: the allocation-free path for sweeps.
    ///
    /// # Errors
    /// [`SensitivityError::NonFinite`] if the integration overflows.
    pub fn characteristic(&self) -> Result<[f64; N_STATES], SensitivityError> {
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
        series.clear(self.grid.interval_s, self.grid.step_s(), self.grid.samples);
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
        let mut max_diff = [0.0f64; N_STATES];
        let mut max_abs = [0.0f64; N_STATES];
        let mut worst_output = [0usize; N_STATES];
        let mut k = 0;
        for_each_output_sensitivity(&self.model, &self.nominal, &fine, |_, _, sigma| {
            let coarse = &series.sigma()[k];
            for j in 0..N_STATES {
                for i in 0..N_OUTPUTS {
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
            worst_state: ALL_STATES[0],
            worst_output: 0,
        };
        for j in 0..N_STATES {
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
                check.worst_state = ALL_STATES[j];
                check.worst_output = worst_output[j];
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
                sampling_interval_s: self.grid.interval_s,
                substeps: self.grid.substeps,
                step_s: self.grid.step_s(),
                window_start_s: self.grid.start_s(),
                window_end_s: self.grid.end_s(),
                convergence,
            },
            ranking_raw: ranking(&raw),
            ranking_scaled: ranking(&scaled),
            raw,
            scaled,
            nominal: self.nominal,
            prior_sigma: self.prior_sigma,
            norm: self.norm,
            series,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_model::{RotationProfile, Site};
    use proptest::prelude::*;

    proptest! {
        /// The cached kinematics are the model's, bit for bit (same operations).
        #[test]
        fn cached_kinematics_equal_the_models(
            lat in -1.5..1.5f64,
            w0 in -0.05..0.05f64,
            a in -1e-3..1e-3f64,
            t in 0.0..1e4f64,
        ) {
            let m = PlatformModel::new(Site::new(lat).unwrap(), RotationProfile::ramp(w0, a).unwrap());
            let integ = Integrator::new(&m, &[0.0; N_STATES]);
            prop_assert_eq!(integ.kinematics(t), m.kinematics(t));
        }
    }

    #[test]
    fn state_vectors_from_names() {
        let v =
            state_vector_from_names("nominal", [0.0; N_STATES], [("phi_y", 0.5), ("d_oz", -1.0)])
                .unwrap();
        assert_eq!((v[1], v[14], v[0]), (0.5, -1.0, 0.0));
        assert!(matches!(
            state_vector_from_names("nominal", [0.0; N_STATES], [("phi_w", 0.5)]),
            Err(SensitivityError::Model(_))
        ));
        assert!(matches!(
            state_vector_from_names("prior_sigma", [0.0; N_STATES], [("k_x", 1.0), ("k_x", 2.0)]),
            Err(SensitivityError::InvalidValue { key, .. }) if key == "prior_sigma.k_x"
        ));
        assert!(matches!(
            state_vector_from_names("nominal", [0.0; N_STATES], [("k_x", f64::NAN)]),
            Err(SensitivityError::InvalidValue { key, .. }) if key == "nominal.k_x"
        ));
    }
}
