//! `harness train`: trains the model on a training set made by `harness generate`, checkpointing as it goes.
//!
//! The order of samples is a permutation per epoch drawn from `(seed, epoch)` and every random choice of an
//! iteration from `(seed, iteration)`, so `--resume` continues exactly where an interrupted run stopped. A
//! checkpoint (config.json, model.bpk, optimizer.bpk, state.json, grid.json, loss_curve.png) is written every
//! `--checkpoint-every` iterations, on Ctrl-C or SIGTERM and at the end; validation (the metrics crate's report on the
//! set's `val` split, world frame) every `--val-every` iterations and at the end, into `metrics.json`.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use metrics::{EvalConfig, FrameRecord, evaluate};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use spagnn::checkpoint::{LossPoint, sha256_hex};
use spagnn::train::{TrainError, Trainer};
use spagnn::{Spagnn, SpagnnConfig, Variant};

use crate::model_io::{LoadedSample, TrainSet, frame_record, test_time_turns};
use crate::plot::{Chart, PALETTE, Series, render_chart};

/// `harness train` arguments.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// The training set (made by `harness generate`).
    #[arg(long)]
    data: PathBuf,
    /// More training samples: the train split of another `generate` set on the same grid (any LiDAR profile;
    /// repeatable). Validation stays on --data's val split.
    #[arg(long, value_name = "DIR")]
    extra_data: Vec<PathBuf>,
    /// Model preset: paper, cpu or tiny.
    #[arg(long, default_value = "cpu")]
    preset: String,
    /// Compute backend: flex (default, or `INTERPLAY_BACKEND`); libtorch, cuda, wgpu in builds with those
    /// features.
    #[arg(long)]
    backend: Option<String>,
    /// Second-stage variant: mlp, mlp_rroi, gnn, gnn_global_boxes, gnn_relative_boxes, spagnn, e2e_slstm, e2e_csp, e2e_carnet.
    #[arg(long, default_value = "spagnn")]
    variant: String,
    /// Checkpoint folder (created).
    #[arg(long)]
    out: PathBuf,
    /// Total iterations (a resumed run goes on to this count).
    #[arg(long, default_value_t = 6000)]
    iterations: u64,
    /// Continue the checkpoint in --out.
    #[arg(long)]
    resume: bool,
    /// Validate every N iterations (0: only at the end).
    #[arg(long, default_value_t = 500)]
    val_every: u64,
    /// Validation frames (from the val split, in 60-frame windows spread over it, starting at labelled frames;
    /// 0: no validation).
    #[arg(long, default_value_t = 120)]
    val_frames: usize,
    /// Checkpoint every N iterations.
    #[arg(long, default_value_t = 200)]
    checkpoint_every: u64,
    /// Seed (initialization, data order, scheduled sampling).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Samples per iteration (default: the preset's).
    #[arg(long)]
    batch_size: Option<usize>,
    /// Adam learning rate per sample (lr = this x batch size; default: the preset's).
    #[arg(long)]
    base_lr: Option<f64>,
    /// Start from this checkpoint's backbone and header (same preset and input; any variant), and take its
    /// `config.json` detect section (NMS, voting, test-time turns): the ablations on one shared detector.
    #[arg(long, value_name = "DIR")]
    init_backbone: Option<PathBuf>,
    /// Train the second stage only: the backbone and header get no gradient (with --init-backbone).
    #[arg(long, requires = "init_backbone")]
    freeze_backbone: bool,
    /// Iterations at which scheduled sampling drops to 0.7 and 0.3 ground-truth boxes, as "A,B".
    #[arg(long)]
    schedule: Option<String>,
    /// Fraction of the training samples without any labelled actor that are kept (they teach only negatives;
    /// the others are skipped to spend the iterations where the actors are).
    #[arg(long, default_value_t = 0.2)]
    empty_fraction: f64,
    /// Validate on these sample ids (a file, one per line) instead of the val split.
    #[arg(long)]
    val_ids: Option<PathBuf>,
    /// Train only on these sample ids (a file, one per line), e.g. for overfitting tests.
    #[arg(long)]
    only: Option<PathBuf>,
    /// Global rotation augmentation: each training sample's scene (points, map, targets) turned by an angle
    /// drawn uniformly from [-D, D] degrees, from `(seed, iteration, position in the batch)` (so `--resume`
    /// draws the same). 0: off. Our maps are mostly axis-aligned, so without it the detector sees few headings
    /// off the axes (45 is PointPillars' range and covers every heading modulo 90 degrees).
    #[arg(long, default_value_t = 0.0, value_name = "D")]
    turn_deg: f64,
    /// The share of training samples that --turn-deg turns (the rest are seen as recorded), drawn per sample
    /// from the same generator. 1: every sample.
    #[arg(long, default_value_t = 1.0, value_name = "F")]
    turn_fraction: f64,
    /// Weights of the three loss terms, as "CLS,BOX,NLL" (default: the preset's 1,1,1). With --resume they
    /// change from that iteration on (saved in config.json with the next checkpoint, like --base-lr).
    #[arg(long, value_name = "C,R,N")]
    loss_weights: Option<String>,
    /// A fresh run's LiDAR stream also reads the free-space channel (which cells the newest sweep saw through;
    /// not in the paper). To add it to a trained checkpoint, use `add-free-space`.
    #[arg(long)]
    free_space: bool,
    /// A fresh run's LiDAR stream also reads the three sensor-ray channels (not in the paper). To add them to a
    /// trained checkpoint, use `add-rays`.
    #[arg(long)]
    sensor_rays: bool,
}

/// `--loss-weights C,R,N`: three finite, non-negative numbers, not all zero.
fn parse_loss_weights(s: &str) -> Result<[f32; 3]> {
    let v: Vec<f32> = s.split(',').map(|x| x.trim().parse::<f32>()).collect::<Result<_, _>>().with_context(|| format!("--loss-weights {s}: expected three numbers CLS,BOX,NLL"))?;
    let [c, r, n] = v[..] else { bail!("--loss-weights {s}: expected three numbers CLS,BOX,NLL, got {}", v.len()) };
    if [c, r, n].iter().any(|w| !w.is_finite() || *w < 0.0) || c + r + n == 0.0 {
        bail!("--loss-weights {s}: each weight must be a finite number >= 0, and not all 0");
    }
    Ok([c, r, n])
}

/// `harness validate` arguments.
#[derive(Args, Debug)]
pub struct ValidateArgs {
    /// The checkpoint folder (made by `harness train`); or `--baseline`.
    #[arg(long, required_unless_present = "baseline")]
    checkpoint: Option<PathBuf>,
    /// A `generate` set on the checkpoint's grid (any LiDAR: a 64-beam model on a 32-beam set is fine).
    #[arg(long)]
    data: PathBuf,
    /// Frames of the val split, in 60-frame windows spread over it (as `train` validates).
    #[arg(long, default_value_t = 240)]
    val_frames: usize,
    /// Score these sample ids (a file, one per line) instead of the val split.
    #[arg(long)]
    val_ids: Option<PathBuf>,
    /// Output folder (created): `frames.jsonl`, `metrics.json` and its plots, `validation.json` (provenance),
    /// `detection_by_points.json`, `box_errors.json`, `detection_by_sequence.json`, `forecast_by_speed.json` and
    /// `l2_by_speed.png`.
    #[arg(long)]
    out: PathBuf,
    /// Compute backend (as `train`).
    #[arg(long)]
    backend: Option<String>,
    /// Give the second stage the ground-truth boxes instead of the detector's (each a detection of score 1):
    /// the forecaster alone, without the detector's misses, false positives and box errors. Detection AP is
    /// then 1 by construction; the forecasts and collisions are the model's own.
    #[arg(long)]
    oracle_boxes: bool,
    /// Score a baseline instead of a checkpoint, on the same ground-truth boxes as `--oracle-boxes` (so that
    /// `harness compare` pairs it with a model's `--oracle-boxes` run): `const-velocity` moves each box along its
    /// heading at its true speed, `oracle` takes its true future. Named as what they are, measured beside the
    /// model.
    #[arg(long, value_enum, conflicts_with_all = ["checkpoint", "oracle_boxes", "backend"])]
    baseline: Option<TruthBaseline>,
}

/// `validate --baseline`: the predictors that need no model, on a training set's ground truth.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TruthBaseline {
    /// Straight-line future at the true speed along the heading.
    ConstVelocity,
    /// The true future.
    Oracle,
}

impl TruthBaseline {
    fn baseline(self) -> crate::predictors::Baseline {
        match self {
            TruthBaseline::ConstVelocity => crate::predictors::Baseline::ConstVelocity,
            TruthBaseline::Oracle => crate::predictors::Baseline::Oracle,
        }
    }

    fn name(self) -> &'static str {
        match self {
            TruthBaseline::ConstVelocity => "const-velocity",
            TruthBaseline::Oracle => "oracle",
        }
    }
}

/// `harness validate`: scores a checkpoint on a training set's held-out frames, as `train` validates.
pub fn validate_checkpoint(a: &ValidateArgs) -> Result<()> {
    if a.val_frames == 0 {
        bail!("--val-frames 0: nothing to score");
    }
    // A finished validation (its provenance is written last) is never overwritten, as a run is not.
    if a.out.join("validation.json").exists() || a.out.join("frames.jsonl").exists() {
        bail!("--out {}: holds a validation already; remove it or give another folder", a.out.display());
    }
    if a.out.exists() && !a.out.is_dir() {
        bail!("--out {}: is a file; give a folder", a.out.display());
    }
    let set = TrainSet::open(&a.data)?;
    let ids = match &a.val_ids {
        Some(f) => read_ids(f)?,
        None => validation_ids(&set.ids("val").unwrap_or_default(), a.val_frames, |id| has_labels(&a.data, id)),
    };
    if ids.is_empty() {
        bail!("{}: no frames to score (the val split is empty)", a.data.display());
    }
    let (report, scored, provenance) = match (&a.checkpoint, a.baseline) {
        (Some(checkpoint), None) => {
            let (compute, device) = crate::model_io::compute(a.backend.as_deref())?;
            let loaded = spagnn::checkpoint::load(checkpoint, &device, false).with_context(|| format!("loading the checkpoint {}", checkpoint.display()))?;
            loaded.config.check_input(&set.input).with_context(|| format!("checkpoint {} on {}", checkpoint.display(), a.data.display()))?;
            eprintln!("validate: {} on {} val frames of {} ({compute} backend)", checkpoint.display(), ids.len(), a.data.display());
            let boxes = if a.oracle_boxes { Boxes::Oracle } else { Boxes::Detected };
            if a.oracle_boxes {
                eprintln!("validate: --oracle-boxes: the second stage reads the ground-truth boxes, not the detections");
            }
            let (report, scored) = validate_detailed(&loaded.model, &loaded.config, &set, &ids, boxes, &device)?;
            (report, scored, serde_json::json!({"checkpoint": checkpoint.display().to_string(), "model_sha256": loaded.model_sha256, "oracle_boxes": a.oracle_boxes}))
        }
        (None, Some(b)) => {
            eprintln!("validate: the {} baseline on the ground-truth boxes of {} val frames of {}", b.name(), ids.len(), a.data.display());
            let (report, scored) = score_frames(&set, &ids, |_, s| Ok(crate::predictors::predict_targets(b.baseline(), &s.sample.actors)))?;
            (report, scored, serde_json::json!({"baseline": b.name(), "oracle_boxes": true}))
        }
        // clap requires one and refuses both.
        _ => bail!("say --checkpoint DIR or --baseline const-velocity|oracle"),
    };
    let frames: Vec<FrameRecord> = scored.iter().map(|s| s.record.clone()).collect();
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let mut jsonl = Vec::new();
    for f in &frames {
        serde_json::to_writer(&mut jsonl, f)?;
        jsonl.push(b'\n');
    }
    let frames_path = a.out.join("frames.jsonl");
    spagnn::checkpoint::write_atomic(&frames_path, &jsonl)?;
    // The report printed below is the one written: scored once, by validate() with train's configuration.
    crate::cmd_eval::write_report(&frames, &report, &EvalConfig::default(), &a.out.join("metrics.json"), true)?;
    let mut provenance = provenance;
    for (k, v) in [
        ("data", serde_json::json!(a.data.display().to_string())),
        ("data_manifest_sha256", serde_json::json!(file_sha256(&a.data.join("manifest.json"))?)),
        ("validation_frames", serde_json::json!(ids.len())),
        ("first_id", serde_json::json!(ids.first())),
        ("last_id", serde_json::json!(ids.last())),
    ] {
        provenance[k] = v;
    }
    spagnn::checkpoint::write_atomic(&a.out.join("validation.json"), &crate::results::to_json(&provenance)?)?;
    let buckets = metrics::detection_by_points(&frames, &metrics::POINTS_BUCKETS);
    spagnn::checkpoint::write_atomic(&a.out.join("detection_by_points.json"), &crate::results::to_json(&buckets)?)?;
    println!("{}", points_table(&buckets));
    println!("{}", write_box_errors(&frames, &report, &a.out)?);
    println!("{}", crate::cmd_eval::write_by_speed(&frames, &report, &a.out, metrics::CV_LAG_S)?);
    let by_sequence = detection_by_sequence(&scored);
    spagnn::checkpoint::write_atomic(&a.out.join("detection_by_sequence.json"), &crate::results::to_json(&by_sequence)?)?;
    println!("{}", sequence_table(&by_sequence));
    println!(
        "AP 0.5 {:.3} / 0.7 {:.3}, recall {:.2} at score {:.2}; L2 0/1/3 s {:.0}/{:.0}/{:.0} cm; heading 0/1/3 s {:.1}/{:.1}/{:.1} deg; collisions 0-1/0-3 s {:.1}/{:.1} per mille",
        report.detection.ap.iou_0_5,
        report.detection.ap.iou_0_7,
        report.operating_point.achieved_recall,
        report.operating_point.score_threshold,
        report.forecast.l2_cm.at_0s,
        report.forecast.l2_cm.at_1s,
        report.forecast.l2_cm.at_3s,
        report.forecast.heading_deg.at_0s,
        report.forecast.heading_deg.at_1s,
        report.forecast.heading_deg.at_3s,
        report.collision_permille.within_1s,
        report.collision_permille.within_3s,
    );
    Ok(())
}

/// `harness average`: the mean weights of checkpoints along one run.
#[derive(Args)]
pub struct AverageArgs {
    /// A checkpoint folder (repeat: two or more, one configuration and training set, e.g. snapshots of one run
    /// taken every N iterations at a low learning rate).
    #[arg(long = "checkpoint", required = true)]
    checkpoints: Vec<PathBuf>,
    /// Output folder (new): config.json, model.bpk, state.json (the latest checkpoint's, with this command
    /// added), grid.json, loss_curve.png; no optimizer state.
    #[arg(long)]
    out: PathBuf,
}

/// `harness average`: Polyak averaging of checkpoints; the result loads as any checkpoint (`--resume`
/// continues from it with a fresh Adam state).
pub fn average(a: &AverageArgs) -> Result<()> {
    let command = command_line();
    for d in &a.checkpoints {
        if !d.join(spagnn::checkpoint::STATE_FILE).is_file() {
            bail!("--checkpoint {}: not a checkpoint folder (no {})", d.display(), spagnn::checkpoint::STATE_FILE);
        }
    }
    let grids: Vec<Option<Vec<u8>>> = a.checkpoints.iter().map(|d| std::fs::read(d.join("grid.json")).ok()).collect();
    if let Some(k) = grids.iter().position(|g| g != &grids[0]) {
        bail!(
            "{}/grid.json and {}/grid.json differ (or one is missing): the checkpoints were not trained on one grid",
            a.checkpoints[0].display(),
            a.checkpoints[k].display()
        );
    }
    let device = spagnn::Device::flex();
    let state = spagnn::checkpoint::average(&a.checkpoints, &a.out, &device, &command).context("averaging the checkpoints")?;
    if let Some(grid) = &grids[0] {
        spagnn::checkpoint::write_atomic(&a.out.join("grid.json"), grid)?;
    }
    loss_curve(&state.history, &a.out.join("loss_curve.png"))?;
    eprintln!("average: {} checkpoints -> {} (iteration {}, weights sha256 {})", a.checkpoints.len(), a.out.display(), state.iteration, &state.model_sha256[..12]);
    Ok(())
}

/// `harness add-rays`: a checkpoint that also reads the sensor-ray channels.
#[derive(Args)]
pub struct AddRaysArgs {
    /// The checkpoint folder to start from (sensor rays off).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Output folder (new): config.json with `"sensor_rays": true`, model.bpk, state.json (the checkpoint's, with
    /// this command added), grid.json, loss_curve.png; no optimizer state.
    #[arg(long)]
    out: PathBuf,
    /// Scale of the ray channels (`sensor_ray_gain`, in (0, 1000]): a gain g acts as a g-times higher learning
    /// rate on their new weights alone, for a fine-tune at a low rate.
    #[arg(long, default_value_t = 1.0)]
    gain: f32,
}

/// `harness add-rays`: the checkpoint with the LiDAR stem widened by the three sensor-ray channels, their weights
/// zero, so that it detects and forecasts exactly as before; `train --resume` on the new folder fine-tunes it.
pub fn add_rays(a: &AddRaysArgs) -> Result<()> {
    // The flags' rules in the flags' words (the configuration check would say config.json).
    if !(a.gain.is_finite() && a.gain > 0.0 && a.gain <= 1000.0) {
        bail!("--gain {}: expected a number in (0, 1000]", a.gain);
    }
    let command = command_line();
    let device = spagnn::Device::flex();
    let state = spagnn::checkpoint::add_sensor_rays(&a.checkpoint, &a.out, a.gain, &device, &command).context("adding the sensor-ray channels")?;
    finish_widened("add-rays", &a.checkpoint, &a.out, &state, "3 more channels")
}

/// The rest of a widened checkpoint folder (`add-rays`, `add-free-space`): the source's grid.json and the loss
/// curve; then one line saying what was done.
fn finish_widened(what: &str, from: &Path, out: &Path, state: &spagnn::checkpoint::TrainState, reads: &str) -> Result<()> {
    if let Ok(grid) = std::fs::read(from.join("grid.json")) {
        spagnn::checkpoint::write_atomic(&out.join("grid.json"), &grid)?;
    }
    loss_curve(&state.history, &out.join("loss_curve.png"))?;
    eprintln!("{what}: {} -> {} (iteration {}, weights sha256 {}): the LiDAR stem reads {reads}, with zero weights", from.display(), out.display(), state.iteration, &state.model_sha256[..12]);
    Ok(())
}

/// `harness add-refiner`: a checkpoint with a box refiner to train.
#[derive(Args)]
pub struct AddRefinerArgs {
    /// The checkpoint folder to start from (no refiner).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Output folder (new), as `add-rays` writes it, with `"refine"` and `"train": {"refine_only": true}` in
    /// config.json.
    #[arg(long)]
    out: PathBuf,
    /// Metres of the window ahead of and behind each box centre.
    #[arg(long, default_value_t = spagnn::config::RefineConfig::default().half_length_m, allow_negative_numbers = true)]
    half_length_m: f32,
    /// Metres of the window to each side.
    #[arg(long, default_value_t = spagnn::config::RefineConfig::default().half_width_m, allow_negative_numbers = true)]
    half_width_m: f32,
    /// Training: only detections scoring at least this learn.
    #[arg(long, default_value_t = spagnn::config::RefineConfig::default().min_score)]
    min_score: f32,
    /// Training: a detection learns toward the true box it overlaps most at a rotated IoU of at least this.
    #[arg(long, default_value_t = spagnn::config::RefineConfig::default().match_iou)]
    match_iou: f64,
    /// Seed of the refiner's initial weights.
    #[arg(long, default_value_t = 0)]
    seed: u64,
}

/// `harness add-refiner`: the checkpoint with a box refiner whose last layer is zero (the same detections and
/// forecasts as before); `train --resume` on the new folder trains the refiner alone.
pub fn add_refiner(a: &AddRefinerArgs) -> Result<()> {
    for (flag, v) in [("--half-length-m", a.half_length_m), ("--half-width-m", a.half_width_m)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{flag} {v}: expected metres > 0");
        }
    }
    if !(a.match_iou > 0.0 && a.match_iou <= 1.0) {
        bail!("--match-iou {}: expected an IoU in (0, 1]", a.match_iou);
    }
    if !(a.min_score >= 0.0 && a.min_score < 1.0) {
        bail!("--min-score {}: expected a score in [0, 1)", a.min_score);
    }
    let command = command_line();
    let refine = spagnn::config::RefineConfig { half_length_m: a.half_length_m, half_width_m: a.half_width_m, min_score: a.min_score, match_iou: a.match_iou, ..Default::default() };
    let device = spagnn::Device::flex();
    let state = spagnn::checkpoint::add_refiner(&a.checkpoint, &a.out, refine, a.seed, &device, &command).context("adding the box refiner")?;
    if let Ok(grid) = std::fs::read(a.checkpoint.join("grid.json")) {
        spagnn::checkpoint::write_atomic(&a.out.join("grid.json"), &grid)?;
    }
    loss_curve(&state.history, &a.out.join("loss_curve.png"))?;
    eprintln!("add-refiner: {} -> {} (iteration {}, weights sha256 {}): a box refiner with a zero last layer; `train --resume --out {}` trains it alone", a.checkpoint.display(), a.out.display(), state.iteration, &state.model_sha256[..12], a.out.display());
    Ok(())
}

/// `harness add-free-space`: a checkpoint that also reads the free-space channel.
#[derive(Args)]
pub struct AddFreeSpaceArgs {
    /// The checkpoint folder to start from (free space off).
    #[arg(long)]
    checkpoint: PathBuf,
    /// Output folder (new), as `add-rays` writes it, with `"free_space"` in config.json.
    #[arg(long)]
    out: PathBuf,
    /// Azimuth bins of the visibility test over the full turn.
    #[arg(long, default_value_t = spagnn::config::FreeSpaceConfig::DEFAULT_BINS)]
    azimuth_bins: usize,
    /// Height slices of the newest sweep (its occupancy channels); default: the checkpoint's grid.json.
    #[arg(long)]
    slices: Option<usize>,
}

/// `harness add-free-space`: the checkpoint with the LiDAR stem widened by the free-space channel, its weights
/// zero (the same detections and forecasts as before); `train --resume` on the new folder fine-tunes it.
pub fn add_free_space(a: &AddFreeSpaceArgs) -> Result<()> {
    if !(8..=65536).contains(&a.azimuth_bins) {
        bail!("--azimuth-bins {}: expected 8 to 65536 bins", a.azimuth_bins);
    }
    let command = command_line();
    let slices = checkpoint_slices(&a.checkpoint, a.slices)?;
    let fs = spagnn::config::FreeSpaceConfig { azimuth_bins: a.azimuth_bins, ..spagnn::config::FreeSpaceConfig::for_slices(slices) };
    let device = spagnn::Device::flex();
    let state = spagnn::checkpoint::add_free_space(&a.checkpoint, &a.out, fs, &device, &command).context("adding the free-space channel")?;
    let reads = format!("the free-space map of the newest sweep's {slices} height slices ({} azimuth bins)", a.azimuth_bins);
    finish_widened("add-free-space", &a.checkpoint, &a.out, &state, &reads)
}

/// The height slices of one sweep: `slices` when given, else the checkpoint's `grid.json`.
fn checkpoint_slices(checkpoint: &Path, slices: Option<usize>) -> Result<usize> {
    if !checkpoint.is_dir() {
        bail!("{}: no such checkpoint folder", checkpoint.display());
    }
    if let Some(s) = slices {
        return Ok(s);
    }
    let path = checkpoint.join("grid.json");
    match std::fs::read(&path) {
        Ok(bytes) => Ok(serde_json::from_slice::<sensor_sim::BevGrid>(&bytes).with_context(|| format!("{}: not a grid", path.display()))?.nz()),
        Err(_) => bail!("{} has no grid.json: say one sweep's height slices with --slices", checkpoint.display()),
    }
}

/// `harness weights`: how a checkpoint's first layer reads each input channel.
#[derive(Args)]
pub struct WeightsArgs {
    /// The checkpoint folder.
    #[arg(long)]
    checkpoint: PathBuf,
    /// Height slices of one sweep; default: the checkpoint's grid.json.
    #[arg(long)]
    slices: Option<usize>,
    /// One JSON object on stdout instead of the table.
    #[arg(long)]
    json: bool,
}

/// `harness weights`: the LiDAR stem's mean absolute weight per input channel, by sweep (newest first), free space
/// and sensor rays ([`spagnn::weights`]): whether a trained network reads an added channel, and how much it reads
/// each sweep of the history.
pub fn weights(a: &WeightsArgs) -> Result<()> {
    if !a.checkpoint.join(spagnn::checkpoint::STATE_FILE).is_file() {
        bail!("{}: not a checkpoint folder (no {})", a.checkpoint.display(), spagnn::checkpoint::STATE_FILE);
    }
    let slices = checkpoint_slices(&a.checkpoint, a.slices)?;
    let device = spagnn::Device::flex();
    let loaded = spagnn::checkpoint::load(&a.checkpoint, &device, false).with_context(|| format!("loading the checkpoint {}", a.checkpoint.display()))?;
    let groups = spagnn::weights::lidar_stem_inputs(&loaded.config, &loaded.model, slices).map_err(|e| anyhow::anyhow!("{}: {e}", a.checkpoint.display()))?;
    let [outputs, inputs, kh, kw] = loaded.model.lidar_stem_kernel().dims();
    if a.json {
        let v = serde_json::json!({
            "checkpoint": a.checkpoint.display().to_string(),
            "iteration": loaded.state.iteration,
            "model_sha256": loaded.model_sha256,
            "lidar_stem": {"outputs": outputs, "inputs": inputs, "kernel": [kh, kw], "groups": groups},
        });
        println!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(());
    }
    println!(
        "{} ({} {}, iteration {}, weights sha256 {})",
        a.checkpoint.display(),
        loaded.config.preset,
        loaded.config.variant.name(),
        loaded.state.iteration,
        &loaded.model_sha256[..12]
    );
    println!("LiDAR stem: {outputs} outputs x {inputs} inputs x {kh} x {kw}; mean |weight| of each input channel over its outputs and taps");
    println!("{:<18} {:>9} {:>9}  per channel", "input", "channels", "mean");
    for g in &groups {
        let name = match g.sweep {
            // The newest sweep is "0.0 s", not "-0.0 s".
            Some(t) => format!("{} ({:.1} s)", g.name, if t == 0 { 0.0 } else { -(t as f64) * scene::FRAME_DT_S }),
            None => g.name.clone(),
        };
        let span = if g.mean_abs.len() == 1 { g.first.to_string() } else { format!("{}-{}", g.first, g.first + g.mean_abs.len() - 1) };
        let each: Vec<String> = g.mean_abs.iter().map(|w| format!("{w:.4}")).collect();
        println!("{name:<18} {span:>9} {:>9.4}  {}", g.mean(), each.join(" "));
    }
    Ok(())
}

/// This process's command line as `state.json` records it (`harness ...`).
fn command_line() -> String {
    std::iter::once("harness".to_string()).chain(std::env::args().skip(1)).collect::<Vec<_>>().join(" ")
}

/// The by-points buckets as a Markdown table.
fn points_table(buckets: &[metrics::PointsBucket]) -> String {
    let cell = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into());
    let mut t = String::from("| LiDAR points on the actor | ground truth | AP 0.5 | AP 0.7 | highest recall (IoU 0.5) |\n|---|---|---|---|---|\n");
    for b in buckets {
        let range = match b.points_below {
            Some(h) => format!("{}-{}", b.points_from, h - 1),
            None => format!("{}+", b.points_from),
        };
        t.push_str(&format!("| {range} | {} | {} | {} | {} |\n", b.num_gt, cell(b.ap_0_5), cell(b.ap_0_7), cell(b.max_recall_0_5)));
    }
    t
}

/// Writes `box_errors.json` into `dir`: the box errors of the actors found by the detections `report`'s operating
/// point keeps, and by those scoring >= 0.5 ([`metrics::box_errors`]). Returns its two tables in Markdown: the
/// errors, and the well-seen actors by motion at score >= 0.5.
pub fn write_box_errors(frames: &[metrics::FrameRecord], report: &metrics::MetricsReport, dir: &Path) -> Result<String> {
    let errors: Vec<metrics::BoxErrors> = [report.operating_point.score_threshold, 0.5].iter().map(|&s| metrics::box_errors(frames, s)).collect();
    let path = dir.join("box_errors.json");
    spagnn::checkpoint::write_atomic(&path, &crate::results::to_json(&errors)?)?;
    eprintln!("wrote {}", path.display());
    Ok(format!("{}\n{}", box_errors_table(&errors), motion_table(&errors[1])))
}

/// [`metrics::BoxErrors::by_motion`] as a Markdown table.
fn motion_table(e: &metrics::BoxErrors) -> String {
    let mut t = format!(
        "| actors with >= {} points, by motion (score >= {:.2}) | heading vs line of sight | overlapped | longitudinal error mean / p10 / median / p90 (m) | IoU >= 0.5 | IoU >= 0.7 |\n|---|---|---|---|---|---|\n",
        metrics::MOTION_MIN_POINTS,
        e.score_threshold
    );
    for g in &e.by_motion {
        let lon = g.longitudinal_m.map(|l| format!("{:+.2} / {:+.2} / {:+.2} / {:+.2}", l.mean, l.p10, l.median, l.p90)).unwrap_or_else(|| "-".into());
        t.push_str(&format!("| {} | {} | {} | {lon} | {:.3} | {:.3} |\n", g.motion, g.sight, g.actors, g.iou_0_5, g.iou_0_7));
    }
    t
}

/// The box errors as a Markdown table, one column per score threshold.
fn box_errors_table(errors: &[metrics::BoxErrors]) -> String {
    let mut t = String::from("| found actors' boxes |");
    for e in errors {
        t.push_str(&format!(" score >= {:.2} |", e.score_threshold));
    }
    t.push_str(&format!("\n|---|{}\n", "---|".repeat(errors.len())));
    let mut row = |name: &str, cell: &dyn Fn(&metrics::BoxErrors) -> String| {
        t.push_str(&format!("| {name} |"));
        for e in errors {
            t.push_str(&format!(" {} |", cell(e)));
        }
        t.push('\n');
    };
    let spread = |s: Option<metrics::Spread>, unit: &str| s.map(|s| format!("{:.2} / {:.2} {unit} (bias {:+.2})", s.median, s.p90, s.mean_signed)).unwrap_or_else(|| "-".into());
    let share = |s: Option<metrics::AtIou07>, f: fn(&metrics::AtIou07) -> f64| s.map(|s| format!("{:.0} % of {}", 100.0 * f(&s), s.found)).unwrap_or_else(|| "-".into());
    row("found (IoU >= 0.5) / ground truth", &|e| format!("{} / {}", e.found, e.num_gt));
    row("longitudinal centre, median / p90", &|e| spread(e.longitudinal_m, "m"));
    row("lateral centre", &|e| spread(e.lateral_m, "m"));
    row("length", &|e| spread(e.length_m, "m"));
    row("width", &|e| spread(e.width_m, "m"));
    row("heading (mod 180)", &|e| spread(e.heading_deg, "deg"));
    row("flipped (> 90 deg)", &|e| e.flipped.to_string());
    row("at IoU 0.7 now", &|e| share(e.all, |s| s.now));
    row("... centre exact", &|e| share(e.all, |s| s.centre_exact));
    row("... longitudinal exact", &|e| share(e.all, |s| s.longitudinal_exact));
    row("... heading exact", &|e| share(e.all, |s| s.heading_exact));
    row("... size exact", &|e| share(e.all, |s| s.size_exact));
    row("axis-aligned at IoU 0.7", &|e| share(e.axis_aligned, |s| s.now));
    row("oblique (> 10 deg off the axes) at IoU 0.7", &|e| share(e.oblique, |s| s.now));
    t
}

/// Whether sample `id` of the set in `data` has at least one labelled actor.
fn has_labels(data: &Path, id: &str) -> bool {
    std::fs::metadata(data.join("labels").join(format!("{id}.txt"))).map(|m| m.len() > 0).unwrap_or(false)
}

/// Sample ids, one per line.
fn read_ids(f: &Path) -> Result<Vec<String>> {
    Ok(std::fs::read_to_string(f).with_context(|| format!("--val-ids {}", f.display()))?.lines().map(str::trim).filter(|l| !l.is_empty()).map(str::to_string).collect())
}

fn file_sha256(path: &Path) -> Result<String> {
    Ok(sha256_hex(&std::fs::read(path).with_context(|| format!("reading {}", path.display()))?))
}

/// The turn of the `k`-th sample of iteration `it`, radians: with probability `fraction`, uniform in
/// [-max_deg, max_deg] degrees, else 0; 0 when `max_deg` is 0. The angle is drawn first and the coin after it,
/// so `fraction` 1 draws what it drew before the coin existed.
pub(crate) fn turn_angle(max_deg: f64, fraction: f64, seed: u64, it: u64, k: usize) -> f64 {
    if max_deg == 0.0 || fraction <= 0.0 {
        return 0.0;
    }
    use rand::Rng;
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x7475_726e_0000_0000 ^ it.wrapping_mul(1024).wrapping_add(k as u64));
    let angle = rng.random_range(-max_deg..=max_deg).to_radians();
    if fraction < 1.0 && rng.random::<f64>() >= fraction {
        return 0.0;
    }
    angle
}

/// Batches read ahead by `train`'s loader thread.
const PREFETCH_BATCHES: usize = 2;

/// Sample indices of iteration `it`: a permutation of all samples per epoch, drawn from `(seed, epoch)`.
fn batch_indices(n: usize, batch: usize, seed: u64, it: u64) -> Vec<usize> {
    let mut out = Vec::with_capacity(batch);
    let mut cache: Option<(u64, Vec<usize>)> = None;
    for k in 0..batch as u64 {
        let pos = it * batch as u64 + k;
        let (epoch, within) = (pos / n as u64, (pos % n as u64) as usize);
        if cache.as_ref().is_none_or(|(e, _)| *e != epoch) {
            let mut perm: Vec<usize> = (0..n).collect();
            perm.shuffle(&mut ChaCha8Rng::seed_from_u64(seed.wrapping_mul(31).wrapping_add(epoch)));
            cache = Some((epoch, perm));
        }
        out.push(cache.as_ref().map(|(_, p)| p[within]).unwrap_or(0));
    }
    out
}

/// Validation frames: windows of 60 consecutive frames (so that 3 s futures are scored), `want` frames in all,
/// starting at labelled frames (`labelled(id)`) spread evenly over the val split, so that validation looks
/// where the actors are (a scenario's first seconds often have none near the ego).
fn validation_ids(all: &[String], want: usize, labelled: impl Fn(&str) -> bool) -> Vec<String> {
    const WINDOW: usize = 60;
    if want == 0 || all.is_empty() {
        return Vec::new();
    }
    if all.len() <= want {
        return all.to_vec();
    }
    let starts: Vec<usize> = (0..all.len().saturating_sub(WINDOW)).filter(|&i| labelled(&all[i])).collect();
    let starts = if starts.is_empty() { vec![0] } else { starts };
    let windows = want.div_ceil(WINDOW);
    let mut out: Vec<String> = Vec::with_capacity(want);
    for w in 0..windows {
        let start = starts[w * starts.len() / windows];
        for id in all[start..].iter().take(WINDOW.min(want - out.len())) {
            if !out.contains(id) {
                out.push(id.clone());
            }
        }
    }
    out
}

/// Runs the model over `ids` and evaluates with the metrics crate (frames of different sequences are put
/// 1000 s apart so that no future crosses a sequence).
pub fn validate(model: &Spagnn, cfg: &SpagnnConfig, set: &TrainSet, ids: &[String], device: &spagnn::Device) -> Result<(metrics::MetricsReport, Vec<FrameRecord>)> {
    let (report, scored) = validate_detailed(model, cfg, set, ids, Boxes::Detected, device)?;
    Ok((report, scored.into_iter().map(|s| s.record).collect()))
}

/// One validation frame as scored, with what the per-sequence breakdown needs besides its record.
pub struct ScoredFrame {
    /// The record the metrics crate scored.
    pub record: FrameRecord,
    /// The sequence it comes from (`4way_stop_s0001`).
    pub sequence: String,
    /// Per actor of the record, whether its whole box lies inside the model's grid (an actor across the
    /// border has part of its points cut off by the voxelizer: its box cannot be read from the input).
    pub whole_in_grid: Vec<bool>,
}

/// Which boxes the second stage reads in [`validate_detailed`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Boxes {
    /// The detector's (as inference).
    Detected,
    /// The sample's ground-truth boxes, each a detection of score 1 (`validate --oracle-boxes`).
    Oracle,
}

/// [`validate`], keeping each frame's sequence and which actors lie wholly inside the grid.
pub fn validate_detailed(model: &Spagnn, cfg: &SpagnnConfig, set: &TrainSet, ids: &[String], boxes: Boxes, device: &spagnn::Device) -> Result<(metrics::MetricsReport, Vec<ScoredFrame>)> {
    score_frames(set, ids, |id, s| {
        Ok(match boxes {
            Boxes::Detected => {
                let turned: Vec<(spagnn::SampleInput, f32)> = test_time_turns(cfg).into_iter().map(|(load, back)| set.load_turned(id, load).map(|t| (t.sample.input, back))).collect::<Result<_>>()?;
                model.infer_views(cfg, &s.sample.input, &turned, device)
            }
            Boxes::Oracle => {
                let truth: Vec<spagnn::BevBox> = s.sample.actors.iter().map(|a| a.bbox).collect();
                model.infer_on_boxes(cfg, &s.sample.input, &truth, device)
            }
        })
    })
}

/// The frames `ids` of `set`, each with the detections and forecasts `forecast` makes of its loaded sample (in
/// the sample's BEV frame), as world-frame records in frame order, and their report.
fn score_frames(set: &TrainSet, ids: &[String], mut forecast: impl FnMut(&str, &LoadedSample) -> Result<Vec<spagnn::DetectionForecast>>) -> Result<(metrics::MetricsReport, Vec<ScoredFrame>)> {
    let mut scored = Vec::with_capacity(ids.len());
    let mut seq_index: Vec<String> = Vec::new();
    for id in ids {
        let s = set.load(id)?;
        let dets = forecast(id, &s)?;
        let mut rec = frame_record(&s, &dets);
        let k = seq_index.iter().position(|q| *q == s.sequence).unwrap_or_else(|| {
            seq_index.push(s.sequence.clone());
            seq_index.len() - 1
        });
        rec.frame += k as u64 * 100_000;
        rec.t = (rec.frame as f64) / 10.0;
        let lidar_from_world = s.world_from_lidar.inverse();
        let whole_in_grid = rec.actors.iter().map(|a| a.bbox.to_oriented_box().corners().iter().all(|&[x, y]| {
            let [lx, ly] = lidar_from_world.apply(x, y);
            set.grid.cell_of(lx, ly).is_some()
        })).collect();
        scored.push(ScoredFrame { record: rec, sequence: s.sequence.clone(), whole_in_grid });
    }
    scored.sort_by_key(|f| f.record.frame);
    let frames: Vec<FrameRecord> = scored.iter().map(|s| s.record.clone()).collect();
    let report = evaluate(&frames, &EvalConfig::default()).context("evaluating the validation frames")?;
    Ok((report, scored))
}

/// Detection AP of one sequence's frames (or of all), on all its evaluated actors and on those wholly inside the grid.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SequenceDetection {
    /// The sequence, or `all`.
    pub sequence: String,
    /// Its validation frames.
    pub frames: usize,
    /// Every evaluated actor (as metrics.json).
    pub all_actors: metrics::SubsetDetection,
    /// Only the actors whose whole box lies inside the grid; those across its border are ignored.
    pub whole_box_in_grid: metrics::SubsetDetection,
}

/// Detection AP per validation sequence, then over all of them.
pub fn detection_by_sequence(scored: &[ScoredFrame]) -> Vec<SequenceDetection> {
    let mut names: Vec<&str> = Vec::new();
    for s in scored {
        if !names.contains(&s.sequence.as_str()) {
            names.push(&s.sequence);
        }
    }
    let row = |name: &str, part: Vec<&ScoredFrame>| {
        let frames: Vec<FrameRecord> = part.iter().map(|s| s.record.clone()).collect();
        // Actor ids are unique within a frame: the flag is found by id.
        let inside = |i: usize, a: &metrics::ActorRecord| part[i].record.actors.iter().zip(&part[i].whole_in_grid).any(|(b, &w)| w && b.id == a.id);
        SequenceDetection { sequence: name.to_string(), frames: frames.len(), all_actors: metrics::detection_where(&frames, |_, _| true), whole_box_in_grid: metrics::detection_where(&frames, inside) }
    };
    let mut rows: Vec<SequenceDetection> = names.iter().map(|&n| row(n, scored.iter().filter(|s| s.sequence == n).collect())).collect();
    rows.push(row("all", scored.iter().collect()));
    rows
}

/// The per-sequence table as Markdown.
fn sequence_table(rows: &[SequenceDetection]) -> String {
    let cell = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into());
    let mut t = String::from("| sequence | frames | ground truth | AP 0.5 | AP 0.7 | whole box in the grid: ground truth | AP 0.5 | AP 0.7 |\n|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let (a, w) = (&r.all_actors, &r.whole_box_in_grid);
        t.push_str(&format!("| {} | {} | {} | {} | {} | {} | {} | {} |\n", r.sequence, r.frames, a.num_gt, cell(a.ap_0_5), cell(a.ap_0_7), w.num_gt, cell(w.ap_0_5), cell(w.ap_0_7)));
    }
    t
}

fn loss_curve(history: &[LossPoint], path: &Path) -> Result<()> {
    let smooth = |f: &dyn Fn(&LossPoint) -> f32| -> Vec<(f64, f64)> {
        let w = (history.len() / 100).max(1);
        history
            .chunks(w)
            .map(|c| (c.last().map(|p| p.iteration).unwrap_or(0) as f64, c.iter().map(|p| f64::from(f(p))).sum::<f64>() / c.len() as f64))
            .collect()
    };
    let series = vec![
        Series { label: "total".into(), points: smooth(&|p| p.total), rgb: PALETTE[5] },
        Series { label: "cls (BCE, mined)".into(), points: smooth(&|p| p.cls), rgb: PALETTE[0] },
        Series { label: "box (smooth L1)".into(), points: smooth(&|p| p.reg), rgb: PALETTE[1] },
        Series { label: "trajectory NLL".into(), points: smooth(&|p| p.nll), rgb: PALETTE[2] },
    ];
    // A refiner's term, where one was trained (its points only: zero before it was added).
    let refined: Vec<LossPoint> = history.iter().filter(|p| p.refine != 0.0).copied().collect();
    let mut series = series;
    if !refined.is_empty() {
        let w = (refined.len() / 100).max(1);
        let points = refined.chunks(w).map(|c| (c.last().map(|p| p.iteration).unwrap_or(0) as f64, c.iter().map(|p| f64::from(p.refine)).sum::<f64>() / c.len() as f64)).collect();
        series.push(Series { label: "box refinement (smooth L1)".into(), points, rgb: PALETTE[3] });
    }
    // The first windows (an untrained model's NLL is in the hundreds) would flatten the rest: the y axis spans
    // the values after the first 5 % of the run.
    let after: Vec<f64> = series.iter().flat_map(|s| s.points.iter().skip(s.points.len() / 20).map(|p| p.1)).filter(|v| v.is_finite()).collect();
    let lo = after.iter().copied().fold(0.0f64, f64::min);
    let hi = after.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let y_range = (hi.is_finite() && hi > lo).then(|| (lo, hi * 1.1));
    let chart = Chart { title: "training loss (mean per window)".into(), x_label: "iteration".into(), y_label: "loss".into(), x_range: None, y_range, series, scatter: false };
    let png = render_chart(&chart).map_err(anyhow::Error::msg)?;
    spagnn::checkpoint::write_atomic(path, &png)?;
    Ok(())
}

/// `harness train`.
pub fn train(a: &TrainArgs) -> Result<()> {
    if !(0.0..=180.0).contains(&a.turn_deg) {
        bail!("--turn-deg {}: must be between 0 and 180 degrees", a.turn_deg);
    }
    if !(0.0..=1.0).contains(&a.turn_fraction) {
        bail!("--turn-fraction {}: must be between 0 and 1", a.turn_fraction);
    }
    if !(0.0..=1.0).contains(&a.empty_fraction) {
        bail!("--empty-fraction {}: must be between 0 and 1", a.empty_fraction);
    }
    if a.out.exists() && !a.out.is_dir() {
        bail!("--out {}: is a file; give a checkpoint folder", a.out.display());
    }
    if a.batch_size == Some(0) {
        bail!("--batch-size 0: expected at least 1 sample an iteration");
    }
    if let Some(lr) = a.base_lr.filter(|lr| !(lr.is_finite() && *lr > 0.0)) {
        bail!("--base-lr {lr}: must be a positive number");
    }
    let loss_weights = a.loss_weights.as_deref().map(parse_loss_weights).transpose()?;
    let set = TrainSet::open(&a.data)?;
    // Every set that gives training samples: --data first, then each --extra-data; a sample is (set, id).
    let mut dirs: Vec<&Path> = vec![a.data.as_path()];
    let mut sets: Vec<TrainSet> = Vec::new();
    for dir in &a.extra_data {
        if let Some(seen) = dirs.iter().find(|d| crate::cmd_record::same_file(d, dir)) {
            bail!("--extra-data {}: the same set as {} given already: its samples would count twice", dir.display(), seen.display());
        }
        let extra = TrainSet::open(dir)?;
        if extra.input != set.input {
            bail!("--extra-data {}: its grid or map channels ({}) differ from --data {}'s ({})", dir.display(), extra.input, a.data.display(), set.input);
        }
        dirs.push(dir);
        sets.push(extra);
    }
    let extra_shas: Vec<String> = a.extra_data.iter().map(|d| file_sha256(&d.join("manifest.json"))).collect::<Result<_>>()?;
    let sets: Vec<&TrainSet> = std::iter::once(&set).chain(sets.iter()).collect();
    let mut train_ids: Vec<(usize, String)> = Vec::new();
    for (k, s) in sets.iter().enumerate() {
        let ids = s.ids("train")?;
        if k > 0 && ids.is_empty() {
            bail!("--extra-data {}: its train split is empty", dirs[k].display());
        }
        train_ids.extend(ids.into_iter().map(|id| (k, id)));
    }
    if let Some(only) = &a.only {
        let text = std::fs::read_to_string(only).with_context(|| format!("--only {}", only.display()))?;
        train_ids = text.lines().map(str::trim).filter(|l| !l.is_empty()).map(|id| (0, id.to_string())).collect();
    }
    if a.only.is_none() && a.empty_fraction < 1.0 {
        let keep_every = if a.empty_fraction <= 0.0 { usize::MAX } else { (1.0 / a.empty_fraction).round().max(1.0) as usize };
        let mut empty_seen = 0usize;
        train_ids.retain(|(k, id)| {
            let labelled = std::fs::metadata(dirs[*k].join("labels").join(format!("{id}.txt"))).map(|m| m.len() > 0).unwrap_or(true);
            if labelled {
                return true;
            }
            empty_seen += 1;
            (empty_seen - 1) % keep_every == 0
        });
    }
    if train_ids.is_empty() {
        bail!("{}: the train split is empty", a.data.display());
    }
    let val_ids = match &a.val_ids {
        Some(f) => read_ids(f)?,
        None => validation_ids(&set.ids("val").unwrap_or_default(), a.val_frames, |id| has_labels(&a.data, id)),
    };
    for id in &val_ids {
        set.check_id(id).with_context(|| format!("--val-ids: {} does not hold every sample named", a.data.display()))?;
    }
    let manifest_sha = file_sha256(&a.data.join("manifest.json"))?;
    let (compute, device) = crate::model_io::compute(a.backend.as_deref())?;
    eprintln!("training on the {compute} backend");
    let command = command_line();
    let has_checkpoint = a.out.join(spagnn::checkpoint::STATE_FILE).is_file();
    let mut trainer = if a.resume && has_checkpoint {
        let t = Trainer::resume(&a.out, &device)?;
        if t.config.preset != a.preset || t.config.variant.name() != a.variant {
            bail!("--resume: {} holds preset {} variant {}, not {} {}", a.out.display(), t.config.preset, t.config.variant.name(), a.preset, a.variant);
        }
        t.config.check_input(&set.input).with_context(|| format!("--resume: {} was trained on another grid than {}", a.out.display(), a.data.display()))?;
        if t.state.data_manifest_sha256 != manifest_sha {
            eprintln!("warning: {} was trained on a training set whose manifest differs from {}", a.out.display(), a.data.display());
        }
        eprintln!("train: resuming {} at iteration {}{}", a.out.display(), t.iteration, if t.fresh_optimizer { " with a fresh Adam state (the checkpoint holds weights only)" } else { "" });
        if (a.free_space && t.config.free_space.is_none()) || (a.sensor_rays && !t.config.sensor_rays) {
            bail!("--resume: {} was trained without {}: widen it first with `harness {}`", a.out.display(), if a.free_space { "free space" } else { "sensor rays" }, if a.free_space { "add-free-space" } else { "add-rays" });
        }
        if a.iterations < t.iteration {
            bail!("--iterations {}: {} is at iteration {} already (--iterations is the total to reach)", a.iterations, a.out.display(), t.iteration);
        }
        let mut t = t;
        // Provenance: every manifest this checkpoint has trained on is in state.json. A resume on another
        // `--data` than the first records that set's manifest beside the extra sets'.
        for sha in std::iter::once(&manifest_sha).chain(&extra_shas) {
            if *sha == t.state.data_manifest_sha256 {
                continue;
            }
            if !t.state.extra_data_manifest_sha256.contains(sha) {
                t.state.extra_data_manifest_sha256.push(sha.clone());
            }
        }
        // The provenance: every command that trained this checkpoint, one per line.
        if t.state.command.lines().last() != Some(command.as_str()) {
            t.state.command = if t.state.command.is_empty() { command.clone() } else { format!("{}\n{command}", t.state.command) };
        }
        if let Some(lr) = a.base_lr {
            // A step decay: the new rate is saved in config.json with the next checkpoint, so a later resume
            // keeps it; the command that changed it is recorded in state.json's `command`.
            eprintln!("train: base learning rate {:.3e} -> {lr:.3e} from iteration {}", t.config.train.base_lr, t.iteration);
            t.config.train.base_lr = lr;
            t.config.validate()?;
        }
        if let Some(w) = loss_weights {
            eprintln!("train: loss weights (cls, box, nll) {:?} -> {w:?} from iteration {}", t.config.train.loss_weights, t.iteration);
            t.config.train.loss_weights = w;
        }
        t
    } else {
        if has_checkpoint {
            bail!("{} already holds a checkpoint: pass --resume to continue it, or choose another --out", a.out.display());
        }
        if a.resume {
            eprintln!("train: --resume: no checkpoint in {} yet; starting a fresh run", a.out.display());
        }
        let variant = Variant::parse(&a.variant).with_context(|| format!("--variant {}: unknown (mlp, mlp_rroi, gnn, gnn_global_boxes, gnn_relative_boxes, spagnn, e2e_slstm, e2e_csp, e2e_carnet)", a.variant))?;
        let mut cfg = SpagnnConfig::preset(&a.preset, set.input.clone())?;
        cfg.variant = variant;
        cfg.train.seed = a.seed;
        if let Some(b) = a.batch_size {
            cfg.train.batch_size = b;
        }
        if let Some(lr) = a.base_lr {
            cfg.train.base_lr = lr;
        }
        if let Some(s) = &a.schedule {
            let v: Vec<u64> = s.split(',').map(|x| x.trim().parse()).collect::<Result<_, _>>().with_context(|| format!("--schedule {s}: expected A,B"))?;
            let [x, y] = v[..] else { bail!("--schedule {s}: expected two iterations A,B") };
            if y < x {
                bail!("--schedule {s}: the second step (B = {y}) comes before the first (A = {x})");
            }
            cfg.train.schedule_iters = [x, y];
        }
        cfg.train.freeze_backbone = a.freeze_backbone;
        cfg.sensor_rays = a.sensor_rays;
        if a.free_space {
            cfg.free_space = Some(spagnn::config::FreeSpaceConfig::for_slices(set.grid.nz()));
        }
        if let Some(w) = loss_weights {
            cfg.train.loss_weights = w;
        }
        cfg.validate()?;
        let mut t = match &a.init_backbone {
            Some(dir) => Trainer::with_backbone_of(cfg, &device, dir).with_context(|| format!("--init-backbone {}", dir.display()))?,
            None => Trainer::new(cfg, &device),
        };
        t.state.command = command.clone();
        t.state.data_manifest_sha256 = manifest_sha.clone();
        t.state.extra_data_manifest_sha256 = extra_shas.clone();
        t
    };
    let cfg = trainer.config.clone();
    eprintln!(
        "train: preset {} variant {}, {} train samples, {} validation frames, batch {}, lr {:.3e}, iterations {} -> {}, out {}",
        cfg.preset,
        cfg.variant.name(),
        train_ids.len(),
        val_ids.len(),
        cfg.train.batch_size,
        cfg.learning_rate(),
        trainer.iteration,
        a.iterations,
        a.out.display()
    );
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        let _ = ctrlc::set_handler(move || stop.store(true, Ordering::SeqCst));
    }
    let bar = ProgressBar::new(a.iterations).with_style(
        ProgressStyle::with_template("train [{bar:30}] {pos}/{len} {per_sec} eta {eta} {msg}").unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(trainer.iteration);
    let started = Instant::now();
    let start_it = trainer.iteration;
    let mut window: Vec<LossPoint> = Vec::new();
    let grid_json = serde_json::to_vec_pretty(&set.grid)?;
    let save = |trainer: &mut Trainer| -> Result<()> {
        trainer.save(&a.out)?;
        spagnn::checkpoint::write_atomic(&a.out.join(crate::model_predictor::GRID_FILE), &grid_json)?;
        loss_curve(&trainer.state.history, &a.out.join("loss_curve.png"))
    };
    let run_validation = |trainer: &mut Trainer, bar: &ProgressBar| -> Result<()> {
        if val_ids.is_empty() {
            return Ok(());
        }
        let model = trainer.inference_model();
        let (report, _) = validate(&model, &cfg, &set, &val_ids, &device.clone())?;
        let json = serde_json::to_value(&report)?;
        bar.suspend(|| {
            eprintln!(
                "validation at {}: AP 0.5 {:.3} / 0.7 {:.3}, L2 0/1/3 s {:.0}/{:.0}/{:.0} cm, collisions 0-3 s {:.1} per mille",
                trainer.iteration,
                report.detection.ap.iou_0_5,
                report.detection.ap.iou_0_7,
                report.forecast.l2_cm.at_0s,
                report.forecast.l2_cm.at_1s,
                report.forecast.l2_cm.at_3s,
                report.collision_permille.within_3s
            )
        });
        trainer.state.validation.push(serde_json::json!({"iteration": trainer.iteration, "report": json}));
        std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
        spagnn::checkpoint::write_atomic(&a.out.join("metrics.json"), &crate::results::to_json(&serde_json::json!({"iteration": trainer.iteration, "validation_frames": val_ids.len(), "report": json}))?)?;
        Ok(())
    };
    // Iteration `it`'s batch: a pure function of (seed, it), so a loader thread can read and voxelize the next
    // batches while the model trains on this one (the batches, and so the run, are the same bit for bit).
    let batch_for = |it: u64| -> Result<Vec<LoadedSample>> {
        let idx = batch_indices(train_ids.len(), cfg.train.batch_size, cfg.train.seed, it);
        idx.iter().enumerate().map(|(k, &i)| sets[train_ids[i].0].load_turned(&train_ids[i].1, turn_angle(a.turn_deg, a.turn_fraction, cfg.train.seed, it, k))).collect()
    };
    let (first_it, last_it) = (trainer.iteration, a.iterations);
    std::thread::scope(|scope| -> Result<()> {
        let (tx, batches) = std::sync::mpsc::sync_channel::<(u64, Result<Vec<LoadedSample>>)>(PREFETCH_BATCHES);
        let load = &batch_for;
        // The loader stops when the loop below drops `batches` (done, interrupted or failed).
        scope.spawn(move || {
            for it in first_it..last_it {
                if tx.send((it, load(it))).is_err() {
                    break;
                }
            }
        });
        while trainer.iteration < a.iterations {
            if stop.load(Ordering::SeqCst) {
                bar.suspend(|| eprintln!("train: interrupted at iteration {}; saving", trainer.iteration));
                save(&mut trainer)?;
                bail!("interrupted at iteration {}; the checkpoint is saved, continue with --resume", trainer.iteration);
            }
            let (it, loaded) = batches.recv().context("the batch loader stopped")?;
            if it != trainer.iteration {
                bail!("internal: the loader gave iteration {it}'s batch at iteration {}", trainer.iteration);
            }
            let loaded = loaded?;
            let samples: Vec<&spagnn::TrainSample> = loaded.iter().map(|l| &l.sample).collect();
            let (point, _) = match trainer.step(&samples) {
                Ok(p) => p,
                Err(e @ TrainError::NonFinite { .. }) => {
                    bar.abandon();
                    bail!("{e}");
                }
                Err(e) => return Err(e.into()),
            };
            window.push(point);
            if window.len() >= 10 || trainer.iteration == a.iterations {
                let m = |f: fn(&LossPoint) -> f32| window.iter().map(f).sum::<f32>() / window.len() as f32;
                let msg = if cfg.train.refine_only {
                    format!("refinement loss {:.4}", m(|p| p.refine))
                } else {
                    format!("loss {:.3} (cls {:.3} box {:.3} nll {:.2}) p_gt {:.1}", m(|p| p.total), m(|p| p.cls), m(|p| p.reg), m(|p| p.nll), cfg.gt_box_probability(trainer.iteration))
                };
                if !std::io::IsTerminal::is_terminal(&std::io::stderr()) && trainer.iteration % 50 < 10 {
                    // No progress bar in a log file: a line every 50 iterations instead.
                    eprintln!("train: iteration {}/{} {:.2} s/it {msg}", trainer.iteration, a.iterations, started.elapsed().as_secs_f64() / (trainer.iteration - start_it).max(1) as f64);
                }
                bar.set_message(msg);
                window.clear();
            }
            bar.set_position(trainer.iteration);
            if trainer.iteration % a.checkpoint_every.max(1) == 0 {
                save(&mut trainer)?;
            }
            if a.val_every > 0 && trainer.iteration % a.val_every == 0 && trainer.iteration < a.iterations {
                run_validation(&mut trainer, &bar)?;
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    run_validation(&mut trainer, &bar)?;
    save(&mut trainer)?;
    let secs = started.elapsed().as_secs_f64();
    let done = trainer.iteration - start_it;
    eprintln!(
        "train: {} iterations in {:.0} s ({:.2} s per iteration); checkpoint {} (config.json, model.bpk, optimizer.bpk, state.json, grid.json, loss_curve.png{})",
        done,
        secs,
        secs / done.max(1) as f64,
        a.out.display(),
        if val_ids.is_empty() { "" } else { ", metrics.json" }
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use metrics::{ActorRecord, BoxRecord, DetectionRecord, EgoPose};

    fn car(x: f64) -> BoxRecord {
        BoxRecord { x, y: 0.0, heading: 0.0, length: 4.0, width: 2.0 }
    }

    fn scored(frame: u64, sequence: &str, actors: &[(&str, f64, bool)], dets: &[(f64, f64)]) -> ScoredFrame {
        let record = FrameRecord {
            frame,
            t: frame as f64 * 0.1,
            ego: EgoPose { x: 0.0, y: -50.0, heading: 0.0, in_junction: false },
            actors: actors.iter().map(|&(id, x, _)| ActorRecord { id: id.into(), bbox: car(x), visible: true, points: 40, in_range: true }).collect(),
            detections: dets.iter().map(|&(score, x)| DetectionRecord { score, bbox: car(x), gt_id: None, forecast: Vec::new() }).collect(),
        };
        ScoredFrame { record, sequence: sequence.into(), whole_in_grid: actors.iter().map(|a| a.2).collect() }
    }

    #[test]
    fn each_sequence_is_scored_alone_and_border_actors_can_be_left_out() {
        // Sequence a: one actor found exactly. Sequence b: one found exactly, one across the border found 1 m
        // off (IoU 0.6: a true positive at 0.5, a false positive at 0.7) and scored highest.
        let frames = vec![
            scored(0, "a_s0001", &[("x", 0.0, true)], &[(0.9, 0.0)]),
            scored(100_000, "b_s0001", &[("y", 0.0, true), ("z", 20.0, false)], &[(0.7, 0.0), (0.95, 21.0)]),
        ];
        let rows = detection_by_sequence(&frames);
        let names: Vec<&str> = rows.iter().map(|r| r.sequence.as_str()).collect();
        assert_eq!(names, ["a_s0001", "b_s0001", "all"]);
        assert_eq!((rows[0].frames, rows[0].all_actors.num_gt, rows[0].all_actors.ap_0_7), (1, 1, Some(1.0)));
        // b at 0.7: the border actor's detection is a false positive ahead of the true one: AP 0.5 x 0.5.
        assert_eq!((rows[1].all_actors.num_gt, rows[1].all_actors.ap_0_5, rows[1].all_actors.ap_0_7), (2, Some(1.0), Some(0.25)));
        // Without it, at 0.5 its detection falls on an ignored actor; at 0.7 it is still a false positive.
        assert_eq!((rows[1].whole_box_in_grid.num_gt, rows[1].whole_box_in_grid.ap_0_5, rows[1].whole_box_in_grid.ap_0_7), (1, Some(1.0), Some(0.5)));
        // All: the same as the metrics crate on both frames at once.
        let all_frames: Vec<FrameRecord> = frames.iter().map(|s| s.record.clone()).collect();
        assert_eq!(rows[2].all_actors, metrics::detection_where(&all_frames, |_, _| true));
        assert_eq!((rows[2].frames, rows[2].all_actors.num_gt, rows[2].whole_box_in_grid.num_gt), (2, 3, 2));
    }

    #[test]
    fn the_grid_test_reads_the_corners_turned_with_the_heading() {
        let b = BoxRecord { x: 10.0, y: 5.0, heading: std::f64::consts::FRAC_PI_2, length: 4.0, width: 2.0 };
        let c = b.to_oriented_box().corners();
        // Heading +90 deg: the front is +y; the front-left corner is at (x - 1, y + 2).
        assert!((c[0][0] - 9.0).abs() < 1e-12 && (c[0][1] - 7.0).abs() < 1e-12, "{c:?}");
        assert!((c[2][0] - 11.0).abs() < 1e-12 && (c[2][1] - 3.0).abs() < 1e-12, "{c:?}");
    }
}
