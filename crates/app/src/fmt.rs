//! Number formatting for tables on stdout and in reports: human-facing text, so the minus
//! sign is U+2212 ([`alignlab_report::human_minus`]). CSV files ([`crate::csv`]) and JSON
//! documents write numbers exactly, with ASCII `-`.

use alignlab_report::{format_g, format_rel_diff, format_sci, human_minus};

/// Significant digits of the numbers in the tables printed on standard output.
pub const TEXT_DIGITS: usize = 4;

/// A number of a table on standard output: `%g` style to [`TEXT_DIGITS`] significant
/// digits (`13.38`, `360`, `0.0001234`, `1.234e−5`; see [`alignlab_report::format_g`]).
pub fn g(v: f64) -> String {
    format_g(v, TEXT_DIGITS)
}

/// [`g`], or "—" when `v` is not finite (a value that does not exist: a state a scheme does
/// not estimate, a profile without a bound).
pub fn g_or_dash(v: f64) -> String {
    if v.is_finite() { g(v) } else { "—".into() }
}

/// Scientific notation with four significant digits (`1.338e1`, `2.1e−16`), `0` for zero,
/// `∞` for an infinite value (the report's tables of singular values).
pub fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format_sci(v, TEXT_DIGITS)
    }
}

/// `v` with an explicit sign and `decimals` decimals (`+0.822`, `−0.570`): coefficients and
/// correlations.
pub fn signed(v: f64, decimals: usize) -> String {
    human_minus(&format!("{v:+.decimals$}"))
}

/// `v` with `decimals` decimals (`1.23`, `−0.45`).
pub fn fixed(v: f64, decimals: usize) -> String {
    human_minus(&format!("{v:.decimals$}"))
}

/// The relative difference of ours against the paper's, as a signed percentage (`+1.2 %`,
/// `−0.3 %`), "—" when the paper's value is zero.
pub fn rel_diff(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        return "—".into();
    }
    format_rel_diff(ours, paper, 1)
}

/// A message for people (a reason a profile is infeasible, an error) with the minus signs of
/// its numbers as U+2212: a `-` before a digit at the start, after a space, a bracket, `=`
/// or a number's exponent `e`. Hyphens in words (`non-finite`) and ASCII in CSV are left as
/// they are.
pub fn human_text(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    for (i, &c) in chars.iter().enumerate() {
        let next_digit = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        let minus = c == '-'
            && next_digit
            && match i.checked_sub(1).map(|p| chars[p]) {
                None => true,
                Some(p) if p.is_whitespace() || "([{=:,".contains(p) => true,
                // An exponent: `1.5e-3` (the `e` follows a digit or a point).
                Some('e' | 'E') => i >= 2 && (chars[i - 2].is_ascii_digit() || chars[i - 2] == '.'),
                Some(_) => false,
            };
        out.push(if minus { '\u{2212}' } else { c });
    }
    out
}

#[cfg(test)]
mod tests {

    #[test]
    fn human_text_changes_minus_signs_only() {
        assert_eq!(
            human_text("max_rate: -1.5 exceeds 2.0e-3 (-4); non-finite x-2 a=-7"),
            "max_rate: \u{2212}1.5 exceeds 2.0e\u{2212}3 (\u{2212}4); non-finite x-2 a=\u{2212}7"
        );
        assert_eq!(human_text("-0.5"), "\u{2212}0.5");
        assert_eq!(human_text("time-3"), "time-3");
    }

    use super::*;

    #[test]
    fn text_numbers_are_g_style_with_the_minus_sign() {
        assert_eq!(g(13.384_9), "13.38");
        assert_eq!(g(-0.000_012_34), "\u{2212}1.234e\u{2212}5");
        assert_eq!(g_or_dash(f64::NAN), "—");
        assert_eq!(sci(13.38), "1.338e1");
        assert_eq!(sci(-2.1e-16), "\u{2212}2.100e\u{2212}16");
        assert_eq!(sci(f64::INFINITY), "∞");
        assert_eq!(rel_diff(98.8, 100.0), "\u{2212}1.2 %");
        assert_eq!(rel_diff(1.0, 0.0), "—");
        assert_eq!(signed(-0.57, 3), "\u{2212}0.570");
        assert_eq!(signed(0.822, 3), "+0.822");
        assert_eq!(fixed(-1.234, 2), "\u{2212}1.23");
    }
}
