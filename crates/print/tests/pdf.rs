//! PDF output: well-formed (header, trailer, every cross-reference entry), the expected
//! pages, and page boxes of the artwork's exact size.

mod common;

use common::*;
use tagtrail_print::units::{MM_PER_M, PT_PER_M, mm};
use tagtrail_print::*;

/// The declared size must equal the artwork's. pdf-writer writes reals as the shortest
/// decimal that reads back as the same `f32`, so the declared number is within one `f32`
/// ulp of the exact one (relative 1.2·10⁻⁷; 0.17 µm on a 1.83 m page): allow that, or
/// 1e-6 mm where that is larger.
fn assert_size_pt(declared_pt: f64, metres: f64) {
    let exact = metres * PT_PER_M;
    let ulp = (exact as f32).abs() * f32::EPSILON;
    let tol_pt = (1e-6 / MM_PER_M * PT_PER_M).max(ulp as f64);
    assert!(
        (declared_pt - exact).abs() <= tol_pt,
        "declared {declared_pt} pt, exact {exact} pt ({} mm off)",
        (declared_pt - exact).abs() / PT_PER_M * MM_PER_M
    );
    // And so within a micrometre of the true size, whatever the page.
    assert!((declared_pt - exact).abs() / PT_PER_M < 1e-6);
}

#[test]
fn exact_pages_have_the_artwork_size() {
    for art in [
        single("DICT_6X6_250", 23, 50.0, false),
        single("DICT_4X4_50", 0, 12.7, true),
        grid(),
        charuco(true),
        arena(),
    ] {
        let bytes = pdf(std::slice::from_ref(&art), &PageMode::Exact).unwrap();
        check_xref(&bytes);
        assert_eq!(page_count(&bytes), 1);
        let boxes = media_boxes(&bytes);
        // One page box; the form XObject's BBox is not a MediaBox.
        assert_eq!(boxes.len(), 1);
        let b = boxes[0];
        assert_eq!((b[0], b[1]), (0.0, 0.0));
        assert_size_pt(b[2], art.size()[0]);
        assert_size_pt(b[3], art.size()[1]);
    }
}

#[test]
fn a_sheet_of_several_pages() {
    let pages = sheet();
    assert_eq!(
        pages.len(),
        2,
        "15 markers of 40 mm: 12 on the first A4 page"
    );
    let bytes = pdf(&pages, &PageMode::Exact).unwrap();
    check_xref(&bytes);
    assert_eq!(page_count(&bytes), 2);
    for b in media_boxes(&bytes) {
        assert_size_pt(b[2], 0.210);
        assert_size_pt(b[3], 0.297);
    }
    let text = ascii(&bytes);
    assert!(
        text.contains("(DICT_5X5_100, id 3, 40 mm) Tj"),
        "captions are Helvetica text"
    );
    assert!(text.contains("/BaseFont /Helvetica"));
}

#[test]
fn the_arena_tiles_onto_77_a4_pages_or_35_a3_pages() {
    let art = arena();
    let bytes = pdf(
        std::slice::from_ref(&art),
        &PageMode::Tiled(TileOptions::a4()),
    )
    .unwrap();
    check_xref(&bytes);
    assert_eq!(page_count(&bytes), 77);
    let boxes = media_boxes(&bytes);
    assert_eq!(boxes.len(), 77);
    let a4 = Paper::by_name("A4").unwrap();
    let t = tile(art.size(), &TileOptions::a4()).unwrap();
    let (w, h) = (t.paper.width, t.paper.height);
    assert!([a4.width, a4.height].contains(&w));
    for b in &boxes {
        assert_size_pt(b[2], w);
        assert_size_pt(b[3], h);
    }
    let text = ascii(&bytes);
    assert!(
        text.contains("(A1   row A of A-G, column 1 of 1-11"),
        "page labels"
    );
    assert!(
        text.contains("(100 mm, trim top edge onto A1, align with its dashed line) Tj"),
        "assembly notes"
    );
    // The art is written once and shown by every page.
    assert_eq!(text.matches("/Subtype /Form").count(), 1);
    assert_eq!(text.matches("/A0 Do").count(), 77);

    let a3 = TileOptions {
        paper: Paper::by_name("A3").unwrap(),
        ..TileOptions::a4()
    };
    let bytes = pdf(std::slice::from_ref(&art), &PageMode::Tiled(a3.clone())).unwrap();
    assert_eq!(page_count(&bytes), 35);
    // The e-Yantra arena has markers along the bottom edge only and no track: with blank
    // pages left out, only the bottom row of pages remains.
    let strip = {
        let l = tagtrail_markers::builtin::eyantra2012();
        let d = tagtrail_markers::Dictionary::predefined(&l.dictionary).unwrap();
        Artwork::new(l, d).unwrap()
    };
    let skip = TileOptions {
        skip_blank: true,
        ..a3
    };
    let t = tile(strip.size(), &skip).unwrap();
    let bytes = pdf(std::slice::from_ref(&strip), &PageMode::Tiled(skip)).unwrap();
    let right = strip
        .layout()
        .placed_markers()
        .iter()
        .flat_map(|m| m.corners)
        .map(|c| c.x)
        .fold(0.0, f64::max);
    let top = strip
        .layout()
        .placed_markers()
        .iter()
        .flat_map(|m| m.corners)
        .map(|c| c.y)
        .fold(0.0, f64::max);
    let inked = t
        .tiles
        .iter()
        .filter(|k| k.printed[0] < right && k.printed[1] < top)
        .count();
    assert!(
        inked < t.cols && inked > 3,
        "{inked} of {} x {} pages",
        t.rows,
        t.cols
    );
    assert_eq!(page_count(&bytes), inked);
}

#[test]
fn tiles_show_their_part_of_the_artwork() {
    // The clip rectangle of each page is the tile's printed part placed at the margins.
    let art = arena();
    let opts = TileOptions::a4();
    let t = tile(art.size(), &opts).unwrap();
    let bytes = pdf(std::slice::from_ref(&art), &PageMode::Tiled(opts)).unwrap();
    let text = ascii(&bytes);
    let clips: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.ends_with("re W n"))
        .map(|l| {
            l.split_whitespace()
                .take(4)
                .map(|s| s.parse().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(clips.len(), t.tiles.len());
    for (clip, tile) in clips.iter().zip(&t.tiles) {
        let p = tile.printed;
        let m = t.margin * PT_PER_M;
        assert!((clip[0] - m).abs() < 1e-3);
        assert!((clip[2] - (p[2] - p[0]) * PT_PER_M).abs() < 1e-3);
        assert!((clip[3] - (p[3] - p[1]) * PT_PER_M).abs() < 1e-3);
        assert!(
            (clip[1] + clip[3] - (t.paper.height * PT_PER_M - m)).abs() < 1e-3,
            "top-aligned"
        );
    }
}

#[test]
fn bad_tiling_options_are_errors_not_panics() {
    let art = arena();
    let bad = TileOptions {
        margin: mm(1.0),
        ..TileOptions::a4()
    };
    assert!(pdf(std::slice::from_ref(&art), &PageMode::Tiled(bad)).is_err());
    assert!(pdf(&[], &PageMode::Exact).is_err());
    // A 6 m floor is too big for one PDF page, and fine as tiles.
    let mut l = tagtrail_markers::builtin::builtin_arena();
    l.size = [6.0, 2.0];
    let d = tagtrail_markers::Dictionary::predefined(&l.dictionary).unwrap();
    let big = Artwork::new(l, d).unwrap();
    let e = pdf(std::slice::from_ref(&big), &PageMode::Exact)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at most 5080 mm"), "{e}");
    assert!(pdf(&[big], &PageMode::Tiled(TileOptions::a4())).is_ok());
}

/// Poppler's `pdfinfo` reads our files back (skipped, loudly, where poppler-utils is absent).
#[test]
fn poppler_reads_the_pages() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("print-poppler");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("arena.pdf");
    let art = arena();
    std::fs::write(
        &path,
        pdf(
            std::slice::from_ref(&art),
            &PageMode::Tiled(TileOptions::a4()),
        )
        .unwrap(),
    )
    .unwrap();
    let out = match std::process::Command::new("pdfinfo").arg(&path).output() {
        Ok(o) => o,
        Err(_) => {
            eprintln!(
                "SKIPPED: pdfinfo not found (apt-get install poppler-utils to run this check)"
            );
            return;
        }
    };
    let info = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "pdfinfo failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let field = |name: &str| {
        info.lines()
            .find_map(|l| l.strip_prefix(name).map(|v| v.trim().to_string()))
            .unwrap_or_default()
    };
    assert_eq!(field("Pages:"), "77", "{info}");
    let size = field("Page size:");
    assert!(
        size == "595.276 x 841.89 pts (A4)" || size == "841.89 x 595.276 pts (A4)",
        "{info}"
    );
    let single_path = dir.join("m.pdf");
    std::fs::write(
        &single_path,
        pdf(&[single("DICT_6X6_250", 23, 50.0, true)], &PageMode::Exact).unwrap(),
    )
    .unwrap();
    let out = std::process::Command::new("pdfinfo")
        .arg(&single_path)
        .output()
        .unwrap();
    let info = String::from_utf8_lossy(&out.stdout);
    // 50 mm + 2 cells of 6.25 mm = 62.5 mm = 177.165 pt wide.
    assert!(info.contains("177.165 x"), "{info}");
}

/// Reads a binary PGM (`P5`) as written by `pdftoppm -gray`.
fn read_pgm(path: &std::path::Path) -> (usize, usize, Vec<u8>) {
    let d = std::fs::read(path).unwrap();
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 {
        while d[i].is_ascii_whitespace() {
            i += 1;
        }
        let start = i;
        while !d[i].is_ascii_whitespace() {
            i += 1;
        }
        fields.push(String::from_utf8_lossy(&d[start..i]).into_owned());
    }
    assert_eq!(fields[0], "P5");
    let (w, h): (usize, usize) = (fields[1].parse().unwrap(), fields[2].parse().unwrap());
    (w, h, d[i + 1..].to_vec())
}

/// Poppler draws our PDFs as our rasteriser draws the exact artwork: same size in pixels, and
/// (anti-aliasing aside) the same pixels. Skipped, loudly, without poppler-utils.
#[test]
fn poppler_draws_the_pdf_as_the_exact_artwork() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("print-poppler-draw");
    std::fs::create_dir_all(&dir).unwrap();
    // A 50.8 mm marker at 100 dpi is 200 px, 25 px per cell; the arena at 20 dpi is 1440 px.
    let cases = [
        (single_quiet0("DICT_6X6_250", 23, 50.8), 100.0, "marker", 0),
        (arena(), 20.0, "arena", 20),
    ];
    for (art, dpi, name, max_off) in cases {
        let pdf_path = dir.join(format!("{name}.pdf"));
        std::fs::write(
            &pdf_path,
            pdf(std::slice::from_ref(&art), &PageMode::Exact).unwrap(),
        )
        .unwrap();
        let prefix = dir.join(name);
        let run = std::process::Command::new("pdftoppm")
            .args(["-r", &dpi.to_string(), "-gray", "-singlefile"])
            .arg(&pdf_path)
            .arg(&prefix)
            .status();
        match run {
            Ok(s) => assert!(s.success(), "pdftoppm failed on {name}"),
            Err(_) => {
                eprintln!(
                    "SKIPPED: pdftoppm not found (apt-get install poppler-utils to run this check)"
                );
                return;
            }
        }
        let (w, h, theirs) = read_pgm(&prefix.with_extension("pgm"));
        let ours = rasterize(
            &art,
            &RasterOptions {
                dpi,
                supersample: 4,
            },
        )
        .unwrap();
        assert_eq!((w, h), (ours.width(), ours.height()), "{name}");
        let off = ours
            .as_bytes()
            .iter()
            .zip(&theirs)
            .filter(|(a, b)| a.abs_diff(**b) > 128)
            .count();
        let mean = ours
            .as_bytes()
            .iter()
            .zip(&theirs)
            .map(|(a, b)| a.abs_diff(*b) as f64)
            .sum::<f64>()
            / (w * h) as f64;
        assert!(off <= max_off, "{name}: {off} pixels of {} disagree", w * h);
        assert!(mean < 1.0, "{name}: mean difference {mean}");
    }
}

fn single_quiet0(dict: &str, id: usize, side_mm: f64) -> Artwork {
    let d = tagtrail_markers::Dictionary::predefined(dict).unwrap();
    single_marker(
        &d,
        &SingleMarker {
            id,
            side: mm(side_mm),
            border_bits: 1,
            quiet: Some(0.0),
            caption: false,
        },
    )
    .unwrap()
}
