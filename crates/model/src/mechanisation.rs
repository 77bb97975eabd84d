//! The mechanisation of the paper's set-up from first principles: what the gyros of a
//! levelled platform turned about its azimuth axis sense, and how the platform moves, with
//! every sign stated. The models [`crate::levelled`] and [`crate::caged`] are the two
//! readings of the set-up in which the torque currents carry information; this module holds
//! what they share.
//!
//! # Frames and the turntable (assumptions M-a to M-c)
//! (M-a) n is North-Up-East, the base is stationary, the earth rate in n is
//! $\omega_{ie}^n = (W, \Omega\sin L, 0)$ with $W = \Omega\cos L$ (Eq. 3).
//!
//! (M-b) The azimuth loop turns the platform at the commanded rate ω(t) about Up, in the
//! right-handed sense: $\omega_{nc}^c = (0, \omega, 0)$, so that the vertical rate of the
//! ideal platform frame c is $V = \omega + \Omega\sin L$ as Eq. 5 writes it. A frame turned
//! by $+A_t = \int\omega\,dt$ about y has the direction-cosine matrix
//!
//! $$ C_n^c = \begin{bmatrix} c & 0 & -s \\ 0 & 1 & 0 \\ s & 0 & c \end{bmatrix},
//!    \qquad \dot C_n^c = -[\omega_{nc}^c\times]\,C_n^c \quad (M1) $$
//!
//! (Poisson's equation, checked entry by entry). Eq. 1 prints the transpose, the matrix of
//! a frame turned by $-A_t$: its c frame turns at $-\omega$ while Eq. 5 adds $+\omega$ to the
//! earth rate. The consistent pair is either Eq. 1 with $V = \Omega\sin L - \omega$ or (M1)
//! with $V = \omega + \Omega\sin L$; the models here keep the commanded rate of Eqs. 4-5 and
//! take (M1). The inertial rate of c, and the earth rate alone, in c:
//!
//! $$ \omega_c \equiv \omega_{ic}^c = (cW,\ V,\ sW), \qquad
//!    \omega_e \equiv \omega_{ie}^c = (cW,\ \Omega\sin L,\ sW) \quad (M2) $$
//!
//! (Eq. 5 has $-sW$ in the third entry: the sign of Eq. 1.)
//!
//! (M-c) The actual platform frame p is c turned by the small rotation φ (right-handed,
//! components in c), so vectors transform as
//!
//! $$ C_c^p = I - [\varphi\times] \quad (M3) $$
//!
//! (the matrix Eq. 6 uses; Eq. 2 prints the same matrix for $C_p^c$, which is its transpose
//! only to zeroth order). The rate of p relative to c is then, to first order,
//! $\omega_{cp}^p = \dot\varphi$, and the platform's inertial rate in its own axes is
//!
//! $$ \omega_{ip}^p = C_c^p\,\omega_c + \dot\varphi = \omega_c - \varphi\times\omega_c
//!    {} + \dot\varphi. \quad (M4) $$
//!
//! This is the standard platform error equation read backwards: a platform that turns at
//! the commanded rate $\omega_c$ plus a drift ε in its own axes has
//! $\dot\varphi = \varphi\times\omega_c + \varepsilon$ — the coupling is $\varphi\times\omega$,
//! not the $\omega\times\varphi$ of Eq. 8's matrix (its rows equal $-\varphi\times\omega$).
//!
//! # The gyros (assumptions M-d, M-e)
//! (M-d) Gyro i measures the inertial rate along its input axis $u_i$ (components in p),
//! with a torque (scale-factor) error $k_i$ and a bias $k_{g0i}$ added to its output:
//!
//! $$ o_i = (1 + k_i)\,u_i\cdot\omega_{ip}^p + k_{g0i}. \quad (M5) $$
//!
//! The installation angles turn the input axes from the platform axes with the signs with
//! which Eqs. 12-16 use them (so each state means the same in every model; Eq. 7 prints the
//! Y row and $\Delta_{oz}$ with the other sign):
//!
//! $$ u_x = (1,\ \Delta_{sx},\ -\Delta_{ox}), \quad u_y = (-\Delta_{oy},\ 1,\ \Delta_{sy}),
//!    \quad u_z = (\Delta_{sz},\ -\Delta_{oz},\ 1). \quad (M6) $$
//!
//! (M-e) The X and Z gyros are in torque feedback: each is rebalanced by its own torquer,
//! the torque current is proportional to its output $o_i$, and the current converted to a
//! rate with the nominal scale factor is the measurement. The measured error is the output
//! minus what an error-free gyro on the ideal platform would give:
//!
//! $$ \Delta I_x = o_x - cW, \qquad \Delta I_z = o_z - sW. \quad (M7) $$
//!
//! The Y gyro is in the azimuth servo loop, which turns the platform until the Y gyro's
//! output equals the command $V$ (the turntable rate plus the vertical earth rate that keeps
//! c turning at ω relative to the earth):
//!
//! $$ o_y = V. \quad (M8) $$
//!
//! # What holds the horizontal axes
//! The X and Z gyros are in their own rebalance loops, so they cannot also stabilise the
//! platform: the paper says the horizontal attitude is "independent of the gyro
//! information". Something else holds it, and the physics admits two readings, each a
//! model:
//!
//! - [`crate::levelled`]: the levelling loops (accelerometers driving the horizontal gimbal
//!   motors) hold the platform level in its own axes, so the tilt is constant:
//!   $\dot\varphi_x = \dot\varphi_z = 0$.
//! - [`crate::caged`]: the horizontal gimbals are caged (locked) to the stationary base after
//!   levelling, so the platform turns about its azimuth gimbal axis, fixed in n; in the turning
//!   frame c the tilt then rotates at the turntable rate (a kinematic coupling), and the gyros
//!   sense that tilt rate.
//!
//! A third reading — the horizontal axes slaved to the X and Z gyros (servo loops nulling
//! each gyro's output against a torquing command $cW$, $sW$) — gives the standard
//! $\dot\varphi_{x,z} = (\varphi\times\omega_c + \varepsilon)_{x,z}$ with the drift
//! $\varepsilon = -e$ (e the output errors of M5): the loops turn the platform until
//! $o = $ command. Then the tilt-rate term of (M4) cancels the geometric term
//! $-\varphi\times\omega_c$ and the gyro error together, and the torque currents equal the
//! commands whatever the state: they carry no information, so that reading is not a model
//! of this set-up. The paper's Eqs. 9-10 (tilt driven by the coupling alone) with Eqs. 14,
//! 16 (currents with the geometric terms alone) mix the two: a gyro on a platform whose
//! tilt evolves also senses the tilt rate.
//!
//! # Relabelling the platform frame
//! A frame p' fixed to the platform, turned from p by a small constant θ, describes the same
//! physical platform: $\varphi' = \varphi + \theta$ (M3), every input axis
//! $u' = (I - [\theta\times])u$ (M6), so
//!
//! $$ \Delta_{sx}' = \Delta_{sx} - \theta_z,\ \Delta_{ox}' = \Delta_{ox} - \theta_y,\
//!    \Delta_{oy}' = \Delta_{oy} - \theta_z,\ \Delta_{sy}' = \Delta_{sy} - \theta_x,\
//!    \Delta_{sz}' = \Delta_{sz} - \theta_y,\ \Delta_{oz}' = \Delta_{oz} - \theta_x, \quad (M9) $$
//!
//! and the scale factors and biases are unchanged. The currents (M5, M7) are projections
//! $u\cdot\omega_{ip}$ and so cannot depend on the labelling, and $\dot\varphi' = \dot\varphi$.
//! Both models are written to first order in the error states (products of two small
//! quantities are dropped), and (M9) is then an exact symmetry of each: their f and h are
//! unchanged, term by term, under (M9). What first order drops is not negligible against
//! what it keeps: at Table 3's truth (misalignments of minutes, installation angles of 1′)
//! the largest dropped part of the levelled currents over scheme II's run is 1e-4 to 1e-3 of
//! the largest retained current (7e-4 with the signs of analyses/table3.toml), and far more
//! of the current at instants where it is small
//! (measured against the all-orders functions of [`crate::levelled::exact`]; pinned by the
//! model crate's tests) — not the 1e-6 an order-of-magnitude count of "products of small
//! quantities" suggests. The relevant measure is
//! the azimuth error it induces in an estimate, which the report's conclusions page shows
//! beside the bound. The three θ
//! directions are therefore unobservable in both, whatever the rotation profile.

use crate::error::ModelError;
use crate::kinematics::Kinematics;
use crate::model::{AlignmentModel, KinematicOps, KinematicScalar, PlatformModel, Scalar};
use crate::propagate::rk4_step;
use crate::state::{State, position};
use crate::with_model;
use serde::Serialize;

/// The inertial rate of the ideal platform frame in c, $\omega_c = (cW, V, sW)$ (M2), in the
/// kinematics' scalar.
#[inline]
#[must_use]
pub fn ideal_platform_rate<K: KinematicScalar>(k: &Kinematics<K>) -> [K; 3] {
    [
        k.cos_azimuth * k.horizontal_earth_rate,
        k.vertical_rate,
        k.sin_azimuth * k.horizontal_earth_rate,
    ]
}

/// The first-order errors $o_i - u_i^0\cdot\omega_c$ of the three gyro outputs (M5, M6) for
/// a platform whose inertial rate in its own axes is $\omega_c + \delta\omega$, with
/// $\delta\omega$ small: $k_i\,\omega_{c,i} + k_{g0i} + \delta\omega_i + (u_i - e_i)\cdot\omega_c$.
///
/// `x` holds the 15 states in the order of Eq. 18.
#[inline]
#[must_use]
pub fn gyro_output_errors<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
    x: &[D; 15],
    k: &Kinematics<K>,
    d_omega: [D; 3],
) -> [D; 3] {
    let [
        _phi_x,
        _phi_y,
        _phi_z,
        k_x,
        k_y,
        k_z,
        kg0_x,
        kg0_y,
        kg0_z,
        d_sx,
        d_sy,
        d_sz,
        d_ox,
        d_oy,
        d_oz,
    ] = *x;
    let [wx, wy, wz] = ideal_platform_rate(k);
    [
        // u_x = (1, Δsx, −Δox)
        k_x * wx + kg0_x + d_omega[0] + d_sx * wy - d_ox * wz,
        // u_y = (−Δoy, 1, Δsy)
        k_y * wy + kg0_y + d_omega[1] - d_oy * wx + d_sy * wz,
        // u_z = (Δsz, −Δoz, 1)
        k_z * wz + kg0_z + d_omega[2] + d_sz * wx - d_oz * wy,
    ]
}

/// $\varphi\times\omega$ for a state-scalar φ and a kinematic-scalar ω.
#[inline]
#[must_use]
pub fn cross<D: Scalar + KinematicOps<K>, K: KinematicScalar>(phi: [D; 3], w: [K; 3]) -> [D; 3] {
    [
        phi[1] * w[2] - phi[2] * w[1],
        phi[2] * w[0] - phi[0] * w[2],
        phi[0] * w[1] - phi[1] * w[0],
    ]
}

/// The nine states (M9) touches and how each moves with θ: (state, component of θ, sign).
/// The one statement of the map; the filter's virtual frames turn states with it too.
pub const RELABELLING: [(State, usize, f64); 9] = [
    (State::PhiX, 0, 1.0),
    (State::PhiY, 1, 1.0),
    (State::PhiZ, 2, 1.0),
    (State::DSx, 2, -1.0),
    (State::DOx, 1, -1.0),
    (State::DOy, 2, -1.0),
    (State::DSy, 0, -1.0),
    (State::DSz, 1, -1.0),
    (State::DOz, 0, -1.0),
];

/// The state `x` (in the order of `states`) described in the frame p' turned from p by θ
/// (rad, components in p), by (M9): φ' = φ + θ and the six installation angles; every other
/// state is a property of the instruments and is unchanged.
///
/// # Errors
/// [`ModelError::InvalidSubset`] when `states` lacks one of the nine states (M9) touches or
/// `x` does not have one value per state.
pub fn relabel(states: &[State], x: &[f64], theta: [f64; 3]) -> Result<Vec<f64>, ModelError> {
    if x.len() != states.len() {
        return Err(ModelError::InvalidSubset {
            reason: format!("{} values for {} states", x.len(), states.len()),
        });
    }
    let mut y = x.to_vec();
    for (s, axis, sign) in RELABELLING {
        let i = position(states, s).ok_or_else(|| ModelError::InvalidSubset {
            reason: format!("a relabelling needs the state {}", s.name()),
        })?;
        y[i] += sign * theta[axis];
    }
    Ok(y)
}

/// The relabelling test of one model along one run: the same physical truth described in
/// p and in p' (M9), both simulated with the model, and the largest difference of the
/// predicted currents.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RelabellingCheck {
    /// The model's name.
    pub model: &'static str,
    /// θ, rad.
    pub theta: [f64; 3],
    /// Per output, the largest |h(x'(t)) − h(x(t))| over the samples, rad/s.
    pub max_current_difference: Vec<f64>,
    /// Per output, the largest |h(x(t))| over the samples (the scale of the currents),
    /// rad/s.
    pub max_current: Vec<f64>,
    /// The largest |φ'(t) − θ − φ(t)| over the samples (the misalignments of the two
    /// descriptions must differ by the constant θ), rad.
    pub max_misalignment_drift: f64,
}

/// Simulate the truth `x0` (model order) and its relabelled description (M9, θ = `theta`)
/// with the model of `platform` for `duration` s, RK4 with step `step` s, and compare the
/// predicted currents at every step.
///
/// # Errors
/// As [`relabel`]; [`ModelError::InvalidParameter`] for a non-positive or non-finite
/// duration or step, or more than 10⁷ steps.
pub fn relabelling_check(
    platform: &PlatformModel,
    x0: &[f64],
    theta: [f64; 3],
    duration: f64,
    step: f64,
) -> Result<RelabellingCheck, ModelError> {
    for (name, v) in [("duration", duration), ("step", step)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ModelError::InvalidParameter {
                name,
                value: v,
                expected: "a finite time > 0 s",
            });
        }
    }
    let steps = (duration / step).ceil();
    if steps > 1e7 {
        return Err(ModelError::InvalidParameter {
            name: "step",
            value: step,
            expected: "at most 1e7 steps per run",
        });
    }
    let states = platform.states();
    let x1 = relabel(states, x0, theta)?;
    let phi: Vec<usize> = [State::PhiX, State::PhiY, State::PhiZ]
        .iter()
        .map(|&s| position(states, s).expect("relabel checked the misalignments"))
        .collect();
    with_model!(platform, |m| {
        let mut a = fixed(x0)?;
        let mut b = fixed(&x1)?;
        let ny = platform.outputs().len();
        let mut diff = vec![0.0f64; ny];
        let mut scale = vec![0.0f64; ny];
        let mut drift = 0.0f64;
        // `steps` ≤ 1e7 was checked above.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = steps as usize;
        for i in 0..=n {
            #[allow(clippy::cast_precision_loss)]
            let t = (i as f64 * step).min(duration);
            let k = m.kinematics(t);
            let (ha, hb) = (m.outputs(&a, &k), m.outputs(&b, &k));
            for j in 0..ny {
                diff[j] = diff[j].max((hb[j] - ha[j]).abs());
                scale[j] = scale[j].max(ha[j].abs());
            }
            for (axis, &p) in phi.iter().enumerate() {
                drift = drift.max((b[p] - theta[axis] - a[p]).abs());
            }
            if i < n {
                let dt = ((i + 1) as f64 * step).min(duration) - t;
                rk4_step(&m, &mut a, t, dt);
                rk4_step(&m, &mut b, t, dt);
            }
        }
        Ok(RelabellingCheck {
            model: platform.kind.name(),
            theta,
            max_current_difference: diff,
            max_current: scale,
            max_misalignment_drift: drift,
        })
    })
}

fn fixed<const N: usize>(x: &[f64]) -> Result<[f64; N], ModelError> {
    x.try_into().map_err(|_| ModelError::InvalidSubset {
        reason: format!("{} values for a model of {N} states", x.len()),
    })
}
