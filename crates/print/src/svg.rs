//! SVG at exact physical size: `width`/`height` in millimetres and a viewBox in millimetres,
//! so one user unit is one millimetre; y runs down the page, so layout points are flipped.
//! Numbers have six decimals (1 nm).

use std::fmt::Write;

use tagtrail_geometry::nalgebra::Point2;

use crate::PrintError;
use crate::artwork::{Anchor, Artwork};
use crate::scene::{Fill, Item, Part, Scene, Seg, Stroke, Text};
use crate::units::{MM_PER_M, num};

/// Decimals of millimetre coordinates.
const DECIMALS: usize = 6;

/// The artwork as an SVG document.
pub fn svg(art: &Artwork) -> Result<String, PrintError> {
    Ok(scene_svg(&Scene::new(art)?))
}

struct Writer {
    out: String,
    height: f64,
}

impl Writer {
    fn n(&self, v: f64) -> String {
        num(v * MM_PER_M, DECIMALS)
    }

    /// `x y` of a layout point in SVG millimetres.
    fn xy(&self, p: Point2<f64>) -> String {
        format!("{} {}", self.n(p.x), self.n(self.height - p.y))
    }
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn color(gray: f64) -> String {
    let v = (gray.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{v:02x}{v:02x}{v:02x}")
}

/// A scene as an SVG document.
pub fn scene_svg(scene: &Scene) -> String {
    let mut w = Writer {
        out: String::new(),
        height: scene.size[1],
    };
    let (sw, sh) = (w.n(scene.size[0]), w.n(scene.size[1]));
    w.out
        .push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    w.out.push_str(
        "<!-- tagtrail: 1 unit = 1 mm; print at 100 % (actual size), never \"fit to page\" -->\n",
    );
    let _ = writeln!(
        w.out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"{sw}mm\" height=\"{sh}mm\" viewBox=\"0 0 {sw} {sh}\">"
    );
    let _ = writeln!(w.out, "<title>{}</title>", escape(&scene.title));
    let _ = writeln!(
        w.out,
        "<rect x=\"0\" y=\"0\" width=\"{sw}\" height=\"{sh}\" fill=\"#ffffff\"/>"
    );
    for item in &scene.items {
        match item {
            Item::Fill(f) => fill(&mut w, f),
            Item::Stroke(s) => stroke(&mut w, s),
            Item::Text(t) => text(&mut w, t),
        }
    }
    w.out.push_str("</svg>\n");
    w.out
}

fn fill(w: &mut Writer, f: &Fill) {
    let mut d = String::new();
    for poly in &f.subpaths {
        for (k, &p) in poly.iter().enumerate() {
            let _ = write!(d, "{}{}", if k == 0 { "M" } else { "L" }, w.xy(p));
        }
        d.push('Z');
    }
    let id = match f.part {
        Part::Marker(id) => format!(" id=\"marker-{id}\""),
        Part::Chessboard => " id=\"chessboard\"".into(),
        _ => String::new(),
    };
    let rule = if f.even_odd {
        " fill-rule=\"evenodd\""
    } else {
        ""
    };
    let _ = writeln!(
        w.out,
        "<path{id} fill=\"{}\"{rule} d=\"{d}\"/>",
        color(f.gray)
    );
}

fn stroke(w: &mut Writer, s: &Stroke) {
    let mut d = String::new();
    for seg in &s.segs {
        match *seg {
            Seg::Move(p) => {
                let _ = write!(d, "M{}", w.xy(p));
            }
            Seg::Line(p) => {
                let _ = write!(d, "L{}", w.xy(p));
            }
            Seg::Arc { radius, sweep, .. } => {
                // |sweep| ≤ π/2, so never the large arc; the page's y is flipped, which turns a
                // counter-clockwise layout arc into SVG's positive-angle direction.
                let r = w.n(radius);
                let _ = write!(
                    d,
                    "A{r} {r} 0 0 {} {}",
                    (sweep > 0.0) as u8,
                    w.xy(seg.end())
                );
            }
        }
    }
    let caps = if s.round {
        " stroke-linecap=\"round\" stroke-linejoin=\"round\""
    } else {
        " stroke-linecap=\"butt\" stroke-linejoin=\"miter\""
    };
    let dash = s
        .dash
        .map(|l| format!(" stroke-dasharray=\"{0} {0}\"", w.n(l)))
        .unwrap_or_default();
    let class = if s.part == Part::Track {
        " class=\"track\""
    } else {
        ""
    };
    let _ = writeln!(
        w.out,
        "<path{class} fill=\"none\" stroke=\"#000000\" stroke-width=\"{}\"{caps}{dash} d=\"{d}\"/>",
        w.n(s.width)
    );
}

fn text(w: &mut Writer, t: &Text) {
    let anchor = match t.anchor {
        Anchor::Start => "start",
        Anchor::Middle => "middle",
        Anchor::End => "end",
    };
    let [x, y] = [w.n(t.at.x), w.n(w.height - t.at.y)];
    let _ = writeln!(
        w.out,
        "<text x=\"{x}\" y=\"{y}\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"{}\" text-anchor=\"{anchor}\" fill=\"#000000\">{}</text>",
        w.n(t.height),
        escape(&t.text)
    );
}
