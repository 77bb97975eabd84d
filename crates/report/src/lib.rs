//! Figures and tables for alignlab reports.
//!
//! This crate turns plain data — titles, labels and series of `(x, y)` points — into
//! figures (PNG and SVG), Markdown/HTML/CSV tables and a small self-contained HTML page.
//! It knows nothing about the model or the analyses, so those crates stay free of
//! plotting.
//!
//! Rendering is headless and deterministic: the DejaVu Sans font is embedded (no system
//! font lookup), bitmaps are drawn 2× supersampled and averaged down, and nothing depends
//! on the clock or the machine, so the same [`Figure`] always gives the same bytes.
//!
//! ```no_run
//! use alignlab_report::{Figure, LineChart, Panel, Series, render};
//! let pts: Vec<(f64, f64)> = (0..=360).map(|t| (t as f64, (t as f64 / 60.0).sin())).collect();
//! let fig = Figure::line(
//!     "Output ΔIx",
//!     LineChart::single(Panel::new("t (s)", "ΔIx (°/h)").with_series(Series::new("ΔIx", pts))),
//! );
//! let [png, svg] = render(&fig, std::path::Path::new("reports"), "fig_dix")?;
//! # Ok::<(), alignlab_report::ReportError>(())
//! ```

mod axes;
mod bar;
mod canvas;
mod error;
mod figure;
mod font;
mod heat;
mod html;
mod line;
mod markdown;
mod render;
mod scatter;
mod table;
mod ticks;

use std::path::Path;

pub use error::ReportError;
pub use figure::{
    BarChart, BarGroup, BestCell, DEFAULT_HEIGHT, DEFAULT_WIDTH, Envelope, EnvelopeStyle, Figure,
    FigureKind, Goal, HeatMap, HeatMark, LineChart, LineStyle, Panel, ReferenceLine,
    ReferencePoint, Rgb, Scale, ScatterPlot, ScatterSet, Series, SharedY, pareto_front,
};
pub use font::{DEJAVU_SANS, FONT_FAMILY};
pub use html::{Block, FigureRef, HtmlPage, Section};
pub use markdown::{TopLinks, html_link_target, markdown_to_html};
pub use render::{MAX_SIDE, render, render_png, render_rgb, render_svg, render_svg_string};
pub use table::{
    Align, MINUS_SIGN, Table, escape_html, format_compact, format_g, format_pretty,
    format_rel_diff, format_sci, format_sig, human_minus,
};

/// Writes `contents` to `path`, creating parent directories; errors name the path.
pub fn write_text(path: &Path, contents: &str) -> Result<(), ReportError> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|source| ReportError::Io {
            path: parent.to_path_buf(),
            source,
        })?;
    }
    std::fs::write(path, contents).map_err(|source| ReportError::Io {
        path: path.to_path_buf(),
        source,
    })
}
