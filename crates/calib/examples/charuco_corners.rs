//! Dumps, for each image, the detected markers and the interpolated ChArUco corners as JSON,
//! for the corner-by-corner comparison with OpenCV in `bench/charuco_tutorial.py`:
//!   cargo run --release -p tagtrail-calib --example charuco_corners -- [OPTIONS] LAYOUT.toml IMAGE...
//! Options (analysis): `--sigma S` pre-smoothing, `--fraction F` window fraction, `--half H`
//! largest half window, `--eps E` stopping movement, `--opencv` OpenCV's window and no
//! smoothing (`CharucoConfig::opencv`; options after it still apply).

use tagtrail_calib::{CharucoConfig, MarkerObservation, interpolate_corners};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_markers::{Dictionary, Layout};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = CharucoConfig::default();
    while args.first().is_some_and(|a| a.starts_with("--")) {
        let flag = args.remove(0);
        if flag == "--opencv" {
            config = CharucoConfig::opencv();
            continue;
        }
        let v: f64 = args.remove(0).parse().expect("number");
        match flag.as_str() {
            "--sigma" => config.subpix.presmooth_sigma = v,
            "--fraction" => config.window_fraction = v,
            "--half" => config.subpix.half_window = v as usize,
            "--eps" => config.subpix.epsilon = v,
            _ => panic!("unknown option {flag}"),
        }
    }
    if args.len() < 2 {
        eprintln!("usage: charuco_corners [OPTIONS] LAYOUT.toml IMAGE...");
        std::process::exit(2);
    }
    let layout =
        Layout::from_toml_str(&std::fs::read_to_string(&args[0]).expect("layout")).expect("toml");
    let spec = layout.charuco.clone().expect("[charuco] table");
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined(&layout.dictionary).expect("dictionary")],
    )
    .expect("detector");
    let mut out = vec![];
    for path in &args[1..] {
        let img = tagtrail_io::image::load_gray(std::path::Path::new(path)).expect("image");
        let markers: Vec<MarkerObservation> = detector
            .detect(&img)
            .iter()
            .map(|d| MarkerObservation {
                id: d.id,
                corners: d.corners,
            })
            .collect();
        let corners = interpolate_corners(&img, &spec, &markers, &config);
        out.push(serde_json::json!({
            "image": path,
            "markers": markers.iter().map(|m| serde_json::json!({
                "id": m.id,
                "corners": m.corners.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
            "corners": corners.iter().map(|c| serde_json::json!({
                "id": c.id, "x": c.image.x, "y": c.image.y,
            })).collect::<Vec<_>>(),
        }));
    }
    println!("{}", serde_json::to_string_pretty(&out).unwrap());
}
