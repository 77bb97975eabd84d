//! `alignlab sweep`: its arguments in, its document and files out (see `alignlab_app::cmd::sweep`).

use crate::cli::{SweepArgs, SweepCommand};
use alignlab_app::cmd::sweep::*;
use alignlab_app::cmd::sweep_stream::{CsvStream, ShardFormat, parameter_columns};
use alignlab_app::load::BadInput;
use alignlab_sweep::ShardSpec;
use anyhow::Context as _;
use std::path::Path;

/// `alignlab sweep FILE …` and `alignlab sweep merge SHARD…`.
pub fn main(args: &SweepArgs, limits: alignlab_app::work::Limits) -> anyhow::Result<()> {
    if let Some(SweepCommand::Plan(plan)) = &args.merge {
        return super::plan::main(plan, alignlab_app::cmd::plan::Kind::Sweep);
    }
    if let Some(SweepCommand::Merge {
        shards,
        shard_dir,
        count,
        json,
        csv,
        force,
    }) = &args.merge
    {
        let shards = match (shard_dir, count) {
            (Some(dir), Some(n)) => alignlab_app::cmd::plan::shard_files(dir, *n)?,
            _ => shards.clone(),
        };
        let outputs = super::outputs(None, csv.as_deref(), *force)?;
        let out = merge(&shards, outputs.csv_dir())?;
        let best = best_profile_csv(&out.0)?;
        csv_done(out.1, outputs, args.quiet, &best)?;
        let out = out.0;
        return if *json {
            crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
        } else {
            crate::output::stdout(&text(&out))
        };
    }
    let Some(file) = &args.file else {
        return Err(BadInput(
            "alignlab sweep: give an analysis file (alignlab sweep FILE.toml) or `merge SHARD.json…`"
                .into(),
        )
        .into());
    };
    let analysis = alignlab_app::load::analysis_noting_model(file, &args.set, args.quiet)?;
    let shard = args
        .shard
        .as_deref()
        .map(|spec| ShardSpec::parse(spec).map_err(|e| BadInput(format!("--shard: {e}"))))
        .transpose()?;
    // A shard does 1/N of the sweep's evaluations (the merge does the rest).
    let mut estimate = alignlab_app::work::estimate(&analysis, None);
    if let Some(s) = shard {
        estimate.scale_work(1.0 / s.count as f64);
    }
    estimate
        .check(limits)
        .with_context(|| file.display().to_string())?;
    let scenario = alignlab_app::kinds::scenario_as::<alignlab_app::kinds::Sweep>(&analysis, file)?;
    let params = parameter_columns(scenario.families.iter().map(|f| &f.definition));
    if let Some(shard) = shard {
        if args.out.is_some() {
            return Err(BadInput(
                "--out with --shard: figures need the whole sweep; merge the shards first".into(),
            )
            .into());
        }
        let outputs = super::outputs(None, args.csv.as_deref(), args.force)?;
        let mut csv = outputs
            .csv_dir()
            .map(|p| CsvStream::new(p, params))
            .transpose()?;
        let format = ShardFormat::parse(&args.shard_format)?;
        if format == ShardFormat::Arrow && std::io::IsTerminal::is_terminal(&std::io::stdout()) {
            return Err(BadInput(
                "--shard-format arrow: the shard is a binary file; redirect standard output to one (> shard-I.arrow)"
                    .into(),
            )
            .into());
        }
        let bar = Bar::new(total_candidates(&scenario.families)?, args.quiet);
        let r = match format {
            ShardFormat::Json => {
                alignlab_app::cmd::sweep_stream::write_shard(scenario, shard, &bar, csv.as_mut())
            }
            ShardFormat::Arrow => alignlab_app::cmd::sweep_stream::write_shard_arrow(
                scenario,
                shard,
                &bar,
                csv.as_mut(),
                std::io::stdout().lock(),
            ),
        };
        bar.finish();
        r?;
        return csv_done(csv, outputs, args.quiet, &[]);
    }
    let outputs = super::outputs(args.out.as_deref(), args.csv.as_deref(), args.force)?;
    let mut csv = outputs
        .csv_dir()
        .map(|p| CsvStream::new(p, params))
        .transpose()?;
    let bar = Bar::new(total_candidates(&scenario.families)?, args.quiet);
    let out = run_with(scenario, Some(&bar), csv.as_mut());
    bar.finish();
    let out = out?;
    let figures = outputs
        .figures_dir()
        .map(|dir| write_figures(&out, dir, "sweep"))
        .transpose()?;
    let best = if outputs.csv().is_some() {
        best_profile_csv(&out)?
    } else {
        Vec::new()
    };
    csv_done(csv, outputs, args.quiet, &best)?;
    if let (Some(dir), Some(written), false) = (&args.out, figures, args.quiet) {
        super::wrote(dir, written.into_iter().map(|f| f.stem));
    }
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text(&out))
    }
}

/// Close the CSV stream, move the folders into place together, say which CSV files were
/// written.
fn csv_done(
    csv: Option<CsvStream>,
    outputs: super::Outputs,
    quiet: bool,
    extra: &[alignlab_app::csv::Csv],
) -> anyhow::Result<()> {
    if let Some(c) = csv {
        c.finish()?;
    }
    outputs.write_csv(extra)?;
    let dir = outputs.csv().map(Path::to_path_buf);
    outputs.commit()?;
    if let (Some(dir), false) = (dir, quiet) {
        let names = [
            alignlab_app::cmd::sweep_stream::EVALUATIONS_CSV,
            alignlab_app::cmd::sweep_stream::COLUMNS_CSV,
        ];
        for f in names
            .into_iter()
            .chain(extra.iter().map(|c| c.name.as_str()))
        {
            crate::output::note(&format!("wrote {}", dir.join(f).display()));
        }
    }
    Ok(())
}
