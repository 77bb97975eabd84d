//! `alignlab allan`: its arguments in, its document and files out (see `alignlab_app::cmd::allan`).

use crate::cli::AllanArgs;
use alignlab_allan::{
    AllanPoint, Preset, bootstrap, cluster_sizes, fit_noise, overlapping_adev, parse_presets,
    parse_record_csv,
};
use alignlab_app::cmd::allan::*;
use alignlab_app::load::BadInput;
use std::fmt::Write as _;

fn presets(args: &AllanArgs) -> anyhow::Result<Vec<Preset>> {
    let (text, origin) = match &args.presets {
        Some(f) => (
            alignlab_app::load::read_input(f).map_err(BadInput)?,
            f.display().to_string(),
        ),
        None => (
            alignlab_allan::BUILT_IN_PRESETS.to_owned(),
            "the built-in presets".into(),
        ),
    };
    parse_presets(&text).map_err(|e| BadInput(format!("{origin}: {e}")).into())
}

/// `alignlab allan …`.
pub fn main(args: &AllanArgs) -> anyhow::Result<()> {
    if args.list_presets || args.preset.is_some() {
        let list = presets(args)?;
        if let Some(name) = &args.preset {
            let p = list.iter().find(|p| &p.name == name).ok_or_else(|| {
                BadInput(format!(
                    "--preset {name:?}: no such preset (the presets: {})",
                    list.iter()
                        .map(|p| p.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })?;
            if let Some(t) = args.correlation_time_s
                && !(t.is_finite() && t > 0.0)
            {
                return Err(
                    BadInput(format!("--correlation-time-s {t}: expected a time > 0 s")).into(),
                );
            }
            return crate::output::stdout(&preset_block(p, args.correlation_time_s));
        }
        let mut s = String::new();
        for p in &list {
            let _ = writeln!(
                s,
                "{:<14} {:<28} N {} °/√h, bias instability {} °/h\n{:<14} source: {}",
                p.name,
                p.class,
                p.arw_deg_rt_h.map_or("–".into(), |v| v.to_string()),
                p.bias_instability_deg_h
                    .map_or("–".into(), |v| v.to_string()),
                "",
                p.source.as_deref().unwrap_or_default()
            );
        }
        return crate::output::stdout(&s);
    }
    let Some(file) = &args.file else {
        return Err(BadInput(
            "alignlab allan: give a static gyro record (alignlab allan FILE.csv) or --preset NAME"
                .into(),
        )
        .into());
    };
    if !(1..=64).contains(&args.per_octave) {
        return Err(BadInput(format!(
            "--per-octave {}: expected 1 to 64",
            args.per_octave
        ))
        .into());
    }
    if args.replicas == 1 || args.replicas > 10_000 {
        return Err(BadInput(format!(
            "--replicas {}: expected 0 (the least-squares σ) or 2 to 10000",
            args.replicas
        ))
        .into());
    }
    let text = alignlab_app::load::read_input(file).map_err(BadInput)?;
    let record = parse_record_csv(&text, args.column.as_deref(), args.interval_s)
        .map_err(|e| BadInput(format!("{}: {e}", file.display())))?;
    let outputs = super::outputs(args.out.as_deref(), args.csv.as_deref(), args.force)?;
    let n = record.rates().len();
    let ms = cluster_sizes(n, args.per_octave).map_err(|e| BadInput(e.to_string()))?;
    let points = overlapping_adev(&record, &ms).map_err(|e| BadInput(e.to_string()))?;
    // The fit on octave-spaced points (the least correlated), whatever the plot's density.
    let octaves: Vec<AllanPoint> = points
        .iter()
        .filter(|p| p.m.is_power_of_two())
        .copied()
        .collect();
    let octave_ms: Vec<usize> = octaves.iter().map(|p| p.m).collect();
    let mut fit = fit_noise(&octaves).map_err(|e| BadInput(format!("{}: {e}", file.display())))?;
    if args.replicas >= 2 {
        fit = bootstrap(
            &fit,
            n,
            record.interval_s(),
            &octave_ms,
            args.replicas,
            args.seed,
        )
        .map_err(|e| anyhow::anyhow!("{}: bootstrap: {e}", file.display()))?;
    }
    let origin = format!(
        "{}{} ({n} samples at {} s)",
        file.display(),
        args.column
            .as_deref()
            .map(|c| format!(", column {c}"))
            .unwrap_or_default(),
        record.interval_s()
    );
    let block = noise_block(&fit, &origin);
    if let Some(path) = &args.noise {
        crate::output::write_file(path, block.as_bytes(), "--noise", args.force)?;
    }
    let out = AllanOutput {
        analysis: "allan",
        alignlab_version: alignlab_app::cmd::VERSION,
        file: file.display().to_string(),
        column: args.column.clone(),
        samples: n,
        interval_s: record.interval_s(),
        points,
        fit,
        noise_block: block,
    };
    super::write_outputs(
        outputs,
        args.quiet,
        || csv_files(&out),
        |dir| write_plot(&out, dir),
    )?;
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text_of(&out))
    }
}
