//! `tagtrail detect` contract: one JSON document; a bad file gets an `error` entry, the others
//! are processed, and the exit status is 1.

use std::process::Command;

fn tagtrail() -> Command {
    Command::new(env!("CARGO_BIN_EXE_tagtrail"))
}

#[test]
fn json_contract_and_bad_files_in_a_batch() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("marker.png");
    let bad = dir.path().join("broken.png");
    // A marker on a white page.
    let status = tagtrail()
        .args([
            "markers",
            "single",
            "--dict",
            "DICT_6X6_250",
            "--id",
            "23",
            "--pixels",
            "160",
            "-o",
        ])
        .arg(&good)
        .status()
        .unwrap();
    assert!(status.success());
    let m = tagtrail_io::image::load_gray(&good).unwrap();
    let mut page = tagtrail_image::GrayImage::filled(240, 240, 255);
    for y in 0..160 {
        for x in 0..160 {
            page.set_pixel(x + 40, y + 40, [m.get(x, y)]);
        }
    }
    tagtrail_io::image::save_gray_png(&good, &page).unwrap();
    std::fs::write(&bad, b"\x89PNG\r\n\x1a\ntruncated").unwrap();
    let out = tagtrail()
        .args(["detect", "--dict", "DICT_6X6_250", "--json", "-"])
        .arg(&good)
        .arg(&bad)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1), "some inputs failed");
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(doc["detector"].as_str().unwrap().starts_with("tagtrail "));
    let images = doc["images"].as_array().unwrap();
    assert_eq!(images.len(), 2);
    let first = &images[0];
    assert_eq!(
        (first["width"].as_u64(), first["height"].as_u64()),
        (Some(240), Some(240))
    );
    assert!(first["ms"].as_f64().unwrap() >= 0.0);
    let markers = first["markers"].as_array().unwrap();
    assert_eq!(markers.len(), 1);
    assert_eq!(markers[0]["dict"], "DICT_6X6_250");
    assert_eq!(markers[0]["id"], 23);
    // TL of the marker is the top-left of the pasted image: pixel edge at (39.5, 39.5).
    let tl = &markers[0]["corners"][0];
    assert!(
        (tl[0].as_f64().unwrap() - 39.5).abs() < 0.05
            && (tl[1].as_f64().unwrap() - 39.5).abs() < 0.05,
        "{tl}"
    );
    let br = &markers[0]["corners"][2];
    assert!((br[0].as_f64().unwrap() - 199.5).abs() < 0.05, "{br}");
    assert!(images[1]["error"].as_str().unwrap().contains("broken.png"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("broken.png"));
}

#[test]
fn unknown_dictionary_is_an_error() {
    let out = tagtrail()
        .args(["detect", "--dict", "DICT_9X9_1", "x.png"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("DICT_9X9_1"));
}
