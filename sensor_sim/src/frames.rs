//! The frames the BEV tensor, map raster and labels share: where the LiDAR sits on the ego, planar rigid
//! transforms between world, ego and LiDAR frames, and the ground height the grid's z is measured from.
//!
//! The ego frame's origin is the ego box's centre at ground level (the ground height under that centre), x
//! forward, y left, z up. The LiDAR frame is the ego frame moved to the mount point and turned by the mount's
//! yaw; it stays level (no roll or pitch), so every transform here is planar plus a z offset.

use scene::Pose2;
use serde::{Deserialize, Serialize};

/// The sensor mount, `ego_from_lidar`: where the LiDAR frame's origin sits in the ego frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgoFromLidar {
    /// Forward of the ego box centre, metres.
    pub x_m: f64,
    /// Left of the ego box centre, metres.
    pub y_m: f64,
    /// Above the ground, metres.
    pub z_m: f64,
    /// Yaw of the LiDAR x axis from the ego's, radians counter-clockwise.
    pub yaw_rad: f64,
}

impl EgoFromLidar {
    /// A mount from its parts.
    pub fn new(x_m: f64, y_m: f64, z_m: f64, yaw_rad: f64) -> Self {
        Self { x_m, y_m, z_m, yaw_rad }
    }

    /// The planar part, `ego_from_lidar`.
    pub fn planar(&self) -> Rigid2 {
        Rigid2::from_pose(Pose2::new(self.x_m, self.y_m, self.yaw_rad))
    }

    /// `world_from_lidar` for an ego whose box centre is at `world_from_ego` (planar part only).
    pub fn world_from_lidar(&self, world_from_ego: Pose2) -> Rigid2 {
        Rigid2::from_pose(world_from_ego).compose(&self.planar())
    }
}

/// A planar rigid transform `a_from_b`: `p_a = R(theta) p_b + t`, stored as `cos`, `sin` and `t`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid2 {
    /// cos(theta).
    pub cos: f64,
    /// sin(theta).
    pub sin: f64,
    /// Translation x, metres.
    pub tx: f64,
    /// Translation y, metres.
    pub ty: f64,
}

impl Rigid2 {
    /// The identity.
    pub const IDENTITY: Self = Self { cos: 1.0, sin: 0.0, tx: 0.0, ty: 0.0 };

    /// `parent_from_local` of a pose expressed in the parent frame.
    pub fn from_pose(pose: Pose2) -> Self {
        let (sin, cos) = pose.heading.sin_cos();
        Self { cos, sin, tx: pose.x, ty: pose.y }
    }

    /// Applies the transform to a point.
    #[inline]
    pub fn apply(&self, x: f64, y: f64) -> [f64; 2] {
        [self.cos * x - self.sin * y + self.tx, self.sin * x + self.cos * y + self.ty]
    }

    /// The rotation angle, radians in (-pi, pi].
    pub fn angle(&self) -> f64 {
        scene::wrap_angle(self.sin.atan2(self.cos))
    }

    /// `a_from_c = self (a_from_b) * other (b_from_c)`.
    pub fn compose(&self, other: &Rigid2) -> Rigid2 {
        let [tx, ty] = self.apply(other.tx, other.ty);
        Rigid2 {
            cos: self.cos * other.cos - self.sin * other.sin,
            sin: self.sin * other.cos + self.cos * other.sin,
            tx,
            ty,
        }
    }

    /// `b_from_a` of `a_from_b`.
    pub fn inverse(&self) -> Rigid2 {
        Rigid2 {
            cos: self.cos,
            sin: -self.sin,
            tx: -(self.cos * self.tx + self.sin * self.ty),
            ty: self.sin * self.tx - self.cos * self.ty,
        }
    }

    /// A pose of the `b` frame mapped into `a`.
    pub fn apply_pose(&self, pose: Pose2) -> Pose2 {
        let [x, y] = self.apply(pose.x, pose.y);
        Pose2::new(x, y, scene::wrap_angle(pose.heading + self.sin.atan2(self.cos)))
    }
}

/// The ground height of the world (the HD map's), metres, at a world position. Heights in the BEV grid and
/// label boxes are measured from it.
pub trait GroundHeight {
    /// Ground height at world `(x, y)`, metres.
    fn ground_height_m(&self, x_world_m: f64, y_world_m: f64) -> f64;
}

/// A flat world: the ground is at one height everywhere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatGround(pub f64);

impl GroundHeight for FlatGround {
    #[inline]
    fn ground_height_m(&self, _x_world_m: f64, _y_world_m: f64) -> f64 {
        self.0
    }
}

impl<F: Fn(f64, f64) -> f64> GroundHeight for F {
    #[inline]
    fn ground_height_m(&self, x_world_m: f64, y_world_m: f64) -> f64 {
        self(x_world_m, y_world_m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    fn close(a: [f64; 2], b: [f64; 2]) -> bool {
        (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12
    }

    #[test]
    fn world_from_lidar_of_ego_heading_north() {
        let mount = EgoFromLidar::new(1.0, 0.0, 1.8, 0.0);
        let world_from_lidar = mount.world_from_lidar(Pose2::new(10.0, 20.0, FRAC_PI_2));
        // The sensor sits 1 m north of the box centre; its x axis points north.
        assert!(close(world_from_lidar.apply(0.0, 0.0), [10.0, 21.0]));
        assert!(close(world_from_lidar.apply(2.0, 0.0), [10.0, 23.0]));
        assert!((world_from_lidar.angle() - FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn inverse_undoes_and_compose_chains() {
        let a = Rigid2::from_pose(Pose2::new(3.0, -2.0, 0.7));
        let b = Rigid2::from_pose(Pose2::new(-1.0, 5.0, -2.1));
        let p = [4.0, 1.5];
        assert!(close(a.inverse().apply(a.apply(p[0], p[1])[0], a.apply(p[0], p[1])[1]), p));
        let bp = b.apply(p[0], p[1]);
        assert!(close(a.compose(&b).apply(p[0], p[1]), a.apply(bp[0], bp[1])));
        let pose = a.apply_pose(Pose2::new(0.0, 0.0, 0.1));
        assert!((pose.heading - 0.8).abs() < 1e-12 && close([pose.x, pose.y], [3.0, -2.0]));
    }
}
