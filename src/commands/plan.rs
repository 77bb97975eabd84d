//! `alignlab plan`: its arguments in, its document and files out (see `alignlab_app::cmd::plan`).

use crate::cli::PlanArgs;
use alignlab_app::cmd::plan::*;
use alignlab_app::load::BadInput;
use alignlab_scenario::Analysis;
use std::fmt::Write as _;
use std::path::Path;

/// What `--missing` needs of a plan folder's `plan.json`.
#[derive(Debug, serde::Deserialize)]
struct PlanFile {
    analysis: String,
    set: Vec<String>,
    shards: usize,
    arrays: Vec<Array>,
}

/// The analysis of `file` (with `set`) as the plan's kind needs it.
fn load(file: &Path, set: &[String], kind: Kind) -> anyhow::Result<Analysis> {
    let analysis = alignlab_app::load::analysis_noting_model(file, set, false)?;
    match (&analysis, kind) {
        (Analysis::Sweep(_), Kind::Sweep) | (Analysis::Filter(_), Kind::Filter) => Ok(analysis),
        _ => Err(alignlab_app::cmd::wrong_kind(
            file,
            kind.command(),
            analysis.kind(),
        )),
    }
}

fn planned(analysis: &Analysis) -> Planned<'_> {
    match analysis {
        Analysis::Sweep(s) => Planned::Sweep(s.as_ref()),
        Analysis::Filter(s) => Planned::Filter(s.as_ref()),
        _ => unreachable!("checked by load"),
    }
}

/// `alignlab sweep|filter plan FILE --missing --dir DIR`: the shards to rerun and
/// `resume.sh`.
fn resume(args: &PlanArgs, kind: Kind) -> anyhow::Result<()> {
    let dir = &args.dir;
    let plan_file = dir.join("plan.json");
    let old: PlanFile = std::fs::read_to_string(&plan_file)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .filter(|p: &PlanFile| p.analysis == kind.document())
        .ok_or_else(|| {
            BadInput(format!(
                "--missing: {} is not a plan folder of `alignlab {} plan` (no readable plan.json of one); run `alignlab {} plan` into it first",
                dir.display(),
                kind.command(),
                kind.command()
            ))
        })?;
    // The tasks ran with the plan's overrides: the fingerprints are checked against those.
    if !args.set.is_empty() && args.set != old.set {
        return Err(BadInput(format!(
            "--set: {} was planned with --set {:?}; --missing uses the plan's overrides (leave --set out)",
            dir.display(),
            old.set
        ))
        .into());
    }
    let analysis = load(&args.file, &old.set, kind)?;
    let mut text = String::new();
    let n = old.shards;
    let missing = missing_shards(&dir.join("shards"), planned(&analysis), n);
    if missing.is_empty() {
        let _ = writeln!(
            text,
            "all {n} shards are in {}; submit merge.sbatch if {}.json is not there yet",
            dir.join("shards").display(),
            kind.command()
        );
        return crate::output::stdout(&text);
    }
    let mut per: Vec<Vec<usize>> = vec![Vec::new(); old.arrays.len()];
    for (i, why) in &missing {
        let _ = writeln!(text, "shard {i}/{n}: {why}");
        let Some(k) = old
            .arrays
            .iter()
            .position(|a| *i > a.offset && *i <= a.offset + a.size)
        else {
            return Err(BadInput(format!(
                "{}: its arrays do not cover shard {i} of {n} (the file was edited?)",
                plan_file.display()
            ))
            .into());
        };
        per[k].push(i - old.arrays[k].offset);
    }
    write(
        dir,
        "resume.sh",
        &submit_script(kind, &old.arrays, Some(&per)),
    )?;
    let _ = writeln!(
        text,
        "{} of {n} shards to rerun; wrote {}: it resubmits only those tasks and the merge",
        missing.len(),
        dir.join("resume.sh").display()
    );
    crate::output::stdout(&text)
}

/// Write `text` to `dir/name` atomically (a temporary file renamed over it), executable
/// when it is a script.
fn write(dir: &Path, name: &str, text: &str) -> anyhow::Result<()> {
    use std::io::Write as _;
    let target = dir.join(name);
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let r = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(text.as_bytes())?;
        f.sync_all()?;
        #[cfg(unix)]
        if name.ends_with(".sh") || name.ends_with(".sbatch") {
            use std::os::unix::fs::PermissionsExt as _;
            std::fs::set_permissions(&tmp, std::fs::Permissions::from_mode(0o755))?;
        }
        std::fs::rename(&tmp, &target)
    })();
    if let Err(e) = r {
        let _ = std::fs::remove_file(&tmp);
        return Err(anyhow::anyhow!("cannot write {}: {e}", target.display()));
    }
    Ok(())
}

/// `alignlab sweep plan FILE …` or `alignlab filter plan FILE …`.
pub fn main(args: &PlanArgs, kind: Kind) -> anyhow::Result<()> {
    if args.missing {
        return resume(args, kind);
    }
    let analysis = load(&args.file, &args.set, kind)?;
    let shard_format = match (&args.shard_format, kind) {
        (Some(f), _) => alignlab_app::cmd::sweep_stream::ShardFormat::parse(f)?,
        (None, Kind::Sweep) => alignlab_app::cmd::sweep_stream::ShardFormat::Arrow,
        (None, Kind::Filter) => alignlab_app::cmd::sweep_stream::ShardFormat::Json,
    };
    let options = PlanOptions {
        shard_format,
        shards: args.shards,
        task_minutes: args.task_minutes,
        max_array_size: args.max_array_size,
        cpus_per_task: args.cpus_per_task,
        alignlab: args.alignlab.clone(),
        set: args.set.clone(),
    };
    let p = plan(&args.file, &analysis, planned(&analysis), &options)?;
    let name = format!(
        "alignlab-{}",
        args.file
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| kind.command().into())
    );
    let dir = &args.dir;
    std::fs::create_dir_all(dir).map_err(|e| BadInput(format!("--dir {}: {e}", dir.display())))?;
    for a in &p.arrays {
        write(dir, &a.script, &array_script(&p, a, &name))?;
    }
    write(dir, "merge.sbatch", &merge_script(&p, &name))?;
    write(dir, "submit.sh", &submit_script(kind, &p.arrays, None))?;
    write(
        dir,
        "plan.json",
        &format!("{}\n", serde_json::to_string_pretty(&p)?),
    )?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "{} {} in {} shard{}: {} job array{} of at most {} tasks (MaxArraySize {}), then a merge",
        p.candidates,
        kind.items(),
        p.shards,
        if p.shards == 1 { "" } else { "s" },
        p.arrays.len(),
        if p.arrays.len() == 1 { "" } else { "s" },
        args.max_array_size - 1,
        args.max_array_size
    );
    let _ = writeln!(
        text,
        "each task: about {:.2e} work units, {} to {} on {} CPU{} (time limit {})",
        p.task_work,
        duration(p.task_seconds.0),
        duration(p.task_seconds.1),
        p.cpus_per_task,
        if p.cpus_per_task == 1 { "" } else { "s" },
        slurm_time(p.task_limit_s)
    );
    if args.task_minutes.is_some() && kind == Kind::Sweep && p.shards == p.candidates {
        let _ = writeln!(
            text,
            "(one candidate per shard: more shards than candidates would be empty)"
        );
    }
    if args.task_minutes.is_some()
        && kind == Kind::Filter
        && p.shards == alignlab_filter::run_blocks(p.candidates).len()
    {
        let _ = writeln!(
            text,
            "(one block of runs per shard: a shard holds whole blocks, so there are no more shards)"
        );
    }
    let _ = writeln!(
        text,
        "shard files ({}): about {} in all ({} per shard)",
        p.shard_format.extension(),
        bytes(p.shard_bytes),
        bytes(p.shard_bytes / p.shards as f64)
    );
    let _ = writeln!(
        text,
        "wrote {}: run `{}` on the cluster's login node; if a task fails, `alignlab {} plan {} --dir {} --missing` finds the shards to rerun",
        dir.display(),
        dir.join("submit.sh").display(),
        kind.command(),
        args.file.display(),
        dir.display(),
    );
    crate::output::stdout(&text)
}
