//! Draws every figure kind from synthetic data into `target/gallery/`, for looking at.
//!
//! Run with `cargo run -p alignlab-report --example gallery`.

use std::f64::consts::PI;
use std::path::PathBuf;

use alignlab_report::{
    BarChart, BestCell, Envelope, EnvelopeStyle, Figure, FigureRef, Goal, HeatMap, HeatMark,
    HtmlPage, LineChart, LineStyle, Panel, ReportError, Scale, ScatterPlot, Section, Series,
    pareto_front, render, write_text,
};

fn t_axis(n: usize, t_end: f64) -> Vec<f64> {
    (0..=n).map(|k| t_end * k as f64 / n as f64).collect()
}

fn main() -> Result<(), ReportError> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/gallery");
    let t = t_axis(360, 360.0);
    let az = |t: f64| (0.5 * t + t * t / 720.0).to_radians();

    // 1. Small multiples: output sensitivity of (kx, ky, kz) in ΔIx and ΔIz.
    let w = 7.292115e-5 * (45f64).to_radians().cos();
    let mut panels = Vec::new();
    for (out, phase) in [("ΔIx", 0.0), ("ΔIz", PI / 2.0)] {
        let mut p =
            Panel::new("t (s)", format!("∂{out}/∂k (rad/s)")).with_title(format!("Output {out}"));
        for (i, name) in ["kx", "ky", "kz"].iter().enumerate() {
            let pts = t
                .iter()
                .map(|&tt| {
                    (
                        tt,
                        w * (az(tt) + phase + i as f64).cos() * (1.0 + 0.3 * i as f64) * tt / 360.0,
                    )
                })
                .collect();
            p = p.with_series(Series::new(*name, pts));
        }
        panels.push(p);
    }
    let fig = Figure::line(
        "Output sensitivity to the scale-factor errors (cf. Fig. 2)",
        LineChart::grid(panels, 2),
    );
    report(render(&fig, &dir, "01_small_multiples")?);

    // 2. Estimation errors with ±3σ bands, one panel per misalignment.
    let mut panels = Vec::new();
    for (k, (name, s0, s_inf)) in [("φx", 60.0, 0.25), ("φy", 600.0, 25.0), ("φz", 60.0, 0.6)]
        .iter()
        .enumerate()
    {
        let sigma: Vec<(f64, f64)> = t
            .iter()
            .map(|&tt| (tt, 3.0 * (s_inf + (s0 - s_inf) * (-tt / 60.0).exp())))
            .collect();
        let err: Vec<(f64, f64)> = t
            .iter()
            .map(|&tt| {
                (
                    tt,
                    (s_inf + (s0 - s_inf) * (-tt / 60.0).exp())
                        * (0.7 * (tt / 23.0 + k as f64).sin()),
                )
            })
            .collect();
        panels.push(
            Panel::new("t (s)", format!("{name} error (″)"))
                .with_series(
                    Series::new("estimation error", err).with_envelope(Envelope::symmetric(
                        "±3σ",
                        &sigma,
                        EnvelopeStyle::Band,
                    )),
                )
                .with_reference_line(0.0, None),
        );
    }
    let fig = Figure::line(
        "Misalignment estimation errors, scheme II (cf. Fig. 7)",
        LineChart::grid(panels, 1),
    )
    .with_size(1000, 800);
    report(render(&fig, &dir, "02_envelopes")?);

    // 3. Log axis spanning 1e-12..1e2 with a tolerance line and a negative-valued series.
    let sv: Vec<(f64, f64)> = (1..=15)
        .map(|i| {
            (
                i as f64,
                if i <= 12 {
                    13.38 * 10f64.powf(-(i as f64 - 1.0) * 0.7)
                } else {
                    2.9e-13 * (16 - i) as f64
                },
            )
        })
        .collect();
    let neg: Vec<(f64, f64)> = (1..=15)
        .map(|i| {
            (
                i as f64,
                -3.0 * 10f64.powf(-(i as f64) * 0.8) * if i % 2 == 0 { 1.0 } else { -1.0 },
            )
        })
        .collect();
    let p = Panel::new("index i", "σi (singular value)")
        .log_y()
        .with_series(Series::new("scheme I", sv).with_markers())
        .with_series(
            Series::new("alternating sign", neg)
                .with_markers()
                .with_style(LineStyle::Dashed),
        )
        .with_reference_line(1.8e-11, Some("rank tolerance"));
    let fig = Figure::line(
        "Singular values of the stripped observability matrix (cf. Table 1)",
        LineChart::single(p),
    );
    report(render(&fig, &dir, "03_log_axis")?);

    // 4. Tiny values on a linear axis: scale-factor estimates with dashed envelopes.
    let mut p = Panel::new("t (s)", "scale-factor error");
    for (i, name) in ["kx", "ky", "kz"].iter().enumerate() {
        let s: Vec<(f64, f64)> = t
            .iter()
            .map(|&tt| (tt, 3e-9 * (-tt / 90.0).exp() + 2e-10 * (i as f64 + 1.0)))
            .collect();
        let e: Vec<(f64, f64)> = t
            .iter()
            .map(|&tt| (tt, 2e-9 * (-tt / 90.0).exp() * (tt / 30.0 + i as f64).cos()))
            .collect();
        p = p.with_series(Series::new(format!("{name} error"), e).with_envelope(
            Envelope::symmetric(format!("{name} ±3σ"), &s, EnvelopeStyle::Dashed),
        ));
    }
    let p = p
        .with_reference_line(5e-10, Some("+5×10⁻¹⁰ claim"))
        .with_reference_line(-5e-10, None);
    let fig = Figure::line(
        "Scale-factor estimation errors, scheme IV (cf. Fig. 11)",
        LineChart::single(p),
    );
    report(render(&fig, &dir, "04_tiny_values")?);

    // 5. Grouped bars on a log axis.
    let params = [
        "kx", "ky", "kz", "kg0x", "kg0y", "kg0z", "Δsx", "Δsy", "Δsz", "Δox", "Δoy", "Δoz",
    ];
    let raw = [
        3.1e-3, 2.4e-1, 2.9e-3, 13.4, 0.9, 13.4, 8.8e-1, 4.4e-2, 2.1e-6, 3.0e-6, 5.1e-2, 9.2e-1,
    ];
    let scaled: Vec<f64> = raw
        .iter()
        .enumerate()
        .map(|(i, v)| v * (1.0 + 0.5 * (i as f64).sin()) * 1e-2)
        .collect();
    let bars = BarChart::new(
        params.iter().map(|s| s.to_string()).collect(),
        "parameter",
        "output-sensitivity characteristic",
    )
    .with_group("raw (per unit)", raw.to_vec())
    .with_group("scaled by the error budget", scaled)
    .log_y();
    let fig = Figure::bar(
        "Output-sensitivity characteristic per parameter (cf. Figs. 2-6)",
        bars,
    );
    report(render(&fig, &dir, "05_bars_log")?);

    // 6. Bars with long category labels on a linear axis.
    let cats = [
        "scheme II (15 states)",
        "scheme III (pseudo frame)",
        "scheme IV (compensated)",
        "scheme V (Δsy, Δoy omitted)",
    ];
    let bars = BarChart::new(
        cats.iter().map(|s| s.to_string()).collect(),
        "",
        "final error (″)",
    )
    .with_group("φx", vec![0.2452, 0.0250, 0.1321, 0.2158])
    .with_group("φy", vec![25.4548, 5.0448, 6.8604, 22.0510])
    .with_group("φz", vec![0.6169, 0.0398, 0.2344, 0.5030]);
    let fig =
        Figure::bar("Final misalignment estimation errors (Table 3)", bars).with_size(1000, 650);
    report(render(&fig, &dir, "06_bars_long_labels")?);

    // 7. Heat map over a 2-parameter grid.
    let x: Vec<f64> = (0..=20).map(|i| 0.25 + 0.0875 * i as f64).collect();
    let y: Vec<f64> = (0..=15).map(|j| j as f64 * 0.0002).collect();
    let values: Vec<Vec<f64>> = y
        .iter()
        .map(|&yy| {
            x.iter()
                .map(|&xx| {
                    let v = (-(xx - 1.1f64).powi(2) / 0.5 - (yy * 1e4 - 17.0f64).powi(2) / 150.0)
                        .exp()
                        * 20.0
                        + 3.0;
                    if xx > 1.9 && yy < 0.0003 { f64::NAN } else { v }
                })
                .collect()
        })
        .collect();
    let map = HeatMap {
        x_label: "initial rate ω0 (°/s)".into(),
        y_label: "rate slope dω/dt (°/s²)".into(),
        value_label: "φy observability (1/σ, 1/″)".into(),
        x,
        y,
        values,
        color_scale: Scale::Linear,
        best: BestCell::Max,
        marks: vec![HeatMark {
            label: "reference".into(),
            x: 0.5,
            y: 0.5,
        }],
    };
    let fig = Figure::heat_map("Azimuth observability over linear-ramp profiles", map);
    report(render(&fig, &dir, "07_heat_map")?);

    // 8. Scatter with a Pareto front and reference points.
    let mut pts = Vec::new();
    let mut s = 12345u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..400 {
        let dur = 120.0 + 600.0 * rnd();
        let err = 300.0 / dur.sqrt() * (1.0 + 2.5 * rnd());
        pts.push((dur, err));
    }
    let front = pareto_front(&pts, Goal::Minimize, Goal::Minimize);
    let plot = ScatterPlot::new("alignment time (s)", "φy 1σ (″)")
        .with_set("random profiles", pts)
        .with_pareto("Pareto front", front)
        .with_reference("scheme II (paper)", 360.0, 25.45)
        .with_reference("scheme III", 360.0, 5.04);
    let fig = Figure::scatter("Profile sweep: accuracy against duration", plot);
    report(render(&fig, &dir, "08_scatter_pareto")?);

    // 9. Rotated category labels in a narrow figure, signed values.
    let names = [
        "kx scale factor",
        "ky scale factor",
        "kz scale factor",
        "kg0x bias",
        "kg0y bias",
        "kg0z bias",
        "Δsx install.",
        "Δsy install.",
        "Δsz install.",
        "Δox install.",
        "Δoy install.",
        "Δoz install.",
    ];
    let v: Vec<f64> = (0..12)
        .map(|i| ((i as f64) * 0.9).sin() * 10f64.powi(i % 3))
        .collect();
    let bars = BarChart::new(
        names.iter().map(|s| s.to_string()).collect(),
        "parameter",
        "correlation with φy (%)",
    )
    .with_group("scheme II", v.clone())
    .with_group("scheme III", v.iter().map(|x| 0.4 * x).collect());
    let fig = Figure::bar("Signed values, vertical category labels", bars).with_size(700, 520);
    report(render(&fig, &dir, "09_bars_rotated")?);

    // 10. Panels with different series: each panel keeps its own legend.
    let p1 = Panel::new("t (s)", "Δsx estimate (′)")
        .with_series(Series::new(
            "estimate",
            t.iter().map(|&tt| (tt, 1.0 - (-tt / 50.0).exp())).collect(),
        ))
        .with_reference_line(1.0, Some("true value"));
    let p2 = Panel::new("t (s)", "Δoz estimate (′)")
        .with_series(Series::new(
            "estimate",
            t.iter()
                .map(|&tt| (tt, 1.0 - (-tt / 80.0).exp() * (tt / 20.0).cos()))
                .collect(),
        ))
        .with_series(
            Series::new(
                "consider bound",
                t.iter()
                    .map(|&tt| (tt, 1.0 + 2.0 * (-tt / 80.0).exp()))
                    .collect(),
            )
            .with_style(LineStyle::Dotted),
        )
        .with_reference_line(1.0, Some("true value"));
    let fig = Figure::line(
        "Installation-angle estimates, scheme II (cf. Figs. 9-10)",
        LineChart::grid(vec![p1, p2], 2),
    )
    .with_size(1100, 450);
    report(render(&fig, &dir, "10_own_legends")?);

    // 11. One panel per state (15 states), shared legend.
    let states = [
        "φx (″)",
        "φy (″)",
        "φz (″)",
        "kx",
        "ky",
        "kz",
        "kg0x (°/h)",
        "kg0y (°/h)",
        "kg0z (°/h)",
        "Δsx (′)",
        "Δsy (′)",
        "Δsz (′)",
        "Δox (′)",
        "Δoy (′)",
        "Δoz (′)",
    ];
    let panels: Vec<Panel> = states
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let scale = 10f64.powi(k as i32 % 4 - 2);
            let sig: Vec<(f64, f64)> = t
                .iter()
                .map(|&tt| {
                    (
                        tt,
                        3.0 * scale * (0.1 + (-tt / (40.0 + 10.0 * k as f64)).exp()),
                    )
                })
                .collect();
            let err: Vec<(f64, f64)> = t
                .iter()
                .map(|&tt| {
                    (
                        tt,
                        scale * (0.1 + (-tt / 50.0).exp()) * (tt / 25.0 + k as f64).sin(),
                    )
                })
                .collect();
            Panel::new("t (s)", format!("{name} error")).with_series(
                Series::new("error", err).with_envelope(Envelope::symmetric(
                    "±3σ",
                    &sig,
                    EnvelopeStyle::Band,
                )),
            )
        })
        .collect();
    let fig = Figure::line("Estimation errors of all 15 states, scheme II, with a title long enough that it must shrink to fit the figure width", LineChart::grid(panels, 5)).with_size(1500, 900);
    report(render(&fig, &dir, "11_fifteen_states")?);

    // 12. Many series: the legend flows into a second column instead of running off.
    let mut p = Panel::new("t (s)", "value");
    for k in 0..30 {
        p = p.with_series(Series::new(
            format!("profile {k:02}"),
            t.iter()
                .map(|&tt| (tt, (tt / 60.0 + k as f64 * 0.2).sin() + k as f64 * 0.1))
                .collect(),
        ));
    }
    let fig = Figure::line("Thirty series", LineChart::single(p));
    report(render(&fig, &dir, "12_many_series")?);

    // An index page showing every PNG written above.
    let mut stems: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|source| ReportError::Io {
            path: dir.clone(),
            source,
        })?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter_map(|n| n.strip_suffix(".png").map(str::to_string))
        .collect();
    stems.sort();
    let mut page = HtmlPage::new("alignlab-report gallery")
        .paragraph("Every figure kind, drawn from synthetic data.");
    for stem in stems {
        page = page.section(
            Section::new(stem.clone()).figure(
                FigureRef::png(format!("{stem}.png"), stem.clone())
                    .with_svg_link(format!("{stem}.svg")),
            ),
        );
    }
    write_text(&dir.join("index.html"), &page.to_html())?;
    println!("{}", dir.join("index.html").display());
    Ok(())
}

fn report(paths: [PathBuf; 2]) {
    for p in paths {
        println!("{}", p.display());
    }
}
