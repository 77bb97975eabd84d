//! The registry of analysis kinds and the one entry point that runs any of them.
//!
//! An analysis kind implements [`Kind`]: how its scenario is found in a loaded analysis, its
//! work estimate, its run (reporting to the installed observer), its JSON document and
//! schema, and its report page, which renders the document only. [`KINDS`] lists them; the
//! report loop, the work check, the schema list, the "this file is for another command"
//! message and `alignlab kinds` are derived from it. Adding a kind is one module here and
//! one line in [`KINDS`].
//!
//! [`run`] is the entry point for other programs: analysis text and key overrides in, the
//! document's JSON out (or, with [`run_as`], the typed document), with an observer for
//! messages, progress and cancellation.

mod conclusions;
mod design;
mod filter;
mod observability;
mod sensitivity;
mod subsets;
mod sweep;

pub use conclusions::Conclusions;
pub use design::Design;
pub use filter::Filter;
pub use observability::Observability;
pub use sensitivity::Sensitivity;
pub use subsets::Subsets;
pub use sweep::Sweep;

use crate::observe::Observer;
use crate::report::Contribution;
use crate::work::{Estimate, Limits};
use alignlab_scenario::{Analysis, FileSource};
use anyhow::Context as _;
use std::marker::PhantomData;
use std::path::Path;
use std::sync::Arc;

/// How a run runs (beyond its scenario).
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// The Monte Carlo runs of a filter, instead of the file's.
    pub runs: Option<usize>,
    /// Tell the observer no progress (messages that are results, such as warnings, still go).
    pub quiet: bool,
    /// Tell the observer the rows a run streams (a sweep's evaluations, as the lines of
    /// `sweep_evaluations.csv`, header first).
    pub rows: bool,
}

/// An analysis kind.
pub trait Kind: Sync + 'static {
    /// The value of `analysis` in its files.
    const NAME: &'static str;
    /// The CLI command that runs its files (`None`: only the report runs it).
    const COMMAND: Option<&'static str>;
    /// Its resolved scenario.
    type Scenario;
    /// What its run returns: the document (or the document and what only its figures need).
    type Document;
    /// Its scenario, if `analysis` is of this kind.
    fn scenario(analysis: &Analysis) -> Option<&Self::Scenario>;
    /// After the `KEY=VALUE` overrides resolved: what they make stale in the scenario (the
    /// paper's printed values of a case they change). Nothing by default.
    fn adjust(analysis: &mut Analysis, overrides: &[String]) {
        let _ = (analysis, overrides);
    }
    /// Its work and memory estimate (`runs` as in [`RunOptions`]).
    fn estimate(scenario: &Self::Scenario, runs: Option<usize>) -> Estimate;
    /// Run it, reporting to the installed observer.
    ///
    /// # Errors
    /// Bad input the resolution could not see, a numerical failure, a cancellation.
    fn run(scenario: &Self::Scenario, options: &RunOptions) -> anyhow::Result<Self::Document>;
    /// Its JSON document (`--json`, and the report's `<stem>.json`).
    ///
    /// # Errors
    /// A value serde cannot write.
    fn json(document: &Self::Document) -> serde_json::Result<serde_json::Value>;
    /// The schema of its JSON document (`None`: it has no `--json` of its own).
    fn schema() -> Option<crate::schema::Document>;
    /// Write its report page `paper/<stem>.*` into `dir` from `document` (run on `scenario`);
    /// `of_paper`: the file is one of the paper's.
    ///
    /// # Errors
    /// A file that cannot be written, a figure that cannot be rendered.
    fn page(
        stem: &str,
        scenario: &Self::Scenario,
        document: Self::Document,
        dir: &Path,
        of_paper: bool,
    ) -> anyhow::Result<Contribution>;
}

/// A kind as the registry holds it: its [`Kind`] behind an object-safe face.
pub trait Entry: Sync {
    /// [`Kind::NAME`].
    fn name(&self) -> &'static str;
    /// [`Kind::COMMAND`].
    fn command(&self) -> Option<&'static str>;
    /// Whether `analysis` is of this kind.
    fn holds(&self, analysis: &Analysis) -> bool;
    /// [`Kind::adjust`].
    fn adjust(&self, analysis: &mut Analysis, overrides: &[String]);
    /// [`Kind::estimate`], if `analysis` is of this kind.
    fn estimate(&self, analysis: &Analysis, runs: Option<usize>) -> Option<Estimate>;
    /// [`Kind::run`] and [`Kind::json`], if `analysis` is of this kind.
    fn run_json(
        &self,
        analysis: &Analysis,
        options: &RunOptions,
    ) -> Option<anyhow::Result<serde_json::Value>>;
    /// [`Kind::run`] and [`Kind::page`], if `analysis` is of this kind.
    fn run_page(
        &self,
        stem: &str,
        analysis: &Analysis,
        dir: &Path,
        of_paper: bool,
    ) -> Option<anyhow::Result<Contribution>>;
    /// [`Kind::schema`].
    fn schema(&self) -> Option<crate::schema::Document>;
}

/// The registry's entry of kind `K`.
#[derive(Debug)]
pub struct Of<K>(PhantomData<K>);

impl<K: Kind> Entry for Of<K> {
    fn name(&self) -> &'static str {
        K::NAME
    }

    fn command(&self) -> Option<&'static str> {
        K::COMMAND
    }

    fn holds(&self, analysis: &Analysis) -> bool {
        K::scenario(analysis).is_some()
    }

    fn adjust(&self, analysis: &mut Analysis, overrides: &[String]) {
        K::adjust(analysis, overrides);
    }

    fn estimate(&self, analysis: &Analysis, runs: Option<usize>) -> Option<Estimate> {
        K::scenario(analysis).map(|s| K::estimate(s, runs))
    }

    fn run_json(
        &self,
        analysis: &Analysis,
        options: &RunOptions,
    ) -> Option<anyhow::Result<serde_json::Value>> {
        let s = K::scenario(analysis)?;
        Some(K::run(s, options).and_then(|d| Ok(K::json(&d)?)))
    }

    fn run_page(
        &self,
        stem: &str,
        analysis: &Analysis,
        dir: &Path,
        of_paper: bool,
    ) -> Option<anyhow::Result<Contribution>> {
        let s = K::scenario(analysis)?;
        let options = RunOptions {
            runs: None,
            quiet: true,
            rows: false,
        };
        Some(K::run(s, &options).and_then(|d| K::page(stem, s, d, dir, of_paper)))
    }

    fn schema(&self) -> Option<crate::schema::Document> {
        K::schema()
    }
}

/// The entry of kind `K`, for [`KINDS`].
const fn of<K: Kind>() -> &'static dyn Entry {
    &Of::<K>(PhantomData)
}

/// Every analysis kind.
pub static KINDS: &[&dyn Entry] = &[
    of::<Observability>(),
    of::<Sensitivity>(),
    of::<Filter>(),
    of::<Sweep>(),
    of::<Subsets>(),
    of::<Design>(),
    of::<Conclusions>(),
];

/// The entry of `analysis`'s kind.
///
/// # Panics
/// Never for an analysis the scenario crate resolved: a test checks that every kind it
/// resolves is in [`KINDS`].
#[must_use]
pub fn entry(analysis: &Analysis) -> &'static dyn Entry {
    KINDS
        .iter()
        .copied()
        .find(|k| k.holds(analysis))
        .unwrap_or_else(|| unreachable!("analysis kind {} is not in KINDS", analysis.kind()))
}

/// The entry of the kind named `name`.
#[must_use]
pub fn by_name(name: &str) -> Option<&'static dyn Entry> {
    KINDS.iter().copied().find(|k| k.name() == name)
}

/// What [`run`] runs: analysis text, where it came from (for messages), `KEY=VALUE`
/// overrides, where the files it names are read, the work limits and the options.
#[derive(Clone, Copy)]
pub struct Request<'a> {
    /// The analysis file's TOML text.
    pub text: &'a str,
    /// Where it came from (named in messages).
    pub origin: &'a Path,
    /// `KEY=VALUE` overrides (as `--set`).
    pub overrides: &'a [String],
    /// Where the files it names (profile tables, noise files) are read.
    pub files: &'a dyn FileSource,
    /// The work and memory limits (a larger analysis is refused before it runs).
    pub limits: Limits,
    /// How it runs.
    pub options: RunOptions,
}

impl std::fmt::Debug for Request<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Request")
            .field("origin", &self.origin)
            .field("overrides", &self.overrides)
            .field("limits", &self.limits)
            .field("options", &self.options)
            .finish_non_exhaustive()
    }
}

/// What [`run`] returns: the kind's name and its JSON document.
#[derive(Debug, Clone)]
pub struct Response {
    /// The analysis kind.
    pub kind: &'static str,
    /// Its document (the `--json` of its command).
    pub json: serde_json::Value,
}

/// Resolve the request's analysis and check its work against the limits.
///
/// # Errors
/// Bad input (one line naming the key), an analysis over the limits.
pub fn load(request: &Request<'_>) -> anyhow::Result<Analysis> {
    let analysis = crate::load::analysis_from_text(
        request.text,
        request.origin,
        request.overrides,
        request.files,
    )?;
    checked(
        analysis,
        request.origin,
        request.overrides,
        request.limits,
        request.options.runs,
    )
}

/// The CLI's [`load`]: read `file` (the files it names relative to its folder), resolve it
/// with the overrides `set`, say (unless `quiet`) that it names no model, and check its work
/// (`runs` as in [`RunOptions`]) against `limits`.
///
/// # Errors
/// As [`load`]; a file that cannot be read.
pub fn open(
    file: &Path,
    set: &[String],
    quiet: bool,
    limits: Limits,
    runs: Option<usize>,
) -> anyhow::Result<Analysis> {
    let analysis = crate::load::analysis_noting_model(file, set, quiet)?;
    checked(analysis, file, set, limits, runs)
}

fn checked(
    mut analysis: Analysis,
    origin: &Path,
    overrides: &[String],
    limits: Limits,
    runs: Option<usize>,
) -> anyhow::Result<Analysis> {
    let e = entry(&analysis);
    e.estimate(&analysis, runs)
        .unwrap_or_default()
        .check(limits)
        .with_context(|| origin.display().to_string())?;
    e.adjust(&mut analysis, overrides);
    Ok(analysis)
}

/// Run the request's analysis, whatever its kind, reporting to `observer`: its JSON document.
/// One run at a time per process: the observer is the process's for the run's duration, and
/// a concurrent call waits for the run before it.
///
/// # Errors
/// As [`load`] and the kind's run; [`crate::observe::Interrupted`] if `observer` cancels.
pub fn run(request: &Request<'_>, observer: Arc<dyn Observer>) -> anyhow::Result<Response> {
    crate::observe::scoped(observer, || {
        let analysis = load(request)?;
        let e = entry(&analysis);
        let json = e
            .run_json(&analysis, &request.options)
            .unwrap_or_else(|| unreachable!("entry() holds the analysis"))?;
        Ok(Response {
            kind: e.name(),
            json,
        })
    })
}

/// Run the request's analysis as kind `K`, reporting to `observer`: its typed document.
///
/// # Errors
/// As [`run`]; a file of another kind (the message names the command that runs it).
pub fn run_as<K: Kind>(
    request: &Request<'_>,
    observer: Arc<dyn Observer>,
) -> anyhow::Result<K::Document> {
    crate::observe::scoped(observer, || {
        let analysis = load(request)?;
        let s = scenario_as::<K>(&analysis, request.origin)?;
        K::run(s, &request.options)
    })
}

/// `analysis`'s scenario as kind `K`, or the error that `origin` is a file of another kind.
///
/// # Errors
/// The file is of another kind.
pub fn scenario_as<'a, K: Kind>(
    analysis: &'a Analysis,
    origin: &Path,
) -> anyhow::Result<&'a K::Scenario> {
    K::scenario(analysis).ok_or_else(|| crate::cmd::wrong_kind(origin, K::NAME, analysis.kind()))
}

/// One kind as `alignlab kinds --json` lists it.
#[derive(Debug, serde::Serialize)]
pub struct KindInfo {
    /// The value of `analysis` in its files.
    pub name: &'static str,
    /// The command that runs its files (`null`: the report runs them).
    pub command: Option<&'static str>,
    /// The schema of its `--json` document (`alignlab schema NAME`), if it has one.
    pub schema: Option<&'static str>,
}

/// Every kind, for `alignlab kinds`.
#[must_use]
pub fn infos() -> Vec<KindInfo> {
    KINDS
        .iter()
        .map(|k| KindInfo {
            name: k.name(),
            command: k.command(),
            schema: k.schema().map(crate::schema::Document::name),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_registry_names_every_kind_the_scenario_crate_resolves_once() {
        let names: Vec<&str> = KINDS.iter().map(|k| k.name()).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "a kind listed twice: {names:?}");
        let mut theirs = alignlab_scenario::ANALYSIS_KINDS.to_vec();
        theirs.sort_unstable();
        assert_eq!(sorted, theirs);
    }

    /// Counts what a run tells its observer.
    #[derive(Default)]
    struct Counting {
        steps: std::sync::atomic::AtomicUsize,
        done: std::sync::atomic::AtomicUsize,
    }

    impl Observer for Counting {
        fn progress(&self, _: crate::observe::Progress<'_>) {
            self.steps
                .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        fn progress_done(&self) {
            self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
    }

    fn request<'a>(text: &'a str, overrides: &'a [String], options: RunOptions) -> Request<'a> {
        Request {
            text,
            origin: Path::new("analyses/test.toml"),
            overrides,
            files: &crate::load::EmbeddedFiles,
            limits: Limits::default(),
            options,
        }
    }

    #[test]
    fn the_entry_point_gives_the_commands_document() {
        let text = crate::report::embedded("table1.toml").expect("embedded");
        let r = run(
            &request(text, &[], RunOptions::default()),
            Arc::new(crate::observe::Silent),
        )
        .expect("table1 runs");
        assert_eq!(r.kind, "observability");
        assert_eq!(r.json["analysis"], "observability");
        // The typed document is the same document.
        let typed = run_as::<Observability>(
            &request(text, &[], RunOptions::default()),
            Arc::new(crate::observe::Silent),
        )
        .expect("table1 runs");
        assert_eq!(serde_json::to_value(&typed).expect("json"), r.json);
        // An override reaches the run, and drops the paper's values of the cases it changes.
        let set = ["latitude_deg=30".to_owned()];
        let moved = run(
            &request(text, &set, RunOptions::default()),
            Arc::new(crate::observe::Silent),
        )
        .expect("table1 at 30° runs");
        assert_ne!(moved.json["scenario"], r.json["scenario"]);
        assert!(moved.json["cases"][0]["paper_rank"].is_null());
        assert!(!r.json["cases"][0]["paper_rank"].is_null());
    }

    #[test]
    fn a_file_of_another_kind_is_refused_by_name() {
        let text = crate::report::embedded("table1.toml").expect("embedded");
        let e = run_as::<Sensitivity>(
            &request(text, &[], RunOptions::default()),
            Arc::new(crate::observe::Silent),
        )
        .expect_err("an observability file");
        let msg = format!("{e:#}");
        assert!(msg.contains("alignlab observability"), "{msg}");
    }

    #[test]
    fn the_observer_hears_the_monte_carlo_runs_unless_quiet() {
        let text = crate::report::embedded("table3.toml").expect("embedded");
        let options = RunOptions {
            runs: Some(2),
            quiet: false,
            rows: false,
        };
        let seen = Arc::new(Counting::default());
        let r = run(&request(text, &[], options), seen.clone()).expect("table3 runs");
        assert_eq!(r.kind, "filter");
        let steps = seen.steps.load(std::sync::atomic::Ordering::Relaxed);
        assert!(steps >= 2 && steps % 2 == 0, "{steps} progress steps");
        assert_eq!(seen.done.load(std::sync::atomic::Ordering::Relaxed), 1);
        let quiet = Arc::new(Counting::default());
        let options = RunOptions {
            runs: Some(2),
            quiet: true,
            rows: false,
        };
        run(&request(text, &[], options), quiet.clone()).expect("table3 runs");
        assert_eq!(quiet.steps.load(std::sync::atomic::Ordering::Relaxed), 0);
    }

    #[test]
    fn the_observer_hears_the_sweep_rows_when_asked() {
        #[derive(Default)]
        struct Rows(std::sync::Mutex<Vec<String>>);
        impl Observer for Rows {
            fn row(&self, line: &str) {
                self.0.lock().expect("rows").push(line.to_owned());
            }
        }
        let text = crate::report::embedded("sweep-ramp.toml").expect("embedded");
        let set = [
            "sweep.family.0.ranges.initial_rate_deg_s.points=3".to_owned(),
            "sweep.family.0.ranges.acceleration_deg_s2.points=2".to_owned(),
            "sweep.refine=false".to_owned(),
        ];
        let rows = Arc::new(Rows::default());
        let options = RunOptions {
            quiet: true,
            rows: true,
            ..RunOptions::default()
        };
        let r = run(&request(text, &set, options), rows.clone()).expect("the small sweep runs");
        assert_eq!(r.kind, "sweep");
        let lines = rows.0.lock().expect("rows").clone();
        assert!(lines[0].starts_with("family,source,index,"), "{lines:?}");
        assert_eq!(lines.len(), 1 + 3 * 2, "{lines:?}");
        // Without asking, no rows.
        let none = Arc::new(Rows::default());
        run(&request(text, &set, RunOptions::default()), none.clone()).expect("runs");
        assert!(none.0.lock().expect("rows").is_empty());
    }

    #[test]
    fn every_embedded_analysis_has_its_kind_in_the_registry() {
        for src in crate::report::sources(None).expect("embedded analyses") {
            let files = crate::load::Recording::new(src.files.as_ref());
            let a = crate::load::analysis_from_text(&src.text, &src.origin, &[], &files)
                .expect("the embedded analyses resolve");
            assert_eq!(entry(&a).name(), a.kind(), "{}", src.name);
            assert!(by_name(a.kind()).is_some());
        }
    }
}
