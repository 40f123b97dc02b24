//! `scenario.toml`: parse and validate (nothing read from disk).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = traffic::scenario::ScenarioSpec::parse(text, std::path::Path::new("fuzz/scenario.toml"));
    }
});
