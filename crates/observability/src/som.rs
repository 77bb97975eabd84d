use crate::ObservabilityError;
use alignlab_model::{N_DYNAMIC, N_OUTPUTS, N_STATES, PlatformModel, State, StateSet};
use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{self, ComputeSvdVectors};
use faer::{Mat, MatMut, Par};
use serde::{Deserialize, Serialize};

/// How the numerical rank is decided from the singular values σ₁ ≥ σ₂ ≥ … .
///
/// A singular value counts when it is strictly above the tolerance τ:
/// - `Default`: τ = σ₁ · max(m, n) · ε (ε = 2.2e-16), the LAPACK/NumPy convention. For the
///   paper's 5370 × 15 SOM with σ₁ = 13.38 this is τ ≈ 1.6e-11, between Table 1's 1.81e-8
///   (counted) and 2.94e-13 (not counted).
/// - `Relative { ratio }`: τ = σ₁ · ratio.
/// - `Absolute { value }`: τ = value.
#[derive(Clone, Copy, Debug, PartialEq, Default, Serialize, Deserialize)]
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

    fn validate(self) -> Result<Self, ObservabilityError> {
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
#[derive(Clone, Debug, PartialEq)]
pub struct ObservabilityProblem {
    /// The states kept (the others are removed with their rows and columns).
    pub states: StateSet,
    /// Segment start times, s; F and H are frozen at each.
    pub segment_starts: Vec<f64>,
    /// The linearisation point X* (SI), default 0.
    pub linearization_point: [f64; N_STATES],
    /// The rank decision.
    pub tolerance: TolerancePolicy,
}

impl ObservabilityProblem {
    /// All 15 states, linearised at 0, default tolerance.
    #[must_use]
    pub fn new(segment_starts: Vec<f64>) -> Self {
        Self {
            states: StateSet::all(),
            segment_starts,
            linearization_point: [0.0; N_STATES],
            tolerance: TolerancePolicy::Default,
        }
    }

    fn validate(&self) -> Result<(), ObservabilityError> {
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
        for &x in &self.linearization_point {
            if !x.is_finite() {
                return Err(ObservabilityError::InvalidInput {
                    key: "linearization_point",
                    expected: "finite values",
                    found: x,
                });
            }
        }
        self.tolerance.validate()?;
        Ok(())
    }
}

/// One state's weight in a direction.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Component {
    /// State name.
    pub state: String,
    /// Coefficient in the unit right singular vector.
    pub coefficient: f64,
}

/// A right singular vector with its singular value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Direction {
    /// σ of this direction.
    pub singular_value: f64,
    /// The components with |coefficient| ≥ 1e-6, largest first; the sign is fixed so the
    /// largest is positive.
    pub components: Vec<Component>,
}

/// A gap between consecutive singular values.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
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
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObservabilityAnalysis {
    /// State names, in the column order of the SOM.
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
    /// The right singular vector of the smallest singular value (always reported: the
    /// least observable combination, even at full rank).
    pub weakest_direction: Direction,
}

/// Build the stripped observability matrix (Eq. 20) of `problem` for `model`.
///
/// # Errors
/// Invalid inputs or a non-finite entry.
pub fn stripped_observability(
    model: &PlatformModel,
    problem: &ObservabilityProblem,
) -> Result<Mat<f64>, ObservabilityError> {
    problem.validate()?;
    let n = problem.states.len();
    let mut q = Mat::<f64>::zeros(problem.segment_starts.len() * 2 * n, n);
    fill_som(model, problem, q.as_mut())?;
    Ok(q)
}

/// Write the SOM into `q` (rows = 2·n·segments, cols = n).
fn fill_som(
    model: &PlatformModel,
    problem: &ObservabilityProblem,
    mut q: MatMut<'_, f64>,
) -> Result<(), ObservabilityError> {
    let cols: Vec<usize> = problem.states.indices();
    let n = cols.len();
    // Positions (within the subset) of the kept misalignments, and their full indices.
    let dynamic: Vec<(usize, usize)> = cols
        .iter()
        .enumerate()
        .filter(|(_, full)| **full < N_DYNAMIC)
        .map(|(pos, full)| (pos, *full))
        .collect();
    let rows_per_segment = N_OUTPUTS * n;
    for (seg, &t) in problem.segment_starts.iter().enumerate() {
        let lin = model.linearize(&problem.linearization_point, t);
        let base = seg * rows_per_segment;
        for out in 0..N_OUTPUTS {
            // r_0 = H restricted to the subset (only its misalignment part propagates).
            let mut r_dyn = [0.0f64; N_DYNAMIC];
            for (j, &full) in cols.iter().enumerate() {
                let v = lin.dh[(out, full)];
                q[(base + out, j)] = v;
            }
            for &(pos, full) in &dynamic {
                r_dyn[full] = q[(base + out, pos)];
            }
            for k in 1..n {
                // r_k = r_{k-1} F_S: only F's misalignment rows are non-zero.
                let row = base + k * N_OUTPUTS + out;
                let mut next_dyn = [0.0f64; N_DYNAMIC];
                for (j, &full) in cols.iter().enumerate() {
                    let mut acc = 0.0;
                    for &(_, d) in &dynamic {
                        acc += r_dyn[d] * lin.df[(d, full)];
                    }
                    q[(row, j)] = acc;
                    if full < N_DYNAMIC {
                        next_dyn[full] = acc;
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

/// Preallocated storage for repeated SOM + SVD evaluations of one shape (the scratch-space
/// API for sweeps and benchmarks). [`analyze`] is the easy API on top of it.
pub struct SomWorkspace {
    som: Mat<f64>,
    s: Diag<f64>,
    v: Mat<f64>,
    buffer: MemBuffer,
    segments: usize,
    n: usize,
}

impl std::fmt::Debug for SomWorkspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SomWorkspace")
            .field("segments", &self.segments)
            .field("n", &self.n)
            .finish_non_exhaustive()
    }
}

impl SomWorkspace {
    /// Storage for `segments` segments and `n` states.
    #[must_use]
    pub fn new(segments: usize, n: usize) -> Self {
        let rows = segments * N_OUTPUTS * n;
        let req = svd::svd_scratch::<f64>(
            rows,
            n,
            ComputeSvdVectors::No,
            ComputeSvdVectors::Thin,
            Par::Seq,
            Default::default(),
        );
        Self {
            som: Mat::zeros(rows, n),
            s: Diag::zeros(n.min(rows)),
            v: Mat::zeros(n, n.min(rows)),
            buffer: MemBuffer::new(req),
            segments,
            n,
        }
    }

    /// Build the SOM and take its SVD, reusing this workspace's memory. Returns the
    /// singular values (descending) and V (columns = right singular vectors).
    ///
    /// # Errors
    /// Invalid inputs, a non-finite SOM, or an SVD that does not converge.
    pub fn decompose(
        &mut self,
        model: &PlatformModel,
        problem: &ObservabilityProblem,
    ) -> Result<(&[f64], faer::MatRef<'_, f64>), ObservabilityError> {
        problem.validate()?;
        if problem.segment_starts.len() != self.segments || problem.states.len() != self.n {
            *self = Self::new(problem.segment_starts.len(), problem.states.len());
        }
        fill_som(model, problem, self.som.as_mut())?;
        svd::svd(
            self.som.as_ref(),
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

    /// Rows and columns of the SOM held here.
    #[must_use]
    pub fn shape(&self) -> (usize, usize) {
        (self.som.nrows(), self.som.ncols())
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
    let mut ws = SomWorkspace::new(problem.segment_starts.len(), problem.states.len());
    let (rows, cols) = ws.shape();
    let names: Vec<String> = problem
        .states
        .names()
        .into_iter()
        .map(String::from)
        .collect();
    let states: Vec<State> = problem.states.iter().collect();
    let (s, v) = ws.decompose(model, problem)?;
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
        weakest_direction,
    })
}
