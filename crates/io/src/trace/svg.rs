//! Polylines from SVG: `<path d>` (all commands, relative and absolute, Béziers and arcs
//! flattened), `<polyline>`, `<polygon>` and `<line>`, with `transform` on them and their
//! `<g>` ancestors. Coordinates come out in the SVG's user units (y down); the caller maps
//! them to the world. Anything inside `<defs>` is left out.

use tagtrail_geometry::nalgebra::{Matrix3, Point2, Vector2};

/// Curves are flattened into chords at most this long, in user units of the root viewport
/// scaled to ~1000 units across (so 0.5 ≈ 1/2000 of the drawing).
const FLATNESS: f64 = 0.5;

/// The drawing: its viewport and the polylines in user units.
#[derive(Debug, Clone, PartialEq)]
pub struct SvgDrawing {
    /// `viewBox` (`min_x, min_y, width, height`), or `0 0 width height`.
    pub view_box: [f64; 4],
    /// `width` and `height` attributes converted to metres when they carry a physical unit.
    pub size_m: Option<[f64; 2]>,
    /// One polyline per subpath or shape, in user units (after transforms).
    pub polylines: Vec<Vec<Point2<f64>>>,
}

/// Parses SVG text.
pub fn parse_svg(text: &str) -> Result<SvgDrawing, String> {
    let mut stack: Vec<(String, Matrix3<f64>)> = vec![("".into(), Matrix3::identity())];
    let mut view_box: Option<[f64; 4]> = None;
    let mut size: Option<[(f64, Option<f64>); 2]> = None;
    let mut polylines = Vec::new();
    let mut defs = 0usize;
    let mut rest = text;
    // Chord length for curves, set from the root viewport.
    let mut step = FLATNESS;
    while let Some(lt) = rest.find('<') {
        rest = &rest[lt + 1..];
        if let Some(r) = rest.strip_prefix("!--") {
            rest = r.find("-->").map_or("", |e| &r[e + 3..]);
            continue;
        }
        let gt = find_tag_end(rest).ok_or("a tag is not closed")?;
        let tag = &rest[..gt];
        rest = &rest[gt + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(name) = tag.strip_prefix('/') {
            let name = name.trim();
            if name == "defs" {
                defs = defs.saturating_sub(1);
            }
            if stack.len() > 1 && stack.last().is_some_and(|(n, _)| n == name) {
                stack.pop();
            }
            continue;
        }
        let self_closing = tag.trim_end().ends_with('/');
        let tag = tag.trim_end().trim_end_matches('/');
        let name: String = tag.chars().take_while(|c| !c.is_whitespace()).collect();
        let attrs = attributes(&tag[name.len()..]);
        let get = |k: &str| attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.as_str());
        let parent = stack.last().map_or(Matrix3::identity(), |(_, m)| *m);
        let m = match get("transform") {
            Some(t) => parent * parse_transform(t)?,
            None => parent,
        };
        match name.as_str() {
            "svg" if view_box.is_none() => {
                let w = get("width").map(length);
                let h = get("height").map(length);
                if let Some(vb) = get("viewBox") {
                    let v = numbers(vb)?;
                    if v.len() != 4 || !(v[2] > 0.0 && v[3] > 0.0) {
                        return Err(format!(
                            "viewBox `{vb}` must be 4 numbers with a positive size"
                        ));
                    }
                    view_box = Some([v[0], v[1], v[2], v[3]]);
                } else if let (Some(Some(w)), Some(Some(h))) = (w, h) {
                    view_box = Some([0.0, 0.0, w.0, h.0]);
                }
                if let (Some(Some(w)), Some(Some(h))) = (w, h) {
                    size = Some([w, h]);
                }
                let vb = view_box.unwrap_or([0.0, 0.0, 1000.0, 1000.0]);
                step = FLATNESS * vb[2].max(vb[3]) / 1000.0;
            }
            "defs" if !self_closing => defs += 1,
            _ if defs > 0 => {}
            "path" => {
                if let Some(d) = get("d") {
                    for pl in parse_path(d, step)? {
                        polylines.push(apply(&m, pl));
                    }
                }
            }
            "polyline" | "polygon" => {
                let v = numbers(get("points").unwrap_or(""))?;
                let mut pl: Vec<Point2<f64>> =
                    v.chunks_exact(2).map(|c| Point2::new(c[0], c[1])).collect();
                if name == "polygon" && pl.len() > 2 {
                    pl.push(pl[0]);
                }
                if pl.len() >= 2 {
                    polylines.push(apply(&m, pl));
                }
            }
            "line" => {
                let n = |k| {
                    get(k)
                        .and_then(|v| v.trim().parse::<f64>().ok())
                        .unwrap_or(0.0)
                };
                polylines.push(apply(
                    &m,
                    vec![Point2::new(n("x1"), n("y1")), Point2::new(n("x2"), n("y2"))],
                ));
            }
            _ => {}
        }
        if !self_closing && name != "defs" {
            stack.push((name, m));
        }
    }
    let view_box = view_box.ok_or("no <svg> element with a viewBox or width and height")?;
    let size_m = size.and_then(|[w, h]| Some([w.1? * w.0, h.1? * h.0]));
    Ok(SvgDrawing {
        view_box,
        size_m,
        polylines,
    })
}

/// End of a tag, skipping `>` inside quoted attribute values.
fn find_tag_end(s: &str) -> Option<usize> {
    let mut quote: Option<char> = None;
    for (i, c) in s.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), c) if c == q => quote = None,
            (None, '>') => return Some(i),
            _ => {}
        }
    }
    None
}

fn attributes(s: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut rest = s;
    while let Some(eq) = rest.find('=') {
        let name = rest[..eq].trim().to_string();
        let after = rest[eq + 1..].trim_start();
        let Some(q) = after.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            break;
        };
        let body = &after[1..];
        let Some(end) = body.find(q) else { break };
        out.push((
            name.rsplit(char::is_whitespace)
                .next()
                .unwrap_or("")
                .to_string(),
            body[..end].to_string(),
        ));
        rest = &body[end + 1..];
    }
    out
}

/// A length attribute: value and metres per unit (None for user units / px / %).
fn length(s: &str) -> Option<(f64, Option<f64>)> {
    let s = s.trim();
    let split = s
        .find(|c: char| {
            !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')
        })
        .unwrap_or(s.len());
    let v: f64 = s[..split].parse().ok()?;
    let unit = match s[split..].trim() {
        "mm" => Some(0.001),
        "cm" => Some(0.01),
        "m" => Some(1.0),
        "in" => Some(0.0254),
        "pt" => Some(0.0254 / 72.0),
        "pc" => Some(0.0254 / 6.0),
        _ => None,
    };
    Some((v, unit))
}

fn numbers(s: &str) -> Result<Vec<f64>, String> {
    let mut out = Vec::new();
    let mut lex = Lexer {
        s: s.as_bytes(),
        i: 0,
    };
    while lex.skip_separators() {
        out.push(lex.number().ok_or_else(|| format!("bad number in `{s}`"))?);
    }
    Ok(out)
}

fn apply(m: &Matrix3<f64>, pl: Vec<Point2<f64>>) -> Vec<Point2<f64>> {
    pl.into_iter().map(|p| m.transform_point(&p)).collect()
}

fn parse_transform(s: &str) -> Result<Matrix3<f64>, String> {
    let mut m = Matrix3::identity();
    let mut rest = s;
    while let Some(open) = rest.find('(') {
        let name = rest[..open].trim().trim_start_matches(',').trim();
        let close = rest[open..]
            .find(')')
            .ok_or_else(|| format!("transform `{s}` is not closed"))?
            + open;
        let v = numbers(&rest[open + 1..close])?;
        let arg = |i: usize, d: f64| v.get(i).copied().unwrap_or(d);
        let t = match name {
            "matrix" if v.len() == 6 => {
                Matrix3::new(v[0], v[2], v[4], v[1], v[3], v[5], 0.0, 0.0, 1.0)
            }
            "translate" => {
                Matrix3::new(1.0, 0.0, arg(0, 0.0), 0.0, 1.0, arg(1, 0.0), 0.0, 0.0, 1.0)
            }
            "scale" => {
                let sx = arg(0, 1.0);
                Matrix3::new(sx, 0.0, 0.0, 0.0, arg(1, sx), 0.0, 0.0, 0.0, 1.0)
            }
            "rotate" => {
                let (sn, cs) = arg(0, 0.0).to_radians().sin_cos();
                let (cx, cy) = (arg(1, 0.0), arg(2, 0.0));
                let r = Matrix3::new(cs, -sn, 0.0, sn, cs, 0.0, 0.0, 0.0, 1.0);
                let to = Matrix3::new(1.0, 0.0, cx, 0.0, 1.0, cy, 0.0, 0.0, 1.0);
                let back = Matrix3::new(1.0, 0.0, -cx, 0.0, 1.0, -cy, 0.0, 0.0, 1.0);
                to * r * back
            }
            "skewX" => Matrix3::new(
                1.0,
                arg(0, 0.0).to_radians().tan(),
                0.0,
                0.0,
                1.0,
                0.0,
                0.0,
                0.0,
                1.0,
            ),
            "skewY" => Matrix3::new(
                1.0,
                0.0,
                0.0,
                arg(0, 0.0).to_radians().tan(),
                1.0,
                0.0,
                0.0,
                0.0,
                1.0,
            ),
            other => return Err(format!("unsupported transform `{other}` in `{s}`")),
        };
        m *= t;
        rest = &rest[close + 1..];
    }
    Ok(m)
}

struct Lexer<'a> {
    s: &'a [u8],
    i: usize,
}

impl Lexer<'_> {
    /// Skips whitespace and commas; true if something is left.
    fn skip_separators(&mut self) -> bool {
        while self.i < self.s.len()
            && (self.s[self.i].is_ascii_whitespace() || self.s[self.i] == b',')
        {
            self.i += 1;
        }
        self.i < self.s.len()
    }

    fn peek_command(&mut self) -> Option<u8> {
        self.skip_separators();
        self.s
            .get(self.i)
            .copied()
            .filter(|c| c.is_ascii_alphabetic() && *c != b'e' && *c != b'E')
    }

    fn number(&mut self) -> Option<f64> {
        self.skip_separators();
        let start = self.i;
        let s = self.s;
        if self.i < s.len() && (s[self.i] == b'-' || s[self.i] == b'+') {
            self.i += 1;
        }
        let mut dot = false;
        while self.i < s.len() && (s[self.i].is_ascii_digit() || (s[self.i] == b'.' && !dot)) {
            dot |= s[self.i] == b'.';
            self.i += 1;
        }
        if self.i < s.len() && (s[self.i] == b'e' || s[self.i] == b'E') {
            self.i += 1;
            if self.i < s.len() && (s[self.i] == b'-' || s[self.i] == b'+') {
                self.i += 1;
            }
            while self.i < s.len() && s[self.i].is_ascii_digit() {
                self.i += 1;
            }
        }
        std::str::from_utf8(&s[start..self.i]).ok()?.parse().ok()
    }

    /// An arc flag: a single 0 or 1, possibly not separated from the next number.
    fn flag(&mut self) -> Option<bool> {
        self.skip_separators();
        let c = *self.s.get(self.i)?;
        self.i += 1;
        match c {
            b'0' => Some(false),
            b'1' => Some(true),
            _ => None,
        }
    }
}

/// Flattens path data into polylines (one per subpath), chords at most `step` long.
pub fn parse_path(d: &str, step: f64) -> Result<Vec<Vec<Point2<f64>>>, String> {
    let mut lex = Lexer {
        s: d.as_bytes(),
        i: 0,
    };
    let mut out: Vec<Vec<Point2<f64>>> = Vec::new();
    let mut cur: Vec<Point2<f64>> = Vec::new();
    let mut p = Point2::origin();
    let mut start = p;
    let mut last_ctrl: Option<(u8, Point2<f64>)> = None;
    let mut cmd: Option<u8> = None;
    let bad = |what: &str| {
        format!(
            "path data `{}`: {what}",
            d.chars().take(40).collect::<String>()
        )
    };
    let flush = |cur: &mut Vec<Point2<f64>>, out: &mut Vec<Vec<Point2<f64>>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        }
        cur.clear();
    };
    while lex.skip_separators() {
        if let Some(c) = lex.peek_command() {
            lex.i += 1;
            cmd = Some(c);
        }
        let c = cmd.ok_or_else(|| bad("does not start with a command"))?;
        if cur.is_empty() && out.is_empty() && !matches!(c, b'M' | b'm') {
            return Err(bad("must begin with a moveto command (M)"));
        }
        let rel = c.is_ascii_lowercase();
        let base = if rel { p.coords } else { Vector2::zeros() };
        let mut num = || lex.number().ok_or_else(|| bad("a number is missing"));
        match c.to_ascii_uppercase() {
            b'M' => {
                flush(&mut cur, &mut out);
                let (x, y) = (num()?, num()?);
                p = Point2::from(base + Vector2::new(x, y));
                start = p;
                cur.push(p);
                // Further pairs after a moveto are linetos.
                cmd = Some(if rel { b'l' } else { b'L' });
                last_ctrl = None;
                continue;
            }
            b'L' => {
                let (x, y) = (num()?, num()?);
                p = Point2::from(base + Vector2::new(x, y));
                push(&mut cur, p);
                last_ctrl = None;
            }
            b'H' => {
                let x = num()?;
                p = Point2::new(if rel { p.x + x } else { x }, p.y);
                push(&mut cur, p);
                last_ctrl = None;
            }
            b'V' => {
                let y = num()?;
                p = Point2::new(p.x, if rel { p.y + y } else { y });
                push(&mut cur, p);
                last_ctrl = None;
            }
            b'C' | b'S' => {
                let c1 = if c.eq_ignore_ascii_case(&b'C') {
                    let (x, y) = (num()?, num()?);
                    Point2::from(base + Vector2::new(x, y))
                } else {
                    match last_ctrl {
                        Some((b'C', q)) => p + (p - q),
                        _ => p,
                    }
                };
                let (x2, y2, x, y) = (num()?, num()?, num()?, num()?);
                let c2 = Point2::from(base + Vector2::new(x2, y2));
                let e = Point2::from(base + Vector2::new(x, y));
                let n = segments(&[p, c1, c2, e], step);
                for i in 1..=n {
                    let t = i as f64 / n as f64;
                    let u = 1.0 - t;
                    let q = p.coords * u.powi(3)
                        + c1.coords * (3.0 * u * u * t)
                        + c2.coords * (3.0 * u * t * t)
                        + e.coords * t.powi(3);
                    push(&mut cur, Point2::from(q));
                }
                p = e;
                last_ctrl = Some((b'C', c2));
            }
            b'Q' | b'T' => {
                let c1 = if c.eq_ignore_ascii_case(&b'Q') {
                    let (x, y) = (num()?, num()?);
                    Point2::from(base + Vector2::new(x, y))
                } else {
                    match last_ctrl {
                        Some((b'Q', q)) => p + (p - q),
                        _ => p,
                    }
                };
                let (x, y) = (num()?, num()?);
                let e = Point2::from(base + Vector2::new(x, y));
                let n = segments(&[p, c1, e], step);
                for i in 1..=n {
                    let t = i as f64 / n as f64;
                    let u = 1.0 - t;
                    let q = p.coords * (u * u) + c1.coords * (2.0 * u * t) + e.coords * (t * t);
                    push(&mut cur, Point2::from(q));
                }
                p = e;
                last_ctrl = Some((b'Q', c1));
            }
            b'A' => {
                let (rx, ry, rot) = (num()?, num()?, num()?);
                let large = lex.flag().ok_or_else(|| bad("arc flag"))?;
                let sweep = lex.flag().ok_or_else(|| bad("arc flag"))?;
                let (x, y) = (
                    lex.number().ok_or_else(|| bad("arc end"))?,
                    lex.number().ok_or_else(|| bad("arc end"))?,
                );
                let e = Point2::from(base + Vector2::new(x, y));
                for q in arc(p, e, rx, ry, rot, large, sweep, step) {
                    push(&mut cur, q);
                }
                p = e;
                last_ctrl = None;
            }
            b'Z' => {
                push(&mut cur, start);
                p = start;
                flush(&mut cur, &mut out);
                cur.push(p);
                last_ctrl = None;
                cmd = None;
                continue;
            }
            other => return Err(bad(&format!("unknown command `{}`", other as char))),
        }
    }
    flush(&mut cur, &mut out);
    Ok(out)
}

fn push(cur: &mut Vec<Point2<f64>>, p: Point2<f64>) {
    if cur.last().is_none_or(|q| (q - p).norm() > 1e-12) {
        cur.push(p);
    }
}

/// Chords for a Bézier with these control points: by the control polygon's length.
fn segments(ctrl: &[Point2<f64>], step: f64) -> usize {
    let len: f64 = ctrl.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    ((len / step).ceil() as usize).clamp(1, 10_000)
}

/// An elliptical arc (SVG endpoint parameterisation, SVG 1.1 appendix F.6.5), flattened;
/// the points after `p`.
#[allow(clippy::too_many_arguments)]
fn arc(
    p: Point2<f64>,
    e: Point2<f64>,
    rx: f64,
    ry: f64,
    rot_deg: f64,
    large: bool,
    sweep: bool,
    step: f64,
) -> Vec<Point2<f64>> {
    let (mut rx, mut ry) = (rx.abs(), ry.abs());
    if rx == 0.0 || ry == 0.0 || (e - p).norm() < 1e-12 {
        return vec![e];
    }
    let (sn, cs) = rot_deg.to_radians().sin_cos();
    let h = (p - e) / 2.0;
    let x1 = cs * h.x + sn * h.y;
    let y1 = -sn * h.x + cs * h.y;
    let lam = (x1 / rx).powi(2) + (y1 / ry).powi(2);
    if lam > 1.0 {
        rx *= lam.sqrt();
        ry *= lam.sqrt();
    }
    let num = (rx * ry).powi(2) - (rx * y1).powi(2) - (ry * x1).powi(2);
    let den = (rx * y1).powi(2) + (ry * x1).powi(2);
    let mut k = (num / den).max(0.0).sqrt();
    if large == sweep {
        k = -k;
    }
    let cx1 = k * rx * y1 / ry;
    let cy1 = -k * ry * x1 / rx;
    let mid = (p.coords + e.coords) / 2.0;
    let c = Vector2::new(cs * cx1 - sn * cy1 + mid.x, sn * cx1 + cs * cy1 + mid.y);
    let ang = |ux: f64, uy: f64, vx: f64, vy: f64| (ux * vy - uy * vx).atan2(ux * vx + uy * vy);
    let th1 = ang(1.0, 0.0, (x1 - cx1) / rx, (y1 - cy1) / ry);
    let mut dth = ang(
        (x1 - cx1) / rx,
        (y1 - cy1) / ry,
        (-x1 - cx1) / rx,
        (-y1 - cy1) / ry,
    );
    if !sweep && dth > 0.0 {
        dth -= std::f64::consts::TAU;
    } else if sweep && dth < 0.0 {
        dth += std::f64::consts::TAU;
    }
    let n = ((rx.max(ry) * dth.abs() / step).ceil() as usize).clamp(1, 10_000);
    (1..=n)
        .map(|i| {
            if i == n {
                return e;
            }
            let th = th1 + dth * i as f64 / n as f64;
            let (s, co) = th.sin_cos();
            Point2::new(
                cs * rx * co - sn * ry * s + c.x,
                sn * rx * co + cs * ry * s + c.y,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_transforms_and_units() {
        let svg = r#"<?xml version="1.0"?>
<svg xmlns="http://www.w3.org/2000/svg" width="200mm" height="100mm" viewBox="0 0 200 100">
  <!-- a comment with <path d="M 0 0 L 9 9"/> inside -->
  <defs><path d="M 0 0 L 5 5"/></defs>
  <g transform="translate(10,20)">
    <path d="M0,0 h 10 v10 H 0 z"/>
    <path d="m 50 0 a 10 10 0 0 1 20 0"/>
  </g>
  <polyline points="0,90 100,90"/>
  <path d="M 0 50 C 0 50 100 50 100 50 Q 150 50 150 60"/>
</svg>"#;
        let d = parse_svg(svg).unwrap();
        assert_eq!(d.view_box, [0.0, 0.0, 200.0, 100.0]);
        let s = d.size_m.unwrap();
        assert!((s[0] - 0.2).abs() < 1e-12 && (s[1] - 0.1).abs() < 1e-12);
        assert_eq!(d.polylines.len(), 4, "{:?}", d.polylines);
        // The square, moved by the group's transform and closed.
        let sq = &d.polylines[0];
        assert_eq!(sq.first(), Some(&Point2::new(10.0, 20.0)));
        assert_eq!(sq.last(), Some(&Point2::new(10.0, 20.0)));
        assert!(sq.contains(&Point2::new(20.0, 30.0)));
        // The half circle of radius 10 from (60,20) to (80,20): every point 10 from (70,20).
        let arc = &d.polylines[1];
        assert!(arc.len() > 20);
        for q in arc {
            assert!(
                ((q - Point2::new(70.0, 20.0)).norm() - 10.0).abs() < 1e-9,
                "{q}"
            );
        }
        // With sweep 1 the arc bulges to -y (y down: drawn above the chord).
        assert!(arc.iter().any(|q| q.y < 11.0));
        let last = d.polylines[3].last().unwrap();
        assert!((last - Point2::new(150.0, 60.0)).norm() < 1e-9);
        assert!(parse_svg("<svg></svg>").is_err());
        assert!(parse_path("M 0 0 L 1", 1.0).is_err());
        assert!(parse_path("L 1 1", 1.0).unwrap_err().contains("moveto"));
        assert!(parse_path("1 1", 1.0).unwrap_err().contains("command"));
    }
}
