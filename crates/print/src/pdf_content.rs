//! PDF content streams: the shapes of a scene as PDF operators. Coordinates are given in
//! metres and written in points with four decimals (35 nm) — written here as text because
//! pdf-writer's operators take `f32`, which on a 1.8 m floor would round to 0.2 µm steps.

use std::f64::consts::FRAC_PI_4;
use std::fmt::Write;

use tagtrail_geometry::nalgebra::{Point2, Vector2};

use crate::artwork::{Anchor, DASH};
use crate::font::{pdf_bytes, text_width};
use crate::scene::{Fill, Item, Part, Scene, Seg, Stroke, Text};
use crate::units::{PT_PER_M, num};

/// Operators of a content stream, coordinates given in metres and written in points.
#[derive(Default)]
pub(crate) struct Ops(pub(crate) String);

impl Ops {
    pub(crate) fn n(&mut self, metres: f64) -> &mut Self {
        let _ = write!(self.0, "{} ", num(metres * PT_PER_M, 4));
        self
    }

    pub(crate) fn p(&mut self, p: Point2<f64>) -> &mut Self {
        self.n(p.x).n(p.y)
    }

    pub(crate) fn op(&mut self, op: &str) -> &mut Self {
        self.0.push_str(op);
        self.0.push('\n');
        self
    }

    fn fill(&mut self, f: &Fill) {
        let _ = writeln!(self.0, "{} g", num(f.gray, 4));
        for poly in &f.subpaths {
            for (k, &q) in poly.iter().enumerate() {
                self.p(q).op(if k == 0 { "m" } else { "l" });
            }
            self.op("h");
        }
        self.op(if f.even_odd { "f*" } else { "f" });
    }

    fn stroke(&mut self, s: &Stroke) {
        // Caps and joins: 1 = round, 0 = butt / miter.
        let style = if s.round { "1 J 1 j" } else { "0 J 0 j" };
        self.op("0 G").n(s.width).op("w").op(style);
        match s.dash {
            Some(d) => {
                let _ = writeln!(self.0, "[{0} {0}] 0 d", num(d * PT_PER_M, 4));
            }
            None => {
                self.op("[] 0 d");
            }
        }
        for seg in &s.segs {
            match *seg {
                Seg::Move(q) => {
                    self.p(q).op("m");
                }
                Seg::Line(q) => {
                    self.p(q).op("l");
                }
                Seg::Arc {
                    center,
                    radius,
                    start,
                    sweep,
                } => self.arc(center, radius, start, sweep),
            }
        }
        self.op("S");
    }

    /// A circular arc as cubic Béziers of at most 45° each: the standard tangent-length
    /// construction `k = 4/3·tan(θ/4)`, whose radial error is 4.2·10⁻⁶·r at 45° (1.3 µm on a
    /// 30 cm radius).
    fn arc(&mut self, c: Point2<f64>, r: f64, start: f64, sweep: f64) {
        let pieces = (sweep.abs() / FRAC_PI_4).ceil().max(1.0) as usize;
        let step = sweep / pieces as f64;
        let k = 4.0 / 3.0 * (step / 4.0).tan();
        let at = |a: f64| c + Vector2::new(a.cos(), a.sin()) * r;
        let tangent = |a: f64| Vector2::new(-a.sin(), a.cos()) * r;
        for i in 0..pieces {
            let a0 = start + step * i as f64;
            let a1 = a0 + step;
            let (p0, p3) = (at(a0), at(a1));
            self.p(p0 + tangent(a0) * k)
                .p(p3 - tangent(a1) * k)
                .p(p3)
                .op("c");
        }
    }

    pub(crate) fn text(&mut self, t: &Text) {
        let shift = match t.anchor {
            Anchor::Start => 0.0,
            Anchor::Middle => text_width(&t.text, t.height) / 2.0,
            Anchor::End => text_width(&t.text, t.height),
        };
        let _ = write!(self.0, "0 g BT /F1 {} Tf ", num(t.height * PT_PER_M, 4));
        self.p(t.at - Vector2::new(shift, 0.0)).op("Td");
        let _ = writeln!(self.0, "({}) Tj ET", escape(&pdf_bytes(&t.text)));
    }

    pub(crate) fn line(&mut self, from: Point2<f64>, to: Point2<f64>, width: f64, dashed: bool) {
        self.stroke(&Stroke {
            part: Part::Mark,
            width,
            round: false,
            dash: dashed.then_some(DASH),
            segs: vec![Seg::Move(from), Seg::Line(to)],
        });
    }
}

/// A PDF string's body: bytes with `(`, `)` and `\` escaped.
fn escape(bytes: &[u8]) -> String {
    let mut s = String::with_capacity(bytes.len());
    for &b in bytes {
        if matches!(b, b'(' | b')' | b'\\') {
            s.push('\\');
        }
        s.push(b as char);
    }
    s
}

pub(crate) fn scene_ops(scene: &Scene) -> String {
    let mut ops = Ops::default();
    for item in &scene.items {
        match item {
            Item::Fill(f) => ops.fill(f),
            Item::Stroke(s) => ops.stroke(s),
            Item::Text(t) => ops.text(t),
        }
    }
    ops.0
}
