//! Corner error against the renderer's truth on rendered sets (`render_chessboard_set DIR
//! SEED`), per set: mean, RMS and largest distance and the mean error vector, with the default
//! refinement or, with `--gradient`, the pre-smoothed `cornerSubPix` method alone:
//!   cargo run --release -p tagtrail-calib --example corner_error -- [--gradient] DIR SEED [DIR SEED...]

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use tagtrail_calib::{ChessboardConfig, SubpixMethod, find_chessboard};

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = ChessboardConfig::default();
    if let Some(k) = args.iter().position(|a| a == "--gradient") {
        args.remove(k);
        config.subpix.method = SubpixMethod::Gradient;
    }
    if args.is_empty() || !args.len().is_multiple_of(2) {
        eprintln!("usage: corner_error [--gradient] DIR SEED [DIR SEED...]");
        std::process::exit(2);
    }
    let cam = synthetic::true_camera();
    let corners = synthetic::inner_corners();
    for a in args.chunks(2) {
        let dir = std::path::PathBuf::from(&a[0]);
        let seed: u64 = a[1].parse().expect("seed");
        let (mut errs, mut bias) = (vec![], [0.0, 0.0]);
        for (k, pose) in synthetic::view_poses(20, seed).iter().enumerate() {
            let img =
                tagtrail_io::image::load_gray(&dir.join(format!("view{k:02}.png"))).expect("png");
            let board = find_chessboard(&img, synthetic::COLS, synthetic::ROWS, &config)
                .expect("search")
                .unwrap_or_else(|| panic!("no board in view {k}"));
            let t_camera_world = pose.inverse();
            for (p, q) in corners.iter().zip(&board.corners) {
                let d = q - cam.project(&(t_camera_world * p)).expect("visible");
                bias[0] += d.x;
                bias[1] += d.y;
                errs.push(d.norm());
            }
        }
        let n = errs.len() as f64;
        println!(
            "seed {seed}: mean {:.5} rms {:.5} max {:.4} px, mean error vector ({:.5}, {:.5})",
            errs.iter().sum::<f64>() / n,
            (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
            errs.iter().cloned().fold(0.0, f64::max),
            bias[0] / n,
            bias[1] / n
        );
    }
}
