//! Strict overlap of two oriented boxes (an intersection of positive area), with parry2d's separating-axis test.
//!
//! Touching boxes (a shared edge or corner) do not overlap: the boxes must interpenetrate by more than
//! [`OVERLAP_TOLERANCE_M`] along every separating axis. parry2d works in `f32`, so the pose of the second box is
//! taken relative to the first in `f64` first; the relative coordinates are small, and `f32` keeps them to
//! well under the tolerance.

use parry2d::math::{Pose, Vector};
use parry2d::query::sat::cuboid_cuboid_find_local_separating_normal_oneway as separation_oneway;
use parry2d::shape::Cuboid;
use scene::{OrientedBox, wrap_angle};

/// Penetration depth, metres, below which two boxes count as touching rather than overlapping.
pub const OVERLAP_TOLERANCE_M: f64 = 1e-4;

/// Signed separation of two boxes in the bird's-eye view, metres: the largest gap along the four face normals
/// (separating axis theorem). Positive: apart by that much; negative: interpenetrating by that much (the
/// penetration depth); 0: touching. Heights are ignored.
pub fn separation(a: &OrientedBox, b: &OrientedBox) -> f64 {
    let (s, c) = a.heading.sin_cos();
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    // a_from_b: b's centre and heading in a's box frame.
    let (bx_in_a, by_in_a) = (c * dx + s * dy, -s * dx + c * dy);
    let heading_in_a = wrap_angle(b.heading - a.heading);
    let a_from_b = Pose::new(Vector::new(bx_in_a as f32, by_in_a as f32), heading_in_a as f32);
    let ca = Cuboid::new(Vector::new((a.length / 2.0) as f32, (a.width / 2.0) as f32));
    let cb = Cuboid::new(Vector::new((b.length / 2.0) as f32, (b.width / 2.0) as f32));
    let (sep_a, _) = separation_oneway(&ca, &cb, &a_from_b);
    let (sep_b, _) = separation_oneway(&cb, &ca, &a_from_b.inverse());
    f64::from(sep_a.max(sep_b))
}

/// Radius of the circle around a box's centre that contains the box, metres.
pub fn bounding_radius(b: &OrientedBox) -> f64 {
    0.5 * b.length.hypot(b.width)
}

/// Whether two boxes overlap with an intersection of positive area (more than [`OVERLAP_TOLERANCE_M`] deep).
///
/// A bounding-circle check rejects distant pairs before the separating-axis test.
pub fn boxes_overlap(a: &OrientedBox, b: &OrientedBox) -> bool {
    let reach = bounding_radius(a) + bounding_radius(b);
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    if dx * dx + dy * dy >= reach * reach {
        return false;
    }
    separation(a, b) < -OVERLAP_TOLERANCE_M
}

#[cfg(test)]
mod tests {
    use super::*;
    use scene::intersection_area;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::{FRAC_PI_4, PI, SQRT_2};

    fn bx(x: f64, y: f64, heading: f64, length: f64, width: f64) -> OrientedBox {
        OrientedBox { x, y, heading, length, width, height: 0.0 }
    }

    #[test]
    fn touching_is_not_overlapping() {
        for (ox, oy) in [(0.0, 0.0), (1234.5, -987.25)] {
            let a = bx(ox, oy, 0.0, 4.0, 2.0);
            let cases = [
                ("shared long edge", bx(ox, oy + 2.0, 0.0, 4.0, 2.0)),
                ("shared short edge", bx(ox + 4.0, oy, 0.0, 4.0, 2.0)),
                ("shared corner", bx(ox + 4.0, oy + 2.0, 0.0, 4.0, 2.0)),
                ("quarter-turned, flush", bx(ox + 3.0, oy, PI / 2.0, 4.0, 2.0)),
                // A unit square turned 45 degrees, its corner on a's front edge.
                ("corner on edge", bx(ox + 2.0 + SQRT_2 / 2.0, oy, FRAC_PI_4, 1.0, 1.0)),
            ];
            for (what, b) in cases {
                assert!(!boxes_overlap(&a, &b), "{what}: a = {a:?}, b = {b:?}, separation {}", separation(&a, &b));
                assert!(!boxes_overlap(&b, &a), "{what} (swapped): a = {a:?}, b = {b:?}");
                assert!(separation(&a, &b).abs() < 1e-5, "{what}: separation {}", separation(&a, &b));
            }
            let pushed = bx(ox + 3.99, oy, 0.0, 4.0, 2.0);
            assert!(boxes_overlap(&a, &pushed), "1 cm deep: a = {a:?}, b = {pushed:?}");
            assert!((separation(&a, &pushed) + 0.01).abs() < 1e-4, "{}", separation(&a, &pushed));
            let corner_in = bx(ox + 2.0 + SQRT_2 / 2.0 - 0.01, oy, FRAC_PI_4, 1.0, 1.0);
            assert!(boxes_overlap(&a, &corner_in), "corner 1 cm in: a = {a:?}, b = {corner_in:?}");
            assert!(!boxes_overlap(&a, &bx(ox + 4.01, oy, 0.0, 4.0, 2.0)), "1 cm apart");
        }
    }

    #[test]
    fn agrees_with_the_clipped_intersection_area() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for _ in 0..5000 {
            let mut random = |spread: f64| {
                bx(
                    rng.random_range(-spread..spread) + 500.0,
                    rng.random_range(-spread..spread),
                    rng.random_range(-PI..PI),
                    rng.random_range(0.5..6.0),
                    rng.random_range(0.3..3.0),
                )
            };
            let (a, b) = (random(4.0), random(4.0));
            let area = intersection_area(&a, &b);
            let overlap = boxes_overlap(&a, &b);
            // Area <= depth * diameter, so an area above 1e-3 m^2 means a depth well above the tolerance.
            if area > 1e-3 {
                assert!(overlap, "a = {a:?}, b = {b:?}: area {area} m^2 but no overlap");
            }
            if area == 0.0 {
                assert!(!overlap, "a = {a:?}, b = {b:?}: no area but overlap");
            }
            assert_eq!(overlap, boxes_overlap(&b, &a), "asymmetric: a = {a:?}, b = {b:?}");
        }
    }
}
