//! End-to-end tests of `alignlab estimate`: records simulated by the project's own truth
//! model under one model and fitted under all — the generating model has the largest
//! log-likelihood and its innovations' NIS lies inside its interval; bad records are
//! one-line errors naming the file, the line and the column. The Cramér-Rao band holds the
//! truth and matches the filter's σ; a record's own rate column flies the profile it names.

mod common;
use common::{alignlab, stderr, temp_dir};

/// Scheme II's profile and all 15 states, the paper's noise, the defaults of everything else.
fn analysis(model: &str) -> String {
    format!(
        "analysis = \"filter\"\nmodel = \"{model}\"\nlatitude_deg = 45.0\n[profile]\nkind = \"ramp\"\n\
         initial_rate_deg_s = 0.5\nacceleration_deg_s2 = 0.002777777777777778\n[filter]\n\
         sample_interval_s = 1.0\nnoise_sigma_deg_h = 0.01\ntruth_substeps = 4\n\
         [[filter.scheme]]\nname = \"II\"\n"
    )
}

/// A record of the currents simulated under `model` (the truth, and white noise of the
/// analysis's σ drawn with `seed`), as `t_s, dix_deg_h, diz_deg_h`.
fn simulate(model: &str, seed: u64) -> String {
    simulate_with(model, seed, false)
}

/// As [`simulate`], with the rate flown as a fourth column `rate_deg_s` when `rate_column`.
fn simulate_with(model: &str, seed: u64, rate_column: bool) -> String {
    let a = alignlab_scenario::load(&analysis(model), &[], &alignlab_scenario::NoFiles).unwrap();
    let alignlab_scenario::Analysis::Filter(fs) = a else {
        panic!("a filter analysis")
    };
    let setup = fs.simulation(alignlab_filter::TransportFrame::Platform);
    let truth = alignlab_filter::simulate_truth(&setup).unwrap();
    let meas = alignlab_filter::measure(
        &truth,
        setup.noise_sigma(),
        &mut alignlab_filter::run_rng(seed, 0),
    );
    let deg_h = std::f64::consts::PI / 180.0 / 3600.0;
    let mut s = String::from(if rate_column {
        "t_s,dix_deg_h,diz_deg_h,rate_deg_s\n"
    } else {
        "t_s,dix_deg_h,diz_deg_h\n"
    });
    for (t, y) in meas.times.iter().zip(meas.values()) {
        s.push_str(&format!("{t},{},{}", y[0] / deg_h, y[1] / deg_h));
        if rate_column {
            s.push_str(&format!(",{}", 0.5 + 0.002777777777777778 * t));
        }
        s.push('\n');
    }
    s
}

/// The truth at the end of the record simulated under `model`, by state name (SI).
fn final_truth(model: &str) -> Vec<(String, f64)> {
    let a = alignlab_scenario::load(&analysis(model), &[], &alignlab_scenario::NoFiles).unwrap();
    let alignlab_scenario::Analysis::Filter(fs) = a else {
        panic!("a filter analysis")
    };
    let setup = fs.simulation(alignlab_filter::TransportFrame::Platform);
    let truth = alignlab_filter::simulate_truth(&setup).unwrap();
    setup
        .model
        .states()
        .iter()
        .zip(truth.final_state())
        .map(|(s, v)| (s.name().to_owned(), *v))
        .collect()
}

fn estimate_json(
    file: &std::path::Path,
    record: &std::path::Path,
    extra: &[&str],
) -> serde_json::Value {
    let mut args = vec![
        "estimate",
        file.to_str().unwrap(),
        "--record",
        record.to_str().unwrap(),
        "--json",
        "-q",
    ];
    args.extend_from_slice(extra);
    let o = alignlab(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_slice(&o.stdout).unwrap()
}

/// The Cramér-Rao band of the generating model holds the truth at the end of the record
/// (every state within 4σ: 15 states at 4σ miss with probability 1e-3) on five records, and
/// the filter's σ is the band's to 1e-3 (the EKF linearises about its estimate, the band
/// about the prior mean; `levelled` is linear in its states and they agree to 5e-9, the
/// printed model's nonlinear terms move them apart by up to 1.8 %). A rate column equal to the analysis's profile gives the
/// same fit (to 1e-9); with the column, an analysis whose own profile is wrong still fits
/// the record as the flown profile (the same log-likelihood), and without it far worse. The
/// CSV files and figures are written.
#[test]
fn the_cramer_rao_band_holds_the_truth_and_the_flown_column_is_flown() {
    let dir = temp_dir("estimate-crb");
    let file = dir.join("fly.toml");
    std::fs::write(&file, analysis("levelled")).unwrap();
    let truth = final_truth("levelled");
    for seed in 20..25u64 {
        let record = dir.join(format!("levelled-{seed}.csv"));
        std::fs::write(&record, simulate("levelled", seed)).unwrap();
        let doc = estimate_json(&file, &record, &["--models", "levelled"]);
        for e in doc["fits"][0]["estimates"].as_array().unwrap() {
            let name = e["state"].as_str().unwrap();
            let (x, sigma, crb) = (
                e["estimate"].as_f64().unwrap(),
                e["sigma"].as_f64().unwrap(),
                e["crb_sigma"].as_f64().unwrap(),
            );
            let t = truth.iter().find(|(n, _)| n == name).unwrap().1;
            assert!(crb > 0.0 && crb.is_finite(), "{name}: {e}");
            assert!(
                (x - t).abs() <= 4.0 * crb,
                "seed {seed}, {name}: estimate {x}, truth {t}, Cramér-Rao σ {crb}"
            );
            assert!(
                (sigma / crb - 1.0).abs() < 1e-3,
                "seed {seed}, {name}: σ {sigma} against the band's {crb}"
            );
        }
    }
    // A rate column equal to the analysis's profile: the same fit.
    let plain = dir.join("plain.csv");
    let with_rate = dir.join("rate.csv");
    std::fs::write(&plain, simulate_with("levelled", 30, false)).unwrap();
    std::fs::write(&with_rate, simulate_with("levelled", 30, true)).unwrap();
    let ll = |d: &serde_json::Value| {
        d["fits"][0]["innovations"]["log_likelihood"]
            .as_f64()
            .unwrap()
    };
    let a = estimate_json(&file, &plain, &["--models", "levelled"]);
    let b = estimate_json(&file, &with_rate, &["--models", "levelled"]);
    assert!(
        (ll(&a) - ll(&b)).abs() <= 1e-9 * ll(&a).abs(),
        "{} vs {}",
        ll(&a),
        ll(&b)
    );
    assert_eq!(b["flown"]["column"], "rate_deg_s");
    assert!(b["flown"]["max_azimuth_difference"].as_f64().unwrap() < 1e-9);
    assert!(a["flown"].is_null());
    // An analysis flying a constant 1 °/s: the column still flies the recorded ramp.
    let wrong = [
        "--models",
        "levelled",
        "--set",
        "profile={ kind = \"constant\", rate_deg_s = 1.0, duration_s = 400 }",
    ];
    let c = estimate_json(&file, &with_rate, &wrong);
    assert!(
        (ll(&c) - ll(&b)).abs() <= 1e-9 * ll(&b).abs(),
        "{} vs {}",
        ll(&c),
        ll(&b)
    );
    assert!(c["flown"]["max_azimuth_difference"].as_f64().unwrap() > 0.7); // 45° at t = 180 s
    let d = estimate_json(&file, &plain, &wrong);
    assert!(ll(&d) < ll(&b) - 100.0, "{} vs {}", ll(&d), ll(&b));
    // CSV files and figures.
    let (csv, out) = (dir.join("csv"), dir.join("figs"));
    let o = alignlab(&[
        "estimate",
        file.to_str().unwrap(),
        "--record",
        plain.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let hist = std::fs::read_to_string(csv.join("estimate_history.csv")).unwrap();
    let inn = std::fs::read_to_string(csv.join("estimate_innovations.csv")).unwrap();
    assert!(hist.starts_with("model,scheme,t_s,state,unit,estimate,sigma,crb_sigma\n"));
    assert!(inn.starts_with("model,scheme,t_s,output,unit,innovation,sigma,normalised,nis\n"));
    let samples = plain_samples(&plain);
    assert_eq!(hist.lines().count() - 1, 3 * 15 * (samples + 1));
    assert_eq!(inn.lines().count() - 1, 3 * 2 * samples);
    for stem in ["estimate_innovations", "estimate_states"] {
        for ext in ["png", "svg"] {
            assert!(out.join(format!("{stem}.{ext}")).is_file(), "{stem}.{ext}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn plain_samples(record: &std::path::Path) -> usize {
    std::fs::read_to_string(record).unwrap().lines().count() - 1
}

/// Five records per generating model (12 of 12 per model in a wider scan of seeds): the
/// generating model has the largest log-likelihood every time (between levelled and caged
/// by a few units of log-likelihood only: their currents differ little over one ramp), its
/// NIS is inside its 95 % interval every time, and its innovations pass the whiteness test
/// at least 3 times of 5 (11 of 12 in the scan; two outputs at 95 % each).
#[test]
fn the_generating_model_is_the_most_likely_and_its_nis_is_consistent() {
    let dir = temp_dir("estimate");
    let file = dir.join("fly.toml");
    std::fs::write(&file, analysis("levelled")).unwrap();
    for model in ["printed", "levelled", "caged"] {
        let mut white = 0;
        for seed in 7..12u64 {
            let record = dir.join(format!("{model}-{seed}.csv"));
            std::fs::write(&record, simulate(model, seed)).unwrap();
            let o = alignlab(&[
                "estimate",
                file.to_str().unwrap(),
                "--record",
                record.to_str().unwrap(),
                "--json",
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            let doc: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            let fits = doc["fits"].as_array().unwrap();
            assert_eq!(fits.len(), 3);
            let ll: Vec<(String, f64)> = fits
                .iter()
                .map(|f| {
                    (
                        f["model"].as_str().unwrap().to_owned(),
                        f["innovations"]["log_likelihood"].as_f64().unwrap(),
                    )
                })
                .collect();
            assert_eq!(
                doc["most_likely"], model,
                "record of {model}, seed {seed}: {ll:?}"
            );
            let own = fits.iter().find(|f| f["model"] == model).unwrap();
            let inn = &own["innovations"];
            assert_eq!(inn["nis_inside"], true, "{model}, seed {seed}: {inn}");
            white += usize::from(inn["white"] == true);
            assert_eq!(own["estimates"].as_array().unwrap().len(), 15);
        }
        assert!(white >= 3, "{model}: white {white} of 5");
    }
    // The text output names the winner.
    let record = dir.join("printed-7.csv");
    let o = alignlab(&[
        "estimate",
        file.to_str().unwrap(),
        "--record",
        record.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("most likely: printed"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_records_name_the_file_line_and_column() {
    let dir = temp_dir("estimate-bad");
    let file = dir.join("fly.toml");
    std::fs::write(&file, analysis("levelled")).unwrap();
    let good: String = (1..=40).map(|k| format!("{k},0.01,0.02\n")).collect();
    for (name, text, want) in [
        (
            "cols.csv",
            format!("t_s,ix,iz\n{good}"),
            "line 1: expected the header",
        ),
        (
            "nan.csv",
            format!(
                "t_s,dix_deg_h,diz_deg_h\n{}",
                good.replace("5,0.01", "5,NaN")
            ),
            "line 6, column dix_deg_h",
        ),
        (
            "back.csv",
            format!(
                "t_s,dix_deg_h,diz_deg_h\n{}",
                good.replace("5,0.01", "3,0.01")
            ),
            "line 6, column t_s",
        ),
        (
            "width.csv",
            format!(
                "t_s,dix_deg_h,diz_deg_h\n{}",
                good.replace("5,0.01,0.02", "5,0.01")
            ),
            "line 6: 2 fields",
        ),
        (
            "unit.csv",
            format!(
                "t_s,dix_deg_h,diz_deg_h,azimuth\n{}",
                good.replace(",0.02\n", ",0.02,1\n")
            ),
            "line 1: expected the header",
        ),
        (
            "flown-nan.csv",
            format!(
                "t_s,dix_deg_h,diz_deg_h,rate_deg_s\n{}",
                good.replace(",0.02\n", ",0.02,1\n")
                    .replace("7,0.01,0.02,1", "7,0.01,0.02,NaN")
            ),
            "line 8, column rate_deg_s",
        ),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        let o = alignlab(&[
            "estimate",
            file.to_str().unwrap(),
            "--record",
            p.to_str().unwrap(),
        ]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(name) && err.contains(want), "{want}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
