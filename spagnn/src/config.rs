//! The model's configuration: one serde struct, written as `config.json` beside every checkpoint, with the
//! `paper` preset (every number of the paper's "Implementation details") and the `cpu` preset (the same
//! structure with sizes scaled down for two CPU cores), plus `tiny` for tests.
//!
//! The input geometry (BEV channels, extent, cell size) is part of the configuration: a checkpoint only runs on
//! the grid it was trained on, and [`SpagnnConfig::check_input`] says so in words.

use serde::{Deserialize, Serialize};

pub use crate::free_space::FreeSpaceConfig;
use crate::free_space::FREE_SPACE_CHANNELS;

/// Future steps forecast: 0.1 s ... 3.0 s.
pub const FUTURE_STEPS: usize = 30;
/// Seconds between forecast steps.
pub const STEP_S: f32 = 0.1;
/// Sensor-ray channels ([`sensor_ray_channels`]).
pub const SENSOR_RAY_CHANNELS: usize = 3;

fn unit_gain() -> f32 {
    1.0
}

fn is_unit_gain(g: &f32) -> bool {
    *g == 1.0
}

/// The sensor-ray channels of `input`'s grid, `[3, ny, nx]` flattened: for each cell centre `(x, y)` of the
/// LiDAR frame (the sensor at the origin), `x / r`, `y / r` (the ray's unit direction; 0 at the origin) and
/// `r / r_max`, with `r` the centre's range and `r_max` the farthest centre's, each times `gain`. Constant for a
/// grid: rotating a scene about the LiDAR (`--turn-deg`, test-time turns) leaves them as they are.
pub fn sensor_ray_channels(input: &InputConfig, gain: f32) -> Vec<f32> {
    let (nx, ny, plane) = (input.nx, input.ny, input.nx * input.ny);
    let centre = |i: usize, min: f32| f64::from(min) + (i as f64 + 0.5) * f64::from(input.voxel_m);
    let mut out = vec![0.0f32; SENSOR_RAY_CHANNELS * plane];
    // The farthest centre is a corner's.
    let far = |n: usize, min: f32| centre(0, min).abs().max(centre(n.saturating_sub(1), min).abs());
    let r_max = far(nx, input.x_min_m).hypot(far(ny, input.y_min_m));
    for iy in 0..ny {
        let y = centre(iy, input.y_min_m);
        for ix in 0..nx {
            let x = centre(ix, input.x_min_m);
            let r = x.hypot(y);
            let k = iy * nx + ix;
            if r > 1e-9 {
                out[k] = (x / r) as f32 * gain;
                out[plane + k] = (y / r) as f32 * gain;
                out[2 * plane + k] = (r / r_max) as f32 * gain;
            }
        }
    }
    out
}

/// The second stage, as in the paper's Table III (ablation study).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Variant {
    /// Feature indexing at the box centre of the header's map, a 2-layer MLP to the output; no RRoI, no GNN.
    Mlp,
    /// Rotated RoI Align + CNN_R + the 2-layer MLP (the GNN's initial output state is the output).
    MlpRroi,
    /// The GNN with messages from the two hidden states only (no spatial awareness).
    Gnn,
    /// The GNN with both boxes in the global (BEV) frame added to the messages.
    GnnGlobalBoxes,
    /// The GNN with the sender's box relative to the receiver's frame.
    GnnRelativeBoxes,
    /// The full model: relative boxes and the sender's output state transformed into the receiver's frame.
    Spagnn,
    /// End-to-end Social LSTM (the paper's appendix): social pooling of LSTM states, unrolled from now.
    E2eSlstm,
    /// End-to-end Convolutional Social Pooling: the social tensor of per-actor features, convolved, an LSTM decoder.
    E2eCsp,
    /// End-to-end CAR-Net: attention over the RRoI features, the per-actor features as the motion context.
    E2eCarnet,
}

impl Variant {
    /// Every variant: Table III's order, then Table I's end-to-end baselines.
    pub const ALL: [Variant; 9] = [
        Variant::Mlp,
        Variant::MlpRroi,
        Variant::Gnn,
        Variant::GnnGlobalBoxes,
        Variant::GnnRelativeBoxes,
        Variant::Spagnn,
        Variant::E2eSlstm,
        Variant::E2eCsp,
        Variant::E2eCarnet,
    ];

    /// The config-file name (`mlp`, `mlp_rroi`, ..., `spagnn`).
    pub fn name(self) -> &'static str {
        match self {
            Variant::Mlp => "mlp",
            Variant::MlpRroi => "mlp_rroi",
            Variant::Gnn => "gnn",
            Variant::GnnGlobalBoxes => "gnn_global_boxes",
            Variant::GnnRelativeBoxes => "gnn_relative_boxes",
            Variant::Spagnn => "spagnn",
            Variant::E2eSlstm => "e2e_slstm",
            Variant::E2eCsp => "e2e_csp",
            Variant::E2eCarnet => "e2e_carnet",
        }
    }

    /// Parses [`Variant::name`].
    pub fn parse(name: &str) -> Option<Variant> {
        Variant::ALL.into_iter().find(|v| v.name() == name)
    }

    /// Whether the second stage runs the GNN.
    pub fn uses_gnn(self) -> bool {
        matches!(self, Variant::Gnn | Variant::GnnGlobalBoxes | Variant::GnnRelativeBoxes | Variant::Spagnn)
    }

    /// Whether the second stage is one of the end-to-end adapted baselines ([`crate::e2e`]).
    pub fn is_e2e(self) -> bool {
        matches!(self, Variant::E2eSlstm | Variant::E2eCsp | Variant::E2eCarnet)
    }
}

/// The BEV input the model was built for (sensor_sim's grid and map raster).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputConfig {
    /// LiDAR occupancy channels: sweeps x height slices.
    pub lidar_channels: usize,
    /// Map raster channels.
    pub map_channels: usize,
    /// Grid columns (x cells).
    pub nx: usize,
    /// Grid rows (y cells).
    pub ny: usize,
    /// x of column 0's outer edge, metres (LiDAR frame).
    pub x_min_m: f32,
    /// y of row 0's outer edge, metres.
    pub y_min_m: f32,
    /// Cell size, metres.
    pub voxel_m: f32,
}

/// "L LiDAR + M map channels on NY x NX cells of V m from (X, Y)": a geometry as the errors that compare two say it.
impl std::fmt::Display for InputConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} LiDAR + {} map channels on {} x {} cells of {} m from ({}, {})", self.lidar_channels, self.map_channels, self.ny, self.nx, self.voxel_m, self.x_min_m, self.y_min_m)
    }
}

/// One stream of the backbone: four residual blocks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StreamConfig {
    /// Convolution layers per residual block.
    pub layers: [usize; 4],
    /// Filters per block.
    pub widths: [usize; 4],
    /// Stride of each block's first convolution.
    pub strides: [usize; 4],
}

/// Detection decoding.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DetectConfig {
    /// Candidates kept by score before NMS (the paper: 200).
    pub top_k: usize,
    /// NMS IoU threshold, BEV rotated IoU (the paper: 0.1).
    pub nms_iou: f64,
    /// Detections below this score are dropped after NMS (inference).
    pub score_threshold: f32,
    /// Mean box length of the anchors, metres (box length = this x exp(regressed)).
    pub anchor_length_m: f32,
    /// Mean box width of the anchors, metres.
    pub anchor_width_m: f32,
    /// Box voting after NMS (inference): each kept box becomes the score-weighted mean of the top-k candidates
    /// whose rotated IoU with it is at least this and whose heading is within 90 deg of it (None: off, as in
    /// the paper). Every positive anchor regresses the whole box, so their mean is less noisy than the best one.
    #[serde(default)]
    pub vote_iou: Option<f64>,
    /// Test-time augmentation (inference): the scene is also seen turned by each of these angles (degrees,
    /// counter-clockwise about the LiDAR origin: the turned sweeps voxelized again and the map raster turned, as
    /// `harness train --turn-deg` turns training scenes). Each view's candidates are turned back and join the
    /// vote that places each of the plain view's detections (see [`crate::detect::fuse`]); what is detected, and
    /// the scores, stay the plain view's. Needs `vote_iou`. Empty: off, as in the paper. Each angle costs one
    /// more voxelization and backbone pass; the second stage reads the plain view's features.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub test_time_turns_deg: Vec<f32>,
}

/// The Rotated RoI region and resolution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RroiRegion {
    /// Metres ahead of the box centre (the paper: 31).
    pub ahead_m: f32,
    /// Metres behind (the paper: 10).
    pub behind_m: f32,
    /// Metres to each side (the paper: 12.5).
    pub half_width_m: f32,
    /// Metres per output pixel (the paper: 1).
    pub pixel_m: f32,
}

/// The largest half length or half width of the refiner's window, metres: past a long bus's half length and
/// then some, and well inside the BEV grid (a bound, so that a mistyped window cannot ask for a crop of
/// terabytes).
pub const REFINE_MAX_HALF_M: f32 = 50.0;

/// Box refinement ([`crate::refine`]; not in the paper).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefineConfig {
    /// Metres of the window ahead of and behind the box centre, along its heading.
    pub half_length_m: f32,
    /// Metres of the window to each side.
    pub half_width_m: f32,
    /// Filters of its convolutions.
    pub width: usize,
    /// Hidden units of its 2-layer MLP.
    pub hidden: usize,
    /// Training: a detection learns a correction toward the true box it overlaps most, at a rotated IoU of at
    /// least this.
    pub match_iou: f64,
    /// Training: only detections scoring at least this learn (the boxes AP at a useful recall is made of; the
    /// low-scored rest, partial views and duplicates, have errors of their own kind).
    #[serde(default = "default_refine_min_score")]
    pub min_score: f32,
}

fn default_refine_min_score() -> f32 {
    0.1
}

impl Default for RefineConfig {
    /// A 12 x 6 m window (a car and its detection error with room), 32 filters, 128 hidden units; detections
    /// scoring >= 0.5 matched at IoU >= 0.5 learn.
    fn default() -> Self {
        Self { half_length_m: 6.0, half_width_m: 3.0, width: 32, hidden: 128, match_iou: 0.5, min_score: 0.5 }
    }
}

/// The relational second stage.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GnnConfig {
    /// Propagation steps K with shared parameters (the paper: 3).
    pub steps: usize,
    /// Filters of CNN_R's three stride-2 convolutions; the last is the hidden state size (the paper: 512).
    pub cnn_r_widths: [usize; 3],
    /// Hidden units of the 2-layer MLPs (initial output, output function O).
    pub mlp_hidden: usize,
    /// Hidden units of the 3-layer edge MLP; its output is the message size.
    pub edge_hidden: usize,
    /// Output size of the 2-layer MLP applied to the transformed output state T_uv(o_u).
    pub state_embed: usize,
}

/// Training settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// Samples per iteration.
    pub batch_size: usize,
    /// Adam's learning rate per sample: lr = base_lr x batch_size (the paper: 1.25e-5).
    pub base_lr: f64,
    /// Iterations at which the probability of feeding ground-truth boxes to the second stage drops.
    pub schedule_iters: [u64; 2],
    /// Probability of ground-truth boxes before, between and after `schedule_iters` (the paper: 1, 0.7, 0.3).
    pub schedule_probs: [f64; 3],
    /// Hard negatives per positive anchor (the paper: 3).
    pub negative_ratio: usize,
    /// Negatives kept in a sample without positives.
    pub min_negatives: usize,
    /// Weights of the three loss terms: classification, box regression, trajectory NLL.
    pub loss_weights: [f32; 3],
    /// Gradient norm clip (None: no clipping).
    pub grad_clip: Option<f32>,
    /// Seed of initialization, sampling and scheduled sampling.
    pub seed: u64,
    /// Train the second stage only: the backbone and header (usually another checkpoint's, see
    /// `Trainer::with_backbone_of`) get no gradient and the detection terms are logged, not optimized.
    #[serde(default)]
    pub freeze_backbone: bool,
    /// Train the box refiner alone ([`crate::refine`]): the backbone, header and second stage get no gradient
    /// and the loss is the refiner's (absent from `config.json`: off).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub refine_only: bool,
}

/// The whole model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpagnnConfig {
    /// Preset it started from (`paper`, `cpu`, `tiny`).
    pub preset: String,
    /// Second-stage variant.
    pub variant: Variant,
    /// The BEV input.
    pub input: InputConfig,
    /// Whether the LiDAR stream also reads the three sensor-ray channels ([`sensor_ray_channels`]): each cell's
    /// unit direction from the LiDAR and its range, fixed maps of the grid that the backbone appends to the
    /// occupancy itself. Not in the paper (absent from `config.json`: off). A convolution is blind to where the
    /// sensor is, so a car seen only by its near face is ambiguous: the rays say which side faces the sensor.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub sensor_rays: bool,
    /// The sensor-ray channels' scale (absent: 1). Under Adam a new input channel's weights move by about the
    /// learning rate a step whatever its scale, so a gain g acts as a g-times higher rate on them alone: a warm
    /// start from a checkpoint without rays, at a fine-tune's low rate, needs g >> 1 for them to be picked up.
    #[serde(default = "unit_gain", skip_serializing_if = "is_unit_gain")]
    pub sensor_ray_gain: f32,
    /// The free-space channel ([`crate::free_space`]): which cells the newest sweep's rays crossed before their
    /// first return, computed by the backbone from the occupancy and appended to it (before the sensor rays). Not
    /// in the paper (absent from `config.json`: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub free_space: Option<FreeSpaceConfig>,
    /// Box refinement of the detections before the second stage ([`crate::refine`]). Not in the paper (absent
    /// from `config.json`: off).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub refine: Option<RefineConfig>,
    /// LiDAR stream (the paper: layers 2, 2, 3, 6; filters 32, 64, 128, 256; strides 1, 2, 2, 2).
    pub lidar_stream: StreamConfig,
    /// Map stream (the paper: layers 2, 2, 3, 3; filters 16, 32, 64, 128; strides 1, 2, 2, 2).
    pub map_stream: StreamConfig,
    /// Stride of each stream's stem convolution, so that the blocks' outputs meet at 4x downsampling (as PIXOR).
    pub stem_stride: usize,
    /// Header CNN_F: convolutions and their filters (the paper: 4 of 256).
    pub header_layers: usize,
    /// Header filters.
    pub header_width: usize,
    /// Detection decoding.
    pub detect: DetectConfig,
    /// Rotated RoI Align region.
    pub rroi: RroiRegion,
    /// Second stage.
    pub gnn: GnnConfig,
    /// Forecast steps (0.1 s apart).
    pub future_steps: usize,
    /// Training.
    pub train: TrainConfig,
}

/// Why a configuration is unusable.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// No preset of that name.
    #[error("unknown preset '{0}' (paper, cpu, tiny)")]
    UnknownPreset(String),
    /// No variant of that name.
    #[error("unknown variant '{0}' (mlp, mlp_rroi, gnn, gnn_global_boxes, gnn_relative_boxes, spagnn)")]
    UnknownVariant(String),
    /// A value out of range.
    #[error("invalid configuration: {0}")]
    Invalid(String),
    /// The input does not match what the model was built for.
    #[error("input mismatch: {0}")]
    Input(String),
}

impl SpagnnConfig {
    /// A preset by name (`paper`, `cpu`, `tiny`) for the given input, variant `spagnn`.
    pub fn preset(name: &str, input: InputConfig) -> Result<Self, ConfigError> {
        match name {
            "paper" => Ok(Self::paper(input)),
            "cpu" => Ok(Self::cpu(input)),
            "tiny" => Ok(Self::tiny(input)),
            other => Err(ConfigError::UnknownPreset(other.to_string())),
        }
    }

    /// Every number of the paper's "Implementation details".
    pub fn paper(input: InputConfig) -> Self {
        Self {
            preset: "paper".into(),
            variant: Variant::Spagnn,
            input,
            sensor_rays: false,
            sensor_ray_gain: 1.0,
            free_space: None,
            refine: None,
            lidar_stream: StreamConfig { layers: [2, 2, 3, 6], widths: [32, 64, 128, 256], strides: [1, 2, 2, 2] },
            map_stream: StreamConfig { layers: [2, 2, 3, 3], widths: [16, 32, 64, 128], strides: [1, 2, 2, 2] },
            stem_stride: 2,
            header_layers: 4,
            header_width: 256,
            detect: DetectConfig { top_k: 200, nms_iou: 0.1, score_threshold: 0.05, anchor_length_m: 4.5, anchor_width_m: 2.0, vote_iou: None, test_time_turns_deg: Vec::new() },
            rroi: RroiRegion { ahead_m: 31.0, behind_m: 10.0, half_width_m: 12.5, pixel_m: 1.0 },
            gnn: GnnConfig { steps: 3, cnn_r_widths: [256, 384, 512], mlp_hidden: 256, edge_hidden: 256, state_embed: 64 },
            future_steps: FUTURE_STEPS,
            train: TrainConfig {
                batch_size: 12,
                base_lr: 1.25e-5,
                schedule_iters: [10_000, 20_000],
                schedule_probs: [1.0, 0.7, 0.3],
                negative_ratio: 3,
                min_negatives: 16,
                loss_weights: [1.0, 1.0, 1.0],
                grad_clip: None,
                seed: 0,
                freeze_backbone: false,
                refine_only: false,
            },
        }
    }

    /// The paper's structure (layer counts, K = 3, GRU, max aggregation, top-200 + NMS 0.1, 3:1 mining,
    /// scheduled sampling 1.0 -> 0.7 -> 0.3) with sizes scaled for two CPU cores: filters halved in the backbone,
    /// the header at 128, RRoI at 2 m per pixel over the same 41 x 25 m region (the cpu grid's 4x-downsampled
    /// cell is 1.6 m, so 1 m pixels would only oversample it), CNN_R to 256 features, batch 2, and the
    /// scheduled-sampling iterations scaled to a budget of about 6000 iterations. The learning rate follows
    /// the paper's rule (base x batch) with a larger base: at the paper's 1.25e-5 a model needs the paper's
    /// ~10^5 iterations, which two cores do not have (see the training note in models/).
    pub fn cpu(input: InputConfig) -> Self {
        let paper = Self::paper(input);
        Self {
            preset: "cpu".into(),
            lidar_stream: StreamConfig { widths: [16, 32, 64, 128], ..paper.lidar_stream.clone() },
            map_stream: StreamConfig { widths: [8, 16, 32, 64], ..paper.map_stream.clone() },
            header_width: 128,
            rroi: RroiRegion { pixel_m: 2.0, ..paper.rroi.clone() },
            gnn: GnnConfig { steps: 3, cnn_r_widths: [128, 192, 256], mlp_hidden: 128, edge_hidden: 128, state_embed: 32 },
            train: TrainConfig { batch_size: 2, base_lr: 2.5e-4, schedule_iters: [1500, 3000], ..paper.train.clone() },
            ..paper
        }
    }

    /// The smallest model of the same structure, for tests: a few filters per layer, one layer per block.
    pub fn tiny(input: InputConfig) -> Self {
        let paper = Self::paper(input);
        Self {
            preset: "tiny".into(),
            lidar_stream: StreamConfig { layers: [1, 1, 1, 1], widths: [8, 8, 16, 16], strides: [1, 2, 2, 2] },
            map_stream: StreamConfig { layers: [1, 1, 1, 1], widths: [4, 4, 8, 8], strides: [1, 2, 2, 2] },
            header_layers: 2,
            header_width: 16,
            rroi: RroiRegion { ahead_m: 12.0, behind_m: 4.0, half_width_m: 4.0, pixel_m: 2.0 },
            gnn: GnnConfig { steps: 3, cnn_r_widths: [16, 16, 32], mlp_hidden: 32, edge_hidden: 32, state_embed: 16 },
            train: TrainConfig { batch_size: 1, base_lr: 2e-3, schedule_iters: [100, 200], ..paper.train.clone() },
            ..paper
        }
    }

    /// Checks every value that would otherwise make a layer fail.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let bad = |m: String| Err(ConfigError::Invalid(m));
        let i = &self.input;
        if i.lidar_channels == 0 || i.nx == 0 || i.ny == 0 {
            return bad(format!("input has {} LiDAR channels on {} x {} cells", i.lidar_channels, i.ny, i.nx));
        }
        if !(i.voxel_m.is_finite() && i.voxel_m > 0.0 && i.x_min_m.is_finite() && i.y_min_m.is_finite()) {
            return bad(format!("input cell {} m at ({}, {})", i.voxel_m, i.x_min_m, i.y_min_m));
        }
        for (name, s) in [("lidar_stream", &self.lidar_stream), ("map_stream", &self.map_stream)] {
            if s.layers.contains(&0) || s.widths.contains(&0) || s.strides.contains(&0) {
                return bad(format!("{name}: layers, widths and strides must be >= 1"));
            }
        }
        if !(self.sensor_ray_gain.is_finite() && self.sensor_ray_gain > 0.0 && self.sensor_ray_gain <= 1000.0) {
            return bad(format!("sensor_ray_gain {} must lie in (0, 1000]", self.sensor_ray_gain));
        }
        if let Some(f) = &self.free_space {
            f.validate(i).map_err(ConfigError::Invalid)?;
        }
        if let Some(r) = &self.refine {
            let positive = |v: f32| v.is_finite() && v > 0.0;
            let window = |v: f32| positive(v) && v >= i.voxel_m && v <= REFINE_MAX_HALF_M;
            if !(window(r.half_length_m) && window(r.half_width_m)) {
                return bad(format!(
                    "refine: window half length {} x half width {} m must each be at least a voxel ({} m) and at most {REFINE_MAX_HALF_M} m",
                    r.half_length_m, r.half_width_m, i.voxel_m
                ));
            }
            if r.width == 0 || r.hidden == 0 {
                return bad(format!("refine: width {} and hidden {} must be >= 1", r.width, r.hidden));
            }
            if !(r.match_iou > 0.0 && r.match_iou <= 1.0) {
                return bad(format!("refine: match_iou {} must lie in (0, 1]", r.match_iou));
            }
            if !(r.min_score >= 0.0 && r.min_score < 1.0) {
                return bad(format!("refine: min_score {} must lie in [0, 1)", r.min_score));
            }
        }
        if self.train.refine_only && self.refine.is_none() {
            return bad("train.refine_only without a refiner (refine)".into());
        }
        if self.stem_stride == 0 || self.header_width == 0 || self.header_layers == 0 {
            return bad("stem_stride, header_layers and header_width must be >= 1".into());
        }
        if let Some(v) = self.detect.vote_iou {
            if !(v > self.detect.nms_iou && v <= 1.0) {
                return bad(format!("detect: vote_iou {v} must lie in (nms_iou {}, 1]", self.detect.nms_iou));
            }
        }
        if let Some(a) = self.detect.test_time_turns_deg.iter().find(|a| !(a.is_finite() && a.abs() <= 180.0)) {
            return bad(format!("detect: test-time turn {a} deg must lie in [-180, 180]"));
        }
        if !self.detect.test_time_turns_deg.is_empty() && self.detect.vote_iou.is_none() {
            return bad("detect: test_time_turns_deg needs vote_iou (the turned views' candidates join the vote)".into());
        }
        if self.detect.top_k == 0 || !(0.0..=1.0).contains(&self.detect.nms_iou) {
            return bad(format!("detect: top_k {} and nms_iou {} (0..1)", self.detect.top_k, self.detect.nms_iou));
        }
        let r = &self.rroi;
        if [r.ahead_m, r.behind_m, r.half_width_m].iter().any(|v| !v.is_finite() || *v < 0.0) || !(r.pixel_m > 0.0) {
            return bad("rroi: extents must be >= 0 and pixel_m > 0".into());
        }
        let g = &self.gnn;
        if g.cnn_r_widths.contains(&0) || g.mlp_hidden == 0 || g.edge_hidden == 0 || g.state_embed == 0 {
            return bad("gnn: every width must be >= 1".into());
        }
        if self.future_steps == 0 {
            return bad("future_steps must be >= 1".into());
        }
        // Upper bounds: a configuration past them is a typo or a corrupt file, and building it would exhaust memory.
        let widths = self.lidar_stream.widths.iter().chain(&self.map_stream.widths).chain(&g.cnn_r_widths).chain([&self.header_width, &g.mlp_hidden, &g.edge_hidden, &g.state_embed]);
        let layers = self.lidar_stream.layers.iter().chain(&self.map_stream.layers).chain([&self.header_layers, &g.steps]);
        let strides = self.lidar_stream.strides.iter().chain(&self.map_stream.strides).chain([&self.stem_stride]);
        let rroi_cells = ((r.ahead_m + r.behind_m) / r.pixel_m) as f64 * (2.0 * r.half_width_m / r.pixel_m) as f64;
        if i.nx > 8192 || i.ny > 8192 || i.lidar_channels > 4096 || i.map_channels > 4096 {
            return bad(format!("input of {} + {} channels on {} x {} cells is past the limits (4096 channels, 8192 cells a side)", i.lidar_channels, i.map_channels, i.ny, i.nx));
        }
        if widths.copied().max().unwrap_or(0) > 8192 || layers.copied().max().unwrap_or(0) > 64 || strides.copied().max().unwrap_or(0) > 16 {
            return bad("a width past 8192, a layer count past 64 or a stride past 16".into());
        }
        if self.detect.top_k > 100_000 || self.future_steps > 1000 || !(rroi_cells <= 1e6) {
            return bad(format!("detect.top_k {} (<= 100000), future_steps {} (<= 1000) or an RRoI of {rroi_cells} cells (<= 1e6)", self.detect.top_k, self.future_steps));
        }
        let t = &self.train;
        // One rule a message, the one broken, in the field's own name.
        if t.batch_size == 0 {
            return bad("train: batch_size 0, expected at least 1".into());
        }
        if !(t.base_lr > 0.0) {
            return bad(format!("train: base_lr {}, expected a number > 0", t.base_lr));
        }
        if let Some(p) = t.schedule_probs.iter().find(|p| !(0.0..=1.0).contains(*p)) {
            return bad(format!("train: schedule_probs holds {p}, expected probabilities in [0, 1]"));
        }
        Ok(())
    }

    /// Refuses an input of another geometry than the model's.
    pub fn check_input(&self, other: &InputConfig) -> Result<(), ConfigError> {
        if &self.input != other {
            return Err(ConfigError::Input(format!(
                "the model was built for {}, the input has {}",
                self.input, other
            )));
        }
        Ok(())
    }

    /// Input channels of the LiDAR stream's stem: the occupancy, then the free-space channel and the sensor-ray
    /// channels when on.
    pub fn lidar_stem_channels(&self) -> usize {
        self.input.lidar_channels + self.free_space_channels() + if self.sensor_rays { SENSOR_RAY_CHANNELS } else { 0 }
    }

    /// Channels the free-space map adds (0 when off).
    pub fn free_space_channels(&self) -> usize {
        if self.free_space.is_some() { FREE_SPACE_CHANNELS } else { 0 }
    }

    /// Learning rate: `base_lr x batch_size` (the paper's rule).
    pub fn learning_rate(&self) -> f64 {
        self.train.base_lr * self.train.batch_size as f64
    }

    /// Probability of feeding ground-truth boxes to the second stage at `iteration`.
    pub fn gt_box_probability(&self, iteration: u64) -> f64 {
        let [a, b] = self.train.schedule_iters;
        let [p0, p1, p2] = self.train.schedule_probs;
        if iteration < a {
            p0
        } else if iteration < b {
            p1
        } else {
            p2
        }
    }

    /// Downsampling of the backbone output (and of the anchors): the stem's stride times the second block's.
    pub fn feature_stride(&self) -> usize {
        self.stem_stride * self.lidar_stream.strides[0] * self.lidar_stream.strides[1]
    }

    /// Size of one feature-map (anchor) cell, metres.
    pub fn feature_cell_m(&self) -> f32 {
        self.input.voxel_m * self.feature_stride() as f32
    }

    /// Feature-map rows and columns for the configured input.
    pub fn feature_size(&self) -> (usize, usize) {
        let s = self.feature_stride();
        (self.input.ny.div_ceil(s), self.input.nx.div_ceil(s))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(crate) fn cpu_input() -> InputConfig {
        InputConfig { lidar_channels: 50, map_channels: 17, nx: 175, ny: 100, x_min_m: -35.0, y_min_m: -20.0, voxel_m: 0.4 }
    }

    #[test]
    fn paper_preset_keeps_the_papers_numbers() {
        let c = SpagnnConfig::paper(cpu_input());
        assert_eq!(c.lidar_stream.layers, [2, 2, 3, 6]);
        assert_eq!(c.lidar_stream.widths, [32, 64, 128, 256]);
        assert_eq!(c.map_stream.layers, [2, 2, 3, 3]);
        assert_eq!(c.map_stream.widths, [16, 32, 64, 128]);
        assert_eq!((c.header_layers, c.header_width), (4, 256));
        assert_eq!((c.detect.top_k, c.detect.nms_iou), (200, 0.1));
        assert_eq!((c.rroi.ahead_m, c.rroi.behind_m, c.rroi.half_width_m, c.rroi.pixel_m), (31.0, 10.0, 12.5, 1.0));
        assert_eq!(c.gnn.steps, 3);
        assert_eq!(c.gnn.cnn_r_widths[2], 512);
        assert_eq!(c.train.negative_ratio, 3);
        assert_eq!(c.train.schedule_probs, [1.0, 0.7, 0.3]);
        assert_eq!(c.train.schedule_iters, [10_000, 20_000]);
        assert!((c.learning_rate() - 1.5e-4).abs() < 1e-12, "12 x 1.25e-5");
        assert_eq!(c.feature_stride(), 4);
        c.validate().unwrap();
    }

    #[test]
    fn cpu_preset_changes_only_sizes() {
        let p = SpagnnConfig::paper(cpu_input());
        let c = SpagnnConfig::cpu(cpu_input());
        assert_eq!(c.lidar_stream.layers, p.lidar_stream.layers);
        assert_eq!(c.map_stream.layers, p.map_stream.layers);
        assert_eq!(c.header_layers, p.header_layers);
        assert_eq!(c.gnn.steps, p.gnn.steps);
        assert_eq!(c.detect, p.detect);
        assert_eq!(c.train.schedule_probs, p.train.schedule_probs);
        assert_eq!(c.train.negative_ratio, p.train.negative_ratio);
        assert_eq!(c.feature_size(), (25, 44));
        c.validate().unwrap();
    }

    #[test]
    fn schedule_and_names() {
        let c = SpagnnConfig::paper(cpu_input());
        assert_eq!(c.gt_box_probability(0), 1.0);
        assert_eq!(c.gt_box_probability(10_000), 0.7);
        assert_eq!(c.gt_box_probability(25_000), 0.3);
        for v in Variant::ALL {
            assert_eq!(Variant::parse(v.name()), Some(v));
            let json = serde_json::to_string(&v).unwrap();
            assert_eq!(json, format!("\"{}\"", v.name()));
        }
        assert!(SpagnnConfig::preset("huge", cpu_input()).is_err());
        let mut other = cpu_input();
        other.nx = 200;
        let err = c.check_input(&other).unwrap_err().to_string();
        assert!(err.contains("175") && err.contains("200"), "{err}");
    }

    #[test]
    fn vote_iou_is_optional_and_checked() {
        let c = SpagnnConfig::cpu(cpu_input());
        assert_eq!(c.detect.vote_iou, None, "the paper decodes without voting");
        // A config.json written before the field existed still loads, with voting off.
        let mut json = serde_json::to_value(&c).unwrap();
        json["detect"].as_object_mut().unwrap().remove("vote_iou");
        let old: SpagnnConfig = serde_json::from_value(json).unwrap();
        assert_eq!(old.detect.vote_iou, None);
        for (v, ok) in [(0.5, true), (1.0, true), (0.1, false), (0.05, false), (1.2, false), (f64::NAN, false)] {
            let mut d = c.clone();
            d.detect.vote_iou = Some(v);
            assert_eq!(d.validate().is_ok(), ok, "vote_iou {v}");
        }
    }

    #[test]
    fn test_time_turns_are_off_by_default_unwritten_and_checked() {
        let c = SpagnnConfig::cpu(cpu_input());
        assert!(c.detect.test_time_turns_deg.is_empty(), "the paper decodes one view");
        // Off, the field is not written, so configs written before it existed read back byte for byte.
        let json = serde_json::to_value(&c).unwrap();
        assert!(json["detect"].get("test_time_turns_deg").is_none());
        assert_eq!(serde_json::from_value::<SpagnnConfig>(json).unwrap(), c);
        for (v, ok) in [(vec![-10.0, 10.0], true), (vec![180.0], true), (vec![10.0, 181.0], false), (vec![f32::NAN], false)] {
            let mut d = c.clone();
            d.detect.vote_iou = Some(0.7);
            d.detect.test_time_turns_deg = v.clone();
            assert_eq!(d.validate().is_ok(), ok, "turns {v:?}");
            if !ok {
                continue;
            }
            let back: SpagnnConfig = serde_json::from_str(&serde_json::to_string(&d).unwrap()).unwrap();
            assert_eq!(back.detect.test_time_turns_deg, v);
            d.detect.vote_iou = None;
            assert!(d.validate().is_err(), "turns without voting");
        }
    }
}
