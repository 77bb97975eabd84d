//! A thin drawing layer over a plotters `DrawingArea`: logical-pixel coordinates (scaled
//! for supersampled bitmaps), text placement with consistent baselines on both backends,
//! clipping and dashing done here so every backend draws exactly the same geometry.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontDesc, FontFamily, FontStyle, FontTransform};

use crate::ReportError;
use crate::figure::Rgb;
use crate::font::FONT_FAMILY;

/// DejaVu Sans metrics, as fractions of the em.
const CAP_HEIGHT_EM: f64 = 0.729;
/// ab_glyph scales so that ascent − descent (1901 + 483 of 2048 units) equals the size.
const EM_PER_SIZE: f64 = 2048.0 / (1901.0 + 483.0);

/// Horizontal text alignment relative to the anchor (in the text's own direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum HAlign {
    Left,
    Center,
    Right,
}

/// Vertical text alignment relative to the anchor (in the text's own direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VAlign {
    /// Cap height at the anchor.
    Top,
    /// Middle of the capitals at the anchor.
    Middle,
    /// Baseline at the anchor.
    Baseline,
}

/// An RGBA colour with a float alpha.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Paint {
    pub rgb: Rgb,
    pub alpha: f64,
}

impl Paint {
    pub const fn solid(rgb: Rgb) -> Self {
        Self { rgb, alpha: 1.0 }
    }
    pub const fn with_alpha(self, alpha: f64) -> Self {
        Self {
            rgb: self.rgb,
            alpha,
        }
    }
    fn rgba(self) -> RGBAColor {
        RGBAColor(self.rgb.0, self.rgb.1, self.rgb.2, self.alpha)
    }
}

pub(crate) const BLACK_P: Paint = Paint::solid(Rgb(0, 0, 0));
pub(crate) const TEXT: Paint = Paint::solid(Rgb(25, 25, 25));
pub(crate) const WHITE_P: Paint = Paint::solid(Rgb(255, 255, 255));

/// An axis-aligned rectangle in logical pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Rect {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

impl Rect {
    pub fn w(&self) -> f64 {
        self.x1 - self.x0
    }
    pub fn h(&self) -> f64 {
        self.y1 - self.y0
    }
    pub fn contains(&self, (x, y): (f64, f64)) -> bool {
        x >= self.x0 - 1e-9 && x <= self.x1 + 1e-9 && y >= self.y0 - 1e-9 && y <= self.y1 + 1e-9
    }
}

/// Drawing surface in logical pixels.
pub(crate) struct Canvas<'a, DB: DrawingBackend> {
    area: &'a DrawingArea<DB, Shift>,
    /// Device pixels per logical pixel.
    scale: f64,
    /// The SVG backend places and sizes text differently from the bitmap one.
    svg: bool,
    figure: &'a str,
    width: f64,
    height: f64,
}

impl<'a, DB: DrawingBackend> Canvas<'a, DB> {
    pub fn new(
        area: &'a DrawingArea<DB, Shift>,
        scale: f64,
        svg: bool,
        figure: &'a str,
        (width, height): (u32, u32),
    ) -> Self {
        Self {
            area,
            scale,
            svg,
            figure,
            width: width as f64,
            height: height as f64,
        }
    }

    /// The whole canvas in logical pixels.
    pub fn bounds(&self) -> Rect {
        Rect {
            x0: 0.0,
            y0: 0.0,
            x1: self.width,
            y1: self.height,
        }
    }

    fn err(&self, e: impl std::fmt::Display) -> ReportError {
        ReportError::Plot {
            figure: self.figure.to_string(),
            message: e.to_string(),
        }
    }

    fn d(&self, v: f64) -> i32 {
        (v * self.scale).round() as i32
    }

    fn dp(&self, (x, y): (f64, f64)) -> (i32, i32) {
        (self.d(x), self.d(y))
    }

    fn stroke(&self, width: f64) -> u32 {
        ((width * self.scale).round() as u32).max(1)
    }

    fn font(&self, size: f64, vertical: bool) -> FontDesc<'static> {
        let f = FontDesc::new(
            FontFamily::Name(FONT_FAMILY),
            size * self.scale,
            FontStyle::Normal,
        );
        if vertical {
            f.transform(FontTransform::Rotate270)
        } else {
            f
        }
    }

    /// Width of `text` at font size `size` (logical pixels).
    pub fn text_width(&self, text: &str, size: f64) -> Result<f64, ReportError> {
        if text.is_empty() {
            return Ok(0.0);
        }
        let style = TextStyle::from(self.font(size, false));
        let (w, _) = self
            .area
            .estimate_text_size(text, &style)
            .map_err(|e| self.err(e))?;
        Ok(w as f64 / self.scale)
    }

    /// Height of capitals at font size `size`.
    pub fn cap_height(size: f64) -> f64 {
        CAP_HEIGHT_EM * EM_PER_SIZE * size
    }

    /// Line height (ascent + descent) at font size `size`.
    pub fn line_height(size: f64) -> f64 {
        size
    }

    /// Draws text anchored at `(x, y)`. Vertical text reads bottom to top; alignments are
    /// then in the text's own frame.
    #[allow(clippy::too_many_arguments)]
    pub fn text(
        &self,
        text: &str,
        (x, y): (f64, f64),
        size: f64,
        h: HAlign,
        v: VAlign,
        paint: Paint,
        vertical: bool,
    ) -> Result<(), ReportError> {
        if text.is_empty() {
            return Ok(());
        }
        let em = EM_PER_SIZE * size;
        // Distance from the anchor to the baseline along the text's "down" direction.
        let to_baseline = match v {
            VAlign::Top => CAP_HEIGHT_EM * em,
            VAlign::Middle => 0.5 * CAP_HEIGHT_EM * em,
            VAlign::Baseline => 0.0,
        };
        // Where each backend puts the baseline below a VPos::Top anchor.
        let (draw_size, backend_baseline) = if self.svg {
            // SVG: font-size = size / 1.24 and dy = 0.76 em. Choose the size so that the
            // em matches the bitmap's.
            let draw_size = em * 1.24;
            (draw_size, 0.76 * em)
        } else {
            // ab_glyph: baseline at half the size below the top.
            (size, 0.5 * size)
        };
        let shift = to_baseline - backend_baseline;
        let pos = if vertical {
            (x + shift, y)
        } else {
            (x, y + shift)
        };
        let hpos = match h {
            HAlign::Left => HPos::Left,
            HAlign::Center => HPos::Center,
            HAlign::Right => HPos::Right,
        };
        let style = TextStyle {
            font: self.font(draw_size, vertical),
            color: paint.rgba().to_backend_color(),
            pos: Pos::new(hpos, VPos::Top),
        };
        self.area
            .draw_text(text, &style, self.dp(pos))
            .map_err(|e| self.err(e))
    }

    /// Draws an open polyline.
    pub fn polyline(
        &self,
        pts: &[(f64, f64)],
        paint: Paint,
        width: f64,
    ) -> Result<(), ReportError> {
        let mut dev: Vec<(i32, i32)> = Vec::with_capacity(pts.len());
        for &p in pts {
            let q = self.dp(p);
            if dev.last() != Some(&q) {
                dev.push(q);
            }
        }
        if dev.len() < 2 {
            return Ok(());
        }
        let style = ShapeStyle {
            color: paint.rgba(),
            filled: false,
            stroke_width: self.stroke(width),
        };
        self.area
            .draw(&PathElement::new(dev, style))
            .map_err(|e| self.err(e))
    }

    /// Draws a polyline with a dash pattern `[on, off, on, off, ...]` (logical pixels).
    pub fn dashed(
        &self,
        pts: &[(f64, f64)],
        paint: Paint,
        width: f64,
        pattern: &[f64],
    ) -> Result<(), ReportError> {
        for piece in dash(pts, pattern) {
            self.polyline(&piece, paint, width)?;
        }
        Ok(())
    }

    /// Fills a rectangle.
    pub fn fill_rect(&self, r: Rect, paint: Paint) -> Result<(), ReportError> {
        let style = ShapeStyle {
            color: paint.rgba(),
            filled: true,
            stroke_width: 1,
        };
        let (x0, y0) = self.dp((r.x0, r.y0));
        let (x1, y1) = self.dp((r.x1, r.y1));
        if x1 <= x0 || y1 <= y0 {
            return Ok(());
        }
        // Both backends fill [x0, x1) × [y0, y1), so adjacent cells tile exactly.
        self.area
            .draw(&Rectangle::new([(x0, y0), (x1, y1)], style))
            .map_err(|e| self.err(e))
    }

    /// Strokes the outline of a rectangle.
    pub fn stroke_rect(&self, r: Rect, paint: Paint, width: f64) -> Result<(), ReportError> {
        let pts = [
            (r.x0, r.y0),
            (r.x1, r.y0),
            (r.x1, r.y1),
            (r.x0, r.y1),
            (r.x0, r.y0),
        ];
        self.polyline(&pts, paint, width)
    }

    /// Fills a polygon.
    pub fn fill_polygon(&self, pts: &[(f64, f64)], paint: Paint) -> Result<(), ReportError> {
        if pts.len() < 3 {
            return Ok(());
        }
        let dev: Vec<(i32, i32)> = pts.iter().map(|&p| self.dp(p)).collect();
        let style = ShapeStyle {
            color: paint.rgba(),
            filled: true,
            stroke_width: 1,
        };
        self.area
            .draw(&Polygon::new(dev, style))
            .map_err(|e| self.err(e))
    }

    /// Draws a circle (filled or outlined).
    pub fn circle(
        &self,
        c: (f64, f64),
        radius: f64,
        paint: Paint,
        filled: bool,
        width: f64,
    ) -> Result<(), ReportError> {
        let style = ShapeStyle {
            color: paint.rgba(),
            filled,
            stroke_width: self.stroke(width),
        };
        let r = ((radius * self.scale).round() as i32).max(1);
        self.area
            .draw(&Circle::new(self.dp(c), r, style))
            .map_err(|e| self.err(e))
    }
}

/// Splits a polyline into the "on" pieces of a dash pattern.
pub(crate) fn dash(pts: &[(f64, f64)], pattern: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut out = Vec::new();
    if pts.len() < 2 || pattern.is_empty() || pattern.iter().any(|p| p.is_nan() || *p <= 0.0) {
        if pts.len() >= 2 {
            out.push(pts.to_vec());
        }
        return out;
    }
    let mut idx = 0usize; // index into pattern
    let mut left = pattern[0]; // length left in the current pattern element
    let mut current: Vec<(f64, f64)> = vec![pts[0]];
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let seg = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
        let mut pos = 0.0;
        while seg - pos > left {
            pos += left;
            let t = pos / seg;
            let p = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            if idx.is_multiple_of(2) {
                current.push(p);
                out.push(std::mem::take(&mut current));
            } else {
                current = vec![p];
            }
            idx = (idx + 1) % pattern.len();
            left = pattern[idx];
        }
        left -= seg - pos;
        if idx.is_multiple_of(2) {
            current.push(b);
        }
    }
    if idx.is_multiple_of(2) && current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Clips a segment to a rectangle (Liang–Barsky).
fn clip_segment(a: (f64, f64), b: (f64, f64), r: &Rect) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let mut t0 = 0.0f64;
    let mut t1 = 1.0f64;
    for (p, q) in [
        (-dx, a.0 - r.x0),
        (dx, r.x1 - a.0),
        (-dy, a.1 - r.y0),
        (dy, r.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Clips a polyline to a rectangle; the result is one polyline per visible stretch.
pub(crate) fn clip_polyline(pts: &[(f64, f64)], r: &Rect) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    if pts.len() == 1 && r.contains(pts[0]) {
        return vec![pts.to_vec()];
    }
    for w in pts.windows(2) {
        match clip_segment(w[0], w[1], r) {
            Some((p, q)) => {
                if current.last() != Some(&p) {
                    if current.len() >= 2 {
                        out.push(std::mem::take(&mut current));
                    } else {
                        current.clear();
                    }
                    current.push(p);
                }
                current.push(q);
            }
            None => {
                if current.len() >= 2 {
                    out.push(std::mem::take(&mut current));
                } else {
                    current.clear();
                }
            }
        }
    }
    if current.len() >= 2 {
        out.push(current);
    }
    out
}

/// Clips a polygon to a rectangle (Sutherland–Hodgman).
pub(crate) fn clip_polygon(pts: &[(f64, f64)], r: &Rect) -> Vec<(f64, f64)> {
    type Edge = (
        fn(&(f64, f64), &Rect) -> bool,
        fn((f64, f64), (f64, f64), &Rect) -> (f64, f64),
    );
    fn lerp_x(a: (f64, f64), b: (f64, f64), x: f64) -> (f64, f64) {
        let t = (x - a.0) / (b.0 - a.0);
        (x, a.1 + t * (b.1 - a.1))
    }
    fn lerp_y(a: (f64, f64), b: (f64, f64), y: f64) -> (f64, f64) {
        let t = (y - a.1) / (b.1 - a.1);
        (a.0 + t * (b.0 - a.0), y)
    }
    let edges: [Edge; 4] = [
        (|p, r| p.0 >= r.x0, |a, b, r| lerp_x(a, b, r.x0)),
        (|p, r| p.0 <= r.x1, |a, b, r| lerp_x(a, b, r.x1)),
        (|p, r| p.1 >= r.y0, |a, b, r| lerp_y(a, b, r.y0)),
        (|p, r| p.1 <= r.y1, |a, b, r| lerp_y(a, b, r.y1)),
    ];
    let mut poly = pts.to_vec();
    for (inside, cross) in edges {
        if poly.is_empty() {
            break;
        }
        let input = std::mem::take(&mut poly);
        let mut prev = input[input.len() - 1];
        for &cur in &input {
            let (ci, pi) = (inside(&cur, r), inside(&prev, r));
            if ci {
                if !pi {
                    poly.push(cross(prev, cur, r));
                }
                poly.push(cur);
            } else if pi {
                poly.push(cross(prev, cur, r));
            }
            prev = cur;
        }
    }
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: Rect = Rect {
        x0: 0.0,
        y0: 0.0,
        x1: 10.0,
        y1: 10.0,
    };

    #[test]
    fn polyline_leaving_and_reentering_is_split() {
        let pts = [(1.0, 5.0), (5.0, 5.0), (5.0, 20.0), (8.0, 20.0), (8.0, 5.0)];
        let parts = clip_polyline(&pts, &R);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0], vec![(1.0, 5.0), (5.0, 5.0), (5.0, 10.0)]);
        assert_eq!(parts[1], vec![(8.0, 10.0), (8.0, 5.0)]);
    }

    #[test]
    fn polygon_is_clipped_to_the_rectangle() {
        let poly = [(-5.0, -5.0), (15.0, -5.0), (15.0, 15.0), (-5.0, 15.0)];
        let c = clip_polygon(&poly, &R);
        let area: f64 = c
            .iter()
            .zip(c.iter().cycle().skip(1))
            .map(|(a, b)| a.0 * b.1 - b.0 * a.1)
            .sum::<f64>()
            / 2.0;
        assert!((area.abs() - 100.0).abs() < 1e-9, "area {area}");
    }

    #[test]
    fn dashes_have_the_pattern_lengths() {
        let pieces = dash(&[(0.0, 0.0), (10.0, 0.0)], &[3.0, 2.0]);
        // on 0-3, off 3-5, on 5-8, off 8-10
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0], vec![(0.0, 0.0), (3.0, 0.0)]);
        assert_eq!(pieces[1], vec![(5.0, 0.0), (8.0, 0.0)]);
    }
}
