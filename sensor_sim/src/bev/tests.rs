//! Hand-built sweeps with points at known places.

use std::f64::consts::FRAC_PI_2;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scene::Pose2;

use super::*;
use crate::frames::FlatGround;
use crate::sweep::Hit;

const MOUNT: EgoFromLidar = EgoFromLidar { x_m: 1.2, y_m: 0.0, z_m: 1.8, yaw_rad: 0.0 };

fn sweep(t: f64, ego: Pose2, points: Vec<[f32; 4]>) -> Sweep {
    let n = points.len();
    Sweep { t, ego, points, ranges: vec![0.0; n], hits: vec![Hit::Ground; n], fire_dt: vec![0.0; n] }
}

/// Centre of cell `(ix, iy)` of the cpu grid and the LiDAR z whose height above flat ground is the centre
/// of slice `iz`.
fn cpu_cell_point(ix: usize, iy: usize, iz: usize) -> [f32; 4] {
    let g = BevGrid::cpu();
    let [x, y] = g.cell_center(ix, iy);
    let height = g.z_min_m + (iz as f64 + 0.5) * g.voxel_z_m;
    [x as f32, y as f32, (height - MOUNT.z_m) as f32, 0.5]
}

fn ones(bev: &Tensor3<f32>) -> Vec<(usize, usize, usize)> {
    let [nc, ny, nx] = bev.shape;
    let mut found = Vec::new();
    for c in 0..nc {
        for iy in 0..ny {
            for ix in 0..nx {
                if bev.data[bev.index(c, iy, ix)] != 0.0 {
                    found.push((c, iy, ix));
                }
            }
        }
    }
    found
}

/// A world point in the LiDAR frame of an ego at `ego`, derived by hand: undo the box pose, then the mount.
fn lidar_coords(ego: Pose2, w: [f64; 2]) -> [f64; 2] {
    let (s, c) = ego.heading.sin_cos();
    let (dx, dy) = (w[0] - ego.x, w[1] - ego.y);
    [c * dx + s * dy - MOUNT.x_m, -s * dx + c * dy - MOUNT.y_m]
}

#[test]
fn current_sweep_point_lands_in_its_voxel_and_channel() {
    let grid = BevGrid::cpu();
    let mut history = SweepHistory::for_grid(&grid);
    history.push(sweep(1.0, Pose2::new(5.0, 5.0, 0.3), vec![cpu_cell_point(120, 30, 3)]));
    let (bev, stats) = voxelize(&grid, &history, &MOUNT, &FlatGround(0.0)).expect("valid grid");
    assert_eq!(bev.shape, [50, 100, 175]);
    // t = 0, iz = 3 -> channel 3; memory offset (3 * 100 + 30) * 175 + 120.
    assert_eq!(ones(&bev), vec![(3, 30, 120)]);
    assert_eq!(bev.data[(3 * 100 + 30) * 175 + 120], 1.0);
    assert_eq!(stats, VoxelStats { sweeps: 1, points_in: 1, points_kept: 1 });
}

#[test]
fn static_point_seen_from_two_poses_shares_its_cell_across_time_channels() {
    let grid = BevGrid::cpu();
    let now = Pose2::new(100.0, 50.0, FRAC_PI_2);
    let before = Pose2::new(100.3, 48.0, FRAC_PI_2 - 0.1);
    let world = [103.0, 60.0];
    let z_lidar = (1.0 - MOUNT.z_m) as f32; // 1 m above flat ground
    let at = |ego: Pose2| {
        let [x, y] = lidar_coords(ego, world);
        [x as f32, y as f32, z_lidar, 0.5]
    };
    let mut history = SweepHistory::for_grid(&grid);
    history.push(sweep(2.9, before, vec![at(before)]));
    history.push(sweep(3.0, now, vec![at(now)]));

    let [x_now, y_now] = lidar_coords(now, world);
    let (ix, iy) = grid.cell_of(x_now, y_now).expect("inside the grid");
    let iz = ((1.0 - grid.z_min_m) / grid.voxel_z_m) as usize;
    let (bev, _) = voxelize(&grid, &history, &MOUNT, &FlatGround(0.0)).expect("valid grid");
    let nz = grid.nz();
    assert_eq!(ones(&bev), vec![(iz, iy, ix), (nz + iz, iy, ix)], "point at lidar ({x_now}, {y_now})");

    // Without compensation the past point would sit elsewhere: the test is not vacuous.
    let [x_raw, y_raw] = lidar_coords(before, world);
    assert_ne!(grid.cell_of(x_raw, y_raw), Some((ix, iy)));

    let mut points = Vec::new();
    compensated_points_into(&history, grid.sweeps, &MOUNT, &FlatGround(0.0), &mut points);
    assert_eq!(points.len(), 2);
    for p in &points {
        assert!((f64::from(p[0]) - x_now).abs() < 1e-4 && (f64::from(p[1]) - y_now).abs() < 1e-4, "{p:?}");
    }
    assert!((points[1][4] + 0.1).abs() < 1e-6, "dt of the past sweep: {}", points[1][4]);
}

#[test]
fn heights_are_measured_from_the_ground_under_each_return() {
    let grid = BevGrid::cpu();
    // Ground rising 5 cm per metre eastwards; the ego stands at x = 10 where the ground is 0.5 m high.
    let ground = |x: f64, _y: f64| 0.05 * x;
    let ego = Pose2::new(10.0, 0.0, 0.0);
    // A return 0.3 m above the ground at world x = 30 (ground 1.5 m): world z 1.8, LiDAR z 1.8 - 0.5 - 1.8.
    let p = [(30.0 - 10.0 - MOUNT.x_m) as f32, 0.1, -0.5, 0.5];
    let mut history = SweepHistory::for_grid(&grid);
    history.push(sweep(0.0, ego, vec![p]));
    let (bev, _) = voxelize(&grid, &history, &MOUNT, &ground).expect("valid grid");
    let (ix, iy) = grid.cell_of(f64::from(p[0]), 0.1).expect("inside");
    // 0.3 m -> slice floor((0.3 + 0.1) / 0.5) = 0.
    assert_eq!(ones(&bev), vec![(0, iy, ix)]);
    // On flat ground at 0 the same return is 1.3 m up: slice 2.
    let (bev, _) = voxelize(&grid, &history, &MOUNT, &FlatGround(0.0)).expect("valid grid");
    assert_eq!(ones(&bev), vec![(2, iy, ix)]);
}

#[test]
fn returns_outside_the_grid_are_dropped() {
    let grid = BevGrid::cpu();
    let z_ok = 0.0f32;
    let points = vec![
        [34.99, 0.0, z_ok, 0.5],    // last column: kept
        [35.0, 0.0, z_ok, 0.5],     // the far x edge is outside
        [-35.01, 0.0, z_ok, 0.5],   // behind
        [0.0, 20.0, z_ok, 0.5],     // the left edge
        [0.0, 0.0, -1.95, 0.5],     // 0.15 m below the ground
        [0.0, 0.0, 3.2, 0.5],       // 5.0 m above the ground: over the top
        [f32::NAN, 0.0, z_ok, 0.5], // garbage
    ];
    let mut history = SweepHistory::for_grid(&grid);
    history.push(sweep(0.0, Pose2::new(0.0, 0.0, 0.0), points));
    let (bev, stats) = voxelize(&grid, &history, &MOUNT, &FlatGround(0.0)).expect("valid grid");
    assert_eq!(stats.points_in, 7);
    assert_eq!(stats.points_kept, 1);
    assert_eq!(ones(&bev), vec![(3, 50, 174)]);
}

#[test]
fn sweeps_older_than_t_slots_are_left_out_and_gaps_stay_empty() {
    let grid = BevGrid { sweeps: 3, ..BevGrid::cpu() };
    let ego = Pose2::new(0.0, 0.0, 0.0);
    let p = cpu_cell_point(100, 50, 2);
    let mut history = SweepHistory::new(5);
    for t in [0.6, 0.7, 0.9, 1.0] {
        // 0.8 is missing: a dropped frame.
        history.push(sweep(t, ego, vec![p]));
    }
    let (bev, stats) = voxelize(&grid, &history, &MOUNT, &FlatGround(0.0)).expect("valid grid");
    let nz = grid.nz();
    // Slots 0 (t = 1.0) and 1 (t = 0.9) hold the point; slot 2 (t = 0.8) is empty; t = 0.7 is slot 3 >= T.
    assert_eq!(ones(&bev), vec![(2, 50, 100), (nz + 2, 50, 100)]);
    assert_eq!(stats.sweeps, 2);
}

#[test]
fn history_is_a_ring_buffer_and_restarts_when_time_goes_back() {
    let ego = Pose2::new(0.0, 0.0, 0.0);
    let mut history = SweepHistory::new(2);
    assert!(history.push(sweep(0.1, ego, vec![])).is_none());
    assert!(history.push(sweep(0.2, ego, vec![])).is_none());
    let evicted = history.push(sweep(0.3, ego, vec![])).map(|s| s.t);
    assert_eq!(evicted, Some(0.1));
    assert_eq!(history.iter().map(|s| s.t).collect::<Vec<_>>(), vec![0.3, 0.2]);
    history.push(sweep(0.0, ego, vec![]));
    assert_eq!(history.len(), 1);
    assert_eq!(history.current().map(|s| s.t), Some(0.0));
}

#[test]
fn u8_output_and_wrong_buffer_length() {
    let grid = BevGrid::cpu();
    let mut history = SweepHistory::for_grid(&grid);
    history.push(sweep(0.0, Pose2::new(0.0, 0.0, 0.0), vec![cpu_cell_point(3, 4, 5)]));
    let mut out = vec![7u8; grid.bev_len()];
    voxelize_into(&grid, &history, &MOUNT, &FlatGround(0.0), &mut out).expect("valid");
    assert_eq!(out.iter().map(|&v| usize::from(v)).sum::<usize>(), 1, "cleared, then one cell set");
    assert_eq!(out[(5 * 100 + 4) * 175 + 3], 1);
    let mut short = vec![0u8; 10];
    let err = voxelize_into(&grid, &history, &MOUNT, &FlatGround(0.0), &mut short);
    assert_eq!(err, Err(GridError::BufferLen { what: "bev", got: 10, want: grid.bev_len() }));
}

/// A 64-beam-like sweep in firing order (beam by beam, azimuth by azimuth: consecutive returns are
/// neighbours, as a spinning LiDAR delivers them): 64 x 1563 = 100k returns, ranges 2-80 m, heights from the
/// ground to 3 m.
pub(crate) fn random_sweep(rng: &mut ChaCha8Rng, t: f64, ego: Pose2) -> Sweep {
    let (beams, steps) = (64, 1563);
    let mut points = Vec::with_capacity(beams * steps);
    for _ in 0..beams {
        for k in 0..steps {
            let a = k as f32 / steps as f32 * std::f32::consts::TAU;
            let r: f32 = rng.random_range(2.0..80.0);
            points.push([r * a.cos(), r * a.sin(), rng.random_range(-1.9..1.2), rng.random()]);
        }
    }
    sweep(t, ego, points)
}

/// A sweep with a LiDAR's structure: beam `b` at elevation -25 deg + 0.44 deg b, hitting flat ground at
/// its ring's range, or an object (1.5 m tall) over 4-degree azimuth blocks with 30 % probability, or
/// nothing (upward beams); 64 x 1563 rays.
pub(crate) fn structured_sweep(rng: &mut ChaCha8Rng, t: f64, ego: Pose2) -> Sweep {
    let (beams, steps) = (64, 1563);
    let blocks: Vec<Option<f32>> = (0..90).map(|_| rng.random_bool(0.3).then(|| rng.random_range(4.0..60.0))).collect();
    let mut points = Vec::with_capacity(beams * steps);
    for b in 0..beams {
        let elev = (-25.0f32 + 0.44 * b as f32).to_radians();
        for k in 0..steps {
            let a = k as f32 / steps as f32 * std::f32::consts::TAU;
            let ground_r = if elev < 0.0 { (MOUNT.z_m as f32) / -elev.tan() } else { f32::INFINITY };
            let object = blocks[k * 90 / steps].filter(|&r| r < ground_r && r * elev.tan() + MOUNT.z_m as f32 <= 1.5);
            let Some(r) = object.or((ground_r < 120.0).then_some(ground_r)) else { continue };
            let r = r + rng.random_range(-0.02..0.02);
            points.push([r * a.cos(), r * a.sin(), r * elev.tan(), 0.5]);
        }
    }
    sweep(t, ego, points)
}

/// Timing, not a check: `cargo test -p sensor_sim -j1 -- --ignored --nocapture bev_timing`.
#[test]
#[ignore]
fn bev_timing_cpu_and_paper_presets() {
    type Gen = fn(&mut ChaCha8Rng, f64, Pose2) -> Sweep;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (grid, name, make) in [
        (BevGrid::cpu(), "random", random_sweep as Gen),
        (BevGrid::cpu(), "structured", structured_sweep as Gen),
        (BevGrid::paper_hdl64(), "random", random_sweep as Gen),
    ] {
        let mut history = SweepHistory::for_grid(&grid);
        for k in 0..grid.sweeps {
            let t = k as f64 * 0.1;
            history.push(make(&mut rng, t, Pose2::new(t * 10.0, 0.0, t * 0.1)));
        }
        let best_of = |f: &mut dyn FnMut()| {
            (0..20)
                .map(|_| {
                    let start = Instant::now();
                    f();
                    start.elapsed().as_secs_f64() * 1e3
                })
                .fold(f64::INFINITY, f64::min)
        };
        let mut out_f32 = vec![0.0f32; grid.bev_len()];
        let mut out_u8 = vec![0u8; grid.bev_len()];
        let mut kept = 0;
        let f32_ms = best_of(&mut || {
            kept = voxelize_into(&grid, &history, &MOUNT, &FlatGround(0.0), &mut out_f32).map_or(0, |s| s.points_kept);
        });
        let u8_ms = best_of(&mut || {
            let _ = voxelize_into(&grid, &history, &MOUNT, &FlatGround(0.0), &mut out_u8);
        });
        let slope = |x: f64, y: f64| 0.01 * x + 0.02 * y;
        let ground_ms = best_of(&mut || {
            let _ = voxelize_into(&grid, &history, &MOUNT, &slope, &mut out_f32);
        });
        let mut points = Vec::new();
        let comp_ms = best_of(&mut || {
            points.clear();
            compensated_points_into(&history, grid.sweeps, &MOUNT, &FlatGround(0.0), &mut points);
        });
        println!(
            "bev {:?} {name}: {} sweeps x {} returns, {kept} kept: f32 {f32_ms:.2} ms, u8 {u8_ms:.2} ms, \
             sloped ground {ground_ms:.2} ms; compensated point list {comp_ms:.2} ms (best of 20)",
            grid.bev_shape(),
            grid.sweeps,
            history.current().map_or(0, |s| s.points.len()),
        );
    }
}
