//! `harness scenario`: the closed loop on real SUMO with the named baselines; its metrics are what
//! `harness eval` recomputes from its frames, the oracle is the floor, and the same seed gives the same run.

use std::fs;

use crate::util::{harness, ok, scratch};

fn run(dir: &std::path::Path, predictor: &str, run_id: &str) -> std::path::PathBuf {
    ok(
        harness(&["scenario", "4way_stop", "--seed", "2", "--frames", "120", "--predictor", predictor, "--results", dir.to_str().expect("utf-8"), "--run-id", run_id]),
        &format!("scenario {predictor}"),
    );
    dir.join("4way_stop").join(run_id)
}

fn metrics(run: &std::path::Path) -> serde_json::Value {
    serde_json::from_slice(&fs::read(run.join("metrics.json")).expect("metrics.json")).expect("JSON")
}

#[test]
fn baselines_close_the_loop_and_eval_reproduces_their_metrics() {
    let dir = scratch("scenario_loop");
    let cv = run(&dir, "const-velocity", "cv");
    let oracle = run(&dir, "oracle", "oracle");
    let (m_cv, m_or) = (metrics(&cv), metrics(&oracle));
    let run_json: serde_json::Value = serde_json::from_slice(&fs::read(cv.join("run.json")).expect("run.json")).expect("JSON");
    assert_eq!((run_json["seed"].as_u64(), run_json["predictor"].as_str(), run_json["frames"].as_u64()), (Some(2), Some("const-velocity"), Some(120)));
    assert_eq!(fs::read_to_string(cv.join("frames.jsonl")).expect("frames").lines().count(), 120);
    // Pictures: every 10th frame as a PNG, the GIF, the three plots.
    assert_eq!(fs::read_dir(cv.join("bev")).expect("bev").count(), 12);
    for f in ["bev/000000.png", "bev/000110.png", "pr_curve.png", "collision_vs_recall.png", "l2_vs_horizon.png"] {
        assert!(fs::read(cv.join(f)).unwrap_or_default().starts_with(b"\x89PNG"), "{f}");
    }
    assert!(fs::read(cv.join("scenario.gif")).unwrap_or_default().starts_with(b"GIF89a"), "scenario.gif");
    // Perfect perception of what the LiDAR sees: every evaluated actor is found exactly.
    assert!(m_cv["detection"]["num_gt"].as_u64().expect("num_gt") > 30, "{m_cv}");
    assert_eq!(m_cv["detection"]["ap"]["0.7"], 1.0, "{m_cv}");
    // The oracle forecasts the truth; constant velocity does not (vehicles brake for the stop line).
    assert_eq!(m_or["forecast"]["l2_cm"]["3s"], 0.0, "{m_or}");
    assert!(m_cv["forecast"]["l2_cm"]["3s"].as_f64().expect("l2") > 50.0, "{m_cv}");
    assert!(m_or["forecast"]["nll"]["centroid_3s"].as_f64().expect("nll") < m_cv["forecast"]["nll"]["centroid_3s"].as_f64().expect("nll"));
    // eval on the written frames gives the run's metrics.json byte for byte.
    let again = dir.join("again.json");
    ok(harness(&["eval", "--frames", cv.join("frames.jsonl").to_str().expect("utf-8"), "--out", again.to_str().expect("utf-8"), "--no-plots"]), "eval");
    assert_eq!(fs::read(cv.join("metrics.json")).expect("run"), fs::read(&again).expect("eval"));
    // Same scenario, seed and predictor: the same frames, bit for bit.
    let cv2 = run(&dir, "const-velocity", "cv2");
    assert_eq!(fs::read(cv.join("frames.jsonl")).expect("a"), fs::read(cv2.join("frames.jsonl")).expect("b"));
    // A finished run is never overwritten.
    let out = harness(&["scenario", "4way_stop", "--seed", "2", "--frames", "5", "--results", dir.to_str().expect("utf-8"), "--run-id", "cv"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("exists already"));
}

/// The README's main job as it runs from a fresh clone: the default predictor is SpAGNN from the committed
/// checkpoint; two runs give the same bytes, and `harness eval` reproduces its metrics.
#[test]
fn the_default_predictor_is_the_committed_model_and_is_deterministic() {
    let dir = scratch("scenario_spagnn");
    let results = dir.to_str().expect("utf-8");
    let go = |id: &str| ok(harness(&["scenario", "unprotected_left", "--seed", "1", "--frames", "40", "--results", results, "--run-id", id, "--pictures", "20"]), "scenario (default predictor)");
    let out = go("a");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("stage times per frame") && stdout.contains("model"), "{stdout}");
    go("b");
    let (a, b) = (dir.join("unprotected_left/a"), dir.join("unprotected_left/b"));
    let run_json: serde_json::Value = serde_json::from_slice(&fs::read(a.join("run.json")).expect("run.json")).expect("JSON");
    assert_eq!(run_json["predictor"], "spagnn");
    assert_eq!(run_json["checkpoint"]["variant"], "spagnn");
    assert_eq!(run_json["checkpoint"]["sha256"].as_str().map(str::len), Some(64));
    for f in ["frames.jsonl", "metrics.json"] {
        assert!(fs::read(a.join(f)).expect("a") == fs::read(b.join(f)).expect("b"), "{f} differs between identical runs");
    }
    let frames = fs::read_to_string(a.join("frames.jsonl")).expect("frames");
    assert_eq!(frames.lines().count(), 40);
    let again = dir.join("again.json");
    ok(harness(&["eval", "--frames", a.join("frames.jsonl").to_str().expect("utf-8"), "--out", again.to_str().expect("utf-8"), "--no-plots"]), "eval");
    assert_eq!(fs::read(a.join("metrics.json")).expect("run"), fs::read(&again).expect("eval"));
    // A learned predictor without its checkpoint is refused before anything runs.
    let out = harness(&["scenario", "unprotected_left", "--frames", "5", "--predictor", "gnn", "--checkpoint", dir.join("none").to_str().expect("utf-8"), "--results", results]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no usable checkpoint") && err.contains("harness train"), "{err}");
}

/// `--json`: one JSON object on stdout with the run, its metrics and the stage times.
#[test]
fn json_summary_on_stdout() {
    let dir = scratch("scenario_json");
    let out = ok(harness(&["scenario", "car_following", "--frames", "20", "--predictor", "oracle", "--pictures", "0", "--json", "--results", dir.to_str().expect("utf-8")]), "scenario --json");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is one JSON object");
    assert_eq!(v["run"]["predictor"], "oracle");
    assert!(v["metrics"]["detection"]["ap"]["0.5"].is_number(), "{v}");
    assert!(v["stage_ms"]["frame"].as_f64().is_some_and(|ms| ms > 0.0), "{v}");
    assert!(std::path::Path::new(v["results"].as_str().expect("results")).join("metrics.json").is_file());
}
