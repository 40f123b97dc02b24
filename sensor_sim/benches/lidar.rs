//! LiDAR ray-casting throughput on the NOTES' benchmark scene (ground + 50 cars + 6 buildings): one 64-beam
//! and one 32-beam sweep with the built-in profiles (noise, dropout and motion distortion on), on rayon's
//! global pool and on one thread. Criterion reports rays per second as `elem/s` (Melem/s = Mrays/s).
#![allow(missing_docs)] // criterion's macros generate undocumented functions

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use sensor_sim::{LidarProfile, bench_scene, cast_sweep};

fn sweeps(c: &mut Criterion) {
    let (cur, statics) = bench_scene(0);
    let mut prev = cur.clone();
    prev.t -= 0.1;
    prev.ego.x -= 1.0;
    let one_thread = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a one-thread pool");
    let mut group = c.benchmark_group("lidar_sweep");
    for name in ["hdl64", "hdl32"] {
        let profile = LidarProfile::builtin(name).expect("built-in profile");
        group.throughput(Throughput::Elements(profile.rays_per_sweep() as u64));
        let threads = rayon::current_num_threads();
        group.bench_function(format!("{name}/{threads}_threads"), |b| {
            b.iter(|| cast_sweep(black_box(&profile), Some(&prev), black_box(&cur), &statics, 7))
        });
        group.bench_function(format!("{name}/1_thread"), |b| {
            b.iter(|| one_thread.install(|| cast_sweep(black_box(&profile), Some(&prev), black_box(&cur), &statics, 7)))
        });
    }
    group.finish();
}

criterion_group!(benches, sweeps);
criterion_main!(benches);
