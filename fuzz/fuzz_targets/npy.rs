//! `.npy` files: header and data, as f32 (points) and u8 (map rasters).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sensor_sim::npy::decode::<f32>(data);
    let _ = sensor_sim::npy::decode::<u8>(data);
});
