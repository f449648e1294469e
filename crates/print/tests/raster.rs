//! Raster output: a single marker at whole pixels per cell is OpenCV's image exactly; a
//! ChArUco board has its black squares where the layout says; the arena shows the track
//! black and the paper white.

mod common;

use common::*;
use tagtrail_markers::layout::TrackElement;
use tagtrail_markers::{Dictionary, marker_image};
use tagtrail_print::units::{M_PER_INCH, mm};
use tagtrail_print::*;

#[test]
fn single_marker_equals_marker_image() {
    for (dict, id, px_per_cell) in [
        ("DICT_4X4_50", 7, 10),
        ("DICT_6X6_250", 23, 25),
        ("DICT_APRILTAG_36h11", 100, 3),
        ("DICT_ARUCO_ORIGINAL", 1023, 1),
        ("DICT_7X7_1000", 999, 7),
    ] {
        let d = Dictionary::predefined(dict).unwrap();
        for border in [1, 2] {
            let n = d.marker_size() + 2 * border;
            let px = n * px_per_cell;
            // A 20 mm marker drawn at the DPI that gives `px` pixels across it.
            let side = mm(20.0);
            let dpi = px as f64 / (side / M_PER_INCH);
            let art = single_marker(
                &d,
                &SingleMarker {
                    id,
                    side,
                    border_bits: border,
                    quiet: Some(0.0),
                    caption: false,
                },
            )
            .unwrap();
            let img = rasterize(
                &art,
                &RasterOptions {
                    dpi,
                    supersample: 4,
                },
            )
            .unwrap();
            assert_eq!(
                img,
                marker_image(&d, id, px, border).unwrap(),
                "{dict} id {id} border {border} {px} px"
            );
        }
    }
}

#[test]
fn charuco_squares_are_where_the_layout_says() {
    for legacy in [false, true] {
        let art = charuco(legacy);
        let dpi = 100.0;
        let img = rasterize(
            &art,
            &RasterOptions {
                dpi,
                supersample: 2,
            },
        )
        .unwrap();
        let pitch = M_PER_INCH / dpi;
        let top = art.size()[1];
        let px = |x: f64, y: f64| img.get((x / pitch) as usize, ((top - y) / pitch) as usize);
        let c = art.layout().charuco.clone().unwrap();
        let blacks = c.black_squares();
        assert_eq!(blacks.len(), 10);
        for sq in &blacks {
            // Inside each black square, away from its edges: black.
            for (u, v) in [(0.2, 0.2), (0.5, 0.5), (0.8, 0.3)] {
                assert_eq!(
                    px(sq.min.x + u * sq.side, sq.min.y + v * sq.side),
                    0,
                    "legacy {legacy}"
                );
            }
        }
        // The white squares: their corners (outside the marker) are white.
        for m in art.layout().placed_markers() {
            let h = c.square / 2.0 - 0.002;
            for (dx, dy) in [(-h, -h), (h, h), (-h, h), (h, -h)] {
                assert_eq!(
                    px(m.center.x + dx, m.center.y + dy),
                    255,
                    "legacy {legacy} marker {}",
                    m.id
                );
            }
        }
        // The top-left square is white in the legacy pattern with an even number of rows.
        let tl = px(c.origin[0] + 0.002, c.origin[1] + 4.0 * c.square - 0.002);
        assert_eq!(tl, if legacy { 255 } else { 0 }, "legacy {legacy}");
    }
}

#[test]
fn arena_at_low_dpi_shows_track_and_paper() {
    let art = arena();
    let dpi = 20.0;
    let img = rasterize(
        &art,
        &RasterOptions {
            dpi,
            supersample: 4,
        },
    )
    .unwrap();
    let pitch = M_PER_INCH / dpi;
    assert_eq!(img.width(), (1.8288 / pitch).round() as usize);
    let top = art.size()[1];
    let px = |x: f64, y: f64| img.get((x / pitch) as usize, ((top - y) / pitch) as usize);
    // On the centre line of every straight piece: black (the 2 cm line is 15.7 px wide).
    let track = art.layout().track.clone().unwrap();
    let mut on = 0;
    for p in &track.paths {
        for e in &p.elements {
            if let TrackElement::Line(pts) = e {
                for w in pts.windows(2) {
                    let mid = [(w[0][0] + w[1][0]) / 2.0, (w[0][1] + w[1][1]) / 2.0];
                    assert_eq!(px(mid[0], mid[1]), 0, "track at {mid:?}");
                    on += 1;
                }
            }
        }
    }
    assert!(on > 15);
    // Paper: the middle of the grid's cells and the corners of the floor.
    for (x, y) in [
        (0.45, 1.10),
        (0.75, 1.40),
        (1.0, 0.8),
        (0.9, 1.7),
        (0.15, 0.9),
    ] {
        assert_eq!(px(x, y), 255, "paper at ({x}, {y})");
    }
    // The arc of the loop (centre (1.50, 1.10), radius 0.15) is black on its right.
    assert_eq!(px(1.65, 1.10), 0);
    // An edge pixel is gray: the supersampling anti-aliases.
    assert!(img.as_bytes().iter().any(|&v| v > 0 && v < 255));
}

#[test]
fn cut_marks_are_drawn_and_sizes_are_checked() {
    let page = &sheet()[0];
    let img = rasterize(
        page,
        &RasterOptions {
            dpi: 300.0,
            supersample: 4,
        },
    )
    .unwrap();
    assert_eq!((img.width(), img.height()), (2480, 3508));
    let Annotation::Line { from, .. } = page
        .annotations()
        .iter()
        .find(|a| matches!(a, Annotation::Line { .. }))
        .unwrap()
    else {
        unreachable!()
    };
    let pitch = M_PER_INCH / 300.0;
    let v = img.get(
        (from[0] / pitch) as usize,
        ((page.size()[1] - from[1]) / pitch) as usize,
    );
    assert!(
        v < 200,
        "0.1 mm mark at 300 dpi (1.2 px) darkens its pixel: {v}"
    );
    assert!(matches!(
        rasterize(
            &arena(),
            &RasterOptions {
                dpi: 600.0,
                supersample: 1
            }
        ),
        Err(PrintError::TooManyPixels { .. })
    ));
    assert!(
        rasterize(
            page,
            &RasterOptions {
                dpi: f64::NAN,
                supersample: 1
            }
        )
        .is_err()
    );
    assert!(
        rasterize(
            page,
            &RasterOptions {
                dpi: 10.0,
                supersample: 0
            }
        )
        .is_err()
    );
}
