//! Writing synthetic video and reading it back: frame count, timestamps, quality, and what a
//! truncated file gives.

mod common;

use common::{psnr, synthetic, write_synthetic};
use tagtrail_video::{FrameSource, Mp4Source, Mp4Writer, VideoError};

const W: usize = 640;
const H: usize = 480;
const FPS: f64 = 30.0;
const FRAMES: usize = 90;
const HIGH_BITRATE: u32 = 20_000_000;

#[test]
fn vga_round_trip_keeps_count_timestamps_and_quality() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("synthetic.mp4");
    write_synthetic(&path, W, H, FRAMES, FPS, HIGH_BITRATE);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(leftovers.len(), 1, "the temporary sample file is removed");

    let source = Mp4Source::open(&path).unwrap();
    let info = source.info();
    assert_eq!(
        (info.width, info.height, info.sample_count),
        (W, H, FRAMES as u64)
    );
    assert!(info.full_range, "the writer signals full-range luma");
    assert_eq!(source.frame_count(), Some(FRAMES as u64));
    let mut count = 0;
    let mut worst = f64::INFINITY;
    for (i, frame) in source.enumerate() {
        let frame = frame.unwrap();
        assert_eq!(frame.index, i as u64);
        assert!(
            (frame.pts_seconds - i as f64 / FPS).abs() < 1e-6,
            "frame {i}: pts {} s, expected {} s",
            frame.pts_seconds,
            i as f64 / FPS
        );
        let p = psnr(&frame.image, &synthetic(W, H, i));
        assert!(p > 35.0, "frame {i}: PSNR {p:.1} dB");
        worst = worst.min(p);
        count += 1;
    }
    assert_eq!(count, FRAMES);
    eprintln!("worst PSNR over {FRAMES} frames at {HIGH_BITRATE} bit/s: {worst:.1} dB");
}

#[test]
fn ntsc_rate_timestamps_are_exact() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ntsc.mp4");
    let fps = 30000.0 / 1001.0;
    write_synthetic(&path, 64, 48, 12, fps, 1_000_000);
    let pts: Vec<f64> = Mp4Source::open(&path)
        .unwrap()
        .map(|f| f.unwrap().pts_seconds)
        .collect();
    assert_eq!(pts.len(), 12);
    for (i, t) in pts.iter().enumerate() {
        assert!((t - i as f64 / fps).abs() < 1e-9, "frame {i}: {t}");
    }
}

#[test]
fn truncated_file_yields_its_frames_then_an_error_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mp4");
    write_synthetic(&full, 320, 240, 60, FPS, 4_000_000);
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();

    let mut good = 0;
    let mut error = None;
    for item in Mp4Source::open(&cut).unwrap() {
        match item {
            Ok(frame) => {
                assert!(error.is_none(), "no frame after the error");
                assert_eq!(frame.index, good);
                assert!(psnr(&frame.image, &synthetic(320, 240, good as usize)) > 30.0);
                good += 1;
            }
            Err(e) => error = Some(e),
        }
    }
    assert!((10..60).contains(&good), "decoded {good} of 60 frames");
    let error = error.expect("an error after the readable frames");
    let message = error.to_string();
    assert!(message.contains("cut.mp4"), "{message}");
    assert!(message.contains("truncated"), "{message}");
    match error {
        VideoError::Truncated {
            frame, file_len, ..
        } => {
            assert_eq!(frame, good, "the error names the first missing frame");
            assert_eq!(file_len, (bytes.len() / 2) as u64);
        }
        other => panic!("expected Truncated, got {other:?}"),
    }
}

#[test]
fn file_cut_inside_the_index_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mp4");
    write_synthetic(&full, 64, 48, 5, FPS, 500_000);
    let bytes = std::fs::read(&full).unwrap();
    let cut = dir.path().join("headless.mp4");
    std::fs::write(&cut, &bytes[..200]).unwrap();
    let message = Mp4Source::open(&cut).unwrap_err().to_string();
    assert!(
        message.contains("headless.mp4") && message.contains("truncated"),
        "{message}"
    );
}

#[test]
fn frames_of_another_size_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sizes.mp4");
    let mut w = Mp4Writer::create(&path, 64, 48, FPS).unwrap();
    w.write(&synthetic(64, 48, 0)).unwrap();
    let err = w.write(&synthetic(80, 48, 1)).unwrap_err();
    assert!(
        matches!(
            err,
            VideoError::FrameSize {
                frame: 1,
                width: 80,
                ..
            }
        ),
        "{err}"
    );
    assert_eq!(w.finish().unwrap().frames, 1);
}

#[test]
fn odd_sizes_are_rejected_with_a_reason() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("odd.mp4");
    let err = Mp4Writer::create(&path, 641, 480, FPS).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, VideoError::InvalidSize { width: 641, .. }));
    assert!(
        message.contains("odd.mp4") && message.contains("even"),
        "{message}"
    );
    assert!(Mp4Writer::create(&path, 640, 479, FPS).is_err());
    assert!(Mp4Writer::create(&path, 640, 480, 0.0).is_err());
    assert!(Mp4Writer::create(&path, 640, 480, f64::NAN).is_err());
}

#[test]
fn a_writer_with_no_frames_fails_and_leaves_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("empty.mp4");
    let w = Mp4Writer::create(&path, 64, 48, FPS).unwrap();
    let err = w.finish().unwrap_err();
    assert!(err.to_string().contains("no frames"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
}
