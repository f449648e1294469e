//! For a rendered set (`render_chessboard_set DIR SEED`), prints per view the true image
//! positions of the inner corners and the ones `find_chessboard` finds, as JSON (analysis of
//! the corner errors behind the synthetic model-difference figure):
//!   cargo run --release -p tagtrail-calib --example synth_corners -- DIR SEED [SIGMA]

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use tagtrail_calib::{ChessboardConfig, find_chessboard};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::path::PathBuf::from(&args[0]);
    let seed: u64 = args[1].parse().expect("seed");
    let mut config = ChessboardConfig::default();
    if let Some(s) = args.get(2) {
        config.subpix.presmooth_sigma = s.parse().expect("sigma");
    }
    let cam = synthetic::true_camera();
    let corners = synthetic::inner_corners();
    let mut out = vec![];
    for (k, pose) in synthetic::view_poses(20, seed).iter().enumerate() {
        let img = tagtrail_io::image::load_gray(&dir.join(format!("view{k:02}.png"))).expect("png");
        let t_camera_world = pose.inverse();
        let truth: Vec<[f64; 2]> = corners
            .iter()
            .map(|p| {
                let q = cam.project(&(t_camera_world * p)).expect("visible");
                [q.x, q.y]
            })
            .collect();
        let found = find_chessboard(&img, synthetic::COLS, synthetic::ROWS, &config)
            .expect("search")
            .map(|b| b.corners.iter().map(|q| [q.x, q.y]).collect::<Vec<_>>());
        out.push(serde_json::json!({"view": k, "truth": truth, "ours": found}));
    }
    println!("{}", serde_json::to_string(&out).unwrap());
}
