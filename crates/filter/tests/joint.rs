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

mod process_noise {
    use alignlab_filter::joint::{JointScheme, linear_error, process_noise_errors};
    use alignlab_filter::{
        FilterConfig, FilterSetup, MonteCarloConfig, Scheme, analyze, information_analysis,
        simulate_truth,
    };
    use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H};
    use alignlab_model::{GyroNoise, ModelKind, PlatformModel, RotationProfile, Site, State};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// Schemes II and IV of the paper (IV holds Δsx, Δoz at II's estimates).
    fn ii_iv(states: &[State]) -> Vec<Scheme> {
        Scheme::paper(states)
            .into_iter()
            .filter(|s| s.name == "II" || s.name == "IV")
            .collect()
    }

    /// With Q = 0 the filter recursion (J5, J6) is the batch map (J1-J4): the same σ and
    /// mean for II and for IV, which takes II's estimates on the same data (1e-5 relative:
    /// the covariance-form recursion loses digits as the prior 1° falls to arcseconds).
    #[test]
    fn filter_recursion_without_process_noise_is_the_batch_map() {
        let sc = FilterSetup::default();
        let states = sc.model.states();
        let n = states.len();
        let truth = simulate_truth(&sc).unwrap();
        let times = &truth.times[1..];
        let info = information_analysis(
            &sc.model,
            &sc.truth,
            times,
            sc.noise_sigma(),
            sc.filter_substeps,
        )
        .unwrap();
        let schemes = ii_iv(states);
        let bounds: Vec<_> = schemes
            .iter()
            .map(|s| {
                info.bound(s.state_set(states).unwrap(), &sc.prior_sigma)
                    .unwrap()
            })
            .collect();
        let mut earlier = Vec::new();
        for (s, b) in schemes.iter().zip(&bounds) {
            let mm = vec![0.0; b.estimated.len()];
            let l = linear_error(
                &info,
                b,
                s,
                &sc.truth,
                &sc.prior_mean,
                &sc.prior_sigma,
                &mm,
                &earlier,
            )
            .unwrap();
            earlier.push((s.name.clone(), l));
        }
        let residuals = vec![vec![0.0; 2]; times.len()];
        let offset = vec![0.0; n];
        let joint: Vec<JointScheme<'_>> = schemes
            .iter()
            .zip(&bounds)
            .map(|(s, b)| JointScheme {
                scheme: s,
                info: &info,
                bound: b,
                x0: &sc.truth,
                residuals: &residuals,
                final_offset: &offset,
            })
            .collect();
        let e = process_noise_errors(&joint, &sc.prior_mean, &sc.prior_sigma, &|_| vec![0.0; n])
            .unwrap();
        let d: Vec<f64> = sc
            .prior_mean
            .iter()
            .zip(&sc.truth)
            .map(|(m, x)| m - x)
            .collect();
        for ((name, l), p) in earlier.iter().zip(&e) {
            let (a1, a2) = (l.sigma_noise(&info), p.sigma_noise());
            let (b1, b2) = (
                l.sigma_prior_drawn(&info, &sc.prior_sigma),
                p.sigma_prior_drawn(&sc.prior_sigma),
            );
            let (m1, m2) = (l.mean_fixed_prior(&d), p.mean_fixed_prior(&d));
            for st in [
                State::PhiX,
                State::PhiY,
                State::PhiZ,
                State::KY,
                State::Kg0X,
            ] {
                let i = st as usize;
                assert!(
                    rel(a2[i], a1[i]) < 1e-5,
                    "{name} {st:?} σ noise {} vs {}",
                    a2[i],
                    a1[i]
                );
                assert!(
                    rel(b2[i], b1[i]) < 1e-5,
                    "{name} {st:?} σ drawn {} vs {}",
                    b2[i],
                    b1[i]
                );
                assert!(
                    (m2[i] - m1[i]).abs() < 1e-5 * a1[i],
                    "{name} {st:?} mean {} vs {}",
                    m2[i],
                    m1[i]
                );
            }
        }
    }

    /// Bias instability strong enough to matter over one revolution: 0.05 °/h, τ = 5 min,
    /// white noise 0.002 °/h at 1 Hz, the bias states' prior at their stationary 1σ.
    fn strong_bias_instability() -> FilterSetup {
        let tau = 300.0;
        let sigma_b = 0.05 * DEG_PER_H;
        let model =
            PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
                .with_kind(ModelKind::printed_gauss_markov(tau).unwrap());
        let mut c = FilterConfig::for_model(model);
        c.noise = GyroNoise::from_sigma_at_interval(0.002 * DEG_PER_H, 1.0)
            .unwrap()
            .with_bias_instability(sigma_b, tau)
            .unwrap();
        for s in [State::BX, State::BY, State::BZ] {
            let i = c.position(s).unwrap();
            c.prior_sigma[i] = sigma_b;
        }
        c.build().unwrap()
    }

    /// Under process noise the full-state scheme's prediction with the prior drawn is its
    /// Riccati posterior (the filter's own covariance when its Q is the truth's), and
    /// scheme IV's joint prediction matches its Monte Carlo (fixed prior mean, 200 runs:
    /// RMS to about 5 %, so 15 % is three standard errors) where the prediction that ignores
    /// the process noise (J4 on the Fisher information) does not.
    #[test]
    fn joint_prediction_under_bias_instability_matches_the_monte_carlo() {
        let sc = strong_bias_instability();
        let states = sc.model.states();
        let schemes = ii_iv(states);
        let r = analyze(&sc, &schemes, &MonteCarloConfig::default())
            .unwrap()
            .report;
        let (ii, iv) = (&r.schemes[0], &r.schemes[1]);
        for name in ["phi_x", "phi_y", "phi_z", "k_y", "b_y"] {
            let b = ii.bound.get(name).unwrap();
            let p = ii.linear_prediction.sigma_prior_drawn.get(name).unwrap();
            assert!(rel(p, b) < 1e-5, "II {name}: {p} vs posterior {b}");
        }
        let mc = iv.mc_rms.get("phi_y").unwrap();
        let predicted = iv.linear_prediction.rms_fixed_prior.get("phi_y").unwrap();
        assert!(
            rel(predicted, mc) < 0.15,
            "IV joint {} vs MC {}",
            predicted / ARCSEC,
            mc / ARCSEC
        );
        // The same budget without the process noise: J4 on the Fisher information.
        let truth = simulate_truth(&sc).unwrap();
        let info = information_analysis(
            &sc.model,
            &sc.truth,
            &truth.times[1..],
            sc.noise_sigma(),
            sc.filter_substeps,
        )
        .unwrap();
        let mut earlier = Vec::new();
        let mut j4 = 0.0;
        for s in &schemes {
            let b = info
                .bound(s.state_set(states).unwrap(), &sc.prior_sigma)
                .unwrap();
            let mm = vec![0.0; b.estimated.len()];
            let l = linear_error(
                &info,
                &b,
                s,
                &sc.truth,
                &sc.prior_mean,
                &sc.prior_sigma,
                &mm,
                &earlier,
            )
            .unwrap();
            let d: Vec<f64> = sc
                .prior_mean
                .iter()
                .zip(&sc.truth)
                .map(|(m, x)| m - x)
                .collect();
            let i = State::PhiY as usize;
            j4 = l.mean_fixed_prior(&d)[i].hypot(l.sigma_noise(&info)[i]);
            earlier.push((s.name.clone(), l));
        }
        assert!(
            rel(j4, mc) > 0.2,
            "ignoring the process noise would also fit: J4 {} vs MC {}",
            j4 / ARCSEC,
            mc / ARCSEC
        );
    }
}
