//! Units and paper. Artwork is in metres (the layout frame); SVG is written in millimetres and
//! PDF in points, 1 pt = 1/72 inch = 25.4/72 mm exactly.

use crate::PrintError;

/// Millimetres per metre.
pub const MM_PER_M: f64 = 1000.0;
/// PostScript points per metre: 72 per inch, 0.0254 m per inch.
pub const PT_PER_M: f64 = 72.0 / 0.0254;
/// Metres per inch.
pub const M_PER_INCH: f64 = 0.0254;

/// Millimetres to metres.
pub fn mm(v: f64) -> f64 {
    v / MM_PER_M
}

/// A paper size, portrait (width ≤ height), metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Paper {
    /// Name as shown to the user (`A4`).
    pub name: String,
    /// Width, metres.
    pub width: f64,
    /// Height, metres.
    pub height: f64,
}

/// Names accepted by [`Paper::by_name`].
pub const PAPER_NAMES: &[&str] = &["A4", "A3", "A2", "A1", "A0", "Letter", "Legal", "Tabloid"];

impl Paper {
    /// A paper by name, case-insensitive: ISO A0–A4, US Letter, Legal and Tabloid.
    pub fn by_name(name: &str) -> Result<Self, PrintError> {
        // ISO 216 sizes in millimetres; US sizes in inches.
        let (w_mm, h_mm) = match name.to_ascii_lowercase().as_str() {
            "a4" => (210.0, 297.0),
            "a3" => (297.0, 420.0),
            "a2" => (420.0, 594.0),
            "a1" => (594.0, 841.0),
            "a0" => (841.0, 1189.0),
            "letter" => (8.5 * 25.4, 11.0 * 25.4),
            "legal" => (8.5 * 25.4, 14.0 * 25.4),
            "tabloid" => (11.0 * 25.4, 17.0 * 25.4),
            _ => {
                return Err(PrintError::invalid(
                    "paper",
                    format!("one of {}", PAPER_NAMES.join(", ")),
                    name,
                ));
            }
        };
        let canonical = PAPER_NAMES
            .iter()
            .find(|n| n.eq_ignore_ascii_case(name))
            .copied()
            .unwrap_or(name);
        Ok(Paper {
            name: canonical.to_string(),
            width: mm(w_mm),
            height: mm(h_mm),
        })
    }

    /// The same paper turned a quarter (width and height swapped).
    pub fn landscape(&self) -> Self {
        Paper {
            name: format!("{} landscape", self.name),
            width: self.height,
            height: self.width,
        }
    }
}

/// A number for SVG/PDF text: at most `decimals` digits after the point, trailing zeros and
/// `-0` removed, so files stay small and exact to 10^-decimals of their unit.
pub fn num(v: f64, decimals: usize) -> String {
    let mut s = format!("{v:.decimals$}");
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" {
        s = "0".into();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_names_and_points() {
        let a4 = Paper::by_name("a4").unwrap();
        assert_eq!(a4.name, "A4");
        assert!((a4.width * PT_PER_M - 595.2755905511812).abs() < 1e-9);
        assert!((Paper::by_name("letter").unwrap().width * PT_PER_M - 612.0).abs() < 1e-9);
        assert!(Paper::by_name("B5").unwrap_err().to_string().contains("A4"));
        assert_eq!(a4.landscape().width, a4.height);
    }

    #[test]
    fn numbers_are_short_and_exact() {
        assert_eq!(num(1.5000, 6), "1.5");
        assert_eq!(num(2.0, 6), "2");
        assert_eq!(num(-0.0000001, 6), "0");
        assert_eq!(num(1828.8, 6), "1828.8");
        assert_eq!(num(0.1234567, 6), "0.123457");
    }
}
