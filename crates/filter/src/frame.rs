//! The virtual (pseudo) platform frame of scheme III, built on the gyro input axes.
//!
//! # Conventions taken from the printed equations
//! Eq. 6 computes $\omega_p = [\,I - [\varphi\times]\,]\,\omega_c$ with the matrix of Eq. 2, so
//! the components of a vector in p are those in c turned by $-\varphi$:
//! $C_c^p = I - [\varphi\times]$, with $[a\times]$ the cross-product matrix. Every gyro
//! measures the rate along its input axis $u$ (unit vector, components in p). Reading the
//! printed equations term by term gives the input axes *as the model uses them*:
//!
//! $$ u_x = (1,\ \Delta_{sx},\ -\Delta_{ox}) \quad (7, 13, 14) $$
//! $$ u_y = (-\Delta_{oy},\ 1,\ \Delta_{sy}) \quad (12:\ -\Delta_{oy}cW \dots -\Delta_{sy}sW) $$
//! $$ u_z = (\Delta_{sz},\ -\Delta_{oz},\ 1) \quad (15, 16) $$
//!
//! Row x agrees with Eq. 7. Row z of Eq. 7 has $+\Delta_{oz}$, but Eqs. 15-16 (which the
//! model implements) use $-\Delta_{oz}V$; row y of Eq. 7 is $(\Delta_{oy}, k_y, -\Delta_{sy})$,
//! but Eq. 12 enters the azimuth loop with the opposite sign of both angles. What matters
//! here is consistency with f and h as implemented, so the axes above are used.
//!
//! # The frame
//! X' along $u_x$; Z' perpendicular to X' in the plane of $u_x$ and $u_z$; Y' = Z' × X'.
//! Let p' be p turned by the small rotation θ, so $C_p^{p'} = I - [\theta\times]$ and the
//! axes of p' in p components are $e_i' = (I + [\theta\times])e_i$:
//!
//! $$ e_1' = (1,\ \theta_z,\ -\theta_y) = u_x \Rightarrow \theta_z = \Delta_{sx},\
//!    \theta_y = \Delta_{ox}; $$
//! $$ e_3' = (\theta_y,\ -\theta_x,\ 1) = u_z - (u_z\cdot u_x)\,u_x
//!    \approx (\Delta_{ox},\ -\Delta_{oz},\ 1) \Rightarrow \theta_x = \Delta_{oz}. $$
//!
//! So $\theta = (\Delta_{oz}, \Delta_{ox}, \Delta_{sx})$. The misalignment of p' relative to c
//! follows from $C_c^{p'} = C_p^{p'}C_c^p \approx I - [(\varphi + \theta)\times]$:
//!
//! $$ \varphi' = \varphi + \theta. $$
//!
//! Every input axis turns into $u' = (I - [\theta\times])\,u$; to first order
//!
//! $$ \Delta_{sx}' = \Delta_{sx} - \theta_z,\quad \Delta_{ox}' = \Delta_{ox} - \theta_y,\quad
//!    \Delta_{oy}' = \Delta_{oy} - \theta_z,\quad \Delta_{sy}' = \Delta_{sy} - \theta_x,\quad
//!    \Delta_{sz}' = \Delta_{sz} - \theta_y,\quad \Delta_{oz}' = \Delta_{oz} - \theta_x, $$
//!
//! which with the θ above makes $\Delta_{sx}' = \Delta_{ox}' = \Delta_{oz}' = 0$ and
//! $\Delta_{sz}' = \Delta_{sz} - \Delta_{ox}$, $\Delta_{oy}' = \Delta_{oy} - \Delta_{sx}$,
//! $\Delta_{sy}' = \Delta_{sy} - \Delta_{oz}$. Scale factors and biases do not change (the
//! gyros are the same instruments). The second-order remainders are computed exactly by
//! [`exact_virtual_state`] (rotation matrices, unit axes) and quantified by
//! [`FrameResiduals`].
//!
//! # What the transformation does not carry over
//! The gyro outputs are projections $u\cdot\omega_p$ and so are frame-invariant: Eqs. 14 and
//! 16 in p' with $(\varphi', a')$ equal Eqs. 14 and 16 in p with $(\varphi, a)$ to first order.
//! The dynamics are not: p' is fixed to the platform, so $\dot\varphi' = \dot\varphi$, while
//! Eqs. 9, 10, 12 evaluated in p' differ from those in p by
//!
//! $$ f(\varphi', a') - f(\varphi, a) =
//!    \big(\Delta_{sx}V + \Delta_{ox}\,sW,\ \ 2\Delta_{sx}\,cW,\ \ \Delta_{ox}\,cW - \Delta_{oz}V\big), $$
//!
//! the horizontal part being $-\omega_c\times\theta$ (the transport terms of Eqs. 9-10 act on
//! whichever frame they are written in) and the azimuth part $2\Delta_{sx}cW$ coming from the
//! $+\varphi_z cW$ of Eq. 12 (Eq. 2 would give $-\varphi_z cW$ and no mismatch). These are
//! *first order* in the installation angles: Eqs. 9-12 can hold in p or in p', not in both.
//! [`crate::scenario::TransportFrame`] states which one the truth obeys, and
//! [`dynamics_mismatch`] evaluates the difference.

use alignlab_model::{N_DYNAMIC, N_OUTPUTS, N_STATES, PlatformModel, State};
use nalgebra::{Rotation3, Vector3};
use serde::Serialize;

/// A frame fixed to the platform, turned from the platform frame p by the small rotation θ
/// (rad, components in p).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VirtualFrame {
    /// θ = (θx, θy, θz), rad.
    pub theta: [f64; 3],
}

impl VirtualFrame {
    /// The identity (the platform frame itself).
    #[must_use]
    pub fn identity() -> Self {
        Self { theta: [0.0; 3] }
    }

    /// The frame built on the gyro input axes (X' on the X gyro, Z' in the X-Z gyro plane)
    /// for the installation angles in `x` (Eq. 18 order): θ = (Δoz, Δox, Δsx).
    #[must_use]
    pub fn gyro_axes(x: &[f64; N_STATES]) -> Self {
        Self {
            theta: [
                x[State::DOz.index()],
                x[State::DOx.index()],
                x[State::DSx.index()],
            ],
        }
    }

    /// A state of Eq. 18 expressed in this frame, to first order: φ' = φ + θ and the
    /// installation angles of the module docs; k and kg0 unchanged.
    #[must_use]
    pub fn to_virtual(&self, x: &[f64; N_STATES]) -> [f64; N_STATES] {
        self.turn(x, 1.0)
    }

    /// The inverse of [`Self::to_virtual`] (exact inverse of the first-order map).
    #[must_use]
    pub fn to_platform(&self, x_virtual: &[f64; N_STATES]) -> [f64; N_STATES] {
        self.turn(x_virtual, -1.0)
    }

    fn turn(&self, x: &[f64; N_STATES], sign: f64) -> [f64; N_STATES] {
        let [tx, ty, tz] = self.theta.map(|t| sign * t);
        let mut y = *x;
        y[State::PhiX.index()] += tx;
        y[State::PhiY.index()] += ty;
        y[State::PhiZ.index()] += tz;
        y[State::DSx.index()] -= tz;
        y[State::DOx.index()] -= ty;
        y[State::DOy.index()] -= tz;
        y[State::DSy.index()] -= tx;
        y[State::DSz.index()] -= ty;
        y[State::DOz.index()] -= tx;
        y
    }

    /// The misalignments alone turned into this frame: φ' = φ + θ.
    #[must_use]
    pub fn misalignment(&self, phi: [f64; N_DYNAMIC]) -> [f64; N_DYNAMIC] {
        [
            phi[0] + self.theta[0],
            phi[1] + self.theta[1],
            phi[2] + self.theta[2],
        ]
    }
}

/// Unit input axes (components in p) of the X, Y, Z gyros for the installation angles of `x`,
/// in the sign convention of the model (module docs).
fn input_axes(x: &[f64; N_STATES]) -> [Vector3<f64>; 3] {
    let g = |s: State| x[s.index()];
    [
        Vector3::new(1.0, g(State::DSx), -g(State::DOx)).normalize(),
        Vector3::new(-g(State::DOy), 1.0, g(State::DSy)).normalize(),
        Vector3::new(g(State::DSz), -g(State::DOz), 1.0).normalize(),
    ]
}

/// The state of Eq. 18 in the frame `frame`, by exact geometry: unit input axes turned by the
/// rotation matrix $C_p^{p'} = \exp(-[\theta\times])$, installation angles read back as the
/// ratios the model's small-angle forms stand for (e.g. $\Delta_{sx}' = u'_{x,y}/u'_{x,x}$),
/// and $\varphi' = -\log(C_p^{p'}\,C_c^p)$ with $C_c^p = \exp(-[\varphi\times])$.
#[must_use]
pub fn exact_virtual_state(x: &[f64; N_STATES], frame: &VirtualFrame) -> [f64; N_STATES] {
    let theta = Vector3::from(frame.theta);
    let c_p_pv = Rotation3::new(-theta);
    let phi = Vector3::new(x[0], x[1], x[2]);
    let c_c_pv = c_p_pv * Rotation3::new(-phi);
    let phi_v = -c_c_pv.scaled_axis();
    let [ux, uy, uz] = input_axes(x).map(|u| c_p_pv * u);
    let mut y = *x;
    y[0] = phi_v.x;
    y[1] = phi_v.y;
    y[2] = phi_v.z;
    y[State::DSx.index()] = ux.y / ux.x;
    y[State::DOx.index()] = -ux.z / ux.x;
    y[State::DOy.index()] = -uy.x / uy.y;
    y[State::DSy.index()] = uy.z / uy.y;
    y[State::DSz.index()] = uz.x / uz.z;
    y[State::DOz.index()] = -uz.y / uz.z;
    y
}

/// How far the first-order transformation is from exact geometry, per state (rad).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameResiduals {
    /// The state in the virtual frame by the first-order formulas.
    pub first_order: [f64; N_STATES],
    /// The state in the virtual frame by exact geometry ([`exact_virtual_state`]).
    pub exact: [f64; N_STATES],
    /// Largest |exact − first order| over the misalignments and installation angles, rad.
    pub max_abs: f64,
}

impl FrameResiduals {
    /// Residuals for the physical state `x` and the frame `frame`.
    #[must_use]
    pub fn of(x: &[f64; N_STATES], frame: &VirtualFrame) -> Self {
        let first_order = frame.to_virtual(x);
        let exact = exact_virtual_state(x, frame);
        let max_abs = (0..N_STATES)
            .filter(|&i| matches!(i, 0..=2 | 9..=14))
            .map(|i| (exact[i] - first_order[i]).abs())
            .fold(0.0, f64::max);
        Self {
            first_order,
            exact,
            max_abs,
        }
    }
}

/// $f(x', t) - f(x, t)$: the dynamics mismatch of the model written in `frame` (module docs),
/// for the physical state `x` at time `t`, rad/s.
#[must_use]
pub fn dynamics_mismatch(
    model: &PlatformModel,
    x: &[f64; N_STATES],
    frame: &VirtualFrame,
    t: f64,
) -> [f64; N_DYNAMIC] {
    let a = model.misalignment_rate(&frame.to_virtual(x), t);
    let b = model.misalignment_rate(x, t);
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// $h(x', t) - h(x, t)$: the output mismatch (second order in the angles), rad/s.
#[must_use]
pub fn output_mismatch(
    model: &PlatformModel,
    x: &[f64; N_STATES],
    frame: &VirtualFrame,
    t: f64,
) -> [f64; N_OUTPUTS] {
    let a = model.current_error(&frame.to_virtual(x), t);
    let b = model.current_error(x, t);
    [a[0] - b[0], a[1] - b[1]]
}
