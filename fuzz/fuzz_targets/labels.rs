//! Label lines (`labels/<id>.txt`), read as the loader reads them (lossy UTF-8).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = sensor_sim::dataset::parse_labels(&String::from_utf8_lossy(data), std::path::Path::new("fuzz/labels.txt"));
});
