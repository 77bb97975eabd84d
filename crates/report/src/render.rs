//! Rendering entry points: PNG (supersampled bitmap) and SVG from one [`Figure`].

use std::path::{Path, PathBuf};

use plotters::backend::DrawingBackend;
use plotters::prelude::*;

use crate::ReportError;
use crate::axes::draw_title;
use crate::canvas::Canvas;
use crate::figure::{Figure, FigureKind};
use crate::font::ensure_font;

/// Bitmaps are drawn at this many device pixels per output pixel, then averaged down, so
/// lines and markers are anti-aliased.
const SUPERSAMPLE: u32 = 3;
/// SVG coordinates are written in units of 1/SVG_SCALE px (the viewBox maps them back),
/// because plotters rounds coordinates to integers: at 1 px resolution slanted lines
/// show visible steps.
const SVG_SCALE: u32 = 10;
/// Largest accepted width or height in pixels.
pub const MAX_SIDE: u32 = 8000;

fn validate(figure: &Figure) -> Result<(), ReportError> {
    let ok = |v: u32| (64..=MAX_SIDE).contains(&v);
    if !ok(figure.width) || !ok(figure.height) {
        return Err(ReportError::InvalidFigure {
            figure: figure.title.clone(),
            message: format!(
                "size {} × {} px is outside 64..={MAX_SIDE} px per side",
                figure.width, figure.height
            ),
        });
    }
    Ok(())
}

fn plot_err(figure: &Figure, e: impl std::fmt::Display) -> ReportError {
    ReportError::Plot {
        figure: figure.title.clone(),
        message: e.to_string(),
    }
}

fn draw_all<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    figure: &Figure,
    scale: f64,
    svg: bool,
) -> Result<(), ReportError> {
    area.fill(&WHITE).map_err(|e| plot_err(figure, e))?;
    let c = Canvas::new(
        area,
        scale,
        svg,
        &figure.title,
        (figure.width, figure.height),
    );
    let body = draw_title(&c, &figure.title)?;
    match &figure.kind {
        FigureKind::Line(chart) => crate::line::draw(&c, &figure.title, chart, body),
        FigureKind::Bar(chart) => crate::bar::draw(&c, &figure.title, chart, body),
        FigureKind::HeatMap(map) => crate::heat::draw(&c, &figure.title, map, body),
        FigureKind::Scatter(plot) => crate::scatter::draw(&c, &figure.title, plot, body),
    }
}

/// Renders the figure as an SVG document.
pub fn render_svg_string(figure: &Figure) -> Result<String, ReportError> {
    ensure_font()?;
    validate(figure)?;
    let mut out = String::new();
    let (w, h) = (figure.width * SVG_SCALE, figure.height * SVG_SCALE);
    {
        let root = SVGBackend::with_string(&mut out, (w, h)).into_drawing_area();
        draw_all(&root, figure, SVG_SCALE as f64, true)?;
        root.present().map_err(|e| plot_err(figure, e))?;
    }
    // Nominal size in pixels, fine-grained user coordinates.
    let from = format!("<svg width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\"");
    let to = format!(
        "<svg width=\"{}\" height=\"{}\" viewBox=\"0 0 {w} {h}\"",
        figure.width, figure.height
    );
    if !out.starts_with(&from) {
        return Err(plot_err(figure, "unexpected SVG header from the backend"));
    }
    Ok(out.replacen(&from, &to, 1))
}

/// Renders the figure into an RGB pixel buffer (`width × height × 3` bytes, row-major).
pub fn render_rgb(figure: &Figure) -> Result<Vec<u8>, ReportError> {
    ensure_font()?;
    validate(figure)?;
    let (w, h) = (figure.width as usize, figure.height as usize);
    let s = SUPERSAMPLE as usize;
    let mut big = vec![255u8; w * s * h * s * 3];
    {
        let root = BitMapBackend::with_buffer(
            &mut big,
            (figure.width * SUPERSAMPLE, figure.height * SUPERSAMPLE),
        )
        .into_drawing_area();
        draw_all(&root, figure, SUPERSAMPLE as f64, false)?;
        root.present().map_err(|e| plot_err(figure, e))?;
    }
    let mut small = vec![0u8; w * h * 3];
    let bw = w * s;
    for y in 0..h {
        for x in 0..w {
            for ch in 0..3 {
                let mut sum = 0u32;
                for dy in 0..s {
                    for dx in 0..s {
                        sum += big[((y * s + dy) * bw + x * s + dx) * 3 + ch] as u32;
                    }
                }
                let n = (s * s) as u32;
                small[(y * w + x) * 3 + ch] = ((sum + n / 2) / n) as u8;
            }
        }
    }
    Ok(small)
}

fn create_dir(dir: &Path) -> Result<(), ReportError> {
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })
}

/// Renders the figure as a PNG file at `path` (parent directories are created).
pub fn render_png(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    let pixels = render_rgb(figure)?;
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        create_dir(parent)?;
    }
    // Surface an unwritable path as an I/O error naming it (the encoder's own error
    // carries no path).
    std::fs::File::create(path).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut backend = BitMapBackend::new(path, (figure.width, figure.height));
    backend
        .blit_bitmap((0, 0), (figure.width, figure.height), &pixels)
        .map_err(|e| plot_err(figure, e))?;
    backend.present().map_err(|e| ReportError::Plot {
        figure: figure.title.clone(),
        message: format!("writing {}: {e}", path.display()),
    })
}

/// Renders the figure as an SVG file at `path` (parent directories are created).
pub fn render_svg(figure: &Figure, path: &Path) -> Result<(), ReportError> {
    let svg = render_svg_string(figure)?;
    crate::write_text(path, &svg)
}

/// Renders `figure` to `dir/stem.png` and `dir/stem.svg` (creating `dir`) and returns the
/// two paths, PNG first. Rendering is deterministic: the same figure gives byte-identical
/// files.
pub fn render(figure: &Figure, dir: &Path, stem: &str) -> Result<[PathBuf; 2], ReportError> {
    let bad = stem.is_empty()
        || stem == "."
        || stem == ".."
        || stem.contains(['/', '\\'])
        || stem.chars().any(char::is_control);
    if bad {
        return Err(ReportError::InvalidStem {
            stem: stem.to_string(),
        });
    }
    create_dir(dir)?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    render_png(figure, &png)?;
    render_svg(figure, &svg)?;
    Ok([png, svg])
}
