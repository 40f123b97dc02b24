//! Two runs of the same fresh training write the same checkpoint files, byte for byte.
//!
//! Its own test binary, so its own process: a fresh model's weights come from burn's process-wide random
//! generator, and the library's unit tests, run in parallel, draw from it while they initialise their models.

use spagnn::checkpoint::{MODEL_FILE, OPTIMIZER_FILE, STATE_FILE};
use spagnn::train::Trainer;
use spagnn::{ActorTarget, BevBox, Device, InputConfig, SampleInput, SpagnnConfig, TrainSample};

fn input() -> InputConfig {
    InputConfig { lidar_channels: 4, map_channels: 2, nx: 40, ny: 24, x_min_m: -8.0, y_min_m: -4.8, voxel_m: 0.4 }
}

/// One actor ahead of the LiDAR, driving on at 5 m/s, seen as a block of occupied cells.
fn sample() -> TrainSample {
    let i = input();
    let plane = i.nx * i.ny;
    let mut lidar = vec![0.0; i.lidar_channels * plane];
    for iy in 10..14 {
        for ix in 18..29 {
            lidar[iy * i.nx + ix] = 1.0;
        }
    }
    let bbox = BevBox { x: 1.0, y: 0.0, heading: 0.0, length: 4.5, width: 1.8 };
    let future = (1..=30).map(|k| Some([1.0 + 5.0 * k as f32 * 0.1, 0.0, 0.0])).collect();
    TrainSample { input: SampleInput { lidar, map: vec![0.0; i.map_channels * plane] }, actors: vec![ActorTarget { bbox, future, speed_mps: None }] }
}

/// A fresh tiny model, one training step, saved; the three files read back.
fn one_step_checkpoint(name: &str) -> [Vec<u8>; 3] {
    let device = Device::flex();
    let mut t = Trainer::new(SpagnnConfig::tiny(input()), &device);
    t.step(&[&sample()]).unwrap();
    let dir = std::env::temp_dir().join(format!("spagnn-fresh-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    t.save(&dir).unwrap();
    let files = [MODEL_FILE, OPTIMIZER_FILE, STATE_FILE].map(|f| std::fs::read(dir.join(f)).unwrap());
    let _ = std::fs::remove_dir_all(dir);
    files
}

#[test]
fn the_same_fresh_run_writes_the_same_checkpoint_files() {
    let (a, b) = (one_step_checkpoint("a"), one_step_checkpoint("b"));
    assert!(a[0] == b[0], "model.bpk differs between two runs of the same command");
    assert!(a[1] == b[1], "optimizer.bpk differs between two runs of the same command");
    assert!(a[2] == b[2], "state.json (which holds both files' sha256) differs");
}
