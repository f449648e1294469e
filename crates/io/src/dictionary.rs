//! OpenCV dictionary files (written as YAML, read as YAML or XML), as
//! `cv::aruco::Dictionary::readDictionary/writeDictionary` use: `nmarkers`, `markersize`,
//! `maxCorrectionBits` and one `marker_N: "0101…"` string of `markersize²` bits per marker
//! (row-major, 1 = white).

use std::path::Path;

use tagtrail_markers::Dictionary;
use tagtrail_markers::dictionary::{bits_to_code, code_to_bits};

use crate::IoError;
use crate::error::{read_text, write_bytes};
use crate::opencv_storage::{self, Node};
use crate::opencv_yaml;

/// Reads a custom dictionary; its name is the file stem.
pub fn read_dictionary(path: &Path) -> Result<Dictionary, IoError> {
    let text = read_text(path)?;
    let fail = |m: String| IoError::format(path, m);
    let doc = opencv_storage::parse(&text).map_err(fail)?;
    let int = |key: &str| -> Result<Option<usize>, IoError> {
        match opencv_storage::number(&doc, key).map_err(fail)? {
            Some(v) if v >= 0.0 && v.fract() == 0.0 => Ok(Some(v as usize)),
            Some(v) => Err(fail(format!(
                "`{key}` must be a non-negative integer, got {v}"
            ))),
            None => Ok(None),
        }
    };
    let n = int("markersize")?.ok_or_else(|| fail("no `markersize`".into()))?;
    let count = int("nmarkers")?.ok_or_else(|| fail("no `nmarkers`".into()))?;
    let correction = int("maxCorrectionBits")?.unwrap_or(0) as u32;
    let mut codes = Vec::with_capacity(count);
    for i in 0..count {
        let key = format!("marker_{i}");
        let s = match doc.get(&key) {
            Some(Node::Scalar(s)) => s,
            _ => return Err(fail(format!("`{key}` is missing (nmarkers is {count})"))),
        };
        if s.len() != n * n || !s.bytes().all(|b| b == b'0' || b == b'1') {
            return Err(fail(format!(
                "`{key}` must be {} characters of 0/1, got `{s}`",
                n * n
            )));
        }
        codes.push(bits_to_code(
            &s.bytes().map(|b| b == b'1').collect::<Vec<_>>(),
        ));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Dictionary::custom(name, n, codes, correction).map_err(|e| fail(e.to_string()))
}

/// The YAML text of a dictionary (readable by OpenCV's `readDictionary`).
pub fn dictionary_to_yaml(dict: &Dictionary) -> String {
    let mut out = opencv_yaml::header();
    opencv_yaml::write_scalar(&mut out, "nmarkers", &dict.len().to_string());
    opencv_yaml::write_scalar(&mut out, "markersize", &dict.marker_size().to_string());
    opencv_yaml::write_scalar(
        &mut out,
        "maxCorrectionBits",
        &dict.max_correction_bits().to_string(),
    );
    for (i, &code) in dict.codes().iter().enumerate() {
        let bits: String = code_to_bits(code, dict.marker_size())
            .iter()
            .map(|&b| if b { '1' } else { '0' })
            .collect();
        // Quoted so that YAML keeps leading zeros.
        out.push_str(&format!("marker_{i}: \"{bits}\"\n"));
    }
    out
}

/// Writes a dictionary file.
pub fn write_dictionary(path: &Path, dict: &Dictionary) -> Result<(), IoError> {
    write_bytes(path, dictionary_to_yaml(dict).as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_tutorial_custom_dictionary() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data/opencv-aruco-tutorial/params/tutorial_dict.yml");
        if !p.exists() {
            eprintln!("SKIPPED: {} not found (../shared is absent)", p.display());
            return;
        }
        let d = read_dictionary(&p).unwrap();
        assert_eq!((d.len(), d.marker_size()), (35, 6));
        assert_eq!(
            d.bits(0)
                .unwrap()
                .iter()
                .map(|&b| b as u8)
                .collect::<Vec<_>>()[..6],
            [1, 0, 1, 0, 1, 1]
        );
    }

    #[test]
    fn round_trip_and_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("d.yml");
        let d = Dictionary::predefined("DICT_4X4_50").unwrap();
        write_dictionary(&p, &d).unwrap();
        let back = read_dictionary(&p).unwrap();
        assert_eq!(back.codes(), d.codes());
        assert_eq!(back.max_correction_bits(), d.max_correction_bits());
        std::fs::write(
            &p,
            "%YAML:1.0\nnmarkers: 2\nmarkersize: 4\nmarker_0: \"0101010101010101\"\n",
        )
        .unwrap();
        let e = read_dictionary(&p).unwrap_err().to_string();
        assert!(e.contains("d.yml") && e.contains("marker_1"), "{e}");
        std::fs::write(
            &p,
            "%YAML:1.0\nnmarkers: 1\nmarkersize: 4\nmarker_0: \"01\"\n",
        )
        .unwrap();
        assert!(
            read_dictionary(&p)
                .unwrap_err()
                .to_string()
                .contains("16 characters")
        );
    }
}
