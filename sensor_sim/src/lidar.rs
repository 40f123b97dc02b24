//! The spinning LiDAR: one sweep of rays per frame, cast column by column at each column's firing time
//! against the ground, the actors and the static boxes, with motion distortion, noise, dropout and
//! intensity, reported in the LiDAR frame at the frame's time.
//!
//! Motion and de-skew: with `realism.motion_distortion` on, column `c` fires at `t + dt_c`,
//! `dt_c` in `(-spin_period_s, 0]`, from where the sensor is then, into a world where every actor is where it is
//! then. Each return is then de-skewed as production drivers do with odometry: the point is moved from the
//! sensor's pose at its firing time into the sensor's pose at `t` (the ego's own motion is known exactly
//! here), so static surfaces come out sharp while the actors' own motion during the spin stays in the data.
//! With it off the world and the ego are frozen at `cur`.
//!
//! Casting: per column, one query of the world's BVH collects the bodies that the column's vertical fan of
//! beams can meet (`World::fan_candidates`); each beam then tests only those, nearest first, against the
//! analytic ground's distance (`World::cast_fan_ray`, the same nearest hit as a per-ray BVH cast).

mod bench_scene;
mod motion;
mod noise;
mod rays;
#[cfg(test)]
mod realism_tests;
#[cfg(test)]
mod tests;

use parry3d::math::{Pose, Real, Vector};
use parry3d::query::Ray;
use rayon::prelude::*;
use scene::{OrientedBox, Pose2, SceneFrame};

pub use bench_scene::bench_scene;
pub use rays::{BoxSpec, SweepRays, cast_rays, scene_boxes, sweep_rays};

use crate::profile::LidarProfile;
use crate::sweep::{Hit, Sweep};
use crate::world::{Body, World, box_cuboid, default_height_m, standing_pose, swept_aabb};
use motion::{SceneMotion, Track, sensor_pose};
use noise::{column_rng, intensity, measured_range};

/// Casts one sweep of `profile` over the spin `(cur.t - spin_period_s, cur.t]`.
///
/// `prev` is the frame before `cur` (for motion distortion; `None`: everything moves with its speed along its
/// heading); `statics` are boxes standing on the ground (buildings), reported as `Hit::Static(index)`. The ego
/// is not in the world (no self-returns). Noise is drawn from ChaCha8 streams keyed by `rng_seed`, `cur.frame`
/// and the column: the same inputs give the same sweep bit for bit, on any number of rayon threads.
///
/// Returns come out column by column (spin order), beams top first within a column.
pub fn cast_sweep(
    profile: &LidarProfile,
    prev: Option<&SceneFrame>,
    cur: &SceneFrame,
    statics: &[OrientedBox],
    rng_seed: u64,
) -> Sweep {
    let motion = SceneMotion::new(profile.realism.motion_distortion, prev, cur);
    let lidar_at_ref = sensor_pose(motion.ego.pose_at(0.0), &profile.mount);
    let scene = CastScene::new(cur, statics, &motion, [lidar_at_ref.x, lidar_at_ref.y], profile.spin_period_s);
    let beams: Vec<(f64, f64)> = profile.elevations_deg.iter().map(|e| e.to_radians().sin_cos()).collect();
    let column =
        Column { profile, scene: &scene, motion: &motion, beams: &beams, lidar_at_ref, rng_seed, frame: cur.frame };

    let mut slots: Vec<Option<Return>> = vec![None; profile.rays_per_sweep()]; // [columns * beams]
    slots.par_chunks_mut(beams.len()).enumerate().for_each_init(Scratch::default, |scratch, (c, out)| {
        column.cast(c as u32, scratch, out);
    });

    let n = slots.iter().filter(|s| s.is_some()).count();
    let mut sweep = Sweep {
        t: cur.t,
        ego: cur.ego.pose(),
        points: Vec::with_capacity(n),
        ranges: Vec::with_capacity(n),
        hits: Vec::with_capacity(n),
        fire_dt: Vec::with_capacity(n),
    };
    for r in slots.into_iter().flatten() {
        sweep.points.push(r.point);
        sweep.ranges.push(r.range_m);
        sweep.hits.push(r.hit);
        sweep.fire_dt.push(r.fire_dt_s);
    }
    sweep
}

/// One return before it joins the sweep.
#[derive(Debug, Clone, Copy)]
struct Return {
    point: [f32; 4],
    range_m: f32,
    hit: Hit,
    fire_dt_s: f32,
}

/// How each body moves: along a track, or not at all.
#[derive(Debug, Clone, Copy)]
enum BodyMotion {
    Moving { track: Track, height_m: f64 },
    Fixed(Pose),
}

/// The world of one sweep in its cast frame (origin at the sensor's position at the reference time), with
/// every body's motion, so that poses can be had at any firing time.
#[derive(Debug, Clone)]
pub(crate) struct CastScene {
    world: World,
    motions: Vec<BodyMotion>,
    origin: [f64; 2],
}

impl CastScene {
    /// Actors of `cur` (moving as `motion` says; a box without height gets its class's default height;
    /// degenerate boxes are left out) then `statics`, in a cast frame at `origin` (world).
    pub(crate) fn new(
        cur: &SceneFrame,
        statics: &[OrientedBox],
        motion: &SceneMotion,
        origin: [f64; 2],
        spin_s: f64,
    ) -> Self {
        let mut bodies = Vec::with_capacity(cur.actors.len() + statics.len());
        let mut motions = Vec::with_capacity(bodies.capacity());
        for (i, (actor, track)) in cur.actors.iter().zip(&motion.actors).enumerate() {
            let height_m = if actor.bbox.height > 0.0 { actor.bbox.height } else { default_height_m(actor.class) };
            let Some(shape) = box_cuboid(&actor.bbox, height_m) else { continue };
            let at = |dt: f64| {
                let p = track.pose_at(dt);
                standing_pose(p.x, p.y, p.heading, height_m, origin)
            };
            bodies.push(Body {
                shape,
                hit: Hit::Actor(i as u32),
                swept_aabb: swept_aabb(&shape, &at(-spin_s), &at(0.0)),
            });
            motions.push(BodyMotion::Moving { track: *track, height_m });
        }
        for (i, b) in statics.iter().enumerate() {
            let Some(shape) = box_cuboid(b, b.height) else { continue };
            let pose = standing_pose(b.x, b.y, b.heading, b.height, origin);
            bodies.push(Body { shape, hit: Hit::Static(i as u32), swept_aabb: swept_aabb(&shape, &pose, &pose) });
            motions.push(BodyMotion::Fixed(pose));
        }
        Self { world: World::new(&bodies), motions, origin }
    }

    /// Every body's cast-frame pose `dt_s` after the reference time, into `out` (cleared first).
    pub(crate) fn poses_at(&self, dt_s: f64, out: &mut Vec<Pose>) {
        out.clear();
        out.extend(self.motions.iter().map(|m| match *m {
            BodyMotion::Moving { track, height_m } => {
                let p = track.pose_at(dt_s);
                standing_pose(p.x, p.y, p.heading, height_m, self.origin)
            }
            BodyMotion::Fixed(pose) => pose,
        }));
    }

    /// The bodies and the ground.
    pub(crate) fn world(&self) -> &World {
        &self.world
    }
}

/// Unit direction of a beam at elevation `(sin, cos)` fired at world azimuth `(sin, cos)`, `f32` as cast.
pub(crate) fn beam_direction(sin_cos_elevation: (f64, f64), sin_cos_yaw: (f64, f64)) -> Vector {
    let (se, ce) = sin_cos_elevation;
    let (sy, cy) = sin_cos_yaw;
    Vector::new((ce * cy) as Real, (ce * sy) as Real, se as Real)
}

/// Per-worker buffers: the bodies' poses at the column's time, the column's candidate bodies.
#[derive(Debug, Default)]
struct Scratch {
    poses: Vec<Pose>,
    candidates: Vec<(Real, u32)>,
}

/// Everything one column needs; shared read-only by the rayon workers.
struct Column<'a> {
    profile: &'a LidarProfile,
    scene: &'a CastScene,
    motion: &'a SceneMotion,
    /// `(sin, cos)` of each beam's elevation.
    beams: &'a [(f64, f64)],
    lidar_at_ref: Pose2,
    rng_seed: u64,
    frame: u64,
}

impl Column<'_> {
    /// Fires column `c` into `out` (one slot per beam; `None` where nothing returns).
    fn cast(&self, c: u32, scratch: &mut Scratch, out: &mut [Option<Return>]) {
        let Scratch { poses, candidates } = scratch;
        let p = self.profile;
        let dt = p.column_dt_s(c);
        self.scene.poses_at(dt, poses);
        let lidar = sensor_pose(self.motion.ego.pose_at(dt), &p.mount);
        let origin = self.scene.origin;
        let mount_z = p.mount.z_m;
        let from = [lidar.x - origin[0], lidar.y - origin[1], mount_z]; // cast frame, metres
        let ray_origin = Vector::new(from[0] as Real, from[1] as Real, from[2] as Real);
        let yaw = (lidar.heading + p.column_azimuth_rad(c)).sin_cos();
        let (s_ref, c_ref) = self.lidar_at_ref.heading.sin_cos();
        let mut rng = column_rng(self.rng_seed, self.frame, c);
        let world = self.scene.world();
        world.fan_candidates(ray_origin, [yaw.1 as Real, yaw.0 as Real], p.max_range_m as Real, candidates);

        for (slot, &beam) in out.iter_mut().zip(self.beams) {
            let dir = beam_direction(beam, yaw);
            let ray = Ray::new(ray_origin, dir);
            let Some(hit) = world.cast_fan_ray(candidates, poses, &ray, p.max_range_m as Real) else { continue };
            let dir_len = f64::from(dir.length());
            let range_m = f64::from(hit.toi) * dir_len;
            if range_m < p.min_range_m {
                continue;
            }
            let Some(measured_m) = measured_range(&p.realism, &mut rng, range_m) else { continue };
            let cos_incidence = f64::from(hit.normal.dot(dir)) / dir_len;
            let brightness = intensity(&p.realism.intensity, hit.hit, range_m, cos_incidence);
            // The return along the fired ray at the measured range, cast frame ...
            let unit = [f64::from(dir.x) / dir_len, f64::from(dir.y) / dir_len, f64::from(dir.z) / dir_len];
            let at = [0, 1, 2].map(|k| from[k] + measured_m * unit[k]);
            // ... then into the LiDAR frame at the reference time, whose origin is (0, 0, mount_z) there.
            let (x, y, z) = (at[0], at[1], at[2] - mount_z);
            let in_lidar = [c_ref * x + s_ref * y, -s_ref * x + c_ref * y, z];
            *slot = Some(Return {
                point: [in_lidar[0] as f32, in_lidar[1] as f32, in_lidar[2] as f32, brightness],
                range_m: measured_m as f32,
                hit: hit.hit,
                fire_dt_s: dt as f32,
            });
        }
    }
}
