//! Ideal paths, read into the project's [`Track`] (metres, world frame: x right, y up):
//! - e-Yantra ideal file: `x_cm y_cm prev_node next_node branch`, tab (or space/comma)
//!   separated; consecutive rows with the same triple form one branch;
//! - the e-Yantra unsampled pixel file: the same columns in pixels of the original drawing
//!   (y down), converted by a [`PixelFrame`] (default: the 2012 arena's
//!   `x_cm = (x - 1)·0.03527`, `y_cm = (5000 - y - 145)·0.03527`);
//! - CSV polyline: `x,y` rows (centimetres, or as a header says: `x_m,y_m`), optionally a
//!   third `branch` column; branches meet where their ends coincide;
//! - JSON: a `Track` (as in layout files) or `{"units": "cm", "polylines": [[[x, y], ...]]}`;
//! - SVG: paths, polylines and lines (see `svg`), scaled by the drawing's physical size or
//!   by `svg_width_m`, y flipped;
//! - a layout file or built-in layout name that has a track.

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;
use tagtrail_geometry::nalgebra::Point2;
use tagtrail_markers::layout::{Track, TrackElement, TrackPath};

use super::svg::parse_svg;
use crate::IoError;
use crate::error::{read_text, write_bytes};

/// Which reader to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IdealFormat {
    /// By extension and content (see [`read_ideal`]).
    Auto,
    /// e-Yantra ideal file, centimetres.
    Eyantra,
    /// e-Yantra unsampled file, pixels.
    EyantraPixels,
    /// CSV polyline(s).
    Csv,
    /// JSON track or polylines.
    Json,
    /// SVG drawing.
    Svg,
    /// Layout file or built-in name.
    Layout,
}

impl std::str::FromStr for IdealFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s.to_ascii_lowercase().as_str() {
            "auto" => IdealFormat::Auto,
            "eyantra" => IdealFormat::Eyantra,
            "eyantra-pixels" | "pixels" => IdealFormat::EyantraPixels,
            "csv" => IdealFormat::Csv,
            "json" => IdealFormat::Json,
            "svg" => IdealFormat::Svg,
            "layout" => IdealFormat::Layout,
            o => {
                return Err(format!(
                    "unknown ideal format `{o}` (auto, eyantra, eyantra-pixels, csv, json, svg, layout)"
                ));
            }
        })
    }
}

/// Pixels of a drawing to centimetres: `x_cm = (x - x0)·cm_per_px`, `y_cm = (y0 - y)·cm_per_px`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelFrame {
    /// Centimetres per pixel.
    pub cm_per_px: f64,
    /// Pixel x of the world origin.
    pub x0_px: f64,
    /// Pixel y of the world origin (pixel y grows downwards).
    pub y0_px: f64,
}

impl Default for PixelFrame {
    /// The e-Yantra 2012 conversion (`IdealSample.m`): 0.03527 cm/px, x - 1, 5000 - y - 145.
    fn default() -> Self {
        PixelFrame {
            cm_per_px: 0.03527,
            x0_px: 1.0,
            y0_px: 4855.0,
        }
    }
}

/// Reader settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdealOptions {
    /// The format, or `Auto`.
    pub format: IdealFormat,
    /// Width of the line, metres, for formats that do not carry it. Default 0.02 (the
    /// e-Yantra 2012 line measures 2.01 cm on its artwork).
    pub line_width_m: f64,
    /// For pixel files.
    pub pixels: PixelFrame,
    /// Branch ends closer than this share a node (polyline formats), metres.
    pub snap_m: f64,
    /// Width of an SVG drawing's viewBox in metres (overrides the drawing's own size).
    pub svg_width_m: Option<f64>,
}

impl Default for IdealOptions {
    fn default() -> Self {
        IdealOptions {
            format: IdealFormat::Auto,
            line_width_m: 0.02,
            pixels: PixelFrame::default(),
            snap_m: 0.01,
            svg_width_m: None,
        }
    }
}

/// An ideal path as read.
#[derive(Debug, Clone, PartialEq)]
pub struct IdealFile {
    /// The track (branches in file order).
    pub track: Track,
    /// The file's branch id of each path.
    pub branch_ids: Vec<u32>,
    /// The format that was read.
    pub format: IdealFormat,
    /// Things the reader noticed (dropped rows, joined ends).
    pub warnings: Vec<String>,
}

/// Reads an ideal path. `Auto` picks by extension (`.json`, `.svg`, `.toml` or a built-in
/// layout name, `.csv`) and otherwise by the first data row: five fields are an e-Yantra
/// file, in pixels when comma-separated whole numbers with x or y above 1000; two or three
/// fields are a CSV polyline.
pub fn read_ideal(name_or_path: &str, opts: &IdealOptions) -> Result<IdealFile, IoError> {
    let path = Path::new(name_or_path);
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let mut format = opts.format;
    if format == IdealFormat::Auto {
        format = match ext.as_str() {
            "json" => IdealFormat::Json,
            "svg" => IdealFormat::Svg,
            "toml" => IdealFormat::Layout,
            _ if tagtrail_markers::builtin::by_name(name_or_path).is_some() => IdealFormat::Layout,
            _ => IdealFormat::Auto,
        };
    }
    if format == IdealFormat::Layout {
        let layout = crate::layout::load_layout(name_or_path)?;
        let track = layout
            .track
            .ok_or_else(|| IoError::format(path, "the layout has no track"))?;
        let ids = (1..=track.paths.len() as u32).collect();
        return Ok(IdealFile {
            track,
            branch_ids: ids,
            format,
            warnings: vec![],
        });
    }
    let text = read_text(path)?;
    if format == IdealFormat::Auto {
        format = sniff(&text);
    }
    match format {
        IdealFormat::Eyantra => parse_eyantra(path, &text, opts, None),
        IdealFormat::EyantraPixels => parse_eyantra(path, &text, opts, Some(opts.pixels)),
        IdealFormat::Csv => parse_csv(path, &text, opts),
        IdealFormat::Json => parse_json(path, &text, opts),
        IdealFormat::Svg => parse_svg_ideal(path, &text, opts),
        IdealFormat::Auto | IdealFormat::Layout => unreachable!("resolved above"),
    }
}

fn fields(line: &str) -> Vec<&str> {
    line.split(['\t', ',', ' ', ';'])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

fn sniff(text: &str) -> IdealFormat {
    let Some(line) = text.lines().map(str::trim).find(|l| {
        !l.is_empty()
            && !l.starts_with('#')
            && l.split([',', '\t', ' '])
                .all(|f| f.trim().is_empty() || f.trim().parse::<f64>().is_ok())
    }) else {
        return IdealFormat::Csv;
    };
    let f = fields(line);
    if f.len() == 5 {
        let whole = f[..2].iter().all(|s| !s.contains('.'));
        let big = f[..2]
            .iter()
            .any(|s| s.parse::<f64>().is_ok_and(|v| v > 1000.0));
        if line.contains(',') && whole && big {
            IdealFormat::EyantraPixels
        } else {
            IdealFormat::Eyantra
        }
    } else {
        IdealFormat::Csv
    }
}

fn parse_eyantra(
    path: &Path,
    text: &str,
    opts: &IdealOptions,
    pixels: Option<PixelFrame>,
) -> Result<IdealFile, IoError> {
    let err = |line: usize, msg: String| IoError::format(path, format!("line {line}: {msg}"));
    // (from, to, branch) -> points, in file order; a key that comes back after another
    // branch is an error (the file's branches are contiguous).
    let mut order: Vec<(u32, u32, u32)> = Vec::new();
    // Per branch: the line where it begins, and its points.
    type Rows = (usize, Vec<Point2<f64>>);
    let mut points: BTreeMap<(u32, u32, u32), Rows> = BTreeMap::new();
    let mut current: Option<(u32, u32, u32)> = None;
    let mut repeats = 0usize;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f = fields(line);
        if f.len() != 5 {
            return Err(err(
                n,
                format!(
                    "expected 5 fields (x y prev_node next_node branch), found {}: `{line}`",
                    f.len()
                ),
            ));
        }
        let num = |s: &str, what: &str| -> Result<f64, IoError> {
            let v: f64 = s
                .parse()
                .map_err(|_| err(n, format!("{what} `{s}` is not a number")))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(err(n, format!("{what} is not finite")))
            }
        };
        let (x, y) = (num(f[0], "x")?, num(f[1], "y")?);
        let id = |s: &str, what: &str| -> Result<u32, IoError> {
            s.parse::<u32>()
                .map_err(|_| err(n, format!("{what} `{s}` is not a whole number >= 0")))
        };
        let key = (
            id(f[2], "prev_node")?,
            id(f[3], "next_node")?,
            id(f[4], "branch")?,
        );
        let (x_cm, y_cm) = match pixels {
            Some(px) => ((x - px.x0_px) * px.cm_per_px, (px.y0_px - y) * px.cm_per_px),
            None => (x, y),
        };
        let p = Point2::new(x_cm / 100.0, y_cm / 100.0);
        if current != Some(key) {
            if let Some((first, _)) = points.get(&key) {
                return Err(err(
                    n,
                    format!(
                        "branch {} ({} -> {}) continues here after other branches (it began at line {first}); its rows must be contiguous",
                        key.2, key.0, key.1
                    ),
                ));
            }
            if let Some(other) = points.keys().find(|k| k.2 == key.2) {
                return Err(err(
                    n,
                    format!(
                        "branch id {} is used for {} -> {} and for {} -> {}",
                        key.2, other.0, other.1, key.0, key.1
                    ),
                ));
            }
            order.push(key);
            points.insert(key, (n, Vec::new()));
            current = Some(key);
        }
        let list = &mut points.get_mut(&key).expect("inserted").1;
        if list.last() == Some(&p) {
            repeats += 1;
        } else {
            list.push(p);
        }
    }
    let mut warnings = Vec::new();
    if repeats > 0 {
        warnings.push(format!("{repeats} repeated point(s) ignored"));
    }
    let mut paths = Vec::new();
    let mut ids = Vec::new();
    for key in &order {
        let (line, pts) = &points[key];
        if pts.len() < 2 {
            warnings.push(format!(
                "line {line}: branch {} ({} -> {}) has a single point: left out",
                key.2, key.0, key.1
            ));
            continue;
        }
        paths.push(TrackPath {
            from: key.0,
            to: key.1,
            elements: vec![TrackElement::Line(pts.iter().map(|p| [p.x, p.y]).collect())],
        });
        ids.push(key.2);
    }
    if paths.is_empty() {
        return Err(IoError::format(path, "no branch with 2 or more points"));
    }
    Ok(IdealFile {
        track: Track {
            width: opts.line_width_m,
            start: paths.first().map(|p| p.from),
            finish: paths.last().map(|p| p.to),
            paths,
        },
        branch_ids: ids,
        format: if pixels.is_some() {
            IdealFormat::EyantraPixels
        } else {
            IdealFormat::Eyantra
        },
        warnings,
    })
}

fn parse_csv(path: &Path, text: &str, opts: &IdealOptions) -> Result<IdealFile, IoError> {
    let err = |line: usize, msg: String| IoError::format(path, format!("line {line}: {msg}"));
    let mut scale = 0.01; // centimetres unless a header says otherwise
    let mut branches: Vec<(u32, Vec<Point2<f64>>)> = Vec::new();
    let mut seen_data = false;
    for (i, raw) in text.lines().enumerate() {
        let n = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f = fields(line);
        if !seen_data && f.iter().any(|s| s.parse::<f64>().is_err()) {
            let x = f
                .first()
                .map(|s| s.to_ascii_lowercase())
                .unwrap_or_default();
            scale = match x.trim_start_matches('x').trim_start_matches('_') {
                "m" => 1.0,
                "mm" => 0.001,
                "cm" | "" => 0.01,
                other => {
                    return Err(err(
                        n,
                        format!("header column `{x}`: unknown unit `{other}` (x_m, x_cm, x_mm)"),
                    ));
                }
            };
            continue;
        }
        seen_data = true;
        if !(2..=3).contains(&f.len()) {
            return Err(err(
                n,
                format!(
                    "expected x,y or x,y,branch, found {} fields: `{line}`",
                    f.len()
                ),
            ));
        }
        let v: Vec<f64> = f
            .iter()
            .map(|s| {
                s.parse::<f64>()
                    .map_err(|_| err(n, format!("`{s}` is not a number")))
            })
            .collect::<Result<_, _>>()?;
        if v.iter().any(|x| !x.is_finite()) {
            return Err(err(n, "a value is not finite".into()));
        }
        let b = if v.len() == 3 { v[2] as u32 } else { 1 };
        let p = Point2::new(v[0] * scale, v[1] * scale);
        match branches.last_mut() {
            Some((id, pts)) if *id == b => pts.push(p),
            _ => branches.push((b, vec![p])),
        }
    }
    polylines_to_ideal(path, branches, opts, IdealFormat::Csv)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonPolylines {
    #[serde(default = "cm")]
    units: String,
    #[serde(default)]
    width: Option<f64>,
    polylines: Vec<Vec<[f64; 2]>>,
}

fn cm() -> String {
    "cm".into()
}

fn parse_json(path: &Path, text: &str, opts: &IdealOptions) -> Result<IdealFile, IoError> {
    if let Ok(track) = serde_json::from_str::<Track>(text) {
        let ids = (1..=track.paths.len() as u32).collect();
        return Ok(IdealFile {
            track,
            branch_ids: ids,
            format: IdealFormat::Json,
            warnings: vec![],
        });
    }
    let doc: JsonPolylines = serde_json::from_str(text).map_err(|e| {
        IoError::format(
            path,
            format!(
                "line {}: neither a track (width, path) nor {{\"units\", \"polylines\"}}: {e}",
                e.line()
            ),
        )
    })?;
    let scale = match doc.units.as_str() {
        "m" => 1.0,
        "cm" => 0.01,
        "mm" => 0.001,
        u => {
            return Err(IoError::format(
                path,
                format!("units `{u}`: expected m, cm or mm"),
            ));
        }
    };
    let mut o = *opts;
    if let Some(w) = doc.width {
        o.line_width_m = w * scale;
    }
    let branches = doc
        .polylines
        .iter()
        .enumerate()
        .map(|(i, pl)| {
            (
                i as u32 + 1,
                pl.iter()
                    .map(|p| Point2::new(p[0] * scale, p[1] * scale))
                    .collect(),
            )
        })
        .collect();
    polylines_to_ideal(path, branches, &o, IdealFormat::Json)
}

fn parse_svg_ideal(path: &Path, text: &str, opts: &IdealOptions) -> Result<IdealFile, IoError> {
    let d = parse_svg(text).map_err(|e| IoError::format(path, e))?;
    let [vx, vy, vw, vh] = d.view_box;
    let m_per_unit = match (opts.svg_width_m, d.size_m) {
        (Some(w), _) => w / vw,
        (None, Some([w, _])) => w / vw,
        (None, None) => {
            return Err(IoError::format(
                path,
                "the drawing has no physical size (width/height in mm, cm or in): give the arena width",
            ));
        }
    };
    // User units (y down) to the world (y up, origin at the drawing's bottom-left).
    let to_world =
        |p: &Point2<f64>| Point2::new((p.x - vx) * m_per_unit, (vy + vh - p.y) * m_per_unit);
    let branches = d
        .polylines
        .iter()
        .enumerate()
        .map(|(i, pl)| (i as u32 + 1, pl.iter().map(to_world).collect()))
        .collect();
    polylines_to_ideal(path, branches, opts, IdealFormat::Svg)
}

/// Polylines to a track: ends closer than `snap_m` share a node; the first polyline's first
/// point is the start, the last one's last point the finish.
fn polylines_to_ideal(
    path: &Path,
    branches: Vec<(u32, Vec<Point2<f64>>)>,
    opts: &IdealOptions,
    format: IdealFormat,
) -> Result<IdealFile, IoError> {
    let mut nodes: Vec<Point2<f64>> = Vec::new();
    let mut node_of = |p: Point2<f64>| -> u32 {
        if let Some(i) = nodes.iter().position(|q| (q - p).norm() <= opts.snap_m) {
            return i as u32 + 1;
        }
        nodes.push(p);
        nodes.len() as u32
    };
    let mut paths = Vec::new();
    let mut ids = Vec::new();
    let mut warnings = Vec::new();
    for (id, pts) in branches {
        if pts.len() < 2 {
            warnings.push(format!("branch {id} has a single point: left out"));
            continue;
        }
        let from = node_of(pts[0]);
        let to = node_of(*pts.last().expect("2+ points"));
        paths.push(TrackPath {
            from,
            to,
            elements: vec![TrackElement::Line(pts.iter().map(|p| [p.x, p.y]).collect())],
        });
        ids.push(id);
    }
    if paths.is_empty() {
        return Err(IoError::format(path, "no polyline with 2 or more points"));
    }
    Ok(IdealFile {
        track: Track {
            width: opts.line_width_m,
            start: paths.first().map(|p| p.from),
            finish: paths.last().map(|p| p.to),
            paths,
        },
        branch_ids: ids,
        format,
        warnings,
    })
}

/// Writes a track as an e-Yantra ideal file (centimetres, tab-separated), each branch
/// sampled every `step_m` metres along its polyline (vertices kept when closer).
pub fn write_eyantra_ideal(
    path: &Path,
    track: &Track,
    branch_ids: &[u32],
    step_m: f64,
) -> Result<(), IoError> {
    let mut s = String::new();
    for (k, p) in track.paths.iter().enumerate() {
        let id = branch_ids.get(k).copied().unwrap_or(k as u32 + 1);
        let pts = resample(&p.polyline(step_m.min(0.005)), step_m);
        let mut last = String::new();
        for q in pts {
            // Points that print the same (closer than 0.005 mm) are written once.
            let xy = format!("{:.3}\t{:.3}", q.x * 100.0, q.y * 100.0);
            if xy != last {
                s.push_str(&format!("{xy}\t{}\t{}\t{}\n", p.from, p.to, id));
                last = xy;
            }
        }
    }
    write_bytes(path, s.as_bytes())
}

/// Writes a track as JSON (the layout's track schema, metres).
pub fn write_track_json(path: &Path, track: &Track) -> Result<(), IoError> {
    let text =
        serde_json::to_string_pretty(track).map_err(|e| IoError::format(path, e.to_string()))?;
    write_bytes(path, text.as_bytes())
}

fn resample(pts: &[Point2<f64>], step: f64) -> Vec<Point2<f64>> {
    let mut out = vec![pts[0]];
    let mut carry = 0.0;
    for w in pts.windows(2) {
        let d = (w[1] - w[0]).norm();
        let mut s = step - carry;
        while s < d {
            out.push(w[0] + (w[1] - w[0]) * (s / d));
            s += step;
        }
        carry = d - (s - step);
    }
    let last = *pts.last().expect("non-empty");
    if out.last().is_none_or(|q| (q - last).norm() > 1e-9) {
        out.push(last);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> String {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    }

    #[test]
    fn eyantra_cm_and_pixels() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(
            dir.path(),
            "Ideal.txt",
            "59.571\t30.614\t1\t2\t1\n58.866\t30.579\t1\t2\t1\n49.7\t65.1\t2\t3\t2\n49.6\t64.6\t2\t3\t2\n",
        );
        let i = read_ideal(&f, &IdealOptions::default()).unwrap();
        assert_eq!(i.format, IdealFormat::Eyantra);
        assert_eq!(i.branch_ids, vec![1, 2]);
        assert_eq!((i.track.start, i.track.finish), (Some(1), Some(3)));
        let px = write(
            dir.path(),
            "Unsampled.txt",
            "1690,3987,1,2,1 \n1689,3986,1,2,1 \n",
        );
        let i = read_ideal(&px, &IdealOptions::default()).unwrap();
        assert_eq!(i.format, IdealFormat::EyantraPixels);
        let TrackElement::Line(pts) = &i.track.paths[0].elements[0] else {
            panic!()
        };
        // x_cm = (1690 - 1)·0.03527, y_cm = (5000 - 3987 - 145)·0.03527.
        assert!((pts[0][0] * 100.0 - 1689.0 * 0.03527).abs() < 1e-9);
        assert!((pts[0][1] * 100.0 - 868.0 * 0.03527).abs() < 1e-9);
    }

    #[test]
    fn broken_files_name_the_line() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "a.txt", "1\t2\t1\t2\t1\n1\tq\t1\t2\t1\n");
        let e = read_ideal(&f, &IdealOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("a.txt") && e.contains("line 2") && e.contains("`q`"),
            "{e}"
        );
        let f = write(
            dir.path(),
            "b.txt",
            "1\t2\t1\t2\t1\n1\t3\t1\t2\t1\n5\t5\t2\t3\t2\n5\t6\t2\t3\t2\n1\t4\t1\t2\t1\n",
        );
        let e = read_ideal(&f, &IdealOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 5") && e.contains("contiguous"), "{e}");
        let f = write(dir.path(), "c.txt", "1\t2\t1\t2\t-1\n");
        let e = read_ideal(&f, &IdealOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("branch"), "{e}");
    }

    #[test]
    fn polylines_json_svg_and_round_trip() {
        let dir = tempfile::tempdir().unwrap();
        let f = write(dir.path(), "p.csv", "x_m,y_m\n0,0\n1,0\n");
        let i = read_ideal(&f, &IdealOptions::default()).unwrap();
        assert_eq!(i.track.paths.len(), 1);
        let f = write(
            dir.path(),
            "p.json",
            r#"{"units":"cm","polylines":[[[0,0],[100,0]],[[100,0.5],[100,100]]]}"#,
        );
        let i = read_ideal(&f, &IdealOptions::default()).unwrap();
        assert_eq!(
            i.track.paths[1].from, i.track.paths[0].to,
            "ends within 1 cm share a node"
        );
        let svg = r#"<svg width="100cm" height="50cm" viewBox="0 0 1000 500"><path d="M 0 500 L 1000 500"/></svg>"#;
        let f = write(dir.path(), "p.svg", svg);
        let i = read_ideal(&f, &IdealOptions::default()).unwrap();
        let TrackElement::Line(pts) = &i.track.paths[0].elements[0] else {
            panic!()
        };
        assert_eq!(pts[0], [0.0, 0.0]);
        assert!((pts[1][0] - 1.0).abs() < 1e-12);
        let out = dir.path().join("w.txt");
        let t = read_ideal("builtin", &IdealOptions::default()).unwrap();
        write_eyantra_ideal(&out, &t.track, &t.branch_ids, 0.007).unwrap();
        let back = read_ideal(out.to_str().unwrap(), &IdealOptions::default()).unwrap();
        assert_eq!(back.track.paths.len(), t.track.paths.len());
        let json = dir.path().join("t.json");
        write_track_json(&json, &t.track).unwrap();
        assert_eq!(
            read_ideal(json.to_str().unwrap(), &IdealOptions::default())
                .unwrap()
                .track,
            t.track
        );
    }
}
