//! Writes the seed of the `model_weights` fuzz target: the `tiny` preset's freshly initialized weights for the
//! input the target uses. `cargo run -p spagnn --example fuzz_seed_weights -- fuzz/seeds/model_weights/tiny.bpk`

use burn::module::Module;
use spagnn::config::{InputConfig, SpagnnConfig};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).ok_or("usage: fuzz_seed_weights OUT.bpk")?;
    let cfg = SpagnnConfig::tiny(InputConfig { lidar_channels: 6, map_channels: 3, nx: 32, ny: 16, x_min_m: -8.0, y_min_m: -8.0, voxel_m: 1.0 });
    let model = spagnn::Spagnn::new(&cfg, &spagnn::Device::flex());
    let bytes = model.into_record().into_bytes()?;
    std::fs::write(&out, &*bytes)?;
    println!("{out}: {} bytes", bytes.len());
    Ok(())
}
