//! The conclusions page's azimuth budgets: what the φy bound alone does not show.
//!
//! - **Consider errors of the held states.** A scheme that holds a state off its truth has,
//!   beside its bound, the deterministic error $(\Psi_{N,ee}J^{-1}G_{ec} - \Psi_{N,ec})\,\delta c$
//!   (filter crate, information module); for a target $c^TX(T)$ that contains the held
//!   state itself (the gyro-axes azimuth φy + Δox with Δox held) the held state's own error
//!   $-\delta c$ adds to it. A state compensated from another scheme contributes its 1σ in
//!   quadrature (its error is that scheme's, random).
//! - **Both azimuths.** Every budget is given for the platform azimuth φy and for the
//!   gyro-axes azimuth φy + Δox (`alignlab_model::NamedTarget`), whose 1σ is
//!   $\sqrt{c^TP_Nc}$ over the estimated states.
//! - **The bound against the angle random walk N.** Under white noise $G \propto 1/N^2$, so
//!   the full-state bound at any density follows from one information analysis
//!   (`InformationAnalysis::with_noise_sigma`), with the prior unchanged.
//! - **Calibration beside sensitivity.** The final 1σ of each coefficient over its prior
//!   1σ and its variance reduction, beside its rank by the sensitivity characteristic C:
//!   a large C means the coefficient moves the currents, not that the data separate it
//!   from the states that move them the same way.
//!
//! The result types are plain serde types (no schema derive), part of the page's JSON.

use super::{Assumption, Contribution};
use alignlab_filter::{FilterSetup, HeldValue, Scheme, StateMap, covariance_budgets};
use alignlab_model::units::{ARCSEC, DEG};
use alignlab_model::{GyroNoise, NamedTarget, State, StateSet, Target};
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::ConclusionsScenario;
use alignlab_scenario::filter::FilterScenario;
use serde::Serialize;
use std::fmt::Write as _;

/// The targets every budget is given for.
pub const TARGETS: [NamedTarget; 2] = [NamedTarget::PlatformAzimuth, NamedTarget::GyroAzimuth];

/// 1 °/√h in rad/√s.
const DEG_RT_H: f64 = DEG / 60.0;

/// One scheme's budget of one target under one model and reading (SI, rad).
#[derive(Clone, Debug, Serialize)]
pub struct TargetBudget {
    pub model: String,
    pub reading: String,
    /// The model the filter ran.
    pub filter_model: String,
    pub scheme: String,
    /// The target's name (`platform_azimuth`, `gyro_azimuth`).
    pub target: &'static str,
    /// The bound's 1σ of the target at the end, $\sqrt{c^TP_Nc}$.
    pub bound: f64,
    /// Per state held at a fixed value: its deterministic contribution to the target's
    /// final error (estimate − truth), and the amount true − assumed it is for.
    pub held: Vec<HeldTerm>,
    /// Per state compensated from another scheme: its 1σ contribution.
    pub compensated: Vec<HeldTerm>,
    /// The model mismatch's contribution (truth against the filter model at the true
    /// parameters).
    pub model_mismatch: f64,
    /// The deterministic total: the held terms and the model mismatch, summed.
    pub deterministic: f64,
    /// √(bound² + Σ compensated² + deterministic²): the RMS error the budget predicts.
    pub rms: f64,
}

/// One held state's contribution to a target.
#[derive(Clone, Debug, Serialize)]
pub struct HeldTerm {
    pub state: &'static str,
    /// true − assumed (for a compensated state the compensating scheme's 1σ).
    pub offset: f64,
    /// Its contribution to the target's final error.
    pub error: f64,
}

/// The full-state scheme's bound against the angle random walk under one model (white
/// noise, the first reading's set-up otherwise).
#[derive(Clone, Debug, Serialize)]
pub struct ArwCurve {
    pub model: String,
    pub scheme: String,
    /// The densities N, °/√h (the field's unit), increasing.
    pub arw_deg_rt_h: Vec<f64>,
    /// Per target (name), the 1σ bound at each density, rad.
    pub bounds: Vec<(&'static str, Vec<f64>)>,
}

/// Each coefficient's calibration by the full-state scheme under one model (first reading,
/// white noise), beside its rank by the sensitivity characteristic.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    pub model: String,
    pub scheme: String,
    pub reading: String,
    pub coefficients: Vec<CoefficientCalibration>,
}

/// One coefficient's row of [`Calibration`].
#[derive(Clone, Debug, Serialize)]
pub struct CoefficientCalibration {
    pub state: &'static str,
    /// The paper's symbol (for the page).
    #[serde(skip)]
    pub symbol: &'static str,
    /// Its rank (1 = largest) among the 12 coefficients by raw C, under this model.
    pub sensitivity_rank: Option<usize>,
    /// Final 1σ over prior 1σ.
    pub sigma_ratio: f64,
    /// $1 - P_{N,ii}/P^-_{N,ii}$ (filter crate, `variance_reduction`).
    pub variance_reduction: f64,
}

/// The target's weights over the model's states.
fn weights(t: NamedTarget, states: &[State]) -> anyhow::Result<Vec<f64>> {
    Ok(Target::named(t).weights(states)?)
}

/// $\sqrt{c^TP_Nc}$ over the estimated states of `b` (its final covariance).
fn target_sigma(w: &[f64], b: &alignlab_filter::Bound) -> f64 {
    let idx = b.estimated.indices();
    let mut v = 0.0;
    for (a, &i) in idx.iter().enumerate() {
        for (c, &j) in idx.iter().enumerate() {
            v += w[i] * w[j] * b.final_covariance[(a, c)];
        }
    }
    v.max(0.0).sqrt()
}

/// $\sum_{i\in e} c_i\,m_i$ for a map over the estimated states.
fn weighted(w: &[f64], states: &[State], m: &StateMap) -> f64 {
    states
        .iter()
        .zip(w)
        .filter(|(_, c)| **c != 0.0)
        .map(|(s, c)| c * m.get(s.name()).unwrap_or(0.0))
        .sum()
}

/// The budgets of every scheme, target, model and reading.
///
/// # Errors
/// Any filter error.
pub fn target_budgets(s: &ConclusionsScenario) -> anyhow::Result<Vec<TargetBudget>> {
    let mut out = Vec::new();
    for (model, row) in s.models.iter().zip(&s.filter) {
        for (reading, f) in s.readings.iter().zip(row) {
            let mut slots: Vec<Vec<TargetBudget>> = vec![Vec::new(); f.schemes.len()];
            for (premise, idx) in f.groups() {
                let sim = f.simulation(premise);
                let schemes: Vec<Scheme> =
                    idx.iter().map(|&i| f.schemes[i].scheme.clone()).collect();
                let budgets = covariance_budgets(&sim, &schemes)?;
                for ((&i, scheme), b) in idx.iter().zip(&schemes).zip(&budgets) {
                    for t in TARGETS {
                        slots[i].push(one_budget(model, &reading.name, f, &sim, scheme, b, t)?);
                    }
                }
            }
            out.extend(slots.into_iter().flatten());
        }
    }
    Ok(out)
}

fn one_budget(
    model: &str,
    reading: &str,
    f: &FilterScenario,
    sim: &FilterSetup,
    scheme: &Scheme,
    b: &alignlab_filter::CovarianceBudget,
    t: NamedTarget,
) -> anyhow::Result<TargetBudget> {
    let states = sim.model.states();
    let w = weights(t, states)?;
    let wc = |c: State| {
        alignlab_model::state::position(states, c)
            .map(|i| w[i])
            .unwrap_or(0.0)
    };
    let mut held = Vec::new();
    let mut compensated = Vec::new();
    let mut model_mismatch = 0.0;
    for (name, map) in &b.consider.0 {
        match b.offsets.iter().find(|(c, _)| c.name() == name) {
            Some(&(c, offset)) => {
                // The estimated states' error, and the held state's own −δ where the target
                // contains it.
                let term = HeldTerm {
                    state: c.name(),
                    offset,
                    error: weighted(&w, states, map) - wc(c) * offset,
                };
                if matches!(scheme.held_value(c), HeldValue::FromScheme(_)) {
                    compensated.push(term);
                } else {
                    held.push(term);
                }
            }
            None => model_mismatch += weighted(&w, states, map),
        }
    }
    let bound = target_sigma(&w, &b.bound);
    let deterministic = held.iter().map(|h| h.error).sum::<f64>() + model_mismatch;
    let random: f64 = compensated.iter().map(|h| h.error * h.error).sum();
    Ok(TargetBudget {
        model: model.to_owned(),
        reading: reading.to_owned(),
        filter_model: f.model.name().to_owned(),
        scheme: scheme.name.clone(),
        target: t.name(),
        bound,
        held,
        compensated,
        model_mismatch,
        deterministic,
        rms: (bound * bound + random + deterministic * deterministic).sqrt(),
    })
}

/// The full-state scheme of a filter analysis and its information along the nominal truth
/// (the scheme's truth premise), at the analysis's noise.
fn full_state(
    f: &FilterScenario,
) -> anyhow::Result<
    Option<(
        String,
        FilterSetup,
        StateSet,
        alignlab_filter::InformationAnalysis,
    )>,
> {
    let states = f.model.states();
    let Some(full) = f
        .schemes
        .iter()
        .find(|sc| sc.scheme.estimated.len() == states.len())
    else {
        return Ok(None);
    };
    let sim = f.simulation(full.transport_frame);
    let info = alignlab_filter::information_analysis(
        &sim.model,
        &sim.truth,
        &sim.sample_times(),
        sim.noise_sigma(),
        sim.filter_substeps,
    )?;
    let set = full.scheme.state_set(states)?;
    Ok(Some((full.scheme.name.clone(), sim, set, info)))
}

/// The full-state scheme's bound against the densities of `s.arw_curve_deg_rt_h`, per model,
/// from the first white-noise reading's set-up.
///
/// # Errors
/// Any filter or model error.
pub fn arw_curves(s: &ConclusionsScenario) -> anyhow::Result<Vec<ArwCurve>> {
    let mut out = Vec::new();
    if s.arw_curve_deg_rt_h.is_empty() {
        return Ok(out);
    }
    let Some(r) = s.readings.iter().position(|r| r.bias_instability.is_none()) else {
        return Ok(out);
    };
    for (model, row) in s.models.iter().zip(&s.filter) {
        let Some((scheme, sim, set, info)) = full_state(&row[r])? else {
            continue;
        };
        let states = sim.model.states();
        let mut bounds: Vec<(&'static str, Vec<f64>)> =
            TARGETS.iter().map(|t| (t.name(), Vec::new())).collect();
        for &n in &s.arw_curve_deg_rt_h {
            let sigma = GyroNoise::white(n * DEG_RT_H)?.sample_sigma(sim.sample_interval);
            let b = info.with_noise_sigma(sigma)?.bound(set, &sim.prior_sigma)?;
            for (t, (_, v)) in TARGETS.iter().zip(&mut bounds) {
                v.push(target_sigma(&weights(*t, states)?, &b));
            }
        }
        out.push(ArwCurve {
            model: model.clone(),
            scheme,
            arw_deg_rt_h: s.arw_curve_deg_rt_h.clone(),
            bounds,
        });
    }
    Ok(out)
}

/// Each coefficient's σ(T)/σ₀ and variance reduction under the full-state scheme at the first
/// reading (white noise: the Fisher bound), per model, with its rank by C from `ranking`
/// (per model, the coefficient names largest C first).
///
/// # Errors
/// Any filter error.
pub fn calibrations(
    s: &ConclusionsScenario,
    ranking: &[(String, Vec<&'static str>)],
) -> anyhow::Result<Vec<Calibration>> {
    let mut out = Vec::new();
    let Some(r) = s.readings.iter().position(|r| r.bias_instability.is_none()) else {
        return Ok(out);
    };
    for (model, row) in s.models.iter().zip(&s.filter) {
        let Some((scheme, sim, set, info)) = full_state(&row[r])? else {
            continue;
        };
        let bound = info.bound(set, &sim.prior_sigma)?;
        let reduction = info.variance_reduction(&bound);
        let sigma = bound.final_sigma();
        let rank = ranking.iter().find(|(m, _)| m == model).map(|(_, v)| v);
        let coefficients = set
            .iter()
            .enumerate()
            .filter(|(_, st)| {
                !matches!(st, State::PhiX | State::PhiY | State::PhiZ)
                    && !st.name().starts_with("b_")
            })
            .map(|(k, st)| CoefficientCalibration {
                state: st.name(),
                symbol: st.symbol(),
                sensitivity_rank: rank
                    .and_then(|v| v.iter().position(|n| *n == st.name()))
                    .map(|p| p + 1),
                sigma_ratio: sigma[k] / bound.prior_sigma[k],
                variance_reduction: reduction[k],
            })
            .collect();
        out.push(Calibration {
            model: model.clone(),
            scheme,
            reading: s.readings[r].name.clone(),
            coefficients,
        });
    }
    Ok(out)
}

/// The priors' factor of the prior-limit test: a target whose bound grows by more than
/// [`PRIOR_LIMITED_GROWTH`] when every prior 1σ is multiplied by this is held by its priors.
pub const PRIOR_INFLATION: f64 = 100.0;
/// See [`PRIOR_INFLATION`]: a target with a component along an unobservable direction grows
/// in proportion to the priors (×[`PRIOR_INFLATION`]); one the data determine grows far less
/// (its growth is what the priors add to weakly determined directions). Growth above 0.8 of
/// the factor counts as prior-limited.
pub const PRIOR_LIMITED_GROWTH: f64 = 0.8 * PRIOR_INFLATION;

/// One profile scored on both azimuths under one model (the sweep file's settings).
#[derive(Clone, Debug, Serialize)]
pub struct ProfileScore {
    pub model: String,
    /// The family (or the reference case) it belongs to.
    pub family: String,
    /// Its parameters (SI), as the sweep names them; empty for a reference case.
    pub parameters: Vec<(String, f64)>,
    /// The alignment time, s.
    pub alignment_time_s: f64,
    /// Per target: the 1σ bound at the end, rad, and the bound with every prior 1σ ×
    /// [`PRIOR_INFLATION`] over it (≫ 1: the bound is the priors').
    pub bounds: Vec<TargetScore>,
}

/// One target's score of a profile.
#[derive(Clone, Debug, Serialize)]
pub struct TargetScore {
    pub target: &'static str,
    /// 1σ at the end, rad.
    pub bound: f64,
    /// Whether the target is estimable along this profile: no component along the null space
    /// of the time-varying system's stacked output sensitivity (the sweep's test, the same
    /// one that refuses a sweep or design of a target that is not).
    pub estimable: bool,
    /// Its relative component along that null space.
    pub null_component: f64,
    /// The bound with every prior 1σ × [`PRIOR_INFLATION`], over `bound`: a second, cruder
    /// reading of the same question (≫ 1 where the bound is the priors'), kept beside the
    /// test for comparison.
    pub prior_growth: f64,
}

impl TargetScore {
    /// Whether the bound is held by the priors: the target is not estimable along the
    /// profile (time-varying test).
    #[must_use]
    pub fn prior_limited(&self) -> bool {
        !self.estimable
    }

    /// Whether the prior-inflation reading ([`PRIOR_LIMITED_GROWTH`]) says the same as the
    /// test.
    #[must_use]
    pub fn readings_agree(&self) -> bool {
        (self.prior_growth > PRIOR_LIMITED_GROWTH) != self.estimable
    }
}

/// Per model and family, the best candidate of the coarse search for each target.
#[derive(Clone, Debug, Serialize)]
pub struct FamilyBest {
    pub model: String,
    pub family: String,
    /// Feasible candidates scored.
    pub candidates: usize,
    /// The target it is best for, and the profile's scores (both targets).
    pub best: Vec<(&'static str, ProfileScore)>,
}

/// Both targets' bounds of `profile` over `end_s` with the sweep settings of `def`.
fn score_profile(
    def: &alignlab_sweep::SweepDefinition,
    ev: &alignlab_sweep::objective::Evaluator,
    profile: &alignlab_model::RotationProfile,
    end_s: f64,
) -> anyhow::Result<Vec<TargetScore>> {
    let st = &def.settings;
    let platform = ev.platform(profile);
    let info = alignlab_filter::information_analysis(
        &platform,
        &st.nominal,
        &ev.sample_times(end_s),
        st.noise_sigma,
        st.substeps,
    )?;
    let set = ev.state_set();
    let states = platform.states();
    let b = info.bound(set, &st.prior_sigma)?;
    let wide: Vec<f64> = st.prior_sigma.iter().map(|v| v * PRIOR_INFLATION).collect();
    let bw = info.bound(set, &wide)?;
    TARGETS
        .iter()
        .map(|t| {
            let w = weights(*t, states)?;
            let bound = target_sigma(&w, &b);
            // The test integrates twice more: it is made for the profiles the page shows
            // ([`with_estimability`]), not for every candidate.
            Ok(TargetScore {
                target: t.name(),
                bound,
                estimable: true,
                null_component: f64::NAN,
                prior_growth: target_sigma(&w, &bw) / bound,
            })
        })
        .collect()
}

/// `p` with each target's estimability along its profile (the sweep's time-varying test).
fn with_estimability(
    def: &alignlab_sweep::SweepDefinition,
    ev: &alignlab_sweep::objective::Evaluator,
    profile: &alignlab_model::RotationProfile,
    mut p: ProfileScore,
) -> anyhow::Result<ProfileScore> {
    let states = def.settings.model.states();
    for x in &mut p.bounds {
        let t = TARGETS
            .iter()
            .find(|t| t.name() == x.target)
            .copied()
            .ok_or_else(|| anyhow::anyhow!("unknown target {}", x.target))?;
        let e = ev.estimability(profile, p.alignment_time_s, &weights(t, states)?)?;
        x.estimable = e.estimable;
        x.null_component = e.null_component;
    }
    Ok(p)
}

fn score_of(scores: &[TargetScore], t: NamedTarget) -> f64 {
    scores
        .iter()
        .find(|x| x.target == t.name())
        .map_or(f64::INFINITY, |x| x.bound)
}

/// The best profile of each family of the conclusions sweep for each target, per model: the
/// coarse candidate set (the page's sweep budget, no refinement) scored by the information
/// bound of φy and of φy + Δox; and the observability file's cases (schemes I and II) scored
/// the same way as references.
///
/// # Errors
/// Any sweep or filter error.
pub fn family_bests(
    s: &ConclusionsScenario,
) -> anyhow::Result<(Vec<FamilyBest>, Vec<ProfileScore>)> {
    use rayon::prelude::*;
    let mut bests = Vec::new();
    let mut references = Vec::new();
    for (mi, (model, sw)) in s.models.iter().zip(&s.sweep).enumerate() {
        let mut last_def = None;
        for f in &sw.families {
            let def = &f.definition;
            let ev = alignlab_sweep::objective::Evaluator::new(&def.settings)?;
            let names: Vec<String> = def
                .family
                .parameters()
                .iter()
                .map(|p| p.name.clone())
                .collect();
            let scored: Vec<(ProfileScore, alignlab_model::RotationProfile)> = def
                .candidates()?
                .par_iter()
                .map(
                    |p| -> anyhow::Result<Option<(ProfileScore, alignlab_model::RotationProfile)>> {
                        let a =
                            alignlab_sweep::constraints::assess(&def.family, p, &def.constraints)?;
                        let (true, Some(profile), Some(t)) =
                            (a.feasible(), a.profile.as_ref(), a.alignment_time_s)
                        else {
                            return Ok(None);
                        };
                        Ok(Some((
                            ProfileScore {
                                model: model.clone(),
                                family: f.name.clone(),
                                parameters: names.iter().cloned().zip(p.iter().copied()).collect(),
                                alignment_time_s: t,
                                bounds: score_profile(def, &ev, profile, t)?,
                            },
                            profile.clone(),
                        )))
                    },
                )
                .collect::<anyhow::Result<Vec<_>>>()?
                .into_iter()
                .flatten()
                .collect();
            let best = TARGETS
                .iter()
                .filter_map(|t| {
                    scored
                        .iter()
                        .min_by(|a, b| {
                            score_of(&a.0.bounds, *t).total_cmp(&score_of(&b.0.bounds, *t))
                        })
                        .map(|(p, profile)| {
                            with_estimability(def, &ev, profile, p.clone()).map(|p| (t.name(), p))
                        })
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            bests.push(FamilyBest {
                model: model.clone(),
                family: f.name.clone(),
                candidates: scored.len(),
                best,
            });
            last_def = Some(def);
        }
        // The observability file's cases at the sweep's settings.
        if let (Some(def), Some(obs)) = (last_def, s.observability.get(mi)) {
            let ev = alignlab_sweep::objective::Evaluator::new(&def.settings)?;
            for case in &obs.cases {
                let p = ProfileScore {
                    model: model.clone(),
                    family: case.name.clone(),
                    parameters: Vec::new(),
                    alignment_time_s: case.profile.end_s,
                    bounds: score_profile(def, &ev, &case.profile.profile, case.profile.end_s)?,
                };
                references.push(with_estimability(def, &ev, &case.profile.profile, p)?);
            }
        }
    }
    Ok((bests, references))
}

/// What the first-order levelled model drops, at one white-noise reading: the largest
/// difference between the all-orders currents and the first-order ones (L3, L4) against the
/// largest first-order current, and the final error each scheme's estimate of both azimuths
/// takes from it (the model mismatch: the first-order filter fitted to all-orders data).
#[derive(Clone, Debug, Serialize)]
pub struct FirstOrderCheck {
    pub model: String,
    pub reading: String,
    /// Per current (ΔIx, ΔIz): max |all orders − first order| over the run, rad/s.
    pub max_dropped: [f64; 2],
    /// Per current: max |first order| over the run, rad/s.
    pub max_retained: [f64; 2],
    /// Per current: max |all orders − first order| / max |first order|.
    pub ratio: [f64; 2],
    /// The all-orders φy(T) minus the first-order φy(T), rad.
    pub final_phi_y_difference: f64,
    /// Per scheme (platform transport frame) and target: (scheme, target, error, bound), rad.
    pub induced: Vec<(String, &'static str, f64, f64)>,
}

/// The first-order check of the levelled model at each white-noise reading (RK4, the filter
/// file's truth sub-steps), for the platform-frame schemes of the filter file.
///
/// # Errors
/// Any filter or model error.
pub fn first_order_checks(s: &ConclusionsScenario) -> anyhow::Result<Vec<FirstOrderCheck>> {
    let mut out = Vec::new();
    for (model, row) in s.models.iter().zip(&s.filter) {
        for (reading, f) in s.readings.iter().zip(row) {
            if reading.bias_instability.is_some()
                || !matches!(f.model, alignlab_model::ModelKind::Levelled)
            {
                continue;
            }
            let sim = f.simulation(alignlab_filter::TransportFrame::Platform);
            let states = sim.model.states();
            let x0: [f64; alignlab_model::levelled::N_STATES] =
                sim.truth.as_slice().try_into().map_err(|_| {
                    anyhow::anyhow!("the levelled truth has {} states", sim.truth.len())
                })?;
            let times = sim.sample_times();
            let (exact, x1) = alignlab_model::levelled::exact::trajectory(
                &sim.model.site,
                &sim.model.profile,
                &x0,
                &times,
                sim.truth_substeps.max(1),
            );
            let info = alignlab_filter::information_analysis(
                &sim.model,
                &sim.truth,
                &times,
                sim.noise_sigma(),
                sim.filter_substeps,
            )?;
            let mut max_dropped = [0.0f64; 2];
            let mut max_retained = [0.0f64; 2];
            let residuals: Vec<Vec<f64>> = exact
                .iter()
                .zip(&info.nominal_outputs)
                .map(|(e, m)| {
                    for o in 0..2 {
                        max_dropped[o] = max_dropped[o].max((e[o] - m[o]).abs());
                        max_retained[o] = max_retained[o].max(m[o].abs());
                    }
                    vec![e[0] - m[0], e[1] - m[1]]
                })
                .collect();
            let offset: Vec<f64> = info
                .nominal_final
                .iter()
                .zip(&x1)
                .map(|(a, b)| a - b)
                .collect();
            let iy = alignlab_model::state::position(states, State::PhiY)
                .ok_or_else(|| anyhow::anyhow!("no phi_y"))?;
            let mut induced = Vec::new();
            for sc in f
                .schemes
                .iter()
                .filter(|sc| sc.transport_frame == alignlab_filter::TransportFrame::Platform)
            {
                let set = sc.scheme.state_set(states)?;
                let bound = info.bound(set, &sim.prior_sigma)?;
                let err = info.residual_bias(&bound, &residuals, &offset)?;
                for t in TARGETS {
                    let w = weights(t, states)?;
                    let along: f64 = set.indices().iter().zip(&err).map(|(&i, e)| w[i] * e).sum();
                    induced.push((
                        sc.scheme.name.clone(),
                        t.name(),
                        along,
                        target_sigma(&w, &bound),
                    ));
                }
            }
            out.push(FirstOrderCheck {
                model: model.clone(),
                reading: reading.name.clone(),
                ratio: [
                    max_dropped[0] / max_retained[0],
                    max_dropped[1] / max_retained[1],
                ],
                max_dropped,
                max_retained,
                final_phi_y_difference: x1[iy] - info.nominal_final[iy],
                induced,
            });
        }
    }
    Ok(out)
}

/// The 95 % interval of the RMS of `errors` (distribution-free: the mean square's standard
/// error from the sample variance of the squares, the central limit theorem for the mean
/// square, then the root), with the RMS itself.
#[must_use]
pub fn rms_interval(errors: &[f64]) -> (f64, f64, f64) {
    const Z975: f64 = 1.959_964;
    let n = errors.len() as f64;
    let sq: Vec<f64> = errors.iter().map(|e| e * e).collect();
    let ms = sq.iter().sum::<f64>() / n;
    let var = if errors.len() > 1 {
        sq.iter().map(|v| (v - ms).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        f64::NAN
    };
    let half = Z975 * (var / n).sqrt();
    (ms.sqrt(), (ms - half).max(0.0).sqrt(), (ms + half).sqrt())
}

fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

/// A signed arcsecond value with an explicit sign (U+2212 for minus).
fn signed(x: f64) -> String {
    let v = x / ARCSEC;
    let t = format_sig(v.abs(), 3);
    if v < 0.0 {
        format!("−{t}")
    } else {
        format!("+{t}")
    }
}

fn symbol(target: &str) -> &'static str {
    match target {
        "gyro_azimuth" => "φy + Δox",
        _ => "φy",
    }
}

fn find<'a>(
    b: &'a [TargetBudget],
    model: &str,
    reading: &str,
    scheme: &str,
    target: NamedTarget,
) -> Option<&'a TargetBudget> {
    b.iter().find(|x| {
        x.model == model && x.reading == reading && x.scheme == scheme && x.target == target.name()
    })
}

/// "Both azimuths and the held states": at the first reading, every scheme's bound, held-state
/// error and predicted RMS of φy and φy + Δox, per model; and the gyro-axes azimuth's bound
/// under every reading.
///
/// # Errors
/// A table whose row does not fit its header.
pub fn budget_section(
    s: &ConclusionsScenario,
    budgets: &[TargetBudget],
    md: &mut String,
    c: &mut Contribution,
) -> anyhow::Result<()> {
    let Some(r0) = s.readings.first() else {
        return Ok(());
    };
    let schemes: Vec<&str> =
        budgets
            .iter()
            .filter(|b| b.reading == r0.name)
            .fold(Vec::new(), |mut v, b| {
                if !v.contains(&b.scheme.as_str()) {
                    v.push(b.scheme.as_str());
                }
                v
            });
    let _ = writeln!(
        md,
        "## Both azimuths, with the held states' consider errors\n"
    );
    let mut t = Table::new([
        "Scheme",
        "Model",
        "φy bound (″)",
        "φy: held states' error (″)",
        "φy RMS (″)",
        "φy + Δox bound (″)",
        "φy + Δox: held states' error (″)",
        "φy + Δox RMS (″)",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Left,
        Align::Right,
    ]);
    let held_text = |b: &TargetBudget| {
        let mut parts: Vec<String> = b
            .held
            .iter()
            .map(|h| format!("{} {}", h.state, signed(h.error)))
            .collect();
        parts.extend(
            b.compensated
                .iter()
                .map(|h| format!("{} ±{}", h.state, format_sig(h.error.abs() / ARCSEC, 3))),
        );
        if parts.is_empty() {
            "—".to_owned()
        } else {
            parts.join(", ")
        }
    };
    for scheme in &schemes {
        for m in &s.models {
            let (Some(p), Some(g)) = (
                find(budgets, m, &r0.name, scheme, NamedTarget::PlatformAzimuth),
                find(budgets, m, &r0.name, scheme, NamedTarget::GyroAzimuth),
            ) else {
                continue;
            };
            t.push_row([
                (*scheme).to_owned(),
                m.clone(),
                arcsec(p.bound),
                held_text(p),
                arcsec(p.rms),
                arcsec(g.bound),
                held_text(g),
                arcsec(g.rms),
            ])?;
        }
    }
    let _ = writeln!(
        md,
        "At reading {}: each scheme's 1σ bound on the platform azimuth φy and on the gyro-axes \
         azimuth φy + Δox (the azimuth of the X-gyro input axis), the error each state it does \
         not estimate adds (a state held at a fixed value: its deterministic consider error, \
         signed, estimate − truth, for the file's truth; a state compensated from another \
         scheme: ± its 1σ), and the RMS these predict, √(bound² + Σ(compensated)² + \
         (Σ held)²). Where the target contains the held state itself, its own offset enters: \
         holding Δox at 0 while it is 1′ puts −60″ into φy + Δox directly. The bound alone is \
         the earlier table's number; the held states' error is what a single run shows on top \
         of it.\n\n{}\n",
        r0.name,
        t.to_markdown()
    );
    // Where a held state's error exceeds the bound.
    for b in budgets
        .iter()
        .filter(|b| b.reading == r0.name && b.target == NamedTarget::PlatformAzimuth.name())
    {
        for h in b.held.iter().filter(|h| h.error.abs() > b.bound) {
            let g = find(
                budgets,
                &b.model,
                &b.reading,
                &b.scheme,
                NamedTarget::GyroAzimuth,
            );
            let _ = writeln!(
                md,
                "- Under {}, scheme {}'s φy bound {}″ hides a consider error of {}″ from {} \
                 held {}″ off its truth ({} bounds); its φy + Δox error from the same state is \
                 {}″ against a bound of {}″.",
                b.model,
                b.scheme,
                arcsec(b.bound),
                signed(h.error),
                h.state,
                format_sig(h.offset / ARCSEC, 3),
                format_sig(h.error.abs() / b.bound, 3),
                g.and_then(|g| g.held.iter().find(|x| x.state == h.state))
                    .map_or("—".to_owned(), |x| signed(x.error)),
                g.map_or("—".to_owned(), |g| arcsec(g.bound)),
            );
        }
    }
    md.push('\n');
    c.tables.push((
        format!("{}: both azimuths at reading {}", s.title, r0.name),
        t,
    ));

    // The gyro-axes azimuth under every reading.
    let mut header = vec!["Result".to_owned(), "Model".to_owned()];
    header.extend(s.readings.iter().map(|r| r.name.clone()));
    let mut align = vec![Align::Left, Align::Left];
    align.extend(s.readings.iter().map(|_| Align::Right));
    let mut g = Table::new(header).with_align(&align);
    for scheme in &schemes {
        for m in &s.models {
            let mut row = vec![format!("φy + Δox bound (″), {scheme}"), m.clone()];
            for r in &s.readings {
                row.push(
                    find(budgets, m, &r.name, scheme, NamedTarget::GyroAzimuth)
                        .map_or_else(|| "—".to_owned(), |b| arcsec(b.bound)),
                );
            }
            g.push_row(row)?;
        }
    }
    let _ = writeln!(
        md,
        "### The gyro-axes azimuth under every reading\n\nThe 1σ bound on φy + Δox at the end \
         (model and reading as in the φy table above). Under the consistent models φy alone \
         is held up by the priors of the relabelling direction (section \"What limits φy\"), \
         so the φy table cannot show what the noise does; this one can.\n\n{}\n",
        g.to_markdown()
    );
    // Bias instability against white noise of the same density, for the first scheme.
    if let Some(first) = schemes.first() {
        for r in s.readings.iter().filter(|r| r.bias_instability.is_some()) {
            let Some(w) = s
                .readings
                .iter()
                .find(|w| w.bias_instability.is_none() && w.arw_deg_rt_h == r.arw_deg_rt_h)
            else {
                continue;
            };
            let parts: Vec<String> = s
                .models
                .iter()
                .filter_map(|m| {
                    let a = find(budgets, m, &w.name, first, NamedTarget::GyroAzimuth)?;
                    let b = find(budgets, m, &r.name, first, NamedTarget::GyroAzimuth)?;
                    Some(format!(
                        "{m} ({}) {}″ → {}″ (×{})",
                        b.filter_model,
                        arcsec(a.bound),
                        arcsec(b.bound),
                        format_sig(b.bound / a.bound, 3)
                    ))
                })
                .collect();
            if !parts.is_empty() {
                let _ = writeln!(
                    md,
                    "- Reading {} against {} (the same white density): the φy + Δox bound of \
                     scheme {first}: {}.",
                    r.name,
                    w.name,
                    parts.join("; ")
                );
            }
        }
        md.push('\n');
    }
    c.tables.push((
        format!(
            "{}: the gyro-axes azimuth φy + Δox under every reading",
            s.title
        ),
        g,
    ));
    Ok(())
}

/// "The bound against the angle random walk".
///
/// # Errors
/// A table whose row does not fit its header.
pub fn arw_section(
    s: &ConclusionsScenario,
    curves: &[ArwCurve],
    md: &mut String,
    c: &mut Contribution,
) -> anyhow::Result<()> {
    let Some(first) = curves.first() else {
        return Ok(());
    };
    let mut header = vec!["N (°/√h)".to_owned()];
    let mut align = vec![Align::Right];
    for cv in curves {
        for (t, _) in &cv.bounds {
            header.push(format!("{} {} (″)", cv.model, symbol(t)));
            align.push(Align::Right);
        }
    }
    let mut t = Table::new(header).with_align(&align);
    for (k, n) in first.arw_deg_rt_h.iter().enumerate() {
        let mut row = vec![format_sig(*n, 3)];
        for cv in curves {
            for (_, v) in &cv.bounds {
                row.push(v.get(k).map_or("—".to_owned(), |x| arcsec(*x)));
            }
        }
        t.push_row(row)?;
    }
    let reading = s
        .readings
        .iter()
        .find(|r| r.bias_instability.is_none())
        .map_or("", |r| r.name.as_str());
    let _ = writeln!(
        md,
        "## The bound against the angle random walk\n\nThe white density of readings (b)-(d), \
         N = 0.002 °/√h, is an assumption, not a property of the paper's gyros: 0.001-0.003 \
         °/√h is the angle random walk of navigation-grade ring-laser and fibre-optic gyros. \
         The paper's platform carries floated gyros, whose data sheets state a drift (°/h) \
         rather than an angle random walk, and it gives no density of its own beyond the one \
         its Table 3 implies (reading (a)). So the full-state scheme's bound (scheme {}, white \
         noise, otherwise reading {reading}'s set-up) is shown against N, for the platform \
         azimuth φy and the gyro-axes azimuth φy + Δox: the information scales as 1/N², the \
         priors stay.\n\n{}\n",
        first.scheme,
        t.to_markdown()
    );
    c.tables.push((
        format!(
            "{}: the full-state bound against the angle random walk",
            s.title
        ),
        t,
    ));
    c.assumptions.push(Assumption {
        what: "navigation-grade angle random walk (readings (b)-(d))".to_owned(),
        value: "0.002 °/√h: a ring-laser/fibre-optic gyro figure, assumed for the paper's \
                floated gyros; the bound is shown against N"
            .to_owned(),
        source: "analysis file".to_owned(),
    });
    Ok(())
}

/// "Sensitivity is not calibration": each coefficient's rank by C beside its σ(T)/σ₀.
///
/// # Errors
/// A table whose row does not fit its header.
pub fn calibration_section(cal: &[Calibration], md: &mut String) -> anyhow::Result<()> {
    let Some(first) = cal.first() else {
        return Ok(());
    };
    let mut header = vec!["Coefficient".to_owned()];
    let mut align = vec![Align::Left];
    for m in cal {
        header.push(format!("{}: rank by C", m.model));
        header.push(format!("{}: σ(T)/σ₀", m.model));
        header.push(format!("{}: variance reduction", m.model));
        align.extend([Align::Right, Align::Right, Align::Right]);
    }
    let mut t = Table::new(header).with_align(&align);
    let mut order: Vec<&CoefficientCalibration> = first.coefficients.iter().collect();
    order.sort_by_key(|x| x.sensitivity_rank.unwrap_or(usize::MAX));
    for co in order {
        let mut row = vec![co.symbol.to_owned()];
        for m in cal {
            match m.coefficients.iter().find(|x| x.state == co.state) {
                Some(x) => {
                    row.push(x.sensitivity_rank.map_or("—".to_owned(), |r| r.to_string()));
                    row.push(format_sig(x.sigma_ratio, 3));
                    row.push(format_sig(x.variance_reduction, 3));
                }
                None => row.extend(["—".to_owned(), "—".to_owned(), "—".to_owned()]),
            }
        }
        t.push_row(row)?;
    }
    let _ = writeln!(
        md,
        "## Sensitivity is not calibration\n\nThe sensitivity ranking (Figs. 2-6) says how \
         strongly a coefficient moves the currents; whether the data then determine it depends \
         on whether other states move them the same way. Beside each coefficient's rank by C \
         (under that model), its 1σ at the end of scheme {} over its prior 1σ, and its variance \
         reduction 1 − P(T)/P⁻(T) (Fisher bound, reading {}, the filter file's priors).\n\n{}\n",
        first.scheme,
        first.reading,
        t.to_markdown()
    );
    for m in cal {
        let poor: Vec<String> = m
            .coefficients
            .iter()
            .filter(|x| x.sensitivity_rank.is_some_and(|r| r <= 5) && x.sigma_ratio > 0.5)
            .map(|x| {
                format!(
                    "{} (rank {} by C) ends at {} × its prior",
                    x.symbol,
                    x.sensitivity_rank.unwrap_or(0),
                    format_sig(x.sigma_ratio, 2)
                )
            })
            .collect();
        if poor.is_empty() {
            let _ = writeln!(
                md,
                "- Under {}, every coefficient of the top five by C ends below half its prior \
                 1σ.",
                m.model
            );
        } else {
            let _ = writeln!(
                md,
                "- Under {}, high sensitivity does not mean well calibrated: {}.",
                m.model,
                poor.join("; ")
            );
        }
    }
    md.push('\n');
    Ok(())
}

fn params_text(p: &ProfileScore) -> String {
    if p.parameters.is_empty() {
        return format!("{} s", format_sig(p.alignment_time_s, 4));
    }
    let mut parts: Vec<String> = p
        .parameters
        .iter()
        .map(|(n, v)| {
            // The sweep's SI parameters in the field's units.
            if n.contains("rate") {
                format!("{n} = {} °/s", format_sig(v / DEG, 4))
            } else if n.contains("acceleration") {
                format!("{n} = {} °/s²", format_sig(v / DEG, 4))
            } else if n == "swing" || n == "phase" {
                format!("{n} = {} °", format_sig(v / DEG, 4))
            } else {
                format!("{n} = {}", format_sig(*v, 4))
            }
        })
        .collect();
    parts.push(format!("T = {} s", format_sig(p.alignment_time_s, 4)));
    parts.join(", ")
}

/// A bound with its prior-limit mark.
fn bound_text(x: &TargetScore) -> String {
    if x.prior_limited() {
        format!("{}″ (prior-limited)", arcsec(x.bound))
    } else if !x.readings_agree() {
        format!("{}″ (weakly determined)", arcsec(x.bound))
    } else {
        format!("{}″", arcsec(x.bound))
    }
}

/// The spread (worst best over best best) of one target's family bests under one model, and
/// whether any of them is prior-limited.
#[must_use]
pub fn spread(bests: &[FamilyBest], model: &str, t: NamedTarget) -> Option<(f64, bool)> {
    let v: Vec<&TargetScore> = bests
        .iter()
        .filter(|b| b.model == model)
        .filter_map(|b| b.best.iter().find(|(n, _)| *n == t.name()))
        .filter_map(|(_, p)| p.bounds.iter().find(|x| x.target == t.name()))
        .collect();
    let lo = v.iter().map(|x| x.bound).fold(f64::INFINITY, f64::min);
    let hi = v.iter().map(|x| x.bound).fold(0.0f64, f64::max);
    (lo > 0.0 && lo.is_finite()).then(|| (hi / lo, v.iter().any(|x| x.prior_limited())))
}

/// Whether the cruder reading (every prior ×[`PRIOR_INFLATION`]) labels the shown bounds as
/// the test does, for the page.
fn agreement_text(bests: &[FamilyBest], references: &[ProfileScore]) -> String {
    let shown: Vec<&TargetScore> = bests
        .iter()
        .flat_map(|b| b.best.iter().flat_map(|(_, p)| p.bounds.iter()))
        .chain(references.iter().flat_map(|r| r.bounds.iter()))
        .collect();
    let differ = shown.iter().filter(|x| !x.readings_agree()).count();
    // The bounds the test calls estimable and the priors still hold: by model and profile.
    let mut weak: Vec<String> = bests
        .iter()
        .flat_map(|b| {
            b.best
                .iter()
                .map(move |(_, p)| (b.model.as_str(), b.family.as_str(), p))
        })
        .chain(
            references
                .iter()
                .map(|r| (r.model.as_str(), r.family.as_str(), r)),
        )
        .flat_map(|(m, f, p)| {
            p.bounds
                .iter()
                .filter(|x| x.estimable && !x.readings_agree())
                .map(move |x| format!("{m} {f} ({})", target_symbol(x.target)))
        })
        .collect();
    weak.dedup();
    format!(
        " As a check, a second reading of the same question — multiplying every prior 1σ by \
         {} and calling a bound prior-limited when it grows more than ×{} — {} of the {} \
         bounds shown.{}",
        PRIOR_INFLATION,
        PRIOR_LIMITED_GROWTH,
        if differ == 0 {
            "labels the same way every one".to_owned()
        } else {
            format!("labels {differ} otherwise")
        },
        shown.len(),
        if weak.is_empty() {
            String::new()
        } else {
            format!(
                " Where the test says estimable and the priors still hold the bound, it is \
                 marked weakly determined: no component along the null space, but only \
                 directions the run observes so weakly that the bound grows with the priors \
                 ({}).",
                weak.join("; ")
            )
        }
    )
}

/// The symbol of a named target for the page.
fn target_symbol(name: &str) -> &'static str {
    if name == NamedTarget::GyroAzimuth.name() {
        "φy + Δox"
    } else {
        "φy"
    }
}

/// "Which profile is best for which azimuth".
///
/// # Errors
/// A table whose row does not fit its header.
pub fn profile_section(
    s: &ConclusionsScenario,
    bests: &[FamilyBest],
    references: &[ProfileScore],
    md: &mut String,
    c: &mut Contribution,
) -> anyhow::Result<()> {
    if bests.is_empty() {
        return Ok(());
    }
    let _ = writeln!(md, "## Which profile is best for which azimuth\n");
    let mut t = Table::new([
        "Model",
        "Family / case",
        "Best for φy: profile",
        "its φy",
        "its φy + Δox",
        "Best for φy + Δox: profile",
        "its φy",
        "its φy + Δox",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
    ]);
    let cell = |p: &ProfileScore, tg: NamedTarget| {
        p.bounds
            .iter()
            .find(|x| x.target == tg.name())
            .map_or("—".to_owned(), bound_text)
    };
    for m in &s.models {
        for b in bests.iter().filter(|b| &b.model == m) {
            let get = |tg: NamedTarget| b.best.iter().find(|(n, _)| *n == tg.name()).map(|x| &x.1);
            let (Some(p), Some(g)) = (
                get(NamedTarget::PlatformAzimuth),
                get(NamedTarget::GyroAzimuth),
            ) else {
                t.push_row([
                    m.clone(),
                    b.family.clone(),
                    "no feasible profile".to_owned(),
                    "—".to_owned(),
                    "—".to_owned(),
                    "—".to_owned(),
                    "—".to_owned(),
                    "—".to_owned(),
                ])?;
                continue;
            };
            t.push_row([
                m.clone(),
                b.family.clone(),
                params_text(p),
                cell(p, NamedTarget::PlatformAzimuth),
                cell(p, NamedTarget::GyroAzimuth),
                params_text(g),
                cell(g, NamedTarget::PlatformAzimuth),
                cell(g, NamedTarget::GyroAzimuth),
            ])?;
        }
        for r in references.iter().filter(|r| &r.model == m) {
            t.push_row([
                m.clone(),
                format!("{} (reference)", r.family),
                params_text(r),
                cell(r, NamedTarget::PlatformAzimuth),
                cell(r, NamedTarget::GyroAzimuth),
                "(the same)".to_owned(),
                cell(r, NamedTarget::PlatformAzimuth),
                cell(r, NamedTarget::GyroAzimuth),
            ])?;
        }
    }
    let settings = s
        .sweep
        .first()
        .and_then(|sw| sw.families.first())
        .map(|f| &f.definition.settings);
    let _ = writeln!(
        md,
        "The sweep's question asked for both azimuths. Each family's candidates of the coarse \
         search above (no refinement) are scored by the information bound (1σ at the end, the \
         sweep file's truth, priors and noise{}) of the platform azimuth φy and of the \
         gyro-axes azimuth φy + Δox, and the best member for each target is shown with both \
         of its numbers; the observability file's cases are scored the same way for \
         reference. A bound is marked prior-limited when the target is not estimable along that \
         profile — it has a component along the null space of the run's information (the \
         time-varying system's stacked output sensitivity, the test that refuses a sweep or \
         design of such a target): then no profile of that kind can move it, and it is not a \
         result about the profile.{}\n\n{}\n",
        settings.map_or(String::new(), |st| format!(
            ", {} °/h at {} s",
            format_sig(st.noise_sigma / alignlab_model::units::DEG_PER_H, 3),
            format_sig(st.sample_interval_s, 3)
        )),
        agreement_text(bests, references),
        t.to_markdown()
    );
    for m in &s.models {
        let part = |tg: NamedTarget, sym: &str| {
            spread(bests, m, tg).map(|(r, limited)| {
                format!(
                    "{sym} ×{}{}",
                    format_sig(r, 3),
                    if limited { " (prior-limited)" } else { "" }
                )
            })
        };
        let (Some(a), Some(b)) = (
            part(NamedTarget::PlatformAzimuth, "φy"),
            part(NamedTarget::GyroAzimuth, "φy + Δox"),
        ) else {
            continue;
        };
        // The best and worst of the family bests and references for the gyro-axes azimuth.
        let mut all: Vec<(&str, f64, bool)> = bests
            .iter()
            .filter(|x| &x.model == m)
            .filter_map(|x| {
                let p = x
                    .best
                    .iter()
                    .find(|(n, _)| *n == NamedTarget::GyroAzimuth.name())?;
                let sc =
                    p.1.bounds
                        .iter()
                        .find(|y| y.target == NamedTarget::GyroAzimuth.name())?;
                Some((x.family.as_str(), sc.bound, sc.prior_limited()))
            })
            .chain(references.iter().filter(|r| &r.model == m).filter_map(|r| {
                let sc = r
                    .bounds
                    .iter()
                    .find(|y| y.target == NamedTarget::GyroAzimuth.name())?;
                Some((r.family.as_str(), sc.bound, sc.prior_limited()))
            }))
            .collect();
        all.sort_by(|x, y| x.1.total_cmp(&y.1));
        let (Some(lo), Some(hi)) = (all.first(), all.last()) else {
            continue;
        };
        let _ = writeln!(
            md,
            "- Under {m}, the worst family's best over the best family's best: {a}, {b}. For \
             φy + Δox the best is {} ({}″), the worst of these {} ({}″), ×{}{}.",
            lo.0,
            arcsec(lo.1),
            hi.0,
            arcsec(hi.1),
            format_sig(hi.1 / lo.1, 3),
            if lo.2 || hi.2 {
                " — prior-limited: the gyro-axes azimuth is not determined by the currents \
                 under this model either"
            } else {
                ""
            }
        );
    }
    md.push('\n');
    c.tables.push((
        format!(
            "{}: the best profile of each family for each azimuth",
            s.title
        ),
        t,
    ));
    Ok(())
}

/// "What first order drops (levelled)".
///
/// # Errors
/// A table whose row does not fit its header.
pub fn first_order_section(checks: &[FirstOrderCheck], md: &mut String) -> anyhow::Result<()> {
    if checks.is_empty() {
        return Ok(());
    }
    let _ = writeln!(md, "## What first order drops\n");
    let mut t = Table::new([
        "Model",
        "Reading",
        "Scheme",
        "φy: error from the dropped terms (″)",
        "φy bound (″)",
        "φy + Δox: error from the dropped terms (″)",
        "φy + Δox bound (″)",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for ch in checks {
        let schemes: Vec<&str> = ch.induced.iter().fold(Vec::new(), |mut v, x| {
            if !v.contains(&x.0.as_str()) {
                v.push(x.0.as_str());
            }
            v
        });
        for sc in schemes {
            let get = |tg: NamedTarget| {
                ch.induced
                    .iter()
                    .find(|x| x.0 == sc && x.1 == tg.name())
                    .map(|x| (x.2, x.3))
            };
            let (Some(p), Some(g)) = (
                get(NamedTarget::PlatformAzimuth),
                get(NamedTarget::GyroAzimuth),
            ) else {
                continue;
            };
            t.push_row([
                ch.model.clone(),
                ch.reading.clone(),
                sc.to_owned(),
                signed(p.0),
                arcsec(p.1),
                signed(g.0),
                arcsec(g.1),
            ])?;
        }
    }
    let first = &checks[0];
    let _ = writeln!(
        md,
        "The levelled model (L2-L4) is first order in the error states. Its all-orders \
         counterpart (model crate, `levelled::exact`: the misalignment as a finite rotation, \
         each input axis a unit vector, the scale factors multiplying the whole sensed rate, \
         the servo loop solved exactly) is simulated from the filter file's truth. The \
         largest difference in the currents over the run, against the largest first-order \
         current: ΔIx {} of {} °/h ({}), ΔIz {} of {} °/h ({}); φy(T) differs by {}″. \
         What matters is what that does to the estimate: the table gives the final error each scheme's estimate takes \
         from fitting the first-order model to all-orders data (the model-mismatch consider \
         term, deterministic, estimate − truth), beside its bound.\n\n{}\n",
        format_sig(first.max_dropped[0] / alignlab_model::units::DEG_PER_H, 3),
        format_sig(first.max_retained[0] / alignlab_model::units::DEG_PER_H, 3),
        format_sig(first.ratio[0], 2),
        format_sig(first.max_dropped[1] / alignlab_model::units::DEG_PER_H, 3),
        format_sig(first.max_retained[1] / alignlab_model::units::DEG_PER_H, 3),
        format_sig(first.ratio[1], 2),
        signed(first.final_phi_y_difference),
        t.to_markdown()
    );
    let worst = checks
        .iter()
        .flat_map(|ch| ch.induced.iter().map(move |x| (ch, x)))
        .filter(|(_, x)| x.1 == NamedTarget::GyroAzimuth.name() && x.3 > 0.0)
        .max_by(|a, b| (a.1.2 / a.1.3).abs().total_cmp(&(b.1.2 / b.1.3).abs()));
    if let Some((ch, x)) = worst {
        let _ = writeln!(
            md,
            "- The largest φy + Δox error from the dropped terms relative to its bound: \
             scheme {} at reading {}, {}″ against {}″ (×{} of the bound).\n",
            x.0,
            ch.reading,
            signed(x.2),
            arcsec(x.3),
            format_sig((x.2 / x.3).abs(), 2)
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::rms_interval;

    /// Standard-normal draws (xorshift64* and Box-Muller; enough for a coverage test).
    fn normals(seed: u64, n: usize) -> Vec<f64> {
        let mut x = seed.max(1);
        let mut uniform = move || {
            x ^= x >> 12;
            x ^= x << 25;
            x ^= x >> 27;
            #[allow(clippy::cast_precision_loss)]
            let u = (x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64;
            u.max(f64::MIN_POSITIVE)
        };
        (0..n)
            .map(|_| {
                let (a, b) = (uniform(), uniform());
                (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
            })
            .collect()
    }

    /// The interval of Gaussian errors covers the true RMS about 95 % of the time, and its
    /// half-width is near 1.96/√(2N) relative for zero-mean errors.
    #[test]
    fn rms_interval_covers_and_has_the_gaussian_width() {
        let (n, trials) = (400, 400);
        let mut covered = 0;
        let mut width = 0.0;
        for k in 0..trials {
            let e = normals(1000 + k, n);
            let (_, lo, hi) = rms_interval(&e);
            if lo <= 1.0 && 1.0 <= hi {
                covered += 1;
            }
            width += (hi - lo) / 2.0;
        }
        let coverage = f64::from(covered) / 400.0;
        assert!((0.92..=0.98).contains(&coverage), "coverage {coverage}");
        let expected = 1.959_964 / (2.0 * 400.0f64).sqrt();
        let w = width / 400.0;
        assert!((w / expected - 1.0).abs() < 0.05, "{w} vs {expected}");
    }

    /// Errors of one magnitude have no scatter in their square: the interval is the point.
    #[test]
    fn equal_magnitudes_give_a_point_interval() {
        let (rms, lo, hi) = rms_interval(&[2.0, -2.0, 2.0, -2.0]);
        assert_eq!((rms, lo, hi), (2.0, 2.0, 2.0));
    }
}
