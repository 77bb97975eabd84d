//! `alignlab sweep plan FILE`: a sweep split into a Slurm job array, and its resumption.
//!
//! The plan is a folder of shell scripts, written from the resolved analysis and the cluster's
//! limits, that runs `alignlab sweep FILE --shard I/N` for I = 1…N as array tasks and then
//! `alignlab sweep merge` as a job that depends on all of them:
//!
//! | file | what |
//! |---|---|
//! | `array-K.sbatch` | the K-th job array: tasks I = offset + 1 … offset + size |
//! | `merge.sbatch` | merges `shards/` into `sweep.json` (and `sweep/` CSV) |
//! | `submit.sh` | submits every array, then the merge with `afterok` on all of them |
//! | `plan.json` | what was planned: N, the arrays, the estimates, the command |
//!
//! Slurm refuses an array index at or above `MaxArraySize` (1001 by default), so N shards
//! are spread over ⌈N / (MaxArraySize − 1)⌉ arrays whose task ids all start at 1; the task's
//! shard is the array's offset plus its task id. Each task writes `shards/shard-I.json.part`
//! and renames it to `shards/shard-I.json` only when alignlab has succeeded, so a file of
//! that name is always a whole shard (a task killed by its time limit leaves only `.part`).
//!
//! `plan --missing` reads the folder's `shards/`, names the shards that are absent or
//! damaged (unreadable, truncated, of another sweep or another N) and writes `resume.sh`,
//! which resubmits only those tasks (`sbatch --array=3,7-9 array-1.sbatch`) and the merge.

use super::sweep_stream::ShardFormat;
use crate::load::BadInput;
use alignlab_scenario::{Analysis, FilterScenario, SweepScenario};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Slurm's default `MaxArraySize`: array indices must be below it.
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// Bytes of shard JSON per evaluated profile, about (measured: 1.1-1.3 kB on the paper's
/// families, pretty-printed, four to six parameters).
const SHARD_BYTES_PER_PROFILE: f64 = 1200.0;

/// Bytes of an Arrow shard (LZ4-compressed record batches) per evaluated profile, about
/// (measured: 88-91 B on the paper's families and the ramp sweep, a third to two thirds of
/// them infeasible), and of its header (the scenario and definitions, in the schema at the
/// file's start and again in its footer: about 114 kB for seven families).
const ARROW_BYTES_PER_PROFILE: f64 = 100.0;
const ARROW_BYTES_PER_SHARD: f64 = 120e3;

/// Bytes of a filter shard per Monte Carlo run and scheme, about (compact JSON: the final
/// error and variance of every state, the NEES and the target's two numbers).
const FILTER_BYTES_PER_RUN_SCHEME: f64 = 900.0;

/// Seconds per 10⁹ work units on one core: the upper end of the work estimate's calibration
/// (0.05 to 0.5 s), so a task's time limit errs long.
const SECONDS_PER_GIGA_UNIT: f64 = 0.5;

/// The shortest time limit a task is given, s (start-up, reading the file, a slow node).
const MIN_TASK_LIMIT_S: f64 = 300.0;

/// One job array of the plan.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Array {
    /// Script name, in the plan folder.
    pub script: String,
    /// The shard of task id 1 is `offset + 1`.
    pub offset: usize,
    /// Tasks (ids 1 … size).
    pub size: usize,
}

/// What a plan shards: a sweep's candidates or a filter study's Monte Carlo runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `alignlab sweep plan`.
    Sweep,
    /// `alignlab filter plan`.
    Filter,
}

impl Kind {
    /// The command's name.
    #[must_use]
    pub fn command(self) -> &'static str {
        match self {
            Self::Sweep => "sweep",
            Self::Filter => "filter",
        }
    }

    /// The plan document's `analysis`.
    #[must_use]
    pub fn document(self) -> &'static str {
        match self {
            Self::Sweep => "sweep_plan",
            Self::Filter => "filter_plan",
        }
    }

    /// What is split: `candidates` or `runs`.
    #[must_use]
    pub fn items(self) -> &'static str {
        match self {
            Self::Sweep => "candidates",
            Self::Filter => "Monte Carlo runs",
        }
    }
}

/// A planned sweep or Monte Carlo.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Plan {
    /// "sweep_plan" or "filter_plan".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The analysis file, absolute (the tasks read it there).
    pub file: PathBuf,
    /// Overrides passed to every task.
    pub set: Vec<String>,
    /// Shards N.
    pub shards: usize,
    /// Candidates of the whole sweep, or runs of the whole Monte Carlo.
    pub candidates: usize,
    /// The shard files' format.
    pub shard_format: ShardFormat,
    /// The job arrays.
    pub arrays: Vec<Array>,
    /// CPUs per task.
    pub cpus_per_task: usize,
    /// Estimated work of one task, work units.
    pub task_work: f64,
    /// Estimated time of one task, s: (low, high).
    pub task_seconds: (f64, f64),
    /// The time limit each task asks for, s.
    pub task_limit_s: f64,
    /// Estimated bytes of all shard files.
    pub shard_bytes: f64,
    /// The command that runs alignlab on the nodes.
    pub alignlab: String,
}

/// Split `shards` tasks into arrays of at most `max_array_size − 1` tasks each.
///
/// # Errors
/// A `max_array_size` below 2 (no task id would be allowed).
pub fn arrays(shards: usize, max_array_size: usize) -> anyhow::Result<Vec<Array>> {
    if max_array_size < 2 {
        return Err(BadInput(format!(
            "--max-array-size = {max_array_size}: Slurm's MaxArraySize must be at least 2 (task ids are 1 … MaxArraySize − 1)"
        ))
        .into());
    }
    let per = max_array_size - 1;
    let count = shards.div_ceil(per);
    Ok((0..count)
        .map(|k| Array {
            script: format!("array-{}.sbatch", k + 1),
            offset: k * per,
            size: per.min(shards - k * per),
        })
        .collect())
}

/// Shard indices as a Slurm array spec: `3,7-9,12`.
#[must_use]
pub fn array_spec(ids: &[usize]) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < ids.len() {
        let start = ids[i];
        let mut end = start;
        while i + 1 < ids.len() && ids[i + 1] == end + 1 {
            i += 1;
            end = ids[i];
        }
        if !out.is_empty() {
            out.push(',');
        }
        if end == start {
            let _ = write!(out, "{start}");
        } else {
            let _ = write!(out, "{start}-{end}");
        }
        i += 1;
    }
    out
}

/// Quote `s` for a POSIX shell.
fn sh(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./=:+,@%".contains(&b))
    {
        s.to_owned()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Slurm's `--time` format, rounded up to whole minutes: `D-HH:MM:00`.
pub fn slurm_time(seconds: f64) -> String {
    let minutes = (seconds / 60.0).ceil().max(1.0) as u64;
    let (d, h, m) = (minutes / 1440, (minutes / 60) % 24, minutes % 60);
    format!("{d}-{h:02}:{m:02}:00")
}

pub fn duration(seconds: f64) -> String {
    if seconds < 1.0 {
        "under 1 s".to_owned()
    } else if seconds < 120.0 {
        format!("{seconds:.0} s")
    } else if seconds < 7200.0 {
        format!("{:.0} min", seconds / 60.0)
    } else {
        format!("{:.1} h", seconds / 3600.0)
    }
}

pub fn bytes(b: f64) -> String {
    if b < 1e6 {
        format!("{:.0} kB", b / 1e3)
    } else if b < 1e9 {
        format!("{:.0} MB", b / 1e6)
    } else {
        format!("{:.1} GB", b / 1e9)
    }
}

/// The cluster limits of a plan (the options of `alignlab sweep plan`).
#[derive(Debug, Clone)]
pub struct PlanOptions {
    /// Split into this many shards.
    pub shards: Option<usize>,
    /// Or: as many shards as it takes for each task to need at most this long (minutes).
    pub task_minutes: Option<f64>,
    /// The cluster's MaxArraySize.
    pub max_array_size: usize,
    /// CPUs per task.
    pub cpus_per_task: usize,
    /// The alignlab command on the cluster's nodes.
    pub alignlab: String,
    /// The overrides every task applies to the file.
    pub set: Vec<String>,
    /// The shard files' format (a Monte Carlo's are JSON).
    pub shard_format: ShardFormat,
}

/// What is planned: the sweep's or the filter study's resolved analysis.
#[derive(Clone, Copy, Debug)]
pub enum Planned<'a> {
    /// A sweep.
    Sweep(&'a SweepScenario),
    /// A filter study.
    Filter(&'a FilterScenario),
}

impl Planned<'_> {
    /// Its kind.
    #[must_use]
    pub fn kind(&self) -> Kind {
        match self {
            Self::Sweep(_) => Kind::Sweep,
            Self::Filter(_) => Kind::Filter,
        }
    }
}

/// The plan of `scenario` (from `file`, with `set`) for the cluster limits in `args`.
///
/// # Errors
/// Invalid limits (no shards, no CPUs, a non-positive task time).
pub fn plan(
    file: &Path,
    analysis: &Analysis,
    what: Planned<'_>,
    args: &PlanOptions,
) -> anyhow::Result<Plan> {
    let kind = what.kind();
    let (candidates, most) = match what {
        Planned::Sweep(scenario) => {
            let c = super::sweep::total_candidates(&scenario.families)?;
            (c, c.max(1))
        }
        Planned::Filter(scenario) => {
            if args.shard_format != ShardFormat::Json {
                return Err(BadInput(
                    "--shard-format arrow: a Monte Carlo's shards are JSON (give --shard-format json or leave it out)"
                        .into(),
                )
                .into());
            }
            let r = scenario.monte_carlo.runs;
            (r, alignlab_filter::run_blocks(r).len())
        }
    };
    if args.cpus_per_task == 0 {
        return Err(BadInput("--cpus-per-task = 0: a task needs at least one CPU".into()).into());
    }
    let work = crate::work::estimate(analysis, None).work();
    let cpus = args.cpus_per_task as f64;
    let seconds = |units: f64| {
        (
            units * 1e-9 * SECONDS_PER_GIGA_UNIT / 10.0 / cpus,
            units * 1e-9 * SECONDS_PER_GIGA_UNIT / cpus,
        )
    };
    let shards = match (args.shards, args.task_minutes) {
        (Some(_), Some(_)) => {
            return Err(BadInput(
                "--shards and --task-minutes: give one (the number of tasks, or the time each may take)"
                    .into(),
            )
            .into());
        }
        (Some(0), None) => {
            return Err(BadInput(format!(
                "--shards = 0: a {} needs at least one shard",
                kind.command()
            ))
            .into());
        }
        (Some(n), None) if kind == Kind::Filter && n > most => {
            return Err(BadInput(format!(
                "--shards = {n}: a Monte Carlo of {candidates} runs has {most} blocks of runs and a shard holds whole blocks (their sums keep the merge exact): at most {most} shards"
            ))
            .into());
        }
        (Some(n), None) => n,
        (None, Some(m)) if !(m.is_finite() && m > 0.0) => {
            return Err(BadInput(format!(
                "--task-minutes = {m}: a task's time must be a positive number of minutes"
            ))
            .into());
        }
        (None, Some(m)) => {
            let n = (seconds(work).1 / (m * 60.0)).ceil().max(1.0);
            if n > most as f64 { most } else { n as usize }
        }
        (None, None) => {
            return Err(BadInput(format!(
                "{} plan: give --shards N or --task-minutes M (the time one task may take)",
                kind.command()
            ))
            .into());
        }
    };
    let task_work = work / shards as f64;
    let task_seconds = seconds(task_work);
    let file =
        std::path::absolute(file).map_err(|e| BadInput(format!("{}: {e}", file.display())))?;
    let shard_bytes = match what {
        Planned::Sweep(_) => {
            candidates as f64
                * match args.shard_format {
                    ShardFormat::Json => SHARD_BYTES_PER_PROFILE,
                    ShardFormat::Arrow => ARROW_BYTES_PER_PROFILE,
                }
                + match args.shard_format {
                    ShardFormat::Json => 0.0,
                    ShardFormat::Arrow => ARROW_BYTES_PER_SHARD * shards as f64,
                }
        }
        Planned::Filter(s) => {
            candidates as f64 * s.schemes.len() as f64 * FILTER_BYTES_PER_RUN_SCHEME
        }
    };
    Ok(Plan {
        analysis: kind.document(),
        alignlab_version: super::VERSION,
        file,
        set: args.set.clone(),
        shards,
        candidates,
        shard_format: args.shard_format,
        arrays: arrays(shards, args.max_array_size)?,
        cpus_per_task: args.cpus_per_task,
        task_work,
        task_seconds,
        task_limit_s: (2.0 * task_seconds.1).max(MIN_TASK_LIMIT_S),
        shard_bytes,
        alignlab: args.alignlab.clone(),
    })
}

impl Plan {
    /// Its kind.
    #[must_use]
    pub fn kind(&self) -> Kind {
        if self.analysis == Kind::Filter.document() {
            Kind::Filter
        } else {
            Kind::Sweep
        }
    }
}

/// `alignlab sweep FILE --set …` or `alignlab filter FILE --set …` as the plan runs it.
fn command_of(p: &Plan, sub: &str) -> String {
    let mut c = format!(
        "{} {}{sub} {}",
        sh(&p.alignlab),
        p.kind().command(),
        sh(&p.file.to_string_lossy())
    );
    for s in &p.set {
        let _ = write!(c, " --set {}", sh(s));
    }
    c
}

/// The command of one task, for shard `"$I"`.
fn task_command(p: &Plan) -> String {
    let mut c = command_of(p, "");
    let _ = write!(c, " --shard \"$I/$N\"");
    if p.shard_format == ShardFormat::Arrow {
        c.push_str(" --shard-format arrow");
    }
    c.push_str(" --quiet");
    c
}

/// The script of one array.
pub fn array_script(p: &Plan, a: &Array, name: &str) -> String {
    format!(
        "#!/bin/bash
#SBATCH --job-name={name}
#SBATCH --array=1-{size}
#SBATCH --cpus-per-task={cpus}
#SBATCH --time={time}
#SBATCH --output=logs/shard-%A_%a.log
# Shards {first}-{last} of {n}; written by `alignlab {kind} plan`. Run from the plan folder.
set -euo pipefail
N={n}
I=$(({offset} + SLURM_ARRAY_TASK_ID))
export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"
mkdir -p shards
{cmd} > \"shards/shard-$I.{ext}.part\"
mv \"shards/shard-$I.{ext}.part\" \"shards/shard-$I.{ext}\"
",
        kind = p.kind().command(),
        ext = p.shard_format.extension(),
        size = a.size,
        cpus = p.cpus_per_task,
        time = slurm_time(p.task_limit_s),
        first = a.offset + 1,
        last = a.offset + a.size,
        n = p.shards,
        offset = a.offset,
        cmd = task_command(p),
    )
}

pub fn merge_script(p: &Plan, name: &str) -> String {
    let (what, command, out) = match p.kind() {
        Kind::Sweep => (
            "sweep.json and the CSV folder sweep/",
            format!(
                "{} sweep merge --shard-dir shards --shards {} --json --csv sweep --force",
                sh(&p.alignlab),
                p.shards
            ),
            "sweep.json",
        ),
        Kind::Filter => (
            "filter.json",
            format!(
                "{} --shard-dir shards --shards {} --json",
                command_of(p, " merge"),
                p.shards
            ),
            "filter.json",
        ),
    };
    format!(
        "#!/bin/bash
#SBATCH --job-name={name}-merge
#SBATCH --cpus-per-task={cpus}
#SBATCH --output=logs/merge-%j.log
# Merges the {n} shards into {what}; written by `alignlab {kind} plan`.
set -euo pipefail
export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"
{command} > {out}.part
mv {out}.part {out}
",
        cpus = p.cpus_per_task,
        n = p.shards,
        kind = p.kind().command(),
    )
}

/// `submit.sh` (every array) or `resume.sh` (`only`: the task ids to rerun per array).
pub fn submit_script(kind: Kind, arrays: &[Array], only: Option<&[Vec<usize>]>) -> String {
    let mut s = format!(
        "#!/bin/bash
# Submits the {}'s job arrays and the merge that waits for all of them; written by
# `alignlab {} plan`.
set -euo pipefail
cd \"$(dirname \"$0\")\"
mkdir -p logs shards
deps=\"\"
",
        kind.command(),
        kind.command()
    );
    for (k, a) in arrays.iter().enumerate() {
        let spec = match only {
            None => String::new(),
            Some(ids) if ids[k].is_empty() => continue,
            Some(ids) => format!(" --array={}", array_spec(&ids[k])),
        };
        let _ = writeln!(
            s,
            "id=$(sbatch --parsable{spec} {script})\nid=${{id%%;*}}\necho \"{script}: job $id\"\ndeps=\"$deps:$id\"",
            script = a.script
        );
    }
    s.push_str(
        "id=$(sbatch --parsable --dependency=\"afterok$deps\" merge.sbatch)\nid=${id%%;*}\necho \"merge.sbatch: job $id (after$deps)\"\n",
    );
    s
}

/// The file of shard `i` in `dir`: `shard-I.arrow` or `shard-I.json`, whichever exists
/// (the Arrow file when both do), else the `.json` name.
#[must_use]
pub fn shard_path(dir: &Path, i: usize) -> PathBuf {
    let arrow = dir.join(format!("shard-{i}.arrow"));
    if arrow.exists() {
        arrow
    } else {
        dir.join(format!("shard-{i}.json"))
    }
}

/// Shards `1…n` that `dir` does not hold whole: absent, unreadable, truncated, or a shard of
/// another analysis or of another N. Returns (index, why) in index order; every problem with
/// a file is a reason in the list.
pub fn missing_shards(dir: &Path, what: Planned<'_>, n: usize) -> Vec<(usize, String)> {
    let scenario = match what {
        Planned::Sweep(s) => s,
        Planned::Filter(s) => {
            return (1..=n)
                .filter_map(|i| {
                    let path = shard_path(dir, i);
                    if !path.exists() {
                        return Some((i, "absent".to_owned()));
                    }
                    super::filter::shard_problem(&path, s, None, i, n).map(|why| (i, why))
                })
                .collect();
        }
    };
    let fingerprints: Vec<String> = scenario
        .families
        .iter()
        .map(|f| f.definition.fingerprint())
        .collect();
    let mut out = Vec::new();
    for i in 1..=n {
        let path = shard_path(dir, i);
        if !path.exists() {
            out.push((i, "absent".to_owned()));
            continue;
        }
        match super::sweep_stream::shard_headers(std::slice::from_ref(&path)) {
            Err(e) => out.push((i, format!("damaged ({e:#})"))),
            Ok(h) => {
                let h = &h[0].1;
                let ours = h.families.len() == fingerprints.len()
                    && h.families
                        .iter()
                        .zip(&fingerprints)
                        .all(|(f, fp)| f.shard.fingerprint == *fp);
                let which = h
                    .families
                    .iter()
                    .all(|f| f.shard.shard.index == i && f.shard.shard.count == n);
                if !ours {
                    out.push((i, "a shard of another sweep".to_owned()));
                } else if !which {
                    let s = h.families[0].shard.shard;
                    out.push((i, format!("holds shard {}/{}", s.index, s.count)));
                }
            }
        }
    }
    out
}

/// The shard files `dir/shard-1 … dir/shard-n` (`.arrow` or `.json`, [`shard_path`]).
///
/// # Errors
/// `n = 0`, or shards absent from `dir` (named, as an array spec).
pub fn shard_files(dir: &Path, n: usize) -> anyhow::Result<Vec<PathBuf>> {
    if n == 0 {
        return Err(BadInput("--shards = 0: a merge has at least one shard".into()).into());
    }
    let files: Vec<PathBuf> = (1..=n).map(|i| shard_path(dir, i)).collect();
    let absent: Vec<usize> = (1..=n).filter(|i| !files[i - 1].is_file()).collect();
    if !absent.is_empty() {
        return Err(BadInput(format!(
            "--shard-dir {}: shard{} {} of {n} {} absent (`alignlab sweep plan FILE --missing` or `alignlab filter plan FILE --missing` writes a script that reruns them)",
            dir.display(),
            if absent.len() == 1 { "" } else { "s" },
            array_spec(&absent),
            if absent.len() == 1 { "is" } else { "are" },
        ))
        .into());
    }
    Ok(files)
}

/// Check that shard headers are one whole set `1/N … N/N`: each shard once, none missing,
/// all of the same N; name the shards that are not.
///
/// # Errors
/// Shards of different N, a shard given twice, shards missing (as an array spec).
pub fn check_shard_set(
    headers: &[(PathBuf, super::sweep_stream::ShardHeader)],
) -> anyhow::Result<()> {
    let spec = |h: &super::sweep_stream::ShardHeader| h.families[0].shard.shard;
    let Some((first_path, first)) = headers.first() else {
        return Ok(());
    };
    let n = spec(first).count;
    let mut seen: Vec<Option<&Path>> = vec![None; n];
    for (path, h) in headers {
        let s = spec(h);
        if s.count != n {
            return Err(BadInput(format!(
                "{} is shard {}/{} but {} is of {n} shards: every shard of a merge is of the same N",
                path.display(),
                s.index,
                s.count,
                first_path.display()
            ))
            .into());
        }
        match seen.get_mut(s.index.wrapping_sub(1)) {
            Some(Some(other)) => {
                return Err(BadInput(format!(
                    "shard {}/{n} given twice: {} and {}",
                    s.index,
                    other.display(),
                    path.display()
                ))
                .into());
            }
            Some(slot) => *slot = Some(path),
            None => {
                return Err(BadInput(format!(
                    "{}: shard {}/{n} is not a shard of 1…{n}",
                    path.display(),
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
            array_spec(&absent),
            if absent.len() == 1 { "is" } else { "are" },
            headers.len()
        ))
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_stay_below_max_array_size_and_tile_the_shards() {
        for (n, max) in [
            (1, 1001),
            (1000, 1001),
            (1001, 1001),
            (200_000, 1001),
            (7, 3),
        ] {
            let a = arrays(n, max).unwrap();
            assert!(a.iter().all(|a| a.size >= 1 && a.size < max), "{n} {max}");
            let mut next = 0;
            for x in &a {
                assert_eq!(x.offset, next);
                next += x.size;
            }
            assert_eq!(next, n);
        }
        assert_eq!(arrays(200_000, 1001).unwrap().len(), 200);
        assert_eq!(arrays(200_001, 1001).unwrap().len(), 201);
        assert!(arrays(5, 1).is_err());
    }

    #[test]
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[3, 7, 8, 9, 12]), "3,7-9,12");
        assert_eq!(array_spec(&[1]), "1");
        assert_eq!(array_spec(&[]), "");
        assert_eq!(array_spec(&[1, 2]), "1-2");
    }

    #[test]
    fn shell_quoting_and_times() {
        assert_eq!(sh("analyses/a.toml"), "analyses/a.toml");
        assert_eq!(sh("my file's.toml"), r"'my file'\''s.toml'");
        assert_eq!(sh("x=$(rm -rf /)"), "'x=$(rm -rf /)'");
        assert_eq!(slurm_time(300.0), "0-00:05:00");
        assert_eq!(slurm_time(86_401.0), "1-00:01:00");
    }
}
