//! One training iteration at a time: Adam at the paper's learning-rate rule, scheduled sampling of
//! ground-truth boxes versus detections for the second stage, gradients through the GNN into the backbone, a
//! refusal to apply a non-finite loss. The loop around it (data order, progress, validation, checkpoint
//! cadence) belongs to the caller (`harness train`).
//!
//! Every random choice of iteration `i` comes from a generator seeded by `(seed, i)`, so a run resumed from a
//! checkpoint makes the same choices as one that never stopped.

use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::grad_clipping::GradientClippingConfig;
use burn::tensor::Device;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::checkpoint::{self, CheckpointError, LossPoint, TrainState};
use crate::config::SpagnnConfig;
use crate::model::{Spagnn, TrainSample};

/// Why an iteration was not applied.
#[derive(Debug, thiserror::Error)]
pub enum TrainError {
    /// A loss term was NaN or infinite; the update was not applied.
    #[error("iteration {iteration}: the {term} loss is {value}; the update was not applied (the last checkpoint is the last good state)")]
    NonFinite {
        /// The iteration that failed.
        iteration: u64,
        /// `cls`, `reg` or `nll`.
        term: &'static str,
        /// Its value.
        value: f32,
    },
    /// A checkpoint could not be read or written.
    #[error(transparent)]
    Checkpoint(#[from] CheckpointError),
}

/// A generator for iteration `iteration` of a run seeded `seed`.
pub fn iteration_rng(seed: u64, iteration: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed ^ iteration.wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// The model, its optimizer and the iteration count.
pub struct Trainer {
    /// The configuration.
    pub config: SpagnnConfig,
    /// The model, on an autodiff device ([`Trainer::model`]); taken out only while a step updates it, so
    /// that the update owns its parameters and can write them in place.
    model: Option<Spagnn>,
    optim: ModuleOptimizer,
    device: Device,
    /// Iterations done.
    pub iteration: u64,
    /// Logged loss terms.
    pub state: TrainState,
    /// Whether a resumed run started a fresh Adam state (the checkpoint had only weights).
    pub fresh_optimizer: bool,
}

/// `model` with the parts `cfg.train` keeps still excluded from the gradient.
fn frozen(cfg: &SpagnnConfig, model: Spagnn) -> Spagnn {
    if cfg.train.refine_only {
        model.freeze_all_but_refiner()
    } else if cfg.train.freeze_backbone {
        model.freeze_backbone()
    } else {
        model
    }
}

/// burn's Adam with its defaults (fused on `flex`, [`crate::adam`]), clipping gradients when configured.
fn adam(cfg: &SpagnnConfig) -> ModuleOptimizer {
    let optim = ModuleOptimizer::from(crate::adam::FusedAdam::default());
    match cfg.train.grad_clip {
        Some(n) => optim.with_grad_clipping(GradientClippingConfig::Norm(n).init()),
        None => optim,
    }
}

impl Trainer {
    /// A fresh model (weights from `cfg.train.seed`) on `device` (autodiff is added here).
    ///
    /// The initial weights are drawn from burn's process-wide random generator, seeded here. Fresh trainers are
    /// made one at a time (a lock), but anything else in the process that draws from that generator meanwhile
    /// (another thread initialising a module) changes them: `harness train` makes one trainer in its process.
    pub fn new(cfg: SpagnnConfig, device: &Device) -> Self {
        static FRESH_WEIGHTS: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let device = device.clone().autodiff();
        let guard = FRESH_WEIGHTS.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        device.seed(cfg.train.seed);
        let model = Spagnn::new(&cfg, &device).with_numbered_params();
        drop(guard);
        let model = frozen(&cfg, model);
        let optim = adam(&cfg);
        Self { config: cfg, model: Some(model), optim, device, iteration: 0, state: TrainState::default(), fresh_optimizer: true }
    }

    /// A fresh trainer whose backbone and header are the checkpoint's in `dir` (trained for another variant
    /// of the same preset and input), with that checkpoint's detect settings: the paper's ablations on one shared
    /// detector.
    pub fn with_backbone_of(cfg: SpagnnConfig, device: &Device, dir: &std::path::Path) -> Result<Self, TrainError> {
        let mut t = Self::new(cfg, device);
        let loaded = checkpoint::load(dir, &t.device, false)?;
        let (a, b) = (&loaded.config, &t.config);
        if a.preset != b.preset || a.input != b.input || a.lidar_stream != b.lidar_stream || a.map_stream != b.map_stream || a.header_width != b.header_width || a.header_layers != b.header_layers {
            return Err(TrainError::Checkpoint(CheckpointError::Invalid {
                path: dir.join(checkpoint::CONFIG_FILE),
                message: format!("its backbone (preset {}) is not this model's (preset {}): the preset, input, streams and header must match", a.preset, b.preset),
            }));
        }
        // The detector is the checkpoint's, so its decoding (anchors, top-k, NMS, voting, threshold) comes too.
        t.config.detect = loaded.config.detect.clone();
        // So does its input: the backbone reads the sensor-ray channels when the checkpoint's did.
        t.config.sensor_rays = loaded.config.sensor_rays;
        t.config.sensor_ray_gain = loaded.config.sensor_ray_gain;
        t.config.free_space = loaded.config.free_space;
        let model = t.model.take().expect("a new trainer has its model").with_backbone_of(&loaded.model).with_numbered_params();
        t.model = Some(frozen(&t.config, model));
        Ok(t)
    }

    /// Resumes from a checkpoint (weights, optimizer state when present, iteration, history). A checkpoint
    /// without `optimizer.bpk` (a shipped one) resumes with a fresh Adam state (`fresh_optimizer`).
    pub fn resume(dir: &std::path::Path, device: &Device) -> Result<Self, TrainError> {
        let device = device.clone().autodiff();
        let loaded = checkpoint::load(dir, &device, true)?;
        let optim = adam(&loaded.config);
        let fresh_optimizer = loaded.optimizer.is_none();
        let optim = match loaded.optimizer {
            Some(bytes) => optim.from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes)).map_err(|e| CheckpointError::Invalid {
                path: dir.join(checkpoint::OPTIMIZER_FILE),
                message: format!("not an optimizer state of this model ({e})"),
            })?,
            None => optim,
        };
        let model = frozen(&loaded.config, loaded.model);
        Ok(Self { config: loaded.config, model: Some(model), optim, device, iteration: loaded.state.iteration, state: loaded.state, fresh_optimizer })
    }

    /// The model, on the autodiff device.
    pub fn model(&self) -> &Spagnn {
        self.model.as_ref().expect("the model is only taken out during a step")
    }

    /// The autodiff device.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// One iteration on `samples` (a batch). Returns the logged terms and whether each sample's second stage
    /// got ground-truth boxes.
    pub fn step(&mut self, samples: &[&TrainSample]) -> Result<(LossPoint, Vec<bool>), TrainError> {
        crate::compute::on_pool(|| self.step_on_pool(samples))
    }

    fn step_on_pool(&mut self, samples: &[&TrainSample]) -> Result<(LossPoint, Vec<bool>), TrainError> {
        let p = self.config.gt_box_probability(self.iteration);
        let mut rng = iteration_rng(self.config.train.seed, self.iteration);
        let use_gt: Vec<bool> = samples.iter().map(|_| rng.random_bool(p)).collect();
        let terms = self.model().loss(&self.config, samples, &use_gt, &self.device);
        let scalar = |t: &burn::tensor::Tensor<1>| t.clone().into_data().convert::<f32>().try_to_vec::<f32>().ok().and_then(|v| v.first().copied()).unwrap_or(f32::NAN);
        let (cls, reg, nll, refine) = (scalar(&terms.cls), scalar(&terms.reg), scalar(&terms.nll), scalar(&terms.refine));
        for (term, value) in [("cls", cls), ("reg", reg), ("nll", nll), ("refine", refine)] {
            if !value.is_finite() {
                return Err(TrainError::NonFinite { iteration: self.iteration + 1, term, value });
            }
        }
        let total = scalar(&terms.total);
        // With a frozen backbone a batch without any second-stage target has nothing to learn from: the
        // iteration is counted, no update made.
        if terms.total.is_tracked() {
            let grads = terms.total.backward();
            let grads = GradientsParams::from_grads(grads, self.model());
            let lr = self.config.learning_rate();
            let model = self.model.take().expect("the model is only taken out during a step");
            self.model = Some(self.optim.step(lr, model, grads));
        }
        self.iteration += 1;
        let point = LossPoint { iteration: self.iteration, cls, reg, nll, refine, total };
        self.state.history.push(point);
        Ok((point, use_gt))
    }

    /// The model without autodiff, for validation and inference.
    pub fn inference_model(&self) -> Spagnn {
        self.model().valid()
    }

    /// Saves a training checkpoint (with the optimizer state) into `dir`.
    pub fn save(&mut self, dir: &std::path::Path) -> Result<(), TrainError> {
        let file_error = |message: String| CheckpointError::File { path: dir.join(checkpoint::OPTIMIZER_FILE), message };
        let bytes = self.optim.into_bytes().map_err(|e| file_error(e.to_string()))?;
        let bytes = in_name_order(bytes).map_err(|e| file_error(e.to_string()))?;
        self.state.iteration = self.iteration;
        let bytes: &[u8] = &bytes;
        self.state = checkpoint::save(dir, &self.config, &self.model().valid(), Some(bytes), &self.state)?;
        Ok(())
    }
}

/// An optimizer record rewritten with its tensors in name order. burn writes Adam's per-parameter state in the
/// order of a `HashMap`, which changes from run to run; in name order the same state is the same file.
fn in_name_order(bytes: burn::tensor::Bytes) -> Result<burn::tensor::Bytes, burn_pack::Error> {
    let reader = burn_pack::Reader::from_bytes(bytes)?;
    let (scalars, metadata) = (reader.scalars().clone(), reader.metadata().clone());
    let mut tensors = reader.into_tensors()?;
    tensors.sort_by(|a, b| a.name.cmp(&b.name));
    let mut writer = burn_pack::Writer::new(tensors);
    for (key, value) in &scalars {
        writer = writer.with_scalar(key, *value);
    }
    for (key, value) in &metadata {
        writer = writer.with_metadata(key, value);
    }
    writer.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::InputConfig;
    use crate::detect::BevBox;
    use crate::model::{ActorTarget, SampleInput};

    fn input() -> InputConfig {
        InputConfig { lidar_channels: 4, map_channels: 2, nx: 40, ny: 24, x_min_m: -8.0, y_min_m: -4.8, voxel_m: 0.4 }
    }

    fn sample(future_x: f32) -> TrainSample {
        let i = input();
        let plane = i.nx * i.ny;
        let mut lidar = vec![0.0; i.lidar_channels * plane];
        // A blob of occupied cells where the actor is.
        for iy in 10..14 {
            for ix in 18..29 {
                lidar[iy * i.nx + ix] = 1.0;
            }
        }
        let bbox = BevBox { x: 1.0, y: 0.0, heading: 0.0, length: 4.5, width: 1.8 };
        let future = (1..=30).map(|k| Some([1.0 + future_x * k as f32 * 0.1, 0.0, 0.0])).collect();
        TrainSample { input: SampleInput { lidar, map: vec![0.0; i.map_channels * plane] }, actors: vec![ActorTarget { bbox, future, speed_mps: None }] }
    }

    /// The header's logits of `s` (what a frozen backbone must keep).
    fn header_logits(m: &Spagnn, cfg: &SpagnnConfig, s: &TrainSample, device: &Device) -> Vec<f32> {
        let (l, mp) = Spagnn::input_tensors(cfg, &[&s.input], device);
        m.header(l, mp).logits.into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
    }

    /// The second stage's output states for the first actor's true box of `s`.
    fn first_actor_states(m: &Spagnn, cfg: &SpagnnConfig, s: &TrainSample, device: &Device) -> Vec<f32> {
        let (l, mp) = Spagnn::input_tensors(cfg, &[&s.input], device);
        m.forecast_states(m.header(l, mp).features, &[s.actors[0].bbox]).into_data().convert::<f32>().try_to_vec::<f32>().unwrap()
    }

    fn tmp(name: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("spagnn-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_nan_loss_names_its_term_and_is_not_applied() {
        let device = Device::flex();
        let mut t = Trainer::new(SpagnnConfig::tiny(input()), &device);
        let good = sample(5.0);
        t.step(&[&good]).expect("a finite step");
        let dir = tmp("nan");
        t.save(&dir).unwrap();
        let before = std::fs::read(dir.join(checkpoint::MODEL_FILE)).unwrap();
        let bad = sample(f32::NAN);
        let err = t.step(&[&bad]).unwrap_err();
        match err {
            TrainError::NonFinite { iteration, term, .. } => assert_eq!((iteration, term), (2, "nll")),
            other => panic!("{other}"),
        }
        assert!(err_text(&t, &bad).contains("iteration 2: the nll loss is NaN"), "{}", err_text(&t, &bad));
        assert_eq!(t.iteration, 1, "the failed update is not counted");
        assert_eq!(std::fs::read(dir.join(checkpoint::MODEL_FILE)).unwrap(), before, "the last good checkpoint stays");
        let _ = std::fs::remove_dir_all(dir);
    }

    fn err_text(t: &Trainer, s: &TrainSample) -> String {
        let mut t2 = Trainer { config: t.config.clone(), model: t.model.clone(), optim: adam(&t.config), device: t.device.clone(), iteration: t.iteration, state: TrainState::default(), fresh_optimizer: true };
        t2.step(&[s]).err().map(|e| e.to_string()).unwrap_or_default()
    }

    #[test]
    fn an_added_refiner_learns_alone_and_changes_nothing_before_it_has() {
        let device = Device::flex();
        let s = sample(5.0);
        let mut a = Trainer::new(SpagnnConfig::tiny(input()), &device);
        for _ in 0..3 {
            a.step(&[&s]).unwrap();
        }
        let dir = tmp("refine-src");
        a.save(&dir).unwrap();
        let out = tmp("refine-out");
        let rc = crate::config::RefineConfig { half_length_m: 3.0, half_width_m: 1.6, width: 8, hidden: 16, match_iou: 0.01, min_score: 0.1 };
        checkpoint::add_refiner(&dir, &out, rc, 0, &device, "test").unwrap();
        assert!(checkpoint::add_refiner(&out, &tmp("refine-twice"), crate::config::RefineConfig::default(), 0, &device, "test").is_err(), "one refiner");
        let plain = Device::flex();
        let cfg = checkpoint::load_config(&out).unwrap();
        assert!(cfg.train.refine_only && cfg.refine.is_some());
        let boxes = |m: &Spagnn| m.infer(&cfg, &s.input, &plain).into_iter().map(|d| d.detection.bbox).collect::<Vec<_>>();
        let logits = |m: &Spagnn| header_logits(m, &cfg, &s, &plain);
        let states = |m: &Spagnn| first_actor_states(m, &cfg, &s, &plain);
        let base = a.inference_model();
        let mut b = Trainer::resume(&out, &device).unwrap();
        let (before, refined) = (boxes(&base), boxes(&b.inference_model()));
        assert!(!before.is_empty(), "the tiny model detects something");
        assert_eq!(before.len(), refined.len());
        for (p, q) in before.iter().zip(&refined) {
            assert!((p.x - q.x).abs() < 1e-6 && (p.y - q.y).abs() < 1e-6 && (p.heading - q.heading).sin().abs() < 1e-6 && p.length == q.length, "{p:?} {q:?}");
        }
        let mut refine_losses = Vec::new();
        for _ in 0..5 {
            let (point, _) = b.step(&[&s]).unwrap();
            assert_eq!((point.cls, point.reg, point.nll), (0.0, 0.0, 0.0), "refine_only optimizes the refiner's term alone");
            refine_losses.push(point.refine);
        }
        assert!(refine_losses[0] > 0.0, "{refine_losses:?}");
        let m = b.inference_model();
        assert_eq!(logits(&m), logits(&base), "the backbone does not move");
        assert_eq!(states(&m), states(&base), "nor does the second stage");
        assert_ne!(boxes(&m), before, "the boxes move");
        let _ = (std::fs::remove_dir_all(dir), std::fs::remove_dir_all(out));
    }

    #[test]
    fn a_frozen_shared_backbone_stays_put_while_the_second_stage_learns() {
        let device = Device::flex();
        let s = sample(5.0);
        let mut a = Trainer::new(SpagnnConfig::tiny(input()), &device);
        a.step(&[&s]).unwrap();
        a.config.detect.vote_iou = Some(0.6);
        let dir = tmp("shared");
        a.save(&dir).unwrap();
        let mut cfg = SpagnnConfig::tiny(input());
        cfg.variant = crate::Variant::Gnn;
        cfg.train.freeze_backbone = true;
        let plain = Device::flex();
        let logits = |m: &Spagnn| header_logits(m, &cfg, &s, &plain);
        let states = |m: &Spagnn| first_actor_states(m, &cfg, &s, &plain);
        let mut b = Trainer::with_backbone_of(cfg.clone(), &device, &dir).unwrap();
        let before = logits(&b.inference_model());
        assert_eq!(before, logits(&a.inference_model()), "the backbone is the checkpoint's");
        assert_eq!(b.config.detect, a.config.detect, "and so is its decoding");
        let states_before = states(&b.inference_model());
        for _ in 0..3 {
            b.step(&[&s]).unwrap();
        }
        assert_eq!(logits(&b.inference_model()), before, "a frozen backbone does not move");
        assert_ne!(states(&b.inference_model()), states_before, "the second stage learns");
        // Resumed, it stays frozen.
        let dir_b = tmp("shared-b");
        b.save(&dir_b).unwrap();
        let mut c = Trainer::resume(&dir_b, &device).unwrap();
        c.step(&[&s]).unwrap();
        assert_eq!(logits(&c.inference_model()), before, "still frozen after --resume");
        // Another preset's backbone is refused.
        let other = SpagnnConfig::preset("cpu", input()).unwrap();
        assert!(Trainer::with_backbone_of(other, &device, &dir).is_err());
        let _ = std::fs::remove_dir_all(dir);
        let _ = std::fs::remove_dir_all(dir_b);
    }

    #[test]
    fn resume_continues_bit_for_bit() {
        let device = Device::flex();
        let s = sample(5.0);
        let mut a = Trainer::new(SpagnnConfig::tiny(input()), &device);
        a.step(&[&s]).unwrap();
        let dir = tmp("resume");
        a.save(&dir).unwrap();
        let (pa, _) = a.step(&[&s]).unwrap();
        let mut b = Trainer::resume(&dir, &device).unwrap();
        assert_eq!(b.iteration, 1);
        let (pb, _) = b.step(&[&s]).unwrap();
        assert_eq!(pa, pb, "the resumed run makes the same step");
        let _ = std::fs::remove_dir_all(dir);
    }

    #[test]
    fn averaged_weights_are_the_parameterwise_mean() {
        use burn::module::{ModuleVisitor, Param};
        use burn::tensor::Tensor;
        struct Firsts(Vec<f32>);
        impl ModuleVisitor for Firsts {
            fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
                self.0.push(p.val().into_data().convert::<f32>().try_to_vec::<f32>().unwrap()[0]);
            }
        }
        let firsts = |m: &Spagnn| {
            let mut f = Firsts(Vec::new());
            m.visit(&mut f);
            f.0
        };
        let device = Device::flex();
        let mut a = Trainer::new(SpagnnConfig::tiny(input()), &device);
        let mut cfg_b = SpagnnConfig::tiny(input());
        cfg_b.train.seed = 7;
        let b = Trainer::new(cfg_b, &device).model().valid();
        let good = sample(5.0);
        a.step(&[&good]).unwrap();
        let a = a.model().valid();
        let (fa, fb) = (firsts(&a), firsts(&b));
        assert!(fa.len() > 20 && fa != fb);
        let mean = checkpoint::average_models(&[a.clone(), b.clone()]).unwrap();
        for ((m, x), y) in firsts(&mean).iter().zip(&fa).zip(&fb) {
            assert!((m - (x + y) / 2.0).abs() <= 1e-6 * (1.0 + x.abs() + y.abs()), "{m} {x} {y}");
        }
        assert_eq!(firsts(&checkpoint::average_models(&[a.clone()]).unwrap()), fa, "the mean of one is itself");
        let other = Trainer::new(SpagnnConfig::cpu(input()), &device).model().valid();
        assert!(checkpoint::average_models(&[a, other]).is_err(), "other shapes are refused");
        assert!(checkpoint::average_models(&[]).is_err());
    }

    #[test]
    fn bad_checkpoints_are_refused_in_words() {
        let device = Device::flex();
        let mut t = Trainer::new(SpagnnConfig::tiny(input()), &device);
        let dir = tmp("bad");
        t.save(&dir).unwrap();
        assert!(checkpoint::load(&dir, &device, true).is_ok());
        // Truncated weights.
        let model = dir.join(checkpoint::MODEL_FILE);
        let bytes = std::fs::read(&model).unwrap();
        std::fs::write(&model, &bytes[..bytes.len() / 2]).unwrap();
        let e = checkpoint::load(&dir, &device, false).err().expect("truncated").to_string();
        assert!(e.contains("cut short"), "{e}");
        // A config of another preset with these weights (and their sha recorded): shapes do not fit.
        std::fs::write(&model, &bytes).unwrap();
        let other = SpagnnConfig { variant: crate::Variant::Spagnn, ..SpagnnConfig::cpu(input()) };
        std::fs::write(dir.join(checkpoint::CONFIG_FILE), serde_json::to_vec(&other).unwrap()).unwrap();
        let e = checkpoint::load(&dir, &device, false).err().expect("other preset").to_string();
        assert!(e.contains("do not fit config.json (preset cpu") && e.contains("shape"), "{e}");
        // Garbage as weights, with a matching sha: not a weight file.
        let garbage = b"not a burnpack file at all".to_vec();
        std::fs::write(&model, &garbage).unwrap();
        let mut state = checkpoint::load_state(&dir).unwrap();
        state.model_sha256 = checkpoint::sha256_hex(&garbage);
        std::fs::write(dir.join(checkpoint::STATE_FILE), serde_json::to_vec(&state).unwrap()).unwrap();
        std::fs::write(dir.join(checkpoint::CONFIG_FILE), serde_json::to_vec(&SpagnnConfig::tiny(input())).unwrap()).unwrap();
        let e = checkpoint::load(&dir, &device, false).err().expect("garbage").to_string();
        assert!(e.contains("not a burnpack weight file"), "{e}");
        // A config that is not JSON of a model.
        std::fs::write(dir.join(checkpoint::CONFIG_FILE), b"{\"preset\": 3}").unwrap();
        let e = checkpoint::load(&dir, &device, false).err().expect("bad config").to_string();
        assert!(e.contains("not a model configuration"), "{e}");
        let _ = std::fs::remove_dir_all(dir);
    }
}
