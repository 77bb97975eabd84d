//! The report page of a subsets analysis: the state-subset ranking with schemes II-V marked.

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::subsets::{arcsec, consider_rss, label, shown_rows, write_figures};
use alignlab_model::units::DEG_PER_H;
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::SubsetsScenario;
use std::fmt::Write as _;
use std::path::Path;

/// V counts as "no better than II" unless its φy total is lower by more than this fraction
/// (the same margin the filter page uses for the Monte Carlo comparison of V and II).
const NO_BETTER_MARGIN: f64 = 0.10;

/// `paper`: the file is one of the paper's (its claims about schemes II, III and V are
/// judged).
pub fn write(
    stem: &str,
    scenario: &SubsetsScenario,
    out: crate::cmd::subsets::SubsetsOutput,
    dir: &Path,
    paper: bool,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &out)?;
    let figures = write_figures(&out, dir, stem)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(scenario.title.clone(), page.clone())
        .with_model(super::model_label(
            &scenario.filter.model,
            Some(&scenario.filter.target),
        ))
        .with_paper_file(paper);
    let mut md = format!(
        "# {}\n\n{}",
        scenario.title,
        super::model_line(&scenario.filter.model, Some(&scenario.filter.target))
    );
    if let Some(d) = &scenario.description {
        let _ = writeln!(md, "{d}\n");
    }
    let f = &scenario.filter;
    let settings = format!(
        "{} candidate subsets: the file's named schemes ({}) and every subset of the {} states that drops up to {} of the {} constant gyro coefficients (held at 0){}. Profile: {} s of the file's profile, gyro outputs every {} s with {} °/h (1σ) noise, latitude {}°, PWCS segments of {} s from {} s. \
         Bound: Cramér-Rao 1σ of φx, φy, φz at the end, with {}. Consider bias: the final misalignment error an omitted state causes when the filter holds it at its assumed value while its true value is {}, and the model mismatch (the truth, simulated under the candidate's premise, against the candidate's filter model at the true parameters), as in Table 3's consider budget. Each named scheme runs against its own truth premise (III against the gyro-axes-frame truth, the premise its frame is built on), the generated subsets against the platform-frame truth. Total: √(bound² + Σ bias²). Sorted by the total of the target {} (its bound √(cᵀPc) and budget in the last columns; prior-limited where the target is not estimable from the outputs for the subset under model `{}`, so that its bound is the prior's).",
        out.table.rows.len(),
        out.named.join(", "),
        out.model.states().len(),
        out.drop_up_to,
        alignlab_sweep::constant_coefficients(out.model.states()).len(),
        if out
            .model
            .states()
            .iter()
            .any(|s| alignlab_model::gauss_markov::BIAS_STATES.contains(s))
        {
            "; the bias-instability states b_x, b_y, b_z are random processes, not constants to hold, and every subset carries them"
        } else {
            ""
        },
        format_sig(out.table.duration_s, 4),
        format_sig(f.sample_interval_s, 4),
        format_sig(f.noise_sigma / DEG_PER_H, 4),
        scenario.latitude_deg,
        format_sig(scenario.som_segment_s, 4),
        format_sig(scenario.som_first_s, 4),
        if paper {
            "Table 3's priors"
        } else {
            "the file's priors"
        },
        if paper {
            "Table 3's assumed truth"
        } else {
            "the file's truth"
        },
        out.target.label(),
        out.model.name(),
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings);

    let _ = writeln!(md, "## Ranking (top {} and the paper's schemes)\n", out.top);
    let sym = out.target.symbol();
    let target_bound = format!("Target {sym}: bound");
    let target_total = format!("Target {sym}: total");
    let mut t = Table::new([
        "#",
        "Subset",
        "States",
        "SOM rank (PWCS)",
        "SOM σ_min (PWCS)",
        "Bound φx",
        "Bound φy",
        "Bound φz",
        "Consider φy",
        "Total φx",
        "Total φy",
        "Total φz",
        target_bound.as_str(),
        target_total.as_str(),
    ])
    .with_align(&[
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    let unit = out.target.display_unit();
    let tval = |x: Option<f64>, limited: bool| {
        x.map_or_else(
            || "— (held)".to_owned(),
            |v| {
                format!(
                    "{}{}{}",
                    format_sig(unit.from_si(v), 4),
                    unit.symbol(),
                    if limited { " (prior-limited)" } else { "" }
                )
            },
        )
    };
    let mut headline = Table::new([
        "#",
        "Scheme",
        "SOM rank (PWCS)",
        "SOM σ_min (PWCS)",
        "Bound φy",
        "Consider φy",
        "Total φy",
        target_bound.as_str(),
        target_total.as_str(),
    ])
    .with_align(&[
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    let sec = |x: Option<f64>| {
        let s = arcsec(x);
        if s == "—" { s } else { format!("{s}″") }
    };
    for (k, r) in shown_rows(&out) {
        let name = label(&out, r);
        let bold = out.named.contains(&r.name);
        t.push_row([
            k.to_string(),
            if bold {
                format!("**{name}**")
            } else {
                name.clone()
            },
            r.estimated.len().to_string(),
            r.som_rank.to_string(),
            format_sig(r.som_min_singular_value, 4),
            sec(r.bound[0]),
            sec(r.bound[1]),
            sec(r.bound[2]),
            sec(consider_rss(r, 1)),
            sec(r.total_rss[0]),
            sec(r.total_rss[1]),
            sec(r.total_rss[2]),
            tval(
                r.target.as_ref().map(|t| t.bound),
                r.target.as_ref().is_some_and(|t| t.prior_limited),
            ),
            tval(
                r.target.as_ref().map(|t| t.total_rss),
                r.target.as_ref().is_some_and(|t| t.prior_limited),
            ),
        ])?;
        if bold {
            headline.push_row([
                k.to_string(),
                name,
                r.som_rank.to_string(),
                format_sig(r.som_min_singular_value, 4),
                sec(r.bound[1]),
                sec(consider_rss(r, 1)),
                sec(r.total_rss[1]),
                tval(
                    r.target.as_ref().map(|t| t.bound),
                    r.target.as_ref().is_some_and(|t| t.prior_limited),
                ),
                tval(
                    r.target.as_ref().map(|t| t.total_rss),
                    r.target.as_ref().is_some_and(|t| t.prior_limited),
                ),
            ])?;
        }
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "Schemes in bold. The full table ({} rows, with every omitted state's bias) is in [{stem}.json]({stem}.json).\n",
        out.table.rows.len()
    );
    c.tables.push((
        format!(
            "The paper's schemes in the subset ranking (of {})",
            out.table.rows.len()
        ),
        headline,
    ));

    // Findings.
    let first = out.table.rows.first();
    if let Some(r) = first {
        let s = format!(
            "Rank 1 of {}: {} (total of the target {}: {}).",
            out.table.rows.len(),
            label(&out, r),
            out.target.label(),
            tval(
                r.target.as_ref().map(|t| t.total_rss),
                r.target.as_ref().is_some_and(|t| t.prior_limited),
            )
        );
        let _ = writeln!(md, "{s}\n");
        c.summary.push(s);
    }
    let ii = out.find("II");
    let v = out.find("V");
    let iii = out.find("III");
    let mut ranks = Vec::new();
    for n in ["II", "III", "IV", "V"] {
        if let Some((k, r)) = out.find(n) {
            ranks.push(format!(
                "{} #{k} ({})",
                label(&out, r),
                tval(
                    r.target.as_ref().map(|t| t.total_rss),
                    r.target.as_ref().is_some_and(|t| t.prior_limited),
                )
            ));
        }
    }
    if !ranks.is_empty() {
        let s = format!(
            "The paper's schemes by the total of the target {}: {}.",
            out.target.symbol(),
            ranks.join(", ")
        );
        let _ = writeln!(md, "{s}\n");
        c.summary.push(s);
    }

    if !out.nuisance.is_empty() {
        let note = nuisance_section(&mut md, &out)?;
        c.summary.push(note);
    }

    // Figures.
    let _ = writeln!(md, "## Figure\n");
    for fig in &figures {
        c.add_figure(&mut md, &fig.stem, &fig.caption);
    }

    // Claims: the paper's, on the paper's files only.
    if let (Some((kii, rii)), Some((kv, rv)), true) = (ii, v, paper) {
        let (tii, tv) = (rii.total_rss[1], rv.total_rss[1]);
        if let (Some(tii), Some(tv)) = (tii, tv) {
            let largest = out
                .named
                .iter()
                .filter_map(|n| out.find(n))
                .max_by(|a, b| {
                    a.1.som_min_singular_value
                        .total_cmp(&b.1.som_min_singular_value)
                })
                .map(|(_, r)| r.name.clone());
            c.claims.push(Claim {
                claim: "The subset with the largest singular values (scheme V, dropping Δsy and Δoy) does not improve the azimuth accuracy (Sec. 3.2, Table 2)".into(),
                verdict: if tv >= tii * (1.0 - NO_BETTER_MARGIN) {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                },
                evidence: format!(
                    "SOM σ_min {} for V against {} for II ({}); φy total {} (V, #{kv}) against {} (II, #{kii}).",
                    format_sig(rv.som_min_singular_value, 4),
                    format_sig(rii.som_min_singular_value, 4),
                    if largest.as_deref() == Some("V") {
                        "the largest of the paper's schemes"
                    } else {
                        "not the largest of the paper's schemes"
                    },
                    sec(Some(tv)),
                    sec(Some(tii))
                ),
                decided_by: page.clone(),
            });
        }
    }
    if let (Some((kii, rii)), Some((kiii, riii)), true) = (ii, iii, paper)
        && let (Some(tii), Some(tiii)) = (rii.total_rss[1], riii.total_rss[1])
    {
        c.claims.push(Claim {
            claim: "The virtual (gyro-axes) platform frame of scheme III improves the azimuth accuracy over scheme II (Sec. 3.3)".into(),
            verdict: if tiii < tii * (1.0 - NO_BETTER_MARGIN) {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "φy total {} (III, #{kiii}) against {} (II, #{kii}), III against the truth premise \"{}\"; III's omitted Δsx, Δox, Δoz vanish by construction of its frame, and its consider bias is its model mismatch, {} of φy (Table 3's III row has the same). III's φy is the azimuth of the gyro-axes frame.",
                sec(Some(tiii)),
                sec(Some(tii)),
                crate::cmd::filter::premise_name(riii.premise),
                sec(riii.model_mismatch[1]),
            ),
            decided_by: page.clone(),
        });
    }
    if !c.claims.is_empty() {
        let _ = writeln!(md, "## Claims\n");
        md.push_str(&c.claims_markdown()?);
        md.push('\n');
    }

    c.assumptions = vec![
        Assumption {
            what: "Magnitudes of the omitted states (consider bias)".into(),
            value: if paper {
                "Table 3's assumed truth (Δsy = Δoy = Δox = 1′, coefficients of navigation grade)"
                    .into()
            } else {
                "the file's truth ([subsets.filter.truth])".into()
            },
            source: format!("analyses/{stem}.toml"),
        },
        Assumption {
            what: "Generated subsets".into(),
            value: format!(
                "every subset dropping up to {} of the {} constant coefficients, held at 0, platform frame",
                out.drop_up_to,
                alignlab_sweep::constant_coefficients(out.model.states()).len()
            ),
            source: format!("analyses/{stem}.toml"),
        },
    ];
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}

/// "What sets the φy bound": per profile, the bound with all states, with nuisance sets known,
/// with inflated priors, the correlations of φy(T) with each state, and the calibration of
/// the nuisance states. Returns the summary sentence.
fn nuisance_section(
    md: &mut String,
    out: &crate::cmd::subsets::SubsetsOutput,
) -> anyhow::Result<String> {
    use alignlab_model::State;
    let studies = &out.nuisance;
    let first = &studies[0].study;
    let target = first.target;
    let unit = |s: State| s.kind().display_unit();
    let sec = |v: f64| {
        format!(
            "{}″",
            alignlab_report::format_pretty(v / unit(target).to_si(), 4)
        )
    };
    let _ = writeln!(
        md,
        "## What sets the {} bound\n\nThe same truth, priors, noise and sampling on each \
         profile, every state estimated. The bound of {t}(T) when some states are known exactly \
         (left out of the filter at their true value, so without consider bias), and when the \
         prior σ of some states is inflated: a bound that moves with a prior is set by that \
         prior, one that moves with knowing a state is set by the correlation of the estimates.\n",
        target.symbol(),
        t = target.symbol()
    );
    let mut header = vec!["Case".to_owned()];
    header.extend(
        studies
            .iter()
            .map(|n| format!("{} ({} s)", n.profile, format_sig(n.duration_s, 4))),
    );
    let mut t = Table::new(header.clone()).with_align(
        &std::iter::once(Align::Left)
            .chain(studies.iter().map(|_| Align::Right))
            .collect::<Vec<_>>(),
    );
    let names = |v: &[State]| v.iter().map(|s| s.symbol()).collect::<Vec<_>>().join(", ");
    let mut row = vec!["every state estimated".to_owned()];
    row.extend(studies.iter().map(|n| sec(n.study.bound)));
    t.push_row(row)?;
    if let Some(inf) = &first.inflated {
        let mut row = vec![format!(
            "prior σ of {} × {}",
            names(&inf.states),
            format_sig(inf.factor, 4)
        )];
        row.extend(studies.iter().map(|n| {
            n.study
                .inflated
                .as_ref()
                .map_or("—".into(), |i| sec(i.bound))
        }));
        t.push_row(row)?;
    }
    for (i, k) in first.known.iter().enumerate() {
        let mut row = vec![format!("{} known", names(&k.known))];
        row.extend(
            studies
                .iter()
                .map(|n| n.study.known.get(i).map_or("—".into(), |k| sec(k.bound))),
        );
        t.push_row(row)?;
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    fn inflated_of(
        n: &crate::cmd::subsets::NuisanceOutput,
    ) -> Option<&alignlab_filter::nuisance::InflatedBound> {
        n.study.inflated.as_ref()
    }
    let _ = writeln!(
        md,
        "Correlation coefficient of the final {t}(T) error with each state's, and each state's \
         final 1σ with the priors above and with the inflated priors (field units): a state \
         whose σ follows another state's prior is known through that prior, not calibrated by \
         the data.\n",
        t = target.symbol()
    );
    let mut header = vec!["State".to_owned()];
    for n in studies {
        header.push(format!("ρ({}, ·), {}", target.symbol(), n.profile));
    }
    for n in studies {
        header.push(format!("σ(T), {}", n.profile));
        if inflated_of(n).is_some() {
            header.push(format!("σ(T), {}, priors inflated", n.profile));
        }
    }
    let columns = header.len();
    let mut c = Table::new(header).with_align(
        &std::iter::once(Align::Left)
            .chain(std::iter::repeat_n(Align::Right, columns - 1))
            .collect::<Vec<_>>(),
    );
    let field = |st: State, v: f64| {
        let u = unit(st);
        let gap = if u.symbol() == "″" { "" } else { " " };
        format!(
            "{}{gap}{}",
            alignlab_report::format_pretty(v / u.to_si(), 3),
            u.symbol()
        )
    };
    let lookup = |list: &[(State, f64)], st: State| {
        list.iter()
            .find(|(s, _)| *s == st)
            .map_or(f64::NAN, |(_, v)| *v)
    };
    for st in first.sigma.iter().map(|(s, _)| *s) {
        let mut row = vec![st.symbol().to_owned()];
        for n in studies {
            row.push(if st == target {
                "1".into()
            } else {
                crate::fmt::signed(lookup(&n.study.correlation, st), 3)
            });
        }
        for n in studies {
            row.push(field(st, lookup(&n.study.sigma, st)));
            if let Some(inf) = inflated_of(n) {
                row.push(field(st, lookup(&inf.sigma, st)));
            }
        }
        c.push_row(row)?;
    }
    md.push_str(&c.to_markdown());
    md.push('\n');
    // The sentence: the three most correlated states on the file's profile and what knowing
    // them does.
    let mut by_corr: Vec<(State, f64)> = first
        .correlation
        .iter()
        .copied()
        .filter(|(s, _)| !s.is_misalignment())
        .collect();
    by_corr.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
    let top: Vec<String> = by_corr
        .iter()
        .take(3)
        .map(|(s, r)| format!("{} ({})", s.symbol(), crate::fmt::signed(*r, 2)))
        .collect();
    let mut note = format!(
        "On {}, {t}(T) is most correlated with the coefficients {}.",
        studies[0].profile,
        top.join(", "),
        t = target.symbol()
    );
    if let Some(all) = first
        .known
        .iter()
        .min_by(|a, b| a.bound.total_cmp(&b.bound))
    {
        let _ = write!(
            note,
            " Of the known sets, knowing {} exactly helps most: its {t} bound goes from {} to {}",
            names(&all.known),
            sec(first.bound),
            sec(all.bound),
            t = target.symbol()
        );
        for n in &studies[1..] {
            let _ = write!(
                note,
                " ({}: {} with every state estimated)",
                n.profile,
                sec(n.study.bound)
            );
        }
        note.push('.');
    }
    for n in &studies[1..] {
        if let Some(inf) = &n.study.inflated {
            let calib: Vec<String> = inf
                .states
                .iter()
                .map(|&q| {
                    format!(
                        "{} {} → {}",
                        q.symbol(),
                        field(q, lookup(&n.study.sigma, q)),
                        field(q, lookup(&inf.sigma, q))
                    )
                })
                .collect();
            let _ = write!(
                note,
                " On {}, inflating the prior σ of {} × {} moves the bound only from {} to {}: the \
                 priors of its unobservable pairs are not what makes it beat {} — the correlation \
                 of {t}(T) with the coefficients the ramp excites is ({}'s bound, by contrast, \
                 rises to {} under the same inflation). {} cannot calibrate the states of those \
                 pairs: their σ follows the priors (σ(T) {}), because the data see each pair only \
                 through V·state + bias.",
                n.profile,
                names(&inf.states),
                format_sig(inf.factor, 4),
                sec(n.study.bound),
                sec(inf.bound),
                studies[0].profile,
                studies[0].profile,
                first.inflated.as_ref().map_or("—".into(), |i| sec(i.bound)),
                capitalised(&n.profile),
                calib.join(", "),
                t = target.symbol()
            );
        }
    }
    let _ = writeln!(md, "{note}\n");
    Ok(note)
}

fn capitalised(s: &str) -> String {
    let mut c = s.chars();
    c.next()
        .map_or_else(String::new, |f| f.to_uppercase().chain(c).collect())
}
