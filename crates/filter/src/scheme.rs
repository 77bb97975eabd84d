//! Filter schemes as data: which states are estimated, in which frame, and what the others
//! are held at.
//!
//! | scheme | states (printed model) | frame | held |
//! |---|---|---|---|
//! | II | all 15 | platform p | — |
//! | III | 12 | gyro axes p' ([`crate::frame`]) | Δsx', Δox', Δoz' = 0 (zero by construction) |
//! | IV | 12 | platform p | Δsx, Δoz ← scheme II's estimates on the same data; Δox = 0 (true 1′) |
//! | V | 13 | platform p | Δsy = Δoy = 0 (true 1′ each) |
//!
//! The paper's schemes are defined for any model that carries the printed states: II
//! estimates every state of the model, III-V every state but the ones they leave out.
//!
//! Schemes run in order on the same measurements; a scheme may take held values from the
//! final estimates of an earlier one ([`HeldValue::FromScheme`]).

use crate::ekf::{EkfConfig, EkfRun, run_ekf};
use crate::error::FilterError;
use crate::frame::{FrameStates, VirtualFrame};
use crate::scenario::FilterSetup;
use crate::truth::Measurements;
use alignlab_model::{State, StateSet};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// The frame a scheme's filter runs in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SchemeFrame {
    /// The physical platform frame p.
    #[default]
    Platform,
    /// The virtual frame on the gyro input axes (scheme III), built from the true
    /// installation angles.
    GyroAxes,
}

/// What a state outside the estimated set is held at.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum HeldValue {
    /// Exactly zero.
    Zero,
    /// The scenario's prior mean.
    PriorMean,
    /// A stated value (SI).
    Value(f64),
    /// The final estimate of an earlier scheme on the same data (compensation).
    FromScheme(String),
}

/// One held state and its value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct HeldState {
    /// The state.
    pub state: State,
    /// Its value.
    pub value: HeldValue,
}

/// A filter scheme.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Scheme {
    /// Name (`II`, `III`, ...), unique in a list.
    pub name: String,
    /// The estimated states (any order; kept in the model's order).
    pub estimated: Vec<State>,
    /// The frame the filter runs in.
    #[serde(default)]
    pub frame: SchemeFrame,
    /// Values of states outside `estimated`; unlisted ones are held at zero.
    #[serde(default)]
    pub held: Vec<HeldState>,
}

impl Scheme {
    /// Scheme II: every state of the model whose states are `states` (the printed model's 15).
    #[must_use]
    pub fn ii(states: &[State]) -> Self {
        Self {
            name: "II".into(),
            estimated: states.to_vec(),
            frame: SchemeFrame::Platform,
            held: Vec::new(),
        }
    }

    /// Scheme III: 12 states in the gyro-axes frame (Δsx', Δox', Δoz' vanish there).
    #[must_use]
    pub fn iii(states: &[State]) -> Self {
        let gone = [State::DSx, State::DOx, State::DOz];
        Self {
            name: "III".into(),
            estimated: without(states, &gone),
            frame: SchemeFrame::GyroAxes,
            held: gone
                .iter()
                .map(|&state| HeldState {
                    state,
                    value: HeldValue::Zero,
                })
                .collect(),
        }
    }

    /// Scheme IV: 12 states; Δsx and Δoz compensated with scheme II's estimates, Δox left out
    /// (assumed 0).
    #[must_use]
    pub fn iv(states: &[State]) -> Self {
        Self {
            name: "IV".into(),
            estimated: without(states, &[State::DSx, State::DOx, State::DOz]),
            frame: SchemeFrame::Platform,
            held: vec![
                HeldState {
                    state: State::DSx,
                    value: HeldValue::FromScheme("II".into()),
                },
                HeldState {
                    state: State::DOz,
                    value: HeldValue::FromScheme("II".into()),
                },
                HeldState {
                    state: State::DOx,
                    value: HeldValue::Zero,
                },
            ],
        }
    }

    /// Scheme V: 13 states; Δsy and Δoy left out (assumed 0).
    #[must_use]
    pub fn v(states: &[State]) -> Self {
        let gone = [State::DSy, State::DOy];
        Self {
            name: "V".into(),
            estimated: without(states, &gone),
            frame: SchemeFrame::Platform,
            held: gone
                .iter()
                .map(|&state| HeldState {
                    state,
                    value: HeldValue::Zero,
                })
                .collect(),
        }
    }

    /// The paper's schemes II-V for the model whose states are `states`, in the order they
    /// must run.
    #[must_use]
    pub fn paper(states: &[State]) -> Vec<Self> {
        vec![
            Self::ii(states),
            Self::iii(states),
            Self::iv(states),
            Self::v(states),
        ]
    }

    /// The estimated subset of the model's `states`.
    ///
    /// # Errors
    /// [`FilterError::InvalidScheme`] for an empty or repeated list, or a state the model does
    /// not carry.
    pub fn state_set(&self, states: &'static [State]) -> Result<StateSet, FilterError> {
        StateSet::from_states(states, &self.estimated).map_err(|e| FilterError::InvalidScheme {
            scheme: self.name.clone(),
            reason: e.to_string(),
        })
    }

    /// The held value of `state` (zero when unlisted).
    #[must_use]
    pub fn held_value(&self, state: State) -> HeldValue {
        self.held
            .iter()
            .find(|h| h.state == state)
            .map_or(HeldValue::Zero, |h| h.value.clone())
    }

    /// The frame transformation from p to this scheme's frame, for the physical state `truth`
    /// (of the model `at` was built for).
    ///
    /// # Panics
    /// If `truth` is shorter than the model's state vector.
    #[must_use]
    pub fn frame_of(&self, at: &FrameStates, truth: &[f64]) -> VirtualFrame {
        match self.frame {
            SchemeFrame::Platform => VirtualFrame::identity(),
            SchemeFrame::GyroAxes => VirtualFrame::gyro_axes(at, truth),
        }
    }
}

fn without(states: &[State], gone: &[State]) -> Vec<State> {
    states
        .iter()
        .copied()
        .filter(|s| !gone.contains(s))
        .collect()
}

/// Check a list of schemes for the model whose states are `states`: unique names, valid
/// subsets, held values only for states of the model outside the subset, finite values, and
/// every [`HeldValue::FromScheme`] naming an earlier scheme.
///
/// # Errors
/// [`FilterError::InvalidScheme`] or [`FilterError::MissingEarlierRun`].
pub fn validate_schemes(states: &'static [State], schemes: &[Scheme]) -> Result<(), FilterError> {
    if schemes.is_empty() {
        return Err(FilterError::InvalidCount {
            key: "schemes",
            expected: "at least one scheme",
            found: 0,
        });
    }
    for (i, s) in schemes.iter().enumerate() {
        let set = s.state_set(states)?;
        if schemes[..i].iter().any(|e| e.name == s.name) {
            return Err(FilterError::InvalidScheme {
                scheme: s.name.clone(),
                reason: "the name is used twice".into(),
            });
        }
        for h in &s.held {
            if alignlab_model::state::position(states, h.state).is_none() {
                return Err(FilterError::InvalidScheme {
                    scheme: s.name.clone(),
                    reason: format!(
                        "`{}` is held but is not a state of the model",
                        h.state.name()
                    ),
                });
            }
            if set.contains(h.state) {
                return Err(FilterError::InvalidScheme {
                    scheme: s.name.clone(),
                    reason: format!("`{}` is both estimated and held", h.state.name()),
                });
            }
            match &h.value {
                HeldValue::Value(v) if !v.is_finite() => {
                    return Err(FilterError::InvalidValue {
                        key: format!("{}.held.{}", s.name, h.state.name()),
                        expected: "a finite value",
                        found: *v,
                    });
                }
                HeldValue::FromScheme(name) => {
                    let earlier = schemes[..i].iter().find(|e| &e.name == name);
                    match earlier {
                        None => {
                            return Err(FilterError::MissingEarlierRun {
                                scheme: s.name.clone(),
                                needs: name.clone(),
                            });
                        }
                        Some(e) => {
                            if !e.state_set(states)?.contains(h.state) || e.frame != s.frame {
                                return Err(FilterError::InvalidScheme {
                                    scheme: s.name.clone(),
                                    reason: format!(
                                        "scheme `{name}` does not estimate `{}` in the same frame",
                                        h.state.name()
                                    ),
                                });
                            }
                        }
                    }
                }
                _ => {}
            }
        }
    }
    Ok(())
}

/// One scheme's filter run on one data set.
#[derive(Clone, Debug, PartialEq)]
pub struct SchemeRun {
    /// The scheme's name.
    pub name: String,
    /// The filter's outcome (in the scheme's frame).
    pub ekf: EkfRun,
    /// The true initial state in the scheme's frame (model order).
    pub truth_initial: Vec<f64>,
    /// The true final state in the scheme's frame (model order).
    pub truth_final: Vec<f64>,
    /// The frame transformation used.
    pub frame: VirtualFrame,
}

impl SchemeRun {
    /// Final estimation error (estimate − truth) of every state (0 for held ones; model order).
    #[must_use]
    pub fn final_error(&self) -> Vec<f64> {
        (0..self.ekf.estimate.len())
            .map(|i| {
                if self.ekf.estimated.contains_position(i) {
                    self.ekf.estimate[i] - self.truth_final[i]
                } else {
                    0.0
                }
            })
            .collect()
    }
}

/// Run `schemes` in order on the same `measurements`.
///
/// `prior_offset`, when given, is added (per state, times the prior σ) to the true initial
/// state in each scheme's frame to form the prior mean: a prior drawn from its own
/// distribution, for consistency (NEES) checks. Without it the scenario's prior mean is used.
/// `truth_initial` and `truth_final` are the physical true states at t = 0 and t_N. Every
/// per-state list holds one value per state of the scenario's model, in its order.
///
/// # Errors
/// [`FilterError::WrongLength`] for a list that does not fit the model;
/// [`FilterError::MissingState`] for a gyro-axes scheme on a model without the frame's
/// states; scheme validation errors and EKF errors.
pub fn run_schemes(
    scenario: &FilterSetup,
    schemes: &[Scheme],
    measurements: &Measurements,
    truth_initial: &[f64],
    truth_final: &[f64],
    prior_offset: Option<&[f64]>,
    record: bool,
) -> Result<Vec<SchemeRun>, FilterError> {
    let states = scenario.model.states();
    scenario.check_sizes()?;
    crate::scenario::check_length("truth_initial", truth_initial, states)?;
    crate::scenario::check_length("truth_final", truth_final, states)?;
    if let Some(w) = prior_offset {
        crate::scenario::check_length("prior_offset", w, states)?;
    }
    validate_schemes(states, schemes)?;
    let at = FrameStates::of(states);
    let mut runs: Vec<SchemeRun> = Vec::with_capacity(schemes.len());
    for s in schemes {
        let set = s.state_set(states)?;
        let (frame, t0, t1) = match (s.frame, &at) {
            (SchemeFrame::Platform, Err(_)) => (
                VirtualFrame::identity(),
                truth_initial.to_vec(),
                truth_final.to_vec(),
            ),
            (_, Err(e)) => return Err(e.clone()),
            (_, Ok(at)) => {
                let frame = s.frame_of(at, truth_initial);
                (
                    frame,
                    frame.to_virtual(at, truth_initial),
                    frame.to_virtual(at, truth_final),
                )
            }
        };
        let mut initial = vec![0.0; states.len()];
        for (i, &st) in states.iter().enumerate() {
            initial[i] = if set.contains(st) {
                match prior_offset {
                    Some(w) => t0[i] + w[i] * scenario.prior_sigma[i],
                    None => scenario.prior_mean[i],
                }
            } else {
                match s.held_value(st) {
                    HeldValue::Zero => 0.0,
                    HeldValue::PriorMean => scenario.prior_mean[i],
                    HeldValue::Value(v) => v,
                    HeldValue::FromScheme(name) => {
                        let earlier = runs.iter().find(|r| r.name == name).ok_or_else(|| {
                            FilterError::MissingEarlierRun {
                                scheme: s.name.clone(),
                                needs: name.clone(),
                            }
                        })?;
                        earlier.ekf.estimate[i]
                    }
                }
            };
        }
        let cfg = EkfConfig {
            model: &scenario.model,
            estimated: set,
            initial,
            prior_sigma: scenario.prior_sigma.clone(),
            process_noise_psd: scenario.process_noise_psd.clone(),
            noise_sigma: scenario.noise_sigma(),
            gyro_noise: Some(scenario.noise),
            substeps: scenario.filter_substeps,
        };
        let ekf = run_ekf(&cfg, measurements, record)?;
        runs.push(SchemeRun {
            name: s.name.clone(),
            ekf,
            truth_initial: t0,
            truth_final: t1,
            frame,
        });
    }
    Ok(runs)
}
