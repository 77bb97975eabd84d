//! The committed report in a browser: every link and image of `reports/**/*.html` resolves
//! to a file of the report (so it works from `file://`, without a server and outside the
//! repository), the index links the HTML pages, and the conventions the report and the
//! README state are the same text.

use std::path::{Path, PathBuf};

fn html_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let p = e.unwrap().path();
        if p.is_dir() {
            html_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "html") {
            out.push(p);
        }
    }
}

/// The values of `attr="…"` in `html`, unescaped (`&amp;`).
fn attributes(html: &str, attr: &str) -> Vec<String> {
    let pat = format!(" {attr}=\"");
    let mut out = Vec::new();
    let mut rest = html;
    while let Some(i) = rest.find(&pat) {
        rest = &rest[i + pat.len()..];
        let end = rest.find('"').expect("closing quote");
        out.push(rest[..end].replace("&amp;", "&"));
        rest = &rest[end..];
    }
    out
}

fn ids(html: &str) -> Vec<String> {
    attributes(html, "id")
}

#[test]
fn every_link_of_the_committed_report_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports");
    let mut pages = Vec::new();
    html_files(&root, &mut pages);
    assert!(pages.len() >= 8, "index and the pages: {pages:?}");
    let mut checked = 0;
    let mut broken = Vec::new();
    for page in &pages {
        let html = std::fs::read_to_string(page).unwrap();
        let base = page.parent().unwrap();
        for target in attributes(&html, "href")
            .into_iter()
            .chain(attributes(&html, "src"))
        {
            if target.contains("://") || target.starts_with("mailto:") {
                broken.push(format!("{}: external link {target}", page.display()));
                continue;
            }
            let (path, anchor) = target.split_once('#').unwrap_or((&target, ""));
            let file = if path.is_empty() {
                page.clone()
            } else {
                base.join(path)
            };
            // Inside the report folder, so a copied report keeps working.
            let canon = file.canonicalize();
            match canon {
                Ok(c) if c.starts_with(root.canonicalize().unwrap()) && c.is_file() => {}
                _ => {
                    broken.push(format!("{}: {target}", page.display()));
                    continue;
                }
            }
            if !anchor.is_empty() {
                let text = std::fs::read_to_string(&file).unwrap_or_default();
                if !ids(&text).iter().any(|i| i == anchor) {
                    broken.push(format!("{}: {target} (no such anchor)", page.display()));
                }
            }
            checked += 1;
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
    assert!(checked > 100, "only {checked} links checked");
}

#[test]
fn the_index_links_html_pages_and_every_page_links_back() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("reports");
    let index = std::fs::read_to_string(root.join("index.html")).unwrap();
    let hrefs = attributes(&index, "href");
    let pages: Vec<&String> = hrefs.iter().filter(|h| h.starts_with("paper/")).collect();
    assert!(
        pages.iter().any(|h| h.ends_with("table1.html")),
        "the index links paper/table1.html: {pages:?}"
    );
    assert!(
        !pages.iter().any(|h| h.ends_with(".md")),
        "the HTML index links no Markdown page: {pages:?}"
    );
    for stem in [
        "table1",
        "table2",
        "figs2-6",
        "table3",
        "subsets",
        "sweep-ramp",
    ] {
        let html = std::fs::read_to_string(root.join("paper").join(format!("{stem}.html")))
            .unwrap_or_else(|e| panic!("{stem}.html: {e}"));
        assert!(html.contains("href=\"../index.html\""), "{stem}: link back");
        assert!(
            !html.contains('`'),
            "{stem}: Markdown code spans are rendered, not shown as backticks"
        );
        assert!(html.contains("<table>"), "{stem}: tables rendered");
    }
}

#[test]
fn readme_states_the_conventions_of_the_report() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let conventions = std::fs::read_to_string(dir.join("docs/conventions.md")).unwrap();
    let (_, body) = conventions.split_once("\n\n").unwrap();
    let readme = std::fs::read_to_string(dir.join("README.md")).unwrap();
    let in_readme = body.replace(
        "](installation-angles.svg)",
        "](docs/installation-angles.svg)",
    );
    assert!(
        readme.contains(in_readme.trim()),
        "README's Conventions section is docs/conventions.md (with the figure's path from the root)"
    );
    let index = std::fs::read_to_string(dir.join("reports/index.md")).unwrap();
    assert!(
        index.contains(body.trim()),
        "the report's index states the same conventions"
    );
}
