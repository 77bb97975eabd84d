//! The noise density a set of printed estimation errors implies.
//!
//! A paper that states its noise as "σ" without the sampling interval leaves the density
//! $N = \sigma\sqrt{\Delta t}$ open, and only N enters the bound of a long run. Without
//! process noise and with a prior much wider than the posterior, the final-time bound of
//! every scheme is proportional to N: $b_i(N) = c_i N$ (Eq. F1), with $c_i$ the scheme's bound
//! at unit density. Reading each printed error $e_i$ (i = 1..k) as one draw from
//! $N(0, c_i^2N^2)$, the log-likelihood is
//!
//! $$ \ell(N) = -k\ln N - \frac{1}{2N^2}\sum_i \frac{e_i^2}{c_i^2} + \text{const}, \qquad (F2)$$
//!
//! maximised at
//!
//! $$ \hat N = \sqrt{\frac{S}{k}}, \qquad S = \sum_i \frac{e_i^2}{c_i^2}. \qquad (F3) $$
//!
//! Since $S/N^2 \sim \chi^2_k$ exactly, the 95 % interval is
//!
//! $$ N \in \Big[\sqrt{S/\chi^2_{k,0.975}},\ \sqrt{S/\chi^2_{k,0.025}}\Big], \qquad (F4) $$
//!
//! with the χ² quantiles from the regularised incomplete gamma function
//! ([`chi_square_cdf`], a convergent series; no approximation in the quantile beyond the
//! bisection tolerance).
//!
//! Eq. F1 is an approximation: the prior adds information that does not scale with N, so
//! the bound falls more slowly than N where the prior's information matters. The caller
//! checks it by recomputing the bounds at $\hat N$ ([`NoiseFit::proportionality`]); where it
//! fails, [`refine_density`] maximises the likelihood with the bounds $b_i(N)$ themselves,
//!
//! $$ \ell(N) = -\sum_i \Big(\ln b_i(N) + \frac{e_i^2}{2b_i(N)^2}\Big), \qquad (F5) $$
//!
//! by golden-section search in ln N, with the 95 % profile-likelihood interval
//! $2(\ell(\hat N) - \ell(N)) \le \chi^2_{1,0.95} = 3.841$ (Eq. F6; one parameter).

use crate::error::FilterError;
use schemars::JsonSchema;
use serde::Serialize;

/// The fitted density and its 95 % interval (SI, rad/√s), with what went in.
#[derive(Clone, Debug, PartialEq, Serialize, JsonSchema)]
pub struct NoiseFit {
    /// The maximum-likelihood density N̂ (Eq. F3), rad/√s.
    pub density: f64,
    /// Lower end of the 95 % interval (Eq. F4), rad/√s.
    pub lower: f64,
    /// Upper end of the 95 % interval, rad/√s.
    pub upper: f64,
    /// The printed errors $e_i$ (SI).
    pub errors: Vec<f64>,
    /// The bounds at unit density $c_i$ (SI per rad/√s).
    pub unit_bounds: Vec<f64>,
    /// $e_i/(c_i\hat N)$: each printed error in units of its bound at the fitted density.
    pub standardised: Vec<f64>,
    /// Largest relative departure from Eq. F1 over the schemes, |b_i(N̂)/(c_i N̂) − 1|
    /// (set by the caller after recomputing the bounds at N̂; `None` until then).
    pub proportionality: Option<f64>,
    /// How `density`, `lower`, `upper` were obtained: `"proportional"` (Eqs. F3, F4) or
    /// `"likelihood"` (Eqs. F5, F6, with the bounds recomputed at every trial density).
    pub method: &'static str,
    /// The closed-form estimate and interval of Eqs. F3-F4 (rad/√s), kept beside a
    /// likelihood refinement.
    pub proportional: (f64, f64, f64),
}

/// ℓ(N) of Eq. F5 for bounds `b` and errors `e`.
fn log_likelihood(e: &[f64], b: &[f64]) -> f64 {
    -e.iter()
        .zip(b)
        .map(|(e, b)| b.ln() + e * e / (2.0 * b * b))
        .sum::<f64>()
}

/// Refine `fit` by maximising Eq. F5 with the bounds `bounds(N)` recomputed at each trial
/// density (golden section in ln N over a factor 30 either side of the closed-form
/// estimate), and give the profile-likelihood interval of Eq. F6. `errors` as in
/// [`fit_density`].
///
/// # Errors
/// Whatever `bounds` returns.
pub fn refine_density<E>(
    fit: &NoiseFit,
    bounds: &mut dyn FnMut(f64) -> Result<Vec<f64>, E>,
) -> Result<NoiseFit, E> {
    let e = &fit.errors;
    let mut ll = |u: f64| -> Result<f64, E> { Ok(log_likelihood(e, &bounds(u.exp())?)) };
    let (mut a, mut b) = (fit.density.ln() - 30f64.ln(), fit.density.ln() + 30f64.ln());
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (ll(c)?, ll(d)?);
    for _ in 0..40 {
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = ll(c)?;
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = ll(d)?;
        }
    }
    let u_hat = 0.5 * (a + b);
    let l_hat = ll(u_hat)?;
    let threshold = 0.5 * chi_square_quantile_exact(1, 0.95);
    // The interval's ends: where ℓ has fallen by χ²₁(0.95)/2, by bisection on each side.
    let mut end = |toward: f64| -> Result<f64, E> {
        let (mut inside, mut outside) = (u_hat, u_hat + toward * 30f64.ln() * 2.0);
        for _ in 0..50 {
            let mid = 0.5 * (inside + outside);
            if l_hat - ll(mid)? <= threshold {
                inside = mid;
            } else {
                outside = mid;
            }
        }
        Ok((0.5 * (inside + outside)).exp())
    };
    let lower = end(-1.0)?;
    let upper = end(1.0)?;
    let density = u_hat.exp();
    let at = bounds(density)?;
    Ok(NoiseFit {
        density,
        lower,
        upper,
        errors: fit.errors.clone(),
        unit_bounds: at.iter().map(|b| b / density).collect(),
        standardised: fit.errors.iter().zip(&at).map(|(e, b)| e / b).collect(),
        proportionality: fit.proportionality,
        method: "likelihood",
        proportional: fit.proportional,
    })
}

/// The regularised lower incomplete gamma function P(a, x) by its series
/// $P(a,x) = e^{-x}x^a\sum_n x^n/\Gamma(a+n+1)$ (converges for every x ≥ 0; used here with
/// x ≤ a few hundred).
fn lower_gamma_regularised(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    // ln Γ(a + 1) for a a multiple of 1/2 (k/2 with k a whole number), by recursion.
    let mut ln_gamma = if (a.fract()).abs() < 1e-12 {
        0.0 // Γ(1) = 1
    } else {
        0.5 * std::f64::consts::PI.ln() // Γ(1/2)
    };
    let mut z = if (a.fract()).abs() < 1e-12 { 1.0 } else { 0.5 };
    while z < a + 1.0 - 1e-9 {
        ln_gamma += z.ln();
        z += 1.0;
    }
    let mut term = (a * x.ln() - x - ln_gamma).exp();
    let mut sum = term;
    let mut n = 1.0;
    while term > 1e-17 * sum && n < 10_000.0 {
        term *= x / (a + n);
        sum += term;
        n += 1.0;
    }
    sum.min(1.0)
}

/// The χ² cumulative distribution with `k` (≥ 1) degrees of freedom at `x`.
#[must_use]
pub fn chi_square_cdf(k: usize, x: f64) -> f64 {
    lower_gamma_regularised(k as f64 / 2.0, x / 2.0)
}

/// The `p` quantile of χ² with `k` degrees of freedom (bisection to 1e-12 relative).
#[must_use]
pub fn chi_square_quantile_exact(k: usize, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, (k as f64) * 10.0 + 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi_square_cdf(k, mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// Fit the density to the printed `errors` given each one's bound at unit density
/// `unit_bounds` (module docs, Eqs. F3, F4).
///
/// # Errors
/// [`FilterError::InvalidCount`] for no errors or lists of different lengths;
/// [`FilterError::InvalidValue`] for a non-finite error or a bound that is not finite and > 0.
pub fn fit_density(errors: &[f64], unit_bounds: &[f64]) -> Result<NoiseFit, FilterError> {
    if errors.is_empty() || errors.len() != unit_bounds.len() {
        return Err(FilterError::InvalidCount {
            key: "fit_noise_to_paper",
            expected: "one printed error per fitted scheme, at least one",
            found: errors.len(),
        });
    }
    for (&e, &c) in errors.iter().zip(unit_bounds) {
        if !e.is_finite() {
            return Err(FilterError::InvalidValue {
                key: "paper_error".into(),
                expected: "a finite printed error",
                found: e,
            });
        }
        if !(c.is_finite() && c > 0.0) {
            return Err(FilterError::InvalidValue {
                key: "bound at unit noise density".into(),
                expected: "a finite bound > 0",
                found: c,
            });
        }
    }
    let k = errors.len();
    let s: f64 = errors
        .iter()
        .zip(unit_bounds)
        .map(|(e, c)| (e / c).powi(2))
        .sum();
    let density = (s / k as f64).sqrt();
    let hi_q = chi_square_quantile_exact(k, 0.975);
    let lo_q = chi_square_quantile_exact(k, 0.025);
    Ok(NoiseFit {
        density,
        lower: (s / hi_q).sqrt(),
        upper: (s / lo_q).sqrt(),
        errors: errors.to_vec(),
        unit_bounds: unit_bounds.to_vec(),
        standardised: errors
            .iter()
            .zip(unit_bounds)
            .map(|(e, c)| e / (c * density))
            .collect(),
        proportionality: None,
        method: "proportional",
        proportional: (density, (s / hi_q).sqrt(), (s / lo_q).sqrt()),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chi_square_matches_closed_forms() {
        // k = 2: F = 1 − e^{−x/2}; k = 4: F = 1 − e^{−x/2}(1 + x/2); k = 1: erf(√(x/2)).
        for x in [0.1, 0.5, 1.0, 3.0, 7.5, 20.0] {
            let f2 = 1.0 - (-x / 2.0f64).exp();
            let f4 = 1.0 - (-x / 2.0f64).exp() * (1.0 + x / 2.0);
            assert!((chi_square_cdf(2, x) - f2).abs() < 1e-13, "{x}");
            assert!((chi_square_cdf(4, x) - f4).abs() < 1e-13, "{x}");
        }
        // Tabulated quantiles of χ²(4): 0.4844186 and 11.1432868.
        assert!((chi_square_quantile_exact(4, 0.025) - 0.484_418_6).abs() < 1e-6);
        assert!((chi_square_quantile_exact(4, 0.975) - 11.143_286_8).abs() < 1e-6);
        // χ²(1) 0.95 quantile is 1.959964² (the square of a two-sided normal 95 %).
        assert!((chi_square_quantile_exact(1, 0.95) - 1.959_964f64.powi(2)).abs() < 1e-5);
    }

    #[test]
    fn the_fit_maximises_the_likelihood() {
        let e = [25.0, 5.0, 7.0, 22.0];
        let c = [110.0, 21.0, 30.0, 95.0];
        let f = fit_density(&e, &c).unwrap();
        let ll = |n: f64| -> f64 {
            e.iter()
                .zip(&c)
                .map(|(e, c)| -(c * n).ln() - (e / (c * n)).powi(2) / 2.0)
                .sum()
        };
        for d in [0.9, 0.99, 1.01, 1.1] {
            assert!(ll(f.density) > ll(f.density * d));
        }
        assert!(f.lower < f.density && f.density < f.upper);
        // The interval is where S/N² is inside its central 95 %.
        let s: f64 = e.iter().zip(&c).map(|(e, c)| (e / c).powi(2)).sum();
        assert!((chi_square_cdf(4, s / f.lower.powi(2)) - 0.975).abs() < 1e-9);
        assert!((chi_square_cdf(4, s / f.upper.powi(2)) - 0.025).abs() < 1e-9);
        assert!(fit_density(&e, &c[..3]).is_err());
        assert!(fit_density(&e, &[1.0, 0.0, 1.0, 1.0]).is_err());
    }
}
