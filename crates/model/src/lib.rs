//! # alignlab-model
//!
//! The model of a gimballed (platform) INS levelled on a stationary base and turned about its
//! azimuth axis, after CAO, TANG & WANG, "Alignment of Platform INS Based on Rotation of
//! Azimuth Axis" (2018).
//!
//! Frames (Section 2.1): n is North-Up-East (x north, y up, z east); the ideal platform frame
//! c is n turned by the azimuth $A_t$ about y,
//!
//! $$ C_n^c = \begin{bmatrix} \cos A_t & 0 & \sin A_t \\ 0 & 1 & 0 \\ -\sin A_t & 0 & \cos A_t
//!    \end{bmatrix} \quad (1) $$
//!
//! and the actual platform frame p is c turned by the small misalignments φx, φy, φz (Eq. 2).
//! The earth rate in n is $(\Omega\cos L, \Omega\sin L, 0)$ (Eq. 3).
//!
//! - [`units`]: conversions between the field's units and SI (used at the edges only).
//! - [`state`]: the 15 named states of Eq. 18 and subsets of them.
//! - [`profile`]: rotation profiles ω(t), A(t) in closed form, revolution times.
//! - [`platform`]: f(X) and h(X) as printed (Eqs. 9, 10, 12, 14, 16), generic over the scalar,
//!   and their Jacobians by automatic differentiation.
//! - [`tangent`]: the same Jacobians in closed form for hot loops, pinned to the automatic
//!   ones by property tests.

pub mod error;
pub mod platform;
pub mod profile;
pub mod state;
pub mod tangent;
pub mod units;

pub use error::ModelError;
pub use platform::{
    Kinematics, Linearization, PlatformModel, Scalar, Site, current_error, linearize,
    misalignment_rate,
};
pub use profile::{RateSegment, RotationProfile};
pub use state::{
    ALL_STATES, N_COEFFICIENTS, N_DYNAMIC, N_OUTPUTS, N_STATES, OUTPUT_NAMES, STATE_NAMES, State,
    StateKind, StateSet, StateValues,
};
