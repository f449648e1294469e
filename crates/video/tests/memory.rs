//! Decoding streams: memory stays flat over a long video. A test binary of its own, because
//! the resident set size is per process and other tests would disturb it.

mod common;

use common::write_synthetic;
use tagtrail_video::Mp4Source;

#[test]
fn rss_stays_flat_over_600_frames() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.mp4");
    write_synthetic(&path, 320, 240, 600, 30.0, 2_000_000);
    common::assert_rss_flat("Mp4Source", Mp4Source::open(&path).unwrap(), 320, 240, 600);
}
