//! Correspondences of a marker layout (a GridBoard, a ChArUco board's markers, an arena floor,
//! any layout file): every corner of every detected marker that the layout places, with
//! `id = marker id · 4 + corner` (corners TL, TR, BR, BL).

use std::collections::HashMap;

use tagtrail_markers::Layout;

use crate::observation::{Correspondence, MarkerObservation};

/// The layout's marker corners seen among `markers`. A marker id detected twice in one image
/// is ambiguous and left out; ids the layout does not place are ignored.
pub fn layout_correspondences(
    layout: &Layout,
    markers: &[MarkerObservation],
) -> Vec<Correspondence> {
    let placed: HashMap<usize, [nalgebra::Point3<f64>; 4]> = layout
        .placed_markers()
        .into_iter()
        .map(|m| (m.id, m.corners))
        .collect();
    let mut count: HashMap<usize, usize> = HashMap::new();
    for m in markers {
        *count.entry(m.id).or_default() += 1;
    }
    let mut out = vec![];
    for m in markers {
        if count[&m.id] != 1 {
            continue;
        }
        let Some(obj) = placed.get(&m.id) else {
            continue;
        };
        for (k, (o, q)) in obj.iter().zip(&m.corners).enumerate() {
            out.push(Correspondence {
                id: m.id * 4 + k,
                object: *o,
                image: *q,
            });
        }
    }
    out.sort_by_key(|c| c.id);
    out
}
