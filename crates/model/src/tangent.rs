//! The Jacobians $F = \partial f/\partial X$ and $H = \partial h/\partial X$ of the printed
//! model in closed form, for the hot loops.
//!
//! The model crate derives F and H by forward-mode automatic differentiation: 15-component
//! dual numbers carried through every operation of f and h, at every RK4 stage. The closed
//! forms below are a dozen products, so the integrator uses them; the property test
//! `matches_automatic_jacobians` pins them to the automatic linearisation of
//! [`crate::AlignmentModel::linearize`] at random points
//! and random kinematics, so they cannot drift from f and h unnoticed.
//!
//! With $W = \Omega\cos L$, $V = \omega + \Omega\sin L$, $s = \sin A_t$, $c = \cos A_t$
//! (Eqs. 9, 10, 12; rows φx, φy, φz):
//!
//! $$ \frac{\partial f}{\partial x} = \begin{bmatrix} 0 & sW & V \\
//!    -sW & -\Delta_{oy} sW + \Delta_{sy} cW & cW \\ -V & cW & 0 \end{bmatrix} $$
//!
//! and the only non-zero coefficient columns, all in the φy row (Eq. 12):
//!
//! $$ \frac{\partial\dot\varphi_y}{\partial k_y} = -\Delta_{oy} cW + V - \Delta_{sy} sW,\quad
//!    \frac{\partial\dot\varphi_y}{\partial k_{g0y}} = 1,\quad
//!    \frac{\partial\dot\varphi_y}{\partial\Delta_{sy}} = \varphi_y cW - (1 + k_y) sW,\quad
//!    \frac{\partial\dot\varphi_y}{\partial\Delta_{oy}} = -(1 + k_y) cW - \varphi_y sW. $$
//!
//! For the outputs (Eqs. 14, 16), with $g = \varphi_y cW - sW$:
//!
//! $$ \frac{\partial\Delta I_x}{\partial(\varphi_y, \varphi_z, k_x, k_{g0x}, \Delta_{sx},
//!    \Delta_{ox})} = \big((1+k_x)(sW - \Delta_{ox} cW),\ V,\
//!    cW + \varphi_y sW + \Delta_{sx} V - \Delta_{ox} g,\ 1,\ (1+k_x)V,\ -(1+k_x) g\big) $$
//!
//! $$ \frac{\partial\Delta I_z}{\partial(\varphi_x, \varphi_y, k_z, k_{g0z}, \Delta_{sz},
//!    \Delta_{oz})} = \big(-V,\ (1+k_z)cW + \Delta_{sz} sW,\
//!    \Delta_{sz} cW - \Delta_{oz} V + \varphi_y cW - sW,\ 1,\ (1+k_z)cW + \varphi_y sW,\
//!    -(1+k_z)V\big) $$
//!
//! Every other entry is exactly zero. Two structural facts follow that the rest of the crate
//! relies on only through these matrices: the coefficients enter the dynamics through
//! $(k_y, k_{g0y}, \Delta_{sy}, \Delta_{oy})$ alone, and each output sees its own gyro's
//! coefficients directly and the Y gyro's only through the misalignments.

use crate::Kinematics;
use crate::printed::{N_ACTIVE, N_DYNAMIC, N_OUTPUTS, N_STATES};
use crate::state::State;
use nalgebra::{Matrix3, SMatrix};

// Positions: the printed model's state order is the catalogue's (`State as usize`), checked by
// `printed_order_is_the_catalogue_order` below.

/// The coefficients that appear in f (Eq. 12); every other coefficient column of
/// $\partial f/\partial a$ is identically zero.
pub const FORCING_COEFFICIENTS: [State; 4] = [State::KY, State::Kg0Y, State::DSy, State::DOy];

/// The compact dynamics tangent: $\partial f/\partial x$ (3 × 3) and the
/// [`FORCING_COEFFICIENTS`] columns of $\partial f/\partial a$ (3 × 4), the same entries as
/// [`dynamics_jacobian`] without its structural zeros.
#[inline]
#[must_use]
pub fn dynamics_tangent(
    x: &[f64; N_STATES],
    k: &Kinematics,
) -> (Matrix3<f64>, SMatrix<f64, N_DYNAMIC, 4>) {
    let g = |s: State| x[s as usize];
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    let (phi_y, k_y, d_sy, d_oy) = (g(State::PhiY), g(State::KY), g(State::DSy), g(State::DOy));
    // Rows φx (Eq. 9), φy (Eq. 12), φz (Eq. 10); columns φx, φy, φz.
    let fx = Matrix3::new(0.0, sw, v, -sw, -d_oy * sw + d_sy * cw, cw, -v, cw, 0.0);
    // Only the φy row is forced; columns k_y, kg0_y, Δsy, Δoy.
    let mut fa = SMatrix::<f64, N_DYNAMIC, 4>::zeros();
    fa[(1, 0)] = -d_oy * cw + v - d_sy * sw;
    fa[(1, 1)] = 1.0;
    fa[(1, 2)] = phi_y * cw - (1.0 + k_y) * sw;
    fa[(1, 3)] = -(1.0 + k_y) * cw - phi_y * sw;
    (fx, fa)
}

/// The compact tangent over the active columns (φx, φy, φz, k_y, kg0_y, Δsy, Δoy): 3 × 7.
#[inline]
#[must_use]
pub fn active_tangent(x: &[f64; N_STATES], k: &Kinematics) -> SMatrix<f64, N_DYNAMIC, N_ACTIVE> {
    let g = |s: State| x[s as usize];
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    let (phi_y, k_y, d_sy, d_oy) = (g(State::PhiY), g(State::KY), g(State::DSy), g(State::DOy));
    // The entries of `dynamics_tangent`, laid out in one matrix: columns φx, φy, φz, then
    // k_y, kg0_y, Δsy, Δoy (only the φy row is forced).
    #[rustfmt::skip]
    let m = SMatrix::<f64, N_DYNAMIC, N_ACTIVE>::from_row_slice(&[
        0.0, sw, v, 0.0, 0.0, 0.0, 0.0,
        -sw, -d_oy * sw + d_sy * cw, cw,
        -d_oy * cw + v - d_sy * sw, 1.0, phi_y * cw - (1.0 + k_y) * sw, -(1.0 + k_y) * cw - phi_y * sw,
        -v, cw, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]);
    m
}

/// $F = \partial f/\partial X$ (rows φx, φy, φz; 3 × 15) at `x` and the kinematics `k`.
#[must_use]
pub fn dynamics_jacobian(x: &[f64; N_STATES], k: &Kinematics) -> SMatrix<f64, N_DYNAMIC, N_STATES> {
    let g = |s: State| x[s as usize];
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    let (phi_y, k_y, d_sy, d_oy) = (g(State::PhiY), g(State::KY), g(State::DSy), g(State::DOy));
    let mut f = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
    // Eq. 9: φx' = φz V + φy sW
    f[(0, State::PhiY as usize)] = sw;
    f[(0, State::PhiZ as usize)] = v;
    // Eq. 12
    f[(1, State::PhiX as usize)] = -sw;
    f[(1, State::PhiY as usize)] = -d_oy * sw + d_sy * cw;
    f[(1, State::PhiZ as usize)] = cw;
    f[(1, State::KY as usize)] = -d_oy * cw + v - d_sy * sw;
    f[(1, State::Kg0Y as usize)] = 1.0;
    f[(1, State::DSy as usize)] = phi_y * cw - (1.0 + k_y) * sw;
    f[(1, State::DOy as usize)] = -(1.0 + k_y) * cw - phi_y * sw;
    // Eq. 10: φz' = φy cW − φx V
    f[(2, State::PhiX as usize)] = -v;
    f[(2, State::PhiY as usize)] = cw;
    f
}

/// $H = \partial h/\partial X$ (rows ΔIx, ΔIz; 2 × 15) at `x` and the kinematics `k`.
#[must_use]
pub fn output_jacobian(x: &[f64; N_STATES], k: &Kinematics) -> SMatrix<f64, N_OUTPUTS, N_STATES> {
    let g = |s: State| x[s as usize];
    let sw = k.sin_azimuth * k.horizontal_earth_rate;
    let cw = k.cos_azimuth * k.horizontal_earth_rate;
    let v = k.vertical_rate;
    let phi_y = g(State::PhiY);
    let (k_x, d_sx, d_ox) = (g(State::KX), g(State::DSx), g(State::DOx));
    let (k_z, d_sz, d_oz) = (g(State::KZ), g(State::DSz), g(State::DOz));
    let mut h = SMatrix::<f64, N_OUTPUTS, N_STATES>::zeros();
    // Eq. 14
    let ox_term = phi_y * cw - sw;
    h[(0, State::PhiY as usize)] = (1.0 + k_x) * (sw - d_ox * cw);
    h[(0, State::PhiZ as usize)] = v;
    h[(0, State::KX as usize)] = cw + phi_y * sw + d_sx * v - d_ox * ox_term;
    h[(0, State::Kg0X as usize)] = 1.0;
    h[(0, State::DSx as usize)] = (1.0 + k_x) * v;
    h[(0, State::DOx as usize)] = -(1.0 + k_x) * ox_term;
    // Eq. 16
    h[(1, State::PhiX as usize)] = -v;
    h[(1, State::PhiY as usize)] = (1.0 + k_z) * cw + d_sz * sw;
    h[(1, State::KZ as usize)] = d_sz * cw - d_oz * v + phi_y * cw - sw;
    h[(1, State::Kg0Z as usize)] = 1.0;
    h[(1, State::DSz as usize)] = (1.0 + k_z) * cw + phi_y * sw;
    h[(1, State::DOz as usize)] = -(1.0 + k_z) * v;
    h
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::AlignmentModel;
    use crate::printed::{ACTIVE, Printed, STATES};
    use crate::{RotationProfile, Site};
    use proptest::prelude::*;

    #[test]
    fn printed_order_is_the_catalogue_order() {
        for (i, s) in STATES.iter().enumerate() {
            assert_eq!(*s as usize, i);
        }
        for (c, s) in FORCING_COEFFICIENTS.iter().enumerate() {
            assert_eq!(ACTIVE[N_DYNAMIC + c], *s as usize);
        }
    }

    fn linearize(
        x: &[f64; N_STATES],
        k: &Kinematics,
    ) -> crate::Linearization<N_STATES, N_OUTPUTS, N_DYNAMIC> {
        // The default (automatic) linearisation of the trait: the kinematics are passed in,
        // the turntable is not used.
        let site = Site::new(0.5).unwrap();
        let profile = RotationProfile::scheme_ii();
        Printed::new(&site, &profile).linearize(x, k)
    }

    fn kinematics() -> impl Strategy<Value = Kinematics> {
        // W and V far above their physical sizes: the identity is algebraic, and O(1) terms
        // make every entry large enough that a wrong term could not hide below the tolerance.
        (-10.0..10.0f64, 0.1..1.0f64, -1.0..1.0f64).prop_map(|(a, w, v)| Kinematics {
            sin_azimuth: a.sin(),
            cos_azimuth: a.cos(),
            horizontal_earth_rate: w,
            vertical_rate: v,
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The closed forms equal the forward-mode Jacobians of the model crate. Each entry
        /// is a sum of at most four products of numbers ≤ 1.5 in magnitude, so both ways
        /// agree to a few ulps (≲ 1e-15); 1e-14 absolute leaves margin, while a wrong sign,
        /// factor or missing term would change an entry by a product of random O(0.1-1)
        /// numbers, far above it in any of the 256 cases.
        #[test]
        fn matches_automatic_jacobians(
            xs in proptest::array::uniform15(-0.5..0.5f64),
            k in kinematics(),
        ) {
            let lin = linearize(&xs, &k);
            let (f, h) = (dynamics_jacobian(&xs, &k), output_jacobian(&xs, &k));
            let tol = 1e-14;
            for (ad, ours) in [(lin.df.as_slice(), f.as_slice()), (lin.dh.as_slice(), h.as_slice())] {
                for (a, b) in ad.iter().zip(ours) {
                    prop_assert!((a - b).abs() <= tol, "AD {a} vs closed form {b}");
                }
            }
        }

        /// The compact tangent holds exactly the dense Jacobian's entries, and the dense
        /// Jacobian of the *model* (AD) is exactly zero in every column the compact form
        /// leaves out: the structure the integrator exploits is the model's, not assumed.
        #[test]
        fn compact_tangent_is_the_dense_jacobian_without_structural_zeros(
            xs in proptest::array::uniform15(-0.5..0.5f64),
            k in kinematics(),
        ) {
            let dense = dynamics_jacobian(&xs, &k);
            let ad = linearize(&xs, &k).df;
            let (fx, fa) = dynamics_tangent(&xs, &k);
            for r in 0..N_DYNAMIC {
                for c in 0..N_DYNAMIC {
                    prop_assert_eq!(fx[(r, c)], dense[(r, c)]);
                }
                for (c, s) in FORCING_COEFFICIENTS.iter().enumerate() {
                    prop_assert_eq!(fa[(r, c)], dense[(r, *s as usize)]);
                }
                for s in STATES.iter().filter(|s| !ACTIVE.contains(&(**s as usize))) {
                    prop_assert_eq!(ad[(r, *s as usize)], 0.0, "∂f/∂{} ≠ 0", s.name());
                }
            }
        }
    }
}
