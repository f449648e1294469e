//! Renders the synthetic calibration set of `tests/synthetic.rs` (20 views of a 9x6 chessboard
//! through a known distorted camera) as PNGs plus `truth.json` (the camera), for the side-by-side
//! comparison with OpenCV in `bench/calib.sh`:
//!   cargo run --release -p tagtrail-calib --example render_chessboard_set -- OUT_DIR [SEED]

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use std::path::PathBuf;

fn main() {
    let mut args = std::env::args().skip(1);
    let Some(out) = args.next().map(PathBuf::from) else {
        eprintln!("usage: render_chessboard_set OUT_DIR [SEED]");
        std::process::exit(2);
    };
    let seed: u64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(8);
    std::fs::create_dir_all(&out).expect("output directory");
    for (k, pose) in synthetic::view_poses(20, seed).iter().enumerate() {
        let img = synthetic::render_view(pose, k as u64);
        let path = out.join(format!("view{k:02}.png"));
        tagtrail_io::image::save_gray_png(&path, &img).expect("write png");
    }
    let c = synthetic::true_camera();
    let truth = serde_json::json!({
        "width": c.width, "height": c.height, "fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy,
        "distortion": c.distortion.coefficients(),
        "cols": synthetic::COLS, "rows": synthetic::ROWS, "square": synthetic::SQUARE, "seed": seed,
    });
    std::fs::write(
        out.join("truth.json"),
        serde_json::to_string_pretty(&truth).unwrap(),
    )
    .expect("write truth");
    println!("wrote 20 views and truth.json to {}", out.display());
}
