//! The report page of a sweep analysis (`sweep-ramp`, `sweep-families`): what was searched,
//! the best profiles against scheme II, the reference profiles, the lens study.

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::sweep::{
    SCHEME_II_RATE_DEG_S, SCHEME_II_TIME_S, best_within, bound_arcsec, infeasible_counts, num,
    params_text, reference, reference_name, write_figures,
};
use alignlab_model::units::{DEG_PER_H, DEG_PER_S, DEG_PER_S2};
use alignlab_report::{Align, Table};
use alignlab_scenario::SweepScenario;
use alignlab_sweep::{Evaluation, ObjectiveKind, Search};
use std::fmt::Write as _;
use std::path::Path;

fn som_rank(e: &Evaluation) -> Option<usize> {
    e.objectives.as_ref().and_then(|o| o.som_rank)
}

/// `of_paper`: the file is one of the paper's (its claims about schemes I and II are judged).
pub fn write(
    stem: &str,
    scenario: &SweepScenario,
    out: crate::cmd::sweep::SweepOutput,
    dir: &Path,
    of_paper: bool,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &out)?;
    let figures = write_figures(&out, dir, stem)?;
    let page = format!("paper/{stem}.md");
    // Every result names its model and quantity: the title carries both. The paper's claims
    // about schemes I and II are read off the printed model's φy pages only.
    let (sym, quantity) = (out.quantity.symbol(), out.quantity.label());
    let paper = of_paper
        && out.model == alignlab_model::ModelKind::Printed
        && out.quantity.single_state() == Some(alignlab_model::State::PhiY);
    let title = format!(
        "{} — model {}, {quantity}",
        scenario.title,
        out.model.name()
    );
    let mut c = Contribution::new(title.clone(), page.clone())
        .with_model(super::model_label(&out.model, out.target.as_ref()))
        .with_paper_file(of_paper);
    let mut md = format!(
        "# {title}\n\n{}",
        super::model_line(&out.model, out.target.as_ref())
    );
    if let Some(d) = &scenario.description {
        let _ = writeln!(md, "{d}\n");
    }
    let Some(first) = scenario.families.first() else {
        anyhow::bail!("a sweep without families");
    };
    let d = &first.definition;
    let lim = &d.constraints;
    let st = &d.settings;
    let candidates: usize = out.families.iter().map(|f| f.result.candidates).sum();
    let feasible: usize = out.families.iter().map(|f| f.result.feasible).sum();
    let settings = format!(
        "Searched: {} famil{} ({}), {candidates} candidate profiles of which {feasible} feasible, {}. \
         Limits: |ω| ≤ {} °/s, |dω/dt| ≤ {} °/s², alignment T ≤ {} s (infeasible profiles are reported with the reason, not clipped). \
         Objective: the Cramér-Rao bound (1σ) of the {quantity} at the end of the alignment under the {} model for {} states, \
         latitude {}°, gyro outputs every {} s with {} °/h (1σ) noise, linearised about {}.",
        out.families.len(),
        if out.families.len() == 1 { "y" } else { "ies" },
        out.families
            .iter()
            .map(|f| {
                let how = match &f.result.definition.search {
                    Search::Grid { ranges } => format!(
                        "grid {}",
                        ranges
                            .iter()
                            .map(|r| r.steps.to_string())
                            .collect::<Vec<_>>()
                            .join("×")
                    ),
                    Search::LatinHypercube { samples, seed, .. } => {
                        format!("Latin hypercube of {samples}, seed {seed}")
                    }
                };
                format!("{}: {how}", f.name)
            })
            .collect::<Vec<_>>()
            .join("; "),
        if d.refine.starts > 0 {
            format!(
                "then Nelder-Mead from the {} best of each family ({} iterations at most) inside the search box and the limits",
                d.refine.starts, d.refine.max_iterations
            )
        } else {
            "no refinement".to_owned()
        },
        num(lim.max_rate / DEG_PER_S),
        num(lim.max_acceleration / DEG_PER_S2),
        num(lim.max_time_s),
        out.model.name(),
        st.estimated.len(),
        scenario.latitude_deg,
        num(st.sample_interval_s),
        num(st.noise_sigma / DEG_PER_H),
        if of_paper {
            "Table 3's assumed truth with its priors"
        } else {
            "the file's truth with its priors ([sweep.filter.truth], [sweep.filter.prior_sigma]; Table 3's assumed values for the states it does not name)"
        },
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings);

    // Best per family.
    let ii = reference(&out, "scheme_ii");
    let ii_bound = ii.map_or(f64::NAN, |r| bound_arcsec(&r.evaluation));
    let i_ref = reference(&out, "scheme_i");
    let _ = writeln!(md, "## Best profile per family\n");
    let best_header = format!("Best {sym} bound");
    let mut best = Table::new([
        "Family",
        "Candidates",
        "Feasible",
        best_header.as_str(),
        "÷ scheme II",
        "T (s)",
        "From",
        "Parameters",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Left,
        Align::Left,
    ]);
    for f in &out.families {
        let r = &f.result;
        match &r.best {
            Some(b) => best.push_row([
                f.name.clone(),
                r.candidates.to_string(),
                r.feasible.to_string(),
                format!("{}″", num(bound_arcsec(&b.evaluation))),
                num(bound_arcsec(&b.evaluation) / ii_bound),
                num(b.evaluation.alignment_time_s.unwrap_or(f64::NAN)),
                b.source.clone(),
                params_text(&b.evaluation),
            ])?,
            None => best.push_row([
                f.name.clone(),
                r.candidates.to_string(),
                r.feasible.to_string(),
                "—".into(),
                "—".into(),
                "—".into(),
                "—".into(),
                "no feasible profile".into(),
            ])?,
        }
    }
    md.push_str(&best.to_markdown());
    md.push('\n');
    for f in out.families.iter().filter(|f| !f.best_on_edge.is_empty()) {
        let _ = writeln!(md, "**{}**: {}.\n", f.name, crate::cmd::sweep::edge_text(f));
    }
    let mut inf =
        String::from("Infeasible candidates by violated limit (a candidate may break several): ");
    inf.push_str(
        &out.families
            .iter()
            .map(|f| {
                let counts = infeasible_counts(f);
                format!(
                    "{}: {}",
                    f.name,
                    if counts.is_empty() {
                        "none".to_owned()
                    } else {
                        counts
                            .iter()
                            .map(|(k, n)| format!("{k} {n}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    }
                )
            })
            .collect::<Vec<_>>()
            .join("; "),
    );
    let _ = writeln!(
        md,
        "{inf}. `max_time_s`: the alignment (its revolutions, or the fixed sequence) takes longer than the limit; `revolutions`: the profile never completes its turns; `max_rate`, `max_acceleration`: ω or dω/dt leaves the limit on [0, T].\n"
    );
    c.tables.push((
        format!(
            "Best profile per family ({sym} bound, 1σ, end of the alignment, model {})",
            out.model.name()
        ),
        best,
    ));

    // References.
    let _ = writeln!(md, "## Reference profiles (same settings and limits)\n");
    let ref_header = format!("{sym} bound");
    let mut refs = Table::new([
        "Profile",
        ref_header.as_str(),
        "T (s)",
        "SOM rank (PWCS)",
        "Feasible",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Left,
    ]);
    for r in &out.reference_profiles {
        let e = &r.evaluation;
        refs.push_row([
            reference_name(&r.source).to_owned(),
            format!("{}″", num(bound_arcsec(e))),
            num(e.alignment_time_s.unwrap_or(f64::NAN)),
            som_rank(e).map_or("—".into(), |k| k.to_string()),
            if e.feasible {
                "yes".to_owned()
            } else {
                format!(
                    "no: {}",
                    crate::fmt::human_text(&crate::cmd::sweep::reasons(e))
                )
            },
        ])?;
    }
    md.push_str(&refs.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "The 2- and 4-position gyrocompass references slew at the rate limit (or, when the acceleration limit is low, at the rate that makes a slew shortest under it), with transitions of at least 2 s that the acceleration limit allows, and rest for the rest of 360 s, or of the longest alignment when the slews need more (the sweep crate's reference indexing). Every reference is judged against this sweep's limits; one that breaks a limit is marked infeasible, with the reason, and has no bound.\n"
    );

    // Against scheme II.
    let _ = writeln!(md, "## Against scheme II\n");
    let mut verdict_lines = Vec::new();
    if out.best.is_none() {
        verdict_lines.push(
            "No feasible profile: every candidate of every family violates a limit (see the tables), so there is no best profile to compare."
                .to_owned(),
        );
    }
    // Scheme II judged against this sweep's limits: without a bound it cannot be flown.
    let ii_flown = ii_bound.is_finite();
    let ii_infeasible = ii.map_or_else(
        || "scheme II was not evaluated".to_owned(),
        |r| {
            format!(
                "scheme II is infeasible under this sweep's limits ({})",
                crate::fmt::human_text(&crate::cmd::sweep::reasons(&r.evaluation))
            )
        },
    );
    if !ii_flown {
        verdict_lines.push(format!("{}.", capitalise(&ii_infeasible)));
    }
    if let Some(b) = &out.best {
        let e = &b.record.evaluation;
        verdict_lines.push(if ii_flown {
            format!(
                "Best over everything searched: {} ({}), {sym} bound {}″ in {} s, {}× scheme II's {}″.",
                b.family,
                params_text(e),
                num(bound_arcsec(e)),
                num(e.alignment_time_s.unwrap_or(f64::NAN)),
                num(bound_arcsec(e) / ii_bound),
                num(ii_bound)
            )
        } else {
            format!(
                "Best over everything searched: {} ({}), {sym} bound {}″ in {} s.",
                b.family,
                params_text(e),
                num(bound_arcsec(e)),
                num(e.alignment_time_s.unwrap_or(f64::NAN)),
            )
        });
    }
    let within = best_within(&out);
    let (env_t, env_w) = crate::cmd::sweep::envelope(&out);
    let env = if (env_t, env_w) == (SCHEME_II_TIME_S, SCHEME_II_RATE_DEG_S) {
        "scheme II's own limits"
    } else {
        "scheme II's own limits within this sweep's"
    };
    let beats = within.is_some_and(|(_, e)| bound_arcsec(e) < ii_bound);
    match within {
        Some((fam, e)) if !ii_flown => verdict_lines.push(format!(
            "Within {env} (one alignment of at most {} s at up to {} °/s): the best evaluated profile is {fam} ({}), {sym} bound {}″ in {} s.",
            num(env_t),
            num(env_w),
            params_text(e),
            num(bound_arcsec(e)),
            num(e.alignment_time_s.unwrap_or(f64::NAN)),
        )),
        Some((fam, e)) => verdict_lines.push(format!(
            "Within {env} (one alignment of at most {} s at up to {} °/s): the best evaluated profile is {fam} ({}), {sym} bound {}″ in {} s — it {} scheme II's {}″ ({}×).",
            num(env_t),
            num(env_w),
            params_text(e),
            num(bound_arcsec(e)),
            num(e.alignment_time_s.unwrap_or(f64::NAN)),
            if beats { "beats" } else { "does not beat" },
            num(ii_bound),
            num(bound_arcsec(e) / ii_bound)
        )),
        None => verdict_lines.push(format!(
            "No evaluated profile ends within {} s at up to {} °/s, so this sweep does not compare with scheme II in {env}.",
            num(env_t),
            num(env_w)
        )),
    }
    if let Some(i) = i_ref.filter(|_| paper) {
        verdict_lines.push(format!(
            "Scheme I (constant 1 °/s, one turn in 360 s) has φy bound {}″ against scheme II's {}″ under the same priors, although its SOM has rank {} to scheme II's {}: rank counts the directions the data observe at all, while the bound weighs how well φy itself is observed. It is not the priors of scheme I's unobservable pairs that make the difference (inflating them barely moves scheme I's bound), but the correlation scheme II's ramp creates between φy(T) and k_y, Δsx, Δoz: the state-subsets page computes both.",
            num(bound_arcsec(&i.evaluation)),
            num(ii_bound),
            som_rank(&i.evaluation).map_or("—".into(), |k| k.to_string()),
            ii.and_then(|r| som_rank(&r.evaluation))
                .map_or("—".into(), |k| k.to_string()),
        ));
    }
    for l in &verdict_lines {
        let _ = writeln!(md, "{l}\n");
    }
    c.summary.extend(verdict_lines.iter().take(2).cloned());

    // Lens study.
    if let Some(why) = &out.lens_not_run {
        let _ = writeln!(md, "## Which observability metric to trust (lens study)\n");
        let _ = writeln!(md, "No lens study: {why}.\n");
    }
    if let Some(l) = &out.lens {
        let _ = writeln!(md, "## Which observability metric to trust (lens study)\n");
        let note = format!(
            "{} profiles of the {} sweep, evenly spaced through its feasible candidates in order of the objective, each run through {} Monte Carlo EKF runs (seed {}; truth = the sweep's nominal point, prior mean 0). Spearman's ρ of each objective (smaller-is-better orientation) against the Monte Carlo φy RMS: +1 orders the profiles exactly as their actual accuracy. With {} pairs ρ is coarse (standard error ≈ {}).",
            l.report.profiles.len(),
            l.family,
            l.report.config.runs,
            l.report.config.seed,
            l.report.profiles.len(),
            num(1.0 / ((l.report.profiles.len() as f64 - 1.0).max(1.0)).sqrt())
        );
        let _ = writeln!(md, "{note}\n");
        let mut lt = Table::new(["Objective", "Spearman ρ with the MC φy RMS"])
            .with_align(&[Align::Left, Align::Right]);
        for cr in &l.report.correlations {
            lt.push_row([
                cr.objective.name().to_owned(),
                cr.spearman
                    .map_or("— (not computed)".into(), |v| crate::fmt::signed(v, 3)),
            ])?;
        }
        md.push_str(&lt.to_markdown());
        md.push('\n');
        let best_lens = l
            .report
            .correlations
            .iter()
            .filter_map(|c| Some((c.objective, c.spearman?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((k, rho)) = best_lens {
            let bound_rho = l
                .report
                .correlations
                .iter()
                .find(|c| c.objective == ObjectiveKind::PhiYBound)
                .and_then(|c| c.spearman);
            let s = format!(
                "Lens study ({} profiles × {} runs): the best predictor of the filter's φy error is {} (ρ = {}); the φy bound has ρ = {}.",
                l.report.profiles.len(),
                l.report.config.runs,
                k.name(),
                crate::fmt::signed(rho, 3),
                bound_rho.map_or("—".into(), |v| crate::fmt::signed(v, 3))
            );
            let _ = writeln!(md, "{s}\n");
            c.summary.push(s);
        }
        c.tables.push((
            "Lens study: Spearman ρ of each objective with the Monte Carlo φy RMS".into(),
            lt,
        ));
    }

    // Figures.
    let _ = writeln!(md, "## Figures\n");
    for f in &figures {
        c.add_figure(&mut md, &f.stem, &f.caption);
    }

    // Claims (the paper's: on its printed model and φy).
    if let (Some(i), Some(ii), true) = (i_ref, ii, paper) {
        let (ri, rii) = (som_rank(&i.evaluation), som_rank(&ii.evaluation));
        if let (Some(ri), Some(rii)) = (ri, rii) {
            c.claims.push(Claim {
                claim: "The variable-rate scheme II is better than the constant-rate scheme I (Sec. 2.3, Table 1) — judged by the SOM rank".into(),
                verdict: if rii > ri { Verdict::Holds } else { Verdict::DoesNotHold },
                evidence: format!("SOM rank {rii} (scheme II) against {ri} (scheme I): scheme II makes all 15 states observable, scheme I does not."),
                decided_by: page.clone(),
            });
        }
        let (bi, bii) = (bound_arcsec(&i.evaluation), bound_arcsec(&ii.evaluation));
        c.claims.push(Claim {
            claim: "The variable-rate scheme II is better than the constant-rate scheme I — judged by the φy bound under Table 3's priors".into(),
            verdict: if bii < bi { Verdict::Holds } else { Verdict::DoesNotHold },
            evidence: format!(
                "φy bound (1σ, 360 s) {}″ for scheme II against {}″ for scheme I: not because priors bound scheme I's unobservable pairs, but because scheme II's ramp correlates φy(T) with k_y, Δsx, Δoz (the state-subsets page shows the bound with those known and with the priors inflated); scheme I in turn cannot calibrate k_y, Δsx, Δoz.",
                num(bii),
                num(bi)
            ),
            decided_by: page.clone(),
        });
    }
    if let Some((fam, e)) = within.filter(|_| paper) {
        c.claims.push(Claim {
            claim: format!(
                "Extension: a rotation profile beats scheme II's φy bound within the same time and rate limits (360 s, 1.5 °/s) — {}",
                scenario.title
            ),
            verdict: if beats { Verdict::Holds } else { Verdict::DoesNotHold },
            evidence: format!(
                "{fam} ({}): {}″ in {} s against scheme II's {}″.",
                params_text(e),
                num(bound_arcsec(e)),
                num(e.alignment_time_s.unwrap_or(f64::NAN)),
                num(ii_bound)
            ),
            decided_by: page.clone(),
        });
    }
    if !c.claims.is_empty() {
        let _ = writeln!(md, "## Claims\n");
        md.push_str(&c.claims_markdown()?);
        md.push('\n');
    }

    // Assumptions.
    c.assumptions = vec![
        Assumption {
            what: "Limits of the search".into(),
            value: format!(
                "|ω| ≤ {} °/s{}, |dω/dt| ≤ {} °/s²{}, T ≤ {} s{}",
                num(lim.max_rate / DEG_PER_S),
                if of_paper { " (scheme II's peak)" } else { "" },
                num(lim.max_acceleration / DEG_PER_S2),
                if of_paper {
                    " (a chosen servo limit)"
                } else {
                    ""
                },
                num(lim.max_time_s),
                if of_paper {
                    " (paper: alignment within 10 min)"
                } else {
                    " ([sweep.constraints] of the file)"
                }
            ),
            source: format!("analyses/{stem}.toml"),
        },
        Assumption {
            what: "Linearisation point and priors of the bound".into(),
            value: if of_paper {
                "Table 3's assumed truth and prior 1σ (analyses/table3.toml)".into()
            } else {
                "the file's [sweep.filter.truth] and [sweep.filter.prior_sigma] (Table 3's assumed values for the states it does not name)".into()
            },
            source: format!("analyses/{stem}.toml"),
        },
        Assumption {
            what: "Profiles start at their first rate at t = 0".into(),
            value: if of_paper {
                "as scheme II starts at 0.5 °/s; the spin-up is not part of the alignment; rate levels change linearly over the family's 2 s transition".into()
            } else {
                "the spin-up is not part of the alignment; rate levels change linearly over each family's transition".into()
            },
            source: "crates/sweep (family docs)".into(),
        },
    ];
    c.finish_page(md, stem, dir, &format!(" (SI units; every evaluated profile with its parameters, feasibility and objectives). The same run: `alignlab sweep analyses/{stem}.toml --csv {stem}.csv`"))?;
    Ok(c)
}

/// `text` with its first letter upper-case.
fn capitalise(text: &str) -> String {
    let mut c = text.chars();
    c.next()
        .map(|f| f.to_uppercase().chain(c).collect())
        .unwrap_or_default()
}
