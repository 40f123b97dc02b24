//! Bad input: a clear message naming the file and the field, a non-zero exit, no panic, no partial output.

use std::fs;
use std::path::Path;

use crate::util::{harness, repo, scratch};

/// Runs `record` on `scenario`, expects failure whose stderr contains every phrase, and no output file.
fn expect_failure(scenario: &str, dir: &Path, phrases: &[&str]) {
    let out_path = dir.join("out.jsonl");
    let out = harness(&["record", scenario, "--frames", "5", "--out", out_path.to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "expected exit 1 for {scenario}, got {}; stderr: {stderr}", out.status);
    assert!(!stderr.contains("panicked"), "panic for {scenario}: {stderr}");
    for p in phrases {
        assert!(stderr.contains(p), "message for {scenario} lacks '{p}': {stderr}");
    }
    let left: Vec<_> = fs::read_dir(dir).expect("dir").flatten().map(|e| e.file_name()).filter(|n| n.to_string_lossy().starts_with("out")).collect();
    assert!(left.is_empty(), "{scenario}: left {left:?} behind");
}

const GOOD: &str = r#"name = "x"
description = "d"
backend = "sumo"
duration_s = 10.0
warmup_s = 0.0
seeds = [1]
lidar = "hdl64"
[ego]
id = "ego"
[files]
sumocfg = "x.sumocfg"
net = "x.net.xml"
"#;

fn scenario_dir(name: &str, toml: &str, net: Option<&str>) -> std::path::PathBuf {
    let dir = scratch(&format!("bad_{name}"));
    let sc = dir.join("scenario");
    fs::create_dir_all(&sc).expect("mkdir");
    fs::write(sc.join("scenario.toml"), toml).expect("write toml");
    fs::write(sc.join("x.sumocfg"), r#"<configuration><input><net-file value="x.net.xml"/></input></configuration>"#).expect("cfg");
    if let Some(net) = net {
        fs::write(sc.join("x.net.xml"), net).expect("net");
    }
    dir
}

#[test]
fn missing_field_is_named() {
    let dir = scenario_dir("missing_field", &GOOD.replace("duration_s = 10.0\n", ""), Some("<net/>"));
    expect_failure(dir.join("scenario").to_str().expect("utf-8"), &dir, &["scenario.toml", "duration_s"]);
}

#[test]
fn unknown_backend_is_named() {
    let dir = scenario_dir("unknown_backend", &GOOD.replace(r#"backend = "sumo""#, r#"backend = "carla""#), Some("<net/>"));
    expect_failure(dir.join("scenario").to_str().expect("utf-8"), &dir, &["scenario.toml", "carla", "sumo", "highway_env"]);
}

#[test]
fn missing_net_is_named() {
    let dir = scenario_dir("missing_net", GOOD, None);
    expect_failure(dir.join("scenario").to_str().expect("utf-8"), &dir, &["scenario.toml", "files.net", "x.net.xml", "does not exist"]);
}

#[test]
fn corrupt_net_is_named() {
    let dir = scenario_dir("corrupt_net", GOOD, Some("<net><edge id=\"a\" from=\"b\" to=\"c\"><lane id=\"a_0\" shape=\"1,2 3,\"/></edge></net>"));
    expect_failure(dir.join("scenario").to_str().expect("utf-8"), &dir, &["x.net.xml", "line 1", "a_0", "shape"]);
    let dir = scenario_dir("truncated_net", GOOD, Some("<net><edge id=\"a\""));
    expect_failure(dir.join("scenario").to_str().expect("utf-8"), &dir, &["x.net.xml", "not valid XML"]);
}

#[test]
fn unknown_scenario_lists_the_library() {
    let dir = scratch("bad_unknown_name");
    expect_failure("no_such_scenario", &dir, &["unknown scenario 'no_such_scenario'", "4way_stop", "dense_grid"]);
}

#[test]
fn missing_output_folder_is_refused_before_running() {
    let dir = scratch("bad_out_dir");
    let out = dir.join("nope").join("out.jsonl");
    let res = harness(&["record", "4way_stop", "--out", out.to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("does not exist") && stderr.contains("nope"), "{stderr}");
}

#[test]
fn replay_of_a_corrupt_trace_names_the_line() {
    let dir = scratch("bad_trace");
    let good = repo().join("tests/data/replay/trace.jsonl");
    let text = fs::read_to_string(&good).expect("fixture trace");
    let trace = dir.join("t.jsonl");
    let mut lines: Vec<&str> = text.lines().collect();
    lines[2] = "{\"frame\": 2, \"t\": ";
    fs::write(&trace, lines.join("\n")).expect("write");
    fs::copy(good.with_extension("map.json"), trace.with_extension("map.json")).expect("copy map");
    let png = dir.join("out.png");
    let res = harness(&["render", "--trace", trace.to_str().expect("utf-8"), "--out", png.to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert_eq!(res.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("t.jsonl") && stderr.contains("line 3"), "{stderr}");
    assert!(!png.exists());
}

/// A model backend this build lacks, or one that does not exist, is refused before anything runs.
#[test]
fn missing_or_unknown_model_backend_is_refused_in_words() {
    let dir = scratch("bad_backend");
    let r = dir.to_str().expect("utf-8");
    let mut cases = vec![("tpu", "unknown backend 'tpu' (one of flex, libtorch, cuda, wgpu)")];
    if !cfg!(feature = "cuda") {
        cases.push(("cuda", "rebuild with `--features cuda`"));
    }
    for (backend, phrase) in cases {
        let out = harness(&["scenario", "4way_stop", "--frames", "5", "--backend", backend, "--results", r, "--run-id", "x"]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{backend}: {stderr}");
        assert!(stderr.contains(phrase) && !stderr.contains("panicked"), "{backend}: {stderr}");
        assert!(!dir.join("4way_stop").exists(), "{backend}: nothing written");
    }
}
