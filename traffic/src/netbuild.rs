//! Builds a scenario's `.net.xml` with the netconvert that eclipse-sumo ships, when it is missing or stale
//! (its sources, arguments or the pinned requirements changed since the last build).

use std::fs::{self, File};
use std::path::{Path, PathBuf};
use std::process::Stdio;

use sha2::{Digest, Sha256};

use crate::error::TrafficError;
use crate::pyenv::{PythonEnv, REQUIREMENTS};
use crate::scenario::SumoFiles;

/// Options every library net is built with: keep node coordinates as written, no U-turn lanes at dead ends.
pub const NETCONVERT_BASE_ARGS: [&str; 2] = ["--offset.disable-normalization", "--no-turnarounds"];

fn stamp_path(net: &Path) -> PathBuf {
    let mut name = net.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".stamp");
    net.with_file_name(name)
}

/// What the net is built from: the inputs' bytes, the arguments, the SUMO pins.
fn sources_hash(files: &SumoFiles) -> Result<String, TrafficError> {
    let mut h = Sha256::new();
    for p in [&files.nodes, &files.edges, &files.connections, &files.tllogic].into_iter().flatten() {
        h.update(fs::read(p).map_err(|e| TrafficError::io(p, e))?);
        h.update([0u8]);
    }
    for a in NETCONVERT_BASE_ARGS.iter().copied().chain(files.netconvert_args.iter().map(String::as_str)) {
        h.update(a.as_bytes());
        h.update([0u8]);
    }
    h.update(REQUIREMENTS.as_bytes());
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// Returns the net's path, building it first if it has sources and is missing or stale.
pub fn ensure_net(files: &SumoFiles, python: &PythonEnv) -> Result<PathBuf, TrafficError> {
    let (Some(nodes), Some(edges)) = (&files.nodes, &files.edges) else {
        return Ok(files.net.clone()); // a net given as it is
    };
    let want = sources_hash(files)?;
    let stamp = stamp_path(&files.net);
    let fresh = |stamp: &Path| files.net.is_file() && fs::read_to_string(stamp).map(|s| s.trim() == want).unwrap_or(false);
    if fresh(&stamp) {
        return Ok(files.net.clone());
    }
    let lock_path = files.net.with_extension("lock");
    let lock = File::create(&lock_path).map_err(|e| TrafficError::io(&lock_path, e))?;
    lock.lock().map_err(|e| TrafficError::io(&lock_path, e))?;
    if fresh(&stamp) {
        return Ok(files.net.clone());
    }
    eprintln!("interplay: building {} with netconvert", files.net.display());
    let tmp = files.net.with_extension(format!("tmp{}.xml", std::process::id()));
    let mut cmd = python.sumo_command("netconvert");
    cmd.arg("--node-files").arg(nodes).arg("--edge-files").arg(edges);
    if let Some(c) = &files.connections {
        cmd.arg("--connection-files").arg(c);
    }
    if let Some(t) = &files.tllogic {
        cmd.arg("--tllogic-files").arg(t);
    }
    cmd.args(NETCONVERT_BASE_ARGS).args(&files.netconvert_args).arg("--output-file").arg(&tmp);
    let out = cmd.stdin(Stdio::null()).output().map_err(|e| TrafficError::Netconvert {
        path: files.net.clone(),
        message: format!("could not start {}: {e}", python.sumo_binary("netconvert").display()),
    })?;
    if !out.status.success() {
        let _ = fs::remove_file(&tmp);
        return Err(TrafficError::Netconvert {
            path: files.net.clone(),
            message: String::from_utf8_lossy(&out.stderr).trim().to_string(),
        });
    }
    fs::rename(&tmp, &files.net).map_err(|e| TrafficError::io(&files.net, e))?;
    fs::write(&stamp, &want).map_err(|e| TrafficError::io(&stamp, e))?;
    Ok(files.net.clone())
}
