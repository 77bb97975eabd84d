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
