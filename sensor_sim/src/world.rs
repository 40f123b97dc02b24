//! What the LiDAR sees: typed cuboids (actors, static boxes) in a parry BVH, and the flat ground `z = 0` handled
//! analytically. Shapes carry no pose: every query takes the bodies' poses at the ray's firing time.
//!
//! Ray casting runs in a *cast frame*: the world frame translated so that its origin is near the sensor, which
//! keeps parry's `f32` coordinates small (SUMO's world coordinates can be kilometres) and hit points accurate
//! to a few micrometres.

use parry3d::bounding_volume::{Aabb, BoundingVolume};
use parry3d::math::{Pose, Real, Rot3, Vector};
use parry3d::partitioning::{Bvh, BvhBuildStrategy, TraversalAction};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::Cuboid;
use scene::{ActorClass, OrientedBox};

use crate::sweep::Hit;

/// One body: its shape, what a hit on it is reported as, and an AABB (cast frame) containing it at every
/// pose it takes during the spin.
#[derive(Debug, Clone, Copy)]
pub struct Body {
    /// The cuboid, centred on its local origin.
    pub shape: Cuboid,
    /// How a hit on it is labelled.
    pub hit: Hit,
    /// Bounds of the body over the whole spin, cast frame.
    pub swept_aabb: Aabb,
}

/// The nearest thing a ray met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance along the ray, in units of the ray's direction (metres for a unit direction).
    pub toi: Real,
    /// What was hit.
    pub hit: Hit,
    /// Unit outward normal of the surface hit, cast frame.
    pub normal: Vector,
}

/// Bodies in a BVH over their swept AABBs, plus the analytic ground.
#[derive(Debug, Clone)]
pub struct World {
    shapes: Vec<Cuboid>,
    hits: Vec<Hit>,
    bvh: Bvh,
}

impl World {
    /// Builds the BVH; body `i` is leaf `i`, and `poses[i]` in queries is its pose.
    pub fn new(bodies: &[Body]) -> Self {
        let bvh = Bvh::from_iter(BvhBuildStrategy::Binned, bodies.iter().map(|b| b.swept_aabb).enumerate());
        Self { shapes: bodies.iter().map(|b| b.shape).collect(), hits: bodies.iter().map(|b| b.hit).collect(), bvh }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Whether there are no bodies (only the ground).
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// Body `i`'s shape.
    pub fn shape(&self, i: usize) -> &Cuboid {
        &self.shapes[i]
    }

    /// Body `i`'s label.
    pub fn hit(&self, i: usize) -> Hit {
        self.hits[i]
    }

    /// The nearest hit with toi `< max_toi` over the ground and every body, each body at `poses[i]` (cast
    /// frame); `None` when the ray meets nothing that close. A ray starting inside a body hits it at 0.
    ///
    /// `poses` must hold one pose per body, each inside that body's swept AABB.
    pub fn cast_ray(&self, poses: &[Pose], ray: &Ray, max_toi: Real) -> Option<RayHit> {
        debug_assert_eq!(poses.len(), self.shapes.len(), "one pose per body");
        let ground = ground_toi(ray).filter(|&t| t < max_toi);
        let cap = ground.unwrap_or(max_toi);
        let body = self.bvh.cast_ray(ray, cap, |leaf, best| {
            let i = leaf as usize;
            self.shapes[i].cast_ray(&poses[i], ray, best, true)
        });
        self.finish(poses, ray, body, ground)
    }

    /// The bodies that a vertical fan of rays from `origin`, all with the horizontal direction `dir_xy` (unit),
    /// can meet within the horizontal distance `max_dist`, as `(horizontal entry distance, body)` sorted by
    /// entry, into `out` (cleared first). One BVH query for a whole column of beams.
    pub fn fan_candidates(&self, origin: Vector, dir_xy: [Real; 2], max_dist: Real, out: &mut Vec<(Real, u32)>) {
        out.clear();
        self.bvh.traverse(|node| match segment_entry_2d(origin, dir_xy, max_dist, node.mins(), node.maxs()) {
            None => TraversalAction::Prune,
            Some(entry) => {
                if let Some(leaf) = node.leaf_data() {
                    out.push((entry, leaf));
                }
                TraversalAction::Continue
            }
        });
        out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    }

    /// [`World::cast_ray`] for a ray of the fan that produced `candidates` ([`World::fan_candidates`]): the
    /// same nearest hit, found by testing only the fan's bodies, nearest entry first.
    pub fn cast_fan_ray(&self, candidates: &[(Real, u32)], poses: &[Pose], ray: &Ray, max_toi: Real) -> Option<RayHit> {
        let ground = ground_toi(ray).filter(|&t| t < max_toi);
        let mut best = ground.unwrap_or(max_toi);
        let horizontal = ray.dir.truncate().length();
        let mut body = None;
        for &(entry, leaf) in candidates {
            // the ray has gone `toi * horizontal` across the ground when it reaches toi
            if entry > best * horizontal {
                break;
            }
            let i = leaf as usize;
            if let Some(toi) = self.shapes[i].cast_ray(&poses[i], ray, best, true).filter(|&t| t < best) {
                best = toi;
                body = Some((leaf, toi));
            }
        }
        self.finish(poses, ray, body, ground)
    }

    fn finish(&self, poses: &[Pose], ray: &Ray, body: Option<(u32, Real)>, ground: Option<Real>) -> Option<RayHit> {
        match body {
            Some((leaf, toi)) => {
                let i = leaf as usize;
                let normal = cuboid_normal(&self.shapes[i], &poses[i], ray.point_at(toi));
                Some(RayHit { toi, hit: self.hits[i], normal })
            }
            None => ground.map(|toi| RayHit { toi, hit: Hit::Ground, normal: Vector::Z }),
        }
    }
}

/// Where the 2-D segment `origin + s * dir`, `s` in `[0, max_dist]`, enters the box `[mins, maxs]` (x and y
/// only), as `s`; `None` if it misses.
fn segment_entry_2d(origin: Vector, dir: [Real; 2], max_dist: Real, mins: Vector, maxs: Vector) -> Option<Real> {
    let (mut enter, mut exit): (Real, Real) = (0.0, max_dist);
    for (o, d, lo, hi) in [(origin.x, dir[0], mins.x, maxs.x), (origin.y, dir[1], mins.y, maxs.y)] {
        if d == 0.0 {
            if o < lo || o > hi {
                return None;
            }
        } else {
            let (a, b) = ((lo - o) / d, (hi - o) / d);
            enter = enter.max(a.min(b));
            exit = exit.min(a.max(b));
        }
    }
    (enter <= exit).then_some(enter)
}

/// Where a ray meets the ground plane `z = 0` from above, if it points down.
pub fn ground_toi(ray: &Ray) -> Option<Real> {
    (ray.dir.z < 0.0 && ray.origin.z >= 0.0).then(|| ray.origin.z / -ray.dir.z)
}

/// The outward normal of the face of `shape` (at `pose`) nearest to `point` (on its surface).
fn cuboid_normal(shape: &Cuboid, pose: &Pose, point: Vector) -> Vector {
    let local = pose.inverse_transform_point(point);
    let h = shape.half_extents;
    let ratio = (local / h).abs();
    let axis = if ratio.x >= ratio.y && ratio.x >= ratio.z {
        Vector::X * local.x.signum()
    } else if ratio.y >= ratio.z {
        Vector::Y * local.y.signum()
    } else {
        Vector::Z * local.z.signum()
    };
    pose.rotation * axis
}

/// Height given to an actor whose box reports none (`height == 0`, as detections and some simulators do).
pub fn default_height_m(class: ActorClass) -> f64 {
    match class {
        ActorClass::Car | ActorClass::Other => 1.5,
        ActorClass::Truck => 3.5,
        ActorClass::Bus => 3.2,
        ActorClass::Motorcycle => 1.4,
        ActorClass::Bicycle => 1.7,
        ActorClass::Pedestrian => 1.75,
    }
}

/// The cuboid of a box standing on the ground, `height_m` tall; `None` for a degenerate box.
pub fn box_cuboid(b: &OrientedBox, height_m: f64) -> Option<Cuboid> {
    let finite = [b.length, b.width, height_m, b.x, b.y, b.heading].iter().all(|v| v.is_finite());
    let positive = b.length > 0.0 && b.width > 0.0 && height_m > 0.0;
    (finite && positive)
        .then(|| Cuboid::new(Vector::new((b.length / 2.0) as Real, (b.width / 2.0) as Real, (height_m / 2.0) as Real)))
}

/// The cast-frame pose of a cuboid whose box has centre `(x, y)` (world) and `heading`, standing on the ground;
/// `origin` is the cast frame's origin in the world.
pub fn standing_pose(x: f64, y: f64, heading: f64, height_m: f64, origin: [f64; 2]) -> Pose {
    let translation = Vector::new((x - origin[0]) as Real, (y - origin[1]) as Real, (height_m / 2.0) as Real);
    Pose::from_parts(translation, Rot3::from_rotation_z(heading as Real))
}

/// A little slack on swept AABBs, metres, so that `f32` rounding never culls a body the ray touches.
const AABB_MARGIN_M: Real = 1e-3;

/// The AABB of `shape` at every pose in a spin during which its centre moves along the segment `from` -> `to`
/// (cast frame poses); exact for pure translation, a bound by the centre's circle otherwise.
pub fn swept_aabb(shape: &Cuboid, from: &Pose, to: &Pose) -> Aabb {
    let aabb = if from.rotation == to.rotation {
        shape.aabb(from).merged(&shape.aabb(to))
    } else {
        let r = shape.half_extents.truncate().length();
        let hz = shape.half_extents.z;
        let lo = from.translation.min(to.translation) - Vector::new(r, r, hz);
        let hi = from.translation.max(to.translation) + Vector::new(r, r, hz);
        Aabb::new(lo, hi)
    };
    aabb.loosened(AABB_MARGIN_M)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn random_world(rng: &mut ChaCha8Rng, n: usize) -> (World, Vec<Pose>) {
        let mut bodies = Vec::new();
        let mut poses = Vec::new();
        for i in 0..n {
            let b = OrientedBox {
                x: rng.random_range(-60.0..60.0),
                y: rng.random_range(-60.0..60.0),
                heading: rng.random_range(-3.2..3.2),
                length: rng.random_range(0.5..12.0),
                width: rng.random_range(0.5..4.0),
                height: rng.random_range(0.5..8.0),
            };
            let shape = box_cuboid(&b, b.height).expect("non-degenerate");
            let pose = standing_pose(b.x, b.y, b.heading, b.height, [0.0, 0.0]);
            bodies.push(Body { shape, hit: Hit::Static(i as u32), swept_aabb: swept_aabb(&shape, &pose, &pose) });
            poses.push(pose);
        }
        (World::new(&bodies), poses)
    }

    /// The BVH finds exactly the nearest of every shape and the ground (brute force), over 1000 seeded rays.
    #[test]
    fn bvh_cast_matches_brute_force() {
        for seed in 0..5u64 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (world, poses) = random_world(&mut rng, 40);
            for k in 0..1000 {
                let origin =
                    Vector::new(rng.random_range(-5.0..5.0), rng.random_range(-5.0..5.0), rng.random_range(0.2..3.0));
                let dir =
                    Vector::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-0.4..0.2))
                        .normalize();
                let ray = Ray::new(origin, dir);
                let max_toi = 120.0;
                let got = world.cast_ray(&poses, &ray, max_toi);
                let mut want: Option<(Real, Hit)> = ground_toi(&ray).filter(|&t| t < max_toi).map(|t| (t, Hit::Ground));
                for (i, pose) in poses.iter().enumerate() {
                    let t = world.shape(i).cast_ray(pose, &ray, max_toi, true);
                    if let Some(t) = t.filter(|&t| want.is_none_or(|(best, _)| t < best)) {
                        want = Some((t, world.hit(i)));
                    }
                }
                let mut fan = Vec::new();
                let horizontal = dir.truncate().length();
                let dir_xy = if horizontal > 0.0 { [dir.x / horizontal, dir.y / horizontal] } else { [1.0, 0.0] };
                world.fan_candidates(origin, dir_xy, max_toi, &mut fan);
                let by_fan = world.cast_fan_ray(&fan, &poses, &ray, max_toi);
                assert_eq!(by_fan, got, "seed {seed} ray {k}: origin {origin:?} dir {dir:?}: fan candidates {fan:?}");
                let got_pair = got.map(|h| (h.toi, h.hit));
                let agree = match (got_pair, want) {
                    (None, None) => true,
                    (Some((a, ha)), Some((b, hb))) => (a - b).abs() <= 1e-5 && (ha == hb || (a - b).abs() < 1e-6),
                    _ => false,
                };
                assert!(
                    agree,
                    "seed {seed} ray {k}: origin {origin:?} dir {dir:?}: bvh {got_pair:?}, brute force {want:?}"
                );
                if let Some(h) = got.filter(|h| h.toi > 1e-6) {
                    assert!(
                        (h.normal.length() - 1.0).abs() < 1e-5 && h.normal.dot(dir) <= 1e-6,
                        "seed {seed} ray {k}: normal {:?} not outward for dir {dir:?}",
                        h.normal
                    );
                }
            }
        }
    }

    #[test]
    fn ground_is_hit_where_the_plane_is() {
        let ray = Ray::new(Vector::new(1.0, 2.0, 1.8), Vector::new(0.6, 0.0, -0.8));
        let t = ground_toi(&ray).expect("points down");
        assert!((t - 2.25).abs() < 1e-6 && ray.point_at(t).z.abs() < 1e-6, "t {t}");
        assert_eq!(ground_toi(&Ray::new(Vector::new(0.0, 0.0, 1.8), Vector::X)), None);
        let world = World::new(&[]);
        let hit = world.cast_ray(&[], &ray, 2.0);
        assert_eq!(hit, None, "ground at 2.25 is beyond max_toi 2.0");
    }

    #[test]
    fn swept_aabb_contains_the_box_along_a_turning_path() {
        let b = OrientedBox { x: 0.0, y: 0.0, heading: 0.0, length: 4.5, width: 1.8, height: 1.5 };
        let shape = box_cuboid(&b, 1.5).expect("box");
        let from = standing_pose(10.0, 0.0, 0.0, 1.5, [0.0, 0.0]);
        let to = standing_pose(11.0, 0.5, 0.4, 1.5, [0.0, 0.0]);
        let swept = swept_aabb(&shape, &from, &to);
        for k in 0..=10 {
            let s = k as f64 / 10.0;
            let at = standing_pose(10.0 + s, 0.5 * s, 0.4 * s, 1.5, [0.0, 0.0]);
            let a = shape.aabb(&at);
            assert!(swept.contains(&a), "s {s}: {a:?} not inside {swept:?}");
        }
        assert_eq!(box_cuboid(&OrientedBox { length: 0.0, ..b }, 1.5), None);
    }
}
