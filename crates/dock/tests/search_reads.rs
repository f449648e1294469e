//! Which images a search reads: with odometry, one per half field of view of new headings
//! and one at each end of a sweep; without it, every `search_every`-th.

use tagtrail_dock::frames::Se2;
use tagtrail_dock::sim::SimConfig;
use tagtrail_dock::{DockConfig, Perception, PerceptionConfig, Roi};
use tagtrail_image::GrayImage;
use tagtrail_markers::Dictionary;

fn perception() -> Perception {
    let sim = SimConfig::default();
    Perception::new(
        sim.camera,
        Dictionary::predefined(&sim.dictionary).unwrap(),
        sim.printed_id,
        sim.marker_side,
        PerceptionConfig::default(),
    )
    .unwrap()
}

/// Headings (rad) of the images read along `headings`; nothing is ever found (a blank
/// image). `odometry` false leaves out [`Perception::predict`].
fn reads(per: &mut Perception, headings: &[f64], odometry: bool) -> Vec<(usize, f64)> {
    let camera = SimConfig::default().camera;
    let blank = GrayImage::filled(camera.width as usize, camera.height as usize, 128);
    let t_robot_camera = DockConfig::default().mount.t_robot_camera();
    let mut out = Vec::new();
    for (k, &theta) in headings.iter().enumerate() {
        if odometry {
            per.predict(&Se2::new(0.4, -0.1, theta), &t_robot_camera);
        }
        if !per.will_read() {
            per.skip();
            continue;
        }
        let roi = per.roi();
        assert_eq!(roi, Roi::full(&camera), "nothing is known: whole images");
        assert!(per.process_window(&blank, roi, 0.0).dock.is_none());
        out.push((k, theta));
    }
    out
}

/// A sweep at 0.5 rad/s and 10 Hz: left to +35°, then right to −120°.
fn sweep() -> Vec<f64> {
    let step = 0.05;
    let (left, right) = (35f64.to_radians(), -120f64.to_radians());
    let mut h = vec![0.0];
    while *h.last().unwrap() < left {
        h.push(h.last().unwrap() + step);
    }
    while *h.last().unwrap() > right {
        h.push(h.last().unwrap() - step);
    }
    h
}

#[test]
fn a_search_with_odometry_reads_an_image_per_half_view_turned_and_at_the_sweeps_end() {
    let camera = SimConfig::default().camera;
    let fov = 2.0 * (camera.width as f64 / 2.0 / camera.fx).atan();
    let headings = sweep();
    let got = reads(&mut perception(), &headings, true);
    let at: Vec<f64> = got.iter().map(|r| r.1.to_degrees()).collect();
    // The start, the sweep's left end (its turning point), then every half view rightwards.
    assert_eq!(got[0].1, 0.0, "{at:?}");
    let top = headings.iter().copied().fold(f64::MIN, f64::max);
    assert!(
        (got[1].1 - top).abs() < 0.11,
        "the sweep's end is read: {at:?}"
    );
    let mut sorted: Vec<f64> = got.iter().map(|r| r.1).collect();
    sorted.sort_by(f64::total_cmp);
    // No gap wider than half the view (plus one image's turn): every bearing the sweep
    // passes is seen within a quarter view of an image's centre.
    for pair in sorted.windows(2) {
        assert!(pair[1] - pair[0] <= 0.5 * fov + 0.051, "{at:?}");
    }
    assert!(
        sorted[0] <= headings.last().unwrap() + 0.5 * fov,
        "the far end is covered: {at:?}"
    );
    // 155° of headings: 5 images, where every 5th image read 14.
    assert!(got.len() <= 6, "{} reads: {at:?}", got.len());
    let every_fifth = reads(&mut perception(), &headings, false).len();
    assert!(
        every_fifth >= 2 * got.len(),
        "{every_fifth} vs {}",
        got.len()
    );
}

#[test]
fn a_search_standing_still_reads_every_still_th_image_and_without_odometry_every_nth() {
    let config = PerceptionConfig::default();
    let still = vec![0.3; 61];
    let got: Vec<usize> = reads(&mut perception(), &still, true)
        .iter()
        .map(|r| r.0)
        .collect();
    let n = config.search_still_every as usize;
    assert_eq!(got, vec![0, n, 2 * n, 3 * n], "standing, with odometry");
    let got: Vec<usize> = reads(&mut perception(), &still, false)
        .iter()
        .map(|r| r.0)
        .collect();
    let n = config.search_every as usize;
    assert_eq!(got, (0..61).step_by(n).collect::<Vec<_>>(), "no odometry");
}

#[test]
fn moving_away_from_where_the_search_stood_reads_again_at_once() {
    let mut per = perception();
    let t_robot_camera = DockConfig::default().mount.t_robot_camera();
    let camera = SimConfig::default().camera;
    let blank = GrayImage::filled(camera.width as usize, camera.height as usize, 128);
    per.predict(&Se2::new(0.4, -0.1, 0.0), &t_robot_camera);
    assert!(per.will_read());
    per.process_window(&blank, per.roi(), 0.0);
    per.predict(&Se2::new(0.4, -0.1, 0.0), &t_robot_camera);
    assert!(!per.will_read(), "the same view again");
    per.skip();
    // 5 cm on: another scene.
    per.predict(&Se2::new(0.45, -0.1, 0.0), &t_robot_camera);
    assert!(per.will_read());
}
