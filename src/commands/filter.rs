//! `alignlab filter`: its arguments in, its document and files out (see `alignlab_app::cmd::filter`).

use crate::cli::FilterArgs;
use alignlab_app::cmd::filter::*;
use alignlab_scenario::Analysis;
use anyhow::Context as _;

/// `alignlab filter FILE [--json] [--runs N] [--out DIR] [--set K=V]…`
pub fn main(args: &FilterArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let analysis =
        alignlab_app::load::analysis_noting_model(file, &args.analysis.set, args.analysis.quiet)?;
    let estimate = alignlab_app::work::estimate(&analysis, args.runs);
    estimate
        .check(limits)
        .with_context(|| file.display().to_string())?;
    let Analysis::Filter(scenario) = analysis else {
        return Err(alignlab_app::cmd::wrong_kind(
            file,
            "filter",
            analysis.kind(),
        ));
    };
    let quiet = args.analysis.quiet;
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
    )?;
    let result = run_with_progress(&scenario, args.runs, quiet)?;
    super::write_outputs(
        outputs,
        quiet,
        || csv_files(&result),
        |dir| write_figures(&result, dir),
    )?;
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result.output)?)
    } else {
        crate::output::stdout(&text(&result.output))
    }
}
