//! Tables (Markdown, HTML, CSV) and number formatting.

use serde::{Deserialize, Serialize};

use crate::ReportError;
use crate::ticks::superscript;

/// Column alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Align {
    /// Left-aligned (the default; text).
    #[default]
    Left,
    /// Centred.
    Center,
    /// Right-aligned (numbers).
    Right,
}

/// A table of strings with a header row and per-column alignment.
///
/// ```
/// use alignlab_report::{Align, Table};
/// let mut t = Table::new(["state", "error (″)"]).with_align(&[Align::Left, Align::Right]);
/// t.push_row(["φy", "25.45"]).unwrap();
/// assert_eq!(t.to_markdown(), "| state | error (″) |\n| :---- | --------: |\n| φy    |     25.45 |\n");
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Table {
    header: Vec<String>,
    align: Vec<Align>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the given header; every column left-aligned.
    pub fn new<I, S>(header: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let header: Vec<String> = header.into_iter().map(Into::into).collect();
        let align = vec![Align::Left; header.len()];
        Self {
            header,
            align,
            rows: Vec::new(),
        }
    }

    /// Sets the alignment of the first `align.len()` columns (extra entries are ignored).
    pub fn with_align(mut self, align: &[Align]) -> Self {
        for (slot, a) in self.align.iter_mut().zip(align) {
            *slot = *a;
        }
        self
    }

    /// Sets the alignment of column `col` (ignored if out of range).
    pub fn set_align(&mut self, col: usize, align: Align) {
        if let Some(slot) = self.align.get_mut(col) {
            *slot = align;
        }
    }

    /// Appends a row; it must have one cell per header column.
    pub fn push_row<I, S>(&mut self, cells: I) -> Result<(), ReportError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let row: Vec<String> = cells.into_iter().map(Into::into).collect();
        if row.len() != self.header.len() {
            return Err(ReportError::RowLength {
                row: self.rows.len(),
                expected: self.header.len(),
                found: row.len(),
            });
        }
        self.rows.push(row);
        Ok(())
    }

    /// Builder form of [`Table::push_row`].
    pub fn with_row<I, S>(mut self, cells: I) -> Result<Self, ReportError>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.push_row(cells)?;
        Ok(self)
    }

    /// The header cells.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// The body rows.
    pub fn rows(&self) -> &[Vec<String>] {
        &self.rows
    }

    /// Column alignments.
    pub fn alignments(&self) -> &[Align] {
        &self.align
    }

    /// GitHub-flavoured Markdown, with columns padded so the source reads as a table too.
    /// Pipes in cells are escaped, newlines become spaces.
    pub fn to_markdown(&self) -> String {
        let clean = |s: &str| s.replace('|', "\\|").replace(['\n', '\r'], " ");
        let header: Vec<String> = self.header.iter().map(|s| clean(s)).collect();
        let rows: Vec<Vec<String>> = self
            .rows
            .iter()
            .map(|r| r.iter().map(|s| clean(s)).collect())
            .collect();
        let len = |s: &str| s.chars().count();
        let widths: Vec<usize> = (0..header.len())
            .map(|c| {
                rows.iter()
                    .map(|r| len(&r[c]))
                    .chain([len(&header[c]), 3])
                    .max()
                    .unwrap_or(3)
            })
            .collect();
        let pad = |s: &str, w: usize, a: Align| {
            let fill = w.saturating_sub(len(s));
            match a {
                Align::Left => format!("{s}{}", " ".repeat(fill)),
                Align::Right => format!("{}{s}", " ".repeat(fill)),
                Align::Center => {
                    let l = fill / 2;
                    format!("{}{s}{}", " ".repeat(l), " ".repeat(fill - l))
                }
            }
        };
        let line = |cells: &[String]| {
            let body: Vec<String> = cells
                .iter()
                .enumerate()
                .map(|(c, s)| pad(s, widths[c], self.align[c]))
                .collect();
            format!("| {} |\n", body.join(" | "))
        };
        let mut out = line(&header);
        let seps: Vec<String> = widths
            .iter()
            .zip(&self.align)
            .map(|(&w, a)| match a {
                Align::Left => format!(":{}", "-".repeat(w - 1)),
                Align::Right => format!("{}:", "-".repeat(w - 1)),
                Align::Center => format!(":{}:", "-".repeat(w - 2)),
            })
            .collect();
        out.push_str(&format!("| {} |\n", seps.join(" | ")));
        for r in &rows {
            out.push_str(&line(r));
        }
        out
    }

    /// An HTML `<table>` (cells escaped).
    pub fn to_html(&self) -> String {
        let style = |a: Align| match a {
            Align::Left => "",
            Align::Center => " class=\"c\"",
            Align::Right => " class=\"r\"",
        };
        let mut out = String::from("<table>\n<thead><tr>");
        for (h, &a) in self.header.iter().zip(&self.align) {
            out.push_str(&format!("<th{}>{}</th>", style(a), escape_html(h)));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            out.push_str("<tr>");
            for (cell, &a) in r.iter().zip(&self.align) {
                out.push_str(&format!("<td{}>{}</td>", style(a), escape_html(cell)));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n");
        out
    }

    /// RFC 4180 CSV (cells with commas, quotes or newlines are quoted), `\n` line ends.
    pub fn to_csv(&self) -> String {
        let cell = |s: &str| {
            if s.contains([',', '"', '\n', '\r']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = String::new();
        for r in std::iter::once(&self.header).chain(&self.rows) {
            let cells: Vec<String> = r.iter().map(|s| cell(s)).collect();
            out.push_str(&cells.join(","));
            out.push('\n');
        }
        out
    }
}

/// Escapes `& < > " '` for HTML text and attribute values.
pub fn escape_html(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

fn non_finite(x: f64) -> Option<String> {
    if x.is_nan() {
        Some("NaN".into())
    } else if x == f64::INFINITY {
        Some("∞".into())
    } else if x == f64::NEG_INFINITY {
        Some("−∞".into())
    } else {
        None
    }
}

/// Mantissa string and decimal exponent of `x` rounded to `sig` significant digits.
fn sci_parts(x: f64, sig: usize) -> (String, i32) {
    let s = format!("{:.*e}", sig.max(1) - 1, x);
    let (m, e) = s.split_once('e').unwrap_or((&s, "0"));
    (m.to_string(), e.parse().unwrap_or(0))
}

fn fixed_or_sci(x: f64, sig: usize, pretty: bool) -> String {
    if let Some(s) = non_finite(x) {
        return s;
    }
    if x == 0.0 {
        return "0".into();
    }
    let sig = sig.max(1);
    let (mantissa, e) = sci_parts(x, sig);
    let s = if (-3..6).contains(&e) {
        let decimals = (sig as i32 - 1 - e).max(0) as usize;
        format!("{:.*}", decimals, x)
    } else if pretty {
        format!("{mantissa}×10{}", superscript(e))
    } else {
        format!("{mantissa}e{e}")
    };
    if pretty { s.replace('-', "−") } else { s }
}

/// `x` to `sig` significant digits: fixed notation for 10⁻³ ≤ |x| < 10⁶, otherwise
/// scientific `1.23e-9`. ASCII only (suits CSV and JSON consumers).
///
/// ```
/// use alignlab_report::format_sig;
/// assert_eq!(format_sig(25.454_8, 4), "25.45");
/// assert_eq!(format_sig(1.8e-8, 2), "1.8e-8");
/// assert_eq!(format_sig(9.999_6, 4), "10.00");
/// ```
pub fn format_sig(x: f64, sig: usize) -> String {
    fixed_or_sci(x, sig, false)
}

/// Like [`format_sig`] but typeset for reading: `1.23×10⁻⁹` and a true minus sign.
///
/// ```
/// use alignlab_report::format_pretty;
/// assert_eq!(format_pretty(-2.9e-13, 2), "−2.9×10⁻¹³");
/// assert_eq!(format_pretty(13.38, 4), "13.38");
/// ```
pub fn format_pretty(x: f64, sig: usize) -> String {
    fixed_or_sci(x, sig, true)
}

/// Like [`format_pretty`] but without trailing zeros after the decimal point: at most
/// `sig` significant digits, e.g. `0.0016` rather than `0.001600`.
///
/// ```
/// use alignlab_report::format_compact;
/// assert_eq!(format_compact(360.0, 4), "360");
/// assert_eq!(format_compact(0.001_6, 4), "0.0016");
/// assert_eq!(format_compact(1.50e-9, 3), "1.5×10⁻⁹");
/// ```
pub fn format_compact(x: f64, sig: usize) -> String {
    let s = format_pretty(x, sig);
    let (mantissa, rest) = match s.find('×') {
        Some(i) => s.split_at(i),
        None => (s.as_str(), ""),
    };
    if mantissa.contains('.') {
        let m = mantissa.trim_end_matches('0').trim_end_matches('.');
        format!("{m}{rest}")
    } else {
        s
    }
}

/// `x` in scientific notation with `sig` significant digits, e.g. `1.80e-8`.
pub fn format_sci(x: f64, sig: usize) -> String {
    if let Some(s) = non_finite(x) {
        return s;
    }
    let (m, e) = sci_parts(x, sig);
    format!("{m}e{e}")
}

/// Relative difference of `value` from `reference` in per cent with `decimals` decimals
/// and an explicit sign, e.g. `+1.2 %` or `−0.3 %`; `n/a` when the reference is zero or
/// either number is not finite.
///
/// ```
/// use alignlab_report::format_rel_diff;
/// assert_eq!(format_rel_diff(101.2, 100.0, 1), "+1.2 %");
/// assert_eq!(format_rel_diff(5.0, 0.0, 1), "n/a");
/// ```
pub fn format_rel_diff(value: f64, reference: f64, decimals: usize) -> String {
    if !(value.is_finite() && reference.is_finite()) || reference == 0.0 {
        return "n/a".into();
    }
    let pct = 100.0 * (value - reference) / reference.abs();
    let s = format!("{:.*}", decimals, pct.abs());
    // A difference that rounds to zero carries no sign.
    if s.chars().all(|c| c == '0' || c == '.') {
        format!("{s} %")
    } else if pct > 0.0 {
        format!("+{s} %")
    } else {
        format!("−{s} %")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_alignment_and_escaping() {
        let mut t = Table::new(["param", "σ", "note"]).with_align(&[
            Align::Left,
            Align::Right,
            Align::Center,
        ]);
        t.push_row(["kg0x", "13.38", "a|b"]).unwrap();
        t.push_row(["Δox", "2.9e-13", ""]).unwrap();
        let md = t.to_markdown();
        let expected = "\
| param |       σ | note |
| :---- | ------: | :--: |
| kg0x  |   13.38 | a\\|b |
| Δox   | 2.9e-13 |      |
";
        assert_eq!(md, expected);
    }

    #[test]
    fn wrong_row_length_is_an_error() {
        let mut t = Table::new(["a", "b"]);
        let err = t.push_row(["only one"]).unwrap_err();
        assert!(matches!(
            err,
            ReportError::RowLength {
                row: 0,
                expected: 2,
                found: 1
            }
        ));
        assert!(t.rows().is_empty());
    }

    #[test]
    fn csv_quotes_when_needed() {
        let t = Table::new(["a", "b"])
            .with_row(["1,5", "say \"hi\""])
            .unwrap();
        assert_eq!(t.to_csv(), "a,b\n\"1,5\",\"say \"\"hi\"\"\"\n");
    }

    #[test]
    fn html_escapes_cells() {
        let t = Table::new(["<x>"])
            .with_align(&[Align::Right])
            .with_row(["a & b"])
            .unwrap();
        let h = t.to_html();
        assert!(h.contains("<th class=\"r\">&lt;x&gt;</th>"));
        assert!(h.contains("<td class=\"r\">a &amp; b</td>"));
    }

    #[test]
    fn significant_digits() {
        assert_eq!(format_sig(0.245_2, 4), "0.2452");
        assert_eq!(format_sig(360.0, 3), "360");
        assert_eq!(format_sig(-1.234_5e-9, 3), "-1.23e-9");
        assert_eq!(format_sig(7.292_115e-5, 4), "7.292e-5");
        assert_eq!(format_sig(123_456_789.0, 3), "1.23e8");
        assert_eq!(format_sig(f64::NAN, 3), "NaN");
        assert_eq!(format_sig(0.0, 3), "0");
        assert_eq!(format_sci(1.8e-8, 3), "1.80e-8");
        assert_eq!(format_pretty(1.8e-8, 2), "1.8×10⁻⁸");
    }

    #[test]
    fn relative_differences() {
        assert_eq!(format_rel_diff(98.8, 100.0, 1), "−1.2 %");
        assert_eq!(format_rel_diff(100.001, 100.0, 1), "0.0 %");
        assert_eq!(format_rel_diff(-110.0, -100.0, 0), "−10 %");
        assert_eq!(format_rel_diff(f64::NAN, 1.0, 1), "n/a");
    }
}
