//! Arena calibration from a rendered hand-held sweep of the built-in arena (the render
//! crate's `examples/arena_sweep.toml`: 1280x720, known Brown-Conrady lens): markers are
//! detected in every frame, frames chosen automatically, and the camera solved from the
//! arena's own marker corners. Target (issue): focal error ≤ 0.5%.

use tagtrail_calib::{
    CalibConfig, MarkerObservation, SelectConfig, View, calibrate, layout_correspondences,
    select_views, sharpness,
};
use tagtrail_detect::{DetectConfig, Detector};
use tagtrail_markers::{Dictionary, builtin};
use tagtrail_render::{Assets, Sequence, SequenceSpec};

#[test]
fn arena_sweep_video() {
    let text = include_str!("../../render/examples/arena_sweep.toml");
    let mut spec = SequenceSpec::from_toml_str(text).unwrap();
    spec.frames = Some(36);
    let truth = spec.scene.camera;
    let mut seq = Sequence::new(spec, &Assets::new()).unwrap();
    seq.set_parallel(true);
    let layout = builtin::builtin_arena();
    let detector = Detector::new(
        DetectConfig::default(),
        vec![Dictionary::predefined(&layout.dictionary).unwrap()],
    )
    .unwrap();
    let mut views = vec![];
    let mut sharp = vec![];
    for frame in seq {
        let f = frame.unwrap();
        let markers: Vec<MarkerObservation> = detector
            .detect(&f.image)
            .iter()
            .map(|d| MarkerObservation {
                id: d.id,
                corners: d.corners,
            })
            .collect();
        let points = layout_correspondences(&layout, &markers);
        let qs: Vec<_> = points.iter().map(|c| c.image).collect();
        sharp.push(sharpness(&f.image, &qs));
        views.push(View {
            name: format!("frame{:03}", f.index),
            width: f.image.width() as u32,
            height: f.image.height() as u32,
            points,
        });
    }
    let chosen = select_views(
        &views,
        &sharp,
        &SelectConfig {
            max_frames: 20,
            ..Default::default()
        },
    );
    println!(
        "{} frames, {} chosen: {:?}",
        views.len(),
        chosen.len(),
        chosen
    );
    let used: Vec<View> = chosen.iter().map(|&i| views[i].clone()).collect();
    let c = calibrate(used, &CalibConfig::default()).unwrap();
    let k = c.camera;
    let fx_err = (k.fx - truth.fx).abs() / truth.fx;
    let fy_err = (k.fy - truth.fy).abs() / truth.fy;
    println!(
        "fx {:.3} (true {}, {:.3}%), fy {:.3} (true {}, {:.3}%), cx {:.2} cy {:.2} (true {} {}), rms {:.3} px, {} points",
        k.fx,
        truth.fx,
        fx_err * 100.0,
        k.fy,
        truth.fy,
        fy_err * 100.0,
        k.cx,
        k.cy,
        truth.cx,
        truth.cy,
        c.rms,
        c.points_used
    );
    for w in &c.warnings {
        println!("warning: {w}");
    }
    assert!(fx_err <= 0.005 && fy_err <= 0.005);
}
