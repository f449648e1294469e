//! FFmpeg decoding streams too: memory stays flat over a long video (a test binary of its own,
//! because the resident set size is per process).
#![cfg(feature = "ffmpeg")]

mod common;

use common::write_synthetic;
use tagtrail_video::{FfmpegConfig, FfmpegSource};

#[test]
fn ffmpeg_rss_stays_flat_over_600_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.mp4");
    write_synthetic(&path, 320, 240, 600, 30.0, 2_000_000);
    // Threaded, the configuration that holds the most pictures in flight.
    let source = FfmpegSource::open_with(&path, FfmpegConfig { threads: 2 }).unwrap();
    common::assert_rss_flat("FfmpegSource", source, 320, 240, 600);
}
