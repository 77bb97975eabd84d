//! Criterion benchmark of the scheme II PWCS analysis: 179 segments of 2 s, 15 states,
//! SOM (5370 × 15) + SVD, on one core.
//!
//! `scheme_ii_som_svd_workspace` is the production path (R factor streamed segment by
//! segment, faer SVD of R, reused workspace); `scheme_ii_analyze` adds the result assembly.
//! For comparison, `scheme_ii_full_som_build` builds the full 5370 × 15 matrix with automatic
//! Jacobians and `scheme_ii_naive_svd_of_full_som` takes faer's SVD of it directly.

use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site};
use alignlab_observability::{ObservabilityProblem, SomWorkspace, analyze, segment_starts};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn scheme_ii(c: &mut Criterion) {
    let model = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii());
    let problem = ObservabilityProblem::new(&model, segment_starts(2.0, 2.0, 360.0).unwrap());
    let mut ws = SomWorkspace::new(15);
    c.bench_function("observability/scheme_ii_som_svd_workspace", |b| {
        b.iter(|| {
            let (s, _) = ws
                .decompose(black_box(&model), black_box(&problem))
                .unwrap();
            black_box(s[14])
        });
    });
    c.bench_function("observability/scheme_ii_full_som_build", |b| {
        b.iter(|| {
            black_box(
                alignlab_observability::stripped_observability(
                    black_box(&model),
                    black_box(&problem),
                )
                .unwrap()[(0, 0)],
            )
        });
    });
    let q = alignlab_observability::stripped_observability(&model, &problem).unwrap();
    c.bench_function("observability/scheme_ii_naive_svd_of_full_som", |b| {
        b.iter(|| black_box(q.singular_values().unwrap()[14]));
    });
    c.bench_function("observability/scheme_ii_analyze", |b| {
        b.iter(|| {
            black_box(
                analyze(black_box(&model), black_box(&problem))
                    .unwrap()
                    .rank,
            )
        });
    });
}

criterion_group!(benches, scheme_ii);
criterion_main!(benches);
