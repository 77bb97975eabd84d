//! The constrained optimiser: the spectral projected gradient method (SPG, Birgin, Martínez
//! and Raydan 2000, algorithm SPG2) with a non-monotone line search, on the scaled knots.
//!
//! # Why SPG
//! The feasible set (D5) is a polytope with up to 3N slabs (rate, rate difference, cable
//! wrap), whose Euclidean projection is cheap and exact (Dykstra), while the objective is
//! smooth with an exact gradient. L-BFGS-B handles boxes only (the rate-difference and
//! cable-wrap limits are not boxes); COBYLA ignores the gradient; SLSQP needs a QP
//! sub-solver and the Hessian approximation is of little use when the active set changes
//! at every step. SPG needs only the gradient and the projection, keeps every iterate
//! feasible (so no design is ever clipped after the fact), and its Barzilai-Borwein step
//! adapts to the objective's scale. The stopping measure is the projected-gradient norm
//! $\lVert P(p - \nabla f) - p\rVert_\infty$, zero exactly at a stationary point of the
//! constrained problem (a KKT point).
//!
//! Iteration k: $d = P(p - \lambda_k\nabla f) - p$; the step $\alpha \in \{1, \tfrac12, \dots\}$
//! is the first with $f(p + \alpha d) \le \max_{0\le i<M} f_{k-i} + \gamma\alpha\,\nabla f^Td$
//! (M = 10, γ = 1e-4); then $s = \alpha d$, $r = \nabla f_{k+1} - \nabla f_k$ and
//! $\lambda_{k+1} = s^Ts/s^Tr$ clamped to $[10^{-10}, 10^{10}]$ ($10^{10}$ if $s^Tr \le 0$).
//! The objective is scaled by its magnitude at the start, so the tolerances are relative.

use crate::error::DesignError;
use crate::limits::{FeasibleSet, ProjectionWorkspace};
use serde::{Deserialize, Serialize};

/// Settings of one optimisation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SpgConfig {
    /// Iteration limit.
    pub max_iterations: usize,
    /// Stop when the projected-gradient norm (scaled units) falls below this.
    pub tolerance: f64,
}

impl Default for SpgConfig {
    /// 300 iterations, projected-gradient norm 1e-6 (relative to the starting value per
    /// unit of ω_max).
    fn default() -> Self {
        Self {
            max_iterations: 300,
            tolerance: 1e-6,
        }
    }
}

/// One iteration of the trace.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TracePoint {
    /// Iteration (0: the start).
    pub iteration: usize,
    /// Objective (SI).
    pub value: f64,
    /// Projected-gradient norm (scaled units).
    pub projected_gradient: f64,
    /// Objective evaluations so far (gradients included).
    pub evaluations: usize,
}

/// How one optimisation ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SpgOutcome {
    /// The final scaled knots.
    pub point: Vec<f64>,
    /// The final objective (SI).
    pub value: f64,
    /// Iterations done.
    pub iterations: usize,
    /// Objective evaluations (each gradient counts as one evaluation and one gradient).
    pub evaluations: usize,
    /// Gradient evaluations.
    pub gradients: usize,
    /// Final projected-gradient norm (scaled units).
    pub projected_gradient: f64,
    /// Whether the tolerance was met (else the iteration limit ended it).
    pub converged: bool,
    /// Every iteration.
    pub trace: Vec<TracePoint>,
}

/// A value and gradient function of the scaled knots: (f, ∇f).
pub type GradientFn<'a> = dyn Fn(&[f64]) -> Result<(f64, Vec<f64>), DesignError> + 'a;

/// Minimise `f` over `set` from the feasible scaled point `p0`. `value(p)` returns f;
/// `gradient(p)` returns (f, ∇f) in the scaled variables.
///
/// # Errors
/// Errors of the objective or the projection.
pub fn spg(
    set: &FeasibleSet,
    p0: &[f64],
    config: &SpgConfig,
    value: &dyn Fn(&[f64]) -> Result<f64, DesignError>,
    gradient: &GradientFn<'_>,
) -> Result<SpgOutcome, DesignError> {
    const MEMORY: usize = 10;
    const GAMMA: f64 = 1e-4;
    let (lmin, lmax) = (1e-10, 1e10);
    // One projection workspace and buffer for the whole run (no allocation per projection).
    let mut ws = ProjectionWorkspace::default();
    let mut proj = Vec::with_capacity(p0.len());
    let mut buf = Vec::with_capacity(p0.len());
    let mut p = set.project(p0)?;
    let (f0, g0) = gradient(&p)?;
    // |f0|: objectives minimised as negative values (−σ_min, −log det J̃) are scaled too.
    let scale = if f0 != 0.0 && f0.is_finite() {
        1.0 / f0.abs()
    } else {
        1.0
    };
    let mut f = f0 * scale;
    let mut g: Vec<f64> = g0.iter().map(|v| v * scale).collect();
    let (mut evaluations, mut gradients) = (1usize, 1usize);
    // ‖P(p − g) − p‖∞.
    let pg_norm = |p: &[f64],
                   g: &[f64],
                   buf: &mut Vec<f64>,
                   proj: &mut Vec<f64>,
                   ws: &mut ProjectionWorkspace|
     -> Result<f64, DesignError> {
        buf.clear();
        buf.extend(p.iter().zip(g).map(|(a, b)| a - b));
        set.project_into(buf, proj, ws)?;
        Ok(proj
            .iter()
            .zip(p)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs())))
    };
    let mut pg = pg_norm(&p, &g, &mut buf, &mut proj, &mut ws)?;
    let mut lambda = (1.0 / pg.max(1e-300)).clamp(lmin, lmax);
    let mut history = vec![f];
    let mut trace = vec![TracePoint {
        iteration: 0,
        value: f0,
        projected_gradient: pg,
        evaluations,
    }];
    let mut iterations = 0;
    while iterations < config.max_iterations && pg > config.tolerance {
        iterations += 1;
        buf.clear();
        buf.extend(p.iter().zip(&g).map(|(a, b)| a - lambda * b));
        set.project_into(&buf, &mut proj, &mut ws)?;
        let d: Vec<f64> = proj.iter().zip(&p).map(|(a, b)| a - b).collect();
        let gtd: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
        let fmax = history.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut alpha = 1.0;
        let mut accepted = None;
        for _ in 0..40 {
            let cand: Vec<f64> = p.iter().zip(&d).map(|(a, b)| a + alpha * b).collect();
            let fc = value(&cand)? * scale;
            evaluations += 1;
            if fc <= fmax + GAMMA * alpha * gtd {
                accepted = Some(cand);
                break;
            }
            alpha *= 0.5;
        }
        let Some(next) = accepted else {
            // No descent along d to round-off: p is stationary as far as f64 can tell.
            break;
        };
        let (fv, gv) = gradient(&next)?;
        evaluations += 1;
        gradients += 1;
        let gn: Vec<f64> = gv.iter().map(|v| v * scale).collect();
        let s: Vec<f64> = next.iter().zip(&p).map(|(a, b)| a - b).collect();
        let r: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        let sts: f64 = s.iter().map(|v| v * v).sum();
        let str_: f64 = s.iter().zip(&r).map(|(a, b)| a * b).sum();
        lambda = if str_ <= 0.0 {
            lmax
        } else {
            (sts / str_).clamp(lmin, lmax)
        };
        p = next;
        f = fv * scale;
        g = gn;
        history.push(f);
        if history.len() > MEMORY {
            history.remove(0);
        }
        pg = pg_norm(&p, &g, &mut buf, &mut proj, &mut ws)?;
        trace.push(TracePoint {
            iteration: iterations,
            value: fv,
            projected_gradient: pg,
            evaluations,
        });
    }
    Ok(SpgOutcome {
        value: f / scale,
        point: p,
        iterations,
        evaluations,
        gradients,
        projected_gradient: pg,
        converged: pg <= config.tolerance,
        trace,
    })
}
