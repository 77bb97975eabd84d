//! Grouped bar charts.

use plotters::prelude::DrawingBackend;

use crate::ReportError;
use crate::axes::{
    self, AxesSpec, LegendEntry, Swatch, XKind, draw_frame, draw_grid, draw_legend, legend_size,
    palette,
};
use crate::canvas::{Canvas, Paint, Rect};
use crate::figure::{BarChart, Scale};
use crate::ticks::{axis_label, extent, to_plot};

pub(crate) fn draw<DB: DrawingBackend>(
    c: &Canvas<DB>,
    figure: &str,
    chart: &BarChart,
    area: Rect,
) -> Result<(), ReportError> {
    let invalid = |message: String| ReportError::InvalidFigure {
        figure: figure.to_string(),
        message,
    };
    if chart.categories.is_empty() || chart.groups.is_empty() {
        return Err(ReportError::Empty {
            figure: figure.to_string(),
            panel: None,
        });
    }
    for g in &chart.groups {
        if g.values.len() != chart.categories.len() {
            return Err(invalid(format!(
                "bar group {:?} has {} values for {} categories",
                g.name,
                g.values.len(),
                chart.categories.len()
            )));
        }
    }
    let scale = chart.y_scale;
    let values = chart
        .groups
        .iter()
        .flat_map(|g| g.values.iter().copied())
        .filter_map(|v| to_plot(scale, v));
    let y_extent = extent(values).ok_or(ReportError::Empty {
        figure: figure.to_string(),
        panel: None,
    })?;
    let negative = chart
        .groups
        .iter()
        .flat_map(|g| g.values.iter())
        .any(|v| v.is_finite() && *v < 0.0);
    let y_label = axis_label(&chart.y_label, scale, negative);
    let colors: Vec<Paint> = chart
        .groups
        .iter()
        .enumerate()
        .map(|(i, g)| Paint::solid(g.color.unwrap_or_else(|| palette(i))))
        .collect();
    let legend: Vec<LegendEntry> = chart
        .groups
        .iter()
        .zip(&colors)
        .filter(|(g, _)| !g.name.is_empty())
        .map(|(g, &paint)| LegendEntry {
            label: g.name.clone(),
            swatch: Swatch::Patch { paint },
        })
        .collect();
    let (lw, _) = legend_size(c, &legend)?;
    let spec = AxesSpec {
        title: None,
        x_label: &chart.x_label,
        y_label: &y_label,
        x: XKind::Categories(&chart.categories),
        y_scale: scale,
        y_extent,
        y_pad: 0.06,
        y_include_zero: scale == Scale::Linear,
        right_reserve: if lw > 0.0 { lw + 10.0 } else { 0.0 },
        top_reserve: 0.0,
        min_left_inset: 0.0,
    };
    let a = axes::layout(c, area, &spec)?;
    let r = a.rect;
    // Only horizontal grid lines for bars.
    draw_grid(c, &a)?;
    let n_groups = chart.groups.len() as f64;
    let base = match scale {
        Scale::Linear => a.map_y(0.0).unwrap_or(r.y1),
        Scale::Log => r.y1,
    };
    for (ci, _) in chart.categories.iter().enumerate() {
        let (cx, slot) = a.slot(ci);
        let cluster = slot * 0.8;
        let bar_w = cluster / n_groups;
        for (gi, g) in chart.groups.iter().enumerate() {
            let v = g.values[ci];
            let Some(y) = a.map_y(v) else { continue };
            let x0 = cx - cluster / 2.0 + gi as f64 * bar_w;
            let gap = if bar_w > 6.0 { 1.0 } else { 0.0 };
            let (top, bottom) = if y < base { (y, base) } else { (base, y) };
            let bar = Rect {
                x0: x0 + gap / 2.0,
                y0: top.clamp(r.y0, r.y1),
                x1: x0 + bar_w - gap / 2.0,
                y1: bottom.clamp(r.y0, r.y1),
            };
            c.fill_rect(bar, colors[gi])?;
        }
    }
    if scale == Scale::Linear && base > r.y0 && base < r.y1 {
        c.polyline(&[(r.x0, base), (r.x1, base)], crate::canvas::BLACK_P, 1.0)?;
    }
    draw_frame(c, &a, &spec)?;
    if lw > 0.0 {
        draw_legend(c, (r.x1 + 16.0, r.y0), &legend)?;
    }
    Ok(())
}
