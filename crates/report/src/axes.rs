//! Layout and drawing of one set of Cartesian axes: plot rectangle, grid, frame, ticks,
//! tick labels and axis labels; plus the legend, shared by all figure kinds.

use plotters::prelude::DrawingBackend;

use crate::ReportError;
use crate::canvas::{Canvas, HAlign, Paint, Rect, TEXT, VAlign};
use crate::figure::{LineStyle, Rgb, Scale};
use crate::ticks::{Axis, build_axis};

pub(crate) const TITLE_SIZE: f64 = 19.0;
pub(crate) const LABEL_SIZE: f64 = 17.0;
pub(crate) const TICK_SIZE: f64 = 16.0;
pub(crate) const LEGEND_SIZE: f64 = 15.0;
pub(crate) const PANEL_TITLE_SIZE: f64 = 16.0;
pub(crate) const TICK_LEN: f64 = 5.0;
const MINOR_LEN: f64 = 3.0;
const FRAME: Paint = Paint::solid(Rgb(40, 40, 40));
pub(crate) const GRID: Paint = Paint::solid(Rgb(222, 222, 222));
const GRID_MINOR: Paint = Paint::solid(Rgb(240, 240, 240));

/// The palette (Tableau 10, reordered so the first colours contrast most).
pub(crate) const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(214, 39, 40),
    Rgb(44, 160, 44),
    Rgb(255, 127, 14),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
    Rgb(23, 190, 207),
];

/// Palette colour `i` (cycling).
pub(crate) fn palette(i: usize) -> Rgb {
    PALETTE[i % PALETTE.len()]
}

/// Height of the band holding the figure title.
pub(crate) fn title_band() -> f64 {
    Canvas::<plotters::backend::SVGBackend>::cap_height(TITLE_SIZE) + 26.0
}

/// Draws the figure title centred at the top; returns the rectangle below it.
pub(crate) fn draw_title<DB: DrawingBackend>(
    c: &Canvas<DB>,
    title: &str,
) -> Result<Rect, ReportError> {
    let b = c.bounds();
    // Shrink a title that would not fit the width (down to 11 px).
    let avail = b.w() - 24.0;
    let natural = c.text_width(title, TITLE_SIZE)?;
    let size = if natural > avail {
        (TITLE_SIZE * avail / natural).max(11.0)
    } else {
        TITLE_SIZE
    };
    c.text(
        title,
        (b.w() / 2.0, 14.0),
        size,
        HAlign::Center,
        VAlign::Top,
        TEXT,
        false,
    )?;
    Ok(Rect {
        x0: b.x0 + 10.0,
        y0: title_band(),
        x1: b.x1 - 12.0,
        y1: b.y1 - 8.0,
    })
}

/// What runs along the x axis.
#[derive(Debug, Clone)]
pub(crate) enum XKind<'a> {
    /// A numeric axis over the given plot-space extent.
    Numeric {
        scale: Scale,
        extent: (f64, f64),
        pad: f64,
    },
    /// Named categories, one slot each.
    Categories(&'a [String]),
}

/// Everything needed to lay out one set of axes.
#[derive(Debug, Clone)]
pub(crate) struct AxesSpec<'a> {
    pub title: Option<&'a str>,
    pub x_label: &'a str,
    pub y_label: &'a str,
    pub x: XKind<'a>,
    pub y_scale: Scale,
    pub y_extent: (f64, f64),
    pub y_pad: f64,
    pub y_include_zero: bool,
    /// Space kept free right of the plot (legend, colour bar).
    pub right_reserve: f64,
    /// Space kept free above the plot (notes).
    pub top_reserve: f64,
    /// Smallest distance from the outer left edge to the plot (aligns small multiples).
    pub min_left_inset: f64,
}

/// The laid-out axes.
#[derive(Debug, Clone)]
pub(crate) struct Axes {
    pub rect: Rect,
    /// Numeric x axis (`None` for categories).
    pub x: Option<Axis>,
    pub y: Axis,
    pub categories: Vec<String>,
    /// Category labels are drawn vertically.
    pub rotated: bool,
    outer: Rect,
    title_y: f64,
}

impl Axes {
    /// Pixel x of a plot-space x value.
    pub fn px(&self, t: f64) -> f64 {
        match &self.x {
            Some(a) => self.rect.x0 + a.frac(t) * self.rect.w(),
            None => self.rect.x0 + t * self.rect.w(),
        }
    }

    /// Pixel y of a plot-space y value.
    pub fn py(&self, t: f64) -> f64 {
        self.rect.y1 - self.y.frac(t) * self.rect.h()
    }

    /// Pixel position of a data point, `None` if it cannot be shown on these axes.
    pub fn map(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        let tx = self.x.as_ref()?.to_plot(x)?;
        let ty = self.y.to_plot(y)?;
        Some((self.px(tx), self.py(ty)))
    }

    /// Pixel y of a data y value (`None` if it cannot be shown).
    pub fn map_y(&self, y: f64) -> Option<f64> {
        self.y.to_plot(y).map(|t| self.py(t))
    }

    /// Centre of category slot `i`, and the slot width.
    pub fn slot(&self, i: usize) -> (f64, f64) {
        let n = self.categories.len().max(1) as f64;
        let w = self.rect.w() / n;
        (self.rect.x0 + (i as f64 + 0.5) * w, w)
    }
}

fn max_width<DB: DrawingBackend>(
    c: &Canvas<DB>,
    labels: impl IntoIterator<Item = impl AsRef<str>>,
    size: f64,
) -> Result<f64, ReportError> {
    let mut w: f64 = 0.0;
    for l in labels {
        w = w.max(c.text_width(l.as_ref(), size)?);
    }
    Ok(w)
}

fn y_ticks_for(h: f64) -> usize {
    ((h / 55.0).floor() as usize + 1).clamp(3, 9)
}

/// Lays out axes inside `outer`.
pub(crate) fn layout<DB: DrawingBackend>(
    c: &Canvas<DB>,
    outer: Rect,
    spec: &AxesSpec,
) -> Result<Axes, ReportError> {
    let cap_tick = Canvas::<DB>::cap_height(TICK_SIZE);
    let label_line = Canvas::<DB>::line_height(LABEL_SIZE) * 0.86;
    let mut top = outer.y0 + 8.0 + spec.top_reserve;
    let mut title_y = outer.y0;
    if spec.title.is_some() {
        title_y = outer.y0 + 2.0;
        top += Canvas::<DB>::cap_height(PANEL_TITLE_SIZE) + 12.0;
    }
    let x_label_band = if spec.x_label.is_empty() {
        0.0
    } else {
        label_line + 10.0
    };
    let numeric_bottom = TICK_LEN + 5.0 + cap_tick + 6.0 + x_label_band;
    let right = outer.x1 - spec.right_reserve - 14.0;
    let y_label_band = if spec.y_label.is_empty() {
        0.0
    } else {
        label_line + 12.0
    };

    // First pass: provisional y axis to size the left margin.
    let provisional_h = (outer.h() - (top - outer.y0) - numeric_bottom).max(40.0);
    let y_axis = |h: f64| {
        build_axis(
            spec.y_scale,
            spec.y_extent,
            spec.y_pad,
            y_ticks_for(h),
            spec.y_include_zero,
        )
    };
    let mut y = y_axis(provisional_h);
    let left_for = |y: &Axis| -> Result<f64, ReportError> {
        Ok(outer.x0
            + y_label_band
            + max_width(c, y.ticks.iter().map(|t| t.1.as_str()), TICK_SIZE)?
            + 5.0
            + TICK_LEN)
    };
    let mut left = left_for(&y)?.max(outer.x0 + spec.min_left_inset);
    let plot_w = (right - left).max(40.0);

    // Bottom band: depends on category label rotation.
    let (bottom_band, rotated) = match &spec.x {
        XKind::Numeric { .. } => (numeric_bottom, false),
        XKind::Categories(cats) => {
            let slot = plot_w / cats.len().max(1) as f64;
            let widest = max_width(c, cats.iter(), TICK_SIZE)?;
            if widest > slot - 6.0 {
                (TICK_LEN + 5.0 + widest + 8.0 + x_label_band, true)
            } else {
                (numeric_bottom, false)
            }
        }
    };
    let bottom = outer.y1 - bottom_band;
    let plot_h = (bottom - top).max(40.0);
    y = y_axis(plot_h);
    left = left.max(left_for(&y)?);
    if bottom - top < 40.0 {
        top = bottom - 40.0;
    }
    let rect = Rect {
        x0: left,
        y0: top,
        x1: right.max(left + 40.0),
        y1: bottom,
    };

    let (x, categories) = match &spec.x {
        XKind::Numeric { scale, extent, pad } => {
            let mut n = ((rect.w() / 55.0).floor() as usize + 1).clamp(3, 11);
            let mut axis = build_axis(*scale, *extent, *pad, n, false);
            while n > 2 {
                let widest = max_width(c, axis.ticks.iter().map(|t| t.1.as_str()), TICK_SIZE)?;
                let spacing = if axis.ticks.len() >= 2 {
                    (axis.frac(axis.ticks[1].0) - axis.frac(axis.ticks[0].0)) * rect.w()
                } else {
                    f64::INFINITY
                };
                if spacing >= widest + 16.0 {
                    break;
                }
                n -= 1;
                axis = build_axis(*scale, *extent, *pad, n, false);
            }
            (Some(axis), Vec::new())
        }
        XKind::Categories(cats) => (None, cats.to_vec()),
    };
    Ok(Axes {
        rect,
        x,
        y,
        categories,
        rotated,
        outer,
        title_y,
    })
}

/// Draws the grid (call before the data).
pub(crate) fn draw_grid<DB: DrawingBackend>(c: &Canvas<DB>, a: &Axes) -> Result<(), ReportError> {
    let r = a.rect;
    if a.y.scale == Scale::Log {
        for &m in &a.y.minor {
            let y = a.py(m);
            c.polyline(&[(r.x0, y), (r.x1, y)], GRID_MINOR, 1.0)?;
        }
    }
    for (t, _) in &a.y.ticks {
        let y = a.py(*t);
        c.polyline(&[(r.x0, y), (r.x1, y)], GRID, 1.0)?;
    }
    if let Some(x) = &a.x {
        if x.scale == Scale::Log {
            for &m in &x.minor {
                let px = a.px(m);
                c.polyline(&[(px, r.y0), (px, r.y1)], GRID_MINOR, 1.0)?;
            }
        }
        for (t, _) in &x.ticks {
            let px = a.px(*t);
            c.polyline(&[(px, r.y0), (px, r.y1)], GRID, 1.0)?;
        }
    }
    Ok(())
}

/// Draws the frame, ticks, tick labels, axis labels and panel title (call after the data).
pub(crate) fn draw_frame<DB: DrawingBackend>(
    c: &Canvas<DB>,
    a: &Axes,
    spec: &AxesSpec,
) -> Result<(), ReportError> {
    let r = a.rect;
    c.stroke_rect(r, FRAME, 1.0)?;
    // Y ticks.
    for &m in &a.y.minor {
        let y = a.py(m);
        c.polyline(&[(r.x0 - MINOR_LEN, y), (r.x0, y)], FRAME, 1.0)?;
    }
    for (t, label) in &a.y.ticks {
        let y = a.py(*t);
        c.polyline(&[(r.x0 - TICK_LEN, y), (r.x0, y)], FRAME, 1.0)?;
        c.text(
            label,
            (r.x0 - TICK_LEN - 4.0, y),
            TICK_SIZE,
            HAlign::Right,
            VAlign::Middle,
            TEXT,
            false,
        )?;
    }
    // X ticks.
    let tick_label_y = r.y1 + TICK_LEN + 5.0;
    let mut below = tick_label_y + Canvas::<DB>::cap_height(TICK_SIZE);
    match &a.x {
        Some(x) => {
            for &m in &x.minor {
                let px = a.px(m);
                c.polyline(&[(px, r.y1), (px, r.y1 + MINOR_LEN)], FRAME, 1.0)?;
            }
            for (t, label) in &x.ticks {
                let px = a.px(*t);
                c.polyline(&[(px, r.y1), (px, r.y1 + TICK_LEN)], FRAME, 1.0)?;
                c.text(
                    label,
                    (px, tick_label_y),
                    TICK_SIZE,
                    HAlign::Center,
                    VAlign::Top,
                    TEXT,
                    false,
                )?;
            }
        }
        None => {
            let mut widest: f64 = 0.0;
            for (i, label) in a.categories.iter().enumerate() {
                let (cx, _) = a.slot(i);
                c.polyline(&[(cx, r.y1), (cx, r.y1 + TICK_LEN)], FRAME, 1.0)?;
                if a.rotated {
                    c.text(
                        label,
                        (cx, tick_label_y - 1.0),
                        TICK_SIZE,
                        HAlign::Right,
                        VAlign::Middle,
                        TEXT,
                        true,
                    )?;
                    widest = widest.max(c.text_width(label, TICK_SIZE)?);
                } else {
                    c.text(
                        label,
                        (cx, tick_label_y),
                        TICK_SIZE,
                        HAlign::Center,
                        VAlign::Top,
                        TEXT,
                        false,
                    )?;
                }
            }
            if a.rotated {
                below = tick_label_y + widest;
            }
        }
    }
    // Axis labels.
    c.text(
        spec.x_label,
        ((r.x0 + r.x1) / 2.0, below + 8.0),
        LABEL_SIZE,
        HAlign::Center,
        VAlign::Top,
        TEXT,
        false,
    )?;
    // Fixed distance from the outer edge, so labels of stacked panels line up.
    let y_label_x = a.outer.x0 + 0.97 * Canvas::<DB>::line_height(LABEL_SIZE) * 0.86;
    c.text(
        spec.y_label,
        (y_label_x, (r.y0 + r.y1) / 2.0),
        LABEL_SIZE,
        HAlign::Center,
        VAlign::Baseline,
        TEXT,
        true,
    )?;
    if let Some(title) = spec.title {
        c.text(
            title,
            ((r.x0 + r.x1) / 2.0, a.title_y + 4.0),
            PANEL_TITLE_SIZE,
            HAlign::Center,
            VAlign::Top,
            TEXT,
            false,
        )?;
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Legend
// ---------------------------------------------------------------------------------------

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Marker {
    Circle,
    Diamond,
    Square,
}

/// What a legend entry shows left of its text.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Swatch {
    Line {
        paint: Paint,
        style: LineStyle,
        width: f64,
        marker: Option<Marker>,
    },
    /// Dash-dotted reference line.
    RefLine { paint: Paint },
    /// Filled patch.
    Patch { paint: Paint },
    /// Lone marker.
    Marker {
        paint: Paint,
        marker: Marker,
        size: f64,
    },
}

/// One legend entry.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LegendEntry {
    pub label: String,
    pub swatch: Swatch,
}

const SWATCH_W: f64 = 30.0;
const ROW_H: f64 = 21.0;

/// Size (w, h) of a vertical legend.
pub(crate) fn legend_size<DB: DrawingBackend>(
    c: &Canvas<DB>,
    entries: &[LegendEntry],
) -> Result<(f64, f64), ReportError> {
    if entries.is_empty() {
        return Ok((0.0, 0.0));
    }
    let (rows, cols, col_w) = legend_grid(c, entries)?;
    Ok((
        cols as f64 * col_w + (cols - 1) as f64 * LEGEND_COL_GAP,
        ROW_H * rows as f64,
    ))
}

const LEGEND_COL_GAP: f64 = 14.0;

/// Rows, columns and column width of a legend: entries flow into further columns when
/// one column would be taller than the figure allows.
fn legend_grid<DB: DrawingBackend>(
    c: &Canvas<DB>,
    entries: &[LegendEntry],
) -> Result<(usize, usize, f64), ReportError> {
    let w = max_width(c, entries.iter().map(|e| e.label.as_str()), LEGEND_SIZE)?;
    let max_rows = (((c.bounds().h() - title_band() - 60.0) / ROW_H).floor() as usize).max(1);
    let n = entries.len().max(1);
    let cols = n.div_ceil(max_rows);
    let rows = n.div_ceil(cols);
    Ok((rows, cols, SWATCH_W + 8.0 + w))
}

/// Dash pattern for a line style.
pub(crate) fn dash_pattern(style: LineStyle) -> &'static [f64] {
    match style {
        LineStyle::Solid => &[],
        LineStyle::Dashed => &[7.0, 4.0],
        LineStyle::Dotted => &[1.5, 3.0],
    }
}

/// Dash-dot pattern of reference lines.
pub(crate) const REF_PATTERN: &[f64] = &[9.0, 3.5, 2.0, 3.5];

/// Strokes a polyline in a given style.
pub(crate) fn stroke<DB: DrawingBackend>(
    c: &Canvas<DB>,
    pts: &[(f64, f64)],
    paint: Paint,
    width: f64,
    style: LineStyle,
) -> Result<(), ReportError> {
    match style {
        LineStyle::Solid => c.polyline(pts, paint, width),
        other => c.dashed(pts, paint, width, dash_pattern(other)),
    }
}

/// Draws a marker centred at `p`.
pub(crate) fn draw_marker<DB: DrawingBackend>(
    c: &Canvas<DB>,
    p: (f64, f64),
    marker: Marker,
    size: f64,
    paint: Paint,
) -> Result<(), ReportError> {
    match marker {
        Marker::Circle => c.circle(p, size, paint, true, 1.0),
        Marker::Square => c.fill_rect(
            Rect {
                x0: p.0 - size,
                y0: p.1 - size,
                x1: p.0 + size,
                y1: p.1 + size,
            },
            paint,
        ),
        Marker::Diamond => {
            let s = size * 1.35;
            let pts = [
                (p.0, p.1 - s),
                (p.0 + s, p.1),
                (p.0, p.1 + s),
                (p.0 - s, p.1),
            ];
            c.fill_polygon(&pts, paint)?;
            let mut outline = pts.to_vec();
            outline.push(pts[0]);
            c.polyline(&outline, Paint::solid(Rgb(30, 30, 30)), 1.0)
        }
    }
}

/// Draws a vertical legend with its top-left corner at `(x, y)`.
pub(crate) fn draw_legend<DB: DrawingBackend>(
    c: &Canvas<DB>,
    (x, y): (f64, f64),
    entries: &[LegendEntry],
) -> Result<(), ReportError> {
    if entries.is_empty() {
        return Ok(());
    }
    let (rows, _, col_w) = legend_grid(c, entries)?;
    for (i, e) in entries.iter().enumerate() {
        let (col, row) = (i / rows, i % rows);
        let cy = y + ROW_H * (row as f64 + 0.5);
        let sx0 = x + col as f64 * (col_w + LEGEND_COL_GAP);
        let sx1 = sx0 + SWATCH_W;
        match e.swatch {
            Swatch::Line {
                paint,
                style,
                width,
                marker,
            } => {
                stroke(c, &[(sx0, cy), (sx1, cy)], paint, width, style)?;
                if let Some(m) = marker {
                    draw_marker(c, ((sx0 + sx1) / 2.0, cy), m, 3.0, paint)?;
                }
            }
            Swatch::RefLine { paint } => {
                c.dashed(&[(sx0, cy), (sx1, cy)], paint, 1.2, &[7.0, 2.5, 2.0, 2.5])?;
            }
            Swatch::Patch { paint } => {
                c.fill_rect(
                    Rect {
                        x0: sx0,
                        y0: cy - 6.0,
                        x1: sx1,
                        y1: cy + 6.0,
                    },
                    paint,
                )?;
            }
            Swatch::Marker {
                paint,
                marker,
                size,
            } => {
                draw_marker(c, ((sx0 + sx1) / 2.0, cy), marker, size, paint)?;
            }
        }
        c.text(
            &e.label,
            (sx1 + 8.0, cy),
            LEGEND_SIZE,
            HAlign::Left,
            VAlign::Middle,
            TEXT,
            false,
        )?;
    }
    Ok(())
}
