//! `harness scenario`: the closed loop every 0.1 s of simulated time: traffic -> sensor (LiDAR sweep, which
//! actors it sees) -> predictor -> metrics, each frame scored once its 3 s future is known; the run is
//! written to `results/<scenario>/<run_id>/` (run.json, frames.jsonl, metrics.json) and summarised.
//!
//! Predictors: the model (`spagnn` and its ablation variants, from a checkpoint), the paper's baselines built on
//! its detector (`d+t+cv`, `d+t+ctrv`: detect, track, forecast; `e2e-slstm`, `e2e-csp`, `e2e-carnet`: end-to-end
//! adapted second stages) and the named references (`const-velocity`, `oracle`). The ego (`--ego`) is driven by
//! the simulator (`sumo`: the loop is closed through the sensor only) or by the forecast-aware planner of [`crate::ego_policy`] (`yield`: the predictor's forecasts
//! of each frame set the speed commanded for the next step).
//! A predictor sees each frame when it is simulated (a learned one: its sweep history and the map around the
//! ego), never the future, with one named exception: the `oracle`, which with `--ego sumo` reads the recorded
//! future and with `--ego yield` a look-ahead of the simulation itself (state saved, 3 s simulated with the ego
//! holding its speed, state restored). The record is written once the 3 s future is known, for the metrics.

use std::collections::{BTreeMap, VecDeque};
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use metrics::{ActorRecord, EgoPose, EvalConfig, FrameRecord, MetricsReport, evaluate};
use scene::{EgoCommand, SceneFrame};
use sensor_sim::{LidarProfile, cast_sweep, is_visible, points_per_actor};

use crate::model_predictor::ModelPredictor;
use crate::predictors::{Baseline, Predictor, STEPS, box_record, predict};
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
    #[arg(long, value_enum, default_value_t = Predictor::Spagnn)]
    predictor: Predictor,
    /// Checkpoint folder of a learned predictor (default: models/<variant>_cpu).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// LiDAR profile (default: the scenario's).
    #[arg(long)]
    lidar: Option<String>,
    /// Frames to score (default: the scenario's whole duration).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    frames: Option<u64>,
    /// Seconds the simulation runs past the scenario's warm-up before the first record: the ego, already on its
    /// way, is driven by the simulator's own driver until then, and `--ego` takes over at the first record. The
    /// scenario's end stays where it was (its duration shrinks by as much). The benchmark suite starts its egos
    /// near the junctions this way (the library's egos enter 420-500 m before them at warm-up).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    lead_s: f64,
    /// The model's compute backend: flex (default, or `INTERPLAY_BACKEND`); libtorch, cuda, wgpu in builds
    /// with those features.
    #[arg(long)]
    backend: Option<String>,
    /// Who drives the ego: the simulator's own driver (SUMO's or highway-env's), or the forecast-aware planner
    /// that yields to the predictor's forecasts.
    #[arg(long, value_enum, default_value_t = EgoPolicy::Sumo)]
    ego: EgoPolicy,
    /// Target recall of the operating point.
    #[arg(long, default_value_t = 0.8)]
    recall: f64,
    /// Where runs go: `<root>/<scenario>/<run_id>/`.
    #[arg(long, default_value = "results")]
    results: PathBuf,
    /// Run id (default: `<predictor>_<lidar>[_yield]_s<seed>`, then `_2`, `_3`, ... if taken; an explicit id is
    /// never overwritten). One folder name: no `/`, no `..`.
    #[arg(long, value_parser = crate::results::parse_run_id)]
    run_id: Option<String>,
    /// Draw every Nth frame into bev/NNNNNN.png and scenario.gif (0: no pictures).
    #[arg(long, default_value_t = 10)]
    pictures: u64,
    /// Print a machine-readable summary (JSON: the run, its metrics, the stage times, the results folder) on
    /// stdout instead of the table.
    #[arg(long)]
    json: bool,
}

/// Who drives the ego.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EgoPolicy {
    /// The simulator's own driver (SUMO's, or highway-env's; the loop is closed through the sensor only).
    Sumo,
    /// Follows its route at the road's speed and brakes for the predictor's forecasts.
    Yield,
}

/// Sweeps of point history the visibility rule looks at (the cpu grid's T - 1).
const PAST_SWEEPS: usize = 4;

/// `harness scenario`.
pub fn scenario(a: &ScenarioArgs) -> Result<()> {
    // Said in the flag's own words, and before anything is simulated (the report would refuse it only at the end).
    if !(a.recall > 0.0 && a.recall <= 1.0) {
        anyhow::bail!("--recall {}: expected a fraction in (0, 1]", a.recall);
    }
    let mut spec = a.scenario.load()?;
    crate::scenario_arg::apply_lead(&mut spec, a.lead_s)?;
    let seed = a.seed.unwrap_or(spec.seeds[0]);
    let profile = LidarProfile::resolve(a.lidar.as_deref().unwrap_or(&spec.lidar))?;
    let wanted = a.frames.unwrap_or_else(|| spec.num_frames());
    if wanted > spec.num_frames() {
        // Said, not silently cut: the run ends where the scenario does.
        eprintln!("scenario {}: {} frames ({} s) to record{}; --frames {wanted} runs those", spec.name, spec.num_frames(), spec.duration_s, if a.lead_s > 0.0 { " after the lead" } else { "" });
    }
    // An explicit --run-id is never overwritten; the default one gets _2, _3, ... when it exists already.
    let run_id = a.run_id.clone().unwrap_or_else(|| {
        let ego = if a.ego == EgoPolicy::Yield { "_yield" } else { "" };
        let base = format!("{}_{}{ego}_s{seed}", serde_plain(&a.predictor), profile.name);
        let taken = |id: &str| a.results.join(&spec.name).join(id).exists();
        (1..).map(|n| if n == 1 { base.clone() } else { format!("{base}_{n}") }).find(|id| !taken(id)).unwrap_or(base)
    });
    let m = profile.mount;
    let mount = sensor_sim::EgoFromLidar::new(m.x_m, m.y_m, m.z_m, m.yaw_deg.to_radians());
    let checkpoint = match (a.predictor.default_checkpoint(), &a.checkpoint) {
        (None, Some(_)) => anyhow::bail!("--checkpoint is for a learned predictor, not {}", serde_plain(&a.predictor)),
        (None, None) => None,
        (Some(_), Some(dir)) => Some(dir.clone()),
        (Some(default), None) => Some(default),
    };
    if let Some(dir) = &checkpoint {
        // Refuse a missing or broken checkpoint before anything is simulated or written.
        spagnn::checkpoint::load_config(dir).with_context(|| format!("predictor {}: no usable checkpoint at {} (train one with `harness train --out {}`)", serde_plain(&a.predictor), dir.display(), dir.display()))?;
    }
    let (compute, device) = crate::model_io::compute(a.backend.as_deref())?;
    let mut sim = traffic::open(&spec, seed).with_context(|| format!("opening scenario {} with seed {seed}", spec.name))?;
    let mut model = match &checkpoint {
        Some(dir) => {
            let p = ModelPredictor::load(dir, sim.map(), mount, device.clone())?;
            if Some(p.config.variant) != a.predictor.variant() {
                anyhow::bail!("--predictor {} but the checkpoint {} is variant {}", serde_plain(&a.predictor), dir.display(), p.config.variant.name());
            }
            Some(p)
        }
        None => None,
    };
    let mut tracks = a.predictor.track_motion().map(crate::track_predictor::TrackPredictor::new);
    // The evaluated region: the model's BEV grid (the cpu grid for the baselines), so that every predictor is
    // scored on the same actors.
    let eval_grid = model.as_ref().map(|m| m.grid.clone()).unwrap_or_else(sensor_sim::BevGrid::cpu);
    let junctions = conflict_junctions(sim.map());
    // How far ahead of the ego's centre the predictor sees: the region's forward edge, LiDAR x, plus the mount.
    let sight_m = eval_grid.x_max_m + m.x_m;
    let mut writer = RunWriter::create(&a.results, &spec.name, &run_id)?;
    let bar = ProgressBar::new(wanted).with_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} frames {per_sec} eta {eta}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_message(format!("{} seed {seed} {}", spec.name, serde_plain(&a.predictor)));
    // Frames are scored (and the oracle answers) once their 3 s future has been simulated.
    let mut frames: Vec<SceneFrame> = Vec::new();
    let mut points: Vec<Vec<u32>> = Vec::new();
    let mut history: BTreeMap<String, VecDeque<u32>> = BTreeMap::new();
    let mut pictures = Pictures::new(writer.staging(), a.pictures)?;
    let mut picture_points: BTreeMap<usize, Vec<[f64; 2]>> = BTreeMap::new();
    let mut records = Vec::new();
    // Detections made when their frame was simulated (the model's always; a baseline's with --ego yield);
    // `None`: made when the frame is scored.
    let mut early_dets: Vec<Option<Vec<metrics::DetectionRecord>>> = Vec::new();
    let mut times = StageTimes::default();
    let mut ended = false;
    let mut command = EgoCommand::default();
    let mut picture_plans: BTreeMap<usize, (Vec<scene::OrientedBox>, bool)> = BTreeMap::new();
    while (records.len() as u64) < wanted {
        if !ended && frames.len() < records.len() + STEPS + 1 {
            let t0 = Instant::now();
            let next = sim.next_frame(&command)?;
            times.traffic.push(t0.elapsed().as_secs_f64());
            match next {
                Some(f) => {
                    let t1 = Instant::now();
                    let sweep = cast_sweep(&profile, frames.last(), &f, &[], seed);
                    times.lidar.push(t1.elapsed().as_secs_f64());
                    points.push(points_per_actor(&sweep, f.actors.len()));
                    if pictures.wants(frames.len()) {
                        let w = mount.world_from_lidar(f.ego.pose());
                        let above: Vec<[f64; 2]> = sweep
                            .points
                            .iter()
                            .filter(|p| f64::from(p[2]) + m.z_m > 0.15)
                            .map(|p| w.apply(f64::from(p[0]), f64::from(p[1])))
                            .collect();
                        picture_points.insert(frames.len(), above);
                    }
                    let k = frames.len();
                    let early = if let Some(mp) = model.as_mut() {
                        let before = mp.times;
                        let mut dets = mp.predict(&f, sweep)?;
                        if let Some(tp) = tracks.as_mut() {
                            dets = tp.step(&dets);
                        }
                        times.voxels.push(mp.times.voxels_s - before.voxels_s);
                        times.map.push(mp.times.map_s - before.map_s);
                        times.model.push(mp.times.model_s - before.model_s);
                        Some(dets)
                    } else if a.ego == EgoPolicy::Yield {
                        let t4 = Instant::now();
                        let in_range = in_region(&eval_grid, &mount, &f);
                        let seen: Vec<u32> = points[k].iter().zip(&in_range).map(|(&p, &r)| if r { p } else { 0 }).collect();
                        let dets = match a.predictor.baseline() {
                            Some(Baseline::Oracle) => {
                                let mut ahead = vec![f.clone()];
                                ahead.extend(sim.rollout(STEPS, f.ego.speed)?);
                                predict(Baseline::Oracle, &ahead, 0, &seen)
                            }
                            // Constant velocity reads the frame itself only.
                            Some(b) => predict(b, std::slice::from_ref(&f), 0, &seen),
                            None => Vec::new(),
                        };
                        times.model.push(t4.elapsed().as_secs_f64());
                        Some(dets)
                    } else {
                        None
                    };
                    if a.ego == EgoPolicy::Yield {
                        let t5 = Instant::now();
                        if k == 0 {
                            sim.take_ego_control().context("--ego yield")?;
                        }
                        let path = sim.ego_path()?;
                        let plan = crate::ego_policy::plan(&f.ego, &path, early.as_deref().unwrap_or_default(), sight_m);
                        command = EgoCommand { target_speed_mps: Some(plan.target_speed_mps) };
                        if pictures.wants(k) {
                            picture_plans.insert(k, (plan.boxes, plan.conflict.is_some()));
                        }
                        times.planner.push(t5.elapsed().as_secs_f64());
                    }
                    early_dets.push(early);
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
        let t2 = Instant::now();
        let in_range = in_region(&eval_grid, &mount, &frames[k]);
        let detections = match (early_dets[k].take(), a.predictor.baseline()) {
            (Some(d), _) => d,
            (None, Some(b)) => {
                let seen: Vec<u32> = points[k].iter().zip(&in_range).map(|(&p, &r)| if r { p } else { 0 }).collect();
                predict(b, &frames, k, &seen)
            }
            (None, None) => Vec::new(),
        };
        let mut record = frame_record(&frames, k, &points[k], &in_range, &mut history, detections);
        record.ego.in_junction = junctions.iter().any(|j| crate::geometry::point_in_polygon([record.ego.x, record.ego.y], j));
        times.metrics.push(t2.elapsed().as_secs_f64());
        if let Some(pts) = picture_points.remove(&k) {
            let plan = picture_plans.remove(&k);
            pictures.draw(sim.map(), &frames[k], &record, &pts, plan.as_ref().map(|(b, y)| (b.as_slice(), *y)))?;
        }
        writer.write_frame(&record)?;
        records.push(record);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let cfg = EvalConfig { recall: a.recall, ..EvalConfig::default() };
    let t3 = Instant::now();
    let report = evaluate(&records, &cfg)?;
    let eval_s = t3.elapsed().as_secs_f64();
    pictures.finish()?;
    if a.pictures > 0 {
        for (name, png) in crate::cmd_eval::plots(&records, &report, &cfg)? {
            std::fs::write(writer.staging().join(name), png).with_context(|| format!("writing {name}"))?;
        }
    }
    let mut run = serde_json::json!({
        "scenario": spec.name, "scenario_dir": spec.dir, "seed": seed, "predictor": a.predictor,
        "checkpoint": model.as_ref().map(|m| serde_json::json!({"dir": m.dir, "sha256": m.sha256, "iteration": m.iteration, "preset": m.config.preset, "variant": m.config.variant.name()})),
        "grid": model.as_ref().map(|m| m.config.input.clone()),
        "lidar": profile, "frames": records.len(), "recall": a.recall, "ego": a.ego, "backend": model.as_ref().map(|_| compute.name()),
        "crate_version": env!("CARGO_PKG_VERSION"), "git_commit": git_commit(),
    });
    if a.lead_s > 0.0 {
        // Only when used, so that a run without it keeps DESIGN.md's run.json exactly.
        run["lead_s"] = a.lead_s.into();
    }
    let dir = writer.finish(&run, &report)?;
    drop(sim);
    if a.json {
        let summary = serde_json::json!({"run": run, "metrics": report, "stage_ms": times.medians_ms(), "results": dir});
        println!("{}", serde_json::to_string(&summary)?);
    } else {
        print_summary(&spec.name, seed, a.predictor, records.len(), &report);
        times.print(eval_s, records.len());
        println!("results in {}", dir.display());
    }
    Ok(())
}

/// Per-frame seconds of each stage of the loop.
#[derive(Default)]
struct StageTimes {
    traffic: Vec<f64>,
    lidar: Vec<f64>,
    voxels: Vec<f64>,
    map: Vec<f64>,
    model: Vec<f64>,
    planner: Vec<f64>,
    metrics: Vec<f64>,
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    if s.is_empty() { 0.0 } else { s[s.len() / 2] }
}

impl StageTimes {
    /// Median milliseconds per frame of each stage and of the whole frame.
    fn medians_ms(&self) -> serde_json::Value {
        let n = self.traffic.len();
        let whole: Vec<f64> = (0..n).map(|i| [&self.traffic, &self.lidar, &self.voxels, &self.map, &self.model, &self.planner, &self.metrics].iter().map(|v| v.get(i).copied().unwrap_or(0.0)).sum()).collect();
        let m = |v: &[f64]| if v.is_empty() { serde_json::Value::Null } else { serde_json::json!(median(v) * 1e3) };
        serde_json::json!({"traffic": m(&self.traffic), "lidar": m(&self.lidar), "voxels": m(&self.voxels), "map": m(&self.map), "model": m(&self.model), "planner": m(&self.planner), "metrics": m(&self.metrics), "frame": m(&whole)})
    }

    /// The per-stage breakdown: median and mean ms per frame; the evaluation at the end is spread over the frames.
    fn print(&self, eval_s: f64, frames: usize) {
        let n = self.traffic.len();
        let per_frame: Vec<f64> = (0..n)
            .map(|i| [&self.traffic, &self.lidar, &self.voxels, &self.map, &self.model, &self.planner, &self.metrics].iter().map(|v| v.get(i).copied().unwrap_or(0.0)).sum::<f64>())
            .collect();
        println!("  stage times per frame (median / mean ms):");
        for (name, v) in [("traffic", &self.traffic), ("LiDAR", &self.lidar), ("compensation + voxels", &self.voxels), ("map raster", &self.map), ("model (predictor)", &self.model), ("ego planner", &self.planner), ("metrics (records)", &self.metrics)] {
            if !v.is_empty() {
                println!("    {name:<24} {:>8.2} / {:>8.2}", median(v) * 1e3, v.iter().sum::<f64>() / v.len() as f64 * 1e3);
            }
        }
        println!("    {:<24} {:>8.2} total for {frames} frames", "metrics (evaluation)", eval_s * 1e3);
        let whole = median(&per_frame);
        println!("    {:<24} {:>8.2} / {:>8.2}  ({:.2}x real time at 0.1 s per frame)", "whole frame", whole * 1e3, per_frame.iter().sum::<f64>() / n.max(1) as f64 * 1e3, if whole > 0.0 { 0.1 / whole } else { 0.0 });
    }
}

/// Outlines of the junctions where roads cross or merge: those whose connectors (internal lanes `:<id>_<n>_<k>`)
/// come from two or more incoming edges. A plain join of two road pieces is not one.
fn conflict_junctions(map: &scene::MapElements) -> Vec<Vec<scene::Point2>> {
    let mut from_edges: BTreeMap<&str, std::collections::BTreeSet<&str>> = BTreeMap::new();
    for c in &map.connections {
        let Some(via) = c.via.as_deref().and_then(|v| v.strip_prefix(':')) else { continue };
        let mut parts = via.rsplitn(3, '_');
        let (Some(_), Some(_), Some(junction)) = (parts.next(), parts.next(), parts.next()) else { continue };
        let edge = c.from_lane.rsplit_once('_').map_or(c.from_lane.as_str(), |(e, _)| e);
        from_edges.entry(junction).or_default().insert(edge);
    }
    map.junctions.iter().filter(|j| from_edges.get(j.id.as_str()).is_some_and(|e| e.len() >= 2)).map(|j| j.polygon.clone()).collect()
}

/// Whether each actor's centre lies inside `grid` around the ego (current LiDAR frame).
fn in_region(grid: &sensor_sim::BevGrid, mount: &sensor_sim::EgoFromLidar, f: &SceneFrame) -> Vec<bool> {
    let lidar_from_world = mount.world_from_lidar(f.ego.pose()).inverse();
    f.actors
        .iter()
        .map(|a| {
            let [x, y] = lidar_from_world.apply(a.bbox.x, a.bbox.y);
            grid.cell_of(x, y).is_some()
        })
        .collect()
}

fn frame_record(frames: &[SceneFrame], k: usize, points: &[u32], in_range: &[bool], history: &mut BTreeMap<String, VecDeque<u32>>, detections: Vec<metrics::DetectionRecord>) -> FrameRecord {
    let f = &frames[k];
    let actors = f
        .actors
        .iter()
        .zip(points)
        .zip(in_range)
        .map(|((a, &p), &in_range)| {
            let past = history.entry(a.id.clone()).or_default();
            let visible = is_visible(p, past.make_contiguous());
            past.push_front(p);
            past.truncate(PAST_SWEEPS);
            ActorRecord { id: a.id.clone(), bbox: box_record(a), visible, points: p, in_range }
        })
        .collect();
    FrameRecord {
        frame: f.frame,
        t: f.t,
        ego: EgoPose { x: f.ego.x, y: f.ego.y, heading: f.ego.heading, in_junction: false },
        actors,
        detections,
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

/// The run's pictures: every Nth frame as `bev/NNNNNN.png` (1000 px) and as a frame of `scenario.gif` (500 px).
struct Pictures {
    every: u64,
    bev: PathBuf,
    gif: Option<gif::Encoder<std::fs::File>>,
}

const PNG_PX: u32 = 1000;
const GIF_PX: u16 = 500;
const VIEW_M: f64 = 100.0;

impl Pictures {
    fn new(staging: &std::path::Path, every: u64) -> Result<Self> {
        let bev = staging.join("bev");
        if every == 0 {
            return Ok(Self { every, bev, gif: None });
        }
        std::fs::create_dir_all(&bev).with_context(|| format!("creating {}", bev.display()))?;
        let file = std::fs::File::create(staging.join("scenario.gif")).context("creating scenario.gif")?;
        let mut enc = gif::Encoder::new(file, GIF_PX, GIF_PX, &[]).context("starting scenario.gif")?;
        enc.set_repeat(gif::Repeat::Infinite).context("scenario.gif")?;
        Ok(Self { every, bev, gif: Some(enc) })
    }

    fn wants(&self, k: usize) -> bool {
        self.every > 0 && (k as u64).is_multiple_of(self.every)
    }

    fn draw(&mut self, map: &scene::MapElements, frame: &SceneFrame, record: &FrameRecord, points: &[[f64; 2]], ego_plan: Option<(&[scene::OrientedBox], bool)>) -> Result<()> {
        use crate::render::{ForecastEllipse, ForecastOverlay, RenderOptions, render_forecast};
        let detections: Vec<(scene::OrientedBox, Vec<ForecastEllipse>)> = record
            .detections
            .iter()
            .map(|d| {
                let ellipses = d.forecast.iter().map(|s| ForecastEllipse { x: s.mu_x, y: s.mu_y, sigma_x: s.sigma_x, sigma_y: s.sigma_y, rho: s.rho, t: s.t }).collect();
                (d.bbox.to_oriented_box(), ellipses)
            })
            .collect();
        let overlay = ForecastOverlay { points, detections: &detections, ego_plan };
        let opts = |px: u32| RenderOptions { width_px: px, height_px: px, metres_per_px: VIEW_M / f64::from(px), show_ids: false, ..RenderOptions::default() };
        let png = render_forecast(map, frame, &opts(PNG_PX), &overlay)?.encode_png().map_err(|e| anyhow::anyhow!("PNG: {e}"))?;
        std::fs::write(self.bev.join(format!("{:06}.png", frame.frame)), png).context("writing a bev picture")?;
        if let Some(enc) = self.gif.as_mut() {
            let small = render_forecast(map, frame, &opts(u32::from(GIF_PX)), &overlay)?;
            let mut rgba = small.data().to_vec();
            let mut f = gif::Frame::from_rgba_speed(GIF_PX, GIF_PX, &mut rgba, 10);
            f.delay = (self.every * 10).min(u64::from(u16::MAX)) as u16; // hundredths of a second: real time
            enc.write_frame(&f).context("writing scenario.gif")?;
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<()> {
        drop(self.gif.take());
        Ok(())
    }
}
