//! Sweep geometry on hand-built and seeded random scenes: points on the surfaces they claim at their firing
//! times, occlusion, empty sky, range limits, motion distortion. Helpers shared with `realism_tests`.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scene::{ActorClass, ActorState, EgoState, OrientedBox, SceneFrame, wrap_angle};

use super::*;

pub(super) fn ego_at(x: f64, y: f64, heading: f64, speed: f64) -> EgoState {
    EgoState { id: "ego".into(), x, y, heading, speed, length: 4.6, width: 1.9, height: 1.6 }
}

pub(super) fn actor(id: &str, bbox: OrientedBox, speed: f64) -> ActorState {
    ActorState { id: id.into(), class: ActorClass::Car, bbox, speed }
}

pub(super) fn car_box(x: f64, y: f64, heading: f64) -> OrientedBox {
    OrientedBox { x, y, heading, length: 4.5, width: 1.8, height: 1.5 }
}

pub(super) fn frame(t: f64, ego: EgoState, actors: Vec<ActorState>) -> SceneFrame {
    SceneFrame { frame: (t * 10.0).round() as u64, t, ego, actors, signals: Vec::new() }
}

pub(super) fn ideal(name: &str) -> LidarProfile {
    LidarProfile::builtin(name).expect("builtin profile").without_noise()
}

pub(super) fn frozen(mut p: LidarProfile) -> LidarProfile {
    p.realism.motion_distortion = false;
    p
}

/// Signed distance from a world point to a box standing on the ground (negative inside).
fn box_distance(p: [f64; 3], x: f64, y: f64, heading: f64, size: [f64; 3]) -> f64 {
    let (s, c) = heading.sin_cos();
    let (dx, dy) = (p[0] - x, p[1] - y);
    let local = [c * dx + s * dy, -s * dx + c * dy, p[2] - size[2] / 2.0];
    let q: Vec<f64> = (0..3).map(|k| local[k].abs() - size[k] / 2.0).collect();
    let outside = q.iter().map(|v| v.max(0.0).powi(2)).sum::<f64>().sqrt();
    outside + q.iter().cloned().fold(f64::MIN, f64::max).min(0.0)
}

/// The world pose of a planar pose at `dt` after `cur`, by linear interpolation from `prev` (or the speed).
fn interpolate(
    prev: Option<(f64, f64, f64, f64)>,
    cur: (f64, f64, f64),
    speed: f64,
    t_prev: f64,
    dt: f64,
) -> (f64, f64, f64) {
    match prev {
        Some((x0, y0, h0, _)) => {
            let s = 1.0 + dt / -t_prev; // t_prev < 0: prev's time relative to cur
            (x0 + (cur.0 - x0) * s, y0 + (cur.1 - y0) * s, h0 + wrap_angle(cur.2 - h0) * s)
        }
        None => (cur.0 + speed * cur.2.cos() * dt, cur.1 + speed * cur.2.sin() * dt, cur.2),
    }
}

/// `world_from_lidar` for the ego at `(x, y, heading)`.
fn lidar_in_world(ego: (f64, f64, f64), m: &crate::profile::MountPose) -> (f64, f64, f64, f64) {
    let (s, c) = ego.2.sin_cos();
    (ego.0 + c * m.x_m - s * m.y_m, ego.1 + s * m.x_m + c * m.y_m, m.z_m, ego.2 + m.yaw_deg.to_radians())
}

fn to_world(l: (f64, f64, f64, f64), p: [f32; 4]) -> [f64; 3] {
    let (s, c) = l.3.sin_cos();
    let (x, y, z) = (f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
    [l.0 + c * x - s * y, l.1 + s * x + c * y, l.2 + z]
}

/// A random scene far from the world origin: a moving, turning ego, 24 actors (some only in `cur`, one
/// only in `prev`), 3 buildings.
fn random_scene(seed: u64) -> (SceneFrame, SceneFrame, Vec<OrientedBox>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (ex, ey, eh) =
        (2500.0 + rng.random_range(-50.0..50.0), -1300.0 + rng.random_range(-50.0..50.0), rng.random_range(-3.1..3.1));
    let speed = rng.random_range(0.0..25.0);
    let yaw_rate = rng.random_range(-0.5..0.5);
    let cur_ego = ego_at(ex, ey, eh, speed);
    let prev_ego = ego_at(ex - speed * 0.1 * eh.cos(), ey - speed * 0.1 * eh.sin(), eh - yaw_rate * 0.1, speed);
    let (mut now, mut before) = (Vec::new(), Vec::new());
    for i in 0..24 {
        let (r, bearing) = (rng.random_range(5.0..60.0), rng.random_range(-3.1..3.1));
        let h = rng.random_range(-3.1..3.1);
        let b = OrientedBox {
            x: ex + r * f64::cos(bearing),
            y: ey + r * f64::sin(bearing),
            heading: h,
            length: rng.random_range(1.0..12.0),
            width: rng.random_range(0.6..2.6),
            height: rng.random_range(1.0..4.0),
        };
        let v = rng.random_range(0.0..20.0);
        let id = format!("a{i:02}");
        now.push(actor(&id, b, v));
        if i % 4 != 0 {
            let turn = rng.random_range(-0.3..0.3);
            let p = OrientedBox { x: b.x - v * 0.1 * h.cos(), y: b.y - v * 0.1 * h.sin(), heading: h - turn, ..b };
            before.push(actor(&id, p, v));
        }
    }
    before.push(actor("gone", car_box(ex + 8.0, ey, 0.0), 5.0));
    let statics = (0..3)
        .map(|_| {
            let (r, bearing): (f64, f64) = (rng.random_range(30.0..80.0), rng.random_range(-3.1..3.1));
            OrientedBox {
                x: ex + r * bearing.cos(),
                y: ey + r * bearing.sin(),
                heading: rng.random_range(-1.0..1.0),
                length: 15.0,
                width: 10.0,
                height: 12.0,
            }
        })
        .collect();
    (frame(4.9, prev_ego, before), frame(5.0, cur_ego, now), statics)
}

#[test]
fn every_point_lies_on_the_surface_it_hit_at_its_firing_time() {
    let mut profile = ideal("hdl32");
    profile.mount = crate::profile::MountPose { x_m: 0.8, y_m: -0.2, z_m: 1.9, yaw_deg: 7.0 };
    let (mut actor_points, mut static_points) = (0, 0);
    for seed in 0..6u64 {
        let (prev, cur, statics) = random_scene(seed);
        let sweep = cast_sweep(&profile, Some(&prev), &cur, &statics, seed);
        let t_prev = prev.t - cur.t;
        let ego_prev = Some((prev.ego.x, prev.ego.y, prev.ego.heading, 0.0));
        let lidar_ref = lidar_in_world((cur.ego.x, cur.ego.y, cur.ego.heading), &profile.mount);
        for k in 0..sweep.points.len() {
            let (p, hit, dt) = (sweep.points[k], sweep.hits[k], f64::from(sweep.fire_dt[k]));
            let w = to_world(lidar_ref, p);
            let gap = match hit {
                Hit::Ground => w[2].abs(),
                Hit::Actor(i) => {
                    let a = &cur.actors[i as usize];
                    let before =
                        prev.actors.iter().find(|b| b.id == a.id).map(|b| (b.bbox.x, b.bbox.y, b.bbox.heading, 0.0));
                    let (x, y, h) = interpolate(before, (a.bbox.x, a.bbox.y, a.bbox.heading), a.speed, t_prev, dt);
                    actor_points += 1;
                    box_distance(w, x, y, h, [a.bbox.length, a.bbox.width, a.bbox.height]).abs()
                }
                Hit::Static(i) => {
                    let b = &statics[i as usize];
                    static_points += 1;
                    box_distance(w, b.x, b.y, b.heading, [b.length, b.width, b.height]).abs()
                }
            };
            assert!(
                gap < 1e-4,
                "seed {seed} return {k}: {hit:?} at fire dt {dt}: point {p:?} (world {w:?}) is {gap} m off the surface"
            );
            // the measured range is the distance from where the sensor was when it fired (de-skew check)
            let ego = interpolate(ego_prev, (cur.ego.x, cur.ego.y, cur.ego.heading), 0.0, t_prev, dt);
            let l = lidar_in_world(ego, &profile.mount);
            let range = ((w[0] - l.0).powi(2) + (w[1] - l.1).powi(2) + (w[2] - l.2).powi(2)).sqrt();
            let r = f64::from(sweep.ranges[k]);
            assert!(
                (range - r).abs() < 1e-4,
                "seed {seed} return {k}: range {r} but {range} m from the sensor at dt {dt}"
            );
            assert!((profile.min_range_m..=profile.max_range_m).contains(&r), "seed {seed} return {k}: range {r}");
            assert!(
                dt > -0.1 && dt <= 0.0 && (0.0..=1.0).contains(&p[3]),
                "seed {seed} return {k}: dt {dt} intensity {}",
                p[3]
            );
        }
        assert!(
            !sweep.hits.iter().any(|h| matches!(h, Hit::Actor(i) if *i as usize >= cur.actors.len())),
            "seed {seed}"
        );
    }
    assert!(
        actor_points > 2000 && static_points > 200,
        "too few hits to test: {actor_points} actor, {static_points} static"
    );
}

#[test]
fn an_actor_hidden_behind_another_has_no_points() {
    let truck = OrientedBox { x: 10.0, y: 0.0, heading: 0.0, length: 8.0, width: 3.0, height: 3.5 };
    let hidden = car_box(20.0, 0.3, 0.1);
    let cur = frame(1.0, ego_at(0.0, 0.0, 0.0, 0.0), vec![actor("a", truck, 0.0), actor("b", hidden, 0.0)]);
    for profile in [ideal("hdl64"), frozen(ideal("hdl64")), ideal("hdl32")] {
        let sweep = cast_sweep(&profile, None, &cur, &[], 1);
        let count = |i| sweep.hits.iter().filter(|h| **h == Hit::Actor(i)).count();
        assert!(count(0) > 500, "{}: the truck in front has {} points", profile.name, count(0));
        assert_eq!(
            count(1),
            0,
            "{}: the car behind the truck (truck {truck:?}, car {hidden:?}) got points",
            profile.name
        );
        // with the truck gone, the car is seen
        let alone = frame(1.0, cur.ego.clone(), vec![actor("b", hidden, 0.0)]);
        let seen = cast_sweep(&profile, None, &alone, &[], 1).hits.iter().filter(|h| **h == Hit::Actor(0)).count();
        assert!(seen > 30, "{}: the car alone has only {seen} points", profile.name);
    }
}

#[test]
fn upward_beams_into_empty_sky_return_nothing() {
    let mut profile = ideal("hdl32");
    profile.elevations_deg = vec![30.0, 10.0, 1.0, 0.0];
    let far = car_box(150.0, 0.0, 0.0);
    let cur = frame(1.0, ego_at(3.0, 4.0, 1.0, 5.0), vec![actor("far", far, 0.0)]);
    let sweep = cast_sweep(&profile, None, &cur, &[], 0);
    assert!(
        sweep.points.is_empty(),
        "elevations {:?} returned {} points, e.g. {:?}",
        profile.elevations_deg,
        sweep.points.len(),
        sweep.points.first()
    );
}

/// On bare ground, beam `e` returns at `z / sin(-e)` exactly when that is within the range limits.
#[test]
fn bare_ground_returns_match_the_closed_form_and_respect_max_range() {
    for profile in [frozen(ideal("hdl64")), frozen(ideal("hdl32"))] {
        let cur = frame(2.0, ego_at(-700.0, 1200.0, 0.3, 0.0), Vec::new());
        let sweep = cast_sweep(&profile, None, &cur, &[], 0);
        let z = profile.mount.z_m;
        let expected: Vec<f64> = profile
            .elevations_deg
            .iter()
            .filter(|e| **e < 0.0)
            .map(|e| z / (-e.to_radians()).sin())
            .filter(|r| (profile.min_range_m..profile.max_range_m).contains(r))
            .collect();
        assert!(sweep.hits.iter().all(|h| *h == Hit::Ground), "{}: non-ground hit on bare ground", profile.name);
        assert_eq!(
            sweep.points.len(),
            expected.len() * profile.columns as usize,
            "{}: beam ranges {expected:?}",
            profile.name
        );
        for (k, (&r, p)) in sweep.ranges.iter().zip(&sweep.points).enumerate() {
            let want = expected[k % expected.len()];
            assert!(
                (f64::from(r) - want).abs() < 1e-4 * want.max(1.0),
                "{}: return {k} range {r}, want {want}",
                profile.name
            );
            assert!(
                (f64::from(p[2]) + z).abs() < 1e-4,
                "{}: return {k} z {} (ground at -{z} in the LiDAR frame)",
                profile.name,
                p[2]
            );
        }
    }
}

#[test]
fn ranges_beyond_max_are_dropped() {
    let wall = OrientedBox { x: 130.0, y: 0.0, heading: 0.0, length: 2.0, width: 60.0, height: 30.0 };
    let cur = frame(1.0, ego_at(0.0, 0.0, 0.0, 0.0), Vec::new());
    let mut profile = frozen(ideal("hdl64"));
    let near = cast_sweep(&profile, None, &cur, &[wall], 0);
    assert!(!near.hits.contains(&Hit::Static(0)), "wall at 129 m seen with max range {}", profile.max_range_m);
    assert!(near.ranges.iter().all(|r| f64::from(*r) < profile.max_range_m), "a range beyond {}", profile.max_range_m);
    profile.max_range_m = 150.0;
    let far = cast_sweep(&profile, None, &cur, &[wall], 0);
    assert!(far.hits.iter().filter(|h| **h == Hit::Static(0)).count() > 100, "wall unseen with max range 150 m");
}

/// A car crossing 15 m ahead at 15 m/s is met by the clockwise spin about 0.05 s before the frame (the spin
/// starts behind): it appears shifted back along its path by 15 m/s times that, and shortened, since the beam
/// sweeps against its motion. A fine 20000-column profile keeps the azimuth quantisation (4 mm) below the
/// effect (7 cm).
#[test]
fn a_crossing_car_is_shifted_and_shortened_by_the_spin() {
    let mut profile = ideal("hdl64");
    profile.columns = 20_000;
    profile.elevations_deg = vec![-2.0, -3.0, -4.0];
    let (v, x_face) = (15.0, 15.0 - 0.9);
    let cur_car = car_box(15.0, 0.0, std::f64::consts::FRAC_PI_2);
    let prev_car = OrientedBox { y: -v * 0.1, ..cur_car };
    let cur = frame(3.0, ego_at(0.0, 0.0, 0.0, 0.0), vec![actor("c", cur_car, v)]);
    let prev = frame(2.9, ego_at(0.0, 0.0, 0.0, 0.0), vec![actor("c", prev_car, v)]);
    let side = |s: &Sweep| -> Vec<f64> {
        let on_face = |k: &usize| s.hits[*k] == Hit::Actor(0) && (f64::from(s.points[*k][0]) - x_face).abs() < 1e-3;
        (0..s.points.len()).filter(on_face).map(|k| f64::from(s.points[k][1])).collect()
    };
    let still = side(&cast_sweep(&frozen(profile.clone()), None, &cur, &[], 0));
    let moving = side(&cast_sweep(&profile, Some(&prev), &cur, &[], 0));
    assert!(still.len() > 1000 && moving.len() > 1000, "{} / {} points on the car's side", still.len(), moving.len());
    // when the beam, at azimuth -pi - 2 pi dt / T, points at the car's side at y = y0 + v dt
    let period = profile.spin_period_s;
    let meets = |y0: f64| {
        let mut dt = -period / 2.0;
        for _ in 0..50 {
            dt = -period / 2.0 - (y0 + v * dt).atan2(x_face) * period / std::f64::consts::TAU;
        }
        dt
    };
    let middle =
        |y: &[f64]| (y.iter().cloned().fold(f64::MIN, f64::max) + y.iter().cloned().fold(f64::MAX, f64::min)) / 2.0;
    let extent = |y: &[f64]| y.iter().cloned().fold(f64::MIN, f64::max) - y.iter().cloned().fold(f64::MAX, f64::min);
    // the +y end is met first (at dt_front), the -y end last
    let half = cur_car.length / 2.0;
    let (dt_front, dt_back) = (meets(half), meets(-half));
    let shift = middle(&moving) - middle(&still);
    let want_shift = v * (dt_front + dt_back) / 2.0;
    assert!(
        (shift - want_shift).abs() < 0.01,
        "shift {shift:.4} m, expected {want_shift:.4} m (ends met at dt {dt_front:.5}, {dt_back:.5} s)"
    );
    assert!((want_shift + 0.74).abs() < 0.02, "the car is met mid-spin: {want_shift}");
    let shortened = cur_car.length + v * (dt_front - dt_back);
    let (e_still, e_moving) = (extent(&still), extent(&moving));
    assert!((e_still - cur_car.length).abs() < 0.01, "frozen extent {e_still:.4}, length {}", cur_car.length);
    assert!(
        (e_moving - shortened).abs() < 0.01,
        "moving extent {e_moving:.4}, expected {shortened:.4} (frozen {e_still:.4})"
    );
}
