//! The report of a synthetic run with a known excursion: the page is self-contained and
//! names everything, the JSON keeps the contract, the PNG has its text drawn with the
//! embedded font.

use tagtrail_evaluate::synth::{Bump, SynthRun, synth_trace};
use tagtrail_evaluate::{EvaluateConfig, Evaluator, GraphOptions, RankRule, TrackGraph, rank};
use tagtrail_report::{
    RunEntry, Summary, deviation_plot, metrics_csv, metrics_json, report_html, svg_to_png,
    track_plot,
};

fn judged() -> (Evaluator, tagtrail_evaluate::RunResult) {
    let track = tagtrail_markers::builtin::builtin_arena().track.unwrap();
    let g = TrackGraph::from_track(&track, None, GraphOptions::default()).unwrap();
    let ev = Evaluator::new(g, EvaluateConfig::default()).unwrap();
    let run = SynthRun {
        noise_m: 0.003,
        bumps: vec![Bump {
            start_m: 0.2,
            length_m: 0.4,
            height_m: 0.06,
        }],
        ..Default::default()
    };
    let t = synth_trace(ev.graph(), ev.route(), &run).unwrap();
    let r = ev.evaluate(&t).unwrap();
    (ev, r)
}

#[test]
fn page_json_csv_and_png() {
    let (ev, r) = judged();
    let ranked = rank(&[&r.metrics], &RankRule::default());
    let summary = Summary {
        title: "test <page>".into(),
        ideal: "builtin".into(),
        graph: ev.graph(),
        route_length_m: ev.route().length(),
        tolerance_m: ev.tolerance(),
        corridor_m: ev.corridor(),
        rule: RankRule::default().to_string(),
        registration_applied: false,
        generator: "test".into(),
        graph_warnings: vec![],
    };
    let entries = vec![
        RunEntry {
            file: "a&b.csv".into(),
            outcome: Ok(&r),
            ranked: Some(ranked[0].clone()),
            notes: vec!["line 3: dropped".into()],
        },
        RunEntry {
            file: "bad.csv".into(),
            outcome: Err("bad.csv: line 2: `x` is not a number".into()),
            ranked: None,
            notes: vec![],
        },
    ];
    let html = report_html(&summary, &entries, 10);
    assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</html>\n"));
    assert!(
        html.contains("test &lt;page&gt;") && html.contains("a&amp;b.csv"),
        "escaped"
    );
    assert!(html.contains("not evaluated: bad.csv: line 2"));
    assert!(html.contains("line 3: dropped"));
    assert!(
        !html.contains("<script") && !html.contains("href=\"http") && !html.contains("src="),
        "self-contained"
    );
    assert_eq!(html.matches("<svg").count(), 2);
    assert!(html.contains("Off-track episodes"));
    let json: serde_json::Value = serde_json::from_str(&metrics_json(&summary, &entries)).unwrap();
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs[0]["rank"], 1);
    assert_eq!(runs[0]["off_track_episodes"], 1);
    assert!((runs[0]["max_deviation_cm"].as_f64().unwrap() - 6.0).abs() < 0.2);
    assert!(runs[1]["rank"].is_null() && runs[1]["error"].is_string());
    let csv = metrics_csv(&entries);
    assert_eq!(csv.lines().count(), 3);
    assert!(
        csv.lines()
            .nth(2)
            .unwrap()
            .contains("\"bad.csv: line 2: `x` is not a number\"")
    );
    // PNG: the map's title is drawn (dark text pixels in the top band).
    let svg = track_plot(ev.graph(), &r, "Title", 600.0);
    let png = svg_to_png(&svg, 1.0, "map").unwrap();
    let img = decode_png(&png);
    let (w, rgb) = (img.0, img.1);
    let top_dark = rgb
        .chunks_exact(3)
        .take(w * 26)
        .filter(|p| p[0] < 90 && p[1] < 90 && p[2] < 90)
        .count();
    assert!(top_dark > 40, "title text drawn: {top_dark} dark pixels");
    let dev = deviation_plot(&r, "Deviation", 900.0, 240.0);
    assert!(svg_to_png(&dev, 2.0, "deviation").is_ok());
    assert!(svg_to_png(&dev, 0.0, "deviation").is_err());
}

/// A minimal PNG decode through resvg's own dependency (tiny-skia), to stay free of codecs.
fn decode_png(png: &[u8]) -> (usize, Vec<u8>) {
    let p = resvg::tiny_skia::Pixmap::decode_png(png).unwrap();
    let rgb = p
        .data()
        .chunks_exact(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    (p.width() as usize, rgb)
}
