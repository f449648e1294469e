//! PDF at exact physical size (1 pt = 25.4/72 mm), vector only. Each artwork is written once
//! as a form XObject; a page shows it whole on a page of its own size, or, when tiling, one
//! clipped part of it on ordinary paper with trim marks, dashed alignment lines, a page label
//! and a 100 mm check bar in the margins.
//!
//! Page boxes go through pdf-writer, whose reals are `f32`: a declared page size is within
//! one `f32` step of the exact one (relative 1.2·10⁻⁷, 0.2 µm on a 1.83 m floor). Content
//! streams are exact to 35 nm (`pdf_content`).

use pdf_writer::{Finish, Name, Pdf, Rect, Ref, TextStr};

use crate::PrintError;
use crate::artwork::Artwork;
use crate::pdf_content::scene_ops;
use crate::pdf_tile::{item_boxes, tile_content};
use crate::scene::Scene;
use crate::tiling::{TileOptions, tile};
use crate::units::{MM_PER_M, PT_PER_M, num};

/// How artworks become pages.
#[derive(Debug, Clone, PartialEq)]
pub enum PageMode {
    /// One page per artwork, exactly the artwork's size.
    Exact,
    /// Each artwork tiled onto ordinary paper.
    Tiled(TileOptions),
}

/// Largest page side common readers accept, points (PDF 1.7, Annex C: 200 inches, 5.08 m).
pub const MAX_PAGE_PT: f64 = 14_400.0;

/// Font resource name of Helvetica.
const FONT: Name<'static> = Name(b"F1");

struct PagePlan {
    art: usize,
    size: [f64; 2],
    content: String,
}

/// The PDF of one or more artworks.
pub fn pdf(arts: &[Artwork], mode: &PageMode) -> Result<Vec<u8>, PrintError> {
    if arts.is_empty() {
        return Err(PrintError::invalid("pages", "at least 1", 0));
    }
    let scenes: Vec<Scene> = arts.iter().map(Scene::new).collect::<Result<_, _>>()?;
    let mut plans = Vec::new();
    for (i, scene) in scenes.iter().enumerate() {
        match mode {
            PageMode::Exact if scene.size.iter().any(|&v| v * PT_PER_M > MAX_PAGE_PT) => {
                return Err(PrintError::invalid(
                    "PDF page side",
                    "at most 5080 mm (14 400 pt, the readers' limit): tile it onto paper instead",
                    format!("{} mm", num(scene.size[0].max(scene.size[1]) * MM_PER_M, 1)),
                ));
            }
            PageMode::Exact => plans.push(PagePlan {
                art: i,
                size: scene.size,
                content: format!("/A{i} Do\n"),
            }),
            PageMode::Tiled(opts) => {
                let tiling = tile(scene.size, opts)?;
                let boxes = item_boxes(scene);
                for t in &tiling.tiles {
                    let p = t.printed;
                    let inked = boxes
                        .iter()
                        .any(|b| b[0] < p[2] && b[2] > p[0] && b[1] < p[3] && b[3] > p[1]);
                    if opts.skip_blank && !inked {
                        continue;
                    }
                    plans.push(PagePlan {
                        art: i,
                        size: [tiling.paper.width, tiling.paper.height],
                        content: tile_content(i, scene, &tiling, t),
                    });
                }
            }
        }
    }
    if plans.is_empty() {
        return Err(PrintError::invalid(
            "pages",
            "at least one page with ink (drop --skip-blank)",
            0,
        ));
    }

    let catalog = Ref::new(1);
    let tree = Ref::new(2);
    let font = Ref::new(3);
    let info = Ref::new(4);
    let form = |i: usize| Ref::new(5 + i as i32);
    let first_page = 5 + arts.len() as i32;
    let page_ref = |k: usize| Ref::new(first_page + 2 * k as i32);
    let content_ref = |k: usize| Ref::new(first_page + 2 * k as i32 + 1);

    let mut doc = Pdf::new();
    doc.catalog(catalog).pages(tree);
    doc.pages(tree)
        .kids((0..plans.len()).map(page_ref))
        .count(plans.len() as i32);
    doc.type1_font(font)
        .base_font(Name(b"Helvetica"))
        .encoding_predefined(Name(b"WinAnsiEncoding"));
    doc.document_info(info)
        .title(TextStr(&arts[0].layout().name))
        .creator(TextStr("tagtrail"))
        .producer(TextStr("tagtrail-print"));
    for (i, scene) in scenes.iter().enumerate() {
        let content = scene_ops(scene);
        let mut x = doc.form_xobject(form(i), content.as_bytes());
        x.bbox(pt_rect(scene.size));
        x.resources().fonts().pair(FONT, font);
        x.finish();
    }
    for (k, plan) in plans.iter().enumerate() {
        let mut page = doc.page(page_ref(k));
        page.parent(tree)
            .media_box(pt_rect(plan.size))
            .contents(content_ref(k));
        let mut res = page.resources();
        res.x_objects()
            .pair(Name(format!("A{}", plan.art).as_bytes()), form(plan.art));
        res.fonts().pair(FONT, font);
        res.finish();
        page.finish();
        doc.stream(content_ref(k), plan.content.as_bytes());
    }
    Ok(doc.finish())
}

fn pt_rect(size: [f64; 2]) -> Rect {
    Rect::new(
        0.0,
        0.0,
        (size[0] * PT_PER_M) as f32,
        (size[1] * PT_PER_M) as f32,
    )
}
