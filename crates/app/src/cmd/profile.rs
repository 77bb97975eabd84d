//! `alignlab profile`: the rotation profile an analysis file flies, written as a profile
//! table (`t_s, rate_deg_s` or `t_s, azimuth_deg`) and, where it is a sequence of
//! constant-rate turns, as PSINS `attrottt` rows — the formats the `[profile]` kinds
//! `tabulated` and `attrottt` read (docs/data.md).

use alignlab_scenario::{Analysis, ResolvedProfile};

/// The profiles of an analysis, by name: the `[profile]` of a filter or sensitivity file,
/// every case of an observability file, every profile of a subsets file.
pub fn profiles(a: &Analysis) -> Vec<(String, ResolvedProfile)> {
    match a {
        Analysis::Filter(f) => vec![("profile".into(), f.profile.clone())],
        Analysis::Sensitivity(s) => vec![("profile".into(), s.profile.clone())],
        Analysis::Observability(o) => o
            .cases
            .iter()
            .map(|c| (c.name.clone(), c.profile.clone()))
            .collect(),
        Analysis::Subsets(s) => vec![("profile".into(), s.filter.profile.clone())],
        _ => Vec::new(),
    }
}
