//! The report page of a filter analysis (Table 3, Figs. 7-11).

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::filter::{
    FilterRun, MISALIGNMENTS, SchemeResult, display, frame_name, held_text, premise_name, run,
    write_figures, write_figures_prefixed,
};
use alignlab_filter::{SchemeFrame, TransportFrame};
use alignlab_model::units::{ARCSEC, DEG_PER_H};
use alignlab_model::{State, StateKind};
use alignlab_report::{Align, Table, format_compact, format_pretty, format_rel_diff};
use alignlab_scenario::FilterScenario;
use alignlab_scenario::filter::FilterScheme;
use std::fmt::Write as _;
use std::path::Path;

/// The paper's convergence time (Sec. 4: "stable convergence after 300 s").
const CONVERGED_S: f64 = 300.0;
/// |k| below this counts as levelled off (σ changing by under 1 % per 10 % more time).
const FLAT_EXPONENT: f64 = 0.1;
/// V counts as "no better than II" unless its φy RMS is lower by more than this fraction
/// (the Monte Carlo RMS of 200 runs is uncertain by about 1/√400 = 5 %).
const NO_BETTER_MARGIN: f64 = 0.10;
/// The paper's bound on the scale-factor estimation errors of scheme IV.
const SCALE_FACTOR_BOUND: f64 = 5e-10;

/// Whether the scheme's filter frame is the one that obeys Eqs. 9-12 in its truth.
fn matched(r: &SchemeResult) -> bool {
    matches!(
        (r.report.frame, r.transport_frame),
        (SchemeFrame::Platform, TransportFrame::Platform)
            | (SchemeFrame::GyroAxes, TransportFrame::GyroAxes)
    )
}

/// `x` for reading: four significant digits, a true minus sign, "—" when not finite.
fn pretty(x: f64) -> String {
    if x.is_finite() {
        format_pretty(x, 4)
    } else {
        "—".into()
    }
}

fn arcsec(x: f64) -> String {
    if x.is_finite() {
        format!("{}″", pretty(x))
    } else {
        "—".into()
    }
}

/// A scheme's name with its truth premise, unless the name already says it.
fn label(r: &SchemeResult) -> String {
    if r.report.name.contains("truth") {
        r.report.name.clone()
    } else {
        format!(
            "{} ({} truth)",
            r.report.name,
            premise_short(r.transport_frame)
        )
    }
}

/// The section on the study's target: its numbers per scheme in its unit, and whether it is
/// estimable (a bound of a target that is not is labelled prior-limited).
fn target_section(out: &crate::cmd::filter::FilterOutput) -> anyhow::Result<String> {
    let target = &out.target;
    let unit = target.display_unit();
    let mut md = format!(
        "## The target {} under model `{}`\n\n",
        target.label(),
        out.model.name()
    );
    let _ = writeln!(
        md,
        "τ = {} at the end of the alignment, in each scheme's frame ({}). Bound σ = √(cᵀPc) of \
         the bound's final covariance; NEES of τ alone (one degree of freedom) against its 95 % \
         interval. *Prior-limited*: τ is not estimable from the outputs for the scheme's states \
         under this model and profile (ΨᵀNc has a component along the null space of the \
         prior-free information), so its bound and spread measure the prior, not the \
         alignment.\n",
        target.symbol(),
        unit.symbol()
    );
    let mut t = Table::new([
        "Scheme",
        "Target",
        "Single run",
        "MC RMS",
        "MC mean",
        "Filter σ",
        "Bound σ",
        "NEES (1 dof)",
        "Estimable",
    ])
    .with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Left,
    ]);
    for r in &out.schemes {
        let tr = &r.report.target;
        let v = |x: Option<f64>| {
            x.map_or_else(|| "—".to_owned(), |x| format_compact(unit.from_si(x), 4))
        };
        let bound = match (tr.bound, tr.prior_limited) {
            (Some(b), true) => format!("{} (prior-limited)", format_compact(unit.from_si(b), 4)),
            (b, _) => v(b),
        };
        let nees = tr.nees.as_ref().map_or_else(
            || "—".to_owned(),
            |n| {
                format!(
                    "{} ({} … {}){}",
                    format_compact(n.mean, 3),
                    format_compact(n.lower, 3),
                    format_compact(n.upper, 3),
                    if n.consistent() {
                        ""
                    } else {
                        " NOT consistent"
                    }
                )
            },
        );
        t.push_row([
            r.report.name.clone(),
            target.symbol(),
            v(tr.single_run_error),
            v(tr.mc_rms),
            v(tr.mc_mean),
            v(tr.filter_sigma),
            bound,
            nees,
            crate::cmd::filter::target_status(tr).to_owned(),
        ])?;
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    md.push_str(&budget_section(out)?);
    Ok(md)
}

/// The error budget of the target per scheme, as the document carries it: each source
/// group's √share of σ² and its fraction, the largest prior shares, and the sum check.
fn budget_section(out: &crate::cmd::filter::FilterOutput) -> anyhow::Result<String> {
    use alignlab_filter::BudgetSource;
    let target = &out.target;
    let unit = target.display_unit();
    if out.schemes.iter().all(|r| r.report.target.budget.is_none()) {
        return Ok(String::new());
    }
    let mut md = format!(
        "### Error budget of {} under model `{}`\n\nThe bound's σ² of τ split by source, exact \
         for the linearised filter: each prior, process noise and measurement noise carried \
         through the closed loop with the filter's own gains, so the shares sum to σ² (the last \
         column: the relative difference of the sum from the bound², round-off). Each entry is \
         √share in {} and its fraction of σ². Held states are not in the bound; their consider \
         terms are in the consider budget below.\n\n",
        target.label(),
        out.model.name(),
        unit.symbol()
    );
    let mut t = Table::new([
        "Scheme",
        "Priors",
        "Largest prior shares",
        "Process noise",
        "Measurement noise",
        "Σ shares / bound² − 1",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for r in &out.schemes {
        let Some(b) = &r.report.target.budget else {
            continue;
        };
        let share = |v: f64| {
            let f = if b.total_variance > 0.0 {
                v / b.total_variance
            } else {
                0.0
            };
            format!(
                "{} ({} %)",
                format_compact(unit.from_si(v.max(0.0).sqrt()), 4),
                format_compact(100.0 * f, 3)
            )
        };
        let mut priors: Vec<_> = b
            .shares
            .iter()
            .filter(|s| s.source == BudgetSource::Prior)
            .collect();
        priors.sort_by(|a, c| c.variance.total_cmp(&a.variance));
        let largest: Vec<String> = priors
            .iter()
            .take(3)
            .filter(|s| s.fraction >= 0.01)
            .map(|s| {
                let sym = State::catalogue()
                    .iter()
                    .find(|x| x.name() == s.name)
                    .map_or(s.name.as_str(), |x| x.symbol());
                format!("{sym} {}", share(s.variance))
            })
            .collect();
        t.push_row([
            r.report.name.clone(),
            share(b.sum_of(BudgetSource::Prior)),
            largest.join(", "),
            share(b.sum_of(BudgetSource::ProcessNoise)),
            share(b.sum_of(BudgetSource::MeasurementNoise)),
            format!("{:.1e}", b.total_variance / b.bound_variance - 1.0),
        ])?;
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    Ok(md)
}

fn rms(r: &SchemeResult, st: State) -> f64 {
    display(&r.report.mc_rms, st)
}

/// `paper`: the file is one of the paper's (its claims are judged, its Table 3 compared).
pub fn write(
    stem: &str,
    scenario: &FilterScenario,
    mut result: crate::cmd::filter::FilterRun,
    dir: &Path,
    paper: bool,
) -> anyhow::Result<Contribution> {
    // The step-by-step histories (megabytes) stay out of the committed JSON: the page says
    // how to get them.
    let histories = std::mem::take(&mut result.output.histories);
    super::write_json(dir, stem, &result.output)?;
    result.output.histories = histories;
    // The paper's figure names belong to the paper's Table 3 page; another filter page
    // prefixes its own with its stem.
    let figures = if stem == "table3" {
        write_figures(&result, dir)?
    } else {
        write_figures_prefixed(&result, dir, &format!("{stem}-"))?
    };
    let out = &result.output;
    let sc = &out.scenario;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(sc.title.clone(), page.clone())
        .with_model(super::model_label(&sc.model, Some(&sc.target)))
        .with_paper_file(paper);
    let mut md = format!(
        "# {}\n\n{}",
        sc.title,
        super::model_line(&sc.model, Some(&sc.target))
    );
    if let Some(d) = &sc.description {
        let _ = writeln!(md, "{d}\n");
    }
    let settings = format!(
        "Settings: latitude {}°, {}{}, gyro outputs \
         sampled every {} s with {} °/h (1σ) white noise, {} Monte Carlo runs (seed {}, {}), \
         no process noise unless stated. Errors are final-time estimate − truth; \"single\" is \
         run 0, RMS and mean are over the Monte Carlo, filter σ is the filter's own final 1σ, \
         bound σ the Cramér-Rao bound linearised at the truth. Each scheme runs against the truth \
         premise its filter frame is built on (\"{}\" for the platform-frame schemes, the \
         gyro-axes premise for III); a row marked as a mismatch diagnostic runs a scheme against \
         the other premise.",
        sc.latitude_deg,
        if paper { "scheme II's profile, " } else { "" },
        super::profile_text(&scenario.profile),
        format_compact(sc.sample_interval_s, 6),
        format_compact(sc.noise_sigma / DEG_PER_H, 6),
        sc.monte_carlo.runs,
        sc.monte_carlo.seed,
        if sc.monte_carlo.randomize_prior {
            "prior mean drawn from the prior for each run"
        } else {
            if paper {
                "the same prior mean in every run, as one simulation of the paper"
            } else {
                "the same prior mean in every run"
            }
        },
        premise_name(sc.transport_frame),
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings);
    c.reading = Some(reading(sc, out.noise_fit.as_ref()));

    // Table 3, full: the paper's values beside ours only where the file is the paper's (a
    // file that is not has none; see `load`).
    let compare = out.schemes.iter().any(|r| !r.paper_error.0.is_empty());
    if compare {
        let _ = writeln!(md, "## Table 3, ours beside the paper's\n");
    } else {
        let _ = writeln!(md, "## Final errors\n");
    }
    let mut full_header = vec![
        "Scheme",
        "Truth premise",
        "State",
        "Single run",
        "MC RMS",
        "MC mean",
        "Filter σ",
        "Bound σ",
    ];
    let mut full_align = vec![
        Align::Left,
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ];
    let mut head_header = vec!["Scheme", "φx RMS", "φy RMS", "φz RMS"];
    let mut head_align = vec![Align::Left, Align::Right, Align::Right, Align::Right];
    if compare {
        full_header.extend(["Paper", "RMS vs paper"]);
        full_align.extend([Align::Right, Align::Right]);
        head_header.push("Paper (φx, φy, φz)");
        head_align.push(Align::Right);
    }
    let mut full = Table::new(full_header).with_align(&full_align);
    let mut headline = Table::new(head_header).with_align(&head_align);
    for r in &out.schemes {
        let rep = &r.report;
        let premise = match r.transport_frame {
            TransportFrame::Platform => "platform frame",
            TransportFrame::GyroAxes => "gyro-axes frame",
        };
        let mut cells = vec![rep.name.clone()];
        for st in MISALIGNMENTS {
            let paper = display(&r.paper_error, st);
            let ours = rms(r, st);
            let diff = format_rel_diff(ours, paper, 1);
            let mut row = vec![
                rep.name.clone(),
                premise.to_owned(),
                st.symbol().to_owned(),
                arcsec(display(&rep.single_run_error, st)),
                arcsec(ours),
                arcsec(display(&rep.mc_mean, st)),
                arcsec(display(&rep.filter_sigma, st)),
                arcsec(display(&rep.bound, st)),
            ];
            if compare {
                row.push(if paper.is_finite() {
                    arcsec(paper)
                } else {
                    "—".into()
                });
                row.push(diff.clone());
            }
            full.push_row(row)?;
            cells.push(if paper.is_finite() {
                format!("{} ({diff})", arcsec(ours))
            } else {
                arcsec(ours)
            });
        }
        if compare {
            cells.push(
                MISALIGNMENTS
                    .iter()
                    .map(|&st| {
                        let p = display(&r.paper_error, st);
                        if p.is_finite() {
                            arcsec(p)
                        } else {
                            "—".into()
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(", "),
            );
        }
        headline.push_row(cells)?;
    }
    md.push_str(&full.to_markdown());
    md.push('\n');
    md.push_str(&target_section(out)?);
    c.tables.push((
        if compare {
            format!(
                "{}: Monte Carlo RMS of the final misalignment errors ({} runs; relative difference to the paper in brackets)",
                sc.title, sc.monte_carlo.runs
            )
        } else {
            format!(
                "{}: Monte Carlo RMS of the final misalignment errors ({} runs)",
                sc.title, sc.monte_carlo.runs
            )
        },
        headline,
    ));

    if compare {
        let bound_note = bound_paragraph(&result);
        let _ = writeln!(md, "{bound_note}\n");
        c.summary.push(bound_note);
    }

    if let Some(fit) = &out.noise_fit {
        let note = noise_fit_section(&result, fit, &mut md)?;
        c.summary.push(note);
    }

    // The schemes.
    let _ = writeln!(md, "## The schemes\n");
    for (spec, r) in sc.schemes.iter().zip(&out.schemes) {
        let _ = writeln!(
            md,
            "- **{}**: {} states, filter in the {}, truth premise \"{}\"{}; left out: {}.{}",
            spec.scheme.name,
            r.report.states.len(),
            frame_name(spec.scheme.frame),
            premise_name(spec.transport_frame),
            if matched(r) {
                ""
            } else {
                " (not the premise its frame is built on: a mismatch diagnostic)"
            },
            held_text(spec, sc.model.states()),
            if spec.scheme.frame == SchemeFrame::GyroAxes {
                " Its φ are the misalignments of the gyro-axes frame, φ′ = φ + θ: its φy is the \
                 azimuth of the gyro triad (the X-gyro input axis), not of the accelerometer-based \
                 platform frame; the two differ by the installation angles θ, which III does not \
                 estimate."
            } else {
                ""
            }
        );
    }
    md.push('\n');

    // The premise finding: which frame obeys the printed equations decides scheme III's
    // premise, so it is read where a scheme is built on the gyro axes.
    if sc
        .schemes
        .iter()
        .any(|s| s.scheme.frame == SchemeFrame::GyroAxes)
    {
        let premise_note = premise_paragraph(&result);
        let _ = writeln!(md, "## Which frame obeys Eqs. 9-12\n\n{premise_note}\n");
        c.summary.push(premise_note);
    }

    // NEES. The paper's kind of run fixes the prior mean, which makes the initial error a
    // fixed vector rather than a draw from the prior; the textbook consistency check needs the
    // draw, so when the file fixes the prior the Monte Carlo is repeated with the prior mean
    // drawn per run (same seed, same truth).
    let drawn = if scenario.monte_carlo.randomize_prior {
        None
    } else {
        let mut s = scenario.clone();
        s.monte_carlo.randomize_prior = true;
        Some(run(&s, None)?)
    };
    let _ = writeln!(md, "## Consistency (NEES)\n");
    let mut header = vec![
        "Scheme",
        "Truth premise",
        "States",
        "95 % interval",
        "Average NEES",
        "Inside",
    ];
    if drawn.is_some() {
        header.extend(["Average NEES, prior mean drawn per run", "Inside"]);
    }
    let mut align = vec![
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Center,
    ];
    if drawn.is_some() {
        align.extend([Align::Right, Align::Center]);
    }
    let mut nees = Table::new(header).with_align(&align);
    for (i, r) in out.schemes.iter().enumerate() {
        let n = &r.report.nees;
        let mut row = vec![
            r.report.name.clone(),
            premise_short(r.transport_frame).to_owned(),
            n.states.to_string(),
            format!("{} … {}", pretty(n.lower), pretty(n.upper)),
            pretty(n.mean),
            if n.consistent() { "yes" } else { "no" }.to_owned(),
        ];
        if let Some(d) = drawn.as_ref().and_then(|d| d.output.schemes.get(i)) {
            let m = &d.report.nees;
            row.push(pretty(m.mean));
            row.push(if m.consistent() { "yes" } else { "no" }.to_owned());
        }
        nees.push_row(row)?;
    }
    md.push_str(&nees.to_markdown());
    md.push('\n');
    let nees_note = nees_paragraph(&result, paper);
    let _ = writeln!(md, "{nees_note}\n");
    c.summary.push(nees_note);
    if let Some(d) = &drawn {
        let drawn_note = format!(
            "With the prior mean drawn from the prior in each run (the textbook check, {} runs, \
             same seed): {}.",
            d.output.scenario.monte_carlo.runs,
            nees_paragraph_parts(d).join("; ")
        );
        let _ = writeln!(md, "{drawn_note}\n");
        c.summary.push(drawn_note);
    }

    // Consider budget.
    let _ = writeln!(
        md,
        "## Consider budget of the schemes that leave states out\n"
    );
    let _ = writeln!(
        md,
        "Final-time error of φ caused by each left-out state being off by its stated amount \
         (true − assumed; for a compensated state the 1σ bound of the compensating scheme), and by \
         the model mismatch (the truth's dynamics and outputs against the filter model at the true \
         parameters), each from the linearised filter gain (Schmidt consider analysis). A bias \
         that dwarfs the bound σ is what separates a scheme from the bound.\n"
    );
    let mut budget = Table::new(["Scheme", "Source", "φx", "φy", "φz"]).with_align(&[
        Align::Left,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for r in &out.schemes {
        for (source, map) in &r.report.consider.0 {
            let label = match State::from_name_in(source, sc.model.states()) {
                Ok(st) => format!("{} left out", st.symbol()),
                Err(_) => source.replace('_', " "),
            };
            let mut cells = vec![r.report.name.clone(), label];
            for st in MISALIGNMENTS {
                cells.push(arcsec(display(map, st)));
            }
            budget.push_row(cells)?;
        }
    }
    md.push_str(&budget.to_markdown());
    md.push('\n');
    let budget_note = budget_paragraph(&result);
    let _ = writeln!(md, "{budget_note}\n");
    c.summary.push(budget_note);

    // The linearised prediction, jointly over the shared data, against the Monte Carlo.
    let _ = writeln!(
        md,
        "## Linearised error prediction against the Monte Carlo\n\n\
         Every scheme's final error, linearised about the truth, is one affine map of the shared \
         inputs: the prior-mean error d, the measurement noise (the same samples for every scheme \
         of one truth premise) and the deterministic parts (left-out states off their truth, the \
         model mismatch). A scheme that takes values from an earlier scheme (IV from II) inherits \
         that scheme's map, so its covariance keeps the correlation between II's estimates and \
         IV's own use of the same data. Predicted mean and RMS with the file's fixed prior mean, \
         and 1σ with the prior mean drawn per run, beside the two Monte Carlos (φy):\n"
    );
    let mut pred = Table::new([
        "Scheme",
        "MC mean",
        "Predicted mean",
        "MC RMS",
        "Predicted RMS",
        "MC RMS, prior drawn",
        "Predicted RMS, prior drawn",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for (i, r) in out.schemes.iter().enumerate() {
        let lp = &r.report.linear_prediction;
        let st = State::PhiY;
        let drawn_rms = drawn
            .as_ref()
            .and_then(|d| d.output.schemes.get(i))
            .map_or(f64::NAN, |d| rms(d, st));
        pred.push_row([
            label(r),
            arcsec(display(&r.report.mc_mean, st)),
            arcsec(display(&lp.mean_fixed_prior, st)),
            arcsec(rms(r, st)),
            arcsec(display(&lp.rms_fixed_prior, st)),
            arcsec(drawn_rms),
            arcsec(display(&lp.sigma_prior_drawn, st).hypot(display(&lp.deterministic, st))),
        ])?;
    }
    md.push_str(&pred.to_markdown());
    md.push('\n');
    let joint_note = joint_paragraph(&result);
    let _ = writeln!(md, "{joint_note}\n");
    c.summary.push(joint_note);

    // Figures.
    let _ = writeln!(md, "## Figures\n");
    for f in &figures {
        c.add_figure(&mut md, &f.stem, &f.caption);
    }

    // Claims: the paper's, judged on the paper's files only.
    if paper {
        c.claims = claims(&result, &page, &figures);
        let _ = writeln!(md, "## The paper's claims\n");
        md.push_str(&c.claims_markdown()?);
        md.push('\n');
    }

    // Assumptions.
    c.assumptions = assumptions(sc, stem);
    c.finish_page(
        md,
        stem,
        dir,
        &format!(
            " (final-time numbers, SI). The step-by-step estimates, σ and truths of run 0 behind \
             Figs. 7-11: `alignlab filter analyses/{stem}.toml --csv DIR` (tidy CSV, field units) \
             or `--json`"
        ),
    )?;
    Ok(c)
}

/// Which noise reading a filter page's numbers are at, for the labels of its claims: the
/// file's white noise, or the density fitted to the paper's errors.
fn reading(sc: &FilterScenario, fit: Option<&crate::cmd::filter::NoiseFitOutput>) -> String {
    use alignlab_model::noise::DEG_PER_RT_H;
    let white = match fit {
        Some(f) => format!(
            "noise density N̂ = {} °/√h, fitted to the paper's Table 3",
            format_compact(f.fit.density / DEG_PER_RT_H, 4)
        ),
        None => format!(
            "noise {} °/h (1σ) per {} s sample (N = {} °/√h)",
            format_compact(sc.noise_sigma / DEG_PER_H, 4),
            format_compact(sc.sample_interval_s, 6),
            format_compact(sc.noise.angle_random_walk() / DEG_PER_RT_H, 4)
        ),
    };
    match sc.noise.bias_instability() {
        Some(b) => format!(
            "{white}, bias instability {} °/h",
            format_compact(b.sigma() / DEG_PER_H, 4)
        ),
        None => white,
    }
}

/// The paper's accuracy claims on the azimuth misalignment, ″, with where they are made.
const ACCURACY_CLAIMS: [(f64, &str); 3] = [
    (1.0, "English abstract: \"within 1″\""),
    (7.0, "conclusion: \"under 7″\""),
    (10.0, "Chinese abstract: \"within 10″\""),
];

/// The sampling interval at which a per-sample 1σ `sigma` (rad/s) has the density `n`
/// (rad/√s): Δt = (N/σ)² (Eq. N1).
fn interval_for(n: f64, sigma: f64) -> f64 {
    (n / sigma).powi(2)
}

/// The section of a page whose study ran at the density fitted to the paper's errors: the
/// fit, its check, Table 3 at that density against the paper, and the accuracy claims as
/// densities. Returns its summary sentence.
fn noise_fit_section(
    result: &FilterRun,
    fit: &crate::cmd::filter::NoiseFitOutput,
    md: &mut String,
) -> anyhow::Result<String> {
    use alignlab_model::noise::DEG_PER_RT_H;
    let out = &result.output;
    let paper_sigma = 0.01 * DEG_PER_H;
    let f = &fit.fit;
    let dens = |x: f64| format_compact(x / DEG_PER_RT_H, 4);
    let hz = |n: f64| 1.0 / interval_for(n, paper_sigma);
    let _ = writeln!(
        md,
        "## The paper's noise reading: the density its Table 3 implies
"
    );
    let summary = format!(
        "Only the density N = σ·√Δt of the white gyro noise enters the bound, and the paper \
         gives σ = 0.01 °/h without Δt. Reading each printed {st} error of {schemes} as one draw \
         from N(0, bound²), the maximum-likelihood density is \
         N̂ = {n} °/√h (95 % interval {lo} to {hi} °/√h, {how}): \
         0.01 °/h sampled at {r} Hz (Δt = {dt} s; interval {rlo} to {rhi} Hz). Everything on this \
         page ran at N̂ (the outputs sampled every {own} s with σ = N̂/√Δt = {sig} °/h).",
        st = fit.state,
        schemes = fit.schemes.join(", "),
        n = dens(f.density),
        lo = dens(f.lower),
        hi = dens(f.upper),
        how = if f.method == "likelihood" {
            "profile likelihood, the bounds recomputed at each density".to_owned()
        } else {
            format!("χ² with {} degrees of freedom", f.errors.len())
        },
        r = format_compact(hz(f.density), 3),
        dt = format_compact(interval_for(f.density, paper_sigma), 3),
        rlo = format_compact(hz(f.upper), 3),
        rhi = format_compact(hz(f.lower), 3),
        own = format_compact(out.scenario.sample_interval_s, 6),
        sig = format_compact(out.scenario.noise_sigma / DEG_PER_H, 4),
    );
    let _ = writeln!(md, "{summary}\n");
    let _ = writeln!(
        md,
        "The fit (Eqs. F1-F4 of the filter crate's `noise_fit` module): N̂² = Σ(eᵢ/cᵢ)²/k with cᵢ \
         the bound at unit density, computed at the file's density ({file} °/√h), gives \
         {p0} °/√h ({p1} to {p2}). Checked at that density, the bounds depart from \
         proportionality by up to {prop}: the prior's information does not scale with N, and \
         the φy bound falls more slowly than N. {then}\n",
        file = dens(fit.file_density),
        p0 = dens(f.proportional.0),
        p1 = dens(f.proportional.1),
        p2 = dens(f.proportional.2),
        prop = f
            .proportionality
            .map_or("—".into(), |p| format!("{:.0} %", 100.0 * p)),
        then = if f.method == "likelihood" {
            "So the closed form does not stand, and N̂ above maximises the likelihood with each \
             bound recomputed at every trial density (Eqs. F5, F6)."
        } else {
            "Within 1 %, so the closed form stands."
        },
    );
    let mut t = Table::new([
        "Scheme",
        "Paper",
        "Bound at N̂",
        "Paper / bound",
        "MC RMS at N̂",
        "MC RMS vs paper",
        "Within ±30 %",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Center,
    ]);
    let st = State::from_name_in(fit.state, out.scenario.model.states())
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    for (k, name) in fit.schemes.iter().enumerate() {
        let r = out
            .schemes
            .iter()
            .find(|r| r.report.name == *name)
            .ok_or_else(|| anyhow::anyhow!("fitted scheme {name} has no result"))?;
        let paper = f.errors[k] / ARCSEC;
        let ours = rms(r, st);
        let within = (ours / paper - 1.0).abs() <= 0.30;
        t.push_row([
            name.clone(),
            arcsec(paper),
            arcsec(fit.bounds_at_fit[k] / ARCSEC),
            crate::fmt::fixed(f.standardised[k], 2),
            arcsec(ours),
            format_rel_diff(ours, paper, 1),
            if within { "yes" } else { "no" }.to_owned(),
        ])?;
    }
    // Schemes run but not fitted (e.g. the other reading of IV), for comparison.
    for r in out
        .schemes
        .iter()
        .filter(|r| !fit.schemes.contains(&r.report.name))
    {
        let paper = display(&r.paper_error, st);
        let ours = rms(r, st);
        t.push_row([
            format!("{} (not fitted)", r.report.name),
            if paper.is_finite() {
                arcsec(paper)
            } else {
                "—".into()
            },
            arcsec(display(&r.report.bound, st)),
            if paper.is_finite() {
                format!("{:.2}", paper / display(&r.report.bound, st))
            } else {
                "—".into()
            },
            arcsec(ours),
            format_rel_diff(ours, paper, 1),
            if paper.is_finite() && (ours / paper - 1.0).abs() <= 0.30 {
                "yes"
            } else {
                "no"
            }
            .to_owned(),
        ])?;
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "\"Paper / bound\" is each printed error in units of its bound at N̂: a printed error \
         that the bound explains is of order 1. The Monte Carlo RMS includes the consider \
         biases of states held at a wrong value (the bound does not), which is where RMS and \
         bound part.\n"
    );
    // The accuracy claims as densities.
    let _ = writeln!(md, "### The paper's accuracy claims as noise densities\n");
    let mut claims = Table::new([
        "Claim",
        "Scheme",
        "Holds (1σ bound) for N up to",
        "= 0.01 °/h sampled at",
    ])
    .with_align(&[Align::Left, Align::Left, Align::Right, Align::Right]);
    for (limit, said) in ACCURACY_CLAIMS {
        for (k, name) in fit.schemes.iter().enumerate() {
            let n_max = limit * ARCSEC / f.unit_bounds[k];
            claims.push_row([
                said.to_owned(),
                name.clone(),
                format!("{} °/√h", dens(n_max)),
                format!("{} Hz", format_compact(hz(n_max), 3)),
            ])?;
        }
    }
    md.push_str(&claims.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "A claim holds, for a scheme, when its {st} bound at the final time is under the stated \
         angle. The largest density is claim/cᵢ with cᵢ the bound per unit density at N̂ (the \
         bound is not proportional to N far from N̂, so the rows far from N̂ are \
         approximate). For scale: 0.001-0.003 °/√h is the angle random walk of navigation-grade \
         ring-laser and fibre-optic gyros, not a figure of the paper's floated gyros (an assumption; \
         the conclusions page shows the bound against N).\n",
        st = fit.state
    );
    Ok(summary)
}

fn premise_short(p: TransportFrame) -> &'static str {
    match p {
        TransportFrame::Platform => "platform",
        TransportFrame::GyroAxes => "gyro axes",
    }
}

fn find(run: &FilterRun, f: impl Fn(&FilterScheme, &SchemeResult) -> bool) -> Vec<&SchemeResult> {
    run.output
        .scenario
        .schemes
        .iter()
        .zip(&run.output.schemes)
        .filter(|(s, r)| f(s, r))
        .map(|(_, r)| r)
        .collect()
}

/// The 15-state platform-frame scheme (II) of the section's premise.
fn full_scheme(run: &FilterRun) -> Option<&SchemeResult> {
    let premise = run.output.scenario.transport_frame;
    find(run, |s, r| {
        s.scheme.estimated.len() == run.output.scenario.model.states().len()
            && s.scheme.frame == SchemeFrame::Platform
            && r.transport_frame == premise
    })
    .into_iter()
    .next()
}

fn by_name<'a>(run: &'a FilterRun, name: &str) -> Option<&'a SchemeResult> {
    run.output.schemes.iter().find(|r| r.report.name == name)
}

/// The paper's φy against our Cramér-Rao bound: a value far below the bound is out of reach
/// on average for any unbiased estimator under our assumptions.
fn bound_paragraph(run: &FilterRun) -> String {
    let mut below = Vec::new();
    let mut within = Vec::new();
    for r in run.output.schemes.iter().filter(|r| matched(r)) {
        let paper = display(&r.paper_error, State::PhiY);
        if !paper.is_finite() {
            continue;
        }
        let bound = display(&r.report.bound, State::PhiY);
        let text = format!(
            "{} (paper {}, bound σ {}, our single run {})",
            label(r),
            arcsec(paper),
            arcsec(bound),
            arcsec(display(&r.report.single_run_error, State::PhiY).abs())
        );
        if paper < bound {
            below.push(text);
        } else {
            within.push(text);
        }
    }
    let mut s = String::from(
        "How to read the comparison: the paper gives one number per state and scheme, from one \
         simulation with unstated truth, prior and sampling, so its values compare with one run \
         of ours as much as with our RMS.",
    );
    if !below.is_empty() {
        let _ = write!(
            s,
            " The paper's φy lies below our Cramér-Rao bound for {}: with our assumptions no \
             unbiased estimator reaches it on average, although single runs can.",
            below.join("; ")
        );
    }
    if !within.is_empty() {
        let _ = write!(
            s,
            " It lies at or above the bound for {}.",
            within.join("; ")
        );
    }
    s
}

fn premise_paragraph(run: &FilterRun) -> String {
    let mut s = String::from(
        "The printed model (Eqs. 9-12) does not keep its form in a frame turned by the gyro \
         installation angles: to first order the misalignment dynamics of the gyro-axes frame \
         differ by (Δsx V + Δox sW, 2Δsx cW, Δox cW − Δoz V). So scheme III's premise — build the \
         platform frame on the gyro input axes and Δsx, Δox, Δoz vanish — holds only if the \
         equations hold in the gyro-axes frame. The paper does not say which frame obeys them; we \
         run both.",
    );
    if let Some(f) = run.output.frames.first() {
        let _ = write!(
            s,
            " With the true installation angles the gyro-axes frame is turned from the platform \
             frame by θ = ({}, {}, {})″, and over the run the two frames' misalignment dynamics \
             differ by up to {} °/h (φx, φy, φz: {} °/h), against {} °/h (1σ) of noise per {} s sample.",
            pretty(f.frame.theta[0] / ARCSEC),
            pretty(f.frame.theta[1] / ARCSEC),
            pretty(f.frame.theta[2] / ARCSEC),
            pretty(
                f.frame
                    .dynamics_mismatch
                    .iter()
                    .fold(0.0_f64, |a, b| a.max(*b))
                    / DEG_PER_H
            ),
            f.frame
                .dynamics_mismatch
                .iter()
                .map(|v| pretty(v / DEG_PER_H))
                .collect::<Vec<_>>()
                .join(", "),
            pretty(run.output.scenario.noise_sigma / DEG_PER_H),
            format_compact(run.output.scenario.sample_interval_s, 6),
        );
    }
    let iii = find(run, |s, _| s.scheme.frame == SchemeFrame::GyroAxes);
    let text = |r: &SchemeResult| {
        format!(
            "{}: φy RMS {}, bound σ {}, model-mismatch bias {}",
            label(r),
            arcsec(rms(r, State::PhiY)),
            arcsec(display(&r.report.bound, State::PhiY)),
            arcsec(
                r.report
                    .consider
                    .get("model_mismatch")
                    .map_or(f64::NAN, |m| display(m, State::PhiY))
            )
        )
    };
    let primary: Vec<String> = iii.iter().filter(|r| matched(r)).map(|r| text(r)).collect();
    let diagnostic: Vec<String> = iii
        .iter()
        .filter(|r| !matched(r))
        .map(|r| text(r))
        .collect();
    if !primary.is_empty() {
        let _ = write!(
            s,
            " Scheme III is run against its own premise (Table 3's III row): {}.",
            primary.join("; ")
        );
    }
    if !diagnostic.is_empty() {
        let _ = write!(
            s,
            " As a mismatch diagnostic, against the platform-frame truth: {}. There III's frame \
             carries a forcing its model lacks, and its errors exceed its σ by orders of \
             magnitude; the diagnostic measures what the premise is worth, it is not a result of \
             scheme III.",
            diagnostic.join("; ")
        );
    }
    s
}

/// "II (platform truth) 15.00 in 14.25 … 15.77: inside" for each matched scheme.
fn nees_paragraph_parts(run: &FilterRun) -> Vec<String> {
    run.output
        .schemes
        .iter()
        .filter(|r| matched(r))
        .map(|r| {
            let n = &r.report.nees;
            format!(
                "{} {} in {} … {}: {}",
                label(r),
                pretty(n.mean),
                pretty(n.lower),
                pretty(n.upper),
                if n.consistent() { "inside" } else { "outside" }
            )
        })
        .collect()
}

fn nees_paragraph(run: &FilterRun, paper: bool) -> String {
    let parts = nees_paragraph_parts(run);
    let mut s = format!(
        "NEES of the schemes whose filter frame matches the truth premise: {}.",
        parts.join("; ")
    );
    if run.output.scenario.monte_carlo.randomize_prior {
        s.push_str(
            " Each run draws its prior mean from the prior, so a consistent filter's average \
             NEES lies in its interval 95 % of the time.",
        );
    } else {
        let sc = &run.output.scenario;
        let st = State::PhiY;
        let off =
            (sc.prior_mean.get(st).unwrap_or(0.0) - sc.truth.get(st).unwrap_or(0.0)).abs() / ARCSEC;
        let sigma = sc.prior_sigma.get(st).unwrap_or(f64::NAN) / ARCSEC;
        let _ = write!(
            s,
            " Every run starts from the same prior mean and the same truth{}; the initial error \
             is then a fixed vector, not a draw from the prior (φy is {} off against a prior σ \
             of {}), so a filter whose model is right sits below the χ² interval when that \
             error is small against σ: conservative, not overconfident. Set \
             filter.monte_carlo.randomize_prior = true for the textbook check.",
            if paper {
                ", as the paper's single simulation does"
            } else {
                ""
            },
            arcsec(off),
            arcsec(sigma)
        );
    }
    let gross: Vec<String> = run
        .output
        .schemes
        .iter()
        .filter(|r| !r.report.nees.consistent() && r.report.nees.mean > r.report.nees.upper)
        .map(|r| format!("{} ({})", label(r), pretty(r.report.nees.mean)))
        .collect();
    if !gross.is_empty() {
        let _ = write!(
            s,
            " Above the interval (errors the filter's σ does not cover): {}.",
            gross.join(", ")
        );
    }
    s
}

fn budget_paragraph(run: &FilterRun) -> String {
    let mut s = String::new();
    let (Some(ii), Some(iv)) = (by_name(run, "II"), by_name(run, "IV")) else {
        return "The consider terms are listed per scheme above.".into();
    };
    let term = |r: &SchemeResult, source: &str| {
        r.report
            .consider
            .get(source)
            .map_or(f64::NAN, |m| display(m, State::PhiY))
    };
    let _ = write!(
        s,
        "Scheme IV's φy bound σ is {} but its RMS is {}: the compensation with II's estimates \
         carries II's errors (Δsx: {}, Δoz: {} of φy error for a 1σ error in each, if those \
         errors were independent of IV's data; they are not, see the joint prediction below) and \
         Δox, left out at its true 1′, adds {}. Scheme II itself has φy RMS {}.",
        arcsec(display(&iv.report.bound, State::PhiY)),
        arcsec(rms(iv, State::PhiY)),
        arcsec(term(iv, "d_sx")),
        arcsec(term(iv, "d_oz")),
        arcsec(term(iv, "d_ox")),
        arcsec(rms(ii, State::PhiY)),
    );
    if let Some(v) = by_name(run, "V") {
        let _ = write!(
            s,
            " Scheme V leaves Δsy and Δoy out at their true 1′: φy consider terms {} and {}, \
             RMS {} against II's {} — leaving them out neither helps nor hurts much, because they \
             enter φy' only multiplied by the small W terms.",
            arcsec(term(v, "d_sy")),
            arcsec(term(v, "d_oy")),
            arcsec(rms(v, State::PhiY)),
            arcsec(rms(ii, State::PhiY)),
        );
    }
    s
}

fn claims(run: &FilterRun, page: &str, figures: &[super::super::cmd::WrittenFigure]) -> Vec<Claim> {
    let mut out = Vec::new();
    // The figure this page wrote for the paper's Fig. n (its name carries the page's prefix
    // on pages other than Table 3's); the page itself if it wrote none.
    let fig = |n: &str| {
        figures
            .iter()
            .find(|f| f.stem == n || f.stem.ends_with(&format!("-{n}")))
            .map_or_else(|| page.to_owned(), |f| format!("paper/{}.png", f.stem))
    };
    let ii = full_scheme(run);
    // "Convergence" after 300 s: without process noise σ never levels off; what matters is
    // whether it is still falling, i.e. still limited by the information the run collects.
    if let (Some(ii), Some(h)) = (
        ii,
        ii.and_then(|ii| run.histories.iter().find(|h| h.scheme == ii.report.name)),
    ) && let Some(sig) = h.sigma_of(State::PhiY)
        && let Some(fit) = power_law_fit(&h.times, sig, CONVERGED_S)
    {
        let k = h
            .times
            .iter()
            .position(|t| *t >= CONVERGED_S - 1e-9)
            .unwrap_or(h.times.len() - 1);
        let end = sig[sig.len() - 1];
        let t_end = h.times[h.times.len() - 1];
        out.push(Claim {
            claim: "Stable convergence after 300 s (Sec. 4)".into(),
            verdict: if fit.exponent > -FLAT_EXPONENT {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "scheme {}: still limited by information, not converged. With no process noise the filter's φy σ keeps falling as long as data come: over the claimed converged part of the run, {}-{} s, σ ∝ tᵏ with k = {} (least squares on log σ, rms log-residual {}); σ is {} at {} s and {} at {} s ({} ×, the fit gives {} ×). Counted as converged only if |k| < {FLAT_EXPONENT}",
                ii.report.name,
                format_compact(fit.from_s, 4),
                format_compact(t_end, 4),
                format_compact(fit.exponent, 3),
                format_compact(fit.rms_log_residual, 2),
                arcsec(sig[k] / ARCSEC),
                format_compact(h.times[k], 6),
                arcsec(end / ARCSEC),
                format_compact(t_end, 6),
                format_compact(sig[k] / end, 3),
                format_compact((h.times[k] / t_end).powf(fit.exponent), 3),
            ),
            decided_by: fig("fig7"),
        });
    }
    // Fig. 8: the installation angles Δsx and Δoz.
    if let Some(ii) = ii {
        let angles = [State::DSx, State::DOz];
        let worst = angles.iter().map(|&st| rms(ii, st)).fold(0.0_f64, f64::max);
        out.push(Claim {
            claim: "Δsx, Δoz estimate errors within 0.5″ (Sec. 4, Fig. 8)".into(),
            verdict: if worst <= 0.5 {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "scheme {}'s MC RMS: Δsx {}, Δoz {} over {} runs",
                ii.report.name,
                arcsec(rms(ii, State::DSx)),
                arcsec(rms(ii, State::DOz)),
                run.output.scenario.monte_carlo.runs
            ),
            decided_by: fig("fig8"),
        });
    }
    // III and IV better than II in azimuth.
    if let Some(ii) = ii {
        let base = rms(ii, State::PhiY);
        let iii = find(run, |s, r| {
            s.scheme.frame == SchemeFrame::GyroAxes && matched(r)
        });
        let diagnostic = find(run, |s, r| {
            s.scheme.frame == SchemeFrame::GyroAxes && !matched(r)
        });
        if !iii.is_empty() {
            let better = iii.iter().filter(|r| rms(r, State::PhiY) < base).count();
            out.push(Claim {
                claim: "Scheme III (frame on the gyro input axes) estimates azimuth better than II"
                    .into(),
                verdict: if better == iii.len() {
                    Verdict::Holds
                } else if better > 0 {
                    Verdict::Partly
                } else {
                    Verdict::DoesNotHold
                },
                evidence: format!(
                    "φy RMS: II {}; {} (III's φy is the azimuth of the gyro-axes frame, not of the platform frame). {}",
                    arcsec(base),
                    iii.iter()
                        .map(|r| format!("{} {}", label(r), arcsec(rms(r, State::PhiY))))
                        .collect::<Vec<_>>()
                        .join(", "),
                    if diagnostic.is_empty() {
                        String::new()
                    } else {
                        format!(
                            "It needs Eqs. 9-12 to hold in the gyro-axes frame: against the platform-frame truth (mismatch diagnostic) {}.",
                            diagnostic
                                .iter()
                                .map(|r| arcsec(rms(r, State::PhiY)))
                                .collect::<Vec<_>>()
                                .join(", ")
                        )
                    }
                ),
                decided_by: page.to_owned(),
            });
        }
        if let Some(iv) = by_name(run, "IV") {
            let v = rms(iv, State::PhiY);
            out.push(Claim {
                claim: "Scheme IV (compensating Δsx, Δoz with II's estimates) estimates azimuth better than II".into(),
                verdict: if v < base { Verdict::Holds } else { Verdict::DoesNotHold },
                evidence: format!(
                    "φy RMS: IV {} vs II {} (paper 6.86″ vs 25.45″); the compensation adds II's own errors (correlated with IV's, the same data), see the joint prediction",
                    arcsec(v),
                    arcsec(base)
                ),
                decided_by: page.to_owned(),
            });
        }
        if let Some(v5) = by_name(run, "V") {
            let v = rms(v5, State::PhiY);
            out.push(Claim {
                claim: "Scheme V (Δsy, Δoy left out) is no better than II".into(),
                verdict: if v >= base * (1.0 - NO_BETTER_MARGIN) {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                },
                evidence: format!(
                    "φy RMS: V {} vs II {} ({}); counted as no better unless lower by more than {:.0} %",
                    arcsec(v),
                    arcsec(base),
                    format_rel_diff(v, base, 1),
                    100.0 * NO_BETTER_MARGIN
                ),
                decided_by: page.to_owned(),
            });
        }
    }
    // Scale factors in IV.
    let sc = &run.output.scenario;
    let w_deg_h = sc.site.horizontal_earth_rate() / DEG_PER_H;
    if let Some(iv) = by_name(run, "IV") {
        let ks = [State::KX, State::KY, State::KZ];
        let worst = ks
            .iter()
            .map(|&st| iv.report.mc_rms.get(st.name()).unwrap_or(f64::NAN))
            .fold(0.0_f64, f64::max);
        out.push(Claim {
            claim: "Scale-factor estimate errors within 5e-10 in scheme IV (Sec. 4, Fig. 11)".into(),
            verdict: if worst <= SCALE_FACTOR_BOUND {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "IV's MC RMS of kx, ky, kz: {} (largest {}). kx and kz enter the outputs (Eqs. 14, 16) multiplied by the earth-rate component W = Ω cos L ≈ {} °/h, so an error of 5×10⁻¹⁰ is a {} °/h signal against {} °/h noise per {} s sample: no {}-s run can resolve it",
                ks.iter()
                    .map(|&st| alignlab_report::format_sci(iv.report.mc_rms.get(st.name()).unwrap_or(f64::NAN), 3))
                    .collect::<Vec<_>>()
                    .join(", "),
                alignlab_report::format_sci(worst, 3),
                format_compact(w_deg_h, 3),
                format_compact(SCALE_FACTOR_BOUND * w_deg_h, 2),
                format_compact(sc.noise_sigma / DEG_PER_H, 3),
                format_compact(sc.sample_interval_s, 4),
                format_compact(sc.duration_s, 4),
            ),
            decided_by: fig("fig11"),
        });
    }
    // Accuracy.
    let good: Vec<&SchemeResult> = run.output.schemes.iter().filter(|r| matched(r)).collect();
    if !good.is_empty() {
        let horiz = good
            .iter()
            .map(|r| rms(r, State::PhiX).max(rms(r, State::PhiZ)))
            .fold(0.0_f64, f64::max);
        out.push(Claim {
            claim: "Horizontal misalignment errors under 1″ (abstract)".into(),
            verdict: if horiz < 1.0 {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "largest φx or φz RMS among the schemes matched to their truth premise: {}",
                arcsec(horiz)
            ),
            decided_by: page.to_owned(),
        });
        let (best_name, best) = good
            .iter()
            .map(|r| (r.report.name.clone(), rms(r, State::PhiY)))
            .fold((String::new(), f64::INFINITY), |a, b| {
                if b.1 < a.1 { b } else { a }
            });
        for (limit, source) in [(7.0, "conclusion"), (10.0, "Chinese abstract")] {
            out.push(Claim {
                claim: format!("Azimuth misalignment error under {limit}″ ({source})"),
                verdict: if best < limit { Verdict::Holds } else { Verdict::DoesNotHold },
                evidence: format!(
                    "best φy RMS among the matched schemes: {} ({best_name}); the paper's Table 3 gives 5.04″ (III) and 6.86″ (IV)",
                    arcsec(best)
                ),
                decided_by: page.to_owned(),
            });
        }
    }
    let d = run.output.scenario.duration_s;
    out.push(Claim {
        claim: "The whole alignment takes less than 10 min".into(),
        verdict: if d <= 600.0 {
            Verdict::Holds
        } else {
            Verdict::DoesNotHold
        },
        evidence: format!(
            "{}: {} s of data; the accuracy reached in that time is in the claims above",
            super::profile_text(&run.output.scenario.profile),
            format_compact(d, 6)
        ),
        decided_by: page.to_owned(),
    });
    out
}

fn state_list(v: &alignlab_model::StateValues, states: &[State]) -> String {
    states
        .iter()
        .map(|&st| {
            let u = st.kind().display_unit();
            // No space before ″, as the paper writes angles.
            let gap = if u.symbol() == "″" { "" } else { " " };
            format!(
                "{} {}{gap}{}",
                st.symbol(),
                format_compact(v.get(st).unwrap_or(f64::NAN) / u.to_si(), 6),
                u.symbol()
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn assumptions(sc: &FilterScenario, stem: &str) -> Vec<Assumption> {
    let source = format!("analyses/{stem}.toml");
    let a = |what: &str, value: String| Assumption {
        what: format!(
            "{}: {what}",
            sc.title.split(':').next().unwrap_or(&sc.title)
        ),
        value,
        source: source.clone(),
    };
    let states = sc.model.states();
    let of_kind =
        |k: StateKind| -> Vec<State> { states.iter().copied().filter(|s| s.kind() == k).collect() };
    let mis = &of_kind(StateKind::Misalignment);
    let ks = &of_kind(StateKind::ScaleFactor);
    let bs = &of_kind(StateKind::Bias);
    let angles = &of_kind(StateKind::InstallationAngle);
    let q = if sc.process_noise_psd.as_slice().iter().all(|v| *v == 0.0) {
        "none (Eq. 17: constant coefficients; Eqs. 9-12 carry no noise)".to_owned()
    } else {
        sc.process_noise_psd
            .iter()
            .filter(|(_, q)| *q > 0.0)
            .map(|(st, q)| {
                let u = st.kind().display_unit();
                format!(
                    "{} {} {}/√s",
                    st.symbol(),
                    format_compact(q.sqrt() / u.to_si(), 4),
                    u.symbol()
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    vec![
        a("latitude", format!("{}°", sc.latitude_deg)),
        a(
            "sampling interval",
            format!("{} s", format_compact(sc.sample_interval_s, 6)),
        ),
        a("true initial misalignments", state_list(&sc.truth, mis)),
        a(
            "true gyro coefficients",
            format!(
                "{}; {}; {}",
                state_list(&sc.truth, ks),
                state_list(&sc.truth, bs),
                state_list(&sc.truth, angles)
            ),
        ),
        a(
            "filter prior",
            format!(
                "mean {}; 1σ {}; {}; {}; {}",
                if sc.prior_mean.as_slice().iter().all(|v| *v == 0.0) {
                    "0".to_owned()
                } else {
                    state_list(&sc.prior_mean, states)
                },
                state_list(&sc.prior_sigma, mis),
                state_list(&sc.prior_sigma, ks),
                state_list(&sc.prior_sigma, bs),
                state_list(&sc.prior_sigma, angles)
            ),
        ),
        a("process noise", q),
        a(
            "truth premise (frame obeying Eqs. 9-12)",
            format!(
                "each scheme against the premise its frame is built on: {} for the platform-frame schemes, the gyro-axes frame for III; III also against the platform-frame truth as a mismatch diagnostic where the file says so",
                premise_name(sc.transport_frame)
            ),
        ),
        a(
            "integration",
            format!(
                "RK4, {} sub-steps per interval (truth), {} (filter)",
                sc.truth_substeps, sc.filter_substeps
            ),
        ),
        a(
            "Monte Carlo",
            format!(
                "{} runs, seed {}, {}",
                sc.monte_carlo.runs,
                sc.monte_carlo.seed,
                if sc.monte_carlo.randomize_prior {
                    "prior mean drawn per run"
                } else {
                    "fixed prior mean"
                }
            ),
        ),
    ]
}

/// A least-squares fit of log σ = k log t + c.
#[derive(Clone, Copy, Debug)]
pub struct PowerLawFit {
    /// The exponent k.
    pub exponent: f64,
    /// The first time used, s.
    pub from_s: f64,
    /// Root-mean-square residual of log σ.
    pub rms_log_residual: f64,
}

/// Fit σ ∝ tᵏ to the samples with t ≥ `from` (and t, σ > 0).
pub fn power_law_fit(times: &[f64], sigma: &[f64], from: f64) -> Option<PowerLawFit> {
    let pts: Vec<(f64, f64)> = times
        .iter()
        .zip(sigma)
        .filter(|(t, s)| **t >= from && **t > 0.0 && **s > 0.0 && s.is_finite())
        .map(|(t, s)| (t.ln(), s.ln()))
        .collect();
    if pts.len() < 3 {
        return None;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let k = sxy / sxx;
    let c = my - k * mx;
    let rss: f64 = pts.iter().map(|p| (p.1 - k * p.0 - c).powi(2)).sum();
    Some(PowerLawFit {
        exponent: k,
        from_s: pts.iter().map(|p| p.0.exp()).fold(f64::INFINITY, f64::min),
        rms_log_residual: (rss / n).sqrt(),
    })
}

/// Scheme IV's budget two ways: consider terms of the compensated states added in quadrature
/// (as if II's errors were independent of IV's data), and the joint linearised prediction.
fn joint_paragraph(run: &FilterRun) -> String {
    let Some(iv) = by_name(run, "IV") else {
        return "The prediction uses the same linearisation as the bound; no scheme here takes \
                values from another."
            .into();
    };
    let st = State::PhiY;
    let bound = display(&iv.report.bound, st);
    let independent = iv
        .report
        .consider
        .0
        .iter()
        .map(|(_, m)| display(m, st))
        .filter(|v| v.is_finite())
        .fold(bound * bound, |a, v| a + v * v)
        .sqrt();
    let lp = &iv.report.linear_prediction;
    format!(
        "Scheme IV: adding the compensated states' consider terms in quadrature, as if II's \
         estimates were independent of IV's data, gives √(bound² + Σ terms²) = {} for φy. IV \
         reuses II's data, and II's Δsx, Δoz errors are correlated with the errors IV makes on \
         the same noise: jointly, the noise alone gives {} (1σ) about a mean of {} (Δox held at 0 \
         and the fixed prior mean), a predicted RMS of {} against the Monte Carlo's {} (mean {}). \
         The Monte Carlo RMS of {} runs is uncertain by about {:.0} % (1/√(2N)).",
        arcsec(independent),
        arcsec(display(&lp.sigma_noise, st)),
        arcsec(display(&lp.mean_fixed_prior, st)),
        arcsec(display(&lp.rms_fixed_prior, st)),
        arcsec(rms(iv, st)),
        arcsec(display(&iv.report.mc_mean, st)),
        iv.report.nees.runs,
        100.0 / (2.0 * iv.report.nees.runs as f64).sqrt(),
    )
}

#[cfg(test)]
mod tests {
    use super::power_law_fit;

    #[test]
    fn power_law_fit_recovers_the_exponent() {
        let t: Vec<f64> = (1..=360).map(f64::from).collect();
        let s: Vec<f64> = t.iter().map(|t| 3.0 * t.powf(-1.5)).collect();
        let f = power_law_fit(&t, &s, 180.0).unwrap();
        assert!((f.exponent + 1.5).abs() < 1e-12, "{}", f.exponent);
        assert!(f.rms_log_residual < 1e-12);
        assert_eq!(f.from_s, 180.0);
    }
}
