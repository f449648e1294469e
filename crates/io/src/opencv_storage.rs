//! OpenCV FileStorage files in either form OpenCV writes, YAML or XML: one [`Document`] type,
//! a [`parse`] that tells the forms apart by their content (not the file name, which users
//! get wrong), and a [`Writer`] that picks the form from the file name, as `cv::FileStorage`
//! does.

use std::collections::BTreeMap;
use std::path::Path;

use crate::{opencv_xml, opencv_yaml};

/// A top-level value.
#[derive(Debug, Clone, PartialEq)]
pub enum Node {
    /// A scalar as written (quotes removed).
    Scalar(String),
    /// An `opencv-matrix`, row-major.
    Matrix {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
        /// Element type code (`d`, `f`, `i`, `u`...).
        dt: String,
        /// Elements, row-major.
        data: Vec<f64>,
    },
    /// Any other nested structure, as raw text.
    Other(String),
}

/// Parsed top-level map, in key order.
pub type Document = BTreeMap<String, Node>;

/// The two forms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `%YAML:1.0` (OpenCV 5 writes `%YAML 1.2`).
    Yaml,
    /// `<?xml version="1.0"?><opencv_storage>`.
    Xml,
}

impl Format {
    /// XML for a `.xml` name (any case), YAML otherwise, as `cv::FileStorage` chooses.
    pub fn from_path(path: &Path) -> Format {
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("xml"))
        {
            Format::Xml
        } else {
            Format::Yaml
        }
    }

    /// The form of a file's text: XML when it starts with `<` (after a byte-order mark and
    /// blank space), YAML otherwise.
    pub fn of_text(text: &str) -> Format {
        let t = text.strip_prefix('\u{feff}').unwrap_or(text).trim_start();
        if t.starts_with('<') {
            Format::Xml
        } else {
            Format::Yaml
        }
    }
}

/// Parses YAML or XML; errors give the line number and what was wrong.
pub fn parse(text: &str) -> Result<Document, String> {
    match Format::of_text(text) {
        Format::Xml => opencv_xml::parse(text),
        Format::Yaml => opencv_yaml::parse(text),
    }
}

/// A number as OpenCV writes one, including `.Inf`, `-.Inf` and `.Nan`.
pub fn parse_number(s: &str) -> Option<f64> {
    match s {
        ".Inf" | ".inf" | "+.Inf" => Some(f64::INFINITY),
        "-.Inf" | "-.inf" => Some(f64::NEG_INFINITY),
        ".Nan" | ".nan" | ".NaN" => Some(f64::NAN),
        _ => s.parse().ok(),
    }
}

/// A numeric scalar of the document.
pub fn number(doc: &Document, key: &str) -> Result<Option<f64>, String> {
    match doc.get(key) {
        None => Ok(None),
        Some(Node::Scalar(s)) => parse_number(s.trim())
            .map(Some)
            .ok_or_else(|| format!("`{key}`: `{s}` is not a number")),
        Some(_) => Err(format!("`{key}`: expected a number")),
    }
}

/// Builds a document's text in either form.
#[derive(Debug, Clone)]
pub struct Writer {
    format: Format,
    out: String,
}

impl Writer {
    /// An empty document.
    pub fn new(format: Format) -> Writer {
        let out = match format {
            Format::Yaml => opencv_yaml::header(),
            Format::Xml => opencv_xml::header(),
        };
        Writer { format, out }
    }

    /// Appends a scalar (strings that are not numbers are quoted).
    pub fn scalar(&mut self, key: &str, value: &str) {
        match self.format {
            Format::Yaml => opencv_yaml::write_scalar(&mut self.out, key, value),
            Format::Xml => opencv_xml::write_scalar(&mut self.out, key, value),
        }
    }

    /// Appends a matrix of doubles, row-major.
    pub fn matrix(&mut self, key: &str, rows: usize, cols: usize, data: &[f64]) {
        match self.format {
            Format::Yaml => opencv_yaml::write_matrix(&mut self.out, key, rows, cols, data),
            Format::Xml => opencv_xml::write_matrix(&mut self.out, key, rows, cols, data),
        }
    }

    /// The finished text.
    pub fn finish(mut self) -> String {
        if self.format == Format::Xml {
            opencv_xml::footer(&mut self.out);
        }
        self.out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_forms_parse_to_the_same_document() {
        for format in [Format::Yaml, Format::Xml] {
            let mut w = Writer::new(format);
            w.scalar("w", "640");
            w.scalar("s", "two words");
            w.matrix("m", 2, 1, &[0.5, -1e-300]);
            let text = w.finish();
            assert_eq!(Format::of_text(&text), format);
            let doc = parse(&text).unwrap();
            assert_eq!(number(&doc, "w"), Ok(Some(640.0)), "{text}");
            assert_eq!(doc["s"], Node::Scalar("two words".into()));
            assert_eq!(
                doc["m"],
                Node::Matrix {
                    rows: 2,
                    cols: 1,
                    dt: "d".into(),
                    data: vec![0.5, -1e-300]
                }
            );
        }
        assert_eq!(Format::from_path(Path::new("a/cam.XML")), Format::Xml);
        assert_eq!(Format::from_path(Path::new("cam.yml")), Format::Yaml);
        assert_eq!(Format::of_text("\u{feff}\n  <?xml"), Format::Xml);
        assert_eq!(parse_number("-.Inf"), Some(f64::NEG_INFINITY));
        assert_eq!(parse_number("1e3"), Some(1000.0));
        assert_eq!(parse_number("x"), None);
    }
}
