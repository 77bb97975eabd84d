//! Axis ranges, tick placement and tick-label formatting.

use crate::figure::Scale;
use crate::table::human_minus;

/// A resolved axis: its range in plot space (log10 of the data for a log axis), major
/// ticks with labels and minor tick positions.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Axis {
    pub scale: Scale,
    /// Lower end in plot space.
    pub lo: f64,
    /// Upper end in plot space.
    pub hi: f64,
    /// Major ticks: (position in plot space, label).
    pub ticks: Vec<(f64, String)>,
    /// Minor tick positions in plot space.
    pub minor: Vec<f64>,
}

impl Axis {
    /// Maps a data value into plot space (`None` when it cannot be shown on this axis).
    pub fn to_plot(&self, v: f64) -> Option<f64> {
        to_plot(self.scale, v)
    }

    /// Fraction along the axis (0 at `lo`, 1 at `hi`) of a plot-space position.
    pub fn frac(&self, t: f64) -> f64 {
        (t - self.lo) / (self.hi - self.lo)
    }
}

/// Maps a data value into plot space: itself on a linear axis, log10 of its magnitude on a
/// log axis (zero and non-finite values give `None`).
pub(crate) fn to_plot(scale: Scale, v: f64) -> Option<f64> {
    if !v.is_finite() {
        return None;
    }
    match scale {
        Scale::Linear => Some(v),
        Scale::Log => {
            let a = v.abs();
            (a > 0.0 && a.is_finite()).then(|| a.log10())
        }
    }
}

/// The data range `[min, max]` (plot space) of finite values, or `None`.
pub(crate) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// How far a log axis may reach below its largest value, in decades. Values far below are
/// clipped rather than stretching the axis over hundreds of decades.
pub(crate) const MAX_LOG_DECADES: f64 = 18.0;

/// Builds an axis over the plot-space data extent `(lo, hi)`.
///
/// `pad` is the fraction of the span added at both ends of a linear axis; `max_ticks`
/// the largest number of major ticks that fit; `include_zero` forces 0 into a linear range.
pub(crate) fn build_axis(
    scale: Scale,
    (lo, hi): (f64, f64),
    pad: f64,
    max_ticks: usize,
    include_zero: bool,
) -> Axis {
    match scale {
        Scale::Linear => {
            let (mut lo, mut hi) = (lo, hi);
            if include_zero {
                lo = lo.min(0.0);
                hi = hi.max(0.0);
            }
            if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(f64::MIN_POSITIVE) {
                let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                lo -= d;
                hi += d;
            } else {
                let span = hi - lo;
                // Do not pad across zero when zero is a natural bound (bars, magnitudes).
                let new_lo = lo - pad * span;
                let new_hi = hi + pad * span;
                lo = if lo >= 0.0 && new_lo < 0.0 && include_zero {
                    0.0
                } else {
                    new_lo
                };
                hi = if hi <= 0.0 && new_hi > 0.0 && include_zero {
                    0.0
                } else {
                    new_hi
                };
            }
            linear_axis(lo, hi, max_ticks.max(2))
        }
        Scale::Log => {
            let lo = lo.max(hi - MAX_LOG_DECADES);
            let a = lo.floor();
            let mut b = hi.ceil();
            if b - a < 1.0 {
                b = a + 1.0;
            }
            log_axis(a, b, max_ticks.max(2))
        }
    }
}

/// A log axis over the data extent `(lo, hi)` (plot space, log₁₀) of at most three decades,
/// ending at the 1-2-5 values just outside the data and with ticks at every 1, 2 and 5 × 10^k
/// between, labelled as plain numbers (`20`, `50`, `100`, `0.5`); the other multiples are
/// minor ticks. `axis` is left as it is (whole decades) when the data span more than three
/// decades or the ticks would be more than `max_ticks`.
pub(crate) fn one_two_five(axis: &mut Axis, (lo, hi): (f64, f64), max_ticks: usize) {
    let span = hi - lo;
    if axis.scale != Scale::Log || span.is_nan() || span > 3.0 {
        return;
    }
    let (first, last) = (lo.floor() as i64 - 1, hi.ceil() as i64 + 1);
    let nice: Vec<(f64, i64, u8)> = (first..=last)
        .flat_map(|k| [1u8, 2, 5].map(|m| (k as f64 + f64::from(m).log10(), k, m)))
        .collect();
    let tol = 1e-9;
    let Some(&(a, ..)) = nice.iter().rev().find(|(p, ..)| *p <= lo + tol) else {
        return;
    };
    let Some(&(b, ..)) = nice.iter().find(|(p, ..)| *p >= hi - tol) else {
        return;
    };
    let b = if b - a < tol { a + 2f64.log10() } else { b };
    let ticks: Vec<(f64, String)> = nice
        .iter()
        .filter(|(p, ..)| *p >= a - tol && *p <= b + tol)
        .map(|&(p, k, m)| {
            let decimals = usize::try_from(-k).unwrap_or(0);
            let v = f64::from(m) * 10f64.powi(k as i32);
            (p, format!("{v:.decimals$}"))
        })
        .collect();
    if ticks.len() < 2 || ticks.len() > max_ticks.max(2) {
        return;
    }
    let minor = (first..=last)
        .flat_map(|k| [3u8, 4, 6, 7, 8, 9].map(|m| k as f64 + f64::from(m).log10()))
        .filter(|p| *p > a && *p < b)
        .collect();
    *axis = Axis {
        scale: Scale::Log,
        lo: a,
        hi: b,
        ticks,
        minor,
    };
}

fn linear_axis(lo: f64, hi: f64, max_ticks: usize) -> Axis {
    let span = hi - lo;
    // The smallest nice step that gives at most `max_ticks` ticks (and at least two,
    // unless even the coarsest step cannot).
    let mut step = nice_step(span / (2 * max_ticks) as f64);
    let mut positions = tick_positions(lo, hi, step);
    while positions.len() > max_ticks {
        let next = nice_step(step * 1.000_001);
        let next_positions = tick_positions(lo, hi, next);
        if next_positions.len() < 2 {
            break;
        }
        step = next;
        positions = next_positions;
    }
    let labels = format_linear_ticks(&positions, step);
    let minor_step = minor_step(step);
    let minor = tick_positions(lo, hi, minor_step)
        .into_iter()
        .filter(|m| positions.iter().all(|p| (p - m).abs() > 1e-6 * step))
        .collect();
    Axis {
        scale: Scale::Linear,
        lo,
        hi,
        ticks: positions.into_iter().zip(labels).collect(),
        minor,
    }
}

fn log_axis(a: f64, b: f64, max_ticks: usize) -> Axis {
    let decades = (b - a).round() as i64;
    let every = ((decades as f64) / (max_ticks.saturating_sub(1).max(1)) as f64)
        .ceil()
        .max(1.0) as i64;
    let first = a.round() as i64;
    let last = b.round() as i64;
    let mut ticks = Vec::new();
    let mut minor = Vec::new();
    for k in first..=last {
        if (k - first) % every == 0 {
            ticks.push((k as f64, pow10_label(k)));
        } else {
            minor.push(k as f64);
        }
        if every == 1 && decades <= 8 && k < last {
            for m in 2..=9 {
                minor.push(k as f64 + (m as f64).log10());
            }
        }
    }
    Axis {
        scale: Scale::Log,
        lo: a,
        hi: b,
        ticks,
        minor,
    }
}

/// The smallest "nice" step (1, 2, 2.5 or 5 × 10^k) that is at least `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    if !(raw.is_finite() && raw > 0.0) {
        return 1.0;
    }
    let e = raw.log10().floor();
    let base = 10f64.powf(e);
    let m = raw / base;
    let nice = if m <= 1.0 + 1e-9 {
        1.0
    } else if m <= 2.0 + 1e-9 {
        2.0
    } else if m <= 2.5 + 1e-9 {
        2.5
    } else if m <= 5.0 + 1e-9 {
        5.0
    } else {
        10.0
    };
    nice * base
}

fn minor_step(step: f64) -> f64 {
    let e = step.log10().floor();
    let m = step / 10f64.powf(e);
    if (m - 2.0).abs() < 1e-6 || (m - 1.0).abs() < 1e-6 {
        step / if (m - 2.0).abs() < 1e-6 { 4.0 } else { 5.0 }
    } else {
        step / 5.0
    }
}

fn tick_positions(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let k0 = (lo / step - 1e-9).ceil() as i64;
    let k1 = (hi / step + 1e-9).floor() as i64;
    if k1 < k0 || k1 - k0 > 10_000 {
        return Vec::new();
    }
    (k0..=k1)
        .map(|k| {
            let v = k as f64 * step;
            if v.abs() < step * 1e-9 { 0.0 } else { v }
        })
        .collect()
}

/// Decimal places needed to write multiples of `step` exactly (up to 12).
fn decimals_for(step: f64) -> usize {
    for d in 0..=12usize {
        let scaled = step * 10f64.powi(d as i32);
        if (scaled - scaled.round()).abs() < 1e-6 * scaled.abs().max(1.0) {
            return d;
        }
    }
    12
}

/// Formats linear tick labels with a common style: plain decimals for ordinary values,
/// `m×10ⁿ` with a common exponent when the largest magnitude is below 10⁻³ or at least 10⁵.
pub(crate) fn format_linear_ticks(ticks: &[f64], step: f64) -> Vec<String> {
    let max_abs = ticks.iter().fold(0.0f64, |m, t| m.max(t.abs()));
    if max_abs == 0.0 {
        return ticks.iter().map(|_| "0".to_string()).collect();
    }
    let sci = !(1e-3..1e5).contains(&max_abs);
    if sci {
        let e = max_abs.log10().floor() as i32;
        let scale = 10f64.powi(e);
        let d = decimals_for(step / scale);
        ticks
            .iter()
            .map(|&t| {
                if t == 0.0 {
                    "0".to_string()
                } else {
                    format!(
                        "{}×10{}",
                        human_minus(&format!("{:.*}", d, t / scale)),
                        superscript(e)
                    )
                }
            })
            .collect()
    } else {
        let d = decimals_for(step);
        ticks
            .iter()
            .map(|&t| human_minus(&format!("{:.*}", d, t)))
            .collect()
    }
}

/// `10ⁿ` with a superscript exponent.
pub(crate) fn pow10_label(k: i64) -> String {
    format!("10{}", superscript(k as i32))
}

/// An integer written with Unicode superscript digits.
pub(crate) fn superscript(n: i32) -> String {
    n.to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            '9' => '⁹',
            other => other,
        })
        .collect()
}

/// `label` for the magnitude of a quantity: `"ΔIx (°/h)"` becomes `"|ΔIx| (°/h)"`.
/// The axis label to show: on a log axis with negative data the magnitude is plotted, and
/// the label says so (`|ΔIx| (°/h)`); otherwise the label as given.
pub(crate) fn axis_label(label: &str, scale: crate::figure::Scale, negative: bool) -> String {
    if scale == crate::figure::Scale::Log && negative {
        magnitude_label(label)
    } else {
        label.to_owned()
    }
}

pub(crate) fn magnitude_label(label: &str) -> String {
    if let Some(open) = label.rfind(" (")
        && label.ends_with(')')
    {
        format!("|{}|{}", &label[..open], &label[open..])
    } else if label.is_empty() {
        "magnitude".to_string()
    } else {
        format!("|{label}|")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps() {
        let cases = [
            (0.9, 1.0),
            (1.0, 1.0),
            (1.3, 2.0),
            (2.2, 2.5),
            (3.0, 5.0),
            (7.0, 10.0),
            (0.013, 0.02),
        ];
        for (raw, want) in cases {
            let got = nice_step(raw);
            assert!((got - want).abs() < 1e-12 * want, "{raw}: {got} != {want}");
        }
    }

    #[test]
    fn linear_ticks_are_round_and_inside() {
        let a = build_axis(Scale::Linear, (0.0, 360.0), 0.0, 8, false);
        let pos: Vec<f64> = a.ticks.iter().map(|t| t.0).collect();
        assert_eq!(
            pos,
            vec![0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0]
        );
        assert_eq!(a.ticks[1].1, "50");
    }

    #[test]
    fn tiny_values_use_scientific_labels() {
        let a = build_axis(Scale::Linear, (-2e-9, 2e-9), 0.0, 5, false);
        let labels: Vec<&str> = a.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, vec!["−2×10⁻⁹", "−1×10⁻⁹", "0", "1×10⁻⁹", "2×10⁻⁹"]);
    }

    #[test]
    fn decimals_follow_step() {
        let a = build_axis(Scale::Linear, (0.0, 1.0), 0.0, 5, false);
        let labels: Vec<&str> = a.ticks.iter().map(|t| t.1.as_str()).collect();
        assert_eq!(labels, vec!["0.00", "0.25", "0.50", "0.75", "1.00"]);
    }

    #[test]
    fn one_two_five_ticks_on_a_short_log_axis() {
        let labels = |lo: f64, hi: f64| {
            let mut a = build_axis(Scale::Log, (lo, hi), 0.0, 9, false);
            one_two_five(&mut a, (lo, hi), 9);
            a.ticks.iter().map(|t| t.1.clone()).collect::<Vec<_>>()
        };
        // 12″ to 90″: from 10 to 100.
        assert_eq!(
            labels(12f64.log10(), 90f64.log10()),
            ["10", "20", "50", "100"]
        );
        // 0.15 to 4: from 0.1 to 5.
        assert_eq!(
            labels(0.15f64.log10(), 4f64.log10()),
            ["0.1", "0.2", "0.5", "1", "2", "5"]
        );
        // Too many decades: the decade ticks stay.
        let mut c = build_axis(Scale::Log, (-6.0, 2.0), 0.0, 9, false);
        let before = c.clone();
        one_two_five(&mut c, (-6.0, 2.0), 9);
        assert_eq!(c, before);
    }

    #[test]
    fn log_axis_spanning_fourteen_decades() {
        let a = build_axis(Scale::Log, (-12.0, 2.0), 0.0, 8, false);
        assert_eq!((a.lo, a.hi), (-12.0, 2.0));
        assert!(a.ticks.len() <= 8);
        assert_eq!(a.ticks[0].1, "10⁻¹²");
        assert_eq!(a.ticks.last().map(|t| t.1.as_str()), Some("10²"));
    }

    #[test]
    fn log_axis_within_one_decade_gets_a_full_decade() {
        let a = build_axis(Scale::Log, (-8.7, -8.2), 0.0, 8, false);
        assert_eq!((a.lo, a.hi), (-9.0, -8.0));
        assert_eq!(a.minor.len(), 8);
    }

    #[test]
    fn magnitude_labels() {
        assert_eq!(magnitude_label("ΔIx (°/h)"), "|ΔIx| (°/h)");
        assert_eq!(magnitude_label("error"), "|error|");
    }
}
