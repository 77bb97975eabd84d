//! The time series of a filter study: the Monte Carlo RMS against time (Eq. S1 of
//! `alignlab_filter::series`) and the bound against time (Eq. S2), checked against
//! independent computations of the same numbers.

use alignlab_filter::{FilterConfig, MonteCarloConfig, Scheme, analyze};
use alignlab_model::State;
use alignlab_model::printed::STATES;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// With one run the RMS is |error| of that run, which is run 0, the recorded history: equal
/// at every time, for every scheme and state; and its last value is Table 3's final RMS.
#[test]
fn one_run_rms_is_the_recorded_error() {
    let sc = FilterConfig {
        duration: 40.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let mc = MonteCarloConfig {
        runs: 1,
        seed: 5,
        randomize_prior: true,
    };
    let a = analyze(&sc, &Scheme::paper(&STATES), &mc).unwrap();
    assert_eq!(a.mc_rms_histories.len(), a.histories.len());
    for ((h, rms), rep) in a
        .histories
        .iter()
        .zip(&a.mc_rms_histories)
        .zip(&a.report.schemes)
    {
        assert_eq!(rms.scheme, h.scheme);
        assert_eq!(rms.times, h.times);
        assert_eq!(rms.states, h.states);
        for &st in STATES.iter().filter(|s| h.states.contains(&s.name())) {
            let e = h.error(st).unwrap();
            let r = rms.of(st.name()).unwrap();
            for (k, (e, r)) in e.iter().zip(r).enumerate() {
                assert_eq!(e.abs(), *r, "{} {} at step {k}", h.scheme, st.name());
            }
            let last = *r.last().unwrap();
            let table = rep.mc_rms.get(st.name()).unwrap();
            assert!(rel(last, table) < 1e-12, "{last} vs {table}");
        }
    }
}

/// Several blocks of runs (70 runs: blocks of 64 and 6): the same numbers on 1 and 2
/// threads, bitwise, and the last value equal to the final-time RMS.
#[test]
fn rms_is_deterministic_and_ends_at_the_final_rms() {
    let sc = FilterConfig {
        duration: 20.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let mc = MonteCarloConfig {
        runs: 70,
        seed: 11,
        randomize_prior: true,
    };
    let schemes = [Scheme::ii(&STATES)];
    let with = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| analyze(&sc, &schemes, &mc).unwrap())
    };
    let a = with(1);
    let b = with(2);
    assert_eq!(a.mc_rms_histories, b.mc_rms_histories);
    let rms = &a.mc_rms_histories[0];
    for st in ["phi_x", "phi_y", "phi_z", "k_y"] {
        let last = *rms.of(st).unwrap().last().unwrap();
        let table = a.report.schemes[0].mc_rms.get(st).unwrap();
        assert!(rel(last, table) < 1e-12, "{st}: {last} vs {table}");
    }
    // The prior is drawn per run: at t0 the RMS is near the prior σ (70 draws: within 35 %).
    let phi_y0 = rms.of("phi_y").unwrap()[0];
    let prior = sc.prior_sigma[1];
    assert!(rel(phi_y0, prior) < 0.35, "{phi_y0} vs prior {prior}");
}

/// The bound at t_k equals the final bound of the same study stopped at t_k (computed from
/// scratch on the shorter truth); it starts at the prior σ and ends at Table 3's bound.
#[test]
fn bound_history_equals_the_final_bound_of_shorter_runs() {
    let mc = MonteCarloConfig {
        runs: 1,
        ..MonteCarloConfig::default()
    };
    let schemes = Scheme::paper(&STATES);
    let long = FilterConfig {
        duration: 30.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let a = analyze(&long, &schemes, &mc).unwrap();
    for (b, rep) in a.bound_histories.iter().zip(&a.report.schemes) {
        assert_eq!(b.times.len(), 31);
        for (i, st) in b.states.iter().enumerate() {
            let pos = STATES.iter().position(|s| s.name() == *st).unwrap();
            assert_eq!(b.values[i][0], long.prior_sigma[pos], "{st} at t0");
            let last = *b.values[i].last().unwrap();
            let table = rep.bound.get(st).unwrap();
            assert!(
                rel(last, table) < 1e-9,
                "{} {st}: {last} vs {table}",
                b.scheme
            );
        }
    }
    for k in [1usize, 7, 18] {
        let short = FilterConfig {
            duration: k as f64,
            ..FilterConfig::default()
        }
        .build()
        .unwrap();
        let s = analyze(&short, &schemes, &mc).unwrap();
        for (b, rep) in a.bound_histories.iter().zip(&s.report.schemes) {
            for st in [State::PhiX, State::PhiY, State::PhiZ, State::KY] {
                let (Some(series), Some(fin)) = (b.of(st.name()), rep.bound.get(st.name())) else {
                    continue;
                };
                assert!(
                    rel(series[k], fin) < 1e-9,
                    "{} {} at t = {k} s: {} vs {fin}",
                    b.scheme,
                    st.name(),
                    series[k]
                );
            }
        }
    }
}

/// A Monte Carlo in shards (140 runs: blocks of 64, 64 and 12; three shards of one block):
/// the parts, each through a JSON round trip as a shard file carries them, merged in order
/// give the unsharded analysis bit for bit (report, RMS series, run 0); parts out of order,
/// missing, or of another run count are refused, and so are more shards than blocks.
#[test]
fn shards_of_the_monte_carlo_merge_to_the_unsharded_analysis() {
    use alignlab_filter::{MonteCarloPart, analyze_parts, monte_carlo_shard, shard_blocks};
    let sc = FilterConfig {
        duration: 20.0,
        ..FilterConfig::default()
    }
    .build()
    .unwrap();
    let mc = MonteCarloConfig {
        runs: 140,
        seed: 3,
        randomize_prior: true,
    };
    let schemes = Scheme::paper(&STATES);
    let target = alignlab_model::Target::default();
    let whole = analyze(&sc, &schemes, &mc).unwrap();
    let parts: Vec<MonteCarloPart> = (1..=3)
        .map(|i| {
            let p = monte_carlo_shard(&sc, &schemes, &mc, &target, i, 3, &|| {}).unwrap();
            serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap()
        })
        .collect();
    assert_eq!(
        parts.iter().map(|p| p.outcomes.len()).collect::<Vec<_>>(),
        [64, 64, 12]
    );
    let merged = analyze_parts(&sc, &schemes, &mc, &target, parts.clone()).unwrap();
    let json = |a: &alignlab_filter::FilterAnalysis| serde_json::to_string(&a.report).unwrap();
    assert_eq!(json(&merged), json(&whole));
    assert_eq!(merged.mc_rms_histories, whole.mc_rms_histories);
    let bits = |a: &alignlab_filter::FilterAnalysis| -> Vec<u64> {
        a.mc_rms_histories
            .iter()
            .flat_map(|s| s.values.iter().flatten().map(|v| v.to_bits()))
            .collect()
    };
    assert_eq!(bits(&merged), bits(&whole));
    assert_eq!(merged.histories, whole.histories);
    // Two shards (1 and 2 blocks) give the same again.
    let two: Vec<MonteCarloPart> = (1..=2)
        .map(|i| monte_carlo_shard(&sc, &schemes, &mc, &target, i, 2, &|| {}).unwrap())
        .collect();
    let m2 = analyze_parts(&sc, &schemes, &mc, &target, two).unwrap();
    assert_eq!(bits(&m2), bits(&whole));
    assert_eq!(json(&m2), json(&whole));
    // Refusals.
    let swapped = vec![parts[1].clone(), parts[0].clone(), parts[2].clone()];
    assert!(analyze_parts(&sc, &schemes, &mc, &target, swapped).is_err());
    assert!(analyze_parts(&sc, &schemes, &mc, &target, parts[..2].to_vec()).is_err());
    let other = MonteCarloConfig { runs: 139, ..mc };
    assert!(analyze_parts(&sc, &schemes, &other, &target, parts.clone()).is_err());
    assert!(shard_blocks(140, 1, 4).is_err(), "4 shards of 3 blocks");
    assert!(shard_blocks(140, 0, 3).is_err());
    assert!(shard_blocks(140, 4, 3).is_err());
    assert_eq!(shard_blocks(140, 2, 3).unwrap(), 1..2);
}
