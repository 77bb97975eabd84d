//! What limits the bound of one state: the nuisance states it is correlated with.
//!
//! From the information $G$ of all the model's states along one profile
//! ([`InformationAnalysis`]) and the prior, the full-state bound at the final time is
//! $P_N = \Psi_N J^{-1}\Psi_N^T$. For a target state t (the azimuth φy) this module reports
//!
//! - the correlation coefficient of its final error with each other state's,
//!   $\rho_{ti} = (P_N)_{ti} / \sqrt{(P_N)_{tt}(P_N)_{ii}}$: a nuisance state whose error
//!   moves with the target's costs the target accuracy unless it is known;
//! - the bound of t when a set K of states is known exactly (removed from the estimated set,
//!   held at its true value, so no consider bias): how much of the target's σ is owed to
//!   not knowing K;
//! - the bound when the prior σ of a set of states is multiplied by a factor: how much the
//!   prior of those states, rather than the data, sets the target's σ;
//! - each state's posterior σ at $t_N$ over its prior σ propagated to $t_N$
//!   ($\sqrt{1 - r_i}$ with $r_i$ the variance reduction): 1 for a state the data do not
//!   calibrate at all, and its σ with and without the inflated priors: a state whose σ grows
//!   with another state's prior is known only through that prior, not calibrated by the data.

use crate::error::FilterError;
use crate::information::InformationAnalysis;
use alignlab_model::{State, StateSet};
use schemars::JsonSchema;
use serde::Serialize;

/// The target's bound with a set of states known exactly.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct KnownBound {
    /// The states taken as known.
    pub known: Vec<State>,
    /// The target's final 1σ bound with them known (SI).
    pub bound: f64,
}

/// The target's bound with the prior of some states inflated.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct InflatedBound {
    /// The states whose prior σ is multiplied.
    pub states: Vec<State>,
    /// The factor on their prior σ.
    pub factor: f64,
    /// The target's final 1σ bound (SI).
    pub bound: f64,
    /// Every state's final 1σ with the inflated priors, model order (SI).
    pub sigma: Vec<(State, f64)>,
}

/// The nuisance study of one profile (all values SI).
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct NuisanceStudy {
    /// The target state.
    pub target: State,
    /// Its final 1σ bound with every state estimated.
    pub bound: f64,
    /// ρ of the target's final error with each other state's, model order.
    pub correlation: Vec<(State, f64)>,
    /// Posterior σ over prior σ at the final time of every state, model order.
    pub posterior_over_prior: Vec<(State, f64)>,
    /// Every state's final 1σ bound, model order (SI).
    pub sigma: Vec<(State, f64)>,
    /// The bound with each listed set known.
    pub known: Vec<KnownBound>,
    /// The bound with the listed priors inflated (when asked).
    pub inflated: Option<InflatedBound>,
}

/// The study of `target` on `info` with diagonal prior σ `prior_sigma` (one per state of the
/// model): correlations, calibration, the bound with each set of `known` states known, and
/// with the prior σ of `inflate` multiplied by `factor` (skipped when `inflate` is empty).
///
/// # Errors
/// [`FilterError::MissingState`] for a state the model does not carry;
/// [`FilterError::InvalidValue`] for a non-finite or non-positive factor; the bound's errors.
pub fn nuisance_study(
    info: &InformationAnalysis,
    prior_sigma: &[f64],
    target: State,
    known: &[Vec<State>],
    inflate: &[State],
    factor: f64,
) -> Result<NuisanceStudy, FilterError> {
    let states = info.states;
    let position = |s: State| {
        alignlab_model::state::position(states, s).ok_or_else(|| FilterError::MissingState {
            key: "the nuisance study",
            expected: s.name(),
            found: alignlab_model::state::name_list(states),
        })
    };
    let t = position(target)?;
    let all = StateSet::all(states);
    let full = info.bound(all, prior_sigma)?;
    let p = &full.final_covariance;
    let sd = |i: usize| p[(i, i)].sqrt();
    let correlation = states
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != t)
        .map(|(i, &s)| (s, p[(t, i)] / (sd(t) * sd(i))))
        .collect();
    let reduction = info.variance_reduction(&full);
    let posterior_over_prior = states
        .iter()
        .zip(&reduction)
        .map(|(&s, r)| (s, (1.0 - r).max(0.0).sqrt()))
        .collect();
    let sigma_all = states
        .iter()
        .enumerate()
        .map(|(i, &s)| (s, sd(i)))
        .collect();
    let target_in = |set: StateSet, sigma: &[f64]| -> Result<f64, FilterError> {
        let b = info.bound(set, sigma)?;
        let k = set.iter().position(|s| s == target).unwrap_or(0);
        Ok(b.final_covariance[(k, k)].sqrt())
    };
    let mut known_bounds = Vec::with_capacity(known.len());
    for k in known {
        for &s in k {
            position(s)?;
        }
        let kept: Vec<State> = states.iter().copied().filter(|s| !k.contains(s)).collect();
        let set = StateSet::from_states(states, &kept).map_err(FilterError::Model)?;
        if !set.contains(target) {
            return Err(FilterError::InvalidValue {
                key: format!("known.{}", target.name()),
                expected: "a known set without the target state",
                found: f64::NAN,
            });
        }
        known_bounds.push(KnownBound {
            known: k.clone(),
            bound: target_in(set, prior_sigma)?,
        });
    }
    let inflated = if inflate.is_empty() {
        None
    } else {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(FilterError::InvalidValue {
                key: "inflate_factor".into(),
                expected: "a finite factor > 0",
                found: factor,
            });
        }
        let mut sigma = prior_sigma.to_vec();
        for &s in inflate {
            sigma[position(s)?] *= factor;
        }
        let b = info.bound(all, &sigma)?;
        let fs = b.final_sigma();
        Some(InflatedBound {
            states: inflate.to_vec(),
            factor,
            bound: fs[t],
            sigma: states.iter().copied().zip(fs).collect(),
        })
    };
    Ok(NuisanceStudy {
        target,
        bound: sd(t),
        correlation,
        posterior_over_prior,
        sigma: sigma_all,
        known: known_bounds,
        inflated,
    })
}
