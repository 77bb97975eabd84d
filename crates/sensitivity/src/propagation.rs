//! Fixed-step RK4 propagation of the three misalignments, with or without sensitivities.

use crate::integrate::{Integrator, initial_augmented};
use alignlab_model::{N_DYNAMIC, N_STATES, PlatformModel, Scalar};
use nalgebra::SMatrix;

/// One classic RK4 step of the misalignments `x[0..3]` from `t` to `t + dt`; the 12
/// coefficients `x[3..15]` are constants and left as they are.
///
/// Generic over the scalar: with f64 this is the truth simulation, with dual numbers it also
/// integrates the sensitivity equations (Eq. 26).
pub fn rk4_step<D: Scalar>(model: &PlatformModel, x: &mut [D; N_STATES], t: f64, dt: f64) {
    let k0 = model.kinematics(t);
    let kh = model.kinematics(t + 0.5 * dt);
    let k1 = model.kinematics(t + dt);
    let x0 = *x;
    let stage = |base: &[D; N_STATES], slope: &[D; N_DYNAMIC], h: f64| {
        let mut y = *base;
        for i in 0..N_DYNAMIC {
            y[i] = base[i] + slope[i] * h;
        }
        y
    };
    let d1 = alignlab_model::misalignment_rate(&x0, &k0);
    let d2 = alignlab_model::misalignment_rate(&stage(&x0, &d1, 0.5 * dt), &kh);
    let d3 = alignlab_model::misalignment_rate(&stage(&x0, &d2, 0.5 * dt), &kh);
    let d4 = alignlab_model::misalignment_rate(&stage(&x0, &d3, dt), &k1);
    for i in 0..N_DYNAMIC {
        x[i] = x0[i] + (d1[i] + (d2[i] + d3[i]) * 2.0 + d4[i]) * (dt / 6.0);
    }
}

/// The misalignments at the end of a step and their Jacobian with respect to the full state
/// at its start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSensitivity {
    /// x(t1) = (φx, φy, φz) at the end of the step.
    pub x: [f64; N_DYNAMIC],
    /// ∂x(t1)/∂X(t0), 3 × 15: columns 0-2 are the state-transition block Φ, columns 3-14 the
    /// sensitivity to the 12 constant coefficients accumulated over the step.
    pub jacobian: SMatrix<f64, N_DYNAMIC, N_STATES>,
}

/// Propagate the full state `x` (15) from `t0` to `t1` with `substeps` equal RK4 steps,
/// returning x(t1) and ∂x(t1)/∂X(t0).
///
/// The Jacobian is the RK4 integration of the variational equation alongside the state
/// (the same numbers, to round-off, as forward-mode differentiation of the RK4 steps, which
/// the tests check), restricted to the columns that can be non-zero (see
/// [`crate::tangent::ACTIVE_COLUMNS`]); the other eight columns are exactly zero.
///
/// # Panics
/// Never for `substeps` ≥ 1; `substeps = 0` is treated as 1.
#[must_use]
pub fn propagate_step(
    model: &PlatformModel,
    x: &[f64; N_STATES],
    t0: f64,
    t1: f64,
    substeps: usize,
) -> StepSensitivity {
    let n = substeps.max(1);
    let dt = (t1 - t0) / n as f64;
    let integ = Integrator::new(model, x);
    let mut z = initial_augmented([x[0], x[1], x[2]]);
    let mut kin = integ.kinematics(t0);
    for k in 0..n {
        let a = t0 + k as f64 * dt;
        let b = if k + 1 == n {
            t1
        } else {
            t0 + (k + 1) as f64 * dt
        };
        kin = integ.step(&mut z, &kin, a, b);
    }
    let (x1, jacobian) = Integrator::state_and_sensitivity(&z);
    StepSensitivity { x: x1, jacobian }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_model::units::{ARCMIN, DEG, DEG_PER_H};
    use alignlab_model::{RotationProfile, Site};
    use nalgebra::{Const, U1};
    use num_dual::DualSVec64;
    use proptest::prelude::*;

    /// The reference: forward-mode differentiation of the generic RK4 steps.
    fn propagate_step_dual(
        model: &PlatformModel,
        x: &[f64; N_STATES],
        t0: f64,
        t1: f64,
        n: usize,
    ) -> StepSensitivity {
        type D = DualSVec64<N_STATES>;
        let dt = (t1 - t0) / n as f64;
        let mut xd: [D; N_STATES] = std::array::from_fn(|i| D::from_re(x[i]).derivative(i));
        for k in 0..n {
            rk4_step(model, &mut xd, t0 + k as f64 * dt, dt);
        }
        let mut jacobian = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
        for i in 0..N_DYNAMIC {
            let eps = xd[i].eps.unwrap_generic(Const::<N_STATES>, U1);
            for j in 0..N_STATES {
                jacobian[(i, j)] = eps[j];
            }
        }
        StepSensitivity {
            x: [xd[0].re, xd[1].re, xd[2].re],
            jacobian,
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        /// The variational integration equals the AD of the RK4 steps: the same arithmetic
        /// in a different order, so agreement to round-off (1e-12 relative to each column's
        /// largest entry, with round-off ~1e-15 per step over ≤ 40 steps).
        #[test]
        fn matches_forward_mode_differentiation_of_rk4(
            xs in proptest::array::uniform15(-1e-2..1e-2f64),
            lat in -1.4..1.4f64,
            t0 in 0.0..300.0f64,
            len in 0.1..20.0f64,
            n in 1usize..40,
        ) {
            let m = PlatformModel::new(Site::new(lat).unwrap(), RotationProfile::scheme_ii());
            let ours = propagate_step(&m, &xs, t0, t0 + len, n);
            let reference = propagate_step_dual(&m, &xs, t0, t0 + len, n);
            for i in 0..N_DYNAMIC {
                prop_assert!((ours.x[i] - reference.x[i]).abs() <= 1e-12 * reference.x[i].abs().max(1e-6));
            }
            for j in 0..N_STATES {
                let col = reference.jacobian.column(j).amax();
                for i in 0..N_DYNAMIC {
                    let (a, b) = (ours.jacobian[(i, j)], reference.jacobian[(i, j)]);
                    prop_assert!((a - b).abs() <= 1e-12 * col, "({i},{j}): {a} vs {b}");
                }
            }
        }
    }

    fn model() -> PlatformModel {
        PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
    }

    /// The step Jacobian equals central differences of the f64 propagation.
    #[test]
    fn step_jacobian_matches_finite_differences() {
        let m = model();
        let mut x = [0.0; N_STATES];
        x[0] = 20.0 * ARCMIN;
        x[1] = 1.0 * DEG;
        x[2] = -15.0 * ARCMIN;
        x[7] = 0.05 * DEG_PER_H;
        x[10] = 2.0 * ARCMIN;
        x[13] = -ARCMIN;
        x[4] = 3e-4;
        let s = propagate_step(&m, &x, 10.0, 40.0, 30);
        for j in 0..N_STATES {
            // Steps large enough that round-off (ε·|x|/h) stays below 1e-9 relative; f is
            // bilinear, so the truncation error of the central difference is O(h²) small.
            let h = 1e-2
                * match j {
                    3..=5 => 1e-4,
                    6..=8 => DEG_PER_H,
                    _ => ARCMIN,
                };
            let run = |d: f64| {
                let mut y = x;
                y[j] += d;
                for k in 0..30 {
                    rk4_step(&m, &mut y, 10.0 + f64::from(k), 1.0);
                }
                [y[0], y[1], y[2]]
            };
            let (p, q) = (run(h), run(-h));
            for i in 0..3 {
                let fd = (p[i] - q[i]) / (2.0 * h);
                let ad = s.jacobian[(i, j)];
                assert!(
                    (fd - ad).abs() <= 1e-6 * ad.abs().max(1e-3),
                    "d x{i} / d X{j}: ad {ad}, fd {fd}"
                );
            }
        }
    }
}
