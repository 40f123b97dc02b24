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

use crate::model_io::{input_config, sample_input, test_time_turns, to_world, turned_input};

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
        let turned: Vec<(spagnn::SampleInput, f32)> = test_time_turns(&self.config)
            .into_iter()
            .map(|(voxelize_at, back)| turned_input(&self.grid, &self.history, &self.mount, &map, voxelize_at).map(|t| (t, back)))
            .collect::<Result<_>>()?;
        let input = sample_input(bev, &map);
        let t2 = Instant::now();
        let dets = self.model.infer_views(&self.config, &input, &turned, &self.device);
        let world_from_lidar = self.mount.world_from_lidar(frame.ego.pose());
        let records = dets.iter().map(|d| to_world(d, &world_from_lidar)).collect();
        let t3 = Instant::now();
        self.times.voxels_s += (t1 - t0).as_secs_f64();
        self.times.map_s += (t2 - t1).as_secs_f64();
        self.times.model_s += (t3 - t2).as_secs_f64();
        Ok(records)
    }
}

#[cfg(test)]
mod tests {
    use spagnn::{BevBox, SampleInput, Spagnn};

    /// The shipped second stages are different predictors, not one model under several names: on the same
    /// input, through the backbone each group shares (frozen, identical features), their forecasts for the same
    /// three boxes differ pairwise. Table III's six share iteration 98000's backbone (`spagnn_cpu_98000`, the
    /// main job's model until the fortieth session); Table I's end-to-end rows share the one they were trained on
    /// (iteration 83000's, see models/README.md).
    #[test]
    fn the_shipped_second_stages_forecast_differently_from_one_shared_backbone() {
        let table3 =
            ["mlp_cpu", "mlp_rroi_cpu", "gnn_cpu", "gnn_global_boxes_cpu", "gnn_relative_boxes_cpu", "spagnn_stage2_cpu"];
        second_stages_differ_on_one_backbone("Table III", Some("spagnn_cpu_98000"), &table3);
        second_stages_differ_on_one_backbone("Table I", None, &["e2e_slstm_cpu", "e2e_csp_cpu", "e2e_carnet_cpu"]);
    }

    /// Every row's backbone gives `backbone`'s features (the first row's when `None`), and the rows' forecasts
    /// differ pairwise. Names are folders under `models/`.
    fn second_stages_differ_on_one_backbone(group: &str, backbone: Option<&str>, rows: &[&str]) {
        let root = traffic::pyenv::project_root().join("models");
        let device = spagnn::Compute::Flex.device().unwrap();
        let mut features: Option<Vec<f32>> = None;
        let mut outputs: Vec<(&str, Vec<f32>)> = Vec::new();
        let boxes = [
            BevBox { x: 8.0, y: 1.6, heading: 0.0, length: 4.5, width: 1.8 },
            BevBox { x: 20.0, y: -1.6, heading: std::f32::consts::PI, length: 4.9, width: 1.95 },
            BevBox { x: 1.6, y: 12.0, heading: -std::f32::consts::FRAC_PI_2, length: 4.5, width: 1.8 },
        ];
        let reference = backbone.unwrap_or(rows[0]);
        for (name, is_row) in backbone.into_iter().map(|b| (b, false)).chain(rows.iter().map(|r| (*r, true))) {
            let loaded = spagnn::checkpoint::load(&root.join(name), &device, false).unwrap_or_else(|e| panic!("{name}: {e}"));
            let c = &loaded.config;
            let (nx, ny) = (c.input.nx, c.input.ny);
            // Occupied columns under the three boxes in every sweep and height slice; an empty map.
            let mut lidar = vec![0.0f32; c.input.lidar_channels * ny * nx];
            for b in &boxes {
                let ix = ((b.x - c.input.x_min_m) / c.input.voxel_m) as usize;
                let iy = ((b.y - c.input.y_min_m) / c.input.voxel_m) as usize;
                for ch in (0..c.input.lidar_channels).step_by(3) {
                    for dy in 0..4 {
                        for dx in 0..10 {
                            lidar[(ch * ny + iy + dy - 2) * nx + ix + dx - 5] = 1.0;
                        }
                    }
                }
            }
            let input = SampleInput { lidar, map: vec![0.0; c.input.map_channels * ny * nx] };
            let (l, m) = Spagnn::input_tensors(c, &[&input], &device);
            let f = loaded.model.header(l, m).features;
            let f_values: Vec<f32> = f.clone().into_data().try_to_vec::<f32>().unwrap();
            match &features {
                None => features = Some(f_values),
                Some(first) => assert!(first == &f_values, "{group}: {name}'s backbone is not {reference}'s"),
            }
            if !is_row {
                continue;
            }
            let o: Vec<f32> = loaded.model.forecast_states(f, &boxes).into_data().try_to_vec::<f32>().unwrap();
            assert_eq!(o.len(), boxes.len() * c.future_steps * 7, "{name}");
            assert!(o.iter().all(|v| v.is_finite()), "{name}");
            outputs.push((name, o));
        }
        for (i, (a, x)) in outputs.iter().enumerate() {
            for (b, y) in &outputs[i + 1..] {
                let diff = x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0f32, f32::max);
                assert!(diff > 1e-2, "{a} and {b} forecast the same (max difference {diff})");
            }
        }
    }
}
