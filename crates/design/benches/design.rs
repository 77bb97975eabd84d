//! One objective evaluation, one gradient, and a whole design at N = 32 (8 starts), at the
//! paper's limits (1.5 °/s, 360 s, 1 °/s²), under white noise; and the bound and gradient
//! under bias instability (the Riccati recursion and its adjoint, 18 states).

use alignlab_design::{
    DesignDefinition, DesignLimits, DesignObjective, KnotGrid, NoiseModel, SpgConfig, run_design,
};
use alignlab_model::units::{DEG_PER_H, DEG_PER_S, DEG_PER_S2};
use alignlab_model::{GyroNoise, ModelKind, RotationProfile};
use alignlab_sweep::{EvalSettings, ObjectiveKind};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn definition() -> DesignDefinition {
    DesignDefinition {
        grid: KnotGrid::new(32, 360.0).unwrap(),
        limits: DesignLimits {
            max_rate: 1.5 * DEG_PER_S,
            max_acceleration: DEG_PER_S2,
            max_azimuth: None,
            ends_at_rest: false,
        },
        settings: EvalSettings::bound_only(),
        objective: ObjectiveKind::PhiYBound,
        spg: SpgConfig::default(),
        random_starts: 6,
        seed: 1,
        families: Vec::new(),
        monte_carlo: None,
        driving_noise: None,
        reference_model: None,
    }
}

/// The printed model with Gauss-Markov bias states (τ = 600 s) under 0.01 °/h of bias
/// instability on top of the white noise.
fn driven_objective(grid: KnotGrid) -> DesignObjective {
    let mut s = EvalSettings::for_model(ModelKind::printed_gauss_markov(600.0).unwrap());
    s.compute = vec![ObjectiveKind::PhiYBound];
    let gyro = GyroNoise::from_sigma_at_interval(s.noise_sigma, s.sample_interval_s)
        .unwrap()
        .with_bias_instability(0.01 * DEG_PER_H, 600.0)
        .unwrap();
    DesignObjective::new(grid, &s, ObjectiveKind::PhiYBound)
        .unwrap()
        .with_noise(NoiseModel::Driven {
            sigma: s.noise_sigma,
            gyro,
        })
        .unwrap()
}

fn bench(c: &mut Criterion) {
    let def = definition();
    let obj = DesignObjective::new(def.grid, &def.settings, def.objective).unwrap();
    let q = def.grid.sample(&RotationProfile::scheme_ii());
    c.bench_function("design_objective_n32", |b| {
        b.iter(|| obj.value(black_box(&q)).unwrap());
    });
    c.bench_function("design_gradient_n32", |b| {
        b.iter(|| obj.value_gradient(black_box(&q)).unwrap());
    });
    let driven = driven_objective(def.grid);
    c.bench_function("design_riccati_objective_n32", |b| {
        b.iter(|| driven.value(black_box(&q)).unwrap());
    });
    c.bench_function("design_riccati_gradient_n32", |b| {
        b.iter(|| driven.value_gradient(black_box(&q)).unwrap());
    });
    let mut g = c.benchmark_group("design_full");
    g.sample_size(10);
    g.bench_function("design_n32_8_starts", |b| {
        b.iter(|| run_design(black_box(&def)).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
