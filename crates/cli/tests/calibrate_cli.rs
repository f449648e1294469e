//! `tagtrail calibrate`: the OpenCV sample photos give a camera file OpenCV's readers accept
//! and a JSON report with every field the issue asks for; bad input (images without a board,
//! mixed resolutions, too few views, a malformed layout) is an error or warning that names the
//! file, never a panic or a silently wrong camera.

mod common;

use std::path::{Path, PathBuf};

use common::{fresh_dir, s, tagtrail, text};

use tagtrail_image::GrayImage;

/// A fresh directory for one test's files.
fn dir(name: &str) -> PathBuf {
    fresh_dir("calibrate-cli", name)
}

fn photos() -> Option<Vec<String>> {
    let d =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/opencv-chessboard-9x6");
    if !d.join("left01.jpg").exists() {
        println!("SKIPPED: {} is absent", d.display());
        return None;
    }
    let mut v: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "jpg"))
        .map(|p| p.display().to_string())
        .collect();
    v.sort();
    Some(v)
}

#[test]
fn chessboard_photos_to_camera_file_and_report() {
    let Some(photos) = photos() else { return };
    let d = dir("photos");
    let cam = d.join("camera.yml");
    let json = d.join("report.json");
    let mut args = vec![
        "calibrate",
        "chessboard",
        "--cols",
        "9",
        "--rows",
        "6",
        "--square",
        "0.025",
        "-o",
        s(&cam),
        "--json",
        s(&json),
    ];
    args.extend(photos.iter().map(|p| p.as_str()));
    let o = tagtrail(&args);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("coverage"),
        "the summary shows the coverage map"
    );
    let file = tagtrail_io::camera::read_camera(&cam, None).unwrap();
    assert_eq!((file.camera.width, file.camera.height), (640, 480));
    assert!(
        (file.camera.fx - 533.3).abs() < 3.0,
        "fx {}",
        file.camera.fx
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "camera_matrix",
        "distortion_coefficients",
        "rms",
        "views",
        "parameters",
        "frames_used",
        "frames_rejected",
        "coverage",
        "warnings",
    ] {
        assert!(r.get(key).is_some(), "report lacks `{key}`");
    }
    assert_eq!(r["frames_used"], 13);
    assert_eq!(r["views"].as_array().unwrap().len(), 13);
    assert!(
        r["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .any(|p| p["name"] == "fx" && p["sigma"].as_f64().unwrap() > 0.0)
    );
    assert!((r["rms"].as_f64().unwrap() - file.rms.unwrap()).abs() < 1e-12);
    // The second pass started from a first camera that differs, but not by much.
    let first_fx = r["first_pass"]["camera_matrix"][0][0].as_f64().unwrap();
    assert!(
        first_fx != file.camera.fx && (first_fx - file.camera.fx).abs() < 1.0,
        "first pass fx {first_fx}, final {}",
        file.camera.fx
    );
    // One pass only: no first-pass camera in the report.
    let mut one = args.clone();
    one.insert(2, "--no-refit");
    let o = tagtrail(&one);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let r1: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(r1["first_pass"].is_null());
    assert_eq!(r1["camera_matrix"][0][0].as_f64().unwrap(), first_fx);
}

#[test]
fn bad_input_names_the_file() {
    let d = dir("bad");
    // Images without a board: warned about by name, then too few views is an error.
    let blank = d.join("blank.png");
    tagtrail_io::image::save_gray_png(&blank, &GrayImage::filled(320, 240, 128)).unwrap();
    let cam = d.join("c.yml");
    let o = tagtrail(&[
        "calibrate",
        "chessboard",
        "--cols",
        "9",
        "--rows",
        "6",
        "--square",
        "0.025",
        "-o",
        s(&cam),
        s(&blank),
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("blank.png") && err.contains("at least 3 views"),
        "{err}"
    );
    assert!(!cam.exists(), "no camera is written");
    // A file that is not an image.
    let junk = d.join("junk.jpg");
    std::fs::write(&junk, b"not a jpeg").unwrap();
    let o = tagtrail(&[
        "calibrate",
        "chessboard",
        "--cols",
        "9",
        "--rows",
        "6",
        "--square",
        "0.025",
        "-o",
        s(&cam),
        s(&junk),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("junk.jpg"), "{}", text(&o.stderr));
    // A malformed layout file.
    let bad_layout = d.join("layout.toml");
    std::fs::write(&bad_layout, "name = 3\n").unwrap();
    let o = tagtrail(&[
        "calibrate",
        "board",
        "--layout",
        s(&bad_layout),
        "-o",
        s(&cam),
        s(&blank),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("layout.toml"),
        "{}",
        text(&o.stderr)
    );
    // Nonsense board sizes are refused before any image is read.
    let o = tagtrail(&[
        "calibrate",
        "chessboard",
        "--cols",
        "1",
        "--rows",
        "6",
        "--square",
        "0.025",
        "-o",
        s(&cam),
        s(&blank),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("inner corners"));
    // Mixed resolutions: the odd one out is named.
    let Some(photos) = photos() else { return };
    let img = tagtrail_io::image::load_gray(Path::new(&photos[0])).unwrap();
    let mut small = GrayImage::filled(img.width() / 2, img.height() / 2, 0);
    for y in 0..small.height() {
        for x in 0..small.width() {
            small.set_pixel(x, y, [img.get(2 * x, 2 * y)]);
        }
    }
    let half = d.join("half_size.png");
    tagtrail_io::image::save_gray_png(&half, &small).unwrap();
    let mut args = vec![
        "calibrate",
        "chessboard",
        "--cols",
        "9",
        "--rows",
        "6",
        "--square",
        "0.025",
        "-o",
        s(&cam),
    ];
    args.extend(photos.iter().take(4).map(|p| p.as_str()));
    args.push(s(&half));
    let o = tagtrail(&args);
    assert_eq!(o.status.code(), Some(2));
    let err = text(&o.stderr);
    assert!(
        err.contains("half_size.png") && err.contains("same size"),
        "{err}"
    );
}

/// A rendered hand-held sweep of the built-in arena as an H.264 video: frames are chosen
/// automatically and the focal length comes out within the 0.5%.
#[test]
fn arena_from_a_rendered_video() {
    let d = dir("video");
    let seq = Path::new(env!("CARGO_MANIFEST_DIR")).join("../render/examples/arena_sweep.toml");
    let video = d.join("sweep.mp4");
    let o = tagtrail(&[
        "render",
        "sequence",
        s(&seq),
        "-o",
        s(&d.join("frames")),
        "--video",
        s(&video),
        "--frames",
        "24",
        "--no-frames",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let cam = d.join("camera.yml");
    let json = d.join("report.json");
    let o = tagtrail(&[
        "calibrate",
        "arena",
        "--layout",
        "builtin",
        s(&video),
        "-o",
        s(&cam),
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let c = tagtrail_io::camera::read_camera(&cam, None).unwrap().camera;
    // The sweep's camera: fx 860, fy 862 (crates/render/examples/arena_sweep.toml).
    assert!(
        (c.fx - 860.0).abs() / 860.0 < 0.005 && (c.fy - 862.0).abs() / 862.0 < 0.005,
        "{c:?}"
    );
    let r: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(r["video_frames_considered"], 24);
    assert!(r["frames_used"].as_u64().unwrap() >= 3);
}
