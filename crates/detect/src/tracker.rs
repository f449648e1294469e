//! Video mode: search near the last frame's markers first, the whole frame when needed.
//!
//! Each marker seen in the previous frame gets a window around it (its box grown by
//! [`TrackerConfig::margin`] of its size, aligned to the segmentation grid so that a window
//! is segmented exactly as the whole frame would be). The frame is searched whole when
//! - there is nothing to track,
//! - a tracked marker is not found in its window (it moved fast, left, or was occluded),
//! - [`TrackerConfig::full_every`] frames have passed (new markers come in then).
//!
//! So no marker seen in one frame is lost in the next while the full search would find it,
//! and a marker that enters the view is found within `full_every` frames.

use nalgebra::{Point2, Vector2};
use tagtrail_image::GrayImage;

use crate::detector::{Detection, Detector};

/// Tracking settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerConfig {
    /// Search the whole frame at least every this many frames (1 = always). Default 10.
    pub full_every: usize,
    /// Window margin around a tracked marker, as a fraction of its larger box side. Default 0.6.
    pub margin: f64,
    /// Smallest window margin, pixels (covers the threshold window and fast motion). Default 48.
    pub min_margin_px: f64,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            full_every: 10,
            margin: 0.6,
            min_margin_px: 48.0,
        }
    }
}

/// What one tracked frame found and how.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackedFrame {
    /// The markers, sorted by (dictionary, id) as [`Detector::detect`] sorts them.
    pub detections: Vec<Detection>,
    /// The whole frame was searched.
    pub full_search: bool,
    /// Pixels searched in windows (0 when only the full search ran).
    pub window_pixels: usize,
}

/// A detector that remembers the last frame.
#[derive(Debug, Clone)]
pub struct Tracker {
    detector: Detector,
    config: TrackerConfig,
    previous: Vec<Detection>,
    since_full: usize,
}

impl Tracker {
    /// A tracker over `detector`.
    pub fn new(detector: Detector, config: TrackerConfig) -> Self {
        Tracker {
            detector,
            config,
            previous: vec![],
            since_full: 0,
        }
    }

    /// The detector.
    pub fn detector(&self) -> &Detector {
        &self.detector
    }

    /// Forgets the previous frame (e.g. after a cut in the video).
    pub fn reset(&mut self) {
        self.previous.clear();
    }

    /// Detects the markers of the next frame.
    pub fn detect(&mut self, img: &GrayImage) -> TrackedFrame {
        let due = self.since_full + 1 >= self.config.full_every.max(1);
        let windowed = if self.previous.is_empty() || due {
            None
        } else {
            self.search_windows(img)
        };
        let frame = match windowed {
            Some((detections, window_pixels)) => {
                self.since_full += 1;
                TrackedFrame {
                    detections,
                    full_search: false,
                    window_pixels,
                }
            }
            None => {
                self.since_full = 0;
                TrackedFrame {
                    detections: self.detector.detect(img),
                    full_search: true,
                    window_pixels: 0,
                }
            }
        };
        self.previous = frame.detections.clone();
        frame
    }

    /// Every previous marker found again in its window, or `None` (search the whole frame).
    fn search_windows(&self, img: &GrayImage) -> Option<(Vec<Detection>, usize)> {
        let (w, h) = (img.width(), img.height());
        let factor = self.detector.config().downscale_for(w, h);
        let mut windows: Vec<[usize; 4]> = self
            .previous
            .iter()
            .map(|d| self.window(&d.corners, w, h, factor))
            .collect();
        merge_overlapping(&mut windows);
        let mut found: Vec<Detection> = vec![];
        let mut pixels = 0;
        for &[x0, y0, x1, y1] in &windows {
            let crop = crop(img, x0, y0, x1, y1);
            pixels += crop.width() * crop.height();
            let shift = Vector2::new(x0 as f64, y0 as f64);
            for mut d in self.detector.detect_at_scale(&crop, factor).detections {
                d.corners = d.corners.map(|c| c + shift);
                // A marker cut by two windows' overlap can be found twice.
                if !found
                    .iter()
                    .any(|f| f.dictionary == d.dictionary && f.id == d.id && same_place(f, &d))
                {
                    found.push(d);
                }
            }
        }
        let all_back = self.previous.iter().all(|p| {
            found
                .iter()
                .any(|f| f.dictionary == p.dictionary && f.id == p.id)
        });
        if !all_back {
            return None;
        }
        found.sort_by_key(|d| (d.dictionary, d.id));
        Some((found, pixels))
    }

    /// The window around a marker, aligned to the segmentation grid.
    fn window(&self, c: &[Point2<f64>; 4], w: usize, h: usize, factor: usize) -> [usize; 4] {
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in c {
            x0 = x0.min(p.x);
            y0 = y0.min(p.y);
            x1 = x1.max(p.x);
            y1 = y1.max(p.y);
        }
        let m = ((x1 - x0).max(y1 - y0) * self.config.margin).max(self.config.min_margin_px);
        let align_down = |v: f64| ((v.max(0.0) as usize) / factor) * factor;
        let align_up = |v: f64, n: usize| (((v.max(0.0) as usize) / factor + 1) * factor).min(n);
        [
            align_down(x0 - m),
            align_down(y0 - m),
            align_up(x1 + m, w),
            align_up(y1 + m, h),
        ]
    }
}

/// Windows that overlap are replaced by their union (until none overlap).
fn merge_overlapping(ws: &mut Vec<[usize; 4]>) {
    let overlaps =
        |a: &[usize; 4], b: &[usize; 4]| a[0] < b[2] && b[0] < a[2] && a[1] < b[3] && b[1] < a[3];
    let mut i = 0;
    while i < ws.len() {
        let mut merged = false;
        for j in i + 1..ws.len() {
            if overlaps(&ws[i], &ws[j]) {
                let b = ws.swap_remove(j);
                let a = &mut ws[i];
                *a = [
                    a[0].min(b[0]),
                    a[1].min(b[1]),
                    a[2].max(b[2]),
                    a[3].max(b[3]),
                ];
                merged = true;
                break;
            }
        }
        if !merged {
            i += 1;
        }
    }
}

fn same_place(a: &Detection, b: &Detection) -> bool {
    a.corners
        .iter()
        .zip(&b.corners)
        .all(|(p, q)| (p - q).norm() < 1.0)
}

fn crop(img: &GrayImage, x0: usize, y0: usize, x1: usize, y1: usize) -> GrayImage {
    let (w, src) = (img.width(), img.as_bytes());
    let mut data = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        data.extend_from_slice(&src[y * w + x0..y * w + x1]);
    }
    GrayImage::from_vec(x1 - x0, y1 - y0, data).expect("the crop's size matches its data")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DetectConfig;
    use tagtrail_markers::Dictionary;
    use tagtrail_render::{Assets, Sequence, SequenceSpec};

    /// A tripod filming the arena while the robot drives: the tracker finds what the full search finds
    /// in every frame, with the same corners, while searching windows most of the time.
    #[test]
    fn tracking_finds_what_the_full_search_finds() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../render/examples/arena_tripod.toml"
        ))
        .unwrap();
        let mut spec = SequenceSpec::from_toml_str(&text).unwrap();
        spec.frames = Some(24);
        spec.scene.camera = spec.scene.camera.scaled(0.5);
        let seq = Sequence::new(spec, &Assets::new()).unwrap();
        let dicts = ["DICT_5X5_250", "DICT_7X7_50"].map(|n| Dictionary::predefined(n).unwrap());
        let det = Detector::new(DetectConfig::default(), dicts.to_vec()).unwrap();
        let mut tracker = Tracker::new(det.clone(), TrackerConfig::default());
        let (mut windowed, mut markers, mut late) = (0, 0, 0);
        let mut previous: Vec<(usize, usize)> = vec![];
        let mut worst = [0.0f64; 2];
        for frame in seq {
            let frame = frame.unwrap();
            let img = frame.image;
            let full = det.detect(&img);
            let t = tracker.detect(&img);
            windowed += usize::from(!t.full_search);
            markers += full.len();
            // Everything found is found by the full search too, as accurately against the
            // truth (the refinement may converge a little apart from another starting quad).
            let names = det.dictionaries();
            let error = |d: &Detection| -> f64 {
                let m = frame
                    .truth
                    .markers
                    .iter()
                    .find(|m| m.id == d.id && m.dictionary == names[d.dictionary].name())
                    .expect("a detection is a real marker");
                d.corners
                    .iter()
                    .zip(&m.corners)
                    .map(|(p, q)| {
                        let q = q.expect("corner in view");
                        (p.x - q[0]).hypot(p.y - q[1])
                    })
                    .fold(0.0, f64::max)
            };
            for a in &t.detections {
                let b = full
                    .iter()
                    .find(|b| (b.dictionary, b.id) == (a.dictionary, a.id))
                    .expect("the full search finds it too");
                worst = [worst[0].max(error(a)), worst[1].max(error(b))];
            }
            // Nothing seen in the last frame is lost; only newcomers may wait for a full search.
            for b in &full {
                let key = (b.dictionary, b.id);
                if !t.detections.iter().any(|a| (a.dictionary, a.id) == key) {
                    assert!(!previous.contains(&key), "tracked marker {key:?} lost");
                    late += 1;
                }
            }
            previous = t.detections.iter().map(|d| (d.dictionary, d.id)).collect();
        }
        eprintln!(
            "{markers} markers, {windowed} of 24 frames by windows, {late} newcomers found late; worst corner error tracked {:.3} px, full search {:.3} px",
            worst[0], worst[1]
        );
        assert!(worst[0] <= worst[1].max(0.3) + 0.05, "{worst:?}");
        assert!(markers > 24 * 8, "{markers} markers seen");
        assert!(
            windowed >= 12,
            "windows searched in {windowed} of 24 frames"
        );
    }

    #[test]
    fn overlapping_windows_merge() {
        let mut w = vec![[0, 0, 10, 10], [5, 5, 20, 20], [30, 30, 40, 40]];
        merge_overlapping(&mut w);
        w.sort();
        assert_eq!(w, vec![[0, 0, 20, 20], [30, 30, 40, 40]]);
    }
}
