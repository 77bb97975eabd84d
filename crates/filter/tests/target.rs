//! Targets: which azimuth each model's currents determine on scheme II's profile (all 15
//! states estimated, Table 3's priors), and the target's bound against the per-state bound.

use alignlab_filter::target::{estimability, quadratic, reference_information};
use alignlab_filter::{FilterSetup, SchemeFrame, information_analysis};
use alignlab_model::units::DEG;
use alignlab_model::{
    ModelKind, NamedTarget, PlatformModel, RotationProfile, Site, State, StateSet, Target,
};

fn setup(kind: ModelKind) -> FilterSetup {
    FilterSetup::for_model(
        PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii())
            .with_kind(kind),
    )
}

/// (estimable, null component, bound) of `target` for the full state set under `kind`.
fn about(kind: ModelKind, target: &Target) -> (bool, f64, f64) {
    let sc = setup(kind);
    let states = sc.model.states();
    let times = sc.sample_times();
    let info = information_analysis(
        &sc.model,
        &sc.truth,
        &times,
        sc.noise_sigma(),
        sc.filter_substeps,
    )
    .unwrap();
    let reference = reference_information(
        &sc.model,
        &sc.truth,
        &times,
        sc.noise_sigma(),
        sc.filter_substeps,
    )
    .unwrap();
    let set = StateSet::all(states);
    let bound = info.bound(set, &sc.prior_sigma).unwrap();
    let ce = alignlab_filter::target::estimated_weights(target, set, states, SchemeFrame::Platform)
        .unwrap();
    let e = estimability(&info, Some(&reference), &bound, &ce).unwrap();
    (
        e.estimable,
        e.null_component,
        quadratic(&bound.final_covariance, &ce).sqrt(),
    )
}

#[test]
fn each_model_determines_its_own_azimuth() {
    let phi_y = Target::named(NamedTarget::PlatformAzimuth);
    let gyro = Target::named(NamedTarget::GyroAzimuth);
    // The printed equations observe every state: both azimuths.
    assert!(about(ModelKind::Printed, &phi_y).0);
    assert!(about(ModelKind::Printed, &gyro).0);
    // Levelled: the relabelling of the platform axes hides φy, not φy + Δox.
    let (e, nu, b_phi) = about(ModelKind::Levelled, &phi_y);
    assert!(!e && nu > 0.1, "levelled φy: {nu}");
    let (e, nu, b_gyro) = about(ModelKind::Levelled, &gyro);
    assert!(e && nu < 1e-8, "levelled φy + Δox: {nu}");
    assert!(b_gyro < 0.5 * b_phi, "{b_gyro} against {b_phi}");
    // Caged: the rotation about the earth's spin axis hides the gyro azimuth too.
    let (e, nu, _) = about(ModelKind::Caged, &gyro);
    assert!(!e && nu > 0.1, "caged φy + Δox: {nu}");
}

#[test]
fn a_one_state_target_has_that_states_bound() {
    let sc = setup(ModelKind::Printed);
    let states = sc.model.states();
    let (_, _, b) = about(ModelKind::Printed, &Target::state(State::PhiY));
    let info = information_analysis(
        &sc.model,
        &sc.truth,
        &sc.sample_times(),
        sc.noise_sigma(),
        sc.filter_substeps,
    )
    .unwrap();
    let bound = info.bound(StateSet::all(states), &sc.prior_sigma).unwrap();
    let i = StateSet::all(states)
        .iter()
        .position(|s| s == State::PhiY)
        .unwrap();
    assert_eq!(b, bound.final_sigma()[i]);
}
