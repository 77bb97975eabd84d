//! The analytic zeros and ones of Σ, which follow from which parameters appear in which
//! equation (Eqs. 12, 14, 16), and the consistency of the run's pieces.

mod common;

use alignlab_model::printed::{N_DYNAMIC, N_STATES, Printed};
use alignlab_model::{AlignmentModel, Output, State};
use alignlab_sensitivity::{
    CharacteristicNorm, OutputWindow, SensitivityConfig, SensitivityProblem, SensitivitySeries,
    WindowEnd,
};
use common::pos;
use proptest::prelude::*;

/// The printed model's automatic linearisation at `x` and the model's kinematics at `t`.
fn linearize(
    model: &alignlab_model::PlatformModel,
    x: &[f64],
    t: f64,
) -> alignlab_model::Linearization<N_STATES, 2, N_DYNAMIC> {
    let m = Printed::new(&model.site, &model.profile);
    let x: [f64; N_STATES] = x.try_into().expect("a printed-model state");
    m.linearize(&x, &m.kinematics(t))
}

const DIX: usize = 0;
const DIZ: usize = 1;

fn short_window(nominal: Vec<f64>, start: f64) -> SensitivityConfig {
    SensitivityConfig {
        nominal,
        window: OutputWindow {
            start_s: start,
            end: WindowEnd::AtTime(start + 90.0),
        },
        ..SensitivityConfig::new(&alignlab_model::printed::STATES)
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The X gyro's own coefficients (k_x, kg0_x, Δsx, Δox) appear only in ΔIx (Eq. 14) and
    /// in no dynamics, the Z gyro's only in ΔIz (Eq. 16): the cross rows are exactly 0, and
    /// the bias columns are exactly 1 (h is affine in the biases with unit coefficient).
    /// Exact comparisons: these entries are never computed from anything but 0 and 1.
    #[test]
    fn own_gyro_coefficients_have_exact_zeros_and_unit_biases(
        model in common::model(),
        x0 in common::nominal(),
        start in 0.0..50.0f64,
    ) {
        let p = SensitivityProblem::new(model, &short_window(x0.clone(), start)).unwrap();
        p.for_each_output_sensitivity(|t, _, sigma| {
            for s in [State::KX, State::Kg0X, State::DSx, State::DOx] {
                assert_eq!(sigma[(DIZ, pos(s))], 0.0, "∂dIz/∂{} at {t}", s.name());
            }
            for s in [State::KZ, State::Kg0Z, State::DSz, State::DOz] {
                assert_eq!(sigma[(DIX, pos(s))], 0.0, "∂dIx/∂{} at {t}", s.name());
            }
            assert_eq!(sigma[(DIX, pos(State::Kg0X))], 1.0);
            assert_eq!(sigma[(DIZ, pos(State::Kg0Z))], 1.0);
        }).unwrap();
    }

    /// The Y gyro's coefficients (k_y, kg0_y, Δsy, Δoy) appear in no output equation and in
    /// the dynamics only in φy' (Eq. 12); so they reach h only through the misalignments,
    /// starting from Λ(0) = 0: at t = 0 their columns of Σ are exactly 0, and the
    /// misalignment columns are ∂h/∂x (Φ(0) = I).
    #[test]
    fn azimuth_gyro_coefficients_act_only_through_phi_y(
        model in common::model(),
        x0 in common::nominal(),
        t in 0.0..400.0f64,
    ) {
        let y_gyro = [State::KY, State::Kg0Y, State::DSy, State::DOy];
        let lin = linearize(&model, &x0, t);
        for s in y_gyro {
            prop_assert_eq!(lin.dh[(DIX, pos(s))], 0.0);
            prop_assert_eq!(lin.dh[(DIZ, pos(s))], 0.0);
            prop_assert_eq!(lin.df[(0, pos(s))], 0.0);
            prop_assert_eq!(lin.df[(2, pos(s))], 0.0);
        }
        let p = SensitivityProblem::new(model.clone(), &short_window(x0.clone(), 0.0)).unwrap();
        let series = p.evaluate().unwrap();
        let at0 = linearize(&model, &x0, 0.0).dh;
        let sigma0 = series.sigma(0);
        for s in y_gyro {
            prop_assert_eq!(sigma0.column(pos(s)).amax(), 0.0);
        }
        for j in 0..N_DYNAMIC {
            for i in 0..2 {
                // AD and the closed form may differ in the last ulp.
                prop_assert!((sigma0[(i, j)] - at0[(i, j)]).abs() <= 1e-16);
            }
        }
        // And they do act later: the Y-gyro bias drives φy, which both outputs see.
        let last = series.sigma(series.len() - 1);
        prop_assert!(last.column(pos(State::Kg0Y)).amax() > 0.0);
    }

    /// A window that starts late reproduces the samples of a window from 0 (the lead-in
    /// integrates to the same step times, up to round-off of t: 1e-12 of each column).
    #[test]
    fn late_window_matches_the_full_run(
        model in common::model(),
        x0 in common::nominal(),
        start_k in 1usize..60,
    ) {
        let full = SensitivityProblem::new(model.clone(), &short_window(x0.clone(), 0.0))
            .unwrap()
            .evaluate()
            .unwrap();
        let late = SensitivityProblem::new(model, &SensitivityConfig {
            window: OutputWindow { start_s: start_k as f64, end: WindowEnd::AtTime(90.0) },
            ..short_window(x0.clone(), 0.0)
        })
        .unwrap()
        .evaluate()
        .unwrap();
        prop_assert_eq!(late.len() + start_k, full.len());
        for (k, s) in late.sigmas().enumerate() {
            let f = &full.sigma(k + start_k);
            prop_assert_eq!(late.times_s()[k], full.times_s()[k + start_k]);
            for j in 0..N_STATES {
                let scale = f.column(j).amax().max(1e-300);
                prop_assert!((s.column(j) - f.column(j)).amax() <= 1e-12 * scale);
            }
        }
    }
}

/// The allocation-free characteristic, the stored series' characteristic and the result's
/// agree; reusing a workspace gives identical numbers; time weighting is √Δt.
#[test]
fn characteristic_paths_agree_and_workspace_reuse_is_exact() {
    let model = alignlab_model::PlatformModel::new(
        alignlab_model::Site::new(0.7).unwrap(),
        alignlab_model::RotationProfile::scheme_ii(),
    );
    let config = SensitivityConfig {
        sample_interval_s: 2.0,
        ..SensitivityConfig::new(&alignlab_model::printed::STATES)
    };
    let p = SensitivityProblem::new(model, &config).unwrap();
    let fast = p.characteristic().unwrap();
    let mut ws = SensitivitySeries::default();
    p.evaluate_into(&mut ws).unwrap();
    let first = ws.clone();
    p.evaluate_into(&mut ws).unwrap();
    assert_eq!(first, ws);
    let result = p.analyze().unwrap();
    assert_eq!(result.series, ws);
    let curve: Vec<f64> = ws.curve(State::DOz, Output::DIz).unwrap().collect();
    assert_eq!(curve.len(), ws.len());
    assert_eq!(curve[17], ws.sigma(17)[(DIZ, pos(State::DOz))]);
    assert!(ws.curve(State::BZ, Output::DIz).is_none());
    let stored = ws.characteristic(CharacteristicNorm::SampleSum);
    let weighted = ws.characteristic(CharacteristicNorm::TimeWeighted);
    for j in 0..N_STATES {
        // Same sums in the same order: bit-identical.
        assert_eq!(fast[j], stored[j]);
        assert_eq!(result.raw[j], stored[j]);
        assert_eq!(result.scaled[j], stored[j] * p.prior_sigma()[j]);
        approx::assert_relative_eq!(weighted[j], stored[j] * 2f64.sqrt(), max_relative = 1e-15);
    }
}

/// The halved-step check behaves like a fourth-order method: doubling the substeps cuts the
/// reported change by 2⁴ = 16 (accepted 10-24, the asymptotic regime on scheme II).
#[test]
fn convergence_check_shows_fourth_order() {
    let model = alignlab_model::PlatformModel::new(
        alignlab_model::Site::new(45f64.to_radians()).unwrap(),
        alignlab_model::RotationProfile::scheme_ii(),
    );
    let change = |substeps| {
        let p = SensitivityProblem::new(
            model.clone(),
            &SensitivityConfig {
                substeps,
                ..SensitivityConfig::new(&alignlab_model::printed::STATES)
            },
        )
        .unwrap();
        p.analyze()
            .unwrap()
            .integration
            .convergence
            .max_relative_change
    };
    let (c1, c2) = (change(1), change(2));
    assert!(c1 > 0.0 && c2 > 0.0);
    let ratio = c1 / c2;
    assert!((10.0..24.0).contains(&ratio), "{c1:e} / {c2:e} = {ratio}");
    // And the default step is accurate far beyond what the ranking needs.
    assert!(c2 < 1e-8, "{c2:e}");
}
