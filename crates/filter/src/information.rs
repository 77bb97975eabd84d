//! Covariance analysis without simulation: Fisher information (Cramér-Rao bound) and the
//! consider (Schmidt) error budget of a reduced filter.
//!
//! Linearised about a nominal trajectory $X^\circ(t)$, the output at $t_k$ moves with the
//! initial state as $S_k = \partial y(t_k)/\partial X(0) = H_k\Psi_k$ (2 × 15), where
//! $\Psi_k = \partial X(t_k)/\partial X(0)$ is accumulated from the step Jacobians of
//! [`alignlab_sensitivity::propagate_step`] (this is the output sensitivity of Eqs. 24-26 with
//! the initial misalignments included). With $R = \sigma^2 I_2$ the information of all 15
//! states is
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
//! **Degree of observability** of state i: $1 - \sigma_{\text{posterior},i}/\sigma_{\text{prior},i}$
//! with both σ referring to X(0) ($\sqrt{(J^{-1})_{ii}}$ against the prior σ): 0 when the data
//! add nothing, → 1 when they determine the state far better than the prior.

use crate::ekf::scaled_cholesky;
use crate::error::FilterError;
use alignlab_model::{N_OUTPUTS, N_STATES, PlatformModel, State, StateSet};
use alignlab_sensitivity::propagate_step;
use nalgebra::{DMatrix, SMatrix};

type M15 = SMatrix<f64, N_STATES, N_STATES>;

/// The information of all 15 states along one nominal trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct InformationAnalysis {
    /// $G = \sum_k S_k^TR^{-1}S_k$ about X(0).
    pub information: M15,
    /// $\Psi_N = \partial X(t_N)/\partial X(0)$.
    pub final_transition: M15,
    /// $S_k$ at each sample time.
    pub output_sensitivities: Vec<SMatrix<f64, N_OUTPUTS, N_STATES>>,
    /// The nominal outputs $h(X^\circ(t_k), t_k)$.
    pub nominal_outputs: Vec<[f64; N_OUTPUTS]>,
    /// The nominal state at $t_N$.
    pub nominal_final: [f64; N_STATES],
    /// Measurement noise 1σ, rad/s.
    pub noise_sigma: f64,
    /// Final sample time, s.
    pub final_time: f64,
}

/// The Cramér-Rao bound of one estimated subset.
#[derive(Clone, Debug, PartialEq)]
pub struct Bound {
    /// The estimated states.
    pub estimated: StateSet,
    /// $J^{-1}$, the bound on the covariance of $\hat X_e(0)$ (n × n, order of Eq. 18).
    pub initial_covariance: DMatrix<f64>,
    /// $\Psi_{N,ee}J^{-1}\Psi_{N,ee}^T$, the bound at the final time.
    pub final_covariance: DMatrix<f64>,
    /// The prior 1σ of the estimated states (for the degree of observability).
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

    /// $1 - \sigma_{\text{posterior}}/\sigma_{\text{prior}}$ of each estimated state (X(0)).
    #[must_use]
    pub fn degree_of_observability(&self) -> Vec<f64> {
        (0..self.initial_covariance.nrows())
            .map(|i| 1.0 - self.initial_covariance[(i, i)].sqrt() / self.prior_sigma[i])
            .collect()
    }
}

/// Compute the information along the nominal trajectory from `x_nominal` at t = 0.
///
/// # Errors
/// [`FilterError::InvalidValue`] for a non-finite nominal, a non-positive noise, or
/// non-increasing times; [`FilterError::InvalidCount`] for zero sub-steps or no samples.
pub fn information_analysis(
    model: &PlatformModel,
    x_nominal: &[f64; N_STATES],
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
    if let Some(v) = x_nominal.iter().find(|v| !v.is_finite()) {
        return Err(FilterError::InvalidValue {
            key: "nominal state".into(),
            expected: "finite values",
            found: *v,
        });
    }
    let w = 1.0 / (noise_sigma * noise_sigma);
    let mut x = *x_nominal;
    let mut psi = M15::identity();
    let mut g = M15::zeros();
    let mut sens = Vec::with_capacity(times.len());
    let mut outs = Vec::with_capacity(times.len());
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
        x[..3].copy_from_slice(&step.x);
        // Ψ_k top rows = [Φ Γ] Ψ_{k-1} (the coefficient rows stay [0 I]).
        let top = step.jacobian * psi;
        for i in 0..3 {
            for c in 0..N_STATES {
                psi[(i, c)] = top[(i, c)];
            }
        }
        let lin = model.linearize(&x, t);
        let s = lin.dh * psi;
        g += (s.transpose() * s) * w;
        sens.push(s);
        outs.push(lin.h);
        t_prev = t;
    }
    Ok(InformationAnalysis {
        information: 0.5 * (g + g.transpose()),
        final_transition: psi,
        output_sensitivities: sens,
        nominal_outputs: outs,
        nominal_final: x,
        noise_sigma,
        final_time: t_prev,
    })
}

impl InformationAnalysis {
    /// The bound for the subset `estimated` with diagonal prior σ `prior_sigma` (full 15,
    /// only the estimated entries used).
    ///
    /// # Errors
    /// [`FilterError::InvalidValue`] for a non-positive prior σ of an estimated state;
    /// [`FilterError::NotPositiveDefinite`] if J cannot be factorised.
    pub fn bound(
        &self,
        estimated: StateSet,
        prior_sigma: &[f64; N_STATES],
    ) -> Result<Bound, FilterError> {
        let idx = estimated.indices();
        let n = idx.len();
        let sd: Vec<f64> = idx.iter().map(|&i| prior_sigma[i]).collect();
        for (&i, &s) in idx.iter().zip(&sd) {
            if !(s.is_finite() && s > 0.0) {
                return Err(FilterError::InvalidValue {
                    key: format!("prior_sigma.{}", alignlab_model::STATE_NAMES[i]),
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

    /// The final-time error (estimate − truth) of each estimated state caused by the omitted
    /// state `omitted` being off by `delta` (true − assumed): $(\Psi_{N,ee}J^{-1}G_{ec} -
    /// \Psi_{N,ec})\,\delta c$, in the order of `bound.estimated`.
    #[must_use]
    pub fn consider_bias(&self, bound: &Bound, omitted: State, delta: f64) -> Vec<f64> {
        let idx = bound.estimated.indices();
        let c = omitted.index();
        let n = idx.len();
        let g_ec = DMatrix::from_fn(n, 1, |i, _| self.information[(idx[i], c)]);
        let dx0 = &bound.initial_covariance * g_ec * delta;
        (0..n)
            .map(|i| {
                let through: f64 = (0..n)
                    .map(|j| self.final_transition[(idx[i], idx[j])] * dx0[j])
                    .sum();
                through - self.final_transition[(idx[i], c)] * delta
            })
            .collect()
    }

    /// The final-time error of the estimated states caused by residuals $r_k$ (truth outputs
    /// minus the filter model's outputs at the true parameters) and by `final_offset` (the
    /// filter model's final state minus the true final state, both at the true parameters).
    ///
    /// # Errors
    /// [`FilterError::MeasurementCount`] if `residuals` does not have one entry per sample.
    pub fn residual_bias(
        &self,
        bound: &Bound,
        residuals: &[[f64; N_OUTPUTS]],
        final_offset: &[f64; N_STATES],
    ) -> Result<Vec<f64>, FilterError> {
        if residuals.len() != self.output_sensitivities.len() {
            return Err(FilterError::MeasurementCount {
                expected: self.output_sensitivities.len(),
                found: residuals.len(),
            });
        }
        let idx = bound.estimated.indices();
        let n = idx.len();
        let w = 1.0 / (self.noise_sigma * self.noise_sigma);
        let mut b = DMatrix::<f64>::zeros(n, 1);
        for (s, r) in self.output_sensitivities.iter().zip(residuals) {
            for (i, &c) in idx.iter().enumerate() {
                b[i] += w * (s[(0, c)] * r[0] + s[(1, c)] * r[1]);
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

/// Whether a covariance block is positive definite (scaled Cholesky).
#[must_use]
pub fn is_positive_definite(p: &DMatrix<f64>) -> bool {
    scaled_cholesky(p).is_some()
}
