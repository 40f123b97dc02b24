//! The free-space channel: which cells of the grid the newest sweep's rays crossed before their first return
//! (not in the paper; the visibility idea of Hu et al., CVPR 2020, "What you see is what you get").
//!
//! A car seen by its near face alone is a short line of occupied cells, and a convolution cannot tell from the
//! line on which side the sensor is: the box may be centred on either. Free space breaks the tie: the cells
//! between the sensor and the face were seen through, those behind it were not.
//!
//! # From the occupancy alone
//! The map is a function of the model's input, so training, inference, test-time turns and benchmarks all get
//! it the same way, without a second data path. Ground returns lie below the grid, so they are not in the
//! occupancy; the map therefore takes every azimuth without an occupied cell as seen to the grid's edge (the
//! synthetic LiDAR reaches the ground across the whole `cpu` and `paper` grids).
//!
//! # The test
//! The full turn about the LiDAR (the origin) is cut into `azimuth_bins` equal bins. Each occupied column (any
//! of the newest sweep's height slices) blocks every bin its cell covers, at its centre's range; a cell is free
//! (1) where its centre's range is below the nearest block of its centre's bin, else 0 (occupied, or in a
//! shadow).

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
    /// Azimuth bins over the full turn (1440: 0.25 degrees, 12 cm at 28 m).
    pub azimuth_bins: usize,
}

impl FreeSpaceConfig {
    /// Bins of the default resolution, 0.25 degrees.
    pub const DEFAULT_BINS: usize = 1440;

    /// Checks the values against the input.
    pub fn validate(&self, input: &InputConfig) -> Result<(), String> {
        if self.slices == 0 || self.slices > input.lidar_channels {
            return Err(format!("free_space.slices {} must lie in 1..={} (the LiDAR channels)", self.slices, input.lidar_channels));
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
                let spread = (v * std::f64::consts::FRAC_1_SQRT_2).min(range);
                let half_angle = if range > v { (spread / range).asin() } else { std::f64::consts::PI };
                let half = ((half_angle / width).ceil() as usize).min(bins / 2);
                cells.push(CellRay { range: range as f32, bin: bin as u32, half: half as u32 });
            }
        }
        Self { slices: cfg.slices, bins, cells }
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
        let bins = self.bins as i64;
        for (k, c) in self.cells.iter().enumerate() {
            if !(0..self.slices).any(|s| current[s * plane + k] > 0.5) {
                continue;
            }
            let (lo, hi) = (i64::from(c.bin) - i64::from(c.half), i64::from(c.bin) + i64::from(c.half));
            for b in lo..=hi {
                let b = b.rem_euclid(bins) as usize;
                block[b] = block[b].min(c.range);
            }
        }
        for (o, c) in out.iter_mut().zip(&self.cells) {
            *o = f32::from(u8::from(c.range < block[c.bin as usize]));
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

    #[test]
    fn an_empty_sweep_sees_everything() {
        let fs = FreeSpace::new(&input(), &FreeSpaceConfig { slices: 2, azimuth_bins: 1440 });
        let mut out = vec![0.0; 200];
        fs.visible_into(&[0.0; 400], &mut out);
        assert!(out.iter().all(|&v| v == 1.0));
    }

    #[test]
    fn an_occupied_cell_shadows_what_lies_behind_it_and_nothing_in_front() {
        let fs = FreeSpace::new(&input(), &FreeSpaceConfig { slices: 2, azimuth_bins: 1440 });
        let mut occ = vec![0.0f32; 2 * 200];
        // Cell (15, 5): centre (5.5, 0.5), in the second height slice.
        occ[200 + cell(15, 5)] = 1.0;
        let mut out = vec![0.0; 200];
        fs.visible_into(&occ, &mut out);
        // The cell itself and the cells straight behind it (centres (6.5..9.5, 0.5)) are not free.
        for ix in 15..20 {
            assert_eq!(out[cell(ix, 5)], 0.0, "({ix}, 5)");
        }
        // In front along the same ray, all free; so is everything on the far side of the sensor and off to the side.
        for ix in 10..15 {
            assert_eq!(out[cell(ix, 5)], 1.0, "({ix}, 5)");
        }
        assert_eq!(out[cell(4, 4)], 1.0);
        assert_eq!(out[cell(15, 9)], 1.0);
        // The shadow is the cell's angular footprint: (9.5, 0.5) is behind (the same azimuth to within the
        // half-diagonal), (9.5, 4.5) at 25 degrees is not.
        assert_eq!(out[cell(19, 9)], 1.0);
        // A block only counts where it is nearer: the shadowed cells are those at a larger range than 5.52 m.
        let shadowed: usize = out.iter().filter(|&&v| v == 0.0).count();
        assert!((5..=15).contains(&shadowed), "{shadowed} cells shadowed");
    }

    #[test]
    fn only_the_newest_sweep_blocks() {
        let fs = FreeSpace::new(&input(), &FreeSpaceConfig { slices: 2, azimuth_bins: 1440 });
        // Two samples of 4 channels: the first has its return in channel 3 (an older sweep), the second in 0.
        let mut lidar = vec![0.0f32; 2 * 4 * 200];
        lidar[3 * 200 + cell(15, 5)] = 1.0;
        lidar[4 * 200 + cell(15, 5)] = 1.0;
        let out = fs.batch(&lidar, 2);
        assert!(out[..200].iter().all(|&v| v == 1.0));
        assert_eq!(out[200 + cell(18, 5)], 0.0);
        assert_eq!(out[200 + cell(12, 5)], 1.0);
    }

    #[test]
    fn a_wall_across_the_grid_hides_its_whole_far_side() {
        let fs = FreeSpace::new(&input(), &FreeSpaceConfig { slices: 1, azimuth_bins: 360 });
        let mut occ = vec![0.0f32; 200];
        // A wall at x = 3.5 (column 13) from y = -5 to 5: everything at x > 4 is behind it.
        for iy in 0..10 {
            occ[cell(13, iy)] = 1.0;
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
        assert!(FreeSpaceConfig { slices: 0, azimuth_bins: 1440 }.validate(&i).is_err());
        assert!(FreeSpaceConfig { slices: 5, azimuth_bins: 1440 }.validate(&i).is_err());
        assert!(FreeSpaceConfig { slices: 4, azimuth_bins: 4 }.validate(&i).is_err());
        assert!(FreeSpaceConfig { slices: 4, azimuth_bins: 1440 }.validate(&i).is_ok());
    }
}
