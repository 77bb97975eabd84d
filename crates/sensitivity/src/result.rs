//! The series of output sensitivities and the serialisable analysis result.
//!
//! JSON shape of [`SensitivityResult`] (all SI; states always in Eq. 18 order):
//!
//! ```text
//! { "times_s": [..],
//!   "output_sensitivity": { "phi_x": { "dIx": [..], "dIz": [..] }, …, "d_oz": {…} },
//!   "nominal_output": { "dIx": [..], "dIz": [..] },
//!   "characteristic": { "phi_x": { "raw": x, "scaled": y }, … },
//!   "characteristic_norm": { "kind": "sample_sum", "formula": "…" },
//!   "ranking": { "raw": ["kg0_x", …], "scaled": [..],
//!                "coefficients_raw": [..], "coefficients_scaled": [..] },
//!   "nominal": { "phi_x": 0.0, … }, "prior_sigma": { "phi_x": …, … },
//!   "integration": { "method": "rk4", "sampling_interval_s": 1.0, "substeps": 2,
//!                    "step_s": 0.5, "window_start_s": 0.0, "window_end_s": 360.0,
//!                    "convergence": { "step_s": 0.5, "halved_step_s": 0.25,
//!                                     "max_relative_change": …, "worst_state": "…",
//!                                     "worst_output": "dIz" } } }
//! ```

use crate::characteristic::{CharacteristicNorm, ColumnSquares};
use crate::integrate::OutputSensitivity;
use alignlab_model::{ALL_STATES, N_OUTPUTS, N_STATES, OUTPUT_NAMES, State};
use serde::ser::{SerializeMap, SerializeStruct};
use serde::{Serialize, Serializer};

/// The output times with the nominal outputs and Σ at each; reusable as a workspace
/// ([`crate::SensitivityProblem::evaluate_into`] keeps its allocations).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensitivitySeries {
    times_s: Vec<f64>,
    outputs: Vec<[f64; N_OUTPUTS]>,
    sigma: Vec<OutputSensitivity>,
    interval_s: f64,
    step_s: f64,
}

impl SensitivitySeries {
    pub(crate) fn clear(&mut self, interval_s: f64, step_s: f64, capacity: usize) {
        self.times_s.clear();
        self.outputs.clear();
        self.sigma.clear();
        self.times_s.reserve(capacity);
        self.outputs.reserve(capacity);
        self.sigma.reserve(capacity);
        self.interval_s = interval_s;
        self.step_s = step_s;
    }

    pub(crate) fn push(&mut self, t: f64, y: &[f64; N_OUTPUTS], sigma: &OutputSensitivity) {
        self.times_s.push(t);
        self.outputs.push(*y);
        self.sigma.push(*sigma);
    }

    /// Number of output times.
    #[must_use]
    pub fn len(&self) -> usize {
        self.times_s.len()
    }

    /// Whether no output has been stored.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.times_s.is_empty()
    }

    /// The output times, s.
    #[must_use]
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The nominal outputs [ΔIx, ΔIz] (rad/s) at the output times.
    #[must_use]
    pub fn outputs(&self) -> &[[f64; N_OUTPUTS]] {
        &self.outputs
    }

    /// Σ (2 × 15) at the output times.
    #[must_use]
    pub fn sigma(&self) -> &[OutputSensitivity] {
        &self.sigma
    }

    /// The sampling interval the series was computed with, s.
    #[must_use]
    pub fn interval_s(&self) -> f64 {
        self.interval_s
    }

    /// The RK4 step the series was computed with, s.
    #[must_use]
    pub fn step_s(&self) -> f64 {
        self.step_s
    }

    /// One curve of Figs. 2-6: ∂(output)/∂(state) over the output times, for output 0
    /// (ΔIx) or 1 (ΔIz); `None` for any other output index.
    #[must_use]
    pub fn curve(
        &self,
        state: State,
        output: usize,
    ) -> Option<impl ExactSizeIterator<Item = f64> + '_> {
        let j = state.index();
        (output < N_OUTPUTS).then(|| self.sigma.iter().map(move |s| s[(output, j)]))
    }

    /// The characteristic of each of the 15 columns under `norm`.
    #[must_use]
    pub fn characteristic(&self, norm: CharacteristicNorm) -> [f64; N_STATES] {
        let mut acc = ColumnSquares::default();
        for s in &self.sigma {
            acc.add(s);
        }
        acc.characteristic(norm, self.interval_s)
    }
}

/// The halved-step check of the integration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConvergenceCheck {
    /// The step of the reported run, s.
    pub step_s: f64,
    /// The step of the check run, s.
    pub halved_step_s: f64,
    /// $\max_j \max_{k,i} |\Delta\Sigma_{ij}(t_k)| / \max_{k,i} |\Sigma_{ij}(t_k)|$.
    pub max_relative_change: f64,
    /// The column where it occurs.
    pub worst_state: State,
    /// The output row (0 = ΔIx, 1 = ΔIz) of the largest change in that column.
    pub worst_output: usize,
}

impl Serialize for ConvergenceCheck {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("ConvergenceCheck", 5)?;
        s.serialize_field("step_s", &self.step_s)?;
        s.serialize_field("halved_step_s", &self.halved_step_s)?;
        s.serialize_field("max_relative_change", &self.max_relative_change)?;
        s.serialize_field("worst_state", self.worst_state.name())?;
        s.serialize_field("worst_output", OUTPUT_NAMES[self.worst_output])?;
        s.end()
    }
}

/// How the series was integrated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IntegrationReport {
    /// Always "rk4" (classic fixed-step fourth order).
    pub method: &'static str,
    /// Output sampling interval, s.
    pub sampling_interval_s: f64,
    /// RK4 steps per sampling interval.
    pub substeps: usize,
    /// RK4 step, s.
    pub step_s: f64,
    /// First output time, s.
    pub window_start_s: f64,
    /// Last output time, s.
    pub window_end_s: f64,
    /// The halved-step check.
    pub convergence: ConvergenceCheck,
}

/// One parameter's characteristic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ParameterCharacteristic {
    /// $C_j$, in the column's unit (rad/s per unit of the parameter).
    pub raw: f64,
    /// $\sigma_j C_j$, rad/s.
    pub scaled: f64,
}

/// The full output-sensitivity analysis (see the module docs for its JSON shape).
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivityResult {
    /// Times, nominal outputs and Σ.
    pub series: SensitivitySeries,
    /// Raw characteristic per state, Eq. 18 order.
    pub raw: [f64; N_STATES],
    /// Scaled characteristic per state.
    pub scaled: [f64; N_STATES],
    /// All 15 states by raw characteristic, largest first.
    pub ranking_raw: [State; N_STATES],
    /// All 15 states by scaled characteristic, largest first.
    pub ranking_scaled: [State; N_STATES],
    /// How the series was integrated, with the convergence check.
    pub integration: IntegrationReport,
    /// The nominal point X₀.
    pub nominal: [f64; N_STATES],
    /// The a-priori 1σ used for scaling.
    pub prior_sigma: [f64; N_STATES],
    /// The characteristic's norm.
    pub norm: CharacteristicNorm,
}

impl SensitivityResult {
    /// Raw and scaled characteristic of `state`.
    #[must_use]
    pub fn characteristic(&self, state: State) -> ParameterCharacteristic {
        ParameterCharacteristic {
            raw: self.raw[state.index()],
            scaled: self.scaled[state.index()],
        }
    }

    /// The 12 coefficients (no misalignments) by raw characteristic, largest first.
    #[must_use]
    pub fn coefficient_ranking_raw(&self) -> Vec<State> {
        coefficients_only(&self.ranking_raw)
    }

    /// The 12 coefficients by scaled characteristic, largest first.
    #[must_use]
    pub fn coefficient_ranking_scaled(&self) -> Vec<State> {
        coefficients_only(&self.ranking_scaled)
    }
}

fn coefficients_only(r: &[State; N_STATES]) -> Vec<State> {
    r.iter().copied().filter(|s| !s.is_dynamic()).collect()
}

/// A map over the 15 states in Eq. 18 order, values from a closure.
struct StateMap<F>(F);

impl<F, V> Serialize for StateMap<F>
where
    F: Fn(State) -> V,
    V: Serialize,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(Some(N_STATES))?;
        for s in ALL_STATES {
            m.serialize_entry(s.name(), &(self.0)(s))?;
        }
        m.end()
    }
}

/// The curves of one column, {"dIx": [..], "dIz": [..]}.
struct OutputCurves<'a, F>(&'a [OutputSensitivity], F);

impl<F> Serialize for OutputCurves<'_, F>
where
    F: Fn(&OutputSensitivity, usize) -> f64,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(Some(N_OUTPUTS))?;
        for (i, name) in OUTPUT_NAMES.iter().enumerate() {
            m.serialize_entry(name, &Seq(self.0, &self.1, i))?;
        }
        m.end()
    }
}

struct Seq<'a, F>(&'a [OutputSensitivity], &'a F, usize);

impl<F> Serialize for Seq<'_, F>
where
    F: Fn(&OutputSensitivity, usize) -> f64,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.iter().map(|s| (self.1)(s, self.2)))
    }
}

struct Names<'a>(&'a [State]);

impl Serialize for Names<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.iter().map(|s| s.name()))
    }
}

impl Serialize for SensitivityResult {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let sigma = self.series.sigma();
        let mut m = serializer.serialize_map(Some(9))?;
        m.serialize_entry("times_s", self.series.times_s())?;
        m.serialize_entry(
            "output_sensitivity",
            &StateMap(|s: State| {
                let j = s.index();
                OutputCurves(sigma, move |x: &OutputSensitivity, i| x[(i, j)])
            }),
        )?;
        let outputs = self.series.outputs();
        let mut nominal_output = std::collections::BTreeMap::new();
        for (i, name) in OUTPUT_NAMES.iter().enumerate() {
            nominal_output.insert(*name, outputs.iter().map(|y| y[i]).collect::<Vec<_>>());
        }
        m.serialize_entry("nominal_output", &nominal_output)?;
        m.serialize_entry(
            "characteristic",
            &StateMap(|s: State| self.characteristic(s)),
        )?;
        let mut norm = std::collections::BTreeMap::new();
        norm.insert("kind", norm_name(self.norm));
        norm.insert("formula", self.norm.formula());
        m.serialize_entry("characteristic_norm", &norm)?;
        let (cr, cs) = (
            self.coefficient_ranking_raw(),
            self.coefficient_ranking_scaled(),
        );
        let mut ranking = std::collections::BTreeMap::new();
        ranking.insert("raw", Names(&self.ranking_raw));
        ranking.insert("scaled", Names(&self.ranking_scaled));
        ranking.insert("coefficients_raw", Names(&cr));
        ranking.insert("coefficients_scaled", Names(&cs));
        m.serialize_entry("ranking", &ranking)?;
        m.serialize_entry("nominal", &StateMap(|s: State| self.nominal[s.index()]))?;
        m.serialize_entry(
            "prior_sigma",
            &StateMap(|s: State| self.prior_sigma[s.index()]),
        )?;
        m.serialize_entry("integration", &self.integration)?;
        m.end()
    }
}

/// The snake_case name serde gives the norm, without a serializer round trip.
fn norm_name(norm: CharacteristicNorm) -> &'static str {
    match norm {
        CharacteristicNorm::SampleSum => "sample_sum",
        CharacteristicNorm::TimeWeighted => "time_weighted",
    }
}
