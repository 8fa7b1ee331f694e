//! The one place that writes HTML: escaping, elements, tables, inline SVG.
//! Every text of the page goes through [`escape`]; SVG documents from the
//! figures are inlined as markup (plotters escapes their texts), stripped of
//! what a document inside a page must not carry.

use std::fmt::Write as _;

/// `text` with `&`, `<`, `>`, `"` and `'` escaped, for element content and
/// attribute values alike.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A page being written: markup appended in order.
#[derive(Default)]
pub struct Html {
    out: String,
}

/// A table cell: its text, and the exact number it shows (written as the
/// cell's `data-value`, for programs that read the page).
pub struct Cell {
    pub text: String,
    pub value: Option<f64>,
    pub class: Option<&'static str>,
}

impl Cell {
    pub fn text(text: impl Into<String>) -> Cell {
        Cell {
            text: text.into(),
            value: None,
            class: None,
        }
    }

    pub fn number(text: impl Into<String>, value: f64) -> Cell {
        Cell {
            text: text.into(),
            value: value.is_finite().then_some(value),
            class: Some("num"),
        }
    }

    pub fn with_class(mut self, class: &'static str) -> Cell {
        self.class = Some(class);
        self
    }
}

impl From<String> for Cell {
    fn from(text: String) -> Cell {
        Cell::text(text)
    }
}

impl From<&str> for Cell {
    fn from(text: &str) -> Cell {
        Cell::text(text)
    }
}

impl Html {
    pub fn finish(self) -> String {
        self.out
    }

    /// Markup that is already HTML (the page's own constant parts).
    pub fn raw(&mut self, markup: &str) {
        self.out.push_str(markup);
    }

    /// `<tag attrs>escaped text</tag>`; `attrs` is written as given (constant
    /// attribute markup of the page, never data).
    pub fn element(&mut self, tag: &str, attrs: &str, text: &str) {
        let sep = if attrs.is_empty() { "" } else { " " };
        let _ = write!(self.out, "<{tag}{sep}{attrs}>{}</{tag}>", escape(text));
    }

    pub fn open(&mut self, tag: &str, attrs: &str) {
        let sep = if attrs.is_empty() { "" } else { " " };
        let _ = write!(self.out, "<{tag}{sep}{attrs}>");
    }

    pub fn close(&mut self, tag: &str) {
        let _ = write!(self.out, "</{tag}>");
    }

    pub fn paragraph(&mut self, text: &str) {
        self.element("p", "", text);
    }

    /// A paragraph that says why a section or part does not apply.
    pub fn not_applicable(&mut self, text: &str) {
        self.element("p", "class=\"na\"", text);
    }

    /// Preformatted text (specs, command lines).
    pub fn pre(&mut self, text: &str) {
        self.element("pre", "", text);
    }

    /// A section with its id and numbered title; `body` writes its content.
    pub fn section(&mut self, id: &str, title: &str, body: impl FnOnce(&mut Html)) {
        let _ = write!(self.out, "<section id=\"{}\">", escape(id));
        self.element("h2", "", title);
        body(self);
        self.close("section");
    }

    /// A table with a caption, a header row (none if `header` is empty) and rows of cells.
    pub fn table(&mut self, class: &str, caption: &str, header: &[&str], rows: Vec<Vec<Cell>>) {
        // The title above the table rather than a <caption>, which would
        // wrap to a narrow table's width.
        if !caption.is_empty() {
            self.element("p", "class=\"table-title\"", caption);
        }
        let _ = write!(self.out, "<table class=\"{}\">", escape(class));
        if !header.is_empty() {
            self.open("thead", "");
            self.open("tr", "");
            for h in header {
                self.element("th", "", h);
            }
            self.close("tr");
            self.close("thead");
        }
        self.open("tbody", "");
        for row in rows {
            self.open("tr", "");
            for cell in row {
                let mut attrs = String::new();
                if let Some(c) = cell.class {
                    let _ = write!(attrs, "class=\"{c}\"");
                }
                if let Some(v) = cell.value {
                    let sep = if attrs.is_empty() { "" } else { " " };
                    let _ = write!(attrs, "{sep}data-value=\"{v:e}\"");
                }
                self.element("td", &attrs, &cell.text);
            }
            self.close("tr");
        }
        self.close("tbody");
        self.close("table");
    }

    /// An SVG document as an inline figure with its caption.
    pub fn svg_figure(&mut self, id: &str, svg: &str, caption: &str) {
        let _ = write!(self.out, "<figure id=\"{}\">", escape(id));
        self.out.push_str(&inline_svg(svg));
        self.element("figcaption", "", caption);
        self.close("figure");
    }
}

/// An SVG document as markup inside HTML: without its XML declaration, and
/// without the namespace URL (HTML puts `<svg>` in the SVG namespace itself),
/// so the page names no address at all.
pub fn inline_svg(svg: &str) -> String {
    let body = match svg.find("<svg") {
        Some(k) => &svg[k..],
        None => svg,
    };
    body.replacen(" xmlns=\"http://www.w3.org/2000/svg\"", "", 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_quotes() {
        assert_eq!(
            escape(r#"<a href="x">Tom & 'Jerry'</a>"#),
            "&lt;a href=&quot;x&quot;&gt;Tom &amp; &#39;Jerry&#39;&lt;/a&gt;"
        );
    }

    #[test]
    fn an_inline_svg_names_no_address() {
        let svg = "<?xml version=\"1.0\"?>\n<svg width=\"10\" xmlns=\"http://www.w3.org/2000/svg\"><text>a</text></svg>";
        assert_eq!(inline_svg(svg), "<svg width=\"10\"><text>a</text></svg>");
    }
}
