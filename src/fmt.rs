//! Number formatting for tables on stdout and in reports.

/// Scientific notation with four significant digits (`1.338e1`), `0` for zero.
pub fn sci(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.is_infinite() {
        "∞".into()
    } else {
        format!("{v:.3e}")
    }
}

/// The relative difference of ours against the paper's, as a signed percentage.
pub fn rel_diff(ours: f64, paper: f64) -> String {
    if paper == 0.0 {
        return "—".into();
    }
    format!("{:+.1} %", 100.0 * (ours / paper - 1.0))
}
