//! A small document model: what an outcome says is built once as a [`Document`] (a title and
//! blocks: headings, paragraphs, lists, tables, figures) and rendered by three small renderers,
//! [`Document::text`] (the terminal), [`Document::markdown`] (`summary.md`) and
//! [`Document::html`] (the report pages), so that the three show the same sections with the same
//! numbers and a change to a section is made in one place.

use super::html::{esc, figure, num, table};
use std::fmt::Write;

/// A run of inline text.
#[derive(Debug, Clone, PartialEq)]
pub enum Span {
    Text(String),
    /// Code, a key or a name: `x` in Markdown, `<code>` in HTML.
    Code(String),
    /// Emphasis: `*x*` in Markdown, `<em>` in HTML.
    Em(String),
    /// Text marked good or bad (a verdict, "as expected"): bad is bold in Markdown, both are
    /// coloured in HTML, plain on the terminal.
    Mark(bool, String),
}

/// Inline text: a sequence of spans.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Inline(pub Vec<Span>);

impl Inline {
    pub fn new() -> Inline {
        Inline::default()
    }
    pub fn text(mut self, s: impl Into<String>) -> Inline {
        self.0.push(Span::Text(s.into()));
        self
    }
    pub fn code(mut self, s: impl Into<String>) -> Inline {
        self.0.push(Span::Code(s.into()));
        self
    }
    pub fn em(mut self, s: impl Into<String>) -> Inline {
        self.0.push(Span::Em(s.into()));
        self
    }
    pub fn mark(mut self, good: bool, s: impl Into<String>) -> Inline {
        self.0.push(Span::Mark(good, s.into()));
        self
    }

    /// The text as HTML.
    pub fn html(&self) -> String {
        self.render(Format::Html)
    }

    fn render(&self, f: Format) -> String {
        let mut s = String::new();
        for span in &self.0 {
            match (span, f) {
                (Span::Text(t), Format::Html) => s.push_str(&esc(t)),
                (Span::Text(t), _) => s.push_str(t),
                (Span::Code(t), Format::Markdown) => {
                    let _ = write!(s, "`{t}`");
                }
                (Span::Code(t), Format::Html) => {
                    let _ = write!(s, "<code>{}</code>", esc(t));
                }
                (Span::Code(t) | Span::Em(t), Format::Text) => s.push_str(t),
                (Span::Em(t), Format::Markdown) => {
                    let _ = write!(s, "*{t}*");
                }
                (Span::Em(t), Format::Html) => {
                    let _ = write!(s, "<em>{}</em>", esc(t));
                }
                (Span::Mark(false, t), Format::Markdown) => {
                    let _ = write!(s, "**{t}**");
                }
                (Span::Mark(good, t), Format::Html) => {
                    let class = if *good { "pass" } else { "fail" };
                    let _ = write!(s, "<span class=\"{class}\">{}</span>", esc(t));
                }
                (Span::Mark(_, t), _) => s.push_str(t),
            }
        }
        s
    }
}

impl From<&str> for Inline {
    fn from(s: &str) -> Inline {
        Inline::new().text(s)
    }
}

impl From<String> for Inline {
    fn from(s: String) -> Inline {
        Inline::new().text(s)
    }
}

/// A table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Inline(Inline),
    /// A number with this many decimals (a dash when absent; a typographic minus in HTML).
    Num(Option<f64>, usize),
}

impl Cell {
    fn render(&self, f: Format) -> String {
        match (self, f) {
            (Cell::Inline(i), _) => i.render(f),
            (Cell::Num(v, d), Format::Html) => num(*v, *d),
            (Cell::Num(v, d), _) => v.map_or("—".into(), |x| format!("{x:.d$}")),
        }
    }

    fn is_num(&self) -> bool {
        matches!(self, Cell::Num(..))
    }
}

impl<T: Into<Inline>> From<T> for Cell {
    fn from(t: T) -> Cell {
        Cell::Inline(t.into())
    }
}

/// A figure: its URL relative to the document, its caption.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub href: String,
    /// The file name (the Markdown image's text).
    pub name: String,
    pub caption: String,
}

/// A block of a document.
#[derive(Debug, Clone, PartialEq)]
pub enum Block {
    Heading(Inline),
    Para(Inline),
    /// A paragraph that explains what follows (set apart in HTML).
    Lead(Inline),
    List(Vec<Inline>),
    Table {
        head: Vec<Inline>,
        rows: Vec<Vec<Cell>>,
    },
    Figures(Vec<Figure>),
    /// Blocks folded away behind a summary line in HTML, shown in full in Markdown.
    Details {
        summary: String,
        body: Vec<Block>,
    },
}

impl Block {
    /// A table from header texts and rows of cells.
    pub fn table<H: Into<Inline> + Clone>(head: &[H], rows: Vec<Vec<Cell>>) -> Block {
        Block::Table {
            head: head.iter().cloned().map(Into::into).collect(),
            rows,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Text,
    Markdown,
    Html,
}

/// A document: a title and its blocks.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Document {
    pub title: Inline,
    pub blocks: Vec<Block>,
}

impl Document {
    pub fn push(&mut self, b: Block) {
        self.blocks.push(b);
    }

    /// The title and blocks for a terminal: headings end in a colon, blocks are indented under
    /// them, table columns are aligned (numbers to the right), figures are left out.
    pub fn text(&self) -> String {
        let mut s = self.title.render(Format::Text) + "\n";
        let mut indent = "  ";
        for b in &self.blocks {
            text_block(&mut s, b, &mut indent);
        }
        s
    }

    /// The document as Markdown (GitHub's dialect: pipe tables).
    pub fn markdown(&self) -> String {
        let mut s = format!("# {}\n\n", self.title.render(Format::Markdown));
        for b in &self.blocks {
            markdown_block(&mut s, b);
        }
        // Every block ends in a blank line that separates it from the next; the last one's is
        // dropped, but after images (each its own paragraph).
        if !matches!(self.blocks.last(), Some(Block::Figures(_))) {
            s.pop();
        }
        s
    }

    /// The blocks as HTML (the page around them, with its title, is the caller's).
    pub fn html(&self) -> String {
        let mut s = String::new();
        for b in &self.blocks {
            html_block(&mut s, b);
        }
        s
    }
}

fn text_block(s: &mut String, b: &Block, indent: &mut &'static str) {
    let f = Format::Text;
    match b {
        Block::Heading(h) => {
            let _ = writeln!(s, "  {}:", h.render(f));
            *indent = "    ";
        }
        Block::Para(p) | Block::Lead(p) => {
            let _ = writeln!(s, "{indent}{}", p.render(f));
        }
        Block::List(items) => {
            for i in items {
                let _ = writeln!(s, "{indent}{}", i.render(f));
            }
        }
        Block::Table { head, rows } => {
            let head: Vec<String> = head.iter().map(|h| h.render(f)).collect();
            let cells: Vec<Vec<String>> = rows
                .iter()
                .map(|r| r.iter().map(|c| c.render(f)).collect())
                .collect();
            let width = |k: usize| {
                cells
                    .iter()
                    .filter_map(|r| r.get(k))
                    .chain(head.get(k))
                    .map(|c| c.chars().count())
                    .max()
                    .unwrap_or(0)
            };
            let widths: Vec<usize> = (0..head.len()).map(width).collect();
            let right: Vec<bool> = (0..head.len())
                .map(|k| {
                    rows.first()
                        .and_then(|r| r.get(k))
                        .is_some_and(Cell::is_num)
                })
                .collect();
            let line = |s: &mut String, r: &[String]| {
                let mut l = String::from(*indent);
                for (k, c) in r.iter().enumerate() {
                    let pad = widths.get(k).copied().unwrap_or(0);
                    if k > 0 {
                        l.push_str("  ");
                    }
                    if right.get(k).copied().unwrap_or(false) {
                        let _ = write!(l, "{c:>pad$}");
                    } else {
                        let _ = write!(l, "{c:<pad$}");
                    }
                }
                let _ = writeln!(s, "{}", l.trim_end());
            };
            line(s, &head);
            for r in &cells {
                line(s, r);
            }
        }
        Block::Figures(_) | Block::Details { .. } => {}
    }
}

fn markdown_block(s: &mut String, b: &Block) {
    let f = Format::Markdown;
    match b {
        Block::Heading(h) => {
            let _ = writeln!(s, "## {}\n", h.render(f));
        }
        Block::Para(p) | Block::Lead(p) => {
            let _ = writeln!(s, "{}\n", p.render(f));
        }
        Block::List(items) => {
            for i in items {
                let _ = writeln!(s, "* {}", i.render(f));
            }
            s.push('\n');
        }
        Block::Table { head, rows } => {
            let head: Vec<String> = head.iter().map(|h| h.render(f)).collect();
            let _ = writeln!(
                s,
                "| {} |\n|{}",
                head.join(" | "),
                "---|".repeat(head.len())
            );
            for r in rows {
                let cells: Vec<String> = r.iter().map(|c| c.render(f)).collect();
                let _ = writeln!(s, "| {} |", cells.join(" | "));
            }
            s.push('\n');
        }
        Block::Figures(figs) => {
            for fig in figs {
                let _ = writeln!(s, "![{}]({})\n", fig.name, fig.href);
            }
        }
        Block::Details { body, .. } => {
            for b in body {
                markdown_block(s, b);
            }
        }
    }
}

fn html_block(s: &mut String, b: &Block) {
    let f = Format::Html;
    match b {
        Block::Heading(h) => {
            let _ = writeln!(s, "<h2>{}</h2>", h.render(f));
        }
        Block::Para(p) => {
            let _ = writeln!(s, "<p>{}</p>", p.render(f));
        }
        Block::Lead(p) => {
            let _ = writeln!(s, "<p class=\"lead\">{}</p>", p.render(f));
        }
        Block::List(items) => {
            s.push_str("<ul>\n");
            for i in items {
                let _ = writeln!(s, "<li>{}</li>", i.render(f));
            }
            s.push_str("</ul>\n");
        }
        Block::Table { head, rows } => {
            let head: Vec<String> = head.iter().map(|h| h.render(f)).collect();
            let head: Vec<&str> = head.iter().map(String::as_str).collect();
            let rows: Vec<Vec<String>> = rows
                .iter()
                .map(|r| r.iter().map(|c| c.render(f)).collect())
                .collect();
            s.push_str(&table(&head, &rows));
        }
        Block::Figures(figs) => {
            for fig in figs {
                s.push_str(&figure(&fig.href, &fig.caption));
            }
        }
        Block::Details { summary, body } => {
            let _ = writeln!(s, "<details><summary>{}</summary>", esc(summary));
            for b in body {
                html_block(s, b);
            }
            s.push_str("</details>\n");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Document {
        Document {
            title: Inline::new().text("Scenario ").code("a<b").text(": PASS"),
            blocks: vec![
                Block::Heading("Verdicts".into()),
                Block::table(
                    &["metric", "value", "verdict"],
                    vec![
                        vec![
                            Inline::new().code("x").into(),
                            Cell::Num(Some(-0.5), 2),
                            Inline::new().mark(true, "pass").into(),
                        ],
                        vec![
                            Inline::new().code("long_name").into(),
                            Cell::Num(None, 2),
                            Inline::new().mark(false, "FAIL").into(),
                        ],
                    ],
                ),
            ],
        }
    }

    #[test]
    fn one_document_three_renderings() {
        let d = doc();
        assert_eq!(
            d.markdown(),
            "# Scenario `a<b`: PASS\n\n## Verdicts\n\n| metric | value | verdict |\n|---|---|---|\n\
             | `x` | -0.50 | pass |\n| `long_name` | — | **FAIL** |\n"
        );
        assert_eq!(
            d.text(),
            "Scenario a<b: PASS\n  Verdicts:\n    metric     value  verdict\n    x          -0.50  pass\n    long_name      —  FAIL\n"
        );
        let h = d.html();
        assert!(h.starts_with("<h2>Verdicts</h2>\n<table>"), "{h}");
        assert!(h.contains("<td class=\"num\">−0.50</td>"), "{h}");
        assert!(h.contains("<span class=\"fail\">FAIL</span>"), "{h}");
    }
}
