//! `alignlab sensitivity`: the output-sensitivity ranking (Eqs. 22-26) and Figs. 2-6.

use crate::fmt::g;
use crate::load::BadInput;
use alignlab_model::State;
use alignlab_model::units::DEG_PER_H;
use alignlab_report::{BarChart, Figure, LineChart, Panel, Series, SharedY};
use alignlab_scenario::SensitivityScenario;
use alignlab_sensitivity::{SensitivityProblem, SensitivityResult};
use anyhow::Context;
use schemars::JsonSchema;
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The JSON document of `alignlab sensitivity --json` (SI units).
#[derive(Debug, Serialize, JsonSchema)]
pub struct SensitivityReport {
    /// Always "sensitivity".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The error model the analysis ran under (`alignlab models` lists them).
    pub model: alignlab_model::ModelKind,
    /// The quantity the analysis is about: always `null` here (the sensitivities are of every state, not one target).
    pub target: Option<alignlab_model::Target>,
    /// The resolved scenario (SI units).
    pub scenario: SensitivityScenario,
    /// times_s, output_sensitivity, nominal_output, characteristic, characteristic_norm,
    /// ranking, nominal, prior_sigma, integration (see `alignlab_sensitivity::result`).
    #[serde(flatten)]
    pub result: SensitivityResult,
    /// The SI unit of each quantity and the factor to its field unit.
    pub units: super::Units,
}

/// Run a resolved sensitivity analysis.
pub fn run(scenario: &SensitivityScenario) -> anyhow::Result<SensitivityReport> {
    // The scenario was validated; what the library can still reject comes from the input
    // (a nominal point so large that the integration overflows), so it is bad input.
    let result = SensitivityProblem::new(scenario.model(), &scenario.config())
        .and_then(|p| p.analyze())
        .map_err(|e| BadInput(format!("sensitivity: {e}")))?;
    Ok(SensitivityReport {
        analysis: "sensitivity",
        alignlab_version: super::VERSION,
        model: scenario.model,
        target: None,
        scenario: scenario.clone(),
        result,
        units: super::Units::of(&scenario.model),
    })
}

/// The SI unit of a raw characteristic: rad/s of output per SI unit of the state.
pub fn si_unit(s: State) -> &'static str {
    use alignlab_model::StateKind;
    match s.kind() {
        StateKind::Misalignment | StateKind::InstallationAngle => "(rad/s)/rad",
        StateKind::Bias => "(rad/s)/(rad/s)",
        // Dimensionless: rad/s of output per unit of the state.
        StateKind::ScaleFactor => "rad/s",
    }
}

/// Factor from a sensitivity in SI ((rad/s) per SI unit of `s`) to field units ((°/h) per
/// display unit of `s`: ppm, °/h or ″).
pub fn field_factor(s: State) -> f64 {
    s.kind().display_unit().to_si() / DEG_PER_H
}

/// The field unit of a sensitivity to `s`.
pub fn field_unit(s: State) -> String {
    let u = s.kind().display_unit().symbol();
    if u.contains('/') {
        format!("(°/h)/({u})")
    } else {
        format!("(°/h)/{u}")
    }
}

/// A state as `kg0x (kg0_x)`.
fn label(s: State) -> String {
    format!("{} ({})", s.symbol(), s.name())
}

/// The table printed on stdout.
pub fn text(r: &SensitivityReport) -> String {
    let s = &r.scenario;
    let res = &r.result;
    let i = &res.integration;
    let mut out = String::new();
    let _ = writeln!(out, "{}", s.title);
    let _ = writeln!(
        out,
        "latitude {}°, {} outputs every {} s from {} to {} s, nominal point {}, norm {}",
        g(s.latitude_deg),
        res.series.len(),
        g(i.sample_interval_s),
        g(i.window_start_s),
        g(i.window_end_s),
        if s.nominal.as_slice().iter().all(|v| *v == 0.0) {
            "X₀ = 0"
        } else {
            "as in the file"
        },
        res.norm.formula()
    );
    let _ = writeln!(
        out,
        "integration: {} step {} s ({} per output interval); halved-step check: max relative change of Σ {} (at {}, {})",
        i.method,
        g(i.step_s),
        i.substeps,
        g(i.convergence.max_relative_change),
        i.convergence.worst_state,
        i.convergence.worst_output,
    );
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "  #  state           raw C (SI)  SI unit          raw C (field)  field unit  scaled σ·C (°/h)  #scaled  1σ"
    );
    let scaled_rank = |st: State| {
        res.ranking_scaled
            .iter()
            .position(|x| *x == st)
            .map_or(0, |p| p + 1)
    };
    for (k, st) in res.ranking_raw.iter().enumerate() {
        let Some(c) = res.characteristic(*st) else {
            continue;
        };
        let unit = st.kind().display_unit();
        let _ = writeln!(
            out,
            " {:>2}  {:<14}  {:<10}  {:<15}  {:<13}  {:<10}  {:<16}  {:>7}  {} {}",
            k + 1,
            label(*st),
            g(c.raw),
            si_unit(*st),
            g(c.raw * field_factor(*st)),
            field_unit(*st),
            g(c.scaled / DEG_PER_H),
            scaled_rank(*st),
            g(unit.from_si(res.prior_sigma_of(*st).unwrap_or(f64::NAN))),
            unit.symbol()
        );
    }
    let names = |v: &[State]| v.iter().map(|s| s.symbol()).collect::<Vec<_>>().join(" ");
    let _ = writeln!(out);
    let _ = writeln!(
        out,
        "coefficients by raw C:    {}",
        names(&res.coefficient_ranking_raw())
    );
    let _ = writeln!(
        out,
        "coefficients by scaled C: {}",
        names(&res.coefficient_ranking_scaled())
    );
    out
}

/// Figs. 2-6: file stem, title and the states of each figure, as the paper groups them.
pub const FIGURES: &[(&str, &str, &[State])] = &[
    (
        "fig2",
        "Fig. 2: output sensitivity to the gyro scale-factor errors",
        &[State::KX, State::KY, State::KZ],
    ),
    (
        "fig3",
        "Fig. 3: output sensitivity to the gyro biases",
        &[State::Kg0X, State::Kg0Y, State::Kg0Z],
    ),
    (
        "fig4",
        "Fig. 4: output sensitivity to the X-gyro installation angles",
        &[State::DSx, State::DOx],
    ),
    (
        "fig5",
        "Fig. 5: output sensitivity to the Y-gyro installation angles",
        &[State::DSy, State::DOy],
    ),
    (
        "fig6",
        "Fig. 6: output sensitivity to the Z-gyro installation angles",
        &[State::DSz, State::DOz],
    ),
];

/// The stem of the ranking figure.
pub const RANKING_FIGURE: &str = "sensitivity_ranking";

/// Curves whose peaks differ by more than this factor get a log axis: on a linear one the
/// smaller would lie flat on zero.
const LOG_AXIS_SPAN: f64 = 30.0;

/// On a log axis, points below this fraction of their curve's peak are not drawn.
pub const LOG_FLOOR: f64 = 1e-3;

/// The largest |value| of a curve.
fn peak(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

/// One figure of Figs. 2-6: one panel per model output (ΔIx and ΔIz for the printed model), one
/// curve per state, in field units.
/// One of Figs. 2-6, and the outputs left out because none of the states enters them (their
/// panel would be a flat line at zero; the caption says so instead).
pub fn sensitivity_figure(
    r: &SensitivityReport,
    title: &str,
    states: &[State],
) -> (Figure, Vec<&'static str>) {
    let times = r.result.series.times_s();
    let unit = field_unit(states[0]);
    let mut zero_outputs = Vec::new();
    // The curves of every output with a non-zero curve, and their non-zero peaks.
    let mut outputs = Vec::new();
    for &o in r.result.series.output_names() {
        let out_name = o.symbol();
        let curves: Vec<(State, Vec<f64>)> = states
            .iter()
            .map(|s| {
                let f = field_factor(*s);
                let v = r
                    .result
                    .series
                    .curve(*s, o)
                    .map(|c| c.map(|x| x * f).collect())
                    .unwrap_or_default();
                (*s, v)
            })
            .collect();
        let peaks: Vec<f64> = curves
            .iter()
            .map(|(_, v)| peak(v))
            .filter(|p| *p > 0.0)
            .collect();
        if peaks.is_empty() {
            zero_outputs.push(out_name);
        } else {
            outputs.push((out_name, curves, peaks));
        }
    }
    // The output panels share one y range (a parameter's effect on ΔIx and on ΔIz compares
    // by eye), so they share the axis scale too: logarithmic when the curves of any panel
    // span more than LOG_AXIS_SPAN.
    let log = outputs.iter().any(|(_, _, peaks)| {
        let (lo, hi) = peaks
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(l, h), p| (l.min(*p), h.max(*p)));
        peaks.len() > 1 && hi / lo > LOG_AXIS_SPAN
    });
    let mut panels = Vec::new();
    for (out_name, curves, _) in outputs {
        // The renderer writes |…| into the label itself when a log axis shows magnitudes.
        let mut panel =
            Panel::new("t (s)", format!("∂{out_name}/∂a ({unit})")).with_title(out_name);
        if log {
            panel = panel.log_y();
        }
        for (s, mut v) in curves {
            let p = peak(&v);
            let name = if p == 0.0 {
                format!("{} (≡ 0)", s.symbol())
            } else {
                s.symbol().to_owned()
            };
            if log {
                // Near a zero crossing |Σ| dips without bound and would stretch the axis
                // over many empty decades; such points are not drawn (the line breaks).
                for x in &mut v {
                    if x.abs() < p * LOG_FLOOR {
                        *x = f64::NAN;
                    }
                }
            }
            panel = panel.with_series(Series::from_xy(name, times, &v));
        }
        panels.push(panel);
    }
    let (cols, width) = if panels.len() == 1 {
        (1, 700)
    } else {
        (2, 1200)
    };
    (
        Figure::line(
            title,
            LineChart::grid(panels, cols).with_shared_y(SharedY::All),
        )
        .with_size(width, 560),
        zero_outputs,
    )
}

/// The ranking figure: raw and scaled characteristic of all 15 states, by raw rank.
pub fn ranking_figure(r: &SensitivityReport) -> Figure {
    let order = &r.result.ranking_raw;
    let cats = order.iter().map(|s| s.symbol().to_owned()).collect();
    let raw = order
        .iter()
        .map(|s| r.result.raw_of(*s).unwrap_or(f64::NAN))
        .collect();
    let scaled = order
        .iter()
        .map(|s| r.result.scaled_of(*s).unwrap_or(f64::NAN) / DEG_PER_H)
        .collect();
    Figure::bar(
        "Output-sensitivity characteristic, by raw rank",
        BarChart::new(cats, "state", "characteristic (raw: SI; scaled: °/h)")
            .with_group("raw C (SI: rad/s per SI unit)", raw)
            .with_group("scaled σ·C (°/h for a 1σ error)", scaled)
            .log_y(),
    )
    .with_size(1200, 600)
}

/// Every figure of the analysis: (stem, figure, caption).
pub fn figures(r: &SensitivityReport) -> Vec<(String, Figure, String)> {
    let mut out: Vec<(String, Figure, String)> = FIGURES
        .iter()
        .map(|(stem, title, states)| {
            let names: Vec<&str> = states.iter().map(|s| s.symbol()).collect();
            let (fig, zero) = sensitivity_figure(r, title, states);
            let note = if zero.is_empty() {
                String::new()
            } else {
                format!(
                    " {} does not depend on {} (∂/∂a ≡ 0 over the whole run), so its panel is left out.",
                    zero.join(" and "),
                    names.join(", ")
                )
            };
            (
                (*stem).to_owned(),
                fig,
                format!(
                    "{title} ({}), per {}, against time.{note}",
                    names.join(", "),
                    states[0].kind().display_unit().symbol()
                ),
            )
        })
        .collect();
    out.push((
        RANKING_FIGURE.to_owned(),
        ranking_figure(r),
        "Characteristic of each state: raw (SI, mixed units) and scaled by the a-priori 1σ (°/h), log axis."
            .into(),
    ));
    out
}

/// Render every figure into `dir`; returns the paths written.
pub fn write_figures(r: &SensitivityReport, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    for (stem, fig, _) in figures(r) {
        crate::observe::check_interrupt()?;
        let paths = alignlab_report::render(&fig, dir, &stem)
            .with_context(|| format!("cannot write figure {stem} into {}", dir.display()))?;
        written.extend(paths);
    }
    Ok(written)
}

/// The CSV files of `alignlab sensitivity --csv DIR` (field units; see docs/data.md).
pub fn csv_files(r: &SensitivityReport) -> Vec<crate::csv::Csv> {
    use crate::csv::{Cell, Csv};
    let res = &r.result;
    let times = res.series.times_s();
    let mut series = Csv::new(
        "sensitivity_series.csv",
        &["t_s", "output", "state", "unit", "value", "model"],
    );
    let model = r.model.name();
    for &st in res.series.states() {
        let f = field_factor(st);
        let unit = field_unit(st);
        for &o in res.series.output_names() {
            let output = o.name();
            let Some(curve) = res.series.curve(st, o) else {
                continue;
            };
            for (&t, v) in times.iter().zip(curve) {
                series.row(&[
                    Cell::Num(t),
                    Cell::Text(output),
                    Cell::Text(st.name()),
                    Cell::Text(&unit),
                    Cell::Num(v * f),
                    Cell::Text(model),
                ]);
            }
        }
    }
    let mut nominal = Csv::new(
        "sensitivity_nominal_output.csv",
        &["t_s", "output", "value_deg_h", "model"],
    );
    for (o, output) in res
        .series
        .output_names()
        .iter()
        .map(|o| o.name())
        .enumerate()
    {
        for (&t, y) in times.iter().zip(res.series.outputs()) {
            nominal.row(&[
                Cell::Num(t),
                Cell::Text(output),
                Cell::Num(y[o] / DEG_PER_H),
                Cell::Text(model),
            ]);
        }
    }
    let mut ch = Csv::new(
        "sensitivity_characteristic.csv",
        &[
            "state",
            "raw",
            "raw_unit",
            "raw_field",
            "raw_field_unit",
            "scaled_deg_h",
            "rank_raw",
            "rank_scaled",
            "model",
        ],
    );
    for &st in res.states() {
        let Some(c) = res.characteristic(st) else {
            continue;
        };
        let rank = |r: &[State]| r.iter().position(|x| *x == st).map_or(0, |i| i + 1);
        let field = field_unit(st);
        ch.row(&[
            Cell::Text(st.name()),
            Cell::Num(c.raw),
            Cell::Text(si_unit(st)),
            Cell::Num(c.raw * field_factor(st)),
            Cell::Text(&field),
            Cell::Num(c.scaled / DEG_PER_H),
            Cell::Int(rank(&res.ranking_raw)),
            Cell::Int(rank(&res.ranking_scaled)),
            Cell::Text(model),
        ]);
    }
    vec![series, nominal, ch]
}
