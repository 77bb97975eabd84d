//! Monte Carlo, covariance analysis and the serialisable results of a filter study
//! (Table 3, Figs. 7-11).
//!
//! For N runs and n estimated states, the average NEES $\bar\epsilon$ of a consistent filter
//! satisfies $N\bar\epsilon \sim \chi^2(Nn)$. The 95 % interval of $\bar\epsilon$ is
//! $[\chi^2_{0.025}(Nn), \chi^2_{0.975}(Nn)]/N$, with the quantiles from the Wilson-Hilferty
//! approximation
//!
//! $$ \chi^2_p(\nu) \approx \nu\Big(1 - \frac{2}{9\nu} + z_p\sqrt{\frac{2}{9\nu}}\Big)^3, $$
//!
//! $z_{0.975} = 1.959964$ (relative error below 1 % for ν ≥ 10 and 0.1 % for ν ≥ 100; here
//! ν = N·n ≥ 12, in practice hundreds to thousands).
//!
//! Run r of a Monte Carlo with seed s draws, from its own stream ([`crate::truth::run_rng`]),
//! first one standard normal per state of the model (the prior offset, used when
//! [`MonteCarloConfig::randomize_prior`] is set), then the measurement noise, then — only
//! when the scenario has process noise — the process noise of its own truth realisation
//! ([`crate::truth::simulate_noisy_truth`]; without process noise every run shares the
//! nominal truth and draws nothing more, so those numbers are unchanged). Runs are
//! computed in parallel (rayon) but reduced in run order, so the numbers are identical for any
//! thread count. The single run reported (and recorded for the figures) is run 0.

use crate::error::FilterError;
use crate::fixed;
use crate::frame::{FrameResiduals, FrameStates, VirtualFrame, mismatch_in};
use crate::information::{Bound, InformationAnalysis, information_analysis};
use crate::joint::{JointScheme, LinearError, linear_error, process_noise_errors};
use crate::scenario::FilterSetup;
use crate::scheme::{HeldValue, Scheme, SchemeRun, run_schemes, validate_schemes};
use crate::truth::{
    Measurements, TruthTrajectory, measure, run_rng, simulate_noisy_truth, simulate_truth,
};
use alignlab_model::{AlignmentModel, State, StateSet, with_model};
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use schemars::JsonSchema;
use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

/// How many runs, from which seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
pub struct MonteCarloConfig {
    /// Number of runs (≥ 1).
    pub runs: usize,
    /// Seed of the ChaCha8 generator.
    pub seed: u64,
    /// Draw each run's prior mean from N(truth, P0) instead of using the fixed prior mean
    /// (makes the estimator consistent by construction; for NEES checks).
    pub randomize_prior: bool,
}

impl Default for MonteCarloConfig {
    /// 200 runs, seed 20180104, fixed prior mean (the paper's setting: one truth, one prior).
    fn default() -> Self {
        Self {
            runs: 200,
            seed: 20_180_104,
            randomize_prior: false,
        }
    }
}

/// A map from state name to value, serialised in the model's order (for the printed model
/// that of Eq. 18).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct StateMap(pub Vec<(&'static str, f64)>);

impl StateMap {
    fn from_set(set: StateSet, values: &[f64]) -> Self {
        Self(
            set.names()
                .into_iter()
                .zip(values.iter().copied())
                .collect(),
        )
    }

    /// The value for state `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
    }
}

impl Serialize for StateMap {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl JsonSchema for StateMap {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        "StateMap".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        alignlab_model::schema::state_map_of::<f64>(generator)
    }
}

/// A map from a name to a [`StateMap`], serialised in insertion order.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct NamedMaps(pub Vec<(String, StateMap)>);

impl NamedMaps {
    /// The map for `name`.
    #[must_use]
    pub fn get(&self, name: &str) -> Option<&StateMap> {
        self.0.iter().find(|(n, _)| n == name).map(|(_, v)| v)
    }
}

impl Serialize for NamedMaps {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// The key of the consider budget's model-mismatch term (the truth's dynamics and outputs
/// against the filter model's), beside the keys of the omitted states.
pub const MODEL_MISMATCH: &str = "model_mismatch";

/// The consider budget: keyed by the omitted (or compensated) states and [`MODEL_MISMATCH`].
impl JsonSchema for NamedMaps {
    fn inline_schema() -> bool {
        true
    }

    fn schema_name() -> std::borrow::Cow<'static, str> {
        "NamedMaps".into()
    }

    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let state = generator.subschema_for::<State>();
        let map = StateMap::json_schema(generator);
        schemars::json_schema!({
            "type": "object",
            "propertyNames": { "anyOf": [state, { "const": MODEL_MISMATCH }] },
            "additionalProperties": map,
        })
    }
}

/// The average NEES and its 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, JsonSchema)]
pub struct NeesSummary {
    /// Average NEES over the runs.
    pub mean: f64,
    /// Lower end of the 95 % interval of the average.
    pub lower: f64,
    /// Upper end of the 95 % interval of the average.
    pub upper: f64,
    /// Number of runs.
    pub runs: usize,
    /// Degrees of freedom per run (estimated states).
    pub states: usize,
}

impl NeesSummary {
    /// Whether the average lies in its interval.
    #[must_use]
    pub fn consistent(&self) -> bool {
        self.mean >= self.lower && self.mean <= self.upper
    }
}

/// Wilson-Hilferty approximation of the χ² quantile with `dof` degrees of freedom at the
/// standard-normal quantile `z` (module docs).
#[must_use]
pub fn chi_square_quantile(dof: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * dof);
    dof * (1.0 - a + z * a.sqrt()).powi(3)
}

/// The 95 % interval of the average NEES of `runs` runs of `states` states.
#[must_use]
pub fn nees_interval(runs: usize, states: usize) -> (f64, f64) {
    const Z975: f64 = 1.959_964;
    let nu = (runs * states) as f64;
    let n = runs as f64;
    (
        chi_square_quantile(nu, -Z975) / n,
        chi_square_quantile(nu, Z975) / n,
    )
}

/// One scheme's results (all values SI, maps in the model's state order).
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct SchemeReport {
    /// Scheme name.
    pub name: String,
    /// The frame its filter runs in (`platform` or `gyro_axes`).
    pub frame: crate::scheme::SchemeFrame,
    /// Estimated states.
    #[schemars(with = "Vec<State>")]
    pub states: Vec<&'static str>,
    /// Final error (estimate − truth) of run 0.
    pub single_run_error: StateMap,
    /// RMS of the final errors over the Monte Carlo.
    pub mc_rms: StateMap,
    /// Mean of the final errors.
    pub mc_mean: StateMap,
    /// Sample standard deviation of the final errors (N − 1).
    pub mc_std: StateMap,
    /// The filter's own final σ (root of the run-averaged variance).
    pub filter_sigma: StateMap,
    /// Cramér-Rao bound (1σ) at the final time, linearised at the truth.
    pub bound: StateMap,
    /// Average NEES with its 95 % interval.
    pub nees: NeesSummary,
    /// Final-time error caused by each omitted state off by its stated amount (true − assumed;
    /// for compensated states the 1σ of the compensating scheme's bound), and by
    /// `model_mismatch` (the truth's dynamics and outputs against the filter model's at the
    /// true parameters).
    pub consider: NamedMaps,
    /// Variance reduction against the prior at the final time, $1 - P_{ii}(t_N)/
    /// (\Psi_N P_0 \Psi_N^T)_{ii}$ ([`crate::InformationAnalysis::variance_reduction`]).
    pub variance_reduction: StateMap,
    /// The linearised final error of this scheme with every earlier scheme it takes values
    /// from on the same data ([`crate::joint`]): its prediction of the Monte Carlo.
    pub linear_prediction: LinearPrediction,
    /// The study's target: its bound, Monte Carlo, NEES and consider budget, and whether it
    /// is estimable for this scheme ([`crate::target`]).
    pub target: crate::target::TargetReport,
}

/// The linearised error prediction of one scheme ([`crate::joint`], Eq. J4), SI.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct LinearPrediction {
    /// Mean final error with the file's fixed prior mean.
    pub mean_fixed_prior: StateMap,
    /// 1σ over the measurement noise (fixed prior mean).
    pub sigma_noise: StateMap,
    /// √(mean² + σ²): the predicted RMS of the fixed-prior Monte Carlo.
    pub rms_fixed_prior: StateMap,
    /// 1σ with the prior mean drawn from the prior per run (the same draw for every scheme):
    /// the predicted RMS of that Monte Carlo, apart from the deterministic part.
    pub sigma_prior_drawn: StateMap,
    /// The deterministic part (held states off their truth, model mismatch).
    pub deterministic: StateMap,
}

/// How well the virtual gyro-axes frame describes the truth (scheme III).
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct FrameSummary {
    /// θ from p to the gyro-axes frame, rad.
    pub theta: [f64; 3],
    /// Largest second-order residual of the first-order transformation (exact geometry
    /// against the formulas; misalignments and installation angles), rad.
    pub second_order_residual: f64,
    /// Δsx', Δox', Δoz' by exact geometry in the first-order frame (second-order small), rad.
    pub exact_zeroed_angles: [f64; 3],
    /// max_t |f(x', t) − f(x, t)| per state with dynamics, in the model's order (for the
    /// printed model φx, φy, φz), rad/s.
    pub dynamics_mismatch: Vec<f64>,
    /// max_t |h(x', t) − h(x, t)| per output, in the model's order (ΔIx, ΔIz), rad/s.
    pub output_mismatch: Vec<f64>,
}

/// The whole study: every scheme, plus the frame diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterReport {
    /// The Monte Carlo settings.
    pub monte_carlo: MonteCarloConfig,
    /// Per scheme, in run order.
    pub schemes: Vec<SchemeReport>,
    /// The gyro-axes frame diagnostics.
    pub frame: FrameSummary,
}

/// One scheme's single run, for Figs. 7-11: per-step estimates, σ and truth of the estimated
/// states (in the scheme's frame).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct History {
    /// Scheme name.
    pub scheme: String,
    /// $t_0 = 0, t_1, \dots, t_N$, s.
    pub times: Vec<f64>,
    /// Estimated state names, in order.
    pub states: Vec<&'static str>,
    /// `estimate[i][k]`: estimate of state i at time k.
    pub estimate: Vec<Vec<f64>>,
    /// `sigma[i][k]`: the filter's 1σ.
    pub sigma: Vec<Vec<f64>>,
    /// `truth[i][k]`: the true value in the scheme's frame.
    pub truth: Vec<Vec<f64>>,
}

impl History {
    fn position(&self, state: State) -> Option<usize> {
        self.states.iter().position(|n| *n == state.name())
    }

    /// Estimate − truth of `state` over time, if estimated.
    #[must_use]
    pub fn error(&self, state: State) -> Option<Vec<f64>> {
        let i = self.position(state)?;
        Some(
            self.estimate[i]
                .iter()
                .zip(&self.truth[i])
                .map(|(e, t)| e - t)
                .collect(),
        )
    }

    /// The filter's σ of `state` over time, if estimated.
    #[must_use]
    pub fn sigma_of(&self, state: State) -> Option<&[f64]> {
        self.position(state).map(|i| self.sigma[i].as_slice())
    }

    /// The estimate of `state` over time, if estimated.
    #[must_use]
    pub fn estimate_of(&self, state: State) -> Option<&[f64]> {
        self.position(state).map(|i| self.estimate[i].as_slice())
    }
}

/// The report and the single-run histories.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterAnalysis {
    /// The numbers.
    pub report: FilterReport,
    /// Run 0 of each scheme, step by step.
    pub histories: Vec<History>,
    /// The Monte Carlo RMS error of each scheme's estimated states against time.
    pub mc_rms_histories: Vec<crate::StateSeries>,
    /// The Cramér-Rao bound (1σ) of each scheme's estimated states against time.
    pub bound_histories: Vec<crate::StateSeries>,
}

/// The final results of one scheme in one run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct RunOutcome {
    /// Final error of every state (0 for held ones; model order).
    pub error: Vec<f64>,
    /// Final variance of every state (model order).
    pub variance: Vec<f64>,
    /// Final NEES.
    pub nees: f64,
    /// Final error of the study's target, $c^Te$ ([`crate::target`]).
    pub target_error: f64,
    /// The filter's final variance of the target, $c^TPc$.
    pub target_variance: f64,
}

/// One run: its schemes' filters and the truth it ran against (the nominal `truth` unless
/// the scenario has process noise, then its own realisation).
pub(crate) fn one_run(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    mc: &MonteCarloConfig,
    run: usize,
    record: bool,
) -> Result<(Vec<SchemeRun>, Option<TruthTrajectory>), FilterError> {
    let mut rng = run_rng(mc.seed, run as u64);
    let offset: Vec<f64> = (0..scenario.model.states().len())
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let (meas, own) = if scenario.has_process_noise() {
        // The measurement noise first (the same draws as without process noise), then the
        // process noise of this run's truth.
        let sigma = scenario.noise_sigma();
        let draws: Vec<Vec<f64>> = truth
            .outputs
            .iter()
            .map(|y| y.iter().map(|_| StandardNormal.sample(&mut rng)).collect())
            .collect();
        let own = simulate_noisy_truth(scenario, &mut rng)?;
        let rows: Vec<Vec<f64>> = own
            .outputs
            .iter()
            .zip(&draws)
            .map(|(y, a): (&Vec<f64>, &Vec<f64>)| {
                y.iter().zip(a).map(|(y, a)| y + sigma * a).collect()
            })
            .collect();
        let n = truth.outputs.first().map_or(0, Vec::len);
        (
            Measurements::new(own.times[1..].to_vec(), n, &rows)?,
            Some(own),
        )
    } else {
        (measure(truth, scenario.noise_sigma(), &mut rng), None)
    };
    let t = own.as_ref().unwrap_or(truth);
    let runs = run_schemes(
        scenario,
        schemes,
        &meas,
        &t.states[0],
        t.final_state(),
        mc.randomize_prior.then_some(offset.as_slice()),
        record,
    )?;
    Ok((runs, own))
}

/// The final results of one run of one scheme; `target` are the study target's weights over
/// the model's states.
pub(crate) fn outcome(
    r: &SchemeRun,
    final_time: f64,
    target: &[f64],
) -> Result<RunOutcome, FilterError> {
    let t = &r.ekf.covariance;
    let error = r.final_error();
    let (target_error, target_variance) = crate::target::run_values(target, &error, t);
    Ok(RunOutcome {
        variance: (0..t.nrows()).map(|i| t[(i, i)]).collect(),
        nees: r.ekf.nees(&r.truth_final, final_time)?,
        error,
        target_error,
        target_variance,
    })
}

/// Run the Monte Carlo: `mc.runs` runs of every scheme on fresh noise, in parallel.
/// Returns `outcomes[run][scheme]`.
///
/// # Errors
/// Scenario, scheme and filter errors; [`FilterError::InvalidCount`] for zero runs.
pub fn monte_carlo(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    mc: &MonteCarloConfig,
) -> Result<Vec<Vec<RunOutcome>>, FilterError> {
    monte_carlo_with_progress(scenario, schemes, truth, mc, &|| {})
}

/// [`monte_carlo`], calling `done` once after each finished run (from any thread), e.g. to
/// advance a progress bar.
///
/// # Errors
/// As [`monte_carlo`].
pub fn monte_carlo_with_progress(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    mc: &MonteCarloConfig,
    done: &(dyn Fn() + Sync),
) -> Result<Vec<Vec<RunOutcome>>, FilterError> {
    scenario.validate()?;
    validate_schemes(scenario.model.states(), schemes)?;
    check_run_count(mc)?;
    let c = alignlab_model::Target::default().weights(scenario.model.states())?;
    (0..mc.runs)
        .into_par_iter()
        .map(|r| {
            let (runs, _) = one_run(scenario, schemes, truth, mc, r, false)?;
            let t_end = truth.times.last().copied().unwrap_or(0.0);
            let out = runs.iter().map(|r| outcome(r, t_end, &c)).collect();
            done();
            out
        })
        .collect()
}

/// 1 to 1e8 Monte Carlo runs.
pub(crate) fn check_run_count(mc: &MonteCarloConfig) -> Result<(), FilterError> {
    if mc.runs == 0 || mc.runs > 100_000_000 {
        return Err(FilterError::InvalidCount {
            key: "runs",
            expected: "1 to 1e8 Monte Carlo runs",
            found: mc.runs,
        });
    }
    Ok(())
}

fn history(r: &SchemeRun, truth: &TruthTrajectory, at: &FrameStates) -> History {
    let set = r.ekf.estimated;
    let idx = set.indices();
    let trace = r.ekf.trace.as_ref().expect("recorded run");
    let truth_v: Vec<Vec<f64>> = truth
        .states
        .iter()
        .map(|x| r.frame.to_virtual(at, x))
        .collect();
    History {
        scheme: r.name.clone(),
        times: trace.times.clone(),
        states: set.names(),
        estimate: idx
            .iter()
            .map(|&i| trace.estimates.iter().map(|e| e[i]).collect())
            .collect(),
        sigma: idx
            .iter()
            .map(|&i| trace.sigmas.iter().map(|s| s[i]).collect())
            .collect(),
        truth: idx
            .iter()
            .map(|&i| truth_v.iter().map(|x| x[i]).collect())
            .collect(),
    }
}

fn frame_summary(
    scenario: &FilterSetup,
    truth: &TruthTrajectory,
    at: &FrameStates,
) -> Result<FrameSummary, FilterError> {
    let frame = VirtualFrame::gyro_axes(at, &scenario.truth);
    let res = FrameResiduals::of(at, &scenario.truth, &frame);
    let (dyn_max, out_max) =
        with_model!(&scenario.model, |m| mismatch_maxima(&m, at, &frame, truth))?;
    let exact = |s: State| res.exact[at.position(s).expect("a frame state")];
    Ok(FrameSummary {
        theta: frame.theta,
        second_order_residual: res.max_abs,
        exact_zeroed_angles: [exact(State::DSx), exact(State::DOx), exact(State::DOz)],
        dynamics_mismatch: dyn_max,
        output_mismatch: out_max,
    })
}

/// max_t of |f(x', t) − f(x, t)| and |h(x', t) − h(x, t)| along the truth.
fn mismatch_maxima<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    at: &FrameStates,
    frame: &VirtualFrame,
    truth: &TruthTrajectory,
) -> Result<(Vec<f64>, Vec<f64>), FilterError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut dyn_max = [0.0f64; ND];
    let mut out_max = [0.0f64; NY];
    for (x, &t) in truth.states.iter().zip(&truth.times) {
        let x: [f64; NX] = fixed("truth state", x)?;
        let (d, o) = mismatch_in(model, at, &x, frame, t);
        for i in 0..ND {
            dyn_max[i] = dyn_max[i].max(d[i].abs());
        }
        for i in 0..NY {
            out_max[i] = out_max[i].max(o[i].abs());
        }
    }
    Ok((dyn_max.to_vec(), out_max.to_vec()))
}

/// The covariance analysis of one scheme: bound, consider terms, the information it was
/// computed from, the model-mismatch term and the truth in the scheme's frame.
type CovarianceParts = (Bound, NamedMaps, InformationAnalysis, Vec<f64>, Vec<f64>);

/// The covariance analysis of one scheme: bound, consider terms, variance reduction.
fn covariance_analysis(
    scenario: &FilterSetup,
    scheme: &Scheme,
    truth: &TruthTrajectory,
    earlier: &[(String, StateSet, Bound)],
    at: &FrameStates,
) -> Result<CovarianceParts, FilterError> {
    let states = scenario.model.states();
    let set = scheme.state_set(states)?;
    let frame = scheme.frame_of(at, &scenario.truth);
    let x0 = frame.to_virtual(at, &scenario.truth);
    let x1 = frame.to_virtual(at, truth.final_state());
    let times = &truth.times[1..];
    let info = information_analysis(
        &scenario.model,
        &x0,
        times,
        scenario.noise_sigma(),
        scenario.filter_substeps,
    )?;
    let mut bound = info.bound(set, &scenario.prior_sigma)?;
    if scenario.has_process_noise() {
        // The states keep moving: the bound at t_N is the Riccati posterior (information
        // module docs); J^{-1} still describes X(0).
        bound.final_covariance = info.posterior(set, &scenario.prior_sigma, &|dt| {
            scenario.process_noise_over(dt)
        })?;
    }
    let mut consider = Vec::new();
    for (c, delta) in held_offsets(scenario, scheme, &x0, earlier)? {
        let bias = info.consider_bias(&bound, c, delta)?;
        consider.push((c.name().to_owned(), StateMap::from_set(set, &bias)));
    }
    let mm = model_mismatch(&info, &bound, truth, &x1)?;
    consider.push((MODEL_MISMATCH.to_owned(), StateMap::from_set(set, &mm)));
    Ok((bound, NamedMaps(consider), info, mm, x0))
}

/// Each state `scheme` does not estimate with the amount its consider term is for, true −
/// assumed in the scheme's frame (`x0` the truth there): the truth against zero, the prior
/// mean or the held value, and for a state compensated from an earlier scheme the 1σ of
/// that scheme's bound (a random amount). Model order.
fn held_offsets(
    scenario: &FilterSetup,
    scheme: &Scheme,
    x0: &[f64],
    earlier: &[(String, StateSet, Bound)],
) -> Result<Vec<(State, f64)>, FilterError> {
    let states = scenario.model.states();
    let set = scheme.state_set(states)?;
    let mut out = Vec::new();
    for (i, &c) in states
        .iter()
        .enumerate()
        .filter(|(_, s)| !set.contains(**s))
    {
        let delta = match scheme.held_value(c) {
            HeldValue::Zero => x0[i],
            HeldValue::PriorMean => x0[i] - scenario.prior_mean[i],
            HeldValue::Value(v) => x0[i] - v,
            HeldValue::FromScheme(name) => {
                let (_, eset, eb) =
                    earlier.iter().find(|(n, _, _)| *n == name).ok_or_else(|| {
                        FilterError::MissingEarlierRun {
                            scheme: scheme.name.clone(),
                            needs: name.clone(),
                        }
                    })?;
                let pos = eset.iter().position(|s| s == c).unwrap_or(0);
                eb.final_covariance[(pos, pos)].sqrt()
            }
        };
        out.push((c, delta));
    }
    Ok(out)
}

/// The final-time error of the estimated states of `bound` caused by the truth `truth`
/// departing from the filter model's nominal trajectory in `info` (both at the true
/// parameters): the truth's outputs against the nominal outputs, and its final state `x1`
/// (in the filter's frame) against the nominal final state
/// ([`InformationAnalysis::residual_bias`]). In the bound's order.
///
/// # Errors
/// As [`InformationAnalysis::residual_bias`].
pub fn model_mismatch(
    info: &InformationAnalysis,
    bound: &Bound,
    truth: &TruthTrajectory,
    x1: &[f64],
) -> Result<Vec<f64>, FilterError> {
    let (residuals, offset) = mismatch_inputs(info, truth, x1);
    info.residual_bias(bound, &residuals, &offset)
}

/// The truth's outputs against the nominal outputs of `info`, and the nominal final state
/// against the truth's final state `x1` (in the filter's frame): what the model mismatch is
/// made of.
fn mismatch_inputs(
    info: &InformationAnalysis,
    truth: &TruthTrajectory,
    x1: &[f64],
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let residuals: Vec<Vec<f64>> = truth
        .outputs
        .iter()
        .zip(&info.nominal_outputs)
        .map(|(y, m)| y.iter().zip(m).map(|(a, b)| a - b).collect())
        .collect();
    let offset: Vec<f64> = info
        .nominal_final
        .iter()
        .zip(x1)
        .map(|(a, b)| a - b)
        .collect();
    (residuals, offset)
}

/// What the joint prediction under process noise needs of one scheme (module
/// [`crate::joint`], J5-J6).
struct JointParts {
    info: InformationAnalysis,
    bound: Bound,
    x0: Vec<f64>,
    residuals: Vec<Vec<f64>>,
    final_offset: Vec<f64>,
}

/// The error budget of the target for one scheme (T5), when it estimates every term of it.
fn target_budget(
    scenario: &FilterSetup,
    target: &alignlab_model::Target,
    scheme: &Scheme,
    info: &InformationAnalysis,
    bound: &Bound,
    report: &crate::target::TargetReport,
) -> Result<Option<crate::target::ErrorBudget>, FilterError> {
    let states = scenario.model.states();
    let set = bound.estimated;
    let Ok(ce) = crate::target::estimated_weights(target, set, states, scheme.frame) else {
        return Ok(None);
    };
    let mut c = vec![0.0; states.len()];
    for (&i, w) in set.indices().iter().zip(&ce) {
        c[i] = *w;
    }
    let shares = info.target_budget(
        set,
        &scenario.prior_sigma,
        &|dt| scenario.process_noise_over(dt),
        &c,
    )?;
    Ok(Some(crate::target::ErrorBudget::from_shares(
        &shares,
        states,
        scenario.model.outputs(),
        set,
        report.bound.map_or(f64::NAN, |b| b * b),
        &report.consider,
    )))
}

/// The prior-mean error d = prior mean − truth (the scheme's frame).
fn prior_error(scenario: &FilterSetup, x0: &[f64]) -> Vec<f64> {
    scenario
        .prior_mean
        .iter()
        .zip(x0)
        .map(|(m, x)| m - x)
        .collect()
}

/// The prediction of one scheme from per-state vectors over all the model's states.
fn prediction_of(
    set: StateSet,
    mean_fixed: &[f64],
    sigma_noise: &[f64],
    sigma_prior_drawn: &[f64],
    deterministic: &[f64],
) -> LinearPrediction {
    let idx = set.indices();
    let pick = |v: &[f64]| StateMap::from_set(set, &idx.iter().map(|&i| v[i]).collect::<Vec<_>>());
    let rms_fixed: Vec<f64> = mean_fixed
        .iter()
        .zip(sigma_noise)
        .map(|(m, s)| m.hypot(*s))
        .collect();
    LinearPrediction {
        mean_fixed_prior: pick(mean_fixed),
        sigma_noise: pick(sigma_noise),
        rms_fixed_prior: pick(&rms_fixed),
        sigma_prior_drawn: pick(sigma_prior_drawn),
        deterministic: pick(deterministic),
    }
}

impl LinearPrediction {
    /// A prediction with no states (replaced once every scheme's part is known).
    fn empty() -> Self {
        let m = || StateMap(Vec::new());
        Self {
            mean_fixed_prior: m(),
            sigma_noise: m(),
            rms_fixed_prior: m(),
            sigma_prior_drawn: m(),
            deterministic: m(),
        }
    }
}

/// The covariance analysis of `schemes` alone, without simulation: each scheme's bound
/// (the Fisher bound, or the Riccati posterior under process noise) along the nominal truth,
/// in scheme order. What a density fit needs ([`crate::noise_fit`]).
///
/// # Errors
/// Any scenario or scheme error.
pub fn bounds(scenario: &FilterSetup, schemes: &[Scheme]) -> Result<Vec<Bound>, FilterError> {
    Ok(covariance_budgets(scenario, schemes)?
        .into_iter()
        .map(|b| b.bound)
        .collect())
}

/// [`bounds`] with each scheme's consider terms beside its bound: the final-time error of
/// its estimated states caused by each state it does not estimate, off by its stated amount
/// (true − assumed; for a state compensated from another scheme the 1σ of that scheme's
/// bound), and by the model mismatch — the terms [`SchemeReport::consider`] reports, without
/// the Monte Carlo.
///
/// # Errors
/// Any scenario or scheme error.
pub fn covariance_budgets(
    scenario: &FilterSetup,
    schemes: &[Scheme],
) -> Result<Vec<CovarianceBudget>, FilterError> {
    let states = scenario.model.states();
    validate_schemes(states, schemes)?;
    let at = FrameStates::of(states)?;
    let truth = simulate_truth(scenario)?;
    let mut earlier: Vec<(String, StateSet, Bound)> = Vec::new();
    let mut out = Vec::with_capacity(schemes.len());
    for s in schemes {
        let (bound, consider, _, _, x0) = covariance_analysis(scenario, s, &truth, &earlier, &at)?;
        let offsets = held_offsets(scenario, s, &x0, &earlier)?;
        earlier.push((s.name.clone(), s.state_set(states)?, bound.clone()));
        out.push(CovarianceBudget {
            bound,
            consider,
            offsets,
        });
    }
    Ok(out)
}

/// One scheme's covariance analysis without the Monte Carlo ([`covariance_budgets`]).
#[derive(Clone, Debug, PartialEq)]
pub struct CovarianceBudget {
    /// The bound (Fisher, or the Riccati posterior under process noise).
    pub bound: Bound,
    /// The consider terms, as [`SchemeReport::consider`]: per state not estimated, the
    /// final-time error of the estimated states it causes, and the model mismatch's.
    pub consider: NamedMaps,
    /// Per state not estimated, the amount (true − assumed, in the scheme's frame) its
    /// consider term is for: fixed for a state held at zero, at the prior mean or at a
    /// value; the 1σ of the compensating scheme's bound for a compensated one
    /// ([`Scheme::held_value`]).
    pub offsets: Vec<(State, f64)>,
}

/// The full study of `schemes` on `scenario`: truth, single run (run 0, recorded), Monte
/// Carlo, Fisher bounds, consider terms and the frame diagnostics, with the default target
/// φy ([`analyze_for`] for another).
///
/// # Errors
/// Any scenario, scheme, Monte Carlo or filter error.
pub fn analyze(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
) -> Result<FilterAnalysis, FilterError> {
    analyze_with_progress(scenario, schemes, mc, &|| {})
}

/// [`analyze`], calling `done` once after each finished Monte Carlo run (from any thread).
///
/// # Errors
/// As [`analyze`].
pub fn analyze_with_progress(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
    done: &(dyn Fn() + Sync),
) -> Result<FilterAnalysis, FilterError> {
    analyze_for(
        scenario,
        schemes,
        mc,
        &alignlab_model::Target::default(),
        done,
    )
}

/// [`analyze_with_progress`] about the target `target` ([`crate::target`]): every scheme's
/// report carries the target's bound, Monte Carlo, NEES, consider budget and estimability.
/// The per-state numbers do not depend on the target.
///
/// # Errors
/// As [`analyze`]; [`FilterError::Model`] for a target with a state the model lacks.
pub fn analyze_for(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
    target: &alignlab_model::Target,
    done: &(dyn Fn() + Sync),
) -> Result<FilterAnalysis, FilterError> {
    let (weights, at, truth) = prepare(scenario, schemes, target)?;
    let blocks = crate::series::run_blocks(mc.runs).len();
    let part = crate::series::monte_carlo_part(
        scenario,
        schemes,
        &truth,
        mc,
        &at,
        &weights,
        0..blocks,
        done,
    )?;
    let (outcomes, rms) = crate::series::combine_parts(scenario, schemes, &truth, mc, vec![part])?;
    finish(
        scenario, schemes, mc, target, &weights, &at, &truth, outcomes, rms,
    )
}

/// The study's checks, the target's weights over the model's states, the frame states and
/// the nominal truth.
fn prepare(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    target: &alignlab_model::Target,
) -> Result<(Vec<f64>, FrameStates, TruthTrajectory), FilterError> {
    scenario.validate()?;
    let states = scenario.model.states();
    validate_schemes(states, schemes)?;
    let weights = target.weights(states)?;
    // The study reports the gyro-axes frame diagnostics: the model must carry the frame's
    // states (misalignments and installation angles).
    let at = FrameStates::of(states)?;
    let truth = simulate_truth(scenario)?;
    Ok((weights, at, truth))
}

/// Shard `index` of `count` (1-based) of the Monte Carlo of [`analyze_for`]: its whole
/// blocks of runs ([`crate::series::shard_blocks`]), each run seeded from `mc.seed` and its
/// run index, so the parts of every shard, given to [`analyze_parts`], give the analysis of
/// the unsharded run bit for bit.
///
/// # Errors
/// As [`analyze_for`]; [`FilterError::InvalidCount`] for a shard spec out of range or more
/// shards than the Monte Carlo has blocks.
pub fn monte_carlo_shard(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
    target: &alignlab_model::Target,
    index: usize,
    count: usize,
    done: &(dyn Fn() + Sync),
) -> Result<crate::series::MonteCarloPart, FilterError> {
    check_run_count(mc)?;
    let blocks = crate::series::shard_blocks(mc.runs, index, count)?;
    let (weights, at, truth) = prepare(scenario, schemes, target)?;
    crate::series::monte_carlo_part(scenario, schemes, &truth, mc, &at, &weights, blocks, done)
}

/// [`analyze_for`] from the Monte Carlo's parts ([`monte_carlo_shard`] of every shard, in
/// shard order) instead of running it: the same analysis bit for bit.
///
/// # Errors
/// As [`analyze_for`]; [`FilterError::InvalidCount`] for parts that do not tile the Monte
/// Carlo's blocks or do not fit its schemes, states and times.
pub fn analyze_parts(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
    target: &alignlab_model::Target,
    parts: Vec<crate::series::MonteCarloPart>,
) -> Result<FilterAnalysis, FilterError> {
    check_run_count(mc)?;
    let (weights, at, truth) = prepare(scenario, schemes, target)?;
    let (outcomes, rms) = crate::series::combine_parts(scenario, schemes, &truth, mc, parts)?;
    finish(
        scenario, schemes, mc, target, &weights, &at, &truth, outcomes, rms,
    )
}

/// Everything of [`analyze_for`] after the Monte Carlo.
#[allow(clippy::too_many_arguments)]
fn finish(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    mc: &MonteCarloConfig,
    target: &alignlab_model::Target,
    weights: &[f64],
    at: &FrameStates,
    truth: &TruthTrajectory,
    outcomes: Vec<Vec<RunOutcome>>,
    mc_rms_histories: Vec<crate::StateSeries>,
) -> Result<FilterAnalysis, FilterError> {
    let states = scenario.model.states();
    let (single, single_truth) = one_run(scenario, schemes, truth, mc, 0, true)?;
    let mut earlier: Vec<(String, StateSet, Bound)> = Vec::new();
    let mut linear: Vec<(String, LinearError)> = Vec::new();
    let mut parts: Vec<JointParts> = Vec::new();
    let mut reports = Vec::with_capacity(schemes.len());
    let n_runs = outcomes.len();
    let process_noise = scenario.has_process_noise();
    for (j, s) in schemes.iter().enumerate() {
        let set = s.state_set(states)?;
        let idx = set.indices();
        let (bound, consider, info, mm, x0) =
            covariance_analysis(scenario, s, truth, &earlier, at)?;
        let prediction = if process_noise {
            // Filled in below, jointly over every scheme (J5, J6).
            LinearPrediction::empty()
        } else {
            let lin = linear_error(
                &info,
                &bound,
                s,
                &x0,
                &scenario.prior_mean,
                &scenario.prior_sigma,
                &mm,
                &linear,
            )?;
            let d_fixed = prior_error(scenario, &x0);
            let p = prediction_of(
                set,
                &lin.mean_fixed_prior(&d_fixed),
                &lin.sigma_noise(&info),
                &lin.sigma_prior_drawn(&info, &scenario.prior_sigma),
                lin.c.as_slice(),
            );
            linear.push((s.name.clone(), lin));
            p
        };
        let variance_reduction = info.variance_reduction(&bound);
        let nf = n_runs as f64;
        let col = |f: &dyn Fn(&RunOutcome, usize) -> f64| -> Vec<f64> {
            idx.iter()
                .map(|&i| outcomes.iter().map(|o| f(&o[j], i)).sum::<f64>() / nf)
                .collect()
        };
        let mean = col(&|o, i| o.error[i]);
        let rms: Vec<f64> = col(&|o, i| o.error[i] * o.error[i])
            .into_iter()
            .map(f64::sqrt)
            .collect();
        let std: Vec<f64> = idx
            .iter()
            .zip(&mean)
            .map(|(&i, m)| {
                if n_runs < 2 {
                    0.0
                } else {
                    let ss: f64 = outcomes.iter().map(|o| (o[j].error[i] - m).powi(2)).sum();
                    (ss / (nf - 1.0)).sqrt()
                }
            })
            .collect();
        let sigma: Vec<f64> = col(&|o, i| o.variance[i])
            .into_iter()
            .map(f64::sqrt)
            .collect();
        let nees_mean = outcomes.iter().map(|o| o[j].nees).sum::<f64>() / nf;
        let (lower, upper) = nees_interval(n_runs, set.len());
        let single_err = single[j].final_error();
        let t_end = truth.times.last().copied().unwrap_or(0.0);
        let reference = crate::target::reference_information(
            &scenario.model,
            &x0,
            &truth.times[1..],
            scenario.noise_sigma(),
            scenario.filter_substeps,
        )?;
        let mut target_report = crate::target::report(
            target,
            states,
            s.frame,
            &info,
            Some(&reference),
            &bound,
            &consider,
            &outcomes,
            j,
            &outcome(&single[j], t_end, weights)?,
        )?;
        target_report.budget = target_budget(scenario, target, s, &info, &bound, &target_report)?;
        reports.push(SchemeReport {
            name: s.name.clone(),
            frame: s.frame,
            states: set.names(),
            single_run_error: StateMap::from_set(
                set,
                &idx.iter().map(|&i| single_err[i]).collect::<Vec<_>>(),
            ),
            mc_rms: StateMap::from_set(set, &rms),
            mc_mean: StateMap::from_set(set, &mean),
            mc_std: StateMap::from_set(set, &std),
            filter_sigma: StateMap::from_set(set, &sigma),
            bound: StateMap::from_set(set, &bound.final_sigma()),
            nees: NeesSummary {
                mean: nees_mean,
                lower,
                upper,
                runs: n_runs,
                states: set.len(),
            },
            consider,
            variance_reduction: StateMap::from_set(set, &variance_reduction),
            linear_prediction: prediction,
            target: target_report,
        });
        if process_noise {
            let x1 = s
                .frame_of(at, &scenario.truth)
                .to_virtual(at, truth.final_state());
            let (residuals, final_offset) = mismatch_inputs(&info, truth, &x1);
            parts.push(JointParts {
                info,
                bound: bound.clone(),
                x0,
                residuals,
                final_offset,
            });
        }
        earlier.push((s.name.clone(), set, bound));
    }
    if process_noise {
        let joint: Vec<JointScheme<'_>> = parts
            .iter()
            .zip(schemes)
            .map(|(p, s)| JointScheme {
                scheme: s,
                info: &p.info,
                bound: &p.bound,
                x0: &p.x0,
                residuals: &p.residuals,
                final_offset: &p.final_offset,
            })
            .collect();
        let errors =
            process_noise_errors(&joint, &scenario.prior_mean, &scenario.prior_sigma, &|dt| {
                scenario.process_noise_over(dt)
            })?;
        for ((r, e), (s, p)) in reports
            .iter_mut()
            .zip(&errors)
            .zip(schemes.iter().zip(&parts))
        {
            let set = s.state_set(states)?;
            r.linear_prediction = prediction_of(
                set,
                &e.mean_fixed_prior(&prior_error(scenario, &p.x0)),
                &e.sigma_noise(),
                &e.sigma_prior_drawn(&scenario.prior_sigma),
                e.c.as_slice(),
            );
        }
    }
    let run0_truth = single_truth.as_ref().unwrap_or(truth);
    let histories = single.iter().map(|r| history(r, run0_truth, at)).collect();
    let bound_histories = crate::series::bound_histories(scenario, schemes, truth, at)?;
    Ok(FilterAnalysis {
        report: FilterReport {
            monte_carlo: *mc,
            schemes: reports,
            frame: frame_summary(scenario, truth, at)?,
        },
        histories,
        mc_rms_histories,
        bound_histories,
    })
}
