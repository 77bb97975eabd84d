//! Covariance analysis without simulation: Fisher information (Cramér-Rao bound) and the
//! consider (Schmidt) error budget of a reduced filter.
//!
//! Linearised about a nominal trajectory $X^\circ(t)$, the output at $t_k$ moves with the
//! initial state as $S_k = \partial y(t_k)/\partial X(0) = H_k\Psi_k$ ($N_Y \times N_X$), where
//! $\Psi_k = \partial X(t_k)/\partial X(0)$ is accumulated from the step Jacobians of
//! [`alignlab_model::propagate_step`] (this is the output sensitivity of Eqs. 24-26 with
//! the initial dynamic states included). With $R = \sigma^2 I$ the information of all the
//! model's states is
//!
//! $$ G = \sum_k S_k^T R^{-1} S_k, $$
//!
//! and for an estimated subset e with diagonal prior $P_0$ the Fisher information and the
//! bound on $X_e(0)$ are
//!
//! $$ J = P_{0,e}^{-1} + G_{ee}, \qquad \mathrm{cov}\,\hat X_e(0) \succeq J^{-1}. $$
//!
//! The bound at the final time is $\Psi_{N,ee}J^{-1}\Psi_{N,ee}^T$ (no process noise; for a
//! linear-Gaussian problem it equals the Kalman filter's final covariance).
//!
//! **With process noise** (bias instability, rate random walk or white process noise on the
//! estimated states) the information about X(0) no longer bounds the final error: the states
//! keep moving after the data that determined them. The bound at $t_N$ is then the posterior
//! covariance of the Kalman filter linearised along the same nominal trajectory, the Riccati
//! recursion ([`InformationAnalysis::posterior`])
//!
//! $$ P_k^- = \Psi_{k,k-1} P_{k-1} \Psi_{k,k-1}^T + Q_k, \qquad
//!    P_k = (I - K_kH_k)P_k^-(I - K_kH_k)^T + K_kRK_k^T, \quad
//!    K_k = P_k^-H_k^T(H_kP_k^-H_k^T + R)^{-1}, $$
//!
//! from $P_0$ = the prior on the estimated states and 0 on the held ones (known), with
//! $Q_k$ on the estimated states. It is taken in covariance form, not information form,
//! because $Q_k$ is singular (only a few states are driven) and the held states have no
//! prior information: the information form would need $Q_k^{-1}$ and $P_0^{-1}$, the
//! covariance form needs neither, and it is the filter's own recursion evaluated at the
//! truth, so the two cannot drift apart. With $Q = 0$ it equals
//! $\Psi_{N,ee}J^{-1}\Psi_{N,ee}^T$ (in exact arithmetic; a test pins the agreement). The
//! Fisher information, the degree of observability and the consider terms below keep their
//! no-process-noise meaning (they refer to X(0)).
//!
//! **Consider analysis.** A state c outside e, whose true value differs from the value the
//! filter assumes by $\delta c$ (true − assumed), leaves the residual $S_{k,c}\,\delta c$ in the
//! outputs, which the estimator fits with the states it has:
//!
//! $$ \delta\hat X_e(0) = J^{-1}G_{ec}\,\delta c, \qquad
//!    \delta\hat X_e(t_N) = \big(\Psi_{N,ee}J^{-1}G_{ec} - \Psi_{N,ec}\big)\,\delta c, $$
//!
//! the second term because the filter propagates the assumed c (errors are estimate − truth).
//! Treating $\delta c$ as random with 1σ $|\delta c|$, the same vector is the extra 1σ it adds to
//! each state (the consider covariance is its outer product). A model-form mismatch enters the
//! same way through its residual sequence $r_k$: $\delta\hat X_e(0) = J^{-1}\sum_k
//! S_{k,e}^TR^{-1}r_k$ ([`InformationAnalysis::residual_bias`]).
//!
//! **Variance reduction against the prior** of state i at the final time (what is sometimes
//! called its degree of observability): with the prior propagated to $t_N$ without data,
//! $P^-_N = \Psi_{N,ee}P_{0,e}\Psi_{N,ee}^T$, and the bound at $t_N$, $P_N$,
//!
//! $$ r_i = 1 - \frac{(P_N)_{ii}}{(P^-_N)_{ii}}, $$
//!
//! 0 when the data add nothing to the prior, → 1 when they determine the state far better
//! ([`InformationAnalysis::variance_reduction`]). It refers to $X(t_N)$, the quantity the bound
//! and the Monte Carlo report (for φy the azimuth at the end, not at the start: φy moves with
//! the biases and scale factors during the run, so the two differ).

use crate::ekf::scaled_cholesky;
use crate::error::FilterError;
use crate::fixed;
use crate::scenario::check_length;
use alignlab_model::state::name_list;
use alignlab_model::{AlignmentModel, PlatformModel, State, StateSet, propagate_step, with_model};
use nalgebra::{DMatrix, DVector, SMatrix};

/// The information of all the model's states along one nominal trajectory (matrices and
/// vectors in the model's state and output order).
#[derive(Clone, Debug, PartialEq)]
pub struct InformationAnalysis {
    /// The model's states (the order of every row and column below).
    pub states: &'static [State],
    /// $G = \sum_k S_k^TR^{-1}S_k$ about X(0) ($N_X \times N_X$).
    pub information: DMatrix<f64>,
    /// $\Psi_N = \partial X(t_N)/\partial X(0)$ ($N_X \times N_X$).
    pub final_transition: DMatrix<f64>,
    /// $S_k$ at each sample time ($N_Y \times N_X$).
    pub output_sensitivities: Vec<DMatrix<f64>>,
    /// The dynamic rows of $\Psi_k$ at each sample time ($N_D \times N_X$, rows in the order
    /// of the model's dynamic states; the rows of the constant states are $[0\ I]$), for the
    /// bound against time ([`InformationAnalysis::bound_history`]).
    pub dynamic_transitions: Vec<DMatrix<f64>>,
    /// The positions of the model's dynamic states (the rows of `dynamic_transitions`).
    pub dynamic: &'static [usize],
    /// The sample times $t_k$, s.
    pub sample_times: Vec<f64>,
    /// The nominal outputs $h(X^\circ(t_k), t_k)$.
    pub nominal_outputs: Vec<Vec<f64>>,
    /// The nominal state at $t_N$.
    pub nominal_final: Vec<f64>,
    /// Measurement noise 1σ, rad/s.
    pub noise_sigma: f64,
    /// Final sample time, s.
    pub final_time: f64,
    /// Per sample: the interval's step Jacobian $[\Phi_k\ \Gamma_k]$ ($N_D \times N_X$).
    pub step_jacobians: Vec<DMatrix<f64>>,
    /// Per sample: $H_k = \partial h/\partial X$ at the nominal state ($N_Y \times N_X$).
    pub output_jacobians: Vec<DMatrix<f64>>,
}

/// The Cramér-Rao bound of one estimated subset.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The estimated states.
    pub estimated: StateSet,
    /// $J^{-1}$, the bound on the covariance of $\hat X_e(0)$ (n × n, the model's order).
    pub initial_covariance: DMatrix<f64>,
    /// $\Psi_{N,ee}J^{-1}\Psi_{N,ee}^T$, the bound at the final time.
    pub final_covariance: DMatrix<f64>,
    /// The prior 1σ of the estimated states.
    pub prior_sigma: Vec<f64>,
}

impl Bound {
    /// 1σ bound of each estimated state at the final time, in order.
    #[must_use]
    pub fn final_sigma(&self) -> Vec<f64> {
        (0..self.final_covariance.nrows())
            .map(|i| self.final_covariance[(i, i)].sqrt())
            .collect()
    }
}

/// Compute the information along the nominal trajectory from `x_nominal` (one value per state
/// of `model`, model order) at t = 0.
///
/// # Errors
/// [`FilterError::WrongLength`] for a nominal state that does not fit the model;
/// [`FilterError::InvalidValue`] for a non-finite nominal, a non-positive noise, or
/// non-increasing times; [`FilterError::InvalidCount`] for zero sub-steps or no samples.
pub fn information_analysis(
    model: &PlatformModel,
    x_nominal: &[f64],
    times: &[f64],
    noise_sigma: f64,
    substeps: usize,
) -> Result<InformationAnalysis, FilterError> {
    if !(noise_sigma.is_finite() && noise_sigma > 0.0) {
        return Err(FilterError::InvalidValue {
            key: "noise_sigma".into(),
            expected: "a finite value > 0",
            found: noise_sigma,
        });
    }
    if substeps == 0 || times.is_empty() {
        return Err(FilterError::InvalidCount {
            key: if substeps == 0 { "substeps" } else { "samples" },
            expected: "at least 1",
            found: 0,
        });
    }
    check_length("nominal state", x_nominal, model.states())?;
    if let Some(v) = x_nominal.iter().find(|v| !v.is_finite()) {
        return Err(FilterError::InvalidValue {
            key: "nominal state".into(),
            expected: "finite values",
            found: *v,
        });
    }
    let states = model.states();
    let dynamic = model.kind.dynamic_positions();
    with_model!(model, |m| analyse(
        &m,
        (states, dynamic),
        x_nominal,
        times,
        noise_sigma,
        substeps
    ))
}

fn analyse<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    (states, dynamic): (&'static [State], &'static [usize]),
    x_nominal: &[f64],
    times: &[f64],
    noise_sigma: f64,
    substeps: usize,
) -> Result<InformationAnalysis, FilterError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let w = 1.0 / (noise_sigma * noise_sigma);
    let mut x: [f64; NX] = fixed("nominal state", x_nominal)?;
    let mut psi = SMatrix::<f64, NX, NX>::identity();
    let mut g = SMatrix::<f64, NX, NX>::zeros();
    let mut sens = Vec::with_capacity(times.len());
    let mut dyn_rows = Vec::with_capacity(times.len());
    let mut outs = Vec::with_capacity(times.len());
    let mut steps = Vec::with_capacity(times.len());
    let mut hs = Vec::with_capacity(times.len());
    let mut t_prev = 0.0;
    for &t in times {
        if !(t.is_finite() && t > t_prev) {
            return Err(FilterError::InvalidValue {
                key: "sample time".into(),
                expected: "finite, increasing, after t = 0",
                found: t,
            });
        }
        let step = propagate_step(model, &x, t_prev, t, substeps);
        for (i, &d) in M::DYNAMIC.iter().enumerate() {
            x[d] = step.x[i];
        }
        // Ψ_k dynamic rows = [Φ Γ] Ψ_{k-1} (the constant rows stay [0 I]).
        let top = step.jacobian * psi;
        for (i, &d) in M::DYNAMIC.iter().enumerate() {
            for c in 0..NX {
                psi[(d, c)] = top[(i, c)];
            }
        }
        let lin = model.linearize(&x, &model.kinematics(t));
        let s = lin.dh * psi;
        g += (s.transpose() * s) * w;
        steps.push(DMatrix::from_column_slice(ND, NX, step.jacobian.as_slice()));
        hs.push(DMatrix::from_column_slice(NY, NX, lin.dh.as_slice()));
        sens.push(DMatrix::from_column_slice(NY, NX, s.as_slice()));
        dyn_rows.push(DMatrix::from_fn(ND, NX, |i, c| psi[(M::DYNAMIC[i], c)]));
        outs.push(lin.h.to_vec());
        t_prev = t;
    }
    let g = 0.5 * (g + g.transpose());
    Ok(InformationAnalysis {
        states,
        information: DMatrix::from_column_slice(NX, NX, g.as_slice()),
        final_transition: DMatrix::from_column_slice(NX, NX, psi.as_slice()),
        output_sensitivities: sens,
        dynamic_transitions: dyn_rows,
        dynamic,
        sample_times: times.to_vec(),
        nominal_outputs: outs,
        nominal_final: x.to_vec(),
        noise_sigma,
        final_time: t_prev,
        step_jacobians: steps,
        output_jacobians: hs,
    })
}

impl InformationAnalysis {
    /// The bound for the subset `estimated` (of the model's states) with diagonal prior σ
    /// `prior_sigma` (one per state of the model, only the estimated entries used).
    ///
    /// # Errors
    /// [`FilterError::WrongModel`] for a subset of another model's states;
    /// [`FilterError::WrongLength`] for a prior σ list that does not fit the model;
    /// [`FilterError::InvalidValue`] for a non-positive prior σ of an estimated state;
    /// [`FilterError::NotPositiveDefinite`] if J cannot be factorised.
    pub fn bound(&self, estimated: StateSet, prior_sigma: &[f64]) -> Result<Bound, FilterError> {
        self.check_set("estimated", estimated)?;
        check_length("prior_sigma", prior_sigma, self.states)?;
        let idx = estimated.indices();
        let n = idx.len();
        let sd: Vec<f64> = idx.iter().map(|&i| prior_sigma[i]).collect();
        for (&i, &s) in idx.iter().zip(&sd) {
            if !(s.is_finite() && s > 0.0) {
                return Err(FilterError::InvalidValue {
                    key: format!("prior_sigma.{}", self.states[i].name()),
                    expected: "a finite value > 0 (the prior covariance must be positive definite)",
                    found: s,
                });
            }
        }
        // Scaled: J~ = D J D = I + D G D with D = diag(prior σ); J^{-1} = D J~^{-1} D.
        let jt = DMatrix::from_fn(n, n, |i, j| {
            let v = self.information[(idx[i], idx[j])] * sd[i] * sd[j];
            if i == j { v + 1.0 } else { v }
        });
        let chol = jt.cholesky().ok_or(FilterError::NotPositiveDefinite {
            what: "Fisher information",
            time_s: self.final_time,
        })?;
        let jt_inv = chol.inverse();
        let j_inv = DMatrix::from_fn(n, n, |i, j| jt_inv[(i, j)] * sd[i] * sd[j]);
        let psi_ee = DMatrix::from_fn(n, n, |i, j| self.final_transition[(idx[i], idx[j])]);
        let fin = &psi_ee * &j_inv * psi_ee.transpose();
        let fin = 0.5 * (&fin + fin.transpose());
        Ok(Bound {
            estimated,
            initial_covariance: j_inv,
            final_covariance: fin,
            prior_sigma: sd,
        })
    }

    /// The posterior covariance at the final time of the estimated subset `estimated` under
    /// process noise (module docs: the Riccati recursion, covariance form), n × n in the
    /// model's order. `process_noise(dt)` gives the variance added to each state of the model
    /// over an interval dt (only the estimated entries are used).
    ///
    /// # Errors
    /// As [`Self::bound`]; [`FilterError::WrongLength`] for a process noise that does not fit
    /// the model; [`FilterError::InvalidValue`] for a negative or non-finite one;
    /// [`FilterError::NotPositiveDefinite`] if an innovation covariance cannot be inverted.
    pub fn posterior(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
    ) -> Result<DMatrix<f64>, FilterError> {
        self.posterior_recursion(estimated, prior_sigma, process_noise, &mut |_, _| {})
    }

    /// The Kalman gain $K_k$ of the recursion of [`Self::posterior`] at every sample
    /// ($N_X \times N_Y$, model order; rows of the held states zero, as the filter holds
    /// them): the linear filter the bound describes, for the joint error prediction
    /// ([`crate::joint`]).
    ///
    /// # Errors
    /// As [`Self::posterior`].
    pub fn kalman_gains(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
    ) -> Result<Vec<DMatrix<f64>>, FilterError> {
        let mut gains = Vec::with_capacity(self.sample_times.len());
        self.posterior_recursion(estimated, prior_sigma, process_noise, &mut |_, k| {
            let mut k = k.clone();
            for i in (0..k.nrows()).filter(|&i| !estimated.contains_position(i)) {
                k.row_mut(i).fill(0.0);
            }
            gains.push(k);
        })?;
        Ok(gains)
    }

    /// The 1σ posterior of each state of `estimated` at t₀ = 0 (the prior σ) and after every
    /// sample under process noise: `[state][time]`, N + 1 values per state, the last the
    /// diagonal of [`Self::posterior`] (the same recursion, read at every step).
    ///
    /// # Errors
    /// As [`Self::posterior`].
    pub fn posterior_history(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
    ) -> Result<Vec<Vec<f64>>, FilterError> {
        let idx = estimated.indices();
        let mut out: Vec<Vec<f64>> = idx
            .iter()
            .map(|&i| {
                let mut v = Vec::with_capacity(self.sample_times.len() + 1);
                v.extend(prior_sigma.get(i).copied());
                v
            })
            .collect();
        self.posterior_recursion(estimated, prior_sigma, process_noise, &mut |p, _| {
            for (row, &i) in out.iter_mut().zip(&idx) {
                row.push(p[(i, i)].max(0.0).sqrt());
            }
        })?;
        Ok(out)
    }

    /// The posterior covariance of [`Self::posterior`] after every sample (n × n, model
    /// order), handed to `each` in sample order: the bound against time under process noise.
    ///
    /// # Errors
    /// As [`Self::posterior`].
    pub fn posterior_each(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
        each: &mut dyn FnMut(&DMatrix<f64>),
    ) -> Result<DMatrix<f64>, FilterError> {
        self.posterior_recursion(estimated, prior_sigma, process_noise, &mut |p, _| each(p))
    }

    /// The Riccati recursion of [`Self::posterior`], handing the full covariance after each
    /// sample's update and that sample's gain to `after_update`.
    fn posterior_recursion(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
        after_update: &mut dyn FnMut(&DMatrix<f64>, &DMatrix<f64>),
    ) -> Result<DMatrix<f64>, FilterError> {
        self.check_set("estimated", estimated)?;
        check_length("prior_sigma", prior_sigma, self.states)?;
        let nx = self.states.len();
        let mask: Vec<bool> = (0..nx).map(|i| estimated.contains_position(i)).collect();
        let mut p = DMatrix::<f64>::zeros(nx, nx);
        for i in (0..nx).filter(|&i| mask[i]) {
            let s = prior_sigma[i];
            if !(s.is_finite() && s > 0.0) {
                return Err(FilterError::InvalidValue {
                    key: format!("prior_sigma.{}", self.states[i].name()),
                    expected: "a finite value > 0 (the prior covariance must be positive definite)",
                    found: s,
                });
            }
            p[(i, i)] = s * s;
        }
        let r = self.noise_sigma * self.noise_sigma;
        let mut q_dt = f64::NAN;
        let mut q = vec![0.0; nx];
        let mut t_prev = 0.0;
        let mut f = DMatrix::<f64>::identity(nx, nx);
        for ((j, h), &t) in self
            .step_jacobians
            .iter()
            .zip(&self.output_jacobians)
            .zip(&self.sample_times)
        {
            let dt = t - t_prev;
            if dt != q_dt {
                q = process_noise(dt);
                check_length("process noise", &q, self.states)?;
                if let Some((i, v)) = q
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
                {
                    return Err(FilterError::InvalidValue {
                        key: format!("process noise.{}", self.states[i].name()),
                        expected: "a finite variance ≥ 0",
                        found: *v,
                    });
                }
                q_dt = dt;
            }
            // Ψ_{k,k-1}: the dynamic rows from the step, identity rows for the constants.
            for (row, &d) in self.dynamic.iter().enumerate() {
                for c in 0..nx {
                    f[(d, c)] = j[(row, c)];
                }
            }
            p = &f * &p * f.transpose();
            for i in (0..nx).filter(|&i| mask[i]) {
                p[(i, i)] += q[i];
            }
            let ph = &p * h.transpose();
            let mut s = h * &ph;
            for i in 0..s.nrows() {
                s[(i, i)] += r;
            }
            let s_inv = s.try_inverse().ok_or(FilterError::NotPositiveDefinite {
                what: "innovation covariance of the bound",
                time_s: t,
            })?;
            let k = &ph * s_inv;
            // Joseph form as two rank-N_Y corrections (the filter's own arithmetic).
            let p1 = &p - &k * ph.transpose();
            let p1h = &p1 * h.transpose();
            let p2 = &p1 - p1h * k.transpose();
            p = p2 + (&k * k.transpose()) * r;
            p = 0.5 * (&p + p.transpose());
            after_update(&p, &k);
            t_prev = t;
        }
        let idx = estimated.indices();
        let n = idx.len();
        Ok(DMatrix::from_fn(n, n, |a, b| p[(idx[a], idx[b])]))
    }

    /// The final-time error (estimate − truth) of each estimated state caused by the omitted
    /// state `omitted` being off by `delta` (true − assumed): $(\Psi_{N,ee}J^{-1}G_{ec} -
    /// \Psi_{N,ec})\,\delta c$, in the order of `bound.estimated`.
    ///
    /// # Errors
    /// [`FilterError::WrongModel`] for a bound of another model's states;
    /// [`FilterError::MissingState`] when the model does not carry `omitted`.
    pub fn consider_bias(
        &self,
        bound: &Bound,
        omitted: State,
        delta: f64,
    ) -> Result<Vec<f64>, FilterError> {
        self.check_set("bound", bound.estimated)?;
        let idx = bound.estimated.indices();
        let c = alignlab_model::state::position(self.states, omitted).ok_or_else(|| {
            FilterError::MissingState {
                key: "the consider analysis",
                expected: omitted.name(),
                found: name_list(self.states),
            }
        })?;
        let n = idx.len();
        let g_ec = DMatrix::from_fn(n, 1, |i, _| self.information[(idx[i], c)]);
        let dx0 = &bound.initial_covariance * g_ec * delta;
        Ok((0..n)
            .map(|i| {
                let through: f64 = (0..n)
                    .map(|j| self.final_transition[(idx[i], idx[j])] * dx0[j])
                    .sum();
                through - self.final_transition[(idx[i], c)] * delta
            })
            .collect())
    }

    /// The final-time error of the estimated states caused by residuals $r_k$ (truth outputs
    /// minus the filter model's outputs at the true parameters) and by `final_offset` (the
    /// filter model's final state minus the true final state, both at the true parameters).
    ///
    /// `residuals` holds one entry per output of the model per sample; `final_offset` one
    /// value per state of the model.
    ///
    /// # Errors
    /// [`FilterError::MeasurementCount`] if `residuals` does not have one entry per sample;
    /// [`FilterError::WrongLength`] for a residual or offset that does not fit the model;
    /// [`FilterError::WrongModel`] for a bound of another model's states.
    pub fn residual_bias(
        &self,
        bound: &Bound,
        residuals: &[Vec<f64>],
        final_offset: &[f64],
    ) -> Result<Vec<f64>, FilterError> {
        if residuals.len() != self.output_sensitivities.len() {
            return Err(FilterError::MeasurementCount {
                expected: self.output_sensitivities.len(),
                found: residuals.len(),
            });
        }
        self.check_set("bound", bound.estimated)?;
        check_length("final offset", final_offset, self.states)?;
        let idx = bound.estimated.indices();
        let n = idx.len();
        let w = 1.0 / (self.noise_sigma * self.noise_sigma);
        let mut b = DMatrix::<f64>::zeros(n, 1);
        for (s, r) in self.output_sensitivities.iter().zip(residuals) {
            if r.len() != s.nrows() || r.is_empty() {
                return Err(FilterError::WrongLength {
                    key: "residual".into(),
                    expected: s.nrows(),
                    found: r.len(),
                });
            }
            for (i, &c) in idx.iter().enumerate() {
                // Σ_o S_oc r_o, summed in output order.
                let mut dot = s[(0, c)] * r[0];
                for (o, ro) in r.iter().enumerate().skip(1) {
                    dot += s[(o, c)] * ro;
                }
                b[i] += w * dot;
            }
        }
        let dx0 = &bound.initial_covariance * b;
        Ok((0..n)
            .map(|i| {
                let through: f64 = (0..n)
                    .map(|j| self.final_transition[(idx[i], idx[j])] * dx0[j])
                    .sum();
                through + final_offset[idx[i]]
            })
            .collect())
    }
}

impl InformationAnalysis {
    /// The variance reduction against the prior at the final time, $1 - (P_N)_{ii} /
    /// (\Psi_{N,ee}P_{0,e}\Psi_{N,ee}^T)_{ii}$, of each state of `bound` (module docs), in its
    /// order.
    #[must_use]
    pub fn variance_reduction(&self, bound: &Bound) -> Vec<f64> {
        let idx = bound.estimated.indices();
        let n = idx.len();
        (0..n)
            .map(|i| {
                let prior: f64 = (0..n)
                    .map(|j| {
                        let p = self.final_transition[(idx[i], idx[j])] * bound.prior_sigma[j];
                        p * p
                    })
                    .sum();
                1.0 - bound.final_covariance[(i, i)] / prior
            })
            .collect()
    }

    /// The same analysis at the measurement noise 1σ `noise_sigma` (rad/s): with
    /// $R = \sigma^2 I$ the information is $G = \sum_k S_k^TS_k/\sigma^2$, so it scales by
    /// $(\sigma_0/\sigma)^2$ and nothing else changes (white noise; the bound against the
    /// gyro's angle random walk, σ = N/√Δt).
    ///
    /// # Errors
    /// [`FilterError::InvalidValue`] for a non-positive or non-finite `noise_sigma`.
    pub fn with_noise_sigma(&self, noise_sigma: f64) -> Result<Self, FilterError> {
        if !(noise_sigma.is_finite() && noise_sigma > 0.0) {
            return Err(FilterError::InvalidValue {
                key: "noise_sigma".into(),
                expected: "a finite value > 0",
                found: noise_sigma,
            });
        }
        let scale = (self.noise_sigma / noise_sigma).powi(2);
        let mut out = self.clone();
        out.information *= scale;
        out.noise_sigma = noise_sigma;
        Ok(out)
    }

    fn check_set(&self, key: &'static str, set: StateSet) -> Result<(), FilterError> {
        if set.model_states() == self.states {
            Ok(())
        } else {
            Err(FilterError::WrongModel {
                key,
                expected: name_list(self.states),
                found: name_list(set.model_states()),
            })
        }
    }
}

/// Whether a covariance block is positive definite (scaled Cholesky).
#[must_use]
pub fn is_positive_definite(p: &DMatrix<f64>) -> bool {
    scaled_cholesky(p).is_some()
}

/// The final variance of a linear functional $c^TX(t_N)$ of the estimated states, split by
/// source through the closed-loop recursion of the linearised filter
/// ([`InformationAnalysis::target_budget`]), SI, in the model's state and output order.
#[derive(Clone, Debug, PartialEq)]
pub struct SourceShares {
    /// Per state of the model: the share of its prior (0 for a held state).
    pub prior: Vec<f64>,
    /// Per state of the model: the share of its process noise (0 for a held state).
    pub process_noise: Vec<f64>,
    /// Per output of the model: the share of its measurement noise.
    pub measurement_noise: Vec<f64>,
    /// $c^TP_Nc$ of the Riccati recursion the gains come from.
    pub riccati_variance: f64,
}

impl SourceShares {
    /// The sum of every share.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.prior
            .iter()
            .chain(&self.process_noise)
            .chain(&self.measurement_noise)
            .sum()
    }
}

impl InformationAnalysis {
    /// The error budget of $c^TX(t_N)$ (`c` one weight per state of the model, zero on the
    /// held ones) for the estimated subset `estimated`: the shares of each state's prior,
    /// each state's process noise and each output's measurement noise in its final
    /// variance, exact for the linearised filter of [`Self::posterior`].
    ///
    /// With the gains $K_k$ of that recursion the estimation error obeys the closed loop
    /// $e_k = (I - K_kH_k)(\Psi_{k,k-1}e_{k-1} - w_k) + K_kv_k$, so
    /// $c^Te_N = \lambda_0^Te_0 + \sum_k \big(-\mu_k^Tw_k + \lambda_k^TK_kv_k\big)$ with
    /// $\lambda_N = c$, $\mu_k = (I - K_kH_k)^T\lambda_k$, $\lambda_{k-1} = \Psi_{k,k-1}^T\mu_k$.
    /// The sources are independent, so the final variance is the sum of
    /// $\sigma_{0,i}^2\lambda_{0,i}^2$ (prior of state i), $\sum_k q_{k,i}\mu_{k,i}^2$ (process
    /// noise of state i) and $\sum_k r\,(\lambda_k^TK_k)_o^2$ (noise of output o). The Joseph
    /// form of the recursion is exact for any gain, so the shares sum to its $c^TP_Nc$ to
    /// round-off (returned beside them for the check).
    ///
    /// # Errors
    /// As [`Self::posterior`]; [`FilterError::WrongLength`] for weights that do not fit the
    /// model.
    pub fn target_budget(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64],
        process_noise: &dyn Fn(f64) -> Vec<f64>,
        c: &[f64],
    ) -> Result<SourceShares, FilterError> {
        check_length("target weights", c, self.states)?;
        let nx = self.states.len();
        let mut gains: Vec<DMatrix<f64>> = Vec::with_capacity(self.sample_times.len());
        let mut last = DMatrix::<f64>::zeros(nx, nx);
        self.posterior_recursion(estimated, prior_sigma, process_noise, &mut |p, k| {
            gains.push(k.clone());
            last.copy_from(p);
        })?;
        let mask: Vec<bool> = (0..nx).map(|i| estimated.contains_position(i)).collect();
        let lam_n = DVector::from_fn(nx, |i, _| if mask[i] { c[i] } else { 0.0 });
        let riccati_variance = (lam_n.transpose() * &last * &lam_n)[(0, 0)];
        let r = self.noise_sigma * self.noise_sigma;
        let ny = self.output_jacobians.first().map_or(0, DMatrix::nrows);
        let mut prior = vec![0.0; nx];
        let mut process = vec![0.0; nx];
        let mut measurement = vec![0.0; ny];
        let mut lam = lam_n;
        let mut f = DMatrix::<f64>::identity(nx, nx);
        let mut q_dt = f64::NAN;
        let mut q = vec![0.0; nx];
        for k in (0..self.sample_times.len()).rev() {
            let t_prev = if k == 0 {
                0.0
            } else {
                self.sample_times[k - 1]
            };
            let dt = self.sample_times[k] - t_prev;
            if dt != q_dt {
                q = process_noise(dt);
                q_dt = dt;
            }
            let gain = &gains[k];
            let h = &self.output_jacobians[k];
            let lk = gain.transpose() * &lam;
            for (o, m) in measurement.iter_mut().enumerate() {
                *m += r * lk[o] * lk[o];
            }
            // μ = (I − K H)ᵀ λ = λ − Hᵀ (Kᵀ λ).
            let mu = &lam - h.transpose() * &lk;
            for i in (0..nx).filter(|&i| mask[i]) {
                process[i] += q[i] * mu[i] * mu[i];
            }
            for (row, &d) in self.dynamic.iter().enumerate() {
                for col in 0..nx {
                    f[(d, col)] = self.step_jacobians[k][(row, col)];
                }
            }
            lam = f.transpose() * mu;
        }
        for i in (0..nx).filter(|&i| mask[i]) {
            prior[i] = prior_sigma[i] * prior_sigma[i] * lam[i] * lam[i];
        }
        Ok(SourceShares {
            prior,
            process_noise: process,
            measurement_noise: measurement,
            riccati_variance,
        })
    }
}
