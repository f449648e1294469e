//! `tagtrail evaluate`, `rank` and `ideal`: the metrics contract on synthetic runs with known
//! answers, bad input reported per file while the other runs are still ranked, the report
//! directory, the page in headless Chromium, and the real e-Yantra data (skipped, saying
//! SKIPPED, when `../shared/data` is absent).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{fresh_dir, s, tagtrail, text};

use serde_json::Value;
use tagtrail_evaluate::synth::{SynthRun, synth_trace};
use tagtrail_evaluate::{EvaluateConfig, Evaluator, GraphOptions, TrackGraph};
use tagtrail_io::trace::{TraceRow, write_trace};

/// A fresh directory for one test's files.
fn dir(name: &str) -> PathBuf {
    fresh_dir("evaluate-cli", name)
}

fn data() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/eyantra-2012-arena");
    if d.join("Ideal_File.txt").exists() {
        Some(d)
    } else {
        println!("SKIPPED: {} is absent", d.display());
        None
    }
}

/// The built-in arena's track as an e-Yantra ideal file, and the evaluator of it.
fn ideal(d: &Path) -> (PathBuf, Evaluator) {
    let layout = tagtrail_markers::builtin::builtin_arena();
    let track = layout.track.unwrap();
    let f = d.join("ideal.txt");
    let ids: Vec<u32> = (1..=track.paths.len() as u32).collect();
    tagtrail_io::trace::ideal::write_eyantra_ideal(&f, &track, &ids, 0.007).unwrap();
    // What the CLI will build from that file (1.9 cm default line width).
    let read = tagtrail_io::trace::read_ideal(s(&f), &Default::default()).unwrap();
    let g = TrackGraph::from_track(&read.track, Some(&read.branch_ids), GraphOptions::default())
        .unwrap();
    (f, Evaluator::new(g, EvaluateConfig::default()).unwrap())
}

fn write_run(path: &Path, ev: &Evaluator, run: &SynthRun) {
    let t = synth_trace(ev.graph(), ev.route(), run).unwrap();
    let rows: Vec<TraceRow> = t
        .samples()
        .iter()
        .enumerate()
        .map(|(i, s)| TraceRow {
            line: i + 1,
            frame: s.frame,
            heading: s.heading,
            x: s.p.x,
            y: s.p.y,
            t: s.t,
        })
        .collect();
    write_trace(path, &rows).unwrap();
}

fn runs(json: &Value) -> &Vec<Value> {
    json["runs"].as_array().expect("runs")
}

fn by_file<'a>(json: &'a Value, name: &str) -> &'a Value {
    runs(json)
        .iter()
        .find(|r| r["file"].as_str().unwrap().ends_with(name))
        .unwrap_or_else(|| panic!("{name} in {json}"))
}

#[test]
fn evaluate_ranks_runs_and_writes_the_metrics_contract() {
    let d = dir("contract");
    let (ideal, ev) = ideal(&d);
    let c7 = {
        let g = ev.graph();
        let n = g.node_index(7).unwrap();
        ev.route().length() - g.node_distance(n, g.finish())
    };
    write_run(
        &d.join("clean.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.003,
            ..Default::default()
        },
    );
    write_run(
        &d.join("cut.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.003,
            shortcut: Some((c7 - 0.2, c7 + 0.2)),
            ..Default::default()
        },
    );
    write_run(
        &d.join("stopped.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.003,
            stop_at: 0.6,
            ..Default::default()
        },
    );
    // The clean run again, with a header row and metres.
    let clean = std::fs::read_to_string(d.join("clean.csv")).unwrap();
    let mut header = String::from("frame,heading_deg,x_m,y_m,time_s\n");
    for l in clean.lines() {
        let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        header.push_str(&format!(
            "{},{},{},{},{}\n",
            f[0],
            f[1],
            f[2] / 100.0,
            f[3] / 100.0,
            f[4]
        ));
    }
    std::fs::write(d.join("header.csv"), header).unwrap();
    let (json, csv, html) = (d.join("m.json"), d.join("m.csv"), d.join("r.html"));
    let files = ["stopped.csv", "cut.csv", "clean.csv", "header.csv"].map(|f| d.join(f));
    let mut args = vec![
        "evaluate",
        "--ideal",
        s(&ideal),
        "--json",
        s(&json),
        "--csv",
        s(&csv),
        "--report",
        s(&html),
    ];
    args.extend(files.iter().map(|p| s(p)));
    let o = tagtrail(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    // In rank order: the two clean copies tie for first, then the shortcut, then the stop.
    let order: Vec<String> = runs(&doc)
        .iter()
        .map(|r| {
            r["file"]
                .as_str()
                .unwrap()
                .rsplit('/')
                .next()
                .unwrap()
                .to_string()
        })
        .collect();
    assert_eq!(
        order[2..],
        ["cut.csv".to_string(), "stopped.csv".to_string()],
        "{order:?}"
    );
    for name in ["clean.csv", "header.csv"] {
        let r = by_file(&doc, name);
        assert_eq!(r["rank"], 1, "{r}");
        assert_eq!(r["tied"], true);
        assert_eq!(r["finished"], true);
        assert!(r["completion"].as_f64().unwrap() > 0.999);
        assert!(r["mean_deviation_cm"].as_f64().unwrap() < 0.5);
        for k in ["max_deviation_cm", "off_track_s", "skipped_cm", "time_s"] {
            assert!(r[k].is_number(), "{k} in {r}");
        }
    }
    let cut = by_file(&doc, "cut.csv");
    assert_eq!(cut["rank"], 3);
    let skip = cut["skipped_cm"].as_f64().unwrap();
    // Skipped where the 45° chord is outside the corridor around both legs.
    let corridor = cut["corridor_cm"].as_f64().unwrap();
    assert_eq!(
        corridor,
        2.0 * doc["track"]["line_width_cm"].as_f64().unwrap()
    );
    let want = 40.0 - 2.0 * corridor;
    assert!(
        (skip - want).abs() < 0.01 * want + 0.3,
        "skip {skip} vs {want}"
    );
    let stopped = by_file(&doc, "stopped.csv");
    assert_eq!(stopped["finished"], false);
    assert!(
        (stopped["completion"].as_f64().unwrap() - 0.6).abs() < 0.006,
        "{stopped}"
    );
    // The CSV has the header and one row per run; the page holds every run and its plots.
    let csv = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(csv.lines().count(), 5);
    assert!(csv.starts_with("file,rank,tied,finished,completion"));
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(
        page.contains("<svg") && page.contains("cut.csv"),
        "plots and runs"
    );
    assert!(
        !page.contains("<script") && !page.contains("src=\"http"),
        "self-contained"
    );
    assert_eq!(page.matches("<h2 id=\"run-").count(), 4);
}

#[test]
fn bad_inputs_are_reported_per_file_and_the_others_ranked() {
    let d = dir("bad");
    let (ideal, ev) = ideal(&d);
    write_run(&d.join("good.csv"), &ev, &SynthRun::default());
    let good = std::fs::read_to_string(d.join("good.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    // NaN in two rows.
    let mut nan = lines.clone();
    let bad_row = nan[40].replacen(&nan[40].split(',').nth(2).unwrap().to_string(), "NaN", 1);
    nan[40] = &bad_row;
    std::fs::write(d.join("nan.csv"), nan.join("\n")).unwrap();
    // Unsorted and duplicated frames.
    let mut unsorted = lines.clone();
    unsorted.swap(100, 200);
    unsorted.insert(300, lines[299]);
    std::fs::write(d.join("unsorted.csv"), unsorted.join("\n")).unwrap();
    // The same run in metres, read as centimetres.
    let metres: Vec<String> = lines
        .iter()
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            format!(
                "{},{},{},{},{}",
                f[0],
                f[1],
                f[2] / 100.0,
                f[3] / 100.0,
                f[4]
            )
        })
        .collect();
    std::fs::write(d.join("metres.csv"), metres.join("\n")).unwrap();
    std::fs::write(d.join("empty.csv"), "").unwrap();
    // Every position NaN, and a single row.
    let all_nan: Vec<String> = lines
        .iter()
        .take(50)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            format!("{},{},NaN,nan,{}", f[0], f[1], f[4])
        })
        .collect();
    std::fs::write(d.join("allnan.csv"), all_nan.join("\n")).unwrap();
    std::fs::write(d.join("one.csv"), lines[0]).unwrap();
    std::fs::write(d.join("garbage.csv"), "0,0,1,1,0\n1,0,one,1,0.04\n").unwrap();
    let json = d.join("m.json");
    let names = [
        "good.csv",
        "nan.csv",
        "unsorted.csv",
        "metres.csv",
        "empty.csv",
        "allnan.csv",
        "one.csv",
        "garbage.csv",
        "missing.csv",
    ];
    let paths: Vec<PathBuf> = names.iter().map(|n| d.join(n)).collect();
    let mut args = vec!["evaluate", "--ideal", s(&ideal), "--json", s(&json)];
    args.extend(paths.iter().map(|p| s(p)));
    let o = tagtrail(&args);
    assert_eq!(
        o.status.code(),
        Some(1),
        "some runs failed: {}",
        text(&o.stderr)
    );
    let err = text(&o.stderr);
    for (file, what) in [
        ("nan.csv", "NaN or infinite values dropped, at line(s) 41"),
        ("unsorted.csv", "out of order"),
        ("unsorted.csv", "repeated frame"),
        ("metres.csv", "looks like metres"),
        ("empty.csv", "no samples"),
        ("allnan.csv", "no samples"),
        ("one.csv", "at least 2"),
        ("garbage.csv", "line 2"),
        ("missing.csv", "No such file"),
    ] {
        assert!(
            err.lines().any(|l| l.contains(file) && l.contains(what)),
            "{file}: {what}\n{err}"
        );
    }
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for name in ["good.csv", "nan.csv", "unsorted.csv"] {
        let r = by_file(&doc, name);
        assert!(r["rank"].is_number() && r["finished"] == true, "{r}");
    }
    for name in [
        "metres.csv",
        "empty.csv",
        "allnan.csv",
        "one.csv",
        "garbage.csv",
        "missing.csv",
    ] {
        let r = by_file(&doc, name);
        assert!(r["rank"].is_null() && r["error"].is_string(), "{r}");
    }
}

#[test]
fn a_broken_ideal_file_is_an_error_naming_the_node() {
    let d = dir("broken");
    let (ideal, ev) = ideal(&d);
    write_run(&d.join("good.csv"), &ev, &SynthRun::default());
    // The last branch (13 -> 14) is renamed 99 -> 14: it dangles, the finish is cut off.
    let t = std::fs::read_to_string(&ideal).unwrap();
    let fixed: String = t
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split('\t').collect();
            if f[2] == "13" && f[3] == "14" {
                format!("{}\t{}\t99\t14\t{}\n", f[0], f[1], f[4])
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let broken = d.join("broken.txt");
    std::fs::write(&broken, fixed).unwrap();
    let o = tagtrail(&["evaluate", "--ideal", s(&broken), s(&d.join("good.csv"))]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(
        e.contains("broken.txt") && e.contains("node 99") && e.contains("cannot be reached"),
        "{e}"
    );
    let o = tagtrail(&["ideal", "show", s(&ideal)]);
    assert!(o.status.success());
    assert!(
        text(&o.stdout).contains("14 nodes") || text(&o.stdout).contains("nodes"),
        "{}",
        text(&o.stdout)
    );
}

#[test]
fn rank_writes_a_report_directory() {
    let d = dir("rank");
    let (ideal, ev) = ideal(&d);
    write_run(
        &d.join("a.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.004,
            ..Default::default()
        },
    );
    write_run(
        &d.join("b.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.004,
            stop_at: 0.7,
            seed: 2,
            ..Default::default()
        },
    );
    let rep = d.join("report");
    let o = tagtrail(&[
        "rank",
        "--ideal",
        s(&ideal),
        s(&d.join("a.csv")),
        s(&d.join("b.csv")),
        "--report",
        s(&rep),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    for f in [
        "index.html",
        "metrics.json",
        "metrics.csv",
        "plots/01-a-map.svg",
        "plots/01-a-map.png",
        "plots/02-b-deviation.png",
    ] {
        assert!(rep.join(f).exists(), "{f}");
    }
    let png = std::fs::read(rep.join("plots/01-a-map.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let img = tagtrail_io::image::load_rgb(&rep.join("plots/01-a-map.png")).unwrap();
    // 900 px wide at 1.5x; the trace is drawn in green on the track's grey.
    assert_eq!(img.width(), 1350);
    let green = img
        .as_bytes()
        .chunks_exact(3)
        .filter(|p| p[1] > 120 && p[0] < 100 && p[2] < 110)
        .count();
    assert!(green > 2000, "{green} green pixels");
}

/// Headless Chromium draws the page: the ranking table and the plots are there.
#[test]
fn the_page_renders_in_headless_chromium() {
    let Some(chromium) = ["chromium", "chromium-browser"].into_iter().find(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    }) else {
        println!(
            "SKIPPED: headless Chromium is not installed (bash scripts/setup.sh installs Debian's chromium)"
        );
        return;
    };
    let d = dir("chromium");
    let (ideal, ev) = ideal(&d);
    write_run(
        &d.join("a.csv"),
        &ev,
        &SynthRun {
            noise_m: 0.004,
            shortcut: Some((2.0, 2.3)),
            ..Default::default()
        },
    );
    let page = d.join("r.html");
    let o = tagtrail(&[
        "evaluate",
        "--ideal",
        s(&ideal),
        s(&d.join("a.csv")),
        "--report",
        s(&page),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let shot = d.join("shot.png");
    let profile = d.join("profile");
    let url = format!("file://{}", page.display());
    let common = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--hide-scrollbars",
    ];
    let user = format!("--user-data-dir={}", profile.display());
    let o = Command::new(chromium)
        .args(common)
        .args([
            user.as_str(),
            "--window-size=1280,2400",
            &format!("--screenshot={}", shot.display()),
            &url,
        ])
        .output()
        .unwrap();
    assert!(shot.exists(), "no screenshot: {}", text(&o.stderr));
    let img = tagtrail_io::image::load_rgb(&shot).unwrap();
    assert_eq!((img.width(), img.height()), (1280, 2400));
    let px = img.as_bytes().chunks_exact(3);
    let dark = px
        .clone()
        .filter(|p| p[0] < 80 && p[1] < 80 && p[2] < 80)
        .count();
    let red = px
        .clone()
        .filter(|p| p[0] > 150 && p[1] < 90 && p[2] < 90)
        .count();
    let green = px
        .filter(|p| p[1] > 120 && p[0] < 100 && p[2] < 110)
        .count();
    assert!(dark > 5000, "text drawn: {dark}");
    assert!(
        green > 1000 && red > 100,
        "plots drawn: green {green}, red {red}"
    );
    // The parsed page: the ranking table row and both plots.
    let o = Command::new(chromium)
        .args(common)
        .args([user.as_str(), "--dump-dom", &url])
        .output()
        .unwrap();
    let dom = text(&o.stdout);
    assert!(
        dom.contains("<h2>Ranking</h2>")
            && dom.contains("a.csv")
            && dom.matches("<svg").count() >= 2,
        "{}",
        &dom[..dom.len().min(500)]
    );
}

#[test]
fn real_eyantra_runs_are_judged_plausibly() {
    let Some(d) = data() else { return };
    let out = dir("real");
    let json = out.join("m.json");
    let o = tagtrail(&[
        "evaluate",
        "--ideal",
        s(&d.join("Ideal_File.txt")),
        s(&d.join("traces/1.csv")),
        s(&d.join("traces/2.csv")),
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let (r1, r2) = (by_file(&doc, "1.csv"), by_file(&doc, "2.csv"));
    // Run 2 reaches the finish, run 1's trace stops on the top straight, ~45 cm short.
    assert_eq!(r2["finished"], true);
    assert_eq!(r1["finished"], false);
    assert_eq!(
        (r2["rank"].as_u64(), r1["rank"].as_u64()),
        (Some(1), Some(2))
    );
    let p1 = r1["max_progress"].as_f64().unwrap() * doc["route_length_cm"].as_f64().unwrap();
    assert!((1020.0..1060.0).contains(&p1), "run 1 got to {p1} cm");
    for r in [r1, r2] {
        let m = r["mean_deviation_cm"].as_f64().unwrap();
        assert!((1.5..2.3).contains(&m), "mean deviation {m}");
        assert_eq!(r["start_valid"], true);
        assert_eq!(
            r["registration"]["warn"], true,
            "the runs are 2-3 cm off a similarity"
        );
        assert!(
            r["max_deviation_cm"].as_f64().unwrap() > 7.0,
            "the W and the grid entry"
        );
        // Riding 2-3 cm inside the curves is off track, not skipped: most of the route is
        // covered, and the one long skip is the W's second half (the V's right leg and the
        // narrow rectangle, ~57 cm), which both runs leave out.
        let c = r["completion"].as_f64().unwrap();
        let skipped = r["skipped_cm"].as_f64().unwrap();
        assert!(
            c > 0.75 && skipped < 250.0,
            "completion {c}, skipped {skipped}"
        );
        let longest = r["skips"]
            .as_array()
            .unwrap()
            .iter()
            .map(|k| k["length_cm"].as_f64().unwrap())
            .fold(0.0, f64::max);
        assert!((50.0..65.0).contains(&longest), "longest skip {longest} cm");
    }
    // The line sensor 4.5 cm ahead of the marker follows the line more closely.
    let o = tagtrail(&[
        "evaluate",
        "--ideal",
        s(&d.join("Ideal_File.txt")),
        s(&d.join("traces/1.csv")),
        s(&d.join("traces/2.csv")),
        "--reference-offset-cm",
        "4.5",
        "--json",
        s(&json),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let ahead: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for name in ["1.csv", "2.csv"] {
        let (a, b) = (by_file(&doc, name), by_file(&ahead, name));
        let m = b["mean_deviation_cm"].as_f64().unwrap();
        assert!(m < 1.6, "{name}: mean deviation {m} with the offset");
        assert_eq!(
            b["start_valid"], true,
            "{name}: the start zone follows the offset"
        );
        assert!(
            b["completion"].as_f64().unwrap() > a["completion"].as_f64().unwrap(),
            "{name}"
        );
    }
}

#[test]
fn real_artwork_gives_the_ideal_graph() {
    let Some(d) = data() else { return };
    let o = tagtrail(&[
        "ideal",
        "from-image",
        s(&d.join("arena_artwork.png")),
        "--size-cm",
        "182.88",
        "--compare",
        s(&d.join("Ideal_File.txt")),
        "--compare-transform",
        "1.0048,1.69,2.75",
        "--print-json",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let doc: Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    // Ideal_File's 34 nodes and 43 branches, plus the three diagonal bars of the grid
    // (2 junctions and 3 branches each), which the file leaves out.
    assert_eq!(doc["nodes"], 40);
    assert_eq!(doc["branches"], 52);
    let c = &doc["comparison"];
    assert_eq!(c["nodes"].as_array().unwrap().len(), 31);
    assert!(
        c["b_to_a"]["median"].as_f64().unwrap() < 0.001,
        "{}",
        c["b_to_a"]
    );
    assert!(
        c["b_to_a"]["p95"].as_f64().unwrap() < 0.003,
        "{}",
        c["b_to_a"]
    );
    assert!(doc["centre_offset_cm"]["p95"].as_f64().unwrap() < 0.01);
    assert!((doc["extraction"]["line_width_m"].as_f64().unwrap() - 0.0201).abs() < 0.0005);
}
