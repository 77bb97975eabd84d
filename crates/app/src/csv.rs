//! `--csv DIR`: tidy (long-format) CSV files of every command's series, for one's own plots.
//!
//! One header row; `t_s` first where there is a time; one value per row, keyed by the
//! columns before it; values in the field's units (″, ppm, °/h), with the unit either in the
//! column name or, where one column holds several kinds of state, in a `unit` column. Empty
//! cells are values that do not exist (a state a scheme does not estimate). docs/data.md
//! describes every file.

use crate::load::BadInput;
use alignlab_model::State;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One CSV file being built.
#[derive(Debug, Clone)]
pub struct Csv {
    /// File name, e.g. `filter_history.csv`.
    pub name: String,
    cols: usize,
    text: String,
}

impl Csv {
    /// A file with this header.
    pub fn new(name: &str, header: &[&str]) -> Self {
        let mut text = header.join(",");
        text.push('\n');
        Self {
            name: name.to_owned(),
            cols: header.len(),
            text,
        }
    }

    /// Appends one row; panics in debug builds if the width differs from the header's.
    pub fn row(&mut self, cells: &[Cell<'_>]) {
        debug_assert_eq!(cells.len(), self.cols, "row width of {}", self.name);
        for (i, c) in cells.iter().enumerate() {
            if i > 0 {
                self.text.push(',');
            }
            match c {
                Cell::Text(s) => self.text.push_str(&field(s)),
                Cell::Num(v) if v.is_finite() => number(&mut self.text, *v),
                Cell::Num(_) | Cell::Empty => {}
                Cell::Int(n) => {
                    let _ = write!(self.text, "{n}");
                }
                Cell::Bool(b) => self.text.push_str(if *b { "true" } else { "false" }),
            }
        }
        self.text.push('\n');
    }

    /// The file's text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Number of data rows.
    #[cfg(test)]
    pub fn rows(&self) -> usize {
        self.text.lines().count() - 1
    }
}

/// One cell of a row.
#[derive(Debug, Clone, Copy)]
pub enum Cell<'a> {
    /// Text (quoted when needed).
    Text(&'a str),
    /// A number; empty when not finite.
    Num(f64),
    /// An integer.
    Int(usize),
    /// true / false.
    Bool(bool),
    /// Nothing.
    Empty,
}

impl Cell<'_> {
    /// A number or nothing.
    pub fn opt(v: Option<f64>) -> Self {
        v.map_or(Cell::Empty, Cell::Num)
    }
}

/// `v` exactly (shortest round-trip digits), positional for 1e-4 ≤ |v| < 1e15 and 0,
/// exponent notation otherwise.
pub fn number(out: &mut String, v: f64) {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) {
        let _ = write!(out, "{v}");
    } else {
        let _ = write!(out, "{v:e}");
    }
}

/// `profile` over [0, `duration_s`] as a profile table named `name`, in the format a
/// `[profile]` of `kind = "tabulated"` reads (`t_s, rate_deg_s` or `t_s, azimuth_deg`;
/// docs/data.md): flown with `csv = "NAME"` and `duration_s` = its last `t_s`.
pub fn profile_table(
    name: &str,
    profile: &alignlab_model::RotationProfile,
    duration_s: f64,
) -> Csv {
    let table = alignlab_scenario::profile_table::export_table(profile, duration_s);
    let mut c = Csv::new(name, &["t_s", table.column.name()]);
    for (t, v) in &table.rows {
        c.row(&[Cell::Num(*t), Cell::Num(*v)]);
    }
    c
}

/// A CSV field, quoted if it holds a comma, a quote or a line break.
pub fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// Factor from SI to the field unit of `state` (multiply an SI value by it).
pub fn to_field(state: State) -> f64 {
    1.0 / state.kind().display_unit().to_si()
}

/// The field unit of `state` as written in CSV files: `arcsec`, `ppm` or `deg/h`.
pub fn unit_name(state: State) -> &'static str {
    use alignlab_model::units::DisplayUnit;
    match state.kind().display_unit() {
        DisplayUnit::Arcsec => "arcsec",
        DisplayUnit::Ppm => "ppm",
        DisplayUnit::DegPerHour => "deg/h",
        DisplayUnit::Arcmin => "arcmin",
        DisplayUnit::Deg => "deg",
        DisplayUnit::DegPerSecond => "deg/s",
        DisplayUnit::One => "1",
    }
}

/// Write `files` into the staging folder `staging` of the folder `dir`; returns the paths
/// they will have in `dir`.
///
/// # Errors
/// A file that cannot be written.
pub fn write_into(staging: &Path, dir: &Path, files: &[Csv]) -> anyhow::Result<Vec<PathBuf>> {
    for f in files {
        let path = staging.join(&f.name);
        std::fs::write(&path, f.text())
            .map_err(|e| BadInput(format!("--csv: cannot write {}: {e}", path.display())))?;
    }
    Ok(files.iter().map(|f| dir.join(&f.name)).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_quote_and_leave_non_finite_empty() {
        let mut c = Csv::new("a.csv", &["t_s", "name", "value", "n", "ok"]);
        c.row(&[
            Cell::Num(0.5),
            Cell::Text("drop d_sx, d_ox"),
            Cell::Num(f64::NAN),
            Cell::Int(3),
            Cell::Bool(true),
        ]);
        c.row(&[
            Cell::Num(1.0),
            Cell::Text("say \"x\""),
            Cell::opt(Some(-2.5e-7)),
            Cell::Int(0),
            Cell::Bool(false),
        ]);
        assert_eq!(
            c.text(),
            "t_s,name,value,n,ok\n0.5,\"drop d_sx, d_ox\",,3,true\n1,\"say \"\"x\"\"\",-2.5e-7,0,false\n"
        );
        assert_eq!(c.rows(), 2);
    }

    #[test]
    fn field_units() {
        assert_eq!(unit_name(State::PhiY), "arcsec");
        assert_eq!(unit_name(State::KX), "ppm");
        assert_eq!(unit_name(State::Kg0Z), "deg/h");
        assert!((to_field(State::PhiY) - 206_264.806_247_096_36).abs() < 1e-6);
    }
}
