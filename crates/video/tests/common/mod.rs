//! Helpers shared by the integration tests: synthetic frames, PSNR, writing a test video.
#![allow(dead_code)] // each test binary uses a different subset

use std::path::Path;

use tagtrail_image::GrayImage;
use tagtrail_video::{Frame, Mp4Writer, Mp4WriterConfig, VideoError};

/// Frame `i` of a synthetic sequence: a diagonal gradient drifting right plus two squares
/// moving in opposite directions, a dark one and a bright one (texture for the motion search,
/// sharp edges like marker borders).
pub fn synthetic(width: usize, height: usize, i: usize) -> GrayImage {
    let mut img = GrayImage::filled(width, height, 0);
    let side = (height / 5).max(4);
    let (ax, ay) = ((7 * i) % (width - side), height / 4);
    let (bx, by) = (width - side - (5 * i) % (width - side), height / 2);
    for y in 0..height {
        for x in 0..width {
            let g = ((x + y + 4 * i) % (2 * width)) as f64 / (2 * width) as f64;
            let mut v = 40.0 + 170.0 * g;
            if (ax..ax + side).contains(&x) && (ay..ay + side).contains(&y) {
                v = 15.0;
            }
            if (bx..bx + side).contains(&x) && (by..by + side).contains(&y) {
                v = 240.0;
            }
            img.set_pixel(x, y, [v as u8]);
        }
    }
    img
}

/// Peak signal-to-noise ratio in dB between two gray images of one size.
pub fn psnr(a: &GrayImage, b: &GrayImage) -> f64 {
    assert_eq!((a.width(), a.height()), (b.width(), b.height()));
    let mse = a
        .as_bytes()
        .iter()
        .zip(b.as_bytes())
        .map(|(&p, &q)| (p as f64 - q as f64).powi(2))
        .sum::<f64>()
        / a.as_bytes().len() as f64;
    if mse == 0.0 {
        f64::INFINITY
    } else {
        10.0 * (255.0f64 * 255.0 / mse).log10()
    }
}

/// Writes `frames` synthetic frames to `path` at `fps` and `bitrate_bps`.
pub fn write_synthetic(
    path: &Path,
    width: usize,
    height: usize,
    frames: usize,
    fps: f64,
    bitrate_bps: u32,
) {
    let config = Mp4WriterConfig {
        bitrate_bps: Some(bitrate_bps),
        ..Mp4WriterConfig::default()
    };
    let mut w = Mp4Writer::create_with(path, width, height, fps, config).unwrap();
    for i in 0..frames {
        w.write(&synthetic(width, height, i)).unwrap();
    }
    let written = w.finish().unwrap();
    assert_eq!(written.frames, frames as u64);
}

/// Whether a command-line tool runs; prints a loud notice when it does not.
pub fn have_tool(tool: &str, test: &str) -> bool {
    let ok = std::process::Command::new(tool)
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        eprintln!("\n*** SKIPPED {test}: `{tool}` is not installed (apt-get install ffmpeg) ***\n");
    }
    ok
}

/// Resident set size of this process in bytes, from `/proc/self/statm` (Linux).
fn rss_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

/// Decodes `frames` frames of `width` x `height` from `source` and asserts that the resident
/// set grows by less than a tenth of what keeping the frames would cost. Call it from a test
/// binary with one test only: RSS is per process.
pub fn assert_rss_flat(
    what: &str,
    mut source: impl Iterator<Item = Result<Frame, VideoError>>,
    width: usize,
    height: usize,
    frames: usize,
) {
    if rss_bytes().is_none() {
        eprintln!("\n*** SKIPPED {what} memory test: no /proc/self/statm ***\n");
        return;
    }
    // Warm up: decoder buffers and the allocator's pools reach their steady size.
    for _ in 0..30 {
        source.next().unwrap().unwrap();
    }
    let before = rss_bytes().unwrap();
    let mut peak = before;
    let mut count = 30;
    let mut checksum = 0u64;
    for frame in source {
        let frame = frame.unwrap();
        checksum += frame.image.get(width / 2, height / 2) as u64;
        count += 1;
        if count % 50 == 0 {
            peak = peak.max(rss_bytes().unwrap());
        }
    }
    let growth = peak.saturating_sub(before);
    assert_eq!(count, frames);
    // Keeping the frames would cost (frames - 30) * width * height bytes; allow a tenth.
    let kept = ((frames - 30) * width * height) as u64;
    eprintln!(
        "{what}: RSS {:.1} MB after warm-up, peak growth {:.2} MB over {} frames (keeping them: {:.1} MB), checksum {checksum}",
        before as f64 / 1e6,
        growth as f64 / 1e6,
        frames - 30,
        kept as f64 / 1e6
    );
    assert!(growth < kept / 10, "{what}: RSS grew by {growth} bytes");
}
