//! # alignlab-observability
//!
//! Piece-wise constant system (PWCS) observability of the alignment model, after
//! Goshen-Meskin and Bar-Itzhack (the paper's Section 3.1, Eqs. 20-21), for any
//! [`AlignmentModel`](alignlab_model::AlignmentModel).
//!
//! On each segment $i$ the system is frozen at the segment's start $t_i$: $F_i = F(X^*, t_i)$,
//! $H_i = H(X^*, t_i)$ at a linearisation point $X^*$ (default 0, which is what the paper's
//! numbers imply). The segment's observability matrix is
//!
//! $$ Q_i = \begin{bmatrix} H_i \\ H_i F_i \\ \vdots \\ H_i F_i^{\,n-1} \end{bmatrix}
//!    \quad (21) $$
//!
//! with $n$ the number of states ($N_Y n \times n$ for $N_Y$ outputs), and the stripped
//! observability matrix (SOM) stacks the segments,
//!
//! $$ Q_s(r) = \begin{bmatrix} Q_1^T & Q_2^T & \cdots & Q_r^T \end{bmatrix}^T \quad (20) $$
//!
//! Its rank (with a stated tolerance, see [`TolerancePolicy`]) and singular values are
//! Table 1; the right singular vectors of the singular values below the tolerance are the
//! unobservable directions.
//!
//! ## Structure that makes it cheap
//! Only the model's dynamic states ([`AlignmentModel::DYNAMIC`](alignlab_model::AlignmentModel::DYNAMIC):
//! the three misalignments of the printed model) have non-zero rows in F. A row
//! $r_{k+1} = r_k F$ therefore needs only the $N_D$ dynamic entries of $r_k$:
//! $r_{k+1} = r_{k,D} F_{D,\cdot}$, $N_D n$ multiplications instead of n². The SVD does not
//! need the SOM itself: its triangular factor R is folded segment by segment (faer then takes
//! the SVD of the n × n triangle), in fixed-size arrays sized by the model, reusing a scratch
//! buffer: see [`SomWorkspace`].
//!
//! ## The time-varying system beside it
//! Freezing F at each segment start is the paper's test, not the system's: a direction that
//! is invisible only because it turns with the turntable is unobservable in the time-varying
//! system and seen by every frozen segment. [`time_varying`] computes the rank and null space
//! of the time-varying system over the run from the stacked output sensitivity (the Fisher
//! information without priors), with its own tolerance policy and three rank methods, and
//! [`compare_with_pwcs`] names the directions the PWCS test misses.
//!
//! The entry points take a [`PlatformModel`](alignlab_model::PlatformModel) and dispatch to
//! its concrete model; the `*_model` variants ([`analyze_model`],
//! [`stripped_observability_model`], [`SomWorkspace::decompose_model`]) take the concrete
//! model, for code that is itself generic over the model.

mod error;
mod segments;
mod som;
pub mod sparse;
pub mod time_varying;

pub use error::ObservabilityError;
pub use segments::segment_starts;
pub use som::{
    Component, Direction, Gap, ObservabilityAnalysis, ObservabilityProblem, SomWorkspace,
    TolerancePolicy, analyze, analyze_model, stripped_observability, stripped_observability_model,
};
pub use sparse::SparseDirection;
pub use time_varying::{
    Estimability, PwcsComparison, TimeVaryingObservability, TimeVaryingProblem,
    analyze_time_varying, compare_with_pwcs, output_sensitivities, output_sensitivities_model,
};
