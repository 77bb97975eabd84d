//! Fixed-step RK4 propagation of the three misalignments, with or without sensitivities.

use alignlab_model::{N_DYNAMIC, N_STATES, PlatformModel, Scalar};
use nalgebra::{Const, SMatrix, U1};
use num_dual::DualSVec64;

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
/// returning x(t1) and ∂x(t1)/∂X(t0) by forward-mode differentiation of the steps.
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
    type D = DualSVec64<N_STATES>;
    let n = substeps.max(1);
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

#[cfg(test)]
mod tests {
    use super::*;
    use alignlab_model::units::{ARCMIN, DEG, DEG_PER_H};
    use alignlab_model::{RotationProfile, Site};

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
