//! Rotation tables in and out: the CSV tables a profile can be read from and the tables
//! every designed or selected profile is written as.
//!
//! # Profile tables
//! Two columns with their units in the header: `t_s` and one of `rate_deg_s`, `rate_rad_s`
//! (the commanded rate, linear between the rows: the model's tabulated profile), or
//! `azimuth_deg`, `azimuth_rad` (the platform azimuth, linear between the rows: a
//! piecewise-constant rate; the first row's azimuth is the zero of A). Times start at 0 and
//! increase strictly; blank lines and lines starting with `#` are skipped. The table ends
//! at its last row: nothing is extended past it.
//!
//! # PSINS `attrottt` rows
//! `k, ux, uy, uz, angle_deg (or angle_rad), t_rotate_s, t_before_s, t_after_s`, one row per
//! stage in the order flown (k increasing): rest for `t_before_s`, turn through the angle
//! about the axis U = (ux, uy, uz) at a constant rate in `t_rotate_s`, rest for `t_after_s`.
//! The axes are PSINS's body axes (x right, y forward, z up) and the angle is right-handed
//! about U, so a turn about +z by θ is a counter-clockwise one seen from above. The
//! platform's azimuth A of this workbench is clockwise from north (north towards east), so
//! ΔA = −θ for U = +z and ΔA = +θ for U = −z. A platform turned only about its azimuth axis
//! can fly rows about ±z only; any other axis is refused. PSINS smooths the angle of each
//! stage with a first-order filter of time constant 10·ts and cuts each time to whole
//! sampling intervals; here the stages are flown as stated (constant rates, exact times).
//!
//! PSINS also takes shorter rows, and so does this reader: six columns (no rests given)
//! mean rests of 10 s before and after every turn, seven columns (`t_before_s` given) a rest
//! after equal to the rest before — `attrottt`'s own defaults. A CSV header names the first
//! 6, 7 or 8 columns, and every row has that many fields.
//!
//! # gnss-ins-sim motion definitions
//! The motion-definition CSV of gnss-ins-sim: a header line, one line of initial states
//! `lat (deg), lon (deg), alt (m), vx, vy, vz (m/s, body), yaw, pitch, roll (deg)`, a
//! second header line, then one command per line: `command type, yaw, pitch, roll, vx, vy,
//! vz, command duration (s), GPS visibility`. Its frame is NED and its yaw is the ZYX Euler
//! angle about down, positive from north towards east, so a yaw rate is this workbench's
//! azimuth rate as it stands. Command type 1 gives the Euler-angle rates (°/s) and the body
//! velocity's rates for the command's duration: a stage at a constant yaw rate. A platform
//! on a stationary base levelled by its gimbals can fly only those rows with pitch, roll
//! and velocity rates of zero, from rest (initial velocity zero) and level (initial pitch
//! and roll zero), starting at yaw 0 (the azimuth's zero). Types 2-5 (attitudes to reach)
//! are flown by gnss-ins-sim's own manoeuvre limits (its `mode`), so the time history they
//! give is gnss-ins-sim's, not the file's: they are refused, with the advice to write type
//! 1 rates. The GPS visibility column plays no part in a stationary alignment; it must
//! still be a number. The file's initial latitude must be the analysis's.

use alignlab_model::units::{DEG, DEG_PER_S};
use alignlab_model::{RateSegment, RotationProfile};
use std::fmt::Write as _;

/// The second column of a profile table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableColumn {
    /// Commanded rate, °/s.
    RateDegS,
    /// Commanded rate, rad/s.
    RateRadS,
    /// Platform azimuth, °.
    AzimuthDeg,
    /// Platform azimuth, rad.
    AzimuthRad,
}

impl TableColumn {
    /// Every column a table may have, by its header name.
    pub const ALL: [Self; 4] = [
        Self::RateDegS,
        Self::RateRadS,
        Self::AzimuthDeg,
        Self::AzimuthRad,
    ];

    /// The header name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::RateDegS => "rate_deg_s",
            Self::RateRadS => "rate_rad_s",
            Self::AzimuthDeg => "azimuth_deg",
            Self::AzimuthRad => "azimuth_rad",
        }
    }

    fn to_si(self) -> f64 {
        match self {
            Self::RateDegS => DEG_PER_S,
            Self::AzimuthDeg => DEG,
            Self::RateRadS | Self::AzimuthRad => 1.0,
        }
    }

    /// Whether the column is a rate (otherwise an azimuth).
    #[must_use]
    pub fn is_rate(self) -> bool {
        matches!(self, Self::RateDegS | Self::RateRadS)
    }
}

/// A profile table as read: times and the column's values, in the units of the header.
#[derive(Clone, Debug, PartialEq)]
pub struct ProfileTable {
    /// What the second column holds.
    pub column: TableColumn,
    /// Times, s (first 0, strictly increasing).
    pub times_s: Vec<f64>,
    /// The values, in the column's unit.
    pub values: Vec<f64>,
}

impl ProfileTable {
    /// The last row's time: where the table ends, s.
    #[must_use]
    pub fn end_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }

    /// The profile the table describes (SI).
    ///
    /// # Errors
    /// The model's checks of the samples (one line).
    pub fn profile(&self) -> Result<RotationProfile, String> {
        let k = self.column.to_si();
        if self.column.is_rate() {
            RotationProfile::tabulated(
                self.times_s.clone(),
                self.values.iter().map(|v| v * k).collect(),
            )
            .map_err(|e| e.to_string())
        } else {
            azimuth_profile(&self.times_s, &self.values, k)
        }
    }
}

/// The profile whose azimuth is linear between (t, A) samples (`scale` to rad): a
/// piecewise-constant rate.
fn azimuth_profile(times: &[f64], az: &[f64], scale: f64) -> Result<RotationProfile, String> {
    let segments = times
        .windows(2)
        .zip(az.windows(2))
        .map(|(t, a)| RateSegment {
            duration_s: t[1] - t[0],
            rate: (a[1] - a[0]) * scale / (t[1] - t[0]),
        })
        .collect();
    RotationProfile::piecewise(segments).map_err(|e| e.to_string())
}

/// The data lines of a CSV text: (1-based line number, trimmed fields), without blank and
/// `#` lines.
fn data_lines(text: &str) -> impl Iterator<Item = (usize, Vec<&str>)> {
    text.lines().enumerate().filter_map(|(i, l)| {
        let l = l.trim();
        (!l.is_empty() && !l.starts_with('#'))
            .then(|| (i + 1, l.split(',').map(str::trim).collect()))
    })
}

/// A number of a CSV cell, finite, or a one-line error naming the line and the column.
fn cell(line: usize, column: &str, text: &str) -> Result<f64, String> {
    if text.is_empty() {
        return Err(format!("line {line}, column {column}: empty cell"));
    }
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!(
            "line {line}, column {column}: {v} is not a finite number"
        )),
        Err(_) => Err(format!(
            "line {line}, column {column}: {text:?} is not a number"
        )),
    }
}

/// Parse a profile table (see the module documentation).
///
/// # Errors
/// One line naming the line and the column: no header or an unknown column, a row of
/// another width, an empty or non-numeric or non-finite cell, a first time other than 0,
/// times that do not increase strictly, fewer than two rows.
pub fn parse_profile_csv(text: &str) -> Result<ProfileTable, String> {
    let names: Vec<&str> = TableColumn::ALL.iter().map(|c| c.name()).collect();
    let mut lines = data_lines(text);
    let Some((hline, header)) = lines.next() else {
        return Err(format!(
            "no header: expected `t_s, COLUMN` with COLUMN one of {}",
            names.join(", ")
        ));
    };
    if header.len() != 2 || header[0] != "t_s" {
        return Err(format!(
            "line {hline}: expected the header `t_s, COLUMN` (COLUMN one of {}), found {:?}",
            names.join(", "),
            header.join(",")
        ));
    }
    let column = TableColumn::ALL
        .into_iter()
        .find(|c| c.name() == header[1])
        .ok_or_else(|| {
            format!(
                "line {hline}, column 2: {:?} is not a profile column with its unit (one of {})",
                header[1],
                names.join(", ")
            )
        })?;
    let (mut times_s, mut values) = (Vec::new(), Vec::new());
    for (line, fields) in lines {
        if fields.len() != 2 {
            return Err(format!(
                "line {line}: {} fields, expected 2 (t_s, {})",
                fields.len(),
                column.name()
            ));
        }
        let t = cell(line, "t_s", fields[0])?;
        let v = cell(line, column.name(), fields[1])?;
        match times_s.last() {
            None if t != 0.0 => {
                return Err(format!(
                    "line {line}, column t_s: the first time must be 0 s (the start of the alignment), found {t}"
                ));
            }
            Some(&prev) if t <= prev => {
                return Err(format!(
                    "line {line}, column t_s: times must increase strictly, {t} s follows {prev} s"
                ));
            }
            _ => {}
        }
        times_s.push(t);
        values.push(v);
    }
    if times_s.len() < 2 {
        return Err(format!(
            "{} data rows: a profile table needs at least two",
            times_s.len()
        ));
    }
    Ok(ProfileTable {
        column,
        times_s,
        values,
    })
}

/// One stage of a PSINS `attrottt` table, as written (angle in rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AttrotttRow {
    /// The stage number k.
    pub k: i64,
    /// The rotation axis U (PSINS body axes, not necessarily unit).
    pub axis: [f64; 3],
    /// The angle turned about U, rad (right-handed).
    pub angle: f64,
    /// The time the turn takes, s (> 0).
    pub rotate_s: f64,
    /// Rest before the turn, s (≥ 0).
    pub before_s: f64,
    /// Rest after the turn, s (≥ 0).
    pub after_s: f64,
}

impl AttrotttRow {
    /// The azimuth change ΔA of the stage, rad (see the module documentation).
    #[must_use]
    pub fn azimuth_change(&self) -> f64 {
        -self.axis[2].signum() * self.angle
    }

    /// The stage's length, s.
    #[must_use]
    pub fn duration_s(&self) -> f64 {
        self.before_s + self.rotate_s + self.after_s
    }
}

/// The header of an `attrottt` table with the angle in degrees.
pub const ATTROTTT_HEADER: [&str; 8] = [
    "k",
    "ux",
    "uy",
    "uz",
    "angle_deg",
    "t_rotate_s",
    "t_before_s",
    "t_after_s",
];

/// The rests `attrottt` gives a row of six columns, before and after the turn, s.
pub const ATTROTTT_DEFAULT_REST_S: f64 = 10.0;

/// One stage from the 6, 7 or 8 numbers of an `attrottt` row (angle already in rad), with
/// `attrottt`'s defaults for the columns left out (see the module documentation). `None`
/// for another width.
#[must_use]
pub fn attrottt_row_from(v: &[f64]) -> Option<AttrotttRow> {
    let (before_s, after_s) = match *v {
        [_, _, _, _, _, _] => (ATTROTTT_DEFAULT_REST_S, ATTROTTT_DEFAULT_REST_S),
        [_, _, _, _, _, _, b] => (b, b),
        [_, _, _, _, _, _, b, a] => (b, a),
        _ => return None,
    };
    Some(AttrotttRow {
        k: v[0] as i64,
        axis: [v[1], v[2], v[3]],
        angle: v[4],
        rotate_s: v[5],
        before_s,
        after_s,
    })
}

/// Check one stage: an integer k above the previous one, an axis along ±z, times in range.
/// `at` names where the row is (`line 3`, `rows[2]`) for messages.
///
/// # Errors
/// One line naming `at` and the column.
pub fn check_attrottt_row(
    at: &str,
    row: &AttrotttRow,
    previous_k: Option<i64>,
) -> Result<(), String> {
    if let Some(p) = previous_k
        && row.k <= p
    {
        return Err(format!(
            "{at}, column k: stages must be numbered in increasing order, k = {} follows k = {p}",
            row.k
        ));
    }
    let [x, y, z] = row.axis;
    let norm = (x * x + y * y + z * z).sqrt();
    if norm == 0.0 {
        return Err(format!(
            "{at}, columns ux, uy, uz: the rotation axis is (0, 0, 0)"
        ));
    }
    if x.abs() > 1e-9 * norm || y.abs() > 1e-9 * norm {
        return Err(format!(
            "{at}, columns ux, uy, uz: a turn about ({x}, {y}, {z}) is not about the azimuth axis; \
             this platform turns only about its vertical (PSINS z, up), so only rows with \
             ux = uy = 0 can be flown"
        ));
    }
    if row.rotate_s <= 0.0 {
        return Err(format!(
            "{at}, column t_rotate_s: a turn takes a time > 0 s, found {}",
            row.rotate_s
        ));
    }
    for (name, v) in [("t_before_s", row.before_s), ("t_after_s", row.after_s)] {
        if v < 0.0 {
            return Err(format!("{at}, column {name}: a rest ≥ 0 s, found {v}"));
        }
    }
    Ok(())
}

/// Parse a PSINS `attrottt` table (see the module documentation): a header naming the
/// eight columns (`angle_deg` or `angle_rad`), then one row per stage.
///
/// # Errors
/// One line naming the line and the column: a missing or wrong header, a row of another
/// width, a bad cell, a k that is not an increasing integer, an axis other than ±z, a
/// non-positive turn time or a negative rest, no rows.
pub fn parse_attrottt_csv(text: &str) -> Result<Vec<AttrotttRow>, String> {
    let mut lines = data_lines(text);
    let want = ATTROTTT_HEADER.join(", ");
    let Some((hline, header)) = lines.next() else {
        return Err(format!("no header: expected `{want}`"));
    };
    let header: Vec<String> = header.iter().map(|h| h.to_ascii_lowercase()).collect();
    let angle_scale = match header.get(4).map(String::as_str) {
        Some("angle_deg") => DEG,
        Some("angle_rad") => 1.0,
        _ => {
            return Err(format!(
                "line {hline}: expected the header `{want}` (or angle_rad), found {:?}",
                header.join(",")
            ));
        }
    };
    let width = header.len();
    let names_ok = (6..=8).contains(&width)
        && header
            .iter()
            .zip(ATTROTTT_HEADER)
            .enumerate()
            .all(|(i, (h, w))| i == 4 || h == w);
    if !names_ok {
        return Err(format!(
            "line {hline}: expected the header `{want}` (or angle_rad; or its first 6 or 7 columns), found {:?}",
            header.join(",")
        ));
    }
    let mut rows = Vec::new();
    for (line, fields) in lines {
        if fields.len() != width {
            return Err(format!(
                "line {line}: {} fields, expected the {width} of the header",
                fields.len()
            ));
        }
        let mut v = Vec::with_capacity(width);
        for (i, f) in fields.iter().enumerate() {
            v.push(cell(line, &header[i], f)?);
        }
        let k = v[0];
        if k.fract() != 0.0 || k.abs() > 1e15 {
            return Err(format!(
                "line {line}, column k: the stage number must be an integer, found {k}"
            ));
        }
        v[4] *= angle_scale;
        let row = attrottt_row_from(&v).expect("6 to 8 columns");
        check_attrottt_row(
            &format!("line {line}"),
            &row,
            rows.last().map(|r: &AttrotttRow| r.k),
        )?;
        rows.push(row);
    }
    if rows.is_empty() {
        return Err("no stages: an attrottt table needs at least one row".into());
    }
    Ok(rows)
}

/// The piecewise-constant profile of `attrottt` stages (rests at rate 0, each turn at its
/// constant rate), and where it ends, s.
///
/// # Errors
/// The model's checks (one line).
pub fn attrottt_profile(rows: &[AttrotttRow]) -> Result<(RotationProfile, f64), String> {
    let mut segments = Vec::new();
    for r in rows {
        if r.before_s > 0.0 {
            segments.push(RateSegment {
                duration_s: r.before_s,
                rate: 0.0,
            });
        }
        segments.push(RateSegment {
            duration_s: r.rotate_s,
            rate: r.azimuth_change() / r.rotate_s,
        });
        if r.after_s > 0.0 {
            segments.push(RateSegment {
                duration_s: r.after_s,
                rate: 0.0,
            });
        }
    }
    let end = segments.iter().map(|s| s.duration_s).sum();
    let p = RotationProfile::piecewise(segments).map_err(|e| e.to_string())?;
    Ok((p, end))
}

/// A gnss-ins-sim motion definition read as a profile (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct MotionDefinition {
    /// The initial latitude of the file, °.
    pub latitude_deg: f64,
    /// The yaw-rate stages (duration, azimuth rate in rad/s).
    pub segments: Vec<RateSegment>,
}

impl MotionDefinition {
    /// The piecewise-constant profile of the stages, and where it ends, s.
    ///
    /// # Errors
    /// The model's checks (one line).
    pub fn profile(&self) -> Result<(RotationProfile, f64), String> {
        let end = self.segments.iter().map(|s| s.duration_s).sum();
        let p = RotationProfile::piecewise(self.segments.clone()).map_err(|e| e.to_string())?;
        Ok((p, end))
    }
}

/// Parse a gnss-ins-sim motion definition (see the module documentation).
///
/// # Errors
/// One line naming the line and the column: a missing line, a row of another width, a bad
/// cell, a moving or tilted start, a command type other than 1, a pitch, roll or velocity
/// rate, a duration that is not > 0, no commands.
pub fn parse_motion_definition(text: &str) -> Result<MotionDefinition, String> {
    const INITIAL: [&str; 9] = [
        "ini lat (deg)",
        "ini lon (deg)",
        "ini alt (m)",
        "ini vx_body (m/s)",
        "ini vy_body (m/s)",
        "ini vz_body (m/s)",
        "ini yaw (deg)",
        "ini pitch (deg)",
        "ini roll (deg)",
    ];
    const COMMAND: [&str; 9] = [
        "command type",
        "yaw (deg)",
        "pitch (deg)",
        "roll (deg)",
        "vx_body (m/s)",
        "vy_body (m/s)",
        "vz_body (m/s)",
        "command duration (s)",
        "GPS visibility",
    ];
    let mut lines = data_lines(text);
    let values = |line: usize, fields: &[&str], names: &[&str; 9]| -> Result<[f64; 9], String> {
        if fields.len() != 9 {
            return Err(format!(
                "line {line}: {} fields, expected the 9 of a gnss-ins-sim motion definition",
                fields.len()
            ));
        }
        let mut v = [0.0; 9];
        for (i, f) in fields.iter().enumerate() {
            v[i] = cell(line, names[i], f)?;
        }
        Ok(v)
    };
    match lines.next() {
        None => {
            return Err(
                "no initial-state header line: not a gnss-ins-sim motion definition".into(),
            );
        }
        Some((l, f)) if f.len() != 9 => {
            return Err(format!(
                "line {l}: {} fields in the initial-state header line, expected the 9 of a gnss-ins-sim motion definition",
                f.len()
            ));
        }
        Some(_) => {}
    }
    let (line, fields) = lines
        .next()
        .ok_or("no initial-state line: not a gnss-ins-sim motion definition")?;
    let ini = values(line, &fields, &INITIAL)?;
    for i in 3..6 {
        if ini[i] != 0.0 {
            return Err(format!(
                "line {line}, column {}: the base is stationary, so the initial velocity must be 0, found {}",
                INITIAL[i], ini[i]
            ));
        }
    }
    if ini[6] != 0.0 {
        return Err(format!(
            "line {line}, column {}: the azimuth starts at 0 (north), found {} (turn the commands to start from yaw 0)",
            INITIAL[6], ini[6]
        ));
    }
    for i in 7..9 {
        if ini[i] != 0.0 {
            return Err(format!(
                "line {line}, column {}: the gimballed platform is level, so it must be 0, found {}",
                INITIAL[i], ini[i]
            ));
        }
    }
    if ini[0].abs() > 90.0 {
        return Err(format!(
            "line {line}, column {}: a latitude within ±90°, found {}",
            INITIAL[0], ini[0]
        ));
    }
    let Some((cline, cfields)) = lines.next() else {
        return Err("no command header line: not a gnss-ins-sim motion definition".into());
    };
    if cfields.len() != 9 {
        return Err(format!(
            "line {cline}: {} fields in the command header line, expected 9",
            cfields.len()
        ));
    }
    let mut segments = Vec::new();
    for (line, fields) in lines {
        let v = values(line, &fields, &COMMAND)?;
        if v[0] != 1.0 {
            return Err(format!(
                "line {line}, column command type: type {} gives an attitude to reach, which gnss-ins-sim flies by its own manoeuvre limits; write the stage as type 1 (a yaw rate for a duration)",
                v[0]
            ));
        }
        for i in 2..7 {
            if v[i] != 0.0 {
                return Err(format!(
                    "line {line}, column {}: the platform turns about its azimuth only, on a stationary base, so this rate must be 0, found {}",
                    COMMAND[i], v[i]
                ));
            }
        }
        if v[7] <= 0.0 {
            return Err(format!(
                "line {line}, column {}: a duration > 0 s, found {}",
                COMMAND[7], v[7]
            ));
        }
        segments.push(RateSegment {
            duration_s: v[7],
            rate: v[1] * DEG_PER_S,
        });
    }
    if segments.is_empty() {
        return Err("no commands: a motion definition needs at least one command line".into());
    }
    Ok(MotionDefinition {
        latitude_deg: ini[0],
        segments,
    })
}

/// Where a profile's own definition ends, s: the last row of a table, the last segment of
/// a piecewise profile; `None` for a closed form defined at every time. Past it the model
/// holds the last rate; an analysis must not go there.
#[must_use]
pub fn defined_until(profile: &RotationProfile) -> Option<f64> {
    match profile {
        RotationProfile::Tabulated { times_s, .. } => times_s.last().copied(),
        RotationProfile::Piecewise { segments, .. } => {
            Some(segments.iter().map(|s| s.duration_s).sum())
        }
        _ => None,
    }
}

/// A profile written as a table: the column, the rows (t_s, value in the column's unit)
/// and whether the table is the profile exactly (linear interpolation of a linear rate or
/// azimuth) or a sampling of it.
#[derive(Clone, Debug, PartialEq)]
pub struct ExportTable {
    /// The second column.
    pub column: TableColumn,
    /// (t_s, value) rows, the last at the duration.
    pub rows: Vec<(f64, f64)>,
    /// Whether reading the table back gives the profile exactly (to round-off) over the
    /// duration; a sinusoid is sampled instead.
    pub exact: bool,
}

/// The most rows a sampled (sinusoidal) profile is written with.
pub const MAX_SAMPLED_ROWS: usize = 1_000_000;

/// `profile` over [0, `duration_s`] as a profile table: a rate table for constant, ramp and
/// tabulated profiles (their rows up to the duration and one at it), an azimuth table for
/// piecewise-constant ones, and for a sinusoid a rate table sampled at 1/512 of its period
/// (at most [`MAX_SAMPLED_ROWS`] rows; not exact, `exact` is false).
#[must_use]
pub fn export_table(profile: &RotationProfile, duration_s: f64) -> ExportTable {
    let rate = |t: f64| profile.rate(t) / DEG_PER_S;
    let breakpoints = |starts: &[f64]| -> Vec<f64> {
        let mut ts: Vec<f64> = starts.iter().copied().filter(|t| *t < duration_s).collect();
        ts.push(duration_s);
        ts
    };
    match profile {
        RotationProfile::Constant { .. } | RotationProfile::Ramp { .. } => ExportTable {
            column: TableColumn::RateDegS,
            rows: vec![(0.0, rate(0.0)), (duration_s, rate(duration_s))],
            exact: true,
        },
        RotationProfile::Tabulated { times_s, rates, .. } => ExportTable {
            column: TableColumn::RateDegS,
            rows: breakpoints(times_s)
                .into_iter()
                .enumerate()
                .map(|(i, t)| {
                    // The table's own rates where it has them (no interpolation round-off).
                    let r = if times_s.get(i) == Some(&t) {
                        rates[i] / DEG_PER_S
                    } else {
                        rate(t)
                    };
                    (t, r)
                })
                .collect(),
            exact: true,
        },
        RotationProfile::Piecewise { starts, .. } => ExportTable {
            column: TableColumn::AzimuthDeg,
            rows: breakpoints(starts)
                .into_iter()
                .map(|t| (t, profile.azimuth(t) / DEG))
                .collect(),
            exact: true,
        },
        RotationProfile::Sinusoidal { period_s, .. } => {
            let n = ((duration_s / (period_s / 512.0)).ceil() as usize).clamp(1, MAX_SAMPLED_ROWS);
            ExportTable {
                column: TableColumn::RateDegS,
                rows: (0..=n)
                    .map(|i| {
                        let t = if i == n {
                            duration_s
                        } else {
                            duration_s * i as f64 / n as f64
                        };
                        (t, rate(t))
                    })
                    .collect(),
                exact: false,
            }
        }
    }
}

/// `profile` over [0, `duration_s`] as PSINS `attrottt` stages (about −z, so that the angle
/// is the azimuth change ΔA), one per constant-rate turn, the rests before it in its
/// `t_before_s` and the last rest in the last stage's `t_after_s`.
///
/// # Errors
/// A profile whose rate is not piecewise constant over the duration (a ramp, a sinusoid, a
/// rate table whose rate changes between rows): it is not a sequence of turns.
pub fn to_attrottt(profile: &RotationProfile, duration_s: f64) -> Result<Vec<AttrotttRow>, String> {
    // Constant-rate pieces (duration, rate) over [0, duration_s].
    let mut pieces: Vec<(f64, f64)> = Vec::new();
    let not_turns = |what: &str| {
        format!(
            "{what} is not a sequence of constant-rate turns, so it has no attrottt rows (write it as a rate table)"
        )
    };
    let mut cut = |start: f64, end: f64, rate: f64| {
        let end = end.min(duration_s);
        if end > start {
            pieces.push((end - start, rate));
        }
    };
    match profile {
        RotationProfile::Constant { rate } => cut(0.0, duration_s, *rate),
        RotationProfile::Ramp {
            initial_rate,
            acceleration,
        } if *acceleration == 0.0 => cut(0.0, duration_s, *initial_rate),
        RotationProfile::Piecewise {
            segments, starts, ..
        } => {
            for (i, s) in segments.iter().enumerate() {
                let end = if i + 1 == segments.len() {
                    duration_s
                } else {
                    starts[i + 1]
                };
                cut(starts[i], end, s.rate);
            }
        }
        RotationProfile::Tabulated { times_s, rates, .. } => {
            for i in 0..times_s.len() {
                let end = times_s.get(i + 1).copied().unwrap_or(duration_s);
                if times_s[i] >= duration_s {
                    break;
                }
                if i + 1 < times_s.len() && rates[i + 1] != rates[i] {
                    return Err(not_turns(&format!(
                        "the rate table (its rate changes between {} s and {} s)",
                        times_s[i],
                        times_s[i + 1]
                    )));
                }
                cut(times_s[i], end, rates[i]);
            }
        }
        RotationProfile::Ramp { .. } => return Err(not_turns("a ramp")),
        RotationProfile::Sinusoidal { .. } => return Err(not_turns("a sinusoidal rate")),
    }
    let mut rows: Vec<AttrotttRow> = Vec::new();
    let mut rest = 0.0;
    for (d, rate) in pieces {
        if rate == 0.0 {
            rest += d;
            continue;
        }
        rows.push(AttrotttRow {
            k: rows.len() as i64 + 1,
            axis: [0.0, 0.0, -1.0],
            angle: rate * d,
            rotate_s: d,
            before_s: rest,
            after_s: 0.0,
        });
        rest = 0.0;
    }
    match rows.last_mut() {
        Some(last) => last.after_s = rest,
        // Only rests: one stage that turns through nothing.
        None => rows.push(AttrotttRow {
            k: 1,
            axis: [0.0, 0.0, -1.0],
            angle: 0.0,
            rotate_s: rest,
            before_s: 0.0,
            after_s: 0.0,
        }),
    }
    Ok(rows)
}

/// Shortest round-trip digits.
fn num(out: &mut String, v: f64) {
    let _ = write!(out, "{v}");
}

/// An `attrottt` table as CSV text (the header of [`ATTROTTT_HEADER`], angles in degrees).
#[must_use]
pub fn attrottt_csv(rows: &[AttrotttRow]) -> String {
    let mut s = ATTROTTT_HEADER.join(",");
    s.push('\n');
    for r in rows {
        let _ = write!(s, "{}", r.k);
        for v in [
            r.axis[0],
            r.axis[1],
            r.axis[2],
            r.angle / DEG,
            r.rotate_s,
            r.before_s,
            r.after_s,
        ] {
            s.push(',');
            num(&mut s, v);
        }
        s.push('\n');
    }
    s
}

/// A profile table as CSV text (`t_s,COLUMN`, shortest round-trip digits).
#[must_use]
pub fn table_csv(table: &ExportTable) -> String {
    let mut s = format!("t_s,{}\n", table.column.name());
    for (t, v) in &table.rows {
        num(&mut s, *t);
        s.push(',');
        num(&mut s, *v);
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_model::units::DEG_PER_S;

    #[test]
    fn rate_and_azimuth_tables_parse_with_their_units() {
        let t = parse_profile_csv("# a comment\nt_s, rate_deg_s\n0, 1\n10, 2\n").unwrap();
        assert_eq!(t.column, TableColumn::RateDegS);
        let p = t.profile().unwrap();
        assert!((p.azimuth(10.0) - 15.0 * DEG).abs() < 1e-12);
        let t = parse_profile_csv("t_s,azimuth_deg\n0,30\n10,30\n20,120\n").unwrap();
        let p = t.profile().unwrap();
        assert_eq!(p.rate(5.0), 0.0);
        assert!((p.rate(15.0) - 9.0 * DEG_PER_S).abs() < 1e-15);
        assert!((p.azimuth(20.0) - 90.0 * DEG).abs() < 1e-12);
        let t = parse_profile_csv("t_s,rate_rad_s\n0,0.01\n5,0.01\n").unwrap();
        assert!((t.profile().unwrap().azimuth(5.0) - 0.05).abs() < 1e-15);
    }

    #[test]
    fn bad_tables_name_line_and_column() {
        for (text, want) in [
            ("0, 1\n10, 2\n", "line 1: expected the header"),
            ("t_s, rate_dps\n0,1\n1,1\n", "line 1, column 2"),
            ("t_s, rate_deg_s\n0, 1\n10\n", "line 3: 1 fields"),
            (
                "t_s, rate_deg_s\n0, 1\n10, NaN\n",
                "line 3, column rate_deg_s",
            ),
            (
                "t_s, rate_deg_s\n0, 1\n10, \n",
                "line 3, column rate_deg_s: empty",
            ),
            ("t_s, rate_deg_s\n0, 1\n10, 1\n5, 1\n", "line 4, column t_s"),
            ("t_s, rate_deg_s\n1, 1\n10, 1\n", "line 2, column t_s"),
            ("t_s, rate_deg_s\n0, 1\n", "1 data rows"),
            ("", "no header"),
        ] {
            let e = parse_profile_csv(text).unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }

    #[test]
    fn attrottt_short_rows_take_psins_defaults() {
        let full = parse_attrottt_csv(
            "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s,t_after_s\n1,0,0,-1,90,9,10,10\n2,0,0,-1,180,18,10,10\n",
        )
        .unwrap();
        let six =
            parse_attrottt_csv("k,ux,uy,uz,angle_deg,t_rotate_s\n1,0,0,-1,90,9\n2,0,0,-1,180,18\n")
                .unwrap();
        assert_eq!(six, full);
        let seven = parse_attrottt_csv(
            "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s\n1,0,0,-1,90,9,10\n2,0,0,-1,180,18,10\n",
        )
        .unwrap();
        assert_eq!(seven, full);
        let seven =
            parse_attrottt_csv("k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s\n1,0,0,-1,90,9,3\n")
                .unwrap();
        assert_eq!((seven[0].before_s, seven[0].after_s), (3.0, 3.0));
        // Every row has the header's width; a header of 5 columns is not attrottt.
        let e =
            parse_attrottt_csv("k,ux,uy,uz,angle_deg,t_rotate_s\n1,0,0,-1,90,9,10\n").unwrap_err();
        assert!(e.contains("line 2: 7 fields, expected the 6"), "{e}");
        let e = parse_attrottt_csv("k,ux,uy,uz,angle_deg\n1,0,0,-1,90\n").unwrap_err();
        assert!(e.contains("line 1: expected the header"), "{e}");
        assert!(attrottt_row_from(&[1.0; 5]).is_none());
        assert!(attrottt_row_from(&[1.0; 9]).is_none());
    }

    #[test]
    fn attrottt_rows_read_refuse_other_axes_and_round_trip() {
        let text = "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s,t_after_s\n\
                    1,0,0,-1,90,9,30,0\n2,0,0,-1,90,9,30,0\n3,0,0,1,-90,9,30,0\n4,0,0,-2,90,9,30,30\n";
        let rows = parse_attrottt_csv(text).unwrap();
        let (p, end) = attrottt_profile(&rows).unwrap();
        assert_eq!(end, 4.0 * 39.0 + 30.0);
        let b = RotationProfile::indexing(4, 30.0, 10.0 * DEG_PER_S).unwrap();
        for t in [0.0, 15.0, 33.0, 39.0, 80.0, 150.0, 170.0, 186.0] {
            assert!((p.azimuth(t) - b.azimuth(t)).abs() < 1e-12, "{t}");
        }
        // Written and read back: the same profile.
        let back = parse_attrottt_csv(&attrottt_csv(&to_attrottt(&p, end).unwrap())).unwrap();
        let (q, end2) = attrottt_profile(&back).unwrap();
        assert!((end2 - end).abs() < 1e-12);
        for t in [0.0, 15.0, 33.0, 39.0, 80.0, 150.0, 170.0, 186.0] {
            assert!((p.azimuth(t) - q.azimuth(t)).abs() < 1e-12, "{t}");
        }
        // U = +z turns the other way: A = −θ.
        let rows = parse_attrottt_csv(
            "k,ux,uy,uz,angle_rad,t_rotate_s,t_before_s,t_after_s\n1,0,0,1,1,10,0,0\n",
        )
        .unwrap();
        assert!((attrottt_profile(&rows).unwrap().0.azimuth(10.0) + 1.0).abs() < 1e-15);
        for (text, want) in [
            (
                "1,1,0,0,90,9,30,0\n",
                "line 2, columns ux, uy, uz: a turn about (1, 0, 0) is not about the azimuth axis",
            ),
            ("1,0,0,1,90,0,30,0\n", "line 2, column t_rotate_s"),
            ("1,0,0,1,90,9,-1,0\n", "line 2, column t_before_s"),
            ("1,0,0,1,90,9,1,0\n1,0,0,1,90,9,1,0\n", "line 3, column k"),
            ("1.5,0,0,1,90,9,1,0\n", "line 2, column k"),
            ("1,0,0,1,90,9,1\n", "line 2: 7 fields, expected the 8"),
            ("1,0,0,0,90,9,1,0\n", "(0, 0, 0)"),
        ] {
            let e = parse_attrottt_csv(&format!(
                "k,ux,uy,uz,angle_deg,t_rotate_s,t_before_s,t_after_s\n{text}"
            ))
            .unwrap_err();
            assert!(e.contains(want), "{text:?}: {e}");
        }
        assert!(
            parse_attrottt_csv("k,x,y,z,angle,T,T0,T1\n")
                .unwrap_err()
                .contains("line 1")
        );
        // A ramp is not a sequence of turns.
        assert!(to_attrottt(&RotationProfile::scheme_ii(), 360.0).is_err());
    }

    #[test]
    fn exported_tables_read_back_as_the_profile() {
        let profiles = [
            (RotationProfile::scheme_ii(), 300.0),
            (RotationProfile::scheme_i(), 360.0),
            (
                RotationProfile::tabulated(
                    vec![0.0, 100.0, 250.0, 500.0],
                    vec![0.01, 0.02, 0.0, 0.03],
                )
                .unwrap(),
                300.0,
            ),
            (
                RotationProfile::indexing(2, 40.0, 2.0 * DEG_PER_S).unwrap(),
                200.0,
            ),
        ];
        for (p, d) in profiles {
            let table = export_table(&p, d);
            assert!(table.exact);
            assert_eq!(table.rows.last().unwrap().0, d);
            let back = parse_profile_csv(&table_csv(&table)).unwrap();
            assert_eq!(back.end_s(), d);
            let q = back.profile().unwrap();
            for i in 0..=100 {
                let t = d * f64::from(i) / 100.0;
                assert!(
                    (p.azimuth(t) - q.azimuth(t)).abs() <= 1e-12 * (1.0 + p.azimuth(t).abs()),
                    "{p:?} {t}"
                );
            }
        }
        let s = RotationProfile::sinusoidal(DEG_PER_S, 0.5 * DEG_PER_S, 60.0, 0.3).unwrap();
        let table = export_table(&s, 360.0);
        assert!(!table.exact);
        let q = parse_profile_csv(&table_csv(&table))
            .unwrap()
            .profile()
            .unwrap();
        assert!((q.azimuth(360.0) - s.azimuth(360.0)).abs() < 1e-6);
    }
}
