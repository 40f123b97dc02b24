//! Planar poses and angle helpers.

use nalgebra::{Isometry2, Vector2};
use serde::{Deserialize, Serialize};

/// A point in a planar frame, metres: `[x, y]`.
pub type Point2 = [f64; 2];

/// A planar pose: position in metres, heading in radians counter-clockwise from +x.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose2 {
    /// x, metres.
    pub x: f64,
    /// y, metres.
    pub y: f64,
    /// Heading, radians counter-clockwise from +x.
    pub heading: f64,
}

impl Pose2 {
    /// A pose from its parts.
    pub fn new(x: f64, y: f64, heading: f64) -> Self {
        Self { x, y, heading }
    }

    /// `parent_from_local`: the isometry that maps points of this pose's local frame into the frame the
    /// pose is expressed in.
    pub fn isometry(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(self.x, self.y), self.heading)
    }

    /// Unit vector along the heading.
    pub fn direction(&self) -> Point2 {
        [self.heading.cos(), self.heading.sin()]
    }
}

/// Wraps an angle in radians to (-pi, pi].
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = (a + PI).rem_euclid(TAU) - PI;
    if r <= -PI { r + TAU } else { r }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn wrap_angle_lands_in_half_open_interval() {
        for (a, want) in [(0.0, 0.0), (PI, PI), (-PI, PI), (3.0 * PI, PI), (2.5 * PI, 0.5 * PI), (-0.5 * PI, -0.5 * PI)] {
            let got = wrap_angle(a);
            assert!((got - want).abs() < 1e-12, "wrap_angle({a}) = {got}, want {want}");
        }
    }

    #[test]
    fn isometry_maps_local_x_along_heading() {
        let pose = Pose2::new(1.0, 2.0, PI / 2.0);
        let p = pose.isometry() * nalgebra::Point2::new(3.0, 0.0);
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 5.0).abs() < 1e-12, "{p:?}");
    }
}
