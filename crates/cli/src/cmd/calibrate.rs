//! `tagtrail calibrate`: a camera from photos or videos of a chessboard, a ChArUco board, a
//! marker board or the arena itself. Writes an OpenCV camera file (YAML, or XML for a `.xml`
//! name) and, with `--json`, a report (K, distortion, RMS, per-view errors, parameter σ,
//! frames used and rejected, coverage map). See `docs/calibration.md`.
//!
//! Images without a board are reported on stderr and skipped (a calibration set usually has
//! some); an unreadable file, mixed resolutions, too few or degenerate views are errors that
//! name the file. Exit codes: 0 calibrated, 2 error.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use serde_json::{Value, json};
use tagtrail_calib::{
    CalibConfig, Calibration, CharucoConfig, ChessboardConfig, Correspondence, LensModel,
    MarkerObservation, ModelFlags, SelectConfig, View, calibrate, find_chessboard,
    interpolate_corners, layout_correspondences, select_views, sharpness,
};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_geometry::CameraModel;
use tagtrail_image::GrayImage;
use tagtrail_io::camera::{CameraExtras, write_camera};
use tagtrail_markers::{Dictionary, Layout};

/// Arguments of `tagtrail calibrate`.
#[derive(clap::Args)]
pub struct Args {
    #[command(subcommand)]
    target: Target,
}

#[derive(clap::Subcommand)]
enum Target {
    /// A chessboard. --cols/--rows count INNER corners, as OpenCV does (a 10x7-square board
    /// is --cols 9 --rows 6).
    Chessboard(ChessArgs),
    /// A ChArUco board (the `[charuco]` table of a layout): its chessboard corners,
    /// interpolated from the detected markers and refined.
    Charuco(LayoutArgs),
    /// A marker board (GridBoard or any layout): the corners of its markers.
    Board(LayoutArgs),
    /// The arena floor (`builtin`, `eyantra2012` or a layout file): its markers' corners.
    Arena(LayoutArgs),
}

#[derive(clap::Args)]
struct ChessArgs {
    /// Inner corners per row.
    #[arg(long)]
    cols: usize,
    /// Rows of inner corners.
    #[arg(long)]
    rows: usize,
    /// Square side, metres.
    #[arg(long)]
    square: f64,
    /// Refine corners exactly as OpenCV's sample does: fixed window (--subpix-window, default
    /// 11) instead of one capped at 45% of the corner spacing, and no pre-smoothing.
    /// Reproduces OpenCV's corners.
    #[arg(long)]
    opencv_window: bool,
    /// Gaussian pre-smoothing before the sub-pixel refinement, pixels (0 = none).
    #[arg(long, default_value_t = 1.5)]
    presmooth: f64,
    /// Half window of the sub-pixel refinement, pixels.
    #[arg(long, default_value_t = 11)]
    subpix_window: usize,
    /// One pass only: do not fit the corners again to the edges as the first camera's lens
    /// bends them (the second pass removes a radial corner bias; see docs/calibration.md).
    #[arg(long)]
    no_refit: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct LayoutArgs {
    /// Layout file (TOML) or built-in name.
    #[arg(long, value_name = "LAYOUT")]
    layout: String,
    /// A custom dictionary (OpenCV YAML) when the layout's is not predefined.
    #[arg(long, value_name = "FILE")]
    dict_file: Option<PathBuf>,
    /// Detector preset: standard, fast, accurate.
    #[arg(long, default_value = "standard")]
    preset: String,
    /// ChArUco: adjacent markers needed per corner (1 or 2).
    #[arg(long, default_value_t = 2)]
    min_markers: usize,
    /// ChArUco: refine corners as OpenCV's CharucoDetector does (half window min(10, d - 2) px
    /// for the distance d to the nearest marker corner, no pre-smoothing). Reproduces
    /// OpenCV's corners.
    #[arg(long)]
    opencv_window: bool,
    #[command(flatten)]
    common: Common,
}

#[derive(clap::Args)]
struct Common {
    /// Images (PNG/JPEG), image folders or videos (MP4).
    #[arg(required = true, value_name = "IMAGES_OR_VIDEO")]
    inputs: Vec<PathBuf>,
    /// The camera file to write (OpenCV YAML; XML when the name ends in .xml).
    #[arg(short, long, value_name = "CAMERA.yml|xml")]
    output: PathBuf,
    /// Also write a JSON report here (`-` for stdout).
    #[arg(long, value_name = "REPORT.json")]
    json: Option<PathBuf>,
    /// CALIB_FIX_ASPECT_RATIO (fx/fy = --aspect-ratio).
    #[arg(long)]
    fix_aspect_ratio: bool,
    /// The ratio fx/fy kept by --fix-aspect-ratio.
    #[arg(long, default_value_t = 1.0)]
    aspect_ratio: f64,
    /// CALIB_FIX_PRINCIPAL_POINT (at the image centre).
    #[arg(long)]
    fix_principal_point: bool,
    /// CALIB_ZERO_TANGENT_DIST (p1 = p2 = 0).
    #[arg(long)]
    zero_tangential: bool,
    /// CALIB_FIX_K3 (k3 = 0).
    #[arg(long)]
    fix_k3: bool,
    /// CALIB_RATIONAL_MODEL (k4, k5, k6).
    #[arg(long, conflicts_with = "fisheye")]
    rational: bool,
    /// Kannala-Brandt fisheye model (k1..k4).
    #[arg(long)]
    fisheye: bool,
    /// Keep every corner and view (no outlier rejection), as OpenCV does.
    #[arg(long)]
    no_reject: bool,
    /// Fewest views accepted.
    #[arg(long, default_value_t = 3)]
    min_views: usize,
    /// Most frames chosen from videos (sharp, diverse, covering).
    #[arg(long, default_value_t = 40)]
    max_frames: usize,
    /// Look at every Nth video frame (0 = so that at most 300 frames are examined).
    #[arg(long, default_value_t = 0)]
    frame_step: usize,
}

/// One picture to look at.
struct Picture {
    name: String,
    image: GrayImage,
    from_video: bool,
}

/// Runs the command; returns the exit code.
pub fn run(args: Args) -> Result<i32> {
    match args.target {
        Target::Chessboard(a) => {
            if a.cols < 2 || a.rows < 2 {
                bail!("--cols and --rows count inner corners and must be at least 2");
            }
            if !(a.presmooth.is_finite() && a.presmooth >= 0.0) {
                bail!("--presmooth must be >= 0 pixels, got {}", a.presmooth);
            }
            if !(a.square.is_finite() && a.square > 0.0) {
                bail!(
                    "--square must be a positive length in metres, got {}",
                    a.square
                );
            }
            let config = ChessboardConfig {
                max_window_fraction: if a.opencv_window { None } else { Some(0.45) },
                subpix: tagtrail_calib::SubpixConfig {
                    half_window: a.subpix_window,
                    presmooth_sigma: if a.opencv_window { 0.0 } else { a.presmooth },
                    method: if a.opencv_window {
                        tagtrail_calib::SubpixMethod::Gradient
                    } else {
                        tagtrail_calib::SubpixMethod::XJunction
                    },
                    ..Default::default()
                },
                ..Default::default()
            };
            let observe = |p: &Picture, lens: Option<&CameraModel>| {
                let board = find_chessboard(&p.image, a.cols, a.rows, &config)?;
                let board = match lens {
                    Some(l) => board.map(|b| b.refit_through(&p.image, &config, l)),
                    None => board,
                };
                Ok(board.map(|b| b.correspondences(a.square)))
            };
            let target = format!(
                "chessboard {}x{} inner corners, {} m",
                a.cols, a.rows, a.square
            );
            // The OpenCV-window mode reproduces OpenCV's corners, so it keeps one pass.
            finish(
                &a.common,
                &target,
                observe,
                !(a.opencv_window || a.no_refit),
            )
        }
        Target::Charuco(a) => layout_target(a, Kind::Charuco),
        Target::Board(a) => layout_target(a, Kind::Markers("board")),
        Target::Arena(a) => layout_target(a, Kind::Markers("arena")),
    }
}

enum Kind {
    Charuco,
    Markers(&'static str),
}

fn layout_target(a: LayoutArgs, kind: Kind) -> Result<i32> {
    let layout: Layout = tagtrail_io::layout::load_layout(&a.layout)
        .with_context(|| format!("loading layout `{}`", a.layout))?;
    let dict = match &a.dict_file {
        Some(f) => tagtrail_io::dictionary::read_dictionary(f)?,
        None => Dictionary::predefined(&layout.dictionary).with_context(|| {
            format!(
                "layout `{}` uses dictionary `{}`; give it with --dict-file",
                a.layout, layout.dictionary
            )
        })?,
    };
    let detector = Detector::new(DetectConfig::preset(&a.preset)?, vec![dict])?;
    let detect = |img: &GrayImage| -> Vec<MarkerObservation> {
        detector
            .detect(img)
            .iter()
            .map(|d| MarkerObservation {
                id: d.id,
                corners: d.corners,
            })
            .collect()
    };
    match kind {
        Kind::Charuco => {
            let Some(spec) = layout.charuco.clone() else {
                bail!("layout `{}` has no [charuco] table", a.layout);
            };
            if !(1..=2).contains(&a.min_markers) {
                bail!("--min-markers must be 1 or 2, got {}", a.min_markers);
            }
            let cfg = CharucoConfig {
                min_markers: a.min_markers,
                ..if a.opencv_window {
                    CharucoConfig::opencv()
                } else {
                    CharucoConfig::default()
                }
            };
            let observe = |p: &Picture, _: Option<&CameraModel>| {
                let c = interpolate_corners(&p.image, &spec, &detect(&p.image), &cfg);
                Ok((!c.is_empty()).then_some(c))
            };
            let target = format!(
                "ChArUco {}x{} squares of {} m (layout `{}`)",
                spec.squares_x, spec.squares_y, spec.square, a.layout
            );
            finish(&a.common, &target, observe, false)
        }
        Kind::Markers(what) => {
            if layout.placed_markers().is_empty() {
                bail!("layout `{}` places no markers", a.layout);
            }
            // Marker corners come from the detector, whose edge fits need no lens.
            let observe = |p: &Picture, _: Option<&CameraModel>| {
                let c = layout_correspondences(&layout, &detect(&p.image));
                Ok((!c.is_empty()).then_some(c))
            };
            finish(&a.common, &format!("{what} `{}`", a.layout), observe, false)
        }
    }
}

fn is_image(p: &Path) -> bool {
    p.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        ["png", "jpg", "jpeg"]
            .iter()
            .any(|x| e.eq_ignore_ascii_case(x))
    })
}

/// Every picture of the inputs; video frames are thinned to `frame_step`.
fn pictures(common: &Common, mut each: impl FnMut(Picture) -> Result<()>) -> Result<()> {
    for input in &common.inputs {
        if is_image(input) {
            let image = tagtrail_io::image::load_gray(input)
                .with_context(|| format!("reading {}", input.display()))?;
            each(Picture {
                name: input.display().to_string(),
                image,
                from_video: false,
            })?;
            continue;
        }
        let source = tagtrail_video::open_source(input, 30.0)
            .with_context(|| format!("opening {}", input.display()))?;
        let step = match common.frame_step {
            0 => source
                .frame_count()
                .map_or(1, |n| (n as usize).div_ceil(300).max(1)),
            s => s,
        };
        let video = !input.is_dir();
        for frame in source {
            let frame = frame.with_context(|| format!("decoding {}", input.display()))?;
            if !(frame.index as usize).is_multiple_of(step) {
                continue;
            }
            each(Picture {
                name: format!("{}#{}", input.display(), frame.index),
                image: frame.image,
                from_video: video,
            })?;
        }
    }
    Ok(())
}

fn flags(c: &Common) -> ModelFlags {
    ModelFlags {
        lens: if c.fisheye {
            LensModel::Fisheye
        } else if c.rational {
            LensModel::Rational
        } else {
            LensModel::BrownConrady
        },
        fix_aspect_ratio: c.fix_aspect_ratio,
        aspect_ratio: c.aspect_ratio,
        fix_principal_point: c.fix_principal_point,
        zero_tangential: c.zero_tangential,
        fix_k3: c.fix_k3,
    }
}

/// Observes every picture, chooses video frames, calibrates, prints and writes. With `refit`,
/// the chosen pictures are observed a second time through the first camera (`observe` given
/// the lens: corners fitted to the lens-bent edges, `tagtrail_calib::bend`) and calibrated
/// again; pictures are read again rather than kept, so memory stays that of one picture.
fn finish(
    common: &Common,
    target: &str,
    observe: impl Fn(&Picture, Option<&CameraModel>) -> Result<Option<Vec<Correspondence>>>,
    refit: bool,
) -> Result<i32> {
    let mut views: Vec<View> = vec![];
    let mut sharp: Vec<f64> = vec![];
    let mut from_video: Vec<bool> = vec![];
    let mut without: Vec<String> = vec![];
    let mut detect_ms: Vec<(String, f64)> = vec![];
    pictures(common, |p| {
        let t = std::time::Instant::now();
        let found =
            observe(&p, None).with_context(|| format!("looking for the target in {}", p.name))?;
        detect_ms.push((p.name.clone(), t.elapsed().as_secs_f64() * 1e3));
        match found {
            Some(points) => {
                let qs: Vec<_> = points.iter().map(|c| c.image).collect();
                sharp.push(sharpness(&p.image, &qs));
                from_video.push(p.from_video);
                views.push(View {
                    name: p.name,
                    width: p.image.width() as u32,
                    height: p.image.height() as u32,
                    points,
                });
            }
            None => without.push(p.name),
        }
        Ok(())
    })?;
    for name in &without {
        if !name.contains('#') {
            eprintln!("tagtrail: warning: no {target} found in {name}");
        }
    }
    let video_frames_without = without.iter().filter(|n| n.contains('#')).count();
    if video_frames_without > 0 {
        eprintln!("tagtrail: {video_frames_without} video frames show no {target}");
    }
    // Frames from videos are chosen automatically; photos are all used.
    let (mut chosen, video): (Vec<usize>, Vec<usize>) =
        (0..views.len()).partition(|&i| !from_video[i]);
    let video_candidates = video.len();
    if !video.is_empty() {
        let vs: Vec<View> = video.iter().map(|&i| views[i].clone()).collect();
        let sh: Vec<f64> = video.iter().map(|&i| sharp[i]).collect();
        let sel = select_views(
            &vs,
            &sh,
            &SelectConfig {
                max_frames: common.max_frames,
                ..Default::default()
            },
        );
        chosen.extend(sel.into_iter().map(|k| video[k]));
    }
    let mut used: Vec<View> = chosen.iter().map(|&i| views[i].clone()).collect();
    let mut config = CalibConfig {
        flags: flags(common),
        min_views: common.min_views,
        ..Default::default()
    };
    config.reject.enabled = !common.no_reject;
    let mut cal = calibrate(used.clone(), &config).context("calibrating")?;
    let mut first_pass = None;
    if refit {
        let first = cal.camera;
        pictures(common, |p| {
            if let Some(v) = used.iter_mut().find(|v| v.name == p.name)
                && let Some(points) = observe(&p, Some(&first))
                    .with_context(|| format!("refitting the corners of {}", p.name))?
            {
                v.points = points;
            }
            Ok(())
        })?;
        // The first calibration stands if the refitted corners do not calibrate (they are
        // the same boards, so this would be a solver failure, not a lost board).
        match calibrate(used, &config) {
            Ok(second) => {
                eprintln!(
                    "tagtrail: corners refitted through the first camera's lens: fx {:.3} -> {:.3}, RMS {:.4} px",
                    first.fx, second.camera.fx, second.rms
                );
                cal = second;
                first_pass = Some(first);
            }
            Err(e) => eprintln!(
                "tagtrail: warning: the refitted corners did not calibrate ({e}); keeping the first pass"
            ),
        }
    }
    print_summary(&cal, target);
    let extras = CameraExtras {
        rms: Some(cal.rms),
        fields: vec![
            ("nframes".into(), cal.used_views().count().to_string()),
            ("calibration_target".into(), target.to_string()),
            (
                "calibration_tool".into(),
                format!("tagtrail {}", env!("CARGO_PKG_VERSION")),
            ),
        ],
    };
    write_camera(&common.output, &cal.camera, &extras)?;
    eprintln!("tagtrail: wrote {}", common.output.display());
    if let Some(path) = &common.json {
        let mut report = report_json(&cal, target, &without, video_candidates, &detect_ms);
        // The second pass's starting camera, so a user can see what the refit changed.
        report["first_pass"] = match &first_pass {
            Some(k) => json!({
                "camera_matrix": [[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]],
                "distortion_coefficients": k.distortion.coefficients(),
            }),
            None => Value::Null,
        };
        let text = serde_json::to_string_pretty(&report)?;
        if path.as_os_str() == "-" {
            println!("{text}");
        } else {
            std::fs::write(path, text + "\n")
                .with_context(|| format!("writing {}", path.display()))?;
        }
    }
    Ok(0)
}

fn print_summary(cal: &Calibration, target: &str) {
    let k = &cal.camera;
    eprintln!(
        "calibrated from {} of {} views ({target}): RMS {:.4} px, worst {:.3} px ({} point {})",
        cal.used_views().count(),
        cal.views.len(),
        cal.rms,
        cal.worst.2,
        cal.views[cal.worst.0].view.name,
        cal.worst.1
    );
    eprintln!("  {:<4} {:>16} {:>12}", "", "value", "σ");
    for s in &cal.sigmas {
        let sigma = if s.fixed {
            "fixed".to_string()
        } else {
            format!("{:.6}", s.sigma)
        };
        eprintln!("  {:<4} {:>16.6} {:>12}", s.name, s.value, sigma);
    }
    eprintln!("  image {}x{}", k.width, k.height);
    for v in &cal.views {
        match &v.rejected {
            None => eprintln!("  {:>8.4} px  {}", v.rms, v.view.name),
            Some(why) => eprintln!("  rejected     {}: {why}", v.view.name),
        }
    }
    eprintln!(
        "  coverage ({:.0}% of {}x{} cells):",
        cal.coverage.fraction * 100.0,
        cal.coverage.cols,
        cal.coverage.rows
    );
    eprintln!("  +{}+", "-".repeat(cal.coverage.cols));
    for row in &cal.coverage.map {
        eprintln!("  |{row}|");
    }
    eprintln!("  +{}+", "-".repeat(cal.coverage.cols));
    for w in &cal.warnings {
        eprintln!("tagtrail: warning: {w}");
    }
}

fn report_json(
    cal: &Calibration,
    target: &str,
    without: &[String],
    video_candidates: usize,
    detect_ms: &[(String, f64)],
) -> Value {
    let k = &cal.camera;
    let views: Vec<Value> = cal
        .views
        .iter()
        .map(|v| {
            json!({
                "name": v.view.name,
                "used": v.rejected.is_none(),
                "rejected": v.rejected,
                "points": v.view.points.len(),
                "points_used": v.active.iter().filter(|a| **a).count(),
                "rms": v.rms,
                "rvec": tagtrail_geometry::pose::rvec(&v.t_camera_target).as_slice(),
                "tvec": v.t_camera_target.translation.vector.as_slice(),
                "detect_ms": detect_ms.iter().find(|(n, _)| *n == v.view.name).map(|(_, ms)| *ms),
            })
        })
        .collect();
    json!({
        "tool": format!("tagtrail {}", env!("CARGO_PKG_VERSION")),
        "target": target,
        "image_width": k.width,
        "image_height": k.height,
        "camera_matrix": [[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]],
        "distortion_model": match k.distortion {
            tagtrail_geometry::Distortion::KannalaBrandt { .. } => "kannala_brandt",
            _ => "brown_conrady",
        },
        "distortion_coefficients": k.distortion.coefficients(),
        "flags": cal.flags,
        "rms": cal.rms,
        "residual_sigma": cal.residual_sigma,
        "worst": { "view": cal.views[cal.worst.0].view.name, "point": cal.worst.1, "error": cal.worst.2 },
        "parameters": cal.sigmas,
        "views": views,
        "frames_used": cal.used_views().count(),
        "frames_rejected": cal.views.len() - cal.used_views().count(),
        "frames_without_target": without,
        "video_frames_considered": video_candidates,
        "points_used": cal.points_used,
        "corners_rejected": cal.corners_rejected,
        "coverage": cal.coverage,
        "warnings": cal.warnings,
        "detect_ms_per_image": detect_ms.iter().map(|(_, ms)| ms).sum::<f64>() / detect_ms.len().max(1) as f64,
    })
}
