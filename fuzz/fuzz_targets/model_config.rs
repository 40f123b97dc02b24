//! A checkpoint's `config.json`: parse and validate.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = spagnn::checkpoint::parse_config(data, std::path::Path::new("fuzz/config.json"));
});
