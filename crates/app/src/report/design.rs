//! The report page of a design analysis: the optimal ω(t) and A(t) against schemes I, II and
//! the best member of each family, the target's bound σ(t) of each, the table of bound, yardstick,
//! Monte Carlo RMS and NEES, and the EKF consistency study of the optimum (the optimum flown
//! again with one thing changed at a time, read off its own numbers).

use super::{Assumption, Contribution};
use crate::cmd::design::{DesignOutput, StudyFlight, states_above};
use alignlab_design::Shape;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H, DEG_PER_S};
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::DesignScenario;
use std::fmt::Write as _;
use std::path::Path;

fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

/// `of_paper`: the file is one of the paper's (a design page judges none of the paper's
/// claims; its limits are the paper's chosen ones or the file's).
pub fn write(
    stem: &str,
    scenario: &DesignScenario,
    out: crate::cmd::design::DesignOutput,
    dir: &Path,
    of_paper: bool,
) -> anyhow::Result<Contribution> {
    super::write_json(dir, stem, &out)?;
    let figs = crate::cmd::design::write_figures(&out, dir, stem)?;
    let page = format!("paper/{stem}.md");
    // Every result names its model and quantity: the title carries both.
    let (sym, quantity) = (out.quantity.symbol(), out.quantity.label());
    let title = format!(
        "{} — model {}, {quantity}",
        scenario.title,
        out.model.name()
    );
    let mut c = Contribution::new(title.clone(), page.clone())
        .with_model(super::model_label(&out.model, out.target.as_ref()))
        .with_paper_file(of_paper);
    let def = &scenario.definition;
    let d = &out.design;
    let mut md = format!(
        "# {title}\n\n{}",
        super::model_line(&out.model, out.target.as_ref())
    );
    if let Some(desc) = &scenario.description {
        let _ = writeln!(md, "{desc}\n");
    }
    let objective = match def.driving_noise.and_then(|g| g.bias_instability()) {
        None => format!(
            "the Cramér-Rao bound (1σ) of the {quantity} at T under the {} model for the estimated states, white measurement noise {} °/h",
            out.model.name(),
            format_sig(def.settings.noise_sigma / DEG_PER_H, 4)
        ),
        Some(b) => format!(
            "the posterior σ of the {quantity} at T of the Kalman filter linearised about the truth (the Riccati recursion) under the {} model, white measurement noise {} °/h and a Gauss-Markov bias instability of {} °/h (τ = {} s) driving the bias states",
            out.model.name(),
            format_sig(def.settings.noise_sigma / DEG_PER_H, 4),
            format_sig(b.sigma() / DEG_PER_H, 4),
            format_sig(b.correlation_time(), 4)
        ),
    };
    let gradient = if def.driving_noise.is_some() {
        "an adjoint of the Riccati recursion and of the RK4 linearisation; the families are searched under white noise (the sweep has no process noise) and their best members scored under the bias instability"
    } else {
        "an adjoint of the RK4 sensitivity integration"
    };
    let settings = format!(
        "Free-form ω(t): {} knots over T = {} s, piecewise-linear rate (piecewise-constant acceleration); limits |ω| ≤ {} °/s, |dω/dt| ≤ {} °/s²{}{}. Objective: {objective}, samples every {} s, latitude {}°. Exact gradient by {gradient}; spectral projected gradient from {} starts (schemes I and II, the best member of each family, {} random feasible designs).",
        def.grid.knots,
        format_sig(def.grid.duration_s, 4),
        format_sig(def.limits.max_rate / DEG_PER_S, 4),
        format_sig(def.limits.max_acceleration / DEG, 4),
        def.limits.max_azimuth.map_or(String::new(), |a| format!(
            ", cable wrap |A| ≤ {}°",
            format_sig(a / DEG, 4)
        )),
        if def.limits.ends_at_rest {
            ", ends at rest"
        } else {
            ""
        },
        format_sig(def.settings.sample_interval_s, 4),
        scenario.latitude_deg,
        d.starts.len(),
        def.random_starts,
    );
    let _ = writeln!(md, "{settings}\n");
    let shape = match d.shape {
        Shape::ConstantAtLimit => "a known shape: constant rate at the rate limit".to_owned(),
        Shape::Reversal => format!(
            "a known shape: reversals (ω changes sign; bang-bang between ±{} °/s at the acceleration limit)",
            format_sig(def.limits.max_rate / DEG_PER_S, 3)
        ),
        Shape::FreeForm => "no known shape (free-form)".to_owned(),
    };
    let headline = format!(
        "Model {}, target {quantity}: optimal {sym} bound {}″ at T = {} s (yardstick {}″: bound/yardstick = {}); best family member {}; the optimum is {shape}. Limits checked exactly on the optimum: {}.",
        out.model.name(),
        arcsec(out.optimal_target_bound),
        format_sig(def.grid.duration_s, 4),
        arcsec(out.yardstick_target_bound),
        format_sig(out.optimal_target_bound / out.yardstick_target_bound, 3),
        out.best_family_target_bound.map_or("—".into(), |b| format!(
            "{}″ (best family / optimal = {})",
            arcsec(b),
            format_sig(b / out.optimal_target_bound, 3)
        )),
        if d.violations.is_empty() {
            "all met".to_owned()
        } else {
            format!("violated {:?}", d.violations)
        },
    );
    let _ = writeln!(md, "{headline}\n");
    c.summary.push(headline);
    if let Some(w) = out
        .references
        .iter()
        .find(|r| r.name == crate::cmd::design::WHITE_OPTIMUM)
    {
        let line = format!(
            "The optimum designed for white noise alone (the same limits, the bias instability left out of the bound) scores {}″ under the bias instability: designing for the bias instability gains a factor {} at T, and changes the answer from the white-noise optimum's profile to the one above.",
            arcsec(w.target_bound),
            format_sig(w.target_bound / out.optimal_target_bound, 3),
        );
        let _ = writeln!(md, "{line}\n");
        c.summary.push(line);
    }
    for f in &figs {
        c.add_figure(&mut md, &f.stem, &f.caption);
    }
    let (bound_header, rms_header) = (
        format!("{sym} bound (″), {}", out.model.name()),
        format!("MC {sym} RMS (″)"),
    );
    let mut t = Table::new([
        "Profile",
        "T (s)",
        bound_header.as_str(),
        "Yardstick (″)",
        "Bound / yardstick",
        "Within limits",
        rms_header.as_str(),
        "MC runs",
        "MC 95 % interval (″)",
        "NEES (interval)",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    for r in &out.references {
        let mc = out.monte_carlo.iter().find(|f| f.name == r.name);
        t.push_row([
            r.name.clone(),
            format_sig(r.duration_s, 4),
            arcsec(r.target_bound),
            arcsec(r.yardstick_target_bound),
            format_sig(r.target_bound / r.yardstick_target_bound, 3),
            if r.within_limits {
                "yes".into()
            } else {
                "no".into()
            },
            mc.map_or("—".into(), |f| arcsec(f.check.target_rms)),
            mc.map_or("—".into(), |f| f.check.runs.to_string()),
            mc.map_or("—".into(), |f| {
                format!(
                    "{} – {} ({})",
                    arcsec(f.check.rms_interval.0),
                    arcsec(f.check.rms_interval.1),
                    if f.check.agrees { "agrees" } else { "outside" }
                )
            }),
            mc.map_or("—".into(), |f| {
                format!(
                    "{} ({} – {})",
                    format_sig(f.check.nees_mean, 4),
                    format_sig(f.check.nees_interval.0, 4),
                    format_sig(f.check.nees_interval.1, 4)
                )
            }),
        ])?;
    }
    md.push_str("## Bounds, yardsticks and the Monte Carlo\n\n");
    md.push_str(&t.to_markdown());
    let _ = write!(
        md,
        "\nThe yardstick is the {sym} bound of the same profile with the 12 gyro coefficients known exactly (only the states with dynamics estimated). Monte Carlo: each run draws the filter's prior mean from N(truth, P0) and fresh noise; the interval is where the RMS of that many runs falls with 95 % probability if the bound is the true spread.\n\n"
    );
    for f in &out.monte_carlo {
        let k = &f.check;
        let nees_in = (k.nees_interval.0..=k.nees_interval.1).contains(&k.nees_mean);
        let _ = writeln!(
            md,
            "- Monte Carlo of {}: {sym} RMS {}″ {} its bound's 95 % interval; mean NEES {} {} its interval {} – {}{}",
            f.name,
            arcsec(k.target_rms),
            if k.agrees { "inside" } else { "outside" },
            format_sig(k.nees_mean, 4),
            if nees_in { "inside" } else { "outside" },
            format_sig(k.nees_interval.0, 4),
            format_sig(k.nees_interval.1, 4),
            match (
                k.nees_mean > k.nees_interval.1,
                k.agrees,
                out.consistency.is_empty()
            ) {
                (false, _, _) => ".",
                (true, true, false) =>
                    " — the EKF's own covariance is too small (over-confident) on this profile, although its error matches the bound (the consistency study below finds why).",
                (true, true, true) =>
                    " — the EKF's own covariance is too small (over-confident) on this profile, although its error matches the bound.",
                (true, false, false) =>
                    " — the EKF is over-confident on this profile and its error exceeds the bound's interval (the consistency study below finds why).",
                (true, false, true) =>
                    " — the EKF is over-confident on this profile and its error exceeds the bound's interval.",
            }
        );
        if let Some(cv) = &f.caveat {
            let _ = writeln!(md, "  Caveat: {cv}.");
        }
    }
    if let Some(t) = &out.monte_carlo_tally {
        let repeats = if t.repeats.is_empty() {
            String::new()
        } else {
            format!(
                " ({} repeat{} an earlier profile and count once: {})",
                t.repeats.len(),
                if t.repeats.len() == 1 { "s" } else { "" },
                t.repeats
                    .iter()
                    .map(|(a, b)| format!("{a} is {b}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        let line = format!(
            "Taken together: {} of {} distinct flights{repeats} have their RMS outside the 95 % interval{}; chance alone puts {} outside on average, and at least {} with probability {} if every bound is the true spread and the flights were independent (they share the Monte Carlo seed, so their misses are correlated and this probability is a guide, not a test), so {}.",
            t.outside.len(),
            t.flights,
            if t.outside.is_empty() {
                String::new()
            } else {
                format!(" ({})", t.outside.join(", "))
            },
            format_sig(t.expected_outside, 2),
            t.outside.len(),
            format_sig(t.p_at_least, 2),
            if t.p_at_least >= 0.05 {
                "the misses are within what 95 % intervals give by chance"
            } else {
                "the misses are more than chance gives: some bound does not describe its flight"
            }
        );
        let _ = writeln!(md, "\n{line}");
        c.summary.push(line);
    }
    for w in &out.warnings {
        let _ = writeln!(md, "\n**Warning:** {w}.");
    }
    if let Some(line) = optimum_against_families(&out) {
        let _ = writeln!(md, "\n{line}\n");
        c.summary.push(line);
    }
    if let Some(line) = reference_optimum_line(&out) {
        let _ = writeln!(md, "{line}\n");
        c.summary.push(line);
    }
    c.tables
        .push(("Optimal profile against the references".into(), t));
    if !out.consistency.is_empty() {
        let (text, table) = consistency_section(&out)?;
        md.push_str(&text);
        c.tables
            .push(("EKF consistency study of the optimum".into(), table));
    }
    // The starts are scored by the objective minimised (a bound by default).
    let (start_header, end_header) = if crate::cmd::design::is_bound(d.objective) {
        ("Start bound (″)".to_owned(), "End bound (″)".to_owned())
    } else {
        (
            format!("Start {}", d.objective.name()),
            format!("End {}", d.objective.name()),
        )
    };
    let objective_cell = |internal: f64| {
        if crate::cmd::design::is_bound(d.objective) {
            arcsec(internal)
        } else {
            format_sig(d.objective.spec().sign * internal, 4)
        }
    };
    let mut st = Table::new([
        "Start",
        start_header.as_str(),
        end_header.as_str(),
        "Iterations",
        "Evaluations",
        "Gradients",
        "Projected gradient",
    ]);
    for s in &d.starts {
        let o = &s.outcome;
        st.push_row([
            s.source.clone(),
            objective_cell(s.start_value),
            objective_cell(o.value),
            o.iterations.to_string(),
            o.evaluations.to_string(),
            o.gradients.to_string(),
            format!(
                "{:.1e}{}",
                o.projected_gradient,
                if o.converged { "" } else { " (limit)" }
            ),
        ])?;
    }
    md.push_str("## Optimiser starts\n\n");
    md.push_str(&st.to_markdown());
    for k in &d.skipped_starts {
        let _ = writeln!(md, "\n- Start {} set aside: {}", k.source, k.reason);
    }
    let knots: Vec<String> = d
        .knots
        .iter()
        .map(|v| format_sig(v / DEG_PER_S, 3))
        .collect();
    let _ = writeln!(md, "\nOptimal knot rates (°/s): {}\n", knots.join(" "));
    c.assumptions.push(Assumption {
        what: "Design limits".into(),
        value: format!(
            "|ω| ≤ {} °/s, |dω/dt| ≤ {} °/s², T = {} s",
            format_sig(def.limits.max_rate / DEG_PER_S, 4),
            format_sig(def.limits.max_acceleration / DEG, 4),
            format_sig(def.grid.duration_s, 4)
        ),
        source: if of_paper {
            "chosen (1.5 °/s: scheme II's peak; the acceleration a chosen servo limit)".into()
        } else {
            format!("analyses/{stem}.toml")
        },
    });
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}

fn nees_text(k: &alignlab_design::MonteCarloCheck) -> String {
    format!(
        "{} ({} – {})",
        format_sig(k.nees_mean, 4),
        format_sig(k.nees_interval.0, 4),
        format_sig(k.nees_interval.1, 4)
    )
}

fn nees_inside(k: &alignlab_design::MonteCarloCheck) -> bool {
    (k.nees_interval.0..=k.nees_interval.1).contains(&k.nees_mean)
}

/// The consistency study of the optimum: the table and what its numbers say, each
/// explanation read off its own flight (nothing here is fixed in advance).
fn consistency_section(out: &DesignOutput) -> anyhow::Result<(String, Table)> {
    let flights: &[StudyFlight] = &out.consistency;
    let sym = out.quantity.symbol();
    let h = [
        format!("{sym} bound (″)"),
        format!("{sym} RMS (″)"),
        format!("{sym} mean error (″)"),
        format!("Filter {sym} σ (″)"),
    ];
    let mut t = Table::new([
        "Flight of the optimum",
        "Runs",
        h[0].as_str(),
        h[1].as_str(),
        h[2].as_str(),
        h[3].as_str(),
        "NEES (interval)",
        "States with e²/P above its interval",
    ])
    .with_align(&[
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Left,
    ]);
    for f in flights {
        let k = &f.check;
        t.push_row([
            f.case.clone(),
            k.runs.to_string(),
            arcsec(k.target_bound),
            format!(
                "{} ({})",
                arcsec(k.target_rms),
                if k.agrees { "agrees" } else { "outside" }
            ),
            arcsec(k.target_mean),
            k.target_filter_sigma.map_or("—".into(), arcsec),
            nees_text(k),
            states_above(k),
        ])?;
    }
    let mut md = String::from("## The EKF's consistency on the optimum\n\n");
    let first = &flights[0].check;
    let _ = writeln!(
        md,
        "Flown as verified, the optimum's mean NEES is {}, {} its 95 % interval, while its {sym} RMS {} the bound. To find out why, the optimum is flown again with one thing changed at a time (the filter itself is never changed); the states listed are those whose own normalised error e²/P at T (mean over the runs; 1 for a consistent filter, 95 % interval {} – {} for {} runs) lies above its interval.\n",
        nees_text(first),
        if nees_inside(first) {
            "inside"
        } else {
            "outside"
        },
        if first.agrees {
            "agrees with"
        } else {
            "does not agree with"
        },
        format_sig(first.state_nees_interval.0, 3),
        format_sig(first.state_nees_interval.1, 3),
        first.runs,
    );
    md.push_str(&t.to_markdown());
    md.push('\n');
    for f in &flights[1..] {
        let k = &f.check;
        // The excess over the interval's centre (the number of states), against the
        // verification flight's: a change that leaves most of it explains little.
        let excess = |c: &alignlab_design::MonteCarloCheck| {
            c.nees_mean - 0.5 * (c.nees_interval.0 + c.nees_interval.1)
        };
        let verdict = if nees_inside(k) {
            "inside its interval: this explanation accounts for the excess"
        } else if excess(k) < 0.5 * excess(first) {
            "still outside its interval, though the excess is less than half: this explanation accounts for part of it"
        } else {
            "still outside its interval with most of the excess: this explanation does not account for it"
        };
        let _ = writeln!(
            md,
            "- **{}** (tests {}): NEES {}, {verdict}; states above their interval: {}.",
            f.case,
            f.tests,
            nees_text(k),
            states_above(k),
        );
    }
    let phi_y = |k: &alignlab_design::MonteCarloCheck| {
        k.state_nees
            .iter()
            .find(|s| s.state == "phi_y")
            .map_or("—".into(), |s| format_sig(s.mean, 3))
    };
    let fixes: Vec<&str> = flights[1..]
        .iter()
        .filter(|f| nees_inside(&f.check))
        .map(|f| f.case.as_str())
        .collect();
    let _ = writeln!(
        md,
        "\nIn the verification flight the states above their interval are: {} (φy's own e²/P: {}, interval {} – {}). {}\n",
        states_above(first),
        phi_y(first),
        format_sig(first.state_nees_interval.0, 3),
        format_sig(first.state_nees_interval.1, 3),
        if nees_inside(first) {
            "The filter is consistent on the optimum as flown.".to_owned()
        } else if fixes.is_empty() {
            "None of the changes brings the NEES into its interval.".to_owned()
        } else {
            format!(
                "The NEES returns into its interval with: {}.",
                fixes.join("; ")
            )
        }
    );
    let stepped = flights[1..]
        .iter()
        .find(|f| f.truth_substeps != flights[0].truth_substeps);
    if let Some(st) = stepped.filter(|st| nees_inside(&st.check) && !nees_inside(first)) {
        let filter_steps = out.scenario.definition.settings.substeps;
        let others: Vec<String> = out
            .monte_carlo
            .iter()
            .skip(1)
            .filter(|f| nees_inside(&f.check))
            .map(|f| f.name.clone())
            .collect();
        let _ = writeln!(
            md,
            "So the excess is the filter's discretisation error, not its linearisation nor Monte Carlo noise: the filter, like the bound, integrates the misalignments with {filter_steps} RK4 step(s) per sample (`sweep.filter.filter_substeps`), the truth with {}. The optimum's acceleration is piecewise constant and jumps at its knots (by up to 2 α_max between the limits), inside integration steps, where one RK4 step is least accurate; the model error this leaves makes the EKF over-confident ({}; {sym} mean error {}″ as verified, {}″ with the truth stepped as the filter). The bound is computed with the filter's own step and cannot see this error.{} Integrating the design objective with more steps per sample, or placing the knots on the sample times, would remove it; both change the objective, so they are left as knobs of the analysis file and the filter is not changed.\n",
            flights[0].truth_substeps,
            if states_above(first) == "none" {
                "no single state's e²/P is above its interval: the excess lies in the correlations between states".to_owned()
            } else {
                format!("most in {}", states_above(first))
            },
            arcsec(first.target_mean),
            arcsec(st.check.target_mean),
            if others.is_empty() {
                String::new()
            } else {
                format!(
                    " The references flown the same way ({}) have their NEES inside its interval.",
                    others.join(", ")
                )
            },
        );
    }
    Ok((md, t))
}

/// The optimum against the best family member (the best by the bound), by the bound and, when
/// both were flown, by the Monte Carlo: read off the numbers, a loss is stated as one.
fn optimum_against_families(out: &DesignOutput) -> Option<String> {
    let sym = out.quantity.symbol();
    let opt = out.references.first()?;
    let fam = out
        .references
        .iter()
        .filter(|r| r.name.starts_with("best "))
        .min_by(|a, b| a.target_bound.total_cmp(&b.target_bound))?;
    let by_bound = format!(
        "By the bound the optimum ({}″) {} the best family member, {} ({}″; ratio {}).",
        arcsec(opt.target_bound),
        if opt.target_bound <= fam.target_bound {
            "is at least as good as"
        } else {
            "is WORSE than"
        },
        fam.name,
        arcsec(fam.target_bound),
        format_sig(fam.target_bound / opt.target_bound, 4),
    );
    let flown = |name: &str| out.monte_carlo.iter().find(|f| f.name == name);
    let by_mc = match (flown(&opt.name), flown(&fam.name)) {
        (Some(o), Some(f)) => {
            let (ro, rf) = (o.check.target_rms, f.check.target_rms);
            // The RMS of n runs scatters by about 1/√(2n) of itself.
            let se =
                |k: &alignlab_design::MonteCarloCheck| k.target_rms / (2.0 * k.runs as f64).sqrt();
            let z = (rf - ro) / se(&o.check).hypot(se(&f.check));
            format!(
                " Flown the same way ({} and {} runs), the optimum's {sym} RMS is {}″ against {}″: {} (difference {} standard errors of the two RMS).",
                o.check.runs,
                f.check.runs,
                arcsec(ro),
                arcsec(rf),
                if z >= 2.0 {
                    "the optimum is better, beyond the Monte Carlo scatter"
                } else if z > -2.0 {
                    "equal within the Monte Carlo scatter"
                } else {
                    "the optimum is WORSE, beyond the Monte Carlo scatter"
                },
                format_sig(z, 3),
            )
        }
        _ => String::new(),
    };
    Some(format!("{by_bound}{by_mc}"))
}

/// Another model's optimum scored under this design's model and target, beside the optimum.
fn reference_optimum_line(out: &DesignOutput) -> Option<String> {
    let r = out.design.reference_optimum.as_ref()?;
    let name = crate::cmd::design::reference_optimum_name(r.model);
    let flown = out
        .monte_carlo
        .iter()
        .find(|f| f.name == name)
        .map_or(String::new(), |f| {
            format!(
                "; flown in the Monte Carlo its {} RMS is {}″",
                out.quantity.symbol(),
                arcsec(f.check.target_rms)
            )
        });
    Some(format!(
        "The optimum designed for φy under the {} model (its own φy bound {}″) scores {}″ on the {} under the {} model, {} × the optimum's {}″{flown}.",
        r.model.name(),
        arcsec(r.own_bound),
        arcsec(r.target_bound),
        out.quantity.label(),
        out.model.name(),
        format_sig(r.target_bound / out.optimal_target_bound, 3),
        arcsec(out.optimal_target_bound),
    ))
}
