//! What a recording's innovations say about the filter that produced them: their
//! normalised squares (NIS) against the χ² interval, their whiteness, and the data's
//! log-likelihood under the filter's model.
//!
//! With innovations $\nu_k$ and their covariances $S_k$ (k = 1 … N, m outputs):
//!
//! - NIS $\epsilon_k = \nu_k^T S_k^{-1}\nu_k \sim \chi^2_m$ for a consistent filter; the mean
//!   over N samples has the 95 % interval $\chi^2_{Nm,0.025}/N \dots \chi^2_{Nm,0.975}/N$
//!   (Wilson–Hilferty, [`crate::chi_square_quantile`]).
//! - Whiteness: the whitened innovations $e_k = L_k^{-1}\nu_k$ ($S_k = L_kL_k^T$) are
//!   independent N(0, I) for a filter whose model is right; per output, the sample
//!   autocorrelation $\rho_l$ at lags l = 1 … L and the Ljung–Box statistic
//!   $Q = N(N+2)\sum_l \rho_l^2/(N-l) \sim \chi^2_L$, compared with its 95 % quantile.
//! - Log-likelihood of the data under the model (the prediction-error decomposition):
//!   $\ln p = -\tfrac12\sum_k(\ln\det S_k + \epsilon_k + m\ln 2\pi)$.

use crate::FilterError;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// The statistics of one run's innovations.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct InnovationStats {
    /// Samples N.
    pub samples: usize,
    /// Outputs m.
    pub outputs: usize,
    /// Mean NIS (m for a consistent filter).
    pub nis_mean: f64,
    /// Each sample's NIS νᵀS⁻¹ν, in order (not in the JSON: a CSV column).
    #[serde(skip)]
    #[schemars(skip)]
    pub nis: Vec<f64>,
    /// Its 95 % interval.
    pub nis_interval: (f64, f64),
    /// Whether the mean NIS is inside it.
    pub nis_inside: bool,
    /// Log-likelihood of the data under the filter's model.
    pub log_likelihood: f64,
    /// Lags L of the whiteness test.
    pub lags: usize,
    /// Ljung–Box Q per output.
    pub ljung_box: Vec<f64>,
    /// Its 95 % critical value (χ²_L).
    pub ljung_box_critical: f64,
    /// Whether every output's Q is below it.
    pub white: bool,
    /// The largest |ρ_l| over the lags and outputs.
    pub max_autocorrelation: f64,
}

/// The statistics of `innovations` with their covariances (row-major m × m each), the
/// whiteness test over `lags` lags.
///
/// # Errors
/// [`FilterError::WrongLength`] for lists of different lengths or a covariance of another
/// size; [`FilterError::InvalidValue`] for fewer than `lags` + 2 samples or zero lags;
/// [`FilterError::NotPositiveDefinite`] for a covariance that is not.
pub fn innovation_stats(
    innovations: &[Vec<f64>],
    covariances: &[Vec<f64>],
    lags: usize,
) -> Result<InnovationStats, FilterError> {
    let n = innovations.len();
    if covariances.len() != n {
        return Err(FilterError::WrongLength {
            key: "innovation covariances".into(),
            expected: n,
            found: covariances.len(),
        });
    }
    if lags == 0 || n < lags + 2 {
        return Err(FilterError::InvalidValue {
            key: "lags".into(),
            expected: "at least one lag and more samples than lags + 1",
            found: lags as f64,
        });
    }
    let m = innovations[0].len();
    let mut whitened: Vec<Vec<f64>> = vec![Vec::with_capacity(n); m];
    let (mut nis_sum, mut ll) = (0.0, 0.0);
    let mut nis_each = Vec::with_capacity(n);
    for (k, (nu, s)) in innovations.iter().zip(covariances).enumerate() {
        if nu.len() != m || s.len() != m * m {
            return Err(FilterError::WrongLength {
                key: format!("innovation {k}"),
                expected: m,
                found: nu.len(),
            });
        }
        let s = DMatrix::from_row_slice(m, m, s);
        let ch = s.cholesky().ok_or(FilterError::NotPositiveDefinite {
            what: "innovation covariance",
            time_s: k as f64,
        })?;
        let l = ch.l();
        let e = l
            .solve_lower_triangular(&DVector::from_column_slice(nu))
            .ok_or(FilterError::NotPositiveDefinite {
                what: "innovation covariance",
                time_s: k as f64,
            })?;
        let nis = e.norm_squared();
        let log_det: f64 = l.diagonal().iter().map(|d| 2.0 * d.ln()).sum();
        nis_sum += nis;
        nis_each.push(nis);
        ll -= 0.5 * (log_det + nis + m as f64 * (2.0 * std::f64::consts::PI).ln());
        for (i, w) in whitened.iter_mut().enumerate() {
            w.push(e[i]);
        }
    }
    let nf = n as f64;
    let nis_mean = nis_sum / nf;
    let dof = nf * m as f64;
    const Z975: f64 = 1.959_964;
    let nis_interval = (
        crate::chi_square_quantile(dof, -Z975) / nf,
        crate::chi_square_quantile(dof, Z975) / nf,
    );
    let mut ljung_box = Vec::with_capacity(m);
    let mut max_rho: f64 = 0.0;
    for w in &whitened {
        let mean = w.iter().sum::<f64>() / nf;
        let c0: f64 = w.iter().map(|v| (v - mean).powi(2)).sum();
        let mut q = 0.0;
        for lag in 1..=lags {
            let c: f64 = (lag..n).map(|k| (w[k] - mean) * (w[k - lag] - mean)).sum();
            let rho = if c0 > 0.0 { c / c0 } else { 0.0 };
            max_rho = max_rho.max(rho.abs());
            q += rho * rho / (nf - lag as f64);
        }
        ljung_box.push(nf * (nf + 2.0) * q);
    }
    let critical = crate::chi_square_quantile(lags as f64, 1.644_854);
    Ok(InnovationStats {
        samples: n,
        outputs: m,
        nis_mean,
        nis: nis_each,
        nis_interval,
        nis_inside: (nis_interval.0..=nis_interval.1).contains(&nis_mean),
        log_likelihood: ll,
        lags,
        white: ljung_box.iter().all(|q| *q < critical),
        ljung_box,
        ljung_box_critical: critical,
        max_autocorrelation: max_rho,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    fn draws(seed: u64, n: usize, s: &[f64]) -> Vec<Vec<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let l = DMatrix::from_row_slice(2, 2, s).cholesky().unwrap().l();
        (0..n)
            .map(|_| {
                let z = DVector::from_fn(2, |_, _| StandardNormal.sample(&mut rng));
                (&l * z).iter().copied().collect()
            })
            .collect()
    }

    /// Over 20 records of consistent white innovations, the 95 % tests pass about 19 times
    /// (at least 16: below with probability < 2 %); a covariance twice too large and a
    /// moving average fail every time.
    #[test]
    fn white_consistent_innovations_pass_and_others_fail() {
        let n = 2000;
        let s = vec![4.0, 1.0, 1.0, 2.0];
        let covs = vec![s.clone(); n];
        let big = vec![s.iter().map(|v| 2.0 * v).collect::<Vec<_>>(); n];
        let (mut nis_ok, mut white_ok) = (0, 0);
        for seed in 0..20 {
            let d = draws(seed, n, &s);
            let st = innovation_stats(&d, &covs, 20).unwrap();
            nis_ok += usize::from(st.nis_inside);
            white_ok += usize::from(st.white);
            // The log-likelihood of N(0, S) draws: −½ Σ (ln det S + ε + 2 ln 2π).
            let want = -0.5 * nf_sum(&d, &s);
            assert!((st.log_likelihood - want).abs() < 1e-9 * want.abs());
            assert!(!innovation_stats(&d, &big, 20).unwrap().nis_inside);
            let ma: Vec<Vec<f64>> = (1..n)
                .map(|k| vec![d[k][0] + d[k - 1][0], d[k][1] + d[k - 1][1]])
                .collect();
            let st = innovation_stats(&ma, &covs[1..], 20).unwrap();
            assert!(!st.white, "{st:?}");
        }
        assert!(nis_ok >= 16 && white_ok >= 16, "{nis_ok} {white_ok}");
        let d = draws(0, 5, &s);
        assert!(innovation_stats(&d, &covs[..5], 20).is_err());
    }

    fn nf_sum(draws: &[Vec<f64>], s: &[f64]) -> f64 {
        let sm = DMatrix::from_row_slice(2, 2, s);
        let inv = sm.clone().try_inverse().unwrap();
        let det = sm.determinant();
        draws
            .iter()
            .map(|d| {
                let v = DVector::from_column_slice(d);
                det.ln()
                    + (v.transpose() * &inv * &v)[(0, 0)]
                    + 2.0 * (2.0 * std::f64::consts::PI).ln()
            })
            .sum()
    }
}
