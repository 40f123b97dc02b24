//! The whole model: backbone + header, detection decoding, the second stage; the multi-task training loss with
//! scheduled sampling, and inference.

use burn::module::Module;
use burn::tensor::{Device, Tensor, TensorData};
use scene::rotated_iou;

use crate::backbone::{Backbone, HeaderOutput};
use crate::config::{STEP_S, SpagnnConfig};
use crate::detect::{Anchors, BevBox, Detection, candidates, decode, detection_loss, detection_targets, fuse, turn_back};
use crate::loss::trajectory_nll;
use crate::refine::{CORRECTION_DIM, Refiner};
use crate::relational::SecondStage;
use crate::transform::STATE_DIM;

/// Most actors the second stage takes per sample (the dense masked max is `n^2`).
pub const MAX_ACTORS: usize = 100;

/// One sample's input tensors, sensor_sim's layout.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleInput {
    /// LiDAR occupancy, `[lidar_channels, ny, nx]` flattened (0 / 1).
    pub lidar: Vec<f32>,
    /// Map raster, `[map_channels, ny, nx]` flattened, 0..1.
    pub map: Vec<f32>,
}

/// A ground-truth actor of a training sample, in the BEV (current LiDAR) frame.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorTarget {
    /// Its box now.
    pub bbox: BevBox,
    /// Its centre and heading at t + 0.1 s ... (one per forecast step; `None` where unknown).
    pub future: Vec<Option<[f32; 3]>>,
    /// Its speed now, m/s: the distance its centre covered over the last 0.1 s (`None` where unknown, as in a
    /// sequence's first frame). Not a model input; the truth baselines of `harness validate --baseline` read it.
    pub speed_mps: Option<f32>,
}

/// A training sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainSample {
    /// The input.
    pub input: SampleInput,
    /// The actors to detect and forecast (the paper's visibility rule, inside the grid).
    pub actors: Vec<ActorTarget>,
}

/// One forecast step in the BEV frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForecastStep {
    /// Seconds ahead.
    pub t: f32,
    /// Gaussian mean.
    pub mu_x: f32,
    /// Gaussian mean.
    pub mu_y: f32,
    /// Standard deviation along x.
    pub sigma_x: f32,
    /// Standard deviation along y.
    pub sigma_y: f32,
    /// Correlation.
    pub rho: f32,
    /// Von Mises mean heading.
    pub eta: f32,
    /// Von Mises concentration.
    pub kappa: f32,
}

/// A detection with its forecast, BEV frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DetectionForecast {
    /// The detection.
    pub detection: Detection,
    /// Its future, one entry per step.
    pub forecast: Vec<ForecastStep>,
}

/// The loss terms of one iteration.
pub struct LossTerms {
    /// Classification (hard-negative-mined BCE).
    pub cls: Tensor<1>,
    /// Box regression (smooth L1).
    pub reg: Tensor<1>,
    /// Trajectory NLL (mean over valid actor-steps).
    pub nll: Tensor<1>,
    /// Box refinement (smooth L1 of the corrections, mean over matched detections); zero without a refiner.
    pub refine: Tensor<1>,
    /// Weighted sum.
    pub total: Tensor<1>,
    /// Second-stage nodes that were detections (the rest ground-truth boxes), for logging.
    pub detection_nodes: usize,
    /// Second-stage nodes in all.
    pub nodes: usize,
}

/// SpAGNN.
#[derive(Module, Debug)]
pub struct Spagnn {
    backbone: Backbone,
    second: SecondStage,
    /// The box refiner (`cfg.refine`), else `None`.
    refiner: Option<Refiner>,
}

impl Spagnn {
    /// This model with `other`'s backbone and header (same preset and input: the variants differ in their
    /// second stage only).
    pub fn with_backbone_of(self, other: &Spagnn) -> Self {
        Self { backbone: other.backbone.clone(), ..self }
    }

    /// The LiDAR stream's stem kernel, `[width, cfg.lidar_stem_channels(), 3, 3]` ([`crate::weights`]).
    pub fn lidar_stem_kernel(&self) -> Tensor<4> {
        self.backbone.lidar_stem_kernel()
    }

    /// This model with its backbone and header excluded from the gradient.
    pub fn freeze_backbone(self) -> Self {
        Self { backbone: self.backbone.no_grad(), ..self }
    }

    /// This model with everything but its box refiner excluded from the gradient (`train.refine_only`).
    pub fn freeze_all_but_refiner(self) -> Self {
        Self { backbone: self.backbone.no_grad(), second: self.second.no_grad(), refiner: self.refiner }
    }

    /// This model (of `cfg`, without a refiner) with a fresh box refiner of `cfg.refine`, whose zero last layer
    /// leaves every box where it was (see [`crate::refine`]); seed the device first for reproducible weights.
    pub fn with_refiner(self, cfg: &SpagnnConfig, device: &Device) -> Self {
        Self { refiner: cfg.refine.as_ref().map(|r| Refiner::new(cfg, r, device)), ..self }
    }

    /// A freshly initialized model of `cfg` (seed the device first for reproducible weights).
    pub fn new(cfg: &SpagnnConfig, device: &Device) -> Self {
        Self { backbone: Backbone::new(cfg, device), second: SecondStage::new(cfg, device), refiner: cfg.refine.as_ref().map(|r| Refiner::new(cfg, r, device)) }
    }

    /// This model with its parameters numbered in module order. burn draws each new parameter's id at random,
    /// and the ids are written into `model.bpk` (and key Adam's state), so two fresh runs of the same command
    /// gave the same weights in files that differed; numbered, a fresh run's checkpoint is the same file.
    pub fn with_numbered_params(self) -> Self {
        self.map(&mut NumberParams(0))
    }

    /// The batch's input tensors.
    pub fn input_tensors(cfg: &SpagnnConfig, inputs: &[&SampleInput], device: &Device) -> (Tensor<4>, Tensor<4>) {
        let (ny, nx) = (cfg.input.ny, cfg.input.nx);
        let b = inputs.len();
        // Each sample's planes copied whole (a flat_map collect copied element by element and grew the vector:
        // 250-290 ms for the paper grid's 280 MB).
        let concat = |part: fn(&SampleInput) -> &[f32]| {
            let mut v = Vec::with_capacity(inputs.iter().map(|s| part(s).len()).sum());
            for s in inputs {
                v.extend_from_slice(part(s));
            }
            v
        };
        let lidar = concat(|s| &s.lidar);
        let mc = cfg.input.map_channels.max(1);
        let map: Vec<f32> = if cfg.input.map_channels == 0 { vec![0.0; b * ny * nx] } else { concat(|s| &s.map) };
        (
            Tensor::<4>::from_data(TensorData::new(lidar, [b, cfg.input.lidar_channels, ny, nx]), device),
            Tensor::<4>::from_data(TensorData::new(map, [b, mc, ny, nx]), device),
        )
    }

    /// Backbone and header.
    pub fn header(&self, lidar: Tensor<4>, map: Tensor<4>) -> HeaderOutput {
        self.backbone.forward(lidar, map)
    }

    /// The second stage on one sample's features `[1, c, h, w]`: output states `[n, steps, 7]` in each box's frame.
    pub fn forecast_states(&self, features: Tensor<4>, boxes: &[BevBox]) -> Tensor<3> {
        self.second.forward(features, boxes)
    }

    /// Detections of each sample of a header output (top-k, NMS, score threshold).
    pub fn detections(cfg: &SpagnnConfig, out: &HeaderOutput, score_threshold: f32) -> Vec<Vec<Detection>> {
        let anchors = Anchors::new(cfg);
        let [b, _, h, w] = out.logits.dims();
        let logits: Vec<f32> = out.logits.clone().into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        let boxes: Vec<f32> = out.boxes.clone().into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        let n = h * w;
        (0..b)
            .map(|s| decode(&anchors, &logits[s * n..(s + 1) * n], &boxes[s * 6 * n..(s + 1) * 6 * n], cfg.detect.top_k, cfg.detect.nms_iou, cfg.detect.vote_iou, score_threshold))
            .collect()
    }

    /// The multi-task loss of a batch. `use_gt[s]`: whether sample `s` feeds its ground-truth boxes to the
    /// second stage (scheduled sampling; otherwise its detections, each matched to the ground truth by IoU >= 0.1
    /// for its NLL target, false positives taking part in the graph without a target).
    pub fn loss(&self, cfg: &SpagnnConfig, samples: &[&TrainSample], use_gt: &[bool], device: &Device) -> LossTerms {
        let inputs: Vec<&SampleInput> = samples.iter().map(|s| &s.input).collect();
        let (lidar, map) = Self::input_tensors(cfg, &inputs, device);
        let out = self.header(lidar.clone(), map);
        if cfg.train.refine_only {
            let refine = self.refine_loss(cfg, samples, &out, lidar, device);
            let zero = || Tensor::<1>::zeros([1], device);
            return LossTerms { cls: zero(), reg: zero(), nll: zero(), total: refine.clone(), refine, detection_nodes: 0, nodes: 0 };
        }
        let refine = if self.refiner.is_some() { self.refine_loss(cfg, samples, &out, lidar, device) } else { Tensor::<1>::zeros([1], device) };
        let anchors = Anchors::new(cfg);
        let targets: Vec<_> = samples.iter().map(|s| detection_targets(&anchors, &s.actors.iter().map(|a| a.bbox).collect::<Vec<_>>())).collect();
        let det = detection_loss(out.logits.clone(), out.boxes.clone(), &targets, cfg.train.negative_ratio, cfg.train.min_negatives);
        let needs_detections = use_gt.iter().any(|g| !g);
        let detections = if needs_detections { Self::detections(cfg, &out, 0.1) } else { vec![Vec::new(); samples.len()] };
        let steps = cfg.future_steps;
        let mut nll_sum = Tensor::<1>::zeros([1], device);
        let mut count = 0usize;
        let (mut nodes, mut detection_nodes) = (0, 0);
        for (s, sample) in samples.iter().enumerate() {
            let gt: Vec<BevBox> = sample.actors.iter().map(|a| a.bbox).collect();
            let (boxes, owners): (Vec<BevBox>, Vec<Option<usize>>) = if use_gt[s] || detections[s].is_empty() {
                (gt.clone(), (0..gt.len()).map(Some).collect())
            } else {
                detection_nodes += detections[s].len().min(MAX_ACTORS);
                match_detections(&detections[s], &gt)
            };
            let (boxes, owners) = (&boxes[..boxes.len().min(MAX_ACTORS)], &owners[..owners.len().min(MAX_ACTORS)]);
            if boxes.is_empty() {
                continue;
            }
            nodes += boxes.len();
            let features = out.features.clone().narrow(0, s, 1);
            let states = self.second.forward(features, boxes); // [n, steps, 7]
            let (target, mask, valid) = trajectory_targets(boxes, owners, &sample.actors, steps);
            if valid == 0 {
                continue;
            }
            let n = boxes.len();
            let target = Tensor::<3>::from_data(TensorData::new(target, [n, steps, 3]), device);
            let mask = Tensor::<2>::from_data(TensorData::new(mask, [n, steps]), device);
            nll_sum = nll_sum + (trajectory_nll(states, target) * mask).sum();
            count += valid;
        }
        let nll = nll_sum / (count.max(1) as f32);
        let [wc, wr, wn] = cfg.train.loss_weights;
        let total = det.cls.clone() * wc + det.reg.clone() * wr + nll.clone() * wn + refine.clone();
        LossTerms { cls: det.cls, reg: det.reg, nll, refine, total, detection_nodes, nodes }
    }

    /// The refiner's loss on a batch: each detection scoring at least `refine.min_score` whose rotated IoU with
    /// its greedily matched true box is at least `refine.match_iou` learns the correction onto it
    /// ([`crate::refine::target`]); smooth L1 with a 0.05 quadratic zone, mean over those detections. The
    /// header's outputs and the input are constants here. Zero when no detection qualifies.
    fn refine_loss(&self, cfg: &SpagnnConfig, samples: &[&TrainSample], out: &HeaderOutput, lidar: Tensor<4>, device: &Device) -> Tensor<1> {
        let (Some(refiner), Some(rc)) = (&self.refiner, &cfg.refine) else { return Tensor::<1>::zeros([1], device) };
        let detections = Self::detections(cfg, out, rc.min_score);
        let mut sum = Tensor::<1>::zeros([1], device);
        let mut count = 0usize;
        for (s, sample) in samples.iter().enumerate() {
            let gt: Vec<BevBox> = sample.actors.iter().map(|a| a.bbox).collect();
            let mut dets = detections[s].clone();
            dets.truncate(MAX_ACTORS);
            let (boxes, owners) = match_detections(&dets, &gt);
            let mut chosen = Vec::new();
            let mut targets = Vec::new();
            for (b, owner) in boxes.iter().zip(&owners) {
                let Some(g) = owner else { continue };
                if rotated_iou(&b.to_oriented(), &gt[*g].to_oriented()) < rc.match_iou {
                    continue;
                }
                chosen.push(*b);
                targets.extend(crate::refine::target(b, &gt[*g]));
            }
            if chosen.is_empty() {
                continue;
            }
            let n = chosen.len();
            let pred = refiner.corrections(lidar.clone().narrow(0, s, 1), out.features.clone().narrow(0, s, 1).detach(), &chosen);
            let target = Tensor::<2>::from_data(TensorData::new(targets, [n, CORRECTION_DIM]), device);
            sum = sum + crate::refine::smooth_l1(pred, target, 0.05) * (n as f32);
            count += n;
        }
        sum / (count.max(1) as f32)
    }

    /// `dets` with their boxes refined (when this model has a refiner) from one sample's LiDAR input and
    /// features.
    fn refined(&self, dets: Vec<Detection>, lidar: Tensor<4>, features: Tensor<4>) -> Vec<Detection> {
        let Some(refiner) = &self.refiner else { return dets };
        if dets.is_empty() {
            return dets;
        }
        let boxes: Vec<BevBox> = dets.iter().map(|d| d.bbox).collect();
        let c: Vec<f32> = refiner.corrections(lidar, features, &boxes).into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        if c.len() != dets.len() * CORRECTION_DIM {
            return dets;
        }
        dets.into_iter().enumerate().map(|(i, d)| Detection { bbox: crate::refine::apply(&d.bbox, &c[i * CORRECTION_DIM..(i + 1) * CORRECTION_DIM]), ..d }).collect()
    }

    /// Inference on one sample: detections (score >= `cfg.detect.score_threshold`, at most [`MAX_ACTORS`]) and
    /// their forecasts, BEV frame. No test-time views: see [`infer_views`](Self::infer_views).
    pub fn infer(&self, cfg: &SpagnnConfig, input: &SampleInput, device: &Device) -> Vec<DetectionForecast> {
        self.infer_views(cfg, input, &[], device)
    }

    /// [`infer`](Self::infer) with test-time turned views: `turned` holds the inputs of the same scene turned by
    /// each angle (radians, counter-clockwise about the LiDAR origin; see `cfg.detect.test_time_turns_deg`).
    /// Every view's top-k candidates are turned back; the plain view's NMS decides the detections and their scores,
    /// and each box is voted over every view's candidates ([`fuse`]); the second stage reads the plain view's
    /// features. With no turned view this is the plain decoding (top-k, NMS, voting).
    pub fn infer_views(&self, cfg: &SpagnnConfig, input: &SampleInput, turned: &[(SampleInput, f32)], device: &Device) -> Vec<DetectionForecast> {
        crate::compute::on_pool(|| self.infer_views_on_pool(cfg, input, turned, device))
    }

    fn infer_views_on_pool(&self, cfg: &SpagnnConfig, input: &SampleInput, turned: &[(SampleInput, f32)], device: &Device) -> Vec<DetectionForecast> {
        let d = &cfg.detect;
        let (lidar, map) = Self::input_tensors(cfg, &[input], device);
        let out = self.header(lidar.clone(), map);
        if turned.is_empty() {
            let mut dets = Self::detections(cfg, &out, d.score_threshold).remove(0);
            dets.truncate(MAX_ACTORS);
            let dets = self.refined(dets, lidar, out.features.clone());
            return self.forecast(cfg, out.features, dets);
        }
        let anchors = Anchors::new(cfg);
        let mut views = vec![Self::candidates(&anchors, &out, d.top_k)];
        for (view, theta) in turned {
            let (l, m) = Self::input_tensors(cfg, &[view], device);
            let seen = self.header(l, m);
            views.push(Self::candidates(&anchors, &seen, d.top_k).into_iter().map(|c| Detection { bbox: turn_back(c.bbox, *theta), ..c }).collect());
        }
        // Validation makes every configuration with turns vote.
        let mut dets = fuse(&views, d.nms_iou, d.vote_iou.unwrap_or(1.0), d.score_threshold);
        dets.truncate(MAX_ACTORS);
        let dets = self.refined(dets, lidar, out.features.clone());
        self.forecast(cfg, out.features, dets)
    }

    /// The second stage alone on given boxes (BEV frame, at most [`MAX_ACTORS`] kept), each returned as a
    /// detection of score 1: the forecasts this model makes when its detector is replaced by `boxes` (the
    /// ground truth, say), with the features the backbone computes from `input`.
    pub fn infer_on_boxes(&self, cfg: &SpagnnConfig, input: &SampleInput, boxes: &[BevBox], device: &Device) -> Vec<DetectionForecast> {
        crate::compute::on_pool(|| {
            let (lidar, map) = Self::input_tensors(cfg, &[input], device);
            let out = self.header(lidar, map);
            self.forecast(cfg, out.features, boxes.iter().map(|&bbox| Detection { score: 1.0, bbox }).collect())
        })
    }

    /// The top-k candidates of a one-sample header output.
    fn candidates(anchors: &Anchors, out: &HeaderOutput, top_k: usize) -> Vec<Detection> {
        let logits: Vec<f32> = out.logits.clone().into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        let boxes: Vec<f32> = out.boxes.clone().into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        candidates(anchors, &logits, &boxes, top_k)
    }

    /// The second stage on the detections of one sample (at most [`MAX_ACTORS`] kept), with its `[1, c, h, w]`
    /// features.
    fn forecast(&self, cfg: &SpagnnConfig, features: Tensor<4>, mut dets: Vec<Detection>) -> Vec<DetectionForecast> {
        dets.truncate(MAX_ACTORS);
        if dets.is_empty() {
            return Vec::new();
        }
        let boxes: Vec<BevBox> = dets.iter().map(|d| d.bbox).collect();
        let states = self.second.forward(features, &boxes);
        let values: Vec<f32> = states.into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        let steps = cfg.future_steps;
        dets.into_iter()
            .enumerate()
            .map(|(i, d)| {
                let forecast = (0..steps)
                    .map(|k| {
                        let v = &values[(i * steps + k) * STATE_DIM..(i * steps + k + 1) * STATE_DIM];
                        to_bev(&d.bbox, (k + 1) as f32 * STEP_S, v)
                    })
                    .collect();
                DetectionForecast { detection: d, forecast }
            })
            .collect()
    }
}

/// Gives each parameter it visits the next id of a fixed sequence ([`Spagnn::with_numbered_params`]).
struct NumberParams(u64);

impl NumberParams {
    fn next<T: burn::module::ParameterValue>(&mut self, param: burn::module::Param<T>) -> burn::module::Param<T> {
        self.0 += 1;
        let (_, value, mapper) = param.consume();
        // A fixed prefix ("SPAGNN") keeps the numbers apart from small ids anyone else might pick.
        burn::module::Param::from_mapped_value(burn::module::ParamId::from(0x5350_4147_4e4e_0000 | self.0), value, mapper)
    }
}

impl burn::module::ModuleMapper for NumberParams {
    fn map_float<const D: usize>(&mut self, param: burn::module::Param<Tensor<D>>) -> burn::module::Param<Tensor<D>> {
        self.next(param)
    }
    fn map_int<const D: usize>(&mut self, param: burn::module::Param<Tensor<D, burn::tensor::Int>>) -> burn::module::Param<Tensor<D, burn::tensor::Int>> {
        self.next(param)
    }
    fn map_bool<const D: usize>(&mut self, param: burn::module::Param<Tensor<D, burn::tensor::Bool>>) -> burn::module::Param<Tensor<D, burn::tensor::Bool>> {
        self.next(param)
    }
}

/// One actor-frame state step (7 values) of box `b` in the BEV frame.
fn to_bev(b: &BevBox, t: f32, v: &[f32]) -> ForecastStep {
    let (c, s) = (b.heading.cos(), b.heading.sin());
    let (sx, sy, rho) = (v[2], v[3], v[4]);
    let (a, off, e) = (sx * sx, rho * sx * sy, sy * sy);
    let var_x = c * c * a - 2.0 * c * s * off + s * s * e;
    let var_y = s * s * a + 2.0 * c * s * off + c * c * e;
    let cov = c * s * (a - e) + (c * c - s * s) * off;
    let (nsx, nsy) = (var_x.max(1e-12).sqrt(), var_y.max(1e-12).sqrt());
    let eta = v[5] + b.heading;
    ForecastStep {
        t,
        mu_x: b.x + c * v[0] - s * v[1],
        mu_y: b.y + s * v[0] + c * v[1],
        sigma_x: nsx,
        sigma_y: nsy,
        rho: (cov / (nsx * nsy)).clamp(-0.999_999, 0.999_999),
        eta: eta.sin().atan2(eta.cos()),
        kappa: v[6],
    }
}

/// Greedy matching of detections (descending score) to the ground truth: each takes the unmatched box of
/// highest rotated IoU if it is >= 0.1. Returns the detection boxes and their owners.
pub fn match_detections(dets: &[Detection], gt: &[BevBox]) -> (Vec<BevBox>, Vec<Option<usize>>) {
    let gt_boxes: Vec<_> = gt.iter().map(BevBox::to_oriented).collect();
    let mut taken = vec![false; gt.len()];
    let mut owners = Vec::with_capacity(dets.len());
    for d in dets {
        let b = d.bbox.to_oriented();
        let best = (0..gt.len()).filter(|&g| !taken[g]).map(|g| (g, rotated_iou(&b, &gt_boxes[g]))).filter(|(_, iou)| *iou >= 0.1).max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((g, _)) = best {
            taken[g] = true;
        }
        owners.push(best.map(|(g, _)| g));
    }
    (dets.iter().map(|d| d.bbox).collect(), owners)
}

/// Each node's future in its own box frame, `[n, steps, 3]` (x, y, heading), the validity mask `[n, steps]`
/// and the count of valid entries.
pub fn trajectory_targets(boxes: &[BevBox], owners: &[Option<usize>], actors: &[ActorTarget], steps: usize) -> (Vec<f32>, Vec<f32>, usize) {
    let n = boxes.len();
    let mut target = vec![0.0f32; n * steps * 3];
    let mut mask = vec![0.0f32; n * steps];
    let mut valid = 0;
    for (i, (b, owner)) in boxes.iter().zip(owners).enumerate() {
        let Some(actor) = owner.and_then(|g| actors.get(g)) else { continue };
        let (c, s) = (b.heading.cos(), b.heading.sin());
        for (k, f) in actor.future.iter().take(steps).enumerate() {
            let Some([x, y, h]) = f else { continue };
            let (dx, dy) = (x - b.x, y - b.y);
            let dh = h - b.heading;
            let base = (i * steps + k) * 3;
            target[base] = c * dx + s * dy;
            target[base + 1] = -s * dx + c * dy;
            target[base + 2] = dh.sin().atan2(dh.cos());
            mask[i * steps + k] = 1.0;
            valid += 1;
        }
    }
    (target, mask, valid)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bev_step_of_a_rotated_box() {
        let b = BevBox { x: 10.0, y: 5.0, heading: std::f32::consts::FRAC_PI_2, length: 4.0, width: 2.0 };
        // 3 m ahead of a box facing +y is (10, 8); sigma (2, 1) along/across becomes (1, 2) in x/y.
        let s = to_bev(&b, 0.5, &[3.0, 0.0, 2.0, 1.0, 0.0, 0.1, 20.0]);
        assert!((s.mu_x - 10.0).abs() < 1e-5 && (s.mu_y - 8.0).abs() < 1e-5, "{s:?}");
        assert!((s.sigma_x - 1.0).abs() < 1e-5 && (s.sigma_y - 2.0).abs() < 1e-5, "{s:?}");
        assert!(s.rho.abs() < 1e-5 && (s.eta - (0.1 + std::f32::consts::FRAC_PI_2)).abs() < 1e-5);
    }

    #[test]
    fn targets_are_in_the_node_frame() {
        let b = BevBox { x: 1.0, y: 1.0, heading: std::f32::consts::FRAC_PI_2, length: 4.0, width: 2.0 };
        let actor = ActorTarget { bbox: b, future: vec![Some([1.0, 3.0, 2.0]), None], speed_mps: None };
        let (t, m, valid) = trajectory_targets(&[b], &[Some(0)], &[actor], 2);
        assert_eq!(valid, 1);
        assert_eq!(m, vec![1.0, 0.0]);
        assert!((t[0] - 2.0).abs() < 1e-6 && t[1].abs() < 1e-6 && (t[2] - (2.0 - std::f32::consts::FRAC_PI_2)).abs() < 1e-6, "{t:?}");
    }
}
