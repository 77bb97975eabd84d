//! Targets: the quantity a bound, a sweep, a design or a subset comparison is about.
//!
//! A target is a linear functional of the state at the end of the alignment,
//!
//! $$ \tau = c^T X(T), $$
//!
//! written in analysis files as a state name (`target = "phi_y"`), a linear combination of
//! states of one unit (`target = "phi_y + d_ox"`, `"phi_y - 0.5*d_ox"`), or a named target
//! in the field's words ([`NamedTarget`]: `platform_azimuth`, `gyro_azimuth`). Whether a
//! target can be estimated from the outputs depends on the model and the profile: it can
//! when $\Psi_N^T c$ (the functional carried back to X(0)) has no component along the null
//! space of the information without priors; that test lives with the observability of the
//! time-varying system, not here.
//!
//! Why not only single states: under the consistent mechanisations a relabelling of the
//! platform axes by the installation angles leaves every output unchanged
//! ([`crate::mechanisation::relabel`]), so the accelerometer-frame azimuth φy alone is not
//! determined by the currents while the azimuth of the gyro input axes, φy + Δox, can be.
//!
//! Terms combine states of one unit only (angles with angles, biases with biases), so a
//! target has one display unit and its bound reads in the field's unit.

use crate::error::ModelError;
use crate::state::{State, position};
use crate::units::DisplayUnit;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A target named in the field's words. Every model has every named target: each is a
/// geometric quantity of the platform, defined through the states of Eq. 18.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NamedTarget {
    /// The platform azimuth misalignment φy: the azimuth of the platform frame p (the frame
    /// the accelerometers and the azimuth gimbal define).
    PlatformAzimuth,
    /// The azimuth misalignment of the frame built on the gyro input axes, p′ = p turned by
    /// θ = (Δoz, Δox, Δsx) (scheme III's virtual frame): φ′y = φy + Δox, the azimuth of the
    /// X-gyro input axis. Under `levelled` it is invariant under the relabelling of the
    /// platform axes, so it is the azimuth the currents can determine; under `caged` the
    /// gimbal axis tilt still enters it (see the model's documentation); under `printed`
    /// it is a combination of two separately estimable states.
    GyroAzimuth,
}

impl NamedTarget {
    /// Every named target, in a fixed order.
    pub const ALL: [Self; 2] = [Self::PlatformAzimuth, Self::GyroAzimuth];

    /// The name used in analysis files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::PlatformAzimuth => "platform_azimuth",
            Self::GyroAzimuth => "gyro_azimuth",
        }
    }

    /// One line on what it is, for listings and page captions.
    #[must_use]
    pub fn description(self) -> &'static str {
        match self {
            Self::PlatformAzimuth => "platform azimuth misalignment φy",
            Self::GyroAzimuth => "gyro-axes azimuth φy + Δox (azimuth of the X-gyro input axis)",
        }
    }

    /// The terms (state, coefficient) of the named target.
    #[must_use]
    pub fn terms(self) -> Vec<(State, f64)> {
        match self {
            Self::PlatformAzimuth => vec![(State::PhiY, 1.0)],
            Self::GyroAzimuth => vec![(State::PhiY, 1.0), (State::DOx, 1.0)],
        }
    }

    /// The named target called `name`, if there is one.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|t| t.name() == name)
    }
}

/// A linear functional $c^T X(T)$ of a model's states (module docs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Target {
    /// The target as the file names it: a named target's name, or the expression in
    /// canonical form (`phi_y + d_ox`).
    pub name: String,
    /// The named target this is, if it was given by name.
    pub named: Option<NamedTarget>,
    /// The terms: state and coefficient (dimensionless), each state once, in the order
    /// written.
    #[schemars(with = "Vec<(State, f64)>")]
    pub terms: Vec<(State, f64)>,
}

impl Default for Target {
    /// The platform azimuth φy, what the paper's analyses are about.
    fn default() -> Self {
        Self::named(NamedTarget::PlatformAzimuth)
    }
}

impl Target {
    /// A named target.
    #[must_use]
    pub fn named(t: NamedTarget) -> Self {
        Self {
            name: t.name().to_owned(),
            named: Some(t),
            terms: t.terms(),
        }
    }

    /// One state as a target.
    #[must_use]
    pub fn state(s: State) -> Self {
        Self {
            name: s.name().to_owned(),
            named: None,
            terms: vec![(s, 1.0)],
        }
    }

    /// Parse a target among the states `states` of a model: a named target, a state name,
    /// or a linear combination `[a*]name (± [a*]name)*` of distinct states of one unit, with
    /// finite non-zero coefficients (`*` optional before a name: `0.5 d_ox`).
    ///
    /// # Errors
    /// [`ModelError::InvalidTarget`] naming what is wrong; [`ModelError::UnknownState`] for
    /// a name that is not one of the model's states (nor a named target).
    pub fn parse(text: &str, states: &[State]) -> Result<Self, ModelError> {
        let text = text.trim();
        if let Some(t) = NamedTarget::from_name(text) {
            let target = Self::named(t);
            target.weights(states)?;
            return Ok(target);
        }
        let bad = |reason: String| ModelError::InvalidTarget {
            target: text.to_owned(),
            reason,
        };
        if text.is_empty() {
            return Err(bad(format!(
                "empty; expected a state name, a combination such as `phi_y + d_ox`, or one \
                 of {}",
                named_list()
            )));
        }
        let mut terms: Vec<(State, f64)> = Vec::new();
        for (sign, term) in split_terms(text).map_err(&bad)? {
            let (coef, name) = split_coefficient(term).map_err(&bad)?;
            let c = sign * coef;
            if !(c.is_finite() && c != 0.0) {
                return Err(bad(format!(
                    "the coefficient of `{name}` must be finite and non-zero"
                )));
            }
            let s = State::from_name_in(name, states).map_err(|e| match e {
                ModelError::UnknownState { name, expected } => ModelError::UnknownState {
                    name,
                    expected: format!("{expected}, or a named target: {}", named_list()),
                },
                e => e,
            })?;
            if terms.iter().any(|(t, _)| *t == s) {
                return Err(bad(format!("`{name}` appears twice")));
            }
            if let Some((first, _)) = terms.first()
                && first.kind().display_unit() != s.kind().display_unit()
            {
                return Err(bad(format!(
                    "`{}` and `{name}` have different units; a target combines states of \
                     one unit",
                    first.name()
                )));
            }
            terms.push((s, c));
        }
        let mut target = Self {
            name: String::new(),
            named: None,
            terms,
        };
        target.name = target.expression(true);
        Ok(target)
    }

    /// The coefficient vector c over the model's states `states` (model order).
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] if a term's state is not one of `states`.
    pub fn weights(&self, states: &[State]) -> Result<Vec<f64>, ModelError> {
        let mut c = vec![0.0; states.len()];
        for &(s, a) in &self.terms {
            let i = position(states, s).ok_or_else(|| ModelError::UnknownState {
                name: s.name().to_owned(),
                expected: crate::state::name_list(states),
            })?;
            c[i] = a;
        }
        Ok(c)
    }

    /// The single state this target is, if it is one state with coefficient 1.
    #[must_use]
    pub fn single_state(&self) -> Option<State> {
        match self.terms.as_slice() {
            [(s, a)] if *a == 1.0 => Some(*s),
            _ => None,
        }
    }

    /// The unit the target is shown in (that of its states).
    #[must_use]
    pub fn display_unit(&self) -> DisplayUnit {
        self.terms
            .first()
            .map_or(DisplayUnit::One, |(s, _)| s.kind().display_unit())
    }

    /// The target in the paper's symbols (`φy + Δox`), for tables and captions.
    #[must_use]
    pub fn symbol(&self) -> String {
        self.expression(false)
    }

    /// A label for headers: the named target's name with its symbols, or the expression.
    #[must_use]
    pub fn label(&self) -> String {
        match self.named {
            Some(n) => format!("{} ({})", n.name().replace('_', " "), self.symbol()),
            None => self.symbol(),
        }
    }

    /// The expression: ASCII names, `-` and `*` (`ascii`), or symbols, `−` and `·`.
    fn expression(&self, ascii: bool) -> String {
        let (plus, minus, times) = if ascii {
            ("+", "-", "*")
        } else {
            ("+", "−", "·")
        };
        let mut out = String::new();
        for (i, &(s, a)) in self.terms.iter().enumerate() {
            let sign = if a < 0.0 { minus } else { plus };
            if i > 0 {
                out.push_str(&format!(" {sign} "));
            } else if a < 0.0 {
                out.push_str(sign);
            }
            if a.abs() != 1.0 {
                out.push_str(&format!("{}{times}", a.abs()));
            }
            out.push_str(if ascii { s.name() } else { s.symbol() });
        }
        out
    }
}

fn named_list() -> String {
    NamedTarget::ALL
        .iter()
        .map(|t| t.name())
        .collect::<Vec<_>>()
        .join(" ")
}

/// Split `a ± b ± c` into signed terms (a leading sign is allowed).
fn split_terms(text: &str) -> Result<Vec<(f64, &str)>, String> {
    let mut out = Vec::new();
    let mut sign = 1.0;
    let mut start = 0;
    let bytes = text.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let b = bytes[i];
        // A sign splits terms unless it is the exponent sign of a number (1e-3).
        let exponent = i > 0
            && matches!(bytes[i - 1], b'e' | b'E')
            && i >= 2
            && (bytes[i - 2].is_ascii_digit() || bytes[i - 2] == b'.')
            && text[start..i - 1]
                .trim()
                .chars()
                .all(|c| c.is_ascii_digit() || c == '.');
        if (b == b'+' || b == b'-') && !exponent {
            let term = text[start..i].trim();
            if term.is_empty() {
                if !out.is_empty() || start != 0 || !text[..i].trim().is_empty() {
                    return Err("two signs in a row, or a sign without a term".to_owned());
                }
            } else {
                out.push((sign, term));
            }
            sign = if b == b'-' { -1.0 } else { 1.0 };
            start = i + 1;
        }
        i += 1;
    }
    let last = text[start..].trim();
    if last.is_empty() {
        return Err("ends with a sign".to_owned());
    }
    out.push((sign, last));
    Ok(out)
}

/// Split `0.5*d_ox`, `0.5 d_ox` or `d_ox` into the coefficient and the name.
fn split_coefficient(term: &str) -> Result<(f64, &str), String> {
    let (num, name) = match term.find('*') {
        Some(p) => (term[..p].trim(), term[p + 1..].trim()),
        None => match term.split_once(char::is_whitespace) {
            Some((a, b)) if a.parse::<f64>().is_ok() => (a, b.trim()),
            _ => ("", term),
        },
    };
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return Err(format!(
            "`{term}` is not a term: expected a state name with an optional coefficient \
             (`0.5*d_ox`)"
        ));
    }
    if num.is_empty() {
        return Ok((1.0, name));
    }
    num.parse::<f64>()
        .map(|a| (a, name))
        .map_err(|_| format!("`{num}` is not a number"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::printed::STATES;

    #[test]
    fn names_and_combinations_parse_to_their_weights() {
        let t = Target::parse("gyro_azimuth", &STATES).unwrap();
        assert_eq!(t.named, Some(NamedTarget::GyroAzimuth));
        let w = t.weights(&STATES).unwrap();
        assert_eq!((w[1], w[12]), (1.0, 1.0));
        assert_eq!(w.iter().filter(|a| **a != 0.0).count(), 2);

        let t = Target::parse(" phi_y + d_ox ", &STATES).unwrap();
        assert_eq!(t.terms, vec![(State::PhiY, 1.0), (State::DOx, 1.0)]);
        assert_eq!(t.name, "phi_y + d_ox");
        assert_eq!(t.symbol(), "φy + Δox");

        let t = Target::parse("-phi_y - 0.5*d_ox + 2e-1 d_sx", &STATES).unwrap();
        assert_eq!(
            t.terms,
            vec![(State::PhiY, -1.0), (State::DOx, -0.5), (State::DSx, 0.2)]
        );
        assert_eq!(t.name, "-phi_y - 0.5*d_ox + 0.2*d_sx");
        // The canonical name parses back to the same target.
        assert_eq!(Target::parse(&t.name, &STATES).unwrap(), t);

        assert_eq!(
            Target::parse("phi_y", &STATES).unwrap().single_state(),
            Some(State::PhiY)
        );
        assert_eq!(Target::default().single_state(), Some(State::PhiY));
    }

    #[test]
    fn bad_targets_say_what_is_wrong() {
        for (text, says) in [
            ("", "empty"),
            ("phi_y +", "ends with a sign"),
            ("phi_y + + d_ox", "two signs"),
            ("phi_y + phi_y", "appears twice"),
            ("phi_y + kg0_y", "different units"),
            ("0*phi_y", "non-zero"),
            ("1e999*phi_y", "finite"),
            ("x*phi_y", "not a number"),
            ("phi_y + (d_ox)", "not a term"),
            ("phi_w", "unknown state `phi_w`"),
            ("b_x", "unknown state `b_x`"),
        ] {
            let e = Target::parse(text, &STATES).unwrap_err().to_string();
            assert!(e.contains(says), "{text:?}: {e}");
            assert!(!e.contains('\n'), "{text:?}: {e}");
        }
        let e = Target::parse("phi_w", &STATES).unwrap_err().to_string();
        assert!(e.contains("gyro_azimuth"), "{e}");
    }
}
