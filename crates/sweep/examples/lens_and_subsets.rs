//! Which lens predicts the Monte Carlo φy error (Spearman ρ over a sinusoidal-family sweep),
//! and the state-subset table (schemes II-V and every subset dropping up to 2 coefficients).
//!
//! `cargo run --release -p alignlab-sweep --example lens_and_subsets`

use alignlab_filter::{FilterSetup, Scheme};
use alignlab_model::units::{ARCSEC, DEG_PER_S};
use alignlab_sweep::{
    Family, LensConfig, ParamRange, Search, SweepDefinition, drop_up_to, lens_study, run_sweep,
    subset_table,
};
use std::f64::consts::PI;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let w = DEG_PER_S;
    let mut def = SweepDefinition::new(
        Family::Sinusoidal { revolutions: 1.0 },
        Search::LatinHypercube {
            ranges: vec![
                ParamRange::new("mean_rate", 0.6 * w, 1.5 * w, 0),
                ParamRange::new("amplitude", 0.0, 0.9 * w, 0),
                ParamRange::new("period_s", 20.0, 1200.0, 0),
                ParamRange::new("phase", -PI, PI, 0),
            ],
            samples: 300,
            seed: 11,
        },
    );
    def.refine.starts = 0;
    let t0 = std::time::Instant::now();
    let r = run_sweep(&def, None)?;
    println!(
        "sweep: {} candidates, {} feasible, all objectives, {:.2} s",
        r.candidates,
        r.feasible,
        t0.elapsed().as_secs_f64()
    );
    let cfg = LensConfig {
        profiles: 12,
        runs: 40,
        seed: 20_180_104,
    };
    let t0 = std::time::Instant::now();
    let lens = lens_study(&r, &cfg)?;
    println!(
        "lens study ({} profiles × {} runs, {:.1} s):",
        cfg.profiles,
        cfg.runs,
        t0.elapsed().as_secs_f64()
    );
    for p in &lens.profiles {
        println!(
            "  candidate {:4}: MC RMS φy {:8.3}″, bound {:8.3}″",
            p.index,
            p.rms_phi_y / ARCSEC,
            p.objectives.phi_y_bound.unwrap_or(f64::NAN) / ARCSEC
        );
    }
    println!("| objective | Spearman ρ with MC RMS φy |\n|---|---|");
    for c in &lens.correlations {
        println!(
            "| {} | {} |",
            c.objective.name(),
            c.spearman.map_or("—".into(), |v| format!("{v:.3}"))
        );
    }

    let sc = FilterSetup::default();
    let mut cands = Scheme::paper(sc.model.states());
    cands.extend(drop_up_to(sc.model.states(), 2)?);
    let t0 = std::time::Instant::now();
    let cands = alignlab_sweep::Candidate::each(cands, sc.transport_frame);
    let table = subset_table(&sc, &cands, 2.0, 2.0)?;
    println!(
        "\nsubset table ({} rows, {:.2} s), best 12 and the paper's schemes:",
        table.rows.len(),
        t0.elapsed().as_secs_f64()
    );
    println!(
        "| subset | rank | σ_min | bound φx φy φz (″) | total RSS φx φy φz (″) |\n|---|---|---|---|---|"
    );
    for (k, row) in table.rows.iter().enumerate() {
        if k < 12 || ["II", "III", "IV", "V"].contains(&row.name.as_str()) {
            let f = |v: &[Option<f64>; 3]| {
                v.iter()
                    .map(|x| x.map_or("—".into(), |x| format!("{:.3}", x / ARCSEC)))
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            println!(
                "| {} (#{}) | {} | {:.3e} | {} | {} |",
                row.name,
                k + 1,
                row.som_rank,
                row.som_min_singular_value,
                f(&row.bound),
                f(&row.total_rss)
            );
        }
    }
    Ok(())
}
