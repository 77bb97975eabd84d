//! The `caged` model: the horizontal gimbals caged (locked) to the stationary base after
//! levelling, the platform turned about its azimuth gimbal axis by the Y-gyro servo loop,
//! the X and Z gyros in torque feedback.
//!
//! Derived in [`crate::mechanisation`] (Eqs. M1-M9, shorthand $W = \Omega\cos L$,
//! $V = \omega + \Omega\sin L$, $s = \sin A_t$, $c = \cos A_t$; ω = ω(t) is the turntable
//! rate alone). Assumptions beyond M-a to M-e:
//!
//! (C-a) With the horizontal gimbals caged, the platform's only motion relative to the
//! base (and so to n) is the rotation about the azimuth gimbal axis a, fixed in n and in p:
//! $\omega_{np}^p = \omega_g\,a$.
//!
//! (C-b) The Y gyro's input axis is the azimuth gimbal axis, $a = u_y$. Nothing in the
//! hardware forces this: the azimuth gyro is mounted to sense the turn about the gimbal
//! axis, and its input axis sits on that axis only to within a mounting error of its own.
//! It is a modelling choice that keeps the model at the 15 states of Eq. 18. The general
//! case costs two constants, the tilt of the gimbal axis in p,
//! $a = (-\gamma_z, 1, \gamma_x)$, and the derivation below goes through unchanged with
//! $(\gamma_x, \gamma_z)$ in place of $(\Delta_{sy}, \Delta_{oy})$ wherever the gimbal axis
//! enters — the tilt rates (C1) and the coning terms of (C3, C4) — while the azimuth loop
//! (C2) keeps the Y gyro's own $\Delta_{sy}, \Delta_{oy}$ (it reads $u_y$). Under the
//! relabelling (M9) γ turns as any physical axis does ($\gamma_x' = \gamma_x - \theta_x$,
//! $\gamma_z' = \gamma_z - \theta_z$), so the symmetry, and the three unobservable θ
//! directions, do not depend on the choice. What does depend on it is the size of the
//! coning current: (C3) carries
//! $\Delta_{sx}V - \omega\gamma_z = \Delta_{sx}\,\Omega\sin L + \omega(\Delta_{sx} - \gamma_z)$, which with $\gamma_z = \Delta_{oy}$ nearly cancels
//! whenever the truth has $\Delta_{sx} = \Delta_{oy}$ (Table 3's does; the mechanisation
//! page shows the current with a truth where they differ).
//!
//! The azimuth loop (M8) with $\omega_{ip}^p = C_c^p\omega_e + \omega_g u_y$ and $u_y\cdot
//! u_y = 1$ gives $\omega_g = (V - k_{g0y})/(1 + k_y) - u_y\cdot C_c^p\omega_e$, and the
//! misalignment rate $\dot\varphi = \omega_{ip}^p - C_c^p\omega_c = \omega_g u_y -
//! \omega(e_y - \varphi\times e_y)$ is, to first order,
//!
//! $$ \dot\varphi_x = -\omega\,(\varphi_z + \Delta_{oy}), \qquad
//!    \dot\varphi_z = \omega\,(\varphi_x + \Delta_{sy}), \quad (C1) $$
//! $$ \dot\varphi_y = \varphi_z\,cW - \varphi_x\,sW - k_{g0y} - k_y V + \Delta_{oy}\,cW
//!    {} - \Delta_{sy}\,sW \quad (C2) $$
//!
//! ((C2) is the levelled model's L2: $(\varphi\times\omega_e)_y = (\varphi\times\omega_c)_y$.)
//! (C1) is the kinematic coupling of this reading: the tilt of the gimbal axis,
//! $(\varphi_x + \Delta_{sy}, \varphi_z + \Delta_{oy})$, is fixed in n, so in the turning frame
//! c it rotates at the turntable rate ω — not at V, and without the earth-rate terms of
//! Eqs. 9-10, whose ω×φ coupling belongs to a platform held in inertial space.
//!
//! The torque currents (M5, M7) with the platform rate (M4) now include the tilt rate
//! (C1): the X gyro senses $-(\varphi\times\omega_c)_x + \dot\varphi_x = -\varphi_y sW +
//! \varphi_z V - \omega\varphi_z - \omega\Delta_{oy}$, so the $\varphi_z V$ of the geometric
//! term shrinks to $\varphi_z\,\Omega\sin L$:
//!
//! $$ \Delta I_x = k_x\,cW + k_{g0x} - \varphi_y\,sW + \varphi_z\,\Omega\sin L
//!    {} - \omega\,\Delta_{oy} + \Delta_{sx}V - \Delta_{ox}\,sW, \quad (C3) $$
//! $$ \Delta I_z = k_z\,sW + k_{g0z} - \varphi_x\,\Omega\sin L + \varphi_y\,cW
//!    {} + \omega\,\Delta_{sy} + \Delta_{sz}\,cW - \Delta_{oz}V. \quad (C4) $$
//!
//! The Y-gyro installation angles appear in the horizontal currents: a gimbal axis tilted
//! against the platform makes the platform cone as it turns, and the horizontal gyros sense
//! the coning. Under the relabelling (M9) (C1)-(C4) are unchanged (e.g. in (C3)
//! $\theta_z(\Omega\sin L + \omega - V) = 0$), so the three θ directions are unobservable.
//!
//! States: the 15 of Eq. 18; the misalignments have dynamics.

use crate::kinematics::{Kinematics, Site, Turntable};
use crate::levelled::azimuth_rate;
use crate::mechanisation::{cross, gyro_output_errors, ideal_platform_rate};
use crate::model::{AlignmentModel, KinematicOps, KinematicScalar, Scalar};
use crate::printed;
use crate::profile::RotationProfile;
use crate::state::{Output, State};

/// Number of states (Eq. 18).
pub const N_STATES: usize = 15;
/// Number of states with dynamics: the misalignments.
pub const N_DYNAMIC: usize = 3;
/// Number of outputs: the X and Z gyro torque-current errors.
pub const N_OUTPUTS: usize = 2;
/// Sensitivity columns that can be non-zero: the misalignments, then the constants in
/// (C1, C2): k_y, kg0_y, Δsy, Δoy.
pub const N_ACTIVE: usize = 7;

/// The 15 states in the order of Eq. 18.
pub const STATES: [State; N_STATES] = printed::STATES;
/// The outputs [ΔIx, ΔIz].
pub const OUTPUTS: [Output; N_OUTPUTS] = printed::OUTPUTS;
/// The misalignments have dynamics (C1, C2).
pub const DYNAMIC: [usize; N_DYNAMIC] = [0, 1, 2];
/// The misalignments, then k_y, kg0_y, Δsy, Δoy.
pub const ACTIVE: [usize; N_ACTIVE] = [0, 1, 2, 4, 7, 10, 13];

/// What `alignlab models` says of this model.
pub const DESCRIPTION: &str = "consistent mechanisation, horizontal gimbals caged to the base: \
                               the platform turns about its azimuth gimbal axis (taken as the \
                               Y-gyro input axis), the tilt rotates with the turntable and the X/Z gyros \
                               sense its rate (first order, invariant under a relabelling of \
                               the platform axes)";

/// The frame in which the equations hold.
pub const FRAME: &str = crate::levelled::FRAME;

/// What the gyro-axes azimuth φy + Δox is under this model (`alignlab models`).
pub const GYRO_AZIMUTH: &str = "φy + Δox, the azimuth of the X-gyro input axis; not estimable \
                                from the currents either: turning the whole set-up about the \
                                earth's spin axis changes it by tan L times the East tilt of \
                                the azimuth gimbal axis (the gyrocompass error) and leaves \
                                every current unchanged";

/// The caged mechanisation of a platform at a site, turned by a rotation profile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Caged<'a> {
    turntable: Turntable<'a>,
    /// Ω sin L, rad/s: the turntable rate is ω = V − Ω sin L.
    vertical_earth_rate: f64,
}

impl<'a> Caged<'a> {
    /// The caged model of `profile` at `site`.
    #[must_use]
    pub fn new(site: &Site, profile: &'a RotationProfile) -> Self {
        Self {
            turntable: Turntable::new(site, profile),
            vertical_earth_rate: site.vertical_earth_rate(),
        }
    }

    /// (C1): the tilt rates $[\dot\varphi_x, \dot\varphi_z]$.
    #[inline]
    fn tilt_rate<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; 2] {
        coning_rate(x, k, self.vertical_earth_rate)
    }

    /// f (C1, C2), for kinematics of either scalar.
    #[inline]
    fn rates_of<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; N_DYNAMIC] {
        let [dphi_x, dphi_z] = self.tilt_rate(x, k);
        [dphi_x, azimuth_rate(x, k), dphi_z]
    }

    /// h (C3, C4), for kinematics of either scalar.
    #[inline]
    fn outputs_of<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; N_OUTPUTS] {
        let w = ideal_platform_rate(k);
        let coupling = cross([x[0], x[1], x[2]], w);
        let [dphi_x, dphi_z] = self.tilt_rate(x, k);
        // (M4): geometric term plus the tilt rate the gyros sense.
        let zero = D::from(0.0);
        let d_omega = [dphi_x - coupling[0], zero, dphi_z - coupling[2]];
        let o = gyro_output_errors(x, k, d_omega);
        [o[0], o[2]]
    }
}

/// (C1): the coning rates $[-\omega(\varphi_z + \Delta_{oy}),\ \omega(\varphi_x +
/// \Delta_{sy})]$ of the 15 states `x` of Eq. 18, with ω = V − Ω sin L (`vertical_earth_rate`
/// = Ω sin L), written so that V may carry derivatives. Shared with [`crate::level_loop`].
#[inline]
pub(crate) fn coning_rate<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
    x: &[D; N_STATES],
    k: &Kinematics<K>,
    vertical_earth_rate: f64,
) -> [D; 2] {
    let earth = D::from(vertical_earth_rate);
    let (phi_x, phi_z, d_sy, d_oy) = (x[0], x[2], x[10], x[13]);
    let (a, b) = (phi_z + d_oy, phi_x + d_sy);
    [
        -(a * k.vertical_rate - a * earth),
        b * k.vertical_rate - b * earth,
    ]
}

impl AlignmentModel<N_STATES, N_OUTPUTS, N_DYNAMIC, N_ACTIVE> for Caged<'_> {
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
