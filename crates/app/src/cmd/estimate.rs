//! `alignlab estimate`: the EKF of a filter analysis's first scheme run on a recording of
//! the torque-current errors, under each candidate error model: the estimates with their
//! σ and the Cramér-Rao band, the innovations' NIS against its χ² interval, their
//! whiteness, and the data's log-likelihood under each model — the largest names the
//! mechanisation the recording follows.
//!
//! The Cramér-Rao band is the data-independent bound on the estimates' covariance that the
//! recording's times, the analysis's noise and prior, and the flown profile allow: the
//! linear(ised) filter's covariance about the prior mean (the Riccati recursion under
//! process noise, J⁻¹ carried to t without it). An EKF consistent with its data has σ close
//! to it; a σ well below the band is a filter claiming more than the data can give.

use crate::csv::{Cell, Csv};
use crate::load::BadInput;
use alignlab_filter::{
    InnovationStats, Measurements, information_analysis, innovation_stats, run_schemes,
};
use alignlab_scenario::Analysis;
use alignlab_scenario::profile_table::{ProfileTable, TableColumn};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

const DEG_H: f64 = std::f64::consts::PI / 180.0 / 3600.0;

/// The two outputs of a record, by their CSV names.
const OUTPUTS: [&str; 2] = ["dix", "diz"];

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
    /// The run step by step: the estimates with σ and the Cramér-Rao band, and the
    /// innovations (not in the JSON: the CSV files carry them).
    #[serde(skip)]
    #[schemars(skip)]
    pub history: FitHistory,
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
    /// The Cramér-Rao 1σ at the end of the record, SI (module documentation).
    pub crb_sigma: f64,
}

/// A fit step by step, for the CSV files and figures.
#[derive(Debug, Default)]
pub struct FitHistory {
    /// The estimated states, in `estimates` order.
    pub states: Vec<alignlab_model::State>,
    /// t₀ = 0 (the prior) and every sample time, s.
    pub times: Vec<f64>,
    /// `[state][time]` for the estimated states, in `estimates` order: estimate, σ, CRB σ.
    pub estimate: Vec<Vec<f64>>,
    /// The filter's σ.
    pub sigma: Vec<Vec<f64>>,
    /// The Cramér-Rao σ.
    pub crb_sigma: Vec<Vec<f64>>,
    /// `[time][output]` innovations at t₁ … t_N, rad/s.
    pub innovations: Vec<Vec<f64>>,
    /// `[time][output]` their 1σ √S_ii, rad/s.
    pub innovation_sigma: Vec<Vec<f64>>,
    /// `[time]` νᵀS⁻¹ν.
    pub nis: Vec<f64>,
}

/// The profile flown, when the record has its own azimuth or rate column.
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct FlownProfile {
    /// The record's column (`azimuth_deg`, `azimuth_rad`, `rate_deg_s`, `rate_rad_s`).
    pub column: String,
    /// The largest |A_flown − A_analysis| over the record, rad: how far the platform was
    /// from the analysis's own profile.
    pub max_azimuth_difference: f64,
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
    /// The profile the record says was flown (`None`: the analysis's profile).
    pub flown: Option<FlownProfile>,
    /// One fit per candidate model, in the order given.
    pub fits: Vec<ModelFit>,
    /// The model of the largest log-likelihood.
    pub most_likely: String,
}

/// A recording as read: sample times, outputs (SI) and the flown column, if any.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// Sample times, s (after 0, increasing).
    pub times: Vec<f64>,
    /// The outputs ΔIx, ΔIz at each time, rad/s.
    pub outputs: Vec<Vec<f64>>,
    /// The azimuth or rate actually flown, in the column's unit.
    pub flown: Option<(TableColumn, Vec<f64>)>,
}

impl Record {
    /// The profile the record's own column describes, from t = 0: the column is linear
    /// between its rows (a linear rate, or a constant rate between azimuth samples), and
    /// over [0, t₁] it is extended back along its first interval; A is counted from its
    /// value at t = 0, the prior's time.
    ///
    /// # Errors
    /// The model's checks of the table (one line).
    pub fn flown_profile(&self) -> Result<Option<alignlab_model::RotationProfile>, String> {
        let Some((column, values)) = &self.flown else {
            return Ok(None);
        };
        let mut times = Vec::with_capacity(self.times.len() + 1);
        let mut vals = Vec::with_capacity(self.times.len() + 1);
        times.push(0.0);
        // Back to t = 0 along the first recorded interval.
        let slope = (values[1] - values[0]) / (self.times[1] - self.times[0]);
        vals.push(values[0] - slope * self.times[0]);
        times.extend_from_slice(&self.times);
        vals.extend_from_slice(values);
        ProfileTable {
            column: *column,
            times_s: times,
            values: vals,
        }
        .profile()
        .map(Some)
    }
}

/// Read `t_s, dix_deg_h, diz_deg_h` rows: the X and Z torque-current errors as the rates
/// they command, °/h (the outputs ΔIx, ΔIz of the models), optionally with a fourth column
/// of the azimuth or rate actually flown (`azimuth_deg`, `azimuth_rad`, `rate_deg_s`,
/// `rate_rad_s`).
///
/// # Errors
/// One line naming the line and the column.
pub fn parse_record(text: &str) -> Result<Record, String> {
    let want = ["t_s", "dix_deg_h", "diz_deg_h"];
    let flown_names: Vec<&str> = TableColumn::ALL.iter().map(|c| c.name()).collect();
    let expected = format!(
        "`t_s, dix_deg_h, diz_deg_h` (and optionally one of {} for the profile flown)",
        flown_names.join(", ")
    );
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let (hl, header) = lines
        .next()
        .ok_or_else(|| format!("no header: expected {expected}"))?;
    let names: Vec<&str> = header.split(',').map(str::trim).collect();
    let flown_column = match names.get(3) {
        Some(n) => TableColumn::ALL.into_iter().find(|c| c.name() == *n),
        None => None,
    };
    if names.len() < 3
        || names[..3] != want
        || names.len() > 4
        || (names.len() == 4 && flown_column.is_none())
    {
        return Err(format!(
            "line {hl}: expected the header {expected}, found {header:?}"
        ));
    }
    let cols: Vec<&str> = names.clone();
    let width = cols.len();
    let (mut times, mut rows, mut flown) = (Vec::new(), Vec::new(), Vec::new());
    for (line, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != width {
            return Err(format!(
                "line {line}: {} fields, expected {width} ({})",
                f.len(),
                cols.join(", ")
            ));
        }
        let mut v = [0.0; 4];
        for (i, cell) in f.iter().enumerate() {
            v[i] = match cell.parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ if cell.is_empty() => {
                    return Err(format!("line {line}, column {}: empty cell", cols[i]));
                }
                _ => {
                    return Err(format!(
                        "line {line}, column {}: {cell:?} is not a finite number",
                        cols[i]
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
        if width == 4 {
            flown.push(v[3]);
        }
    }
    if times.len() < 30 {
        return Err(format!(
            "{} samples: the tests need at least 30",
            times.len()
        ));
    }
    Ok(Record {
        times,
        outputs: rows,
        flown: flown_column.map(|c| (c, flown)),
    })
}

/// What `alignlab estimate` takes besides the files.
#[derive(Clone, Debug)]
pub struct EstimateOptions {
    /// The candidate models, in order.
    pub models: Vec<String>,
    /// Lags of the whiteness test.
    pub lags: usize,
    /// `KEY=VALUE` overrides of the analysis file.
    pub set: Vec<String>,
}

/// Fit the recording `record_text` (read from `record_path`, named in messages and the
/// document) with the filter analysis `text` (read from `file`, whose folder holds the files
/// it names) under each candidate model.
///
/// # Errors
/// [`BadInput`] for a bad record or analysis (one line naming the file, the line, the
/// column or the key); a filter that breaks down under a model.
pub fn run(
    options: &EstimateOptions,
    file: &Path,
    text: &str,
    record_path: &Path,
    record_text: &str,
) -> anyhow::Result<EstimateOutput> {
    let record = parse_record(record_text)
        .map_err(|e| BadInput(format!("{}: {e}", record_path.display())))?;
    let flown_profile = record
        .flown_profile()
        .map_err(|e| BadInput(format!("{}: the profile flown: {e}", record_path.display())))?;
    let times = &record.times;
    let files = crate::load::RelativeFiles {
        base: file.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let mut fits = Vec::new();
    let mut flown = None;
    for model in &options.models {
        let mut set = options.set.clone();
        set.push(format!("model={model}"));
        let a = crate::load::analysis_from_text(text, file, &set, &files)?;
        let Analysis::Filter(mut fs) = a else {
            return Err(super::wrong_kind(file, "filter", a.kind()));
        };
        let Some(scheme) = fs.schemes.first().cloned() else {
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
        let last = *times.last().expect("at least 30 samples");
        if let Some(p) = &flown_profile {
            // The record's own profile replaces the analysis's, over the record.
            let own = &fs.profile.profile;
            let max_azimuth_difference = times
                .iter()
                .map(|&t| (p.azimuth(t) - own.azimuth(t)).abs())
                .fold(0.0, f64::max);
            flown.get_or_insert(FlownProfile {
                column: record
                    .flown
                    .as_ref()
                    .expect("flown column")
                    .0
                    .name()
                    .to_owned(),
                max_azimuth_difference,
            });
            fs.profile.profile = p.clone();
            fs.profile.defined_until_s = Some(last);
            fs.profile.end_s = last;
        } else if last > fs.profile.defined_until_s.unwrap_or(f64::INFINITY) + 1e-9 {
            return Err(BadInput(format!(
                "{}: the record runs to {last} s, past the profile's table",
                record_path.display()
            ))
            .into());
        }
        let setup = fs.simulation(alignlab_filter::TransportFrame::Platform);
        let meas = Measurements::new(times.clone(), 2, &record.outputs)
            .map_err(|e| BadInput(format!("{}: {e}", record_path.display())))?;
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
        let lags = options.lags.min(times.len() / 5).max(1);
        let innovations = innovation_stats(&trace.innovations, &trace.innovation_covariances, lags)
            .map_err(|e| anyhow::anyhow!("{model}: {e}"))?;
        // The Cramér-Rao band: the linearised filter about the prior mean on the record's
        // times (module documentation), state by state against time.
        let info = information_analysis(
            &setup.model,
            &setup.prior_mean,
            times,
            setup.noise_sigma(),
            setup.filter_substeps,
        )
        .map_err(|e| {
            anyhow::anyhow!(
                "{} under model {model}: the Cramér-Rao band: {e}",
                file.display()
            )
        })?;
        let n_states = setup.model.states().len();
        let crb = info
            .posterior_history(run.ekf.estimated, &setup.prior_sigma, &|dt| {
                if setup.has_process_noise() {
                    setup.process_noise_over(dt)
                } else {
                    vec![0.0; n_states]
                }
            })
            .map_err(|e| {
                anyhow::anyhow!(
                    "{} under model {model}: the Cramér-Rao band: {e}",
                    file.display()
                )
            })?;
        let states = setup.model.states();
        let idx = run.ekf.estimated.indices();
        let estimates = idx
            .iter()
            .zip(&crb)
            .map(|(&i, c)| StateEstimate {
                state: states[i].name().to_owned(),
                estimate: run.ekf.estimate[i],
                sigma: run.ekf.covariance[(i, i)].max(0.0).sqrt(),
                crb_sigma: *c.last().expect("the prior and every sample"),
            })
            .collect();
        let history = FitHistory {
            states: idx.iter().map(|&i| states[i]).collect(),
            times: trace.times.clone(),
            estimate: idx
                .iter()
                .map(|&i| trace.estimates.iter().map(|x| x[i]).collect())
                .collect(),
            sigma: idx
                .iter()
                .map(|&i| trace.sigmas.iter().map(|x| x[i]).collect())
                .collect(),
            crb_sigma: crb,
            innovations: trace.innovations.clone(),
            innovation_sigma: trace
                .innovation_covariances
                .iter()
                .map(|s| {
                    (0..OUTPUTS.len())
                        .map(|o| s[o * OUTPUTS.len() + o].max(0.0).sqrt())
                        .collect()
                })
                .collect(),
            nis: innovations.nis.clone(),
        };
        fits.push(ModelFit {
            model: fs.model.name().to_owned(),
            scheme: scheme.scheme.name.clone(),
            innovations,
            estimates,
            history,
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
        alignlab_version: super::VERSION,
        record: record_path.display().to_string(),
        samples: times.len(),
        flown,
        fits,
        most_likely,
    };
    Ok(out)
}

/// `estimate_history.csv` (estimates, σ and the Cramér-Rao σ of every model against time)
/// and `estimate_innovations.csv` (the innovations with their σ and NIS).
pub fn csv_files(out: &EstimateOutput) -> Vec<Csv> {
    let mut hist = Csv::new(
        "estimate_history.csv",
        &[
            "model",
            "scheme",
            "t_s",
            "state",
            "unit",
            "estimate",
            "sigma",
            "crb_sigma",
        ],
    );
    let mut inn = Csv::new(
        "estimate_innovations.csv",
        &[
            "model",
            "scheme",
            "t_s",
            "output",
            "unit",
            "innovation",
            "sigma",
            "normalised",
            "nis",
        ],
    );
    for f in &out.fits {
        let h = &f.history;
        for (j, e) in f.estimates.iter().enumerate() {
            let st = h.states[j];
            let (k, unit) = (crate::csv::to_field(st), crate::csv::unit_name(st));
            for (i, &t) in h.times.iter().enumerate() {
                hist.row(&[
                    Cell::Text(&f.model),
                    Cell::Text(&f.scheme),
                    Cell::Num(t),
                    Cell::Text(&e.state),
                    Cell::Text(unit),
                    Cell::Num(h.estimate[j][i] * k),
                    Cell::Num(h.sigma[j][i] * k),
                    Cell::Num(h.crb_sigma[j][i] * k),
                ]);
            }
        }
        for (i, (v, sg)) in h.innovations.iter().zip(&h.innovation_sigma).enumerate() {
            for (o, name) in OUTPUTS.iter().enumerate() {
                inn.row(&[
                    Cell::Text(&f.model),
                    Cell::Text(&f.scheme),
                    Cell::Num(h.times[i + 1]),
                    Cell::Text(name),
                    Cell::Text("deg/h"),
                    Cell::Num(v[o] / DEG_H),
                    Cell::Num(sg[o] / DEG_H),
                    Cell::Num(v[o] / sg[o]),
                    Cell::Num(h.nis[i]),
                ]);
            }
        }
    }
    vec![hist, inn]
}

/// The most likely model's innovations divided by their σ, and its estimates with the
/// filter's ±3σ and the Cramér-Rao ±3σ about them.
pub fn figures(out: &EstimateOutput) -> Vec<(String, String, alignlab_report::Figure)> {
    use alignlab_report::{Envelope, EnvelopeStyle, Figure, LineChart, LineStyle, Panel, Series};
    let Some(f) = out.fits.iter().find(|f| f.model == out.most_likely) else {
        return Vec::new();
    };
    let h = &f.history;
    // Normalised by their own σ: the first innovations carry the prior and would set the
    // scale of a plot in °/h.
    let panels = OUTPUTS
        .iter()
        .enumerate()
        .map(|(o, name)| {
            let pts: Vec<(f64, f64)> = h
                .innovations
                .iter()
                .zip(&h.innovation_sigma)
                .enumerate()
                .map(|(i, (v, s))| (h.times[i + 1], v[o] / s[o]))
                .collect();
            Panel::new("t (s)", format!("ν/√S, {name}"))
                .with_series(Series::new("innovation / its σ", pts))
                .with_reference_line(2.0, Some("±2 (95 %)"))
                .with_reference_line(-2.0, None)
        })
        .collect();
    let innovations = Figure::line(
        format!(
            "Innovations of the record under {} (scheme {}): NIS {:.3}, 95 % interval {:.3} … {:.3}",
            f.model,
            f.scheme,
            f.innovations.nis_mean,
            f.innovations.nis_interval.0,
            f.innovations.nis_interval.1
        ),
        LineChart::grid(panels, 1),
    );
    let panels = f
        .estimates
        .iter()
        .enumerate()
        .map(|(j, e)| {
            let st = h.states[j];
            let (k, unit) = (crate::csv::to_field(st), st.kind().display_unit().symbol());
            let at = |v: &[f64]| -> Vec<(f64, f64, f64)> {
                h.times
                    .iter()
                    .enumerate()
                    .map(|(i, &t)| {
                        let x = h.estimate[j][i] * k;
                        (t, x - 3.0 * v[i] * k, x + 3.0 * v[i] * k)
                    })
                    .collect()
            };
            let est = Series::from_xy(
                "estimate",
                &h.times,
                &h.estimate[j].iter().map(|x| x * k).collect::<Vec<_>>(),
            );
            Panel::new("t (s)", format!("{} ({unit})", e.state))
                .with_series(est.with_envelope(Envelope::new(
                    "±3σ filter",
                    at(&h.sigma[j]),
                    EnvelopeStyle::Band,
                )))
                .with_series(
                    Series::new("", Vec::new())
                        .with_style(LineStyle::Dashed)
                        .with_envelope(Envelope::new(
                            "±3σ Cramér-Rao",
                            at(&h.crb_sigma[j]),
                            EnvelopeStyle::Dashed,
                        )),
                )
        })
        .collect();
    let states = Figure::line(
        format!(
            "Estimates under {} (scheme {}) with the filter's and the Cramér-Rao ±3σ",
            f.model, f.scheme
        ),
        LineChart::grid(panels, 3),
    );
    vec![
        (
            "estimate_innovations".into(),
            format!(
                "The record's innovations under the most likely model ({}), each divided by its σ from the filter's covariance S, with ±2",
                f.model
            ),
            innovations,
        ),
        (
            "estimate_states".into(),
            format!(
                "The estimates under the most likely model ({}), with the filter's ±3σ (band) and the Cramér-Rao ±3σ (dashed)",
                f.model
            ),
            states,
        ),
    ]
}

pub fn text_of(out: &EstimateOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "{} ({} samples): the EKF under each model\n",
        out.record, out.samples
    );
    if let Some(f) = &out.flown {
        let _ = writeln!(
            s,
            "flown: the record's {} column (up to {:.3}° from the analysis's profile)\n",
            f.column,
            f.max_azimuth_difference.to_degrees()
        );
    }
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
        let _ = writeln!(
            s,
            "\nits estimates at the end of the record (SI; ±1σ of the filter, and the Cramér-Rao 1σ):"
        );
        for e in &f.estimates {
            let _ = writeln!(
                s,
                "  {:<8} {:>14.6e} ± {:.3e}   (Cramér-Rao {:.3e})",
                e.state, e.estimate, e.sigma, e.crb_sigma
            );
        }
    }
    s
}
