//! Chessboard detection on OpenCV's 13 real `left*.jpg` photos (9x6 inner corners).

use std::path::PathBuf;
use std::time::Instant;

use tagtrail_calib::{ChessboardConfig, find_chessboard};

fn data_dir() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/opencv-chessboard-9x6");
    if d.join("left01.jpg").exists() {
        Some(d)
    } else {
        None
    }
}

#[test]
fn finds_all_13_boards() {
    let Some(dir) = data_dir() else {
        println!("SKIPPED: /work/shared/data/opencv-chessboard-9x6 is absent");
        return;
    };
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension().is_some_and(|x| x == "jpg")).then_some(p)
        })
        .collect();
    names.sort();
    assert_eq!(names.len(), 13);
    let mut total = 0.0;
    for p in &names {
        let img = tagtrail_io::image::load_gray(p).unwrap();
        let t = Instant::now();
        let b = find_chessboard(&img, 9, 6, &ChessboardConfig::default()).unwrap();
        let dt = t.elapsed().as_secs_f64();
        total += dt;
        let b = b.unwrap_or_else(|| panic!("no board in {}", p.display()));
        println!(
            "{}: corner0 ({:.2}, {:.2}) spacing {:.1} px, window {}, {:.2} ms",
            p.file_name().unwrap().to_string_lossy(),
            b.corners[0].x,
            b.corners[0].y,
            b.min_spacing,
            b.subpix_half_window,
            dt * 1e3
        );
        assert_eq!(b.corners.len(), 54);
    }
    println!("mean {:.2} ms per photo", total / 13.0 * 1e3);
}
