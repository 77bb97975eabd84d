//! Which lens predicts accuracy: rank correlation of each objective with the φy error of a
//! Monte Carlo EKF.
//!
//! On a deterministic subsample of the feasible profiles of a sweep (M profiles evenly
//! spaced through them in order of the sweep's objective, so the subsample spans its range),
//! each profile runs the filter crate's seeded Monte Carlo (EKF of the sweep's model on its
//! state set, truth = the sweep's nominal point, prior mean 0) and gives the RMS of the final φy error
//! over the runs. For each objective, Spearman's rank correlation
//!
//! $$ \rho = \frac{\sum_i (r_i - \bar r)(s_i - \bar s)}
//!    {\sqrt{\sum_i (r_i - \bar r)^2\,\sum_i (s_i - \bar s)^2}} $$
//!
//! of the ranks r of its internal (smaller is better) values and s of the RMS errors (ties
//! get their average rank) says how well it orders the profiles by actual accuracy: +1 is a
//! perfect predictor.

use crate::error::SweepError;
use crate::family::Built;
use crate::objective::{ObjectiveKind, Objectives};
use crate::search::{Evaluation, Progress, SweepResult, evaluate_candidates};
use alignlab_filter::{
    FilterConfig, MonteCarloConfig, Scheme, SchemeFrame, monte_carlo, simulate_truth,
};
use alignlab_model::{GyroNoise, PlatformModel, Site, State, state};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Average ranks (1-based) of `v`; ties share the mean of their positions.
#[must_use]
pub fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let avg = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = avg;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation of `a` and `b` (module docs).
///
/// # Errors
/// [`SweepError::NotEnoughData`] for fewer than 3 pairs or lengths that differ;
/// [`SweepError::InvalidValue`] for a non-finite value or a constant series (ρ undefined).
pub fn spearman(a: &[f64], b: &[f64]) -> Result<f64, SweepError> {
    if a.len() != b.len() || a.len() < 3 {
        return Err(SweepError::NotEnoughData {
            what: "Spearman correlation",
            expected: format!(
                "at least 3 pairs of equal length (got {} and {})",
                a.len(),
                b.len()
            ),
            found: a.len().min(b.len()),
        });
    }
    for v in a.iter().chain(b) {
        crate::error::check_finite("spearman input", *v)?;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    let m = (a.len() as f64 + 1.0) / 2.0;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - m) * (y - m);
        saa += (x - m) * (x - m);
        sbb += (y - m) * (y - m);
    }
    if saa == 0.0 || sbb == 0.0 {
        return Err(SweepError::InvalidValue {
            key: "spearman input".into(),
            expected: "a series that is not constant".into(),
            found: if saa == 0.0 { a[0] } else { b[0] },
        });
    }
    Ok(sab / (saa * sbb).sqrt())
}

/// How the lens study samples and simulates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LensConfig {
    /// Profiles in the subsample (≥ 3).
    pub profiles: usize,
    /// Monte Carlo runs per profile.
    pub runs: usize,
    /// Monte Carlo seed.
    pub seed: u64,
}

impl Default for LensConfig {
    /// 12 profiles, 50 runs, seed 20180104.
    fn default() -> Self {
        Self {
            profiles: 12,
            runs: 50,
            seed: 20_180_104,
        }
    }
}

/// One simulated profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LensProfile {
    /// Candidate index in the sweep.
    pub index: usize,
    /// RMS of the final φy error over the runs, rad.
    pub rms_phi_y: f64,
    /// Its objectives (from the sweep).
    pub objectives: Objectives,
}

/// One objective's rank correlation with the RMS error.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LensCorrelation {
    /// The objective.
    pub objective: ObjectiveKind,
    /// Spearman's ρ of its internal value with the RMS φy error (`None` if not computed for
    /// every profile or undefined).
    pub spearman: Option<f64>,
}

/// The lens comparison.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct LensReport {
    /// Settings.
    pub config: LensConfig,
    /// The simulated profiles, in subsample order.
    pub profiles: Vec<LensProfile>,
    /// One entry per objective of [`ObjectiveKind::ALL`] but `target_bound` (the lens's
    /// Monte Carlo error is φy's; for the target φy its bound is `phi_y_bound`).
    pub correlations: Vec<LensCorrelation>,
}

/// Run the lens comparison on the feasible profiles of `result`.
///
/// # Errors
/// As [`lens_study_with`].
pub fn lens_study(result: &SweepResult, config: &LensConfig) -> Result<LensReport, SweepError> {
    lens_study_with(result, config, None)
}

/// Run the lens comparison on the feasible profiles of `result`: from its evaluations if it
/// kept them, else from its ranking ([`crate::Retention::ranking`]), the picked candidates
/// evaluated again (the evaluation is deterministic, so they are the sweep's own).
/// `progress(done, total)` is called after each profile's Monte Carlo.
///
/// # Errors
/// Fewer than 3 feasible profiles or requested; zero runs; a result that kept neither its
/// evaluations nor its ranking; filter errors.
pub fn lens_study_with(
    result: &SweepResult,
    config: &LensConfig,
    progress: Progress<'_>,
) -> Result<LensReport, SweepError> {
    let def = &result.definition;
    let kind = def.objective;
    // (internal objective, index) of the feasible profiles.
    let mut feasible: Vec<(f64, usize)> = if result.evaluations_kept {
        result
            .evaluations
            .iter()
            .filter(|e| e.internal(kind).is_finite() && e.alignment_time_s.is_some())
            .map(|e| (e.internal(kind), e.index.unwrap_or(0)))
            .collect()
    } else if let Some(r) = &result.ranking {
        r.clone()
    } else {
        return Err(SweepError::NotEnoughData {
            what: "lens study",
            expected: "a sweep result that kept its evaluations or its ranking".into(),
            found: 0,
        });
    };
    if config.profiles < 3 || feasible.len() < 3 {
        return Err(SweepError::NotEnoughData {
            what: "lens study",
            expected: "at least 3 requested and 3 feasible profiles".into(),
            found: config.profiles.min(feasible.len()),
        });
    }
    if config.runs == 0 {
        return Err(SweepError::InvalidCount {
            key: "lens.runs".into(),
            expected: "at least 1 Monte Carlo run".into(),
            found: 0,
        });
    }
    feasible.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let m = config.profiles.min(feasible.len());
    let picked: Vec<usize> = (0..m)
        .map(|i| feasible[i * (feasible.len() - 1) / (m - 1)].1)
        .collect();
    let picks: Vec<Evaluation> = if result.evaluations_kept {
        picked
            .iter()
            .filter_map(|&i| result.evaluations.get(i).cloned())
            .collect()
    } else {
        evaluate_candidates(def, &picked)?
    };
    let s = &def.settings;
    let scheme = Scheme {
        name: "sweep".into(),
        estimated: s.estimated.clone(),
        frame: SchemeFrame::Platform,
        held: Vec::new(),
    };
    let mc = MonteCarloConfig {
        runs: config.runs,
        seed: config.seed,
        randomize_prior: false,
    };
    let site = Site::new(s.latitude)?;
    let phi_y = state::position(s.model.states(), State::PhiY).ok_or_else(|| {
        SweepError::InvalidStateSet {
            key: "settings.model".into(),
            expected: "a model with the azimuth misalignment phi_y".into(),
            found: state::name_list(s.model.states()),
        }
    })?;
    let mut profiles = Vec::with_capacity(m);
    for (done, e) in picks.iter().enumerate() {
        if let Some(cb) = progress {
            cb(done, m);
        }
        let p: Vec<f64> = e.parameters.iter().map(|v| v.value).collect();
        let Built::Profile { profile, .. } = def.family.build(&p)? else {
            continue;
        };
        let t = e.alignment_time_s.unwrap_or(0.0);
        let scenario = FilterConfig {
            duration: t,
            sample_interval: s.sample_interval_s,
            noise: GyroNoise::from_sigma_at_interval(s.noise_sigma, s.sample_interval_s)?,
            truth: s.nominal.clone(),
            prior_sigma: s.prior_sigma.clone(),
            filter_substeps: s.substeps,
            ..FilterConfig::for_model(PlatformModel::new(site, profile).with_kind(s.model))
        }
        .build()?;
        let truth = simulate_truth(&scenario)?;
        let out = monte_carlo(&scenario, std::slice::from_ref(&scheme), &truth, &mc)?;
        let ms = out.iter().map(|r| r[0].error[phi_y].powi(2)).sum::<f64>() / out.len() as f64;
        profiles.push(LensProfile {
            index: e.index.unwrap_or(0),
            rms_phi_y: ms.sqrt(),
            objectives: e.objectives.clone().unwrap_or_default(),
        });
    }
    if let Some(cb) = progress {
        cb(m, m);
    }
    let rms: Vec<f64> = profiles.iter().map(|p| p.rms_phi_y).collect();
    let correlations = ObjectiveKind::ALL
        .iter()
        .filter(|&&k| k != ObjectiveKind::TargetBound)
        .map(|&k| {
            let v: Option<Vec<f64>> = profiles.iter().map(|p| k.internal(&p.objectives)).collect();
            LensCorrelation {
                objective: k,
                spearman: v.and_then(|v| spearman(&v, &rms).ok()),
            }
        })
        .collect();
    Ok(LensReport {
        config: *config,
        profiles,
        correlations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn spearman_on_known_rankings() {
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert!((spearman(&a, &[2.0, 4.0, 6.0, 8.0, 10.0]).unwrap() - 1.0).abs() < 1e-15);
        assert!((spearman(&a, &[5.0, 4.0, 3.0, 2.0, 1.0]).unwrap() + 1.0).abs() < 1e-15);
        // Ties: ranks (1, 2.5, 2.5, 4) against (1, 2, 3, 4): ρ = 4.5 / √(4.5 · 5).
        let r = spearman(&[1.0, 2.0, 2.0, 3.0], &[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert!((r - 4.5 / (4.5f64 * 5.0).sqrt()).abs() < 1e-15);
        // 1 − 6Σd²/(n(n²−1)) for distinct ranks: d = (0, 0, 1, −1, 0) → 1 − 12/120 = 0.9.
        let r = spearman(&a, &[1.0, 2.0, 4.0, 3.0, 5.0]).unwrap();
        assert!((r - 0.9).abs() < 1e-15);
        assert!(spearman(&a[..2], &a[..2]).is_err());
        assert!(spearman(&a, &[1.0; 5]).is_err());
        assert!(spearman(&a, &[1.0, 2.0, f64::NAN, 3.0, 4.0]).is_err());
    }

    proptest! {
        /// ρ is in [−1, 1], invariant under increasing transforms and flips sign under
        /// decreasing ones.
        #[test]
        fn spearman_invariants(v in proptest::collection::vec((-1e3f64..1e3, -1e3f64..1e3), 3..40)) {
            let (a, b): (Vec<f64>, Vec<f64>) = v.into_iter().unzip();
            if let Ok(r) = spearman(&a, &b) {
                prop_assert!((-1.0 - 1e-12..=1.0 + 1e-12).contains(&r));
                let a3: Vec<f64> = a.iter().map(|x| x.powi(3) + 2.0 * x).collect();
                prop_assert!((spearman(&a3, &b).unwrap() - r).abs() < 1e-12);
                let neg: Vec<f64> = a.iter().map(|x| -x).collect();
                prop_assert!((spearman(&neg, &b).unwrap() + r).abs() < 1e-12);
            }
        }
    }
}
