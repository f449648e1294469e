//! Interoperability with ffmpeg/ffprobe and OpenCV. These need the tools and skip loudly when
//! they are missing (`apt-get install ffmpeg`; OpenCV: `python3` with `cv2`, or set
//! `TAGTRAIL_PYTHON` to an interpreter that has it).

mod common;

use std::path::Path;
use std::process::Command;

use common::{have_tool, synthetic, write_synthetic};
use tagtrail_video::Mp4Source;

fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn probe_field(text: &str, key: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("ffprobe printed no {key}: {text}"))
        .to_string()
}

/// Every frame ffmpeg decodes, as gray.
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
    run(Command::new("ffprobe")
        .args(["-v", "error", "-select_streams", "v:0", "-show_entries"])
        .args(["frame=best_effort_timestamp_time", "-of", "csv=p=0"])
        .arg(path))
    .lines()
    .filter(|l| !l.trim().is_empty())
    .map(|l| l.trim().trim_end_matches(',').parse().unwrap())
    .collect()
}

#[test]
fn ffprobe_reads_our_file_and_ffmpeg_decodes_the_same_pixels() {
    if !have_tool("ffprobe", "ffprobe_reads_our_file")
        || !have_tool("ffmpeg", "ffprobe_reads_our_file")
    {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.mp4");
    write_synthetic(&path, 640, 480, 45, 30.0, 8_000_000);
    let text = run(Command::new("ffprobe")
        .args([
            "-v",
            "error",
            "-count_frames",
            "-select_streams",
            "v:0",
            "-show_entries",
        ])
        .args(["stream=codec_name,width,height,r_frame_rate,nb_read_frames,color_range"])
        .args(["-of", "default=nw=1"])
        .arg(&path));
    assert_eq!(probe_field(&text, "codec_name"), "h264");
    assert_eq!(probe_field(&text, "width"), "640");
    assert_eq!(probe_field(&text, "height"), "480");
    assert_eq!(probe_field(&text, "r_frame_rate"), "30/1");
    assert_eq!(probe_field(&text, "nb_read_frames"), "45");
    assert_eq!(probe_field(&text, "color_range"), "pc");
    let pts = ffprobe_pts(&path);
    assert_eq!(pts.len(), 45);
    let theirs = ffmpeg_gray(&path, 640, 480);
    for (i, frame) in Mp4Source::open(&path).unwrap().enumerate() {
        let frame = frame.unwrap();
        assert!((frame.pts_seconds - pts[i]).abs() < 1e-5, "frame {i}");
        // Both decoders are conformant, and full range needs no conversion: bit-exact.
        assert_eq!(
            frame.image.as_bytes(),
            &theirs[i][..],
            "frame {i} differs from ffmpeg's"
        );
    }
}

#[test]
fn we_read_ffmpeg_high_profile_b_frames_like_ffprobe() {
    if !have_tool("ffmpeg", "we_read_ffmpeg_high_profile_b_frames")
        || !have_tool("ffprobe", "we_read_ffmpeg_high_profile_b_frames")
    {
        return;
    }
    let (w, h) = (320usize, 240usize);
    let dir = tempfile::tempdir().unwrap();
    let raw = dir.path().join("frames.gray");
    let frames: Vec<u8> = (0..75)
        .flat_map(|i| synthetic(w, h, i).into_vec())
        .collect();
    std::fs::write(&raw, frames).unwrap();
    let encoded = dir.path().join("phone_like.mov");
    // What a phone writes: High profile, B-frames, video-range 4:2:0, MOV, 1 s GOP.
    let status = Command::new("ffmpeg")
        .args([
            "-v", "error", "-f", "rawvideo", "-pix_fmt", "gray", "-s", "320x240",
        ])
        .args(["-r", "30", "-i"])
        .arg(&raw)
        .args([
            "-c:v",
            "libx264",
            "-profile:v",
            "high",
            "-bf",
            "2",
            "-g",
            "30",
        ])
        .args(["-pix_fmt", "yuv420p", "-color_range", "tv", "-crf", "14"])
        .arg(&encoded)
        .status()
        .unwrap();
    if !status.success() {
        eprintln!(
            "\n*** SKIPPED we_read_ffmpeg_high_profile_b_frames: this ffmpeg has no libx264 ***\n"
        );
        return;
    }
    // A stream copy cut at 0.5 s adds an edit list that starts inside a GOP.
    let trimmed = dir.path().join("trimmed.mp4");
    run(Command::new("ffmpeg")
        .args(["-v", "error", "-ss", "0.5", "-i"])
        .arg(&encoded)
        .args(["-c", "copy"])
        .arg(&trimmed));
    for path in [&encoded, &trimmed] {
        let pts = ffprobe_pts(path);
        let theirs = ffmpeg_gray(path, w, h);
        let ours: Vec<_> = Mp4Source::open(path).unwrap().map(Result::unwrap).collect();
        assert_eq!(ours.len(), pts.len(), "{}: frame count", path.display());
        for (i, frame) in ours.iter().enumerate() {
            assert_eq!(frame.index, i as u64);
            assert!(
                (frame.pts_seconds - pts[i]).abs() < 1e-4,
                "{} frame {i}: ours {} s, ffprobe {} s",
                path.display(),
                frame.pts_seconds,
                pts[i]
            );
            let worst = frame
                .image
                .as_bytes()
                .iter()
                .zip(&theirs[i])
                .map(|(&a, &b)| a.abs_diff(b))
                .max()
                .unwrap();
            assert!(
                worst <= 2,
                "{} frame {i}: gray differs from ffmpeg's by {worst}",
                path.display()
            );
        }
    }
}

#[test]
fn opencv_reads_our_file() {
    let python = std::env::var("TAGTRAIL_PYTHON").unwrap_or_else(|_| "python3".into());
    let has_cv2 = Command::new(&python)
        .args(["-c", "import cv2"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_cv2 {
        eprintln!(
            "\n*** SKIPPED opencv_reads_our_file: `{python}` has no cv2 (set TAGTRAIL_PYTHON) ***\n"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("ours.mp4");
    write_synthetic(&path, 640, 480, 30, 30.0, 8_000_000);
    let script = r#"
import sys, cv2
cap = cv2.VideoCapture(sys.argv[1])
n, first = 0, None
while True:
    ok, frame = cap.read()
    if not ok:
        break
    if n == 0:
        first = cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY)
    n += 1
print(n, cap.get(cv2.CAP_PROP_FPS), int(first[100, 100]), int(first[300, 500]))
"#;
    let out = run(Command::new(&python).args(["-c", script]).arg(&path));
    let fields: Vec<f64> = out.split_whitespace().map(|v| v.parse().unwrap()).collect();
    assert_eq!(fields[0], 30.0, "OpenCV frame count");
    assert_eq!(fields[1], 30.0, "OpenCV fps");
    let ours = Mp4Source::open(&path)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .image;
    assert!((ours.get(100, 100) as f64 - fields[2]).abs() <= 2.0);
    assert!((ours.get(500, 300) as f64 - fields[3]).abs() <= 2.0);
}
