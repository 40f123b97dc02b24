//! Recorded traces: one [`SceneFrame`] per line (JSON Lines, the `frame`, `t`, `ego`, `actors` fields of
//! `frames.jsonl`), with the scenario's map beside it in `<trace>.map.json`. Written atomically: a
//! temporary file renamed into place, so an interrupted recording never looks finished.

use std::fs::{self, File};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use scene::{MapElements, SceneFrame};

use crate::error::TrafficError;

/// Where the map of a trace lives: `trace.jsonl` -> `trace.map.json`.
pub fn map_path(trace: &Path) -> PathBuf {
    trace.with_extension("map.json")
}

/// A trace being written; nothing appears at `path` until [`TraceWriter::finish`].
pub struct TraceWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: BufWriter<File>,
}

fn tmp_of(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(format!(".{}.tmp", std::process::id()));
    path.with_file_name(name)
}

impl TraceWriter {
    /// Starts writing to a temporary file beside `path`.
    pub fn create(path: &Path) -> Result<Self, TrafficError> {
        let tmp = tmp_of(path);
        let file = File::create(&tmp).map_err(|e| TrafficError::io(path, e))?;
        Ok(Self { path: path.to_path_buf(), tmp, out: BufWriter::new(file) })
    }

    /// Appends one frame.
    pub fn write(&mut self, frame: &SceneFrame) -> Result<(), TrafficError> {
        serde_json::to_writer(&mut self.out, frame).map_err(|e| TrafficError::io(&self.path, e.into()))?;
        self.out.write_all(b"\n").map_err(|e| TrafficError::io(&self.path, e))
    }

    /// Flushes, writes the map beside the trace, and moves both into place.
    pub fn finish(mut self, map: &MapElements) -> Result<(), TrafficError> {
        self.out.flush().map_err(|e| TrafficError::io(&self.path, e))?;
        self.out.get_ref().sync_all().map_err(|e| TrafficError::io(&self.path, e))?;
        write_atomic(&map_path(&self.path), &serde_json::to_vec(map).map_err(|e| TrafficError::io(&self.path, e.into()))?)?;
        fs::rename(&self.tmp, &self.path).map_err(|e| TrafficError::io(&self.path, e))
    }
}

impl Drop for TraceWriter {
    fn drop(&mut self) {
        // After `finish` the temporary is gone already; after an error this removes the partial file.
        let _ = fs::remove_file(&self.tmp);
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TrafficError> {
    let tmp = tmp_of(path);
    let res = File::create(&tmp).and_then(|mut f| f.write_all(bytes).and_then(|()| f.sync_all())).and_then(|()| fs::rename(&tmp, path));
    if res.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    res.map_err(|e| TrafficError::io(path, e))
}

/// Reads every frame of a trace, checking that frames are consecutive.
pub fn read_trace(path: &Path) -> Result<Vec<SceneFrame>, TrafficError> {
    let file = File::open(path).map_err(|e| TrafficError::io(path, e))?;
    parse_trace(BufReader::new(file), path)
}

/// Parses a trace from `reader` (`path` names it in messages): one frame per line, consecutive, at least one.
pub fn parse_trace(reader: impl BufRead, path: &Path) -> Result<Vec<SceneFrame>, TrafficError> {
    let mut frames: Vec<SceneFrame> = Vec::new();
    for (i, line) in reader.lines().enumerate() {
        let err = |message: String| TrafficError::Trace { path: path.into(), message: format!("line {}: {message}", i + 1) };
        let line = line.map_err(|e| err(e.to_string()))?;
        if line.trim().is_empty() {
            continue;
        }
        let frame: SceneFrame = serde_json::from_str(&line).map_err(|e| err(e.to_string()))?;
        if let Some(prev) = frames.last().filter(|p| Some(frame.frame) != p.frame.checked_add(1)) {
            return Err(err(format!("frame {} follows frame {}", frame.frame, prev.frame)));
        }
        frames.push(frame);
    }
    if frames.is_empty() {
        return Err(TrafficError::Trace { path: path.into(), message: "no frames".into() });
    }
    Ok(frames)
}

/// Reads the map written beside a trace.
pub fn read_trace_map(trace: &Path) -> Result<MapElements, TrafficError> {
    let path = map_path(trace);
    let bytes = fs::read(&path).map_err(|e| TrafficError::io(&path, e))?;
    parse_trace_map(&bytes, &path)
}

/// Parses the bytes of a trace's map file (`path` names it in messages).
pub fn parse_trace_map(bytes: &[u8], path: &Path) -> Result<MapElements, TrafficError> {
    serde_json::from_slice(bytes).map_err(|e| TrafficError::Trace { path: path.into(), message: e.to_string() })
}
