//! A trace's `map.json`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = traffic::trace::parse_trace_map(data, std::path::Path::new("fuzz/trace.map.json"));
});
