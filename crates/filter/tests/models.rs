//! The filter on a model other than the printed one: the printed model with Gauss-Markov
//! bias-instability states (b_x, b_y, b_z). Sizes and names come from the model, the EKF
//! equals the Fisher bound in the linear-Gaussian case, a huge correlation time with zero
//! biases reproduces the printed filter, and bias process noise enters the filter.

use alignlab_filter::{
    EkfConfig, FilterConfig, FilterError, FilterSetup, MonteCarloConfig, Scheme, SchemeReport,
    StateMap, analyze, information_analysis, measure, monte_carlo, nees_interval, noise_free,
    run_ekf, run_rng, run_schemes, simulate_truth,
};
use alignlab_model::units::{DEG, DEG_PER_H};
use alignlab_model::{ModelKind, PlatformModel, RotationProfile, Site, State, StateSet};

fn platform(kind: ModelKind) -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii()).with_kind(kind)
}

fn gauss_markov(tau_s: f64) -> FilterConfig {
    FilterConfig::for_model(platform(ModelKind::printed_gauss_markov(tau_s).unwrap()))
}

fn pos(sc: &FilterConfig, s: State) -> usize {
    sc.position(s).unwrap()
}

const BIASES: [State; 3] = [State::BX, State::BY, State::BZ];

/// Every per-state list, trajectory, covariance, sensitivity and report map has the model's
/// size and names; a printed-size list is refused with the key named.
#[test]
fn sizes_and_names_come_from_the_model() {
    let mut sc = gauss_markov(600.0);
    sc.duration = 30.0;
    let sc = sc.build().unwrap();
    let states = sc.model.states();
    assert_eq!(states.len(), 18);
    for list in [
        &sc.truth,
        &sc.prior_mean,
        &sc.prior_sigma,
        &sc.process_noise_psd,
    ] {
        assert_eq!(list.len(), 18);
    }
    assert_eq!(
        sc.value_of(&sc.prior_sigma, State::BY),
        Some(0.01 * DEG_PER_H)
    );
    // The printed defaults are the first 15 entries, unchanged.
    let printed = FilterSetup::default();
    assert_eq!(&sc.truth[..15], &printed.truth[..]);
    assert_eq!(&sc.prior_sigma[..15], &printed.prior_sigma[..]);

    let truth = simulate_truth(&sc).unwrap();
    assert_eq!(truth.states.len(), 31);
    assert!(truth.states.iter().all(|x| x.len() == 18));
    assert!(truth.outputs.iter().all(|y| y.len() == 2));

    let set = StateSet::all(states);
    let cfg = EkfConfig {
        model: &sc.model,
        estimated: set,
        initial: sc.prior_mean.clone(),
        prior_sigma: sc.prior_sigma.clone(),
        process_noise_psd: sc.process_noise_psd.clone(),
        noise_sigma: sc.noise_sigma(),
        gyro_noise: None,
        substeps: 1,
    };
    let run = run_ekf(&cfg, &noise_free(&truth), true).unwrap();
    assert_eq!((run.covariance.nrows(), run.covariance.ncols()), (18, 18));
    assert_eq!(run.estimate.len(), 18);
    assert!(run.trace.unwrap().sigmas.iter().all(|s| s.len() == 18));

    let info =
        information_analysis(&sc.model, &sc.truth, &truth.times[1..], sc.noise_sigma(), 1).unwrap();
    assert_eq!(info.states, states);
    assert_eq!(info.information.shape(), (18, 18));
    assert_eq!(info.final_transition.shape(), (18, 18));
    assert!(
        info.output_sensitivities
            .iter()
            .all(|s| s.shape() == (2, 18))
    );
    // b_x enters ΔIx directly: its sensitivity column is non-zero.
    assert!(info.output_sensitivities[0][(0, pos(&sc, State::BX))] != 0.0);
    let bound = info.bound(set, &sc.prior_sigma).unwrap();
    assert_eq!(bound.final_sigma().len(), 18);

    let mc = MonteCarloConfig {
        runs: 2,
        ..MonteCarloConfig::default()
    };
    let a = analyze(&sc, &Scheme::paper(states), &mc).unwrap();
    let names: Vec<&str> = states.iter().map(|s| s.name()).collect();
    assert_eq!(a.report.schemes[0].states, names);
    let keys: Vec<&str> = a.report.schemes[0]
        .mc_rms
        .0
        .iter()
        .map(|(k, _)| *k)
        .collect();
    assert_eq!(keys, names);
    let v = &a.report.schemes[3];
    assert_eq!(v.states.len(), 16);
    let consider: Vec<&str> = v.consider.0.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(consider, ["d_sy", "d_oy", "model_mismatch"]);
    // One mismatch per dynamic state; the frame does not touch the bias states.
    let f = &a.report.frame;
    assert_eq!(f.dynamics_mismatch.len(), 6);
    assert_eq!(&f.dynamics_mismatch[3..], &[0.0; 3]);
    assert!(f.dynamics_mismatch[0] > 1e-6);
    assert_eq!(f.output_mismatch.len(), 2);
    assert_eq!(a.histories[0].states, names);

    // Lists sized for the printed model are refused, naming the key.
    let mut bad = sc.config().clone();
    bad.prior_sigma.truncate(15);
    assert!(matches!(
        bad.validate(),
        Err(FilterError::WrongLength { ref key, expected: 18, found: 15 }) if key == "prior_sigma"
    ));
    assert!(bad.build().is_err());
    // A state set of the printed model does not fit the Gauss-Markov model.
    let wrong = EkfConfig {
        estimated: StateSet::all(printed.model.states()),
        ..cfg
    };
    assert!(matches!(
        run_ekf(&wrong, &noise_free(&truth), false),
        Err(FilterError::WrongModel { .. })
    ));
}

/// Linear-Gaussian case (noise-free data, prior mean at the truth, no process noise): the
/// EKF's final covariance equals the Fisher bound Ψ_N J⁻¹ Ψ_Nᵀ, now with six dynamic states
/// (the bias states decay with τ = 300 s and have non-zero true values). Same tolerance as
/// the printed model's test (1e-6 relative on each σ).
#[test]
fn fisher_bound_equals_ekf_covariance_with_dynamic_bias_states() {
    let mut sc = gauss_markov(300.0);
    sc.duration = 120.0;
    sc.truth_substeps = 1;
    for (s, v) in BIASES.iter().zip([0.005, -0.004, 0.006]) {
        let i = pos(&sc, *s);
        sc.truth[i] = v * DEG_PER_H;
    }
    let sc = sc.build().unwrap();
    let truth = simulate_truth(&sc).unwrap();
    // The bias states decayed as e^{-t/τ} in the truth.
    let by = pos(&sc, State::BY);
    let ratio = truth.final_state()[by] / sc.truth[by];
    assert!((ratio - (-120.0f64 / 300.0).exp()).abs() < 1e-9, "{ratio}");
    let set = StateSet::all(sc.model.states());
    let cfg = EkfConfig {
        model: &sc.model,
        estimated: set,
        initial: sc.truth.clone(),
        prior_sigma: sc.prior_sigma.clone(),
        process_noise_psd: vec![0.0; 18],
        noise_sigma: sc.noise_sigma(),
        gyro_noise: None,
        substeps: 1,
    };
    let run = run_ekf(&cfg, &noise_free(&truth), false).unwrap();
    let info =
        information_analysis(&sc.model, &sc.truth, &truth.times[1..], sc.noise_sigma(), 1).unwrap();
    let bound = info.bound(set, &sc.prior_sigma).unwrap();
    for (k, &i) in set.indices().iter().enumerate() {
        let a = run.covariance[(i, i)].sqrt();
        let b = bound.final_covariance[(k, k)].sqrt();
        assert!(
            (a / b - 1.0).abs() < 1e-6,
            "state {i}: EKF σ {a}, bound {b}"
        );
    }
    // The data inform the bias states beyond their prior.
    let bx = pos(&sc, State::BX);
    assert!(run.covariance[(bx, bx)].sqrt() < 0.99 * sc.prior_sigma[bx]);
}

fn assert_maps_close(a: &StateMap, b: &StateMap, what: &str) {
    assert_eq!(a.0.len(), b.0.len(), "{what}");
    for ((ka, va), (kb, vb)) in a.0.iter().zip(&b.0) {
        assert_eq!(ka, kb, "{what}");
        let tol = 1e-9 * va.abs().max(vb.abs()) + 1e-300;
        assert!((va - vb).abs() <= tol, "{what}.{ka}: {va} vs {vb}");
    }
}

/// The deterministic parts of a report (bounds, consider terms, variance reduction);
/// the Monte Carlo parts depend on the random stream, which draws one prior offset per state
/// of the model before the noise, so they differ between models by design.
fn assert_reports_close(g: &SchemeReport, p: &SchemeReport) {
    assert_eq!(g.name, p.name);
    assert_eq!(g.states, p.states);
    assert_maps_close(&g.bound, &p.bound, &format!("{} bound", g.name));
    assert_maps_close(
        &g.variance_reduction,
        &p.variance_reduction,
        &format!("{} variance_reduction", g.name),
    );
    // The printed consider terms, and for each bias state (held at its true value 0) none.
    for (name, map) in &g.consider.0 {
        match p.consider.get(name) {
            Some(pm) => assert_maps_close(map, pm, &format!("{} consider {name}", g.name)),
            None => {
                assert!(name.starts_with("b_"), "{name}");
                assert!(map.0.iter().all(|(_, v)| *v == 0.0), "{name}: {map:?}");
            }
        }
    }
    assert_eq!(g.consider.0.len(), p.consider.0.len() + 3);
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) + 1e-300
}

/// With τ huge (1e15 s) and zero true biases, held at zero, the Gauss-Markov model is the
/// printed one: the truth, the filters of the paper's schemes on the same measurements
/// (estimates and covariances, NEES), the bounds, consider terms and frame diagnostics are
/// reproduced to round-off (1e-9 relative: the extra states only add exact zeros to the sums,
/// and the decay 1/τ is 1e-15).
#[test]
fn huge_tau_and_zero_biases_reproduce_the_printed_results() {
    let printed = FilterConfig {
        duration: 90.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let mut gm = gauss_markov(1e15);
    gm.duration = 90.0;
    let gm = gm.build().unwrap();
    assert_eq!(&gm.truth[15..], &[0.0; 3]);
    // The paper's schemes over the printed states: the bias states are held at zero.
    let schemes = Scheme::paper(printed.model.states());

    let (tg, tp) = (
        simulate_truth(&gm).unwrap(),
        simulate_truth(&printed).unwrap(),
    );
    for (xg, xp) in tg.states.iter().zip(&tp.states) {
        assert!(xg[..15].iter().zip(xp).all(|(a, b)| close(*a, *b)));
        assert_eq!(&xg[15..], &[0.0; 3]);
    }
    for (yg, yp) in tg.outputs.iter().zip(&tp.outputs) {
        assert!(yg.iter().zip(yp).all(|(a, b)| close(*a, *b)));
    }
    // The same noisy measurements for both filters.
    let meas = measure(&tp, printed.noise_sigma(), &mut run_rng(3, 0));
    let run = |sc: &FilterSetup, t: &alignlab_filter::TruthTrajectory| {
        run_schemes(
            sc,
            &schemes,
            &meas,
            &t.states[0],
            t.final_state(),
            None,
            false,
        )
        .unwrap()
    };
    let (rg, rp) = (run(&gm, &tg), run(&printed, &tp));
    for (a, b) in rg.iter().zip(&rp) {
        assert_eq!(a.ekf.estimated.names(), b.ekf.estimated.names());
        for i in 0..15 {
            assert!(
                close(a.ekf.estimate[i], b.ekf.estimate[i]),
                "{} x{i}",
                a.name
            );
            for j in 0..15 {
                let (u, v) = (a.ekf.covariance[(i, j)], b.ekf.covariance[(i, j)]);
                assert!(
                    (u - v).abs() <= 1e-9 * (u.abs().max(v.abs())) + 1e-30,
                    "{} P{i},{j}",
                    a.name
                );
            }
        }
        assert_eq!(&a.ekf.estimate[15..], &[0.0; 3]);
        assert!((15..18).all(|i| a.ekf.covariance.row(i).iter().all(|v| *v == 0.0)));
        let t_end = tp.times.last().copied().unwrap();
        let (na, nb) = (
            a.ekf.nees(&a.truth_final, t_end).unwrap(),
            b.ekf.nees(&b.truth_final, t_end).unwrap(),
        );
        assert!((na / nb - 1.0).abs() < 1e-6, "{} NEES {na} vs {nb}", a.name);
    }

    let mc = MonteCarloConfig {
        runs: 2,
        seed: 11,
        randomize_prior: false,
    };
    let p = analyze(&printed, &schemes, &mc).unwrap();
    let g = analyze(&gm, &schemes, &mc).unwrap();
    for (a, b) in g.report.schemes.iter().zip(&p.report.schemes) {
        assert_reports_close(a, b);
    }
    let (fg, fp) = (&g.report.frame, &p.report.frame);
    assert_eq!(fg.theta, fp.theta);
    assert!(
        fg.dynamics_mismatch[..3]
            .iter()
            .zip(&fp.dynamics_mismatch)
            .all(|(a, b)| close(*a, *b))
    );
    assert_eq!(&fg.dynamics_mismatch[3..], &[0.0; 3]);
    assert!(
        fg.output_mismatch
            .iter()
            .zip(&fp.output_mismatch)
            .all(|(a, b)| close(*a, *b))
    );
}

/// NEES consistency of the 18-state filter on a truth with decaying bias states (τ = 600 s),
/// prior drawn from the prior: without process noise the average NEES lies in its 95 %
/// interval. White process noise on the bias states (q = 2σ_b²/τ with σ_b = 0.01 °/h, the
/// stationary density) now drives the truth as it enters the filter, so the filter stays
/// consistent with it, and its σ of the biases grows.
#[test]
fn bias_process_noise_keeps_the_filter_consistent() {
    let tau = 600.0;
    let mut sc = gauss_markov(tau);
    for (s, v) in BIASES.iter().zip([0.006, -0.008, 0.005]) {
        let i = pos(&sc, *s);
        sc.truth[i] = v * DEG_PER_H;
    }
    let sc = sc.build().unwrap();
    let truth = simulate_truth(&sc).unwrap();
    let mc = MonteCarloConfig {
        runs: 40,
        seed: 5,
        randomize_prior: true,
    };
    let scheme = Scheme::ii(sc.model.states());
    let n = scheme.state_set(sc.model.states()).unwrap().len();
    assert_eq!(n, 18);
    let run = |sc: &FilterSetup| monte_carlo(sc, std::slice::from_ref(&scheme), &truth, &mc);
    let quiet = run(&sc).unwrap();
    let mean = |o: &[Vec<alignlab_filter::RunOutcome>]| {
        o.iter().map(|r| r[0].nees).sum::<f64>() / o.len() as f64
    };
    let (lo, hi) = nees_interval(quiet.len(), n);
    let m0 = mean(&quiet);
    assert!((lo..=hi).contains(&m0), "NEES {m0} outside [{lo}, {hi}]");

    let sigma_b = 0.01 * DEG_PER_H;
    let noisy = sc
        .with(|c| {
            for s in BIASES {
                let i = pos(c, s);
                c.process_noise_psd[i] = 2.0 * sigma_b * sigma_b / tau;
            }
        })
        .unwrap();
    let with_q = run(&noisy).unwrap();
    let m1 = mean(&with_q);
    assert!((lo..=hi).contains(&m1), "NEES {m1} outside [{lo}, {hi}]");
    let by = pos(&sc, State::BY);
    assert!(with_q[0][0].variance[by] > 1.01 * quiet[0][0].variance[by]);
}
