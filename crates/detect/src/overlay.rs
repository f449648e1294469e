//! An annotated picture of the detections: outline, a dot on the TL corner (so the corner
//! order can be checked by eye), and the id; rejected quads in thin red.

use tagtrail_image::{GrayImage, RgbImage, draw};

use crate::DetectionReport;

const GREEN: [u8; 3] = [40, 230, 60];
const RED: [u8; 3] = [230, 40, 40];
const YELLOW: [u8; 3] = [255, 220, 0];

/// Draws a detection report over the image.
pub fn draw_report(img: &GrayImage, report: &DetectionReport, show_rejected: bool) -> RgbImage {
    let mut out = img.to_rgb();
    let width = (img.width().max(img.height()) as f64 / 800.0).clamp(1.0, 4.0);
    if show_rejected {
        for r in &report.rejected {
            for i in 0..4 {
                let (a, b) = (r.corners[i], r.corners[(i + 1) % 4]);
                draw::line(&mut out, (a.x, a.y), (b.x, b.y), width * 0.5, RED);
            }
        }
    }
    for d in &report.detections {
        for i in 0..4 {
            let (a, b) = (d.corners[i], d.corners[(i + 1) % 4]);
            draw::line(&mut out, (a.x, a.y), (b.x, b.y), width, GREEN);
        }
        let tl = d.corners[0];
        draw::dot(&mut out, (tl.x, tl.y), 1.5 * width, YELLOW);
        let c = d
            .corners
            .iter()
            .fold((0.0, 0.0), |s, p| (s.0 + p.x / 4.0, s.1 + p.y / 4.0));
        let scale = (width.round() as usize).max(1);
        let label = d.id.to_string();
        let w = label.len() as f64 * 6.0 * scale as f64;
        draw::text(
            &mut out,
            c.0 - w / 2.0,
            c.1 - 3.5 * scale as f64,
            scale,
            &label,
            YELLOW,
        );
    }
    out
}
