//! The extended Kalman filter on any subset of the 15 states.
//!
//! The filter state is the full X of Eq. 18 in the frame the scheme runs in; the states
//! outside the estimated subset e are held at their assumed values and carry no covariance
//! (their rows and columns of P are zero, so their gain is zero). With the coefficients
//! constant (Eq. 17) the transition over one interval is
//!
//! $$ \Psi_k = \begin{bmatrix} \Phi_k & \Gamma_k \\ 0 & I_{12} \end{bmatrix},\qquad
//!    [\Phi_k\ \Gamma_k] = \frac{\partial x(t_k)}{\partial X(t_{k-1})} $$
//!
//! from [`alignlab_sensitivity::propagate_step`] (RK4 differentiated by dual numbers), so
//! $P^- = \Psi P \Psi^T + Q\,\Delta t$ only touches the first three rows and columns:
//! with $A = [\Phi\ \Gamma]P$ (3×15), $P^-_{0:3,0:3} = A[\Phi\ \Gamma]^T$ and
//! $P^-_{0:3,3:15} = A_{:,3:15}$. The update at $t_k$ with $H_k = \partial h/\partial X$ at the
//! prediction, $S = HP^-H^T + R$, $K = P^-H^TS^{-1}$, is the Joseph form
//!
//! $$ P^+ = (I - KH)P^-(I - KH)^T + KRK^T, $$
//!
//! evaluated as two rank-2 corrections ($P_1 = P^- - K(HP^-)$,
//! $P_2 = P_1 - (P_1H^T)K^T$, $P^+ = P_2 + KRK^T$), which is the same product without forming
//! the 15×15 matrix $I - KH$. P is symmetrised after every step, its diagonal checked positive
//! at every step and its estimated block checked positive definite (Cholesky) at the end.
//! $R = \sigma^2 I_2$; the process noise is $Q = \mathrm{diag}(q)$ (PSD) on the estimated states.

use crate::error::FilterError;
use crate::truth::Measurements;
use alignlab_model::{N_OUTPUTS, N_STATES, PlatformModel, StateSet};
use alignlab_sensitivity::propagate_step;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};
use serde::Serialize;

/// 15 × 15 covariance.
pub type Covariance = SMatrix<f64, N_STATES, N_STATES>;

/// The settings of one EKF run.
#[derive(Clone, Debug)]
pub struct EkfConfig<'a> {
    /// The model the filter uses (same equations as the truth).
    pub model: &'a PlatformModel,
    /// The states estimated; the others are held at their values in `initial`.
    pub estimated: StateSet,
    /// Prior mean of the estimated states and the assumed values of the held ones, at t = 0.
    pub initial: [f64; N_STATES],
    /// Prior 1σ of the estimated states (> 0); ignored for held states.
    pub prior_sigma: [f64; N_STATES],
    /// Process-noise PSD per state (≥ 0), units²/s.
    pub process_noise_psd: [f64; N_STATES],
    /// Measurement noise 1σ on each output, rad/s.
    pub noise_sigma: f64,
    /// RK4 sub-steps per interval.
    pub substeps: usize,
}

/// Per-step estimates and σ, for plotting.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EkfTrace {
    /// $t_0 = 0, t_1 \dots t_N$, s.
    pub times: Vec<f64>,
    /// The filter's full state after each update (prior at $t_0$).
    pub estimates: Vec<[f64; N_STATES]>,
    /// $\sqrt{P_{ii}}$ after each update (0 for held states).
    pub sigmas: Vec<[f64; N_STATES]>,
}

/// The outcome of one EKF run.
#[derive(Clone, Debug, PartialEq)]
pub struct EkfRun {
    /// The estimated subset.
    pub estimated: StateSet,
    /// The final state estimate (held states at their assumed values).
    pub estimate: [f64; N_STATES],
    /// The final covariance (zero rows/columns for held states).
    pub covariance: Covariance,
    /// The per-step trace, when asked for.
    pub trace: Option<EkfTrace>,
}

impl EkfRun {
    /// The normalised estimation error squared $e^T P_e^{-1} e$ over the estimated states,
    /// for the true state `truth` (same frame as the filter).
    ///
    /// # Errors
    /// [`FilterError::NotPositiveDefinite`] if the estimated block of P is not.
    pub fn nees(&self, truth: &[f64; N_STATES], time_s: f64) -> Result<f64, FilterError> {
        let idx = self.estimated.indices();
        let n = idx.len();
        let p = DMatrix::from_fn(n, n, |i, j| self.covariance[(idx[i], idx[j])]);
        let e = DVector::from_fn(n, |i, _| self.estimate[idx[i]] - truth[idx[i]]);
        let chol = scaled_cholesky(&p).ok_or(FilterError::NotPositiveDefinite {
            what: "EKF covariance",
            time_s,
        })?;
        let (l, d) = chol;
        // e^T P^{-1} e = ||L^{-1} D^{-1} e||² with P = D L L^T D.
        let z = DVector::from_fn(n, |i, _| e[i] / d[i]);
        let w = l
            .solve_lower_triangular(&z)
            .ok_or(FilterError::NotPositiveDefinite {
                what: "EKF covariance",
                time_s,
            })?;
        Ok(w.norm_squared())
    }
}

/// Cholesky of a covariance after scaling it to unit diagonal (the 15 states differ by
/// ten orders of magnitude in SI units): returns (L, d) with $P = D L L^T D$, D = diag(d).
pub(crate) fn scaled_cholesky(p: &DMatrix<f64>) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let n = p.nrows();
    let d: Vec<f64> = (0..n).map(|i| p[(i, i)].sqrt()).collect();
    if d.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return None;
    }
    let c = DMatrix::from_fn(n, n, |i, j| p[(i, j)] / (d[i] * d[j]));
    c.cholesky().map(|ch| (ch.l(), d))
}

/// Run the EKF over `measurements` (times must be increasing, first after t = 0).
///
/// # Errors
/// [`FilterError::InvalidValue`] for a non-positive noise or prior σ of an estimated state,
/// a negative process noise, non-finite inputs or a non-increasing time;
/// [`FilterError::InvalidCount`] for zero sub-steps;
/// [`FilterError::NotPositiveDefinite`] or [`FilterError::NonFinite`] if the filter breaks.
pub fn run_ekf(
    cfg: &EkfConfig<'_>,
    measurements: &Measurements,
    record: bool,
) -> Result<EkfRun, FilterError> {
    validate(cfg, measurements)?;
    let mask: [bool; N_STATES] = std::array::from_fn(|i| {
        alignlab_model::State::from_index(i).is_some_and(|s| cfg.estimated.contains(s))
    });
    let mut x = cfg.initial;
    let mut p = Covariance::zeros();
    for i in 0..N_STATES {
        if mask[i] {
            p[(i, i)] = cfg.prior_sigma[i] * cfg.prior_sigma[i];
        }
    }
    let r = cfg.noise_sigma * cfg.noise_sigma;
    let mut trace = record.then(|| {
        let mut t = EkfTrace {
            times: Vec::with_capacity(measurements.times.len() + 1),
            estimates: Vec::with_capacity(measurements.times.len() + 1),
            sigmas: Vec::with_capacity(measurements.times.len() + 1),
        };
        t.times.push(0.0);
        t.estimates.push(x);
        t.sigmas.push(std::array::from_fn(|i| p[(i, i)].sqrt()));
        t
    });
    let mut t_prev = 0.0;
    for (&t, y) in measurements.times.iter().zip(&measurements.values) {
        // Prediction: only the misalignment rows change (module docs).
        let step = propagate_step(cfg.model, &x, t_prev, t, cfg.substeps);
        x[..3].copy_from_slice(&step.x);
        let j = step.jacobian;
        let a = j * p;
        let top = a * j.transpose();
        for i in 0..3 {
            for c in 3..N_STATES {
                p[(i, c)] = a[(i, c)];
                p[(c, i)] = a[(i, c)];
            }
            for l in 0..3 {
                p[(i, l)] = 0.5 * (top[(i, l)] + top[(l, i)]);
            }
        }
        let dt = t - t_prev;
        for i in 0..N_STATES {
            if mask[i] {
                p[(i, i)] += cfg.process_noise_psd[i] * dt;
            } else {
                // A held misalignment stays known: no covariance leaks into it.
                for c in 0..N_STATES {
                    p[(i, c)] = 0.0;
                    p[(c, i)] = 0.0;
                }
            }
        }
        // Update.
        let lin = cfg.model.linearize(&x, t);
        let mut h = lin.dh;
        for c in 0..N_STATES {
            if !mask[c] {
                h[(0, c)] = 0.0;
                h[(1, c)] = 0.0;
            }
        }
        let nu = SVector::<f64, N_OUTPUTS>::new(y[0] - lin.h[0], y[1] - lin.h[1]);
        let ph = p * h.transpose();
        let mut s = h * ph;
        s[(0, 0)] += r;
        s[(1, 1)] += r;
        let s_inv = s.try_inverse().ok_or(FilterError::NotPositiveDefinite {
            what: "innovation covariance",
            time_s: t,
        })?;
        let k = ph * s_inv;
        let dx = k * nu;
        for i in 0..N_STATES {
            if mask[i] {
                x[i] += dx[i];
            }
        }
        let p1 = p - k * ph.transpose();
        let p1h = p1 * h.transpose();
        let p2 = p1 - p1h * k.transpose();
        p = p2 + (k * k.transpose()) * r;
        p = 0.5 * (p + p.transpose());
        for i in 0..N_STATES {
            let d = p[(i, i)];
            if !(d.is_finite() && x[i].is_finite()) {
                return Err(FilterError::NonFinite {
                    what: "EKF state or covariance",
                    time_s: t,
                });
            }
            if mask[i] && d <= 0.0 {
                return Err(FilterError::NotPositiveDefinite {
                    what: "EKF covariance",
                    time_s: t,
                });
            }
        }
        if let Some(tr) = trace.as_mut() {
            tr.times.push(t);
            tr.estimates.push(x);
            tr.sigmas
                .push(std::array::from_fn(|i| p[(i, i)].max(0.0).sqrt()));
        }
        t_prev = t;
    }
    let idx = cfg.estimated.indices();
    let n = idx.len();
    let pe = DMatrix::from_fn(n, n, |i, j| p[(idx[i], idx[j])]);
    if scaled_cholesky(&pe).is_none() {
        return Err(FilterError::NotPositiveDefinite {
            what: "EKF covariance",
            time_s: t_prev,
        });
    }
    Ok(EkfRun {
        estimated: cfg.estimated,
        estimate: x,
        covariance: p,
        trace,
    })
}

fn validate(cfg: &EkfConfig<'_>, m: &Measurements) -> Result<(), FilterError> {
    let bad = |key: String, expected: &'static str, found: f64| FilterError::InvalidValue {
        key,
        expected,
        found,
    };
    if !(cfg.noise_sigma.is_finite() && cfg.noise_sigma > 0.0) {
        return Err(bad(
            "noise_sigma".into(),
            "a finite value > 0",
            cfg.noise_sigma,
        ));
    }
    if cfg.substeps == 0 {
        return Err(FilterError::InvalidCount {
            key: "filter_substeps",
            expected: "at least 1",
            found: 0,
        });
    }
    for s in alignlab_model::ALL_STATES {
        let i = s.index();
        if !cfg.initial[i].is_finite() {
            return Err(bad(
                format!("prior_mean.{}", s.name()),
                "a finite value",
                cfg.initial[i],
            ));
        }
        let q = cfg.process_noise_psd[i];
        if !(q.is_finite() && q >= 0.0) {
            return Err(bad(
                format!("process_noise_psd.{}", s.name()),
                "a finite value ≥ 0",
                q,
            ));
        }
        let sd = cfg.prior_sigma[i];
        if cfg.estimated.contains(s) && !(sd.is_finite() && sd > 0.0) {
            return Err(bad(
                format!("prior_sigma.{}", s.name()),
                "a finite value > 0 (the prior covariance must be positive definite)",
                sd,
            ));
        }
    }
    if m.times.len() != m.values.len() {
        return Err(FilterError::MeasurementCount {
            expected: m.times.len(),
            found: m.values.len(),
        });
    }
    let mut prev = 0.0;
    for (t, y) in m.times.iter().zip(&m.values) {
        if !(t.is_finite() && *t > prev) {
            return Err(bad(
                "measurement time".into(),
                "finite, increasing, after t = 0",
                *t,
            ));
        }
        if !(y[0].is_finite() && y[1].is_finite()) {
            return Err(bad(
                "measurement value".into(),
                "a finite rate",
                if y[0].is_finite() { y[1] } else { y[0] },
            ));
        }
        prev = *t;
    }
    Ok(())
}
