//! `harness compare`: differences between runs over the same frames with paired block-bootstrap intervals;
//! the same inputs give the same bytes; a group of seeds by its mean, with the seeds resampled; runs over other
//! frames, a lone run, a missing folder and a malformed group are refused; a run over several validation sets
//! (DIR+DIR) is compared as the one set they make.

use std::fs;
use std::path::Path;

use serde_json::json;

use crate::util::{harness, ok, scratch};

/// `windows` windows of 40 frames (frame numbers 1000 apart), two cars driving east in parallel lanes at
/// 10 m/s, each detected exactly; their forecasts are off across the lane by `err(window)` metres at every
/// step.
pub(crate) fn frames_jsonl(windows: u32, err: impl Fn(u32) -> f64) -> String {
    windows_jsonl(0..windows, err)
}

/// Windows `ws` of [`frames_jsonl`]'s sequence (window w at frames and times of w x 1000).
fn windows_jsonl(ws: std::ops::Range<u32>, err: impl Fn(u32) -> f64) -> String {
    let mut out = String::new();
    for w in ws {
        for i in 0..40u32 {
            let n = w * 1000 + i;
            let t = f64::from(n) / 10.0;
            let e = err(w);
            let car = |id: &str, y: f64| json!({"id": id, "box": {"x": 10.0 * t, "y": y, "heading": 0.0, "length": 4.5, "width": 1.8}, "visible": true, "points": 40});
            let det = |score: f64, y: f64| {
                let forecast: Vec<_> = (1..=30)
                    .map(|k| {
                        let h = f64::from(k) / 10.0;
                        json!({"t": h, "mu_x": 10.0 * (t + h), "mu_y": y + e, "sigma_x": 0.5, "sigma_y": 0.5, "rho": 0.0, "eta": 0.0, "kappa": 50.0})
                    })
                    .collect();
                json!({"score": score, "box": {"x": 10.0 * t, "y": y, "heading": 0.0, "length": 4.5, "width": 1.8}, "gt_id": null, "forecast": forecast})
            };
            let line = json!({"frame": n, "t": t, "ego": {"x": -20.0, "y": 0.0, "heading": 0.0},
                "actors": [car("a", 0.0), car("b", 3.5)], "detections": [det(0.9, 0.0), det(0.8, 3.5)]});
            out.push_str(&line.to_string());
            out.push('\n');
        }
    }
    out
}

pub(crate) fn write_run(dir: &Path, name: &str, text: &str) -> String {
    let d = dir.join(name);
    fs::create_dir_all(&d).expect("run folder");
    fs::write(d.join("frames.jsonl"), text).expect("write frames");
    d.to_str().expect("utf-8").to_string()
}

#[test]
fn compare_separates_a_uniformly_better_run_and_is_reproducible() {
    let dir = scratch("compare_ok");
    let good = write_run(&dir, "good", &frames_jsonl(6, |_| 0.1));
    let bad = write_run(&dir, "bad", &frames_jsonl(6, |w| 0.1 + 0.1 * f64::from(w + 1)));
    let out = dir.join("out");
    let args = ["compare", "--run", &good, "--run", &format!("worse={bad}"), "--out", out.to_str().expect("utf-8")];
    let printed = ok(harness(&args), "compare");
    let stdout = String::from_utf8_lossy(&printed.stdout);
    assert!(stdout.contains("| good - worse |"), "{stdout}");
    let r: serde_json::Value = serde_json::from_slice(&fs::read(out.join("compare.json")).expect("compare.json")).expect("JSON");
    assert_eq!((r["frames"].as_u64(), r["blocks"].as_u64(), r["reference"].as_str()), (Some(240), Some(6), Some("good")), "{r}");
    assert_eq!(r["runs"][1]["label"], "worse");
    let l2_3s = &r["comparisons"][0]["statistics"][1];
    assert_eq!(l2_3s["statistic"], "l2_cm_3s");
    // Worse by 10 cm x the mean of 1..=6 = 35 cm, on the 2 x 10 actors a window that have a truth 3 s later.
    assert!((l2_3s["diff"].as_f64().expect("diff") + 35.0).abs() < 1e-6, "{l2_3s}");
    assert_eq!(l2_3s["items_a"], 6 * 20);
    let ci: Vec<f64> = l2_3s["ci95"].as_array().expect("ci").iter().map(|v| v.as_f64().expect("f64")).collect();
    assert!(ci[0] >= -60.0 - 1e-6 && ci[0] < -35.0 && ci[1] > -35.0 && ci[1] <= -10.0 + 1e-6, "{ci:?}");
    assert!(fs::read(out.join("compare.png")).expect("png").starts_with(b"\x89PNG"));
    let md = fs::read_to_string(out.join("compare.md")).expect("md");
    assert!(md.contains("**-35.0 ["), "{md}");
    // The same inputs and seed give the same bytes; another seed other intervals on the same differences.
    let first = fs::read(out.join("compare.json")).expect("compare.json");
    ok(harness(&args), "compare again");
    assert_eq!(first, fs::read(out.join("compare.json")).expect("compare.json"));
    // --true-speed: both cars drive at 10 m/s, so 5-15 keeps every pair (the same -35 cm) and 15- none.
    let speed = |range: &str, name: &str| {
        let o = dir.join(name);
        ok(harness(&["compare", "--run", &good, "--run", &format!("worse={bad}"), "--true-speed", range, "--out", o.to_str().expect("utf-8")]), range);
        let r: serde_json::Value = serde_json::from_slice(&fs::read(o.join("compare.json")).expect("compare.json")).expect("JSON");
        (r, fs::read_to_string(o.join("compare.md")).expect("md"))
    };
    let (r, md) = speed("5-15", "at_10");
    assert_eq!(r["true_speed"], json!({"from_mps": 5.0, "below_mps": 15.0}), "{r}");
    assert!((r["comparisons"][0]["statistics"][1]["diff"].as_f64().expect("diff") + 35.0).abs() < 1e-6, "{r}");
    assert_eq!(r["comparisons"][0]["statistics"][1]["items_a"], 6 * 20);
    assert!(md.contains("true speed over the next second is 5 to 15 m/s"), "{md}");
    let (r, _) = speed("15-", "fast");
    let l2 = &r["comparisons"][0]["statistics"][1];
    assert!(l2["items_a"] == 0 && l2["diff"] == 0.0 && r["true_speed"]["below_mps"].is_null(), "{r}");
    for bad_range in ["10", "10-5", "-1-3", "x-"] {
        let o = harness(&["compare", "--run", &good, "--run", &bad, &format!("--true-speed={bad_range}")]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains("expected LO-HI or LO-"), "{bad_range}: {err}");
    }
    let reseeded = ok(harness(&["compare", "--run", &good, "--run", &bad, "--seed", "3"]), "compare --seed 3");
    assert_ne!(String::from_utf8_lossy(&reseeded.stdout), stdout);
}

#[test]
fn a_group_of_seeds_is_compared_by_its_mean_with_its_spread_in_the_interval() {
    // "model" trained with two seeds, off by 0.1 and 0.5 m everywhere; "other" by 0.4 m. The mean is 10 cm
    // better, but one of the two seeds is 10 cm worse: drawing the seeds puts both signs in the interval.
    let dir = scratch("compare_groups");
    let s0 = write_run(&dir, "s0", &frames_jsonl(6, |_| 0.1));
    let s1 = write_run(&dir, "s1", &frames_jsonl(6, |_| 0.5));
    let other = write_run(&dir, "other", &frames_jsonl(6, |_| 0.4));
    let out = dir.join("out");
    let group = format!("model={s0},{s1}");
    let printed = ok(harness(&["compare", "--run", &group, "--run", &other, "--out", out.to_str().expect("utf-8")]), "compare a group");
    let stdout = String::from_utf8_lossy(&printed.stdout);
    assert!(stdout.contains("is a group") && stdout.contains("| model | 2 |"), "{stdout}");
    let r: serde_json::Value = serde_json::from_slice(&fs::read(out.join("compare.json")).expect("compare.json")).expect("JSON");
    assert_eq!(r["runs"][0]["members"].as_array().map(Vec::len), Some(2), "{r}");
    let l2_3s = &r["comparisons"][0]["statistics"][1];
    let f = |v: &serde_json::Value| v.as_f64().expect("f64");
    assert!((f(&l2_3s["a"]) - 30.0).abs() < 1e-6 && (f(&l2_3s["diff"]) + 10.0).abs() < 1e-6, "{l2_3s}");
    let ci = [f(&l2_3s["ci95"][0]), f(&l2_3s["ci95"][1])];
    assert!((ci[0] + 30.0).abs() < 1e-6 && (ci[1] - 10.0).abs() < 1e-6, "{ci:?}");
    // The same seed alone is separated from `other`: its interval is the frames' only.
    let alone = ok(harness(&["compare", "--run", &s0, "--run", &other]), "compare one seed");
    assert!(String::from_utf8_lossy(&alone.stdout).contains("**-30.0 ["));
    // Two seeds of `other` too, each 10 cm worse than `model` under the same seed: paired, that is separated.
    let o0 = write_run(&dir, "o0", &frames_jsonl(6, |_| 0.2));
    let o1 = write_run(&dir, "o1", &frames_jsonl(6, |_| 0.6));
    let others = format!("other={o0},{o1}");
    let paired = ok(harness(&["compare", "--run", &group, "--run", &others, "--paired-seeds"]), "compare --paired-seeds");
    let stdout = String::from_utf8_lossy(&paired.stdout);
    assert!(stdout.contains("| model - other (seeds paired) |") && stdout.contains("**-10.0 [-10.0, -10.0]"), "{stdout}");
    let unpaired = ok(harness(&["compare", "--run", &group, "--run", &others]), "compare two groups");
    assert!(!String::from_utf8_lossy(&unpaired.stdout).contains("**-10.0"));
    for (args, want) in [
        (["compare", "--run", &format!("{s0},{s1}"), "--run", &other], "a group of runs needs a label"),
        (["compare", "--run", &format!("model={s0},{s0}"), "--run", &other], "is listed twice"),
        (["compare", "--run", &format!("model={s0},"), "--run", &other], "an empty folder name"),
    ] {
        let out = harness(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(want), "{args:?}: {stderr}");
    }
}

#[test]
fn compare_refuses_other_frames_one_run_and_missing_folders() {
    let dir = scratch("compare_bad");
    let six = write_run(&dir, "six", &frames_jsonl(6, |_| 0.1));
    let five = write_run(&dir, "five", &frames_jsonl(5, |_| 0.1));
    let cases: [(&[&str], &str); 5] = [
        (&["compare", "--run", &six, "--run", &five], "different frames: 240 frames against 200"),
        (&["compare", "--run", &six], "at least two --run"),
        (&["compare", "--run", &six, "--run", "/nonexistent/run"], "--run /nonexistent/run: no /nonexistent/run (expected a run folder"),
        (&["compare", "--run", &six, "--run", &six], "two runs are labelled `six`"),
        (&["compare", "--run", &six, "--run", &five, "--reference", "seven"], "--reference seven: no run has that label"),
    ];
    for (args, want) in cases {
        let out = harness(args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(want), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
}

#[test]
fn a_run_over_several_sets_is_compared_as_the_one_set_they_make() {
    // Six windows, each a block; a run's error grows with the window. Split at window 3 into two "validation
    // sets" (the second one's frames and times restart from 3000, not 0, as another set's own numbering would
    // not line up either), then joined with +: the same blocks in the same order, so the same statistics.
    let dir = scratch("compare_sets");
    let err_a = |w: u32| 0.1 + 0.05 * f64::from(w);
    let err_b = |w: u32| 0.3 - 0.02 * f64::from(w);
    let whole_a = write_run(&dir, "whole_a", &frames_jsonl(6, err_a));
    let whole_b = write_run(&dir, "whole_b", &frames_jsonl(6, err_b));
    let shift = |text: String| -> String {
        // The second set numbered from 0 again: frames and times moved back by window 3's start.
        text.lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).expect("line");
                v["frame"] = json!(v["frame"].as_u64().expect("frame") - 3000);
                v["t"] = json!(v["t"].as_f64().expect("t") - 300.0);
                format!("{v}\n")
            })
            .collect()
    };
    let a1 = write_run(&dir, "a_set1", &windows_jsonl(0..3, err_a));
    let a2 = write_run(&dir, "a_set2", &shift(windows_jsonl(3..6, err_a)));
    let b1 = write_run(&dir, "b_set1", &windows_jsonl(0..3, err_b));
    let b2 = write_run(&dir, "b_set2", &shift(windows_jsonl(3..6, err_b)));
    let whole_out = dir.join("whole");
    let joined_out = dir.join("joined");
    ok(harness(&["compare", "--run", &format!("A={whole_a}"), "--run", &format!("B={whole_b}"), "--out", whole_out.to_str().expect("utf-8")]), "compare whole");
    let printed = ok(
        harness(&["compare", "--run", &format!("A={a1}+{a2}"), "--run", &format!("B={b1}+{b2}"), "--out", joined_out.to_str().expect("utf-8")]),
        "compare joined",
    );
    assert!(String::from_utf8_lossy(&printed.stdout).contains("spans several validation sets"));
    let read = |d: &Path| -> serde_json::Value { serde_json::from_slice(&fs::read(d.join("compare.json")).expect("compare.json")).expect("JSON") };
    let (whole, joined) = (read(&whole_out), read(&joined_out));
    assert_eq!((joined["frames"].as_u64(), joined["blocks"].as_u64()), (Some(240), Some(6)), "{joined}");
    assert_eq!(joined["comparisons"], whole["comparisons"]);
    assert_eq!(joined["runs"][0]["l2_cm_3s"], whole["runs"][0]["l2_cm_3s"]);
    assert_eq!(joined["runs"][1]["members"][0]["sets"].as_array().map(Vec::len), Some(2), "{joined}");
    // Without the gap the second set's first window would continue the first set's last one: joined, a
    // 3 s forecast near the end of set 1 must find no truth in set 2. The first set alone has 3 windows of
    // 10 actor-frames each with a truth 3 s later, x 2 cars; the join adds exactly the second set's.
    let one_set = ok(harness(&["compare", "--run", &format!("A={a1}"), "--run", &format!("B={b1}")]), "compare one set");
    assert!(String::from_utf8_lossy(&one_set.stdout).contains("| A - B | 60 |"), "{}", String::from_utf8_lossy(&one_set.stdout));
    assert!(String::from_utf8_lossy(&printed.stdout).contains("| A - B | 120 |"), "{}", String::from_utf8_lossy(&printed.stdout));
    // Sets in another order are other frames (their numbers agree, their ground truth does not); a set twice,
    // an empty or a missing one is refused.
    for (spec_a, want) in [
        (format!("A={a2}+{a1}"), "has the same actors in other places"),
        (format!("A={a1}+{a1}"), "is listed twice"),
        (format!("A={a1}+"), "an empty folder name"),
        (format!("A={a1}+/nonexistent/set"), "no /nonexistent/set"),
    ] {
        let out = harness(&["compare", "--run", &spec_a, "--run", &format!("B={b1}+{b2}")]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && stderr.contains(want) && !stderr.contains("panicked"), "{spec_a}: {stderr}");
    }
}
