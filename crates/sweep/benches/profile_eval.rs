//! Profile evaluation with the default objective (the φy Cramér-Rao bound at the end of the
//! alignment): one revolution, 360 s at 1 Hz, 15 states. Single-profile time, and the
//! throughput of a batch of distinct ramp profiles on 1- and 2-thread rayon pools.

use alignlab_model::RotationProfile;
use alignlab_model::units::{DEG_PER_S, DEG_PER_S2};
use alignlab_sweep::{EvalSettings, Evaluator, Workspace};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;
use std::hint::black_box;

fn profiles(n: usize) -> Vec<RotationProfile> {
    // Ramps through scheme II's neighbourhood; each ends near 360 s, evaluated over 360 s.
    (0..n)
        .map(|i| {
            let u = i as f64 / n as f64;
            RotationProfile::ramp((0.4 + 0.2 * u) * DEG_PER_S, DEG_PER_S2 / 360.0).expect("finite")
        })
        .collect()
}

fn profile_eval(c: &mut Criterion) {
    let ev = Evaluator::new(&EvalSettings::bound_only()).expect("valid defaults");
    let mut ws = Workspace::default();
    let p = RotationProfile::scheme_ii();
    c.bench_function("profile_eval/single_scheme_ii", |b| {
        b.iter(|| black_box(ev.evaluate(&mut ws, black_box(&p), 360.0).expect("finite")));
    });
    let batch = profiles(256);
    let mut group = c.benchmark_group("profile_eval/batch_256");
    group.throughput(Throughput::Elements(batch.len() as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    let out: Vec<f64> = batch
                        .par_iter()
                        .map_init(Workspace::default, |ws, p| {
                            ev.evaluate(ws, p, 360.0)
                                .expect("finite")
                                .phi_y_bound
                                .unwrap_or(f64::NAN)
                        })
                        .collect();
                    black_box(out)
                })
            });
        });
    }
    group.finish();
}

criterion_group!(benches, profile_eval);
criterion_main!(benches);
