//! A reader and writer for OpenCV FileStorage XML, into the same [`Document`] as the YAML
//! reader: `<?xml ...?><opencv_storage>` with top-level `<key>scalar</key>` (or `<key/>`),
//! `<key type_id="opencv-matrix">` with `rows`, `cols`, `dt` and whitespace-separated `data`,
//! comments, CDATA and the five named entities plus `&#N;`. Any other structure is kept as its
//! raw text. Hand-written: the subset is small and a dependency would buy nothing.

use std::fmt::Write;

use crate::opencv_storage::{Document, Node, parse_number};

/// Deeper nesting is refused rather than recursed into (a hostile file must not overflow
/// the stack); OpenCV's own files nest a few levels at most.
const MAX_DEPTH: usize = 64;

/// One parsed element.
struct Element<'a> {
    name: &'a str,
    /// Byte offset of the `<`; its line is counted only when an error needs it.
    pos: usize,
    type_id: Option<String>,
    children: Vec<Element<'a>>,
    /// Text content, entities decoded, comments removed.
    text: String,
    /// Whether the text was written in double quotes (OpenCV's string form).
    quoted: bool,
    /// Everything between the tags, as written.
    raw: &'a str,
}

struct Parser<'a> {
    text: &'a str,
    pos: usize,
}

fn line_of(text: &str, pos: usize) -> usize {
    text.as_bytes()[..pos.min(text.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

impl<'a> Parser<'a> {
    fn err(&self, pos: usize, what: impl std::fmt::Display) -> String {
        format!("line {}: {what}", line_of(self.text, pos))
    }

    /// Byte offset of `sub`, a slice of the text.
    fn offset(&self, sub: &str) -> usize {
        sub.as_ptr() as usize - self.text.as_ptr() as usize
    }

    fn decode_at(&self, s: &str) -> Result<String, String> {
        decode(s).map_err(|(k, e)| self.err(self.offset(s) + k, e))
    }

    fn rest(&self) -> &'a str {
        &self.text[self.pos..]
    }

    fn skip_ws(&mut self) {
        let r = self.rest();
        self.pos += r.len() - r.trim_start().len();
    }

    /// Skips whitespace, comments, processing instructions and a DOCTYPE.
    fn skip_misc(&mut self) -> Result<(), String> {
        loop {
            self.skip_ws();
            let start = self.pos;
            if self.rest().starts_with("<!--") {
                self.skip_past(start, "-->", "comment")?;
            } else if self.rest().starts_with("<?") {
                self.skip_past(start, "?>", "`<?` declaration")?;
            } else if self.rest().starts_with("<!DOCTYPE") {
                self.skip_past(start, ">", "DOCTYPE")?;
            } else {
                return Ok(());
            }
        }
    }

    fn skip_past(&mut self, start: usize, end: &str, what: &str) -> Result<(), String> {
        match self.rest().find(end) {
            Some(k) => {
                self.pos += k + end.len();
                Ok(())
            }
            None => Err(self.err(start, format!("unclosed {what}"))),
        }
    }

    fn name(&mut self) -> Result<&'a str, String> {
        let r = self.rest();
        let len = r
            .find(|c: char| !(c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | ':')))
            .unwrap_or(r.len());
        if len == 0 {
            return Err(self.err(self.pos, "expected a tag name after `<`"));
        }
        self.pos += len;
        Ok(&r[..len])
    }

    /// Parses `<name attr="v" ...>content</name>` or `<name .../>` at the cursor.
    fn element(&mut self, depth: usize) -> Result<Element<'a>, String> {
        let start = self.pos;
        if depth > MAX_DEPTH {
            return Err(self.err(start, format!("elements nested deeper than {MAX_DEPTH}")));
        }
        self.pos += 1; // '<'
        let name = self.name()?;
        let mut type_id = None;
        loop {
            self.skip_ws();
            let r = self.rest();
            if r.starts_with("/>") {
                let raw = &self.text[self.pos..self.pos];
                self.pos += 2;
                return Ok(Element {
                    name,
                    pos: start,
                    type_id,
                    children: vec![],
                    text: String::new(),
                    quoted: false,
                    raw,
                });
            }
            if r.starts_with('>') {
                self.pos += 1;
                break;
            }
            if r.is_empty() {
                return Err(self.err(start, format!("unclosed tag `<{name}`")));
            }
            let at = self.pos;
            let attr = self.name().map_err(|_| {
                self.err(
                    at,
                    format!("malformed attribute in `<{name}`: expected `name=\"value\"`"),
                )
            })?;
            self.skip_ws();
            if !self.rest().starts_with('=') {
                return Err(self.err(at, format!("attribute `{attr}` of `<{name}>` has no value")));
            }
            self.pos += 1;
            self.skip_ws();
            let quote = match self.rest().chars().next() {
                Some(q @ ('"' | '\'')) => q,
                _ => {
                    return Err(self.err(
                        at,
                        format!("attribute `{attr}` of `<{name}>` is not quoted"),
                    ));
                }
            };
            self.pos += 1;
            let len = self.rest().find(quote).ok_or_else(|| {
                self.err(
                    at,
                    format!("attribute `{attr}` of `<{name}>` is not closed"),
                )
            })?;
            let value = self.decode_at(&self.rest()[..len])?;
            self.pos += len + 1;
            if attr == "type_id" {
                type_id = Some(value);
            }
        }
        let content_start = self.pos;
        let mut children = Vec::new();
        let mut text = String::new();
        let mut quoted = false;
        loop {
            let r = self.rest();
            let Some(k) = r.find('<') else {
                return Err(self.err(
                    start,
                    format!("unclosed tag `<{name}>`: the file ends first"),
                ));
            };
            if k > 0 {
                let chunk = &r[..k];
                let trimmed = chunk.trim();
                // OpenCV writes strings with spaces (and empty strings) in double quotes.
                let chunk = if text.trim().is_empty()
                    && trimmed.len() >= 2
                    && trimmed.starts_with('"')
                    && trimmed.ends_with('"')
                {
                    quoted = true;
                    &trimmed[1..trimmed.len() - 1]
                } else {
                    chunk
                };
                text.push_str(&self.decode_at(chunk)?);
                self.pos += k;
            }
            let r = self.rest();
            let here = self.pos;
            if r.starts_with("</") {
                let raw = &self.text[content_start..here];
                self.pos += 2;
                let close = self.name()?;
                self.skip_ws();
                if !self.rest().starts_with('>') {
                    return Err(self.err(here, format!("malformed closing tag `</{close}`")));
                }
                self.pos += 1;
                if close != name {
                    return Err(self.err(
                        here,
                        format!(
                            "`</{close}>` closes `<{name}>` opened on line {}",
                            line_of(self.text, start)
                        ),
                    ));
                }
                return Ok(Element {
                    name,
                    pos: start,
                    type_id,
                    children,
                    text,
                    quoted,
                    raw,
                });
            } else if r.starts_with("<!--") {
                self.skip_past(here, "-->", "comment")?;
            } else if let Some(body) = r.strip_prefix("<![CDATA[") {
                let len = body
                    .find("]]>")
                    .ok_or_else(|| self.err(here, "unclosed CDATA section"))?;
                text.push_str(&body[..len]);
                self.pos += "<![CDATA[".len() + len + 3;
            } else if r.starts_with("<?") {
                self.skip_past(here, "?>", "`<?` instruction")?;
            } else {
                children.push(self.element(depth + 1)?);
            }
        }
    }
}

/// Replaces `&lt;` `&gt;` `&amp;` `&quot;` `&apos;` `&#N;` `&#xH;`; an error carries the
/// byte offset of the bad `&`.
fn decode(s: &str) -> Result<String, (usize, String)> {
    if !s.contains('&') {
        return Ok(s.to_string());
    }
    let mut out = String::with_capacity(s.len());
    let mut rest = s;
    while let Some(k) = rest.find('&') {
        out.push_str(&rest[..k]);
        let at = s.len() - rest.len() + k;
        rest = &rest[k + 1..];
        let end = rest
            .find(';')
            .filter(|&e| e <= 10)
            .ok_or_else(|| (at, "`&` that starts no entity (write `&amp;`)".to_string()))?;
        let name = &rest[..end];
        let c = match name {
            "lt" => '<',
            "gt" => '>',
            "amp" => '&',
            "quot" => '"',
            "apos" => '\'',
            _ => {
                let code = if let Some(h) = name.strip_prefix("#x").or(name.strip_prefix("#X")) {
                    u32::from_str_radix(h, 16).ok()
                } else if let Some(d) = name.strip_prefix('#') {
                    d.parse().ok()
                } else {
                    None
                };
                code.and_then(char::from_u32)
                    .ok_or_else(|| (at, format!("unknown entity `&{name};`")))?
            }
        };
        out.push(c);
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Parses the text; errors give the line number and what was wrong.
pub fn parse(text: &str) -> Result<Document, String> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut p = Parser { text, pos: 0 };
    p.skip_misc()?;
    if !p.rest().starts_with('<') {
        return Err(p.err(p.pos, "expected the `<opencv_storage>` element"));
    }
    let root = p.element(0)?;
    if root.name != "opencv_storage" {
        return Err(p.err(
            root.pos,
            format!(
                "the root element is `<{}>`, not `<opencv_storage>`",
                root.name
            ),
        ));
    }
    p.skip_misc()?;
    if !p.rest().is_empty() {
        return Err(p.err(p.pos, "text after `</opencv_storage>`"));
    }
    if !root.text.trim().is_empty() {
        return Err(p.err(
            root.pos,
            "text directly inside `<opencv_storage>`; values need a `<key>` element",
        ));
    }
    let mut doc = Document::new();
    for e in root.children {
        let node = to_node(text, &e)?;
        doc.insert(e.name.to_string(), node);
    }
    Ok(doc)
}

fn to_node(text: &str, e: &Element) -> Result<Node, String> {
    if e.type_id.as_deref() == Some("opencv-matrix") {
        return matrix(text, e);
    }
    if e.children.is_empty() {
        let s = if e.quoted { &e.text[..] } else { e.text.trim() };
        Ok(Node::Scalar(s.to_string()))
    } else {
        Ok(Node::Other(e.raw.trim().to_string()))
    }
}

fn matrix(text: &str, e: &Element) -> Result<Node, String> {
    let key = e.name;
    let line = |c: &Element| line_of(text, c.pos);
    let field = |f: &str| {
        e.children
            .iter()
            .find(|c| c.name == f)
            .ok_or_else(|| format!("line {}: `{key}`: matrix has no `<{f}>`", line(e)))
    };
    let int = |f: &str| -> Result<usize, String> {
        let c = field(f)?;
        c.text.trim().parse().map_err(|_| {
            format!(
                "line {}: `{key}`: {f} `{}` is not a non-negative integer",
                line(c),
                c.text.trim()
            )
        })
    };
    let rows = int("rows")?;
    let cols = int("cols")?;
    let dt = field("dt")?.text.trim().to_string();
    let d = field("data")?;
    let data: Vec<f64> = d
        .text
        .split_whitespace()
        .map(|s| {
            parse_number(s).ok_or_else(|| {
                // The token's own line: data often spans several.
                let at = d.raw.find(s).map_or(d.pos, |k| {
                    (d.raw.as_ptr() as usize - text.as_ptr() as usize) + k
                });
                format!("line {}: `{key}`: `{s}` is not a number", line_of(text, at))
            })
        })
        .collect::<Result<_, _>>()?;
    if rows.checked_mul(cols) != Some(data.len()) {
        return Err(format!(
            "line {}: `{key}`: {rows}x{cols} matrix has {} values",
            line(d),
            data.len()
        ));
    }
    Ok(Node::Matrix {
        rows,
        cols,
        dt,
        data,
    })
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

/// The document's opening; append entries with [`write_scalar`] and [`write_matrix`], then
/// [`footer`].
pub fn header() -> String {
    "<?xml version=\"1.0\"?>\n<opencv_storage>\n".to_string()
}

/// The document's closing tag.
pub fn footer(out: &mut String) {
    out.push_str("</opencv_storage>\n");
}

/// Appends `<key>value</key>`; strings that are not numbers are quoted, as OpenCV writes them,
/// so OpenCV reads them back as strings.
pub fn write_scalar(out: &mut String, key: &str, value: &str) {
    if value.parse::<f64>().is_ok() {
        let _ = writeln!(out, "<{key}>{value}</{key}>");
    } else {
        let _ = writeln!(out, "<{key}>\"{}\"</{key}>", escape(value));
    }
}

/// Appends an `opencv-matrix` of doubles.
pub fn write_matrix(out: &mut String, key: &str, rows: usize, cols: usize, data: &[f64]) {
    let items: Vec<String> = data.iter().map(|v| format!("{v:.17e}")).collect();
    let _ = writeln!(
        out,
        "<{key} type_id=\"opencv-matrix\">\n  <rows>{rows}</rows>\n  <cols>{cols}</cols>\n  <dt>d</dt>\n  <data>\n    {}</data></{key}>",
        items.join(" ")
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    const CAMERA: &str = r#"<?xml version="1.0"?>
<!-- written by hand -->
<opencv_storage>
<image_width>640</image_width>
<name>"a &lt;b&gt; &amp; &quot;c&quot; &apos;d&apos;"</name>
<empty></empty>
<self_closed/>
<camera_matrix type_id="opencv-matrix">
  <rows>3</rows>
  <cols>3</cols>
  <dt>d</dt>
  <data>
    5.3e+02 0. 3.4e+02 0. <!-- mid-data comment -->
    5.3e+02 2.3e+02 0. 0. 1.</data></camera_matrix>
<nested>
  <a>1</a>
  <inner>1 2</inner></nested>
<inf type_id='opencv-matrix'><rows>1</rows><cols>3</cols><dt>f</dt><data>.Inf -.Inf .Nan</data></inf>
</opencv_storage>
"#;

    #[test]
    fn parses_opencv_camera_xml() {
        let doc = parse(CAMERA).unwrap();
        assert_eq!(doc["image_width"], Node::Scalar("640".into()));
        assert_eq!(doc["name"], Node::Scalar("a <b> & \"c\" 'd'".into()));
        assert_eq!(doc["empty"], Node::Scalar(String::new()));
        assert_eq!(doc["self_closed"], Node::Scalar(String::new()));
        match &doc["camera_matrix"] {
            Node::Matrix {
                rows: 3,
                cols: 3,
                dt,
                data,
            } => {
                assert_eq!(dt, "d");
                assert_eq!(data, &[530.0, 0.0, 340.0, 0.0, 530.0, 230.0, 0.0, 0.0, 1.0]);
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(
            doc["nested"],
            Node::Other("<a>1</a>\n  <inner>1 2</inner>".into())
        );
        match &doc["inf"] {
            Node::Matrix { data, .. } => {
                assert_eq!(data[..2], [f64::INFINITY, f64::NEG_INFINITY]);
                assert!(data[2].is_nan());
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(doc.len(), 7);
    }

    #[test]
    fn malformed_xml_names_the_line_and_the_problem() {
        let cases: &[(&str, &str)] = &[
            (
                "<?xml version=\"1.0\"?>\n<opencv_storage>\n<a>1</a>\n",
                "line 2: unclosed tag `<opencv_storage>`",
            ),
            (
                "<?xml version=\"1.0\"?>\n<opencv_storage>\n<a>1</b>\n</opencv_storage>",
                "line 3: `</b>` closes `<a>` opened on line 3",
            ),
            (
                "<opencv_storage>\n<a>1 &foo; 2</a>\n</opencv_storage>",
                "line 2: unknown entity `&foo;`",
            ),
            (
                "<opencv_storage>\n<a>1 & 2</a>\n</opencv_storage>",
                "line 2: `&` that starts no entity",
            ),
            (
                "<opencv_storage>\n<!-- never closed\n<a>1</a>\n</opencv_storage>",
                "line 2: unclosed comment",
            ),
            (
                "<opencv_storage>\n<a b=1>1</a>\n</opencv_storage>",
                "line 2: attribute `b` of `<a>` is not quoted",
            ),
            (
                "<opencv_storage>\n<>1</>\n</opencv_storage>",
                "line 2: expected a tag name",
            ),
            ("<other>\n</other>", "line 1: the root element is `<other>`"),
            (
                "<opencv_storage></opencv_storage>\n<x/>",
                "line 2: text after `</opencv_storage>`",
            ),
            ("<opencv_storage>\n<a", "line 2: unclosed tag `<a`"),
            (
                "<opencv_storage>\nloose</opencv_storage>",
                "line 1: text directly inside",
            ),
            (
                "\n\n<opencv_storage>\n<m type_id=\"opencv-matrix\">\n<rows>2</rows><cols>2</cols><dt>d</dt>\n<data>1 2 3</data></m>\n</opencv_storage>",
                "line 6: `m`: 2x2 matrix has 3 values",
            ),
            (
                "<opencv_storage>\n<m type_id=\"opencv-matrix\"><rows>1</rows><cols>1</cols><dt>d</dt>\n<data>\n1\n,5</data></m>\n</opencv_storage>",
                "line 5: `m`: `,5` is not a number",
            ),
            (
                "<opencv_storage>\n<m type_id=\"opencv-matrix\"><rows>-1</rows><cols>1</cols><dt>d</dt><data>1</data></m>\n</opencv_storage>",
                "line 2: `m`: rows `-1` is not a non-negative integer",
            ),
            (
                "<opencv_storage>\n<m type_id=\"opencv-matrix\"><rows>1</rows><cols>1</cols><data>1</data></m>\n</opencv_storage>",
                "line 2: `m`: matrix has no `<dt>`",
            ),
            ("", "line 1: expected the `<opencv_storage>` element"),
        ];
        for (text, want) in cases {
            let e = parse(text).unwrap_err();
            assert!(e.contains(want), "{text:?}: got `{e}`, want `{want}`");
        }
        let deep = format!(
            "<opencv_storage>{}{}</opencv_storage>",
            "<a>".repeat(10_000),
            "</a>".repeat(10_000)
        );
        assert!(parse(&deep).unwrap_err().contains("nested deeper"));
    }

    #[test]
    fn cut_files_are_errors_not_panics() {
        // Every prefix of a valid file, cut anywhere (also inside a UTF-8 character).
        let text = CAMERA.replace("written by hand", "écrit à la main");
        for end in 0..text.len() {
            if text.is_char_boundary(end) {
                let _ = parse(&text[..end]);
            }
        }
    }

    #[test]
    fn written_documents_read_back_exactly() {
        let mut out = header();
        write_matrix(&mut out, "m", 1, 3, &[0.1, -2.5e-7, 1.0 / 3.0]);
        write_scalar(&mut out, "s", "a <b> & \"c\"");
        write_scalar(&mut out, "n", "42");
        footer(&mut out);
        let doc = parse(&out).unwrap();
        assert_eq!(
            doc["m"],
            Node::Matrix {
                rows: 1,
                cols: 3,
                dt: "d".into(),
                data: vec![0.1, -2.5e-7, 1.0 / 3.0]
            }
        );
        assert_eq!(doc["s"], Node::Scalar("a <b> & \"c\"".into()));
        assert_eq!(doc["n"], Node::Scalar("42".into()));
    }
}
