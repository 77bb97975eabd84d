//! Time series of a filter study beside run 0's history: the Monte Carlo RMS error and the
//! Cramér-Rao bound of every estimated state against time (the curves behind Figs. 7-11 and
//! the numbers behind Table 3 at every sample time, not only at the end).
//!
//! **Monte Carlo RMS.** With $e_r(t_k)$ the error (estimate − truth, in the scheme's frame) of
//! run r at $t_k$, over N runs
//!
//! $$ \mathrm{RMS}(t_k) = \Big(\tfrac1N \textstyle\sum_r e_r(t_k)^2\Big)^{1/2}, \tag{S1} $$
//!
//! whose last value is the final-time RMS of Table 3. The sum is taken over fixed blocks of
//! runs (their size depends only on N), each summed in run order, and the blocks are added in
//! order: the numbers are identical for any thread count.
//!
//! **Bound against time.** With the information of the samples up to $t_k$,
//! $G_k = \sum_{j \le k} S_j^TR^{-1}S_j$ (see [`crate::information`]), the bound on the
//! estimated states e at $t_k$ is
//!
//! $$ P_k = \Psi_{k,ee}\,\big(P_{0,e}^{-1} + G_{k,ee}\big)^{-1}\,\Psi_{k,ee}^T, \tag{S2} $$
//!
//! $P_0$ at $t_0 = 0$ and the bound of Table 3 at $t_N$. Only its diagonal (the 1σ) is
//! computed, with the same scaling as the final bound: $J^{-1} = D\tilde J^{-1}D$,
//! $\tilde J = I + DG_{ee}D$, $D = \mathrm{diag}(\sigma_0)$.

use crate::analysis::{RunOutcome, check_run_count, one_run, outcome};
use crate::error::FilterError;
use crate::frame::FrameStates;
use crate::information::{InformationAnalysis, information_analysis};
use crate::scenario::FilterSetup;
use crate::scheme::{Scheme, SchemeRun};
use crate::truth::TruthTrajectory;
use alignlab_model::StateSet;
use nalgebra::DMatrix;
use rayon::prelude::*;
use serde::Serialize;

/// One value per estimated state and sample time, for one scheme.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StateSeries {
    /// Scheme name.
    pub scheme: String,
    /// $t_0 = 0, t_1, \dots, t_N$, s (the times of [`crate::History`]).
    pub times: Vec<f64>,
    /// Estimated state names, in the model's order.
    pub states: Vec<&'static str>,
    /// `values[i][k]`: the value of state i at time k (SI).
    pub values: Vec<Vec<f64>>,
}

impl StateSeries {
    /// The series of the state called `name`, if estimated.
    #[must_use]
    pub fn of(&self, name: &str) -> Option<&[f64]> {
        self.states
            .iter()
            .position(|n| *n == name)
            .map(|i| self.values[i].as_slice())
    }
}

/// Runs per block of the RMS sum (S1): at least 64, and at most 256 blocks.
fn block_size(runs: usize) -> usize {
    runs.div_ceil(256).max(64)
}

/// The blocks of runs of a Monte Carlo of `runs` runs: `[start, end)` of each, in order.
#[must_use]
pub fn run_blocks(runs: usize) -> Vec<(usize, usize)> {
    let block = block_size(runs);
    (0..runs)
        .step_by(block)
        .map(|a| (a, (a + block).min(runs)))
        .collect()
}

/// The blocks (indices into [`run_blocks`]) of shard `index` of `count` (1-based) of a
/// Monte Carlo of `runs` runs: contiguous slices of whole blocks, so that the RMS sums (S1)
/// of the shards, added in order, are the unsharded sums bit for bit.
///
/// # Errors
/// [`FilterError::InvalidCount`] unless 1 ≤ index ≤ count ≤ the number of blocks.
pub fn shard_blocks(
    runs: usize,
    index: usize,
    count: usize,
) -> Result<std::ops::Range<usize>, FilterError> {
    let blocks = run_blocks(runs).len();
    if count == 0 || count > blocks {
        return Err(FilterError::InvalidCount {
            key: "shards",
            expected: "1 to the Monte Carlo's blocks of runs (at most 256; runs.div_ceil(256) \
                       runs, at least 64, per block): a shard holds whole blocks",
            found: count,
        });
    }
    if index == 0 || index > count {
        return Err(FilterError::InvalidCount {
            key: "shard index",
            expected: "1 ≤ I ≤ N",
            found: index,
        });
    }
    let at = |k: usize| k * blocks / count;
    Ok(at(index - 1)..at(index))
}

/// A slice of a Monte Carlo (whole blocks of runs): what one shard computes and a merge
/// needs. Merged in block order ([`combine_parts`]) the parts give the outcomes and the RMS
/// series of the unsharded Monte Carlo bit for bit.
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct MonteCarloPart {
    /// Runs of the whole Monte Carlo.
    pub runs: usize,
    /// The first block of the part (index into [`run_blocks`]).
    pub first_block: usize,
    /// The outcomes of the part's runs, `[run][scheme]`, in run order.
    pub outcomes: Vec<Vec<RunOutcome>>,
    /// Per block: Σ e² of every estimated state at every time, `[block][scheme][state][time]`,
    /// each summed in run order.
    pub sums: Vec<Vec<Vec<Vec<f64>>>>,
}

/// The Monte Carlo of [`crate::monte_carlo_with_progress`] (the same runs, the same
/// outcomes) over the blocks `blocks` of [`run_blocks`], which also sums the squared error
/// of every estimated state at every time, block by block (S1). `at` places the truth in
/// each scheme's frame; `target` are the study target's weights (model order) for the
/// outcomes' target values.
///
/// # Errors
/// As [`crate::monte_carlo`]; [`FilterError::InvalidCount`] for blocks past the last.
#[allow(clippy::too_many_arguments)]
pub(crate) fn monte_carlo_part(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    mc: &crate::MonteCarloConfig,
    at: &FrameStates,
    target: &[f64],
    blocks: std::ops::Range<usize>,
    done: &(dyn Fn() + Sync),
) -> Result<MonteCarloPart, FilterError> {
    scenario.validate()?;
    crate::scheme::validate_schemes(scenario.model.states(), schemes)?;
    check_run_count(mc)?;
    let states = scenario.model.states();
    let sets: Vec<StateSet> = schemes
        .iter()
        .map(|s| s.state_set(states))
        .collect::<Result<_, _>>()?;
    let steps = truth.times.len();
    let t_end = truth.times.last().copied().unwrap_or(0.0);
    let all = run_blocks(mc.runs);
    let Some(mine) = all.get(blocks.clone()) else {
        return Err(FilterError::InvalidCount {
            key: "blocks",
            expected: "blocks of the Monte Carlo's runs",
            found: blocks.end,
        });
    };
    // Per block: the outcomes of its runs (run order) and Σ e² per scheme, state, time.
    type Block = (Vec<Vec<RunOutcome>>, Vec<Vec<Vec<f64>>>);
    let parts: Vec<Block> = mine
        .to_vec()
        .into_par_iter()
        .map(|(a, b)| -> Result<Block, FilterError> {
            let mut outcomes = Vec::with_capacity(b - a);
            let mut sums: Vec<Vec<Vec<f64>>> = sets
                .iter()
                .map(|s| vec![vec![0.0; steps]; s.len()])
                .collect();
            let mut truth_v: Option<Vec<Vec<Vec<f64>>>> = None;
            for r in a..b {
                let (runs, own) = one_run(scenario, schemes, truth, mc, r, true)?;
                // The truth in each scheme's frame: the nominal one (the same in every run,
                // computed once) or, under process noise, this run's own realisation.
                let own_v;
                let tv = match &own {
                    Some(own) => {
                        own_v = in_frames(&runs, own, at);
                        &own_v
                    }
                    None => truth_v.get_or_insert_with(|| in_frames(&runs, truth, at)),
                };
                for (j, run) in runs.iter().enumerate() {
                    let trace = run.ekf.trace.as_ref().expect("recorded run");
                    for (slot, &i) in sets[j].indices().iter().enumerate() {
                        let acc = &mut sums[j][slot];
                        for (k, (e, x)) in trace.estimates.iter().zip(&tv[j]).enumerate() {
                            let d = e[i] - x[i];
                            acc[k] += d * d;
                        }
                    }
                }
                outcomes.push(
                    runs.iter()
                        .map(|run| outcome(run, t_end, target))
                        .collect::<Result<Vec<_>, _>>()?,
                );
                done();
            }
            Ok((outcomes, sums))
        })
        .collect::<Result<_, _>>()?;
    let mut part = MonteCarloPart {
        runs: mc.runs,
        first_block: blocks.start,
        outcomes: Vec::with_capacity(mine.iter().map(|(a, b)| b - a).sum()),
        sums: Vec::with_capacity(parts.len()),
    };
    for (o, sums) in parts {
        part.outcomes.extend(o);
        part.sums.push(sums);
    }
    Ok(part)
}

/// The outcomes `[run][scheme]` and the RMS series (S1) of a Monte Carlo from its parts:
/// the parts must tile its blocks in order (each once); the block sums are added in block
/// order, as the unsharded Monte Carlo adds them.
///
/// # Errors
/// [`FilterError::InvalidCount`] for parts that do not tile the blocks or whose sizes do
/// not match the schemes, states and times.
pub(crate) fn combine_parts(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    mc: &crate::MonteCarloConfig,
    parts: Vec<MonteCarloPart>,
) -> Result<(Vec<Vec<RunOutcome>>, Vec<StateSeries>), FilterError> {
    let states = scenario.model.states();
    let sets: Vec<StateSet> = schemes
        .iter()
        .map(|s| s.state_set(states))
        .collect::<Result<_, _>>()?;
    let steps = truth.times.len();
    let blocks = run_blocks(mc.runs);
    let mismatch =
        |key: &'static str, expected: &'static str, found: usize| FilterError::InvalidCount {
            key,
            expected,
            found,
        };
    let mut outcomes = Vec::with_capacity(mc.runs);
    let mut total: Vec<Vec<Vec<f64>>> = sets
        .iter()
        .map(|s| vec![vec![0.0; steps]; s.len()])
        .collect();
    let mut next = 0;
    for part in parts {
        if part.runs != mc.runs {
            return Err(mismatch(
                "runs",
                "a part of a Monte Carlo of the analysis's runs",
                part.runs,
            ));
        }
        if part.first_block != next {
            return Err(mismatch(
                "first block",
                "parts that tile the Monte Carlo's blocks in order",
                part.first_block,
            ));
        }
        let end = next + part.sums.len();
        let runs: usize = blocks
            .get(next..end)
            .ok_or_else(|| mismatch("blocks", "no more blocks than the Monte Carlo's", end))?
            .iter()
            .map(|(a, b)| b - a)
            .sum();
        if part.outcomes.len() != runs || part.outcomes.iter().any(|o| o.len() != schemes.len()) {
            return Err(mismatch(
                "outcomes",
                "one outcome per scheme for each run of the part's blocks",
                part.outcomes.len(),
            ));
        }
        for sums in &part.sums {
            let fits = sums.len() == sets.len()
                && sums.iter().zip(&sets).all(|(sj, set)| {
                    sj.len() == set.len() && sj.iter().all(|si| si.len() == steps)
                });
            if !fits {
                return Err(mismatch(
                    "sums",
                    "Σ e² per scheme, estimated state and sample time",
                    sums.len(),
                ));
            }
            for (tj, sj) in total.iter_mut().zip(sums) {
                for (ti, si) in tj.iter_mut().zip(sj) {
                    for (t, s) in ti.iter_mut().zip(si) {
                        *t += s;
                    }
                }
            }
        }
        outcomes.extend(part.outcomes);
        next = end;
    }
    if next != blocks.len() {
        return Err(mismatch(
            "blocks",
            "parts covering every block of the Monte Carlo",
            next,
        ));
    }
    let n = mc.runs as f64;
    let rms = schemes
        .iter()
        .zip(&sets)
        .zip(total)
        .map(|((s, set), sums)| StateSeries {
            scheme: s.name.clone(),
            times: truth.times.clone(),
            states: set.names(),
            values: sums
                .into_iter()
                .map(|v| v.into_iter().map(|x| (x / n).sqrt()).collect())
                .collect(),
        })
        .collect();
    Ok((outcomes, rms))
}

/// `truth`'s states in the frame of each scheme of `runs`: `[scheme][time][state]`.
fn in_frames(runs: &[SchemeRun], truth: &TruthTrajectory, at: &FrameStates) -> Vec<Vec<Vec<f64>>> {
    runs.iter()
        .map(|run| {
            truth
                .states
                .iter()
                .map(|x| run.frame.to_virtual(at, x))
                .collect()
        })
        .collect()
}

/// The bound (S2) of every scheme against time, on the truth's sample times (t₀ = 0 is the
/// prior), linearised about the truth in each scheme's frame as the final bound of Table 3.
///
/// # Errors
/// As [`information_analysis`] and [`InformationAnalysis::bound_history`].
pub(crate) fn bound_histories(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    truth: &TruthTrajectory,
    at: &FrameStates,
) -> Result<Vec<StateSeries>, FilterError> {
    let states = scenario.model.states();
    schemes
        .iter()
        .map(|s| {
            let set = s.state_set(states)?;
            let frame = s.frame_of(at, &scenario.truth);
            let x0 = frame.to_virtual(at, &scenario.truth);
            let info = information_analysis(
                &scenario.model,
                &x0,
                &truth.times[1..],
                scenario.noise_sigma(),
                scenario.filter_substeps,
            )?;
            // Under process noise the states keep moving and the bound is the Riccati
            // posterior, as for the final bound of Table 3.
            let values = if scenario.has_process_noise() {
                info.posterior_history(set, &scenario.prior_sigma, &|dt| {
                    scenario.process_noise_over(dt)
                })?
            } else {
                info.bound_history(set, &scenario.prior_sigma)?
            };
            Ok(StateSeries {
                scheme: s.name.clone(),
                times: truth.times.clone(),
                states: set.names(),
                values,
            })
        })
        .collect()
}

impl InformationAnalysis {
    /// The 1σ bound (S2) of each state of `estimated` at t₀ = 0 (the prior σ) and at every
    /// sample time: `[state][time]`, N + 1 values per state, the last equal to
    /// [`crate::Bound::final_sigma`] (the same quantity, accumulated sample by sample).
    ///
    /// # Errors
    /// As [`InformationAnalysis::bound`]: [`FilterError::NotPositiveDefinite`] with the time
    /// at which the information could not be factorised.
    pub fn bound_history(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
    ) -> Result<Vec<Vec<f64>>, FilterError> {
        // Validates the set, the prior and the final information.
        let final_bound = self.bound(estimated, prior_sigma)?;
        let idx = estimated.indices();
        let n = idx.len();
        let sd = &final_bound.prior_sigma;
        let w = 1.0 / (self.noise_sigma * self.noise_sigma);
        let mut out: Vec<Vec<f64>> = sd.iter().map(|&s| vec![s]).collect();
        // D G_ee D, accumulated sample by sample.
        let mut dgd = DMatrix::<f64>::zeros(n, n);
        let n_samples = self.output_sensitivities.len();
        for k in 0..n_samples {
            let s = &self.output_sensitivities[k];
            for a in 0..n {
                for b in a..n {
                    let mut v = 0.0;
                    for r in 0..s.nrows() {
                        v += s[(r, idx[a])] * s[(r, idx[b])];
                    }
                    let v = v * w * sd[a] * sd[b];
                    dgd[(a, b)] += v;
                    if a != b {
                        dgd[(b, a)] += v;
                    }
                }
            }
            let jt = DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    dgd[(i, j)] + 1.0
                } else {
                    dgd[(i, j)]
                }
            });
            let time_s = self.sample_times[k];
            let chol = jt.cholesky().ok_or(FilterError::NotPositiveDefinite {
                what: "Fisher information",
                time_s,
            })?;
            // Row i of Ψ_{k,ee} D: the dynamic rows from the stored transition, the others [0 I].
            let rows = &self.dynamic_transitions[k];
            for (a, &i) in idx.iter().enumerate() {
                let v = match self.dynamic.iter().position(|&d| d == i) {
                    Some(r) => DMatrix::from_fn(n, 1, |b, _| rows[(r, idx[b])] * sd[b]),
                    None => DMatrix::from_fn(n, 1, |b, _| if b == a { sd[b] } else { 0.0 }),
                };
                // vᵀ J~⁻¹ v = ‖L⁻¹v‖².
                let y = chol.l().solve_lower_triangular(&v).ok_or(
                    FilterError::NotPositiveDefinite {
                        what: "Fisher information",
                        time_s,
                    },
                )?;
                out[a].push(y.norm());
            }
        }
        Ok(out)
    }
}
