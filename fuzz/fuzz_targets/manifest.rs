//! A training set's `manifest.json`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sensor_sim::dataset::Manifest::parse(data, std::path::Path::new("fuzz/manifest.json"));
});
