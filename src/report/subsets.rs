//! The report page of a subsets analysis: the state-subset ranking with schemes II-V marked.

use super::{Assumption, Claim, Contribution, Verdict};
use crate::cmd::subsets::{arcsec, consider_rss, label, run, shown_rows, write_figures};
use alignlab_model::units::DEG_PER_H;
use alignlab_report::{Align, Table, format_sig};
use alignlab_scenario::SubsetsScenario;
use std::fmt::Write as _;
use std::path::Path;

/// V counts as "no better than II" unless its φy total is lower by more than this fraction
/// (the same margin the filter page uses for the Monte Carlo comparison of V and II).
const NO_BETTER_MARGIN: f64 = 0.10;

pub fn write(stem: &str, scenario: &SubsetsScenario, dir: &Path) -> anyhow::Result<Contribution> {
    let out = run(scenario)?;
    super::write_json(dir, stem, &out)?;
    let figures = write_figures(&out, dir, stem)?;
    let page = format!("paper/{stem}.md");
    let mut c = Contribution::new(scenario.title.clone(), page.clone());
    let mut md = format!("# {}\n\n", scenario.title);
    if let Some(d) = &scenario.description {
        let _ = writeln!(md, "{d}\n");
    }
    let f = &scenario.filter;
    let settings = format!(
        "{} candidate subsets: the file's named schemes ({}) and every subset of the 15 states that drops up to {} of the 12 gyro coefficients (held at 0). Profile: {} s of the file's profile, gyro outputs every {} s with {} °/h (1σ) noise, latitude {}°, PWCS segments of {} s from {} s. \
         Bound: Cramér-Rao 1σ of φx, φy, φz at the end, with Table 3's priors. Consider bias: the final misalignment error an omitted state causes when the filter holds it at its assumed value while its true value is Table 3's assumed truth. Total: √(bound² + Σ bias²). Sorted by the φy total.",
        out.table.rows.len(),
        out.named.join(", "),
        out.drop_up_to,
        format_sig(out.table.duration_s, 4),
        format_sig(f.sample_interval_s, 4),
        format_sig(f.noise_sigma / DEG_PER_H, 4),
        scenario.latitude_deg,
        format_sig(scenario.som_segment_s, 4),
        format_sig(scenario.som_first_s, 4),
    );
    let _ = writeln!(md, "{settings}\n");
    c.summary.push(settings);

    let _ = writeln!(md, "## Ranking (top {} and the paper's schemes)\n", out.top);
    let mut t = Table::new([
        "#",
        "Subset",
        "States",
        "SOM rank",
        "SOM σ_min",
        "Bound φx",
        "Bound φy",
        "Bound φz",
        "Consider φy",
        "Total φx",
        "Total φy",
        "Total φz",
    ])
    .with_align(&[
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    let mut headline = Table::new([
        "#",
        "Scheme",
        "SOM rank",
        "SOM σ_min",
        "Bound φy",
        "Consider φy",
        "Total φy",
    ])
    .with_align(&[
        Align::Right,
        Align::Left,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
        Align::Right,
    ]);
    let sec = |x: Option<f64>| {
        let s = arcsec(x);
        if s == "—" { s } else { format!("{s}″") }
    };
    for (k, r) in shown_rows(&out) {
        let name = label(&out, r);
        let bold = out.named.contains(&r.name);
        t.push_row([
            k.to_string(),
            if bold {
                format!("**{name}**")
            } else {
                name.clone()
            },
            r.estimated.len().to_string(),
            r.som_rank.to_string(),
            format_sig(r.som_min_singular_value, 4),
            sec(r.bound[0]),
            sec(r.bound[1]),
            sec(r.bound[2]),
            sec(consider_rss(r, 1)),
            sec(r.total_rss[0]),
            sec(r.total_rss[1]),
            sec(r.total_rss[2]),
        ])?;
        if bold {
            headline.push_row([
                k.to_string(),
                name,
                r.som_rank.to_string(),
                format_sig(r.som_min_singular_value, 4),
                sec(r.bound[1]),
                sec(consider_rss(r, 1)),
                sec(r.total_rss[1]),
            ])?;
        }
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    let _ = writeln!(
        md,
        "Schemes in bold. The full table ({} rows, with every omitted state's bias) is in [{stem}.json]({stem}.json).\n",
        out.table.rows.len()
    );
    c.tables.push((
        format!(
            "The paper's schemes in the subset ranking (of {})",
            out.table.rows.len()
        ),
        headline,
    ));

    // Findings.
    let first = out.table.rows.first();
    if let Some(r) = first {
        let s = format!(
            "Rank 1 of {}: {} (φy total {}).",
            out.table.rows.len(),
            label(&out, r),
            sec(r.total_rss[1])
        );
        let _ = writeln!(md, "{s}\n");
        c.summary.push(s);
    }
    let ii = out.find("II");
    let v = out.find("V");
    let iii = out.find("III");
    let mut ranks = Vec::new();
    for n in ["II", "III", "IV", "V"] {
        if let Some((k, r)) = out.find(n) {
            ranks.push(format!("{} #{k} ({})", label(&out, r), sec(r.total_rss[1])));
        }
    }
    if !ranks.is_empty() {
        let s = format!("The paper's schemes by φy total: {}.", ranks.join(", "));
        let _ = writeln!(md, "{s}\n");
        c.summary.push(s);
    }

    // Figures.
    let _ = writeln!(md, "## Figure\n");
    for fig in &figures {
        c.add_figure(&mut md, &fig.stem, &fig.caption);
    }

    // Claims.
    if let (Some((kii, rii)), Some((kv, rv))) = (ii, v) {
        let (tii, tv) = (rii.total_rss[1], rv.total_rss[1]);
        if let (Some(tii), Some(tv)) = (tii, tv) {
            let largest = out
                .named
                .iter()
                .filter_map(|n| out.find(n))
                .max_by(|a, b| {
                    a.1.som_min_singular_value
                        .total_cmp(&b.1.som_min_singular_value)
                })
                .map(|(_, r)| r.name.clone());
            c.claims.push(Claim {
                claim: "The subset with the largest singular values (scheme V, dropping Δsy and Δoy) does not improve the azimuth accuracy (Sec. 3.2, Table 2)".into(),
                verdict: if tv >= tii * (1.0 - NO_BETTER_MARGIN) {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                },
                evidence: format!(
                    "SOM σ_min {} for V against {} for II ({}); φy total {} (V, #{kv}) against {} (II, #{kii}).",
                    format_sig(rv.som_min_singular_value, 4),
                    format_sig(rii.som_min_singular_value, 4),
                    if largest.as_deref() == Some("V") {
                        "the largest of the paper's schemes"
                    } else {
                        "not the largest of the paper's schemes"
                    },
                    sec(Some(tv)),
                    sec(Some(tii))
                ),
                decided_by: page.clone(),
            });
        }
    }
    if let (Some((kii, rii)), Some((kiii, riii))) = (ii, iii)
        && let (Some(tii), Some(tiii)) = (rii.total_rss[1], riii.total_rss[1])
    {
        c.claims.push(Claim {
            claim: "The virtual (gyro-axes) platform frame of scheme III improves the azimuth accuracy over scheme II (Sec. 3.3)".into(),
            verdict: if tiii < tii * (1.0 - NO_BETTER_MARGIN) {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            evidence: format!(
                "φy total {} (III, #{kiii}) against {} (II, #{kii}); III's omitted Δsx, Δox, Δoz vanish by construction of its frame, so it carries no consider bias.",
                sec(Some(tiii)),
                sec(Some(tii))
            ),
            decided_by: page.clone(),
        });
    }
    if !c.claims.is_empty() {
        let _ = writeln!(md, "## Claims\n");
        md.push_str(&c.claims_markdown()?);
        md.push('\n');
    }

    c.assumptions = vec![
        Assumption {
            what: "Magnitudes of the omitted states (consider bias)".into(),
            value:
                "Table 3's assumed truth (Δsy = Δoy = Δox = 1′, coefficients of navigation grade)"
                    .into(),
            source: format!("analyses/{stem}.toml"),
        },
        Assumption {
            what: "Generated subsets".into(),
            value: format!(
                "every subset dropping up to {} of the 12 coefficients, held at 0, platform frame",
                out.drop_up_to
            ),
            source: format!("analyses/{stem}.toml"),
        },
    ];
    c.finish_page(md, stem, dir, "")?;
    Ok(c)
}
