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
//! so a point of the set satisfies the cable-wrap limit *everywhere*. A cable wrap within
//! that margin ($A_{\max} \le \alpha_{\max}\Delta^2/32$) still admits designs (ω ≡ 0): the
//! slabs then hold the acceleration to $\alpha' = 16A_{\max}/\Delta^2 < \alpha_{\max}$, whose
//! margin is half the wrap ([`DesignLimits::design_acceleration`]): a subset of the designs
//! the limits allow, so every design of it meets them, and the caller says so.
//!
//! # The projection
//! The set is a polytope, an intersection of slabs $|c_r^Tp| \le b_r$ all symmetric about
//! p = 0, so **it is never empty**: ω ≡ 0 meets every limit (p_{N−1} = 0 included). The
//! Euclidean projection $\min_x \tfrac12\lVert x - p\rVert^2$ over it is a strictly convex QP,
//! solved exactly by the primal active-set method (Nocedal and Wright 2006, algorithm 16.3)
//! from a feasible start (the optimiser's current iterate, or 0): every iterate stays in the
//! set, the objective decreases strictly at every step that moves, and the method ends, in
//! finitely many steps, at the point that satisfies the KKT conditions, which for a strictly
//! convex QP is the projection itself. Unlike alternating projections (Dykstra's algorithm,
//! whose rate degrades without bound as the nearly parallel cable-wrap slabs meet at small
//! angles), the number of steps does not depend on the angles between the slabs. A cap of
//! 20 (rows + N) + 100 steps guards against cycling on a degenerate vertex.
//!
//! The solve's point meets every slab to round-off; the excess left is removed by shrinking
//! the point towards 0 by the largest θ ≤ 1 that meets every slab exactly (0 is in every
//! slab, so θ p is in the set). The result is therefore **always a point of the set**. It is
//! the projection when the method ended at its KKT point with an excess of at most
//! [`PROJECTION_TOLERANCE`]; when it did not (the cap reached: on very thin sets, a cable
//! wrap within a hair of the grid's margin, where many nearly parallel wrap slabs meet), the
//! point is the last iterate shrunk onto the set and [`ProjectionReport::exact`] says so;
//! the optimiser counts such projections ([`crate::SpgOutcome::inexact_projections`]), and
//! its convergence claim holds only without them.
//!
//! Nothing is clipped silently: [`DesignLimits::violations`] checks a design exactly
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
    /// Non-positive or non-finite limits.
    pub fn validate(&self) -> Result<(), DesignError> {
        use alignlab_model::units::{DEG, DEG_PER_S};
        // Named and valued as the analysis file writes them.
        let positive = |key: &str, v: f64, unit: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(DesignError::InvalidValue {
                    key: key.into(),
                    expected: "a finite value > 0".into(),
                    found: v / unit,
                })
            }
        };
        positive("sweep.constraints.max_rate_deg_s", self.max_rate, DEG_PER_S)?;
        positive(
            "sweep.constraints.max_acceleration_deg_s2",
            self.max_acceleration,
            DEG,
        )?;
        if let Some(a) = self.max_azimuth {
            positive("design.max_azimuth_deg", a, DEG)?;
        }
        Ok(())
    }

    /// The margin α_max Δ²/32 the cable-wrap slabs keep from the limit on the grid, rad
    /// (with the user's acceleration limit).
    #[must_use]
    pub fn margin(&self, grid: &KnotGrid) -> f64 {
        self.max_acceleration * grid.spacing().powi(2) / 32.0
    }

    /// The acceleration limit the feasible set holds the design to, rad/s²: α_max, or, if
    /// the cable wrap is within the grid's margin ([`DesignLimits::margin`] ≥ A_max),
    /// α' = 16 A_max/Δ², whose margin is half the wrap (module docs).
    #[must_use]
    pub fn design_acceleration(&self, grid: &KnotGrid) -> f64 {
        match self.max_azimuth {
            Some(a) if self.margin(grid) >= a => 16.0 * a / grid.spacing().powi(2),
            _ => self.max_acceleration,
        }
    }

    /// A'_max of (D5): the wrap less the margin of the design's acceleration (> 0).
    fn slab_azimuth(&self, grid: &KnotGrid) -> Option<f64> {
        let margin = self.design_acceleration(grid) * grid.spacing().powi(2) / 32.0;
        self.max_azimuth.map(|a| a - margin)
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

/// The slabs of (D5) in the scaled knots, ready to project onto. Every row r is a slab
/// $|c_r^T p| \le b_r$ symmetric about p = 0: the box rows $e_j$ (bound 1; the last one
/// bound 0, an equality, when the design ends at rest), the rate-difference rows
/// $(e_{j+1} - e_j)/\sqrt2$ (bound $\delta/\sqrt2$) and the cable-wrap rows $a_m/\lVert a_m\rVert$.
#[derive(Clone, Debug)]
pub struct FeasibleSet {
    n: usize,
    ends_at_rest: bool,
    /// δ of the rate-difference slabs.
    delta: f64,
    /// Rows a_m/‖a_m‖ of the cable-wrap slabs, each up to its last non-zero (the rest of
    /// the row is zero).
    wrap: Vec<Vec<f64>>,
    /// Their bounds A'_max/(ω_max ‖a_m‖).
    wrap_bound: Vec<f64>,
}

/// The largest excess over a limit (scaled units) the active-set solve may leave to the
/// final shrink (round-off); a larger one is an error, never clamped.
pub const PROJECTION_TOLERANCE: f64 = 1e-9;

/// How one projection went.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ProjectionReport {
    /// Active-set iterations (one working-set change or one step each).
    pub iterations: usize,
    /// The largest excess $|c_r^T p| - b_r$ of the solve's point before the shrink
    /// (scaled units, 0 if none).
    pub excess: f64,
    /// The factor θ ≤ 1 the point was shrunk by onto the limits (1: untouched).
    pub shrink: f64,
    /// Whether the point is the projection (the KKT conditions met within round-off). If
    /// not — the active-set method cycled on a degenerate vertex of a very thin set, or
    /// left an excess above [`PROJECTION_TOLERANCE`] — the point returned is its last
    /// iterate shrunk onto the limits: still a point of the set, closer to p than the start
    /// only in general, and the optimiser counts it.
    pub exact: bool,
}

impl FeasibleSet {
    /// The feasible set of `limits` on `grid` (the limits validated).
    ///
    /// # Errors
    /// As [`DesignLimits::validate`].
    pub fn new(grid: &KnotGrid, limits: &DesignLimits) -> Result<Self, DesignError> {
        limits.validate()?;
        let n = grid.knots;
        let d = grid.spacing();
        let mut wrap = Vec::new();
        let mut wrap_bound = Vec::new();
        if let Some(amax) = limits.slab_azimuth(grid) {
            let bound = amax / limits.max_rate;
            // A(t_i) = Σ trapezoids; A(t_i + Δ/2) = A(t_i) + Δ(3 q_i + q_{i+1})/8.
            let mut knot = vec![0.0; n];
            let mut push = |row: &[f64]| {
                let norm = dot(row, row).sqrt();
                // Stored without the row's trailing zeros (A(t) depends on the knots up to
                // t only): the products with it skip terms that are exact zeros.
                let len = nonzero_span(row).1;
                wrap.push(row[..len].iter().map(|v| v / norm).collect());
                wrap_bound.push(bound / norm);
            };
            for i in 0..n - 1 {
                let mut mid = knot.clone();
                mid[i] += 3.0 * d / 8.0;
                mid[i + 1] += d / 8.0;
                push(&mid);
                knot[i] += 0.5 * d;
                knot[i + 1] += 0.5 * d;
                push(&knot);
            }
        }
        Ok(Self {
            n,
            ends_at_rest: limits.ends_at_rest,
            delta: limits.design_acceleration(grid) * d / limits.max_rate,
            wrap,
            wrap_bound,
        })
    }

    /// Number of knots.
    #[must_use]
    pub fn knots(&self) -> usize {
        self.n
    }

    /// Number of slabs (rows).
    fn rows(&self) -> usize {
        2 * self.n - 1 + self.wrap.len()
    }

    /// Whether row r is the equality p_{N−1} = 0.
    fn is_equality(&self, r: usize) -> bool {
        self.ends_at_rest && r == self.n - 1
    }

    /// $c_r^T v$.
    fn row_dot(&self, r: usize, v: &[f64]) -> f64 {
        let n = self.n;
        if r < n {
            v[r]
        } else if r < 2 * n - 1 {
            let j = r - n;
            (v[j + 1] - v[j]) * std::f64::consts::FRAC_1_SQRT_2
        } else {
            // The row's stored part (+ 0.0: a zero sum signed as the full row's).
            dot(&self.wrap[r - (2 * n - 1)], v) + 0.0
        }
    }

    /// $b_r$.
    fn bound(&self, r: usize) -> f64 {
        let n = self.n;
        if r < n {
            if self.is_equality(r) { 0.0 } else { 1.0 }
        } else if r < 2 * n - 1 {
            self.delta * std::f64::consts::FRAC_1_SQRT_2
        } else {
            self.wrap_bound[r - (2 * n - 1)]
        }
    }

    /// `out` = sign · c_r (dense).
    fn row_into(&self, r: usize, sign: f64, out: &mut [f64]) {
        let n = self.n;
        out.fill(0.0);
        if r < n {
            out[r] = sign;
        } else if r < 2 * n - 1 {
            let j = r - n;
            out[j] = -sign * std::f64::consts::FRAC_1_SQRT_2;
            out[j + 1] = sign * std::f64::consts::FRAC_1_SQRT_2;
        } else {
            let a = &self.wrap[r - (2 * n - 1)];
            for (o, a) in out.iter_mut().zip(a) {
                *o = sign * a;
            }
            // The zeros past the stored part, signed as the product with them.
            for o in &mut out[a.len()..] {
                *o = sign * 0.0;
            }
        }
    }

    /// The largest excess $|c_r^T p| - b_r$ over every slab (≤ 0 inside the set).
    #[must_use]
    pub fn excess(&self, p: &[f64]) -> f64 {
        (0..self.rows()).fold(f64::NEG_INFINITY, |m, r| {
            m.max(self.row_dot(r, p).abs() - self.bound(r))
        })
    }

    /// The Euclidean projection of the scaled knots `p` onto the set (the exact solution
    /// of the QP, module docs), started from the feasible point 0.
    ///
    /// # Errors
    /// None in practice (the signature is shared with the optimiser's calls); the point is
    /// always in the set (module docs).
    pub fn project(&self, p: &[f64]) -> Result<Vec<f64>, DesignError> {
        let mut x = Vec::new();
        self.project_into(p, None, &mut x, &mut ProjectionWorkspace::default())?;
        Ok(x)
    }

    /// [`FeasibleSet::project`] into `x` with the buffers of `ws`, started from `start` if
    /// it is a point of the set (a warm start: the optimiser's current iterate, whose
    /// active limits are near those of the projection), else from 0.
    ///
    /// The primal active-set method for $\min \tfrac12\lVert x - p\rVert^2$ subject to the
    /// slabs (Nocedal and Wright 2006, algorithm 16.3), with the working set's Gram matrix
    /// $C_WC_W^T$ kept as a Cholesky factor (a row appended in O(|W|n); rebuilt when one
    /// leaves). Iteration: the equality-constrained minimiser $x^* = p - C_W^T\mu$ with
    /// $C_WC_W^T\mu = C_Wp - b_W$; if $x^* = x$ and every inequality's μ ≥ 0 the point is the
    /// projection (KKT), else the most negative μ leaves the working set; if $x^* \ne x$, the
    /// longest feasible step towards $x^*$ is taken and the slab that stops it joins.
    ///
    /// # Errors
    /// As [`FeasibleSet::project`].
    pub fn project_into(
        &self,
        p: &[f64],
        start: Option<&[f64]>,
        x: &mut Vec<f64>,
        ws: &mut ProjectionWorkspace,
    ) -> Result<ProjectionReport, DesignError> {
        let n = self.n;
        let rows = self.rows();
        x.clear();
        match start {
            Some(s) if s.len() == n && self.excess(s) <= PROJECTION_TOLERANCE => {
                x.extend_from_slice(s);
                if self.ends_at_rest {
                    x[n - 1] = 0.0;
                }
            }
            _ => x.resize(n, 0.0),
        }
        ws.reset(n, rows);
        // The equality, then the slabs active at the start.
        if self.ends_at_rest {
            ws.add(self, n - 1, 1.0);
        }
        for r in 0..rows {
            if self.is_equality(r) {
                continue;
            }
            let v = self.row_dot(r, x);
            if v.abs() >= self.bound(r) - 1e-12 {
                ws.add(self, r, v.signum());
            }
        }
        let cap = 20 * (rows + n) + 100;
        // A step below round-off of the point's scale is no step.
        let still = 1e-14 * p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        let mut iterations = 0;
        let mut exact = true;
        loop {
            iterations += 1;
            if iterations > cap {
                exact = false;
                break;
            }
            ws.solve(p);
            let mut step = 0.0f64;
            for ((si, t), xi) in ws.s.iter_mut().zip(&ws.target).zip(x.iter()) {
                *si = t - xi;
                step = step.max(si.abs());
            }
            if step <= still {
                // KKT: leave if every inequality multiplier is ≥ 0, else drop the most
                // negative one.
                let worst = ws
                    .active
                    .iter()
                    .zip(&ws.mu)
                    .enumerate()
                    .filter(|(_, ((r, _), _))| !self.is_equality(*r))
                    .min_by(|a, b| a.1.1.total_cmp(b.1.1))
                    .map(|(k, (_, m))| (k, *m));
                match worst {
                    Some((k, m)) if m < -1e-12 => {
                        ws.remove(self, k);
                        // A row set aside as dependent on the old working set may not be
                        // on the new one.
                        ws.ignored.fill(false);
                    }
                    _ => break,
                }
                continue;
            }
            let s_norm = dot(&ws.s, &ws.s).sqrt();
            let mut alpha = 1.0;
            let mut block = None;
            for r in 0..rows {
                if ws.member[r] || ws.ignored[r] {
                    continue;
                }
                let cs = self.row_dot(r, &ws.s);
                if cs.abs() <= 1e-12 * s_norm {
                    continue;
                }
                let side = cs.signum();
                let slack = (self.bound(r) - side * self.row_dot(r, x)).max(0.0);
                let a = slack / cs.abs();
                if a < alpha {
                    alpha = a;
                    block = Some((r, side));
                }
            }
            for (xi, si) in x.iter_mut().zip(&ws.s) {
                *xi += alpha * si;
            }
            // A blocking row numerically dependent on the working set (the step barely
            // moves along it) is left out of this solve; any excess it leaves is measured
            // below.
            if let Some((r, side)) = block
                && !ws.add(self, r, side)
            {
                ws.ignored[r] = true;
            }
        }
        if self.ends_at_rest {
            x[n - 1] = 0.0;
        }
        // Round-off: the point may exceed a slab by a few ulps. It is shrunk towards 0 (a
        // point of every slab, all symmetric about 0) by the largest θ ≤ 1 that meets every
        // slab exactly; an excess beyond PROJECTION_TOLERANCE marks the point inexact.
        let excess = self.excess(x).max(0.0);
        if excess > PROJECTION_TOLERANCE {
            exact = false;
        }
        let shrink = self.shrink_onto(x);
        Ok(ProjectionReport {
            iterations,
            excess,
            shrink,
            exact,
        })
    }
}

impl FeasibleSet {
    /// Shrink `x` towards 0 by the largest θ ≤ 1 that meets every slab exactly (0 meets
    /// them all, so θ exists); returns θ (1: `x` was in the set). The optimiser applies it
    /// to its steps, convex combinations of points of the set that round-off may push a few
    /// ulps out.
    pub fn shrink_onto(&self, x: &mut Vec<f64>) -> f64 {
        if self.excess(x) <= 0.0 {
            return 1.0;
        }
        let mut theta = 1.0f64;
        for r in 0..self.rows() {
            let v = self.row_dot(r, x).abs();
            if v > self.bound(r) {
                theta = theta.min(self.bound(r) / v);
            }
        }
        // θ from the ratios leaves at most an ulp or two: shrink by 2ᵏ ulps more until
        // every slab holds (0 holds them all, so this ends).
        let mut y: Vec<f64> = x.iter().map(|v| v * theta).collect();
        let mut ulps = 2.0;
        while self.excess(&y) > 0.0 {
            theta *= 1.0 - ulps * f64::EPSILON;
            ulps *= 2.0;
            y = x.iter().map(|v| v * theta).collect();
        }
        *x = y;
        theta
    }
}

/// The buffers of [`FeasibleSet::project_into`], reused from one projection to the next
/// (the optimiser projects two or three times per iteration).
#[derive(Clone, Debug, Default)]
pub struct ProjectionWorkspace {
    n: usize,
    /// The working set: (row, sign) with sign · c_r^T x ≤ b_r active.
    active: Vec<(usize, f64)>,
    /// Its signed dense rows, |W| × n.
    dense: Vec<f64>,
    /// The range `lo..hi` outside which each of those rows is zero (a box row has one
    /// non-zero, a difference row two, a cable-wrap row a prefix): the products with it
    /// skip the zeros, whose terms change no sum.
    span: Vec<(usize, usize)>,
    /// Its bounds b_r.
    bounds: Vec<f64>,
    /// Lower-triangular Cholesky factor of C_W C_W^T, row k holding k + 1 entries, packed.
    chol: Vec<f64>,
    member: Vec<bool>,
    ignored: Vec<bool>,
    mu: Vec<f64>,
    target: Vec<f64>,
    s: Vec<f64>,
    row: Vec<f64>,
    tmp: Vec<f64>,
}

impl ProjectionWorkspace {
    fn reset(&mut self, n: usize, rows: usize) {
        self.n = n;
        self.active.clear();
        self.dense.clear();
        self.span.clear();
        self.bounds.clear();
        self.chol.clear();
        self.member.clear();
        self.member.resize(rows, false);
        self.ignored.clear();
        self.ignored.resize(rows, false);
        self.s.clear();
        self.s.resize(n, 0.0);
        self.target.clear();
        self.target.resize(n, 0.0);
        self.row.clear();
        self.row.resize(n, 0.0);
    }

    /// Append row r with `sign` to the working set and the factor; false (and nothing
    /// changed) if it is numerically dependent on the rows already there.
    fn add(&mut self, set: &FeasibleSet, r: usize, sign: f64) -> bool {
        let n = self.n;
        let k = self.active.len();
        let mut row = std::mem::take(&mut self.row);
        set.row_into(r, sign, &mut row);
        let span = nonzero_span(&row);
        // l = L⁻¹ C_W c by forward substitution.
        self.tmp.clear();
        let mut off = 0;
        for i in 0..k {
            let ci = &self.dense[i * n..(i + 1) * n];
            let mut v = span_dot(ci, &row, self.span[i], span);
            for j in 0..i {
                v -= self.chol[off + j] * self.tmp[j];
            }
            v /= self.chol[off + i];
            self.tmp.push(v);
            off += i + 1;
        }
        let cc = dot(&row, &row);
        let d2 = cc - dot(&self.tmp, &self.tmp);
        let ok = d2 > 1e-12 * cc;
        if ok {
            self.chol.extend_from_slice(&self.tmp);
            self.chol.push(d2.sqrt());
            self.dense.extend_from_slice(&row);
            self.span.push(span);
            self.bounds.push(set.bound(r));
            self.active.push((r, sign));
            self.member[r] = true;
        }
        self.row = row;
        ok
    }

    /// Remove the k-th member of the working set (the factor rebuilt from its k-th row:
    /// row i of the factor depends only on the members before it, so rows 0..k are those a
    /// rebuild from scratch would give, bit for bit).
    fn remove(&mut self, set: &FeasibleSet, k: usize) {
        let n = self.n;
        let mut rest = self.active.split_off(k);
        let (r, _) = rest.remove(0);
        self.member[r] = false;
        for (rr, _) in &rest {
            self.member[*rr] = false;
        }
        self.dense.truncate(k * n);
        self.span.truncate(k);
        self.bounds.truncate(k);
        self.chol.truncate(k * (k + 1) / 2);
        for (rr, sign) in rest {
            // Independent before, independent now (a subset).
            let _ = self.add(set, rr, sign);
        }
    }

    /// μ of the working set and x* = p − C_Wᵀμ into `target`.
    fn solve(&mut self, p: &[f64]) {
        let n = self.n;
        let k = self.active.len();
        // y = L⁻¹ (C_W p − b_W), then μ = L⁻ᵀ y.
        self.mu.clear();
        let mut off = 0;
        for i in 0..k {
            let ci = &self.dense[i * n..(i + 1) * n];
            let mut v = dot(ci, p) - self.bounds[i];
            for j in 0..i {
                v -= self.chol[off + j] * self.mu[j];
            }
            v /= self.chol[off + i];
            self.mu.push(v);
            off += i + 1;
        }
        // Back substitution with Lᵀ (row i of L starts at i(i+1)/2).
        for i in (0..k).rev() {
            let mut v = self.mu[i];
            for j in i + 1..k {
                v -= self.chol[j * (j + 1) / 2 + i] * self.mu[j];
            }
            self.mu[i] = v / self.chol[i * (i + 1) / 2 + i];
        }
        self.target.copy_from_slice(p);
        for i in 0..k {
            let ci = &self.dense[i * n..(i + 1) * n];
            let m = self.mu[i];
            for (t, c) in self.target.iter_mut().zip(ci) {
                *t -= m * c;
            }
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The range `lo..hi` outside which `row` is zero (`0..0` if it is zero).
fn nonzero_span(row: &[f64]) -> (usize, usize) {
    match row.iter().position(|v| *v != 0.0) {
        Some(lo) => (
            lo,
            row.iter().rposition(|v| *v != 0.0).map_or(lo, |h| h + 1),
        ),
        None => (0, 0),
    }
}

/// `dot(a, b)` over the overlap of their non-zero ranges: the same sum, the same value
/// (the terms left out are exact zeros, which change no partial sum; + 0.0 gives an empty
/// or zero sum the sign the full sum's leading +0 terms give it).
fn span_dot(a: &[f64], b: &[f64], sa: (usize, usize), sb: (usize, usize)) -> f64 {
    let (lo, hi) = (sa.0.max(sb.0), sa.1.min(sb.1));
    if lo >= hi {
        return 0.0;
    }
    dot(&a[lo..hi], &b[lo..hi]) + 0.0
}

#[cfg(test)]
pub(crate) mod tests {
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
            set.project_into(&p, None, &mut x, &mut ws).unwrap();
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
    /// The limit sets of [`limit_sets`] that are not random: the cases.
    pub(crate) const FIXED_CASES: usize = 52;

    /// Shrink `z` towards 0 onto every slab (0 is in each): a point of the set built
    /// without the projection.
    pub(crate) fn shrunk_into(set: &FeasibleSet, z: &[f64]) -> Vec<f64> {
        let mut theta = 1.0f64;
        for r in 0..set.rows() {
            let v = set.row_dot(r, z).abs();
            if v > set.bound(r) {
                theta = theta.min(set.bound(r) / v);
            }
        }
        let mut y: Vec<f64> = z.iter().map(|v| v * theta * (1.0 - 1e-12)).collect();
        if set.ends_at_rest {
            let n = y.len();
            y[n - 1] = 0.0;
            // Re-shrink: zeroing the last knot moves its difference and wrap rows.
            let e = set.excess(&y);
            if e > 0.0 {
                return shrunk_into(set, &y);
            }
        }
        y
    }

    /// The limit sets of the sweep: the cases that defeated alternating projections first
    /// (rate 1.5 °/s, T = 360 s, N = 32, accelerations 0.01-0.1 °/s², cable wraps of 180°
    /// and 360°, N = 124-128, T = 10 s, a rate of 1e6 °/s, 0.8 °/s with 0.03-0.08 °/s²
    /// over 600 s), then random ones (log-uniform rate, acceleration, T; N in 8-128; no
    /// wrap, or a wrap from just above the grid's margin to 1000 revolutions; at rest or
    /// not), with the at-rest corners: too little acceleration to reach the rate limit and
    /// come back (δ(N − 1) < 2), a wrap a hair above the margin, and one within it.
    pub(crate) fn limit_sets() -> Vec<(KnotGrid, DesignLimits)> {
        use rand::{Rng, SeedableRng};
        let deg = std::f64::consts::PI / 180.0;
        let mut out = Vec::new();
        let case = |n: usize, t: f64, rate: f64, acc: f64, wrap: Option<f64>, rest: bool| {
            (
                KnotGrid::new(n, t).unwrap(),
                DesignLimits {
                    max_rate: rate * deg,
                    max_acceleration: acc * deg,
                    max_azimuth: wrap.map(|w| w * deg),
                    ends_at_rest: rest,
                },
            )
        };
        for acc in [0.01, 0.02, 0.03, 0.05, 0.08, 0.1, 0.2, 1.0] {
            for (wrap, rest) in [(None, false), (Some(180.0), false), (Some(360.0), true)] {
                out.push(case(32, 360.0, 1.5, acc, wrap, rest));
            }
            out.push(case(32, 600.0, 0.8, acc, None, false));
            out.push(case(32, 600.0, 0.8, acc, Some(360.0), true));
        }
        for n in 124..=128 {
            out.push(case(n, 360.0, 1.5, 1.0, None, false));
            out.push(case(n, 360.0, 1.5, 0.1, Some(360.0), true));
        }
        out.push(case(32, 10.0, 1.5, 1.0, None, true));
        out.push(case(32, 360.0, 1e6, 1.0, Some(720.0), false));
        assert_eq!(out.len(), FIXED_CASES);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let log = |rng: &mut rand_chacha::ChaCha8Rng, lo: f64, hi: f64| {
            (rng.random_range(lo.ln()..hi.ln())).exp()
        };
        while out.len() < 260 {
            let n = rng.random_range(8..=128usize);
            let t = log(&mut rng, 10.0, 3000.0);
            let rate = log(&mut rng, 1e-3, 1e6);
            let rest = rng.random_bool(0.5);
            let grid = KnotGrid::new(n, t).unwrap();
            let d = grid.spacing();
            // Sometimes the at-rest corner: δ(N − 1) below 2 (δ = α Δ / ω_max).
            let acc = if rng.random_bool(0.2) {
                rate * rng.random_range(0.05..2.0) / (d * (n - 1) as f64)
            } else {
                log(&mut rng, 1e-3, 10.0)
            };
            let margin = acc * deg * d * d / 32.0 / deg;
            let wrap = match rng.random_range(0..5) {
                0 => None,
                1 => Some(margin * (1.0 + log(&mut rng, 1e-6, 1e-2))),
                // Within the margin: the acceleration is held to α' (module docs).
                2 => Some(margin * log(&mut rng, 1e-4, 1.0)),
                _ => Some(log(&mut rng, margin * 1.01, margin.max(1.0) * 3.6e5)),
            };
            out.push(case(n, t, rate, acc, wrap, rest));
        }
        out
    }

    /// Every limit set: the projection's point is in the set and meets the limits of
    /// [`DesignLimits::violations`], always. Where it is exact (every fixed case; all but
    /// the thinnest random cable wraps, at most a tenth of the points, listed on stderr) it
    /// met every slab after at most a round-off shrink (excess before it ≤ 1e-10 of the
    /// point's scale), is idempotent, and satisfies the variational
    /// inequality that characterises the Euclidean projection onto a convex set,
    /// (p − x)ᵀ(y − x) ≤ 0 for every y of the set (here: 0, points built by shrinking, and
    /// the other projections).
    #[test]
    fn the_projection_meets_every_feasible_limit_set() {
        use rand::{Rng, SeedableRng};
        let sets = limit_sets();
        assert!(sets.len() >= 200);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut worst_excess = 0.0f64;
        let mut most_iterations = 0;
        let mut inexact = Vec::new();
        'set: for (k, (grid, lim)) in sets.iter().enumerate() {
            let set = FeasibleSet::new(grid, lim).unwrap_or_else(|e| panic!("set {k}: {e}"));
            let n = grid.knots;
            let mut ws = ProjectionWorkspace::default();
            let points: Vec<Vec<f64>> = (0..4)
                .map(|i| {
                    let scale = [0.5, 2.0, 30.0, 1e3][i];
                    (0..n)
                        .map(|_| scale * rng.random_range(-1.0..1.0))
                        .collect()
                })
                .collect();
            let mut projected = Vec::new();
            for (i, p) in points.iter().enumerate() {
                let mut x = Vec::new();
                let warm = projected.last().map(Vec::as_slice);
                let rep = set
                    .project_into(p, warm, &mut x, &mut ws)
                    .unwrap_or_else(|e| panic!("set {k} ({grid:?}, {lim:?}) point {i}: {e}"));
                // Whatever the solve did, the point is in the set.
                assert!(set.excess(&x) <= 0.0, "set {k} point {i}: not in the set");
                let q: Vec<f64> = x.iter().map(|v| v * lim.max_rate).collect();
                let v = lim.violations(grid, &q);
                assert!(v.is_empty(), "set {k} point {i}: {v:?}");
                if !rep.exact {
                    assert!(k >= FIXED_CASES, "set {k} point {i}: not exact");
                    inexact.push((k, i));
                    continue 'set;
                }
                worst_excess = worst_excess.max(rep.excess);
                most_iterations = most_iterations.max(rep.iterations);
                let scale = p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                assert!(
                    rep.excess <= 1e-10 * scale,
                    "set {k} point {i}: excess {}",
                    rep.excess
                );
                // Cold and warm starts agree.
                let cold = set.project(p).unwrap();
                let gap = cold
                    .iter()
                    .zip(&x)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    gap <= 1e-6 * scale,
                    "set {k} point {i}: warm and cold differ by {gap}"
                );
                let again = set.project(&x).unwrap();
                let gap = again
                    .iter()
                    .zip(&x)
                    .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
                assert!(
                    gap <= 1e-6 * scale,
                    "set {k} point {i}: not idempotent ({gap})"
                );
                projected.push(x);
            }
            let mut others: Vec<Vec<f64>> = vec![vec![0.0; n]];
            others.extend(points.iter().map(|z| shrunk_into(&set, z)));
            others.extend(projected.iter().cloned());
            for y in &others {
                assert!(set.excess(y) <= 0.0, "set {k}: a test point is outside");
            }
            for (i, (p, x)) in points.iter().zip(&projected).enumerate() {
                let scale = p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
                for y in &others {
                    let vi: f64 = p
                        .iter()
                        .zip(x)
                        .zip(y)
                        .map(|((pi, xi), yi)| (pi - xi) * (yi - xi))
                        .sum();
                    assert!(
                        vi <= 1e-5 * scale,
                        "set {k} point {i}: (p − x)ᵀ(y − x) = {vi}"
                    );
                }
            }
        }
        eprintln!(
            "{} limit sets: worst excess before the shrink {worst_excess:e}, most iterations \
             {most_iterations}; inexact (set, point): {inexact:?}",
            sets.len()
        );
        // The random thin wraps aside, every projection is exact.
        assert!(
            inexact.len() * 10 <= sets.len(),
            "{} inexact",
            inexact.len()
        );
    }
}
