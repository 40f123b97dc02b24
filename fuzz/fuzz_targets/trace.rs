//! Recorded traces (the replay backend): one scene frame per line.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = traffic::trace::parse_trace(data, std::path::Path::new("fuzz/trace.jsonl"));
});
