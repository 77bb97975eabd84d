//! `alignlab filter`: Table 3 and Figs. 7-11 (the Kalman-filter simulations of Sec. 4).

use crate::csv::{Cell, Csv};
use crate::load::BadInput;
use alignlab_filter::{
    FilterError, FrameSummary, HeldValue, History, MonteCarloConfig, SchemeFrame, SchemeReport,
    StateMap, StateSeries, TargetReport, TransportFrame, analyze_for,
};
use alignlab_model::State;
use alignlab_report::{
    Envelope, EnvelopeStyle, Figure, LineChart, Panel, Series, SharedY, format_rel_diff,
};
use alignlab_scenario::FilterScenario;
use anyhow::Context as _;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The JSON document of `alignlab filter --json` (SI units, maps from state name).
#[derive(Debug, Serialize, JsonSchema)]
pub struct FilterOutput {
    /// Always "filter".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity every scheme's target numbers are about (top-level `target`, default
    /// the platform azimuth φy).
    pub target: alignlab_model::Target,
    /// The resolved scenario (with `--runs` applied).
    pub scenario: FilterScenario,
    /// One result per scheme, in file order.
    pub schemes: Vec<SchemeResult>,
    /// The gyro-axes frame diagnostics, per truth premise.
    pub frames: Vec<PremiseFrame>,
    /// Run 0 of every scheme against time (file order), SI.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub histories: Vec<HistoryOutput>,
    /// The noise-density fit to the paper's errors, when the file asks for one
    /// (`[filter.noise_fit]`); the study above then ran at the fitted density.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise_fit: Option<NoiseFitOutput>,
    /// The Monte Carlo RMS error of every scheme's estimated states against time (file
    /// order), SI.
    pub mc_rms_histories: Vec<SeriesOutput>,
    /// The Cramér-Rao bound (1σ) of every scheme's estimated states against time (file
    /// order), SI.
    pub bound_histories: Vec<SeriesOutput>,
    /// The SI unit of each quantity and the factor to its field unit.
    pub units: super::Units,
}

/// The fitted white-noise density and what it was fitted to (SI).
#[derive(Debug, Serialize, JsonSchema)]
pub struct NoiseFitOutput {
    /// The fitted state.
    #[schemars(with = "State")]
    pub state: &'static str,
    /// The schemes fitted, in the fit's order.
    pub schemes: Vec<String>,
    /// The angle random walk of the file, at which the unit bounds were first computed,
    /// rad/√s.
    pub file_density: f64,
    /// Density, interval, printed errors, unit bounds and the proportionality check.
    #[serde(flatten)]
    pub fit: alignlab_filter::NoiseFit,
    /// The fitted state's bound of each fitted scheme at the fitted density (SI).
    pub bounds_at_fit: Vec<f64>,
}

/// Run 0 of one scheme, step by step (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct HistoryOutput {
    /// The scheme's name.
    pub scheme: String,
    /// t₀ = 0, t₁, …, s.
    pub times_s: Vec<f64>,
    /// Per estimated state (Eq. 18 order): its series at `times_s`.
    pub states: super::Ordered<StateHistory>,
}

/// One value per estimated state and time, for one scheme (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SeriesOutput {
    /// The scheme's name.
    pub scheme: String,
    /// t₀ = 0, t₁, …, s (the times of `histories`).
    pub times_s: Vec<f64>,
    /// Per estimated state (the model's order): its values at `times_s`.
    pub states: super::Ordered<Vec<f64>>,
}

impl SeriesOutput {
    fn new(s: &StateSeries) -> Self {
        Self {
            scheme: s.scheme.clone(),
            times_s: s.times.clone(),
            states: super::Ordered(
                s.states
                    .iter()
                    .zip(&s.values)
                    .map(|(n, v)| ((*n).to_owned(), v.clone()))
                    .collect(),
            ),
        }
    }
}

/// One state's series of one run.
#[derive(Debug, Serialize, JsonSchema)]
pub struct StateHistory {
    /// The filter's estimate.
    pub estimate: Vec<f64>,
    /// The filter's 1σ.
    pub sigma: Vec<f64>,
    /// The true value (in the scheme's frame).
    pub truth: Vec<f64>,
    /// estimate − truth.
    pub error: Vec<f64>,
}

impl HistoryOutput {
    fn new(h: &History) -> Self {
        let states = h
            .states
            .iter()
            .enumerate()
            .map(|(i, name)| {
                (
                    (*name).to_owned(),
                    StateHistory {
                        estimate: h.estimate[i].clone(),
                        sigma: h.sigma[i].clone(),
                        truth: h.truth[i].clone(),
                        error: h.estimate[i]
                            .iter()
                            .zip(&h.truth[i])
                            .map(|(e, t)| e - t)
                            .collect(),
                    },
                )
            })
            .collect();
        Self {
            scheme: h.scheme.clone(),
            times_s: h.times.clone(),
            states: super::Ordered(states),
        }
    }
}

/// One scheme's result.
#[derive(Debug, Serialize, JsonSchema)]
pub struct SchemeResult {
    /// The truth premise it ran against.
    pub transport_frame: TransportFrame,
    /// The filter crate's numbers (name, states, single_run_error, mc_rms, mc_mean, mc_std,
    /// filter_sigma, bound, nees, consider, variance_reduction, linear_prediction).
    #[serde(flatten)]
    pub report: SchemeReport,
    /// The paper's Table 3 errors, if the file gives them.
    pub paper_error: StateMap,
}

/// The gyro-axes frame diagnostics of one truth premise.
#[derive(Debug, Serialize, JsonSchema)]
pub struct PremiseFrame {
    /// The truth premise.
    pub transport_frame: TransportFrame,
    /// θ, the residuals and the model mismatch of the virtual frame.
    #[serde(flatten)]
    pub frame: FrameSummary,
}

/// Results and the single-run histories (run 0 of every scheme, file order).
#[derive(Debug)]
pub struct FilterRun {
    /// The numbers.
    pub output: FilterOutput,
    /// Run 0 of each scheme, step by step.
    pub histories: Vec<History>,
}

fn filter_error(premise: TransportFrame, e: FilterError) -> anyhow::Error {
    let msg = format!("filter (truth premise {}): {e}", premise_name(premise));
    match e {
        FilterError::InvalidValue { .. }
        | FilterError::InvalidCount { .. }
        | FilterError::InvalidScheme { .. }
        | FilterError::MissingEarlierRun { .. }
        | FilterError::MeasurementCount { .. }
        | FilterError::WrongLength { .. }
        | FilterError::WrongModel { .. }
        | FilterError::MissingState { .. }
        | FilterError::Model(_) => BadInput(msg).into(),
        // The file was checked on the first Monte Carlo run; another run breaking down is
        // still the noise and priors (nothing else makes P indefinite).
        FilterError::NotPositiveDefinite { .. } | FilterError::NonFinite { .. } => {
            BadInput(format!(
                "{msg}: filter.noise_sigma_deg_h (or filter.noise.arw_deg_rt_h) and \
                 filter.prior_sigma are further apart than the filter's double precision \
                 holds; raise the noise or narrow the priors"
            ))
            .into()
        }
        _ => anyhow::anyhow!(msg),
    }
}

/// Run every scheme of a resolved filter analysis; `runs` overrides the Monte Carlo size.
/// Schemes with the same truth premise run together on the same data (file order kept).
pub fn run(scenario: &FilterScenario, runs: Option<usize>) -> anyhow::Result<FilterRun> {
    run_with(scenario, runs, &|| {})
}

/// [`run`], telling the observer the progress of the Monte Carlo runs (the CLI draws a bar
/// on stderr: only on a terminal, and only once the run has taken a second); nothing is told
/// when `quiet`.
pub fn run_with_progress(
    scenario: &FilterScenario,
    runs: Option<usize>,
    quiet: bool,
) -> anyhow::Result<FilterRun> {
    use std::sync::atomic::{AtomicU64, Ordering};
    if quiet {
        return run(scenario, runs);
    }
    let per_group = runs.unwrap_or(scenario.monte_carlo.runs);
    let total = per_group.saturating_mul(scenario.groups().len()) as u64;
    let done = AtomicU64::new(0);
    let tick = || {
        crate::observe::progress(crate::observe::Progress {
            task: "Monte Carlo",
            unit: "runs",
            done: done.fetch_add(1, Ordering::Relaxed) + 1,
            total,
        });
    };
    let out = run_with(scenario, runs, &tick);
    crate::observe::progress_done();
    out
}

/// `scenario` with `runs` (if given) as its Monte Carlo size.
fn with_runs(scenario: &FilterScenario, runs: Option<usize>) -> anyhow::Result<FilterScenario> {
    let mut scenario = scenario.clone();
    if let Some(n) = runs {
        if n == 0 || n > 100_000_000 {
            return Err(
                BadInput(format!("--runs = {n}: expected 1 to 1e8 Monte Carlo runs")).into(),
            );
        }
        scenario.monte_carlo.runs = n;
    }
    Ok(scenario)
}

/// The scenario the study runs (the fitted noise density when the file asks for a fit) and
/// the fit.
fn fitted(
    mut scenario: FilterScenario,
) -> anyhow::Result<(FilterScenario, Option<NoiseFitOutput>)> {
    let noise_fit = match &scenario.noise_fit {
        None => None,
        Some(spec) => {
            let fit = fit_noise(&scenario, spec)?;
            // The study runs at the fitted density (white noise, as the fit assumes).
            let noise = alignlab_model::GyroNoise::white(fit.fit.density)
                .map_err(|e| BadInput(format!("filter.noise_fit: fitted density: {e}")))?;
            scenario.noise = noise;
            scenario.noise_sigma = noise.sample_sigma(scenario.sample_interval_s);
            Some(fit)
        }
    };
    Ok((scenario, noise_fit))
}

/// Where the Monte Carlo of a study comes from.
enum MonteCarlo {
    /// Run it.
    Run,
    /// The parts of its shards, per truth premise (in [`FilterScenario::groups`] order), each
    /// in shard order.
    Parts(Vec<Vec<alignlab_filter::MonteCarloPart>>),
}

fn run_with(
    scenario: &FilterScenario,
    runs: Option<usize>,
    tick: &(dyn Fn() + Sync),
) -> anyhow::Result<FilterRun> {
    study(with_runs(scenario, runs)?, MonteCarlo::Run, tick)
}

fn study(
    scenario: FilterScenario,
    monte_carlo: MonteCarlo,
    tick: &(dyn Fn() + Sync),
) -> anyhow::Result<FilterRun> {
    let (scenario, noise_fit) = fitted(scenario)?;
    let mc: MonteCarloConfig = scenario.monte_carlo;
    let mut parts = match monte_carlo {
        MonteCarlo::Run => None,
        MonteCarlo::Parts(p) => Some(p.into_iter()),
    };
    let n = scenario.schemes.len();
    type Slot = (SchemeResult, History, SeriesOutput, SeriesOutput);
    let mut results: Vec<Option<Slot>> = (0..n).map(|_| None).collect();
    let mut frames = Vec::new();
    for (premise, idx) in scenario.groups() {
        let sim = scenario.simulation(premise);
        let schemes: Vec<_> = idx
            .iter()
            .map(|&i| scenario.schemes[i].scheme.clone())
            .collect();
        let a = match parts.as_mut() {
            None => analyze_for(&sim, &schemes, &mc, &scenario.target, tick),
            Some(p) => {
                let p = p
                    .next()
                    .context("the shards hold a part for every truth premise (checked)")?;
                alignlab_filter::analyze_parts(&sim, &schemes, &mc, &scenario.target, p)
            }
        }
        .map_err(|e| filter_error(premise, e))?;
        let series = a.mc_rms_histories.iter().zip(&a.bound_histories);
        for (((&i, report), history), (rms, bound)) in idx
            .iter()
            .zip(a.report.schemes)
            .zip(a.histories)
            .zip(series)
        {
            results[i] = Some((
                SchemeResult {
                    transport_frame: premise,
                    report,
                    paper_error: scenario.schemes[i].paper_error.clone(),
                },
                history,
                SeriesOutput::new(rms),
                SeriesOutput::new(bound),
            ));
        }
        frames.push(PremiseFrame {
            transport_frame: premise,
            frame: a.report.frame,
        });
    }
    let mut schemes = Vec::with_capacity(n);
    let mut histories = Vec::with_capacity(n);
    let mut mc_rms_histories = Vec::with_capacity(n);
    let mut bound_histories = Vec::with_capacity(n);
    for (r, h, rms, bound) in results.into_iter().flatten() {
        schemes.push(r);
        histories.push(h);
        mc_rms_histories.push(rms);
        bound_histories.push(bound);
    }
    let units = super::Units::of(&scenario.model);
    Ok(FilterRun {
        output: FilterOutput {
            analysis: "filter",
            alignlab_version: super::VERSION,
            model: scenario.model,
            target: scenario.target.clone(),
            scenario,
            schemes,
            frames,
            histories: histories.iter().map(HistoryOutput::new).collect(),
            noise_fit,
            mc_rms_histories,
            bound_histories,
            units,
        },
        histories,
    })
}

/// The document of `alignlab filter FILE --shard I/N`: the Monte Carlo parts of one shard,
/// for every truth premise of the study (SI units; floats printed exactly).
#[derive(Debug, Serialize, Deserialize, JsonSchema)]
pub struct FilterShard {
    /// Always "filter_shard".
    pub analysis: String,
    /// The alignlab version that wrote the shard.
    pub alignlab_version: String,
    /// The analysis title.
    pub title: String,
    /// The fingerprint of the resolved analysis ([`fingerprint`]): a merge checks it
    /// against the file it is given.
    pub fingerprint: String,
    /// Which shard: I (1-based).
    pub index: usize,
    /// Of N.
    pub count: usize,
    /// Monte Carlo runs of the whole study.
    pub runs: usize,
    /// Per truth premise, in the study's order: its part of the Monte Carlo.
    pub groups: Vec<FilterShardGroup>,
}

/// One truth premise of a [`FilterShard`].
#[derive(Debug, Serialize, Deserialize, JsonSchema)]
pub struct FilterShardGroup {
    /// The truth premise (`platform` or `gyro_axes`).
    pub transport_frame: String,
    /// The shard's runs of this premise's schemes.
    pub part: alignlab_filter::MonteCarloPart,
}

/// The fingerprint of a resolved filter analysis (its JSON and the alignlab version): the
/// shards of one study share it.
#[must_use]
pub fn fingerprint(scenario: &FilterScenario) -> String {
    let json = serde_json::to_string(scenario).unwrap_or_default();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in concat!("alignlab-filter/", env!("CARGO_PKG_VERSION"), "/")
        .bytes()
        .chain(json.bytes())
    {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Parse a `--shard I/N` spec for a Monte Carlo of `runs` runs.
///
/// # Errors
/// Not `I/N` with 1 ≤ I ≤ N, or more shards than the Monte Carlo has blocks of runs.
pub fn shard_spec(spec: &str, runs: usize) -> anyhow::Result<(usize, usize)> {
    let s =
        alignlab_sweep::ShardSpec::parse(spec).map_err(|e| BadInput(format!("--shard: {e}")))?;
    let blocks = alignlab_filter::run_blocks(runs).len();
    if s.count > blocks {
        return Err(BadInput(format!(
            "--shard {spec}: a Monte Carlo of {runs} runs has {blocks} blocks of runs and a shard holds whole blocks (their sums keep the merge exact): at most {blocks} shards"
        ))
        .into());
    }
    Ok((s.index, s.count))
}

/// `alignlab filter FILE --shard I/N`: the Monte Carlo runs of shard I of N, for every
/// truth premise; `runs` overrides the Monte Carlo size (the merge must be given the same).
///
/// # Errors
/// As [`run`]; a shard spec out of range.
pub fn shard(
    scenario: &FilterScenario,
    runs: Option<usize>,
    spec: &str,
    quiet: bool,
) -> anyhow::Result<FilterShard> {
    use std::sync::atomic::{AtomicU64, Ordering};
    let scenario = with_runs(scenario, runs)?;
    let (index, count) = shard_spec(spec, scenario.monte_carlo.runs)?;
    let print = fingerprint(&scenario);
    let title = scenario.title.clone();
    let (scenario, _) = fitted(scenario)?;
    let mc = scenario.monte_carlo;
    let blocks = alignlab_filter::shard_blocks(mc.runs, index, count)
        .map_err(|e| BadInput(format!("--shard {spec}: {e}")))?;
    let mine: usize = alignlab_filter::run_blocks(mc.runs)[blocks]
        .iter()
        .map(|(a, b)| b - a)
        .sum();
    let total = (mine * scenario.groups().len()) as u64;
    let done = AtomicU64::new(0);
    let tick = || {
        if !quiet {
            crate::observe::progress(crate::observe::Progress {
                task: "Monte Carlo",
                unit: "runs",
                done: done.fetch_add(1, Ordering::Relaxed) + 1,
                total,
            });
        }
    };
    let mut groups = Vec::new();
    for (premise, idx) in scenario.groups() {
        let sim = scenario.simulation(premise);
        let schemes: Vec<_> = idx
            .iter()
            .map(|&i| scenario.schemes[i].scheme.clone())
            .collect();
        let part = alignlab_filter::monte_carlo_shard(
            &sim,
            &schemes,
            &mc,
            &scenario.target,
            index,
            count,
            &tick,
        )
        .map_err(|e| filter_error(premise, e))?;
        let finite = part.outcomes.iter().flatten().all(|o| {
            o.error.iter().chain(&o.variance).all(|v| v.is_finite())
                && [o.nees, o.target_error, o.target_variance]
                    .iter()
                    .all(|v| v.is_finite())
        }) && part
            .sums
            .iter()
            .flatten()
            .flatten()
            .flatten()
            .all(|v| v.is_finite());
        if !finite {
            return Err(BadInput(format!(
                "filter (truth premise {}): a Monte Carlo run of shard {index}/{count} left the finite numbers; a JSON shard cannot hold it (run the study unsharded to see where)",
                premise_name(premise)
            ))
            .into());
        }
        groups.push(FilterShardGroup {
            transport_frame: premise_name(premise).to_owned(),
            part,
        });
    }
    if !quiet {
        crate::observe::progress_done();
    }
    Ok(FilterShard {
        analysis: "filter_shard".into(),
        alignlab_version: super::VERSION.into(),
        title,
        fingerprint: print,
        index,
        count,
        runs: mc.runs,
        groups,
    })
}

/// Read the filter shard at `path`.
///
/// # Errors
/// Unreadable, truncated or not a filter shard: one line naming the file.
pub fn read_shard(path: &Path) -> anyhow::Result<FilterShard> {
    let f = std::fs::File::open(path)
        .map_err(|e| BadInput(format!("cannot read {}: {e}", path.display())))?;
    let s: FilterShard = serde_json::from_reader(std::io::BufReader::with_capacity(1 << 16, f))
        .map_err(|e| {
            BadInput(format!(
                "{}: not a shard of `alignlab filter --shard I/N` ({e})",
                path.display()
            ))
        })?;
    if s.analysis != "filter_shard" {
        return Err(BadInput(format!(
            "{}: analysis = {:?}, expected \"filter_shard\"",
            path.display(),
            s.analysis
        ))
        .into());
    }
    Ok(s)
}

/// Why the filter shard at `path` is not shard `i` of `n` of the study `scenario` (with
/// `runs`), `None` when it is.
#[must_use]
pub fn shard_problem(
    path: &Path,
    scenario: &FilterScenario,
    runs: Option<usize>,
    i: usize,
    n: usize,
) -> Option<String> {
    let ours = with_runs(scenario, runs).map(|s| fingerprint(&s));
    match (read_shard(path), ours) {
        (Err(e), _) | (_, Err(e)) => Some(format!("damaged ({e:#})")),
        (Ok(s), Ok(fp)) if s.fingerprint != fp => Some("a shard of another analysis".into()),
        (Ok(s), _) if s.index != i || s.count != n => {
            Some(format!("holds shard {}/{}", s.index, s.count))
        }
        _ => None,
    }
}

/// `alignlab filter merge FILE SHARD…`: the study of `scenario` (with `runs`) from the
/// Monte Carlo shards at `paths`, bit for bit the unsharded run.
///
/// # Errors
/// Unreadable or foreign shards (another analysis, another run count or N), shards missing
/// or given twice (named), and the errors of [`run`].
pub fn merge(
    scenario: &FilterScenario,
    runs: Option<usize>,
    paths: &[PathBuf],
) -> anyhow::Result<FilterRun> {
    let scenario = with_runs(scenario, runs)?;
    let ours = fingerprint(&scenario);
    if paths.is_empty() {
        return Err(BadInput("filter merge: no shard files given".into()).into());
    }
    let mut shards: Vec<(PathBuf, FilterShard)> = Vec::with_capacity(paths.len());
    for p in paths {
        let s = read_shard(p)?;
        if s.fingerprint != ours {
            return Err(BadInput(format!(
                "{}: a shard of another analysis (fingerprint {} ≠ {ours}: another file, --set, --runs or alignlab version; {} ran {} runs)",
                p.display(),
                s.fingerprint,
                s.title,
                s.runs
            ))
            .into());
        }
        shards.push((p.clone(), s));
    }
    let n = shards[0].1.count;
    let mut seen: Vec<Option<&Path>> = vec![None; n];
    for (p, s) in &shards {
        if s.count != n {
            return Err(BadInput(format!(
                "{} is shard {}/{} but {} is of {n} shards: every shard of a merge is of the same N",
                p.display(),
                s.index,
                s.count,
                shards[0].0.display()
            ))
            .into());
        }
        match seen.get_mut(s.index.wrapping_sub(1)) {
            Some(Some(other)) => {
                return Err(BadInput(format!(
                    "shard {}/{n} given twice: {} and {}",
                    s.index,
                    other.display(),
                    p.display()
                ))
                .into());
            }
            Some(slot) => *slot = Some(p),
            None => {
                return Err(BadInput(format!(
                    "{}: shard {}/{n} is not a shard of 1…{n}",
                    p.display(),
                    s.index
                ))
                .into());
            }
        }
    }
    let absent: Vec<usize> = (1..=n).filter(|i| seen[i - 1].is_none()).collect();
    if !absent.is_empty() {
        return Err(BadInput(format!(
            "shard{} {} of {n} {} missing ({} of {n} given)",
            if absent.len() == 1 { "" } else { "s" },
            super::plan::array_spec(&absent),
            if absent.len() == 1 { "is" } else { "are" },
            shards.len()
        ))
        .into());
    }
    shards.sort_by_key(|(_, s)| s.index);
    let premises = scenario.groups();
    let mut parts: Vec<Vec<alignlab_filter::MonteCarloPart>> =
        premises.iter().map(|_| Vec::with_capacity(n)).collect();
    for (p, s) in shards {
        let names: Vec<&str> = s
            .groups
            .iter()
            .map(|g| g.transport_frame.as_str())
            .collect();
        let want: Vec<&str> = premises.iter().map(|(t, _)| premise_name(*t)).collect();
        if names != want {
            return Err(BadInput(format!(
                "{}: its truth premises {names:?} are not the study's {want:?}",
                p.display()
            ))
            .into());
        }
        for (slot, g) in parts.iter_mut().zip(s.groups) {
            slot.push(g.part);
        }
    }
    study(scenario, MonteCarlo::Parts(parts), &|| {})
}

/// The bound of `spec.state` of each fitted scheme at the white-noise density `density`
/// (covariance analysis only, each scheme with its truth premise and the schemes of that
/// premise that run before it).
fn fit_bounds(
    scenario: &FilterScenario,
    spec: &alignlab_scenario::filter::NoiseFitSpec,
    density: f64,
) -> anyhow::Result<Vec<f64>> {
    let mut sc = scenario.clone();
    sc.noise = alignlab_model::GyroNoise::white(density)
        .map_err(|e| BadInput(format!("filter.noise_fit: density: {e}")))?;
    sc.noise_sigma = sc.noise.sample_sigma(sc.sample_interval_s);
    let mut out = vec![f64::NAN; spec.schemes.len()];
    for (premise, idx) in sc.groups() {
        let sim = sc.simulation(premise);
        let schemes: Vec<_> = idx.iter().map(|&i| sc.schemes[i].scheme.clone()).collect();
        let b = alignlab_filter::bounds(&sim, &schemes).map_err(|e| filter_error(premise, e))?;
        for (k, &want) in spec.schemes.iter().enumerate() {
            if let Some(j) = idx.iter().position(|&i| i == want) {
                let set = schemes[j]
                    .state_set(sim.model.states())
                    .map_err(|e| filter_error(premise, e))?;
                let p = set
                    .iter()
                    .position(|s| s == spec.state)
                    .context("a fitted scheme estimates the fitted state (checked at load)")?;
                out[k] = b[j].final_covariance[(p, p)].sqrt();
            }
        }
    }
    Ok(out)
}

/// Largest departure from proportionality (Eq. F1) for which the closed-form fit stands.
const PROPORTIONAL_TOLERANCE: f64 = 0.01;

/// Fit the white-noise density to the paper's errors (the filter crate's `noise_fit`),
/// from the unit bounds at the file's density, and check Eq. F1 by recomputing the bounds
/// at the fitted density.
fn fit_noise(
    scenario: &FilterScenario,
    spec: &alignlab_scenario::filter::NoiseFitSpec,
) -> anyhow::Result<NoiseFitOutput> {
    let n0 = scenario.noise.angle_random_walk();
    let b0 = fit_bounds(scenario, spec, n0)?;
    let errors: Vec<f64> = spec
        .schemes
        .iter()
        .map(|&i| {
            scenario.schemes[i]
                .paper_error
                .get(spec.state.name())
                .unwrap_or(f64::NAN)
        })
        .collect();
    let unit: Vec<f64> = b0.iter().map(|b| b / n0).collect();
    let mut fit = alignlab_filter::fit_density(&errors, &unit)
        .map_err(|e| BadInput(format!("filter.noise_fit: {e}")))?;
    let at_fit = fit_bounds(scenario, spec, fit.density)?;
    fit.proportionality = Some(
        at_fit
            .iter()
            .zip(&unit)
            .map(|(b, c)| (b / (c * fit.density) - 1.0).abs())
            .fold(0.0, f64::max),
    );
    // Where the bounds are not proportional to N (the prior's information), maximise the
    // likelihood with the bounds themselves (Eqs. F5, F6).
    if fit
        .proportionality
        .is_some_and(|p| p > PROPORTIONAL_TOLERANCE)
    {
        fit = alignlab_filter::noise_fit::refine_density(&fit, &mut |n| {
            fit_bounds(scenario, spec, n)
        })?;
    }
    let at_fit = fit_bounds(scenario, spec, fit.density)?;
    Ok(NoiseFitOutput {
        state: spec.state.name(),
        schemes: spec
            .schemes
            .iter()
            .map(|&i| scenario.schemes[i].scheme.name.clone())
            .collect(),
        file_density: n0,
        fit,
        bounds_at_fit: at_fit,
    })
}

/// How a truth premise is called in tables.
pub fn premise_name(p: TransportFrame) -> &'static str {
    match p {
        TransportFrame::Platform => "Eqs. 9-12 hold in the platform frame",
        TransportFrame::GyroAxes => "Eqs. 9-12 hold in the gyro-axes frame",
    }
}

/// How a filter frame is called in tables.
pub fn frame_name(f: SchemeFrame) -> &'static str {
    match f {
        SchemeFrame::Platform => "platform frame",
        SchemeFrame::GyroAxes => "gyro-axes (virtual) frame",
    }
}

/// The misalignments, Table 3's columns.
pub const MISALIGNMENTS: [State; 3] = [State::PhiX, State::PhiY, State::PhiZ];

/// A value of `map` for `state` in its display unit (″, ppm, °/h), NaN when absent.
pub fn display(map: &StateMap, state: State) -> f64 {
    map.get(state.name())
        .map_or(f64::NAN, |v| v / state.kind().display_unit().to_si())
}

/// `x` `%g` style to four significant digits, "—" when not finite.
pub fn num(x: f64) -> String {
    crate::fmt::g_or_dash(x)
}

/// What the scheme holds its left-out states at, in words.
pub fn held_text(s: &alignlab_scenario::filter::FilterScheme, states: &[State]) -> String {
    let set: Vec<State> = s.scheme.estimated.clone();
    let left_out: Vec<State> = states
        .iter()
        .copied()
        .filter(|st| !set.contains(st))
        .collect();
    if left_out.is_empty() {
        return format!("all {} states estimated", states.len());
    }
    left_out
        .iter()
        .map(|&st| {
            let v = match s.scheme.held_value(st) {
                HeldValue::Zero => "0".to_owned(),
                HeldValue::PriorMean => "the prior mean".to_owned(),
                HeldValue::Value(v) => format!(
                    "{} {}",
                    num(v / st.kind().display_unit().to_si()),
                    st.kind().display_unit().symbol()
                ),
                HeldValue::FromScheme(n) => format!("scheme {n}'s estimate"),
            };
            format!("{} = {v}", st.symbol())
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The table printed on stdout.
pub fn text(r: &FilterOutput) -> String {
    let s = &r.scenario;
    let mut out = String::new();
    let _ = writeln!(out, "{}", s.title);
    let _ = writeln!(out, "model {}, target {}", r.model.name(), r.target.label());
    let _ = writeln!(
        out,
        "latitude {}°, {} s at Δt = {} s, noise {} °/h (1σ), {} Monte Carlo runs (seed {}{}), truth premise: {}",
        num(s.latitude_deg),
        num(s.duration_s),
        num(s.sample_interval_s),
        num(s.noise_sigma / alignlab_model::units::DEG_PER_H),
        s.monte_carlo.runs,
        s.monte_carlo.seed,
        if s.monte_carlo.randomize_prior {
            ", prior mean drawn per run"
        } else {
            ", fixed prior mean"
        },
        premise_name(s.transport_frame)
    );
    // The paper's columns only where the file is the paper's (another file carries no paper
    // values; see `load`).
    let compare = r.schemes.iter().any(|res| !res.paper_error.0.is_empty());
    let mut below_interval = false;
    for (spec, res) in s.schemes.iter().zip(&r.schemes) {
        let rep = &res.report;
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "Scheme {} — {} states, {}; truth: {}",
            rep.name,
            rep.states.len(),
            frame_name(rep.frame),
            premise_name(res.transport_frame)
        );
        let _ = writeln!(out, "  left out: {}", held_text(spec, s.model.states()));
        let mut header = format!(
            "  {:<4} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "(″)", "single", "MC RMS", "MC mean", "filter σ", "bound σ"
        );
        if compare {
            let _ = write!(header, " {:>10} {:>10}", "paper", "RMS/paper");
        }
        let _ = writeln!(out, "{header}");
        for st in MISALIGNMENTS {
            let paper = display(&res.paper_error, st);
            let rms = display(&rep.mc_rms, st);
            let mut line = format!(
                "  {:<4} {:>10} {:>10} {:>10} {:>10} {:>10}",
                st.symbol(),
                num(display(&rep.single_run_error, st)),
                num(rms),
                num(display(&rep.mc_mean, st)),
                num(display(&rep.filter_sigma, st)),
                num(display(&rep.bound, st)),
            );
            if compare {
                let _ = write!(
                    line,
                    " {:>10} {:>10}",
                    num(paper),
                    if paper.is_finite() {
                        format_rel_diff(rms, paper, 1)
                    } else {
                        "—".into()
                    }
                );
            }
            let _ = writeln!(out, "{line}");
        }
        let nees = &rep.nees;
        below_interval |= nees.mean < nees.lower;
        let _ = writeln!(
            out,
            "  NEES {} over {} runs, 95 % interval {} … {} ({} states): {}",
            num(nees.mean),
            nees.runs,
            num(nees.lower),
            num(nees.upper),
            nees.states,
            if nees.consistent() {
                "consistent"
            } else {
                "NOT consistent"
            }
        );
        let _ = writeln!(out, "  {}", target_text(&rep.target));
        for line in budget_text(&rep.target) {
            let _ = writeln!(out, "    {line}");
        }
    }
    if below_interval && !s.monte_carlo.randomize_prior {
        let _ = writeln!(out);
        let _ = writeln!(
            out,
            "NEES below its interval: every run starts from the same prior mean \
             (filter.monte_carlo.randomize_prior = false, as the paper's single simulation), so \
             the initial error is one fixed vector, not a draw from the prior, and a filter \
             whose model is right sits below the χ² interval (conservative, not \
             overconfident); --set filter.monte_carlo.randomize_prior=true gives the textbook \
             consistency check."
        );
    }
    out
}

/// "estimable", "prior-limited" or "held by the scheme" for a scheme's target.
#[must_use]
pub fn target_status(t: &TargetReport) -> &'static str {
    match t.estimable {
        None => "held by the scheme",
        Some(true) => "estimable",
        Some(false) => "prior-limited",
    }
}

/// One line on a scheme's target: its numbers in its unit and whether it is estimable.
#[must_use]
pub fn target_text(t: &TargetReport) -> String {
    let unit = t.target.display_unit();
    let v = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| num(unit.from_si(x)));
    if !t.held.is_empty() {
        let held: Vec<&str> = t.held.iter().map(|s| s.symbol()).collect();
        return format!(
            "target {}: not estimated (the scheme holds {})",
            t.target.symbol(),
            held.join(", ")
        );
    }
    let nees = t.nees.as_ref().map_or_else(String::new, |n| {
        format!(
            ", NEES {} (95 % {} … {}, 1 dof): {}",
            num(n.mean),
            num(n.lower),
            num(n.upper),
            if n.consistent() {
                "consistent"
            } else {
                "NOT consistent"
            }
        )
    });
    format!(
        "target {} ({}): single {}, MC RMS {}, MC mean {}, filter σ {}, bound σ {}{}; {}{}",
        t.target.symbol(),
        unit.symbol(),
        v(t.single_run_error),
        v(t.mc_rms),
        v(t.mc_mean),
        v(t.filter_sigma),
        v(t.bound),
        nees,
        target_status(t),
        if t.prior_limited {
            " (not estimable from the outputs: the bound is the prior's along the null direction)"
        } else {
            ""
        }
    )
}

/// The lines of a scheme's error budget of its target (none when the scheme holds a term of
/// it): each source group's share of σ², its largest contributors with √share in the
/// target's unit, the sum check, and the held states' consider terms beside the bound.
#[must_use]
pub fn budget_text(t: &TargetReport) -> Vec<String> {
    use alignlab_filter::BudgetSource;
    let Some(b) = &t.budget else {
        return Vec::new();
    };
    let unit = t.target.display_unit();
    let root = |v: f64| num(unit.from_si(v.max(0.0).sqrt()));
    let pct = |f: f64| format!("{} %", num(100.0 * f));
    let symbol = |name: &str| {
        let state = State::catalogue().iter().find(|s| s.name() == name);
        let output = [alignlab_model::Output::DIx, alignlab_model::Output::DIz]
            .into_iter()
            .find(|o| o.name() == name);
        state
            .map(|s| s.symbol())
            .or(output.map(|o| o.symbol()))
            .unwrap_or(name)
            .to_owned()
    };
    let mut out = vec![format!(
        "error budget of σ²({}) ({}: √share, % of σ²):",
        t.target.symbol(),
        unit.symbol()
    )];
    for (source, label) in [
        (BudgetSource::Prior, "priors"),
        (BudgetSource::ProcessNoise, "process noise"),
        (BudgetSource::MeasurementNoise, "measurement noise"),
    ] {
        let mut items: Vec<_> = b.shares.iter().filter(|s| s.source == source).collect();
        if items.is_empty() {
            continue;
        }
        let total: f64 = items.iter().map(|s| s.variance).sum();
        items.sort_by(|a, c| c.variance.total_cmp(&a.variance));
        let shown: Vec<String> = items
            .iter()
            .filter(|s| s.fraction >= 0.01)
            .take(6)
            .map(|s| {
                format!(
                    "{} {} ({})",
                    symbol(&s.name),
                    root(s.variance),
                    pct(s.fraction)
                )
            })
            .collect();
        let rest = items.len() - shown.len();
        let frac = if b.total_variance > 0.0 {
            total / b.total_variance
        } else {
            0.0
        };
        out.push(format!(
            "  {label} {} ({}){}{}",
            root(total),
            pct(frac),
            if shown.is_empty() {
                String::new()
            } else {
                format!(": {}", shown.join(", "))
            },
            if rest > 0 && !shown.is_empty() {
                format!(" (+{rest} below 1 %)")
            } else {
                String::new()
            }
        ));
    }
    out.push(format!(
        "  sum {} = bound σ {} (σ² sum against the bound² {:.1e}, against the Riccati recursion {:.1e})",
        root(b.total_variance),
        root(b.bound_variance),
        (b.total_variance / b.bound_variance - 1.0).abs(),
        (b.total_variance / b.riccati_variance - 1.0).abs()
    ));
    if !b.held.is_empty() {
        let held: Vec<String> = b
            .held
            .iter()
            .map(|s| format!("{} {}", symbol(&s.name), root(s.variance)))
            .collect();
        out.push(format!(
            "  held, beside the bound (consider terms): {}",
            held.join(", ")
        ));
    }
    out
}

pub use super::WrittenFigure;

fn series(h: &History, state: State, f: impl Fn(f64, f64, f64, f64) -> f64) -> Vec<(f64, f64)> {
    let unit = state.kind().display_unit().to_si();
    let i = h.states.iter().position(|n| *n == state.name());
    let Some(i) = i else { return Vec::new() };
    h.times
        .iter()
        .enumerate()
        .map(|(k, &t)| {
            (
                t,
                f(
                    h.estimate[i][k] / unit,
                    h.truth[i][k] / unit,
                    h.sigma[i][k] / unit,
                    t,
                ),
            )
        })
        .collect()
}

/// |error| and 3σ on a log axis: the whole convergence, from the prior to the end.
fn log_error_panel(h: &History, state: State, title: &str) -> Panel {
    let unit = state.kind().display_unit().symbol();
    Panel::new("t (s)", format!("{} error ({unit})", state.symbol()))
        .with_title(title)
        .log_y()
        .with_series(Series::new(
            "|error|",
            series(h, state, |e, t, _, _| (e - t).abs()),
        ))
        .with_series(Series::new("3σ", series(h, state, |_, _, s, _| 3.0 * s)))
}

/// Error with its ±3σ band on a linear axis from `from_s` on.
fn band_error_panel(h: &History, state: State, from_s: f64, title: &str) -> Panel {
    let unit = state.kind().display_unit().symbol();
    let err: Vec<(f64, f64)> = series(h, state, |e, t, _, _| e - t)
        .into_iter()
        .filter(|(t, _)| *t >= from_s)
        .collect();
    let sig: Vec<(f64, f64)> = series(h, state, |_, _, s, _| 3.0 * s)
        .into_iter()
        .filter(|(t, _)| *t >= from_s)
        .collect();
    Panel::new("t (s)", format!("{} error ({unit})", state.symbol()))
        .with_title(title)
        .with_series(Series::new("error", err).with_envelope(Envelope::symmetric(
            "±3σ",
            &sig,
            EnvelopeStyle::Band,
        )))
}

/// The estimate with its ±3σ band and the true value.
fn estimate_panel(h: &History, state: State, title: &str, from_s: f64) -> Panel {
    let unit = state.kind().display_unit().symbol();
    let est: Vec<(f64, f64)> = series(h, state, |e, _, _, _| e)
        .into_iter()
        .filter(|(t, _)| *t >= from_s)
        .collect();
    let band: Vec<(f64, f64, f64)> = series(h, state, |e, _, s, _| e - 3.0 * s)
        .into_iter()
        .zip(series(h, state, |e, _, s, _| e + 3.0 * s))
        .filter(|((t, _), _)| *t >= from_s)
        .map(|((t, lo), (_, hi))| (t, lo, hi))
        .collect();
    let truth = series(h, state, |_, t, _, _| t);
    let last = truth.last().map_or(f64::NAN, |p| p.1);
    Panel::new("t (s)", format!("{} ({unit})", state.symbol()))
        .with_title(title)
        .with_series(Series::new("estimate", est).with_envelope(Envelope::new(
            "±3σ",
            band,
            EnvelopeStyle::Band,
        )))
        .with_reference_line(last, Some("true value"))
}

/// Where the zoomed panels of Fig. 8 start: after the prior's transient.
const ZOOM_FROM_S: f64 = 100.0;

/// Where the converged stretch of the linear panels starts (the paper: stable after 300 s).
const CONVERGED_FROM_S: f64 = 300.0;

/// Write Figs. 7-11 (PNG and SVG) into `dir`. The schemes are picked by what they are: the
/// first 15-state platform-frame scheme of the section's premise (II: Figs. 7-9), every
/// gyro-axes scheme (III: Fig. 10, one row per truth premise) and the first platform-frame
/// scheme that compensates states from an earlier one (IV: Fig. 11). A figure whose scheme
/// is not in the file is not written (and not listed).
pub fn write_figures(run: &FilterRun, dir: &Path) -> anyhow::Result<Vec<WrittenFigure>> {
    write_figures_prefixed(run, dir, "")
}

/// [`write_figures`] with every file stem prefixed by `prefix` (so that two filter pages of
/// one report do not write the same `fig7` …).
pub fn write_figures_prefixed(
    run: &FilterRun,
    dir: &Path,
    prefix: &str,
) -> anyhow::Result<Vec<WrittenFigure>> {
    let out = &run.output;
    let specs = &out.scenario.schemes;
    let pick = |f: &dyn Fn(usize) -> bool| (0..specs.len()).find(|&i| f(i));
    let full = pick(&|i| {
        specs[i].scheme.estimated.len() == out.scenario.model.states().len()
            && specs[i].scheme.frame == SchemeFrame::Platform
            && specs[i].transport_frame == out.scenario.transport_frame
    });
    let gyro: Vec<usize> = (0..specs.len())
        .filter(|&i| specs[i].scheme.frame == SchemeFrame::GyroAxes)
        .collect();
    let compensated = pick(&|i| {
        specs[i].scheme.frame == SchemeFrame::Platform
            && specs[i]
                .scheme
                .held
                .iter()
                .any(|h| matches!(h.value, HeldValue::FromScheme(_)))
    });
    let mut figs: Vec<(String, String, Figure)> = Vec::new();
    let scale_factors = [State::KX, State::KY, State::KZ];
    if let Some(i) = full {
        let h = &run.histories[i];
        let name = &specs[i].scheme.name;
        let mut panels: Vec<Panel> = MISALIGNMENTS
            .iter()
            .map(|&st| log_error_panel(h, st, st.symbol()))
            .collect();
        panels.extend(MISALIGNMENTS.iter().map(|&st| {
            band_error_panel(
                h,
                st,
                CONVERGED_FROM_S,
                &format!("{}, t ≥ {CONVERGED_FROM_S} s", st.symbol()),
            )
        }));
        figs.push((
            "fig7".into(),
            format!(
                "Fig. 7: scheme {name}, misalignment estimation errors of one run with the filter's 3σ (top: whole run, log scale; bottom: t ≥ {CONVERGED_FROM_S} s with the ±3σ band)"
            ),
            Figure::line(
                format!("Fig. 7 — scheme {name}: misalignment estimation errors"),
                LineChart::grid(panels, 3),
            )
            .with_size(1400, 720),
        ));
        let angles = [State::DSx, State::DOz];
        let mut panels: Vec<Panel> = angles
            .iter()
            .map(|&st| estimate_panel(h, st, st.symbol(), 0.0))
            .collect();
        panels.extend(angles.iter().map(|&st| {
            estimate_panel(
                h,
                st,
                &format!("{}, t ≥ {ZOOM_FROM_S} s", st.symbol()),
                ZOOM_FROM_S,
            )
        }));
        figs.push((
            "fig8".into(),
            format!(
                "Fig. 8: scheme {name}, estimates of the installation angles Δsx and Δoz (one run, ±3σ band, true value dash-dotted; bottom: t ≥ {ZOOM_FROM_S} s; the panels of a row share their y axis)"
            ),
            Figure::line(
                format!("Fig. 8 — scheme {name}: Δsx and Δoz estimates"),
                LineChart::grid(panels, 2).with_shared_y(SharedY::Rows),
            )
            .with_size(1100, 720),
        ));
        let panels = scale_factors
            .iter()
            .map(|&st| estimate_panel(h, st, st.symbol(), 0.0))
            .collect();
        figs.push((
            "fig9".into(),
            format!(
                "Fig. 9: scheme {name}, estimates of the scale-factor errors kx, ky, kz (one run, ±3σ band, true value dash-dotted)"
            ),
            Figure::line(
                format!("Fig. 9 — scheme {name}: scale-factor error estimates"),
                LineChart::grid(panels, 3),
            )
            .with_size(1200, 500),
        ));
    }
    if !gyro.is_empty() {
        let mut panels = Vec::new();
        let mut names = Vec::new();
        for &i in &gyro {
            let h = &run.histories[i];
            let premise = match specs[i].transport_frame {
                TransportFrame::Platform => "platform-frame truth",
                TransportFrame::GyroAxes => "gyro-axes-frame truth",
            };
            names.push(if specs[i].scheme.name.contains("truth") {
                specs[i].scheme.name.clone()
            } else {
                format!("{} ({premise})", specs[i].scheme.name)
            });
            panels.extend(
                MISALIGNMENTS
                    .iter()
                    .map(|&st| log_error_panel(h, st, &format!("{} — {premise}", st.symbol()))),
            );
        }
        let rows = gyro.len() as u32;
        figs.push((
            "fig10".into(),
            format!(
                "Fig. 10: misalignment estimation errors of one run with the filter's 3σ (log scale), one row per scheme: {}. The errors are of the gyro-axes frame's misalignments φ′ = φ + θ; the panels of a column share their y axis.",
                names.join("; ")
            ),
            Figure::line(
                "Fig. 10 — gyro-axes frame schemes: misalignment estimation errors",
                LineChart::grid(panels, 3).with_shared_y(SharedY::Columns),
            )
            .with_size(1200, 120 + 330 * rows.max(1)),
        ));
    }
    if let Some(i) = compensated {
        let h = &run.histories[i];
        let name = &specs[i].scheme.name;
        let panels = scale_factors
            .iter()
            .map(|&st| estimate_panel(h, st, st.symbol(), 0.0))
            .collect();
        figs.push((
            "fig11".into(),
            format!(
                "Fig. 11: scheme {name}, estimates of the scale-factor errors kx, ky, kz (one run, ±3σ band, true value dash-dotted). The paper's caption repeats \"scheme II\"; its text says the scale-factor estimates improve in scheme IV, so this shows IV."
            ),
            Figure::line(
                format!("Fig. 11 — scheme {name}: scale-factor error estimates"),
                LineChart::grid(panels, 3),
            )
            .with_size(1200, 500),
        ));
    }
    for f in &mut figs {
        f.0 = format!("{prefix}{}", f.0);
    }
    super::render_figures(figs, dir)
}

/// The CSV files of `alignlab filter --csv DIR` (field units; see docs/data.md).
pub fn csv_files(run: &FilterRun) -> Vec<Csv> {
    let mut hist = Csv::new(
        "filter_history.csv",
        &[
            "t_s", "scheme", "state", "unit", "estimate", "sigma", "truth", "error", "model",
        ],
    );
    let model = run.output.model.name();
    for h in &run.histories {
        for (i, name) in h.states.iter().enumerate() {
            let Ok(st) = State::from_name_in(name, run.output.scenario.model.states()) else {
                continue;
            };
            let f = crate::csv::to_field(st);
            let unit = crate::csv::unit_name(st);
            for (k, &t) in h.times.iter().enumerate() {
                let (e, tr, sg) = (h.estimate[i][k], h.truth[i][k], h.sigma[i][k]);
                hist.row(&[
                    Cell::Num(t),
                    Cell::Text(&h.scheme),
                    Cell::Text(name),
                    Cell::Text(unit),
                    Cell::Num(e * f),
                    Cell::Num(sg * f),
                    Cell::Num(tr * f),
                    Cell::Num((e - tr) * f),
                    Cell::Text(model),
                ]);
            }
        }
    }
    let mut summary = Csv::new(
        "filter_summary.csv",
        &[
            "scheme",
            "state",
            "unit",
            "single_run_error",
            "mc_rms",
            "mc_mean",
            "mc_std",
            "filter_sigma",
            "bound",
            "paper_error",
            "model",
        ],
    );
    for r in &run.output.schemes {
        let rep = &r.report;
        for &st in run.output.scenario.model.states() {
            if !rep.states.contains(&st.name()) {
                continue;
            }
            let f = crate::csv::to_field(st);
            let get = |m: &StateMap| Cell::opt(m.get(st.name()).map(|v| v * f));
            summary.row(&[
                Cell::Text(&rep.name),
                Cell::Text(st.name()),
                Cell::Text(crate::csv::unit_name(st)),
                get(&rep.single_run_error),
                get(&rep.mc_rms),
                get(&rep.mc_mean),
                get(&rep.mc_std),
                get(&rep.filter_sigma),
                get(&rep.bound),
                get(&r.paper_error),
                Cell::Text(model),
            ]);
        }
    }
    let series_csv = |name: &str, column: &str, list: &[SeriesOutput]| {
        let mut csv = Csv::new(name, &["t_s", "scheme", "state", "unit", column, "model"]);
        for s in list {
            for (state, values) in &s.states.0 {
                let Ok(st) = State::from_name_in(state, run.output.scenario.model.states()) else {
                    continue;
                };
                let f = crate::csv::to_field(st);
                let unit = crate::csv::unit_name(st);
                for (&t, &v) in s.times_s.iter().zip(values) {
                    csv.row(&[
                        Cell::Num(t),
                        Cell::Text(&s.scheme),
                        Cell::Text(state),
                        Cell::Text(unit),
                        Cell::Num(v * f),
                        Cell::Text(model),
                    ]);
                }
            }
        }
        csv
    };
    let rms = series_csv("filter_mc_rms.csv", "rms", &run.output.mc_rms_histories);
    let bound = series_csv("filter_bound.csv", "bound", &run.output.bound_histories);
    vec![hist, summary, rms, bound, target_csv(run), budget_csv(run)]
}

/// `filter_budget.csv`: one row per scheme and source of the target's error budget.
fn budget_csv(run: &FilterRun) -> Csv {
    let mut csv = Csv::new(
        "filter_budget.csv",
        &[
            "scheme",
            "model",
            "target",
            "unit",
            "source",
            "name",
            "sqrt_variance",
            "fraction",
        ],
    );
    let model = run.output.model.name();
    for r in &run.output.schemes {
        let t = &r.report.target;
        let Some(b) = &t.budget else {
            continue;
        };
        let unit = t.target.display_unit();
        for s in b.shares.iter().chain(&b.held) {
            let source = match s.source {
                alignlab_filter::BudgetSource::Prior => "prior",
                alignlab_filter::BudgetSource::ProcessNoise => "process_noise",
                alignlab_filter::BudgetSource::MeasurementNoise => "measurement_noise",
                alignlab_filter::BudgetSource::Held => "held",
            };
            csv.row(&[
                Cell::Text(&r.report.name),
                Cell::Text(model),
                Cell::Text(&t.target.name),
                Cell::Text(unit.ascii()),
                Cell::Text(source),
                Cell::Text(&s.name),
                Cell::Num(unit.from_si(s.variance.max(0.0).sqrt())),
                Cell::Num(s.fraction),
            ]);
        }
        csv.row(&[
            Cell::Text(&r.report.name),
            Cell::Text(model),
            Cell::Text(&t.target.name),
            Cell::Text(unit.ascii()),
            Cell::Text("total"),
            Cell::Text(""),
            Cell::Num(unit.from_si(b.total_variance.max(0.0).sqrt())),
            Cell::Num(1.0),
        ]);
    }
    csv
}

/// `filter_target.csv`: one row per scheme, the target's numbers in its unit.
fn target_csv(run: &FilterRun) -> Csv {
    let mut csv = Csv::new(
        "filter_target.csv",
        &[
            "scheme",
            "model",
            "target",
            "unit",
            "single_run_error",
            "mc_rms",
            "mc_mean",
            "mc_std",
            "filter_sigma",
            "bound",
            "nees_mean",
            "nees_lower",
            "nees_upper",
            "estimable",
            "prior_limited",
        ],
    );
    let model = run.output.model.name();
    for r in &run.output.schemes {
        let t = &r.report.target;
        let unit = t.target.display_unit();
        let v = |x: Option<f64>| Cell::opt(x.map(|x| unit.from_si(x)));
        let n =
            |f: &dyn Fn(&alignlab_filter::NeesSummary) -> f64| Cell::opt(t.nees.as_ref().map(f));
        let flag = |b: Option<bool>| Cell::Text(b.map_or("", |b| if b { "true" } else { "false" }));
        csv.row(&[
            Cell::Text(&r.report.name),
            Cell::Text(model),
            Cell::Text(&t.target.name),
            Cell::Text(unit.ascii()),
            v(t.single_run_error),
            v(t.mc_rms),
            v(t.mc_mean),
            v(t.mc_std),
            v(t.filter_sigma),
            v(t.bound),
            n(&|n| n.mean),
            n(&|n| n.lower),
            n(&|n| n.upper),
            flag(t.estimable),
            flag(t.estimable.map(|e| !e)),
        ]);
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_covariance_that_breaks_down_names_the_noise_and_the_priors_with_status_2() {
        let e = filter_error(
            TransportFrame::Platform,
            FilterError::NotPositiveDefinite {
                what: "EKF covariance",
                time_s: 6.0,
            },
        );
        assert!(e.downcast_ref::<BadInput>().is_some(), "exit status 2");
        let text = e.to_string();
        assert!(
            text.contains("filter.noise_sigma_deg_h") && text.contains("filter.prior_sigma"),
            "{text}"
        );
    }
}
