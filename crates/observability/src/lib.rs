//! # alignlab-observability
//!
//! Piece-wise constant system (PWCS) observability of the alignment model, after
//! Goshen-Meskin and Bar-Itzhack (the paper's Section 3.1, Eqs. 20-21).
//!
//! On each segment $i$ the system is frozen at the segment's start $t_i$: $F_i = F(X^*, t_i)$,
//! $H_i = H(X^*, t_i)$ at a linearisation point $X^*$ (default 0, which is what the paper's
//! numbers imply). The segment's observability matrix is
//!
//! $$ Q_i = \begin{bmatrix} H_i \\ H_i F_i \\ \vdots \\ H_i F_i^{\,n-1} \end{bmatrix}
//!    \quad (21) $$
//!
//! with $n$ the number of states (2n × n), and the stripped observability matrix (SOM) stacks
//! the segments,
//!
//! $$ Q_s(r) = \begin{bmatrix} Q_1^T & Q_2^T & \cdots & Q_r^T \end{bmatrix}^T \quad (20) $$
//!
//! Its rank (with a stated tolerance, see [`TolerancePolicy`]) and singular values are
//! Table 1; the right singular vectors of the singular values below the tolerance are the
//! unobservable directions.
//!
//! ## Structure that makes it cheap
//! Only the three misalignments have dynamics, so F has three non-zero rows. A row
//! $r_{k+1} = r_k F$ therefore needs only the three misalignment entries of $r_k$:
//! $r_{k+1} = r_{k,\varphi} F_{\varphi,\cdot}$, 3·n multiplications instead of n². The SOM is
//! written into one preallocated matrix, and the SVD (faer: Householder QR of the tall matrix,
//! then the SVD of the n × n triangle) reuses a scratch buffer: see [`SomWorkspace`].

mod error;
mod segments;
mod som;

pub use error::ObservabilityError;
pub use segments::segment_starts;
pub use som::{
    Component, Direction, Gap, ObservabilityAnalysis, ObservabilityProblem, SomWorkspace,
    TolerancePolicy, analyze, stripped_observability,
};
