//! Files that are missing, not video, another codec, or damaged: clear errors, never a panic.

mod common;

use std::path::Path;

use common::write_synthetic;
use tagtrail_video::{Mp4Source, VideoError};

fn small_video(dir: &Path) -> Vec<u8> {
    let path = dir.join("small.mp4");
    write_synthetic(&path, 64, 48, 8, 30.0, 500_000);
    std::fs::read(path).unwrap()
}

/// Replaces the first `from` after byte `after` with `to`.
fn patch(bytes: &mut [u8], after: &[u8], from: &[u8; 4], to: &[u8; 4]) {
    let start = bytes.windows(4).position(|w| w == after).unwrap();
    let at = start + bytes[start..].windows(4).position(|w| w == from).unwrap();
    bytes[at..at + 4].copy_from_slice(to);
}

#[test]
fn missing_file() {
    let err = Mp4Source::open(Path::new("/nonexistent/clip.mp4")).unwrap_err();
    assert!(matches!(err, VideoError::NotFound { .. }), "{err:?}");
    assert_eq!(
        err.to_string(),
        "/nonexistent/clip.mp4: no such file or directory"
    );
}

#[test]
fn files_that_are_not_video() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.mp4");
    std::fs::write(&text, "this is a text file, not a video\n").unwrap();
    let err = Mp4Source::open(&text).unwrap_err();
    let message = err.to_string();
    assert!(matches!(err, VideoError::NotMp4 { .. }), "{err:?}");
    assert!(
        message.contains("notes.mp4") && message.contains("not an MP4"),
        "{message}"
    );

    let png = dir.path().join("frame.png");
    image::GrayImage::new(8, 8).save(&png).unwrap();
    assert!(matches!(
        Mp4Source::open(&png),
        Err(VideoError::NotMp4 { .. })
    ));

    let empty = dir.path().join("empty.mov");
    std::fs::write(&empty, b"").unwrap();
    assert!(matches!(
        Mp4Source::open(&empty),
        Err(VideoError::NotMp4 { .. })
    ));
}

#[test]
fn hevc_track_names_the_codec_and_the_feature() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = small_video(dir.path());
    patch(&mut bytes, b"stsd", b"avc1", b"hvc1");
    let path = dir.path().join("iphone.mov");
    std::fs::write(&path, &bytes).unwrap();
    let message = Mp4Source::open(&path).unwrap_err().to_string();
    assert!(message.contains("iphone.mov"), "{message}");
    assert!(message.contains("HEVC/H.265 (hvc1)"), "{message}");
    assert!(message.contains("needs the ffmpeg feature"), "{message}");
}

#[test]
fn audio_only_file_has_no_video_track() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = small_video(dir.path());
    patch(&mut bytes, b"hdlr", b"vide", b"soun");
    let path = dir.path().join("voice.m4a");
    std::fs::write(&path, &bytes).unwrap();
    let err = Mp4Source::open(&path).unwrap_err();
    assert!(
        matches!(err, VideoError::NoVideoTrack { tracks: 1, .. }),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("voice.m4a: no video track"),
        "{err}"
    );
}

#[test]
fn damaged_sample_data_gives_frames_then_an_error_with_the_offset() {
    let dir = tempfile::tempdir().unwrap();
    let mut bytes = small_video(dir.path());
    // Break the NAL length prefix of the 5th sample so that it claims more than the sample.
    let offset = find_sample_offsets(&bytes)[4] as usize;
    bytes[offset..offset + 4].copy_from_slice(&[0x7f, 0xff, 0xff, 0xff]);
    let broken = dir.path().join("broken.mp4");
    std::fs::write(&broken, &bytes).unwrap();
    let items: Vec<_> = Mp4Source::open(&broken).unwrap().collect();
    assert_eq!(items.len(), 5, "4 frames then the error");
    assert!(items[..4].iter().all(Result::is_ok));
    match &items[4] {
        Err(VideoError::Decode {
            frame: 4,
            offset: o,
            path,
            ..
        }) => {
            assert_eq!(*o, offset as u64);
            assert!(path.ends_with("broken.mp4"));
        }
        other => panic!("expected a decode error at frame 4, got {other:?}"),
    }
}

/// The `stco` entries of a file written by our muxer (one sample per chunk).
fn find_sample_offsets(bytes: &[u8]) -> Vec<u32> {
    let at = bytes.windows(4).position(|w| w == b"stco").unwrap() + 8;
    let n = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    (0..n)
        .map(|i| u32::from_be_bytes(bytes[at + 4 + 4 * i..at + 8 + 4 * i].try_into().unwrap()))
        .collect()
}

/// Random byte damage anywhere in the header (ftyp + moov) must give an error or frames, never
/// a panic or a hang. Deterministic xorshift, so a failure reproduces.
#[test]
fn header_damage_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = small_video(dir.path());
    let header_len = find_sample_offsets(&bytes)[0] as usize;
    let path = dir.path().join("fuzz.mp4");
    let mut rng = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let (mut opened, mut rejected) = (0, 0);
    for _ in 0..400 {
        let mut damaged = bytes.clone();
        for _ in 0..1 + next() % 4 {
            let at = (next() as usize) % header_len;
            damaged[at] = match next() % 3 {
                0 => 0,
                1 => 0xff,
                _ => next() as u8,
            };
        }
        std::fs::write(&path, &damaged).unwrap();
        match Mp4Source::open(&path) {
            Ok(source) => {
                opened += 1;
                // Bounded: never more items than samples plus the one error.
                let limit = 8 + 1 + 16;
                assert!(source.take(limit + 1).count() <= limit);
            }
            Err(e) => {
                rejected += 1;
                assert!(e.to_string().contains("fuzz.mp4"), "{e}");
            }
        }
    }
    eprintln!("header damage: {opened} files opened, {rejected} rejected with an error");
}

/// Random damage to the H.264 data itself: the decoder reports errors, the source ends.
#[test]
fn sample_damage_never_panics() {
    let dir = tempfile::tempdir().unwrap();
    let bytes = small_video(dir.path());
    let data_start = find_sample_offsets(&bytes)[0] as usize;
    let path = dir.path().join("fuzz.mp4");
    let mut rng = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let mut errors = 0;
    for _ in 0..200 {
        let mut damaged = bytes.clone();
        for _ in 0..1 + next() % 8 {
            let at = data_start + (next() as usize) % (bytes.len() - data_start);
            damaged[at] = next() as u8;
        }
        std::fs::write(&path, &damaged).unwrap();
        let items: Vec<_> = Mp4Source::open(&path).unwrap().take(30).collect();
        assert!(items.len() <= 8 + 1);
        errors += items.iter().filter(|i| i.is_err()).count();
    }
    eprintln!("sample damage: {errors} of 200 damaged files ended with an error");
}

/// Without the ffmpeg feature, a file in another container names the feature that reads it.
#[cfg(not(feature = "ffmpeg"))]
#[test]
fn other_containers_name_the_ffmpeg_feature() {
    let dir = tempfile::tempdir().unwrap();
    let mkv = dir.path().join("clip.mkv");
    // The EBML magic that starts every Matroska/WebM file, then filler.
    let mut bytes = vec![0x1a, 0x45, 0xdf, 0xa3];
    bytes.extend_from_slice(&[0u8; 60]);
    std::fs::write(&mkv, &bytes).unwrap();
    let err = tagtrail_video::open_source(&mkv, 30.0).err().unwrap();
    assert!(matches!(err, VideoError::NotMp4 { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.contains("clip.mkv") && message.contains("--features ffmpeg"),
        "{message}"
    );
}
