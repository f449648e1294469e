//! Trace files. The e-Yantra format has no header: `frame, heading_deg, x_cm, y_cm, time_s`,
//! comma-separated, ~25 fps, frames missing where detection failed. A header row is also
//! accepted; it may name the columns in any order and give the length unit in the names
//! (`x_m`, `y_mm`, ...).
//!
//! Reading cleans what can be cleaned and says so, naming the lines: rows with NaN or
//! infinite values are dropped, frames out of order are sorted, a repeated frame keeps its
//! first row, a time that goes back is dropped. What cannot be read is an error.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use crate::IoError;
use crate::error::{read_text, write_bytes};

/// Length unit of a trace's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LengthUnit {
    /// Millimetres.
    Mm,
    /// Centimetres (the e-Yantra files).
    Cm,
    /// Metres.
    M,
}

impl LengthUnit {
    /// Metres per unit.
    pub fn to_m(self) -> f64 {
        match self {
            LengthUnit::Mm => 0.001,
            LengthUnit::Cm => 0.01,
            LengthUnit::M => 1.0,
        }
    }

    fn suffix(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::Cm => "cm",
            LengthUnit::M => "m",
        }
    }
}

impl FromStr for LengthUnit {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "mm" => Ok(LengthUnit::Mm),
            "cm" => Ok(LengthUnit::Cm),
            "m" => Ok(LengthUnit::M),
            other => Err(format!("unknown length unit `{other}` (mm, cm or m)")),
        }
    }
}

impl fmt::Display for LengthUnit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.suffix())
    }
}

/// One row of a trace, in metres, radians and seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceRow {
    /// Line of the file (1-based).
    pub line: usize,
    /// Frame number.
    pub frame: i64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Time, seconds.
    pub t: f64,
}

/// A trace file: rows sorted by frame, unique, finite; and what was cleaned.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceFile {
    /// The rows.
    pub rows: Vec<TraceRow>,
    /// What the reader dropped or reordered, each naming the file's lines.
    pub warnings: Vec<String>,
}

#[derive(Clone, Copy)]
enum Col {
    Frame,
    Heading,
    X(Option<LengthUnit>),
    Y(Option<LengthUnit>),
    Time,
    Skip,
}

fn column(name: &str) -> Col {
    let n = name.trim().trim_matches('"').to_ascii_lowercase();
    let unit = |base: &str| -> Option<Option<LengthUnit>> {
        if n == base {
            return Some(None);
        }
        let rest = n
            .strip_prefix(base)?
            .trim_start_matches(['_', ' ', '(', '[']);
        rest.trim_end_matches([')', ']']).parse().ok().map(Some)
    };
    if let Some(u) = unit("x") {
        return Col::X(u);
    }
    if let Some(u) = unit("y") {
        return Col::Y(u);
    }
    match n.as_str() {
        "frame" | "frame_no" | "frame_number" | "#frame" => Col::Frame,
        "heading" | "heading_deg" | "angle" | "angle_deg" | "orientation" | "theta_deg" => {
            Col::Heading
        }
        "t" | "time" | "time_s" | "t_s" | "timestamp" => Col::Time,
        _ => Col::Skip,
    }
}

fn split(line: &str) -> Vec<&str> {
    line.split([',', '\t', ';', ' '])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

/// Reads a trace whose coordinates are in `unit` unless its header says otherwise.
pub fn read_trace(path: &Path, unit: LengthUnit) -> Result<TraceFile, IoError> {
    parse_trace(path, &read_text(path)?, unit)
}

/// Parses trace text; `path` is only used in messages.
pub fn parse_trace(path: &Path, text: &str, unit: LengthUnit) -> Result<TraceFile, IoError> {
    let err = |line: usize, msg: String| IoError::format(path, format!("line {line}: {msg}"));
    let mut cols = [
        Col::Frame,
        Col::Heading,
        Col::X(None),
        Col::Y(None),
        Col::Time,
    ]
    .to_vec();
    let mut warnings = Vec::new();
    let mut rows: Vec<TraceRow> = Vec::new();
    let mut seen_data = false;
    let mut dropped_nan = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f = split(line);
        let numeric = f.iter().all(|s| s.parse::<f64>().is_ok());
        if !numeric && !seen_data && rows.is_empty() {
            // A header row.
            cols = f.iter().map(|s| column(s)).collect();
            let has = |p: fn(&Col) -> bool| cols.iter().any(p);
            if !(has(|c| matches!(c, Col::X(_)))
                && has(|c| matches!(c, Col::Y(_)))
                && has(|c| matches!(c, Col::Time)))
            {
                return Err(err(
                    line_no,
                    format!(
                        "header `{line}` must name x, y and time columns (e.g. frame,heading_deg,x_cm,y_cm,time_s)"
                    ),
                ));
            }
            continue;
        }
        seen_data = true;
        if f.len() != cols.len() {
            return Err(err(
                line_no,
                format!(
                    "expected {} fields (frame, heading_deg, x_cm, y_cm, time_s), found {}: `{line}`",
                    cols.len(),
                    f.len()
                ),
            ));
        }
        let mut row = TraceRow {
            line: line_no,
            frame: rows.len() as i64,
            heading: 0.0,
            x: f64::NAN,
            y: f64::NAN,
            t: f64::NAN,
        };
        let mut bad: Option<&str> = None;
        for (c, s) in cols.iter().zip(&f) {
            let v: f64 = s
                .parse()
                .map_err(|_| err(line_no, format!("`{s}` is not a number: `{line}`")))?;
            let name = match c {
                Col::Frame => {
                    if !(v.is_finite() && v.fract() == 0.0) {
                        return Err(err(line_no, format!("frame `{s}` is not a whole number")));
                    }
                    row.frame = v as i64;
                    "frame"
                }
                Col::Heading => {
                    row.heading = v.to_radians();
                    "heading"
                }
                Col::X(u) => {
                    row.x = v * u.unwrap_or(unit).to_m();
                    "x"
                }
                Col::Y(u) => {
                    row.y = v * u.unwrap_or(unit).to_m();
                    "y"
                }
                Col::Time => {
                    row.t = v;
                    "time"
                }
                Col::Skip => "",
            };
            if !v.is_finite() && bad.is_none() && !name.is_empty() {
                bad = Some(name);
            }
        }
        if let Some(name) = bad {
            dropped_nan.push(format!("{line_no} ({name})"));
            continue;
        }
        rows.push(row);
    }
    if !dropped_nan.is_empty() {
        warnings.push(format!(
            "{} row(s) with NaN or infinite values dropped, at line(s) {}",
            dropped_nan.len(),
            summarize(&dropped_nan)
        ));
    }
    if rows.is_empty() {
        return Err(IoError::format(path, "the trace has no samples"));
    }
    // Order by frame.
    if let Some(w) = rows.windows(2).find(|w| w[1].frame < w[0].frame) {
        warnings.push(format!(
            "frames out of order (line {}: frame {} after frame {} at line {}); sorted by frame",
            w[1].line, w[1].frame, w[0].frame, w[0].line
        ));
        rows.sort_by_key(|r| r.frame);
    }
    let mut out: Vec<TraceRow> = Vec::with_capacity(rows.len());
    let mut dups = Vec::new();
    let mut back = Vec::new();
    for r in rows {
        match out.last() {
            Some(l) if l.frame == r.frame => dups.push(format!(
                "{} (frame {}, first at line {})",
                r.line, r.frame, l.line
            )),
            Some(l) if r.t <= l.t => back.push(format!("{} ({} s after {} s)", r.line, r.t, l.t)),
            _ => out.push(r),
        }
    }
    if !dups.is_empty() {
        warnings.push(format!(
            "{} repeated frame(s) dropped (the first row of a frame is kept), at line(s) {}",
            dups.len(),
            summarize(&dups)
        ));
    }
    if !back.is_empty() {
        warnings.push(format!(
            "{} row(s) whose time does not increase dropped, at line(s) {}",
            back.len(),
            summarize(&back)
        ));
    }
    Ok(TraceFile {
        rows: out,
        warnings,
    })
}

fn summarize(items: &[String]) -> String {
    if items.len() <= 5 {
        items.join(", ")
    } else {
        format!("{}, ... ({} more)", items[..5].join(", "), items.len() - 5)
    }
}

/// Writes rows in the e-Yantra format (no header; centimetres, degrees, seconds).
pub fn write_trace(path: &Path, rows: &[TraceRow]) -> Result<(), IoError> {
    let mut s = String::with_capacity(rows.len() * 48);
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},{}\n",
            r.frame,
            r.heading.to_degrees(),
            r.x * 100.0,
            r.y * 100.0,
            r.t
        ));
    }
    write_bytes(path, s.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("run.csv")
    }

    #[test]
    fn eyantra_rows_and_header_rows() {
        let t = parse_trace(
            p(),
            "0,176.4,53.4867,31.2192,0.04\n1,90,53.5,31.3,0.08\n",
            LengthUnit::Cm,
        )
        .unwrap();
        assert_eq!(t.rows.len(), 2);
        assert!((t.rows[0].x - 0.534867).abs() < 1e-12);
        assert!((t.rows[1].heading - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert!(t.warnings.is_empty());
        let h = parse_trace(
            p(),
            "time_s,x_m,y_m\n0.0,0.5,0.25\n0.04,0.51,0.25\n",
            LengthUnit::Cm,
        )
        .unwrap();
        assert_eq!(h.rows[1].frame, 1);
        assert!((h.rows[1].x - 0.51).abs() < 1e-12, "the header's unit wins");
    }

    #[test]
    fn bad_rows_are_named_by_line() {
        let e = parse_trace(p(), "0,0,1,1,0.0\n1,0,1,x,0.04\n", LengthUnit::Cm)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("run.csv") && e.contains("line 2") && e.contains("`x`"),
            "{e}"
        );
        let e = parse_trace(p(), "0,0,1,1\n", LengthUnit::Cm)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 1") && e.contains("expected 5 fields"),
            "{e}"
        );
        let e = parse_trace(p(), "\n# nothing\n", LengthUnit::Cm)
            .unwrap_err()
            .to_string();
        assert!(e.contains("no samples"), "{e}");
    }

    #[test]
    fn nan_disorder_and_duplicates_are_cleaned_with_warnings() {
        let text = "0,0,1,1,0.00\n2,0,1,NaN,0.08\n3,0,1,1,0.12\n1,0,1,1,0.04\n3,0,9,9,0.12\n4,0,1,1,0.10\n5,0,1,1,0.2\n";
        let t = parse_trace(p(), text, LengthUnit::Cm).unwrap();
        let frames: Vec<i64> = t.rows.iter().map(|r| r.frame).collect();
        assert_eq!(frames, vec![0, 1, 3, 5]);
        let w = t.warnings.join("\n");
        assert!(w.contains("line(s) 2 (y)"), "{w}");
        assert!(w.contains("out of order (line 4"), "{w}");
        assert!(
            w.contains("repeated frame") && w.contains("5 (frame 3, first at line 3)"),
            "{w}"
        );
        assert!(
            w.contains("time does not increase") && w.contains("6 (0.1 s after 0.12 s)"),
            "{w}"
        );
    }

    #[test]
    fn write_then_read_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("t.csv");
        let rows = vec![
            TraceRow {
                line: 1,
                frame: 0,
                heading: 0.5,
                x: 0.5,
                y: 0.25,
                t: 0.04,
            },
            TraceRow {
                line: 2,
                frame: 2,
                heading: -0.5,
                x: 0.52,
                y: 0.26,
                t: 0.12,
            },
        ];
        write_trace(&f, &rows).unwrap();
        let back = read_trace(&f, LengthUnit::Cm).unwrap();
        for (a, b) in rows.iter().zip(&back.rows) {
            assert_eq!(a.frame, b.frame);
            assert!((a.x - b.x).abs() < 1e-12 && (a.heading - b.heading).abs() < 1e-12);
        }
        let e = read_trace(&dir.path().join("missing.csv"), LengthUnit::Cm).unwrap_err();
        assert!(e.to_string().contains("missing.csv"));
    }
}
