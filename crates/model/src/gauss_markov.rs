//! Gauss-Markov bias-instability states over any model: [`WithGaussMarkovBias`], and its
//! instances `printed_gauss_markov`, `levelled_gauss_markov` and `caged_gauss_markov`.
//!
//! A gyro's bias is not a constant: beside the repeatable part $k_{g0}$ it wanders. Data
//! sheets state that wander as bias instability, modelled here as a first-order Gauss-Markov
//! process per gyro,
//!
//! $$ \dot b_i = -\frac{b_i}{\tau} + w_i, \qquad i \in \{x, y, z\}, \quad (G1) $$
//!
//! with correlation time τ (a model parameter) and a white driving noise $w_i$ whose density
//! the noise model sets ($q = 2\sigma_b^2/\tau$ for a stationary 1σ of $\sigma_b$, Eq. N2).
//!
//! # Where the wandering part enters
//! Physically $b_i$ is a part of gyro i's bias: whatever the gyro's output error is made of,
//! its bias is $k_{g0i} + b_i$. So the augmented model is the base model with the bias
//! replaced by the sum, and nothing else changed:
//!
//! $$ f_{GM}(X, b) = \big(f(X|_{k_{g0} \to k_{g0} + b}),\ -b/\tau\big), \qquad
//!    h_{GM}(X, b) = h(X|_{k_{g0} \to k_{g0} + b}). \quad (G2) $$
//!
//! This needs no equation of the base model to be copied: every model of the interface
//! that carries $k_{g0x}, k_{g0y}, k_{g0z}$ gets the bias states the same way, with the sign
//! and the place the base model gives its bias. For the printed model (G2) is
//! $\dot\varphi_y = (12) + b_y$, $\Delta I_x = (14) + b_x$, $\Delta I_z = (16) + b_z$; for
//! the levelled and caged mechanisations the azimuth servo loop turns the platform against
//! the Y-gyro's output error, so $\dot\varphi_y = (L2) - b_y$, and the currents carry
//! $+b_x$, $+b_z$ (L3, L4, C3, C4).
//!
//! By the chain rule the Jacobians of (G2) are the base model's at the substituted point,
//! with the columns of $b_i$ equal to the columns of $k_{g0i}$ (and $-1/\tau$ on the
//! diagonal of the bias rows). The wrapper builds them from the base model's Jacobians, so
//! a base with closed forms (printed, [`crate::tangent`]) keeps them; property tests pin the
//! assembled Jacobians to automatic differentiation of (G2).
//!
//! The relabelling (M9) leaves the biases unchanged, so a model invariant under it stays
//! invariant with the bias states.
//!
//! States: the base model's, then $b_x, b_y, b_z$; the base's dynamic states and the three
//! biases have dynamics. With τ → ∞ and b(0) = 0 each model is its base.

use crate::caged::{self, Caged};
use crate::kinematics::{Kinematics, Site, Turntable};
use crate::levelled::{self, Levelled};
use crate::model::{AlignmentModel, Scalar};
use crate::printed::{self, Printed};
use crate::profile::RotationProfile;
use crate::state::{Output, State};
use nalgebra::SMatrix;

/// Number of bias-instability states added to a base model.
pub const N_BIAS: usize = 3;

/// The bias states, in the order they follow the base model's states.
pub const BIAS_STATES: [State; N_BIAS] = [State::BX, State::BY, State::BZ];

/// The base model's states, then b_x, b_y, b_z (`N` = `B` + 3, checked at compile time).
#[must_use]
pub const fn augmented_states<const B: usize, const N: usize>(base: [State; B]) -> [State; N] {
    assert!(
        N == B + N_BIAS,
        "a Gauss-Markov model has three states more than its base"
    );
    let mut states = [State::BX; N];
    let mut i = 0;
    while i < B {
        states[i] = base[i];
        i += 1;
    }
    states[B + 1] = State::BY;
    states[B + 2] = State::BZ;
    states
}

/// The base model's dynamic positions, then the three biases (at `b`, `b + 1`, `b + 2`).
#[must_use]
pub const fn augmented_dynamic<const BD: usize, const ND: usize>(
    base: [usize; BD],
    b: usize,
) -> [usize; ND] {
    assert!(ND == BD + N_BIAS, "three more dynamic states than the base");
    let mut out = [0; ND];
    let mut i = 0;
    while i < BD {
        out[i] = base[i];
        i += 1;
    }
    out[BD] = b;
    out[BD + 1] = b + 1;
    out[BD + 2] = b + 2;
    out
}

/// The active columns: the base's dynamic states, the biases, then the base's active
/// constants (its `ACTIVE` after its `BD` dynamic entries). The bias columns of ∂f/∂X are
/// the k_g0 columns, which are active exactly when the base's are: b_i is listed either way,
/// since its own decay makes it a dynamic state.
#[must_use]
pub const fn augmented_active<const BD: usize, const BA: usize, const NA: usize>(
    dynamic: [usize; BD],
    active: [usize; BA],
    b: usize,
) -> [usize; NA] {
    assert!(NA == BA + N_BIAS, "three more active columns than the base");
    let mut out = [0; NA];
    let mut i = 0;
    while i < BD {
        out[i] = dynamic[i];
        i += 1;
    }
    out[BD] = b;
    out[BD + 1] = b + 1;
    out[BD + 2] = b + 2;
    let mut j = BD;
    while j < BA {
        out[j + N_BIAS] = active[j];
        j += 1;
    }
    out
}

/// The positions of k_g0x, k_g0y, k_g0z in `states` (a compile-time error if one is absent).
#[must_use]
pub const fn bias_positions<const B: usize>(states: [State; B]) -> [usize; N_BIAS] {
    let wanted = [State::Kg0X, State::Kg0Y, State::Kg0Z];
    let mut out = [usize::MAX; N_BIAS];
    let mut w = 0;
    while w < N_BIAS {
        let mut i = 0;
        while i < B {
            if states[i] as usize == wanted[w] as usize {
                out[w] = i;
            }
            i += 1;
        }
        assert!(
            out[w] != usize::MAX,
            "the base model must carry kg0_x, kg0_y, kg0_z"
        );
        w += 1;
    }
    out
}

/// A base model with a first-order Gauss-Markov bias-instability state per gyro (G1, G2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WithGaussMarkovBias<M> {
    base: M,
    /// 1/τ, 1/s.
    inverse_tau: f64,
}

impl<M> WithGaussMarkovBias<M> {
    /// `base` with bias states of correlation time `tau_s` (s, > 0; checked where the model
    /// kind is built, [`crate::ModelKind::with_bias_states`]).
    #[must_use]
    pub fn over(base: M, tau_s: f64) -> Self {
        Self {
            base,
            inverse_tau: 1.0 / tau_s,
        }
    }

    /// The base model.
    #[must_use]
    pub fn base(&self) -> &M {
        &self.base
    }

    /// The base model's state at `x`: its own states with k_g0 replaced by k_g0 + b (G2).
    #[inline]
    fn base_state<D: Scalar, const B: usize, const N: usize>(
        x: &[D; N],
        kg0: [usize; N_BIAS],
    ) -> [D; B] {
        let mut xb: [D; B] = std::array::from_fn(|i| x[i]);
        for (i, &p) in kg0.iter().enumerate() {
            xb[p] += x[B + i];
        }
        xb
    }

    /// f (G2): the base rates, then the biases' decay.
    #[inline]
    fn with_decay<D: Scalar, const BD: usize, const ND: usize, const N: usize>(
        &self,
        base_rates: [D; BD],
        x: &[D; N],
    ) -> [D; ND] {
        let b = N - N_BIAS;
        let decay = -self.inverse_tau;
        std::array::from_fn(|i| {
            if i < BD {
                base_rates[i]
            } else {
                x[b + i - BD] * decay
            }
        })
    }

    /// ∂f/∂X from the base's ∂f/∂X at the substituted point (module docs).
    #[inline]
    fn assemble_dynamics<const B: usize, const BD: usize, const N: usize, const ND: usize>(
        &self,
        base: &SMatrix<f64, BD, B>,
        kg0: [usize; N_BIAS],
    ) -> SMatrix<f64, ND, N> {
        let mut f = SMatrix::<f64, ND, N>::zeros();
        f.fixed_view_mut::<BD, B>(0, 0).copy_from(base);
        for (i, &p) in kg0.iter().enumerate() {
            for r in 0..BD {
                f[(r, B + i)] = base[(r, p)];
            }
            f[(BD + i, B + i)] = -self.inverse_tau;
        }
        f
    }
}

/// ∂h/∂X from the base's ∂h/∂X at the substituted point (module docs).
#[inline]
fn assemble_outputs<const B: usize, const NY: usize, const N: usize>(
    base: &SMatrix<f64, NY, B>,
    kg0: [usize; N_BIAS],
) -> SMatrix<f64, NY, N> {
    let mut h = SMatrix::<f64, NY, N>::zeros();
    h.fixed_view_mut::<NY, B>(0, 0).copy_from(base);
    for (i, &p) in kg0.iter().enumerate() {
        for r in 0..NY {
            h[(r, B + i)] = base[(r, p)];
        }
    }
    h
}

/// The printed model with Gauss-Markov bias states (`printed_gauss_markov`).
pub type PrintedGaussMarkov<'a> = WithGaussMarkovBias<Printed<'a>>;
/// The levelled mechanisation with Gauss-Markov bias states (`levelled_gauss_markov`).
pub type LevelledGaussMarkov<'a> = WithGaussMarkovBias<Levelled<'a>>;
/// The caged mechanisation with Gauss-Markov bias states (`caged_gauss_markov`).
pub type CagedGaussMarkov<'a> = WithGaussMarkovBias<Caged<'a>>;

/// The interface for one base model: sizes from the base module's constants, every method
/// delegating to the generic construction above (no equation is written here).
macro_rules! gauss_markov_model {
    ($base:ident, $module:ident, $sizes:ident, $description:expr) => {
        impl<'a> WithGaussMarkovBias<$base<'a>> {
            #[doc = concat!("The `", stringify!($module), "_gauss_markov` model of `profile` at `site` with bias correlation time `tau_s` (s, > 0).")]
            #[must_use]
            pub fn new(site: &Site, profile: &'a RotationProfile, tau_s: f64) -> Self {
                Self::over($base::new(site, profile), tau_s)
            }
        }

        #[doc = concat!("Sizes, state lists and description of `", stringify!($module), "_gauss_markov`.")]
        pub mod $sizes {
            use super::*;
            /// Number of states: the base's and three bias-instability states.
            pub const N_STATES: usize = $module::N_STATES + N_BIAS;
            /// Number of states with dynamics.
            pub const N_DYNAMIC: usize = $module::N_DYNAMIC + N_BIAS;
            /// Number of outputs (the base's).
            pub const N_OUTPUTS: usize = $module::N_OUTPUTS;
            /// Sensitivity columns that can be non-zero.
            pub const N_ACTIVE: usize = $module::N_ACTIVE + N_BIAS;
            /// The base's states, then b_x, b_y, b_z.
            pub const STATES: [State; N_STATES] = augmented_states($module::STATES);
            /// The base's outputs.
            pub const OUTPUTS: [Output; N_OUTPUTS] = $module::OUTPUTS;
            /// The base's dynamic states and the three biases.
            pub const DYNAMIC: [usize; N_DYNAMIC] =
                augmented_dynamic($module::DYNAMIC, $module::N_STATES);
            /// The dynamic states, then the base's active constants.
            pub const ACTIVE: [usize; N_ACTIVE] =
                augmented_active($module::DYNAMIC, $module::ACTIVE, $module::N_STATES);
            /// Where the biases add (k_g0x, k_g0y, k_g0z in the base's states).
            pub const KG0: [usize; N_BIAS] = bias_positions($module::STATES);
            /// What `alignlab models` says of this model.
            pub const DESCRIPTION: &str = $description;
            /// The frame in which the equations hold (the base's).
            pub const FRAME: &str = $module::FRAME;
        }

        impl<'a>
            AlignmentModel<
                { $module::N_STATES + N_BIAS },
                { $module::N_OUTPUTS },
                { $module::N_DYNAMIC + N_BIAS },
                { $module::N_ACTIVE + N_BIAS },
            > for WithGaussMarkovBias<$base<'a>>
        {
            const STATES: [State; $module::N_STATES + N_BIAS] = augmented_states($module::STATES);
            const OUTPUTS: [Output; $module::N_OUTPUTS] = $module::OUTPUTS;
            const DYNAMIC: [usize; $module::N_DYNAMIC + N_BIAS] =
                augmented_dynamic($module::DYNAMIC, $module::N_STATES);
            const ACTIVE: [usize; $module::N_ACTIVE + N_BIAS] =
                augmented_active($module::DYNAMIC, $module::ACTIVE, $module::N_STATES);

            #[inline]
            fn turntable(&self) -> Turntable<'_> {
                self.base.turntable()
            }

            #[inline]
            fn rates<D: Scalar>(
                &self,
                x: &[D; $module::N_STATES + N_BIAS],
                k: &Kinematics,
            ) -> [D; $module::N_DYNAMIC + N_BIAS] {
                let xb: [D; $module::N_STATES] = Self::base_state(x, $sizes::KG0);
                self.with_decay(self.base.rates(&xb, k), x)
            }

            #[inline]
            fn outputs<D: Scalar>(
                &self,
                x: &[D; $module::N_STATES + N_BIAS],
                k: &Kinematics,
            ) -> [D; $module::N_OUTPUTS] {
                let xb: [D; $module::N_STATES] = Self::base_state(x, $sizes::KG0);
                self.base.outputs(&xb, k)
            }

            #[inline]
            fn rates_at<D: Scalar>(
                &self,
                x: &[D; $module::N_STATES + N_BIAS],
                k: &Kinematics<D>,
            ) -> [D; $module::N_DYNAMIC + N_BIAS] {
                let xb: [D; $module::N_STATES] = Self::base_state(x, $sizes::KG0);
                self.with_decay(self.base.rates_at(&xb, k), x)
            }

            #[inline]
            fn outputs_at<D: Scalar>(
                &self,
                x: &[D; $module::N_STATES + N_BIAS],
                k: &Kinematics<D>,
            ) -> [D; $module::N_OUTPUTS] {
                let xb: [D; $module::N_STATES] = Self::base_state(x, $sizes::KG0);
                self.base.outputs_at(&xb, k)
            }

            #[inline]
            fn dynamics_jacobian(
                &self,
                x: &[f64; $module::N_STATES + N_BIAS],
                k: &Kinematics,
            ) -> SMatrix<f64, { $module::N_DYNAMIC + N_BIAS }, { $module::N_STATES + N_BIAS }> {
                let kg0 = $sizes::KG0;
                let xb: [f64; $module::N_STATES] = Self::base_state(x, kg0);
                self.assemble_dynamics(&self.base.dynamics_jacobian(&xb, k), kg0)
            }

            #[inline]
            fn output_jacobian(
                &self,
                x: &[f64; $module::N_STATES + N_BIAS],
                k: &Kinematics,
            ) -> SMatrix<f64, { $module::N_OUTPUTS }, { $module::N_STATES + N_BIAS }> {
                let kg0 = $sizes::KG0;
                let xb: [f64; $module::N_STATES] = Self::base_state(x, kg0);
                assemble_outputs(&self.base.output_jacobian(&xb, k), kg0)
            }
        }
    };
}

gauss_markov_model!(
    Printed,
    printed,
    on_printed,
    "the printed model plus a first-order Gauss-Markov bias-instability state per gyro (b_x, \
     b_y, b_z added to kg0_x, kg0_y, kg0_z; correlation time bias_correlation_time_s)"
);
gauss_markov_model!(
    Levelled,
    levelled,
    on_levelled,
    "the levelled mechanisation plus a first-order Gauss-Markov bias-instability state per \
     gyro (b_x, b_y, b_z added to kg0_x, kg0_y, kg0_z; correlation time \
     bias_correlation_time_s)"
);
gauss_markov_model!(
    Caged,
    caged,
    on_caged,
    "the caged mechanisation plus a first-order Gauss-Markov bias-instability state per gyro \
     (b_x, b_y, b_z added to kg0_x, kg0_y, kg0_z; correlation time bias_correlation_time_s)"
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::printed::{current_error, misalignment_rate};
    use proptest::prelude::*;

    fn kinematics() -> impl Strategy<Value = Kinematics> {
        (-10.0..10.0f64, 0.1..1.0f64, -1.0..1.0f64).prop_map(|(a, w, v)| Kinematics {
            sin_azimuth: a.sin(),
            cos_azimuth: a.cos(),
            horizontal_earth_rate: w,
            vertical_rate: v,
        })
    }

    /// The closed-form (assembled) Jacobians of any instance against the automatic ones
    /// of (G2), and every column outside ACTIVE zero in ∂f/∂X.
    fn check_jacobians<M, const NX: usize, const NY: usize, const ND: usize, const NA: usize>(
        m: &M,
        x: &[f64; NX],
        k: &Kinematics,
    ) -> Result<(), TestCaseError>
    where
        M: AlignmentModel<NX, NY, ND, NA>,
    {
        let lin = m.linearize(x, k);
        let (f, h) = (m.dynamics_jacobian(x, k), m.output_jacobian(x, k));
        for (a, c) in lin
            .df
            .iter()
            .zip(f.iter())
            .chain(lin.dh.iter().zip(h.iter()))
        {
            prop_assert!((a - c).abs() <= 1e-14, "AD {a} vs assembled {c}");
        }
        for j in (0..NX).filter(|j| !M::ACTIVE.contains(j)) {
            for i in 0..ND {
                prop_assert_eq!(lin.df[(i, j)], 0.0);
            }
        }
        Ok(())
    }

    #[test]
    fn sizes_and_orders() {
        assert_eq!(on_printed::STATES[15..], BIAS_STATES);
        assert_eq!(on_printed::STATES[..15], crate::printed::STATES);
        assert_eq!(on_printed::DYNAMIC, [0, 1, 2, 15, 16, 17]);
        assert_eq!(on_printed::ACTIVE, [0, 1, 2, 15, 16, 17, 4, 7, 10, 13]);
        assert_eq!(on_levelled::DYNAMIC, [1, 15, 16, 17]);
        assert_eq!(on_levelled::ACTIVE, [1, 15, 16, 17, 0, 2, 4, 7, 10, 13]);
        assert_eq!(on_caged::DYNAMIC, [0, 1, 2, 15, 16, 17]);
        assert_eq!(on_caged::ACTIVE, [0, 1, 2, 15, 16, 17, 4, 7, 10, 13]);
        assert_eq!(on_printed::KG0, [6, 7, 8]);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        /// The assembled Jacobians equal the automatic ones for every instance (entries
        /// are sums of a few O(1) products: agreement to a few ulps; 1e-14 absolute leaves
        /// margin).
        #[test]
        fn assembled_jacobians_match_automatic_ones(
            base in proptest::array::uniform15(-0.5..0.5f64),
            b in proptest::array::uniform3(-0.5..0.5f64),
            tau in 1.0..1e4f64,
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let x: [f64; 18] = std::array::from_fn(|i| if i < 15 { base[i] } else { b[i - 15] });
            check_jacobians(&PrintedGaussMarkov::new(&site, &profile, tau), &x, &k)?;
            check_jacobians(&LevelledGaussMarkov::new(&site, &profile, tau), &x, &k)?;
            check_jacobians(&CagedGaussMarkov::new(&site, &profile, tau), &x, &k)?;
        }

        /// `printed_gauss_markov` as the generic construction equals the equations it had
        /// when it was written out: Eq. 12 + b_y, Eq. 14 + b_x, Eq. 16 + b_z, −b/τ (to
        /// 1e-12 relative: b is added to kg0 before, not after, the other terms).
        #[test]
        fn printed_instance_is_the_written_out_model(
            base in proptest::array::uniform15(-0.5..0.5f64),
            b in proptest::array::uniform3(-0.5..0.5f64),
            tau in 1.0..1e4f64,
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let m = PrintedGaussMarkov::new(&site, &profile, tau);
            let x: [f64; 18] = std::array::from_fn(|i| if i < 15 { base[i] } else { b[i - 15] });
            let [dx, dy, dz] = misalignment_rate(&base, &k);
            let [ix, iz] = current_error(&base, &k);
            let decay = -1.0 / tau;
            let expected_f = [dx, dy + b[1], dz, b[0] * decay, b[1] * decay, b[2] * decay];
            let expected_h = [ix + b[0], iz + b[2]];
            let got_f = m.rates(&x, &k);
            let got_h = m.outputs(&x, &k);
            for (a, e) in got_f.iter().zip(&expected_f).chain(got_h.iter().zip(&expected_h)) {
                prop_assert!((a - e).abs() <= 1e-12 * e.abs().max(1.0), "{a} vs {e}");
            }
            // The Jacobians do not depend on the biases' split: bit for bit the printed
            // closed forms with the b columns equal to the kg0 columns.
            let f = m.dynamics_jacobian(&x, &k);
            let fp = crate::tangent::dynamics_jacobian(&base, &k);
            for r in 0..3 {
                for c in 0..15 {
                    prop_assert_eq!(f[(r, c)], fp[(r, c)]);
                }
            }
            prop_assert_eq!(f[(1, 16)], 1.0);
            prop_assert_eq!(f[(0, 15)], 0.0);
        }

        /// With zero bias states each instance is its base model, exactly.
        #[test]
        fn zero_biases_give_the_base_model(
            base in proptest::array::uniform15(-0.5..0.5f64),
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let x: [f64; 18] = std::array::from_fn(|i| if i < 15 { base[i] } else { 0.0 });
            let (p, l, c) = (
                Printed::new(&site, &profile),
                Levelled::new(&site, &profile),
                Caged::new(&site, &profile),
            );
            let (pg, lg, cg) = (
                PrintedGaussMarkov::new(&site, &profile, 600.0),
                LevelledGaussMarkov::new(&site, &profile, 600.0),
                CagedGaussMarkov::new(&site, &profile, 600.0),
            );
            prop_assert_eq!(&pg.rates(&x, &k)[..3], &p.rates(&base, &k)[..]);
            prop_assert_eq!(pg.outputs(&x, &k), p.outputs(&base, &k));
            prop_assert_eq!(&lg.rates(&x, &k)[..1], &l.rates(&base, &k)[..]);
            prop_assert_eq!(lg.outputs(&x, &k), l.outputs(&base, &k));
            prop_assert_eq!(&cg.rates(&x, &k)[..3], &c.rates(&base, &k)[..]);
            prop_assert_eq!(cg.outputs(&x, &k), c.outputs(&base, &k));
        }

        /// A bias b_i acts exactly as the same change of kg0_i in every instance (G2).
        #[test]
        fn a_bias_is_a_change_of_the_repeatable_bias(
            base in proptest::array::uniform15(-0.5..0.5f64),
            b in proptest::array::uniform3(-0.5..0.5f64),
            k in kinematics(),
        ) {
            let site = Site::new(0.5).unwrap();
            let profile = RotationProfile::scheme_ii();
            let x: [f64; 18] = std::array::from_fn(|i| if i < 15 { base[i] } else { b[i - 15] });
            let mut shifted = base;
            for i in 0..3 {
                shifted[6 + i] += b[i];
            }
            let (l, lg) = (Levelled::new(&site, &profile), LevelledGaussMarkov::new(&site, &profile, 600.0));
            let (c, cg) = (Caged::new(&site, &profile), CagedGaussMarkov::new(&site, &profile, 600.0));
            prop_assert_eq!(lg.outputs(&x, &k), l.outputs(&shifted, &k));
            prop_assert_eq!(&lg.rates(&x, &k)[..1], &l.rates(&shifted, &k)[..]);
            prop_assert_eq!(cg.outputs(&x, &k), c.outputs(&shifted, &k));
            prop_assert_eq!(&cg.rates(&x, &k)[..3], &c.rates(&shifted, &k)[..]);
        }
    }
}
