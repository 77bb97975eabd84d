//! The report page of an output-sensitivity analysis (Eqs. 22-26, Figs. 2-6): the ranking,
//! the figures, and the paper's Sec. 3.2 statements checked against the numbers.

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::sensitivity::{SensitivityReport, field_factor, field_unit, figures, si_unit};
use crate::fmt::sci;
use alignlab_model::units::DEG_PER_H;
use alignlab_model::{Output, State, StateKind};
use alignlab_report::{Align, Table, format_compact, format_sig};
use alignlab_scenario::SensitivityScenario;
use std::fmt::Write as _;
use std::path::Path;

/// A state is "highly sensitive" when its raw characteristic is within this factor of the
/// largest of its kind. Raw characteristics carry the unit of their column, so they are
/// compared only within a kind (the paper's Figs. 2-6 group them that way); the paper's
/// high and low groups are separated by factors of 14 to 500 in our numbers, so 10 splits
/// them without touching either.
pub(crate) const HIGH_FACTOR: f64 = 10.0;
/// A state is "very weakly sensitive" when its raw characteristic is at least this factor
/// below the largest of its kind.
pub(crate) const LOW_FACTOR: f64 = 100.0;

pub fn write(
    stem: &str,
    scenario: &SensitivityScenario,
    report: crate::cmd::sensitivity::SensitivityReport,
    dir: &Path,
    paper: bool,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &report)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(scenario.title.clone(), page.clone())
        .with_model(super::model_label(&scenario.model, None))
        .with_paper_file(paper);
    let res = &report.result;
    let i = &res.integration;
    let mut md = format!(
        "# {}\n\n{}",
        scenario.title,
        super::model_line(&scenario.model, None)
    );
    if let Some(d) = &scenario.description {
        let _ = writeln!(md, "{d}\n");
    }
    let settings = format!(
        "Settings: latitude {}°, {} outputs of [{}] every {} s from t = {} to {} s, \
         nominal point {}, classic RK4 with step {} s ({} per output interval). Halved-step \
         check: the largest relative change of Σ is {} (column {}, output {}). The \
         characteristic is the Frobenius norm of each column of Σ over the outputs, {}.",
        scenario.latitude_deg,
        res.series.len(),
        output_symbols(&report).join(", "),
        i.sample_interval_s,
        i.window_start_s,
        i.window_end_s,
        if scenario.nominal.as_slice().iter().all(|v| *v == 0.0) {
            "X₀ = 0"
        } else {
            "X₀ as in the JSON"
        },
        i.step_s,
        i.substeps,
        sci(i.convergence.max_relative_change),
        i.convergence.worst_state,
        i.convergence.worst_output,
        res.norm.formula(),
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings);

    let _ = writeln!(md, "## Ranking\n");
    let _ = writeln!(
        md,
        "Raw characteristics carry the unit of their column (rad/s of output per SI unit of \
         the state), so across kinds they rank units as much as states; within a kind (one \
         of Figs. 2-6) they compare directly. The scaled characteristic σ·C is the output \
         change, in °/h, that a 1σ error of the state causes with the a-priori σ below, and \
         compares across kinds.\n"
    );
    let table = ranking_table(&report)?;
    md.push_str(&table.to_markdown());
    md.push('\n');
    let coeff = |v: &[State]| v.iter().map(|s| s.symbol()).collect::<Vec<_>>().join(", ");
    let _ = writeln!(
        md,
        "The 12 coefficients by raw C: {}. By scaled C: {}.\n",
        coeff(&res.coefficient_ranking_raw()),
        coeff(&res.coefficient_ranking_scaled())
    );
    // At X₀ = 0 the level errors rotate into each other at the rate V (Eq. 9: φx' = φz V,
    // φz' = −φx V), so the φz column is about (V cos θ, −V sin θ) and has the norm of the Δsx
    // column (V, 0); they differ only by what leaks into φy through the W terms of Eq. 12.
    // Say so only when the numbers show it.
    let rel = |a: State, b: State| {
        let (x, y) = (
            res.raw_of(a).unwrap_or(f64::NAN),
            res.raw_of(b).unwrap_or(f64::NAN),
        );
        if y > 0.0 {
            ((x - y) / y).abs()
        } else {
            f64::INFINITY
        }
    };
    let worst = rel(State::PhiZ, State::DSx).max(rel(State::PhiX, State::DOz));
    if worst < 1e-3 {
        let _ = writeln!(
            md,
            "The initial level errors φz and φx have the characteristic of Δsx and Δoz to a \
             relative {}: the platform rotation turns φx and φz into each other at the rate \
             V (Eq. 9), so their output columns are nearly (V cos θ, −V sin θ) against Δsx's \
             (V, 0), equal in norm; the small rest leaks into φy through the earth-rate \
             terms of Eq. 12. The paper's Eqs. 22-26 rank only the 12 coefficients; the three \
             misalignments are included here as parameters for completeness.\n",
            format_sig(worst, 2)
        );
    }
    c.tables
        .push((format!("{}: ranking", scenario.title), table.clone()));

    let _ = writeln!(md, "## Figures\n");
    let partials: Vec<String> = output_symbols(&report)
        .iter()
        .map(|o| format!("∂{o}/∂a"))
        .collect();
    let _ = writeln!(
        md,
        "Each figure shows {} against time, in °/h of gyro current (as \
         rate) per display unit of the parameter. The panels of a figure share one y axis, \
         so a parameter's effect on each output compares by eye; when the curves of a panel \
         differ by more than a factor 30 the axis is the log of the magnitude (dips there \
         are zero crossings). A \
         curve marked ≡ 0 is a structural zero: the parameter does not enter that output.\n",
        and_list(&partials)
    );
    for (fig_stem, fig, caption) in figures(&report) {
        alignlab_report::render(&fig, dir, &fig_stem)?;
        c.add_figure(&mut md, &fig_stem, &caption);
    }
    let _ = writeln!(
        md,
        "Peak |Σ| of each curve of Figs. 2-6 (0: a structural zero):\n"
    );
    md.push_str(&peak_table(&report)?.to_markdown());
    md.push('\n');

    // The paper's statements are judged on the paper's files only.
    let claims = if paper {
        claims(scenario, &report, &page)
    } else {
        Vec::new()
    };
    if !claims.is_empty() {
        let _ = writeln!(md, "## The paper's statements\n");
    }
    for cl in &claims {
        let _ = writeln!(
            md,
            "- **{}** — {}. {}\n",
            cl.claim,
            cl.verdict.text(),
            cl.evidence
        );
    }
    c.claims = claims;
    let _ = writeln!(
        md,
        "What \"highly sensitive\" does not say: C measures how strongly a coefficient moves \
         the currents, not whether the data separate it from the states that move them the \
         same way, so a high rank by C is not a claim that the coefficient is well \
         calibrated. Whether it is depends on the model: the conclusions page puts each \
         coefficient's final 1σ over its prior beside its rank by C, per model, and names \
         the highly ranked coefficients the data leave near their priors (section \
         \"Sensitivity is not calibration\").\n"
    );

    if paper {
        let _ = writeln!(md, "## Assumptions (the paper does not state them)\n");
    } else {
        let _ = writeln!(md, "## Settings\n");
    }
    let assumptions = assumptions(stem, scenario, &report);
    for a in &assumptions {
        let _ = writeln!(md, "- {}: {}.", a.what, a.value);
    }
    md.push('\n');
    c.assumptions = assumptions;
    let _ = writeln!(
        md,
        "Source: {}. Machine-readable results (Σ at every output time, characteristics, \
         ranking, SI): [{stem}.json]({stem}.json).",
        super::source_link(stem)
    );
    super::write_page(dir, stem, &md)?;
    Ok(c)
}

/// Rank, state, raw C in SI and field units, scaled C, scaled rank, 1σ.
fn ranking_table(r: &SensitivityReport) -> anyhow::Result<Table> {
    let res = &r.result;
    let mut t = Table::new([
        "#",
        "State",
        "Raw C (SI)",
        "SI unit",
        "Raw C (field)",
        "Field unit",
        "Scaled σ·C (°/h)",
        "Scaled rank",
        "1σ",
    ])
    .with_align(&[
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for (k, s) in res.ranking_raw.iter().enumerate() {
        let Some(ch) = res.characteristic(*s) else {
            continue;
        };
        let unit = s.kind().display_unit();
        let scaled_rank = res
            .ranking_scaled
            .iter()
            .position(|x| x == s)
            .map_or(0, |p| p + 1);
        t.push_row([
            (k + 1).to_string(),
            format!("{} (`{}`)", s.symbol(), s.name()),
            format_sig(ch.raw, 3),
            si_unit(*s).to_owned(),
            format_sig(ch.raw * field_factor(*s), 3),
            field_unit(*s),
            format_sig(ch.scaled / DEG_PER_H, 3),
            scaled_rank.to_string(),
            format!(
                "{} {}",
                format_compact(unit.from_si(res.prior_sigma_of(*s).unwrap_or(f64::NAN)), 4),
                unit.symbol()
            ),
        ])?;
    }
    Ok(t)
}

/// The symbols of the model's outputs (ΔIx, ΔIz for the printed model), in its order.
fn output_symbols(r: &SensitivityReport) -> Vec<&'static str> {
    r.result
        .series
        .output_names()
        .iter()
        .map(|o| o.symbol())
        .collect()
}

/// "a and b", "a, b and c".
fn and_list(items: &[String]) -> String {
    match items.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} and {last}", rest.join(", ")),
    }
}

/// The peak |Σ| of every curve of Figs. 2-6, in field units, one column per model output.
fn peak_table(r: &SensitivityReport) -> anyhow::Result<Table> {
    let outputs: &[Output] = r.result.series.output_names();
    let mut header = vec!["State".to_owned()];
    header.extend(outputs.iter().map(|o| format!("Peak |∂{}/∂a|", o.symbol())));
    header.push("Unit".to_owned());
    let mut align = vec![Align::Left];
    align.extend(outputs.iter().map(|_| Align::Right));
    align.push(Align::Left);
    let mut t = Table::new(header).with_align(&align);
    for s in r.result.states().iter().filter(|s| !s.is_misalignment()) {
        let peak = |o: Output| {
            r.result.series.curve(*s, o).map_or(0.0, |c| {
                c.fold(0.0_f64, |m, x| m.max(x.abs())) * field_factor(*s)
            })
        };
        let mut row = vec![s.symbol().to_owned()];
        row.extend(outputs.iter().map(|&o| format_sig(peak(o), 3)));
        row.push(field_unit(*s));
        t.push_row(row)?;
    }
    Ok(t)
}

/// The largest raw characteristic of `kind` and the state that has it.
fn kind_max(r: &SensitivityReport, kind: StateKind) -> (State, f64) {
    r.result
        .states()
        .iter()
        .filter(|s| s.kind() == kind)
        .map(|s| (*s, r.result.raw_of(*s).unwrap_or(f64::NAN)))
        .fold(
            (State::PhiX, 0.0),
            |best, x| if x.1 > best.1 { x } else { best },
        )
}

/// How many times below the largest of its kind the state's raw characteristic is.
fn below_kind_max(r: &SensitivityReport, s: State) -> f64 {
    let (_, max) = kind_max(r, s.kind());
    let v = r.result.raw_of(s).unwrap_or(f64::NAN);
    if v > 0.0 { max / v } else { f64::INFINITY }
}

fn factor_text(f: f64) -> String {
    if f.is_finite() {
        format!("{}×", format_compact(f, 3))
    } else {
        "∞× (exactly zero)".into()
    }
}

/// The kinds of the 12 coefficients, in the order of Eq. 18, then the misalignments.
const KINDS: [StateKind; 4] = [
    StateKind::ScaleFactor,
    StateKind::Bias,
    StateKind::InstallationAngle,
    StateKind::Misalignment,
];

fn kind_name(k: StateKind) -> &'static str {
    match k {
        StateKind::Misalignment => "misalignments",
        StateKind::ScaleFactor => "scale factors",
        StateKind::Bias => "biases",
        StateKind::InstallationAngle => "installation angles",
    }
}

fn claims(scenario: &SensitivityScenario, r: &SensitivityReport, page: &str) -> Vec<Claim> {
    let res = &r.result;
    let raw = |s: State| format_sig(res.raw_of(s).unwrap_or(f64::NAN), 3);
    let coeff_rank = |s: State| {
        res.coefficient_ranking_raw()
            .iter()
            .position(|x| *x == s)
            .map_or(0, |p| p + 1)
    };
    let mut out = Vec::new();
    let high = scenario.paper_high_states();
    if !high.is_empty() {
        let symbols: Vec<&str> = high.iter().map(|s| s.symbol()).collect();
        let ok: Vec<State> = high
            .iter()
            .copied()
            .filter(|s| below_kind_max(r, *s) <= HIGH_FACTOR)
            .collect();
        // Per kind: the listed states (with their distance from the kind's largest when
        // they are not it) and the strongest unlisted state, for the size of the gap.
        let mut parts: Vec<String> = Vec::new();
        for kind in KINDS {
            let listed: Vec<State> = high.iter().copied().filter(|s| s.kind() == kind).collect();
            if listed.is_empty() {
                continue;
            }
            let listed_text: Vec<String> = listed
                .iter()
                .map(|s| {
                    let f = below_kind_max(r, *s);
                    let tail = if f > 1.0 + 1e-9 {
                        format!(", {} below the largest", factor_text(f))
                    } else {
                        String::new()
                    };
                    format!(
                        "{} {} (coefficient rank {}{tail})",
                        s.symbol(),
                        raw(*s),
                        coeff_rank(*s)
                    )
                })
                .collect();
            let next = res
                .states()
                .iter()
                .copied()
                .filter(|s| s.kind() == kind && !listed.contains(s))
                .max_by(|a, b| {
                    res.raw_of(*a)
                        .unwrap_or(f64::NAN)
                        .total_cmp(&res.raw_of(*b).unwrap_or(f64::NAN))
                });
            let next_text = next.map_or(String::new(), |n| {
                format!(
                    "; next {} {}, {} below the largest",
                    n.symbol(),
                    raw(n),
                    factor_text(below_kind_max(r, n))
                )
            });
            parts.push(format!(
                "{} [{}]: {}{next_text}",
                kind_name(kind),
                si_unit(listed[0]),
                listed_text.join(", ")
            ));
        }
        out.push(Claim {
            claim: format!("Sec. 3.2: {} are highly sensitive", symbols.join(", ")),
            verdict: verdict(ok.len(), high.len()),
            evidence: format!(
                "Criterion: raw C within {HIGH_FACTOR}× of the largest of its kind (raw C \
                 compare only within a kind). {}.",
                parts.join(". ")
            ),
            decided_by: page.to_owned(),
        });
    }
    let low = scenario.paper_low_states();
    if !low.is_empty() {
        let symbols: Vec<&str> = low.iter().map(|s| s.symbol()).collect();
        let weak: Vec<State> = low
            .iter()
            .copied()
            .filter(|s| below_kind_max(r, *s) >= LOW_FACTOR)
            .collect();
        let low_strongest = low
            .iter()
            .copied()
            .max_by(|a, b| {
                res.raw_of(*a)
                    .unwrap_or(f64::NAN)
                    .total_cmp(&res.raw_of(*b).unwrap_or(f64::NAN))
            })
            .unwrap_or(low[0]);
        let low_max = res.raw_of(low_strongest).unwrap_or(f64::NAN);
        // States of the same kinds, not in the list, that are weaker still.
        let weaker: Vec<State> = res
            .states()
            .iter()
            .copied()
            .filter(|s| !s.is_misalignment() && !low.contains(s) && !high.contains(s))
            .filter(|s| low.iter().any(|l| l.kind() == s.kind()))
            .filter(|s| res.raw_of(*s).unwrap_or(f64::NAN) < low_max)
            .collect();
        let parts: Vec<String> = low
            .iter()
            .map(|s| {
                format!(
                    "{} C = {} {} ({} below {})",
                    s.symbol(),
                    raw(*s),
                    si_unit(*s),
                    factor_text(below_kind_max(r, *s)),
                    kind_max(r, s.kind()).0.symbol()
                )
            })
            .collect();
        let weaker_text = if weaker.is_empty() {
            " No other state of the same kind is weaker.".to_owned()
        } else {
            let w: Vec<String> = weaker
                .iter()
                .map(|s| {
                    format!(
                        "{} C = {} ({} below {})",
                        s.symbol(),
                        raw(*s),
                        factor_text(
                            low_max / res.raw_of(*s).unwrap_or(f64::NAN).max(f64::MIN_POSITIVE)
                        ),
                        low_strongest.symbol()
                    )
                })
                .collect();
            format!(
                " But the paper does not name states weaker still: {}.",
                w.join("; ")
            )
        };
        let v = if weak.len() == low.len() && weaker.is_empty() {
            Verdict::Holds
        } else if weak.is_empty() {
            Verdict::DoesNotHold
        } else {
            Verdict::Partly
        };
        out.push(Claim {
            claim: format!(
                "Sec. 3.2: {} are very weakly sensitive",
                symbols.join(" and ")
            ),
            verdict: v,
            evidence: format!(
                "Criterion: raw C at least {LOW_FACTOR}× below the largest of its kind, and \
                 the weakest of its kind. {}.{weaker_text}",
                parts.join("; ")
            ),
            decided_by: page.to_owned(),
        });
    }
    if high.contains(&State::KY) {
        let (fy, fx) = (below_kind_max(r, State::KY), below_kind_max(r, State::KX));
        let ky_high = fy <= HIGH_FACTOR;
        let kx_high = fx <= HIGH_FACTOR;
        out.push(Claim {
            claim: "Sec. 3.2 calls the Y-gyro scale factor “k_x” highly sensitive: it means k_y (the azimuth gyro's)".into(),
            verdict: if ky_high && !kx_high {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "ky C = {} vs kx C = {} ({} apart) and kz C = {}: only ky stands out among the \
                 scale factors, so the list reads correctly with k_y, not with k_x.",
                raw(State::KY),
                raw(State::KX),
                factor_text(res.raw_of(State::KY).unwrap_or(f64::NAN) / res.raw_of(State::KX).unwrap_or(f64::NAN).max(f64::MIN_POSITIVE)),
                raw(State::KZ)
            ),
            decided_by: page.to_owned(),
        });
    }
    out
}

fn verdict(ok: usize, of: usize) -> Verdict {
    if ok == of {
        Verdict::Holds
    } else if ok == 0 {
        Verdict::DoesNotHold
    } else {
        Verdict::Partly
    }
}

fn assumptions(
    stem: &str,
    scenario: &SensitivityScenario,
    r: &SensitivityReport,
) -> Vec<Assumption> {
    let res = &r.result;
    let source = format!("analyses/{stem}.toml");
    let i = &res.integration;
    let priors: Vec<String> = res
        .states()
        .iter()
        .map(|s| {
            let u = s.kind().display_unit();
            format!(
                "{} {} {}",
                s.symbol(),
                format_compact(u.from_si(res.prior_sigma_of(*s).unwrap_or(f64::NAN)), 4),
                u.symbol()
            )
        })
        .collect();
    let nominal = if scenario.nominal.as_slice().iter().all(|v| *v == 0.0) {
        "X₀ = 0 (no initial misalignment, all coefficients zero)".to_owned()
    } else {
        scenario
            .nominal
            .iter()
            .filter(|(_, v)| *v != 0.0)
            .map(|(s, v)| {
                let u = s.kind().display_unit();
                format!(
                    "{} = {} {}",
                    s.symbol(),
                    format_compact(u.from_si(v), 4),
                    u.symbol()
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    vec![
        Assumption {
            what: format!("{}: latitude", scenario.title),
            value: format!("{}°", scenario.latitude_deg),
            source: source.clone(),
        },
        Assumption {
            what: format!("{}: sampling and window", scenario.title),
            value: format!(
                "every {} s from {} to {} s ({} outputs); RK4 step {} s",
                i.sample_interval_s,
                i.window_start_s,
                i.window_end_s,
                res.series.len(),
                i.step_s
            ),
            source: source.clone(),
        },
        Assumption {
            what: format!("{}: nominal point", scenario.title),
            value: nominal,
            source: source.clone(),
        },
        Assumption {
            what: format!("{}: characteristic", scenario.title),
            value: format!("{} (Frobenius norm over the outputs)", res.norm.formula()),
            source: source.clone(),
        },
        Assumption {
            what: format!(
                "{}: a-priori 1σ for the scaled characteristic",
                scenario.title
            ),
            value: priors.join(", "),
            source,
        },
    ]
}
