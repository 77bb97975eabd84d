//! One gyro noise model for the truth, the filter and the bound: the Riccati bound equals the
//! Fisher bound without process noise, and under bias instability a Monte Carlo of truth and
//! filter agrees with the bound (NEES inside its 95 % interval, φy RMS within 10 %).

use alignlab_filter::{
    EkfConfig, FilterConfig, FilterError, FilterSetup, MonteCarloConfig, Scheme, analyze, bounds,
    information_analysis, nees_interval, run_ekf, run_rng, simulate_noisy_truth, simulate_truth,
};
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H};
use alignlab_model::{GyroNoise, ModelKind, PlatformModel, RotationProfile, Site, State};
use rand_distr::{Distribution, StandardNormal};

const TAU_S: f64 = 600.0;
const SIGMA_B: f64 = 0.01 * DEG_PER_H;

fn platform(kind: ModelKind) -> PlatformModel {
    PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii()).with_kind(kind)
}

/// The printed model with Gauss-Markov biases (τ = 10 min), 0.01 °/h bias instability, white
/// noise 0.002 °/h at 1 Hz, and the bias states' prior at their stationary 1σ.
fn bias_instability_config() -> FilterConfig {
    let mut c = FilterConfig::for_model(platform(ModelKind::printed_gauss_markov(TAU_S).unwrap()));
    c.noise = GyroNoise::from_sigma_at_interval(0.002 * DEG_PER_H, 1.0)
        .unwrap()
        .with_bias_instability(SIGMA_B, TAU_S)
        .unwrap();
    for s in [State::BX, State::BY, State::BZ] {
        let i = c.position(s).unwrap();
        c.prior_sigma[i] = SIGMA_B;
    }
    c
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Without process noise the Riccati posterior is the Fisher bound Ψ_N J⁻¹ Ψ_Nᵀ for every
/// paper scheme, on the printed and the Gauss-Markov model: the same numbers by two routes
/// (1e-7 relative on each σ; the covariance form subtracts nearly equal numbers as the prior
/// 1° falls to arcseconds, which costs digits the information form keeps).
#[test]
fn riccati_equals_fisher_without_process_noise() {
    for kind in [
        ModelKind::Printed,
        ModelKind::printed_gauss_markov(TAU_S).unwrap(),
    ] {
        let sc = FilterSetup::for_model(platform(kind));
        let truth = simulate_truth(&sc).unwrap();
        let info =
            information_analysis(&sc.model, &sc.truth, &truth.times[1..], sc.noise_sigma(), 1)
                .unwrap();
        let zero = |_: f64| vec![0.0; sc.model.states().len()];
        for scheme in Scheme::paper(sc.model.states()) {
            let set = scheme.state_set(sc.model.states()).unwrap();
            let fisher = info.bound(set, &sc.prior_sigma).unwrap();
            let riccati = info.posterior(set, &sc.prior_sigma, &zero).unwrap();
            for i in 0..set.len() {
                let (a, b) = (
                    riccati[(i, i)].sqrt(),
                    fisher.final_covariance[(i, i)].sqrt(),
                );
                assert!(
                    rel(a, b) < 1e-7,
                    "{} {}: Riccati {a} vs Fisher {b}",
                    kind.name(),
                    scheme.name
                );
            }
        }
    }
}

/// Process noise makes the bound larger than the Fisher bound that ignores it, and the
/// analysis uses the Riccati one exactly when the scenario has process noise.
#[test]
fn the_bound_grows_with_bias_instability() {
    let noisy = bias_instability_config().build().unwrap();
    let quiet = noisy
        .with(|c| c.noise = GyroNoise::from_sigma_at_interval(0.002 * DEG_PER_H, 1.0).unwrap())
        .unwrap();
    assert!(noisy.has_process_noise() && !quiet.has_process_noise());
    let scheme = Scheme::ii(noisy.model.states());
    let phi = noisy.position(State::PhiY).unwrap();
    let b_noisy = &bounds(&noisy, std::slice::from_ref(&scheme)).unwrap()[0];
    let b_quiet = &bounds(&quiet, std::slice::from_ref(&scheme)).unwrap()[0];
    let (s1, s0) = (
        b_noisy.final_covariance[(phi, phi)].sqrt(),
        b_quiet.final_covariance[(phi, phi)].sqrt(),
    );
    eprintln!(
        "φy bound {:.3}″ with, {:.3}″ without bias instability",
        s1 / ARCSEC,
        s0 / ARCSEC
    );
    assert!(
        s1 > 1.05 * s0,
        "φy bound {s1} with bias instability vs {s0} without"
    );
    // The initial-state (Fisher) part is the same in both: only the final bound changes.
    assert_eq!(b_noisy.initial_covariance, b_quiet.initial_covariance);
}

/// Truth, filter and bound agree under bias instability. 1000 runs of scheme II (18 states)
/// with the prior mean drawn per run, seed fixed:
/// - the average NEES lies in its 95 % interval (χ²(18 000)/1000: 17.5 to 18.5);
/// - the φy RMS is within 10 % of the bound: the RMS of 1000 Gaussian errors has a relative
///   standard deviation 1/√2000 = 2.2 %, so 10 % is 4.5 of them — a consistent filter misses
///   it with probability below 1e-5 for any seed, and the fixed seed makes the test
///   deterministic (it cannot flake).
///
/// The negative control, the same truths with a filter that ignores the bias instability,
/// must fail the NEES check: the test can fail.
#[test]
fn monte_carlo_agrees_with_the_bound_under_bias_instability() {
    let sc = bias_instability_config().build().unwrap();
    let scheme = Scheme::ii(sc.model.states());
    let mc = MonteCarloConfig {
        runs: 1000,
        seed: 20_261_216,
        randomize_prior: true,
    };
    let a = analyze(&sc, std::slice::from_ref(&scheme), &mc).unwrap();
    let r = &a.report.schemes[0];
    assert!(r.nees.consistent(), "NEES {:?}", r.nees);
    let rms = r.mc_rms.get("phi_y").unwrap();
    let bound = r.bound.get("phi_y").unwrap();
    assert!(
        rel(rms, bound) < 0.10,
        "φy RMS {}″ vs bound {}″",
        rms / ARCSEC,
        bound / ARCSEC
    );
    // The bound is the filter's own final σ, too (the filter is linearised at its estimate,
    // the bound at the truth: close, not equal).
    eprintln!(
        "bias instability: NEES {:.3} in [{:.3}, {:.3}]; φy RMS {:.3}″, bound {:.3}″",
        r.nees.mean,
        r.nees.lower,
        r.nees.upper,
        rms / ARCSEC,
        bound / ARCSEC
    );
    let sigma = r.filter_sigma.get("phi_y").unwrap();
    assert!(
        rel(sigma, bound) < 0.02,
        "filter σ {sigma} vs bound {bound}"
    );

    // Negative control: the same truths, the filter without the bias-instability noise.
    let runs = 200;
    let mut nees = 0.0;
    let states = sc.model.states();
    let set = scheme.state_set(states).unwrap();
    for run in 0..runs {
        let mut rng = run_rng(7, run);
        let offset: Vec<f64> = (0..states.len())
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let truth = simulate_noisy_truth(&sc, &mut rng).unwrap();
        let meas = alignlab_filter::measure(&truth, sc.noise_sigma(), &mut rng);
        let initial: Vec<f64> = (0..states.len())
            .map(|i| sc.truth[i] + offset[i] * sc.prior_sigma[i])
            .collect();
        let cfg = EkfConfig {
            model: &sc.model,
            estimated: set,
            initial,
            prior_sigma: sc.prior_sigma.clone(),
            process_noise_psd: vec![0.0; states.len()],
            noise_sigma: sc.noise_sigma(),
            gyro_noise: None,
            substeps: 1,
        };
        let ekf = run_ekf(&cfg, &meas, false).unwrap();
        nees += ekf.nees(truth.final_state(), 360.0).unwrap();
    }
    let mean = nees / runs as f64;
    let (_, hi) = nees_interval(runs as usize, set.len());
    eprintln!("negative control: NEES {mean:.3} (upper end {hi:.3})");
    assert!(
        mean > hi,
        "a filter that ignores the bias instability must be overconfident: NEES {mean} ≤ {hi}"
    );
}

/// A bias instability needs bias states with the model's correlation time; the set-up
/// cannot be built otherwise, and the error names the key.
#[test]
fn bias_instability_needs_matching_bias_states() {
    let mut c = FilterConfig::for_model(platform(ModelKind::Printed));
    c.noise = GyroNoise::white(1e-6)
        .unwrap()
        .with_bias_instability(SIGMA_B, TAU_S)
        .unwrap();
    assert!(matches!(
        c.build(),
        Err(FilterError::MissingState {
            key: "bias_instability_deg_h",
            ..
        })
    ));
    let mut c = bias_instability_config();
    c.noise = GyroNoise::white(1e-6)
        .unwrap()
        .with_bias_instability(SIGMA_B, 2.0 * TAU_S)
        .unwrap();
    assert!(matches!(
        c.build(),
        Err(FilterError::InvalidValue { ref key, .. }) if key == "bias_correlation_time_s"
    ));
}

/// The noisy truth draws its process noise per interval: the bias states wander with the
/// stationary 1σ of the bias instability (checked over 1000 truths at t = 360 s: the sample
/// variance of 3000 values from the stationary law has a relative standard error
/// √(2/3000) = 2.6 %, so 10 % is 3.9 of them), while without process noise it is the
/// nominal truth exactly.
#[test]
fn the_noisy_truth_has_the_stated_bias_statistics() {
    let sc = bias_instability_config().build().unwrap();
    let biases: Vec<usize> = [State::BX, State::BY, State::BZ]
        .iter()
        .map(|s| sc.position(*s).unwrap())
        .collect();
    let mut sum = 0.0;
    let mut n = 0.0;
    // Start each truth from the stationary law so that the final values are stationary too.
    for run in 0..1000 {
        let mut rng = run_rng(11, run);
        let start = sc
            .with(|c| {
                for &i in &biases {
                    let a: f64 = StandardNormal.sample(&mut rng);
                    c.truth[i] = SIGMA_B * a;
                }
            })
            .unwrap();
        let t = simulate_noisy_truth(&start, &mut rng).unwrap();
        for &i in &biases {
            sum += t.final_state()[i].powi(2);
            n += 1.0;
        }
    }
    let var = sum / n;
    assert!(
        rel(var, SIGMA_B * SIGMA_B) < 0.10,
        "{var} vs {}",
        SIGMA_B * SIGMA_B
    );

    let quiet = FilterSetup::default();
    let nominal = simulate_truth(&quiet).unwrap();
    let drawn = simulate_noisy_truth(&quiet, &mut run_rng(1, 0)).unwrap();
    assert_eq!(nominal, drawn);
}
