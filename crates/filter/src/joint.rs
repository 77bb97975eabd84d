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
//!
//! # Under process noise
//! With bias instability (or any process noise) the states keep moving after the data that
//! determined them, so an estimate of X(0) no longer describes the final error: (J1) does not
//! extend. The final error is then that of the filter the bound describes — the Kalman
//! filter linearised along the nominal trajectory, with the gains $K_k$ of the same Riccati
//! recursion ([`InformationAnalysis::kalman_gains`], the recursion of
//! [`InformationAnalysis::posterior`]). Its error $e = \hat x - x$ over all the model's states
//! (held states included: the filter holds them, K has zero rows there) obeys
//!
//! $$ e_k = L_k e_{k-1} + K_k v_k - (I - K_kH_k)\,w_k, \qquad
//!    L_k = (I - K_kH_k)\Phi_k, \tag{J5} $$
//!
//! with $\Phi_k$ the step transition, $H_k$ the full output Jacobian (a held state's error
//! reaches the innovation), $v_k$ the measurement noise (cov $R$) and $w_k$ the truth's
//! process noise over the interval (cov $Q_k$, on every driven state, estimated or held).
//! So $e_N = M_N e_0 + \nu + c$, where $M_N = L_N\cdots L_1$, ν is the response to v and w
//! and c the response to the model-mismatch residuals (as v) plus the final offset. For a
//! state held at an earlier scheme k's final estimate, $e_{0,h} = e_k(t_N)_h + x_h(t_N) -
//! x_h(0)$, and the truth's own drift $x(t_N) - x(0)$ is the nominal one plus the response
//! ξ of $\xi_k = \Phi_k\xi_{k-1} + w_k$ — all linear in the same v, w. Every scheme's final
//! error is therefore $A_j d + c_j + \sum_r T_{j,r}\,\rho_r$ over the responses
//! $\rho_r \in \{\nu_i, \xi_i\}$, and the covariances of the responses follow from one
//! forward pass over pairs of them:
//!
//! $$ X^{(r,r')}_k = L^r_k X^{(r,r')}_{k-1} L^{r'T}_k + K^r_k R K^{r'T}_k
//!    + W^r_k Q_k W^{r'T}_k, \qquad X_0 = 0, \tag{J6} $$
//!
//! with $(L, K, W) = ((I-KH)\Phi, K, -(I-KH))$ for a filter's ν and $(\Phi, 0, I)$ for ξ.
//! Then $\mathrm{cov}\,e_j = A_jP_0A_j^T + \sum_{r,r'}T_{j,r}X^{(r,r')}T_{j,r'}^T$ (prior
//! drawn) — with Q = 0 this is (J4) again (in exact arithmetic; a test pins it).

use crate::error::FilterError;
use crate::information::{Bound, InformationAnalysis};
use crate::scheme::{HeldValue, Scheme};
use nalgebra::{DMatrix, DVector};
use std::collections::BTreeSet;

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

/// One scheme's part in the joint prediction under process noise (J5, J6), all in the
/// scheme's frame and the model's state order.
#[derive(Clone, Copy, Debug)]
pub struct JointScheme<'a> {
    /// The scheme.
    pub scheme: &'a Scheme,
    /// The information along the scheme's nominal trajectory (its step and output Jacobians).
    pub info: &'a InformationAnalysis,
    /// The scheme's bound (its estimated states).
    pub bound: &'a Bound,
    /// The truth at t = 0.
    pub x0: &'a [f64],
    /// Truth outputs minus the nominal outputs, per sample (the model mismatch).
    pub residuals: &'a [Vec<f64>],
    /// The nominal final state minus the true final state (the model mismatch).
    pub final_offset: &'a [f64],
}

/// One scheme's final error under process noise: $A d + c + \sum_r T_r\rho_r$ reduced to
/// what the Monte Carlo sees.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcessNoiseError {
    /// ∂e(t_N)/∂d, n × n (rows of the held states zero).
    pub a: DMatrix<f64>,
    /// The deterministic part, n.
    pub c: DVector<f64>,
    /// The covariance of the part driven by measurement and process noise, n × n.
    pub noise_covariance: DMatrix<f64>,
}

impl ProcessNoiseError {
    /// 1σ of each state's error with the prior mean drawn from the prior.
    #[must_use]
    pub fn sigma_prior_drawn(&self, prior_sigma: &[f64]) -> Vec<f64> {
        let p0 = DMatrix::from_diagonal(&DVector::from_iterator(
            prior_sigma.len(),
            prior_sigma.iter().map(|s| s * s),
        ));
        let cov = &self.a * p0 * self.a.transpose() + &self.noise_covariance;
        (0..cov.nrows())
            .map(|i| cov[(i, i)].max(0.0).sqrt())
            .collect()
    }

    /// 1σ of each state's error over the noise alone (fixed prior mean).
    #[must_use]
    pub fn sigma_noise(&self) -> Vec<f64> {
        (0..self.noise_covariance.nrows())
            .map(|i| self.noise_covariance[(i, i)].max(0.0).sqrt())
            .collect()
    }

    /// The mean error with the fixed prior-mean error `d`.
    ///
    /// # Panics
    /// If `d` does not have one value per state.
    #[must_use]
    pub fn mean_fixed_prior(&self, d: &[f64]) -> Vec<f64> {
        let m = &self.a * DVector::from_column_slice(d) + &self.c;
        m.iter().copied().collect()
    }
}

/// A response ρ of (J6): a scheme's filter-noise response ν, or the truth's drift ξ in a
/// scheme's frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Response {
    Filter(usize),
    Truth(usize),
}

/// One scheme's (L, K, −(I − KH), Φ) at one sample.
type StepMatrices = (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, DMatrix<f64>);

/// (L, K, W) of a response at one sample (J6): K and W are absent for the truth's ξ
/// (K = 0, W = I).
fn response_step(
    step: &[StepMatrices],
    r: Response,
) -> (&DMatrix<f64>, Option<&DMatrix<f64>>, Option<&DMatrix<f64>>) {
    match r {
        Response::Filter(j) => (&step[j].0, Some(&step[j].1), Some(&step[j].2)),
        Response::Truth(j) => (&step[j].3, None, None),
    }
}

/// The final errors (J5, J6) of `schemes`, run in order on the same data, under the process
/// noise `process_noise(dt)` (the variance added to each state over dt; the truth's, all
/// states) with the prior `prior_mean`, `prior_sigma` (model order).
///
/// # Errors
/// [`FilterError::MissingEarlierRun`] for a compensation naming a scheme not before it;
/// [`FilterError::WrongLength`] for lists that do not fit the model or schemes whose
/// information has other sample times; as [`InformationAnalysis::kalman_gains`].
#[allow(clippy::too_many_lines)]
pub fn process_noise_errors(
    schemes: &[JointScheme<'_>],
    prior_mean: &[f64],
    prior_sigma: &[f64],
    process_noise: &dyn Fn(f64) -> Vec<f64>,
) -> Result<Vec<ProcessNoiseError>, FilterError> {
    let Some(first) = schemes.first() else {
        return Ok(Vec::new());
    };
    let states = first.info.states;
    let n = states.len();
    let times = &first.info.sample_times;
    for j in schemes {
        for (key, v) in [
            ("x0", j.x0),
            ("prior_mean", prior_mean),
            ("prior_sigma", prior_sigma),
            ("final offset", j.final_offset),
        ] {
            crate::scenario::check_length(key, v, states)?;
        }
        if j.info.sample_times != *times || j.residuals.len() != times.len() {
            return Err(FilterError::WrongLength {
                key: format!("the samples of scheme {}", j.scheme.name),
                expected: times.len(),
                found: j.residuals.len().min(j.info.sample_times.len()),
            });
        }
    }
    let sigma2 = first.info.noise_sigma * first.info.noise_sigma;
    // Which responses each scheme's error holds (T_j's support), and the earlier scheme of
    // every compensation.
    let mut support: Vec<BTreeSet<Response>> = Vec::with_capacity(schemes.len());
    for (j, s) in schemes.iter().enumerate() {
        let mut set = BTreeSet::from([Response::Filter(j)]);
        for st in states {
            if let HeldValue::FromScheme(name) = s.scheme.held_value(*st) {
                let k = schemes[..j]
                    .iter()
                    .position(|e| e.scheme.name == name)
                    .ok_or_else(|| FilterError::MissingEarlierRun {
                        scheme: s.scheme.name.clone(),
                        needs: name.clone(),
                    })?;
                set.extend(support[k].iter().copied());
                set.insert(Response::Truth(j));
            }
        }
        support.push(set);
    }
    let mut pairs: BTreeSet<(Response, Response)> = BTreeSet::new();
    for set in &support {
        for &a in set {
            for &b in set {
                pairs.insert((a.min(b), a.max(b)));
            }
        }
    }
    let gains: Vec<Vec<DMatrix<f64>>> = schemes
        .iter()
        .map(|s| {
            s.info
                .kalman_gains(s.bound.estimated, prior_sigma, process_noise)
        })
        .collect::<Result<_, _>>()?;
    let eye = DMatrix::<f64>::identity(n, n);
    let mut m: Vec<DMatrix<f64>> = vec![eye.clone(); schemes.len()];
    let mut c: Vec<DVector<f64>> = vec![DVector::zeros(n); schemes.len()];
    let mut x: Vec<((Response, Response), DMatrix<f64>)> =
        pairs.iter().map(|&p| (p, DMatrix::zeros(n, n))).collect();
    let mut q_dt = f64::NAN;
    let mut q = DMatrix::<f64>::zeros(n, n);
    let mut t_prev = 0.0;
    for (k, &t) in times.iter().enumerate() {
        let dt = t - t_prev;
        if dt != q_dt {
            let v = process_noise(dt);
            crate::scenario::check_length("process noise", &v, states)?;
            q = DMatrix::from_diagonal(&DVector::from_vec(v));
            q_dt = dt;
        }
        // (L, K, W) of every scheme at this sample; Φ for the truth responses.
        let mut step: Vec<StepMatrices> = Vec::with_capacity(schemes.len());
        for (j, s) in schemes.iter().enumerate() {
            let mut phi = eye.clone();
            let jac = &s.info.step_jacobians[k];
            for (row, &d) in s.info.dynamic.iter().enumerate() {
                for col in 0..n {
                    phi[(d, col)] = jac[(row, col)];
                }
            }
            let gain = &gains[j][k];
            let ikh = &eye - gain * &s.info.output_jacobians[k];
            let l = &ikh * &phi;
            step.push((l, gain.clone(), -ikh, phi));
        }
        for ((a, b), xab) in &mut x {
            let (la, ka, wa) = response_step(&step, *a);
            let (lb, kb, wb) = response_step(&step, *b);
            let mut next = la * &*xab * lb.transpose();
            if let (Some(ka), Some(kb)) = (ka, kb) {
                next += (ka * kb.transpose()) * sigma2;
            }
            next += match (wa, wb) {
                (Some(wa), Some(wb)) => wa * &q * wb.transpose(),
                (Some(wa), None) => wa * &q,
                (None, Some(wb)) => &q * wb.transpose(),
                (None, None) => q.clone(),
            };
            *xab = next;
        }
        for (j, s) in schemes.iter().enumerate() {
            let r = DVector::from_column_slice(&s.residuals[k]);
            m[j] = &step[j].0 * &m[j];
            c[j] = &step[j].0 * &c[j] + &step[j].1 * r;
        }
        t_prev = t;
    }
    let cov = |a: Response, b: Response| -> DMatrix<f64> {
        let key = (a.min(b), a.max(b));
        let v = &x
            .iter()
            .find(|(p, _)| *p == key)
            .expect("every pair of a support was propagated")
            .1;
        if a <= b { v.clone() } else { v.transpose() }
    };
    // Each scheme's error, in order: A d + c + Σ T_r ρ_r.
    let mut out: Vec<ProcessNoiseError> = Vec::with_capacity(schemes.len());
    let mut terms: Vec<Vec<(Response, DMatrix<f64>)>> = Vec::with_capacity(schemes.len());
    for (j, s) in schemes.iter().enumerate() {
        let estimated = s.bound.estimated;
        let mut a0 = DMatrix::<f64>::zeros(n, n);
        let mut c0 = DVector::<f64>::zeros(n);
        let mut t0: Vec<(Response, DMatrix<f64>)> = Vec::new();
        let add = |t0: &mut Vec<(Response, DMatrix<f64>)>, r: Response, row: usize, v: &[f64]| {
            let i = match t0.iter().position(|(q, _)| *q == r) {
                Some(i) => i,
                None => {
                    t0.push((r, DMatrix::zeros(n, n)));
                    t0.len() - 1
                }
            };
            for (col, x) in v.iter().enumerate() {
                t0[i].1[(row, col)] += x;
            }
        };
        for (h, st) in states.iter().enumerate() {
            if estimated.contains_position(h) {
                a0[(h, h)] = 1.0;
                continue;
            }
            match s.scheme.held_value(*st) {
                HeldValue::Zero => c0[h] = -s.x0[h],
                HeldValue::PriorMean => c0[h] = prior_mean[h] - s.x0[h],
                HeldValue::Value(v) => c0[h] = v - s.x0[h],
                HeldValue::FromScheme(name) => {
                    let k = schemes[..j]
                        .iter()
                        .position(|e| e.scheme.name == name)
                        .expect("checked above");
                    for col in 0..n {
                        a0[(h, col)] = out[k].a[(h, col)];
                    }
                    c0[h] = out[k].c[h] + (s.info.nominal_final[h] - s.x0[h]);
                    for (r, tk) in &terms[k] {
                        let row: Vec<f64> = (0..n).map(|col| tk[(h, col)]).collect();
                        add(&mut t0, *r, h, &row);
                    }
                    let mut unit = vec![0.0; n];
                    unit[h] = 1.0;
                    add(&mut t0, Response::Truth(j), h, &unit);
                }
            }
        }
        let mut a = &m[j] * a0;
        let mut cj = &m[j] * c0 + &c[j] + DVector::from_column_slice(s.final_offset);
        let mut tj: Vec<(Response, DMatrix<f64>)> =
            t0.into_iter().map(|(r, t)| (r, &m[j] * t)).collect();
        match tj.iter_mut().find(|(r, _)| *r == Response::Filter(j)) {
            Some((_, t)) => *t += &eye,
            None => tj.push((Response::Filter(j), eye.clone())),
        }
        // Only the estimated rows are the scheme's result (as in J3).
        for h in (0..n).filter(|&h| !estimated.contains_position(h)) {
            a.row_mut(h).fill(0.0);
            cj[h] = 0.0;
            for (_, t) in &mut tj {
                t.row_mut(h).fill(0.0);
            }
        }
        let mut noise = DMatrix::<f64>::zeros(n, n);
        for (ra, ta) in &tj {
            for (rb, tb) in &tj {
                noise += ta * cov(*ra, *rb) * tb.transpose();
            }
        }
        let noise = 0.5 * (&noise + noise.transpose());
        out.push(ProcessNoiseError {
            a,
            c: cj,
            noise_covariance: noise,
        });
        terms.push(tj);
    }
    Ok(out)
}
