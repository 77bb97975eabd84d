//! One full scheme II output-sensitivity run: 360 s, 1 Hz outputs, all 15 parameters, the
//! default step (latitude 45°, nominal point zero).

use alignlab_model::printed::{N_STATES, Printed};
use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site, propagate_step};
use alignlab_sensitivity::{SensitivityConfig, SensitivityProblem, SensitivitySeries};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn problem() -> SensitivityProblem {
    let model = PlatformModel::new(
        Site::new(45.0 * DEG).expect("45° is a valid latitude"),
        RotationProfile::scheme_ii(),
    );
    SensitivityProblem::new(
        model,
        &SensitivityConfig::new(&alignlab_model::printed::STATES),
    )
    .expect("valid defaults")
}

fn scheme_ii(c: &mut Criterion) {
    let p = problem();
    let mut series = SensitivitySeries::default();
    // The series of Σ into a reused workspace (what the report's figures need).
    c.bench_function("scheme_ii/evaluate_into", |b| {
        b.iter(|| {
            p.evaluate_into(black_box(&mut series)).expect("finite");
            black_box(series.len())
        });
    });
    // The characteristics only, allocation-free (what sweeps need).
    c.bench_function("scheme_ii/characteristic", |b| {
        b.iter(|| black_box(p.characteristic().expect("finite")));
    });
    // One 1 s filter step with its 3 × 15 Jacobian (the filter crate's per-sample call).
    let x: [f64; N_STATES] = p.nominal().try_into().expect("printed");
    let m = Printed::new(&p.model().site, &p.model().profile);
    c.bench_function("scheme_ii/propagate_step_1s", |b| {
        b.iter(|| black_box(propagate_step(&m, black_box(&x), 100.0, 101.0, 2)));
    });
    // Everything the CLI prints, including the halved-step convergence check (≈ 3 runs).
    c.bench_function("scheme_ii/analyze", |b| {
        b.iter(|| black_box(p.analyze().expect("finite")));
    });
}

criterion_group!(benches, scheme_ii);
criterion_main!(benches);
