//! A full sensor frame, as the closed loop and the generator run it: one 64-beam sweep with motion
//! distortion, ego-motion compensation of the T past sweeps, voxelization into the BEV tensor, and the map
//! raster, for the `cpu` grid (target: <= 10 ms median on 2 cores) and the paper's grid. The map is the
//! 4-way-stop map recorded in tests/data/replay; the actors are the benchmark scene's 50 cars.
#![allow(missing_docs)] // criterion's macros generate undocumented functions

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use scene::{MapElements, SceneFrame};
use sensor_sim::{BevGrid, EgoFromLidar, FlatGround, LidarProfile, MapRasterizer, SweepHistory, bench_scene, cast_sweep, voxelize_into};

fn frames(n: usize) -> Vec<SceneFrame> {
    let (base, _) = bench_scene(0);
    (0..n)
        .map(|k| {
            let mut f = base.clone();
            let dt = k as f64 * 0.1;
            f.frame = k as u64;
            f.t = dt;
            f.ego.x += f.ego.speed * dt;
            for a in &mut f.actors {
                a.bbox.x += a.bbox.heading.cos() * a.speed * dt;
                a.bbox.y += a.bbox.heading.sin() * a.speed * dt;
            }
            f
        })
        .collect()
}

fn full_frame(c: &mut Criterion) {
    let map: MapElements = serde_json::from_slice(&std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/replay/trace.map.json")).expect("fixture map"))
        .expect("map JSON");
    let rasterizer = MapRasterizer::new(&map);
    let profile = LidarProfile::builtin("hdl64").expect("hdl64");
    let m = profile.mount;
    let mount = EgoFromLidar::new(m.x_m, m.y_m, m.z_m, m.yaw_deg.to_radians());
    let (_, statics) = bench_scene(0);
    let mut group = c.benchmark_group("sensor_frame");
    group.sample_size(20);
    for (name, grid) in [("cpu", BevGrid::cpu()), ("paper_hdl64", BevGrid::paper_hdl64())] {
        let frames = frames(grid.sweeps + 1);
        let mut history = SweepHistory::for_grid(&grid);
        for k in 0..grid.sweeps {
            history.push(cast_sweep(&profile, k.checked_sub(1).map(|p| &frames[p]), &frames[k], &statics, 1));
        }
        let cur = &frames[grid.sweeps];
        let prev = &frames[grid.sweeps - 1];
        let mut bev = vec![0f32; grid.bev_len()];
        let mut raster = vec![0u8; sensor_sim::MAP_CHANNELS.len() * grid.nx() * grid.ny()];
        group.bench_function(name, |b| {
            b.iter(|| {
                // The newest sweep replaces the oldest, as in the loop.
                let sweep = cast_sweep(&profile, Some(prev), black_box(cur), &statics, 1);
                history.push(sweep);
                voxelize_into(&grid, &history, &mount, &FlatGround(0.0), &mut bev).expect("voxelize");
                rasterizer.rasterize_into(&grid, cur.ego.pose(), &mount, &cur.signals, &mut raster).expect("raster");
                black_box((&bev, &raster));
            })
        });
    }
    group.finish();
}

criterion_group!(benches, full_frame);
criterion_main!(benches);
