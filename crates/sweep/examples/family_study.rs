//! Best profile per family against schemes I and II, for two envelopes: scheme II's own
//! (1.5 °/s, 360 s) and the paper's 10 min. φy bound (1σ, final time, 15 states) in arcsec.
//!
//! `cargo run --release -p alignlab-sweep --example family_study`

use alignlab_model::units::{ARCSEC, DEG_PER_S, DEG_PER_S2};
use alignlab_sweep::{
    Constraints, Family, ObjectiveKind, ParamRange, Search, SweepDefinition, run_sweep,
};
use std::f64::consts::{PI, TAU};

fn families() -> Vec<(Family, Search)> {
    let w = DEG_PER_S;
    let lhs = |ranges: Vec<ParamRange>, samples| Search::LatinHypercube {
        ranges,
        samples,
        seed: 5,
    };
    vec![
        (
            Family::ramp(),
            Search::Grid {
                ranges: vec![
                    ParamRange::new("initial_rate", 0.05 * w, 1.5 * w, 30),
                    ParamRange::new("acceleration", -0.01 * DEG_PER_S2, 0.02 * DEG_PER_S2, 31),
                ],
            },
        ),
        (
            Family::Sinusoidal { revolutions: 1.0 },
            lhs(
                vec![
                    ParamRange::new("mean_rate", 0.6 * w, 1.5 * w, 0),
                    ParamRange::new("amplitude", 0.0, 0.9 * w, 0),
                    ParamRange::new("period_s", 20.0, 1200.0, 0),
                    ParamRange::new("phase", -PI, PI, 0),
                ],
                1500,
            ),
        ),
        (
            Family::Piecewise {
                levels: 3,
                durations_s: None,
                transition_s: 2.0,
                revolutions: 1.0,
            },
            lhs(
                vec![
                    ParamRange::new("rate_1", 0.0, 1.5 * w, 0),
                    ParamRange::new("rate_2", 0.0, 1.5 * w, 0),
                    ParamRange::new("rate_3", 0.1 * w, 1.5 * w, 0),
                    ParamRange::new("level_s", 20.0, 300.0, 0),
                ],
                1500,
            ),
        ),
        (
            Family::StopAndGo {
                positions: 2,
                transition_s: 2.0,
            },
            Search::Grid {
                ranges: vec![
                    ParamRange::new("dwell_s", 0.0, 150.0, 31),
                    ParamRange::new("slew_rate", 0.2 * w, 1.5 * w, 27),
                ],
            },
        ),
        (
            Family::StopAndGo {
                positions: 4,
                transition_s: 2.0,
            },
            Search::Grid {
                ranges: vec![
                    ParamRange::new("dwell_s", 0.0, 100.0, 26),
                    ParamRange::new("slew_rate", 0.3 * w, 1.5 * w, 25),
                ],
            },
        ),
        (
            Family::Reversing {
                cycles: 1,
                transition_s: 2.0,
            },
            Search::Grid {
                ranges: vec![
                    ParamRange::new("rate", 0.2 * w, 1.5 * w, 27),
                    ParamRange::new("swing", PI / 4.0, 2.0 * TAU, 29),
                ],
            },
        ),
        (
            Family::Revolutions,
            Search::Grid {
                ranges: vec![
                    ParamRange::new("rate", 0.1 * w, 1.5 * w, 29),
                    ParamRange::new("revolutions", 0.25, 3.0, 23),
                ],
            },
        ),
    ]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for (label, constraints) in [
        (
            "scheme II envelope: 1.5 °/s, 1 °/s², 360 s",
            Constraints::scheme_ii_envelope(),
        ),
        (
            "paper limit: 1.5 °/s, 1 °/s², 600 s",
            Constraints::default(),
        ),
    ] {
        println!("\n## {label}\n");
        println!(
            "| family | candidates | feasible | best φy bound (″) | T (s) | parameters (SI) |"
        );
        println!("|---|---|---|---|---|---|");
        let mut refs = None;
        for (family, search) in families() {
            let name = if let Family::StopAndGo { positions, .. } = &family {
                format!("indexing {positions}-pos")
            } else {
                family.name().to_string()
            };
            let mut def = SweepDefinition::new(family, search);
            def.constraints = constraints;
            def.settings.compute = vec![ObjectiveKind::PhiYBound];
            def.refine.starts = 3;
            def.refine.max_iterations = 120;
            let t0 = std::time::Instant::now();
            let r = run_sweep(&def, None)?;
            let dt = t0.elapsed().as_secs_f64();
            match &r.best {
                Some(b) => {
                    let e = &b.evaluation;
                    let bound = e
                        .objectives
                        .as_ref()
                        .and_then(|o| o.phi_y_bound)
                        .unwrap_or(f64::NAN);
                    let ps: Vec<String> = e
                        .parameters
                        .iter()
                        .map(|p| format!("{}={:.6e}", p.name, p.value))
                        .collect();
                    println!(
                        "| {name} | {} | {} | {:.4} ({}) | {:.1} | {} | {:.2} s |",
                        r.candidates,
                        r.feasible,
                        bound / ARCSEC,
                        b.source,
                        e.alignment_time_s.unwrap_or(f64::NAN),
                        ps.join(" "),
                        dt
                    );
                }
                None => println!("| {name} | {} | 0 | — | — | — |", r.candidates),
            }
            refs.get_or_insert(r.reference_profiles);
        }
        for rp in refs.unwrap_or_default() {
            let e = &rp.evaluation;
            let bound = e.objectives.as_ref().and_then(|o| o.phi_y_bound);
            println!(
                "| reference {} | 1 | {} | {} | {:.1} | feasible = {} |",
                rp.source,
                u8::from(e.feasible),
                bound.map_or("—".into(), |b| format!("{:.4}", b / ARCSEC)),
                e.alignment_time_s.unwrap_or(f64::NAN),
                e.feasible
            );
        }
    }
    Ok(())
}
