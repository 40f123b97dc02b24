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
    let device = c.usable_device().map_err(anyhow::Error::msg)?;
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

    /// Refuses a sample id whose sequence or frame the set does not have (before any work is done on it).
    pub fn check_id(&self, id: &str) -> Result<()> {
        let (seq, frame) = split_id(id)?;
        let poses = self.poses.get(seq).with_context(|| format!("sample {id}: sequence {seq} is not in the manifest"))?;
        if frame as usize >= poses.len() {
            bail!("sample {id}: no pose for frame {frame} in poses/{seq}.txt ({} frames)", poses.len());
        }
        Ok(())
    }

    /// Loads sample `id`: voxelizes its sweep with the `sweeps - 1` before it (each read from its own points
    /// file, moved by the poses), reads its map raster and its tracks.
    pub fn load(&self, id: &str) -> Result<LoadedSample> {
        self.load_turned(id, 0.0)
    }

    /// [`load`](Self::load) with the whole scene turned by `theta` radians (counter-clockwise) about the LiDAR's
    /// vertical axis: the training-time global rotation of PIXOR / PointPillars. Every sweep's returns, moved
    /// into the current LiDAR frame, the map raster (nearest cell), and the training targets (boxes and futures)
    /// turn together; the targets are the visible actors whose turned centre lies in the grid (so an actor
    /// turned in from outside is labelled, one turned out is not). The map has no cells where the turned grid
    /// leaves the stored one (its corners). The world-frame `actors` are the unturned ground truth. `theta` 0
    /// is `load` exactly.
    pub fn load_turned(&self, id: &str, theta: f64) -> Result<LoadedSample> {
        let (seq, frame) = split_id(id)?;
        let poses = self.poses.get(seq).with_context(|| format!("sample {id}: sequence {seq} is not in the manifest"))?;
        let pose = *poses.get(frame as usize).with_context(|| format!("sample {id}: no pose for frame {frame} in poses/{seq}.txt"))?;
        let current = self.dataset.sample(id)?;
        let turn = Rigid2::from_pose(Pose2::new(0.0, 0.0, theta));
        let turned = theta != 0.0;
        // Turned, every sweep is moved into the current LiDAR frame here and turned, and carries the current
        // pose, so that voxelize moves none of them again.
        let sweep = |t: f64, ego: Pose2, points: Vec<[f32; 4]>| {
            if turned {
                return turned_sweep(t, ego, points, pose, &self.mount, &turn);
            }
            Sweep { t, ego, points, ..Sweep::default() }
        };
        let mut history = SweepHistory::for_grid(&self.grid);
        let first = frame.saturating_sub(self.grid.sweeps as u64 - 1);
        for k in first..frame {
            let Ok(past) = self.dataset.sample(&sensor_sim::dataset::sample_id(seq, k)) else { continue };
            history.push(sweep(k as f64 * 0.1, poses[k as usize], past.points));
        }
        history.push(sweep(frame as f64 * 0.1, pose, current.points));
        let (bev, _) = voxelize(&self.grid, &history, &self.mount, &FlatGround(0.0))?;
        let [c, h, w] = [current.map_shape[0], current.map_shape[1], current.map_shape[2]];
        if (h, w) != (self.grid.ny(), self.grid.nx()) {
            bail!("sample {id}: map raster is {h} x {w}, the grid {} x {}", self.grid.ny(), self.grid.nx());
        }
        let mut map = Tensor3 { shape: [c, h, w], data: current.map };
        let world_from_lidar = self.mount.world_from_lidar(pose);
        // Turned, every visible actor is a candidate target: whether it is in the grid is decided after the turn.
        let (mut targets, actors) = parse_tracks_where(&current.tracks, &world_from_lidar, |visible, in_grid| visible && (turned || in_grid)).with_context(|| format!("sample {id}: tracks/{id}.json"))?;
        if turned {
            map = turn_raster(&map, &self.grid, theta);
            targets = turn_targets(targets, &self.grid, theta);
        }
        Ok(LoadedSample { sample: TrainSample { input: sample_input(bev, &map), actors: targets }, sequence: seq.to_string(), frame, world_from_lidar, actors, ego: pose })
    }
}

/// A sweep taken at ego pose `ego` moved into the LiDAR frame of ego pose `current` and turned by `turn` there;
/// it carries `current` as its pose, so that voxelize moves it no further.
fn turned_sweep(t: f64, ego: Pose2, mut points: Vec<[f32; 4]>, current: Pose2, mount: &EgoFromLidar, turn: &Rigid2) -> Sweep {
    let m = turn.compose(&sensor_sim::current_lidar_from_past_lidar(current, ego, mount));
    for p in &mut points {
        let [x, y] = m.apply(f64::from(p[0]), f64::from(p[1]));
        (p[0], p[1]) = (x as f32, y as f32);
    }
    Sweep { t, ego: current, points, ..Sweep::default() }
}

/// The model's input of the scene that `history` (newest sweep: the current frame) and `map` (its raster) show,
/// turned by `theta` radians about the LiDAR origin: each sweep's returns turned and voxelized again, the raster
/// turned by [`turn_raster`]. What [`TrainSet::load_turned`] builds from a stored sample, from a live history.
pub fn turned_input(grid: &BevGrid, history: &SweepHistory, mount: &EgoFromLidar, map: &Tensor3<u8>, theta: f64) -> Result<SampleInput> {
    let Some(current) = history.current().map(|s| s.ego) else { bail!("no sweep to turn") };
    let turn = Rigid2::from_pose(Pose2::new(0.0, 0.0, theta));
    let mut turned = SweepHistory::for_grid(grid);
    for s in (0..history.len()).rev().filter_map(|age| history.get(age)) {
        turned.push(turned_sweep(s.t, s.ego, s.points.clone(), current, mount, &turn));
    }
    let (bev, _) = voxelize(grid, &turned, mount, &FlatGround(0.0))?;
    Ok(sample_input(bev, &turn_raster(map, grid, theta)))
}

/// The test-time turns of a checkpoint's configuration, degrees to radians: (the angle for loading or
/// voxelizing, the angle for turning boxes back).
pub fn test_time_turns(cfg: &spagnn::SpagnnConfig) -> Vec<(f64, f32)> {
    cfg.detect.test_time_turns_deg.iter().map(|&deg| (f64::from(deg).to_radians(), deg.to_radians())).collect()
}

/// A `[c, ny, nx]` raster of `grid` turned by `theta` about the LiDAR origin: each cell takes the value of the
/// stored cell under its centre turned back (nearest cell), 0 where that falls outside.
pub fn turn_raster<T: Copy + Default>(map: &Tensor3<T>, grid: &BevGrid, theta: f64) -> Tensor3<T> {
    let [c, h, w] = map.shape;
    let back = Rigid2::from_pose(Pose2::new(0.0, 0.0, -theta));
    let v = grid.voxel_xy_m;
    let mut data = vec![T::default(); map.data.len()];
    for iy in 0..h {
        for ix in 0..w {
            let [sx, sy] = back.apply(grid.x_min_m + (ix as f64 + 0.5) * v, grid.y_min_m + (iy as f64 + 0.5) * v);
            let (fx, fy) = ((sx - grid.x_min_m) / v, (sy - grid.y_min_m) / v);
            if !(fx >= 0.0 && fy >= 0.0 && fx < w as f64 && fy < h as f64) {
                continue;
            }
            let (jx, jy) = (fx as usize, fy as usize);
            for k in 0..c {
                data[(k * h + iy) * w + ix] = map.data[(k * h + jy) * w + jx];
            }
        }
    }
    Tensor3 { shape: map.shape, data }
}

/// Targets turned by `theta` about the LiDAR origin (boxes and futures), keeping those whose turned centre
/// lies in `grid`'s x/y region.
pub fn turn_targets(targets: Vec<ActorTarget>, grid: &BevGrid, theta: f64) -> Vec<ActorTarget> {
    let turn = Rigid2::from_pose(Pose2::new(0.0, 0.0, theta));
    let moved = |x: f32, y: f32, heading: f32| {
        let [tx, ty] = turn.apply(f64::from(x), f64::from(y));
        (tx as f32, ty as f32, scene::wrap_angle(f64::from(heading) + theta) as f32)
    };
    targets
        .into_iter()
        .filter_map(|mut t| {
            let (x, y, heading) = moved(t.bbox.x, t.bbox.y, t.bbox.heading);
            let inside = f64::from(x) >= grid.x_min_m && f64::from(x) < grid.x_max_m && f64::from(y) >= grid.y_min_m && f64::from(y) < grid.y_max_m;
            if !inside {
                return None;
            }
            (t.bbox.x, t.bbox.y, t.bbox.heading) = (x, y, heading);
            for p in t.future.iter_mut().flatten() {
                let (fx, fy, fh) = moved(p[0], p[1], p[2]);
                *p = [fx, fy, fh];
            }
            Some(t)
        })
        .collect()
}

fn num(v: &serde_json::Value, key: &str) -> Result<f64> {
    let x = v.get(key).and_then(serde_json::Value::as_f64).with_context(|| format!("'{key}' missing or not a number"))?;
    if !x.is_finite() {
        bail!("'{key}' is not finite");
    }
    Ok(x)
}

/// Training targets (the actors chosen by `target(visible, in_grid)`) and every actor as world-frame ground
/// truth, from a tracks file.
fn parse_tracks_where(tracks: &serde_json::Value, world_from_lidar: &Rigid2, target: impl Fn(bool, bool) -> bool) -> Result<(Vec<ActorTarget>, Vec<ActorRecord>)> {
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
        if target(visible, in_grid) {
            let future = a
                .get("future")
                .and_then(serde_json::Value::as_array)
                .map(|f| f.iter().map(|p| Some([num(p, "x").ok()? as f32, num(p, "y").ok()? as f32, num(p, "heading").ok()? as f32])).collect())
                .unwrap_or_default();
            // The last entry of `past` is the centre 0.1 s ago, in the current LiDAR frame as the box is.
            let speed_mps = a
                .get("past")
                .and_then(serde_json::Value::as_array)
                .and_then(|p| p.last())
                .and_then(|p| Some(((num(p, "x").ok()? - x).hypot(num(p, "y").ok()? - y) / 0.1) as f32));
            targets.push(ActorTarget { bbox: BevBox { x: x as f32, y: y as f32, heading: heading as f32, length: length as f32, width: width as f32 }, future, speed_mps });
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

#[cfg(test)]
mod tests {
    use super::*;
    use sensor_sim::dataset::{DatasetDir, SequenceInfo};

    fn close(got: f32, want: f64, what: &str) {
        assert!((f64::from(got) - want).abs() < 1e-4, "{what}: got {got}, want {want}");
    }

    fn target(x: f32, y: f32, heading: f32) -> ActorTarget {
        ActorTarget { bbox: BevBox { x, y, heading, length: 4.5, width: 1.8 }, future: vec![Some([x + 1.0, y, heading]), None], speed_mps: Some(10.0) }
    }

    #[test]
    fn turned_targets_move_with_their_futures_and_leave_the_grid_when_turned_out() {
        let grid = BevGrid::cpu(); // x -35..35, y -20..20
        let t = std::f64::consts::FRAC_PI_6;
        let out = turn_targets(vec![target(10.0, 0.0, 0.0), target(30.0, 15.0, 0.0)], &grid, t);
        // (30, 15) turned 30 degrees: y = 30 sin 30 + 15 cos 30 = 28 > 20, out of the grid.
        assert_eq!(out.len(), 1);
        let b = out[0].bbox;
        close(b.x, 10.0 * t.cos(), "x");
        close(b.y, 10.0 * t.sin(), "y");
        close(b.heading, t, "heading");
        let f = out[0].future[0].expect("a future step");
        close(f[0], 11.0 * t.cos(), "future x");
        close(f[1], 11.0 * t.sin(), "future y");
        close(f[2], t, "future heading");
        assert_eq!(out[0].future[1], None, "an unknown step stays unknown");
        // A half turn of a box heading 170 degrees wraps to -10.
        let back = turn_targets(vec![target(1.0, 0.0, 170f32.to_radians())], &grid, std::f64::consts::PI);
        close(back[0].bbox.heading, (-10f64).to_radians(), "wrapped heading");
    }

    #[test]
    fn a_quarter_turn_of_the_raster_moves_each_cell_exactly_and_turns_back() {
        // Square, with an even number of cells a side: a quarter turn maps cell centres onto cell centres (the
        // cpu grid's 175 cells in x put its x centres half a cell off its y centres).
        let grid = BevGrid { x_min_m: -20.0, x_max_m: 20.0, ..BevGrid::cpu() };
        let (ny, nx) = (grid.ny(), grid.nx());
        let mut map = Tensor3 { shape: [2, ny, nx], data: vec![0u8; 2 * ny * nx] };
        // The cell whose centre is (5.2, 0.2) in channel 1.
        let cell = |x: f64, y: f64| (((y - grid.y_min_m) / grid.voxel_xy_m) as usize, ((x - grid.x_min_m) / grid.voxel_xy_m) as usize);
        let (iy, ix) = cell(5.2, 0.2);
        map.data[(ny + iy) * nx + ix] = 1;
        let turned = turn_raster(&map, &grid, std::f64::consts::FRAC_PI_2);
        let (jy, jx) = cell(-0.2, 5.2);
        let set: Vec<usize> = (0..turned.data.len()).filter(|&i| turned.data[i] > 0).collect();
        assert_eq!(set.len(), 1, "one cell set: {:?}", set.iter().map(|i| (i / (nx * ny), (i / nx) % ny, i % nx)).collect::<Vec<_>>());
        assert_eq!(turned.data[(ny + jy) * nx + jx], 1, "at (-0.2, 5.2) in channel 1");
        let again = turn_raster(&turned, &grid, -std::f64::consts::FRAC_PI_2);
        assert_eq!(again.data, map.data);
        // Turned, the corners of the grid come from outside the stored raster: 0 there.
        let full = Tensor3 { shape: [1, ny, nx], data: vec![1u8; ny * nx] };
        let t = turn_raster(&full, &grid, std::f64::consts::FRAC_PI_4);
        assert_eq!(t.data[0], 0, "corner (x_min, y_min)");
        assert_eq!(t.data[(ny / 2) * nx + nx / 2], 1, "centre");
    }

    /// A two-frame set: the ego drives 1 m along x past a static actor at world (12, 0) that returns a few
    /// points in both sweeps.
    fn tiny_set(root: &Path) -> (BevGrid, EgoFromLidar) {
        let grid = BevGrid::cpu();
        let profile = LidarProfile::builtin("hdl64").unwrap();
        let mount = mount_of(&profile);
        let dir = DatasetDir::create(root).unwrap();
        let egos = [Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0)];
        let map_shape = [sensor_sim::MAP_CHANNELS.len(), grid.ny(), grid.nx()];
        for (k, ego) in egos.iter().enumerate() {
            let to_lidar = mount.world_from_lidar(*ego).inverse();
            let points: Vec<[f32; 4]> = [(12.0, 0.0), (12.1, 0.3), (11.9, -0.3)]
                .iter()
                .map(|&(x, y)| {
                    let [lx, ly] = to_lidar.apply(x, y);
                    [lx as f32, ly as f32, (1.0 - mount.z_m) as f32, 0.5]
                })
                .collect();
            let [cx, cy] = to_lidar.apply(12.0, 0.0);
            let tracks = serde_json::json!({"actors": [{"id": "a", "box": {"x": cx, "y": cy, "heading": 0.0, "dx": 4.5, "dy": 1.8},
                "visible": true, "in_grid": true, "points": 3, "future": [{"x": cx, "y": cy, "heading": 0.0}]}]});
            let map = vec![0u8; map_shape.iter().product()];
            dir.write_frame(&sensor_sim::dataset::sample_id("t_s0001", k as u64), &points, sensor_sim::dataset::PointPrecision::F32, &[], &serde_json::to_vec(&tracks).unwrap(), (&map_shape, &map)).unwrap();
        }
        let info = SequenceInfo { name: "t_s0001".into(), scenario: "t".into(), seed: 1, frames: 2, split: "train".into(), lidar: "hdl64".into(), grid: grid.clone(), points: Default::default(), lead_s: 0.0 };
        let poses: Vec<[f64; 12]> = egos.iter().map(|e| [e.heading.cos(), -e.heading.sin(), 0.0, e.x, e.heading.sin(), e.heading.cos(), 0.0, e.y, 0.0, 0.0, 1.0, 0.0]).collect();
        dir.finish_sequence(&info, &poses).unwrap();
        dir.write_manifest(serde_json::to_value(&profile).unwrap(), grid.clone(), &sensor_sim::MAP_CHANNELS).unwrap();
        (grid, mount)
    }

    /// Test-time turns build in the loop (from the live sweep history) exactly what validation loads from the
    /// stored sample: the same returns turned into the same cells, the same raster.
    #[test]
    fn a_live_turned_input_is_the_stored_turned_sample() {
        let root = std::env::temp_dir().join(format!("interplay-turn-live-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (grid, mount) = tiny_set(&root);
        let set = TrainSet::open(&root).unwrap();
        let mut history = SweepHistory::for_grid(&grid);
        for k in 0..2u64 {
            let raw = set.dataset.sample(&sensor_sim::dataset::sample_id("t_s0001", k)).unwrap();
            history.push(Sweep { t: k as f64 * 0.1, ego: set.poses["t_s0001"][k as usize], points: raw.points, ..Sweep::default() });
        }
        let id = "t_s0001_000001";
        let raw = set.dataset.sample(id).unwrap();
        let map = Tensor3 { shape: [raw.map_shape[0], raw.map_shape[1], raw.map_shape[2]], data: raw.map };
        for theta in [0.3, -0.17, std::f64::consts::PI] {
            let live = turned_input(&grid, &history, &mount, &map, theta).unwrap();
            let stored = set.load_turned(id, theta).unwrap().sample.input;
            assert!(live.lidar.iter().any(|&v| v > 0.0), "theta {theta}: some returns in the grid");
            assert_eq!(live, stored, "theta {theta}");
        }
        assert!(turned_input(&grid, &SweepHistory::for_grid(&grid), &mount, &map, 0.3).is_err(), "no sweep, no input");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn a_turned_sample_has_both_sweeps_and_its_target_at_the_turned_place() {
        let root = std::env::temp_dir().join(format!("interplay-turn-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let (grid, mount) = tiny_set(&root);
        let set = TrainSet::open(&root).unwrap();
        let id = "t_s0001_000001";
        assert_eq!(set.load_turned(id, 0.0).unwrap().sample, set.load(id).unwrap().sample, "theta 0 is load");
        let theta = std::f64::consts::FRAC_PI_2;
        let s = set.load_turned(id, theta).unwrap();
        let [cx, cy] = mount.world_from_lidar(Pose2::new(1.0, 0.0, 0.0)).inverse().apply(12.0, 0.0);
        let [tx, ty] = [-cy, cx]; // a quarter turn
        assert_eq!(s.sample.actors.len(), 1);
        close(s.sample.actors[0].bbox.x, tx, "target x");
        close(s.sample.actors[0].bbox.y, ty, "target y");
        // Occupied cells per BEV channel near the turned centre and near the unturned one (within 0.8 m).
        let (nx, ny) = (grid.nx(), grid.ny());
        let near = |x: f64, y: f64| -> Vec<usize> {
            let channels = s.sample.input.lidar.len() / (nx * ny);
            (0..channels)
                .map(|c| {
                    let mut n = 0;
                    for iy in 0..ny {
                        for ix in 0..nx {
                            let (px, py) = (grid.x_min_m + (ix as f64 + 0.5) * grid.voxel_xy_m, grid.y_min_m + (iy as f64 + 0.5) * grid.voxel_xy_m);
                            if (px - x).hypot(py - y) < 0.8 && s.sample.input.lidar[(c * ny + iy) * nx + ix] > 0.0 {
                                n += 1;
                            }
                        }
                    }
                    n
                })
                .collect()
        };
        let at_turned = near(tx, ty);
        let nz = grid.nz();
        let per_sweep: Vec<usize> = at_turned.chunks(nz).map(|c| c.iter().sum()).collect();
        assert_eq!(per_sweep.iter().filter(|&&n| n > 0).count(), 2, "the static actor's points of both sweeps land on its turned place: {per_sweep:?}");
        assert_eq!(near(cx, cy).iter().sum::<usize>(), 0, "nothing left at the unturned place");
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn turn_angles_are_drawn_in_range_and_repeat() {
        use crate::cmd_train::turn_angle;
        assert_eq!(turn_angle(0.0, 1.0, 3, 10, 0), 0.0);
        let a: Vec<f64> = (0..64).map(|k| turn_angle(45.0, 1.0, 3, 10, k)).collect();
        assert!(a.iter().all(|t| t.abs() <= 45f64.to_radians()));
        assert!(a.iter().any(|&t| t > 0.3) && a.iter().any(|&t| t < -0.3), "spread over the range: {a:?}");
        assert_eq!(a[5], turn_angle(45.0, 1.0, 3, 10, 5), "the same draw again");
        assert_ne!(a[5], a[6]);
        // --turn-fraction: about that share of the samples turned, each by the angle fraction 1 draws.
        let half: Vec<f64> = (0..400).map(|k| turn_angle(45.0, 0.5, 3, 10, k)).collect();
        let turned = half.iter().filter(|&&t| t != 0.0).count();
        assert!((150..=250).contains(&turned), "{turned} of 400 turned at fraction 0.5");
        assert!(half.iter().zip(0..).all(|(&t, k)| t == 0.0 || t == turn_angle(45.0, 1.0, 3, 10, k)));
        assert!((0..64).all(|k| turn_angle(45.0, 0.0, 3, 10, k) == 0.0));
    }
}
