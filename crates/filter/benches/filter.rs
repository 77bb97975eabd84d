//! Benchmarks: one 15-state EKF over 360 s at 1 Hz (target < 1 ms) and a 1000-run Monte
//! Carlo of scheme II (target < 1 s on 2 cores), plus the 1000-run Monte Carlo of all four
//! schemes II-V.

use alignlab_filter::{
    EkfConfig, FilterSetup, MonteCarloConfig, Scheme, measure, monte_carlo, run_ekf, run_rng,
    simulate_truth,
};
use alignlab_model::StateSet;
use alignlab_model::printed::STATES;
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn ekf_15_states(c: &mut Criterion) {
    let sc = FilterSetup::default();
    let truth = simulate_truth(&sc).unwrap();
    let meas = measure(&truth, sc.noise_sigma(), &mut run_rng(1, 0));
    let cfg = EkfConfig {
        model: &sc.model,
        estimated: StateSet::all(&STATES),
        initial: sc.prior_mean.clone(),
        prior_sigma: sc.prior_sigma.clone(),
        process_noise_psd: sc.process_noise_psd.clone(),
        noise_sigma: sc.noise_sigma(),
        gyro_noise: None,
        substeps: sc.filter_substeps,
    };
    c.bench_function("ekf_15_states_360_s_1_hz", |b| {
        b.iter(|| run_ekf(black_box(&cfg), black_box(&meas), false).unwrap());
    });
}

fn monte_carlo_1000(c: &mut Criterion) {
    let sc = FilterSetup::default();
    let truth = simulate_truth(&sc).unwrap();
    let mc = MonteCarloConfig {
        runs: 1000,
        ..MonteCarloConfig::default()
    };
    let mut g = c.benchmark_group("monte_carlo_1000_runs");
    g.sample_size(10);
    g.bench_function("scheme_ii", |b| {
        b.iter(|| monte_carlo(&sc, &[Scheme::ii(&STATES)], black_box(&truth), &mc).unwrap());
    });
    g.bench_function("schemes_ii_to_v", |b| {
        b.iter(|| monte_carlo(&sc, &Scheme::paper(&STATES), black_box(&truth), &mc).unwrap());
    });
    g.finish();
}

criterion_group!(benches, ekf_15_states, monte_carlo_1000);
criterion_main!(benches);
