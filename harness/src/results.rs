//! The results contract of a run: `results/<scenario>/<run_id>/` with `run.json`, `metrics.json` and
//! `frames.jsonl` (layout in DESIGN.md and README). A run is written into a temporary folder beside its
//! final place and renamed into place when it is complete, so an interrupted run never looks finished.

use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use metrics::FrameRecord;
use serde::Serialize;

/// A run id as `--run-id` takes it: one folder name inside `<results>/<scenario>/`, so that a run never lands
/// outside its results folder (`../x`, `/abs`) or on a staging folder's name (`.x`).
pub fn parse_run_id(id: &str) -> std::result::Result<String, String> {
    if id.is_empty() {
        return Err("a run id cannot be empty".into());
    }
    if id.contains(['/', '\\']) || id.starts_with('.') || id.chars().any(char::is_control) {
        return Err(format!("{id:?} is not one folder name (no '/', '\\', control characters or leading '.')"));
    }
    Ok(id.to_string())
}

/// A run folder being written.
pub struct RunWriter {
    dir: PathBuf,
    tmp: PathBuf,
    frames: BufWriter<File>,
}

impl RunWriter {
    /// Starts `root/<scenario>/<run_id>/` (refusing to overwrite a finished run).
    pub fn create(root: &Path, scenario: &str, run_id: &str) -> Result<Self> {
        parse_run_id(run_id).map_err(|e| anyhow::anyhow!("run id: {e}"))?;
        let parent = root.join(scenario);
        let dir = parent.join(run_id);
        if dir.exists() {
            bail!("{}: a run with this id exists already", dir.display());
        }
        fs::create_dir_all(&parent).with_context(|| format!("creating {}", parent.display()))?;
        let tmp = parent.join(format!(".{run_id}.{}.partial", std::process::id()));
        fs::create_dir_all(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let path = tmp.join("frames.jsonl");
        let frames = BufWriter::new(File::create(&path).with_context(|| format!("creating {}", path.display()))?);
        Ok(Self { dir, tmp, frames })
    }

    /// The folder being written (pictures go here before `finish` moves it into place).
    pub fn staging(&self) -> &Path {
        &self.tmp
    }

    /// Appends one frame to `frames.jsonl`.
    pub fn write_frame(&mut self, frame: &FrameRecord) -> Result<()> {
        serde_json::to_writer(&mut self.frames, frame)?;
        self.frames.write_all(b"\n").context("writing frames.jsonl")
    }

    /// Writes `run.json` and `metrics.json` and moves the run into place.
    pub fn finish(mut self, run: &impl Serialize, metrics: &impl Serialize) -> Result<PathBuf> {
        self.frames.flush().context("writing frames.jsonl")?;
        fs::write(self.tmp.join("run.json"), to_json(run)?).context("writing run.json")?;
        fs::write(self.tmp.join("metrics.json"), to_json(metrics)?).context("writing metrics.json")?;
        fs::rename(&self.tmp, &self.dir).with_context(|| format!("moving the run into {}", self.dir.display()))?;
        Ok(self.dir.clone())
    }
}

impl Drop for RunWriter {
    fn drop(&mut self) {
        // After `finish` the staging folder is gone; after an error this removes the partial run.
        let _ = fs::remove_dir_all(&self.tmp);
    }
}

/// The one serialization of every results file: pretty JSON with a trailing newline, so `harness eval` and
/// a run write the same bytes for the same numbers.
pub fn to_json(value: &impl Serialize) -> Result<Vec<u8>> {
    let mut bytes = serde_json::to_vec_pretty(value)?;
    bytes.push(b'\n');
    Ok(bytes)
}

/// Reads a `frames.jsonl`, naming the line and the field of the first malformed record.
pub fn read_frames(path: &Path) -> Result<Vec<FrameRecord>> {
    let bytes = fs::read(path).with_context(|| format!("opening {}", path.display()))?;
    metrics::parse_frames_jsonl(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use metrics::{ActorRecord, BoxRecord, DetectionRecord, EgoPose, EvalConfig, ForecastStep, evaluate};

    fn frames() -> Vec<FrameRecord> {
        (0..35u32)
            .map(|f| {
                let t = f64::from(f) / 10.0;
                let bx = |x: f64, y: f64| BoxRecord { x, y, heading: 0.0, length: 4.5, width: 1.8 };
                let forecast = |x0: f64, y: f64, v: f64| {
                    (1..=30).map(|k| {
                        let s = f64::from(k) / 10.0;
                        ForecastStep { t: s, mu_x: x0 + v * s, mu_y: y, sigma_x: 0.4 + s / 10.0, sigma_y: 0.3, rho: 0.05, eta: 0.0, kappa: 30.0 }
                    }).collect()
                };
                FrameRecord {
                    frame: u64::from(f),
                    t,
                    ego: EgoPose { x: 0.5 * t, y: -5.0, heading: 0.0, in_junction: false },
                    actors: vec![
                        ActorRecord { id: "a".into(), bbox: bx(8.0 * t, 0.0), visible: true, points: 30, in_range: true },
                        ActorRecord { id: "b".into(), bbox: bx(40.0 - 8.0 * t, 0.4), visible: true, points: if f % 5 == 0 { 0 } else { 12 }, in_range: true },
                    ],
                    detections: vec![
                        DetectionRecord { score: 0.95, bbox: bx(8.0 * t + 0.1, 0.0), gt_id: Some("a".into()), forecast: forecast(8.0 * t + 0.1, 0.0, 7.5) },
                        DetectionRecord { score: 0.6, bbox: bx(40.0 - 8.0 * t, 0.5), gt_id: Some("b".into()), forecast: forecast(40.0 - 8.0 * t, 0.5, -8.0) },
                    ],
                }
            })
            .collect()
    }

    #[test]
    fn eval_reproduces_what_a_run_writes_byte_for_byte() {
        let root = std::env::temp_dir().join(format!("interplay-results-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        let frames = frames();
        let report = evaluate(&frames, &EvalConfig::default()).expect("valid frames");
        let mut w = RunWriter::create(&root, "hand_built", "run1").expect("create");
        assert!(!root.join("hand_built/run1").exists(), "nothing in place before finish");
        for f in &frames {
            w.write_frame(f).expect("frame");
        }
        let dir = w.finish(&serde_json::json!({"scenario": "hand_built"}), &report).expect("finish");
        assert!(RunWriter::create(&root, "hand_built", "run1").is_err(), "a finished run is never overwritten");
        for bad in ["", "../escape", "a/b", "/abs", ".hidden", ".."] {
            assert!(parse_run_id(bad).is_err() && RunWriter::create(&root, "hand_built", bad).is_err(), "{bad:?} was taken as a run id");
        }
        assert_eq!(parse_run_id("spagnn_hdl64_s1_2").as_deref(), Ok("spagnn_hdl64_s1_2"));
        let out = dir.join("recomputed.json");
        crate::cmd_eval::eval_to(&dir.join("frames.jsonl"), 0.8, &out, false).expect("eval");
        assert_eq!(fs::read(dir.join("metrics.json")).expect("metrics"), fs::read(&out).expect("recomputed"));
        // The two forecasts meet head-on: the collision rate is positive, so the comparison is not of zeros.
        assert!(report.collision_permille.within_3s > 0.0, "{:?}", report.collision_permille);
        let _ = fs::remove_dir_all(&root);
    }

    #[test]
    fn an_abandoned_run_leaves_nothing_behind() {
        let root = std::env::temp_dir().join(format!("interplay-results-abandon-{}", std::process::id()));
        let _ = fs::remove_dir_all(&root);
        {
            let mut w = RunWriter::create(&root, "s", "r").expect("create");
            w.write_frame(&frames()[0]).expect("frame");
        }
        let left: Vec<_> = fs::read_dir(root.join("s")).expect("dir").flatten().collect();
        assert!(left.is_empty(), "left behind: {left:?}");
        let _ = fs::remove_dir_all(&root);
    }
}
