//! A marker's black area as outlines: the closed loops along which black cells meet white
//! ones (or the paper). Filled as one path with the even-odd rule, the outlines give exactly
//! the black cells with no edge inside a black or a white region, so no renderer can show a
//! seam where two cells of one colour meet, and a marker is a handful of polygons however
//! many cells it has.

/// A vertex of the cell grid: `(column, row)` of a cell corner, from the marker's top-left.
pub type GridPoint = (usize, usize);

/// The outlines of the cells that are `false` (black) in a `side`×`side` row-major grid
/// (`true` = white, as `marker_cells`), with the paper around the grid counted as white.
/// Each loop lists its corner vertices only (no vertex in the middle of a straight side);
/// loops run clockwise around black on the page (rows growing downwards).
pub fn black_outlines(cells: &[bool], side: usize) -> Vec<Vec<GridPoint>> {
    debug_assert_eq!(cells.len(), side * side);
    let black = |r: isize, c: isize| {
        r >= 0
            && c >= 0
            && (r as usize) < side
            && (c as usize) < side
            && !cells[r as usize * side + c as usize]
    };
    // Directed boundary edges: each black cell's sides, clockwise, where the neighbour
    // across is not black. Sides between two black cells would cancel and are never made.
    let mut edges: Vec<(GridPoint, GridPoint)> = Vec::new();
    for r in 0..side {
        for c in 0..side {
            let (ri, ci) = (r as isize, c as isize);
            if !black(ri, ci) {
                continue;
            }
            if !black(ri - 1, ci) {
                edges.push(((c, r), (c + 1, r)));
            }
            if !black(ri, ci + 1) {
                edges.push(((c + 1, r), (c + 1, r + 1)));
            }
            if !black(ri + 1, ci) {
                edges.push(((c + 1, r + 1), (c, r + 1)));
            }
            if !black(ri, ci - 1) {
                edges.push(((c, r + 1), (c, r)));
            }
        }
    }
    let mut used = vec![false; edges.len()];
    let mut out = Vec::new();
    for first in 0..edges.len() {
        if used[first] {
            continue;
        }
        let mut path = vec![edges[first].0];
        let mut cur = first;
        used[cur] = true;
        loop {
            let (from, at) = edges[cur];
            if at == edges[first].0 {
                break;
            }
            // Where two black cells touch only at this corner there are two ways on: take
            // the right turn, which keeps each loop around one cell's side of the corner.
            let dir = (
                at.0 as isize - from.0 as isize,
                at.1 as isize - from.1 as isize,
            );
            let right = (-dir.1, dir.0);
            let next = (0..edges.len())
                .filter(|&e| !used[e] && edges[e].0 == at)
                .max_by_key(|&e| {
                    let d = (
                        edges[e].1.0 as isize - at.0 as isize,
                        edges[e].1.1 as isize - at.1 as isize,
                    );
                    d == right
                })
                .expect("boundary edges form closed loops");
            used[next] = true;
            path.push(at);
            cur = next;
        }
        out.push(corners_only(path));
    }
    out
}

/// Drops the vertices where a loop goes straight on.
fn corners_only(path: Vec<GridPoint>) -> Vec<GridPoint> {
    let n = path.len();
    let d = |a: GridPoint, b: GridPoint| (b.0 as isize - a.0 as isize, b.1 as isize - a.1 as isize);
    (0..n)
        .filter(|&i| d(path[(i + n - 1) % n], path[i]) != d(path[i], path[(i + 1) % n]))
        .map(|i| path[i])
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use tagtrail_markers::{Dictionary, marker_cells};

    fn even_odd(loops: &[Vec<GridPoint>], x: f64, y: f64) -> bool {
        let mut inside = false;
        for l in loops {
            for i in 0..l.len() {
                let (a, b) = (l[i], l[(i + 1) % l.len()]);
                let (ax, ay, bx, by) = (a.0 as f64, a.1 as f64, b.0 as f64, b.1 as f64);
                if (ay <= y) != (by <= y) && ax + (y - ay) / (by - ay) * (bx - ax) > x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    #[test]
    fn outlines_hold_exactly_the_black_cells() {
        for d in Dictionary::all_predefined() {
            for border in [1, 2] {
                let n = d.marker_size() + 2 * border;
                for id in [0, d.len() / 3, d.len() - 1] {
                    let cells = marker_cells(&d, id, border).unwrap();
                    let loops = black_outlines(&cells, n);
                    for r in 0..n {
                        for c in 0..n {
                            let black = even_odd(&loops, c as f64 + 0.5, r as f64 + 0.5);
                            assert_eq!(
                                black,
                                !cells[r * n + c],
                                "{} id {id} cell {r},{c}",
                                d.name()
                            );
                        }
                    }
                    // The first loop is the marker's outline.
                    assert_eq!(loops[0], vec![(0, 0), (n, 0), (n, n), (0, n)]);
                    for l in &loops {
                        assert!(l.len() >= 4 && l.len() % 2 == 0);
                    }
                }
            }
        }
    }

    #[test]
    fn corner_touching_cells_make_separate_loops() {
        // Black cells at the top-left and bottom-right of a 2x2 grid touch at one corner.
        let loops = black_outlines(&[false, true, true, false], 2);
        assert_eq!(
            loops,
            vec![
                vec![(0, 0), (1, 0), (1, 1), (0, 1)],
                vec![(1, 1), (2, 1), (2, 2), (1, 2)]
            ]
        );
        assert!(black_outlines(&[true; 9], 3).is_empty());
    }
}
