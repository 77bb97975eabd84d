//! Whether a linear functional of the initial state can be estimated from a run: the null
//! space of the time-varying system's stacked output sensitivity, and a functional's
//! component along it.
//!
//! The stacked sensitivity over the samples of a run,
//!
//! $$ \mathcal S = \begin{bmatrix}\Sigma_1\\ \vdots\\ \Sigma_N\end{bmatrix}, \qquad
//!    \Sigma_k = \partial y(t_k)/\partial X(0), \quad (E1) $$
//!
//! has the null space of the prior-free Fisher information $\mathcal S^T\mathcal S$ (white
//! noise only weights the rows). Its columns carry the states' units, so the decision is taken
//! on the equilibrated $\hat{\mathcal S} = \mathcal SD^{-1}$, $d_j = \lVert\mathcal Se_j\rVert$
//! (a zero column keeps $d_j = 1$): its rank and null space do not depend on the units. The
//! singular values come from the SVD of the triangle R of a Householder QR of
//! $\hat{\mathcal S}$ (never from the information itself, whose squaring would lose every
//! singular value below $\sqrt\varepsilon\,\hat\sigma_1$); the rank counts
//! $\hat\sigma_i > \tau$ with τ the observability crate's [`TolerancePolicy`] (default
//! $\hat\sigma_1\max(\text{rows}, \text{cols})\,\varepsilon$).
//!
//! A functional $c_0^TX(0)$ is estimable iff $c_0 \perp \ker\mathcal S$. In the equilibrated
//! coordinates $z = DX$ it reads $\hat c^Tz$, $\hat c = D^{-1}c_0$, and its relative null
//! component is
//!
//! $$ \nu(c_0) = \lVert\hat N^T\hat c\rVert / \lVert\hat c\rVert \quad (E2) $$
//!
//! ($\hat N$ the orthonormal null vectors); it is estimable when ν is at the round-off of the
//! null space, $\nu \le \max(10^{-8}, 10^4\varepsilon\,\hat\sigma_1/\hat\sigma_r)$ (an
//! invariant subspace is perturbed by $\varepsilon\hat\sigma_1$ over the gap $\hat\sigma_r$).
//! For a target at the end of the run, $c^TX(T)$, pass $c_0 = \Psi(T)^Tc$. A functional that
//! is not estimable is reported with the vector of the sparse null basis (the observability
//! crate's row echelon basis, taken in z and carried back to the states with its pivot's
//! coefficient kept at 1) that it overlaps most: the unobservable direction to name.
//!
//! This is the same test, with the same arithmetic, as the observability crate's analysis of
//! the time-varying system; it lives here so that sweeps and designs can make it on their own
//! sensitivities.

use crate::SweepError;
use alignlab_model::State;
use alignlab_observability::sparse::{NEGLIGIBLE, row_echelon_basis};
use alignlab_observability::{Component, SparseDirection, TolerancePolicy};
use nalgebra::DMatrix;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// Whether a linear functional of X(0) is estimable from a run ((E2)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Estimability {
    /// Whether the functional has no component along the null space (to round-off).
    pub estimable: bool,
    /// Its relative component along the null space in the equilibrated coordinates (E2).
    pub null_component: f64,
    /// When not estimable: the vector of the sparse null basis it overlaps most.
    pub direction: Option<SparseDirection>,
}

/// The null space of the stacked output sensitivity of one run ((E1)).
#[derive(Clone, Debug, PartialEq)]
pub struct SensitivityNullSpace {
    /// The states, in column order.
    pub states: Vec<String>,
    /// Column norms $d_j$ of the stacked sensitivity.
    pub column_scale: Vec<f64>,
    /// Numerical rank.
    pub rank: usize,
    /// Singular values of $\hat{\mathcal S}$, descending.
    pub singular_values: Vec<f64>,
    /// Orthonormal null vectors in the equilibrated coordinates z.
    pub null_space: Vec<Vec<f64>>,
    /// The sparse basis of the null space in the states (pivot coefficient 1).
    pub unobservable_basis: Vec<SparseDirection>,
    /// The largest relative null component (E2) still counted as estimable.
    pub estimability_tolerance: f64,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

impl SensitivityNullSpace {
    /// From the output sensitivities $\Sigma_k$ (each $N_Y \times n$, columns in the order of
    /// `states`).
    ///
    /// # Errors
    /// No samples or states, a sample with the wrong number of columns or a non-finite
    /// entry, an SVD that does not converge.
    pub fn from_sensitivities(
        states: &[State],
        s: &[DMatrix<f64>],
        policy: TolerancePolicy,
    ) -> Result<Self, SweepError> {
        let n = states.len();
        let rows: usize = s.iter().map(DMatrix::nrows).sum();
        if n == 0 || rows < n {
            return Err(SweepError::NotEnoughData {
                what: "output sensitivity rows",
                expected: format!("at least one per estimated state ({n})"),
                found: rows,
            });
        }
        if s.iter()
            .any(|sk| sk.ncols() != n || sk.iter().any(|v| !v.is_finite()))
        {
            return Err(SweepError::NonFinite {
                what: "output sensitivity",
            });
        }
        let mut a = DMatrix::<f64>::zeros(rows, n);
        let mut r0 = 0;
        for sk in s {
            a.rows_mut(r0, sk.nrows()).copy_from(sk);
            r0 += sk.nrows();
        }
        let column_scale: Vec<f64> = (0..n)
            .map(|j| {
                let d = a.column(j).norm();
                if d > 0.0 { d } else { 1.0 }
            })
            .collect();
        for (j, d) in column_scale.iter().enumerate() {
            a.column_mut(j).unscale_mut(*d);
        }
        let r = a.clone().qr().r();
        let svd = r
            .try_svd(false, true, f64::EPSILON, 0)
            .ok_or(SweepError::NonFinite {
                what: "singular value decomposition of the stacked sensitivity",
            })?;
        let vt = svd.v_t.ok_or(SweepError::NonFinite {
            what: "right singular vectors of the stacked sensitivity",
        })?;
        // nalgebra does not sort: order descending.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        let singular_values: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
        let sigma_max = singular_values[0];
        let tolerance = policy.threshold(sigma_max, rows, n);
        let rank = singular_values.iter().filter(|v| **v > tolerance).count();
        let null_space: Vec<Vec<f64>> = order[rank..]
            .iter()
            .map(|&i| vt.row(i).iter().copied().collect())
            .collect();
        let sigma_r = if rank > 0 {
            singular_values[rank - 1]
        } else {
            0.0
        };
        let ratio = if sigma_r > 0.0 {
            sigma_max / sigma_r
        } else {
            1.0
        };
        let negligible = (10.0 * f64::EPSILON * ratio).max(NEGLIGIBLE);
        let names: Vec<String> = states.iter().map(|s| s.name().to_owned()).collect();
        let unobservable_basis = row_echelon_basis(&null_space)
            .into_iter()
            .map(|(p, z)| {
                let znorm = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                let az = &a * nalgebra::DVector::from_column_slice(&z);
                let relative_residual = if sigma_max > 0.0 && znorm > 0.0 {
                    az.norm() / (sigma_max * znorm)
                } else {
                    0.0
                };
                let mut comps: Vec<(usize, f64, f64)> = z
                    .iter()
                    .enumerate()
                    .filter(|(i, c)| *i == p || c.abs() >= negligible)
                    .map(|(i, &c)| (i, c, c / column_scale[i] * column_scale[p]))
                    .collect();
                comps.sort_by(|a, b| {
                    (b.0 == p)
                        .cmp(&(a.0 == p))
                        .then(b.1.abs().total_cmp(&a.1.abs()))
                        .then(a.0.cmp(&b.0))
                });
                SparseDirection {
                    pivot: names[p].clone(),
                    components: comps
                        .into_iter()
                        .map(|(i, _, x)| Component {
                            state: names[i].clone(),
                            coefficient: x,
                        })
                        .collect(),
                    relative_residual,
                }
            })
            .collect();
        Ok(Self {
            states: names,
            column_scale,
            rank,
            singular_values,
            null_space,
            unobservable_basis,
            estimability_tolerance: (1e4 * f64::EPSILON * ratio).max(1e-8),
        })
    }

    /// Whether $c_0^TX(0)$ ($c_0$ in the order of [`Self::states`]) is estimable ((E2)),
    /// and the sparse null vector it overlaps most. A `c0` of the wrong length, non-finite or
    /// zero has no meaning and is reported as not estimable with a component of 1.
    #[must_use]
    pub fn estimability(&self, c0: &[f64]) -> Estimability {
        let not = Estimability {
            estimable: false,
            null_component: 1.0,
            direction: None,
        };
        if c0.len() != self.states.len() || c0.iter().any(|v| !v.is_finite()) {
            return not;
        }
        let c_hat: Vec<f64> = c0
            .iter()
            .zip(&self.column_scale)
            .map(|(c, d)| c / d)
            .collect();
        let norm = c_hat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return not;
        }
        let along = self
            .null_space
            .iter()
            .map(|v| dot(v, &c_hat).powi(2))
            .sum::<f64>()
            .sqrt();
        let null_component = along / norm;
        let estimable = null_component <= self.estimability_tolerance;
        let direction = if estimable {
            None
        } else {
            self.unobservable_basis
                .iter()
                .map(|d| {
                    let mut z = vec![0.0; self.states.len()];
                    for c in &d.components {
                        if let Some(i) = self.states.iter().position(|s| *s == c.state) {
                            z[i] = c.coefficient * self.column_scale[i];
                        }
                    }
                    let zn = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                    (dot(&z, &c_hat).abs() / (zn * norm), d)
                })
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, d)| d.clone())
        };
        Estimability {
            estimable,
            null_component,
            direction,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two outputs that see x0 and x1 + x2 only (in different units): the null space is
    /// x1 − (d1/d2)·x2 …; x0 and x1 + x2 are estimable, x1 is not and names (x1, x2).
    #[test]
    fn a_functional_along_the_null_space_is_refused_and_its_direction_named() {
        let states = [State::PhiX, State::PhiY, State::PhiZ];
        let s: Vec<DMatrix<f64>> = (0..5)
            .map(|k| {
                let t = f64::from(k) + 1.0;
                DMatrix::from_row_slice(2, 3, &[t, 0.0, 0.0, 0.0, 1e-3 * t, 1e-3 * t])
            })
            .collect();
        let ns = SensitivityNullSpace::from_sensitivities(&states, &s, TolerancePolicy::Default)
            .unwrap();
        assert_eq!(ns.rank, 2);
        assert!(ns.estimability(&[1.0, 0.0, 0.0]).estimable);
        assert!(ns.estimability(&[0.0, 1.0, 1.0]).estimable);
        let e = ns.estimability(&[0.0, 1.0, 0.0]);
        assert!(!e.estimable);
        assert!((e.null_component - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        let d = e.direction.unwrap();
        let names: Vec<&str> = d.components.iter().map(|c| c.state.as_str()).collect();
        assert_eq!(names.len(), 2);
        assert!(names.contains(&"phi_y") && names.contains(&"phi_z"));
        assert!((d.components[1].coefficient + 1.0).abs() < 1e-12);
        assert!(d.relative_residual < 1e-14);
    }
}
