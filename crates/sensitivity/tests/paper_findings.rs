//! The paper's qualitative findings for scheme II (Sec. 3.2, Figs. 2-6), checked against
//! the printed equations at latitude 45°, nominal point zero, 1 Hz over one revolution.
//!
//! The paper: kg0x, Δsx, ky, kg0z and Δoz are highly sensitive; Δox and Δsz very weakly.
//! What the printed equations give (raw characteristic, coefficients only, largest first):
//!
//! | rank | state | C_j | | rank | state | C_j |
//! |---|---|---|---|---|---|---|
//! | 1 | kg0_x | 19.0 | | 7 | k_x | 7.04e-4 |
//! | 2 | kg0_z | 19.0 | | 8 | d_sz | 7.04e-4 |
//! | 3 | kg0_y | 0.697 | | 9 | k_z | 6.82e-4 |
//! | 4 | d_sx | 0.346 | | 10 | d_ox | 6.82e-4 |
//! | 5 | d_oz | 0.346 | | 11 | d_sy | 1.74e-5 |
//! | 6 | k_y | 9.73e-3 | | 12 | d_oy | 1.16e-5 |
//!
//! The five high ones hold (they and kg0_y, which the paper does not comment on, are the
//! top six), and Δox, Δsz are ~500× below Δsx, Δoz. The discrepancy: Δox and Δsz are not the
//! weakest. Δsy and Δoy are ~40-60× weaker still, because they enter only φy' through
//! sW, cW (Eq. 12) and reach the outputs only after a second factor W. The tests assert
//! what is true and document this.

use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site, State};
use alignlab_sensitivity::{SensitivityConfig, SensitivityProblem, SensitivityResult};

fn scheme_ii() -> SensitivityResult {
    let model = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii());
    SensitivityProblem::new(
        model,
        &SensitivityConfig::new(&alignlab_model::printed::STATES),
    )
    .unwrap()
    .analyze()
    .unwrap()
}

fn table(r: &SensitivityResult, ranking: &[State]) -> String {
    let mut s = String::from("rank state   raw          scaled\n");
    for (k, st) in ranking.iter().enumerate() {
        let c = r.characteristic(*st).expect("printed state");
        s += &format!(
            "{:>4} {:7} {:.6e} {:.6e}\n",
            k + 1,
            st.name(),
            c.raw,
            c.scaled
        );
    }
    s
}

fn position(ranking: &[State], s: State) -> usize {
    ranking
        .iter()
        .position(|x| *x == s)
        .expect("every coefficient is ranked")
}

#[test]
fn paper_high_sensitivity_parameters_rank_high() {
    let r = scheme_ii();
    let ranking = r.coefficient_ranking_raw();
    let shown = table(&r, &ranking);
    assert_eq!(ranking.len(), 12);
    for s in [State::Kg0X, State::Kg0Z, State::DSx, State::DOz, State::KY] {
        assert!(
            position(&ranking, s) < 6,
            "{} is not among the top six coefficients:\n{shown}",
            s.name()
        );
    }
    // Within its own kind (same unit), each is the strongest by a wide margin.
    let c = |s: State| r.characteristic(s).expect("printed state").raw;
    assert!(
        c(State::KY) > 10.0 * c(State::KX).max(c(State::KZ)),
        "{shown}"
    );
    for weak in [State::DOx, State::DSz, State::DSy, State::DOy] {
        assert!(
            c(State::DSx).min(c(State::DOz)) > 100.0 * c(weak),
            "{shown}"
        );
    }
    // The biases feed the outputs one to one: Σ = 1 at each of the 361 samples.
    approx::assert_relative_eq!(c(State::Kg0X), 361f64.sqrt(), max_relative = 1e-12);
    approx::assert_relative_eq!(c(State::Kg0Z), 361f64.sqrt(), max_relative = 1e-12);
}

#[test]
fn paper_low_sensitivity_parameters_rank_low_but_not_lowest() {
    let r = scheme_ii();
    let ranking = r.coefficient_ranking_raw();
    let shown = table(&r, &ranking);
    for s in [State::DOx, State::DSz] {
        assert!(
            position(&ranking, s) >= 6,
            "{} is not in the bottom half:\n{shown}",
            s.name()
        );
    }
    // Discrepancy with the paper's text (documented above): Δsy and Δoy are weaker still.
    assert_eq!(
        &ranking[10..],
        &[State::DSy, State::DOy],
        "the two weakest are no longer Δsy, Δoy:\n{shown}"
    );
}

/// With the default a-priori 1σ (1′ angles, 100 ppm, 0.1 °/h) the scaled ranking's top
/// five coefficients are exactly the paper's five. This depends on those priors (the paper
/// states none) and is checked so that a change of the defaults is noticed.
#[test]
fn scaled_ranking_with_default_priors_puts_the_papers_five_on_top() {
    let r = scheme_ii();
    let ranking = r.coefficient_ranking_scaled();
    let shown = table(&r, &ranking);
    let mut top: Vec<State> = ranking[..5].to_vec();
    top.sort();
    let mut paper = vec![State::Kg0X, State::Kg0Z, State::DSx, State::DOz, State::KY];
    paper.sort();
    assert_eq!(top, paper, "scaled ranking:\n{shown}");
}
