//! SUMO `.net.xml`: the map reader.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = traffic::map::parse_sumo_net(text);
    }
});
