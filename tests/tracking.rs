//! The detect-track-forecast baselines run end to end on real SUMO, and are not copies of each other or of
//! the model: on the same frames, their forecasts differ.

use crate::util::{harness, ok, read_frames, scratch};

#[test]
fn tracking_baselines_run_and_differ_from_each_other_and_from_the_model() {
    let dir = scratch("tracking");
    let r = dir.to_str().expect("utf-8");
    let mut runs = Vec::new();
    for p in ["d+t+cv", "d+t+ctrv", "spagnn"] {
        ok(harness(&["scenario", "4way_stop", "--seed", "1", "--frames", "120", "--pictures", "0", "--predictor", p, "--results", r, "--run-id", p]), p);
        runs.push(read_frames(&dir.join("4way_stop").join(p).join("frames.jsonl")));
    }
    // The forecast of every reported detection, frame by frame.
    let forecasts = |frames: &[serde_json::Value]| -> Vec<String> { frames.iter().map(|f| f["detections"].to_string()).collect() };
    let (cv, ctrv, model) = (forecasts(&runs[0]), forecasts(&runs[1]), forecasts(&runs[2]));
    let with_tracks = runs[0].iter().filter(|f| f["detections"].as_array().is_some_and(|d| !d.is_empty())).count();
    assert!(with_tracks >= 20, "d+t+cv reports tracks in {with_tracks} of 120 frames");
    let differ = |a: &[String], b: &[String]| a.iter().zip(b).filter(|(x, y)| x != y).count();
    assert!(differ(&cv, &ctrv) >= 10, "d+t+cv and d+t+ctrv differ in only {} frames", differ(&cv, &ctrv));
    assert!(differ(&cv, &model) >= 20, "d+t+cv and spagnn differ in only {} frames", differ(&cv, &model));
    let m: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("4way_stop/d+t+cv/metrics.json")).expect("metrics")).expect("JSON");
    assert!(m["detection"]["ap"]["0.5"].as_f64().is_some_and(|ap| ap > 0.0), "{m}");
}
