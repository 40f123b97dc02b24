//! The bad-input corpus: every folder of `tests/bad_inputs/` is one case, described by its `case.toml`
//! (see `tests/bad_inputs/README.md`). Each runs the harness on its input and must give the expected exit
//! code, a message with every listed phrase, no panic, and leave its output folder as it found it (nothing
//! that looks like a finished output).

use std::ffi::OsString;
use std::fs;
use std::os::unix::ffi::OsStringExt;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use serde::Deserialize;

use crate::util::{files_under, harness, ok, repo, scratch};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    /// What the case is (for the report).
    description: String,
    /// Fixtures copied into the output folder first: `set` (a 2-frame training set) and/or `ckpt` (a `tiny`
    /// checkpoint trained on it).
    #[serde(default)]
    fixtures: Vec<String>,
    /// Changes made to the copied fixtures (or new files), in order.
    #[serde(default)]
    edit: Vec<Edit>,
    /// The harness arguments; `{case}` is the case folder, `{out}` the output folder, `{nonutf8}` a path
    /// under it whose name is not UTF-8, `{readonly}` a folder nobody can write into.
    args: Vec<String>,
    /// Expected exit code.
    exit: i32,
    /// Phrases the message (stderr) must contain.
    messages: Vec<String>,
    /// Run with the file-size limit at this many KiB (`ulimit -f`): a disk that fills up.
    #[serde(default)]
    fsize_kib: Option<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Edit {
    /// The file, relative to the output folder.
    file: String,
    /// Keep only its first N bytes.
    #[serde(default)]
    truncate: Option<usize>,
    /// Replace it with this text.
    #[serde(default)]
    text: Option<String>,
    /// Replace it with this file of the case folder.
    #[serde(default)]
    copy: Option<String>,
    /// Replace every occurrence of `[from, to]` in it.
    #[serde(default)]
    replace: Option<[String; 2]>,
}

/// The fixtures, made once per test process from a real SUMO run.
fn fixtures() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = scratch("bad_inputs_fixtures");
        let set = dir.join("set");
        ok(harness(&["generate", "--scenario", "4way_stop", "--seeds", "11", "--frames", "2", "--out", set.to_str().expect("utf-8")]), "generate the fixture set");
        let ckpt = dir.join("ckpt");
        ok(
            harness(&["train", "--data", set.to_str().expect("utf-8"), "--preset", "tiny", "--iterations", "2", "--val-every", "0", "--out", ckpt.to_str().expect("utf-8")]),
            "train the fixture checkpoint",
        );
        dir
    })
}

fn copy_dir(from: &Path, to: &Path) {
    fs::create_dir_all(to).expect("mkdir");
    for e in fs::read_dir(from).expect("read dir").flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            fs::copy(&p, to.join(e.file_name())).expect("copy");
        }
    }
}

/// A folder nobody may write into: a read-only tmpfs when we may mount one (root), else a folder without
/// write permission (which only binds a user that is not root), else `/proc` (root without mount rights).
struct ReadOnly {
    path: PathBuf,
    mounted: bool,
}

impl ReadOnly {
    fn new(out: &Path) -> Self {
        let path = out.join("readonly");
        fs::create_dir_all(&path).expect("mkdir");
        let mounted = Command::new("mount").args(["-t", "tmpfs", "-o", "ro,size=64k", "tmpfs"]).arg(&path).output().is_ok_and(|o| o.status.success());
        if mounted {
            return Self { path, mounted };
        }
        let _ = fs::remove_dir(&path);
        // Root's writes ignore permission bits.
        let root = Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0");
        if root {
            return Self { path: PathBuf::from("/proc"), mounted: false };
        }
        fs::create_dir_all(&path).expect("mkdir");
        let _ = Command::new("chmod").arg("0555").arg(&path).status();
        Self { path, mounted: false }
    }
}

impl Drop for ReadOnly {
    fn drop(&mut self) {
        if self.mounted {
            let _ = Command::new("umount").arg(&self.path).status();
            let _ = fs::remove_dir(&self.path);
        } else if self.path != Path::new("/proc") {
            let _ = Command::new("chmod").arg("0755").arg(&self.path).status();
        }
    }
}

/// Runs one case; returns what went wrong, if anything.
fn run_case(dir: &Path) -> Result<(), String> {
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let text = fs::read_to_string(dir.join("case.toml")).map_err(|e| format!("case.toml: {e}"))?;
    let case: Case = toml::from_str(&text).map_err(|e| format!("case.toml: {e}"))?;
    let out = scratch(&format!("bad_inputs_{name}"));
    for f in &case.fixtures {
        copy_dir(&fixtures().join(f), &out.join(f));
    }
    for e in &case.edit {
        let path = out.join(&e.file);
        if let Some(parent) = path.parent() {
            fs::create_dir_all(parent).map_err(|x| format!("{}: {x}", parent.display()))?;
        }
        if let Some(n) = e.truncate {
            let bytes = fs::read(&path).map_err(|x| format!("{}: {x}", path.display()))?;
            fs::write(&path, &bytes[..n.min(bytes.len())]).expect("write");
        }
        if let Some(t) = &e.text {
            fs::write(&path, t).expect("write");
        }
        if let Some(c) = &e.copy {
            fs::copy(dir.join(c), &path).map_err(|x| format!("{c}: {x}"))?;
        }
        if let Some([from, to]) = &e.replace {
            let t = fs::read_to_string(&path).map_err(|x| format!("{}: {x}", path.display()))?;
            if !t.contains(from.as_str()) {
                return Err(format!("edit of {}: '{from}' not found", e.file));
            }
            fs::write(&path, t.replace(from.as_str(), to)).expect("write");
        }
    }
    let readonly = case.args.iter().any(|a| a.contains("{readonly}")).then(|| ReadOnly::new(&out));
    let before = files_under(&out);
    let args: Vec<OsString> = case
        .args
        .iter()
        .map(|a| {
            if let Some(rest) = a.strip_prefix("{nonutf8}") {
                let mut bytes = out.clone().into_os_string().into_vec();
                bytes.extend_from_slice(b"/caf\xe9");
                bytes.extend_from_slice(rest.as_bytes());
                return OsString::from_vec(bytes);
            }
            let a = a.replace("{case}", &dir.to_string_lossy()).replace("{out}", &out.to_string_lossy());
            let a = match &readonly {
                Some(r) => a.replace("{readonly}", &r.path.to_string_lossy()),
                None => a,
            };
            OsString::from(a)
        })
        .collect();
    let exe = env!("CARGO_BIN_EXE_harness");
    let mut cmd = match case.fsize_kib {
        // SIGXFSZ ignored, so a write past the limit fails with EFBIG as on a full disk, instead of killing.
        Some(kib) => {
            let mut c = Command::new("sh");
            c.arg("-c").arg(format!("trap '' XFSZ; ulimit -f {}; exec \"$0\" \"$@\"", kib * 2)).arg(exe);
            c
        }
        None => Command::new(exe),
    };
    let res = cmd.args(&args).current_dir(&out).output().map_err(|e| format!("starting the harness: {e}"))?;
    let stderr = String::from_utf8_lossy(&res.stderr);
    let mut problems = Vec::new();
    if res.status.code() != Some(case.exit) {
        problems.push(format!("exit {:?}, expected {}", res.status.code(), case.exit));
    }
    if stderr.contains("panicked") {
        problems.push("a panic".into());
    }
    for m in &case.messages {
        if !stderr.contains(m.as_str()) {
            problems.push(format!("no '{m}' in the message"));
        }
    }
    drop(readonly);
    let after = files_under(&out);
    let added: Vec<_> = after.iter().filter(|(p, b)| before.get(*p) != Some(*b)).map(|(p, _)| p.display().to_string()).collect();
    if !added.is_empty() {
        problems.push(format!("left behind: {}", added.join(", ")));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{} ({}): {}\n    stderr: {}", name, case.description, problems.join("; "), stderr.trim().lines().last().unwrap_or("").chars().take(600).collect::<String>()))
    }
}

#[test]
fn every_case_of_the_bad_input_corpus_fails_cleanly() {
    let root = repo().join("tests/bad_inputs");
    let mut cases: Vec<PathBuf> = fs::read_dir(&root).expect("tests/bad_inputs").flatten().map(|e| e.path()).filter(|p| p.join("case.toml").is_file()).collect();
    cases.sort();
    assert!(cases.len() >= 30, "the corpus has {} cases", cases.len());
    let failures: Vec<String> = cases.iter().filter_map(|c| run_case(c).err()).collect();
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}
