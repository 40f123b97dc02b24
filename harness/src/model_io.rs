//! The seam between sensor_sim / metrics and the model (siblings that do not know each other): the model's
//! input geometry from a BEV grid, its input tensors from a voxelized history and a map raster, training samples
//! read from a training set through sensor_sim's reader, and detections moved from the LiDAR frame to the
//! world frame as `frames.jsonl` records.

/// The model's compute backend: `--backend NAME` when given, else `INTERPLAY_BACKEND`, else `flex`.
pub fn compute(flag: Option<&str>) -> anyhow::Result<(spagnn::Compute, spagnn::Device)> {
    let c = match flag {
        Some(name) => name.parse::<spagnn::Compute>().map_err(|e| anyhow::anyhow!("--backend: {e}"))?,
        None => spagnn::Compute::from_env().map_err(anyhow::Error::msg)?,
    };
    let device = c.device().map_err(anyhow::Error::msg)?;
    Ok((c, device))
}

use std::collections::HashMap;
use std::path::Path;

use anyhow::{Context, Result, bail};
use metrics::{ActorRecord, BoxRecord, DetectionRecord, EgoPose, ForecastStep, FrameRecord};
use scene::Pose2;
use sensor_sim::dataset::Dataset;
use sensor_sim::{BevGrid, EgoFromLidar, FlatGround, LidarProfile, Rigid2, Sweep, SweepHistory, Tensor3, voxelize};
use spagnn::{ActorTarget, BevBox, DetectionForecast, InputConfig, SampleInput, TrainSample};

/// The model input geometry of a grid with `map_channels` map channels.
pub fn input_config(grid: &BevGrid, map_channels: usize) -> InputConfig {
    InputConfig {
        lidar_channels: grid.channels(),
        map_channels,
        nx: grid.nx(),
        ny: grid.ny(),
        x_min_m: grid.x_min_m as f32,
        y_min_m: grid.y_min_m as f32,
        voxel_m: grid.voxel_xy_m as f32,
    }
}

/// The model input of a voxelized history and a map raster (any non-zero map value is 1).
pub fn sample_input(bev: Tensor3<f32>, map: &Tensor3<u8>) -> SampleInput {
    SampleInput { lidar: bev.data, map: map.data.iter().map(|&v| f32::from(u8::from(v > 0))).collect() }
}

/// The LiDAR mount of a profile.
pub fn mount_of(profile: &LidarProfile) -> EgoFromLidar {
    let m = profile.mount;
    EgoFromLidar::new(m.x_m, m.y_m, m.z_m, m.yaw_deg.to_radians())
}

/// A detection and its forecast in the world frame.
pub fn to_world(d: &DetectionForecast, world_from_lidar: &Rigid2) -> DetectionRecord {
    let rot = world_from_lidar.angle();
    let b = &d.detection.bbox;
    let [x, y] = world_from_lidar.apply(f64::from(b.x), f64::from(b.y));
    let (c, s) = (rot.cos(), rot.sin());
    let forecast = d
        .forecast
        .iter()
        .map(|f| {
            let [mx, my] = world_from_lidar.apply(f64::from(f.mu_x), f64::from(f.mu_y));
            let (sx, sy, rho) = (f64::from(f.sigma_x), f64::from(f.sigma_y), f64::from(f.rho));
            let (a, off, e) = (sx * sx, rho * sx * sy, sy * sy);
            let vx = c * c * a - 2.0 * c * s * off + s * s * e;
            let vy = s * s * a + 2.0 * c * s * off + c * c * e;
            let cov = c * s * (a - e) + (c * c - s * s) * off;
            let (nsx, nsy) = (vx.max(1e-12).sqrt(), vy.max(1e-12).sqrt());
            ForecastStep {
                t: (f64::from(f.t) * 10.0).round() / 10.0,
                mu_x: mx,
                mu_y: my,
                sigma_x: nsx,
                sigma_y: nsy,
                rho: (cov / (nsx * nsy)).clamp(-0.999_999, 0.999_999),
                eta: scene::wrap_angle(f64::from(f.eta) + rot),
                kappa: f64::from(f.kappa),
            }
        })
        .collect();
    DetectionRecord {
        score: f64::from(d.detection.score),
        bbox: BoxRecord { x, y, heading: scene::wrap_angle(f64::from(b.heading) + rot), length: f64::from(b.length), width: f64::from(b.width) },
        gt_id: None,
        forecast,
    }
}

/// One sample of a training set: the model's sample, plus what validation needs to build a world-frame record.
pub struct LoadedSample {
    /// For the model.
    pub sample: TrainSample,
    /// Sequence name.
    pub sequence: String,
    /// Frame index within the sequence.
    pub frame: u64,
    /// The LiDAR's world pose at this frame.
    pub world_from_lidar: Rigid2,
    /// Every actor of the frame (world frame), as `frames.jsonl` ground truth.
    pub actors: Vec<ActorRecord>,
    /// The ego pose.
    pub ego: Pose2,
}

/// A training set opened for the model: the reader, its grid, mount and poses.
pub struct TrainSet {
    /// The reader.
    pub dataset: Dataset,
    /// The grid the set was made with.
    pub grid: BevGrid,
    /// The model input it gives.
    pub input: InputConfig,
    mount: EgoFromLidar,
    poses: HashMap<String, Vec<Pose2>>,
}

fn parse_poses(path: &Path) -> Result<Vec<Pose2>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            let v: Vec<f64> = l.split_whitespace().map(str::parse).collect::<Result<_, _>>().with_context(|| format!("{}:{}: not numbers", path.display(), i + 1))?;
            if v.len() != 12 || v.iter().any(|x| !x.is_finite()) {
                bail!("{}:{}: expected 12 finite numbers (3 x 4 world_from_ego), got {}", path.display(), i + 1, v.len());
            }
            Ok(Pose2::new(v[3], v[7], v[4].atan2(v[0])))
        })
        .collect()
}

/// `<seq>_<frame>` -> `(seq, frame)`.
pub fn split_id(id: &str) -> Result<(&str, u64)> {
    let (seq, frame) = id.rsplit_once('_').with_context(|| format!("sample id '{id}' is not <sequence>_<frame>"))?;
    Ok((seq, frame.parse().with_context(|| format!("sample id '{id}': frame '{frame}' is not a number"))?))
}

impl TrainSet {
    /// Opens `dir`.
    pub fn open(dir: &Path) -> Result<Self> {
        let dataset = Dataset::open(dir).with_context(|| format!("opening the training set {}", dir.display()))?;
        let grid = dataset.manifest.grid.clone();
        grid.validate().with_context(|| format!("{}: manifest grid", dir.display()))?;
        let profile: LidarProfile = serde_json::from_value(dataset.manifest.lidar.clone()).with_context(|| format!("{}: manifest lidar profile", dir.display()))?;
        let input = input_config(&grid, dataset.manifest.map_channels.len());
        let mut poses = HashMap::new();
        for s in &dataset.manifest.sequences {
            poses.insert(s.name.clone(), parse_poses(&dir.join("poses").join(format!("{}.txt", s.name)))?);
        }
        Ok(Self { dataset, grid, input, mount: mount_of(&profile), poses })
    }

    /// Sample ids of a split.
    pub fn ids(&self, split: &str) -> Result<Vec<String>> {
        Ok(self.dataset.ids(split)?)
    }

    /// Loads sample `id`: voxelizes its sweep with the `sweeps - 1` before it (each read from its own points
    /// file, moved by the poses), reads its map raster and its tracks.
    pub fn load(&self, id: &str) -> Result<LoadedSample> {
        let (seq, frame) = split_id(id)?;
        let poses = self.poses.get(seq).with_context(|| format!("sample {id}: sequence {seq} is not in the manifest"))?;
        let pose = *poses.get(frame as usize).with_context(|| format!("sample {id}: no pose for frame {frame} in poses/{seq}.txt"))?;
        let current = self.dataset.sample(id)?;
        let mut history = SweepHistory::for_grid(&self.grid);
        let first = frame.saturating_sub(self.grid.sweeps as u64 - 1);
        for k in first..frame {
            let Ok(past) = self.dataset.sample(&sensor_sim::dataset::sample_id(seq, k)) else { continue };
            let ego = poses[k as usize];
            history.push(Sweep { t: k as f64 * 0.1, ego, points: past.points, ..Sweep::default() });
        }
        history.push(Sweep { t: frame as f64 * 0.1, ego: pose, points: current.points, ..Sweep::default() });
        let (bev, _) = voxelize(&self.grid, &history, &self.mount, &FlatGround(0.0))?;
        let [c, h, w] = [current.map_shape[0], current.map_shape[1], current.map_shape[2]];
        if (h, w) != (self.grid.ny(), self.grid.nx()) {
            bail!("sample {id}: map raster is {h} x {w}, the grid {} x {}", self.grid.ny(), self.grid.nx());
        }
        let map = Tensor3 { shape: [c, h, w], data: current.map };
        let world_from_lidar = self.mount.world_from_lidar(pose);
        let (targets, actors) = parse_tracks(&current.tracks, &world_from_lidar).with_context(|| format!("sample {id}: tracks/{id}.json"))?;
        Ok(LoadedSample { sample: TrainSample { input: sample_input(bev, &map), actors: targets }, sequence: seq.to_string(), frame, world_from_lidar, actors, ego: pose })
    }
}

fn num(v: &serde_json::Value, key: &str) -> Result<f64> {
    let x = v.get(key).and_then(serde_json::Value::as_f64).with_context(|| format!("'{key}' missing or not a number"))?;
    if !x.is_finite() {
        bail!("'{key}' is not finite");
    }
    Ok(x)
}

/// Training targets (visible, inside the grid) and every actor as world-frame ground truth, from a tracks file.
pub fn parse_tracks(tracks: &serde_json::Value, world_from_lidar: &Rigid2) -> Result<(Vec<ActorTarget>, Vec<ActorRecord>)> {
    let list = tracks.get("actors").and_then(serde_json::Value::as_array).context("no 'actors' list")?;
    let mut targets = Vec::new();
    let mut records = Vec::new();
    for (i, a) in list.iter().enumerate() {
        let ctx = || format!("actor {i}");
        let b = a.get("box").with_context(|| format!("actor {i}: no 'box'"))?;
        let (x, y, heading, length, width) = (num(b, "x").with_context(ctx)?, num(b, "y").with_context(ctx)?, num(b, "heading").with_context(ctx)?, num(b, "dx").with_context(ctx)?, num(b, "dy").with_context(ctx)?);
        let visible = a.get("visible").and_then(serde_json::Value::as_bool).unwrap_or(false);
        let in_grid = a.get("in_grid").and_then(serde_json::Value::as_bool).unwrap_or(false);
        let points = a.get("points").and_then(serde_json::Value::as_u64).unwrap_or(0) as u32;
        let id = a.get("id").and_then(serde_json::Value::as_str).unwrap_or_default().to_string();
        let [wx, wy] = world_from_lidar.apply(x, y);
        records.push(ActorRecord {
            id,
            bbox: BoxRecord { x: wx, y: wy, heading: scene::wrap_angle(heading + world_from_lidar.angle()), length, width },
            visible,
            points,
            in_range: in_grid,
        });
        if visible && in_grid {
            let future = a
                .get("future")
                .and_then(serde_json::Value::as_array)
                .map(|f| f.iter().map(|p| Some([num(p, "x").ok()? as f32, num(p, "y").ok()? as f32, num(p, "heading").ok()? as f32])).collect())
                .unwrap_or_default();
            targets.push(ActorTarget { bbox: BevBox { x: x as f32, y: y as f32, heading: heading as f32, length: length as f32, width: width as f32 }, future });
        }
    }
    Ok((targets, records))
}

/// A world-frame `frames.jsonl` record of a loaded sample with the model's detections.
pub fn frame_record(s: &LoadedSample, detections: &[DetectionForecast]) -> FrameRecord {
    FrameRecord {
        frame: s.frame,
        t: (s.frame as f64 * 10.0).round() / 100.0,
        ego: EgoPose { x: s.ego.x, y: s.ego.y, heading: s.ego.heading, in_junction: false },
        actors: s.actors.clone(),
        detections: detections.iter().map(|d| to_world(d, &s.world_from_lidar)).collect(),
    }
}
