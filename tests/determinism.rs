//! Same scenario and seed: byte-identical traces; another seed: a different one.

use crate::util::{record, scratch};

fn assert_deterministic(scenario: &str, frames: u64) {
    let dir = scratch(&format!("determinism_{scenario}"));
    let a = std::fs::read(record(scenario, 3, Some(frames), &dir, "a.jsonl")).expect("trace a");
    let b = std::fs::read(record(scenario, 3, Some(frames), &dir, "b.jsonl")).expect("trace b");
    let c = std::fs::read(record(scenario, 4, Some(frames), &dir, "c.jsonl")).expect("trace c");
    assert!(a == b, "{scenario}: seed 3 twice gave different traces");
    assert!(a != c, "{scenario}: seeds 3 and 4 gave the same trace");
    let ma = std::fs::read(dir.join("a.map.json")).expect("map a");
    let mb = std::fs::read(dir.join("b.map.json")).expect("map b");
    assert!(ma == mb, "{scenario}: maps differ between identical runs");
}

#[test]
fn sumo_same_seed_same_bytes() {
    assert_deterministic("dense_grid", 300);
}

#[test]
fn highway_env_same_seed_same_bytes() {
    assert_deterministic("hwenv_highway", 60);
}
