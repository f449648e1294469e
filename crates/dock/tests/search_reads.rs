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
/// image). `odometry` false leaves out [`Perception::predict`]; the images in `dropped`
/// are lost on the way (predicted, never asked for), as the simulator loses frames.
fn reads_dropping(
    per: &mut Perception,
    headings: &[f64],
    odometry: bool,
    dropped: &[usize],
) -> Vec<(usize, f64)> {
    let camera = SimConfig::default().camera;
    let blank = GrayImage::filled(camera.width as usize, camera.height as usize, 128);
    let t_robot_camera = DockConfig::default().mount.t_robot_camera();
    let mut out = Vec::new();
    for (k, &theta) in headings.iter().enumerate() {
        if odometry {
            per.predict(&Se2::new(0.4, -0.1, theta), &t_robot_camera);
        }
        if dropped.contains(&k) {
            continue;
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

fn reads(per: &mut Perception, headings: &[f64], odometry: bool) -> Vec<(usize, f64)> {
    reads_dropping(per, headings, odometry, &[])
}

/// A sweep at 0.5 rad/s and 10 Hz: left to `left_deg`, then right to −120°.
fn sweep(left_deg: f64) -> Vec<f64> {
    let step = 0.05;
    let (left, right) = (left_deg.to_radians(), -120f64.to_radians());
    let mut h = vec![0.0];
    while *h.last().unwrap() < left {
        h.push(h.last().unwrap() + step);
    }
    while *h.last().unwrap() > right {
        h.push(h.last().unwrap() - step);
    }
    h
}

fn fov() -> f64 {
    let camera = SimConfig::default().camera;
    2.0 * (camera.width as f64 / 2.0 / camera.fx).atan()
}

/// Headings of `got`, sorted, with no gap wider than `gap` and the sweep's ends covered.
fn assert_covered(got: &[(usize, f64)], headings: &[f64], gap: f64) {
    let at: Vec<f64> = got.iter().map(|r| r.1.to_degrees()).collect();
    let mut sorted: Vec<f64> = got.iter().map(|r| r.1).collect();
    sorted.sort_by(f64::total_cmp);
    for pair in sorted.windows(2) {
        assert!(pair[1] - pair[0] <= gap, "{at:?}");
    }
    let (lo, hi) = headings
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &h| (a.min(h), b.max(h)));
    assert!(
        sorted[0] <= lo + gap && sorted[sorted.len() - 1] >= hi - gap,
        "{at:?}"
    );
}

#[test]
fn a_search_with_odometry_reads_an_image_per_step_of_new_headings() {
    let step = PerceptionConfig::default().search_turn * fov();
    let headings = sweep(35.0);
    let got = reads(&mut perception(), &headings, true);
    let at: Vec<f64> = got.iter().map(|r| r.1.to_degrees()).collect();
    assert_eq!(got[0].1, 0.0, "the search's first image: {at:?}");
    // No gap wider than a step plus one image's turn: every bearing the sweep passes is
    // within two images.
    assert_covered(&got, &headings, step + 0.051);
    // 155° of headings: 8 images, where every 5th image read 14.
    assert!(got.len() <= 8, "{} reads: {at:?}", got.len());
    let every_fifth = reads(&mut perception(), &headings, false).len();
    assert!(
        every_fifth >= got.len() + 5,
        "{every_fifth} vs {}",
        got.len()
    );
}

#[test]
fn a_sweeps_turning_point_is_read_even_when_its_image_is_lost() {
    // A sweep that turns back 20° out, short of a step (24.5°): only the turning-point rule
    // reads its end, and the bearings beyond the first image's view are seen at once.
    let headings = sweep(20.0);
    let peak = headings
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .unwrap()
        .0;
    let near_end = |got: &[(usize, f64)]| {
        got.iter()
            .find(|r| r.0 > 0)
            .is_some_and(|r| r.0 <= peak + 2 && r.1 > 12f64.to_radians())
    };
    let got = reads(&mut perception(), &headings, true);
    assert!(near_end(&got), "{got:?}");
    // The image at the reversal (the first turned back) lost: the next one is read.
    let got = reads_dropping(&mut perception(), &headings, true, &[peak + 1]);
    assert!(near_end(&got), "{got:?}");
    assert_covered(
        &got,
        &headings,
        PerceptionConfig::default().search_turn * fov() + 0.11,
    );
    // Turning back 5° out, within the first image's view: nothing new, no image there.
    let got = reads(&mut perception(), &sweep(5.0), true);
    assert!(got[1].1 < 0.0, "{got:?}");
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
fn moving_away_from_where_the_search_stood_reads_as_without_odometry() {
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
    // 5 cm on, another scene: every `search_every`-th image again.
    let mut skipped = 1;
    loop {
        per.predict(&Se2::new(0.45, -0.1, 0.0), &t_robot_camera);
        if per.will_read() {
            break;
        }
        per.skip();
        skipped += 1;
    }
    assert_eq!(skipped + 1, PerceptionConfig::default().search_every);
}
