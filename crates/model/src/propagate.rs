//! The one integrator: classic fixed-step RK4 of a model's dynamic states, alone or with
//! their trajectory sensitivity (Eqs. 23, 26), and the output sensitivity (Eq. 25).
//!
//! With $X_0 = X(0)$ the nominal point, the sensitivity of the dynamic states
//! $S(t) = \partial X_D(t)/\partial X_0$ ($N_D \times N_X$) holds the transition matrix in
//! the dynamic columns and the trajectory sensitivity to the constants in the others:
//!
//! $$ \dot X_D = f(X, t), \qquad \dot S = \frac{\partial f}{\partial X_D} S +
//!    \Big[\,0 \ \Big|\ \frac{\partial f}{\partial X_C}\Big], \qquad
//!    S(0) = [\,I \mid 0\,] \quad (23, 26) $$
//!
//! Only the model's [`AlignmentModel::ACTIVE`] columns of S can be non-zero, so the
//! integrated system is $N_D \times (1 + N_A)$ (for the printed model 3 × 8, not 3 × 16).
//! The output sensitivity is
//!
//! $$ \Sigma(t) = \frac{\partial h}{\partial X_D} S(t) + \Big[\,0 \ \Big|\
//!    \frac{\partial h}{\partial X_C}\Big] \in \mathbb{R}^{N_Y \times N_X}. \quad (25) $$
//!
//! RK4 applied to the augmented system is exactly the derivative of RK4 applied to the state
//! alone (each stage of the variational equation is the derivative of the state's stage), so
//! S and Σ are the exact derivatives of the simulated state and output.
//!
//! The midpoint kinematics of a step are computed exactly ([`Midpoint::Exact`]) or by angle
//! addition from the step's start ([`Midpoint::AngleAddition`], one `sin_cos` per step
//! instead of two; equal to round-off, see [`crate::Turntable::near`]).

use crate::kinematics::Kinematics;
use crate::model::{AlignmentModel, Scalar};
use nalgebra::{SMatrix, SVector};

/// How the midpoint kinematics of an RK4 step are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Midpoint {
    /// `sin_cos` of the midpoint azimuth.
    #[default]
    Exact,
    /// Angle addition from the start of the step.
    AngleAddition,
}

/// How many equal RK4 steps a step of `h` s takes for `model` ([`AlignmentModel::max_step`]):
/// 1 unless the model's fastest mode needs shorter ones.
#[inline]
fn split<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    h: f64,
) -> usize
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let m = model.max_step();
    if h.abs() <= m {
        1
    } else {
        // max_step is positive and h finite for any model of this crate; the count is
        // bounded by the models' parameter ranges.
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (h.abs() / m).ceil() as usize;
        n.max(1)
    }
}

/// One classic RK4 step of the dynamic states of `x` from `t` to `t + dt`; the constant
/// states are left as they are. A step longer than the model's [`AlignmentModel::max_step`]
/// is taken as that many equal steps.
///
/// Generic over the scalar: with f64 this is the truth simulation, with dual numbers it
/// differentiates the step (the reference the variational integration is tested against).
pub fn rk4_step<M, D, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    x: &mut [D; NX],
    t: f64,
    dt: f64,
) where
    M: AlignmentModel<NX, NY, ND, NA>,
    D: Scalar,
{
    let n = split(model, dt);
    if n == 1 {
        rk4_single(model, x, t, dt);
    } else {
        let h = dt / n as f64;
        for i in 0..n {
            let a = t + i as f64 * h;
            let b = if i + 1 == n { t + dt } else { a + h };
            rk4_single(model, x, a, b - a);
        }
    }
}

fn rk4_single<M, D, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    x: &mut [D; NX],
    t: f64,
    dt: f64,
) where
    M: AlignmentModel<NX, NY, ND, NA>,
    D: Scalar,
{
    let k0 = model.kinematics(t);
    let kh = model.kinematics(t + 0.5 * dt);
    let k1 = model.kinematics(t + dt);
    let x0 = *x;
    let stage = |base: &[D; NX], slope: &[D; ND], h: f64| {
        let mut y = *base;
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            y[p] = base[p] + slope[i] * h;
        }
        y
    };
    let d1 = model.rates(&x0, &k0);
    let d2 = model.rates(&stage(&x0, &d1, 0.5 * dt), &kh);
    let d3 = model.rates(&stage(&x0, &d2, 0.5 * dt), &kh);
    let d4 = model.rates(&stage(&x0, &d3, dt), &k1);
    for (i, &p) in M::DYNAMIC.iter().enumerate() {
        x[p] = x0[p] + (d1[i] + (d2[i] + d3[i]) * 2.0 + d4[i]) * (dt / 6.0);
    }
}

/// The dynamic states and the active columns of their sensitivity S.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Augmented<const ND: usize, const NA: usize> {
    /// The dynamic states, in the order of [`AlignmentModel::DYNAMIC`].
    pub x: SVector<f64, ND>,
    /// S restricted to the [`AlignmentModel::ACTIVE`] columns.
    pub s: SMatrix<f64, ND, NA>,
}

impl<const ND: usize, const NA: usize> Augmented<ND, NA> {
    /// The dynamic states `x0` with S(0) = [I | 0].
    #[must_use]
    pub fn initial(x0: [f64; ND]) -> Self {
        let mut s = SMatrix::<f64, ND, NA>::zeros();
        for i in 0..ND {
            s[(i, i)] = 1.0;
        }
        Self {
            x: SVector::from(x0),
            s,
        }
    }

    #[inline]
    fn axpy(&self, d: &Self, h: f64) -> Self {
        Self {
            x: self.x + d.x * h,
            s: self.s + d.s * h,
        }
    }

    /// Whether every entry is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.x.iter().chain(self.s.iter()).all(|v| v.is_finite())
    }
}

/// RK4 of a model's dynamic states with their sensitivity, about one nominal point.
#[derive(Clone, Copy, Debug)]
pub struct Propagator<'m, M, const NX: usize, const NY: usize, const ND: usize, const NA: usize> {
    model: &'m M,
    /// The full state; the dynamic entries are overwritten with the current ones.
    nominal: [f64; NX],
    midpoint: Midpoint,
    _outputs: std::marker::PhantomData<[f64; NY]>,
}

impl<'m, M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>
    Propagator<'m, M, NX, NY, ND, NA>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    /// A propagator of `model` about `nominal` (whose constant entries stay fixed).
    #[must_use]
    pub fn new(model: &'m M, nominal: &[f64; NX], midpoint: Midpoint) -> Self {
        Self {
            model,
            nominal: *nominal,
            midpoint,
            _outputs: std::marker::PhantomData,
        }
    }

    /// The model.
    #[must_use]
    pub fn model(&self) -> &'m M {
        self.model
    }

    /// The start of the integration: the nominal dynamic states with S(0) = [I | 0].
    #[must_use]
    pub fn initial(&self) -> Augmented<ND, NA> {
        Augmented::initial(std::array::from_fn(|i| self.nominal[M::DYNAMIC[i]]))
    }

    /// The full state at `z`: the nominal constants with the current dynamic states.
    #[inline]
    #[must_use]
    pub fn full(&self, z: &Augmented<ND, NA>) -> [f64; NX] {
        let mut full = self.nominal;
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            full[p] = z.x[i];
        }
        full
    }

    /// (f, ∂f/∂X_D·S + [0 | ∂f/∂X_C]) at z (Eqs. 23, 26), active columns only.
    #[inline]
    fn derivative(&self, z: &Augmented<ND, NA>, k: &Kinematics) -> Augmented<ND, NA> {
        let full = self.full(z);
        let f = self.model.rates(&full, k);
        let ja = self.model.active_tangent(&full, k);
        // S' = ∂f/∂X_D · S, written out rather than as a matrix product: the product is
        // ND × ND by ND × NA (3 × 3 by 3 × 7 for the printed model), and left to nalgebra's
        // `Mul` its inlining came and went with unrelated changes elsewhere in the crate
        // (a 30 % swing of the sensitivity run). The sum runs over k in order, as `Mul`'s
        // does, so the values are the same to the bit.
        let mut s = SMatrix::<f64, ND, NA>::zeros();
        for c in 0..NA {
            for r in 0..ND {
                let mut acc = ja[(r, 0)] * z.s[(0, c)];
                for q in 1..ND {
                    acc += ja[(r, q)] * z.s[(q, c)];
                }
                s[(r, c)] = acc;
            }
        }
        // The constant columns get the direct forcing ∂f/∂X_C.
        for c in ND..NA {
            for r in 0..ND {
                s[(r, c)] += ja[(r, c)];
            }
        }
        Augmented {
            x: SVector::from(f),
            s,
        }
    }

    /// One RK4 step from `t0` (kinematics `k0`) to `t1`; returns the kinematics at `t1`. A
    /// step longer than the model's [`AlignmentModel::max_step`] is taken as that many
    /// equal steps.
    #[inline]
    pub fn step(&self, z: &mut Augmented<ND, NA>, k0: &Kinematics, t0: f64, t1: f64) -> Kinematics {
        let n = split(self.model, t1 - t0);
        if n == 1 {
            return self.single(z, k0, t0, t1);
        }
        let h = (t1 - t0) / n as f64;
        let mut kin = *k0;
        for i in 0..n {
            let a = t0 + i as f64 * h;
            let b = if i + 1 == n { t1 } else { a + h };
            kin = self.single(z, &kin, a, b);
        }
        kin
    }

    #[inline]
    fn single(&self, z: &mut Augmented<ND, NA>, k0: &Kinematics, t0: f64, t1: f64) -> Kinematics {
        let h = t1 - t0;
        let tt = self.model.turntable();
        let km = match self.midpoint {
            Midpoint::Exact => tt.at(t0 + 0.5 * h),
            // From the start (no drift: the end point is computed exactly).
            Midpoint::AngleAddition => tt.near(k0, tt.profile().azimuth(t0), t0 + 0.5 * h),
        };
        let k1 = tt.at(t1);
        let d1 = self.derivative(z, k0);
        let d2 = self.derivative(&z.axpy(&d1, 0.5 * h), &km);
        let d3 = self.derivative(&z.axpy(&d2, 0.5 * h), &km);
        let d4 = self.derivative(&z.axpy(&d3, h), &k1);
        let w = h / 6.0;
        z.x += (d1.x + (d2.x + d3.x) * 2.0 + d4.x) * w;
        z.s += (d1.s + (d2.s + d3.s) * 2.0 + d4.s) * w;
        k1
    }

    /// `substeps` equal steps from `t0` to `t1` (the last ends exactly at `t1`); returns the
    /// kinematics at `t1`.
    pub fn advance(
        &self,
        z: &mut Augmented<ND, NA>,
        k0: &Kinematics,
        t0: f64,
        t1: f64,
        substeps: usize,
    ) -> Kinematics {
        let n = substeps.max(1);
        let dt = (t1 - t0) / n as f64;
        let mut kin = *k0;
        for k in 0..n {
            let a = t0 + k as f64 * dt;
            let b = if k + 1 == n {
                t1
            } else {
                t0 + (k + 1) as f64 * dt
            };
            kin = self.step(z, &kin, a, b);
        }
        kin
    }

    /// The full S = ∂X_D/∂X(0) (ND × NX) of z: the active columns in place, zeros elsewhere.
    #[must_use]
    pub fn state_sensitivity(z: &Augmented<ND, NA>) -> SMatrix<f64, ND, NX> {
        let mut s = SMatrix::<f64, ND, NX>::zeros();
        for (c, &p) in M::ACTIVE.iter().enumerate() {
            s.set_column(p, &z.s.column(c));
        }
        s
    }

    /// h and Σ (Eq. 25) at z.
    #[inline]
    #[must_use]
    pub fn output(
        &self,
        z: &Augmented<ND, NA>,
        k: &Kinematics,
    ) -> ([f64; NY], SMatrix<f64, NY, NX>) {
        let full = self.full(z);
        let y = self.model.outputs(&full, k);
        let jac = self.model.output_jacobian(&full, k);
        (y, self.output_sensitivity(&jac, z))
    }

    /// Σ = [0 | ∂h/∂X_C] + (∂h/∂X_D) S from the output Jacobian `jac` at z.
    #[inline]
    #[must_use]
    pub fn output_sensitivity(
        &self,
        jac: &SMatrix<f64, NY, NX>,
        z: &Augmented<ND, NA>,
    ) -> SMatrix<f64, NY, NX> {
        let hx = SMatrix::<f64, NY, ND>::from_fn(|i, j| jac[(i, M::DYNAMIC[j])]);
        let through_state = hx * z.s;
        let mut sigma = *jac;
        for &p in &M::DYNAMIC {
            sigma.column_mut(p).fill(0.0);
        }
        for (c, &p) in M::ACTIVE.iter().enumerate() {
            let mut col = sigma.column_mut(p);
            col += through_state.column(c);
        }
        sigma
    }
}

/// The dynamic states at the end of a step and their Jacobian with respect to the full
/// state at its start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepSensitivity<const NX: usize, const ND: usize> {
    /// The dynamic states at the end of the step, in the order of [`AlignmentModel::DYNAMIC`].
    pub x: [f64; ND],
    /// ∂X_D(t1)/∂X(t0), ND × NX: the transition block in the dynamic columns, the
    /// sensitivity to the constants accumulated over the step in the others.
    pub jacobian: SMatrix<f64, ND, NX>,
}

/// Propagate the full state `x` from `t0` to `t1` with `substeps` equal RK4 steps (0 is
/// taken as 1), returning the dynamic states at `t1` and ∂X_D(t1)/∂X(t0).
#[must_use]
pub fn propagate_step<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
    model: &M,
    x: &[f64; NX],
    t0: f64,
    t1: f64,
    substeps: usize,
) -> StepSensitivity<NX, ND>
where
    M: AlignmentModel<NX, NY, ND, NA>,
{
    let p = Propagator::new(model, x, Midpoint::Exact);
    let mut z = p.initial();
    let k0 = model.turntable().at(t0);
    p.advance(&mut z, &k0, t0, t1, substeps);
    StepSensitivity {
        x: z.x.into(),
        jacobian: Propagator::<M, NX, NY, ND, NA>::state_sensitivity(&z),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gauss_markov::PrintedGaussMarkov;
    use crate::printed::Printed;
    use crate::units::{ARCMIN, DEG, DEG_PER_H};
    use crate::{RotationProfile, Site};
    use nalgebra::{Const, U1};
    use num_dual::DualSVec64;
    use proptest::prelude::*;

    /// The reference: forward-mode differentiation of the generic RK4 steps.
    fn propagate_step_dual<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        model: &M,
        x: &[f64; NX],
        t0: f64,
        t1: f64,
        n: usize,
    ) -> StepSensitivity<NX, ND>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let dt = (t1 - t0) / n as f64;
        let mut xd: [DualSVec64<NX>; NX] =
            std::array::from_fn(|i| DualSVec64::<NX>::from_re(x[i]).derivative(i));
        for k in 0..n {
            rk4_step(model, &mut xd, t0 + k as f64 * dt, dt);
        }
        let mut jacobian = SMatrix::<f64, ND, NX>::zeros();
        for (i, &p) in M::DYNAMIC.iter().enumerate() {
            let eps = xd[p].eps.unwrap_generic(Const::<NX>, U1);
            for j in 0..NX {
                jacobian[(i, j)] = eps[j];
            }
        }
        StepSensitivity {
            x: std::array::from_fn(|i| xd[M::DYNAMIC[i]].re),
            jacobian,
        }
    }

    fn assert_close<const NX: usize, const ND: usize>(
        a: &StepSensitivity<NX, ND>,
        b: &StepSensitivity<NX, ND>,
    ) -> Result<(), TestCaseError> {
        for (u, v) in a.x.iter().zip(&b.x) {
            prop_assert!((u - v).abs() <= 1e-12 * v.abs().max(1e-6), "{u} vs {v}");
        }
        for j in 0..NX {
            let scale = (0..ND)
                .map(|i| b.jacobian[(i, j)].abs())
                .fold(1e-12, f64::max);
            for i in 0..ND {
                let d = (a.jacobian[(i, j)] - b.jacobian[(i, j)]).abs();
                prop_assert!(d <= 1e-12 * scale, "({i}, {j}): {d:e} of {scale:e}");
            }
        }
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]

        /// The variational integration equals the AD of the RK4 steps, for the printed model
        /// and for the Gauss-Markov one: the same arithmetic in a different order, so
        /// agreement to round-off (1e-12 relative to each column's size).
        #[test]
        fn variational_equals_differentiated_rk4(
            lat in -1.4..1.4f64,
            t0 in 0.0..300.0f64,
            dt in 0.1..2.0f64,
            n in 1usize..4,
            phi in proptest::array::uniform3(-30.0..30.0f64),
            tau in 60.0..7200.0f64,
        ) {
            let site = Site::new(lat).unwrap();
            let profile = RotationProfile::scheme_ii();
            let mut x = [0.0; 15];
            for i in 0..3 {
                x[i] = phi[i] * ARCMIN;
            }
            x[4] = 1e-4;
            x[7] = 0.05 * DEG_PER_H;
            x[10] = 0.01 * DEG;
            x[13] = -0.01 * DEG;
            let m = Printed::new(&site, &profile);
            assert_close(&propagate_step(&m, &x, t0, t0 + dt, n), &propagate_step_dual(&m, &x, t0, t0 + dt, n))?;
            let g = PrintedGaussMarkov::new(&site, &profile, tau);
            let xg: [f64; 18] = std::array::from_fn(|i| if i < 15 { x[i] } else { 0.1 * DEG_PER_H });
            assert_close(&propagate_step(&g, &xg, t0, t0 + dt, n), &propagate_step_dual(&g, &xg, t0, t0 + dt, n))?;
        }
    }

    /// The state column of the augmented integration is the plain RK4 of the state.
    #[test]
    fn augmented_state_is_the_plain_rk4() {
        let site = Site::new(0.7).unwrap();
        let profile = RotationProfile::scheme_ii();
        let m = Printed::new(&site, &profile);
        let mut x = [0.0; 15];
        x[1] = 0.01;
        x[7] = 1e-7;
        let step = propagate_step(&m, &x, 10.0, 10.5, 1);
        let mut y = x;
        rk4_step(&m, &mut y, 10.0, 0.5);
        assert_eq!(step.x, [y[0], y[1], y[2]]);
    }
}
