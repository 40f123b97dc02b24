//! `deploy/seeds/`, the seed array of the Table III second stages that Slurm and Kubernetes run: the task index
//! maps to every (variant, seed) once, seed-major; bad indices are refused in words; a task trains, snapshots,
//! averages and validates (the tiny preset on a real SUMO set; on its detections and on the true boxes), a second run of a finished task changes nothing,
//! the seed reaches the model, and `compare.sh` groups the seeds every variant finished, the others named.

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};
use std::io::{BufRead, BufReader};
use std::process::{Command, Output, Stdio};

use crate::util::{harness, ok, repo, scratch};

fn script(name: &str) -> PathBuf {
    repo().join("deploy").join("seeds").join(name)
}

fn bash(script_name: &str, args: &[&str], env: &[(&str, String)]) -> Output {
    let mut cmd = Command::new("bash");
    cmd.arg(script(script_name)).args(args).current_dir(repo());
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd.output().expect("start bash")
}

#[test]
fn task_indices_cover_every_variant_and_seed_once() {
    let env = [("VARIANTS", "a b c".to_string()), ("SEEDS", "4".to_string()), ("FIRST_SEED", "5".to_string())];
    let mut seen = BTreeSet::new();
    for k in 0..12 {
        let out = ok(bash("run_task.sh", &["--print", &k.to_string()], &env), "run_task.sh --print");
        let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
        let (v, s) = line.split_once(' ').expect("VARIANT SEED");
        let s: u32 = s.parse().expect("a seed");
        assert_eq!(s, 5 + k / 3, "task {k}: seed-major order");
        seen.insert((v.to_string(), s));
    }
    let want: BTreeSet<_> = ["a", "b", "c"].iter().flat_map(|v| (5..9).map(move |s| (v.to_string(), s))).collect();
    assert_eq!(seen, want);
    for (args, phrase) in [
        (vec!["--print", "12"], "there are 12 tasks (3 variants x 4 seeds), 0 to 11"),
        (vec!["--print", "-1"], "not a non-negative integer"),
        (vec!["x"], "not a non-negative integer"),
        (vec![], "usage"),
    ] {
        let out = bash("run_task.sh", &args, &env);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(phrase), "{args:?}: {err}");
    }
    let out = bash("run_task.sh", &["--print", "0"], &[("SEEDS", "0".to_string())]);
    assert!(out.status.code() == Some(2) && String::from_utf8_lossy(&out.stderr).contains("SEEDS='0'"), "{out:?}");
}

/// A real SUMO set of dense_grid seed 11 (116 frames) and a file naming two of its labelled frames.
fn small_set(dir: &Path) -> (PathBuf, PathBuf) {
    let set = dir.join("set");
    // dense_grid's ego meets traffic after about 10 s: frames 106-115 have labelled actors.
    ok(harness(&["generate", "--scenario", "dense_grid", "--seeds", "11", "--frames", "116", "--out", set.to_str().expect("utf-8")]), "generate");
    let labelled: Vec<String> = (100..116)
        .map(|f| format!("dense_grid_s0011_{f:06}"))
        .filter(|id| fs::metadata(set.join("labels").join(format!("{id}.txt"))).map(|m| m.len() > 0).unwrap_or(false))
        .take(2)
        .collect();
    assert_eq!(labelled.len(), 2, "frames 100-115 of dense_grid seed 11 have labelled actors");
    let only = dir.join("only.txt");
    fs::write(&only, labelled.join("\n")).expect("write ids");
    (set, only)
}

/// run_task.sh's settings for the tiny preset on `small_set`, with results under `work`.
fn tiny_env(set: &Path, only: &Path, work: &Path, iterations: u32, snap_from: u32, snap_every: u32) -> Vec<(&'static str, String)> {
    let (set_s, only_s) = (set.display().to_string(), only.display().to_string());
    vec![
        ("HARNESS", env!("CARGO_BIN_EXE_harness").to_string()),
        ("WORK", work.display().to_string()),
        ("VARIANTS", "mlp spagnn".to_string()),
        ("SEEDS", "2".to_string()),
        ("PRESET", "tiny".to_string()),
        ("ITERATIONS", iterations.to_string()),
        ("SNAP_FROM", snap_from.to_string()),
        ("SNAP_EVERY", snap_every.to_string()),
        // Phase 1 alone; `a_task_continues_its_mean_with_a_fresh_adam` sets a phase 2.
        ("CONTINUE_TO", "0".to_string()),
        ("SCHEDULE", "2,4".to_string()),
        ("BACKBONE", String::new()),
        ("TRAIN_DATA", format!("--data {set_s} --only {only_s}")),
        ("TRAIN_ARGS", "--batch-size 1".to_string()),
        ("VAL_DATA", set_s),
        ("VAL_ARGS", format!("--val-ids {only_s}")),
    ]
}

/// Task 1 run with `env` and the settings `set` in place of theirs: refused before any work (exit 2), in words
/// that contain `phrase`.
fn assert_refused(env: &[(&'static str, String)], set: &[(&'static str, &str)], phrase: &str) {
    let mut bad = env.to_vec();
    bad.retain(|(name, _)| !set.iter().any(|(k, _)| k == name));
    bad.extend(set.iter().map(|(k, v)| (*k, v.to_string())));
    let out = bash("run_task.sh", &["1"], &bad);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(2) && err.contains(phrase), "{set:?}: {err}");
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))).expect("JSON")
}

#[test]
fn a_task_trains_averages_and_validates_and_compare_groups_the_seeds() {
    let dir = scratch("seeds_array");
    let (set, only) = small_set(&dir);
    let work = dir.join("work");
    let env = tiny_env(&set, &only, &work, 6, 4, 1);
    for k in 0..4 {
        ok(bash("run_task.sh", &[&k.to_string()], &env), &format!("task {k}"));
    }
    for (s, v) in [(0, "mlp"), (0, "spagnn"), (1, "mlp"), (1, "spagnn")] {
        let val = work.join(format!("val/s{s}/{v}"));
        for f in ["frames.jsonl", "metrics.json"] {
            assert!(val.join(f).is_file(), "{}: no {f}", val.display());
        }
        let state = read_json(&work.join(format!("models/s{s}/{v}/state.json")));
        assert_eq!(state["iteration"].as_u64(), Some(6), "{state}");
        let commands = state["command"].as_str().expect("command");
        let average = commands.lines().find(|l| l.starts_with("harness average")).expect("the mean's command");
        assert_eq!(average.matches("--checkpoint").count(), 3, "snapshots 4, 5, 6: {average}");
        assert!(commands.contains(&format!("--seed {s}")) && commands.contains(&format!("--variant {v}")), "{commands}");
        assert!(!work.join(format!("snapshots/s{s}/{v}")).exists(), "snapshots kept after the validation");
        assert!(!work.join(format!("val/s{s}/{v}.tmp")).exists() && !work.join(format!("models/s{s}/{v}.tmp")).exists());
        // The same mean validated on the ground-truth boxes beside it: every label forecast once, at score 1.
        let oracle = work.join(format!("val_oracle/s{s}/{v}"));
        assert!(!work.join(format!("val_oracle/s{s}/{v}.tmp")).exists());
        let (detected, truth) = (read_json(&val.join("validation.json")), read_json(&oracle.join("validation.json")));
        assert_eq!((detected["oracle_boxes"].as_bool(), truth["oracle_boxes"].as_bool()), (Some(false), Some(true)), "{detected} {truth}");
        assert_eq!(detected["model_sha256"], truth["model_sha256"], "the two validations are of other models");
        let ap = read_json(&oracle.join("metrics.json"))["detection"]["ap"]["0.7"].as_f64();
        assert_eq!(ap, Some(1.0), "AP 0.7 on the true boxes of {v}, seed {s}");
    }
    let sha = |s: u32| read_json(&work.join(format!("models/s{s}/mlp/state.json")))["model_sha256"].clone();
    assert_ne!(sha(0), sha(1), "seeds 0 and 1 trained the same weights");
    // A finished task run again trains nothing and leaves its files as they were.
    let before = fs::read(work.join("val/s1/spagnn/frames.jsonl")).expect("frames");
    let again = ok(bash("run_task.sh", &["3"], &env), "task 3 again");
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!err.contains("train:") && !err.contains("average:") && !err.contains("validate"), "{err}");
    assert_eq!(fs::read(work.join("val/s1/spagnn/frames.jsonl")).expect("frames"), before);
    // Its oracle validation lost alone (a task of the array before it had them, say): only that is redone, from
    // the kept mean, to the same bytes; with ORACLE_BOXES=0 a task neither needs nor makes it.
    let oracle_before = fs::read(work.join("val_oracle/s1/spagnn/frames.jsonl")).expect("frames");
    fs::remove_dir_all(work.join("val_oracle/s1/spagnn")).expect("rm");
    let mut no_oracle = env.to_vec();
    no_oracle.push(("ORACLE_BOXES", "0".to_string()));
    let out = ok(bash("run_task.sh", &["3"], &no_oracle), "task 3 without oracle boxes");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("validate") && !work.join("val_oracle/s1/spagnn").exists(), "{err}");
    let out = ok(bash("run_task.sh", &["3"], &env), "task 3 with its oracle validation lost");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("train:") && !err.contains("average:") && err.matches(" val frames of ").count() == 1, "{err}");
    assert!(err.contains("--oracle-boxes: the second stage"), "{err}");
    assert_eq!(fs::read(work.join("val_oracle/s1/spagnn/frames.jsonl")).expect("frames"), oracle_before);
    assert_eq!(fs::read(work.join("val/s1/spagnn/frames.jsonl")).expect("frames"), before);
    let mut bad = env.to_vec();
    bad.push(("ORACLE_BOXES", "yes".to_string()));
    let out = bash("run_task.sh", &["3"], &bad);
    assert!(out.status.code() == Some(2) && String::from_utf8_lossy(&out.stderr).contains("ORACLE_BOXES='yes' is not 0 or 1"), "{out:?}");
    // Its mean and validation lost, with the snapshots gone and the run past them: refused in words, not retrained
    // from a later state. Redone from nothing: the same weights and frames, byte for byte.
    let mlp0 = fs::read(work.join("val/s0/mlp/frames.jsonl")).expect("frames");
    let sha0 = sha(0);
    for d in ["val/s0/mlp", "models/s0/mlp"] {
        fs::remove_dir_all(work.join(d)).expect("rm");
    }
    let out = bash("run_task.sh", &["0"], &env);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.code() == Some(2) && err.contains("is at iteration 6, past the missing snapshot 4"), "{err}");
    fs::remove_dir_all(work.join("runs/s0/mlp")).expect("rm");
    let mut keep = env.to_vec();
    keep.push(("KEEP_SNAPSHOTS", "1".to_string()));
    ok(bash("run_task.sh", &["0"], &keep), "task 0 redone");
    assert_eq!(sha(0), sha0, "the redone task's mean has other weights");
    assert_eq!(fs::read(work.join("val/s0/mlp/frames.jsonl")).expect("frames"), mlp0, "the redone task's frames differ");
    for it in [4, 5, 6] {
        let state = read_json(&work.join(format!("snapshots/s0/mlp/{it}/state.json")));
        assert_eq!(state["iteration"].as_u64(), Some(it), "snapshot {it} holds another iteration: {state}");
    }
    // The last snapshot lost with the run at its iteration (a task stopped between the training and the copy):
    // copied from the run, not trained again, and the same mean.
    for d in ["val/s0/mlp", "models/s0/mlp", "snapshots/s0/mlp/6"] {
        fs::remove_dir_all(work.join(d)).expect("rm");
    }
    let out = ok(bash("run_task.sh", &["0"], &keep), "task 0 with its last snapshot lost");
    assert!(!String::from_utf8_lossy(&out.stderr).contains("train:"), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(sha(0), sha0, "the mean after the lost snapshot has other weights");
    // Settings that cannot give a mean are refused before any work.
    for (k, v, phrase) in [("SNAP_FROM", "6", "must be below ITERATIONS"), ("SNAP_EVERY", "4", "not a multiple"), ("ITERATIONS", "x", "not a positive integer")] {
        assert_refused(&env, &[(k, v)], phrase);
    }

    // Both seeds of both variants, the seeds paired.
    let out = dir.join("compare");
    let c = ok(bash("compare.sh", &[out.to_str().expect("utf-8"), "--block-frames", "1"], &env), "compare.sh");
    assert!(String::from_utf8_lossy(&c.stderr).contains("2 seeds: s0 s1"), "{}", String::from_utf8_lossy(&c.stderr));
    let report = read_json(&out.join("compare.json"));
    let runs = report["runs"].as_array().expect("runs");
    let labels: Vec<_> = runs.iter().map(|r| r["label"].as_str().expect("label")).collect();
    assert_eq!(labels, ["MLP", "SpAGNN"]);
    for r in runs {
        let members: Vec<_> = r["members"].as_array().expect("members").iter().map(|m| m["frames_jsonl"].as_str().expect("path").to_string()).collect();
        let v = if r["label"] == "MLP" { "mlp" } else { "spagnn" };
        assert!(members.len() == 2 && members[0].ends_with(&format!("s0/{v}/frames.jsonl")) && members[1].ends_with(&format!("s1/{v}/frames.jsonl")), "{members:?}");
    }
    assert_eq!(report["comparisons"][0]["runs_drawn"], "paired", "{}", report["comparisons"][0]);
    // BOXES=oracle groups the validations on the ground-truth boxes instead; another value is refused.
    let mut oracle_env = env.to_vec();
    oracle_env.push(("BOXES", "oracle".to_string()));
    let out = dir.join("compare_oracle");
    ok(bash("compare.sh", &[out.to_str().expect("utf-8"), "--block-frames", "1"], &oracle_env), "compare.sh, BOXES=oracle");
    let report = read_json(&out.join("compare.json"));
    let runs = report["runs"].as_array().expect("runs");
    let labels: Vec<_> = runs.iter().map(|r| r["label"].as_str().expect("label")).collect();
    assert_eq!(labels, ["MLP", "SpAGNN", "const-velocity"], "the baseline on the same boxes joins them");
    for r in &runs[..2] {
        let members = r["members"].as_array().expect("members");
        assert!(members.len() == 2 && members.iter().all(|m| m["frames_jsonl"].as_str().is_some_and(|p| p.contains("/val_oracle/s"))), "{members:?}");
    }
    let cv = read_json(&work.join("val_oracle/const_velocity/validation.json"));
    assert_eq!(cv["baseline"], "const-velocity", "{cv}");
    oracle_env.pop();
    oracle_env.push(("BOXES", "true".to_string()));
    let out = bash("compare.sh", &[dir.join("compare_bad").to_str().expect("utf-8")], &oracle_env);
    assert!(out.status.code() == Some(2) && String::from_utf8_lossy(&out.stderr).contains("BOXES='true' is neither detected nor oracle"), "{out:?}");
    // A seed one variant has not finished is left out, and said.
    fs::remove_dir_all(work.join("val/s1/spagnn")).expect("rm");
    let c = ok(bash("compare.sh", &[dir.join("compare1").to_str().expect("utf-8"), "--block-frames", "1"], &env), "compare.sh with a seed missing");
    let err = String::from_utf8_lossy(&c.stderr);
    assert!(err.contains("left out, not finished by every variant: s1") && err.contains("1 seeds: s0"), "{err}");
    let report = read_json(&dir.join("compare1").join("compare.json"));
    assert!(report["runs"].as_array().expect("runs").iter().all(|r| r["members"].as_array().map(Vec::len) == Some(1)), "{}", report["runs"]);
}

/// The shipped path (phase 2): the phase-1 mean resumed with a fresh Adam state to CONTINUE_TO, and the mean of
/// the snapshots from CONTINUE_SNAP_FROM is the task's model. Its run is the one-call `train --resume` of a copy of
/// the phase-1 mean, bit for bit, and phase 1's own run is not continued. Settings that cannot give a phase-2 mean
/// are refused before any work.
#[test]
fn a_task_continues_its_mean_with_a_fresh_adam() {
    let dir = scratch("seeds_phase2");
    let (set, only) = small_set(&dir);
    let work = dir.join("work");
    let mut env = tiny_env(&set, &only, &work, 4, 2, 1);
    env.retain(|(k, _)| *k != "CONTINUE_TO");
    env.push(("CONTINUE_TO", "8".to_string()));
    env.push(("CONTINUE_SNAP_FROM", "6".to_string()));
    env.push(("ORACLE_BOXES", "0".to_string()));
    let out = ok(bash("run_task.sh", &["0"], &env), "task 0, two phases");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.matches("with a fresh Adam state").count(), 1, "{err}");
    assert!(work.join("val/s0/mlp/frames.jsonl").is_file());
    let restart = read_json(&work.join("restart/s0/mlp/state.json"));
    assert_eq!(restart["iteration"].as_u64(), Some(4), "{restart}");
    assert_eq!(read_json(&work.join("runs/s0/mlp/state.json"))["iteration"].as_u64(), Some(4), "phase 1's run went on");
    let model = read_json(&work.join("models/s0/mlp/state.json"));
    assert_eq!(model["iteration"].as_u64(), Some(8), "{model}");
    let commands = model["command"].as_str().expect("command");
    let averages: Vec<_> = commands.lines().filter(|l| l.starts_with("harness average")).collect();
    assert_eq!(averages.len(), 2, "{commands}");
    assert!(averages[0].matches("--checkpoint").count() == 3 && averages[0].contains("/snapshots/s0/mlp/2"), "{}", averages[0]);
    assert!(averages[1].matches("--checkpoint").count() == 3 && averages[1].contains("/snapshots2/s0/mlp/6"), "{}", averages[1]);
    assert!(!work.join("snapshots/s0/mlp").exists() && !work.join("snapshots2/s0/mlp").exists(), "snapshots kept");
    // The same continuation by hand, in one call from a copy of the phase-1 mean.
    let by_hand = dir.join("by_hand");
    fs::create_dir_all(&by_hand).expect("mkdir");
    for f in ["model.bpk", "config.json", "state.json", "grid.json"] {
        fs::copy(work.join("restart/s0/mlp").join(f), by_hand.join(f)).expect("copy");
    }
    let (set_s, only_s) = (set.to_str().expect("utf-8"), only.to_str().expect("utf-8"));
    ok(harness(&["train", "--data", set_s, "--only", only_s, "--batch-size", "1", "--preset", "tiny", "--variant", "mlp",
        "--out", by_hand.to_str().expect("utf-8"), "--iterations", "8", "--schedule", "2,4", "--val-every", "0", "--val-frames", "0",
        "--checkpoint-every", "1", "--resume"]), "train by hand");
    let sha = |d: &Path| read_json(&d.join("state.json"))["model_sha256"].clone();
    assert_eq!(sha(&work.join("runs2/s0/mlp")), sha(&by_hand), "phase 2 is not the fresh-Adam resume of the phase-1 mean");
    assert_ne!(sha(&work.join("models/s0/mlp")), sha(&work.join("restart/s0/mlp")));
    // Run again: nothing to do.
    let again = ok(bash("run_task.sh", &["0"], &env), "task 0 again");
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!err.contains("train:") && !err.contains("average:") && !err.contains("validate"), "{err}");
    for (k, v, phrase) in [
        ("CONTINUE_SNAP_FROM", "4", "must lie between ITERATIONS=4 and CONTINUE_TO=8"),
        ("CONTINUE_SNAP_FROM", "8", "must lie between"),
        ("CONTINUE_TO", "-1", "not a non-negative integer"),
    ] {
        assert_refused(&env, &[(k, v)], phrase);
    }
    assert_refused(&env, &[("SNAP_EVERY", "2"), ("SNAP_FROM", "2"), ("CONTINUE_SNAP_FROM", "5")], "CONTINUE_TO - CONTINUE_SNAP_FROM (3) is not a multiple of SNAP_EVERY=2");
}

/// SIGTERM (a scheduler's preemption) in the middle of training: passed on to `harness train`, which saves where it
/// is; the task stops in words (exit 2), and run again it resumes and ends with the weights of a run never stopped.
#[test]
fn a_task_stopped_by_sigterm_resumes_to_the_same_weights() {
    let dir = scratch("seeds_sigterm");
    let (set, only) = small_set(&dir);
    let (work, reference) = (dir.join("work"), dir.join("reference"));
    let env = tiny_env(&set, &only, &work, 200, 100, 100);
    let mut cmd = Command::new("bash");
    cmd.arg(script("run_task.sh")).arg("0").current_dir(repo()).stdout(Stdio::null()).stderr(Stdio::piped());
    for (k, v) in &env {
        cmd.env(k, v);
    }
    let mut child = cmd.spawn().expect("start run_task.sh");
    let stderr = BufReader::new(child.stderr.take().expect("stderr"));
    let mut log = String::new();
    let mut sent = false;
    for line in stderr.lines() {
        let line = line.expect("stderr line");
        if !sent && line.contains("iteration 50/100") {
            ok(Command::new("kill").args(["-TERM", &child.id().to_string()]).output().expect("kill"), "kill -TERM");
            sent = true;
        }
        log.push_str(&line);
        log.push('\n');
    }
    let status = child.wait().expect("wait");
    assert!(sent, "training never logged iteration 50: {log}");
    assert_eq!(status.code(), Some(2), "{log}");
    assert!(log.contains("stopped by SIGTERM"), "{log}");
    let state = read_json(&work.join("runs/s0/mlp/state.json"));
    let at = state["iteration"].as_u64().expect("iteration");
    assert!((50..200).contains(&at), "saved at iteration {at}: {log}");
    assert!(!work.join("val/s0/mlp").exists());
    ok(bash("run_task.sh", &["0"], &env), "task 0 resumed");
    let reference_env = tiny_env(&set, &only, &reference, 200, 100, 100);
    ok(bash("run_task.sh", &["0"], &reference_env), "task 0 never stopped");
    let sha = |w: &Path| read_json(&w.join("models/s0/mlp/state.json"))["model_sha256"].clone();
    assert_eq!(sha(&work), sha(&reference), "the resumed task's mean differs from the uninterrupted one's");
}
