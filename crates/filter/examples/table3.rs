//! Print Table 3-style numbers for the default scenario (a development aid; the CLI is the
//! real front end). Usage: `cargo run --release -p alignlab-filter --example table3 [runs]
//! [gyro] [random]` (`gyro` selects the gyro-axes transport frame for the truth, `random` draws
//! each run's prior mean from the prior).

use alignlab_filter::{FilterConfig, MonteCarloConfig, Scheme, TransportFrame, analyze};
use alignlab_model::units::ARCSEC;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let runs = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(200);
    let mut config = FilterConfig::default();
    if args.iter().any(|a| a == "gyro") {
        config.transport_frame = TransportFrame::GyroAxes;
    }
    let scenario = config
        .build()
        .expect("the default set-up with either premise is valid");
    let mc = MonteCarloConfig {
        runs,
        randomize_prior: args.iter().any(|a| a == "random"),
        ..MonteCarloConfig::default()
    };
    let t = std::time::Instant::now();
    let schemes = Scheme::paper(scenario.model.states());
    let a = analyze(&scenario, &schemes, &mc).expect("analysis");
    eprintln!(
        "analysis of {runs} runs: {:.2} s",
        t.elapsed().as_secs_f64()
    );
    for s in &a.report.schemes {
        println!(
            "scheme {} ({} states), NEES {:.2} in [{:.2}, {:.2}]",
            s.name,
            s.states.len(),
            s.nees.mean,
            s.nees.lower,
            s.nees.upper
        );
        for name in ["phi_x", "phi_y", "phi_z"] {
            let g = |m: &alignlab_filter::StateMap| m.get(name).unwrap_or(f64::NAN) / ARCSEC;
            println!(
                "  {name}: single {:9.4}″  rms {:9.4}″  mean {:9.4}″  σ {:9.4}″  bound {:9.4}″  var. red. {:.4}",
                g(&s.single_run_error),
                g(&s.mc_rms),
                g(&s.mc_mean),
                g(&s.filter_sigma),
                g(&s.bound),
                s.variance_reduction.get(name).unwrap_or(f64::NAN)
            );
        }
        for (c, m) in &s.consider.0 {
            println!(
                "  consider {c:15}: φx {:9.4}″ φy {:9.4}″ φz {:9.4}″",
                m.get("phi_x").unwrap_or(f64::NAN) / ARCSEC,
                m.get("phi_y").unwrap_or(f64::NAN) / ARCSEC,
                m.get("phi_z").unwrap_or(f64::NAN) / ARCSEC
            );
        }
    }
    println!("{}", serde_json_like(&a.report.frame));
}

fn serde_json_like(f: &alignlab_filter::FrameSummary) -> String {
    format!(
        "frame: θ = {:?} rad, 2nd-order residual {:.3e} rad, exact Δsx',Δox',Δoz' {:?}, dynamics mismatch {:?} rad/s, output mismatch {:?} rad/s",
        f.theta,
        f.second_order_residual,
        f.exact_zeroed_angles,
        f.dynamics_mismatch,
        f.output_mismatch
    )
}
