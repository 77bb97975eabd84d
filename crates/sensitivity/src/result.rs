//! The series of output sensitivities and the serialisable analysis result.
//!
//! JSON shape of [`SensitivityResult`] (all SI; states always in the model's order, Eq. 18 for
//! the printed model):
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
//!   "integration": { "method": "rk4", "sample_interval_s": 1.0, "substeps": 2,
//!                    "step_s": 0.5, "window_start_s": 0.0, "window_end_s": 360.0,
//!                    "convergence": { "step_s": 0.5, "halved_step_s": 0.25,
//!                                     "max_relative_change": …, "worst_state": "…",
//!                                     "worst_output": "dIz" } } }
//! ```

use crate::characteristic::{CharacteristicNorm, ColumnSquares};
use alignlab_model::state::position;
use alignlab_model::{Output, State};
use nalgebra::DMatrixView;
use schemars::JsonSchema;
use serde::ser::{SerializeMap, SerializeStruct};
use serde::{Serialize, Serializer};

/// The output times with the nominal outputs and Σ at each; reusable as a workspace
/// ([`crate::SensitivityProblem::evaluate_into`] keeps its allocations). Stored flat (one
/// allocation per quantity, not per sample): Σ column-major, outputs × states per sample.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SensitivitySeries {
    states: &'static [State],
    output_names: &'static [Output],
    times_s: Vec<f64>,
    outputs: Vec<f64>,
    sigma: Vec<f64>,
    interval_s: f64,
    step_s: f64,
}

impl SensitivitySeries {
    pub(crate) fn clear(
        &mut self,
        states: &'static [State],
        output_names: &'static [Output],
        interval_s: f64,
        step_s: f64,
        capacity: usize,
    ) {
        self.states = states;
        self.output_names = output_names;
        self.times_s.clear();
        self.outputs.clear();
        self.sigma.clear();
        self.times_s.reserve(capacity);
        self.outputs.reserve(capacity * output_names.len());
        self.sigma
            .reserve(capacity * output_names.len() * states.len());
        self.interval_s = interval_s;
        self.step_s = step_s;
    }

    pub(crate) fn push(&mut self, t: f64, y: &[f64], sigma: &DMatrixView<'_, f64>) {
        self.times_s.push(t);
        self.outputs.extend_from_slice(y);
        // One copy per contiguous column (element by element through the view's iterator
        // was a tenth of the sensitivity run).
        for column in sigma.column_iter() {
            self.sigma.extend_from_slice(column.as_slice());
        }
    }

    /// The model's states (the columns of Σ).
    #[must_use]
    pub fn states(&self) -> &'static [State] {
        self.states
    }

    /// The model's outputs (the rows of Σ).
    #[must_use]
    pub fn output_names(&self) -> &'static [Output] {
        self.output_names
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

    /// The nominal outputs (rad/s) at the output times, one slice per time in the order of
    /// [`SensitivitySeries::output_names`].
    pub fn outputs(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.outputs.chunks_exact(self.output_names.len().max(1))
    }

    /// Σ (outputs × states) at output time `k`.
    ///
    /// # Panics
    /// When `k` is not below [`SensitivitySeries::len`].
    #[must_use]
    pub fn sigma(&self, k: usize) -> DMatrixView<'_, f64> {
        let (r, c) = (self.output_names.len(), self.states.len());
        DMatrixView::from_slice(&self.sigma[k * r * c..(k + 1) * r * c], r, c)
    }

    /// Σ at every output time, in order.
    pub fn sigmas(&self) -> impl ExactSizeIterator<Item = DMatrixView<'_, f64>> + '_ {
        (0..self.len()).map(|k| self.sigma(k))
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

    /// One curve of Figs. 2-6: ∂(output)/∂(state) over the output times; `None` for a state
    /// or output the model does not have.
    #[must_use]
    pub fn curve(
        &self,
        state: State,
        output: Output,
    ) -> Option<impl ExactSizeIterator<Item = f64> + '_> {
        let j = position(self.states, state)?;
        let i = self.output_names.iter().position(|o| *o == output)?;
        Some(self.sigmas().map(move |s| s[(i, j)]))
    }

    /// The characteristic of each column under `norm`.
    #[must_use]
    pub fn characteristic(&self, norm: CharacteristicNorm) -> Vec<f64> {
        let mut acc = ColumnSquares::default();
        for s in self.sigmas() {
            acc.add(&s);
        }
        acc.characteristic(norm, self.interval_s)
    }
}

/// The halved-step check of the integration. (Its `Serialize` is written by hand, with the
/// state and output as their names: the same strings as their derived forms, which is what
/// the derived schema says.)
#[derive(Clone, Copy, Debug, PartialEq, JsonSchema)]
pub struct ConvergenceCheck {
    /// The step of the reported run, s.
    pub step_s: f64,
    /// The step of the check run, s.
    pub halved_step_s: f64,
    /// $\max_j \max_{k,i} |\Delta\Sigma_{ij}(t_k)| / \max_{k,i} |\Sigma_{ij}(t_k)|$.
    pub max_relative_change: f64,
    /// The column where it occurs.
    pub worst_state: State,
    /// The output of the largest change in that column.
    pub worst_output: Output,
}

impl Serialize for ConvergenceCheck {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut s = serializer.serialize_struct("ConvergenceCheck", 5)?;
        s.serialize_field("step_s", &self.step_s)?;
        s.serialize_field("halved_step_s", &self.halved_step_s)?;
        s.serialize_field("max_relative_change", &self.max_relative_change)?;
        s.serialize_field("worst_state", self.worst_state.name())?;
        s.serialize_field("worst_output", self.worst_output.name())?;
        s.end()
    }
}

/// How the series was integrated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct IntegrationReport {
    /// Always "rk4" (classic fixed-step fourth order).
    pub method: &'static str,
    /// Output sampling interval, s.
    pub sample_interval_s: f64,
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
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct ParameterCharacteristic {
    /// $C_j$, in the column's unit (rad/s per unit of the parameter).
    pub raw: f64,
    /// $\sigma_j C_j$, rad/s.
    pub scaled: f64,
}

/// The full output-sensitivity analysis (see the module docs for its JSON shape). Every
/// per-state vector is in the model's order ([`SensitivitySeries::states`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivityResult {
    /// Times, nominal outputs and Σ.
    pub series: SensitivitySeries,
    /// Raw characteristic per state.
    pub raw: Vec<f64>,
    /// Scaled characteristic per state.
    pub scaled: Vec<f64>,
    /// All states by raw characteristic, largest first.
    pub ranking_raw: Vec<State>,
    /// All states by scaled characteristic, largest first.
    pub ranking_scaled: Vec<State>,
    /// How the series was integrated, with the convergence check.
    pub integration: IntegrationReport,
    /// The nominal point X₀.
    pub nominal: Vec<f64>,
    /// The a-priori 1σ used for scaling.
    pub prior_sigma: Vec<f64>,
    /// The characteristic's norm.
    pub norm: CharacteristicNorm,
}

impl SensitivityResult {
    /// The model's states.
    #[must_use]
    pub fn states(&self) -> &'static [State] {
        self.series.states()
    }

    /// Raw and scaled characteristic of `state`; `None` for a state the model does not have.
    #[must_use]
    pub fn characteristic(&self, state: State) -> Option<ParameterCharacteristic> {
        let j = position(self.states(), state)?;
        Some(ParameterCharacteristic {
            raw: self.raw[j],
            scaled: self.scaled[j],
        })
    }

    /// The raw characteristic of `state`, if the model has it.
    #[must_use]
    pub fn raw_of(&self, state: State) -> Option<f64> {
        position(self.states(), state).map(|j| self.raw[j])
    }

    /// The scaled characteristic of `state`, if the model has it.
    #[must_use]
    pub fn scaled_of(&self, state: State) -> Option<f64> {
        position(self.states(), state).map(|j| self.scaled[j])
    }

    /// The a-priori 1σ of `state` used for scaling, if the model has it.
    #[must_use]
    pub fn prior_sigma_of(&self, state: State) -> Option<f64> {
        position(self.states(), state).map(|j| self.prior_sigma[j])
    }

    /// The coefficients (every state but the misalignments) by raw characteristic, largest
    /// first.
    #[must_use]
    pub fn coefficient_ranking_raw(&self) -> Vec<State> {
        coefficients_only(&self.ranking_raw)
    }

    /// The coefficients by scaled characteristic, largest first.
    #[must_use]
    pub fn coefficient_ranking_scaled(&self) -> Vec<State> {
        coefficients_only(&self.ranking_scaled)
    }
}

fn coefficients_only(r: &[State]) -> Vec<State> {
    r.iter().copied().filter(|s| !s.is_misalignment()).collect()
}

/// A map over the model's states in order, values from a closure of the position.
struct StateMap<F>(&'static [State], F);

impl<F, V> Serialize for StateMap<F>
where
    F: Fn(usize) -> V,
    V: Serialize,
{
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut m = serializer.serialize_map(Some(self.0.len()))?;
        for (j, s) in self.0.iter().enumerate() {
            m.serialize_entry(s.name(), &(self.1)(j))?;
        }
        m.end()
    }
}

/// The curves of one column, {"dIx": [..], "dIz": [..]}.
struct OutputCurves<'a>(&'a SensitivitySeries, usize);

impl Serialize for OutputCurves<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let names = self.0.output_names();
        let mut m = serializer.serialize_map(Some(names.len()))?;
        for (i, name) in names.iter().enumerate() {
            m.serialize_entry(name.name(), &Seq(self.0, i, self.1))?;
        }
        m.end()
    }
}

struct Seq<'a>(&'a SensitivitySeries, usize, usize);

impl Serialize for Seq<'_> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_seq(self.0.sigmas().map(|s| s[(self.1, self.2)]))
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
        let states = self.states();
        let mut m = serializer.serialize_map(Some(9))?;
        m.serialize_entry("times_s", self.series.times_s())?;
        m.serialize_entry(
            "output_sensitivity",
            &StateMap(states, |j| OutputCurves(&self.series, j)),
        )?;
        let mut nominal_output = std::collections::BTreeMap::new();
        for (i, name) in self.series.output_names().iter().enumerate() {
            nominal_output.insert(
                name.name(),
                self.series.outputs().map(|y| y[i]).collect::<Vec<_>>(),
            );
        }
        m.serialize_entry("nominal_output", &nominal_output)?;
        m.serialize_entry(
            "characteristic",
            &StateMap(states, |j| ParameterCharacteristic {
                raw: self.raw[j],
                scaled: self.scaled[j],
            }),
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
        m.serialize_entry("nominal", &StateMap(states, |j| self.nominal[j]))?;
        m.serialize_entry("prior_sigma", &StateMap(states, |j| self.prior_sigma[j]))?;
        m.serialize_entry("integration", &self.integration)?;
        m.end()
    }
}

/// The schema of the hand-written `Serialize` above: every key always present, maps keyed
/// by state and output names ([`alignlab_model::schema`]).
impl JsonSchema for SensitivityResult {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "SensitivityResult".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        use alignlab_model::schema::{output_map_of, state_map, state_map_of};
        let times = generator.subschema_for::<Vec<f64>>();
        let curves = output_map_of::<Vec<f64>>(generator);
        let sensitivity = state_map(generator, curves);
        let nominal_output = output_map_of::<Vec<f64>>(generator);
        let characteristic = state_map_of::<ParameterCharacteristic>(generator);
        let norm = generator.subschema_for::<CharacteristicNorm>();
        let ranking = generator.subschema_for::<Vec<State>>();
        let values = state_map_of::<f64>(generator);
        let integration = generator.subschema_for::<IntegrationReport>();
        schemars::json_schema!({
            "type": "object",
            "properties": {
                "times_s": times,
                "output_sensitivity": sensitivity,
                "nominal_output": nominal_output,
                "characteristic": characteristic,
                "characteristic_norm": {
                    "type": "object",
                    "properties": { "kind": norm, "formula": { "type": "string" } },
                    "required": ["kind", "formula"],
                },
                "ranking": {
                    "type": "object",
                    "properties": {
                        "raw": ranking,
                        "scaled": ranking,
                        "coefficients_raw": ranking,
                        "coefficients_scaled": ranking,
                    },
                    "required": ["raw", "scaled", "coefficients_raw", "coefficients_scaled"],
                },
                "nominal": values,
                "prior_sigma": values,
                "integration": integration,
            },
            "required": [
                "times_s", "output_sensitivity", "nominal_output", "characteristic",
                "characteristic_norm", "ranking", "nominal", "prior_sigma", "integration",
            ],
        })
    }
}

/// The snake_case name serde gives the norm, without a serializer round trip.
fn norm_name(norm: CharacteristicNorm) -> &'static str {
    match norm {
        CharacteristicNorm::SampleSum => "sample_sum",
        CharacteristicNorm::TimeWeighted => "time_weighted",
    }
}
