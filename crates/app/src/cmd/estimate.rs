//! `alignlab estimate`: the EKF of a filter analysis's first scheme run on a recording of
//! the torque-current errors, under each candidate error model: the estimates with their
//! σ, the innovations' NIS against its χ² interval, their whiteness, and the data's
//! log-likelihood under each model — the largest names the mechanisation the recording
//! follows.

use alignlab_filter::InnovationStats;
use serde::Serialize;
use std::fmt::Write as _;

const DEG_H: f64 = std::f64::consts::PI / 180.0 / 3600.0;

/// One model's fit of the recording.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct ModelFit {
    /// The model (`printed`, `levelled`, `caged`, …).
    pub model: String,
    /// The scheme flown.
    pub scheme: String,
    /// The innovation statistics (NIS, whiteness, log-likelihood).
    pub innovations: InnovationStats,
    /// Final estimates of the estimated states, SI, by state name.
    pub estimates: Vec<StateEstimate>,
}

/// One state's final estimate.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct StateEstimate {
    /// The state's name.
    pub state: String,
    /// Estimate at the end of the record, SI.
    pub estimate: f64,
    /// The filter's 1σ, SI.
    pub sigma: f64,
}

/// The JSON document of `alignlab estimate --json` (SI units).
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct EstimateOutput {
    /// Always "estimate".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The recording.
    pub record: String,
    /// Samples in it.
    pub samples: usize,
    /// One fit per candidate model, in the order given.
    pub fits: Vec<ModelFit>,
    /// The model of the largest log-likelihood.
    pub most_likely: String,
}

/// Read `t_s, dix_deg_h, diz_deg_h` rows: the X and Z torque-current errors as the rates
/// they command, °/h (the outputs ΔIx, ΔIz of the models).
///
/// # Errors
/// One line naming the line and the column.
pub fn parse_record(text: &str) -> Result<(Vec<f64>, Vec<Vec<f64>>), String> {
    let want = ["t_s", "dix_deg_h", "diz_deg_h"];
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hl, header) = lines
        .next()
        .ok_or("no header: expected `t_s, dix_deg_h, diz_deg_h`")?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    if names != want {
        return Err(format!(
            "line {hl}: expected the header `t_s, dix_deg_h, diz_deg_h`, found {header:?}"
        ));
    }
    let (mut times, mut rows) = (Vec::new(), Vec::new());
    for (line, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 3 {
            return Err(format!(
                "line {line}: {} fields, expected 3 ({})",
                f.len(),
                want.join(", ")
            ));
        }
        let mut v = [0.0; 3];
        for (i, cell) in f.iter().enumerate() {
            v[i] = match cell.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ if cell.is_empty() => {
                    return Err(format!("line {line}, column {}: empty cell", want[i]));
                }
                _ => {
                    return Err(format!(
                        "line {line}, column {}: {cell:?} is not a finite number",
                        want[i]
                    ));
                }
            };
        }
        if let Some(&prev) = times.last()
            && v[0] <= prev
        {
            return Err(format!(
                "line {line}, column t_s: times must increase, {} s follows {prev} s",
                v[0]
            ));
        }
        if times.is_empty() && v[0] <= 0.0 {
            return Err(format!(
                "line {line}, column t_s: the first sample must be after t = 0 (the prior's time), found {}",
                v[0]
            ));
        }
        times.push(v[0]);
        rows.push(vec![v[1] * DEG_H, v[2] * DEG_H]);
    }
    if times.len() < 30 {
        return Err(format!(
            "{} samples: the tests need at least 30",
            times.len()
        ));
    }
    Ok((times, rows))
}

pub fn text_of(out: &EstimateOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} samples): the EKF under each model\n",
        out.record, out.samples
    );
    let best = out
        .fits
        .iter()
        .map(|f| f.innovations.log_likelihood)
        .fold(f64::NEG_INFINITY, f64::max);
    let _ = writeln!(
        s,
        "{:<24} {:>16} {:>10}  {:>9} {:<22} {:<18}",
        "model", "log-likelihood", "Δ", "NIS", "95 % interval", "Ljung-Box Q (crit)"
    );
    for f in &out.fits {
        let i = &f.innovations;
        let interval = format!(
            "{:.4} … {:.4}{}",
            i.nis_interval.0,
            i.nis_interval.1,
            if i.nis_inside { "" } else { " ✗" }
        );
        let _ = writeln!(
            s,
            "{:<24} {:>16.2} {:>10.2}  {:>9.4} {:<22} {} ({:.1}){}",
            f.model,
            i.log_likelihood,
            i.log_likelihood - best,
            i.nis_mean,
            interval,
            i.ljung_box
                .iter()
                .map(|q| format!("{q:.1}"))
                .collect::<Vec<_>>()
                .join(", "),
            i.ljung_box_critical,
            if i.white { "" } else { " ✗ not white" }
        );
    }
    let _ = writeln!(
        s,
        "\nmost likely: {} (the largest log-likelihood of the data)",
        out.most_likely
    );
    if let Some(f) = out.fits.iter().find(|f| f.model == out.most_likely) {
        let _ = writeln!(s, "\nits estimates at the end of the record (SI; ±1σ):");
        for e in &f.estimates {
            let _ = writeln!(
                s,
                "  {:<8} {:>14.6e} ± {:.3e}",
                e.state, e.estimate, e.sigma
            );
        }
    }
    s
}
