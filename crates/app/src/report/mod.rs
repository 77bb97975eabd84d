//! `alignlab report`: run every analysis file and write `reports/`: an index (Markdown and a
//! self-contained HTML page), and per analysis a page with its tables and figures beside the
//! paper's numbers, plus the JSON results.
//!
//! Deterministic: the same inputs give byte-identical files. No timestamps are written; the
//! version and a hash of every input file are recorded instead.

pub(crate) mod conclusions;
pub(crate) mod design;
mod evidence;
pub(crate) mod filter;
mod mechanisation;
pub(crate) mod observability;
pub(crate) mod sensitivity;
pub(crate) mod subsets;
pub(crate) mod sweep;

use crate::load::{BadInput, EmbeddedFiles, RelativeFiles};
use crate::work::Limits;
use alignlab_report::{Table, format_compact};
use alignlab_scenario::FileSource;
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::time::Instant;

include!(concat!(env!("OUT_DIR"), "/embedded_analyses.rs"));

/// The contents of an embedded file of `analyses/`.
pub fn embedded(name: &str) -> Option<&'static str> {
    let name = name.strip_prefix("./").unwrap_or(name);
    EMBEDDED_ANALYSES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The embedded analysis file (one of the paper's, e.g. `table3.toml`) whose content
/// `text` is: the same TOML document, whatever its comments, layout or file name. A copy
/// written by `alignlab init` is the paper's file; an edited copy is not, so that the
/// paper's values and claims are only compared with the paper's own scenarios.
pub fn paper_file(text: &str) -> Option<&'static str> {
    use std::sync::OnceLock;
    static PARSED: OnceLock<Vec<(&'static str, toml::Table)>> = OnceLock::new();
    let parsed = PARSED.get_or_init(|| {
        EMBEDDED_ANALYSES
            .iter()
            .filter(|(n, _)| n.ends_with(".toml"))
            .filter_map(|(n, t)| t.parse::<toml::Table>().ok().map(|t| (*n, t)))
            .collect()
    });
    let doc = text.parse::<toml::Table>().ok()?;
    parsed.iter().find(|(_, t)| *t == doc).map(|(n, _)| *n)
}

/// The order of the paper's analyses in the report; other files follow by name.
const PREFERRED_ORDER: &[&str] = &[
    "table1",
    "table2",
    "figs2-6",
    "table3",
    "table3-paper-noise",
    "mechanisation",
    "subsets",
    "sweep-ramp",
    "sweep-families",
    "sweep-families-levelled",
    "design-360",
    "design-360-levelled",
    "design-360-bias",
    "design-600",
];

/// One analysis file to run.
pub struct Source {
    /// File name, e.g. `table1.toml`.
    pub name: String,
    /// File stem, e.g. `table1`.
    pub stem: String,
    /// The TOML text.
    pub text: String,
    /// Where it came from (for messages).
    pub origin: PathBuf,
    /// How its referenced files are read.
    pub files: Box<dyn FileSource>,
    /// `report --set` overrides that apply to this file (it has the key).
    pub set: Vec<String>,
}

impl std::fmt::Debug for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Source")
            .field("name", &self.name)
            .field("origin", &self.origin)
            .field("set", &self.set)
            .finish_non_exhaustive()
    }
}

/// Whether the TOML document `doc` has the dotted key `path` (array components by index).
fn has_key(doc: &toml::Value, path: &[String]) -> bool {
    let Some((first, rest)) = path.split_first() else {
        return true;
    };
    let child = match doc {
        toml::Value::Table(t) => t.get(first),
        toml::Value::Array(a) => first.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    };
    child.is_some_and(|c| has_key(c, rest))
}

/// `report --set KEY=VALUE`: give each override to every analysis file that has its key; a
/// key that no file has is an error naming it.
pub fn apply_overrides(sources: &mut [Source], set: &[String]) -> anyhow::Result<()> {
    for spec in set {
        let o = alignlab_scenario::Override::parse(spec)?;
        let mut used = false;
        for src in sources.iter_mut() {
            let Ok(doc) = src.text.parse::<toml::Table>() else {
                continue;
            };
            if has_key(&toml::Value::Table(doc), &o.path) {
                src.set.push(spec.clone());
                used = true;
            }
        }
        if !used {
            return Err(BadInput(format!(
                "--set {spec}: no analysis file has the key {}",
                o.path.join(".")
            ))
            .into());
        }
    }
    Ok(())
}

/// Whether a paper's claim holds in our reproduction.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Holds,
    #[allow(
        dead_code,
        reason = "for claims that hold in part (sensitivity, filter pages)"
    )]
    Partly,
    DoesNotHold,
}

impl Verdict {
    pub fn text(self) -> &'static str {
        match self {
            Self::Holds => "holds",
            Self::Partly => "partly holds",
            Self::DoesNotHold => "does not hold",
        }
    }
}

/// One of the paper's claims, checked.
#[derive(Debug)]
pub struct Claim {
    pub claim: String,
    pub verdict: Verdict,
    pub evidence: String,
    /// Page or figure that decides it, relative to the report folder.
    pub decided_by: String,
}

/// A value the paper does not state, and what we chose.
#[derive(Debug)]
pub struct Assumption {
    pub what: String,
    pub value: String,
    pub source: String,
}

/// A figure written by an analysis, relative to the report folder.
#[derive(Debug)]
pub struct FigureLink {
    pub png: String,
    pub svg: String,
    pub caption: String,
}

/// What one analysis contributes to the report.
#[derive(Debug)]
pub struct Contribution {
    pub title: String,
    /// The analysis page, relative to the report folder.
    pub page: String,
    /// Short paragraphs for the index.
    pub summary: Vec<String>,
    /// Headline tables for the index.
    pub tables: Vec<(String, Table)>,
    pub figures: Vec<FigureLink>,
    pub claims: Vec<Claim>,
    pub assumptions: Vec<Assumption>,
    /// The model the page ran under (and its target), named in the index's section title,
    /// table captions and figure captions; `None` for a page over several models.
    pub model: Option<String>,
    /// The reading the page's numbers are at, where two pages of one kind differ by it (the
    /// filter's noise): labels the page's claims in the index.
    pub reading: Option<String>,
    /// Whether the page's file is one of the paper's: its settings are then "not stated by
    /// the paper", otherwise simply the file's.
    pub of_paper: bool,
}

/// The line under a page's title that names the model it ran under and, where the analysis
/// has one, its target.
pub fn model_line(
    model: &alignlab_model::ModelKind,
    target: Option<&alignlab_model::Target>,
) -> String {
    let info = model.info();
    let target = target.map_or_else(String::new, |t| format!("; target: {}", t.label()));
    format!(
        "*Model: `{}` ({}){target}.*\n\n",
        info.name,
        info.description.trim_end_matches('.')
    )
}

/// The rotation profile of a scenario in words, from its resolved values: "the ramp
/// ω = 0.5 °/s + 0.002778 °/s² · t", "a tabulated profile of 41 samples (0 … 0.8 °/s)", with
/// its revolutions and the time they take.
pub fn profile_text(p: &alignlab_scenario::ResolvedProfile) -> String {
    use alignlab_model::RotationProfile as P;
    let d = |rad: f64| format_compact(rad.to_degrees(), 4);
    let range = |rates: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = rates.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            (a.min(r), b.max(r))
        });
        format!("{} … {} °/s", d(lo), d(hi))
    };
    let shape = match &p.profile {
        P::Constant { rate } => format!("a constant {} °/s", d(*rate)),
        P::Ramp {
            initial_rate,
            acceleration,
        } => format!(
            "the ramp ω = {} °/s + {} °/s² · t",
            d(*initial_rate),
            d(*acceleration)
        ),
        P::Piecewise { segments, .. } => format!(
            "a piecewise-constant profile of {} segment(s) ({})",
            segments.len(),
            range(&mut segments.iter().map(|s| s.rate))
        ),
        P::Sinusoidal {
            mean_rate,
            amplitude,
            period_s,
            ..
        } => format!(
            "the sinusoid ω = {} °/s + {} °/s · sin(2πt / {} s + φ)",
            d(*mean_rate),
            d(*amplitude),
            format_compact(*period_s, 4)
        ),
        P::Tabulated { times_s, rates, .. } => format!(
            "a tabulated profile of {} samples ({})",
            times_s.len(),
            range(&mut rates.iter().copied())
        ),
    };
    match p.revolutions {
        Some(n) => format!(
            "{shape}, {} revolution(s) in {} s",
            format_compact(n, 4),
            format_compact(p.end_s, 6)
        ),
        None => format!("{shape}, flown for {} s", format_compact(p.end_s, 6)),
    }
}

/// The short label of a model and target for captions: `levelled`, `levelled, target gyro
/// azimuth (φy + Δox)`.
pub fn model_label(
    model: &alignlab_model::ModelKind,
    target: Option<&alignlab_model::Target>,
) -> String {
    match target {
        Some(t) => format!("{}, target {}", model.name(), t.label()),
        None => model.name().to_owned(),
    }
}

impl Contribution {
    /// Name the model (and target) of the page in the index and the figure captions.
    #[must_use]
    pub fn with_model(mut self, label: String) -> Self {
        self.model = Some(label);
        self
    }

    /// Mark the page as one of the paper's files or not.
    #[must_use]
    pub fn with_paper_file(mut self, of_paper: bool) -> Self {
        self.of_paper = of_paper;
        self
    }

    /// `caption` with the page's model in front (when it has one).
    fn captioned(&self, caption: &str) -> String {
        match &self.model {
            Some(m) if !caption.starts_with("Model ") => format!("Model {m}. {caption}"),
            Some(_) => caption.to_owned(),
            None => caption.to_owned(),
        }
    }

    /// Show the figure `paper/<stem>.png` (and its SVG) on the page `md`, and list it for
    /// the index.
    pub fn add_figure(&mut self, md: &mut String, stem: &str, caption: &str) {
        let caption = &self.captioned(caption);
        md.push_str(&format!(
            "![{caption}]({stem}.png)\n\n*{caption}* ([SVG]({stem}.svg))\n\n"
        ));
        self.figures.push(FigureLink {
            png: format!("paper/{stem}.png"),
            svg: format!("paper/{stem}.svg"),
            caption: caption.to_owned(),
        });
    }

    /// The claims as a Markdown table (claim, verdict, evidence).
    pub fn claims_markdown(&self) -> anyhow::Result<String> {
        let mut t = Table::new(["Claim", "Verdict", "Evidence"]);
        for c in &self.claims {
            t.push_row([
                c.claim.clone(),
                c.verdict.text().to_owned(),
                c.evidence.clone(),
            ])?;
        }
        Ok(t.to_markdown())
    }

    /// The assumptions as a Markdown table (quantity, value).
    pub fn assumptions_markdown(&self) -> anyhow::Result<String> {
        let mut t = Table::new(["Quantity", "Value"]);
        for a in &self.assumptions {
            t.push_row([a.what.clone(), a.value.clone()])?;
        }
        Ok(t.to_markdown())
    }

    /// End the page `md` with its assumptions table and the source line, and write it to
    /// `dir/<stem>.md`. `detail` follows the JSON link (e.g. what the JSON holds).
    pub fn finish_page(
        &self,
        mut md: String,
        stem: &str,
        dir: &Path,
        detail: &str,
    ) -> anyhow::Result<()> {
        if self.of_paper {
            md.push_str("## Assumptions (not stated by the paper)\n\n");
        } else {
            md.push_str("## Settings of the file\n\n");
        }
        md.push_str(&self.assumptions_markdown()?);
        md.push('\n');
        md.push_str(&format!(
            "Source: {}. Machine-readable results: [{stem}.json]({stem}.json){detail}.\n",
            source_link(stem)
        ));
        write_page(dir, stem, &md)
    }

    pub fn new(title: impl Into<String>, page: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            page: page.into(),
            summary: Vec::new(),
            tables: Vec::new(),
            figures: Vec::new(),
            claims: Vec::new(),
            assumptions: Vec::new(),
            model: None,
            reading: None,
            of_paper: true,
        }
    }
}

/// The link, from a page of `paper/`, to the copy of its analysis file in the report's
/// `analyses/` folder (so the link works wherever the report is written).
pub fn source_link(stem: &str) -> String {
    format!("[analyses/{stem}.toml](../analyses/{stem}.toml)")
}

/// Write the page `md` as `dir/<stem>.md` and, rendered, as `dir/<stem>.html` (with links
/// back to the index and to the Markdown).
pub fn write_page(dir: &Path, stem: &str, md: &str) -> anyhow::Result<()> {
    alignlab_report::write_text(&dir.join(format!("{stem}.md")), md)?;
    let md_name = format!("{stem}.md");
    let html = alignlab_report::markdown_to_html(
        md,
        &[
            ("../index.html", "← Report index"),
            (&md_name, "Markdown source of this page"),
        ],
    );
    alignlab_report::write_text(&dir.join(format!("{stem}.html")), &html)?;
    Ok(())
}

/// Write `<stem>.json` into `dir`: the analysis's result document, pretty-printed.
pub fn write_json<T: serde::Serialize>(dir: &Path, stem: &str, value: &T) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    alignlab_report::write_text(&dir.join(format!("{stem}.json")), &text)?;
    Ok(())
}

/// The analysis files: those of `dir`, or the embedded defaults.
pub fn sources(dir: Option<&Path>) -> anyhow::Result<Vec<Source>> {
    let mut out = Vec::new();
    match dir {
        Some(dir) => {
            let rd = std::fs::read_dir(dir)
                .map_err(|e| BadInput(format!("cannot read {}: {e}", dir.display())))?;
            let mut names: Vec<String> = Vec::new();
            for e in rd {
                let e = e.map_err(|e| BadInput(format!("cannot read {}: {e}", dir.display())))?;
                match e.file_name().into_string() {
                    Ok(n) if n.ends_with(".toml") => names.push(n),
                    Ok(_) => {}
                    // The report names its pages after the files: a name that is not UTF-8
                    // cannot be one, and is not skipped without a word.
                    Err(n) if n.to_string_lossy().ends_with(".toml") => {
                        return Err(BadInput(format!(
                            "{}: the file name is not UTF-8; rename it to run it in the report",
                            crate::observe::escape(&dir.join(&n).display().to_string())
                        ))
                        .into());
                    }
                    Err(_) => {}
                }
            }
            names.sort();
            for name in names {
                let path = dir.join(&name);
                let text = crate::load::read_input(&path).map_err(BadInput)?;
                out.push(Source {
                    stem: name.trim_end_matches(".toml").to_owned(),
                    name,
                    text,
                    origin: path,
                    files: Box::new(RelativeFiles {
                        base: dir.to_path_buf(),
                    }),
                    set: Vec::new(),
                });
            }
        }
        None => {
            for (name, text) in EMBEDDED_ANALYSES
                .iter()
                .filter(|(n, _)| n.ends_with(".toml"))
            {
                out.push(Source {
                    stem: name.trim_end_matches(".toml").to_owned(),
                    name: (*name).to_owned(),
                    text: (*text).to_owned(),
                    origin: PathBuf::from("analyses").join(name),
                    files: Box::new(EmbeddedFiles),
                    set: Vec::new(),
                });
            }
        }
    }
    if out.is_empty() {
        return Err(BadInput("no analysis files (*.toml) found".into()).into());
    }
    out.sort_by_key(|s| {
        (
            PREFERRED_ORDER
                .iter()
                .position(|p| *p == s.stem)
                .unwrap_or(PREFERRED_ORDER.len()),
            s.stem.clone(),
        )
    });
    Ok(out)
}

/// Run every analysis and write the report's files into the folder `out`.
pub fn build_report(
    out: &Path,
    sources: &[Source],
    quiet: bool,
    limits: Limits,
) -> anyhow::Result<()> {
    // Load and estimate everything before running anything.
    let mut analyses = Vec::with_capacity(sources.len());
    // The files each analysis reads (a tabulated profile's CSV), copied beside it below.
    let mut inputs: Vec<Vec<(String, String)>> = Vec::with_capacity(sources.len());
    for src in sources {
        let files = crate::load::Recording::new(src.files.as_ref());
        let analysis = crate::load::analysis_from_text(&src.text, &src.origin, &src.set, &files)?;
        crate::work::check(&analysis, None, limits)
            .with_context(|| src.origin.display().to_string())?;
        analyses.push(analysis);
        inputs.push(files.read.into_inner());
    }
    let paper = out.join("paper");
    std::fs::create_dir_all(&paper)
        .with_context(|| format!("cannot create {}", paper.display()))?;
    let mut contributions = Vec::new();
    let total = Instant::now();
    for (i, (src, analysis)) in sources.iter().zip(&analyses).enumerate() {
        crate::observe::check_interrupt()?;
        let start = Instant::now();
        // The paper's claims are judged, and its values compared, on its own files only.
        let of_paper = paper_file(&src.text).is_some();
        let contribution = crate::kinds::entry(analysis)
            .run_page(&src.stem, analysis, &paper, of_paper)
            .unwrap_or_else(|| unreachable!("entry() holds the analysis"))
            .with_context(|| src.origin.display().to_string())?;
        if !quiet {
            crate::observe::note(&format!(
                "[{}/{}] {} ({}) … {:.2} s",
                i + 1,
                sources.len(),
                src.name,
                analysis.kind(),
                start.elapsed().as_secs_f64()
            ));
        }
        contributions.push(contribution);
    }
    // The analysis files beside the pages, so that their links work wherever `out` is.
    // The files they read go where the copy names them (relative to `analyses/`), so that
    // `alignlab <command> analyses/<file>` runs from the report folder as it did from the
    // user's.
    let mut copied: Vec<(String, String)> = Vec::new();
    for (src, files) in sources.iter().zip(&inputs) {
        alignlab_report::write_text(&out.join("analyses").join(&src.name), &src.text)?;
        for (path, text) in files {
            // An analysis file another one names (a conclusions file's) is copied already.
            if sources
                .iter()
                .any(|s| inside_report(path) == Some(Path::new("analyses").join(&s.name)))
            {
                continue;
            }
            let Some(rel) = inside_report(path) else {
                crate::observe::note(&format!(
                    "warning: {}: the file it reads, {}, lies outside the report folder's \
                     reach from analyses/, so it is not copied; the copy of the analysis runs \
                     only where that path resolves",
                    src.origin.display(),
                    crate::observe::escape(path)
                ));
                continue;
            };
            alignlab_report::write_text(&out.join(&rel), text)?;
            let shown = rel.to_string_lossy().replace('\\', "/");
            if !copied.iter().any(|(p, _)| *p == shown) {
                copied.push((shown, text.clone()));
            }
        }
    }
    alignlab_report::write_text(
        &out.join("installation-angles.svg"),
        include_str!("../../../../docs/installation-angles.svg"),
    )?;
    write_index(out, sources, &contributions, &copied)?;
    if !quiet {
        crate::observe::note(&format!(
            "report built in {:.2} s",
            total.elapsed().as_secs_f64()
        ));
    }
    Ok(())
}

/// FNV-1a, 64 bit: a stable fingerprint of each input file for the report's provenance.
fn fnv1a(text: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The index's title and first paragraph: a reproduction of the paper when every file is
/// one of the paper's, a report on the user's analyses (named by their titles) otherwise.
fn index_heading(sources: &[Source], parts: &[Contribution]) -> (String, String) {
    let layout = "Each section links to its page with the full tables and the figures (PNG and \
                  SVG); click a figure to see it at full size. The report is a folder of static \
                  pages: `index.html` and `paper/*.html` open from the disk in any browser, the \
                  same pages are in Markdown (`index.md`, `paper/*.md`), and each page links the \
                  analysis file that produced it (copied into `analyses/`, with the files it \
                  reads, so that it runs again from there) and its JSON results.";
    let of_paper = sources
        .iter()
        .filter(|s| paper_file(&s.text).is_some())
        .count();
    let theirs: Vec<String> = sources
        .iter()
        .zip(parts)
        .filter(|(s, _)| paper_file(&s.text).is_none())
        .map(|(s, p)| format!("{} (`{}`)", p.title, s.name))
        .collect();
    if theirs.is_empty() {
        (
            "alignlab — reproduction of Cao, Tang & Wang (2018), alignment of platform INS by \
             azimuth rotation"
                .to_owned(),
            format!(
                "Every number the paper states stands beside ours with its relative difference. \
                 {layout}"
            ),
        )
    } else if of_paper == 0 {
        let title = if theirs.len() == 1 {
            format!("alignlab — {}", parts[0].title)
        } else {
            format!(
                "alignlab — {} analyses of azimuth-rotation alignment",
                theirs.len()
            )
        };
        (
            title,
            format!(
                "The analyses of this report: {}. None of the files is one of the paper's \
                 (Cao, Tang & Wang, 2018), so no claim of the paper is judged and no value of \
                 the paper is compared here; every setting shown is the file's own. {layout}",
                theirs.join("; ")
            ),
        )
    } else {
        (
            "alignlab — your analyses beside the reproduction of Cao, Tang & Wang (2018)"
                .to_owned(),
            format!(
                "{} the paper's own (their claims are judged, their numbers stand beside the \
                 paper's); the others are yours: {}. Claims of the paper are judged on the \
                 paper's files only. {layout}",
                if of_paper == 1 {
                    "One of the files is".to_owned()
                } else {
                    format!("{of_paper} of the files are")
                },
                theirs.join("; ")
            ),
        )
    }
}

/// Where, relative to the report folder, a file that an analysis copied into `analyses/`
/// names as `path` lies; `None` when that is outside the report folder (an absolute path, or
/// one that climbs out of it).
fn inside_report(path: &str) -> Option<PathBuf> {
    use std::path::Component;
    let p = Path::new(path);
    let mut parts: Vec<std::ffi::OsString> = vec!["analyses".into()];
    for c in p.components() {
        match c {
            Component::Normal(n) => parts.push(n.to_owned()),
            Component::CurDir => {}
            Component::ParentDir => {
                parts.pop()?;
            }
            Component::RootDir | Component::Prefix(_) => return None,
        }
    }
    // Never over a file of the report itself (its pages, index, manifest).
    let first = parts.first()?.to_string_lossy().into_owned();
    let reserved = parts.len() == 1
        && (first.starts_with("index.") || first.starts_with('.') || first.ends_with(".svg"));
    if first == "paper" || reserved {
        return None;
    }
    Some(parts.iter().collect())
}

fn write_index(
    out: &Path,
    sources: &[Source],
    parts: &[Contribution],
    copied: &[(String, String)],
) -> anyhow::Result<()> {
    let (title, intro) = index_heading(sources, parts);
    let mut md = format!("# {title}\n\n{intro}\n\n");

    // Claims, each labelled with the analysis (and the reading) it comes from: two pages
    // may judge one claim at two readings (Table 3 at two noise densities).
    let mut claims = Table::new(["Claim (paper)", "Verdict", "Evidence", "From (reading)"]);
    // Two analyses may check the same claim on the same numbers (both sweeps evaluate the
    // reference schemes): list each identical claim once, where it first appears.
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for (p, src) in parts.iter().zip(sources) {
        for c in &p.claims {
            if seen.contains(&(c.claim.as_str(), c.evidence.as_str())) {
                continue;
            }
            seen.push((&c.claim, &c.evidence));
            let reading = p
                .reading
                .as_ref()
                .map_or_else(String::new, |r| format!(" — {r}"));
            claims.push_row([
                c.claim.clone(),
                c.verdict.text().to_owned(),
                c.evidence.clone(),
                format!(
                    "`{}`{reading}: [{}]({})",
                    src.name,
                    link_text(&c.decided_by),
                    c.decided_by
                ),
            ])?;
        }
    }
    if !seen.is_empty() {
        md.push_str("## Claims\n\n");
        md.push_str(&claims.to_markdown());
        md.push('\n');
    }

    // Sections.
    for p in parts {
        // The model in the heading, unless the title names it already.
        match &p.model {
            Some(m)
                if !p
                    .title
                    .contains(&format!("model {}", m.split(',').next().unwrap_or(m))) =>
            {
                md.push_str(&format!("## {} (model {m})\n\n", p.title));
            }
            _ => md.push_str(&format!("## {}\n\n", p.title)),
        }
        for para in &p.summary {
            md.push_str(para);
            md.push_str("\n\n");
        }
        for (caption, t) in &p.tables {
            md.push_str(&format!(
                "**{}**\n\n{}\n",
                p.captioned(caption),
                t.to_markdown()
            ));
        }
        for f in &p.figures {
            md.push_str(&format!(
                "![{}]({})\n\n*{}* ([SVG]({}))\n\n",
                f.caption, f.png, f.caption, f.svg
            ));
        }
        md.push_str(&format!(
            "Full page: [{}]({})\n\n",
            link_text(&p.page),
            p.page
        ));
    }

    // Conventions.
    md.push_str("## Conventions\n\n");
    md.push_str(conventions_body());
    md.push('\n');

    // Assumptions: each listed once (two analyses of the same scenario share some).
    let any_paper = parts.iter().any(|p| p.of_paper);
    let mut assumptions = if any_paper {
        Table::new(["Not stated by the paper", "We use", "Where"])
    } else {
        Table::new(["Setting", "Value", "Where"])
    };
    let mut seen: Vec<(&str, &str)> = Vec::new();
    for a in parts.iter().flat_map(|p| &p.assumptions) {
        if seen.contains(&(a.what.as_str(), a.value.as_str())) {
            continue;
        }
        seen.push((&a.what, &a.value));
        assumptions.push_row([a.what.clone(), a.value.clone(), a.source.clone()])?;
    }
    md.push_str(if any_paper {
        "## Assumptions\n\n"
    } else {
        "## Settings\n\n"
    });
    md.push_str(&assumptions.to_markdown());
    md.push('\n');

    // Provenance.
    let mut prov = Table::new(["Input", "FNV-1a 64"]);
    for s in sources {
        let set: String = s.set.iter().map(|o| format!(" `--set {o}`")).collect();
        prov.push_row([
            format!("[{0}](analyses/{0}){set}", s.name),
            format!("{:016x}", fnv1a(&s.text)),
        ])?;
    }
    for (path, text) in copied {
        prov.push_row([
            format!("[{0}]({0}) (read by an analysis)", path),
            format!("{:016x}", fnv1a(text)),
        ])?;
    }
    let version = format!("alignlab {}", env!("CARGO_PKG_VERSION"));
    md.push_str(&format!(
        "## Provenance\n\nWritten by {version} from these inputs (copies beside this page, in \
         `analyses/`):\n\n{}\n",
        prov.to_markdown()
    ));

    alignlab_report::write_text(&out.join("index.md"), &md)?;
    alignlab_report::write_text(
        &out.join("index.html"),
        &alignlab_report::markdown_to_html(&md, &[("index.md", "Markdown source of this page")]),
    )?;
    Ok(())
}

/// How a link to a page or figure of the report reads: `paper/table1.md` → "table1 page",
/// `paper/fig7.png` → "figure fig7" (the same in the Markdown and the HTML index).
fn link_text(target: &str) -> String {
    let name = target.rsplit('/').next().unwrap_or(target);
    match name.rsplit_once('.') {
        Some((stem, "md")) => format!("{stem} page"),
        Some((stem, "png" | "svg")) => format!("figure {stem}"),
        _ => name.to_owned(),
    }
}

/// The conventions (frames, signs, units, indices, state mappings): `docs/conventions.md`
/// without its title, shown on the report's first page and in the README.
pub fn conventions_body() -> &'static str {
    let text = include_str!("../../../../docs/conventions.md");
    text.split_once("\n\n").map_or(text, |(_, body)| body)
}
