//! One objective evaluation, one gradient, and a whole design at N = 32 (8 starts), at the
//! paper's limits (1.5 °/s, 360 s, 1 °/s²).

use alignlab_design::{
    DesignDefinition, DesignLimits, DesignObjective, KnotGrid, SpgConfig, run_design,
};
use alignlab_model::RotationProfile;
use alignlab_model::units::{DEG_PER_S, DEG_PER_S2};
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
    }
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
    let mut g = c.benchmark_group("design_full");
    g.sample_size(10);
    g.bench_function("design_n32_8_starts", |b| {
        b.iter(|| run_design(black_box(&def)).unwrap());
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
