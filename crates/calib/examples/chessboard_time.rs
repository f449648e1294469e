//! Detection time per image, the minimum over REPS runs of `find_chessboard` (sub-pixel
//! refinement included), for the side-by-side timing with OpenCV in `bench/calib_time.py`:
//!   cargo run --release -p tagtrail-calib --example chessboard_time -- COLS ROWS REPS IMAGES...
//! Prints one line per image: `name min_ms corners`.

use tagtrail_calib::{ChessboardConfig, find_chessboard};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 4 {
        eprintln!("usage: chessboard_time COLS ROWS REPS IMAGES...");
        std::process::exit(2);
    }
    let (cols, rows): (usize, usize) = (args[0].parse().unwrap(), args[1].parse().unwrap());
    let reps: usize = args[2].parse().unwrap();
    let config = ChessboardConfig::default();
    for path in &args[3..] {
        let img = tagtrail_io::image::load_gray(std::path::Path::new(path)).expect("image");
        let mut best = f64::INFINITY;
        let mut found = 0;
        for _ in 0..reps.max(1) {
            let t = std::time::Instant::now();
            let b = find_chessboard(&img, cols, rows, &config).expect("search");
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            found = b.map_or(0, |b| b.corners.len());
        }
        println!("{path} {best:.4} {found}");
    }
}
