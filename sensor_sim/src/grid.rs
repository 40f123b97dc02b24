//! The bird's-eye-view grid: the region, voxel sizes and number of sweeps every BEV tensor and map raster of
//! a run shares, with validation and presets.
//!
//! # Frame
//! x and y are the current LiDAR frame's horizontal axes (x forward, y left, origin below the sensor), so that
//! labels, exported points and grid cells need no offset between them; z is the height above the ground (from
//! the map's ground height), not above the sensor.
//!
//! # Cells
//! Cell `(ix, iy, iz)` covers `[x_min + ix * dxy, x_min + (ix + 1) * dxy)` (half-open) and likewise in y (with
//! `voxel_xy_m`) and z (with `voxel_z_m`): a point exactly on the far edge (`x_max_m`) is outside.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The most cells along one axis (indices are computed in `i32` in the voxelizer's inner loop).
pub const MAX_CELLS: usize = 1 << 20;

/// Relative tolerance when checking that a range is a whole number of voxels (0.2 m does not divide 140 m
/// exactly in binary floating point).
const DIVIDE_TOL: f64 = 1e-6;

/// Why a grid is unusable.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GridError {
    /// `min >= max` or a bound is not finite.
    #[error("grid {axis} range [{min_m}, {max_m}) m is empty or not finite: the max must exceed the min")]
    EmptyRange {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// The lower bound, metres.
        min_m: f64,
        /// The upper bound, metres.
        max_m: f64,
    },
    /// A voxel size that is zero, negative or not finite.
    #[error("grid {field} = {value_m} m: a voxel size must be positive and finite")]
    NonPositiveVoxel {
        /// `"voxel_xy_m"` or `"voxel_z_m"`.
        field: &'static str,
        /// The offending value, metres.
        value_m: f64,
    },
    /// A range that is not a whole number of voxels.
    #[error("grid {axis} range of {extent_m} m is not a whole number of {voxel_m} m voxels ({cells} cells)")]
    NotDivisible {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// `max - min`, metres.
        extent_m: f64,
        /// The voxel size along that axis, metres.
        voxel_m: f64,
        /// `extent / voxel`.
        cells: f64,
    },
    /// More than [`MAX_CELLS`] cells along an axis.
    #[error("grid {axis} has {cells} cells, more than the {max} supported")]
    TooManyCells {
        /// `"x"`, `"y"` or `"z"`.
        axis: &'static str,
        /// Cells asked for.
        cells: f64,
        /// [`MAX_CELLS`].
        max: usize,
    },
    /// `sweeps == 0`.
    #[error("grid sweeps = 0: at least the current sweep is needed")]
    ZeroSweeps,
    /// An output buffer of the wrong length.
    #[error("{what} buffer has {got} elements, the grid needs {want}")]
    BufferLen {
        /// Which tensor (`"bev"`, `"map raster"`).
        what: &'static str,
        /// Elements given.
        got: usize,
        /// Elements needed.
        want: usize,
    },
}

/// An ego-centric voxel grid and the number of sweeps stacked into it.
///
/// Fields are public so that a configuration file can carry them; call [`BevGrid::validate`] (the
/// voxelizer and rasterizer do) before trusting the shape helpers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BevGrid {
    /// Rear bound, metres along the LiDAR x axis.
    pub x_min_m: f64,
    /// Front bound (exclusive), metres.
    pub x_max_m: f64,
    /// Right bound, metres along the LiDAR y axis.
    pub y_min_m: f64,
    /// Left bound (exclusive), metres.
    pub y_max_m: f64,
    /// Lowest height above the ground, metres.
    pub z_min_m: f64,
    /// Highest height above the ground (exclusive), metres.
    pub z_max_m: f64,
    /// Cell size in x and y (the paper's ΔL = ΔW), metres.
    pub voxel_xy_m: f64,
    /// Cell size in z (the paper's ΔH), metres.
    pub voxel_z_m: f64,
    /// Sweeps stacked into the channels (the paper's T), the current one included.
    pub sweeps: usize,
}

/// The lowest slice starts 0.1 m below the ground so that ground returns, scattered a few centimetres either
/// side of height 0 by range noise, all land in slice 0 instead of straddling the grid's floor (half of them
/// dropped, half kept). The extent stays the paper's H = 5 m.
const Z_MIN_M: f64 = -0.1;

impl BevGrid {
    /// The paper's ATG4D setting (64-beam LiDAR): L x W x H = 140 x 80 x 5 m, 0.2 m voxels, T = 10.
    /// Shape 250 x 400 x 700 (channels x rows x columns).
    ///
    /// The paper gives only the extents. We centre the 140 m on the sensor (x in [-70, 70)) rather than
    /// PIXOR's forward-only [0, 70): the paper forecasts every actor around the ego, including those behind
    /// it (followers, overtakers, cross traffic that has passed), and 140 = 2 x 70 is exactly PIXOR's range
    /// mirrored. y in [-40, 40) is PIXOR's and the paper's 80 m transversal.
    pub fn paper_hdl64() -> Self {
        Self {
            x_min_m: -70.0,
            x_max_m: 70.0,
            y_min_m: -40.0,
            y_max_m: 40.0,
            z_min_m: Z_MIN_M,
            z_max_m: Z_MIN_M + 5.0,
            voxel_xy_m: 0.2,
            voxel_z_m: 0.2,
            sweeps: 10,
        }
    }

    /// The paper's nuScenes setting (32-beam LiDAR): 50 x 50 x 5 m centred, 0.2 m voxels, T = 10.
    /// Shape 250 x 250 x 250.
    pub fn paper_hdl32() -> Self {
        Self { x_min_m: -25.0, x_max_m: 25.0, y_min_m: -25.0, y_max_m: 25.0, ..Self::paper_hdl64() }
    }

    /// The same structure sized for two CPU cores: 70 x 40 x 5 m centred, 0.4 m in x/y, 0.5 m in z, T = 5.
    /// Shape 50 x 100 x 175 (875 000 cells).
    ///
    /// Why: a PIXOR-lite forward on burn's CPU backend took 80-113 ms on a 50 x 160 x 160 input (1.28 M
    /// cells) at half filter widths; this input has 0.68 of those cells with the same 50 channels, so the
    /// forward should stay under ~100 ms per 0.1 s frame. Halving each extent keeps the paper's 7 : 4 aspect
    /// ratio; 35 m ahead and behind and 20 m to each side still covers a junction approach at urban speeds
    /// (about 2.5 s at 14 m/s). 0.4 m cells keep a car 11 x 4-5 cells; 0.5 m height slices (10 of them)
    /// still separate ground, car body and truck roof; T = 5 keeps 0.4 s of motion, which is enough to
    /// see an actor's velocity, and halves the channels of T = 10. Every extent divides exactly
    /// (70 / 0.4 = 175, 40 / 0.4 = 100, 5 / 0.5 = 10).
    pub fn cpu() -> Self {
        Self {
            x_min_m: -35.0,
            x_max_m: 35.0,
            y_min_m: -20.0,
            y_max_m: 20.0,
            z_min_m: Z_MIN_M,
            z_max_m: Z_MIN_M + 5.0,
            voxel_xy_m: 0.4,
            voxel_z_m: 0.5,
            sweeps: 5,
        }
    }

    /// A preset by name: `"paper_hdl64"`, `"paper_hdl32"` or `"cpu"`; `None` for any other name.
    pub fn preset(name: &str) -> Option<Self> {
        match name {
            "paper_hdl64" => Some(Self::paper_hdl64()),
            "paper_hdl32" => Some(Self::paper_hdl32()),
            "cpu" => Some(Self::cpu()),
            _ => None,
        }
    }

    /// Checks every field; `Ok` means the shape helpers below describe the tensors exactly.
    pub fn validate(&self) -> Result<(), GridError> {
        for (field, value_m) in [("voxel_xy_m", self.voxel_xy_m), ("voxel_z_m", self.voxel_z_m)] {
            if !(value_m.is_finite() && value_m > 0.0) {
                return Err(GridError::NonPositiveVoxel { field, value_m });
            }
        }
        for (axis, min_m, max_m, voxel_m) in [
            ("x", self.x_min_m, self.x_max_m, self.voxel_xy_m),
            ("y", self.y_min_m, self.y_max_m, self.voxel_xy_m),
            ("z", self.z_min_m, self.z_max_m, self.voxel_z_m),
        ] {
            if !(min_m.is_finite() && max_m.is_finite() && max_m > min_m) {
                return Err(GridError::EmptyRange { axis, min_m, max_m });
            }
            let extent_m = max_m - min_m;
            let cells = extent_m / voxel_m;
            if (cells - cells.round()).abs() > DIVIDE_TOL * cells.max(1.0) || cells.round() < 1.0 {
                return Err(GridError::NotDivisible { axis, extent_m, voxel_m, cells });
            }
            if cells.round() > MAX_CELLS as f64 {
                return Err(GridError::TooManyCells { axis, cells: cells.round(), max: MAX_CELLS });
            }
        }
        if self.sweeps == 0 {
            return Err(GridError::ZeroSweeps);
        }
        Ok(())
    }

    /// Cells along x (tensor columns, W).
    pub fn nx(&self) -> usize {
        cells(self.x_max_m - self.x_min_m, self.voxel_xy_m)
    }

    /// Cells along y (tensor rows, H).
    pub fn ny(&self) -> usize {
        cells(self.y_max_m - self.y_min_m, self.voxel_xy_m)
    }

    /// Height slices.
    pub fn nz(&self) -> usize {
        cells(self.z_max_m - self.z_min_m, self.voxel_z_m)
    }

    /// BEV channels: `nz * sweeps`.
    pub fn channels(&self) -> usize {
        self.nz() * self.sweeps
    }

    /// The BEV tensor's shape `[channels, ny, nx]`.
    pub fn bev_shape(&self) -> [usize; 3] {
        [self.channels(), self.ny(), self.nx()]
    }

    /// Elements of the BEV tensor.
    pub fn bev_len(&self) -> usize {
        self.channels() * self.ny() * self.nx()
    }

    /// The cell `(ix, iy)` containing a point of the LiDAR frame, `None` outside the grid.
    pub fn cell_of(&self, x_m: f64, y_m: f64) -> Option<(usize, usize)> {
        let fx = (x_m - self.x_min_m) / self.voxel_xy_m;
        let fy = (y_m - self.y_min_m) / self.voxel_xy_m;
        // Written so that NaN falls outside.
        if fx >= 0.0 && fx < self.nx() as f64 && fy >= 0.0 && fy < self.ny() as f64 {
            Some((fx as usize, fy as usize))
        } else {
            None
        }
    }

    /// The LiDAR-frame centre of cell `(ix, iy)`, metres.
    pub fn cell_center(&self, ix: usize, iy: usize) -> [f64; 2] {
        [self.x_min_m + (ix as f64 + 0.5) * self.voxel_xy_m, self.y_min_m + (iy as f64 + 0.5) * self.voxel_xy_m]
    }
}

fn cells(extent_m: f64, voxel_m: f64) -> usize {
    let n = (extent_m / voxel_m).round();
    if n.is_finite() && n > 0.0 { n as usize } else { 0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_with_documented_shapes() {
        for (grid, shape) in [
            (BevGrid::paper_hdl64(), [250, 400, 700]),
            (BevGrid::paper_hdl32(), [250, 250, 250]),
            (BevGrid::cpu(), [50, 100, 175]),
        ] {
            assert_eq!(grid.validate(), Ok(()), "{grid:?}");
            assert_eq!(grid.bev_shape(), shape, "{grid:?}");
        }
        assert_eq!(BevGrid::preset("cpu"), Some(BevGrid::cpu()));
        assert_eq!(BevGrid::preset("pixor"), None);
    }

    #[test]
    fn range_the_voxel_does_not_divide_is_an_error() {
        let grid = BevGrid { x_max_m: 35.1, ..BevGrid::cpu() };
        match grid.validate() {
            Err(GridError::NotDivisible { axis: "x", .. }) => {}
            other => panic!("want NotDivisible on x, got {other:?}"),
        }
        let msg = grid.validate().err().map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains("70.1") && msg.contains("0.4"), "{msg}");
    }

    #[test]
    fn bad_sizes_and_zero_sweeps_are_errors() {
        let cpu = BevGrid::cpu();
        assert!(matches!(
            BevGrid { voxel_xy_m: 0.0, ..cpu }.validate(),
            Err(GridError::NonPositiveVoxel { field: "voxel_xy_m", .. })
        ));
        assert!(matches!(
            BevGrid { voxel_z_m: -0.5, ..cpu }.validate(),
            Err(GridError::NonPositiveVoxel { field: "voxel_z_m", .. })
        ));
        assert!(matches!(BevGrid { y_min_m: 20.0, ..cpu }.validate(), Err(GridError::EmptyRange { axis: "y", .. })));
        assert!(matches!(
            BevGrid { z_max_m: f64::NAN, ..cpu }.validate(),
            Err(GridError::EmptyRange { axis: "z", .. })
        ));
        assert_eq!(BevGrid { sweeps: 0, ..cpu }.validate(), Err(GridError::ZeroSweeps));
        assert!(matches!(
            BevGrid { x_min_m: -1e6, x_max_m: 1e6, ..cpu }.validate(),
            Err(GridError::TooManyCells { axis: "x", .. })
        ));
    }

    #[test]
    fn cells_are_half_open() {
        let grid = BevGrid::cpu();
        assert_eq!(grid.cell_of(-35.0, -20.0), Some((0, 0)));
        assert_eq!(grid.cell_of(0.0, 0.0), Some((87, 50)));
        assert_eq!(grid.cell_of(34.99, 19.99), Some((174, 99)));
        assert_eq!(grid.cell_of(35.0, 0.0), None);
        assert_eq!(grid.cell_of(0.0, -20.01), None);
        assert_eq!(grid.cell_of(f64::NAN, 0.0), None);
        let [x, y] = grid.cell_center(87, 50);
        // 175 columns: the sensor sits on a column centre; 100 rows: on a row edge.
        assert!(x.abs() < 1e-9 && (y - 0.2).abs() < 1e-9, "{x} {y}");
    }
}
