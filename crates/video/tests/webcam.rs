//! Capture devices. No webcam exists on CI machines, so what is tested here is how devices that
//! are missing or are not cameras are refused; the pixel-format conversions are unit tests in
//! `src/webcam.rs`. Streaming from a real camera was not tested.

use std::path::Path;

use tagtrail_video::{SourceOptions, VideoError, open_source_with};

#[cfg(feature = "webcam")]
#[test]
fn a_missing_device_is_not_found() {
    use tagtrail_video::{WebcamConfig, WebcamSource};
    let err = WebcamSource::open(Path::new("/dev/video99"), &WebcamConfig::default()).unwrap_err();
    assert!(matches!(err, VideoError::NotFound { .. }), "{err:?}");
    assert_eq!(err.to_string(), "/dev/video99: no such file or directory");
    let err = WebcamSource::open_index(98, &WebcamConfig::default()).unwrap_err();
    assert!(err.to_string().starts_with("/dev/video98:"), "{err}");
}

#[cfg(feature = "webcam")]
#[test]
fn a_device_that_is_no_camera_is_refused_by_name() {
    use tagtrail_video::{WebcamConfig, WebcamSource};
    // /dev/null is a character device that answers no V4L2 ioctl.
    let err = WebcamSource::open(Path::new("/dev/null"), &WebcamConfig::default()).unwrap_err();
    assert!(matches!(err, VideoError::Webcam { .. }), "{err:?}");
    let message = err.to_string();
    assert!(
        message.starts_with("/dev/null: webcam: not a V4L2 device"),
        "{message}"
    );
    // open_source sends character devices to the webcam reader.
    let err = open_source_with(Path::new("/dev/null"), &SourceOptions::default())
        .err()
        .unwrap();
    assert!(matches!(err, VideoError::Webcam { .. }), "{err:?}");
}

#[cfg(not(feature = "webcam"))]
#[test]
fn without_the_feature_a_device_names_the_feature() {
    let err = open_source_with(Path::new("/dev/null"), &SourceOptions::default())
        .err()
        .unwrap();
    assert!(
        matches!(
            err,
            VideoError::FeatureDisabled {
                feature: "webcam",
                ..
            }
        ),
        "{err:?}"
    );
    assert!(err.to_string().contains("--features webcam"), "{err}");
}
