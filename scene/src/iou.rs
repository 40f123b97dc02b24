//! Exact bird's-eye-view rotated IoU of two oriented boxes, by convex polygon clipping.
//!
//! The intersection of two rectangles is a convex polygon of at most 8 vertices: clip one box's corners by the
//! four edge half-planes of the other (Sutherland-Hodgman), then take the shoelace area. Coordinates are shifted
//! to the first box's centre before clipping so that world coordinates far from the origin lose no precision.

use crate::actor::OrientedBox;

/// At most 4 + 4 vertices survive clipping a quadrilateral by four half-planes.
const MAX_VERTICES: usize = 8;

/// A small fixed-capacity polygon, to clip without allocating.
#[derive(Clone, Copy)]
struct Polygon {
    vertices: [[f64; 2]; MAX_VERTICES + 4],
    len: usize,
}

impl Polygon {
    fn empty() -> Self {
        Self { vertices: [[0.0; 2]; MAX_VERTICES + 4], len: 0 }
    }

    fn push(&mut self, p: [f64; 2]) {
        // A convex clip never exceeds MAX_VERTICES; the spare room absorbs rounding-born extras.
        if self.len < self.vertices.len() {
            self.vertices[self.len] = p;
            self.len += 1;
        }
    }

    fn points(&self) -> &[[f64; 2]] {
        &self.vertices[..self.len]
    }
}

/// Corners counter-clockwise, relative to `origin`, metres.
fn corners_relative(b: &OrientedBox, origin: [f64; 2]) -> [[f64; 2]; 4] {
    let shifted = OrientedBox { x: b.x - origin[0], y: b.y - origin[1], ..*b };
    shifted.corners()
}

/// `> 0` when `p` is left of the directed line `a -> b`.
fn cross(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// Keeps the part of `subject` on the left of (or on) the directed line `a -> b`.
fn clip(subject: &Polygon, a: [f64; 2], b: [f64; 2]) -> Polygon {
    let mut out = Polygon::empty();
    let pts = subject.points();
    for (i, &cur) in pts.iter().enumerate() {
        let prev = pts[(i + pts.len() - 1) % pts.len()];
        let (d_cur, d_prev) = (cross(a, b, cur), cross(a, b, prev));
        let (cur_in, prev_in) = (d_cur >= 0.0, d_prev >= 0.0);
        if cur_in != prev_in {
            // The edge prev -> cur crosses the line; d_prev - d_cur != 0 because their signs differ.
            let s = d_prev / (d_prev - d_cur);
            out.push([prev[0] + s * (cur[0] - prev[0]), prev[1] + s * (cur[1] - prev[1])]);
        }
        if cur_in {
            out.push(cur);
        }
    }
    out
}

/// Shoelace area of a simple polygon, m^2 (positive for counter-clockwise vertices).
fn signed_area(pts: &[[f64; 2]]) -> f64 {
    let n = pts.len();
    let twice: f64 = (0..n)
        .map(|i| {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum();
    0.5 * twice
}

/// Area of the intersection of two oriented boxes in the bird's-eye view, m^2 (heights ignored).
pub fn intersection_area(a: &OrientedBox, b: &OrientedBox) -> f64 {
    // Bounding circles apart: nothing to clip (most pairs of a frame).
    let reach = 0.5 * (a.length.hypot(a.width) + b.length.hypot(b.width));
    if (b.x - a.x).hypot(b.y - a.y) >= reach {
        return 0.0;
    }
    let origin = [a.x, a.y];
    let mut poly = Polygon::empty();
    for p in corners_relative(a, origin) {
        poly.push(p);
    }
    let clipper = corners_relative(b, origin);
    for i in 0..4 {
        if poly.len < 3 {
            return 0.0;
        }
        poly = clip(&poly, clipper[i], clipper[(i + 1) % 4]);
    }
    if poly.len < 3 { 0.0 } else { signed_area(poly.points()).max(0.0) }
}

/// Bird's-eye-view rotated intersection over union of two oriented boxes, in [0, 1] (heights ignored).
///
/// 0 when the boxes do not intersect, and 0 as well when the union has no area (degenerate boxes).
pub fn rotated_iou(a: &OrientedBox, b: &OrientedBox) -> f64 {
    let area_a = a.length * a.width;
    let area_b = b.length * b.width;
    let inter = intersection_area(a, b);
    let union = area_a + area_b - inter;
    if union > 0.0 && union.is_finite() { (inter / union).clamp(0.0, 1.0) } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    fn bx(x: f64, y: f64, heading: f64, length: f64, width: f64) -> OrientedBox {
        OrientedBox { x, y, heading, length, width, height: 0.0 }
    }

    fn random_box(rng: &mut ChaCha8Rng, spread_m: f64) -> OrientedBox {
        bx(
            rng.random_range(-spread_m..spread_m),
            rng.random_range(-spread_m..spread_m),
            rng.random_range(-PI..PI),
            rng.random_range(0.5..6.0),
            rng.random_range(0.3..3.0),
        )
    }

    fn inside(b: &OrientedBox, p: [f64; 2]) -> bool {
        let (s, c) = b.heading.sin_cos();
        let (dx, dy) = (p[0] - b.x, p[1] - b.y);
        (c * dx + s * dy).abs() <= b.length / 2.0 && (-s * dx + c * dy).abs() <= b.width / 2.0
    }

    #[test]
    fn intersection_matches_a_monte_carlo_estimate_on_1000_random_pairs() {
        const SAMPLES: usize = 4000;
        let mut rng = ChaCha8Rng::seed_from_u64(20240501);
        for pair in 0..1000 {
            // Far from the origin, to exercise the shift to a's centre.
            let a = random_box(&mut rng, 0.5);
            let b = random_box(&mut rng, 3.0);
            let a = bx(a.x + 1000.0, a.y - 500.0, a.heading, a.length, a.width);
            let b = bx(b.x + 1000.0, b.y - 500.0, b.heading, b.length, b.width);
            // Fraction of `a` covered by `b`: binomial with p = exact / area(a).
            let (s, c) = a.heading.sin_cos();
            let hits = (0..SAMPLES)
                .filter(|_| {
                    let u = rng.random_range(-0.5..0.5) * a.length;
                    let v = rng.random_range(-0.5..0.5) * a.width;
                    inside(&b, [a.x + c * u - s * v, a.y + s * u + c * v])
                })
                .count();
            let estimate = hits as f64 / SAMPLES as f64;
            let p = (intersection_area(&a, &b) / (a.length * a.width)).clamp(0.0, 1.0);
            let tol = 5.0 * (p * (1.0 - p) / SAMPLES as f64).sqrt() + 1.0 / SAMPLES as f64;
            assert!(
                (estimate - p).abs() <= tol,
                "pair {pair}: a = {a:?}, b = {b:?}: exact covered fraction {p}, Monte Carlo {estimate} (tol {tol})"
            );
        }
    }

    #[test]
    fn symmetric_and_invariant_under_a_common_rigid_motion() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for _ in 0..1000 {
            let (a, b) = (random_box(&mut rng, 2.0), random_box(&mut rng, 2.0));
            let iou = rotated_iou(&a, &b);
            assert!((0.0..=1.0).contains(&iou), "a = {a:?}, b = {b:?}: {iou}");
            let swapped = rotated_iou(&b, &a);
            assert!((iou - swapped).abs() < 1e-9, "a = {a:?}, b = {b:?}: {iou} vs swapped {swapped}");
            let (tx, ty, r) =
                (rng.random_range(-100.0..100.0), rng.random_range(-100.0..100.0), rng.random_range(-PI..PI));
            let (s, c) = r.sin_cos();
            let moved =
                |o: &OrientedBox| bx(c * o.x - s * o.y + tx, s * o.x + c * o.y + ty, o.heading + r, o.length, o.width);
            let after = rotated_iou(&moved(&a), &moved(&b));
            assert!((iou - after).abs() < 1e-9, "a = {a:?}, b = {b:?}, motion ({tx}, {ty}, {r}): {iou} vs {after}");
        }
    }

    #[test]
    fn closed_forms() {
        let a = bx(3.0, -2.0, 0.7, 4.0, 2.0);
        assert!((rotated_iou(&a, &a) - 1.0).abs() < 1e-12, "{}", rotated_iou(&a, &a));
        // A quarter turn of a 4 x 2 box overlaps a 2 x 2 square: 4 / (8 + 8 - 4).
        let turned = bx(3.0, -2.0, 0.7 + PI / 2.0, 4.0, 2.0);
        assert!((rotated_iou(&a, &turned) - 4.0 / 12.0).abs() < 1e-12, "{}", rotated_iou(&a, &turned));
        // Shifted by 1 m along the length: (4 - 1) / (4 + 1).
        let g = bx(0.0, 0.0, 0.0, 4.0, 2.0);
        let d = bx(1.0, 0.0, 0.0, 4.0, 2.0);
        assert!((rotated_iou(&g, &d) - 0.6).abs() < 1e-12, "{}", rotated_iou(&g, &d));
        // Touching and apart.
        assert_eq!(rotated_iou(&g, &bx(4.0, 0.0, 0.0, 4.0, 2.0)), 0.0);
        assert_eq!(rotated_iou(&g, &bx(50.0, 0.0, 1.0, 4.0, 2.0)), 0.0);
        // Degenerate box: defined, 0.
        assert_eq!(rotated_iou(&bx(0.0, 0.0, 0.0, 0.0, 0.0), &bx(0.0, 0.0, 0.0, 0.0, 0.0)), 0.0);
    }
}
