//! `tagtrail arena`: built-in layouts as TOML that reads back to the same layout, summaries,
//! and the import of e-Yantra ideal files (with the frame correction of the 2012 arena).

mod common;

use std::path::{Path, PathBuf};

use common::{fresh_dir, s, tagtrail, text};

use tagtrail_markers::{Layout, builtin};

/// A fresh directory for one test's files.
fn dir(name: &str) -> PathBuf {
    fresh_dir("arena-cli", name)
}

#[test]
fn builtins_print_as_layout_files() {
    for (name, layout) in [
        ("builtin", builtin::builtin_arena()),
        ("eyantra2012", builtin::eyantra2012()),
    ] {
        let o = tagtrail(&["arena", name]);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert_eq!(
            Layout::from_toml_str(&text(&o.stdout)).unwrap(),
            layout,
            "{name}"
        );
    }
    let d = dir("builtin");
    let f = d.join("a.toml");
    let o = tagtrail(&["arena", "builtin", "-o", s(&f)]);
    assert!(o.status.success());
    assert_eq!(
        tagtrail_io::layout::load_layout(s(&f)).unwrap(),
        builtin::builtin_arena()
    );
}

#[test]
fn show_summarises_a_layout() {
    let o = tagtrail(&["arena", "show", "builtin"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(
        out.contains("markers     28, ids 0-27, side 60 mm"),
        "{out}"
    );
    assert!(
        out.contains(
            "track       18 branches, 14 nodes, 8.135 m long, 20 mm wide, start 1, finish 14"
        ),
        "{out}"
    );
    assert!(out.contains("robot       DICT_7X7_50 id 0, 90 mm"), "{out}");
    let o = tagtrail(&["arena", "show", "eyantra2012", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["markers"], 44);
    assert!(v["track"].is_null());
    let o = tagtrail(&["arena", "show", "no-such-layout.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        text(&o.stderr).contains("no-such-layout.toml"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn import_ideal_builds_the_track() {
    let d = dir("import");
    let ideal = d.join("Ideal.txt");
    std::fs::write(
        &ideal,
        "10\t20\t1\t2\t1\n30\t20\t1\t2\t1\n30\t40\t2\t3\t2\n30\t60\t2\t3\t2\n",
    )
    .unwrap();
    let out = d.join("l.toml");
    let o = tagtrail(&[
        "arena",
        "import-ideal",
        s(&ideal),
        "--base",
        "builtin",
        "--scale",
        "2",
        "--offset-cm=-1,0.5",
        "--width-mm",
        "15",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let l = tagtrail_io::layout::load_layout(s(&out)).unwrap();
    let t = l.track.unwrap();
    assert_eq!(t.paths.len(), 2);
    assert_eq!(t.width, 0.015);
    // p = 2·p_file + (-1, 0.5) cm, in metres.
    let p = t.paths[0].polyline(1.0)[0];
    assert!(
        (p.x - 0.19).abs() < 1e-12 && (p.y - 0.405).abs() < 1e-12,
        "{p}"
    );
    assert_eq!(l.markers.len(), 28, "the base layout's markers are kept");

    std::fs::write(&ideal, "10\t20\t1\t2\t1\n30\tabc\t1\t2\t1\n").unwrap();
    let o = tagtrail(&["arena", "import-ideal", s(&ideal)]);
    assert_eq!(o.status.code(), Some(2));
    let e = text(&o.stderr);
    assert!(e.contains("Ideal.txt") && e.contains("line 2"), "{e}");
    let o = tagtrail(&["arena", "import-ideal", s(&ideal), "--offset-cm", "1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("--offset-cm must be X,Y"));
}

#[test]
fn import_the_real_2012_ideal_file() {
    let ideal = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/eyantra-2012-arena/Ideal_File.txt");
    if !ideal.exists() {
        eprintln!(
            "SKIPPED: {} not found (../shared is absent)",
            ideal.display()
        );
        return;
    }
    let o = tagtrail(&["arena", "import-ideal", s(&ideal)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("--scale 1.0048 --offset-cm 1.69,2.75"),
        "the frame note is given"
    );
    let l = Layout::from_toml_str(&text(&o.stdout)).unwrap();
    let t = l.track.as_ref().unwrap();
    // 43 branches between 34 nodes (README of the data).
    assert_eq!(t.paths.len(), 43);
    let d = dir("real");
    let out = d.join("arena.toml");
    let o = tagtrail(&[
        "arena",
        "import-ideal",
        s(&ideal),
        "--scale",
        "1.0048",
        "--offset-cm",
        "1.69,2.75",
        "-o",
        s(&out),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        !text(&o.stderr).contains("note:"),
        "no note once the frame is given"
    );
    // The imported arena prints.
    let pdf = d.join("arena.pdf");
    let o = tagtrail(&["markers", "arena", s(&out), "-o", s(&pdf), "--skip-blank"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
}
