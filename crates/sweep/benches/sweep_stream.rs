//! Sweep throughput through the streaming path: a 64 × 128 ramp grid (8192 candidates, two
//! batches of the stream), φy bound only, every candidate feasible (ω0 from 0.7 to 1.4 °/s,
//! α from 0 to 3·10⁻⁴ °/s², one revolution within 600 s at ≤ 1.5 °/s), evaluated by the
//! `EvaluationStream` and folded into a `SweepAccumulator` that keeps no evaluation (as a
//! sweep past 10⁵ candidates does), without the refinement; on 1- and 2-thread pools.
//! Compared with `profile_eval/batch_256`, the difference is the cost of streaming (batch
//! barriers, the summaries).

use alignlab_model::units::{DEG_PER_S, DEG_PER_S2};
use alignlab_sweep::{
    EvaluationStream, Family, ObjectiveKind, ParamRange, Retention, Search, ShardSpec,
    SweepAccumulator, SweepDefinition,
};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn definition() -> SweepDefinition {
    let mut def = SweepDefinition::new(
        Family::ramp(),
        Search::Grid {
            ranges: vec![
                ParamRange::new("initial_rate", 0.7 * DEG_PER_S, 1.4 * DEG_PER_S, 64),
                ParamRange::new("acceleration", 0.0, 3e-4 * DEG_PER_S2, 128),
            ],
        },
    );
    def.settings.compute = vec![ObjectiveKind::PhiYBound];
    def.constraints.max_rate = 1.5 * DEG_PER_S;
    def.constraints.max_time_s = 600.0;
    def
}

fn sweep_stream(c: &mut Criterion) {
    let def = definition();
    let n = def.validate().expect("valid sweep");
    let mut group = c.benchmark_group("sweep_stream/ramp_grid_8192");
    group.sample_size(10);
    group.throughput(Throughput::Elements(n as u64));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        group.bench_function(format!("threads_{threads}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    let retention = Retention {
                        evaluations_up_to: 0,
                        ranking: false,
                    };
                    let mut acc = SweepAccumulator::new(&def, retention).expect("valid");
                    for e in EvaluationStream::new(&def, ShardSpec::whole(), None).expect("valid") {
                        acc.push(e);
                    }
                    black_box(acc)
                })
            });
        });
    }
    group.finish();
}

criterion_group!(benches, sweep_stream);
criterion_main!(benches);
