//! The crate's single error type.

use std::path::PathBuf;

/// Everything that can go wrong while building a table or rendering a figure.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// Reading or writing a file failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        /// The file or directory involved.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The plotting backend failed while drawing or encoding a figure.
    #[error("could not draw figure {figure:?}: {message}")]
    Plot {
        /// Title of the figure being drawn.
        figure: String,
        /// What the backend reported.
        message: String,
    },
    /// A figure (or one of its panels) has no finite data to draw.
    #[error("figure {figure:?} has no finite data to draw{}", panel_suffix(.panel))]
    Empty {
        /// Title of the figure.
        figure: String,
        /// Index of the empty panel in a grid of panels, if any.
        panel: Option<usize>,
    },
    /// The figure description is inconsistent (mismatched lengths, zero size, ...).
    #[error("figure {figure:?} is invalid: {message}")]
    InvalidFigure {
        /// Title of the figure.
        figure: String,
        /// What is wrong with it.
        message: String,
    },
    /// The file stem given to [`crate::render`] is not a plain file name.
    #[error(
        "invalid output file stem {stem:?}: it must be a non-empty file name without path separators"
    )]
    InvalidStem {
        /// The rejected stem.
        stem: String,
    },
    /// The embedded font could not be registered with the plotting library.
    #[error("could not register the embedded font: {message}")]
    Font {
        /// Why registration failed.
        message: String,
    },
    /// A table row does not have as many cells as the header has columns.
    #[error("table row {row} has {found} cells, but the header has {expected} columns")]
    RowLength {
        /// Index of the offending row (0-based, not counting the header).
        row: usize,
        /// Number of header columns.
        expected: usize,
        /// Number of cells in the row.
        found: usize,
    },
}

fn panel_suffix(panel: &Option<usize>) -> String {
    match panel {
        Some(p) => format!(" (panel {p})"),
        None => String::new(),
    }
}
