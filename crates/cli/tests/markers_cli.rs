//! `tagtrail markers`: the PNG contract of `markers single` (OpenCV's generateImageMarker,
//! pixel for pixel, as an 8-bit grayscale PNG), the other outputs, and errors that exit 2
//! with a message instead of panicking.

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::{fresh_dir, s, tagtrail};

use tagtrail_markers::{Dictionary, marker_image};

/// A fresh directory for one test's files.
fn dir(name: &str) -> PathBuf {
    fresh_dir("markers-cli", name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Width, height, bit depth and colour type from a PNG's IHDR chunk.
fn png_header(bytes: &[u8]) -> (u32, u32, u8, u8) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]), bytes[24], bytes[25])
}

#[test]
fn single_png_is_generate_image_marker() {
    let d = dir("single");
    let out = d.join("m.png");
    let o = tagtrail(&[
        "markers",
        "single",
        "--dict",
        "DICT_6X6_250",
        "--id",
        "23",
        "--pixels",
        "200",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&out).unwrap();
    // 200x200, 8 bits, colour type 0 = grayscale (L8).
    assert_eq!(png_header(&bytes), (200, 200, 8, 0));
    let img = tagtrail_io::image::load_gray(&out).unwrap();
    let dict = Dictionary::predefined("DICT_6X6_250").unwrap();
    assert_eq!(img, marker_image(&dict, 23, 200, 1).unwrap());

    // Other dictionaries, sizes that are not a multiple of the cells, thicker borders.
    for (dict, id, px, border) in [
        ("DICT_4X4_50", "0", "101", "1"),
        ("dict_apriltag_36h11", "586", "333", "2"),
        ("DICT_ARUCO_ORIGINAL", "1023", "7", "1"),
        ("DICT_7X7_1000", "999", "64", "3"),
    ] {
        let o = tagtrail(&[
            "markers",
            "single",
            "--dict",
            dict,
            "--id",
            id,
            "--pixels",
            px,
            "--border-bits",
            border,
            "-o",
            s(&out),
        ]);
        assert!(o.status.success(), "{dict}: {}", stderr(&o));
        let d = Dictionary::predefined(dict).unwrap();
        let want = marker_image(
            &d,
            id.parse().unwrap(),
            px.parse().unwrap(),
            border.parse().unwrap(),
        )
        .unwrap();
        assert_eq!(
            tagtrail_io::image::load_gray(&out).unwrap(),
            want,
            "{dict} {id} {px} {border}"
        );
        let n: u32 = px.parse().unwrap();
        assert_eq!(png_header(&std::fs::read(&out).unwrap()), (n, n, 8, 0));
    }
}

#[test]
fn bad_input_exits_2_with_a_message() {
    let d = dir("errors");
    let png = d.join("x.png");
    let cases: &[(&[&str], &str)] = &[
        (
            &["--dict", "DICT_6X6_251", "--id", "1", "--pixels", "100"],
            "unknown dictionary `DICT_6X6_251`",
        ),
        (
            &["--dict", "DICT_6X6_250", "--id", "250", "--pixels", "100"],
            "marker id 250 is not in DICT_6X6_250 (ids 0..250)",
        ),
        (
            &["--dict", "DICT_6X6_250", "--id", "1", "--pixels", "7"],
            "at least 8 pixels",
        ),
        (
            &[
                "--dict",
                "DICT_6X6_250",
                "--id",
                "1",
                "--pixels",
                "100",
                "--border-bits",
                "0",
            ],
            "border bits must be at least 1",
        ),
        (
            &["--dict", "DICT_6X6_250", "--id", "1"],
            "a PNG needs --pixels",
        ),
        (
            &["--id", "1", "--pixels", "100", "--caption"],
            "apply to SVG/PDF only",
        ),
        (&["--id", "-3", "--pixels", "100"], "unexpected argument"),
        (&["--id", "1", "--pixels", "lots"], "invalid value"),
    ];
    for (args, message) in cases {
        let mut all = vec!["markers", "single"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", s(&png)]);
        let o = tagtrail(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}");
    }
    assert!(!png.exists(), "nothing is written on error");
    let svg = d.join("x.svg");
    for (args, message) in [
        (vec!["--id", "1"], "need --size-mm"),
        (
            vec!["--id", "1", "--size-mm=-5"],
            "--size-mm must be a positive number",
        ),
        (
            vec!["--id", "1", "--size-mm", "50", "--pixels", "100"],
            "--pixels is for PNG",
        ),
        (
            vec!["--id", "1", "--size-mm", "500", "--paper", "A4"],
            "does not fit on A4",
        ),
        (
            vec!["--id", "1", "--size-mm", "50", "--paper", "B7"],
            "paper must be one of A4",
        ),
    ] {
        let mut all = vec!["markers", "single"];
        all.extend_from_slice(&args);
        all.extend_from_slice(&["-o", s(&svg)]);
        let o = tagtrail(&all);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
    }
    let o = tagtrail(&[
        "markers",
        "single",
        "--id",
        "1",
        "--size-mm",
        "50",
        "-o",
        s(&d.join("x.jpg")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("unknown output format `jpg`"),
        "{}",
        stderr(&o)
    );
    let o = tagtrail(&[
        "markers",
        "single",
        "--dict-file",
        s(&d.join("missing.yml")),
        "--id",
        "1",
        "--pixels",
        "60",
        "-o",
        s(&png),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("missing.yml"),
        "errors name the file: {}",
        stderr(&o)
    );
}

#[test]
fn vector_single_has_the_size_asked_for() {
    let d = dir("vector");
    let svg = d.join("m.svg");
    let o = tagtrail(&[
        "markers",
        "single",
        "--dict",
        "DICT_6X6_250",
        "--id",
        "23",
        "--size-mm",
        "50",
        "-o",
        s(&svg),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&svg).unwrap();
    // 50 mm marker and a quiet zone of one cell (50/8 mm) on each side.
    assert!(
        text.contains("width=\"62.5mm\" height=\"62.5mm\" viewBox=\"0 0 62.5 62.5\""),
        "{text}"
    );
    assert!(text.contains("id=\"marker-23\""));
    let pdf = d.join("m.pdf");
    let o = tagtrail(&[
        "markers",
        "single",
        "--id",
        "23",
        "--size-mm",
        "50",
        "--quiet-mm",
        "0",
        "-o",
        s(&pdf),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&pdf).unwrap();
    assert!(bytes.starts_with(b"%PDF-"));
    // 50 mm = 141.732 pt.
    assert!(String::from_utf8_lossy(&bytes).contains("/MediaBox [0 0 141.73228 141.73228]"));
}

#[test]
fn dicts_lists_all_22() {
    let o = tagtrail(&["markers", "dicts"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.lines().count(), 23, "header and 22 rows:\n{text}");
    assert!(
        text.lines()
            .any(|l| l.split_whitespace().collect::<Vec<_>>()
                == ["DICT_6X6_250", "6x6", "250", "11", "12", "5"]),
        "{text}"
    );
    let o = tagtrail(&["markers", "dicts", "--json"]);
    let rows: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rows.as_array().unwrap().len(), 22);
    assert_eq!(rows[0]["name"], "DICT_4X4_50");
    assert_eq!(rows[0]["min_distance"], 4);
}

#[test]
fn generated_dictionary_round_trips_and_prints() {
    let d = dir("generate");
    let yml = d.join("mine.yml");
    let o = tagtrail(&[
        "markers",
        "generate",
        "--count",
        "12",
        "--bits",
        "4",
        "--seed",
        "7",
        "-o",
        s(&yml),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let dict = tagtrail_io::dictionary::read_dictionary(&yml).unwrap();
    assert_eq!(
        (dict.len(), dict.marker_size(), dict.name()),
        (12, 4, "mine")
    );
    let png = d.join("m.png");
    let o = tagtrail(&[
        "markers",
        "single",
        "--dict-file",
        s(&yml),
        "--id",
        "11",
        "--pixels",
        "60",
        "-o",
        s(&png),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        tagtrail_io::image::load_gray(&png).unwrap(),
        marker_image(&dict, 11, 60, 1).unwrap()
    );
    let o = tagtrail(&[
        "markers",
        "single",
        "--dict-file",
        s(&yml),
        "--id",
        "12",
        "--pixels",
        "60",
        "-o",
        s(&png),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("marker id 12 is not in mine"),
        "{}",
        stderr(&o)
    );
    let o = tagtrail(&[
        "markers",
        "generate",
        "--count",
        "10",
        "--bits",
        "9",
        "-o",
        s(&yml),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("between 3 and 8"), "{}", stderr(&o));
}

#[test]
fn sheets_boards_and_arenas_in_every_format() {
    let d = dir("outputs");
    let runs: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "sheet",
                "--dict",
                "DICT_4X4_50",
                "--size-mm",
                "40",
                "--count",
                "20",
                "--caption",
            ],
            "sheet.pdf",
        ),
        (
            vec![
                "sheet",
                "--dict",
                "DICT_4X4_50",
                "--size-mm",
                "40",
                "--caption",
            ],
            "sheet.svg",
        ),
        (
            vec![
                "sheet",
                "--dict",
                "DICT_4X4_50",
                "--size-mm",
                "40",
                "--dpi",
                "50",
            ],
            "sheet.png",
        ),
        (
            vec![
                "grid",
                "--dict",
                "DICT_6X6_250",
                "--x",
                "3",
                "--y",
                "4",
                "--marker",
                "0.04",
                "--separation",
                "0.01",
                "--first-id",
                "5",
            ],
            "grid.svg",
        ),
        (
            vec![
                "charuco",
                "--dict",
                "DICT_4X4_50",
                "--squares-x",
                "5",
                "--squares-y",
                "4",
                "--square",
                "0.04",
                "--marker",
                "0.03",
                "--legacy",
                "--paper",
                "A4",
                "--landscape",
            ],
            "charuco.pdf",
        ),
        (
            vec![
                "charuco",
                "--dict",
                "DICT_4X4_50",
                "--squares-x",
                "5",
                "--squares-y",
                "4",
                "--square",
                "0.04",
                "--marker",
                "0.03",
                "--dpi",
                "100",
            ],
            "charuco.png",
        ),
        (vec!["arena", "builtin", "--paper", "A3"], "arena.pdf"),
        (vec!["arena", "eyantra2012", "--full-size"], "strip.pdf"),
        (vec!["arena", "builtin", "--dpi", "10"], "arena.png"),
    ];
    for (args, file) in &runs {
        let out = d.join(file);
        let mut all = vec!["markers"];
        all.extend_from_slice(args);
        all.extend_from_slice(&["-o", s(&out)]);
        let o = tagtrail(&all);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert!(std::fs::metadata(&out).unwrap().len() > 500, "{file}");
    }
    let pages = |f: &str| {
        String::from_utf8_lossy(&std::fs::read(d.join(f)).unwrap())
            .matches("/Type /Page\n")
            .count()
    };
    assert_eq!(pages("sheet.pdf"), 2, "20 markers of 40 mm: 12 per A4 page");
    assert_eq!(pages("arena.pdf"), 35, "6 ft square on A3");
    assert_eq!(pages("strip.pdf"), 1);
    let png = tagtrail_io::image::load_gray(&d.join("arena.png")).unwrap();
    assert_eq!(
        (png.width(), png.height()),
        (720, 720),
        "1828.8 mm at 10 dpi"
    );
    let png = tagtrail_io::image::load_gray(&d.join("charuco.png")).unwrap();
    assert_eq!(
        (png.width(), png.height()),
        (866, 709),
        "220 x 180 mm at 100 dpi"
    );

    // More markers than one SVG page holds is an error that says what to do.
    let o = tagtrail(&[
        "markers",
        "sheet",
        "--dict",
        "DICT_4X4_50",
        "--size-mm",
        "40",
        "--count",
        "20",
        "-o",
        s(&d.join("x.svg")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("2 pages were made but SVG holds one page"),
        "{}",
        stderr(&o)
    );
    let o = tagtrail(&[
        "markers",
        "charuco",
        "--squares-x",
        "5",
        "--squares-y",
        "4",
        "--square",
        "0.04",
        "--marker",
        "0.05",
        "-o",
        s(&d.join("x.pdf")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("smaller than the square"),
        "{}",
        stderr(&o)
    );
    let o = tagtrail(&[
        "markers",
        "arena",
        "nonexistent.toml",
        "-o",
        s(&d.join("x.pdf")),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("nonexistent.toml"), "{}", stderr(&o));
}

#[test]
fn board_layout_file_describes_the_print() {
    let d = dir("layout-out");
    let toml = d.join("board.toml");
    let o = tagtrail(&[
        "markers",
        "grid",
        "--dict",
        "DICT_5X5_100",
        "--x",
        "2",
        "--y",
        "2",
        "--marker",
        "0.05",
        "--separation",
        "0.01",
        "--layout-out",
        s(&toml),
        "-o",
        s(&d.join("b.svg")),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let layout = tagtrail_io::layout::load_layout(s(&toml)).unwrap();
    assert_eq!(layout.placed_markers().len(), 4);
    assert!(
        (layout.size[0] - 0.13).abs() < 1e-12,
        "2 x 50 mm + 10 mm + 2 x 10 mm margin"
    );
}
