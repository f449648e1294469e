//! Image folders and lists: natural order, timestamps from the rate, clear errors.

use std::path::Path;

use tagtrail_video::{FrameSource, ImageFolder, ImageList, VideoError, open_source};

/// A PNG whose every pixel is `value`, so the frame order can be read back from the pixels.
fn save_png(path: &Path, value: u8, width: u32, height: u32) {
    image::GrayImage::from_pixel(width, height, image::Luma([value]))
        .save(path)
        .unwrap();
}

#[test]
fn folder_is_sorted_naturally_and_timed_by_fps() {
    let dir = tempfile::tempdir().unwrap();
    for (name, value) in [
        ("frame_10.png", 10u8),
        ("frame_2.png", 2),
        ("frame_1.PNG", 1),
        ("frame_0100.png", 100),
        ("frame_9.jpg", 9),
    ] {
        let path = dir.path().join(name);
        if name.ends_with(".jpg") {
            image::GrayImage::from_pixel(16, 8, image::Luma([value]))
                .save_with_format(&path, image::ImageFormat::Jpeg)
                .unwrap();
        } else {
            save_png(&path, value, 16, 8);
        }
    }
    std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
    std::fs::create_dir(dir.path().join("frame_5.png")).unwrap(); // a directory, skipped

    let folder = ImageFolder::open(dir.path(), 20.0).unwrap();
    let names: Vec<_> = folder
        .paths()
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "frame_1.PNG",
            "frame_2.png",
            "frame_9.jpg",
            "frame_10.png",
            "frame_0100.png"
        ]
    );
    assert_eq!(folder.frame_count(), Some(5));
    let frames: Vec<_> = folder.map(Result::unwrap).collect();
    let values: Vec<u8> = frames.iter().map(|f| f.image.get(3, 3)).collect();
    assert_eq!(values[0..2], [1, 2]);
    assert!(
        values[2].abs_diff(9) <= 1,
        "JPEG of a flat 9 decodes to about 9"
    );
    assert_eq!(values[3..], [10, 100]);
    for (i, f) in frames.iter().enumerate() {
        assert_eq!(f.index, i as u64);
        assert!((f.pts_seconds - i as f64 / 20.0).abs() < 1e-12);
        assert_eq!((f.image.width(), f.image.height()), (16, 8));
    }
}

#[test]
fn colour_images_use_opencv_gray_weights() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("red.png");
    image::RgbImage::from_pixel(4, 4, image::Rgb([200, 0, 0]))
        .save(&path)
        .unwrap();
    let frame = ImageList::new(vec![path], 30.0)
        .unwrap()
        .next()
        .unwrap()
        .unwrap();
    // OpenCV: 0.299 * 200 = 59.8 -> 60 (image's own Rec. 709 luma would give 43).
    assert_eq!(frame.image.get(0, 0), 60);
}

#[test]
fn errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    assert!(matches!(
        ImageFolder::open(dir.path(), 30.0),
        Err(VideoError::EmptyFolder { .. })
    ));
    assert!(matches!(
        ImageFolder::open(&dir.path().join("absent"), 30.0),
        Err(VideoError::NotFound { .. })
    ));
    assert!(matches!(
        ImageFolder::open(dir.path(), -1.0),
        Err(VideoError::InvalidFps { .. })
    ));

    let a = dir.path().join("a.png");
    let b = dir.path().join("b.png");
    let bad = dir.path().join("bad.png");
    save_png(&a, 1, 16, 8);
    save_png(&b, 2, 8, 8);
    std::fs::write(&bad, b"\x89PNG but not really").unwrap();
    let missing = dir.path().join("missing.png");

    let mut list = ImageList::new(vec![a.clone(), b], 30.0).unwrap();
    assert!(list.next().unwrap().is_ok());
    let err = list.next().unwrap().unwrap_err();
    assert!(
        err.to_string()
            .ends_with("b.png: frame 1 is 8x8 but the first frame was 16x8"),
        "{err}"
    );
    assert!(list.next().is_none(), "a broken sequence ends");

    let err = ImageList::new(vec![bad], 30.0)
        .unwrap()
        .next()
        .unwrap()
        .unwrap_err();
    assert!(matches!(err, VideoError::Image { .. }) && err.to_string().contains("bad.png"));
    let err = ImageList::new(vec![missing], 30.0)
        .unwrap()
        .next()
        .unwrap()
        .unwrap_err();
    assert!(matches!(err, VideoError::NotFound { .. }) && err.to_string().contains("missing.png"));
}

#[test]
fn open_source_picks_by_path() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("one.png");
    save_png(&png, 7, 16, 16);
    assert_eq!(open_source(dir.path(), 10.0).unwrap().count(), 1);
    assert_eq!(open_source(&png, 10.0).unwrap().count(), 1);
    let err = open_source(&dir.path().join("clip.mp4"), 10.0)
        .err()
        .unwrap();
    assert!(matches!(err, VideoError::NotFound { .. }));
}
