//! Multi-sweep BEV occupancy: the last T sweeps, brought into the current LiDAR frame by the ego's motion
//! and voxelized into one dense tensor with height and time stacked into channels (the paper's input).
//!
//! # Shapes
//! The tensor is `[channels, ny, nx]` with `channels = nz * T` ([`Tensor3`]'s memory order), element
//! `((t * nz + iz) * ny + iy) * nx + ix`, i.e. `[t][z][y][x]`:
//! - `t` = 0 is the current sweep, `t` = k the sweep k frames (k * 0.1 s) earlier;
//! - `iz` = 0 the lowest height slice (from `z_min_m` above the ground);
//! - `iy` = 0 the rightmost row (`y_min_m`), `ix` = 0 the rearmost column (`x_min_m`), in the current LiDAR
//!   frame.
//!
//! A cell is 1 where at least one return of that sweep falls in it, else 0.

use std::collections::VecDeque;

use scene::{FRAME_DT_S, Pose2};

use crate::frames::{EgoFromLidar, GroundHeight, Rigid2};
use crate::grid::{BevGrid, GridError};
use crate::sweep::Sweep;
use crate::tensor::Tensor3;

/// The last few sweeps, newest first: a ring buffer of a fixed capacity (the grid's T).
#[derive(Debug, Clone)]
pub struct SweepHistory {
    sweeps: VecDeque<Sweep>,
    capacity: usize,
}

impl SweepHistory {
    /// An empty history keeping at most `capacity` sweeps (at least 1).
    pub fn new(capacity: usize) -> Self {
        let capacity = capacity.max(1);
        Self { sweeps: VecDeque::with_capacity(capacity), capacity }
    }

    /// An empty history for a grid: `grid.sweeps` sweeps.
    pub fn for_grid(grid: &BevGrid) -> Self {
        Self::new(grid.sweeps)
    }

    /// Adds the newest sweep and returns the one that fell out, if any. A sweep that is not newer than the
    /// newest one held means time went backwards (a new episode): the history is cleared first.
    pub fn push(&mut self, sweep: Sweep) -> Option<Sweep> {
        if self.sweeps.front().is_some_and(|newest| sweep.t <= newest.t) {
            self.sweeps.clear();
        }
        self.sweeps.push_front(sweep);
        if self.sweeps.len() > self.capacity { self.sweeps.pop_back() } else { None }
    }

    /// The newest sweep.
    pub fn current(&self) -> Option<&Sweep> {
        self.sweeps.front()
    }

    /// The sweep `age` pushes ago (0 = newest).
    pub fn get(&self, age: usize) -> Option<&Sweep> {
        self.sweeps.get(age)
    }

    /// Newest first.
    pub fn iter(&self) -> impl Iterator<Item = &Sweep> {
        self.sweeps.iter()
    }

    /// Sweeps held.
    pub fn len(&self) -> usize {
        self.sweeps.len()
    }

    /// Whether no sweep is held.
    pub fn is_empty(&self) -> bool {
        self.sweeps.is_empty()
    }

    /// The most sweeps held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Drops every sweep.
    pub fn clear(&mut self) {
        self.sweeps.clear();
    }
}

/// The time slot of a sweep relative to the current time: `round((t_now - t) / 0.1 s)`. Slots, not
/// positions in the history, index the time channels, so that a dropped frame leaves its channels empty
/// instead of shifting older sweeps forward. `None` for a sweep in the future.
pub fn time_slot(t_now: f64, t: f64) -> Option<usize> {
    let slot = ((t_now - t) / FRAME_DT_S).round();
    if slot >= 0.0 && slot.is_finite() { Some(slot as usize) } else { None }
}

/// `current_lidar_from_past_lidar`, planar part: maps points of a past sweep (ego box pose `past_ego`) into
/// the current LiDAR frame (ego box pose `current_ego`), with the same mount on both.
pub fn current_lidar_from_past_lidar(current_ego: Pose2, past_ego: Pose2, mount: &EgoFromLidar) -> Rigid2 {
    let current_lidar_from_world = mount.world_from_lidar(current_ego).inverse();
    current_lidar_from_world.compose(&mount.world_from_lidar(past_ego))
}

/// What voxelization saw.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct VoxelStats {
    /// Sweeps voxelized (those within the last T slots).
    pub sweeps: usize,
    /// Returns read.
    pub points_in: usize,
    /// Returns that fell inside the grid.
    pub points_kept: usize,
}

/// Voxelizes the history into a fresh `f32` tensor (0.0 / 1.0); see [`voxelize_into`].
pub fn voxelize(
    grid: &BevGrid,
    history: &SweepHistory,
    mount: &EgoFromLidar,
    ground: &impl GroundHeight,
) -> Result<(Tensor3<f32>, VoxelStats), GridError> {
    grid.validate()?;
    let mut bev = Tensor3::filled(grid.bev_shape(), 0.0f32);
    let stats = voxelize_into(grid, history, mount, ground, &mut bev.data)?;
    Ok((bev, stats))
}

/// Voxelizes the sweeps of the last `grid.sweeps` slots into `out` (cleared first), in the current
/// (newest) sweep's LiDAR frame. Returns outside the grid are dropped.
///
/// A return's height above the ground is `z_lidar + mount.z_m + g(sweep's ego) - g(return)` with `g` the
/// ground height at world positions: the LiDAR stays level and the ego frame's origin is on the ground below
/// the ego box centre. `T` is `u8` or `f32` (1 marks an occupied cell).
///
/// # Shapes
/// `out`: `grid.bev_len()` elements in the module's `[t][z][y][x]` order.
///
/// # Errors
/// An invalid grid, or `out` of the wrong length. An empty history gives an all-zero tensor.
pub fn voxelize_into<T: Copy + From<u8>>(
    grid: &BevGrid,
    history: &SweepHistory,
    mount: &EgoFromLidar,
    ground: &impl GroundHeight,
    out: &mut [T],
) -> Result<VoxelStats, GridError> {
    grid.validate()?;
    let want = grid.bev_len();
    if out.len() != want {
        return Err(GridError::BufferLen { what: "bev", got: out.len(), want });
    }
    out.fill(T::from(0));
    let mut stats = VoxelStats::default();
    let Some(current) = history.current() else { return Ok(stats) };
    let (nx, ny, nz) = (grid.nx(), grid.ny(), grid.nz());
    let cell = Cell {
        x_min: grid.x_min_m as f32,
        y_min: grid.y_min_m as f32,
        z_min: grid.z_min_m as f32,
        inv_xy: (1.0 / grid.voxel_xy_m) as f32,
        inv_z: (1.0 / grid.voxel_z_m) as f32,
        nx: nx as f32,
        ny: ny as f32,
        nz: nz as f32,
        // `validate` bounds every axis by `MAX_CELLS`, which fits an i32.
        nx_i: nx as i32,
        ny_i: ny as i32,
        nz_i: nz as i32,
        plane: nx * ny,
    };
    let one = T::from(1);
    // Flat indices of the returns inside the grid, compacted without a branch per return: whether a return
    // is inside jumps between neighbours often enough that a branch mispredicts (measured 10-20 % slower).
    let mut kept: Vec<usize> = Vec::with_capacity(history.iter().map(|s| s.points.len()).max().unwrap_or(0));
    for sweep in history.iter() {
        let Some(slot) = time_slot(current.t, sweep.t).filter(|&s| s < grid.sweeps) else { continue };
        stats.sweeps += 1;
        stats.points_in += sweep.points.len();
        let to_current = current_lidar_from_past_lidar(current.ego, sweep.ego, mount);
        let world_from_lidar = mount.world_from_lidar(sweep.ego);
        let z_offset = mount.z_m + ground.ground_height_m(sweep.ego.x, sweep.ego.y);
        let (c, s, tx, ty) = (to_current.cos as f32, to_current.sin as f32, to_current.tx as f32, to_current.ty as f32);
        let base = slot * nz * ny * nx;
        kept.clear();
        kept.resize(sweep.points.len(), 0);
        let mut n = 0;
        for p in &sweep.points {
            let x = c * p[0] - s * p[1] + tx;
            let y = s * p[0] + c * p[1] + ty;
            // Dead code for a flat ground once inlined: the world position only feeds the ground lookup.
            let [xw, yw] = world_from_lidar.apply(f64::from(p[0]), f64::from(p[1]));
            let height = p[2] + (z_offset - ground.ground_height_m(xw, yw)) as f32;
            let (index, inside) = cell.index(x, y, height);
            kept[n] = base.wrapping_add(index);
            n += usize::from(inside);
        }
        for &i in &kept[..n] {
            out[i] = one;
        }
        stats.points_kept += n;
    }
    Ok(stats)
}

/// The grid's bounds in `f32`, for the per-return loop.
struct Cell {
    x_min: f32,
    y_min: f32,
    z_min: f32,
    inv_xy: f32,
    inv_z: f32,
    nx: f32,
    ny: f32,
    nz: f32,
    nx_i: i32,
    ny_i: i32,
    nz_i: i32,
    plane: usize,
}

impl Cell {
    /// The flat index within one time slot, `(iz * ny + iy) * nx + ix`, and whether the point is inside
    /// (outside points get some in-range index, to be discarded).
    #[inline(always)]
    fn index(&self, x: f32, y: f32, height: f32) -> (usize, bool) {
        let fx = (x - self.x_min) * self.inv_xy;
        let fy = (y - self.y_min) * self.inv_xy;
        let fz = (height - self.z_min) * self.inv_z;
        // Non-short-circuit `&`, comparisons written so that NaN falls outside.
        let inside = (fx >= 0.0) & (fx < self.nx) & (fy >= 0.0) & (fy < self.ny) & (fz >= 0.0) & (fz < self.nz);
        // `as i32` truncates and saturates (NaN -> 0); the clamp keeps outside points' indices in range.
        let ix = (fx as i32).clamp(0, self.nx_i - 1) as usize;
        let iy = (fy as i32).clamp(0, self.ny_i - 1) as usize;
        let iz = (fz as i32).clamp(0, self.nz_i - 1) as usize;
        // Wrapping: the indices are clamped into the grid, so this cannot overflow; it spares the checks.
        (iz.wrapping_mul(self.plane).wrapping_add(iy.wrapping_mul(self.nx_i as usize)).wrapping_add(ix), inside)
    }
}

/// Every return of the last `sweeps` slots in the current LiDAR frame: `[x, y, z, intensity, dt_s]` with
/// `dt_s = t_sweep - t_now` (0 for the current sweep, negative before), appended to `out` newest sweep
/// first. z is the LiDAR-frame height (`z_past + g(past ego) - g(current ego)`), not the height above the
/// ground. For multi-sweep point exports and pictures.
pub fn compensated_points_into(
    history: &SweepHistory,
    sweeps: usize,
    mount: &EgoFromLidar,
    ground: &impl GroundHeight,
    out: &mut Vec<[f32; 5]>,
) {
    let Some(current) = history.current() else { return };
    let g_now = ground.ground_height_m(current.ego.x, current.ego.y);
    let in_window = |sweep: &&Sweep| time_slot(current.t, sweep.t).is_some_and(|s| s < sweeps);
    out.reserve(history.iter().filter(in_window).map(|s| s.points.len()).sum());
    for sweep in history.iter().filter(in_window) {
        let to_current = current_lidar_from_past_lidar(current.ego, sweep.ego, mount);
        let dz = (ground.ground_height_m(sweep.ego.x, sweep.ego.y) - g_now) as f32;
        let dt = (sweep.t - current.t) as f32;
        let (c, s, tx, ty) = (to_current.cos as f32, to_current.sin as f32, to_current.tx as f32, to_current.ty as f32);
        out.extend(
            sweep.points.iter().map(|p| [c * p[0] - s * p[1] + tx, s * p[0] + c * p[1] + ty, p[2] + dz, p[3], dt]),
        );
    }
}

#[cfg(test)]
mod tests;
