//! Where the platform stands and how it is turned: the one place that computes the rotation
//! kinematics of a time.
//!
//! With Ω the earth rate, L the latitude, ω(t) the commanded azimuth rate and
//! $A_t = \int_0^t\omega\,d\tau$ the platform azimuth (Eq. 1), every model sees
//!
//! $$ W = \Omega\cos L, \qquad V = \omega(t) + \Omega\sin L, \qquad s = \sin A_t, \qquad
//!    c = \cos A_t \quad (3) $$
//!
//! [`Turntable`] holds the site and the profile with W and Ω sin L computed once, and gives
//! [`Kinematics`] at a time exactly ([`Turntable::at`]) or, next to a time whose kinematics
//! are known, by angle addition ([`Turntable::near`]) — the cheap midpoint of an RK4 step.

use crate::error::ModelError;
use crate::profile::RotationProfile;
use crate::units::EARTH_RATE;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Where the platform stands: the latitude decides the earth-rate components.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Site {
    latitude: f64,
    earth_rate: f64,
}

impl Site {
    /// A site at `latitude` (rad), with the standard earth rate.
    ///
    /// # Errors
    /// A latitude outside [-π/2, π/2] or not finite.
    pub fn new(latitude: f64) -> Result<Self, ModelError> {
        Self::with_earth_rate(latitude, EARTH_RATE)
    }

    /// A site with a stated earth rate (rad/s), for studies of the rate's effect.
    ///
    /// # Errors
    /// A latitude outside [-π/2, π/2], or an earth rate that is not finite, negative or
    /// above 1 rad/s (10⁴ times the Earth's: squares and products of it stay finite).
    pub fn with_earth_rate(latitude: f64, earth_rate: f64) -> Result<Self, ModelError> {
        if !(latitude.is_finite() && latitude.abs() <= std::f64::consts::FRAC_PI_2) {
            return Err(ModelError::InvalidParameter {
                name: "latitude",
                value: latitude,
                expected: "a latitude within ±90°",
            });
        }
        if !(earth_rate.is_finite() && (0.0..=1.0).contains(&earth_rate)) {
            return Err(ModelError::InvalidParameter {
                name: "earth_rate",
                value: earth_rate,
                expected: "a rate in [0, 1] rad/s",
            });
        }
        Ok(Self {
            latitude,
            earth_rate,
        })
    }

    /// Latitude L, rad.
    #[must_use]
    pub fn latitude(&self) -> f64 {
        self.latitude
    }

    /// Earth rate Ω, rad/s.
    #[must_use]
    pub fn earth_rate(&self) -> f64 {
        self.earth_rate
    }

    /// Horizontal (north) earth rate W = Ω cos L (Eq. 3).
    #[must_use]
    pub fn horizontal_earth_rate(&self) -> f64 {
        self.earth_rate * self.latitude.cos()
    }

    /// Vertical earth rate Ω sin L (Eq. 3).
    #[must_use]
    pub fn vertical_earth_rate(&self) -> f64 {
        self.earth_rate * self.latitude.sin()
    }
}

/// The time-dependent quantities of the model at one instant.
///
/// The scalar K is f64 everywhere except where derivatives with respect to the rotation
/// itself are wanted (rotation-profile design differentiates f and h with respect to
/// s, c and V): there K is a dual number, see [`AlignmentModel::rates_at`](crate::AlignmentModel::rates_at).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics<K = f64> {
    /// s = sin A_t.
    pub sin_azimuth: K,
    /// c = cos A_t.
    pub cos_azimuth: K,
    /// W = Ω cos L, rad/s.
    pub horizontal_earth_rate: K,
    /// V = ω(t) + Ω sin L: the platform's rate about its vertical axis, rad/s.
    pub vertical_rate: K,
}

impl Kinematics {
    /// The same kinematics with every entry as the scalar D (no derivative parts).
    #[must_use]
    pub fn lift<D: crate::model::Scalar>(&self) -> Kinematics<D> {
        Kinematics {
            sin_azimuth: D::from(self.sin_azimuth),
            cos_azimuth: D::from(self.cos_azimuth),
            horizontal_earth_rate: D::from(self.horizontal_earth_rate),
            vertical_rate: D::from(self.vertical_rate),
        }
    }

    /// The kinematics of `profile` at `site` and time `t` (s).
    #[must_use]
    pub fn at(site: &Site, profile: &RotationProfile, t: f64) -> Self {
        let a = profile.azimuth(t);
        let (s, c) = a.sin_cos();
        Self {
            sin_azimuth: s,
            cos_azimuth: c,
            horizontal_earth_rate: site.horizontal_earth_rate(),
            vertical_rate: profile.rate(t) + site.vertical_earth_rate(),
        }
    }
}

/// A site and a rotation profile, with the site's earth-rate components computed once.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Turntable<'a> {
    profile: &'a RotationProfile,
    /// W = Ω cos L.
    horizontal_earth_rate: f64,
    /// Ω sin L.
    vertical_earth_rate: f64,
}

impl<'a> Turntable<'a> {
    /// `profile` turning the platform at `site`.
    #[must_use]
    pub fn new(site: &Site, profile: &'a RotationProfile) -> Self {
        Self {
            profile,
            horizontal_earth_rate: site.horizontal_earth_rate(),
            vertical_earth_rate: site.vertical_earth_rate(),
        }
    }

    /// The rotation profile.
    #[must_use]
    pub fn profile(&self) -> &'a RotationProfile {
        self.profile
    }

    /// The kinematics at `t`, s (the same numbers as [`Kinematics::at`], bit for bit).
    #[inline]
    #[must_use]
    pub fn at(&self, t: f64) -> Kinematics {
        let (s, c) = self.profile.azimuth(t).sin_cos();
        Kinematics {
            sin_azimuth: s,
            cos_azimuth: c,
            horizontal_earth_rate: self.horizontal_earth_rate,
            vertical_rate: self.profile.rate(t) + self.vertical_earth_rate,
        }
    }

    /// The kinematics at `t`, near a time whose kinematics `k0` and azimuth `a0` are known:
    /// sin and cos of A(t) by the angle-addition formulas with a Taylor series of the small
    /// increment δ = A(t) − a0, saving one `sin_cos`. Through δ⁸ the series' first omitted
    /// term is δ⁹/9! < 1e-20 for |δ| ≤ 0.05 rad, below round-off; larger increments fall
    /// back to [`Turntable::at`].
    #[inline]
    #[must_use]
    pub fn near(&self, k0: &Kinematics, a0: f64, t: f64) -> Kinematics {
        let d = self.profile.azimuth(t) - a0;
        if d.abs() > 0.05 {
            return self.at(t);
        }
        let d2 = d * d;
        let sd = d * (1.0 - d2 / 6.0 * (1.0 - d2 / 20.0 * (1.0 - d2 / 42.0)));
        let cd = 1.0 - d2 / 2.0 * (1.0 - d2 / 12.0 * (1.0 - d2 / 30.0 * (1.0 - d2 / 56.0)));
        Kinematics {
            sin_azimuth: k0.sin_azimuth * cd + k0.cos_azimuth * sd,
            cos_azimuth: k0.cos_azimuth * cd - k0.sin_azimuth * sd,
            horizontal_earth_rate: self.horizontal_earth_rate,
            vertical_rate: self.profile.rate(t) + self.vertical_earth_rate,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The cached kinematics are the site's and profile's, bit for bit.
        #[test]
        fn turntable_equals_direct_kinematics(
            lat in -1.5..1.5f64,
            w0 in -0.05..0.05f64,
            a in -1e-3..1e-3f64,
            t in 0.0..1e4f64,
        ) {
            let site = Site::new(lat).unwrap();
            let p = RotationProfile::ramp(w0, a).unwrap();
            prop_assert_eq!(Turntable::new(&site, &p).at(t), Kinematics::at(&site, &p, t));
        }

        /// Angle addition agrees with sin_cos to round-off.
        #[test]
        fn near_equals_at(t in 0.0..360.0f64, h in 0.0..2.0f64) {
            let site = Site::new(0.7).unwrap();
            let p = RotationProfile::scheme_ii();
            let tt = Turntable::new(&site, &p);
            let k0 = tt.at(t);
            let (a, b) = (tt.near(&k0, p.azimuth(t), t + h), tt.at(t + h));
            prop_assert!((a.sin_azimuth - b.sin_azimuth).abs() < 1e-15);
            prop_assert!((a.cos_azimuth - b.cos_azimuth).abs() < 1e-15);
            prop_assert_eq!(a.vertical_rate, b.vertical_rate);
        }
    }
}
