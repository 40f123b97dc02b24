//! A checkpoint's `model.bpk` loaded into the `tiny` preset's model (seeds: `fuzz/seeds/model_weights`,
//! written by `cargo run -p spagnn --example fuzz_seed_weights`).
#![no_main]
use libfuzzer_sys::fuzz_target;
use spagnn::config::{InputConfig, SpagnnConfig};

fn config() -> SpagnnConfig {
    SpagnnConfig::tiny(InputConfig { lidar_channels: 6, map_channels: 3, nx: 32, ny: 16, x_min_m: -8.0, y_min_m: -8.0, voxel_m: 1.0 })
}

fuzz_target!(|data: &[u8]| {
    let device = spagnn::Device::flex();
    let _ = spagnn::checkpoint::parse_weights(&config(), data.to_vec(), std::path::Path::new("fuzz/model.bpk"), &device);
});
