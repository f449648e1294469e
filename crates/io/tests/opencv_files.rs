//! OpenCV FileStorage files as OpenCV and others wrote them: the same camera written by
//! `cv2.FileStorage` as XML and as YAML (tests/data, made by make_opencv_camera.py), the
//! e-Yantra 2012 arena's XML configuration files, and broken files.

use std::path::{Path, PathBuf};

use tagtrail_geometry::Distortion;
use tagtrail_io::camera::read_camera;
use tagtrail_io::opencv_storage::{self, Node};

fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

fn shared(rel: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data")
        .join(rel);
    if p.exists() {
        Some(p)
    } else {
        eprintln!(
            "SKIP: {} not found (../shared is absent); the e-Yantra XML test did not run",
            p.display()
        );
        None
    }
}

#[test]
fn opencv_xml_and_yaml_of_one_camera_read_identically() {
    let xml = read_camera(&data("opencv_camera.xml"), None).unwrap();
    let yml = read_camera(&data("opencv_camera.yml"), None).unwrap();
    assert_eq!(xml, yml);
    let c = &xml.camera;
    assert_eq!((c.width, c.height), (1920, 1080));
    // The values given to cv2.FileStorage, to the last bit.
    assert_eq!(
        (c.fx, c.fy, c.cx, c.cy),
        (1402.123456789012, 1403.5, 959.75, 541.25)
    );
    assert_eq!(
        c.distortion,
        Distortion::brown_conrady(0.1123456789, -0.2345678901, 1.234e-3, -5.67e-4, 0.0789)
    );
    assert_eq!(xml.rms, Some(0.3141592653589793));
}

#[test]
fn our_xml_is_read_back_exactly_and_matches_opencvs() {
    let theirs = read_camera(&data("opencv_camera.xml"), None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("ours.xml");
    let extras = tagtrail_io::camera::CameraExtras {
        rms: theirs.rms,
        fields: vec![("calibration_target".into(), "arena `<builtin>` & co".into())],
    };
    tagtrail_io::camera::write_camera(&p, &theirs.camera, &extras).unwrap();
    let text = std::fs::read_to_string(&p).unwrap();
    assert!(text.starts_with("<?xml"), "{text}");
    assert_eq!(read_camera(&p, None).unwrap(), theirs);
    let doc = opencv_storage::parse(&text).unwrap();
    assert_eq!(
        doc["calibration_target"],
        Node::Scalar("arena `<builtin>` & co".into())
    );
}

#[test]
fn eyantra_arena_configuration_xml() {
    let Some(p) = shared("eyantra-2012-arena/config/configuration_calibration.xml") else {
        return;
    };
    let doc = opencv_storage::parse(&std::fs::read_to_string(&p).unwrap()).unwrap();
    let num = |k: &str| opencv_storage::number(&doc, k).unwrap().unwrap();
    let text = |k: &str| match &doc[k] {
        Node::Scalar(s) => s.clone(),
        other => panic!("{k}: {other:?}"),
    };
    assert_eq!(num("calibMode"), 1.0);
    assert_eq!(num("markersX"), 22.0);
    assert_eq!(num("markersY"), 2.0);
    assert_eq!(num("markerLength"), 0.06);
    assert_eq!(num("markerSeparation"), 0.01);
    assert_eq!(num("dictionaryId"), 6.0);
    assert_eq!(text("camId"), "");
    assert_eq!(text("fixAspectRatio"), "");
    assert_eq!(text("inputImageFile"), "input_images.xml");
    assert_eq!(text("videoFile"), "calib_video.mov");
    assert_eq!(text("outputFile"), "calib_video.txt");
    assert_eq!(text("detectorParameters"), "detector_params.yml");
    assert_eq!(text("refindStrategy"), "true");
    assert_eq!(text("zeroTangentialDistortion"), "false");
    assert_eq!(text("fixPrincipalPoint"), "false");
    assert_eq!(doc.len(), 15);

    let predloc = p.with_file_name("configuration_predloc.xml");
    let doc = opencv_storage::parse(&std::fs::read_to_string(&predloc).unwrap()).unwrap();
    assert_eq!(
        opencv_storage::number(&doc, "botMarkerLength"),
        Ok(Some(0.09))
    );
    assert_eq!(
        opencv_storage::number(&doc, "botDictionaryId"),
        Ok(Some(12.0))
    );
    // A configuration is not a camera: the error says so and names the file.
    let e = read_camera(&p, None).unwrap_err().to_string();
    assert!(
        e.contains("configuration_calibration.xml") && e.contains("no `camera_matrix`"),
        "{e}"
    );
}

#[test]
fn broken_xml_camera_files_name_the_file_and_the_line() {
    let good = std::fs::read_to_string(data("opencv_camera.xml")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken_camera.xml");
    let cases = [
        // Cut after the camera matrix: the root is never closed.
        (
            good[..good.find("<distortion").unwrap()].to_string(),
            "line 2: unclosed tag `<opencv_storage>`",
        ),
        (
            good.replace(
                "</cols>\n  <dt>d</dt>\n  <data>\n    0.1123",
                "</cols>\n  <dt>d</dt>\n  <data>\n    0.1123 9",
            ),
            "line 15: `distortion_coefficients`: 1x5 matrix has 6 values",
        ),
        (
            good.replace("541.25", "541,25"),
            "line 10: `camera_matrix`: `541,25` is not a number",
        ),
        (
            good.replacen("<cols>3</cols>", "<cols>3</rows>", 1),
            "line 7: `</rows>` closes `<cols>` opened on line 7",
        ),
        (
            good.replace("<image_height>", "<image_height a>"),
            "line 4: attribute `a` of `<image_height>` has no value",
        ),
        (
            good.replace("<rows>3</rows>", "<rows>3x</rows>"),
            "line 6: `camera_matrix`: rows `3x` is not a non-negative integer",
        ),
    ];
    for (text, want) in cases {
        std::fs::write(&p, &text).unwrap();
        let e = read_camera(&p, None).unwrap_err().to_string();
        assert!(
            e.contains("broken_camera.xml") && e.contains(want),
            "got `{e}`, want `{want}`"
        );
    }
    // A camera matrix of the wrong shape: named, though the XML itself is fine.
    std::fs::write(
        &p,
        good.replace(
            "<rows>3</rows>\n  <cols>3</cols>",
            "<rows>1</rows>\n  <cols>9</cols>",
        ),
    )
    .unwrap();
    let e = read_camera(&p, None).unwrap_err().to_string();
    assert!(e.contains("broken_camera.xml") && e.contains("3x3"), "{e}");
}
