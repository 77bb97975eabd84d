//! `alignlab allan`: gyro noise from a static recording (the overlapping Allan deviation
//! with 95 % intervals, the fit of N, a Gauss-Markov bias and K, the Allan plot) or from a
//! data-sheet preset, written as a ready `[filter.noise]` block.

use crate::csv::{Cell, Csv};
use crate::load::BadInput;
use alignlab_allan::{AllanPoint, FitComponent, NoiseFit, Parameter, Preset, model_adev};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

const DEG_H: f64 = std::f64::consts::PI / 180.0 / 3600.0;
/// 1 °/√h in rad/√s.
const DEG_RT_H: f64 = std::f64::consts::PI / 180.0 / 60.0;
/// 1 °/h/√h in rad/s/√s.
const DEG_H_RT_H: f64 = DEG_H / 60.0;
/// The Gauss-Markov bias's Allan peak over its 1σ: max √g(x) (at x = τ/T_c ≈ 1.89).
const GM_PEAK: f64 = 0.617_37;

/// The JSON document of `alignlab allan FILE --json` (SI units).
#[derive(Debug, Serialize, schemars::JsonSchema)]
pub struct AllanOutput {
    /// Always "allan".
    pub analysis: &'static str,
    /// The alignlab version that wrote the document.
    pub alignlab_version: &'static str,
    /// The record file.
    pub file: String,
    /// The column analysed.
    pub column: Option<String>,
    /// Samples.
    pub samples: usize,
    /// Sampling interval, s.
    pub interval_s: f64,
    /// The overlapping Allan deviation (rad/s) with its 95 % intervals.
    pub points: Vec<AllanPoint>,
    /// The fit (SI: rad/√s, rad/s, s, rad/s/√s).
    pub fit: NoiseFit,
    /// The `[filter.noise]` block (with the top-level keys it needs), as written.
    pub noise_block: String,
}

fn sig(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let digits = 4 - 1 - v.abs().log10().floor() as i32;
    if (0..=10).contains(&digits) {
        format!("{:.*}", digits as usize, v)
    } else {
        format!("{v:.3e}")
    }
}

/// An axis label: 4 significant digits without trailing zeros, exponent form outside
/// 1e-3 … 1e5.
fn tick(v: f64) -> String {
    if v > 0.0 && !(1e-3..1e5).contains(&v) {
        return format!("{v:.0e}");
    }
    let s = sig(v);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        s
    }
}

fn interval(p: &Parameter, unit: f64) -> String {
    p.interval95().map_or_else(
        || "no interval".into(),
        |(lo, hi)| format!("95 %: {} … {}", sig(lo / unit), sig(hi / unit)),
    )
}

/// The `[filter.noise]` block of a fit (with the top-level keys it needs first).
pub fn noise_block(fit: &NoiseFit, origin: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Gyro noise from {origin}: overlapping Allan deviation, fitted angle random walk N, \
         Gauss-Markov bias and rate random walk K ({} points; intervals: {}).",
        fit.points, fit.sigma_method
    );
    if let Some(t) = &fit.correlation_time_s {
        let _ = writeln!(
            s,
            "# Top-level keys (before any [table] of the analysis file): the bias is a \
             Gauss-Markov state, so the model is one with bias states (printed_gauss_markov, \
             levelled_gauss_markov or caged_gauss_markov)."
        );
        let _ = writeln!(s, "model = \"levelled_gauss_markov\"");
        let _ = writeln!(
            s,
            "bias_correlation_time_s = {}    # T_c, s ({})",
            sig(t.value),
            interval(t, 1.0)
        );
    }
    let _ = writeln!(s, "\n[filter.noise]");
    let _ = writeln!(
        s,
        "arw_deg_rt_h = {}    # N, °/√h ({})",
        sig(fit.arw.value / DEG_RT_H),
        interval(&fit.arw, DEG_RT_H)
    );
    if fit.correlation_time_s.is_some() {
        let _ = writeln!(
            s,
            "bias_instability_deg_h = {}    # Gauss-Markov 1σ, °/h ({}); Allan floor {} °/h",
            sig(fit.bias_instability.value / DEG_H),
            interval(&fit.bias_instability, DEG_H),
            sig(GM_PEAK * fit.bias_instability.value / DEG_H)
        );
    }
    if fit.rrw.value > 0.0 {
        let _ = writeln!(
            s,
            "rrw_deg_h_rt_h = {}    # K, °/h/√h ({})",
            sig(fit.rrw.value / DEG_H_RT_H),
            interval(&fit.rrw, DEG_H_RT_H)
        );
    }
    s
}

/// The `[filter.noise]` block of a data-sheet preset. A data sheet's bias instability is the
/// Allan floor; as a Gauss-Markov bias whose Allan peak is that floor, its 1σ is floor /
/// 0.617 and its correlation time the τ of the floor / 1.89, which data sheets rarely state:
/// without `correlation_time_s` the bias lines are written commented out.
pub fn preset_block(p: &Preset, correlation_time_s: Option<f64>) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Gyro noise of the data sheet of {} ({}).\n# Source: {}",
        p.name,
        p.class,
        p.source.as_deref().unwrap_or_default()
    );
    let bias = p.bias_instability_deg_h.map(|b| b / GM_PEAK);
    let c = if correlation_time_s.is_some() {
        ""
    } else {
        "# "
    };
    if let Some(b) = p.bias_instability_deg_h {
        let _ = writeln!(
            s,
            "# The data sheet's bias instability {b} °/h is the Allan floor: a Gauss-Markov \
             bias whose Allan peak is the floor has 1σ = floor / 0.617 and a correlation time \
             of the floor's τ / 1.89.{}",
            if correlation_time_s.is_some() {
                ""
            } else {
                " The data sheet gives no correlation time: give one (--correlation-time-s) to \
                 use the bias; its lines are commented out."
            }
        );
        let _ = writeln!(s, "{c}model = \"levelled_gauss_markov\"");
        let _ = writeln!(
            s,
            "{c}bias_correlation_time_s = {}",
            correlation_time_s.map_or_else(|| "T_C".into(), sig)
        );
    }
    let _ = writeln!(s, "\n[filter.noise]");
    if let Some(n) = p.arw_deg_rt_h {
        let _ = writeln!(s, "arw_deg_rt_h = {n}");
    }
    if let Some(b) = bias {
        let _ = writeln!(s, "{c}bias_instability_deg_h = {}", sig(b));
    }
    if let Some(k) = p.rrw_deg_h_rt_h {
        let _ = writeln!(s, "rrw_deg_h_rt_h = {k}");
    }
    s
}

pub fn text_of(out: &AllanOutput) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Allan deviation of {} ({} samples at {} s, {} s)\n",
        out.file,
        out.samples,
        out.interval_s,
        sig(out.samples as f64 * out.interval_s)
    );
    let _ = writeln!(
        s,
        "{:>12}  {:>12}  {:>25}  {:>8}  {:<11}  {:>12}",
        "τ (s)", "σ (°/h)", "95 % interval (°/h)", "edf", "noise type", "fit (°/h)"
    );
    for p in &out.points {
        let _ = writeln!(
            s,
            "{:>12}  {:>12}  {:>25}  {:>8}  {:<11}  {:>12}",
            sig(p.tau_s),
            sig(p.adev / DEG_H),
            format!("{} … {}", sig(p.lower / DEG_H), sig(p.upper / DEG_H)),
            sig(p.edf),
            p.noise_type,
            sig(model_adev(&out.fit, FitComponent::Total, p.tau_s) / DEG_H)
        );
    }
    let f = &out.fit;
    let _ = writeln!(
        s,
        "\nfit ({} octave points, reduced χ² {}; intervals: {}):",
        f.points,
        sig(f.reduced_chi_square),
        f.sigma_method
    );
    let _ = writeln!(
        s,
        "  angle random walk N      {} °/√h ({})",
        sig(f.arw.value / DEG_RT_H),
        interval(&f.arw, DEG_RT_H)
    );
    match &f.correlation_time_s {
        Some(t) => {
            let _ = writeln!(
                s,
                "  Gauss-Markov bias σ_b    {} °/h ({}), Allan floor {} °/h",
                sig(f.bias_instability.value / DEG_H),
                interval(&f.bias_instability, DEG_H),
                sig(GM_PEAK * f.bias_instability.value / DEG_H)
            );
            let _ = writeln!(
                s,
                "  its correlation time T_c {} s ({})",
                sig(t.value),
                interval(t, 1.0)
            );
        }
        None => {
            let _ = writeln!(s, "  Gauss-Markov bias        none in the data");
        }
    }
    let _ = writeln!(
        s,
        "  rate random walk K       {} °/h/√h ({})\n",
        sig(f.rrw.value / DEG_H_RT_H),
        if f.rrw.value > 0.0 {
            interval(&f.rrw, DEG_H_RT_H)
        } else {
            "none in the data".into()
        }
    );
    s.push_str(&out.noise_block);
    s
}

pub fn csv_files(out: &AllanOutput) -> Vec<Csv> {
    let mut dev = Csv::new(
        "allan_deviation.csv",
        &[
            "tau_s",
            "m",
            "adev_deg_h",
            "lower_deg_h",
            "upper_deg_h",
            "edf",
            "noise_type",
            "fit_deg_h",
        ],
    );
    for p in &out.points {
        dev.row(&[
            Cell::Num(p.tau_s),
            Cell::Int(p.m),
            Cell::Num(p.adev / DEG_H),
            Cell::Num(p.lower / DEG_H),
            Cell::Num(p.upper / DEG_H),
            Cell::Num(p.edf),
            Cell::Text(p.noise_type),
            Cell::Num(model_adev(&out.fit, FitComponent::Total, p.tau_s) / DEG_H),
        ]);
    }
    let mut fit = Csv::new(
        "allan_fit.csv",
        &[
            "term", "key", "value", "unit", "sigma", "lower_95", "upper_95",
        ],
    );
    let f = &out.fit;
    let mut row = |term: &str, key: &str, p: Option<&Parameter>, unit: &str, k: f64| {
        let p = p.copied().unwrap_or(Parameter {
            value: 0.0,
            sigma: None,
        });
        let (lo, hi) = p.interval95().unzip();
        fit.row(&[
            Cell::Text(term),
            Cell::Text(key),
            Cell::Num(p.value / k),
            Cell::Text(unit),
            Cell::opt(p.sigma.map(|s| s / k)),
            Cell::opt(lo.map(|v| v / k)),
            Cell::opt(hi.map(|v| v / k)),
        ]);
    };
    row(
        "angle random walk",
        "arw_deg_rt_h",
        Some(&f.arw),
        "deg/rt_h",
        DEG_RT_H,
    );
    row(
        "Gauss-Markov bias",
        "bias_instability_deg_h",
        Some(&f.bias_instability),
        "deg/h",
        DEG_H,
    );
    row(
        "bias correlation time",
        "bias_correlation_time_s",
        f.correlation_time_s.as_ref(),
        "s",
        1.0,
    );
    row(
        "rate random walk",
        "rrw_deg_h_rt_h",
        Some(&f.rrw),
        "deg/h/rt_h",
        DEG_H_RT_H,
    );
    vec![dev, fit]
}

/// The Allan plot: the deviation with its 95 % intervals and the fitted terms, log-log, as
/// `allan.png` and `allan.svg` in `dir`.
pub fn write_plot(out: &AllanOutput, dir: &Path) -> anyhow::Result<Vec<super::WrittenFigure>> {
    use plotters::prelude::*;
    plotters::style::register_font(
        alignlab_report::FONT_FAMILY,
        FontStyle::Normal,
        alignlab_report::DEJAVU_SANS,
    )
    .map_err(|_| anyhow::anyhow!("the embedded font is not a valid TrueType font"))?;
    let pts: Vec<&AllanPoint> = out.points.iter().filter(|p| p.adev > 0.0).collect();
    if pts.is_empty() {
        return Ok(Vec::new());
    }
    let (t0, t1) = (pts[0].tau_s, pts[pts.len() - 1].tau_s);
    let lines: Vec<(&str, FitComponent, RGBColor)> = vec![
        (
            "N/√τ (angle random walk)",
            FitComponent::Arw,
            RGBColor(31, 119, 180),
        ),
        (
            "Gauss-Markov bias",
            FitComponent::BiasInstability,
            RGBColor(44, 160, 44),
        ),
        (
            "K√(τ/3) (rate random walk)",
            FitComponent::Rrw,
            RGBColor(214, 39, 40),
        ),
        ("fit, total", FitComponent::Total, RGBColor(0, 0, 0)),
    ];
    let curve = |c: FitComponent| -> Vec<(f64, f64)> {
        (0..=200)
            .map(|i| t0 * (t1 / t0).powf(f64::from(i) / 200.0))
            .map(|t| (t, model_adev(&out.fit, c, t) / DEG_H))
            .filter(|(_, v)| *v > 0.0)
            .collect()
    };
    let ys = pts
        .iter()
        .flat_map(|p| [p.lower / DEG_H, p.upper / DEG_H])
        .filter(|v| *v > 0.0 && v.is_finite());
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    y0 = y0.min(
        pts.iter()
            .map(|p| p.adev / DEG_H)
            .fold(f64::INFINITY, f64::min),
    ) / 1.5;
    y1 *= 1.5;
    let caption = format!(
        "Overlapping Allan deviation of {} with its 95 % intervals and the fitted terms",
        out.file
    );
    fn draw<DB: DrawingBackend>(
        root: DrawingArea<DB, plotters::coord::Shift>,
        pts: &[&AllanPoint],
        lines: &[(&str, FitComponent, RGBColor)],
        curve: &dyn Fn(FitComponent) -> Vec<(f64, f64)>,
        x: (f64, f64),
        y: (f64, f64),
    ) -> anyhow::Result<()>
    where
        DB::ErrorType: 'static,
    {
        let font = alignlab_report::FONT_FAMILY;
        root.fill(&WHITE).map_err(|e| anyhow::anyhow!("{e}"))?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Allan deviation", (font, 24))
            .margin(16)
            .x_label_area_size(48)
            .y_label_area_size(80)
            .build_cartesian_2d((x.0 / 1.2..x.1 * 1.2).log_scale(), (y.0..y.1).log_scale())
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .configure_mesh()
            .x_desc("τ (s)")
            .y_desc("σ(τ) (°/h)")
            .label_style((font, 14))
            .axis_desc_style((font, 16))
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .draw_series(pts.iter().map(|p| {
                PathElement::new(
                    vec![(p.tau_s, p.lower / DEG_H), (p.tau_s, p.upper / DEG_H)],
                    BLACK.mix(0.6),
                )
            }))
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        chart
            .draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.tau_s, p.adev / DEG_H), 3, BLACK.filled())),
            )
            .map_err(|e| anyhow::anyhow!("{e}"))?
            .label("σ(τ) with its 95 % interval")
            .legend(|(x, y)| Circle::new((x + 10, y), 3, BLACK.filled()));
        for (name, c, colour) in lines {
            let data = curve(*c);
            if data.is_empty() {
                continue;
            }
            let col = *colour;
            let width = if matches!(c, FitComponent::Total) {
                2
            } else {
                1
            };
            chart
                .draw_series(LineSeries::new(data, col.stroke_width(width)))
                .map_err(|e| anyhow::anyhow!("{e}"))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        }
        chart
            .configure_series_labels()
            .label_font((font, 14))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        root.present().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(())
    }
    let size = (1000, 700);
    let png = dir.join("allan.png");
    let svg = dir.join("allan.svg");
    draw(
        BitMapBackend::new(&png, size).into_drawing_area(),
        &pts,
        &lines,
        &curve,
        (t0, t1),
        (y0, y1),
    )
    .map_err(|e| BadInput(format!("cannot write {}: {e}", png.display())))?;
    draw(
        SVGBackend::new(&svg, size).into_drawing_area(),
        &pts,
        &lines,
        &curve,
        (t0, t1),
        (y0, y1),
    )
    .map_err(|e| BadInput(format!("cannot write {}: {e}", svg.display())))?;
    Ok(vec![super::WrittenFigure {
        stem: "allan".into(),
        caption,
    }])
}
