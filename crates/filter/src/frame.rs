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
//!
//! # Which states
//! The frame is defined by the named states it touches — the misalignments φx, φy, φz and the
//! six installation angles — wherever a model keeps them in its state vector
//! ([`FrameStates`]); every other state (scale factors, biases, the bias-instability states of
//! other models) is a property of the instruments and is left as it is.

use crate::error::FilterError;
use crate::fixed;
use alignlab_model::mechanisation::RELABELLING;
use alignlab_model::state::name_list;
use alignlab_model::{AlignmentModel, PlatformModel, State, with_model};
use nalgebra::{Rotation3, Vector3};
use serde::Serialize;

/// Where one model keeps the states a change of platform frame touches: the misalignments
/// and the installation angles, looked up by name among the model's states.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameStates {
    /// Positions of φx, φy, φz.
    phi: [usize; 3],
    /// Positions of Δsx, Δsy, Δsz.
    ds: [usize; 3],
    /// Positions of Δox, Δoy, Δoz.
    dor: [usize; 3],
    /// The length of the model's state vector.
    len: usize,
}

impl FrameStates {
    /// The positions in the model whose state list is `states`.
    ///
    /// # Errors
    /// [`FilterError::MissingState`] when the model does not carry one of the nine states.
    pub fn of(states: &[State]) -> Result<Self, FilterError> {
        let at = |s: State| {
            alignlab_model::state::position(states, s).ok_or_else(|| FilterError::MissingState {
                key: "a change of platform frame",
                expected: s.name(),
                found: name_list(states),
            })
        };
        Ok(Self {
            phi: [at(State::PhiX)?, at(State::PhiY)?, at(State::PhiZ)?],
            ds: [at(State::DSx)?, at(State::DSy)?, at(State::DSz)?],
            dor: [at(State::DOx)?, at(State::DOy)?, at(State::DOz)?],
            len: states.len(),
        })
    }

    /// The position of one of the nine states (`None` for any other state).
    #[must_use]
    pub fn position(&self, s: State) -> Option<usize> {
        Some(match s {
            State::PhiX => self.phi[0],
            State::PhiY => self.phi[1],
            State::PhiZ => self.phi[2],
            State::DSx => self.ds[0],
            State::DSy => self.ds[1],
            State::DSz => self.ds[2],
            State::DOx => self.dor[0],
            State::DOy => self.dor[1],
            State::DOz => self.dor[2],
            _ => return None,
        })
    }

    /// Whether model position `i` is a misalignment or an installation angle.
    #[must_use]
    pub fn touches(&self, i: usize) -> bool {
        self.phi.contains(&i) || self.ds.contains(&i) || self.dor.contains(&i)
    }

    /// The length of the model's state vector.
    #[must_use]
    pub fn state_count(&self) -> usize {
        self.len
    }

    fn get(&self, x: &[f64], s: State) -> f64 {
        x[self.position(s).expect("one of the nine frame states")]
    }
}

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
    /// for the installation angles in `x` (a state of the model `at` was built for):
    /// θ = (Δoz, Δox, Δsx).
    ///
    /// # Panics
    /// If `x` is shorter than the model's state vector.
    #[must_use]
    pub fn gyro_axes(at: &FrameStates, x: &[f64]) -> Self {
        Self {
            theta: [
                at.get(x, State::DOz),
                at.get(x, State::DOx),
                at.get(x, State::DSx),
            ],
        }
    }

    /// A state expressed in this frame, to first order: φ' = φ + θ and the installation
    /// angles of the module docs; every other state unchanged.
    ///
    /// # Panics
    /// If `x` is shorter than the model's state vector.
    #[must_use]
    pub fn to_virtual(&self, at: &FrameStates, x: &[f64]) -> Vec<f64> {
        let mut y = x.to_vec();
        self.turn(at, &mut y, 1.0);
        y
    }

    /// The inverse of [`Self::to_virtual`] (exact inverse of the first-order map).
    ///
    /// # Panics
    /// If `x_virtual` is shorter than the model's state vector.
    #[must_use]
    pub fn to_platform(&self, at: &FrameStates, x_virtual: &[f64]) -> Vec<f64> {
        let mut y = x_virtual.to_vec();
        self.turn(at, &mut y, -1.0);
        y
    }

    /// [`Self::to_virtual`] in place.
    pub fn to_virtual_in_place(&self, at: &FrameStates, x: &mut [f64]) {
        self.turn(at, x, 1.0);
    }

    /// [`Self::to_platform`] in place.
    pub fn to_platform_in_place(&self, at: &FrameStates, x: &mut [f64]) {
        self.turn(at, x, -1.0);
    }

    fn turn(&self, at: &FrameStates, y: &mut [f64], sign: f64) {
        for (s, axis, s_sign) in RELABELLING {
            let i = at.position(s).expect("one of the nine frame states");
            y[i] += sign * s_sign * self.theta[axis];
        }
    }

    /// The misalignments alone turned into this frame: φ' = φ + θ.
    #[must_use]
    pub fn misalignment(&self, phi: [f64; 3]) -> [f64; 3] {
        [
            phi[0] + self.theta[0],
            phi[1] + self.theta[1],
            phi[2] + self.theta[2],
        ]
    }
}

/// Unit input axes (components in p) of the X, Y, Z gyros for the installation angles of `x`,
/// in the sign convention of the model (module docs).
fn input_axes(at: &FrameStates, x: &[f64]) -> [Vector3<f64>; 3] {
    let g = |s: State| at.get(x, s);
    [
        Vector3::new(1.0, g(State::DSx), -g(State::DOx)).normalize(),
        Vector3::new(-g(State::DOy), 1.0, g(State::DSy)).normalize(),
        Vector3::new(g(State::DSz), -g(State::DOz), 1.0).normalize(),
    ]
}

/// The state `x` in the frame `frame`, by exact geometry: unit input axes turned by the
/// rotation matrix $C_p^{p'} = \exp(-[\theta\times])$, installation angles read back as the
/// ratios the model's small-angle forms stand for (e.g. $\Delta_{sx}' = u'_{x,y}/u'_{x,x}$),
/// and $\varphi' = -\log(C_p^{p'}\,C_c^p)$ with $C_c^p = \exp(-[\varphi\times])$.
///
/// # Panics
/// If `x` is shorter than the model's state vector.
#[must_use]
pub fn exact_virtual_state(at: &FrameStates, x: &[f64], frame: &VirtualFrame) -> Vec<f64> {
    let theta = Vector3::from(frame.theta);
    let c_p_pv = Rotation3::new(-theta);
    let [px, py, pz] = at.phi;
    let phi = Vector3::new(x[px], x[py], x[pz]);
    let c_c_pv = c_p_pv * Rotation3::new(-phi);
    let phi_v = -c_c_pv.scaled_axis();
    let [ux, uy, uz] = input_axes(at, x).map(|u| c_p_pv * u);
    let mut y = x.to_vec();
    y[px] = phi_v.x;
    y[py] = phi_v.y;
    y[pz] = phi_v.z;
    let [sx, sy, sz] = at.ds;
    let [ox, oy, oz] = at.dor;
    y[sx] = ux.y / ux.x;
    y[ox] = -ux.z / ux.x;
    y[oy] = -uy.x / uy.y;
    y[sy] = uy.z / uy.y;
    y[sz] = uz.x / uz.z;
    y[oz] = -uz.y / uz.z;
    y
}

/// How far the first-order transformation is from exact geometry, per state (rad).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameResiduals {
    /// The state in the virtual frame by the first-order formulas (model order).
    pub first_order: Vec<f64>,
    /// The state in the virtual frame by exact geometry ([`exact_virtual_state`]).
    pub exact: Vec<f64>,
    /// Largest |exact − first order| over the misalignments and installation angles, rad.
    pub max_abs: f64,
}

impl FrameResiduals {
    /// Residuals for the physical state `x` and the frame `frame`.
    ///
    /// # Panics
    /// If `x` is shorter than the model's state vector.
    #[must_use]
    pub fn of(at: &FrameStates, x: &[f64], frame: &VirtualFrame) -> Self {
        let first_order = frame.to_virtual(at, x);
        let exact = exact_virtual_state(at, x, frame);
        let max_abs = (0..first_order.len())
            .filter(|&i| at.touches(i))
            .map(|i| (exact[i] - first_order[i]).abs())
            .fold(0.0, f64::max);
        Self {
            first_order,
            exact,
            max_abs,
        }
    }
}

/// $f(x', t) - f(x, t)$ (one entry per dynamic state) and $h(x', t) - h(x, t)$ (one entry
/// per output) for a model with fixed sizes, with the kinematics of `t` computed once.
pub(crate) fn mismatch_in<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    m: &M,
    at: &FrameStates,
    x: &[f64; NX],
    frame: &VirtualFrame,
    t: f64,
) -> ([f64; ND], [f64; NY])
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut xv = *x;
    frame.to_virtual_in_place(at, &mut xv);
    let k = m.kinematics(t);
    let (fv, f) = (m.rates(&xv, &k), m.rates(x, &k));
    let (hv, h) = (m.outputs(&xv, &k), m.outputs(x, &k));
    (
        std::array::from_fn(|i| fv[i] - f[i]),
        std::array::from_fn(|i| hv[i] - h[i]),
    )
}

/// $f(x', t) - f(x, t)$: the dynamics mismatch of the model written in `frame` (module docs),
/// for the physical state `x` (model order) at time `t`, one entry per state with dynamics
/// (the model's order), rad/s.
///
/// # Errors
/// [`FilterError::WrongLength`] when `x` does not have one value per state of the model;
/// [`FilterError::MissingState`] when the model lacks one of the frame's states.
pub fn dynamics_mismatch(
    model: &PlatformModel,
    x: &[f64],
    frame: &VirtualFrame,
    t: f64,
) -> Result<Vec<f64>, FilterError> {
    let at = FrameStates::of(model.states())?;
    with_model!(model, |m| {
        let x = fixed("state", x)?;
        Ok(mismatch_in(&m, &at, &x, frame, t).0.to_vec())
    })
}

/// $h(x', t) - h(x, t)$: the output mismatch (second order in the angles), one entry per
/// output of the model, rad/s.
///
/// # Errors
/// As [`dynamics_mismatch`].
pub fn output_mismatch(
    model: &PlatformModel,
    x: &[f64],
    frame: &VirtualFrame,
    t: f64,
) -> Result<Vec<f64>, FilterError> {
    let at = FrameStates::of(model.states())?;
    with_model!(model, |m| {
        let x = fixed("state", x)?;
        Ok(mismatch_in(&m, &at, &x, frame, t).1.to_vec())
    })
}
