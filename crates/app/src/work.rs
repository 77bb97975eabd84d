//! Work and memory estimates, made from the resolved scenario before anything runs.
//!
//! Every command estimates what it is about to do — samples × states², Monte Carlo runs,
//! grid sizes, segments — and refuses, with one line naming the key that drives the estimate,
//! anything beyond the limits:
//!
//! | limit | default | flag |
//! |---|---|---|
//! | memory | [`DEFAULT_MAX_MEMORY_MB`] MB | `--max-memory-mb` |
//! | work | [`DEFAULT_MAX_WORK`] units | `--max-work` |
//!
//! A work unit is about one multiply-add of the model (15 states for the printed one): one
//! sample of one filter run costs about states² × (sub-steps + states) units. The formulas
//! below are fitted to measured runs, so that every analysis kind costs about the same CPU
//! time per unit, [`UNITS_PER_CPU_SECOND`] (measured: the paper's Table 3, 5.0e9 units, in
//! 1.4 s of CPU; a 300 × 300 ramp sweep of the φy bound alone, 9e4 profiles, in 4.3 s; a
//! design of 13 starts × 40 iterations in 1.1 s); the default limit is a few minutes of work.
//! tests/work_cli.rs runs a small case of every kind and checks its estimate against the
//! CPU time it took, within a factor of 3 of the filter's units per second (and the memory
//! against the peak resident set where the estimate is large enough to measure).
//!
//! The estimates are of the order of magnitude, not exact counts: they catch a sampling
//! interval of 1e-4 s or a grid of 10⁹ points, not a run 20 % longer than usual. Iterative
//! parts (a design's iterations, a sweep's refinement) are counted at their iteration limits.

use crate::cmd::sweep_stream::SCATTER_KEEP;
use crate::load::BadInput;
use alignlab_model::ModelKind;
use alignlab_scenario::{
    Analysis, ConclusionsScenario, DesignScenario, FilterScenario, ObservabilityScenario,
    SensitivityScenario, SubsetsScenario, SweepScenario,
};
use alignlab_sweep::{EVALUATIONS_KEPT_UP_TO, STREAM_BATCH, Search, SweepDefinition};

/// Default memory limit, MB.
pub const DEFAULT_MAX_MEMORY_MB: f64 = 4096.0;
/// Default work limit, work units (a few minutes).
pub const DEFAULT_MAX_WORK: f64 = 6e11;
/// Work units per second of one core, measured (module docs): what the formulas are fitted
/// to.
pub const UNITS_PER_CPU_SECOND: f64 = 3e9;

const F64: f64 = 8.0;

/// The sizes the estimates scale with: the model's states and outputs.
#[derive(Clone, Copy, Debug)]
struct Dims {
    /// States.
    n: f64,
    /// Outputs.
    m: f64,
}

impl Dims {
    fn of(model: &ModelKind) -> Self {
        Self {
            n: model.states().len() as f64,
            m: model.outputs().len() as f64,
        }
    }
}

/// The limits a command runs under.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Largest estimated memory, MB.
    pub max_memory_mb: f64,
    /// Largest estimated work, work units.
    pub max_work: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_memory_mb: DEFAULT_MAX_MEMORY_MB,
            max_work: DEFAULT_MAX_WORK,
        }
    }
}

/// One part of an analysis's cost, attributed to the key that drives it.
#[derive(Clone, Debug, PartialEq)]
pub struct Part {
    /// The key as the user wrote it, with its value (`filter.sample_interval_s = 0.0001`).
    pub key: String,
    /// What is counted (`3.6e6 samples × 4 schemes`).
    pub what: String,
    /// Bytes.
    pub memory: f64,
    /// Work units.
    pub work: f64,
}

/// The estimate of a whole analysis.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Estimate {
    /// Its parts.
    pub parts: Vec<Part>,
}

impl Estimate {
    /// Total bytes.
    #[must_use]
    pub fn memory(&self) -> f64 {
        self.parts.iter().map(|p| p.memory).sum()
    }

    /// Total work units.
    #[must_use]
    pub fn work(&self) -> f64 {
        self.parts.iter().map(|p| p.work).sum()
    }

    /// Scale every part's work by `f` (a shard does `1/N` of a sweep's evaluations).
    pub fn scale_work(&mut self, f: f64) {
        for p in &mut self.parts {
            p.work *= f;
        }
    }

    fn push(&mut self, key: String, what: String, memory: f64, work: f64) {
        self.parts.push(Part {
            key,
            what,
            memory,
            work,
        });
    }

    /// Refuse the analysis if it exceeds `limits`, naming the largest part's key.
    ///
    /// # Errors
    /// A one-line [`BadInput`] with the key, the estimate and the flag that raises the limit.
    pub fn check(&self, limits: Limits) -> anyhow::Result<()> {
        record(self);
        let largest = |f: fn(&Part) -> f64| {
            self.parts
                .iter()
                .max_by(|a, b| f(a).total_cmp(&f(b)))
                .cloned()
        };
        let mem = self.memory();
        if mem.is_nan() || mem > limits.max_memory_mb * 1e6 {
            let p = largest(|p| p.memory).unwrap_or_default();
            return Err(BadInput(format!(
                "{}: {} need about {} MB of memory, more than the limit of {} MB (raise it with --max-memory-mb)",
                p.key,
                p.what,
                short(mem / 1e6),
                short(limits.max_memory_mb)
            ))
            .into());
        }
        let work = self.work();
        if work.is_nan() || work > limits.max_work {
            let p = largest(|p| p.work).unwrap_or_default();
            return Err(BadInput(format!(
                "{}: {} are about {} work units (about {} of one core), more than the limit of {} (raise it with --max-work)",
                p.key,
                p.what,
                short(work),
                duration(work / UNITS_PER_CPU_SECOND),
                short(limits.max_work)
            ))
            .into());
        }
        Ok(())
    }
}

impl Default for Part {
    fn default() -> Self {
        Self {
            key: "the analysis".into(),
            what: "its parts".into(),
            memory: 0.0,
            work: 0.0,
        }
    }
}

/// The estimates checked in this process: (total work units, largest memory in bytes).
static CHECKED: std::sync::Mutex<(f64, f64)> = std::sync::Mutex::new((0.0, 0.0));

fn record(e: &Estimate) {
    if let Ok(mut c) = CHECKED.lock() {
        c.0 += e.work();
        c.1 = c.1.max(e.memory());
    }
}

/// The environment variable naming a file that the process writes, as it ends, its CPU
/// time, its peak resident memory and the estimates it checked (one JSON object): how the
/// estimates are compared with what they estimate (tests/work_cli.rs).
pub const USAGE_FILE_VAR: &str = "ALIGNLAB_USAGE_FILE";

/// The process's CPU time (user + system, every thread), s, and its peak resident set, bytes,
/// from /proc (Linux; `None` elsewhere).
fn usage() -> Option<(f64, f64)> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) close with ')'.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    // utime and stime are fields 14 and 15 of stat(5), in clock ticks (100 per second on
    // Linux's every architecture's USER_HZ).
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let hwm_kb: f64 = status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some((ticks / 100.0, hwm_kb * 1024.0))
}

/// Write the usage file of [`USAGE_FILE_VAR`] if the variable is set (quietly nothing if it
/// cannot be: the file is a measurement aid, not an output of the analysis).
pub fn write_usage_file() {
    let Some(path) = std::env::var_os(USAGE_FILE_VAR) else {
        return;
    };
    let (work, memory) = CHECKED.lock().map(|c| *c).unwrap_or((0.0, 0.0));
    let (cpu, rss) = usage().unwrap_or((f64::NAN, f64::NAN));
    let doc = serde_json::json!({
        "cpu_s": cpu,
        "peak_rss_bytes": rss,
        "estimated_work": work,
        "estimated_memory_bytes": memory,
    });
    let _ = std::fs::write(path, doc.to_string());
}

/// A duration in s, min, h or days, two significant digits.
fn duration(seconds: f64) -> String {
    let (v, unit) = if seconds < 120.0 {
        (seconds, "s")
    } else if seconds < 7200.0 {
        (seconds / 60.0, "min")
    } else if seconds < 172_800.0 {
        (seconds / 3600.0, "h")
    } else {
        (seconds / 86_400.0, "days")
    };
    if v.is_finite() && v < 1e5 {
        format!("{} {unit}", (v * 10.0).round() / 10.0)
    } else {
        format!("{v:.1e} {unit}")
    }
}

/// A count or size with three significant digits (`3.6e6`, `420`).
fn short(x: f64) -> String {
    if x.is_finite() && x.abs() < 1e5 {
        format!("{}", (x * 10.0).round() / 10.0)
    } else {
        format!("{x:.2e}")
    }
}

/// The estimate of `analysis` (with `runs` overriding a filter's Monte Carlo runs).
#[must_use]
pub fn estimate(analysis: &Analysis, runs: Option<usize>) -> Estimate {
    crate::kinds::entry(analysis)
        .estimate(analysis, runs)
        .unwrap_or_default()
}

/// Estimate `analysis` and check it against `limits`.
///
/// # Errors
/// As [`Estimate::check`].
pub fn check(analysis: &Analysis, runs: Option<usize>, limits: Limits) -> anyhow::Result<()> {
    estimate(analysis, runs).check(limits)
}

/// The stripped observability matrix of `segments` PWCS segments: outputs × states rows
/// of states columns per segment (2·15 of 15 for the printed model), and its SVD.
fn som(segments: f64, d: Dims) -> (f64, f64) {
    let Dims { n, m } = d;
    let rows = segments * m * n;
    (3.0 * rows * n * F64, rows * n * n + segments * n * n * n)
}

/// Each case's PWCS SOM (folded into its R factor as the segments come, so its memory does
/// not grow with them) and its time-varying check: the output sensitivity at every segment
/// start, integrated twice and stored (four m × n matrices a segment, with their headers),
/// stacked and decomposed. Measured: about 10 m·n³ units and 7 m·n doubles per segment; the
/// cases run one after the other, so the memory is the largest case's.
pub(crate) fn observability(s: &ObservabilityScenario) -> Estimate {
    let mut e = Estimate::default();
    let Dims { n, m } = Dims::of(&s.model);
    let key = match s.segment_s {
        Some(v) => format!("observability.segment_s = {v}"),
        None => "observability.segment_starts_s".to_owned(),
    };
    let largest = s
        .cases
        .iter()
        .map(|c| c.segment_starts_s.len())
        .max()
        .unwrap_or(0);
    for c in &s.cases {
        let segments = c.segment_starts_s.len() as f64;
        let memory = if c.segment_starts_s.len() == largest {
            7.0 * segments * m * n * F64
        } else {
            0.0
        };
        e.push(
            key.clone(),
            format!("{} segments of case {:?}", short(segments), c.name),
            memory,
            10.0 * segments * m * n * n * n,
        );
    }
    e
}

pub(crate) fn sensitivity(s: &SensitivityScenario) -> Estimate {
    let mut e = Estimate::default();
    let samples = ((s.window_end_s - s.window_start_s) / s.sample_interval_s).max(0.0) + 1.0;
    let substeps = s.substeps as f64;
    let Dims { n, m } = Dims::of(&s.model);
    // State and trajectory sensitivities for every RK4 step, run twice (the step and the
    // halved-step check); the output sensitivity series and the state series are stored.
    // Measured: about n³ units a sub-step and (m·n + n) doubles a sample.
    let work = samples * substeps * n * n * n;
    let memory = samples * (m * n + n) * F64;
    e.push(
        format!("sensitivity.sample_interval_s = {}", s.sample_interval_s),
        format!("{} samples × {} sub-steps", short(samples), s.substeps),
        memory,
        work,
    );
    e
}

/// A filter run: truth and filter propagation, updates, the information (Fisher) and
/// consider recursions, per sample.
fn filter_parts(
    s: &FilterScenario,
    runs: usize,
    prefix: &str,
    schemes: usize,
    premises: usize,
) -> Estimate {
    let mut e = Estimate::default();
    let Dims { n, .. } = Dims::of(&s.model);
    let samples = (s.duration_s / s.sample_interval_s).floor() + 1.0;
    let per_sample_filter = (s.filter_substeps as f64 + 2.0) * n * n * n;
    let per_sample_truth = s.truth_substeps as f64 * 4.0 * n * n;
    let schemes_f = schemes as f64;
    // Histories of run 0 (estimate, σ and truth per state and sample) and the per-sample
    // information and consider matrices of each scheme.
    let memory = schemes_f * samples * (3.0 * n + 2.0 * n * n) * F64;
    // Under process noise each scheme's bound is also a Riccati recursion over the samples
    // (two n × n × n products and the update per sample).
    let riccati =
        if s.noise.drives_states() || s.process_noise_psd.as_slice().iter().any(|q| *q > 0.0) {
            schemes_f * samples * 4.0 * n * n * n
        } else {
            0.0
        };
    let once = schemes_f * samples * 3.0 * n * n * n + riccati;
    e.push(
        format!("{prefix}.sample_interval_s = {}", s.sample_interval_s),
        format!(
            "{} samples × {} scheme(s)",
            short(samples),
            short(schemes_f)
        ),
        memory,
        once,
    );
    let runs_f = runs as f64;
    let mc =
        runs_f * samples * (schemes_f * per_sample_filter + premises as f64 * per_sample_truth);
    e.push(
        format!("{prefix}.monte_carlo.runs = {runs}"),
        format!(
            "{} runs × {} scheme(s) × {} samples",
            short(runs_f),
            short(schemes_f),
            short(samples)
        ),
        runs_f * schemes_f * 4.0 * n * F64,
        mc,
    );
    e
}

/// Every model's SOMs and every model × reading's bounds (no Monte Carlo).
pub(crate) fn conclusions(s: &ConclusionsScenario) -> Estimate {
    let mut e = Estimate::default();
    for o in &s.observability {
        e.parts.extend(observability(o).parts);
    }
    for row in &s.filter {
        for f in row {
            let p = filter_parts(
                f,
                0,
                "conclusions.filter_file",
                f.schemes.len(),
                f.groups().len(),
            );
            e.parts.extend(p.parts.into_iter().take(1));
        }
    }
    for x in &s.sensitivity {
        e.parts.extend(sensitivity(x).parts);
    }
    for x in &s.sweep {
        e.parts.extend(sweep(x).parts);
    }
    e
}

pub(crate) fn filter(s: &FilterScenario, runs: Option<usize>) -> Estimate {
    let runs = runs.unwrap_or(s.monte_carlo.runs);
    let mut e = filter_parts(s, runs, "filter", s.schemes.len(), s.groups().len());
    if s.noise_fit.is_some() {
        // The fit computes every scheme's bound twice (at the file's density and at the fit)
        // before the study.
        let Dims { n, .. } = Dims::of(&s.model);
        let samples = (s.duration_s / s.sample_interval_s).floor() + 1.0;
        let schemes = s.schemes.len() as f64;
        e.push(
            "filter.noise_fit".to_owned(),
            format!(
                "2 × {} scheme bounds × {} samples",
                short(schemes),
                short(samples)
            ),
            schemes * samples * 2.0 * n * n * F64,
            2.0 * schemes * samples * 3.0 * n * n * n,
        );
    }
    if let Some(p) = e.parts.get_mut(1)
        && runs != s.monte_carlo.runs
    {
        p.key = format!("--runs {runs}");
    }
    e
}

/// The number of candidates of a family's search, without generating them.
fn candidates(d: &SweepDefinition) -> f64 {
    match &d.search {
        Search::Grid { ranges } => ranges.iter().map(|r| r.steps as f64).product(),
        Search::LatinHypercube { samples, .. } => *samples as f64,
    }
}

pub(crate) fn sweep(s: &SweepScenario) -> Estimate {
    let mut e = Estimate::default();
    let lens = s.lens.as_ref().map(|l| l.family);
    for (i, f) in s.families.iter().enumerate() {
        sweep_family(&mut e, i, &f.name, &f.definition, lens == Some(i));
    }
    lens_parts(&mut e, s);
    e
}

/// The parts of one family's sweep (`lens`: whether the lens study ranks its candidates).
fn sweep_family(e: &mut Estimate, i: usize, name: &str, d: &SweepDefinition, lens: bool) {
    {
        let set = &d.settings;
        let dims = Dims::of(&set.model);
        let n_states = dims.n;
        let max_t = d.constraints.max_time_s;
        let samples = (max_t / set.sample_interval_s).floor() + 1.0;
        let segments = ((max_t - set.som_first_s) / set.som_segment_s).max(0.0) + 1.0;
        // The SOM objectives fold each segment into an n × n R factor: no memory per segment.
        // The fast path: one integration of the dynamic states' sensitivities and a rank-m
        // update of the information per sample, over the profile's own alignment (half the
        // longest, on average): measured about 0.6 (m + sub-steps) n² units a sample. The
        // SOM objectives, only when computed, fold m·n rows a segment into R: about 3 m n²
        // units a segment. Under process noise the bounds are the Riccati recursion's: the
        // filter crate's dense information analysis and posterior, about 3.5 n³ a sub-step.
        let fast = 0.6 * samples * (dims.m + set.substeps as f64) * n_states * n_states;
        let som_work = if set.compute.iter().any(|k| k.is_som()) {
            3.0 * segments * dims.m * n_states * n_states
        } else {
            0.0
        };
        let riccati = if set.process_noise.is_some_and(|g| g.drives_states()) {
            3.5 * samples * (set.substeps as f64 + 1.0) * n_states * n_states * n_states
        } else {
            0.0
        };
        let per_candidate = fast + som_work + riccati;
        let n = candidates(d);
        // The evaluations stream through the summaries: memory is one batch of records
        // (objectives, violations), every record only if the sweep keeps them (small
        // sweeps, for the JSON), the heat map's cells, a Latin hypercube's samples, the
        // lens study's ranking, the scatter's points and the curves of the best and the
        // refined profiles.
        let dims = d.search.ranges().len() as f64;
        let record = 2048.0 + dims * 64.0;
        let kept = if n <= EVALUATIONS_KEPT_UP_TO as f64 {
            n
        } else {
            0.0
        };
        let batch = n.min(STREAM_BATCH as f64);
        let heat = match &d.search {
            // A cell (16 bytes) and its line of pretty-printed JSON (about 48).
            Search::Grid { ranges } if ranges.iter().filter(|r| r.steps > 1).count() == 2 => {
                n * 64.0
            }
            Search::Grid { .. } => 0.0,
            Search::LatinHypercube { .. } => n * dims * F64,
        };
        let ranking = if lens { n * 2.0 * F64 } else { 0.0 };
        let scatter = n.min(SCATTER_KEEP as f64) * 2.0 * F64;
        let summaries = (kept + batch) * record + heat + ranking + scatter;
        let curves = (d.refine.starts as f64 + 6.0) * samples / d.curve_stride as f64 * 4.0 * F64;
        let key = match &d.search {
            Search::Grid { .. } => format!("sweep.family.{i}.points"),
            Search::LatinHypercube { samples, .. } => {
                format!("sweep.family.{i}.samples = {samples}")
            }
        };
        e.push(
            key,
            format!("{} candidate profiles of family {:?}", short(n), name),
            summaries + curves,
            n * per_candidate,
        );
        let refine = (d.refine.starts * d.refine.max_iterations) as f64
            * (d.search.ranges().len() as f64 + 1.0);
        e.push(
            format!("sweep.refine_iterations = {}", d.refine.max_iterations),
            format!(
                "{} refinement starts × {} iterations of profiles of {} samples and {} segments",
                d.refine.starts,
                d.refine.max_iterations,
                short(samples),
                short(segments)
            ),
            samples * 4.0 * n_states * n_states * F64,
            refine * per_candidate,
        );
    }
}

/// The lens study's Monte Carlo.
fn lens_parts(e: &mut Estimate, s: &SweepScenario) {
    if let Some(l) = &s.lens
        && let Some(f) = s.families.get(l.family)
    {
        let set = &f.definition.settings;
        let Dims { n, .. } = Dims::of(&set.model);
        let samples = (f.definition.constraints.max_time_s / set.sample_interval_s).floor() + 1.0;
        let runs = (l.config.profiles * l.config.runs) as f64;
        e.push(
            format!("sweep.lens.runs = {}", l.config.runs),
            format!(
                "{} profiles × {} Monte Carlo runs",
                l.config.profiles, l.config.runs
            ),
            runs * 4.0 * n * F64,
            runs * samples * (set.substeps as f64 + 2.0) * n * n * n,
        );
    }
}

/// A design: its family sweeps (each as a sweep, [`sweep`]'s formulas: candidates and
/// refinement), then every start's SPG iterations, then the Monte Carlo of the flown
/// profiles and the consistency study's flights of the optimum. Measured: an iteration (a
/// gradient by the adjoint and the line search's evaluations) costs about 3 n³ units a
/// sample under white noise and 25 n³ under process noise (the Riccati recursion and its
/// adjoint); under process noise the scoring of the starts, the families' best members and
/// the references costs about 150 such iterations more; a flight costs about
/// (truth sub-steps · n² plus 2 n³) a sample; the families' sweeps, the starts' workspaces
/// and the threads' stores take about 32 MB whatever the size.
pub(crate) fn design(s: &DesignScenario) -> Estimate {
    let d = &s.definition;
    let set = &d.settings;
    let dims = Dims::of(&set.model);
    let n = dims.n;
    let samples = (d.grid.duration_s / set.sample_interval_s).floor() + 1.0;
    let steps = samples * set.substeps as f64;
    let driven = d.driving_noise.is_some_and(|g| g.drives_states());
    let per_iteration = steps * if driven { 25.0 } else { 3.0 } * n * n * n;
    let starts = (2 + d.families.len() + d.random_starts) as f64;
    let iterations = d.spg.max_iterations as f64;
    let mut e = Estimate::default();
    for (i, f) in d.families.iter().enumerate() {
        sweep_family(&mut e, i, &f.name, &f.definition, false);
    }
    let nd = 6.0_f64.min(n);
    let store = steps * 4.0 * 2.0 * nd * (nd + 3.0) * F64;
    e.push(
        format!("design.max_iterations = {}", d.spg.max_iterations),
        format!(
            "{} starts × {} iterations",
            short(starts),
            short(iterations)
        ),
        store * 2.0 + 32e6,
        starts * iterations * per_iteration + if driven { 150.0 * per_iteration } else { 0.0 },
    );
    if let Some(model) = d.reference_model {
        // The reference model's own design: its families and starts again.
        let points: f64 = e.parts.iter().map(|p| p.work).sum();
        e.push(
            format!("design.reference_model = {:?}", model.name()),
            format!("the {} model's own design", model.name()),
            store * 2.0,
            points,
        );
    }
    if let Some(mc) = &d.monte_carlo {
        // The optimum, the best family member and scheme II; or every reference: the
        // optimum, schemes I and II, each family's best, the reference model's optimum.
        let flown = if s.fly_all {
            (3 + d.families.len() + usize::from(d.reference_model.is_some())) as f64
        } else {
            3.0
        };
        let flight = steps * (mc.truth_substeps as f64 * n * n + 2.0 * n * n * n);
        e.push(
            format!("design.monte_carlo_runs = {}", mc.runs),
            format!("{} runs × {} profiles", mc.runs, short(flown)),
            samples * n * F64 * 4.0,
            flown * mc.runs as f64 * flight,
        );
        if let Some(study) = &s.consistency {
            // The repeated flight, the smaller prior's and the filter-stepped truth's.
            let runs = (study.runs + 2 * mc.runs) as f64;
            e.push(
                format!("design.consistency_runs = {}", study.runs),
                format!("{} runs of the optimum's consistency study", short(runs)),
                samples * n * F64 * 4.0,
                runs * flight,
            );
        }
    }
    e
}

pub(crate) fn subsets(s: &SubsetsScenario) -> Estimate {
    let mut e = filter_parts(&s.filter, 0, "subsets.filter", 1, 1);
    let states = s.filter.model.states();
    let dims = Dims::of(&s.filter.model);
    let n = dims.n;
    // The named candidates plus every subset dropping up to k of the coefficients (the
    // states other than the misalignments: 12 for the printed model).
    let coefficients = states.iter().filter(|s| !s.is_misalignment()).count() as u64;
    let mut generated = 0.0;
    let mut c = 1.0;
    for k in 1..=s.drop_up_to.min(states.len()) as u64 {
        c = c * (coefficients + 1 - k.min(coefficients + 1)) as f64 / k as f64;
        generated += c;
    }
    let candidates = generated + s.filter.schemes.len() as f64;
    let f = &s.filter;
    let samples = (f.duration_s / f.sample_interval_s).floor() + 1.0;
    let segments = ((f.duration_s - s.som_first_s) / s.som_segment_s).max(0.0) + 1.0;
    let (som_memory, som_work) = som(segments, dims);
    e.push(
        format!("subsets.drop_up_to = {}", s.drop_up_to),
        format!("{} candidate subsets", short(candidates)),
        candidates * 4096.0 + som_memory,
        candidates * (samples * 4.0 * n * n * n + som_work),
    );
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str, set: &[&str]) -> Analysis {
        let set: Vec<String> = set.iter().map(|s| (*s).to_owned()).collect();
        crate::load::analysis_from_text(
            text,
            std::path::Path::new("t.toml"),
            &set,
            &crate::load::EmbeddedFiles,
        )
        .expect("loads")
    }

    fn embedded(name: &str) -> &'static str {
        crate::report::embedded(name).expect("embedded")
    }

    #[test]
    fn the_papers_analyses_are_within_the_default_limits() {
        for name in [
            "table1.toml",
            "table2.toml",
            "figs2-6.toml",
            "table3.toml",
            "subsets.toml",
            "sweep-ramp.toml",
            "sweep-families.toml",
        ] {
            let a = load(embedded(name), &[]);
            let e = estimate(&a, None);
            assert!(e.check(Limits::default()).is_ok(), "{name}: {e:?}");
            assert!(e.work() > 0.0 && e.memory() > 0.0, "{name}");
        }
    }

    #[test]
    fn a_large_sweep_is_estimated_by_what_its_summaries_keep() {
        let grid = |points: usize| {
            load(
                embedded("sweep-ramp.toml"),
                &[
                    &format!("sweep.family.0.ranges.initial_rate_deg_s.points={points}"),
                    &format!("sweep.family.0.ranges.acceleration_deg_s2.points={points}"),
                ],
            )
        };
        let mb = |a: &Analysis| estimate(a, None).memory() / 1e6;
        // 10⁶ profiles (measured: 102 MB peak RSS) are estimated under 200 MB, far below the
        // 10⁵ profiles whose evaluations are kept for the JSON.
        let (kept, streamed) = (mb(&grid(316)), mb(&grid(1000)));
        assert!(streamed < 200.0, "{streamed} MB");
        assert!(kept > streamed, "{kept} MB kept, {streamed} MB streamed");
        assert!(
            check(
                &grid(1000),
                None,
                Limits {
                    max_work: 1e30,
                    ..Limits::default()
                }
            )
            .is_ok()
        );
    }

    /// The cases the estimates used to refuse although they run in minutes: 10⁶ ramp
    /// profiles of the φy bound alone (measured 10⁴ in 1.1 s on two threads) and a 600 s
    /// design under bias instability; and what is really large is refused naming the key
    /// that drives it.
    #[test]
    fn what_runs_in_minutes_is_within_the_limits_and_the_key_is_the_drivers() {
        let ramp = |points: usize, extra: &[&str]| {
            let mut set = vec![
                "sweep.objectives=[\"phi_y_bound\"]".to_owned(),
                format!("sweep.family.0.ranges.initial_rate_deg_s.points={points}"),
                format!("sweep.family.0.ranges.acceleration_deg_s2.points={points}"),
            ];
            set.extend(extra.iter().map(|s| (*s).to_owned()));
            let set: Vec<&str> = set.iter().map(String::as_str).collect();
            load(embedded("sweep-ramp.toml"), &set)
        };
        let million = estimate(&ramp(1000, &[]), None);
        assert!(million.check(Limits::default()).is_ok(), "{million:?}");
        // A few minutes of one core, not hours.
        let minutes = million.work() / UNITS_PER_CPU_SECOND / 60.0;
        assert!((0.3..10.0).contains(&minutes), "{minutes} min");
        let bias = load(
            embedded("design-360-bias.toml"),
            &[
                "sweep.constraints.max_time_s=600",
                "design.monte_carlo_runs=0",
                "design.consistency_runs=0",
            ],
        );
        assert!(check(&bias, None, Limits::default()).is_ok());
        // Too many refinement iterations: their key, not the sampling interval's.
        let err = check(
            &ramp(
                10,
                &["sweep.refine_iterations=100000", "sweep.refine_starts=1000"],
            ),
            None,
            Limits::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(err.starts_with("sweep.refine_iterations = 100000"), "{err}");
        let err = check(&ramp(3000, &[]), None, Limits::default())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("sweep.family.0.points"), "{err}");
        assert!(err.contains("of one core"), "{err}");
    }

    #[test]
    fn a_fine_sampling_interval_is_refused_with_its_key() {
        let a = load(embedded("table3.toml"), &["filter.sample_interval_s=1e-4"]);
        let err = check(&a, None, Limits::default()).unwrap_err().to_string();
        assert!(err.contains("filter.sample_interval_s = 0.0001"), "{err}");
        assert!(err.contains("--max-"), "{err}");
        // The limit can be raised.
        let big = Limits {
            max_memory_mb: 1e9,
            max_work: 1e30,
        };
        assert!(check(&a, None, big).is_ok());
    }

    #[test]
    fn many_runs_name_the_runs() {
        let a = load(embedded("table3.toml"), &[]);
        let err = check(&a, Some(100_000_000), Limits::default())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("--runs 100000000"), "{err}");
        assert!(err.contains("--max-"), "{err}");
        // A million runs is long but legitimate once the work limit is raised.
        let raised = Limits {
            max_work: 1e14,
            ..Limits::default()
        };
        assert!(check(&a, Some(1_000_000), raised).is_ok());
    }

    #[test]
    fn estimates_grow_with_the_work() {
        let base = estimate(&load(embedded("figs2-6.toml"), &[]), None);
        let fine = estimate(
            &load(
                embedded("figs2-6.toml"),
                &["sensitivity.sample_interval_s=0.1"],
            ),
            None,
        );
        assert!(fine.work() > 5.0 * base.work());
        assert!(fine.memory() > 5.0 * base.memory());
    }
}
