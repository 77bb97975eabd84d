//! `alignlab sweep` and `alignlab sweep merge`: rotation-profile sweeps.

use super::sweep_stream::{CsvStream, FamilyStats, parameter_columns};
use crate::load::BadInput;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_S, DEG_PER_S2};
use alignlab_report::{
    BestCell, Figure, HeatMap, HeatMark, LineChart, LineStyle, Panel, Scale, ScatterPlot, Series,
};
use alignlab_scenario::SweepScenario;
use alignlab_scenario::sweep::{LensSpec, SweepFamily};
use alignlab_sweep::{
    EdgeParameter, Evaluation, EvaluationStream, LensReport, ProfileRecord, Retention, ShardSpec,
    SweepAccumulator, SweepError, SweepResult, lens_study_with, on_edge,
};
use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// One family's sweep in the output.
#[derive(Debug, Serialize, JsonSchema)]
pub struct FamilyOutput {
    /// The family's label.
    pub name: String,
    /// The sweep crate's result (every candidate if the sweep kept them, refinements, best,
    /// references, heat map, Pareto front).
    #[serde(flatten)]
    pub result: SweepResult,
    /// The parameters of the family's best profile at an end of their search range (the
    /// optimum may lie beyond the box unless the end is a limit); absent when none is.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub best_on_edge: Vec<EdgeParameter>,
    /// The binary's summaries of the evaluations (not in the JSON).
    #[serde(skip)]
    pub stats: FamilyStats,
}

impl FamilyOutput {
    /// The family's output, with the parameters of its best profile at the search box's
    /// edge.
    pub fn new(name: String, result: SweepResult, stats: FamilyStats) -> Self {
        let d = &result.definition;
        let best_on_edge = result
            .best
            .as_ref()
            .map(|b| on_edge(&d.family, d.search.ranges(), &b.evaluation, &d.constraints))
            .unwrap_or_default();
        Self {
            name,
            result,
            best_on_edge,
            stats,
        }
    }
}

/// The best profile over all families.
#[derive(Debug, Serialize, JsonSchema)]
pub struct BestProfile {
    /// The family it belongs to.
    pub family: String,
    /// The profile, its objectives and bound curve.
    #[serde(flatten)]
    pub record: ProfileRecord,
}

/// The JSON document of `alignlab sweep --json` (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SweepOutput {
    /// Always "sweep".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity the bounds are about, when the analysis names one (`target`).
    pub target: Option<alignlab_model::Target>,
    /// The quantity the bounds are about, always: the analysis's target, or φy.
    pub quantity: alignlab_model::Target,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units; for a merge, as the shards echo it).
    #[schemars(with = "SweepScenario")]
    pub scenario: serde_json::Value,
    /// The best feasible profile over all families (smallest objective; file order on ties).
    pub best: Option<BestProfile>,
    /// Schemes I and II and the 2- and 4-position gyrocompass, evaluated with the same
    /// settings and constraints (the sweep crate's reference profiles).
    pub reference_profiles: Vec<ProfileRecord>,
    /// One sweep per family, in file order.
    pub families: Vec<FamilyOutput>,
    /// The lens study, if the file asks for one.
    pub lens: Option<LensOutput>,
    /// Why a lens study the file asks for was not run (too few feasible profiles): a
    /// result, not an error.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lens_not_run: Option<String>,
    /// The SI unit of each quantity and the factor to its field unit.
    pub units: super::Units,
}

/// The lens study of one family.
#[derive(Debug, Serialize, JsonSchema)]
pub struct LensOutput {
    /// The family subsampled.
    pub family: String,
    /// Spearman of each objective with the Monte Carlo φy RMS.
    #[serde(flatten)]
    pub report: LensReport,
}

/// A sweep error as bad input (every sweep-crate error is about the input or the shards).
fn sweep_error(family: &str, e: SweepError) -> anyhow::Error {
    BadInput(format!("sweep family {family:?}: {e}")).into()
}

/// The progress of a sweep, told to the observer (the CLI draws it as a bar on stderr, only
/// on a terminal and once the run has taken a second). It follows the candidates of every
/// family, then each family's refinement (cost evaluations, with their upper bound: a
/// converged start stops early) and the lens study (profiles simulated).
#[derive(Debug)]
pub struct Bar {
    enabled: bool,
    total: u64,
    /// Candidates of the families before the current one.
    before: AtomicU64,
    /// The current task (family), its unit and its number of steps.
    stage: std::sync::Mutex<(String, String, u64)>,
}

impl Bar {
    /// Progress over `total` candidates; nothing is told if `quiet`.
    pub fn new(total: usize, quiet: bool) -> Self {
        Self {
            enabled: !quiet,
            total: total as u64,
            before: AtomicU64::new(0),
            stage: std::sync::Mutex::new((String::new(), "profiles".into(), total as u64)),
        }
    }

    fn set_stage(&self, task: &str, unit: &str, len: u64) {
        if let Ok(mut s) = self.stage.lock() {
            *s = (task.to_owned(), unit.to_owned(), len);
        }
    }

    /// The candidates of `family`, which start after `before` others.
    pub(crate) fn candidates(&self, family: &str, before: usize) {
        self.set_stage(family, "profiles", self.total);
        self.before.store(before as u64, Ordering::Relaxed);
        self.set(before as u64);
    }

    /// A stage after the candidates: `what` of `family`, `len` steps.
    pub(crate) fn stage(&self, family: &str, what: &str, len: usize) {
        self.set_stage(family, what, len as u64);
        self.set(0);
    }

    /// `done` steps of the current family's candidates.
    pub(crate) fn candidate_done(&self, done: usize) {
        self.set(self.before.load(Ordering::Relaxed) + done as u64);
    }

    pub(crate) fn set(&self, pos: u64) {
        if !self.enabled {
            return;
        }
        if let Ok(s) = self.stage.lock() {
            crate::observe::progress(crate::observe::Progress {
                task: &s.0,
                unit: &s.1,
                done: pos,
                total: s.2,
            });
        }
    }

    /// The sweep is over.
    pub fn finish(&self) {
        if self.enabled {
            crate::observe::progress_done();
        }
    }
}

pub fn total_candidates(families: &[SweepFamily]) -> anyhow::Result<usize> {
    let mut n = 0;
    for f in families {
        n += f
            .definition
            .validate()
            .map_err(|e| sweep_error(&f.name, e))?;
    }
    Ok(n)
}

/// Run every family of `scenario` (no progress bar, no CSV) and assemble the output.
pub fn run(scenario: &SweepScenario) -> anyhow::Result<SweepOutput> {
    run_with(scenario, None, None)
}

/// What to keep of family `k`'s evaluations: the ranking too if the lens study samples it.
fn retention(lens: Option<&LensSpec>, k: usize) -> Retention {
    Retention {
        ranking: lens.is_some_and(|l| l.family == k),
        ..Retention::default()
    }
}

/// Finish one family's sweep (refinement under the bar) and stream its refinements' rows.
fn finish_family(
    name: &str,
    acc: SweepAccumulator,
    mut stats: FamilyStats,
    bar: Option<&Bar>,
    csv: &mut Option<&mut CsvStream>,
) -> anyhow::Result<(String, SweepResult, FamilyStats)> {
    let cb = |done: usize, at_most: usize| {
        if let Some(b) = bar {
            if done == 1 {
                b.stage(name, "refinement cost evaluations (at most)", at_most);
            }
            b.set(done as u64);
        }
    };
    let r = acc.finish(Some(&cb)).map_err(|e| sweep_error(name, e))?;
    for rf in &r.refinements {
        stats.refined(&rf.result.evaluation);
        if let Some(c) = csv.as_deref_mut() {
            c.row(name, "refined", &rf.result.evaluation)?;
        }
    }
    Ok((name.to_owned(), r, stats))
}

/// Run every family, streaming each evaluation into the sweep's summaries, the binary's
/// summaries and the CSV (if any), so nothing holds the evaluations of a large sweep.
pub fn run_with(
    scenario: &SweepScenario,
    bar: Option<&Bar>,
    mut csv: Option<&mut CsvStream>,
) -> anyhow::Result<SweepOutput> {
    let mut results = Vec::with_capacity(scenario.families.len());
    let mut before = 0;
    for (k, f) in scenario.families.iter().enumerate() {
        let d = &f.definition;
        if let Some(b) = bar {
            b.candidates(&f.name, before);
        }
        let cb = |done: usize, _: usize| {
            if let Some(b) = bar {
                b.candidate_done(done);
            }
        };
        let mut acc = SweepAccumulator::new(d, retention(scenario.lens.as_ref(), k))
            .map_err(|e| sweep_error(&f.name, e))?;
        let mut stats = FamilyStats::new(&d.constraints);
        let stream = EvaluationStream::new(d, ShardSpec::whole(), Some(&cb))
            .map_err(|e| sweep_error(&f.name, e))?;
        before += stream.total_candidates();
        for e in stream {
            stats.candidate(&e);
            if let Some(c) = csv.as_deref_mut() {
                c.row(&f.name, "candidate", &e)?;
            }
            acc.push(e);
        }
        results.push(finish_family(&f.name, acc, stats, bar, &mut csv)?);
    }
    assemble(
        &scenario.title,
        serde_json::to_value(scenario)?,
        scenario.lens.as_ref(),
        results,
        bar,
    )
}

/// Best over the families, the references, the lens study.
fn assemble(
    title: &str,
    scenario: serde_json::Value,
    lens: Option<&LensSpec>,
    results: Vec<(String, SweepResult, FamilyStats)>,
    bar: Option<&Bar>,
) -> anyhow::Result<SweepOutput> {
    let mut best: Option<(f64, usize)> = None;
    for (i, (_, r, _)) in results.iter().enumerate() {
        if let Some(b) = &r.best {
            let v = b.evaluation.internal(r.definition.objective);
            if v.is_finite() && best.is_none_or(|(bv, _)| v < bv) {
                best = Some((v, i));
            }
        }
    }
    let best = best.and_then(|(_, i)| {
        results[i].1.best.clone().map(|record| BestProfile {
            family: results[i].0.clone(),
            record,
        })
    });
    let reference_profiles = results
        .first()
        .map(|(_, r, _)| r.reference_profiles.clone())
        .unwrap_or_default();
    let mut lens_not_run = None;
    let lens = match lens {
        None => None,
        Some(spec)
            if results
                .get(spec.family)
                .is_some_and(|(_, r, _)| r.feasible < LENS_MIN_FEASIBLE) =>
        {
            let (name, r, _) = &results[spec.family];
            lens_not_run = Some(format!(
                "the lens study was not run: family {name:?} has {} feasible profile(s), it needs at least {LENS_MIN_FEASIBLE}",
                r.feasible
            ));
            None
        }
        Some(spec) => {
            let (name, r, _) = results.get(spec.family).ok_or_else(|| {
                BadInput(format!(
                    "sweep.lens.family = {}: no such family",
                    spec.family
                ))
            })?;
            Some(LensOutput {
                family: name.clone(),
                report: lens_study_with(
                    r,
                    &spec.config,
                    Some(&|done: usize, total: usize| {
                        if let Some(b) = bar {
                            if done == 0 {
                                b.stage(name, "lens-study profiles (Monte Carlo)", total);
                            }
                            b.set(done as u64);
                        }
                    }),
                )
                .map_err(|e| BadInput(format!("sweep.lens (family {name:?}): {e}")))?,
            })
        }
    };
    let units = results.first().map_or(
        super::Units::of(&alignlab_model::ModelKind::default()),
        |(_, r, _)| super::Units::of(&r.definition.settings.model),
    );
    let model = results
        .first()
        .map_or(alignlab_model::ModelKind::default(), |(_, r, _)| {
            r.definition.settings.model
        });
    let target = results
        .first()
        .and_then(|(_, r, _)| r.definition.settings.target.as_deref())
        .map(|t| alignlab_model::Target::parse(t, model.states()))
        .transpose()
        .map_err(|e| BadInput(format!("target: {e}")))?;
    Ok(SweepOutput {
        analysis: "sweep",
        alignlab_version: super::VERSION,
        model,
        quantity: target.clone().unwrap_or_default(),
        target,
        title: title.to_owned(),
        scenario,
        best,
        reference_profiles,
        families: results
            .into_iter()
            .map(|(name, result, stats)| FamilyOutput::new(name, result, stats))
            .collect(),
        lens,
        lens_not_run,
        // One model per analysis file: every family's.
        units,
    })
}

/// The fewest feasible profiles a lens study ranks (Spearman's ρ needs three).
const LENS_MIN_FEASIBLE: usize = 3;

/// The name of the best profile's table in `--csv DIR`.
pub const BEST_PROFILE_CSV: &str = "sweep_best_profile.csv";

/// The best profile over all families as a profile table (`sweep_best_profile.csv`: the
/// format a `[profile]` of kind = "tabulated" reads, over the profile's alignment time), when
/// there is a best profile.
///
/// # Errors
/// The best's parameters no longer build its family's profile.
pub fn best_profile_csv(out: &SweepOutput) -> anyhow::Result<Vec<crate::csv::Csv>> {
    let Some(best) = &out.best else {
        return Ok(Vec::new());
    };
    let e = &best.record.evaluation;
    let (Some(family), Some(t)) = (
        out.families.iter().find(|f| f.name == best.family),
        e.alignment_time_s,
    ) else {
        return Ok(Vec::new());
    };
    let p: Vec<f64> = e.parameters.iter().map(|p| p.value).collect();
    match family
        .result
        .definition
        .family
        .build(&p)
        .map_err(|err| sweep_error(&family.name, err))?
    {
        alignlab_sweep::Built::Profile { profile, .. } => Ok(vec![crate::csv::profile_table(
            BEST_PROFILE_CSV,
            &profile,
            t,
        )]),
        alignlab_sweep::Built::Unrealisable { .. } => Ok(Vec::new()),
    }
}

/// Read shard files and merge them into the unsharded result, streaming every evaluation
/// into the CSV in `csv` (a staging folder) if given; returns the CSV stream to close.
pub fn merge(
    paths: &[PathBuf],
    csv: Option<&Path>,
) -> anyhow::Result<(SweepOutput, Option<CsvStream>)> {
    let headers = super::sweep_stream::shard_headers(paths)?;
    super::plan::check_shard_set(&headers)?;
    let (first_path, first) = &headers[0];
    let mut csv = csv
        .map(|p| {
            CsvStream::new(
                p,
                parameter_columns(first.families.iter().map(|f| &f.definition)),
            )
        })
        .transpose()?;
    let mut results = Vec::with_capacity(first.families.len());
    for (k, fam) in first.families.iter().enumerate() {
        let _ = first_path;
        let (acc, stats) = super::sweep_stream::merge_family(&headers, k, csv.as_mut())?;
        results.push(finish_family(
            &fam.name,
            acc,
            stats,
            None,
            &mut csv.as_mut(),
        )?);
    }
    let out = assemble(
        &first.title,
        first.scenario.clone(),
        first.lens.as_ref(),
        results,
        None,
    )?;
    Ok((out, csv))
}

/// A parameter in field units, by its name (the families' and the references' names).
pub fn param_field(name: &str, value: f64) -> (String, f64, &'static str) {
    if name.contains("acceleration") {
        (format!("{name}_deg_s2"), value / DEG_PER_S2, "°/s²")
    } else if name.contains("rate") || name == "amplitude" {
        (format!("{name}_deg_s"), value / DEG_PER_S, "°/s")
    } else if name == "phase" || name == "swing" {
        (format!("{name}_deg"), value / DEG, "°")
    } else if name.ends_with("_s") {
        (name.to_owned(), value, "s")
    } else {
        (name.to_owned(), value, "")
    }
}

/// `name = value unit, …` in field units.
pub fn params_text(e: &Evaluation) -> String {
    e.parameters
        .iter()
        .map(|p| {
            let (_, v, unit) = param_field(&p.name, p.value);
            // Grid values that should be 0 carry round-off (−1/360 + 6/2160 = −5e-17): shown as 0.
            let v = if v.abs() < 1e-12 { 0.0 } else { v };
            let short = p.name.trim_end_matches("_s");
            format!(
                "{short} = {}{}{unit}",
                num(v),
                if unit.is_empty() { "" } else { " " }
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// A number of the tables: `%g` style to four significant digits, "—" when not finite.
pub fn num(x: f64) -> String {
    crate::fmt::g_or_dash(x)
}

/// The bound of the sweep's quantity (its target, φy unless the analysis names one) of an
/// evaluation, ″.
pub fn bound_arcsec(e: &Evaluation) -> f64 {
    e.objectives
        .as_ref()
        .and_then(|o| o.target_bound)
        .map_or(f64::NAN, |b| b / ARCSEC)
}

/// How a reference profile is called in tables.
pub fn reference_name(source: &str) -> &str {
    match source {
        "scheme_i" => "scheme I (1 °/s, 1 turn)",
        "scheme_ii" => "scheme II (0.5 °/s + t/360 °/s², 1 turn)",
        "indexing_2_position" => "2-position gyrocompass",
        "indexing_4_position" => "4-position gyrocompass",
        other => other,
    }
}

/// A reference profile's short name for figures.
pub fn short_name(source: &str) -> &str {
    match source {
        "scheme_i" => "scheme I",
        "scheme_ii" => "scheme II",
        "indexing_2_position" => "2-position",
        "indexing_4_position" => "4-position",
        o => o,
    }
}

/// The colour of a reference profile, the same in every figure of every sweep (the best
/// profiles take the first colours of the palette, the references these).
pub fn reference_color(source: &str) -> alignlab_report::Rgb {
    use alignlab_report::Rgb;
    match source {
        "scheme_i" => Rgb(148, 103, 189),
        "scheme_ii" => Rgb(140, 86, 75),
        "indexing_2_position" => Rgb(227, 119, 194),
        "indexing_4_position" => Rgb(127, 127, 127),
        _ => Rgb(23, 190, 207),
    }
}

/// The reference profile `source` of the output.
pub fn reference<'a>(out: &'a SweepOutput, source: &str) -> Option<&'a ProfileRecord> {
    out.reference_profiles.iter().find(|r| r.source == source)
}

/// Infeasible candidates per violated limit (a candidate can violate several).
pub fn infeasible_counts(f: &FamilyOutput) -> Vec<(String, usize)> {
    f.stats
        .infeasible
        .iter()
        .map(|(k, n)| (k.clone(), *n))
        .collect()
}

/// Scheme II's own envelope: one revolution in 360 s at up to 1.5 °/s (paper, Sec. 2.3).
pub const SCHEME_II_TIME_S: f64 = 360.0;
pub const SCHEME_II_RATE_DEG_S: f64 = 1.5;
/// The best evaluated profile (candidates and refinements) in scheme II's envelope (time
/// and rate within 10⁻⁶ of its limits), the first family's on ties.
pub fn best_within(out: &SweepOutput) -> Option<(&str, &Evaluation)> {
    let mut best: Option<(&str, &Evaluation)> = None;
    for f in &out.families {
        if let Some(e) = &f.stats.within {
            let b = bound_arcsec(e);
            if b.is_finite() && best.is_none_or(|(_, x)| b < bound_arcsec(x)) {
                best = Some((f.name.as_str(), e));
            }
        }
    }
    best
}

/// The like-for-like envelope of `out` (time s, rate °/s): scheme II's own, within the
/// sweep's limits where they are tighter.
pub fn envelope(out: &SweepOutput) -> (f64, f64) {
    out.families
        .first()
        .map_or((SCHEME_II_TIME_S, SCHEME_II_RATE_DEG_S), |f| {
            super::sweep_stream::like_for_like(&f.result.definition.constraints)
        })
}

/// The parameters of a family's best profile at the edge of its search box, in words.
pub fn edge_text(f: &FamilyOutput) -> String {
    let items: Vec<String> = f
        .best_on_edge
        .iter()
        .map(|p| {
            let (key, v, _) = param_field(&p.name, p.value);
            format!(
                "{key} = {} (its {}{})",
                num(v),
                p.end,
                if p.at_limit {
                    ", where the limits end the family"
                } else {
                    ""
                }
            )
        })
        .collect();
    let widen = f.best_on_edge.iter().any(|p| !p.at_limit);
    format!(
        "best profile on the edge of the search box: {}{}",
        items.join(", "),
        if widen {
            " — a wider range may hold a better one"
        } else {
            ""
        }
    )
}

/// The table printed on stdout.
pub fn text(out: &SweepOutput) -> String {
    let mut s = String::new();
    let sym = out.quantity.symbol();
    let _ = writeln!(
        s,
        "{}\nmodel {}, target {}",
        out.title,
        out.model.name(),
        out.quantity.label()
    );
    if let Some(f) = out.families.first() {
        let d = &f.result.definition;
        let c = &d.constraints;
        let _ = writeln!(
            s,
            "limits: |ω| ≤ {} °/s, |dω/dt| ≤ {} °/s², T ≤ {} s; objective {}; {} states; Δt = {} s",
            num(c.max_rate / DEG_PER_S),
            num(c.max_acceleration / DEG_PER_S2),
            num(c.max_time_s),
            d.objective.name(),
            d.settings.estimated.len(),
            num(d.settings.sample_interval_s)
        );
        if let Some(b) = d.settings.process_noise.and_then(|n| n.bias_instability()) {
            let _ = writeln!(
                s,
                "bounds under a Gauss-Markov bias instability of {} °/h (τ = {} s): the Riccati recursion's",
                num(b.sigma() / alignlab_model::units::DEG_PER_H),
                num(b.correlation_time())
            );
        } else if d.settings.process_noise.is_some() {
            let _ = writeln!(
                s,
                "bounds under noise that drives the states: the Riccati recursion's"
            );
        }
    }
    let _ = writeln!(
        s,
        "\nBest per family ({sym} bound 1σ at the end of the alignment)"
    );
    let bound_header = format!("{sym} bound (″)");
    let _ = writeln!(
        s,
        "  {:<24} {:>10} {:>9} {:>12} {:>8}  {:<9} parameters",
        "family", "candidates", "feasible", bound_header, "T (s)", "from"
    );
    for f in &out.families {
        let r = &f.result;
        let (b, t, src, p) = match &r.best {
            Some(b) => (
                num(bound_arcsec(&b.evaluation)),
                num(b.evaluation.alignment_time_s.unwrap_or(f64::NAN)),
                b.source.clone(),
                params_text(&b.evaluation),
            ),
            None => (
                "—".into(),
                "—".into(),
                "—".into(),
                "no feasible profile".into(),
            ),
        };
        let _ = writeln!(
            s,
            "  {:<24} {:>10} {:>9} {:>12} {:>8}  {:<9} {p}",
            f.name, r.candidates, r.feasible, b, t, src
        );
    }
    for f in out.families.iter().filter(|f| !f.best_on_edge.is_empty()) {
        let _ = writeln!(s, "  {}: {}", f.name, edge_text(f));
    }
    let _ = writeln!(s, "\nReference profiles (same settings and limits)");
    for r in &out.reference_profiles {
        let e = &r.evaluation;
        let _ = writeln!(
            s,
            "  {:<42} {:>12} ″ {:>8} s  {}",
            reference_name(&r.source),
            num(bound_arcsec(e)),
            num(e.alignment_time_s.unwrap_or(f64::NAN)),
            if e.feasible {
                "feasible".to_owned()
            } else {
                format!("infeasible: {}", crate::fmt::human_text(&reasons(e)))
            }
        );
    }
    let _ = writeln!(s, "\nInfeasible candidates by violated limit");
    for f in &out.families {
        let counts = infeasible_counts(f);
        let _ = writeln!(
            s,
            "  {:<24} {}",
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
        );
    }
    let ii = reference(out, "scheme_ii");
    // Scheme II's bound, when it can be flown within the limits.
    let ii_bound = ii
        .map(|r| bound_arcsec(&r.evaluation))
        .filter(|v| v.is_finite());
    let ii_infeasible = || {
        ii.map_or_else(
            || "scheme II was not evaluated".to_owned(),
            |r| {
                format!(
                    "scheme II is infeasible under these limits ({})",
                    crate::fmt::human_text(&reasons(&r.evaluation))
                )
            },
        )
    };
    if let Some(b) = &out.best {
        let vb = bound_arcsec(&b.record.evaluation);
        let against = ii_bound.map_or_else(ii_infeasible, |vii| {
            format!(
                "scheme II {} ″ ({}× scheme II's bound)",
                num(vii),
                num(vb / vii)
            )
        });
        let _ = writeln!(
            s,
            "\nBest: {} ({}), {sym} bound {} ″ in {} s; {against}",
            b.family,
            params_text(&b.record.evaluation),
            num(vb),
            num(b.record.evaluation.alignment_time_s.unwrap_or(f64::NAN)),
        );
    }
    let (env_t, env_w) = envelope(out);
    let env = if (env_t, env_w) == (SCHEME_II_TIME_S, SCHEME_II_RATE_DEG_S) {
        "scheme II's own limits".to_owned()
    } else {
        format!(
            "scheme II's own limits of {SCHEME_II_TIME_S} s and {SCHEME_II_RATE_DEG_S} °/s within this sweep's"
        )
    };
    match (best_within(out), ii_bound) {
        (Some((fam, e)), Some(vii)) => {
            let v = bound_arcsec(e);
            let _ = writeln!(
                s,
                "Like for like (at most {} s at up to {} °/s, {env}): {fam} ({}), {sym} bound {} ″ in {} s — {} scheme II's {} ″ ({}×)",
                num(env_t),
                num(env_w),
                params_text(e),
                num(v),
                num(e.alignment_time_s.unwrap_or(f64::NAN)),
                if v < vii { "beats" } else { "does not beat" },
                num(vii),
                num(v / vii)
            );
        }
        (Some((fam, e)), None) => {
            let _ = writeln!(
                s,
                "Like for like (at most {} s at up to {} °/s, {env}): {fam} ({}), {sym} bound {} ″ in {} s; {}",
                num(env_t),
                num(env_w),
                params_text(e),
                num(bound_arcsec(e)),
                num(e.alignment_time_s.unwrap_or(f64::NAN)),
                ii_infeasible()
            );
        }
        (None, _) => {
            let _ = writeln!(
                s,
                "Like for like: no evaluated profile ends within {} s at up to {} °/s ({env})",
                num(env_t),
                num(env_w)
            );
        }
    }
    if let Some(why) = &out.lens_not_run {
        let _ = writeln!(s, "\n{why}");
    }
    if let Some(l) = &out.lens {
        let _ = writeln!(
            s,
            "\nLens study ({}: {} profiles × {} Monte Carlo runs): Spearman ρ with the φy RMS",
            l.family,
            l.report.profiles.len(),
            l.report.config.runs
        );
        for c in &l.report.correlations {
            let _ = writeln!(
                s,
                "  {:<32} {}",
                c.objective.name(),
                c.spearman.map_or("—".into(), |v| crate::fmt::signed(v, 3))
            );
        }
    }
    s
}

/// The violations and error of an evaluation, in words.
pub fn reasons(e: &Evaluation) -> String {
    let mut v: Vec<String> = e.violations.iter().map(|v| v.reason.clone()).collect();
    if let Some(err) = &e.error {
        v.push(err.clone());
    }
    v.join("; ")
}

pub use super::WrittenFigure;

/// Field-unit axis label of a family parameter.
fn axis_label(name: &str) -> String {
    let (_, _, unit) = param_field(name, 0.0);
    let pretty = match name {
        "initial_rate" => "initial rate ω₀",
        "acceleration" => "acceleration α",
        "mean_rate" => "mean rate",
        "slew_rate" => "slew rate",
        "dwell_s" => "dwell",
        "period_s" => "period",
        other => other,
    };
    if unit.is_empty() {
        pretty.to_owned()
    } else {
        format!("{pretty} ({unit})")
    }
}

fn curve_series(
    name: &str,
    r: &ProfileRecord,
    f: impl Fn(&alignlab_sweep::CurvePoint) -> f64,
) -> Series {
    Series::new(name, r.curve.iter().map(|p| (p.t_s, f(p))).collect())
}

/// Write the heat map (two-parameter grid families), the time-versus-bound scatter with the
/// Pareto front, and the ω(t) and bound-versus-time curves of the best profiles beside the
/// references, as `<prefix>-heat-<family>`, `<prefix>-pareto`, `<prefix>-curves`.
pub fn write_figures(
    out: &SweepOutput,
    dir: &Path,
    prefix: &str,
) -> anyhow::Result<Vec<WrittenFigure>> {
    let mut figs: Vec<(String, String, Figure)> = Vec::new();
    let ii = reference(out, "scheme_ii");
    let sym = out.quantity.symbol();
    // One colour scale for every family's φy map, so that a colour means the same bound on
    // each: the extent of all their feasible cells, in ″.
    let phi_y_maps = || {
        out.families
            .iter()
            .filter_map(|f| f.result.heat_map.as_ref())
            .filter(|h| super::design::is_bound(h.objective))
    };
    let shared_range = phi_y_maps()
        .flat_map(|h| h.values.iter().flatten().filter_map(|v| *v))
        .map(|v| v / ARCSEC)
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(None, |r: Option<(f64, f64)>, v| {
            Some(r.map_or((v, v), |(lo, hi)| (lo.min(v), hi.max(v))))
        })
        .filter(|(lo, hi)| lo < hi);
    let n_maps = phi_y_maps().count();
    for f in &out.families {
        let Some(h) = &f.result.heat_map else {
            continue;
        };
        if !super::design::is_bound(h.objective) {
            continue;
        }
        let (_, sx, _) = param_field(&h.x_name, 1.0);
        let (_, sy, _) = param_field(&h.y_name, 1.0);
        let values: Vec<Vec<f64>> = h
            .values
            .iter()
            .map(|row| {
                row.iter()
                    .map(|v| v.map_or(f64::NAN, |v| v / ARCSEC))
                    .collect()
            })
            .collect();
        let slug = f
            .name
            .split(|c: char| !c.is_ascii_alphanumeric())
            .filter(|w| !w.is_empty())
            .collect::<Vec<_>>()
            .join("-");
        let mut caption = format!(
            "Model {}, target {}: {sym} bound (1σ, ″, log colour scale{}) over the {} grid cells of the {} family; grey cells are infeasible (they break a limit). The best cell is outlined; a dot marks scheme II where it lies on the grid.",
            out.model.name(),
            out.quantity.label(),
            if n_maps > 1 {
                ", the same for every family's map"
            } else {
                ""
            },
            h.values.len() * h.values.first().map_or(0, Vec::len),
            f.name
        );
        if let Some(ii) = ii.filter(|_| f.result.definition.family.name() == "ramp") {
            let e = &ii.evaluation;
            let (w0, a) = (
                e.parameter("initial_rate").unwrap_or(f64::NAN),
                e.parameter("acceleration").unwrap_or(f64::NAN),
            );
            let _ = write!(
                caption,
                " Scheme II sits at ω₀ = {} °/s, α = {} °/s² ({sym} bound {}″){}.",
                num(w0 / DEG_PER_S),
                num(a / DEG_PER_S2),
                num(bound_arcsec(e)),
                nearest_cell(h, w0, a).map_or(String::new(), |(x, y)| format!(
                    ", in the cell at ω₀ = {} °/s, α = {} °/s²",
                    num(x * sx),
                    num(y * sy)
                ))
            );
        }
        // Scheme II on the ramp family's map: ω0 = 0.5 °/s, α = 1/360 °/s².
        let mut marks: Vec<HeatMark> = ii
            .filter(|_| f.result.definition.family.name() == "ramp")
            .and_then(|ii| {
                let e = &ii.evaluation;
                Some(HeatMark {
                    label: "scheme II".into(),
                    x: e.parameter(&h.x_name)? * sx,
                    y: e.parameter(&h.y_name)? * sy,
                })
            })
            .into_iter()
            .collect();
        // The refined optimum (off the grid), where refinement found one.
        if let Some(b) = f.result.best.as_ref().filter(|b| b.source == "refined") {
            let e = &b.evaluation;
            if let (Some(x), Some(y)) = (e.parameter(&h.x_name), e.parameter(&h.y_name)) {
                marks.push(HeatMark {
                    label: format!("refined optimum ({}″)", num(bound_arcsec(e))),
                    x: x * sx,
                    y: y * sy,
                });
                let _ = write!(
                    caption,
                    " The refined optimum, off the grid, is marked: {} ({sym} bound {}″).",
                    params_text(e),
                    num(bound_arcsec(e))
                );
            }
        }
        figs.push((
            format!("{prefix}-heat-{slug}"),
            caption,
            Figure::heat_map(
                format!("{sym} bound over the {} family", f.name),
                HeatMap {
                    x_label: axis_label(&h.x_name),
                    y_label: axis_label(&h.y_name),
                    value_label: format!("{sym} bound (″)"),
                    x: h.x_values.iter().map(|v| v * sx).collect(),
                    y: h.y_values.iter().map(|v| v * sy).collect(),
                    values,
                    color_scale: Scale::Log,
                    value_range: shared_range,
                    best: BestCell::Min,
                    marks,
                },
            )
            .with_size(1000, 720),
        ));
    }

    // Alignment time against φy bound, every feasible candidate, with the Pareto front.
    let mut plot = ScatterPlot::new("alignment time T (s)", format!("{sym} bound (″)"));
    plot.y_scale = Scale::Log;
    let mut front: Vec<(f64, f64)> = Vec::new();
    let mut thinned = Vec::new();
    for f in &out.families {
        plot = plot.with_set(f.name.clone(), f.stats.scatter.clone());
        if let Some(n) = f.stats.scatter_thinned {
            thinned.push(format!(
                "{}: {} of {n} feasible profiles",
                f.name,
                f.stats.scatter.len()
            ));
        }
        front.extend(
            f.result
                .pareto_evaluations
                .iter()
                .filter_map(|e| Some((e.alignment_time_s?, bound_arcsec(e)))),
        );
    }
    let front = alignlab_report::pareto_front(
        &front,
        alignlab_report::Goal::Minimize,
        alignlab_report::Goal::Minimize,
    );
    plot = plot.with_pareto("Pareto front", front);
    // References that would sit on top of each other (same time, bounds within 10 %) share
    // one label, so none hides another's.
    let refs: Vec<(f64, f64, &str)> = out
        .reference_profiles
        .iter()
        .filter_map(|r| {
            Some((
                r.evaluation.alignment_time_s?,
                bound_arcsec(&r.evaluation),
                short_name(&r.source),
            ))
        })
        .collect();
    let mut labelled = vec![false; refs.len()];
    for i in 0..refs.len() {
        let (t, b, _) = refs[i];
        let mut label = String::new();
        if !labelled[i] {
            let mut names = Vec::new();
            for j in i..refs.len() {
                let (tj, bj, nj) = refs[j];
                if !labelled[j] && (tj - t).abs() < 1.0 && (bj / b).ln().abs() < 0.1_f64.ln_1p() {
                    labelled[j] = true;
                    names.push(nj);
                }
            }
            label = names.join(" / ");
        }
        plot = plot.with_reference(label, t, b);
    }
    let mut caption = format!(
        "Model {}, target {}. Alignment time against the {sym} bound (1σ, log scale) of every feasible candidate, with the Pareto front over all families (no profile is both faster and more accurate than a point on it) and the reference profiles marked.",
        out.model.name(),
        out.quantity.label(),
    );
    if !thinned.is_empty() {
        let _ = write!(
            caption,
            " Large families are thinned to one point per cell of a {0} × {0} grid over time and log bound ({1}); the Pareto front is computed over every profile.",
            super::sweep_stream::SCATTER_CELLS,
            thinned.join("; ")
        );
    }
    figs.push((
        format!("{prefix}-pareto"),
        caption,
        Figure::scatter(format!("Alignment time vs {sym} bound"), plot).with_size(1000, 650),
    ));

    // ω(t) and bound-versus-time: the best of each family beside the references.
    let mut rate = Panel::new("t (s)", "ω (°/s)").with_title("commanded rate ω(t)");
    let mut bound = Panel::new("t (s)", format!("{sym} bound (″)"))
        .with_title(format!("{sym} bound from the samples up to t"))
        .log_y();
    let mut shown = 0;
    let mut bests: Vec<(&str, &ProfileRecord)> = out
        .families
        .iter()
        .filter_map(|f| f.result.best.as_ref().map(|b| (f.name.as_str(), b)))
        .collect();
    bests.sort_by(|a, b| bound_arcsec(&a.1.evaluation).total_cmp(&bound_arcsec(&b.1.evaluation)));
    for (name, b) in bests.iter().take(4) {
        let label = format!("best {name} ({}″)", num(bound_arcsec(&b.evaluation)));
        rate = rate.with_series(curve_series(&label, b, |p| p.rate / DEG_PER_S));
        bound = bound.with_series(curve_series(&label, b, |p| p.target_bound / ARCSEC));
        shown += 1;
    }
    for r in &out.reference_profiles {
        let label = format!(
            "{} ({}″)",
            short_name(&r.source),
            num(bound_arcsec(&r.evaluation))
        );
        let color = reference_color(&r.source);
        rate = rate.with_series(
            curve_series(&label, r, |p| p.rate / DEG_PER_S)
                .with_style(LineStyle::Dashed)
                .with_color(color),
        );
        bound = bound.with_series(
            curve_series(&label, r, |p| p.target_bound / ARCSEC)
                .with_style(LineStyle::Dashed)
                .with_color(color),
        );
    }
    figs.push((
        format!("{prefix}-curves"),
        format!(
            "Model {}, target {}. Left: ω(t) of the best profile{} (solid) and of the reference profiles (dashed). Right: the {sym} bound (1σ) from the samples up to t, log scale; the legend gives the final bound.",
            out.model.name(),
            out.quantity.label(),
            if shown == 1 { "" } else { "s of the families" }
        ),
        Figure::line(
            "Best profiles beside schemes I, II and indexing",
            LineChart::grid(vec![rate, bound], 2),
        )
        .with_size(1400, 600),
    ));

    super::render_figures(figs, dir)
}

/// The grid cell (x, y in SI) nearest to (x, y), if inside the grid's extent.
fn nearest_cell(h: &alignlab_sweep::HeatMap, x: f64, y: f64) -> Option<(f64, f64)> {
    let near = |v: &[f64], t: f64| -> Option<f64> {
        let (lo, hi) = (*v.first()?, *v.last()?);
        if t < lo.min(hi) || t > lo.max(hi) {
            return None;
        }
        v.iter()
            .copied()
            .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()))
    };
    Some((near(&h.x_values, x)?, near(&h.y_values, y)?))
}
