//! Checkpoints: a folder with `config.json` (the [`SpagnnConfig`]), `model.bpk` (the weights, burnpack),
//! `optimizer.bpk` (Adam's state, training checkpoints only) and `state.json` (iteration, loss history and the
//! sha256 of the two weight files), each written to a temporary name and renamed, `state.json` last. A folder
//! whose `state.json` does not match its weight files (a save cut short) is refused with a message saying so,
//! as is one whose weights do not fit its configuration (truncated, from another preset, wrong shapes).

use std::fs;
use std::path::{Path, PathBuf};

use burn::module::{Module, ModuleMapper, ModuleVisitor, Param};
use burn::store::ModuleRecord;
use burn::tensor::{Device, Tensor, TensorData};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::config::SpagnnConfig;
use crate::model::Spagnn;

/// Weights file name.
pub const MODEL_FILE: &str = "model.bpk";
/// Optimizer state file name.
pub const OPTIMIZER_FILE: &str = "optimizer.bpk";
/// Configuration file name.
pub const CONFIG_FILE: &str = "config.json";
/// Training state file name.
pub const STATE_FILE: &str = "state.json";

/// Why a checkpoint could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    File {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The checkpoint's files do not belong together or do not fit its configuration.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

fn file_err(path: &Path, e: impl std::fmt::Display) -> CheckpointError {
    CheckpointError::File { path: path.to_path_buf(), message: e.to_string() }
}

fn invalid(path: &Path, message: impl Into<String>) -> CheckpointError {
    CheckpointError::Invalid { path: path.to_path_buf(), message: message.into() }
}

/// One logged iteration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LossPoint {
    /// Iteration (after the update).
    pub iteration: u64,
    /// Classification term.
    pub cls: f32,
    /// Box regression term.
    pub reg: f32,
    /// Trajectory NLL term.
    pub nll: f32,
    /// Box refinement term (absent: no refiner).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub refine: f32,
    /// Weighted total.
    pub total: f32,
}

fn is_zero(v: &f32) -> bool {
    *v == 0.0
}

/// `state.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct TrainState {
    /// Iterations done.
    pub iteration: u64,
    /// sha256 of `model.bpk`.
    pub model_sha256: String,
    /// sha256 of `optimizer.bpk` (empty when the checkpoint has none).
    pub optimizer_sha256: String,
    /// The training loss per logged iteration.
    pub history: Vec<LossPoint>,
    /// Validation results by iteration (free-form: the harness writes the metrics crate's report).
    pub validation: Vec<serde_json::Value>,
    /// The command line that made it.
    pub command: String,
    /// sha256 of the training set's manifest.
    pub data_manifest_sha256: String,
    /// sha256 of the manifest of each set that added training samples (`harness train --extra-data`), in the
    /// order first used.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub extra_data_manifest_sha256: Vec<String>,
}

/// sha256 of bytes, hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CheckpointError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    fs::write(&tmp, bytes).and_then(|()| fs::rename(&tmp, path)).map_err(|e| {
        let _ = fs::remove_file(&tmp);
        file_err(path, e)
    })
}

/// Saves a checkpoint into `dir` (created if needed): config, weights, optionally optimizer bytes, state.
///
/// A first save that fails (a full disk) removes what it wrote, so the folder never holds a checkpoint that
/// is half there; a later save that fails keeps the previous complete one (its `state.json` is written last).
pub fn save(dir: &Path, cfg: &SpagnnConfig, model: &Spagnn, optimizer: Option<&[u8]>, state: &TrainState) -> Result<TrainState, CheckpointError> {
    let first = !dir.join(STATE_FILE).exists();
    let res = save_files(dir, cfg, model, optimizer, state);
    if res.is_err() && first {
        for f in [CONFIG_FILE, MODEL_FILE, OPTIMIZER_FILE] {
            let _ = fs::remove_file(dir.join(f));
        }
        let _ = fs::remove_dir(dir);
    }
    res
}

fn save_files(dir: &Path, cfg: &SpagnnConfig, model: &Spagnn, optimizer: Option<&[u8]>, state: &TrainState) -> Result<TrainState, CheckpointError> {
    fs::create_dir_all(dir).map_err(|e| file_err(dir, e))?;
    let model_bytes = model.clone().into_record().into_bytes().map_err(|e| file_err(&dir.join(MODEL_FILE), e))?;
    let mut state = state.clone();
    state.model_sha256 = sha256_hex(&model_bytes);
    write_atomic(&dir.join(CONFIG_FILE), &serde_json::to_vec_pretty(cfg).map_err(|e| file_err(&dir.join(CONFIG_FILE), e))?)?;
    write_atomic(&dir.join(MODEL_FILE), &model_bytes)?;
    match optimizer {
        Some(bytes) => {
            state.optimizer_sha256 = sha256_hex(bytes);
            write_atomic(&dir.join(OPTIMIZER_FILE), bytes)?;
        }
        None => {
            state.optimizer_sha256.clear();
            let _ = fs::remove_file(dir.join(OPTIMIZER_FILE));
        }
    }
    write_atomic(&dir.join(STATE_FILE), &serde_json::to_vec_pretty(&state).map_err(|e| file_err(&dir.join(STATE_FILE), e))?)?;
    Ok(state)
}

/// Reads and validates `config.json`.
pub fn load_config(dir: &Path) -> Result<SpagnnConfig, CheckpointError> {
    let path = dir.join(CONFIG_FILE);
    let bytes = fs::read(&path).map_err(|e| file_err(&path, e))?;
    parse_config(&bytes, &path)
}

/// Parses and validates the bytes of a `config.json` (`path` names it in messages).
pub fn parse_config(bytes: &[u8], path: &Path) -> Result<SpagnnConfig, CheckpointError> {
    let cfg: SpagnnConfig = serde_json::from_slice(bytes).map_err(|e| invalid(path, format!("not a model configuration: {e}")))?;
    cfg.validate().map_err(|e| invalid(path, e.to_string()))?;
    Ok(cfg)
}

/// The model of `config` with the weights in `bytes` (a `model.bpk`; `path` names it in messages).
pub fn parse_weights(config: &SpagnnConfig, bytes: Vec<u8>, path: &Path, device: &Device) -> Result<Spagnn, CheckpointError> {
    let record = ModuleRecord::from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes)).map_err(|e| invalid(path, format!("not a burnpack weight file ({e})")))?;
    Spagnn::new(config, device).try_load_record(record).map_err(|e| {
        invalid(path, format!("the weights do not fit config.json (preset {}, variant {}): {}", config.preset, config.variant.name(), first_mismatches(&e.to_string())))
    })
}

/// burn lists every mismatching tensor (hundreds for another preset): the first two and the count say enough.
fn first_mismatches(message: &str) -> String {
    let Some((head, list)) = message.split_once(": [\"") else { return message.to_string() };
    let items: Vec<&str> = list.trim_end_matches("\"]").split("\", \"").collect();
    if items.len() <= 2 {
        return message.to_string();
    }
    format!("{head}: {}; {} (and {} more tensors)", items[0], items[1], items.len() - 2)
}

/// Reads `state.json`.
pub fn load_state(dir: &Path) -> Result<TrainState, CheckpointError> {
    let path = dir.join(STATE_FILE);
    let bytes = fs::read(&path).map_err(|e| file_err(&path, e))?;
    parse_state(&bytes, &path)
}

/// Parses the bytes of a `state.json` (`path` names it in messages).
pub fn parse_state(bytes: &[u8], path: &Path) -> Result<TrainState, CheckpointError> {
    serde_json::from_slice(bytes).map_err(|e| invalid(path, format!("not a training state: {e}")))
}

/// A loaded checkpoint.
pub struct Loaded {
    /// Its configuration.
    pub config: SpagnnConfig,
    /// The model with the checkpoint's weights.
    pub model: Spagnn,
    /// Its state.
    pub state: TrainState,
    /// The optimizer bytes, when present and asked for.
    pub optimizer: Option<Vec<u8>>,
    /// sha256 of the weights.
    pub model_sha256: String,
}

/// Loads `dir` onto `device`; with `optimizer`, also the optimizer state when the folder has one (a shipped
/// checkpoint keeps only the weights: `optimizer` is then `None`).
pub fn load(dir: &Path, device: &Device, optimizer: bool) -> Result<Loaded, CheckpointError> {
    if !dir.is_dir() {
        return Err(file_err(dir, "no such checkpoint folder"));
    }
    let config = load_config(dir)?;
    let state = load_state(dir)?;
    let model_path = dir.join(MODEL_FILE);
    let bytes = fs::read(&model_path).map_err(|e| file_err(&model_path, e))?;
    let model_sha256 = sha256_hex(&bytes);
    if model_sha256 != state.model_sha256 {
        return Err(invalid(&model_path, format!("its sha256 {model_sha256} is not the {} that state.json recorded: the save was cut short or the file was replaced", state.model_sha256)));
    }
    let model = parse_weights(&config, bytes, &model_path, device)?;
    let optimizer = if optimizer && dir.join(OPTIMIZER_FILE).is_file() {
        let path = dir.join(OPTIMIZER_FILE);
        let bytes = fs::read(&path).map_err(|e| file_err(&path, e))?;
        if sha256_hex(&bytes) != state.optimizer_sha256 {
            return Err(invalid(&path, "its sha256 is not the one state.json recorded: the save was cut short"));
        }
        Some(bytes)
    } else {
        None
    };
    Ok(Loaded { config, model, state, optimizer, model_sha256 })
}

/// Every float parameter of a module, in visiting order, as (shape, values).
struct Collect(Vec<(Vec<usize>, Vec<f32>)>);

impl ModuleVisitor for Collect {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let t = param.val();
        let shape = t.dims().to_vec();
        let values = t.into_data().convert::<f32>().try_to_vec::<f32>().unwrap_or_default();
        self.0.push((shape, values));
    }
}

/// Replaces the float parameters, in visiting order, by the given values.
struct Replace(std::vec::IntoIter<Vec<f32>>);

impl ModuleMapper for Replace {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let Some(values) = self.0.next() else { return param };
        param.map(|t| {
            let dims = t.dims();
            Tensor::<D>::from_data(TensorData::new(values, dims), &t.device())
        })
    }
}

/// The mean of the weights of `models` (one configuration), parameter by parameter, summed in f64 in the order
/// given: Polyak averaging of checkpoints along one run. GroupNorm keeps no running statistics, so the mean
/// needs nothing recomputed. Errors when the models do not have the same parameters.
pub fn average_models(models: &[Spagnn]) -> Result<Spagnn, String> {
    let Some(first) = models.first() else { return Err("no models to average".into()) };
    let collected: Vec<Vec<(Vec<usize>, Vec<f32>)>> = models
        .iter()
        .map(|m| {
            let mut c = Collect(Vec::new());
            m.visit(&mut c);
            c.0
        })
        .collect();
    let reference = &collected[0];
    for (k, c) in collected.iter().enumerate().skip(1) {
        if c.len() != reference.len() || c.iter().zip(reference).any(|(a, b)| a.0 != b.0 || a.1.len() != b.1.len()) {
            return Err(format!("model {} has other parameters than model 0", k + 1));
        }
    }
    let n = models.len() as f64;
    let means: Vec<Vec<f32>> = (0..reference.len())
        .map(|i| {
            (0..reference[i].1.len())
                .map(|j| (collected.iter().map(|c| c[i].1[j] as f64).sum::<f64>() / n) as f32)
                .collect()
        })
        .collect();
    Ok(first.clone().map(&mut Replace(means.into_iter())))
}

/// Averages the checkpoints in `dirs` (one configuration, one training set) into `out`, a new folder: their mean
/// weights ([`average_models`]), the state of the one with the most iterations (its iteration, loss history and
/// validations) with `command` added to its commands, no optimizer state. `out` must not hold a checkpoint.
pub fn average(dirs: &[PathBuf], out: &Path, device: &Device, command: &str) -> Result<TrainState, CheckpointError> {
    if dirs.len() < 2 {
        return Err(invalid(out, "averaging needs at least two checkpoints"));
    }
    if out.join(STATE_FILE).exists() {
        return Err(invalid(out, "already holds a checkpoint: choose another output folder"));
    }
    let loaded: Vec<Loaded> = dirs.iter().map(|d| load(d, device, false)).collect::<Result<_, _>>()?;
    let first = &loaded[0];
    for (dir, l) in dirs.iter().zip(&loaded).skip(1) {
        if l.config != first.config {
            return Err(invalid(&dir.join(CONFIG_FILE), format!("its configuration differs from {}'s", dirs[0].display())));
        }
        if (&l.state.data_manifest_sha256, &l.state.extra_data_manifest_sha256) != (&first.state.data_manifest_sha256, &first.state.extra_data_manifest_sha256) {
            return Err(invalid(&dir.join(STATE_FILE), format!("it was trained on other data than {}", dirs[0].display())));
        }
    }
    let models: Vec<Spagnn> = loaded.iter().map(|l| l.model.clone()).collect();
    let mean = average_models(&models).map_err(|e| invalid(out, e))?;
    let last = loaded.iter().max_by_key(|l| l.state.iteration).unwrap_or(first);
    let mut state = last.state.clone();
    state.command = if state.command.is_empty() { command.to_string() } else { format!("{}\n{command}", state.command) };
    save(out, &first.config, &mean, None, &state)
}

/// `model` (of `config`, sensor rays off) as a model of the same configuration with sensor rays on: every
/// parameter as it was, the LiDAR stem's kernel widened by the ray channels with zero weights, so that the new
/// model's outputs equal the old one's until training moves them. Errors when the rays are already on.
pub fn with_sensor_rays(config: &SpagnnConfig, model: &Spagnn, gain: f32, device: &Device) -> Result<(SpagnnConfig, Spagnn), String> {
    if config.sensor_rays {
        return Err("the model already reads the sensor-ray channels".into());
    }
    let wide_cfg = SpagnnConfig { sensor_rays: true, sensor_ray_gain: gain, ..config.clone() };
    // The rays come last in the stem.
    widen_lidar_stem(config, model, wide_cfg, config.lidar_stem_channels(), device)
}

/// `model` (of `config`, free space off) with the free-space channel on ([`crate::free_space`], `bins` azimuth
/// bins, the newest sweep's `slices` height slices), the stem's new weights zero as in [`with_sensor_rays`].
pub fn with_free_space(config: &SpagnnConfig, model: &Spagnn, fs: crate::config::FreeSpaceConfig, device: &Device) -> Result<(SpagnnConfig, Spagnn), String> {
    if config.free_space.is_some() {
        return Err("the model already reads the free-space channel".into());
    }
    let wide_cfg = SpagnnConfig { free_space: Some(fs), ..config.clone() };
    // Free space sits right after the occupancy, before any sensor rays.
    widen_lidar_stem(config, model, wide_cfg, config.input.lidar_channels, device)
}

/// `model` as a model of `wide_cfg`, whose LiDAR stem reads more channels, inserted at stem channel `at`: every
/// other parameter as it was, the new channels' weights zero.
fn widen_lidar_stem(config: &SpagnnConfig, model: &Spagnn, wide_cfg: SpagnnConfig, at: usize, device: &Device) -> Result<(SpagnnConfig, Spagnn), String> {
    wide_cfg.validate().map_err(|e| e.to_string())?;
    let wide = Spagnn::new(&wide_cfg, device);
    let mut old = Collect(Vec::new());
    model.visit(&mut old);
    let mut new = Collect(Vec::new());
    wide.visit(&mut new);
    if old.0.len() != new.0.len() {
        return Err(format!("{} parameters, the widened model has {}", old.0.len(), new.0.len()));
    }
    let (cin, cout) = (config.lidar_stem_channels(), wide_cfg.lidar_stem_channels());
    let extra = cout - cin;
    let mut widened = 0;
    let mut values = Vec::with_capacity(old.0.len());
    for ((old_shape, old_values), (new_shape, _)) in old.0.into_iter().zip(&new.0) {
        if &old_shape == new_shape {
            values.push(old_values);
        } else if let ([o, c, kh, kw], [o2, c2, kh2, kw2]) = (old_shape.as_slice(), new_shape.as_slice())
            && (o, kh, kw) == (o2, kh2, kw2)
            && *c == cin
            && *c2 == cout
        {
            let k = kh * kw;
            let mut v = vec![0.0f32; o * c2 * k];
            for oi in 0..*o {
                let (src, dst) = (&old_values[oi * c * k..(oi + 1) * c * k], &mut v[oi * c2 * k..(oi + 1) * c2 * k]);
                dst[..at * k].copy_from_slice(&src[..at * k]);
                dst[(at + extra) * k..].copy_from_slice(&src[at * k..]);
            }
            values.push(v);
            widened += 1;
        } else {
            return Err(format!("a parameter of shape {old_shape:?} became {new_shape:?}: only the LiDAR stem may widen"));
        }
    }
    if widened != 1 {
        return Err(format!("{widened} kernels widened, expected the LiDAR stem's alone"));
    }
    Ok((wide_cfg, wide.map(&mut Replace(values.into_iter()))))
}

/// `harness add-free-space`: the checkpoint in `dir` with the free-space channel on ([`with_free_space`])
/// written into `out`, as [`add_sensor_rays`] does.
pub fn add_free_space(dir: &Path, out: &Path, fs: crate::config::FreeSpaceConfig, device: &Device, command: &str) -> Result<TrainState, CheckpointError> {
    widen_checkpoint(dir, out, command, device, |cfg, model| with_free_space(cfg, model, fs, device))
}

/// `dir`'s checkpoint passed through `widen`, written into the new folder `out` with `dir`'s state and
/// `command` added, without optimizer state.
fn widen_checkpoint(
    dir: &Path,
    out: &Path,
    command: &str,
    device: &Device,
    widen: impl FnOnce(&SpagnnConfig, &Spagnn) -> Result<(SpagnnConfig, Spagnn), String>,
) -> Result<TrainState, CheckpointError> {
    if out.join(STATE_FILE).exists() {
        return Err(invalid(out, "already holds a checkpoint: choose another output folder"));
    }
    let loaded = load(dir, device, false)?;
    // The checkpoint folder, not its config.json, is what the addition does not fit (it already has the part, or
    // its voxel is larger than the window asked for): config.json itself read fine.
    let (cfg, model) = widen(&loaded.config, &loaded.model).map_err(|e| invalid(dir, e))?;
    let mut state = loaded.state.clone();
    state.command = if state.command.is_empty() { command.to_string() } else { format!("{}\n{command}", state.command) };
    save(out, &cfg, &model, None, &state)
}

/// `harness add-refiner`: the checkpoint in `dir` with a fresh box refiner of `refine` ([`crate::refine`], its
/// last layer zero: the same boxes as before; weights drawn from `seed`) and `train.refine_only` on, written into
/// `out` as [`add_sensor_rays`] does, so that `train --resume` on `out` trains the refiner alone.
pub fn add_refiner(dir: &Path, out: &Path, refine: crate::config::RefineConfig, seed: u64, device: &Device, command: &str) -> Result<TrainState, CheckpointError> {
    widen_checkpoint(dir, out, command, device, |cfg, model| {
        if cfg.refine.is_some() {
            return Err("the model already has a box refiner".into());
        }
        let mut cfg = SpagnnConfig { refine: Some(refine), ..cfg.clone() };
        cfg.train.refine_only = true;
        cfg.validate().map_err(|e| e.to_string())?;
        device.seed(seed);
        let model = model.clone().with_refiner(&cfg, device).with_numbered_params();
        Ok((cfg, model))
    })
}

/// `harness add-rays`: the checkpoint in `dir` with sensor rays on ([`with_sensor_rays`]) written into `out`, a
/// new folder, with `dir`'s state (iteration, history, data hashes) and `command` added; no optimizer state, so
/// `train --resume` continues from it with a fresh Adam state.
pub fn add_sensor_rays(dir: &Path, out: &Path, gain: f32, device: &Device, command: &str) -> Result<TrainState, CheckpointError> {
    widen_checkpoint(dir, out, command, device, |cfg, model| with_sensor_rays(cfg, model, gain, device))
}

#[cfg(test)]
mod ray_tests {
    use super::*;
    use crate::config::{InputConfig, sensor_ray_channels};

    fn input() -> InputConfig {
        InputConfig { lidar_channels: 4, map_channels: 2, nx: 40, ny: 24, x_min_m: -8.0, y_min_m: -4.8, voxel_m: 0.4 }
    }

    #[test]
    fn ray_channels_closed_form() {
        let i = input();
        let r = sensor_ray_channels(&i, 1.0);
        assert_eq!(sensor_ray_channels(&i, 30.0), r.iter().map(|v| v * 30.0).collect::<Vec<f32>>());
        let plane = i.nx * i.ny;
        assert_eq!(r.len(), 3 * plane);
        // Cell (ix 39, iy 12): centre (7.8, 0.2).
        let k = 12 * i.nx + 39;
        let (x, y) = (7.8f64, 0.2f64);
        let range = x.hypot(y);
        let r_max = 7.8f64.hypot(4.6);
        assert!((f64::from(r[k]) - x / range).abs() < 1e-6);
        assert!((f64::from(r[plane + k]) - y / range).abs() < 1e-6);
        assert!((f64::from(r[2 * plane + k]) - range / r_max).abs() < 1e-6);
        // Cell (0, 0): centre (-7.8, -4.6), the farthest.
        assert!((r[2 * plane] - 1.0).abs() < 1e-6);
        assert!((f64::from(r[0]) + 7.8 / r_max).abs() < 1e-6);
    }

    #[test]
    fn widening_keeps_the_outputs_and_refuses_twice() {
        let device = Device::flex();
        let cfg = SpagnnConfig::tiny(input());
        let model = Spagnn::new(&cfg, &device);
        let (wide_cfg, wide) = with_sensor_rays(&cfg, &model, 30.0, &device).unwrap();
        assert!(wide_cfg.sensor_rays && !cfg.sensor_rays);
        let plane = 24 * 40;
        let lidar: Vec<f32> = (0..4 * plane).map(|k| ((k * 7919) % 13 == 0) as u8 as f32).collect();
        let map: Vec<f32> = (0..2 * plane).map(|k| ((k * 31) % 5) as f32 / 4.0).collect();
        let run = |m: &Spagnn| {
            let l = Tensor::<4>::from_data(TensorData::new(lidar.clone(), [1, 4, 24, 40]), &device);
            let mp = Tensor::<4>::from_data(TensorData::new(map.clone(), [1, 2, 24, 40]), &device);
            let out = m.header(l, mp);
            (out.logits.into_data().try_to_vec::<f32>().unwrap(), out.boxes.into_data().try_to_vec::<f32>().unwrap())
        };
        // The widened stem reads 4 + 3 channels (a stem of 4 would fail on the appended rays), with zero weights
        // on the rays: the same outputs, bit for bit.
        assert_eq!(run(&model), run(&wide));
        assert!(with_sensor_rays(&wide_cfg, &wide, 1.0, &device).unwrap_err().contains("already"));
        assert!(with_sensor_rays(&cfg, &model, f32::NAN, &device).unwrap_err().contains("sensor_ray_gain"));
        // Free space goes between the occupancy and the rays: widening the ray model moves the ray weights up by
        // one channel, so the outputs stay the same (a free-space channel inserted elsewhere would meet a ray
        // weight and change them).
        let fs = crate::config::FreeSpaceConfig { slices: 2, ground_slices: 1, azimuth_bins: 720 };
        let (both_cfg, both) = with_free_space(&wide_cfg, &wide, fs, &device).unwrap();
        assert_eq!(both_cfg.lidar_stem_channels(), 4 + 1 + 3);
        assert_eq!(run(&wide), run(&both));
        assert!(with_free_space(&both_cfg, &both, fs, &device).unwrap_err().contains("already"));
        let bad = crate::config::FreeSpaceConfig { slices: 5, ground_slices: 1, azimuth_bins: 720 };
        assert!(with_free_space(&cfg, &model, bad, &device).unwrap_err().contains("slices"));
        // And on the plain model.
        let (_, free_only) = with_free_space(&cfg, &model, fs, &device).unwrap();
        assert_eq!(run(&model), run(&free_only));
    }
}
