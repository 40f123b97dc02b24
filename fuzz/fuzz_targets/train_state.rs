//! A checkpoint's `state.json`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = spagnn::checkpoint::parse_state(data, std::path::Path::new("fuzz/state.json"));
});
