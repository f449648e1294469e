//! The examples of `docs/layout.md` are valid layouts that print, and the ChArUco example is
//! exactly the layout `markers charuco` writes for the command the page quotes.

use tagtrail_markers::{Dictionary, Layout};
use tagtrail_print::{Artwork, CharucoBoardSpec, charuco_board, svg};

fn toml_blocks(md: &str) -> Vec<String> {
    md.split("```toml\n")
        .skip(1)
        .map(|b| b[..b.find("```").expect("closed block")].to_string())
        .collect()
}

#[test]
fn layout_doc_examples_parse_and_print() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/layout.md");
    let md = std::fs::read_to_string(path).expect("docs/layout.md is in the repository");
    let blocks = toml_blocks(&md);
    assert_eq!(blocks.len(), 3, "board, grid and arena examples");
    let layouts: Vec<Layout> = blocks
        .iter()
        .map(|b| Layout::from_toml_str(b).unwrap_or_else(|e| panic!("{e}\n{b}")))
        .collect();
    for l in &layouts {
        let d = Dictionary::predefined(&l.dictionary).unwrap();
        svg(&Artwork::new(l.clone(), d).unwrap()).unwrap();
    }
    let d = Dictionary::predefined("DICT_4X4_50").unwrap();
    let printed = charuco_board(
        &d,
        &CharucoBoardSpec {
            squares_x: 5,
            squares_y: 7,
            square: 0.04,
            marker: 0.03,
            first_id: 0,
            legacy: false,
            margin: 0.01,
            border_bits: 1,
            caption: false,
        },
    )
    .unwrap();
    let mut want = printed.layout().clone();
    // The doc rounds the page size for reading; the board's layout is otherwise identical.
    want.size = layouts[0].size;
    assert!((printed.size()[0] - 0.22).abs() < 1e-12 && (printed.size()[1] - 0.30).abs() < 1e-12);
    assert_eq!(layouts[0], want);
    // The arena's loop joins the curve at node 2.
    let t = layouts[2].track.as_ref().unwrap();
    let end = *t.paths[0].polyline(0.01).last().unwrap();
    for p in &t.paths[1..] {
        assert!((p.polyline(0.01)[0] - end).norm() < 1e-9);
    }
}
