//! Where the ego and each actor are at a column's firing time within the spin: linear in time between the
//! previous and the current frame, or extrapolated with the speed along the heading, or frozen.

use std::collections::HashMap;

use scene::{ActorState, Pose2, SceneFrame, wrap_angle};

use crate::profile::MountPose;

/// A body's planar pose as an affine function of the time offset `dt` from the reference time:
/// `pose(dt) = (x + vx dt, y + vy dt, heading + yaw_rate dt)`.
///
/// Linear interpolation between two frames is exactly this form (the heading difference taken on the circle),
/// so one type covers interpolated, extrapolated and frozen bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Track {
    /// Pose at the reference time (`dt = 0`), world frame.
    pub at_ref: Pose2,
    /// Velocity, metres per second, world frame.
    pub velocity: [f64; 2],
    /// Heading rate, radians per second.
    pub yaw_rate: f64,
}

impl Track {
    /// Standing still at `pose`.
    pub fn frozen(pose: Pose2) -> Self {
        Self { at_ref: pose, velocity: [0.0, 0.0], yaw_rate: 0.0 }
    }

    /// Moving at `speed_mps` along its heading, not turning.
    pub fn extrapolated(pose: Pose2, speed_mps: f64) -> Self {
        let [c, s] = pose.direction();
        Self { at_ref: pose, velocity: [speed_mps * c, speed_mps * s], yaw_rate: 0.0 }.or_frozen()
    }

    /// The line through `prev` (at `dt_prev_s` < 0) and `cur` (at 0).
    pub fn interpolated(prev: Pose2, dt_prev_s: f64, cur: Pose2) -> Self {
        let span = -dt_prev_s;
        Self {
            at_ref: cur,
            velocity: [(cur.x - prev.x) / span, (cur.y - prev.y) / span],
            yaw_rate: wrap_angle(cur.heading - prev.heading) / span,
        }
        .or_frozen()
    }

    /// A track with a non-finite rate stands still instead (bad simulator input must not poison the BVH).
    fn or_frozen(self) -> Self {
        let finite = self.velocity.iter().all(|v| v.is_finite()) && self.yaw_rate.is_finite();
        if finite { self } else { Self::frozen(self.at_ref) }
    }

    /// The pose `dt_s` seconds after the reference time (negative: before).
    pub fn pose_at(&self, dt_s: f64) -> Pose2 {
        let p = self.at_ref;
        Pose2::new(p.x + self.velocity[0] * dt_s, p.y + self.velocity[1] * dt_s, p.heading + self.yaw_rate * dt_s)
    }
}

/// The sensor's world pose (`world_from_lidar`, planar; the height is the mount's) for the ego box at `ego`.
pub(crate) fn sensor_pose(ego: Pose2, mount: &MountPose) -> Pose2 {
    let (s, c) = ego.heading.sin_cos();
    Pose2::new(
        ego.x + c * mount.x_m - s * mount.y_m,
        ego.y + s * mount.x_m + c * mount.y_m,
        ego.heading + mount.yaw_deg.to_radians(),
    )
}

/// How everything moves during one spin: the ego's track and one track per actor of the current frame.
#[derive(Debug, Clone)]
pub(crate) struct SceneMotion {
    /// The ego box's track.
    pub ego: Track,
    /// One per `cur.actors`, same order.
    pub actors: Vec<Track>,
}

impl SceneMotion {
    /// Motion during the spin that ends at `cur.t`. With `distortion` off, everything is frozen at `cur`.
    /// Otherwise bodies present in `prev` (matched by id) move on the line from `prev` to `cur`; the others
    /// (and all bodies when `prev` is `None` or not earlier than `cur`) move with their speed along their
    /// heading. Actors that are in `prev` only are gone: they are not in the world.
    pub fn new(distortion: bool, prev: Option<&SceneFrame>, cur: &SceneFrame) -> Self {
        if !distortion {
            return Self {
                ego: Track::frozen(cur.ego.pose()),
                actors: cur.actors.iter().map(|a| Track::frozen(a.bbox.pose())).collect(),
            };
        }
        let prev = prev.filter(|p| p.t < cur.t && (cur.t - p.t).is_finite());
        let Some(prev) = prev else {
            return Self {
                ego: Track::extrapolated(cur.ego.pose(), cur.ego.speed),
                actors: cur.actors.iter().map(|a| Track::extrapolated(a.bbox.pose(), a.speed)).collect(),
            };
        };
        let dt_prev = prev.t - cur.t;
        let before: HashMap<&str, &ActorState> = prev.actors.iter().map(|a| (a.id.as_str(), a)).collect();
        let actors = cur
            .actors
            .iter()
            .map(|a| match before.get(a.id.as_str()) {
                Some(p) => Track::interpolated(p.bbox.pose(), dt_prev, a.bbox.pose()),
                None => Track::extrapolated(a.bbox.pose(), a.speed),
            })
            .collect();
        Self { ego: Track::interpolated(prev.ego.pose(), dt_prev, cur.ego.pose()), actors }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_takes_the_short_way_round() {
        let prev = Pose2::new(0.0, 0.0, 3.1);
        let cur = Pose2::new(1.0, 2.0, -3.1);
        let track = Track::interpolated(prev, -0.1, cur);
        let mid = track.pose_at(-0.05);
        assert!((mid.x - 0.5).abs() < 1e-12 && (mid.y - 1.0).abs() < 1e-12, "{mid:?}");
        let want = std::f64::consts::PI;
        assert!(wrap_angle(mid.heading - want).abs() < 1e-9, "heading {} (want +-pi)", mid.heading);
        let start = track.pose_at(-0.1);
        assert!((start.x - prev.x).abs() < 1e-12 && wrap_angle(start.heading - prev.heading).abs() < 1e-9, "{start:?}");
    }

    #[test]
    fn extrapolation_moves_along_the_heading() {
        let t = Track::extrapolated(Pose2::new(5.0, 0.0, std::f64::consts::FRAC_PI_2), 15.0);
        let p = t.pose_at(-0.1);
        assert!((p.x - 5.0).abs() < 1e-12 && (p.y + 1.5).abs() < 1e-12, "{p:?}");
        assert_eq!(Track::extrapolated(Pose2::new(0.0, 0.0, 0.0), f64::NAN).velocity, [0.0, 0.0]);
    }

    #[test]
    fn sensor_sits_at_the_mount_offset() {
        let mount = MountPose { x_m: 1.0, y_m: 0.5, z_m: 1.8, yaw_deg: 90.0 };
        let s = sensor_pose(Pose2::new(10.0, 0.0, std::f64::consts::FRAC_PI_2), &mount);
        assert!((s.x - 9.5).abs() < 1e-12 && (s.y - 1.0).abs() < 1e-12, "{s:?}");
        assert!((s.heading - std::f64::consts::PI).abs() < 1e-12);
    }
}
