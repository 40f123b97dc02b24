//! The free-space channel: which cells of the grid the newest sweep's rays crossed before their first return
//! (not in the paper; the visibility idea of Hu et al., CVPR 2020, "What you see is what you get").
//!
//! A car seen by its near face alone is a short line of occupied cells, and a convolution cannot tell from the
//! line on which side the sensor is: the box may be centred on either. Free space breaks the tie: the cells
//! between the sensor and the face were seen through, those behind it were not.
//!
//! # From the occupancy alone
//! The map is a function of the model's input, so training, inference, test-time turns and benchmarks all get
//! it the same way, without a second data path. The grid's lowest slice holds the ground returns (sensor_sim's
//! grids start 0.1 m below the ground), which show how far each ray reached; the slices above hold what
//! stops a ray short of the ground.
//!
//! # The test
//! The full turn about the LiDAR (the origin) is cut into `azimuth_bins` equal bins. Every occupied column of
//! the newest sweep reaches each bin its cell covers, at its centre's range; a column occupied above the
//! `ground_slices` also blocks them there. A cell is free (1) where its centre's range is below the nearest
//! block of its centre's bin and not beyond the farthest reach, else 0 (occupied above the ground, in a shadow,
//! or where no ray of that azimuth came back).

use serde::{Deserialize, Serialize};

use crate::config::InputConfig;

/// Channels the free-space map adds to the LiDAR input.
pub const FREE_SPACE_CHANNELS: usize = 1;

/// `SpagnnConfig::free_space`: where the newest sweep is in the occupancy, and the angular resolution.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct FreeSpaceConfig {
    /// Occupancy channels of the newest sweep: channels `0..slices` (its height slices, sensor_sim's `[t][z]`
    /// order).
    pub slices: usize,
    /// The lowest of those that hold the ground returns (1 on sensor_sim's grids): they do not block.
    pub ground_slices: usize,
    /// Azimuth bins over the full turn (1440: 0.25 degrees, 12 cm at 28 m).
    pub azimuth_bins: usize,
}

impl FreeSpaceConfig {
    /// Bins of the default resolution, 0.25 degrees.
    pub const DEFAULT_BINS: usize = 1440;

    /// The newest sweep's `slices` height slices, the lowest the ground's, at the default resolution.
    pub fn for_slices(slices: usize) -> Self {
        Self { slices, ground_slices: 1, azimuth_bins: Self::DEFAULT_BINS }
    }

    /// Checks the values against the input.
    pub fn validate(&self, input: &InputConfig) -> Result<(), String> {
        if self.slices == 0 || self.slices > input.lidar_channels {
            return Err(format!("free_space.slices {} must lie in 1..={} (the LiDAR channels)", self.slices, input.lidar_channels));
        }
        if self.ground_slices >= self.slices {
            return Err(format!("free_space.ground_slices {} must be below slices {}", self.ground_slices, self.slices));
        }
        if !(8..=1 << 16).contains(&self.azimuth_bins) {
            return Err(format!("free_space.azimuth_bins {} must lie in 8..=65536", self.azimuth_bins));
        }
        Ok(())
    }
}

/// One cell's place as seen from the sensor.
#[derive(Debug, Clone, Copy)]
struct CellRay {
    /// Range of the centre, metres.
    range: f32,
    /// Bin of the centre's azimuth.
    bin: u32,
    /// Bins on each side that the cell's footprint also covers.
    half: u32,
}

/// The precomputed geometry of a grid's free-space test.
#[derive(Debug, Clone)]
pub struct FreeSpace {
    slices: usize,
    ground: usize,
    bins: usize,
    cells: Vec<CellRay>,
}

impl FreeSpace {
    /// The test for `input`'s grid.
    pub fn new(input: &InputConfig, cfg: &FreeSpaceConfig) -> Self {
        let bins = cfg.azimuth_bins;
        let width = std::f64::consts::TAU / bins as f64;
        let v = f64::from(input.voxel_m);
        let mut cells = Vec::with_capacity(input.nx * input.ny);
        for iy in 0..input.ny {
            let y = f64::from(input.y_min_m) + (iy as f64 + 0.5) * v;
            for ix in 0..input.nx {
                let x = f64::from(input.x_min_m) + (ix as f64 + 0.5) * v;
                let range = x.hypot(y);
                let azimuth = y.atan2(x).rem_euclid(std::f64::consts::TAU);
                let bin = ((azimuth / width) as usize).min(bins - 1);
                // The footprint's half-diagonal seen from the centre's range; a cell the sensor is inside
                // covers every bin.
                let half_angle = if range > v { (v * std::f64::consts::FRAC_1_SQRT_2 / range).asin() } else { std::f64::consts::PI };
                let half = ((half_angle / width).ceil() as usize).min(bins / 2);
                cells.push(CellRay { range: range as f32, bin: bin as u32, half: half as u32 });
            }
        }
        Self { slices: cfg.slices, ground: cfg.ground_slices, bins, cells }
    }

    /// The newest sweep's channels it reads.
    pub fn slices(&self) -> usize {
        self.slices
    }

    /// The free-space map of one sample into `out` (`[ny, nx]`), from `current`: the newest sweep's occupancy,
    /// `[slices, ny, nx]` flattened (a cell is occupied where a slice is above 0.5).
    ///
    /// # Panics
    /// Where the lengths do not match the grid (the backbone slices them from a tensor of the model's shape).
    pub fn visible_into(&self, current: &[f32], out: &mut [f32]) {
        let plane = self.cells.len();
        assert_eq!(current.len(), self.slices * plane, "free space: occupancy length");
        assert_eq!(out.len(), plane, "free space: output length");
        let mut block = vec![f32::INFINITY; self.bins];
        let mut reach = vec![0.0f32; self.bins];
        let bins = self.bins as i64;
        for (k, c) in self.cells.iter().enumerate() {
            let occupied = |s: usize| current[s * plane + k] > 0.5;
            let blocks = (self.ground..self.slices).any(occupied);
            if !blocks && !(0..self.ground).any(occupied) {
                continue;
            }
            let (lo, hi) = (i64::from(c.bin) - i64::from(c.half), i64::from(c.bin) + i64::from(c.half));
            for b in lo..=hi {
                let b = b.rem_euclid(bins) as usize;
                reach[b] = reach[b].max(c.range);
                if blocks {
                    block[b] = block[b].min(c.range);
                }
            }
        }
        for (o, c) in out.iter_mut().zip(&self.cells) {
            let b = c.bin as usize;
            *o = f32::from(u8::from(c.range < block[b] && c.range <= reach[b]));
        }
    }

    /// [`visible_into`](Self::visible_into) for a batch: `lidar` is `[b, lidar_channels, ny, nx]` flattened with
    /// the newest sweep first; returns `[b, 1, ny, nx]` flattened.
    pub fn batch(&self, lidar: &[f32], batch: usize) -> Vec<f32> {
        let plane = self.cells.len();
        let mut out = vec![0.0f32; batch * plane];
        if batch == 0 {
            return out;
        }
        let per = lidar.len() / batch;
        for (s, o) in out.chunks_exact_mut(plane).enumerate() {
            self.visible_into(&lidar[s * per..s * per + self.slices * plane], o);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 20 x 10 cells of 1 m, x from -10, y from -5: the sensor at the corner of four cells.
    fn input() -> InputConfig {
        InputConfig { lidar_channels: 4, map_channels: 1, nx: 20, ny: 10, x_min_m: -10.0, y_min_m: -5.0, voxel_m: 1.0 }
    }

    fn cell(ix: usize, iy: usize) -> usize {
        iy * 20 + ix
    }

    fn two_slices(bins: usize) -> FreeSpace {
        FreeSpace::new(&input(), &FreeSpaceConfig { slices: 2, ground_slices: 1, azimuth_bins: bins })
    }

    /// The newest sweep's two slices with a ground return in every cell of slice 0.
    fn ground_everywhere() -> Vec<f32> {
        let mut occ = vec![0.0f32; 2 * 200];
        occ[..200].fill(1.0);
        occ
    }

    #[test]
    fn the_ground_returns_show_what_was_seen_and_nothing_else_is() {
        let fs = two_slices(1440);
        let mut out = vec![0.5; 200];
        fs.visible_into(&ground_everywhere(), &mut out);
        assert!(out.iter().all(|&v| v == 1.0), "ground everywhere: all seen");
        fs.visible_into(&[0.0; 400], &mut out);
        assert!(out.iter().all(|&v| v == 0.0), "no return: nothing seen");
        // Ground returns out to (5.5, 0.5) only along +x: the cells in front are seen, those beyond are not.
        let mut occ = vec![0.0f32; 400];
        occ[cell(15, 5)] = 1.0;
        fs.visible_into(&occ, &mut out);
        assert_eq!(out[cell(15, 5)], 1.0, "the ground return's own cell");
        assert_eq!(out[cell(12, 5)], 1.0);
        assert_eq!(out[cell(17, 5)], 0.0);
        assert_eq!(out[cell(5, 5)], 0.0, "the far side of the sensor got no return");
    }

    #[test]
    fn an_obstacle_shadows_what_lies_behind_it_and_nothing_in_front() {
        let fs = two_slices(1440);
        let mut occ = ground_everywhere();
        // Cell (15, 5): centre (5.5, 0.5), a return above the ground slice.
        occ[200 + cell(15, 5)] = 1.0;
        let mut out = vec![0.0; 200];
        fs.visible_into(&occ, &mut out);
        // The cell itself and the cells straight behind it (centres (6.5..9.5, 0.5)) are not free.
        for ix in 15..20 {
            assert_eq!(out[cell(ix, 5)], 0.0, "({ix}, 5)");
        }
        // In front along the same ray, all free; so is everything on the far side of the sensor.
        for ix in 10..15 {
            assert_eq!(out[cell(ix, 5)], 1.0, "({ix}, 5)");
        }
        assert_eq!(out[cell(4, 4)], 1.0);
        // The shadow is the cell's angular footprint, half-diagonal 0.71 m at 5.52 m (7.4 degrees) each side of
        // 5.2 degrees: (8.5, 1.5) at 10.0 degrees is behind it, (6.5, 1.5) at 13.0 and (9.5, 4.5) at 25.3 are not.
        assert_eq!(out[cell(18, 6)], 0.0);
        assert_eq!(out[cell(16, 6)], 1.0);
        assert_eq!(out[cell(19, 9)], 1.0);
        let shadowed: usize = out.iter().filter(|&&v| v == 0.0).count();
        assert_eq!(shadowed, 8, "the cell, 4 behind it, 3 in the next row");
        // A return in the ground slice alone blocks nothing.
        let mut out_ground = vec![0.0; 200];
        fs.visible_into(&ground_everywhere(), &mut out_ground);
        assert!(out_ground.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn only_the_newest_sweep_counts() {
        let fs = two_slices(1440);
        // Two samples of 4 channels ([t][z]: the newest sweep's ground and obstacle slices, then an older
        // sweep's): the first has its obstacle in channel 3 (the older sweep), the second in channel 1.
        let mut lidar = vec![0.0f32; 2 * 4 * 200];
        lidar[..200].fill(1.0);
        lidar[800..1000].fill(1.0);
        lidar[3 * 200 + cell(15, 5)] = 1.0;
        lidar[800 + 200 + cell(15, 5)] = 1.0;
        let out = fs.batch(&lidar, 2);
        assert!(out[..200].iter().all(|&v| v == 1.0));
        assert_eq!(out[200 + cell(18, 5)], 0.0);
        assert_eq!(out[200 + cell(12, 5)], 1.0);
    }

    #[test]
    fn a_wall_across_the_grid_hides_its_whole_far_side() {
        let fs = two_slices(360);
        let mut occ = ground_everywhere();
        // A wall at x = 3.5 (column 13) from y = -5 to 5: everything at x > 4 is behind it.
        for iy in 0..10 {
            occ[200 + cell(13, iy)] = 1.0;
        }
        let mut out = vec![0.0; 200];
        fs.visible_into(&occ, &mut out);
        for iy in 0..10 {
            for ix in 13..20 {
                assert_eq!(out[cell(ix, iy)], 0.0, "({ix}, {iy})");
            }
            for ix in 0..13 {
                assert_eq!(out[cell(ix, iy)], 1.0, "({ix}, {iy})");
            }
        }
    }

    #[test]
    fn bad_values_are_refused() {
        let i = input();
        let ok = FreeSpaceConfig { slices: 4, ground_slices: 1, azimuth_bins: 1440 };
        assert!(ok.validate(&i).is_ok());
        assert!(FreeSpaceConfig { slices: 0, ..ok }.validate(&i).is_err());
        assert!(FreeSpaceConfig { slices: 5, ..ok }.validate(&i).is_err());
        assert!(FreeSpaceConfig { ground_slices: 4, ..ok }.validate(&i).is_err());
        assert!(FreeSpaceConfig { azimuth_bins: 4, ..ok }.validate(&i).is_err());
    }
}
