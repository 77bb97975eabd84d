//! # alignlab-model
//!
//! Models of a gimballed (platform) INS levelled on a stationary base and turned about its
//! azimuth axis, after CAO, TANG & WANG, "Alignment of Platform INS Based on Rotation of
//! Azimuth Axis" (2018), and the interface every analysis is written against.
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
//! - [`model`]: the [`AlignmentModel`] trait (states, outputs, f and h generic over the
//!   scalar, Jacobians by automatic differentiation or closed form), the runtime
//!   [`ModelKind`] and [`PlatformModel`], and [`with_model!`].
//! - [`printed`]: the paper's equations as printed (Eqs. 9, 10, 12, 14, 16), the default.
//! - [`gauss_markov`]: Gauss-Markov bias-instability states over any base model (printed,
//!   levelled, caged): the bias b adds to kg0 wherever the base model has it.
//! - [`noise`]: gyro noise as a data sheet states it (ARW, bias instability, RRW).
//! - [`mechanisation`]: the set-up's mechanisation derived from first principles (frames,
//!   gyros, loops, the relabelling symmetry), shared by the consistent models:
//!   [`levelled`] (tilt held by the levelling loops) and [`caged`] (horizontal gimbals
//!   caged to the base), and [`level_loop`] between them (levelling loops of finite
//!   bandwidth, the loop time constant a parameter).
//! - [`tangent`]: the printed model's Jacobians in closed form for hot loops.
//! - [`propagate`]: the one RK4 integrator of state and trajectory sensitivity.
//! - [`kinematics`]: site, turntable and the rotation kinematics of a time (one place).
//! - [`state`]: the named quantities, subsets and value vectors of a model's states.
//! - [`profile`]: rotation profiles ω(t), A(t) in closed form, revolution times.
//! - [`schema`]: JSON Schema of the state and output maps every JSON document shares.
//! - [`units`]: conversions between the field's units and SI (used at the edges only).

pub mod caged;
pub mod error;
pub mod gauss_markov;
pub mod kinematics;
pub mod level_loop;
pub mod levelled;
pub mod mechanisation;
pub mod model;
pub mod noise;
pub mod printed;
pub mod profile;
pub mod propagate;
pub mod schema;
pub mod state;
pub mod tangent;
pub mod target;
pub mod units;

pub use error::ModelError;
pub use kinematics::{Kinematics, Site, Turntable};
pub use model::{
    AlignmentModel, KinematicOps, KinematicScalar, Linearization, ModelInfo, ModelKind,
    PlatformModel, Scalar,
};
pub use noise::{BiasInstability, GyroNoise};
pub use profile::{RateSegment, RotationProfile};
pub use propagate::{Augmented, Midpoint, Propagator, StepSensitivity, propagate_step, rk4_step};
pub use state::{Output, State, StateKind, StateSet, StateValues};
pub use target::{NamedTarget, Target};
