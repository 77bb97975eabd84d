//! The 15 states of Eq. 18, in the paper's order, and subsets of them.
//!
//! $$ X = [\varphi_x\ \varphi_y\ \varphi_z\ k_x\ k_y\ k_z\ k_{g0x}\ k_{g0y}\ k_{g0z}\
//!        \Delta_{sx}\ \Delta_{sy}\ \Delta_{sz}\ \Delta_{ox}\ \Delta_{oy}\ \Delta_{oz}]^T \quad (18) $$
//!
//! The first three (platform misalignments) have dynamics; the other twelve (gyro error
//! coefficients) are constants.

use crate::error::ModelError;
use crate::units::DisplayUnit;
use serde::{Deserialize, Serialize};

/// Number of states in the full model (Eq. 18).
pub const N_STATES: usize = 15;
/// Number of states with dynamics (the misalignments φx, φy, φz).
pub const N_DYNAMIC: usize = 3;
/// Number of constant gyro error coefficients.
pub const N_COEFFICIENTS: usize = 12;
/// Number of measurements: the X and Z gyro torque-current errors.
pub const N_OUTPUTS: usize = 2;

/// One of the 15 states, in the order of Eq. 18.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum State {
    /// φx, misalignment about the platform X (north at A = 0) axis.
    PhiX,
    /// φy, azimuth misalignment (about the vertical).
    PhiY,
    /// φz, misalignment about the platform Z axis.
    PhiZ,
    /// kx, X-gyro torque (scale-factor) error.
    KX,
    /// ky, Y-gyro (azimuth gyro) torque error.
    KY,
    /// kz, Z-gyro torque error.
    KZ,
    /// kg0x, X-gyro bias.
    Kg0X,
    /// kg0y, Y-gyro bias.
    Kg0Y,
    /// kg0z, Z-gyro bias.
    Kg0Z,
    /// Δsx, X-gyro installation angle (coupling to ω_py).
    DSx,
    /// Δsy, Y-gyro installation angle (coupling to ω_pz).
    DSy,
    /// Δsz, Z-gyro installation angle (coupling to ω_px).
    DSz,
    /// Δox, X-gyro installation angle (coupling to ω_pz).
    DOx,
    /// Δoy, Y-gyro installation angle (coupling to ω_px).
    DOy,
    /// Δoz, Z-gyro installation angle (coupling to ω_py).
    DOz,
}

/// What kind of quantity a state is; decides its display unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StateKind {
    /// Platform misalignment angle (rad).
    Misalignment,
    /// Gyro torque/scale-factor error (dimensionless).
    ScaleFactor,
    /// Gyro bias (rad/s).
    Bias,
    /// Gyro installation angle (rad).
    InstallationAngle,
}

impl StateKind {
    /// The unit reports use for this kind.
    #[must_use]
    pub fn display_unit(self) -> DisplayUnit {
        match self {
            Self::Misalignment | Self::InstallationAngle => DisplayUnit::Arcsec,
            Self::ScaleFactor => DisplayUnit::Ppm,
            Self::Bias => DisplayUnit::DegPerHour,
        }
    }

    /// The SI unit symbol.
    #[must_use]
    pub fn si_unit(self) -> &'static str {
        match self {
            Self::Misalignment | Self::InstallationAngle => "rad",
            Self::ScaleFactor => "1",
            Self::Bias => "rad/s",
        }
    }
}

/// All 15 states in the order of Eq. 18.
pub const ALL_STATES: [State; N_STATES] = [
    State::PhiX,
    State::PhiY,
    State::PhiZ,
    State::KX,
    State::KY,
    State::KZ,
    State::Kg0X,
    State::Kg0Y,
    State::Kg0Z,
    State::DSx,
    State::DSy,
    State::DSz,
    State::DOx,
    State::DOy,
    State::DOz,
];

/// The ASCII names, identical in analysis files, JSON and CSV.
pub const STATE_NAMES: [&str; N_STATES] = [
    "phi_x", "phi_y", "phi_z", "k_x", "k_y", "k_z", "kg0_x", "kg0_y", "kg0_z", "d_sx", "d_sy",
    "d_sz", "d_ox", "d_oy", "d_oz",
];

const NAME_LIST: &str =
    "phi_x phi_y phi_z k_x k_y k_z kg0_x kg0_y kg0_z d_sx d_sy d_sz d_ox d_oy d_oz";

/// The names of the two measured outputs (Eq. 19, read as [ΔIx, ΔIz]).
pub const OUTPUT_NAMES: [&str; N_OUTPUTS] = ["dIx", "dIz"];

impl State {
    /// Position in X (Eq. 18), 0-based.
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }

    /// The state at position `i` of Eq. 18.
    #[must_use]
    pub fn from_index(i: usize) -> Option<Self> {
        ALL_STATES.get(i).copied()
    }

    /// The ASCII name (`phi_y`, `kg0_x`, `d_ox`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        STATE_NAMES[self.index()]
    }

    /// The symbol as the paper writes it (Unicode).
    #[must_use]
    pub fn symbol(self) -> &'static str {
        [
            "φx", "φy", "φz", "kx", "ky", "kz", "kg0x", "kg0y", "kg0z", "Δsx", "Δsy", "Δsz", "Δox",
            "Δoy", "Δoz",
        ][self.index()]
    }

    /// Parse an ASCII name.
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] when `name` is not one of [`STATE_NAMES`].
    pub fn from_name(name: &str) -> Result<Self, ModelError> {
        STATE_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| ALL_STATES[i])
            .ok_or_else(|| ModelError::UnknownState {
                name: name.to_owned(),
                expected: NAME_LIST,
            })
    }

    /// What kind of quantity this is.
    #[must_use]
    pub fn kind(self) -> StateKind {
        match self.index() {
            0..=2 => StateKind::Misalignment,
            3..=5 => StateKind::ScaleFactor,
            6..=8 => StateKind::Bias,
            _ => StateKind::InstallationAngle,
        }
    }

    /// Whether this is one of the three misalignments (a state with dynamics).
    #[must_use]
    pub fn is_dynamic(self) -> bool {
        self.index() < N_DYNAMIC
    }
}

impl std::fmt::Display for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An ordered subset of the 15 states (always kept in the order of Eq. 18).
///
/// Dropping a state from the subset removes its row and column from F, its column from H:
/// the state is assumed to be exactly zero (or exactly known).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StateSet {
    mask: u16,
}

impl StateSet {
    /// All 15 states.
    #[must_use]
    pub fn all() -> Self {
        Self {
            mask: (1 << N_STATES) - 1,
        }
    }

    /// A subset from a list of states.
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] for an empty list or a repeated state.
    pub fn from_states(states: &[State]) -> Result<Self, ModelError> {
        let mut mask = 0u16;
        for s in states {
            let bit = 1 << s.index();
            if mask & bit != 0 {
                return Err(ModelError::InvalidSubset {
                    reason: format!("`{}` is listed twice", s.name()),
                });
            }
            mask |= bit;
        }
        if mask == 0 {
            return Err(ModelError::InvalidSubset {
                reason: "no state selected".into(),
            });
        }
        Ok(Self { mask })
    }

    /// A subset from ASCII names.
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] or [`ModelError::InvalidSubset`].
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, ModelError> {
        let states = names
            .iter()
            .map(|n| State::from_name(n.as_ref()))
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_states(&states)
    }

    /// All states except the listed ones.
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] if nothing is left.
    pub fn without(self, drop: &[State]) -> Result<Self, ModelError> {
        let mut mask = self.mask;
        for s in drop {
            mask &= !(1 << s.index());
        }
        if mask == 0 {
            return Err(ModelError::InvalidSubset {
                reason: "dropping these states leaves none".into(),
            });
        }
        Ok(Self { mask })
    }

    /// Whether `s` is in the set.
    #[must_use]
    pub fn contains(self, s: State) -> bool {
        self.mask & (1 << s.index()) != 0
    }

    /// Number of states in the set.
    #[must_use]
    pub fn len(self) -> usize {
        self.mask.count_ones() as usize
    }

    /// Never true for a constructed set (kept for API symmetry with collections).
    #[must_use]
    pub fn is_empty(self) -> bool {
        self.mask == 0
    }

    /// The states, in the order of Eq. 18.
    pub fn iter(self) -> impl Iterator<Item = State> {
        ALL_STATES.into_iter().filter(move |s| self.contains(*s))
    }

    /// The full-vector indices of the states, in order.
    #[must_use]
    pub fn indices(self) -> Vec<usize> {
        self.iter().map(State::index).collect()
    }

    /// The ASCII names, in order.
    #[must_use]
    pub fn names(self) -> Vec<&'static str> {
        self.iter().map(State::name).collect()
    }

    /// The states of the full set that are not in this one.
    #[must_use]
    pub fn complement(self) -> Vec<State> {
        ALL_STATES
            .into_iter()
            .filter(|s| !self.contains(*s))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_in_order() {
        for (i, s) in ALL_STATES.iter().enumerate() {
            assert_eq!(s.index(), i);
            assert_eq!(State::from_name(s.name()).unwrap(), *s);
        }
        assert!(State::from_name("phi_w").is_err());
    }

    #[test]
    fn subsets_keep_order_and_reject_bad_input() {
        let s = StateSet::from_names(&["d_ox", "phi_x", "kg0_y"]).unwrap();
        assert_eq!(s.names(), vec!["phi_x", "kg0_y", "d_ox"]);
        assert!(StateSet::from_names::<&str>(&[]).is_err());
        assert!(StateSet::from_names(&["phi_x", "phi_x"]).is_err());
        let t = StateSet::all().without(&[State::DSx, State::DOx]).unwrap();
        assert_eq!(t.len(), 13);
        assert_eq!(t.complement(), vec![State::DSx, State::DOx]);
    }
}

/// One value per state, in the order of Eq. 18, serialised as a map from the ASCII state
/// name to the value (SI units), in that order.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StateValues(pub [f64; N_STATES]);

impl StateValues {
    /// All zero.
    #[must_use]
    pub fn zeros() -> Self {
        Self([0.0; N_STATES])
    }

    /// The value of one state.
    #[must_use]
    pub fn get(&self, s: State) -> f64 {
        self.0[s.index()]
    }

    /// Set the value of one state.
    pub fn set(&mut self, s: State, v: f64) {
        self.0[s.index()] = v;
    }
}

impl Serialize for StateValues {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(N_STATES))?;
        for (name, v) in STATE_NAMES.iter().zip(&self.0) {
            map.serialize_entry(name, v)?;
        }
        map.end()
    }
}
