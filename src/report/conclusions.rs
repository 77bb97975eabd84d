//! The "which conclusions survive" page: the paper's headline results (the SOM rank of
//! schemes I and II; Table 3's φy bound of schemes II-V) under each error model and each gyro
//! noise reading, in one table, and what changes, read off the numbers.
//!
//! The φy entries are the 1σ bound at the end of the run: the Fisher bound under white noise,
//! the Riccati posterior along the nominal trajectory when the reading drives bias states.

use super::{Assumption, Contribution};
use alignlab_model::State;
use alignlab_model::units::ARCSEC;
use alignlab_observability::{ObservabilityProblem, analyze};
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::ConclusionsScenario;
use alignlab_scenario::conclusions::{FilterCell, NoiseReading};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// SOM rank of each case under one model.
#[derive(Clone, Debug, Serialize)]
pub struct ModelRanks {
    pub model: String,
    /// (case name, rank, number of states).
    pub cases: Vec<(String, usize, usize)>,
}

/// φy bound of each scheme under one model and reading.
#[derive(Clone, Debug, Serialize)]
pub struct BoundCell {
    pub model: String,
    pub reading: String,
    /// The model the filter ran (e.g. printed_gauss_markov for printed with bias states).
    pub filter_model: Option<String>,
    /// (scheme name, φy 1σ bound at the end, rad), in the filter file's order.
    pub phi_y_bound: Vec<(String, f64)>,
    /// Why the combination is not available, when it is not.
    pub not_available: Option<String>,
}

/// The page's results (`<stem>.json`; SI).
#[derive(Clone, Debug, Serialize)]
pub struct ConclusionsOutput {
    pub readings: Vec<NoiseReading>,
    pub som_rank: Vec<ModelRanks>,
    pub bounds: Vec<BoundCell>,
}

/// Run every model × reading.
///
/// # Errors
/// Any observability or filter error.
pub fn run(s: &ConclusionsScenario) -> anyhow::Result<ConclusionsOutput> {
    let mut som_rank = Vec::new();
    for (model, obs) in s.models.iter().zip(&s.observability) {
        let mut cases = Vec::new();
        for case in &obs.cases {
            let platform = obs.platform(case);
            let problem = ObservabilityProblem {
                tolerance: obs.tolerance,
                ..ObservabilityProblem::new(&platform, case.segment_starts_s.clone())
            };
            let a = analyze(&platform, &problem)?;
            cases.push((case.name.clone(), a.rank, obs.model.states().len()));
        }
        som_rank.push(ModelRanks {
            model: model.clone(),
            cases,
        });
    }
    let mut bounds = Vec::new();
    for (model, row) in s.models.iter().zip(&s.filter) {
        for (reading, cell) in s.readings.iter().zip(row) {
            let out = match cell {
                FilterCell::NotAvailable(why) => BoundCell {
                    model: model.clone(),
                    reading: reading.name.clone(),
                    filter_model: None,
                    phi_y_bound: Vec::new(),
                    not_available: Some(why.clone()),
                },
                FilterCell::Run(f) => {
                    let mut slots: Vec<Option<f64>> = vec![None; f.schemes.len()];
                    for (premise, idx) in f.groups() {
                        let sim = f.simulation(premise);
                        let schemes: Vec<_> =
                            idx.iter().map(|&i| f.schemes[i].scheme.clone()).collect();
                        let b = alignlab_filter::bounds(&sim, &schemes)?;
                        for (&i, bound) in idx.iter().zip(&b) {
                            let pos = bound
                                .estimated
                                .iter()
                                .position(|st| st == State::PhiY)
                                .ok_or_else(|| {
                                    anyhow::anyhow!(
                                        "scheme {:?} does not estimate phi_y",
                                        f.schemes[i].scheme.name
                                    )
                                })?;
                            slots[i] = Some(bound.final_sigma()[pos]);
                        }
                    }
                    let phi_y_bound = f
                        .schemes
                        .iter()
                        .zip(slots)
                        .map(|(sc, v)| {
                            v.map(|v| (sc.scheme.name.clone(), v))
                                .ok_or_else(|| anyhow::anyhow!("scheme {} not run", sc.scheme.name))
                        })
                        .collect::<anyhow::Result<Vec<_>>>()?;
                    BoundCell {
                        model: model.clone(),
                        reading: reading.name.clone(),
                        filter_model: Some(f.model.name().to_owned()),
                        phi_y_bound,
                        not_available: None,
                    }
                }
            };
            bounds.push(out);
        }
    }
    Ok(ConclusionsOutput {
        readings: s.readings.clone(),
        som_rank,
        bounds,
    })
}

fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

fn find<'a>(out: &'a ConclusionsOutput, model: &str, reading: &str) -> Option<&'a BoundCell> {
    out.bounds
        .iter()
        .find(|b| b.model == model && b.reading == reading)
}

fn bound_of(cell: &BoundCell, scheme: &str) -> Option<f64> {
    cell.phi_y_bound
        .iter()
        .find(|(n, _)| n == scheme)
        .map(|(_, v)| *v)
}

/// "What changes and why", from the numbers.
fn changes(s: &ConclusionsScenario, out: &ConclusionsOutput) -> Vec<String> {
    let mut notes = Vec::new();
    // SOM rank across models.
    if let Some(first) = out.som_rank.first() {
        for (k, (case, rank, n)) in first.cases.iter().enumerate() {
            let others: Vec<String> = out
                .som_rank
                .iter()
                .skip(1)
                .filter_map(|m| m.cases.get(k).map(|c| (m, c)))
                .filter(|(_, c)| c.1 != *rank)
                .map(|(m, c)| format!("{} under {}", c.1, m.model))
                .collect();
            if others.is_empty() {
                notes.push(format!(
                    "The SOM rank of {case} is {rank} of {n} under every model: this conclusion \
                     survives."
                ));
            } else {
                notes.push(format!(
                    "The SOM rank of {case} is {rank} of {n} under {} but {}: the rank is a \
                     property of the printed equations, not of the platform (the consistent \
                     mechanisations add the relabelling directions to the null space).",
                    first.model,
                    others.join(", ")
                ));
            }
        }
    }
    // φy bound: model dependence at the first reading, noise dependence for the first model.
    let (Some(m0), Some(r0)) = (s.models.first(), s.readings.first()) else {
        return notes;
    };
    if let Some(base) = find(out, m0, &r0.name) {
        for m in s.models.iter().skip(1) {
            let Some(cell) = find(out, m, &r0.name) else {
                continue;
            };
            let ratios: Vec<String> = base
                .phi_y_bound
                .iter()
                .filter_map(|(n, v)| bound_of(cell, n).map(|w| format!("{n} ×{:.3}", w / v)))
                .collect();
            if !ratios.is_empty() {
                notes.push(format!(
                    "At reading {}, the φy bounds under {m} relative to {m0}: {}.",
                    r0.name,
                    ratios.join(", ")
                ));
            }
        }
        // Ordering of schemes per model at the first reading.
        for m in &s.models {
            if let Some(cell) = find(out, m, &r0.name) {
                let mut v = cell.phi_y_bound.clone();
                v.sort_by(|a, b| a.1.total_cmp(&b.1));
                if let (Some(best), Some(worst)) = (v.first(), v.last()) {
                    notes.push(format!(
                        "Under {m} at reading {}, the smallest φy bound is {}'s ({}″), the \
                         largest {}'s ({}″).",
                        r0.name,
                        best.0,
                        arcsec(best.1),
                        worst.0,
                        arcsec(worst.1)
                    ));
                }
            }
        }
    }
    // Bias instability against white noise alone (same ARW) for the first model.
    for r in s.readings.iter().filter(|r| r.bias_instability.is_some()) {
        let white = s
            .readings
            .iter()
            .find(|w| w.bias_instability.is_none() && w.arw_deg_rt_h == r.arw_deg_rt_h);
        let (Some(w), Some(cb)) = (white, find(out, m0, &r.name)) else {
            continue;
        };
        let Some(cw) = find(out, m0, &w.name) else {
            continue;
        };
        let pairs: Vec<(String, f64)> = cw
            .phi_y_bound
            .iter()
            .filter_map(|(n, v)| bound_of(cb, n).map(|b| (n.clone(), b / v)))
            .collect();
        let Some(max) = pairs.iter().map(|p| p.1).reduce(f64::max) else {
            continue;
        };
        let ratios: Vec<String> = pairs.iter().map(|(n, q)| format!("{n} ×{q:.3}")).collect();
        let why = if max < 1.1 {
            format!(
                "at most {:.1} %: over this run the white noise's bound dominates the \
                 information the Gauss-Markov biases take away, so the conclusion at reading {} \
                 carries over",
                (max - 1.0) * 100.0,
                w.name
            )
        } else {
            "the Gauss-Markov biases are process noise the filter keeps estimating, and they \
             take information from φy"
                .to_owned()
        };
        notes.push(format!(
            "Under {m0} ({}), adding the bias instability of reading {} to reading {} \
             multiplies the φy bounds by {}: {why}.",
            cb.filter_model.as_deref().unwrap_or(m0),
            r.name,
            w.name,
            ratios.join(", ")
        ));
    }
    notes
}

/// Write the page `paper/<stem>.md` and `<stem>.json`.
///
/// # Errors
/// Any analysis or write error.
pub fn write(stem: &str, s: &ConclusionsScenario, dir: &Path) -> anyhow::Result<Contribution> {
    let out = run(s)?;
    super::write_json(dir, stem, &out)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(s.title.clone(), page);
    let mut md = format!("# {}\n\n", s.title);
    if let Some(d) = &s.description {
        let _ = writeln!(md, "{d}\n");
    }
    let _ = writeln!(
        md,
        "Rows: the SOM rank of the cases of `{}` (schemes I and II), and the 1σ bound \
         on φy at the end of the run of the schemes of `{}` (Table 3's set-up). The \
         φy bound is the Fisher (Cramér-Rao) bound under white noise and the Riccati posterior \
         along the nominal trajectory when a reading has bias instability; no Monte Carlo. Each \
         filter cell runs at the reading's density, not at the filter file's fitted one. The \
         sensitivity ranking and the best profile per sweep family are not in this table.\n",
        s.observability_file, s.filter_file
    );
    let mut header = vec!["Result".to_owned(), "Model".to_owned()];
    header.extend(s.readings.iter().map(|r| r.name.clone()));
    let mut align = vec![Align::Left, Align::Left];
    align.extend(s.readings.iter().map(|_| Align::Right));
    let mut t = Table::new(header).with_align(&align);
    for m in &out.som_rank {
        for (case, rank, n) in &m.cases {
            let mut row = vec![format!("SOM rank, {case}"), m.model.clone()];
            row.extend(s.readings.iter().map(|_| format!("{rank} of {n}")));
            t.push_row(row)?;
        }
    }
    let schemes: Vec<String> = out
        .bounds
        .iter()
        .find(|b| b.not_available.is_none())
        .map(|b| b.phi_y_bound.iter().map(|(n, _)| n.clone()).collect())
        .unwrap_or_default();
    for scheme in &schemes {
        for m in &s.models {
            let mut row = vec![format!("φy bound (″), {scheme}"), m.clone()];
            for r in &s.readings {
                let cell = find(&out, m, &r.name);
                row.push(match cell {
                    Some(BoundCell {
                        not_available: Some(why),
                        ..
                    }) => why.clone(),
                    Some(b) => bound_of(b, scheme).map_or_else(|| "—".to_owned(), arcsec),
                    None => "—".to_owned(),
                });
            }
            t.push_row(row)?;
        }
    }
    let _ = writeln!(md, "{}\n", t.to_markdown());
    md.push_str("## Noise readings\n\n");
    for r in &s.readings {
        let bias = match r.bias_instability {
            Some((b, tau)) => format!(
                " plus {} °/h bias instability (Gauss-Markov b_x, b_y, b_z, τ = {} s; for \
                 printed the filter runs printed_gauss_markov)",
                format_sig(b, 3),
                format_sig(tau, 4)
            ),
            None => String::new(),
        };
        let _ = writeln!(
            md,
            "- {}: white gyro noise {} °/√h{bias}.",
            r.name,
            format_sig(r.arw_deg_rt_h, 3)
        );
        c.assumptions.push(Assumption {
            what: format!("noise reading {}", r.name),
            value: format!("{} °/√h{bias}", format_sig(r.arw_deg_rt_h, 3)),
            source: "analysis file".to_owned(),
        });
    }
    md.push_str("\n## What changes and why\n\n");
    let notes = changes(s, &out);
    for n in &notes {
        let _ = writeln!(md, "- {n}");
    }
    md.push('\n');
    c.summary
        .push(notes.first().cloned().unwrap_or_else(|| s.title.clone()));
    c.tables.push((s.title.clone(), t));
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}
