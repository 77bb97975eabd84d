//! `alignlab subsets`: its arguments in, its document and files out (see `alignlab_app::cmd::subsets`).

use crate::cli::FigureArgs;
use alignlab_app::cmd::subsets::*;
use alignlab_scenario::Analysis;
use anyhow::Context as _;

/// `alignlab subsets FILE [--json] [--out DIR] [--set K=V]…`
pub fn main(args: &FigureArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    let file = &args.analysis.file;
    let analysis =
        alignlab_app::load::analysis_noting_model(file, &args.analysis.set, args.analysis.quiet)?;
    alignlab_app::work::check(&analysis, None, limits)
        .with_context(|| file.display().to_string())?;
    let Analysis::Subsets(scenario) = analysis else {
        return Err(alignlab_app::cmd::wrong_kind(
            file,
            "subsets",
            analysis.kind(),
        ));
    };
    let outputs = super::outputs(
        args.out.as_deref(),
        args.analysis.csv.as_deref(),
        args.analysis.force,
    )?;
    let out = run(&scenario)?;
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
