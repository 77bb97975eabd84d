//! The target of a filter study: the numbers of one linear functional of the final state,
//!
//! $$ \tau = c^T X(t_N), $$
//!
//! beside the per-state numbers ([`alignlab_model::Target`]: a state, a combination of states
//! of one unit, or a named target). Every quantity is taken in the scheme's frame, as the
//! per-state numbers are (a gyro-axes scheme's φy is the azimuth of its virtual frame).
//!
//! With $c_e$ the weights of the estimated states e:
//!
//! - **bound**: $\sigma_\tau = \sqrt{c_e^T P_N c_e}$ with $P_N$ the bound's final covariance
//!   (the Cramér-Rao bound $\Psi_{N,ee}J^{-1}\Psi_{N,ee}^T$, or the Riccati posterior under
//!   process noise; [`crate::information`]), (T1);
//! - **Monte Carlo**: the error of run r is $e_{\tau,r} = c_e^T(\hat X_e - X_e)(t_N)$, its
//!   RMS, mean and sample standard deviation over the runs, and the filter's own
//!   $\sigma_{\tau,r}^2 = c_e^T P_r c_e$ (root of the run average), (T2);
//! - **NEES of the target**: $\epsilon_{\tau,r} = e_{\tau,r}^2/\sigma_{\tau,r}^2$, one degree
//!   of freedom, its average against the 95 % interval of [`crate::nees_interval`] with one
//!   state, (T3);
//! - **consider budget**: each omitted state's final-time error carried to the target,
//!   $c_e^T b_c$, and the model-mismatch term likewise, (T4);
//! - **error budget**: the final variance $c_e^TP_Nc_e$ split into the shares of each
//!   estimated state's prior, each state's process noise and each output's measurement
//!   noise, carried through the closed-loop recursion of the linearised filter with its own
//!   gains, so the shares sum to the Riccati variance to round-off
//!   ([`crate::InformationAnalysis::target_budget`]); the consider terms beside it as
//!   variances, (T5).
//!
//! A scheme that holds a term of the target instead of estimating it has no number for it:
//! the target's estimate would carry the held value's error, which no bound above covers. The
//! report lists the held terms instead.
//!
//! **Estimability.** $c^TX(t_N)$ is estimable from the outputs, apart from the prior, when
//! $c_0 = \Psi_{N,ee}^T c_e$ (the functional carried back to $X(0)$) has no component along
//! the null space of the prior-free information $G_{ee} = \sum_k S_{k,e}^TS_{k,e}$, with
//! $S_k = H_k\Psi_k$ the output sensitivity ([`crate::InformationAnalysis`]). That test is
//! the time-varying observability of the run ([`alignlab_observability::time_varying`]); when it fails, the bound above
//! is set by the prior along the null direction: it is *prior-limited*, not a statement about
//! what the rotation determines.

use crate::analysis::{NeesSummary, RunOutcome, nees_interval};
use crate::information::{Bound, InformationAnalysis};
use crate::scheme::SchemeFrame;
use alignlab_model::{State, StateSet, Target};
use alignlab_observability::TolerancePolicy;
use alignlab_observability::time_varying::{Estimability, TimeVaryingObservability};
use schemars::JsonSchema;
use serde::Serialize;

/// The numbers of the target for one scheme (SI, the target's unit: rad for angles).
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct TargetReport {
    /// The target.
    pub target: Target,
    /// Terms of the target the scheme holds instead of estimating; when any, the numbers
    /// below are absent.
    pub held: Vec<State>,
    /// Whether the target is estimable from the outputs for this scheme's states, model and
    /// profile (module docs); `None` when the scheme holds a term of it.
    pub estimable: Option<bool>,
    /// Whether the bound is set by the prior (the target is not estimable): then the bound
    /// and the Monte Carlo spread measure the prior, not the alignment.
    pub prior_limited: bool,
    /// The relative component of $\Psi_N^Tc$ along the null space of the prior-free
    /// information (0 for an estimable target).
    pub null_component: Option<f64>,
    /// The null direction the target overlaps most, when not estimable.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub null_direction: Option<alignlab_observability::SparseDirection>,
    /// Final error of run 0.
    pub single_run_error: Option<f64>,
    /// RMS of the final errors over the Monte Carlo (T2).
    pub mc_rms: Option<f64>,
    /// Mean of the final errors.
    pub mc_mean: Option<f64>,
    /// Sample standard deviation of the final errors (N − 1).
    pub mc_std: Option<f64>,
    /// The filter's own final σ of the target (root of the run-averaged variance).
    pub filter_sigma: Option<f64>,
    /// The bound (1σ) of the target at the final time (T1).
    pub bound: Option<f64>,
    /// Average NEES of the target (one degree of freedom) with its 95 % interval (T3).
    pub nees: Option<NeesSummary>,
    /// Final-time error of the target caused by each omitted state and by the model
    /// mismatch, in the order of the scheme's consider budget (T4).
    pub consider: Vec<(String, f64)>,
    /// The target's final variance split by source (T5); absent when the scheme holds a term
    /// of the target (and in documents written before the budget existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub budget: Option<ErrorBudget>,
}

/// What a share of the error budget comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BudgetSource {
    /// The prior of one estimated state (its initial uncertainty).
    Prior,
    /// The process noise driving one estimated state.
    ProcessNoise,
    /// The measurement noise of one output.
    MeasurementNoise,
    /// A state the scheme holds instead of estimating, off by its stated amount, or the
    /// model mismatch: the square of its consider term (T4), beside the bound, not in it.
    Held,
}

/// One source's share of the target's final variance.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct BudgetShare {
    /// What kind of source.
    pub source: BudgetSource,
    /// The state (prior, process noise, held), output (measurement noise) or
    /// `model_mismatch` it belongs to.
    pub name: String,
    /// Its share of the variance, in the target's SI unit squared (rad² for an angle).
    pub variance: f64,
    /// The share as a fraction of [`ErrorBudget::total_variance`].
    pub fraction: f64,
}

/// The error budget of the target (T5): its final variance split into the shares of each
/// estimated state's prior, each state's process noise and each output's measurement noise,
/// exact for the linearised filter ([`crate::InformationAnalysis::target_budget`]), and the
/// held states' consider terms beside it.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct ErrorBudget {
    /// The sum of the prior, process-noise and measurement-noise shares.
    pub total_variance: f64,
    /// $c^TP_Nc$ of the Riccati recursion whose gains the budget carries the sources
    /// through; equal to `total_variance` to round-off.
    pub riccati_variance: f64,
    /// The square of the reported bound (the Fisher bound without process noise, equal to
    /// the Riccati variance in exact arithmetic; the Riccati posterior with it).
    pub bound_variance: f64,
    /// Prior shares of every estimated state, then process-noise shares of the states it
    /// drives, then measurement-noise shares of every output, in the model's orders.
    pub shares: Vec<BudgetShare>,
    /// The held states' and the model mismatch's consider terms as variances (not part of
    /// `total_variance`; their fraction is against it).
    pub held: Vec<BudgetShare>,
}

impl ErrorBudget {
    /// The budget from the source shares of the model's `states` and `outputs` (the
    /// estimated subset `set`), the bound variance and the target's consider terms.
    #[must_use]
    pub fn from_shares(
        shares: &crate::information::SourceShares,
        states: &[State],
        outputs: &[alignlab_model::Output],
        set: StateSet,
        bound_variance: f64,
        consider: &[(String, f64)],
    ) -> Self {
        let total = shares.total();
        let frac = |v: f64| if total > 0.0 { v / total } else { 0.0 };
        let share = |source, name: &str, variance: f64| BudgetShare {
            source,
            name: name.to_owned(),
            variance,
            fraction: frac(variance),
        };
        let mut out = Vec::new();
        for (i, s) in states.iter().enumerate().filter(|(_, s)| set.contains(**s)) {
            out.push(share(BudgetSource::Prior, s.name(), shares.prior[i]));
        }
        for (i, s) in states.iter().enumerate().filter(|(_, s)| set.contains(**s)) {
            if shares.process_noise[i] > 0.0 {
                out.push(share(
                    BudgetSource::ProcessNoise,
                    s.name(),
                    shares.process_noise[i],
                ));
            }
        }
        for (o, y) in outputs.iter().enumerate() {
            out.push(share(
                BudgetSource::MeasurementNoise,
                y.name(),
                shares.measurement_noise.get(o).copied().unwrap_or(0.0),
            ));
        }
        let held = consider
            .iter()
            .map(|(k, v)| share(BudgetSource::Held, k, v * v))
            .collect();
        Self {
            total_variance: total,
            riccati_variance: shares.riccati_variance,
            bound_variance,
            shares: out,
            held,
        }
    }

    /// The sum of the shares of one kind.
    #[must_use]
    pub fn sum_of(&self, source: BudgetSource) -> f64 {
        self.shares
            .iter()
            .chain(&self.held)
            .filter(|s| s.source == source)
            .map(|s| s.variance)
            .sum()
    }
}

/// The weights c restricted to the estimated states `set` (in its order), or the target's
/// terms that `set` does not estimate. In the gyro-axes frame the installation angles that
/// build it (Δoz, Δox, Δsx) are zero by construction, not held: their terms drop out, so
/// that there φy + Δox is φ′y.
///
/// # Errors
/// The held terms, when there are any.
pub fn estimated_weights(
    target: &Target,
    set: StateSet,
    states: &[State],
    frame: SchemeFrame,
) -> Result<Vec<f64>, Vec<State>> {
    let by_construction = |s: State| {
        frame == SchemeFrame::GyroAxes && matches!(s, State::DOz | State::DOx | State::DSx)
    };
    let held: Vec<State> = target
        .terms
        .iter()
        .map(|(s, _)| *s)
        .filter(|s| !set.contains(*s) && !by_construction(*s))
        .collect();
    if !held.is_empty() {
        return Err(held);
    }
    let c = target
        .weights(states)
        .unwrap_or_else(|_| vec![0.0; states.len()]);
    Ok(set.indices().iter().map(|&i| c[i]).collect())
}

/// $c^T P c$ for a square `p` and weights `c` in its order. Zero weights add nothing, so for
/// one state with weight 1 it is that state's variance exactly.
pub fn quadratic(p: &nalgebra::DMatrix<f64>, c: &[f64]) -> f64 {
    let mut acc = 0.0;
    for (a, &ca) in c.iter().enumerate() {
        if ca == 0.0 {
            continue;
        }
        for (b, &cb) in c.iter().enumerate() {
            if cb == 0.0 {
                continue;
            }
            acc += ca * p[(a, b)] * cb;
        }
    }
    acc
}

/// $c_e^T v$ for a vector `v` over the estimated states and weights `ce` in the same order.
pub fn dot(ce: &[f64], v: &[f64]) -> f64 {
    ce.iter()
        .zip(v)
        .filter(|(c, _)| **c != 0.0)
        .map(|(c, x)| c * x)
        .sum()
}

/// The target's error and variance at the end of one run: $c^T e$ and $c^T P c$ over the
/// model's states (held states carry zero error and zero covariance).
pub(crate) fn run_values(
    c: &[f64],
    error: &[f64],
    covariance: &nalgebra::DMatrix<f64>,
) -> (f64, f64) {
    let e = c
        .iter()
        .zip(error)
        .filter(|(c, _)| **c != 0.0)
        .map(|(c, x)| c * x)
        .sum();
    (e, quadratic(covariance, c))
}

/// The estimability of the target with weights `ce` over the estimated states of `bound`
/// (module docs): the time-varying observability of the run
/// ([`alignlab_observability::time_varying`]) on the output sensitivities of `reference`
/// (the same information integrated with twice the steps, [`reference_information`]), with
/// those of `info` as the second integration whose difference bounds the integration error
/// (without a reference, on `info` alone), and the final transition of `info`.
///
/// # Errors
/// [`crate::FilterError::Observability`]: no samples, non-finite sensitivities, a reference
/// of another shape.
pub fn estimability(
    info: &InformationAnalysis,
    reference: Option<&InformationAnalysis>,
    bound: &Bound,
    ce: &[f64],
) -> Result<Estimability, crate::FilterError> {
    let idx = bound.estimated.indices();
    let n = idx.len();
    let names: Vec<State> = bound.estimated.iter().collect();
    let columns = |info: &InformationAnalysis| -> Vec<nalgebra::DMatrix<f64>> {
        info.output_sensitivities
            .iter()
            .map(|sk| nalgebra::DMatrix::from_fn(sk.nrows(), n, |r, j| sk[(r, idx[j])]))
            .collect()
    };
    let own = columns(info);
    let tv = match reference {
        Some(r) => TimeVaryingObservability::from_sensitivities_with_error(
            &names,
            &columns(r),
            Some(&own),
            TolerancePolicy::Default,
        ),
        None => {
            TimeVaryingObservability::from_sensitivities(&names, &own, TolerancePolicy::Default)
        }
    }?;
    // c0 = Ψ_eeᵀ c_e.
    let c0: Vec<f64> = (0..n)
        .map(|j| {
            (0..n)
                .map(|i| info.final_transition[(idx[i], idx[j])] * ce[i])
                .sum()
        })
        .collect();
    Ok(tv.estimability(&c0))
}

/// The information of `model` from `x0` at `times` integrated with twice the `substeps`:
/// the reference [`estimability`] compares the analysis's own information with.
///
/// # Errors
/// As [`crate::information_analysis`].
pub fn reference_information(
    model: &alignlab_model::PlatformModel,
    x0: &[f64],
    times: &[f64],
    noise_sigma: f64,
    substeps: usize,
) -> Result<InformationAnalysis, crate::FilterError> {
    crate::information_analysis(model, x0, times, noise_sigma, 2 * substeps.max(1))
}

/// The target's report of one scheme from its Monte Carlo outcomes (scheme `j` of each run),
/// run 0, the bound, the consider budget in the estimated order and the information.
#[allow(clippy::too_many_arguments)]
pub(crate) fn report(
    target: &Target,
    states: &[State],
    frame: SchemeFrame,
    info: &InformationAnalysis,
    reference: Option<&InformationAnalysis>,
    bound: &Bound,
    consider: &crate::NamedMaps,
    outcomes: &[Vec<RunOutcome>],
    j: usize,
    single: &RunOutcome,
) -> Result<TargetReport, crate::FilterError> {
    let set = bound.estimated;
    let ce = match estimated_weights(target, set, states, frame) {
        Ok(ce) => ce,
        Err(held) => {
            return Ok(TargetReport {
                target: target.clone(),
                held,
                estimable: None,
                prior_limited: false,
                null_component: None,
                null_direction: None,
                single_run_error: None,
                mc_rms: None,
                mc_mean: None,
                mc_std: None,
                filter_sigma: None,
                bound: None,
                nees: None,
                consider: Vec::new(),
                budget: None,
            });
        }
    };
    let est = estimability(info, reference, bound, &ce)?;
    let sigma = quadratic(&bound.final_covariance, &ce).sqrt();
    let n = outcomes.len();
    let nf = n as f64;
    let mean = outcomes.iter().map(|o| o[j].target_error).sum::<f64>() / nf;
    let rms = (outcomes
        .iter()
        .map(|o| o[j].target_error * o[j].target_error)
        .sum::<f64>()
        / nf)
        .sqrt();
    let std = if n < 2 {
        0.0
    } else {
        (outcomes
            .iter()
            .map(|o| (o[j].target_error - mean).powi(2))
            .sum::<f64>()
            / (nf - 1.0))
            .sqrt()
    };
    let filter_sigma = (outcomes.iter().map(|o| o[j].target_variance).sum::<f64>() / nf).sqrt();
    let nees_mean = outcomes
        .iter()
        .map(|o| o[j].target_error * o[j].target_error / o[j].target_variance)
        .sum::<f64>()
        / nf;
    let (lower, upper) = nees_interval(n, 1);
    let names = set.names();
    let consider = consider
        .0
        .iter()
        .map(|(k, m)| {
            let v: Vec<f64> = names.iter().map(|s| m.get(s).unwrap_or(0.0)).collect();
            (k.clone(), dot(&ce, &v))
        })
        .collect();
    Ok(TargetReport {
        target: target.clone(),
        held: Vec::new(),
        estimable: Some(est.estimable),
        prior_limited: !est.estimable,
        null_component: Some(est.null_component),
        null_direction: est.direction,
        single_run_error: Some(single.target_error),
        mc_rms: Some(rms),
        mc_mean: Some(mean),
        mc_std: Some(std),
        filter_sigma: Some(filter_sigma),
        bound: Some(sigma),
        nees: Some(NeesSummary {
            mean: nees_mean,
            lower,
            upper,
            runs: n,
            states: 1,
        }),
        consider,
        budget: None,
    })
}
