//! `harness scenario --ego yield`: the forecast-aware ego on real SUMO. With the oracle's look-ahead it stops for
//! the oncoming traffic of an unprotected left turn, waits, turns and clears the junction without touching
//! anyone; `harness eval` reproduces its metrics; highway-env's ego is handed over the same way.

use std::fs;

use crate::util::{harness, ok, scratch};

/// The ego's speed between consecutive records, m/s.
fn ego_speeds(frames: &str) -> Vec<f64> {
    let poses: Vec<(f64, f64, f64)> = frames
        .lines()
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).expect("JSON line");
            (v["t"].as_f64().expect("t"), v["ego"]["x"].as_f64().expect("x"), v["ego"]["y"].as_f64().expect("y"))
        })
        .collect();
    poses.windows(2).map(|w| (w[1].1 - w[0].1).hypot(w[1].2 - w[0].2) / (w[1].0 - w[0].0)).collect()
}

#[test]
fn the_oracle_ego_yields_at_the_unprotected_left_and_clears_it_safely() {
    let dir = scratch("ego_yield");
    let r = dir.to_str().expect("utf-8");
    ok(harness(&["scenario", "unprotected_left", "--seed", "1", "--predictor", "oracle", "--ego", "yield", "--results", r, "--run-id", "y", "--pictures", "0"]), "scenario --ego yield");
    let run = dir.join("unprotected_left").join("y");
    let run_json: serde_json::Value = serde_json::from_slice(&fs::read(run.join("run.json")).expect("run.json")).expect("JSON");
    assert_eq!(run_json["ego"], "yield");
    let m: serde_json::Value = serde_json::from_slice(&fs::read(run.join("metrics.json")).expect("metrics.json")).expect("JSON");
    assert_eq!(m["ego"]["collisions"], 0, "{m}");
    assert!(m["ego"]["time_to_clear_junction_s"].as_f64().is_some_and(|t| t > 0.0), "the ego gets through: {m}");
    // It drove at the road's speed, came to a stop for the oncoming traffic, and went again.
    let frames = fs::read_to_string(run.join("frames.jsonl")).expect("frames");
    let v = ego_speeds(&frames);
    let fast = v.iter().position(|&s| s > 10.0).expect("reaches the road's speed");
    let stop = fast + v[fast..].iter().position(|&s| s < 0.5).expect("stops for the oncoming traffic");
    assert!(v[stop..].iter().any(|&s| s > 8.0), "and goes again");
    assert!(frames.contains("\"in_junction\":true"), "the records say when the ego is in the junction");
    // The look-ahead is the simulation's own future, not the recorded one: near, not exact.
    assert!(m["forecast"]["l2_cm"]["3s"].as_f64().expect("l2") < 60.0, "{m}");
    let again = dir.join("again.json");
    ok(harness(&["eval", "--frames", run.join("frames.jsonl").to_str().expect("utf-8"), "--out", again.to_str().expect("utf-8"), "--no-plots"]), "eval");
    assert_eq!(fs::read(run.join("metrics.json")).expect("run"), fs::read(&again).expect("eval"));
}

#[test]
fn a_yield_ego_drives_highway_env_too() {
    let dir = scratch("ego_yield_hwenv");
    let r = dir.to_str().expect("utf-8");
    ok(harness(&["scenario", "hwenv_intersection", "--predictor", "const-velocity", "--ego", "yield", "--frames", "50", "--results", r, "--run-id", "y", "--pictures", "0"]), "hwenv --ego yield");
    let run = dir.join("hwenv_intersection").join("y");
    let run_json: serde_json::Value = serde_json::from_slice(&fs::read(run.join("run.json")).expect("run.json")).expect("JSON");
    assert_eq!((run_json["ego"].as_str(), run_json["frames"].as_u64()), (Some("yield"), Some(50)));
    let m: serde_json::Value = serde_json::from_slice(&fs::read(run.join("metrics.json")).expect("metrics.json")).expect("JSON");
    assert_eq!(m["ego"]["collisions"], 0, "{m}");
    assert!(m["ego"]["progress_m"].as_f64().expect("progress") > 10.0, "{m}");
}

/// The closed loop with the look-ahead (SUMO's state saved and reloaded every frame) is as reproducible as
/// the open one: same scenario, seed and predictor, the same bytes.
#[test]
fn yield_runs_are_deterministic() {
    let dir = scratch("ego_yield_determinism");
    let r = dir.to_str().expect("utf-8");
    let frames = |id: &str, scenario: &str, predictor: &str| {
        ok(harness(&["scenario", scenario, "--seed", "2", "--predictor", predictor, "--ego", "yield", "--frames", "100", "--results", r, "--run-id", id, "--pictures", "0"]), id);
        fs::read(dir.join(scenario).join(id).join("frames.jsonl")).expect("frames")
    };
    assert_eq!(frames("a", "4way_stop", "oracle"), frames("b", "4way_stop", "oracle"));
    assert_eq!(frames("c", "hwenv_merge", "const-velocity"), frames("d", "hwenv_merge", "const-velocity"));
}
