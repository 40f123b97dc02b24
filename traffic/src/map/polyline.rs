//! Polyline offsets for lane outlines and boundaries.

use scene::Point2;

/// The polyline shifted sideways by `offset_m` (positive: to the left of the driving direction), with
/// vertex normals averaged between adjacent segments (mitred, so lanes keep their width through bends).
pub(crate) fn offset_polyline(points: &[Point2], offset_m: f64) -> Vec<Point2> {
    let n = points.len();
    if n < 2 {
        return points.to_vec();
    }
    let seg_normal = |i: usize| {
        let (a, b) = (points[i], points[i + 1]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy);
        if len > 1e-9 { [-dy / len, dx / len] } else { [0.0, 0.0] }
    };
    (0..n)
        .map(|i| {
            let normal = if i == 0 {
                seg_normal(0)
            } else if i == n - 1 {
                seg_normal(n - 2)
            } else {
                let (a, b) = (seg_normal(i - 1), seg_normal(i));
                let sum = [a[0] + b[0], a[1] + b[1]];
                let dot = sum[0] * a[0] + sum[1] * a[1];
                // Mitre: scale so the offset measured along each segment's normal stays `offset_m`;
                // limited where the polyline folds back on itself.
                if dot.abs() > 0.2 { [sum[0] / dot, sum[1] / dot] } else { b }
            };
            [points[i][0] + normal[0] * offset_m, points[i][1] + normal[1] * offset_m]
        })
        .collect()
}

/// A lane outline of width `width_m` around its centreline, counter-clockwise.
pub(crate) fn lane_polygon(centerline: &[Point2], width_m: f64) -> Vec<Point2> {
    let mut poly = offset_polyline(centerline, -width_m / 2.0);
    let mut left = offset_polyline(centerline, width_m / 2.0);
    left.reverse();
    poly.extend(left);
    poly
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_of_a_right_angle_keeps_the_distance_to_both_legs() {
        let line = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        let left = offset_polyline(&line, 1.0);
        assert_eq!(left[0], [0.0, 1.0]);
        assert!((left[1][0] - 9.0).abs() < 1e-12 && (left[1][1] - 1.0).abs() < 1e-12, "{:?}", left[1]);
        assert_eq!(left[2], [9.0, 10.0]);
    }

    #[test]
    fn lane_polygon_is_counter_clockwise() {
        let poly = lane_polygon(&[[0.0, 0.0], [10.0, 0.0]], 2.0);
        let area2: f64 = (0..poly.len()).map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
            a[0] * b[1] - b[0] * a[1]
        }).sum();
        assert!((area2 / 2.0 - 20.0).abs() < 1e-9, "signed area {}", area2 / 2.0);
    }
}
