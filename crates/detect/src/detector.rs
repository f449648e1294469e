//! The detection pipeline: five steps over one image.

use std::cell::RefCell;

use nalgebra::Point2;
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

use crate::DetectError;
use crate::config::DetectConfig;
use crate::decode::{DecodeFailure, decode, decode_size, order_corners};
use crate::quad::{centroid, fit_quad};
use crate::refine::{refine_corners, snap_quad};
use crate::segment::{SegmentBuffers, components, trace_outer};
use crate::threshold::{BoxSums, adaptive_threshold, downscale_into};
use crate::verify::{PatternCheck, check_pattern};

/// Segmentation buffers, one set per thread (see [`Detector::detect_filtered`]).
#[derive(Default)]
struct Scratch {
    small: Vec<u8>,
    sums: BoxSums,
    mask: Vec<u8>,
    segments: SegmentBuffers,
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// A detected marker.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Index of the dictionary in the detector's list.
    pub dictionary: usize,
    /// Marker id.
    pub id: usize,
    /// Corners TL, TR, BR, BL of the marker's own frame, pixels (integer = pixel centre).
    pub corners: [Point2<f64>; 4],
    /// Bit errors corrected.
    pub hamming: u32,
    /// White-on-black.
    pub inverted: bool,
    /// How clearly the bits read (0..0.5; see `decode::Decoded::margin`).
    pub margin: f64,
    /// Whether sub-pixel refinement succeeded (else the corners are the contour's).
    pub refined: bool,
    /// How the pixels inside the marker agree with its cell pattern (see [`crate::verify`]).
    pub pattern: PatternCheck,
}

/// A quad that did not become a detection.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// Its corners (clockwise on screen), pixels.
    pub corners: [Point2<f64>; 4],
    /// Why.
    pub reason: DecodeFailure,
}

/// Detections plus what a developer needs to see why something was missed.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DetectionReport {
    /// The markers.
    pub detections: Vec<Detection>,
    /// Quads that did not decode.
    pub rejected: Vec<Rejected>,
    /// Components that passed the size filter, summed over threshold passes.
    pub components: usize,
    /// Quads found, summed over passes.
    pub quads: usize,
}

/// What a targeted search looks for (see [`Detector::detect_wanted`]).
pub struct Wanted<'a> {
    /// Whether marker `(dictionary, id)` is wanted.
    pub accept: &'a dyn Fn(usize, usize) -> bool,
    /// Stop after the threshold pass that has found this many.
    pub enough: usize,
    /// The smallest side the wanted markers can have in this image, pixels (0 if unknown):
    /// the segmentation is downscaled so that they stay at least 20 px there, and decoding
    /// and refinement are at full resolution as always.
    pub min_side_px: f64,
}

/// Side a marker keeps in a downscaled segmentation of a targeted search, pixels: its
/// contour still gives a quad within the refinement's reach.
const MIN_SEGMENTED_SIDE_PX: f64 = 20.0;
/// Largest segmentation downscale of a targeted search.
const MAX_WANTED_DOWNSCALE: usize = 4;

/// A configured detector for a set of dictionaries.
#[derive(Debug, Clone)]
pub struct Detector {
    config: DetectConfig,
    dictionaries: Vec<Dictionary>,
}

impl Detector {
    /// Validates the config once; errors name the field.
    pub fn new(config: DetectConfig, dictionaries: Vec<Dictionary>) -> Result<Self, DetectError> {
        config.validate()?;
        if dictionaries.is_empty() {
            return Err(DetectError::NoDictionary);
        }
        Ok(Detector {
            config,
            dictionaries,
        })
    }

    /// The dictionaries, indexed as `Detection::dictionary`.
    pub fn dictionaries(&self) -> &[Dictionary] {
        &self.dictionaries
    }

    /// The configuration.
    pub fn config(&self) -> &DetectConfig {
        &self.config
    }

    /// Detects markers.
    pub fn detect(&self, img: &GrayImage) -> Vec<Detection> {
        self.detect_report(img).detections
    }

    /// Detects markers and reports rejected candidates and stage counts.
    pub fn detect_report(&self, img: &GrayImage) -> DetectionReport {
        let factor = self.config.downscale_for(img.width(), img.height());
        self.detect_at_scale(img, factor)
    }

    /// Detects only the markers `wanted.accept` accepts: every quad is still read, but the
    /// others are neither refined nor reported, which is most of the cost when a few markers
    /// are looked for among many (a robot among the arena's markers). The threshold passes
    /// stop once `wanted.enough` markers are found (later passes only add markers), and
    /// markers known to be large are segmented downscaled (see [`Wanted::min_side_px`]).
    pub fn detect_wanted(&self, img: &GrayImage, wanted: &Wanted) -> Vec<Detection> {
        let by_size = (wanted.min_side_px / MIN_SEGMENTED_SIDE_PX).floor();
        let by_size = if by_size.is_finite() {
            (by_size as usize).clamp(1, MAX_WANTED_DOWNSCALE)
        } else {
            1
        };
        let factor = self
            .config
            .downscale_for(img.width(), img.height())
            .max(by_size);
        self.detect_filtered(img, factor, wanted.accept, wanted.enough)
            .detections
    }

    /// As [`Detector::detect_report`] with the segmentation downscale `factor` given: a
    /// region cut from a larger frame is segmented as the whole frame would be.
    pub(crate) fn detect_at_scale(&self, img: &GrayImage, factor: usize) -> DetectionReport {
        self.detect_filtered(img, factor, &|_, _| true, usize::MAX)
    }

    fn detect_filtered(
        &self,
        img: &GrayImage,
        factor: usize,
        wanted: &dyn Fn(usize, usize) -> bool,
        enough: usize,
    ) -> DetectionReport {
        let mut report = DetectionReport::default();
        if img.width() < 8 || img.height() < 8 {
            return report;
        }
        // Buffers reused on this thread from frame to frame: fresh multi-megabyte buffers
        // cost page faults and zeroing every frame. (Borrowed already only if detection were
        // re-entered on this thread; then fresh ones.)
        SCRATCH.with(|cell| {
            let (mut borrowed, mut fresh) = (cell.try_borrow_mut().ok(), None);
            let scratch = match borrowed.as_deref_mut() {
                Some(s) => s,
                None => fresh.insert(Scratch::default()),
            };
            self.segment_and_read(img, factor, wanted, enough, scratch, &mut report);
        });
        report.detections.sort_by_key(|d| (d.dictionary, d.id));
        report
    }

    /// Steps 1-5 of [`Detector::detect_filtered`] with the thread's buffers.
    fn segment_and_read(
        &self,
        img: &GrayImage,
        factor: usize,
        wanted: &dyn Fn(usize, usize) -> bool,
        enough: usize,
        scratch: &mut Scratch,
        report: &mut DetectionReport,
    ) {
        let cfg = &self.config;
        // 1. The image to segment: full resolution or downscaled (corners are mapped back).
        let factor = factor.clamp(1, (img.width().min(img.height()) / 8).max(1));
        let small =
            (factor > 1).then(|| downscale_into(img, factor, std::mem::take(&mut scratch.small)));
        let seg_img = small.as_ref().unwrap_or(img);
        let scale = factor as f64;
        let (w, h) = (seg_img.width(), seg_img.height());
        let min_side = ((cfg.quad.min_side_px / scale) * 0.8).floor().max(3.0) as u32;
        let max_side =
            ((img.width().max(img.height()) as f64 * cfg.quad.max_side_rate / scale) * 1.2) as u32;
        let Scratch {
            sums,
            mask,
            segments,
            ..
        } = scratch;
        let polarities: &[bool] = if cfg.decode.detect_inverted {
            &[false, true]
        } else {
            &[false]
        };
        let windows: Vec<usize> = cfg
            .threshold
            .windows
            .iter()
            .map(|&window| ((window as f64 / scale).round() as usize).max(3) | 1)
            .collect();
        // 2. Threshold: one set of box sums for every window.
        sums.build(seg_img, windows.iter().max().map_or(1, |k| k / 2));
        for &window in &windows {
            for &bright in polarities {
                adaptive_threshold(seg_img, sums, window, cfg.threshold.offset, bright, mask);
                // 3. Components and their outer contours → quads.
                let comps = components(mask, w, h, min_side, max_side, segments);
                report.components += comps.len();
                for c in comps {
                    let max_len = 4 * (c.x1 - c.x0 + c.y1 - c.y0 + 2) as usize + 16;
                    let Some(contour) = trace_outer(mask, w, h, c.start, max_len) else {
                        continue;
                    };
                    let Some(q) = fit_quad(&contour, &cfg.quad, scale, w, h) else {
                        continue;
                    };
                    report.quads += 1;
                    let quad = q
                        .map(|p| Point2::new((p.x + 0.5) * scale - 0.5, (p.y + 0.5) * scale - 0.5));
                    if report
                        .detections
                        .iter()
                        .any(|d| contains(&d.corners, centroid(&quad)))
                    {
                        continue; // found in an earlier pass
                    }
                    // The other window's contour of a quad that did not read: reading it again
                    // gives the same answer (the suite's detections are identical with and
                    // without this check; a quarter of the rejected quads of clean 1080p
                    // frames are such repeats).
                    if report.rejected.iter().any(|r| same_quad(&r.corners, &quad)) {
                        continue;
                    }
                    // 4. Decode, 5. refine (and re-read on the refined corners).
                    self.decode_and_refine(img, &quad, wanted, report);
                }
            }
            if report.detections.len() >= enough {
                break;
            }
        }
        if let Some(small) = small {
            scratch.small = small.into_vec();
        }
    }

    fn decode_and_refine(
        &self,
        img: &GrayImage,
        quad: &[Point2<f64>; 4],
        wanted: &dyn Fn(usize, usize) -> bool,
        report: &mut DetectionReport,
    ) {
        let cfg = &self.config;
        let border = 1;
        // `base` is the quad that read: the contour's, or its sides snapped to the edges.
        let (decoded, base) = match decode(img, quad, &self.dictionaries, border, &cfg.decode) {
            Ok(d) => (d, *quad),
            // A blurred marker's contour shrinks, so its grid reads wrong near the far cells:
            // snap the sides to the edges and read again (uniform blobs fail on contrast and
            // are not retried).
            Err(DecodeFailure::NoMatch | DecodeFailure::NearMiss | DecodeFailure::Border) => {
                match self.snap_then_decode(img, quad) {
                    Some(found) => found,
                    None => {
                        report.rejected.push(Rejected {
                            corners: *quad,
                            reason: DecodeFailure::NoMatch,
                        });
                        return;
                    }
                }
            }
            Err(reason) => {
                report.rejected.push(Rejected {
                    corners: *quad,
                    reason,
                });
                return;
            }
        };
        if !wanted(decoded.dictionary, decoded.id) {
            return;
        }
        let quad = &base;
        let cells = self.dictionaries[decoded.dictionary].marker_size() + 2 * border;
        let mut corners = *quad;
        let mut refined = false;
        if cfg.refine.enabled
            && let Some(r) = refine_corners(img, quad, cells, &cfg.refine)
        {
            corners = r;
            refined = true;
        }
        // The refined corners must read the same marker; if not, the refinement wandered off.
        let decoded = if refined {
            match decode(
                img,
                &corners,
                &self.dictionaries[decoded.dictionary..=decoded.dictionary],
                border,
                &cfg.decode,
            ) {
                Ok(mut d2) if d2.id == decoded.id && d2.rotation == decoded.rotation => {
                    d2.dictionary = decoded.dictionary;
                    d2
                }
                // Another valid code a fraction of a cell away: a real marker's codes are
                // several bits apart, a striped print reads as one code after another.
                Ok(_) if !cfg.decode.accept_unverified => {
                    report.rejected.push(Rejected {
                        corners: order_corners(quad, decoded.rotation),
                        reason: DecodeFailure::Ambiguous,
                    });
                    return;
                }
                _ => {
                    corners = *quad;
                    refined = false;
                    decoded
                }
            }
        } else {
            decoded
        };
        let pattern = check_pattern(img, &corners, cells).unwrap_or_default();
        if cfg.refine.enabled && !refined && pattern.judged == 0 && !cfg.decode.accept_unverified {
            report.rejected.push(Rejected {
                corners: order_corners(&corners, decoded.rotation),
                reason: DecodeFailure::Unverified,
            });
            return;
        }
        if let Some(reason) = pattern.rejection(cfg.decode.require_quiet_zone) {
            report.rejected.push(Rejected {
                corners: order_corners(&corners, decoded.rotation),
                reason,
            });
            return;
        }
        report.detections.push(Detection {
            pattern,
            dictionary: decoded.dictionary,
            id: decoded.id,
            corners: order_corners(&corners, decoded.rotation),
            hamming: decoded.hamming,
            inverted: decoded.inverted,
            margin: decoded.margin,
            refined,
        });
    }
}

impl Detector {
    /// Re-reads a marker known to be near `expected` (its corners TL, TR, BR, BL, e.g.
    /// projected by a known camera pose): the corners are moved to the edges from there and
    /// must read marker `id` of dictionary `dictionary` in that orientation, with a pattern that
    /// does not contradict it. No segmentation, so it costs a fraction of a search; `None`
    /// when the marker is not there (moved more than a few pixels, occluded, out of view):
    /// then search with [`Detector::detect`].
    ///
    /// `precise` fits the edge model as detection does (when the config refines); otherwise
    /// each side snaps to the steepest rise of its mean profile, a few hundredths to a tenth
    /// of a pixel and a tenth of the cost: enough to check a known pose, not to measure with.
    pub fn reread(
        &self,
        img: &GrayImage,
        dictionary: usize,
        id: usize,
        expected: &[Point2<f64>; 4],
        precise: bool,
    ) -> Option<Detection> {
        let cfg = &self.config;
        let dict = self.dictionaries.get(dictionary)?;
        // The edge bands reach a few pixels beyond the corners; a marker cut by the image
        // border is not re-read (as the search rejects it).
        let margin = cfg.quad.min_border_distance_px.max(1.0) + 2.0;
        let (w, h) = (img.width() as f64, img.height() as f64);
        if !expected.iter().all(|p| {
            p.x >= margin && p.y >= margin && p.x <= w - 1.0 - margin && p.y <= h - 1.0 - margin
        }) {
            return None;
        }
        let cells = dict.marker_size() + 2;
        let (corners, refined) = if precise && cfg.refine.enabled {
            (refine_corners(img, expected, cells, &cfg.refine)?, true)
        } else {
            (snap_quad(img, expected, cells)?, false)
        };
        let d = decode(img, &corners, std::slice::from_ref(dict), 1, &cfg.decode).ok()?;
        if d.id != id || d.rotation != 0 {
            return None;
        }
        let pattern = check_pattern(img, &corners, cells).unwrap_or_default();
        // Unlike a search (see `DecodeFailure::Unverified`), reading the one expected code in
        // the expected orientation exactly where it should be is evidence enough without the
        // pattern check, which small markers do not allow.
        if pattern.rejection(cfg.decode.require_quiet_zone).is_some() {
            return None;
        }
        Some(Detection {
            pattern,
            dictionary,
            id,
            corners,
            hamming: d.hamming,
            inverted: d.inverted,
            margin: d.margin,
            refined,
        })
    }

    /// Snaps the quad's sides to their edges for each marker size in use and decodes again.
    fn snap_then_decode(
        &self,
        img: &GrayImage,
        quad: &[Point2<f64>; 4],
    ) -> Option<(crate::decode::Decoded, [Point2<f64>; 4])> {
        let mut sizes: Vec<usize> = self.dictionaries.iter().map(|d| d.marker_size()).collect();
        sizes.sort_unstable();
        sizes.dedup();
        for n in sizes {
            let Some(r) = snap_quad(img, quad, n + 2) else {
                continue;
            };
            // Snapped for an n-cell grid, so read as one (other sizes have their own snap).
            if let Ok(d) = decode_size(img, &r, &self.dictionaries, n, 1, &self.config.decode) {
                return Some((d, r));
            }
        }
        None
    }
}

/// Every corner of `a` within a pixel of a corner of `b`.
fn same_quad(a: &[Point2<f64>; 4], b: &[Point2<f64>; 4]) -> bool {
    a.iter().all(|p| b.iter().any(|q| (p - q).norm() < 1.0))
}

/// Point in a convex quad of either winding.
fn contains(q: &[Point2<f64>; 4], p: Point2<f64>) -> bool {
    let s: Vec<f64> = (0..4)
        .map(|i| {
            let (a, b) = (q[i], q[(i + 1) % 4]);
            (b - a).x * (p.y - a.y) - (b - a).y * (p.x - a.x)
        })
        .collect();
    s.iter().all(|&v| v >= 0.0) || s.iter().all(|&v| v <= 0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_markers::marker_image;

    /// A marker pasted axis-aligned on a white page at an integer offset, `k` px per cell.
    fn page_with_marker(
        dict: &Dictionary,
        id: usize,
        k: usize,
        x0: usize,
        y0: usize,
        rot: usize,
    ) -> (GrayImage, [Point2<f64>; 4]) {
        let n = dict.marker_size() + 2;
        let m = marker_image(dict, id, n * k, 1).unwrap();
        let (w, h) = (x0 * 2 + n * k, y0 * 2 + n * k);
        let mut img = GrayImage::filled(w, h, 255);
        let side = n * k;
        for y in 0..side {
            for x in 0..side {
                // Rotate the marker image by `rot` quarter turns clockwise on screen.
                let (sx, sy) = match rot % 4 {
                    0 => (x, y),
                    1 => (y, side - 1 - x),
                    2 => (side - 1 - x, side - 1 - y),
                    _ => (side - 1 - y, x),
                };
                img.set_pixel(x0 + x, y0 + y, [m.get(sx, sy)]);
            }
        }
        // Marker corners TL, TR, BR, BL (pixel edges: centres at integers, edges at ±0.5).
        let (a, b) = (x0 as f64 - 0.5, (x0 + side) as f64 - 0.5);
        let (c, d) = (y0 as f64 - 0.5, (y0 + side) as f64 - 0.5);
        let screen = [
            Point2::new(a, c),
            Point2::new(b, c),
            Point2::new(b, d),
            Point2::new(a, d),
        ];
        // Rotating the content clockwise by `rot` moves the marker's TL to screen corner `rot`.
        let corners = std::array::from_fn(|i| screen[(i + rot) % 4]);
        (img, corners)
    }

    #[test]
    fn finds_id_and_corner_order_at_every_rotation() {
        let dict = Dictionary::predefined("DICT_6X6_250").unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict.clone()]).unwrap();
        for rot in 0..4 {
            let (img, truth) = page_with_marker(&dict, 23, 8, 30, 30, rot);
            let d = det.detect(&img);
            assert_eq!(d.len(), 1, "rotation {rot}");
            assert_eq!(d[0].id, 23);
            for (i, (got, want)) in d[0].corners.iter().zip(&truth).enumerate() {
                let e = (got - want).norm();
                assert!(
                    e < 0.05,
                    "rotation {rot} corner {i}: {got:?} vs {want:?} ({e:.3} px)"
                );
            }
        }
    }

    #[test]
    fn blank_and_tiny_images_give_nothing() {
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict]).unwrap();
        for (w, h, v) in [
            (0, 0, 0),
            (1, 1, 0),
            (64, 64, 0),
            (64, 64, 255),
            (5, 300, 128),
        ] {
            assert!(det.detect(&GrayImage::filled(w, h, v)).is_empty());
        }
        assert!(matches!(
            Detector::new(DetectConfig::default(), vec![]),
            Err(DetectError::NoDictionary)
        ));
    }

    /// The thread's buffers carry nothing from one frame to the next: a large frame, then
    /// smaller ones, read as they do on a fresh thread.
    #[test]
    fn buffers_reused_across_frame_sizes_change_nothing() {
        let dict = Dictionary::predefined("DICT_4X4_50").unwrap();
        let det = Detector::new(DetectConfig::default(), vec![dict.clone()]).unwrap();
        let (big, _) = page_with_marker(&dict, 3, 40, 700, 400, 1);
        let (small, _) = page_with_marker(&dict, 9, 12, 60, 30, 2);
        let (tiny, _) = page_with_marker(&dict, 21, 6, 12, 12, 0);
        let fresh = |img: &GrayImage| {
            let (det, img) = (det.clone(), img.clone());
            std::thread::spawn(move || det.detect(&img)).join().unwrap()
        };
        let frames = [&big, &small, &tiny];
        let want = frames.map(fresh);
        for k in [0, 1, 2, 1, 0, 2] {
            let got = det.detect(frames[k]);
            assert_eq!(got, want[k], "frame {k}");
            assert_eq!(got.len(), 1, "frame {k}");
        }
    }

    #[test]
    fn several_dictionaries_in_one_pass() {
        let a = Dictionary::predefined("DICT_4X4_50").unwrap();
        let b = Dictionary::predefined("DICT_7X7_50").unwrap();
        let (img, _) = page_with_marker(&b, 7, 6, 20, 20, 0);
        let det = Detector::new(DetectConfig::default(), vec![a, b]).unwrap();
        let d = det.detect(&img);
        assert_eq!(d.len(), 1);
        assert_eq!((d[0].dictionary, d[0].id), (1, 7));
    }
}
