//! Scatter plots with a highlighted Pareto front and labelled reference points.

use plotters::prelude::DrawingBackend;

use crate::ReportError;
use crate::axes::{
    self, AxesSpec, LEGEND_SIZE, LegendEntry, Marker, Swatch, XKind, draw_frame, draw_grid,
    draw_legend, draw_marker, legend_size, palette,
};
use crate::canvas::{Canvas, HAlign, Paint, Rect, TEXT, VAlign, clip_polyline};
use crate::figure::{LineStyle, Rgb, Scale, ScatterPlot};
use crate::ticks::{axis_label, extent, to_plot};

const FRONT: Paint = Paint::solid(Rgb(20, 20, 20));
const REFERENCE: Paint = Paint::solid(Rgb(255, 127, 14));
const POINT_ALPHA: f64 = 0.6;

pub(crate) fn draw<DB: DrawingBackend>(
    c: &Canvas<DB>,
    figure: &str,
    plot: &ScatterPlot,
    area: Rect,
) -> Result<(), ReportError> {
    let (xs, ys) = (plot.x_scale, plot.y_scale);
    let mut all: Vec<(f64, f64)> = plot
        .sets
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    if let Some((_, front)) = &plot.pareto {
        all.extend(front.iter().copied());
    }
    all.extend(plot.references.iter().map(|r| (r.x, r.y)));
    let shown: Vec<(f64, f64)> = all
        .iter()
        .filter_map(|&(x, y)| Some((to_plot(xs, x)?, to_plot(ys, y)?)))
        .collect();
    let empty = || ReportError::Empty {
        figure: figure.to_string(),
        panel: None,
    };
    let x_extent = extent(shown.iter().map(|p| p.0)).ok_or_else(empty)?;
    let y_extent = extent(shown.iter().map(|p| p.1)).ok_or_else(empty)?;
    let neg_x = all.iter().any(|p| p.0.is_finite() && p.0 < 0.0);
    let neg_y = all.iter().any(|p| p.1.is_finite() && p.1 < 0.0);
    let x_label = axis_label(&plot.x_label, xs, neg_x);
    let y_label = axis_label(&plot.y_label, ys, neg_y);

    let colors: Vec<Paint> = plot
        .sets
        .iter()
        .enumerate()
        .map(|(i, s)| Paint::solid(s.color.unwrap_or_else(|| palette(i))))
        .collect();
    let mut legend: Vec<LegendEntry> = plot
        .sets
        .iter()
        .zip(&colors)
        .filter(|(s, _)| !s.name.is_empty())
        .map(|(s, &p)| LegendEntry {
            label: s.name.clone(),
            swatch: Swatch::Marker {
                paint: p.with_alpha(POINT_ALPHA),
                marker: Marker::Circle,
                size: 3.5,
            },
        })
        .collect();
    if let Some((name, _)) = &plot.pareto
        && !name.is_empty()
    {
        legend.push(LegendEntry {
            label: name.clone(),
            swatch: Swatch::Line {
                paint: FRONT,
                style: LineStyle::Solid,
                width: 2.0,
                marker: Some(Marker::Square),
            },
        });
    }
    if !plot.references.is_empty() {
        legend.push(LegendEntry {
            label: if plot.references.len() == 1 {
                "reference".to_string()
            } else {
                "references".to_string()
            },
            swatch: Swatch::Marker {
                paint: REFERENCE,
                marker: Marker::Diamond,
                size: 4.5,
            },
        });
    }
    let (lw, _) = legend_size(c, &legend)?;
    let pad_x = if xs == Scale::Linear { 0.05 } else { 0.0 };
    let spec = AxesSpec {
        title: None,
        x_label: &x_label,
        y_label: &y_label,
        x: XKind::Numeric {
            scale: xs,
            extent: x_extent,
            pad: pad_x,
        },
        y_scale: ys,
        y_extent,
        y_pad: 0.05,
        y_include_zero: false,
        right_reserve: if lw > 0.0 { lw + 10.0 } else { 0.0 },
        top_reserve: 0.0,
        min_left_inset: 0.0,
    };
    let a = axes::layout(c, area, &spec)?;
    let r = a.rect;
    draw_grid(c, &a)?;
    for (s, &paint) in plot.sets.iter().zip(&colors) {
        for &p in &s.points {
            if let Some(q) = a.map(p).filter(|q| r.contains(*q)) {
                draw_marker(c, q, Marker::Circle, 3.5, paint.with_alpha(POINT_ALPHA))?;
            }
        }
    }
    if let Some((_, front)) = &plot.pareto {
        let mut pts: Vec<(f64, f64)> = front.iter().filter_map(|&p| a.map(p)).collect();
        pts.sort_by(|p, q| p.0.total_cmp(&q.0));
        for part in clip_polyline(&pts, &r) {
            c.polyline(&part, FRONT, 2.0)?;
        }
        for &q in pts.iter().filter(|q| r.contains(**q)) {
            draw_marker(c, q, Marker::Square, 3.0, FRONT)?;
        }
    }
    // Reference points: marker, then a label on a white plate, placed where it fits.
    for rp in &plot.references {
        let Some(q) = a.map((rp.x, rp.y)).filter(|q| r.contains(*q)) else {
            continue;
        };
        draw_marker(c, q, Marker::Diamond, 4.5, REFERENCE)?;
        let w = c.text_width(&rp.label, LEGEND_SIZE)?;
        let h = Canvas::<DB>::cap_height(LEGEND_SIZE);
        let right_side = q.0 + 10.0 + w + 4.0 <= r.x1;
        let above = q.1 - 10.0 - h - 4.0 >= r.y0;
        let x = if right_side { q.0 + 9.0 } else { q.0 - 9.0 - w };
        let y = if above { q.1 - 8.0 } else { q.1 + 8.0 + h };
        let plate = Rect {
            x0: x - 3.0,
            y0: y - h - 3.0,
            x1: x + w + 3.0,
            y1: y + 4.0,
        };
        c.fill_rect(plate, Paint::solid(Rgb(255, 255, 255)).with_alpha(0.85))?;
        c.text(
            &rp.label,
            (x, y),
            LEGEND_SIZE,
            HAlign::Left,
            VAlign::Baseline,
            TEXT,
            false,
        )?;
    }
    draw_frame(c, &a, &spec)?;
    if lw > 0.0 {
        draw_legend(c, (r.x1 + 16.0, r.y0), &legend)?;
    }
    Ok(())
}
