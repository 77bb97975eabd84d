//! Nelder-Mead simplex minimisation (Lagarias et al. 1998 variant with the standard
//! coefficients: reflection α = 1, expansion γ = 2, contraction ρ = ½, shrink σ = ½ — the
//! defaults of argmin's `NelderMead`).
//!
//! For n parameters the simplex holds n + 1 vertices ordered $f(x_1)\le\dots\le f(x_{n+1})$;
//! with the centroid $\bar x$ of the best n, each iteration tries
//! $x_r = \bar x + \alpha(\bar x - x_{n+1})$, then the expansion
//! $\bar x + \gamma(x_r - \bar x)$, the outside contraction $\bar x + \rho(x_r - \bar x)$ or
//! the inside contraction $\bar x + \rho(x_{n+1} - \bar x)$, and shrinks towards $x_1$ when all fail. Infeasible points carry $f = +\infty$ and are simply
//! never accepted over a finite vertex. The iteration is sequential and deterministic.
//!
//! argmin 0.11's solver needs its math traits for `Vec<f64>` (argmin-math with the `vec`
//! feature), which is not a workspace dependency; this implementation follows the same
//! algorithm so the dependency can replace it without changing results' meaning.

/// Why the minimisation stopped.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// The spread of f over the simplex fell below the tolerance.
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// Every vertex is infeasible (+∞): nothing to improve.
    NoFeasibleVertex,
}

/// The outcome of a minimisation.
#[derive(Clone, Debug, PartialEq)]
pub struct Minimum {
    /// The best vertex.
    pub x: Vec<f64>,
    /// f there.
    pub f: f64,
    /// Iterations done.
    pub iterations: usize,
    /// Cost evaluations done.
    pub evaluations: usize,
    /// Why it stopped.
    pub termination: Termination,
}

/// Minimise `f` from the initial simplex `simplex` (n + 1 vertices of length n).
/// Stops when $f_{n+1} - f_1 \le$ `f_tol` $\cdot(|f_1| + 10^{-300})$ or after `max_iterations`.
pub fn minimize<F: FnMut(&[f64]) -> f64>(
    mut f: F,
    simplex: Vec<Vec<f64>>,
    max_iterations: usize,
    f_tol: f64,
) -> Minimum {
    let mut evaluations = 0usize;
    let mut eval = |x: &[f64]| {
        evaluations += 1;
        let v = f(x);
        if v.is_nan() { f64::INFINITY } else { v }
    };
    let mut pts: Vec<(Vec<f64>, f64)> = simplex
        .into_iter()
        .map(|x| {
            let v = eval(&x);
            (x, v)
        })
        .collect();
    let n = pts.len().saturating_sub(1);
    let order = |pts: &mut Vec<(Vec<f64>, f64)>| pts.sort_by(|a, b| a.1.total_cmp(&b.1));
    order(&mut pts);
    let mut iterations = 0;
    let termination = loop {
        if pts[0].1 == f64::INFINITY {
            break Termination::NoFeasibleVertex;
        }
        let (best, worst) = (pts[0].1, pts[n].1);
        if worst.is_finite() && worst - best <= f_tol * (best.abs() + 1e-300) {
            break Termination::Converged;
        }
        if iterations >= max_iterations {
            break Termination::MaxIterations;
        }
        iterations += 1;
        let mut c = vec![0.0; n];
        for (x, _) in &pts[..n] {
            for (ci, xi) in c.iter_mut().zip(x) {
                *ci += xi / n as f64;
            }
        }
        let along = |t: f64, from: &[f64]| -> Vec<f64> {
            c.iter()
                .zip(from)
                .map(|(ci, xi)| ci + t * (xi - ci))
                .collect()
        };
        let xr = along(-1.0, &pts[n].0);
        let fr = eval(&xr);
        if fr < pts[0].1 {
            let xe = along(2.0, &xr);
            let fe = eval(&xe);
            pts[n] = if fe < fr { (xe, fe) } else { (xr, fr) };
        } else if fr < pts[n - 1].1 {
            pts[n] = (xr, fr);
        } else {
            let (xc, fc, accept) = if fr < pts[n].1 {
                let xc = along(0.5, &xr);
                let fc = eval(&xc);
                let ok = fc <= fr;
                (xc, fc, ok)
            } else {
                let xc = along(0.5, &pts[n].0);
                let fc = eval(&xc);
                let ok = fc < pts[n].1;
                (xc, fc, ok)
            };
            if accept {
                pts[n] = (xc, fc);
            } else {
                let x1 = pts[0].0.clone();
                for p in pts.iter_mut().skip(1) {
                    let xs: Vec<f64> = x1
                        .iter()
                        .zip(&p.0)
                        .map(|(a, b)| a + 0.5 * (b - a))
                        .collect();
                    let fs = eval(&xs);
                    *p = (xs, fs);
                }
            }
        }
        order(&mut pts);
    };
    let (x, fx) = pts.swap_remove(0);
    Minimum {
        x,
        f: fx,
        iterations,
        evaluations,
        termination,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_rosenbrock_minimum() {
        let rosen = |x: &[f64]| (1.0 - x[0]).powi(2) + 100.0 * (x[1] - x[0] * x[0]).powi(2);
        let m = minimize(
            rosen,
            vec![vec![-1.2, 1.0], vec![-1.0, 1.0], vec![-1.2, 1.2]],
            2000,
            1e-14,
        );
        assert!(
            (m.x[0] - 1.0).abs() < 1e-4 && (m.x[1] - 1.0).abs() < 1e-4,
            "{m:?}"
        );
    }

    #[test]
    fn respects_an_infeasible_region() {
        // Minimum of (x − 2)² on x ≤ 1 (f = +∞ beyond): the simplex ends at the boundary.
        let f = |x: &[f64]| {
            if x[0] > 1.0 {
                f64::INFINITY
            } else {
                (x[0] - 2.0).powi(2)
            }
        };
        let m = minimize(f, vec![vec![0.0], vec![0.5]], 500, 1e-12);
        assert!(m.x[0] <= 1.0 && m.x[0] > 0.999, "{m:?}");
        let none = minimize(|_| f64::INFINITY, vec![vec![0.0], vec![1.0]], 10, 1e-9);
        assert_eq!(none.termination, Termination::NoFeasibleVertex);
    }
}
