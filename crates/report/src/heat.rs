//! Heat maps over a two-parameter grid, with a colour bar and the best cell marked.

use plotters::prelude::DrawingBackend;

use crate::ReportError;
use crate::axes::{self, AxesSpec, LABEL_SIZE, TICK_LEN, TICK_SIZE, XKind, draw_frame};
use crate::canvas::{BLACK_P, Canvas, HAlign, Paint, Rect, TEXT, VAlign, WHITE_P};
use crate::figure::{BestCell, HeatMap, Rgb, Scale};
use crate::table::format_compact;
use crate::ticks::{build_axis, extent, to_plot};

/// Viridis colour map anchors (matplotlib), at 0, 0.1, …, 1.
const VIRIDIS: [Rgb; 11] = [
    Rgb(68, 1, 84),
    Rgb(72, 35, 116),
    Rgb(64, 67, 135),
    Rgb(52, 94, 141),
    Rgb(41, 120, 142),
    Rgb(32, 144, 140),
    Rgb(34, 167, 132),
    Rgb(68, 190, 112),
    Rgb(121, 209, 81),
    Rgb(189, 222, 38),
    Rgb(253, 231, 36),
];
const MISSING: Paint = Paint::solid(Rgb(205, 205, 205));
const BAR_W: f64 = 18.0;

/// Viridis colour at `f` ∈ [0, 1] (clamped).
pub(crate) fn viridis(f: f64) -> Rgb {
    let f = if f.is_finite() {
        f.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = f * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let t = x - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let l = |p: u8, q: u8| (p as f64 + t * (q as f64 - p as f64)).round() as u8;
    Rgb(l(a.0, b.0), l(a.1, b.1), l(a.2, b.2))
}

/// Splits `"ω0 (°/s)"` into `("ω0", "°/s")`.
fn split_unit(label: &str) -> (&str, &str) {
    if let Some(open) = label.rfind(" (")
        && label.ends_with(')')
    {
        (&label[..open], &label[open + 2..label.len() - 1])
    } else {
        (label, "")
    }
}

fn with_unit(label: &str, v: f64) -> String {
    let (name, unit) = split_unit(label);
    let name = if name.is_empty() { "value" } else { name };
    if unit.is_empty() {
        format!("{name} = {}", format_compact(v, 4))
    } else {
        format!("{name} = {} {unit}", format_compact(v, 4))
    }
}

/// Cell edges around grid coordinates: midpoints, with the outer half cells mirrored.
fn edges(v: &[f64]) -> Vec<f64> {
    if v.len() == 1 {
        let d = if v[0] == 0.0 { 0.5 } else { 0.5 * v[0].abs() };
        return vec![v[0] - d, v[0] + d];
    }
    let mut e = Vec::with_capacity(v.len() + 1);
    e.push(v[0] - 0.5 * (v[1] - v[0]));
    for w in v.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    let n = v.len();
    e.push(v[n - 1] + 0.5 * (v[n - 1] - v[n - 2]));
    e
}

pub(crate) fn draw<DB: DrawingBackend>(
    c: &Canvas<DB>,
    figure: &str,
    map: &HeatMap,
    area: Rect,
) -> Result<(), ReportError> {
    let invalid = |message: String| ReportError::InvalidFigure {
        figure: figure.to_string(),
        message,
    };
    let empty = || ReportError::Empty {
        figure: figure.to_string(),
        panel: None,
    };
    if map.x.is_empty() || map.y.is_empty() {
        return Err(empty());
    }
    for (name, v) in [("x", &map.x), ("y", &map.y)] {
        if v.iter().any(|t| !t.is_finite()) || v.windows(2).any(|w| w[1] <= w[0]) {
            return Err(invalid(format!(
                "heat-map {name} coordinates must be finite and strictly increasing"
            )));
        }
    }
    if map.values.len() != map.y.len() || map.values.iter().any(|r| r.len() != map.x.len()) {
        return Err(invalid(format!(
            "heat-map values must be {} rows of {} values (one row per y)",
            map.y.len(),
            map.x.len()
        )));
    }
    let cs = map.color_scale;
    let own = extent(map.values.iter().flatten().filter_map(|&v| {
        if cs == Scale::Log && v <= 0.0 {
            None
        } else {
            to_plot(cs, v)
        }
    }))
    .ok_or_else(empty)?;
    let v_extent = match map.value_range {
        None => own,
        Some((lo, hi)) => {
            let shared = (to_plot(cs, lo), to_plot(cs, hi));
            match shared {
                (Some(a), Some(b)) if a < b => (a, b),
                _ => {
                    return Err(invalid(format!(
                        "heat-map value range ({lo}, {hi}) must be finite and increasing{}",
                        if cs == Scale::Log {
                            ", and positive on a log scale"
                        } else {
                            ""
                        }
                    )));
                }
            }
        }
    };

    // Best cell.
    let mut best: Option<(usize, usize, f64)> = None;
    if map.best != BestCell::None {
        for (j, row) in map.values.iter().enumerate() {
            for (i, &v) in row.iter().enumerate() {
                if !v.is_finite() {
                    continue;
                }
                let better = match (best, map.best) {
                    (None, _) => true,
                    (Some((_, _, b)), BestCell::Max) => v > b,
                    (Some((_, _, b)), _) => v < b,
                };
                if better {
                    best = Some((i, j, v));
                }
            }
        }
    }

    // Colour axis (sized with a provisional height).
    let bar_ticks = ((area.h() - 90.0) / 55.0).floor().clamp(3.0, 9.0) as usize;
    let mut caxis = build_axis(cs, v_extent, 0.0, bar_ticks, false);
    // A log colour bar over a few decades reads better with 1-2-5 ticks in plain numbers.
    if cs == Scale::Log {
        crate::ticks::one_two_five(&mut caxis, v_extent, bar_ticks);
    }
    let mut widest: f64 = 0.0;
    for (_, l) in &caxis.ticks {
        widest = widest.max(c.text_width(l, TICK_SIZE)?);
    }
    let label_line = Canvas::<DB>::line_height(LABEL_SIZE) * 0.86;
    let reserve = 16.0 + BAR_W + TICK_LEN + 4.0 + widest + 12.0 + label_line;

    let xe = edges(&map.x);
    let ye = edges(&map.y);
    let spec = AxesSpec {
        title: None,
        x_label: &map.x_label,
        y_label: &map.y_label,
        x: XKind::Numeric {
            scale: Scale::Linear,
            extent: (xe[0], xe[xe.len() - 1]),
            pad: 0.0,
        },
        y_scale: Scale::Linear,
        y_extent: (ye[0], ye[ye.len() - 1]),
        y_pad: 0.0,
        y_include_zero: false,
        right_reserve: reserve,
        top_reserve: if best.is_some() { 22.0 } else { 0.0 },
        min_left_inset: 0.0,
    };
    let a = axes::layout(c, area, &spec)?;
    let r = a.rect;
    let color_of = |v: f64| -> Paint {
        match caxis.to_plot(v) {
            Some(t) if !(cs == Scale::Log && v <= 0.0) => Paint::solid(viridis(caxis.frac(t))),
            _ => MISSING,
        }
    };
    let cell = |i: usize, j: usize| Rect {
        x0: a.px(xe[i]),
        x1: a.px(xe[i + 1]),
        y0: a.py(ye[j + 1]),
        y1: a.py(ye[j]),
    };
    for (j, row) in map.values.iter().enumerate() {
        for (i, &v) in row.iter().enumerate() {
            c.fill_rect(cell(i, j), color_of(v))?;
        }
    }
    if let Some((i, j, v)) = best {
        let cr = cell(i, j);
        let inset = Rect {
            x0: cr.x0 + 1.5,
            y0: cr.y0 + 1.5,
            x1: cr.x1 - 1.5,
            y1: cr.y1 - 1.5,
        };
        c.stroke_rect(inset, WHITE_P, 3.0)?;
        c.stroke_rect(inset, BLACK_P, 1.0)?;
        // Note above the plot.
        let ny = r.y0 - 14.0;
        let key = Rect {
            x0: r.x0,
            y0: ny - 6.0,
            x1: r.x0 + 12.0,
            y1: ny + 6.0,
        };
        c.fill_rect(key, color_of(v))?;
        c.stroke_rect(key, WHITE_P, 2.0)?;
        c.stroke_rect(key, BLACK_P, 1.0)?;
        let kind = if map.best == BestCell::Max {
            "maximum"
        } else {
            "minimum"
        };
        let note = format!(
            "{kind}: {}, {} → {}",
            with_unit(&map.x_label, map.x[i]),
            with_unit(&map.y_label, map.y[j]),
            format_compact(v, 4)
        );
        c.text(
            &note,
            (key.x1 + 8.0, ny),
            axes::LEGEND_SIZE,
            HAlign::Left,
            VAlign::Middle,
            TEXT,
            false,
        )?;
    }
    // Labelled points: a white-ringed dot with its label on a white backing, so it reads on
    // any colour of the map.
    for m in &map.marks {
        let inside = |v: &[f64], t: f64| {
            let (lo, hi) = (v[0], v[v.len() - 1]);
            t.is_finite() && t >= lo.min(hi) && t <= lo.max(hi)
        };
        if !(inside(&map.x, m.x) && inside(&map.y, m.y)) {
            continue;
        }
        let (px, py) = (a.px(m.x), a.py(m.y));
        c.circle((px, py), 5.0, WHITE_P, true, 1.0)?;
        c.circle((px, py), 3.0, BLACK_P, true, 1.0)?;
        let w = c.text_width(&m.label, axes::LEGEND_SIZE)?;
        let (lx, ly) = (px + 9.0, py);
        let back = Rect {
            x0: lx - 3.0,
            y0: ly - 8.0,
            x1: lx + w + 3.0,
            y1: ly + 8.0,
        };
        c.fill_rect(back, WHITE_P)?;
        c.text(
            &m.label,
            (lx, ly),
            axes::LEGEND_SIZE,
            HAlign::Left,
            VAlign::Middle,
            TEXT,
            false,
        )?;
    }
    draw_frame(c, &a, &spec)?;

    // Colour bar.
    let bx0 = r.x1 + 16.0;
    let bar = Rect {
        x0: bx0,
        y0: r.y0,
        x1: bx0 + BAR_W,
        y1: r.y1,
    };
    let steps = 128;
    for k in 0..steps {
        let f0 = k as f64 / steps as f64;
        let f1 = (k + 1) as f64 / steps as f64;
        let stripe = Rect {
            x0: bar.x0,
            x1: bar.x1,
            y0: bar.y1 - f1 * bar.h(),
            y1: bar.y1 - f0 * bar.h(),
        };
        c.fill_rect(stripe, Paint::solid(viridis(0.5 * (f0 + f1))))?;
    }
    let frame = Paint::solid(Rgb(40, 40, 40));
    c.stroke_rect(bar, frame, 1.0)?;
    for (t, label) in &caxis.ticks {
        let y = bar.y1 - caxis.frac(*t) * bar.h();
        c.polyline(&[(bar.x1, y), (bar.x1 + TICK_LEN, y)], frame, 1.0)?;
        c.text(
            label,
            (bar.x1 + TICK_LEN + 4.0, y),
            TICK_SIZE,
            HAlign::Left,
            VAlign::Middle,
            TEXT,
            false,
        )?;
    }
    for &m in &caxis.minor {
        let y = bar.y1 - caxis.frac(m) * bar.h();
        c.polyline(&[(bar.x1, y), (bar.x1 + 3.0, y)], frame, 1.0)?;
    }
    let lx = bar.x1 + TICK_LEN + 4.0 + widest + 12.0 + label_line * 0.8;
    c.text(
        &map.value_label,
        (lx, (bar.y0 + bar.y1) / 2.0),
        LABEL_SIZE,
        HAlign::Center,
        VAlign::Baseline,
        TEXT,
        true,
    )?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_and_middle() {
        assert_eq!(viridis(0.0), Rgb(68, 1, 84));
        assert_eq!(viridis(1.0), Rgb(253, 231, 36));
        assert_eq!(viridis(0.5), Rgb(32, 144, 140));
        assert_eq!(viridis(f64::NAN), Rgb(68, 1, 84));
    }

    #[test]
    fn cell_edges_are_midpoints() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.0, 3.0]);
    }

    #[test]
    fn units_are_split_off() {
        assert_eq!(split_unit("ω0 (°/s)"), ("ω0", "°/s"));
        assert_eq!(with_unit("T (s)", 360.0), "T = 360 s");
    }
}
