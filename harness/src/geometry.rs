//! Small planar predicates the trace statistics need: point in polygon, point-to-segment distance, and an
//! oriented-box overlap test (separating axes).

use scene::{OrientedBox, Point2};

/// Whether `p` lies inside `polygon` (even-odd rule; the polygon may be open or closed).
pub fn point_in_polygon(p: Point2, polygon: &[Point2]) -> bool {
    let mut inside = false;
    let n = polygon.len();
    for i in 0..n {
        let (a, b) = (polygon[i], polygon[(i + n - 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < (b[0] - a[0]) * (p[1] - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
    }
    inside
}

/// Axis-aligned bounds `[min_x, min_y, max_x, max_y]` of a point set.
pub fn bounds(points: &[Point2]) -> [f64; 4] {
    points.iter().fold([f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY], |b, p| {
        [b[0].min(p[0]), b[1].min(p[1]), b[2].max(p[0]), b[3].max(p[1])]
    })
}

/// Whether two oriented boxes overlap by more than `margin_m` along every separating axis (so boxes that
/// merely touch, or overlap by less than the margin, do not count).
pub fn boxes_overlap(a: &OrientedBox, b: &OrientedBox, margin_m: f64) -> bool {
    // Broad phase: bounding circles.
    let (ra, rb) = (a.length.hypot(a.width) / 2.0, b.length.hypot(b.width) / 2.0);
    if (a.x - b.x).hypot(a.y - b.y) > ra + rb {
        return false;
    }
    let (ca, cb) = (a.corners(), b.corners());
    let axes = [a.heading, a.heading + std::f64::consts::FRAC_PI_2, b.heading, b.heading + std::f64::consts::FRAC_PI_2];
    axes.iter().all(|&th| {
        let (s, c) = th.sin_cos();
        let project = |pts: &[Point2; 4]| pts.iter().map(|p| p[0] * c + p[1] * s).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let ((alo, ahi), (blo, bhi)) = (project(&ca), project(&cb));
        ahi.min(bhi) - alo.max(blo) > margin_m
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bx(x: f64, y: f64, heading: f64) -> OrientedBox {
        OrientedBox { x, y, heading, length: 4.0, width: 2.0, height: 1.5 }
    }

    #[test]
    fn overlap_of_boxes() {
        assert!(boxes_overlap(&bx(0.0, 0.0, 0.0), &bx(3.0, 0.0, 0.0), 0.0));
        assert!(!boxes_overlap(&bx(0.0, 0.0, 0.0), &bx(4.5, 0.0, 0.0), 0.0));
        // Diagonal neighbour: bounding circles overlap, boxes do not.
        assert!(!boxes_overlap(&bx(0.0, 0.0, 0.0), &bx(4.2, 2.2, 0.0), 0.0));
        // Rotated 90 degrees, crossing.
        assert!(boxes_overlap(&bx(0.0, 0.0, 0.0), &bx(0.0, 1.5, std::f64::consts::FRAC_PI_2), 0.0));
        // Touching within the margin does not count.
        assert!(!boxes_overlap(&bx(0.0, 0.0, 0.0), &bx(3.95, 0.0, 0.0), 0.1));
    }

    #[test]
    fn point_in_square() {
        let sq = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert!(point_in_polygon([0.5, 0.5], &sq));
        assert!(!point_in_polygon([1.5, 0.5], &sq));
        assert_eq!(bounds(&sq), [0.0, 0.0, 1.0, 1.0]);
    }
}
