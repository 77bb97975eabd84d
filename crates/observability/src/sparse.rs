//! A sparse basis of the unobservable subspace.
//!
//! The right singular vectors of the singular values at or below the tolerance span the
//! unobservable subspace $\mathcal N = \ker Q_s$, but when those singular values are all
//! round-off the SVD picks an arbitrary orthonormal basis of it: any rotation is as valid,
//! and the individual vectors mix physically unrelated combinations. A basis that names the
//! states the data cannot tell apart is the sparsest one.
//!
//! With $N$ the $n \times k$ matrix of the null vectors, every basis of $\mathcal N$ is
//! $N C$ for an invertible $k \times k$ matrix C. Reducing $N^T$ to row echelon form with
//! column pivoting (Gauss-Jordan, largest remaining entry as the pivot) gives
//!
//! $$ B = C^{-1} N^T, \qquad B_{r,\,p_s} = \delta_{rs} \quad (r, s = 1 \dots k), \tag{S1} $$
//!
//! i.e. basis vector r has coefficient 1 on its pivot state $p_r$ and 0 on the other pivots:
//! at most $n - k + 1$ non-zero entries, and exactly the pairs when the subspace is spanned by
//! vectors on disjoint pairs of states (scheme I of the paper: $(\Delta s_x, k_{g0x})$,
//! $(\Delta o_z, k_{g0z})$, $(k_y, k_{g0y})$). The largest-entry pivot keeps the elimination
//! stable and makes each pivot the state with the largest weight in its vector.
//!
//! Each basis vector is checked against the stripped observability matrix itself by
//! $\lVert Q_s v\rVert / (\sigma_1\lVert v\rVert)$, from the singular values:
//! $\lVert Q_s v\rVert^2 = \sum_i \sigma_i^2 (V^T v)_i^2$.

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One vector of the sparse basis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct SparseDirection {
    /// The pivot state (coefficient exactly 1).
    #[schemars(with = "alignlab_model::State")]
    pub pivot: String,
    /// The components above the round-off of the null vectors (relative to the pivot's 1;
    /// see [`sparse_null_basis`]), pivot first, then by decreasing magnitude.
    pub components: Vec<crate::Component>,
    /// $\lVert Q_s v\rVert / (\sigma_1 \lVert v\rVert)$: round-off for a null vector.
    pub relative_residual: f64,
}

/// The smallest coefficient (relative to the pivot's 1) ever reported as non-zero.
pub const NEGLIGIBLE: f64 = 1e-9;

/// The row echelon basis (S1) of the span of `vectors` (each of length n): one vector per
/// input, with 1 on its pivot and 0 on the other pivots. Returns the pivot indices and the
/// vectors. Input vectors that are linearly dependent on earlier ones (a pivot below 1e-12
/// of the largest entry) are dropped.
#[must_use]
pub fn row_echelon_basis(vectors: &[Vec<f64>]) -> Vec<(usize, Vec<f64>)> {
    let mut b: Vec<Vec<f64>> = vectors.to_vec();
    let n = b.first().map_or(0, Vec::len);
    let scale = b
        .iter()
        .flatten()
        .fold(0.0_f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut pivots: Vec<usize> = Vec::new();
    let mut r = 0;
    while r < b.len() {
        // The largest remaining entry among rows r.. and the columns not yet pivots.
        let mut best = (r, usize::MAX, 0.0_f64);
        for (i, row) in b.iter().enumerate().skip(r) {
            for (c, &v) in row.iter().enumerate() {
                if !pivots.contains(&c) && v.abs() > best.2 {
                    best = (i, c, v.abs());
                }
            }
        }
        if best.1 == usize::MAX || best.2 <= 1e-12 * scale {
            b.truncate(r);
            break;
        }
        b.swap(r, best.0);
        let c = best.1;
        let p = b[r][c];
        for v in &mut b[r] {
            *v /= p;
        }
        let pivot_row = b[r].clone();
        for (i, row) in b.iter_mut().enumerate() {
            if i != r {
                let f = row[c];
                for j in 0..n {
                    row[j] -= f * pivot_row[j];
                }
                row[c] = 0.0;
            }
        }
        b[r][c] = 1.0;
        pivots.push(c);
        r += 1;
    }
    pivots.into_iter().zip(b).collect()
}

/// The sparse basis of the span of the right singular vectors `null` (columns of V at or
/// below the tolerance), named by `states`, each with its relative SOM residual computed from
/// all the singular values `sigma` and right singular vectors `v_all` (`v_all[j]` is the
/// vector of `sigma[j]`).
///
/// The null vectors are perturbed by about $\varepsilon\,\sigma_1/\sigma_r$ ($\sigma_r$ the
/// smallest counted singular value: the perturbation of an invariant subspace over its gap),
/// so coefficients below $10\,\varepsilon\,\sigma_1/\sigma_r$ (at least [`NEGLIGIBLE`]) are
/// round-off and left out.
#[must_use]
pub fn sparse_null_basis(
    null: &[Vec<f64>],
    states: &[String],
    sigma: &[f64],
    v_all: &[Vec<f64>],
) -> Vec<SparseDirection> {
    let sigma_max = sigma.first().copied().unwrap_or(0.0);
    let counted = sigma.len().saturating_sub(null.len());
    let sigma_r = if counted > 0 { sigma[counted - 1] } else { 0.0 };
    let negligible = if sigma_r > 0.0 {
        (10.0 * f64::EPSILON * sigma_max / sigma_r).max(NEGLIGIBLE)
    } else {
        NEGLIGIBLE
    };
    row_echelon_basis(null)
        .into_iter()
        .map(|(p, vec)| {
            let norm = vec.iter().map(|x| x * x).sum::<f64>().sqrt();
            let q2: f64 = sigma
                .iter()
                .zip(v_all)
                .map(|(s, vj)| {
                    let dot: f64 = vj.iter().zip(&vec).map(|(a, b)| a * b).sum();
                    (s * dot).powi(2)
                })
                .sum();
            let mut comps: Vec<(usize, f64)> = vec
                .iter()
                .copied()
                .enumerate()
                .filter(|(i, c)| *i == p || c.abs() >= negligible)
                .collect();
            comps.sort_by(|a, b| {
                (b.0 == p)
                    .cmp(&(a.0 == p))
                    .then(b.1.abs().total_cmp(&a.1.abs()))
                    .then(a.0.cmp(&b.0))
            });
            SparseDirection {
                pivot: states[p].clone(),
                components: comps
                    .into_iter()
                    .map(|(i, c)| crate::Component {
                        state: states[i].clone(),
                        coefficient: c,
                    })
                    .collect(),
                relative_residual: if sigma_max > 0.0 && norm > 0.0 {
                    q2.sqrt() / (sigma_max * norm)
                } else {
                    0.0
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A rotated basis of two disjoint pairs comes back as the pairs, pivot 1.
    #[test]
    fn rotated_pairs_are_recovered() {
        let a = [1.0, 0.0, -0.02, 0.0];
        let b = [0.0, 1.0, 0.0, 0.03];
        let na = a.iter().map(|x| x * x).sum::<f64>().sqrt();
        let nb = b.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (c, s) = (0.6_f64, 0.8_f64);
        let v1: Vec<f64> = (0..4).map(|i| c * a[i] / na + s * b[i] / nb).collect();
        let v2: Vec<f64> = (0..4).map(|i| -s * a[i] / na + c * b[i] / nb).collect();
        let basis = row_echelon_basis(&[v1, v2]);
        assert_eq!(basis.len(), 2);
        let mut got: Vec<(usize, Vec<f64>)> = basis;
        got.sort_by_key(|(p, _)| *p);
        assert_eq!(got[0].0, 0);
        assert_eq!(got[1].0, 1);
        for (g, want) in got[0].1.iter().zip(a) {
            assert!((g - want).abs() < 1e-14, "{g} vs {want}");
        }
        for (g, want) in got[1].1.iter().zip(b) {
            assert!((g - want).abs() < 1e-14, "{g} vs {want}");
        }
    }

    /// A dependent input vector is dropped, not turned into a spurious direction.
    #[test]
    fn dependent_vectors_are_dropped() {
        let basis = row_echelon_basis(&[vec![1.0, 2.0, 0.0], vec![2.0, 4.0, 0.0]]);
        assert_eq!(basis.len(), 1);
        assert_eq!(basis[0].0, 1);
        assert!((basis[0].1[0] - 0.5).abs() < 1e-15);
    }
}
