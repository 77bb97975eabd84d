//! `alignlab estimate`: its arguments in, its document and files out (see `alignlab_app::cmd::estimate`).

use crate::cli::EstimateArgs;
use alignlab_app::cmd::estimate::*;
use alignlab_app::load::BadInput;
use alignlab_filter::{Measurements, innovation_stats, run_schemes};
use alignlab_scenario::Analysis;
use std::path::Path;

/// `alignlab estimate FILE --record RECORD`.
pub fn main(args: &EstimateArgs) -> anyhow::Result<()> {
    let file = &args.file;
    let record_text = alignlab_app::load::read_input(&args.record).map_err(BadInput)?;
    let (times, rows) = parse_record(&record_text)
        .map_err(|e| BadInput(format!("{}: {e}", args.record.display())))?;
    let text = alignlab_app::load::read_input(file).map_err(BadInput)?;
    let files = alignlab_app::load::RelativeFiles {
        base: file.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let mut fits = Vec::new();
    for model in args.models.split(',').map(str::trim) {
        let mut set = args.set.clone();
        set.push(format!("model={model}"));
        let a = alignlab_app::load::analysis_from_text(&text, file, &set, &files)?;
        let Analysis::Filter(fs) = a else {
            return Err(alignlab_app::cmd::wrong_kind(file, "filter", a.kind()));
        };
        let setup = fs.simulation(alignlab_filter::TransportFrame::Platform);
        let Some(scheme) = fs.schemes.first() else {
            return Err(BadInput(format!(
                "{}: filter.scheme: no scheme to fly",
                file.display()
            ))
            .into());
        };
        if scheme.scheme.frame != alignlab_filter::SchemeFrame::Platform {
            return Err(BadInput(format!(
                "{}: filter.scheme.0: a recording is flown in the platform frame only (its frame is built on the truth)",
                file.display()
            ))
            .into());
        }
        if let Some(&last) = times.last()
            && last > fs.profile.defined_until_s.unwrap_or(f64::INFINITY) + 1e-9
        {
            return Err(BadInput(format!(
                "{}: the record runs to {last} s, past the profile's table",
                args.record.display()
            ))
            .into());
        }
        let meas = Measurements::new(times.clone(), 2, &rows)
            .map_err(|e| BadInput(format!("{}: {e}", args.record.display())))?;
        let runs = run_schemes(
            &setup,
            std::slice::from_ref(&scheme.scheme),
            &meas,
            &setup.truth,
            &setup.truth,
            None,
            true,
        )
        .map_err(|e| anyhow::anyhow!("{} under model {model}: {e}", file.display()))?;
        let run = &runs[0];
        let trace = run.ekf.trace.as_ref().expect("recorded");
        let lags = args.lags.min(times.len() / 5).max(1);
        let innovations = innovation_stats(&trace.innovations, &trace.innovation_covariances, lags)
            .map_err(|e| anyhow::anyhow!("{model}: {e}"))?;
        let states = setup.model.states();
        let estimates = states
            .iter()
            .enumerate()
            .filter(|(_, s)| run.ekf.estimated.contains(**s))
            .map(|(i, s)| StateEstimate {
                state: s.name().to_owned(),
                estimate: run.ekf.estimate[i],
                sigma: run.ekf.covariance[(i, i)].max(0.0).sqrt(),
            })
            .collect();
        fits.push(ModelFit {
            model: fs.model.name().to_owned(),
            scheme: scheme.scheme.name.clone(),
            innovations,
            estimates,
        });
    }
    let most_likely = fits
        .iter()
        .max_by(|a, b| {
            a.innovations
                .log_likelihood
                .total_cmp(&b.innovations.log_likelihood)
        })
        .map(|f| f.model.clone())
        .unwrap_or_default();
    let out = EstimateOutput {
        analysis: "estimate",
        alignlab_version: alignlab_app::cmd::VERSION,
        record: args.record.display().to_string(),
        samples: times.len(),
        fits,
        most_likely,
    };
    if args.json {
        crate::output::stdout_line(&serde_json::to_string_pretty(&out)?)
    } else {
        crate::output::stdout(&text_of(&out))
    }
}
