//! Shared strategies for the integration tests.
#![allow(dead_code)]

use alignlab_model::units::{ARCMIN, DEG, DEG_PER_H, DEG_PER_S};
use alignlab_model::{N_STATES, PlatformModel, RotationProfile, Site, State, StateKind};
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

/// A model at a random latitude within ±80° on a random profile.
pub fn model() -> impl Strategy<Value = PlatformModel> {
    (-80.0..80.0f64, profile())
        .prop_map(|(lat, p)| PlatformModel::new(Site::new(lat * DEG).expect("in range"), p))
}

/// A random nominal point: misalignments ±1°, scale factors ±1000 ppm, biases ±0.1 °/h,
/// installation angles ±10′.
pub fn nominal() -> impl Strategy<Value = [f64; N_STATES]> {
    proptest::array::uniform15(-1.0..1.0f64).prop_map(|u| {
        std::array::from_fn(|j| {
            u[j] * match State::from_index(j).expect("index < 15").kind() {
                StateKind::Misalignment => DEG,
                StateKind::ScaleFactor => 1e-3,
                StateKind::Bias => 0.1 * DEG_PER_H,
                StateKind::InstallationAngle => 10.0 * ARCMIN,
            }
        })
    })
}
