//! The "which conclusions survive" page: the paper's headline results (the SOM rank of
//! schemes I and II; the sensitivity ranking of Figs. 2-6; Table 3's φy bound of schemes
//! II-V; the best rotation profile of each sweep family) under each error model and each gyro
//! noise reading, in one table, and what changes, read off the numbers.
//!
//! The φy entries are the 1σ bound at the end of the run: the Fisher bound under white noise,
//! the Riccati posterior along the nominal trajectory when the reading drives bias states
//! (then the model's Gauss-Markov instance runs). The sensitivity ranking and the sweep do not
//! depend on the reading: they run once per model.
//!
//! The result types here are plain serde types (no schema derive).

use super::{Assumption, Contribution};
use alignlab_model::units::ARCSEC;
use alignlab_model::{NamedTarget, State};
use alignlab_observability::{ObservabilityProblem, analyze};
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::ConclusionsScenario;
use alignlab_scenario::conclusions::{NoiseReading, SweepBudget};
use alignlab_sensitivity::SensitivityProblem;
use alignlab_sweep::{Evaluation, run_sweep};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// SOM rank of each case under one model.
#[derive(Clone, Debug, Serialize)]
pub struct ModelRanks {
    pub model: String,
    /// (case name, rank, number of states).
    pub cases: Vec<(String, usize, usize)>,
    /// Per case, in the same order: the rank of the time-varying system over the run (the
    /// stacked output sensitivity, the observability command's second test).
    pub time_varying: Vec<usize>,
    /// Per case: the unobservable directions of the time-varying system that the PWCS test
    /// counts as observable, as "1·phi_x +1·phi_y …".
    pub missed_by_pwcs: Vec<Vec<String>>,
}

/// φy bound of each scheme under one model and reading.
#[derive(Clone, Debug, Serialize)]
pub struct BoundCell {
    pub model: String,
    pub reading: String,
    /// The model the filter ran (e.g. levelled_gauss_markov for levelled with bias states).
    pub filter_model: String,
    /// (scheme name, φy 1σ bound at the end, rad), in the filter file's order.
    pub phi_y_bound: Vec<(String, f64)>,
}

/// The sensitivity ranking under one model (the sensitivity file's settings).
#[derive(Clone, Debug, Serialize)]
pub struct ModelSensitivity {
    pub model: String,
    /// The 12 coefficients by raw characteristic C (Frobenius norm of the output
    /// sensitivity column), largest first.
    pub coefficient_ranking: Vec<&'static str>,
    /// The same as symbols (for the page).
    #[serde(skip)]
    pub coefficient_symbols: Vec<&'static str>,
    /// Raw C of every state, model order (SI: rad/s of output per SI unit of the state).
    pub raw: Vec<(&'static str, f64)>,
    /// The paper's highly sensitive states within the sensitivity page's factor of the
    /// largest of their kind, and how many the paper lists.
    pub paper_high_held: (usize, usize),
    /// The paper's weakly sensitive states at least the page's factor below the largest of
    /// their kind, and how many the paper lists.
    pub paper_low_held: (usize, usize),
}

/// The best profile of one sweep family under one model.
#[derive(Clone, Debug, Serialize)]
pub struct BestProfile {
    pub model: String,
    pub family: String,
    /// Candidates searched (the coarse grid of the page's budget).
    pub candidates: usize,
    /// Cost evaluations of the refinement.
    pub refinement_evaluations: usize,
    /// Where the best profile comes from (`candidate` or `refined`).
    pub source: Option<String>,
    /// The best feasible profile's evaluation (parameters SI, φy bound, alignment time);
    /// `None` when no candidate is feasible, or when φy is not estimable under the model.
    pub best: Option<Evaluation>,
    /// Why the family was not optimised: φy is not estimable under this model (the sweep
    /// refuses to optimise a prior), with the unobservable direction.
    pub not_estimable: Option<String>,
}

/// What limits the full-state scheme's φy bound under one model, at the first reading
/// ([`alignlab_filter::nuisance`]).
#[derive(Clone, Debug, Serialize)]
pub struct ModelNuisance {
    pub model: String,
    /// The full-state scheme (the filter file's first scheme estimating every state).
    pub scheme: String,
    /// Its φy bound at the end (Fisher bound, white noise), rad.
    pub bound: f64,
    /// The φy bound with every other state known: φy's own information and prior alone, rad.
    pub alone: f64,
    /// The three states whose final errors correlate most with φy's, with ρ.
    pub correlated: Vec<(&'static str, f64)>,
    /// The φy bound with those three known, rad.
    pub known_correlated: f64,
    /// The expected NEES of the full-state scheme with the file's fixed prior mean, split
    /// into the part of the measurement noise, tr(P⁻¹Σ), and the part of the mean error the
    /// fixed prior mean leaves, mᵀP⁻¹m (the linearised prediction, filter crate's joint
    /// module); with the prior mean drawn per run the sum is the number of states.
    pub nees_fixed_prior: (f64, f64),
    /// The number of estimated states (the NEES's expectation with the prior drawn).
    pub nees_states: usize,
}

/// One scheme of the joint-prediction check: its φy at the end against the Monte Carlo.
#[derive(Clone, Debug, Serialize)]
pub struct JointCheckRow {
    pub scheme: String,
    /// The bound (Riccati posterior under process noise), rad.
    pub bound: f64,
    /// The joint linearised prediction of the Monte Carlo RMS (fixed prior mean), rad.
    pub predicted_rms: f64,
    /// The Monte Carlo RMS, rad.
    pub mc_rms: f64,
    /// The 95 % interval of the Monte Carlo RMS (distribution-free, from the scatter of the
    /// squared errors), rad.
    pub mc_rms_interval: (f64, f64),
    /// The average NEES and its 95 % interval.
    pub nees: (f64, f64, f64),
}

/// The joint-prediction check under one model and reading.
#[derive(Clone, Debug, Serialize)]
pub struct JointCheck {
    pub model: String,
    pub filter_model: String,
    pub reading: String,
    pub runs: usize,
    pub schemes: Vec<JointCheckRow>,
}

/// The page's results (`<stem>.json`; SI).
#[derive(Clone, Debug, Serialize)]
pub struct ConclusionsOutput {
    pub readings: Vec<NoiseReading>,
    pub som_rank: Vec<ModelRanks>,
    pub bounds: Vec<BoundCell>,
    pub sensitivity: Vec<ModelSensitivity>,
    pub sweep_budget: SweepBudget,
    pub best_profiles: Vec<BestProfile>,
    pub nuisance: Vec<ModelNuisance>,
    /// σ of the relabelling direction θy from the priors of φy, Δox, Δsz alone, rad.
    pub relabelling_prior_limit: Option<f64>,
    pub joint_check: Option<JointCheck>,
    /// Every scheme's budget of φy and of φy + Δox: bound, held states' consider errors
    /// (module `evidence`), per model and reading.
    pub target_budgets: Vec<super::evidence::TargetBudget>,
    /// The full-state bound against the angle random walk, per model.
    pub arw_curves: Vec<super::evidence::ArwCurve>,
    /// Each coefficient's calibration beside its sensitivity rank, per model.
    pub calibrations: Vec<super::evidence::Calibration>,
    /// Per model and sweep family, the best coarse candidate for each azimuth.
    pub family_bests: Vec<super::evidence::FamilyBest>,
    /// The observability file's cases scored on both azimuths at the sweep's settings.
    pub reference_profiles: Vec<super::evidence::ProfileScore>,
    /// What the first-order levelled model drops, per white-noise reading.
    pub first_order: Vec<super::evidence::FirstOrderCheck>,
}

/// Run every model × reading.
///
/// # Errors
/// Any observability or filter error.
pub fn run(s: &ConclusionsScenario) -> anyhow::Result<ConclusionsOutput> {
    let mut som_rank = Vec::new();
    for (model, obs) in s.models.iter().zip(&s.observability) {
        let mut cases = Vec::new();
        let mut time_varying = Vec::new();
        let mut missed_by_pwcs = Vec::new();
        for case in &obs.cases {
            let platform = obs.platform(case);
            let problem = ObservabilityProblem {
                tolerance: obs.tolerance,
                ..ObservabilityProblem::new(&platform, case.segment_starts_s.clone())
            };
            let a = analyze(&platform, &problem)?;
            // The same second test as the observability command, on the same question.
            let tv = alignlab_observability::analyze_time_varying(
                &platform,
                &crate::cmd::observability::time_varying_problem(&problem),
            )?;
            let cmp = alignlab_observability::compare_with_pwcs(&a, &tv)?;
            cases.push((case.name.clone(), a.rank, obs.model.states().len()));
            time_varying.push(tv.rank);
            missed_by_pwcs.push(
                cmp.missed_by_pwcs
                    .iter()
                    .map(|d| crate::cmd::observability::sparse_text(d, "·"))
                    .collect(),
            );
        }
        som_rank.push(ModelRanks {
            model: model.clone(),
            cases,
            time_varying,
            missed_by_pwcs,
        });
    }
    let mut bounds = Vec::new();
    for (model, row) in s.models.iter().zip(&s.filter) {
        for (reading, f) in s.readings.iter().zip(row) {
            let out = {
                let mut slots: Vec<Option<f64>> = vec![None; f.schemes.len()];
                for (premise, idx) in f.groups() {
                    let sim = f.simulation(premise);
                    let schemes: Vec<_> =
                        idx.iter().map(|&i| f.schemes[i].scheme.clone()).collect();
                    let b = alignlab_filter::bounds(&sim, &schemes)?;
                    for (&i, bound) in idx.iter().zip(&b) {
                        let pos = bound
                            .estimated
                            .iter()
                            .position(|st| st == State::PhiY)
                            .ok_or_else(|| {
                                anyhow::anyhow!(
                                    "scheme {:?} does not estimate phi_y",
                                    f.schemes[i].scheme.name
                                )
                            })?;
                        slots[i] = Some(bound.final_sigma()[pos]);
                    }
                }
                let phi_y_bound = f
                    .schemes
                    .iter()
                    .zip(slots)
                    .map(|(sc, v)| {
                        v.map(|v| (sc.scheme.name.clone(), v))
                            .ok_or_else(|| anyhow::anyhow!("scheme {} not run", sc.scheme.name))
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?;
                BoundCell {
                    model: model.clone(),
                    reading: reading.name.clone(),
                    filter_model: f.model.name().to_owned(),
                    phi_y_bound,
                }
            };
            bounds.push(out);
        }
    }
    let mut sensitivity = Vec::new();
    for (model, sc) in s.models.iter().zip(&s.sensitivity) {
        let res = SensitivityProblem::new(sc.model(), &sc.config())
            .and_then(|p| p.analyze())
            .map_err(|e| anyhow::anyhow!("sensitivity under {model}: {e}"))?;
        let states = res.states();
        let below = |st: State| {
            let max = states
                .iter()
                .filter(|x| x.kind() == st.kind())
                .filter_map(|x| res.raw_of(*x))
                .fold(0.0f64, f64::max);
            let v = res.raw_of(st).unwrap_or(f64::NAN);
            if v > 0.0 { max / v } else { f64::INFINITY }
        };
        let high = sc.paper_high_states();
        let low = sc.paper_low_states();
        sensitivity.push(ModelSensitivity {
            model: model.clone(),
            coefficient_ranking: res
                .coefficient_ranking_raw()
                .iter()
                .map(|st| st.name())
                .collect(),
            coefficient_symbols: res
                .coefficient_ranking_raw()
                .iter()
                .map(|st| st.symbol())
                .collect(),
            raw: states
                .iter()
                .zip(&res.raw)
                .map(|(st, v)| (st.name(), *v))
                .collect(),
            paper_high_held: (
                high.iter()
                    .filter(|st| below(**st) <= super::sensitivity::HIGH_FACTOR)
                    .count(),
                high.len(),
            ),
            paper_low_held: (
                low.iter()
                    .filter(|st| below(**st) >= super::sensitivity::LOW_FACTOR)
                    .count(),
                low.len(),
            ),
        });
    }
    let mut best_profiles = Vec::new();
    for (model, sw) in s.models.iter().zip(&s.sweep) {
        for f in &sw.families {
            let r = match run_sweep(&f.definition, None) {
                Ok(r) => r,
                Err(e @ alignlab_sweep::SweepError::NotEstimable { .. }) => {
                    best_profiles.push(BestProfile {
                        model: model.clone(),
                        family: f.name.clone(),
                        candidates: 0,
                        refinement_evaluations: 0,
                        source: None,
                        best: None,
                        not_estimable: Some(e.to_string()),
                    });
                    continue;
                }
                Err(e) => return Err(anyhow::anyhow!("sweep {} under {model}: {e}", f.name)),
            };
            let b = r.best.as_ref();
            best_profiles.push(BestProfile {
                model: model.clone(),
                family: f.name.clone(),
                candidates: r.candidates,
                refinement_evaluations: r.refinements.iter().map(|x| x.cost_evaluations).sum(),
                source: b.map(|b| b.source.clone()),
                best: b.map(|b| b.evaluation.clone()),
                not_estimable: None,
            });
        }
    }
    let mut nuisance = Vec::new();
    for (model, row) in s.models.iter().zip(&s.filter) {
        let Some(f) = row.first() else { continue };
        let states = f.model.states();
        let Some(full) = f
            .schemes
            .iter()
            .find(|sc| sc.scheme.estimated.len() == states.len())
        else {
            continue;
        };
        let sim = f.simulation(full.transport_frame);
        let info = alignlab_filter::information_analysis(
            &sim.model,
            &sim.truth,
            &sim.sample_times(),
            sim.noise_sigma(),
            sim.filter_substeps,
        )?;
        let others: Vec<State> = states
            .iter()
            .copied()
            .filter(|x| *x != State::PhiY)
            .collect();
        let first = alignlab_filter::nuisance::nuisance_study(
            &info,
            &sim.prior_sigma,
            State::PhiY,
            &[others],
            &[],
            1.0,
        )?;
        let mut corr = first.correlation.clone();
        corr.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let top: Vec<State> = corr.iter().take(3).map(|(st, _)| *st).collect();
        let second = alignlab_filter::nuisance::nuisance_study(
            &info,
            &sim.prior_sigma,
            State::PhiY,
            std::slice::from_ref(&top),
            &[],
            1.0,
        )?;
        let set = full.scheme.state_set(states)?;
        let bound = info.bound(set, &sim.prior_sigma)?;
        let lin = alignlab_filter::joint::linear_error(
            &info,
            &bound,
            &full.scheme,
            &sim.truth,
            &sim.prior_mean,
            &sim.prior_sigma,
            &vec![0.0; set.len()],
            &[],
        )?;
        let idx = set.indices();
        let noise = &lin.b * &info.information * lin.b.transpose();
        let d: Vec<f64> = sim
            .prior_mean
            .iter()
            .zip(&sim.truth)
            .map(|(m, x)| m - x)
            .collect();
        let mean = lin.mean_fixed_prior(&d);
        let ne = idx.len();
        let p_inv = bound
            .final_covariance
            .clone()
            .cholesky()
            .ok_or_else(|| {
                anyhow::anyhow!("the final bound under {model} is not positive definite")
            })?
            .inverse();
        // tr(P⁻¹Σ) and mᵀP⁻¹m over the estimated states.
        let (mut noise_part, mut mean_part) = (0.0, 0.0);
        for a in 0..ne {
            for b in 0..ne {
                noise_part += p_inv[(a, b)] * noise[(idx[b], idx[a])];
                mean_part += mean[idx[a]] * p_inv[(a, b)] * mean[idx[b]];
            }
        }
        nuisance.push(ModelNuisance {
            nees_fixed_prior: (noise_part, mean_part),
            nees_states: ne,
            model: model.clone(),
            scheme: full.scheme.name.clone(),
            bound: first.bound,
            alone: first.known[0].bound,
            correlated: corr.iter().take(3).map(|(st, r)| (st.name(), *r)).collect(),
            known_correlated: second.known[0].bound,
        });
    }
    let joint_check = match s.joint_check {
        Some((reading, runs)) => joint_check(s, reading, runs)?,
        None => None,
    };
    let relabelling_prior_limit = s.filter.first().and_then(|row| row.first()).and_then(|f| {
        let sim = f.simulation(alignlab_filter::TransportFrame::Platform);
        let states = sim.model.states();
        let w: Option<f64> = [State::PhiY, State::DOx, State::DSz]
            .iter()
            .map(|st| {
                alignlab_model::state::position(states, *st).map(|i| sim.prior_sigma[i].powi(-2))
            })
            .sum();
        w.map(|w| w.powf(-0.5))
    });
    let ranking: Vec<(String, Vec<&'static str>)> = sensitivity
        .iter()
        .map(|m| (m.model.clone(), m.coefficient_ranking.clone()))
        .collect();
    let (family_bests, reference_profiles) = if s.sweep.is_empty() {
        (Vec::new(), Vec::new())
    } else {
        super::evidence::family_bests(s)?
    };
    Ok(ConclusionsOutput {
        family_bests,
        reference_profiles,
        first_order: super::evidence::first_order_checks(s)?,
        target_budgets: super::evidence::target_budgets(s)?,
        arw_curves: super::evidence::arw_curves(s)?,
        calibrations: super::evidence::calibrations(s, &ranking)?,
        relabelling_prior_limit,
        joint_check,
        nuisance,
        readings: s.readings.clone(),
        som_rank,
        bounds,
        sensitivity,
        sweep_budget: s.sweep_budget,
        best_profiles,
    })
}

/// The Monte Carlo of the first model's schemes that take values from another scheme (and
/// the schemes they take them from), at reading `reading`, against their joint prediction.
fn joint_check(
    s: &ConclusionsScenario,
    reading: usize,
    runs: usize,
) -> anyhow::Result<Option<JointCheck>> {
    let (Some(model), Some(f)) = (
        s.models.first(),
        s.filter.first().and_then(|row| row.get(reading)),
    ) else {
        return Ok(None);
    };
    let states = f.model.states();
    for (premise, idx) in f.groups() {
        let schemes: Vec<_> = idx.iter().map(|&i| f.schemes[i].scheme.clone()).collect();
        let compensating: Vec<&alignlab_filter::Scheme> = schemes
            .iter()
            .filter(|sc| {
                states.iter().any(|st| {
                    matches!(
                        sc.held_value(*st),
                        alignlab_filter::HeldValue::FromScheme(_)
                    )
                })
            })
            .collect();
        let Some(first) = compensating.first() else {
            continue;
        };
        // The first compensating scheme and the schemes it takes values from.
        let needs: Vec<String> = states
            .iter()
            .filter_map(|st| match first.held_value(*st) {
                alignlab_filter::HeldValue::FromScheme(n) => Some(n),
                _ => None,
            })
            .collect();
        let run: Vec<alignlab_filter::Scheme> = schemes
            .iter()
            .filter(|sc| needs.contains(&sc.name) || sc.name == first.name)
            .cloned()
            .collect();
        let sim = f.simulation(premise);
        // The bound and the joint prediction do not depend on the Monte Carlo: one run
        // gives them; the Monte Carlo proper keeps every run's error, for the interval of
        // its RMS (the same seed and run indices as `analyze`, so the same draws).
        let r = alignlab_filter::analyze(
            &sim,
            &run,
            &alignlab_filter::MonteCarloConfig {
                runs: 1,
                ..f.monte_carlo
            },
        )?
        .report;
        let mc = alignlab_filter::MonteCarloConfig {
            runs,
            ..f.monte_carlo
        };
        let truth = alignlab_filter::simulate_truth(&sim)?;
        let outcomes = alignlab_filter::monte_carlo(&sim, &run, &truth, &mc)?;
        let iy = alignlab_model::state::position(states, State::PhiY)
            .ok_or_else(|| anyhow::anyhow!("the model {} has no phi_y", f.model.name()))?;
        let phi = |m: &alignlab_filter::StateMap| m.get("phi_y").unwrap_or(f64::NAN);
        return Ok(Some(JointCheck {
            model: model.clone(),
            filter_model: f.model.name().to_owned(),
            reading: s.readings[reading].name.clone(),
            runs,
            schemes: r
                .schemes
                .iter()
                .enumerate()
                .map(|(j, x)| {
                    let e: Vec<f64> = outcomes.iter().map(|o| o[j].error[iy]).collect();
                    let (rms, lo, hi) = super::evidence::rms_interval(&e);
                    #[allow(clippy::cast_precision_loss)]
                    let nees = outcomes.iter().map(|o| o[j].nees).sum::<f64>() / runs as f64;
                    let (nl, nu) = alignlab_filter::nees_interval(runs, x.states.len());
                    JointCheckRow {
                        scheme: x.name.clone(),
                        bound: phi(&x.bound),
                        predicted_rms: phi(&x.linear_prediction.rms_fixed_prior),
                        mc_rms: rms,
                        mc_rms_interval: (lo, hi),
                        nees: (nees, nl, nu),
                    }
                })
                .collect(),
        }));
    }
    Ok(None)
}

fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

fn find<'a>(out: &'a ConclusionsOutput, model: &str, reading: &str) -> Option<&'a BoundCell> {
    out.bounds
        .iter()
        .find(|b| b.model == model && b.reading == reading)
}

fn bound_of(cell: &BoundCell, scheme: &str) -> Option<f64> {
    cell.phi_y_bound
        .iter()
        .find(|(n, _)| n == scheme)
        .map(|(_, v)| *v)
}

/// "What changes and why", from the numbers.
fn changes(s: &ConclusionsScenario, out: &ConclusionsOutput) -> Vec<String> {
    let mut notes = Vec::new();
    // SOM rank across models.
    if let Some(first) = out.som_rank.first() {
        for (k, (case, rank, n)) in first.cases.iter().enumerate() {
            let others: Vec<String> = out
                .som_rank
                .iter()
                .skip(1)
                .filter_map(|m| m.cases.get(k).map(|c| (m, c)))
                .filter(|(_, c)| c.1 != *rank)
                .map(|(m, c)| format!("{} under {}", c.1, m.model))
                .collect();
            if others.is_empty() {
                notes.push(format!(
                    "The SOM rank of {case} is {rank} of {n} under every model: this conclusion \
                     survives."
                ));
            } else {
                notes.push(format!(
                    "The SOM rank of {case} is {rank} of {n} under {} but {}: the rank is a \
                     property of the printed equations, not of the platform (the consistent \
                     mechanisations add the relabelling directions to the null space).",
                    first.model,
                    others.join(", ")
                ));
            }
        }
        // Where the PWCS test and the time-varying system disagree, the SOM rank overstates
        // what the run observes: name the directions it misses.
        for m in &out.som_rank {
            for (k, (case, pwcs, n)) in m.cases.iter().enumerate() {
                let (Some(tv), Some(missed)) = (m.time_varying.get(k), m.missed_by_pwcs.get(k))
                else {
                    continue;
                };
                if tv == pwcs {
                    continue;
                }
                notes.push(format!(
                    "Under {}, the PWCS test gives {case} rank {pwcs} of {n}, but the \
                     time-varying system over the run has rank {tv}: {} unobservable \
                     direction{} that turn{} with the turntable, which each frozen segment \
                     counts as observable ({}). The SOM rank of this model is not the number \
                     of states the run determines; the observability pages give both.",
                    m.model,
                    missed.len(),
                    if missed.len() == 1 { "" } else { "s" },
                    if missed.len() == 1 { "s" } else { "" },
                    missed.join("; ")
                ));
            }
        }
    }
    sensitivity_notes(out, &mut notes);
    profile_notes(out, &mut notes);
    // φy bound: model dependence at the first reading, noise dependence for every model.
    let (Some(m0), Some(r0)) = (s.models.first(), s.readings.first()) else {
        return notes;
    };
    if let Some(base) = find(out, m0, &r0.name) {
        for m in s.models.iter().skip(1) {
            let Some(cell) = find(out, m, &r0.name) else {
                continue;
            };
            let ratios: Vec<String> = base
                .phi_y_bound
                .iter()
                .filter_map(|(n, v)| bound_of(cell, n).map(|w| format!("{n} ×{:.3}", w / v)))
                .collect();
            if !ratios.is_empty() {
                notes.push(format!(
                    "At reading {}, the φy bounds under {m} relative to {m0}: {}.",
                    r0.name,
                    ratios.join(", ")
                ));
            }
        }
        // Ordering of schemes per model at the first reading.
        for m in &s.models {
            if let Some(cell) = find(out, m, &r0.name) {
                let mut v = cell.phi_y_bound.clone();
                v.sort_by(|a, b| a.1.total_cmp(&b.1));
                if let (Some(best), Some(worst)) = (v.first(), v.last()) {
                    notes.push(format!(
                        "Under {m} at reading {}, the smallest φy bound is {}'s ({}″), the \
                         largest {}'s ({}″).",
                        r0.name,
                        best.0,
                        arcsec(best.1),
                        worst.0,
                        arcsec(worst.1)
                    ));
                }
            }
        }
    }
    // Bias instability against white noise alone (same ARW), for every model.
    for (m0, r) in s.models.iter().flat_map(|m| {
        s.readings
            .iter()
            .filter(|r| r.bias_instability.is_some())
            .map(move |r| (m, r))
    }) {
        let white = s
            .readings
            .iter()
            .find(|w| w.bias_instability.is_none() && w.arw_deg_rt_h == r.arw_deg_rt_h);
        let (Some(w), Some(cb)) = (white, find(out, m0, &r.name)) else {
            continue;
        };
        let Some(cw) = find(out, m0, &w.name) else {
            continue;
        };
        let pairs: Vec<(String, f64)> = cw
            .phi_y_bound
            .iter()
            .filter_map(|(n, v)| bound_of(cb, n).map(|b| (n.clone(), b / v)))
            .collect();
        let Some(max) = pairs.iter().map(|p| p.1).reduce(f64::max) else {
            continue;
        };
        let ratios: Vec<String> = pairs.iter().map(|(n, q)| format!("{n} ×{q:.3}")).collect();
        let why = if max < 1.1 {
            format!(
                "at most {:.1} %: over this run the white noise's bound dominates the \
                 information the Gauss-Markov biases take away, so the conclusion at reading {} \
                 carries over",
                (max - 1.0) * 100.0,
                w.name
            )
        } else {
            "the Gauss-Markov biases are process noise the filter keeps estimating, and they \
             take information from φy"
                .to_owned()
        };
        notes.push(format!(
            "Under {m0} ({}), adding the bias instability of reading {} to reading {} \
             multiplies the φy bounds by {}: {why}.",
            cb.filter_model,
            r.name,
            w.name,
            ratios.join(", ")
        ));
    }
    notes
}

/// What changes in the sensitivity ranking between models, and why (the equations that
/// differ, module docs of the model crate's `levelled` and `caged`).
fn sensitivity_notes(out: &ConclusionsOutput, notes: &mut Vec<String>) {
    let Some(base) = out.sensitivity.first() else {
        return;
    };
    let top = |m: &ModelSensitivity| {
        m.coefficient_symbols
            .iter()
            .take(5)
            .copied()
            .collect::<Vec<_>>()
    };
    let t0 = top(base);
    for m in out.sensitivity.iter().skip(1) {
        let t = top(m);
        let entered: Vec<&str> = t.iter().filter(|x| !t0.contains(x)).copied().collect();
        let left: Vec<&str> = t0.iter().filter(|x| !t.contains(x)).copied().collect();
        // The coefficients whose C changes most against the first model.
        let mut ratios: Vec<(&str, f64)> = m
            .raw
            .iter()
            .zip(&base.raw)
            .filter(|((n, _), _)| !n.starts_with("phi"))
            .filter(|(_, (_, b))| *b > 0.0)
            .map(|((n, v), (_, b))| (*n, v / b))
            .collect();
        ratios.sort_by(|a, b| (b.1.ln().abs()).total_cmp(&a.1.ln().abs()));
        let moved: Vec<String> = ratios
            .iter()
            .take(3)
            .map(|(n, r)| format!("{n} ×{}", format_sig(*r, 3)))
            .collect();
        let set = if entered.is_empty() {
            format!("the same five as under {} ({})", base.model, t0.join(", "))
        } else {
            format!(
                "{} ({} enter, {} leave against {})",
                t.join(", "),
                entered.join(", "),
                left.join(", "),
                base.model
            )
        };
        notes.push(format!(
            "Sensitivity under {}: the five most sensitive coefficients by C are {set}; the \
             paper's high group holds for {} of {} and its low group for {} of {}; C changes \
             most for {}.{}",
            m.model,
            m.paper_high_held.0,
            m.paper_high_held.1,
            m.paper_low_held.0,
            m.paper_low_held.1,
            moved.join(", "),
            why_sensitivity(&m.model)
        ));
    }
}

/// The equations behind a model's sensitivity differences (model crate's module docs).
fn why_sensitivity(model: &str) -> &'static str {
    match model.trim_end_matches("_gauss_markov") {
        "levelled" => {
            " Why: in (L2) the Y-gyro terms enter once, −k_y V − kg0y + Δoy cW − Δsy sW, \
             where Eq. 12 also multiplies them by φy and k_y; and with the tilt held (L1) φx, \
             φz no longer turn into each other at the rate V, so only φy's drift carries the \
             Y-gyro coefficients into the currents."
        }
        "caged" => {
            " Why: with the gimbals caged the tilt of the azimuth axis turns at the turntable \
             rate (C1), and the Y-gyro installation angles reach the currents directly through \
             the coning terms −ωΔoy and +ωΔsy (C3, C4), which no printed equation has."
        }
        _ => "",
    }
}

/// What changes in the best profiles between models: each family's best bound against the
/// first model's, and the order of the families.
fn profile_notes(out: &ConclusionsOutput, notes: &mut Vec<String>) {
    let models: Vec<&str> = out
        .sensitivity
        .iter()
        .map(|m| m.model.as_str())
        .chain(out.best_profiles.iter().map(|p| p.model.as_str()))
        .fold(Vec::new(), |mut v, m| {
            if !v.contains(&m) {
                v.push(m);
            }
            v
        });
    let bound = |p: &BestProfile| {
        p.best
            .as_ref()
            .map_or(f64::INFINITY, crate::cmd::sweep::bound_arcsec)
    };
    let mut orders = Vec::new();
    for m in &models {
        let all = out.best_profiles.iter().filter(|p| p.model == *m).count();
        let mut fams: Vec<&BestProfile> = out
            .best_profiles
            .iter()
            .filter(|p| p.model == *m && p.not_estimable.is_none())
            .collect();
        if fams.is_empty() {
            if all > 0 {
                orders.push(format!(
                    "{m}: φy is not estimable, so no family is optimised for it"
                ));
            }
            continue;
        }
        fams.sort_by(|a, b| bound(a).total_cmp(&bound(b)));
        orders.push(format!(
            "{m}: {}",
            fams.iter()
                .map(|p| format!("{} {}″", p.family, crate::cmd::sweep::num(bound(p))))
                .collect::<Vec<_>>()
                .join(" < ")
        ));
    }
    if orders.is_empty() {
        return;
    }
    // How much the choice of family matters under each model: the spread of the best bounds.
    let spreads: Vec<String> = models
        .iter()
        .filter_map(|m| {
            let b: Vec<f64> = out
                .best_profiles
                .iter()
                .filter(|p| p.model == *m)
                .map(bound)
                .filter(|v| v.is_finite())
                .collect();
            let lo = b.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = b.iter().copied().fold(0.0f64, f64::max);
            // A model with no optimised family has no spread.
            (lo > 0.0 && lo.is_finite() && hi.is_finite())
                .then(|| format!("{m} ×{}", format_sig(hi / lo, 4)))
        })
        .collect();
    // Under a model where φy is prior-limited the φy spread says nothing about the profile;
    // the gyro-axes azimuth's spread (section "Which profile is best for which azimuth")
    // does where that target is estimable.
    let target_spreads: Vec<String> = models
        .iter()
        .filter_map(|m| {
            let (p, pl) =
                super::evidence::spread(&out.family_bests, m, NamedTarget::PlatformAzimuth)?;
            let (g, gl) = super::evidence::spread(&out.family_bests, m, NamedTarget::GyroAzimuth)?;
            let mark = |l: bool| if l { " prior-limited" } else { "" };
            Some(format!(
                "{m}: φy ×{}{}, φy + Δox ×{}{}",
                format_sig(p, 3),
                mark(pl),
                format_sig(g, 3),
                mark(gl)
            ))
        })
        .collect();
    notes.push(format!(
        "Best profile of each family, ordered by its φy bound (at the sweep file's noise): {}. \
         The worst family's best over the best family's best: {}. A ratio near 1 does not \
         mean the profile hardly matters: where φy is held by the priors of an unobservable \
         direction (\"What limits φy\" below) no profile can move its bound, and the sweep \
         then optimises a prior. Scored instead on each family's best member for each \
         azimuth (section \"Which profile is best for which azimuth\"): {}.",
        orders.join("; "),
        spreads.join(", "),
        if target_spreads.is_empty() {
            "not computed".to_owned()
        } else {
            target_spreads.join("; ")
        }
    ));
}

/// "What limits φy under each model": the full-state scheme's φy bound against φy's own
/// information (everything else known), its most correlated nuisance states, the prior limit
/// of the relabelling direction θy and the expected NEES with the fixed prior mean.
fn nuisance_section(
    s: &ConclusionsScenario,
    out: &ConclusionsOutput,
    md: &mut String,
    c: &mut Contribution,
) -> anyhow::Result<()> {
    let reading = s.readings.first().map_or("", |r| r.name.as_str());
    let _ = writeln!(md, "## What limits φy under each model\n");
    let mut t = Table::new([
        "Model",
        "Scheme",
        "φy bound (″)",
        "φy alone, all else known (″)",
        "Most correlated with φy (ρ)",
        "φy bound, those three known (″)",
        "Expected NEES, fixed prior mean: noise + mean",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
    ]);
    for n in &out.nuisance {
        t.push_row([
            n.model.clone(),
            n.scheme.clone(),
            arcsec(n.bound),
            arcsec(n.alone),
            n.correlated
                .iter()
                .map(|(st, r)| format!("{st} {}", format_sig(*r, 3)))
                .collect::<Vec<_>>()
                .join(", "),
            arcsec(n.known_correlated),
            format!(
                "{} + {} (of {})",
                format_sig(n.nees_fixed_prior.0, 3),
                format_sig(n.nees_fixed_prior.1, 3),
                n.nees_states
            ),
        ])?;
    }
    let _ = writeln!(
        md,
        "At reading {reading}, the full-state scheme's Fisher bound on φy(T) (white noise), the \
         bound φy's own information and prior would give if every other state were known, and \
         the three states whose final errors move most with φy's.\n\n{}\n",
        t.to_markdown()
    );
    if let Some(base) = out.nuisance.first() {
        for n in out.nuisance.iter().skip(1) {
            let total = n.bound / base.bound;
            let alone = n.alone / base.alone;
            let why = if alone < 0.5 * total {
                format!(
                    "φy's own information changes by ×{} only: what costs the accuracy is the \
                     correlation with {} — knowing those three brings the bound to {}″ ({}″ \
                     under {})",
                    format_sig(alone, 3),
                    n.correlated
                        .iter()
                        .map(|(st, _)| *st)
                        .collect::<Vec<_>>()
                        .join(", "),
                    arcsec(n.known_correlated),
                    arcsec(base.known_correlated),
                    base.model
                )
            } else {
                format!(
                    "φy's own information itself falls: with everything else known the bound is \
                     ×{} of {}'s; knowing the three most correlated states leaves ×{}",
                    format_sig(alone, 3),
                    base.model,
                    format_sig(n.known_correlated / base.known_correlated, 3)
                )
            };
            let _ = writeln!(
                md,
                "- Under {} the bound is ×{} of {}'s: {why}.",
                n.model,
                format_sig(total, 3),
                base.model
            );
        }
        md.push('\n');
    }
    // The relabelling direction θy moves φy, Δox and Δsz together (M9): along it the data
    // say nothing, so its σ is set by the three priors alone.
    if let Some(limit) = out.relabelling_prior_limit {
        let close: Vec<&str> = out
            .nuisance
            .iter()
            .filter(|n| (n.bound / limit - 1.0).abs() < 0.02)
            .map(|n| n.model.as_str())
            .collect();
        let _ = writeln!(
            md,
            "The relabelling direction θy (M9) moves φy by +θ and Δox, Δsz by −θ; where it is \
             unobservable the data say nothing along it and its σ is the priors' alone, \
             1/√(σφy⁻² + σΔox⁻² + σΔsz⁻²) = {}″ with the filter file's priors.{}\n",
            arcsec(limit),
            if close.is_empty() {
                String::new()
            } else {
                format!(
                    " The φy bound under {} is that number to within 2 %: φy is known there only \
                     through the priors of the relabelling direction, which is why its bound hardly \
                     moves with the noise density or the rotation profile — a property of φy, \
                     not of the profile: the gyro-axes azimuth φy + Δox, which does not move \
                     along θy, is what the profile and the noise act on (sections below).",
                    close.join(", ")
                )
            }
        );
    }
    let nees: Vec<String> = out
        .nuisance
        .iter()
        .map(|n| {
            format!(
                "{} {}",
                n.model,
                format_sig(n.nees_fixed_prior.0 + n.nees_fixed_prior.1, 3)
            )
        })
        .collect();
    let _ = writeln!(
        md,
        "The last column is the expected NEES of a Monte Carlo with the file's one fixed prior \
         mean (linearised: tr(P⁻¹Σ) from the measurement noise plus mᵀP⁻¹m from the mean error \
         the fixed prior mean leaves). With the prior mean drawn per run it is the number of \
         states; with the fixed one it is {} of {}. Along directions the data determine, the \
         prior-mean error is forgotten; along poorly determined ones the error stays the \
         fixed prior-mean error, whose share is (error / prior σ)² — here small, the truth's \
         installation angles 1′ against a prior σ of 5′ and its φy 5′ against 1° — instead of \
         a χ² draw of mean 1. A fixed-prior Monte Carlo therefore reads \"not consistent\" \
         (average NEES below its interval) under every model, and more so where more \
         directions are prior-limited (the consistent models' three relabelling directions); \
         drawing the prior mean per run (`randomize_prior = true`) is the consistency check.\n",
        nees.join(", "),
        out.nuisance.first().map_or(0, |n| n.nees_states)
    );
    c.tables.push((format!("{}: what limits φy", s.title), t));
    Ok(())
}

/// "The joint error budget under process noise": the prediction against the Monte Carlo.
fn joint_section(j: &JointCheck, md: &mut String, c: &mut Contribution) -> anyhow::Result<()> {
    let _ = writeln!(md, "## The joint error budget under process noise\n");
    let mut t = Table::new([
        "Scheme",
        "φy bound (″)",
        "Joint prediction of the RMS (″)",
        "Monte Carlo RMS (″) (95 %)",
        "Prediction / MC",
        "NEES (95 % interval)",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for r in &j.schemes {
        t.push_row([
            r.scheme.clone(),
            arcsec(r.bound),
            arcsec(r.predicted_rms),
            format!(
                "{} ({}–{})",
                arcsec(r.mc_rms),
                arcsec(r.mc_rms_interval.0),
                arcsec(r.mc_rms_interval.1)
            ),
            format_sig(r.predicted_rms / r.mc_rms, 3),
            format!(
                "{} ({}–{})",
                format_sig(r.nees.0, 3),
                format_sig(r.nees.1, 3),
                format_sig(r.nees.2, 3)
            ),
        ])?;
    }
    let _ = writeln!(
        md,
        "A scheme that holds states at another scheme's final estimates on the same data \
         (scheme IV with scheme II's Δsx, Δoz) has an error correlated with that scheme's. \
         Without process noise the joint budget is a batch estimate of X(0) (filter crate, \
         joint module, Eqs. J1-J4); with bias instability the states keep moving after the \
         data that determined them, so an estimate of X(0) does not describe the final error \
         and that construction does not extend. The prediction here is instead the Kalman \
         filter linearised along the nominal trajectory with the gains of the bound's own \
         Riccati recursion: each scheme's error is propagated through (I − KH)Φ, driven by \
         the measurement noise, the truth's process noise on every driven state and the held \
         states' errors, and the covariances of the responses of the schemes sharing the data \
         are carried jointly (Eqs. J5-J6; with no process noise they reproduce J1-J4, and for \
         the full-state scheme with the prior drawn they give the bound itself — both pinned \
         by tests). Under {} ({}) at reading {}, {} Monte Carlo runs with the filter file's \
         fixed prior mean. The run count: the 95 % interval of the RMS of N Gaussian errors is \
         about ±1.96/√(2N) relative, ±{:.1} % at this N (±13.9 % at 100 runs), so a ratio \
         departing from 1 by a few per cent is resolved; the interval shown is the \
         distribution-free one, from the scatter of the squared errors. Prediction over Monte \
         Carlo, with the interval the Monte Carlo RMS's interval gives it: {}. {} NEES: \
         {}.\n\n{}\n",
        j.model,
        j.filter_model,
        j.reading,
        j.runs,
        100.0 * 1.959_964 / (2.0 * j.runs as f64).sqrt(),
        j.schemes
            .iter()
            .map(|r| format!(
                "{} ×{} ({}–{})",
                r.scheme,
                format_sig(r.predicted_rms / r.mc_rms, 3),
                format_sig(r.predicted_rms / r.mc_rms_interval.1, 3),
                format_sig(r.predicted_rms / r.mc_rms_interval.0, 3)
            ))
            .collect::<Vec<_>>()
            .join(", "),
        {
            let outside: Vec<&str> = j
                .schemes
                .iter()
                .filter(|r| {
                    !(r.mc_rms_interval.0 <= r.predicted_rms
                        && r.predicted_rms <= r.mc_rms_interval.1)
                })
                .map(|r| r.scheme.as_str())
                .collect();
            if outside.is_empty() {
                "Every ratio contains 1 in its interval: the joint prediction agrees with the \
                 Monte Carlo to within its scatter, and an excess seen with fewer runs is that \
                 scatter, not a failure of the linearisation."
                    .to_owned()
            } else {
                format!(
                    "The interval of {} excludes 1: the difference is beyond the Monte Carlo's \
                     scatter (the EKF, linearised about its own estimate, against the \
                     linearisation about the truth every prediction here uses).",
                    outside.join(", ")
                )
            }
        },
        j.schemes
            .iter()
            .map(|r| {
                let (m, lo, hi) = r.nees;
                let verdict = if m < lo {
                    "below its interval (the fixed prior mean, section above)"
                } else if m > hi {
                    "above its interval (a held state off its truth: a consider bias the \
                     filter does not model)"
                } else {
                    "inside its interval"
                };
                format!("{} {} {verdict}", r.scheme, format_sig(m, 3))
            })
            .collect::<Vec<_>>()
            .join("; "),
        t.to_markdown()
    );
    c.tables
        .push(("Joint error budget under process noise".to_owned(), t));
    Ok(())
}

/// Write the page `paper/<stem>.md` and `<stem>.json`.
///
/// # Errors
/// Any analysis or write error.
pub fn write(
    stem: &str,
    s: &ConclusionsScenario,
    out: ConclusionsOutput,
    dir: &Path,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &out)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(s.title.clone(), page);
    let mut md = format!("# {}\n\n", s.title);
    if let Some(d) = &s.description {
        let _ = writeln!(md, "{d}\n");
    }
    let _ = writeln!(
        md,
        "Two tables, by what a result depends on. The first holds the results that do not \
         depend on the gyro noise reading, one column per model: the SOM rank of the cases \
         of `{obs}` (schemes I and II) by the paper's PWCS test and the rank of the \
         time-varying system over the same run (the stacked output sensitivity, which sees \
         directions that turn with the turntable); the sensitivity ranking of `{sens}` (the paper ranks \
         the parameters by the Frobenius norm C of their output-sensitivity column, Figs. \
         2-6; the sensitivity is noise-free); and the best profile of each family of `{sweep}`, \
         scored by the φy bound at that file's own noise. The second holds Table 3's φy bound \
         of the schemes of `{fil}`, one column per noise reading: the Fisher (Cramér-Rao) bound \
         under white noise and the Riccati posterior along the nominal trajectory when a \
         reading has bias instability (then each model runs with its Gauss-Markov bias states \
         b_x, b_y, b_z, added to kg0 wherever the model has it); no Monte Carlo. Each filter \
         cell runs at the reading's density, not at the filter file's fitted one.\n",
        obs = s.observability_file,
        fil = s.filter_file,
        sens = s.sensitivity_file.as_deref().unwrap_or("(none named)"),
        sweep = s.sweep_file.as_deref().unwrap_or("(none named)"),
    );
    if s.sweep_file.is_some() {
        let b = &out.sweep_budget;
        let cand: usize = out.best_profiles.iter().map(|p| p.candidates).sum();
        let refine: usize = out
            .best_profiles
            .iter()
            .map(|p| p.refinement_evaluations)
            .sum();
        let _ = writeln!(
            md,
            "Sweep budget: the named file's families on a coarser search — at most {} grid \
             values per parameter (each range keeps its ends), at most {} Latin-hypercube \
             samples, {} Nelder-Mead start(s) of at most {} iterations — {} candidates and {} \
             refinement evaluations over {} model(s), a few seconds in a release build \
             instead of the minutes of the full sweep. A coarser search can miss a better \
             profile, never report a bound its profile does not have; the full search under \
             the printed model is the sweep page.\n",
            b.grid_points,
            b.samples,
            b.refine_starts,
            b.refine_iterations,
            cand,
            refine,
            s.sweep.len()
        );
    }
    let mut header = vec!["Result".to_owned()];
    header.extend(s.models.iter().cloned());
    let mut align = vec![Align::Left];
    align.extend(s.models.iter().map(|_| Align::Right));
    let mut fixed = Table::new(header).with_align(&align);
    if let Some(first) = out.som_rank.first() {
        for (k, (case, _, _)) in first.cases.iter().enumerate() {
            let mut row = vec![format!("SOM rank (PWCS, the paper's test), {case}")];
            row.extend(out.som_rank.iter().map(|m| {
                m.cases
                    .get(k)
                    .map_or("—".to_owned(), |(_, r, n)| format!("{r} of {n}"))
            }));
            fixed.push_row(row)?;
            let mut row = vec![format!("Rank of the time-varying system, {case}")];
            row.extend(out.som_rank.iter().map(|m| {
                match (m.cases.get(k), m.time_varying.get(k)) {
                    (Some((_, pwcs, n)), Some(tv)) if tv == pwcs => format!("{tv} of {n}"),
                    (Some((_, pwcs, n)), Some(tv)) => {
                        format!("{tv} of {n} (PWCS misses {})", pwcs.abs_diff(*tv))
                    }
                    _ => "—".to_owned(),
                }
            }));
            fixed.push_row(row)?;
        }
    }
    if !out.sensitivity.is_empty() {
        let mut row = vec!["Sensitivity: top 5 of the 12 coefficients by C".to_owned()];
        row.extend(out.sensitivity.iter().map(|m| {
            m.coefficient_symbols
                .iter()
                .take(5)
                .copied()
                .collect::<Vec<_>>()
                .join(", ")
        }));
        fixed.push_row(row)?;
        let mut row = vec![format!(
            "Sec. 3.2 high group within {}× of its kind's largest C",
            super::sensitivity::HIGH_FACTOR
        )];
        row.extend(
            out.sensitivity
                .iter()
                .map(|m| format!("{} of {}", m.paper_high_held.0, m.paper_high_held.1)),
        );
        fixed.push_row(row)?;
        let mut row = vec![format!(
            "Sec. 3.2 low group ≥ {}× below its kind's largest C",
            super::sensitivity::LOW_FACTOR
        )];
        row.extend(
            out.sensitivity
                .iter()
                .map(|m| format!("{} of {}", m.paper_low_held.0, m.paper_low_held.1)),
        );
        fixed.push_row(row)?;
    }
    let families: Vec<String> = s
        .sweep
        .first()
        .map(|sw| sw.families.iter().map(|f| f.name.clone()).collect())
        .unwrap_or_default();
    for fam in &families {
        let mut row = vec![format!("Best {fam}: φy bound, profile")];
        for m in &s.models {
            let cell = out
                .best_profiles
                .iter()
                .find(|p| &p.model == m && &p.family == fam);
            if cell.is_some_and(|p| p.not_estimable.is_some()) {
                row.push("not optimised: φy not estimable".to_owned());
                continue;
            }
            row.push(match cell.and_then(|p| p.best.as_ref()) {
                Some(e) => format!(
                    "{}″ ({})",
                    crate::cmd::sweep::num(crate::cmd::sweep::bound_arcsec(e)),
                    crate::cmd::sweep::params_text(e)
                ),
                None => "no feasible profile".to_owned(),
            });
        }
        fixed.push_row(row)?;
    }
    let _ = writeln!(md, "{}\n", fixed.to_markdown());
    c.tables.push((
        format!("{}: results independent of the noise", s.title),
        fixed,
    ));

    let mut header = vec!["Result".to_owned(), "Model".to_owned()];
    header.extend(s.readings.iter().map(|r| r.name.clone()));
    let mut align = vec![Align::Left, Align::Left];
    align.extend(s.readings.iter().map(|_| Align::Right));
    let mut t = Table::new(header).with_align(&align);
    let schemes: Vec<String> = out
        .bounds
        .first()
        .map(|b| b.phi_y_bound.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    for scheme in &schemes {
        for m in &s.models {
            let mut row = vec![format!("φy bound (″), {scheme}"), m.clone()];
            for r in &s.readings {
                row.push(
                    find(&out, m, &r.name)
                        .and_then(|b| bound_of(b, scheme))
                        .map_or_else(|| "—".to_owned(), arcsec),
                );
            }
            t.push_row(row)?;
        }
    }
    let _ = writeln!(md, "{}\n", t.to_markdown());
    md.push_str("## Noise readings\n\n");
    for r in &s.readings {
        let bias = match r.bias_instability {
            Some((b, tau)) => format!(
                " plus {} °/h bias instability (Gauss-Markov b_x, b_y, b_z, τ = {} s: each \
                 model runs as its _gauss_markov instance)",
                format_sig(b, 3),
                format_sig(tau, 4)
            ),
            None => String::new(),
        };
        let _ = writeln!(
            md,
            "- {}: white gyro noise {} °/√h{bias}.",
            r.name,
            format_sig(r.arw_deg_rt_h, 3)
        );
        c.assumptions.push(Assumption {
            what: format!("noise reading {}", r.name),
            value: format!("{} °/√h{bias}", format_sig(r.arw_deg_rt_h, 3)),
            source: "analysis file".to_owned(),
        });
    }
    md.push_str("\n## What changes and why\n\n");
    let notes = changes(s, &out);
    for n in &notes {
        let _ = writeln!(md, "- {n}");
    }
    md.push('\n');
    if !out.nuisance.is_empty() {
        nuisance_section(s, &out, &mut md, &mut c)?;
    }
    if let Some(j) = &out.joint_check {
        joint_section(j, &mut md, &mut c)?;
    }
    super::evidence::profile_section(
        s,
        &out.family_bests,
        &out.reference_profiles,
        &mut md,
        &mut c,
    )?;
    super::evidence::budget_section(s, &out.target_budgets, &mut md, &mut c)?;
    super::evidence::first_order_section(&out.first_order, &mut md)?;
    super::evidence::arw_section(s, &out.arw_curves, &mut md, &mut c)?;
    super::evidence::calibration_section(&out.calibrations, &mut md)?;
    c.summary
        .push(notes.first().cloned().unwrap_or_else(|| s.title.clone()));
    c.tables.push((s.title.clone(), t));
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}
