use tagtrail_detect::{DetectConfig, Detector, decode::sample_cells};
use tagtrail_markers::Dictionary;
fn main() {
    let path = std::env::args().nth(1).unwrap();
    let dict = std::env::args().nth(2).unwrap();
    let img = tagtrail_io::image::load_gray(std::path::Path::new(&path)).unwrap();
    let d = Dictionary::predefined(&dict).unwrap();
    let det = Detector::new(DetectConfig::default(), vec![d.clone()]).unwrap();
    let r = det.detect_report(&img);
    println!("detections {:?}", r.detections);
    for rej in &r.rejected {
        let cells = sample_cells(&img, &rej.corners, d.marker_size() + 2).unwrap();
        println!("{:?} {:?}", rej.reason, rej.corners);
        let m = d.marker_size() + 2;
        for row in 0..m {
            println!(
                "  {:?}",
                cells[row * m..(row + 1) * m]
                    .iter()
                    .map(|v| *v as i32)
                    .collect::<Vec<_>>()
            );
        }
    }
}
