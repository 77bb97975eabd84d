//! `alignlab sweep` and `alignlab sweep merge`: rotation-profile sweeps.

use crate::cli::{SweepArgs, SweepCommand};
use crate::load::BadInput;
use alignlab_model::units::{ARCSEC, DEG, DEG_PER_S, DEG_PER_S2};
use alignlab_report::{
    BestCell, Figure, HeatMap, HeatMark, LineChart, LineStyle, Panel, Scale, ScatterPlot, Series,
    format_sig,
};
use alignlab_scenario::sweep::{LensSpec, SweepFamily};
use alignlab_scenario::{Analysis, SweepScenario};
use alignlab_sweep::{
    Evaluation, LensReport, ObjectiveKind, ProfileRecord, ShardResult, ShardSpec, SweepError,
    SweepResult, evaluate_shard, lens_study, merge_shards, run_sweep,
};
use anyhow::Context as _;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::io::IsTerminal as _;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// One family's sweep in the output.
#[derive(Debug, Serialize)]
pub struct FamilyOutput {
    /// The family's label.
    pub name: String,
    /// The sweep crate's result (every candidate, refinements, best, references, heat map,
    /// Pareto front).
    #[serde(flatten)]
    pub result: SweepResult,
}

/// The best profile over all families.
#[derive(Debug, Serialize)]
pub struct BestProfile {
    /// The family it belongs to.
    pub family: String,
    /// The profile, its objectives and bound curve.
    #[serde(flatten)]
    pub record: ProfileRecord,
}

/// The JSON document of `alignlab sweep --json` (SI units).
#[derive(Debug, Serialize)]
pub struct SweepOutput {
    /// Always "sweep".
    pub analysis: &'static str,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units; for a merge, as the shards echo it).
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
#[derive(Debug, Serialize)]
pub struct LensOutput {
    /// The family subsampled.
    pub family: String,
    /// Spearman of each objective with the Monte Carlo φy RMS.
    #[serde(flatten)]
    pub report: LensReport,
}

/// The JSON document of `alignlab sweep --shard I/N` (SI units): what `merge` needs to
/// finish the sweep exactly as one unsharded run does.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFile {
    /// Always "sweep_shard".
    pub analysis: String,
    /// The analysis title.
    pub title: String,
    /// The resolved scenario (SI units), echoed by the merged result.
    #[serde(default)]
    pub scenario: serde_json::Value,
    /// Which shard.
    pub shard: ShardSpec,
    /// The lens study to run after the merge.
    pub lens: Option<LensSpec>,
    /// Each family's definition and this shard's evaluations.
    pub families: Vec<ShardFamily>,
}

/// One family of a shard file.
#[derive(Debug, Serialize, Deserialize)]
pub struct ShardFamily {
    /// The family's label.
    pub name: String,
    /// The whole sweep's definition.
    pub definition: alignlab_sweep::SweepDefinition,
    /// This shard's evaluations.
    pub shard: ShardResult,
}

/// A sweep error as bad input (every sweep-crate error is about the input or the shards).
fn sweep_error(family: &str, e: SweepError) -> anyhow::Error {
    BadInput(format!("sweep family {family:?}: {e}")).into()
}

/// The progress bar: drawn on stderr only if it is a terminal, not `--quiet`, and only once
/// the run has taken a second (short runs stay silent).
struct Bar {
    bar: ProgressBar,
    shown: AtomicBool,
    enabled: bool,
    start: Instant,
}

impl Bar {
    fn new(total: usize, quiet: bool) -> Self {
        let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::hidden());
        if let Ok(style) =
            ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} profiles, {eta} left")
        {
            bar.set_style(style.progress_chars("=> "));
        }
        Self {
            bar,
            shown: AtomicBool::new(false),
            enabled: !quiet && std::io::stderr().is_terminal(),
            start: Instant::now(),
        }
    }
    fn tick(&self) {
        self.bar.inc(1);
        if self.enabled
            && !self.shown.load(Ordering::Relaxed)
            && self.start.elapsed() > Duration::from_secs(1)
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }
    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

fn total_candidates(families: &[SweepFamily]) -> anyhow::Result<usize> {
    let mut n = 0;
    for f in families {
        n += f
            .definition
            .candidates()
            .map_err(|e| sweep_error(&f.name, e))?
            .len();
    }
    Ok(n)
}

/// Run every family of `scenario` (no progress bar) and assemble the output.
pub fn run(scenario: &SweepScenario) -> anyhow::Result<SweepOutput> {
    run_with(scenario, None)
}

fn run_with(scenario: &SweepScenario, bar: Option<&Bar>) -> anyhow::Result<SweepOutput> {
    let mut results = Vec::with_capacity(scenario.families.len());
    for f in &scenario.families {
        if let Some(b) = bar {
            b.bar.set_prefix(f.name.clone());
        }
        let cb = |_: usize, _: usize| {
            if let Some(b) = bar {
                b.tick();
            }
        };
        let r = run_sweep(&f.definition, Some(&cb)).map_err(|e| sweep_error(&f.name, e))?;
        results.push((f.name.clone(), r));
    }
    assemble(
        &scenario.title,
        serde_json::to_value(scenario)?,
        scenario.lens.as_ref(),
        results,
    )
}

/// Best over the families, the references, the lens study.
fn assemble(
    title: &str,
    scenario: serde_json::Value,
    lens: Option<&LensSpec>,
    results: Vec<(String, SweepResult)>,
) -> anyhow::Result<SweepOutput> {
    let mut best: Option<(f64, usize)> = None;
    for (i, (_, r)) in results.iter().enumerate() {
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
        .map(|(_, r)| r.reference_profiles.clone())
        .unwrap_or_default();
    let mut lens_not_run = None;
    let lens = match lens {
        None => None,
        Some(spec)
            if results
                .get(spec.family)
                .is_some_and(|(_, r)| r.feasible < LENS_MIN_FEASIBLE) =>
        {
            let (name, r) = &results[spec.family];
            lens_not_run = Some(format!(
                "the lens study was not run: family {name:?} has {} feasible profile(s), it needs at least {LENS_MIN_FEASIBLE}",
                r.feasible
            ));
            None
        }
        Some(spec) => {
            let (name, r) = results.get(spec.family).ok_or_else(|| {
                BadInput(format!(
                    "sweep.lens.family = {}: no such family",
                    spec.family
                ))
            })?;
            Some(LensOutput {
                family: name.clone(),
                report: lens_study(r, &spec.config)
                    .map_err(|e| BadInput(format!("sweep.lens (family {name:?}): {e}")))?,
            })
        }
    };
    let units = results.first().map_or(
        super::Units::of(&alignlab_model::ModelKind::default()),
        |(_, r)| super::Units::of(&r.definition.settings.model),
    );
    Ok(SweepOutput {
        analysis: "sweep",
        title: title.to_owned(),
        scenario,
        best,
        reference_profiles,
        families: results
            .into_iter()
            .map(|(name, result)| FamilyOutput { name, result })
            .collect(),
        lens,
        lens_not_run,
        // One model per analysis file: every family's.
        units,
    })
}

/// The fewest feasible profiles a lens study ranks (Spearman's ρ needs three).
const LENS_MIN_FEASIBLE: usize = 3;

/// `alignlab sweep FILE …` and `alignlab sweep merge SHARD…`.
pub fn main(args: &SweepArgs, limits: crate::work::Limits) -> anyhow::Result<()> {
    if let Some(SweepCommand::Merge {
        shards,
        json,
        csv,
        force,
    }) = &args.merge
    {
        let csv = csv_target(csv.as_deref(), *force)?;
        let out = merge(shards)?;
        if let Some(target) = csv {
            target.write(&csv_text(&out))?;
        }
        return if *json {
            crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
        } else {
            crate::output::stdout(&text(&out))
        };
    }
    let Some(file) = &args.file else {
        return Err(BadInput(
            "alignlab sweep: give an analysis file (alignlab sweep FILE.toml) or `merge SHARD.json…`"
                .into(),
        )
        .into());
    };
    let analysis = crate::load::analysis(file, &args.set)?;
    crate::work::check(&analysis, None, limits).with_context(|| file.display().to_string())?;
    let Analysis::Sweep(scenario) = analysis else {
        return Err(super::wrong_kind(file, "sweep", analysis.kind()));
    };
    if let Some(spec) = &args.shard {
        let shard = ShardSpec::parse(spec).map_err(|e| BadInput(format!("--shard: {e}")))?;
        if args.out.is_some() {
            return Err(BadInput(
                "--out with --shard: figures need the whole sweep; merge the shards first".into(),
            )
            .into());
        }
        let csv = csv_target(args.csv.as_deref(), args.force)?;
        let bar = Bar::new(total_candidates(&scenario.families)?, args.quiet);
        let mut families = Vec::with_capacity(scenario.families.len());
        for f in &scenario.families {
            bar.bar.set_prefix(f.name.clone());
            let cb = |_: usize, _: usize| bar.tick();
            let r = evaluate_shard(&f.definition, shard, Some(&cb))
                .map_err(|e| sweep_error(&f.name, e))?;
            families.push(ShardFamily {
                name: f.name.clone(),
                definition: f.definition.clone(),
                shard: r,
            });
        }
        bar.finish();
        let file = ShardFile {
            analysis: "sweep_shard".into(),
            title: scenario.title.clone(),
            scenario: serde_json::to_value(&scenario)?,
            shard,
            lens: scenario.lens.clone(),
            families,
        };
        if let Some(target) = csv {
            let rows: Vec<(&str, &Evaluation, &str)> = file
                .families
                .iter()
                .flat_map(|f| {
                    f.shard
                        .evaluations
                        .iter()
                        .map(move |e| (f.name.as_str(), e, "candidate"))
                })
                .collect();
            target.write(&csv_of(&rows))?;
        }
        return crate::output::stdout_line(&serde_json::to_string_pretty(&file)?);
    }
    let csv = csv_target(args.csv.as_deref(), args.force)?;
    let staged = super::staged_out(args.out.as_deref(), args.force)?;
    let bar = Bar::new(total_candidates(&scenario.families)?, args.quiet);
    let out = run_with(&scenario, Some(&bar));
    bar.finish();
    let out = out?;
    if let Some(target) = csv {
        target.write(&csv_text(&out))?;
    }
    if let (Some(dir), Some(staged)) = (&args.out, staged) {
        let written = write_figures(&out, staged.path(), "sweep")?;
        staged.commit()?;
        if !args.quiet {
            super::wrote(dir, written.into_iter().map(|f| f.stem));
        }
    }
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text(&out))
    }
}

/// Read shard files and merge them into the unsharded result.
pub fn merge(paths: &[std::path::PathBuf]) -> anyhow::Result<SweepOutput> {
    let mut files: Vec<(String, ShardFile)> = Vec::with_capacity(paths.len());
    for p in paths {
        let text = std::fs::read_to_string(p)
            .map_err(|e| BadInput(format!("cannot read {}: {e}", p.display())))?;
        let f: ShardFile = serde_json::from_str(&text).map_err(|e| {
            BadInput(format!(
                "{}: not a shard of `alignlab sweep --shard I/N` ({e})",
                p.display()
            ))
        })?;
        if f.analysis != "sweep_shard" {
            return Err(BadInput(format!(
                "{}: analysis = {:?}, expected \"sweep_shard\"",
                p.display(),
                f.analysis
            ))
            .into());
        }
        if f.families.is_empty() {
            return Err(BadInput(format!(
                "{}: families = []: a shard holds at least one family",
                p.display()
            ))
            .into());
        }
        files.push((p.display().to_string(), f));
    }
    let Some((first_path, first)) = files.first() else {
        return Err(BadInput("sweep merge: no shard files given".into()).into());
    };
    for (path, f) in &files[1..] {
        let same = f.title == first.title
            && f.lens == first.lens
            && f.families.len() == first.families.len()
            && f.families
                .iter()
                .zip(&first.families)
                .all(|(a, b)| a.name == b.name && a.definition == b.definition);
        if !same {
            let fp = |s: &ShardFile| {
                s.families
                    .iter()
                    .map(|f| f.shard.fingerprint.clone())
                    .collect::<Vec<_>>()
                    .join(",")
            };
            return Err(BadInput(format!(
                "cannot merge shards of different sweeps: {path} (fingerprints {}) is not a shard of the sweep of {first_path} (fingerprints {})",
                fp(f),
                fp(first)
            ))
            .into());
        }
    }
    let mut results = Vec::with_capacity(first.families.len());
    for (k, fam) in first.families.iter().enumerate() {
        let shards: Vec<ShardResult> = files
            .iter()
            .map(|(_, f)| f.families[k].shard.clone())
            .collect();
        let r = merge_shards(&fam.definition, shards).map_err(|e| sweep_error(&fam.name, e))?;
        results.push((fam.name.clone(), r));
    }
    assemble(
        &first.title,
        first.scenario.clone(),
        first.lens.as_ref(),
        results,
    )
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

/// Four significant digits, "—" when not finite.
pub fn num(x: f64) -> String {
    if x.is_finite() {
        format_sig(x, 4)
    } else {
        "—".into()
    }
}

/// The φy bound of an evaluation, ″.
pub fn bound_arcsec(e: &Evaluation) -> f64 {
    e.objectives
        .as_ref()
        .and_then(|o| o.phi_y_bound)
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
pub fn infeasible_counts(r: &SweepResult) -> Vec<(String, usize)> {
    let mut counts: std::collections::BTreeMap<String, usize> = Default::default();
    for e in &r.evaluations {
        for v in &e.violations {
            *counts.entry(v.constraint.clone()).or_default() += 1;
        }
        if e.error.is_some() {
            *counts.entry("error".into()).or_default() += 1;
        }
    }
    counts.into_iter().collect()
}

/// Scheme II's own envelope: one revolution in 360 s at up to 1.5 °/s (paper, Sec. 2.3).
pub const SCHEME_II_TIME_S: f64 = 360.0;
pub const SCHEME_II_RATE_DEG_S: f64 = 1.5;
/// Slack on the time and rate comparisons (a profile that ends at 360.0000001 s is in it).
const ENVELOPE_SLACK: f64 = 1e-6;

fn within_scheme_ii(e: &Evaluation) -> bool {
    e.feasible
        && e.alignment_time_s
            .is_some_and(|t| t <= SCHEME_II_TIME_S * (1.0 + ENVELOPE_SLACK))
        && e.max_rate
            .is_some_and(|w| w <= SCHEME_II_RATE_DEG_S * DEG_PER_S * (1.0 + ENVELOPE_SLACK))
}

/// The best evaluated profile (candidates and refinements) in scheme II's envelope.
pub fn best_within(out: &SweepOutput) -> Option<(&str, &Evaluation)> {
    let mut best: Option<(&str, &Evaluation)> = None;
    for f in &out.families {
        let all = f
            .result
            .evaluations
            .iter()
            .chain(f.result.refinements.iter().map(|r| &r.result.evaluation));
        for e in all.filter(|e| within_scheme_ii(e)) {
            let b = bound_arcsec(e);
            if b.is_finite() && best.is_none_or(|(_, x)| b < bound_arcsec(x)) {
                best = Some((f.name.as_str(), e));
            }
        }
    }
    best
}

/// The table printed on stdout.
pub fn text(out: &SweepOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}", out.title);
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
    }
    let _ = writeln!(
        s,
        "\nBest per family (φy bound 1σ at the end of the alignment)"
    );
    let _ = writeln!(
        s,
        "  {:<24} {:>10} {:>9} {:>12} {:>8}  {:<9} parameters",
        "family", "candidates", "feasible", "φy bound (″)", "T (s)", "from"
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
                format!("infeasible: {}", reasons(e))
            }
        );
    }
    let _ = writeln!(s, "\nInfeasible candidates by violated limit");
    for f in &out.families {
        let counts = infeasible_counts(&f.result);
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
    if let (Some(b), Some(ii)) = (&out.best, reference(out, "scheme_ii")) {
        let (vb, vii) = (
            bound_arcsec(&b.record.evaluation),
            bound_arcsec(&ii.evaluation),
        );
        let _ = writeln!(
            s,
            "\nBest: {} ({}), φy bound {} ″ in {} s; scheme II {} ″ ({}× scheme II's bound)",
            b.family,
            params_text(&b.record.evaluation),
            num(vb),
            num(b.record.evaluation.alignment_time_s.unwrap_or(f64::NAN)),
            num(vii),
            num(vb / vii)
        );
    }
    if let Some(ii) = reference(out, "scheme_ii") {
        let vii = bound_arcsec(&ii.evaluation);
        match best_within(out) {
            Some((fam, e)) => {
                let v = bound_arcsec(e);
                let _ = writeln!(
                    s,
                    "Like for like (at most {SCHEME_II_TIME_S} s at up to {SCHEME_II_RATE_DEG_S} °/s, scheme II's own limits): {fam} ({}), φy bound {} ″ in {} s — {} scheme II's {} ″ ({}×)",
                    params_text(e),
                    num(v),
                    num(e.alignment_time_s.unwrap_or(f64::NAN)),
                    if v < vii { "beats" } else { "does not beat" },
                    num(vii),
                    num(v / vii)
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "Like for like: no evaluated profile ends within {SCHEME_II_TIME_S} s at up to {SCHEME_II_RATE_DEG_S} °/s (scheme II's own limits)"
                );
            }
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
                c.spearman.map_or("—".into(), |v| format!("{v:+.3}"))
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

/// The first line of every CSV the sweep writes (how an earlier one is recognised).
pub const CSV_HEADER_START: &str = "family,source,index,";

/// The `--csv` target, checked before the sweep runs.
fn csv_target(
    path: Option<&Path>,
    force: bool,
) -> anyhow::Result<Option<crate::output::FileTarget>> {
    path.map(|p| crate::output::FileTarget::new(p, CSV_HEADER_START, force))
        .transpose()
}

/// Every evaluated profile (candidates, then refinement results) of every family as CSV.
pub fn csv_text(out: &SweepOutput) -> String {
    let mut rows: Vec<(&str, &Evaluation, &str)> = Vec::new();
    for f in &out.families {
        rows.extend(
            f.result
                .evaluations
                .iter()
                .map(|e| (f.name.as_str(), e, "candidate")),
        );
        rows.extend(
            f.result
                .refinements
                .iter()
                .map(|r| (f.name.as_str(), &r.result.evaluation, "refined")),
        );
    }
    csv_of(&rows)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// How a CSV objective column reads its value (field units).
type ObjectiveColumn = fn(&alignlab_sweep::Objectives) -> Option<f64>;

/// CSV of `(family, evaluation, source)` rows in field units: parameter columns are the
/// union over the families (empty where a family has no such parameter).
fn csv_of(rows: &[(&str, &Evaluation, &str)]) -> String {
    let mut params: Vec<String> = Vec::new();
    for (_, e, _) in rows {
        for p in &e.parameters {
            let (col, _, _) = param_field(&p.name, p.value);
            if !params.contains(&col) {
                params.push(col);
            }
        }
    }
    let objectives: [(&str, ObjectiveColumn); 12] = [
        ("phi_x_bound_arcsec", |o| o.phi_x_bound.map(|v| v / ARCSEC)),
        ("phi_y_bound_arcsec", |o| o.phi_y_bound.map(|v| v / ARCSEC)),
        ("phi_z_bound_arcsec", |o| o.phi_z_bound.map(|v| v / ARCSEC)),
        ("phi_y_initial_bound_arcsec", |o| {
            o.phi_y_initial_bound.map(|v| v / ARCSEC)
        }),
        ("phi_y_characteristic", |o| o.phi_y_characteristic),
        ("phi_y_variance_reduction", |o| o.phi_y_variance_reduction),
        ("som_rank", |o| o.som_rank.map(|r| r as f64)),
        ("som_min_singular_value", |o| o.som_min_singular_value),
        ("som_condition_number", |o| o.som_condition_number),
        ("d_optimality", |o| o.d_optimality),
        ("a_optimality", |o| o.a_optimality),
        ("e_optimality", |o| o.e_optimality),
    ];
    let mut s = String::from("family,source,index,");
    for p in &params {
        let _ = write!(s, "{p},");
    }
    s.push_str("alignment_time_s,max_rate_deg_s,max_acceleration_deg_s2,feasible,reason");
    for (name, _) in &objectives {
        let _ = write!(s, ",{name}");
    }
    s.push('\n');
    let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for (family, e, source) in rows {
        let _ = write!(
            s,
            "{},{source},{},",
            csv_field(family),
            e.index.map_or(String::new(), |i| i.to_string())
        );
        for col in &params {
            let v = e.parameters.iter().find_map(|p| {
                let (c, v, _) = param_field(&p.name, p.value);
                (&c == col).then_some(v)
            });
            let _ = write!(s, "{},", opt(v));
        }
        let _ = write!(
            s,
            "{},{},{},{},{}",
            opt(e.alignment_time_s),
            opt(e.max_rate.map(|v| v / DEG_PER_S)),
            opt(e.max_acceleration.map(|v| v / DEG_PER_S2)),
            e.feasible,
            csv_field(&reasons(e))
        );
        for (_, get) in &objectives {
            let _ = write!(s, ",{}", opt(e.objectives.as_ref().and_then(get)));
        }
        s.push('\n');
    }
    s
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
    for f in &out.families {
        let Some(h) = &f.result.heat_map else {
            continue;
        };
        if h.objective != ObjectiveKind::PhiYBound {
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
            "φy bound (1σ, ″, log colour scale) over the {} grid cells of the {} family; grey cells are infeasible (they break a limit). The best cell is outlined; a dot marks scheme II where it lies on the grid.",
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
                " Scheme II sits at ω₀ = {} °/s, α = {} °/s² (φy bound {}″){}.",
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
                    " The refined optimum, off the grid, is marked: {} (φy bound {}″).",
                    params_text(e),
                    num(bound_arcsec(e))
                );
            }
        }
        figs.push((
            format!("{prefix}-heat-{slug}"),
            caption,
            Figure::heat_map(
                format!("φy bound over the {} family", f.name),
                HeatMap {
                    x_label: axis_label(&h.x_name),
                    y_label: axis_label(&h.y_name),
                    value_label: "φy bound (″)".into(),
                    x: h.x_values.iter().map(|v| v * sx).collect(),
                    y: h.y_values.iter().map(|v| v * sy).collect(),
                    values,
                    color_scale: Scale::Log,
                    best: BestCell::Min,
                    marks,
                },
            )
            .with_size(1000, 720),
        ));
    }

    // Alignment time against φy bound, every feasible candidate, with the Pareto front.
    let mut plot = ScatterPlot::new("alignment time T (s)", "φy bound (″)");
    plot.y_scale = Scale::Log;
    let mut front: Vec<(f64, f64)> = Vec::new();
    for f in &out.families {
        let pts: Vec<(f64, f64)> = f
            .result
            .evaluations
            .iter()
            .filter(|e| e.feasible)
            .filter_map(|e| Some((e.alignment_time_s?, bound_arcsec(e))))
            .collect();
        plot = plot.with_set(f.name.clone(), pts);
        front.extend(f.result.pareto_front.iter().filter_map(|&i| {
            let e = f.result.evaluations.get(i)?;
            Some((e.alignment_time_s?, bound_arcsec(e)))
        }));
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
    figs.push((
        format!("{prefix}-pareto"),
        "Alignment time against the φy bound (1σ, log scale) of every feasible candidate, with the Pareto front over all families (no profile is both faster and more accurate than a point on it) and the reference profiles marked.".into(),
        Figure::scatter("Alignment time vs φy bound", plot).with_size(1000, 650),
    ));

    // ω(t) and bound-versus-time: the best of each family beside the references.
    let mut rate = Panel::new("t (s)", "ω (°/s)").with_title("commanded rate ω(t)");
    let mut bound = Panel::new("t (s)", "φy bound (″)")
        .with_title("φy bound from the samples up to t")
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
        bound = bound.with_series(curve_series(&label, b, |p| p.phi_y_bound / ARCSEC));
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
            curve_series(&label, r, |p| p.phi_y_bound / ARCSEC)
                .with_style(LineStyle::Dashed)
                .with_color(color),
        );
    }
    figs.push((
        format!("{prefix}-curves"),
        format!(
            "Left: ω(t) of the best profile{} (solid) and of the reference profiles (dashed). Right: the φy bound (1σ) from the samples up to t, log scale; the legend gives the final bound.",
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
