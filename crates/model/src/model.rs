//! The model interface every analysis is written against.
//!
//! A model of the platform's error behaviour is a state vector $X \in \mathbb{R}^{N_X}$ of
//! named quantities, of which $N_D$ have dynamics and the rest are constants, and
//!
//! $$ \dot X_D = f(X, t), \qquad \dot X_C = 0, \qquad y = h(X, t) \in \mathbb{R}^{N_Y}, $$
//!
//! with t entering only through the [`Kinematics`] of the turntable (site and rotation
//! profile, the model's inputs). [`AlignmentModel`] declares the states, outputs and the
//! positions of the dynamic ones as associated constants, and f and h generic over the scalar,
//! so Jacobians come from forward-mode automatic differentiation (num-dual) and cannot drift
//! from f and h. A model may override the Jacobians with closed forms for the hot loops;
//! property tests pin those to the automatic ones.
//!
//! Structure the analyses exploit, declared rather than assumed: the columns of the
//! sensitivity $S = \partial X_D/\partial X(0)$ that can be non-zero are the dynamic states
//! and the constants that appear in f ([`AlignmentModel::ACTIVE`]); the others stay exactly
//! zero because their columns of ∂f/∂X vanish and S starts at $[I \mid 0]$.
//!
//! The sizes are const generic parameters of the trait — $N_X$ states, $N_Y$ outputs,
//! $N_D$ dynamic states, $N_A$ active sensitivity columns — so the per-step work stays on
//! fixed-size, stack-allocated matrices. Runtime selection (`model = "NAME"` in analysis
//! files) goes through [`ModelKind`] and [`with_model!`](crate::with_model), which
//! monomorphises the analysis for each model.

use crate::kinematics::{Kinematics, Site, Turntable};
use crate::profile::RotationProfile;
use crate::state::{Output, State};
use crate::{ModelError, caged, gauss_markov, level_loop, levelled, printed};
use nalgebra::SMatrix;
use num_dual::{DualNum, DualSVec64};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::ops::{Add, Mul, Neg, Sub};

/// The scalar a model is generic over: f64, or a dual number for derivatives.
pub trait Scalar: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Scalar for T {}

/// The scalar of a [`Kinematics`]: f64, or the model's scalar D when f and h are
/// differentiated with respect to the rotation ([`AlignmentModel::rates_at`]).
pub trait KinematicScalar: Copy + Mul<Output = Self> + Neg<Output = Self> {}
impl<T: Copy + Mul<Output = T> + Neg<Output = T>> KinematicScalar for T {}

/// The arithmetic between a state scalar and a kinematic scalar K that the model equations
/// use (every [`Scalar`] has it with K = f64 and with K = itself).
pub trait KinematicOps<K>:
    Mul<K, Output = Self> + Add<K, Output = Self> + Sub<K, Output = Self> + Sized
{
}
impl<T, K> KinematicOps<K> for T where
    T: Mul<K, Output = T> + Add<K, Output = T> + Sub<K, Output = T>
{
}

/// f, h and their Jacobians at one point and time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linearization<const NX: usize, const NY: usize, const ND: usize> {
    /// f(X): the rates of the dynamic states.
    pub f: [f64; ND],
    /// h(X): the outputs.
    pub h: [f64; NY],
    /// ∂f/∂X (rows: the dynamic states; the constant states' rows are zero).
    pub df: SMatrix<f64, ND, NX>,
    /// H = ∂h/∂X.
    pub dh: SMatrix<f64, NY, NX>,
}

/// A model of the platform's errors: states, outputs, dynamics f and output h.
///
/// `NX` states, `NY` outputs, `ND` of the states with dynamics, `NA` columns of the state
/// sensitivity that can be non-zero (module docs).
pub trait AlignmentModel<const NX: usize, const NY: usize, const ND: usize, const NA: usize>:
    Clone + std::fmt::Debug + Send + Sync
{
    /// The states, in the model's order.
    const STATES: [State; NX];
    /// The outputs, in the model's order.
    const OUTPUTS: [Output; NY];
    /// Positions (in [`Self::STATES`]) of the states with dynamics, increasing.
    const DYNAMIC: [usize; ND];
    /// Positions of the sensitivity columns that can be non-zero: [`Self::DYNAMIC`] first, in
    /// order, then every constant state that appears in f.
    const ACTIVE: [usize; NA];

    /// The site and rotation profile the model is driven by.
    fn turntable(&self) -> Turntable<'_>;

    /// The kinematics at `t`, s.
    #[inline]
    fn kinematics(&self, t: f64) -> Kinematics {
        self.turntable().at(t)
    }

    /// The longest RK4 step, s, that integrates the model's fastest mode accurately; the
    /// integrator ([`crate::propagate`]) splits a longer step into equal parts. Unbounded
    /// (the default) for models without a stiff mode.
    #[inline]
    fn max_step(&self) -> f64 {
        f64::INFINITY
    }

    /// f(X): the rates of the dynamic states, in the order of [`Self::DYNAMIC`].
    fn rates<D: Scalar>(&self, x: &[D; NX], k: &Kinematics) -> [D; ND];

    /// h(X): the outputs, in the order of [`Self::OUTPUTS`].
    fn outputs<D: Scalar>(&self, x: &[D; NX], k: &Kinematics) -> [D; NY];

    /// f(X) with kinematics of the state's scalar: the same equations as [`Self::rates`]
    /// (equal to it for kinematics lifted from f64, [`Kinematics::lift`]), so f can be
    /// differentiated with respect to s = sin A, c = cos A and V, i.e. with respect to the
    /// rotation profile.
    fn rates_at<D: Scalar>(&self, x: &[D; NX], k: &Kinematics<D>) -> [D; ND];

    /// h(X) with kinematics of the state's scalar (as [`Self::rates_at`] for [`Self::outputs`]).
    fn outputs_at<D: Scalar>(&self, x: &[D; NX], k: &Kinematics<D>) -> [D; NY];

    /// f, h, ∂f/∂X and ∂h/∂X at `x` by forward-mode automatic differentiation.
    fn linearize(&self, x: &[f64; NX], k: &Kinematics) -> Linearization<NX, NY, ND> {
        let xd: [DualSVec64<NX>; NX] =
            std::array::from_fn(|i| DualSVec64::<NX>::from_re(x[i]).derivative(i));
        let fd = self.rates(&xd, k);
        let hd = self.outputs(&xd, k);
        Linearization {
            f: fd.map(|d| d.re),
            h: hd.map(|d| d.re),
            df: jacobian_rows(&fd),
            dh: jacobian_rows(&hd),
        }
    }

    /// ∂f/∂X (ND × NX). Default: automatic differentiation; models override it with a closed
    /// form for hot loops.
    fn dynamics_jacobian(&self, x: &[f64; NX], k: &Kinematics) -> SMatrix<f64, ND, NX> {
        self.linearize(x, k).df
    }

    /// H = ∂h/∂X (NY × NX). Default: automatic differentiation.
    fn output_jacobian(&self, x: &[f64; NX], k: &Kinematics) -> SMatrix<f64, NY, NX> {
        self.linearize(x, k).dh
    }

    /// ∂f/∂X restricted to the [`Self::ACTIVE`] columns (ND × NA): the compact tangent the
    /// sensitivity integrator runs on. Default: from [`Self::dynamics_jacobian`].
    #[inline]
    fn active_tangent(&self, x: &[f64; NX], k: &Kinematics) -> SMatrix<f64, ND, NA> {
        let full = self.dynamics_jacobian(x, k);
        SMatrix::from_fn(|i, j| full[(i, Self::ACTIVE[j])])
    }
}

fn jacobian_rows<const NX: usize, const R: usize>(d: &[DualSVec64<NX>; R]) -> SMatrix<f64, R, NX> {
    SMatrix::from_fn(|i, j| d[i].eps.unwrap_generic(nalgebra::Const::<NX>, nalgebra::U1)[j])
}

/// The models alignlab has, as analysis files name them (`model = "NAME"`).
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "name", rename_all = "snake_case")]
pub enum ModelKind {
    /// The paper's equations exactly as printed (Eqs. 9, 10, 12, 14, 16). The default.
    #[default]
    Printed,
    /// The printed model with a first-order Gauss-Markov bias-instability state per gyro.
    PrintedGaussMarkov {
        /// Correlation time τ of the three bias processes, s.
        bias_correlation_time_s: f64,
    },
    /// A consistent mechanisation: the tilt held constant by the levelling loops
    /// ([`crate::levelled`]).
    Levelled,
    /// A consistent mechanisation: the horizontal gimbals caged to the base, the tilt
    /// rotating with the turntable ([`crate::caged`]).
    Caged,
    /// The levelled mechanisation with a first-order Gauss-Markov bias-instability state per
    /// gyro ([`crate::gauss_markov`]).
    LevelledGaussMarkov {
        /// Correlation time τ of the three bias processes, s.
        bias_correlation_time_s: f64,
    },
    /// The caged mechanisation with a first-order Gauss-Markov bias-instability state per
    /// gyro ([`crate::gauss_markov`]).
    CagedGaussMarkov {
        /// Correlation time τ of the three bias processes, s.
        bias_correlation_time_s: f64,
    },
    /// A consistent mechanisation between the two: levelling loops of finite bandwidth pull
    /// the caged coning tilt to the accelerometer equilibrium ([`crate::level_loop`]).
    LevelLoop {
        /// The loop's time constant T = 1/K, s.
        loop_time_constant_s: f64,
    },
}

/// What `alignlab models` lists of a model.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct ModelInfo {
    /// The name used in analysis files.
    pub name: &'static str,
    /// One sentence on what the model is.
    pub description: &'static str,
    /// The states, in the model's order.
    #[schemars(with = "Vec<crate::State>")]
    pub states: Vec<&'static str>,
    /// The states with dynamics.
    #[schemars(with = "Vec<crate::State>")]
    pub dynamic_states: Vec<&'static str>,
    /// The outputs.
    #[schemars(with = "Vec<crate::Output>")]
    pub outputs: Vec<&'static str>,
    /// The frame in which the model's equations hold.
    pub frame: &'static str,
    /// What the gyro-axes azimuth (the named target `gyro_azimuth`, φy + Δox) is under
    /// this model, and whether the currents determine it.
    pub gyro_azimuth: &'static str,
}

/// Default correlation time of the Gauss-Markov bias states, s (one hour: a typical
/// navigation-grade bias-instability time constant).
pub const DEFAULT_BIAS_CORRELATION_TIME_S: f64 = 3600.0;

/// The correlation times a Gauss-Markov bias state may have, s: from 1 s (bias-instability
/// time constants are minutes to hours; at 1 s the decay is still stable for the RK4 steps
/// of every analysis, ≤ 1 s) to 1e16 s (the bias is then constant for any run).
pub const GAUSS_MARKOV_TAU_RANGE_S: (f64, f64) = (1.0, 1e16);

impl ModelKind {
    /// The names of every model, in a fixed order.
    pub const NAMES: [&'static str; 7] = [
        "printed",
        "printed_gauss_markov",
        "levelled",
        "caged",
        "levelled_gauss_markov",
        "caged_gauss_markov",
        "level_loop",
    ];

    /// The model called `name`, with its parameters at their defaults.
    ///
    /// # Errors
    /// [`ModelError::UnknownModel`] for a name that is not one of [`ModelKind::NAMES`].
    pub fn from_name(name: &str) -> Result<Self, ModelError> {
        match name {
            "printed" => Ok(Self::Printed),
            "printed_gauss_markov" => Ok(Self::PrintedGaussMarkov {
                bias_correlation_time_s: DEFAULT_BIAS_CORRELATION_TIME_S,
            }),
            "levelled" => Ok(Self::Levelled),
            "caged" => Ok(Self::Caged),
            "levelled_gauss_markov" => Ok(Self::LevelledGaussMarkov {
                bias_correlation_time_s: DEFAULT_BIAS_CORRELATION_TIME_S,
            }),
            "caged_gauss_markov" => Ok(Self::CagedGaussMarkov {
                bias_correlation_time_s: DEFAULT_BIAS_CORRELATION_TIME_S,
            }),
            "level_loop" => Ok(Self::LevelLoop {
                loop_time_constant_s: level_loop::DEFAULT_LOOP_TIME_CONSTANT_S,
            }),
            _ => Err(ModelError::UnknownModel {
                name: name.to_owned(),
                expected: Self::NAMES.join(" "),
            }),
        }
    }

    /// The printed model with Gauss-Markov bias states of correlation time `tau_s`.
    ///
    /// # Errors
    /// A correlation time outside [`GAUSS_MARKOV_TAU_RANGE_S`] (not finite, or so short that
    /// the bias decay −b/τ is stiff against the integration steps and overflows).
    pub fn printed_gauss_markov(tau_s: f64) -> Result<Self, ModelError> {
        Self::Printed.with_bias_states(tau_s)
    }

    /// This model with Gauss-Markov bias states of correlation time `tau_s` (a model that
    /// has them: the same model with `tau_s`).
    ///
    /// # Errors
    /// A correlation time outside [`GAUSS_MARKOV_TAU_RANGE_S`] (not finite, or so short that
    /// the bias decay −b/τ is stiff against the integration steps and overflows);
    /// [`ModelError::InvalidParameter`] for the level loop, which has no Gauss-Markov variant.
    pub fn with_bias_states(self, tau_s: f64) -> Result<Self, ModelError> {
        let bias_correlation_time_s = tau_s;
        // Every model, by its base: a new model is a compile error here until it says which
        // bias-state model it has (or that it has none).
        let with_bias = match self {
            Self::Printed | Self::PrintedGaussMarkov { .. } => Self::PrintedGaussMarkov {
                bias_correlation_time_s,
            },
            Self::Levelled | Self::LevelledGaussMarkov { .. } => Self::LevelledGaussMarkov {
                bias_correlation_time_s,
            },
            Self::Caged | Self::CagedGaussMarkov { .. } => Self::CagedGaussMarkov {
                bias_correlation_time_s,
            },
            Self::LevelLoop { .. } => {
                return Err(ModelError::InvalidParameter {
                    name: "bias_correlation_time_s",
                    value: tau_s,
                    expected: "no value: model level_loop has no bias-instability states",
                });
            }
        };
        let (lo, hi) = GAUSS_MARKOV_TAU_RANGE_S;
        if !(tau_s.is_finite() && (lo..=hi).contains(&tau_s)) {
            return Err(ModelError::InvalidParameter {
                name: "bias_correlation_time_s",
                value: tau_s,
                expected: "a correlation time from 1 s to 1e16 s",
            });
        }
        Ok(with_bias)
    }

    /// The model without bias-instability states: itself, or the base of a Gauss-Markov
    /// model.
    #[must_use]
    pub fn base(self) -> Self {
        match self {
            Self::Printed | Self::PrintedGaussMarkov { .. } => Self::Printed,
            Self::Levelled | Self::LevelledGaussMarkov { .. } => Self::Levelled,
            Self::Caged | Self::CagedGaussMarkov { .. } => Self::Caged,
            Self::LevelLoop { .. } => self,
        }
    }

    /// The loop time constant of the level-loop model, s (`None`: another model).
    #[must_use]
    pub fn loop_time_constant_s(&self) -> Option<f64> {
        match *self {
            Self::LevelLoop {
                loop_time_constant_s,
            } => Some(loop_time_constant_s),
            _ => None,
        }
    }

    /// The level-loop model with loop time constant `t_s`.
    ///
    /// # Errors
    /// A time constant outside [`level_loop::LOOP_TIME_CONSTANT_RANGE_S`].
    pub fn level_loop(t_s: f64) -> Result<Self, ModelError> {
        Ok(Self::LevelLoop {
            loop_time_constant_s: level_loop::check_time_constant(t_s)?,
        })
    }

    /// The correlation time of the model's bias-instability states, s (`None`: it has none).
    #[must_use]
    pub fn bias_correlation_time_s(&self) -> Option<f64> {
        match *self {
            Self::PrintedGaussMarkov {
                bias_correlation_time_s,
            }
            | Self::LevelledGaussMarkov {
                bias_correlation_time_s,
            }
            | Self::CagedGaussMarkov {
                bias_correlation_time_s,
            } => Some(bias_correlation_time_s),
            Self::Printed | Self::Levelled | Self::Caged | Self::LevelLoop { .. } => None,
        }
    }

    /// Whether the model's parameters are valid (a bias correlation time in
    /// [`GAUSS_MARKOV_TAU_RANGE_S`] for a model with bias states, a loop time constant in
    /// [`level_loop::LOOP_TIME_CONSTANT_RANGE_S`] for the level loop).
    ///
    /// # Errors
    /// As [`Self::with_bias_states`].
    pub fn validated(self) -> Result<Self, ModelError> {
        if let Some(t) = self.loop_time_constant_s() {
            return Self::level_loop(t);
        }
        match self.bias_correlation_time_s() {
            Some(tau) => self.with_bias_states(tau),
            None => Ok(self),
        }
    }

    /// Every model, with default parameters.
    #[must_use]
    pub fn all() -> Vec<Self> {
        Self::NAMES
            .iter()
            .map(|n| Self::from_name(n).expect("every listed name is a model"))
            .collect()
    }

    /// Whether this is the paper's printed model (the default).
    #[must_use]
    pub fn is_printed(&self) -> bool {
        matches!(self, Self::Printed)
    }

    /// The name used in analysis files.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::Printed => Self::NAMES[0],
            Self::PrintedGaussMarkov { .. } => Self::NAMES[1],
            Self::Levelled => Self::NAMES[2],
            Self::Caged => Self::NAMES[3],
            Self::LevelledGaussMarkov { .. } => Self::NAMES[4],
            Self::CagedGaussMarkov { .. } => Self::NAMES[5],
            Self::LevelLoop { .. } => Self::NAMES[6],
        }
    }

    /// The model's states, in its order.
    #[must_use]
    pub fn states(&self) -> &'static [State] {
        match self {
            Self::Printed => &printed::STATES,
            Self::PrintedGaussMarkov { .. } => &gauss_markov::on_printed::STATES,
            Self::Levelled => &levelled::STATES,
            Self::Caged => &caged::STATES,
            Self::LevelledGaussMarkov { .. } => &gauss_markov::on_levelled::STATES,
            Self::CagedGaussMarkov { .. } => &gauss_markov::on_caged::STATES,
            Self::LevelLoop { .. } => &level_loop::STATES,
        }
    }

    /// The model's outputs, in its order.
    #[must_use]
    pub fn outputs(&self) -> &'static [Output] {
        match self {
            Self::Printed => &printed::OUTPUTS,
            Self::PrintedGaussMarkov { .. } => &gauss_markov::on_printed::OUTPUTS,
            Self::Levelled => &levelled::OUTPUTS,
            Self::Caged => &caged::OUTPUTS,
            Self::LevelledGaussMarkov { .. } => &gauss_markov::on_levelled::OUTPUTS,
            Self::CagedGaussMarkov { .. } => &gauss_markov::on_caged::OUTPUTS,
            Self::LevelLoop { .. } => &level_loop::OUTPUTS,
        }
    }

    /// The positions of the states with dynamics.
    #[must_use]
    pub fn dynamic_positions(&self) -> &'static [usize] {
        match self {
            Self::Printed => &printed::DYNAMIC,
            Self::PrintedGaussMarkov { .. } => &gauss_markov::on_printed::DYNAMIC,
            Self::Levelled => &levelled::DYNAMIC,
            Self::Caged => &caged::DYNAMIC,
            Self::LevelledGaussMarkov { .. } => &gauss_markov::on_levelled::DYNAMIC,
            Self::CagedGaussMarkov { .. } => &gauss_markov::on_caged::DYNAMIC,
            Self::LevelLoop { .. } => &level_loop::DYNAMIC,
        }
    }

    /// Whether `state` is one of the model's states with dynamics.
    #[must_use]
    pub fn is_dynamic(&self, state: State) -> bool {
        crate::state::position(self.states(), state)
            .is_some_and(|i| self.dynamic_positions().contains(&i))
    }

    /// The description `alignlab models` lists.
    #[must_use]
    pub fn info(&self) -> ModelInfo {
        let (description, frame) = match self {
            Self::Printed => (printed::DESCRIPTION, printed::FRAME),
            Self::PrintedGaussMarkov { .. } => (
                gauss_markov::on_printed::DESCRIPTION,
                gauss_markov::on_printed::FRAME,
            ),
            Self::Levelled => (levelled::DESCRIPTION, levelled::FRAME),
            Self::Caged => (caged::DESCRIPTION, caged::FRAME),
            Self::LevelledGaussMarkov { .. } => (
                gauss_markov::on_levelled::DESCRIPTION,
                gauss_markov::on_levelled::FRAME,
            ),
            Self::CagedGaussMarkov { .. } => (
                gauss_markov::on_caged::DESCRIPTION,
                gauss_markov::on_caged::FRAME,
            ),
            Self::LevelLoop { .. } => (level_loop::DESCRIPTION, level_loop::FRAME),
        };
        let gyro_azimuth = match self {
            Self::Printed | Self::PrintedGaussMarkov { .. } => printed::GYRO_AZIMUTH,
            Self::Levelled | Self::LevelledGaussMarkov { .. } => levelled::GYRO_AZIMUTH,
            Self::Caged | Self::CagedGaussMarkov { .. } => caged::GYRO_AZIMUTH,
            Self::LevelLoop { .. } => level_loop::GYRO_AZIMUTH,
        };
        let states = self.states();
        ModelInfo {
            name: self.name(),
            description,
            gyro_azimuth,
            states: states.iter().map(|s| s.name()).collect(),
            dynamic_states: self
                .dynamic_positions()
                .iter()
                .map(|&i| states[i].name())
                .collect(),
            outputs: self.outputs().iter().map(|o| o.name()).collect(),
            frame,
        }
    }
}

/// A platform on a stationary base at a site, turned by a rotation profile, described by
/// one of the models: what every analysis takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct PlatformModel {
    /// Where the platform stands.
    pub site: Site,
    /// How it is turned about its azimuth axis.
    pub profile: RotationProfile,
    /// Which model describes its errors (the printed one unless stated).
    #[serde(default, skip_serializing_if = "ModelKind::is_printed")]
    pub kind: ModelKind,
}

impl PlatformModel {
    /// The printed model of `profile` at `site`.
    #[must_use]
    pub fn new(site: Site, profile: RotationProfile) -> Self {
        Self {
            site,
            profile,
            kind: ModelKind::Printed,
        }
    }

    /// The same platform described by the model `kind`.
    #[must_use]
    pub fn with_kind(mut self, kind: ModelKind) -> Self {
        self.kind = kind;
        self
    }

    /// The turntable (site and profile).
    #[must_use]
    pub fn turntable(&self) -> Turntable<'_> {
        Turntable::new(&self.site, &self.profile)
    }

    /// Kinematics at time `t`.
    #[must_use]
    pub fn kinematics(&self, t: f64) -> Kinematics {
        self.turntable().at(t)
    }

    /// The model's states, in its order.
    #[must_use]
    pub fn states(&self) -> &'static [State] {
        self.kind.states()
    }

    /// The model's outputs, in its order.
    #[must_use]
    pub fn outputs(&self) -> &'static [Output] {
        self.kind.outputs()
    }
}

/// Run `$body` with `$m` bound to the concrete model of a [`PlatformModel`]: the one place
/// runtime model selection becomes a monomorphised analysis. Every arm is listed, so a new
/// model does not compile until it is handled here.
///
/// ```
/// use alignlab_model::{AlignmentModel, PlatformModel, RotationProfile, Site, with_model};
///
/// // An analysis written once, for any model; the sizes are inferred from the model.
/// fn output_count<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
///     m: &M,
/// ) -> usize
/// where
///     M: AlignmentModel<NX, NY, ND, NA>,
/// {
///     m.outputs(&[0.0; NX], &m.kinematics(1.0)).len()
/// }
///
/// let platform = PlatformModel::new(Site::new(0.7).unwrap(), RotationProfile::scheme_ii());
/// assert_eq!(with_model!(&platform, |m| output_count(&m)), 2);
/// ```
#[macro_export]
macro_rules! with_model {
    ($platform:expr, |$m:ident| $body:expr) => {{
        let platform: &$crate::PlatformModel = $platform;
        match platform.kind {
            $crate::ModelKind::Printed => {
                let $m = $crate::printed::Printed::new(&platform.site, &platform.profile);
                $body
            }
            $crate::ModelKind::PrintedGaussMarkov {
                bias_correlation_time_s,
            } => {
                let $m = $crate::gauss_markov::PrintedGaussMarkov::new(
                    &platform.site,
                    &platform.profile,
                    bias_correlation_time_s,
                );
                $body
            }
            $crate::ModelKind::Levelled => {
                let $m = $crate::levelled::Levelled::new(&platform.site, &platform.profile);
                $body
            }
            $crate::ModelKind::Caged => {
                let $m = $crate::caged::Caged::new(&platform.site, &platform.profile);
                $body
            }
            $crate::ModelKind::LevelledGaussMarkov {
                bias_correlation_time_s,
            } => {
                let $m = $crate::gauss_markov::LevelledGaussMarkov::new(
                    &platform.site,
                    &platform.profile,
                    bias_correlation_time_s,
                );
                $body
            }
            $crate::ModelKind::CagedGaussMarkov {
                bias_correlation_time_s,
            } => {
                let $m = $crate::gauss_markov::CagedGaussMarkov::new(
                    &platform.site,
                    &platform.profile,
                    bias_correlation_time_s,
                );
                $body
            }
            $crate::ModelKind::LevelLoop {
                loop_time_constant_s,
            } => {
                let $m = $crate::level_loop::LevelLoop::new(
                    &platform.site,
                    &platform.profile,
                    loop_time_constant_s,
                );
                $body
            }
        }
    }};
}
