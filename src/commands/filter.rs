//! `alignlab filter`: its arguments in, its document and files out (see `alignlab_app::cmd::filter`).

use crate::cli::{FilterArgs, FilterCommand, FilterMergeArgs};
use alignlab_app::cmd::filter::*;
use alignlab_app::kinds::{self, Filter, Kind as _, RunOptions};
use alignlab_scenario::Analysis;
use anyhow::Context as _;

/// `alignlab filter FILE [--json] [--runs N] [--out DIR] [--set K=V]…`, `--shard I/N`,
/// `merge` and `plan`.
pub fn main(args: &FilterArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    match &args.command {
        Some(FilterCommand::Plan(plan)) => {
            return super::plan::main(plan, alignlab_app::cmd::plan::Kind::Filter);
        }
        Some(FilterCommand::Merge(m)) => return merge_main(m),
        None => {}
    }
    let Some(analysis_args) = &args.analysis else {
        return Err(alignlab_app::load::BadInput(
            "alignlab filter: give an analysis file (alignlab filter FILE.toml), or `merge` or `plan`"
                .into(),
        )
        .into());
    };
    let file = &analysis_args.file;
    let quiet = analysis_args.quiet;
    if let Some(spec) = &args.shard {
        return shard_main(analysis_args, args.runs, spec, limits);
    }
    let analysis = kinds::open(file, &analysis_args.set, quiet, limits, args.runs)?;
    let scenario = kinds::scenario_as::<Filter>(&analysis, file)?;
    let outputs = super::outputs(
        args.out.as_deref(),
        analysis_args.csv.as_deref(),
        analysis_args.force,
    )?;
    let options = RunOptions {
        runs: args.runs,
        quiet,
        rows: false,
    };
    let result = Filter::run(scenario, &options)?;
    super::write_outputs(
        outputs,
        quiet,
        || csv_files(&result),
        |dir| write_figures(&result, dir),
    )?;
    if analysis_args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result.output)?)
    } else {
        crate::output::stdout(&text(&result.output))
    }
}

/// `alignlab filter FILE --shard I/N`: the shard's Monte Carlo runs, as JSON.
fn shard_main(
    analysis_args: &crate::cli::AnalysisArgs,
    runs: Option<usize>,
    spec: &str,
    limits: alignlab_app::work::Limits,
) -> anyhow::Result<()> {
    let file = &analysis_args.file;
    let analysis =
        alignlab_app::load::analysis_noting_model(file, &analysis_args.set, analysis_args.quiet)?;
    let mut estimate = alignlab_app::work::estimate(&analysis, runs);
    let Analysis::Filter(scenario) = &analysis else {
        return Err(alignlab_app::cmd::wrong_kind(
            file,
            "filter",
            analysis.kind(),
        ));
    };
    // A shard runs its share of the Monte Carlo (the merge does the rest).
    let (_, count) = shard_spec(spec, runs.unwrap_or(scenario.monte_carlo.runs))?;
    estimate.scale_work(1.0 / count as f64);
    estimate
        .check(limits)
        .with_context(|| file.display().to_string())?;
    let s = shard(scenario, runs, spec, analysis_args.quiet)?;
    crate::output::stdout_line(&serde_json::to_string(&s)?)
}

/// `alignlab filter merge FILE (SHARD… | --shard-dir DIR --shards N) [--json] [--out DIR]`.
fn merge_main(args: &FilterMergeArgs) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let analysis =
        alignlab_app::load::analysis_noting_model(file, &args.analysis.set, args.analysis.quiet)?;
    let Analysis::Filter(scenario) = analysis else {
        return Err(alignlab_app::cmd::wrong_kind(
            file,
            "filter",
            analysis.kind(),
        ));
    };
    let paths = match (&args.shard_dir, args.count) {
        (Some(dir), Some(n)) => alignlab_app::cmd::plan::shard_files(dir, n)?,
        _ => args.shards.clone(),
    };
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
    )?;
    let result = merge(&scenario, args.runs, &paths)?;
    super::write_outputs(
        outputs,
        args.analysis.quiet,
        || csv_files(&result),
        |dir| write_figures(&result, dir),
    )?;
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result.output)?)
    } else {
        crate::output::stdout(&text(&result.output))
    }
}
