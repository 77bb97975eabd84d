//! `alignlab subsets`: its arguments in, its document and files out (see `alignlab_app::cmd::subsets`).

use crate::cli::FigureArgs;
use alignlab_app::cmd::subsets::*;
use alignlab_app::kinds::{self, Kind as _, RunOptions, Subsets};

/// `alignlab subsets FILE [--json] [--out DIR] [--set K=V]…`
pub fn main(args: &FigureArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let analysis = kinds::open(file, &args.analysis.set, args.analysis.quiet, limits, None)?;
    let scenario = kinds::scenario_as::<Subsets>(&analysis, file)?;
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
    )?;
    let out = Subsets::run(scenario, &RunOptions::default())?;
    let quiet = args.analysis.quiet;
    super::write_outputs(
        outputs,
        quiet,
        || csv_files(&out),
        |dir| write_figures(&out, dir, "subsets"),
    )?;
    if args.analysis.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text(&out))
    }
}
