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

/// `--lead-s`: SUMO drives the ego on for that long past the warm-up, and the yield ego takes over near the
/// junction instead of 450 m before it (the benchmark suite's closed loop); bad leads are refused before anything
/// is written.
#[test]
fn a_lead_hands_the_ego_over_near_the_junction() {
    let dir = scratch("ego_yield_lead");
    let r = dir.to_str().expect("utf-8");
    let run = |id: &str, extra: &[&str]| {
        let mut args = vec!["scenario", "4way_stop", "--seed", "1", "--predictor", "const-velocity", "--ego", "yield", "--results", r, "--run-id", id, "--pictures", "0"];
        args.extend_from_slice(extra);
        ok(harness(&args), id);
        let run = dir.join("4way_stop").join(id);
        let run_json: serde_json::Value = serde_json::from_slice(&fs::read(run.join("run.json")).expect("run.json")).expect("JSON");
        let m: serde_json::Value = serde_json::from_slice(&fs::read(run.join("metrics.json")).expect("metrics.json")).expect("JSON");
        let frames: Vec<serde_json::Value> = fs::read_to_string(run.join("frames.jsonl")).expect("frames").lines().map(|l| serde_json::from_str(l).expect("JSON line")).collect();
        (run_json, m, frames)
    };
    let (plain_run, _, plain) = run("plain", &["--frames", "5"]);
    let (lead_run, m, lead) = run("lead", &["--frames", "130", "--lead-s", "25"]);
    assert!(plain_run.get("lead_s").is_none(), "run.json without a lead keeps its layout: {plain_run}");
    assert_eq!(lead_run["lead_s"], 25.0);
    assert_eq!((plain[0]["t"].as_f64(), lead[0]["t"].as_f64()), (Some(40.0), Some(65.0)), "the first record moves by the lead");
    assert_eq!(lead.len(), 130);
    // Under SUMO the ego kept the road's speed (about 14 m/s) for those 25 s.
    let (y0, y1) = (plain[0]["ego"]["y"].as_f64().expect("y"), lead[0]["ego"]["y"].as_f64().expect("y"));
    assert!(y1 - y0 > 250.0 && y1 - y0 < 400.0, "the ego came {} m nearer the junction", y1 - y0);
    // ... and the yield ego, handed over at that speed, meets the junction's traffic and gets through it.
    assert!(lead.iter().any(|f| f["ego"]["in_junction"] == true), "the ego reaches the junction");
    assert!(m["ego"]["time_to_clear_junction_s"].as_f64().is_some_and(|t| t > 0.0 && t < 13.0), "{m}");
    assert!(m["ego"]["min_ttc_s"].as_f64().is_some(), "another car came near the ego: {m}");
    assert_eq!(m["ego"]["collisions"], 0, "{m}");
    // A lead of the whole duration or more, negative, or not a whole number of frames, is refused in words.
    for bad in ["60", "-1", "0.05", "nan"] {
        let out = harness(&["scenario", "4way_stop", "--seed", "1", "--predictor", "const-velocity", "--frames", "5", "--lead-s", bad, "--results", r, "--run-id", "bad", "--pictures", "0"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("--lead-s"), "--lead-s {bad}: {err}");
    }
    assert!(!dir.join("4way_stop").join("bad").exists(), "nothing written for a refused lead");
    // A suite's lead_s goes to its runs, one number for all or a table by scenario (0 for those it leaves out);
    // a negative one, or one naming a scenario the suite lacks, is refused when the suite is read.
    let suite = dir.join("lead.toml");
    fs::write(&suite, "name = \"lead\"\nscenarios = [\"4way_stop\", \"car_following\"]\nseeds = [1]\npredictors = [\"const-velocity\"]\nframes = 3\nlead_s = { 4way_stop = 25.0 }\n").expect("write");
    ok(harness(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--results", r]), "sweep with lead_s");
    let swept = |scenario: &str| {
        let run = dir.join("lead").join("runs").join(scenario).join("const-velocity_hdl64_s1");
        let run_json: serde_json::Value = serde_json::from_slice(&fs::read(run.join("run.json")).expect("run.json")).expect("JSON");
        let first: serde_json::Value = serde_json::from_str(fs::read_to_string(run.join("frames.jsonl")).expect("frames").lines().next().expect("a record")).expect("JSON");
        (run_json["lead_s"].as_f64(), first["t"].as_f64())
    };
    assert_eq!(swept("4way_stop"), (Some(25.0), Some(65.0)));
    assert_eq!(swept("car_following"), (None, Some(20.0)));
    for (bad, says) in [("lead_s = -2.0", "lead_s -2"), ("lead_s = { roundabout = 5.0 }", "roundabout")] {
        let suite = dir.join("bad.toml");
        fs::write(&suite, format!("name = \"bad\"\nscenarios = [\"4way_stop\"]\nseeds = [1]\npredictors = [\"const-velocity\"]\n{bad}\n")).expect("write");
        let out = harness(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--results", r]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(says), "{bad}: {err}");
    }
}
