//! `tagtrail dock simulate`: the CLI contract on a small batch.

mod common;
use common::{fresh_dir, s, tagtrail, text};

#[test]
fn simulate_writes_the_table_json_and_report() {
    let dir = fresh_dir("dock_cli", "simulate");
    let json = dir.join("results.json");
    let html = dir.join("dock.html");
    let out = tagtrail(&[
        "dock",
        "simulate",
        "--method",
        "curvature",
        "--runs",
        "2",
        "--seed",
        "3",
        "--json",
        s(&json),
        "--report",
        s(&html),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    for row in [
        "mean error [m]",
        "median error [m]",
        "max error [m]",
        "mean heading error [deg]",
        "success rate",
        "mean time [s]",
        "improvement [%]",
    ] {
        assert!(table.contains(row), "{row} missing from\n{table}");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let methods = doc["methods"].as_array().unwrap();
    let names: Vec<&str> = methods
        .iter()
        .map(|m| m["method"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["control", "curvature"]);
    for m in methods {
        assert_eq!(m["runs"], 2);
        for field in [
            "mean_error_m",
            "median_error_m",
            "max_error_m",
            "mean_heading_error_deg",
            "success_rate",
        ] {
            assert!(m[field].as_f64().is_some(), "{field} in {m}");
        }
    }
    // The SLAM-only control is left where navigation stopped: 0.5-0.7 m off.
    let control = methods[0]["mean_error_m"].as_f64().unwrap();
    assert!((0.5..=0.7).contains(&control), "{control}");
    let curvature = methods[1]["mean_error_m"].as_f64().unwrap();
    assert!(curvature < control, "{curvature}");
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.starts_with("<!DOCTYPE html>") && page.matches("<svg").count() >= 4);
}

#[test]
fn unknown_method_is_an_error_naming_the_choices() {
    let out = tagtrail(&["dock", "simulate", "--method", "zigzag", "--runs", "1"]);
    assert_eq!(out.status.code(), Some(2));
    let err = text(&out.stderr);
    assert!(err.contains("zigzag") && err.contains("manhattan"), "{err}");
}
