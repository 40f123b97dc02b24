//! Our SUMO bridge against SUMO's own FCD output, same config and seed: front-bumper points within 1e-6 m,
//! headings within 1e-6 rad, the same vehicles at the same times. Also: the binary under a bare environment.

use std::collections::HashMap;
use std::process::Command;

use crate::util::{harness, harness_cmd, ok, read_frames, record, repo, scratch};

fn setup_paths() -> serde_json::Value {
    let out = ok(harness(&["setup"]), "setup");
    serde_json::from_slice(&out.stdout).expect("setup prints JSON")
}

/// (time label in ms, id) -> (x, y, angle in degrees) of every vehicle in an FCD file.
fn read_fcd(path: &std::path::Path) -> HashMap<(i64, String), (f64, f64, f64)> {
    let text = std::fs::read_to_string(path).expect("fcd written");
    let doc = roxmltree::Document::parse(&text).expect("fcd is XML");
    let mut out = HashMap::new();
    for ts in doc.descendants().filter(|n| n.has_tag_name("timestep")) {
        let t: f64 = ts.attribute("time").and_then(|v| v.parse().ok()).expect("time");
        for v in ts.children().filter(|n| n.has_tag_name("vehicle")) {
            let num = |a: &str| v.attribute(a).and_then(|x| x.parse::<f64>().ok()).expect("numeric attribute");
            out.insert(((t * 1000.0).round() as i64, v.attribute("id").expect("id").to_string()), (num("x"), num("y"), num("angle")));
        }
    }
    out
}

fn wrap(a: f64) -> f64 {
    let r = (a + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    if r <= -std::f64::consts::PI { r + std::f64::consts::TAU } else { r }
}

#[test]
fn bridge_matches_sumo_fcd_output_on_4way_stop() {
    let dir = scratch("fcd");
    let trace = record("4way_stop", 7, Some(250), &dir, "trace.jsonl");
    let frames = read_frames(&trace);
    let last_t = frames.last().and_then(|f| f["t"].as_f64()).expect("t");
    let paths = setup_paths();
    let fcd = dir.join("fcd.xml");
    let cfg = repo().join("scenarios/4way_stop/4way_stop.sumocfg");
    let status = Command::new(paths["sumo"].as_str().expect("sumo path"))
        .env("SUMO_HOME", paths["sumo_home"].as_str().expect("sumo_home"))
        .arg("-c").arg(&cfg)
        .args(["--seed", "7", "--step-length", "0.1", "--no-step-log", "true", "--precision", "10"])
        .arg("--fcd-output").arg(&fcd)
        .args(["--end", &format!("{:.1}", last_t + 0.1)])
        .output()
        .expect("run sumo");
    assert!(status.status.success(), "sumo failed: {}", String::from_utf8_lossy(&status.stderr));
    let sumo = read_fcd(&fcd);
    let (mut compared, mut worst_m, mut worst_rad) = (0usize, 0f64, 0f64);
    for f in &frames {
        let t_ms = (f["t"].as_f64().expect("t") * 1000.0).round() as i64;
        let ours: Vec<&serde_json::Value> = std::iter::once(&f["ego"]).chain(f["actors"].as_array().expect("actors")).collect();
        let theirs = sumo.keys().filter(|(t, _)| *t == t_ms).count();
        assert_eq!(ours.len(), theirs, "t = {t_ms} ms: we see {} road users, SUMO's FCD {theirs}", ours.len());
        for a in ours {
            let id = a["id"].as_str().expect("id");
            let b = if a.get("box").is_some() { &a["box"] } else { a };
            let g = |k: &str| b[k].as_f64().expect("number");
            let (x, y, heading, length) = (g("x"), g("y"), g("heading"), g("length"));
            let front = (x + heading.cos() * length / 2.0, y + heading.sin() * length / 2.0);
            let &(fx, fy, angle) = sumo.get(&(t_ms, id.to_string())).unwrap_or_else(|| panic!("{id} at {t_ms} ms missing from FCD"));
            let dm = (front.0 - fx).hypot(front.1 - fy);
            let drad = wrap(heading - (90.0 - angle).to_radians()).abs();
            assert!(dm <= 1e-6 && drad <= 1e-6, "{id} at t = {t_ms} ms: ours front {front:?} heading {heading}, FCD ({fx}, {fy}) angle {angle}: {dm} m, {drad} rad");
            worst_m = worst_m.max(dm);
            worst_rad = worst_rad.max(drad);
            compared += 1;
        }
    }
    assert!(compared > 1000, "only {compared} states compared");
    eprintln!("compared {compared} states: worst {worst_m:e} m, {worst_rad:e} rad");
}

#[test]
fn binary_runs_under_a_bare_environment() {
    let dir = scratch("bare_env");
    // Make sure the venv exists first (its creation is tested by every other test's first call).
    setup_paths();
    let out_path = dir.join("bare.jsonl");
    let out = harness_cmd(&["record", "4way_stop", "--seed", "1", "--frames", "20", "--out", out_path.to_str().expect("utf-8")])
        .env_clear()
        .env("PATH", "/usr/bin:/bin")
        .output()
        .expect("start harness");
    let out = ok(out, "record under env -i");
    assert_eq!(read_frames(&out_path).len(), 20, "stderr: {}", String::from_utf8_lossy(&out.stderr));
}

/// The ego's speed in the last frames of a run commanded to hold `speed`.
fn commanded_speeds(scenario: &str, speed: &str, frames: u64) -> Vec<f64> {
    let dir = scratch(&format!("ego_speed_{scenario}"));
    let out_path = dir.join("t.jsonl");
    let frames_s = frames.to_string();
    ok(harness(&["record", scenario, "--seed", "1", "--frames", &frames_s, "--ego-speed", speed, "--out", out_path.to_str().expect("utf-8")]), "record --ego-speed");
    read_frames(&out_path).iter().rev().take(10).map(|f| f["ego"]["speed"].as_f64().expect("speed")).collect()
}

#[test]
fn ego_commands_reach_sumo_and_highway_env() {
    // 4way_stop's ego departs at 13.9 m/s; commanded to 5 m/s it slows down within a few seconds and holds it.
    let sumo = commanded_speeds("4way_stop", "5", 80);
    assert!(sumo.iter().all(|v| (v - 5.0).abs() < 1e-9), "SUMO ego speeds {sumo:?}");
    // highway-env's ego takes the commanded speed as its desired speed (about 25 m/s uncommanded).
    let hw = commanded_speeds("hwenv_highway", "10", 150);
    assert!(hw.iter().all(|v| (v - 10.0).abs() < 0.5), "highway-env ego speeds {hw:?}");
}

#[test]
fn a_users_own_sumocfg_runs_as_it_is() {
    let dir = scratch("user_sumocfg");
    // The library net exists once any 4way_stop run has built it.
    record("4way_stop", 1, Some(1), &dir, "warm.jsonl");
    let cfg = repo().join("scenarios/4way_stop/4way_stop.sumocfg");
    let out_path = dir.join("user.jsonl");
    ok(harness(&["record", "--sumocfg", cfg.to_str().expect("utf-8"), "--warmup", "30", "--duration", "5", "--out", out_path.to_str().expect("utf-8")]), "record --sumocfg");
    let frames = read_frames(&out_path);
    assert_eq!(frames.len(), 50);
    assert!((frames[0]["t"].as_f64().expect("t") - 30.0).abs() < 1e-9, "first frame at the end of warm-up: {}", frames[0]["t"]);
    // No ego named: the first vehicle SUMO lists becomes the ego, and it is not among the actors.
    let ego = frames[0]["ego"]["id"].as_str().expect("ego id").to_string();
    assert!(frames.iter().all(|f| f["actors"].as_array().expect("actors").iter().all(|a| a["id"] != ego.as_str())));
}

#[test]
fn a_failing_pip_says_why_and_what_to_run() {
    let dir = scratch("pip_failure");
    let venv = dir.join("venv");
    let out = harness_cmd(&["setup"])
        .env("INTERPLAY_VENV", &venv)
        .env("PIP_NO_INDEX", "1")
        .env("PIP_FIND_LINKS", dir.to_str().expect("utf-8"))
        .output()
        .expect("start harness");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("creating the Python virtual environment"), "{stderr}");
    assert!(stderr.contains("could not install the requirements") && stderr.contains("run it yourself") && stderr.contains("pip install -r"), "{stderr}");
    assert!(!venv.join(".interplay-requirements.sha256").exists(), "a failed install must not look finished");
}
