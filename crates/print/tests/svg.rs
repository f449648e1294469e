//! SVG output: the declared physical size is the artwork's, and reading the emitted marker
//! paths back gives exactly the marker's cells, for upright and turned markers.

mod common;

use common::*;
use tagtrail_markers::{Dictionary, marker_cells};
use tagtrail_print::*;

fn assert_declared_size(svg: &str, size: [f64; 2]) {
    let (w_mm, h_mm) = (size[0] * 1000.0, size[1] * 1000.0);
    let w = attr(svg, "<svg", "width");
    let h = attr(svg, "<svg", "height");
    assert!(w.ends_with("mm") && h.ends_with("mm"), "{w} {h}");
    let w: f64 = w.trim_end_matches("mm").parse().unwrap();
    let h: f64 = h.trim_end_matches("mm").parse().unwrap();
    assert!(
        (w - w_mm).abs() <= 1e-6 && (h - h_mm).abs() <= 1e-6,
        "{w} x {h} mm, want {w_mm} x {h_mm}"
    );
    let vb: Vec<f64> = attr(svg, "<svg", "viewBox")
        .split(' ')
        .map(|s| s.parse().unwrap())
        .collect();
    assert_eq!(&vb[..2], &[0.0, 0.0]);
    assert!(
        (vb[2] - w_mm).abs() <= 1e-6 && (vb[3] - h_mm).abs() <= 1e-6,
        "viewBox {vb:?}"
    );
}

#[test]
fn declared_size_is_the_layout_size() {
    let mut arts = vec![
        single("DICT_6X6_250", 23, 50.0, false),
        single("DICT_APRILTAG_36h11", 586, 33.3, true),
        grid(),
        charuco(false),
        arena(),
    ];
    arts.extend(sheet());
    for art in &arts {
        assert_declared_size(&svg(art).unwrap(), art.size());
    }
}

/// Every marker path of an SVG, read back: the cell centres inside the even-odd path are
/// exactly the black cells of the marker, and the path has few subpaths.
fn check_markers(art: &Artwork) -> usize {
    let text = svg(art).unwrap();
    let page_h = art.size()[1] * 1000.0;
    let dict = art.dictionary();
    let border = art.layout().border_bits;
    let n = dict.marker_size() + 2 * border;
    let mut checked = 0;
    for m in art.layout().placed_markers() {
        let tag = format!("<path id=\"marker-{}\"", m.id);
        assert_eq!(attr(&text, &tag, "fill-rule"), "evenodd");
        let polys = polygons(attr(&text, &tag, "d"));
        assert!(
            polys.len() <= 1 + n * n / 3,
            "{} subpaths for marker {}",
            polys.len(),
            m.id
        );
        let cells = marker_cells(dict, m.id, border).unwrap();
        let [tl, tr, _, bl] = m.corners;
        for row in 0..n {
            for col in 0..n {
                let (u, v) = ((col as f64 + 0.5) / n as f64, (row as f64 + 0.5) / n as f64);
                let p = tl + (tr - tl) * u + (bl - tl) * v;
                let q = [p.x * 1000.0, page_h - p.y * 1000.0];
                assert_eq!(
                    !even_odd(&polys, q),
                    cells[row * n + col],
                    "marker {} cell {row},{col}",
                    m.id
                );
                checked += 1;
            }
        }
        // Just outside the marker is not black.
        let c = tagtrail_geometry::nalgebra::Point3::new(m.center.x, m.center.y, 0.0);
        let out = tl + (tl - c) * 0.01;
        assert!(!even_odd(&polys, [out.x * 1000.0, page_h - out.y * 1000.0]));
    }
    checked
}

#[test]
fn marker_paths_read_back_as_the_cells() {
    for dict in [
        "DICT_4X4_50",
        "DICT_5X5_1000",
        "DICT_7X7_1000",
        "DICT_APRILTAG_16h5",
        "DICT_ARUCO_MIP_36h12",
    ] {
        let d = Dictionary::predefined(dict).unwrap();
        for id in [0, d.len() - 1] {
            assert!(check_markers(&single(dict, id, 20.0, true)) > 0);
        }
    }
    // The arena's markers are turned by 0, 90, 180 and 270 degrees.
    assert_eq!(check_markers(&arena()), 28 * 49);
    assert_eq!(check_markers(&grid()), 12 * 64);
    assert_eq!(check_markers(&charuco(true)), 10 * 36);
}

#[test]
fn chessboard_and_track_are_drawn() {
    let art = charuco(false);
    let text = svg(&art).unwrap();
    let polys = polygons(attr(&text, "<path id=\"chessboard\"", "d"));
    assert_eq!(polys.len(), 10, "5x4 board: 10 black squares");
    let text = svg(&arena()).unwrap();
    let track = text.matches("class=\"track\"").count();
    assert_eq!(track, arena().layout().track.as_ref().unwrap().paths.len());
    assert!(
        text.contains("stroke-width=\"20\" stroke-linecap=\"round\""),
        "2 cm round line"
    );
    assert!(text.contains("A150 150 0 0 "), "arcs are SVG arcs");
}
