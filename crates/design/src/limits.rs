//! The turntable's limits on a design, the exact feasibility check, and the Euclidean
//! projection onto the feasible set that the optimiser uses.
//!
//! In the scaled knots $p_j = q_j/\omega_{\max}$ every limit is a slab or a box:
//!
//! $$ |p_j| \le 1, \qquad |p_{j+1} - p_j| \le \delta = \frac{\alpha_{\max}\Delta}{\omega_{\max}},
//!    \qquad |a_m^T p| \le \frac{A'_{\max}}{\omega_{\max}}, \qquad p_{N-1} = 0\ \text{(at rest)}
//!    \quad (D5) $$
//!
//! where $a_m^T p\,\omega_{\max} = A(t_m)$ at the knots and the segment midpoints (A is linear
//! in the knots, (D1)). Between those points A(t) is a quadratic with $|\ddot A| \le
//! \alpha_{\max}$, which can exceed the larger of its end values by at most
//! $\alpha_{\max}(\Delta/2)^2/8$; the slabs use $A'_{\max} = A_{\max} - \alpha_{\max}\Delta^2/32$,
//! so a point of the set satisfies the cable-wrap limit *everywhere*. The set is an
//! intersection of convex sets; its projection is computed by Dykstra's algorithm (Boyle and
//! Dykstra 1986), which, unlike plain alternating projections, converges to the projection
//! itself. Nothing is clipped silently: [`DesignLimits::violations`] checks a design exactly
//! (ω and A at the knots and at A's interior extrema) and names each violated limit.

use crate::error::DesignError;
use crate::knots::KnotGrid;
use serde::{Deserialize, Serialize};

/// Relative tolerance of the feasibility check (round-off of the projection).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-9;

/// The limits a design must respect. SI.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DesignLimits {
    /// Largest |ω|, rad/s.
    pub max_rate: f64,
    /// Largest |dω/dt|, rad/s².
    pub max_acceleration: f64,
    /// Largest |A(t) − A(0)|, rad (cable wrap), if any.
    pub max_azimuth: Option<f64>,
    /// Whether ω(T) = 0.
    pub ends_at_rest: bool,
}

/// One violated limit of a design.
#[derive(Clone, Debug, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LimitViolation {
    /// The limit (`max_rate`, `max_acceleration`, `max_azimuth`, `ends_at_rest`).
    pub limit: &'static str,
    /// The limit's value (SI; 0 for `ends_at_rest`).
    pub allowed: f64,
    /// The design's value (SI).
    pub found: f64,
}

impl DesignLimits {
    /// Check the limits themselves.
    ///
    /// # Errors
    /// Non-positive or non-finite limits; a cable wrap too tight for the acceleration limit
    /// on the grid (A'_max ≤ 0).
    pub fn validate(&self, grid: &KnotGrid) -> Result<(), DesignError> {
        let positive = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DesignError::InvalidValue {
                    key: key.into(),
                    expected: "a finite value > 0".into(),
                    found: v,
                })
            }
        };
        positive("design.limits.max_rate", self.max_rate)?;
        positive("design.limits.max_acceleration", self.max_acceleration)?;
        if let Some(a) = self.max_azimuth {
            positive("design.limits.max_azimuth", a)?;
            if self.slab_azimuth(grid).is_none() {
                return Err(DesignError::Infeasible {
                    key: "design.limits.max_azimuth".into(),
                    reason: format!(
                        "{a:e} rad is not above the margin α_max Δ²/32 = {:e} rad the knot grid \
                         needs (more knots or a wider limit)",
                        self.margin(grid)
                    ),
                });
            }
        }
        Ok(())
    }

    /// The smallest cable-wrap limit the knot grid admits, α_max Δ²/32, rad.
    #[must_use]
    pub fn margin(&self, grid: &KnotGrid) -> f64 {
        self.max_acceleration * grid.spacing().powi(2) / 32.0
    }

    /// A'_max of (D5), if positive.
    fn slab_azimuth(&self, grid: &KnotGrid) -> Option<f64> {
        self.max_azimuth
            .map(|a| a - self.margin(grid))
            .filter(|a| *a > 0.0)
    }

    /// Every limit the knot rates `q` violate, exactly (beyond [`FEASIBILITY_TOLERANCE`]).
    #[must_use]
    pub fn violations(&self, grid: &KnotGrid, q: &[f64]) -> Vec<LimitViolation> {
        let tol = 1.0 + FEASIBILITY_TOLERANCE;
        let mut out = Vec::new();
        let rate = q.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if rate > self.max_rate * tol {
            out.push(LimitViolation {
                limit: "max_rate",
                allowed: self.max_rate,
                found: rate,
            });
        }
        let d = grid.spacing();
        let acc = q
            .windows(2)
            .fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs() / d));
        if acc > self.max_acceleration * tol {
            out.push(LimitViolation {
                limit: "max_acceleration",
                allowed: self.max_acceleration,
                found: acc,
            });
        }
        if let Some(a) = self.max_azimuth {
            let found = grid.max_abs_azimuth(q);
            if found > a * tol {
                out.push(LimitViolation {
                    limit: "max_azimuth",
                    allowed: a,
                    found,
                });
            }
        }
        if self.ends_at_rest {
            let end = q.last().copied().unwrap_or(0.0).abs();
            if end > self.max_rate * FEASIBILITY_TOLERANCE {
                out.push(LimitViolation {
                    limit: "ends_at_rest",
                    allowed: 0.0,
                    found: end,
                });
            }
        }
        out
    }
}

/// The slabs of (D5) in the scaled knots, ready to project onto.
#[derive(Clone, Debug)]
pub struct FeasibleSet {
    n: usize,
    /// Upper bound of p_{N-1} (0 at rest, else 1); the lower is its negative.
    last_bound: f64,
    /// δ of the rate-difference slabs.
    delta: f64,
    /// Rows a_m of the cable-wrap slabs and their bound.
    wrap: Vec<Vec<f64>>,
    wrap_bound: f64,
}

/// The most Dykstra sweeps of one projection.
const MAX_SWEEPS: usize = 100_000;

impl FeasibleSet {
    /// The feasible set of `limits` on `grid` (the limits validated).
    ///
    /// # Errors
    /// As [`DesignLimits::validate`].
    pub fn new(grid: &KnotGrid, limits: &DesignLimits) -> Result<Self, DesignError> {
        limits.validate(grid)?;
        let n = grid.knots;
        let d = grid.spacing();
        let mut wrap = Vec::new();
        let mut wrap_bound = f64::INFINITY;
        if let Some(amax) = limits.slab_azimuth(grid) {
            wrap_bound = amax / limits.max_rate;
            // A(t_i) = Σ trapezoids; A(t_i + Δ/2) = A(t_i) + Δ(3 q_i + q_{i+1})/8.
            let mut knot = vec![0.0; n];
            for i in 0..n - 1 {
                let mut mid = knot.clone();
                mid[i] += 3.0 * d / 8.0;
                mid[i + 1] += d / 8.0;
                wrap.push(mid);
                knot[i] += 0.5 * d;
                knot[i + 1] += 0.5 * d;
                wrap.push(knot.clone());
            }
        }
        Ok(Self {
            n,
            last_bound: if limits.ends_at_rest { 0.0 } else { 1.0 },
            delta: limits.max_acceleration * d / limits.max_rate,
            wrap,
            wrap_bound,
        })
    }

    /// Whether the scaled knots satisfy every set to `tol`.
    fn contains(&self, p: &[f64], tol: f64) -> bool {
        p[..self.n - 1].iter().all(|v| v.abs() <= 1.0 + tol)
            && p[self.n - 1].abs() <= self.last_bound + tol
            && p.windows(2)
                .all(|w| (w[1] - w[0]).abs() <= self.delta + tol)
            && self
                .wrap
                .iter()
                .all(|a| dot(a, p).abs() <= self.wrap_bound + tol)
    }

    /// The Euclidean projection of the scaled knots `p` (Dykstra's algorithm).
    ///
    /// # Errors
    /// [`DesignError::Infeasible`] when the sweeps do not converge to a point of the set
    /// (the limits admit no design, e.g. ends at rest with too small an acceleration).
    pub fn project(&self, p: &[f64]) -> Result<Vec<f64>, DesignError> {
        let mut x = Vec::new();
        self.project_into(p, &mut x, &mut ProjectionWorkspace::default())?;
        Ok(x)
    }

    /// [`FeasibleSet::project`] into `x`, with the buffers of `ws` (no allocation once they
    /// have grown to the set's size).
    ///
    /// Dykstra keeps one increment per set; the increment of a set is zero outside the
    /// coordinates its projection moves, so the rate-difference slab of knots (j, j + 1)
    /// keeps two numbers, the box and the cable-wrap slabs N each (the same arithmetic as
    /// full-length increments, bit for bit).
    ///
    /// # Errors
    /// As [`FeasibleSet::project`].
    pub fn project_into(
        &self,
        p: &[f64],
        x: &mut Vec<f64>,
        ws: &mut ProjectionWorkspace,
    ) -> Result<(), DesignError> {
        let n = self.n;
        x.clear();
        x.extend_from_slice(p);
        // Increments: the box (n), the n − 1 slabs (2 each), the cable-wrap slabs (n each).
        let len = n + 2 * (n - 1) + n * self.wrap.len();
        ws.incr.clear();
        ws.incr.resize(len, 0.0);
        ws.w.clear();
        ws.w.resize(n, 0.0);
        let (boxed, rest) = ws.incr.split_at_mut(n);
        let (slabs, wraps) = rest.split_at_mut(2 * (n - 1));
        let w = &mut ws.w;
        for _ in 0..MAX_SWEEPS {
            let mut moved = 0.0f64;
            // The box.
            for (i, (xi, inc)) in x.iter_mut().zip(boxed.iter_mut()).enumerate() {
                let wi = *xi + *inc;
                let l = if i + 1 == n { self.last_bound } else { 1.0 };
                let projected = wi.clamp(-l, l);
                *inc = wi - projected;
                moved = moved.max((projected - *xi).abs());
                *xi = projected;
            }
            // |x_{j+1} − x_j| ≤ δ.
            for (j, inc) in slabs.chunks_exact_mut(2).enumerate() {
                let (w0, w1) = (x[j] + inc[0], x[j + 1] + inc[1]);
                let diff = w1 - w0;
                let excess = diff.abs() - self.delta;
                let (n0, n1) = if excess > 0.0 {
                    let shift = 0.5 * excess * diff.signum();
                    (w0 + shift, w1 - shift)
                } else {
                    (w0, w1)
                };
                inc[0] = w0 - n0;
                inc[1] = w1 - n1;
                moved = moved.max((n0 - x[j]).abs()).max((n1 - x[j + 1]).abs());
                x[j] = n0;
                x[j + 1] = n1;
            }
            // |a_m^T x| ≤ A'_max / ω_max.
            for (a, inc) in self.wrap.iter().zip(wraps.chunks_exact_mut(n)) {
                for ((wi, xi), ii) in w.iter_mut().zip(x.iter()).zip(inc.iter()) {
                    *wi = xi + ii;
                }
                let aw = dot(a, w);
                let excess = aw.abs() - self.wrap_bound;
                let k = if excess > 0.0 {
                    excess * aw.signum() / dot(a, a)
                } else {
                    0.0
                };
                for (((xi, ii), wi), ai) in x.iter_mut().zip(inc.iter_mut()).zip(w.iter()).zip(a) {
                    let projected = wi - k * ai;
                    *ii = wi - projected;
                    moved = moved.max((projected - *xi).abs());
                    *xi = projected;
                }
            }
            if moved <= 1e-14 && self.contains(x, 1e-12) {
                return Ok(());
            }
        }
        Err(DesignError::Infeasible {
            key: "design.limits".into(),
            reason: format!(
                "the projection onto the limits did not converge in {MAX_SWEEPS} sweeps \
                 (no design meets every limit at once?)"
            ),
        })
    }
}

/// The buffers of [`FeasibleSet::project_into`], reused from one projection to the next
/// (the optimiser projects two or three times per iteration).
#[derive(Clone, Debug, Default)]
pub struct ProjectionWorkspace {
    incr: Vec<f64>,
    w: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> DesignLimits {
        DesignLimits {
            max_rate: 1.0,
            max_acceleration: 0.05,
            max_azimuth: Some(4.0),
            ends_at_rest: true,
        }
    }

    /// The projection lands in the set, is idempotent, and no point of the set found by
    /// random search is closer (the defining property of the Euclidean projection).
    #[test]
    fn projection_is_feasible_and_nearest() {
        let grid = KnotGrid::new(12, 110.0).unwrap();
        let lim = limits();
        let set = FeasibleSet::new(&grid, &lim).unwrap();
        let p0: Vec<f64> = (0..12).map(|j| 1.5 * ((j as f64) * 1.3).cos()).collect();
        let x = set.project(&p0).unwrap();
        let q: Vec<f64> = x.iter().map(|v| v * lim.max_rate).collect();
        assert!(
            lim.violations(&grid, &q).is_empty(),
            "{:?}",
            lim.violations(&grid, &q)
        );
        let again = set.project(&x).unwrap();
        for (a, b) in x.iter().zip(&again) {
            assert!((a - b).abs() < 1e-10);
        }
        let dist = |y: &[f64]| -> f64 { y.iter().zip(&p0).map(|(a, b)| (a - b).powi(2)).sum() };
        let best = dist(&x);
        // Points of the set near x: x + small steps, projected.
        for k in 0..50 {
            let y: Vec<f64> = x
                .iter()
                .enumerate()
                .map(|(j, v)| v + 0.01 * ((k * 7 + j * 3) as f64).sin())
                .collect();
            let y = set.project(&y).unwrap();
            assert!(dist(&y) >= best - 1e-9, "{} < {best}", dist(&y));
        }
    }

    /// One workspace reused across projections of different points gives the projections
    /// of fresh ones, bit for bit (no state leaks from one projection into the next).
    #[test]
    fn a_reused_workspace_projects_as_a_fresh_one() {
        let grid = KnotGrid::new(12, 110.0).unwrap();
        let set = FeasibleSet::new(&grid, &limits()).unwrap();
        let mut ws = ProjectionWorkspace::default();
        let mut x = Vec::new();
        for k in 0..6 {
            let p: Vec<f64> = (0..12)
                .map(|j| 1.5 * ((j as f64) * 0.7 + f64::from(k)).sin())
                .collect();
            set.project_into(&p, &mut x, &mut ws).unwrap();
            assert_eq!(x, set.project(&p).unwrap(), "point {k}");
        }
    }

    #[test]
    fn violations_name_the_limit() {
        let grid = KnotGrid::new(8, 70.0).unwrap();
        let lim = limits();
        let q = [0.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.5];
        let names: Vec<_> = lim.violations(&grid, &q).iter().map(|v| v.limit).collect();
        assert_eq!(
            names,
            [
                "max_rate",
                "max_acceleration",
                "max_azimuth",
                "ends_at_rest"
            ]
        );
    }
}
