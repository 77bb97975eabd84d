//! `alignlab filter`: its arguments in, its document and files out (see `alignlab_app::cmd::filter`).

use crate::cli::FilterArgs;
use alignlab_app::cmd::filter::*;
use alignlab_app::kinds::{self, Filter, Kind as _, RunOptions};

/// `alignlab filter FILE [--json] [--runs N] [--out DIR] [--set K=V]…`
pub fn main(args: &FilterArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let quiet = args.analysis.quiet;
    let analysis = kinds::open(file, &args.analysis.set, quiet, limits, args.runs)?;
    let scenario = kinds::scenario_as::<Filter>(&analysis, file)?;
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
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
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&result.output)?)
    } else {
        crate::output::stdout(&text(&result.output))
    }
}
