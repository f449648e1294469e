//! The `ffmpeg` feature's decoder against the default OpenH264 path and against the ffmpeg
//! command-line tools: same frames, timestamps and pixels; HEVC; damaged files.
//! Run: `cargo test --release -p tagtrail-video --features ffmpeg`. Tests that need the ffmpeg
//! CLI (apt `ffmpeg`) to make their input say SKIPPED when it is missing.
#![cfg(feature = "ffmpeg")]

mod common;

use std::path::Path;
use std::process::Command;

use common::{have_tool, psnr, synthetic, write_synthetic};
use tagtrail_video::{
    FfmpegConfig, FfmpegSource, Frame, FrameSource, Mp4Source, SourceOptions, VideoDecoder,
    VideoError, open_source_with,
};

fn frames(source: impl Iterator<Item = Result<Frame, VideoError>>) -> Vec<Frame> {
    source.map(Result::unwrap).collect()
}

/// Asserts that two decodes give the same frames: count, index, pts (to 1e-9 s) and pixels
/// (at most `max_diff` gray levels apart).
fn assert_same(what: &str, a: &[Frame], b: &[Frame], max_diff: u8) {
    assert_eq!(a.len(), b.len(), "{what}: frame count");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.index, y.index, "{what}");
        assert!(
            (x.pts_seconds - y.pts_seconds).abs() < 1e-9,
            "{what} frame {}: pts {} vs {}",
            x.index,
            x.pts_seconds,
            y.pts_seconds
        );
        let worst = x
            .image
            .as_bytes()
            .iter()
            .zip(y.image.as_bytes())
            .map(|(&p, &q)| p.abs_diff(q))
            .max()
            .unwrap();
        assert!(
            worst <= max_diff,
            "{what} frame {}: pixels differ by {worst}",
            x.index
        );
    }
}

/// Every frame ffmpeg's CLI decodes, as gray bytes.
fn ffmpeg_gray(path: &Path, w: usize, h: usize) -> Vec<Vec<u8>> {
    let out = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(path)
        .args(["-f", "rawvideo", "-pix_fmt", "gray", "-"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout.chunks(w * h).map(<[u8]>::to_vec).collect()
}

/// Presentation times ffprobe reports for the decoded frames.
fn ffprobe_pts(path: &Path) -> Vec<f64> {
    let out = Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-show_entries"])
        .args(["frame=best_effort_timestamp_time", "-of", "csv=p=0"])
        .arg(path)
        .output()
        .unwrap();
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.trim().trim_end_matches(',').parse().unwrap())
        .collect()
}

/// Synthetic gray frames as a raw file for the ffmpeg CLI.
fn raw_frames(dir: &Path, w: usize, h: usize, n: usize) -> std::path::PathBuf {
    let raw = dir.join("frames.gray");
    let data: Vec<u8> = (0..n).flat_map(|i| synthetic(w, h, i).into_vec()).collect();
    std::fs::write(&raw, data).unwrap();
    raw
}

/// Encodes raw gray frames with the ffmpeg CLI; false (and a SKIPPED notice) if it cannot.
fn encode(raw: &Path, size: &str, args: &[&str], out: &Path, test: &str) -> bool {
    let ok = Command::new("ffmpeg")
        .args([
            "-v", "error", "-y", "-f", "rawvideo", "-pix_fmt", "gray", "-s", size,
        ])
        .args(["-r", "30", "-i"])
        .arg(raw)
        .args(args)
        .arg(out)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        eprintln!("\n*** SKIPPED {test}: this ffmpeg cannot encode {args:?} ***\n");
    }
    ok
}

#[test]
fn our_h264_file_decodes_identically_with_both_decoders() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.mp4");
    write_synthetic(&path, 640, 480, 45, 30.0, 8_000_000);
    let native = Mp4Source::open(&path).unwrap();
    let ff = FfmpegSource::open(&path).unwrap();
    assert_eq!(ff.frame_count(), native.frame_count());
    assert_eq!(ff.dimensions(), Some((640, 480)));
    assert_eq!(ff.info().codec, "h264");
    let native = frames(native);
    let single = frames(ff);
    assert_eq!(native.len(), 45);
    assert!((single[44].pts_seconds - 44.0 / 30.0).abs() < 1e-9);
    // Both are conformant H.264 decoders and the file is full range: bit-exact.
    assert_same("openh264 vs ffmpeg", &native, &single, 0);
    // Frame threading changes nothing but speed.
    for threads in [0, 2] {
        let threaded = frames(FfmpegSource::open_with(&path, FfmpegConfig { threads }).unwrap());
        assert_same(&format!("ffmpeg {threads} threads"), &single, &threaded, 0);
    }
}

#[test]
fn phone_like_h264_with_b_frames_and_an_edit_list_matches_the_default_decoder() {
    let test = "phone_like_h264_with_b_frames";
    if !have_tool("ffmpeg", test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let raw = raw_frames(dir.path(), 320, 240, 75);
    let mov = dir.path().join("phone.mov");
    let args = [
        "-c:v",
        "libx264",
        "-profile:v",
        "high",
        "-bf",
        "2",
        "-g",
        "30",
        "-pix_fmt",
        "yuv420p",
        "-color_range",
        "tv",
        "-crf",
        "14",
    ];
    if !encode(&raw, "320x240", &args, &mov, test) {
        return;
    }
    // A stream copy cut at 0.5 s: an edit list starting inside a GOP.
    let trimmed = dir.path().join("trimmed.mp4");
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-ss", "0.5", "-i"])
        .arg(&mov)
        .args(["-c", "copy"])
        .arg(&trimmed)
        .status()
        .unwrap();
    assert!(status.success(), "ffmpeg -ss 0.5 -c copy failed");
    for path in [&mov, &trimmed] {
        let what = path.file_name().unwrap().to_string_lossy().into_owned();
        let native = frames(Mp4Source::open(path).unwrap());
        // `frames` unwraps every item: no false truncation report for the trimmed index.
        let ff = frames(FfmpegSource::open(path).unwrap());
        // OpenH264 is not bit-exact on every High-profile frame (1 level on a few pixels).
        assert_same(&what, &native, &ff, 2);
        let pts = ffprobe_pts(path);
        assert_eq!(pts.len(), ff.len(), "{what}: ffprobe frame count");
    }
}

#[test]
fn hevc_8_and_10_bit_in_mov_and_mkv() {
    let test = "hevc_8_and_10_bit_in_mov_and_mkv";
    if !have_tool("ffmpeg", test) {
        return;
    }
    let (w, h, n) = (320usize, 240usize, 40usize);
    let dir = tempfile::tempdir().unwrap();
    let raw = raw_frames(dir.path(), w, h, n);
    let x265 = [
        "-c:v",
        "libx265",
        "-x265-params",
        "log-level=error:bframes=3",
        "-crf",
        "12",
    ];
    let cases = [
        // What an iPhone records: HEVC tagged hvc1 in QuickTime, 8-bit video range.
        ("iphone.mov", vec!["-tag:v", "hvc1", "-pix_fmt", "yuv420p"]),
        // 10-bit (HDR phones) in Matroska, which has no sample index.
        ("hdr10.mkv", vec!["-pix_fmt", "yuv420p10le"]),
    ];
    for (name, extra) in cases {
        let path = dir.path().join(name);
        let args: Vec<&str> = x265.iter().copied().chain(extra).collect();
        if !encode(&raw, "320x240", &args, &path, test) {
            return;
        }
        let source = FfmpegSource::open(&path).unwrap();
        assert_eq!(source.info().codec, "hevc", "{name}");
        let ours = frames(source);
        assert_eq!(ours.len(), n, "{name}: frame count");
        let pts = ffprobe_pts(&path);
        let theirs = ffmpeg_gray(&path, w, h);
        for (i, f) in ours.iter().enumerate() {
            assert_eq!(f.index, i as u64);
            assert!(
                (f.pts_seconds - pts[i]).abs() < 1e-3,
                "{name} frame {i}: pts"
            );
            assert!(
                (f.pts_seconds - i as f64 / 30.0).abs() < 1e-3,
                "{name} frame {i}: pts {}",
                f.pts_seconds
            );
            let worst = f
                .image
                .as_bytes()
                .iter()
                .zip(&theirs[i])
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap();
            assert!(
                worst <= 2,
                "{name} frame {i}: differs from ffmpeg's gray by {worst}"
            );
            // And it is the picture that was encoded, not just the same as ffmpeg's.
            let q = psnr(&f.image, &synthetic(w, h, i));
            assert!(q > 35.0, "{name} frame {i}: PSNR {q:.1} dB");
        }
        // open_source reads HEVC through FFmpeg by itself, and OpenH264 refuses it clearly.
        let auto = open_source_with(&path, &SourceOptions::default()).unwrap();
        assert_eq!(auto.count(), n, "{name}: open_source");
        let only_h264 = SourceOptions {
            decoder: VideoDecoder::OpenH264,
            ..SourceOptions::default()
        };
        let err = open_source_with(&path, &only_h264).err().unwrap();
        if name.ends_with(".mov") {
            assert!(err.to_string().contains("HEVC/H.265 (hvc1)"), "{err}");
        } else {
            assert!(matches!(err, VideoError::NotMp4 { .. }), "{err}");
        }
    }
}

/// The `stco` entries of a file written by our muxer (one sample per chunk).
fn sample_offsets(bytes: &[u8]) -> Vec<u64> {
    let at = bytes.windows(4).position(|w| w == b"stco").unwrap() + 8;
    let n = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    (0..n)
        .map(|i| {
            u32::from_be_bytes(bytes[at + 4 + 4 * i..at + 8 + 4 * i].try_into().unwrap()) as u64
        })
        .collect()
}

#[test]
fn truncated_file_gives_the_frames_before_the_cut_then_where_it_broke() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mp4");
    write_synthetic(&full, 160, 120, 20, 30.0, 1_000_000);
    let bytes = std::fs::read(&full).unwrap();
    let offsets = sample_offsets(&bytes);
    // Cut inside sample 12, and exactly at the start of sample 12.
    for (what, cut) in [
        ("inside", offsets[12] as usize + 40),
        ("boundary", offsets[12] as usize),
    ] {
        let path = dir.path().join(format!("cut_{what}.mp4"));
        std::fs::write(&path, &bytes[..cut]).unwrap();
        let native: Vec<_> = Mp4Source::open(&path).unwrap().collect();
        let ff: Vec<_> = FfmpegSource::open(&path).unwrap().collect();
        for (decoder, items) in [("openh264", &native), ("ffmpeg", &ff)] {
            assert_eq!(
                items.len(),
                13,
                "{what} {decoder}: 12 frames then the error"
            );
            assert!(items[..12].iter().all(Result::is_ok), "{what} {decoder}");
        }
        assert!(
            matches!(native[12], Err(VideoError::Truncated { frame: 12, .. })),
            "{:?}",
            native[12]
        );
        match &ff[12] {
            Err(
                e @ VideoError::EndsEarly {
                    frame: 12,
                    file_len,
                    ..
                },
            ) => {
                assert_eq!(*file_len, cut as u64);
                let message = e.to_string();
                assert!(
                    message.contains("cut_") && message.contains("truncated"),
                    "{message}"
                );
            }
            other => panic!("{what}: expected EndsEarly at frame 12, got {other:?}"),
        }
        let a: Vec<Frame> = native.into_iter().take(12).map(Result::unwrap).collect();
        let b: Vec<Frame> = ff.into_iter().take(12).map(Result::unwrap).collect();
        assert_same(what, &a, &b, 0);
    }
}

#[test]
fn truncated_matroska_reports_where_its_data_ends() {
    let test = "truncated_matroska_reports_where_its_data_ends";
    if !have_tool("ffmpeg", test) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mp4 = dir.path().join("ours.mp4");
    write_synthetic(&mp4, 160, 120, 30, 30.0, 1_000_000);
    let mkv = dir.path().join("ours.mkv");
    let status = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-i"])
        .arg(&mp4)
        .args(["-c", "copy"])
        .arg(&mkv)
        .status()
        .unwrap();
    assert!(status.success());
    let whole = frames(FfmpegSource::open(&mkv).unwrap());
    assert_eq!(whole.len(), 30, "an intact file ends without an error");
    let bytes = std::fs::read(&mkv).unwrap();
    let cut = dir.path().join("cut.mkv");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let items: Vec<_> = FfmpegSource::open(&cut).unwrap().collect();
    let n = items.len() - 1;
    assert!((5..29).contains(&n), "{n} frames before the cut");
    assert!(items[..n].iter().all(Result::is_ok));
    match &items[n] {
        Err(e @ VideoError::EndsEarly { frame, .. }) => {
            assert_eq!(*frame, n as u64);
            assert!(e.to_string().contains("lasts until 1.000 s"), "{e}");
        }
        other => panic!("expected EndsEarly, got {other:?}"),
    }
}

#[test]
fn damaged_h264_payload_gives_the_frames_before_it_then_the_frame_and_offset() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.mp4");
    write_synthetic(&path, 64, 48, 8, 30.0, 500_000);
    let mut bytes = std::fs::read(&path).unwrap();
    // The 5th sample's NAL length prefix claims more than the sample holds.
    let offset = sample_offsets(&bytes)[4];
    bytes[offset as usize..offset as usize + 4].copy_from_slice(&[0x7f, 0xff, 0xff, 0xff]);
    let broken = dir.path().join("broken.mp4");
    std::fs::write(&broken, &bytes).unwrap();
    let items: Vec<_> = FfmpegSource::open(&broken).unwrap().collect();
    assert_eq!(items.len(), 5, "4 frames then the error: {items:?}");
    assert!(items[..4].iter().all(Result::is_ok));
    match &items[4] {
        Err(
            e @ VideoError::Damaged {
                frame: 4,
                offset: Some(o),
                codec,
                ..
            },
        ) => {
            assert_eq!((*o, codec.as_str()), (offset, "h264"));
            assert!(e.to_string().contains("broken.mp4"), "{e}");
        }
        other => panic!("expected a damaged-data error at frame 4, got {other:?}"),
    }
}

#[test]
fn files_ffmpeg_cannot_read_give_clear_errors() {
    let err = FfmpegSource::open(Path::new("/nonexistent/clip.mkv")).unwrap_err();
    assert!(matches!(err, VideoError::NotFound { .. }), "{err:?}");

    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.mkv");
    std::fs::write(&text, "this is a text file, not a video\n").unwrap();
    let err = FfmpegSource::open(&text).unwrap_err();
    assert!(matches!(err, VideoError::Ffmpeg { .. }), "{err:?}");
    assert!(
        err.to_string().contains("notes.mkv: ffmpeg cannot read"),
        "{err}"
    );
    // open_source reports our own, more specific reason for a file that is no video at all.
    let err = open_source_with(&text, &SourceOptions::default())
        .err()
        .unwrap();
    assert!(matches!(err, VideoError::NotMp4 { .. }), "{err}");

    // An MP4 whose only track is audio.
    let video = dir.path().join("v.mp4");
    write_synthetic(&video, 64, 48, 4, 30.0, 500_000);
    let mut bytes = std::fs::read(&video).unwrap();
    let at = bytes.windows(4).position(|w| w == b"hdlr").unwrap();
    let vide = at + bytes[at..].windows(4).position(|w| w == b"vide").unwrap();
    bytes[vide..vide + 4].copy_from_slice(b"soun");
    let audio = dir.path().join("voice.m4a");
    std::fs::write(&audio, &bytes).unwrap();
    let err = FfmpegSource::open(&audio).unwrap_err();
    assert!(matches!(err, VideoError::NoVideoTrack { .. }), "{err:?}");
}

#[test]
fn asking_for_ffmpeg_uses_it_for_h264_too() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.mp4");
    write_synthetic(&path, 160, 120, 10, 25.0, 1_000_000);
    let options = SourceOptions {
        decoder: VideoDecoder::Ffmpeg,
        ffmpeg_threads: 2,
        ..SourceOptions::default()
    };
    let via_ffmpeg = frames(open_source_with(&path, &options).unwrap());
    let native = frames(Mp4Source::open(&path).unwrap());
    assert_same("open_source ffmpeg", &native, &via_ffmpeg, 0);
    assert!((via_ffmpeg[9].pts_seconds - 9.0 / 25.0).abs() < 1e-9);
}

#[test]
fn sources_can_move_to_a_decode_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<Mp4Source>();
    assert_send::<FfmpegSource>();
}
