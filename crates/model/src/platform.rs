//! The platform error model of the paper's Section 2.2, exactly as printed.
//!
//! Shorthand (NOTES): $W = \Omega\cos L$, $V = \omega(t) + \Omega\sin L$, $s = \sin A_t$,
//! $c = \cos A_t$, with Ω the earth rate, L the latitude and $A_t$ the platform azimuth.
//!
//! Dynamics (the three misalignments; the 12 coefficients are constant, Eq. 17):
//!
//! $$ \dot\varphi_x = \varphi_z V + \varphi_y s W \quad (9) $$
//! $$ \dot\varphi_z = \varphi_y c W - \varphi_x V \quad (10) $$
//! $$ \dot\varphi_y = k_{g0y} - \Delta_{oy} c W - \Delta_{oy}\varphi_y s W + \varphi_z c W \\
//!    {} - \varphi_x s W + \Delta_{sy}\varphi_y c W - \Delta_{sy} s W
//!    {} + k_y(-\Delta_{oy} c W + V - \Delta_{sy} s W) \quad (12) $$
//!
//! Measurements, the X and Z gyro torque-current errors (as rates):
//!
//! $$ \Delta I_x = \varphi_z V + \varphi_y s W + \Delta_{sx} V - \Delta_{ox}(\varphi_y c W - s W)
//!    \\ {} + k_x\big(c W + \varphi_y s W + \Delta_{sx} V - \Delta_{ox}(\varphi_y c W - s W)\big)
//!    \\ {} + k_{g0x} \quad (14) $$
//!
//! $$ \Delta I_z = \Delta_{sz} c W + \Delta_{sz}\varphi_y s W - \Delta_{oz} V + \varphi_y c W
//!    \\ {} - \varphi_x V + k_z(\Delta_{sz} c W - \Delta_{oz} V + \varphi_y c W - s W) + k_{g0z}
//!    \quad (16) $$
//!
//! # How the printed inconsistencies are resolved (once, here)
//! - Eq. 19 prints $h = [\Delta I_x\ \Delta I_y]$; the measured gyros are X and Z, so
//!   $h = [\Delta I_x\ \Delta I_z]$.
//! - Eq. 11 is garbled; Eq. 12 is used.
//! - Eq. 8's matrix gives $\dot\varphi_y$ a term $-\varphi_z c W$, and Eq. 6 disagrees with Eq. 2
//!   in the same place; Eq. 12 and the appendix ($F_{2,3} = +\cos A\,\Omega\cos L$) use
//!   $+\varphi_z c W$, which is what the paper's numbers come from: $+\varphi_z c W$ is used.
//! - Eq. 15 has $-\Delta_{oz}$ where Eq. 7 has $+\Delta_{oz}$; Eq. 16 (the error equation the
//!   paper differentiates) is used as printed, $-\Delta_{oz} V$.
//! - Eqs. 13-16 write $\omega_0$ and $\omega(t)$ for the same commanded rate: both are ω(t).
//! - Every equation is used to the order printed: products such as $k_y\Delta_{oy}$ are kept
//!   where printed and not added where not printed.
//!
//! The Jacobians $F = \partial f/\partial X$ and $H = \partial h/\partial X$ come from
//! forward-mode automatic differentiation (num-dual) of the same generic functions, so they
//! cannot drift from f and h.

use crate::error::ModelError;
use crate::profile::RotationProfile;
use crate::state::{N_DYNAMIC, N_OUTPUTS, N_STATES, State};
use crate::units::EARTH_RATE;
use nalgebra::SMatrix;
use num_dual::{DualNum, DualSVec64};
use serde::{Deserialize, Serialize};

/// The scalar the model is generic over: f64, or a dual number for derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// Where the platform stands: the latitude decides the earth-rate components.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// s = sin A_t.
    pub sin_azimuth: f64,
    /// c = cos A_t.
    pub cos_azimuth: f64,
    /// W = Ω cos L, rad/s.
    pub horizontal_earth_rate: f64,
    /// V = ω(t) + Ω sin L: the platform's rate about its vertical axis, rad/s.
    pub vertical_rate: f64,
}

impl Kinematics {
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

/// $f(X)$: the misalignment rates $[\dot\varphi_x, \dot\varphi_y, \dot\varphi_z]$
/// (Eqs. 9, 12, 10, in the state order of Eq. 18).
#[must_use]
pub fn misalignment_rate<D: Scalar>(x: &[D; N_STATES], k: &Kinematics) -> [D; N_DYNAMIC] {
    let [
        phi_x,
        phi_y,
        phi_z,
        _k_x,
        k_y,
        _k_z,
        _kg0_x,
        kg0_y,
        _kg0_z,
        _d_sx,
        d_sy,
        _d_sz,
        _d_ox,
        d_oy,
        _d_oz,
    ] = *x;
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    // Eq. 9
    let dphi_x = phi_z * v + phi_y * sw;
    // Eq. 10
    let dphi_z = phi_y * cw - phi_x * v;
    // Eq. 12 (with +φz cW, see the module docs)
    let dphi_y = kg0_y - d_oy * cw - d_oy * phi_y * sw + phi_z * cw - phi_x * sw
        + d_sy * phi_y * cw
        - d_sy * sw
        + k_y * (-(d_oy * cw) + v - d_sy * sw);
    [dphi_x, dphi_y, dphi_z]
}

/// $h(X)$: the X and Z gyro current errors $[\Delta I_x, \Delta I_z]$ as rates (Eqs. 14, 16).
#[must_use]
pub fn current_error<D: Scalar>(x: &[D; N_STATES], k: &Kinematics) -> [D; N_OUTPUTS] {
    let [
        phi_x,
        phi_y,
        phi_z,
        k_x,
        _k_y,
        k_z,
        kg0_x,
        _kg0_y,
        kg0_z,
        d_sx,
        _d_sy,
        d_sz,
        d_ox,
        _d_oy,
        d_oz,
    ] = *x;
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    // Eq. 14
    let ox_term = d_ox * (phi_y * cw - sw);
    let d_ix = phi_z * v + phi_y * sw + d_sx * v - ox_term
        + k_x * (phi_y * sw + d_sx * v - ox_term + cw)
        + kg0_x;
    // Eq. 16
    let d_iz = d_sz * cw + d_sz * phi_y * sw - d_oz * v + phi_y * cw - phi_x * v
        + k_z * (d_sz * cw - d_oz * v + phi_y * cw - sw)
        + kg0_z;
    [d_ix, d_iz]
}

/// The model linearised at one point and time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization {
    /// f(X) at the point.
    pub f: [f64; N_DYNAMIC],
    /// h(X) at the point.
    pub h: [f64; N_OUTPUTS],
    /// The non-zero rows of F = ∂f/∂X (rows φx, φy, φz; the coefficient rows are zero).
    pub df: SMatrix<f64, N_DYNAMIC, N_STATES>,
    /// H = ∂h/∂X.
    pub dh: SMatrix<f64, N_OUTPUTS, N_STATES>,
}

/// f, h and their Jacobians at `x` by forward-mode automatic differentiation.
#[must_use]
pub fn linearize(x: &[f64; N_STATES], k: &Kinematics) -> Linearization {
    type D = DualSVec64<N_STATES>;
    let xd: [D; N_STATES] = std::array::from_fn(|i| D::from_re(x[i]).derivative(i));
    let fd = misalignment_rate(&xd, k);
    let hd = current_error(&xd, k);
    let mut df = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
    let mut dh = SMatrix::<f64, N_OUTPUTS, N_STATES>::zeros();
    let row = |d: &D| -> [f64; N_STATES] {
        let v = d
            .eps
            .unwrap_generic(nalgebra::Const::<N_STATES>, nalgebra::U1);
        std::array::from_fn(|j| v[j])
    };
    for (i, d) in fd.iter().enumerate() {
        for (j, v) in row(d).into_iter().enumerate() {
            df[(i, j)] = v;
        }
    }
    for (i, d) in hd.iter().enumerate() {
        for (j, v) in row(d).into_iter().enumerate() {
            dh[(i, j)] = v;
        }
    }
    Linearization {
        f: fd.map(|d| d.re),
        h: hd.map(|d| d.re),
        df,
        dh,
    }
}

/// A platform on a stationary base at a site, turned by a rotation profile.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlatformModel {
    /// Where the platform stands.
    pub site: Site,
    /// How it is turned about its azimuth axis.
    pub profile: RotationProfile,
}

impl PlatformModel {
    /// The model of `profile` at `site`.
    #[must_use]
    pub fn new(site: Site, profile: RotationProfile) -> Self {
        Self { site, profile }
    }

    /// Kinematics at time `t`.
    #[must_use]
    pub fn kinematics(&self, t: f64) -> Kinematics {
        Kinematics::at(&self.site, &self.profile, t)
    }

    /// f(X, t): misalignment rates.
    #[must_use]
    pub fn misalignment_rate<D: Scalar>(&self, x: &[D; N_STATES], t: f64) -> [D; N_DYNAMIC] {
        misalignment_rate(x, &self.kinematics(t))
    }

    /// h(X, t): gyro current errors.
    #[must_use]
    pub fn current_error<D: Scalar>(&self, x: &[D; N_STATES], t: f64) -> [D; N_OUTPUTS] {
        current_error(x, &self.kinematics(t))
    }

    /// f, h, F and H at (X, t).
    #[must_use]
    pub fn linearize(&self, x: &[f64; N_STATES], t: f64) -> Linearization {
        linearize(x, &self.kinematics(t))
    }
}

/// One printed appendix entry: (row of f or h, column state, value).
pub type AppendixEntry = (usize, State, f64);

/// The appendix's printed Jacobian entries, with its shifted column indices mapped to
/// Eq. 18 (NOTES): printed F₂,₁₂ → ∂φ̇y/∂Δsy, F₂,₁₃ → ∂φ̇y/∂Δoy, H₁,₁₁ → ∂ΔIx/∂Δox,
/// H₂,₁₄ → ∂ΔIz/∂Δsz. Returned as (row state or output index, column state, value) for the
/// tests that compare them with the automatic Jacobian; every other entry is printed zero.
#[doc(hidden)]
#[must_use]
pub fn appendix_entries(
    x: &[f64; N_STATES],
    k: &Kinematics,
) -> (Vec<AppendixEntry>, Vec<AppendixEntry>) {
    let g = |s: State| x[s.index()];
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    let (phi_y, k_x, k_y, k_z) = (g(State::PhiY), g(State::KX), g(State::KY), g(State::KZ));
    let (d_sx, d_sy, d_sz) = (g(State::DSx), g(State::DSy), g(State::DSz));
    let (d_ox, d_oy, d_oz) = (g(State::DOx), g(State::DOy), g(State::DOz));
    // Rows of F: 0 = φx', 1 = φy', 2 = φz' (Eq. 17's order).
    let f = vec![
        (0, State::PhiY, sw),                              // F1,2
        (0, State::PhiZ, v),                               // F1,3
        (1, State::PhiX, -sw),                             // F2,1
        (1, State::PhiY, d_oy * (-sw) + d_sy * cw),        // F2,2 ("Δby" = Δoy, Δsy)
        (1, State::PhiZ, cw),                              // F2,3
        (1, State::KY, -d_oy * cw + v + d_sy * (-sw)),     // F2,5
        (1, State::Kg0Y, 1.0),                             // F2,8
        (1, State::DSy, phi_y * cw + (1.0 + k_y) * (-sw)), // printed F2,12
        (1, State::DOy, -(1.0 + k_y) * cw - phi_y * sw),   // printed F2,13
        (2, State::PhiX, -v),                              // F3,1
        (2, State::PhiY, cw),                              // F3,2
    ];
    let h = vec![
        (0, State::PhiY, (1.0 + k_x) * (sw - d_ox * cw)), // H1,2
        (0, State::PhiZ, v),                              // H1,3
        (
            0,
            State::KX,
            cw - phi_y * (-sw) + d_sx * v - d_ox * (phi_y * cw - sw),
        ), // H1,4
        (0, State::Kg0X, 1.0),                            // H1,7
        (0, State::DSx, (1.0 + k_x) * v),                 // H1,10
        (0, State::DOx, -(1.0 + k_x) * (phi_y * cw - sw)), // printed H1,11
        (1, State::PhiX, -v),                             // H2,1
        (1, State::PhiY, (1.0 + k_z) * cw - d_sz * (-sw)), // H2,2
        (1, State::KZ, d_sz * cw - d_oz * v + phi_y * cw - sw), // H2,6
        (1, State::Kg0Z, 1.0),                            // H2,9
        (1, State::DSz, (1.0 + k_z) * cw - phi_y * (-sw)), // printed H2,14
        (1, State::DOz, -(1.0 + k_z) * v),                // H2,15
    ];
    (f, h)
}
