//! Running the harness binary from tests.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("harness/ has a parent").to_path_buf()
}

/// A fresh, empty folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

/// `harness ARGS`, run to completion.
pub fn harness(args: &[&str]) -> Output {
    harness_cmd(args).output().expect("start harness")
}

/// `harness ARGS` as a command to adjust.
pub fn harness_cmd(args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_harness"));
    cmd.args(args);
    cmd
}

/// Panics with the command's output unless it succeeded.
pub fn ok(out: Output, what: &str) -> Output {
    assert!(
        out.status.success(),
        "{what} failed ({}):\nstdout: {}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Records `frames` frames (all when `None`) of a scenario into `dir/name`, returning the trace path.
pub fn record(scenario: &str, seed: u64, frames: Option<u64>, dir: &Path, name: &str) -> PathBuf {
    let out = dir.join(name);
    let seed = seed.to_string();
    let frames_s = frames.map(|f| f.to_string());
    let mut args = vec!["record", scenario, "--seed", &seed, "--out", out.to_str().expect("utf-8 path")];
    if let Some(f) = &frames_s {
        args.extend(["--frames", f.as_str()]);
    }
    ok(harness(&args), &format!("record {scenario}"));
    out
}

/// The frames of a trace as JSON values.
pub fn read_frames(trace: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(trace)
        .expect("read trace")
        .lines()
        .map(|l| serde_json::from_str(l).expect("frame is JSON"))
        .collect()
}

/// Every file under `root` (relative path -> bytes); empty folders do not count.
pub fn files_under(root: &Path) -> std::collections::BTreeMap<PathBuf, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(root).expect("under root").to_path_buf(), std::fs::read(&p).unwrap_or_default());
            }
        }
    }
    out
}
