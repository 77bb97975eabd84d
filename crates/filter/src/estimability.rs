//! Whether a linear functional of the initial state is estimable from the outputs, apart from
//! the prior: the test behind a target's *prior-limited* label ([`crate::target`]).
//!
//! With $S_k = H_k\Psi_k$ the output sensitivities of the estimated states at the samples
//! ([`crate::InformationAnalysis::output_sensitivities`]), the information without priors is
//! $G = \mathcal S^T\mathcal S/\sigma^2$ with $\mathcal S$ the stacked sensitivity. A
//! functional $c_0^TX(0)$ is estimable iff $c_0 \perp \ker G = \ker\mathcal S$: then its
//! Cramér-Rao bound falls without limit as the noise falls; otherwise the prior sets it along
//! the null direction however good the data.
//!
//! The test is the time-varying observability of the whole run, taken the same way as the
//! observability crate's stacked-sensitivity test so that the two say the same thing:
//!
//! 1. **Equilibration.** $d_j = \lVert\mathcal S e_j\rVert_2$ (1 for a zero column),
//!    $\hat{\mathcal S} = \mathcal S D^{-1}$: unit-norm columns, so the rank does not depend on
//!    the states' units. (E1)
//! 2. **Rank.** $\hat{\mathcal S} = QR$ (Householder), then the SVD of the n × n triangle R —
//!    never of the Gram matrix, whose squaring would lose every singular value below
//!    $\sqrt\varepsilon\,\hat\sigma_1$. The rank counts $\hat\sigma_i > \tau$ with
//!    $\tau = \hat\sigma_1\max(N_YK, n)\,\varepsilon$ (the observability crate's default
//!    [`alignlab_observability::TolerancePolicy`]). (E2)
//! 3. **Null component.** With $\hat N$ the right singular vectors at or below τ and
//!    $\hat c = D^{-1}c_0$, $\nu = \lVert\hat N^T\hat c\rVert/\lVert\hat c\rVert$; estimable
//!    when $\nu \le \max(10^{-8}, 10^4\varepsilon\,\hat\sigma_1/\hat\sigma_r)$, the round-off
//!    of an invariant subspace over its gap. (E3)
//!
//! 4. **Integration error.** $S_k$ comes from RK4, whose error is far above round-off for a
//!    direction that is unobservable only in the continuous system (one that turns with the
//!    turntable: RK4 carries a rotation by ωh with a relative error of about
//!    $(\omega h)^5/120$). With a second integration at another step, τ is floored at
//!    $10\,\lVert\hat{\mathcal S}_h - \hat{\mathcal S}_{h'}\rVert_F$ (Weyl: a singular
//!    value moves by at most the norm of the perturbation), and a column whose two
//!    integrations differ by more than $10^{-6}$ of its norm (a state the outputs never see,
//!    whose round-off the equilibration would scale up to unit norm) is taken as zero. (E4)
//!
//! A target at the end of the run, $c^TX(t_N)$, is tested as $c_0 = \Psi_N^Tc$. When it is
//! not estimable, the sparse null direction ([`alignlab_observability::sparse`]) it overlaps
//! most is named.

use alignlab_model::State;
use alignlab_observability::sparse::{NEGLIGIBLE, row_echelon_basis};
use alignlab_observability::{Component, SparseDirection};
use nalgebra::DMatrix;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// τ is floored at this many times the equilibrated difference between two integrations (E4).
pub const ERROR_MARGIN: f64 = 10.0;

/// A column whose two integrations differ by more than this fraction of its norm is
/// integration noise: its state is not seen by the outputs (E4).
pub const UNRESOLVED: f64 = 1e-6;

/// Whether a functional of X(0) is estimable from the run (module docs, E3).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Estimability {
    /// Whether the functional has no component along the null space (to round-off).
    pub estimable: bool,
    /// Its relative component along the null space in the equilibrated coordinates.
    pub null_component: f64,
    /// The rank of the stacked sensitivity of the estimated states (E2).
    pub rank: usize,
    /// The number of estimated states (the columns).
    pub states: usize,
    /// When not estimable: the vector of the sparse null basis it overlaps most.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub direction: Option<SparseDirection>,
}

/// The rank and null space of a stacked output sensitivity (module docs, E1-E2).
#[derive(Clone, Debug)]
pub struct NullSpace {
    states: Vec<State>,
    scale: Vec<f64>,
    rank: usize,
    /// Orthonormal null vectors in the equilibrated coordinates z = D X(0).
    null: Vec<Vec<f64>>,
    /// The sparse null basis in the states (1 on its pivot).
    basis: Vec<SparseDirection>,
    tolerance: f64,
}

impl NullSpace {
    /// From the output sensitivities `s` (each $N_Y \times n$, columns in the order of
    /// `states`).
    ///
    /// # Errors
    /// No samples, no states, a sample with the wrong number of columns or a non-finite
    /// entry, as [`crate::FilterError::InvalidValue`] / [`crate::FilterError::InvalidCount`].
    pub fn of(states: &[State], s: &[DMatrix<f64>]) -> Result<Self, crate::FilterError> {
        Self::of_with_error(states, s, None)
    }

    /// [`Self::of`], with a second integration of the same sensitivities (`reference`, e.g.
    /// with twice the step) whose difference from `s` bounds their integration error (E4):
    /// τ is floored at [`ERROR_MARGIN`] times the Frobenius norm of the equilibrated
    /// difference, and a column that differs from its reference by more than
    /// [`UNRESOLVED`] of its norm is integration noise, its state unseen.
    ///
    /// # Errors
    /// As [`Self::of`], and a reference of another shape.
    pub fn of_with_error(
        states: &[State],
        s: &[DMatrix<f64>],
        reference: Option<&[DMatrix<f64>]>,
    ) -> Result<Self, crate::FilterError> {
        let n = states.len();
        if s.is_empty() || n == 0 {
            return Err(crate::FilterError::InvalidCount {
                key: "estimability",
                expected: "at least one sample and one estimated state",
                found: s.len().min(n),
            });
        }
        let mut rows = 0;
        for sk in s {
            if sk.ncols() != n {
                return Err(crate::FilterError::InvalidCount {
                    key: "estimability",
                    expected: "one column of every output sensitivity per estimated state",
                    found: sk.ncols(),
                });
            }
            if let Some(v) = sk.iter().find(|v| !v.is_finite()) {
                return Err(crate::FilterError::InvalidValue {
                    key: "estimability".into(),
                    expected: "finite output sensitivities",
                    found: *v,
                });
            }
            rows += sk.nrows();
        }
        if let Some(r) = reference
            && (r.len() != s.len()
                || r.iter()
                    .zip(s)
                    .any(|(a, b)| a.shape() != b.shape() || a.iter().any(|v| !v.is_finite())))
        {
            return Err(crate::FilterError::InvalidCount {
                key: "estimability",
                expected: "a reference integration of the same shape",
                found: r.len(),
            });
        }
        let column = |j: usize| -> f64 {
            s.iter()
                .map(|sk| sk.column(j).norm_squared())
                .sum::<f64>()
                .sqrt()
        };
        let difference = |r: &[DMatrix<f64>], j: usize| -> f64 {
            r.iter()
                .zip(s)
                .map(|(rk, sk)| (rk.column(j) - sk.column(j)).norm_squared())
                .sum::<f64>()
                .sqrt()
        };
        let mut resolved = vec![true; n];
        let mut scale = vec![1.0; n];
        for j in 0..n {
            let norm = column(j);
            if let Some(r) = reference
                && difference(r, j) > UNRESOLVED * norm
            {
                resolved[j] = false;
            } else if norm > 0.0 && norm.is_finite() {
                scale[j] = norm;
            }
        }
        let mut a = DMatrix::<f64>::zeros(rows, n);
        let mut r0 = 0;
        for sk in s {
            for i in 0..sk.nrows() {
                for j in (0..n).filter(|&j| resolved[j]) {
                    a[(r0 + i, j)] = sk[(i, j)] / scale[j];
                }
            }
            r0 += sk.nrows();
        }
        let integration_error = reference.map_or(0.0, |r| {
            ERROR_MARGIN
                * (0..n)
                    .filter(|&j| resolved[j])
                    .map(|j| (difference(r, j) / scale[j]).powi(2))
                    .sum::<f64>()
                    .sqrt()
        });
        // R of the Householder QR (rows beyond min(rows, n) are zero), then its SVD.
        let r_small = a.clone().qr().r();
        let r = DMatrix::from_fn(n, n, |i, j| {
            if i < r_small.nrows() {
                r_small[(i, j)]
            } else {
                0.0
            }
        });
        let svd = r.svd(false, true);
        let v_t = svd.v_t.ok_or(crate::FilterError::InvalidValue {
            key: "estimability".into(),
            expected: "an SVD with right singular vectors",
            found: f64::NAN,
        })?;
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| svd.singular_values[j].total_cmp(&svd.singular_values[i]));
        let sigma: Vec<f64> = order.iter().map(|&i| svd.singular_values[i]).collect();
        let sigma_max = sigma[0];
        let tau = (sigma_max * rows.max(n) as f64 * f64::EPSILON).max(integration_error);
        let rank = sigma.iter().filter(|v| **v > tau).count();
        let null: Vec<Vec<f64>> = order[rank..]
            .iter()
            .map(|&k| (0..n).map(|i| v_t[(k, i)]).collect())
            .collect();
        let ratio = if rank > 0 && sigma[rank - 1] > 0.0 {
            sigma_max / sigma[rank - 1]
        } else {
            1.0
        };
        let negligible = (10.0 * f64::EPSILON * ratio).max(NEGLIGIBLE);
        let tolerance = (1e4 * f64::EPSILON * ratio).max(1e-8);
        let basis = row_echelon_basis(&null)
            .into_iter()
            .map(|(p, z)| {
                let zn = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                let az = &a * DMatrix::from_column_slice(n, 1, &z);
                let relative_residual = if sigma_max > 0.0 && zn > 0.0 {
                    az.norm() / (sigma_max * zn)
                } else {
                    0.0
                };
                let mut comps: Vec<(usize, f64, f64)> = z
                    .iter()
                    .enumerate()
                    .filter(|(i, c)| *i == p || c.abs() >= negligible)
                    .map(|(i, &c)| (i, c, c / scale[i] * scale[p]))
                    .collect();
                comps.sort_by(|x, y| {
                    (y.0 == p)
                        .cmp(&(x.0 == p))
                        .then(y.1.abs().total_cmp(&x.1.abs()))
                        .then(x.0.cmp(&y.0))
                });
                SparseDirection {
                    pivot: states[p].name().to_owned(),
                    components: comps
                        .into_iter()
                        .map(|(i, _, x)| Component {
                            state: states[i].name().to_owned(),
                            coefficient: x,
                        })
                        .collect(),
                    relative_residual,
                }
            })
            .collect();
        Ok(Self {
            states: states.to_vec(),
            scale,
            rank,
            null,
            basis,
            tolerance,
        })
    }

    /// The rank of the stacked sensitivity (E2).
    #[must_use]
    pub fn rank(&self) -> usize {
        self.rank
    }

    /// The sparse null basis, each vector with 1 on its pivot state.
    #[must_use]
    pub fn basis(&self) -> &[SparseDirection] {
        &self.basis
    }

    /// Whether $c_0^TX(0)$ ($c_0$ in the order of the states) is estimable (E3). A `c0` of the
    /// wrong length, not finite, or zero is reported as not estimable with a component of 1.
    #[must_use]
    pub fn estimability(&self, c0: &[f64]) -> Estimability {
        let n = self.states.len();
        let not = |direction| Estimability {
            estimable: false,
            null_component: 1.0,
            rank: self.rank,
            states: n,
            direction,
        };
        if c0.len() != n || c0.iter().any(|v| !v.is_finite()) {
            return not(None);
        }
        let c_hat: Vec<f64> = c0.iter().zip(&self.scale).map(|(c, d)| c / d).collect();
        let norm = c_hat.iter().map(|x| x * x).sum::<f64>().sqrt();
        if norm == 0.0 {
            return not(None);
        }
        let along = self
            .null
            .iter()
            .map(|v| dot(v, &c_hat).powi(2))
            .sum::<f64>()
            .sqrt();
        // (+ 0.0: an empty null space sums to −0.)
        let null_component = along / norm + 0.0;
        let estimable = null_component <= self.tolerance;
        let direction = if estimable {
            None
        } else {
            self.basis
                .iter()
                .map(|d| {
                    let z = self.equilibrated(d);
                    let zn = z.iter().map(|x| x * x).sum::<f64>().sqrt();
                    (dot(&z, &c_hat).abs() / (zn * norm), d)
                })
                .max_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, d)| d.clone())
        };
        Estimability {
            estimable,
            null_component,
            rank: self.rank,
            states: n,
            direction,
        }
    }

    fn equilibrated(&self, d: &SparseDirection) -> Vec<f64> {
        let mut z = vec![0.0; self.states.len()];
        for c in &d.components {
            if let Some(i) = self.states.iter().position(|s| s.name() == c.state) {
                z[i] = c.coefficient * self.scale[i];
            }
        }
        z
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two states seen only through their sum: x1 − x2 is the null direction, x1 + x2 is
    /// estimable, x1 alone is not and names the direction.
    #[test]
    fn a_sum_is_estimable_and_its_parts_are_not() {
        let states = [State::PhiY, State::DOx];
        let s: Vec<DMatrix<f64>> = (0..20)
            .map(|k| {
                let a = 1.0 + 0.1 * f64::from(k);
                DMatrix::from_row_slice(2, 2, &[a, a, 2.0 * a, 2.0 * a])
            })
            .collect();
        let ns = NullSpace::of(&states, &s).unwrap();
        assert_eq!(ns.rank(), 1);
        let sum = ns.estimability(&[1.0, 1.0]);
        assert!(sum.estimable, "{sum:?}");
        assert!(sum.null_component < 1e-12);
        let part = ns.estimability(&[1.0, 0.0]);
        assert!(!part.estimable);
        assert!((part.null_component - 0.5_f64.sqrt()).abs() < 1e-12);
        let d = part.direction.unwrap();
        assert_eq!(d.components.len(), 2);
        assert!((d.components[0].coefficient.abs() - 1.0).abs() < 1e-12);
        assert!((d.components[1].coefficient + d.components[0].coefficient).abs() < 1e-12);
    }

    /// The test does not depend on the states' units: scaling a column (and the functional's
    /// weight with it) leaves the decision and the component unchanged.
    #[test]
    fn unit_independent() {
        let states = [State::PhiY, State::DOx, State::PhiX];
        let base: Vec<DMatrix<f64>> = (0..30)
            .map(|k| {
                let t = f64::from(k) * 0.3;
                DMatrix::from_row_slice(2, 3, &[t.sin(), t.sin(), t.cos(), 1.0, 1.0, t])
            })
            .collect();
        let scaled: Vec<DMatrix<f64>> = base
            .iter()
            .map(|m| {
                let mut m = m.clone();
                m.column_mut(1).scale_mut(1e-7);
                m
            })
            .collect();
        let a = NullSpace::of(&states, &base).unwrap();
        let b = NullSpace::of(&states, &scaled).unwrap();
        assert_eq!(a.rank(), 2);
        assert_eq!(b.rank(), 2);
        let ea = a.estimability(&[1.0, 0.0, 0.0]);
        let eb = b.estimability(&[1.0, 0.0, 0.0]);
        assert_eq!(ea.estimable, eb.estimable);
        assert!((ea.null_component - eb.null_component).abs() < 1e-9);
        assert!(a.estimability(&[0.0, 0.0, 1.0]).estimable);
        assert!(b.estimability(&[1.0, 1e-7, 0.0]).estimable);
    }

    #[test]
    fn bad_input_is_an_error_or_not_estimable() {
        let states = [State::PhiY];
        assert!(NullSpace::of(&states, &[]).is_err());
        let s = vec![DMatrix::from_row_slice(1, 1, &[f64::NAN])];
        assert!(NullSpace::of(&states, &s).is_err());
        let ok = NullSpace::of(&states, &[DMatrix::from_row_slice(1, 1, &[2.0])]).unwrap();
        assert!(ok.estimability(&[1.0]).estimable);
        assert!(!ok.estimability(&[0.0]).estimable);
        assert!(!ok.estimability(&[1.0, 2.0]).estimable);
    }
}
