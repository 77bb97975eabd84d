//! Shared strategies for the integration tests.
#![allow(dead_code)]

use alignlab_model::units::{ARCMIN, DEG, DEG_PER_H, DEG_PER_S};
use alignlab_model::{ModelKind, PlatformModel, RotationProfile, Site, StateKind};
use proptest::prelude::*;

/// Ramp (scheme II-like) or sinusoidally modulated profiles with positive mean rates.
pub fn profile() -> impl Strategy<Value = RotationProfile> {
    prop_oneof![
        (0.2..2.0f64, -2e-3..1e-2f64).prop_map(|(w0, a)| {
            RotationProfile::ramp(w0 * DEG_PER_S, a * DEG_PER_S).expect("finite")
        }),
        (
            0.5..1.5f64,
            0.0..0.5f64,
            60.0..600.0f64,
            0.0..std::f64::consts::TAU
        )
            .prop_map(|(m, a, p, ph)| {
                RotationProfile::sinusoidal(m * DEG_PER_S, a * DEG_PER_S, p, ph).expect("valid")
            }),
    ]
}

/// A printed model at a random latitude within ±80° on a random profile.
pub fn model() -> impl Strategy<Value = PlatformModel> {
    (-80.0..80.0f64, profile())
        .prop_map(|(lat, p)| PlatformModel::new(Site::new(lat * DEG).expect("in range"), p))
}

/// The printed model or the Gauss-Markov one (τ from 5 min to 2 h), at a random latitude
/// and profile: for the properties every model must have.
pub fn any_model() -> impl Strategy<Value = PlatformModel> {
    (
        model(),
        prop_oneof![Just(None), (300.0..7200.0f64).prop_map(Some)],
    )
        .prop_map(|(m, tau)| match tau {
            None => m,
            Some(t) => m.with_kind(ModelKind::printed_gauss_markov(t).expect("τ > 0")),
        })
}

/// A random nominal point for `model`: misalignments ±1°, scale factors ±1000 ppm, biases
/// (constant or Gauss-Markov) ±0.1 °/h, installation angles ±10′.
pub fn nominal_for(model: &PlatformModel) -> impl Strategy<Value = Vec<f64>> + use<> {
    let states = model.states();
    proptest::collection::vec(-1.0..1.0f64, states.len()).prop_map(move |u| {
        u.iter()
            .zip(states)
            .map(|(u, s)| {
                u * match s.kind() {
                    StateKind::Misalignment => DEG,
                    StateKind::ScaleFactor => 1e-3,
                    StateKind::Bias => 0.1 * DEG_PER_H,
                    StateKind::InstallationAngle => 10.0 * ARCMIN,
                }
            })
            .collect()
    })
}

/// A random printed-model nominal point (as [`nominal_for`]).
pub fn nominal() -> impl Strategy<Value = Vec<f64>> {
    nominal_for(&PlatformModel::new(
        Site::new(0.0).expect("in range"),
        RotationProfile::scheme_ii(),
    ))
}

/// Position of `s` in the printed model's state vector (Eq. 18 order).
pub fn pos(s: alignlab_model::State) -> usize {
    alignlab_model::state::position(&alignlab_model::printed::STATES, s).expect("printed state")
}
