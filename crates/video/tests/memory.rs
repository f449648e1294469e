//! Decoding streams: memory stays flat over a long video. A test binary of its own, because
//! the resident set size is per process and other tests would disturb it.

mod common;

use common::write_synthetic;
use tagtrail_video::Mp4Source;

/// Resident set size of this process in bytes, from `/proc/self/statm` (Linux).
fn rss_bytes() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4096)
}

#[test]
fn rss_stays_flat_over_600_frames() {
    let Some(_) = rss_bytes() else {
        eprintln!("\n*** SKIPPED rss_stays_flat_over_600_frames: no /proc/self/statm ***\n");
        return;
    };
    const W: usize = 320;
    const H: usize = 240;
    const FRAMES: usize = 600;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("long.mp4");
    write_synthetic(&path, W, H, FRAMES, 30.0, 2_000_000);

    let mut source = Mp4Source::open(&path).unwrap();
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
        checksum += frame.image.get(W / 2, H / 2) as u64;
        count += 1;
        if count % 50 == 0 {
            peak = peak.max(rss_bytes().unwrap());
        }
    }
    let growth = peak.saturating_sub(before);
    assert_eq!(count, FRAMES);
    // Keeping the frames would cost 570 * 76.8 kB = 44 MB; allow a tenth of that.
    let kept = ((FRAMES - 30) * W * H) as u64;
    eprintln!(
        "RSS {:.1} MB after warm-up, peak growth {:.2} MB over {} frames (keeping them: {:.1} MB), checksum {checksum}",
        before as f64 / 1e6,
        growth as f64 / 1e6,
        FRAMES - 30,
        kept as f64 / 1e6
    );
    assert!(growth < kept / 10, "RSS grew by {growth} bytes");
}
