//! `harness sweep`: a suite with one broken scenario reports that run as failed and finishes the others; the
//! summary files are written; shards partition the runs and `harness merge` joins them into the same summary;
//! a baseline with a moved metric is a regression (exit 1) that names the metric.

use std::fs;

use crate::util::{harness, ok, scratch};

#[test]
fn a_broken_run_is_reported_and_the_rest_finish() {
    let dir = scratch("sweep_broken");
    let broken = dir.join("broken_scenario");
    fs::create_dir_all(&broken).expect("mkdir");
    fs::write(broken.join("scenario.toml"), "name = \"broken_scenario\"\nbackend = \"sumo\"\n").expect("write toml");
    let suite = dir.join("suite.toml");
    fs::write(
        &suite,
        format!("name = \"tmp\"\nscenarios = [\"car_following\", \"{}\"]\nseeds = [1]\npredictors = [\"const-velocity\", \"oracle\"]\nframes = 40\n", broken.display()),
    )
    .expect("write suite");
    let results = dir.join("results");
    let r = results.to_str().expect("utf-8");
    let out = harness(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--results", r, "--jobs", "2"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("4 runs, 2 ok, 2 failed"), "{stdout}");
    let summary: serde_json::Value = serde_json::from_slice(&fs::read(results.join("tmp/summary.json")).expect("summary.json")).expect("JSON");
    let runs = summary["runs"].as_array().expect("runs");
    let ok_runs: Vec<_> = runs.iter().filter(|r| r["status"] == "ok").collect();
    assert_eq!(ok_runs.len(), 2);
    assert!(ok_runs.iter().all(|r| r["scenario"] == "car_following" && r["metrics"]["detection.num_gt"].as_f64().is_some()));
    let failed: Vec<_> = runs.iter().filter(|r| r["status"] == "failed").collect();
    assert!(failed.iter().all(|r| r["error"].as_str().is_some_and(|e| !e.is_empty())), "{failed:?}");
    for f in ["summary.csv", "summary.md"] {
        assert!(results.join("tmp").join(f).is_file(), "{f}");
    }
    // The same sweep again without --resume is refused before it starts, and the summary stays.
    let before = fs::read(results.join("tmp/summary.json")).expect("summary.json");
    let again = harness(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--results", r]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && err.contains("--resume") && err.contains("2 of this sweep's 4 runs"), "{err}");
    assert_eq!(fs::read(results.join("tmp/summary.json")).expect("summary.json"), before, "a refused sweep rewrote the summary");
    // Shards 0/2 and 1/2 of the same suite, merged, give the same rows.
    for k in ["0/2", "1/2"] {
        let _ = harness(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--results", r, "--shard", k, "--resume"]);
    }
    // One shard alone is refused by name, and taken with --partial.
    let shard0 = results.join("tmp/summary.shard-0-of-2.json");
    let lone = harness(&["merge", shard0.to_str().expect("utf-8"), "--out", dir.join("lone").to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&lone.stderr);
    assert!(!lone.status.success() && err.contains("1/2") && err.contains("--partial"), "{err}");
    assert!(!dir.join("lone").exists(), "a refused merge wrote its folder");
    ok(harness(&["merge", shard0.to_str().expect("utf-8"), "--out", dir.join("lone").to_str().expect("utf-8"), "--partial"]), "merge --partial");
    let merged = dir.join("merged");
    ok(
        harness(&["merge", results.join("tmp/summary.shard-0-of-2.json").to_str().expect("utf-8"), results.join("tmp/summary.shard-1-of-2.json").to_str().expect("utf-8"), "--out", merged.to_str().expect("utf-8")]),
        "merge",
    );
    let m: serde_json::Value = serde_json::from_slice(&fs::read(merged.join("summary.json")).expect("merged")).expect("JSON");
    let keys = |v: &serde_json::Value| v["runs"].as_array().expect("runs").iter().map(|r| (r["scenario"].to_string(), r["predictor"].to_string(), r["status"].to_string())).collect::<Vec<_>>();
    assert_eq!(keys(&m), keys(&summary));
    // A baseline whose oracle detection count differs is a regression naming the metric (a count: defined in
    // every run, where an L2 is left out of a run that matched nothing).
    let mut base = summary.clone();
    let mut num_det = None;
    for r in base["runs"].as_array_mut().expect("runs") {
        if r["predictor"] == "oracle" && r["status"] == "ok" {
            num_det = r["metrics"]["detection.num_det"].as_f64();
            r["metrics"]["detection.num_det"] = serde_json::json!(12345.0);
        }
    }
    let num_det = num_det.expect("the oracle run has a detection count");
    let base_path = dir.join("base.json");
    fs::write(&base_path, serde_json::to_vec(&base).expect("json")).expect("write");
    let only_ok = dir.join("ok_suite.toml");
    fs::write(&only_ok, "name = \"tmp\"\nscenarios = [\"car_following\"]\nseeds = [1]\npredictors = [\"const-velocity\", \"oracle\"]\nframes = 40\n").expect("write");
    let out = harness(&["sweep", "--suite", only_ok.to_str().expect("utf-8"), "--results", r, "--resume", "--baseline", base_path.to_str().expect("utf-8"), "--tolerance", "1%"]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(stdout.contains(&format!("regression: car_following seed 1 oracle hdl64: detection.num_det 12345 -> {num_det}")), "{stdout}");
    // A baseline that holds none of the sweep's runs guards nothing: an error, not "no regression".
    let empty = dir.join("empty_base.json");
    fs::write(&empty, r#"{"suite": "tmp", "runs": []}"#).expect("write");
    let out = harness(&["sweep", "--suite", only_ok.to_str().expect("utf-8"), "--results", r, "--resume", "--baseline", empty.to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("holds none of this sweep's 2 runs"), "{err}");
}

/// The `ci` suite against its committed baseline (regenerate with
/// `harness sweep --suite ci && cp results/ci/summary.json results/baselines/ci.json` when a change is meant).
///
/// Relative tolerance 1e-4 (`0.01%`), not bit for bit: on one machine runs are byte-identical (tests/determinism.rs),
/// but between CPU models the float sums of the model's forward come out in another order (most likely burn-flex's
/// run-time SIMD choice, macerator picking AVX-512 where the CPU has it, and gemm's cache-sized blocks; the CPUs
/// were not compared side by side). Measured between two machines: the learned rows move by at most 7.4e-7
/// relative, the SUMO-only rows (const-velocity, oracle) not at all; a change to the model, the data path or the
/// metrics moves them by far more.
#[test]
fn the_ci_suite_matches_its_committed_baseline() {
    let dir = scratch("sweep_ci");
    let baseline = crate::util::repo().join("results/baselines/ci.json");
    let out = harness(&["sweep", "--suite", "ci", "--results", dir.to_str().expect("utf-8"), "--jobs", "2", "--baseline", baseline.to_str().expect("utf-8"), "--tolerance", "0.01%"]);
    assert!(out.status.success(), "{}\n{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("24 runs, 24 ok, 0 failed"));
}
