//! PNG plots: the SVGs rasterised by resvg with DejaVu Sans embedded (no system fonts, so the
//! pictures are the same on every machine).

use std::sync::{Arc, OnceLock};

use crate::ReportError;

fn fonts() -> Arc<resvg::usvg::fontdb::Database> {
    static DB: OnceLock<Arc<resvg::usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = resvg::usvg::fontdb::Database::new();
        db.load_font_data(dejavu::sans::regular().to_vec());
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    })
    .clone()
}

/// Rasterises an SVG document at `scale` (1 = its pixel size) to PNG bytes.
pub fn svg_to_png(svg: &str, scale: f32, what: &str) -> Result<Vec<u8>, ReportError> {
    if !(scale.is_finite() && scale > 0.0 && scale <= 8.0) {
        return Err(ReportError::InvalidSize {
            name: "scale",
            expected: "in (0, 8]",
            value: scale.to_string(),
        });
    }
    let err = |reason: String| ReportError::Rasterise {
        what: what.to_string(),
        reason,
    };
    let opt = resvg::usvg::Options {
        fontdb: fonts(),
        font_family: "DejaVu Sans".into(),
        ..Default::default()
    };
    let tree = resvg::usvg::Tree::from_str(svg, &opt).map_err(|e| err(e.to_string()))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or_else(|| err("empty size".into()))?;
    let mut pixmap =
        resvg::tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
            err(format!(
                "cannot allocate {}x{}",
                size.width(),
                size.height()
            ))
        })?;
    resvg::render(
        &tree,
        resvg::tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| err(e.to_string()))
}
