//! The `printed_gauss_markov` model: the printed model with a bias-instability state per gyro.
//!
//! A gyro's bias is not a constant: beside the repeatable part $k_{g0}$ it wanders. Data
//! sheets state that wander as bias instability, modelled here as a first-order Gauss-Markov
//! process per gyro,
//!
//! $$ \dot b_i = -\frac{b_i}{\tau} + w_i, \qquad i \in \{x, y, z\}, $$
//!
//! with correlation time τ (a model parameter) and a white driving noise $w_i$ whose density
//! the noise model sets ($q = 2\sigma_b^2/\tau$ for a stationary 1σ of $\sigma_b$). The
//! wandering part adds to the repeatable one wherever the printed model has $k_{g0}$:
//!
//! $$ \dot\varphi_y = (12) + b_y, \qquad \Delta I_x = (14) + b_x, \qquad
//!    \Delta I_z = (16) + b_z. $$
//!
//! States: the printed model's 15 in the order of Eq. 18, then $b_x, b_y, b_z$; six have
//! dynamics (the misalignments and the three biases). With τ → ∞ and b(0) = 0 the model is
//! the printed one.

use crate::kinematics::{Kinematics, Site, Turntable};
use crate::model::{AlignmentModel, KinematicOps, KinematicScalar, Scalar};
use crate::printed::{self, current_error, misalignment_rate};
use crate::profile::RotationProfile;
use crate::state::{Output, State};
use crate::tangent;
use nalgebra::SMatrix;

/// Number of states: the printed 15 and three bias-instability states.
pub const N_STATES: usize = 18;
/// Number of states with dynamics.
pub const N_DYNAMIC: usize = 6;
/// Number of outputs (the printed model's).
pub const N_OUTPUTS: usize = 2;
/// Sensitivity columns that can be non-zero: the six dynamic states and the four
/// coefficients of Eq. 12.
pub const N_ACTIVE: usize = 10;

const P: usize = printed::N_STATES;

/// The printed states, then b_x, b_y, b_z.
pub const STATES: [State; N_STATES] = {
    let mut states = [State::BX; N_STATES];
    let mut i = 0;
    while i < P {
        states[i] = printed::STATES[i];
        i += 1;
    }
    states[P + 1] = State::BY;
    states[P + 2] = State::BZ;
    states
};

/// The printed model's outputs.
pub const OUTPUTS: [Output; N_OUTPUTS] = printed::OUTPUTS;

/// The misalignments and the three bias states.
pub const DYNAMIC: [usize; N_DYNAMIC] = [0, 1, 2, P, P + 1, P + 2];

/// The dynamic states, then k_y, kg0_y, Δsy, Δoy.
pub const ACTIVE: [usize; N_ACTIVE] = [0, 1, 2, P, P + 1, P + 2, 4, 7, 10, 13];

/// What `alignlab models` says of this model.
pub const DESCRIPTION: &str = "the printed model plus a first-order Gauss-Markov \
                               bias-instability state per gyro (b_x, b_y, b_z; correlation time \
                               bias_correlation_time_s)";

/// The frame in which the equations are taken to hold.
pub const FRAME: &str = printed::FRAME;

/// The printed model with Gauss-Markov bias states.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrintedGaussMarkov<'a> {
    turntable: Turntable<'a>,
    /// 1/τ, 1/s.
    inverse_tau: f64,
}

impl<'a> PrintedGaussMarkov<'a> {
    /// The model of `profile` at `site` with bias correlation time `tau_s` (s, > 0; checked
    /// where the model kind is built, [`crate::ModelKind::printed_gauss_markov`]).
    #[must_use]
    pub fn new(site: &Site, profile: &'a RotationProfile, tau_s: f64) -> Self {
        Self {
            turntable: Turntable::new(site, profile),
            inverse_tau: 1.0 / tau_s,
        }
    }
}

fn printed_part<D: Copy>(x: &[D; N_STATES]) -> [D; P] {
    std::array::from_fn(|i| x[i])
}

impl PrintedGaussMarkov<'_> {
    /// f: the printed rates with b_y added to φy', and the biases' decay (module docs).
    fn bias_rates<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
        &self,
        x: &[D; N_STATES],
        k: &Kinematics<K>,
    ) -> [D; N_DYNAMIC] {
        let [dphi_x, dphi_y, dphi_z] = misalignment_rate(&printed_part(x), k);
        let (bx, by, bz) = (x[P], x[P + 1], x[P + 2]);
        let decay = -self.inverse_tau;
        [
            dphi_x,
            dphi_y + by,
            dphi_z,
            bx * decay,
            by * decay,
            bz * decay,
        ]
    }
}

/// h: the printed currents with b_x and b_z added.
fn bias_outputs<D: Scalar + KinematicOps<K>, K: KinematicScalar>(
    x: &[D; N_STATES],
    k: &Kinematics<K>,
) -> [D; N_OUTPUTS] {
    let [d_ix, d_iz] = current_error(&printed_part(x), k);
    [d_ix + x[P], d_iz + x[P + 2]]
}

impl AlignmentModel<N_STATES, N_OUTPUTS, N_DYNAMIC, N_ACTIVE> for PrintedGaussMarkov<'_> {
    const STATES: [State; N_STATES] = STATES;
    const OUTPUTS: [Output; N_OUTPUTS] = OUTPUTS;
    const DYNAMIC: [usize; N_DYNAMIC] = DYNAMIC;
    const ACTIVE: [usize; N_ACTIVE] = ACTIVE;

    fn turntable(&self) -> Turntable<'_> {
        self.turntable
    }

    fn rates<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_DYNAMIC] {
        self.bias_rates(x, k)
    }

    fn outputs<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics) -> [D; N_OUTPUTS] {
        bias_outputs(x, k)
    }

    fn rates_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_DYNAMIC] {
        self.bias_rates(x, k)
    }

    fn outputs_at<D: Scalar>(&self, x: &[D; N_STATES], k: &Kinematics<D>) -> [D; N_OUTPUTS] {
        bias_outputs(x, k)
    }

    fn dynamics_jacobian(
        &self,
        x: &[f64; N_STATES],
        k: &Kinematics,
    ) -> SMatrix<f64, N_DYNAMIC, N_STATES> {
        let base = tangent::dynamics_jacobian(&printed_part(x), k);
        let mut f = SMatrix::<f64, N_DYNAMIC, N_STATES>::zeros();
        f.fixed_view_mut::<3, P>(0, 0).copy_from(&base);
        f[(1, P + 1)] = 1.0;
        for i in 0..3 {
            f[(3 + i, P + i)] = -self.inverse_tau;
        }
        f
    }

    fn output_jacobian(
        &self,
        x: &[f64; N_STATES],
        k: &Kinematics,
    ) -> SMatrix<f64, N_OUTPUTS, N_STATES> {
        let base = tangent::output_jacobian(&printed_part(x), k);
        let mut h = SMatrix::<f64, N_OUTPUTS, N_STATES>::zeros();
        h.fixed_view_mut::<N_OUTPUTS, P>(0, 0).copy_from(&base);
        h[(0, P)] = 1.0;
        h[(1, P + 2)] = 1.0;
        h
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::printed::Printed;
    use proptest::prelude::*;

    fn kinematics() -> impl Strategy<Value = Kinematics> {
        (-10.0..10.0f64, 0.1..1.0f64, -1.0..1.0f64).prop_map(|(a, w, v)| Kinematics {
            sin_azimuth: a.sin(),
            cos_azimuth: a.cos(),
            horizontal_earth_rate: w,
            vertical_rate: v,
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// The closed-form Jacobians equal the automatic ones (entries are sums of a few
        /// O(1) products: agreement to a few ulps; 1e-14 absolute leaves margin).
        #[test]
        fn closed_forms_match_automatic_jacobians(
            base in proptest::array::uniform15(-0.5..0.5f64),
            b in proptest::array::uniform3(-0.5..0.5f64),
            tau in 1.0..1e4f64,
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let m = PrintedGaussMarkov::new(&site, &profile, tau);
            let x: [f64; N_STATES] = std::array::from_fn(|i| if i < P { base[i] } else { b[i - P] });
            let lin = m.linearize(&x, &k);
            let (f, h) = (m.dynamics_jacobian(&x, &k), m.output_jacobian(&x, &k));
            for (a, c) in lin.df.iter().zip(f.iter()).chain(lin.dh.iter().zip(h.iter())) {
                prop_assert!((a - c).abs() <= 1e-14, "AD {a} vs closed form {c}");
            }
            // Every column outside ACTIVE is zero in ∂f/∂X.
            for j in (0..N_STATES).filter(|j| !ACTIVE.contains(j)) {
                for i in 0..N_DYNAMIC {
                    prop_assert_eq!(lin.df[(i, j)], 0.0);
                }
            }
        }

        /// With zero bias states the model is the printed one, exactly.
        #[test]
        fn zero_biases_give_the_printed_model(
            base in proptest::array::uniform15(-0.5..0.5f64),
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let m = PrintedGaussMarkov::new(&site, &profile, 600.0);
            let p = Printed::new(&site, &profile);
            let x: [f64; N_STATES] = std::array::from_fn(|i| if i < P { base[i] } else { 0.0 });
            let r = m.rates(&x, &k);
            prop_assert_eq!(&r[..3], &p.rates(&base, &k)[..]);
            prop_assert_eq!(&r[3..], &[0.0; 3][..]);
            prop_assert_eq!(m.outputs(&x, &k), p.outputs(&base, &k));
        }
    }
}
