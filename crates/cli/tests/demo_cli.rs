//! The quick demo end to end: every stage's check passes, the ranking is the designed one,
//! and the report opens in headless Chromium (screenshot checked for drawn content).

mod common;

use std::process::Command;

use common::{fresh_dir, s, tagtrail, text};
use serde_json::Value;

#[test]
fn the_quick_demo_judges_the_competition_as_designed() {
    let d = fresh_dir("demo", "quick");
    let out = d.join("out");
    let o = tagtrail(&["demo", "--quick", "--out", s(&out)]);
    let err = text(&o.stderr);
    assert!(o.status.success(), "demo failed:\n{err}");
    assert!(!err.contains("FAIL"), "{err}");

    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["failures"].as_array().unwrap().len(), 0);
    let runs = summary["runs"].as_array().unwrap();
    let kinds: Vec<&str> = runs.iter().map(|r| r["kind"].as_str().unwrap()).collect();
    assert_eq!(kinds, ["good", "wobbling", "shortcut", "stops"]);
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r["rank"].as_u64(), Some(i as u64 + 1), "{r}");
        let e = &r["localization_error"];
        assert_eq!(e["located"], e["frames"], "{r}");
        assert!(e["mean_m"].as_f64().unwrap() < 0.001, "{r}");
    }
    let cam = &summary["camera"]["error"];
    assert!(cam["fx_rel"].as_f64().unwrap().abs() < 0.005, "{cam}");

    // The report's metrics agree with the designed runs.
    let metrics: Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report/metrics.json")).unwrap())
            .unwrap();
    let by_kind = |k: &str| {
        metrics["runs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["file"].as_str().unwrap().contains(k))
            .unwrap()
            .clone()
    };
    assert_eq!(by_kind("stops")["finished"], false);
    let c = by_kind("stops")["completion"].as_f64().unwrap();
    assert!((c - 0.6).abs() < 0.01, "stopped at {c}");
    let skip = by_kind("shortcut")["skipped_cm"].as_f64().unwrap();
    assert!(skip > 20.0, "the cut across the loop skips track: {skip}");
    assert_eq!(by_kind("good")["skipped_cm"].as_f64(), Some(0.0));
    for f in [
        "arena.pdf",
        "arena.toml",
        "camera.yml",
        "videos/calibration.mp4",
    ] {
        assert!(out.join(f).is_file(), "{f} written");
    }

    screenshot(&out.join("report/index.html"), &d);
}

/// Headless Chromium opens the page without errors and draws the table and plots.
fn screenshot(page: &std::path::Path, d: &std::path::Path) {
    let Some(chromium) = ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    }) else {
        println!(
            "SKIPPED (screenshot): headless Chromium is not installed (bash scripts/setup.sh installs Debian's chromium)"
        );
        return;
    };
    let shot = d.join("report.png");
    let url = format!("file://{}", page.display());
    let user = format!("--user-data-dir={}", d.join("profile").display());
    let common = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--hide-scrollbars",
    ];
    let o = Command::new(chromium)
        .args(common)
        .args([
            user.as_str(),
            "--window-size=1280,1600",
            &format!("--screenshot={}", shot.display()),
            &url,
        ])
        .output()
        .unwrap();
    assert!(shot.exists(), "no screenshot: {}", text(&o.stderr));
    let img = tagtrail_io::image::load_rgb(&shot).unwrap();
    let px = img.as_bytes().chunks_exact(3);
    let dark = px
        .clone()
        .filter(|p| p[0] < 80 && p[1] < 80 && p[2] < 80)
        .count();
    assert!(dark > 5000, "text drawn: {dark}");
    let o = Command::new(chromium)
        .args(common)
        .args([user.as_str(), "--dump-dom", &url])
        .output()
        .unwrap();
    let dom = text(&o.stdout);
    for k in ["good", "wobbling", "shortcut", "stops"] {
        assert!(dom.contains("run-") && dom.contains(k), "{k} in the page");
    }
    assert!(dom.matches("<svg").count() >= 4, "plots in the page");
}
