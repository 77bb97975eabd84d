//! The embedded DejaVu Sans font and its registration with plotters' ab_glyph support.
//!
//! No system font is looked up at run time: the TrueType file is compiled into the crate
//! (see `assets/DejaVuSans-LICENSE.txt` for its licence), so renders are identical on
//! every machine.

use std::sync::OnceLock;

use plotters::style::FontStyle;

use crate::ReportError;

/// The DejaVu Sans TrueType font, embedded at compile time.
pub static DEJAVU_SANS: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The family name under which the font is registered.
///
/// The bitmap backend looks the font up by this name; the SVG backend writes it verbatim
/// as the `font-family` attribute, so it is a CSS font list that falls back to any sans
/// font where DejaVu Sans is not installed.
pub const FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded font with plotters (once per process; later calls are free).
pub fn ensure_font() -> Result<(), ReportError> {
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, DEJAVU_SANS)
                .map_err(|_| "DejaVuSans.ttf is not a valid TrueType font".to_string())
        })
        .clone()
        .map_err(|message| ReportError::Font { message })
}
