//! End-to-end throughput of `localize` on a video: decode, detect, localize (bench/localize.sh).
//!   cargo run --release -p tagtrail-localize --example localize_throughput [--features ffmpeg] -- \
//!       VIDEO CAMERA.yml LAYOUT_TOML_OR_BUILTIN [--fixed] [--ffmpeg [THREADS]]
//! Prints frames, seconds and frames per second; the camera file is read with a tiny parser of
//! our own writer's YAML so that the example needs no I/O crate.

use std::time::Instant;

use tagtrail_geometry::{CameraModel, Distortion};
use tagtrail_localize::{FixedCameraConfig, LocalizeConfig, Quiet, localize};
use tagtrail_video::{SourceOptions, VideoDecoder, open_source_with};

fn numbers_after(text: &str, key: &str) -> Vec<f64> {
    let start = text.find(key).expect("key in camera file");
    let rest = &text[start..];
    let open = rest.find('[').expect("matrix data");
    let close = rest.find(']').expect("matrix end");
    rest[open + 1..close]
        .split(',')
        .map(|v| v.trim().parse().expect("a number"))
        .collect()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 4 {
        return Err(
            "usage: localize_throughput VIDEO CAMERA.yml LAYOUT [--fixed] [--ffmpeg [THREADS]]".into(),
        );
    }
    let text = std::fs::read_to_string(&args[2])?;
    let k = numbers_after(&text, "camera_matrix");
    let d = numbers_after(&text, "distortion_coefficients");
    let size = |key: &str| -> u32 {
        let line = text
            .lines()
            .find(|l| l.starts_with(key))
            .expect("image size");
        line.split(':').nth(1).unwrap().trim().parse().unwrap()
    };
    let camera = CameraModel::new(
        size("image_width"),
        size("image_height"),
        k[0],
        k[4],
        k[2],
        k[5],
        Distortion::from_opencv_coefficients(&d)?,
    )?;
    let layout = match tagtrail_markers::builtin::by_name(&args[3]) {
        Some(l) => l,
        None => tagtrail_markers::Layout::from_toml_str(&std::fs::read_to_string(&args[3])?)?,
    };
    let fixed = args.iter().any(|a| a == "--fixed");
    let mut options = SourceOptions::default();
    if let Some(i) = args.iter().position(|a| a == "--ffmpeg") {
        options.decoder = VideoDecoder::Ffmpeg;
        options.ffmpeg_threads = args.get(i + 1).and_then(|t| t.parse().ok()).unwrap_or(1);
    } else {
        options.decoder = VideoDecoder::OpenH264;
    }
    let config = LocalizeConfig {
        fixed_camera: fixed.then(FixedCameraConfig::default),
        ..Default::default()
    };
    let mut source = open_source_with(args[1].as_ref(), &options)?;
    let t = Instant::now();
    let trace = localize(&mut *source, &layout, &camera, &config, &mut Quiet)?;
    let secs = t.elapsed().as_secs_f64();
    let [ok, ..] = trace.status_counts();
    println!(
        "{} frames ({ok} ok, {} windowed) in {secs:.2} s: {:.1} frames/s",
        trace.records.len(),
        trace.windowed_frames,
        trace.records.len() as f64 / secs
    );
    Ok(())
}
