//! End-to-end rendering tests: every figure kind to PNG and SVG, determinism, log axes,
//! error cases.

use std::path::PathBuf;

use alignlab_report::{
    BarChart, BestCell, Envelope, EnvelopeStyle, Figure, HeatMap, LineChart, LineStyle, Panel,
    ReportError, Scale, ScatterPlot, Series, render, render_rgb, render_svg_string,
};

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "alignlab-report-test-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Width and height from a PNG's IHDR chunk.
fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    assert_eq!(&bytes[12..16], b"IHDR");
    let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
    (w, h)
}

fn ramp(n: usize, f: impl Fn(f64) -> f64) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|k| {
            let t = 360.0 * k as f64 / n as f64;
            (t, f(t))
        })
        .collect()
}

fn line_figure() -> Figure {
    let sigma: Vec<(f64, f64)> = ramp(120, |t| 3.0 * (0.3 + 10.0 * (-t / 60.0).exp()));
    let a = Panel::new("t (s)", "φy error (″)")
        .with_title("ΔIx")
        .with_series(
            Series::new("error", ramp(120, |t| (t / 30.0).sin() * (-t / 90.0).exp()))
                .with_envelope(Envelope::symmetric("±3σ", &sigma, EnvelopeStyle::Band)),
        )
        .with_reference_line(0.0, Some("zero"));
    let b = Panel::new("t (s)", "φy error (″)")
        .with_title("ΔIz")
        .with_series(
            Series::new("error", ramp(120, |t| (t / 40.0).cos()))
                .with_envelope(Envelope::symmetric("±3σ", &sigma, EnvelopeStyle::Band)),
        )
        .with_reference_line(0.0, Some("zero"));
    Figure::line("Line chart test φ Δ ″ °", LineChart::grid(vec![a, b], 2))
}

fn bar_figure() -> Figure {
    let cats: Vec<String> = ["kx", "ky", "kz", "kg0x", "Δsx", "Δox"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    Figure::bar(
        "Bar chart test",
        BarChart::new(cats, "parameter", "characteristic (°/h)")
            .with_group("raw", vec![1e-3, 0.2, 3e-3, 13.4, 0.9, 3e-6])
            .with_group("scaled", vec![1e-5, 2e-3, 3e-5, 0.13, 9e-3, 3e-8])
            .log_y(),
    )
}

fn heat_figure() -> Figure {
    let x: Vec<f64> = (0..10).map(|i| 0.5 + 0.1 * i as f64).collect();
    let y: Vec<f64> = (0..6).map(|j| j as f64).collect();
    let values = y
        .iter()
        .map(|&yy| x.iter().map(|&xx| xx * yy + 1.0).collect())
        .collect();
    Figure::heat_map(
        "Heat map test",
        HeatMap {
            x_label: "ω0 (°/s)".into(),
            y_label: "segments".into(),
            value_label: "objective".into(),
            x,
            y,
            values,
            color_scale: Scale::Linear,
            value_range: None,
            best: BestCell::Max,
            marks: Vec::new(),
        },
    )
}

fn scatter_figure() -> Figure {
    let pts: Vec<(f64, f64)> = (0..50)
        .map(|i| (i as f64, 100.0 / (1.0 + i as f64) + (i % 7) as f64))
        .collect();
    let front = alignlab_report::pareto_front(
        &pts,
        alignlab_report::Goal::Minimize,
        alignlab_report::Goal::Minimize,
    );
    Figure::scatter(
        "Scatter test",
        ScatterPlot::new("time (s)", "σ (″)")
            .with_set("profiles", pts)
            .with_pareto("front", front)
            .with_reference("paper", 20.0, 30.0),
    )
}

fn all_figures() -> Vec<(&'static str, Figure)> {
    vec![
        ("line", line_figure()),
        ("bar", bar_figure()),
        ("heat", heat_figure()),
        ("scatter", scatter_figure()),
    ]
}

#[test]
fn every_kind_renders_to_png_and_svg() {
    let dir = temp_dir("kinds");
    for (stem, fig) in all_figures() {
        let fig = fig.with_size(900, 560);
        let [png, svg] = render(&fig, &dir, stem).unwrap();
        assert_eq!(png, dir.join(format!("{stem}.png")));
        assert_eq!(svg, dir.join(format!("{stem}.svg")));
        let bytes = std::fs::read(&png).unwrap();
        assert_eq!(png_size(&bytes), (900, 560), "{stem}");
        let text = std::fs::read_to_string(&svg).unwrap();
        assert!(text.starts_with("<svg"), "{stem}");
        assert!(text.contains(&fig.title), "{stem}: SVG lacks its title");
        assert!(text.contains("width=\"900\" height=\"560\""), "{stem}");
    }
}

#[test]
fn default_size_is_1000_by_600() {
    let fig = line_figure();
    assert_eq!((fig.width, fig.height), (1000, 600));
    let px = render_rgb(&fig).unwrap();
    assert_eq!(px.len(), 1000 * 600 * 3);
}

#[test]
fn rendering_is_byte_identical() {
    let (a, b) = (temp_dir("det-a"), temp_dir("det-b"));
    for (stem, fig) in all_figures() {
        let first = render(&fig, &a, stem).unwrap();
        let second = render(&fig, &b, stem).unwrap();
        for (p, q) in first.iter().zip(&second) {
            let (x, y) = (std::fs::read(p).unwrap(), std::fs::read(q).unwrap());
            assert!(x == y, "{} and {} differ", p.display(), q.display());
        }
    }
}

#[test]
fn unicode_labels_survive_into_the_svg() {
    let svg = render_svg_string(&line_figure()).unwrap();
    for s in ["φy error (″)", "ΔIx", "±3σ", "Line chart test φ Δ ″ °"] {
        assert!(svg.contains(s), "missing {s}");
    }
}

/// Pixels that are not (nearly) white.
fn ink(px: &[u8]) -> usize {
    px.chunks(3).filter(|p| p.iter().any(|&c| c < 230)).count()
}

/// Count of pixels close to an RGB colour (each channel within `tol`).
fn count_color(px: &[u8], rgb: (u8, u8, u8), tol: u8) -> usize {
    px.chunks(3)
        .filter(|p| {
            p[0].abs_diff(rgb.0) <= tol
                && p[1].abs_diff(rgb.1) <= tol
                && p[2].abs_diff(rgb.2) <= tol
        })
        .count()
}

#[test]
fn log_axis_spanning_1e_minus_12_to_1e2() {
    let pts: Vec<(f64, f64)> = (0..=14).map(|k| (k as f64, 10f64.powi(2 - k))).collect();
    let fig = Figure::line(
        "Log span",
        LineChart::single(
            Panel::new("i", "σ")
                .log_y()
                .with_series(Series::new("σ", pts).with_markers()),
        ),
    );
    let svg = render_svg_string(&fig).unwrap();
    assert!(svg.contains("10⁻¹²"), "bottom decade label missing");
    assert!(svg.contains("10²"), "top decade label missing");
    let px = render_rgb(&fig).unwrap();
    // The series colour (palette blue) must be drawn: 15 markers of radius 3 and the line.
    assert!(count_color(&px, (31, 119, 180), 12) > 300);
}

#[test]
fn negative_values_on_a_log_axis_are_plotted_by_magnitude() {
    let pts: Vec<(f64, f64)> = (0..=10).map(|k| (k as f64, -(10f64.powi(-k)))).collect();
    let with_zero = {
        let mut p = pts.clone();
        p.insert(5, (4.5, 0.0));
        p
    };
    let fig = Figure::line(
        "Negative log",
        LineChart::single(
            Panel::new("t (s)", "ΔIx (°/h)")
                .log_y()
                .with_series(Series::new("ΔIx", with_zero)),
        ),
    );
    let svg = render_svg_string(&fig).unwrap();
    assert!(
        svg.contains("|ΔIx| (°/h)"),
        "axis label must say it shows the magnitude"
    );
    assert!(svg.contains("10⁻¹⁰") && svg.contains("10⁰"));
    assert!(count_color(&render_rgb(&fig).unwrap(), (31, 119, 180), 12) > 100);
}

#[test]
fn empty_and_non_finite_data_is_an_error() {
    let empty = Figure::line("Nothing", LineChart::single(Panel::new("x", "y")));
    assert!(matches!(
        render_svg_string(&empty),
        Err(ReportError::Empty { .. })
    ));

    let nan = Figure::line(
        "All NaN",
        LineChart::single(Panel::new("x", "y").with_series(Series::new(
            "s",
            vec![(f64::NAN, 1.0), (1.0, f64::INFINITY)],
        ))),
    );
    assert!(matches!(render_rgb(&nan), Err(ReportError::Empty { .. })));

    // Zeros cannot be shown on a log axis.
    let zeros = Figure::line(
        "Zeros on log",
        LineChart::single(
            Panel::new("x", "y")
                .log_y()
                .with_series(Series::new("s", vec![(0.0, 0.0), (1.0, 0.0)])),
        ),
    );
    assert!(matches!(render_rgb(&zeros), Err(ReportError::Empty { .. })));

    let second_panel_empty = Figure::line(
        "One empty panel",
        LineChart::grid(
            vec![
                Panel::new("x", "y").with_series(Series::new("s", vec![(0.0, 1.0), (1.0, 2.0)])),
                Panel::new("x", "y"),
            ],
            2,
        ),
    );
    // One empty panel of two: the other is drawn, the empty one says "no data".
    let svg = render_svg_string(&second_panel_empty).expect("drawn");
    assert!(svg.contains("no data"), "the empty panel is marked");
    let rgb = render_rgb(&second_panel_empty).expect("drawn");
    assert!(
        count_color(&rgb, (31, 119, 180), 12) > 50,
        "the first panel's curve"
    );
    // Every panel empty: still an error (the figure is left out).
    let all_empty = Figure::line(
        "All panels empty",
        LineChart::grid(vec![Panel::new("x", "y"), Panel::new("x", "y")], 2),
    );
    assert!(matches!(
        render_svg_string(&all_empty),
        Err(ReportError::Empty { panel: None, .. })
    ));
    let one = Figure::line(
        "One panel with data",
        LineChart::grid(
            vec![Panel::new("x", "y").with_series(Series::new("s", vec![(0.0, 1.0), (1.0, 2.0)]))],
            1,
        ),
    );
    assert!(!render_svg_string(&one).unwrap().contains("no data"));

    let bars = Figure::bar(
        "No bars",
        BarChart::new(vec!["a".into()], "", "v").with_group("g", vec![f64::NAN]),
    );
    assert!(matches!(
        render_svg_string(&bars),
        Err(ReportError::Empty { .. })
    ));
    let scatter = Figure::scatter(
        "No points",
        ScatterPlot::new("x", "y").with_set("s", vec![(f64::NAN, 0.0)]),
    );
    assert!(matches!(
        render_svg_string(&scatter),
        Err(ReportError::Empty { .. })
    ));
}

#[test]
fn non_finite_points_are_skipped_not_fatal() {
    let mut pts = ramp(50, |t| t.sin());
    pts[10].1 = f64::NAN;
    pts[20].0 = f64::INFINITY;
    pts.push((f64::NAN, f64::NAN));
    let fig = Figure::line(
        "Gaps",
        LineChart::single(
            Panel::new("t (s)", "y")
                .with_series(Series::new("s", pts).with_style(LineStyle::Dashed)),
        ),
    );
    let px = render_rgb(&fig).unwrap();
    assert!(count_color(&px, (31, 119, 180), 12) > 100);
}

#[test]
fn inconsistent_figures_are_rejected() {
    let bars = Figure::bar(
        "Mismatch",
        BarChart::new(vec!["a".into(), "b".into()], "", "v").with_group("g", vec![1.0]),
    );
    assert!(matches!(
        render_rgb(&bars),
        Err(ReportError::InvalidFigure { .. })
    ));

    let mut heat = heat_figure();
    if let alignlab_report::FigureKind::HeatMap(m) = &mut heat.kind {
        m.x.swap(0, 1);
    }
    assert!(matches!(
        render_rgb(&heat),
        Err(ReportError::InvalidFigure { .. })
    ));

    let tiny = line_figure().with_size(10, 10);
    assert!(matches!(
        render_rgb(&tiny),
        Err(ReportError::InvalidFigure { .. })
    ));

    let dir = temp_dir("stem");
    for stem in ["", "a/b", "..", "x\\y"] {
        assert!(matches!(
            render(&line_figure(), &dir, stem),
            Err(ReportError::InvalidStem { .. })
        ));
    }
}

#[test]
fn figures_draw_ink_but_keep_a_white_margin() {
    for (name, fig) in all_figures() {
        let px = render_rgb(&fig).unwrap();
        let (w, h) = (fig.width as usize, fig.height as usize);
        let total = ink(&px);
        assert!(
            total > w * h / 200,
            "{name}: almost nothing drawn ({total} px)"
        );
        // The outermost 4 px on every side stay white: nothing is clipped at the edge.
        for y in 0..h {
            for x in 0..w {
                if x < 4 || y < 4 || x >= w - 4 || y >= h - 4 {
                    let p = &px[(y * w + x) * 3..(y * w + x) * 3 + 3];
                    assert!(
                        p.iter().all(|&c| c > 240),
                        "{name}: ink at the edge ({x}, {y})"
                    );
                }
            }
        }
    }
}

/// Largest x of the plot frame (the dark 5-point polyline) in an SVG.
fn frame_right(svg: &str) -> f64 {
    let mut best = f64::NEG_INFINITY;
    for line in svg
        .lines()
        .filter(|l| l.starts_with("<polyline") && l.contains("stroke=\"#282828\""))
    {
        let pts = line
            .split("points=\"")
            .nth(1)
            .unwrap()
            .split('"')
            .next()
            .unwrap();
        let xy: Vec<(f64, f64)> = pts
            .split_whitespace()
            .map(|p| {
                let (x, y) = p.split_once(',').unwrap();
                (x.parse().unwrap(), y.parse().unwrap())
            })
            .collect();
        if xy.len() == 5 {
            best = best.max(xy.iter().map(|p| p.0).fold(f64::NEG_INFINITY, f64::max));
        }
    }
    best
}

/// x attribute of the `<text>` element whose content is `label`.
fn text_x(svg: &str, label: &str) -> f64 {
    let lines: Vec<&str> = svg.lines().collect();
    let i = lines
        .iter()
        .position(|l| *l == label)
        .expect("label not found");
    let tag = lines[i - 1];
    tag.split("x=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap()
}

#[test]
fn legends_sit_outside_the_plot_area() {
    for (fig, label) in [
        (line_figure(), "±3σ"),
        (bar_figure(), "scaled"),
        (scatter_figure(), "front"),
    ] {
        let svg = render_svg_string(&fig).unwrap();
        let right = frame_right(&svg);
        assert!(right.is_finite());
        assert!(
            text_x(&svg, label) > right + 10.0,
            "{}: legend overlaps the plot",
            fig.title
        );
    }
}

#[test]
fn log_axes_on_scatter_and_bars_label_magnitudes() {
    let pts: Vec<(f64, f64)> = (1..40)
        .map(|i| (10f64.powf(i as f64 / 8.0), -(10f64.powf(-(i as f64) / 4.0))))
        .collect();
    let mut plot = ScatterPlot::new("duration (s)", "φy error (″)").with_set("runs", pts);
    plot.x_scale = Scale::Log;
    plot.y_scale = Scale::Log;
    let svg = render_svg_string(&Figure::scatter("Log scatter", plot)).unwrap();
    assert!(svg.contains("|φy error| (″)"));
    assert!(svg.contains("duration (s)") && !svg.contains("|duration|"));

    let bars = BarChart::new(vec!["a".into(), "b".into(), "c".into()], "", "Σ (°/h)")
        .with_group("g", vec![-1e-6, 0.0, 3.0])
        .log_y();
    let svg = render_svg_string(&Figure::bar("Log bars", bars)).unwrap();
    assert!(svg.contains("|Σ| (°/h)"));
    assert!(svg.contains("10⁻⁶") && svg.contains("10¹"));
}

#[test]
fn html_page_links_rendered_figures() {
    use alignlab_report::{FigureRef, HtmlPage, Section, Table, write_text};
    let dir = temp_dir("html");
    let [png, _] = render(&bar_figure(), &dir, "bars").unwrap();
    let table = Table::new(["scheme", "φy (″)"])
        .with_align(&[alignlab_report::Align::Left, alignlab_report::Align::Right])
        .with_row(["II", "25.45"])
        .unwrap();
    let page = HtmlPage::new("alignlab")
        .section(Section::new("Table 3").table(Some("Final errors"), table))
        .section(
            Section::new("Bars")
                .figure(FigureRef::png("bars.png", "Bars").with_svg_link("bars.svg")),
        );
    let html = page.to_html();
    write_text(&dir.join("index.html"), &html).unwrap();
    assert!(png.exists());
    assert!(html.contains("<img src=\"bars.png\""));
    assert!(html.contains("<td class=\"r\">25.45</td>"));
    // Same input, same bytes: nothing time-dependent in the page.
    assert_eq!(html, page.to_html());
}

#[test]
fn unwritable_output_is_an_io_error_naming_the_path() {
    let dir = temp_dir("io");
    // A regular file where a directory is expected.
    let blocker = dir.join("not-a-dir");
    std::fs::write(&blocker, b"x").unwrap();
    match render(&bar_figure(), &blocker, "fig") {
        Err(ReportError::Io { path, .. }) => assert!(path.starts_with(&blocker)),
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

/// A mark inside the grid is drawn with its label; one outside the grid is skipped.
#[test]
fn heat_map_marks() {
    let mut fig = heat_figure();
    let plain = render_rgb(&fig).unwrap();
    if let alignlab_report::FigureKind::HeatMap(map) = &mut fig.kind {
        map.marks.push(alignlab_report::HeatMark {
            label: "scheme II".into(),
            x: 0.8,
            y: 2.0,
        });
        map.marks.push(alignlab_report::HeatMark {
            label: "outside".into(),
            x: 50.0,
            y: 2.0,
        });
    } else {
        panic!("heat_figure is a heat map");
    }
    let svg = render_svg_string(&fig).unwrap();
    assert!(svg.contains("scheme II"));
    assert!(!svg.contains("outside"));
    assert_ne!(render_rgb(&fig).unwrap(), plain, "the mark draws ink");
}
