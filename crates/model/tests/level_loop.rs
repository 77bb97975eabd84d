//! The level-loop model (K2-K6) against its derivation: Jacobians against finite
//! differences, f and h against `caged` at K → 0 and the currents against `levelled` as
//! K → ∞ (stated tolerances), the loop error's exact decay through the split RK4 steps, the
//! relabelling symmetry, and the refusal of bad time constants naming the key.

use alignlab_model::caged::Caged;
use alignlab_model::level_loop::{self, LevelLoop};
use alignlab_model::levelled::Levelled;
use alignlab_model::mechanisation::relabelling_check;
use alignlab_model::units::{ARCMIN, ARCSEC, DEG, DEG_PER_H};
use alignlab_model::{
    AlignmentModel, Kinematics, ModelError, ModelKind, PlatformModel, RotationProfile, Site,
    rk4_step,
};
use proptest::prelude::*;

const N: usize = level_loop::N_STATES;

fn state_strategy() -> impl Strategy<Value = [f64; N]> {
    proptest::collection::vec(-1.0f64..1.0, N).prop_map(|u| {
        std::array::from_fn(|i| {
            u[i] * match i {
                0..=2 | 15 | 16 => DEG,
                3..=5 => 1e-3,
                6..=8 => DEG_PER_H,
                _ => 10.0 * ARCMIN,
            }
        })
    })
}

fn site_profile_strategy() -> impl Strategy<Value = (Site, RotationProfile)> {
    (-80.0f64..80.0, 0.1f64..3.0, 0.0f64..0.02).prop_map(|(lat, w0, a)| {
        (
            Site::new(lat * DEG).unwrap(),
            RotationProfile::ramp(w0 * DEG, a * DEG).unwrap(),
        )
    })
}

/// Table 3's truth (analyses/table3.toml) with the loop 30″ off its equilibrium.
fn table3_truth() -> [f64; N] {
    let mut x = [0.0; N];
    let v = [
        120.0 * ARCSEC,
        300.0 * ARCSEC,
        -180.0 * ARCSEC,
        5e-5,
        8e-5,
        -6e-5,
        0.02 * DEG_PER_H,
        -0.03 * DEG_PER_H,
        0.04 * DEG_PER_H,
        ARCMIN,
        ARCMIN,
        -ARCMIN,
        ARCMIN,
        ARCMIN,
        -ARCMIN,
    ];
    x[..15].copy_from_slice(&v);
    x[15] = 30.0 * ARCSEC;
    x[16] = -30.0 * ARCSEC;
    x
}

/// The physical 15 states (tilt e + δ) of a level-loop state.
fn physical(x: &[f64; N]) -> [f64; 15] {
    let mut p: [f64; 15] = x[..15].try_into().unwrap();
    p[0] += x[15];
    p[2] += x[16];
    p
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// f and h are linear in the states: the automatic Jacobians equal finite differences to
    /// round-off, and the columns outside ACTIVE are zero in ∂f/∂X.
    #[test]
    fn jacobians_match_finite_differences(
        x in state_strategy(), sp in site_profile_strategy(), t in 0.0..600.0f64,
        log_t in -3.0f64..6.0,
    ) {
        let m = LevelLoop::new(&sp.0, &sp.1, 10f64.powf(log_t));
        let k = Kinematics::at(&sp.0, &sp.1, t);
        let lin = m.linearize(&x, &k);
        let h = 1e-3;
        for j in 0..N {
            let mut xp = x;
            xp[j] += h;
            let (f1, y1) = (m.rates(&xp, &k), m.outputs(&xp, &k));
            for (i, (&a, &b)) in f1.iter().zip(lin.f.iter()).enumerate().take(3) {
                let fd = (a - b) / h;
                // The loop term K·δ makes f large at short T: round-off relative to it.
                let tol = 1e-10 * (1.0 + lin.df[(i, j)].abs()) + 4.0 * f64::EPSILON * b.abs() / h;
                prop_assert!((fd - lin.df[(i, j)]).abs() < tol, "f{i} x{j}: {fd} {}", lin.df[(i, j)]);
            }
            for (i, (&a, &b)) in y1.iter().zip(lin.h.iter()).enumerate().take(2) {
                let fd = (a - b) / h;
                let tol = 1e-10 * (1.0 + lin.dh[(i, j)].abs()) + 4.0 * f64::EPSILON * b.abs() / h;
                prop_assert!((fd - lin.dh[(i, j)]).abs() < tol, "h{i} x{j}: {fd} {}", lin.dh[(i, j)]);
            }
        }
        for j in (0..N).filter(|j| !level_loop::ACTIVE.contains(j)) {
            for i in 0..3 { prop_assert_eq!(lin.df[(i, j)], 0.0); }
        }
        // The loop enters ∂δ̇/∂δ as −K and ∂ΔI/∂δ as the same −K (the torque-to-level reading).
        prop_assert!((lin.df[(1, 15)] + m.gain()).abs() <= 1e-12 * m.gain());
        prop_assert!((lin.dh[(0, 15)] - lin.df[(1, 15)] - 0.0).abs()
            <= 1e-9 * (1.0 + m.gain()) , "{} {}", lin.dh[(0, 15)], lin.df[(1, 15)]);
    }

    /// K → 0: f and h equal caged's at the physical state, to K·|δ| (T = 1e12 s).
    #[test]
    fn open_loop_is_caged(x in state_strategy(), sp in site_profile_strategy(), t in 0.0..600.0f64) {
        let m = LevelLoop::new(&sp.0, &sp.1, 1e12);
        let c = Caged::new(&sp.0, &sp.1);
        let k = Kinematics::at(&sp.0, &sp.1, t);
        let p = physical(&x);
        let (fl, fc) = (m.rates(&x, &k), c.rates(&p, &k));
        let (hl, hc) = (m.outputs(&x, &k), c.outputs(&p, &k));
        let tol = 1e-12 * DEG + 1e-13 * fc.iter().chain(&hc).fold(0.0f64, |a, v| a.max(v.abs()));
        // (φ̇y, δ̇x, δ̇z) against caged's (φ̇x, φ̇y, φ̇z).
        prop_assert!((fl[0] - fc[1]).abs() < tol);
        prop_assert!((fl[1] - fc[0]).abs() < tol);
        prop_assert!((fl[2] - fc[2]).abs() < tol);
        prop_assert!((hl[0] - hc[0]).abs() < tol && (hl[1] - hc[1]).abs() < tol);
    }
}

/// K → ∞: along scheme II from Table 3's truth, the currents at the 1 s samples approach
/// `levelled`'s (with φx, φz = e) in proportion to T: below 1e-4 of the largest current at
/// T = 1 ms (4.1e-5), and about ten times larger at T = 10 ms.
#[test]
fn stiff_loop_is_levelled() {
    let site = Site::new(45.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let x0 = table3_truth();
    let lev = Levelled::new(&site, &profile);
    let mut xl: [f64; 15] = x0[..15].try_into().unwrap();
    let mut reference = Vec::new();
    for i in 1..=360 {
        rk4_step(&lev, &mut xl, f64::from(i - 1), 1.0);
        reference.push(lev.outputs(&xl, &lev.kinematics(f64::from(i))));
    }
    let scale = reference
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()));
    let departure = |t_loop: f64| {
        let m = LevelLoop::new(&site, &profile, t_loop);
        let mut x = x0;
        let mut worst = 0.0f64;
        for i in 1..=360 {
            rk4_step(&m, &mut x, f64::from(i - 1), 1.0);
            let y = m.outputs(&x, &m.kinematics(f64::from(i)));
            for (a, b) in y.iter().zip(&reference[i as usize - 1]) {
                worst = worst.max((a - b).abs());
            }
        }
        worst / scale
    };
    let (d1, d10) = (departure(1e-3), departure(1e-2));
    eprintln!("relative departure from levelled: T = 1 ms {d1:e}, T = 10 ms {d10:e}");
    assert!(d1 < 1e-4, "T = 1 ms: {d1:e}");
    let ratio = d10 / d1;
    assert!((5.0..20.0).contains(&ratio), "{d1:e} {d10:e}");
}

/// With e = Δ = 0 the loop error turns with the turntable and decays at K:
/// |δ(t)| = |δ(0)| e^{−t/T} exactly, whatever ω(t). At T = 0.1 s and 1 s steps (K·Δt = 10,
/// unstable for one RK4 step: growth factor 291) the split steps (20 per second, KΔt = 1/2)
/// give RK4's growth factor R(−1/2)²⁰ per second to 1e-6 (the turntable's turn of δ within
/// a step enters at (ωΔt)²), within 1 % of e^{−10}.
#[test]
fn loop_error_decays_through_split_steps() {
    let site = Site::new(30.0 * DEG).unwrap();
    let profile = RotationProfile::scheme_ii();
    let m = LevelLoop::new(&site, &profile, 0.1);
    let mut x = [0.0; N];
    x[15] = ARCMIN;
    for i in 0..3 {
        rk4_step(&m, &mut x, f64::from(i), 1.0);
        let r = x[15].hypot(x[16]) / ARCMIN;
        let exact = (-10.0 * f64::from(i + 1)).exp();
        let z: f64 = -0.5;
        let growth = 1.0 + z + z * z / 2.0 + z.powi(3) / 6.0 + z.powi(4) / 24.0;
        let rk4 = growth.powi(20 * (i + 1));
        assert!(
            (r / rk4 - 1.0).abs() < 1e-6,
            "t = {} s: {r:e} vs RK4 {rk4:e}",
            i + 1
        );
        assert!(
            (r / exact - 1.0).abs() < 0.01 * f64::from(i + 1),
            "{r:e} vs {exact:e}"
        );
    }
    assert_eq!(m.max_step(), 0.05);
}

/// The relabelling (M9) leaves the level-loop currents unchanged (e turns, δ does not).
#[test]
fn relabelling_leaves_the_currents_unchanged() {
    let p = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
        .with_kind(ModelKind::level_loop(5.0).unwrap());
    let r = relabelling_check(
        &p,
        &table3_truth(),
        [3.0 * ARCMIN, -2.0 * ARCMIN, ARCMIN],
        360.0,
        0.5,
    )
    .unwrap();
    for (d, s) in r.max_current_difference.iter().zip(&r.max_current) {
        assert!(*d <= 1e-12 * s, "{r:?}");
    }
    assert!(r.max_misalignment_drift < 1e-15, "{r:?}");
}

/// A time constant outside 1e-3 s … 1e12 s, or not finite, is refused naming the key.
#[test]
fn bad_time_constants_are_refused() {
    for t in [0.0, -1.0, 1e-4, 1e13, f64::NAN, f64::INFINITY] {
        match ModelKind::level_loop(t) {
            Err(ModelError::InvalidParameter { name, .. }) => {
                assert_eq!(name, "loop_time_constant_s");
            }
            other => panic!("{t}: {other:?}"),
        }
    }
    assert!(ModelKind::level_loop(1e-3).is_ok() && ModelKind::level_loop(1e12).is_ok());
    assert!(
        ModelKind::level_loop(1.0)
            .unwrap()
            .with_bias_states(600.0)
            .is_err()
    );
    let k = ModelKind::from_name("level_loop").unwrap();
    assert_eq!(
        k.loop_time_constant_s(),
        Some(level_loop::DEFAULT_LOOP_TIME_CONSTANT_S)
    );
    assert_eq!(k.states().len(), 17);
}

/// Every state's serialised name (JSON documents, schemas) is its ASCII name (files, CSV).
#[test]
fn serialised_state_names_are_the_ascii_names() {
    for s in alignlab_model::State::catalogue() {
        assert_eq!(
            serde_json::to_string(s).unwrap(),
            format!("\"{}\"", s.name()),
            "{s:?}"
        );
    }
}
