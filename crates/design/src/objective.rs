//! The design objective, the φy bound at T, and its exact gradient with respect to the knots.
//!
//! # The objective
//! As in the sweep crate: the output sensitivity $\Sigma_k = \partial y(t_k)/\partial X(0)$,
//! $G = \sum_k\Sigma_k^T\Sigma_k$, $\tilde J = I + w\,D G_{ee} D$ with $w = 1/\sigma^2$ (white
//! measurement noise, [`NoiseModel`]) and $D = \mathrm{diag}(\sigma_{0,e})$, and
//!
//! $$ \varphi = \sqrt{\tilde\psi^T\tilde J^{-1}\tilde\psi}, \qquad
//!    \tilde\psi_a = S_N[\varphi_y, e_a]\,\sigma_{0,a} \quad (D2) $$
//!
//! (the final-time bound of φy; $S_N$ the state sensitivity at T).
//!
//! # The gradient without differentiating matrices
//! With $u = \tilde J^{-1}\tilde\psi$ and the full-state vector $v$ ($v_{e_a} = \sigma_{0,a}u_a$,
//! zero elsewhere), the first variation of (D2) is
//!
//! $$ d\varphi^2 = 2u^T d\tilde\psi - u^T d\tilde J\,u
//!    = d\Big[\,2\,(S_N v)_{\varphi_y} - w\sum_k\lVert\Sigma_k v\rVert^2\Big]_{v\ \text{fixed}}
//!    \quad (D3) $$
//!
//! and $S v = y$ is the trajectory's directional derivative along v: it solves
//! $\dot y = \partial f/\partial X\,[y; v_C]$, $y(0) = v_D$, with $\Sigma_k v = \partial
//! h/\partial X\,[y_k; v_C]$. So the gradient of the bound is the gradient of a *scalar*
//! functional of the $2N_D$-dimensional system $z = (x, y)$ — no matrix is differentiated.
//!
//! # The adjoint
//! The knots enter only through the kinematics $\kappa = (s, c, V)$ at the RK4 evaluation
//! times. A reverse sweep of the discrete RK4 steps (the exact derivative of the arithmetic
//! the objective does, not of a continuous adjoint ODE) carries $\lambda = \partial Q/\partial
//! z$ backwards, starting from $\lambda_{y,\varphi_y} = 2$ at T; at each sample it adds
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
//! the direction $[y; v_C]$ (so its value is $f_X[y; v_C]$), the second the $2N_D + 3$ inputs
//! $(x, y, s, c, V)$; the mixed part is $\partial(f_X[y;v_C])/\partial(x, y, \kappa)$. Finally
//! $\partial Q/\partial A = c\,\partial Q/\partial s - s\,\partial Q/\partial c$,
//! $\partial Q/\partial\omega = \partial Q/\partial V$, through (D1) to the knots, and
//! $\partial\varphi/\partial q = (\partial Q/\partial q)/(2\varphi)$.
//!
//! Cost: one objective evaluation, one forward sweep of the $2N_D$ system in hyper-duals
//! (storing the stage Jacobians) and one reverse sweep — independent of the number of knots.

use crate::error::DesignError;
use crate::knots::{KnotGradient, KnotGrid};
use alignlab_model::{
    AlignmentModel, Augmented, Kinematics, Midpoint, PlatformModel, Propagator, State, StateSet,
    with_model,
};
use alignlab_sweep::{EvalSettings, Evaluator, ObjectiveKind, Objectives, Workspace};
use nalgebra::{Const, SMatrix, SVector, U1};
use num_dual::{Derivative, HyperDualSVec64};
use serde::{Deserialize, Serialize};

/// The measurement noise the bound assumes.
///
/// Only white measurement noise today: the information is $\sum_k \Sigma_k^T R^{-1}\Sigma_k$
/// with $R = \sigma^2 I$. Process noise (white rate noise, bias instability) turns the
/// information sum into a Riccati recursion; its place is here, as another variant, and in
/// the forward and reverse sweeps of this module, which would then carry the covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NoiseModel {
    /// White noise of 1σ `sigma` (rad/s) on every output.
    White {
        /// 1σ per output, rad/s.
        sigma: f64,
    },
}

impl NoiseModel {
    /// $w = 1/\sigma^2$.
    fn weight(&self) -> f64 {
        match self {
            Self::White { sigma } => 1.0 / (sigma * sigma),
        }
    }
}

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
            ObjectiveKind::PhiYBound => {}
            ObjectiveKind::PhiYCharacteristic
            | ObjectiveKind::SomMinSingularValue
            | ObjectiveKind::SomConditionNumber
            | ObjectiveKind::PhiYVarianceReduction
            | ObjectiveKind::DOptimality
            | ObjectiveKind::AOptimality
            | ObjectiveKind::EOptimality => {
                return Err(DesignError::InvalidValue {
                    key: format!("design.objective = \"{}\"", objective.name()),
                    expected: "phi_y_bound (the one objective with an exact knot gradient so far)"
                        .into(),
                    found: f64::NAN,
                });
            }
        }
        let mut settings = settings.clone();
        settings.compute = vec![ObjectiveKind::PhiYBound];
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
        Ok(Self {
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
        })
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

    /// The yardstick: the φy bound of `profile` at T with the gyro coefficients known
    /// exactly (only the states with dynamics estimated).
    ///
    /// # Errors
    /// As [`Evaluator::evaluate`].
    pub fn yardstick(&self, profile: &alignlab_model::RotationProfile) -> Result<f64, DesignError> {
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
            .phi_y_bound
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

    /// φy bound at T of the knot rates `q` (rad).
    ///
    /// # Errors
    /// A knot list that does not fit the grid; a non-finite integration.
    pub fn value(&self, q: &[f64]) -> Result<f64, DesignError> {
        let platform = self.platform(q)?;
        with_model!(&platform, |m| self.forward(&m).map(|f| f.value))
    }

    /// φy bound at T and its gradient with respect to the knot rates (module docs).
    ///
    /// # Errors
    /// As [`DesignObjective::value`]; a model with more than 6 dynamic states.
    pub fn value_gradient(&self, q: &[f64]) -> Result<ValueGradient, DesignError> {
        let platform = self.platform(q)?;
        with_model!(&platform, |m| self.value_gradient_model(&m))
    }

    fn value_gradient_model<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        model: &M,
    ) -> Result<ValueGradient, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let fwd = self.forward(model)?;
        // The hyper-dual width: (x, y, s, c, V); two sizes cover the models there are.
        let gradient = if 2 * ND + 3 <= 9 {
            self.reverse::<M, NX, NY, ND, NA, 9>(model, &fwd)?
        } else if 2 * ND + 3 <= 15 {
            self.reverse::<M, NX, NY, ND, NA, 15>(model, &fwd)?
        } else {
            return Err(DesignError::InvalidCount {
                key: "settings.model".into(),
                expected: "a model of at most 6 states with dynamics (the width of the \
                           design gradient's hyper-dual numbers)"
                    .into(),
                found: ND,
            });
        };
        Ok(ValueGradient {
            value: fwd.value,
            gradient: gradient.iter().map(|g| g / (2.0 * fwd.value)).collect(),
        })
    }

    /// The sweep over the samples of the augmented system: G, S_N, the bound, and v.
    fn forward<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &self,
        model: &M,
    ) -> Result<Forward<NX>, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let nominal: [f64; NX] = self
            .nominal
            .as_slice()
            .try_into()
            .map_err(|_| DesignError::NonFinite { what: "nominal" })?;
        let p = Propagator::new(model, &nominal, Midpoint::Exact);
        let mut z: Augmented<ND, NA> = p.initial();
        let tt = model.turntable();
        let mut kin = tt.at(0.0);
        let mut g = SMatrix::<f64, NX, NX>::zeros();
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        for k in 1..=self.samples {
            let (t_prev, t_next) = ((k - 1) as f64 * dt, k as f64 * dt);
            for j in 0..m {
                let (t0, t1) = step_times(t_prev, t_next, j, m);
                kin = p.step(&mut z, &kin, t0, t1);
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
        let psi = nalgebra::DVector::from_fn(n, |a, _| s[(row, self.idx[a])] * self.sd[a]);
        let chol = jt.cholesky().ok_or(DesignError::NonFinite {
            what: "Cholesky factor of the Fisher information",
        })?;
        let u = chol.solve(&psi);
        let value = psi.dot(&u).sqrt();
        let mut v = [0.0; NX];
        for a in 0..n {
            v[self.idx[a]] = self.sd[a] * u[a];
        }
        Ok(Forward { value, v, nominal })
    }

    /// ∂Q/∂q of (D3) by the adjoint (D4).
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
        fwd: &Forward<NX>,
    ) -> Result<Vec<f64>, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let tt = model.turntable();
        let (dt, m) = (self.settings.sample_interval_s, self.settings.substeps);
        let w = self.noise.weight();
        let lift = Lift::<NX, ND, P> {
            nominal: fwd.nominal,
            v: fwd.v,
        };
        // Forward sweep of z = (x, y) with the stage Jacobians.
        let mut x: SVector<f64, ND> = SVector::from_fn(|i, _| fwd.nominal[M::DYNAMIC[i]]);
        let mut y: SVector<f64, ND> = SVector::from_fn(|i, _| fwd.v[M::DYNAMIC[i]]);
        let mut steps: Vec<StepRecord<ND, P>> = Vec::with_capacity(self.samples * m);
        let mut outputs: Vec<SVector<f64, P>> = Vec::with_capacity(self.samples);
        let mut k1 = tt.at(0.0);
        for k in 1..=self.samples {
            let (t_prev, t_next) = ((k - 1) as f64 * dt, k as f64 * dt);
            for j in 0..m {
                let (t0, t1) = step_times(t_prev, t_next, j, m);
                let h = t1 - t0;
                let k0 = k1;
                let km = tt.at(t0 + 0.5 * h);
                k1 = tt.at(t1);
                let s1 = lift.stage(model, &x, &y, &k0);
                let s2 = lift.stage(
                    model,
                    &(x + s1.fx * (0.5 * h)),
                    &(y + s1.fy * (0.5 * h)),
                    &km,
                );
                let s3 = lift.stage(
                    model,
                    &(x + s2.fx * (0.5 * h)),
                    &(y + s2.fy * (0.5 * h)),
                    &km,
                );
                let s4 = lift.stage(model, &(x + s3.fx * h), &(y + s3.fy * h), &k1);
                x += (s1.fx + (s2.fx + s3.fx) * 2.0 + s4.fx) * (h / 6.0);
                y += (s1.fy + (s2.fy + s3.fy) * 2.0 + s4.fy) * (h / 6.0);
                steps.push(StepRecord {
                    t0,
                    h,
                    kin: [k0, km, k1],
                    jac: [s1.jac, s2.jac, s3.jac, s4.jac],
                });
            }
            // −2w (Σ_k v)^T ∂(Σ_k v)/∂(x, y, κ).
            outputs.push(lift.output(model, &x, &y, &k1) * (-2.0 * w));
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
        ly[row] = 2.0;
        let mut kg = KnotGradient::new(self.grid);
        let mut add_kin = |t: f64, kin: &Kinematics, g: &SVector<f64, P>| {
            let (gs, gc, gv) = (g[2 * ND], g[2 * ND + 1], g[2 * ND + 2]);
            let ga = gs * kin.cos_azimuth - gc * kin.sin_azimuth;
            kg.add(t, ga, gv);
        };
        for k in (1..=self.samples).rev() {
            let c = &outputs[k - 1];
            for i in 0..ND {
                lx[i] += c[i];
                ly[i] += c[ND + i];
            }
            add_kin(k as f64 * dt, &steps[k * m - 1].kin[2], c);
            for rec in steps[(k - 1) * m..k * m].iter().rev() {
                let h = rec.h;
                let mut a: [(SVector<f64, ND>, SVector<f64, ND>); 4] = [
                    (lx * (h / 6.0), ly * (h / 6.0)),
                    (lx * (h / 3.0), ly * (h / 3.0)),
                    (lx * (h / 3.0), ly * (h / 3.0)),
                    (lx * (h / 6.0), ly * (h / 6.0)),
                ];
                let coef = [0.0, 0.5 * h, 0.5 * h, h];
                let times = [rec.t0, rec.t0 + 0.5 * h, rec.t0 + 0.5 * h, rec.t0 + h];
                let kins = [rec.kin[0], rec.kin[1], rec.kin[1], rec.kin[2]];
                for i in (0..4).rev() {
                    let (jx, jy) = &rec.jac[i];
                    let b: SVector<f64, P> = jx.transpose() * a[i].0 + jy.transpose() * a[i].1;
                    add_kin(times[i], &kins[i], &b);
                    let bx = SVector::<f64, ND>::from_fn(|r, _| b[r]);
                    let by = SVector::<f64, ND>::from_fn(|r, _| b[ND + r]);
                    lx += bx;
                    ly += by;
                    if i > 0 {
                        a[i - 1].0 += bx * coef[i];
                        a[i - 1].1 += by * coef[i];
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
    value: f64,
    v: [f64; NX],
    nominal: [f64; NX],
}

/// One RK4 step of the reverse sweep: its start, length, kinematics at (t0, mid, t1) and
/// the four stage Jacobians (rows of x', rows of y'; columns x, y, s, c, V).
struct StepRecord<const ND: usize, const P: usize> {
    t0: f64,
    h: f64,
    kin: [Kinematics; 3],
    jac: [(SMatrix<f64, ND, P>, SMatrix<f64, ND, P>); 4],
}

/// One stage: F = (f, f_X[y; v_C]) and its Jacobian.
struct Stage<const ND: usize, const P: usize> {
    fx: SVector<f64, ND>,
    fy: SVector<f64, ND>,
    jac: (SMatrix<f64, ND, P>, SMatrix<f64, ND, P>),
}

type Hd<const P: usize> = HyperDualSVec64<1, P>;

/// Lifts (x, y, κ) into hyper-dual numbers (module docs).
struct Lift<const NX: usize, const ND: usize, const P: usize> {
    nominal: [f64; NX],
    v: [f64; NX],
}

fn unit<const P: usize>(i: usize) -> Derivative<f64, U1, Const<P>> {
    let mut m = SMatrix::<f64, 1, P>::zeros();
    m[i] = 1.0;
    Derivative::some(m)
}

impl<const NX: usize, const ND: usize, const P: usize> Lift<NX, ND, P> {
    fn state<M, const NY: usize, const NA: usize>(
        &self,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
    ) -> [Hd<P>; NX]
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let mut out: [Hd<P>; NX] = std::array::from_fn(|c| {
            let mut d = Hd::<P>::from_re(self.nominal[c]);
            if self.v[c] != 0.0 {
                d.eps1 = Derivative::some(SMatrix::<f64, 1, 1>::new(self.v[c]));
            }
            d
        });
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            out[p] = Hd::<P>::new(
                x[i],
                Derivative::some(SMatrix::<f64, 1, 1>::new(y[i])),
                unit::<P>(i),
                {
                    let mut m = SMatrix::<f64, 1, P>::zeros();
                    m[ND + i] = 1.0;
                    Derivative::some(m)
                },
            );
        }
        out
    }

    fn kinematics(&self, k: &Kinematics) -> Kinematics<Hd<P>> {
        let var = |re: f64, i: usize| {
            Hd::<P>::new(re, Derivative::none(), unit::<P>(i), Derivative::none())
        };
        Kinematics {
            sin_azimuth: var(k.sin_azimuth, 2 * ND),
            cos_azimuth: var(k.cos_azimuth, 2 * ND + 1),
            horizontal_earth_rate: Hd::<P>::from_re(k.horizontal_earth_rate),
            vertical_rate: var(k.vertical_rate, 2 * ND + 2),
        }
    }

    fn stage<M, const NY: usize, const NA: usize>(
        &self,
        model: &M,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
        k: &Kinematics,
    ) -> Stage<ND, P>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let f = model.rates_at(&self.state::<M, NY, NA>(x, y), &self.kinematics(k));
        let mut jx = SMatrix::<f64, ND, P>::zeros();
        let mut jy = SMatrix::<f64, ND, P>::zeros();
        let mut fx = SVector::<f64, ND>::zeros();
        let mut fy = SVector::<f64, ND>::zeros();
        for (i, d) in f.iter().enumerate() {
            fx[i] = d.re;
            fy[i] = d.eps1.unwrap_generic(Const::<1>, U1)[0];
            jx.set_row(i, &d.eps2.unwrap_generic(U1, Const::<P>));
            jy.set_row(i, &d.eps1eps2.unwrap_generic(Const::<1>, Const::<P>));
        }
        Stage {
            fx,
            fy,
            jac: (jx, jy),
        }
    }

    /// $\sum_o (\Sigma v)_o\,\partial(\Sigma v)_o/\partial(x, y, \kappa)$ at one sample.
    fn output<M, const NY: usize, const NA: usize>(
        &self,
        model: &M,
        x: &SVector<f64, ND>,
        y: &SVector<f64, ND>,
        k: &Kinematics,
    ) -> SVector<f64, P>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let h = model.outputs_at(&self.state::<M, NY, NA>(x, y), &self.kinematics(k));
        let mut c = SVector::<f64, P>::zeros();
        for d in &h {
            let val = d.eps1.unwrap_generic(Const::<1>, U1)[0];
            let row = d.eps1eps2.unwrap_generic(Const::<1>, Const::<P>);
            c += row.transpose() * val;
        }
        c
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
