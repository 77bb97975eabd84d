//! The named quantities a model can carry, and subsets and value vectors of a model's states.
//!
//! The printed model's 15 states (Eq. 18) come first, in the paper's order,
//!
//! $$ X = [\varphi_x\ \varphi_y\ \varphi_z\ k_x\ k_y\ k_z\ k_{g0x}\ k_{g0y}\ k_{g0z}\
//!        \Delta_{sx}\ \Delta_{sy}\ \Delta_{sz}\ \Delta_{ox}\ \Delta_{oy}\ \Delta_{oz}]^T \quad (18) $$
//!
//! followed by the quantities only other models carry (first-order Gauss-Markov gyro biases).
//! [`State`] is the catalogue; each model declares which of them it carries, in which order,
//! and which have dynamics ([`crate::AlignmentModel::STATES`], [`crate::AlignmentModel::DYNAMIC`]).
//! Positions in a model's state vector are the model's business: code outside the model
//! crate asks [`position`] (or a [`StateSet`] / [`StateValues`] built for the model) rather
//! than assuming an index.

use crate::error::ModelError;
use crate::units::DisplayUnit;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One named quantity a model can carry (the catalogue of every model's states).
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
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
    /// b_x, X-gyro bias instability: a first-order Gauss-Markov process.
    BX,
    /// b_y, Y-gyro bias instability: a first-order Gauss-Markov process.
    BY,
    /// b_z, Z-gyro bias instability: a first-order Gauss-Markov process.
    BZ,
    /// δφx, the levelling loop's error about X: the tilt φx minus its accelerometer
    /// equilibrium ([`crate::level_loop`]).
    #[serde(rename = "dphi_x")]
    DPhiX,
    /// δφz, the levelling loop's error about Z ([`crate::level_loop`]).
    #[serde(rename = "dphi_z")]
    DPhiZ,
}

/// What kind of quantity a state is; decides its display unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, JsonSchema)]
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

/// Every quantity of the catalogue, in catalogue order.
const CATALOGUE: [State; 20] = [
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
    State::BX,
    State::BY,
    State::BZ,
    State::DPhiX,
    State::DPhiZ,
];

/// One measured output a model can have.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize, JsonSchema,
)]
pub enum Output {
    /// ΔIx, the X gyro's torque-current error (as a rate, rad/s).
    #[serde(rename = "dIx")]
    DIx,
    /// ΔIz, the Z gyro's torque-current error (as a rate, rad/s).
    #[serde(rename = "dIz")]
    DIz,
}

impl Output {
    /// The ASCII name used in files, JSON and CSV (`dIx`, `dIz`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::DIx => "dIx",
            Self::DIz => "dIz",
        }
    }

    /// The symbol as the paper writes it.
    #[must_use]
    pub fn symbol(self) -> &'static str {
        match self {
            Self::DIx => "ΔIx",
            Self::DIz => "ΔIz",
        }
    }

    /// The SI unit of the output (torque currents are expressed as the rates they command).
    #[must_use]
    pub fn si_unit(self) -> &'static str {
        match self {
            Self::DIx | Self::DIz => "rad/s",
        }
    }
}

impl std::fmt::Display for Output {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The default a-priori 1σ of a state (SI), for every analysis that needs a prior and is not
/// given one: φx, φz 10′ (after coarse levelling), φy 1° (coarse azimuth), scale factors
/// 200 ppm, biases 0.1 °/h, installation angles 5′, bias instability 0.01 °/h, the level
/// loop's initial error from its equilibrium 1′ (a loop settled before the rotation) — a
/// navigation-grade platform before calibration. The paper states no prior; the analysis
/// files state theirs.
#[must_use]
pub fn default_prior_sigma(s: State) -> f64 {
    use crate::units::{ARCMIN, DEG, DEG_PER_H};
    match s {
        State::PhiX | State::PhiZ => 10.0 * ARCMIN,
        State::PhiY => DEG,
        State::KX | State::KY | State::KZ => 2e-4,
        State::Kg0X | State::Kg0Y | State::Kg0Z => 0.1 * DEG_PER_H,
        State::DSx | State::DSy | State::DSz | State::DOx | State::DOy | State::DOz => 5.0 * ARCMIN,
        State::BX | State::BY | State::BZ => 0.01 * DEG_PER_H,
        State::DPhiX | State::DPhiZ => ARCMIN,
    }
}

/// The position of `state` in a model's state list `states`, if the model carries it.
#[must_use]
pub fn position(states: &[State], state: State) -> Option<usize> {
    states.iter().position(|s| *s == state)
}

/// The names of `states`, space-separated (for error messages).
#[must_use]
pub fn name_list(states: &[State]) -> String {
    states
        .iter()
        .map(|s| s.name())
        .collect::<Vec<_>>()
        .join(" ")
}

impl State {
    /// Every quantity any model can carry, in catalogue order (not a model's state list:
    /// ask the model for that).
    #[must_use]
    pub fn catalogue() -> &'static [State] {
        &CATALOGUE
    }

    /// Position in the catalogue (the bit of a [`StateSet`]); not a model position.
    fn catalogue_index(self) -> usize {
        self as usize
    }

    /// The ASCII name (`phi_y`, `kg0_x`, `d_ox`, ...).
    #[must_use]
    pub fn name(self) -> &'static str {
        [
            "phi_x", "phi_y", "phi_z", "k_x", "k_y", "k_z", "kg0_x", "kg0_y", "kg0_z", "d_sx",
            "d_sy", "d_sz", "d_ox", "d_oy", "d_oz", "b_x", "b_y", "b_z", "dphi_x", "dphi_z",
        ][self.catalogue_index()]
    }

    /// The symbol as the paper writes it (Unicode).
    #[must_use]
    pub fn symbol(self) -> &'static str {
        [
            "φx", "φy", "φz", "kx", "ky", "kz", "kg0x", "kg0y", "kg0z", "Δsx", "Δsy", "Δsz", "Δox",
            "Δoy", "Δoz", "bx", "by", "bz", "δφx", "δφz",
        ][self.catalogue_index()]
    }

    /// Parse an ASCII name among the states of one model.
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] when `name` is not one of `states`, with their names.
    pub fn from_name_in(name: &str, states: &[State]) -> Result<Self, ModelError> {
        states
            .iter()
            .find(|s| s.name() == name)
            .copied()
            .ok_or_else(|| ModelError::UnknownState {
                name: name.to_owned(),
                expected: name_list(states),
            })
    }

    /// What kind of quantity this is.
    #[must_use]
    pub fn kind(self) -> StateKind {
        match self {
            Self::PhiX | Self::PhiY | Self::PhiZ | Self::DPhiX | Self::DPhiZ => {
                StateKind::Misalignment
            }
            Self::KX | Self::KY | Self::KZ => StateKind::ScaleFactor,
            Self::Kg0X | Self::Kg0Y | Self::Kg0Z | Self::BX | Self::BY | Self::BZ => {
                StateKind::Bias
            }
            Self::DSx | Self::DSy | Self::DSz | Self::DOx | Self::DOy | Self::DOz => {
                StateKind::InstallationAngle
            }
        }
    }

    /// Whether this is one of the three platform misalignments.
    #[must_use]
    pub fn is_misalignment(self) -> bool {
        self.kind() == StateKind::Misalignment
    }
}

impl std::fmt::Display for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// An ordered subset of one model's states (kept in the model's order).
///
/// Dropping a state from the subset removes its row and column from F, its column from H:
/// the state is assumed to be exactly zero (or exactly known).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct StateSet {
    /// The model's state list, in order.
    states: &'static [State],
    /// Bit i set: catalogue entry i is in the subset.
    mask: u32,
}

impl StateSet {
    /// All states of a model whose state list is `states`.
    #[must_use]
    pub fn all(states: &'static [State]) -> Self {
        let mask = states.iter().fold(0, |m, s| m | bit(*s));
        Self { states, mask }
    }

    /// A subset of the model's `states` from a list of them.
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] for an empty list, a repeated state, or a state the
    /// model does not carry.
    pub fn from_states(states: &'static [State], chosen: &[State]) -> Result<Self, ModelError> {
        let mut mask = 0u32;
        for s in chosen {
            if position(states, *s).is_none() {
                return Err(ModelError::InvalidSubset {
                    reason: format!("`{}` is not a state of this model", s.name()),
                });
            }
            if mask & bit(*s) != 0 {
                return Err(ModelError::InvalidSubset {
                    reason: format!("`{}` is listed twice", s.name()),
                });
            }
            mask |= bit(*s);
        }
        if mask == 0 {
            return Err(ModelError::InvalidSubset {
                reason: "no state selected".into(),
            });
        }
        Ok(Self { states, mask })
    }

    /// A subset of the model's `states` from ASCII names.
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] or [`ModelError::InvalidSubset`].
    pub fn from_names<S: AsRef<str>>(
        states: &'static [State],
        names: &[S],
    ) -> Result<Self, ModelError> {
        let chosen = names
            .iter()
            .map(|n| State::from_name_in(n.as_ref(), states))
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_states(states, &chosen)
    }

    /// All states except the listed ones.
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] if nothing is left.
    pub fn without(self, drop: &[State]) -> Result<Self, ModelError> {
        let mut mask = self.mask;
        for s in drop {
            mask &= !bit(*s);
        }
        if mask == 0 {
            return Err(ModelError::InvalidSubset {
                reason: "dropping these states leaves none".into(),
            });
        }
        Ok(Self {
            states: self.states,
            mask,
        })
    }

    /// The model's full state list this is a subset of.
    #[must_use]
    pub fn model_states(self) -> &'static [State] {
        self.states
    }

    /// Whether `s` is in the set.
    #[must_use]
    pub fn contains(self, s: State) -> bool {
        self.mask & bit(s) != 0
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

    /// The states, in the model's order.
    pub fn iter(self) -> impl Iterator<Item = State> {
        self.states
            .iter()
            .copied()
            .filter(move |s| self.contains(*s))
    }

    /// The positions of the states in the model's state vector, in order.
    #[must_use]
    pub fn indices(self) -> Vec<usize> {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| self.contains(**s))
            .map(|(i, _)| i)
            .collect()
    }

    /// Whether the state at model position `i` is in the set.
    #[must_use]
    pub fn contains_position(self, i: usize) -> bool {
        self.states.get(i).is_some_and(|s| self.contains(*s))
    }

    /// The ASCII names, in order.
    #[must_use]
    pub fn names(self) -> Vec<&'static str> {
        self.iter().map(State::name).collect()
    }

    /// The model's states that are not in this set.
    #[must_use]
    pub fn complement(self) -> Vec<State> {
        self.states
            .iter()
            .copied()
            .filter(|s| !self.contains(*s))
            .collect()
    }
}

fn bit(s: State) -> u32 {
    1 << s.catalogue_index()
}

/// One value per state of a model, in the model's order, serialised as a map from the ASCII
/// state name to the value (SI units), in that order.
#[derive(Clone, Debug, PartialEq)]
pub struct StateValues {
    states: &'static [State],
    values: Vec<f64>,
}

impl StateValues {
    /// All zero, for a model whose state list is `states`.
    #[must_use]
    pub fn zeros(states: &'static [State]) -> Self {
        Self {
            states,
            values: vec![0.0; states.len()],
        }
    }

    /// The values `values` of the model's `states`, in order.
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] when the lengths differ.
    pub fn new(states: &'static [State], values: Vec<f64>) -> Result<Self, ModelError> {
        if values.len() != states.len() {
            return Err(ModelError::InvalidSubset {
                reason: format!(
                    "{} values for a model of {} states",
                    values.len(),
                    states.len()
                ),
            });
        }
        Ok(Self { states, values })
    }

    /// The model's state list.
    #[must_use]
    pub fn states(&self) -> &'static [State] {
        self.states
    }

    /// The value of one state, if the model carries it.
    #[must_use]
    pub fn get(&self, s: State) -> Option<f64> {
        position(self.states, s).map(|i| self.values[i])
    }

    /// Set the value of one state.
    ///
    /// # Errors
    /// [`ModelError::UnknownState`] when the model does not carry `s`.
    pub fn set(&mut self, s: State, v: f64) -> Result<(), ModelError> {
        let i = position(self.states, s).ok_or_else(|| ModelError::UnknownState {
            name: s.name().to_owned(),
            expected: name_list(self.states),
        })?;
        self.values[i] = v;
        Ok(())
    }

    /// The values in the model's order.
    #[must_use]
    pub fn as_slice(&self) -> &[f64] {
        &self.values
    }

    /// The values in the model's order, mutable.
    #[must_use]
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.values
    }

    /// (state, value) pairs in the model's order.
    pub fn iter(&self) -> impl Iterator<Item = (State, f64)> + '_ {
        self.states.iter().copied().zip(self.values.iter().copied())
    }

    /// The values as a fixed-size array (the size of the model's state vector).
    ///
    /// # Errors
    /// [`ModelError::InvalidSubset`] when `N` is not the number of states.
    pub fn to_array<const N: usize>(&self) -> Result<[f64; N], ModelError> {
        <[f64; N]>::try_from(self.values.as_slice()).map_err(|_| ModelError::InvalidSubset {
            reason: format!(
                "{} values where the model has {N} states",
                self.values.len()
            ),
        })
    }
}

impl Serialize for StateValues {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut map = serializer.serialize_map(Some(self.values.len()))?;
        for (s, v) in self.iter() {
            map.serialize_entry(s.name(), &v)?;
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::printed::STATES;

    #[test]
    fn names_round_trip_in_order() {
        for s in State::catalogue() {
            assert_eq!(
                State::from_name_in(s.name(), State::catalogue()).unwrap(),
                *s
            );
        }
        assert!(State::from_name_in("phi_w", &STATES).is_err());
        assert!(State::from_name_in("b_x", &STATES).is_err());
    }

    #[test]
    fn subsets_keep_order_and_reject_bad_input() {
        let s = StateSet::from_names(&STATES, &["d_ox", "phi_x", "kg0_y"]).unwrap();
        assert_eq!(s.names(), vec!["phi_x", "kg0_y", "d_ox"]);
        assert_eq!(s.indices(), vec![0, 7, 12]);
        assert!(StateSet::from_names::<&str>(&STATES, &[]).is_err());
        assert!(StateSet::from_names(&STATES, &["phi_x", "phi_x"]).is_err());
        assert!(StateSet::from_states(&STATES, &[State::BX]).is_err());
        let t = StateSet::all(&STATES)
            .without(&[State::DSx, State::DOx])
            .unwrap();
        assert_eq!(t.len(), 13);
        assert_eq!(t.complement(), vec![State::DSx, State::DOx]);
    }

    #[test]
    fn values_are_keyed_by_the_models_states() {
        let mut v = StateValues::zeros(&STATES);
        v.set(State::DOz, 2.0).unwrap();
        assert_eq!(v.get(State::DOz), Some(2.0));
        assert_eq!(v.get(State::BX), None);
        assert!(v.set(State::BY, 1.0).is_err());
        assert_eq!(v.to_array::<15>().unwrap()[14], 2.0);
        assert!(v.to_array::<16>().is_err());
    }
}
