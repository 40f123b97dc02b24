//! The rays of a sweep as plain arrays, and the scene as plain boxes, so that another ray caster (Open3D's
//! `RaycastingScene` in `python/bench_lidar_open3d.py`) can cast exactly the same rays at the same world.

use parry3d::math::{Pose, Vector};
use parry3d::query::Ray;
use rayon::prelude::*;
use scene::{OrientedBox, SceneFrame};
use serde::Serialize;

use super::motion::{SceneMotion, sensor_pose};
use super::{CastScene, beam_direction};
use crate::profile::LidarProfile;
use crate::sweep::Hit;
use crate::world::{box_cuboid, default_height_m};

/// The rays of one sweep, world frame, world frozen at the frame (every ray from the sensor's pose at `t`).
///
/// # Shapes
/// `origins`, `directions`: `[columns * beams, 3]`, column-major (the order `cast_sweep` fires them);
/// directions are unit vectors.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SweepRays {
    /// Ray origins, metres, world frame.
    pub origins: Vec<[f32; 3]>,
    /// Unit directions, world frame.
    pub directions: Vec<[f32; 3]>,
    /// Nothing farther than this is a hit, metres.
    pub max_range_m: f32,
    /// Rays per column: consecutive runs of this many rays share their origin and azimuth (a vertical fan), which
    /// lets the caster query its BVH once per fan, as `cast_sweep` does; 0 for rays without that structure.
    pub fan: usize,
}

/// The rays `cast_sweep` fires for `profile` at `cur` with motion distortion off.
pub fn sweep_rays(profile: &LidarProfile, cur: &SceneFrame) -> SweepRays {
    let lidar = sensor_pose(cur.ego.pose(), &profile.mount);
    let origin = [lidar.x as f32, lidar.y as f32, profile.mount.z_m as f32];
    let beams: Vec<(f64, f64)> = profile.elevations_deg.iter().map(|e| e.to_radians().sin_cos()).collect();
    let mut rays = SweepRays { max_range_m: profile.max_range_m as f32, fan: beams.len(), ..SweepRays::default() };
    for c in 0..profile.columns {
        let yaw = (lidar.heading + profile.column_azimuth_rad(c)).sin_cos();
        for &b in &beams {
            let d = beam_direction(b, yaw);
            rays.origins.push(origin);
            rays.directions.push([d.x, d.y, d.z]);
        }
    }
    rays
}

/// Casts `rays` (world frame) at `cur`'s actors and `statics`, frozen, with the ground: per ray the distance
/// to the nearest hit closer than `rays.max_range_m` and what it hit, `None` for a miss. No minimum range,
/// noise or dropout: the raw geometry, to compare with another caster.
pub fn cast_rays(cur: &SceneFrame, statics: &[OrientedBox], rays: &SweepRays) -> Vec<Option<(f32, Hit)>> {
    let scene = CastScene::new(cur, statics, &SceneMotion::new(false, None, cur), [0.0, 0.0], 0.0);
    let mut poses: Vec<Pose> = Vec::new();
    scene.poses_at(0.0, &mut poses);
    let world = scene.world();
    let n = rays.origins.len();
    if rays.fan > 0 && n.is_multiple_of(rays.fan) && rays.directions.len() == n {
        // One BVH query per vertical fan, then each beam tests only the fan's bodies (as `cast_sweep`).
        let mut out = vec![None; n];
        out.par_chunks_mut(rays.fan).enumerate().for_each_init(Vec::new, |candidates, (c, slots)| {
            let first = c * rays.fan;
            let origin = Vector::from_array(rays.origins[first]);
            let d = rays.directions[first];
            let h = d[0].hypot(d[1]);
            if h > 0.0 {
                world.fan_candidates(origin, [d[0] / h, d[1] / h], rays.max_range_m, candidates);
            } else {
                candidates.clear();
            }
            for (k, slot) in slots.iter_mut().enumerate() {
                let ray = Ray::new(origin, Vector::from_array(rays.directions[first + k]));
                // A vertical ray has no horizontal direction for the fan: cast it alone.
                let hit = if h > 0.0 {
                    world.cast_fan_ray(candidates, &poses, &ray, rays.max_range_m)
                } else {
                    world.cast_ray(&poses, &ray, rays.max_range_m)
                };
                *slot = hit.map(|hit| (hit.toi, hit.hit));
            }
        });
        return out;
    }
    rays.origins
        .par_iter()
        .zip(&rays.directions)
        .map(|(o, d)| {
            let ray = Ray::new(Vector::from_array(*o), Vector::from_array(*d));
            let hit = scene.world().cast_ray(&poses, &ray, rays.max_range_m)?;
            Some((hit.toi, hit.hit))
        })
        .collect()
}

/// One box of the world as another caster builds it: centre, sizes and yaw, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BoxSpec {
    /// Centre `[x, y, z]`, metres (z is half the height: boxes stand on the ground).
    pub center: [f64; 3],
    /// `[length, width, height]`, metres, along the box's heading, across it, up.
    pub size: [f64; 3],
    /// Heading, radians counter-clockwise from +x.
    pub yaw: f64,
    /// `"actor"` or `"static"`.
    pub kind: &'static str,
    /// Index in `cur.actors` or in the statics (as in `Hit`).
    pub index: u32,
}

/// The boxes `cast_sweep` and `cast_rays` see at `cur` (frozen), in their order: actors, then statics; degenerate
/// boxes left out, actors without height given their class's default.
pub fn scene_boxes(cur: &SceneFrame, statics: &[OrientedBox]) -> Vec<BoxSpec> {
    let spec = |b: &OrientedBox, height: f64, kind, index: usize| {
        box_cuboid(b, height).map(|_| BoxSpec {
            center: [b.x, b.y, height / 2.0],
            size: [b.length, b.width, height],
            yaw: b.heading,
            kind,
            index: index as u32,
        })
    };
    let actors = cur.actors.iter().enumerate().filter_map(|(i, a)| {
        let height = if a.bbox.height > 0.0 { a.bbox.height } else { default_height_m(a.class) };
        spec(&a.bbox, height, "actor", i)
    });
    let boxes = statics.iter().enumerate().filter_map(|(i, b)| spec(b, b.height, "static", i));
    actors.chain(boxes).collect()
}

impl BoxSpec {
    /// What a hit on this box is reported as.
    pub fn hit(&self) -> Hit {
        if self.kind == "actor" { Hit::Actor(self.index) } else { Hit::Static(self.index) }
    }
}
