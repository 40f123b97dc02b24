//! `harness train` end to end: a real SUMO training set, the cpu model overfitting two frames (total loss down
//! at least 10x, its detections then matching the ground truth), a checkpoint that `--resume` continues, and
//! refusals of bad checkpoints.

use std::fs;
use std::path::Path;

use crate::util::{harness, ok, scratch};

fn history(dir: &std::path::Path) -> Vec<serde_json::Value> {
    let state: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("state.json")).expect("state.json")).expect("state JSON");
    state["history"].as_array().expect("history").clone()
}

fn mean(h: &[serde_json::Value], key: &str) -> f64 {
    h.iter().map(|p| p[key].as_f64().expect("number")).sum::<f64>() / h.len() as f64
}

#[test]
fn the_model_overfits_two_recorded_frames() {
    let dir = scratch("train_overfit");
    let set = dir.join("set");
    // dense_grid's ego meets traffic after about 10 s: frames 106-115 have labelled actors.
    ok(harness(&["generate", "--scenario", "dense_grid", "--seeds", "11", "--frames", "116", "--out", set.to_str().expect("utf-8")]), "generate");
    let mut labelled: Vec<String> = (100..116)
        .map(|f| format!("dense_grid_s0011_{f:06}"))
        .filter(|id| fs::metadata(set.join("labels").join(format!("{id}.txt"))).map(|m| m.len() > 0).unwrap_or(false))
        .collect();
    assert!(labelled.len() >= 2, "frames 100-115 of dense_grid seed 11 have labelled actors");
    labelled.truncate(2);
    let only = dir.join("only.txt");
    fs::write(&only, labelled.join("\n")).expect("write ids");
    let model = dir.join("model");
    let run = |iterations: &str, extra: &[&str]| {
        let mut args = vec!["train", "--data", set.to_str().expect("utf-8"), "--preset", "cpu", "--batch-size", "1", "--out", model.to_str().expect("utf-8")];
        args.extend(["--iterations", iterations, "--only", only.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8")]);
        args.extend(["--schedule", "100000,200000", "--val-every", "0", "--checkpoint-every", "50"]);
        args.extend(extra);
        harness(&args)
    };
    ok(run("100", &[]), "train 100 iterations");
    // Refused without --resume, continued with it.
    let again = run("150", &[]);
    assert!(!again.status.success() && String::from_utf8_lossy(&again.stderr).contains("--resume"), "{}", String::from_utf8_lossy(&again.stderr));
    ok(run("150", &["--resume", "--base-lr", "2e-5"]), "train --resume to 150 at a lower rate");
    // A total below the checkpoint's iteration is refused, not trained "backwards" and saved again.
    let back = run("120", &["--resume"]);
    assert!(!back.status.success() && String::from_utf8_lossy(&back.stderr).contains("at iteration 150 already"), "{}", String::from_utf8_lossy(&back.stderr));
    let config: serde_json::Value = serde_json::from_slice(&fs::read(model.join("config.json")).expect("config.json")).expect("config JSON");
    assert_eq!(config["train"]["base_lr"].as_f64(), Some(2e-5), "the new rate is kept in the checkpoint: {config}");
    let state: serde_json::Value = serde_json::from_slice(&fs::read(model.join("state.json")).expect("state.json")).expect("state JSON");
    let commands: Vec<&str> = state["command"].as_str().expect("command").lines().collect();
    assert!(commands.len() == 2 && commands[1].contains("--base-lr 2e-5"), "both training commands recorded: {commands:?}");
    let h = history(&model);
    assert_eq!(h.len(), 150, "the resumed run kept the history");
    let (first, last) = (&h[..1], &h[h.len() - 10..]);
    let (t0, t1) = (mean(first, "total"), mean(last, "total"));
    assert!(t1 <= t0 / 10.0, "total loss {t0} -> {t1}: not down 10x");
    assert!(mean(last, "reg") <= mean(first, "reg") / 10.0, "box loss {} -> {}", mean(first, "reg"), mean(last, "reg"));
    // Its detections on those frames match the ground truth.
    let metrics: serde_json::Value = serde_json::from_slice(&fs::read(model.join("metrics.json")).expect("metrics.json")).expect("metrics JSON");
    let ap = metrics["report"]["detection"]["ap"]["0.5"].as_f64().expect("AP");
    assert!(ap >= 0.9, "AP at IoU 0.5 on the two training frames: {ap}\n{metrics}");
    // `harness validate` scores the checkpoint on the same frames to the same report.
    let val = dir.join("val");
    ok(harness(&["validate", "--checkpoint", model.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--out", val.to_str().expect("utf-8")]), "validate");
    let scored: serde_json::Value = serde_json::from_slice(&fs::read(val.join("metrics.json")).expect("validate's metrics.json")).expect("metrics JSON");
    assert_eq!(scored, metrics["report"], "validate and train's last validation disagree");
    for f in ["frames.jsonl", "validation.json", "pr_curve.png"] {
        assert!(val.join(f).is_file(), "validate wrote no {f}");
    }
    // --oracle-boxes: the second stage on the labels' boxes. They are the detections (AP 1, no error at 0 s
    // beyond f32 rounding), one per labelled actor, and the forecasts from them are the model's own: on these
    // overfit frames its detections sit on the labels, so each oracle box's 1 s forecast lies within one
    // standard deviation (its larger sigma) of the forecast of the detection nearest to it.
    let oracle = dir.join("val_oracle");
    ok(harness(&["validate", "--checkpoint", model.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--oracle-boxes", "--out", oracle.to_str().expect("utf-8")]), "validate --oracle-boxes");
    let o: serde_json::Value = serde_json::from_slice(&fs::read(oracle.join("metrics.json")).expect("metrics.json")).expect("metrics JSON");
    assert_eq!((o["detection"]["ap"]["0.5"].as_f64(), o["detection"]["ap"]["0.7"].as_f64()), (Some(1.0), Some(1.0)), "{o}");
    assert!(o["forecast"]["l2_cm"]["0s"].as_f64().expect("L2 0 s") < 1e-3, "{o}");
    let frames = |d: &std::path::Path| -> Vec<serde_json::Value> {
        fs::read_to_string(d.join("frames.jsonl")).expect("frames").lines().map(|l| serde_json::from_str(l).expect("frame")).collect()
    };
    let (oracle_frames, detected_frames) = (frames(&oracle), frames(&val));
    let labelled_actors: usize = labelled.iter().map(|id| fs::read_to_string(set.join("labels").join(format!("{id}.txt"))).expect("labels").lines().count()).sum();
    let f = |v: &serde_json::Value| v.as_f64().expect("f64");
    let mut oracle_detections = 0;
    for (of, df) in oracle_frames.iter().zip(&detected_frames) {
        for od in of["detections"].as_array().expect("detections") {
            oracle_detections += 1;
            assert_eq!(od["score"].as_f64(), Some(1.0));
            let near = df["detections"].as_array().expect("detections").iter()
                .min_by(|a, b| {
                    let d = |x: &serde_json::Value| (f(&x["box"]["x"]) - f(&od["box"]["x"])).hypot(f(&x["box"]["y"]) - f(&od["box"]["y"]));
                    d(a).total_cmp(&d(b))
                })
                .expect("a detection");
            let (a, b) = (&od["forecast"][9], &near["forecast"][9]);
            assert_eq!((f(&a["t"]), f(&b["t"])), (1.0, 1.0));
            let gap = (f(&a["mu_x"]) - f(&b["mu_x"])).hypot(f(&a["mu_y"]) - f(&b["mu_y"]));
            assert!(gap < f(&b["sigma_x"]).max(f(&b["sigma_y"])), "oracle and detected 1 s forecasts {gap} m apart: {a} {b}");
        }
    }
    assert_eq!(oracle_detections, labelled_actors, "one oracle detection per labelled actor");
    let provenance: serde_json::Value = serde_json::from_slice(&fs::read(oracle.join("validation.json")).expect("validation.json")).expect("JSON");
    assert_eq!(provenance["oracle_boxes"], serde_json::Value::Bool(true));
    // --baseline: const-velocity and oracle on the same ground-truth boxes, without a checkpoint, over 16
    // consecutive frames so that the truth 1 s later is in the file for the first six.
    let window = dir.join("window.txt");
    fs::write(&window, (100..116).map(|f| format!("dense_grid_s0011_{f:06}")).collect::<Vec<_>>().join("\n")).expect("write ids");
    let baseline = |name: &str| {
        let out = dir.join(format!("baseline_{name}"));
        ok(harness(&["validate", "--baseline", name, "--data", set.to_str().expect("utf-8"), "--val-ids", window.to_str().expect("utf-8"), "--out", out.to_str().expect("utf-8")]), name);
        out
    };
    let (cv, truth) = (baseline("const-velocity"), baseline("oracle"));
    let metrics_of = |d: &std::path::Path| -> serde_json::Value { serde_json::from_slice(&fs::read(d.join("metrics.json")).expect("metrics.json")).expect("JSON") };
    let t = metrics_of(&truth);
    assert_eq!(t["detection"]["ap"]["0.7"].as_f64(), Some(1.0), "{t}");
    assert!(t["forecast"]["l2_cm"]["1s"].as_f64().expect("L2 1 s") < 0.01, "the oracle's forecasts are not the truth: {t}");
    assert_eq!(t["collision_permille"]["0-3s"].as_f64(), Some(0.0), "the ground truth collides: {t}");
    let p: serde_json::Value = serde_json::from_slice(&fs::read(cv.join("validation.json")).expect("validation.json")).expect("JSON");
    assert!(p["baseline"] == "const-velocity" && p["oracle_boxes"] == true && p.get("checkpoint").is_none(), "{p}");
    // const-velocity: each 1 s forecast is its box moved along its heading by ten times the distance its actor
    // covered since the frame before, read from the frames' own world-frame ground truth.
    let cv_frames = frames(&cv);
    let (mut checked, mut moving) = (0, 0);
    for (before, now) in cv_frames.iter().zip(&cv_frames[1..]) {
        for d in now["detections"].as_array().expect("detections") {
            let (bx, by, h) = (f(&d["box"]["x"]), f(&d["box"]["y"]), f(&d["box"]["heading"]));
            let actor = now["actors"].as_array().expect("actors").iter().find(|a| (f(&a["box"]["x"]) - bx).hypot(f(&a["box"]["y"]) - by) < 1e-3).expect("the detection is an actor's box");
            let Some(prev) = before["actors"].as_array().expect("actors").iter().find(|a| a["id"] == actor["id"]) else { continue };
            let v = (f(&actor["box"]["x"]) - f(&prev["box"]["x"])).hypot(f(&actor["box"]["y"]) - f(&prev["box"]["y"])) / 0.1;
            let s = &d["forecast"][9];
            assert_eq!(f(&s["t"]), 1.0);
            let gap = (f(&s["mu_x"]) - (bx + h.cos() * v)).hypot(f(&s["mu_y"]) - (by + h.sin() * v));
            assert!(gap < 1e-3, "const-velocity 1 s forecast {gap} m off the box moved at {v} m/s: {s}");
            checked += 1;
            moving += usize::from(v > 1.0);
        }
    }
    assert!(checked >= 10 && moving >= 1, "{checked} forecasts checked, {moving} of moving actors");
    // The two share their frames and boxes: `harness compare` pairs them.
    let c = dir.join("compare_baselines");
    ok(harness(&["compare", "--run", &format!("cv={}", cv.display()), "--run", &format!("oracle={}", truth.display()), "--block-frames", "1", "--out", c.to_str().expect("utf-8")]), "compare the baselines");
    // A checkpoint and a baseline, or neither, or an unknown baseline: refused in words, nothing written.
    for (args, phrase) in [
        (vec!["--baseline", "oracle", "--checkpoint", model.to_str().expect("utf-8")], "cannot be used with"),
        (vec![], "--checkpoint"),
        (vec!["--baseline", "psychic"], "invalid value 'psychic'"),
    ] {
        let out_dir = dir.join("val_refused");
        let mut all = vec!["validate", "--data", set.to_str().expect("utf-8"), "--val-ids", window.to_str().expect("utf-8"), "--out", out_dir.to_str().expect("utf-8")];
        all.extend(args.iter().copied());
        let out = harness(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(phrase), "{args:?}: {err}");
        assert!(!out_dir.exists(), "{args:?} wrote {}", out_dir.display());
    }
    // The set has no val split: refused in words.
    let none = harness(&["validate", "--checkpoint", model.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--out", dir.join("val2").to_str().expect("utf-8")]);
    assert!(!none.status.success() && String::from_utf8_lossy(&none.stderr).contains("no frames to score"), "{}", String::from_utf8_lossy(&none.stderr));
    for f in ["config.json", "model.bpk", "optimizer.bpk", "state.json", "loss_curve.png", "grid.json"] {
        assert!(model.join(f).is_file(), "{f} missing");
    }
    // `harness add-rays`: the same model reading the sensor-ray channels with zero weights scores the same
    // report, and `train --resume` fine-tunes it from the iteration it had.
    let rays = dir.join("rays");
    ok(harness(&["add-rays", "--checkpoint", model.to_str().expect("utf-8"), "--out", rays.to_str().expect("utf-8")]), "add-rays");
    let rays_cfg: serde_json::Value = serde_json::from_slice(&fs::read(rays.join("config.json")).expect("config.json")).expect("config JSON");
    assert_eq!(rays_cfg["sensor_rays"], serde_json::Value::Bool(true), "{rays_cfg}");
    let val_rays = dir.join("val_rays");
    ok(harness(&["validate", "--checkpoint", rays.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--out", val_rays.to_str().expect("utf-8")]), "validate the widened model");
    let scored_rays: serde_json::Value = serde_json::from_slice(&fs::read(val_rays.join("metrics.json")).expect("metrics.json")).expect("metrics JSON");
    assert_eq!(scored_rays, scored, "zero ray weights changed the report");
    let twice = harness(&["add-rays", "--checkpoint", rays.to_str().expect("utf-8"), "--out", dir.join("rays2").to_str().expect("utf-8")]);
    assert!(!twice.status.success() && String::from_utf8_lossy(&twice.stderr).contains("already reads"), "{}", String::from_utf8_lossy(&twice.stderr));
    assert!(!dir.join("rays2").exists(), "a refused add-rays wrote its folder");
    // `harness add-free-space` on top: the free-space channel goes between the occupancy and the rays, again
    // with zero weights and the same report.
    let free = dir.join("free");
    ok(harness(&["add-free-space", "--checkpoint", rays.to_str().expect("utf-8"), "--out", free.to_str().expect("utf-8")]), "add-free-space");
    let free_cfg: serde_json::Value = serde_json::from_slice(&fs::read(free.join("config.json")).expect("config.json")).expect("config JSON");
    assert_eq!(free_cfg["free_space"]["slices"].as_u64(), Some(grid_nz(&model)), "{free_cfg}");
    let val_free = dir.join("val_free");
    ok(harness(&["validate", "--checkpoint", free.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--out", val_free.to_str().expect("utf-8")]), "validate the free-space model");
    let scored_free: serde_json::Value = serde_json::from_slice(&fs::read(val_free.join("metrics.json")).expect("metrics.json")).expect("metrics JSON");
    assert_eq!(scored_free, scored, "a zero free-space weight changed the report");
    // `harness weights`: the widened stem reads the old channels with the old weights and the new ones with zero.
    let stem = |c: &Path| -> Vec<serde_json::Value> {
        let out = ok(harness(&["weights", "--checkpoint", c.to_str().expect("utf-8"), "--json"]), "weights --json");
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("weights JSON");
        v["lidar_stem"]["groups"].as_array().expect("groups").clone()
    };
    let mean = |g: &serde_json::Value| g["mean_abs"].as_array().expect("mean_abs").iter().map(|w| w.as_f64().expect("number")).sum::<f64>();
    let (plain_stem, free_stem) = (stem(&model), stem(&free));
    assert_eq!(free_stem.len(), plain_stem.len() + 2, "{free_stem:?}");
    assert_eq!(&free_stem[..plain_stem.len()], &plain_stem[..], "the occupancy weights moved");
    assert!(plain_stem.iter().all(|g| mean(g) > 0.0), "{plain_stem:?}");
    assert!(free_stem[plain_stem.len()..].iter().all(|g| mean(g) == 0.0), "{free_stem:?}");
    assert_eq!((free_stem[plain_stem.len()]["name"].as_str(), free_stem[plain_stem.len() + 1]["name"].as_str()), (Some("free space"), Some("sensor rays")));
    let sweeps: Vec<Option<u64>> = free_stem.iter().map(|g| g["sweep"].as_u64()).collect();
    assert!(sweeps[..plain_stem.len()].iter().enumerate().all(|(t, s)| *s == Some(t as u64)) && sweeps[plain_stem.len()..].iter().all(Option::is_none), "{free_stem:?}");
    let table = String::from_utf8_lossy(&ok(harness(&["weights", "--checkpoint", free.to_str().expect("utf-8")]), "weights").stdout).to_string();
    assert!(table.contains("sweep 0 (0.0 s)") && table.contains("free space"), "{table}");
    let missing = harness(&["weights", "--checkpoint", dir.join("no_such_checkpoint").to_str().expect("utf-8")]);
    assert!(!missing.status.success() && String::from_utf8_lossy(&missing.stderr).contains("not a checkpoint folder"), "{}", String::from_utf8_lossy(&missing.stderr));
    let mut args = vec!["train", "--data", set.to_str().expect("utf-8"), "--preset", "cpu", "--batch-size", "1", "--out", free.to_str().expect("utf-8")];
    args.extend(["--iterations", "160", "--only", only.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--schedule", "100000,200000", "--val-every", "0", "--resume"]);
    ok(harness(&args), "train --resume the widened model");
    let state: serde_json::Value = serde_json::from_slice(&fs::read(free.join("state.json")).expect("state.json")).expect("state JSON");
    assert_eq!(state["iteration"].as_u64(), Some(160), "{state}");
    let commands = state["command"].as_str().expect("command");
    assert!(commands.lines().any(|l| l.starts_with("harness add-rays")) && commands.lines().any(|l| l.starts_with("harness add-free-space")), "widenings recorded: {state}");
    // The fine-tune moved the new channels' weights off zero.
    assert!(stem(&free)[plain_stem.len()..].iter().all(|g| mean(g) > 0.0), "the fine-tune left the new channels at zero");
    // `harness add-refiner`: a box refiner with a zero last layer scores the same report; `train --resume`
    // then trains it alone, and the detector's scores (what it finds) stay. The overfitted model's scores are
    // low, so every detection at IoU 0.3 learns.
    let refined = dir.join("refined");
    ok(harness(&["add-refiner", "--checkpoint", model.to_str().expect("utf-8"), "--out", refined.to_str().expect("utf-8"), "--min-score", "0.05", "--match-iou", "0.3"]), "add-refiner");
    let refined_cfg: serde_json::Value = serde_json::from_slice(&fs::read(refined.join("config.json")).expect("config.json")).expect("config JSON");
    assert!(refined_cfg["refine"]["match_iou"].as_f64() == Some(0.3) && refined_cfg["train"]["refine_only"] == true, "{refined_cfg}");
    let val_refined = dir.join("val_refined");
    ok(harness(&["validate", "--checkpoint", refined.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--out", val_refined.to_str().expect("utf-8")]), "validate the new refiner");
    let scored_refined: serde_json::Value = serde_json::from_slice(&fs::read(val_refined.join("metrics.json")).expect("metrics.json")).expect("metrics JSON");
    assert_eq!(scored_refined, scored, "an untrained refiner changed the report");
    let twice = harness(&["add-refiner", "--checkpoint", refined.to_str().expect("utf-8"), "--out", dir.join("refined2").to_str().expect("utf-8")]);
    assert!(!twice.status.success() && String::from_utf8_lossy(&twice.stderr).contains("already has a box refiner"), "{}", String::from_utf8_lossy(&twice.stderr));
    assert!(!dir.join("refined2").exists(), "a refused add-refiner wrote its folder");
    let from = serde_json::from_slice::<serde_json::Value>(&fs::read(refined.join("state.json")).expect("state.json")).expect("state JSON")["iteration"].as_u64().expect("iteration");
    let to = (from + 20).to_string();
    let mut args = vec!["train", "--data", set.to_str().expect("utf-8"), "--preset", "cpu", "--batch-size", "1", "--out", refined.to_str().expect("utf-8")];
    args.extend(["--iterations", &to, "--only", only.to_str().expect("utf-8"), "--val-every", "0", "--val-frames", "0", "--base-lr", "5e-4", "--resume"]);
    ok(harness(&args), "train the refiner");
    let state: serde_json::Value = serde_json::from_slice(&fs::read(refined.join("state.json")).expect("state.json")).expect("state JSON");
    let history = state["history"].as_array().expect("history");
    let trained: Vec<&serde_json::Value> = history.iter().filter(|p| p["iteration"].as_u64().is_some_and(|i| i > from)).collect();
    assert_eq!(trained.len(), 20, "{state}");
    assert!(trained.iter().all(|p| p["cls"].as_f64() == Some(0.0) && p["nll"].as_f64() == Some(0.0)), "the refiner trains alone");
    assert!(trained.iter().any(|p| p["refine"].as_f64().is_some_and(|v| v > 0.0)), "no refinement loss logged");
    let val_trained = dir.join("val_refined_trained");
    ok(harness(&["validate", "--checkpoint", refined.to_str().expect("utf-8"), "--data", set.to_str().expect("utf-8"), "--val-ids", only.to_str().expect("utf-8"), "--out", val_trained.to_str().expect("utf-8")]), "validate the trained refiner");
    let score_list = |d: &std::path::Path| -> Vec<Vec<f64>> { frames(d).iter().map(|fr| fr["detections"].as_array().expect("detections").iter().map(|d| f(&d["score"])).collect()).collect() };
    let box_list = |d: &std::path::Path| -> Vec<f64> { frames(d).iter().flat_map(|fr| fr["detections"].as_array().expect("detections").iter().map(|d| f(&d["box"]["x"])).collect::<Vec<_>>()).collect() };
    assert_eq!(score_list(&val_trained), score_list(&val_refined), "refining changed what is detected");
    assert_ne!(box_list(&val_trained), box_list(&val_refined), "the trained refiner moved no box");
    // A truncated checkpoint is refused in words by the loop.
    let weights = model.join("model.bpk");
    let bytes = fs::read(&weights).expect("weights");
    fs::write(&weights, &bytes[..bytes.len() / 3]).expect("truncate");
    let out = harness(&["scenario", "4way_stop", "--frames", "5", "--checkpoint", model.to_str().expect("utf-8"), "--results", dir.join("results").to_str().expect("utf-8")]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("cut short") && !err.contains("panicked"), "{err}");
    assert!(!dir.join("results").join("4way_stop").exists() || fs::read_dir(dir.join("results").join("4way_stop")).map(|d| d.count()).unwrap_or(0) == 0, "nothing written");
}

/// Height slices of the grid a checkpoint was trained on (its grid.json).
fn grid_nz(checkpoint: &std::path::Path) -> u64 {
    let g: serde_json::Value = serde_json::from_slice(&fs::read(checkpoint.join("grid.json")).expect("grid.json")).expect("grid JSON");
    let (lo, hi, dz) = (g["z_min_m"].as_f64().expect("z_min_m"), g["z_max_m"].as_f64().expect("z_max_m"), g["voxel_z_m"].as_f64().expect("voxel_z_m"));
    ((hi - lo) / dz).round() as u64
}
