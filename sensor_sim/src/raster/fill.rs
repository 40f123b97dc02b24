//! Cell coverage of polygons and polylines given in cell units (cell `(ix, iy)` spans `[ix, ix + 1) x
//! [iy, iy + 1)`, its centre at `(ix + 0.5, iy + 0.5)`), reported as row spans `(iy, ix_begin, ix_end)`.
//! Only the rows and columns of a shape's bounding box are visited.

/// Calls `span(iy, ix0, ix1)` for the cells `ix0..ix1` of row `iy` whose centres lie inside the polygon
/// (even-odd rule; a centre exactly on a left edge is inside, on a right edge outside). `xs` is scratch.
pub fn fill_polygon(
    poly: &[[f64; 2]],
    nx: usize,
    ny: usize,
    xs: &mut Vec<f64>,
    mut span: impl FnMut(usize, usize, usize),
) {
    if poly.len() < 3 {
        return;
    }
    let (y_lo, y_hi) = poly.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| (lo.min(p[1]), hi.max(p[1])));
    // Rows whose centre is within [y_lo, y_hi].
    let Some((iy0, iy1)) = index_range(y_lo - 0.5, y_hi - 0.5, ny) else { return };
    for iy in iy0..iy1 {
        let yc = iy as f64 + 0.5;
        xs.clear();
        for (k, a) in poly.iter().enumerate() {
            let b = poly[(k + 1) % poly.len()];
            if (a[1] <= yc) != (b[1] <= yc) {
                xs.push(a[0] + (yc - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            // Cells with x0 <= ix + 0.5 < x1.
            let ix0 = clamp_index((pair[0] - 0.5).ceil(), nx);
            let ix1 = clamp_index((pair[1] - 0.5).ceil(), nx);
            if ix0 < ix1 {
                span(iy, ix0, ix1);
            }
        }
    }
}

/// Calls `span(iy, ix, ix + 1)` for every cell whose centre is within `radius` (cell units) of the polyline.
pub fn stroke_polyline(
    line: &[[f64; 2]],
    radius: f64,
    nx: usize,
    ny: usize,
    mut span: impl FnMut(usize, usize, usize),
) {
    let segments = line.windows(2).map(|w| (w[0], w[1]));
    let single = (line.len() == 1).then(|| (line[0], line[0]));
    for (a, b) in segments.chain(single) {
        let Some((ix0, ix1)) = index_range(a[0].min(b[0]) - radius - 0.5, a[0].max(b[0]) + radius - 0.5, nx) else {
            continue;
        };
        let Some((iy0, iy1)) = index_range(a[1].min(b[1]) - radius - 0.5, a[1].max(b[1]) + radius - 0.5, ny) else {
            continue;
        };
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        for iy in iy0..iy1 {
            let yc = iy as f64 + 0.5;
            for ix in ix0..ix1 {
                let xc = ix as f64 + 0.5;
                let t = if len2 > 0.0 { (((xc - a[0]) * dx + (yc - a[1]) * dy) / len2).clamp(0.0, 1.0) } else { 0.0 };
                let (ex, ey) = (a[0] + t * dx - xc, a[1] + t * dy - yc);
                if ex * ex + ey * ey <= radius * radius {
                    span(iy, ix, ix + 1);
                }
            }
        }
    }
}

/// Integer indices `i` in `[lo, hi]` (real bounds), clamped to `0..n`, as a half-open range; `None` if empty.
fn index_range(lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
    let i0 = clamp_index(lo.ceil(), n);
    let i1 = clamp_index(hi.floor() + 1.0, n);
    (i0 < i1).then_some((i0, i1))
}

fn clamp_index(v: f64, n: usize) -> usize {
    if v.is_nan() || v <= 0.0 {
        0
    } else if v >= n as f64 {
        n
    } else {
        v as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells_of_polygon(poly: &[[f64; 2]], n: usize) -> Vec<(usize, usize)> {
        let mut cells = Vec::new();
        fill_polygon(poly, n, n, &mut Vec::new(), |iy, a, b| cells.extend((a..b).map(|ix| (ix, iy))));
        cells.sort();
        cells
    }

    /// The exact answer: the centre-in-polygon test (even-odd) on every cell.
    fn brute_force(poly: &[[f64; 2]], n: usize) -> Vec<(usize, usize)> {
        let inside = |x: f64, y: f64| {
            let mut inside = false;
            for (k, a) in poly.iter().enumerate() {
                let b = poly[(k + 1) % poly.len()];
                if (a[1] <= y) != (b[1] <= y) && x < a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]) {
                    inside = !inside;
                }
            }
            inside
        };
        let mut cells = Vec::new();
        for ix in 0..n {
            for iy in 0..n {
                if inside(ix as f64 + 0.5, iy as f64 + 0.5) {
                    cells.push((ix, iy));
                }
            }
        }
        cells
    }

    #[test]
    fn square_covers_the_cells_whose_centres_it_contains() {
        let square = [[1.2, 2.0], [4.0, 2.0], [4.0, 3.6], [1.2, 3.6]];
        assert_eq!(cells_of_polygon(&square, 10), vec![(1, 2), (1, 3), (2, 2), (2, 3), (3, 2), (3, 3)]);
    }

    #[test]
    fn scanline_matches_brute_force_on_a_concave_clipped_polygon() {
        let poly = [[-3.0, 1.3], [7.7, 0.2], [12.4, 9.9], [5.1, 4.4], [1.9, 11.5]];
        let got = cells_of_polygon(&poly, 10);
        assert_eq!(got, brute_force(&poly, 10));
        assert!(got.len() > 20, "{}", got.len());
    }

    #[test]
    fn polyline_marks_cells_within_the_radius() {
        let mut cells = Vec::new();
        stroke_polyline(&[[0.5, 2.5], [5.5, 2.5], [5.5, 4.5]], 0.5, 10, 10, |iy, a, _| cells.push((a, iy)));
        cells.sort();
        cells.dedup();
        let want: Vec<_> = (0..=5).map(|ix| (ix, 2)).chain([(5, 3), (5, 4)]).collect::<Vec<_>>();
        let mut want = want;
        want.sort();
        assert_eq!(cells, want);
        let mut far = Vec::new();
        stroke_polyline(&[[20.0, 20.0], [30.0, 20.0]], 0.5, 10, 10, |iy, a, _| far.push((a, iy)));
        assert!(far.is_empty());
    }
}
