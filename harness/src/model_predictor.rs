//! The model as a closed-loop predictor: each frame's sweep joins a sweep history, is voxelized with the past
//! sweeps (ego-motion compensated), the map is rasterized around the ego, the model detects and forecasts in
//! the LiDAR frame, and the results are moved to the world frame. Stage times are kept for the run's summary.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use metrics::DetectionRecord;
use scene::{MapElements, SceneFrame};
use sensor_sim::{BevGrid, EgoFromLidar, FlatGround, MAP_CHANNELS, MapRasterizer, Sweep, SweepHistory, voxelize};
use spagnn::{Device, Spagnn, SpagnnConfig};

use crate::model_io::{input_config, sample_input, to_world};

/// Name of the grid file a training run writes beside its checkpoint.
pub const GRID_FILE: &str = "grid.json";

/// Seconds spent per stage, summed over the frames.
#[derive(Debug, Default, Clone, Copy, serde::Serialize)]
pub struct ModelTimes {
    /// Ego-motion compensation and voxelization of the sweep history.
    pub voxels_s: f64,
    /// Map rasterization.
    pub map_s: f64,
    /// The model (backbone, header, decoding, second stage).
    pub model_s: f64,
}

/// A loaded checkpoint running in the loop.
pub struct ModelPredictor {
    /// Its configuration.
    pub config: SpagnnConfig,
    model: Spagnn,
    device: Device,
    /// The grid it sees.
    pub grid: BevGrid,
    mount: EgoFromLidar,
    rasterizer: MapRasterizer,
    history: SweepHistory,
    /// The checkpoint folder.
    pub dir: PathBuf,
    /// sha256 of its weights.
    pub sha256: String,
    /// Training iterations its weights reached (`state.json`).
    pub iteration: u64,
    /// Stage times so far.
    pub times: ModelTimes,
}

impl ModelPredictor {
    /// Loads the checkpoint in `dir` for a map and a LiDAR mount. Its grid is `dir/grid.json` (written by
    /// `harness train`), else the cpu grid; the model must have been built for it.
    pub fn load(dir: &Path, map: &MapElements, mount: EgoFromLidar, device: Device) -> Result<Self> {
        let loaded = spagnn::checkpoint::load(dir, &device, false).with_context(|| format!("loading the model checkpoint {}", dir.display()))?;
        let grid_path = dir.join(GRID_FILE);
        let grid: BevGrid = if grid_path.is_file() {
            serde_json::from_slice(&std::fs::read(&grid_path).with_context(|| format!("reading {}", grid_path.display()))?).with_context(|| format!("{}: not a grid", grid_path.display()))?
        } else {
            BevGrid::cpu()
        };
        grid.validate().with_context(|| grid_path.display().to_string())?;
        loaded.config.check_input(&input_config(&grid, MAP_CHANNELS.len())).with_context(|| format!("checkpoint {}", dir.display()))?;
        Ok(Self {
            config: loaded.config,
            model: loaded.model,
            device,
            history: SweepHistory::for_grid(&grid),
            grid,
            mount,
            rasterizer: MapRasterizer::new(map),
            dir: dir.to_path_buf(),
            sha256: loaded.model_sha256,
            iteration: loaded.state.iteration,
            times: ModelTimes::default(),
        })
    }

    /// Detections with forecasts (world frame) for `frame`, whose sweep is `sweep`.
    pub fn predict(&mut self, frame: &SceneFrame, sweep: Sweep) -> Result<Vec<DetectionRecord>> {
        let t0 = Instant::now();
        self.history.push(sweep);
        let (bev, _) = voxelize(&self.grid, &self.history, &self.mount, &FlatGround(0.0))?;
        let t1 = Instant::now();
        let map = self.rasterizer.rasterize(&self.grid, frame.ego.pose(), &self.mount, &frame.signals)?;
        let input = sample_input(bev, &map);
        let t2 = Instant::now();
        let dets = self.model.infer(&self.config, &input, &self.device);
        let world_from_lidar = self.mount.world_from_lidar(frame.ego.pose());
        let records = dets.iter().map(|d| to_world(d, &world_from_lidar)).collect();
        let t3 = Instant::now();
        self.times.voxels_s += (t1 - t0).as_secs_f64();
        self.times.map_s += (t2 - t1).as_secs_f64();
        self.times.model_s += (t3 - t2).as_secs_f64();
        Ok(records)
    }
}
