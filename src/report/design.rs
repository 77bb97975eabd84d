//! The report page of a design analysis: the optimal ω(t) and A(t) against schemes I, II and
//! the best member of each family, φy σ(t) of each, and the table of bound, yardstick,
//! Monte Carlo RMS and NEES.

use super::{Assumption, Contribution};
use crate::cmd::design::{DesignOutput, run};
use alignlab_design::Shape;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_H, DEG_PER_S};
use alignlab_report::{Align, Figure, LineChart, LineStyle, Panel, Series, Table, format_sig};
use alignlab_scenario::DesignScenario;
use std::fmt::Write as _;
use std::path::Path;

fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

fn figure(
    out: &DesignOutput,
    dir: &Path,
    stem: &str,
) -> anyhow::Result<Vec<crate::cmd::WrittenFigure>> {
    let mut rate = Panel::new("t (s)", "ω (°/s)").with_title("commanded rate ω(t)");
    let mut azimuth = Panel::new("t (s)", "A (°)").with_title("azimuth A(t)");
    let mut bound = Panel::new("t (s)", "φy bound (″)")
        .with_title("φy bound σ(t) from the samples up to t")
        .log_y();
    for (i, r) in out.references.iter().enumerate() {
        let n = 600;
        let ts: Vec<f64> = (0..=n)
            .map(|k| r.duration_s * f64::from(k) / f64::from(n))
            .collect();
        let label = format!("{} ({}″)", r.name, arcsec(r.phi_y_bound));
        let style = if i == 0 {
            LineStyle::Solid
        } else {
            LineStyle::Dashed
        };
        rate = rate.with_series(
            Series::new(
                &label,
                ts.iter()
                    .map(|&t| (t, r.profile.rate(t) / DEG_PER_S))
                    .collect(),
            )
            .with_style(style),
        );
        azimuth = azimuth.with_series(
            Series::new(
                &label,
                ts.iter()
                    .map(|&t| (t, r.profile.azimuth(t) / DEG))
                    .collect(),
            )
            .with_style(style),
        );
        bound = bound.with_series(
            Series::new(
                &label,
                r.curve.iter().map(|(t, b)| (*t, b / ARCSEC)).collect(),
            )
            .with_style(style),
        );
    }
    crate::cmd::render_figures(
        vec![(
            format!("{stem}-profiles"),
            "The optimal profile (solid) beside schemes I, II and the best member of each family (dashed): ω(t), A(t) and the φy bound (1σ, log scale) from the samples up to t; the legend gives the final bound.".into(),
            Figure::line("Optimal rotation profile", LineChart::grid(vec![rate, azimuth, bound], 3))
                .with_size(1800, 600),
        )],
        dir,
    )
}

pub fn write(stem: &str, scenario: &DesignScenario, dir: &Path) -> anyhow::Result<Contribution> {
    let out = run(scenario)?;
    super::write_json(dir, stem, &out)?;
    let figs = figure(&out, dir, stem)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(scenario.title.clone(), page.clone());
    let def = &scenario.definition;
    let d = &out.design;
    let mut md = format!("# {}\n\n", scenario.title);
    if let Some(desc) = &scenario.description {
        let _ = writeln!(md, "{desc}\n");
    }
    let settings = format!(
        "Free-form ω(t): {} knots over T = {} s, piecewise-linear rate (piecewise-constant acceleration); limits |ω| ≤ {} °/s, |dω/dt| ≤ {} °/s²{}{}. Objective: the Cramér-Rao bound (1σ) of φy at T for the estimated states, white measurement noise {} °/h, samples every {} s, latitude {}°. Exact gradient by an adjoint of the RK4 sensitivity integration; spectral projected gradient from {} starts (schemes I and II, the best member of each family, {} random feasible designs).",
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
        format_sig(def.settings.noise_sigma / DEG_PER_H, 4),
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
        "Optimal φy bound {}″ at T = {} s (yardstick {}″: bound/yardstick = {}); best family member {}; the optimum is {shape}. Limits checked exactly on the optimum: {}.",
        arcsec(out.optimal_phi_y_bound),
        format_sig(def.grid.duration_s, 4),
        arcsec(out.yardstick_phi_y_bound),
        format_sig(out.optimal_phi_y_bound / out.yardstick_phi_y_bound, 3),
        out.best_family_phi_y_bound.map_or("—".into(), |b| format!(
            "{}″ (best family / optimal = {})",
            arcsec(b),
            format_sig(b / out.optimal_phi_y_bound, 3)
        )),
        if d.violations.is_empty() {
            "all met".to_owned()
        } else {
            format!("violated {:?}", d.violations)
        },
    );
    let _ = writeln!(md, "{headline}\n");
    c.summary.push(headline);
    for f in &figs {
        c.add_figure(&mut md, &f.stem, &f.caption);
    }
    let mut t = Table::new([
        "Profile",
        "T (s)",
        "φy bound (″)",
        "Yardstick (″)",
        "Bound / yardstick",
        "Within limits",
        "MC φy RMS (″)",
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
    ]);
    for r in &out.references {
        let mc = out.monte_carlo.iter().find(|f| f.name == r.name);
        t.push_row([
            r.name.clone(),
            format_sig(r.duration_s, 4),
            arcsec(r.phi_y_bound),
            arcsec(r.yardstick_phi_y_bound),
            format_sig(r.phi_y_bound / r.yardstick_phi_y_bound, 3),
            if r.within_limits {
                "yes".into()
            } else {
                "no".into()
            },
            mc.map_or("—".into(), |f| arcsec(f.check.phi_y_rms)),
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
    md.push_str("\nThe yardstick is the φy bound of the same profile with the 12 gyro coefficients known exactly (only the states with dynamics estimated). Monte Carlo: each run draws the filter's prior mean from N(truth, P0) and fresh noise; the interval is where the RMS of that many runs falls with 95 % probability if the bound is the true spread.\n\n");
    for f in &out.monte_carlo {
        let k = &f.check;
        let nees_in = (k.nees_interval.0..=k.nees_interval.1).contains(&k.nees_mean);
        let _ = writeln!(
            md,
            "- Monte Carlo of {}: φy RMS {}″ {} its bound's 95 % interval; mean NEES {} {} its interval {} – {}{}",
            f.name,
            arcsec(k.phi_y_rms),
            if k.agrees { "inside" } else { "outside" },
            format_sig(k.nees_mean, 4),
            if nees_in { "inside" } else { "outside" },
            format_sig(k.nees_interval.0, 4),
            format_sig(k.nees_interval.1, 4),
            if k.nees_mean > k.nees_interval.1 {
                " — the EKF's own covariance is too small (over-confident) on this profile, although its φy error matches the bound."
            } else {
                "."
            }
        );
    }
    if let (Some(opt), Some(fam)) = (
        out.monte_carlo.iter().find(|f| f.name == "optimal"),
        out.monte_carlo.iter().find(|f| f.name.starts_with("best ")),
    ) {
        let _ = writeln!(
            md,
            "\nFlown the same way, the optimum's φy RMS ({}″) {} that of the best family member, {} ({}″).\n",
            arcsec(opt.check.phi_y_rms),
            if opt.check.phi_y_rms < fam.check.phi_y_rms {
                "beats"
            } else {
                "does not beat"
            },
            fam.name,
            arcsec(fam.check.phi_y_rms),
        );
    }
    c.tables
        .push(("Optimal profile against the references".into(), t));
    let mut st = Table::new([
        "Start",
        "Start bound (″)",
        "End bound (″)",
        "Iterations",
        "Evaluations",
        "Gradients",
        "Projected gradient",
    ]);
    for s in &d.starts {
        let o = &s.outcome;
        st.push_row([
            s.source.clone(),
            arcsec(s.start_value),
            arcsec(o.value),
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
        source: "chosen (1.5 °/s: scheme II's peak; the acceleration a chosen servo limit)".into(),
    });
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}
