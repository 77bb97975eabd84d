//! The JSON shape the CLI and the report crate rely on.

use alignlab_model::units::DEG;
use alignlab_model::{PlatformModel, RotationProfile, Site};

const STATE_NAMES: [&str; 15] = [
    "phi_x", "phi_y", "phi_z", "k_x", "k_y", "k_z", "kg0_x", "kg0_y", "kg0_z", "d_sx", "d_sy",
    "d_sz", "d_ox", "d_oy", "d_oz",
];
use alignlab_sensitivity::{OutputWindow, SensitivityConfig, SensitivityProblem, WindowEnd};
use serde_json::Value;

fn result_json() -> (String, Value) {
    let model = PlatformModel::new(Site::new(45.0 * DEG).unwrap(), RotationProfile::scheme_ii());
    let config = SensitivityConfig {
        window: OutputWindow {
            start_s: 0.0,
            end: WindowEnd::AtTime(20.0),
        },
        ..SensitivityConfig::new(&alignlab_model::printed::STATES)
    };
    let r = SensitivityProblem::new(model, &config)
        .unwrap()
        .analyze()
        .unwrap();
    let text = serde_json::to_string(&r).unwrap();
    let value = serde_json::from_str(&text).unwrap();
    (text, value)
}

/// Byte offsets of `"name":` inside `section` of `text`, in the order of `names`.
fn offsets(text: &str, section: &str, names: &[&str]) -> Vec<usize> {
    let start = text
        .find(&format!("\"{section}\":"))
        .expect("section present");
    names
        .iter()
        .map(|n| {
            start
                + text[start..]
                    .find(&format!("\"{n}\":"))
                    .expect("name present")
        })
        .collect()
}

#[test]
fn has_the_documented_shape_in_eq_18_order() {
    let (text, v) = result_json();
    let times = v["times_s"].as_array().unwrap();
    assert_eq!(times.len(), 21);
    assert_eq!(times[20].as_f64(), Some(20.0));
    let os = v["output_sensitivity"].as_object().unwrap();
    assert_eq!(os.len(), 15);
    for name in STATE_NAMES {
        for out in ["dIx", "dIz"] {
            assert_eq!(os[name][out].as_array().unwrap().len(), 21, "{name}.{out}");
        }
        let c = &v["characteristic"][name];
        assert!(c["raw"].as_f64().unwrap() >= 0.0);
        assert!(c["scaled"].as_f64().unwrap() >= 0.0);
        assert!(v["nominal"][name].is_number());
        assert!(v["prior_sigma"][name].is_number());
    }
    assert_eq!(
        v["output_sensitivity"]["kg0_x"]["dIx"][7].as_f64(),
        Some(1.0)
    );
    assert_eq!(
        v["output_sensitivity"]["kg0_x"]["dIz"][7].as_f64(),
        Some(0.0)
    );
    // Key order in the text is Eq. 18 order (maps are written in that order).
    for section in [
        "output_sensitivity",
        "characteristic",
        "nominal",
        "prior_sigma",
    ] {
        let o = offsets(&text, section, &STATE_NAMES);
        assert!(o.windows(2).all(|w| w[0] < w[1]), "{section} out of order");
    }
    for key in ["raw", "scaled"] {
        assert_eq!(v["ranking"][key].as_array().unwrap().len(), 15);
    }
    for key in ["coefficients_raw", "coefficients_scaled"] {
        assert_eq!(v["ranking"][key].as_array().unwrap().len(), 12);
    }
    assert_eq!(v["ranking"]["raw"][0], "kg0_x");
    let int = &v["integration"];
    assert_eq!(int["method"], "rk4");
    assert_eq!(int["sample_interval_s"].as_f64(), Some(1.0));
    assert_eq!(int["substeps"].as_u64(), Some(2));
    assert_eq!(int["step_s"].as_f64(), Some(0.5));
    let conv = &int["convergence"];
    assert_eq!(conv["halved_step_s"].as_f64(), Some(0.25));
    assert!(conv["max_relative_change"].as_f64().unwrap() < 1e-6);
    assert!(STATE_NAMES.contains(&conv["worst_state"].as_str().unwrap()));
    assert!(["dIx", "dIz"].contains(&conv["worst_output"].as_str().unwrap()));
    assert_eq!(v["characteristic_norm"]["kind"], "sample_sum");
    assert_eq!(v["nominal_output"]["dIx"].as_array().unwrap().len(), 21);
}
