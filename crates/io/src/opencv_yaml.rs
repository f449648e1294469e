//! A reader and writer for the subset of OpenCV FileStorage YAML that camera and dictionary
//! files use: the `%YAML:1.0` header, top-level `key: scalar` pairs and `!!opencv-matrix`
//! maps (`rows`, `cols`, `dt`, `data: [..]`, the list possibly spanning lines). Anything else
//! is kept as raw text so unknown fields never break a read. The XML form is in
//! [`opencv_xml`](crate::opencv_xml); [`opencv_storage`](crate::opencv_storage) reads either.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::opencv_storage::parse_number;
pub use crate::opencv_storage::{Document, Node, number};

/// Parses the text; errors give the line number and what was expected.
pub fn parse(text: &str) -> Result<Document, String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut doc = Document::new();
    let mut i = 0;
    if lines
        .first()
        .is_some_and(|l| l.trim_start().starts_with("%YAML"))
    {
        i = 1;
    } else if lines
        .first()
        .is_some_and(|l| l.trim_start().starts_with("<?xml"))
    {
        return Err(
            "this is an OpenCV XML file, not YAML (read it with opencv_storage::parse)".into(),
        );
    }
    while i < lines.len() {
        let line = strip_comment(lines[i]);
        let lineno = i + 1;
        i += 1;
        if line.trim().is_empty() || line.trim() == "---" || line.trim() == "..." {
            continue;
        }
        if line.starts_with(' ') || line.starts_with('\t') {
            return Err(format!("line {lineno}: unexpected indentation"));
        }
        let (key, rest) = line.split_once(':').ok_or_else(|| {
            format!(
                "line {lineno}: expected `key: value`, found `{}`",
                line.trim()
            )
        })?;
        let key = key.trim().to_string();
        let rest = rest.trim();
        // Collect the indented block that belongs to this key.
        let mut block = Vec::new();
        while i < lines.len()
            && (lines[i].starts_with(' ')
                || lines[i].starts_with('\t')
                || lines[i].trim().is_empty())
        {
            if !lines[i].trim().is_empty() {
                block.push((i + 1, strip_comment(lines[i])));
            }
            i += 1;
        }
        let node = if rest.starts_with("!!opencv-matrix") {
            parse_matrix(&key, &block)?
        } else if block.is_empty() {
            Node::Scalar(unquote(rest))
        } else {
            let mut raw = rest.to_string();
            for (_, l) in &block {
                raw.push('\n');
                raw.push_str(l);
            }
            Node::Other(raw)
        };
        doc.insert(key, node);
    }
    Ok(doc)
}

fn strip_comment(line: &str) -> &str {
    // A `#` starts a comment unless it is inside quotes.
    let mut in_quotes = false;
    for (k, c) in line.char_indices() {
        match c {
            '"' => in_quotes = !in_quotes,
            '#' if !in_quotes => return &line[..k],
            _ => {}
        }
    }
    line
}

fn unquote(s: &str) -> String {
    let s = s.trim();
    if s.len() >= 2
        && ((s.starts_with('"') && s.ends_with('"')) || (s.starts_with('\'') && s.ends_with('\'')))
    {
        s[1..s.len() - 1].to_string()
    } else {
        s.to_string()
    }
}

fn parse_matrix(key: &str, block: &[(usize, &str)]) -> Result<Node, String> {
    let mut fields: BTreeMap<&str, String> = BTreeMap::new();
    let mut k = 0;
    while k < block.len() {
        let (lineno, l) = block[k];
        k += 1;
        let (name, value) = l.split_once(':').ok_or_else(|| {
            format!("line {lineno}: `{key}`: expected `field: value` in the matrix")
        })?;
        let name = name.trim();
        let mut value = value.trim().to_string();
        if name == "data" {
            while !value.contains(']') && k < block.len() {
                value.push(' ');
                value.push_str(block[k].1.trim());
                k += 1;
            }
        }
        fields.insert(
            match name {
                "rows" => "rows",
                "cols" => "cols",
                "dt" => "dt",
                "data" => "data",
                _ => continue,
            },
            value,
        );
    }
    let get = |f: &str| {
        fields
            .get(f)
            .ok_or_else(|| format!("`{key}`: matrix has no `{f}`"))
    };
    let rows: usize = get("rows")?
        .parse()
        .map_err(|_| format!("`{key}`: rows is not an integer"))?;
    let cols: usize = get("cols")?
        .parse()
        .map_err(|_| format!("`{key}`: cols is not an integer"))?;
    let dt = get("dt")?.clone();
    let data_text = get("data")?;
    let inner = data_text
        .trim()
        .strip_prefix('[')
        .and_then(|s| s.strip_suffix(']'))
        .ok_or_else(|| format!("`{key}`: data must be a [ ... ] list"))?;
    let data: Vec<f64> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| parse_number(s).ok_or_else(|| format!("`{key}`: `{s}` is not a number")))
        .collect::<Result<_, _>>()?;
    if data.len() != rows * cols {
        return Err(format!(
            "`{key}`: {rows}x{cols} matrix has {} values",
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

/// Writes a document header; append entries with [`write_scalar`] and [`write_matrix`].
pub fn header() -> String {
    "%YAML:1.0\n---\n".to_string()
}

/// Appends `key: value` (strings that are not numbers are quoted).
pub fn write_scalar(out: &mut String, key: &str, value: &str) {
    let numeric = value.parse::<f64>().is_ok();
    if numeric {
        let _ = writeln!(out, "{key}: {value}");
    } else {
        let _ = writeln!(out, "{key}: \"{}\"", value.replace('"', "'"));
    }
}

/// Appends an `!!opencv-matrix` of doubles.
pub fn write_matrix(out: &mut String, key: &str, rows: usize, cols: usize, data: &[f64]) {
    let _ = writeln!(
        out,
        "{key}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d"
    );
    let items: Vec<String> = data.iter().map(|v| format!("{v:.17e}")).collect();
    let _ = writeln!(out, "   data: [ {} ]", items.join(", "));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_opencv_camera_yaml() {
        let text = "%YAML:1.0\n---\nimage_width: 640\nname: \"a # b\" # comment\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 5.3e+02, 0., 3.4e+02, 0.,\n       5.3e+02, 2.3e+02, 0., 0., 1. ]\n";
        let doc = parse(text).unwrap();
        assert_eq!(doc["image_width"], Node::Scalar("640".into()));
        assert_eq!(doc["name"], Node::Scalar("a # b".into()));
        match &doc["camera_matrix"] {
            Node::Matrix {
                rows: 3,
                cols: 3,
                data,
                ..
            } => assert_eq!(data[4], 530.0),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn malformed_matrices_say_what_is_wrong() {
        let e = parse("%YAML:1.0\nk: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [ 1, 2, 3 ]\n").unwrap_err();
        assert!(e.contains("2x2 matrix has 3 values"), "{e}");
        let e = parse(
            "%YAML:1.0\nk: !!opencv-matrix\n   rows: 1\n   cols: 1\n   dt: d\n   data: [ x ]\n",
        )
        .unwrap_err();
        assert!(e.contains("not a number"), "{e}");
        assert!(
            parse("<?xml version=\"1.0\"?>\n<opencv_storage>")
                .unwrap_err()
                .contains("XML")
        );
        assert!(parse("just text\n").unwrap_err().contains("line 1"));
    }

    #[test]
    fn written_matrices_read_back_exactly() {
        let mut out = header();
        write_matrix(&mut out, "m", 1, 3, &[0.1, -2.5e-7, 1.0 / 3.0]);
        write_scalar(&mut out, "s", "hello");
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
        assert_eq!(doc["s"], Node::Scalar("hello".into()));
    }
}
