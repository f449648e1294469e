//! Helpers shared by the integration tests: the artworks under test and tiny parsers of our
//! own SVG and PDF output (so the tests read what a printer would get, not internals).
#![allow(dead_code)]

use tagtrail_markers::{Dictionary, builtin};
use tagtrail_print::units::mm;
use tagtrail_print::*;

pub fn arena() -> Artwork {
    let l = builtin::builtin_arena();
    let d = Dictionary::predefined(&l.dictionary).unwrap();
    Artwork::new(l, d).unwrap()
}

pub fn charuco(legacy: bool) -> Artwork {
    let d = Dictionary::predefined("DICT_4X4_50").unwrap();
    charuco_board(
        &d,
        &CharucoBoardSpec {
            squares_x: 5,
            squares_y: 4,
            square: 0.04,
            marker: 0.03,
            first_id: 0,
            legacy,
            margin: 0.01,
            border_bits: 1,
            caption: true,
        },
    )
    .unwrap()
}

pub fn grid() -> Artwork {
    let d = Dictionary::predefined("DICT_6X6_250").unwrap();
    grid_board(
        &d,
        &GridBoardSpec {
            markers_x: 3,
            markers_y: 4,
            marker: 0.04,
            separation: 0.01,
            first_id: 5,
            margin: 0.01,
            border_bits: 1,
            caption: true,
        },
    )
    .unwrap()
}

pub fn single(dict: &str, id: usize, side_mm: f64, caption: bool) -> Artwork {
    let d = Dictionary::predefined(dict).unwrap();
    single_marker(
        &d,
        &SingleMarker {
            id,
            side: mm(side_mm),
            border_bits: 1,
            quiet: None,
            caption,
        },
    )
    .unwrap()
}

pub fn sheet() -> Vec<Artwork> {
    let d = Dictionary::predefined("DICT_5X5_100").unwrap();
    marker_sheets(
        &d,
        &SheetSpec {
            first_id: 3,
            count: Some(15),
            side: mm(40.0),
            border_bits: 1,
            quiet: None,
            gap: mm(8.0),
            margin: mm(10.0),
            paper: Paper::by_name("A4").unwrap(),
            caption: true,
        },
    )
    .unwrap()
}

/// The value of attribute `name` in the first tag that starts with `tag`.
pub fn attr<'a>(svg: &'a str, tag: &str, name: &str) -> &'a str {
    let start = svg.find(tag).unwrap_or_else(|| panic!("no {tag}"));
    let rest = &svg[start..];
    let end = rest.find('>').unwrap();
    let t = &rest[..end];
    let key = format!(" {name}=\"");
    let a = t.find(&key).unwrap_or_else(|| panic!("no {name} in {tag}")) + key.len();
    &t[a..a + t[a..].find('"').unwrap()]
}

/// The subpaths of an SVG path `d` made of `M x y`, `L x y` and `Z`.
pub fn polygons(d: &str) -> Vec<Vec<[f64; 2]>> {
    let mut out: Vec<Vec<[f64; 2]>> = Vec::new();
    let spaced = d
        .replace('M', " M ")
        .replace('L', " L ")
        .replace('Z', " Z ");
    let mut tok = spaced.split_whitespace();
    while let Some(t) = tok.next() {
        match t {
            "M" | "L" => {
                let x: f64 = tok.next().unwrap().parse().unwrap();
                let y: f64 = tok.next().unwrap().parse().unwrap();
                if t == "M" {
                    out.push(Vec::new());
                }
                out.last_mut().unwrap().push([x, y]);
            }
            "Z" => {}
            other => panic!("unexpected path token {other}"),
        }
    }
    out
}

/// Even-odd point-in-polygons.
pub fn even_odd(polys: &[Vec<[f64; 2]>], p: [f64; 2]) -> bool {
    let mut inside = false;
    for poly in polys {
        for i in 0..poly.len() {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            if (a[1] <= p[1]) != (b[1] <= p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if x > p[0] {
                    inside = !inside;
                }
            }
        }
    }
    inside
}

/// The PDF as text with one character per byte (non-ASCII bytes become `?`), so that
/// string offsets are byte offsets.
pub fn ascii(pdf: &[u8]) -> String {
    pdf.iter()
        .map(|&b| if b.is_ascii() { b as char } else { '?' })
        .collect()
}

/// Every `/MediaBox [x0 y0 x1 y1]` of a PDF, in order.
pub fn media_boxes(pdf: &[u8]) -> Vec<[f64; 4]> {
    let text = ascii(pdf);
    text.match_indices("/MediaBox [")
        .map(|(i, m)| {
            let rest = &text[i + m.len()..];
            let body = &rest[..rest.find(']').unwrap()];
            let v: Vec<f64> = body
                .split_whitespace()
                .map(|s| s.parse().unwrap())
                .collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

/// Checks the cross-reference table: every entry points at `N 0 obj`. Returns the number of
/// objects.
pub fn check_xref(pdf: &[u8]) -> usize {
    let text = ascii(pdf);
    assert!(pdf.starts_with(b"%PDF-1."), "header");
    assert!(text.trim_end().ends_with("%%EOF"), "trailer");
    let sx = text.rfind("startxref").unwrap();
    let offset: usize = text[sx + 9..]
        .split_whitespace()
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        text[offset..].starts_with("xref"),
        "startxref points at the xref table"
    );
    let mut lines = text[offset..].lines().skip(1);
    let header: Vec<usize> = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(|s| s.parse().unwrap())
        .collect();
    let (first, count) = (header[0], header[1]);
    assert_eq!(first, 0);
    for n in 0..count {
        let entry = lines.next().unwrap();
        let f: Vec<&str> = entry.split_whitespace().collect();
        if f[2] == "n" {
            let at: usize = f[0].parse().unwrap();
            assert!(
                text[at..].starts_with(&format!("{n} 0 obj")),
                "object {n} at {at}"
            );
        }
    }
    count - 1
}

/// Number of page objects.
pub fn page_count(pdf: &[u8]) -> usize {
    ascii(pdf).matches("/Type /Page\n").count()
}
