//! The SOM objectives (the smallest singular value and the condition number of the stripped
//! observability matrix) and their exact gradient.
//!
//! # The derivative of a singular value
//! The SOM stacks one block per PWCS segment j, $O_j = [H_j; H_jA_j; \dots; H_jA_j^{n-1}]$,
//! with $A_j$ and $H_j$ the Jacobians at the linearisation point $X^\ast$ frozen at the
//! segment's start $t_j$ (A restricted to the kept states); block j depends on the profile
//! only through the kinematics $\kappa_j = (A(t_j), V(t_j))$. For a simple singular value σ
//! with right singular vector v (and left $u = Q_sv/\sigma$),
//!
//! $$ d\sigma = u^T dQ_s\,v = \frac{1}{\sigma}\sum_j (O_jv)^T dO_j\,v
//!    = \frac{1}{\sigma}\sum_j d\Big[\tfrac12\lVert O_j(\kappa_j)v\rVert^2\Big]_{v\ \text{fixed}}
//!    \quad (S1) $$
//!
//! and $\lVert O_jv\rVert^2 = \sum_{p<n}\lVert H_jw_p\rVert^2$ with $w_0 = v$,
//! $w_{p+1} = A_jw_p$: a scalar function of $\kappa_j$ alone. It is evaluated once per segment
//! in hyper-dual numbers whose first part carries the direction $w_p$ (so $f$'s first part is
//! $A_jw_p$, $h$'s is $H_jw_p$) and whose second part the inputs (A, V) (s and c seeded as
//! functions of A); the mixed part of $w_{p+1}$ is its derivative with respect to (A, V),
//! carried into the next power. The condition number's differential is
//! $d(\sigma_{\max}/\sigma_{\min}) = d\sigma_{\max}/\sigma_{\min} -
//! \sigma_{\max}d\sigma_{\min}/\sigma_{\min}^2$; then (D1) to the knots.
//!
//! A singular value below the rank tolerance (a rank-deficient SOM: σ_min is round-off) or
//! one that is not simple has no derivative: the objective is refused there, with the
//! values that decide it. Maximising σ_min is a max-min problem whose optimum typically
//! lies where the two smallest singular values meet, so a design can approach it but the
//! starts that reach the crossing are set aside (the run reports which and why).

use super::{DesignObjective, ValueGradient};
use crate::error::DesignError;
use crate::knots::KnotGradient;
use alignlab_model::{AlignmentModel, Kinematics};
use alignlab_observability::{ObservabilityProblem, SomWorkspace, TolerancePolicy, segment_starts};
use alignlab_sweep::ObjectiveKind;
use nalgebra::{Const, SMatrix, U1};
use num_dual::{Derivative, HyperDualSVec64};

type Hd = HyperDualSVec64<1, 2>;

/// A number whose value is `re` and whose derivative with respect to (A, V) is `d`.
fn with_eps1(re: f64, w: f64, dw: [f64; 2]) -> Hd {
    Hd::new(
        re,
        Derivative::some(SMatrix::<f64, 1, 1>::new(w)),
        Derivative::none(),
        Derivative::some(SMatrix::<f64, 1, 2>::new(dw[0], dw[1])),
    )
}

/// s, c, V as functions of (A, V).
fn lift(k: &Kinematics) -> Kinematics<Hd> {
    let var = |re: f64, da: f64, dv: f64| {
        Hd::new(
            re,
            Derivative::none(),
            Derivative::some(SMatrix::<f64, 1, 2>::new(da, dv)),
            Derivative::none(),
        )
    };
    Kinematics {
        sin_azimuth: var(k.sin_azimuth, k.cos_azimuth, 0.0),
        cos_azimuth: var(k.cos_azimuth, -k.sin_azimuth, 0.0),
        horizontal_earth_rate: Hd::from_re(k.horizontal_earth_rate),
        vertical_rate: var(k.vertical_rate, 0.0, 1.0),
    }
}

/// $\partial[\tfrac12\lVert O_j v\rVert^2]/\partial(A, V)$ of one segment (S1).
fn segment_term<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    point: &[f64; NX],
    kept: &[bool; NX],
    n: usize,
    v: &[f64; NX],
    kin: &Kinematics,
) -> [f64; 2]
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let kin = lift(kin);
    // w_p and its derivative with respect to (A, V), over the model's states.
    let mut w = *v;
    let mut dw = [[0.0f64; 2]; NX];
    let mut g = [0.0f64; 2];
    for p in 0..n {
        let state: [Hd; NX] = std::array::from_fn(|i| with_eps1(point[i], w[i], dw[i]));
        for y in model.outputs_at(&state, &kin) {
            let val = y.eps1.unwrap_generic(U1, U1)[0];
            let d = y.eps1eps2.unwrap_generic(U1, Const::<2>);
            g[0] += val * d[0];
            g[1] += val * d[1];
        }
        if p + 1 == n {
            break;
        }
        let f = model.rates_at(&state, &kin);
        let (mut next, mut dnext) = ([0.0f64; NX], [[0.0f64; 2]; NX]);
        for (r, &pos) in M::DYNAMIC.iter().enumerate() {
            if kept[pos] {
                next[pos] = f[r].eps1.unwrap_generic(U1, U1)[0];
                let d = f[r].eps1eps2.unwrap_generic(U1, Const::<2>);
                dnext[pos] = [d[0], d[1]];
            }
        }
        w = next;
        dw = dnext;
    }
    g
}

impl DesignObjective {
    /// The SOM objective of the model's profile (internal value: −σ_min or σ_max/σ_min) and,
    /// with `gradient`, its knot gradient by (S1).
    pub(super) fn som_value_gradient<
        M,
        const NX: usize,
        const NY: usize,
        const ND: usize,
        const NA: usize,
    >(
        &self,
        model: &M,
        gradient: bool,
    ) -> Result<ValueGradient, DesignError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let key = || format!("sweep.objective = \"{}\"", self.objective.name());
        let mut problem = ObservabilityProblem::for_model(
            model,
            segment_starts(
                self.settings.som_first_s,
                self.settings.som_segment_s,
                self.grid.duration_s,
            )?,
        );
        problem.states = self.evaluator.state_set();
        let cols: Vec<usize> = problem.states.indices();
        let n = cols.len();
        let rows = problem.segment_starts.len() * NY * n;
        let mut ws = SomWorkspace::default();
        let (s, vmat) = ws.decompose_model(model, &problem)?;
        let (smax, smin) = (s[0], s[n - 1]);
        let tol = TolerancePolicy::Default.threshold(smax, rows, n);
        let value = match self.objective {
            ObjectiveKind::SomMinSingularValue => -smin,
            ObjectiveKind::SomConditionNumber => smax / smin,
            ObjectiveKind::PhiYBound
            | ObjectiveKind::PhiYCharacteristic
            | ObjectiveKind::PhiYVarianceReduction
            | ObjectiveKind::DOptimality
            | ObjectiveKind::AOptimality
            | ObjectiveKind::EOptimality
            | ObjectiveKind::TargetBound => {
                return Err(DesignError::Unsupported {
                    key: key(),
                    reason: "not an objective of the SOM".into(),
                });
            }
        };
        if smin <= tol {
            return Err(DesignError::Unsupported {
                key: key(),
                reason: format!(
                    "the SOM of this profile is rank-deficient (σ_min = {smin:e} ≤ the rank \
                     tolerance {tol:e}): σ_min is round-off and has no gradient"
                ),
            });
        }
        if !gradient {
            return Ok(ValueGradient {
                value,
                gradient: Vec::new(),
            });
        }
        let simple = |i: usize, other: usize| {
            if (s[i] - s[other]).abs() <= 1e-6 * s[i] {
                Err(DesignError::Unsupported {
                    key: key(),
                    reason: format!(
                        "singular value {} of the SOM is not simple ({:e} and {:e}): it has \
                         no gradient (a max-min objective typically reaches its optimum where \
                         two singular values meet)",
                        i + 1,
                        s[i],
                        s[other]
                    ),
                })
            } else {
                Ok(())
            }
        };
        if n > 1 {
            simple(n - 1, n - 2)?;
            if self.objective == ObjectiveKind::SomConditionNumber {
                simple(0, 1)?;
            }
        }
        let vector = |k: usize| -> [f64; NX] {
            let mut v = [0.0; NX];
            for (i, &c) in cols.iter().enumerate() {
                v[c] = vmat[(i, k)];
            }
            v
        };
        // (singular value, its vector, the weight dσ enters the objective with).
        let pairs: Vec<(f64, [f64; NX], f64)> = match self.objective {
            ObjectiveKind::SomConditionNumber => vec![
                (smax, vector(0), 1.0 / smin),
                (smin, vector(n - 1), -smax / (smin * smin)),
            ],
            _ => vec![(smin, vector(n - 1), -1.0)],
        };
        let point: [f64; NX] = std::array::from_fn(|i| problem.linearization_point.as_slice()[i]);
        let mut kept = [false; NX];
        for &c in &cols {
            kept[c] = true;
        }
        let tt = model.turntable();
        let mut kg = KnotGradient::new(self.grid);
        for &t in &problem.segment_starts {
            let kin = tt.at(t);
            let (mut ga, mut gv) = (0.0, 0.0);
            for (sigma, v, weight) in &pairs {
                let g = segment_term(model, &point, &kept, n, v, &kin);
                ga += weight * g[0] / sigma;
                gv += weight * g[1] / sigma;
            }
            kg.add(t, ga, gv);
        }
        let gradient = kg.finish();
        if !gradient.iter().all(|g| g.is_finite()) {
            return Err(DesignError::NonFinite {
                what: "gradient of the SOM objective",
            });
        }
        Ok(ValueGradient { value, gradient })
    }
}
