//! `harness eval`: recomputes metrics.json from a frames.jsonl, draws its plots; bad input is reported with
//! its line and field, NaN with its frame, detection, step and field.

use std::fs;

use serde_json::json;

use crate::util::{harness, ok, scratch};

/// A forecast moving at constant velocity `v` along +x from `x0`, 30 steps.
fn forecast(x0: f64, y: f64, v: f64) -> Vec<serde_json::Value> {
    (1..=30)
        .map(|k| {
            let t = f64::from(k) / 10.0;
            json!({"t": t, "mu_x": x0 + v * t, "mu_y": y, "sigma_x": 0.5 + 0.1 * t, "sigma_y": 0.3, "rho": 0.1, "eta": 0.0, "kappa": 50.0})
        })
        .collect()
}

/// 40 frames, two cars driving east in parallel lanes at 10 m/s, detected with small offsets, one false
/// positive per frame on top of car b (so its forecast collides with b's).
fn frames_jsonl() -> String {
    let mut out = String::new();
    for f in 0..40u32 {
        let t = f64::from(f) / 10.0;
        let car = |id: &str, y: f64| json!({"id": id, "box": {"x": 10.0 * t, "y": y, "heading": 0.0, "length": 4.5, "width": 1.8}, "visible": true, "points": 40});
        let det = |score: f64, dx: f64, y: f64, gt: Option<&str>| json!({
            "score": score, "box": {"x": 10.0 * t + dx, "y": y, "heading": 0.01, "length": 4.4, "width": 1.8}, "gt_id": gt,
            "forecast": forecast(10.0 * t + dx, y, 10.0)});
        let line = json!({"frame": f, "t": t, "ego": {"x": -20.0, "y": 0.0, "heading": 0.0},
            "actors": [car("a", 0.0), car("b", 3.5)],
            "detections": [det(0.9, 0.2, 0.0, Some("a")), det(0.8, -0.3, 3.5, Some("b")), det(0.3, 1.0, 3.6, None)]});
        out.push_str(&line.to_string());
        out.push('\n');
    }
    out
}

#[test]
fn eval_writes_metrics_and_plots_and_is_reproducible() {
    let dir = scratch("eval_ok");
    let frames = dir.join("frames.jsonl");
    fs::write(&frames, frames_jsonl()).expect("write frames");
    ok(harness(&["eval", "--frames", frames.to_str().expect("utf-8")]), "eval");
    let m: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("metrics.json")).expect("metrics.json")).expect("JSON");
    // 80 GT over 40 frames, all found with IoU > 0.7; 40 false positives scoring lower than every TP.
    assert_eq!(m["detection"]["num_gt"], 80, "{m}");
    assert_eq!(m["detection"]["num_det"], 120, "{m}");
    assert!((m["detection"]["ap"]["0.7"].as_f64().expect("ap") - 1.0).abs() < 1e-12, "{m}");
    // At 80 % recall the threshold keeps only the true positives: 2 parallel trajectories 3.5 m apart, no collision.
    assert_eq!(m["collision_permille"]["0-3s"], 0.0, "{m}");
    // Their forecasts move with the truth: L2 at 0 s is the detection offset (20 or 30 cm).
    let l2_0 = m["forecast"]["l2_cm"]["0s"].as_f64().expect("l2");
    assert!((l2_0 - 25.0).abs() < 1e-9, "L2 at 0 s {l2_0} cm, want 25");
    // By speed, beside constant velocity of the same boxes: frames 5-29 have a detection 0.5 s before and a truth
    // 1 s after; both forecasts move with the truth, so both are off by the detection offset alone.
    let s: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("forecast_by_speed.json")).expect("forecast_by_speed.json")).expect("JSON");
    assert_eq!((s["all"]["pairs_1s"].as_u64(), s["without_history"].as_u64()), (Some(50), Some(10)), "{s}");
    for key in ["l2_1s_cm", "cv_l2_1s_cm"] {
        let v = s["all"][key].as_f64().expect("number");
        assert!((v - 25.0).abs() < 1e-6, "{key} {v}, want 25");
    }
    assert!(s["all"]["speed_bias_mps"].as_f64().expect("bias").abs() < 1e-6, "{s}");
    for png in ["pr_curve.png", "collision_vs_recall.png", "l2_vs_horizon.png", "l2_by_speed.png"] {
        let bytes = fs::read(dir.join(png)).unwrap_or_else(|e| panic!("{png}: {e}"));
        assert!(bytes.starts_with(b"\x89PNG"), "{png} is not a PNG");
    }
    // Recomputing gives the same bytes.
    let again = dir.join("again.json");
    ok(harness(&["eval", "--frames", frames.to_str().expect("utf-8"), "--out", again.to_str().expect("utf-8"), "--no-plots"]), "eval again");
    assert_eq!(fs::read(dir.join("metrics.json")).expect("a"), fs::read(&again).expect("b"));
    // The baseline over 1 s instead (the paper's ten sweeps): frames 10-29 have that history, the rest are left out.
    let lag = dir.join("lag1");
    fs::create_dir_all(&lag).expect("mkdir");
    ok(harness(&["eval", "--frames", frames.to_str().expect("utf-8"), "--out", lag.join("metrics.json").to_str().expect("utf-8"), "--cv-lag", "1.0"]), "eval --cv-lag 1.0");
    let s: serde_json::Value = serde_json::from_slice(&fs::read(lag.join("forecast_by_speed.json")).expect("forecast_by_speed.json")).expect("JSON");
    assert_eq!((s["all"]["pairs_1s"].as_u64(), s["without_history"].as_u64(), s["cv_lag_s"].as_f64()), (Some(40), Some(20), Some(1.0)), "{s}");
    for bad in ["0", "-0.5", "nan"] {
        let out = harness(&["eval", "--frames", frames.to_str().expect("utf-8"), "--out", lag.join("bad.json").to_str().expect("utf-8"), &format!("--cv-lag={bad}")]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("expected a positive number of seconds"), "--cv-lag {bad}: {err}");
        assert!(!lag.join("bad.json").exists(), "--cv-lag {bad} wrote metrics");
    }
}

fn expect_eval_failure(name: &str, text: &str, phrases: &[&str]) {
    let dir = scratch(name);
    let frames = dir.join("frames.jsonl");
    fs::write(&frames, text).expect("write");
    let out = harness(&["eval", "--frames", frames.to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    for p in phrases {
        assert!(stderr.contains(p), "{name}: message lacks '{p}': {stderr}");
    }
    assert!(!dir.join("metrics.json").exists(), "{name}: metrics.json written despite the error");
}

#[test]
fn malformed_line_names_its_line_and_field() {
    let good = frames_jsonl();
    let mut lines: Vec<String> = good.lines().map(str::to_string).collect();
    lines[6] = lines[6].replace("\"score\":0.9", "\"score\":\"high\"");
    expect_eval_failure("eval_malformed", &lines.join("\n"), &["frames.jsonl", "line 7", "invalid type"]);
    let half = &good[..good.len() / 2];
    let last_line = format!("line {}", half.lines().count());
    expect_eval_failure("eval_truncated", half, &[last_line.as_str(), "EOF while parsing"]);
}

#[test]
fn nan_in_a_forecast_is_an_error_that_says_where() {
    let good = frames_jsonl();
    let mut lines: Vec<serde_json::Value> = good.lines().map(|l| serde_json::from_str(l).expect("json")).collect();
    // JSON has no NaN: other tools write it as a bare token; serde rejects it at parse time, which we report
    // with its line. A finite but invalid value (sigma <= 0) gets the frame/detection/step/field location.
    lines[3]["detections"][1]["forecast"][4]["sigma_x"] = json!(-1.0);
    let text: Vec<String> = lines.iter().map(|v| v.to_string()).collect();
    expect_eval_failure("eval_bad_sigma", &text.join("\n"), &["(frame 3)", "detections[1]", "forecast[4]", "sigma_x", "expected a finite number >= 1e-6"]);
    let nan = good.lines().enumerate().map(|(i, l)| if i == 5 { l.replacen("\"mu_x\":", "\"mu_x\":NaN,\"x\":", 1) } else { l.to_string() }).collect::<Vec<_>>().join("\n");
    expect_eval_failure("eval_nan", &nan, &["line 6"]);
}
