//! The consistent mechanisations (`levelled`, `caged`) against their derivation and the
//! relabelling symmetry (M9), and the printed model's findings computed, not asserted.

use alignlab_model::caged::Caged;
use alignlab_model::levelled::Levelled;
use alignlab_model::mechanisation::{relabel, relabelling_check};
use alignlab_model::printed::{self, Printed};
use alignlab_model::units::{ARCMIN, ARCSEC, DEG, DEG_PER_H};
use alignlab_model::{
    AlignmentModel, Kinematics, ModelKind, PlatformModel, RotationProfile, Site, State, rk4_step,
    with_model,
};
use proptest::prelude::*;

const N: usize = printed::N_STATES;

/// A physically sized state: misalignments up to 1°, scale factors up to 1e-3, biases up to
/// 1 °/h, installation angles up to 10′.
fn state_strategy() -> impl Strategy<Value = [f64; N]> {
    proptest::array::uniform15(-1.0f64..1.0).prop_map(|u| {
        std::array::from_fn(|i| {
            u[i] * match i {
                0..=2 => DEG,
                3..=5 => 1e-3,
                6..=8 => DEG_PER_H,
                _ => 10.0 * ARCMIN,
            }
        })
    })
}

fn theta_strategy() -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(-10.0 * ARCMIN..10.0 * ARCMIN)
}

fn site_profile_strategy() -> impl Strategy<Value = (Site, RotationProfile)> {
    (-80.0f64..80.0, 0.1f64..3.0, 0.0f64..0.02).prop_map(|(lat, w0, a)| {
        (
            Site::new(lat * DEG).unwrap(),
            RotationProfile::ramp(w0 * DEG, a * DEG).unwrap(),
        )
    })
}

fn consistent(site: Site, profile: RotationProfile) -> [PlatformModel; 2] {
    let p = PlatformModel::new(site, profile);
    [
        p.clone().with_kind(ModelKind::Levelled),
        p.with_kind(ModelKind::Caged),
    ]
}

/// f and h of any model at `x` and time `t`, as vectors.
fn f_and_h(platform: &PlatformModel, x: &[f64], t: f64) -> (Vec<f64>, Vec<f64>) {
    with_model!(platform, |m| {
        let k = m.kinematics(t);
        let x = x.try_into().unwrap();
        (m.rates(&x, &k).to_vec(), m.outputs(&x, &k).to_vec())
    })
}

/// The Table-3 truth of analyses/table3.toml (″, ppm, °/h).
fn table3_truth() -> [f64; N] {
    let d = [
        120.0, 300.0, -180.0, 50.0, 80.0, -60.0, 0.02, -0.03, 0.04, 60.0, 60.0, -60.0, 60.0, 60.0,
        60.0,
    ];
    std::array::from_fn(|i| {
        d[i] * match i {
            0..=2 | 9.. => ARCSEC,
            3..=5 => 1e-6,
            _ => DEG_PER_H,
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// The relabelling (M9) is a symmetry of each consistent model: f and h unchanged at
    /// every state, time and θ (the models are linear in the states, so exactly, up to
    /// round-off of sums of O(|x|·W) terms).
    #[test]
    fn consistent_models_keep_their_form_under_relabelling(
        x in state_strategy(), theta in theta_strategy(), sp in site_profile_strategy(), t in 0.0..600.0f64,
    ) {
        for m in consistent(sp.0, sp.1.clone()) {
            let y = relabel(m.states(), &x, theta).unwrap();
            let (f0, h0) = f_and_h(&m, &x, t);
            let (f1, h1) = f_and_h(&m, &y, t);
            let scale = 1e-4 + x.iter().chain(&theta).fold(0.0f64, |a, v| a.max(v.abs()));
            for (a, b) in f0.iter().zip(&f1).chain(h0.iter().zip(&h1)) {
                prop_assert!((a - b).abs() <= 1e-15 * scale, "{}: {a:e} vs {b:e}", m.kind.name());
            }
        }
    }

    /// The same physical truth, simulated in p and in p', predicts the same currents for the
    /// consistent models, and the two misalignment descriptions stay θ apart; the printed
    /// model's currents differ by an amount of the order of θ times the rates (first order).
    #[test]
    fn relabelling_leaves_consistent_currents_unchanged_and_printed_ones_not(
        x in state_strategy(), theta in theta_strategy(), sp in site_profile_strategy(),
    ) {
        let norm = theta.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        prop_assume!(norm > ARCSEC);
        for m in consistent(sp.0, sp.1.clone()) {
            let c = relabelling_check(&m, &x, theta, 120.0, 0.5).unwrap();
            for (d, s) in c.max_current_difference.iter().zip(&c.max_current) {
                prop_assert!(*d <= 1e-12 * (s + 1e-4), "{}: {d:e} (scale {s:e})", c.model);
            }
            prop_assert!(c.max_misalignment_drift <= 1e-14, "{}", c.max_misalignment_drift);
        }
        let p = PlatformModel::new(sp.0, sp.1);
        let c = relabelling_check(&p, &x, theta, 120.0, 0.5).unwrap();
        let worst = c.max_current_difference.iter().fold(0.0f64, |a, v| a.max(*v));
        // Over 120 s the printed dynamics move the two descriptions apart by ≳ θ·W·t/10.
        let w = sp.0.horizontal_earth_rate();
        prop_assert!(worst >= 1e-3 * norm * w, "printed: {worst:e} for |θ| {norm:e}");
    }

    /// The Gauss-Markov instances of the consistent models keep the symmetry (the biases are
    /// properties of the gyros, unchanged by (M9)); the printed one keeps its failure.
    #[test]
    fn gauss_markov_instances_keep_the_relabelling_result(
        x in state_strategy(),
        b in proptest::array::uniform3(-1.0f64..1.0),
        theta in theta_strategy(),
        sp in site_profile_strategy(),
        tau in 60.0f64..7200.0,
    ) {
        let norm = theta.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        prop_assume!(norm > ARCSEC);
        let xg: Vec<f64> = x.iter().copied().chain(b.iter().map(|v| v * 0.01 * DEG_PER_H)).collect();
        let p = PlatformModel::new(sp.0, sp.1);
        for base in [ModelKind::Levelled, ModelKind::Caged] {
            let m = p.clone().with_kind(base.with_bias_states(tau).unwrap());
            prop_assert_eq!(m.states().len(), 18);
            let c = relabelling_check(&m, &xg, theta, 120.0, 0.5).unwrap();
            for (d, s) in c.max_current_difference.iter().zip(&c.max_current) {
                prop_assert!(*d <= 1e-12 * (s + 1e-4), "{}: {d:e} (scale {s:e})", c.model);
            }
            prop_assert!(c.max_misalignment_drift <= 1e-14, "{}", c.max_misalignment_drift);
        }
        let m = p.with_kind(ModelKind::printed_gauss_markov(tau).unwrap());
        let c = relabelling_check(&m, &xg, theta, 120.0, 0.5).unwrap();
        let worst = c.max_current_difference.iter().fold(0.0f64, |a, v| a.max(*v));
        let w = sp.0.horizontal_earth_rate();
        prop_assert!(worst >= 1e-3 * norm * w, "printed_gauss_markov: {worst:e} for |θ| {norm:e}");
    }

    /// The linear models' automatic Jacobians equal finite differences (exact for a linear
    /// f and h up to round-off).
    #[test]
    fn consistent_jacobians_match_finite_differences(
        x in state_strategy(), sp in site_profile_strategy(), t in 0.0..600.0f64,
    ) {
        let k = Kinematics::at(&sp.0, &sp.1, t);
        let l = Levelled::new(&sp.0, &sp.1);
        let c = Caged::new(&sp.0, &sp.1);
        let (ll, lc) = (l.linearize(&x, &k), c.linearize(&x, &k));
        for j in 0..N {
            let mut xp = x;
            xp[j] += 1e-3;
            let fd = |a: &[f64], b: &[f64]| -> Vec<f64> { a.iter().zip(b).map(|(p, q)| (p - q) / 1e-3).collect() };
            let (fl, hl) = (fd(&l.rates(&xp, &k), &ll.f), fd(&l.outputs(&xp, &k), &ll.h));
            let (fc, hc) = (fd(&c.rates(&xp, &k), &lc.f), fd(&c.outputs(&xp, &k), &lc.h));
            for (i, v) in fl.iter().enumerate() { prop_assert!((v - ll.df[(i, j)]).abs() < 1e-10); }
            for (i, v) in hl.iter().enumerate() { prop_assert!((v - ll.dh[(i, j)]).abs() < 1e-10); }
            for (i, v) in fc.iter().enumerate() { prop_assert!((v - lc.df[(i, j)]).abs() < 1e-10); }
            for (i, v) in hc.iter().enumerate() { prop_assert!((v - lc.dh[(i, j)]).abs() < 1e-10); }
        }
        // Columns outside ACTIVE are identically zero in ∂f/∂X.
        for j in (0..N).filter(|j| !alignlab_model::levelled::ACTIVE.contains(j)) {
            prop_assert_eq!(ll.df[(0, j)], 0.0);
        }
        for j in (0..N).filter(|j| !alignlab_model::caged::ACTIVE.contains(j)) {
            for i in 0..3 { prop_assert_eq!(lc.df[(i, j)], 0.0); }
        }
    }
}

/// The derivation's equations (L2-L4, C1-C4) entry by entry at one point: each coefficient
/// of ∂f/∂X and ∂h/∂X against the closed forms of the module docs.
#[test]
fn jacobians_are_the_derived_equations() {
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let t = 100.0;
    let k = Kinematics::at(&site, &profile, t);
    let (s, c, w, v) = (
        k.sin_azimuth,
        k.cos_azimuth,
        k.horizontal_earth_rate,
        k.vertical_rate,
    );
    let (sw, cw) = (s * w, c * w);
    let e = site.vertical_earth_rate();
    let om = profile.rate(t);
    let pos = |st: State| alignlab_model::state::position(&printed::STATES, st).unwrap();
    use State::*;
    let az: [(State, f64); 7] = [
        (PhiZ, cw),
        (PhiX, -sw),
        (Kg0Y, -1.0),
        (KY, -v),
        (DOy, cw),
        (DSy, -sw),
        (PhiY, 0.0),
    ];
    let ix_l: [(State, f64); 6] = [
        (KX, cw),
        (Kg0X, 1.0),
        (PhiY, -sw),
        (PhiZ, v),
        (DSx, v),
        (DOx, -sw),
    ];
    let iz_l: [(State, f64); 6] = [
        (KZ, sw),
        (Kg0Z, 1.0),
        (PhiX, -v),
        (PhiY, cw),
        (DSz, cw),
        (DOz, -v),
    ];
    let lin_l = Levelled::new(&site, &profile).linearize(&[0.0; N], &k);
    let lin_c = Caged::new(&site, &profile).linearize(&[0.0; N], &k);
    let check = |row: &[(State, f64)], got: &dyn Fn(usize) -> f64, what: &str| {
        let mut expected = [0.0; N];
        for &(st, val) in row {
            expected[pos(st)] = val;
        }
        for (j, ex) in expected.iter().enumerate() {
            assert!(
                (got(j) - ex).abs() < 1e-16,
                "{what} column {j}: {} vs {ex}",
                got(j)
            );
        }
    };
    check(&az, &|j| lin_l.df[(0, j)], "levelled L2");
    check(&ix_l, &|j| lin_l.dh[(0, j)], "levelled L3");
    check(&iz_l, &|j| lin_l.dh[(1, j)], "levelled L4");
    check(&az, &|j| lin_c.df[(1, j)], "caged C2");
    check(
        &[(PhiZ, -om), (DOy, -om)],
        &|j| lin_c.df[(0, j)],
        "caged C1 x",
    );
    check(
        &[(PhiX, om), (DSy, om)],
        &|j| lin_c.df[(2, j)],
        "caged C1 z",
    );
    let ix_c: [(State, f64); 7] = [
        (KX, cw),
        (Kg0X, 1.0),
        (PhiY, -sw),
        (PhiZ, e),
        (DOy, -om),
        (DSx, v),
        (DOx, -sw),
    ];
    let iz_c: [(State, f64); 7] = [
        (KZ, sw),
        (Kg0Z, 1.0),
        (PhiX, -e),
        (PhiY, cw),
        (DSy, om),
        (DSz, cw),
        (DOz, -v),
    ];
    check(&ix_c, &|j| lin_c.dh[(0, j)], "caged C3");
    check(&iz_c, &|j| lin_c.dh[(1, j)], "caged C4");
}

/// Finding 1: the printed Eqs. 9-12 change form under the relabelling to the gyro axes
/// (θ = (Δoz, Δox, Δsx), scheme III's frame): f(x') − f(x) is, to first order,
/// (Δsx V + Δox sW, 2Δsx cW, Δox cW − Δoz V), while Eqs. 14 and 16 keep their form to
/// second order. For the Table-3 truth along scheme II (θ = 1′ on each axis) the two
/// descriptions' misalignments part by ≈ 145″ within the run and their predicted currents by
/// ≈ 1.3e-5 and 1.5e-5 rad/s — about half the currents' peak and ≈ 300× the 0.01 °/h noise.
#[test]
fn printed_dynamics_change_form_under_relabelling() {
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let x = table3_truth();
    let g = |s: State| x[alignlab_model::state::position(&printed::STATES, s).unwrap()];
    let theta = [g(State::DOz), g(State::DOx), g(State::DSx)];
    let y: [f64; N] = relabel(&printed::STATES, &x, theta)
        .unwrap()
        .try_into()
        .unwrap();
    let m = Printed::new(&site, &profile);
    for t in [0.0, 90.0, 200.0, 333.0] {
        let k = m.kinematics(t);
        let (s, c, w, v) = (
            k.sin_azimuth,
            k.cos_azimuth,
            k.horizontal_earth_rate,
            k.vertical_rate,
        );
        let (f0, f1) = (m.rates(&x, &k), m.rates(&y, &k));
        let predicted = [
            g(State::DSx) * v + g(State::DOx) * s * w,
            2.0 * g(State::DSx) * c * w,
            g(State::DOx) * c * w - g(State::DOz) * v,
        ];
        for i in 0..3 {
            let d = f1[i] - f0[i];
            // First order: the remainder is products of the truth's angles (≤ 1.5e-3 rad) with
            // the difference, ≤ 0.5 % of it.
            assert!(
                (d - predicted[i]).abs() <= 5e-3 * predicted[i].abs() + 1e-15,
                "row {i} at {t}: {d:e} vs {:e}",
                predicted[i]
            );
        }
        let (h0, h1) = (m.outputs(&x, &k), m.outputs(&y, &k));
        for i in 0..2 {
            assert!(
                (h1[i] - h0[i]).abs() <= 1e-3 * predicted[0].abs().max(predicted[2].abs()),
                "output {i}"
            );
        }
    }
    let check =
        relabelling_check(&PlatformModel::new(site, profile), &x, theta, 360.0, 0.1).unwrap();
    let worst = check
        .max_current_difference
        .iter()
        .fold(0.0f64, |a, v| a.max(*v));
    let noise = 0.01 * DEG_PER_H;
    assert!(worst > 100.0 * noise, "printed: {worst:e} rad/s");
}

/// Finding 2: a gyro on a platform whose tilt evolves as Eqs. 9-10 say senses that tilt
/// rate too (M4). The rate it would add to Eq. 14 is Eq. 9 itself and to Eq. 16 is Eq. 10:
/// with the coefficients zero, exactly the geometric φ-terms the printed h holds, so the
/// missing term is as large as the one kept. In the caged reading, where the tilt does
/// evolve, the tilt rate turns the φz V of the geometric term into φz Ω sin L.
#[test]
fn the_missing_tilt_rate_term_is_as_large_as_the_geometric_term() {
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let m = Printed::new(&site, &profile);
    for t in [3.0, 77.0, 181.0, 300.0] {
        let k = m.kinematics(t);
        for phi in [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.3, -0.7, 0.2],
        ] {
            let mut x = [0.0f64; N];
            x[..3].copy_from_slice(&phi);
            let rate = m.rates(&x, &k);
            let h = m.outputs(&x, &k);
            assert!(
                (rate[0] - h[0]).abs() <= 1e-18,
                "Eq. 9 vs the φ-terms of Eq. 14"
            );
            assert!(
                (rate[2] - h[1]).abs() <= 1e-18,
                "Eq. 10 vs the φ-terms of Eq. 16"
            );
        }
    }
    let k = Kinematics::at(&site, &profile, 100.0);
    let caged = Caged::new(&site, &profile).linearize(&[0.0; N], &k);
    let levelled = Levelled::new(&site, &profile).linearize(&[0.0; N], &k);
    let (iz, ix) = (2, 0);
    assert!((caged.dh[(0, iz)] - site.vertical_earth_rate()).abs() < 1e-18);
    assert!((levelled.dh[(0, iz)] - k.vertical_rate).abs() < 1e-18);
    assert!((caged.dh[(1, ix)] + site.vertical_earth_rate()).abs() < 1e-18);
}

/// The φ dynamics of Eqs. 9-10 with the two sign choices of finding 3 made independently:
/// coupling ω×φ (printed, `coupling = 1`) or φ×ω (`-1`), and the third component of ω_c
/// −sW (Eq. 1, `azimuth = 1`) or +sW (M1, `azimuth = -1`); φy held as the forcing.
#[derive(Clone, Debug)]
struct TiltVariant<'a> {
    turntable: alignlab_model::Turntable<'a>,
    coupling: f64,
    azimuth: f64,
}

impl AlignmentModel<3, 1, 2, 3> for TiltVariant<'_> {
    const STATES: [State; 3] = [State::PhiX, State::PhiY, State::PhiZ];
    const OUTPUTS: [alignlab_model::Output; 1] = [alignlab_model::Output::DIx];
    const DYNAMIC: [usize; 2] = [0, 2];
    const ACTIVE: [usize; 3] = [0, 2, 1];
    fn turntable(&self) -> alignlab_model::Turntable<'_> {
        self.turntable
    }
    fn rates<D: alignlab_model::Scalar>(&self, x: &[D; 3], k: &Kinematics) -> [D; 2] {
        let w = [
            k.cos_azimuth * k.horizontal_earth_rate,
            k.vertical_rate,
            -self.azimuth * k.sin_azimuth * k.horizontal_earth_rate,
        ];
        // (ω×φ)_x = ωy φz − ωz φy, (ω×φ)_z = ωx φy − ωy φx
        [
            (x[2] * w[1] - x[1] * w[2]) * self.coupling,
            (x[1] * w[0] - x[0] * w[1]) * self.coupling,
        ]
    }
    fn outputs<D: alignlab_model::Scalar>(&self, x: &[D; 3], _k: &Kinematics) -> [D; 1] {
        [x[0]]
    }
    fn rates_at<D: alignlab_model::Scalar>(&self, x: &[D; 3], k: &Kinematics<D>) -> [D; 2] {
        let w = [
            k.cos_azimuth * k.horizontal_earth_rate,
            k.vertical_rate,
            D::from(-self.azimuth) * k.sin_azimuth * k.horizontal_earth_rate,
        ];
        [
            (x[2] * w[1] - x[1] * w[2]) * self.coupling,
            (x[1] * w[0] - x[0] * w[1]) * self.coupling,
        ]
    }
    fn outputs_at<D: alignlab_model::Scalar>(&self, x: &[D; 3], _k: &Kinematics<D>) -> [D; 1] {
        [x[0]]
    }
}

/// Finding 3: the ramp's rotation and the tilt's precession have the same sense under the
/// printed signs, so φy drives the tilt at resonance and its response grows ∝ W t (the
/// azimuth information of scheme II). Flipping either sign alone breaks the resonance (the
/// response stays ≈ W/2ω); flipping both restores it exactly (the mirror image φz → −φz).
#[test]
fn the_two_sign_choices_cancel_in_the_phi_y_resonance() {
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let amplitude = |coupling: f64, azimuth: f64| -> (f64, Vec<[f64; 2]>) {
        let m = TiltVariant {
            turntable: alignlab_model::Turntable::new(&site, &profile),
            coupling,
            azimuth,
        };
        let mut x = [0.0f64, 1.0, 0.0];
        let mut peak = 0.0f64;
        let mut path = Vec::new();
        let dt = 0.1;
        for i in 0..3600 {
            rk4_step(&m, &mut x, f64::from(i) * dt, dt);
            peak = peak.max(x[0].hypot(x[2]));
            path.push([x[0], x[2]]);
        }
        (peak, path)
    };
    let (printed, p) = amplitude(1.0, 1.0);
    let (both, b) = amplitude(-1.0, -1.0);
    let (coupling_only, _) = amplitude(-1.0, 1.0);
    let (azimuth_only, _) = amplitude(1.0, -1.0);
    let w = site.horizontal_earth_rate();
    // Resonant growth: a large part of W·t = 0.0186 at t = 360 s.
    assert!(printed > 0.3 * w * 360.0, "printed {printed:e}");
    assert!(
        (both - printed).abs() <= 1e-12 * printed,
        "{both:e} vs {printed:e}"
    );
    for (q, r) in p.iter().zip(&b) {
        assert!((q[0] - r[0]).abs() <= 1e-12 && (q[1] + r[1]).abs() <= 1e-12);
    }
    // Off resonance: bounded by ≈ W/ω_min with ω ≥ 0.5 °/s.
    for a in [coupling_only, azimuth_only] {
        assert!(a < 2.0 * w / (0.5 * DEG), "{a:e}");
        assert!(printed > 3.0 * a, "{printed:e} vs {a:e}");
    }
}

/// The all-orders levelled functions agree with (L2-L4) to first order: their difference
/// is second order in the state (it falls 100× when the state shrinks 10×), and it is not
/// zero at Table 3's truth (it is what first order drops).
#[test]
fn exact_levelled_functions_differ_from_first_order_at_second_order() {
    use alignlab_model::levelled::exact;
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::ramp(0.5 * DEG, DEG / 360.0).unwrap();
    let lev = Levelled::new(&site, &profile);
    let x = table3_truth();
    let small: [f64; N] = std::array::from_fn(|i| x[i] / 10.0);
    for t in [0.0, 37.0, 120.0, 250.0, 359.0] {
        let k = Kinematics::at(&site, &profile, t);
        let diff = |x: &[f64; N]| {
            let (f, h) = (lev.rates(x, &k), lev.outputs(x, &k));
            let e = exact::current_errors(x, &k);
            [exact::azimuth_rate(x, &k) - f[0], e[0] - h[0], e[1] - h[1]]
        };
        let (d1, d2) = (diff(&x), diff(&small));
        for (a, b) in d1.iter().zip(&d2) {
            assert!(a.abs() > 1e-13, "t = {t}: no second-order term ({a:e})");
            let r = b / a;
            assert!(
                (0.008..0.012).contains(&r),
                "t = {t}: ratio {r} ({a:e}, {b:e})"
            );
        }
    }
}

/// The all-orders trajectory with a state of zero is the error-free platform (no current,
/// no azimuth drift), and at Table 3's truth its φy(T) is within a few arcseconds of the
/// first-order model's.
#[test]
fn exact_levelled_trajectory_is_consistent() {
    use alignlab_model::levelled::exact;
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::ramp(0.5 * DEG, DEG / 360.0).unwrap();
    let times: Vec<f64> = (1..=360).map(f64::from).collect();
    let (h, x1) = exact::trajectory(&site, &profile, &[0.0; N], &times, 4);
    assert!(h.iter().flatten().all(|v| v.abs() < 1e-18), "{:?}", h[0]);
    assert!(x1.iter().all(|v| v.abs() < 1e-15));
    let lev = Levelled::new(&site, &profile);
    let x0 = table3_truth();
    let (_, x1) = exact::trajectory(&site, &profile, &x0, &times, 4);
    let mut x = x0;
    let mut t = 0.0;
    for &t1 in &times {
        rk4_step(&lev, &mut x, t, t1 - t);
        t = t1;
    }
    let d = (x1[1] - x[1]).abs();
    assert!(
        d > 0.0 && d < 5.0 * ARCSEC,
        "φy(T) all orders − first order = {d:e} rad"
    );
}

/// What first order drops at Table 3's truth over scheme II's run, as the mechanisation docs
/// state it: the largest dropped part of each levelled current is between 1e-4 and 3e-3 of the
/// largest retained current.
#[test]
fn first_order_drops_parts_in_ten_thousand_at_table3() {
    use alignlab_model::levelled::exact;
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::ramp(0.5 * DEG, DEG / 360.0).unwrap();
    let lev = Levelled::new(&site, &profile);
    let x0 = table3_truth();
    let times: Vec<f64> = (1..=360).map(f64::from).collect();
    let (h, _) = exact::trajectory(&site, &profile, &x0, &times, 10);
    let mut x = x0;
    let mut t = 0.0;
    let (mut dropped, mut retained) = ([0.0f64; 2], [0.0f64; 2]);
    for (&t1, e) in times.iter().zip(&h) {
        let h = (t1 - t) / 10.0;
        for _ in 0..10 {
            rk4_step(&lev, &mut x, t, h);
            t += h;
        }
        t = t1;
        let lin = lev.outputs(&x, &Kinematics::at(&site, &profile, t1));
        for o in 0..2 {
            dropped[o] = dropped[o].max((e[o] - lin[o]).abs());
            retained[o] = retained[o].max(lin[o].abs());
        }
    }
    for o in 0..2 {
        let r = dropped[o] / retained[o];
        assert!((1e-4..3e-3).contains(&r), "output {o}: {r:e}");
    }
}
