//! Same scenario and seed: byte-identical traces; another seed: a different one.

use crate::util::{files_under, harness_cmd, ok, record, scratch};

fn assert_deterministic(scenario: &str, frames: u64) {
    let dir = scratch(&format!("determinism_{scenario}"));
    let a = std::fs::read(record(scenario, 3, Some(frames), &dir, "a.jsonl")).expect("trace a");
    let b = std::fs::read(record(scenario, 3, Some(frames), &dir, "b.jsonl")).expect("trace b");
    let c = std::fs::read(record(scenario, 4, Some(frames), &dir, "c.jsonl")).expect("trace c");
    assert!(a == b, "{scenario}: seed 3 twice gave different traces");
    assert!(a != c, "{scenario}: seeds 3 and 4 gave the same trace");
    let ma = std::fs::read(dir.join("a.map.json")).expect("map a");
    let mb = std::fs::read(dir.join("b.map.json")).expect("map b");
    assert!(ma == mb, "{scenario}: maps differ between identical runs");
}

#[test]
fn sumo_same_seed_same_bytes() {
    assert_deterministic("dense_grid", 300);
}

#[test]
fn highway_env_same_seed_same_bytes() {
    assert_deterministic("hwenv_highway", 60);
}

/// The same sweep with `--jobs 1`, with `--jobs 2`, and again with `--jobs 2`, under 1, 3 and the default
/// number of model threads: byte-identical runs, summaries and tables (only `resources.json`, the memory and
/// wall time, differs).
#[test]
fn a_sweep_is_byte_identical_across_jobs_threads_and_repeats() {
    let dir = scratch("determinism_sweep");
    let suite = dir.join("suite.toml");
    std::fs::write(&suite, "name = \"det\"\nscenarios = [\"car_following\", \"4way_stop\"]\nseeds = [2]\npredictors = [\"const-velocity\", \"oracle\", \"spagnn\"]\nframes = 40\n").expect("write suite");
    let mut trees = Vec::new();
    for (name, jobs, threads) in [("a", "1", Some("1")), ("b", "2", Some("3")), ("c", "2", None)] {
        let results = dir.join(name);
        let mut cmd = harness_cmd(&["sweep", "--suite", suite.to_str().expect("utf-8"), "--jobs", jobs, "--results", results.to_str().expect("utf-8")]);
        match threads {
            Some(t) => cmd.env("RAYON_NUM_THREADS", t),
            None => cmd.env_remove("RAYON_NUM_THREADS"),
        };
        let out = ok(cmd.output().expect("start harness"), &format!("sweep {name}"));
        assert!(String::from_utf8_lossy(&out.stdout).contains("6 runs, 6 ok, 0 failed"), "{}", String::from_utf8_lossy(&out.stdout));
        let mut t = files_under(&results.join("det"));
        assert!(t.remove(std::path::Path::new("resources.json")).is_some(), "{name}: resources.json written");
        trees.push(t);
    }
    let files: Vec<&std::path::PathBuf> = trees[0].keys().collect();
    assert!(files.iter().filter(|f| f.ends_with("frames.jsonl")).count() == 6 && trees[0].contains_key(std::path::Path::new("summary.json")), "{files:?}");
    for (name, t) in ["b (--jobs 2, 3 threads)", "c (--jobs 2 again)"].iter().zip(&trees[1..]) {
        assert_eq!(t.keys().collect::<Vec<_>>(), files, "{name}: other files");
        for (f, bytes) in &trees[0] {
            assert!(&t[f] == bytes, "{name}: {} differs from the --jobs 1 run", f.display());
        }
    }
}
