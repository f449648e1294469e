//! `tagtrail localize` and `tagtrail track` on small rendered videos: the trace against the
//! renderer's robot truth, every output file, and the bad inputs of the contract (truncated
//! video, camera for another resolution, arena never seen, robot id clashing with the arena).

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use common::{fresh_dir, s, tagtrail, text};
use tagtrail_io::trace::{LengthUnit, read_trace};

const CAMERA: &str = r#"
width = 960
height = 540
fx = 760.0
fy = 760.0
cx = 480.6
cy = 269.1
distortion = { model = "brown_conrady", k1 = 0.09, k2 = -0.21, p1 = 0.0004, p2 = -0.0003, k3 = 0.09 }
"#;

const FLOOR: &str = r#"
[[scene.plane]]
name = "floor"
t_world_plane = { rvec = [0, 0, 0], tvec = [0, 0, 0] }
texture = { kind = "layout", layout = "builtin" }
"#;

fn tripod_toml() -> String {
    format!(
        "fps = 10\nframes = 12\n[scene]\nseed = 4\nt_world_camera = {{ eye = [0.95, -0.7, 1.5], target = [0.9, 0.8, 0.0] }}\n[scene.camera]{CAMERA}[scene.degradations]\nnoise_sigma = 1.0\n{FLOOR}\n[motion]\nkind = \"tripod\"\nbranches = [0, 1]\nspeed = 0.3\nstart = 0.5\n"
    )
}

fn sweep_toml() -> String {
    format!(
        "fps = 10\nframes = 24\n[scene]\nseed = 5\nt_world_camera = {{ eye = [0.9, -1.0, 1.5], target = [0.9, 0.9, 0.0] }}\n[scene.camera]{CAMERA}[scene.degradations]\nnoise_sigma = 1.0\n{FLOOR}\n[motion]\nkind = \"sweep\"\ntarget = [0.9144, 0.9144, 0.0]\ndistance = [1.5, 2.4]\nelevation = [0.7, 1.3]\nturns = 0.75\nseed = 3\n"
    )
}

const CAMERA_YML: &str = "%YAML:1.0\n---\nimage_width: 960\nimage_height: 540\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n   data: [ 760., 0., 480.6, 0., 760., 269.1, 0., 0., 1. ]\ndistortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n   data: [ 0.09, -0.21, 0.0004, -0.0003, 0.09 ]\n";

/// Renders a sequence once per test binary: (video, truth.jsonl).
fn render(name: &str, toml: String) -> (PathBuf, PathBuf) {
    let dir = fresh_dir("localize_cli", name);
    let spec = dir.join("seq.toml");
    std::fs::write(&spec, toml).unwrap();
    let video = dir.join("video.mp4");
    let out = tagtrail(&[
        "render",
        "sequence",
        s(&spec),
        "-o",
        s(&dir),
        "--jsonl",
        "--no-frames",
        "--video",
        s(&video),
        "--parallel",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    (video, dir.join("truth.jsonl"))
}

fn tripod() -> &'static (PathBuf, PathBuf) {
    static T: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    T.get_or_init(|| render("tripod", tripod_toml()))
}

/// Robot truth per frame: (x, y, heading) in metres and radians.
fn truth(path: &Path) -> Vec<(f64, f64, f64)> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            let r = &v["robot"]["t_world_robot"];
            let t: Vec<f64> = r["tvec"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            let rv: Vec<f64> = r["rvec"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            // Rotation about z only: the heading is the rotation vector's z.
            (t[0], t[1], rv[2])
        })
        .collect()
}

fn max_errors(trace: &Path, truth: &[(f64, f64, f64)]) -> (usize, f64, f64) {
    let t = read_trace(trace, LengthUnit::Cm).unwrap();
    let mut pos: f64 = 0.0;
    let mut head: f64 = 0.0;
    for r in &t.rows {
        let (x, y, h) = truth[r.frame as usize];
        pos = pos.max(((r.x - x).powi(2) + (r.y - y).powi(2)).sqrt());
        let d = (r.heading - h).rem_euclid(std::f64::consts::TAU);
        head = head.max(d.min(std::f64::consts::TAU - d));
    }
    (t.rows.len(), pos, head)
}

#[test]
fn localize_writes_an_accurate_trace_and_every_output() {
    let (video, truth_path) = tripod();
    let dir = fresh_dir("localize_cli", "outputs");
    let cam = dir.join("camera.yml");
    std::fs::write(&cam, CAMERA_YML).unwrap();
    let (trace, json, csv, draw) = (
        dir.join("trace.csv"),
        dir.join("trace.json"),
        dir.join("frames.csv"),
        dir.join("annotated.mp4"),
    );
    let out = tagtrail(&[
        "localize",
        "--arena",
        "builtin",
        "--camera",
        s(&cam),
        "--fixed-camera",
        "--video",
        s(video),
        "-o",
        s(&trace),
        "--json",
        s(&json),
        "--csv",
        s(&csv),
        "--draw",
        s(&draw),
        "--smooth",
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let (rows, pos, head) = max_errors(&trace, &truth(truth_path));
    eprintln!(
        "rows {rows} max position error {:.4} cm, heading {:.4} deg",
        pos * 100.0,
        head.to_degrees()
    );
    assert_eq!(rows, 12);
    assert!(pos < 0.0003 && head.to_degrees() < 0.2, "{pos} {head}");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["records"].as_array().unwrap().len(), 12);
    assert_eq!(doc["periods"].as_array().unwrap().len(), 1);
    assert!(doc["records"][3]["smoothed"]["x"].is_number());
    let lines = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(lines.lines().count(), 13);
    assert!(lines.lines().nth(1).unwrap().contains(",ok,"));
    let annotated = tagtrail_video::Mp4Source::open(&draw).unwrap().count();
    assert_eq!(annotated, 12);
}

#[test]
fn truncated_video_keeps_the_frames_before_the_break() {
    let (video, truth_path) = tripod();
    let dir = fresh_dir("localize_cli", "truncated");
    let bytes = std::fs::read(video).unwrap();
    let cut = dir.join("cut.mp4");
    std::fs::write(&cut, &bytes[..bytes.len() * 6 / 10]).unwrap();
    let cam = dir.join("camera.yml");
    std::fs::write(&cam, CAMERA_YML).unwrap();
    let trace = dir.join("trace.csv");
    let out = tagtrail(&[
        "localize",
        "--arena",
        "builtin",
        "--camera",
        s(&cam),
        "--video",
        s(&cut),
        "-o",
        s(&trace),
        "--quiet",
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("broke after") && err.contains("truncated"),
        "{err}"
    );
    let (rows, pos, _) = max_errors(&trace, &truth(truth_path));
    assert!(rows > 0 && rows < 12, "{rows}");
    assert!(pos < 0.0003);
}

#[test]
fn camera_for_another_resolution_is_an_error() {
    let (video, _) = tripod();
    let dir = fresh_dir("localize_cli", "resolution");
    let cam = dir.join("camera.yml");
    std::fs::write(
        &cam,
        CAMERA_YML.replace("960", "1920").replace("540", "1080"),
    )
    .unwrap();
    let out = tagtrail(&[
        "localize",
        "--arena",
        "builtin",
        "--camera",
        s(&cam),
        "--video",
        s(video),
        "-o",
        s(&dir.join("t.csv")),
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("camera.yml") && err.contains("960") && err.contains("1920"),
        "{err}"
    );
}

const OTHER_ARENA: &str = r#"
name = "somewhere else"
dictionary = "DICT_6X6_250"
size = [1.0, 1.0]
[[marker]]
id = 7
side = 0.1
center = [0.5, 0.5]
[robot]
dictionary = "DICT_7X7_50"
id = 0
side = 0.09
height = 0.105
"#;

#[test]
fn arena_never_seen_and_robot_clash_are_clear_errors() {
    let (video, _) = tripod();
    let dir = fresh_dir("localize_cli", "arena");
    let cam = dir.join("camera.yml");
    std::fs::write(&cam, CAMERA_YML).unwrap();
    let other = dir.join("other.toml");
    std::fs::write(&other, OTHER_ARENA).unwrap();
    let out = tagtrail(&[
        "localize",
        "--arena",
        s(&other),
        "--camera",
        s(&cam),
        "--video",
        s(video),
        "-o",
        s(&dir.join("t.csv")),
        "--quiet",
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("never seen") && err.contains("12 frames") && err.contains("DICT_6X6_250"),
        "{err}"
    );

    let clash = dir.join("clash.toml");
    std::fs::write(
        &clash,
        OTHER_ARENA.replace(
            "dictionary = \"DICT_7X7_50\"\nid = 0",
            "dictionary = \"DICT_6X6_250\"\nid = 7",
        ),
    )
    .unwrap();
    let out = tagtrail(&[
        "localize",
        "--arena",
        s(&clash),
        "--camera",
        s(&cam),
        "--video",
        s(video),
        "-o",
        s(&dir.join("t.csv")),
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("clash.toml") && err.contains("also an arena marker"),
        "{err}"
    );
}

#[test]
fn track_calibrates_from_a_pan_then_localizes() {
    let (video, truth_path) = tripod();
    let (pan, _) = render("pan", sweep_toml());
    let dir = fresh_dir("localize_cli", "track");
    let trace = dir.join("trace.csv");
    let cam = dir.join("camera.yml");
    let out = tagtrail(&[
        "track",
        "--arena",
        "builtin",
        "--calibration-video",
        s(&pan),
        "--save-camera",
        s(&cam),
        "--video",
        s(video),
        "-o",
        s(&trace),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert!(cam.exists());
    let (rows, pos, head) = max_errors(&trace, &truth(truth_path));
    eprintln!(
        "track: rows {rows} max position error {:.4} cm, heading {:.4} deg",
        pos * 100.0,
        head.to_degrees()
    );
    assert_eq!(rows, 12);
    assert!(pos < 0.001 && head.to_degrees() < 0.2, "{pos} {head}");

    // A tripod video alone cannot calibrate itself: the error says so and what to do.
    let out = tagtrail(&[
        "track",
        "--arena",
        "builtin",
        "--video",
        s(video),
        "-o",
        s(&trace),
        "--quiet",
    ]);
    let err = text(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("--calibration-video"), "{err}");
}

#[test]
fn localize_reads_an_image_folder() {
    let dir = fresh_dir("localize_cli", "images");
    let spec = dir.join("seq.toml");
    std::fs::write(&spec, tripod_toml().replace("frames = 12", "frames = 3")).unwrap();
    let frames = dir.join("frames");
    let out = tagtrail(&[
        "render",
        "sequence",
        s(&spec),
        "-o",
        s(&frames),
        "--jsonl",
        "--parallel",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    // The truth file sits in the folder; only images are frames.
    let cam = dir.join("camera.yml");
    std::fs::write(&cam, CAMERA_YML).unwrap();
    let trace = dir.join("trace.csv");
    let out = tagtrail(&[
        "localize",
        "--arena",
        "builtin",
        "--camera",
        s(&cam),
        "--images",
        s(&frames),
        "--fps",
        "10",
        "-o",
        s(&trace),
        "--quiet",
    ]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let (rows, pos, _) = max_errors(&trace, &truth(&frames.join("truth.jsonl")));
    assert_eq!(rows, 3);
    assert!(pos < 0.0003, "{pos}");
    let t = read_trace(&trace, LengthUnit::Cm).unwrap();
    assert!((t.rows[2].t - 0.2).abs() < 1e-9);
}
