//! `alignlab design`: the free-form optimal rotation profile under the turntable's limits,
//! against schemes I and II and the best member of each family, verified in the EKF.

use crate::csv::{Cell, Csv};
use crate::load::BadInput;
use alignlab_design::{
    DesignError, DesignObserver, DesignResult, MonteCarloCheck, TracePoint, VerifyConfig,
    continue_from, fly, run_design_observed,
};
use alignlab_model::RotationProfile;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_S};
use alignlab_report::{Figure, LineChart, LineStyle, Panel, Rgb, Series, format_g, format_sig};
use alignlab_scenario::DesignScenario;
use alignlab_sweep::ObjectiveKind;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

/// The name of the white-noise optimum among the references of a design under a driving
/// noise.
pub const WHITE_OPTIMUM: &str = "white-noise optimum";

/// A reference profile scored under the design's settings.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Reference {
    /// Name (`scheme_i`, `scheme_ii`, `best family (ramp)`, …).
    pub name: String,
    /// The profile.
    pub profile: RotationProfile,
    /// How long it is flown, s (its own alignment time).
    pub duration_s: f64,
    /// The bound of the design's target at that time, rad.
    pub target_bound: f64,
    /// The yardstick (coefficients known), rad.
    pub yardstick_target_bound: f64,
    /// Whether it respects the design's limits over its duration.
    pub within_limits: bool,
    /// The target's bound σ(t) every 5 samples: (t s, rad).
    pub curve: Vec<(f64, f64)>,
}

/// The Monte Carlo of one profile.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct Flight {
    /// The profile's name.
    pub name: String,
    /// The result.
    pub check: MonteCarloCheck,
    /// What the run count leaves open, when it is below the count the comparison needs to
    /// be conclusive (None: enough runs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub caveat: Option<String>,
}

/// The Monte Carlo flights taken together: how many fall outside their 95 % intervals,
/// against what chance alone gives when every bound is the true spread.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct FlightTally {
    /// Distinct profiles flown (a reference flown twice under two names, e.g. a family's best
    /// member that is scheme I, counts once: its runs are the same).
    pub flights: usize,
    /// The names that repeat an earlier flight's profile, with the name they repeat.
    pub repeats: Vec<(String, String)>,
    /// Distinct flights whose RMS lies outside its 95 % interval, by name.
    pub outside: Vec<String>,
    /// The number chance gives on average: 5 % of the flights.
    pub expected_outside: f64,
    /// P(at least that many outside) for independent flights at 95 % each (binomial).
    pub p_at_least: f64,
}

/// The binomial tail P(X ≥ k), X ~ B(n, p).
fn binomial_tail(n: usize, k: usize, p: f64) -> f64 {
    // Σ_{j<k} C(n, j) pⁿ… summed by the recurrence of the terms; 1 − that.
    let mut term = (1.0 - p).powi(i32::try_from(n).unwrap_or(i32::MAX));
    let mut below = 0.0;
    for j in 0..k.min(n + 1) {
        below += term;
        term *= (n - j) as f64 / (j + 1) as f64 * p / (1.0 - p);
    }
    (1.0 - below).clamp(0.0, 1.0)
}

fn tally(references: &[Reference], flights: &[Flight]) -> Option<FlightTally> {
    if flights.is_empty() {
        return None;
    }
    let mut distinct: Vec<(&Flight, &Reference)> = Vec::new();
    let mut repeats = Vec::new();
    for f in flights {
        let r = references.iter().find(|r| r.name == f.name)?;
        if let Some((first, _)) = distinct
            .iter()
            .find(|(_, d)| d.profile == r.profile && d.duration_s == r.duration_s)
        {
            repeats.push((f.name.clone(), first.name.clone()));
        } else {
            distinct.push((f, r));
        }
    }
    let outside: Vec<String> = distinct
        .iter()
        .filter(|(f, _)| !f.check.agrees)
        .map(|(f, _)| f.name.clone())
        .collect();
    let n = distinct.len();
    Some(FlightTally {
        flights: n,
        repeats,
        expected_outside: 0.05 * n as f64,
        p_at_least: binomial_tail(n, outside.len(), 0.05),
        outside,
    })
}

/// One flight of the optimum in the EKF consistency study: the verification flight with
/// one thing changed.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct StudyFlight {
    /// What was changed (`as verified`, `2000 runs`, `prior σ × 0.1`, `truth stepped as the
    /// filter`).
    pub case: String,
    /// The explanation of a NEES excess that the change tests.
    pub tests: String,
    /// The prior σ scale of this flight (1: the file's priors).
    pub prior_scale: f64,
    /// RK4 steps per interval of the truth simulation in this flight.
    pub truth_substeps: usize,
    /// The result (its bound computed under this flight's priors).
    pub check: MonteCarloCheck,
}

/// The JSON document of `alignlab design --json` (SI units).
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct DesignOutput {
    /// Always "design".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity the bounds are about, when the analysis names one (`target`).
    pub target: Option<alignlab_model::Target>,
    /// The quantity the bounds are about, always: the analysis's target, or φy when it names
    /// none or the objective is about φy.
    pub quantity: alignlab_model::Target,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units).
    pub scenario: DesignScenario,
    /// The optimum's bound of the target at T, rad.
    pub optimal_target_bound: f64,
    /// The best family member's bound of the target (at its own alignment time), rad.
    pub best_family_target_bound: Option<f64>,
    /// The optimum's yardstick (gyro coefficients known exactly), rad.
    pub yardstick_target_bound: f64,
    /// The optimal knot times, s.
    pub knot_times_s: Vec<f64>,
    /// The optimal knot rates, rad/s.
    pub knots: Vec<f64>,
    /// The whole design result: every start with the optimiser's trace, the families.
    pub design: DesignResult,
    /// The optimum and the references, with their bound-versus-time curves.
    pub references: Vec<Reference>,
    /// The Monte Carlo of the optimum, the best family member and scheme II, or of every
    /// reference (`design.fly = "all"`), if requested.
    pub monte_carlo: Vec<Flight>,
    /// The flights taken together (None without a Monte Carlo).
    pub monte_carlo_tally: Option<FlightTally>,
    /// The EKF consistency study of the optimum (if requested): the optimum flown again with
    /// more runs, a smaller prior, and the truth integrated with the filter's own step.
    pub consistency: Vec<StudyFlight>,
    /// Warnings of the run (a reference that beat the optimum under the design's own
    /// objective, and that the optimiser was continued from it), one line each.
    pub warnings: Vec<String>,
    /// Elapsed time of the design (optimisation) alone, s (text output only: the JSON and
    /// the report stay reproducible).
    #[serde(skip)]
    pub design_seconds: f64,
}

/// Samples between the points of the bound-versus-time curves.
const CURVE_STRIDE: usize = 5;

/// The observer of the command: progress lines on standard error, and Ctrl-C.
#[derive(Debug)]
pub struct Progress {
    /// Show progress lines (the stages, each start as it ends, an optimiser's iteration
    /// every [`ITERATION_EVERY`]).
    pub show: bool,
    /// Say warnings on standard error (they are in the output either way).
    pub warn: bool,
    /// The objective (its values are shown as the sweep displays them).
    pub objective: ObjectiveKind,
    /// When the last progress line was said.
    last: std::sync::Mutex<std::time::Instant>,
}

/// The shortest time between two lines about the optimiser's iterations.
const ITERATION_EVERY: std::time::Duration = std::time::Duration::from_secs(10);

impl Progress {
    /// Progress lines if `show`, warnings if `warn`.
    #[must_use]
    pub fn new(show: bool, warn: bool, objective: ObjectiveKind) -> Self {
        Self {
            show,
            warn,
            objective,
            last: std::sync::Mutex::new(std::time::Instant::now()),
        }
    }

    /// Silent, still cancellable (the report's runs).
    #[must_use]
    pub fn quiet(objective: ObjectiveKind) -> Self {
        Self::new(false, false, objective)
    }

    /// A progress line, now.
    fn say(&self, line: &str) {
        if let Ok(mut last) = self.last.lock() {
            *last = std::time::Instant::now();
        }
        crate::observe::note(&format!("design: {line}"));
    }

    /// An objective value with its unit.
    fn value(&self, internal: f64) -> String {
        let unit = if self.objective == ObjectiveKind::PhiYBound {
            "″"
        } else {
            ""
        };
        format!(
            "{} {}{unit}",
            self.objective.name(),
            objective_text(self.objective, internal)
        )
    }

    /// A warning: on standard error unless quiet.
    fn warning(&self, line: &str) {
        if self.warn {
            crate::observe::note(&format!("alignlab: warning: {line}"));
        }
    }
}

impl DesignObserver for Progress {
    fn stage(&self, what: &str) {
        if self.show && !self.cancelled() {
            self.say(what);
        }
    }

    fn start_done(&self, done: usize, total: usize, source: &str, result: Result<f64, &str>) {
        if !self.show || self.cancelled() {
            return;
        }
        self.say(&match result {
            Ok(v) => format!("start {done}/{total} done: {source}, {}", self.value(v)),
            Err(why) => format!("start {done}/{total} set aside: {source}: {why}"),
        });
    }

    fn iteration(&self, source: &str, point: &TracePoint) {
        if !self.show || self.cancelled() {
            return;
        }
        let due = self
            .last
            .lock()
            .map(|l| l.elapsed() >= ITERATION_EVERY)
            .unwrap_or(false);
        if due {
            self.say(&format!(
                "{source}: iteration {}, {}",
                point.iteration,
                self.value(point.value)
            ));
        }
    }

    fn cancelled(&self) -> bool {
        crate::observe::interrupted()
    }
}

/// A design error as the user reads it (a cancellation is the interrupt's own message).
fn design_error(what: &str, e: DesignError) -> anyhow::Error {
    match e {
        DesignError::Cancelled => crate::observe::Interrupted.into(),
        e if beyond_precision(&e) => BadInput(format!("{what}: {e}{PRECISION}")).into(),
        e => BadInput(format!("{what}: {e}")).into(),
    }
}

/// The fewest Monte Carlo runs for which the 95 % intervals of the RMS and the NEES are
/// narrow enough to call a profile's bound confirmed (the RMS interval then spans about
/// ±6 % of the bound).
pub const CONCLUSIVE_RUNS: usize = 500;

/// What a Monte Carlo of `runs` runs leaves open, if fewer than [`CONCLUSIVE_RUNS`].
fn caveat(check: &MonteCarloCheck) -> Option<String> {
    (check.runs < CONCLUSIVE_RUNS).then(|| {
        let (lo, hi) = check.rms_interval;
        format!(
            "{} runs: the RMS's 95 % interval spans {} % to +{} % of the bound, so agreement \
             checks the bound only to that precision (at least {CONCLUSIVE_RUNS} runs for a \
             conclusive check)",
            check.runs,
            format_sig(100.0 * (lo / check.target_bound - 1.0), 2),
            format_sig(100.0 * (hi / check.target_bound - 1.0), 2),
        )
    })
}

/// Run the design and its verification, reporting to `observer`.
///
/// # Errors
/// Design or filter errors; an interrupt.
pub fn run(s: &DesignScenario, observer: &Progress) -> anyhow::Result<DesignOutput> {
    run_checked(s, observer).map_err(|e| {
        // The file was checked at schemes I and II; a profile of the search where the
        // information still leaves double precision is the same cause, named by its keys.
        match e.downcast_ref::<DesignError>() {
            Some(d) if beyond_precision(d) => BadInput(format!("design: {d}{PRECISION}")).into(),
            _ => e,
        }
    })
}

/// What a non-finite Fisher information or bound says about the file.
const PRECISION: &str = ": sweep.filter.noise_sigma_deg_h (or sweep.filter.noise.arw_deg_rt_h) \
     and sweep.filter.prior_sigma are further apart than double precision holds; raise the \
     noise or narrow the priors";

/// A design error that only a noise too small against the priors (or priors too wide
/// against the noise) produces.
fn beyond_precision(e: &DesignError) -> bool {
    let what = match e {
        DesignError::NonFinite { what }
        | DesignError::Sweep(alignlab_sweep::SweepError::NonFinite { what }) => *what,
        _ => return false,
    };
    ["Fisher", "Cholesky", "covariance", "Riccati"]
        .iter()
        .any(|w| what.contains(w))
}

fn run_checked(s: &DesignScenario, observer: &Progress) -> anyhow::Result<DesignOutput> {
    let def = &s.definition;
    let start = std::time::Instant::now();
    let mut result = run_design_observed(def, observer).map_err(|e| design_error("design", e))?;
    let t = def.grid.duration_s;
    let obj = def.design_objective()?;
    let constraints = def.constraints();
    let mut warnings = Vec::new();
    let held = def.limits.design_acceleration(&def.grid);
    if held < def.limits.max_acceleration {
        let line = format!(
            "design.max_azimuth_deg = {}° is within the margin α_max Δ²/32 = {}° the {}-knot \
             grid keeps between knots: the design holds |dω/dt| to {} °/s² instead of {} °/s² \
             (more design.knots relax this)",
            format_g(def.limits.max_azimuth.unwrap_or(f64::NAN) / DEG, 6),
            format_g(def.limits.margin(&def.grid) / DEG, 4),
            def.grid.knots,
            format_g(held / DEG, 4),
            format_g(def.limits.max_acceleration / DEG, 4),
        );
        observer.warning(&line);
        warnings.push(line);
    }
    // Under a driving noise: the optimum designed for white noise alone, scored under the
    // driving noise (what ignoring the bias instability in the design costs). It is a design
    // of the same grid and limits: if it beats the optimum under the design's own objective
    // the optimiser is continued from it, so the optimum is never worse than it.
    let white_optimum = if def.driving_noise.is_some() {
        let white = alignlab_design::DesignDefinition {
            driving_noise: None,
            monte_carlo: None,
            ..def.clone()
        };
        observer.stage("designing for white noise alone (a reference)");
        let w = run_design_observed(&white, observer)
            .map_err(|e| design_error("design (white noise)", e))?;
        let score = obj.value(&w.knots)?;
        let optimum = result.optimal_internal_value();
        if score < optimum {
            let line = format!(
                "the {WHITE_OPTIMUM} scores {} under the design's objective ({}), better than \
                 the optimum's {}: the optimiser is continued from it",
                objective_text(def.objective, score),
                def.objective.name(),
                objective_text(def.objective, optimum),
            );
            observer.warning(&line);
            warnings.push(line);
            result = continue_from(def, result, WHITE_OPTIMUM, w.knots.clone(), observer)
                .map_err(|e| design_error("design", e))?;
        }
        Some(w.profile)
    } else {
        None
    };
    let design_seconds = start.elapsed().as_secs_f64();
    let mut references = vec![Reference {
        name: "optimal".into(),
        profile: result.profile.clone(),
        duration_s: t,
        target_bound: result.optimal_target_bound,
        yardstick_target_bound: result.yardstick_target_bound,
        within_limits: result.violations.is_empty(),
        curve: obj.bound_curve(&result.profile, t, CURVE_STRIDE)?,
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
    // Another model's optimum for φy, scored under this design's model and target.
    if let Some(r) = &result.reference_optimum {
        own.push((reference_optimum_name(r.model), r.profile.clone(), t));
    }
    if let Some(w) = white_optimum {
        own.push((WHITE_OPTIMUM.into(), w, t));
    }
    // The user's own references, over the time each is flown.
    for r in &s.references {
        own.push((r.name.clone(), r.profile.clone(), r.duration_s));
    }
    for (name, profile, end) in own {
        let b = obj.bound_of(&profile, end)?;
        let a = alignlab_sweep::assess_profile(
            profile.clone(),
            alignlab_sweep::AlignmentEnd::Fixed { duration_s: end },
            &constraints,
        );
        references.push(Reference {
            yardstick_target_bound: yardstick_at(s, &profile, end)?,
            name,
            curve: obj.bound_curve(&profile, end, CURVE_STRIDE)?,
            within_limits: a.feasible(),
            profile,
            duration_s: end,
            target_bound: b,
        });
    }
    // A reference within the limits, flown no longer than T, with a smaller bound than the
    // optimum's at T: the optimum is not the best profile the limits allow.
    if matches!(
        def.objective,
        ObjectiveKind::PhiYBound | ObjectiveKind::TargetBound
    ) {
        let optimum = references[0].target_bound;
        for r in &references[1..] {
            if r.within_limits && r.duration_s <= t * (1.0 + 1e-12) && r.target_bound < optimum {
                let line = format!(
                    "the reference {} (flown {} s, within the limits) has a bound of {}″,                      below the optimum's {}″ at {t} s: the optimiser started from its samples                      at the {} knots and ended above it (more design.knots follow it more                      closely)",
                    r.name,
                    format_g(r.duration_s, 4),
                    arcsec_g(r.target_bound),
                    arcsec_g(optimum),
                    def.grid.knots,
                );
                observer.warning(&line);
                warnings.push(line);
            }
        }
    }
    let mut monte_carlo = Vec::new();
    if let Some(cfg) = &def.monte_carlo {
        let best_family = references
            .iter()
            .filter(|r| r.name.starts_with("best "))
            .min_by(|a, b| a.target_bound.total_cmp(&b.target_bound));
        let flights: Vec<&Reference> = if s.fly_all {
            references.iter().collect()
        } else {
            std::iter::once(&references[0])
                .chain(best_family)
                .chain(references.iter().filter(|r| {
                    r.name == "scheme II" || s.references.iter().any(|u| u.name == r.name)
                }))
                .collect()
        };
        for r in flights {
            if observer.cancelled() {
                return Err(crate::observe::Interrupted.into());
            }
            observer.stage(&format!("Monte Carlo of {} ({} runs)", r.name, cfg.runs));
            let check = fly(
                &def.settings,
                &r.profile,
                r.duration_s,
                obj.target(),
                r.target_bound,
                cfg,
                def.driving_noise.as_ref(),
            )
            .map_err(|e| design_error(&format!("design: Monte Carlo of {}", r.name), e))?;
            monte_carlo.push(Flight {
                name: r.name.clone(),
                caveat: caveat(&check),
                check,
            });
        }
    }
    let consistency = match (&s.consistency, &def.monte_carlo, monte_carlo.first()) {
        (Some(study), Some(cfg), Some(first)) => {
            study_flights(s, &result.knots, &references[0], first, cfg, study)?
        }
        _ => Vec::new(),
    };
    Ok(DesignOutput {
        consistency,
        warnings,
        analysis: "design",
        alignlab_version: super::VERSION,
        model: s.definition.settings.model,
        target: def.settings.target.as_ref().map(|_| obj.target().clone()),
        quantity: obj.target().clone(),
        title: s.title.clone(),
        scenario: s.clone(),
        optimal_target_bound: result.optimal_target_bound,
        best_family_target_bound: result.best_family_target_bound,
        yardstick_target_bound: result.yardstick_target_bound,
        knot_times_s: result.knot_times_s.clone(),
        knots: result.knots.clone(),
        design: result,
        monte_carlo_tally: tally(&references, &monte_carlo),
        references,
        monte_carlo,
        design_seconds,
    })
}

/// The consistency study (module docs of the design crate's `verify`): the verification
/// flight of the optimum `first`, then the optimum flown with more runs, with every prior σ
/// scaled down, and with the truth integrated by the filter's own RK4 step.
fn study_flights(
    s: &DesignScenario,
    knots: &[f64],
    optimal: &Reference,
    first: &Flight,
    cfg: &VerifyConfig,
    study: &alignlab_design::ConsistencyConfig,
) -> anyhow::Result<Vec<StudyFlight>> {
    let def = &s.definition;
    let target_owned = def.design_objective()?.target().clone();
    let target = &target_owned;
    let fail = |what: &str, e: alignlab_design::DesignError| {
        BadInput(format!("design: consistency study ({what}): {e}"))
    };
    let mut out = vec![StudyFlight {
        case: "as verified".into(),
        tests: "—".into(),
        prior_scale: 1.0,
        truth_substeps: cfg.truth_substeps,
        check: first.check.clone(),
    }];
    let more = VerifyConfig {
        runs: study.runs,
        ..*cfg
    };
    out.push(StudyFlight {
        case: format!("{} runs", study.runs),
        tests: "Monte Carlo noise: an excess that is noise shrinks into the narrower interval"
            .into(),
        prior_scale: 1.0,
        truth_substeps: cfg.truth_substeps,
        check: fly(
            &def.settings,
            &optimal.profile,
            optimal.duration_s,
            target,
            optimal.target_bound,
            &more,
            def.driving_noise.as_ref(),
        )
        .map_err(|e| fail("more runs", e))?,
    });
    let mut small = def.settings.clone();
    for v in &mut small.prior_sigma {
        *v *= study.prior_scale;
    }
    let small_bound = def
        .objective_for(def.grid, &small)
        .and_then(|o| o.value(knots))
        .map_err(|e| fail("smaller prior", e))?;
    out.push(StudyFlight {
        case: format!("prior σ × {}", format_sig(study.prior_scale, 3)),
        tests: "linearisation: the EKF linearises about its estimate, the bound about the \
                truth; the gap shrinks with the initial errors"
            .into(),
        prior_scale: study.prior_scale,
        truth_substeps: cfg.truth_substeps,
        check: fly(
            &small,
            &optimal.profile,
            optimal.duration_s,
            target,
            small_bound,
            cfg,
            def.driving_noise.as_ref(),
        )
        .map_err(|e| fail("smaller prior", e))?,
    });
    let stepped = VerifyConfig {
        truth_substeps: def.settings.substeps,
        ..*cfg
    };
    out.push(StudyFlight {
        case: "truth stepped as the filter".into(),
        tests: format!(
            "discretisation: the filter integrates with {} RK4 step(s) per sample, the truth \
             with {}; with the same step the filter's model is exact",
            def.settings.substeps, cfg.truth_substeps
        ),
        prior_scale: 1.0,
        truth_substeps: def.settings.substeps,
        check: fly(
            &def.settings,
            &optimal.profile,
            optimal.duration_s,
            target,
            optimal.target_bound,
            &stepped,
            def.driving_noise.as_ref(),
        )
        .map_err(|e| fail("truth stepped as the filter", e))?,
    });
    Ok(out)
}

/// The reference name of another model's optimum (`printed optimum`).
#[must_use]
pub fn reference_optimum_name(model: alignlab_model::ModelKind) -> String {
    format!("{} optimum", model.name())
}

/// The yardstick of `profile` over `end_s`.
fn yardstick_at(s: &DesignScenario, profile: &RotationProfile, end_s: f64) -> anyhow::Result<f64> {
    let grid = alignlab_design::KnotGrid::new(s.definition.grid.knots, end_s)?;
    Ok(s.definition
        .objective_for(grid, &s.definition.settings)?
        .yardstick(profile)?)
}

/// `x` rad in ″, four significant digits.
fn arcsec(x: f64) -> String {
    format_sig(x / ARCSEC, 4)
}

/// `x` rad in ″, %g style with four significant digits (text output).
fn arcsec_g(x: f64) -> String {
    format_g(x / ARCSEC, 4)
}

/// An objective's internal value as the sweep displays it: a bound (φy's, the target's) in ″,
/// any other in its own unit with the display sign.
fn objective_text(kind: ObjectiveKind, internal: f64) -> String {
    if is_bound(kind) {
        arcsec_g(internal)
    } else {
        format_g(kind.spec().sign * internal, 6)
    }
}

/// A name column as wide as its longest entry, at least `min` (counted in characters, not
/// bytes: the names hold `×` and `″`).
fn column_width<'a>(names: impl Iterator<Item = &'a str>, min: usize) -> usize {
    names.map(|n| n.chars().count()).max().unwrap_or(0).max(min)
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
        format_g(def.limits.max_rate / DEG_PER_S, 4),
        format_g(def.limits.max_acceleration / DEG, 4),
        def.limits.max_azimuth.map_or(String::new(), |a| format!(
            ", |A| ≤ {}°",
            format_g(a / DEG, 4)
        )),
        if def.limits.ends_at_rest {
            ", ends at rest"
        } else {
            ""
        },
    );
    let _ = writeln!(
        s,
        "model {}, target {}\noptimal bound {}″ (yardstick {}″, ratio {}); shape: {:?}; limits {}",
        out.model.name(),
        out.quantity.label(),
        arcsec_g(out.optimal_target_bound),
        arcsec_g(out.yardstick_target_bound),
        format_g(out.optimal_target_bound / out.yardstick_target_bound, 3),
        d.shape,
        if d.violations.is_empty() {
            "all met".to_owned()
        } else {
            format!("VIOLATED: {:?}", d.violations)
        }
    );
    for w in &out.warnings {
        let _ = writeln!(s, "warning: {w}");
    }
    if let Some(b) = out.best_family_target_bound {
        let _ = writeln!(
            s,
            "best family member {}″ (best family / optimal = {})",
            arcsec_g(b),
            format_g(b / out.optimal_target_bound, 3)
        );
    }
    let wr = column_width(out.references.iter().map(|r| r.name.as_str()), 7);
    let _ = writeln!(
        s,
        "\n{:<wr$} {:>7} {:>11} {:>14}  within limits",
        "profile", "T (s)", "bound (″)", "yardstick (″)"
    );
    for r in &out.references {
        let _ = writeln!(
            s,
            "{:<wr$} {:>7} {:>11} {:>14}  {}",
            r.name,
            format_g(r.duration_s, 4),
            arcsec_g(r.target_bound),
            arcsec_g(r.yardstick_target_bound),
            if r.within_limits { "yes" } else { "no" }
        );
    }
    let unit = if is_bound(d.objective) {
        "(″)".to_owned()
    } else {
        format!("({})", d.objective.name())
    };
    if !is_bound(d.objective) {
        let _ = writeln!(
            s,
            "\nobjective {}: optimum {}",
            d.objective.name(),
            format_g(d.optimal_objective_value, 6)
        );
    }
    let ws = column_width(d.starts.iter().map(|st| st.source.as_str()), 5);
    let (hs, he) = (format!("start {unit}"), format!("end {unit}"));
    let (wv, we) = (hs.chars().count().max(10), he.chars().count().max(8));
    let _ = writeln!(
        s,
        "\n{:<ws$} {hs:>wv$} {he:>we$}  iterations  evaluations  gradients  projected gradient",
        "start"
    );
    for st in &d.starts {
        let o = &st.outcome;
        let _ = writeln!(
            s,
            "{:<ws$} {:>wv$} {:>we$} {:>11} {:>12} {:>10}  {:.1e}{}",
            st.source,
            objective_text(d.objective, st.start_value),
            objective_text(d.objective, o.value),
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
    for k in &d.skipped_starts {
        let _ = writeln!(s, "start {} set aside: {}", k.source, k.reason);
    }
    for f in &out.monte_carlo {
        let c = &f.check;
        let _ = writeln!(
            s,
            "Monte Carlo {} ({} runs): {} RMS {}″ against bound {}″ (95 % interval {}″ to {}″: {}), NEES {} (interval {} to {})",
            f.name,
            c.runs,
            out.quantity.symbol(),
            arcsec_g(c.target_rms),
            arcsec_g(c.target_bound),
            arcsec_g(c.rms_interval.0),
            arcsec_g(c.rms_interval.1),
            if c.agrees { "agrees" } else { "DISAGREES" },
            format_g(c.nees_mean, 4),
            format_g(c.nees_interval.0, 4),
            format_g(c.nees_interval.1, 4),
        );
        if let Some(cv) = &f.caveat {
            let _ = writeln!(s, "  caveat: {cv}");
        }
    }
    if !out.consistency.is_empty() {
        let _ = writeln!(
            s,
            "\nEKF consistency study of the optimum\ncase                          runs  bound (″)  RMS (″)  mean (″)    NEES (interval)          states above their interval"
        );
        for f in &out.consistency {
            let c = &f.check;
            let _ = writeln!(
                s,
                "{:<28} {:>5} {:>10} {:>8} {:>9} {:>8} ({} – {})  {}",
                f.case,
                c.runs,
                arcsec_g(c.target_bound),
                arcsec_g(c.target_rms),
                arcsec_g(c.target_mean),
                format_g(c.nees_mean, 4),
                format_g(c.nees_interval.0, 4),
                format_g(c.nees_interval.1, 4),
                states_above(c),
            );
        }
        for f in &out.consistency {
            if let Some(cv) = caveat(&f.check) {
                let _ = writeln!(s, "  caveat ({}): {cv}", f.case);
            }
        }
    }
    let knots: Vec<String> = d.knots.iter().map(|v| format_g(v / DEG_PER_S, 3)).collect();
    let _ = writeln!(s, "\noptimal knot rates (°/s): {}", knots.join(" "));
    let _ = writeln!(s, "design time {:.2} s", out.design_seconds);
    s
}

/// The states whose mean normalised error $e_i^2/P_{ii}$ lies above its 95 % interval,
/// largest first, with the value (`phi_x 9.1, d_oz 2.3`); `none` if there are none.
#[must_use]
pub fn states_above(c: &MonteCarloCheck) -> String {
    let mut above: Vec<&alignlab_design::StateNees> = c
        .state_nees
        .iter()
        .filter(|s| s.mean > c.state_nees_interval.1)
        .collect();
    above.sort_by(|a, b| b.mean.total_cmp(&a.mean));
    if above.is_empty() {
        return "none".into();
    }
    above
        .iter()
        .map(|s| format!("{} {}", s.state, format_sig(s.mean, 3)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The sample times of a profile's ω(t) and A(t) in the figure and the CSV: 601 equally
/// spaced times over its duration.
fn profile_times(duration_s: f64) -> Vec<f64> {
    let n = 600;
    (0..=n)
        .map(|k| duration_s * f64::from(k) / f64::from(n))
        .collect()
}

/// Whether the objective is a bound (φy's or the target's, in rad: shown in ″).
#[must_use]
pub fn is_bound(kind: ObjectiveKind) -> bool {
    matches!(kind, ObjectiveKind::PhiYBound | ObjectiveKind::TargetBound)
}

/// The figure of the report page and of `--out DIR`: ω(t), A(t) and the target's bound σ(t) of the
/// optimum (solid) and the references (dashed), as `{stem}-profiles` (PNG and SVG).
///
/// # Errors
/// The folder or a file cannot be written.
pub fn write_figures(
    out: &DesignOutput,
    dir: &Path,
    stem: &str,
) -> anyhow::Result<Vec<super::WrittenFigure>> {
    let mut rate = Panel::new("t (s)", "ω (°/s)").with_title("commanded rate ω(t)");
    let mut azimuth = Panel::new("t (s)", "A (°)").with_title("azimuth A(t)");
    let sym = out.quantity.symbol();
    let mut bound = Panel::new("t (s)", format!("{sym} bound (″)"))
        .with_title(format!(
            "{sym} bound σ(t) from the samples up to t ({} model)",
            out.model.name()
        ))
        .log_y();
    for (i, r) in out.references.iter().enumerate() {
        let ts = profile_times(r.duration_s);
        // A reference the turntable cannot fly (over a limit) is dotted and says so.
        let label = if r.within_limits {
            format!("{} ({}″)", r.name, arcsec(r.target_bound))
        } else {
            format!(
                "{} ({}″, outside the limits)",
                r.name,
                arcsec(r.target_bound)
            )
        };
        // The white-noise optimum (under a driving noise) is the other optimum: dark grey
        // and solid, so that it is not read as one more family.
        let (style, colour) = if i == 0 {
            (LineStyle::Solid, None)
        } else if !r.within_limits {
            (LineStyle::Dotted, None)
        } else if r.name == WHITE_OPTIMUM {
            (LineStyle::Solid, Some(Rgb(64, 64, 64)))
        } else {
            (LineStyle::Dashed, None)
        };
        let styled = |s: Series| {
            let s = s.with_style(style);
            match colour {
                Some(c) => s.with_color(c),
                None => s,
            }
        };
        rate = rate.with_series(styled(Series::new(
            &label,
            ts.iter()
                .map(|&t| (t, r.profile.rate(t) / DEG_PER_S))
                .collect(),
        )));
        azimuth = azimuth.with_series(styled(Series::new(
            &label,
            ts.iter()
                .map(|&t| (t, r.profile.azimuth(t) / DEG))
                .collect(),
        )));
        bound = bound.with_series(styled(Series::new(
            &label,
            r.curve.iter().map(|(t, b)| (*t, b / ARCSEC)).collect(),
        )));
    }
    super::render_figures(
        vec![(
            format!("{stem}-profiles"),
            format!(
                "Model {}, target {}. The optimal profile (solid) beside schemes I, II and the best member of each family (dashed){}{}: ω(t), A(t) and the {sym} bound (1σ, log scale) from the samples up to t; the legend gives the final bound.",
                out.model.name(),
                out.quantity.label(),
                if out.references.iter().any(|r| r.name == WHITE_OPTIMUM) {
                    " and the optimum designed for white noise alone (grey, solid), all scored under the bias instability"
                } else {
                    ""
                },
                if out.references.iter().any(|r| !r.within_limits) {
                    "; dotted: a reference outside the design's limits, which the turntable cannot fly"
                } else {
                    ""
                }
            ),
            // One panel per row, so that the figure reads at a page's width (800 px).
            Figure::line(
                "Optimal rotation profile",
                LineChart::grid(vec![rate, azimuth, bound], 1),
            )
            .with_size(960, 1300),
        )],
        dir,
    )
}

/// The CSV files of `alignlab design --csv DIR` (field units; docs/data.md).
#[must_use]
pub fn csv_files(out: &DesignOutput) -> Vec<Csv> {
    let mut profiles = Csv::new(
        "design_profiles.csv",
        &["t_s", "profile", "rate_deg_s", "azimuth_deg"],
    );
    let mut bound = Csv::new(
        "design_bound.csv",
        &["t_s", "profile", "target_sigma_arcsec"],
    );
    let mut summary = Csv::new(
        "design_summary.csv",
        &[
            "model",
            "target",
            "profile",
            "duration_s",
            "target_bound_arcsec",
            "yardstick_arcsec",
            "within_limits",
        ],
    );
    for r in &out.references {
        for t in profile_times(r.duration_s) {
            profiles.row(&[
                Cell::Num(t),
                Cell::Text(&r.name),
                Cell::Num(r.profile.rate(t) / DEG_PER_S),
                Cell::Num(r.profile.azimuth(t) / DEG),
            ]);
        }
        for (t, b) in &r.curve {
            bound.row(&[Cell::Num(*t), Cell::Text(&r.name), Cell::Num(b / ARCSEC)]);
        }
        summary.row(&[
            Cell::Text(out.model.name()),
            Cell::Text(&out.quantity.name),
            Cell::Text(&r.name),
            Cell::Num(r.duration_s),
            Cell::Num(r.target_bound / ARCSEC),
            Cell::Num(r.yardstick_target_bound / ARCSEC),
            Cell::Bool(r.within_limits),
        ]);
    }
    let mut knots = Csv::new("design_knots.csv", &["knot", "t_s", "rate_deg_s"]);
    for (j, (t, q)) in out.knot_times_s.iter().zip(&out.knots).enumerate() {
        knots.row(&[Cell::Int(j), Cell::Num(*t), Cell::Num(q / DEG_PER_S)]);
    }
    let mut trace = Csv::new(
        "design_trace.csv",
        &[
            "start",
            "iteration",
            "objective_arcsec",
            "projected_gradient_norm",
        ],
    );
    for st in &out.design.starts {
        for p in &st.outcome.trace {
            trace.row(&[
                Cell::Text(&st.source),
                Cell::Int(p.iteration),
                Cell::Num(p.value / ARCSEC),
                Cell::Num(p.projected_gradient),
            ]);
        }
    }
    let mut mc = Csv::new(
        "design_monte_carlo.csv",
        &[
            "model",
            "target",
            "profile",
            "case",
            "runs",
            "prior_scale",
            "truth_substeps",
            "target_bound_arcsec",
            "target_rms_arcsec",
            "rms_low_arcsec",
            "rms_high_arcsec",
            "agrees",
            "target_mean_arcsec",
            "target_filter_sigma_arcsec",
            "nees",
            "nees_low",
            "nees_high",
        ],
    );
    let mut states = Csv::new(
        "design_nees_states.csv",
        &[
            "profile",
            "case",
            "state",
            "normalised_error",
            "interval_low",
            "interval_high",
        ],
    );
    let truth_substeps = out
        .scenario
        .definition
        .monte_carlo
        .map_or(0, |c| c.truth_substeps);
    let flights = out
        .monte_carlo
        .iter()
        .map(|f| {
            (
                f.name.as_str(),
                "as verified",
                1.0,
                truth_substeps,
                &f.check,
            )
        })
        .chain(out.consistency.iter().skip(1).map(|f| {
            (
                "optimal",
                f.case.as_str(),
                f.prior_scale,
                f.truth_substeps,
                &f.check,
            )
        }));
    for (profile, case, scale, steps, c) in flights {
        mc.row(&[
            Cell::Text(out.model.name()),
            Cell::Text(&out.quantity.name),
            Cell::Text(profile),
            Cell::Text(case),
            Cell::Int(c.runs),
            Cell::Num(scale),
            Cell::Int(steps),
            Cell::Num(c.target_bound / ARCSEC),
            Cell::Num(c.target_rms / ARCSEC),
            Cell::Num(c.rms_interval.0 / ARCSEC),
            Cell::Num(c.rms_interval.1 / ARCSEC),
            Cell::Bool(c.agrees),
            Cell::Num(c.target_mean / ARCSEC),
            c.target_filter_sigma
                .map_or(Cell::Empty, |v| Cell::Num(v / ARCSEC)),
            Cell::Num(c.nees_mean),
            Cell::Num(c.nees_interval.0),
            Cell::Num(c.nees_interval.1),
        ]);
        for st in &c.state_nees {
            states.row(&[
                Cell::Text(profile),
                Cell::Text(case),
                Cell::Text(&st.state),
                Cell::Num(st.mean),
                Cell::Num(c.state_nees_interval.0),
                Cell::Num(c.state_nees_interval.1),
            ]);
        }
    }
    // The optimum as a profile table that `filter`, `observability` and `sensitivity` fly
    // unchanged (kind = "tabulated", csv = this file, duration_s = its last time).
    let optimal = out
        .references
        .first()
        .map(|r| crate::csv::profile_table("design_optimal_profile.csv", &r.profile, r.duration_s));
    let mut files = vec![profiles, bound, knots, trace, summary, mc, states];
    files.extend(optimal);
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_binomial_tail_matches_its_closed_forms() {
        // P(X ≥ 0) = 1; P(X ≥ 1) = 1 − qⁿ; P(X ≥ 2) = 1 − qⁿ − n p qⁿ⁻¹; P(X ≥ 3) subtracts
        // C(n, 2) p² qⁿ⁻² more; P(X ≥ n + 1) = 0.
        let (n, p) = (11, 0.05);
        let q: f64 = 1.0 - p;
        assert!((binomial_tail(n, 0, p) - 1.0).abs() < 1e-15);
        assert!((binomial_tail(n, 1, p) - (1.0 - q.powi(11))).abs() < 1e-14);
        let two = 1.0 - q.powi(11) - 11.0 * p * q.powi(10);
        assert!((binomial_tail(n, 2, p) - two).abs() < 1e-14);
        assert!(binomial_tail(n, 12, p).abs() < 1e-15);
        let three = two - 55.0 * p * p * q.powi(9);
        assert!((binomial_tail(n, 3, p) - three).abs() < 1e-14);
    }

    #[test]
    fn only_a_broken_information_or_covariance_is_blamed_on_the_noise_and_priors() {
        let fisher = DesignError::NonFinite {
            what: "Cholesky factor of the Fisher information",
        };
        assert!(beyond_precision(&fisher));
        let swept = DesignError::Sweep(alignlab_sweep::SweepError::NonFinite {
            what: "Cholesky factor of the Fisher information",
        });
        assert!(beyond_precision(&swept));
        let e = design_error("design", swept);
        assert!(e.downcast_ref::<BadInput>().is_some(), "exit status 2");
        let text = e.to_string();
        assert!(
            text.contains("sweep.filter.noise_sigma_deg_h")
                && text.contains("sweep.filter.prior_sigma"),
            "{text}"
        );
        // Anything else keeps its own message.
        let other = DesignError::NonFinite {
            what: "family bound",
        };
        assert!(!beyond_precision(&other));
        assert!(
            !design_error("design", other)
                .to_string()
                .contains("prior_sigma")
        );
    }
}
