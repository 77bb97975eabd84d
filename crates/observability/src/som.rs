use crate::ObservabilityError;
use alignlab_model::state::name_list;
use alignlab_model::{AlignmentModel, PlatformModel, State, StateSet, StateValues, with_model};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, MatMut, Par};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// How the numerical rank is decided from the singular values σ₁ ≥ σ₂ ≥ … .
///
/// A singular value counts when it is strictly above the tolerance τ:
/// - `Default`: τ = σ₁ · max(m, n) · ε (ε = 2.2e-16), the LAPACK/NumPy convention. For the
///   paper's 5370 × 15 SOM with σ₁ = 13.38 this is τ ≈ 1.6e-11, between Table 1's 1.81e-8
///   (counted) and 2.94e-13 (not counted).
/// - `Relative { ratio }`: τ = σ₁ · ratio.
/// - `Absolute { value }`: τ = value.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TolerancePolicy {
    /// τ = σ₁ · max(m, n) · ε.
    #[default]
    Default,
    /// τ = σ₁ · ratio.
    Relative {
        /// The ratio to σ₁ (> 0).
        ratio: f64,
    },
    /// τ = value.
    Absolute {
        /// The threshold (> 0).
        value: f64,
    },
}

impl TolerancePolicy {
    /// The threshold for a matrix of `rows` × `cols` with largest singular value `sigma_max`.
    #[must_use]
    pub fn threshold(self, sigma_max: f64, rows: usize, cols: usize) -> f64 {
        match self {
            Self::Default => sigma_max * rows.max(cols) as f64 * f64::EPSILON,
            Self::Relative { ratio } => sigma_max * ratio,
            Self::Absolute { value } => value,
        }
    }

    pub(crate) fn validate(self) -> Result<Self, ObservabilityError> {
        let check = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ObservabilityError::InvalidInput {
                    key,
                    expected: "a finite tolerance > 0",
                    found: v,
                })
            }
        };
        match self {
            Self::Default => {}
            Self::Relative { ratio } => check("tolerance.ratio", ratio)?,
            Self::Absolute { value } => check("tolerance.value", value)?,
        }
        Ok(self)
    }
}

/// One PWCS observability question: which states, which segments, where to linearise.
///
/// The state subset and the linearisation point belong to one model's state list (built from
/// [`PlatformModel::states`] or the model's [`AlignmentModel::STATES`]); the analyses check
/// that it is the list of the model they are given.
#[derive(Clone, Debug, PartialEq)]
pub struct ObservabilityProblem {
    /// The states kept (the others are removed with their rows and columns).
    pub states: StateSet,
    /// Segment start times, s; F and H are frozen at each.
    pub segment_starts: Vec<f64>,
    /// The linearisation point X* (SI, one value per state of the model), default 0.
    pub linearization_point: StateValues,
    /// The rank decision.
    pub tolerance: TolerancePolicy,
}

impl ObservabilityProblem {
    /// Every state of `model`'s model, linearised at 0, default tolerance.
    #[must_use]
    pub fn new(model: &PlatformModel, segment_starts: Vec<f64>) -> Self {
        Self::for_states(model.states(), segment_starts)
    }

    /// Every state of a model whose state list is `states`, linearised at 0, default
    /// tolerance.
    #[must_use]
    pub fn for_states(states: &'static [State], segment_starts: Vec<f64>) -> Self {
        Self {
            states: StateSet::all(states),
            segment_starts,
            linearization_point: StateValues::zeros(states),
            tolerance: TolerancePolicy::Default,
        }
    }

    /// Every state of `model`, linearised at 0, default tolerance (for code generic over the
    /// model).
    #[must_use]
    pub fn for_model<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        _model: &M,
        segment_starts: Vec<f64>,
    ) -> Self
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        Self::for_states(const { &M::STATES }, segment_starts)
    }

    /// Check the inputs against the model with states `states`; the linearisation point as
    /// an array.
    fn validate<const NX: usize>(
        &self,
        states: &[State; NX],
    ) -> Result<[f64; NX], ObservabilityError> {
        let wrong_model = |key, found: &[State]| ObservabilityError::WrongModel {
            key,
            expected: name_list(states),
            found: name_list(found),
        };
        if self.states.model_states() != states.as_slice() {
            return Err(wrong_model("states", self.states.model_states()));
        }
        if self.linearization_point.states() != states.as_slice() {
            return Err(wrong_model(
                "linearization_point",
                self.linearization_point.states(),
            ));
        }
        if self.segment_starts.is_empty() {
            return Err(ObservabilityError::InvalidInput {
                key: "segment_starts_s",
                expected: "at least one segment",
                found: 0.0,
            });
        }
        for &t in &self.segment_starts {
            if !t.is_finite() {
                return Err(ObservabilityError::InvalidInput {
                    key: "segment_starts_s",
                    expected: "finite times",
                    found: t,
                });
            }
        }
        let mut x = [0.0; NX];
        for (xi, &v) in x.iter_mut().zip(self.linearization_point.as_slice()) {
            if !v.is_finite() {
                return Err(ObservabilityError::InvalidInput {
                    key: "linearization_point",
                    expected: "finite values",
                    found: v,
                });
            }
            *xi = v;
        }
        self.tolerance.validate()?;
        Ok(x)
    }
}

/// One state's weight in a direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Component {
    /// State name.
    #[schemars(with = "alignlab_model::State")]
    pub state: String,
    /// Coefficient in the unit right singular vector.
    pub coefficient: f64,
}

/// A right singular vector with its singular value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Direction {
    /// σ of this direction.
    pub singular_value: f64,
    /// The components with |coefficient| ≥ 1e-6, largest first; the sign is fixed so the
    /// largest is positive.
    pub components: Vec<Component>,
}

/// A gap between consecutive singular values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct Gap {
    /// 1-based index i of the upper value σᵢ (the gap is between σᵢ and σᵢ₊₁).
    pub after: usize,
    /// σᵢ.
    pub upper: f64,
    /// σᵢ₊₁.
    pub lower: f64,
    /// σᵢ / σᵢ₊₁ (infinite when σᵢ₊₁ = 0).
    pub ratio: f64,
}

/// The result of one observability analysis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, JsonSchema)]
pub struct ObservabilityAnalysis {
    /// State names, in the column order of the SOM.
    #[schemars(with = "Vec<alignlab_model::State>")]
    pub states: Vec<String>,
    /// SOM rows (2 n per segment).
    pub rows: usize,
    /// SOM columns (n).
    pub cols: usize,
    /// Numerical rank.
    pub rank: usize,
    /// The tolerance τ used.
    pub tolerance: f64,
    /// The policy τ came from.
    pub tolerance_policy: TolerancePolicy,
    /// Singular values, descending.
    pub singular_values: Vec<f64>,
    /// The largest ratio between consecutive singular values.
    pub largest_gap: Option<Gap>,
    /// The gap across the rank decision (between σ_rank and σ_rank+1), if rank < n.
    pub rank_gap: Option<Gap>,
    /// σ₁ / σₙ (infinite if σₙ = 0).
    pub condition_number: f64,
    /// Right singular vectors of the singular values at or below τ.
    pub unobservable_directions: Vec<Direction>,
    /// The sparse (row echelon) basis of the same unobservable subspace
    /// ([`crate::sparse`]): one vector per unobservable direction, coefficient 1 on its
    /// pivot state, 0 on the other pivots.
    #[serde(default)]
    pub unobservable_basis: Vec<crate::SparseDirection>,
    /// The right singular vector of the smallest singular value (always reported: the
    /// least observable combination, even at full rank).
    pub weakest_direction: Direction,
    /// The unit right singular vectors of the singular values at or below τ, in full (the
    /// column order of `states`), for comparisons with other tests
    /// ([`crate::compare_with_pwcs`]); not serialised.
    #[serde(skip)]
    #[schemars(skip)]
    pub null_vectors: Vec<Vec<f64>>,
}

/// Build the stripped observability matrix (Eq. 20) of `problem` for `model`.
///
/// # Errors
/// Invalid inputs or a non-finite entry.
pub fn stripped_observability(
    model: &PlatformModel,
    problem: &ObservabilityProblem,
) -> Result<Mat<f64>, ObservabilityError> {
    with_model!(model, |m| stripped_observability_model(&m, problem))
}

/// [`stripped_observability`] for a concrete model (for code generic over the model): F and
/// H by the model's automatic linearisation.
///
/// # Errors
/// Invalid inputs (including a problem built for another model) or a non-finite entry.
pub fn stripped_observability_model<
    M,
    const NX: usize,
    const NY: usize,
    const ND: usize,
    const NA: usize,
>(
    model: &M,
    problem: &ObservabilityProblem,
) -> Result<Mat<f64>, ObservabilityError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let x = problem.validate(&M::STATES)?;
    let n = problem.states.len();
    let mut q = Mat::<f64>::zeros(problem.segment_starts.len() * NY * n, n);
    fill_som(model, problem, &x, q.as_mut())?;
    Ok(q)
}

/// Write the SOM into `q` (rows = N_Y·n·segments, cols = n), linearised at `x`.
fn fill_som<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    problem: &ObservabilityProblem,
    x: &[f64; NX],
    mut q: MatMut<'_, f64>,
) -> Result<(), ObservabilityError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let cols: Vec<usize> = problem.states.indices();
    let n = cols.len();
    // The row of F (index in M::DYNAMIC) of every model position that has dynamics.
    let mut f_row = [None; NX];
    for (row, &p) in M::DYNAMIC.iter().enumerate() {
        f_row[p] = Some(row);
    }
    // Positions (within the subset) of the kept dynamic states, and their rows of F.
    let dynamic: Vec<(usize, usize)> = cols
        .iter()
        .enumerate()
        .filter_map(|(pos, &full)| f_row[full].map(|row| (pos, row)))
        .collect();
    let rows_per_segment = NY * n;
    for (seg, &t) in problem.segment_starts.iter().enumerate() {
        let lin = model.linearize(x, &model.kinematics(t));
        let base = seg * rows_per_segment;
        for out in 0..NY {
            // r_0 = H restricted to the subset (only its dynamic part propagates).
            let mut r_dyn = [0.0f64; ND];
            for (j, &full) in cols.iter().enumerate() {
                let v = lin.dh[(out, full)];
                q[(base + out, j)] = v;
            }
            for &(pos, row) in &dynamic {
                r_dyn[row] = q[(base + out, pos)];
            }
            for k in 1..n {
                // r_k = r_{k-1} F_S: only the dynamic states' rows of F are non-zero.
                let row = base + k * NY + out;
                let mut next_dyn = [0.0f64; ND];
                for (j, &full) in cols.iter().enumerate() {
                    let mut acc = 0.0;
                    for &(_, d) in &dynamic {
                        acc += r_dyn[d] * lin.df[(d, full)];
                    }
                    q[(row, j)] = acc;
                    if let Some(d) = f_row[full] {
                        next_dyn[d] = acc;
                    }
                }
                r_dyn = next_dyn;
            }
        }
        for i in 0..rows_per_segment {
            for j in 0..n {
                if !q[(base + i, j)].is_finite() {
                    return Err(ObservabilityError::NotFinite { t_s: t });
                }
            }
        }
    }
    Ok(())
}

/// The triangular factor R (n × n) of the stripped observability matrix, computed segment by
/// segment without forming the matrix: R has the SOM's singular values and right singular
/// vectors ($Q_s = U R$ with U orthonormal, so $Q_s^TQ_s = R^TR$ without squaring anything).
///
/// Two exact reductions, both orthogonal row transformations:
/// 1. For k ≥ 1 every row of $Q_i$ is $r_k = c_k^T G_i$, with $G_i$ the d kept dynamic
///    states' rows of $F_i$ (only they are non-zero) and $c_k$ the dynamic part of $r_{k-1}$.
///    So $Q_i = [H_i;\ C_i G_i]$, and with $C_i = U_i T_i$ (Householder QR, $T_i$ d × d) the
///    $N_Y(n−1)$ rows $C_i G_i$ are replaced by the d rows $T_i G_i$: $N_Y + d$ rows per
///    segment.
/// 2. Those rows are folded into the running R by Householder reflections that touch only
///    R's diagonal entry and the new rows (QR updating), $2(N_Y + d)\,n^2$ flops per segment.
///
/// Householder QR is backward stable, so R is the exact factor of the SOM plus a perturbation
/// of order ε‖Q_s‖: the same class of error as an SVD of the full matrix (the test
/// `compressed_svd_matches_full` checks the agreement to 1e-13·σ₁).
///
/// F and H are the model's closed forms ([`AlignmentModel::dynamics_jacobian`],
/// [`AlignmentModel::output_jacobian`]); the full SOM of [`stripped_observability`] uses the
/// automatic ones, and `compressed_svd_matches_full` compares the two paths.
fn fold_som_into_r<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    problem: &ObservabilityProblem,
    x: &[f64; NX],
    r: &mut [[f64; NX]; NX],
) -> Result<(), ObservabilityError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut cols = [0usize; NX];
    let mut n = 0;
    for p in 0..NX {
        if problem.states.contains_position(p) {
            cols[n] = p;
            n += 1;
        }
    }
    let cols = &cols[..n];
    // The kept dynamic states: their rows of F and their model positions (increasing).
    let mut f_rows = [0usize; ND];
    let mut dynamic = [0usize; ND];
    let mut d = 0;
    for (row, &p) in M::DYNAMIC.iter().enumerate() {
        if problem.states.contains_position(p) {
            f_rows[d] = row;
            dynamic[d] = p;
            d += 1;
        }
    }
    let (f_rows, dynamic) = (&f_rows[..d], &dynamic[..d]);
    let m_c = NY * (n - 1);
    *r = [[0.0; NX]; NX];
    // C_i, column-major: d columns of N_Y·(n − 1) ≤ N_Y·N_X entries.
    let mut c_mat = [[[0.0f64; NY]; NX]; ND];
    // The N_Y + d new rows of one segment: H, then T_i G_i. Columns ≥ n hold zeros.
    let mut h_rows = [[0.0f64; NX]; NY];
    let mut g_rows = [[0.0f64; NX]; ND];
    for &t in &problem.segment_starts {
        let kin = model.kinematics(t);
        let df = model.dynamics_jacobian(x, &kin);
        let dh = model.output_jacobian(x, &kin);
        for (o, row) in h_rows.iter_mut().enumerate() {
            for (j, &full) in cols.iter().enumerate() {
                row[j] = dh[(o, full)];
            }
        }
        if d > 0 {
            for o in 0..NY {
                let mut c = [0.0f64; ND];
                for (e, &full) in dynamic.iter().enumerate() {
                    c[e] = dh[(o, full)];
                }
                for k in 1..n {
                    let row = (k - 1) * NY + o;
                    for e in 0..d {
                        c_mat[e].as_flattened_mut()[row] = c[e];
                    }
                    // c_{k+1} = c_kᵀ F_DD
                    let mut next = [0.0f64; ND];
                    for (e, &fe) in dynamic.iter().enumerate() {
                        next[e] = (0..d).map(|l| c[l] * df[(f_rows[l], fe)]).sum();
                    }
                    c = next;
                }
            }
            let t_mat = householder_r(&mut c_mat, m_c, d);
            // Rows T_i G_i.
            for a in 0..d {
                for (j, &full) in cols.iter().enumerate() {
                    let mut acc = 0.0;
                    for b in a..d {
                        acc += t_mat[a][b] * df[(f_rows[b], full)];
                    }
                    g_rows[a][j] = acc;
                }
            }
        }
        let tg_rows = &mut g_rows[..d];
        if h_rows
            .iter()
            .chain(tg_rows.iter())
            .any(|row| row[..n].iter().any(|v| !v.is_finite()))
        {
            return Err(ObservabilityError::NotFinite { t_s: t });
        }
        fold_rows(r, [&mut h_rows[..], tg_rows], n);
    }
    Ok(())
}

/// Fold the new rows `w` (two blocks, in order) into the upper-triangular `r` (n × n):
/// [r; w] = Q [r'; 0].
///
/// The loops run over the full row width (columns ≥ n hold zeros and stay zero) with the
/// column index innermost, so they are contiguous and vectorise.
fn fold_rows<const NX: usize>(r: &mut [[f64; NX]; NX], w: [&mut [[f64; NX]]; 2], n: usize) {
    let [w0, w1] = w;
    for k in 0..n {
        let mut sig = 0.0f64;
        for row in w0.iter().chain(w1.iter()) {
            sig += row[k] * row[k];
        }
        if sig == 0.0 {
            continue;
        }
        let x0 = r[k][k];
        let norm = (x0 * x0 + sig).sqrt();
        // v = x − α e₀ with α = −sign(x₀)‖x‖: no cancellation in v₀.
        let alpha = if x0 >= 0.0 { -norm } else { norm };
        let v0 = x0 - alpha;
        let scale = 2.0 / (v0 * v0 + sig);
        // f over the full row width: fixed-length loops the compiler unrolls and vectorises.
        // Columns j < k hold zeros in r[k] and in w, so f_j = 0 there and the updates leave
        // them zero; column k itself is set exactly below (r[k][k] = α, w[·][k] = 0). For
        // j > k every f_j and every update is the same sum in the same order as over the
        // slice k + 1.., so the result is bit-identical.
        let mut f = [0.0f64; NX];
        for (fj, rj) in f.iter_mut().zip(&r[k]) {
            *fj = v0 * rj;
        }
        for block in [&*w0, &*w1] {
            for row in block {
                let wik = row[k];
                for (fj, wj) in f.iter_mut().zip(row) {
                    *fj += wik * wj;
                }
            }
        }
        for fj in &mut f {
            *fj *= scale;
        }
        for (rj, fj) in r[k].iter_mut().zip(&f) {
            *rj -= fj * v0;
        }
        for block in [&mut *w0, &mut *w1] {
            for row in block.iter_mut() {
                let wik = row[k];
                for (wj, fj) in row.iter_mut().zip(&f) {
                    *wj -= fj * wik;
                }
                row[k] = 0.0;
            }
        }
        r[k][k] = alpha;
    }
}

/// The d × d triangular factor R of the Householder QR of the m × d column-major matrix `a`
/// (column e is `a[e]` flattened, m ≤ N_Y·N_X, d ≤ N_D), as rows `r[i][j]`, j ≥ i. `a` is
/// overwritten.
fn householder_r<const NX: usize, const NY: usize, const ND: usize>(
    a: &mut [[[f64; NY]; NX]; ND],
    m: usize,
    d: usize,
) -> [[f64; ND]; ND] {
    let mut r = [[0.0f64; ND]; ND];
    for k in 0..d.min(m) {
        let ak = a[k].as_flattened_mut();
        let norm = ak[k..m].iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm == 0.0 {
            continue;
        }
        // Reflector v = x + sign(x₀)‖x‖e₀ maps x to −sign(x₀)‖x‖e₀ without cancellation.
        let alpha = if ak[k] >= 0.0 { -norm } else { norm };
        let mut v_store = [[0.0f64; NY]; NX];
        let v = v_store.as_flattened_mut();
        v[k..m].copy_from_slice(&ak[k..m]);
        v[k] -= alpha;
        let vnorm2: f64 = v[k..m].iter().map(|x| x * x).sum();
        ak[k] = alpha;
        for x in &mut ak[k + 1..m] {
            *x = 0.0;
        }
        if vnorm2 > 0.0 {
            // Over the whole column (fixed length, vectorised): v is zero outside k..m, so
            // the extra terms are exact zeros and the sums and updates are the slice's.
            for col in a.iter_mut().take(d).skip(k + 1) {
                let col = col.as_flattened_mut();
                let dot: f64 = v.iter().zip(col.iter()).map(|(p, q)| p * q).sum();
                let f = 2.0 * dot / vnorm2;
                for (x, p) in col.iter_mut().zip(v.iter()) {
                    *x -= f * p;
                }
            }
        }
    }
    for (i, row) in r.iter_mut().enumerate().take(d) {
        for (j, v) in row.iter_mut().enumerate().take(d).skip(i) {
            *v = a[j].as_flattened()[i];
        }
    }
    r
}

/// Preallocated storage for repeated SOM + SVD evaluations (the scratch-space API for sweeps
/// and benchmarks): no allocation per segment or per call. [`analyze`] is the easy API on
/// top of it. One workspace serves every model; it resizes itself when the number of states
/// changes.
pub struct SomWorkspace {
    r_mat: Mat<f64>,
    s: Diag<f64>,
    v: Mat<f64>,
    buffer: MemBuffer,
    n: usize,
}

impl std::fmt::Debug for SomWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SomWorkspace")
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl Default for SomWorkspace {
    /// An empty workspace, sized by its first problem.
    fn default() -> Self {
        Self::new(0)
    }
}

impl SomWorkspace {
    /// Storage for problems with `n` states (it resizes itself when n changes).
    #[must_use]
    pub fn new(n: usize) -> Self {
        let req = svd::svd_scratch::<f64>(
            n,
            n,
            ComputeSvdVectors::No,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        Self {
            r_mat: Mat::zeros(n, n),
            s: Diag::zeros(n),
            v: Mat::zeros(n, n),
            buffer: MemBuffer::new(req),
            n,
        }
    }

    /// The singular values (descending) and V (columns = right singular vectors) of the
    /// stripped observability matrix of `problem`, by the R factor (see `fold_som_into_r`)
    /// and faer's SVD of it.
    ///
    /// # Errors
    /// Invalid inputs, a non-finite SOM, or an SVD that does not converge.
    pub fn decompose(
        &mut self,
        model: &PlatformModel,
        problem: &ObservabilityProblem,
    ) -> Result<(&[f64], faer::MatRef<'_, f64>), ObservabilityError> {
        with_model!(model, |m| self.decompose_model(&m, problem))
    }

    /// [`SomWorkspace::decompose`] for a concrete model (for code generic over the model).
    ///
    /// # Errors
    /// Invalid inputs (including a problem built for another model), a non-finite SOM, or
    /// an SVD that does not converge.
    pub fn decompose_model<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        &mut self,
        model: &M,
        problem: &ObservabilityProblem,
    ) -> Result<(&[f64], faer::MatRef<'_, f64>), ObservabilityError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let x = problem.validate(&M::STATES)?;
        let n = problem.states.len();
        if n != self.n {
            *self = Self::new(n);
        }
        let mut r = [[0.0f64; NX]; NX];
        fold_som_into_r(model, problem, &x, &mut r)?;
        for (i, row) in r.iter().enumerate().take(n) {
            for (j, &v) in row.iter().enumerate().take(n) {
                self.r_mat[(i, j)] = if j >= i { v } else { 0.0 };
            }
        }
        svd::svd(
            self.r_mat.as_ref(),
            self.s.as_mut(),
            None,
            Some(self.v.as_mut()),
            Par::Seq,
            MemStack::new(&mut self.buffer),
            Default::default(),
        )
        .map_err(|_| ObservabilityError::SvdNoConvergence)?;
        let s = self
            .s
            .column_vector()
            .try_as_col_major()
            .map(|c| c.as_slice());
        Ok((s.unwrap_or(&[]), self.v.as_ref()))
    }
}

/// Analyse one problem: SOM, SVD, rank, gaps and unobservable directions.
///
/// # Errors
/// As [`SomWorkspace::decompose`].
pub fn analyze(
    model: &PlatformModel,
    problem: &ObservabilityProblem,
) -> Result<ObservabilityAnalysis, ObservabilityError> {
    with_model!(model, |m| analyze_model(&m, problem))
}

/// [`analyze`] for a concrete model (for code generic over the model).
///
/// # Errors
/// As [`SomWorkspace::decompose_model`].
pub fn analyze_model<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    problem: &ObservabilityProblem,
) -> Result<ObservabilityAnalysis, ObservabilityError>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let mut ws = SomWorkspace::new(problem.states.len());
    let cols = problem.states.len();
    let rows = problem.segment_starts.len() * NY * cols;
    let names: Vec<String> = problem
        .states
        .names()
        .into_iter()
        .map(String::from)
        .collect();
    let states: Vec<State> = problem.states.iter().collect();
    let (s, v) = ws.decompose_model(model, problem)?;
    let singular_values = s.to_vec();
    let sigma_max = singular_values.first().copied().unwrap_or(0.0);
    let tolerance = problem.tolerance.threshold(sigma_max, rows, cols);
    let rank = singular_values.iter().filter(|s| **s > tolerance).count();
    let gaps: Vec<Gap> = singular_values
        .windows(2)
        .enumerate()
        .map(|(i, w)| Gap {
            after: i + 1,
            upper: w[0],
            lower: w[1],
            ratio: if w[1] > 0.0 {
                w[0] / w[1]
            } else {
                f64::INFINITY
            },
        })
        .collect();
    let largest_gap = gaps
        .iter()
        .copied()
        .reduce(|a, b| if b.ratio > a.ratio { b } else { a });
    let rank_gap = (rank > 0 && rank < singular_values.len()).then(|| gaps[rank - 1]);
    let smallest = singular_values.last().copied().unwrap_or(0.0);
    let condition_number = if smallest > 0.0 {
        sigma_max / smallest
    } else {
        f64::INFINITY
    };
    let direction = |col: usize| -> Direction {
        let mut comps: Vec<(usize, f64)> = (0..v.nrows()).map(|i| (i, v[(i, col)])).collect();
        comps.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()).then(a.0.cmp(&b.0)));
        let sign = comps.first().map_or(1.0, |c| c.1.signum());
        Direction {
            singular_value: singular_values[col],
            components: comps
                .into_iter()
                .filter(|c| c.1.abs() >= 1e-6)
                .map(|(i, c)| Component {
                    state: states[i].name().to_owned(),
                    coefficient: sign * c,
                })
                .collect(),
        }
    };
    let unobservable_directions = (rank..singular_values.len()).map(direction).collect();
    let weakest_direction = direction(singular_values.len() - 1);
    let column = |j: usize| -> Vec<f64> { (0..v.nrows()).map(|i| v[(i, j)]).collect() };
    let all: Vec<Vec<f64>> = (0..singular_values.len()).map(column).collect();
    let unobservable_basis =
        crate::sparse::sparse_null_basis(&all[rank..], &names, &singular_values, &all);
    Ok(ObservabilityAnalysis {
        states: names,
        rows,
        cols,
        rank,
        tolerance,
        tolerance_policy: problem.tolerance,
        singular_values,
        largest_gap,
        rank_gap,
        condition_number,
        unobservable_directions,
        unobservable_basis,
        weakest_direction,
        null_vectors: all[rank..].to_vec(),
    })
}
