//! Bad input is an error naming the input, never a panic.

use alignlab_model::printed::N_STATES;
use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site};
use alignlab_sensitivity::{
    OutputGrid, OutputWindow, SensitivityConfig, SensitivityError, SensitivityProblem, WindowEnd,
    for_each_output_sensitivity,
};
use proptest::prelude::*;

fn model() -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
}

fn err(config: SensitivityConfig) -> SensitivityError {
    SensitivityProblem::new(model(), &config).expect_err("must be rejected")
}

fn window(start_s: f64, end_s: f64) -> OutputWindow {
    OutputWindow {
        start_s,
        end: WindowEnd::AtTime(end_s),
    }
}

#[test]
fn non_finite_nominal_values_name_the_state() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut nominal = vec![0.0; N_STATES];
        nominal[12] = bad;
        match err(SensitivityConfig {
            nominal: nominal.clone(),
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        }) {
            SensitivityError::InvalidValue { key, .. } => assert_eq!(key, "nominal.d_ox"),
            e => panic!("{e}"),
        }
        // The allocation-free entry point checks it too.
        let grid = OutputGrid::new(0.0, 1.0, 10, 1).unwrap();
        assert!(matches!(
            for_each_output_sensitivity(&model(), &nominal, &grid, |_, _, _| {}),
            Err(SensitivityError::InvalidValue { .. })
        ));
    }
}

#[test]
fn bad_sampling_intervals_are_rejected() {
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        match err(SensitivityConfig {
            sample_interval_s: bad,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        }) {
            SensitivityError::InvalidValue { key, .. } => assert_eq!(key, "sample_interval_s"),
            e => panic!("{bad}: {e}"),
        }
    }
}

#[test]
fn empty_inverted_or_negative_windows_are_rejected() {
    for (start, end) in [(10.0, 10.0), (100.0, 50.0), (0.0, 0.5)] {
        assert!(
            matches!(
                err(SensitivityConfig {
                    window: window(start, end),
                    ..SensitivityConfig::new(&alignlab_model::printed::STATES)
                }),
                SensitivityError::EmptyWindow { .. }
            ),
            "[{start}, {end}]"
        );
    }
    for (start, end) in [
        (-1.0, 10.0),
        (f64::NAN, 10.0),
        (0.0, f64::NAN),
        (0.0, f64::INFINITY),
    ] {
        assert!(
            matches!(
                err(SensitivityConfig {
                    window: window(start, end),
                    ..SensitivityConfig::new(&alignlab_model::printed::STATES)
                }),
                SensitivityError::InvalidValue { .. }
            ),
            "[{start}, {end}]"
        );
    }
}

#[test]
fn zero_substeps_is_rejected() {
    assert!(matches!(
        err(SensitivityConfig {
            substeps: 0,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        }),
        SensitivityError::InvalidCount {
            key: "substeps",
            found: 0,
            ..
        }
    ));
}

#[test]
fn bad_priors_and_absurd_sizes_are_rejected() {
    let mut prior = alignlab_sensitivity::default_prior_sigma(&alignlab_model::printed::STATES);
    prior[4] = -1.0;
    match err(SensitivityConfig {
        prior_sigma: prior,
        ..SensitivityConfig::new(&alignlab_model::printed::STATES)
    }) {
        SensitivityError::InvalidValue { key, .. } => assert_eq!(key, "prior_sigma.k_y"),
        e => panic!("{e}"),
    }
    assert!(matches!(
        err(SensitivityConfig {
            sample_interval_s: 1e-9,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        }),
        SensitivityError::TooLarge { .. }
    ));
    assert!(matches!(
        err(SensitivityConfig {
            substeps: usize::MAX,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        }),
        SensitivityError::TooLarge { .. }
    ));
}

#[test]
fn a_profile_that_never_turns_is_a_model_error() {
    let still = PlatformModel::new(
        Site::new(45.0 * DEG).unwrap(),
        RotationProfile::constant(0.0).unwrap(),
    );
    assert!(matches!(
        SensitivityProblem::new(
            still.clone(),
            &SensitivityConfig::new(&alignlab_model::printed::STATES)
        ),
        Err(SensitivityError::Model(_))
    ));
    // With an explicit end time it is a valid (if unobservable) run.
    let p = SensitivityProblem::new(
        still,
        &SensitivityConfig {
            window: window(0.0, 60.0),
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        },
    )
    .unwrap();
    assert_eq!(p.evaluate().unwrap().len(), 61);
}

#[test]
fn overflow_during_integration_is_an_error() {
    // Finite but absurd: the small-angle model's states overflow within the window.
    let mut nominal = vec![0.0; N_STATES];
    nominal[7] = 1e306;
    nominal[1] = 1e306;
    let p = SensitivityProblem::new(
        model(),
        &SensitivityConfig {
            nominal,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        },
    )
    .unwrap();
    assert!(matches!(
        p.analyze(),
        Err(SensitivityError::NonFinite { .. })
    ));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any f64 window and interval, any small substep count: an answer or an error, and an
    /// accepted grid has ≥ 2 finite, increasing times inside the window.
    #[test]
    fn arbitrary_grids_never_panic(
        start in prop_oneof![any::<f64>(), -10.0..400.0f64],
        end in prop_oneof![any::<f64>(), -10.0..400.0f64],
        interval in prop_oneof![any::<f64>(), 1e-3..100.0f64],
        substeps in 0usize..5,
    ) {
        let config = SensitivityConfig {
            sample_interval_s: interval,
            window: window(start, end),
            substeps,
            ..SensitivityConfig::new(&alignlab_model::printed::STATES)
        };
        if let Ok(p) = SensitivityProblem::new(model(), &config) {
            let g = p.grid();
            prop_assert!(g.samples() >= 2);
            prop_assert!(g.start_s() >= 0.0 && g.end_s() <= end + 1e-6 * interval);
            prop_assert!(g.times().all(f64::is_finite));
        }
    }
}
