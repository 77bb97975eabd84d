//! `alignlab estimate`: its arguments in, its document and files out (see `alignlab_app::cmd::estimate`).

use crate::cli::EstimateArgs;
use alignlab_app::cmd::estimate::{EstimateOptions, csv_files, figures, run, text_of};
use alignlab_app::load::BadInput;

/// `alignlab estimate FILE --record RECORD`.
pub fn main(args: &EstimateArgs) -> anyhow::Result<()> {
    let record_text = alignlab_app::load::read_input(&args.record).map_err(BadInput)?;
    let text = alignlab_app::load::read_input(&args.file).map_err(BadInput)?;
    let outputs = super::outputs(args.out.as_deref(), args.csv.as_deref(), args.force)?;
    let options = EstimateOptions {
        models: args
            .models
            .split(',')
            .map(|m| m.trim().to_owned())
            .collect(),
        lags: args.lags,
        set: args.set.clone(),
    };
    let out = run(&options, &args.file, &text, &args.record, &record_text)?;
    super::write_outputs(
        outputs,
        args.quiet,
        || csv_files(&out),
        |dir| alignlab_app::cmd::render_figures(figures(&out), dir),
    )?;
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text_of(&out))
    }
}
