//! Line charts: panels in a grid, series with envelopes, reference lines, log axes.

use plotters::prelude::DrawingBackend;

use crate::ReportError;
use crate::axes::{
    self, AxesSpec, LegendEntry, Marker, REF_PATTERN, Swatch, XKind, draw_frame, draw_grid,
    draw_legend, draw_marker, legend_size, palette, stroke,
};
use crate::canvas::{Canvas, HAlign, Paint, Rect, VAlign, clip_polygon, clip_polyline};
use crate::figure::{EnvelopeStyle, LineChart, LineStyle, Panel, Rgb, Scale, Series, SharedY};
use crate::ticks::{axis_label, extent, to_plot};

const REF_PAINT: Paint = Paint::solid(Rgb(70, 70, 70));
const LINE_W: f64 = 1.6;
const BAND_ALPHA: f64 = 0.18;

fn series_color(s: &Series, i: usize) -> Rgb {
    s.color.unwrap_or_else(|| palette(i))
}

fn legend_entries(p: &Panel) -> Vec<LegendEntry> {
    let mut out: Vec<LegendEntry> = Vec::new();
    for (i, s) in p.series.iter().enumerate() {
        let paint = Paint::solid(series_color(s, i));
        out.push(LegendEntry {
            label: s.name.clone(),
            swatch: Swatch::Line {
                paint,
                style: s.style,
                width: LINE_W,
                marker: s.markers.then_some(Marker::Circle),
            },
        });
        if let Some(env) = &s.envelope {
            let swatch = match env.style {
                EnvelopeStyle::Band => Swatch::Patch {
                    paint: paint.with_alpha(BAND_ALPHA + 0.07),
                },
                EnvelopeStyle::Dashed => Swatch::Line {
                    paint,
                    style: LineStyle::Dashed,
                    width: 1.1,
                    marker: None,
                },
            };
            let e = LegendEntry {
                label: env.label.clone(),
                swatch,
            };
            if !out.contains(&e) {
                out.push(e);
            }
        }
    }
    for r in &p.reference_lines {
        if let Some(l) = &r.label {
            out.push(LegendEntry {
                label: l.clone(),
                swatch: Swatch::RefLine { paint: REF_PAINT },
            });
        }
    }
    out.retain(|e| !e.label.is_empty());
    out
}

/// Data extents of a panel in plot space; `None` if nothing finite can be shown.
/// Also reports whether any y value is negative (relevant on a log axis).
/// Plot-space x and y extents of a panel, and whether any y value is negative.
struct PanelExtent {
    x: (f64, f64),
    y: (f64, f64),
    negative: bool,
}

fn panel_extent(p: &Panel) -> Option<PanelExtent> {
    let ys = p.y_scale;
    let mut xs = Vec::new();
    let mut yv = Vec::new();
    let mut negative = false;
    for s in &p.series {
        for &(x, y) in &s.points {
            if let (true, Some(t)) = (x.is_finite(), to_plot(ys, y)) {
                xs.push(x);
                yv.push(t);
                negative |= y < 0.0;
            }
        }
        if let Some(env) = &s.envelope {
            for &(x, lo, hi) in &env.points {
                if !x.is_finite() {
                    continue;
                }
                for v in [lo, hi] {
                    if let Some(t) = to_plot(ys, v) {
                        // On a log axis the band's lower edge may be ≤ 0: it is clamped to
                        // the axis, so only positive values set the range.
                        if ys == Scale::Linear || v > 0.0 {
                            yv.push(t);
                            xs.push(x);
                        }
                    }
                }
            }
        }
    }
    let data_x = extent(xs.iter().copied())?;
    for r in &p.reference_lines {
        if let Some(t) = to_plot(ys, r.y) {
            yv.push(t);
        }
    }
    let data_y = extent(yv)?;
    Some(PanelExtent {
        x: data_x,
        y: data_y,
        negative,
    })
}

struct PanelPlan<'a> {
    panel: &'a Panel,
    x_extent: (f64, f64),
    y_extent: (f64, f64),
    y_label: String,
    legend: Vec<LegendEntry>,
    /// No finite data: drawn as a "no data" cell.
    empty: bool,
}

/// Widen the y extents of the panels that share a range ([`SharedY`]) to their union: a
/// group is a grid row, a grid column or the whole chart, and within it only panels with
/// data and of the same y scale share (a log and a linear extent are not comparable).
fn share_y_extents(plans: &mut [PanelPlan<'_>], shared: SharedY, columns: usize) {
    let group_of = |i: usize| match shared {
        SharedY::None => None,
        SharedY::All => Some(0),
        SharedY::Rows => Some(i / columns),
        SharedY::Columns => Some(i % columns),
    };
    let mut unions: Vec<(usize, Scale, (f64, f64))> = Vec::new();
    for (i, p) in plans.iter().enumerate() {
        let Some(g) = group_of(i).filter(|_| !p.empty) else {
            continue;
        };
        let scale = p.panel.y_scale;
        match unions.iter_mut().find(|(h, s, _)| *h == g && *s == scale) {
            Some((_, _, e)) => *e = (e.0.min(p.y_extent.0), e.1.max(p.y_extent.1)),
            None => unions.push((g, scale, p.y_extent)),
        }
    }
    for (i, p) in plans.iter_mut().enumerate() {
        let Some(g) = group_of(i).filter(|_| !p.empty) else {
            continue;
        };
        let scale = p.panel.y_scale;
        if let Some((_, _, e)) = unions.iter().find(|(h, s, _)| *h == g && *s == scale) {
            p.y_extent = *e;
        }
    }
}

/// The cell of a panel without finite data: a light frame, the panel's title and "no data".
fn draw_no_data<DB: DrawingBackend>(
    c: &Canvas<DB>,
    outer: Rect,
    title: Option<&str>,
) -> Result<(), ReportError> {
    let frame = Rect {
        x0: outer.x0 + 40.0,
        y0: outer.y0 + 28.0,
        x1: outer.x1 - 8.0,
        y1: outer.y1 - 30.0,
    };
    c.stroke_rect(frame, crate::axes::GRID, 1.0)?;
    if let Some(t) = title {
        c.text(
            t,
            ((frame.x0 + frame.x1) / 2.0, outer.y0 + 6.0),
            crate::axes::PANEL_TITLE_SIZE,
            HAlign::Center,
            VAlign::Top,
            crate::canvas::TEXT,
            false,
        )?;
    }
    c.text(
        "no data",
        ((frame.x0 + frame.x1) / 2.0, (frame.y0 + frame.y1) / 2.0),
        crate::axes::PANEL_TITLE_SIZE,
        HAlign::Center,
        VAlign::Middle,
        crate::canvas::TEXT,
        false,
    )
}

pub(crate) fn draw<DB: DrawingBackend>(
    c: &Canvas<DB>,
    figure: &str,
    chart: &LineChart,
    area: Rect,
) -> Result<(), ReportError> {
    if chart.panels.is_empty() {
        return Err(ReportError::Empty {
            figure: figure.to_string(),
            panel: None,
        });
    }
    if chart.columns == 0 {
        return Err(ReportError::InvalidFigure {
            figure: figure.to_string(),
            message: "a line chart needs at least one column of panels".into(),
        });
    }
    let multi = chart.panels.len() > 1;
    // A panel without finite data is drawn as a titled "no data" cell; only a chart with no
    // data at all is an error (the figure is then left out).
    if chart.panels.iter().all(|p| panel_extent(p).is_none()) {
        return Err(ReportError::Empty {
            figure: figure.to_string(),
            panel: None,
        });
    }
    let mut plans = Vec::with_capacity(chart.panels.len());
    for p in &chart.panels {
        let (x_extent, y_extent, y_label, empty) = match panel_extent(p) {
            Some(PanelExtent { x, y, negative }) => {
                (x, y, axis_label(&p.y_label, p.y_scale, negative), false)
            }
            None => ((0.0, 1.0), (0.0, 1.0), p.y_label.clone(), true),
        };
        plans.push(PanelPlan {
            panel: p,
            x_extent,
            y_extent,
            y_label,
            legend: if empty { Vec::new() } else { legend_entries(p) },
            empty,
        });
    }
    share_y_extents(&mut plans, chart.shared_y, chart.columns);
    let with_data: Vec<&PanelPlan> = plans.iter().filter(|p| !p.empty).collect();
    let shared = !multi || with_data.windows(2).all(|w| w[0].legend == w[1].legend);
    let columns = chart.columns.min(plans.len());
    let rows = plans.len().div_ceil(columns);

    let mut grid_area = area;
    let shared_legend = if shared {
        with_data[0].legend.clone()
    } else {
        Vec::new()
    };
    let (lw, _) = legend_size(c, &shared_legend)?;
    if lw > 0.0 {
        grid_area.x1 -= lw + 18.0;
    }
    let cell_w = grid_area.w() / columns as f64;
    let cell_h = grid_area.h() / rows as f64;
    let mut first_plot_top = None;
    let outer_of = |i: usize| {
        let (row, col) = (i / columns, i % columns);
        Rect {
            x0: grid_area.x0 + col as f64 * cell_w,
            y0: grid_area.y0 + row as f64 * cell_h,
            x1: grid_area.x0 + (col + 1) as f64 * cell_w
                - if col + 1 < columns { 12.0 } else { 0.0 },
            y1: grid_area.y0 + (row + 1) as f64 * cell_h - if row + 1 < rows { 6.0 } else { 0.0 },
        }
    };
    let legend_of = |plan: &PanelPlan| {
        if shared {
            Vec::new()
        } else {
            plan.legend.clone()
        }
    };
    let spec_of = |i: usize, olw: f64, inset: f64| {
        let plan = &plans[i];
        // Panels stacked in a column with the same x label show it only at the bottom.
        let below_same = plans
            .get(i + columns)
            .is_some_and(|b| b.panel.x_label == plan.panel.x_label);
        let x_label = if below_same {
            ""
        } else {
            plan.panel.x_label.as_str()
        };
        let has_markers = plan.panel.series.iter().any(|s| s.markers);
        AxesSpec {
            title: plan.panel.title.as_deref(),
            x_label,
            y_label: &plan.y_label,
            x: XKind::Numeric {
                scale: Scale::Linear,
                extent: plan.x_extent,
                pad: if has_markers { 0.02 } else { 0.0 },
            },
            y_scale: plan.panel.y_scale,
            y_extent: plan.y_extent,
            y_pad: 0.05,
            y_include_zero: false,
            right_reserve: if olw > 0.0 { olw + 8.0 } else { 0.0 },
            top_reserve: 0.0,
            min_left_inset: inset,
        }
    };
    // First pass: the left inset each panel needs; panels of a column then share the
    // largest, so their plot areas line up.
    let mut insets = vec![0.0f64; columns];
    for i in 0..plans.len() {
        if plans[i].empty {
            continue;
        }
        let outer = outer_of(i);
        let (olw, _) = legend_size(c, &legend_of(&plans[i]))?;
        let a = axes::layout(c, outer, &spec_of(i, olw, 0.0))?;
        insets[i % columns] = insets[i % columns].max(a.rect.x0 - outer.x0);
    }
    for (i, plan) in plans.iter().enumerate() {
        let outer = outer_of(i);
        if plan.empty {
            draw_no_data(c, outer, plan.panel.title.as_deref())?;
            continue;
        }
        let own_legend = legend_of(plan);
        let (olw, _) = legend_size(c, &own_legend)?;
        let spec = spec_of(i, olw, insets[i % columns]);
        let a = axes::layout(c, outer, &spec)?;
        first_plot_top.get_or_insert(a.rect.y0);
        draw_grid(c, &a)?;
        draw_panel_data(c, &a, plan.panel)?;
        draw_frame(c, &a, &spec)?;
        if olw > 0.0 {
            draw_legend(c, (a.rect.x1 + 16.0, a.rect.y0), &own_legend)?;
        }
    }
    if lw > 0.0 {
        let top = first_plot_top.unwrap_or(area.y0);
        draw_legend(c, (grid_area.x1 + 18.0, top), &shared_legend)?;
    }
    Ok(())
}

fn draw_panel_data<DB: DrawingBackend>(
    c: &Canvas<DB>,
    a: &axes::Axes,
    p: &Panel,
) -> Result<(), ReportError> {
    let r = a.rect;
    // Bands first (under every line), then dashed envelopes, reference lines, series.
    for (i, s) in p.series.iter().enumerate() {
        if let Some(env) = &s.envelope
            && env.style == EnvelopeStyle::Band
        {
            let paint = Paint::solid(series_color(s, i)).with_alpha(BAND_ALPHA);
            for run in band_runs(a, &env.points) {
                let poly = clip_polygon(&run, &r);
                c.fill_polygon(&poly, paint)?;
            }
        }
    }
    for (i, s) in p.series.iter().enumerate() {
        if let Some(env) = &s.envelope
            && env.style == EnvelopeStyle::Dashed
        {
            let paint = Paint::solid(series_color(s, i));
            let lower: Vec<(f64, f64)> = env.points.iter().map(|&(x, lo, _)| (x, lo)).collect();
            let upper: Vec<(f64, f64)> = env.points.iter().map(|&(x, _, hi)| (x, hi)).collect();
            for curve in [lower, upper] {
                for piece in mapped_runs(a, &curve) {
                    for part in clip_polyline(&piece, &r) {
                        stroke(c, &part, paint, 1.1, LineStyle::Dashed)?;
                    }
                }
            }
        }
    }
    for rl in &p.reference_lines {
        if let Some(y) = a.map_y(rl.y)
            && y >= r.y0 - 1e-9
            && y <= r.y1 + 1e-9
        {
            c.dashed(&[(r.x0, y), (r.x1, y)], REF_PAINT, 1.2, REF_PATTERN)?;
        }
    }
    for (i, s) in p.series.iter().enumerate() {
        let paint = Paint::solid(series_color(s, i));
        for piece in mapped_runs(a, &s.points) {
            for part in clip_polyline(&piece, &r) {
                stroke(c, &part, paint, LINE_W, s.style)?;
            }
            if s.markers {
                for &q in piece.iter().filter(|q| r.contains(**q)) {
                    draw_marker(c, q, Marker::Circle, 3.0, paint)?;
                }
            }
        }
    }
    Ok(())
}

/// Pixel polylines of the showable runs of `pts` (a run breaks at any point that cannot
/// be shown: non-finite, or ≤ 0 magnitude on a log axis).
fn mapped_runs(a: &axes::Axes, pts: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    let mut cur = Vec::new();
    for &p in pts {
        match a.map(p) {
            Some(q) => cur.push(q),
            None => {
                if !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                }
            }
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Closed pixel polygons of the runs of a band; on a log axis a lower edge ≤ 0 is clamped
/// just below the axis.
fn band_runs(a: &axes::Axes, pts: &[(f64, f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let below = a.rect.y1 + 2.0;
    let mut out = Vec::new();
    let mut upper: Vec<(f64, f64)> = Vec::new();
    let mut lower: Vec<(f64, f64)> = Vec::new();
    let flush = |upper: &mut Vec<(f64, f64)>, lower: &mut Vec<(f64, f64)>, out: &mut Vec<_>| {
        if upper.len() >= 2 {
            let mut poly = std::mem::take(upper);
            poly.extend(lower.drain(..).rev());
            out.push(poly);
        }
        upper.clear();
        lower.clear();
    };
    for &(x, lo, hi) in pts {
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        let px = a.x.as_ref().and_then(|ax| ax.to_plot(x)).map(|t| a.px(t));
        let up = if a.y.scale == Scale::Log && hi <= 0.0 {
            None
        } else {
            a.map_y(hi)
        };
        let low = match a.y.scale {
            Scale::Log if lo.is_finite() && lo <= 0.0 => Some(below),
            _ => a.map_y(lo),
        };
        match (px, up, low) {
            (Some(px), Some(u), Some(l)) => {
                upper.push((px, u));
                lower.push((px, l));
            }
            _ => flush(&mut upper, &mut lower, &mut out),
        }
    }
    flush(&mut upper, &mut lower, &mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan(panel: &Panel) -> PanelPlan<'_> {
        let e = panel_extent(panel).expect("data");
        PanelPlan {
            panel,
            x_extent: e.x,
            y_extent: e.y,
            y_label: panel.y_label.clone(),
            legend: Vec::new(),
            empty: false,
        }
    }

    fn panel(lo: f64, hi: f64) -> Panel {
        Panel::new("t", "y").with_series(Series::new("s", vec![(0.0, lo), (1.0, hi)]))
    }

    #[test]
    fn shared_groups_take_the_union_of_their_extents() {
        // A 2 × 2 grid: [0, 1] [−2, 0.5] / [3, 4] [0.1, 10] (last one on a log axis).
        let panels = [
            panel(0.0, 1.0),
            panel(-2.0, 0.5),
            panel(3.0, 4.0),
            panel(0.1, 10.0).log_y(),
        ];
        let extents = |shared: SharedY| {
            let mut plans: Vec<PanelPlan> = panels.iter().map(plan).collect();
            share_y_extents(&mut plans, shared, 2);
            plans.iter().map(|p| p.y_extent).collect::<Vec<_>>()
        };
        let own = extents(SharedY::None);
        assert_eq!(own[0], (0.0, 1.0));
        assert_eq!(own[1], (-2.0, 0.5));
        assert_eq!(own[3], (-1.0, 1.0), "log panels hold log10 extents");
        let all = extents(SharedY::All);
        assert_eq!(&all[..3], &[(-2.0, 4.0); 3]);
        assert_eq!(
            all[3],
            (-1.0, 1.0),
            "a log panel does not share with linear ones"
        );
        let rows = extents(SharedY::Rows);
        assert_eq!(rows, [(-2.0, 1.0), (-2.0, 1.0), (3.0, 4.0), (-1.0, 1.0)]);
        let columns = extents(SharedY::Columns);
        assert_eq!(columns, [(0.0, 4.0), (-2.0, 0.5), (0.0, 4.0), (-1.0, 1.0)]);
    }
}
