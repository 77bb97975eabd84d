//! Invariants of the filter library: consistency (NEES), the Fisher bound against the EKF,
//! the consider bias against an actual biased run, determinism across thread counts, the
//! virtual-frame transformation, and input validation.

use alignlab_filter::analysis::monte_carlo;
use alignlab_filter::frame::{dynamics_mismatch, output_mismatch};
use alignlab_filter::{
    EkfConfig, FilterConfig, FilterError, FilterSetup, FrameStates, HeldState, HeldValue,
    MonteCarloConfig, Scheme, SchemeFrame, TransportFrame, VirtualFrame, analyze,
    chi_square_quantile, exact_virtual_state, information_analysis, nees_interval, noise_free,
    run_ekf, simulate_truth,
};
use alignlab_model::printed::{N_STATES, STATES};
use alignlab_model::units::{ARCMIN, ARCSEC};
use alignlab_model::{State, StateSet};
use proptest::prelude::*;

/// The position of `s` in the printed model's state vector (Eq. 18).
fn idx(s: State) -> usize {
    alignlab_model::state::position(&STATES, s).unwrap()
}

fn frame_states() -> FrameStates {
    FrameStates::of(&STATES).unwrap()
}

/// The NEES of the matched schemes lies in its 95 % interval: II when the truth obeys
/// Eqs. 9-12 in the platform frame, III when it obeys them in the gyro-axes frame. The prior
/// mean is drawn from the prior (randomize_prior), so a correct filter is consistent by
/// construction; 40 runs keep the debug test to a few seconds (the interval for N·n = 600 or
/// 480 degrees of freedom is about ±8 % of the mean).
#[test]
fn matched_schemes_are_consistent() {
    let mc = MonteCarloConfig {
        runs: 40,
        seed: 7,
        randomize_prior: true,
    };
    for (transport, scheme) in [
        (TransportFrame::Platform, Scheme::ii(&STATES)),
        (TransportFrame::GyroAxes, Scheme::iii(&STATES)),
    ] {
        let scenario = FilterConfig {
            transport_frame: transport,
            ..FilterConfig::default()
        }
        .build()
        .unwrap();
        let truth = simulate_truth(&scenario).unwrap();
        let out = monte_carlo(&scenario, std::slice::from_ref(&scheme), &truth, &mc).unwrap();
        let n = scheme.state_set(&STATES).unwrap().len();
        let mean = out.iter().map(|o| o[0].nees).sum::<f64>() / out.len() as f64;
        let (lo, hi) = nees_interval(out.len(), n);
        assert!(
            (lo..=hi).contains(&mean),
            "scheme {}: NEES {mean} outside [{lo}, {hi}]",
            scheme.name
        );
    }
}

/// A mismatched scheme is detected: III on a platform-frame truth (first-order dynamics
/// mismatch, see `frame` docs) has a NEES far above its interval.
#[test]
fn mismatched_frame_is_detected_by_nees() {
    let scenario = FilterSetup::default();
    let truth = simulate_truth(&scenario).unwrap();
    let mc = MonteCarloConfig {
        runs: 4,
        seed: 1,
        randomize_prior: true,
    };
    let out = monte_carlo(&scenario, &[Scheme::iii(&STATES)], &truth, &mc).unwrap();
    let mean = out.iter().map(|o| o[0].nees).sum::<f64>() / 4.0;
    assert!(mean > 100.0 * nees_interval(4, 12).1, "NEES {mean}");
}

/// Wilson-Hilferty against tabulated χ² quantiles (Abramowitz & Stegun, Table 26.8): within
/// 1 % for ν = 10 and 0.1 % for ν = 100.
#[test]
fn wilson_hilferty_quantiles() {
    let z = 1.959_964;
    for (nu, lo, hi, tol) in [
        (10.0, 3.246_97, 20.483_2, 1e-2),
        (100.0, 74.221_9, 129.561, 1e-3),
    ] {
        let a = chi_square_quantile(nu, -z);
        let b = chi_square_quantile(nu, z);
        assert!((a / lo - 1.0).abs() < tol, "ν={nu}: {a} vs {lo}");
        assert!((b / hi - 1.0).abs() < tol, "ν={nu}: {b} vs {hi}");
    }
}

fn small_scenario() -> FilterSetup {
    // The same integrator in truth and filter, so that a noise-free run with the prior mean at
    // the truth keeps the EKF exactly on the true trajectory (its linearisation points are
    // those of the Fisher analysis).
    FilterConfig {
        truth_substeps: 1,
        filter_substeps: 1,
        duration: 120.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    /// With the EKF linearised along the truth (noise-free data, prior mean = truth), the
    /// problem is linear-Gaussian and the EKF's final covariance equals the Fisher bound
    /// $\Psi_N J^{-1}\Psi_N^T$. Tolerance 1e-6 relative on each σ: both are exact in
    /// exact arithmetic; the round-off of 120 Joseph updates of a covariance whose scaled
    /// condition number is ~1e6 stays well below it.
    #[test]
    fn fisher_bound_equals_ekf_covariance(
        phi in prop::array::uniform3(-10.0f64..10.0),
        scale in 0.2f64..3.0,
        drop_oy in any::<bool>(),
    ) {
        let sc = small_scenario().with(|c| {
            for (t, p) in c.truth.iter_mut().zip(phi) { *t = p * ARCMIN; }
            for s in c.prior_sigma.iter_mut() { *s *= scale; }
        }).unwrap();
        let set = if drop_oy {
            StateSet::all(&STATES).without(&[State::DOy]).unwrap()
        } else {
            StateSet::all(&STATES)
        };
        let truth = simulate_truth(&sc).unwrap();
        let mut initial = sc.truth.clone();
        if drop_oy { initial[idx(State::DOy)] = sc.truth[idx(State::DOy)]; }
        let cfg = EkfConfig {
            model: &sc.model,
            estimated: set,
            initial,
            prior_sigma: sc.prior_sigma.clone(),
            process_noise_psd: vec![0.0; N_STATES],
            noise_sigma: sc.noise_sigma(),
            gyro_noise: None,
            substeps: 1,
        };
        let run = run_ekf(&cfg, &noise_free(&truth), false).unwrap();
        let info = information_analysis(&sc.model, &sc.truth, &truth.times[1..], sc.noise_sigma(), 1).unwrap();
        let bound = info.bound(set, &sc.prior_sigma).unwrap();
        for (k, &i) in set.indices().iter().enumerate() {
            let a = run.covariance[(i, i)].sqrt();
            let b = bound.final_covariance[(k, k)].sqrt();
            prop_assert!((a / b - 1.0).abs() < 1e-6, "state {i}: EKF σ {a}, bound {b}");
        }
    }
}

/// The consider bias predicts the actual bias of a reduced filter in a noise-free run: a
/// 14-state filter with Δox held at 0 while it is 1′, prior mean at the truth otherwise. The
/// prediction is first order in the omitted value; the model's bilinear terms (products of
/// ~1′ angles, ~3e-4) make the second-order remainder ≲ 1 % of the bias, so the tolerance is
/// 2 % of the largest misalignment bias.
#[test]
fn consider_bias_matches_actual_bias() {
    let sc = FilterConfig {
        truth_substeps: 1,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let truth = simulate_truth(&sc).unwrap();
    let set = StateSet::all(&STATES).without(&[State::DOx]).unwrap();
    let mut initial = sc.truth.clone();
    initial[idx(State::DOx)] = 0.0;
    let cfg = EkfConfig {
        model: &sc.model,
        estimated: set,
        initial,
        prior_sigma: sc.prior_sigma.clone(),
        process_noise_psd: vec![0.0; N_STATES],
        noise_sigma: sc.noise_sigma(),
        gyro_noise: None,
        substeps: 1,
    };
    let run = run_ekf(&cfg, &noise_free(&truth), false).unwrap();
    let fin = truth.final_state();
    let info =
        information_analysis(&sc.model, &sc.truth, &truth.times[1..], sc.noise_sigma(), 1).unwrap();
    let bound = info.bound(set, &sc.prior_sigma).unwrap();
    let predicted = info
        .consider_bias(&bound, State::DOx, sc.truth[idx(State::DOx)])
        .unwrap();
    let scale = predicted[..3].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 1.0 * ARCSEC, "the omitted Δox must matter: {scale}");
    for i in 0..3 {
        let actual = run.estimate[i] - fin[i];
        assert!(
            (actual - predicted[i]).abs() < 0.02 * scale,
            "φ{i}: actual {} ″, predicted {} ″",
            actual / ARCSEC,
            predicted[i] / ARCSEC
        );
    }
}

/// Same seed, same numbers, for a 1-thread and a 2-thread pool (bitwise).
#[test]
fn monte_carlo_is_deterministic_across_thread_counts() {
    let sc = FilterConfig {
        duration: 60.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let truth = simulate_truth(&sc).unwrap();
    let mc = MonteCarloConfig {
        runs: 6,
        seed: 42,
        randomize_prior: true,
    };
    let schemes = [Scheme::ii(&STATES), Scheme::iv(&STATES)];
    let with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| monte_carlo(&sc, &schemes, &truth, &mc).unwrap())
    };
    let a = with(1);
    let b = with(2);
    assert_eq!(a, b);
    // A different seed gives different numbers (the test can fail).
    let c = monte_carlo(&sc, &schemes, &truth, &MonteCarloConfig { seed: 43, ..mc }).unwrap();
    assert_ne!(a, c);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// The gyro-axes frame zeros Δsx', Δox', Δoz': exactly by the first-order formulas, and to
    /// second order by exact geometry (|residual| ≤ 4ε² for angles ≤ ε, and it shrinks by
    /// about 4 when the angles halve). The first-order map is exactly invertible.
    #[test]
    fn gyro_axes_frame_zeros_the_x_gyro_and_dz_angles(
        ang in prop::array::uniform9(-1.0f64..1.0),
        eps_arcmin in 0.5f64..10.0,
    ) {
        let eps = eps_arcmin * ARCMIN;
        let mut x = [0.0; N_STATES];
        for i in 0..3 { x[i] = ang[i] * eps; }
        for i in 9..15 { x[i] = ang[i - 6] * eps; }
        x[idx(State::KX)] = 5e-5;
        let at = frame_states();
        let frame = VirtualFrame::gyro_axes(&at, &x);
        let v = frame.to_virtual(&at, &x);
        for s in [State::DSx, State::DOx, State::DOz] {
            prop_assert_eq!(v[idx(s)], 0.0);
        }
        let back = frame.to_platform(&at, &v);
        for i in 0..N_STATES { prop_assert!((back[i] - x[i]).abs() <= 1e-18); }
        let zeroed = |x: &[f64; N_STATES]| {
            let e = exact_virtual_state(&at, x, &VirtualFrame::gyro_axes(&at, x));
            [e[idx(State::DSx)], e[idx(State::DOx)], e[idx(State::DOz)]]
                .iter().fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let r = zeroed(&x);
        prop_assert!(r <= 4.0 * eps * eps, "residual {r} for ε {eps}");
        let half: [f64; N_STATES] = std::array::from_fn(|i| if matches!(i, 0..=2 | 9..=14) { x[i] / 2.0 } else { x[i] });
        let rh = zeroed(&half);
        if r > 1e-3 * eps * eps {
            prop_assert!(r / rh > 3.0 && r / rh < 5.0, "ratio {}", r / rh);
        }
    }

    /// Outputs are frame-invariant to second order; the dynamics differ at first order by
    /// (Δsx V + Δox sW, 2Δsx cW, Δox cW − Δoz V) (the `frame` module's derivation), with a
    /// second-order remainder ≤ 10 ε² (V + W).
    #[test]
    fn frame_change_keeps_outputs_and_shifts_dynamics(
        ang in prop::array::uniform9(-1.0f64..1.0),
        t in 0.0f64..360.0,
    ) {
        let sc = FilterSetup::default();
        let eps = 2.0 * ARCMIN;
        let mut x = sc.truth.clone();
        for i in 0..3 { x[i] = ang[i] * eps; }
        for i in 9..15 { x[i] = ang[i - 6] * eps; }
        let frame = VirtualFrame::gyro_axes(&frame_states(), &x);
        let k = sc.model.kinematics(t);
        let (sw, cw, v) = (k.sin_azimuth * k.horizontal_earth_rate, k.cos_azimuth * k.horizontal_earth_rate, k.vertical_rate);
        let tol = 10.0 * eps * eps * (v + k.horizontal_earth_rate);
        let o = output_mismatch(&sc.model, &x, &frame, t).unwrap();
        prop_assert_eq!(o.len(), 2);
        prop_assert!(o[0].abs() < tol && o[1].abs() < tol, "{o:?} vs {tol}");
        let d = dynamics_mismatch(&sc.model, &x, &frame, t).unwrap();
        prop_assert_eq!(d.len(), 3);
        let g = |s: State| x[idx(s)];
        let expect = [
            g(State::DSx) * v + g(State::DOx) * sw,
            2.0 * g(State::DSx) * cw,
            g(State::DOx) * cw - g(State::DOz) * v,
        ];
        for i in 0..3 { prop_assert!((d[i] - expect[i]).abs() < tol, "axis {i}: {} vs {}", d[i], expect[i]); }
    }
}

#[test]
fn invalid_inputs_are_errors_not_panics() {
    let ok_config = FilterConfig::default();
    let ok = ok_config.clone().build().unwrap();
    let mut s = ok_config.clone();
    s.prior_sigma[idx(State::PhiY)] = 0.0;
    assert!(
        matches!(s.validate(), Err(FilterError::InvalidValue { ref key, .. }) if key == "prior_sigma.phi_y")
    );
    // An invalid set-up cannot be built: FilterSetup::new (and deserialising) refuse it.
    assert!(FilterSetup::new(s.clone()).is_err());
    let json = serde_json::to_string(&s).unwrap();
    assert!(serde_json::from_str::<FilterSetup>(&json).is_err());
    assert!(serde_json::from_str::<FilterSetup>(&serde_json::to_string(&ok).unwrap()).is_ok());
    let mut s = ok_config.clone();
    s.sample_interval = 0.0;
    assert!(s.validate().is_err());
    let mut s = ok_config.clone();
    s.truth[idx(State::KX)] = f64::NAN;
    assert!(
        matches!(s.validate(), Err(FilterError::InvalidValue { ref key, .. }) if key == "truth.k_x")
    );
    let mut s = ok_config.clone();
    s.process_noise_psd[0] = -1e-20;
    assert!(s.validate().is_err());
    let mut s = ok_config.clone();
    s.sample_interval = 1000.0;
    assert!(matches!(
        s.validate(),
        Err(FilterError::InvalidCount { .. })
    ));
    let mc = MonteCarloConfig {
        runs: 1,
        ..MonteCarloConfig::default()
    };
    // IV needs II's estimates: alone, or before II, it is an error.
    assert!(matches!(
        analyze(&ok, &[Scheme::iv(&STATES)], &mc),
        Err(FilterError::MissingEarlierRun { ref needs, .. }) if needs == "II"
    ));
    assert!(matches!(
        analyze(&ok, &[Scheme::iv(&STATES), Scheme::ii(&STATES)], &mc),
        Err(FilterError::MissingEarlierRun { .. })
    ));
    // A held value for an estimated state.
    let mut bad = Scheme::ii(&STATES);
    bad.held.push(HeldState {
        state: State::PhiX,
        value: HeldValue::Zero,
    });
    assert!(matches!(
        analyze(&ok, &[bad], &mc),
        Err(FilterError::InvalidScheme { .. })
    ));
    // Compensation across frames is refused.
    let mut iv = Scheme::iv(&STATES);
    iv.frame = SchemeFrame::GyroAxes;
    assert!(matches!(
        analyze(&ok, &[Scheme::ii(&STATES), iv], &mc),
        Err(FilterError::InvalidScheme { .. })
    ));
    let zero = MonteCarloConfig { runs: 0, ..mc };
    assert!(matches!(
        analyze(&ok, &[Scheme::ii(&STATES)], &zero),
        Err(FilterError::InvalidCount { .. })
    ));
}

/// The report is complete and ordered: maps keyed by the estimated states in Eq. 18 order,
/// consider entries for every omitted state, and the history covers t0..tN.
#[test]
fn report_shape_and_history() {
    let sc = FilterConfig {
        duration: 30.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let mc = MonteCarloConfig {
        runs: 2,
        ..MonteCarloConfig::default()
    };
    let a = analyze(&sc, &Scheme::paper(&STATES), &mc).unwrap();
    let names: Vec<&str> = a.report.schemes.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["II", "III", "IV", "V"]);
    let v = &a.report.schemes[3];
    assert_eq!(v.states.len(), 13);
    let keys: Vec<&str> = v.mc_rms.0.iter().map(|(k, _)| *k).collect();
    let expected: Vec<&str> = STATES
        .iter()
        .filter(|s| !matches!(s, State::DSy | State::DOy))
        .map(|s| s.name())
        .collect();
    assert_eq!(keys, expected);
    let consider: Vec<&str> = v.consider.0.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(consider, ["d_sy", "d_oy", "model_mismatch"]);
    let h = &a.histories[0];
    assert_eq!(h.times.len(), 31);
    assert_eq!(h.estimate[0].len(), 31);
    let e = h.error(State::PhiY).unwrap();
    let last = *e.last().unwrap();
    assert_eq!(
        last,
        a.report.schemes[0].single_run_error.get("phi_y").unwrap()
    );
    assert!(h.sigma_of(State::PhiY).unwrap()[30] < h.sigma_of(State::PhiY).unwrap()[0]);
}

/// Measurements are stored flat but serialise as before: one array of the outputs per sample.
#[test]
fn measurements_serialise_one_row_per_sample() {
    let sc = FilterConfig {
        duration: 2.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let truth = simulate_truth(&sc).unwrap();
    let m = noise_free(&truth);
    assert_eq!((m.len(), m.output_count()), (2, 2));
    assert_eq!(m.value(1), truth.outputs[1].as_slice());
    let json = serde_json::to_value(&m).unwrap();
    let expected = serde_json::json!({
        "times": [1.0, 2.0],
        "values": [truth.outputs[0], truth.outputs[1]],
    });
    assert_eq!(json, expected);
    // A row of the wrong size is refused.
    assert!(matches!(
        alignlab_filter::Measurements::new(vec![1.0], 2, &[vec![0.0; 3]]),
        Err(FilterError::WrongLength {
            expected: 2,
            found: 3,
            ..
        })
    ));
}
