//! The free-form profile: the commanded rate at N equally spaced knots, linear between them.
//!
//! With knots $t_j = j\Delta$, $\Delta = T/(N-1)$, $j = 0 \dots N-1$, and knot rates $q_j$,
//!
//! $$ \omega(t) = \sum_j q_j\,\phi_j(t), \qquad A(t) = \sum_j q_j\,\Phi_j(t), \qquad
//!    \Phi_j(t) = \int_0^t \phi_j\,d\tau \quad (D1) $$
//!
//! with $\phi_j$ the hat functions of the grid. On segment i ($t_i \le t < t_{i+1}$,
//! $\tau = t - t_i$) only three kinds of $\Phi_j$ differ: the knots passed,
//! $\Phi_j = \Delta$ ($\Delta/2$ for j = 0); $\Phi_i = \[i > 0\]\,\Delta/2 + \tau - \tau^2/(2\Delta)$;
//! $\Phi_{i+1} = \tau^2/(2\Delta)$; and $\phi_i = 1 - \tau/\Delta$, $\phi_{i+1} = \tau/\Delta$.
//!
//! The rate is piecewise linear, i.e. the acceleration is piecewise constant: that is what a
//! rate-commanded turntable servo flies (a bounded torque), the limits become linear in the
//! knots ($|q_j| \le \omega_{\max}$, $|q_{j+1} - q_j| \le \alpha_{\max}\Delta$, so
//! $|\omega(t)| \le \omega_{\max}$ and $|\dot\omega| \le \alpha_{\max}$ hold *everywhere*, not
//! only at the knots), and the profile is the model crate's tabulated profile, which
//! integrates A(t) exactly. A cubic spline would have a continuous acceleration, but its
//! rate overshoots between knots, so a knot bound would not bound ω(t).

use crate::error::DesignError;
use alignlab_model::RotationProfile;
use serde::{Deserialize, Serialize};

/// The fewest and the most knots of a design.
pub const KNOT_RANGE: (usize, usize) = (8, 128);

/// N equally spaced knots over [0, T].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct KnotGrid {
    /// N.
    pub knots: usize,
    /// T, s.
    pub duration_s: f64,
}

impl KnotGrid {
    /// N knots over [0, T].
    ///
    /// # Errors
    /// N outside [`KNOT_RANGE`], a T that is not finite and > 0.
    pub fn new(knots: usize, duration_s: f64) -> Result<Self, DesignError> {
        if !(KNOT_RANGE.0..=KNOT_RANGE.1).contains(&knots) {
            return Err(DesignError::InvalidCount {
                key: "design.knots".into(),
                expected: format!("{} to {} knots", KNOT_RANGE.0, KNOT_RANGE.1),
                found: knots,
            });
        }
        if !(duration_s.is_finite() && duration_s > 0.0) {
            return Err(DesignError::InvalidValue {
                key: "design.duration_s".into(),
                expected: "a finite duration > 0 s".into(),
                found: duration_s,
            });
        }
        Ok(Self { knots, duration_s })
    }

    /// Knot spacing Δ, s.
    #[must_use]
    pub fn spacing(&self) -> f64 {
        self.duration_s / (self.knots - 1) as f64
    }

    /// The knot times $t_j$, s.
    #[must_use]
    pub fn times(&self) -> Vec<f64> {
        let d = self.spacing();
        (0..self.knots)
            .map(|j| {
                if j + 1 == self.knots {
                    self.duration_s
                } else {
                    j as f64 * d
                }
            })
            .collect()
    }

    /// The tabulated profile of knot rates `q` (rad/s).
    ///
    /// # Errors
    /// A rate list of another length than N, non-finite rates.
    pub fn profile(&self, q: &[f64]) -> Result<RotationProfile, DesignError> {
        self.check(q)?;
        Ok(RotationProfile::tabulated(self.times(), q.to_vec())?)
    }

    /// `q` checked to hold N finite rates.
    ///
    /// # Errors
    /// As [`KnotGrid::profile`].
    pub fn check(&self, q: &[f64]) -> Result<(), DesignError> {
        if q.len() != self.knots {
            return Err(DesignError::InvalidCount {
                key: "knot rates".into(),
                expected: format!("one rate per knot ({})", self.knots),
                found: q.len(),
            });
        }
        if let Some(v) = q.iter().find(|v| !v.is_finite()) {
            return Err(DesignError::InvalidValue {
                key: "knot rates".into(),
                expected: "finite rates".into(),
                found: *v,
            });
        }
        Ok(())
    }

    /// Segment index i and offset τ of time t (the last segment holds t = T).
    fn locate(&self, t: f64) -> (usize, f64) {
        let d = self.spacing();
        let i = ((t / d).floor().max(0.0) as usize).min(self.knots - 2);
        (i, t - i as f64 * d)
    }

    /// Knot rates sampled from any profile: $q_j = \omega(t_j)$.
    #[must_use]
    pub fn sample(&self, profile: &RotationProfile) -> Vec<f64> {
        self.times().iter().map(|&t| profile.rate(t)).collect()
    }

    /// The largest |A(t)| of the design `q` over [0, T], exact: at the knots and at the
    /// interior extrema where ω(t) changes sign (rad).
    #[must_use]
    pub fn max_abs_azimuth(&self, q: &[f64]) -> f64 {
        let d = self.spacing();
        let mut a = 0.0f64;
        let mut worst = 0.0f64;
        for i in 0..self.knots - 1 {
            let (w0, w1) = (q[i], q[i + 1]);
            if w0 * w1 < 0.0 {
                let tau = -w0 * d / (w1 - w0);
                worst = worst.max((a + 0.5 * w0 * tau).abs());
            }
            a += 0.5 * (w0 + w1) * d;
            worst = worst.max(a.abs());
        }
        worst
    }
}

/// ∂J/∂q accumulated from the sensitivities of J to the kinematics at many times, in
/// O(points + N) (the passed-knot terms through suffix sums, (D1)).
#[derive(Clone, Debug)]
pub(crate) struct KnotGradient {
    grid: KnotGrid,
    /// ∂J/∂A summed per segment (for the passed knots).
    seg_a: Vec<f64>,
    /// The direct terms of the two knots of each point's segment.
    grad: Vec<f64>,
}

impl KnotGradient {
    pub(crate) fn new(grid: KnotGrid) -> Self {
        Self {
            grid,
            seg_a: vec![0.0; grid.knots],
            grad: vec![0.0; grid.knots],
        }
    }

    /// Add ∂J/∂A(t) = `g_a` and ∂J/∂ω(t) = `g_w` at time t.
    pub(crate) fn add(&mut self, t: f64, g_a: f64, g_w: f64) {
        let d = self.grid.spacing();
        let (i, tau) = self.grid.locate(t);
        let u = tau / d;
        let half = if i > 0 { 0.5 * d } else { 0.0 };
        self.grad[i] += g_w * (1.0 - u) + g_a * (half + tau - 0.5 * tau * u);
        self.grad[i + 1] += g_w * u + g_a * (0.5 * tau * u);
        // Knots j < i are passed: Φ_j = Δ (Δ/2 for j = 0).
        self.seg_a[i] += g_a;
    }

    /// The gradient with respect to the knot rates.
    pub(crate) fn finish(mut self) -> Vec<f64> {
        let d = self.grid.spacing();
        let n = self.grid.knots;
        // Σ over segments i > j of seg_a[i].
        let mut suffix = 0.0;
        for j in (0..n).rev() {
            let full = if j == 0 { 0.5 * d } else { d };
            self.grad[j] += full * suffix;
            suffix += self.seg_a[j];
        }
        self.grad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// (D1): the accumulated gradient of A(t) and ω(t) equals the central difference of the
    /// tabulated profile's own A and ω.
    #[test]
    fn basis_matches_the_tabulated_profile() {
        let grid = KnotGrid::new(9, 100.0).unwrap();
        let q: Vec<f64> = (0..9).map(|j| 0.01 * (j as f64 * 0.7).sin()).collect();
        for &t in &[0.0, 3.0, 12.5, 50.0, 99.0, 100.0] {
            for (ga, gw) in [(1.0, 0.0), (0.0, 1.0)] {
                let mut kg = KnotGradient::new(grid);
                kg.add(t, ga, gw);
                let g = kg.finish();
                for j in 0..9 {
                    let h = 1e-6;
                    let mut qp = q.clone();
                    qp[j] += h;
                    let mut qm = q.clone();
                    qm[j] -= h;
                    let (pp, pm) = (grid.profile(&qp).unwrap(), grid.profile(&qm).unwrap());
                    let fd = if ga > 0.0 {
                        (pp.azimuth(t) - pm.azimuth(t)) / (2.0 * h)
                    } else {
                        (pp.rate(t) - pm.rate(t)) / (2.0 * h)
                    };
                    assert!(
                        (g[j] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                        "t {t} j {j}: {} vs {fd}",
                        g[j]
                    );
                }
            }
        }
    }

    #[test]
    fn max_abs_azimuth_finds_the_reversal() {
        let grid = KnotGrid::new(8, 70.0).unwrap();
        // +1 rad/s then −1: A peaks at the sign change inside a segment.
        let q = [1.0, 1.0, 1.0, 0.5, -0.5, -1.0, -1.0, -1.0];
        let p = grid.profile(&q).unwrap();
        let sampled = (0..=70_000)
            .map(|i| p.azimuth(f64::from(i) * 1e-3).abs())
            .fold(0.0, f64::max);
        assert!((grid.max_abs_azimuth(&q) - sampled).abs() < 1e-5);
    }
}
