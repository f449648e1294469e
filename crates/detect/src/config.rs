//! Detector configuration. `Default` is the only place defaults live; presets are TOML files
//! in `presets/` that state only their deviations from the defaults.

use serde::{Deserialize, Serialize};

use crate::DetectError;

/// Adaptive threshold: a pixel is dark when it is `offset` below the mean of the
/// `window`×`window` box around it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ThresholdConfig {
    /// Box sizes in pixels (odd, ≥ 3), one segmentation pass each. Default `[15, 45]`: 15 px
    /// separates the cells of small markers, 45 px keeps the border ring of large or blurred
    /// ones connected.
    pub windows: Vec<usize>,
    /// Gray levels below the local mean for a pixel to be dark. Default 7 (OpenCV's C).
    pub offset: u8,
}

impl Default for ThresholdConfig {
    fn default() -> Self {
        ThresholdConfig {
            windows: vec![15, 45],
            offset: 7,
        }
    }
}

/// Which candidates count as quads.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuadConfig {
    /// Smallest marker side in pixels (at full resolution). Default 10.
    pub min_side_px: f64,
    /// Largest marker side as a fraction of the image's larger dimension. Default 1.0.
    pub max_side_rate: f64,
    /// Polygon approximation tolerance as a fraction of the contour length (OpenCV's
    /// `polygonalApproxAccuracyRate`). Default 0.03.
    pub approx_rate: f64,
    /// Corners closer than this to the image border (px) reject the candidate. Default 1.
    pub min_border_distance_px: f64,
}

impl Default for QuadConfig {
    fn default() -> Self {
        QuadConfig {
            min_side_px: 10.0,
            max_side_rate: 1.0,
            approx_rate: 0.03,
            min_border_distance_px: 1.0,
        }
    }
}

/// Reading the cells and identifying the code.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DecodeConfig {
    /// Fraction of OpenCV's `maxCorrectionBits` that may be corrected (OpenCV's
    /// `errorCorrectionRate`). Default 0.6.
    pub error_correction_rate: f64,
    /// Fraction of border cells allowed to read white. Default 0.15.
    pub max_border_error_rate: f64,
    /// Minimum gray difference between the darkest and brightest cell. Default 20.
    pub min_contrast: f64,
    /// Also look for white-on-black markers. Default false.
    pub detect_inverted: bool,
    /// Keep a marker that nothing but its cell centres confirms: its corners would not refine
    /// and it is too small for the pattern check. Default false: on the rendered suite this
    /// drops 6 of 8 false positives (blobs of 1–2 px cells) for 0.5–3% of the clean sets'
    /// recall (markers of about a pixel per cell). Also keeps a marker whose refined corners
    /// read another code (`DecodeFailure::Ambiguous`) on its contour's corners.
    pub accept_unverified: bool,
    /// Reject a marker when the strip just outside one of its sides (up to 0.75 cell) has the
    /// border's colour (`DecodeFailure::QuietZone`). Default true: printed markers keep a
    /// quiet zone of at least a cell (the refinement assumes it too); on the rendered suite
    /// and the OpenCV tutorial photos no true marker had one such pixel, and it removes the
    /// last false positive of 200 clutter images. False for markers with something dark
    /// touching them.
    pub require_quiet_zone: bool,
}

impl Default for DecodeConfig {
    fn default() -> Self {
        DecodeConfig {
            error_correction_rate: 0.6,
            max_border_error_rate: 0.15,
            min_contrast: 20.0,
            detect_inverted: false,
            accept_unverified: false,
            require_quiet_zone: true,
        }
    }
}

/// Sub-pixel refinement of the corners from the four edges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RefineConfig {
    /// Refine at all. Default true.
    pub enabled: bool,
    /// Rounds of edge fits (each re-centres the bands on the last corners). Default 2.
    pub iterations: usize,
    /// Longest half-profile across an edge, px; it also never exceeds 45% of a cell.
    /// Default 5.
    pub max_profile_px: f64,
    /// How far the edge band reaches into the white surround, in cells (printed markers keep
    /// at least one cell of quiet zone). Default 0.8.
    pub outer_band_cells: f64,
}

impl Default for RefineConfig {
    fn default() -> Self {
        RefineConfig {
            enabled: true,
            iterations: 2,
            max_profile_px: 5.0,
            outer_band_cells: 0.8,
        }
    }
}

/// All detector parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectConfig {
    /// Thresholding.
    pub threshold: ThresholdConfig,
    /// Quad filters.
    pub quad: QuadConfig,
    /// Decoding.
    pub decode: DecodeConfig,
    /// Corner refinement.
    pub refine: RefineConfig,
    /// Segment an image downscaled by at least this integer factor (1 = full resolution),
    /// then decode and refine at full resolution: the ArUco3 idea. Default 1.
    pub segmentation_downscale: usize,
    /// Images of more pixels than this are segmented at half resolution at least (0 =
    /// never). Default 1 000 000, so 1080p and 4K frames are segmented at half resolution;
    /// tiny markers (under ~12 px a side) are then lost, which `accurate` avoids.
    pub segmentation_max_pixels: usize,
}

impl DetectConfig {
    /// The segmentation downscale factor used for a `width`×`height` image.
    pub fn downscale_for(&self, width: usize, height: usize) -> usize {
        let mut f = self.segmentation_downscale.max(1);
        if self.segmentation_max_pixels > 0 && width * height > self.segmentation_max_pixels {
            f = f.max(2);
        }
        // Never segment an image smaller than 8 px a side.
        f.min((width.min(height) / 8).max(1))
    }
}

impl Default for DetectConfig {
    fn default() -> Self {
        DetectConfig {
            threshold: ThresholdConfig::default(),
            quad: QuadConfig::default(),
            decode: DecodeConfig::default(),
            refine: RefineConfig::default(),
            segmentation_downscale: 1,
            segmentation_max_pixels: 1_000_000,
        }
    }
}

const PRESETS: &[(&str, &str)] = &[
    ("standard", include_str!("../presets/standard.toml")),
    ("fast", include_str!("../presets/fast.toml")),
    ("accurate", include_str!("../presets/accurate.toml")),
];

impl DetectConfig {
    /// A named preset: `standard` (the defaults), `fast`, `accurate`.
    pub fn preset(name: &str) -> Result<Self, DetectError> {
        let text = PRESETS
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t)
            .ok_or_else(|| DetectError::UnknownPreset(name.to_string()))?;
        Self::from_toml_str(name, text)
    }

    /// Parses a config (or preset) from TOML; missing fields keep their defaults.
    pub fn from_toml_str(name: &str, text: &str) -> Result<Self, DetectError> {
        let cfg: DetectConfig = toml::from_str(text).map_err(|e| DetectError::Preset {
            name: name.to_string(),
            message: e.to_string(),
        })?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Checks every field once; the detector never rewrites its config afterwards.
    // `!(v >= lo)` on purpose: NaN must fail every check.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    pub fn validate(&self) -> Result<(), DetectError> {
        let bad = |field, expected, value: String| {
            Err(DetectError::Config {
                field,
                expected,
                value,
            })
        };
        if self.threshold.windows.is_empty() {
            return bad("threshold.windows", "a non-empty list", "[]".into());
        }
        if let Some(w) = self
            .threshold
            .windows
            .iter()
            .find(|&&w| w < 3 || w % 2 == 0 || w > 1001)
        {
            return bad(
                "threshold.windows",
                "odd sizes between 3 and 1001",
                w.to_string(),
            );
        }
        if !(self.quad.min_side_px >= 4.0) {
            return bad(
                "quad.min_side_px",
                ">= 4",
                self.quad.min_side_px.to_string(),
            );
        }
        if !(self.quad.max_side_rate > 0.0 && self.quad.max_side_rate <= 4.0) {
            return bad(
                "quad.max_side_rate",
                "in (0, 4]",
                self.quad.max_side_rate.to_string(),
            );
        }
        if !(self.quad.approx_rate > 0.0 && self.quad.approx_rate < 0.2) {
            return bad(
                "quad.approx_rate",
                "in (0, 0.2)",
                self.quad.approx_rate.to_string(),
            );
        }
        if !(self.quad.min_border_distance_px >= 0.0) {
            return bad(
                "quad.min_border_distance_px",
                ">= 0",
                self.quad.min_border_distance_px.to_string(),
            );
        }
        if !(0.0..=1.0).contains(&self.decode.error_correction_rate) {
            return bad(
                "decode.error_correction_rate",
                "in [0, 1]",
                self.decode.error_correction_rate.to_string(),
            );
        }
        if !(0.0..=0.5).contains(&self.decode.max_border_error_rate) {
            return bad(
                "decode.max_border_error_rate",
                "in [0, 0.5]",
                self.decode.max_border_error_rate.to_string(),
            );
        }
        if !(self.decode.min_contrast >= 0.0 && self.decode.min_contrast <= 255.0) {
            return bad(
                "decode.min_contrast",
                "in [0, 255]",
                self.decode.min_contrast.to_string(),
            );
        }
        if self.refine.iterations > 20 {
            return bad(
                "refine.iterations",
                "at most 20",
                self.refine.iterations.to_string(),
            );
        }
        if !(self.refine.max_profile_px >= 1.0 && self.refine.max_profile_px <= 50.0) {
            return bad(
                "refine.max_profile_px",
                "in [1, 50]",
                self.refine.max_profile_px.to_string(),
            );
        }
        if !(self.refine.outer_band_cells >= 0.3 && self.refine.outer_band_cells <= 3.0) {
            return bad(
                "refine.outer_band_cells",
                "in [0.3, 3]",
                self.refine.outer_band_cells.to_string(),
            );
        }
        if !(1..=8).contains(&self.segmentation_downscale) {
            return bad(
                "segmentation_downscale",
                "between 1 and 8",
                self.segmentation_downscale.to_string(),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_parse_and_standard_is_the_default() {
        assert_eq!(
            DetectConfig::preset("standard").unwrap(),
            DetectConfig::default()
        );
        assert_ne!(
            DetectConfig::preset("fast").unwrap(),
            DetectConfig::default()
        );
        assert!(DetectConfig::preset("accurate").is_ok());
        assert!(matches!(
            DetectConfig::preset("x"),
            Err(DetectError::UnknownPreset(_))
        ));
    }

    #[test]
    fn bad_fields_are_named() {
        let e = DetectConfig::from_toml_str("t", "[threshold]\nwindows = [4]\n").unwrap_err();
        assert!(e.to_string().contains("threshold.windows"), "{e}");
        let e = DetectConfig::from_toml_str("t", "[quad]\nbogus = 1\n").unwrap_err();
        assert!(e.to_string().contains("bogus"), "{e}");
    }
}
