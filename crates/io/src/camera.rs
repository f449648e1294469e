//! OpenCV camera files: `camera_matrix`, `distortion_coefficients`, `image_width`,
//! `image_height` (and `avg_reprojection_error`), as written by OpenCV's calibration samples,
//! in FileStorage YAML or XML (read by content, written by the file name's extension).
//! Fisheye files are recognised by our `distortion_model: "kannala_brandt"` field (OpenCV's
//! fisheye samples write the same keys with 4 coefficients).

use std::path::Path;

use tagtrail_geometry::{CameraModel, Distortion};

use crate::IoError;
use crate::error::{read_text, write_bytes};
use crate::opencv_storage::{self, Format, Node, Writer};

/// A camera file's content.
#[derive(Debug, Clone, PartialEq)]
pub struct CameraFile {
    /// The camera (size from the file, or from the caller when the file has none).
    pub camera: CameraModel,
    /// `avg_reprojection_error`, pixels, when present.
    pub rms: Option<f64>,
}

/// Extra fields to write next to the camera.
#[derive(Debug, Clone, Default)]
pub struct CameraExtras {
    /// Overall RMS reprojection error, pixels.
    pub rms: Option<f64>,
    /// Further scalar fields (`key`, value as text), e.g. `calibration_time`.
    pub fields: Vec<(String, String)>,
}

/// Reads an OpenCV camera file (YAML or XML). `image_size` supplies the size for files that do not
/// state it (e.g. OpenCV's tutorial files); a file that does state it wins, and a mismatch with
/// `image_size` is an error (a camera calibrated at another resolution is wrong here).
pub fn read_camera(path: &Path, image_size: Option<(u32, u32)>) -> Result<CameraFile, IoError> {
    let text = read_text(path)?;
    let fail = |m: String| IoError::format(path, m);
    let doc = opencv_storage::parse(&text).map_err(fail)?;
    let k = match doc.get("camera_matrix") {
        Some(Node::Matrix {
            rows: 3,
            cols: 3,
            data,
            ..
        }) => data.clone(),
        Some(_) => return Err(fail("`camera_matrix` must be a 3x3 opencv-matrix".into())),
        None => return Err(fail("no `camera_matrix`".into())),
    };
    if k[1].abs() > 1e-9 * k[0].abs()
        || k[3] != 0.0
        || k[6] != 0.0
        || k[7] != 0.0
        || (k[8] - 1.0).abs() > 1e-12
    {
        return Err(fail(format!(
            "`camera_matrix` must be [fx 0 cx; 0 fy cy; 0 0 1], got {k:?}"
        )));
    }
    let coeffs: Vec<f64> = match doc.get("distortion_coefficients") {
        Some(Node::Matrix { data, .. }) => data.clone(),
        Some(_) => {
            return Err(fail(
                "`distortion_coefficients` must be an opencv-matrix".into(),
            ));
        }
        None => vec![],
    };
    let model = match doc.get("distortion_model") {
        Some(Node::Scalar(s)) => s.clone(),
        _ => "brown_conrady".into(),
    };
    let distortion = match model.as_str() {
        "kannala_brandt" | "fisheye" => match coeffs.as_slice() {
            &[k1, k2, k3, k4] => Distortion::KannalaBrandt { k1, k2, k3, k4 },
            _ => {
                return Err(fail(format!(
                    "fisheye `distortion_coefficients` needs 4 values, got {}",
                    coeffs.len()
                )));
            }
        },
        "brown_conrady" | "plumb_bob" | "rational_polynomial" => {
            // OpenCV may write 12 or 14 values (thin prism, tilt); only zeros beyond 8 are accepted.
            let (used, rest) = coeffs.split_at(coeffs.len().min(8));
            if rest.iter().any(|&v| v != 0.0) {
                return Err(fail(
                    "thin-prism/tilt distortion terms (s1..s4, tx, ty) are not supported".into(),
                ));
            }
            let used = if used.iter().all(|&v| v == 0.0) {
                &[][..]
            } else {
                used
            };
            Distortion::from_opencv_coefficients(used).map_err(|e| fail(e.to_string()))?
        }
        other => return Err(fail(format!("unknown distortion_model `{other}`"))),
    };
    let w = opencv_storage::number(&doc, "image_width").map_err(fail)?;
    let h = opencv_storage::number(&doc, "image_height").map_err(fail)?;
    let (width, height) = match (w, h, image_size) {
        (Some(w), Some(h), given) => {
            let (w, h) = (w as u32, h as u32);
            if let Some((gw, gh)) = given
                && (gw, gh) != (w, h)
            {
                return Err(fail(format!(
                    "camera is calibrated for {w}x{h} images, but the images are {gw}x{gh}"
                )));
            }
            (w, h)
        }
        (_, _, Some(size)) => size,
        _ => {
            return Err(fail(
                "no `image_width`/`image_height`; give the image size".into(),
            ));
        }
    };
    let camera = CameraModel::new(width, height, k[0], k[4], k[2], k[5], distortion)
        .map_err(|e| fail(e.to_string()))?;
    let rms = opencv_storage::number(&doc, "avg_reprojection_error").map_err(fail)?;
    Ok(CameraFile { camera, rms })
}

/// The camera file text in `format` (OpenCV-readable with `cv2.FileStorage`).
pub fn camera_to_text(camera: &CameraModel, extras: &CameraExtras, format: Format) -> String {
    let mut out = Writer::new(format);
    out.scalar("image_width", &camera.width.to_string());
    out.scalar("image_height", &camera.height.to_string());
    let k = camera.k_matrix();
    let kd: Vec<f64> = (0..3)
        .flat_map(|r| (0..3).map(move |c| k[(r, c)]))
        .collect();
    out.matrix("camera_matrix", 3, 3, &kd);
    let mut coeffs = camera.distortion.coefficients();
    if coeffs.is_empty() {
        coeffs = vec![0.0; 5];
    }
    out.matrix("distortion_coefficients", 1, coeffs.len(), &coeffs);
    let model = match camera.distortion {
        Distortion::KannalaBrandt { .. } => "kannala_brandt",
        _ => "brown_conrady",
    };
    out.scalar("distortion_model", model);
    if let Some(rms) = extras.rms {
        out.scalar("avg_reprojection_error", &format!("{rms:.17e}"));
    }
    for (k, v) in &extras.fields {
        out.scalar(k, v);
    }
    out.finish()
}

/// The camera file text as YAML.
pub fn camera_to_yaml(camera: &CameraModel, extras: &CameraExtras) -> String {
    camera_to_text(camera, extras, Format::Yaml)
}

/// Writes an OpenCV camera file: XML when the name ends in `.xml`, YAML otherwise.
pub fn write_camera(
    path: &Path,
    camera: &CameraModel,
    extras: &CameraExtras,
) -> Result<(), IoError> {
    let text = camera_to_text(camera, extras, Format::from_path(path));
    write_bytes(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shared(rel: &str) -> Option<std::path::PathBuf> {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../../shared/data")
            .join(rel);
        if p.exists() {
            Some(p)
        } else {
            eprintln!("SKIPPED: {} not found (../shared is absent)", p.display());
            None
        }
    }

    #[test]
    fn reads_opencvs_published_chessboard_calibration() {
        let Some(p) = shared("opencv-chessboard-9x6/left_intrinsics.yml") else {
            return;
        };
        let f = read_camera(&p, None).unwrap();
        assert_eq!((f.camera.width, f.camera.height), (640, 480));
        assert!((f.camera.fx - 535.915_733_961_632).abs() < 1e-9);
        assert!((f.camera.cy - 235.570_829_097_881_7).abs() < 1e-9);
        assert_eq!(
            f.camera.distortion.coefficients()[4],
            2.3839153080878486e-01
        );
        assert!((f.rms.unwrap() - 0.39259098975581364).abs() < 1e-12);
        // The wrong image size is an error naming the file.
        let e = read_camera(&p, Some((1280, 720))).unwrap_err().to_string();
        assert!(
            e.contains("left_intrinsics.yml") && e.contains("640x480"),
            "{e}"
        );
    }

    #[test]
    fn files_without_size_need_one() {
        let Some(p) = shared("opencv-aruco-tutorial/params/tutorial_camera_params.yml") else {
            return;
        };
        assert!(
            read_camera(&p, None)
                .unwrap_err()
                .to_string()
                .contains("image size")
        );
        let f = read_camera(&p, Some((640, 480))).unwrap();
        assert!((f.camera.fx - 628.158).abs() < 1e-9);
    }

    #[test]
    fn write_then_read_is_exact() {
        let dir = tempfile::tempdir().unwrap();
        for d in [
            Distortion::None,
            Distortion::brown_conrady(0.1, -0.2, 1e-3, -2e-4, 0.05),
            Distortion::BrownConrady {
                k1: 0.1,
                k2: -0.2,
                p1: 1e-3,
                p2: -2e-4,
                k3: 0.05,
                k4: 0.01,
                k5: 0.002,
                k6: 3e-4,
            },
            Distortion::KannalaBrandt {
                k1: -0.01,
                k2: 0.002,
                k3: 0.0,
                k4: -1e-4,
            },
        ] {
            let c =
                CameraModel::new(1920, 1080, 1400.123456789, 1401.5, 959.25, 539.75, d).unwrap();
            for name in ["cam.yml", "cam.xml"] {
                let p = dir.path().join(name);
                write_camera(
                    &p,
                    &c,
                    &CameraExtras {
                        rms: Some(0.25),
                        fields: vec![("note".into(), "x".into())],
                    },
                )
                .unwrap();
                let back = read_camera(&p, None).unwrap();
                assert_eq!(back.camera, c);
                assert_eq!(back.rms, Some(0.25));
            }
        }
    }

    #[test]
    fn malformed_files_are_errors_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.yml");
        std::fs::write(&p, "%YAML:1.0\ncamera_matrix: !!opencv-matrix\n   rows: 2\n   cols: 2\n   dt: d\n   data: [1,0,0,1]\n").unwrap();
        let e = read_camera(&p, None).unwrap_err().to_string();
        assert!(e.contains("bad.yml") && e.contains("3x3"), "{e}");
        std::fs::write(&p, "%YAML:1.0\nimage_width: 10\n").unwrap();
        assert!(
            read_camera(&p, None)
                .unwrap_err()
                .to_string()
                .contains("camera_matrix")
        );
    }
}
