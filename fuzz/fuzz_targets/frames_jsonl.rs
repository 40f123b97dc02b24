//! `frames.jsonl` as `harness eval` reads it: parse, then evaluate (which validates first).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(frames) = metrics::parse_frames_jsonl(data) {
        let _ = metrics::evaluate(&frames, &metrics::EvalConfig::default());
    }
});
