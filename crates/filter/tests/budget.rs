//! The error budget of the target (T5): its shares sum to the Riccati variance to round-off
//! for Table 3's schemes (platform and gyro-axes frames, held and compensated states), with
//! and without process noise, equal the reported bound, and each prior share equals the
//! closed-loop filter run forward from that state's error alone.

use alignlab_filter::{
    BudgetSource, FilterConfig, FilterSetup, MonteCarloConfig, Scheme, analyze_for,
    information_analysis, simulate_truth,
};
use alignlab_model::units::{DEG, DEG_PER_H};
use alignlab_model::{
    ModelKind, NamedTarget, PlatformModel, RotationProfile, Site, StateSet, Target,
};

fn platform(kind: ModelKind) -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii()).with_kind(kind)
}

fn mc() -> MonteCarloConfig {
    MonteCarloConfig {
        runs: 2,
        seed: 7,
        randomize_prior: false,
    }
}

/// `sum_tol`: the relative round-off allowed between the shares' sum and the Riccati
/// variance; `bound_tol` against the reported bound².
fn check(setup: &FilterSetup, target: &Target, sum_tol: f64, bound_tol: f64) {
    let states = setup.model.states();
    let a = analyze_for(setup, &Scheme::paper(states), &mc(), target, &|| {}).unwrap();
    let mut seen = 0;
    for s in &a.report.schemes {
        let Some(b) = &s.target.budget else {
            assert!(!s.target.held.is_empty(), "{}: no budget", s.name);
            continue;
        };
        seen += 1;
        let sum: f64 = b.shares.iter().map(|x| x.variance).sum();
        assert_eq!(sum, b.total_variance);
        assert!(
            (b.total_variance / b.riccati_variance - 1.0).abs() < sum_tol,
            "{}: {} vs {}",
            s.name,
            b.total_variance,
            b.riccati_variance
        );
        assert!(
            (b.total_variance / b.bound_variance - 1.0).abs() < bound_tol,
            "{}: {} vs bound² {}",
            s.name,
            b.total_variance,
            b.bound_variance
        );
        assert!(b.shares.iter().all(|x| x.variance >= 0.0));
        let fractions: f64 = b.shares.iter().map(|x| x.fraction).sum();
        assert!((fractions - 1.0).abs() < 1e-12);
        assert!(b.sum_of(BudgetSource::MeasurementNoise) > 0.0);
        assert!(b.sum_of(BudgetSource::Prior) > 0.0);
        assert_eq!(b.held.len(), s.target.consider.len());
    }
    assert!(seen >= 3, "{seen}");
}

/// Table 3 (printed model, schemes II-V): the gyro azimuth's and φy's budgets sum to the
/// Riccati variance to 1e-10 and equal the Fisher bound² (the same quantity in exact
/// arithmetic) to 1e-6.
#[test]
fn table3_budgets_sum_to_the_bound() {
    let setup = FilterConfig::for_model(platform(ModelKind::Printed))
        .build()
        .unwrap();
    check(
        &setup,
        &Target::named(NamedTarget::GyroAzimuth),
        1e-10,
        1e-6,
    );
    check(&setup, &Target::default(), 1e-10, 1e-6);
}

/// With bias-instability process noise the bound is the Riccati posterior itself: the shares
/// sum to it to 1e-8 (measured 2.4e-9 for scheme II: the covariance recursion's own
/// round-off, ε times the prior-to-final variance ratio of φy, 1e5, over 360 steps), and the
/// process noise has a share.
#[test]
fn budgets_with_process_noise() {
    let mut c = FilterConfig::for_model(platform(
        ModelKind::Levelled.with_bias_states(600.0).unwrap(),
    ));
    c.noise = c
        .noise
        .with_bias_instability(0.005 * DEG_PER_H, 600.0)
        .unwrap();
    let setup = c.build().unwrap();
    check(&setup, &Target::named(NamedTarget::GyroAzimuth), 1e-8, 1e-8);
    let a = analyze_for(
        &setup,
        &[Scheme::ii(setup.model.states())],
        &mc(),
        &Target::named(NamedTarget::GyroAzimuth),
        &|| {},
    )
    .unwrap();
    let b = a.report.schemes[0].target.budget.clone().unwrap();
    assert!(
        b.sum_of(BudgetSource::ProcessNoise) > 1e-3 * b.total_variance,
        "{b:?}"
    );
}

/// Each prior share is the squared final target error of the closed-loop linear filter run
/// forward from that state alone off by its prior σ: e_k = (I − K_kH_k)Ψ_{k,k−1}e_{k−1}.
#[test]
fn prior_shares_equal_the_forward_closed_loop() {
    let setup = FilterConfig::for_model(platform(ModelKind::Caged))
        .build()
        .unwrap();
    let states = setup.model.states();
    let truth = simulate_truth(&setup).unwrap();
    let info = information_analysis(
        &setup.model,
        &setup.truth,
        &truth.times[1..],
        setup.noise_sigma(),
        1,
    )
    .unwrap();
    let set = StateSet::all(states);
    let c = Target::named(NamedTarget::GyroAzimuth)
        .weights(states)
        .unwrap();
    let zero = |_dt: f64| vec![0.0; states.len()];
    let shares = info
        .target_budget(set, &setup.prior_sigma, &zero, &c)
        .unwrap();
    let gains = info.kalman_gains(set, &setup.prior_sigma, &zero).unwrap();
    let n = states.len();
    for (i, s) in states.iter().enumerate() {
        let mut e = nalgebra::DVector::<f64>::zeros(n);
        e[i] = setup.prior_sigma[i];
        for (k, g) in gains.iter().enumerate() {
            let mut f = nalgebra::DMatrix::<f64>::identity(n, n);
            for (row, &d) in info.dynamic.iter().enumerate() {
                for col in 0..n {
                    f[(d, col)] = info.step_jacobians[k][(row, col)];
                }
            }
            let pred = &f * &e;
            e = &pred - g * (&info.output_jacobians[k] * &pred);
        }
        let forward: f64 = c
            .iter()
            .zip(e.iter())
            .map(|(a, b)| a * b)
            .sum::<f64>()
            .powi(2);
        let scale = shares.total();
        assert!(
            (forward - shares.prior[i]).abs() <= 1e-9 * scale,
            "{}: forward {forward:e} backward {:e}",
            s.name(),
            shares.prior[i]
        );
    }
    // The caged gyro azimuth is prior-limited: the misalignment priors carry most of it.
    let tilt = shares.prior[0] + shares.prior[2];
    assert!(tilt > 0.5 * shares.total(), "{shares:?}");
}
