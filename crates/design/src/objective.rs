//! The design objective — the bound at T of the design's target (φy unless the analysis names
//! another), or another objective of the information — and its exact gradient with respect
//! to the knots.
//!
//! # The objective
//! As in the sweep crate: the output sensitivity $\Sigma_k = \partial y(t_k)/\partial X(0)$,
//! $G = \sum_k\Sigma_k^T\Sigma_k$, $\tilde J = I + w\,D G_{ee} D$ with $w = 1/\sigma^2$ (white
//! measurement noise, [`NoiseModel`]) and $D = \mathrm{diag}(\sigma_{0,e})$, and
//!
//! $$ \varphi = \sqrt{\tilde\psi^T\tilde J^{-1}\tilde\psi}, \qquad
//!    \tilde\psi_a = \Big(\sum_{i\ \mathrm{dynamic}} c_i\,S_N[i, e_a]
//!    + c_{e_a}[e_a\ \mathrm{constant}]\Big)\sigma_{0,a} \quad (D2) $$
//!
//! (the final-time bound of the target τ = cᵀX(T), the sweep crate's (T1); $S_N$ the state
//! sensitivity at T; for φy, $c = e_{\varphi_y}$ and $\tilde\psi_a = S_N[\varphi_y, e_a]
//! \sigma_{0,a}$).
//!
//! **The design's quantity.** `target_bound` and the information objectives (D5) report the
//! bound of the analysis's target; the `phi_y_*` objectives are about φy, and so is the bound
//! they report ([`DesignObjective::target`] names it). Before a design optimises a quantity
//! it checks that the outputs can determine it ([`DesignObjective::require_estimable`]).
//!
//! # The gradient without differentiating matrices
//! With $u = \tilde J^{-1}\tilde\psi$ and the full-state vector $v$ ($v_{e_a} = \sigma_{0,a}u_a$,
//! zero elsewhere), the first variation of (D2) is
//!
//! $$ d\varphi^2 = 2u^T d\tilde\psi - u^T d\tilde J\,u
//!    = d\Big[\,2\,c_D^T S_N v - w\sum_k\lVert\Sigma_k v\rVert^2\Big]_{v\ \text{fixed}}
//!    \quad (D3) $$
//!
//! ($c_D$ the target's weights on the states with dynamics; the constant states' part of (D2)
//! does not depend on the profile; $c_D^TS_Nv = (S_Nv)_{\varphi_y}$ for φy)
//!
//! and $S v = y$ is the trajectory's directional derivative along v: it solves
//! $\dot y = \partial f/\partial X\,\[y; v_C\]$, $y(0) = v_D$, with $\Sigma_k v = \partial
//! h/\partial X\,[y_k; v_C]$. So the gradient of the bound is the gradient of a *scalar*
//! functional of the $2N_D$-dimensional system $z = (x, y)$ — no matrix is differentiated.
//!
//! # The adjoint
//! The knots enter only through the kinematics $\kappa = (s, c, V)$ at the RK4 evaluation
//! times. A reverse sweep of the discrete RK4 steps (the exact derivative of the arithmetic
//! the objective does, not of a continuous adjoint ODE) carries $\lambda = \partial Q/\partial
//! z$ backwards, starting from $\lambda_y = 2c_D$ at T ($\lambda_{y,\varphi_y} = 2$ for φy); at each sample it adds
//! $-2w\,(\Sigma_k v)^T\partial(\Sigma_k v)/\partial z$; through each step, with stage Jacobians
//! $J_i = \partial F/\partial z$ and $K_i = \partial F/\partial\kappa$ of $F(z,\kappa) = (f,\
//! f_X[y; v_C])$,
//!
//! $$ a_4 = \tfrac h6\lambda,\ a_3 = a_2 = \tfrac h3\lambda,\ a_1 = \tfrac h6\lambda;\quad
//!    b_i = J_i^T a_i,\ \lambda \mathrel{+}= b_i,\ a_{i-1} \mathrel{+}= c_i b_i\ (c_4 = h,
//!    c_3 = c_2 = h/2);\quad \partial Q/\partial\kappa_i \mathrel{+}= K_i^T a_i \quad (D4) $$
//!
//! $J_i$ and $K_i$ come from one evaluation of the model's generic f and h
//! ([`AlignmentModel::rates_at`]) in hyper-dual numbers: the first derivative part carries
//! the direction $\[y; v_C\]$ (so its value is $f_X\[y; v_C\]$), the second the $N_D + 2$ inputs
//! $(x, A, V)$, with $s = \sin A$ and $c = \cos A$ seeded as functions of A
//! ($\partial s/\partial A = c$, $\partial c/\partial A = -s$: the chain rule
//! $\partial Q/\partial A = c\,\partial Q/\partial s - s\,\partial Q/\partial c$ done inside
//! the numbers); the mixed part is $\partial(f_X\[y;v_C\])/\partial(x, A, V)$. The columns of
//! $y$ need no derivative part of their own, because F is linear in y:
//! $\partial(f_X\[y; v_C\])/\partial y = \partial f/\partial x$ (the first $N_D$ columns of the
//! second part) and $\partial f/\partial y = 0$. Finally
//! $\partial Q/\partial\omega = \partial Q/\partial V$, through (D1) to the knots, and
//! $\partial\varphi/\partial q = (\partial Q/\partial q)/(2\varphi)$.
//!
//! # The other objectives (D5)
//! Every objective of the sweep that is a function of the information reduces to the same
//! kind of functional, $Q = c_\psi(S_Nv)_{\varphi_y} + c_G\sum_k\lVert\Sigma_kv\rVert^2$
//! at fixed v (one adjoint sweep each), because $d(l^TGl) = d\sum_k\lVert\Sigma_kl\rVert^2$
//! at fixed l, and any $\mathrm{tr}(M\,dG)$ with $M = \sum_i l_il_i^T$ is a sum of them:
//!
//! | objective (internal value) | differential | functionals |
//! |---|---|---|
//! | `phi_y_bound` φ | (D3)$/(2\varphi)$ | 1 |
//! | `phi_y_characteristic` $-\sqrt{G_{yy}}$ | $-dG_{yy}/(2\sqrt{G_{yy}})$ | 1, $v = e_{\varphi_y}$ |
//! | `phi_y_variance_reduction` $\varphi^2/\pi^2 - 1$, $\pi^2 = \lVert\tilde\psi\rVert^2$ | $d\varphi^2/\pi^2 - \varphi^2 d\pi^2/\pi^4$, $d\pi^2 = 2(dS_N v')_{\varphi_y}$, $v'_{e_a} = \sigma_{0,a}\tilde\psi_a$ | 2 |
//! | `d_optimality` $-\log\det\tilde J$ | $-w\sum_i d(l_i^TGl_i)$, $l_i = D L^{-T}e_i$ | n |
//! | `a_optimality` $\mathrm{tr}\,\tilde J^{-1}$ | $-w\sum_i d(l_i^TGl_i)$, $l_i = D\tilde J^{-1}e_i$ | n |
//! | `e_optimality` $-\lambda_{\min}(\tilde J)$ | $-w\,d(l^TGl)$, $l = Du$ (u its unit eigenvector) | 1 |
//!
//! so the D- and A-optimal gradients cost n adjoint sweeps (n estimated states). E-optimality
//! needs a simple smallest eigenvalue and is refused where it is repeated (with every state
//! estimated the smallest eigenvalues of $\tilde J$ cluster at 1, directions the data leave
//! at their prior). The SOM objectives are not functions of the information; their
//! gradient is that of a singular value of the stripped observability matrix ([`som`]),
//! refused where the SOM is rank-deficient or the singular value is repeated. Under noise
//! that drives the states only the φy bound is defined ([`riccati`]).
//!
//! # Kinematics
//! As in the sweep crate's evaluator, the sine and cosine of the azimuth are computed once
//! per RK4 step (at its end, exactly); the midpoint's come from the step's start by angle
//! addition ([`Midpoint::AngleAddition`], equal to `sin_cos` to round-off). The forward and
//! the reverse sweep use the same kinematics, bit for bit, so the gradient is that of the
//! value computed; [`DesignObjective::with_midpoint`] selects the exact midpoints instead
//! (the tests pin the two to each other).
//!
//! Cost: one objective evaluation, one forward sweep of the $2N_D$ system in hyper-duals
//! (storing the stage Jacobians) and one reverse sweep — independent of the number of knots.

use crate::error::DesignError;
use crate::knots::{KnotGradient, KnotGrid};
use alignlab_model::GyroNoise;
use alignlab_model::{
    AlignmentModel, Augmented, Kinematics, Midpoint, PlatformModel, Propagator, State, StateSet,
    Turntable, with_model,
};
use alignlab_sweep::{EvalSettings, Evaluator, ObjectiveKind, Objectives, Workspace};
use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::{Derivative, HyperDualSVec64};
use serde::{Deserialize, Serialize};

pub mod riccati;
pub mod som;

/// The noise the bound assumes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NoiseModel {
    /// White noise of 1σ `sigma` (rad/s) on every output: the bound is the Fisher
    /// information's (D2).
    White {
        /// 1σ per output, rad/s.
        sigma: f64,
    },
    /// White noise of 1σ `sigma` on every output and the gyro noise `gyro`'s process terms
    /// (Gauss-Markov bias instability on the bias states, rate random walk on kg0) driving
    /// the estimated states: the bound is the Riccati recursion's ([`riccati`] (R1)).
    Driven {
        /// 1σ per output, rad/s.
        sigma: f64,
        /// The gyro noise whose process terms drive the states.
        gyro: GyroNoise,
    },
}

impl NoiseModel {
    /// The 1σ per output, rad/s.
    #[must_use]
    pub fn sigma(&self) -> f64 {
        match self {
            Self::White { sigma } | Self::Driven { sigma, .. } => *sigma,
        }
    }

    /// $w = 1/\sigma^2$.
    fn weight(&self) -> f64 {
        1.0 / (self.sigma() * self.sigma())
    }
}

/// Kinematics at the start, midpoint and end of one RK4 step.
type StepKinematics = [Kinematics; 3];

/// The design problem's objective: the φy bound at T of the profile of the knot rates.
#[derive(Clone, Debug)]
pub struct DesignObjective {
    grid: KnotGrid,
    settings: EvalSettings,
    evaluator: Evaluator,
    /// Model positions of the estimated states.
    idx: Vec<usize>,
    /// Their prior σ.
    sd: Vec<f64>,
    nominal: Vec<f64>,
    noise: NoiseModel,
    samples: usize,
    /// How the midpoint kinematics of an RK4 step are computed (module docs).
    midpoint: Midpoint,
    /// The process variance per sampling interval of each state of the model (zero under
    /// white noise), from [`NoiseModel::Driven`]'s gyro noise (Eqs. N3, N4).
    process_variance: Vec<f64>,
    /// What is minimised (its internal value: smaller is better).
    objective: ObjectiveKind,
    /// The weights c of the design's quantity over the model's states (φy for the `phi_y_*`
    /// objectives, the target otherwise).
    target: Vec<f64>,
    /// Whether that quantity is φy itself (the arithmetic of φy's bound is then kept as is).
    target_is_phi_y: bool,
}

/// A value and its gradient.
#[derive(Clone, Debug, PartialEq)]
pub struct ValueGradient {
    /// φy bound at T, rad.
    pub value: f64,
    /// ∂φ/∂q_j, rad per rad/s.
    pub gradient: Vec<f64>,
}

impl DesignObjective {
    /// The objective of designs on `grid` under `settings` (the sweep crate's evaluation
    /// settings: model, site, estimated states, nominal point, priors, noise, sampling).
    ///
    /// # Errors
    /// Invalid settings; an objective other than the φy bound; an alignment shorter than
    /// one sample.
    pub fn new(
        grid: KnotGrid,
        settings: &EvalSettings,
        objective: ObjectiveKind,
    ) -> Result<Self, DesignError> {
        match objective {
            ObjectiveKind::PhiYBound
            | ObjectiveKind::TargetBound
            | ObjectiveKind::PhiYCharacteristic
            | ObjectiveKind::PhiYVarianceReduction
            | ObjectiveKind::DOptimality
            | ObjectiveKind::AOptimality
            | ObjectiveKind::EOptimality
            | ObjectiveKind::SomMinSingularValue
            | ObjectiveKind::SomConditionNumber => {}
        }
        let mut settings = settings.clone();
        // The design's quantity: φy for the objectives about φy, the target otherwise; the
        // evaluator's target is that quantity, so its `target_bound` is the design's bound.
        if objective.is_about_phi_y() {
            settings.target = None;
        }
        // The evaluator (for any profile) computes the bound and the design's objective.
        settings.compute = vec![ObjectiveKind::PhiYBound];
        if objective != ObjectiveKind::PhiYBound {
            settings.compute.push(objective);
        }
        let evaluator = Evaluator::new(&settings)?;
        let states = settings.model.states();
        let set = evaluator.state_set();
        let idx = set.indices();
        let sd = idx.iter().map(|&i| settings.prior_sigma[i]).collect();
        let samples = evaluator.sample_count(grid.duration_s);
        if samples == 0 {
            return Err(DesignError::InvalidValue {
                key: "design.duration_s".into(),
                expected: format!(
                    "at least one sampling interval ({} s)",
                    settings.sample_interval_s
                ),
                found: grid.duration_s,
            });
        }
        debug_assert_eq!(states.len(), settings.nominal.len());
        let target = evaluator.target_weights().to_vec();
        let target_is_phi_y = evaluator.target().single_state() == Some(State::PhiY);
        Ok(Self {
            target,
            target_is_phi_y,
            grid,
            noise: NoiseModel::White {
                sigma: settings.noise_sigma,
            },
            nominal: settings.nominal.clone(),
            settings,
            evaluator,
            idx,
            sd,
            samples,
            midpoint: Midpoint::AngleAddition,
            process_variance: vec![0.0; states.len()],
            objective,
        })
    }

    /// The same objective under the noise `noise` (default: white noise of the settings'
    /// σ). A driven noise needs the states it drives in the model (a bias instability the
    /// Gauss-Markov bias states of the same τ), and its σ must be the settings'.
    ///
    /// # Errors
    /// A σ that is not the settings' noise; a gyro noise that drives a state the model
    /// does not carry, or bias states of another correlation time.
    pub fn with_noise(mut self, noise: NoiseModel) -> Result<Self, DesignError> {
        if noise.sigma() != self.settings.noise_sigma {
            return Err(DesignError::InvalidValue {
                key: "design noise σ".into(),
                expected: format!(
                    "the evaluation settings' measurement noise {} rad/s",
                    self.settings.noise_sigma
                ),
                found: noise.sigma(),
            });
        }
        if matches!(noise, NoiseModel::Driven { .. })
            && !matches!(
                self.objective,
                ObjectiveKind::PhiYBound | ObjectiveKind::TargetBound
            )
        {
            return Err(DesignError::Unsupported {
                key: format!("sweep.objective = \"{}\"", self.objective.name()),
                reason: "under noise that drives the states the design's objective is \
                         target_bound or phi_y_bound (the other objectives are of the \
                         information about X(0), which process noise no longer bounds)"
                    .into(),
            });
        }
        let states = self.settings.model.states();
        self.process_variance = match noise {
            NoiseModel::White { .. } => vec![0.0; states.len()],
            NoiseModel::Driven { gyro, .. } => {
                if let Some(b) = gyro.bias_instability() {
                    let tau = self.settings.model.bias_correlation_time_s();
                    if tau != Some(b.correlation_time()) {
                        return Err(DesignError::InvalidValue {
                            key: "design.bias_correlation_time_s".into(),
                            expected: format!(
                                "the correlation time of the bias states of model {} ({})",
                                self.settings.model.name(),
                                tau.map_or("it has none".to_owned(), |t| format!("{t} s"))
                            ),
                            found: b.correlation_time(),
                        });
                    }
                }
                let q = gyro.discrete_process_noise(states, self.settings.sample_interval_s);
                if let Some(v) = q.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                    return Err(DesignError::InvalidValue {
                        key: "design process noise".into(),
                        expected: "finite variances ≥ 0".into(),
                        found: *v,
                    });
                }
                // Only the estimated states are driven (the filter's convention).
                q.iter()
                    .enumerate()
                    .map(|(i, v)| if self.idx.contains(&i) { *v } else { 0.0 })
                    .collect()
            }
        };
        self.noise = noise;
        Ok(self)
    }

    /// Whether noise drives the states (the bound is then the Riccati recursion's).
    #[must_use]
    pub fn is_driven(&self) -> bool {
        matches!(self.noise, NoiseModel::Driven { .. })
    }

    /// The same objective with the midpoint kinematics of every RK4 step computed by
    /// `midpoint` (default [`Midpoint::AngleAddition`], module docs).
    #[must_use]
    pub fn with_midpoint(mut self, midpoint: Midpoint) -> Self {
        self.midpoint = midpoint;
        self
    }

    /// The knot grid.
    #[must_use]
    pub fn grid(&self) -> KnotGrid {
        self.grid
    }

    /// The evaluation settings.
    #[must_use]
    pub fn settings(&self) -> &EvalSettings {
        &self.settings
    }

    /// The sweep crate's evaluator of the same settings (for profiles of any kind).
    #[must_use]
    pub fn evaluator(&self) -> &Evaluator {
        &self.evaluator
    }

    /// The noise model.
    #[must_use]
    pub fn noise(&self) -> NoiseModel {
        self.noise
    }

    /// The design's quantity: the target whose bound it reports (φy for the `phi_y_*`
    /// objectives, the analysis's target otherwise).
    #[must_use]
    pub fn target(&self) -> &alignlab_model::Target {
        self.evaluator.target()
    }

    /// The weights c of [`DesignObjective::target`] over the model's states (model order).
    #[must_use]
    pub fn target_weights(&self) -> &[f64] {
        &self.target
    }

    /// Refuse the design's quantity unless the outputs determine it over [0, T] along one of
    /// the reference profiles, scheme I or scheme II ([`Evaluator::require_estimable`]), for
    /// the objectives about one quantity (module docs); the information objectives are about
    /// no single one.
    ///
    /// # Errors
    /// [`alignlab_sweep::SweepError::NotEstimable`] naming `key` and the unobservable
    /// direction the quantity overlaps; as [`Evaluator::estimability`].
    pub fn require_estimable(&self, key: &str) -> Result<(), DesignError> {
        Ok(self
            .evaluator
            .require_estimable(key, self.objective, self.grid.duration_s)?)
    }

    /// The sweep crate's objectives of any profile over [0, T] under the same settings.
    ///
    /// # Errors
    /// As [`Evaluator::evaluate`].
    pub fn evaluate_profile(
        &self,
        profile: &alignlab_model::RotationProfile,
    ) -> Result<Objectives, DesignError> {
        let mut ws = Workspace::default();
        Ok(self
            .evaluator
            .evaluate(&mut ws, profile, self.grid.duration_s)?)
    }

    /// The yardstick: the bound of the design's target for `profile` at T with the gyro
    /// coefficients known exactly (only the states with dynamics estimated), under this
    /// objective's noise.
    ///
    /// # Errors
    /// As [`Evaluator::evaluate`].
    pub fn yardstick(&self, profile: &alignlab_model::RotationProfile) -> Result<f64, DesignError> {
        if self.is_driven() {
            let dynamic = self.settings.model.dynamic_positions();
            let known: Vec<usize> = self
                .idx
                .iter()
                .copied()
                .filter(|p| dynamic.contains(p))
                .collect();
            let platform = PlatformModel::new(self.evaluator.site(), profile.clone())
                .with_kind(self.settings.model);
            return with_model!(&platform, |m| self.riccati_bound(&m, &known, self.samples));
        }
        let mut s = self.settings.clone();
        let dynamic = s.model.dynamic_positions();
        let states = s.model.states();
        s.estimated = self
            .evaluator
            .state_set()
            .iter()
            .filter(|st| {
                alignlab_model::state::position(states, *st).is_some_and(|p| dynamic.contains(&p))
            })
            .collect();
        let ev = Evaluator::new(&s)?;
        let mut ws = Workspace::default();
        ev.evaluate(&mut ws, profile, self.grid.duration_s)?
            .target_bound
            .ok_or(DesignError::NonFinite {
                what: "yardstick bound",
            })
    }

    fn platform(&self, q: &[f64]) -> Result<PlatformModel, DesignError> {
        Ok(
            PlatformModel::new(self.evaluator.site(), self.grid.profile(q)?)
                .with_kind(self.settings.model),
        )
    }

    /// The objective's internal value at the knot rates `q` (the bound of the design's
    /// target at T, rad, for `target_bound` and `phi_y_bound`).
    ///
    /// # Errors
    /// A knot list that does not fit the grid; a non-finite integration.
    pub fn value(&self, q: &[f64]) -> Result<f64, DesignError> {
        if self.is_driven() {
            return self.target_bound(q);
        }
        let platform = self.platform(q)?;
        if self.objective.is_som() {
            return with_model!(&platform, |m| self
                .som_value_gradient(&m, false)
                .map(|v| v.value));
        }
        with_model!(&platform, |m| self
            .forward(&m, None)
            .and_then(|f| self.objective_terms(&f).map(|t| t.0)))
    }

    /// The objective minimised.
    #[must_use]
    pub fn objective(&self) -> ObjectiveKind {
        self.objective
    }

    /// The bound at T of the design's target ([`DesignObjective::target`]) for the knot
    /// rates `q` (rad), whatever the objective.
    ///
    /// # Errors
    /// As [`DesignObjective::value`].
    pub fn target_bound(&self, q: &[f64]) -> Result<f64, DesignError> {
        let platform = self.platform(q)?;
        if self.is_driven() {
            return with_model!(&platform, |m| self.riccati_bound(
                &m,
                &self.idx,
                self.samples
            ));
        }
        with_model!(&platform, |m| self.forward(&m, None).map(|f| f.value))
    }

    /// The objective's internal value (smaller is better: the sweep's sign × its displayed
    /// value) and the functionals whose weighted gradients make up its gradient (module
    /// docs, (D5)).
    fn objective_terms<const NX: usize>(
        &self,
        fwd: &Forward<NX>,
    ) -> Result<(f64, Vec<Term<NX>>), DesignError> {
        let w = self.noise.weight();
        let n = self.idx.len();
        // A direction in the estimated coordinates, as a full-state v (D u).
        let embed = |u: &nalgebra::DVector<f64>| -> [f64; NX] {
            let mut v = [0.0; NX];
            for a in 0..n {
                v[self.idx[a]] = self.sd[a] * u[a];
            }
            v
        };
        let chol = || {
            fwd.jt.clone().cholesky().ok_or(DesignError::NonFinite {
                what: "Cholesky factor of the Fisher information",
            })
        };
        let unit = |a: usize| nalgebra::DVector::<f64>::from_fn(n, |i, _| f64::from(i == a));
        Ok(match self.objective {
            ObjectiveKind::PhiYBound | ObjectiveKind::TargetBound => (
                fwd.value,
                vec![Term {
                    v: fwd.v,
                    c_psi: 2.0,
                    c_g: -w,
                    divisor: 2.0 * fwd.value,
                }],
            ),
            ObjectiveKind::PhiYCharacteristic => {
                let c = fwd.g_phi_y.sqrt();
                let mut v = [0.0; NX];
                v[fwd.phi_y] = 1.0;
                (
                    -c,
                    vec![Term {
                        v,
                        c_psi: 0.0,
                        c_g: 1.0,
                        divisor: -2.0 * c,
                    }],
                )
            }
            ObjectiveKind::PhiYVarianceReduction => {
                let prior = fwd.psi.norm_squared();
                let post = fwd.value * fwd.value;
                let mut v = [0.0; NX];
                for a in 0..n {
                    v[self.idx[a]] = self.sd[a] * fwd.psi[a];
                }
                (
                    post / prior - 1.0,
                    vec![
                        Term {
                            v: fwd.v,
                            c_psi: 2.0,
                            c_g: -w,
                            divisor: prior,
                        },
                        Term {
                            v,
                            c_psi: 2.0,
                            c_g: 0.0,
                            divisor: -(prior * prior) / post,
                        },
                    ],
                )
            }
            ObjectiveKind::DOptimality => {
                // J̃⁻¹ = Σ m_i m_iᵀ with L m_i... columns of L⁻ᵀ: d log det J̃ =
                // w Σ_i d(l_iᵀ G l_i), l_i = D m_i.
                let c = chol()?;
                let l = c.l();
                let logdet = 2.0 * (0..n).map(|a| l[(a, a)].ln()).sum::<f64>();
                let lt = l.transpose();
                let mut terms = Vec::with_capacity(n);
                for a in 0..n {
                    let m = lt
                        .solve_upper_triangular(&unit(a))
                        .ok_or(DesignError::NonFinite {
                            what: "triangular solve",
                        })?;
                    terms.push(Term {
                        v: embed(&m),
                        c_psi: 0.0,
                        c_g: 1.0,
                        divisor: -1.0 / w,
                    });
                }
                (-logdet, terms)
            }
            ObjectiveKind::AOptimality => {
                // d tr J̃⁻¹ = −w Σ_i d(l_iᵀ G l_i), l_i = D J̃⁻¹ e_i.
                let inv = chol()?.inverse();
                let trace = (0..n).map(|a| inv[(a, a)]).sum::<f64>();
                let terms = (0..n)
                    .map(|a| Term {
                        v: embed(&inv.column(a).into_owned()),
                        c_psi: 0.0,
                        c_g: 1.0,
                        divisor: -1.0 / w,
                    })
                    .collect();
                (trace, terms)
            }
            ObjectiveKind::EOptimality => {
                // dλ_min = w (D u)ᵀ dG (D u) for a simple smallest eigenvalue.
                let eig = nalgebra::SymmetricEigen::new(fwd.jt.clone());
                let mut order: Vec<usize> = (0..n).collect();
                order.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
                let k = order[0];
                let lambda = eig.eigenvalues[k];
                // A repeated smallest eigenvalue (typically a cluster at 1: directions the
                // data leave at their prior) has no gradient: refuse rather than return
                // one of a cluster's eigenvectors' derivatives.
                if let Some(&k2) = order.get(1) {
                    let gap = eig.eigenvalues[k2] - lambda;
                    if gap <= 1e-6 * lambda.abs() {
                        return Err(DesignError::Unsupported {
                            key: "sweep.objective = \"e_optimality\"".into(),
                            reason: format!(
                                "the smallest eigenvalue of J̃ is not simple (its two smallest \
                                 are {lambda:e} and {:e}), so it has no gradient; estimate \
                                 fewer states or choose another objective",
                                eig.eigenvalues[k2]
                            ),
                        });
                    }
                }
                let u = eig.eigenvectors.column(k).into_owned();
                (
                    -lambda,
                    vec![Term {
                        v: embed(&u),
                        c_psi: 0.0,
                        c_g: 1.0,
                        divisor: -1.0 / w,
                    }],
                )
            }
            // Not functions of the information: value and gradient come from the SOM
            // ([`som`]), never from here.
            ObjectiveKind::SomMinSingularValue | ObjectiveKind::SomConditionNumber => {
                return Err(DesignError::Unsupported {
                    key: format!("sweep.objective = \"{}\"", self.objective.name()),
                    reason: "not an objective of the information".into(),
                });
            }
        })
    }

    /// The bound of the design's target for `profile` at `duration_s` under this objective's
    /// noise and settings: the sweep evaluator's under white noise, the Riccati recursion's
    /// under a driven noise.
    ///
    /// # Errors
    /// As [`Evaluator::evaluate`]; a non-finite recursion.
    pub fn bound_of(
        &self,
        profile: &alignlab_model::RotationProfile,
        duration_s: f64,
    ) -> Result<f64, DesignError> {
        if self.is_driven() {
            let samples = self.evaluator.sample_count(duration_s);
            let platform = PlatformModel::new(self.evaluator.site(), profile.clone())
                .with_kind(self.settings.model);
            return with_model!(&platform, |m| self.riccati_bound(&m, &self.idx, samples));
        }
        let mut ws = Workspace::default();
        self.evaluator
            .evaluate(&mut ws, profile, duration_s)?
            .target_bound
            .ok_or(DesignError::NonFinite { what: "bound" })
    }

    /// The bound of the design's target for `profile` at t = 0 (the prior σ), every
    /// `stride`-th sample and the last, up to `end_s`: (t s, rad), under this objective's
    /// noise.
    ///
    /// # Errors
    /// As [`DesignObjective::bound_of`]; a zero stride.
    pub fn bound_curve(
        &self,
        profile: &alignlab_model::RotationProfile,
        end_s: f64,
        stride: usize,
    ) -> Result<Vec<(f64, f64)>, DesignError> {
        if !self.is_driven() {
            let mut ws = Workspace::default();
            return Ok(self
                .evaluator
                .bound_curve(&mut ws, profile, end_s, stride)?
                .iter()
                .map(|p| (p.t_s, p.target_bound))
                .collect());
        }
        if stride == 0 {
            return Err(DesignError::InvalidCount {
                key: "curve_stride".into(),
                expected: "at least 1".into(),
                found: 0,
            });
        }
        let samples = self.evaluator.sample_count(end_s);
        let dt = self.settings.sample_interval_s;
        let mut out = vec![(0.0, self.evaluator.prior_bound())];
        let platform = PlatformModel::new(self.evaluator.site(), profile.clone())
            .with_kind(self.settings.model);
        let mut keep = |k: usize, v: f64| {
            if k.is_multiple_of(stride) || k == samples {
                out.push((k as f64 * dt, v.max(0.0).sqrt()));
            }
        };
        with_model!(&platform, |m| {
            let data = self.riccati_data(&m, &self.idx)?;
            self.riccati_forward(&m, &data, samples, None, &mut keep)
        })?;
        Ok(out)
    }

    /// $\sqrt{c^TP_Nc}$ of (R1) (the design's target; $\sqrt{(P_N)_{\varphi_y\varphi_y}}$ for
    /// φy) with the states at positions `estimated` estimated.
    fn riccati_bound<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        model: &M,
        estimated: &[usize],
        samples: usize,
    ) -> Result<f64, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let data = self.riccati_data(model, estimated)?;
        self.riccati_forward::<M, NX, NY, ND, NA>(model, &data, samples, None, &mut |_, _| {})
            .map(f64::sqrt)
    }

    fn riccati_data<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        _model: &M,
        estimated: &[usize],
    ) -> Result<riccati::RiccatiData<NX>, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let phi_y = M::STATES
            .iter()
            .position(|&s| s == State::PhiY)
            .filter(|p| estimated.contains(p))
            .ok_or(DesignError::InvalidValue {
                key: "settings.estimated".into(),
                expected: "a set that estimates φy".into(),
                found: f64::NAN,
            })?;
        let mut prior_variance = [0.0; NX];
        let mut process_variance = [0.0; NX];
        for &i in estimated {
            let s = self.settings.prior_sigma[i];
            prior_variance[i] = s * s;
            process_variance[i] = self.process_variance[i];
        }
        let s = self.noise.sigma();
        let mut target = [0.0; NX];
        for (t, c) in target.iter_mut().zip(&self.target) {
            *t = *c;
        }
        Ok(riccati::RiccatiData {
            nominal: self.nominal_point()?,
            prior_variance,
            process_variance,
            r: s * s,
            phi_y,
            target: (!self.target_is_phi_y).then_some(target),
        })
    }

    /// The objective's value at T and its gradient with respect to the knot rates (module
    /// docs).
    ///
    /// # Errors
    /// As [`DesignObjective::value`]; a model with more than 6 dynamic states.
    pub fn value_gradient(&self, q: &[f64]) -> Result<ValueGradient, DesignError> {
        let platform = self.platform(q)?;
        if self.is_driven() {
            return with_model!(&platform, |m| self.riccati_value_gradient(&m));
        }
        if self.objective.is_som() {
            return with_model!(&platform, |m| self.som_value_gradient(&m, true));
        }
        with_model!(&platform, |m| self.value_gradient_model(&m))
    }

    /// (R1) and its gradient by (R2)-(R3).
    fn riccati_value_gradient<
        M,
        const NX: usize,
        const NY: usize,
        const ND: usize,
        const NA: usize,
    >(
        &self,
        model: &M,
    ) -> Result<ValueGradient, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let data = self.riccati_data(model, &self.idx)?;
        let mut tape =
            riccati::Tape::with_capacity(self.samples, self.samples * self.settings.substeps);
        let v = self.riccati_forward::<M, NX, NY, ND, NA>(
            model,
            &data,
            self.samples,
            Some(&mut tape),
            &mut |_, _| {},
        )?;
        let g = if ND + 2 <= 4 {
            self.riccati_reverse::<M, NX, NY, ND, NA, 4>(model, &data, &tape)
        } else if ND + 2 <= 6 {
            self.riccati_reverse::<M, NX, NY, ND, NA, 6>(model, &data, &tape)
        } else if ND + 2 <= 8 {
            self.riccati_reverse::<M, NX, NY, ND, NA, 8>(model, &data, &tape)
        } else {
            return Err(too_many_dynamic_states(ND));
        };
        let value = v.sqrt();
        if !g.iter().all(|g| g.is_finite()) {
            return Err(DesignError::NonFinite {
                what: "gradient of the Riccati bound",
            });
        }
        Ok(ValueGradient {
            value,
            gradient: g.iter().map(|g| g / (2.0 * value)).collect(),
        })
    }

    fn value_gradient_model<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        model: &M,
    ) -> Result<ValueGradient, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let mut kinematics = Vec::with_capacity(self.samples * self.settings.substeps);
        let fwd = self.forward(model, Some(&mut kinematics))?;
        let (value, terms) = self.objective_terms(&fwd)?;
        let mut gradient = vec![0.0; self.grid.knots];
        for term in &terms {
            // The hyper-dual width: (x, A, V); three sizes cover the models there are.
            let g = if ND + 2 <= 4 {
                self.reverse::<M, NX, NY, ND, NA, 4>(model, &fwd.nominal, term, &kinematics)?
            } else if ND + 2 <= 6 {
                self.reverse::<M, NX, NY, ND, NA, 6>(model, &fwd.nominal, term, &kinematics)?
            } else if ND + 2 <= 8 {
                self.reverse::<M, NX, NY, ND, NA, 8>(model, &fwd.nominal, term, &kinematics)?
            } else {
                return Err(too_many_dynamic_states(ND));
            };
            for (a, b) in gradient.iter_mut().zip(&g) {
                *a += b / term.divisor;
            }
        }
        Ok(ValueGradient { value, gradient })
    }

    /// The nominal point as the model's fixed-size state.
    fn nominal_point<const NX: usize>(&self) -> Result<[f64; NX], DesignError> {
        self.nominal
            .as_slice()
            .try_into()
            .map_err(|_| DesignError::NonFinite { what: "nominal" })
    }

    /// The kinematics at the midpoint of the step from `t0` (kinematics `k0`) to `t0 + h`,
    /// as the propagator computes them (so the reverse sweep sees the forward's numbers bit
    /// for bit).
    #[inline]
    fn midpoint(&self, tt: &Turntable<'_>, k0: &Kinematics, t0: f64, h: f64) -> Kinematics {
        match self.midpoint {
            Midpoint::Exact => tt.at(t0 + 0.5 * h),
            Midpoint::AngleAddition => tt.near(k0, tt.profile().azimuth(t0), t0 + 0.5 * h),
        }
    }

    /// The sweep over the samples of the augmented system: G, S_N, the bound, and v. With
    /// `kinematics`, the midpoint and end kinematics of every RK4 step are kept there for the
    /// reverse sweep (which then computes none of its own).
    fn forward<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        model: &M,
        mut kinematics: Option<&mut Vec<[Kinematics; 2]>>,
    ) -> Result<Forward<NX>, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let nominal = self.nominal_point::<NX>()?;
        let p = Propagator::new(model, &nominal, self.midpoint);
        let mut z: Augmented<ND, NA> = p.initial();
        let tt = model.turntable();
        let mut kin = tt.at(0.0);
        let mut g = SMatrix::<f64, NX, NX>::zeros();
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        for k in 1..=self.samples {
            let (t_prev, t_next) = ((k - 1) as f64 * dt, k as f64 * dt);
            for j in 0..m {
                let (t0, t1) = step_times(t_prev, t_next, j, m);
                let h = t1 - t0;
                let km = self.midpoint(&tt, &kin, t0, h);
                let k1 = tt.at(t1);
                rk4_step(&p, &mut z, [&kin, &km, &k1], h);
                if let Some(store) = kinematics.as_deref_mut() {
                    store.push([km, k1]);
                }
                kin = k1;
            }
            let jac = model.output_jacobian(&p.full(&z), &kin);
            let sigma = p.output_sensitivity(&jac, &z);
            g += sigma.transpose() * sigma;
        }
        if !z.is_finite() || !g.iter().all(|v| v.is_finite()) {
            return Err(DesignError::NonFinite {
                what: "output sensitivity",
            });
        }
        let s = Propagator::<M, NX, NY, ND, NA>::state_sensitivity(&z);
        let n = self.idx.len();
        let w = self.noise.weight();
        let jt = nalgebra::DMatrix::from_fn(n, n, |a, b| {
            let v = w * g[(self.idx[a], self.idx[b])] * self.sd[a] * self.sd[b];
            if a == b { v + 1.0 } else { v }
        });
        let row = phi_y_row::<M, NX, NY, ND, NA>()?;
        let psi = if self.target_is_phi_y {
            nalgebra::DVector::from_fn(n, |a, _| s[(row, self.idx[a])] * self.sd[a])
        } else {
            // (D2): the target carried back to X(0).
            nalgebra::DVector::from_fn(n, |a, _| {
                let j = self.idx[a];
                let mut v = 0.0;
                for (r, &i) in M::DYNAMIC.iter().enumerate() {
                    v += self.target[i] * s[(r, j)];
                }
                if !M::DYNAMIC.contains(&j) {
                    v += self.target[j];
                }
                v * self.sd[a]
            })
        };
        let chol = jt.clone().cholesky().ok_or(DesignError::NonFinite {
            what: "Cholesky factor of the Fisher information",
        })?;
        let u = chol.solve(&psi);
        let value = psi.dot(&u).sqrt();
        let mut v = [0.0; NX];
        for a in 0..n {
            v[self.idx[a]] = self.sd[a] * u[a];
        }
        let phi_y = M::DYNAMIC[row];
        Ok(Forward {
            value,
            v,
            nominal,
            jt,
            psi,
            g_phi_y: g[(phi_y, phi_y)],
            phi_y,
        })
    }

    /// ∂Q/∂q of the functional `term` ($Q = c_\psi c_D^TS_Nv +
    /// c_G\sum_k\lVert\Sigma_kv\rVert^2$, (D3) for the bound) by the adjoint (D4).
    fn reverse<
        M,
        const NX: usize,
        const NY: usize,
        const ND: usize,
        const NA: usize,
        const P: usize,
    >(
        &self,
        model: &M,
        nominal: &[f64; NX],
        term: &Term<NX>,
        kinematics: &[[Kinematics; 2]],
    ) -> Result<Vec<f64>, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let tt = model.turntable();
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        let mut lift = Lift::<NX, ND, P>::new::<M, NY, NA>(nominal, &term.v);
        // Forward sweep of z = (x, y) with the stage Jacobians.
        let mut x: SVector<f64, ND> = SVector::from_fn(|i, _| nominal[M::DYNAMIC[i]]);
        let mut y: SVector<f64, ND> = SVector::from_fn(|i, _| term.v[M::DYNAMIC[i]]);
        let mut steps: Vec<StepRecord<ND, P>> = Vec::with_capacity(self.samples * m);
        let mut outputs: Vec<OutputTerm<ND>> = Vec::with_capacity(self.samples);
        let mut k1 = tt.at(0.0);
        for k in 1..=self.samples {
            let (t_prev, t_next) = ((k - 1) as f64 * dt, k as f64 * dt);
            for j in 0..m {
                let (t0, t1) = step_times(t_prev, t_next, j, m);
                let h = t1 - t0;
                let k0 = k1;
                let [km, kend] = kinematics[(k - 1) * m + j];
                k1 = kend;
                let s1 = lift.stage::<M, NY, NA>(model, &x, &y, &k0);
                let s2 = lift.stage::<M, NY, NA>(
                    model,
                    &(x + s1.fx * (0.5 * h)),
                    &(y + s1.fy * (0.5 * h)),
                    &km,
                );
                let s3 = lift.stage::<M, NY, NA>(
                    model,
                    &(x + s2.fx * (0.5 * h)),
                    &(y + s2.fy * (0.5 * h)),
                    &km,
                );
                let s4 = lift.stage::<M, NY, NA>(model, &(x + s3.fx * h), &(y + s3.fy * h), &k1);
                x += (s1.fx + (s2.fx + s3.fx) * 2.0 + s4.fx) * (h / 6.0);
                y += (s1.fy + (s2.fy + s3.fy) * 2.0 + s4.fy) * (h / 6.0);
                steps.push(StepRecord {
                    t0,
                    h,
                    jac: [s1.jac, s2.jac, s3.jac, s4.jac],
                });
            }
            // 2c_G (Σ_k v)^T ∂(Σ_k v)/∂(x, y, κ) (−2w for the bound).
            outputs.push(
                lift.output::<M, NY, NA>(model, &x, &y, &k1)
                    .scaled(2.0 * term.c_g),
            );
        }
        if !x.iter().chain(y.iter()).all(|v| v.is_finite()) {
            return Err(DesignError::NonFinite {
                what: "directional sensitivity",
            });
        }
        // Reverse sweep.
        let row = phi_y_row::<M, NX, NY, ND, NA>()?;
        let mut lx = SVector::<f64, ND>::zeros();
        let mut ly = SVector::<f64, ND>::zeros();
        if self.target_is_phi_y {
            ly[row] = term.c_psi;
        } else {
            for (r, &i) in M::DYNAMIC.iter().enumerate() {
                ly[r] = term.c_psi * self.target[i];
            }
        }
        let mut kg = KnotGradient::new(self.grid);
        let mut add_kin = |t: f64, g: &[f64; 2]| kg.add(t, g[0], g[1]);
        for k in (1..=self.samples).rev() {
            let c = &outputs[k - 1];
            lx += c.x;
            ly += c.y;
            add_kin(k as f64 * dt, &c.kin);
            for rec in steps[(k - 1) * m..k * m].iter().rev() {
                let h = rec.h;
                let mut a: [(SVector<f64, ND>, SVector<f64, ND>); 4] = [
                    (lx * (h / 6.0), ly * (h / 6.0)),
                    (lx * (h / 3.0), ly * (h / 3.0)),
                    (lx * (h / 3.0), ly * (h / 3.0)),
                    (lx * (h / 6.0), ly * (h / 6.0)),
                ];
                let coef = [0.0, 0.5 * h, 0.5 * h, h];
                // Stages 2 and 3 share the midpoint: their κ terms are added once.
                let mut mid = [0.0; 2];
                for i in (0..4).rev() {
                    let b = transpose_product(&rec.jac[i], &a[i].0, &a[i].1);
                    match i {
                        3 => add_kin(rec.t0 + h, &b.kin),
                        2 => mid = b.kin,
                        1 => add_kin(rec.t0 + 0.5 * h, &[mid[0] + b.kin[0], mid[1] + b.kin[1]]),
                        _ => add_kin(rec.t0, &b.kin),
                    }
                    lx += b.x;
                    ly += b.y;
                    if i > 0 {
                        a[i - 1].0 += b.x * coef[i];
                        a[i - 1].1 += b.y * coef[i];
                    }
                }
            }
        }
        // λ at t = 0 would give ∂Q/∂X(0); the knots do not move X(0).
        Ok(kg.finish())
    }
}

/// What the forward sweep leaves for the reverse one.
#[derive(Clone, Debug)]
struct Forward<const NX: usize> {
    /// The bound of the design's target at T.
    value: f64,
    v: [f64; NX],
    nominal: [f64; NX],
    /// $\tilde J$ (estimated order).
    jt: nalgebra::DMatrix<f64>,
    /// $\tilde\psi$ (estimated order).
    psi: nalgebra::DVector<f64>,
    /// $G_{\varphi_y\varphi_y}$ (unweighted).
    g_phi_y: f64,
    /// The position of φy in the model's states.
    phi_y: usize,
}

/// One scalar functional whose knot gradient the adjoint computes:
/// $Q = c_\psi c_D^TS_N v + c_G\sum_k\lVert\Sigma_k v\rVert^2$ at fixed v, and
/// the divisor it enters the objective's gradient with (the gradient is
/// $\sum \nabla Q/\text{divisor}$; a divisor rather than a weight so that the φy bound's
/// gradient is $\nabla Q/(2\varphi)$ to the bit).
struct Term<const NX: usize> {
    v: [f64; NX],
    c_psi: f64,
    c_g: f64,
    divisor: f64,
}

/// One RK4 step of the reverse sweep: its start, length and the four stage Jacobians
/// (module docs: ∂f/∂(x, κ) and ∂(f_X[y; v_C])/∂(x, κ), rows the dynamic states, columns
/// x, s, c, V); its kinematics are the forward sweep's.
struct StepRecord<const ND: usize, const P: usize> {
    t0: f64,
    h: f64,
    jac: [StageJacobian<ND, P>; 4],
}

/// One classic RK4 step of the augmented system (Eqs. 23, 26) with the kinematics at its
/// start, midpoint and end given: the arithmetic of the model crate's
/// [`Propagator::step`], so that the kinematics can be kept for the reverse sweep.
#[inline]
fn rk4_step<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    p: &Propagator<'_, M, NX, NY, ND, NA>,
    z: &mut Augmented<ND, NA>,
    [k0, km, k1]: [&Kinematics; 3],
    h: f64,
) where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let derivative = |z: &Augmented<ND, NA>, k: &Kinematics| stage_rates(p, z, k);
    let axpy = |d: &Augmented<ND, NA>, a: f64| Augmented {
        x: z.x + d.x * a,
        s: z.s + d.s * a,
    };
    let d1 = derivative(z, k0);
    let d2 = derivative(&axpy(&d1, 0.5 * h), km);
    let d3 = derivative(&axpy(&d2, 0.5 * h), km);
    let d4 = derivative(&axpy(&d3, h), k1);
    let w = h / 6.0;
    z.x += (d1.x + (d2.x + d3.x) * 2.0 + d4.x) * w;
    z.s += (d1.s + (d2.s + d3.s) * 2.0 + d4.s) * w;
}

/// (f, ∂f/∂X_D·S + [0 | ∂f/∂X_C]) at a stage z (Eqs. 23, 26): the arithmetic of the model
/// crate's propagator, shared by the forward sweeps and the Riccati adjoint's recomputation
/// of the stages.
#[inline]
fn stage_rates<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    p: &Propagator<'_, M, NX, NY, ND, NA>,
    z: &Augmented<ND, NA>,
    k: &Kinematics,
) -> Augmented<ND, NA>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let model = p.model();
    let full = p.full(z);
    let f = model.rates(&full, k);
    let ja = model.active_tangent(&full, k);
    let mut s = ja.fixed_columns::<ND>(0) * z.s;
    // The constant columns get the direct forcing ∂f/∂X_C.
    for c in ND..NA {
        for r in 0..ND {
            s[(r, c)] += ja[(r, c)];
        }
    }
    Augmented {
        x: SVector::from(f),
        s,
    }
}

/// ∂F/∂(x, κ) of one stage, F = (f, f_X[y; v_C]): `f` the rows of f, `fy` those of
/// f_X[y; v_C]. F's Jacobian with respect to y is not stored: ∂(f_X[y; v_C])/∂y is
/// ∂f/∂x, the first ND columns of `f`, and ∂f/∂y = 0.
#[derive(Clone, Copy)]
struct StageJacobian<const ND: usize, const P: usize> {
    f: SMatrix<f64, ND, P>,
    fy: SMatrix<f64, ND, P>,
}

/// A row vector over (x, y, A, V): what the reverse sweep adds up.
#[derive(Clone, Copy, Debug)]
struct Cotangent<const ND: usize> {
    x: SVector<f64, ND>,
    y: SVector<f64, ND>,
    /// ∂/∂A and ∂/∂V.
    kin: [f64; 2],
}

impl<const ND: usize> Cotangent<ND> {
    fn scaled(mut self, k: f64) -> Self {
        self.x *= k;
        self.y *= k;
        for v in &mut self.kin {
            *v *= k;
        }
        self
    }
}

type OutputTerm<const ND: usize> = Cotangent<ND>;

/// $b = J^T a$ of one stage (D4) from its stored Jacobian, with $a = (a_x, a_y)$:
/// $b_x = f_x^T a_x + (f_y)_x^T a_y$, $b_y = f_x^T a_y$, $b_\kappa = f_\kappa^T a_x +
/// (f_y)_\kappa^T a_y$.
#[inline]
fn transpose_product<const ND: usize, const P: usize>(
    j: &StageJacobian<ND, P>,
    ax: &SVector<f64, ND>,
    ay: &SVector<f64, ND>,
) -> Cotangent<ND> {
    let mut b = Cotangent {
        x: SVector::zeros(),
        y: SVector::zeros(),
        kin: [0.0; 2],
    };
    for r in 0..ND {
        let (u, v) = (ax[r], ay[r]);
        for c in 0..ND {
            let (fc, gc) = (j.f[(r, c)], j.fy[(r, c)]);
            b.x[c] += fc * u + gc * v;
            b.y[c] += fc * v;
        }
        for (i, bk) in b.kin.iter_mut().enumerate() {
            *bk += j.f[(r, ND + i)] * u + j.fy[(r, ND + i)] * v;
        }
    }
    b
}

/// One stage: F = (f, f_X[y; v_C]) and its Jacobian.
struct Stage<const ND: usize, const P: usize> {
    fx: SVector<f64, ND>,
    fy: SVector<f64, ND>,
    jac: StageJacobian<ND, P>,
}

type Hd<const P: usize> = HyperDualSVec64<1, P>;

/// Lifts (x, y, κ) into hyper-dual numbers (module docs): the first derivative part is the
/// direction [y; v_C], the second the ND + 2 inputs (x, A, V).
struct Lift<const NX: usize, const ND: usize, const P: usize> {
    /// The full state, the constants lifted once (nominal value, direction v_C); only the
    /// dynamic entries are written at each stage.
    state: [Hd<P>; NX],
}

fn unit<const P: usize>(i: usize) -> Derivative<f64, U1, Const<P>> {
    let mut m = SMatrix::<f64, 1, P>::zeros();
    m[i] = 1.0;
    Derivative::some(m)
}

impl<const NX: usize, const ND: usize, const P: usize> Lift<NX, ND, P> {
    fn new<M, const NY: usize, const NA: usize>(nominal: &[f64; NX], v: &[f64; NX]) -> Self
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        debug_assert!(ND + 2 <= P);
        let mut state: [Hd<P>; NX] = std::array::from_fn(|c| {
            let mut d = Hd::<P>::from_re(nominal[c]);
            if v[c] != 0.0 {
                d.eps1 = Derivative::some(SMatrix::<f64, 1, 1>::new(v[c]));
            }
            d
        });
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            state[p] = Hd::<P>::new(
                nominal[p],
                Derivative::some(SMatrix::<f64, 1, 1>::new(v[p])),
                unit::<P>(i),
                Derivative::none(),
            );
        }
        Self { state }
    }

    /// The dynamic entries set to (x, y): value x_i, direction y_i, input i.
    #[inline]
    fn set<M, const NY: usize, const NA: usize>(
        &mut self,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
    ) where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            let d = &mut self.state[p];
            d.re = x[i];
            d.eps1 = Derivative::some(SMatrix::<f64, 1, 1>::new(y[i]));
        }
    }

    /// s = sin A, c = cos A and V as functions of the inputs A (ds/dA = c, dc/dA = −s) and
    /// V.
    fn kinematics(k: &Kinematics) -> Kinematics<Hd<P>> {
        let var = |re: f64, d: f64, i: usize| {
            let mut m = SMatrix::<f64, 1, P>::zeros();
            m[i] = d;
            Hd::<P>::new(
                re,
                Derivative::none(),
                Derivative::some(m),
                Derivative::none(),
            )
        };
        Kinematics {
            sin_azimuth: var(k.sin_azimuth, k.cos_azimuth, ND),
            cos_azimuth: var(k.cos_azimuth, -k.sin_azimuth, ND),
            horizontal_earth_rate: Hd::<P>::from_re(k.horizontal_earth_rate),
            vertical_rate: var(k.vertical_rate, 1.0, ND + 1),
        }
    }

    fn stage<M, const NY: usize, const NA: usize>(
        &mut self,
        model: &M,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
        k: &Kinematics,
    ) -> Stage<ND, P>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        self.set::<M, NY, NA>(x, y);
        let f = model.rates_at(&self.state, &Self::kinematics(k));
        let mut jf = SMatrix::<f64, ND, P>::zeros();
        let mut jy = SMatrix::<f64, ND, P>::zeros();
        let mut fx = SVector::<f64, ND>::zeros();
        let mut fy = SVector::<f64, ND>::zeros();
        for (i, d) in f.iter().enumerate() {
            fx[i] = d.re;
            fy[i] = d.eps1.unwrap_generic(Const::<1>, U1)[0];
            jf.set_row(i, &d.eps2.unwrap_generic(U1, Const::<P>));
            jy.set_row(i, &d.eps1eps2.unwrap_generic(Const::<1>, Const::<P>));
        }
        Stage {
            fx,
            fy,
            jac: StageJacobian { f: jf, fy: jy },
        }
    }

    /// $\sum_o (\Sigma v)_o\,\partial(\Sigma v)_o/\partial(x, y, \kappa)$ at one sample, with
    /// $\partial(\Sigma v)_o/\partial y = \partial h_o/\partial x$.
    fn output<M, const NY: usize, const NA: usize>(
        &mut self,
        model: &M,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
        k: &Kinematics,
    ) -> Cotangent<ND>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        self.set::<M, NY, NA>(x, y);
        let h = model.outputs_at(&self.state, &Self::kinematics(k));
        let mut c: Cotangent<ND> = Cotangent {
            x: SVector::zeros(),
            y: SVector::zeros(),
            kin: [0.0; 2],
        };
        for d in &h {
            let val = d.eps1.unwrap_generic(Const::<1>, U1)[0];
            let e2 = d.eps2.unwrap_generic(U1, Const::<P>);
            let e12 = d.eps1eps2.unwrap_generic(Const::<1>, Const::<P>);
            for (i, (cx, cy)) in c.x.iter_mut().zip(c.y.iter_mut()).enumerate() {
                *cx += val * e12[i];
                *cy += val * e2[i];
            }
            for (i, ck) in c.kin.iter_mut().enumerate() {
                *ck += val * e12[ND + i];
            }
        }
        c
    }
}

/// A model with more dynamic states than the gradient's hyper-dual widths cover.
fn too_many_dynamic_states(nd: usize) -> DesignError {
    DesignError::InvalidCount {
        key: "settings.model".into(),
        expected: "a model of at most 6 states with dynamics (the width of the design \
                   gradient's hyper-dual numbers)"
            .into(),
        found: nd,
    }
}

/// The row of φy among the model's dynamic states.
fn phi_y_row<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>()
-> Result<usize, DesignError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    M::DYNAMIC
        .iter()
        .position(|&p| M::STATES[p] == State::PhiY)
        .ok_or(DesignError::InvalidValue {
            key: "settings.model".into(),
            expected: "a model in which φy has dynamics".into(),
            found: f64::NAN,
        })
}

/// The j-th of m equal steps from `t_prev` to `t_next` (the last ends exactly at `t_next`),
/// as the sweep crate and the filter step them.
fn step_times(t_prev: f64, t_next: f64, j: usize, m: usize) -> (f64, f64) {
    let h = (t_next - t_prev) / m as f64;
    let t0 = t_prev + j as f64 * h;
    let t1 = if j + 1 == m {
        t_next
    } else {
        t_prev + (j + 1) as f64 * h
    };
    (t0, t1)
}

/// The estimated set of the objective (for reports).
#[must_use]
pub fn estimated(obj: &DesignObjective) -> StateSet {
    obj.evaluator.state_set()
}
