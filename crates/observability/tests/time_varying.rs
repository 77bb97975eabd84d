//! The observability of the time-varying system (the stacked output sensitivity) beside the
//! PWCS test: the two exact unobservable directions of the caged model that turn with the
//! turntable, which the frozen segments see; agreement of the two tests for the printed and
//! levelled models; the two rank methods; the null space against random profiles.

use alignlab_model::units::{DEG, DEG_PER_S};
use alignlab_model::{
    ModelKind, PlatformModel, RotationProfile, Site, State, StateSet, StateValues,
};
use alignlab_observability::{
    ObservabilityProblem, TimeVaryingObservability, TimeVaryingProblem, TolerancePolicy, analyze,
    analyze_time_varying, compare_with_pwcs, output_sensitivities, segment_starts,
    stripped_observability,
};
use nalgebra::DMatrix;
use proptest::prelude::*;

/// RK4 steps between the 2 s segment starts of the check integration (0.1 s; the analysed one
/// takes 0.05 s).
const SUBSTEPS: usize = 20;

fn platform(kind: ModelKind, profile: RotationProfile, lat: f64) -> PlatformModel {
    PlatformModel::new(Site::new(lat).unwrap(), profile).with_kind(kind)
}

fn starts() -> Vec<f64> {
    segment_starts(2.0, 2.0, 360.0).unwrap()
}

fn tv_problem(m: &PlatformModel, times: Vec<f64>) -> TimeVaryingProblem {
    TimeVaryingProblem {
        states: StateSet::all(m.states()),
        sample_times: times,
        substeps: SUBSTEPS,
        linearization_point: StateValues::zeros(m.states()),
        tolerance: TolerancePolicy::Default,
    }
}

fn pos(states: &[State], s: State) -> usize {
    alignlab_model::state::position(states, s).unwrap()
}

/// The set-up turned about the earth's spin axis: at t = 0, φx = 1, φy = tan L.
fn earth_axis_direction(states: &[State], lat: f64) -> Vec<f64> {
    let mut v = vec![0.0; states.len()];
    v[pos(states, State::PhiX)] = 1.0;
    v[pos(states, State::PhiY)] = lat.tan();
    v
}

/// The set-up turned about East, traded against a common X/Z scale factor and the Y-gyro
/// bias: at t = 0, φz = 1, kg0_y = W = Ω cos L, k_x = k_z = −tan L.
fn east_axis_direction(states: &[State], site: &Site) -> Vec<f64> {
    let lat = site.latitude();
    let w = site.earth_rate() * lat.cos();
    let mut v = vec![0.0; states.len()];
    v[pos(states, State::PhiZ)] = 1.0;
    v[pos(states, State::Kg0Y)] = w;
    v[pos(states, State::KX)] = -lat.tan();
    v[pos(states, State::KZ)] = -lat.tan();
    v
}

/// ‖𝒮 v‖ / (σ̂₁ ‖D v‖): how much of v the stacked sensitivity sees, in the equilibrated
/// coordinates of `a`.
fn tv_seen(s: &[DMatrix<f64>], a: &TimeVaryingObservability, v: &[f64]) -> f64 {
    let mut ss = 0.0;
    for sk in s {
        for i in 0..sk.nrows() {
            let r: f64 = (0..sk.ncols()).map(|j| sk[(i, j)] * v[j]).sum();
            ss += r * r;
        }
    }
    let dv: f64 = v
        .iter()
        .zip(&a.column_scale)
        .map(|(x, d)| (x * d).powi(2))
        .sum::<f64>()
        .sqrt();
    ss.sqrt() / (a.singular_values[0] * dv)
}

/// The fraction of the direction v (a vector of X(0)) that lies in the time-varying null
/// space, in the equilibrated coordinates z = D v.
fn null_fraction(a: &TimeVaryingObservability, v: &[f64]) -> f64 {
    let z: Vec<f64> = v.iter().zip(&a.column_scale).map(|(x, d)| x * d).collect();
    let norm = z.iter().map(|x| x * x).sum::<f64>().sqrt();
    let along: f64 = a
        .null_space
        .iter()
        .map(|n| n.iter().zip(&z).map(|(p, q)| p * q).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt();
    along / norm
}

/// |Q v| / (σ₁ |v|): how much of v the PWCS SOM sees.
fn som_seen(q: &faer::Mat<f64>, v: &[f64], sigma_max: f64) -> f64 {
    let mut s = 0.0;
    for i in 0..q.nrows() {
        let r: f64 = (0..q.ncols()).map(|j| q[(i, j)] * v[j]).sum();
        s += r * r;
    }
    s.sqrt() / sigma_max / v.iter().map(|a| a * a).sum::<f64>().sqrt()
}

/// Caged: PWCS 9/12, the time-varying system 7/10; the two directions that turn with the
/// turntable are annihilated by the stacked sensitivity and seen by the SOM.
#[test]
fn caged_time_varying_rank_is_two_below_pwcs() {
    let lat = 45.0 * DEG;
    for (scheme, profile, pwcs, tv) in [
        ("I", RotationProfile::scheme_i(), 9, 7),
        ("II", RotationProfile::scheme_ii(), 12, 10),
    ] {
        let m = platform(ModelKind::Caged, profile, lat);
        let states = m.states();
        let problem = ObservabilityProblem::new(&m, starts());
        let a = analyze(&m, &problem).unwrap();
        assert_eq!(
            a.rank, pwcs,
            "scheme {scheme}: PWCS {:?}",
            a.singular_values
        );
        let q = stripped_observability(&m, &problem).unwrap();
        let t = analyze_time_varying(&m, &tv_problem(&m, starts())).unwrap();
        assert_eq!(t.rank, tv, "scheme {scheme}: TV {:?}", t.singular_values);
        assert_eq!(t.qr_rank, tv, "scheme {scheme}: QR {:?}", t.qr_diagonal);
        assert_eq!(
            t.information_rank, tv,
            "scheme {scheme}: information {:?}",
            t.information_eigenvalues
        );
        assert!(t.rank_gap.unwrap().ratio > 1e6, "{:?}", t.rank_gap);
        let cmp = compare_with_pwcs(&a, &t).unwrap();
        assert!(!cmp.agree);
        assert_eq!((cmp.pwcs_rank, cmp.time_varying_rank), (pwcs, tv));
        assert_eq!(cmp.common_null_dimension, 15 - pwcs);
        assert_eq!(cmp.missed_by_time_varying, 0);
        assert_eq!(cmp.missed_by_pwcs.len(), 2);
        // Named: the earth-axis turn, and the East turn (under scheme I, whose constant
        // V = ω + Ω sin L makes kg0_y ≡ V·k_y, with its bias written as the scale factor:
        // the sparsest name, 4 states either way, first in the model's order).
        let w = m.site.earth_rate() * lat.cos();
        let east = if scheme == "I" {
            let v = 1.0 * DEG_PER_S + m.site.vertical_earth_rate();
            vec![
                ("phi_z", 1.0),
                ("k_x", -lat.tan()),
                ("k_z", -lat.tan()),
                ("k_y", w / v),
            ]
        } else {
            vec![
                ("phi_z", 1.0),
                ("k_x", -lat.tan()),
                ("k_z", -lat.tan()),
                ("kg0_y", w),
            ]
        };
        let earth = vec![("phi_x", 1.0), ("phi_y", lat.tan())];
        for (d, want) in cmp.missed_by_pwcs.iter().zip([earth, east]) {
            assert_eq!(d.pivot, want[0].0, "scheme {scheme}: {d:?}");
            assert_eq!(d.components.len(), want.len(), "scheme {scheme}: {d:?}");
            for (state, coefficient) in want {
                let got = d.components.iter().find(|c| c.state == state).unwrap();
                assert!(
                    (got.coefficient - coefficient).abs() < 1e-9 * coefficient.abs(),
                    "scheme {scheme}: {state} {} against {coefficient}",
                    got.coefficient
                );
            }
            assert!(d.relative_residual < 1e-14, "{d:?}");
        }
        let s =
            output_sensitivities(&m, &vec![0.0; states.len()], &starts(), 2 * SUBSTEPS).unwrap();
        for (name, v) in [
            ("earth axis", earth_axis_direction(states, lat)),
            ("east axis", east_axis_direction(states, &m.site)),
        ] {
            let tv_res = tv_seen(&s, &t, &v);
            assert!(tv_res < 1e-12, "scheme {scheme} {name}: TV sees {tv_res:e}");
            let pw = som_seen(&q, &v, a.singular_values[0]);
            assert!(
                pw * a.singular_values[0] > 1e3 * a.tolerance,
                "scheme {scheme} {name}: SOM sees only {pw:e}"
            );
            // In the null space: no component off it.
            let f = null_fraction(&t, &v);
            assert!((f - 1.0).abs() < 1e-9, "scheme {scheme} {name}: {f}");
        }
    }
}

/// Printed and levelled: the two tests agree (printed 12/15, levelled 9/12), and so do the
/// two rank methods.
#[test]
fn printed_and_levelled_agree_between_the_tests() {
    for (kind, ranks) in [
        (ModelKind::Printed, [12, 15]),
        (ModelKind::Levelled, [9, 12]),
    ] {
        for (profile, rank) in [RotationProfile::scheme_i(), RotationProfile::scheme_ii()]
            .into_iter()
            .zip(ranks)
        {
            let m = platform(kind, profile, 45.0 * DEG);
            let a = analyze(&m, &ObservabilityProblem::new(&m, starts())).unwrap();
            let t = analyze_time_varying(&m, &tv_problem(&m, starts())).unwrap();
            assert_eq!(a.rank, rank, "{}", kind.name());
            assert_eq!(t.rank, rank, "{}: {:?}", kind.name(), t.singular_values);
            assert_eq!(t.qr_rank, rank, "{}: {:?}", kind.name(), t.qr_diagonal);
            assert_eq!(t.information_rank, rank, "{}", kind.name());
            let cmp = compare_with_pwcs(&a, &t).unwrap();
            assert!(cmp.agree, "{}: {cmp:?}", kind.name());
            assert!(cmp.missed_by_pwcs.is_empty());
            assert_eq!(cmp.common_null_dimension, 15 - rank);
        }
    }
}

/// The gyro azimuth φy + Δox is estimable under caged scheme II; φy alone is not, and the
/// direction it overlaps most involves φy.
#[test]
fn caged_estimability_of_the_azimuths() {
    let m = platform(ModelKind::Caged, RotationProfile::scheme_ii(), 45.0 * DEG);
    let states = m.states();
    let t = analyze_time_varying(&m, &tv_problem(&m, starts())).unwrap();
    let mut phi_y = vec![0.0; states.len()];
    phi_y[pos(states, State::PhiY)] = 1.0;
    let e = t.estimability(&phi_y);
    assert!(!e.estimable, "{e:?}");
    let d = e.direction.unwrap();
    assert!(d.components.iter().any(|c| c.state == "phi_y"), "{d:?}");
}

fn kinds() -> [ModelKind; 6] {
    [
        ModelKind::Printed,
        ModelKind::Levelled,
        ModelKind::Caged,
        ModelKind::printed_gauss_markov(900.0).unwrap(),
        ModelKind::Levelled.with_bias_states(900.0).unwrap(),
        ModelKind::Caged.with_bias_states(900.0).unwrap(),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]

    /// For random profiles (constant, ramp, sinusoid) and latitudes, under every model: the
    /// sparse null vectors, carried back to the states, are annihilated by the stacked
    /// sensitivity to round-off, and the two rank methods agree.
    #[test]
    fn null_space_annihilates_the_stacked_sensitivity(
        lat in -1.2..1.2f64,
        which in 0usize..3,
        rate in 0.3..3.0f64,
        accel in -0.004..0.01f64,
        amp in 0.1..0.25f64,
        period in 20.0..200.0f64,
    ) {
        let profile = match which {
            0 => RotationProfile::constant(rate * DEG_PER_S).unwrap(),
            1 => RotationProfile::ramp(rate * DEG_PER_S, accel * DEG_PER_S).unwrap(),
            _ => RotationProfile::sinusoidal(rate * DEG_PER_S, amp * rate * DEG_PER_S, period, 0.3).unwrap(),
        };
        let times: Vec<f64> = (1..=90).map(|k| 2.0 * f64::from(k)).collect();
        for kind in kinds() {
            let m = platform(kind, profile.clone(), lat);
            let t = analyze_time_varying(&m, &tv_problem(&m, times.clone())).unwrap();
            prop_assert_eq!(t.rank, t.qr_rank, "{}: {:?} / {:?}", kind.name(), t.singular_values, t.qr_diagonal);
            prop_assert_eq!(t.unobservable_basis.len(), t.cols - t.rank);
            let s = output_sensitivities(&m, &vec![0.0; m.states().len()], &times, 2 * SUBSTEPS).unwrap();
            for d in &t.unobservable_basis {
                let v = t.direction_vector(d);
                let r = tv_seen(&s, &t, &v);
                // The reported vector leaves out coefficients below 1e-9 (relative, in z),
                // so it is annihilated to that level; the full null vector to round-off.
                prop_assert!(r < 1e-8, "{}: {:?} seen {:e}", kind.name(), d, r);
                prop_assert!(d.relative_residual < 1e-11, "{}: {:?}", kind.name(), d);
            }
        }
    }
}
