//! The `levelled` model: the platform held level in its own axes by the levelling loops,
//! turned in azimuth by the Y-gyro servo loop, the X and Z gyros in torque feedback.
//!
//! Derived in [`crate::mechanisation`] (Eqs. M1-M9, shorthand $W = \Omega\cos L$,
//! $V = \omega + \Omega\sin L$, $s = \sin A_t$, $c = \cos A_t$). Assumptions beyond M-a to M-e:
//!
//! (L-a) The levelling loops (accelerometers driving the horizontal gimbal motors) keep the
//! platform's own axes level to within a constant tilt (the accelerometer biases over g), so
//! in the platform axes the tilt does not change while the platform turns:
//!
//! $$ \dot\varphi_x = 0, \qquad \dot\varphi_z = 0. \quad (L1) $$
//!
//! The horizontal gimbal motors supply whatever rate this takes; the X and Z gyros, in their
//! own rebalance loops, only measure it.
//!
//! (L-b) The azimuth servo loop (M8) nulls $o_y - V$. With (M4) the platform's vertical rate
//! error is $-(\varphi\times\omega_c)_y + \dot\varphi_y$, so to first order
//!
//! $$ \dot\varphi_y = (\varphi\times\omega_c)_y - e_y, \qquad
//!    e_y = k_y V + k_{g0y} - \Delta_{oy}\,cW + \Delta_{sy}\,sW, $$
//! $$ \dot\varphi_y = \varphi_z\,cW - \varphi_x\,sW - k_{g0y} - k_y V + \Delta_{oy}\,cW
//!    {} - \Delta_{sy}\,sW. \quad (L2) $$
//!
//! The drift enters with the sign of $-e_y$: the loop turns the platform back against the
//! gyro's output error (Eq. 12 enters $+k_{g0y}$, a sign convention for the Y-gyro
//! coefficients; the printed $-\Delta_{sy}sW$ comes with the $-sW$ of Eq. 1).
//!
//! (L-c) The torque currents (M5, M7) with the platform rate (M4, L1); the azimuth-rate
//! error $\dot\varphi_y$ reaches the X and Z gyros only through $\Delta_{sx}$, $\Delta_{oz}$
//! (second order). To first order:
//!
//! $$ \Delta I_x = k_x\,cW + k_{g0x} - \varphi_y\,sW + \varphi_z V + \Delta_{sx}V
//!    {} - \Delta_{ox}\,sW, \quad (L3) $$
//! $$ \Delta I_z = k_z\,sW + k_{g0z} - \varphi_x V + \varphi_y\,cW + \Delta_{sz}\,cW
//!    {} - \Delta_{oz}V. \quad (L4) $$
//!
//! The tilt-rate term is absent because the tilt is held: this is the reading in which the
//! printed h (Eqs. 14, 16, geometric terms only) has the right form. Compared with Eqs. 14,
//! 16: $k_x$ multiplies $cW$ and $k_z$ multiplies $sW$ (the rates each gyro nominally senses,
//! Eq. 16 prints $-sW$), and the $sW$ terms carry the sign of (M1).
//!
//! Under the relabelling (M9) every term cancels against its partner (φz V against Δsx V,
//! φy sW against Δox sW, φx V against Δoz V, φy cW against Δsz cW, and in (L2) φz cW
//! against Δoy cW, φx sW against Δsy sW): the three directions θ are unobservable, and only
//! combinations invariant under (M9) — e.g. the azimuth of the X-gyro input axis
//! $\varphi_y + \Delta_{ox}$ — can be estimated; the accelerometer-frame azimuth φy alone
//! cannot.
//!
//! States: the 15 of Eq. 18; only φy has dynamics (φx, φz are constants by L1).

use crate::kinematics::{Kinematics, Site, Turntable};
use crate::mechanisation::{cross, gyro_output_errors, ideal_platform_rate};
use crate::model::{AlignmentModel, KinematicOps, KinematicScalar, Scalar};
use crate::printed;
use crate::profile::RotationProfile;
use crate::state::{Output, State};

/// Number of states (Eq. 18).
pub const N_STATES: usize = 15;
/// Number of states with dynamics: φy.
pub const N_DYNAMIC: usize = 1;
/// Number of outputs: the X and Z gyro torque-current errors.
pub const N_OUTPUTS: usize = 2;
/// Sensitivity columns that can be non-zero: φy, then the constants in (L2): φx, φz, k_y,
/// kg0_y, Δsy, Δoy.
pub const N_ACTIVE: usize = 7;

/// The 15 states in the order of Eq. 18.
pub const STATES: [State; N_STATES] = printed::STATES;
/// The outputs [ΔIx, ΔIz].
pub const OUTPUTS: [Output; N_OUTPUTS] = printed::OUTPUTS;
/// Only φy has dynamics (L1).
pub const DYNAMIC: [usize; N_DYNAMIC] = [1];
/// φy, then the constants of (L2).
pub const ACTIVE: [usize; N_ACTIVE] = [1, 0, 2, 4, 7, 10, 13];

/// What `alignlab models` says of this model.
pub const DESCRIPTION: &str = "consistent mechanisation, tilt held constant by the levelling \
                               loops: azimuth error driven by the Y-gyro servo loop, currents \
                               = X/Z gyro outputs (first order, invariant under a relabelling \
                               of the platform axes)";

/// The frame in which the equations hold.
pub const FRAME: &str = "platform (p), any frame fixed to the platform: the equations keep their \
                         form under a relabelling by the installation angles";

/// What the gyro-axes azimuth φy + Δox is under this model (`alignlab models`).
pub const GYRO_AZIMUTH: &str = "φy + Δox, the azimuth of the X-gyro input axis: unchanged by a \
                                relabelling of the platform axes, so the currents determine \
                                it (estimable), while φy alone is not";

/// The levelled mechanisation of a platform at a site, turned by a rotation profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Levelled<'a> {
    turntable: Turntable<'a>,
}

impl<'a> Levelled<'a> {
    /// The levelled model of `profile` at `site`.
    #[must_use]
    pub fn new(site: &Site, profile: &'a RotationProfile) -> Self {
        Self {
            turntable: Turntable::new(site, profile),
        }
    }
}

/// $\dot\varphi_y$ (L2), shared with [`crate::caged`]: the azimuth servo loop on the Y gyro.
#[inline]
#[must_use]
pub fn azimuth_rate<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
    x: &[D; N_STATES],
    k: &Kinematics<K>,
) -> D {
    let w = ideal_platform_rate(k);
    let coupling = cross([x[0], x[1], x[2]], w);
    let zero = D::from(0.0);
    let e = gyro_output_errors(x, k, [zero; 3]);
    coupling[1] - e[1]
}

impl AlignmentModel<N_STATES, N_OUTPUTS, N_DYNAMIC, N_ACTIVE> for Levelled<'_> {
    const STATES: [State; N_STATES] = STATES;
    const OUTPUTS: [Output; N_OUTPUTS] = OUTPUTS;
    const DYNAMIC: [usize; N_DYNAMIC] = DYNAMIC;
    const ACTIVE: [usize; N_ACTIVE] = ACTIVE;

    #[inline]
    fn turntable(&self) -> Turntable<'_> {
        self.turntable
    }

    #[inline]
    fn rates<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_DYNAMIC] {
        // (L2)
        [azimuth_rate(x, k)]
    }

    #[inline]
    fn outputs<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_OUTPUTS] {
        current_errors(x, k)
    }

    #[inline]
    fn rates_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_DYNAMIC] {
        [azimuth_rate(x, k)]
    }

    #[inline]
    fn outputs_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_OUTPUTS] {
        current_errors(x, k)
    }
}

/// The levelled mechanisation to all orders in the error states, for measuring what the
/// first-order model (L2-L4) drops (module docs, "What first order drops").
///
/// Conventions for the finite angles: $C_c^p = \exp(-[\varphi\times])$ (Rodrigues, the
/// rotation vector φ), each input axis the unit vector along the first-order axis of (M6),
/// e.g. $\hat u_x = (1, \Delta_{sx}, -\Delta_{ox})/\|\cdot\|$; the rate of p relative to c
/// is $\dot\varphi = (0, \dot\varphi_y, 0)$ (L1; the exact relation adds
/// $\tfrac12\varphi\times\dot\varphi$, below 1e-10 rad/s for minute-sized angles and
/// dropped here too). Then (M5, M7, M8) hold exactly:
/// $o_i = (1 + k_i)\,\hat u_i\cdot(C_c^p\omega_c + \dot\varphi) + k_{g0i}$, the servo loop
/// sets $o_y = V$, and $\Delta I_x = o_x - cW$, $\Delta I_z = o_z - sW$.
pub mod exact {
    use super::N_STATES;
    use crate::kinematics::{Kinematics, Site};
    use crate::mechanisation::ideal_platform_rate;
    use crate::profile::RotationProfile;

    fn unit(v: [f64; 3]) -> [f64; 3] {
        let n = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        [v[0] / n, v[1] / n, v[2] / n]
    }

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    /// $C_c^p\,w = \exp(-[\varphi\times])\,w$ (Rodrigues).
    fn rotate(phi: [f64; 3], w: [f64; 3]) -> [f64; 3] {
        let th = dot(phi, phi).sqrt();
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [
                a[1] * b[2] - a[2] * b[1],
                a[2] * b[0] - a[0] * b[2],
                a[0] * b[1] - a[1] * b[0],
            ]
        };
        let (a, b) = if th < 1e-12 {
            (1.0, 0.5)
        } else {
            (th.sin() / th, (1.0 - th.cos()) / (th * th))
        };
        let pw = cross(phi, w);
        let ppw = cross(phi, pw);
        [
            w[0] - a * pw[0] + b * ppw[0],
            w[1] - a * pw[1] + b * ppw[1],
            w[2] - a * pw[2] + b * ppw[2],
        ]
    }

    /// The unit input axes $\hat u_x, \hat u_y, \hat u_z$ (p components).
    fn axes(x: &[f64; N_STATES]) -> [[f64; 3]; 3] {
        let [
            _,
            _,
            _,
            _,
            _,
            _,
            _,
            _,
            _,
            d_sx,
            d_sy,
            d_sz,
            d_ox,
            d_oy,
            d_oz,
        ] = *x;
        [
            unit([1.0, d_sx, -d_ox]),
            unit([-d_oy, 1.0, d_sy]),
            unit([d_sz, -d_oz, 1.0]),
        ]
    }

    /// $\dot\varphi_y$ from the servo loop $o_y = V$, to all orders.
    #[must_use]
    pub fn azimuth_rate(x: &[f64; N_STATES], k: &Kinematics) -> f64 {
        let u = axes(x);
        let r = rotate([x[0], x[1], x[2]], ideal_platform_rate(k));
        ((k.vertical_rate - x[7]) / (1.0 + x[4]) - dot(u[1], r)) / u[1][1]
    }

    /// $[\Delta I_x, \Delta I_z]$ to all orders (with the exact $\dot\varphi_y$).
    #[must_use]
    pub fn current_errors(x: &[f64; N_STATES], k: &Kinematics) -> [f64; 2] {
        let u = axes(x);
        let w = ideal_platform_rate(k);
        let r = rotate([x[0], x[1], x[2]], w);
        let rate = [r[0], r[1] + azimuth_rate(x, k), r[2]];
        [
            (1.0 + x[3]) * dot(u[0], rate) + x[6] - w[0],
            (1.0 + x[5]) * dot(u[2], rate) + x[8] - w[2],
        ]
    }

    /// The all-orders truth from `x0` at t = 0: φy integrated by RK4 with `substeps` steps
    /// per interval between `times` (increasing, > 0), and the currents at each time; the
    /// final state.
    #[must_use]
    pub fn trajectory(
        site: &Site,
        profile: &RotationProfile,
        x0: &[f64; N_STATES],
        times: &[f64],
        substeps: usize,
    ) -> (Vec<[f64; 2]>, [f64; N_STATES]) {
        let mut x = *x0;
        let mut t = 0.0;
        let mut out = Vec::with_capacity(times.len());
        let f = |x: &[f64; N_STATES], t: f64| azimuth_rate(x, &Kinematics::at(site, profile, t));
        for &t1 in times {
            #[allow(clippy::cast_precision_loss)]
            let h = (t1 - t) / substeps.max(1) as f64;
            for _ in 0..substeps.max(1) {
                let mut y = x;
                let k1 = f(&x, t);
                y[1] = x[1] + 0.5 * h * k1;
                let k2 = f(&y, t + 0.5 * h);
                y[1] = x[1] + 0.5 * h * k2;
                let k3 = f(&y, t + 0.5 * h);
                y[1] = x[1] + h * k3;
                let k4 = f(&y, t + h);
                x[1] += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                t += h;
            }
            t = t1;
            out.push(current_errors(&x, &Kinematics::at(site, profile, t1)));
        }
        (out, x)
    }
}

/// The X and Z current errors (L3, L4), for kinematics of either scalar.
#[inline]
fn current_errors<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
    x: &[D; N_STATES],
    k: &Kinematics<K>,
) -> [D; N_OUTPUTS] {
    let w = ideal_platform_rate(k);
    let coupling = cross([x[0], x[1], x[2]], w);
    // (M4) with (L1): the horizontal rate error is the geometric term alone; the
    // vertical one (φ̇y) does not reach the X and Z outputs at first order.
    let zero = D::from(0.0);
    let d_omega = [-coupling[0], zero, -coupling[2]];
    let o = gyro_output_errors(x, k, d_omega);
    // (L3, L4)
    [o[0], o[2]]
}
