//! A camera from the arena markers of a video, for `tagtrail track` without a camera file: the
//! same library path as `tagtrail calibrate arena` (layout correspondences of the detected
//! markers, sharp/diverse/covering frame selection, calibration with outlier rounds).
//! It needs frames that see the arena from several directions: a tripod that never moves
//! gives parallel views, which the calibration refuses as degenerate.

use rayon::prelude::*;
use tagtrail_calib::{
    CalibConfig, Calibration, MarkerObservation, SelectConfig, View, calibrate,
    layout_correspondences, select_views, sharpness,
};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_markers::{Dictionary, Layout};
use tagtrail_video::FrameSource;

use crate::LocalizeError;

/// A calibration and how it was made.
#[derive(Debug, Clone)]
pub struct ArenaCalibration {
    /// The result (camera, RMS, per-view residuals, warnings).
    pub calibration: Calibration,
    /// Frames examined.
    pub frames_examined: usize,
    /// Of those, frames showing arena markers.
    pub frames_with_arena: usize,
    /// Frames the calibration was given.
    pub frames_chosen: usize,
    /// Set when the source ended with an error; the frames before it were used.
    pub decode_failure: Option<String>,
}

/// Calibrates from at most `max_examined` evenly spaced frames of `source` (all frames when the
/// count is unknown and fewer), choosing up to `select.max_frames` of them.
pub fn calibrate_from_frames<S: FrameSource + ?Sized>(
    source: &mut S,
    layout: &Layout,
    detect: &DetectConfig,
    select: &SelectConfig,
    config: &CalibConfig,
    max_examined: usize,
) -> Result<ArenaCalibration, LocalizeError> {
    let dict = Dictionary::predefined(&layout.dictionary)?;
    let detector = Detector::new(detect.clone(), vec![dict])?;
    let step = source
        .frame_count()
        .map_or(1, |n| (n as usize).div_ceil(max_examined.max(1)).max(1));
    let mut frames = vec![];
    let mut decode_failure = None;
    let mut views: Vec<View> = vec![];
    let mut sharp: Vec<f64> = vec![];
    let mut examined = 0usize;
    let mut run =
        |frames: Vec<tagtrail_video::Frame>, views: &mut Vec<View>, sharp: &mut Vec<f64>| {
            examined += frames.len();
            let found: Vec<Option<(View, f64)>> = frames
                .par_iter()
                .map(|f| {
                    let obs: Vec<MarkerObservation> = detector
                        .detect(&f.image)
                        .iter()
                        .map(|d| MarkerObservation {
                            id: d.id,
                            corners: d.corners,
                        })
                        .collect();
                    let points = layout_correspondences(layout, &obs);
                    if points.is_empty() {
                        return None;
                    }
                    let qs: Vec<_> = points.iter().map(|c| c.image).collect();
                    Some((
                        View {
                            name: format!("frame {}", f.index),
                            width: f.image.width() as u32,
                            height: f.image.height() as u32,
                            points,
                        },
                        sharpness(&f.image, &qs),
                    ))
                })
                .collect();
            for (v, s) in found.into_iter().flatten() {
                views.push(v);
                sharp.push(s);
            }
        };
    // Detect in bounded batches so memory stays flat.
    for item in &mut *source {
        match item {
            Ok(f) if (f.index as usize).is_multiple_of(step) => frames.push(f),
            Ok(_) => {}
            Err(e) => {
                decode_failure = Some(e.to_string());
                break;
            }
        }
        if frames.len() >= 16 {
            run(std::mem::take(&mut frames), &mut views, &mut sharp);
        }
    }
    run(std::mem::take(&mut frames), &mut views, &mut sharp);
    let with_arena = views.len();
    let chosen = select_views(&views, &sharp, select);
    let used: Vec<View> = chosen.iter().map(|&i| views[i].clone()).collect();
    let frames_chosen = used.len();
    let calibration = calibrate(used, config)?;
    Ok(ArenaCalibration {
        calibration,
        frames_examined: examined,
        frames_with_arena: with_arena,
        frames_chosen,
        decode_failure,
    })
}
