//! `alignlab design`: the free-form optimal rotation profile under the turntable's limits,
//! against schemes I and II and the best member of each family, verified in the EKF.

use crate::cli::FigureArgs;
use crate::load::BadInput;
use alignlab_design::{DesignResult, MonteCarloCheck, fly, run_design};
use alignlab_model::RotationProfile;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_S};
use alignlab_report::format_sig;
use alignlab_scenario::{Analysis, DesignScenario};
use anyhow::Context as _;
use serde::Serialize;
use std::fmt::Write as _;

/// A reference profile scored under the design's settings.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Reference {
    /// Name (`scheme_i`, `scheme_ii`, `best family (ramp)`, …).
    pub name: String,
    /// The profile.
    pub profile: RotationProfile,
    /// How long it is flown, s (its own alignment time).
    pub duration_s: f64,
    /// φy bound at that time, rad.
    pub phi_y_bound: f64,
    /// The yardstick (coefficients known), rad.
    pub yardstick_phi_y_bound: f64,
    /// Whether it respects the design's limits over its duration.
    pub within_limits: bool,
    /// φy bound σ(t) every 5 samples: (t s, rad).
    pub curve: Vec<(f64, f64)>,
}

/// The Monte Carlo of one profile.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Flight {
    /// The profile's name.
    pub name: String,
    /// The result.
    pub check: MonteCarloCheck,
}

/// The JSON document of `alignlab design --json` (SI units).
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct DesignOutput {
    /// Always "design".
    pub analysis: &'static str,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units).
    pub scenario: DesignScenario,
    /// The optimum's φy bound at T, rad.
    pub optimal_phi_y_bound: f64,
    /// The best family member's φy bound (at its own alignment time), rad.
    pub best_family_phi_y_bound: Option<f64>,
    /// The optimum's yardstick (gyro coefficients known exactly), rad.
    pub yardstick_phi_y_bound: f64,
    /// The optimal knot times, s.
    pub knot_times_s: Vec<f64>,
    /// The optimal knot rates, rad/s.
    pub knots: Vec<f64>,
    /// The whole design result: every start with the optimiser's trace, the families.
    pub design: DesignResult,
    /// The optimum and the references, with their bound-versus-time curves.
    pub references: Vec<Reference>,
    /// The Monte Carlo of the optimum, the best family member and scheme II (if requested).
    pub monte_carlo: Vec<Flight>,
    /// Elapsed time of the design (optimisation) alone, s (text output only: the JSON and
    /// the report stay reproducible).
    #[serde(skip)]
    pub design_seconds: f64,
}

fn curve(
    s: &DesignScenario,
    profile: &RotationProfile,
    end_s: f64,
) -> anyhow::Result<Vec<(f64, f64)>> {
    let obj = alignlab_design::DesignObjective::new(
        s.definition.grid,
        &s.definition.settings,
        s.definition.objective,
    )?;
    let mut ws = alignlab_sweep::Workspace::default();
    Ok(obj
        .evaluator()
        .bound_curve(&mut ws, profile, end_s, 5)?
        .iter()
        .map(|p| (p.t_s, p.phi_y_bound))
        .collect())
}

/// Run the design and its verification.
///
/// # Errors
/// Design or filter errors.
pub fn run(s: &DesignScenario) -> anyhow::Result<DesignOutput> {
    let def = &s.definition;
    let start = std::time::Instant::now();
    let result = run_design(def).map_err(|e| BadInput(format!("design: {e}")))?;
    let design_seconds = start.elapsed().as_secs_f64();
    let t = def.grid.duration_s;
    let obj = alignlab_design::DesignObjective::new(def.grid, &def.settings, def.objective)?;
    let constraints = def.constraints();
    let mut references = vec![Reference {
        name: "optimal".into(),
        profile: result.profile.clone(),
        duration_s: t,
        phi_y_bound: result.optimal_phi_y_bound,
        yardstick_phi_y_bound: result.yardstick_phi_y_bound,
        within_limits: result.violations.is_empty(),
        curve: curve(s, &result.profile, t)?,
    }];
    // Schemes I and II over their own revolution (360 s), the best of each family over its
    // own alignment time.
    let mut own: Vec<(String, RotationProfile, f64)> = vec![
        ("scheme I".into(), RotationProfile::scheme_i(), 360.0),
        ("scheme II".into(), RotationProfile::scheme_ii(), 360.0),
    ];
    for f in &result.families {
        own.push((
            format!("best {}", f.family),
            f.profile.clone(),
            f.alignment_time_s,
        ));
    }
    for (name, profile, end) in own {
        let o = obj.evaluator();
        let mut ws = alignlab_sweep::Workspace::default();
        let b = o
            .evaluate(&mut ws, &profile, end)?
            .phi_y_bound
            .context("bound")?;
        let a = alignlab_sweep::assess_profile(
            profile.clone(),
            alignlab_sweep::AlignmentEnd::Fixed { duration_s: end },
            &constraints,
        );
        references.push(Reference {
            yardstick_phi_y_bound: yardstick_at(s, &profile, end)?,
            name,
            curve: curve(s, &profile, end)?,
            within_limits: a.feasible(),
            profile,
            duration_s: end,
            phi_y_bound: b,
        });
    }
    let mut monte_carlo = Vec::new();
    if let Some(cfg) = &def.monte_carlo {
        let best_family = references
            .iter()
            .filter(|r| r.name.starts_with("best "))
            .min_by(|a, b| a.phi_y_bound.total_cmp(&b.phi_y_bound));
        let flights: Vec<&Reference> = std::iter::once(&references[0])
            .chain(best_family)
            .chain(references.iter().filter(|r| r.name == "scheme II"))
            .collect();
        for r in flights {
            let check = fly(&def.settings, &r.profile, r.duration_s, r.phi_y_bound, cfg)
                .map_err(|e| BadInput(format!("design: Monte Carlo of {}: {e}", r.name)))?;
            monte_carlo.push(Flight {
                name: r.name.clone(),
                check,
            });
        }
    }
    Ok(DesignOutput {
        analysis: "design",
        title: s.title.clone(),
        scenario: s.clone(),
        optimal_phi_y_bound: result.optimal_phi_y_bound,
        best_family_phi_y_bound: result.best_family_phi_y_bound,
        yardstick_phi_y_bound: result.yardstick_phi_y_bound,
        knot_times_s: result.knot_times_s.clone(),
        knots: result.knots.clone(),
        design: result,
        references,
        monte_carlo,
        design_seconds,
    })
}

/// The yardstick of `profile` over `end_s`.
fn yardstick_at(s: &DesignScenario, profile: &RotationProfile, end_s: f64) -> anyhow::Result<f64> {
    let grid = alignlab_design::KnotGrid::new(s.definition.grid.knots, end_s)?;
    let obj = alignlab_design::DesignObjective::new(
        grid,
        &s.definition.settings,
        s.definition.objective,
    )?;
    Ok(obj.yardstick(profile)?)
}

/// `x` rad in ″, four significant digits.
fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

/// The plain-text summary.
#[must_use]
pub fn text(out: &DesignOutput) -> String {
    let d = &out.design;
    let def = &out.scenario.definition;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{}\nN = {} knots over T = {} s; |ω| ≤ {} °/s, |dω/dt| ≤ {} °/s²{}{}",
        out.title,
        def.grid.knots,
        def.grid.duration_s,
        format_sig(def.limits.max_rate / DEG_PER_S, 4),
        format_sig(def.limits.max_acceleration / DEG, 4),
        def.limits.max_azimuth.map_or(String::new(), |a| format!(
            ", |A| ≤ {}°",
            format_sig(a / DEG, 4)
        )),
        if def.limits.ends_at_rest {
            ", ends at rest"
        } else {
            ""
        },
    );
    let _ = writeln!(
        s,
        "optimal φy bound {}″ (yardstick {}″, ratio {}); shape: {:?}; limits {}",
        arcsec(out.optimal_phi_y_bound),
        arcsec(out.yardstick_phi_y_bound),
        format_sig(out.optimal_phi_y_bound / out.yardstick_phi_y_bound, 3),
        d.shape,
        if d.violations.is_empty() {
            "all met".to_owned()
        } else {
            format!("VIOLATED: {:?}", d.violations)
        }
    );
    if let Some(b) = out.best_family_phi_y_bound {
        let _ = writeln!(
            s,
            "best family member {}″ (best family / optimal = {})",
            arcsec(b),
            format_sig(b / out.optimal_phi_y_bound, 3)
        );
    }
    let _ = writeln!(
        s,
        "\nprofile               T (s)   bound (″)  yardstick (″)  within limits"
    );
    for r in &out.references {
        let _ = writeln!(
            s,
            "{:<20} {:>7} {:>11} {:>14}  {}",
            r.name,
            format_sig(r.duration_s, 4),
            arcsec(r.phi_y_bound),
            arcsec(r.yardstick_phi_y_bound),
            if r.within_limits { "yes" } else { "no" }
        );
    }
    let _ = writeln!(
        s,
        "\nstart               start (″)  end (″)  iterations  evaluations  gradients  projected gradient"
    );
    for st in &d.starts {
        let o = &st.outcome;
        let _ = writeln!(
            s,
            "{:<18} {:>10} {:>8} {:>11} {:>12} {:>10}  {:.1e}{}",
            st.source,
            arcsec(st.start_value),
            arcsec(o.value),
            o.iterations,
            o.evaluations,
            o.gradients,
            o.projected_gradient,
            if o.converged {
                ""
            } else {
                " (iteration limit)"
            }
        );
    }
    for f in &out.monte_carlo {
        let c = &f.check;
        let _ = writeln!(
            s,
            "Monte Carlo {} ({} runs): φy RMS {}″ against bound {}″ (95 % interval {}″ to {}″: {}), NEES {} (interval {} to {})",
            f.name,
            c.runs,
            arcsec(c.phi_y_rms),
            arcsec(c.phi_y_bound),
            arcsec(c.rms_interval.0),
            arcsec(c.rms_interval.1),
            if c.agrees { "agrees" } else { "DISAGREES" },
            format_sig(c.nees_mean, 4),
            format_sig(c.nees_interval.0, 4),
            format_sig(c.nees_interval.1, 4),
        );
    }
    let knots: Vec<String> = d
        .knots
        .iter()
        .map(|v| format_sig(v / DEG_PER_S, 3))
        .collect();
    let _ = writeln!(s, "\noptimal knot rates (°/s): {}", knots.join(" "));
    let _ = writeln!(s, "design time {:.2} s", out.design_seconds);
    s
}

/// `alignlab design FILE [--json] [--set K=V]…`
pub fn main(args: &FigureArgs, limits: crate::work::Limits) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let analysis = crate::load::analysis(file, &args.analysis.set)?;
    crate::work::check(&analysis, None, limits).with_context(|| file.display().to_string())?;
    let Analysis::Design(scenario) = analysis else {
        return Err(super::wrong_kind(file, "design", analysis.kind()));
    };
    if args.out.is_some() || args.analysis.csv.is_some() {
        return Err(BadInput(
            "design: --out and --csv are not available for designs yet; use --json (the report \
             page shows the figures)"
                .into(),
        )
        .into());
    }
    let out = run(&scenario)?;
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text(&out))
    }
}
