//! `harness scenario`: the closed loop every 0.1 s of simulated time: traffic -> sensor (LiDAR sweep, which
//! actors it sees) -> predictor -> metrics, each frame scored once its 3 s future is known; the run is
//! written to `results/<scenario>/<run_id>/` (run.json, frames.jsonl, metrics.json) and summarised.
//!
//! Today the predictors are the named baselines (`const-velocity`, `oracle`) and the ego is driven by SUMO
//! (the loop is closed through the sensor only); SpAGNN and the forecast-aware ego come with their issues.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use metrics::{ActorRecord, EgoPose, EvalConfig, FrameRecord, MetricsReport, evaluate};
use scene::{EgoCommand, SceneFrame};
use sensor_sim::{LidarProfile, cast_sweep, is_visible, points_per_actor};

use crate::predictors::{Predictor, STEPS, box_record, predict};
use crate::results::RunWriter;
use crate::scenario_arg::ScenarioArg;

/// Arguments of `harness scenario`.
#[derive(Args, Debug)]
pub struct ScenarioArgs {
    #[command(flatten)]
    scenario: ScenarioArg,
    /// Simulation seed (default: the scenario's first seed).
    #[arg(long)]
    seed: Option<u64>,
    /// The forecaster.
    #[arg(long, value_enum, default_value_t = Predictor::ConstVelocity)]
    predictor: Predictor,
    /// LiDAR profile (default: the scenario's).
    #[arg(long)]
    lidar: Option<String>,
    /// Frames to score (default: the scenario's whole duration).
    #[arg(long)]
    frames: Option<u64>,
    /// Target recall of the operating point.
    #[arg(long, default_value_t = 0.8)]
    recall: f64,
    /// Where runs go: `<root>/<scenario>/<run_id>/`.
    #[arg(long, default_value = "results")]
    results: PathBuf,
    /// Run id (default: `<predictor>_<lidar>_s<seed>`).
    #[arg(long)]
    run_id: Option<String>,
}

/// Sweeps of point history the visibility rule looks at (the cpu grid's T - 1).
const PAST_SWEEPS: usize = 4;

/// `harness scenario`.
pub fn scenario(a: &ScenarioArgs) -> Result<()> {
    let spec = a.scenario.load()?;
    let seed = a.seed.unwrap_or(spec.seeds[0]);
    let profile = LidarProfile::resolve(a.lidar.as_deref().unwrap_or(&spec.lidar))?;
    let wanted = a.frames.unwrap_or_else(|| spec.num_frames());
    let run_id = a.run_id.clone().unwrap_or_else(|| format!("{}_{}_s{seed}", serde_plain(&a.predictor), profile.name));
    let mut writer = RunWriter::create(&a.results, &spec.name, &run_id)?;
    let mut sim = traffic::open(&spec, seed).with_context(|| format!("opening scenario {} with seed {seed}", spec.name))?;
    let bar = ProgressBar::new(wanted).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames {per_sec} eta {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} seed {seed} {}", spec.name, serde_plain(&a.predictor)));
    // Frames are scored (and the oracle answers) once their 3 s future has been simulated.
    let mut frames: Vec<SceneFrame> = Vec::new();
    let mut points: Vec<Vec<u32>> = Vec::new();
    let mut history: BTreeMap<String, VecDeque<u32>> = BTreeMap::new();
    let mut records = Vec::new();
    let mut ended = false;
    while (records.len() as u64) < wanted {
        if !ended && frames.len() < records.len() + STEPS + 1 {
            match sim.next_frame(&EgoCommand::default())? {
                Some(f) => {
                    let sweep = cast_sweep(&profile, frames.last(), &f, &[], seed);
                    points.push(points_per_actor(&sweep, f.actors.len()));
                    frames.push(f);
                    continue;
                }
                None => ended = true,
            }
        }
        let k = records.len();
        if k >= frames.len() {
            break;
        }
        let record = frame_record(&frames, k, &points[k], &mut history, a.predictor);
        writer.write_frame(&record)?;
        records.push(record);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let cfg = EvalConfig { recall: a.recall, ..EvalConfig::default() };
    let report = evaluate(&records, &cfg)?;
    let run = serde_json::json!({
        "scenario": spec.name, "scenario_dir": spec.dir, "seed": seed, "predictor": a.predictor, "checkpoint": null,
        "lidar": profile, "frames": records.len(), "recall": a.recall, "ego": "sumo",
        "crate_version": env!("CARGO_PKG_VERSION"), "git_commit": git_commit(),
    });
    let dir = writer.finish(&run, &report)?;
    print_summary(&spec.name, seed, a.predictor, records.len(), &report);
    println!("results in {}", dir.display());
    Ok(())
}

fn frame_record(frames: &[SceneFrame], k: usize, points: &[u32], history: &mut BTreeMap<String, VecDeque<u32>>, predictor: Predictor) -> FrameRecord {
    let f = &frames[k];
    let actors = f
        .actors
        .iter()
        .zip(points)
        .map(|(a, &p)| {
            let past = history.entry(a.id.clone()).or_default();
            let visible = is_visible(p, past.make_contiguous());
            past.push_front(p);
            past.truncate(PAST_SWEEPS);
            ActorRecord { id: a.id.clone(), bbox: box_record(a), visible, points: p }
        })
        .collect();
    FrameRecord {
        frame: f.frame,
        t: f.t,
        ego: EgoPose { x: f.ego.x, y: f.ego.y, heading: f.ego.heading },
        actors,
        detections: predict(predictor, frames, k, points),
    }
}

fn serde_plain(p: &Predictor) -> String {
    serde_json::to_value(p).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default()
}

fn git_commit() -> Option<String> {
    let out = std::process::Command::new("git").arg("-C").arg(traffic::pyenv::project_root()).args(["rev-parse", "HEAD"]).output().ok()?;
    out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn print_summary(scenario: &str, seed: u64, predictor: Predictor, frames: usize, r: &MetricsReport) {
    let f = &r.forecast;
    println!("{scenario} seed {seed}, {}, {frames} frames", serde_plain(&predictor));
    println!("  {:<34} {:>10}", "metric", "value");
    let row = |k: &str, v: String| println!("  {k:<34} {v:>10}");
    row("AP @ IoU 0.5 / 0.7", format!("{:.3}/{:.3}", r.detection.ap.iou_0_5, r.detection.ap.iou_0_7));
    row("operating point recall (target)", format!("{:.3} ({:.2})", r.operating_point.achieved_recall, r.operating_point.recall));
    row("L2 0 s / 1 s / 3 s (cm)", format!("{:.0}/{:.0}/{:.0}", f.l2_cm.at_0s, f.l2_cm.at_1s, f.l2_cm.at_3s));
    row("heading 0 s / 1 s / 3 s (deg)", format!("{:.1}/{:.1}/{:.1}", f.heading_deg.at_0s, f.heading_deg.at_1s, f.heading_deg.at_3s));
    row("NLL centroid / heading at 3 s", format!("{:.2}/{:.2}", f.nll.centroid_3s, f.nll.heading_3s));
    row("collision 0-1 s / 0-3 s (per mille)", format!("{:.1}/{:.1}", r.collision_permille.within_1s, r.collision_permille.within_3s));
    row("matched actor-frames", f.num_matched.to_string());
    let ttc = r.ego.min_ttc_s.map_or("none".to_string(), |t| format!("{t:.1} s"));
    row("ego collisions / progress / min TTC", format!("{} / {:.0} m / {ttc}", r.ego.collisions, r.ego.progress_m));
}
