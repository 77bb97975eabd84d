//! A tiny self-contained HTML page builder for `reports/index.html`.
//!
//! The page carries its own small stylesheet, references figures as PNG files beside it
//! (optionally inlining the SVG instead) and contains no timestamps, so regenerating the
//! report from the same results gives the same bytes.

use crate::table::{Table, escape_html};

const CSS: &str = "\
body{font-family:\"DejaVu Sans\",Verdana,system-ui,sans-serif;max-width:1080px;margin:2em auto;\
padding:0 1.2em;color:#1a1a1a;line-height:1.5;background:#fff}\
h1{font-size:1.7em;border-bottom:2px solid #1f77b4;padding-bottom:.25em}\
h2{font-size:1.3em;margin-top:2em;border-bottom:1px solid #ddd;padding-bottom:.15em}\
nav ul{columns:2;padding-left:1.2em}\
table{border-collapse:collapse;margin:1em 0;font-size:.92em;font-variant-numeric:tabular-nums}\
caption{caption-side:top;text-align:left;font-weight:bold;padding-bottom:.3em}\
th,td{padding:.3em .75em;border-bottom:1px solid #ddd;text-align:left}\
thead th{border-bottom:2px solid #444;background:#f6f8fa}\
tbody tr:nth-child(even){background:#fafafa}\
.r{text-align:right}.c{text-align:center}\
figure{margin:1.5em 0;text-align:center}\
figure img,figure svg{max-width:100%;height:auto;border:1px solid #eee}\
figcaption{font-size:.92em;color:#444;margin-top:.4em}\
figcaption a{margin-left:.6em}\
pre{background:#f6f8fa;padding:.8em;overflow-x:auto;font-size:.88em}\
";

/// A figure on the page: a PNG beside the page, optionally shown as inline SVG instead.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureRef {
    /// Path of the PNG relative to the page, e.g. `"fig02.png"`.
    pub png: String,
    /// Optional path of the SVG relative to the page (linked under the caption).
    pub svg: Option<String>,
    /// Caption text (also the image's alt text).
    pub caption: String,
    /// SVG markup to inline instead of the `<img>`, e.g. from
    /// [`crate::render_svg_string`].
    pub inline_svg: Option<String>,
}

impl FigureRef {
    /// A PNG figure with a caption.
    pub fn png(png: impl Into<String>, caption: impl Into<String>) -> Self {
        Self {
            png: png.into(),
            svg: None,
            caption: caption.into(),
            inline_svg: None,
        }
    }

    /// Also links the SVG version.
    pub fn with_svg_link(mut self, svg: impl Into<String>) -> Self {
        self.svg = Some(svg.into());
        self
    }

    /// Shows this SVG markup inline instead of the PNG image.
    pub fn with_inline_svg(mut self, svg: impl Into<String>) -> Self {
        self.inline_svg = Some(svg.into());
        self
    }
}

/// One block of page content.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Block {
    /// A paragraph of plain text (escaped).
    Paragraph(String),
    /// A table with an optional caption.
    Table {
        /// Caption shown above the table.
        caption: Option<String>,
        /// The table.
        table: Table,
    },
    /// A figure.
    Figure(FigureRef),
    /// Preformatted text (escaped), e.g. a command line or a configuration excerpt.
    Preformatted(String),
    /// A paragraph holding one link: `text` (escaped) pointing at `href` (escaped).
    Link {
        /// The link text.
        text: String,
        /// The target, relative to the page.
        href: String,
    },
}

/// A headed section of the page.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Section {
    /// Section heading (an `<h2>`).
    pub heading: String,
    /// Its content.
    pub blocks: Vec<Block>,
}

impl Section {
    /// An empty section.
    pub fn new(heading: impl Into<String>) -> Self {
        Self {
            heading: heading.into(),
            blocks: Vec::new(),
        }
    }

    /// Adds a paragraph.
    pub fn paragraph(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Paragraph(text.into()));
        self
    }

    /// Adds a table with an optional caption.
    pub fn table(mut self, caption: Option<&str>, table: Table) -> Self {
        self.blocks.push(Block::Table {
            caption: caption.map(str::to_string),
            table,
        });
        self
    }

    /// Adds a figure.
    pub fn figure(mut self, figure: FigureRef) -> Self {
        self.blocks.push(Block::Figure(figure));
        self
    }

    /// Adds preformatted text.
    pub fn preformatted(mut self, text: impl Into<String>) -> Self {
        self.blocks.push(Block::Preformatted(text.into()));
        self
    }

    /// Adds a paragraph with one link.
    pub fn link(mut self, text: impl Into<String>, href: impl Into<String>) -> Self {
        self.blocks.push(Block::Link {
            text: text.into(),
            href: href.into(),
        });
        self
    }
}

/// A self-contained HTML page: a title, introductory blocks and headed sections, with a
/// table of contents when there are two or more sections.
///
/// ```
/// use alignlab_report::{FigureRef, HtmlPage, Section, Table};
/// let table = Table::new(["scheme", "rank"]).with_row(["I", "12"]).unwrap();
/// let page = HtmlPage::new("alignlab report")
///     .paragraph("Reproduction of Cao et al. (2018).")
///     .section(Section::new("Table 1").table(Some("SOM rank"), table))
///     .section(Section::new("Fig. 2").figure(FigureRef::png("fig02.png", "Output sensitivity")));
/// let html = page.to_html();
/// assert!(html.starts_with("<!DOCTYPE html>"));
/// assert!(html.contains("<img src=\"fig02.png\""));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HtmlPage {
    /// Page title (`<title>` and `<h1>`).
    pub title: String,
    /// Blocks before the first section.
    pub intro: Vec<Block>,
    /// The sections.
    pub sections: Vec<Section>,
}

impl HtmlPage {
    /// An empty page.
    pub fn new(title: impl Into<String>) -> Self {
        Self {
            title: title.into(),
            intro: Vec::new(),
            sections: Vec::new(),
        }
    }

    /// Adds an introductory paragraph.
    pub fn paragraph(mut self, text: impl Into<String>) -> Self {
        self.intro.push(Block::Paragraph(text.into()));
        self
    }

    /// Adds a section.
    pub fn section(mut self, section: Section) -> Self {
        self.sections.push(section);
        self
    }

    /// The complete HTML document.
    pub fn to_html(&self) -> String {
        let mut out = String::new();
        out.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
        out.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
        out.push_str(&format!("<title>{}</title>\n", escape_html(&self.title)));
        out.push_str(&format!("<style>{CSS}</style>\n</head>\n<body>\n"));
        out.push_str(&format!("<h1>{}</h1>\n", escape_html(&self.title)));
        for b in &self.intro {
            push_block(&mut out, b);
        }
        let ids = section_ids(&self.sections);
        if self.sections.len() >= 2 {
            out.push_str("<nav>\n<ul>\n");
            for (s, id) in self.sections.iter().zip(&ids) {
                out.push_str(&format!(
                    "<li><a href=\"#{id}\">{}</a></li>\n",
                    escape_html(&s.heading)
                ));
            }
            out.push_str("</ul>\n</nav>\n");
        }
        for (s, id) in self.sections.iter().zip(&ids) {
            out.push_str(&format!(
                "<section id=\"{id}\">\n<h2>{}</h2>\n",
                escape_html(&s.heading)
            ));
            for b in &s.blocks {
                push_block(&mut out, b);
            }
            out.push_str("</section>\n");
        }
        out.push_str("</body>\n</html>\n");
        out
    }
}

/// Unique, URL-safe ids from the headings ("Fig. 2" → "fig-2").
fn section_ids(sections: &[Section]) -> Vec<String> {
    let mut ids: Vec<String> = Vec::with_capacity(sections.len());
    for s in sections {
        let mut slug = String::new();
        for c in s.heading.chars().flat_map(char::to_lowercase) {
            if c.is_ascii_alphanumeric() {
                slug.push(c);
            } else if !slug.ends_with('-') {
                slug.push('-');
            }
        }
        let slug = slug.trim_matches('-').to_string();
        let base = if slug.is_empty() {
            "section".to_string()
        } else {
            slug
        };
        let mut id = base.clone();
        let mut k = 2;
        while ids.contains(&id) {
            id = format!("{base}-{k}");
            k += 1;
        }
        ids.push(id);
    }
    ids
}

/// Drops an XML prolog or doctype before the `<svg` element.
fn strip_prolog(svg: &str) -> &str {
    svg.find("<svg").map_or(svg, |i| &svg[i..])
}

fn push_block(out: &mut String, b: &Block) {
    match b {
        Block::Paragraph(p) => out.push_str(&format!("<p>{}</p>\n", escape_html(p))),
        Block::Preformatted(p) => out.push_str(&format!("<pre>{}</pre>\n", escape_html(p))),
        Block::Link { text, href } => out.push_str(&format!(
            "<p><a href=\"{}\">{}</a></p>\n",
            escape_html(href),
            escape_html(text)
        )),
        Block::Table { caption, table } => {
            let html = table.to_html();
            match caption {
                Some(c) => out.push_str(&html.replacen(
                    "<table>\n",
                    &format!("<table>\n<caption>{}</caption>\n", escape_html(c)),
                    1,
                )),
                None => out.push_str(&html),
            }
        }
        Block::Figure(f) => {
            out.push_str("<figure>\n");
            match &f.inline_svg {
                Some(svg) => {
                    out.push_str(strip_prolog(svg).trim_end());
                    out.push('\n');
                }
                None => out.push_str(&format!(
                    "<a href=\"{src}\"><img src=\"{src}\" alt=\"{alt}\" loading=\"lazy\"></a>\n",
                    src = escape_html(&f.png),
                    alt = escape_html(&f.caption)
                )),
            }
            out.push_str(&format!("<figcaption>{}", escape_html(&f.caption)));
            if f.inline_svg.is_some() {
                out.push_str(&format!(" <a href=\"{0}\">PNG</a>", escape_html(&f.png)));
            }
            if let Some(svg) = &f.svg {
                out.push_str(&format!(" <a href=\"{0}\">SVG</a>", escape_html(svg)));
            }
            out.push_str("</figcaption>\n</figure>\n");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_has_sections_toc_and_escaped_text() {
        let page = HtmlPage::new("R&D <report>")
            .paragraph("a < b")
            .section(
                Section::new("Fig. 2")
                    .figure(FigureRef::png("fig02.png", "Σ for k").with_svg_link("fig02.svg")),
            )
            .section(Section::new("Fig. 2").preformatted("x = 1"));
        let h = page.to_html();
        assert!(h.contains("<title>R&amp;D &lt;report&gt;</title>"));
        assert!(h.contains("<p>a &lt; b</p>"));
        assert!(h.contains("<a href=\"#fig-2\">"));
        assert!(h.contains("<section id=\"fig-2-2\">"));
        assert!(h.contains("<img src=\"fig02.png\" alt=\"Σ for k\""));
        assert!(h.contains("<a href=\"fig02.svg\">SVG</a>"));
        assert!(h.contains("<pre>x = 1</pre>"));
        assert!(h.ends_with("</html>\n"));
    }

    #[test]
    fn links_are_escaped() {
        let h = HtmlPage::new("t")
            .section(Section::new("s").link("page <1>", "paper/a&b.md"))
            .to_html();
        assert!(
            h.contains("<p><a href=\"paper/a&amp;b.md\">page &lt;1&gt;</a></p>"),
            "{h}"
        );
    }

    #[test]
    fn inline_svg_replaces_the_image() {
        let f = FigureRef::png("a.png", "cap")
            .with_inline_svg("<?xml version=\"1.0\"?>\n<svg></svg>\n");
        let h = HtmlPage::new("t")
            .section(Section::new("s").figure(f))
            .to_html();
        assert!(h.contains("<figure>\n<svg></svg>\n<figcaption>cap <a href=\"a.png\">PNG</a>"));
        assert!(!h.contains("<?xml"));
        assert!(!h.contains("<img"));
    }

    #[test]
    fn table_caption_is_inserted() {
        let t = Table::new(["a"]).with_row(["1"]).unwrap();
        let h = HtmlPage::new("t")
            .section(Section::new("s").table(Some("Table 1"), t))
            .to_html();
        assert!(h.contains("<table>\n<caption>Table 1</caption>\n<thead>"));
    }
}
