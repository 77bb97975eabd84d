//! The joint linearised error prediction, the variance reduction and the nuisance study
//! against identities they must satisfy and against the Monte Carlo.

use alignlab_filter::nuisance::nuisance_study;
use alignlab_filter::{FilterSetup, MonteCarloConfig, Scheme, analyze, information_analysis};
use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site, State, StateSet};

fn phi_y(map: &alignlab_filter::StateMap) -> f64 {
    map.get("phi_y").unwrap()
}

/// For the full-state scheme the prediction with the prior drawn is the bound itself
/// (J⁻¹(P₀⁻¹ + G)J⁻¹ = J⁻¹); the variance reduction is 1 − (bound / prior at T)².
#[test]
fn full_state_prediction_is_the_bound() {
    let sc = FilterSetup::default();
    let mc = MonteCarloConfig {
        runs: 1,
        ..MonteCarloConfig::default()
    };
    let r = analyze(&sc, &Scheme::paper(sc.model.states()), &mc)
        .unwrap()
        .report;
    let ii = &r.schemes[0];
    let lp = &ii.linear_prediction;
    for name in ["phi_x", "phi_y", "phi_z", "k_y", "d_sx"] {
        let b = ii.bound.get(name).unwrap();
        let p = lp.sigma_prior_drawn.get(name).unwrap();
        assert!((p / b - 1.0).abs() < 1e-6, "{name}: {p} vs {b}");
        // No held state: the deterministic part is the model mismatch of integrating the
        // filter model with 1 RK4 step per interval against the truth's 10 (1.6e-4″ of φy).
        let d = lp.deterministic.get(name).unwrap().abs();
        assert!(d < 1e-4 * b, "{name}: {d} vs {b}");
    }
    for s in &r.schemes {
        for (name, v) in &s.variance_reduction.0 {
            assert!((-1e-12..=1.0).contains(v), "{} {name}: {v}", s.name);
        }
    }
}

/// Scheme IV's joint prediction matches its Monte Carlo (fixed prior mean, 200 runs: the
/// RMS to about 5 %, so 15 % is three standard errors) where the independent consider budget
/// does not.
#[test]
fn scheme_iv_joint_prediction_matches_the_monte_carlo() {
    let sc = FilterSetup::default();
    let mc = MonteCarloConfig::default();
    let r = analyze(&sc, &Scheme::paper(sc.model.states()), &mc)
        .unwrap()
        .report;
    let iv = r.schemes.iter().find(|s| s.name == "IV").unwrap();
    let mc_rms = phi_y(&iv.mc_rms);
    let predicted = phi_y(&iv.linear_prediction.rms_fixed_prior);
    assert!(
        (predicted / mc_rms - 1.0).abs() < 0.15,
        "joint {predicted} vs MC {mc_rms}"
    );
    let bound = phi_y(&iv.bound);
    let independent = iv
        .consider
        .0
        .iter()
        .map(|(_, m)| phi_y(m))
        .fold(bound * bound, |a, v| a + v * v)
        .sqrt();
    assert!(
        independent / mc_rms > 1.3,
        "the independent budget ({independent}) overstates the MC ({mc_rms})"
    );
}

fn information(profile: RotationProfile) -> (FilterSetup, alignlab_filter::InformationAnalysis) {
    let model = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), profile);
    let sc = FilterSetup::for_model(model);
    let info = information_analysis(
        &sc.model,
        &sc.truth,
        &sc.sample_times(),
        sc.noise_sigma(),
        sc.filter_substeps,
    )
    .unwrap();
    (sc, info)
}

/// Knowing a state never loosens the bound; inflating the priors of scheme I's null pairs
/// leaves its φy bound nearly unchanged but its σ of Δsx grows with the factor (it is known
/// through kg0x's prior only), while scheme II calibrates Δsx from the data.
#[test]
fn nuisance_study_separates_priors_from_correlations() {
    let pairs = [
        State::KY,
        State::Kg0Y,
        State::DSx,
        State::Kg0X,
        State::DOz,
        State::Kg0Z,
    ];
    let known = vec![vec![State::KY], vec![State::KY, State::DSx, State::DOz]];
    let sigma_of = |list: &[(State, f64)], s: State| list.iter().find(|(q, _)| *q == s).unwrap().1;
    let (sc1, i1) = information(RotationProfile::scheme_i());
    let n1 = nuisance_study(&i1, &sc1.prior_sigma, State::PhiY, &known, &pairs, 1000.0).unwrap();
    let (sc2, i2) = information(RotationProfile::scheme_ii());
    let n2 = nuisance_study(&i2, &sc2.prior_sigma, State::PhiY, &known, &pairs, 1000.0).unwrap();
    for n in [&n1, &n2] {
        for k in &n.known {
            assert!(k.bound <= n.bound * (1.0 + 1e-12));
        }
        assert_eq!(n.correlation.len(), 14);
        assert!(n.correlation.iter().all(|(_, r)| r.abs() <= 1.0 + 1e-12));
    }
    let inf1 = n1.inflated.as_ref().unwrap();
    assert!(
        inf1.bound / n1.bound < 1.01,
        "{} vs {}",
        inf1.bound,
        n1.bound
    );
    let g1 = sigma_of(&inf1.sigma, State::DSx) / sigma_of(&n1.sigma, State::DSx);
    assert!(g1 > 900.0, "scheme I Δsx σ grows ×{g1}");
    let inf2 = n2.inflated.as_ref().unwrap();
    let g2 = sigma_of(&inf2.sigma, State::DSx) / sigma_of(&n2.sigma, State::DSx);
    assert!(g2 < 10.0, "scheme II Δsx σ grows ×{g2}");
    // Scheme II's φy bound owes most of its size to k_y, Δsx, Δoz.
    assert!(n2.known[1].bound < 0.5 * n2.bound);
    // The full-state bound from the study is the bound itself.
    let b = i2
        .bound(StateSet::all(sc2.model.states()), &sc2.prior_sigma)
        .unwrap();
    assert_eq!(n2.bound, b.final_sigma()[1]);
}
