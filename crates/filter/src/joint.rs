//! The linearised final error of every scheme as one affine map of the shared random inputs,
//! so that schemes run on the same data (scheme IV compensating with scheme II's estimates)
//! are analysed with their joint covariance.
//!
//! Linearised about the truth and without process noise, an estimator of the subset E
//! (prior mean $\bar x$, diagonal prior $P_0$, information $G = \sum_k S_k^TR^{-1}S_k$ of all
//! the model's states about X(0)) that holds the states H at assumed values $a_H$ has the
//! initial-state error
//!
//! $$ e(0)_E = J_E^{-1}\big(P_{0,E}^{-1} d_E + s_E + G_{EH}\,\delta_H\big), \qquad
//!    J_E = P_{0,E}^{-1} + G_{EE}, \tag{J1} $$
//!
//! with $d = \bar x - x(0)$ the prior-mean error, $s = \sum_k S_k^TR^{-1}v_k$ the noise
//! projected on the states ($\mathrm{cov}\,s = G$, because every scheme sees the same noise
//! $v_k$) and $\delta_H = x_H(0) - a_H$ (true − assumed). Propagated to the end,
//!
//! $$ e(t_N)_E = \Psi_{N,EE}\,e(0)_E - \Psi_{N,EH}\,\delta_H + m_E, \tag{J2} $$
//!
//! $m_E$ the model-mismatch term ([`InformationAnalysis::residual_bias`]). For a state held at
//! an earlier scheme k's final estimate, $\delta_h = -e_k(t_N)_h - (x_h(t_N) - x_h(0))$: the
//! earlier scheme's error, itself affine in the same d and s. So every scheme's final error is
//!
//! $$ e_j(t_N) = A_j\,d + B_j\,s + c_j, \tag{J3} $$
//!
//! and, for schemes sharing data, the covariance follows from $\mathrm{cov}(d) = P_0$ (prior
//! mean drawn per run; the same draw for every scheme of the run) and $\mathrm{cov}(s) = G$:
//!
//! $$ \mathrm{cov}\,e_j = A_jP_0A_j^T + B_jGB_j^T, \qquad
//!    \text{fixed prior mean: } \mathrm{E}\,e_j = A_j d + c_j,\;
//!    \mathrm{cov}\,e_j = B_jGB_j^T. \tag{J4} $$
//!
//! Treating the compensating estimates as independent of the scheme's own data (a consider
//! term of 1σ per compensated state, added in quadrature) drops the cross-covariance
//! $B_j G B_k^T$ that (J4) keeps. For the full-state scheme (J4) with a drawn prior is
//! $J^{-1}(P_0^{-1} + G)J^{-1} = J^{-1}$, the bound: a check of the algebra.

use crate::error::FilterError;
use crate::information::{Bound, InformationAnalysis};
use crate::scheme::{HeldValue, Scheme};
use nalgebra::{DMatrix, DVector};

/// A final-time error $A d + B s + c$ (J3) over all the model's states (rows of states the
/// scheme does not estimate are zero), columns in the model's state order.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearError {
    /// ∂e(t_N)/∂d, n × n.
    pub a: DMatrix<f64>,
    /// ∂e(t_N)/∂s, n × n.
    pub b: DMatrix<f64>,
    /// The deterministic part (held states off their truth, model mismatch), n.
    pub c: DVector<f64>,
}

impl LinearError {
    /// 1σ of each state's error with the prior mean drawn from the prior (J4).
    #[must_use]
    pub fn sigma_prior_drawn(&self, info: &InformationAnalysis, prior_sigma: &[f64]) -> Vec<f64> {
        let p0 = DMatrix::from_diagonal(&DVector::from_iterator(
            prior_sigma.len(),
            prior_sigma.iter().map(|s| s * s),
        ));
        let cov =
            &self.a * p0 * self.a.transpose() + &self.b * &info.information * self.b.transpose();
        (0..cov.nrows())
            .map(|i| cov[(i, i)].max(0.0).sqrt())
            .collect()
    }

    /// 1σ of each state's error over the measurement noise alone (fixed prior mean, J4).
    #[must_use]
    pub fn sigma_noise(&self, info: &InformationAnalysis) -> Vec<f64> {
        let cov = &self.b * &info.information * self.b.transpose();
        (0..cov.nrows())
            .map(|i| cov[(i, i)].max(0.0).sqrt())
            .collect()
    }

    /// The mean error with the fixed prior-mean error `d` (J4).
    ///
    /// # Panics
    /// If `d` does not have one value per state.
    #[must_use]
    pub fn mean_fixed_prior(&self, d: &[f64]) -> Vec<f64> {
        let m = &self.a * DVector::from_column_slice(d) + &self.c;
        m.iter().copied().collect()
    }
}

/// The final-time error map (J1-J3) of `scheme` with the bound `bound` on `info` (the
/// information in the scheme's frame), for the truth `x0` / nominal final state `x_final`
/// in that frame, the model-mismatch term `mismatch` (one per estimated state, the bound's
/// order) and the error maps of the earlier schemes on the same data.
///
/// # Errors
/// [`FilterError::MissingEarlierRun`] for a compensation naming a scheme not in `earlier`;
/// [`FilterError::WrongLength`] for lists that do not fit the model.
#[allow(clippy::too_many_arguments)]
pub fn linear_error(
    info: &InformationAnalysis,
    bound: &Bound,
    scheme: &Scheme,
    x0: &[f64],
    prior_mean: &[f64],
    prior_sigma: &[f64],
    mismatch: &[f64],
    earlier: &[(String, LinearError)],
) -> Result<LinearError, FilterError> {
    let states = info.states;
    let n = states.len();
    for (key, v) in [
        ("x0", x0),
        ("prior_mean", prior_mean),
        ("prior_sigma", prior_sigma),
    ] {
        crate::scenario::check_length(key, v, states)?;
    }
    let e_idx = bound.estimated.indices();
    let h_idx: Vec<usize> = (0..n).filter(|i| !e_idx.contains(i)).collect();
    if mismatch.len() != e_idx.len() {
        return Err(FilterError::WrongLength {
            key: "model mismatch".into(),
            expected: e_idx.len(),
            found: mismatch.len(),
        });
    }
    let ne = e_idx.len();
    let nh = h_idx.len();
    // δ_H = aδ d + bδ s + cδ.
    let mut ad = DMatrix::<f64>::zeros(nh, n);
    let mut bd = DMatrix::<f64>::zeros(nh, n);
    let mut cd = DVector::<f64>::zeros(nh);
    for (r, &h) in h_idx.iter().enumerate() {
        match scheme.held_value(states[h]) {
            HeldValue::Zero => cd[r] = x0[h],
            HeldValue::PriorMean => cd[r] = x0[h] - prior_mean[h],
            HeldValue::Value(v) => cd[r] = x0[h] - v,
            HeldValue::FromScheme(name) => {
                let (_, k) = earlier.iter().find(|(n, _)| *n == name).ok_or_else(|| {
                    FilterError::MissingEarlierRun {
                        scheme: scheme.name.clone(),
                        needs: name.clone(),
                    }
                })?;
                for c in 0..n {
                    ad[(r, c)] = -k.a[(h, c)];
                    bd[(r, c)] = -k.b[(h, c)];
                }
                cd[r] = -k.c[h] - (info.nominal_final[h] - x0[h]);
            }
        }
    }
    let jinv = &bound.initial_covariance;
    let g_eh = DMatrix::from_fn(ne, nh, |i, j| info.information[(e_idx[i], h_idx[j])]);
    // P0_E^{-1} E and E (selection of the estimated rows).
    let p_sel = DMatrix::from_fn(ne, n, |i, c| {
        if c == e_idx[i] {
            1.0 / (prior_sigma[c] * prior_sigma[c])
        } else {
            0.0
        }
    });
    let sel = DMatrix::from_fn(ne, n, |i, c| if c == e_idx[i] { 1.0 } else { 0.0 });
    let a0 = jinv * (p_sel + &g_eh * &ad);
    let b0 = jinv * (sel + &g_eh * &bd);
    let c0 = jinv * (&g_eh * &cd);
    let psi_ee = DMatrix::from_fn(ne, ne, |i, j| info.final_transition[(e_idx[i], e_idx[j])]);
    let psi_eh = DMatrix::from_fn(ne, nh, |i, j| info.final_transition[(e_idx[i], h_idx[j])]);
    let at = &psi_ee * a0 - &psi_eh * ad;
    let bt = &psi_ee * b0 - &psi_eh * bd;
    let ct = &psi_ee * c0 - &psi_eh * cd + DVector::from_column_slice(mismatch);
    let mut out = LinearError {
        a: DMatrix::zeros(n, n),
        b: DMatrix::zeros(n, n),
        c: DVector::zeros(n),
    };
    for (i, &r) in e_idx.iter().enumerate() {
        for c in 0..n {
            out.a[(r, c)] = at[(i, c)];
            out.b[(r, c)] = bt[(i, c)];
        }
        out.c[r] = ct[i];
    }
    Ok(out)
}
