//! `harness curve`: held-out metrics against a varied quantity, a line per forecaster; a point of several runs
//! at their mean with its runs listed; each line's points in order of x; the same inputs give the same bytes;
//! malformed points, a point given twice and missing folders are refused.

use std::fs;

use crate::compare::{frames_jsonl, write_run};
use crate::util::{harness, ok, scratch};

#[test]
fn a_curve_puts_each_point_at_its_runs_mean_and_refuses_bad_points() {
    let dir = scratch("curve");
    // Forecasts off across the lane by 0.1, 0.2 and 0.3 m at every step: L2 at 3 s of 10, 20 and 30 cm.
    let r: Vec<String> = [0.1, 0.2, 0.3].iter().enumerate().map(|(i, &e)| write_run(&dir, &format!("r{i}"), &frames_jsonl(2, move |_| e))).collect();
    let out = dir.join("out");
    let args = [
        "curve",
        "--point",
        &format!("model@2000={},{}", r[1], r[2]),
        "--point",
        &format!("model@1000={}", r[0]),
        "--point",
        &format!("other@1000={}", r[2]),
        "--x-label",
        "iterations",
        "--out",
        out.to_str().expect("utf-8"),
    ];
    let printed = ok(harness(&args), "curve");
    let stdout = String::from_utf8_lossy(&printed.stdout);
    let c: serde_json::Value = serde_json::from_slice(&fs::read(out.join("curve.json")).expect("curve.json")).expect("JSON");
    let p = c["points"].as_array().expect("points");
    let got: Vec<(String, f64, usize, f64)> = p
        .iter()
        .map(|p| {
            let label = p["label"].as_str().expect("label").to_string();
            (label, p["x"].as_f64().expect("x"), p["members"].as_array().expect("members").len(), p["values"]["l2_cm_3s"].as_f64().expect("l2"))
        })
        .collect();
    let want = [("model", 1000.0, 1, 10.0), ("model", 2000.0, 2, 25.0), ("other", 1000.0, 1, 30.0)];
    assert_eq!(got.len(), want.len(), "{c}");
    for (g, w) in got.iter().zip(want) {
        assert!(g.0 == w.0 && g.1 == w.1 && g.2 == w.2 && (g.3 - w.3).abs() < 1e-6, "{got:?}");
    }
    // Both cars are detected exactly: AP 1 at both IoUs; they never collide.
    assert_eq!((p[0]["values"]["ap_0_7"].as_f64(), p[0]["values"]["collision_permille_3s"].as_f64()), (Some(1.0), Some(0.0)), "{c}");
    assert!(stdout.contains("| model | 2000 | 2 | 80, 80 |") && stdout.contains("25.0 (20.0, 30.0)"), "{stdout}");
    for png in ["ap_0_7.png", "l2_3s.png", "collision_0_3s.png"] {
        assert!(fs::read(out.join(png)).expect(png).starts_with(b"\x89PNG"), "{png}");
    }
    let first = fs::read(out.join("curve.json")).expect("curve.json");
    ok(harness(&args), "curve again");
    assert_eq!(first, fs::read(out.join("curve.json")).expect("curve.json"));
    // A run over other frames (three windows, not two) is refused, and drawn with --mixed-frames.
    let longer = write_run(&dir, "longer", &frames_jsonl(3, |_| 0.1));
    let mixed = ["curve", "--point", &format!("model@1000={}", r[0]), "--point", &format!("model@2000={longer}"), "--out", out.to_str().expect("utf-8")];
    let o = harness(&mixed);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("not over the same frames") && err.contains("--mixed-frames"), "{err}");
    let mut with_flag = mixed.to_vec();
    with_flag.push("--mixed-frames");
    ok(harness(&with_flag), "curve --mixed-frames");
    for (point, want) in [
        (format!("model={}", r[0]), "expected LABEL@X=RUN"),
        (format!("model@many={}", r[0]), "is not a number"),
        (format!("model@1000={}", r[1]), "are at x = 1000"),
        ("model@3000=/nonexistent/run".to_string(), "no /nonexistent/run"),
    ] {
        let o = harness(&["curve", "--point", &format!("model@1000={}", r[0]), "--point", &point, "--out", out.to_str().expect("utf-8")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(want) && !err.contains("panicked"), "{point}: {err}");
    }
}
