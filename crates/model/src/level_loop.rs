//! The `level_loop` model: the horizontal axes held by levelling loops of finite bandwidth
//! (accelerometers driving the horizontal gimbal torquers), the platform turned about its
//! azimuth gimbal axis by the Y-gyro servo loop, the X and Z gyros in torque feedback.
//!
//! The two consistent mechanisations are the ends of this one: [`crate::caged`] is the loop
//! open (gain K = 0), [`crate::levelled`] the loop infinitely stiff (K → ∞). Derived in
//! [`crate::mechanisation`] (Eqs. M1-M9, shorthand $W = \Omega\cos L$,
//! $V = \omega + \Omega\sin L$, $s = \sin A_t$, $c = \cos A_t$, ω = ω(t) the turntable rate)
//! and [`crate::caged`] (C-a, C-b, C1-C4). Assumptions beyond those:
//!
//! (K-a) **The accelerometers.** The horizontal accelerometers sit on the platform along its
//! X and Z axes. With the specific force $(0, g, 0)$ in n (and in c) and $C_c^p = I -
//! [\varphi\times]$ (M3) they read, to first order,
//! $f_x = g\,\varphi_z + \nabla_x$ and $f_z = -g\,\varphi_x + \nabla_z$, with $\nabla$ their
//! biases. They are nulled at the **equilibrium tilt**
//!
//! $$ e_x = \nabla_z/g, \qquad e_z = -\nabla_x/g, \quad (K1) $$
//!
//! the constant tilt the `levelled` model holds (its φx, φz).
//!
//! (K-b) **The loop.** Each loop turns the platform about its own horizontal axis at a rate
//! proportional to the accelerometer that axis tilts, with gain K (1/s, time constant
//! $T = 1/K$): about X at $(K/g)\,f_z = -K(\varphi_x - e_x)$, about Z at $-(K/g)\,f_x =
//! -K(\varphi_z - e_z)$ (a first-order loop: a proportional rate command; the accelerometer
//! signals are resolved to the gimbal torquers through the azimuth angle, so the command
//! acts about the platform's axes). This rate $r$ is horizontal in p, so the Y gyro's input
//! axis sees it only through $\Delta_{oy} r_x$, $\Delta_{sy} r_z$ (second order) and the
//! azimuth loop (C2) is unchanged. The platform's rate relative to c is then the caged
//! coning (C1) plus the loop's rate:
//!
//! $$ \dot\varphi_x = -\omega\,(\varphi_z + \Delta_{oy}) - K(\varphi_x - e_x), \qquad
//!    \dot\varphi_z = \omega\,(\varphi_x + \Delta_{sy}) - K(\varphi_z - e_z), \quad (K2) $$
//! $$ \dot\varphi_y = \varphi_z\,cW - \varphi_x\,sW - k_{g0y} - k_y V + \Delta_{oy}\,cW
//!    {} - \Delta_{sy}\,sW. \quad (K3) $$
//!
//! (K-c) **The torque-to-level reading.** The X and Z gyros, in their rebalance loops,
//! measure the platform's inertial rate (M4, M5, M7), which now includes the loop's rate:
//! the currents are (C3, C4) with the tilt rate (K2) in place of (C1),
//!
//! $$ \Delta I_x = k_x cW + k_{g0x} - \varphi_y sW + \varphi_z V + \dot\varphi_x
//!    {} + \Delta_{sx}V - \Delta_{ox} sW, \quad (K4) $$
//! $$ \Delta I_z = k_z sW + k_{g0z} - \varphi_x V + \varphi_y cW + \dot\varphi_z
//!    {} + \Delta_{sz} cW - \Delta_{oz}V. \quad (K5) $$
//!
//! This is how the loop enters the measurements: the torque the levelling loop applies is
//! sensed by the horizontal gyros as the rate $-K(\varphi_h - e)$.
//!
//! # States
//! The physical tilt is $\varphi_h = e + \delta$, the equilibrium plus the **loop error**
//! $\delta = \varphi_h - e$. The model carries e in the states `phi_x`, `phi_z` (constants,
//! with the meaning they have under `levelled`: the tilt the loops hold) and δ in two
//! states of its own, `dphi_x`, `dphi_z` (dynamic):
//!
//! $$ \dot\delta_x = -\omega\,(e_z + \delta_z + \Delta_{oy}) - K\delta_x, \qquad
//!    \dot\delta_z = \omega\,(e_x + \delta_x + \Delta_{sy}) - K\delta_z, \quad (K6) $$
//!
//! with (K3)-(K5) evaluated at $\varphi_h = e + \delta$. A diagonal prior then states the
//! two things separately: the prior of `phi_x`, `phi_z` is what is known of the equilibrium
//! (the accelerometer biases over g, as under `levelled`), and the prior of `dphi_x`,
//! `dphi_z` is what is known of $\varphi(0) - e$, how far from its equilibrium the loop
//! starts (0 for a loop settled before the rotation starts; the size of the coarse-levelling
//! residual for one closed at t = 0). The physical tilt is the target `phi_x + dphi_x`.
//!
//! # The limits
//! - **K → 0** (T → ∞): (K6) is the caged coning (C1) of $\varphi_h = e + \delta$, and e
//!   enters nowhere else: the model is `caged` with $\varphi_h(0) = e + \delta(0)$, e and
//!   δ(0) not separable (one more unobservable direction per axis). With Gaussian priors the
//!   marginal of the sum has the variance $\sigma_e^2 + \sigma_\delta^2$, and since the data
//!   depend on the sum alone every other posterior equals caged's with that prior on φx, φz.
//! - **K → ∞** (T → 0): δ relaxes to the quasi-static $\delta \approx -(\omega/K)(e_z +
//!   \Delta_{oy}, \ -(e_x + \Delta_{sy}))$ within a few T, so $\varphi_h \to e$ and
//!   $\dot\varphi_h \to 0$ and (K3)-(K5) become `levelled`'s (L2)-(L4); δ(0) leaves the
//!   samples after the transient (two more unobservable directions than levelled). The
//!   departure from `levelled` is of order ωT times the tilt of the gimbal axis, and its
//!   rate of change (a reversal) is sensed directly in (K4, K5).
//!
//! Under the relabelling (M9) e turns as the tilt does ($e' = e + \theta$: the accelerometer
//! null is a physical direction), δ is unchanged, and (K2)-(K5) are unchanged term by term
//! (the loop term depends on φ − e only): the three θ directions stay unobservable.
//!
//! # Integration
//! The loop's mode decays at K, stiff against the analyses' RK4 steps when T is short. The
//! model declares [`AlignmentModel::max_step`] = T/2 and the integrator splits longer steps
//! (RK4's growth factor at KΔt = 1/2 is within 4e-4 of $e^{-1/2}$): a short time constant
//! costs integration steps, not accuracy.

use crate::caged::coning_rate;
use crate::error::ModelError;
use crate::kinematics::{Kinematics, Site, Turntable};
use crate::levelled::azimuth_rate;
use crate::mechanisation::{cross, gyro_output_errors, ideal_platform_rate};
use crate::model::{AlignmentModel, KinematicOps, KinematicScalar, Scalar};
use crate::printed;
use crate::profile::RotationProfile;
use crate::state::{Output, State};

/// Number of states: the 15 of Eq. 18 and the two loop errors.
pub const N_STATES: usize = 17;
/// Number of states with dynamics: φy and the two loop errors.
pub const N_DYNAMIC: usize = 3;
/// Number of outputs: the X and Z gyro torque-current errors.
pub const N_OUTPUTS: usize = 2;
/// Sensitivity columns that can be non-zero: φy, δx, δz, then the constants in (K3, K6):
/// e_x (φx), e_z (φz), k_y, kg0_y, Δsy, Δoy.
pub const N_ACTIVE: usize = 9;

/// The 15 states of Eq. 18 (φx, φz the equilibrium tilt e), then δx, δz.
pub const STATES: [State; N_STATES] = {
    let mut s = [State::DPhiX; N_STATES];
    let mut i = 0;
    while i < 15 {
        s[i] = printed::STATES[i];
        i += 1;
    }
    s[16] = State::DPhiZ;
    s
};
/// The outputs [ΔIx, ΔIz].
pub const OUTPUTS: [Output; N_OUTPUTS] = printed::OUTPUTS;
/// φy, δx, δz have dynamics (K3, K6).
pub const DYNAMIC: [usize; N_DYNAMIC] = [1, 15, 16];
/// φy, δx, δz, then e_x, e_z, k_y, kg0_y, Δsy, Δoy.
pub const ACTIVE: [usize; N_ACTIVE] = [1, 15, 16, 0, 2, 4, 7, 10, 13];

/// What `alignlab models` says of this model.
pub const DESCRIPTION: &str = "consistent mechanisation, levelling loops of finite bandwidth: \
                               the tilt is driven by the caged coning and pulled to the \
                               accelerometer equilibrium e (phi_x, phi_z) at the loop gain \
                               1/loop_time_constant_s, the loop error dphi = tilt − e a state; \
                               the X/Z gyros sense the loop's rate (caged at K = 0, levelled \
                               as K → ∞)";

/// The frame in which the equations hold.
pub const FRAME: &str = crate::levelled::FRAME;

/// What the gyro-axes azimuth φy + Δox is under this model (`alignlab models`).
pub const GYRO_AZIMUTH: &str = "φy + Δox, the azimuth of the X-gyro input axis: estimable for \
                                loops of practical bandwidth (the loop ties the tilt to the \
                                accelerometer equilibrium, which the currents then see; on \
                                scheme II up to time constants of about 1e4 s), \
                                prior-limited as the loop opens (the caged limit)";

/// Default loop time constant T = 1/K, s.
pub const DEFAULT_LOOP_TIME_CONSTANT_S: f64 = 10.0;

/// The loop time constants the model accepts, s: from 1 ms (the integrator then takes 2000
/// steps per second of run) to 1e12 s (the loop is then open for any run: `caged`).
pub const LOOP_TIME_CONSTANT_RANGE_S: (f64, f64) = (1e-3, 1e12);

/// Check a loop time constant against [`LOOP_TIME_CONSTANT_RANGE_S`].
///
/// # Errors
/// [`ModelError::InvalidParameter`] naming `loop_time_constant_s`.
pub fn check_time_constant(t: f64) -> Result<f64, ModelError> {
    let (lo, hi) = LOOP_TIME_CONSTANT_RANGE_S;
    if t.is_finite() && (lo..=hi).contains(&t) {
        Ok(t)
    } else {
        Err(ModelError::InvalidParameter {
            name: "loop_time_constant_s",
            value: t,
            expected: "a loop time constant from 1e-3 s to 1e12 s",
        })
    }
}

/// The level-loop mechanisation of a platform at a site, turned by a rotation profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelLoop<'a> {
    turntable: Turntable<'a>,
    /// Ω sin L, rad/s: the turntable rate is ω = V − Ω sin L.
    vertical_earth_rate: f64,
    /// The loop gain K = 1/T, 1/s.
    gain: f64,
    /// T, s.
    time_constant: f64,
}

impl<'a> LevelLoop<'a> {
    /// The level-loop model of `profile` at `site` with loop time constant `time_constant_s`
    /// (s; checked where the model kind is built, [`check_time_constant`]).
    #[must_use]
    pub fn new(site: &Site, profile: &'a RotationProfile, time_constant_s: f64) -> Self {
        Self {
            turntable: Turntable::new(site, profile),
            vertical_earth_rate: site.vertical_earth_rate(),
            gain: 1.0 / time_constant_s,
            time_constant: time_constant_s,
        }
    }

    /// The loop gain K, 1/s.
    #[must_use]
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The 15 states of Eq. 18 with the physical tilt $\varphi_h = e + \delta$ in φx, φz.
    #[inline]
    fn physical<D: Scalar>(x: &[D; N_STATES]) -> [D; 15] {
        let mut p: [D; 15] = std::array::from_fn(|i| x[i]);
        p[0] += x[15];
        p[2] += x[16];
        p
    }

    /// (K2): the tilt rates $[\dot\delta_x, \dot\delta_z]$ at the physical state `p`.
    #[inline]
    fn tilt_rate<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        p: &[D; 15],
        k: &Kinematics<K>,
    ) -> [D; 2] {
        let [cx, cz] = coning_rate(p, k, self.vertical_earth_rate);
        [cx - x[15] * self.gain, cz - x[16] * self.gain]
    }

    /// f (K3, K6), for kinematics of either scalar.
    #[inline]
    fn rates_of<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; N_DYNAMIC] {
        let p = Self::physical(x);
        let [dx, dz] = self.tilt_rate(x, &p, k);
        [azimuth_rate(&p, k), dx, dz]
    }

    /// h (K4, K5), for kinematics of either scalar.
    #[inline]
    fn outputs_of<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; N_OUTPUTS] {
        let p = Self::physical(x);
        let w = ideal_platform_rate(k);
        let coupling = cross([p[0], p[1], p[2]], w);
        let [dx, dz] = self.tilt_rate(x, &p, k);
        // (M4): the geometric term plus the tilt rate, coning and loop together.
        let zero = D::from(0.0);
        let d_omega = [dx - coupling[0], zero, dz - coupling[2]];
        let o = gyro_output_errors(&p, k, d_omega);
        [o[0], o[2]]
    }
}

impl AlignmentModel<N_STATES, N_OUTPUTS, N_DYNAMIC, N_ACTIVE> for LevelLoop<'_> {
    const STATES: [State; N_STATES] = STATES;
    const OUTPUTS: [Output; N_OUTPUTS] = OUTPUTS;
    const DYNAMIC: [usize; N_DYNAMIC] = DYNAMIC;
    const ACTIVE: [usize; N_ACTIVE] = ACTIVE;

    #[inline]
    fn turntable(&self) -> Turntable<'_> {
        self.turntable
    }

    #[inline]
    fn max_step(&self) -> f64 {
        0.5 * self.time_constant
    }

    #[inline]
    fn rates<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_DYNAMIC] {
        self.rates_of(x, k)
    }

    #[inline]
    fn outputs<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_OUTPUTS] {
        self.outputs_of(x, k)
    }

    #[inline]
    fn rates_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_DYNAMIC] {
        self.rates_of(x, k)
    }

    #[inline]
    fn outputs_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_OUTPUTS] {
        self.outputs_of(x, k)
    }
}
