//! `harness generate`: a set of two scenarios that numpy reads as DESIGN.md says, resumable, deterministic;
//! bad input refused before anything is written.

use std::fs;
use std::process::Command;

use crate::util::{harness, ok, scratch};

fn generate(dir: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let out = dir.to_str().expect("utf-8");
    let mut args = vec!["generate", "--scenario", "unprotected_left,hwenv_highway", "--seeds", "1,7", "--frames", "12", "--out", out];
    args.extend(extra);
    harness(&args)
}

#[test]
fn a_two_scenario_set_loads_with_numpy_and_resumes() {
    let dir = scratch("generate_set");
    let set = dir.join("set");
    let first = ok(generate(&set, &["--lidar", "hdl32"]), "generate");
    assert!(String::from_utf8_lossy(&first.stderr).contains("4 of 4 sequences to do"), "{}", String::from_utf8_lossy(&first.stderr));
    // Seeds in a scenario's evaluation seeds (1) go to val, the others (7) to train.
    let train = fs::read_to_string(set.join("ImageSets/train.txt")).expect("train.txt");
    let val = fs::read_to_string(set.join("ImageSets/val.txt")).expect("val.txt");
    assert_eq!(train.lines().count(), 24, "{train}");
    assert_eq!(val.lines().count(), 24, "{val}");
    assert!(train.lines().all(|l| l.contains("_s0007_")) && val.lines().all(|l| l.contains("_s0001_")));
    // numpy, from the project's venv, reads every file as the layout says.
    let setup = ok(harness(&["setup"]), "setup");
    let paths: serde_json::Value = serde_json::from_slice(&setup.stdout).expect("setup JSON");
    let check = r#"
import json, sys, numpy as np, pathlib
root = pathlib.Path(sys.argv[1])
m = json.loads((root / "manifest.json").read_text())
ids = (root / "ImageSets/train.txt").read_text().split() + (root / "ImageSets/val.txt").read_text().split()
labels = 0
for i in ids:
    p = np.load(root / "points" / f"{i}.npy")
    assert p.dtype == np.float32 and p.ndim == 2 and p.shape[1] == 4 and p.shape[0] > 1000, (i, p.dtype, p.shape)
    assert np.isfinite(p).all() and (p[:, 3] >= 0).all() and (p[:, 3] <= 1).all(), i
    mp = np.load(root / "maps" / f"{i}.npy")
    assert mp.dtype == np.uint8 and mp.shape[0] == len(m["map_channels"]) and set(np.unique(mp)) <= {0, 1}, (i, mp.shape)
    for line in (root / "labels" / f"{i}.txt").read_text().splitlines():
        f = line.split()
        assert len(f) == 8 and f[7] in ("Vehicle", "Cyclist", "Pedestrian"), line
        x, y, z, dx, dy, dz, h = map(float, f[:7])
        assert dx > 0 and dy > 0 and dz > 0, line
        labels += 1
    t = json.loads((root / "tracks" / f"{i}.json").read_text())
    assert len(t["actors"]) >= 0
for s in m["sequences"]:
    poses = np.loadtxt(root / "poses" / f"{s['name']}.txt").reshape(-1, 12)
    assert poses.shape[0] == s["frames"], s
print(len(ids), labels)
"#;
    let out = Command::new(paths["python"].as_str().expect("python")).args(["-c", check]).arg(&set).output().expect("run python");
    assert!(out.status.success(), "numpy check failed: {}", String::from_utf8_lossy(&out.stderr));
    let counts = String::from_utf8_lossy(&out.stdout);
    let labels: u64 = counts.split_whitespace().nth(1).and_then(|v| v.parse().ok()).expect("label count");
    assert!(labels >= 10, "only {labels} labelled boxes in 48 frames: {counts}");
    // Rerun: everything is done, nothing regenerated.
    let again = ok(generate(&set, &["--lidar", "hdl32"]), "generate again");
    assert!(String::from_utf8_lossy(&again.stderr).contains("0 of 4 sequences to do"), "{}", String::from_utf8_lossy(&again.stderr));
    // An interrupted sequence (marker gone) is generated again, bit for bit the same.
    let sample = set.join("points/unprotected_left_s0007_000005.npy");
    let before = fs::read(&sample).expect("sample");
    fs::remove_file(set.join("done/unprotected_left_s0007.json")).expect("remove marker");
    fs::remove_file(&sample).expect("remove sample");
    let third = ok(generate(&set, &["--lidar", "hdl32"]), "generate resume");
    assert!(String::from_utf8_lossy(&third.stderr).contains("1 of 4 sequences to do"), "{}", String::from_utf8_lossy(&third.stderr));
    assert_eq!(fs::read(&sample).expect("regenerated"), before, "regenerated sample differs");
    // Other settings into the same set are refused, not mixed with what is there.
    let mixed = generate(&set, &["--lidar", "hdl64"]);
    let stderr = String::from_utf8_lossy(&mixed.stderr);
    assert_eq!(mixed.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("was made with LiDAR hdl32"), "{stderr}");
}

#[test]
fn half_precision_points_are_the_float32_points_rounded_at_half_the_bytes() {
    let dir = scratch("generate_f16");
    let (single, half) = (dir.join("f32"), dir.join("f16"));
    let args = |out: &std::path::Path, points: &str| -> Vec<String> {
        ["generate", "--scenario", "unprotected_left", "--seeds", "7", "--frames", "6", "--points", points, "--out", out.to_str().expect("utf-8")].map(String::from).to_vec()
    };
    let run = |a: Vec<String>| harness(&a.iter().map(String::as_str).collect::<Vec<_>>());
    ok(run(args(&single, "f32")), "generate f32");
    ok(run(args(&half, "f16")), "generate f16");
    // The marker and manifest say f16; the f32 set's say nothing (older sets keep their bytes).
    let m16: serde_json::Value = serde_json::from_slice(&fs::read(half.join("manifest.json")).expect("manifest")).expect("json");
    assert_eq!(m16["sequences"][0]["points"], "f16", "{m16}");
    let m32 = fs::read_to_string(single.join("manifest.json")).expect("manifest");
    assert!(!m32.contains("\"points\""), "{m32}");
    // Labels, tracks and maps are the same bytes; the points are the f32 points rounded to nearest, in numpy.
    for sub in ["labels/unprotected_left_s0007_000005.txt", "tracks/unprotected_left_s0007_000005.json", "maps/unprotected_left_s0007_000005.npy"] {
        assert_eq!(fs::read(single.join(sub)).expect("f32 file"), fs::read(half.join(sub)).expect("f16 file"), "{sub}");
    }
    let setup = ok(harness(&["setup"]), "setup");
    let paths: serde_json::Value = serde_json::from_slice(&setup.stdout).expect("setup JSON");
    let check = r#"
import sys, numpy as np, pathlib
a, b = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
ratio = []
for f in sorted((a / "points").glob("*.npy")):
    p32, p16 = np.load(f), np.load(b / "points" / f.name)
    assert p32.dtype == np.float32 and p16.dtype == np.float16 and p16.shape == p32.shape, (f.name, p16.dtype)
    assert (p32.astype(np.float16) == p16).all(), f.name
    err = np.abs(p16.astype(np.float32) - p32)[:, :3].max(axis=1)
    r = np.hypot(p32[:, 0], p32[:, 1])
    assert (err[r < 64] <= 0.016).all() and (err[r < 32] <= 0.008).all(), (f.name, err.max())
    ratio.append((b / "points" / f.name).stat().st_size / f.stat().st_size)
print(len(ratio), max(ratio))
"#;
    let out = Command::new(paths["python"].as_str().expect("python")).args(["-c", check]).arg(&single).arg(&half).output().expect("run python");
    assert!(out.status.success(), "numpy check failed: {}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    let (files, ratio): (usize, f64) = text.split_once(' ').map(|(a, b)| (a.parse().expect("count"), b.trim().parse().expect("ratio"))).expect("output");
    assert!(files == 6 && ratio < 0.51, "{text}");
    // The other precision into a finished set is refused, not mixed.
    let mixed = run(args(&half, "f32"));
    let stderr = String::from_utf8_lossy(&mixed.stderr);
    assert_eq!(mixed.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("points f16"), "{stderr}");
    let bad = run(args(&dir.join("bad"), "f8"));
    assert_eq!(bad.status.code(), Some(2), "{}", String::from_utf8_lossy(&bad.stderr));
    assert!(!dir.join("bad").exists());
}

fn expect_refusal(name: &str, extra: &[&str], phrase: &str) {
    let dir = scratch(name);
    let set = dir.join("set");
    let mut args = vec!["generate", "--scenario", "4way_stop", "--out", set.to_str().expect("utf-8")];
    args.extend(extra);
    if !extra.contains(&"--seeds") {
        args.extend(["--seeds", "1"]);
    }
    let out = harness(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
    assert!(stderr.contains(phrase) && !stderr.contains("panicked"), "{name}: {stderr}");
    assert!(!set.join("manifest.json").exists(), "{name}: wrote a manifest");
}

#[test]
fn bad_generate_input_is_refused() {
    expect_refusal("gen_bad_lidar", &["--frames", "2", "--lidar", "hdl128"], "hdl128");
    expect_refusal("gen_zero_frames", &["--frames", "0"], "--frames 0");
    expect_refusal("gen_bad_grid", &["--frames", "2", "--grid", "huge"], "--grid huge");
    expect_refusal("gen_bad_seeds", &["--frames", "2", "--seeds", "9-3"], "range 9-3 is empty");
    expect_refusal("gen_bad_lead", &["--frames", "2", "--lead-s", "60"], "--lead-s 60");
    let dir = scratch("gen_bad_grid_file");
    let grid = dir.join("grid.toml");
    fs::write(&grid, "x_min_m = -35.0\nx_max_m = 35.0\ny_min_m = -20.0\ny_max_m = 20.0\nz_min_m = -0.1\nz_max_m = 4.9\nvoxel_xy_m = 0.3\nvoxel_z_m = 0.5\nsweeps = 5\n").expect("grid");
    expect_refusal("gen_grid_not_dividing", &["--frames", "2", "--grid", grid.to_str().expect("utf-8")], "not a whole number of 0.3 m voxels");
    let dir = scratch("gen_bad_profile");
    let profile = dir.join("zero.toml");
    let hdl64 = fs::read_to_string(crate::util::repo().join("sensor_sim/profiles/hdl64.toml")).expect("hdl64.toml");
    let start = hdl64.find("elevations_deg").expect("elevations");
    let end = start + hdl64[start..].find(']').expect("end of table") + 1;
    fs::write(&profile, format!("{}elevations_deg = []{}", &hdl64[..start], &hdl64[end..])).expect("write");
    expect_refusal("gen_zero_beams", &["--frames", "2", "--lidar", profile.to_str().expect("utf-8")], "zero.toml");
}

#[test]
fn an_unwritable_output_folder_is_refused() {
    let dir = scratch("gen_unwritable");
    let blocker = dir.join("file");
    fs::write(&blocker, b"not a folder").expect("write");
    let out = harness(&["generate", "--scenario", "4way_stop", "--seeds", "1", "--frames", "2", "--out", blocker.join("set").to_str().expect("utf-8")]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--out") && !stderr.contains("panicked"), "{stderr}");
}

#[test]
fn a_failure_in_the_middle_of_a_sequence_leaves_no_complete_looking_frame() {
    let dir = scratch("gen_mid_failure");
    let set = dir.join("set");
    fs::create_dir_all(set.join("points")).expect("mkdir");
    // A folder where frame 5's points file must go: writing it fails half-way through the sequence.
    let blocker = set.join("points/4way_stop_s0002_000005.npy");
    fs::create_dir_all(&blocker).expect("blocker");
    let args = ["generate", "--scenario", "4way_stop", "--seeds", "2", "--frames", "8", "--lidar", "hdl32", "--out", set.to_str().expect("utf-8")];
    let out = harness(&args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("4way_stop_s0002 failed") && stderr.contains("4way_stop_s0002_000005.npy") && !stderr.contains("panicked"), "{stderr}");
    assert!(!set.join("done/4way_stop_s0002.json").exists(), "the failed sequence must not be marked done");
    // The manifest says a set is complete: a generate with a failed sequence writes none.
    assert!(!set.join("manifest.json").exists(), "a failed generate wrote manifest.json");
    for sub in ["labels", "tracks", "maps"] {
        assert!(!set.join(sub).join("4way_stop_s0002_000005").with_extension(if sub == "labels" { "txt" } else if sub == "tracks" { "json" } else { "npy" }).exists(), "{sub} of the failed frame exists");
    }
    let tmp: Vec<_> = fs::read_dir(set.join("points")).expect("points").flatten().filter(|e| e.path().to_string_lossy().ends_with(".tmp")).collect();
    assert!(tmp.is_empty(), "temporary files left: {tmp:?}");
    // Clear the fault and rerun: the sequence completes.
    fs::remove_dir(&blocker).expect("unblock");
    ok(harness(&args), "generate after the fault");
    assert!(set.join("done/4way_stop_s0002.json").exists() && blocker.is_file());
}

/// `--lead-s`: the sequences start that much past the warm-up (the ego, driven by SUMO, nearer its junction), say
/// so in the manifest, and a set keeps one lead.
#[test]
fn a_lead_starts_the_sequences_later_and_a_set_keeps_one() {
    let dir = scratch("generate_lead");
    let make = |name: &str, lead: &str| {
        let set = dir.join(name);
        let out = harness(&["generate", "--scenario", "4way_stop", "--seeds", "5", "--frames", "3", "--lead-s", lead, "--out", set.to_str().expect("utf-8")]);
        (set, out)
    };
    let first_pose = |set: &std::path::Path| -> Vec<f64> {
        let text = fs::read_to_string(set.join("poses").join("4way_stop_s0005.txt")).expect("poses");
        text.lines().next().expect("a pose").split_whitespace().map(|v| v.parse().expect("number")).collect()
    };
    let manifest = |set: &std::path::Path| -> serde_json::Value { serde_json::from_slice(&fs::read(set.join("manifest.json")).expect("manifest")).expect("JSON") };
    let (plain, out) = make("plain", "0");
    ok(out, "generate");
    let (led, out) = make("led", "25");
    ok(out, "generate --lead-s 25");
    assert!(manifest(&plain)["sequences"][0].get("lead_s").is_none(), "no lead keeps the manifest's layout");
    assert_eq!(manifest(&led)["sequences"][0]["lead_s"], 25.0);
    assert_eq!(manifest(&led)["sequences"][0]["frames"], 3);
    // The 4-way stop's ego comes from the south (+y) at about 14 m/s: 25 s later it is 250-400 m further on.
    let (p, l) = (first_pose(&plain), first_pose(&led));
    assert!(l[7] - p[7] > 250.0 && l[7] - p[7] < 400.0 && (l[3] - p[3]).abs() < 1.0, "{p:?} -> {l:?}");
    // The same folder with another lead is refused, the finished sequence kept.
    let before = fs::read(led.join("manifest.json")).expect("manifest");
    let (_, again) = make("led", "20");
    let err = String::from_utf8_lossy(&again.stderr);
    assert_eq!(again.status.code(), Some(1), "{err}");
    assert!(err.contains("lead 25 s"), "{err}");
    assert_eq!(fs::read(led.join("manifest.json")).expect("manifest"), before);
}
